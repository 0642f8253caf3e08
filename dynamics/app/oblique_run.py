"""Run an oblique scene (docs/scenes.md, Oblique impacts): every speed of [impact] with every
impact angle (or tangential speed) of [oblique], integrated by
:func:`dynamics.simulation.oblique.simulate_oblique_impacts` with ``throw=False`` (a failed impact
keeps its status and NaN for its integrated fields, as in a head-on scene), its table printed and
written as ``oblique.parquet`` (a row an impact, the units in the metadata, through the writer of
every table), and its figures drawn (:mod:`dynamics.app.oblique_figures`).

An oblique program that is not compiled yet takes ~25–40 s to compile with all three channels on a
2-core machine (dynamics.simulation.oblique): a run says so on stderr before it starts. The impacts
run on this machine: an oblique scene is neither streamed nor sent to a Dask cluster yet."""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..physics import jkr
from ..physics.bodies import Sphere
from ..physics.oblique_impact import CHANNELS
from ..simulation.oblique import ObliqueResult, simulate_oblique_impacts
from . import columns, oblique_figures, report, sweep
from .columns import UNITS
from .failures import OK, Failures, Stopped, summary_lines
from .figures import Style
from .output import OutputFolder
from .records import finite_or_none, scene_json, table_metadata
from .scene import Oblique, Scene

#: The table's name (its file: oblique.parquet, and oblique.csv beside it).
TABLE = "oblique"
#: ObliqueResult's fields that the integration makes, each a column under its own name: NaN in a
#: failed impact's row (its inputs, KE_in, steps and status stay).
INTEGRATED = (
    "e_n",
    "e_t",
    "v_normal_out",
    "v_slip_out",
    "rebound_angle",
    "impulse_ratio",
    "contact_time",
    "KE_out",
    "W_branch",
    "W_damping",
    "W_friction",
    "W_rolling",
    "W_twisting",
    "E_spring",
    "energy_residual",
)
#: The bodies' velocities after (ObliqueResult.velocities), each a column NAME_out.
AFTER = ("u1", "u2", "spin1", "spin2", "twist1", "twist2")


@dataclass
class ObliqueRun:
    """An oblique scene's impacts (``v_impact`` [m/s] and ``angle`` [deg], speed-major:
    :meth:`dynamics.app.scene.Oblique.impacts`) and their results; ``seconds``: the
    integration's wall time, compilation included."""

    scene: Scene
    constants: jkr.JKRConstants
    v_impact: np.ndarray
    angle: np.ndarray
    results: list[ObliqueResult]
    seconds: float
    files: list[str] = field(default_factory=list)
    _columns: dict[str, np.ndarray] | None = field(default=None, repr=False, compare=False)

    @property
    def oblique(self) -> Oblique:
        assert self.scene.oblique is not None
        return self.scene.oblique

    @property
    def failures(self) -> Failures:
        return Failures.of(self.scene, [r.status for r in self.results], self.v_impact)

    def table(self) -> dict[str, np.ndarray]:
        """The table, a column a field: the inputs, then every result of each impact (made once:
        the printout, results.json, the files and the figures show the same one)."""
        if self._columns is None:
            self._columns = self._made_table()
        return self._columns

    def _made_table(self) -> dict[str, np.ndarray]:
        results, ob = self.results, self.oblique
        ok = np.array([r.status == OK for r in self.results])
        theta = np.radians(self.angle)
        out = {
            "v_impact": self.v_impact,
            "angle": self.angle,
            "v_normal_in": np.array([r.v_normal_in for r in results]),
            "v_tangential_in": self.v_impact * np.sin(theta),
            "v_slip_in": np.array([r.v_slip_in for r in results]),
        }
        for i, name in enumerate(("spin1", "spin2")):
            out[f"{name}_in"] = np.full(len(results), ob.spin[i])
        for i, name in enumerate(("twist1", "twist2")):
            out[f"{name}_in"] = np.full(len(results), ob.twist[i])
        out["KE_in"] = np.array([r.KE_in for r in results])
        for name in INTEGRATED:
            out[name] = np.where(ok, [float(getattr(r, name)) for r in results], np.nan)
        for name in AFTER:
            out[f"{name}_out"] = np.where(ok, [r.velocities[name] for r in results], np.nan)
        out["stuck"] = np.array([r.stuck for r in results], dtype=bool)
        out["transitions"] = np.array([len(r.transitions) for r in results], dtype=np.int64)
        out["steps"] = np.array([r.steps for r in results], dtype=np.int64)
        out["status"] = np.array([r.status for r in results], dtype=str)
        return out

    def text(self) -> str:
        s = self.scene
        parts = report.scene_header(s, self.constants)
        parts += ["", describe_models(self.oblique), "", _table_text(self.table())]
        parts += [
            f"{len(self.results)} oblique impacts in {self.seconds:.3g} s (compiling or loading "
            "their programs included)"
        ]
        parts += summary_lines(self.failures)
        if self.files:
            parts += ["", "Wrote: " + ", ".join(self.files)]
        return "\n".join(parts)

    def as_json(self) -> dict:
        out = scene_json(self.scene, self.constants)
        out["scene"]["oblique"] = oblique_json(self.oblique)
        table = self.table()
        out[TABLE] = {k: v.tolist() for k, v in table.items()}
        out["events"] = [  # (a failed impact's: null, as its integrated fields)
            {"transitions": [list(t) for t in r.transitions], "stick": r.stick}
            if r.status == OK
            else None
            for r in self.results
        ]
        out["timing"] = {"seconds": self.seconds}  # (the programs' compilation or loading too)
        out["failures"] = self.failures.as_json()
        out["files"] = self.files
        out["units"] = {name: UNITS[name] for name in sorted(table) if name in UNITS}
        return finite_or_none(out)


def oblique_json(ob: Oblique) -> dict:
    """The [oblique] table of a scene as results.json and the table's metadata hold it."""
    models = {}
    for kind in CHANNELS:
        m = getattr(ob, kind)
        models[kind] = None if m is None else {"model": m.model, **dict(m.coefficients)}
    given = (
        {"angles": ob.angles.tolist()}
        if ob.angles is not None
        else {"tangential_speeds": np.asarray(ob.tangential_speeds).tolist()}
    )
    return given | {"spin": list(ob.spin), "twist": list(ob.twist)} | models


def describe_models(ob: Oblique) -> str:
    """One line of the frictional models and the spins, for the printed report."""

    def named(m) -> str:
        if m is None:
            return "none"
        coefficients = ", ".join(f"{k} = {v:g}" for k, v in m.coefficients.items())
        return f"{m.model}" + (f" ({coefficients})" if coefficients else "")

    return (
        f"Oblique impacts: tangential {named(ob.tangential)}; rolling {named(ob.rolling)}; "
        f"twisting {named(ob.twisting)}; spin {list(ob.spin)} rad/s, twist {list(ob.twist)} "
        "rad/s (body 1, body 2; docs/oblique.md for the signs)"
    )


def _table_text(t: dict[str, np.ndarray]) -> str:
    """The printed table: a row an impact; a failed impact shows its status, a stuck one no
    rebound."""
    head = (
        f"{'v [m/s]':>11} {'angle [deg]':>11} {'e_n':>10} {'e_t':>10} {'rebound [deg]':>13}"
        f" {'spin1 [rad/s]':>13} {'spin2 [rad/s]':>13} {'resid/KE':>9} {'events':>6}  status"
    )
    lines = [head, "-" * len(head)]
    with np.errstate(divide="ignore", invalid="ignore"):
        residual = t["energy_residual"] / t["KE_in"]
    for i in range(t["v_impact"].size):
        start = f"{t['v_impact'][i]:>11.5g} {t['angle'][i]:>11.5g}"
        status = str(t["status"][i])
        if status != OK:
            lines.append(
                f"{start} {'':>10} {'':>10} {'':>13} {'':>13} {'':>13} {'':>9} {'':>6}  {status}"
            )
            continue
        e_n = "stuck" if t["stuck"][i] else f"{t['e_n'][i]:.8f}"
        rebound = "" if t["stuck"][i] else f"{t['rebound_angle'][i]:.6g}"
        lines.append(
            f"{start} {e_n:>10} {t['e_t'][i]:>10.6f} {rebound:>13}"
            f" {t['spin1_out'][i]:>13.6g} {t['spin2_out'][i]:>13.6g} {residual[i]:>9.1e}"
            f" {t['transitions'][i]:>6}  {status}"
        )
    return "\n".join(lines)


def compute(scene: Scene, progress: bool) -> ObliqueRun:
    """Integrate every impact of the oblique scene ``scene``."""
    ob = scene.oblique
    if ob is None:
        raise ValueError(f"scene {scene.name!r} has no [oblique] table")
    v, angle = ob.impacts(scene.velocities)
    if progress:  # (a bar would not move: one batch, most of it the compilation)
        print(
            f"jkr-impact: integrating {v.size} oblique impact{'s' * (v.size > 1)} (a program "
            "not compiled yet takes ~25-40 s with every channel)",
            file=sys.stderr,
        )
    start = time.perf_counter()
    results = simulate_oblique_impacts(
        scene.pair,
        v.tolist(),  # (floats of the same values)
        angle.tolist(),
        spin=ob.spin,
        twist=ob.twist,
        tangential=ob.tangential,
        rolling=ob.rolling,
        twisting=ob.twisting,
        damping=scene.damping,
        separation=scene.separation,
        solver=scene.solver,
        rtol=scene.rtol,
        atol=scene.atol,
        max_steps=scene.max_steps,
        throw=False,
    )
    seconds = time.perf_counter() - start
    return ObliqueRun(scene, jkr.jkr_constants(scene.pair), v, angle, results, seconds)


def run_oblique(scene: Scene, folder: OutputFolder | None, progress: bool) -> ObliqueRun:
    """Compute the oblique scene; write its files into ``folder`` (whole, then swapped in) if
    given. The caller discards the folder (dynamics.app.runner.run_scene)."""
    run = compute(scene, progress)
    if folder is not None:
        try:
            _write(run, folder)
        except OSError as exc:  # a full disk: nothing published, the folder as it was
            raise Stopped(folder.write_failed(exc)) from None
        folder.commit()
    return run


def _write(run: ObliqueRun, folder: OutputFolder) -> None:
    scene, staging = run.scene, folder.staging
    if staging is None:
        raise RuntimeError("the output folder was committed or discarded already")
    csv = [TABLE] if sweep.writes_csv(scene) else []
    metadata = table_metadata(scene) | {
        "conventions": "SI units, angles in degrees, spins in rad/s; gamma is the surface energy "
        "(work of adhesion w = 2 gamma); row i is impact i: speed i // N of the scene's [impact] "
        "speeds with its angle (or tangential speed) i % N of N; signs and frame as "
        "docs/oblique.md",
        "oblique": oblique_json(run.oblique),
    }
    writer = columns.Tables(staging, [TABLE], metadata, csv)
    names = ["results.json", *writer.files]
    names += ["verification.txt"] if scene.wants("verification") else []
    curves = oblique_figures.Curves.of(
        run.table(), scene.velocities, run.oblique.tangential_speeds is not None, _radii(scene)
    )
    style = Style(scene.formats, scene.dpi)
    draws = scene.wants("figures") and curves.drawable
    names += oblique_figures.files(style) if draws else []
    run.files = [str(folder.path / n) for n in names]
    (staging / "results.json").write_text(json.dumps(run.as_json(), indent=1))
    if scene.wants("verification"):
        (staging / "verification.txt").write_text(run.text() + "\n")
    try:
        writer.append(TABLE, columns.table(run.table()))
    finally:
        writer.close()
    if draws:
        oblique_figures.draw(curves, Path(staging), style)


def _radii(scene: Scene) -> tuple[float, float | None]:
    """R1 and R2 [m] (None: body 2 is a wall; body 1 is a sphere in every oblique scene)."""
    one, two = scene.pair.body1, scene.pair.body2
    assert isinstance(one, Sphere)  # (dynamics.app.scene refuses a wall as body 1 there)
    return one.radius, two.radius if isinstance(two, Sphere) else None
