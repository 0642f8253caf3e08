"""The output folder of a scene run is replaced as a whole (dynamics.app.output): a run killed at
any phase leaves the complete earlier run, a new run never leaves files of an earlier one beside its
own, an unusable location is refused before any work, a folder holding anything the package did
not write is refused and left as it was, nothing is removed across a mount point, and one run at a
time writes into a folder."""

import json
import os
import signal
import subprocess
import sys
import textwrap

import pytest

from dynamics.app import output
from dynamics.app.output import MARKER, OutputFolder
from dynamics.app.runner import run_scene
from dynamics.app.scene import default_scene_text, parse_scene
from dynamics.physics.validation import InputError

OUTCOMES = default_scene_text().replace(
    'requests = ["outcomes", "verification", "figures"]', 'requests = ["outcomes"]'
)
VERIFY = default_scene_text().replace(
    'requests = ["outcomes", "verification", "figures"]', 'requests = ["outcomes", "verification"]'
)


#: The files of an OUTCOMES run, sorted: the closed-form table (Parquet, and CSV for a short run)
#: and results.json, with the marker.
OUTCOMES_FILES = [MARKER, "outcomes.csv", "outcomes.parquet", "results.json"]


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
    run = run_scene(parse_scene(OUTCOMES), out, progress=False)
    # the verification of the earlier run went with it
    assert sorted(contents(out)) == OUTCOMES_FILES
    assert (
        json.loads((out / "results.json").read_text())["files"]
        == run.files
        == [str(out / name) for name in ("results.json", "outcomes.parquet", "outcomes.csv")]
    )
    assert json.loads((out / MARKER).read_text())["files"] == OUTCOMES_FILES[1:]
    assert staging_left(out) == [] and left_beside(out) == []
    assert oct(out.stat().st_mode & 0o777) == oct(0o777 & ~_umask())


def left_beside(folder):
    """What a run leaves beside its output folder: nothing (no staging folder, no lock file)."""
    return sorted(p.name for p in folder.parent.iterdir() if p.name.startswith(f".{folder.name}."))


def test_an_empty_folder_is_written_into(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    run_scene(parse_scene(OUTCOMES), out, progress=False)
    assert sorted(contents(out)) == OUTCOMES_FILES


@pytest.mark.parametrize(
    "earlier, named",
    [
        ("none", "notes.txt"),  # a folder this package never wrote
        ("run", "notes.txt"),  # an earlier run, and a file put beside it
        ("run", "data/"),  # ... a folder put beside it
        ("forged", ".jkr-impact"),  # a marker that is not this package's
    ],
)
def test_a_folder_holding_what_the_package_did_not_write_is_refused_untouched(
    tmp_path, earlier, named
):
    out = tmp_path / "out"
    if earlier == "run":
        run_scene(parse_scene(OUTCOMES), out, progress=False)
    out.mkdir(exist_ok=True)
    if named.endswith("/"):
        (out / named).mkdir()
        (out / named / "kept.txt").write_text("mine")
    elif earlier == "forged":
        (out / MARKER).write_text(json.dumps({"written_by": "someone", "files": []}))
    else:
        (out / named).write_text("mine")
    before = tree(out)
    with pytest.raises(InputError) as refused:
        OutputFolder(out)
    message = str(refused.value)
    assert f"out = {str(out)!r}" in message and named in message and "move those away" in message
    assert tree(out) == before and left_beside(out) == []


def tree(folder):
    """Every file below ``folder`` (relative path -> bytes), and every folder."""
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else None
        for p in sorted(folder.rglob("*"))
    }


def test_the_cli_refuses_a_folder_it_did_not_write_before_computing(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    scene = tmp_path / "s.toml"
    scene.write_text(VERIFY)
    done = subprocess.run(
        [sys.executable, "-m", "dynamics", "run", str(scene), "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 2 and "thesis.tex" in done.stderr, done.stderr
    assert "did not write" in done.stderr and "Traceback" not in done.stderr
    assert tree(out) == {"thesis.tex": b"years of work"} and left_beside(out) == []


def test_files_put_into_the_folder_during_the_run_are_not_replaced(tmp_path):
    out = tmp_path / "out"
    run_scene(parse_scene(VERIFY), out, progress=False)
    earlier = tree(out)
    folder = OutputFolder(out)
    (folder.staging / "results.json").write_text("{}")  # the new run, staged
    (out / "added.txt").write_text("put here while the run computed")
    try:
        with pytest.raises(InputError, match="added.txt.*while this run computed"):
            folder.commit()
    finally:
        folder.discard()
    assert tree(out) == earlier | {"added.txt": b"put here while the run computed"}
    assert left_beside(out) == []


def test_a_second_run_into_a_folder_being_written_is_refused(tmp_path):
    out = tmp_path / "out"
    first = OutputFolder(out)
    try:
        with pytest.raises(InputError, match=rf"being written by another .*process {os.getpid()}"):
            run_scene(parse_scene(OUTCOMES), out, progress=False)
        assert not out.exists() and len(staging_left(out)) == 1  # the first run's, untouched
        (first.staging / "results.json").write_text("{}")
        first.commit()
    finally:
        first.discard()
    assert sorted(contents(out)) == [MARKER, "results.json"] and left_beside(out) == []
    run_scene(parse_scene(OUTCOMES), out, progress=False)  # the claim ended with the first run


HOLDER = textwrap.dedent("""
    import sys
    from dynamics.app.output import OutputFolder
    folder = OutputFolder(sys.argv[1])
    print("claimed", flush=True)
    sys.stdin.read()  # until the test kills this process or closes its stdin
""")


@pytest.mark.slow
def test_a_killed_run_does_not_block_the_next(tmp_path):
    """The claim of a folder is a flock, dropped by the kernel when its process dies: a second
    process is refused while the first lives (exit code 2, the holder named) and runs after the
    first was killed."""
    out = tmp_path / "out"
    scene = tmp_path / "s.toml"
    scene.write_text(OUTCOMES)
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(out)], stdin=subprocess.PIPE, stdout=subprocess.PIPE
    )
    try:
        assert holder.stdout.readline() == b"claimed\n"
        command = [sys.executable, "-m", "dynamics", "run", str(scene), "--out", str(out), "-q"]
        refused = subprocess.run(command, capture_output=True, text=True, timeout=300)
        assert refused.returncode == 2, refused.stderr
        assert f"being written by another jkr-impact run right now (process {holder.pid}" in (
            refused.stderr
        )
    finally:
        holder.kill()
        holder.wait()
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert sorted(contents(out)) == OUTCOMES_FILES and left_beside(out) == []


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
    run_scene(parse_scene(VERIFY), target, progress=False)  # an earlier run
    link.symlink_to(target)
    run_scene(parse_scene(OUTCOMES), link, progress=False)
    assert (
        link.is_symlink()
        and sorted(contents(link)) == OUTCOMES_FILES
        and sorted(contents(target)) == OUTCOMES_FILES
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "target"]


@pytest.fixture
def mounted(tmp_path):
    """A tmpfs mounted at a path the test names (mount(8) as root); the test is skipped where
    nothing can be mounted. Afterwards every mount below tmp_path is unmounted, wherever a rename
    took it (a run that moved it into a staging folder, as one used to)."""

    def mount(path):
        path.mkdir(parents=True, exist_ok=True)
        done = subprocess.run(["mount", "-t", "tmpfs", "jkr-test", str(path)], capture_output=True)
        if done.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
        return path

    yield mount
    with open("/proc/self/mounts") as table:
        points = [line.split()[1] for line in table]
    below = [p for p in points if p.startswith(f"{tmp_path}{os.sep}")]
    for point in sorted(below, key=len, reverse=True):  # the deepest first
        subprocess.run(["umount", "-l", point], check=True)


def test_a_folder_with_a_mount_inside_is_refused_and_nothing_on_it_deleted(tmp_path, mounted):
    out = tmp_path / "out"
    run_scene(parse_scene(OUTCOMES), out, progress=False)
    disk = mounted(out / "disk")
    (disk / "data.bin").write_bytes(b"on another filesystem")
    with pytest.raises(InputError, match="disk .a mount point or another filesystem"):
        run_scene(parse_scene(OUTCOMES), out, progress=False)
    assert os.path.ismount(disk) and (disk / "data.bin").read_bytes() == b"on another filesystem"
    assert staging_left(out) == []


def test_removal_never_crosses_a_mount_point(tmp_path, mounted):
    """What a removal meets below a mount point is left whole (shutil.rmtree would empty the
    mounted filesystem and then fail on the mount point); the rest goes."""
    leftover = tmp_path / ".out.staging-1-abc"
    (leftover / "sub").mkdir(parents=True)
    (leftover / "sub" / "ours.txt").write_text("x")
    (leftover / "results.json").write_text("{}")
    disk = mounted(leftover / "sub" / "disk")
    (disk / "data.bin").write_bytes(b"kept")
    output.remove_tree(leftover)
    assert os.path.ismount(disk) and (disk / "data.bin").read_bytes() == b"kept"
    remaining = sorted(str(p.relative_to(leftover)) for p in leftover.rglob("*"))
    assert remaining == ["sub", "sub/disk", "sub/disk/data.bin"]


def test_removal_follows_no_symlink(tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "kept.txt").write_text("x")
    leftover = tmp_path / ".out.staging-1-abc"
    leftover.mkdir()
    (leftover / "link").symlink_to(elsewhere)
    output.remove_tree(leftover)
    assert not leftover.exists() and (elsewhere / "kept.txt").read_text() == "x"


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
    assert staging_left(out) == []  # ... is removed by the next run, and so is its lock file
    assert left_beside(out) == []
    assert sorted(contents(out)) == OUTCOMES_FILES
