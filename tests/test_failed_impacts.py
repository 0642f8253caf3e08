"""Failed impacts in scene runs and streamed sweeps (``simulate_impacts(..., throw=False)``): each
impact's status in every table, the failures counted and explained in the summary and results.json,
the tables, checks and figures taken over the impacts that succeeded, and the exit status (0 when
some failed, 1 when all did).

The quick tests make failures by hand from a result of the shipped default program (its integrated
fields NaN, as the simulation layer makes them); the slow ones run a scene whose solver settings
make impacts fail: ``max_steps = 32`` is too few steps for the four impacts of the default scene
nearest its sticking velocity, and enough for the other ten (a non-default program: slow)."""

import json
from dataclasses import replace

import numpy as np
import pyarrow.csv as pcsv
import pyarrow.parquet as pq
import pytest

import dynamics
from dynamics import cli
from dynamics.app import columns, report, runner
from dynamics.app.failures import Failures
from dynamics.app.scene import default_scene, default_scene_text, parse_scene, solve_options
from dynamics.app.sweep_summary import Picks, Summary
from dynamics.numerics.status import Status, message
from dynamics.simulation.impact import INTEGRATED

# --- failures made by hand (quick) ---


@pytest.fixture(scope="module")
def failed_batch():
    """The default scene's impacts (the shipped program), with impacts 1 and 4 failed as
    ``throw=False`` returns them: their status named and their integrated fields NaN."""
    s = default_scene()
    batch = dynamics.simulate_impacts(s.pair, s.velocities, **solve_options(s))
    status = np.full(len(batch), "ok", dtype="<U20")
    status[[1, 4]] = ["out_of_steps", "solver_failed"]
    failed = status != "ok"
    nan = {name: np.where(failed, np.nan, getattr(batch, name)) for name in INTEGRATED}
    return replace(batch, status=status, **nan)


def test_failures_count_each_status_and_give_each_one_s_message(failed_batch):
    s = default_scene()
    failures = Failures.of(s, failed_batch.status, failed_batch.v_impact)
    assert (failures.impacts, failures.failed, failures.all_failed) == (14, 2, False)
    assert failures.first_speed == failed_batch.v_impact[1]
    advice = {
        name: message(Status[name], rtol=s.rtol, atol=s.atol, max_steps=s.max_steps)
        for name in ("out_of_steps", "solver_failed")
    }
    data = failures.as_json()
    assert data["counts"] == {"out_of_steps": 1, "solver_failed": 1} and data["advice"] == advice
    text = failures.text()
    assert text is not None and text.startswith(
        f"2 of 14 impacts failed (out_of_steps: 1, solver_failed: 1; first at v = "
        f"{failed_batch.v_impact[1]:.6g} m/s): their integrated fields are NaN; "
    )
    assert all(f"{name}: {why}" in text for name, why in advice.items())
    ok = Failures.of(s, np.full(3, "ok"), [1.0, 2.0, 3.0])
    assert ok.failed == 0 and ok.text() is None and ok.as_json()["first_v_impact"] is None


def test_the_verification_table_shows_a_failed_row_as_its_status(failed_batch):
    s = default_scene()
    v_stick = jkr_v_stick(s)
    table = report.verification_table(failed_batch, v_stick, np.ones(len(failed_batch)))
    rows = table.splitlines()[2:]
    assert len(rows) == 14
    for i, row in enumerate(rows):
        status = str(failed_batch.status[i])
        assert (status in row.split()) == (status != "ok"), row
        assert ("nan" in row) is False, row
    assert rows[4].split()[1:] == ["solver_failed", f"{failed_batch.e_n_closed[4]:.14f}"]


def test_the_summary_maxima_are_over_the_impacts_that_succeeded(failed_batch):
    line = report.summary_line(failed_batch)
    ok = failed_batch.status == "ok"
    de = np.abs(np.where(failed_batch.stuck, 0.0, failed_batch.de_n)[ok]).max()
    assert "nan" not in line and f"max |de_n| = {de:.2e}" in line
    assert line.startswith("14 impacts (2 failed, left out): ")
    every = replace(failed_batch, status=np.full(14, "out_of_steps"))
    assert report.summary_line(every).startswith("14 impacts: none succeeded; ")


def test_the_representative_impacts_are_picked_among_those_that_succeeded(failed_batch):
    """Of the default speeds (v/v_s = 0.5, 0.9, 0.999, 1.001, ..., 100): with every impact
    succeeded the fastest stuck (0.999), the rebound nearest 2 v_s and the fastest (100); with
    those at 0.999 and 100 failed too (besides the fixture's 0.9 and 1.01), 0.5 and 50 instead."""
    v_stick = jkr_v_stick(default_scene())
    every_ok = replace(failed_batch, status=np.full(14, "ok"))
    assert runner.representative_impacts(every_ok, v_stick) == [2, 7, 13]
    status = failed_batch.status.copy()
    status[[2, 13]] = "out_of_steps"
    picks = runner.representative_impacts(replace(failed_batch, status=status), v_stick)
    assert picks == [0, 7, 12]
    every = replace(failed_batch, status=np.full(14, "solver_failed"))
    assert runner.representative_impacts(every, v_stick) == []


def jkr_v_stick(s):
    """The sticking velocity of scene ``s``'s rule."""
    return dynamics.jkr_constants(s.pair).sticking_velocity(s.separation)


def _chunk(de_n, status):
    n = len(de_n)
    return {
        "v_impact": np.arange(1.0, n + 1.0),
        "e_n": np.full(n, 0.5),
        "de_n": np.array(de_n),
        "stuck": np.zeros(n, dtype=bool),
        "dW": np.zeros(n),
        "kinetic_energy": np.ones(n),
        "steps": np.array([40, 99, 41][:n]),
        "status": np.array(status, dtype=object),  # as pyarrow reads a string column
    }


def test_a_sweep_summary_counts_each_status_and_checks_only_the_impacts_that_succeeded():
    summary = Summary()
    summary.add(_chunk([1e-9, np.nan, 2e-9], ["ok", "out_of_steps", "ok"]))
    summary.add(_chunk([3e-9], ["ok"]))
    result = summary.result()
    assert result["columns"]["status"] == {"unit": "", "counts": {"ok": 3, "out_of_steps": 1}}
    assert result["checks"]["max_abs_de_n"] == 3e-9 and result["checks"]["max_steps"] == 41
    assert "ok: 3, out_of_steps: 1" in report.summary_table(result)
    summary.add(_chunk([np.nan], ["ok"]))  # a NaN of an impact that succeeded still shows
    assert np.isnan(summary.result()["checks"]["max_abs_de_n"])


def test_a_sweep_s_figures_pick_only_impacts_that_succeeded():
    picks = Picks(4, v_stick=1.0)
    picks.add(0, _chunk([0.0, 0.0, 0.0], ["ok", "ok", "out_of_steps"]))
    assert picks.speeds() == [2.0] and picks.restitution().v_impact.tolist() == [1.0, 2.0]
    empty = Picks(1, v_stick=1.0)
    empty.add(0, _chunk([0.0], ["out_of_steps"]))
    assert empty.speeds() == [] and empty.restitution().v_impact.size == 0


def test_a_status_column_is_written_and_read_back_with_its_unit(tmp_path):
    status = np.array(["ok", "out_of_steps", "ok", "energy_not_conserved"])
    values = {"v_impact": np.arange(4.0), "status": status}
    columns.write(tmp_path / "chunk.parquet", values)  # a chunk of the store
    stored = columns.read(tmp_path / "chunk.parquet")
    assert columns.numpy_columns(stored)["status"].tolist() == status.tolist()
    stream, csv = columns.Stream(tmp_path / "t.parquet", {}), columns.CsvTable(tmp_path / "t.csv")
    for _ in range(2):  # two row groups, as two chunks
        stream.append(stored)
        csv.append(stored)
    stream.close()
    csv.close()
    table = pq.read_table(tmp_path / "t.parquet")
    field = table.schema.field("status")
    assert str(field.type) == "string" and field.metadata[b"unit"] == b""
    assert json.loads(table.schema.metadata[columns.METADATA_KEY])["units"]["status"] == ""
    assert table.column("status").to_pylist() == status.tolist() * 2
    text = pcsv.read_csv(tmp_path / "t.csv")
    assert text.column_names == ["v_impact [m/s]", "status"]
    assert text.column("status").to_pylist() == status.tolist() * 2


def test_the_command_exits_1_only_when_every_impact_failed(capsys):
    s = default_scene()
    some = Failures(s, impacts=3, counts={"out_of_steps": 2}, first_speed=0.1)
    every = Failures(s, impacts=3, counts={"out_of_steps": 3}, first_speed=0.1)
    assert cli._failed_status(None) == 0 and cli._failed_status(some) == 0
    assert capsys.readouterr().err == ""
    assert cli._failed_status(every) == 1
    assert capsys.readouterr().err == f"jkr-impact: error: {every.text()}\n"


# --- scenes whose impacts fail (slow: a non-default program) ---


def _failing_scene(tmp_path, v_over_v_stick=None, requests=None, chunk=None):
    """The default scene with ``max_steps = 32`` (its four impacts nearest v_s fail), written to a
    file."""
    text = default_scene_text().replace("atol = 1e-12", "atol = 1e-12\nmax_steps = 32")
    if v_over_v_stick is not None:
        text = text.replace(
            "v_over_v_stick = [0.5, 0.9, 0.999, 1.001, 1.01, 1.1, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, "
            "50.0, 100.0]",
            f"v_over_v_stick = {v_over_v_stick}",
        )
    if requests is not None:
        text = text.replace('requests = ["outcomes", "verification", "figures"]', requests)
    if chunk is not None:
        text += f"chunk = {chunk}\n"
    path = tmp_path / "failing.toml"
    path.write_text(text)
    return path, parse_scene(text)


def _expected(scene):
    """The impacts of ``scene`` in one batch, failed ones returned (the same program as the
    run's)."""
    return dynamics.simulate_impacts(
        scene.pair,
        scene.velocities,
        throw=False,
        trajectory=True,
        samples=scene.samples,
        **solve_options(scene),
    )


FIGURES = ("force_approach.png", "restitution.png", "time_history.png", "energy.png")


@pytest.mark.slow
def test_a_scene_run_records_its_failed_impacts_and_exits_0(tmp_path, capsys):
    requests = 'requests = ["outcomes", "verification", "trajectories", "figures"]'
    path, scene = _failing_scene(tmp_path, requests=requests)
    batch = _expected(scene)
    failed = batch.status != "ok"
    assert 0 < failed.sum() < failed.size  # the scene makes some impacts fail, not all
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    data = json.loads((out / "results.json").read_text())
    sim = data["simulation"]
    assert sim["status"] == batch.status.tolist() and data["units"]["status"] == ""
    assert all((e is None) == f for e, f in zip(sim["e_n"], failed))  # NaN -> null, failed only
    failures = Failures.of(scene, batch.status, batch.v_impact)
    assert data["failures"] == failures.as_json()
    assert data["failures"]["first_v_impact"] == batch.v_impact[np.argmax(failed)]
    assert failures.text() in printed and failures.text() in (out / "verification.txt").read_text()
    ok = ~failed
    de = np.abs(np.where(batch.stuck, 0.0, batch.de_n)[ok]).max()
    assert f"max |de_n| = {de:.2e}" in printed
    rows = [line for line in printed.splitlines() if "out_of_steps" in line.split()[1:2]]
    assert len(rows) == failed.sum()
    csv = pcsv.read_csv(out / "simulation.csv")  # a short run's CSV beside its Parquet
    assert csv.column("status").to_pylist() == batch.status.tolist()
    assert pq.read_table(out / "simulation.parquet").column("status").to_pylist() == sim["status"]
    trajectories = pq.read_table(out / "trajectories.parquet")
    impact, t = (trajectories.column(name).to_numpy() for name in ("impact", "t"))
    assert np.array_equal(np.unique(impact), np.arange(len(batch)))
    first = int(np.argmax(failed))
    assert np.isnan(t[impact == first]).all()  # a failed impact has no times
    assert np.isfinite(t[np.isin(impact, np.flatnonzero(~failed))]).all()
    assert all((out / name).stat().st_size > 0 for name in FIGURES)


@pytest.mark.slow
def test_a_scene_run_whose_every_impact_failed_exits_1_with_the_message(tmp_path, capsys):
    path, scene = _failing_scene(tmp_path, v_over_v_stick="[0.999, 1.001, 1.01]")
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--quiet"]) == 1
    captured = capsys.readouterr()
    data = json.loads((out / "results.json").read_text())
    assert data["failures"]["failed"] == data["failures"]["impacts"] == 3
    assert captured.err.strip().endswith(data["failures"]["text"])
    assert data["failures"]["text"] in captured.out and "none succeeded" in captured.out
    assert not any((out / name).exists() for name in FIGURES)  # nothing to draw
    assert "png" not in json.dumps(data["files"])


@pytest.mark.slow
def test_a_streamed_sweep_records_its_failed_impacts_in_its_tables_and_summary(tmp_path, capsys):
    requests = 'requests = ["verification", "trajectories", "figures"]'
    path, scene = _failing_scene(tmp_path, requests=requests, chunk=2)  # 7 chunks
    batch = _expected(scene)
    failed = batch.status != "ok"
    assert failed[2] and not failed[:2].any()  # the first failure is in the second chunk
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    table = pq.read_table(out / "simulation.parquet")
    assert table.schema.field("status").metadata[b"unit"] == b""
    assert table.column("status").to_pylist() == batch.status.tolist()
    assert not (out / "simulation.csv").exists()  # a streamed sweep's CSV only when asked
    e_n = table.column("e_n").to_numpy()
    assert np.isnan(e_n[failed]).all() and np.isfinite(e_n[~failed]).all()
    data = json.loads((out / "results.json").read_text())
    assert data["failures"] == Failures.of(scene, batch.status, batch.v_impact).as_json()
    assert data["failures"]["first_v_impact"] == batch.v_impact[2]
    counts = data["summary"]["simulation"]["columns"]["status"]["counts"]
    assert counts == {"ok": int((~failed).sum()), "out_of_steps": int(failed.sum())}
    checks = data["summary"]["simulation"]["checks"]
    rebound = ~failed & ~table.column("stuck").to_numpy()
    assert checks["max_abs_de_n"] == np.abs(table.column("de_n").to_numpy()[rebound]).max()
    assert checks["max_steps"] == table.column("steps").to_numpy()[~failed].max()
    assert data["failures"]["text"] in printed and "ok: 10, out_of_steps: 4" in printed
    trajectories = pq.read_table(out / "trajectories.parquet")  # a row a sample
    impact, t, alpha = (trajectories.column(name).to_numpy() for name in ("impact", "t", "alpha"))
    assert np.array_equal(np.unique(impact), np.arange(len(batch)))
    gone = np.isin(impact, np.flatnonzero(failed))
    assert np.isnan(t[gone]).all()  # a failed impact has no times (its t_contact is NaN)
    assert np.isfinite(t[~gone]).all() and np.isfinite(alpha[~gone]).all()
    assert all((out / name).stat().st_size > 0 for name in FIGURES)


@pytest.mark.slow
def test_a_streamed_sweep_whose_every_impact_failed_exits_1(tmp_path, capsys):
    requests = 'requests = ["verification", "trajectories", "figures"]'
    path, _ = _failing_scene(tmp_path, "[0.999, 1.001, 1.01]", requests, chunk=2)
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--quiet"]) == 1
    captured = capsys.readouterr()
    data = json.loads((out / "results.json").read_text())
    assert data["failures"]["failed"] == data["failures"]["impacts"] == 3
    assert "checks" not in data["summary"]["simulation"]  # no deviation of 0: none to compare
    assert "Integration against the closed form" not in captured.out
    assert data["failures"]["text"] in captured.err
    assert not any((out / name).exists() for name in FIGURES)
