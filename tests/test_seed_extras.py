"""The rest of the seed: Hamaker (8.90–8.93, Table 8.2), DMT and the transition parameter
(8.111–8.113), Savkoor–Briggs oblique contact (8.123–8.131), displacements (8.99–8.101)."""

import math
import warnings

import numpy as np
import pytest
from scipy import integrate, optimize

from dynamics import cli
from dynamics.app.scene import default_scene_text, parse_scene
from dynamics.physics import hamaker, jkr, materials, oblique, regime
from dynamics.physics.bodies import Material, Pair, Sphere, Wall
from dynamics.physics.validation import InputError
from dynamics.simulation.impact import simulate_impact

from .conftest import SILICA, STEEL

# Values typed from the seed's Table 8.2 (units 1e-20 J): (material, against, medium, value)
PRINTED = [
    ("BaTiO3", "silica", "vacuum", 10.10),
    ("BaTiO3", "mica", "vacuum", 21.40),
    ("Diamond", "silicon_nitride", "vacuum", 22.00),
    ("KCl", "alumina", "water", 0.51),
    ("PbS", "mica", "water", 0.03),
    ("6H–SiC", "silica", "vacuum", 12.60),
    ("β-Si3N4", "alumina", "water", 4.43),
    ("SiO2", "silica", "water", 0.63),
    ("3Y–ZrO2", "mica", "water", 2.89),
    ("ZnS", "silicon_nitride", "water", 4.56),
    ("MgF2", "alumina", "water", 0.69),
    ("Mica", "mica", "vacuum", 9.86),
]


@pytest.mark.parametrize("material, against, medium, value", PRINTED)
def test_table_8_2_lookups_match_the_printed_values(material, against, medium, value):
    assert hamaker.hamaker(material, against, medium) == pytest.approx(value * 1e-20, rel=1e-12)


def test_table_has_22_materials_and_accepts_plain_spellings():
    assert len(hamaker.materials()) == 22
    assert hamaker.hamaker("6H-SiC", "Silica Nitride") == hamaker.hamaker(
        "6H–SiC", "silicon_nitride"
    )
    assert (
        hamaker.hamaker("beta-Si3N4")
        == hamaker.hamaker("β-Si3N4")
        == pytest.approx(10.80e-20, rel=1e-14)
    )
    assert hamaker.hamaker("3y-zro2", "silicon nitride", "water") == pytest.approx(
        5.89e-20, rel=1e-14
    )


@pytest.mark.parametrize(
    "args, match",
    [
        (("Unobtainium",), "known: BaTiO3"),
        (("SiO2", "gold"), "against"),
        (("SiO2", "silica", "oil"), "medium"),
    ],
)
def test_unknown_names_are_rejected_with_the_known_ones(args, match):
    with pytest.raises(InputError, match=match):
        hamaker.hamaker(*args)


def test_hamaker_law_and_its_cut_off():
    A, R = 6.5e-20, 1e-6
    s = np.geomspace(1.01 * hamaker.CUTOFF, 1e-7, 30)
    assert np.allclose(hamaker.interaction_energy(A, R, s), -A * R / (6 * s), rtol=1e-15)
    h = 1e-6 * s
    dW = (hamaker.interaction_energy(A, R, s + h) - hamaker.interaction_energy(A, R, s - h)) / (
        2 * h
    )
    assert np.allclose(hamaker.interaction_force(A, R, s), -dW, rtol=1e-8)  # F = -dW/ds (8.93)
    with pytest.raises(InputError, match="below the cut-off separation 1.65e-10"):
        hamaker.interaction_force(A, R, 1e-10)


def test_8_113_is_the_work_of_adhesion_of_lennard_jones_surfaces():
    """A/(16·pi·s0²) is the depth of −A/(12·pi·z²)·[1 − (s0/z)⁶/4], found here by minimisation."""
    A, s0 = 7.59e-20, 1.65e-10
    plate = lambda z: -A / (12 * math.pi * z**2) * (1 - (s0 / z) ** 6 / 4)
    best = optimize.minimize_scalar(
        plate, bounds=(0.5 * s0, 3 * s0), method="bounded", options={"xatol": 1e-16}
    )
    assert best.x == pytest.approx(s0, rel=1e-6)
    assert -best.fun == pytest.approx(hamaker.work_of_adhesion(A, s0), rel=1e-10)
    assert hamaker.surface_energy(A, s0) == pytest.approx(
        hamaker.work_of_adhesion(A, s0) / 2, rel=1e-15
    )


def test_scene_takes_gamma_from_the_hamaker_table():
    text = default_scene_text().replace(
        "gamma = 0.03",
        'hamaker = { material = "SiO2", against = "silica", medium = "water" }\n'
        "equilibrium_separation = 2e-10",
    )
    pair = parse_scene(text).pair
    assert (
        pair.gamma == pytest.approx(0.63e-20 / (32 * math.pi * 4e-20), rel=1e-12)
        and pair.s0 == 2e-10
    )
    bad = default_scene_text().replace("gamma = 0.03", 'hamaker = { material = "Gold" }')
    with pytest.raises(InputError, match=r"contact\.hamaker: .*not in Table 8.2"):
        parse_scene(bad)


def test_dmt_pull_off_is_four_thirds_of_jkr(silica_pair):
    assert regime.dmt_pull_off_force(silica_pair) / jkr.pull_off_force(
        silica_pair
    ) == pytest.approx(4 / 3, rel=1e-15)


def test_transition_parameter_regimes_at_the_extremes():
    soft_large = Pair(
        Sphere(1e-2, Material(1e6, 0.49, 1000)), Wall(Material(1e6, 0.49, 1000)), gamma=0.05
    )
    hard_small = Pair(
        Sphere(1e-8, Material(1e12, 0.1, 3500)), Wall(Material(1e12, 0.1, 3500)), gamma=1e-3
    )
    assert regime.regime(soft_large) == "JKR" and regime.tabor_parameter(soft_large) > 1e3
    assert regime.regime(hard_small) == "DMT" and regime.tabor_parameter(hard_small) < 1e-2
    assert regime.regime(Pair(Sphere(1e-6, SILICA), Wall(STEEL), gamma=0.0)) == "Hertz"
    for p in (soft_large, hard_small):
        assert regime.transition_parameter(p) == pytest.approx(
            32 / (3 * math.pi) * (regime.tabor_parameter(p) ** 3 / math.pi) ** (1 / 3)
        )
    with pytest.warns(regime.DMTRegimeWarning, match="DMT regime"):
        r = simulate_impact(hard_small, 2 * jkr.sticking_velocity(hard_small))
    assert r.regime == "DMT" and r.zeta == pytest.approx(regime.transition_parameter(hard_small))


def test_savkoor_briggs_without_tangential_force_is_jkr(silica_pair):
    c = jkr.jkr_constants(silica_pair)
    for Fn in (-c.Fc, -0.5 * c.Fc, 0.0, 4 * c.Fc):
        o = oblique.savkoor_briggs(silica_pair, Fn, 0.0)
        assert o.equilibrium and o.contact_radius == pytest.approx(
            float(jkr.contact_radius_from_force(silica_pair, Fn)), rel=1e-12
        )


def test_savkoor_briggs_equilibrium_is_a_stable_stationary_point_of_the_energy(silica_pair):
    c = jkr.jkr_constants(silica_pair)
    for Fn, frac in ((0.0, 0.5), (2 * c.Fc, 0.9), (-0.5 * c.Fc, 0.3)):
        Ft = frac * oblique.critical_tangential_force(silica_pair, Fn)
        a = oblique.savkoor_briggs(silica_pair, Fn, Ft).contact_radius
        U = lambda x: oblique.potential_energy(silica_pair, x, Fn, Ft)
        h = 1e-5 * a
        dU = (U(a + h) - U(a - h)) / (2 * h)
        d2U = (U(a + h) - 2 * U(a) + U(a - h)) / h**2
        scale = c.Fc * abs(c.alpha_s) / c.a0
        assert abs(dU) < 1e-6 * scale and d2U > 0


def test_the_contact_shrinks_to_the_smallest_radius_at_the_critical_force(silica_pair):
    c = jkr.jkr_constants(silica_pair)
    Fn = c.Fc
    Ft_crit = oblique.critical_tangential_force(silica_pair, Fn)
    assert Ft_crit == pytest.approx(
        4 * math.sqrt(silica_pair.G_eff / silica_pair.E_eff * (Fn * c.Fc + c.Fc**2)), rel=1e-15
    )
    radii = [
        oblique.savkoor_briggs(silica_pair, Fn, f * Ft_crit).contact_radius
        for f in (0, 0.5, 0.9, 1.0)
    ]
    assert all(x > y for x, y in zip(radii, radii[1:]))
    assert radii[-1] == pytest.approx(oblique.smallest_contact_radius(silica_pair, Fn), rel=1e-12)
    beyond = oblique.savkoor_briggs(silica_pair, Fn, 1.01 * Ft_crit)
    assert not beyond.equilibrium and "peels off" in beyond.message
    assert beyond.contact_radius == 0.0 and all(
        math.isfinite(getattr(beyond, k)) for k in ("hertz_force", "critical_tangential_force")
    )


def test_no_slip_traction_integrates_to_the_tangential_force():
    Ft, a = 2e-6, 3e-8
    total, _ = integrate.quad(
        lambda th: (
            2
            * math.pi
            * a
            * math.sin(th)
            * oblique.traction(Ft, a, a * math.sin(th))
            * a
            * math.cos(th)
        ),
        0,
        math.pi / 2 * (1 - 1e-12),
        epsrel=1e-12,
    )
    assert total == pytest.approx(Ft, rel=1e-9)


def test_displacements_add_up_to_the_approach_at_every_radius():
    pair = Pair(Sphere(5e-6, SILICA), Sphere(8e-6, STEEL), gamma=0.05)
    c = jkr.jkr_constants(pair)
    for a in (c.a_s, c.a0, 3 * c.a0):
        r = np.linspace(0, a, 11)
        total = (
            jkr.surface_displacement(pair, a, r, 1)
            + jkr.surface_displacement(pair, a, r, 2)
            + r**2 / (2 * pair.R_eff)
        )
        assert np.allclose(total, jkr.approach(pair, a), rtol=1e-12, atol=1e-15 * abs(c.alpha_s))


def test_material_library():
    assert (
        materials.material("Silica").E == 72e9
        and materials.material("stainless steel").rho == 8000.0
    )
    with pytest.raises(InputError, match="known: alumina"):
        materials.material("kryptonite")
    text = default_scene_text().replace(
        '[body2]\nradius = 5e-6\nmaterial = "silica"', '[body2]\nwall = true\nmaterial = "steel"'
    )
    assert parse_scene(text).pair.body2.material.E == 200e9


def test_seed_figures_from_the_cli(tmp_path, capsys):
    assert cli.main(["figures", "--out", str(tmp_path)]) == 0
    for name in (
        "interaction_energy.png",
        "branch.png",
        "restitution_closed_form.png",
        "peeling.png",
        "pressure.png",
    ):
        assert (tmp_path / name).stat().st_size > 0


def test_no_warning_for_the_default_pair():
    with warnings.catch_warnings():
        warnings.simplefilter("error", regime.DMTRegimeWarning)
        simulate_impact(Pair(Sphere(5e-6, SILICA), Sphere(5e-6, SILICA), gamma=0.03), 0.1)
