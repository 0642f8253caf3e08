"""The output folder of a scene run is replaced as a whole (dynamics.app.output): a run killed at
any phase leaves the complete earlier run, a new run never leaves files of an earlier one beside its
own, and an unusable location is refused before any work."""

import json
import os
import signal
import subprocess
import sys
import textwrap

import pytest

from dynamics.app.output import OutputFolder
from dynamics.app.runner import run_scene
from dynamics.app.scene import default_scene_text, parse_scene
from dynamics.physics.validation import InputError

OUTCOMES = default_scene_text().replace(
    'requests = ["outcomes", "verification", "figures"]', 'requests = ["outcomes"]'
)
VERIFY = default_scene_text().replace(
    'requests = ["outcomes", "verification", "figures"]', 'requests = ["outcomes", "verification"]'
)


def contents(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def staging_left(folder):
    return sorted(
        p.name for p in folder.parent.iterdir() if p.name.startswith(f".{folder.name}.staging-")
    )


def test_a_new_run_replaces_the_old_folder_whole(tmp_path):
    out = tmp_path / "out"
    run_scene(parse_scene(VERIFY), out, progress=False)
    assert {"results.json", "verification.txt"} <= set(contents(out))
    (out / "stray.txt").write_text("from an earlier run")
    run = run_scene(parse_scene(OUTCOMES), out, progress=False)
    assert sorted(contents(out)) == [
        "results.json"
    ]  # the verification of the earlier run went with it
    assert (
        json.loads((out / "results.json").read_text())["files"]
        == run.files
        == [str(out / "results.json")]
    )
    assert staging_left(out) == []
    assert oct(out.stat().st_mode & 0o777) == oct(0o777 & ~_umask())


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_an_unusable_location_is_refused_before_any_work(tmp_path):
    a_file = tmp_path / "taken"
    a_file.write_text("x")
    for out in (a_file, a_file / "below"):
        with pytest.raises(InputError, match="out = "):
            OutputFolder(out)
    assert a_file.read_text() == "x"


def test_the_cli_refuses_a_file_as_output_before_computing(tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("x")
    scene = tmp_path / "s.toml"
    scene.write_text(VERIFY)
    done = subprocess.run(
        [sys.executable, "-m", "dynamics", "run", str(scene), "--out", str(taken), "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert (
        done.returncode == 2 and "is an existing file" in done.stderr
    )  # (no JAX imported: tests/test_imports.py)
    assert taken.read_text() == "x"


def test_the_working_folder_and_folders_above_it_are_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for out in (".", "..", tmp_path):
        with pytest.raises(InputError, match="working folder"):
            OutputFolder(out)
    assert staging_left(tmp_path / "x") == []


def test_a_symlinked_output_folder_is_replaced_where_it_points(tmp_path):
    target, link = tmp_path / "target", tmp_path / "link"
    target.mkdir()
    (target / "old.txt").write_text("earlier")
    link.symlink_to(target)
    run_scene(parse_scene(OUTCOMES), link, progress=False)
    assert (
        link.is_symlink()
        and sorted(contents(link)) == ["results.json"]
        and sorted(contents(target)) == ["results.json"]
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "target"]


KILLER = textwrap.dedent("""
    import os, signal, sys
    import dynamics.app.runner as runner
    from dynamics.app import output
    from dynamics.app.scene import parse_scene
    phase = sys.argv[2]

    def die():
        os.kill(os.getpid(), signal.SIGKILL)

    if phase == "compute":
        runner._compute = lambda *a, **k: die()
    elif phase == "write":
        def half(run, folder, painter):
            (folder.staging / "results.json").write_text("{}")
            die()
        runner._write_files = half
    elif phase == "swap":
        output._exchange = lambda a, b: die()
    runner.run_scene(parse_scene(open(sys.argv[1]).read()), sys.argv[3], progress=False)
""")


@pytest.mark.slow
@pytest.mark.parametrize("phase", ["compute", "write", "swap"])
def test_a_run_killed_at_any_phase_leaves_the_earlier_run(tmp_path, phase):
    out = tmp_path / "out"
    scene = tmp_path / "s.toml"
    scene.write_text(OUTCOMES)
    run_scene(parse_scene(VERIFY), out, progress=False)
    before = contents(out)
    done = subprocess.run([sys.executable, "-c", KILLER, str(scene), phase, str(out)], timeout=300)
    assert done.returncode == -signal.SIGKILL
    assert contents(out) == before  # the complete earlier run, nothing of the killed one
    assert staging_left(out)  # the killed run's staging folder ...
    run_scene(parse_scene(OUTCOMES), out, progress=False)
    assert staging_left(out) == []  # ... is removed by the next run
    assert sorted(contents(out)) == ["results.json"]
