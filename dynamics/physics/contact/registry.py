"""The registry: every sub-model by kind and name, the lookup, and the composition of a contact
with LAMMPS's compatibility rules (GranularModel::init, src/GRANULAR/granular_model.cpp: a
sub-model with ``allow_cohesion = 0`` is refused with a cohesive normal model)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal, TypeVar, overload

from .. import validation as check
from . import damping as _damping
from . import friction as _friction
from . import inactive as _inactive
from . import normal as _normal
from .friction import FrictionModel
from .submodel import KINDS, DampingModel, Inactive, Kind, NormalModel, Refused, SubModel

#: The normal model this project integrates (its kernel; Hertz is its gamma = 0 case), and so the
#: one a damping model is composed with where no other is named.
DEFAULT_NORMAL = "jkr"
#: What LAMMPS takes where a pair_coeff line names no model of a kind (pair_granular docs).
LAMMPS_DEFAULTS: Mapping[str, str] = MappingProxyType({"damping": "viscoelastic"})

_Entry = TypeVar("_Entry", SubModel, Refused)


def _by_kind(entries: Iterable[_Entry]) -> Mapping[Kind, Mapping[str, _Entry]]:
    """``entries`` by kind and name, in their order; a name given twice in a kind is an error."""
    table: dict[Kind, dict[str, _Entry]] = {kind: {} for kind in KINDS}
    for entry in entries:
        if entry.name in table[entry.kind]:
            raise ValueError(f"{entry.kind} model {entry.name!r} is registered twice")
        table[entry.kind][entry.name] = entry
    return MappingProxyType({kind: MappingProxyType(named) for kind, named in table.items()})


_TAKEN: tuple[SubModel, ...] = (
    *_normal.ENTRIES,
    *_damping.ENTRIES,
    *_friction.ENTRIES,
    *_inactive.ENTRIES,
)
#: The sub-models this project takes, by kind and name (of the tangential kind also LAMMPS's models
#: that it holds but does not integrate: .inactive).
REGISTRY = _by_kind(_TAKEN)
#: LAMMPS's sub-models that this project refuses, by kind and name.
REFUSED = _by_kind(_damping.REFUSED)
if any(REGISTRY[kind].keys() & REFUSED[kind].keys() for kind in KINDS):
    raise ValueError("a sub-model is both taken and refused")


def names(kind: Kind) -> tuple[str, ...]:
    """The names of the ``kind`` models this project takes, in the registry's order."""
    return tuple(REGISTRY[kind])


def lammps_names(kind: Kind) -> tuple[str, ...]:
    """The names of the ``kind`` models LAMMPS has that the registry knows: those taken that a
    pair_coeff line can select, then those refused."""
    taken = (name for name, entry in REGISTRY[kind].items() if entry.lammps is not None)
    return (*taken, *REFUSED[kind])


def incompatibility(normal_model: NormalModel, sub: SubModel | Refused) -> str | None:
    """Why LAMMPS refuses ``sub`` with ``normal_model``, or None where it takes the two together."""
    if not sub.allow_cohesion and normal_model.cohesive:
        return f"LAMMPS refuses it with a cohesive normal model such as {normal_model.name}"
    if sub.requires_normal is not None and sub.requires_normal != normal_model.name:
        return f"LAMMPS allows it only with the {sub.requires_normal} normal model"
    return None


def _refusal(entry: Refused, normal_model: NormalModel) -> str:
    reason = incompatibility(normal_model, entry) or "this project does not take it"
    return f"{reason} ({entry.why})" if entry.why else reason


@overload
def lookup(
    kind: Literal["normal"], name: object, field: str | None = ..., normal: NormalModel | None = ...
) -> NormalModel: ...
@overload
def lookup(
    kind: Literal["damping"],
    name: object,
    field: str | None = ...,
    normal: NormalModel | None = ...,
) -> DampingModel: ...
@overload
def lookup(
    kind: Literal["tangential", "rolling", "twisting"],
    name: object,
    field: str | None = ...,
    normal: NormalModel | None = ...,
) -> FrictionModel | Inactive: ...
@overload
def lookup(
    kind: str, name: object, field: str | None = ..., normal: NormalModel | None = ...
) -> SubModel: ...
def lookup(
    kind: str, name: object, field: str | None = None, normal: NormalModel | None = None
) -> SubModel:
    """The ``kind`` model ``name``, checked compatible with the normal model ``normal`` where one is
    given. An InputError names ``field`` (default: "KIND model"), the value and the valid choices;
    a model LAMMPS has that this project refuses, or that LAMMPS refuses with ``normal`` (default:
    :data:`DEFAULT_NORMAL`), says why."""
    kind = check.choice("kind", kind, KINDS)
    label = field or f"{kind} model"
    taken = REGISTRY[kind]
    refused = REFUSED[kind].get(name) if isinstance(name, str) else None
    if refused is not None:
        why = _refusal(refused, normal or lookup("normal", DEFAULT_NORMAL))
        raise check.InputError(f"{label} = {name!r} is not valid: {why}; valid: {', '.join(taken)}")
    entry = taken[check.choice(label, name, tuple(taken))]
    if normal is not None and (problem := incompatibility(normal, entry)) is not None:
        valid = [n for n, other in taken.items() if incompatibility(normal, other) is None]
        raise check.InputError(
            f"{label} = {name!r} is not valid: {problem}; valid: {', '.join(valid)}"
        )
    return entry


@dataclass(frozen=True)
class Contact:
    """A contact composed of one sub-model of each kind (None: none of that kind), checked
    compatible with its normal model at set-up, as LAMMPS's GranularModel::init checks them."""

    normal: NormalModel
    damping: DampingModel
    tangential: FrictionModel | Inactive | None = None
    rolling: FrictionModel | None = None
    twisting: FrictionModel | None = None


def compose(
    normal: str = DEFAULT_NORMAL,
    damping: str = "none",
    tangential: str | None = None,
    rolling: str | None = None,
    twisting: str | None = None,
) -> Contact:
    """The :class:`Contact` of the named sub-models; InputError if one is unknown, refused or
    incompatible with the normal model (see :func:`lookup`)."""
    n = lookup("normal", normal)

    def optional(kind: Literal["tangential", "rolling", "twisting"], name: str | None):
        return None if name is None else lookup(kind, name, normal=n)

    return Contact(
        normal=n,
        damping=lookup("damping", damping, normal=n),
        tangential=optional("tangential", tangential),
        rolling=optional("rolling", rolling),
        twisting=optional("twisting", twisting),
    )
