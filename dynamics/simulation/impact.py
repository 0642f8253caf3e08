"""Head-on impacts in time: the public simulation API.

``simulate_impact`` and ``simulate_impacts`` integrate m*·alpha'' = −Fn(alpha) through the three
phases of an impact:

* approach: force-free flight from alpha = −gap (no force acts before the surfaces touch);
* contact: from alpha = 0, where contact forms and the force jumps to −(8/9)·Fc (point A of
  Fig. 8.21), along the stable JKR branch to separation or, for a bound pair, to its first turning
  point in tension (integrated by :mod:`dynamics.numerics.integrator`);
* separated: force-free flight at the rebound velocity.

The free flights are solved exactly (alpha is linear in t: the solution of a force-free ODE, no
approximation), so no solver time is spent on them; the contact phase and its events are
integrated. The rebound velocity, the energy loss and every reported state come from the
integrated state; the closed form (:mod:`dynamics.physics.jkr`) sits beside them only for
comparison, computed from the pair outside the compiled program. Scaling, integration and the
outcome run as one compiled program (:mod:`dynamics.numerics.program`, run by
:mod:`dynamics.engine.executor`); this module checks the inputs and builds the results."""

from __future__ import annotations

import functools
import sys
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from types import ModuleType
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import numpy.typing as npt

from ..engine import distributed, executor, runtime
from ..numerics import program
from ..numerics.settings import (
    DEFAULT_ATOL,
    DEFAULT_MAX_STEPS,
    DEFAULT_RTOL,
    DEFAULT_SOLVER,
    Settings,
    check_field,
)
from ..numerics.status import Status, message
from ..physics import branch, floats, jkr, regime
from ..physics import validation as check
from ..physics.bodies import Pair
from ..physics.damping import Damping, as_damping
from ..physics.results import ImpactResult, IntegrationError, Trajectory, Value
from ..physics.scaling import NORMAL, Scales, impact_scales

if TYPE_CHECKING:
    from distributed import Client

__all__ = [
    "simulate_impact",
    "simulate_impacts",
    "ImpactResult",
    "IntegrationError",
    "Trajectory",
    "bound_oscillation",
]


def simulate_impact(
    pair: Pair,
    v_impact: float,
    *,
    gap: float = 0.0,
    separation: str = "alpha_s",
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    solver: str = DEFAULT_SOLVER,
    trajectory: bool = False,
    samples: int = 400,
    max_steps: int = DEFAULT_MAX_STEPS,
    damping: Damping | None = None,
) -> ImpactResult:
    """Integrate one head-on impact of ``pair`` at approach speed ``v_impact`` [m/s].

    Args:
        gap: initial surface gap [m] ≥ 0; the approach over it is exact free flight.
        separation: ``"alpha_s"`` (seed, Thornton & Ning) or ``"pull_off"`` (Fn = −Fc, LAMMPS).
        rtol, atol: solver tolerances on the dimensionless state (all of order one).
        solver: one of ``"Tsit5"``, ``"Dopri5"``, ``"Dopri8"``.
        trajectory: also return the time history (``samples`` points per contact phase).
        max_steps: step limit of each solve; reaching it raises :class:`IntegrationError`.
        damping: normal damping in contact (:class:`dynamics.physics.damping.Damping`, LAMMPS's
        models);
            None for none.

    Returns:
        An :class:`ImpactResult` with float fields.
    """
    if not isinstance(pair, Pair):
        raise check.InputError(f"pair = {pair!r} is not a Pair")
    v = check.real("v_impact", v_impact, low=0.0)
    return _simulate(
        [pair],
        np.array([v]),
        gap,
        separation,
        rtol,
        atol,
        solver,
        trajectory,
        samples,
        max_steps,
        single=True,
        damping=damping,
    )


def simulate_impacts(
    pairs: Pair | Sequence[Pair],
    v_impact: npt.ArrayLike,
    *,
    gap: float = 0.0,
    separation: str = "alpha_s",
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    solver: str = DEFAULT_SOLVER,
    trajectory: bool = False,
    samples: int = 400,
    max_steps: int = DEFAULT_MAX_STEPS,
    progress: bool = False,
    damping: Damping | None = None,
    client: Client | None = None,
    throw: bool = True,
) -> ImpactResult:
    """Many impacts in one compiled, vectorised call; the numbers of :func:`simulate_impact`
    (bit for bit up to ``executor.ONE_BY_ONE`` impacts, which run one a call through its program;
    to the solver's tolerance beyond, where a vectorised program rounds differently).

    ``pairs`` is one pair or a sequence; ``v_impact`` a 1-D array of speeds [m/s]. One pair with
    many speeds, many pairs at one speed, or equal-length sequences of both. Other arguments as
    for :func:`simulate_impact`; ``progress`` says on stderr when a program is compiled and shows a
    progress bar over the chunks of a long batch. ``client``, a ``dask.distributed.Client``, runs
    the program's chunks on its cluster (:mod:`dynamics.engine.distributed`): the same numbers.

    ``throw``: with True (the default) a failed impact raises :class:`IntegrationError` (or
    :class:`~dynamics.InputError` for a speed whose scales under- or overflow), naming the first;
    with False the whole batch is returned, each impact's outcome in ``status`` (the names of
    :class:`dynamics.numerics.status.Status`: "ok", "out_of_steps", ...), and the integrated
    fields of a failed impact NaN.
    """
    pair_list, v = _broadcast_inputs(pairs, v_impact)
    return _simulate(
        pair_list,
        v,
        gap,
        separation,
        rtol,
        atol,
        solver,
        trajectory,
        samples,
        max_steps,
        progress,
        damping=damping,
        client=client,
        throw=throw,
    )


def _simulate(
    pair_list: list[Pair],
    v: np.ndarray,
    gap,
    separation,
    rtol,
    atol,
    solver,
    trajectory,
    samples,
    max_steps,
    progress: bool = False,
    single: bool = False,
    damping: Damping | None = None,
    client: Client | None = None,
    throw: bool = True,
) -> ImpactResult:
    """The impacts of checked pairs at checked speeds: a batch result, or with ``single`` the
    result of the one impact (float fields)."""
    gap = check.real("gap", gap, low=0.0, low_open=False)
    _check_approach_time(gap, v)
    jkr.separation_rule(separation)
    damping = as_damping(damping)
    if not isinstance(trajectory, bool):
        raise check.InputError(f"trajectory = {trajectory!r} is not valid; give True or False")
    if trajectory and (isinstance(samples, bool) or not isinstance(samples, int) or samples < 2):
        raise check.InputError(
            f"samples = {samples!r} is not valid for a trajectory; valid range: integer ≥ 2"
        )
    settings = _settings(
        solver,
        rtol,
        atol,
        max_steps,
        samples if trajectory else 0,
        separation=separation,
        damping=damping.model,
    )

    # the pairs' facts once per distinct pair (a sweep of one pair has one), then per impact
    distinct = {id(p): p for p in pair_list}
    facts = [_pair_facts(p, separation) for p in distinct.values()]
    if single:  # floats: the checks below take them with xp=floats (dynamics.physics.floats)
        R_eff, E_eff, m_eff, gamma, Ws, v_stick, zeta, regime_of = facts[0]
        properties = np.array([facts[0][:4]])
        regimes = [regime_of]
        speed: float | np.ndarray = float(v[0])
        xp: ModuleType = floats
    else:
        if len(distinct) == 1:
            which = np.zeros(v.size, dtype=np.intp)
        else:
            slot = {key: i for i, key in enumerate(distinct)}
            which = np.array([slot[id(p)] for p in pair_list])
        numbers = np.array([f[:-1] for f in facts])[which]  # R*, E*, m*, gamma, Ws, v_s, zeta
        properties = numbers[:, :4]
        Ws, v_stick, zeta = np.ascontiguousarray(numbers[:, 4:].T)  # fields of their own, not views
        R_eff, E_eff, m_eff, gamma = properties.T
        regimes = [f[-1] for f in facts]
        regime_of = np.array(regimes)[which] if len(regimes) > 1 else np.full(v.size, regimes[0])
        speed, xp = v, np
    inputs = program.pack(
        len(pair_list),
        R_eff=R_eff,
        E_eff=E_eff,
        m_eff=m_eff,
        gamma=gamma,
        v_impact=speed,
        gap=gap,
        eta_n=damping.eta_n,
    )
    timing = {"compile": 0.0, "run": 0.0}
    notify = _tell_stderr if progress else None
    remote = None if client is None else distributed.remote(client, settings, timing)
    rows, dense = executor.run(
        inputs, settings, progress=progress, timing=timing, notify=notify, remote=remote
    )
    codes = program.column(rows, "status")
    if throw and codes.any():  # one test for the common case
        _raise_for_status(codes, v, properties, pair_list, settings, damping)
    integrated = rows[:, : len(program.RESULTS)]
    if single:  # floats (tolist: one conversion for the row)
        values = dict(zip(program.RESULTS, integrated[0].tolist()))
        values["steps"] = int(values["steps"])
    else:
        values = dict(zip(program.RESULTS, np.ascontiguousarray(integrated.T)))
        values["steps"] = values["steps"].astype(np.int64)
    values.update(closed_form_beside(speed, values, Ws, v_stick, xp))
    damped = damping.model != "none"
    budget = energy_budget(values, speed, _scales_of(rows, single), settings, damped, xp)
    lost = xp.logical_not(budget.closes)  # NaN counts as lost
    if throw and xp.any(lost):
        _raise_for(np.atleast_1d(lost), v, pair_list, lambda i: budget.why(i, settings))
    values["status"] = "ok" if single else _statuses(codes, lost, values)
    if "DMT" in regimes:
        dmt, zetas = np.atleast_1d(regime_of) == "DMT", np.atleast_1d(zeta)
        i = int(np.flatnonzero(dmt)[0])
        warnings.warn(
            f"{np.sum(dmt)} of {len(pair_list)} pairs are in the DMT regime (first: index {i}, "
            f"zeta = {zetas[i]:.3g}), where the JKR model integrated here does not hold",
            regime.DMTRegimeWarning,
            stacklevel=3,
        )
    values.update(v_impact=speed, stuck=values["stuck"] != 0.0, zeta=zeta, regime=regime_of)
    result = ImpactResult(
        separation=separation, timing=timing, damping=damping.model, eta_n=damping.eta_n, **values
    )
    if dense is not None:
        scales = [
            Scales(**dict(zip(program.SCALES, row)))
            for row in zip(*(program.column(rows, name).tolist() for name in program.SCALES))
        ]
        traced = [
            _trajectory(result if single else result[i], dense[i], scales[i], properties[i, 2], gap)
            for i in range(rows.shape[0])
        ]
        result = replace(result, trajectory=traced[0] if single else tuple(traced))
    return result


def _statuses(codes: np.ndarray, lost: np.ndarray, values: dict) -> np.ndarray:
    """The name of each impact's :class:`~dynamics.numerics.status.Status` (the program's, or
    ``energy_not_conserved`` where the energy check beside it failed); the integrated fields of
    every failed impact (``values``, changed in place) become NaN: they are no result."""
    codes = codes.astype(np.int64)
    codes[lost & (codes == Status.ok)] = Status.energy_not_conserved
    failed = codes != Status.ok
    if failed.any():
        for name in INTEGRATED:
            values[name] = np.where(failed, np.nan, values[name])
    return np.array([Status(c).name for c in codes]) if failed.any() else np.full(codes.size, "ok")


#: The float fields that come from the integration: NaN for a failed impact (throw=False).
INTEGRATED = tuple(
    name for name in program.RESULTS if name not in ("stuck", "steps", "kinetic_energy")
) + ("de_n", "dW")


@functools.lru_cache(
    maxsize=4096
)  # a pair is immutable; a sweep asks for the same facts at each call
def _pair_facts(pair: Pair, separation: str) -> tuple:
    """R*, E*, m*, gamma, Ws and v_s of the rule, the transition parameter zeta (floats) and the
    regime."""
    c = jkr.jkr_constants(pair)
    numbers = (
        pair.R_eff,
        pair.E_eff,
        pair.m_eff,
        pair.gamma,
        c.work_of_separation(separation),
        c.sticking_velocity(separation),
        regime.transition_parameter(pair),
    )
    return (*map(float, numbers), regime.regime(pair))  # floats: a single impact's fields


def closed_form_beside(
    v: np.ndarray | float,
    integrated: dict,
    Ws: np.ndarray | float,
    v_stick: np.ndarray | float,
    xp: ModuleType = np,
) -> dict:
    """The closed form set beside integrated impacts at speeds ``v``, from their pairs' work of
    separation ``Ws`` and sticking velocity ``v_stick`` (JKR 1971; Thornton & Ning 1998): ``Ws``,
    ``v_stick``, ``e_n_closed`` = [1 − (v_s/v)²]^½ (8.122), ``de_n`` = e_n − e_n_closed and, for
    rebounds, ``dW`` = energy_loss − Ws; ``integrated`` holds the program's e_n, stuck and
    energy_loss; ``xp``: numpy for arrays, :mod:`dynamics.physics.floats` for one impact's floats.
    """
    e_n_closed = jkr.restitution_at(v, v_stick, xp)
    separated = integrated["stuck"] == 0.0
    return dict(
        Ws=Ws,
        v_stick=v_stick,
        e_n_closed=e_n_closed,
        de_n=integrated["e_n"] - e_n_closed,
        dW=xp.where(separated, integrated["energy_loss"] - Ws, 0.0),
    )


def _tell_stderr(message: str) -> None:
    from tqdm import tqdm  # (~40 ms to import: only for progress=True)

    tqdm.write(f"jkr-impact: {message} ...", file=sys.stderr)  # above any progress bar on stderr


#: The energy budget's cap: no residual passes this fraction of the impact's energy max(KE, Ws),
#: whatever its steps admit (the FMU's cap too, docs/fmu.md, Energy budget).
ENERGY_ERROR_LIMIT = 0.1
#: How far a residual may pass the energy error that its steps' error control admits (see
#: :func:`energy_budget`): the FMU's margin on its own error estimates (docs/fmu.md), which the
#: admitted error here bounds from above.
ENERGY_MARGIN = 10.0
#: Steps that the error control does not check: each event state is one Newton-found step back from
#: a step end (two events, and with the pull-off rule a second search from the turning point).
EVENT_STEPS = 3
#: Rounding of a budget's terms (KE, Ws, the energy loss): 64 ulp of their magnitudes.
ROUNDING = 64 * float(np.finfo(np.float64).eps)


class Budget(NamedTuple):
    """An impact's energy budget against what its integration admits (:func:`energy_budget`); floats
    for one impact, arrays for a batch. Every energy in J."""

    #: Whether every check holds (False for NaN).
    closes: Value
    #: The largest residual the impact's integration admits: its steps' admitted error, at most
    #: ENERGY_ERROR_LIMIT of max(KE, Ws).
    limit: Value
    #: The larger of |energy_drift| and |energy_residual|.
    residual: Value
    #: Separated with less kinetic energy than the work of separation Ws: impossible.
    escaped: Value
    #: KE·(e_n² − 1): positive where e_n > 1.
    excess: Value
    #: Without damping, KE·|e_n² − e_closed²| (the closed form 8.122 as an energy), else 0.
    closed_form: Value
    kinetic: Value
    impact: Value  # max(KE, Ws)
    steps: Value

    def why(self, i: int, settings: Settings) -> str:
        """Why impact ``i`` failed its budget, and what to change."""
        at = {name: np.atleast_1d(value)[i] for name, value in self._asdict().items()}
        tolerances = f"tighten rtol/atol (now rtol = {settings.rtol:g}, atol = {settings.atol:g})"
        limit = (
            f"{at['limit']:.3g} J ({at['limit'] / at['impact']:.2g} of the impact's energy "
            f"max(KE, Ws): {ENERGY_MARGIN:g}× the error its {int(at['steps'])} steps admit at "
            f"these tolerances, at most {ENERGY_ERROR_LIMIT:g})"
        )
        if at["escaped"]:
            return (
                f"the pair separated with a kinetic energy of {at['kinetic']:.6g} J, below the "
                f"work of separation Ws = {at['impact']:.6g} J (v < v_s): it cannot, so the solver "
                f"lost the energy balance; {tolerances}"
            )
        if not at["residual"] <= at["limit"]:
            what = f"its energy budget is off by {at['residual']:.3g} J"
        elif not at["excess"] <= at["limit"]:
            what = f"e_n > 1 by {at['excess']:.3g} J of rebound energy"
        else:
            what = f"e_n is off the closed form by {at['closed_form']:.3g} J of rebound energy"
        return f"the solver lost the energy balance: {what}, past its limit {limit}; {tolerances}"


def energy_budget(
    values: dict, v: Value, scales: dict, settings: Settings, damped: bool, xp: ModuleType
) -> Budget:
    """Each impact's energy budget, checked against the error its integration admits.

    The contact's equations of motion conserve the first integral I = ½ṽ² + Ũ(s) + W̃ (in units of
    the impact's energy scale, :mod:`dynamics.numerics.integrator`), so to first order the
    integrated residual is the sum over the steps of each step's local error weighed by ∇I (the
    flow carries an error without changing I; Hairer, Lubich & Wanner 2006, IV.1). The step-size
    controller accepts a step only where the RMS norm of its error over its (atol + rtol·|y_i|) is
    at most one, so each component's error is at most √3 of that, and a step changes I by at most
    √3·Σ_i |∂I/∂y_i|·(atol + rtol·|y_i|): ∂I/∂s = F̃·α̃′, at most max(3κ², F̃(s_max))·α̃′(s_max)
    on the branch from s_s to s_max; ∂I/∂ṽ = ṽ, at most the speed at the potential's least
    value, zero load, ṽ_peak² = ṽ0² + 2[Ũ(s_c) − Ũ(s_zero_load)]; ∂I/∂W̃ = 1, with W̃ at most
    ½ṽ_peak²; ∂I/∂t̃ = 0. Over the impact's accepted steps and its EVENT_STEPS that is the error
    its integration admits; the embedded error estimate that the controller holds to the
    tolerance may miss the propagated solution's error outside the asymptotic regime, hence
    ENERGY_MARGIN, and ENERGY_ERROR_LIMIT caps it (ROUNDING of the terms added).

    The budget closes where the residual (both event states, ``energy_drift``, and the end state's
    ``energy_residual``) is within the limit; where no pair separates with KE < Ws, at any
    tolerance; where e_n ≤ 1 to the limit (KE·(e_n² − 1) ≤ limit); and without damping where e_n
    is the closed form's to the limit (KE·|e_n² − e_closed²| ≤ limit: an undamped pair above v_s
    that stays bound, or one that rebounds with another e_n, fails it). ``values``: the result's
    fields, the closed form beside them; ``v``: the speeds; ``scales``: the impact's scales (A,
    kappa, F0, V, energy); ``xp``: numpy, or :mod:`dynamics.physics.floats` for one impact."""
    k, energy = scales["kappa"], scales["energy"]
    kinetic, Ws, e_n = values["kinetic_energy"], values["Ws"], values["e_n"]
    s_max = xp.sqrt(values["a_max"] / scales["A"])
    v0 = v / scales["V"]
    slope = 4.0 * s_max**3 - 2.0 * k  # α̃′(s_max) ≥ α̃′ on the branch beyond s_s
    force_bound = xp.maximum(3.0 * k * k, values["force_max"] / scales["F0"])
    u_drop = branch.potential(branch.point("contact", k), k) - branch.potential(
        branch.point("zero_load", k), k
    )
    v_peak = xp.sqrt(v0 * v0 + 2.0 * u_drop)
    rtol, atol = settings.rtol, settings.atol
    per_step = force_bound * slope * (atol + rtol * s_max) + v_peak * (atol + rtol * v_peak)
    if damped:
        per_step = per_step + atol + rtol * 0.5 * v_peak * v_peak
    admitted = ENERGY_MARGIN * (values["steps"] + EVENT_STEPS) * 3.0**0.5 * per_step * energy
    impact = xp.maximum(kinetic, Ws)
    rounding = ROUNDING * (kinetic + Ws)
    limit = xp.minimum(admitted, ENERGY_ERROR_LIMIT * impact) + rounding
    residual = xp.maximum(xp.abs(values["energy_drift"]), xp.abs(values["energy_residual"]))
    separated = values["stuck"] == 0.0
    escaped = separated & (kinetic < Ws - rounding)
    excess = kinetic * (e_n - 1.0) * (e_n + 1.0)
    closed_form = 0.0 * kinetic
    if not damped:
        e_closed = values["e_n_closed"]
        closed_form = kinetic * xp.abs((e_n - e_closed) * (e_n + e_closed))
    closes = (
        (residual <= limit) & xp.logical_not(escaped) & (excess <= limit) & (closed_form <= limit)
    )
    return Budget(
        closes, limit, residual, escaped, excess, closed_form, kinetic, impact, values["steps"]
    )


def _scales_of(rows: np.ndarray, single: bool) -> dict:
    """The scales the budget needs, from the program's rows: floats for one impact (one
    conversion for the row)."""
    if single:
        row = rows[0].tolist()  # (fancy indexing a row costs ~3x more)
        return {name: row[i] for name, i in zip(_BUDGET_SCALES, _BUDGET_COLUMNS)}
    return {name: rows[:, i] for name, i in zip(_BUDGET_SCALES, _BUDGET_COLUMNS)}


#: The scales of :func:`energy_budget`, and their columns in the program's rows.
_BUDGET_SCALES = ("A", "kappa", "F0", "V", "energy")
_BUDGET_COLUMNS = [program.COLUMNS.index(name) for name in _BUDGET_SCALES]


def _raise_for(failed: np.ndarray, v: np.ndarray, pair_list: list[Pair], why) -> None:
    """Raise IntegrationError naming the first failed impact, if any failed; ``why(i)`` says why
    impact i failed."""
    if failed.any():
        i = int(np.flatnonzero(failed)[0])
        raise IntegrationError(
            f"{np.count_nonzero(failed)} of {v.size} impacts failed (first: index {i}, "
            f"v_impact = {v[i]:.6g} m/s, {pair_list[i]}): {why(i)}"
        )


def _raise_for_status(
    status: np.ndarray,
    v: np.ndarray,
    properties: np.ndarray,
    pair_list: list[Pair],
    settings: Settings,
    damping: Damping,
) -> None:
    """Raise for the impacts whose program did not end ``ok`` (:class:`Status`): InputError for
    speeds whose scales are not representable, else IntegrationError with the reason of the first
    failed impact."""
    unrepresentable = status == Status.not_representable
    if unrepresentable.any():
        jkr.check_representable(v, properties)  # names the speed and its pair's valid range
        i = int(np.flatnonzero(unrepresentable)[0])  # (numpy and XLA disagreeing at the very edge)
        raise check.InputError(
            f"v_impact[{i}] = {v[i]:.6g} m/s is out of range for its pair: its scales under- or "
            "overflow"
        )
    eta_n = damping.eta_n if damping.model != "none" else None
    _raise_for(
        status != Status.ok,
        v,
        pair_list,
        lambda i: message(
            Status(int(status[i])),
            rtol=settings.rtol,
            atol=settings.atol,
            max_steps=settings.max_steps,
            eta_n=eta_n,
        ),
    )


def _check_approach_time(gap: float, v: np.ndarray) -> None:
    """InputError unless the free flight over ``gap`` takes a time within
    :data:`dynamics.physics.scaling.NORMAL` at every speed ``v`` (> 0): every event time of a
    result is that time plus a contact's, and must be a number, not inf. (Plain floats: this runs
    on every call, and most calls have no gap at all.)"""
    if gap == 0.0:
        return
    slowest = float(v[0]) if v.size == 1 else float(np.min(v))
    flight = gap / slowest  # (a float quotient overflows to inf without a warning)
    if not flight <= NORMAL[1]:
        raise check.InputError(
            f"gap = {gap:.6g} m is out of range at v_impact = {slowest:.6g} m/s: the approach "
            f"would take {flight:.3g} s; valid range: gap ≤ {NORMAL[1]:g} s × v_impact "
            f"= {NORMAL[1] * slowest:.6g} m"
        )


def _broadcast_inputs(pairs, v_impact) -> tuple[list[Pair], np.ndarray]:
    pair_list = [pairs] if isinstance(pairs, Pair) else list(pairs)
    for i, p in enumerate(pair_list):
        if not isinstance(p, Pair):
            raise check.InputError(f"pairs[{i}] = {p!r} is not a Pair")
    if not pair_list:
        raise check.InputError("pairs is empty; give at least one Pair")
    v = np.atleast_1d(check.real_array("v_impact", v_impact, low=0.0))
    if v.ndim != 1:
        raise check.InputError(f"v_impact must be a scalar or a 1-D sequence, got shape {v.shape}")
    if len(pair_list) == 1:
        pair_list = pair_list * v.size
    elif v.size == 1:
        v = np.full(len(pair_list), v[0])
    elif v.size != len(pair_list):
        raise check.InputError(
            f"got {len(pair_list)} pairs and {v.size} velocities; give one of either, or equally "
            "many"
        )
    return pair_list, v


def _settings(solver, rtol, atol, max_steps, samples: int, **given) -> Settings:
    """Checked solver settings; ``samples`` (0 for no dense output) is checked by the caller.
    Remembered for hashable arguments (a sweep of single calls checks them once)."""
    try:
        return _checked_settings(solver, rtol, atol, max_steps, samples, **given)
    except TypeError:  # unhashable: check them anyway, which names the bad one
        return _checked_settings.__wrapped__(solver, rtol, atol, max_steps, samples, **given)


@functools.lru_cache(maxsize=256)
def _checked_settings(solver, rtol, atol, max_steps, samples: int, **given) -> Settings:
    given.update(
        (key, check_field(key, value))
        for key, value in (
            ("solver", solver),
            ("rtol", rtol),
            ("atol", atol),
            ("max_steps", max_steps),
        )
    )
    return Settings(samples=samples, **given)


def _trajectory(
    r: ImpactResult, samples: np.ndarray, sc: Scales, m: float, gap: float
) -> Trajectory:
    """Approach flight, the two integrated contact solves (dense output, ``samples`` = (s, v, t̃)),
    and the flight after."""
    k = sc.kappa
    s, vt, tt = samples[:3]
    t_c = r.t_contact + tt * sc.T
    alpha_c = sc.alpha0 * branch.approach(s, k)
    u = sc.energy * (branch.potential(s, k) - branch.potential(branch.point("contact", k), k))
    ke = 0.5 * m * (vt * sc.V) ** 2
    contact = dict(
        t=t_c,
        alpha=alpha_c,
        alpha_dot=vt * sc.V,
        Fn=sc.F0 * branch.force(s, k),
        a=sc.A * s**2,
        kinetic=ke,
        potential=u,
        dissipated=sc.energy * samples[3] if len(samples) > 3 else np.zeros_like(s),
    )
    flight_time = max(float(r.t_contact), 0.25 * float(tt[-1] * sc.T))
    segments = []
    if gap > 0.0:
        segments.append(
            _flight(
                np.linspace(0.0, float(r.t_contact), 50, endpoint=False),
                -gap,
                0.0,
                r.v_impact,
                m,
                0.0,
            )
        )
    segments.append(contact)
    if not r.stuck:
        t_after = r.t_separation + np.linspace(0.0, flight_time, 50)[1:]
        segments.append(
            _flight(t_after, r.alpha_end, r.t_separation, -r.v_rebound, m, r.energy_loss)
        )
    return Trajectory(**{key: np.concatenate([seg[key] for seg in segments]) for key in contact})


def _flight(t, alpha_start, t_start, velocity, m, dissipated) -> dict[str, np.ndarray]:
    """Force-free flight: alpha linear in t, no contact."""
    zeros = np.zeros_like(t)
    return dict(
        t=t,
        alpha=alpha_start + velocity * (t - t_start),
        alpha_dot=zeros + velocity,
        Fn=zeros,
        a=zeros,
        kinetic=zeros + 0.5 * m * velocity**2,
        potential=zeros,
        dissipated=zeros + dissipated,
    )


@dataclass(frozen=True)
class BoundOscillation:
    """A stuck pair integrated for many periods on the branch (no damping: it never stops)."""

    periods: float  # elapsed time over the oscillation period (by quadrature)
    period: float  # [s]
    energy_drift: float  # [J], the first integral at the end minus at contact
    kinetic_energy: float  # [J], at impact
    steps: int


def bound_oscillation(
    pair: Pair,
    v_impact: float,
    periods: int = 10_000,
    *,
    separation: str = "alpha_s",
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    solver: str = DEFAULT_SOLVER,
) -> BoundOscillation:
    """Integrate a pair that sticks (v_impact < v_s) for ``periods`` oscillations between its two
    turning points, to see that the integration keeps its energy over long times."""
    v = check.real("v_impact", v_impact, low=0.0)
    if isinstance(periods, bool) or not isinstance(periods, int) or periods < 1:
        raise check.InputError(f"periods = {periods!r} is not valid; valid range: integer ≥ 1")
    if v >= jkr.sticking_velocity(pair, separation):
        raise check.InputError(
            f"v_impact = {v:.6g} m/s is not below v_s = "
            f"{jkr.sticking_velocity(pair, separation):.6g} m/s: the pair does not stick"
        )
    sc = impact_scales(pair.R_eff, pair.E_eff, pair.m_eff, pair.gamma, v)
    k, v0 = float(sc.kappa), v / float(sc.V)
    period_tau, period_t = jkr.oscillation_period(k, v0, separation)
    # no dense output: a solve's memory does not grow with its steps, so this may pass MAX_STEPS
    settings = _settings(solver, rtol, atol, DEFAULT_MAX_STEPS, 0)._replace(
        max_steps=max(4096, 200 * periods)
    )
    with runtime.float64():
        from ..numerics.integrator import (
            free_oscillation,  # diffrax only when a program is traced (dynamics.numerics.settings)
        )

        y, steps, ok = free_oscillation(k, v0, periods * period_tau, settings)
        y = np.asarray(y)
    if not bool(ok):
        raise IntegrationError(f"the solver failed within {settings.max_steps} steps")
    start = 0.5 * v0**2 + branch.potential(branch.point("contact", k), k)
    drift = float(sc.energy) * (0.5 * float(y[1]) ** 2 + branch.potential(float(y[0]), k) - start)
    return BoundOscillation(
        periods=float(y[2]) / period_t,
        period=period_t * float(sc.T),
        energy_drift=drift,
        kinetic_energy=0.5 * pair.m_eff * v**2,
        steps=int(steps),
    )
