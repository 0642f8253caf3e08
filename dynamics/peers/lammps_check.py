"""``jkr-impact lammps "pair_coeff ..."``: a LAMMPS user's jkr contact and time step against the
exact impact.

The line is read by :mod:`dynamics.peers.lammps_coeff` and mapped onto a Pair of two equal spheres
(the line's material; radius and density given apart: pair_coeff does not hold them). The exact
reference is this project's integration with the ``pull_off`` rule, LAMMPS's break (see
:mod:`dynamics.peers.lammps_reference`), and the same damping. LAMMPS then runs the same head-on
collision at the user's time step dt and at dt/2 and dt/4, with the user's line as written.

Why a range of LAMMPS results at each step: LAMMPS's force jumps when the contact forms and when
it breaks, and it sees both only at step ends, so its e_n depends (to first order in dt) on where
in a step the contact begins, which in a DEM run is a matter of chance. Each dt is run with the
contact beginning at ``PHASES`` evenly spread points of a step; the table gives the range of e_n
and the largest error. That error falls in proportion to dt (first order); the order printed is
log2 of the ratio of successive largest errors, close to 1 up to the phase sampling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..physics import jkr
from ..physics import validation as check
from ..physics.bodies import Material, Pair, Sphere
from ..physics.results import ImpactResult
from ..simulation.impact import simulate_impact
from . import lammps_reference
from .lammps_coeff import JKRCoefficients, parse

#: Onsets of contact, spread evenly over one step, at which each time step is run.
PHASES = 16
#: The time steps run: the user's and these fractions of it.
REFINEMENTS = (1, 2, 4)


@dataclass(frozen=True)
class StepRow:
    dt: float
    steps_per_contact: float
    e_n: np.ndarray  # LAMMPS's e_n for each onset phase (0 where it stuck)

    def errors(self, exact: float) -> np.ndarray:
        return self.e_n - exact


@dataclass(frozen=True)
class LammpsCheck:
    coefficients: JKRCoefficients
    pair: Pair
    v_impact: float
    exact: ImpactResult  # the exact integration: one impact, float fields
    rows: list[StepRow]

    def orders(self) -> list[float]:
        worst = [float(np.max(np.abs(r.errors(float(self.exact.e_n))))) for r in self.rows]
        return [math.log2(a / b) if a > 0 and b > 0 else math.nan for a, b in zip(worst, worst[1:])]

    def text(self) -> str:
        c, p, x = self.coefficients, self.pair, self.exact
        lines = [
            f"jkr-impact lammps: {c.line.strip()}",
            f"  read as: E = {c.E:.6g} Pa, nu = {c.nu:.6g}, cohesion = surface energy gamma = "
            f"{c.cohesion:.6g} J/m^2 (Fc = 3 pi gamma R*; work of adhesion w = 2 gamma = "
            f"{2 * c.cohesion:.6g} J/m^2), {c.damping}",
            "  inactive in a head-on impact: " + (", ".join(c.inactive) or "(none given)"),
            f"  two spheres R = {p.body1.radius:.6g} m, rho = {p.body1.material.rho:.6g} kg/m^3: "
            f"R* = {p.R_eff:.6g} m, E* = {p.E_eff:.6g} Pa, m* = {p.m_eff:.6g} kg",
            f"  v = {self.v_impact:.6g} m/s (elastic v_s = "
            f"{jkr.sticking_velocity(p, 'pull_off'):.6g} m/s)",
            "",
            "Exact (time integration, LAMMPS's break: the pull_off rule, Fn = -Fc's approach; "
            "rtol 1e-12):",
            f"  e_n = {x.e_n:.12f}"
            + (" (stuck)" if x.stuck else "")
            + f", energy loss = {x.energy_loss:.6e} J = W_branch {x.W_branch:.6e} + W_damping "
            f"{x.W_damping:.6e} (residual {x.energy_residual / x.kinetic_energy:.1e} KE)",
            "",
            f"LAMMPS (velocity Verlet, contact onset at {PHASES} points of a step):",
            f"{'dt [s]':>12} {'steps/contact':>13} {'e_n min':>14} {'e_n max':>14}"
            f" {'max |de_n|':>11} {'loss/KE min':>12} {'loss/KE max':>12} {'exact loss/KE':>13}",
        ]
        lines += [self._row(r) for r in self.rows]
        orders = ", ".join(f"{o:.2f}" for o in self.orders())
        lines += [
            "",
            f"Order of the error (log2 of successive max |de_n|): {orders} (first order "
            "expected: the force jumps at contact and at the break are seen at step ends)",
        ]
        return "\n".join(lines)

    def _row(self, r: StepRow) -> str:
        x = self.exact
        loss = 1.0 - r.e_n**2  # the energy lost over the impact energy
        worst = np.max(np.abs(r.errors(float(x.e_n))))
        return (
            f"{r.dt:>12.4e} {r.steps_per_contact:>13.1f} {r.e_n.min():>14.8f}"
            f" {r.e_n.max():>14.8f} {worst:>11.2e} {loss.min():>12.8f} {loss.max():>12.8f}"
            f" {x.energy_loss / x.kinetic_energy:>13.8f}"
        )

    def as_dict(self) -> dict:
        x = self.exact
        exact = {
            name: getattr(x, name)
            for name in ("e_n", "energy_loss", "W_branch", "W_damping", "energy_residual", "stuck")
        }
        runs = [
            {"dt": r.dt, "steps_per_contact": r.steps_per_contact, "e_n": r.e_n.tolist()}
            for r in self.rows
        ]
        return {
            "line": self.coefficients.line,
            "v_impact": self.v_impact,
            "exact": exact,
            "lammps": runs,
            "orders": self.orders(),
        }


def run_check(
    line: str, radius: float, density: float, v_impact: float | None = None, dt: float | None = None
) -> LammpsCheck:
    """Read ``line``, integrate the exact impact of two spheres (``radius`` [m], ``density``
    [kg/m³]) at ``v_impact`` [m/s] (default: 3 times the elastic pull_off v_s), and run LAMMPS at
    ``dt`` [s] (default: the exact contact time over 100), dt/2 and dt/4. Bad input is refused
    before LAMMPS starts."""
    coeff = parse(line)
    radius, density = check.real("radius", radius, low=0.0), check.real("density", density, low=0.0)
    pair = _pair(coeff, radius, density)
    if v_impact is None:
        v = 3.0 * float(jkr.sticking_velocity(pair, "pull_off"))
        if v == 0.0:
            raise check.InputError(
                "a Hertz pair (cohesion = 0) has no sticking velocity: give --speed"
            )
    else:
        v = check.real("speed", v_impact, low=0.0)
    if dt is not None:
        dt = check.real("dt", dt, low=0.0)
    why = lammps_reference.available()
    if why:
        raise check.InputError(
            f"LAMMPS cannot run here ({why}); install it with pip install 'lammps[mpi]'"
        )
    exact = simulate_impact(pair, v, separation="pull_off", damping=coeff.damping)
    t_c = float(exact.contact_time if math.isfinite(exact.contact_time) else 2.0 * exact.t_max)
    dt = t_c / 100.0 if dt is None else dt
    rows = [_lammps_row(pair, v, dt / k, t_c, [coeff.lammps_line()]) for k in REFINEMENTS]
    return LammpsCheck(coeff, pair, v, exact, rows)


def _pair(coeff: JKRCoefficients, radius: float, density: float) -> Pair:
    """Two equal spheres of the line's material (pair_coeff * * gives both types the same)."""
    sphere = Sphere(radius, Material(E=coeff.E, nu=coeff.nu, rho=density))
    return Pair(sphere, sphere, gamma=coeff.cohesion)


def _lammps_row(pair: Pair, v: float, dt: float, t_c: float, lines: list[str]) -> StepRow:
    """LAMMPS at step dt, the contact beginning at PHASES points of a step; stuck after 20 t_c."""
    max_steps = int(min(1e8, 20 * t_c / dt + 10))
    e_n = [
        lammps_reference.lammps_run(
            pair, v, dt, lines, phase=(j + 0.5) / PHASES, max_steps=max_steps
        )[0]
        for j in range(PHASES)
    ]
    return StepRow(dt, t_c / dt, np.array(e_n))
