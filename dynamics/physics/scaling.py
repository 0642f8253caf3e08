"""Dimensionless variables for the solver (see :mod:`dynamics.physics.branch` for the force law in
them).

The contact-radius scale A is chosen per impact so that every state variable is of order one:
A is the larger of the JKR scale ``(pi·gamma·R*²/E*)^(1/3)`` and the Hertz scale of the impact,
``(m*·v²·R*²/E*)^(1/5)`` (at which the impact energy is of order ``E*·A⁵/R*²``). The derived
scales are the approach ``alpha0 = A²/R*``, force ``F0 = E*·A³/R*``, energy ``F0·alpha0``,
velocity ``V = sqrt(F0·alpha0/m*)`` and time ``T = alpha0/V``; with them the equation of motion
``m*·alpha'' = -Fn`` reads ``α̃'' = -F̃``. kappa = (A_JKR/A)^(3/2) lies in [0, 1]: 1 when adhesion
sets the scale, 0 for Hertz (gamma = 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING, TypeAlias

import numpy as np

from .validation import admitted_range

#: The magnitudes a derived quantity must lie within: normal floats, with room for the products the
#: scaling forms of them.
NORMAL = (1e-300, 1e300)

if TYPE_CHECKING:
    import jax

    #: A float, or a numpy or JAX array of them.
    Real: TypeAlias = float | np.ndarray | jax.Array


@dataclass(frozen=True)
class Scales:
    """Scales of one impact or of a batch (array fields broadcast together)."""

    A: np.ndarray  # [m]
    kappa: np.ndarray
    alpha0: np.ndarray
    F0: np.ndarray
    energy: np.ndarray
    V: np.ndarray
    T: np.ndarray


def representable(R: Real, E: Real, m: Real, gamma: Real, v: Real) -> np.ndarray:
    """Where impacts at speeds ``v`` have every scale of :func:`impact_scales`, v² and the kinetic
    energy m*·v²/2 within :data:`NORMAL` (normal floats with room for the
    products the solver forms): only there can they be simulated without under- or overflow. The
    compiled program evaluates the same expressions (:func:`checked_quantities`, :func:`normal`)."""
    with np.errstate(all="ignore"):
        sc = impact_scales(R, E, m, gamma, v)
        v = np.asarray(v, dtype=np.float64)
        return normal(checked_quantities(v, 0.5 * np.asarray(m) * v * v, sc))


def checked_quantities(v, kinetic, sc: Scales, xp=np):
    """v², the kinetic energy and the scales of impacts at speeds ``v``, stacked (quantities ×
    impacts): what must be normal floats for an impact to be simulated."""
    return xp.stack(
        xp.broadcast_arrays(v * v, kinetic, sc.A, sc.alpha0, sc.F0, sc.energy, sc.V, sc.T)
    )


def normal(values, xp=np):
    """Where every row of ``values`` (quantities × impacts) lies within
    :data:`NORMAL`."""
    return xp.asarray(((values >= NORMAL[0]) & (values <= NORMAL[1])).all(axis=0))


def speed_range(R: float, E: float, m: float, gamma: float) -> tuple[float, float]:
    """The lowest and highest speed [m/s] that :func:`representable` admits for one pair, for
    error messages."""
    return admitted_range(lambda v: representable(R, E, m, gamma, v))


def jkr_length(R, E, gamma, xp=np):
    """The JKR contact-radius scale (pi·gamma·R*²/E*)^(1/3) [m]; zero for gamma = 0."""
    return xp.cbrt(np.pi * gamma * R**2 / E)


def impact_scales(R: Real, E: Real, m: Real, gamma: Real, v: Real, xp: ModuleType = np) -> Scales:
    """Scales for impacts at speed ``v`` of pairs with effective R*, E*, m* and surface energy
    gamma.

    ``xp`` is the array module: numpy, or jax.numpy inside a compiled program
    (dynamics.numerics.program)."""
    R, E, m, gamma, v = xp.broadcast_arrays(
        *(xp.asarray(x, dtype=np.float64) for x in (R, E, m, gamma, v))
    )
    a_jkr = jkr_length(R, E, gamma, xp)
    a_hertz = (m * v**2 * R**2 / E) ** 0.2
    A = xp.maximum(a_jkr, a_hertz)
    alpha0 = A**2 / R
    F0 = E * A**3 / R
    energy = F0 * alpha0
    V = xp.sqrt(energy / m)
    return Scales(
        A=A, kappa=(a_jkr / A) ** 1.5, alpha0=alpha0, F0=F0, energy=energy, V=V, T=alpha0 / V
    )
