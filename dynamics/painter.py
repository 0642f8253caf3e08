"""The figures of a scene run, drawn by a process of their own: the painter.

matplotlib's import (~0.35 s) and the drawing (~0.4 s for the four scene figures) were most of a
warm default run. A painter started at the beginning of the run imports matplotlib while the run
computes, on another core, and the run hands it the figures' data at the end. It is a plain
interpreter running :func:`serve` (multiprocessing would import the caller's main module again).

The protocol is one pickle each way: the arguments of :func:`dynamics.figures.scene_figures` on
stdin, then the list of file names (or the exception) on stdout. A painter that cannot start,
dies, hangs or answers nonsense costs nothing but time: the figures are then drawn in the calling
process. Figures go into the run's staging folder, so a painter killed halfway leaves no output.
"""

from __future__ import annotations

import pickle
import subprocess
import sys
import threading

#: Seconds the figures may take in the painter before they are drawn in the caller instead.
TIMEOUT = 300


def start() -> list[Painter]:
    """Painters for one scene run: two where the machine has the cores for them to draw at the
    same time (each draws a share of the figures, dynamics.figures.shares), else one; none where
    no process can be started."""
    import os

    count = 2 if (os.cpu_count() or 1) >= 4 else 1
    return [p for p in (Painter.start() for _ in range(count)) if p is not None]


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
                    [sys.executable, "-c", "from dynamics.painter import serve; serve()"],
                    stdin=subprocess.PIPE,
                    stdout=subprocess.PIPE,
                    stderr=subprocess.DEVNULL,
                )
            )
        except OSError:
            return None

    def send(self, job: tuple) -> bool:
        """Hand over the arguments of ``scene_figures``, its ``names`` included; False if the
        painter is gone. The job is larger than a pipe holds and the painter reads it only once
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
        """End the painter if it still runs, close its pipes and reap it."""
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
    import os
    import selectors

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
    import io
    import os

    from .figures import scene_figures, warm_up

    warm_up(io.BytesIO())
    job = sys.stdin.buffer.read()
    if not job:  # the parent needs no figures after all
        os._exit(0)
    answer: list[str] | Exception
    try:
        answer = scene_figures(*pickle.loads(job))
    except Exception as exc:  # handed to the parent, which raises it
        answer = exc
    sys.stdout.buffer.write(pickle.dumps(answer))
    sys.stdout.buffer.flush()
    os._exit(0)
