import math

import pytest

from dynamics.physics.bodies import Material, Pair, Sphere, Wall
from dynamics.physics.validation import InputError

from .conftest import SILICA, STEEL


def test_effective_properties_of_two_spheres():
    a, b = Sphere(2e-6, SILICA), Sphere(6e-6, STEEL)
    p = Pair(a, b, gamma=0.1)
    assert p.R_eff == pytest.approx(1.5e-6, rel=1e-15)
    assert 1 / p.E_eff == pytest.approx((1 - 0.17**2) / 7.2e10 + (1 - 0.29**2) / 2.1e11, rel=1e-15)
    assert 1 / p.m_eff == pytest.approx(1 / a.effective_mass + 1 / b.effective_mass, rel=1e-15)
    G = lambda m: m.E / (2 * (1 + m.nu))
    assert 1 / p.G_eff == pytest.approx((2 - 0.17) / G(SILICA) + (2 - 0.29) / G(STEEL), rel=1e-15)
    assert a.effective_mass == pytest.approx(2200 * 4 / 3 * math.pi * 8e-18, rel=1e-15)
    assert p.work_of_adhesion == 0.2


def test_wall_has_no_curvature_and_infinite_mass():
    s = Sphere(3e-6, SILICA, mass=1e-12)
    p = Pair(s, Wall(STEEL), gamma=0.05)
    assert p.R_eff == 3e-6 and p.m_eff == 1e-12


def test_pair_from_work_of_adhesion_halves_it():
    s = Sphere(1e-6, SILICA)
    assert Pair.from_work_of_adhesion(s, s, 0.08).gamma == 0.04


@pytest.mark.parametrize(
    "build, field",
    [
        (lambda: Material(E=0.0, nu=0.3, rho=1000), "E"),
        (lambda: Material(E=-1e9, nu=0.3, rho=1000), "E"),
        (lambda: Material(E=1e9, nu=0.51, rho=1000), "nu"),
        (lambda: Material(E=1e9, nu=-1.0, rho=1000), "nu"),
        (lambda: Material(E=1e9, nu=0.3, rho=0.0), "rho"),
        (lambda: Material(E=float("nan"), nu=0.3, rho=1000), "E"),
        (lambda: Material(E=float("inf"), nu=0.3, rho=1000), "E"),
        (lambda: Sphere(0.0, SILICA), "radius"),
        (lambda: Sphere(-1e-6, SILICA), "radius"),
        (lambda: Sphere(1e-6, SILICA, mass=-1.0), "mass"),
        (lambda: Pair(Sphere(1e-6, SILICA), Sphere(1e-6, SILICA), gamma=-0.1), "gamma"),
        (lambda: Pair(Sphere(1e-6, SILICA), Sphere(1e-6, SILICA), gamma=float("nan")), "gamma"),
        (lambda: Pair(Wall(SILICA), Wall(STEEL), gamma=0.1), "walls"),
    ],
)
def test_bad_input_is_rejected_naming_the_field(build, field):
    with pytest.raises(InputError, match=field):
        build()


def test_error_message_gives_value_and_range():
    with pytest.raises(InputError) as info:
        Material(E=1e9, nu=0.7, rho=1000)
    assert "0.7" in str(info.value) and "(-1, 0.5]" in str(info.value)


def test_nu_one_half_is_allowed():
    assert Material(E=1e6, nu=0.5, rho=1000).nu == 0.5
