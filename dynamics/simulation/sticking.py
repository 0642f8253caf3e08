"""The critical sticking velocity with damping, by a root search on the integrated outcome.

Without damping v_s has a closed form, ½m*·v_s² = Ws (8.119–8.120,
:func:`dynamics.physics.jkr.sticking_velocity`). With damping the pair loses W_damping as well,
which depends on the whole path, so v_s is where the integrated impact turns from bound to
rebounding. Since W_damping ≥ 0, a pair that sticks without damping sticks with it (it cannot climb
to the separation point with less than Ws), so the elastic v_s is a lower bracket; the upper one is
found by doubling."""

from __future__ import annotations

from typing import TypedDict, Unpack

import numpy as np
from numpy.typing import ArrayLike

from ..physics import jkr
from ..physics.bodies import Pair
from ..physics.damping import Damping, as_damping
from ..physics.results import IntegrationError
from ..physics.validation import InputError
from .impact import simulate_impact, simulate_impacts

#: The search starts this far below the elastic sticking velocity, where the pair must stick.
BELOW = 1e-6
#: Doublings of the elastic v_s tried for a rebound before giving up.
MAX_DOUBLINGS = 60


class SolverOptions(TypedDict, total=False):
    """The integration keywords of :func:`dynamics.simulation.impact.simulate_impact` passed on
    here."""

    rtol: float
    atol: float
    solver: str
    max_steps: int


def sticking_velocity(
    pair: Pair,
    separation: str = "alpha_s",
    *,
    damping: Damping | None = None,
    **solver: Unpack[SolverOptions],
) -> float:
    """v_s with ½m*v_s² = Ws (8.119) [m/s]; impacts slower than this stick. With ``damping``
    (:class:`dynamics.Damping`), the damped sticking velocity, found by a root search on the
    integrated outcome (:func:`damped_sticking_velocity`, which takes the ``solver`` options);
    there is no closed form then."""
    if damping is None:
        if solver:
            raise InputError(f"{sorted(solver)} are options of the damped search; give damping")
        return jkr.sticking_velocity(pair, separation)
    return damped_sticking_velocity(pair, damping, separation, **solver)


def damped_sticking_velocity(
    pair: Pair,
    damping: Damping | None = None,
    separation: str = "alpha_s",
    *,
    xtol: float = 1e-12,
    **solver: Unpack[SolverOptions],
) -> float:
    """The speed [m/s] below which an impact of ``pair`` sticks, with ``damping`` (LAMMPS's
    models, :class:`dynamics.physics.damping.Damping`), for the separation rule ``separation``.

    Bisection on the integrated outcome (stuck or not) to a relative bracket width ``xtol``; the
    answer is as accurate as the integration at the speeds it tries (``solver``: the keyword
    arguments rtol, atol, solver, max_steps of :func:`dynamics.simulation.impact.simulate_impact`).
    With no damping, and for a Hertz pair (gamma = 0, nothing to stick with), the closed form is
    returned."""
    damping = as_damping(damping)
    jkr.separation_rule(separation)
    if not (isinstance(xtol, float) and 1e-15 <= xtol <= 1e-2):
        raise InputError(f"xtol = {xtol!r} is not valid; valid range: a float in [1e-15, 1e-2]")
    elastic = float(jkr.sticking_velocity(pair, separation))
    if damping.model == "none" or elastic == 0.0:
        return elastic

    def sticks(v: float) -> bool:
        outcome = simulate_impact(pair, v, separation=separation, damping=damping, **solver)
        return bool(outcome.stuck)

    # Damping only takes energy away, so the elastic v_s is a lower bound: just below it the pair
    # must stick, which checks the integration before the search relies on it.
    lo, hi = elastic * (1.0 - BELOW), 2.0 * elastic
    if not sticks(lo):
        raise IntegrationError(
            f"{pair} rebounds at {lo:.9g} m/s with {damping}, below the elastic sticking "
            f"velocity {elastic:.9g} m/s, which damping can only raise: tighten rtol/atol"
        )
    for _ in range(MAX_DOUBLINGS):
        if not sticks(hi):
            break
        lo, hi = hi, 2.0 * hi
    else:
        raise InputError(
            f"{pair} sticks at every speed up to {hi:.6g} m/s with {damping}: "
            "no sticking velocity found"
        )
    while hi - lo > xtol * hi:
        mid = 0.5 * (lo + hi)
        if sticks(mid):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def restitution_curves(
    pair: Pair,
    dampings: dict[str, Damping],
    speeds: ArrayLike,
    separation: str = "alpha_s",
    **solver: Unpack[SolverOptions],
) -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    """label -> (speeds [m/s], integrated e_n, sticking velocity) for each Damping of
    ``dampings`` (label -> Damping), for :func:`dynamics.app.figures.restitution_with_damping`."""
    v = np.asarray(speeds, dtype=np.float64)
    out = {}
    for label, d in dampings.items():
        e_n = np.asarray(simulate_impacts(pair, v, separation=separation, damping=d, **solver).e_n)
        out[label] = (v, e_n, damped_sticking_velocity(pair, d, separation, **solver))
    return out
