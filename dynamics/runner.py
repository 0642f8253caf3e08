"""Run a scene: compute what it requests, and only that, then write the outputs atomically.

What each request costs (docs/scenes.md):

* ``outcomes``: closed form only (8.122 and the energy balance), no time integration;
* ``verification``: one compiled batch integration of every impact, no trajectory storage, and
  the contact time by quadrature, for the whole sweep at once;
* ``trajectories``: the batch integrated with dense output, saved to ``trajectories.npz``;
* ``figures``: the batch integration (for the e_n points) and dense output for at most three
  representative impacts: in the batch itself for a sweep of at most DENSE_FIGURE_SWEEP impacts
  (one program instead of two), else in a batch of their own.

JAX is imported only for a request that integrates: an ``outcomes`` scene needs numpy alone.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import figures, jkr, regime, report
from .results import ImpactResult
from .scene import Scene

#: Sweeps of at most this many impacts take the figures' dense output from the batch (see
#: run_scene): the widest program with dense output (dynamics.executor.DENSE_WIDTHS).
DENSE_FIGURE_SWEEP = 16


@dataclass
class SceneRun:
    scene: Scene
    constants: jkr.JKRConstants
    outcomes: dict
    result: ImpactResult | None = None
    representatives: list[ImpactResult] = field(default_factory=list)
    contact_time_quadrature: np.ndarray | None = None
    files: list[str] = field(default_factory=list)

    @property
    def v_stick(self) -> float:
        return self.constants.sticking_velocity(self.scene.separation)

    def text(self) -> str:
        s = self.scene
        parts = [f"jkr-impact: {s.name} ({s.source}), separation rule {s.separation!r}", report.constants_table(s.pair, self.constants, s.separation)]
        warning = report.regime_warning(s.pair)
        if warning:
            parts.append(warning)
        if self.result is not None and s.wants("verification"):
            parts += ["", "Verification: time integration against the closed form (8.119, 8.122) and quadrature",
                      report.verification_table(self.result, self.v_stick, self.contact_time_quadrature),
                      report.summary_line(self.result)]
        elif s.wants("outcomes"):
            parts += ["", "Outcomes (closed form)", report.outcomes_table(self.outcomes, self.v_stick)]
        if self.files:
            parts += ["", "Wrote: " + ", ".join(self.files)]
        return "\n".join(parts)

    def as_json(self) -> dict:
        s = self.scene
        out = {
            "scene": {"name": s.name, "source": s.source, "separation": s.separation, "gamma": s.pair.gamma,
                      "work_of_adhesion": s.pair.work_of_adhesion, "R_eff": s.pair.R_eff, "E_eff": s.pair.E_eff,
                      "m_eff": s.pair.m_eff, "solver": s.solver, "rtol": s.rtol, "atol": s.atol, "requests": list(s.requests)},
            "constants": self.constants.as_dict() | {
                "zeta": regime.transition_parameter(s.pair), "tabor_mu": regime.tabor_parameter(s.pair),
                "regime": regime.regime(s.pair), "s0": s.pair.s0, "Fc_dmt": regime.dmt_pull_off_force(s.pair)},
            "outcomes": {k: np.asarray(v).tolist() for k, v in self.outcomes.items()},
        }
        if self.result is not None:
            out["simulation"] = self.result.as_dict() | {"timing": self.result.timing}
            if self.contact_time_quadrature is not None:
                out["simulation"]["contact_time_quadrature"] = self.contact_time_quadrature.tolist()
        out["files"] = self.files
        return _finite_or_none(out)


def run_scene(scene: Scene, out_dir: str | Path | None = None, *, progress: bool = True) -> SceneRun:
    """Compute the scene's requests; write results (and figures) to ``out_dir`` if given."""
    pair, rule, v = scene.pair, scene.separation, scene.velocities
    run = SceneRun(scene, jkr.jkr_constants(pair), jkr.impact_outcomes(pair, v, rule))
    options = dict(gap=scene.gap, separation=rule, rtol=scene.rtol, atol=scene.atol, solver=scene.solver, max_steps=scene.max_steps)
    # Figures need dense output for three impacts. A short sweep gets it for all its impacts in the
    # batch itself: the same steps and numbers, and one compiled program instead of two. But dense
    # output holds the solver's data of every step up to max_steps, ~4 MB an impact, so longer
    # sweeps run their three apart.
    dense = scene.wants("trajectories") or (scene.wants("figures") and v.size <= DENSE_FIGURE_SWEEP)
    if any(scene.wants(r) for r in ("verification", "trajectories", "figures")):
        from .impact import simulate_impacts

        run.result = simulate_impacts(pair, v, trajectory=dense, progress=progress, **options)
    if scene.wants("verification"):
        run.contact_time_quadrature = jkr.contact_time(pair, v, rule)
    if scene.wants("figures"):
        picks = representative_impacts(run.result, run.v_stick)
        if run.result.trajectory is not None:
            run.representatives = [run.result[i] for i in picks]
        else:
            traced = simulate_impacts(pair, v[picks], trajectory=True, progress=progress, **options)
            run.representatives = [traced[i] for i in range(len(traced))]
    if out_dir is not None:
        _write_outputs(run, Path(out_dir))
    return run


def representative_impacts(result: ImpactResult, v_stick: float) -> list[int]:
    """At most three impacts to draw: the fastest that sticks, the one nearest v = 2·v_s among the
    rebounds, and the fastest."""
    v, stuck = np.asarray(result.v_impact), np.asarray(result.stuck)
    picks = []
    if stuck.any():
        picks.append(int(np.flatnonzero(stuck)[np.argmax(v[stuck])]))
    if (~stuck).any():
        rebounds = np.flatnonzero(~stuck)
        picks.append(int(rebounds[np.argmin(np.abs(np.log(v[rebounds] / (2.0 * v_stick))))]))
    picks.append(int(np.argmax(v)))
    return list(dict.fromkeys(picks))


def _write_outputs(run: SceneRun, out: Path) -> None:
    """Write every file into a fresh sibling folder first, then move them in: a failure part-way
    leaves the output folder as it was."""
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    try:
        names = _write_files(run, staging)
        out.mkdir(exist_ok=True)
        for name in names:
            os.replace(staging / name, out / name)
        run.files = [str(out / n) for n in names]
        (out / "results.json").write_text(json.dumps(run.as_json(), indent=1))  # now lists the files too
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _write_files(run: SceneRun, folder: Path) -> list[str]:
    scene, names = run.scene, ["results.json"]
    (folder / "results.json").write_text(json.dumps(run.as_json(), indent=1))
    if scene.wants("verification"):
        (folder / "verification.txt").write_text(run.text() + "\n")
        names.append("verification.txt")
    if scene.wants("trajectories"):
        arrays = {f"impact{i}_{k}": getattr(t, k) for i, t in enumerate(run.result.trajectory)
                  for k in ("t", "alpha", "alpha_dot", "Fn", "a", "kinetic", "potential", "dissipated")}
        np.savez_compressed(folder / "trajectories.npz", v_impact=run.result.v_impact, **arrays)
        names.append("trajectories.npz")
    if scene.wants("figures"):
        drawn = [
            ("force_approach.png", lambda p: figures.force_approach(scene.pair, run.representatives, scene.separation, p)),
            ("restitution.png", lambda p: figures.restitution(scene.pair, run.result, scene.separation, p)),
            ("time_history.png", lambda p: figures.time_history(scene.pair, run.representatives, scene.separation, p)),
            ("energy.png", lambda p: figures.energy_budget(_first_rebound(run.representatives), p)),
        ]
        for name, draw in drawn:
            draw(folder / name)
            names.append(name)
    return names


def _first_rebound(impacts: list[ImpactResult]) -> ImpactResult:
    return next((r for r in impacts if not r.stuck), impacts[0])


def _finite_or_none(x):
    """JSON has no inf or NaN: non-finite floats become null (documented in docs/scenes.md)."""
    if isinstance(x, dict):
        return {k: _finite_or_none(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite_or_none(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.generic):
        return x.item()
    return x
