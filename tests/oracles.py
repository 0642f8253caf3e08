"""Scalar scipy versions of the vectorised closed forms in dynamics.physics.jkr, kept as test
oracles: Brent's method for the maximum compression and adaptive Gauss–Kronrod (QUADPACK's algebraic
weight) for the contact time."""

from __future__ import annotations

import numpy as np
from scipy import integrate, optimize

from dynamics.physics import branch, jkr
from dynamics.physics.bodies import Pair
from dynamics.physics.scaling import impact_scales


def max_compression_s(kappa: float, v0: float) -> float:
    s_c = branch.point("contact", kappa)
    level = branch.potential(s_c, kappa) + 0.5 * v0 * v0
    hi = max(2.0 * s_c, 1.0)
    while branch.potential(hi, kappa) < level:
        hi *= 2.0
    return optimize.brentq(
        lambda s: branch.potential(s, kappa) - level, s_c, hi, xtol=1e-300, rtol=1e-15
    )


def contact_time(pair: Pair, v: float, separation: str = "alpha_s") -> float:
    if v <= jkr.sticking_velocity(pair, separation):
        return float("inf")
    sc = impact_scales(pair.R_eff, pair.E_eff, pair.m_eff, pair.gamma, v)
    k, v0 = float(sc.kappa), float(v / sc.V)
    s_max = max_compression_s(k, v0)

    # dα̃/ds / sqrt(2 (Ũ(s_max) − Ũ(s))), times sqrt(s_max − s) for the 'alg' weight
    def integrand(s: float) -> float:
        return branch.approach_slope(s, k) / np.sqrt(
            2.0 * jkr._potential_drop_over_gap(s, s_max, k)
        )

    def leg(lo: float) -> float:
        return integrate.quad(
            integrand,
            lo,
            s_max,
            weight="alg",
            wvar=(0.0, -0.5),
            epsabs=0.0,
            epsrel=1e-13,
            limit=200,
        )[0]

    return float((leg(branch.point("contact", k)) + leg(branch.point(separation, k))) * sc.T)
