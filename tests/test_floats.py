"""dynamics.physics.floats: numpy's functions for one impact's floats, the same numbers as numpy's.

A single impact is checked and set beside the closed form by the code that does it for a batch,
with ``xp=floats`` instead of ``xp=numpy``; these tests hold the two namespaces to the same bits."""

import math
from dataclasses import fields

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from dynamics.physics import floats, jkr
from dynamics.simulation.impact import closed_form_beside, simulate_impact, simulate_impacts

any_float = st.floats(allow_nan=True, allow_infinity=True)
speeds = st.floats(0.0, 1e300)


def _same(a, b) -> bool:
    """Equal bit for bit (any NaN equals any NaN; 0.0 and -0.0 differ)."""
    a, b = np.float64(a), np.float64(b)
    return bool(np.isnan(a) and np.isnan(b)) or a.tobytes() == b.tobytes()


@given(any_float, any_float)
def test_maximum_and_minimum_are_numpys_nan_included(x, y):
    assert _same(floats.maximum(x, y), np.maximum(x, y))
    assert _same(floats.minimum(x, y), np.minimum(x, y))


@given(any_float, any_float, st.booleans())
def test_sqrt_abs_and_where_are_numpys(x, y, condition):
    with np.errstate(invalid="ignore"):
        assert _same(floats.sqrt(x), np.sqrt(x))  # NaN below 0, where math.sqrt raises
    assert _same(floats.abs(x), np.abs(x))
    assert _same(floats.where(condition, x, y), np.where(condition, x, y))
    assert floats.logical_not(x <= y) == bool(np.logical_not(x <= y))
    assert floats.any(x <= y) == bool(np.any(x <= y))


@given(speeds, speeds, st.floats(0.0, 1.0), st.booleans(), st.floats(0.0, 1e300), speeds)
def test_the_closed_form_beside_one_impact_is_the_batchs_bit_for_bit(
    v, v_stick, e_n, stuck, energy_loss, Ws
):
    integrated = dict(e_n=e_n, stuck=float(stuck), energy_loss=energy_loss)
    one = closed_form_beside(v, integrated, Ws, v_stick, xp=floats)
    batch = closed_form_beside(
        np.array([v]),
        {key: np.array([value]) for key, value in integrated.items()},
        np.array([Ws]),
        np.array([v_stick]),
    )
    assert one.keys() == batch.keys()
    for key in one:
        assert type(one[key]) is float, key
        assert _same(one[key], batch[key][0]), key
    assert _same(jkr.restitution_at(v, v_stick, floats), jkr.restitution_at(v, v_stick))


def test_a_single_result_has_python_numbers_and_the_batchs_closed_form(silica_pair):
    v = jkr.sticking_velocity(silica_pair) * 1.7
    single, batch = simulate_impact(silica_pair, v), simulate_impacts(silica_pair, [v])
    kinds = {
        "stuck": bool,
        "steps": int,
        "regime": str,
        "separation": str,
        "damping": str,
        "status": str,
    }
    for f in fields(single):
        if f.name not in ("trajectory", "timing"):
            assert type(getattr(single, f.name)) is kinds.get(f.name, float), f.name
    for name in ("Ws", "v_stick", "zeta", "e_n_closed"):  # the pair's numbers, not the solve's
        assert _same(getattr(single, name), getattr(batch, name)[0]), name
    assert math.isfinite(single.de_n) and abs(single.de_n) <= 1e-9
