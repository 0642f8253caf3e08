"""Rigid spheres: Hamaker's van der Waals interaction (seed eqs 8.90–8.93) and Table 8.2.

W(s) = −A·R*/(6s) (8.92) and F(s) = −dW/ds = −A·R*/(6s²) (8.93) at surface separation s, written
here with the project's sign convention (force positive when repulsive: the van der Waals force is
attractive, so negative). Both are refused below the cut-off separation s0 = 1.65e-10 m
(Israelachvili 1991), where the law diverges and no longer describes real surfaces.

Table 8.2 (Bergström 1997): Hamaker constants of 22 materials against silica, silicon nitride,
alumina and mica, in vacuum and in water, parsed from the seed's run-together digits. The seed's
header says "Silica Nitride"; silicon nitride is meant. BaTiO3 against mica in vacuum (21.40) looks
out of line with its row; it is kept as printed.
"""

from __future__ import annotations

import csv
import math
import unicodedata
from functools import cache
from importlib import resources

import numpy as np
from numpy.typing import ArrayLike

from . import validation as check

#: Israelachvili's cut-off separation [m]: the Hamaker law is not used below it.
CUTOFF = 1.65e-10
COUNTERPARTS = ("silica", "silicon_nitride", "alumina", "mica")
MEDIA = ("vacuum", "water")
_COUNTERPART_ALIASES = {
    "silica nitride": "silicon_nitride",
    "silicon nitride": "silicon_nitride",
    "si3n4": "silicon_nitride",
    "sio2": "silica",
    "al2o3": "alumina",
}


def _key(name: str) -> str:
    """Case-, dash- and Greek-insensitive form of a material name ("6H–SiC" = "6h-sic",
    "β" = "beta")."""
    text = (
        unicodedata.normalize("NFKC", name)
        .replace("β", "beta-")
        .replace("–", "-")
        .replace("—", "-")
    )
    return "".join(ch for ch in text.lower() if ch.isalnum())


@cache
def table() -> dict[str, dict[tuple[str, str], float]]:
    """Table 8.2 as {material: {(counterpart, medium): A [J]}} (the file holds units of 1e-20 J)."""
    text = (
        resources.files(__package__)
        .joinpath("data/hamaker_table_8_2.csv")
        .read_text(encoding="utf-8")
    )
    rows = list(csv.DictReader(text.splitlines()))
    return {
        row["material"]: {
            (c, m): float(row[f"{m}_{c}"]) * 1e-20 for c in COUNTERPARTS for m in MEDIA
        }
        for row in rows
    }


def materials() -> list[str]:
    return list(table())


def hamaker(material: str, against: str = "silica", medium: str = "vacuum") -> float:
    """Hamaker constant [J] of ``material`` against ``against`` across ``medium`` (Table 8.2)."""
    by_key = {_key(name): name for name in table()}
    if _key(material) not in by_key:
        raise check.InputError(
            f"material = {material!r} is not in Table 8.2; known: {', '.join(table())}"
        )
    counterpart = _COUNTERPART_ALIASES.get(
        against.lower().replace("_", " "), against.lower().replace(" ", "_")
    )
    check.choice("against", counterpart, COUNTERPARTS)
    check.choice("medium", medium, MEDIA)
    return table()[by_key[_key(material)]][(counterpart, medium)]


def _separation(s: ArrayLike) -> np.ndarray:
    s = np.asarray(s, dtype=np.float64)
    if np.any(~np.isfinite(s)) or np.any(s < CUTOFF):
        bad = s[~np.isfinite(s) | (s < CUTOFF)].ravel()[0]
        raise check.InputError(
            f"s = {bad:.6g} m is below the cut-off separation {CUTOFF:g} m, "
            "where the Hamaker law does not hold"
        )
    return s


def interaction_energy(A: float, R_eff: float, s: ArrayLike) -> float | np.ndarray:
    """W(s) = −A·R*/(6s) [J] (8.92), for s ≥ the cut-off."""
    return (
        -check.real("A", A, low=0.0) * check.real("R_eff", R_eff, low=0.0) / (6.0 * _separation(s))
    )


def interaction_force(A: float, R_eff: float, s: ArrayLike) -> float | np.ndarray:
    """F(s) = −A·R*/(6s²) [N] (8.93; negative: attractive), for s ≥ the cut-off."""
    return (
        -check.real("A", A, low=0.0)
        * check.real("R_eff", R_eff, low=0.0)
        / (6.0 * _separation(s) ** 2)
    )


def work_of_adhesion(A: float, s0: float = CUTOFF) -> float:
    """Gamma = A/(16·pi·s0²) [J/m²] (8.113): the work of adhesion w of two flat Lennard-Jones
    surfaces at their equilibrium separation s0 (the depth of −A/(12·pi·z²)·[1 − (s0/z)⁶/4] at
    z = s0). In this project's convention the surface energy is gamma = w/2."""
    return check.real("A", A, low=0.0) / (16.0 * math.pi * check.real("s0", s0, low=0.0) ** 2)


def surface_energy(A: float, s0: float = CUTOFF) -> float:
    """gamma = w/2 = A/(32·pi·s0²) [J/m²]: the seed's gamma (Fc = 3·pi·gamma·R*) from (8.113)."""
    return work_of_adhesion(A, s0) / 2.0


def lennard_jones_sphere_energy(
    A: float, R_eff: float, s: ArrayLike, s0: float = CUTOFF
) -> float | np.ndarray:
    """Sphere–sphere energy of Lennard-Jones surfaces by Derjaguin's approximation [J]:
    W(s) = −A·R*/(6s)·[1 − (s0/s)⁶/28]. It tends to Hamaker's law (8.92) for s ≫ s0 and has the
    repulsive wall and minimum of Fig. 8.20 (used for that figure)."""
    s = np.asarray(s, dtype=np.float64)
    return -A * R_eff / (6.0 * s) * (1.0 - (s0 / s) ** 6 / 28.0)
