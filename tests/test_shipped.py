"""The traces shipped with the package (dynamics.engine.shipped) are the traces of today's source,
and one that is not this process's own trace is never used."""

import hashlib
import json
import os
import shutil
import subprocess
import sys
import textwrap

import pytest

from dynamics.engine import cache, executor, provenance, runtime, shipped
from dynamics.numerics.settings import Settings


def entry(width, settings):
    """The shipped-trace key of a program in this process."""
    return shipped.key(executor.describe(width, settings, executor.jax_settings()))


def found(width, settings) -> str | None:
    """The shipped text this process would compile the program from, or None."""
    listed = shipped.find(executor.describe(width, settings, executor.jax_settings()))
    return None if listed is None else shipped.text(listed)


def usable_here() -> bool:
    """Whether the shipped traces can serve this process: the jaxlib they were made with, JAX's
    default settings and the package's own CPU client (on a GPU the programs differ)."""
    index = json.loads(shipped.INDEX.read_text())
    return (
        index["libraries"]["jaxlib"] == provenance.library_versions()["jaxlib"]
        and executor.jax_settings() == {}
        and runtime.target().settings["client"] == "own-cpu"
    )


def same_environment() -> bool:
    """Whether this process traces as the shipped traces were traced: every library's version
    the same as theirs, and usable here."""
    index = json.loads(shipped.INDEX.read_text())
    return usable_here() and index["libraries"] == provenance.library_versions()


@pytest.mark.slow
def test_each_shipped_trace_is_the_trace_of_todays_source():
    """Where the libraries are those the traces were made with, every shipped program is found
    and its text is exactly what tracing it now gives; with another jaxlib none is used."""
    if not usable_here():
        for width, settings in shipped.PROGRAMS:
            assert found(width, settings) is None
        return
    for width, settings in shipped.PROGRAMS:
        text = found(width, settings)
        assert text is not None, (
            f"no current shipped trace of width {width}, {settings}: a traced module changed; "
            "write them anew with `python -m dynamics.shipped`"
        )
        if same_environment():  # (other diffrax or JAX releases trace other text)
            assert text == executor.trace(width, settings)


def test_the_index_lists_every_shipped_file_and_nothing_else():
    index = json.loads(shipped.INDEX.read_text())
    listed = sorted(p["file"] for p in index["programs"].values())
    assert len(listed) == len(shipped.PROGRAMS)
    assert listed == sorted(p.name for p in shipped.FOLDER.glob("*.mlir.z"))


@pytest.mark.slow
def test_a_trace_of_other_sources_is_not_used(monkeypatch):
    """An edit of a traced module changes the key: the shipped trace is then not found, and the
    program is traced."""
    monkeypatch.setattr(provenance, "source_hash", lambda *layers: "an edited source")
    for width, settings in shipped.PROGRAMS:
        assert found(width, settings) is None
    executor.clear_memory()
    cache.set_directory(None)
    traced = cache.stats["traced"]
    try:
        executor.program(1, Settings())
    finally:
        cache.set_directory()
        executor.clear_memory()
    assert cache.stats["traced"] == traced + 1


@pytest.mark.parametrize("damage", ["truncated", "flipped", "missing", "index"])
def test_a_damaged_shipped_trace_is_not_used(tmp_path, monkeypatch, damage):
    """A file cut short, altered, missing, or an index that is not JSON: None, never a wrong or
    partial program."""
    folder = tmp_path / "programs"
    shutil.copytree(shipped.FOLDER, folder)
    monkeypatch.setattr(shipped, "FOLDER", folder)
    monkeypatch.setattr(shipped, "INDEX", folder / "index.json")
    shipped._read_index.cache_clear()
    try:
        key = entry(1, Settings())
        if not usable_here():
            assert found(1, Settings()) is None
            return
        assert found(1, Settings()) is not None
        name = json.loads((folder / "index.json").read_text())["programs"][key]["file"]
        target = folder / name
        if damage == "truncated":
            target.write_bytes(target.read_bytes()[:-100])
        elif damage == "flipped":  # a valid stream of other text: only the SHA-256 can tell
            import zlib

            text = zlib.decompress(target.read_bytes())
            altered = text.replace(b"stablehlo.add", b"stablehlo.subtract", 1)
            assert altered != text
            target.write_bytes(zlib.compress(altered))
        elif damage == "missing":
            target.unlink()
        else:
            (folder / "index.json").write_text('{"programs": ')
        shipped._read_index.cache_clear()
        assert found(1, Settings()) is None
    finally:
        shipped._read_index.cache_clear()


def test_a_trace_under_other_jax_settings_is_not_used():
    """JAX's settings that a trace depends on (its trace context) are in the key: under another
    one, as inside ``jax.numpy_rank_promotion("raise")``, no shipped trace is found."""
    import jax

    key = entry(1, Settings())
    with jax.numpy_rank_promotion("raise"):
        assert executor.jax_settings()["jax_numpy_rank_promotion"] == "'raise'"
        assert entry(1, Settings()) != key
        assert found(1, Settings()) is None


def python(code: str, unset: tuple[str, ...] = (), **env) -> subprocess.CompletedProcess:
    """``code`` in a fresh process, with the variables ``env`` set and ``unset`` removed."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=300,
        env={k: v for k, v in dict(os.environ, **env).items() if k not in unset},
    )


@pytest.mark.slow
def test_jax_settings_are_the_defaults_before_and_after_importing_jax():
    """Without JAX_* variables the settings are ``{}`` before JAX is imported and after, so the
    command line's cache entries serve a program that imported JAX first, and back; a JAX_*
    variable is in them before JAX is imported."""
    done = python(
        """
        import json, os
        from dynamics.engine import executor
        before = executor.jax_settings()
        os.environ["JAX_SCAN3"] = "1"
        variable = executor.jax_settings()
        del os.environ["JAX_SCAN3"]
        import jax
        print(json.dumps([before, variable, executor.jax_settings()]))
        """,
        JAX_PLATFORMS="cpu",
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == [{}, {"JAX_SCAN3": "1"}, {}]


@pytest.mark.slow
def test_a_jax_variable_that_changes_the_trace_means_tracing():
    """JAX_SCAN3=1 changes the trace: a process with it traces its program (the shipped trace is
    not used) and keeps it under a key of its own."""
    done = python(
        """
        import json
        import dynamics
        from dynamics import Material, Pair, Sphere, cache
        silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
        pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)
        dynamics.simulate_impact(pair, 0.1)
        print(json.dumps([cache.stats["traced"], cache.stats["compiled"]]))
        """,
        JKR_IMPACT_CACHE="off",
        JAX_SCAN3="1",
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == [1, 1]


_CHOICES = """
import os, sys
from dynamics.engine import runtime
os.environ["JAX_PLATFORMS"] = "cuda,cpu"
other = runtime.known_cpu_only()
os.environ["JAX_PLATFORMS"] = "cpu"
cpu = runtime.known_cpu_only()
del os.environ["JAX_PLATFORMS"]
os.environ["PJRT_NAMES_AND_LIBRARY_PATHS"] = "gpu:/opt/plugin.so"
named = runtime.known_cpu_only()
del os.environ["PJRT_NAMES_AND_LIBRARY_PATHS"]
plain = runtime.known_cpu_only()
runtime.target()
print(other, cpu, named, plain, "jax" in sys.modules)
"""


def test_the_cpu_client_is_chosen_without_importing_jax():
    """No JAX plugin installed and JAX_PLATFORMS unset or naming the CPU: the client is made
    without JAX; JAX_PLATFORMS naming another platform first, or a plugin library named: JAX is
    asked."""
    done = python(_CHOICES, unset=("TF_CPP_MIN_LOG_LEVEL",))  # as JAX finds it
    assert done.returncode == 0, done.stderr
    if shipped_plugins():
        pytest.skip("a JAX plugin is installed here")
    assert done.stdout.split() == ["False", "True", "False", "True", "False"]
    assert done.stderr == ""  # XLA's INFO lines of a client made before JAX's import: none


@pytest.mark.slow
def test_an_installed_plugin_means_asking_jax(tmp_path):
    """A ``jax_plugins`` package on the path (how a GPU's plugin is installed): not known to be
    CPU only, so JAX is imported and asked for its default backend."""
    (tmp_path / "jax_plugins").mkdir()
    done = python(_CHOICES, PYTHONPATH=str(tmp_path))
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "True", "False", "False", "True"]


def shipped_plugins() -> bool:
    """Whether this machine has a JAX plugin (then the client is JAX's to choose)."""
    import importlib.util

    return any(importlib.util.find_spec(name) for name in ("jax_plugins", "libtpu"))


@pytest.mark.slow
def test_a_default_program_is_compiled_without_tracing_and_runs_as_traced(silica_pair):
    """A fresh process with no cache: the default programs (one impact, a batch of 40, a
    trajectory) are compiled from the shipped traces, diffrax is never imported, and every
    number is the same as from the programs traced in this process."""
    if not same_environment():
        pytest.skip("the shipped traces are of other library versions: none is used here")
    import numpy as np

    from dynamics import simulate_impact, simulate_impacts

    speeds = [0.01 * 1.3**k for k in range(40)]
    done = python(
        f"""
        import json, sys
        import dynamics
        from dynamics import Material, Pair, Sphere, cache
        silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
        pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)
        one = dynamics.simulate_impact(pair, 0.1)
        many = dynamics.simulate_impacts(pair, {speeds!r})
        dense = dynamics.simulate_impact(pair, 0.1, trajectory=True)
        print(json.dumps(dict(
            one=one.e_n, many=many.e_n.tolist(), dense=dense.trajectory.alpha.tolist(),
            diffrax="diffrax" in sys.modules, traced=cache.stats["traced"],
            compiled=cache.stats["compiled"],
        )))
        """,
        JKR_IMPACT_CACHE="off",
    )
    assert done.returncode == 0, done.stderr
    got = json.loads(done.stdout.splitlines()[-1])
    assert (got["diffrax"], got["traced"], got["compiled"]) == (False, 0, 3)
    executor.clear_memory()
    cache.set_directory(None)
    try:
        before = cache.stats["traced"]
        with pytest.MonkeyPatch.context() as m:  # these traced here, not taken from the package
            m.setattr(shipped, "find", lambda described: None)
            one = simulate_impact(silica_pair, 0.1)
            many = simulate_impacts(silica_pair, speeds)
            dense = simulate_impact(silica_pair, 0.1, trajectory=True)
        assert cache.stats["traced"] == before + 3
    finally:
        cache.set_directory()
        executor.clear_memory()
    assert got["one"] == one.e_n
    assert np.array_equal(got["many"], many.e_n)
    assert np.array_equal(got["dense"], dense.trajectory.alpha)


@pytest.mark.slow
def test_a_failure_while_jax_is_imported_reaches_the_caller():
    """The program is made in a thread while the caller imports JAX: what it raises, the caller
    raises."""
    done = python(
        """
        import dynamics
        import threading
        from dynamics import Material, Pair, Sphere
        from dynamics.engine import executor
        def fail(*args):
            assert threading.current_thread().name == "jkr-impact program"  # beside the import
            raise ZeroDivisionError("made to fail")
        executor._obtain = fail
        silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
        pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)
        try:
            dynamics.simulate_impact(pair, 0.1)
        except ZeroDivisionError as exc:
            print("raised", exc)
        """,
        JKR_IMPACT_CACHE="off",
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "raised made to fail"


def test_the_wait_for_jax_is_not_counted_as_the_programs_time(monkeypatch):
    """A program made beside JAX's import waits for it before its first call; the seconds it
    reports (the "compile" of a run's summary) leave that wait out."""
    import time

    clock = executor._Clock()
    monkeypatch.setattr(runtime, "jax_module", lambda: time.sleep(0.5))
    clock.wait_for_jax()
    assert clock.waited >= 0.5 and clock.seconds() < 0.25


@pytest.mark.slow
def test_a_newer_diffrax_still_uses_the_shipped_programs(tmp_path):
    """The shipped traces are keyed on the package's traced source, the program and jaxlib, not on
    diffrax's version: a fresh process that finds diffrax 0.7.99 installed (its metadata, ahead of
    the real one on the path: the same code under another version) compiles the default programs
    from the shipped traces without tracing and without importing diffrax."""
    if not usable_here():
        pytest.skip("the shipped traces are of another jaxlib: none is used here")
    info = tmp_path / "diffrax-0.7.99.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: diffrax\nVersion: 0.7.99\n")
    done = python(
        """
        import json, sys
        from importlib import metadata
        import dynamics
        from dynamics import Material, Pair, Sphere, cache
        silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
        pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)
        dynamics.simulate_impact(pair, 0.1)
        dynamics.simulate_impacts(pair, [0.01 * 1.3**k for k in range(40)])
        dynamics.simulate_impact(pair, 0.1, trajectory=True)
        print(json.dumps(dict(
            diffrax_version=metadata.version("diffrax"), diffrax="diffrax" in sys.modules,
            traced=cache.stats["traced"], compiled=cache.stats["compiled"],
        )))
        """,
        JKR_IMPACT_CACHE="off",
        PYTHONPATH=os.pathsep.join(filter(None, [str(tmp_path), os.environ.get("PYTHONPATH")])),
    )
    assert done.returncode == 0, done.stderr
    got = json.loads(done.stdout.splitlines()[-1])
    assert got == dict(diffrax_version="0.7.99", diffrax=False, traced=0, compiled=3)


@pytest.mark.slow
def test_a_tampered_shipped_trace_does_not_poison_the_cache(tmp_path, monkeypatch, silica_pair):
    """A shipped trace altered together with its index entry (so that its SHA-256 matches) is
    compiled and cached; the restored, pristine package then never loads that program: the key of
    a program names the shipped trace it was compiled from."""
    import zlib

    from dynamics import simulate_impact

    if not usable_here():
        pytest.skip("the shipped traces are of another jaxlib: none is used here")
    folder = tmp_path / "programs"
    shutil.copytree(shipped.FOLDER, folder)
    index = json.loads((folder / "index.json").read_text())
    key = entry(1, Settings())
    listed = index["programs"][key]
    text = zlib.decompress((folder / listed["file"]).read_bytes())
    altered = text.replace(b"stablehlo.multiply", b"stablehlo.add", 1)
    assert altered != text
    (folder / listed["file"]).write_bytes(zlib.compress(altered))
    listed["sha256"] = hashlib.sha256(altered).hexdigest()
    (folder / "index.json").write_text(json.dumps(index))
    cache.set_directory(tmp_path / "cache")
    executor.clear_memory()
    try:
        with monkeypatch.context() as m:
            m.setattr(shipped, "FOLDER", folder)
            m.setattr(shipped, "INDEX", folder / "index.json")
            shipped._read_index.cache_clear()
            try:
                simulate_impact(silica_pair, 0.1)  # the altered program (any outcome will do)
            except Exception:
                pass
            stored = cache.stats["stored"]
        shipped._read_index.cache_clear()
        executor.clear_memory()
        loaded = cache.stats["loaded"]
        restored = simulate_impact(silica_pair, 0.1)
        assert cache.stats["loaded"] == loaded and cache.stats["stored"] >= stored
    finally:
        cache.set_directory()
        executor.clear_memory()
        shipped._read_index.cache_clear()
    cache.set_directory(None)  # the pristine program, compiled afresh
    try:
        assert restored.e_n == simulate_impact(silica_pair, 0.1).e_n
    finally:
        cache.set_directory()
        executor.clear_memory()
