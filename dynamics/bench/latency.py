"""Time to first result: what a user waits for, from the command to the answer (``jkr-impact bench
--latency``).

Every row is a fresh Python process, timed from its start to its exit, with ``python -c "import
jax"`` as the floor; the rows run in rounds, one of each per round, and each reports its best
round, so that a noisy moment of a shared machine touches every row alike. "Empty cache" rows get
a new, empty program cache (``JKR_IMPACT_CACHE``); "warm" rows one that earlier rows filled.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

from ..app.scene import default_scene_text

ROUNDS = 3

_API = """
import sys, time
start = time.perf_counter()
import dynamics
from dynamics import Material, Pair, Sphere
silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)
n = int(sys.argv[1])
v = dynamics.sticking_velocity(pair) * 2.0
r = (
    dynamics.simulate_impact(pair, v)
    if n == 0
    else dynamics.simulate_impacts(pair, [v * (1 + i / n) for i in range(n)])
)
print(r.timing["programs"].count("compiled"))
"""

_SINGLE = """
import time, statistics
import dynamics
from dynamics import Material, Pair, Sphere
silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)
v = dynamics.sticking_velocity(pair) * 2.0
dynamics.simulate_impact(pair, v)
times = []
for i in range(2000):
    t = time.perf_counter()
    dynamics.simulate_impact(pair, v * (1 + 1e-4 * (i % 7)))
    times.append(time.perf_counter() - t)
print(statistics.median(times))
"""


def _sweep_scene(folder: Path) -> Path:
    text = default_scene_text()
    text = text.replace(
        "v_over_v_stick = "
        "[0.5, 0.9, 0.999, 1.001, 1.01, 1.1, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0, 100.0]",
        "v_over_v_stick = { start = 0.5, stop = 100.0, num = 2000 }",
    )
    text = text.replace(
        'requests = ["outcomes", "verification", "figures"]',
        'requests = ["outcomes", "verification"]',
    )
    path = folder / "sweep2000.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _timed(argv: list[str], env: dict[str, str]) -> tuple[float, str]:
    """Wall seconds of a fresh process, and what it printed."""
    start = time.perf_counter()
    done = subprocess.run(
        argv, env=env, check=True, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True
    )
    return time.perf_counter() - start, done.stdout


def _version(distribution: str) -> str:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return "(not installed)"


def run_latency(out: str | Path, rounds: int = ROUNDS) -> str:
    """Measure, write ``latency.md`` and ``latency.json`` into ``out`` and return the table."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    py = sys.executable
    cli = [py, "-m", "dynamics"]
    with tempfile.TemporaryDirectory(prefix="jkr-latency-") as folder:
        tmp = Path(folder)
        warm = dict(os.environ, JKR_IMPACT_CACHE=str(tmp / "warm-cache"))
        sweep = _sweep_scene(tmp)
        rows: list[tuple[str, list[str], dict | None]] = [
            ('python -c "import jax" (the floor)', [py, "-c", "import jax"], warm),
            ("jkr-impact --help", cli + ["--help"], warm),
            ("jkr-impact show-default", cli + ["show-default"], warm),
            (
                "jkr-impact (default scene), empty cache",
                cli + ["--quiet", "--out", str(tmp / "o1")],
                None,
            ),
            (
                "jkr-impact (default scene), warm cache",
                cli + ["--quiet", "--out", str(tmp / "o2")],
                warm,
            ),
            (
                "2000-speed outcomes + verification, warm cache",
                cli + ["run", str(sweep), "--quiet", "--out", str(tmp / "o3")],
                warm,
            ),
        ]
        for n in (0, 3, 5, 17, 1000):
            label = "first simulate_impact" if n == 0 else f"first simulate_impacts of {n}"
            rows.append(
                (f"API, fresh process, warm cache: {label}", [py, "-c", _API, str(n)], warm)
            )
        for n in (0, 1000):  # the two programs shipped traced for the API (dynamics.engine.shipped)
            label = "first simulate_impact" if n == 0 else f"first simulate_impacts of {n}"
            rows.append(
                (f"API, fresh process, empty cache: {label}", [py, "-c", _API, str(n)], None)
            )
        for _, argv, env in rows[4:]:  # fill the warm cache once: every program the warm rows use
            if env is warm:
                _timed(argv, warm)
        best = {label: float("inf") for label, _, _ in rows}
        compiled: dict[str, str] = {}
        for r in range(rounds):
            for i, (label, argv, env) in enumerate(rows):
                seconds, printed = _timed(
                    argv, env or dict(os.environ, JKR_IMPACT_CACHE=str(tmp / f"empty-{r}-{i}"))
                )
                best[label] = min(best[label], seconds)
                if argv[1:2] == ["-c"] and argv[2] == _API:
                    # programs compiled in the call: 0 on a warm cache, 1 on an empty one
                    compiled[label] = printed.strip()
        # the median of 2000 calls in a fresh process, best of the rounds like every other row
        single = min(float(_timed([py, "-c", _SINGLE], warm)[1]) for _ in range(rounds))
    floor = best[rows[0][0]]
    lines = [
        "| what the user does | wall [s] | / floor | programs compiled |",
        "|---|---:|---:|---:|",
    ]
    lines += [
        f"| {label} | {seconds:.2f} | {seconds / floor:.2f} | {compiled.get(label, '')} |"
        for label, seconds in best.items()
    ]
    lines += [
        "",
        "`simulate_impact` with default arguments, warm, median of 2000 calls (best of "
        f"{rounds} processes): "
        f"{1e6 * single:.0f} µs",
        "",
    ]
    # the floor depends on them (ml_dtypes 0.7.0 alone adds ~0.55 s to it: docs/performance.md)
    versions = ", ".join(f"{name} {_version(name)}" for name in ("jax", "jaxlib", "ml_dtypes"))
    lines += [f"Floor measured with {versions}.", ""]
    text = "\n".join(lines)
    (out / "latency.md").write_text(
        f"# Time to first result\n\nBest of {rounds} rounds, fresh processes.\n\n{text}"
    )
    (out / "latency.json").write_text(
        json.dumps(
            dict(rounds=rounds, seconds=best, compiled=compiled, single_impact_seconds=single),
            indent=1,
        )
    )
    return text
