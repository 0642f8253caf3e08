"""The program cache (dynamics.engine.cache) never gives a wrong number or a crash: every fault
injected into it ends in the numbers of a run without a cache, or in the cache being skipped with a
warning."""

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from dynamics import simulate_impact, simulate_impacts
from dynamics.engine import cache, executor, provenance
from dynamics.physics import jkr

FIELDS = ("e_n", "v_rebound", "energy_loss", "contact_time", "alpha_max", "steps", "de_n", "dW")


@pytest.fixture
def store(tmp_path):
    """An empty cache folder for the test, and this process's programs forgotten before and
    after."""
    executor.clear_memory()
    cache.set_directory(tmp_path)
    yield tmp_path / "programs"
    cache.set_directory()
    executor.clear_memory()


def speeds(pair):
    return jkr.sticking_velocity(pair) * np.array([0.8, 1.5, 40.0])


def run(pair, **options):
    return simulate_impacts(pair, speeds(pair), **options)


def uncached(pair, **options):
    """The reference: compiled in this process, no cache involved."""
    saved = cache.directory()
    executor.clear_memory()
    cache.set_directory(None)
    try:
        return run(pair, **options)
    finally:
        cache.set_directory(saved.parent if saved else None)
        executor.clear_memory()


def same(a, b):
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in FIELDS)


def entries(folder):
    return sorted(folder.glob("*.jkrprog"))


def fresh_process_memory():
    executor.clear_memory()


def test_a_damped_programs_canary_is_damped():
    """The canary a cached damped program must reproduce runs with damping (beta = 0.1), so a
    program whose damping term is wrong cannot pass it."""
    from dynamics.engine import executor
    from dynamics.numerics.settings import Settings
    from dynamics.physics.damping import dimensionless_coefficient
    from dynamics.physics.scaling import impact_scales

    assert executor.canary(Settings())[-1] == 0.0
    for model in ("velocity", "mass_velocity", "viscoelastic"):
        row = executor.canary(Settings(damping=model))
        sc = impact_scales(*row[:5])
        beta = dimensionless_coefficient(model, row[-1], row[2], float(sc.A), float(sc.T))
        assert beta == pytest.approx(executor.CANARY_DAMPING, rel=1e-12)


def test_a_stored_program_is_read_back_and_gives_the_same_numbers(silica_pair, store):
    reference = uncached(silica_pair)
    before = cache.stats.copy()
    written = run(silica_pair)
    assert len(entries(store)) == 1 and cache.stats["stored"] == before["stored"] + 1
    fresh_process_memory()
    read_back = run(silica_pair)
    assert cache.stats["loaded"] == before["loaded"] + 1
    assert read_back.timing["programs"] == ["loaded"]
    assert same(written, reference) and same(read_back, reference)


@pytest.mark.slow
def test_batches_of_other_sizes_reuse_the_program(silica_pair, store):
    """Two widths: one impact, 4, 5, 17 and 32 impacts share the width-one program; 40 and 700 (two
    chunks) the wide one."""
    vs = jkr.sticking_velocity(silica_pair)
    compiled = cache.stats["compiled"]
    simulate_impact(silica_pair, 2 * vs)
    for n in (4, 5, 17, 32):
        simulate_impacts(silica_pair, vs * np.linspace(1.5, 3.0, n))
    assert cache.stats["compiled"] == compiled + 1
    for n in (40, 700):
        simulate_impacts(silica_pair, vs * np.linspace(1.5, 3.0, n))
    assert cache.stats["compiled"] == compiled + 2


def damage(path, how):
    blob = bytearray(path.read_bytes())
    if how == "flip a bit":
        blob[len(blob) // 2] ^= 0x10
    elif how == "truncate":
        blob = blob[: len(blob) // 3]
    elif how == "empty":
        blob = bytearray()
    elif how == "foreign":
        blob = bytearray(os.urandom(4096))
    elif how == "header only":
        blob = blob[:200]
    path.write_bytes(bytes(blob))


@pytest.mark.slow
@pytest.mark.parametrize("how", ["flip a bit", "truncate", "empty", "foreign", "header only"])
def test_a_damaged_entry_is_rebuilt(silica_pair, store, how):
    reference = uncached(silica_pair)
    run(silica_pair)
    (entry,) = entries(store)
    damage(entry, how)
    fresh_process_memory()
    rejected = cache.stats["rejected"]
    again = run(silica_pair)
    assert cache.stats["rejected"] == rejected + 1 and again.timing["programs"] == ["compiled"]
    assert same(again, reference)
    fresh_process_memory()  # and the rebuilt entry is good again
    assert run(silica_pair).timing["programs"] == ["loaded"]


@pytest.mark.slow
def test_an_entry_under_another_key_is_refused(silica_pair, store):
    """A pull_off program renamed to the alpha_s program's key runs as neither."""
    reference = uncached(silica_pair)
    run(silica_pair)
    (alpha_s,) = entries(store)
    run(silica_pair, separation="pull_off")
    (pull_off,) = [p for p in entries(store) if p != alpha_s]
    alpha_s.write_bytes(pull_off.read_bytes())
    fresh_process_memory()
    assert same(run(silica_pair), reference)


@pytest.mark.slow
def test_a_forged_header_is_caught_by_the_canary(silica_pair, store):
    """A pull_off payload given the alpha_s entry's key, description and a matching hash: the canary
    impact it must reproduce gives it away."""
    reference = uncached(silica_pair)
    run(silica_pair)
    (alpha_s,) = entries(store)
    run(silica_pair, separation="pull_off")
    (pull_off,) = [p for p in entries(store) if p != alpha_s]
    good, _ = cache._unpack(alpha_s.read_bytes())
    forged, payload = cache._unpack(pull_off.read_bytes())
    forged.update(key=good["key"], describe=good["describe"], canary=good["canary"])
    head = json.dumps(forged, sort_keys=True).encode()
    alpha_s.write_bytes(cache.MAGIC + len(head).to_bytes(8, "little") + head + payload)
    fresh_process_memory()
    rejected = cache.stats["rejected"]
    assert same(run(silica_pair), reference) and cache.stats["rejected"] == rejected + 1


@pytest.mark.slow
def test_an_unusable_cache_folder_warns_and_runs_without(silica_pair, tmp_path):
    """A cache path below a regular file cannot be created (true even for root)."""
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    reference = uncached(silica_pair)
    executor.clear_memory()
    cache.set_directory(blocker / "cache")
    try:
        with pytest.warns(cache.CacheWarning, match="cannot be written"):
            result = run(silica_pair)
        assert same(result, reference)
    finally:
        cache.set_directory()
        executor.clear_memory()


def test_the_switch_and_the_location(monkeypatch, tmp_path):
    cache.set_directory()
    for off in ("off", "0", "false", "", "None"):
        monkeypatch.setenv(cache.ENV, off)
        assert cache.directory() is None
    monkeypatch.setenv(cache.ENV, str(tmp_path / "here"))
    assert cache.directory() == tmp_path / "here" / "programs"
    monkeypatch.delenv(cache.ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.directory() == tmp_path / "xdg" / "jkr-impact" / "programs"


def test_a_cache_off_compiles_and_stores_nothing(silica_pair, tmp_path, monkeypatch):
    monkeypatch.setenv(cache.ENV, "off")
    cache.set_directory()
    executor.clear_memory()
    stored = cache.stats["stored"]
    simulate_impact(silica_pair, 2 * jkr.sticking_velocity(silica_pair))
    assert cache.stats["stored"] == stored
    executor.clear_memory()


def test_the_key_covers_settings_sources_and_libraries(monkeypatch):
    base = cache.key("impact", {"width": 1})
    assert cache.key("impact", {"width": 16}) != base
    monkeypatch.setattr(provenance, "source_hash", lambda *layers: "another source")
    assert cache.key("impact", {"width": 1}) != base
    monkeypatch.undo()
    monkeypatch.setattr(provenance, "library_versions", lambda: {"jax": "0.0"})
    assert cache.key("impact", {"width": 1}) != base
    monkeypatch.undo()
    monkeypatch.setattr(cache, "_cpu_identity", lambda: "another CPU")
    assert cache.key("impact", {"width": 1}) != base
    monkeypatch.undo()
    monkeypatch.setenv(
        "XLA_FLAGS", os.environ.get("XLA_FLAGS", "") + " --xla_cpu_enable_fast_math=false"
    )
    assert cache.key("impact", {"width": 1}) != base


@pytest.mark.slow
def test_a_folder_others_may_write_is_not_used(silica_pair, store):
    """Loading an entry unpickles it: a cache folder writable by others is neither read nor
    written."""
    run(silica_pair)
    store.chmod(0o777)
    fresh_process_memory()
    loaded = cache.stats["loaded"]
    with pytest.warns(cache.CacheWarning, match="not yours alone"):
        again = run(silica_pair)
    assert again.timing["programs"] == ["compiled"] and cache.stats["loaded"] == loaded
    store.chmod(0o700)


def test_threads_that_need_one_program_compile_it_once(silica_pair, store):
    import concurrent.futures

    compiled = cache.stats["compiled"]
    with concurrent.futures.ThreadPoolExecutor(3) as pool:
        results = list(pool.map(lambda _: run(silica_pair), range(3)))
    assert cache.stats["compiled"] == compiled + 1
    assert all(same(r, results[0]) for r in results)


@pytest.mark.slow
def test_processes_writing_one_empty_cache_at_once_agree(tmp_path):
    """Three fresh processes on one empty cache: identical numbers, and one whole entry."""
    script = textwrap.dedent("""
        import sys, numpy as np, dynamics
        from dynamics import Material, Pair, Sphere
        silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
        pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)
        v = dynamics.sticking_velocity(pair) * np.array([0.8, 1.5, 40.0])
        r = dynamics.simulate_impacts(pair, v, solver="Tsit5", rtol=1e-8, atol=1e-8)
        print(repr(r.e_n.tolist()), repr(r.contact_time.tolist()))
    """)
    env = dict(os.environ, JKR_IMPACT_CACHE=str(tmp_path))
    procs = [
        subprocess.Popen([sys.executable, "-c", script], env=env, stdout=subprocess.PIPE, text=True)
        for _ in range(3)
    ]
    outputs = [p.communicate(timeout=600)[0] for p in procs]
    assert all(p.returncode == 0 for p in procs)
    assert len(set(outputs)) == 1 and outputs[0].strip()
    assert len(entries(tmp_path / "programs")) == 1 and not list(
        (tmp_path / "programs").glob(".*.tmp")
    )
    again = subprocess.run(
        [sys.executable, "-c", script], env=env, stdout=subprocess.PIPE, text=True, check=True
    )
    assert again.stdout == outputs[0]


def test_an_entry_that_is_not_a_regular_file_never_blocks(tmp_path):
    """A FIFO (or any file that is not a regular one) under an entry's name is not read, so it
    cannot block: the entry is skipped, with one warning, and the caller compiles."""
    folder = tmp_path / "cache"
    cache.set_directory(folder)
    try:
        entry = cache.key("impact", {"width": 1})
        programs = cache.directory()
        programs.mkdir(parents=True, mode=0o700)
        os.mkfifo(programs / f"{entry}.jkrprog", 0o600)
        with pytest.warns(cache.CacheWarning, match="not a regular file"):
            assert cache.load(entry, {"width": 1}, lambda payload, header: payload) is None
    finally:
        cache.set_directory()
