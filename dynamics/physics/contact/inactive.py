"""LAMMPS's tangential models that this project holds but does not integrate: they act only on
tangential relative motion, so in a head-on impact of non-rotating spheres they exert nothing, and
the registry holds them with their coefficients (pair_granular docs;
src/GRANULAR/gran_sub_mod_tangential.cpp) so that the LAMMPS check reads them. The models this
project integrates in oblique impacts are :mod:`.friction`'s."""

from __future__ import annotations

from .submodel import Inactive, Kind, Parameter

_DAMPING_RATIO = Parameter("x_gamma_t", "1", "x_gamma,t")  # η_t = x_γ,t·η_n
_FRICTION = Parameter("mu_s", "1", "mu_s")
#: Mindlin's F_t = k_t·a·ξ; NULL: k_t = 8G* from the normal model's E and ν
_MINDLIN_KT = Parameter("k_t", "Pa", "k_t", null=True)


def _model(kind: Kind, name: str, cls: str, source: str, *parameters: Parameter) -> Inactive:
    return Inactive(
        kind=kind,
        name=name,
        summary=f"LAMMPS's {kind} {name} model: no force or torque in a head-on impact",
        source=f"src/GRANULAR/gran_sub_mod_{source}.cpp ({cls})",
        lammps=f"{kind} {name}",
        parameters=parameters,
    )


def _tangential(name: str, cls: str, *parameters: Parameter) -> Inactive:
    return _model("tangential", name, cls, "tangential", *parameters)


_MINDLIN = (_MINDLIN_KT, _DAMPING_RATIO, _FRICTION)

#: LAMMPS's tangential models that this project does not integrate (the others are
#: dynamics.physics.contact.friction's): no history, and the force-history variants of Mindlin.
ENTRIES = (
    _tangential(
        "linear_nohistory", "GranSubModTangentialLinearNoHistory", _DAMPING_RATIO, _FRICTION
    ),
    _tangential("mindlin/force", "GranSubModTangentialMindlinForce", *_MINDLIN),
    _tangential("mindlin_rescale/force", "GranSubModTangentialMindlinRescaleForce", *_MINDLIN),
)
