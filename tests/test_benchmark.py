"""The benchmark runs end to end (quick mode) and writes its table, data and figure."""

import importlib.util
import json
import math

import pytest

from dynamics.bench.benchmark import run_benchmark


@pytest.mark.slow
def test_quick_benchmark_writes_tables_and_a_figure(tmp_path):
    report = run_benchmark(tmp_path, quick=True)
    for name in ("benchmark.md", "benchmark.json", "benchmark.png"):
        assert (tmp_path / name).stat().st_size > 0
    methods = {r["method"] for r in report["rows"]}
    for expected in (
        "diffrax Dopri8",
        "scipy DOP853",
        "velocity Verlet",
        "FMU C core",
        "FMU via fmpy",
        "contact-time quadrature",
    ):
        assert expected in methods
    for row in report["rows"]:
        assert math.isfinite(row["seconds_per_impact"]) and row["seconds_per_impact"] > 0
        assert math.isfinite(row["max_de_n"])
    tight = [
        r
        for r in report["rows"]
        if r["method"] == "diffrax Dopri8" and r["setting"] == "rtol=1e-12"
    ]
    assert all(r["max_de_n"] < 1e-10 for r in tight)
    assert json.loads((tmp_path / "benchmark.json").read_text())["targets"]
    damped = {r["method"]: r for r in report["damped"] if r["setting"] == "rtol=1e-12"}
    assert damped["diffrax Dopri8 (damped)"]["max_de_n"] < 1e-10  # against itself at rtol 1e-14
    assert damped["scipy DOP853 (damped)"]["max_de_n"] < 1e-10  # the independent cross-check
    assert (tmp_path / "benchmark_damped.png").stat().st_size > 0
    assert "Damped impacts" in (tmp_path / "benchmark.md").read_text()
    lammps_rows = any("LAMMPS" in r["method"] for r in report["rows"])
    if importlib.util.find_spec("lammps") is not None:  # installed with [test] on Linux x86_64
        assert lammps_rows
    else:  # elsewhere the report says why the rows are missing
        assert not lammps_rows and any("LAMMPS" in note for note in report["notes"])


@pytest.mark.slow
def test_the_latency_benchmark_times_every_row_and_compiles_nothing_on_a_warm_cache(tmp_path):
    """`jkr-impact bench --latency` (one round): every row timed, the API rows load all their
    programs from the warm cache and compile one on an empty cache, and both files are
    written."""
    from dynamics.bench.latency import run_latency

    table = run_latency(tmp_path, rounds=1)
    data = json.loads((tmp_path / "latency.json").read_text())
    assert (tmp_path / "latency.md").read_text().endswith(table)
    seconds = data["seconds"]
    assert len(seconds) == 13 and all(math.isfinite(s) and s > 0 for s in seconds.values())
    compiled = data["compiled"]
    assert len(compiled) == 7
    assert {n for label, n in compiled.items() if "warm cache" in label} == {"0"}
    assert {n for label, n in compiled.items() if "empty cache" in label} == {"1"}
    assert math.isfinite(data["single_impact_seconds"]) and data["single_impact_seconds"] > 0
    assert "Floor measured with jax" in table
