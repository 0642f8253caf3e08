"""Scenes and the command line, end to end, and the rejection of every malformed scene."""

import json
from pathlib import Path

import numpy as np
import pytest

from dynamics import cli
from dynamics.app.scene import (
    SceneError,
    default_scene,
    default_scene_text,
    load_scene,
    parse_scene,
)
from dynamics.physics import jkr

WALL_SCENE = """
name = "steel ball on a glass wall"
[materials.steel]
E = 2.1e11
nu = 0.29
rho = 7800.0
[materials.glass]
E = 6.3e10
nu = 0.22
rho = 2500.0
[body1]
radius = 2e-6
material = "steel"
[body2]
wall = true
material = "glass"
[contact]
work_of_adhesion = 0.1
separation = "pull_off"
[impact]
velocity = { start = 0.01, stop = 1.0, num = 5, spacing = "log" }
gap = 1e-9
[output]
requests = ["outcomes", "verification", "trajectories"]
"""


def test_default_scene_matches_the_documented_default():
    s = default_scene()
    assert (
        s.pair.R_eff == pytest.approx(2.5e-6) and s.pair.gamma == 0.03 and s.separation == "alpha_s"
    )
    ratios = s.velocities / jkr.sticking_velocity(s.pair)
    assert ratios.min() < 1 and ratios.max() == pytest.approx(100)


def test_cli_default_run_prints_the_table_and_writes_figures(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "Verification" in text and "stuck" in text and "max |de_n|" in text
    for name in (
        "results.json",
        "verification.txt",
        "force_approach.png",
        "restitution.png",
        "time_history.png",
        "energy.png",
    ):
        assert (out / name).stat().st_size > 0, name
    data = json.loads((out / "results.json").read_text())
    sim = data["simulation"]
    assert max(abs(x) for x, stuck in zip(sim["de_n"], sim["stuck"]) if not stuck) < 1e-9
    assert data["scene"]["gamma"] == 0.03 and data["scene"]["work_of_adhesion"] == 0.06
    units = data["units"]  # every field results.json holds, with its unit
    assert set(sim) <= set(units) and set(data["outcomes"]) <= set(units)
    assert units["e_n"] == "1" and units["contact_time"] == "s" and units["energy_loss"] == "J"
    # a run's scalars and timings apart from its per-impact tables, which pandas takes as they are
    assert set(data["timing"]) >= {"compile", "run", "programs"}
    pd = pytest.importorskip("pandas")
    n = len(data["outcomes"]["v_impact"])
    for name in ("outcomes", "simulation"):
        frame = pd.DataFrame(data[name])
        assert frame.shape == (n, len(data[name])), name
        table = pd.read_parquet(out / f"{name}.parquet")  # the same table, with its units
        assert list(table.columns) == list(frame.columns), name
        assert np.array_equal(table["v_impact"], frame["v_impact"])
        csv = pd.read_csv(out / f"{name}.csv")  # a short run writes CSV beside it
        assert len(csv) == n and csv.columns[0] == "v_impact [m/s]"
    assert pd.read_parquet(out / "simulation.parquet")["e_n"].tolist() == sim["e_n"]


@pytest.mark.slow
def test_cli_scene_run_with_json(tmp_path, capsys):
    scene = tmp_path / "wall.toml"
    scene.write_text(WALL_SCENE)
    out = tmp_path / "o"
    assert cli.main(["run", str(scene), "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (
        data["scene"]["gamma"] == pytest.approx(0.05) and data["scene"]["separation"] == "pull_off"
    )
    sim = data["simulation"]
    assert len(sim["e_n"]) == 5 and all(x is not None for x in sim["e_n"])
    assert all(
        t is None for t, stuck in zip(sim["contact_time"], sim["stuck"]) if stuck
    )  # inf -> null
    # the trajectories: one long table, a row a sample, each column's unit in the file
    import pyarrow.parquet as pq

    table = pq.read_table(out / "trajectories.parquet")
    impact = table.column("impact").to_numpy()
    assert np.array_equal(np.unique(impact), np.arange(5)) and np.all(np.diff(impact) >= 0)
    assert (impact == 0).sum() > 100 and np.all(np.isfinite(table.column("Fn").to_numpy()))
    assert {f.name: f.metadata[b"unit"].decode() for f in table.schema} == {
        "impact": "",
        "t": "s",
        "alpha": "m",
        "alpha_dot": "m/s",
        "Fn": "N",
        "a": "m",
        "kinetic": "J",
        "potential": "J",
        "dissipated": "J",
    }
    about = json.loads(table.schema.metadata[b"jkr-impact"])
    assert about["units"]["t"] == "s" and about["scene"] == "steel ball on a glass wall"
    assert sim["status"] == ["ok"] * 5  # every impact's status, in the table beside
    assert not (out / "force_approach.png").exists()  # not requested, not drawn


def test_outcomes_only_scene_integrates_nothing(tmp_path, monkeypatch):
    import dynamics.app.runner as runner
    import dynamics.simulation.impact

    def forbidden(*args, **kwargs):
        raise AssertionError("an outcomes-only scene must not integrate")

    monkeypatch.setattr(dynamics.simulation.impact, "simulate_impacts", forbidden)
    text = default_scene_text().replace(
        'requests = ["outcomes", "verification", "figures"]', 'requests = ["outcomes"]'
    )
    run = runner.run_scene(parse_scene(text), tmp_path / "o")
    assert run.result is None and "Outcomes (closed form)" in run.text()
    assert np.allclose(run.outcomes["e_n"], jkr.restitution(run.scene.pair, run.scene.velocities))


BASE = default_scene_text()


@pytest.mark.parametrize(
    "old, new, expected",
    [
        ("radius = 5e-6   # [m]", "radius = 0.0", r"line 11: body1\.radius = 0"),
        (
            "radius = 5e-6   # [m]",
            "radius = -1e-6",
            r"body1\.radius = -1e-06 is out of range; valid range: > 0",
        ),
        ("E = 7.2e10", "E = -7.2e10", r"line 6: materials\.silica\.E"),
        ("E = 7.2e10", "E = inf", r"materials\.silica\.E = inf is not finite"),
        (
            "nu = 0.17",
            "nu = 0.6",
            r"materials\.silica\.nu = 0\.6 is out of range; valid range: \(-1, 0\.5\]",
        ),
        ("rho = 2200.0", "rho = 0.0", r"materials\.silica\.rho"),
        (
            "gamma = 0.03",
            "gamma = -0.03",
            r"contact\.gamma = -0\.03 is out of range; valid range: ≥ 0",
        ),
        ("gamma = 0.03", "gamma = nan", r"contact\.gamma = nan is not finite"),
        (
            "v_over_v_stick = [0.5,",
            "v_over_v_stick = [-0.5,",
            r"impact\.v_over_v_stick\[0\] = -0\.5",
        ),
        (
            'separation = "alpha_s"',
            'separation = "jkr"',
            r"contact\.separation: 'jkr' is not valid",
        ),
        ("gap = 0.0 ", "gap = -1e-9 ", r"impact\.gap"),
        ('method = "Dopri8"', 'method = "Euler"', r"solver\.method"),
        ("rtol = 1e-12", "rtol = 2.0", r"solver\.rtol"),
        (
            'requests = ["outcomes", "verification", "figures"]',
            'requests = ["movie"]',
            r"output\.requests",
        ),
        (
            'material = "silica"\n\n[body2]',
            'material = "unobtainium"\n\n[body2]',
            r"body1\.material: 'unobtainium' is neither a material of this scene "
            r"\(defined: silica\) nor in the material library \(alumina",
        ),
        (
            "[body2]\nradius = 5e-6",
            "[body2]\nwall = true\nradius = 5e-6",
            r"line 16: body2\.radius: a wall is flat",
        ),
        (
            "[body1]\nradius = 5e-6   # [m]",
            "[body1]\nwall = 1",
            r"body1\.wall: 1 is not true or false",
        ),
        ("[impact]", "[impact]\nspeed = 3", r"impact\.speed: unknown key"),
        (
            "gamma = 0.03",
            "gamma = 0.03\nwork_of_adhesion = 0.06",
            r"contact: give exactly one of gamma",
        ),
        ("name =", "name = = ", r"not valid TOML.*line 3"),
    ],
)
def test_every_bad_scene_is_rejected_naming_key_and_line(tmp_path, old, new, expected):
    assert old in BASE
    path = tmp_path / "bad.toml"
    path.write_text(BASE.replace(old, new, 1))
    with pytest.raises(SceneError, match=expected):
        load_scene(path)


def test_two_walls_are_rejected():
    text = BASE.replace("[body1]\nradius = 5e-6   # [m]", "[body1]\nwall = true").replace(
        "[body2]\nradius = 5e-6", "[body2]\nwall = true"
    )
    with pytest.raises(SceneError, match="both bodies are walls"):
        parse_scene(text)


def test_a_bad_scene_writes_nothing(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(BASE.replace("gamma = 0.03", "gamma = -1"))
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out)]) == 2
    assert "contact.gamma" in capsys.readouterr().err
    assert not out.exists() and list(tmp_path.iterdir()) == [path]


def test_missing_scene_file_is_an_error(tmp_path):
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(tmp_path / "nope.toml")


def test_show_default_prints_a_loadable_scene(tmp_path, capsys):
    assert cli.main(["show-default"]) == 0
    path = Path(tmp_path / "copy.toml")
    path.write_text(capsys.readouterr().out)
    assert load_scene(path).name == default_scene().name


@pytest.mark.parametrize(
    "change, message",
    [
        (
            ("v_over_v_stick = [0.5", "velocity = [[1.0, 2.0]]\n# [0.5"),
            r"impact\.velocity.*nested list",
        ),
        (("radius = 5e-6   # [m]", "radius = 1e-300"), r"m_eff under- or overflows"),
        (("radius = 5e-6   # [m]", "radius = 1e300"), r"pair: .* valid range"),
        (("E = 7.2e10", "E = 1e-300"), r"pair: .* valid range"),
        (('name = "two 10 um silica spheres"', "name = 123"), r"name: must be a string"),
        (("nu = 0.17", "nu = 0.5000001"), r"nu = 0\.5000001 is out of range"),
        (
            ("v_over_v_stick = [0.5", 'velocity = ["0.1"]\n# [0.5'),
            r"impact\.velocity = '0\.1' is not a real number",
        ),
    ],
)
def test_bad_scene_values_are_scene_errors(change, message):
    with pytest.raises(SceneError, match=message):
        parse_scene(BASE.replace(*change))


def test_binary_and_absurdly_nested_scene_files_are_scene_errors(tmp_path):
    binary = tmp_path / "scene.toml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff")
    with pytest.raises(SceneError, match="not a text file in UTF-8"):
        load_scene(binary)
    with pytest.raises(SceneError, match="nested too deeply"):
        parse_scene("a = " + "[" * 5000 + "]" * 5000)


@pytest.mark.slow
def test_the_console_command_ends_with_its_output_and_exit_code(tmp_path):
    """``python -m dynamics`` (the console command, which ends without the interpreter's teardown)
    delivers all it printed through a pipe and writes every file; a bad scene ends with code 2 and
    its message; a reader that stops early (``| head``) gets no traceback, and the status is 1."""
    import subprocess
    import sys

    scene = tmp_path / "s.toml"
    scene.write_text(
        default_scene_text().replace(
            'requests = ["outcomes", "verification", "figures"]', 'requests = ["verification"]'
        )
    )
    out = tmp_path / "out"
    command = [sys.executable, "-m", "dynamics", "run", str(scene), "--quiet", "--out", str(out)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stdout.rstrip().endswith(f"{out / 'verification.txt'}")  # the last line arrived
    assert (out / "verification.txt").read_text().rstrip() == done.stdout.rstrip()
    assert json.loads((out / "results.json").read_text())["simulation"]["e_n"]

    scene.write_text(default_scene_text().replace("gamma = 0.03", "gamma = -1.0"))
    bad = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "gamma" in bad.stderr and bad.stdout == ""

    long = default_scene_text().replace(  # a table far larger than a pipe holds
        "v_over_v_stick = [0.5, 0.9, 0.999, 1.001, 1.01, 1.1, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, "
        "50.0, 100.0]",
        "v_over_v_stick = { start = 0.5, stop = 100.0, num = 1000 }",
    )
    scene.write_text(long.replace('"verification", "figures"]', '"verification"]'))
    head = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert head.stdout is not None and head.stdout.readline()  # one line, then the reader goes
    head.stdout.close()
    _, stderr = head.communicate(timeout=600)
    assert b"Traceback" not in stderr and head.returncode == 1


def test_version_prints_the_installed_version(capsys):
    """``--version`` on stdout, as argparse's own action prints it, and exit status 0."""
    import dynamics

    with pytest.raises(SystemExit) as ended:
        cli.main(["--version"])
    assert ended.value.code == 0
    assert capsys.readouterr().out == f"jkr-impact {dynamics.__version__}\n"
    assert dynamics.__version__ != "0+unknown"  # the package is installed (pip install -e .)
