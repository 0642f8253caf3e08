"""Bodies and the contact pair: materials, spheres, a flat wall, and the effective properties.

All quantities are SI. The effective properties follow the seed's definitions (PHYSICS.md):
``1/R* = 1/R1 + 1/R2``, ``1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2``, ``1/m* = 1/m1 + 1/m2`` and,
for tangential loading (Mindlin), ``1/G* = (2-nu1)/G1 + (2-nu2)/G2`` with ``G = E/(2(1+nu))``.
A :class:`Wall` is flat and immovable: R = inf and m = inf, so R* and m* are those of the sphere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

from . import validation as check
from .scaling import NORMAL, jkr_length

NU_RANGE: dict = dict(low=-1.0, high=0.5, low_open=True, high_open=False)


@dataclass(frozen=True)
class Material:
    """An isotropic linear-elastic material.

    Attributes:
        E: Young's modulus [Pa], > 0.
        nu: Poisson's ratio, in (-1, 0.5].
        rho: density [kg/m^3], > 0.
        name: an optional label for reports.
    """

    E: float
    nu: float
    rho: float
    name: str = ""

    def __post_init__(self) -> None:
        label = f"material {self.name!r}" if self.name else "material"
        object.__setattr__(self, "E", check.real(f"{label}.E", self.E, low=0.0))
        object.__setattr__(self, "nu", check.real(f"{label}.nu", self.nu, **NU_RANGE))
        object.__setattr__(self, "rho", check.real(f"{label}.rho", self.rho, low=0.0))

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) [Pa]."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def plane_strain_compliance(self) -> float:
        """(1 - nu^2) / E [1/Pa], this body's share of 1/E*."""
        return (1.0 - self.nu**2) / self.E

    @property
    def tangential_compliance(self) -> float:
        """(2 - nu) / G [1/Pa], this body's share of 1/G*."""
        return (2.0 - self.nu) / self.shear_modulus


@dataclass(frozen=True)
class Sphere:
    """An elastic sphere of ``radius`` [m]; its mass [kg] is rho·(4/3)·pi·R^3 unless given."""

    radius: float
    material: Material
    mass: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", check.real("sphere.radius", self.radius, low=0.0))
        if self.mass is not None:
            object.__setattr__(self, "mass", check.real("sphere.mass", self.mass, low=0.0))
        if not isinstance(self.material, Material):
            raise check.InputError(f"sphere.material = {self.material!r} is not a Material")

    @property
    def effective_mass(self) -> float:
        if self.mass is not None:
            return self.mass
        return self.material.rho * 4.0 / 3.0 * math.pi * self.radius**3

    @property
    def curvature(self) -> float:
        return 1.0 / self.radius


@dataclass(frozen=True)
class Wall:
    """A flat, immovable elastic half-space: zero curvature and infinite mass."""

    material: Material
    radius: float = field(default=math.inf, init=False)

    def __post_init__(self) -> None:
        if not isinstance(self.material, Material):
            raise check.InputError(f"wall.material = {self.material!r} is not a Material")

    @property
    def effective_mass(self) -> float:
        return math.inf

    @property
    def curvature(self) -> float:
        return 0.0


Body = Sphere | Wall


@dataclass(frozen=True)
class Pair:
    """Two bodies in head-on contact with surface energy ``gamma`` [J/m^2].

    ``gamma`` is the seed's "energy per unit area of the surfaces in contact", the one for which
    the JKR pull-off force is ``Fc = 3·pi·gamma·R*`` (eq. 8.106). The work of adhesion (the energy
    to separate unit area, used by LAMMPS and many DEM codes) is ``w = 2·gamma``; build a pair from
    it with :meth:`Pair.from_work_of_adhesion`. ``gamma = 0`` is plain Hertz contact.

    ``s0`` [m] is the equilibrium separation of the surfaces, used only for the DMT/JKR transition
    parameter (:mod:`dynamics.physics.regime`); the default is Israelachvili's 1.65e-10 m.
    """

    body1: Body
    body2: Body
    gamma: float
    s0: float = 1.65e-10

    def __post_init__(self) -> None:
        for name in ("body1", "body2"):
            if not isinstance(getattr(self, name), (Sphere, Wall)):
                raise check.InputError(
                    f"pair.{name} = {getattr(self, name)!r} is not a Sphere or Wall"
                )
        if isinstance(self.body1, Wall) and isinstance(self.body2, Wall):
            raise check.InputError(
                "pair.body1 and pair.body2 are both walls; at least one must be a Sphere"
            )
        object.__setattr__(
            self, "gamma", check.real("pair.gamma", self.gamma, low=0.0, low_open=False)
        )
        object.__setattr__(self, "s0", check.real("pair.s0", self.s0, low=0.0))
        self._check_derived()

    def _check_derived(self) -> None:
        """Every quantity derived from the bodies must be a normal float, or the pair cannot be
        simulated (radii, moduli or masses so small or large that R*, E*, m* or the JKR scales
        under- or overflow): refused here, naming the quantity, instead of failing later."""

        def derived():
            yield "R_eff", lambda: self.R_eff, "the radii"
            yield "E_eff", lambda: self.E_eff, "the moduli and Poisson's ratios"
            yield "m_eff", lambda: self.m_eff, "the radii, densities and masses"
            if self.gamma > 0.0:
                yield (
                    "JKR contact radius (pi·gamma·R*²/E*)^(1/3)",
                    lambda: float(jkr_length(self.R_eff, self.E_eff, self.gamma)),
                    "gamma, the radii and moduli",
                )
                yield (
                    "JKR energy scale E*·A⁵/R*²",
                    lambda: (
                        self.E_eff
                        * float(jkr_length(self.R_eff, self.E_eff, self.gamma)) ** 5
                        / self.R_eff**2
                    ),
                    "gamma, the radii and moduli",
                )
                yield (
                    "JKR energy per mass E*·A⁵/(R*²·m*)",
                    lambda: (
                        self.E_eff
                        * float(jkr_length(self.R_eff, self.E_eff, self.gamma)) ** 5
                        / self.R_eff**2
                        / self.m_eff
                    ),
                    "gamma, the radii, moduli and masses",
                )
                yield (
                    "Tabor parameter",
                    lambda: self.tabor_parameter,
                    "s0, gamma, the radii and moduli",
                )

        for name, value, inputs in derived():
            try:
                x = value()
            except (ZeroDivisionError, OverflowError):
                x = math.nan
            if not (math.isfinite(x) and x >= NORMAL[0] and x <= NORMAL[1]):
                value_text = "under- or overflows" if math.isnan(x) else f"= {x:.6g}"
                raise check.InputError(
                    f"pair: {name} {value_text}; valid range: [{NORMAL[0]:g}, {NORMAL[1]:g}] "
                    f"(check {inputs})"
                )

    @classmethod
    def from_work_of_adhesion(cls, body1: Body, body2: Body, w: float, **kwargs: float) -> Pair:
        """Pair from the work of adhesion ``w = 2·gamma`` [J/m^2]."""
        return cls(
            body1, body2, check.real("work_of_adhesion", w, low=0.0, low_open=False) / 2.0, **kwargs
        )

    @cached_property
    def R_eff(self) -> float:
        """R* [m]: 1/R* = 1/R1 + 1/R2."""
        return 1.0 / (self.body1.curvature + self.body2.curvature)

    @cached_property
    def E_eff(self) -> float:
        """E* [Pa]: 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2."""
        return 1.0 / (
            self.body1.material.plane_strain_compliance
            + self.body2.material.plane_strain_compliance
        )

    @cached_property
    def m_eff(self) -> float:
        """m* [kg]: 1/m* = 1/m1 + 1/m2 (a wall has 1/m = 0)."""
        return 1.0 / sum(1.0 / b.effective_mass for b in (self.body1, self.body2))

    @property
    def G_eff(self) -> float:
        """G* [Pa]: 1/G* = (2-nu1)/G1 + (2-nu2)/G2 (Mindlin's tangential stiffness)."""
        return 1.0 / (
            self.body1.material.tangential_compliance + self.body2.material.tangential_compliance
        )

    @property
    def tabor_parameter(self) -> float:
        """Tabor's parameter mu = (R*·w²/(E*²·s0³))^(1/3) (Tabor 1977), w = 2·gamma: where the pair
        lies between DMT and JKR contact (:mod:`dynamics.physics.regime`). Each factor's power is
        taken first: E*² or s0³ alone can overflow where mu cannot."""
        third = 1.0 / 3.0
        return (
            self.R_eff**third
            * self.work_of_adhesion ** (2.0 * third)
            / (self.E_eff ** (2.0 * third) * self.s0)
        )

    @property
    def work_of_adhesion(self) -> float:
        """w = 2·gamma [J/m^2]."""
        return 2.0 * self.gamma

    def swapped(self) -> Pair:
        return Pair(self.body2, self.body1, self.gamma, self.s0)
