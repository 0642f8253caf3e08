"""Plain-text tables of a scene run: the pair's constants, outcomes, and the verification table."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..physics import regime
from ..physics.bodies import Pair, Wall
from ..physics.jkr import JKRConstants
from ..physics.results import ImpactResult
from .failures import OK, succeeded


def constants_table(pair: Pair, c: JKRConstants, separation: str) -> str:
    body2 = "flat wall" if isinstance(pair.body2, Wall) else f"R2 = {pair.body2.radius:.4g} m"
    rows = [
        (
            "bodies",
            f"R1 = {pair.body1.radius:.4g} m, {body2}"
            if not isinstance(pair.body1, Wall)
            else f"wall, {body2}",
        ),
        ("R*, E*, m*", f"{pair.R_eff:.6g} m, {pair.E_eff:.6g} Pa, {pair.m_eff:.6g} kg"),
        ("gamma (w = 2 gamma)", f"{pair.gamma:.6g} J/m^2 ({pair.work_of_adhesion:.6g} J/m^2)"),
        ("pull-off force Fc = 3 pi gamma R*", f"{c.Fc:.6g} N"),
        ("a0, a_c, a_s", f"{c.a0:.6g} m, {c.a_c:.6g} m, {c.a_s:.6g} m"),
        ("alpha_c, alpha_s", f"{c.alpha_c:.6g} m, {c.alpha_s:.6g} m"),
        (
            f"Ws, v_s ({separation})",
            f"{c.work_of_separation(separation):.6g} J, {c.sticking_velocity(separation):.6g} m/s",
        ),
        (
            "DMT/JKR transition (Muller et al. 1980; Tabor 1977)",
            f"zeta = {regime.transition_parameter(pair):.4g} "
            f"(Tabor mu = {regime.tabor_parameter(pair):.4g},"
            f" s0 = {pair.s0:.3g} m): {regime.regime(pair)} regime",
        ),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k:<{width}}  {v}" for k, v in rows)


def regime_warning(pair: Pair) -> str | None:
    """A warning line when the JKR model integrated here does not hold for the pair."""
    if regime.regime(pair) != "DMT":
        return None
    return (
        "WARNING: this pair is in the DMT regime "
        f"(Tabor mu = {regime.tabor_parameter(pair):.3g} < {regime.DMT_BELOW}): "
        "the JKR model does not hold; the DMT pull-off force would be "
        f"{regime.dmt_pull_off_force(pair):.4g} N (Derjaguin, Muller & Toporov 1975)"
    )


def verification_table(r: ImpactResult, v_stick: float, contact_time_quadrature: np.ndarray) -> str:
    """One row per impact: integrated against closed form, with the contact time against quadrature,
    and the energy budget's residual (KE_in − KE_out − W_branch − W_damping)/KE. A failed impact's
    row holds its status and the closed form: its integrated fields are NaN, no result."""
    # with damping the closed form beside the integration is the elastic one: said in the header
    closed_form = "e_n (elastic)" if r.damping != "none" else "e_n (closed)"
    head = (
        f"{'v/v_s':>9} {'e_n (sim)':>17} {closed_form:>17} {'de_n':>9} {'E loss [J]':>12}"
        f" {'Ws [J]':>12} {'(dE-Ws)/KE':>10} {'W_damp [J]':>11} {'resid/KE':>9} {'t_c [s]':>12}"
        f" {'dt_c/t_c':>9} {'steps':>5}"
    )
    lines = [head, "-" * len(head)]
    # the columns as Python floats, computed as whole arrays (a row per r[i] was most of the
    # table's time in a 2000-speed sweep)
    with np.errstate(divide="ignore", invalid="ignore"):
        column = {
            "ratio": np.asarray(r.v_impact) / v_stick,
            "residual": np.asarray(r.energy_residual) / np.asarray(r.kinetic_energy),
            "dW": np.asarray(r.dW) / np.asarray(r.kinetic_energy),
            "dt": np.asarray(r.contact_time) / np.asarray(contact_time_quadrature) - 1.0,
        }
    names = ("stuck", "e_n", "e_n_closed", "de_n", "energy_loss", "Ws", "W_damping")
    column |= {name: np.asarray(getattr(r, name)) for name in names + ("contact_time", "steps")}
    statuses = np.broadcast_to(np.asarray(r.status, dtype=str), (len(r),)).tolist()
    rows = zip(*(np.atleast_1d(c).tolist() for c in column.values()))
    for row, status in zip(rows, statuses):
        ratio, residual, dW, dt, stuck, e_n, closed, de_n, loss, Ws, W_d, t_c, steps = row
        steps = int(steps)
        closed_text = "stuck" if closed == 0.0 else f"{closed:.14f}"
        if status != OK:  # no result: its status where the integrated numbers would be
            lines.append(f"{ratio:>9.4g} {status:>17} {closed_text:>17}")
            continue
        if stuck:  # (with damping the elastic closed form may still rebound)
            lines.append(
                f"{ratio:>9.4g} {'stuck':>17} {closed_text:>17} {'':>9}"
                f" {loss:>12.5e} {Ws:>12.5e} {'':>10} {W_d:>11.4e}"
                f" {residual:>9.1e} {'inf':>12} {'':>9}"
                f" {steps:>5}"
            )
            continue
        lines.append(
            f"{ratio:>9.4g} {e_n:>17.14f} {closed:>17.14f} {de_n:>9.1e}"
            f" {loss:>12.5e} {Ws:>12.5e} {dW:>10.1e} {W_d:>11.4e}"
            f" {residual:>9.1e} {t_c:>12.5e} {dt:>9.1e} {steps:>5}"
        )
    return "\n".join(lines)


def scene_header(scene, constants: JKRConstants) -> list[str]:
    """The first lines of a scene run's report: the scene, its rule and the pair's constants (a
    DMT warning goes to stderr, not here: dynamics.cli)."""
    return [
        f"jkr-impact: {scene.name} ({scene.source}), separation rule {scene.separation!r}",
        constants_table(scene.pair, constants, scene.separation),
    ]


def outcomes_table(o: Mapping[str, np.ndarray], v_stick: float) -> str:
    head = (
        f"{'v/v_s':>9} {'v [m/s]':>12} {'e_n':>10} {'v_r [m/s]':>12} {'E loss [J]':>12}"
        f" {'alpha_max [m]':>14} {'F_max [N]':>12}"
    )
    lines = [head, "-" * len(head)]
    for i in range(o["v_impact"].size):
        e = "stuck" if o["stuck"][i] else f"{o['e_n'][i]:.8f}"
        lines.append(
            f"{o['v_impact'][i] / v_stick:>9.4g} {o['v_impact'][i]:>12.5e} {e:>10}"
            f" {o['v_rebound'][i]:>12.5e} {o['energy_loss'][i]:>12.5e} {o['alpha_max'][i]:>14.5e}"
            f" {o['force_max'][i]:>12.5e}"
        )
    return "\n".join(lines)


def summary_line(r: ImpactResult) -> str:
    """The largest deviations from the closed form, over the impacts that succeeded (a failed
    one's fields are NaN: no result; a NaN of one that succeeded shows), and the timing."""
    t = r.timing
    if t is None:
        raise ValueError("the result has no timing: it did not come from a simulate_impacts call")
    ok = succeeded(r.status, len(r))
    count = int(ok.sum())
    if count:
        kinetic = np.asarray(r.kinetic_energy)[ok]
        de = np.abs(np.where(r.stuck, 0.0, r.de_n)[ok]).max()
        dw = np.abs(np.asarray(r.dW)[ok] / kinetic).max()
        budget = np.abs(np.asarray(r.energy_residual)[ok] / kinetic).max()
        # with damping the elastic closed form is no reference: de_n and dE - Ws are what the
        # damping does, and the energy budget is the check
        effect = " (the effect of damping)" if r.damping != "none" else ""
        deviations = (
            f"max |de_n| = {de:.2e}, max |dE - Ws|/KE = {dw:.2e}{effect}, "
            f"max |energy budget residual|/KE = {budget:.2e}"
        )
    else:
        deviations = "none succeeded"
    failed = f" ({len(r) - count} failed, left out)" if 0 < count < len(r) else ""
    return (
        f"{len(r)} impacts{failed}: {deviations}; {programs_made(t)}, run {t['run']:.3f} s "
        f"({1e6 * t['run'] / len(r):.1f} us per impact)"
    )


def programs_made(timing: dict) -> str:
    """How the run's programs were made, in the engine's words (``timing["programs"]``: one
    "compiled" or "loaded" from the cache per program made; none where this process had them),
    and the seconds it took: "loaded 1 program 0.05 s", "compiled 1 program 1.03 s"."""
    made = timing.get("programs", [])
    counts = [(how, made.count(how)) for how in ("compiled", "loaded") if how in made]
    if not counts:
        return "program already in memory"
    words = " and ".join(f"{how} {n} program{'s' * (n > 1)}" for how, n in counts)
    return f"{words} {timing['compile']:.2f} s"


def summary_table(summary: dict) -> str:
    """One row per column of a streamed sweep's table: unit, and minimum, mean and maximum of its
    finite values (or the count of true values of a flag, or of each label of a string column)."""
    head = f"{'field':<24} {'unit':>5} {'min':>13} {'mean':>13} {'max':>13} {'not finite':>10}"
    lines = [head, "-" * len(head)]
    for name, c in summary["columns"].items():
        if "true" in c:
            lines.append(f"{name:<24} {c['unit']:>5} {'':>52}  true: {c['true']}")
        elif "counts" in c:  # a label (status, regime): how many impacts have each
            counts = ", ".join(f"{label}: {n}" for label, n in c["counts"].items())
            lines.append(f"{name:<24} {c['unit']:>5} {'':>52}  {counts}")
        elif c.get("finite"):
            lines.append(
                f"{name:<24} {c['unit']:>5} {c['min']:>13.6g} {c['mean']:>13.6g}"
                f" {c['max']:>13.6g} {c['not_finite']:>10}"
            )
        elif "finite" in c:
            lines.append(f"{name:<24} {c['unit']:>5} {'none finite':>41} {c['not_finite']:>10}")
    return "\n".join(lines)


def checks_line(checks: dict) -> str:
    """The integration against the closed form over the whole sweep."""
    parts = [
        f"max |de_n| = {checks['max_abs_de_n']:.2e}",
        f"max |dE - Ws|/KE = {checks['max_abs_dW_over_KE']:.2e}",
    ]
    if "max_abs_dt_c_over_t_c" in checks:
        parts.append(f"max |dt_c/t_c| = {checks['max_abs_dt_c_over_t_c']:.2e}")
    return (
        f"Integration against the closed form: {', '.join(parts)}; "
        f"at most {checks['max_steps']:.0f} steps"
    )
