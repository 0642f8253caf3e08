"""Streamed sweeps (dynamics.app.sweep): chunked columnar output with units, the summary, resuming
after an interruption or a SIGKILL with the same bytes (a kill while the chunk store is removed
included), a chunk taken as finished only whole, one run at a time into an output, and flat
memory."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import fields, replace
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from dynamics.app import chunks, columns, sweep
from dynamics.app.scene import SceneError, parse_scene, solve_options
from dynamics.app.speeds import Speeds
from dynamics.physics import jkr
from dynamics.physics.results import BATCH_LEVEL, TRAJECTORY_FIELDS, ImpactResult

ROOT = Path(__file__).resolve().parent.parent

SWEEP = """
name = "sweep"
[body1]
radius = 5e-6
material = "silica"
[body2]
radius = 5e-6
material = "silica"
[contact]
gamma = 0.03
[impact]
v_over_v_stick = {{ start = 0.2, stop = 50.0, num = {num}, spacing = "log" }}
[solver]
method = "Tsit5"
rtol = 1e-8
atol = 1e-8
[output]
requests = {requests}
chunk = {chunk}
samples = 20
"""


def scene(num=2500, chunk=1000, requests='["outcomes"]'):
    return parse_scene(SWEEP.format(num=num, chunk=chunk, requests=requests), source="sweep.toml")


@pytest.mark.parametrize(
    "spacing, start, stop, num",
    [
        ("log", 1e-3, 7.0, 1001),
        ("linear", 0.5, 3.0, 777),
        ("log", 2.0, 2.0, 5),
        ("linear", 1.0, 1.0, 1),
    ],
)
def test_a_chunk_of_speeds_is_that_slice_of_numpy_s_range(spacing, start, stop, num):
    speeds = Speeds(start=start, stop=stop, num=num, spacing=spacing)
    whole = (np.geomspace if spacing == "log" else np.linspace)(start, stop, num)
    np.testing.assert_array_equal(speeds.array(), whole)
    np.testing.assert_array_equal(
        np.concatenate([speeds.chunk(lo, lo + 100) for lo in range(0, num, 100)]), whole
    )
    np.testing.assert_array_equal(speeds.extremes(), [whole.min(), whole.max()])


def test_every_result_field_has_a_unit():
    missing = [
        f.name
        for f in fields(ImpactResult)
        if f.name not in BATCH_LEVEL and f.name not in columns.UNITS
    ]
    assert not missing, f"add the units of {missing} to dynamics.app.columns.UNITS"


def test_streamed_outcomes_are_the_closed_form_of_every_speed_with_units(tmp_path):
    s = scene()
    run = sweep.run_sweep(s, tmp_path / "out", progress=False)
    f = pq.ParquetFile(tmp_path / "out" / "outcomes.parquet")
    assert f.metadata.num_row_groups == 3 and f.metadata.num_rows == 2500
    table = f.read()
    expected = jkr.impact_outcomes(s.pair, s.velocities, s.separation)  # the whole sweep at once
    assert set(table.column_names) == set(expected)
    for name, values in expected.items():
        np.testing.assert_array_equal(table.column(name).to_numpy(), values, err_msg=name)
        assert table.schema.field(name).metadata[b"unit"].decode() == columns.UNITS[name]
    about = json.loads(table.schema.metadata[columns.METADATA_KEY])
    assert about["units"]["force_max"] == "N" and "w = 2 gamma" in about["conventions"]
    data = json.loads((tmp_path / "out" / "results.json").read_text())
    assert data["summary"]["outcomes"]["columns"]["stuck"]["true"] == int(expected["stuck"].sum())
    assert data["summary"]["outcomes"]["columns"]["e_n"]["max"] == expected["e_n"].max()
    assert data["sweep"] == data["sweep"] | dict(
        impacts=2500, chunks=3, chunk=1000, computed=3, reused=0
    )
    # a streamed sweep writes CSV only when asked (table = true): here it did not
    assert not list((tmp_path / "out").glob("*.csv")) and not any(
        name.endswith(".csv") for name in data["files"]
    )
    sweep.run_sweep(replace(s, table=True), tmp_path / "csv", progress=False)
    csv = (tmp_path / "csv" / "outcomes.csv").read_text().splitlines()
    assert len(csv) == 2501 and csv[0].startswith('"v_impact [m/s]","e_n"')
    assert (
        "true: " in run.text() and len(run.text().splitlines()) < 40
    )  # a summary, not a line an impact
    assert not list(
        tmp_path.glob(".out.sweep-*")
    )  # the chunk store goes once the output is in place


@pytest.mark.slow
def test_streamed_integration_matches_the_batch_and_stores_the_trajectories_long(tmp_path):
    from dynamics.simulation.impact import simulate_impacts

    s = scene(num=1200, chunk=512, requests='["verification", "trajectories"]')
    run = sweep.run_sweep(s, tmp_path / "out", progress=False)
    sim = pq.read_table(tmp_path / "out" / "simulation.parquet")
    # one batch of every speed: its program chunks hold other neighbours than the sweep's chunks,
    # which moves the last bits of a vmapped solve (~1e-12 relative), never more than rounding
    batch = simulate_impacts(s.pair, s.velocities, **solve_options(s))
    for f in fields(ImpactResult):
        if f.name not in BATCH_LEVEL:
            got, want = (
                sim.column(f.name).to_numpy(zero_copy_only=False),
                np.asarray(getattr(batch, f.name)),
            )
            if want.dtype.kind == "f":
                _close(f.name, got, want, batch.kinetic_energy)
            else:
                np.testing.assert_array_equal(got, want, err_msg=f.name)
    quadrature = sim.column("contact_time_quadrature").to_numpy()
    rebound = ~batch.stuck
    assert np.max(np.abs(batch.contact_time[rebound] / quadrature[rebound] - 1.0)) < 1e-5
    de_n = sim.column("de_n").to_numpy()[rebound]
    assert run.summary["simulation"]["checks"]["max_abs_de_n"] == np.abs(de_n).max() < 1e-5
    # one long table, a row a sample: every impact's whole trajectory, in order
    import pandas as pd

    traj = pd.read_parquet(tmp_path / "out" / "trajectories.parquet")
    assert list(traj.columns) == ["impact", *TRAJECTORY_FIELDS]
    assert np.array_equal(np.unique(traj["impact"]), np.arange(1200))
    assert np.all(np.diff(traj["impact"].to_numpy()) >= 0)
    one = simulate_impacts(
        s.pair, s.velocities[700], trajectory=True, samples=s.samples, **solve_options(s)
    )
    rows = traj[traj["impact"] == 700]
    for name in TRAJECTORY_FIELDS:
        np.testing.assert_allclose(
            rows[name].to_numpy(),
            getattr(one.trajectory[0], name),
            rtol=1e-12,
            atol=0,
            err_msg=name,
        )


def _close(name, got, want, kinetic_energy):
    """Equal to rounding: energy errors against the impact's energy, de_n absolutely, the rest
    relatively."""
    finite = np.isfinite(want)
    np.testing.assert_array_equal(got[~finite], want[~finite], err_msg=name)
    scale = {
        "energy_drift": kinetic_energy,
        "energy_residual": kinetic_energy,
        "dW": kinetic_energy,
        "de_n": 1.0,
    }.get(name, np.abs(want))
    difference = np.abs(np.where(finite, got, 0.0) - np.where(finite, want, 0.0))
    assert np.all((difference <= 1e-10 * scale)[finite]), name


def _files(folder: Path) -> dict[str, bytes]:
    return {
        p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.suffix in (".parquet", ".csv")
    }


def test_an_interrupted_sweep_resumes_from_its_finished_chunks_and_gives_the_same_files(
    tmp_path, monkeypatch
):
    s = scene(num=5000, chunk=1000)
    reference = tmp_path / "reference"
    sweep.run_sweep(s, reference, progress=False)
    calls = []
    compute = sweep.compute_chunk

    def interrupted(scene, index, size):
        if len(calls) == 3:
            raise KeyboardInterrupt
        calls.append(index)
        return compute(scene, index, size)

    monkeypatch.setattr(sweep, "compute_chunk", interrupted)
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(s, tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()  # complete or absent
    assert len(list(next(tmp_path.glob(".out.sweep-*")).glob("chunk-*"))) == 3
    calls.clear()
    monkeypatch.setattr(
        sweep,
        "compute_chunk",
        lambda scene, index, size: (calls.append(index), compute(scene, index, size))[1],
    )
    run = sweep.run_sweep(s, tmp_path / "out", progress=False)
    assert calls == [3, 4] and run.computed == 2  # a finished chunk is never computed again
    assert _files(tmp_path / "out") == _files(reference)
    data = json.loads((tmp_path / "out" / "results.json").read_text())
    assert data["sweep"]["reused"] == 3


def test_a_damaged_finished_chunk_is_computed_again(tmp_path, monkeypatch):
    """A chunk folder whose file lost its data (what a machine crash can leave) is not taken as
    finished: it is computed again, and the output is the same."""
    s = scene(num=3000, chunk=1000)
    reference = tmp_path / "reference"
    sweep.run_sweep(s, reference, progress=False)
    compute = sweep.compute_chunk
    monkeypatch.setattr(
        sweep,
        "compute_chunk",
        lambda scene, index, size: (
            (_ for _ in ()).throw(KeyboardInterrupt) if index == 2 else compute(scene, index, size)
        ),
    )
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(s, tmp_path / "out", progress=False)
    store = next(tmp_path.glob(".out.sweep-*"))
    damaged = next(next(store.glob("chunk-0000001-*")).glob("*.parquet"))
    damaged.write_bytes(b"")  # renamed into place, its data never written
    calls = []
    monkeypatch.setattr(
        sweep,
        "compute_chunk",
        lambda scene, index, size: (calls.append(index), compute(scene, index, size))[1],
    )
    sweep.run_sweep(s, tmp_path / "out", progress=False)
    assert calls == [1, 2]
    assert _files(tmp_path / "out") == _files(reference)


def test_a_chunk_with_a_table_missing_is_not_finished(tmp_path):
    """Only a chunk folder holding every table of its sweep, each readable, is finished: one with a
    table missing (what a kill while a store was removed left) is set aside and computed again."""
    store = chunks.ChunkStore(tmp_path / "store", "key", ("outcomes", "simulation"))
    tables = {name: {"v_impact": np.arange(3.0)} for name in ("outcomes", "simulation")}
    store.put(0, tables)
    store.put(1, tables)
    assert store.has(0) and store.has(1)
    (store.path(1) / "simulation.parquet").unlink()
    assert not store.has(1) and not store.path(1).exists()
    assert store.has(0)  # the other chunk is kept
    assert sorted(p.name for p in (tmp_path / "store").iterdir()) == [store.path(0).name]
    store.put(1, tables)
    assert store.has(1)


def test_a_rerun_recomputes_a_chunk_whose_files_a_kill_removed(tmp_path, monkeypatch):
    """A chunk folder left empty (a kill while the store was removed, an earlier version's way)
    is computed again, and the output is the same (it used to fail: FileNotFoundError)."""
    s = scene(num=5000, chunk=1000)
    reference = tmp_path / "reference"
    sweep.run_sweep(s, reference, progress=False)
    compute = sweep.compute_chunk
    calls = []

    def interrupted(scene, index, size):
        if index == 3:
            raise KeyboardInterrupt
        calls.append(index)
        return compute(scene, index, size)

    monkeypatch.setattr(sweep, "compute_chunk", interrupted)
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(s, tmp_path / "out", progress=False)
    emptied = next(next(tmp_path.glob(".out.sweep-*")).glob("chunk-0000001-*"))
    (emptied / "outcomes.parquet").unlink()
    calls.clear()
    monkeypatch.setattr(
        sweep,
        "compute_chunk",
        lambda scene, index, size: (calls.append(index), compute(scene, index, size))[1],
    )
    sweep.run_sweep(s, tmp_path / "out", progress=False)
    assert calls == [1, 3, 4]
    assert _files(tmp_path / "out") == _files(reference)


KILLED_IN_REMOVAL = textwrap.dedent("""
    import os, signal, sys
    from dynamics.app import chunks, sweep
    from dynamics.app.scene import parse_scene

    def die(*args):
        os.kill(os.getpid(), signal.SIGKILL)

    def remove_one_file_then_die(path):
        next(p for p in sorted(path.rglob("*.parquet"))).unlink()
        die()

    if sys.argv[2] == "before":
        chunks.ChunkStore.remove = die
    else:
        chunks.remove_tree = remove_one_file_then_die
    sweep.run_sweep(parse_scene(open(sys.argv[1]).read()), sys.argv[3], progress=False)
""")


@pytest.mark.slow
@pytest.mark.parametrize("when", ["before", "while"])
def test_a_kill_before_or_while_the_store_is_removed_leaves_nothing_a_rerun_trips_on(
    tmp_path, when
):
    text = SWEEP.format(num=4000, chunk=1000, requests='["outcomes"]')
    (tmp_path / "s.toml").write_text(text)
    reference = tmp_path / "reference"
    sweep.run_sweep(parse_scene(text), reference, progress=False)
    out = tmp_path / "out"
    killed = subprocess.run(
        [sys.executable, "-c", KILLED_IN_REMOVAL, str(tmp_path / "s.toml"), when, str(out)],
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        timeout=300,
    )
    assert killed.returncode == -signal.SIGKILL
    assert _files(out) == _files(reference)  # the output was in place before the store went
    stores = sorted(p.name for p in tmp_path.glob(".out.sweep-*"))
    assert len(stores) == 1 and (chunks.REMOVED in stores[0]) == (when == "while")
    run = sweep.run_sweep(parse_scene(text), out, progress=False)
    assert run.computed == (0 if when == "before" else 4)  # a whole store is used again
    assert _files(out) == _files(reference)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "reference", "s.toml"]


@pytest.mark.slow
def test_two_runs_of_one_scene_into_one_output_at_once(tmp_path):
    """The second of two runs started together into one --out is refused at once with a message
    and exit code 2 (the first holds the output's claim); the first is not disturbed: its files
    are those of a run alone."""
    text = SWEEP.format(num=10**6, chunk=2000, requests='["outcomes"]') + "table = false\n"
    (tmp_path / "s.toml").write_text(text)
    alone = _cli("run", "s.toml", "--out", "alone", "-q", cwd=tmp_path)
    assert alone.wait(timeout=600) == 0, alone.stderr.read()
    first = _cli("run", "s.toml", "--out", "out", "-q", cwd=tmp_path)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and len(list(tmp_path.glob(".out.sweep-*/chunk-*"))) < 3:
        time.sleep(0.02)
    second = _cli("run", "s.toml", "--out", "out", "-q", cwd=tmp_path)
    _, refusal = second.communicate(timeout=300)
    assert first.poll() is None  # the first was still running when the second was refused
    assert second.returncode == 2, refusal
    assert b"is being written by another jkr-impact run right now" in refusal
    assert f"(process {first.pid};".encode() in refusal and b"Traceback" not in refusal
    assert first.wait(timeout=600) == 0, first.stderr.read()
    assert _files(tmp_path / "out") == _files(tmp_path / "alone")


def test_a_changed_scene_does_not_reuse_another_scene_s_chunks():
    a, b = scene(num=5000), scene(num=5001)
    assert sweep.scene_key(a, 1000) != sweep.scene_key(b, 1000)
    assert sweep.scene_key(a, 1000) != sweep.scene_key(a, 500)
    assert sweep.scene_key(a, 1000) == sweep.scene_key(scene(num=5000), 1000)


def test_a_big_scene_is_streamed_and_a_short_one_is_not():
    big = replace(
        scene(), chunk=None, speeds=Speeds(start=1.0, stop=2.0, num=sweep.STREAM_ABOVE + 1)
    )
    assert sweep.streamed(big) and not sweep.streamed(
        replace(big, speeds=Speeds(start=1.0, stop=2.0, num=99))
    )
    many_trajectories = replace(
        big,
        speeds=Speeds(start=1.0, stop=2.0, num=sweep.TRAJECTORIES_ABOVE + 1),
        requests=("trajectories",),
    )
    assert sweep.streamed(many_trajectories)
    short = parse_scene(
        SWEEP.format(num=10, chunk=1, requests='["outcomes"]').replace("chunk = 1\n", "")
    )
    assert not sweep.streamed(short)


@pytest.mark.parametrize(
    "line, message",
    [
        ("chunk = 0", r"output.chunk = 0 is not valid; valid range: integer in \[1,"),
        ("samples = 1", r"output.samples = 1 is not valid; valid range: integer in \[2,"),
        ("table = 1", "output.table = 1 is not true or false"),
        ("chunk = 2.5", "output.chunk = 2.5 is not valid"),
    ],
)
def test_bad_output_sizes_are_refused_with_key_and_range(line, message):
    text = (
        SWEEP.format(num=10, chunk=1, requests='["outcomes"]')
        .replace("chunk = 1", line)
        .replace("samples = 20", "")
    )
    with pytest.raises(SceneError, match=message):
        parse_scene(text)


def test_speeds_a_pair_cannot_represent_are_refused_before_any_work(tmp_path):
    s = scene()
    bad = replace(s, speeds=Speeds(start=1.0, stop=1e300, num=20000))
    with pytest.raises(jkr.check.InputError, match="out of range"):
        sweep.run_sweep(bad, tmp_path / "out", progress=False)
    assert not list(tmp_path.iterdir())


def _cli(*args, **kw):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(
        [sys.executable, "-m", "dynamics", *args],
        env=env,
        cwd=kw.get("cwd"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )


@pytest.mark.slow
def test_a_sigkilled_sweep_restarted_gives_the_same_files(tmp_path):
    text = SWEEP.format(num=40000, chunk=1024, requests='["verification"]')
    (tmp_path / "s.toml").write_text(text)
    reference = _cli("run", "s.toml", "--out", "reference", "-q", cwd=tmp_path)
    assert reference.wait(timeout=600) == 0, reference.stderr.read()
    killed = _cli("run", "s.toml", "--out", "out", "-q", cwd=tmp_path)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and len(list(tmp_path.glob(".out.sweep-*/chunk-*"))) < 4:
        time.sleep(0.02)
    killed.send_signal(signal.SIGKILL)
    killed.wait()
    finished = len(list(tmp_path.glob(".out.sweep-*/chunk-*")))
    assert 4 <= finished < 40 and not (tmp_path / "out").exists()
    again = _cli("run", "s.toml", "--out", "out", "--json", cwd=tmp_path)
    stdout, stderr = again.communicate(timeout=600)
    assert again.returncode == 0, stderr
    assert json.loads(stdout)["sweep"]["reused"] == finished
    assert _files(tmp_path / "out") == _files(tmp_path / "reference")


@pytest.mark.slow
def test_memory_is_flat_in_the_number_of_impacts(tmp_path):
    """Peak RSS of outcomes sweeps, each in a fresh process: 10^6 impacts within 10^5 plus 30 MiB
    (both in full chunks of 65536; holding every result would add ~65 MB), and within 10^4 (one
    short chunk) plus 100 MiB, one full chunk's arrays, temporaries and the writers' buffers."""

    def peak(num):
        (tmp_path / f"{num}.toml").write_text(
            SWEEP.format(num=num, chunk=65536, requests='["outcomes"]')
        )
        code = (
            "import resource; from dynamics.app.runner import run_scene; "
            "from dynamics.app.scene import load_scene; "
            f"run_scene(load_scene('{num}.toml'), 'out{num}', progress=False); "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)"
        )
        out = subprocess.run(
            [sys.executable, "-c", code],
            cwd=tmp_path,
            env=dict(os.environ, PYTHONPATH=str(ROOT)),
            capture_output=True,
            text=True,
            timeout=600,
            check=True,
        )
        return int(out.stdout.split()[-1]) / 1024  # MiB

    small, medium, large = peak(10**4), peak(10**5), peak(10**6)
    assert large < medium + 30 and large < small + 100, (small, medium, large)


def test_a_nan_deviation_shows_in_the_summary_whatever_the_chunk_order():
    """The running maximum keeps a NaN (Python's max would drop it behind a good value)."""
    from dynamics.app.sweep_summary import Summary

    def chunk(de_n):
        n = len(de_n)
        return {
            "de_n": np.array(de_n),
            "stuck": np.zeros(n, dtype=bool),
            "dW": np.zeros(n),
            "kinetic_energy": np.ones(n),
            "steps": np.full(n, 40),
        }

    for order in ([[np.nan, 1e-9], [1e-9, 2e-9]], [[1e-9, 2e-9], [np.nan, 1e-9]]):
        summary = Summary()
        for values in order:
            summary.add(chunk(values))
        assert np.isnan(summary.result()["checks"]["max_abs_de_n"])
