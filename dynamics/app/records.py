"""What a run's results.json holds beside the impacts, for scene runs and streamed sweeps alike:
the scene and the pair's constants, in JSON's own values; and what its tables' metadata says."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..physics import jkr, regime
from .scene import Scene


def scene_json(s: Scene, constants: jkr.JKRConstants) -> dict:
    """The scene and the pair's constants, as results.json opens."""
    p = s.pair
    return {
        "scene": {
            "name": s.name,
            "source": s.source,
            "separation": s.separation,
            "gamma": p.gamma,
            "damping": s.damping.model,
            "eta_n": s.damping.eta_n,
            "work_of_adhesion": p.work_of_adhesion,
            "R_eff": p.R_eff,
            "E_eff": p.E_eff,
            "m_eff": p.m_eff,
            "solver": s.solver,
            "rtol": s.rtol,
            "atol": s.atol,
            "requests": list(s.requests),
        },
        "constants": constants.as_dict()
        | {
            "zeta": regime.transition_parameter(p),
            "tabor_mu": regime.tabor_parameter(p),
            "regime": regime.regime(p),
            "s0": p.s0,
            "Fc_dmt": regime.dmt_pull_off_force(p),
        },
    }


def table_metadata(s: Scene) -> dict:
    """The file-level metadata of a run's Parquet tables, beside every column's unit
    (dynamics.app.columns.Stream): the scene, its rule and the conventions."""
    return dict(
        scene=s.name,
        separation=s.separation,
        conventions="SI units; gamma is the surface energy (work of adhesion w = 2 gamma); "
        "row i of outcomes and simulation is impact i, the impact column of trajectories "
        "(a row a sample) names its row there",
    )


def finite_or_none(x: Any) -> Any:
    """JSON has no inf or NaN: non-finite floats become null (documented in docs/scenes.md)."""
    if isinstance(x, dict):
        return {k: finite_or_none(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):  # (finite floats, the common case, without a call each)
        return [v if type(v) is float and math.isfinite(v) else finite_or_none(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.generic):
        return x.item()
    return x
