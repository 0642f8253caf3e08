"""The traces shipped with the package (dynamics.shipped) are the traces of today's source, and
one that is not this process's own trace is never used."""

import json
import os
import shutil
import subprocess
import sys
import textwrap

import pytest

from dynamics import cache, executor, runtime, shipped
from dynamics import program as impact_program
from dynamics.settings import Settings


def entry(width, settings):
    return cache.trace_key("impact", executor.describe(width, settings))


def same_environment() -> bool:
    """Whether this process traces as the shipped traces were traced: the same library versions
    and the package's own CPU client (on a GPU the programs differ)."""
    index = json.loads(shipped.INDEX.read_text())
    return (
        index["libraries"] == cache.traced_from("impact", {})["libraries"]
        and runtime.target().settings["client"] == "own-cpu"
    )


def test_each_shipped_trace_is_the_trace_of_todays_source():
    """Where the libraries are those the traces were made with, every shipped program is found
    and its text is exactly what tracing it now gives; elsewhere none is used."""
    if not same_environment():
        for width, settings in shipped.PROGRAMS:
            assert shipped.module(entry(width, settings)) is None
        return
    for width, settings in shipped.PROGRAMS:
        text = shipped.module(entry(width, settings))
        assert text is not None, (
            f"no current shipped trace of width {width}, {settings}: a traced module changed; "
            "write them anew with `python -m dynamics.shipped`"
        )
        traced = runtime.lower(impact_program.jitted(), executor.shapes(width), settings=settings)
        assert text == traced


def test_the_index_lists_every_shipped_file_and_nothing_else():
    index = json.loads(shipped.INDEX.read_text())
    listed = sorted(p["file"] for p in index["programs"].values())
    assert len(listed) == len(shipped.PROGRAMS)
    assert listed == sorted(p.name for p in shipped.FOLDER.glob("*.mlir.z"))


def test_a_trace_of_other_sources_is_not_used(monkeypatch):
    """An edit of a traced module changes the key: the shipped trace is then not found, and the
    program is traced."""
    monkeypatch.setattr(cache, "_source_hash", lambda: "an edited source")
    for width, settings in shipped.PROGRAMS:
        assert shipped.module(entry(width, settings)) is None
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
    shipped._index.cache_clear()
    try:
        key = entry(1, Settings())
        found = shipped.module(key)
        if not same_environment():
            assert found is None
            return
        assert found is not None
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
        shipped._index.cache_clear()
        assert shipped.module(key) is None
    finally:
        shipped._index.cache_clear()


def python(code: str, **env) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=300,
        env=dict(os.environ, **env),
    )


def test_the_cpu_client_is_chosen_without_importing_jax():
    """No JAX plugin installed and JAX_PLATFORMS unset or naming the CPU: the client is made
    without JAX; JAX_PLATFORMS naming another platform first: JAX is asked."""
    done = python(
        """
        import os, sys
        from dynamics import runtime
        os.environ["JAX_PLATFORMS"] = "cuda,cpu"
        other = runtime.known_cpu_only()
        os.environ["JAX_PLATFORMS"] = "cpu"
        cpu = runtime.known_cpu_only()
        del os.environ["JAX_PLATFORMS"]
        plain = runtime.known_cpu_only()
        runtime.target()
        print(other, cpu, plain, "jax" in sys.modules)
        """
    )
    assert done.returncode == 0, done.stderr
    plugins = any(
        __import__("importlib").util.find_spec(name) for name in ("jax_plugins", "libtpu")
    )
    assert done.stdout.split() == ["False", "True", str(not plugins), str(plugins)]
    assert done.stderr == ""  # XLA's INFO lines of a client made before JAX's import: none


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
            m.setattr(shipped, "module", lambda key: None)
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
        from dynamics import Material, Pair, Sphere, executor
        def fail(*args):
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
