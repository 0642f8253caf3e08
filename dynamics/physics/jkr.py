"""Closed-form JKR contact (seed eqs 8.94–8.122): force, approach, energy and the impact constants.

Conventions (see docs/physics.md): SI units; ``gamma`` is the seed's surface energy, for which the
pull-off force is ``Fc = 3·pi·gamma·R*`` (8.106), the work of adhesion being ``w = 2·gamma``; the
approach ``alpha`` is positive in compression and ``Fn`` positive when repulsive. Every constant
below is derived from the force law (8.97) and approach (8.102) through
:mod:`dynamics.physics.branch` (the kernel of the jkr entry of :mod:`dynamics.physics.contact`),
not copied from the printed text; ``docs/physics.md`` lists which printed constants hold.

Separation rules (the jkr entry's): ``"alpha_s"`` (the seed, after Thornton & Ning 1998) breaks
contact at the end of the stable branch, alpha = alpha_s, a = a_s; ``"pull_off"`` (LAMMPS
``pair_style granular`` ``jkr``) breaks it where Fn = -Fc, a = a_c.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from functools import lru_cache, wraps
from types import ModuleType
from typing import TypeVar, overload

import numpy as np
import numpy.typing as npt

from . import branch
from . import validation as check
from .bodies import Pair
from .contact import JKR
from .results import ImpactOutcomes
from .scaling import impact_scales, jkr_length, representable, speed_range

#: Separation rules, the jkr entry's (dynamics.physics.contact); each is also the name of its
#: point in :data:`dynamics.physics.branch.CUBE_RATIO`.
SEPARATION_RULES = tuple(rule.name for rule in JKR.separations)


def separation_rule(value: str) -> str:
    """Validate a separation rule name."""
    return JKR.separation(value).name


# --- the force law and the approach, dimensional -------------------------------------------


def _curve(field: str, unit: str, low: float | None = 0.0, radial: bool = False):
    """Checks for a closed-form curve ``f(pair, x, *rest)``: ``pair`` a Pair; ``x`` (named
    ``field``) real numbers ≥ ``low`` (any if None); and a result that under- or overflows float64
    refused with InputError, stating the range of x where it does not (found on the function
    itself; at the centre r = 0 for a ``radial`` function f(pair, a, r, ...)). Inside, ``x`` is a
    float array."""

    def decorate(f):
        @wraps(f)
        def checked(pair, x, *rest):
            if not isinstance(pair, Pair):
                raise check.InputError(f"pair = {pair!r} is not a Pair")
            x = check.real_array(
                field, x, **({} if low is None else {"low": low, "low_open": False})
            )
            with np.errstate(all="ignore"):
                out = f(pair, x, *rest)
            bad = ~np.isfinite(out)
            if np.any(bad):
                i = int(np.flatnonzero(np.broadcast_to(bad, np.broadcast(x, out).shape))[0])
                probe = (0.0, *rest[1:]) if radial else rest

                def admits(y):
                    try:
                        return np.isfinite(f(pair, y, *probe))
                    except check.InputError:
                        return np.zeros(np.shape(y), dtype=bool)

                with np.errstate(all="ignore"):
                    lowest, highest = check.admitted_range(admits)
                    if low is not None and low == 0.0 and bool(admits(np.array([0.0]))[0]):
                        lowest = 0.0
                name = f"{field}[{i}]" if np.size(x) > 1 else field
                value = np.broadcast_to(x, np.broadcast(x, out).shape).ravel()[i]
                span = f"at most {highest:.6g}" if low is None else f"[{lowest:.6g}, {highest:.6g}]"
                raise check.InputError(
                    f"{name} = {value:.6g} {unit} is out of range for this pair: {f.__name__} "
                    f"under- or overflows there; valid range: {span} {unit}"
                )
            return out

        return checked

    return decorate


@_curve("a", "m")
def force(pair: Pair, a: np.ndarray) -> np.ndarray:
    """Fn(a) = 4E*a³/(3R*) − 4·sqrt(pi·gamma·E*·a³) [N] (8.97)."""
    return 4.0 * pair.E_eff * a**3 / (3.0 * pair.R_eff) - 4.0 * np.sqrt(
        np.pi * pair.gamma * pair.E_eff * a**3
    )


@_curve("a", "m")
def approach(pair: Pair, a: np.ndarray) -> np.ndarray:
    """alpha(a) = a²/R* − 2·sqrt(pi·gamma·a/E*) [m] (8.102)."""
    return a**2 / pair.R_eff - 2.0 * np.sqrt(np.pi * pair.gamma * a / pair.E_eff)


@_curve("alpha", "m", low=None)
def hertz_force(pair: Pair, alpha: np.ndarray) -> np.ndarray:
    """Fn = (4/3)·E*·sqrt(R*)·alpha^(3/2) (8.94 with a² = R*·alpha), zero for alpha ≤ 0."""
    alpha = np.maximum(alpha, 0.0)
    return 4.0 / 3.0 * pair.E_eff * np.sqrt(pair.R_eff) * alpha**1.5


@_curve("alpha", "m", low=None)
def contact_radius(pair: Pair, alpha: np.ndarray) -> np.ndarray:
    """Contact radius a(alpha) on the stable branch a ≥ a_s, for alpha ≥ alpha_s [m].

    Inverts (8.102) by Newton's method on the quartic s⁴ − 2s − α̃ = 0 (s = sqrt(a/A)), started
    to the right of the largest root: the quartic is convex there, so the iteration converges
    monotonically to the stable-branch root.
    """
    if pair.gamma == 0.0:
        return np.sqrt(np.maximum(alpha, 0.0) * pair.R_eff)
    c = jkr_constants(pair)
    if np.any(alpha < c.alpha_s * (1.0 + 1e-12)):
        raise check.InputError(
            f"alpha = {np.min(alpha):.6g} m is below alpha_s = {c.alpha_s:.6g} m: no contact "
            "exists there"
        )
    A = jkr_length(pair.R_eff, pair.E_eff, pair.gamma)
    target = alpha / (A**2 / pair.R_eff)
    s = np.maximum(1.0, np.cbrt(np.abs(target) + 2.0))
    for _ in range(100):
        step = (branch.approach(s, 1.0) - target) / branch.approach_slope(s, 1.0)
        s = np.maximum(s - step, branch.point("alpha_s", 1.0))
        if np.all(np.abs(step) <= 1e-15 * s):
            break
    return A * s**2


@_curve("Fn", "N", low=None)
def contact_radius_from_force(pair: Pair, Fn: np.ndarray) -> np.ndarray:
    """Contact radius under load control, a³ = 3R*·F̂n/(4E*) (8.95) with the stable root of (8.96),
    F̂n = Fn + 2Fc + sqrt(4·Fc·Fn + 4Fc²); defined for Fn ≥ −Fc [m]."""
    Fc = pull_off_force(pair)
    if np.any(Fn < -Fc):
        raise check.InputError(
            f"Fn = {np.min(Fn):.6g} N is below -Fc = {-Fc:.6g} N: no equilibrium contact exists"
        )
    F_hertz = Fn + 2.0 * Fc + np.sqrt(np.maximum(4.0 * Fc * Fn + 4.0 * Fc**2, 0.0))
    return np.cbrt(3.0 * pair.R_eff * F_hertz / (4.0 * pair.E_eff))


@_curve("a", "m")
def hertz_equivalent_force(pair: Pair, a: np.ndarray) -> np.ndarray:
    """F̂n = 4E*a³/(3R*): the Hertz force that gives contact radius a (8.95)."""
    return 4.0 * pair.E_eff * a**3 / (3.0 * pair.R_eff)


@_curve("a", "m", radial=True)
def pressure(pair: Pair, a: np.ndarray, r: npt.ArrayLike) -> np.ndarray:
    """Contact pressure p(r) at radius r < a for contact radius a [Pa] (8.98, Johnson 1976).

    p = 3F̂n/(2·pi·a²)·sqrt(1−(r/a)²) − (F̂n−Fn)/(2·pi·a²)/sqrt(1−(r/a)²): a Hertz term and the
    adhesive, singular term at the edge. It integrates over the contact to Fn(a)."""
    rho2 = (check.real_array("r", r, low=0.0, low_open=False) / a) ** 2
    if np.any(rho2 >= 1.0):
        raise check.InputError("r must lie inside the contact, 0 ≤ r < a")
    F_hat = hertz_equivalent_force.__wrapped__(pair, a)  # (a checked once, by this function)
    root = np.sqrt(1.0 - rho2)
    return (3.0 * F_hat * root - (F_hat - force.__wrapped__(pair, a)) / root) / (2.0 * np.pi * a**2)


@_curve("a", "m", radial=True)
def surface_displacement(pair: Pair, a: np.ndarray, r: npt.ArrayLike, body: int) -> np.ndarray:
    """Normal surface displacement of body 1 or 2 at radius r ≤ a inside a contact of radius a [m]:
    the Hertz term 3(1−nu²)F̂n(2a²−r²)/(8E·a³) (8.99) plus the uniform flat-punch term
    −(1−nu²)(F̂n−Fn)/(2E·a) of the adhesive tension (8.100; its sign was lost in extraction).
    The two bodies' displacements and the gap r²/(2R*) add up to the approach alpha(a) at every
    r (8.101), which is (8.102)."""
    material = (pair.body1, pair.body2)[check.choice("body", body, (1, 2)) - 1].material
    r = check.real_array("r", r, low=0.0, low_open=False)
    if np.any((r < 0) | (r > a)):
        raise check.InputError("r must lie inside the contact, 0 ≤ r ≤ a")
    F_hat = hertz_equivalent_force.__wrapped__(pair, a)  # (a checked once, by this function)
    c = material.plane_strain_compliance
    return c * (
        3.0 * F_hat * (2.0 * a**2 - r**2) / (8.0 * a**3)
        - (F_hat - force.__wrapped__(pair, a)) / (2.0 * a)
    )


@_curve("a", "m")
def potential_energy(pair: Pair, a: np.ndarray) -> np.ndarray:
    """U(a) = ∫ from alpha=0 to alpha(a) of Fn dalpha [J]: the energy stored on the branch,
    relative to the instant of contact formation (so that Ws = U(a_s) for the seed's rule)."""
    if pair.gamma == 0.0:
        alpha = np.maximum(a, 0.0) ** 2 / pair.R_eff
        return 8.0 / 15.0 * pair.E_eff * np.sqrt(pair.R_eff) * alpha**2.5
    A = jkr_length(pair.R_eff, pair.E_eff, pair.gamma)
    s = np.sqrt(a / A)
    return _jkr_energy(pair) * (
        branch.potential(s, 1.0) - branch.potential(branch.point("contact", 1.0), 1.0)
    )


#: kappa as a float or an array of them: the branch's functions keep the kind.
_Kappa = TypeVar("_Kappa", float, np.ndarray)


def branch_work(kappa: _Kappa, separation: str = "alpha_s") -> _Kappa:
    """Dimensionless work of separation Ũ(s_sep) − Ũ(s_contact), in units of the energy scale
    F0·alpha0 of :mod:`dynamics.physics.scaling` (8.114–8.115 integrated in closed form);
    vectorised."""
    s_sep = branch.point(separation_rule(separation), kappa)
    return branch.potential(s_sep, kappa) - branch.potential(branch.point("contact", kappa), kappa)


def _jkr_energy(pair: Pair) -> float:
    """The energy scale F0·alpha0 = E*·A⁵/R*² = pi^(5/3)·(gamma⁵R*⁴/E*²)^(1/3) of the JKR scale."""
    A = jkr_length(pair.R_eff, pair.E_eff, pair.gamma)
    return pair.E_eff * A**5 / pair.R_eff**2


# --- constants ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class JKRConstants:
    """The closed-form constants of a pair (all SI). For gamma = 0 (Hertz) every one is zero.

    Attributes:
        Fc: pull-off force 3·pi·gamma·R* (8.106) [N].
        a0: zero-load contact radius, a0³ = 9·pi·gamma·R*²/E* (8.103) [m].
        a_c, alpha_c: contact radius and approach at pull-off, Fn = −Fc (8.107, 8.108).
        a_contact: contact radius at alpha = 0, (4·pi·gamma·R*²/E*)^(1/3) (8.116) [m].
        F_contact: force at alpha = 0, −(8/9)·Fc [N].
        a_s, alpha_s: end of the stable branch, a_s³ = pi·gamma·R*²/(4E*) (8.117) and
            alpha_s = −(3Fc²/(16E*²R*))^(1/3) (8.110).
        F_s: force at alpha_s, −(5/9)·Fc [N].
        Ws, v_stick: work of separation −∫ from alpha_s to 0 of Fn dalpha (8.114) and sticking
            velocity sqrt(2Ws/m*) (8.119) for the seed's rule ("alpha_s").
        Ws_pull_off, v_stick_pull_off: the same for the pull-off rule, ending at a_c.
    """

    Fc: float
    a0: float
    a_c: float
    alpha_c: float
    a_contact: float
    F_contact: float
    a_s: float
    alpha_s: float
    F_s: float
    Ws: float
    v_stick: float
    Ws_pull_off: float
    v_stick_pull_off: float

    def __post_init__(self) -> None:
        for f in fields(self):  # plain floats, whatever array scalars the formulas gave
            object.__setattr__(self, f.name, float(getattr(self, f.name)))

    def work_of_separation(self, separation: str = "alpha_s") -> float:
        return self.Ws if separation_rule(separation) == "alpha_s" else self.Ws_pull_off

    def sticking_velocity(self, separation: str = "alpha_s") -> float:
        return self.v_stick if separation_rule(separation) == "alpha_s" else self.v_stick_pull_off

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def pull_off_force(pair: Pair) -> float:
    """Fc = 3·pi·gamma·R* (8.106) [N]."""
    return 3.0 * np.pi * pair.gamma * pair.R_eff


def jkr_constants(pair: Pair) -> JKRConstants:
    """All closed-form constants of ``pair``; see :class:`JKRConstants`."""
    if not isinstance(pair, Pair):
        raise check.InputError(f"pair = {pair!r} is not a Pair")
    return _constants(pair)


@lru_cache(maxsize=4096)  # a pair is immutable; batches ask for the constants of each distinct pair
def _constants(pair: Pair) -> JKRConstants:
    A = jkr_length(pair.R_eff, pair.E_eff, pair.gamma)
    alpha0, F0, energy = A**2 / pair.R_eff, pair.E_eff * A**3 / pair.R_eff, _jkr_energy(pair)
    s = {name: branch.point(name, 1.0) for name in branch.CUBE_RATIO}
    Ws, Ws_pull = (energy * branch_work(1.0, rule) for rule in SEPARATION_RULES)
    return JKRConstants(
        Fc=pull_off_force(pair),
        a0=A * s["zero_load"] ** 2,
        a_c=A * s["pull_off"] ** 2,
        alpha_c=alpha0 * branch.approach(s["pull_off"], 1.0),
        a_contact=A * s["contact"] ** 2,
        F_contact=F0 * branch.force(s["contact"], 1.0),
        a_s=A * s["alpha_s"] ** 2,
        alpha_s=alpha0 * branch.approach(s["alpha_s"], 1.0),
        F_s=F0 * branch.force(s["alpha_s"], 1.0),
        Ws=float(Ws),
        v_stick=float(np.sqrt(2.0 * Ws / pair.m_eff)),
        Ws_pull_off=float(Ws_pull),
        v_stick_pull_off=float(np.sqrt(2.0 * Ws_pull / pair.m_eff)),
    )


def work_of_separation(pair: Pair, separation: str = "alpha_s") -> float:
    """Ws = −∫ from alpha_sep to 0 of Fn dalpha (8.114–8.115) for the given rule [J]."""
    return jkr_constants(pair).work_of_separation(separation)


def sticking_velocity(pair: Pair, separation: str = "alpha_s") -> float:
    """v_s with ½m*v_s² = Ws (8.119) [m/s]; impacts slower than this stick. (With damping there is
    no closed form: :func:`dynamics.sticking_velocity` searches the integrated outcome.)"""
    return jkr_constants(pair).sticking_velocity(separation)


def restitution(pair: Pair, v_impact: npt.ArrayLike, separation: str = "alpha_s") -> np.ndarray:
    """Closed-form coefficient of restitution e_n = [1 − (v_s/v_ni)²]^½ (8.122); 0 if v_ni ≤ v_s.
    ``v_impact``: a speed ≥ 0 or an array of them [m/s]."""
    v = check.real_array("v_impact", v_impact, low=0.0, low_open=False, allow_inf=False)
    return np.asarray(restitution_at(v, sticking_velocity(pair, separation)))


def restitution_at(
    v: np.ndarray | float, v_stick: np.ndarray | float, xp: ModuleType = np
) -> np.ndarray | float:
    """e_n = [1 − (v_s/v)²]^½ (8.122) at speeds ``v`` for sticking velocities ``v_stick``
    (broadcast together), written as sqrt((v − v_s)/v)·sqrt((v + v_s)/v): v − v_s is exact near
    v_s (full accuracy there), nothing is squared (no overflow for any finite v), and v_s = 0 gives
    exactly 1; 0 where v ≤ v_s. ``xp``: numpy for arrays, :mod:`dynamics.physics.floats` for floats.
    """
    above = v > v_stick
    speed = xp.where(above, v, 1.0)
    # (mathematically below 1; the roundings can reach 1 + 2e-16 for v ≫ v_s)
    e_n = xp.sqrt(xp.where(above, v - v_stick, 0.0) / speed) * xp.sqrt((speed + v_stick) / speed)
    return xp.where(above, xp.minimum(e_n, 1.0), 0.0)


# --- quantities of impacts, vectorised: root finding and quadrature of the energy integral ---


def max_compression_s(kappa: npt.ArrayLike, v0: npt.ArrayLike) -> np.ndarray:
    """s at the compression turning point, where Ũ(s) = Ũ(s_contact) + v0²/2 (dimensionless);
    vectorised over kappa and v0.

    Newton's method from the right: on s³ ≥ 3κ (zero load and beyond) Ũ rises and is convex (Ũ'' =
    8s²(6s⁶ − 14κs³ + 3κ²) > 0 for s³ > 2.1κ), and the root lies there, below the start
    max((10κ)^(1/3), (15·level/4)^(1/10)), since Ũ(s) ≥ (4/15)s¹⁰ for s³ ≥ 10κ. So every iterate
    stays to the right of the root and the iteration converges monotonically, quadratically at the
    end."""
    kappa, v0 = np.broadcast_arrays(
        np.asarray(kappa, dtype=np.float64), np.asarray(v0, dtype=np.float64)
    )
    level = branch.potential(branch.point("contact", kappa), kappa) + 0.5 * v0 * v0
    s = np.maximum(np.cbrt(10.0 * kappa), (3.75 * np.maximum(level, 0.0)) ** 0.1)
    for _ in range(200):
        slope = branch.force(s, kappa) * branch.approach_slope(s, kappa)  # dŨ/ds
        step = (branch.potential(s, kappa) - level) / np.where(slope > 0.0, slope, 1.0)
        step = np.where(slope > 0.0, np.maximum(step, 0.0), 0.0)  # from the right: never a step up
        s = s - step
        if np.all(step <= 4e-16 * s):
            break
    return s


def _potential_drop_over_gap(s, b, kappa):
    """(Ũ(b) − Ũ(s))/(b − s), evaluated without cancellation as a sum of the divided differences
    d_k = (b^k − s^k)/(b − s) = Σ_j b^j·s^(k−1−j). Horner's rule gives them in one pass:
    d_1 = 1, d_(k+1) = d_k·s + b^k, so d_4, d_7 and d_10 are its 3rd, 6th and 9th steps."""
    d, b_power, at = 1.0, 1.0, {}
    for k in range(1, 10):
        b_power = b_power * b
        d = d * s + b_power
        at[k + 1] = d
    return 8.0 / 15.0 * at[10] - 8.0 / 3.0 * kappa * at[7] + 2.0 * kappa**2 * at[4]


def _tanh_sinh(step: float = 1.0 / 32.0, reach: float = 3.3) -> tuple[np.ndarray, np.ndarray]:
    """Nodes in (0, 1) and weights of the tanh–sinh (double-exponential) rule on [0, 1]: exact to
    rounding for integrands analytic inside the interval, however they behave at its ends."""
    k = np.arange(-reach, reach + step / 2, step)
    u = 0.5 * np.pi * np.sinh(k)
    x = 0.5 * (1.0 + np.tanh(u))
    w = 0.5 * step * 0.5 * np.pi * np.cosh(k) / np.cosh(u) ** 2
    keep = (x > 0.0) & (x < 1.0)
    return x[keep], w[keep]


_NODES, _WEIGHTS = _tanh_sinh()


def _contact_legs(kappa, v0, separation: str):
    """Dimensionless contact time t̃ of impacts (kappa, v0) that separate: the energy integral
    dt̃ = (dα̃/ds)·ds/|v|, |v| = sqrt(2(Ũ(s_max) − Ũ(s))), over loading (s_contact to s_max) and
    unloading (s_max to s_sep).

    On each leg s = lo + (s_max − lo)·sin²θ: the 1/sqrt(s_max − s) end becomes smooth, and so does
    the lower end of a slow pull-off rebound, which nearly stops at s_c; the tanh–sinh rule in θ
    then converges to rounding with a fixed set of nodes, for every impact at once."""
    s_max = max_compression_s(kappa, v0)[..., None]
    k = kappa[..., None]
    theta = 0.5 * np.pi * _NODES
    total = 0.0
    for lo in (branch.point("contact", k), branch.point(separation, k)):
        width = s_max - lo
        s = lo + width * np.sin(theta) ** 2
        integrand = branch.approach_slope(s, k) / np.sqrt(
            2.0 * _potential_drop_over_gap(s, s_max, k)
        )
        # ds/sqrt(s_max − s) = 2·sqrt(s_max − lo)·sinθ dθ, and dθ = (π/2)·dx
        total = total + np.sqrt(width[..., 0]) * np.pi * ((integrand * np.sin(theta)) @ _WEIGHTS)
    return total


@overload
def contact_time(pair: Pair, v_impact: float, separation: str = ...) -> float: ...
@overload
def contact_time(
    pair: Pair, v_impact: np.ndarray | Sequence[float], separation: str = ...
) -> np.ndarray: ...
def contact_time(
    pair: Pair, v_impact: npt.ArrayLike, separation: str = "alpha_s"
) -> float | np.ndarray:
    """Duration of contact from alpha = 0 to separation [s], by quadrature of the energy integral
    dt = dalpha/|alpha'| along the branch; inf where the pair sticks. Independent of any ODE solver:
    used to check the time-domain integration. A float for a scalar speed, else an array; the whole
    sweep is computed at once (:func:`_contact_legs`)."""
    separation_rule(separation)
    scalar = np.ndim(v_impact) == 0
    v = impact_speeds(pair, v_impact)
    out = np.full(v.shape, np.inf)
    rebound = v > sticking_velocity(pair, separation)
    fast = v[rebound]
    sc = impact_scales(pair.R_eff, pair.E_eff, pair.m_eff, pair.gamma, fast)
    legs = [
        _contact_legs(
            sc.kappa[i : i + _BLOCK], fast[i : i + _BLOCK] / sc.V[i : i + _BLOCK], separation
        )
        for i in range(0, fast.size, _BLOCK)
    ]  # blocks bound the (impacts × nodes) arrays' memory
    if legs:
        out[rebound] = np.concatenate(legs) * sc.T
    return float(out[0]) if scalar else out


_BLOCK = 128


def hertz_contact_time(pair: Pair, v_impact: float) -> float:
    """Hertz contact duration 2.9432·alpha_max/v with alpha_max = (15m*v²/(16E*sqrt(R*)))^(2/5) [s].
    The constant is 0.8·B(2/5, 1/2) from the energy integral."""
    v = check.real("v_impact", v_impact, low=0.0)
    alpha_max = (15.0 * pair.m_eff * v**2 / (16.0 * pair.E_eff * np.sqrt(pair.R_eff))) ** 0.4
    beta = math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)
    return float(0.8 * beta * alpha_max / v)


def impact_speeds(pair: Pair, v_impact: npt.ArrayLike, field: str = "v_impact") -> np.ndarray:
    """``v_impact`` as a 1-D float array of speeds the pair's scales can represent, or InputError
    naming the first one outside them (:func:`check_representable`)."""
    if not isinstance(pair, Pair):
        raise check.InputError(f"pair = {pair!r} is not a Pair")
    v = np.atleast_1d(check.real_array(field, v_impact, low=0.0))
    if v.ndim != 1:
        raise check.InputError(
            f"{field} must be a scalar or a 1-D sequence of speeds, got shape {v.shape}"
        )
    check_representable(v, np.array([[pair.R_eff, pair.E_eff, pair.m_eff, pair.gamma]]), field)
    return v


def check_representable(
    v: np.ndarray, properties: np.ndarray, field: str = "v_impact", ok: np.ndarray | None = None
) -> None:
    """Raise InputError naming the first speed whose scales would under- or overflow
    (:func:`dynamics.physics.scaling.representable`, or ``ok`` where the caller has it) for its
    pair's R*, E*, m*, gamma (rows of ``properties``, one per speed or one for all), with the pair's
    valid range."""
    R, E, m, gamma = properties.T
    ok = representable(R, E, m, gamma, v) if ok is None else ok
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0])
        low, high = speed_range(*properties[min(i, len(properties) - 1)])
        name = f"{field}[{i}]" if v.size > 1 else field
        raise check.InputError(
            f"{name} = {v[i]:.6g} m/s is out of range for this pair: its scales would under- or "
            f"overflow; valid range: [{low:.6g}, {high:.6g}] m/s"
        )


def impact_outcomes(
    pair: Pair, v_impact: npt.ArrayLike, separation: str = "alpha_s"
) -> ImpactOutcomes:
    """Closed-form outcome of impacts at speeds ``v_impact`` (no time integration): e_n and the
    rebound speed (8.122), whether the pair sticks, the energy lost (Ws for a rebound, the whole
    impact energy for a stuck pair), and the state at maximum compression from the energy
    balance: an :class:`~dynamics.physics.results.ImpactOutcomes` (attributes, or a dict of arrays).
    """
    v = impact_speeds(pair, v_impact)
    e_n = restitution(pair, v, separation)
    sc = impact_scales(pair.R_eff, pair.E_eff, pair.m_eff, pair.gamma, v)
    s_max = max_compression_s(sc.kappa, v / sc.V)
    kinetic = 0.5 * pair.m_eff * v**2
    return ImpactOutcomes(
        v_impact=v,
        e_n=e_n,
        v_rebound=e_n * v,
        stuck=e_n == 0.0,
        energy_loss=np.where(e_n > 0.0, work_of_separation(pair, separation), kinetic),
        kinetic_energy=kinetic,
        alpha_max=sc.alpha0 * branch.approach(s_max, sc.kappa),
        force_max=sc.F0 * branch.force(s_max, sc.kappa),
        a_max=sc.A * s_max**2,
    )


def _turning_points(kappa: float, v0: float, separation: str) -> tuple[float, float]:
    """s at the two turning points of a bound pair: in tension (between s_sep and s_contact) and at
    maximum compression."""
    s_contact = branch.point("contact", kappa)
    level = branch.potential(s_contact, kappa) + 0.5 * v0 * v0
    s_sep = branch.point(separation_rule(separation), kappa)
    from scipy import optimize  # (~0.4 s to import; only the bound pair's period needs it)

    low = optimize.brentq(
        lambda s: branch.potential(s, kappa) - level, s_sep, s_contact, xtol=1e-300, rtol=1e-15
    )
    return low, float(max_compression_s(kappa, v0))


def oscillation_period(kappa: float, v0: float, separation: str = "alpha_s") -> tuple[float, float]:
    """Period of a bound pair in the solver's time tau and in dimensionless time t̃, by quadrature.

    Between the turning points v² = 2(E − Ũ(s)) = 2(s − low)(high − s)·g(s), where g is Ũ(s) − E
    divided by (s − low)(s − high) (polynomial division, no cancellation), so dτ = ds/|v| and
    dt̃ = (dα̃/ds)·dτ integrate with quad's (s − low)^(-1/2)(high − s)^(-1/2) weight."""
    from scipy import integrate  # (~0.5 s to import; only the quadratures need it)

    low, high = _turning_points(kappa, v0, separation)
    energy = branch.potential(high, kappa)
    coefficients = np.array(
        [8 / 15, 0, 0, -8 / 3 * kappa, 0, 0, 2 * kappa**2, 0, 0, 0, -energy]
    )  # Ũ(s) − E
    quotient, _ = np.polydiv(coefficients, np.poly([low, high]))

    def period(weight):
        f = lambda s: weight(s) / np.sqrt(2.0 * np.polyval(quotient, s))
        value, _ = integrate.quad(
            f, low, high, weight="alg", wvar=(-0.5, -0.5), epsabs=0.0, epsrel=1e-12, limit=200
        )
        return 2.0 * value

    return period(lambda s: 1.0), period(lambda s: branch.approach_slope(s, kappa))
