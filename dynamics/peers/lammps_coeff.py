"""LAMMPS's ``pair_style granular`` coefficients for a ``jkr`` contact, read and mapped onto a Pair.

The syntax (LAMMPS docs, pair_granular): ``pair_coeff I J jkr E eta_n0 nu cohesion`` followed by
keywords. What each number means, from LAMMPS's source (src/GRANULAR/gran_sub_mod_normal.cpp and
its kernel): E and nu are Young's modulus and Poisson's ratio, mixed into
E* = 1/((1−ν1²)/E1 + (1−ν2²)/E2); ``cohesion`` enters the force as
F = (4/3)E*a³/R* − 4·sqrt(π·cohesion·E*·a³), which is the seed's 8.97 with cohesion = gamma,
the *surface energy* (the work of adhesion is w = 2·cohesion; F_pulloff = 3π·cohesion·R*);
eta_n0 is the coefficient of the damping model (:mod:`dynamics.physics.damping`).

Keywords read: ``damping MODEL`` (default ``viscoelastic``, as in LAMMPS; ``tsuji`` and
``coeff_restitution`` are refused, as LAMMPS refuses them with jkr), and ``tangential``,
``rolling`` and ``twisting`` models, which act only on tangential or rotational relative motion
and so are inactive in a head-on impact of non-rotating spheres. Anything else (another normal
model, ``limit_damping``, which LAMMPS refuses with jkr, ``heat``, ``cutoff``, unknown words or
wrong argument counts) is refused with a message that says why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..physics.damping import Damping
from ..physics.validation import InputError

#: Sub-models that are inactive in a head-on impact, with their number of coefficients.
INACTIVE = {
    "tangential": {
        "linear_nohistory": 2,
        "linear_history": 3,
        "mindlin": 3,
        "mindlin_rescale": 3,
        "mindlin/force": 3,
        "mindlin_rescale/force": 3,
    },
    "rolling": {"sds": 3},
    "twisting": {"marshall": 0, "sds": 3},
}
#: The damping models LAMMPS takes with jkr (the others are refused by dynamics.physics.damping).
DAMPING_WORDS = ("velocity", "mass_velocity", "viscoelastic", "tsuji", "coeff_restitution")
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
    if len(words) < 4 or words[3] != "jkr":
        got = words[3] if len(words) > 3 else "nothing"
        raise InputError(
            f"normal model {got!r} is not valid: this check is for LAMMPS's jkr "
            f"normal model ({FORM})"
        )
    E, eta_n, nu, cohesion = _jkr_coefficients(words[4:8], line)
    model, inactive = _keywords(words[8:], line)
    return JKRCoefficients(line, E, eta_n, nu, cohesion, Damping(model, eta_n), inactive)


def _jkr_coefficients(words: list[str], line: str) -> list[float]:
    E, eta_n, nu, cohesion = _numbers(words, ("E", "eta_n", "nu", "cohesion"), line)
    if not E > 0.0:
        raise InputError(f"jkr E = {E!r} is not valid; valid range: finite and > 0 (Pa)")
    if not -1.0 < nu <= 0.5:
        raise InputError(f"jkr nu = {nu!r} is not valid; valid range: (-1, 0.5]")
    if not cohesion >= 0.0:
        raise InputError(
            f"jkr cohesion = {cohesion!r} is not valid; valid range: finite and >= 0 (J/m^2)"
        )
    return [E, eta_n, nu, cohesion]


def _keywords(rest: list[str], line: str) -> tuple[str, tuple[str, ...]]:
    """The damping model (LAMMPS's default: viscoelastic) and the inactive sub-models given."""
    model, inactive, rest = "viscoelastic", [], list(rest)
    while rest:
        word = rest.pop(0)
        given = rest[0] if rest else "nothing"
        if word == "damping":
            if given not in DAMPING_WORDS:
                raise InputError(
                    f"damping {given!r} is not valid; LAMMPS's damping models: "
                    f"{', '.join(DAMPING_WORDS)}"
                )
            model = rest.pop(0)
        elif word in INACTIVE:
            if given not in INACTIVE[word]:
                raise InputError(
                    f"{word} model {given!r} is not valid here; models inactive in a "
                    f"head-on impact: {', '.join(INACTIVE[word])}"
                )
            count = INACTIVE[word][rest.pop(0)]
            names = [f"{word} {given} coefficient {i + 1}" for i in range(count)]
            _numbers(rest[:count], names, line, allow_null=True)
            inactive.append(" ".join([word, given] + rest[:count]))
            del rest[:count]
        elif word in REFUSED_KEYWORDS:
            raise InputError(f"keyword {word!r} is not valid here: {REFUSED_KEYWORDS[word]}")
        else:
            raise InputError(
                f"{word!r} is not valid in this pair_coeff line: expected damping, "
                "tangential, rolling or twisting"
            )
    return model, tuple(inactive)


def _numbers(words: list[str], names, line: str, allow_null: bool = False) -> list[float]:
    """``words`` as floats (finite; NULL as NaN where ``allow_null``), one for each of ``names``."""
    if len(words) < len(names):
        raise InputError(
            f"{line!r}: expected {len(names)} numbers ({', '.join(names)}), got {len(words)}"
        )
    out = []
    for word, name in zip(words, names):
        if allow_null and word == "NULL":
            out.append(math.nan)
            continue
        try:
            out.append(float(word))
        except ValueError:
            raise InputError(f"{name} = {word!r} is not a number (in {line!r})") from None
        if not math.isfinite(out[-1]):
            raise InputError(f"{name} = {word!r} is not finite (in {line!r})")
    return out
