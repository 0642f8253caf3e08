"""The painter processes that draw a scene run's figures (dynamics.app.painter): the figures shared
out between them and the painter's forked copies, each written once, and every figure written
whatever happens to a painter or a copy."""

import os
import pickle
import signal
import subprocess
import sys
import time

import pytest

from dynamics.app import figures, painter
from dynamics.app.runner import run_scene
from dynamics.app.scene import default_scene_text, parse_scene

#: The default scene cut to four speeds: a short run that writes the four figures.
SCENE = default_scene_text().replace(
    "v_over_v_stick = [0.5, 0.9, 0.999, 1.001, 1.01, 1.1, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0, "
    "100.0]",
    "v_over_v_stick = [0.5, 2.0, 10.0, 100.0]",
)


def pngs(folder):
    return sorted(p.name for p in folder.iterdir() if p.suffix == ".png")


@pytest.mark.parametrize("names", [figures.SCENE_FIGURES, figures.SCENE_FIGURES[1:3]])
@pytest.mark.parametrize("count", [1, 2, 3, 4, 5])
def test_shares_split_the_figures_once_each(count, names):
    """Every figure asked for is in exactly one share, and no share is empty."""
    shares = figures.shares(count, names)
    assert len(shares) == min(count, len(names)) and all(shares)
    assert sorted(sum(shares, ())) == sorted(names)


class _Recorder:
    """Stands in for a painter: keeps the job it is sent and declines it (the run draws)."""

    job: tuple = ()

    def send(self, job):
        self.job = job
        return False

    def close(self):
        pass


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    """The figure job of a short scene run, as the run hands it to a painter (its folder left
    out)."""
    recorder = _Recorder()
    run_scene(
        parse_scene(SCENE),
        tmp_path_factory.mktemp("run") / "out",
        progress=False,
        painters=[recorder],  # type: ignore[list-item]
    )
    *arguments, _folder, _names, _style = recorder.job
    return tuple(arguments)


#: A fresh process (as a painter is: no JAX, one BLAS thread) that draws the scene figures with
#: dynamics.app.painter.draw on 4 "cores", counts its forks, and can make one copy fail or die.
_DRAW = """
import os, pickle, sys, time
from dynamics.app import figures, painter
arguments, folder, how = pickle.loads(open(sys.argv[1], "rb").read())
forks, fork = [], os.fork
def counted():
    pid = fork()
    if pid:
        forks.append(pid)
        if how == "hang" and len(forks) == 3:
            print(*forks, flush=True)  # the copies' pids, for the test to watch
    return pid
os.fork = counted
share = painter._draw_share
def failing(arguments, names, *style):
    if "energy.png" in names and os.getpid() != parent:
        if how == "raise":
            raise ValueError("no energy figure today")
        if how == "hang":
            time.sleep(60)
        os._exit(3)
    return share(arguments, names, *style)
parent = os.getpid()
painter._draw_share = failing
try:
    print(painter.draw((*arguments, folder), figures.SCENE_FIGURES, 4), len(forks))
except ValueError as exc:
    print("raised", exc, len(forks))
"""


def _drawing(job, folder, how=""):
    """The argv and environment of a fresh process that draws ``job`` into ``folder``."""
    path = folder.parent / f"job-{how or 'plain'}.pkl"
    path.write_bytes(pickle.dumps((job, folder, how)))
    return [sys.executable, "-c", _DRAW, str(path)], dict(os.environ, **painter._ONE_THREAD)


def _draw_in_a_fresh_process(job, folder, how=""):
    argv, env = _drawing(job, folder, how)
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


@pytest.mark.slow
@pytest.mark.parametrize("how", ["", "die"])
def test_the_painter_shares_the_figures_out_between_forked_copies(job, tmp_path, how):
    """On 4 cores the painter forks 3 copies and every figure is written once; a copy that dies
    has its share drawn by the painter itself."""
    folder = tmp_path / "figures"
    folder.mkdir()
    printed = _draw_in_a_fresh_process(job, folder, how)
    assert printed == f"{list(figures.SCENE_FIGURES)} 3"
    assert pngs(folder) == sorted(figures.SCENE_FIGURES)


@pytest.mark.slow
def test_an_exception_in_a_copy_is_raised_by_the_painter(job, tmp_path):
    folder = tmp_path / "figures"
    folder.mkdir()
    assert _draw_in_a_fresh_process(job, folder, "raise") == "raised no energy figure today 3"


def _gone(pid: int) -> bool:
    """Whether process ``pid`` has ended (a zombie not yet reaped by its new parent counts)."""
    try:
        with open(f"/proc/{pid}/status") as status:
            return any(line.split()[1:2] == ["Z"] for line in status if line.startswith("State"))
    except FileNotFoundError:
        return True


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks only on Linux")
def test_copies_end_with_their_painter(job, tmp_path):
    """A painter killed while a copy draws (the run's timeout, or the run killed) leaves no copy
    drawing into the staging folder: each copy dies with its parent (PR_SET_PDEATHSIG)."""
    folder = tmp_path / "figures"
    folder.mkdir()
    argv, env = _drawing(job, folder, "hang")
    process = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, text=True)
    try:
        copies = [int(pid) for pid in process.stdout.readline().split()]
        assert len(copies) == 3 and not any(_gone(pid) for pid in copies)
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=10)
        deadline = time.monotonic() + 10
        while not all(_gone(pid) for pid in copies) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert all(_gone(pid) for pid in copies)
    finally:
        process.kill()
        process.wait()


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks only on Linux")
def test_the_painter_forks_only_when_it_has_one_thread():
    """A fork keeps only the calling thread, so a painter draws on several cores only when it
    has no other: started with one BLAS thread it has none; with numpy's default BLAS threads
    (on a machine of several cores) it draws alone."""
    code = (  # as a painter is when its job comes: matplotlib imported and warmed up
        "import io, os; from dynamics.app import painter; "
        "from dynamics.app.figures import warm_up; "
        "warm_up(io.BytesIO()); "
        "print(painter._cores(), len(os.listdir('/proc/self/task')), "
        "min(len(os.sched_getaffinity(0)), painter._cgroup_quota() or 1000))"
    )
    plain = {k: v for k, v in os.environ.items() if k not in painter._ONE_THREAD}
    for env in (dict(plain, **painter._ONE_THREAD), plain):
        done = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
        )
        assert done.returncode == 0, done.stderr
        cores, threads, usable = map(int, done.stdout.split())
        assert cores == (usable if threads == 1 else 1)
        if env is not plain:
            assert threads == 1  # the painter's environment leaves it one thread: it forks


@pytest.mark.slow
def test_two_painters_draw_every_figure(tmp_path):
    """Two painters, each with its share (and each sharing it with its copies), write all four
    figures; both are ended by the run."""
    scene = parse_scene(SCENE)
    assert "v_over_v_stick = [0.5, 2.0, 10.0, 100.0]" in SCENE
    painters = [painter.Painter.start(), painter.Painter.start()]
    assert all(p is not None for p in painters)
    run = run_scene(scene, tmp_path / "out", progress=False, painters=painters)
    assert pngs(tmp_path / "out") == sorted(figures.SCENE_FIGURES)
    assert all(p.process.poll() is not None for p in painters)
    assert sorted(n for n in map(str, run.files) if n.endswith(".png")) == sorted(
        str(tmp_path / "out" / n) for n in figures.SCENE_FIGURES
    )


@pytest.mark.slow
def test_figures_of_a_dead_painter_are_drawn_by_the_run(tmp_path):
    """A painter that died before its job (killed here) costs nothing but time: its share is
    drawn in the calling process, and the other painter's share by that painter."""
    scene = parse_scene(SCENE)
    painters = [painter.Painter.start(), painter.Painter.start()]
    painters[0].process.kill()
    painters[0].process.wait()
    run_scene(scene, tmp_path / "out", progress=False, painters=painters)
    assert pngs(tmp_path / "out") == sorted(figures.SCENE_FIGURES)


def test_unneeded_painters_are_ended_at_once(tmp_path):
    """A run that writes no figures ends the painters it was given before it computes."""
    scene = parse_scene(
        SCENE.replace(
            'requests = ["outcomes", "verification", "figures"]', 'requests = ["outcomes"]'
        )
    )
    painters = painter.start()
    run_scene(scene, tmp_path / "out", progress=False, painters=painters)
    assert all(p.process.poll() is not None for p in painters)
    assert pngs(tmp_path / "out") == []


def _blanks_made() -> int:
    return sum(len(made) for made in figures._blanks.values())


@pytest.mark.slow
def test_figures_on_blanks_made_ahead_are_the_same_pixels(job, tmp_path):
    """figures.prepare makes the figures' axes and ticks before the data; every figure drawn on
    them is, pixel for pixel, the figure drawn on new ones, and each blank is used."""
    import numpy as np
    from PIL import Image

    new, ahead = tmp_path / "new", tmp_path / "ahead"
    new.mkdir()
    ahead.mkdir()
    figures.scene_figures(*job, new)
    figures.prepare()
    try:
        figures.scene_figures(*job, ahead)
        assert _blanks_made() == 0
    finally:
        figures._blanks.clear()
    for name in figures.SCENE_FIGURES:
        assert np.array_equal(
            np.asarray(Image.open(new / name)), np.asarray(Image.open(ahead / name))
        ), name


@pytest.mark.skipif(os.name != "posix", reason="a pipe is polled on POSIX only")
def test_the_painter_makes_blanks_only_until_the_job_comes(monkeypatch):
    """While nothing has come on stdin it makes a blank for each scene figure; once the job is
    there it makes none (they would hold up the drawing)."""
    read, write = os.pipe()
    with os.fdopen(read) as stdin, os.fdopen(write, "w") as parent:
        monkeypatch.setattr(sys, "stdin", stdin)
        try:
            painter._prepare_while_waiting()
            assert _blanks_made() == len(figures.SCENE_FIGURES)
            figures._blanks.clear()
            parent.write("the job")
            parent.flush()
            painter._prepare_while_waiting()
            assert _blanks_made() == 0
        finally:
            figures._blanks.clear()
