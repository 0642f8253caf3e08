"""Invariants, checked on pairs drawn by hypothesis across the documented parameter range."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dynamics.physics import jkr
from dynamics.physics.bodies import Material, Pair, Sphere, Wall
from dynamics.simulation.impact import simulate_impacts

# drawn pairs may lie in the DMT regime; the invariants hold there too, so the warning is noise here
pytestmark = pytest.mark.filterwarnings("ignore::dynamics.physics.regime.DMTRegimeWarning")

log_uniform = lambda lo, hi: st.floats(np.log10(lo), np.log10(hi)).map(lambda x: 10.0**x)

materials = st.builds(
    Material, E=log_uniform(1e6, 1e12), nu=st.floats(-0.9, 0.5), rho=log_uniform(10.0, 2e4)
)
spheres = st.builds(Sphere, radius=log_uniform(1e-8, 1e-2), material=materials)
bodies = st.one_of(spheres, spheres, st.builds(Wall, material=materials))


@st.composite
def pairs(draw):
    first, second = draw(spheres), draw(bodies)
    if draw(st.booleans()):
        first, second = second, first
    return Pair(first, second, gamma=draw(log_uniform(1e-3, 10.0)))


@pytest.mark.slow
@given(
    pairs(),
    st.lists(log_uniform(1e-2, 1e3), min_size=4, max_size=4),
    st.sampled_from(jkr.SEPARATION_RULES),
)
def test_energy_is_conserved_along_the_contact_branch(pair, ratios, rule):
    v = np.array(ratios) * jkr.sticking_velocity(pair, rule)
    r = simulate_impacts(pair, v, separation=rule)
    scale = r.kinetic_energy + r.Ws
    assert np.all(np.abs(r.energy_drift) <= 1e-10 * scale)


@pytest.mark.slow
@given(pairs(), log_uniform(0.1, 1e3), st.sampled_from(jkr.SEPARATION_RULES))
def test_swapping_the_bodies_changes_nothing(pair, ratio, rule):
    v = ratio * jkr.sticking_velocity(pair, rule)
    r = simulate_impacts([pair, pair.swapped()], v, separation=rule)
    for name, values in r.as_dict().items():
        if name not in ("separation", "damping", "eta_n"):  # the call's, not the impacts'
            assert values[0] == values[1], name


@pytest.mark.slow
@given(
    pairs(),
    log_uniform(1.0001, 10.0),
    st.lists(log_uniform(1.01, 10.0), min_size=3, max_size=3),
    st.sampled_from(jkr.SEPARATION_RULES),
)
def test_restitution_grows_with_impact_speed(pair, first, factors, rule):
    v = first * np.cumprod([1.0] + factors) * jkr.sticking_velocity(pair, rule)
    r = simulate_impacts(pair, v, separation=rule)
    assert not np.any(r.stuck)
    assert np.all(np.diff(r.e_n) > 0)
