"""Benchmarks of streamed sweeps, printed as Markdown tables (docs/performance.md):

* peak memory and wall time of ``jkr-impact run`` on an ``outcomes`` sweep of 10⁴ to 10⁷ impacts,
  each in a fresh process, as a user runs it;
* one ``verification`` sweep on this process alone and on a Dask LocalCluster of 1 and 2 worker
  processes (the scaling from 1 to 2 workers).

``python -m dynamics.bench.sweep_benchmark [--largest N] [--impacts N]``
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

from ..app.scene import parse_scene
from ..app.sweep import run_sweep

if TYPE_CHECKING:
    from distributed import Client

SCENE = """
name = "benchmark sweep"
[body1]
radius = 5e-6
material = "silica"
[body2]
radius = 5e-6
material = "silica"
[contact]
gamma = 0.03
[impact]
v_over_v_stick = {{ start = 0.1, stop = 100.0, num = {num}, spacing = "log" }}
[output]
requests = {requests}
chunk = {chunk}
"""


def memory_table(largest: int, folder: Path) -> str:
    """Wall time and peak RSS of the command for outcomes sweeps of 10⁴ .. ``largest`` impacts."""
    rows = ["| impacts | wall [s] | peak RSS [MiB] | output [MB] |", "|---:|---:|---:|---:|"]
    num = 10_000
    while num <= largest:
        scene = folder / f"outcomes-{num}.toml"
        scene.write_text(SCENE.format(num=num, requests='["outcomes"]', chunk=65536))
        out = folder / f"out-{num}"
        code = (
            "import resource, sys; from dynamics.cli import main; "
            f"rc = main(['run', {str(scene)!r}, '--out', {str(out)!r}, '-q']); "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr); "
            "sys.exit(rc)"
        )
        start = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c", code],
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        wall = time.perf_counter() - start
        peak = int(done.stderr.split()[-1]) / 1024  # ru_maxrss is in KiB on Linux
        size = sum(p.stat().st_size for p in out.iterdir()) / 1e6
        rows.append(f"| {num:.0e} | {wall:.2f} | {peak:.0f} | {size:.0f} |")
        num *= 10
    return "\n".join(rows)


def scaling_table(impacts: int, folder: Path) -> str:
    """One verification sweep: this process alone, then LocalClusters of 1 and 2 workers (warm:
    each setup runs the sweep once to build its programs, then once timed)."""
    from distributed import Client, LocalCluster

    scene = parse_scene(SCENE.format(num=impacts, requests='["verification"]', chunk=8192))
    rows = ["| where | wall [s] | µs an impact |", "|---|---:|---:|"]

    def timed(label: str, client: Client | None = None) -> None:
        run_sweep(scene, folder / "warm", progress=False, client=client)
        start = time.perf_counter()
        run_sweep(scene, folder / label.replace(" ", "-"), progress=False, client=client)
        wall = time.perf_counter() - start
        rows.append(f"| {label} | {wall:.2f} | {1e6 * wall / impacts:.1f} |")

    timed("this process (every core)")
    for workers in (1, 2):
        with (
            LocalCluster(
                n_workers=workers, threads_per_worker=1, dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            cores = _pin(client)
            timed(f"{workers} worker{'s' * (workers > 1)} (cores {cores})", client)
    return "\n".join(rows)


def _pin(client: Client) -> str:
    """Worker i onto core i, all its threads (so that 1 worker has 1 core and 2 workers 2)."""
    cpus = os.cpu_count()
    if cpus is None:
        raise RuntimeError("the number of cores is unknown: the workers cannot be pinned to cores")
    pids = sorted(client.run(os.getpid).values())
    for core, pid in enumerate(pids):
        subprocess.run(
            ["taskset", "-a", "-p", "-c", str(core % cpus), str(pid)],
            check=True,
            stdout=subprocess.DEVNULL,
        )
    return ", ".join(str(core % cpus) for core in range(len(pids)))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m dynamics.bench.sweep_benchmark")
    p.add_argument(
        "--largest", type=int, default=10**7, help="largest outcomes sweep (default 1e7)"
    )
    p.add_argument(
        "--impacts", type=int, default=65536, help="impacts of the scaling sweep (default 65536)"
    )
    args = p.parse_args(argv)
    print(f"Streamed sweeps on {os.cpu_count()} cores\n")
    with tempfile.TemporaryDirectory(prefix="jkr-impact-sweep-benchmark-") as tmp:
        print("Outcomes sweeps, `jkr-impact run` in a fresh process:\n")
        print(memory_table(args.largest, Path(tmp)), "\n", flush=True)
        print(f"A verification sweep of {args.impacts} impacts (Dopri8, rtol 1e-12), warm:\n")
        print(scaling_table(args.impacts, Path(tmp)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
