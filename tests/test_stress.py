"""Numerical stress tests over extreme parameters (the corners and hypothesis draws): no NaN or
infinity where none is meant, no solver failure, results within the documented error."""

import itertools
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dynamics.physics import jkr
from dynamics.physics.bodies import Material, Pair, Sphere, Wall
from dynamics.physics.regime import DMTRegimeWarning
from dynamics.simulation.impact import simulate_impacts

log_uniform = lambda lo, hi: st.floats(np.log10(lo), np.log10(hi)).map(lambda x: 10.0**x)


def make_pair(R, E, gamma, rho, geometry):
    m = Material(E=E, nu=0.3, rho=rho)
    other = Material(E=2.0 * E, nu=0.1, rho=0.5 * rho)
    body2 = {"equal": Sphere(R, m), "unequal": Sphere(7.0 * R, other), "wall": Wall(other)}[
        geometry
    ]
    return Pair(Sphere(R, m), body2, gamma)


def check(pairs, ratios, rule):
    """Integrate and hold every impact to the documented error; returns the result."""
    v = np.array(
        [
            r * max(jkr.sticking_velocity(p, rule), 0.0) if p.gamma > 0 else r
            for p, r in zip(pairs, ratios)
        ]
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DMTRegimeWarning)
        res = simulate_impacts(pairs, v, separation=rule)
    numbers = {
        k: np.asarray(x, dtype=float)
        for k, x in res.as_dict().items()
        if k not in ("separation", "regime", "damping", "status")
    }
    for name, x in numbers.items():
        assert not np.any(np.isnan(x)), name
        if name not in ("contact_time", "t_separation"):
            assert np.all(np.isfinite(x)), name
    hertz = np.array([p.gamma == 0 for p in pairs])
    ratios = np.asarray(ratios)
    rebound = hertz | (ratios >= 1.001)
    assert not np.any(res.stuck[rebound]) and np.all(res.stuck[~hertz & (ratios <= 0.999)])
    assert np.max(np.abs(res.de_n[rebound]), initial=0.0) <= 1e-9
    assert np.max(np.abs(res.dW[rebound] / res.kinetic_energy[rebound]), initial=0.0) <= 1e-9
    assert np.all(np.abs(res.energy_drift) <= 1e-9 * (res.kinetic_energy + res.Ws))
    assert np.all(np.abs(res.e_n[hertz] - 1.0) <= 1e-12)
    return res


@pytest.mark.slow
@pytest.mark.parametrize("rule", jkr.SEPARATION_RULES)
def test_the_corners_of_the_parameter_space(rule):
    """R 1 nm..1 m, E 0.1 MPa..1 TPa, gamma 0 and 1e-6..100 J/m², rho 10..2e4, v/v_s 1e-3..1e6."""
    pairs, ratios = [], []
    for R, E, gamma, rho, geometry, ratio in itertools.product(
        (1e-9, 1.0),
        (1e5, 1e12),
        (1e-6, 100.0),
        (10.0, 2e4),
        ("equal", "unequal", "wall"),
        (1e-3, 1.001, 1e6),
    ):
        pairs.append(make_pair(R, E, gamma, rho, geometry))
        ratios.append(ratio)
    for R, E, geometry in itertools.product(
        (1e-9, 1.0), (1e5, 1e12), ("equal", "wall")
    ):  # Hertz: v in m/s
        pairs += [make_pair(R, E, 0.0, 2500.0, geometry)] * 2
        ratios += [1e-3, 10.0]
    check(pairs, ratios, rule)


@pytest.mark.slow
@given(
    R=log_uniform(1e-9, 1.0),
    E=log_uniform(1e5, 1e12),
    gamma=st.one_of(st.just(0.0), log_uniform(1e-6, 100.0)),
    rho=log_uniform(10.0, 2e4),
    geometry=st.sampled_from(["equal", "unequal", "wall"]),
    ratios=st.lists(log_uniform(1e-3, 1e6), min_size=4, max_size=4),
    rule=st.sampled_from(jkr.SEPARATION_RULES),
)
def test_random_pairs_across_the_range(R, E, gamma, rho, geometry, ratios, rule):
    pair = make_pair(R, E, gamma, rho, geometry)
    ratios = [r for r in ratios if not 0.999 < r < 1.001] or [2.0]
    check([pair] * len(ratios), ratios, rule)


@given(R=log_uniform(1e-9, 1.0), E=log_uniform(1e5, 1e12), v=log_uniform(1e-6, 1e2))
def test_hertz_gives_full_restitution_and_the_hertz_contact_time(R, E, v):
    pair = make_pair(R, E, 0.0, 2500.0, "wall")
    r = simulate_impacts(pair, [v])
    assert abs(r.e_n[0] - 1.0) <= 1e-12
    assert r.contact_time[0] == pytest.approx(jkr.hertz_contact_time(pair, v), rel=1e-9)


@pytest.mark.slow
def test_a_stuck_pair_keeps_its_energy_over_ten_thousand_periods():
    from dynamics.simulation.impact import bound_oscillation

    pair = make_pair(5e-6, 7.2e10, 0.03, 2200.0, "equal")
    b = bound_oscillation(pair, 0.5 * jkr.sticking_velocity(pair), periods=10_000)
    assert abs(b.energy_drift) <= 1e-8 * b.kinetic_energy  # measured 5e-10: ~5e-14 per period
    assert b.periods == pytest.approx(
        10_000, rel=1e-10
    )  # integrated time against the quadrature period


def test_float64_whatever_the_process_x64_setting():
    """float32 inputs are converted to float64 on entry, and the programs run in float64 whether
    the process has jax_enable_x64 on or off (a scoped context), leaving the setting as it was."""
    import jax

    pair = make_pair(5e-6, 7.2e10, 0.03, 2200.0, "equal")
    v32 = np.array([0.05, 0.1], dtype=np.float32)
    upgraded = simulate_impacts(pair, v32)
    exact = simulate_impacts(pair, v32.astype(np.float64))
    assert upgraded.e_n.dtype == np.float64 and np.array_equal(upgraded.e_n, exact.e_n)
    for flag in (True, False):
        before = jax.config.read("jax_enable_x64")
        jax.config.update("jax_enable_x64", flag)
        try:
            again = simulate_impacts(pair, v32.astype(np.float64))
            assert jax.config.read("jax_enable_x64") is flag
            assert jax.numpy.ones(3).dtype == (np.float64 if flag else np.float32)
        finally:
            jax.config.update("jax_enable_x64", before)
        assert np.array_equal(again.e_n, exact.e_n)
