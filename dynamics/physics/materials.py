"""A small library of common particle materials, usable by name (``material("silica")`` and in
scenes). Values are typical room-temperature ones; sources and spread in docs/physics.md."""

from __future__ import annotations

from . import validation as check
from .bodies import Material

# name: (E [Pa], nu, rho [kg/m^3])
_LIBRARY = {
    "silica": (72e9, 0.17, 2200.0),  # fused silica / amorphous SiO2
    "glass": (70e9, 0.22, 2500.0),  # soda-lime glass beads
    "alumina": (370e9, 0.22, 3950.0),  # sintered Al2O3, 99.5 %
    "zirconia": (205e9, 0.31, 6050.0),  # 3Y-TZP
    "silicon_nitride": (310e9, 0.27, 3200.0),  # sintered Si3N4
    "silicon": (160e9, 0.22, 2330.0),  # polycrystalline average
    "steel": (200e9, 0.29, 7850.0),  # carbon steel
    "stainless_steel": (193e9, 0.29, 8000.0),  # AISI 304
    "aluminium": (70e9, 0.33, 2700.0),
    "copper": (120e9, 0.34, 8960.0),
    "polystyrene": (3.2e9, 0.34, 1050.0),
    "pmma": (3.0e9, 0.37, 1180.0),
    "ice": (9.0e9, 0.33, 917.0),
    "rubber": (2.0e6, 0.49, 930.0),  # soft natural rubber
}


def names() -> list[str]:
    return sorted(_LIBRARY)


def material(name: str) -> Material:
    """The library material ``name`` (case-insensitive; spaces and dashes read as underscores)."""
    key = name.strip().lower().replace(" ", "_").replace("-", "_")
    if key not in _LIBRARY:
        raise check.InputError(
            f"material = {name!r} is not in the material library; known: {', '.join(names())}"
        )
    E, nu, rho = _LIBRARY[key]
    return Material(E=E, nu=nu, rho=rho, name=key)
