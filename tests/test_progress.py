"""What a run says while it runs and after: progress by impacts with the time left, the batches cut
into the steps that report to it (the same numbers to rounding), the words for how a program was
made, a damped result beside its own reference, one table per run, and the README's two commands
as CI runs them."""

import json
import re
import subprocess
import sys
from dataclasses import fields, replace
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import dynamics
from dynamics.app import columns, progress, report, sweep
from dynamics.app.progress import ImpactBar, simulate_in_steps, steps
from dynamics.app.runner import run_scene
from dynamics.app.scene import default_scene_text, parse_scene
from dynamics.engine.executor import ONE_BY_ONE, WIDE
from dynamics.physics.results import BATCH_LEVEL

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def pair():
    silica = dynamics.Material(E=7.2e10, nu=0.17, rho=2200.0)
    return dynamics.Pair(dynamics.Sphere(5e-6, silica), dynamics.Sphere(5e-6, silica), gamma=0.03)


def _sizes(n, dense=False):
    return [s.stop - s.start for s in steps(n, dense)]


def test_the_steps_cover_the_batch_in_order_and_none_is_too_short_for_the_wide_program():
    step = progress.STEP
    assert _sizes(10) == [10] and _sizes(WIDE) == [WIDE]
    assert _sizes(2000) == [WIDE, 2000 - WIDE]
    assert _sizes(65_536) == [WIDE, *[step] * 7, 65_536 - WIDE - 7 * step]
    # a short last step joins the one before
    assert _sizes(WIDE + ONE_BY_ONE) == [WIDE + ONE_BY_ONE]
    assert _sizes(WIDE + step + 5) == [WIDE, step + 5]
    assert _sizes(100, dense=True) == [ONE_BY_ONE, 100 - ONE_BY_ONE]
    assert _sizes(300, dense=True) == [ONE_BY_ONE, 128, 140]
    for n in (1, 33, 511, 513, 544, 545, 9000, 10**5):
        for dense in (False, True):
            cut = steps(n, dense)
            assert cut[0].start == 0 and cut[-1].stop == n, (n, dense)
            assert all(a.stop == b.start for a, b in zip(cut, cut[1:]))
            assert len(cut) == 1 or min(_sizes(n, dense)[1:]) > ONE_BY_ONE


def test_a_batch_in_steps_is_the_batch_and_tells_every_impact_once(pair):
    v = dynamics.sticking_velocity(pair) * np.geomspace(0.5, 100.0, 600)[::-1]  # two steps
    told = []
    stepped = simulate_in_steps(pair, v, told.append, throw=False)
    assert told == [WIDE, v.size - WIDE]
    whole = dynamics.simulate_impacts(pair, v, throw=False)
    assert len(stepped) == v.size and stepped.timing["run"] > 0.0
    assert set(stepped.timing) == {"compile", "run", "programs"}  # the steps' added up
    for name in (f.name for f in fields(stepped) if f.name not in BATCH_LEVEL):
        got, want = np.asarray(getattr(stepped, name)), np.asarray(getattr(whole, name))
        if want.dtype.kind == "f":  # in order, to rounding (other neighbours in a program call)
            finite = np.isfinite(want)
            assert np.array_equal(np.isfinite(got), finite), name
            difference = np.abs(np.where(finite, got, 0.0) - np.where(finite, want, 0.0))
            assert np.all(difference <= 1e-10 * np.abs(np.where(finite, want, 0.0))), name
        else:
            assert np.array_equal(got, want), name


def test_the_bar_counts_impacts_with_the_time_left_and_a_quiet_one_says_nothing(capsys):
    with ImpactBar(1000, shown=False) as quiet:
        quiet.advance(500)
    assert not quiet.shown and capsys.readouterr().err == ""
    with ImpactBar(1000, shown=True) as bar:
        bar.advance(400)
        bar.bar.refresh()
    err = capsys.readouterr().err
    assert re.search(r"integrating: +40% 400/1000 impacts \[.*left", err), err


def test_a_streamed_sweep_shows_its_progress_by_impacts_within_a_chunk(
    tmp_path, capsys, monkeypatch
):
    scene = parse_scene(
        default_scene_text()
        .replace('requests = ["outcomes", "verification", "figures"]', 'requests = ["outcomes"]')
        .replace("[output]", "[output]\nchunk = 20000")
        .replace(
            "v_over_v_stick = [0.5, 0.9, 0.999, 1.001, 1.01, 1.1, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, "
            "50.0, 100.0]",
            'v_over_v_stick = { start = 0.5, stop = 100, num = 30000, spacing = "log" }',
        )
    )
    told = []
    tables, _ = sweep.compute_chunk(scene, 0, 20_000, told.append)
    assert told == _sizes(20_000) and len(tables["outcomes"]["e_n"]) == 20_000
    np.testing.assert_array_equal(  # computed a step at a time: the same closed form
        tables["outcomes"]["e_n"], sweep.compute_chunk(scene, 0, 20_000)[0]["outcomes"]["e_n"]
    )
    shown, advance = [], ImpactBar.advance
    monkeypatch.setattr(ImpactBar, "advance", lambda bar, n: (shown.append(n), advance(bar, n)))
    sweep.run_sweep(scene, tmp_path / "out", progress=True)
    err = capsys.readouterr().err
    assert "0/30000 impacts" in err and " left" in err  # by impacts, not by its two chunks
    assert shown == _sizes(20_000) + _sizes(10_000)  # each step of each chunk
    sweep.run_sweep(scene, tmp_path / "quiet", progress=False)
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(
    "programs, seconds, words",
    [
        (["loaded"], 0.05, "loaded 1 program 0.05 s"),
        (["compiled"], 1.03, "compiled 1 program 1.03 s"),
        (["compiled", "loaded", "loaded"], 1.2, "compiled 1 program and loaded 2 programs 1.20 s"),
        ([], 0.0, "program already in memory"),
    ],
)
def test_the_summary_says_how_the_programs_were_made(programs, seconds, words):
    assert report.programs_made({"compile": seconds, "run": 0.1, "programs": programs}) == words


def test_a_run_s_summary_line_uses_the_engine_s_word(pair):
    r = dynamics.simulate_impacts(pair, [0.1, 0.2, 0.3])
    timing = {"compile": 0.04, "run": 0.001, "programs": ["loaded"]}
    line = report.summary_line(replace(r, timing=timing))
    assert "loaded 1 program 0.04 s" in line and "compile" not in line


def test_a_damped_result_is_set_beside_its_energy_budget_not_the_elastic_closed_form(pair):
    r = dynamics.simulate_impact(pair, 3 * dynamics.sticking_velocity(pair))
    assert f"(closed form {r.e_n_closed:.10g}, Δ {r.de_n:.2g})" in repr(r)  # undamped: as it was
    damped = replace(r, damping="viscoelastic", W_damping=2e-3 * r.kinetic_energy, de_n=-0.28)
    text = repr(damped)
    assert "Δ" not in text and "closed form 0." not in text
    assert "viscoelastic damping: W_damping" in text
    assert f"energy budget residual {abs(r.energy_residual / r.kinetic_energy):.2g} of KE" in text
    assert f"elastic closed form, no damping: {r.e_n_closed:.10g}" in text
    batch = dynamics.simulate_impacts(pair, [0.1, 0.2])
    assert "max |Δe_n|" in repr(batch)
    damped_batch = repr(replace(batch, damping="velocity"))
    assert "Δe_n" not in damped_batch and "max |energy budget residual|/KE" in damped_batch
    line = report.summary_line(replace(batch, damping="velocity"))
    assert "(the effect of damping)" in line
    quadrature = np.ones(len(batch))
    assert "e_n (closed)" in report.verification_table(batch, 1.0, quadrature)
    table = report.verification_table(replace(batch, damping="velocity"), 1.0, quadrature)
    assert "e_n (elastic)" in table.splitlines()[0] and "e_n (closed)" not in table


def test_every_run_writes_its_tables_and_results_json_opens_in_pandas(tmp_path):
    pd = pytest.importorskip("pandas")
    scene = parse_scene(
        default_scene_text().replace(
            'requests = ["outcomes", "verification", "figures"]', 'requests = ["outcomes"]'
        )
    )
    run = run_scene(scene, tmp_path / "out", progress=False)
    data = json.loads((tmp_path / "out" / "results.json").read_text())
    frame = pd.DataFrame(data["outcomes"])  # one call
    table = pq.read_table(tmp_path / "out" / "outcomes.parquet")
    assert frame.shape == (scene.speeds.size, 9) and list(frame.columns) == table.column_names
    np.testing.assert_array_equal(table.column("e_n").to_numpy(), run.outcomes["e_n"])
    assert table.schema.field("force_max").metadata[b"unit"] == b"N"
    about = json.loads(table.schema.metadata[b"jkr-impact"])
    assert about["units"]["alpha_max"] == "m" and about["scene"] == scene.name
    assert (tmp_path / "out" / "outcomes.csv").exists()  # a short run: CSV beside it
    quiet = run_scene(replace(scene, table=False), tmp_path / "plain", progress=False)
    assert not list((tmp_path / "plain").glob("*.csv")) and "csv" not in json.dumps(quiet.files)


def _bash_blocks(text: str) -> list[str]:
    return re.findall(r"```bash\n(.*?)\n```", text, flags=re.S)


def test_the_readme_gives_two_commands_and_ci_runs_them_as_given():
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Two commands", 1)[1].split("\n## ", 1)[0]
    run, test = _bash_blocks(section)
    assert len(_bash_blocks(section)) == 2
    assert '".[test]"' not in run and "-e ." in run  # running needs no test extras
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert run in ci  # verbatim
    install, tests = test.split(" && ", 1)
    assert '".[test]"' in install and install in ci and tests in ci
    assert ci.index(run) < ci.index(install) < ci.index(tests)


NO_PANDAS = """
import sys
from dynamics.app.runner import run_scene
from dynamics.app.scene import default_scene_text, parse_scene
text = default_scene_text().replace(
    'requests = ["outcomes", "verification", "figures"]', 'requests = ["outcomes"]'
)
run_scene(parse_scene(text), sys.argv[1], progress=False)
print("pandas" in sys.modules)
"""


@pytest.mark.slow
def test_writing_a_run_s_tables_imports_no_pandas(tmp_path):
    """pyarrow.array imports pandas where it is installed (0.5-1.5 s); the tables are made from
    their buffers instead (dynamics.app.columns.arrow_array), so a run does not pay for it."""
    pytest.importorskip("pandas")  # (where pandas is not installed there is nothing to import)
    done = subprocess.run(
        [sys.executable, "-c", NO_PANDAS, str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False" and (tmp_path / "out" / "outcomes.parquet").exists()


@pytest.mark.parametrize(
    "values",
    [
        np.array([0.5, np.inf, np.nan, -0.0]),
        np.array([3, 0, -7], dtype=np.int64),
        np.array([True, False, True, True, False, False, True, False, True]),
        np.array(["ok", "out_of_steps", "ok", "événement"]),
        np.array(["JKR", "DMT"], dtype=object),
        np.array([], dtype=str),
    ],
)
def test_a_column_made_from_its_buffers_reads_back_as_it_was(values):
    column = columns.arrow_array(values).to_pylist()
    assert len(column) == values.size
    assert all((a == b) or (a != a and b != b) for a, b in zip(column, values.tolist())), column
