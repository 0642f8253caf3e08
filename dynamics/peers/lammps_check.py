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
log2 of the ratio of successive largest errors.

Why a measured order can differ from 1 (:meth:`LammpsCheck.diagnosis` says which applies): the
error of one run is the sum of two step-end errors, the contact's (set by the onset phase) and the
break's, whose place in its step is the onset phase plus the fractional part of t_c/dt. Where
t_c/dt is not a whole number that fraction changes as dt halves (11.8, 23.6, 47.2 steps: 0.8, 0.6,
0.2), so the worst of the sampled onsets is a different combination of the two errors at each dt,
and the largest error may even change sign from one dt to the next: their ratio is then not the
ratio of one error. With t_c/dt whole at every dt (the default dt = t_c/100) the orders read
1.00–1.05, down to 12 steps a contact (measured, viscoelastic damping).

:func:`write` puts the check's table (CSV and JSON, with units) and its convergence figure into a
folder.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..physics import jkr
from ..physics import validation as check
from ..physics.bodies import Pair
from ..physics.results import ImpactResult
from ..simulation.impact import simulate_impact
from . import lammps_reference
from .lammps_coeff import JKRCoefficients, parse

#: Onsets of contact, spread evenly over one step, at which each time step is run.
PHASES = 16
#: The time steps run: the user's and these fractions of it.
REFINEMENTS = (1, 2, 4)
#: The order of the error expected (the force jumps are seen at step ends), and how far a measured
#: order may lie from it before the check says why.
EXPECTED_ORDER = 1.0
ORDER_TOLERANCE = 0.1
#: The columns of the table :func:`write` writes, a LAMMPS run a row, and their units.
COLUMNS = {
    "dt": "s",
    "steps_per_contact": "1",
    "onset_phase": "1",
    "e_n": "1",
    "de_n": "1",
    "loss_over_KE": "1",
}


@dataclass(frozen=True)
class StepRow:
    dt: float
    steps_per_contact: float
    e_n: np.ndarray  # LAMMPS's e_n for each onset phase (0 where it stuck)

    def errors(self, exact: float) -> np.ndarray:
        return self.e_n - exact

    def worst(self, exact: float) -> float:
        """The largest error by size, with its sign."""
        errors = self.errors(exact)
        return float(errors[np.argmax(np.abs(errors))])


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
        return "\n".join([*lines, "", self.text_orders()])

    def text_orders(self) -> str:
        """The orders measured, the order expected and why, and why they differ (where they do)."""
        orders = ", ".join(f"{o:.2f}" for o in self.orders())
        why = self.diagnosis()
        return (
            f"Order of the error (log2 of successive max |de_n|): {orders} (first order "
            "expected: the force jumps at contact and at the break are seen at step ends)"
            + (f"\n{why}" if why else "")
        )

    def diagnosis(self) -> str | None:
        """Why a measured order differs from EXPECTED_ORDER by more than ORDER_TOLERANCE (see the
        module docstring): the break's place in its step, set by the fraction of t_c/dt, changes
        with dt; and the largest error changing sign between successive dt. None where every order
        is near 1."""
        orders = self.orders()
        if all(abs(o - EXPECTED_ORDER) <= ORDER_TOLERANCE for o in orders):
            return None
        x = float(self.exact.e_n)
        steps = [r.steps_per_contact for r in self.rows]
        fractions = [s - math.floor(s) for s in steps]
        whole = all(min(f, 1.0 - f) < 0.01 for f in fractions)
        parts = [
            f"Why the orders are not {EXPECTED_ORDER:g}: t_c/dt = "
            + ", ".join(f"{s:.1f}" for s in steps)
            + " steps"
        ]
        if not whole:
            parts.append(
                "; the break falls at another point of its step at each dt (the fractions "
                + ", ".join(f"{f:.2f}" for f in fractions)
                + " of a step), so the worst of the onsets is another combination of the "
                "contact's and the break's errors at each dt"
            )
        worst = [r.worst(x) for r in self.rows]
        flips = [
            f"{a:+.2e} at dt = {r.dt:.3g} s, {b:+.2e} at {q.dt:.3g} s"
            for (r, a), (q, b) in zip(zip(self.rows, worst), zip(self.rows[1:], worst[1:]))
            if a * b < 0
        ]
        if flips:
            parts.append(
                "; the largest error changes sign ("
                + "; ".join(flips)
                + "): the ratio is then of two different errors, not of one as dt halves"
            )
        if whole:
            parts.append("; t_c/dt is whole: with so few steps a contact the dt² terms still count")
        else:
            suggested = self.rows[0].dt * steps[0] / max(1, round(steps[0]))
            parts.append(
                f". With t_c/dt whole at every dt, e.g. --dt {suggested:.6g} "
                f"({max(1, round(steps[0]))} steps a contact), the orders come out near 1"
            )
        return "".join(parts)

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
            "expected_order": EXPECTED_ORDER,
            "diagnosis": self.diagnosis(),
            "units": {
                "v_impact": "m/s",
                "dt": "s",
                "steps_per_contact": "1",
                "e_n": "1",
                "energy_loss": "J",
                "W_branch": "J",
                "W_damping": "J",
                "energy_residual": "J",
                "orders": "1",
            },
        }

    def table(self) -> list[dict[str, float]]:
        """Every LAMMPS run, a row each: COLUMNS."""
        x = float(self.exact.e_n)
        return [
            {
                "dt": r.dt,
                "steps_per_contact": r.steps_per_contact,
                "onset_phase": (j + 0.5) / PHASES,
                "e_n": float(e),
                "de_n": float(e) - x,
                "loss_over_KE": 1.0 - float(e) ** 2,
            }
            for r in self.rows
            for j, e in enumerate(r.e_n)
        ]


#: The files :func:`write` writes, the figure's without its suffix.
FILES = ("lammps_check.csv", "lammps_check.json", "convergence")


def write(
    check: LammpsCheck, folder: Path, formats: Sequence[str] = ("png",), dpi: int = 120
) -> list[str]:
    """The check's files in ``folder``: ``lammps_check.csv`` (a LAMMPS run a line, each header
    naming its unit), ``lammps_check.json`` (:meth:`LammpsCheck.as_dict`, units included) and the
    convergence figure in ``formats`` at ``dpi``. Returns the names. (The caller writes into a
    staging folder and swaps it in: dynamics.cli.)"""
    table, csv_name, json_name = check.table(), FILES[0], FILES[1]
    with open(folder / csv_name, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow([f"{name} [{unit}]" for name, unit in COLUMNS.items()])
        writer.writerows([[repr(row[name]) for name in COLUMNS] for row in table])
    (folder / json_name).write_text(json.dumps(_finite(check.as_dict()), indent=1) + "\n")
    figures = [f"{FILES[2]}.{fmt}" for fmt in formats]
    _convergence_figure(check, [folder / name for name in figures], dpi)
    return [csv_name, json_name, *figures]


def _finite(value):
    """``value`` with NaN and infinity as None: JSON has neither."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def _convergence_figure(check: LammpsCheck, paths: Sequence[Path], dpi: int) -> None:
    """max |de_n| against dt, log–log, every onset's |de_n| beside it, and a first-order
    reference slope through the finest step's point; the orders and any diagnosis in the title
    and legend."""
    from matplotlib.figure import Figure  # (only when drawing: ~0.3 s to import)

    x = float(check.exact.e_n)
    dt = np.array([r.dt for r in check.rows])
    worst = np.array([float(np.max(np.abs(r.errors(x)))) for r in check.rows])
    fig = Figure(figsize=(6.4, 4.8))
    ax = fig.subplots()
    for k, r in enumerate(check.rows):
        errors = np.abs(r.errors(x))
        errors = errors[errors > 0]  # (an exact zero has no place on a log axis)
        ax.plot(
            np.full(errors.size, r.dt),
            errors,
            "_",
            ms=8,
            color="0.6",
            label=f"|de_n| of each of the {PHASES} contact onsets" if k == 0 else None,
        )
    orders = ", ".join(f"{o:.2f}" for o in check.orders())
    ax.loglog(dt, worst, "o-", color="C3", label=f"max |de_n| (orders {orders})")
    ax.loglog(
        dt,
        worst[-1] * (dt / dt[-1]) ** EXPECTED_ORDER,
        "k--",
        lw=1,
        label="first order (slope 1), expected: force jumps seen at step ends",
    )
    ax.set_xticks(dt, [f"{d:.3g}" for d in dt])  # the steps run, not a decade's ticks
    ax.minorticks_off()
    ax.set(
        xlabel="LAMMPS time step dt [s]",
        ylabel="|e_n(LAMMPS) − e_n(exact)|",
        title="LAMMPS jkr against the exact impact: convergence",
    )
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    for path in paths:
        metadata = {"svg": {"Date": None}, "pdf": {"CreationDate": None}}.get(path.suffix[1:])
        fig.savefig(path, dpi=dpi, format=path.suffix[1:], metadata=metadata)


def run_check(
    line: str, radius: float, density: float, v_impact: float | None = None, dt: float | None = None
) -> LammpsCheck:
    """Read ``line``, integrate the exact impact of two spheres (``radius`` [m], ``density``
    [kg/m³]) at ``v_impact`` [m/s] (default: 3 times the elastic pull_off v_s), and run LAMMPS at
    ``dt`` [s] (default: the exact contact time over 100), dt/2 and dt/4. Bad input is refused
    before LAMMPS starts."""
    coeff = parse(line)
    pair, v = pair_and_speed(coeff, radius, density, v_impact)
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


def pair_and_speed(
    coeff: JKRCoefficients, radius: float, density: float, v_impact: float | None
) -> tuple[Pair, float]:
    """Two equal spheres of the line's material (``radius`` [m], ``density`` [kg/m³], checked) and
    the impact speed: ``v_impact`` checked, or by default 3 times the elastic pull_off v_s."""
    radius, density = check.real("radius", radius, low=0.0), check.real("density", density, low=0.0)
    pair = coeff.pair(radius, density)
    if v_impact is not None:
        return pair, check.real("speed", v_impact, low=0.0)
    v = 3.0 * float(jkr.sticking_velocity(pair, "pull_off"))
    if v == 0.0:
        raise check.InputError("a Hertz pair (cohesion = 0) has no sticking velocity: give --speed")
    return pair, v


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
