r"""Normal damping in contact: the models of LAMMPS's ``pair_style granular`` that its ``jkr``
normal model accepts, with LAMMPS's names and definitions.

LAMMPS (src/GRANULAR/gran_sub_mod_damping.cpp and its kernels; docs: "Models for normal damping in
granular interactions") adds to the normal force a damping force ``F_d = −η_n·v_n``, where v_n is
the normal relative velocity and ``η_n`` is set from the pair_coeff's damping coefficient η_n0 by
the damping model:

    ==================  ====================  =============================================
    LAMMPS model        η_n                   unit of η_n0
    ==================  ====================  =============================================
    ``velocity``        η_n0                  kg/s
    ``mass_velocity``   η_n0·m*               1/s
    ``viscoelastic``    η_n0·m*·a             1/(m·s); a is the JKR contact radius (8.102),
                                              LAMMPS's default model (Brilliantov et al. 1996)
    ==================  ====================  =============================================

In this project's convention (alpha > 0 in compression, Fn > 0 repulsive) the equation of motion
in contact is ``m*·α̈ = −Fn(α) − η_n·α̇``: the damping force opposes the relative motion on the way
in and on the way out, and dissipates the power η_n·α̇² ≥ 0. It acts only in contact (from the
instant the surfaces touch to separation); the separation rules (alpha_s, pull-off) are those of
the elastic branch (the break is a position, not a force, in LAMMPS too).

LAMMPS refuses the ``tsuji`` and ``coeff_restitution`` models with a cohesive normal model (its
``allow_cohesion = 0``; "Cannot use tsuji model with a cohesive normal model, jkr"): both take the
pair_coeff's coefficient as a restitution coefficient e and set η_n = α(e)·sqrt(m*·k_n) from a fit
(Tsuji 1992) or a closed form (Brilliantov 1996) made for a contact without adhesion, whose force
and stiffness never change sign; with JKR neither the calibration nor the square root holds.

Dimensionless form (the scales of :mod:`dynamics.physics.scaling`, t̃ = t/T, v = dα̃/dt̃): the equation
reads ``dv/dt̃ = −F̃ − c̃·v`` with ``c̃ = η_n·T/m*``, which for the three models is β·s^(2p),
s = sqrt(a/A):

    velocity: β = η_n0·T/m*, p = 0;  mass_velocity: β = η_n0·T, p = 0;
    viscoelastic: β = η_n0·A·T, p = 1.

The energy dissipated, W̃ = ∫ c̃·v² dt̃ (W_damping = F0·alpha0·W̃), is integrated as a state of its
own (:mod:`dynamics.numerics.integrator`), so that ½v² + Ũ(s) + W̃ is a first integral that checks
the integration."""

from __future__ import annotations

from dataclasses import dataclass

from . import validation as check
from .scaling import impact_scales

#: The damping models, by their LAMMPS names: the exponent p of c̃ = β·s^(2p), the unit of η_n0.
MODELS = {
    "none": (0, ""),
    "velocity": (0, "kg/s"),
    "mass_velocity": (0, "1/s"),
    "viscoelastic": (1, "1/(m s)"),
}

#: LAMMPS damping models that this project does not take, and why (LAMMPS refuses them with jkr).
_COHESIVE = (
    "LAMMPS refuses it with a cohesive normal model such as jkr (its coefficient is a "
    "restitution coefficient, calibrated for contacts without adhesion)"
)
REFUSED = {
    "tsuji": _COHESIVE,
    "coeff_restitution": _COHESIVE,
    "mdr": "LAMMPS allows it only with the mdr normal model",
}


@dataclass(frozen=True)
class Damping:
    """A normal damping model of LAMMPS (``model``) and its coefficient ``eta_n`` (LAMMPS's η_n0,
    in the unit of the model: kg/s, 1/s or 1/(m·s); see the module docstring). ``Damping()`` is
    none."""

    model: str = "none"
    eta_n: float = 0.0

    def __post_init__(self) -> None:
        if isinstance(self.model, str) and self.model in REFUSED:
            raise check.InputError(
                f"damping model = {self.model!r} is not valid: "
                f"{REFUSED[self.model]}; valid: {', '.join(MODELS)}"
            )
        check.choice("damping model", self.model, tuple(MODELS))
        eta = check.real("eta_n", self.eta_n, low=0.0, low_open=False)
        if self.model == "none" and eta != 0.0:
            others = ", ".join(m for m in MODELS if m != "none")
            raise check.InputError(
                f"eta_n = {self.eta_n!r} is not valid with damping model "
                f"'none'; valid: 0, or choose a model ({others})"
            )
        object.__setattr__(self, "eta_n", eta)

    @property
    def unit(self) -> str:
        return MODELS[self.model][1]

    def coefficient(self, m_eff: float, a: float) -> float:
        """η_n [kg/s] at contact radius ``a`` [m] for a pair of effective mass ``m_eff`` [kg]."""
        factor = {"none": 0.0, "velocity": 1.0, "mass_velocity": m_eff, "viscoelastic": m_eff * a}
        return self.eta_n * factor[self.model]

    def __str__(self) -> str:
        if self.model == "none":
            return "no damping"
        return f"damping {self.model}, eta_n = {self.eta_n:g} {self.unit}"


#: No damping (what None stands for).
NONE = Damping()


def as_damping(damping: Damping | None) -> Damping:
    """``damping`` (a :class:`Damping` or None) checked: None is no damping."""
    if damping is None:
        return NONE
    if not isinstance(damping, Damping):
        raise check.InputError(
            f"damping = {damping!r} is not valid; give a Damping(model, eta_n) or None"
        )
    return damping


def dimensionless_coefficient(model: str, eta_n, m_eff, A, T):
    """β of c̃ = β·s^(2p) (see the module docstring), from η_n0 and the impact's scales A, T."""
    if model == "velocity":
        return eta_n * T / m_eff
    if model == "mass_velocity":
        return eta_n * T
    if model == "viscoelastic":
        return eta_n * A * T
    raise KeyError(model)


def eta_for_beta(
    model: str, beta: float, R: float, E: float, m: float, gamma: float, v: float
) -> float:
    """η_n0 of ``model`` whose dimensionless coefficient β is ``beta`` for an impact of a pair with
    effective R*, E*, m*, surface energy gamma at speed v (β is linear in η_n0)."""
    sc = impact_scales(R, E, m, gamma, v)
    return beta / float(dimensionless_coefficient(model, 1.0, m, float(sc.A), float(sc.T)))


def rate(s, beta, model: str):
    """c̃(s) = β·s^(2p): the dimensionless damping coefficient η_n·T/m* at s = sqrt(a/A)."""
    return beta * (s * s) if MODELS[model][0] == 1 else beta
