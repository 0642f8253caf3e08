r"""The normal damping models: those of LAMMPS's ``pair_style granular`` that its ``jkr`` normal
model accepts, with LAMMPS's names and definitions (src/GRANULAR/gran_sub_mod_damping.cpp and its
kernels; pair_granular docs), and those it refuses, with LAMMPS's reason.

The damping force is F_d = −η_n·v_n, with η_n set from the coefficient η_n0 by the model:
η_n0 (velocity), η_n0·m* (mass_velocity), η_n0·m*·a (viscoelastic, Brilliantov et al. 1996; a
is the JKR contact radius, 8.102). In the dimensionless variables of
:mod:`dynamics.physics.scaling` (a = A·s², t̃ = t/T) the rate c̃ = η_n·T/m* is β·s^(2p) with
β = η_n0·T/m*, η_n0·T and η_n0·A·T, p = 0, 0 and 1.

The kernels below are traced into the compiled programs (:mod:`dynamics.numerics.program` and
:mod:`dynamics.numerics.integrator`): their operations, in their order, are the program's."""

from __future__ import annotations

from .submodel import DampingModel, Parameter, Real, Refused

_SOURCE = "src/GRANULAR/gran_sub_mod_damping.cpp"


def _eta(unit: str) -> tuple[Parameter, ...]:
    """η_n0 of a model whose η_n0 is in ``unit``: any value ≥ 0."""
    return (Parameter("eta_n", unit, "eta_n"),)


def _zero(*args: Real) -> Real:
    """No damping: zero, of the first argument's type."""
    return 0.0 * args[0]


def _velocity_prefactor(eta_n: Real, m_eff: Real, a: Real) -> Real:
    return eta_n


def _velocity_beta(eta_n: Real, m_eff: Real, A: Real, T: Real) -> Real:
    return eta_n * T / m_eff


def _mass_velocity_prefactor(eta_n: Real, m_eff: Real, a: Real) -> Real:
    return eta_n * m_eff


def _mass_velocity_beta(eta_n: Real, m_eff: Real, A: Real, T: Real) -> Real:
    return eta_n * T


def _viscoelastic_prefactor(eta_n: Real, m_eff: Real, a: Real) -> Real:
    return eta_n * (m_eff * a)


def _viscoelastic_beta(eta_n: Real, m_eff: Real, A: Real, T: Real) -> Real:
    return eta_n * A * T


def _uniform_rate(s: Real, beta: Real) -> Real:
    """c̃ = β (p = 0)."""
    return beta


def _area_rate(s: Real, beta: Real) -> Real:
    """c̃ = β·s² (p = 1: η_n ∝ a = A·s²)."""
    return beta * (s * s)


NONE = DampingModel(
    kind="damping",
    name="none",
    summary="no damping: the contact is elastic but for the work of separation",
    source=f"{_SOURCE} (GranSubModDampingNone, which LAMMPS does not let a pair_coeff choose)",
    lammps=None,
    # only 0 is a coefficient of no damping: a nonzero one is a mistake, not something to ignore
    parameters=(
        Parameter("eta_n", "", "eta_n", high=0.0, hint="'none' is no damping: choose a model"),
    ),
    code=0,
    law="",
    power=0,
    prefactor=_zero,
    beta=_zero,
    rate=_zero,
    dissipative=False,
)

VELOCITY = DampingModel(
    kind="damping",
    name="velocity",
    summary="a constant damping coefficient, eta_n = eta_n0",
    source=f"{_SOURCE} (GranSubModDampingVelocity)",
    lammps="damping velocity",
    parameters=_eta("kg/s"),
    code=1,
    law="eta_n",
    power=0,
    prefactor=_velocity_prefactor,
    beta=_velocity_beta,
    rate=_uniform_rate,
)

MASS_VELOCITY = DampingModel(
    kind="damping",
    name="mass_velocity",
    summary="damping proportional to the effective mass, eta_n = eta_n0 m* (pair gran/hooke's)",
    source=f"{_SOURCE} (GranSubModDampingMassVelocity)",
    lammps="damping mass_velocity",
    parameters=_eta("1/s"),
    code=2,
    law="eta_n m*",
    power=0,
    prefactor=_mass_velocity_prefactor,
    beta=_mass_velocity_beta,
    rate=_uniform_rate,
)

VISCOELASTIC = DampingModel(
    kind="damping",
    name="viscoelastic",
    summary="viscoelastic damping after Brilliantov et al. 1996, eta_n = eta_n0 m* a with a the "
    "contact radius (JKR's, 8.102); LAMMPS's default",
    source=f"{_SOURCE} (GranSubModDampingViscoelastic)",
    lammps="damping viscoelastic",
    parameters=_eta("1/(m s)"),
    code=3,
    law="eta_n m* a",
    power=1,
    prefactor=_viscoelastic_prefactor,
    beta=_viscoelastic_beta,
    rate=_area_rate,
    contact_radius=True,
)

#: The damping models, in the registry's order (their codes count up from 0).
ENTRIES = (NONE, VELOCITY, MASS_VELOCITY, VISCOELASTIC)

#: Both read η_n0 as a restitution coefficient e and set η_n = α(e)·sqrt(m*·k_n), from a relation
#: made for a contact whose force and stiffness never change sign; JKR's tensile branch breaks both.
_RESTITUTION = (
    "its coefficient is a restitution coefficient, calibrated for contacts without adhesion"
)

REFUSED = (
    Refused(
        kind="damping",
        name="tsuji",
        why=f"{_RESTITUTION}: Tsuji et al. 1992",
        source=f"{_SOURCE} (GranSubModDampingTsuji: allow_cohesion = 0) and granular_model.cpp",
        allow_cohesion=False,
    ),
    Refused(
        kind="damping",
        name="coeff_restitution",
        why=f"{_RESTITUTION}: a linear or Hertzian spring-dashpot",
        source=f"{_SOURCE} (GranSubModDampingCoeffRestitution, a GranSubModDampingTsuji)",
        allow_cohesion=False,
    ),
    Refused(
        kind="damping",
        name="mdr",
        why="",
        source=f"{_SOURCE} (GranSubModDampingMDR::init)",
        requires_normal="mdr",
    ),
)
