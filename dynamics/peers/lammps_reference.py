r"""LAMMPS as an outside reference: one head-on impact with ``pair_style granular``, normal model
``jkr``.

What LAMMPS computes (src/GRANULAR, the JKR normal sub-model and its kernels), checked against this
project's force law term by term:

* Force, positive when repulsive: ``F = (4/3)·E*·a³/R* − 2π·a²·sqrt(4γE*/(π·a))``. The second term
  is ``4·sqrt(π·γ·E*·a³)``, so this is :func:`dynamics.physics.jkr.force` (8.97) with LAMMPS's
  ``cohesion`` equal to the project's ``pair.gamma`` (the seed's gamma, w = 2γ); LAMMPS's
  ``F_pulloff`` is ``3π·γ·R*``, the project's Fc (8.106). The contact radius comes from the
  closed-form root of the same quartic, alpha = a²/R* − 2·sqrt(π·γ·a/E*) (8.102);
  :func:`lammps_force` checks the result.
* Stiffness: for a pair of atom types LAMMPS mixes ``E* = 1/((1−ν1²)/E1 + (1−ν2²)/E2)`` (and γ
  geometrically), which is :attr:`dynamics.physics.bodies.Pair.E_eff`. Each sphere is its own atom
  type with its own material, so this mixing is exercised even for equal spheres.
* Contact forms when the overlap turns positive (centre distance < R1 + R2), and is broken once
  the centres are ``cbrt(3π²/16)·(R*·γ²/E*²)^(1/3)`` beyond touching (:func:`pulloff_distance`).
  That is −alpha_c, the approach where Fn = −Fc (s³ = 3κ/2 on :mod:`dynamics.physics.branch`):
  LAMMPS separates by this project's ``"pull_off"`` rule, not the seed's ``"alpha_s"``. (For the
  default silica pair both give 1.4470e-10 m, equal to 2e-15.) Compare LAMMPS with
  ``jkr.restitution(pair, v, "pull_off")`` and ``jkr.contact_time(pair, v, "pull_off")``.

The run: ``units si``, ``atom_style sphere``, two atoms on the x axis with the centre of mass at
rest, ``fix nve/sphere`` (velocity Verlet at a fixed step), normal damping coefficient 0 (model
``damping velocity``: no dissipation) and ``tangential linear_nohistory 0 0`` (no tangential force;
there is no tangential motion anyway). The step is dt = t_c/N, with t_c the closed-form pull_off
contact time. The atoms start ``phase·v·dt`` apart, so the first step ends in contact: the onset
time is known exactly, and no force acts before it. A ``fix halt`` ends the run at the first step
end at which the atoms are past the pull-off distance and moving apart.

Accuracy: LAMMPS's force jumps at both ends of the contact (to −(8/9)Fc on touching, from −Fc to 0
on breaking), and both are seen only at step ends, so e_n converges to first order in dt. The error
depends on where the onset falls in a step: it is near its largest for atoms that start just apart
(the default, small ``phase``), and it nearly vanishes for ``phase = 0.5`` only because dt = t_c/N
then puts the break at mid-step as well, an alignment no real DEM run has.
Measured, default pair at v = 3·v_s (pull_off): Δe_n·N = −1.020, −1.014, −1.014 and
Δt_c/t_c·N = 0.170, 0.177, 0.178 at N = 100, 1000, 10000; a run costs about 1.3 ms of setup plus
3 µs a step.

The ``lammps`` PyPI wheel links libmpi.so.12 even for serial runs; ``pip install "lammps[mpi]"``
brings it in the ``mpich`` wheel, which is loaded here by path (it lies outside the loader's
search path: without it, lammps imports but lammps.lammps() fails with "libmpi.so.12: cannot open").
"""

from __future__ import annotations

import ctypes
import math
from functools import cache
from importlib import metadata
from typing import Any

from ..physics import contact, jkr
from ..physics import validation as check
from ..physics.bodies import Pair, Sphere
from ..physics.damping import Damping

#: cbrt(3π²/16): LAMMPS's prefactor of the pull-off distance (cbrt(R*γ²/E*²) times this).
JKR_PULLOFF_PREFIX = (3.0 * math.pi**2 / 16.0) ** (1.0 / 3.0)

#: How many contact times a run may last before the pair is taken as stuck.
MAX_CONTACT_TIMES = 20


def _load_mpi() -> None:
    """Load the mpich wheel's libmpi.so.12 globally, so that dlopen of liblammps.so finds it."""
    try:
        files = metadata.files("mpich") or []
    except metadata.PackageNotFoundError:  # no mpich wheel: liblammps may still find a system MPI
        return
    for f in files:
        if f.name == "libmpi.so.12":
            ctypes.CDLL(str(f.locate()), mode=ctypes.RTLD_GLOBAL)
            return


@cache
def _lammps() -> Any:
    """One LAMMPS instance for the process, reset with ``clear`` before each run: starting a fresh
    one costs about 4 ms, ``clear`` 0.2 ms. Output is off (no log, screen or citation file)."""
    _load_mpi()
    import lammps

    lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    if not lmp.has_style("pair", "granular"):
        raise RuntimeError("this LAMMPS build lacks the GRANULAR package (pair_style granular)")
    return lmp


def available() -> str:
    """'' when LAMMPS with ``pair_style granular`` can run here, else why not."""
    try:
        _lammps()
    except (ImportError, OSError, RuntimeError) as exc:
        return f"{type(exc).__name__}: {exc}"
    return ""


def pulloff_distance(pair: Pair) -> float:
    """LAMMPS's pull-off distance, cbrt(3π²/16)·(R*·γ²/E*²)^(1/3) [m]: how far past touching
    (centre distance R1 + R2) a formed contact holds. Equals −alpha_c of
    :func:`dynamics.physics.jkr.jkr_constants`."""
    return JKR_PULLOFF_PREFIX * math.cbrt(pair.R_eff * pair.gamma**2 / pair.E_eff**2)


def _spheres(pair: Pair) -> tuple[Sphere, Sphere]:
    if not (isinstance(pair.body1, Sphere) and isinstance(pair.body2, Sphere)):
        raise check.InputError(
            "the LAMMPS reference takes two spheres (a wall needs fix wall/gran, not driven here)"
        )
    return pair.body1, pair.body2


def coefficient_lines(pair: Pair, damping: Damping | None = None) -> list[str]:
    """The pair_coeff lines of the two spheres' atom types, each its own material (LAMMPS mixes
    types 1-2), with ``damping`` (none: model velocity with coefficient 0, no dissipation)."""
    d = damping or Damping()
    # LAMMPS needs a damping model: no damping is velocity damping with a zero coefficient
    words = d.entry.lammps or contact.lookup("damping", "velocity").lammps
    # jkr coefficients: E, damping, Poisson's ratio, cohesion (= the seed's gamma)
    return [
        f"pair_coeff {i} {i} jkr {b.material.E!r} {d.eta_n!r} {b.material.nu!r} {pair.gamma!r} "
        f"{words} tangential linear_nohistory 0.0 0.0"
        for i, b in enumerate(_spheres(pair), start=1)
    ]


def _setup(
    pair: Pair, gap: float, v_impact: float, dt: float, coefficients: list[str] | None = None
) -> None:
    """Clear LAMMPS and build the two-sphere system: surfaces ``gap`` apart (< 0: overlapping, the
    contact then formed), closing at ``v_impact`` with the centre of mass at rest; ``coefficients``
    are the pair_coeff lines (default: :func:`coefficient_lines` without damping)."""
    b1, b2 = _spheres(pair)
    m1, m2 = b1.effective_mass, b2.effective_mass
    box = 4.0 * (b1.radius + b2.radius)
    lines = [
        "clear",
        "units si",
        "atom_style sphere",
        "atom_modify map array",  # x[1], vx[2] in variables need the atom map
        "boundary f f f",
        "comm_modify vel yes",  # pair granular reads ghost velocities
        f"region box block {-box!r} {box!r} {-box!r} {box!r} {-box!r} {box!r}",
        "create_box 2 box",
        f"create_atoms 1 single {-b1.radius - 0.5 * gap!r} 0 0",
        f"create_atoms 2 single {b2.radius + 0.5 * gap!r} 0 0",
        "pair_style granular",
    ]
    for i, (b, v) in enumerate(
        ((b1, v_impact * m2 / (m1 + m2)), (b2, -v_impact * m1 / (m1 + m2))), start=1
    ):
        rho = b.effective_mass / (
            4.0 / 3.0 * math.pi * b.radius**3
        )  # honours an explicit Sphere.mass
        lines.append(
            f"set atom {i} diameter {2.0 * b.radius!r} density {rho!r} vx {v!r} vy 0.0 vz 0.0"
        )
    lines += coefficients or coefficient_lines(pair)
    lines += [
        # the SI default skin, 1 mm, is absurd here
        f"neighbor {0.1 * min(b1.radius, b2.radius)!r} bin",
        "neigh_modify delay 0 every 1 check yes",
        "fix integrate all nve/sphere",
        f"timestep {dt!r}",
        "thermo 0",
        "variable dx equal x[2]-x[1]",
        "variable dv equal vx[2]-vx[1]",
        "variable f1 equal fx[1]",
    ]
    _lammps().commands_list(lines)


def lammps_force(pair: Pair, alpha: float) -> float:
    """The normal force LAMMPS computes at approach ``alpha`` > 0 (overlap; the contact forms on
    overlap, so only alpha > 0 is reachable statically) [N], positive when repulsive."""
    alpha = check.real("alpha", alpha, low=0.0)
    _setup(pair, -alpha, 0.0, 1e-12)
    lmp = _lammps()
    lmp.command("run 0")
    return -float(lmp.extract_variable("f1"))  # atom 1 sits at −x: repulsion pushes it to −x


def lammps_impact(
    pair: Pair,
    v_impact: float,
    steps_per_contact: int,
    *,
    phase: float = 1e-3,
    reference_time: float | None = None,
    damping: Damping | None = None,
) -> tuple[float, float, int]:
    """One head-on impact in LAMMPS: (e_n, contact time [s], steps run).

    dt = t_c/``steps_per_contact``, t_c the closed-form contact time for the pull_off rule (pass it
    as ``reference_time`` to skip the quadrature). The atoms start ``phase``·v·dt apart (0 < phase
    < 1), so contact forms at the first step's end. e_n is the relative normal velocity after
    separation over the impact speed. The contact time runs from the onset (exact: free flight)
    to the crossing of the pull-off distance, interpolated linearly in the last step (the drift
    there is straight: no force acts at its end); it is good to a fraction of a step.
    A pair that has not separated after ``MAX_CONTACT_TIMES`` contact times is stuck:
    (0, inf, steps).
    ``damping``: LAMMPS's damping model and coefficient (:class:`dynamics.physics.damping.Damping`).
    """
    v = check.real("v_impact", v_impact, low=0.0)
    n = int(check.real("steps_per_contact", steps_per_contact, low=1.0, low_open=False))
    t_c = (
        jkr.contact_time(pair, v, "pull_off")
        if reference_time is None
        else check.real("reference_time", reference_time, low=0.0)
    )
    if not math.isfinite(t_c):
        t_c = jkr.contact_time(
            pair, 1.5 * jkr.sticking_velocity(pair, "pull_off"), "pull_off"
        )  # stuck: any sensible step
    return lammps_run(
        pair,
        v,
        t_c / n,
        coefficient_lines(pair, damping),
        phase=phase,
        max_steps=MAX_CONTACT_TIMES * n + 1,
    )


def lammps_run(
    pair: Pair,
    v_impact: float,
    dt: float,
    coefficients: list[str],
    *,
    phase: float = 1e-3,
    max_steps: int = 10**6,
) -> tuple[float, float, int]:
    """One head-on impact in LAMMPS at time step ``dt`` [s] with the pair_coeff lines
    ``coefficients``: (e_n, contact time [s], steps run), as :func:`lammps_impact`; stuck if not
    separated within ``max_steps``."""
    v = check.real("v_impact", v_impact, low=0.0)
    dt = check.real("dt", dt, low=0.0)
    phase = check.real("phase", phase, low=0.0, high=1.0, high_open=True)
    gap = phase * v * dt
    b1, b2 = _spheres(pair)
    d_off = b1.radius + b2.radius + pulloff_distance(pair)
    _setup(pair, gap, v, dt, coefficients)
    lmp = _lammps()
    lmp.commands_list(
        [
            f'variable apart equal "(v_dx >= {d_off!r}) && (v_dv > 0)"',  # before contact v_dv < 0
            "fix stop all halt 1 v_apart > 0.5 error continue message no",
            f"run {int(max_steps)}",
        ]
    )
    steps = int(lmp.extract_global("ntimestep"))
    dx, dv = float(lmp.extract_variable("dx")), float(lmp.extract_variable("dv"))
    if not (dx >= d_off and dv > 0.0):
        return 0.0, math.inf, steps
    if float(lmp.extract_variable("f1")) != 0.0:
        raise RuntimeError(
            "LAMMPS still applies a contact force past the pull-off distance: its break rule is "
            "not pull_off"
        )
    # last step: straight drift from dx − dv·dt (inside) to dx (outside the pull-off distance)
    t_break = steps * dt - (dx - d_off) / dv
    return dv / v, t_break - gap / v, steps
