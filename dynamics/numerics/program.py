"""The compiled impact program: from a pair's effective properties and an impact speed to every
integrated number an :class:`~dynamics.physics.results.ImpactResult` reports, in one XLA call.

Each impact is one row of ``INPUTS`` (SI units). The program scales it
(:mod:`dynamics.physics.scaling`), integrates its contact phase
(:mod:`dynamics.numerics.integrator`) and builds the outcome from the integrated states, and returns
one row of ``COLUMNS``: the result fields, its ``status`` (dynamics.numerics.status) and the
impact's scales (for the trajectory, which is built outside).

Why one program, one array in and one out: at width one the fixed costs outweigh the solve. Each
argument and result buffer of a compiled call costs a few µs of dispatch (docs/performance.md),
against ~25 µs for a Tsit5 solve at rtol 1e-8, so the outcome is computed here, in float64 like
the rest, instead of in numpy after the call.

The closed form (Ws, e_n of the closed form, and the differences from it) is *not* computed here
but beside the program, from the pair (:func:`dynamics.simulation.impact.closed_form_beside`): a
check must not be able to share a fault with the program it checks, a program loaded from the disk
cache included (:mod:`dynamics.engine.cache`)."""

from __future__ import annotations

from dataclasses import fields
from functools import cache, partial

import numpy as np

from ..physics import contact as models
from ..physics.scaling import Scales, checked_quantities, impact_scales, normal
from .settings import Settings
from .status import Status

#: The normal force law of the program: the kernel of the registry's jkr entry
#: (dynamics.physics.contact; Hertz is its kappa = 0), as in dynamics.numerics.integrator.
NORMAL = models.JKR.kernel
#: One impact: effective radius, modulus and mass, surface energy gamma, speed, initial gap and the
#: damping coefficient eta_n of the program's damping model (dynamics.physics.contact; unused
#: without).
INPUTS = ("R_eff", "E_eff", "m_eff", "gamma", "v_impact", "gap", "eta_n")
#: The ImpactResult fields that come from the program (see ImpactResult for their meaning).
RESULTS = (
    "e_n",
    "v_rebound",
    "energy_loss",
    "kinetic_energy",
    "stuck",
    "t_contact",
    "t_max",
    "t_separation",
    "contact_time",
    "alpha_max",
    "force_max",
    "a_max",
    "alpha_end",
    "energy_drift",
    "steps",
    "W_branch",
    "W_damping",
    "energy_residual",
)
SCALES = tuple(f.name for f in fields(Scales))
COLUMNS = RESULTS + ("status",) + SCALES


def outcome(x, settings: Settings, packed: bool = False):
    """One impact: its row of COLUMNS, and with ``settings.samples`` also its dense output (s, v, t̃)
    of shape (3, 2·samples). Every reported state comes from the integration."""
    import jax.numpy as jnp

    from .integrator import (
        contact,  # diffrax only when a program is traced (see dynamics.numerics.settings)
    )

    R, E, m, gamma, v, gap, eta_n = (x[i] for i in range(len(INPUTS)))
    sc = impact_scales(R, E, m, gamma, v, xp=jnp)
    k, v0 = sc.kappa, v / sc.V
    damping = models.lookup("damping", settings.damping)
    beta = 0.0
    if damping.dissipative:
        beta = damping.beta(eta_n, m, sc.A, sc.T)
    sol = contact(k, v0, NORMAL.point(settings.separation, k), settings, beta, packed=packed)
    values = normal_values(sol, sc, v, m, gap, damping.dissipative)
    row = jnp.stack([jnp.asarray(values[name], dtype=jnp.float64) for name in COLUMNS])
    return (row, jnp.stack(sol.samples)) if settings.samples else (row,)


def normal_values(sol, sc: Scales, v, m, gap, damped: bool) -> dict:
    """The result fields of the head-on contact ``sol`` (an integrator.ContactSolution) of an
    impact at speed v of effective mass m, scales sc, initial gap ``gap``, and its status and
    scales: the columns of COLUMNS, by name (the oblique program reports these too)."""
    import jax.numpy as jnp

    k, v0 = sc.kappa, v / sc.V
    separated = sol.separated
    v_rebound = jnp.where(separated, -sol.v_end * sc.V, 0.0)
    kinetic = 0.5 * m * v * v
    energy_loss = 0.5 * m * (v - v_rebound) * (v + v_rebound)
    e_n = v_rebound / v
    t_contact = gap / v
    contact_time = jnp.where(separated, sol.t_end * sc.T, jnp.inf)
    # First integral ½v² + Ũ(s) + W̃ at both event states (v = 0 at maximum compression) minus its
    # value at contact; the larger deviation is reported. W̃ (damping) is zero without damping.
    u_contact = NORMAL.potential(NORMAL.point("contact", k), k)
    start = 0.5 * v0**2 + u_contact
    drifts = (  # (v_max is zero unless the pair settled while loading: integrator.SETTLED)
        0.5 * sol.v_max**2 + NORMAL.potential(sol.s_max, k) - start,
        0.5 * sol.v_end**2 + NORMAL.potential(sol.s_end, k) - start,
    )
    if damped:
        drifts = (drifts[0] + sol.w_max, drifts[1] + sol.w_end)
    drift = sc.energy * jnp.where(jnp.abs(drifts[0]) > jnp.abs(drifts[1]), *drifts)
    # The energy budget KE_in − KE_out = W_branch + W_damping, each term from the integrated end
    # state: W_branch is the energy left on the branch (at separation the work of separation Ws of
    # the rule, 8.114–8.115; for a bound pair what it holds at its end, the turning point in
    # tension, or where a damped pair settled, with its motion's energy then: integrator.SETTLED).
    held = jnp.where(sol.settled, 0.5 * sol.v_end**2, 0.0)  # (at a turning point v_end = 0)
    w_branch = sc.energy * (NORMAL.potential(sol.s_end, k) - u_contact + held)
    w_damping = sc.energy * sol.w_end
    values = dict(
        e_n=e_n,
        v_rebound=v_rebound,
        energy_loss=energy_loss,
        kinetic_energy=kinetic,
        stuck=~separated,
        t_contact=t_contact,
        t_max=t_contact + sol.t_max * sc.T,
        t_separation=t_contact + contact_time,
        contact_time=contact_time,
        alpha_max=sc.alpha0 * NORMAL.approach(sol.s_max, k),
        force_max=sc.F0 * NORMAL.force(sol.s_max, k),
        a_max=sc.A * sol.s_max**2,
        alpha_end=sc.alpha0 * NORMAL.approach(sol.s_end, k),
        energy_drift=drift,
        steps=sol.steps,
        status=jnp.where(_representable(v, kinetic, sc), sol.status, int(Status.not_representable)),
        W_branch=w_branch,
        W_damping=w_damping,
        energy_residual=energy_loss - w_branch - w_damping,
        **{name: getattr(sc, name) for name in SCALES},
    )
    return values


def _representable(v, kinetic, sc: Scales):
    import jax.numpy as jnp

    return normal(checked_quantities(v, kinetic, sc, xp=jnp), xp=jnp)


def impacts(x, settings: Settings, one_kernel_if_single: bool = False):
    """:func:`outcome` over the rows of ``x``, shape (width, len(INPUTS)): a tuple of the
    (width, len(COLUMNS)) rows and, with ``settings.samples``, the (width, n, 2·samples) samples
    of the n components of the contact state (integrator.state_size). With
    ``one_kernel_if_single`` a program of one impact is traced as :func:`one_kernel` (the engine
    asks for it where it helps: dynamics.engine.runtime.one_kernel_helps)."""
    from .integrator import over_batch, state_size  # diffrax only when a program is traced

    run = partial(over_batch, partial(outcome, settings=settings))
    if x.shape[0] > 1 or not one_kernel_if_single:
        return run(x)  # (as one kernel a batch ran no faster, and compiled ~0.2 s slower)
    # one impact: one kernel, 2–3× cheaper a call, and no slower to compile
    import jax

    shapes = [jax.ShapeDtypeStruct((1, len(COLUMNS)), x.dtype)]
    if settings.samples:
        n = state_size(settings.damping)
        shapes.append(jax.ShapeDtypeStruct((1, n, 2 * settings.samples), x.dtype))
    return one_kernel(run, x, tuple(shapes))


def one_kernel(function, x, shapes):
    """``function(x)``, which returns arrays of ``shapes`` (a pytree of ``jax.ShapeDtypeStruct``),
    traced as the body of a while loop that runs exactly once, so that on the package's own CPU
    client (dynamics.engine.runtime) the compiled program is one kernel (the small-loop option
    compiles the loop into one function).

    Why: XLA:CPU runs a program's top-level operations as a graph on its thread pool unless every
    buffer they use is at most 512 bytes (``ThunkExecutor``'s threshold, not an option). Dopri8's
    Runge–Kutta matrix, 14 × 14 floats, is such a buffer, so the ~46 small operations around the
    solver loops ran concurrently, and waking the pool's threads cost more than the work: a
    single-impact call took ~145 µs on two free cores and ~57 µs pinned to one. As one kernel
    there is nothing to run concurrently: ~47 µs either way (measured, docs/numerics.md).

    The loop runs on a Boolean, not a counter, and XLA (jaxlib 0.10) keeps it; the tests check
    that the compiled program stays one kernel. ``shapes`` is given, not found by
    ``jax.eval_shape``, which would trace ``function`` a second time (~0.4 s)."""
    import jax
    import jax.numpy as jnp

    zeros = jax.tree.map(lambda s: jnp.zeros(s.shape, s.dtype), shapes)
    _, out = jax.lax.while_loop(
        lambda carry: ~carry[0],
        lambda _: (jnp.ones((), dtype=bool), function(x)),
        (jnp.zeros((), dtype=bool), zeros),
    )
    return out


@cache
def jitted():
    """:func:`impacts` under ``jax.jit`` with static settings (JAX imported on first use)."""
    import jax

    return jax.jit(impacts, static_argnames=("settings", "one_kernel_if_single"))


def pack(n: int, **columns) -> np.ndarray:
    """The (n, len(INPUTS)) rows of ``n`` impacts from their INPUTS given by name (arrays of n
    values, or one value for all); every input must be given, and nothing else."""
    if set(columns) != set(INPUTS):
        raise KeyError(
            f"give exactly the inputs {INPUTS}; missing {sorted(set(INPUTS) - set(columns))}, "
            f"unknown {sorted(set(columns) - set(INPUTS))}"
        )
    if n == 1 and all(type(columns[name]) is float for name in INPUTS):  # one impact's floats
        return np.array([[columns[name] for name in INPUTS]])
    rows = np.empty((n, len(INPUTS)))
    for i, name in enumerate(INPUTS):
        rows[:, i] = columns[name]
    return rows


def column(rows: np.ndarray, name: str) -> np.ndarray:
    """The column ``name`` of COLUMNS from rows returned by :func:`impacts`."""
    return rows[..., COLUMNS.index(name)]
