"""How an impact's integration ended: one enumeration, one message each (as diffrax keeps its
``RESULTS``).

The compiled program (:mod:`dynamics.numerics.program`) returns each impact's status as a number
in its ``status`` column: the first five below. The simulation layer (:mod:`dynamics.simulation`)
adds ``energy_not_conserved`` where it checks an impact's energy balance, beside the program.
Every result carries its status; ``simulate_impacts(..., throw=False)`` returns a whole batch with
them instead of raising for the first failed impact.
"""

from __future__ import annotations

import enum


class Status(enum.IntEnum):
    """An impact's outcome. The numbers are those of the program's ``status`` column."""

    #: Both solves of the contact phase ended on their events, and every event was located.
    ok = 0
    #: A solve reached max_steps.
    out_of_steps = 1
    #: A solve failed otherwise: its step size was driven to zero.
    solver_failed = 2
    #: A Newton search did not find its event (very loose tolerances).
    event_not_located = 3
    #: A scale of the impact, v² or its kinetic energy is not a normal float within
    #: :data:`dynamics.physics.scaling.NORMAL` (the test of
    #: :func:`dynamics.physics.scaling.representable`): its numbers cannot be trusted.
    not_representable = 4
    #: The energy budget does not close: a residual past the error the impact's steps admit (at
    #: most :data:`dynamics.simulation.impact.ENERGY_ERROR_LIMIT` of its energy), e_n > 1 or off the
    #: elastic closed form past it, or a separation below v_s (checked beside the program:
    #: :func:`dynamics.simulation.impact.energy_budget`; for oblique impacts
    #: :data:`dynamics.simulation.oblique.BUDGET_FACTOR`).
    energy_not_conserved = 5


def message(
    status: Status, *, rtol: float, atol: float, max_steps: int, eta_n: float | None = None
) -> str:
    """Why an impact of ``status`` failed, and what to change, for solver settings ``rtol``,
    ``atol``, ``max_steps`` (``eta_n``: the damping coefficient of a damped impact, else None)."""
    tolerances = f"rtol = {rtol:g}, atol = {atol:g}"
    if status is Status.out_of_steps:
        text = (
            f"a solve reached max_steps = {max_steps}; raise max_steps or loosen rtol/atol "
            f"(now {tolerances})"
        )
        if eta_n is not None:
            text += (
                "; or the damping is so strong that the contact creeps towards equilibrium more "
                "slowly than max_steps allows (overdamped: an explicit solver's steps are bounded "
                f"by the damping rate; raise max_steps or lower eta_n, now {eta_n:g})"
            )
        return text
    return {
        Status.ok: "the integration ended on its events",
        Status.solver_failed: "the solver failed, its step size driven to zero; change "
        f"rtol/atol (now {tolerances})",
        Status.event_not_located: "an event was not located: at a loose tolerance one long step "
        f"back from a step end can miss it; tighten rtol/atol (now {tolerances})",
        Status.not_representable: "its scales under- or overflow: the speed is out of range for "
        "its pair",
        Status.energy_not_conserved: "the solver lost the energy balance; tighten rtol/atol "
        f"(now {tolerances})",
    }[status]
