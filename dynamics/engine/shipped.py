"""Traces of the default impact programs, shipped with the package: a first run compiles
without tracing.

Building an impact program on an empty cache costs ~0.45 s to import diffrax and ~0.7 s to trace
it, before XLA's 0.4–0.7 s compile (docs/performance.md). The programs of the default settings
(:data:`PROGRAMS`: one impact and 512 a call, and one impact with a trajectory, as
``simulate_impact``, ``simulate_impacts`` and the default scene use them) are traced when the
package is made (:mod:`dynamics.engine.ship`), and their StableHLO text is kept in
``dynamics/engine/programs/``. A process that finds no compiled program in the cache
(:mod:`dynamics.engine.cache`) compiles one of these instead of tracing it, and then caches the
compiled program as usual, under a key that names the trace's SHA-256.

A shipped trace is used only where its :func:`key` is this process's: the program's description
(width, settings, columns, client, and JAX's settings that a trace depends on,
:func:`dynamics.engine.executor.jax_settings`: the traces are JAX's defaults'), the source of the
folders programs are traced from (``dynamics/physics``, ``dynamics/numerics``) and the version of
jaxlib, which parses and compiles the text. Not the versions of diffrax, equinox, optimistix,
lineax, numpy or JAX itself: they made the text, and the text that ships is the one that was
tested, whatever releases of them are installed. Compatibility window: the jaxlib release the
traces were made with (StableHLO text has no promise across releases); with any other jaxlib
the programs are traced as they would be without shipped traces. A trace whose text does not
match its SHA-256 is not used either.

``tests/test_shipped.py`` traces every shipped program afresh and requires the same text; it fails
while the shipped traces are stale. Any edit in a traced folder makes them stale, a comment's
included (the key hashes the files): ``python -m dynamics.shipped`` then writes them anew, and
leaves the files of traces that did not change as they were."""

from __future__ import annotations

import functools
import hashlib
import json
import re
import warnings
import zlib
from pathlib import Path

from ..numerics.settings import Settings
from . import provenance

#: Where the traces are: one zlib-compressed StableHLO text a program, and the index.
FOLDER = Path(__file__).parent / "programs"
INDEX = FOLDER / "index.json"

#: The shipped programs, as (width, settings): one impact, 512 a call
#: (dynamics.engine.executor.WIDE), and one impact with a trajectory of the default 400 samples a
#: phase (the default scene's figures and ``trajectory=True``).
PROGRAMS = ((1, Settings()), (512, Settings()), (1, Settings(samples=400)))
#: Bumped whenever what a key covers changes.
FORMAT = 2


def key(described: dict) -> str:
    """The key of the shipped trace of the program that ``described`` describes
    (:func:`dynamics.engine.executor.describe`; see the module docstring)."""
    return provenance.digest(
        dict(
            format=FORMAT,
            identity=described,
            sources=provenance.source_hash(*provenance.TRACED),
            jaxlib=provenance.library_versions()["jaxlib"],
        )
    )


def find(described: dict) -> dict | None:
    """The index's entry (``file``, ``sha256``) of the shipped trace of the program ``described``,
    or None if none is shipped for it."""
    return _index().get(key(described))


def text(listed: dict) -> str | None:
    """The StableHLO text of the shipped trace ``listed`` (from :func:`find`), or None if its file
    is unreadable or not the text the index names."""
    try:
        data = zlib.decompress((FOLDER / listed["file"]).read_bytes())
    except (OSError, zlib.error, KeyError, TypeError):
        return None
    if hashlib.sha256(data).hexdigest() != listed.get("sha256"):
        return None
    try:
        return data.decode()
    except UnicodeDecodeError:  # (an index altered with its file: not StableHLO text)
        return None


def default_trace_context() -> dict[str, str] | None:
    """JAX's trace context with its defaults (:func:`dynamics.engine.runtime.trace_context`),
    recorded when the traces were written, if this process has that version of JAX; else None."""
    index = _read_index()  # (checked: both fields are objects of strings where it is not empty)
    if not index or index["libraries"].get("jax") != provenance.library_versions()["jax"]:
        return None
    return index["jax_defaults"]


class ShippedTraceWarning(UserWarning):
    """The index of the shipped traces is unreadable or malformed: no shipped trace is used, every
    program is traced as it would be without them."""


@functools.cache
def _read_index() -> dict:
    """The index, checked whole once a process (:func:`_malformed`); an index that cannot be read
    or is malformed in any part is none at all, with one :class:`ShippedTraceWarning`."""
    try:
        index = json.loads(INDEX.read_bytes())
    except (OSError, ValueError, RecursionError) as exc:  # (RecursionError: nested too deep)
        why: str | None = f"it cannot be read ({type(exc).__name__}: {exc})"
    else:
        why = _malformed(index)
        if why is None:
            return index
    warnings.warn(
        f"the index of the shipped traces, {INDEX}, is damaged: {why}; no shipped trace is used, "
        "each program is traced (reinstall jkr-impact to restore them)",
        ShippedTraceWarning,
        stacklevel=2,
    )
    return {}


def _malformed(index: object) -> str | None:
    """What is wrong with a parsed index, or None: an object whose ``programs`` maps keys to
    entries of a plain file name of this folder and a SHA-256 in hex, and whose ``jax_defaults``
    and ``libraries`` map names to strings."""
    if not isinstance(index, dict):
        return f"it holds a JSON {type(index).__name__}, not an object"
    for field in ("programs", "jax_defaults", "libraries"):
        if not isinstance(index.get(field), dict):
            return f"its {field!r} is not an object"
    for field in ("jax_defaults", "libraries"):
        if not all(isinstance(value, str) for value in index[field].values()):
            return f"its {field!r} holds a value that is not a string"
    for name, listed in index["programs"].items():
        if not (
            isinstance(listed, dict)
            and isinstance(listed.get("file"), str)
            and Path(listed["file"]).name == listed["file"] not in ("", ".", "..")
            and isinstance(listed.get("sha256"), str)
            and _HEX.fullmatch(listed["sha256"])
        ):
            return f"its entry {name[:16]!r} is not a file name of {FOLDER.name}/ and a SHA-256"
    return None


_HEX = re.compile("[0-9a-f]{64}")


def _index() -> dict[str, dict]:
    return _read_index().get("programs", {})


def file_name(width: int, settings: Settings) -> str:
    """The file of the shipped trace of ``width`` and ``settings``."""
    dense = f"-samples{settings.samples}" if settings.samples else ""
    return f"impact-width{width}{dense}.mlir.z"
