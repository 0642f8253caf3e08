"""The static settings of a compiled solver program, apart from the solver code.

Kept free of JAX and diffrax so that a run which finds its compiled programs in the program cache
(dynamics.engine.cache) never imports diffrax (~0.6 s), and the scene files and the CLI can check
solver settings without importing JAX at all."""

from __future__ import annotations

from typing import Any, NamedTuple

from ..physics import validation as check

#: The diffrax solvers a program can use (dynamics.numerics.integrator.SOLVERS maps them to their
#: classes).
SOLVER_NAMES = ("Tsit5", "Dopri5", "Dopri8")

# The solver settings a user gives, with their defaults and valid ranges: one definition for the
# Python API (dynamics.simulation.impact), the scene files (dynamics.app.scene) and the FMU
# (fmu.variables writes the tolerance range and default into the model description and its C
# header).
#: The accurate setting: |e_n − closed form| ≤ 1e-9 over the documented range (docs/numerics.md).
DEFAULT_SOLVER: str = "Dopri8"
DEFAULT_RTOL: float = 1e-12
DEFAULT_ATOL: float = 1e-12
DEFAULT_MAX_STEPS: int = 4096
DEFAULTS: dict[str, Any] = {
    "solver": DEFAULT_SOLVER,
    "rtol": DEFAULT_RTOL,
    "atol": DEFAULT_ATOL,
    "max_steps": DEFAULT_MAX_STEPS,
}
#: rtol and atol, on the dimensionless state: below 1e-14 steps drown in rounding; above 1e-3 a
#: slow impact's energy balance is lost with any of the solvers (docs/numerics.md, Loose
#: tolerances).
TOLERANCE: dict = {"low": 1e-14, "high": 1e-3, "low_open": False}
#: Steps of one solve. Without dense output a solve's memory does not grow with it; with a
#: trajectory it holds ~0.8 kB a step (2**22 steps took 3.3 GB), so 2**20 keeps one under ~1 GB.
MAX_STEPS = (16, 1 << 20)


def check_field(key: str, value, label: str | None = None):
    """``value`` of the solver setting ``key`` (solver, rtol, atol or max_steps), checked against
    its range; the error names ``label`` (default: the key)."""
    label = label or key
    if key == "solver":
        return check.choice(label, value, SOLVER_NAMES)
    if key in ("rtol", "atol"):
        return check.real(label, value, **TOLERANCE)
    if key == "max_steps":
        return check.integer(label, value, *MAX_STEPS)
    raise KeyError(key)


class Settings(NamedTuple):
    """Static solver settings (hashable: one compiled program per distinct value)."""

    solver: str = DEFAULT_SOLVER
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    max_steps: int = DEFAULT_MAX_STEPS
    samples: int = 0  # points of dense output per phase; 0 stores no trajectory
    #: The separation rule: where s_sep is, and whether a step can hide a separation behind a
    #: turning point (the integrator decides its repair from it, see
    #: dynamics.numerics.integrator.contact).
    separation: str = "alpha_s"
    damping: str = (
        "none"  # normal damping model (dynamics.physics.damping); its coefficient is an input
    )
