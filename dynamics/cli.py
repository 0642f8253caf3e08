"""The ``jkr-impact`` command line.

``jkr-impact``                      run the built-in default scene, print the verification table
                                    and write figures to ./jkr-impact-output
``jkr-impact run SCENE.toml``       run a scene file (``--out DIR``, ``--json``, ``--quiet``,
                                    ``--scheduler tcp://host:8786`` for a Dask cluster)
``jkr-impact show-default [oblique]``  print the default scene, a template for your own (or
                                    the example oblique scene)
``jkr-impact figures [SCENE.toml]``  closed-form figures of a pair (branch, restitution,
                                    peeling, pressure)
``jkr-impact fmu build [-o PATH] [--fmi 2|3]``  build JKRImpact.fmu (Co-Simulation) with the
                                    C compiler
``jkr-impact bench [--out DIR] [--quick | --latency]``  work–precision benchmark, or time to
                                    first result
``jkr-impact lammps "pair_coeff * * jkr ..." --radius R --density RHO [--speed V] [--dt DT]``
                                    LAMMPS's e_n at a granular jkr line's time step against
                                    the exact impact (``--out DIR``: its table and figure)

Figures: ``--format png,svg,pdf`` and ``--dpi N`` (run, figures, lammps). Ctrl-C: one line on
stderr, exit status 130, no file half-written.

Nothing heavy is imported before it is needed: ``--help``, ``--version``, ``show-default`` and a
scene's validation errors import neither JAX nor matplotlib, and an ``outcomes`` scene no JAX.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import shlex
import sys
from dataclasses import replace
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

if TYPE_CHECKING:
    from .app.failures import Failures
    from .app.painter import Painter

DEFAULT_OUT = "jkr-impact-output"
#: The exit status of a command interrupted by Ctrl-C (SIGINT): 128 + 2, as a shell reports it.
INTERRUPTED = 130
DEFAULT_HAMAKER = "SiO2:silica:vacuum"


def _common_options(top_level: bool) -> argparse.ArgumentParser:
    """The options of a scene run, defined once: before the subcommand (for the default run) and
    after it mean the same. After it they default to "not given", so that they override an earlier
    value only when written (argparse would otherwise reset them to their defaults)."""
    p = argparse.ArgumentParser(add_help=False)

    def default(value: object) -> object:
        return value if top_level else argparse.SUPPRESS

    p.add_argument(
        "--out",
        help=f"output folder (default: {DEFAULT_OUT}; for bench: benchmark; for lammps: none, "
        "else its table and convergence figure)",
        default=default(None),
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print machine-readable results instead of tables",
        default=default(False),
    )
    p.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no progress messages on stderr",
        default=default(False),
    )
    return p


def _figure_options(top_level: bool) -> argparse.ArgumentParser:
    """The options of the figures a command writes (a scene run's, the closed-form ones, the
    LAMMPS check's); given, they override a scene's [output] formats and dpi."""
    p = argparse.ArgumentParser(add_help=False)
    default = None if top_level else argparse.SUPPRESS
    p.add_argument(
        "--format",
        default=default,
        metavar="FORMATS",
        help="figure file formats, comma-separated, of png, svg, pdf (default: the scene's, png)",
    )
    p.add_argument(
        "--dpi",
        type=int,
        default=default,
        help="figure resolution [dots per inch] (default: the scene's, 120)",
    )
    return p


def _figure_style(args: argparse.Namespace) -> dict:
    """The figure settings given on the command line, checked (``formats``, ``dpi``: the Scene's
    fields); InputError naming the option, its value and what is valid."""
    from .app.figures import DPI_RANGE, FORMATS
    from .physics.validation import InputError

    out: dict = {}
    given = getattr(args, "format", None)
    if given is not None:
        formats = [f.strip().lower() for f in given.split(",") if f.strip()]
        wrong = next((f for f in formats if f not in FORMATS), None) if formats else given
        if wrong is not None:
            raise InputError(
                f"--format {given!r}: {wrong!r} is not a figure format; valid formats: "
                f"{', '.join(FORMATS)} (comma-separated)"
            )
        out["formats"] = tuple(dict.fromkeys(formats))
    dpi = getattr(args, "dpi", None)
    if dpi is not None:
        low, high = DPI_RANGE
        if not low <= dpi <= high:
            raise InputError(
                f"--dpi {dpi} is out of range; valid range: integer in [{low}, {high}]"
            )
        out["dpi"] = dpi
    return out


class _Version(argparse.Action):
    """``--version``: the installed version, looked up only when asked for (argparse's own
    version action takes the string when the parser is made, and the lookup costs ~20 ms)."""

    def __init__(self, option_strings, dest, help="show the version and exit"):
        super().__init__(
            option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, nargs=0, help=help
        )

    def __call__(self, parser, namespace, values, option_string=None):
        from . import __version__

        print(f"jkr-impact {__version__}")
        parser.exit()


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="jkr-impact",
        parents=[_common_options(True), _figure_options(True)],
        description="Head-on impacts of adhesive elastic spheres on the JKR branch.",
    )
    p.add_argument("--version", action=_Version)
    common = [_common_options(False)]
    sub = p.add_subparsers(dest="command")
    figure = [_figure_options(False)]
    run = sub.add_parser("run", help="run a scene file", parents=common + figure)
    run.add_argument("scene", help="scene file (TOML); see `jkr-impact show-default`")
    run.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the impacts on this Dask scheduler's cluster, e.g. tcp://host:8786",
    )
    show = sub.add_parser("show-default", help="print the built-in default scene")
    show.add_argument(
        "example",
        nargs="?",
        choices=("default", "oblique"),
        default="default",
        help="which built-in scene: the head-on default (default) or the oblique example",
    )
    fig = sub.add_parser(
        "figures",
        help="draw the closed-form figures of a scene's pair (no time integration)",
        parents=common + figure,
    )
    fig.add_argument("scene", nargs="?", help="scene file (default: the built-in scene)")
    fig.add_argument(
        "--hamaker",
        default=None,
        help="Hamaker constant of Table 8.2 (Bergström 1997) as MATERIAL:AGAINST:MEDIUM, for the "
        f"interaction-energy figure (default: {DEFAULT_HAMAKER}, said on stderr)",
    )
    bench = sub.add_parser(
        "bench",
        help="work-precision benchmark (run time against error), tables and a figure",
        parents=common,
    )
    bench.add_argument(
        "--quick",
        action="store_true",
        help="fewer solvers, tolerances and impacts (about a minute)",
    )
    bench.add_argument(
        "--latency",
        action="store_true",
        help="only the time to first result: commands and first API calls in fresh processes",
    )
    lmp = sub.add_parser(
        "lammps",
        parents=common + figure,
        help="check a LAMMPS granular jkr pair_coeff line and time step against the exact impact",
    )
    lmp.add_argument(
        "pair_coeff",
        help='the line, e.g. "pair_coeff * * jkr 7.2e10 0 0.17 0.03 '
        'damping velocity tangential linear_nohistory 0 0"',
    )
    lmp.add_argument(
        "--radius", type=float, required=True, help="sphere radius [m] (two equal spheres)"
    )
    lmp.add_argument("--density", type=float, required=True, help="sphere density [kg/m^3]")
    lmp.add_argument(
        "--speed", type=float, default=None, help="impact speed [m/s] (default: 3 elastic v_s)"
    )
    lmp.add_argument(
        "--dt", type=float, default=None, help="LAMMPS time step [s] (default: contact time / 100)"
    )
    lmp.add_argument(
        "--angle",
        type=float,
        action="append",
        default=None,
        help="an oblique impact at this angle [deg] (repeat for more): the line's tangential, "
        "rolling and twisting models beside ours at t_c/100, /200, /400 (docs/oblique.md)",
    )
    lmp.add_argument(
        "--spin",
        type=float,
        nargs=2,
        default=(0.0, 0.0),
        metavar=("W1", "W2"),
        help="with --angle: the spins about the axis normal to the plane of impact [rad/s]",
    )
    fmu = sub.add_parser("fmu", help="the co-simulation FMU").add_subparsers(
        dest="fmu_command", required=True
    )
    build = fmu.add_parser("build", help="build JKRImpact.fmu from the C sources")
    build.add_argument(
        "-o", "--output", default="JKRImpact.fmu", help="path of the FMU (default: JKRImpact.fmu)"
    )
    build.add_argument(
        "--fmi", type=int, choices=(2, 3), default=2, help="FMI version (default: 2)"
    )
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    args.argv = sys.argv[1:] if argv is None else list(argv)
    if args.command == "show-default":  # a file of the package: nothing to import
        print(
            resources.files("dynamics.app")
            .joinpath(f"scenes/{args.example}.toml")
            .read_text(encoding="utf-8"),
            end="",
        )
        return 0
    # A scene run's figures are drawn by a painter process; started first, its matplotlib import
    # overlaps the loading of the scene and the integration (closed by the run, or below)
    painters: list[Painter] = []
    if args.command in (None, "run"):  # a scene run, which may write figures
        from .app import painter

        painters = painter.start()
    try:
        return _main(args, painters)
    except KeyboardInterrupt as exc:
        # Ctrl-C: one line, no traceback, the shell's status for SIGINT. Each command's own
        # interrupt says what it kept (a sweep's chunks) or that nothing was written; the outputs
        # are whole or absent (written in staging folders and swapped in, or not at all).
        said = f": {exc}" if str(exc) else ""
        print(f"jkr-impact: interrupted{said}", file=sys.stderr)
        return INTERRUPTED
    finally:
        for p in painters:
            p.close()


def _main(args: argparse.Namespace, painters: list[Painter]) -> int:
    from .app.scene import SceneError, default_scene, load_scene
    from .physics.validation import InputError

    if args.command == "fmu":
        from fmu import BuildError, build_fmu

        try:
            print(build_fmu(args.output, fmi_version=args.fmi))
        except BuildError as exc:
            print(f"jkr-impact: error: {exc}", file=sys.stderr)
            return 1
        return 0
    if args.command == "lammps":
        return _lammps(args)
    if args.command == "bench":
        out = args.out or "benchmark"
        if args.latency:
            from .bench.latency import run_latency

            print(run_latency(out), end="")
            return 0
        from .bench.benchmark import run_benchmark

        try:
            run_benchmark(out, quick=args.quick)
        except KeyboardInterrupt:
            raise KeyboardInterrupt(
                f"the benchmark stopped before its results; {out} holds no partial file (each "
                "is written whole, at the end)"
            ) from None
        print((Path(out) / "benchmark.md").read_text(), end="")
        print(f"Wrote {out}/benchmark.md, benchmark.json, benchmark.png")
        return 0
    try:
        scene = load_scene(args.scene) if getattr(args, "scene", None) else default_scene()
        scene = replace(scene, **_figure_style(args))
        if args.command == "figures":
            from .physics import hamaker

            if args.hamaker is None:
                print(
                    "jkr-impact: the interaction-energy figure uses the Hamaker constant of "
                    f"{DEFAULT_HAMAKER} (Table 8.2, Bergström 1997); choose another with "
                    "--hamaker MATERIAL:AGAINST:MEDIUM",
                    file=sys.stderr,
                )
            A = hamaker.hamaker(*(args.hamaker or DEFAULT_HAMAKER).split(":"))
    except (SceneError, InputError, TypeError) as exc:
        print(f"jkr-impact: error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out or DEFAULT_OUT)
    if args.command == "figures":
        from .app.figures import Style, seed_figures

        style = Style(scene.formats, scene.dpi)
        for path in seed_figures(scene.pair, A, scene.separation, out, style):
            print(path)
        return 0
    from .app.report import regime_warning
    from .app.runner import run_scene

    warning = regime_warning(scene.pair)
    if warning:  # a warning, on stderr: stdout holds the results
        print(f"jkr-impact: {warning}", file=sys.stderr)
    client = None
    try:
        if getattr(args, "scheduler", None):
            from .engine.distributed import connect

            client = connect(args.scheduler)
        run = run_scene(
            scene, out, progress=not (args.json or args.quiet), client=client, painters=painters
        )
    except InputError as exc:  # an unusable output folder or scheduler, refused before any work
        # (or a run stopped by a full disk or a lost cluster, the output as it was)
        resume = f"; resume with: {_command_line(args)}" if getattr(exc, "resumable", 0) else ""
        print(f"jkr-impact: error: {exc}{resume}", file=sys.stderr)
        return 2
    finally:
        if client is not None:
            _close_quietly(client)
    print(json.dumps(run.as_json(), indent=1) if args.json else run.text())
    return _failed_status(run.failures)


def _lammps(args: argparse.Namespace) -> int:
    """``jkr-impact lammps``: the check printed, and with ``--out`` its table and convergence
    figure written there, the folder replaced as a whole like a scene run's (claimed, and an
    unusable one refused, before LAMMPS starts)."""
    from .app.figures import Style
    from .app.output import OutputFolder
    from .peers.lammps_check import run_check, write
    from .physics.validation import InputError

    if args.angle:
        return _lammps_oblique(args)
    folder = None
    try:
        style = Style(**_figure_style(args))
        folder = OutputFolder(args.out) if args.out else None
        result = run_check(args.pair_coeff, args.radius, args.density, args.speed, args.dt)
        files = []
        if folder is not None and folder.staging is not None:
            written = write(result, folder.staging, style.formats, style.dpi)
            files = [str(folder.path / name) for name in written]
            folder.commit()
    except InputError as exc:
        print(f"jkr-impact: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        if folder is None or folder.staging is None:  # no output, or it is in place
            raise
        raise KeyboardInterrupt(f"nothing was written; {folder.given} is as it was") from None
    finally:
        if folder is not None:
            folder.discard()
    print(json.dumps(result.as_dict(), indent=1) if args.json else result.text())
    if files and not args.json:
        print("\nWrote: " + ", ".join(files))
    return 0


def _lammps_oblique(args: argparse.Namespace) -> int:
    """``jkr-impact lammps LINE --angle A ...``: the oblique check printed, and with ``--out`` its
    table written there as ``lammps_oblique.txt`` (the folder replaced as a whole)."""
    from .app.output import OutputFolder
    from .peers.lammps_oblique import run_line
    from .physics.validation import InputError

    folder = None
    try:
        for name, value in (("--dt", args.dt), ("--json", args.json or None)):
            if value is not None:
                raise InputError(
                    f"{name} is not taken with --angle (the oblique check's steps are t_c/100, "
                    "/200, /400; its table is text)"
                )
        folder = OutputFolder(args.out) if args.out else None
        text, _ = run_line(
            args.pair_coeff, args.radius, args.density, args.speed, args.angle, tuple(args.spin)
        )
        files = []
        if folder is not None and folder.staging is not None:
            (folder.staging / "lammps_oblique.txt").write_text(text + "\n", encoding="utf-8")
            files = [str(folder.path / "lammps_oblique.txt")]
            folder.commit()
    except InputError as exc:
        print(f"jkr-impact: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        if folder is None or folder.staging is None:
            raise
        raise KeyboardInterrupt(f"nothing was written; {folder.given} is as it was") from None
    finally:
        if folder is not None:
            folder.discard()
    print(text)
    if files:
        print("\nWrote: " + ", ".join(files))
    return 0


def _command_line(args: argparse.Namespace) -> str:
    """The command that ran, as a shell line (the same command resumes a stopped sweep)."""
    return shlex.join(["jkr-impact", *args.argv])


def _close_quietly(client) -> None:
    """Close a Dask client; one whose scheduler is gone may fail to, with nothing left to do."""
    dask_log = logging.getLogger("distributed")
    level = dask_log.level
    dask_log.setLevel(logging.CRITICAL)  # (its reconnection attempts, after the run's message)
    try:
        client.close(timeout=CLOSE_TIMEOUT)
    except Exception:  # (a lost scheduler: the connection is gone already)
        pass
    finally:
        dask_log.setLevel(level)


#: Seconds to wait for a Dask client to close (its scheduler may be gone).
CLOSE_TIMEOUT = 5


def _failed_status(failures: Failures | None) -> int:
    """The exit status of a scene run that wrote its outputs: 0, also where some impacts failed
    (the outputs are complete and say which and why), but 1 where every impact failed, with the
    summary's message on stderr: such a run has no result at all."""
    if failures is None or not failures.all_failed:
        return 0
    print(f"jkr-impact: error: {failures.text()}", file=sys.stderr)
    return 1


def command() -> NoReturn:
    """The ``jkr-impact`` console command: :func:`main`, then the process ends without the
    interpreter's teardown. Once the outputs are written and closed and the streams flushed, that
    teardown does nothing a user needs, and with JAX loaded it is ~0.13 s of a 1.2 s warm run
    (measured). A reader that went away ends it with status 1, not a traceback. An exception, or
    an exit from argparse, ends the process the usual way, and so does a run under a profiler,
    tracer, coverage or a debugger (they write their results at exit)."""
    try:
        code = main()
        sys.stdout.flush()
    except BrokenPipeError:
        # The reader went away (``jkr-impact | head``): no traceback, exit status 1, and stdout
        # pointed at devnull so that nothing tries to flush into the closed pipe again (Python's
        # documented remedy; the run's files were committed before it printed).
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 1
    if _observed():
        sys.exit(code)
    logging.shutdown()  # what the skipped teardown would flush: logging's handlers, the streams
    sys.stderr.flush()
    os._exit(code)


def _observed() -> bool:
    """Whether a profiler, tracer or debugger watches this process: the hooks of sys.setprofile
    and sys.settrace, and from Python 3.12 the tools of sys.monitoring (cProfile and coverage use
    those there)."""
    if sys.getprofile() is not None or sys.gettrace() is not None:
        return True
    monitoring = getattr(sys, "monitoring", None)
    return monitoring is not None and any(monitoring.get_tool(i) for i in range(6))


if __name__ == "__main__":
    command()
