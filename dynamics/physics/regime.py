"""DMT against JKR: the DMT pull-off force and the transition parameter (seed Box 8.3, 8.111–8.113).

* DMT pull-off force Fc = 4·pi·gamma·R* (8.111), 4/3 of JKR's 3·pi·gamma·R* (8.106).
* Tabor's parameter mu = (R*·w²/(E*²·s0³))^(1/3) (Tabor 1977), w = 2·gamma the work of adhesion and
  s0 the equilibrium separation.
* The seed's Muller et al. (1980) parameter (8.112) is printed as zeta = (32/3pi)·[Gamma²R*/(pi s0³
  E*²)] with Gamma the interfacial energy (8.113). The bracket is dimensionless with or without an
  exponent; the cube root, lost in extraction like the seed's other exponents, is restored here so
  that zeta is proportional to Tabor's mu, as all transition parameters of this family are:
  zeta = (32/(3·pi))·(Gamma²R*/(pi·s0³·E*²))^(1/3) = 2.316·mu with Gamma = w. The primary source
  could not be consulted from this project; docs/physics.md records the choice.
* Regimes (Johnson & Greenwood 1997, adhesion map, on Tabor's mu): DMT for mu < 0.1, JKR for mu > 5,
  transition between. The impact model integrates JKR contact: it does not hold in the DMT regime.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .bodies import Pair

DMT_BELOW, JKR_ABOVE = 0.1, 5.0
ZETA_PER_MU = 32.0 / (3.0 * math.pi) / math.pi ** (1.0 / 3.0)


class DMTRegimeWarning(UserWarning):
    """The pair lies in the DMT regime, where the JKR model does not hold."""


def dmt_pull_off_force(pair: Pair) -> float:
    """Fc = 4·pi·gamma·R* [N] (8.111)."""
    return 4.0 * math.pi * pair.gamma * pair.R_eff


def tabor_parameter(pair: Pair) -> float:
    """mu = (R*·w²/(E*²·s0³))^(1/3), w = 2·gamma, s0 = ``pair.s0``
    (:attr:`dynamics.physics.bodies.Pair.tabor_parameter`)."""
    return pair.tabor_parameter


def transition_parameter(pair: Pair) -> float:
    """zeta = (32/(3·pi))·(Gamma²·R*/(pi·s0³·E*²))^(1/3) with Gamma = w (8.112, cube root
    restored)."""
    return ZETA_PER_MU * tabor_parameter(pair)


def regime(pair: Pair) -> str:
    """ "DMT", "transition" or "JKR" by Tabor's parameter; "Hertz" without adhesion."""
    if pair.gamma == 0.0:
        return "Hertz"
    mu = tabor_parameter(pair)
    return "DMT" if mu < DMT_BELOW else "JKR" if mu > JKR_ABOVE else "transition"
