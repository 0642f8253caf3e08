"""The ``jkr-impact`` command line.

``jkr-impact``                      run the built-in default scene, print the verification table
                                    and write figures to ./jkr-impact-output
``jkr-impact run SCENE.toml``       run a scene file (``--out DIR``, ``--json``)
``jkr-impact show-default``         print the default scene, a template for your own
``jkr-impact figures [SCENE.toml]``  the seed's figures (8.20–8.22, peeling, pressure) of a pair
``jkr-impact fmu build [-o PATH] [--fmi 2|3]``  build JKRImpact.fmu (Co-Simulation) with the C compiler
``jkr-impact bench [--out DIR] [--quick]``  work–precision benchmark: tables and a figure
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

DEFAULT_OUT = "jkr-impact-output"


def _enable_compilation_cache() -> None:
    """Persist traced and compiled programs across runs, so a second run neither traces nor
    compiles: JAX's compilation cache, and the exported programs of dynamics.impact beside it."""
    import jax

    from . import impact

    cache = os.environ.get("JKR_IMPACT_CACHE", str(Path.home() / ".cache" / "jkr-impact"))
    if cache:
        jax.config.update("jax_compilation_cache_dir", str(Path(cache) / "xla"))
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
        jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
        impact.PROGRAM_CACHE = Path(cache) / "programs"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="jkr-impact", description="Head-on impacts of adhesive elastic spheres on the JKR branch.")
    sub = p.add_subparsers(dest="command")
    run = sub.add_parser("run", help="run a scene file")
    run.add_argument("scene", help="scene file (TOML); see `jkr-impact show-default`")
    run.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default: {DEFAULT_OUT})")
    run.add_argument("--json", action="store_true", help="print machine-readable results instead of tables")
    sub.add_parser("show-default", help="print the built-in default scene")
    fig = sub.add_parser("figures", help="draw the seed's figures for a scene's pair (no time integration)")
    fig.add_argument("scene", nargs="?", help="scene file (default: the built-in scene)")
    fig.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default: {DEFAULT_OUT})")
    fig.add_argument("--hamaker", default="SiO2:silica:vacuum",
                     help="Table 8.2 entry MATERIAL:AGAINST:MEDIUM for Fig. 8.20 (default: SiO2:silica:vacuum)")
    bench = sub.add_parser("bench", help="work-precision benchmark (run time against error), tables and a figure")
    bench.add_argument("--out", default="benchmark", help="output folder (default: benchmark)")
    bench.add_argument("--quick", action="store_true", help="fewer solvers, tolerances and impacts (about a minute)")
    fmu = sub.add_parser("fmu", help="the co-simulation FMU").add_subparsers(dest="fmu_command", required=True)
    build = fmu.add_parser("build", help="build JKRImpact.fmu from the C sources")
    build.add_argument("-o", "--output", default="JKRImpact.fmu", help="path of the FMU (default: JKRImpact.fmu)")
    build.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version (default: 2)")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output folder of the default run (default: {DEFAULT_OUT})")
    p.add_argument("--json", action="store_true", help="print machine-readable results instead of tables")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    from .scene import SceneError, default_scene, default_scene_text, load_scene
    from .validation import InputError

    if args.command == "fmu":
        from fmu import BuildError, build_fmu

        try:
            print(build_fmu(args.output, fmi_version=args.fmi))
        except BuildError as exc:
            print(f"jkr-impact: error: {exc}", file=sys.stderr)
            return 1
        return 0
    if args.command == "bench":
        _enable_compilation_cache()
        from .benchmark import run_benchmark

        run_benchmark(args.out, quick=args.quick)
        print((Path(args.out) / "benchmark.md").read_text(), end="")
        print(f"Wrote {args.out}/benchmark.md, benchmark.json, benchmark.png")
        return 0
    if args.command == "show-default":
        print(default_scene_text(), end="")
        return 0
    try:
        scene = load_scene(args.scene) if getattr(args, "scene", None) else default_scene()
        if args.command == "figures":
            from . import hamaker

            A = hamaker.hamaker(*args.hamaker.split(":"))
    except (SceneError, InputError, TypeError) as exc:
        print(f"jkr-impact: error: {exc}", file=sys.stderr)
        return 2
    if args.command == "figures":
        from .figures import seed_figures

        for path in seed_figures(scene.pair, A, scene.separation, Path(args.out)):
            print(path)
        return 0
    _enable_compilation_cache()
    from .runner import run_scene

    run = run_scene(scene, args.out, progress=not args.json)
    print(json.dumps(run.as_json(), indent=1) if args.json else run.text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
