"""Time integration (dynamics.simulate_impact[s]) against the closed form and quadrature.

Every number checked here comes from the integrated state: the rebound speed is the solver's
velocity at the separation event, and the energy loss is the kinetic energy before minus after."""

import itertools

import numpy as np
import pytest

from dynamics.engine import executor, runtime
from dynamics.numerics import program
from dynamics.physics import jkr
from dynamics.physics.bodies import Material, Pair, Sphere, Wall
from dynamics.physics.regime import DMTRegimeWarning
from dynamics.physics.validation import InputError
from dynamics.simulation.impact import IntegrationError, simulate_impact, simulate_impacts

from .conftest import STEEL

RULES = ("alpha_s", "pull_off")


def _pairs_over_the_documented_range():
    """Radii 10 nm to 1 cm, E 1 MPa to 1 TPa, gamma 1e-3 to 10 J/m², equal, unequal and wall."""
    pairs = []
    for R, E, gamma in itertools.product((1e-8, 1e-5, 1e-2), (1e6, 1e9, 1e12), (1e-3, 10.0)):
        m = Material(E=E, nu=0.3, rho=2500.0)
        other = Material(E=3 * E, nu=0.2, rho=8000.0)
        pairs += [
            Pair(Sphere(R, m), Sphere(R, m), gamma),
            Pair(Sphere(R, m), Sphere(3.7 * R, other), gamma),
            Pair(Sphere(R, m), Wall(other), gamma),
        ]
    return pairs


@pytest.mark.slow
@pytest.mark.parametrize("rule", RULES)
def test_accuracy_over_the_documented_range(rule):
    """|e_n − closed form| ≤ 1e-9 and |ΔE − Ws| ≤ 1e-9·KE at the default (accurate) setting."""
    ratios = np.array([1.001, 1.01, 1.5, 10.0, 1e2, 1e4])
    pairs, v = [], []
    for p in _pairs_over_the_documented_range():
        vs = jkr.sticking_velocity(p, rule)
        pairs += [p] * ratios.size
        v += list(ratios * vs)
    # the range reaches small, stiff, weakly adhesive pairs where JKR gives way to DMT: said, not
    # hidden
    with pytest.warns(DMTRegimeWarning, match="DMT regime"):
        r = simulate_impacts(pairs, np.array(v), separation=rule)
    assert not np.any(r.stuck)
    assert np.max(np.abs(r.de_n)) <= 1e-9
    assert np.max(np.abs(r.energy_loss - r.Ws) / r.kinetic_energy) <= 1e-9
    # the closed form beside it is the pair's own (jkr_constants), not a by-product of the solve
    assert np.allclose(r.Ws, [jkr.work_of_separation(p, rule) for p in pairs], rtol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("rule", RULES)
def test_separation_happens_at_the_rule_s_point(silica_pair, rule):
    c = jkr.jkr_constants(silica_pair)
    r = simulate_impact(silica_pair, 3 * c.sticking_velocity(rule), separation=rule)
    expected = c.alpha_s if rule == "alpha_s" else c.alpha_c
    assert r.alpha_end == pytest.approx(expected, rel=1e-10)


@pytest.mark.slow
@pytest.mark.parametrize("rule", RULES)
def test_sticking_just_below_and_rebound_just_above_v_stick(silica_pair, rule):
    vs = jkr.sticking_velocity(silica_pair, rule)
    r = simulate_impacts(
        silica_pair, vs * np.array([1 - 1e-9, 1 - 1e-6, 1 + 1e-6, 1 + 1e-9]), separation=rule
    )
    assert list(r.stuck) == [True, True, False, False]
    assert r.e_n[2] == pytest.approx(np.sqrt(2e-6), rel=1e-3)
    assert r.e_n[3] == pytest.approx(np.sqrt(2e-9), rel=1e-2)
    assert np.all(r.e_n[:2] == 0) and np.all(r.v_rebound[:2] == 0)
    assert np.all(np.isinf(r.contact_time[:2]))
    # a stuck pair turns in tension above the separation point of its rule, having kept its energy
    c = jkr.jkr_constants(silica_pair)
    assert np.all(r.alpha_end[:2] > (c.alpha_s if rule == "alpha_s" else c.alpha_c))
    assert np.all(np.abs(r.energy_drift) <= 1e-10 * r.kinetic_energy)


@pytest.mark.slow
def test_error_shrinks_steadily_as_tolerances_tighten(silica_pair):
    v = jkr.sticking_velocity(silica_pair) * np.array([1.01, 2.0, 30.0])
    errors = []
    for tol in (1e-6, 1e-8, 1e-10, 1e-12):
        r = simulate_impacts(silica_pair, v, rtol=tol, atol=tol)
        errors.append(np.max(np.abs(r.de_n)))
    assert all(later < earlier for earlier, later in zip(errors, errors[1:])), errors
    assert errors[-1] < 1e-4 * errors[0]


@pytest.mark.slow
def test_contact_time_matches_quadrature(silica_pair, wall_pair):
    for pair, rule in ((silica_pair, "alpha_s"), (wall_pair, "pull_off")):
        v = jkr.sticking_velocity(pair, rule) * np.array([1.001, 1.3, 10.0, 1e3])
        r = simulate_impacts(pair, v, separation=rule)
        quad = np.array([jkr.contact_time(pair, x, rule) for x in v])
        assert np.allclose(r.contact_time, quad, rtol=1e-9, atol=0)
        assert np.all((r.t_max > 0) & (r.t_max < r.t_separation))


def test_batch_gives_the_same_numbers_as_single_runs(silica_pair):
    """A short batch runs one impact a call through the single impact's program: every field the
    same, bit for bit (the closed form beside it too, computed on arrays there and on floats
    here)."""
    v = jkr.sticking_velocity(silica_pair) * np.array([0.7, 1.2, 4.0, 90.0])
    assert v.size <= executor.ONE_BY_ONE
    batch = simulate_impacts(silica_pair, v)
    for i, x in enumerate(v):
        single = simulate_impact(silica_pair, x)
        for name in program.RESULTS + ("Ws", "v_stick", "e_n_closed", "de_n", "dW", "zeta"):
            got, want = getattr(single, name), getattr(batch, name)[i]
            assert got == want or (np.isinf(got) and np.isinf(want)), name


def test_a_long_batch_agrees_with_single_runs_to_the_tolerance(silica_pair):
    """A batch longer than executor.ONE_BY_ONE runs the vectorised program, which rounds
    differently (fused operations), so a solve may take a step more or less: the numbers agree to
    the tolerance of the default setting (rtol 1e-12; measured: 2.4e-13 in e_n, 4.6e-13·KE in the
    energies), not bitwise."""
    v = jkr.sticking_velocity(silica_pair) * np.geomspace(0.3, 300, executor.ONE_BY_ONE + 8)
    batch = simulate_impacts(silica_pair, v)
    for i in range(0, v.size, 3):
        single = simulate_impact(silica_pair, v[i])
        for name in ("e_n", "contact_time", "alpha_max", "force_max", "a_max"):
            assert getattr(single, name) == pytest.approx(
                getattr(batch, name)[i], rel=1e-12, abs=1e-300
            ), name
        for name in ("energy_loss", "energy_drift"):  # differences of O(KE) numbers
            assert getattr(single, name) == pytest.approx(
                getattr(batch, name)[i], abs=1e-12 * single.kinetic_energy
            ), name
        assert single.stuck == batch.stuck[i] and abs(single.steps - batch.steps[i]) <= 1


def test_many_pairs_in_one_batch(silica_pair, wall_pair):
    pairs = [silica_pair, wall_pair, silica_pair.swapped()]
    r = simulate_impacts(pairs, 0.2)
    for i, p in enumerate(pairs):
        assert r.e_n[i] == pytest.approx(float(jkr.restitution(p, 0.2)), abs=1e-10)


def test_hertz_pair_rebounds_elastically_with_the_hertz_contact_time():
    p = Pair(Sphere(1e-3, STEEL), Wall(STEEL), gamma=0.0)
    r = simulate_impact(p, 0.5)
    assert abs(r.e_n - 1.0) <= 1e-12 and not r.stuck
    assert r.contact_time == pytest.approx(jkr.hertz_contact_time(p, 0.5), rel=1e-10)
    assert r.alpha_end == pytest.approx(0.0, abs=1e-12 * r.alpha_max)


def test_maximum_compression_matches_the_energy_balance(silica_pair):
    v = jkr.sticking_velocity(silica_pair) * np.array([0.3, 3.0, 300.0])
    r, o = simulate_impacts(silica_pair, v), jkr.impact_outcomes(silica_pair, v)
    for name in ("alpha_max", "force_max", "a_max"):
        assert np.allclose(getattr(r, name), o[name], rtol=1e-10), name


def test_trajectory_covers_approach_contact_and_flight_and_keeps_energy(silica_pair):
    c = jkr.jkr_constants(silica_pair)
    gap = 2 * abs(c.alpha_s)
    r = simulate_impact(silica_pair, 2 * c.v_stick, gap=gap, trajectory=True)
    tr = r.trajectory
    assert tr.t[0] == 0 and tr.alpha[0] == pytest.approx(-gap) and np.all(np.diff(tr.t) >= 0)
    assert r.t_contact == pytest.approx(gap / (2 * c.v_stick))
    before = tr.t < r.t_contact
    assert np.all(tr.Fn[before] == 0) and np.all(tr.a[before] == 0)
    first = np.flatnonzero(tr.a > 0)[0]
    assert tr.Fn[first] == pytest.approx(c.F_contact, rel=1e-12)  # the jump at alpha = 0
    contact = tr.a > 0
    assert np.all(tr.a[contact] >= c.a_s * (1 - 1e-9))
    assert np.all(tr.t[tr.t > r.t_separation] > r.t_separation)
    assert np.all(tr.Fn[tr.t > r.t_separation] == 0)
    assert np.max(np.abs(tr.energy / r.kinetic_energy - 1)) < 1e-8
    for x in (tr.t, tr.alpha, tr.alpha_dot, tr.Fn, tr.a, tr.kinetic, tr.potential, tr.dissipated):
        assert np.all(np.isfinite(x))


def test_no_nan_anywhere_in_a_result(silica_pair):
    r = simulate_impacts(
        silica_pair, jkr.sticking_velocity(silica_pair) * np.array([1e-3, 0.5, 1.0 + 1e-12, 2, 1e5])
    )
    for name, value in r.as_dict().items():
        if name not in ("separation", "regime", "damping", "status"):
            assert not np.any(np.isnan(np.asarray(value, dtype=float))), name


@pytest.mark.slow
def test_solver_failure_is_raised_not_returned(silica_pair):
    with pytest.raises(IntegrationError, match="max_steps"):
        simulate_impact(silica_pair, 0.05, max_steps=16, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(v_impact=0.0), "v_impact"),
        (dict(v_impact=-1.0), "v_impact"),
        (dict(v_impact=float("nan")), "v_impact"),
        (dict(v_impact=float("inf")), "v_impact"),
        (dict(v_impact=1.0, separation="snap"), "separation"),
        (dict(v_impact=1.0, gap=-1e-9), "gap"),
        (dict(v_impact=1.0, rtol=0.5), "rtol"),
        (dict(v_impact=1.0, solver="Euler"), "solver"),
        (dict(v_impact=1.0, trajectory=True, samples=1), "samples"),
        (dict(v_impact=1.0, trajectory=True, samples=0), "samples"),
    ],
)
def test_bad_arguments_are_rejected_before_any_work(silica_pair, kwargs, field):
    with pytest.raises(InputError, match=field):
        simulate_impact(silica_pair, **kwargs)


@pytest.mark.slow
def test_batch_fields_are_arrays_of_their_own(silica_pair):
    """Each float field of a batch result is a contiguous, writable array (not a view into the
    compiled program's rows), for one chunk and for several."""
    for n in (1, 3, 600):
        r = simulate_impacts(
            silica_pair,
            jkr.sticking_velocity(silica_pair) * np.geomspace(0.5, 50.0, n),
            solver="Tsit5",
            rtol=1e-6,
            atol=1e-6,
        )
        for name in ("e_n", "contact_time", "energy_drift", "Ws"):
            x = getattr(r, name)
            assert x.flags.writeable and x.flags.c_contiguous and x.shape == (n,), (n, name)


def test_bad_batch_velocity_is_named_by_index(silica_pair):
    with pytest.raises(InputError, match=r"v_impact\[2\]"):
        simulate_impacts(silica_pair, [0.1, 0.2, -0.3])


@pytest.mark.slow
def test_pull_off_separation_and_turn_inside_one_step_is_a_separation():
    """At loose tolerance one step can pass s_c, turn, and end still below s_c with v > 0 (diffrax
    then reports only the separation condition): the separation is located backwards from the
    turning point, not forwards from a state moving the wrong way."""
    import jax.numpy as jnp

    from dynamics.numerics.integrator import Settings, contact_batch
    from dynamics.physics import branch

    k = 1.0
    s_c, s_a = branch.point("pull_off", k), branch.point("contact", k)
    surplus = 0.01  # energy left at s_c: v there is -sqrt(0.02)
    v0 = np.sqrt(2 * (branch.potential(s_c, k) - branch.potential(s_a, k) + surplus))
    with runtime.float64():
        out = contact_batch(
            jnp.array([k]),
            jnp.array([v0]),
            jnp.array([s_c]),
            Settings(solver="Tsit5", rtol=1e-6, atol=1e-6, separation="pull_off"),
        )
    assert bool(out.separated[0])
    assert float(out.s_end[0]) == pytest.approx(s_c, abs=1e-9)
    assert float(out.v_end[0]) == pytest.approx(-np.sqrt(2 * surplus), rel=1e-3)


@pytest.mark.slow
def test_state_layout_and_the_alpha_s_shortcut_change_no_number(silica_pair):
    """Two speed-only choices. One impact (width one) is solved without vmap, in the packed (3,)
    state: bit-identical to the same impact under vmap (integrator.contact_batch). And skipping
    the search for a separation hidden behind a turning point, which the alpha_s rule cannot need
    (past s_s the pair cannot turn back): bit-identical in a batch, also just below and above v_s.
    (The packed and tuple layouts themselves round differently, ~1e-15 in a state, which at loose
    tolerance can tip a step decision; so each width has one layout, see integrator._state.)"""
    import jax.numpy as jnp

    from dynamics.physics import branch
    from dynamics.physics.scaling import impact_scales

    p = silica_pair
    v = jkr.sticking_velocity(p) * np.array([0.5, 1.0 - 1e-6, 1.0 + 1e-6, 1.01, 3.0, 1e3])
    sc = impact_scales(p.R_eff, p.E_eff, p.m_eff, p.gamma, v)
    with runtime.float64():
        args = (
            jnp.asarray(sc.kappa),
            jnp.asarray(v / sc.V),
            jnp.asarray(branch.point("alpha_s", sc.kappa)),
        )
        check_layouts(args)


def check_layouts(args):
    from functools import partial

    import jax

    from dynamics.numerics.integrator import Settings, contact, contact_batch

    base = Settings(solver="Dopri8", rtol=1e-6, atol=1e-6)

    def assert_same(out, ref):
        for name, a, b in zip(out._fields, out, ref):
            if name != "samples":
                assert np.array_equal(np.asarray(a), np.asarray(b)), name

    ref = contact_batch(*args, base, hidden_turns=True)
    assert_same(contact_batch(*args, base, hidden_turns=False), ref)
    assert list(np.asarray(ref.separated)) == [False, False, True, True, True, True]
    for i in range(args[0].shape[0]):
        one = tuple(x[i : i + 1] for x in args)
        batched = partial(contact, settings=base, packed=True, hidden_turns=False)
        assert_same(contact_batch(*one, base), jax.jit(jax.vmap(batched))(*one))


@pytest.mark.slow
@pytest.mark.parametrize("rule", ["alpha_s", "pull_off"])
def test_events_are_located_to_rounding_even_at_loose_tolerance(silica_pair, rule):
    """At rtol 1e-4 the event searches converge in their wide brackets, so the energy error of slow,
    sticking impacts and fast rebounds is the solver's own, of the order of its tolerance (an
    unconverged maximum compression, where v is set to 0, would drop kinetic energy). A pair within
    1e-4 of v_s may escape at this tolerance: that is a failure of its energy budget, not a result
    (issue 26, item 3)."""
    ratios = np.concatenate([np.geomspace(0.3, 0.9999, 40), np.geomspace(1.0001, 1e4, 40)])
    v = jkr.sticking_velocity(silica_pair, rule) * ratios
    r = simulate_impacts(silica_pair, v, rtol=1e-4, atol=1e-4, separation=rule, throw=False)
    ok = r.status == "ok"
    assert np.all(ok | ((r.status == "energy_not_conserved") & (np.abs(ratios - 1) <= 1e-4)))
    kinetic = 0.5 * silica_pair.m_eff * v**2
    assert np.max(np.abs(r.energy_drift[ok]) / kinetic[ok]) < 1e-2


@pytest.mark.slow
def test_an_event_the_step_back_misses_is_an_error_not_a_result(silica_pair):
    """At rtol 1e-3 one long RK step back from the unloading's step end lands on the same side of
    the turning point; the bracket's end is not returned as the event (its energy error was ~1e3
    kinetic energies) but reported with its own status."""
    with pytest.raises(IntegrationError, match="an event was not located"):
        simulate_impact(
            silica_pair,
            0.4 * jkr.sticking_velocity(silica_pair),
            rtol=1e-3,
            atol=1e-3,
            solver="Dopri8",
        )


@pytest.mark.slow
def test_a_result_that_lost_the_energy_balance_is_an_error_not_a_result(silica_pair):
    """Dopri5 at rtol 1e-3 on slow impacts (v < v_s, which must stick) loses the energy balance
    (some came out as rebounds with energy errors up to 1e42 impact energies): a result whose energy
    error passes ENERGY_ERROR_LIMIT of max(KE, Ws) is an IntegrationError naming the impact, while
    the same sweep at rtol 1e-6 stays far inside the limit and sticks throughout."""
    from dynamics.simulation.impact import ENERGY_ERROR_LIMIT

    v = jkr.sticking_velocity(silica_pair) * np.geomspace(0.2, 0.9, 12)
    with pytest.raises(IntegrationError, match="energy balance"):
        simulate_impacts(silica_pair, v, solver="Dopri5", rtol=1e-3, atol=1e-3)
    with pytest.raises(IntegrationError, match=r"1 of 1 impacts failed .* energy balance"):
        simulate_impact(silica_pair, v[2], solver="Dopri5", rtol=1e-3, atol=1e-3)  # floats' path
    r = simulate_impacts(silica_pair, v, solver="Dopri5", rtol=1e-6, atol=1e-6)
    assert np.all(r.stuck)
    assert (
        np.max(np.abs(r.energy_drift) / np.maximum(r.kinetic_energy, r.Ws))
        < 1e-4 * ENERGY_ERROR_LIMIT
    )


def test_a_gap_whose_approach_takes_forever_is_refused_before_any_work(silica_pair):
    """No inf in a result: a gap so long at so slow a speed that the approach's time overflows is
    refused, naming the gap, the speed and the valid range."""
    with pytest.raises(InputError, match=r"gap = 1e\+300 m is out of range at v_impact = 1e-09"):
        simulate_impact(silica_pair, 1e-9, gap=1e300)
    with pytest.raises(InputError, match="gap = 1e\\+295 m .* at v_impact = 1e-09"):
        simulate_impacts(silica_pair, [1.0, 1e-9], gap=1e295)  # (the slowest speed named)
