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

LAMMPS refuses the ``tsuji`` and ``coeff_restitution`` models with a cohesive normal model such
as jkr ("Cannot use tsuji model with a cohesive normal model, jkr"), and so does :class:`Damping`.

Each model is an entry of the registry :mod:`dynamics.physics.contact` (its unit, law, LAMMPS
keyword, FMU code and kernels: the dimensionless rate c̃ = η_n·T/m* = β·s^(2p) that the
integrator adds, and β from η_n0 and the impact's scales); this module is the user's face of it."""

from __future__ import annotations

from dataclasses import dataclass

from . import contact
from . import validation as check
from .scaling import impact_scales

#: The damping models' names, in the registry's order (dynamics.physics.contact).
MODELS = contact.names("damping")


@dataclass(frozen=True)
class Damping:
    """A normal damping model of LAMMPS (``model``) and its coefficient ``eta_n`` (LAMMPS's η_n0,
    in the unit of the model: kg/s, 1/s or 1/(m·s); see the module docstring). ``Damping()`` is
    none. Both are checked against the model's entry in :mod:`dynamics.physics.contact`, composed
    with this project's normal model, jkr."""

    model: str = "none"
    eta_n: float = 0.0

    def __post_init__(self) -> None:
        entry = contact.lookup("damping", self.model, field="damping model", normal=contact.JKR)
        object.__setattr__(self, "eta_n", entry.coefficient.check(self.eta_n))

    @property
    def entry(self) -> contact.DampingModel:
        """The model's entry in the registry (its unit, law and kernels)."""
        return contact.lookup("damping", self.model)

    @property
    def unit(self) -> str:
        return self.entry.coefficient.unit

    def coefficient(self, m_eff: float, a: float) -> float:
        """η_n [kg/s] at contact radius ``a`` [m] for a pair of effective mass ``m_eff`` [kg]."""
        return self.entry.prefactor(self.eta_n, m_eff, a)

    def __str__(self) -> str:
        if not self.entry.dissipative:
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
    """β of c̃ = β·s^(2p) (see the module docstring), from η_n0 and the impact's scales A, T: the
    kernel of ``model``'s entry (zero for none)."""
    return contact.lookup("damping", model).beta(eta_n, m_eff, A, T)


def eta_for_beta(
    model: str, beta: float, R: float, E: float, m: float, gamma: float, v: float
) -> float:
    """η_n0 of ``model`` whose dimensionless coefficient β is ``beta`` for an impact of a pair with
    effective R*, E*, m*, surface energy gamma at speed v (β is linear in η_n0)."""
    entry = contact.lookup("damping", model)
    if not entry.dissipative:
        raise check.InputError(f"damping model = {model!r} has beta = 0 for every eta_n")
    sc = impact_scales(R, E, m, gamma, v)
    return beta / float(entry.beta(1.0, m, float(sc.A), float(sc.T)))
