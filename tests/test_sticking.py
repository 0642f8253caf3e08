"""The errors of the damped sticking-velocity search (dynamics.simulation.sticking): a pair that
sticks at every speed the search can integrate has no sticking velocity (the documented InputError,
also where an overdamped contact runs out of steps), and each error advises what can help at the
settings it ran with."""

from types import SimpleNamespace

import numpy as np
import pytest

import dynamics
from dynamics.physics import jkr
from dynamics.physics.damping import Damping, eta_for_beta
from dynamics.physics.results import IntegrationError
from dynamics.physics.validation import InputError
from dynamics.simulation import sticking


def overdamped(pair, beta: float) -> Damping:
    """Velocity damping of dimensionless coefficient ``beta`` at the pair's elastic v_s (past
    critical from beta ~ 1)."""
    v = jkr.sticking_velocity(pair)
    return Damping("velocity", eta_for_beta("velocity", beta, *_scales(pair), v))


def _scales(pair):
    return pair.R_eff, pair.E_eff, pair.m_eff, pair.gamma


@pytest.mark.slow  # traces a damped program (none ships: dynamics.engine.shipped)
def test_a_pair_that_sticks_until_its_contact_runs_out_of_steps_has_no_sticking_velocity(
    silica_pair,
):
    """beta = 30: every doubling of v_s sticks, until one whose overdamped creep needs more than
    the default 4096 steps; that is no sticking velocity, not an integration failure."""
    with pytest.raises(InputError, match="no sticking velocity found") as refused:
        dynamics.sticking_velocity(silica_pair, damping=overdamped(silica_pair, 30.0))
    message = str(refused.value)
    assert "it sticks at every speed tried up to" in message
    assert "reached max_steps = 4096" in message and "raise max_steps" in message
    assert "tighten" not in message and "loosen" not in message  # rtol/atol cannot help


@pytest.mark.slow  # traces a damped program (none ships: dynamics.engine.shipped)
def test_a_contact_overdamped_below_the_elastic_v_s_advises_max_steps_not_tolerances(silica_pair):
    with pytest.raises(InputError, match="no sticking velocity found") as refused:
        dynamics.sticking_velocity(silica_pair, damping=overdamped(silica_pair, 300.0))
    message = str(refused.value)
    assert "sticks at every speed tried" not in message  # the first speed tried ran out of steps
    assert "reached max_steps = 4096" in message and "whatever rtol/atol" in message


@pytest.mark.parametrize(
    "tolerances, advice",
    [
        ({}, "rtol = 1e-12, atol = 1e-12 the integration's energy error is far below"),
        ({"rtol": 1e-6}, "not accurate enough at rtol = 1e-06, atol = 1e-12; tighten them"),
        ({"atol": 1e-5, "rtol": 1e-10}, "not accurate enough at rtol = 1e-10, atol = 1e-05"),
    ],
)
def test_a_rebound_below_the_elastic_v_s_says_whether_tighter_tolerances_help(
    silica_pair, monkeypatch, tolerances, advice
):
    """An integration that rebounds just below the elastic v_s (impossible with damping) is an
    IntegrationError; it advises tightening rtol/atol only where they are loose enough for that to
    matter. (The integration is replaced by one that always rebounds: no pair does at 1e-12.)"""
    speeds = []

    def rebounds(pair, v, **options):
        speeds.append(v[0])
        return SimpleNamespace(status=np.array(["ok"]), stuck=np.array([False]))

    monkeypatch.setattr(sticking, "simulate_impacts", rebounds)
    with pytest.raises(IntegrationError, match="below the elastic sticking velocity") as failed:
        sticking.damped_sticking_velocity(silica_pair, Damping("velocity", 1e-9), **tolerances)
    message = str(failed.value)
    assert advice in message
    assert ("tighten" in message) == bool(tolerances)
    assert speeds == [jkr.sticking_velocity(silica_pair) * (1.0 - sticking.BELOW)]
