"""The closed form (dynamics.physics.jkr), checked against the force law by independent means:
numerical derivatives, quadrature of the printed integrals, and the printed constants where they
hold."""

import warnings

import numpy as np
import pytest
from scipy import integrate

from dynamics.physics import branch, jkr
from dynamics.physics.bodies import Material, Pair, Sphere
from dynamics.physics.scaling import jkr_length

from .conftest import SILICA


def slope(f, x, h=1e-6):
    return (f(x * (1 + h)) - f(x * (1 - h))) / (2 * h * x)


def test_special_points_of_the_branch(silica_pair):
    p, c = silica_pair, jkr.jkr_constants(silica_pair)
    assert c.Fc == pytest.approx(3 * np.pi * p.gamma * p.R_eff, rel=1e-15)
    assert jkr.force(p, c.a0) == pytest.approx(0.0, abs=1e-12 * c.Fc)  # 8.103
    assert jkr.force(p, c.a_c) == pytest.approx(-c.Fc, rel=1e-13)  # 8.106-8.107
    assert slope(lambda a: jkr.force(p, a), c.a_c) == pytest.approx(0.0, abs=1e-6 * c.Fc / c.a_c)
    assert jkr.approach(p, c.a_contact) == pytest.approx(0.0, abs=1e-12 * abs(c.alpha_s))  # 8.116
    assert jkr.force(p, c.a_contact) == pytest.approx(-8 / 9 * c.Fc, rel=1e-13)
    assert slope(lambda a: jkr.approach(p, a), c.a_s) == pytest.approx(
        0.0, abs=1e-6 * abs(c.alpha_s) / c.a_s
    )  # 8.117
    assert jkr.approach(p, c.a_s) == pytest.approx(c.alpha_s, rel=1e-13)
    assert jkr.force(p, c.a_s) == pytest.approx(-5 / 9 * c.Fc, rel=1e-13)
    assert c.F_contact == pytest.approx(-8 / 9 * c.Fc, rel=1e-14) and c.F_s == pytest.approx(
        -5 / 9 * c.Fc, rel=1e-14
    )


def test_printed_radii_and_approaches(silica_pair):
    p, c = silica_pair, jkr.jkr_constants(silica_pair)
    g, R, E = p.gamma, p.R_eff, p.E_eff
    assert c.a0**3 == pytest.approx(9 * np.pi * g * R**2 / E, rel=1e-13)  # 8.103
    assert c.a_c**3 == pytest.approx(9 * np.pi * g * R**2 / (4 * E), rel=1e-13)  # 8.107
    assert c.a_s**3 == pytest.approx(np.pi * g * R**2 / (4 * E), rel=1e-13)  # 8.117
    assert c.a_contact**3 == pytest.approx(4 * np.pi * g * R**2 / E, rel=1e-13)  # 8.116
    # 8.110, both printed forms (their sign was lost in extraction: alpha_s < 0)
    assert -c.alpha_s == pytest.approx((3 * c.Fc**2 / (16 * E**2 * R)) ** (1 / 3), rel=1e-13)
    assert -c.alpha_s == pytest.approx(
        1.5 * (np.pi**2 * g**2 * R / (2 * E**2)) ** (1 / 3), rel=1e-13
    )
    # 8.108: alpha_c = [(9/16)^(1/3) - (4/3)^(1/3)] (Fc²/(E²R))^(1/3) = -0.275 (...); the printed
    # '+' is a lost '-'
    scale = (c.Fc**2 / (E**2 * R)) ** (1 / 3)
    assert c.alpha_c == pytest.approx(((9 / 16) ** (1 / 3) - (4 / 3) ** (1 / 3)) * scale, rel=1e-13)
    assert c.alpha_c / scale == pytest.approx(-0.275, abs=5e-4)


def test_work_of_separation_by_quadrature_of_8_115(silica_pair):
    """Ws = -∫ Fn dα from α_s to 0, integrated in a (8.115) with scipy, independent of
    dynamics.physics.branch."""
    p, c = silica_pair, jkr.jkr_constants(silica_pair)
    dalpha = lambda a: 2 * a / p.R_eff - np.sqrt(np.pi * p.gamma / (p.E_eff * a))
    for a_end, Ws in ((c.a_s, c.Ws), (c.a_c, c.Ws_pull_off)):
        value, _ = integrate.quad(
            lambda a: -jkr.force(p, a) * dalpha(a), a_end, c.a_contact, epsabs=0, epsrel=1e-13
        )
        assert Ws == pytest.approx(-value if a_end < c.a_contact else value, rel=1e-11)
        assert Ws > 0
    assert c.v_stick == pytest.approx(np.sqrt(2 * c.Ws / p.m_eff), rel=1e-15)  # 8.119 with v_nr = 0


def test_printed_constants_of_8_118_and_8_120(silica_pair):
    """Which printed numbers hold (docs/physics.md): Ws = 0.936·Fc·|α_s| holds; the coefficient of
    (γ⁵R*⁴/E*²)^(1/3) is 22.52 with the seed's γ, 7.09 with w = 2γ; the printed 14.18 is twice 7.09,
    i.e. m*·v_s² = 2Ws = 14.18 (w⁵R*⁴/E*²)^(1/3), so 8.120 holds with w in place of γ."""
    p, c = silica_pair, jkr.jkr_constants(silica_pair)
    group = lambda g: (g**5 * p.R_eff**4 / p.E_eff**2) ** (1 / 3)
    assert c.Ws / (c.Fc * abs(c.alpha_s)) == pytest.approx(0.936, abs=6e-4)
    assert c.Ws / group(p.gamma) == pytest.approx(22.516, abs=1e-3)
    assert c.Ws / group(p.work_of_adhesion) == pytest.approx(7.092, abs=1e-3)
    v_s_printed_with_w = (14.18 / p.m_eff) ** 0.5 * group(p.work_of_adhesion) ** 0.5
    assert c.v_stick == pytest.approx(v_s_printed_with_w, rel=2e-4)
    assert c.Ws_pull_off / c.Ws == pytest.approx(0.4939, abs=1e-4)  # "about half as much energy"


def test_contact_radius_inverts_the_approach(silica_pair):
    p, c = silica_pair, jkr.jkr_constants(silica_pair)
    a = np.geomspace(c.a_s, 1e3 * c.a0, 200)
    assert np.allclose(jkr.contact_radius(p, jkr.approach(p, a)), a, rtol=1e-11, atol=0)
    with pytest.raises(ValueError, match="alpha_s"):
        jkr.contact_radius(p, 1.01 * c.alpha_s)


def test_contact_radius_from_force_inverts_the_force_on_the_stable_branch(silica_pair):
    p, c = silica_pair, jkr.jkr_constants(silica_pair)
    a = np.geomspace(c.a_c * (1 + 1e-6), 1e3 * c.a0, 200)
    assert np.allclose(jkr.contact_radius_from_force(p, jkr.force(p, a)), a, rtol=1e-9, atol=0)
    assert jkr.contact_radius_from_force(p, -c.Fc) == pytest.approx(c.a_c, rel=1e-12)


def test_pressure_integrates_to_the_force(silica_pair):
    p, c = silica_pair, jkr.jkr_constants(silica_pair)
    for a in (c.a_s, c.a_c, c.a0, 5 * c.a0):
        # r = a·sin(θ) removes the edge singularity of the adhesive term; the factor that cancels
        # it is rounded near the edge, which quad reports (harmlessly at this tolerance)
        f = lambda th: (
            2 * np.pi * a * np.sin(th) * jkr.pressure(p, a, a * np.sin(th)) * a * np.cos(th)
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", integrate.IntegrationWarning)
            total, _ = integrate.quad(
                f, 0.0, np.pi / 2 * (1 - 1e-12), epsabs=0, epsrel=1e-10, limit=200
            )
        assert total == pytest.approx(float(jkr.force(p, a)), rel=1e-8, abs=1e-9 * c.Fc)


def test_branch_polynomials_match_the_dimensional_law(silica_pair):
    """Any scale A: Fn(A s²) = F0·F̃(s), α(A s²) = α0·α̃(s), with κ = sqrt(πγR²/(E A³))."""
    p = silica_pair
    for A in (jkr_length(p.R_eff, p.E_eff, p.gamma), 1e-7, 3e-9):
        kappa = np.sqrt(np.pi * p.gamma * p.R_eff**2 / (p.E_eff * A**3))
        s = np.linspace(0.3, 4.0, 50) * np.cbrt(kappa)
        F0, alpha0 = p.E_eff * A**3 / p.R_eff, A**2 / p.R_eff
        assert np.allclose(
            jkr.force(p, A * s**2),
            F0 * branch.force(s, kappa),
            rtol=1e-11,
            atol=1e-13 * F0 * kappa**2,
        )
        assert np.allclose(
            jkr.approach(p, A * s**2),
            alpha0 * branch.approach(s, kappa),
            rtol=1e-11,
            atol=1e-13 * alpha0 * kappa,
        )
        dU = slope(lambda x: branch.potential(x, kappa), s)
        assert np.allclose(
            dU, branch.force(s, kappa) * branch.approach_slope(s, kappa), rtol=1e-7, atol=1e-9
        )


def test_hertz_limit():
    p = Pair(Sphere(1e-3, SILICA), Sphere(2e-3, SILICA), gamma=0.0)
    c = jkr.jkr_constants(p)
    assert c.Fc == c.Ws == c.v_stick == c.alpha_s == 0.0
    a = np.geomspace(1e-7, 1e-5, 20)
    assert np.allclose(jkr.force(p, a), jkr.hertz_force(p, jkr.approach(p, a)), rtol=1e-14)  # 8.94
    assert jkr.contact_time(p, 0.3) == pytest.approx(jkr.hertz_contact_time(p, 0.3), rel=1e-12)
    assert jkr.restitution(p, 0.3) == 1.0


def test_closed_form_restitution(silica_pair):
    vs = jkr.sticking_velocity(silica_pair)
    e = jkr.restitution(silica_pair, [0.5 * vs, vs, 2 * vs])
    assert e[0] == 0 and e[1] == 0 and e[2] == pytest.approx(np.sqrt(3) / 2, rel=1e-15)


@pytest.mark.parametrize("rule", ["alpha_s", "pull_off"])
@pytest.mark.parametrize("gamma", [0.0, 0.03, 3.0])
def test_vectorised_closed_forms_match_the_scipy_oracles(rule, gamma):
    """The maximum compression (Newton from the right) and the contact time (tanh–sinh on the
    smooth variable) of a whole sweep at once, against Brent's method and QUADPACK one by one,
    from just above v_s to 10⁶ v_s."""
    from dynamics.physics.scaling import impact_scales

    from . import oracles

    m = Material(E=7.2e10, nu=0.17, rho=2200.0)
    pair = Pair(Sphere(5e-6 if gamma < 1 else 1e-3, m), Sphere(5e-6, m), gamma=gamma)
    vs = jkr.sticking_velocity(pair, rule) or 1e-3
    v = vs * np.concatenate([[1 + 1e-6, 1.0001, 1.001, 1.01, 1.1], np.geomspace(1.2, 1e6, 25)])
    sc = impact_scales(pair.R_eff, pair.E_eff, pair.m_eff, pair.gamma, v)
    s_max = jkr.max_compression_s(sc.kappa, v / sc.V)
    reference = [oracles.max_compression_s(k, x) for k, x in zip(sc.kappa, v / sc.V)]
    assert np.allclose(s_max, reference, rtol=1e-15, atol=0)
    t = jkr.contact_time(pair, v, rule)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # QUADPACK's roundoff notes just above v_s
        quad = np.array([oracles.contact_time(pair, x, rule) for x in v])
    assert np.allclose(t, quad, rtol=1e-10, atol=0)
    assert jkr.contact_time(pair, v[3], rule) == pytest.approx(t[3], rel=1e-14)  # a scalar: a float
    if gamma > 0:
        assert np.isinf(jkr.contact_time(pair, np.array([0.5 * vs, 0.99 * vs]), rule)).all()


def test_the_divided_difference_of_the_potential_is_the_plain_one_away_from_the_diagonal():
    """jkr._potential_drop_over_gap (which the contact-time quadrature and its scipy oracle share)
    against (Ũ(b) − Ũ(s))/(b − s) evaluated directly where that has no cancellation."""
    rng = np.random.default_rng(7)
    s, b, k = rng.uniform(0.1, 3.0, 200), rng.uniform(0.1, 3.0, 200), rng.uniform(0.0, 1.0, 200)
    far = np.abs(b - s) > 0.3
    direct = (branch.potential(b, k) - branch.potential(s, k)) / (b - s)
    assert np.allclose(jkr._potential_drop_over_gap(s, b, k)[far], direct[far], rtol=1e-11, atol=0)
