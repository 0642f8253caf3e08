"""The tangential, rolling and twisting slots: LAMMPS's models of these kinds act only on
tangential or rotational relative motion, so in a head-on impact of non-rotating spheres they exert
nothing. The registry holds them with their coefficients (pair_granular docs;
src/GRANULAR/gran_sub_mod_tangential.cpp, gran_sub_mod_rolling.cpp, gran_sub_mod_twisting.cpp) so
that the LAMMPS check reads them; a model of these kinds that this project integrates would be an
entry of its own kind with a kernel, as the damping models are."""

from __future__ import annotations

from .submodel import Inactive, Kind, Parameter

_DAMPING_RATIO = Parameter("x_gamma_t", "1", "x_gamma,t")  # η_t = x_γ,t·η_n
_FRICTION = Parameter("mu_s", "1", "mu_s")
_LINEAR_KT = Parameter("k_t", "N/m", "k_t")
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

TANGENTIAL = (
    _tangential(
        "linear_nohistory", "GranSubModTangentialLinearNoHistory", _DAMPING_RATIO, _FRICTION
    ),
    _tangential(
        "linear_history", "GranSubModTangentialLinearHistory", _LINEAR_KT, _DAMPING_RATIO, _FRICTION
    ),
    _tangential("mindlin", "GranSubModTangentialMindlin", *_MINDLIN),
    _tangential("mindlin_rescale", "GranSubModTangentialMindlinRescale", *_MINDLIN),
    _tangential("mindlin/force", "GranSubModTangentialMindlinForce", *_MINDLIN),
    _tangential("mindlin_rescale/force", "GranSubModTangentialMindlinRescaleForce", *_MINDLIN),
)

ROLLING = (
    _model(
        "rolling",
        "sds",
        "GranSubModRollingSDS",
        "rolling",
        Parameter("k_roll", "N/m", "k_roll"),
        Parameter("gamma_roll", "kg/s", "gamma_roll"),
        Parameter("mu_roll", "1", "mu_roll"),
    ),
)

TWISTING = (
    _model("twisting", "marshall", "GranSubModTwistingMarshall", "twisting"),
    _model(
        "twisting",
        "sds",
        "GranSubModTwistingSDS",
        "twisting",
        Parameter("k_twist", "N m", "k_twist"),
        Parameter("gamma_twist", "N m s", "gamma_twist"),
        Parameter("mu_twist", "m", "mu_twist"),
    ),
)

ENTRIES = TANGENTIAL + ROLLING + TWISTING
