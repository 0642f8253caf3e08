"""The work–precision benchmark (same as `jkr-impact bench`): run time against error for this
project's solvers, scipy, a velocity-Verlet loop, the FMU's C core and the closed-form floor.

Run: .venv/bin/python examples/benchmark.py [OUT_DIR] [--quick]
"""

import sys

from dynamics.bench.benchmark import run_benchmark

if (
    __name__ == "__main__"
):  # the LAMMPS rows run in a spawned process, which imports this file again
    args = [a for a in sys.argv[1:] if a != "--quick"]
    out = args[0] if args else "benchmark"
    run_benchmark(out, quick="--quick" in sys.argv)
    print(open(f"{out}/benchmark.md").read())
