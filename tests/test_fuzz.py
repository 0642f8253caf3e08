"""Every public constructor and function, over the full float range (NaN, ±inf, subnormals and the
extremes included) and wrong types: each call returns finite numbers or raises InputError, never
another exception and never NaN or inf."""

import math
import warnings
from collections.abc import Mapping

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import dynamics
from dynamics import InputError, Material, Pair, Sphere, Wall
from dynamics.physics import jkr

ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True)
WRONG = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=3),
    st.complex_numbers(max_magnitude=10),
    st.just([1.0]),
)
VALUE = st.one_of(
    ANY_FLOAT, ANY_FLOAT, st.integers(-10, 10), st.integers(), st.just(10**400), WRONG
)
POSITIVE = st.floats(
    min_value=1e-320, max_value=1e308
)  # every positive magnitude, subnormals included
SILICA = Material(E=7.2e10, nu=0.17, rho=2200.0)
PAIR = Pair(Sphere(5e-6, SILICA), Sphere(5e-6, SILICA), gamma=0.03)


def finite(x) -> bool:
    if isinstance(x, Mapping):
        return all(finite(v) for k, v in x.items() if k != "contact_time")
    values = np.asarray(x, dtype=float).ravel()
    return bool(np.all(np.isfinite(values)))


def refused_or_finite(call, *, allow_inf: tuple[str, ...] = ()):
    """The call's result (or None if it raised InputError); anything else fails the test."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dynamics.physics.regime.DMTRegimeWarning)
        try:
            return call()
        except InputError:
            return None


@given(E=VALUE, nu=VALUE, rho=VALUE, radius=VALUE, gamma=VALUE, s0=VALUE, wall=st.booleans())
def test_bodies_and_pairs_are_built_or_refused(E, nu, rho, radius, gamma, s0, wall):
    def build():
        m = Material(E=E, nu=nu, rho=rho)
        return Pair(Sphere(radius, m), Wall(m) if wall else Sphere(radius, m), gamma=gamma, s0=s0)

    pair = refused_or_finite(build)
    if pair is not None:
        assert all(math.isfinite(x) and x > 0 for x in (pair.R_eff, pair.E_eff, pair.m_eff))
        c = jkr.jkr_constants(pair)
        assert finite(list(c.as_dict().values()))
        assert finite(dynamics.physics.regime.transition_parameter(pair))


@given(radius=POSITIVE, E=POSITIVE, rho=POSITIVE, gamma=st.one_of(st.just(0.0), POSITIVE))
def test_extreme_pairs_are_built_with_finite_constants_or_refused(radius, E, rho, gamma):
    def build():
        m = Material(E=E, nu=0.25, rho=rho)
        return Pair(Sphere(radius, m), Sphere(radius, m), gamma=gamma)

    pair = refused_or_finite(build)
    if pair is not None:
        assert finite(list(jkr.jkr_constants(pair).as_dict().values()))


@given(v=VALUE)
def test_closed_form_functions_return_finite_numbers_or_refuse(v):
    for function in (jkr.restitution, jkr.impact_outcomes, jkr.contact_time):
        out = refused_or_finite(lambda: function(PAIR, v))
        if (
            function is jkr.contact_time and out is not None
        ):  # inf by definition for a pair that sticks
            out = np.where(np.asarray(v, dtype=float) <= jkr.sticking_velocity(PAIR), 0.0, out)
        if out is not None:
            assert finite(out), (function.__name__, v, out)
            if function is jkr.restitution:
                assert np.all((np.asarray(out) >= 0) & (np.asarray(out) <= 1))


@given(v=st.one_of(POSITIVE, VALUE))
def test_simulate_impact_returns_finite_numbers_or_refuses(v):
    r = refused_or_finite(lambda: dynamics.simulate_impact(PAIR, v))
    if r is not None:
        fields = {
            k: val
            for k, val in r.as_dict().items()
            if isinstance(val, float) and k not in ("contact_time", "t_separation")
        }  # inf by definition when stuck
        assert all(math.isfinite(x) for x in fields.values()), fields
        assert 0.0 <= r.e_n <= 1.0 + 1e-9


@pytest.mark.parametrize(
    "call",
    [
        lambda: jkr.jkr_constants(None),
        lambda: jkr.restitution(None, 1.0),
        lambda: dynamics.simulate_impact(None, 1.0),
        lambda: dynamics.simulate_impacts([], 1.0),
        lambda: jkr.impact_outcomes(PAIR, [[1.0, 2.0]]),
    ],
)
def test_wrong_objects_are_refused_with_input_error(call):
    with pytest.raises(InputError):
        call()


@pytest.mark.slow
@given(
    radius=POSITIVE,
    E=POSITIVE,
    rho=POSITIVE,
    gamma=st.one_of(st.just(0.0), POSITIVE),
    v=POSITIVE,
    rule=st.sampled_from(jkr.SEPARATION_RULES),
)
def test_extreme_pairs_simulate_to_finite_numbers_or_refuse(radius, E, rho, gamma, v, rule):
    def simulate():
        m = Material(E=E, nu=0.25, rho=rho)
        return dynamics.simulate_impact(
            Pair(Sphere(radius, m), Wall(m), gamma=gamma), v, separation=rule
        )

    r = refused_or_finite(simulate)
    if r is not None:
        fields = {
            k: val
            for k, val in r.as_dict().items()
            if isinstance(val, float) and k not in ("contact_time", "t_separation")
        }
        assert all(math.isfinite(x) for x in fields.values()), fields


CURVES = [
    ("force", lambda x: jkr.force(PAIR, x)),
    ("approach", lambda x: jkr.approach(PAIR, x)),
    ("hertz_force", lambda x: jkr.hertz_force(PAIR, x)),
    ("hertz_equivalent_force", lambda x: jkr.hertz_equivalent_force(PAIR, x)),
    ("contact_radius", lambda x: jkr.contact_radius(PAIR, x)),
    ("contact_radius_from_force", lambda x: jkr.contact_radius_from_force(PAIR, x)),
    ("potential_energy", lambda x: jkr.potential_energy(PAIR, x)),
    ("pressure", lambda x: jkr.pressure(PAIR, x, 0.5 * x if isinstance(x, float) else 0.0)),
    ("surface_displacement", lambda x: jkr.surface_displacement(PAIR, x, 0.0, 1)),
    (
        "simulate_impacts",
        lambda x: (
            dynamics.simulate_impacts(PAIR, [x, 0.1], solver="Tsit5", rtol=1e-8, atol=1e-8).e_n
        ),
    ),
]


@pytest.mark.slow
@given(x=VALUE)
def test_the_other_public_functions_return_finite_numbers_or_refuse(x):
    for name, call in CURVES:
        out = refused_or_finite(lambda: call(x))
        if out is not None:
            assert finite(out), (name, x, out)
    for call in (jkr.sticking_velocity, jkr.work_of_separation):
        out = refused_or_finite(lambda: call(PAIR, x))
        assert out is None  # only a rule name is valid here
