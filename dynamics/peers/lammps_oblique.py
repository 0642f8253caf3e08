r"""LAMMPS beside the oblique impact (issue 24, item 5): two spheres meeting at an angle with
spins, ``pair_style granular`` jkr with a tangential, rolling and twisting model, at the steps
dt, dt/2, dt/4 (dt = t_c/N), against :func:`dynamics.simulate_oblique_impact` with the same models
and coefficients.

The run (``units si``, ``atom_style sphere``, ``fix nve/sphere``, velocity Verlet at a fixed step):
the frame at touching is e_n = +x (from body 1, atom 1, towards body 2, atom 2), e_t = +y (the
centres' tangential relative velocity), e_z = +z; the centre of mass is at rest; the spins are
``omega`` = (ϖ_i, 0, ω_i): ϖ about e_n, ω about e_z (docs/oblique.md). The atoms start
``phase``·dt of free flight before touching, placed so that they touch with their centres on the x
axis: the contact forms within the first step and the impact angle is the one at touching.
A ``fix halt`` ends the run at the first step end past LAMMPS's pull-off distance, moving apart.

The conventions mapped (src/GRANULAR: granular_model.cpp, gran_sub_mod_tangential.cpp,
gran_sub_mod_rolling*, gran_sub_mod_twisting*, gran_sub_mod_damping.cpp):

* LAMMPS's normal ``nx`` points from j to i (atom 2 to atom 1), ours from body 1 to body 2; its
  relative velocities ``vtr = vt − (R_i·ω_i + R_j·ω_j) × nx`` and ``vrl = R*·(ω_i − ω_j) × nx``
  are then our v_s·e_t and −v_r·e_t; nothing is converted by hand: the velocities and spins after
  are read from the atoms and projected on the fixed frame (e_n, e_t, e_z) of touching.
* jkr's ``cohesion`` is our γ (:mod:`.lammps_reference`); the critical force Fncrit = |Fne + 2·Fc|
  is ours.
* Damping: model ``velocity`` with η_n = 0, so no normal damping, and then no tangential damping
  either (LAMMPS's tangential dashpot is x_γ,t·damp_prefactor, zero here), as ours; rolling
  ``sds``'s own γ_roll acts in both.
* Mindlin's k_t: written out as our 8G* (LAMMPS's NULL is not that: :func:`lammps_mindlin_null_k`).
* Marshall's twisting: LAMMPS's stiffness ½·k·a² takes the tangential model's ``get_k()``, for
  Mindlin k_t in Pa, where ours (Marshall 2009, eq. 32) is ½·k_t·a³: the twisting check with
  Mindlin is expected not to converge to ours; with ``linear_history`` both are ½·k_t·a².

What differs by construction and is not converted: LAMMPS's line of centres turns with the motion
(and its histories are turned with it), ours is held fixed (docs/oblique.md, Motion); its torque
lever arm is R_i − δ/2 where ours is R_i. Both are of the order of the overlap strain (δ/R, and the
turn u_t·t_c/(R1 + R2), :attr:`LammpsImpact.rotation`), so LAMMPS converges to ours only down to a
floor of that order, measured here by Richardson extrapolation (:meth:`ImpactCheck.limit`); it
grows with the strain (∝ v^0.8 for Hertz) and, for e_n and the energy, with tan θ: in gross sliding
at 89° LAMMPS's frictional loss is 17 % below ours, and :func:`sliding_reference` (the exact
two-body geometry, scipy) gives LAMMPS's to 6 digits. A sphere on a wall has a fixed normal exactly.

Accuracy: as head on, the normal force jumps on touching and at the break and LAMMPS sees them
only at step ends, and a stick–slip switch is seen only at a step end too: its errors fall as dt
(first order). Each step is run with the onset at ``phases`` points of a step and the largest error
over them is the one reported, as in :mod:`.lammps_check`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..physics import contact, jkr
from ..physics import validation as check
from ..physics.bodies import Pair, Sphere
from ..physics.contact.friction import FrictionModel
from ..physics.oblique_impact import SOLID_SPHERE, Approach, Friction
from . import lammps_reference
from .lammps_check import pair_and_speed
from .lammps_coeff import parse

#: The time steps run: t_c/N and these fractions of it.
REFINEMENTS = (1, 2, 4)
#: Onsets of contact spread evenly over one step, at which each step is run.
PHASES = 8
#: How many contact times a run may last before the pair is taken as stuck.
MAX_CONTACT_TIMES = 20


def lammps_mindlin_null_k(pair: Pair) -> float:
    """LAMMPS's Mindlin k_t [Pa] for ``NULL`` when it mixes two atom types (this module's setup:
    each sphere its own type): GranSubModTangentialMindlin::coeffs_to_local takes
    8·mix_stiffnessG(Emod, Emod, ν, ν) with the normal model's Emod and ν, which after mixing jkr
    are already E* (mix_stiffnessE) and sqrt(ν1·ν2) (mix_geom), not a Young's modulus and a
    Poisson's ratio: k_t = 2E*/((2 − ν̄)(1 + ν̄)), ν̄ = sqrt(ν1·ν2), where 8G* is meant (for
    equal materials 1/(2(1 − ν²)) of it: 0.515 for silica). One ``pair_coeff * *`` line, which
    LAMMPS does not mix, gives 8G*."""
    b1, b2 = _spheres(pair)
    nu = math.sqrt(b1.material.nu * b2.material.nu)
    return 2.0 * pair.E_eff / ((2.0 - nu) * (1.0 + nu))


@dataclass(frozen=True)
class Models:
    """One set of frictional sub-models, LAMMPS's and ours alike: ``tangential`` (required by
    LAMMPS whenever rolling or twisting is given), ``rolling``, ``twisting`` (None: off)."""

    label: str
    tangential: Friction
    rolling: Friction | None = None
    twisting: Friction | None = None

    def options(self) -> dict:
        """The keyword arguments of :func:`dynamics.simulate_oblique_impacts`."""
        return {"tangential": self.tangential, "rolling": self.rolling, "twisting": self.twisting}


def _spheres(pair: Pair) -> tuple[Sphere, Sphere]:
    return lammps_reference._spheres(pair)


def model_words(pair: Pair, models: Models, *, k_t_null: bool = False) -> str:
    """LAMMPS's sub-model words after ``damping velocity 0``: ``tangential <model> k_t x_γ,t μ_s``,
    then ``rolling sds k γ μ`` and ``twisting marshall`` or ``sds k γ μ`` as given. Mindlin's k_t
    is written out as ours (8G* unless given) unless ``k_t_null``, which writes NULL."""
    t = models.tangential
    c = t.coefficients
    if t.model in ("mindlin", "mindlin_rescale"):
        k = "NULL" if k_t_null else repr(float(c.get("k_t", 8.0 * pair.G_eff)))
    else:
        k = repr(float(c["k_t"]))
    words = [f"tangential {t.model} {k} {float(c['x_gamma_t'])!r} {float(c['mu_s'])!r}"]
    if models.rolling is not None:
        r = models.rolling.coefficients
        words.append(
            f"rolling {models.rolling.model} {float(r['k_roll'])!r} {float(r['gamma_roll'])!r} "
            f"{float(r['mu_roll'])!r}"
        )
    if models.twisting is not None:
        w = models.twisting
        if w.model == "marshall":
            words.append("twisting marshall")
        else:
            c = w.coefficients
            words.append(
                f"twisting {w.model} {float(c['k_twist'])!r} {float(c['gamma_twist'])!r} "
                f"{float(c['mu_twist'])!r}"
            )
    return " ".join(words)


def coefficient_lines(pair: Pair, models: Models, *, k_t_null: bool = False) -> list[str]:
    """The pair_coeff lines of the two spheres' atom types (each its own material; LAMMPS mixes
    1-2): jkr E η_n ν γ with ``damping velocity`` and η_n = 0, then :func:`model_words`. A Hertz
    pair (γ = 0) takes ``hertz/material`` (jkr's pull-off is then zero anyway)."""
    words = model_words(pair, models, k_t_null=k_t_null)
    normal = "jkr" if pair.gamma > 0.0 else "hertz/material"
    lines = []
    for i, b in enumerate(_spheres(pair), start=1):
        coh = f" {pair.gamma!r}" if pair.gamma > 0.0 else ""
        lines.append(
            f"pair_coeff {i} {i} {normal} {b.material.E!r} 0.0 {b.material.nu!r}{coh} "
            f"damping velocity {words}"
        )
    return lines


@dataclass(frozen=True)
class LammpsImpact:
    """One oblique impact in LAMMPS (SI; frame of touching): ``e_n`` = v_n,out/v_n,in; ``e_t`` =
    −v_s,out/v_s,in (v_s = u_t + R1·ω1 + R2·ω2, the contact point's slip); ``spins`` (spin1, spin2
    about e_z; twist1, twist2 about e_n) after; ``KE_in``, ``KE_out`` the translational and
    rotational kinetic energy (centre-of-mass frame) before and after; ``rotation`` [rad] the
    angle the line of centres turned through from touching to the last step in contact; ``steps``
    run; ``stuck``: not separated within the steps allowed (the other fields then NaN)."""

    e_n: float
    e_t: float
    v_slip_out: float
    spins: dict[str, float]
    KE_in: float
    KE_out: float
    rotation: float
    steps: int
    stuck: bool
    relative_velocity: tuple[float, float, float] = (math.nan,) * 3
    omega: tuple[tuple[float, float, float], ...] = ()
    slip_in: float = math.nan
    normal_in: float = math.nan
    radii: tuple[float, float] = (math.nan, math.nan)

    def in_frame(self, angle: float) -> tuple[float, float]:
        """(e_n, e_t) measured in the frame of touching turned by ``angle`` [rad] about e_z (e.g.
        :attr:`rotation`/2, the mean line of centres of LAMMPS's contact)."""
        c, s = math.cos(angle), math.sin(angle)
        vx, vy, _ = self.relative_velocity
        normal, tang = c * vx + s * vy, -s * vx + c * vy
        slip = tang + self.radii[0] * self.omega[0][2] + self.radii[1] * self.omega[1][2]
        return -normal / self.normal_in, -slip / self.slip_in


def _kinetic(masses, inertias, v: np.ndarray, omega: np.ndarray) -> float:
    return float(
        sum(
            0.5 * m * float(v[i] @ v[i]) + 0.5 * inertia * float(omega[i] @ omega[i])
            for i, (m, inertia) in enumerate(zip(masses, inertias))
        )
    )


def lammps_oblique(
    pair: Pair,
    approach: Approach,
    dt: float,
    coefficients: list[str],
    *,
    phase: float = 1e-3,
    max_steps: int = 10**6,
) -> LammpsImpact:
    """One oblique impact of two spheres in LAMMPS at step ``dt`` [s] with the pair_coeff lines
    ``coefficients`` (:func:`coefficient_lines`): the atoms touch ``phase``·dt (0 < phase < 1)
    after the start, with the relative velocity and spins of ``approach``."""
    b1, b2 = _spheres(pair)
    dt = check.real("dt", dt, low=0.0)
    phase = check.real("phase", phase, low=0.0, high=1.0, high_open=True)
    m1, m2 = b1.effective_mass, b2.effective_mass
    R1, R2 = b1.radius, b2.radius
    u = np.array([approach.normal_speed, approach.tangential_speed, 0.0])  # v1 − v2
    vel = [u * m2 / (m1 + m2), -u * m1 / (m1 + m2)]
    tau = phase * dt
    pos = [np.array([-R1, 0.0, 0.0]) - vel[0] * tau, np.array([R2, 0.0, 0.0]) - vel[1] * tau]
    (w1, w2), (t1, t2) = approach.spin, approach.twist
    omega = [np.array([t1, 0.0, w1]), np.array([t2, 0.0, w2])]
    box = 4.0 * (R1 + R2) + 2.0 * float(np.linalg.norm(u)) * max_steps * dt
    box = min(box, 1e3 * (R1 + R2))
    lines = [
        *_box(box),
    ]
    for i, x in enumerate(pos, start=1):
        lines.append(f"create_atoms {i} single {float(x[0])!r} {float(x[1])!r} {float(x[2])!r}")
    lines.append("pair_style granular")
    for i, (b, v, w) in enumerate(zip((b1, b2), vel, omega), start=1):
        rho = b.effective_mass / (4.0 / 3.0 * math.pi * b.radius**3)
        lines.append(
            f"set atom {i} diameter {2.0 * b.radius!r} density {rho!r} "
            + "vx {!r} vy {!r} vz {!r} omega {!r} {!r} {!r}".format(*(float(c) for c in (*v, *w)))
        )
    d_off = R1 + R2 + (lammps_reference.pulloff_distance(pair) if pair.gamma > 0.0 else 0.0)
    lines += coefficients
    lines += [
        f"neighbor {0.1 * min(R1, R2)!r} bin",
        "neigh_modify delay 0 every 1 check yes",
        "fix integrate all nve/sphere",
        f"timestep {dt!r}",
        "thermo 0",
        "variable dx equal x[2]-x[1]",
        "variable dy equal y[2]-y[1]",
        "variable dvx equal vx[2]-vx[1]",
        "variable dvy equal vy[2]-vy[1]",
        f'variable apart equal "(v_dx*v_dx+v_dy*v_dy >= {d_off * d_off!r}) && '
        '(v_dx*v_dvx+v_dy*v_dvy > 0)"',
        "fix stop all halt 1 v_apart > 0.5 error continue message no",
        f"run {int(max_steps)}",
    ]
    lmp = lammps_reference._lammps()
    lmp.commands_list(lines)
    steps = int(lmp.extract_global("ntimestep"))
    x = np.array(lmp.gather_atoms("x", 1, 3), dtype=float).reshape(2, 3)
    v = np.array(lmp.gather_atoms("v", 1, 3), dtype=float).reshape(2, 3)
    w = np.array(lmp.gather_atoms("omega", 1, 3), dtype=float).reshape(2, 3)
    d, dv = x[1] - x[0], v[1] - v[0]
    inertias = (SOLID_SPHERE * m1 * R1**2, SOLID_SPHERE * m2 * R2**2)
    ke_in = _kinetic((m1, m2), inertias, np.array(vel), np.array(omega))
    if not (float(d @ d) >= d_off * d_off and float(d @ dv) > 0.0):
        nan = math.nan
        return LammpsImpact(nan, nan, nan, {}, ke_in, nan, nan, steps, True)
    # the line of centres at the last step in contact: one step of straight drift back
    d_last = d - dv * dt
    rotation = math.atan2(float(d_last[1]), float(d_last[0]))
    rel = v[0] - v[1]
    slip_in = approach.tangential_speed + R1 * approach.spin[0] + R2 * approach.spin[1]
    slip_out = float(rel[1]) + R1 * float(w[0, 2]) + R2 * float(w[1, 2])
    return LammpsImpact(
        e_n=-float(rel[0]) / approach.normal_speed,
        e_t=-slip_out / slip_in if slip_in != 0.0 else math.nan,
        v_slip_out=slip_out,
        spins={
            "spin1": float(w[0, 2]),
            "spin2": float(w[1, 2]),
            "twist1": float(w[0, 0]),
            "twist2": float(w[1, 0]),
        },
        KE_in=ke_in,
        KE_out=_kinetic((m1, m2), inertias, v, w),
        rotation=rotation,
        steps=steps,
        stuck=False,
        relative_velocity=_three(rel),
        omega=(_three(w[0]), _three(w[1])),
        slip_in=slip_in,
        normal_in=approach.normal_speed,
        radii=(R1, R2),
    )


def _three(values) -> tuple[float, float, float]:
    """A 3-vector's components as floats."""
    return (float(values[0]), float(values[1]), float(values[2]))


SPIN_NAMES = ("spin1", "spin2", "twist1", "twist2")


def _box(half_width: float) -> list[str]:
    """A run's first commands: SI units, spheres, a closed box of ``half_width`` [m] with room for
    the two atom types."""
    b = half_width
    return [
        "clear",
        "units si",
        "atom_style sphere",
        "atom_modify map array",
        "boundary f f f",
        "comm_modify vel yes",
        f"region box block {-b!r} {b!r} {-b!r} {b!r} {-b!r} {b!r}",
        "create_box 2 box",
    ]


def spin_error(pair: Pair, v: float, lammps: dict[str, float], ours: dict[str, float]) -> float:
    """The largest spin error after, as a contact-point speed over the impact speed:
    max over the four spins of R_i·|Δω_i|/v (dimensionless, comparable with Δe_n)."""
    b1, b2 = _spheres(pair)
    radii = {"spin1": b1.radius, "spin2": b2.radius, "twist1": b1.radius, "twist2": b2.radius}
    return max(radii[k] * abs(lammps[k] - ours[k]) / v for k in SPIN_NAMES)


@dataclass(frozen=True)
class StepErrors:
    """At one step dt = t_c/N, over the onset phases: the largest |Δe_n|, |Δe_t|, spin error
    (:func:`spin_error`; ``dspins`` each spin's) and (KE_out − ours)/KE_in; the phase means of
    the signed errors (``bias``: e_n, e_t in the frame of touching, e_n, e_t measured along
    LAMMPS's line of centres at separation, and R_i·Δω_i/v of each spin); the LAMMPS runs."""

    N: float
    dt: float
    de_n: float
    de_t: float
    dspin: float
    dKE: float
    bias: dict[str, float]
    runs: list[LammpsImpact] = field(repr=False)
    dspins: dict[str, float] = field(default_factory=dict)  # per spin: max R_i·|Δω_i|/v


@dataclass(frozen=True)
class ImpactCheck:
    """One impact (one approach, one model set): ours and LAMMPS at each step."""

    models: Models
    approach: Approach
    ours: object  # ObliqueResult
    rows: list[StepErrors]

    def orders(self, which: str) -> list[float]:
        """log2 of the ratio of successive largest errors ``which`` (de_n, de_t, dspin)."""
        e = [getattr(r, which) for r in self.rows]
        return [math.log2(a / b) if a > 0 and b > 0 else math.nan for a, b in zip(e, e[1:])]

    def limit(self, which: str) -> float:
        """LAMMPS's dt → 0 limit minus ours for the phase-mean ``bias[which]``, by Richardson
        extrapolation of the last two steps (first order: 2·b(dt/2) − b(dt)). Zero to the
        extrapolation's accuracy if LAMMPS converges to ours; else the difference of the models."""
        a, b = self.rows[-2].bias[which], self.rows[-1].bias[which]
        return 2.0 * b - a


def check_impacts(
    pair: Pair,
    v_impact: float,
    angles: Sequence[float],
    models: Models,
    *,
    spin: tuple[float, float] = (0.0, 0.0),
    twist: tuple[float, float] = (0.0, 0.0),
    N: int = 100,
    refinements: Sequence[int] = REFINEMENTS,
    phases: int = PHASES,
    k_t_null: bool = False,
    ours=None,
) -> list[ImpactCheck]:
    """Ours (one compiled batch for all ``angles``, LAMMPS's pull_off break) and LAMMPS at
    dt = t_c/(N·k) for k in ``refinements``, the onset at ``phases`` points of a step, with t_c our
    contact time of each impact. ``ours``: precomputed results (one per angle) to skip our
    integration. An impact ours did not finish (status not ok) is left out."""
    from ..simulation.oblique import simulate_oblique_impacts

    why = lammps_reference.available()
    if why:
        raise check.InputError(f"LAMMPS cannot run here ({why})")
    v = check.real("v_impact", v_impact, low=0.0)
    if ours is None:
        ours = simulate_oblique_impacts(
            pair,
            v,
            list(angles),
            spin=spin,
            twist=twist,
            separation="pull_off",
            throw=False,
            **models.options(),
        )
    lines = coefficient_lines(pair, models, k_t_null=k_t_null)
    checks = []
    for angle, exact in zip(angles, ours):
        if exact.status != "ok":
            continue
        approach = Approach(v, float(angle), tuple(spin), tuple(twist))
        t_c = float(exact.contact_time)
        rows = []
        for k in refinements:
            n = N * k
            dt = t_c / n
            runs = [
                lammps_oblique(
                    pair,
                    approach,
                    dt,
                    lines,
                    phase=(j + 0.5) / phases,
                    max_steps=MAX_CONTACT_TIMES * n + 2,
                )
                for j in range(phases)
            ]
            rows.append(_errors(pair, v, n, dt, runs, exact))
        checks.append(ImpactCheck(models, approach, exact, rows))
    return checks


def _errors(pair: Pair, v: float, n: int, dt: float, runs, exact) -> StepErrors:
    inf = math.inf
    if any(r.stuck for r in runs):
        return StepErrors(n, dt, inf, inf, inf, inf, {}, runs)
    de_n = max(abs(r.e_n - exact.e_n) for r in runs)
    de_t = max(abs(r.e_t - exact.e_t) for r in runs) if math.isfinite(exact.e_t) else math.nan
    dspin = max(spin_error(pair, v, r.spins, exact.velocities) for r in runs)
    dKE = max((r.KE_out - exact.KE_out) / exact.KE_in for r in runs)
    b1, b2 = _spheres(pair)
    radii = {"spin1": b1.radius, "spin2": b2.radius, "twist1": b1.radius, "twist2": b2.radius}
    separated = [r.in_frame(r.rotation) for r in runs]
    bias = {
        "e_n": float(np.mean([r.e_n for r in runs])) - exact.e_n,
        "e_t": float(np.mean([r.e_t for r in runs])) - exact.e_t,
        "e_n_sep": float(np.mean([x[0] for x in separated])) - exact.e_n,
        "e_t_sep": float(np.mean([x[1] for x in separated])) - exact.e_t,
    }
    dspins = {}
    for k in SPIN_NAMES:
        spins = np.array([r.spins[k] for r in runs])
        bias[k] = radii[k] * (float(np.mean(spins)) - exact.velocities[k]) / v
        dspins[k] = radii[k] * float(np.max(np.abs(spins - exact.velocities[k]))) / v
    return StepErrors(n, dt, de_n, de_t, dspin, dKE, bias, runs, dspins)


def table(checks: Sequence[ImpactCheck]) -> str:
    """The checks as a text table: per model set, angle and N the largest |Δe_n|, |Δe_t|, spin
    error and energy difference over the phases, the orders (log2 of successive errors), the
    angle LAMMPS's line of centres turned, and per impact the Richardson limits of the phase-mean
    differences (:meth:`ImpactCheck.limit`)."""
    head = (
        f"{'models':<30} {'angle':>5} {'N':>5} {'|de_n|':>9} {'|de_t|':>9} {'dspin':>9} "
        f"{'dKE/KE':>9} {'rot':>8}   order e_n / e_t / spin"
    )
    lines = [head]
    for c in checks:
        on, ot, osp = c.orders("de_n"), c.orders("de_t"), c.orders("dspin")
        for i, r in enumerate(c.rows):
            rot = max(abs(x.rotation) for x in r.runs)
            order = f"   {on[i - 1]:5.2f} / {ot[i - 1]:5.2f} / {osp[i - 1]:5.2f}" if i else ""
            lines.append(
                f"{c.models.label:<30} {c.approach.angle:>5.1f} {r.N:>5.0f} {r.de_n:>9.2e} "
                f"{r.de_t:>9.2e} {r.dspin:>9.2e} {r.dKE:>+9.2e} {rot:>8.1e}{order}"
            )
        if len(c.rows) >= 2 and c.rows[-1].bias:
            lim = {k: c.limit(k) for k in c.rows[-1].bias}
            spins = max(SPIN_NAMES, key=lambda k: abs(lim[k]))
            lines.append(
                f"{'':<30} {'':>5} limit: e_n {lim['e_n']:+.1e} (along the line of centres at "
                f"separation {lim['e_n_sep']:+.1e}), e_t {lim['e_t']:+.1e} "
                f"({lim['e_t_sep']:+.1e}), {spins} {lim[spins]:+.1e}"
            )
    return "\n".join(lines)


def energy_gain(
    pair: Pair,
    v_impact: float,
    angles: Sequence[float],
    models: Models,
    *,
    steps_per_contact: Sequence[int] = (20, 50, 100),
    phases: int = PHASES,
    spin: tuple[float, float] = (0.0, 0.0),
) -> list[tuple[float, int, float, float, float, str]]:
    """Grazing impacts in LAMMPS (LAMMPS issue 5007): for each angle and N, (angle, N, the largest
    KE_out/KE_in over the onset phases, the smallest, ours, our status). A ratio above 1 is energy
    gained. Where ours did not finish (status not ok), its ratio is NaN and dt is from the
    closed-form Hertz/JKR contact time of the normal speed (ours does not give one)."""
    from ..simulation.oblique import simulate_oblique_impacts

    v = check.real("v_impact", v_impact, low=0.0)
    ours = simulate_oblique_impacts(
        pair, v, list(angles), spin=spin, separation="pull_off", throw=False, **models.options()
    )
    lines = coefficient_lines(pair, models)
    out = []
    for angle, exact in zip(angles, ours):
        approach = Approach(v, float(angle), tuple(spin))
        ok = exact.status == "ok"
        t_c = (
            float(exact.contact_time)
            if ok
            else float(jkr.contact_time(pair, approach.normal_speed, "pull_off"))
        )
        for n in steps_per_contact:
            runs = [
                lammps_oblique(
                    pair,
                    approach,
                    t_c / n,
                    lines,
                    phase=(j + 0.5) / phases,
                    max_steps=MAX_CONTACT_TIMES * n + 2,
                )
                for j in range(phases)
            ]
            ratios = [r.KE_out / r.KE_in for r in runs if not r.stuck]
            mine = exact.KE_out / exact.KE_in if ok else math.nan
            out.append((float(angle), n, max(ratios), min(ratios), mine, exact.status))
    return out


def sliding_reference(
    pair: Pair,
    v_impact: float,
    angle: float,
    mu: float,
    *,
    fixed_normal: bool = False,
    lever: str = "R",
    rtol: float = 1e-12,
) -> float:
    """KE_out/KE_in of a Hertz pair of spheres (γ = 0, no damping) in gross sliding throughout, by
    scipy's DOP853 on the planar two-body motion: the relative position d (from body 1 to body 2)
    and velocity, the spins about e_z; the normal force (4/3)·E*·sqrt(R*)·δ^(3/2) along the line of
    centres d/|d| and the friction μ·Fn against the contact point's slip. ``fixed_normal``: the line
    of centres held at its direction at touching (this project's model, docs/oblique.md), else it
    turns with the motion (LAMMPS's, and the exact two-body geometry). ``lever``: the torque arm,
    "R" (R_i) or "R-delta/2" (R_i − δ/2, LAMMPS's granular_model.cpp). Raises if the slip stops
    (not gross sliding: a stick phase is not modelled here)."""
    from scipy.integrate import solve_ivp

    if pair.gamma != 0.0:
        raise check.InputError(f"gamma = {pair.gamma!r}: the sliding reference is Hertz (γ = 0)")
    b1, b2 = _spheres(pair)
    lever = check.choice("lever", lever, ("R", "R-delta/2"))
    R1, R2 = b1.radius, b2.radius
    m1, m2 = b1.effective_mass, b2.effective_mass
    I1, I2 = SOLID_SPHERE * m1 * R1**2, SOLID_SPHERE * m2 * R2**2
    ms, E, Rs = pair.m_eff, pair.E_eff, pair.R_eff
    th = math.radians(
        check.real("angle", angle, low=0.0, high=90.0, low_open=False, high_open=True)
    )
    v = check.real("v_impact", v_impact, low=0.0)
    mu = check.real("mu", mu, low=0.0)
    y0 = np.array([R1 + R2, 0.0, v * math.cos(th), v * math.sin(th), 0.0, 0.0])
    sign0 = 1.0  # the slip starts positive (along e_t)

    def geometry(y):
        d = y[:2]
        n = np.array([1.0, 0.0]) if fixed_normal else d / math.hypot(d[0], d[1])
        gap = float(d @ n)  # the centre distance along the normal
        return n, R1 + R2 - gap

    def rhs(_t, y):
        n, delta = geometry(y)
        u, w1, w2 = y[2:4], y[4], y[5]
        fn = 4.0 / 3.0 * E * math.sqrt(Rs) * max(delta, 0.0) ** 1.5
        t_hat = np.array([-n[1], n[0]])  # e_z × n
        slip = float(u @ t_hat) + R1 * w1 + R2 * w2
        if slip * sign0 <= 0.0:
            raise RuntimeError("the slip stopped: not gross sliding")
        f1 = -fn * n - mu * fn * sign0 * t_hat  # on body 1; u = v1 − v2, d = x2 − x1
        torque = n[0] * f1[1] - n[1] * f1[0]  # (n × f1)·e_z, both bodies (arms ±R_i·n)
        arm1, arm2 = (R1, R2) if lever == "R" else (R1 - 0.5 * delta, R2 - 0.5 * delta)
        return [-u[0], -u[1], f1[0] / ms, f1[1] / ms, arm1 * torque / I1, arm2 * torque / I2]

    def apart(_t, y):
        return -geometry(y)[1] - 1e-30 * (R1 + R2)

    apart.terminal, apart.direction = True, 1.0  # type: ignore[attr-defined]  # (solve_ivp's API)
    t_end = 100.0 * (R1 + R2) / (v * math.cos(th))
    scale = np.array([R1 + R2, R1 + R2, v, v, v / R1, v / R2])  # atol per component
    sol = solve_ivp(
        rhs,
        (0.0, t_end),
        y0,
        method="DOP853",
        rtol=rtol,
        atol=1e-3 * rtol * scale,
        events=apart,
        first_step=1e-6 * (R1 + R2) / v,
    )
    if sol.status != 1:
        raise RuntimeError(f"the sliding reference did not separate: {sol.message}")
    y = sol.y[:, -1]

    def energy(s) -> float:
        return 0.5 * ms * float(s[2:4] @ s[2:4]) + 0.5 * I1 * s[4] ** 2 + 0.5 * I2 * s[5] ** 2

    return energy(y) / energy(y0)


def twisting_torque(pair: Pair, models: Models, overlap: float, twist_rate: float, dt: float):
    """LAMMPS's twisting torque [N m] on atom 1 after one step ``dt`` of two spheres at rest,
    overlapping by ``overlap`` [m], atom 1 spinning at ``twist_rate`` [rad/s] about the line of
    centres (x), with the pair_coeff of ``models``: (torque about x, the contact radius a).
    In stick the torque is −k_w·ϖ·dt − η_w·ϖ, so with no damping it reads LAMMPS's k_w."""

    b1, b2 = _spheres(pair)
    overlap = check.real("overlap", overlap, low=0.0)
    lines = coefficient_lines(pair, models)
    R1, R2 = b1.radius, b2.radius
    box = 4.0 * (R1 + R2)
    cmds = [
        *_box(box),
        f"create_atoms 1 single {-R1 + 0.5 * overlap!r} 0 0",
        f"create_atoms 2 single {R2 - 0.5 * overlap!r} 0 0",
        "pair_style granular",
    ]
    for i, b in enumerate((b1, b2), start=1):
        rho = b.effective_mass / (4.0 / 3.0 * math.pi * b.radius**3)
        w = twist_rate if i == 1 else 0.0
        cmds.append(
            f"set atom {i} diameter {2.0 * b.radius!r} density {rho!r} omega {float(w)!r} 0 0"
        )
    cmds += lines + [
        f"neighbor {0.1 * min(R1, R2)!r} bin",
        "fix integrate all nve/sphere",
        f"timestep {dt!r}",
        "thermo 0",
        "run 1",
    ]
    lmp = lammps_reference._lammps()
    lmp.commands_list(cmds)
    torque = np.array(lmp.gather_atoms("torque", 1, 3), dtype=float).reshape(2, 3)
    x = np.array(lmp.gather_atoms("x", 1, 3), dtype=float).reshape(2, 3)
    delta = R1 + R2 - float(np.linalg.norm(x[1] - x[0]))
    return float(torque[0, 0]), float(jkr.contact_radius(pair, delta))


def models_of(words: Sequence[str]) -> Models:
    """Our :class:`Models` from a pair_coeff line's tangential, rolling and twisting words (as
    :func:`dynamics.peers.lammps_coeff.parse` keeps them, coefficients in LAMMPS's order; a NULL
    k_t is our 8G*, written out for LAMMPS: :func:`model_words`). InputError for a model this
    project holds but does not integrate, or for none given."""
    given: dict[str, Friction] = {}
    for text in words:
        kind, name, *numbers = text.split()
        entry = contact.lookup(kind, name)
        if not isinstance(entry, FrictionModel):
            raise check.InputError(
                f"{kind} {name}: an oblique check needs a model this project integrates; "
                f"{kind} models: "
                + ", ".join(
                    n
                    for n in contact.names(entry.kind)
                    if isinstance(contact.lookup(entry.kind, n), FrictionModel)
                )
            )
        coefficients = {
            p.name: float(x) for p, x in zip(entry.parameters, numbers) if x.upper() != "NULL"
        }
        given[kind] = Friction(kind, name, coefficients)
    if "tangential" not in given:
        raise check.InputError(
            "an oblique check needs a tangential model in the line (e.g. tangential mindlin NULL 0 "
            "0.3): LAMMPS requires one, and it is what an oblique impact is about"
        )
    label = " + ".join(f"{f.kind} {f.model}" for f in given.values())
    return Models(label, given["tangential"], given.get("rolling"), given.get("twisting"))


def run_line(
    line: str,
    radius: float,
    density: float,
    v_impact: float | None,
    angles: Sequence[float],
    spin: tuple[float, float] = (0.0, 0.0),
) -> tuple[str, list[ImpactCheck]]:
    """``jkr-impact lammps LINE --angle A ...``: the oblique impacts of two equal spheres
    (``radius`` [m], ``density`` [kg/m³]) of the line's material at ``v_impact`` (default: 3 times
    the elastic pull_off v_s) and ``angles`` [deg], with ``spin`` (ω1, ω2) [rad/s], checked as
    :func:`check_impacts` does; the text table and the checks. The line's normal damping must be
    zero (ours and LAMMPS's then both have no tangential damping either). Bad input is refused
    before LAMMPS or a program starts."""
    coeff = parse(line)
    if coeff.eta_n != 0.0:
        raise check.InputError(
            f"eta_n = {coeff.eta_n:g}: the oblique check runs without normal damping; give "
            "eta_n 0 (the head-on check, without --angle, takes damping)"
        )
    models = models_of(coeff.inactive)
    pair, v = pair_and_speed(coeff, radius, density, v_impact)
    for angle in angles:
        Approach(v, angle, spin)  # (checks each angle and the spins before any work)
    checks = check_impacts(pair, v, angles, models, spin=spin)
    return table(checks), checks
