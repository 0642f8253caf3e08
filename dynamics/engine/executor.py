"""Running the compiled impact program (:mod:`dynamics.numerics.program`) over rows of inputs.

This is the only module that brings JAX in for a simulation, and it owns three things:

* **JAX, on first use, and scoped** (:mod:`dynamics.engine.runtime`). JAX is imported on the first
  run, not with the package. The programs are traced in float64 inside ``jax.enable_x64(True)``, a
  thread-local context, and compiled and called on a client of this package's own, so the user's JAX
  configuration, default backend and environment stay as they were.
* **Two program shapes.** A program is compiled per (settings, width), and there are two widths:
  one impact, and ``WIDE`` = 512 impacts. Batches of up to ``ONE_BY_ONE`` impacts, and every batch
  with dense output, run one impact a call through the width-one program (the one a single impact
  uses); longer batches are padded to a multiple of 512 (repeating their last impact) and run in
  chunks of 512. So a sweep of 5 speeds after one of 4 compiles nothing, and neither does one of
  10⁶ after one of 40. The width-one program is also the cheapest to build (no ``vmap`` to trace:
  ~2.3 s to trace and compile Dopri8 here, against ~4.7 s at width 16), and a call of it takes
  ~0.05 ms (~0.27 ms with dense output: it is one kernel,
  :func:`dynamics.engine.runtime.one_kernel`), so a short batch is cheaper one by one than through a
  wide program it would have to compile first.
* **The program cache** (:mod:`dynamics.engine.cache`): a compiled program is read from disk when a
  valid entry exists and stored after it is compiled, each entry checked on load by a canary impact.
  A program not in the cache is compiled from its trace shipped with the package where there is one
  (:mod:`dynamics.engine.shipped`), without importing diffrax or tracing; else it is traced.

A process's first program is made while JAX is imported (:func:`_beside_jax_import`): loading or
compiling it needs only jaxlib, and the two overlap.
"""

from __future__ import annotations

import concurrent.futures
import functools
import os
import sys
import threading
import time
import warnings
from collections.abc import Callable
from typing import NamedTuple, TypeAlias, TypeVar

import numpy as np

from ..numerics import oblique_model
from ..numerics import program as impact_program
from ..numerics.settings import Settings
from ..physics.damping import eta_for_beta
from ..physics.scaling import impact_scales
from . import cache, public_jit, runtime, shipped

#: Computes the program's outputs for blocks of rows of one width elsewhere, in order (the chunks
#: of :func:`run` on a Dask cluster: dynamics.engine.distributed.remote).
Remote: TypeAlias = Callable[[list[np.ndarray], int], list[list[np.ndarray]]]

#: The width of the vectorised program (see the module docstring).
WIDE = 512
#: Batches of at most this many impacts run one by one through the width-one program, and so do
#: batches with dense output, which holds the solver's data of every step up to max_steps (~4 MB an
#: impact).
ONE_BY_ONE = 32
#: A fixed impact (two 5 µm silica-like spheres at 1 m/s, a rebound) whose outputs a cached
#: program must reproduce bit for bit: effective R*, E*, m*, gamma, speed, gap and eta_n (for a
#: damped program replaced by the eta_n of CANARY_DAMPING, see :func:`canary`).
CANARY = (2.5e-6, 3.7e10, 5.76e-13, 0.03, 1.0, 0.0, 0.0)
#: The dimensionless damping beta of a damped program's canary: enough for the damping term to
#: change every digit it touches.
CANARY_DAMPING = 0.1


def canary(settings: Settings) -> np.ndarray:
    """The canary impact's row of inputs for a program of ``settings``: CANARY, with an eta_n
    giving beta = CANARY_DAMPING in the settings' damping model (beta is linear in eta_n)."""
    row = np.array(CANARY)
    if settings.damping != "none":
        row[-1] = eta_for_beta(settings.damping, CANARY_DAMPING, *CANARY[:5])
    return row


#: The oblique canary's channels: initial relative velocities [m/s] (slip, roll, twist), a
#: mobility [1/kg] (CANARY's m* with solid spheres' rotation), and per channel the prefactors K, D,
#: G, Mu where it acts (a Mindlin-like, an sds-like and a Marshall-like channel).
CANARY_OBLIQUE = (
    (0.6, 0.05, 0.02),
    3.5 / CANARY[2] * np.array([[1.0, 0.3, 0.0], [0.3, 0.6, 0.0], [0.0, 0.0, 0.6]]),
    np.array([[3.0e10, 0.5, 0.0, 0.3], [50.0, 0.0, 1e-9, 0.05], [2.0e20, 1e10, 0.0, 8.0e4]]),
)


def _canary(kind: Kind) -> np.ndarray:
    """The canary row of a program of ``kind``: :func:`canary`, and for an oblique program the
    channels of CANARY_OBLIQUE that its model has (zeros for the others)."""
    row = canary(kind.settings)
    if kind.model is None:
        return row
    velocities, mobility, prefactors = CANARY_OBLIQUE
    active = np.array([ch.active for ch in kind.model.channels], float)[:, None]
    geometry = (
        0.5,
        1.0 / (2.0 * CANARY[0]),
    )  # u_t⁰ [m/s], 1/(R1 + R2) for two spheres of R* = 2.5 µm
    return np.concatenate(
        [row, velocities, mobility.ravel(), (prefactors * active).ravel(), geometry]
    )


class Program(NamedTuple):
    """A compiled impact program of one width, and how it was obtained."""

    call: runtime.Executable | public_jit.JitExecutable
    width: int
    seconds: float  # to compile or load it (less any wait for JAX's import: _Clock)
    source: str  # "compiled", "loaded" (from the disk cache) or "memory" (earlier in this process)


def width(n: int, dense: bool) -> int:
    """The head-on program width for a batch of n impacts."""
    return 1 if dense or n <= ONE_BY_ONE else WIDE


#: The width of the vectorised oblique program. Its loops (segments, steps, event searches) run
#: in a vmapped call as long as its slowest impact needs, and oblique impacts differ far more in
#: their stick–slip segments than head-on ones in their steps: measured per impact, 8.3 ms at 16,
#: 36 ms at 64 and 192 ms at 1000 (docs/performance.md).
WIDE_OBLIQUE = 16


def _width(kind: Kind, n: int) -> int:
    """The width of the program of ``kind`` for a batch of n impacts: :func:`width` for the
    head-on program; one for one oblique impact, else WIDE_OBLIQUE."""
    if kind.model is None:
        return width(n, kind.settings.samples > 0)
    return 1 if n == 1 else WIDE_OBLIQUE


class Kind(NamedTuple):
    """A family of programs and one static description of it: the head-on impact program of
    ``settings`` (``model`` None), or the oblique one of ``model``
    (:class:`dynamics.numerics.oblique_model.Model`, whose settings are ``settings``). Every
    function of this module that makes, names, caches or checks a program takes one, so both
    families share one path."""

    settings: Settings
    model: oblique_model.Model | None = None

    @property
    def name(self) -> str:
        """The cache's name of the family."""
        return "impact" if self.model is None else "oblique"

    def inputs(self) -> int:
        return len(impact_program.INPUTS) if self.model is None else oblique_model.N_INPUTS

    def jitted(self):
        """The family's function under ``jax.jit`` and its static arguments (imports JAX)."""
        if self.model is None:
            return impact_program.jitted(), dict(settings=self.settings)
        from ..numerics import oblique  # (diffrax only when an oblique program is traced)

        return oblique.jitted(), dict(model=self.model)


def program(width: int, settings: Settings, notify: Callable[[str], None] | None = None) -> Program:
    """The head-on program of ``width`` impacts for ``settings``: from this process's memory, the
    disk cache, or compiled (and then stored). ``notify`` is told before a compile starts."""
    return obtain(Kind(settings), width, notify)


def obtain(kind: Kind, width: int, notify: Callable[[str], None] | None = None) -> Program:
    """The program of ``kind`` and ``width``, as :func:`program` finds or makes it."""
    found = _loaded.get((width, kind))
    if found is not None:
        return found
    with _building:  # one thread builds a program; others that need it wait and take it from memory
        found = _loaded.get((width, kind))
        if found is not None:
            return found
        obtained = _made(width, kind, notify)
        _loaded[(width, kind)] = obtained._replace(seconds=0.0, source="memory")
    return obtained


def _made(width: int, kind: Kind, notify: Callable[[str], None] | None) -> Program:
    """The program, along the fast path (:mod:`dynamics.engine.runtime`) unless jaxlib's client
    layer has been found not to be what it expects; then along the public path."""
    if not _public:
        try:
            made_with = jax_settings()  # here, not in the thread, by when JAX may be half imported
            return _beside_jax_import(functools.partial(_obtain, width, kind, notify, made_with))
        except runtime.PrivateLayerChanged as exc:
            use_public_path(str(exc))
    return _obtain_public(width, kind, notify)


class RuntimeFallbackWarning(UserWarning):
    """jaxlib's client layer is not what this package expects: the programs run on ``jax.jit``."""


def use_public_path(reason: str) -> None:
    """Make every later program of this process along the public path
    (:mod:`dynamics.engine.public_jit`), with one :class:`RuntimeFallbackWarning` that names
    ``reason``; the programs made so far are forgotten. Called when jaxlib's client layer fails
    as :mod:`dynamics.engine.runtime` uses it; tests and the benchmark call it to force the
    public path."""
    if not _public:
        warnings.warn(
            f"jaxlib's client layer is not what this jkr-impact expects ({reason}); the impact "
            "programs run on JAX's public jax.jit instead: the same numbers to the solver's "
            "tolerance, slower calls, and no program cache (each process compiles its programs)",
            RuntimeFallbackWarning,
            stacklevel=4,
        )
    _public[:] = [reason]
    _loaded.clear()


def use_fast_path() -> None:
    """Undo :func:`use_public_path` (for tests and the benchmark)."""
    _public.clear()
    _loaded.clear()


#: The reason this process runs on the public path; empty on the fast path.
_public: list[str] = []


_Result = TypeVar("_Result")


def _beside_jax_import(work: Callable[[], _Result]) -> _Result:
    """``work()``, in a thread of its own while this one imports JAX, where JAX is not imported yet
    and the CPU is its only backend (:func:`dynamics.engine.runtime.known_cpu_only`); else here.

    Why: a first call spends ~0.3 s importing JAX, but loading a program from the cache or
    compiling it needs only jaxlib (:func:`dynamics.engine.runtime.compile_module`), and XLA's
    compile and deserialization release the GIL. So the program is made while JAX is imported, and
    only its first call (the cache's canary) waits for JAX. Returns what ``work`` returns, or raises
    what it raised.

    A caller interrupted meanwhile (Ctrl-C) waits for the thread before it goes on (at most the
    compile, ~1 s): a process that ended while the thread is inside XLA would abort."""
    if not runtime.known_cpu_only():
        return work()
    # The client is made here, before the thread starts: made there, JAX would be half imported
    # by then, known_cpu_only() would be False, and the client would wait for the whole import.
    runtime.target()
    outcome: concurrent.futures.Future[_Result] = concurrent.futures.Future()

    def run() -> None:
        try:
            outcome.set_result(work())
        except BaseException as exc:  # handed to the caller, which raises it
            outcome.set_exception(exc)

    thread = threading.Thread(target=run, name="jkr-impact program")
    thread.start()
    try:
        runtime.jax_module()
        return outcome.result()
    except BaseException:
        thread.join()
        raise


_loaded: dict[tuple[int, Kind], Program] = {}
_building = threading.Lock()


def clear_memory() -> None:
    """Forget the programs of this process (the disk cache stays): for tests and benchmarks."""
    _loaded.clear()


def shapes(width: int, kind: Kind | None = None) -> list[tuple[int, ...]]:
    """The argument shapes of the program of ``width`` impacts: one row of inputs an impact (of
    the head-on program where ``kind`` is None)."""
    return [(width, len(impact_program.INPUTS) if kind is None else kind.inputs())]


def describe(width: int, settings: Settings | Kind, made_with: dict[str, str]) -> dict:
    """What distinguishes the program of ``width`` and ``settings`` (or of a :class:`Kind`) from
    the others, for its cache key: its settings, shapes, columns, the client it is compiled for and
    the JAX settings it is traced with (``made_with``, from :func:`jax_settings`); an oblique
    program's model and outputs too."""
    kind = settings if isinstance(settings, Kind) else Kind(settings)
    described = dict(
        width=width,
        settings=kind.settings._asdict(),
        inputs=list(shapes(width, kind)[0]),
        columns=list(impact_program.COLUMNS),
        backend=runtime.identity(),
        jax_settings=made_with,
    )
    if kind.model is not None:
        outputs = [[name, list(shape)] for name, shape in oblique_model.OUTPUTS]  # (as JSON reads)
        described.update(model=kind.model.describe(), outputs=outputs)
    return described


def trace(width: int, settings: Settings | Kind) -> str:
    """The StableHLO text of the program of ``width`` impacts for ``settings`` (or a
    :class:`Kind`), as it is traced for :func:`dynamics.engine.runtime.target` (imports JAX and
    diffrax)."""
    kind = settings if isinstance(settings, Kind) else Kind(settings)
    function, static = kind.jitted()
    if kind.model is None:
        static["one_kernel_if_single"] = runtime.one_kernel_helps()
    return runtime.lower(function, shapes(width, kind), **static)


def jax_settings() -> dict[str, str]:
    """JAX's settings that a trace of the programs depends on, where they are not JAX's defaults
    (``{}``: the defaults), for the program's key: a program traced with other settings is
    another program.

    Before JAX is imported nothing can have changed them but ``JAX_*`` environment variables
    (``JAX_PLATFORMS`` aside, which picks a backend): those, as they are set. Once JAX is imported,
    its trace context (:func:`dynamics.engine.runtime.trace_context`), unless that is JAX's defaults
    as recorded with the shipped traces (:func:`dynamics.engine.shipped.default_trace_context`)."""
    if "jax" not in sys.modules:
        return {
            k: v for k, v in os.environ.items() if k.startswith("JAX_") and k != "JAX_PLATFORMS"
        }
    context = runtime.trace_context()
    return {} if context == shipped.default_trace_context() else context


def _obtain(width: int, kind: Kind, notify, made_with: dict[str, str]) -> Program:
    described = describe(width, kind, made_with)
    listed = shipped.find(described) if kind.model is None else None
    # the trace a program is compiled from is in its key: a program compiled from a shipped trace
    # that was altered (its index with it) is never loaded for the pristine one
    if kind.model is None:
        described["shipped_trace"] = listed and listed["sha256"]
    entry = cache.key(kind.name, described)
    clock = _Clock()
    arguments = shapes(width, kind)
    loaded = cache.load(
        entry,
        described,
        functools.partial(_check_loaded, shapes=arguments, width=width, kind=kind, clock=clock),
    )
    if loaded is not None:
        return Program(loaded, width, clock.seconds(), "loaded")
    _announce(notify, width, kind, "later runs load it from the cache")
    text = shipped.text(listed) if listed is not None else None
    if text is None:  # not a default program, or the shipped trace is not this process's
        clock.wait_for_jax()
        text = trace(width, kind)
        cache.stats["traced"] += 1
    compiled = runtime.compile_module(text, arguments)
    cache.stats["compiled"] += 1
    seconds = clock.seconds()
    canary = _outputs(compiled, width, kind)  # (the first call: a changed call path shows here)
    if cache.directory() is not None:
        try:
            cache.store(
                entry, described, compiled.serialize(), dict(canary=[x.tolist() for x in canary])
            )
        except runtime.PrivateLayerChanged:
            raise
        except Exception as exc:  # the program is good; only keeping it failed
            warnings.warn(
                f"could not store the compiled program in the cache ({exc}); going on without",
                cache.CacheWarning,
                stacklevel=2,
            )
    return Program(compiled, width, seconds, "compiled")


def _obtain_public(width: int, kind: Kind, notify) -> Program:
    """The program traced and compiled by ``jax.jit`` (:mod:`dynamics.engine.public_jit`): no
    cache, no shipped trace, JAX's default backend and options."""
    _announce(notify, width, kind, "on JAX's public jit, which this process keeps")
    clock = _Clock()
    clock.wait_for_jax()
    function, static = kind.jitted()
    if kind.model is None:
        static["one_kernel_if_single"] = False
    compiled = public_jit.compile_function(function, shapes(width, kind), **static)
    cache.stats["traced"] += 1
    cache.stats["compiled"] += 1
    return Program(compiled, width, clock.seconds(), "compiled")


def _announce(notify, width: int, kind: Kind, after: str) -> None:
    """Tell ``notify`` (if any) that the program of ``width`` and ``kind`` is compiled now."""
    if notify is not None:
        settings = kind.settings
        plural = "s" if width > 1 else ""
        dense = ", with trajectories" if settings.samples else ""
        family = "impact" if kind.model is None else "oblique impact"
        notify(
            f"compiling the {family} program ({settings.solver}, rtol {settings.rtol:g}, "
            f"{settings.separation} rule, {width} impact{plural} a call{dense}); {after}"
        )


class _Clock:
    """The seconds a program takes to make, less any wait for JAX's import: a program made while
    JAX is imported (:func:`_beside_jax_import`) waits for it before its first call, and that
    time is the import's, not the program's."""

    def __init__(self) -> None:
        self.start = time.perf_counter()
        self.waited = 0.0

    def wait_for_jax(self) -> None:
        """Import JAX, or wait for the thread that imports it (at once if it is imported)."""
        before = time.perf_counter()
        runtime.jax_module()
        self.waited += time.perf_counter() - before

    def seconds(self) -> float:
        return time.perf_counter() - self.start - self.waited


def _check_loaded(
    payload: bytes, header: dict, *, shapes, width: int, kind: Kind, clock: _Clock
) -> runtime.Executable:
    """Deserialize a cached program and run the canary: it must give the recorded outputs
    exactly."""
    loaded = runtime.deserialize(payload, shapes)
    clock.wait_for_jax()  # (the call needs JAX's array types)
    got = _outputs(loaded, width, kind)
    recorded = header["canary"]
    if len(got) != len(recorded) or not all(
        np.array_equal(g, np.asarray(r), equal_nan=True) for g, r in zip(got, recorded)
    ):
        raise ValueError("the cached program does not reproduce its canary impact")
    return loaded


def _outputs(call: runtime.Executable, width: int, kind: Kind) -> list[np.ndarray]:
    """The program's outputs for the canary impact (:func:`_canary`) in every row."""
    return call(np.tile(_canary(kind), (width, 1)))


def run(
    inputs: np.ndarray,
    settings: Settings,
    *,
    progress: bool = False,
    timing: dict | None = None,
    notify: Callable[[str], None] | None = None,
    remote: Remote | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """The head-on program's rows (program.COLUMNS) for the rows of ``inputs`` (program.INPUTS),
    and the dense samples or None, in the order of ``inputs`` (:func:`run_kind`)."""
    out = run_kind(
        inputs, Kind(settings), progress=progress, timing=timing, notify=notify, remote=remote
    )
    return out[0], (out[1] if settings.samples else None)


def run_kind(
    inputs: np.ndarray,
    kind: Kind,
    *,
    progress: bool = False,
    timing: dict | None = None,
    notify: Callable[[str], None] | None = None,
    remote: Remote | None = None,
) -> list[np.ndarray]:
    """The outputs of the program of ``kind`` for the rows of ``inputs``, in their order.

    Chunks run on a thread pool, one per core: XLA's CPU loops use one core per call, and a
    compiled call releases the GIL. A batch of several chunks is sorted by its dimensionless
    parameters first, so that a chunk holds impacts of similar cost (a vmapped solve runs as long
    as its slowest member). With ``remote`` (:data:`Remote`) the chunks are computed by it instead,
    e.g. on the workers of a Dask cluster, each with its own copy of the program."""
    n = inputs.shape[0]
    size = _width(kind, n)
    distributed = remote is not None and n > 1
    compiled = None if distributed else obtain(kind, size, notify)
    if timing is not None and compiled is not None and compiled.source != "memory":
        timing["compile"] = timing.get("compile", 0.0) + compiled.seconds
        timing.setdefault("programs", []).append(compiled.source)
    if compiled is not None and n == 1:  # one impact: one call, none of the chunk bookkeeping
        start = time.perf_counter()
        out = compiled.call(inputs)
        if timing is not None:
            timing["run"] = timing.get("run", 0.0) + time.perf_counter() - start
        return out
    if size > 1 and n > size:
        given = dict(zip(impact_program.INPUTS, inputs.T))
        sc = impact_scales(
            *(given[name] for name in ("R_eff", "E_eff", "m_eff", "gamma", "v_impact"))
        )
        order = np.lexsort((given["v_impact"] / sc.V, sc.kappa))
    else:
        order = np.arange(n)
    chunks = [order[lo : lo + size] for lo in range(0, n, size)]

    def call(idx: np.ndarray) -> list[np.ndarray]:
        if compiled is None:  # (distributed: the workers call their own)
            raise RuntimeError("no local program to call")
        return compiled.call(inputs[padded(idx, size)])

    start = time.perf_counter()
    if remote is not None and distributed:
        blocks = [inputs[padded(idx, size)] for idx in chunks]
        pieces = remote(blocks, size)
    elif len(chunks) <= (
        ONE_BY_ONE if size == 1 else 1
    ):  # a pool's start-up would cost more than it saves
        pieces = [call(idx) for idx in chunks]
    else:
        with concurrent.futures.ThreadPoolExecutor(
            max_workers=min(len(chunks), os.cpu_count() or 1)
        ) as pool:
            results = pool.map(call, chunks)
            if progress:
                from tqdm import tqdm

                results = tqdm(
                    results,
                    total=len(chunks),
                    unit="chunk",
                    desc=f"integrating {n} impacts",
                    leave=False,
                )
            pieces = list(results)
    if timing is not None:
        timing["run"] = timing.get("run", 0.0) + time.perf_counter() - start
    return [
        _unsort(order, [idx.size for idx in chunks], [p[i] for p in pieces])
        for i in range(len(pieces[0]))
    ]


def padded(idx: np.ndarray, size: int) -> np.ndarray:
    """A chunk's row indices padded to ``size`` by repeating its last."""
    return idx if idx.size == size else np.concatenate([idx, np.full(size - idx.size, idx[-1])])


def _unsort(order: np.ndarray, sizes: list[int], parts: list[np.ndarray]) -> np.ndarray:
    """The chunks' values (each cut to its impacts, without the padding) in the callers' order."""
    if len(parts) == 1:
        return parts[0][: sizes[0]].copy() if sizes[0] < parts[0].shape[0] else parts[0]
    sorted_values = np.concatenate([part[:size] for part, size in zip(parts, sizes)])
    out = np.empty_like(sorted_values)
    out[order] = sorted_values
    return out
