"""LAMMPS's granular jkr model against the closed form with the pull_off separation rule.

Measured (default pair, v = 3·v_s, atoms starting just apart): LAMMPS's e_n error is first order
in the step, Δe_n·N = −1.020, −1.014, −1.014 at N = 100, 1000, 10000 steps per contact (the force
jumps at touching and at breaking, seen only at step ends). So at N = 2000 it is 5.1e-4; the
tolerance 1e-3 is twice that, and 60 times smaller than the gap to the alpha_s rule's e_n (0.062).
"""

import math

import pytest

pytest.importorskip("lammps")

from dynamics.bench.benchmark import default_pair
from dynamics.peers import lammps_reference as lmp
from dynamics.physics import branch, jkr
from dynamics.physics.bodies import Pair, Sphere

from .conftest import SILICA, STEEL

if lmp.available():
    pytest.skip(f"LAMMPS cannot run here: {lmp.available()}", allow_module_level=True)


pytestmark = pytest.mark.slow  # a LAMMPS run per test


def test_pulloff_distance_is_the_pull_off_rule():
    pair = default_pair()
    A = math.cbrt(math.pi * pair.gamma * pair.R_eff**2 / pair.E_eff)  # JKR scale, kappa = 1
    on_branch = -branch.approach(branch.point("pull_off", 1.0), 1.0) * A**2 / pair.R_eff
    assert lmp.pulloff_distance(pair) == pytest.approx(on_branch, rel=1e-12)
    assert lmp.pulloff_distance(pair) == pytest.approx(-jkr.jkr_constants(pair).alpha_c, rel=1e-12)
    alpha_s = -branch.approach(branch.point("alpha_s", 1.0), 1.0) * A**2 / pair.R_eff
    assert abs(lmp.pulloff_distance(pair) / alpha_s - 1) > 0.2  # not the end of the branch


@pytest.mark.parametrize(
    "pair", [default_pair(), Pair(Sphere(3e-6, STEEL), Sphere(8e-6, SILICA), gamma=0.05)]
)
def test_force_is_the_project_force_law(pair):
    for alpha in (1e-11, 1e-10, 1e-9, 1e-8):
        expected = float(jkr.force(pair, jkr.contact_radius(pair, alpha)))
        assert lmp.lammps_force(pair, alpha) == pytest.approx(expected, rel=1e-9)


def test_impact_matches_the_pull_off_closed_form():
    pair = default_pair()
    v = 3.0 * jkr.sticking_velocity(pair, "pull_off")
    e_pull, e_seed = (
        float(jkr.restitution(pair, v, "pull_off")),
        float(jkr.restitution(pair, v, "alpha_s")),
    )
    t_pull = jkr.contact_time(pair, v, "pull_off")
    e_n, t_c, steps = lmp.lammps_impact(pair, v, 2000, reference_time=t_pull)
    assert abs(e_n - e_pull) < 1e-3
    assert abs(e_n - e_seed) > 0.05
    assert t_c / t_pull - 1 == pytest.approx(0.0, abs=2e-4)  # measured 0.177/N: 8.9e-5 here
    assert steps == 2001  # one step of free flight, then the contact


def test_error_is_first_order_in_the_step():
    pair = default_pair()
    v = 3.0 * jkr.sticking_velocity(pair, "pull_off")
    e_pull, t_pull = (
        float(jkr.restitution(pair, v, "pull_off")),
        jkr.contact_time(pair, v, "pull_off"),
    )
    errors = [
        abs(lmp.lammps_impact(pair, v, n, reference_time=t_pull)[0] - e_pull)
        for n in (500, 1000, 2000)
    ]
    assert 1.9 < errors[0] / errors[1] < 2.1 and 1.9 < errors[1] / errors[2] < 2.1


def test_slow_impact_sticks():
    pair = default_pair()
    e_n, t_c, _ = lmp.lammps_impact(pair, 0.9 * jkr.sticking_velocity(pair, "pull_off"), 100)
    assert e_n == 0.0 and t_c == math.inf


@pytest.mark.parametrize("model", ["velocity", "mass_velocity", "viscoelastic"])
def test_damped_lammps_converges_to_the_integrated_impact_at_first_order(model):
    """LAMMPS with each damping model that jkr allows converges to this project's damped e_n (the
    pull_off rule) at first order: the limit checks the mapping of eta_n (times m*, times the JKR
    contact radius for viscoelastic). The step is the damped contact time over N, so that the
    break falls at the same point of a step for every N (measured: Δe_n·N = −1.1054, −1.1045,
    −1.1040 at N = 500, 1000, 2000, ratios 2.0017, 2.0009, each model at beta = 0.1)."""
    from dynamics.physics.damping import Damping, eta_for_beta
    from dynamics.simulation.impact import simulate_impact

    pair = default_pair()
    v = 3.0 * jkr.sticking_velocity(pair, "pull_off")
    d = Damping(model, eta_for_beta(model, 0.1, pair.R_eff, pair.E_eff, pair.m_eff, pair.gamma, v))
    exact = simulate_impact(pair, v, separation="pull_off", damping=d)
    assert exact.e_n < float(jkr.restitution(pair, v, "pull_off")) - 0.05  # the damping matters
    t_c = exact.contact_time
    errors = [
        lmp.lammps_impact(pair, v, n, reference_time=t_c, damping=d)[0] - exact.e_n
        for n in (500, 1000, 2000)
    ]
    assert abs(errors[-1]) < 1e-3
    assert 1.99 < errors[0] / errors[1] < 2.01 and 1.99 < errors[1] / errors[2] < 2.01


def test_the_lammps_check_command(capsys):
    import json

    from dynamics.cli import main

    line = (
        "pair_coeff * * jkr 7.2e10 5e13 0.17 0.03 damping viscoelastic "
        "tangential linear_nohistory 0 0"
    )
    spheres = ["--radius", "5e-6", "--density", "2200"]
    assert main(["lammps", line, *spheres, "--dt", "1e-9", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [row["dt"] for row in out["lammps"]] == [1e-9, 5e-10, 2.5e-10]
    worst = [max(abs(e - out["exact"]["e_n"]) for e in row["e_n"]) for row in out["lammps"]]
    assert worst[0] > worst[1] > worst[2]
    assert all(0.7 < o < 1.3 for o in out["orders"])  # measured 0.87, 0.94
    assert abs(out["exact"]["energy_residual"]) < 1e-9 * out["exact"]["energy_loss"]
    assert main(["lammps", line.replace("viscoelastic", "tsuji"), *spheres]) == 2
    assert "cohesive normal model" in capsys.readouterr().err
