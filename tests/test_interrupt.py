"""Ctrl-C (SIGINT) in the command: one line on stderr saying what was kept, exit status 130, no
traceback, and no file half-written (tested on a real process: a streamed sweep, a scene run over
an earlier one, the LAMMPS check and the benchmark)."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dynamics.app.scene import default_scene_text

pytestmark = pytest.mark.slow

BASE = default_scene_text()
SPEEDS = next(line for line in BASE.splitlines() if line.startswith("v_over_v_stick ="))
REQUESTS = 'requests = ["outcomes", "verification", "figures"]'


#: ``python -m dynamics`` with SIGINT handled as a terminal's Ctrl-C is: Python's handler, also
#: where the tests run with SIGINT ignored (a process started so keeps it ignored, and Python then
#: installs no handler). No preexec_fn: a fork of this process, which holds JAX's threads, could
#: deadlock.
_CONSOLE = (
    "import runpy, signal; signal.signal(signal.SIGINT, signal.default_int_handler); "
    "runpy.run_module('dynamics', run_name='__main__', alter_sys=True)"
)


def _start(*arguments: str, cwd: Path) -> subprocess.Popen:
    """The console command ``python -m dynamics ARGUMENTS``, running."""
    return subprocess.Popen(
        [sys.executable, "-c", _CONSOLE, *arguments],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _interrupt_when(process: subprocess.Popen, ready, timeout: float = 300.0) -> tuple[str, str]:
    """SIGINT to ``process`` once ``ready()`` is true; its stdout and stderr once it has ended."""
    deadline = time.monotonic() + timeout
    while not ready():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the process never got to the point to interrupt"
        time.sleep(0.02)
    process.send_signal(signal.SIGINT)
    return process.communicate(timeout=120)


def _one_line(stderr: str) -> str:
    """The interrupt's line, checked: the last of stderr, with no traceback anywhere."""
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    last = stderr.replace("\r", "\n").strip().splitlines()[-1]
    assert last.startswith("jkr-impact: interrupted"), stderr
    return last


def _leftovers(folder: Path) -> list[str]:
    """What a run leaves half-done beside or in an output: staging folders, partial chunks,
    temporary files."""
    return sorted(
        str(p.relative_to(folder))
        for p in folder.rglob("*")
        if any(mark in p.name for mark in (".staging-", ".partial-", ".removed-", ".benchmark-"))
    )


def test_an_interrupted_sweep_keeps_its_finished_chunks_and_says_so(tmp_path):
    scene = tmp_path / "sweep.toml"
    scene.write_text(
        BASE.replace(SPEEDS, "v_over_v_stick = { start = 0.5, stop = 50, num = 2000000 }").replace(
            REQUESTS, 'requests = ["outcomes", "verification"]\nchunk = 8192'
        )
    )
    process = _start("run", str(scene), "--out", "out", cwd=tmp_path)

    def chunks() -> list[Path]:
        return [p for p in tmp_path.glob(".out.sweep-*/chunk-*") if p.is_dir()]

    _, stderr = _interrupt_when(process, lambda: len(chunks()) >= 2)
    assert process.returncode == 130, stderr
    line = _one_line(stderr)
    match = re.fullmatch(
        r"jkr-impact: interrupted: (\d+) of (\d+) chunks kept in (.+); run the same command to "
        r"resume \(out is as it was\)",
        line,
    )
    assert match, line
    kept, total, store = int(match[1]), int(match[2]), Path(match[3])
    assert total == 2000000 // 8192 + 1 and 2 <= kept < total
    assert store.parent == tmp_path and len(chunks()) == kept  # every finished chunk, no other
    assert not (tmp_path / "out").exists()  # the output: absent, as before the run
    assert _leftovers(tmp_path) == []  # no staging folder, no chunk half-stored


def test_an_interrupted_scene_run_leaves_the_earlier_run_as_it_was(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(
        BASE.replace(REQUESTS, 'requests = ["outcomes", "verification", "trajectories", "figures"]')
    )
    first = subprocess.run(
        [sys.executable, "-m", "dynamics", "run", str(scene), "--quiet", "--out", "out"],
        cwd=tmp_path,
        capture_output=True,
        timeout=600,
    )
    assert first.returncode == 0, first.stderr
    out = tmp_path / "out"
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    process = _start("run", str(scene), "--out", "out", cwd=tmp_path)
    _, stderr = _interrupt_when(process, lambda: any(tmp_path.glob(".out.staging-*")))
    assert process.returncode == 130, stderr
    assert _one_line(stderr) == "jkr-impact: interrupted: nothing was written; out is as it was"
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert _leftovers(tmp_path) == []


def test_an_interrupted_lammps_check_writes_nothing(tmp_path):
    pytest.importorskip("lammps")
    line = (
        "pair_coeff * * jkr 7.2e10 5e13 0.17 0.03 damping viscoelastic "
        "tangential linear_nohistory 0 0"
    )
    arguments = ("lammps", line, "--radius", "5e-6", "--density", "2200", "--out", "check")
    process = _start(*arguments, cwd=tmp_path)
    # LAMMPS starts after the exact impact is integrated: interrupt once its folder is claimed
    _, stderr = _interrupt_when(process, lambda: any(tmp_path.glob(".check.staging-*")))
    assert process.returncode == 130, stderr
    assert _one_line(stderr) == "jkr-impact: interrupted: nothing was written; check is as it was"
    assert not (tmp_path / "check").exists() and _leftovers(tmp_path) == []


def test_an_interrupted_benchmark_leaves_no_partial_file(tmp_path):
    process = _start("bench", "--quick", "--out", "bench", cwd=tmp_path)
    started = time.monotonic()
    _, stderr = _interrupt_when(process, lambda: time.monotonic() - started > 8.0)
    assert process.returncode == 130, stderr
    assert "the benchmark stopped before its results" in _one_line(stderr)
    written = sorted(os.listdir(tmp_path / "bench")) if (tmp_path / "bench").exists() else []
    assert written == [] and _leftovers(tmp_path) == []
