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
import socket
import time
import uuid
import warnings
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import CancelledError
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
#: Seconds to wait for a scheduler to answer (its TCP connection and its first message), and for a
#: cluster to have a worker.
CONNECT_TIMEOUT = 10
#: The schemes of a scheduler's address that a run can use, and the one a bare HOST:PORT has.
SCHEMES = ("tcp",)
#: A scheduler's port where the address names none (Dask's default).
DEFAULT_PORT = 8786
#: What a Dask scheduler's first message (its handshake) holds: a run waits for it, no longer than
#: CONNECT_TIMEOUT, before it hands the address to Dask (whose client waits for ever on a listener
#: that never speaks).
HANDSHAKE = b"pickle-protocol"


def connect(address: str) -> Client:
    """A client of the scheduler at ``address`` (``tcp://host:8786``, or ``host:8786``), or
    InputError: for a scheme other than :data:`SCHEMES`, an address where nothing listens, or a
    listener that has not sent a Dask scheduler's handshake within CONNECT_TIMEOUT seconds."""
    try:
        from distributed import Client
    except ImportError:
        raise InputError(
            "--scheduler needs Dask distributed: pip install 'jkr-impact[sweep]'"
        ) from None
    host, port = _endpoint(address)
    _expect_scheduler(address, host, port)
    try:
        client = Client(f"tcp://{host}:{port}", timeout=CONNECT_TIMEOUT)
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


def _endpoint(address: str) -> tuple[str, int]:
    """The host and port of a scheduler's address, or InputError naming what is accepted."""
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    accepted = f"accepted: {', '.join(f'{s}://HOST:PORT' for s in SCHEMES)} or HOST:PORT"
    if scheme.lower() not in SCHEMES:
        raise InputError(
            f"--scheduler {address!r}: the scheme {scheme + '://'!r} is not supported; {accepted}"
        )
    host, colon, port = rest.rstrip("/").rpartition(":")
    if not colon:
        host, port = rest.rstrip("/"), str(DEFAULT_PORT)
    host = host.strip("[]")  # an IPv6 address in brackets
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise InputError(f"--scheduler {address!r} is not a scheduler's address; {accepted}")
    return host, int(port)


def _expect_scheduler(address: str, host: str, port: int) -> None:
    """InputError unless a Dask scheduler's handshake comes from host:port within
    CONNECT_TIMEOUT seconds (a scheduler sends it as soon as it accepts a connection)."""
    deadline = time.monotonic() + CONNECT_TIMEOUT
    heard = b""
    try:
        with socket.create_connection((host, port), timeout=CONNECT_TIMEOUT) as probe:
            while HANDSHAKE not in heard and len(heard) < 4096:
                probe.settimeout(max(deadline - time.monotonic(), 0.001))
                data = probe.recv(4096)
                if not data:
                    break
                heard += data
    except TimeoutError:
        pass
    except OSError as exc:
        raise InputError(
            f"--scheduler {address!r}: no Dask scheduler answered there ({exc.strerror or exc}); "
            "give the address a `dask scheduler` prints, e.g. tcp://host:8786"
        ) from None
    if HANDSHAKE not in heard:
        said = f"it sent {heard[:40]!r}" if heard else "it said nothing"
        raise InputError(
            f"--scheduler {address!r}: what listens there is not a Dask scheduler ({said} within "
            f"{CONNECT_TIMEOUT} s); give the address a `dask scheduler` prints, e.g. "
            "tcp://host:8786"
        )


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
    lost_errors = _lost_errors()
    run = uuid.uuid4().hex[:12]
    pending = iter(enumerate(tasks))
    futures: dict = {}
    ours = provenance.code_version()

    def submit() -> None:
        item = next(pending, None)
        if item is not None:
            key = f"jkr-impact-{name}-{run}-{item[0]}"
            future = client.submit(_stamped, function, *item[1], key=key)
            futures[future] = item[0]

    try:
        for _ in range(IN_FLIGHT * max(1, sum(client.nthreads().values()))):
            submit()
        while futures:
            for future in _finished(client, futures):
                index = futures.pop(future)
                try:
                    version, worker, value = future.result()  # a worker's exception is raised here
                except lost_errors:  # (by Dask, not by this run: its scheduler went away)
                    raise _lost(client) from None
                future.release()
                if version != ours:
                    _refuse(client, worker)
                    value = function(*(here or tasks)[index])
                submit()
                yield index, value
    finally:  # an error, or a caller that stops early: nothing of this run left on the cluster
        if futures:
            client.cancel(list(futures))


#: Seconds between looks at the cluster while no result comes back.
WATCH = 1.0


class ClusterLost(InputError):
    """The Dask scheduler went away during a run, or the cluster has had no worker for
    CONNECT_TIMEOUT seconds (all of them killed): nothing would ever come back."""


def _finished(client: Client, futures: dict) -> list:
    """The futures of ``futures`` that are done, waiting for at least one; ClusterLost where the
    scheduler is gone or the cluster has had no worker for CONNECT_TIMEOUT seconds."""
    from distributed import wait

    lost_errors = _lost_errors()
    without_workers = None
    while True:
        try:
            done, _ = wait(list(futures), timeout=WATCH, return_when="FIRST_COMPLETED")
        except TimeoutError:  # (distributed's wait raises it where none finished in time)
            done = set()
        except lost_errors:  # (by Dask, not by this run: its scheduler went away)
            raise _lost(client) from None
        if done:
            return list(done)
        if client.status not in ("running", "connecting"):
            raise ClusterLost(f"the Dask scheduler at {_address(client)} is gone")
        if client.scheduler_info().get("workers"):
            without_workers = None
        elif without_workers is None:
            without_workers = time.monotonic()
        elif time.monotonic() - without_workers > CONNECT_TIMEOUT:
            raise ClusterLost(
                f"the Dask cluster at {_address(client)} has had no worker for "
                f"{CONNECT_TIMEOUT} s (all gone)"
            )


def _lost_errors() -> tuple[type[BaseException], ...]:
    """What Dask raises for a future whose scheduler went away: its tasks cancelled, or the
    connection closed (an OSError, told apart from a worker's own error by its type)."""
    from distributed.comm import CommClosedError

    return (CancelledError, CommClosedError)


def _lost(client: Client) -> ClusterLost:
    return ClusterLost(
        f"the Dask cluster at {_address(client)} lost this run's tasks: its scheduler, or its "
        "workers, went away"
    )


def _address(client: Client) -> str:
    scheduler = getattr(client, "scheduler", None)
    return str(getattr(scheduler, "address", None) or "its address")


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
