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
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from ..physics.validation import InputError
from . import executor, provenance
from .provenance import code_version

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
    if theirs != {code_version()}:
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
    return _windowed(client, function, [(shared, index, size) for index in indices], "chunk")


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
    client: Client, function: Callable[..., R], tasks: list[tuple], name: str
) -> Iterator[tuple[int, R]]:
    """``(i, function(*tasks[i]))`` in the order they finish, with at most IN_FLIGHT tasks a worker
    thread submitted at a time."""
    from distributed import as_completed

    run = uuid.uuid4().hex[:12]
    pending = iter(enumerate(tasks))
    futures: dict = {}
    finished = as_completed()

    def submit() -> None:
        item = next(pending, None)
        if item is not None:
            future = client.submit(function, *item[1], key=f"jkr-impact-{name}-{run}-{item[0]}")
            futures[future] = item[0]
            finished.add(future)

    try:
        for _ in range(IN_FLIGHT * max(1, sum(client.nthreads().values()))):
            submit()
        for future in finished:
            index = futures.pop(future)
            value = future.result()  # a worker's exception is raised here, with its message
            future.release()
            submit()
            yield index, value
    finally:  # an error, or a caller that stops early: nothing of this run left on the cluster
        if futures:
            client.cancel(list(futures))
