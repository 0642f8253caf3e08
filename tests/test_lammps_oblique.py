"""LAMMPS's pair_style granular oblique impact beside ours (dynamics.peers.lammps_oblique).

Measured (default silica pair, v = 3·v_s (pull_off), spins ω = (0.2, −0.1)·v/R, twist ϖ1 =
0.3·v/R, μ_s = 0.3, onset at 8 points of a step, N = 100, 200, 400 steps per contact, 60°): the
largest errors fall at first order in dt, log2 ratios 0.95–1.25; at N = 400 |Δe_n| = 4.3e-3,
|Δe_t| = 2.5e-3 (linear_history), 1.4e-3 (mindlin), 1.1e-3 (mindlin_rescale). Marshall's
twisting does not converge: LAMMPS's stiffness is ½·k_t·a² (k_t in Pa for Mindlin), ours
Marshall's ½·k_t·a³, and LAMMPS takes 1.15e-2·v/R more twist out at every step.
Each convergence test compiles one oblique program (30–120 s on a 2-core machine).
"""

import math

import pytest

pytest.importorskip("lammps")

from dynamics.bench.benchmark import default_pair
from dynamics.peers import lammps_oblique as lo
from dynamics.peers import lammps_reference
from dynamics.physics import jkr
from dynamics.physics.bodies import Material, Pair, Sphere
from dynamics.physics.oblique_impact import Approach, rolling, tangential, twisting

from .conftest import SILICA, STEEL

if lammps_reference.available():
    pytest.skip(f"LAMMPS cannot run here: {lammps_reference.available()}", allow_module_level=True)

pytestmark = pytest.mark.slow  # LAMMPS runs and a compiled oblique program per test

PAIR = default_pair()
R = PAIR.body1.radius
V = 3.0 * float(jkr.sticking_velocity(PAIR, "pull_off"))
SPIN = (0.2 * V / R, -0.1 * V / R)
TWIST = (0.3 * V / R, 0.0)
MU = 0.3
HERTZ = Pair(Sphere(5e-6, SILICA), Sphere(5e-6, SILICA), gamma=0.0)


def _first_order(errors: list[float]) -> bool:
    return all(0.85 <= math.log2(a / b) <= 1.35 for a, b in zip(errors, errors[1:]))


@pytest.mark.parametrize(
    "models, de_t_400",
    [
        (lo.Models("linear_history", tangential("linear_history", k_t=3000.0, mu_s=MU)), 2.52e-3),
        (lo.Models("mindlin_rescale", tangential("mindlin_rescale", mu_s=MU)), 1.13e-3),
    ],
    ids=["linear_history", "mindlin_rescale"],
)
def test_tangential_models_converge_at_first_order(models, de_t_400):
    (c,) = lo.check_impacts(PAIR, V, [60.0], models, spin=SPIN, twist=TWIST, N=100)
    assert c.ours.status == "ok"
    for which in ("de_n", "de_t", "dspin"):
        assert _first_order([getattr(r, which) for r in c.rows]), (which, c.orders(which))
    assert c.rows[-1].de_n == pytest.approx(4.3e-3, rel=0.1)  # Δe_n·N ≈ 1.7: the onset jump
    assert c.rows[-1].de_t == pytest.approx(de_t_400, rel=0.25)


def test_mindlin_rolling_converge_and_marshall_twisting_does_not():
    models = lo.Models(
        "mindlin + sds + marshall",
        tangential("mindlin", mu_s=MU),
        rolling(k_roll=1000.0, gamma_roll=2e-7, mu_roll=0.05),
        twisting("marshall"),
    )
    (c,) = lo.check_impacts(PAIR, V, [60.0], models, spin=SPIN, twist=TWIST, N=100)
    for which in ("de_n", "de_t"):
        assert _first_order([getattr(r, which) for r in c.rows]), (which, c.orders(which))
    for spin in ("spin1", "spin2"):  # tangential and rolling torques
        assert _first_order([r.dspins[spin] for r in c.rows]), spin
    twist = [r.dspins["twist1"] for r in c.rows]
    # LAMMPS's twisting spring is 1/a ≈ 2e7 times ours: the twist error does not fall with dt
    assert min(twist) > 5e-3 and max(twist) / min(twist) < 1.1, twist
    assert c.ours.velocities["twist1"] / TWIST[0] > 0.99  # ours: Marshall's spring barely acts


def test_marshall_twisting_stiffness_is_the_unscaled_tangential_k():
    """LAMMPS's k_w from the torque after one step in stick: ½·k·a² with k = get_k()."""
    for models, k in (
        (
            lo.Models("m", tangential("mindlin", mu_s=MU), None, twisting("marshall")),
            8 * PAIR.G_eff,
        ),
        (
            lo.Models("l", tangential("linear_history", k_t=3000.0, mu_s=MU), None, twisting()),
            3000.0,
        ),
    ):
        rate, dt = 100.0, 1e-12
        torque, a = lo.twisting_torque(PAIR, models, 1e-9, rate, dt)
        assert -torque / (rate * dt) == pytest.approx(0.5 * k * a * a, rel=1e-9)
    # for Mindlin, Marshall's (and ours) ½·k_t·a·a² is a times that: 6.8e-8 here
    assert a < 1e-7


def test_mindlin_null_for_two_mixed_types_is_not_8G():
    """LAMMPS mixes jkr's E into E* first, then Mindlin's NULL takes 8·mix_stiffnessG(E*, E*,
    ν̄, ν̄) = 2E*/((2 − ν̄)(1 + ν̄)), ν̄ = sqrt(ν1·ν2): 0.515·8G* for silica."""
    mindlin = lo.Models("mindlin", tangential("mindlin", mu_s=MU))
    approach = Approach(V, 30.0, SPIN, TWIST)
    dt = 5.78e-8 / 400
    for pair in (PAIR, Pair(Sphere(5e-6, SILICA), Sphere(5e-6, STEEL), gamma=0.03)):
        k_lammps = lo.lammps_mindlin_null_k(pair)
        nu = math.sqrt(pair.body1.material.nu * pair.body2.material.nu)
        assert k_lammps == pytest.approx(2.0 * pair.E_eff / ((2.0 - nu) * (1.0 + nu)), rel=1e-15)
        as_lammps = lo.Models("k", tangential("mindlin", k_t=k_lammps, mu_s=MU))
        null = lo.lammps_oblique(
            pair, approach, dt, lo.coefficient_lines(pair, mindlin, k_t_null=True), phase=0.5
        )
        same = lo.lammps_oblique(
            pair, approach, dt, lo.coefficient_lines(pair, as_lammps), phase=0.5
        )
        ours = lo.lammps_oblique(pair, approach, dt, lo.coefficient_lines(pair, mindlin), phase=0.5)
        assert null.e_t == pytest.approx(same.e_t, rel=1e-12, abs=1e-14)
        # e_t with 8G* and with LAMMPS's NULL: silica 0.236 and −0.902, steel–silica −0.31, −0.64
        assert abs(null.e_t - ours.e_t) > 0.3
    # one pair_coeff * * line (no mixing): NULL is 8G*
    line = lo.coefficient_lines(PAIR, mindlin, k_t_null=True)[0].replace("1 1", "* *", 1)
    star = lo.lammps_oblique(PAIR, approach, dt, [line], phase=0.5)
    ours = lo.lammps_oblique(PAIR, approach, dt, lo.coefficient_lines(PAIR, mindlin), phase=0.5)
    assert star.e_t == pytest.approx(ours.e_t, rel=1e-12)


@pytest.mark.parametrize("model", ["linear_history", "mindlin", "mindlin_rescale"])
def test_grazing_loses_energy_as_the_turning_line_of_centres_says(model):
    """No energy gain at grazing in pair granular (cf. LAMMPS PR 5007, fix wall/gran). In gross
    sliding LAMMPS is the exact two-body motion, whose line of centres turns (the sliding
    reference, scipy), not this project's fixed-normal model: at 89° their frictional losses
    differ by 17 %."""
    coefficients = {"k_t": 3000.0} if model == "linear_history" else {}
    models = lo.Models(model, tangential(model, mu_s=MU, **coefficients))
    lines = lo.coefficient_lines(HERTZ, models)
    for angle in (85.0, 89.0):
        approach = Approach(1.0, angle)
        t_c = float(jkr.contact_time(HERTZ, approach.normal_speed, "pull_off"))
        run = lo.lammps_oblique(HERTZ, approach, t_c / 400, lines, phase=0.5, max_steps=10**4)
        ratio = run.KE_out / run.KE_in
        turning = lo.sliding_reference(HERTZ, 1.0, angle, MU, lever="R-delta/2")
        fixed = lo.sliding_reference(HERTZ, 1.0, angle, MU, fixed_normal=True)
        assert ratio < 1.0
        assert ratio == pytest.approx(turning, abs=2e-6)
        assert ratio - fixed > 2e-3  # 2.2e-3 at 85°, 3.5e-3 at 89° of KE_in


def test_sliding_reference_fixed_normal_is_the_rigid_body_result():
    """The fixed-normal sliding reference against Maw, Barber & Fawcett's gross-sliding result
    for two equal solid spheres (e_n = 1): J_t = μ·J_n, J_n = 2·m*·v_n."""
    th = math.radians(89.0)
    v_n, u_t = math.cos(th), math.sin(th)
    ms, m = HERTZ.m_eff, HERTZ.body1.effective_mass
    J = MU * 2.0 * ms * v_n
    w = R * J / (0.4 * m * R * R)  # each sphere's spin change
    ke_out = 0.5 * ms * (v_n**2 + (u_t - J / ms) ** 2) + 2 * 0.5 * 0.4 * m * R * R * w * w
    fixed = lo.sliding_reference(HERTZ, 1.0, 89.0, MU, fixed_normal=True)
    assert fixed == pytest.approx(ke_out / (0.5 * ms), rel=1e-10)


def test_steel_material_is_mixed_by_lammps_as_ours():
    """A sanity check on the lines: two atom types of different materials give LAMMPS's jkr the
    E* and γ of Pair (lammps_reference's force check, here through the oblique setup)."""
    pair = Pair(Sphere(3e-6, STEEL), Sphere(8e-6, Material(E=7.2e10, nu=0.17, rho=2200.0)), 0.05)
    models = lo.Models("mindlin", tangential("mindlin", mu_s=MU))
    approach = Approach(2.0 * float(jkr.sticking_velocity(pair, "pull_off")), 0.0)
    t_c = float(jkr.contact_time(pair, approach.v, "pull_off"))
    run = lo.lammps_oblique(pair, approach, t_c / 2000, lo.coefficient_lines(pair, models))
    assert run.e_n == pytest.approx(float(jkr.restitution(pair, approach.v, "pull_off")), abs=2e-3)
    assert run.spins["spin1"] == 0.0 and run.rotation == 0.0  # head on: nothing tangential


def test_the_command_line_refuses_what_the_oblique_check_cannot_take_before_any_work(capsys):
    """`jkr-impact lammps LINE --angle A`: damping, a tangential model this project does not
    integrate, a missing tangential model and an angle out of range are errors (exit 2) before
    LAMMPS or a program starts."""
    from dynamics import cli

    base = "pair_coeff * * jkr 7.2e10 0 0.17 0.03 damping velocity"
    cases = [
        (base.replace(" 0 0.17", " 5 0.17") + " tangential mindlin NULL 0 0.3", "30", "eta_n = 5"),
        (base + " tangential linear_nohistory 0 0.3", "30", "integrates"),
        (base, "30", "needs a tangential model"),
        (base + " tangential mindlin NULL 0 0.3", "90", "angle = 90"),
    ]
    for line, angle, named in cases:
        argv = ["lammps", line, "--radius", "5e-6", "--density", "2200", "--angle", angle]
        assert cli.main(argv) == 2
        assert named in capsys.readouterr().err
