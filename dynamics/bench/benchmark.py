"""Work–precision benchmark: run time against error, side by side in one run, on the same impacts.

``jkr-impact bench [--out DIR] [--quick]`` (also ``examples/benchmark.py``) measures, for impacts of
the default pair at v/v_s from 1.01 to 100 (seed's separation rule):

* this project: diffrax Tsit5, Dopri5, Dopri8 over tolerances, single impacts (``simulate_impact``,
  one call each, as a user calls it) and batches (``simulate_impacts``);
* what users write instead: scipy ``solve_ivp`` (RK45, DOP853, LSODA) with events on the same
  equations, and a fixed-step velocity-Verlet loop in alpha, as discrete-element codes do;
* the FMU's C core on its own (a small C driver) and through fmpy;
* LAMMPS's granular ``jkr`` model where the ``lammps`` module is importable (skipped otherwise);
* the closed form and the contact-time quadrature: the floor no integrator can beat;
* damped impacts (LAMMPS's default ``viscoelastic`` model, the ``pull_off`` rule that LAMMPS
  breaks by): this project, scipy DOP853 with the same damping, and LAMMPS, against this project
  at rtol 1e-14 (no closed form exists with damping; scipy DOP853 at rtol 1e-13 is given beside it
  as a cross-check), in a table and figure of their own.

Errors: the worst |e_n − closed form| over the impacts and the worst contact-time error against the
quadrature. Compile time is reported apart from run time. Writes ``benchmark.md`` (the tables),
``benchmark.json`` and ``benchmark.png`` (log–log run time against error) to the output folder.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import platform
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt
from scipy.integrate import solve_ivp

from ..app.scene import default_scene_text
from ..engine import executor, runtime
from ..peers import lammps_reference
from ..physics import branch, jkr
from ..physics.bodies import Material, Pair, Sphere
from ..physics.damping import Damping, eta_for_beta
from ..physics.results import ImpactResult
from ..physics.scaling import impact_scales
from ..simulation.impact import simulate_impact, simulate_impacts
from ..simulation.sticking import damped_sticking_velocity

TOLERANCES = (1e-4, 1e-6, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12)
#: The C core costs microseconds a run, so it gets a finer grid of tolerances.
C_TOLERANCES = (1e-4, 1e-6, 1e-8, 1e-9, 3e-10, 1e-10, 1e-11, 1e-12)


@dataclass
class Row:
    method: str
    mode: str  # "single", "batch", "C", "floor"
    setting: str
    seconds_per_impact: float
    max_de_n: float
    max_dt_c: float
    steps: float = float("nan")
    compile_seconds: float = 0.0
    impacts: int = 0


@dataclass
class Case:
    """The impacts every method integrates, with the closed-form answers."""

    pair: Pair
    v: np.ndarray
    e_n: np.ndarray
    t_c: np.ndarray
    kappa: np.ndarray = field(init=False)
    v0: np.ndarray = field(init=False)
    s_sep: np.ndarray = field(init=False)
    T: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        sc = impact_scales(
            self.pair.R_eff, self.pair.E_eff, self.pair.m_eff, self.pair.gamma, self.v
        )
        self.kappa, self.v0, self.T = sc.kappa, self.v / sc.V, sc.T
        self.s_sep = branch.point("alpha_s", sc.kappa)

    def errors(self, e_n: npt.ArrayLike, t_c: npt.ArrayLike) -> tuple[float, float]:
        """Largest |e_n error| and |relative contact-time error| of the first len(e_n) impacts."""
        e_n = np.asarray(e_n)
        k = len(e_n)
        return float(np.max(np.abs(e_n - self.e_n[:k]))), float(
            np.max(np.abs(np.asarray(t_c) / self.t_c[:k] - 1))
        )


def default_pair() -> Pair:
    silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
    return Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)


def make_case(n: int) -> Case:
    pair = default_pair()
    v = jkr.sticking_velocity(pair) * np.geomspace(1.01, 100.0, n)
    return Case(pair, v, jkr.restitution(pair, v), np.array([jkr.contact_time(pair, x) for x in v]))


#: Every timing is the best of this many runs of the same work: the machine is shared, single calls
#: were seen to vary 8x from one to the next, and the least disturbed run is the best estimate of a
#: method's cost (as timeit takes it). Every method is timed the same way.
REPEAT = 5

_T = TypeVar("_T")


def best_of(run: Callable[[], _T], repeat: int = REPEAT) -> tuple[float, _T]:
    """(least wall seconds of ``repeat`` calls of ``run()``, the last call's result)."""
    if repeat < 1:
        raise ValueError(f"repeat = {repeat} is not valid: at least one call is timed")
    best = math.inf
    for _ in range(repeat):
        start = time.perf_counter()
        out = run()
        best = min(best, time.perf_counter() - start)
    return best, out


# --- this project ---------------------------------------------------------------------------------


def _compile_seconds(result: ImpactResult) -> float:
    """The compile seconds of a call's timing, which every simulate_impact(s) call records."""
    if result.timing is None:
        raise ValueError("the result has no timing: it did not come from a simulate_impact(s) call")
    return result.timing["compile"]


def diffrax_rows(
    single: Case,
    batch: Case,
    solvers: Sequence[str],
    tolerances: Sequence[float],
    suffix: str = "",
    **options: Any,
) -> list[Row]:
    """Rows of this project's single and batch calls; ``options`` (separation, damping) go to the
    calls, ``suffix`` to the method's name."""
    rows = []
    for solver in solvers:
        for tol in tolerances:
            opts = dict(solver=solver, rtol=tol, atol=tol, **options)
            warm = simulate_impact(single.pair, single.v[0], **opts)
            seconds, results = best_of(
                lambda: [simulate_impact(single.pair, x, **opts) for x in single.v]
            )
            per = seconds / single.v.size
            de, dt = single.errors(
                np.array([r.e_n for r in results]), np.array([r.contact_time for r in results])
            )
            steps = sum(float(r.steps) for r in results) / len(results)
            rows.append(
                Row(
                    f"diffrax {solver}{suffix}",
                    "single",
                    f"rtol={tol:g}",
                    per,
                    de,
                    dt,
                    steps,
                    _compile_seconds(warm),
                    single.v.size,
                )
            )
            first = simulate_impacts(batch.pair, batch.v, **opts)  # compiles; timed again warm
            seconds, r = best_of(lambda: simulate_impacts(batch.pair, batch.v, **opts))
            per = seconds / batch.v.size
            de, dt = batch.errors(r.e_n, r.contact_time)
            rows.append(
                Row(
                    f"diffrax {solver}{suffix}",
                    "batch",
                    f"rtol={tol:g}",
                    per,
                    de,
                    dt,
                    float(np.mean(r.steps)),
                    _compile_seconds(first),
                    batch.v.size,
                )
            )
    return rows


def public_path_rows(single: Case, batch: Case, tolerances: Sequence[float]) -> list[Row]:
    """The rows of :func:`diffrax_rows` for Dopri8 along the public path (JAX's own ``jax.jit``,
    dynamics.engine.public_jit: what runs where jaxlib's client layer changed), in the same run
    as the fast path's rows; their compile column is the whole trace and compile (no cache)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", executor.RuntimeFallbackWarning)
        executor.use_public_path("the benchmark's public-path rows")
        try:
            rows = diffrax_rows(single, batch, ("Dopri8",), tolerances)
        finally:
            executor.use_fast_path()
    return [replace(row, method="jax.jit Dopri8 (public path)") for row in rows]


# --- what users write instead ---------------------------------------------------------------------


def _field(kappa):
    def f(tau, y):
        slope = branch.approach_slope(y[0], kappa)
        return [y[1], -branch.force(y[0], kappa) * slope, slope]

    return f


def _damped_field(kappa, beta, power):
    """The field of dynamics.numerics.integrator with damping c̃ = β·s^(2·power) (a damping
    model's law, dynamics.physics.contact), for the state (s, v, t̃, W̃)."""

    def f(tau, y):
        slope = branch.approach_slope(y[0], kappa)
        drag = beta * y[0] ** (2 * power) * y[1]
        return [y[1], (-branch.force(y[0], kappa) - drag) * slope, slope, drag * y[1] * slope]

    return f


_Event = Callable[[float, np.ndarray], float]


def _terminal(event: _Event, direction: int) -> _Event:
    """``event`` marked as solve_ivp reads it: terminal, crossing zero in ``direction``."""
    setattr(event, "terminal", True)  # noqa: B010 (a function's attributes, as solve_ivp wants)
    setattr(event, "direction", direction)  # noqa: B010
    return event


def scipy_impact(
    kappa: float,
    v0: float,
    s_sep: float,
    method: str,
    tol: float,
    damped: tuple[float, float] | None = None,
) -> tuple[float, float, int]:
    """The same two solves as dynamics.numerics.integrator, written with scipy's solve_ivp and its
    events; ``damped`` = (β, power) adds damping (and W̃ as a fourth state)."""
    f = _field(kappa) if damped is None else _damped_field(kappa, *damped)
    extra = [] if damped is None else [0.0]
    turned = _terminal(lambda tau, y: y[1], -1)
    y0 = [branch.point("contact", kappa), v0, 0.0, *extra]
    loading = solve_ivp(f, (0.0, 1e3), y0, method=method, rtol=tol, atol=tol, events=turned)
    separated = _terminal(lambda tau, y: y[0] - s_sep, -1)
    back = _terminal(lambda tau, y: y[1], 1)
    y_max = loading.y_events[0][0]
    unloading = solve_ivp(
        f,
        (0.0, 1e3),
        [y_max[0], 0.0, *y_max[2:]],
        method=method,
        rtol=tol,
        atol=tol,
        events=(separated, back),
    )
    y_end = unloading.y_events[0][0]
    return -y_end[1] / v0, y_end[2], loading.t.size + unloading.t.size


def scipy_rows(
    case: Case,
    methods: Sequence[str],
    tolerances: Sequence[float],
    damped: Sequence[tuple[float, float] | None] | None = None,
    suffix: str = "",
) -> list[Row]:
    """Rows of scipy's solve_ivp; ``damped``: each impact's (β, power) of :func:`scipy_impact`."""
    rows = []
    damped = damped or [None] * case.v.size
    for method in methods:
        for tol in tolerances:
            impacts = list(zip(case.kappa, case.v0, case.s_sep, damped))
            seconds, out = best_of(
                lambda: [scipy_impact(k, v0, s, method, tol, d) for k, v0, s, d in impacts]
            )
            per = seconds / case.v.size
            e_n, t, steps = map(np.array, zip(*out))
            de, dt = case.errors(e_n, t * case.T)
            rows.append(
                Row(
                    f"scipy {method}{suffix}",
                    "single",
                    f"rtol={tol:g}",
                    per,
                    de,
                    dt,
                    float(steps.mean()),
                    0.0,
                    case.v.size,
                )
            )
    return rows


def verlet_impact(kappa: float, v0: float, s_sep: float, dt: float) -> tuple[float, float, int]:
    """Fixed-step velocity Verlet in alpha, as DEM codes do: the force from alpha through the
    contact radius (Newton on s⁴ − 2κs = α̃, warm-started), separation detected at a step end."""
    alpha_s = branch.approach(s_sep, kappa)
    alpha, v, s = 0.0, v0, branch.point("contact", kappa)
    a = -branch.force(s, kappa)
    steps = 0
    while True:
        v_half = v + 0.5 * dt * a
        alpha += dt * v_half
        steps += 1
        if alpha <= alpha_s and v_half < 0.0:
            return -v_half / v0, steps * dt, steps
        for _ in range(50):
            step = (s * (s * s * s - 2.0 * kappa) - alpha) / (4.0 * s * s * s - 2.0 * kappa)
            s -= step
            if abs(step) < 1e-15 * s:
                break
        a = -branch.force(s, kappa)
        v = v_half + 0.5 * dt * a


def verlet_rows(case: Case, steps_per_contact: Sequence[int]) -> list[Row]:
    rows = []
    for n in steps_per_contact:
        seconds, out = best_of(
            lambda: [
                verlet_impact(k, v0, s, tc / case.T[i] / n)
                for i, (k, v0, s, tc) in enumerate(zip(case.kappa, case.v0, case.s_sep, case.t_c))
            ]
        )
        per = seconds / case.v.size
        e_n, _, steps = map(np.array, zip(*out))
        de, _ = case.errors(e_n, case.t_c)
        # its contact time is known only to a step (and the step was sized from the exact one):
        # not reported
        rows.append(
            Row(
                "velocity Verlet",
                "single",
                f"{n} steps/contact",
                per,
                de,
                float("nan"),
                float(steps.mean()),
                0.0,
                case.v.size,
            )
        )
    return rows


# --- the FMU --------------------------------------------------------------------------------------


def c_core_rows(case: Case, tolerances: Sequence[float], repeat: int = 20) -> tuple[list[Row], str]:
    """The FMU's C core, compiled with its driver fmu/bench/bench_core.c; ([], reason) if no
    compiler."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        return [], "no C compiler"
    from fmu.variables import c_header

    src = Path(str(resources.files("fmu")))
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "bench_core"
        (Path(tmp) / "jkr_variables.h").write_text(
            c_header()
        )  # generated, as for the FMU (fmu.build)
        subprocess.run(
            [
                cc,
                "-std=c99",
                "-O2",
                f"-I{src / 'src'}",
                f"-I{tmp}",
                str(src / "bench" / "bench_core.c"),
                str(src / "src" / "jkr_model.c"),
                "-o",
                str(exe),
                "-lm",
            ],
            check=True,
            capture_output=True,
        )
        rows = []
        speeds = np.tile(case.v, repeat)
        for tol in tolerances:
            stdin = f"{tol:.17g} 0 {speeds.size}\n" + "\n".join(f"{x:.17g}" for x in speeds)
            runs = [
                subprocess.run(
                    [str(exe)], input=stdin, capture_output=True, text=True, check=True
                ).stdout.split()
                for _ in range(REPEAT)
            ]
            out = min(runs, key=lambda o: float(o[-1]))  # its driver prints seconds per impact last
            e_n = np.array(out[:-1], dtype=float)[: case.v.size]
            de = float(np.max(np.abs(e_n - case.e_n)))
            rows.append(
                Row(
                    "FMU C core",
                    "C",
                    f"rtol={tol:g}",
                    float(out[-1]),
                    de,
                    float("nan"),
                    impacts=speeds.size,
                )
            )
    return rows, ""


def fmpy_rows(case: Case, tolerances: Sequence[float], count: int = 5) -> tuple[list[Row], str]:
    try:
        from fmpy import simulate_fmu

        from fmu import build_fmu
    except ImportError as exc:
        return [], f"fmpy or the FMU builder is missing ({exc})"
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        path = str(build_fmu(Path(tmp) / "JKRImpact.fmu"))
        for tol in tolerances:
            seconds, e_n = best_of(
                lambda: [
                    simulate_fmu(
                        path,
                        start_values={"v0": x, "gap0": 0.0, "rtol": tol},
                        stop_time=1.5 * tc,
                        output_interval=1.5 * tc,
                    )["e_n"][-1]
                    for x, tc in zip(case.v[:count], case.t_c[:count])
                ]
            )
            per = seconds / count
            de = float(np.max(np.abs(np.array(e_n) - case.e_n[:count])))
            rows.append(
                Row("FMU via fmpy", "single", f"rtol={tol:g}", per, de, float("nan"), impacts=count)
            )
    return rows, ""


def lammps_rows(
    case: Case, steps_per_contact: Sequence[int] = (100, 1000, 10_000)
) -> tuple[list[Row], str]:
    """LAMMPS ``pair_style granular`` ``jkr`` (dynamics.peers.lammps_reference), one run per impact.

    LAMMPS breaks contact at Fn = −Fc, so its errors are against the pull_off closed form, not the
    case's alpha_s references. Time per impact: the whole LAMMPS run, setup included, on one
    instance reset with ``clear``; starting that instance is the compile column.

    It runs in a fresh process that does no JAX work: in a process whose JAX CPU client has run,
    LAMMPS's ``run`` was measured 6 to 30 times slower (2.4 ms an impact before, 15 to 80 ms after,
    with the extra time inside LAMMPS), which would charge LAMMPS for this benchmark's own
    threads."""
    return _in_fresh_process(_lammps_rows, case, tuple(steps_per_contact))


def _in_fresh_process(function, *args):
    """``function(*args)`` in a fresh (spawned) process, for LAMMPS (see :func:`lammps_rows`).
    The process ignores Ctrl-C, which reaches it too from a terminal (it would print a traceback
    of its own); an interrupted benchmark ends it here instead."""
    pool = ProcessPoolExecutor(
        max_workers=1,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=signal.signal,
        initargs=(signal.SIGINT, signal.SIG_IGN),
    )
    try:
        return pool.submit(function, *args).result()
    except KeyboardInterrupt:
        for process in list((pool._processes or {}).values()):
            process.terminate()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _lammps_rows(case: Case, steps_per_contact, damping=None) -> tuple[list[Row], str]:
    """LAMMPS's rows; without ``damping`` against the pull_off closed form, with it against the
    case's references (which then are of the pull_off rule)."""
    start = time.perf_counter()
    why = lammps_reference.available()
    if why:
        return [], f'LAMMPS rows skipped: LAMMPS cannot run here ({why}); pip install "lammps[mpi]"'
    startup = time.perf_counter() - start
    if damping is None:
        e_ref = jkr.restitution(case.pair, case.v, "pull_off")
        t_ref = np.array([jkr.contact_time(case.pair, x, "pull_off") for x in case.v])
    else:
        e_ref, t_ref = case.e_n, case.t_c
    rows = []
    for n in steps_per_contact:

        def run(n=n):
            return [
                lammps_reference.lammps_impact(case.pair, x, n, reference_time=t, damping=damping)
                for x, t in zip(case.v, t_ref)
            ]

        seconds, out = best_of(run)
        per = seconds / case.v.size
        e_n, t_c, steps = map(np.array, zip(*out))
        name = "LAMMPS granular jkr" + (" (damped)" if damping else "")
        de, dt = float(np.max(np.abs(e_n - e_ref))), float(np.max(np.abs(t_c / t_ref - 1)))
        rows.append(
            Row(
                name,
                "single",
                f"{n} steps/contact",
                per,
                de,
                dt,
                float(steps.mean()),
                startup,
                case.v.size,
            )
        )
    if damping is not None:
        return rows, ""
    return rows, (
        "LAMMPS granular jkr rows are measured against the pull_off closed form (LAMMPS breaks "
        "contact where Fn = -Fc), not the alpha_s rule of the other rows; the spheres start just "
        "apart, the worst arrival phase for its first-order error; its contact time is "
        "interpolated within the last step"
    )


# --- damped impacts -------------------------------------------------------------------------------

#: The damped case: LAMMPS's default damping model, eta_n giving c̃ = DAMPED_BETA·s² at 3·v_s.
DAMPED_MODEL, DAMPED_BETA = "viscoelastic", 0.1


def damped_case(n: int) -> tuple[Case, Damping]:
    """Impacts of the default pair with viscoelastic damping, pull_off rule, from just above the
    damped sticking velocity to 100 elastic v_s; the reference e_n and contact times are this
    project's at rtol = atol = 1e-14."""
    pair = default_pair()
    v_s = float(jkr.sticking_velocity(pair, "pull_off"))
    properties = (pair.R_eff, pair.E_eff, pair.m_eff, pair.gamma, 3.0 * v_s)
    d = Damping(DAMPED_MODEL, eta_for_beta(DAMPED_MODEL, DAMPED_BETA, *properties))
    v = np.geomspace(1.05 * damped_sticking_velocity(pair, d, "pull_off"), 100.0 * v_s, n)
    ref = simulate_impacts(pair, v, separation="pull_off", damping=d, rtol=1e-14, atol=1e-14)
    case = Case(pair, v, np.asarray(ref.e_n), np.asarray(ref.contact_time))
    case.s_sep = branch.point("pull_off", case.kappa)
    return case, d


def damped_rows(quick: bool = False) -> tuple[list[Row], list[str]]:
    """Run time against error with damping: this project (single and batch), scipy DOP853 with
    the same damping and LAMMPS (in a fresh process, as :func:`lammps_rows`)."""
    single, d = damped_case(8 if quick else 20)
    batch, _ = damped_case(512 if quick else 4096)
    tolerances = (1e-6, 1e-9, 1e-12) if quick else (1e-6, 1e-8, 1e-10, 1e-12)
    rows = diffrax_rows(
        single, batch, ("Dopri8",), tolerances, " (damped)", separation="pull_off", damping=d
    )
    p = single.pair
    A = impact_scales(p.R_eff, p.E_eff, p.m_eff, p.gamma, single.v).A
    model = d.entry  # its beta kernel; scipy's field writes c̃ = β·s^(2·power) apart from it
    damped = [(float(model.beta(d.eta_n, p.m_eff, a, T)), model.power) for a, T in zip(A, single.T)]
    rows += scipy_rows(single, ("DOP853",), tolerances + (1e-13,), damped, " (damped)")
    steps = (100, 1000) if quick else (100, 1000, 10_000)
    more, note = _in_fresh_process(_lammps_rows, single, steps, d)
    notes = [
        f"Damped rows: {d}, pull_off rule, v from 1.05 damped v_s to 100 elastic v_s; errors "
        "against this project at rtol = atol = 1e-14 (scipy DOP853 at rtol 1e-13 is the "
        "independent cross-check)"
    ]
    return rows + more, notes + ([note] if note else [])


def floor_rows(case: Case) -> list[Row]:
    closed = best_of(lambda: jkr.restitution(case.pair, case.v))[0] / case.v.size
    quad, t = best_of(lambda: np.array([jkr.contact_time(case.pair, x) for x in case.v]))
    quad /= case.v.size
    return [
        Row(
            "closed form e_n (8.122)",
            "floor",
            "vectorised",
            closed,
            0.0,
            float("nan"),
            impacts=case.v.size,
        ),
        Row(
            "contact-time quadrature",
            "floor",
            "scipy quad",
            quad,
            0.0,
            float(np.max(np.abs(t / case.t_c - 1))),
            impacts=case.v.size,
        ),
    ]


# --- cost growth and the scene requests -----------------------------------------------------------


def growth_rows(
    solver: str = "Dopri8", tol: float = 1e-12, quick: bool = False
) -> dict[str, list[dict]]:
    pair = default_pair()
    vs = jkr.sticking_velocity(pair)
    out: dict[str, list[dict]] = {"speed": [], "batch_size": [], "mixed": []}
    n = 2048 if quick else 10_000  # homogeneous and mixed batches of the same size
    for ratio in (0.5, 1.001, 1.1, 10.0, 1e2, 1e4, 1e6):
        v = np.full(n, ratio * vs)
        simulate_impacts(pair, v, solver=solver, rtol=tol, atol=tol)
        seconds, r = best_of(lambda: simulate_impacts(pair, v, solver=solver, rtol=tol, atol=tol))
        out["speed"].append(
            dict(
                v_over_v_s=ratio,
                steps=float(np.mean(r.steps)),
                us_per_impact=1e6 * seconds / v.size,
            )
        )
    for size in (1, 10, 100, 1000, 10_000) + (() if quick else (100_000,)):
        v = vs * np.geomspace(1.01, 100.0, size)
        simulate_impacts(pair, v[: min(size, 512)], solver=solver, rtol=tol, atol=tol)
        seconds = best_of(lambda: simulate_impacts(pair, v, solver=solver, rtol=tol, atol=tol))[0]
        out["batch_size"].append(dict(batch=size, us_per_impact=1e6 * seconds / size))
    rng = np.random.default_rng(0)
    mixed = vs * 10 ** rng.uniform(np.log10(1.001), 6.0, n)
    t_mixed = (
        best_of(lambda: simulate_impacts(pair, mixed, solver=solver, rtol=tol, atol=tol))[0] / n
    )
    homogeneous = np.mean([row["us_per_impact"] for row in out["speed"][1:]])
    out["mixed"].append(
        dict(batch=n, us_per_impact_mixed=1e6 * t_mixed, mean_us_per_impact_homogeneous=homogeneous)
    )
    return out


def scene_costs() -> list[dict]:
    """Wall time of ``jkr-impact run`` on the default scene by request, each in a fresh process:
    first with an empty cache (as on a fresh install), then again with the cache it left."""
    rows = []
    for requests in (
        ["outcomes"],
        ["outcomes", "verification"],
        ["outcomes", "verification", "trajectories"],
        ["outcomes", "verification", "figures"],
    ):
        text = default_scene_text().replace(
            'requests = ["outcomes", "verification", "figures"]',
            f"requests = {json.dumps(requests)}",
        )
        with tempfile.TemporaryDirectory() as tmp:
            scene = Path(tmp) / "scene.toml"
            scene.write_text(text)
            env = {**os.environ, "JKR_IMPACT_CACHE": str(Path(tmp) / "cache")}
            times = []
            for _ in range(2):
                start = time.perf_counter()
                subprocess.run(
                    [
                        sys.executable,
                        "-m",
                        "dynamics",
                        "run",
                        str(scene),
                        "--out",
                        str(Path(tmp) / "out"),
                    ],
                    env=env,
                    check=True,
                    capture_output=True,
                )
                times.append(time.perf_counter() - start)
        rows.append(dict(requests="+".join(requests), first_s=times[0], second_s=times[1]))
    return rows


# --- the whole benchmark --------------------------------------------------------------------------


def machine() -> dict[str, str]:
    cpu = platform.processor()
    try:
        cpu = next(
            line.split(":", 1)[1].strip()
            for line in Path("/proc/cpuinfo").read_text().splitlines()
            if line.startswith("model name")
        )
    except (OSError, StopIteration):
        pass
    import jax
    import scipy

    return dict(
        cpu=cpu or "unknown",
        cores=str(os.cpu_count()),
        python=platform.python_version(),
        jax=jax.__version__,
        numpy=np.__version__,
        scipy=scipy.__version__,
        jax_device=str(jax.devices()[0]),
        xla_small_loop_limit=str(runtime.identity().get(runtime.OPTION, "XLA's default")),
        dispatch=runtime.identity().get("dispatch", "JAX's default"),
    )


def run_benchmark(out: str | Path = "benchmark", quick: bool = False) -> dict:
    out = Path(out)
    single, batch = make_case(8 if quick else 20), make_case(512 if quick else 10_000)
    tolerances = (1e-6, 1e-9, 1e-12) if quick else TOLERANCES
    notes = []
    rows = diffrax_rows(
        single, batch, ("Dopri8",) if quick else ("Tsit5", "Dopri5", "Dopri8"), tolerances
    )
    rows += public_path_rows(single, batch, (1e-9, 1e-12) if quick else tolerances)
    rows += scipy_rows(single, ("DOP853",) if quick else ("RK45", "DOP853", "LSODA"), tolerances)
    rows += verlet_rows(single, (100, 1000) if quick else (100, 1000, 10_000))
    for produce in (
        lambda: c_core_rows(single, tolerances if quick else C_TOLERANCES),
        lambda: fmpy_rows(single, (1e-12,) if quick else (1e-8, 1e-12)),
        lambda: lammps_rows(single),
    ):
        more, note = produce()
        rows += more
        if note:
            notes.append(note)
    rows += floor_rows(single)
    damped, damped_notes = damped_rows(quick)
    report = dict(
        machine=machine(),
        rows=[asdict(r) for r in rows],
        targets=targets(rows),
        notes=notes + damped_notes,
        growth=growth_rows(quick=quick),
        scenes=[] if quick else scene_costs(),
        damped=[asdict(r) for r in damped],
    )
    out.mkdir(parents=True, exist_ok=True)
    # each file is written whole under a temporary name, then renamed into place: an interrupted
    # benchmark (Ctrl-C) leaves every file complete, the new one or the earlier
    with tempfile.TemporaryDirectory(prefix=".benchmark-", dir=out) as tmp:
        staged = Path(tmp)
        (staged / "benchmark.json").write_text(json.dumps(report, indent=1, default=float))
        (staged / "benchmark.md").write_text(markdown(report))
        figure(rows, staged / "benchmark.png")
        figure(
            damped,
            staged / "benchmark_damped.png",
            title="Work–precision with viscoelastic damping, pull_off rule",
            xlabel="max |e_n − reference (rtol 1e-14)|",
        )
        for file in sorted(staged.iterdir()):
            os.replace(file, out / file.name)
    return report


def _best(rows, method, mode, limit):
    """Fastest row of method (a name, or its first word: "diffrax" is every diffrax solver) and mode
    whose error is within limit (None if none is)."""
    fits = [
        r
        for r in rows
        if (r.method == method or r.method.startswith(method + " "))
        and r.mode == mode
        and r.max_de_n <= limit
    ]
    return min(fits, key=lambda r: r.seconds_per_impact) if fits else None


def _label(row: Row | None) -> str | None:
    return f"{row.method}, {row.setting}" if row else None


def targets(rows: list[Row]) -> list[dict]:
    """The issue's figures to reach, measured in this run."""
    out = []

    def ratio(name, fast, slow, goal, limit=1e-8):
        a, b = _best(rows, *fast, limit), _best(rows, *slow, limit)
        value = b.seconds_per_impact / a.seconds_per_impact if a and b else float("nan")
        why = (
            ""
            if a and b
            else f"no {('fast' if not a else 'reference')} row reaches |de_n| <= {limit:g}"
        )
        out.append(
            dict(
                target=name,
                goal=goal,
                measured=value,
                met=bool(value >= goal),
                note=why or _label(a),
                fast=_label(a),
                slow=_label(b),
            )
        )

    # the fast side is the best diffrax solver at that error, the slow side DOP853's cheapest
    # setting reaching it
    ratio(
        "single impact vs scipy DOP853 (|de_n| <= 1e-8)",
        ("diffrax", "single"),
        ("scipy DOP853", "single"),
        50,
    )
    ratio(
        "batch per impact vs scipy DOP853 one by one",
        ("diffrax", "batch"),
        ("scipy DOP853", "single"),
        200,
    )
    # not the Python API: the FMU's C core through its own C driver, for what compiled code does
    # with one impact
    ratio(
        "single impact, FMU C core (C driver, no Python) vs scipy DOP853",
        ("FMU C core", "C"),
        ("scipy DOP853", "single"),
        50,
    )
    verlet = [r for r in rows if r.method == "velocity Verlet"]
    batch = _best(rows, "diffrax", "batch", 1e-8)
    if verlet and batch:
        best = min(verlet, key=lambda r: r.max_de_n)
        value = best.seconds_per_impact / batch.seconds_per_impact
        out.append(
            dict(
                target="batch per impact vs velocity Verlet (its most accurate row)",
                goal=1000,
                measured=value,
                met=bool(value >= 1000),
                note=f"Verlet reaches only |de_n| = {best.max_de_n:.1e}",
                fast=_label(batch),
                slow=_label(best),
            )
        )
    b9 = _best(rows, "diffrax", "batch", 1e-9)
    if b9:
        out.append(
            dict(
                target="batch cost per impact at |de_n| <= 1e-9 [us]",
                goal=20.0,
                measured=1e6 * b9.seconds_per_impact,
                met=bool(1e6 * b9.seconds_per_impact <= 20.0),
                note=_label(b9),
                fast=b9.setting,
                slow=None,
            )
        )
    c9 = _best(rows, "FMU C core", "C", 1e-9)
    if c9:
        out.append(
            dict(
                target="FMU C core, one collision at |de_n| <= 1e-9 [us]",
                goal=20.0,
                measured=1e6 * c9.seconds_per_impact,
                met=bool(1e6 * c9.seconds_per_impact <= 20.0),
                note=c9.setting,
                fast=c9.setting,
                slow=None,
            )
        )
    return out


def markdown(report: dict) -> str:
    m = report["machine"]
    lines = [
        f"Machine: {m['cpu']}, {m['cores']} cores; Python {m['python']}, JAX {m['jax']} "
        f"({m['jax_device']}), NumPy {m['numpy']}, SciPy {m['scipy']}; XLA:CPU small-loop limit "
        f"{m.get('xla_small_loop_limit', '?')} bytes (XLA's default is 1024), "
        f"{m.get('dispatch', '?')} dispatch of compiled calls (dynamics.engine.runtime).",
        "",
    ]
    lines += _row_table(report["rows"])
    lines += ["", "| target | goal | measured | met | note |", "|---|---|---|---|---|"]
    for t in report["targets"]:
        lines.append(
            f"| {t['target']} | {t['goal']:g} | {t['measured']:.3g} | "
            f"{'yes' if t['met'] else '**no**'} | {t['note']} |"
        )
    g = report["growth"]
    lines += [
        "",
        "Cost against impact speed (Dopri8, rtol 1e-12, homogeneous batches of "
        f"{g['mixed'][0]['batch']}):",
        "",
        "| v/v_s | mean steps | time per impact |",
        "|---|---|---|",
    ]
    lines += [
        f"| {r['v_over_v_s']:g} | {r['steps']:.0f} | {r['us_per_impact']:.1f} µs |"
        for r in g["speed"]
    ]
    lines += ["", "Cost against batch size:", "", "| impacts | time per impact |", "|---|---|"]
    lines += [f"| {r['batch']} | {r['us_per_impact']:.1f} µs |" for r in g["batch_size"]]
    for r in g["mixed"]:
        lines += [
            "",
            f"A mixed batch of {r['batch']} impacts (v/v_s from 1.001 to 1e6, random order): "
            f"{r['us_per_impact_mixed']:.1f} µs per impact, against "
            f"{r['mean_us_per_impact_homogeneous']:.1f} µs on average over the homogeneous batches "
            "above.",
        ]
    if report.get("damped"):
        lines += [
            "",
            "Damped impacts (viscoelastic damping, pull_off rule; errors against this project "
            "at rtol 1e-14):",
            "",
        ]
        lines += _row_table(report["damped"])
    if report["scenes"]:
        lines += [
            "",
            "The default scene by request: wall time of `jkr-impact run` in a fresh process, with "
            "an empty cache (as on a fresh install) and then with the cache the first run left:",
            "",
            "| requests | first (empty cache) | second |",
            "|---|---|---|",
        ]
        lines += [
            f"| {r['requests']} | {r['first_s']:.2f} s | {r['second_s']:.2f} s |"
            for r in report["scenes"]
        ]
    if report["notes"]:
        lines += [""] + [f"Note: {n}" for n in report["notes"]]
    return "\n".join(lines) + "\n"


def _row_table(rows: list[dict]) -> list[str]:
    lines = [
        "| method | mode | setting | time per impact | max \\|Δe_n\\| | max \\|Δt_c\\|/t_c | steps "
        "| compile [s] | impacts |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        dt = "" if math.isnan(r["max_dt_c"]) else f"{r['max_dt_c']:.1e}"
        steps = "" if math.isnan(r["steps"]) else f"{r['steps']:.0f}"
        lines.append(
            f"| {r['method']} | {r['mode']} | {r['setting']} | "
            f"{_duration(r['seconds_per_impact'])} | {r['max_de_n']:.1e} | {dt} | "
            f"{steps} | {r['compile_seconds']:.1f} | {r['impacts']} |"
        )
    return lines


def _duration(seconds: float) -> str:
    return (
        f"{seconds * 1e6:.1f} µs"
        if seconds < 1e-3
        else f"{seconds * 1e3:.2f} ms"
        if seconds < 1
        else f"{seconds:.2f} s"
    )


def figure(
    rows: list[Row],
    path: Path,
    title: str = "Work–precision, default pair, v/v_s 1.01–100",
    xlabel: str = "max |e_n − closed form|",
) -> None:
    """Run time per impact against error, a line per method and mode (solid: a batch, dashed: one
    call per impact), and the floors (dotted: what needs no integration), each named in the
    legend. Drawn on a Figure of its own (no pyplot: no global figure or backend is set)."""
    from matplotlib import colormaps
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    fig = Figure(figsize=(8.0, 6.0))
    ax = fig.subplots()
    groups: dict[tuple[str, str], list[Row]] = {}
    for r in rows:
        if r.mode != "floor":
            groups.setdefault((r.method, r.mode), []).append(r)
    colors = colormaps["tab20"]  # 20 listed colours: colors(k) is the k-th, as RGBA
    for i, ((method, mode), group) in enumerate(groups.items()):
        group = sorted(group, key=lambda r: r.max_de_n)
        style = "--" if mode == "single" else "-"
        ax.loglog(
            [max(r.max_de_n, 1e-16) for r in group],
            [r.seconds_per_impact for r in group],
            style,
            marker="os^vD<>"[i % 7],
            ms=4,
            color=colors((2 * i) % 20 if i < 10 else (2 * i + 1) % 20),
            label=f"{method} ({mode})",
        )
    floors = [r for r in rows if r.mode == "floor"]
    for r in floors:
        ax.axhline(r.seconds_per_impact, color="0.5", ls=":", lw=1)
        ax.annotate(r.method, (1e-15, r.seconds_per_impact), fontsize=7, va="bottom")
    key = [
        Line2D([], [], color="k", ls="-", label="solid: a batch a call (C: the C core's loop)"),
        Line2D([], [], color="k", ls="--", label="dashed: one call per impact"),
    ]
    if floors:
        key.append(
            Line2D([], [], color="0.5", ls=":", label="dotted: floors without integration (named)")
        )
    handles, _ = ax.get_legend_handles_labels()
    ax.set(xlabel=xlabel, ylabel="run time per impact [s]", title=title)
    ax.legend(handles=handles + key, fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
