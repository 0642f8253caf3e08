"""Oblique contact: Savkoor & Briggs's peeling of a JKR contact by a tangential force (8.123–8.131).

With a tangential force Ft on a no-slip contact (Mindlin's traction, 8.123) the energy release rate
gains a mode-II share. Equilibrium at fixed Fn and Ft, dU/da = 0 for the total potential energy

    U(a) = U_elastic + U_surface − Fn·alpha − Ft²/(16·G*·a)          (8.125–8.126)

gives the equivalent Hertz force (8.127–8.128), stable root,

    F̂n = Fn + 2Fc + sqrt(4·Fn·Fc + 4Fc² − (E*/(4G*))·Ft²),     a³ = 3R*·F̂n/(4E*)   (8.129),

so the contact shrinks as Ft grows. Peeling ends where the root vanishes, at
F̃t = 4·sqrt((G*/E*)·(Fn·Fc + Fc²)) (8.130), with the smallest radius ã³ = 3R*(Fn + 2Fc)/(4E*)
(8.131); beyond it there is no equilibrium and the contact peels off. The printed text lost the
square roots and a sign of these formulas; they are restored here and checked against the energy
(:func:`potential_energy`) in the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from . import validation as check
from .bodies import Pair
from .jkr import pull_off_force


@dataclass(frozen=True)
class ObliqueContact:
    """Equilibrium of a JKR contact under normal force Fn and tangential force Ft (SI).

    ``equilibrium`` is False when Ft exceeds the critical force (or Fn < −Fc): then there is no
    equilibrium, the contact peels off, and ``contact_radius`` and ``hertz_force`` are 0.
    """

    Fn: float
    Ft: float
    equilibrium: bool
    hertz_force: float
    contact_radius: float
    critical_tangential_force: float
    smallest_contact_radius: float
    tangential_displacement: float
    message: str = ""


def critical_tangential_force(pair: Pair, Fn: float) -> float:
    """F̃t = 4·sqrt((G*/E*)·(Fn·Fc + Fc²)) [N] (8.130): peeling ends here; 0 if Fn ≤ −Fc."""
    Fc = pull_off_force(pair)
    return 4.0 * math.sqrt(max(pair.G_eff / pair.E_eff * (Fn * Fc + Fc**2), 0.0))


def smallest_contact_radius(pair: Pair, Fn: float) -> float:
    """ã = (3R*(Fn + 2Fc)/(4E*))^(1/3) [m] (8.131), the contact radius at the critical force."""
    return float(
        np.cbrt(3.0 * pair.R_eff * max(Fn + 2.0 * pull_off_force(pair), 0.0) / (4.0 * pair.E_eff))
    )


def savkoor_briggs(pair: Pair, Fn: float, Ft: float) -> ObliqueContact:
    """Contact radius and equivalent Hertz force under Fn and |Ft| (8.127–8.131)."""
    Fn = check.real("Fn", Fn)
    Ft = abs(check.real("Ft", Ft))
    Fc = pull_off_force(pair)
    Ft_crit = critical_tangential_force(pair, Fn)
    a_min = smallest_contact_radius(pair, Fn)
    root = 4.0 * Fn * Fc + 4.0 * Fc**2 - pair.E_eff / (4.0 * pair.G_eff) * Ft**2
    if Fn < -Fc or root < 0.0:
        why = (
            "Fn < -Fc: no equilibrium even without a tangential force"
            if Fn < -Fc
            else (
                f"no equilibrium: contact peels off (Ft = {Ft:.6g} N exceeds the critical "
                f"{Ft_crit:.6g} N, 8.130)"
            )
        )
        return ObliqueContact(Fn, Ft, False, 0.0, 0.0, Ft_crit, a_min, 0.0, why)
    F_hat = Fn + 2.0 * Fc + math.sqrt(root)
    a = float(np.cbrt(3.0 * pair.R_eff * F_hat / (4.0 * pair.E_eff)))
    delta = Ft / (8.0 * pair.G_eff * a) if a > 0 else 0.0  # Ft = 8·G*·a·delta (8.124)
    return ObliqueContact(Fn, Ft, True, F_hat, a, Ft_crit, a_min, delta)


def traction(Ft: float, a: float, r: ArrayLike) -> float | np.ndarray:
    """No-slip tangential traction q(r) = Ft/(2·pi·a·sqrt(a² − r²)) [Pa] for 0 ≤ r < a (8.123)."""
    r = np.asarray(r, dtype=np.float64)
    if np.any((r < 0) | (r >= a)):
        raise check.InputError("r must lie inside the contact, 0 ≤ r < a")
    return Ft / (2.0 * math.pi * a * np.sqrt(a * a - r * r))


def potential_energy(pair: Pair, a: ArrayLike, Fn: float, Ft: float) -> float | np.ndarray:
    """Total potential energy U(a) [J] at fixed Fn and Ft, the function whose stationary point is
    the equilibrium (8.126). Built from the JKR loading path (Hertz to F̂n = 4E*a³/(3R*), then
    unloading at constant a with stiffness 2E*a), the surface energy −2·gamma·pi·a², the load's
    potential −Fn·alpha and the tangential term −Ft²/(16·G*·a) (8.125)."""
    a = np.asarray(a, dtype=np.float64)
    F_hat = 4.0 * pair.E_eff * a**3 / (3.0 * pair.R_eff)
    elastic = 0.4 * F_hat * a**2 / pair.R_eff - (F_hat**2 - Fn**2) / (4.0 * pair.E_eff * a)
    alpha = a**2 / pair.R_eff - (F_hat - Fn) / (2.0 * pair.E_eff * a)
    return (
        elastic - 2.0 * pair.gamma * math.pi * a**2 - Fn * alpha - Ft**2 / (16.0 * pair.G_eff * a)
    )
