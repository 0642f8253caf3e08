"""Every impact is checked against its energy budget (issue 26, item 3, the Python side): a result
whose budget does not close to what its tolerances admit, whose e_n passes 1 or (undamped) the
closed form beyond that, or that separates below v_s, is an ``energy_not_conserved`` failure, not
a result."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dynamics.numerics.settings import Settings
from dynamics.physics import floats, jkr
from dynamics.physics.results import IntegrationError
from dynamics.simulation import impact

#: One impact's fields in the energy scale's units (scales of 1): KE = 1.
KINETIC = 1.0


def _impact(**given) -> tuple[dict, dict]:
    """A made-up impact (no program run): a rebound at e_n = 0.6 of a pair with Ws = 0.64 KE, its
    budget closed to 1e-14, in units where every scale is 1."""
    values = dict(
        kinetic_energy=KINETIC,
        Ws=0.64,
        e_n=0.6,
        e_n_closed=0.6,
        stuck=0.0,
        a_max=1.0,
        force_max=1.0,
        steps=100,
        energy_drift=1e-14,
        energy_residual=-1e-14,
    )
    values.update(given)
    return values, dict(A=1.0, kappa=1.0, F0=1.0, V=1.0, energy=1.0)


TIGHT = Settings(rtol=1e-10, atol=1e-10)


def _budget(settings=TIGHT, damped=False, **given):
    values, scales = _impact(**given)
    return impact.energy_budget(values, 1.0, scales, settings, damped, floats)


def test_the_admitted_error_is_the_tolerance_over_every_step():
    """The limit is ENERGY_MARGIN × (steps + EVENT_STEPS) × √3 × Σ|∂I/∂y|(atol + rtol|y|) from the
    branch's bounds (at s_max = 1, kappa = 1: |∂I/∂s| ≤ max(3, F̃(s_max) = 1)·α̃′(1) = 3·2 = 6;
    ṽ_peak² = 1 + 2[Ũ(2^⅓) − Ũ(3^⅓)]), plus the rounding of the terms; it scales with the
    tolerance and the steps, and ENERGY_ERROR_LIMIT caps it."""
    tol = 1e-10

    def potential(s):  # Ũ at kappa = 1 (8.114–8.115), written out here
        return s**4 * (8 / 15 * s**6 - 8 / 3 * s**3 + 2)

    v_peak = math.sqrt(1.0 + 2.0 * (potential(2 ** (1 / 3)) - potential(3 ** (1 / 3))))
    per_step = 6.0 * (tol + tol * 1.0) + v_peak * (tol + tol * v_peak)
    expected = impact.ENERGY_MARGIN * (100 + impact.EVENT_STEPS) * math.sqrt(3) * per_step
    rounding = impact.ROUNDING * (KINETIC + 0.64)
    assert _budget().limit == pytest.approx(expected + rounding, rel=1e-12)
    assert _budget(steps=1000).limit > 9 * _budget().limit
    loose = _budget(settings=Settings(rtol=1e-3, atol=1e-3))
    assert loose.limit == pytest.approx(impact.ENERGY_ERROR_LIMIT * KINETIC + rounding)


@pytest.mark.parametrize(
    "given, reason",
    [
        (dict(energy_residual=1e-3), "its energy budget is off by 0.001 J"),
        (dict(energy_drift=float("nan")), "its energy budget is off by nan J"),
        (dict(e_n=1.001, e_n_closed=1.0, Ws=0.0), "e_n > 1 by 0.002 J"),
        (dict(e_n=0.61), "e_n is off the closed form by 0.0121 J"),
        (dict(stuck=1.0, e_n=0.0), "e_n is off the closed form by 0.36 J"),  # bound above v_s
        (dict(Ws=1.1, e_n_closed=0.0, e_n=0.01), "below the work of separation Ws = 1.1 J"),
    ],
)
def test_each_way_a_budget_fails(given, reason):
    """A residual past the limit (or NaN); e_n > 1; without damping an e_n off the closed form,
    or a pair above v_s that stays bound; a separation below v_s: each fails, and says so."""
    budget = _budget(**given)
    assert not budget.closes
    assert reason in budget.why(0, TIGHT)
    assert "tighten rtol/atol (now rtol = 1e-10, atol = 1e-10)" in budget.why(0, TIGHT)


def test_a_damped_impact_has_no_closed_form_but_cannot_escape_below_v_s():
    """With damping e_n is below the elastic closed form: no failure for that; a separation below
    v_s is one, damped or not (damping only takes energy away)."""
    assert _budget(damped=True, e_n=0.5, energy_residual=0.0).closes
    assert not _budget(damped=True, Ws=1.1, e_n_closed=0.0, e_n=0.01).closes


def test_floats_and_arrays_give_one_budget():
    """One piece of code serves one impact (floats) and a batch (numpy): the same numbers."""
    one = _budget(e_n=0.61)
    values, scales = _impact(e_n=0.61)
    batch = impact.energy_budget(
        {k: np.array([v, v]) for k, v in values.items()},
        np.array([1.0, 1.0]),
        {k: np.array([v, v]) for k, v in scales.items()},
        TIGHT,
        False,
        np,
    )
    for name, value in one._asdict().items():
        assert np.all(np.asarray(getattr(batch, name)) == value), name


@pytest.mark.parametrize(
    "rule",
    ["alpha_s", pytest.param("pull_off", marks=pytest.mark.slow)],  # (not a shipped program)
)
def test_at_the_default_tolerances_every_impact_near_and_far_from_v_s_is_a_result(
    silica_pair, rule
):
    """The default settings: speeds within 1e-10 to 0.1 of v_s on either side and from 1e-3 to
    1e8 v_s: every impact ok (e_n ≤ 1 up to its budget), none below v_s separated, none above it
    bound."""
    ratios = np.concatenate(
        [
            1 - np.geomspace(1e-10, 0.1, 6),
            1 + np.geomspace(1e-8, 0.1, 6),
            np.geomspace(1e-3, 1e8, 10),
        ]
    )
    v = jkr.sticking_velocity(silica_pair, rule) * ratios
    r = impact.simulate_impacts(silica_pair, v, separation=rule)
    assert np.all(r.status == "ok")
    assert np.all(r.stuck == (ratios < 1))
    assert np.all(r.e_n <= 1.0)


def _captured(monkeypatch) -> list:
    """The budgets the simulation computes, in order."""
    seen = []
    real = impact.energy_budget

    def spy(*args):
        seen.append(real(*args))
        return seen[-1]

    monkeypatch.setattr(impact, "energy_budget", spy)
    return seen


@pytest.mark.slow  # (traces programs of other tolerances)
@pytest.mark.parametrize(
    "solver, tol, below", [("Dopri5", 1e-4, 1e-3), ("Dopri5", 1e-6, 1e-6), ("Dopri8", 1e-3, 1e-3)]
)
def test_a_bound_pair_that_escaped_with_status_ok_is_now_an_error(
    silica_pair, monkeypatch, solver, tol, below
):
    """Measured before this check: at these tolerances the pair just below v_s separated (e_n
    0.002–0.06) with status ok, its energy error (0.0009–0.5 % of max(KE, Ws)) inside the old
    limit of 0.1. It is now an ``energy_not_conserved`` failure, its fields NaN, and
    ``simulate_impact`` raises, naming the work of separation."""
    seen = _captured(monkeypatch)
    v = jkr.sticking_velocity(silica_pair) * (1.0 - below)
    options = dict(solver=solver, rtol=tol, atol=tol)
    r = impact.simulate_impacts(silica_pair, [v, v], throw=False, **options)
    budget = seen[-1]
    assert np.all(budget.escaped)
    old_error = np.abs(budget.residual) / budget.impact
    assert np.all(old_error <= impact.ENERGY_ERROR_LIMIT)  # the old check passed it
    assert list(r.status) == ["energy_not_conserved"] * 2
    assert np.all(np.isnan(r.e_n))
    with pytest.raises(IntegrationError, match="below the work of separation Ws"):
        impact.simulate_impact(silica_pair, v, **options)
