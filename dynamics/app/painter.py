"""The figures of a scene run, drawn by a process of their own: the painter.

matplotlib's import (~0.35 s) and the drawing (~0.4 s for the four scene figures) were most of a
warm default run. A painter started at the beginning of the run imports matplotlib while the run
computes, on another core, makes the figures' blank axes while it waits, and the run hands it the
figures' data at the end. It is a plain interpreter running :func:`serve` (multiprocessing would
import the caller's main module again).

Once the data is there the run only waits, so the painter shares the figures out between the
cores it may use: it forks a copy of itself for each share but its own (a fork of a process that
has imported matplotlib costs ~ms, where a second painter started beside the run had to import it
too, and made the run slower on two cores). The copies draw at the same time, and the painter
answers once all have. It forks only where that is safe, on Linux with a single thread (BLAS
libraries start worker threads at numpy's import unless told not to: the painter is started with
one BLAS thread); elsewhere it draws every figure itself. On Linux the painter and its copies die
with their parent (``PR_SET_PDEATHSIG``): ending the painter ends its copies, and a run that is
killed leaves nothing drawing into its staging folder.

The protocol is one pickle each way: the arguments of :func:`dynamics.app.figures.scene_figures` on
stdin (the figures' names and their :class:`~dynamics.app.figures.Style` last), then the list of
names (or the exception) on stdout. A painter that cannot start,
dies, hangs or answers nonsense costs nothing but time: the figures are then drawn in the calling
process. Figures go into the run's staging folder, so a painter killed halfway leaves no output.
"""

from __future__ import annotations

import ctypes
import io
import os
import pickle
import selectors
import signal
import subprocess
import sys
import threading
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .figures import Style

# dynamics.app.figures is imported only inside the functions that draw: the command line imports
# this module first thing, to start the painters before it loads the scene, and figures brings
# numpy and the physics (~0.1 s) that would delay them.

#: Seconds the figures may take in the painter before they are drawn in the caller instead.
TIMEOUT = 300
#: The painter's environment on top of the caller's: BLAS libraries without worker threads (the
#: painter needs none, and a process with threads must not fork).
_ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def start() -> list[Painter]:
    """The painter of one scene run, as a list (the run takes any number): none where no process
    can be started. One is enough: it draws on every core it may use (see the module docstring)."""
    p = Painter.start()
    return [] if p is None else [p]


def close_all(painters) -> None:
    """:meth:`Painter.close` each of ``painters``."""
    for p in painters:
        p.close()


class Painter:
    """A painter process, started by :meth:`start`: :meth:`send` hands it its one job,
    :meth:`answer` waits for what it drew, and :meth:`close` ends it (safe to call at any time,
    and more than once)."""

    def __init__(self, process: subprocess.Popen):
        self.process = process

    @classmethod
    def start(cls) -> Painter | None:
        """A new painter, or None where no process can be started."""
        try:
            return cls(
                subprocess.Popen(
                    [sys.executable, "-c", "from dynamics.app.painter import serve; serve()"],
                    stdin=subprocess.PIPE,
                    stdout=subprocess.PIPE,
                    stderr=subprocess.DEVNULL,
                    env=dict(os.environ, **_ONE_THREAD),
                )
            )
        except OSError:
            return None

    def send(self, job: tuple) -> bool:
        """Hand over the arguments of ``scene_figures``, its ``names`` and ``style`` last; False if
        the painter is gone. The job is larger than a pipe holds and the painter reads it only once
        it is ready, so a thread of its own writes it: the caller goes on at once, and a painter
        that hangs costs at most :data:`TIMEOUT` in :meth:`answer`, which then ends it."""
        stdin = self.process.stdin
        if stdin is None or self.process.poll() is not None:
            return False
        self.process.stdin = None  # the writer owns the pipe now, and closes it
        threading.Thread(target=_write, args=(stdin, pickle.dumps(job)), daemon=True).start()
        return True

    def answer(self) -> list[str] | None:
        """The painter's answer to :meth:`send`: the file names, or None if it failed (it is then
        ended). The answer is read to the end of its pipe, which the painter closes before it
        exits: its exit is not waited for. An exception raised in the painter is raised here."""
        stdout = self.process.stdout
        if stdout is None:
            return None
        try:
            answer = pickle.loads(_read(self.process, TIMEOUT))
        except Exception:  # the process died, hung or answered nonsense
            self.close()
            return None
        if isinstance(answer, Exception):
            raise answer
        return answer if isinstance(answer, list) else None

    def close(self) -> None:
        """End the painter if it still runs (its copies end with it: :func:`_die_with_parent`),
        close its pipes and reap it."""
        process = self.process
        if process.poll() is None:
            process.kill()
        for pipe in (process.stdin, process.stdout):
            if pipe is not None and not pipe.closed:
                pipe.close()
        process.stdin = process.stdout = None
        process.wait()


def _write(pipe, payload: bytes) -> None:
    """``payload`` into ``pipe``, which is then closed; a painter that went away meanwhile (a
    broken pipe) is found out by :meth:`Painter.answer`."""
    try:
        pipe.write(payload)
    except (OSError, ValueError):
        pass
    finally:
        try:
            pipe.close()
        except (OSError, ValueError):
            pass


def _read(process: subprocess.Popen, timeout: float) -> bytes:
    """All of ``process``'s stdout, up to its end; ``TimeoutError`` if it says nothing for
    ``timeout`` seconds."""
    stdout = process.stdout
    assert stdout is not None
    chunks: list[bytes] = []
    with selectors.DefaultSelector() as selector:
        selector.register(stdout, selectors.EVENT_READ)
        while True:
            if not selector.select(timeout):
                raise TimeoutError("the painter did not answer")
            chunk = os.read(stdout.fileno(), 1 << 16)  # unbuffered: select sees all there is
            if not chunk:
                return b"".join(chunks)
            chunks.append(chunk)


def serve() -> None:
    """The painter's process: make matplotlib draw one small figure at once (its import, a font
    and the mathtext parser), while the parent computes; then read the job, draw, answer, and
    exit without the interpreter's teardown (nothing of it is needed once the answer is out)."""
    from .figures import warm_up  # (only when drawing: see the imports)

    _die_with_parent()  # a run that is killed leaves no painter drawing into its staging folder
    warm_up(io.BytesIO())
    _prepare_while_waiting()
    job = sys.stdin.buffer.read()
    if not job:  # the parent needs no figures after all
        os._exit(0)
    answer: list[str] | Exception
    try:
        *arguments, names, style = pickle.loads(job)
        answer = draw(tuple(arguments), tuple(names), _cores(), style)
    except Exception as exc:  # handed to the parent, which raises it
        answer = exc
    sys.stdout.buffer.write(pickle.dumps(answer))
    sys.stdout.buffer.flush()
    os._exit(0)


def _prepare_while_waiting() -> None:
    """Make the blank figures ahead (:func:`dynamics.app.figures.prepare`), the costliest first, one
    at a time for as long as the job has not come: made once it is there, they would hold up the
    forks by more than they save. (Where a pipe cannot be polled, on Windows, none is made.)"""
    from .figures import BY_COST, prepare  # (only when drawing: see the imports)

    if os.name != "posix":
        return
    with selectors.DefaultSelector() as selector:
        selector.register(sys.stdin, selectors.EVENT_READ)
        for name in BY_COST:
            if selector.select(timeout=0):
                return
            prepare([name])


def draw(
    arguments: tuple, names: tuple[str, ...], cores: int, style: Style | None = None
) -> list[str]:
    """The figures ``names`` of :func:`dynamics.app.figures.scene_figures` in ``style`` (default:
    its default; ``arguments``: the others), shared out between ``cores`` processes: this one and
    a fork of it for each other share. Returns the names once every copy has drawn its share; a
    share whose copy failed to start or died is drawn here, and an exception raised in a copy is
    raised here."""
    from .figures import Style, shares  # (only when drawing: see the imports)

    style = style or Style()
    mine, *others = shares(max(1, min(cores, len(names))), names)
    copies = [(share, _fork(arguments, share, style)) for share in others]
    try:
        _draw_share(arguments, mine, style)
    finally:  # every copy is done before the answer: the run then commits the folder
        answers = [(share, _answer_of(copy)) for share, copy in copies]
    for share, answer in answers:
        if isinstance(answer, Exception):
            raise answer
        if answer is None:
            _draw_share(arguments, share, style)
    return list(names)


def _draw_share(arguments: tuple, share: tuple[str, ...], style: Style) -> list[str]:
    """:func:`dynamics.app.figures.scene_figures` of ``arguments`` for the figures ``share``."""
    from .figures import scene_figures  # (only when drawing: see the imports)

    pair, result, representatives, separation, folder = arguments
    return scene_figures(pair, result, representatives, separation, folder, share, style)


def _cores() -> int:
    """How many processes may draw at once: the cores this process may use (its CPU affinity and
    its cgroup's CPU quota), where forking is safe (Linux, and no thread but this one: a fork
    keeps only the calling thread); else one."""
    if not sys.platform.startswith("linux"):
        return 1
    try:
        if len(os.listdir("/proc/self/task")) != 1:
            return 1
        cores = len(os.sched_getaffinity(0))
    except OSError:  # no /proc (some sandboxes): draw alone
        return 1
    return max(1, min(cores, _cgroup_quota() or cores))


def _cgroup_quota() -> int | None:
    """The CPUs this process's cgroup (v2) may use, rounded up; None where there is no limit or
    it cannot be read (a container's --cpus, which the affinity does not show)."""
    try:
        quota, period = open("/sys/fs/cgroup/cpu.max").read().split()[:2]
        return None if quota == "max" else -(-int(quota) // int(period))
    except (OSError, ValueError):
        return None


def _die_with_parent(parent: int | None = None) -> None:
    """Have Linux kill this process when its parent ends (``prctl(PR_SET_PDEATHSIG)``), so that
    no painter or copy outlives the process that waits for it; exit now if ``parent`` (its pid)
    is already gone. Elsewhere nothing (the painter forks only on Linux)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if parent is not None and os.getppid() != parent:
        os._exit(0)


def _fork(arguments: tuple, share: tuple[str, ...], style: Style) -> tuple[int, int] | None:
    """A copy of this process that draws ``share`` and writes its answer (the names, or the
    exception) into a pipe: (its pid, the pipe's read end), or None if it could not start."""
    painter = os.getpid()
    read, write = os.pipe()
    try:
        pid = os.fork()
    except OSError:
        os.close(read)
        os.close(write)
        return None
    if pid == 0:  # the copy: off the parent's answer pipe, so that the run reads to its end
        try:
            _die_with_parent(painter)
            os.close(read)
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            answer: list[str] | Exception = _draw_share(arguments, share, style)
        except Exception as exc:
            answer = exc
        finally:
            try:
                with os.fdopen(write, "wb") as pipe:
                    pipe.write(pickle.dumps(answer))
            finally:
                os._exit(0)
    os.close(write)
    return pid, read


def _answer_of(copy: tuple[int, int] | None) -> list[str] | Exception | None:
    """What a copy from :func:`_fork` answered, once it has ended; None if it did not start or
    answered nothing (it died)."""
    if copy is None:
        return None
    pid, read = copy
    with os.fdopen(read, "rb") as pipe:
        payload = pipe.read()
    os.waitpid(pid, 0)
    try:
        answer = pickle.loads(payload)
    except Exception:
        return None
    return answer if isinstance(answer, (list, Exception)) else None
