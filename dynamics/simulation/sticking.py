"""The critical sticking velocity with damping, by a root search on the integrated outcome.

Without damping v_s has a closed form, ½m*·v_s² = Ws (8.119–8.120,
:func:`dynamics.physics.jkr.sticking_velocity`). With damping the pair loses W_damping as well,
which depends on the whole path, so v_s is where the integrated impact turns from bound to
rebounding. Since W_damping ≥ 0, a pair that sticks without damping sticks with it (it cannot climb
to the separation point with less than Ws), so the elastic v_s is a lower bracket; the upper one is
found by doubling."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypedDict, Unpack

import numpy as np
from numpy.typing import ArrayLike

from ..numerics.settings import DEFAULTS
from ..numerics.status import Status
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
    returned.

    A pair that sticks at every speed the search tries has no sticking velocity: InputError, also
    where the next speed's integration reaches max_steps (a contact damped past critical creeps
    towards equilibrium, in steps bounded by the damping rate; the message says to raise
    max_steps). IntegrationError where the integration contradicts the search's lower bound (a
    rebound below the elastic v_s; the message says whether tighter tolerances can help) or
    cannot decide a speed inside the bracket."""
    damping = as_damping(damping)
    jkr.separation_rule(separation)
    if not (isinstance(xtol, float) and 1e-15 <= xtol <= 1e-2):
        raise InputError(f"xtol = {xtol!r} is not valid; valid range: a float in [1e-15, 1e-2]")
    elastic = float(jkr.sticking_velocity(pair, separation))
    if damping.model == "none" or elastic == 0.0:
        return elastic

    search = _Search(pair, damping, separation, solver)
    lo, hi = search.bracket(elastic)
    return search.bisect(lo, hi, xtol)


@dataclass(frozen=True)
class _Search:
    """The root search of :func:`damped_sticking_velocity` on the integrated outcome of one
    pair, damping, rule and solver options."""

    pair: Pair
    damping: Damping
    separation: str
    solver: SolverOptions

    def outcome(self, v: float) -> str:
        return _outcome(self.pair, v, self.separation, self.damping, self.solver)

    def setting(self, key: str):
        """A solver setting as the integration uses it (given, or the default), for messages."""
        return self.solver.get(key, DEFAULTS[key])

    def bracket(self, elastic: float) -> tuple[float, float]:
        """Speeds where the pair sticks and rebounds: just below ``elastic`` (damping only takes
        energy away, so the pair must stick there, which checks the integration before the search
        relies on it) and the first of its doublings that rebounds. InputError where none is
        found: every speed tried sticks, up to the last doubling or to one that cannot be
        integrated within max_steps (an overdamped contact creeps)."""
        lo, hi = elastic * (1.0 - BELOW), 2.0 * elastic
        first = self.outcome(lo)
        if first == OUT_OF_STEPS:
            raise InputError(_creeps(self.pair, self.damping, lo, None, self.setting("max_steps")))
        if first == REBOUND:
            raise IntegrationError(
                _rebound_below(
                    self.pair, self.damping, lo, elastic, self.setting("rtol"), self.setting("atol")
                )
            )
        for _ in range(MAX_DOUBLINGS):
            found = self.outcome(hi)
            if found == OUT_OF_STEPS:  # every speed so far stuck; the next cannot be integrated
                raise InputError(
                    _creeps(self.pair, self.damping, hi, lo, self.setting("max_steps"))
                )
            if found == REBOUND:
                return lo, hi
            lo, hi = hi, 2.0 * hi
        raise InputError(
            f"{self.pair} sticks at every speed up to {hi:.6g} m/s with {self.damping}: "
            "no sticking velocity found"
        )

    def bisect(self, lo: float, hi: float, xtol: float) -> float:
        """The speed between ``lo`` (sticks) and ``hi`` (rebounds) where the outcome turns, to a
        relative bracket width ``xtol``."""
        while hi - lo > xtol * hi:
            mid = 0.5 * (lo + hi)
            found = self.outcome(mid)
            if found == OUT_OF_STEPS:
                raise IntegrationError(
                    f"{self.pair} with {self.damping}: the impact at {mid:.9g} m/s, between one "
                    f"that sticks ({lo:.9g} m/s) and one that rebounds ({hi:.9g} m/s), "
                    f"{_stalled(self.setting('max_steps'))}: raise max_steps"
                )
            if found == STUCK:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)


#: What :func:`_outcome` says of one integrated impact.
STUCK, REBOUND, OUT_OF_STEPS = "stuck", "rebound", Status.out_of_steps.name
#: Tolerances at or below this keep the integration's energy error (of the order of rtol,
#: docs/numerics.md) far inside the search's margin at its lower bound (2·BELOW of the impact's
#: kinetic energy): a rebound there is then not a matter of tolerances.
ACCURATE = 1e-8


def _stalled(max_steps: int) -> str:
    return f"reached max_steps = {max_steps} before the contact ended"


def _outcome(pair: Pair, v: float, separation: str, damping: Damping, solver: SolverOptions) -> str:
    """STUCK or REBOUND for the integrated impact at ``v``; OUT_OF_STEPS where a solve reached
    max_steps (the search says what that means where it happens). Any other failure raises the
    error :func:`dynamics.simulation.impact.simulate_impact` raises for it."""
    result = simulate_impacts(
        pair, [v], separation=separation, damping=damping, throw=False, **solver
    )
    status = str(np.asarray(result.status)[0])
    if status == Status.ok.name:
        return STUCK if bool(np.asarray(result.stuck)[0]) else REBOUND
    if status == OUT_OF_STEPS:
        return OUT_OF_STEPS
    simulate_impact(pair, v, separation=separation, damping=damping, **solver)  # raises for it
    raise IntegrationError(f"the impact at {v:.9g} m/s failed: {status}")  # (it did not raise)


def _creeps(
    pair: Pair, damping: Damping, v: float, stuck_up_to: float | None, max_steps: int
) -> str:
    """Why no sticking velocity was found: the impact at ``v`` ran out of steps, every one tried
    below it (up to ``stuck_up_to``, if any) having stuck."""
    tried = (
        f"it sticks at every speed tried up to {stuck_up_to:.6g} m/s, and "
        if stuck_up_to is not None
        else ""
    )
    return (
        f"no sticking velocity found for {pair} with {damping}: {tried}the impact at "
        f"{v:.6g} m/s {_stalled(max_steps)}. Damped this strongly the contact creeps towards "
        "equilibrium (overdamped), and an explicit solver's steps are bounded by the damping "
        "rate whatever rtol/atol: raise max_steps to search faster impacts, or lower eta_n"
    )


def _rebound_below(
    pair: Pair, damping: Damping, v: float, elastic: float, rtol: float, atol: float
) -> str:
    """Why the search cannot start: the impact at ``v``, below the elastic sticking velocity
    ``elastic``, rebounded; what to change depends on the tolerances it ran at."""
    text = (
        f"{pair} rebounds at {v:.9g} m/s with {damping}, below the elastic sticking velocity "
        f"{elastic:.9g} m/s, which damping can only raise"
    )
    tolerances = f"rtol = {rtol:g}, atol = {atol:g}"
    if max(rtol, atol) > ACCURATE:
        return f"{text}: the integration is not accurate enough at {tolerances}; tighten them"
    return (
        f"{text}. At {tolerances} the integration's energy error is far below the margin there "
        f"({2 * BELOW:g} of the kinetic energy), so tighter tolerances would not change it: "
        "this pair and damping are outside what the search assumes; please report them"
    )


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
