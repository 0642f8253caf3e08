"""Contact sub-models in one registry, after LAMMPS's ``GranularModel`` (src/GRANULAR:
granular_model.cpp composes sub-models by name and checks them at set-up; gran_sub_mod*.cpp, one
class per sub-model with its coefficients and capability flags).

Each sub-model is one frozen entry (:mod:`.submodel`): its kind and name, its coefficients with
units and valid ranges, the LAMMPS words that select it, LAMMPS's compatibility flags and, where
this project integrates it, its kernel. The kinds:

- normal (:mod:`.normal`): ``jkr``, with its separation rules ``alpha_s`` and ``pull_off``, and
  ``hertz``, the same kernel at γ = 0;
- damping (:mod:`.damping`): ``none``, ``velocity``, ``mass_velocity``, ``viscoelastic``;
  ``tsuji``, ``coeff_restitution`` and ``mdr`` are refused with LAMMPS's reason;
- tangential, rolling, twisting (:mod:`.inactive`): slots, holding LAMMPS's models of those kinds,
  which exert nothing in a head-on impact.

:func:`lookup` finds an entry by kind and name, :func:`compose` builds a :class:`Contact` and
checks LAMMPS's compatibility rules. What takes its models from here: the public
:class:`dynamics.physics.damping.Damping`, the compiled programs (dynamics.numerics), the closed
forms' separation rules (dynamics.physics.jkr), the LAMMPS check (dynamics.peers.lammps_coeff) and
the FMU's variables (fmu/variables.py; its C enumerations are checked against the codes here by
tests/test_contact_models.py). Adding a model is one entry with its kernel (docs/physics.md,
Contact sub-models)."""

from .normal import HERTZ, JKR
from .registry import (
    DEFAULT_NORMAL,
    LAMMPS_DEFAULTS,
    REFUSED,
    REGISTRY,
    Contact,
    compose,
    incompatibility,
    lammps_names,
    lookup,
    names,
)
from .submodel import (
    KINDS,
    DampingModel,
    Inactive,
    Kind,
    NormalKernel,
    NormalModel,
    Parameter,
    Refused,
    Separation,
    SubModel,
)

__all__ = [
    "DEFAULT_NORMAL",
    "HERTZ",
    "JKR",
    "KINDS",
    "LAMMPS_DEFAULTS",
    "REFUSED",
    "REGISTRY",
    "Contact",
    "DampingModel",
    "Inactive",
    "Kind",
    "NormalKernel",
    "NormalModel",
    "Parameter",
    "Refused",
    "Separation",
    "SubModel",
    "compose",
    "incompatibility",
    "lammps_names",
    "lookup",
    "names",
]
