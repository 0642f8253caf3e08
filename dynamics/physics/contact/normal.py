"""The normal contact models: JKR, with its two separation rules, and Hertz, which is JKR at
γ = 0 (LAMMPS: src/GRANULAR/gran_sub_mod_normal.cpp, GranSubModNormalJKR and
GranSubModNormalHertzMaterial).

Both integrate the same kernel, the stable JKR branch of :mod:`dynamics.physics.branch` (8.97,
8.102): with kappa = 0 it is Hertz's law, so a Hertz pair needs no code of its own. They differ in
LAMMPS's flags: JKR is cohesive (a tensile force; LAMMPS then refuses the damping models whose
calibration assumes none) and holds its contact beyond touching; Hertz is neither. In LAMMPS the
flags belong to the model, not to its coefficients: jkr with cohesion 0 is still cohesive."""

from __future__ import annotations

from .. import branch
from ..bodies import NU_RANGE
from .submodel import NormalKernel, NormalModel, Parameter, Separation

#: The kernel of both: the stable JKR branch, parametrised by s = sqrt(a/A).
BRANCH = NormalKernel(
    force=branch.force,
    approach=branch.approach,
    approach_slope=branch.approach_slope,
    potential=branch.potential,
    point=branch.point,
)

#: Where a formed contact breaks; the names are points of the branch (branch.CUBE_RATIO).
SEPARATIONS = (
    Separation(
        name="alpha_s",
        code=0,
        label="seed",
        summary="at the end of the stable branch, alpha = alpha_s, Fn = -(5/9)Fc (the seed, "
        "8.110 and 8.117, after Thornton & Ning 1998)",
    ),
    Separation(
        name="pull_off",
        code=1,
        label="Fn = -Fc, LAMMPS",
        summary="at the pull-off point, Fn = -Fc (8.106-8.107): LAMMPS's jkr break, a distance "
        "past touching (GranSubModNormalJKR::touch and pulloff_distance)",
    ),
)

_E = Parameter("E", "Pa", "E", low=0.0, low_open=True)
_NU = Parameter("nu", "1", "nu", **NU_RANGE)  # the Material's range (dynamics.physics.bodies)
#: η_n0 sits among the normal model's coefficients in LAMMPS; its unit is the damping model's.
_ETA_N = Parameter("eta_n", "", "eta_n")

JKR = NormalModel(
    kind="normal",
    name="jkr",
    summary="Johnson, Kendall & Roberts 1971: Fn(a) = 4E*a^3/(3R*) - 4 sqrt(pi gamma E* a^3) "
    "(8.97), alpha(a) = a^2/R* - 2 sqrt(pi gamma a/E*) (8.102), on the stable branch",
    source="src/GRANULAR/gran_sub_mod_normal.cpp (GranSubModNormalJKR)",
    lammps="jkr",
    # LAMMPS's cohesion is the seed's surface energy gamma (Fc = 3 pi cohesion R*; w = 2 gamma)
    parameters=(_E, _ETA_N, _NU, Parameter("gamma", "J/m^2", "cohesion")),
    cohesive=True,
    beyond_contact=True,
    separations=SEPARATIONS,
    kernel=BRANCH,
)

HERTZ = NormalModel(
    kind="normal",
    name="hertz",
    summary="Hertz 1882: Fn = (4/3)E* sqrt(R*) alpha^(3/2) (8.94), the JKR branch at gamma = 0 "
    "(kappa = 0), where both separation rules break at alpha = 0",
    source="src/GRANULAR/gran_sub_mod_normal.cpp (GranSubModNormalHertzMaterial)",
    lammps="hertz/material",
    parameters=(_E, _ETA_N, _NU),
    cohesive=False,
    beyond_contact=False,
    separations=SEPARATIONS,
    kernel=BRANCH,
)

#: The normal models, in the registry's order.
ENTRIES = (JKR, HERTZ)
