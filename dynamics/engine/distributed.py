"""Impacts on a Dask distributed cluster, for sweeps that outgrow one machine.

``jkr-impact run SCENE.toml --scheduler tcp://host:8786`` sends the chunks of a streamed sweep
(:mod:`dynamics.app.sweep`) to the cluster's workers; ``simulate_impacts(..., client=client)`` sends
the chunks of one batch. A worker is a Python process with this package installed: it compiles the
impact program once (or loads it from its disk cache, :mod:`dynamics.engine.cache`) and reuses it
from memory for every later chunk (:mod:`dynamics.engine.executor`). Results come back to the
caller, which writes the files: the output is the same whichever workers computed it.

At most ``IN_FLIGHT`` chunks a worker thread are submitted at any time, so the results waiting to be
collected, and the caller's memory, stay bounded however long the sweep.
"""

from __future__ import annotations

import functools
import uuid
import warnings
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from ..physics.validation import InputError
from . import executor, provenance

if TYPE_CHECKING:
    from distributed import Client

    from ..numerics.settings import Settings

#: What the function mapped over the cluster returns, and what it is handed (a scene).
R = TypeVar("R")
S = TypeVar("S")
#: Chunks submitted a worker thread at a time (one running, one queued behind it).
IN_FLIGHT = 2
#: Impacts a task of :func:`run_chunks` (16 calls of the wide program,
#: dynamics.engine.executor.WIDE).
BATCH_CHUNK = 8192
#: Seconds to wait for a scheduler to answer.
CONNECT_TIMEOUT = 20


def connect(address: str) -> Client:
    """A client of the scheduler at ``address`` (e.g. ``tcp://host:8786``), or InputError."""
    try:
        from distributed import Client
    except ImportError:
        raise InputError(
            "--scheduler needs Dask distributed: pip install 'jkr-impact[sweep]'"
        ) from None
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(
            f"--scheduler {address!r}: no Dask scheduler answered there ({exc}); give the "
            "address a `dask scheduler` prints, e.g. tcp://host:8786"
        ) from None
    try:
        check_workers(client)
    except InputError:
        client.close()
        raise
    return client


def check_workers(client: Client) -> None:
    """InputError unless the cluster has a worker (waiting CONNECT_TIMEOUT for one) and every
    worker runs this process's code and library versions: a chunk is filed under the key of the
    code that computes it (:func:`dynamics.engine.provenance.code_version`)."""
    try:
        client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
    except TimeoutError:
        raise InputError(
            f"the Dask cluster at {client.scheduler.address} has no worker (waited "
            f"{CONNECT_TIMEOUT} s); start one with `dask worker ADDRESS`"
        ) from None
    theirs = set(client.run(_worker_code_version).values())
    if theirs != {provenance.code_version()}:
        raise InputError(
            "the Dask workers run other code or library versions than this process "
            f"({len(theirs)} distinct): install the same jkr-impact, JAX and NumPy on every worker"
        )


def _worker_code_version() -> str:
    """What :func:`check_workers` runs on each worker: that worker's own code version."""
    return provenance.code_version()


def map_chunks(
    client: Client,
    function: Callable[[S, int, int], R],
    scene: S,
    size: int,
    indices: Sequence[int],
) -> Iterator[tuple[int, R]]:
    """``(i, function(scene, i, size))`` for every i of ``indices``, computed on the cluster, in the
    order they finish; the scene is sent to the workers once."""
    if not indices:
        return iter(())
    check_workers(client)
    shared = client.scatter(scene, broadcast=True)
    tasks = [(shared, index, size) for index in indices]
    return _windowed(client, function, tasks, "chunk", [(scene, index, size) for index in indices])


def run_chunks(
    client: Client,
    blocks: list[np.ndarray],
    width: int,
    settings: Settings,
    timing: dict | None,
) -> list[list[np.ndarray]]:
    """The impact program's outputs for each block of ``width`` input rows, in order, computed on
    the cluster's workers, each with the program of ``width`` and ``settings`` from its own memory
    (its disk cache, or compiled once); the workers' compile or load times are added to
    ``timing``."""
    check_workers(client)
    threads = max(1, sum(client.nthreads().values()))
    group = max(
        1, min(BATCH_CHUNK // width, -(-len(blocks) // (IN_FLIGHT * threads)))
    )  # every thread busy
    tasks = [(blocks[lo : lo + group], width, settings) for lo in range(0, len(blocks), group)]
    outputs: dict[int, list] = {}
    for index, (values, source, seconds) in _windowed(client, _run_blocks, tasks, "blocks"):
        outputs[index] = values
        if timing is not None and source != "memory":
            timing["compile"] = timing.get("compile", 0.0) + seconds
            timing.setdefault("programs", []).append(source)
    return [piece for index in range(len(tasks)) for piece in outputs[index]]


def remote(client: Client, settings: Settings, timing: dict | None) -> executor.Remote:
    """The blocks of :func:`dynamics.engine.executor.run` computed on the cluster of ``client``
    (:func:`run_chunks`)."""
    return functools.partial(run_chunks, client, settings=settings, timing=timing)


def _run_blocks(
    blocks: list[np.ndarray], width: int, settings: Settings
) -> tuple[list[list[np.ndarray]], str, float]:
    """On a worker: the program's outputs for each block, and where its program came from."""
    compiled = executor.program(width, settings)
    values = [compiled.call(block) for block in blocks]
    return values, compiled.source, compiled.seconds


def _windowed(
    client: Client,
    function: Callable[..., R],
    tasks: list[tuple],
    name: str,
    here: list[tuple] | None = None,
) -> Iterator[tuple[int, R]]:
    """``(i, function(*tasks[i]))`` in the order they finish, with at most IN_FLIGHT tasks a worker
    thread submitted at a time. ``here``: each task's arguments as they are in this process (where
    ``tasks`` hold futures of scattered data), for a task computed here instead.

    Every result comes with the code version of the worker that computed it (:func:`_stamped`),
    checked against this process's: a worker that runs other code (one that joined after
    :func:`check_workers`, or whose installation changed) has its result refused and recomputed
    here, and is retired from the cluster, with one :class:`OtherCodeWarning` a worker. A result
    is never filed under a key of code that did not compute it."""
    from distributed import as_completed

    run = uuid.uuid4().hex[:12]
    pending = iter(enumerate(tasks))
    futures: dict = {}
    finished = as_completed()
    ours = provenance.code_version()

    def submit() -> None:
        item = next(pending, None)
        if item is not None:
            key = f"jkr-impact-{name}-{run}-{item[0]}"
            future = client.submit(_stamped, function, *item[1], key=key)
            futures[future] = item[0]
            finished.add(future)

    try:
        for _ in range(IN_FLIGHT * max(1, sum(client.nthreads().values()))):
            submit()
        for future in finished:
            index = futures.pop(future)
            version, worker, value = future.result()  # a worker's exception is raised here
            future.release()
            if version != ours:
                _refuse(client, worker)
                value = function(*(here or tasks)[index])
            submit()
            yield index, value
    finally:  # an error, or a caller that stops early: nothing of this run left on the cluster
        if futures:
            client.cancel(list(futures))


class OtherCodeWarning(UserWarning):
    """A Dask worker runs other code or library versions than this process: its results are
    refused (and computed here) and it is retired from the cluster."""


def _stamped(function: Callable[..., R], *args) -> tuple[str, str, R]:
    """On a worker: the code version of this worker, its address, and ``function(*args)``."""
    from distributed import get_worker  # (on a worker: distributed is imported there)

    return provenance.code_version(), get_worker().address, function(*args)


def _refuse(client: Client, worker: str) -> None:
    """Retire ``worker``, which computed a result with other code, warning once for it."""
    if worker in _refused:
        return
    _refused.add(worker)
    warnings.warn(
        f"the Dask worker {worker} runs other code or library versions than this process (code "
        f"version {provenance.code_version()[:12]}…): its results are refused and computed here, "
        "and it is retired from the cluster; install the same jkr-impact, JAX and NumPy on every "
        "worker",
        OtherCodeWarning,
        stacklevel=4,
    )
    try:
        client.retire_workers([worker], close_workers=True)
    except Exception:  # (already gone: nothing more to take from it)
        pass


#: Workers found running other code, in this process: each is warned of once.
_refused: set[str] = set()
