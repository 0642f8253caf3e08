"""Normal damping on the JKR branch (dynamics.physics.damping): the energy budget closed per impact,
the elastic results recovered for eta_n = 0, and the dissipated work against first-order theory."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import integrate

import dynamics
from dynamics.physics import branch, contact, jkr
from dynamics.physics.damping import MODELS, Damping, dimensionless_coefficient, eta_for_beta
from dynamics.physics.scaling import impact_scales
from dynamics.physics.validation import InputError
from dynamics.simulation.impact import simulate_impact, simulate_impacts

from .oracles import max_compression_s
from .test_properties import pairs

DAMPED = [m for m in MODELS if m != "none"]
RESULT_FIELDS = (
    "e_n",
    "v_rebound",
    "energy_loss",
    "stuck",
    "t_max",
    "t_separation",
    "alpha_max",
    "force_max",
    "alpha_end",
    "energy_drift",
    "steps",
    "W_branch",
)


def eta_for(pair, v, model: str, beta: float) -> float:
    """eta_n of ``model`` whose dimensionless coefficient (dynamics.physics.damping) is beta at
    speed v."""
    return eta_for_beta(model, beta, pair.R_eff, pair.E_eff, pair.m_eff, pair.gamma, v)


def damped(pair, v, model: str, beta: float) -> Damping:
    return Damping(model, eta_for(pair, v, model, beta))


@pytest.mark.parametrize("model", ["tsuji", "coeff_restitution"])
def test_models_lammps_refuses_with_jkr_are_refused(model):
    with pytest.raises(InputError, match="cohesive normal model"):
        Damping(model, 0.5)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(model="viscous"), "damping model"),
        (dict(model="velocity", eta_n=-1.0), "eta_n"),
        (dict(model="velocity", eta_n=float("nan")), "eta_n"),
        (dict(model="none", eta_n=1.0), "eta_n"),
    ],
)
def test_bad_damping_is_refused(kwargs, match):
    with pytest.raises(InputError, match=match):
        Damping(**kwargs)


def test_damping_must_be_a_damping(silica_pair):
    with pytest.raises(InputError, match="damping"):
        simulate_impact(silica_pair, 0.1, damping="velocity")


@pytest.mark.slow
@pytest.mark.parametrize("rule", jkr.SEPARATION_RULES)
@pytest.mark.parametrize("model", DAMPED)
def test_zero_damping_is_the_elastic_impact(silica_pair, model, rule):
    """With eta_n = 0 every integrated number is the elastic program's, bit for bit, and the two
    computed from the end state after the solve (alpha_end, energy_residual) to their last few
    roundings: batches of up to 32 impacts run one a call through the width-one program, which is
    one compiled kernel (runtime.one_kernel), and where the damped program adds its zero damping
    terms the compiler fuses multiply-adds (FMA) differently. Built without FMA
    (XLA_FLAGS=--xla_cpu_max_isa=SSE4_2) those two are bit for bit equal as well."""
    v = jkr.sticking_velocity(silica_pair, rule) * np.array([0.5, 0.999, 1.001, 3.0, 100.0])
    elastic = simulate_impacts(silica_pair, v, separation=rule)
    damped = simulate_impacts(silica_pair, v, separation=rule, damping=Damping(model, 0.0))
    for name in RESULT_FIELDS:
        if name != "alpha_end":
            assert np.array_equal(getattr(damped, name), getattr(elastic, name)), name
    eps = np.finfo(float).eps  # measured: 1.5 eps·|alpha_end| (2 ulp), 0.28 eps·max(KE, Ws)
    assert np.all(
        np.abs(damped.alpha_end - elastic.alpha_end) <= 4 * eps * np.abs(elastic.alpha_end)
    )
    # residual = loss − W_branch − W_damping: differences of numbers of order max(KE, Ws)
    energy = np.maximum(elastic.kinetic_energy, elastic.Ws)
    assert np.all(np.abs(damped.energy_residual - elastic.energy_residual) <= eps * energy)
    assert np.all(damped.W_damping == 0.0) and np.all(elastic.W_damping == 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("model", DAMPED)
def test_energy_budget_closes_and_damping_lowers_restitution(silica_pair, model):
    v = 3.0 * jkr.sticking_velocity(silica_pair)
    results = [
        simulate_impact(silica_pair, v, damping=damped(silica_pair, v, model, b))
        for b in (0.0, 0.01, 0.05, 0.2)
    ]
    e_n = [r.e_n for r in results]
    assert all(a > b for a, b in zip(e_n, e_n[1:]))
    for r in results:
        assert abs(r.energy_residual) <= 1e-9 * r.kinetic_energy
        assert r.W_branch == pytest.approx(r.Ws, rel=1e-9)  # it separates: the branch keeps Ws
    assert results[-1].W_damping > 0.1 * results[-1].kinetic_energy


def _first_order_work(kappa: float, v0: float, s_sep: float, model: str) -> float:
    """dW̃/dβ at β = 0: ∫ s^(2p)·|v|·dα̃ along the elastic path, v = sqrt(2(Ũ(s_max) − Ũ(s))),
    loading from contact to s_max and unloading to s_sep (scipy quad, the sqrt weight at s_max)."""
    p = contact.lookup("damping", model).power
    s_max = max_compression_s(kappa, v0)

    def integrand(s):  # times sqrt(s_max − s), the 'alg' weight
        drop = jkr._potential_drop_over_gap(s, s_max, kappa)  # (Ũ(s_max) − Ũ(s))/(s_max − s)
        return s ** (2 * p) * np.sqrt(2.0 * drop) * branch.approach_slope(s, kappa)

    def leg(lo):
        return integrate.quad(
            integrand, lo, s_max, weight="alg", wvar=(0.0, 0.5), epsabs=0.0, epsrel=1e-12, limit=200
        )[0]

    return leg(branch.point("contact", kappa)) + leg(s_sep)


@pytest.mark.slow
@pytest.mark.parametrize("rule", jkr.SEPARATION_RULES)
@pytest.mark.parametrize("model", DAMPED)
def test_weak_damping_dissipates_the_first_order_work(silica_pair, model, rule):
    """W_damping/β → the work of unit damping along the elastic path: checks the damping force's
    form (LAMMPS's eta_n times m* and a) independently of the integrator."""
    v = 3.0 * jkr.sticking_velocity(silica_pair, rule)
    p = silica_pair
    sc = impact_scales(p.R_eff, p.E_eff, p.m_eff, p.gamma, v)
    kappa, v0 = float(sc.kappa), float(v / sc.V)
    beta = 1e-6
    r = simulate_impact(p, v, separation=rule, damping=damped(p, v, model, beta))
    expected = _first_order_work(kappa, v0, branch.point(rule, kappa), model)
    assert r.W_damping / (float(sc.energy) * beta) == pytest.approx(expected, rel=1e-5)


@pytest.mark.parametrize("model", ["velocity", "mass_velocity", "viscoelastic"])
def test_the_dimensionless_coefficient_is_lammps_eta_n_in_si(silica_pair, model):
    """beta·s^(2p) of dynamics.physics.damping equals LAMMPS's damping coefficient in SI (eta_n,
    eta_n·m*, eta_n·m*·a at the contact radius a = A·s²; Damping.coefficient) times T/m*: the
    program's damping is the one LAMMPS defines, checked against a formula written apart from it."""
    rate = contact.lookup("damping", model).rate
    p, eta = silica_pair, 3.7e13
    v = 2.0 * jkr.sticking_velocity(p)
    sc = impact_scales(p.R_eff, p.E_eff, p.m_eff, p.gamma, v)
    A, T = float(sc.A), float(sc.T)
    beta = dimensionless_coefficient(model, eta, p.m_eff, A, T)
    for s in (0.3, 1.0, 2.5):
        si = Damping(model, eta).coefficient(p.m_eff, A * s * s)  # [kg/s]
        assert rate(s, beta) == pytest.approx(si * T / p.m_eff, rel=1e-14)


@pytest.mark.slow
def test_trajectory_energy_with_damping(silica_pair):
    v = 2.0 * jkr.sticking_velocity(silica_pair)
    model = "viscoelastic"
    r = simulate_impact(silica_pair, v, trajectory=True, damping=damped(silica_pair, v, model, 0.1))
    tr = r.trajectory
    assert np.max(np.abs(tr.energy / r.kinetic_energy - 1)) < 1e-9
    assert np.all(np.diff(tr.dissipated) >= -1e-12 * r.kinetic_energy)  # it only grows


@pytest.mark.slow
def test_stuck_pair_budget(silica_pair):
    v = 0.7 * jkr.sticking_velocity(silica_pair)
    r = simulate_impact(silica_pair, v, damping=damped(silica_pair, v, "velocity", 0.1))
    assert r.stuck and r.W_damping > 0
    assert abs(r.energy_residual) <= 1e-9 * r.kinetic_energy


@pytest.mark.slow  # six programs compiled (three models, two rules)
@pytest.mark.filterwarnings("ignore::dynamics.physics.regime.DMTRegimeWarning")
@given(
    pairs(),
    st.lists(st.floats(-2.0, 3.0), min_size=3, max_size=3),
    st.floats(0.0, 0.5),
    st.sampled_from(DAMPED),
    st.sampled_from(jkr.SEPARATION_RULES),
)
def test_energy_budget_residual_over_random_impacts(pair, log_ratios, beta, model, rule):
    v = 10.0 ** np.array(log_ratios) * jkr.sticking_velocity(pair, rule)
    etas = [eta_for(pair, x, model, beta) for x in v]
    for x, eta in zip(v, etas):  # one eta_n a call: the budget must close for each
        r = simulate_impact(pair, x, separation=rule, damping=Damping(model, eta))
        # a rebound: 1e-9·KE (it had KE > Ws + W_damping); a bound pair: 1e-9·max(KE, Ws), since
        # its end position's error costs ~δs·Ws of branch energy however small KE is (measured:
        # 2.3e-9·KE at v = 0.01·v_s, 2.3e-13·Ws; docs/physics.md, The energy budget)
        scale = max(r.kinetic_energy, r.Ws) if r.stuck else r.kinetic_energy
        assert abs(r.energy_residual) <= 1e-9 * scale
        assert r.W_damping >= 0.0 and np.isfinite(r.W_branch)
        if not r.stuck:
            assert r.kinetic_energy > r.Ws
            assert r.W_branch == pytest.approx(r.Ws, rel=1e-8)


@pytest.mark.slow  # six more programs compiled (three models, two rules, a larger max_steps)
@pytest.mark.filterwarnings("ignore::dynamics.physics.regime.DMTRegimeWarning")
@given(
    pairs(),
    st.floats(-2.0, 3.0),
    st.floats(1.0, 10.0),
    st.sampled_from(DAMPED),
    st.sampled_from(jkr.SEPARATION_RULES),
)
def test_energy_budget_over_random_impacts_damped_to_past_critical(
    pair, log_ratio, beta, model, rule
):
    """Damped to past critical, most contacts settle (integrator.SETTLED): the budget closes as
    for weak damping. The creep can take ~15,000 steps (β = 10 at 1000·v_s, measured), so
    max_steps is raised; at the default the limit is the error that names overdamping (tested
    in test_a_contact_too_overdamped_for_max_steps_is_an_error_that_names_overdamping)."""
    v = 10.0**log_ratio * jkr.sticking_velocity(pair, rule)
    damping = Damping(model, eta_for(pair, v, model, beta))
    r = simulate_impact(pair, v, separation=rule, damping=damping, max_steps=1 << 16)
    scale = max(r.kinetic_energy, r.Ws) if r.stuck else r.kinetic_energy
    assert abs(r.energy_residual) <= 1e-9 * scale
    assert r.W_damping >= 0.0 and np.isfinite(r.W_branch)


@pytest.mark.slow
def test_sticking_velocity_without_damping_is_the_closed_form(silica_pair):
    from dynamics.simulation.sticking import damped_sticking_velocity as sticking_velocity

    for rule in jkr.SEPARATION_RULES:
        elastic = jkr.sticking_velocity(silica_pair, rule)
        assert sticking_velocity(silica_pair, None, rule) == elastic
        # the root search itself, on the integrated outcome with a damping model at eta_n = 0
        searched = sticking_velocity(silica_pair, Damping("velocity", 0.0), rule)
        assert searched == pytest.approx(elastic, rel=1e-9)


@pytest.mark.slow
def test_sticking_velocity_with_damping_separates_sticking_from_rebound(silica_pair):
    from dynamics.simulation.sticking import damped_sticking_velocity as sticking_velocity

    v_s0 = jkr.sticking_velocity(silica_pair)
    found = []
    for beta in (0.02, 0.1):
        d = damped(silica_pair, 2.0 * v_s0, "mass_velocity", beta)
        v_s = sticking_velocity(silica_pair, d)
        assert simulate_impact(silica_pair, v_s * (1 - 1e-8), damping=d).stuck
        assert not simulate_impact(silica_pair, v_s * (1 + 1e-8), damping=d).stuck
        found.append(v_s)
    assert v_s0 < found[0] < found[1]


@pytest.mark.slow
def test_scene_with_damping(tmp_path):
    from dynamics.app.runner import run_scene
    from dynamics.app.scene import SceneError, default_scene_text, parse_scene

    keys = 'separation = "alpha_s"\ndamping = "viscoelastic"\neta_n = 1e13'
    text = default_scene_text().replace('separation = "alpha_s"', keys)
    text = text.replace(
        'requests = ["outcomes", "verification", "figures"]', 'requests = ["verification"]'
    )
    scene = parse_scene(text)
    assert scene.damping == Damping("viscoelastic", 1e13)
    run = run_scene(scene)
    assert run.result.damping == "viscoelastic" and np.all(run.result.W_damping > 0)
    assert "resid/KE" in run.text() and "damping viscoelastic" in run.text()
    with pytest.raises(SceneError, match="line 23: contact.damping model = 'tsuji'.*cohesive"):
        parse_scene(text.replace('"viscoelastic"', '"tsuji"'))
    with pytest.raises(SceneError, match=r"line \d+: contact.eta_n = -1"):
        parse_scene(text.replace("eta_n = 1e13", "eta_n = -1.0"))


@pytest.mark.slow
@pytest.mark.parametrize("rule", jkr.SEPARATION_RULES)
@pytest.mark.parametrize("model", DAMPED)
def test_an_overdamped_contact_settles_bound_at_equilibrium(silica_pair, model, rule):
    """A contact damped past critical creeps towards equilibrium and reaches neither a turning
    point nor separation: it ends bound where its energy above equilibrium is SETTLED of the
    binding energy, at the zero-load approach, with its energy budget closed (the motion's energy
    it still holds counted in W_branch)."""
    from dynamics.numerics.integrator import SETTLED

    c = jkr.jkr_constants(silica_pair)
    k = 1.0  # in the JKR scale
    s_eq, s_sep = branch.point("zero_load", k), branch.point(rule, k)
    A = c.a0 / s_eq**2  # the JKR scale: a = A·s²
    alpha_eq = branch.approach(s_eq, k) * A**2 / silica_pair.R_eff
    for ratio, beta in ((0.5, 10.0), (3.0, 10.0), (30.0, 30.0)):
        v = ratio * c.v_stick
        r = simulate_impact(
            silica_pair, v, separation=rule, damping=damped(silica_pair, v, model, beta)
        )
        assert r.stuck and r.steps < 4096
        # within SETTLED of the binding energy: |alpha − alpha_eq| of order sqrt(SETTLED)
        assert abs(r.alpha_end / alpha_eq - 1.0) < 10.0 * SETTLED**0.5
        assert abs(r.energy_residual) <= 1e-9 * max(r.kinetic_energy, r.Ws)
        binding = (branch.potential(s_sep, k) - branch.potential(s_eq, k)) / (
            branch.potential(s_sep, k) - branch.potential(branch.point("contact", k), k)
        )  # Ũ(s_sep) − Ũ(s_eq), in units of the rule's Ws
        held = r.W_branch + r.Ws * (binding - 1.0)  # the energy above equilibrium at the end
        assert 0.0 <= held <= SETTLED * binding * r.Ws * (1.0 + 1e-6)


@pytest.mark.slow
def test_a_contact_too_overdamped_for_max_steps_is_an_error_that_names_overdamping(silica_pair):
    """Far past critical the explicit solver's steps are bounded by the damping rate, and the
    creep to equilibrium takes more than max_steps: the error names overdamping."""
    from dynamics.simulation.impact import IntegrationError

    v = 3.0 * jkr.sticking_velocity(silica_pair)
    with pytest.raises(IntegrationError, match="overdamped"):
        simulate_impact(silica_pair, v, damping=damped(silica_pair, v, "velocity", 100.0))


@pytest.mark.slow
def test_the_public_sticking_velocity_takes_damping(silica_pair):
    """dynamics.sticking_velocity(pair, damping=...) is the damped root search; without damping,
    the closed form, and solver options alone are refused (they mean nothing there)."""
    from dynamics.simulation.sticking import damped_sticking_velocity as sticking_velocity

    v = 2.0 * jkr.sticking_velocity(silica_pair)
    d = damped(silica_pair, v, "velocity", 0.05)
    assert dynamics.sticking_velocity(silica_pair, damping=d) == sticking_velocity(silica_pair, d)
    assert dynamics.sticking_velocity(silica_pair) == jkr.jkr_constants(silica_pair).v_stick
    with pytest.raises(InputError, match="give damping"):
        dynamics.sticking_velocity(silica_pair, rtol=1e-8)
