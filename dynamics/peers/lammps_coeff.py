"""LAMMPS's ``pair_style granular`` coefficients for a ``jkr`` contact, read and mapped onto a Pair.

The syntax (LAMMPS docs, pair_granular): ``pair_coeff I J jkr E eta_n0 nu cohesion`` followed by
keywords. What each number means, from LAMMPS's source (src/GRANULAR/gran_sub_mod_normal.cpp and
its kernel): E and nu are Young's modulus and Poisson's ratio, mixed into
E* = 1/((1−ν1²)/E1 + (1−ν2²)/E2); ``cohesion`` enters the force as
F = (4/3)E*a³/R* − 4·sqrt(π·cohesion·E*·a³), which is the seed's 8.97 with cohesion = gamma,
the *surface energy* (the work of adhesion is w = 2·cohesion; F_pulloff = 3π·cohesion·R*);
eta_n0 is the coefficient of the damping model (:mod:`dynamics.physics.damping`).

Every model, its coefficients and their valid ranges come from the registry
:mod:`dynamics.physics.contact`, and the line's models are composed there, with LAMMPS's
compatibility checks (GranularModel::init), before anything runs. Keywords read: ``damping MODEL``
(default ``viscoelastic``, as in LAMMPS; ``tsuji`` and ``coeff_restitution`` are refused, as
LAMMPS refuses them with jkr), and ``tangential``, ``rolling`` and ``twisting`` models, which act
only on tangential or rotational relative motion and so are inactive in a head-on impact of
non-rotating spheres. Anything else (another normal model, ``limit_damping``, which LAMMPS refuses
with jkr, ``heat``, ``cutoff``, unknown words, wrong argument counts or coefficients out of range)
is refused with a message that says why.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from ..physics import contact
from ..physics.bodies import Material, Pair, Sphere
from ..physics.damping import Damping
from ..physics.validation import InputError

#: The kinds of sub-model whose models are inactive in a head-on impact (the registry's slots).
INACTIVE_KINDS: tuple[contact.Kind, ...] = ("tangential", "rolling", "twisting")
#: Their models, by kind and name.
INACTIVE: dict[str, Mapping[str, contact.SubModel]] = {
    kind: contact.REGISTRY[kind] for kind in INACTIVE_KINDS
}
#: Keywords refused, and why.
REFUSED_KEYWORDS = {
    "limit_damping": "LAMMPS refuses limit_damping with a cohesive normal model such as jkr",
    "heat": "heat conduction is not part of a head-on impact check",
    "cutoff": "a pair cutoff changes only the neighbor lists; leave it out of the check",
}
#: The form of a line, for messages.
FORM = "'pair_coeff * * jkr E eta_n nu cohesion ...'"


@dataclass(frozen=True)
class JKRCoefficients:
    """One pair_coeff line of ``pair_style granular`` with normal model ``jkr``."""

    line: str
    E: float  # Young's modulus [Pa]
    eta_n: float  # damping coefficient of the damping model
    nu: float  # Poisson's ratio
    cohesion: float  # LAMMPS's cohesion = the seed's surface energy gamma [J/m²] (w = 2 gamma)
    damping: Damping
    inactive: tuple[str, ...] = field(default=())  # the tangential/rolling/twisting words given

    def pair(self, radius: float, density: float) -> Pair:
        """Two equal spheres of the line's material (pair_coeff * * gives both types the same)."""
        sphere = Sphere(radius, Material(E=self.E, nu=self.nu, rho=density))
        return Pair(sphere, sphere, gamma=self.cohesion)

    def lammps_line(self) -> str:
        """The line for a run of two atom types, as the user wrote it but for all types (``* *``)
        and with an inactive tangential model added if it had none (LAMMPS requires one)."""
        words = self.line.split("#", 1)[0].split()[3:]
        if "tangential" not in words:
            words += ["tangential", "linear_nohistory", "0.0", "0.0"]
        return " ".join(["pair_coeff", "*", "*"] + words)


def parse(line: str) -> JKRCoefficients:
    """Read a ``pair_coeff I J jkr E eta_n0 nu cohesion [keywords]`` line; InputError if it is
    not one that a head-on impact check can run (see the module docstring)."""
    if not isinstance(line, str):
        raise InputError(f"pair_coeff line = {line!r} is not a string")
    words = line.split("#", 1)[0].split()
    if len(words) < 3 or words[0] != "pair_coeff":
        raise InputError(f"{line!r} is not a pair_coeff line; give {FORM}")
    if len(words) < 4 or words[3] != contact.JKR.lammps:
        got = words[3] if len(words) > 3 else "nothing"
        raise InputError(
            f"normal model {got!r} is not valid: this check is for LAMMPS's jkr "
            f"normal model ({FORM})"
        )
    E, eta_n, nu, cohesion = _coefficients(contact.JKR, "jkr", words[4:8], line)
    models, inactive = _keywords(words[8:], line)
    composed = contact.compose(contact.JKR.name, **models)  # LAMMPS's set-up checks
    damping = Damping(composed.damping.name, eta_n)
    return JKRCoefficients(line, E, eta_n, nu, cohesion, damping, inactive)


def _coefficients(model: contact.SubModel, label: str, words: list[str], line: str) -> list[float]:
    """The coefficients of ``model`` that ``words`` begin with, each checked against its range
    (NULL, where the model takes it, as NaN); errors name them ``LABEL NAME``."""
    names = [f"{label} {p.lammps}" for p in model.parameters]
    null = [p.null for p in model.parameters]
    numbers = _numbers(words, names, line, null)
    return [
        x if math.isnan(x) else p.check(x, name)
        for p, x, name in zip(model.parameters, numbers, names)
    ]


def _keywords(rest: list[str], line: str) -> tuple[dict[str, str], tuple[str, ...]]:
    """The sub-models named, by kind (the damping model defaults to LAMMPS's, viscoelastic), and
    the words of the inactive ones."""
    models = dict(contact.LAMMPS_DEFAULTS)
    inactive: list[str] = []
    rest = list(rest)
    while rest:
        word = rest.pop(0)
        given = rest[0] if rest else "nothing"
        if word == "damping":
            known = contact.lammps_names("damping")
            if given not in known:
                raise InputError(
                    f"damping {given!r} is not valid; LAMMPS's damping models: {', '.join(known)}"
                )
            models["damping"] = rest.pop(0)
        elif word in INACTIVE:
            slot = INACTIVE[word]
            if given not in slot:
                raise InputError(
                    f"{word} model {given!r} is not valid here; models inactive in a "
                    f"head-on impact: {', '.join(slot)}"
                )
            entry = slot[rest.pop(0)]
            count = len(entry.parameters)
            _coefficients(entry, f"{word} {given}", rest[:count], line)
            models[word] = given
            inactive.append(" ".join([word, given] + rest[:count]))
            del rest[:count]
        elif word in REFUSED_KEYWORDS:
            raise InputError(f"keyword {word!r} is not valid here: {REFUSED_KEYWORDS[word]}")
        else:
            raise InputError(
                f"{word!r} is not valid in this pair_coeff line: expected damping, "
                "tangential, rolling or twisting"
            )
    return models, tuple(inactive)


def _numbers(words: list[str], names, line: str, null: list[bool] | None = None) -> list[float]:
    """``words`` as floats (finite; NULL as NaN where ``null`` says so), one for each of
    ``names``."""
    if len(words) < len(names):
        raise InputError(
            f"{line!r}: expected {len(names)} numbers ({', '.join(names)}), got {len(words)}"
        )
    out = []
    for i, (word, name) in enumerate(zip(words, names)):
        if null is not None and null[i] and word == "NULL":
            out.append(math.nan)
            continue
        try:
            out.append(float(word))
        except ValueError:
            raise InputError(f"{name} = {word!r} is not a number (in {line!r})") from None
        if not math.isfinite(out[-1]):
            raise InputError(f"{name} = {word!r} is not finite (in {line!r})")
    return out
