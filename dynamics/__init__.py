"""jkr-impact: time-domain head-on impact of adhesive elastic spheres on the JKR branch.

Conventions (docs/physics.md): SI units; ``gamma`` is the surface energy for which the pull-off
force is Fc = 3·pi·gamma·R* (Johnson, Kendall & Roberts 1971; the work of adhesion is w = 2·gamma);
the approach alpha is positive in compression and the force Fn positive when repulsive.

Importing the package is cheap: every name below is loaded on first use (PEP 562), and JAX is
imported only when a simulation is asked for (:mod:`dynamics.engine.executor`). The closed form, the
bodies and the scenes need numpy alone.
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> the submodule that defines it.
_EXPORTS = {
    **dict.fromkeys(("Material", "Sphere", "Wall", "Pair"), "physics.bodies"),
    "ImpactOutcomes": "physics.results",
    **dict.fromkeys(
        ("ImpactResult", "IntegrationError", "Trajectory", "simulate_impact", "simulate_impacts"),
        "simulation.impact",
    ),
    **dict.fromkeys(
        (
            "JKRConstants",
            "SEPARATION_RULES",
            "contact_radius",
            "contact_time",
            "force",
            "impact_outcomes",
            "jkr_constants",
            "approach",
            "pressure",
            "restitution",
            "work_of_separation",
        ),
        "physics.jkr",
    ),
    "sticking_velocity": "simulation.sticking",
    **dict.fromkeys(
        ("ObliqueResult", "simulate_oblique_impact", "simulate_oblique_impacts"),
        "simulation.oblique",
    ),
    **dict.fromkeys(
        ("Approach", "Friction", "tangential", "rolling", "twisting"), "physics.oblique_impact"
    ),
    **dict.fromkeys(("Scene", "SceneError", "load_scene", "parse_scene"), "app.scene"),
    "Damping": "physics.damping",
    "InputError": "physics.validation",
}
#: Submodules reachable as attributes without an explicit import (their documented paths, kept by
#: the small modules of the same names beside this file).
_SUBMODULES = ("cache", "hamaker", "jkr", "materials", "oblique", "regime", "results", "damping")

__all__ = [*_EXPORTS, *_SUBMODULES]


def __getattr__(name: str) -> Any:
    value: Any
    if name == "__version__":  # looked up on first use: importlib.metadata alone takes ~20 ms
        value = importlib.import_module(".engine.provenance", __name__).installed_version()
    elif name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | {"__version__"})
