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
    listed = _index().get(key(described))
    return listed if isinstance(listed, dict) else None


def text(listed: dict) -> str | None:
    """The StableHLO text of the shipped trace ``listed`` (from :func:`find`), or None if its file
    is unreadable or not the text the index names."""
    try:
        data = zlib.decompress((FOLDER / listed["file"]).read_bytes())
    except (OSError, zlib.error, KeyError, TypeError):
        return None
    if hashlib.sha256(data).hexdigest() != listed.get("sha256"):
        return None
    return data.decode()


def default_trace_context() -> dict[str, str] | None:
    """JAX's trace context with its defaults (:func:`dynamics.engine.runtime.trace_context`),
    recorded when the traces were written, if this process has that version of JAX; else None."""
    index = _read_index()
    recorded = index.get("jax_defaults")
    if (
        recorded is None
        or index.get("libraries", {}).get("jax") != provenance.library_versions()["jax"]
    ):
        return None
    return recorded


@functools.cache
def _read_index() -> dict:
    try:
        index = json.loads(INDEX.read_text())
    except (OSError, ValueError):
        return {}
    return index if isinstance(index, dict) else {}


def _index() -> dict[str, dict]:
    programs = _read_index().get("programs")
    return programs if isinstance(programs, dict) else {}


def file_name(width: int, settings: Settings) -> str:
    """The file of the shipped trace of ``width`` and ``settings``."""
    dense = f"-samples{settings.samples}" if settings.samples else ""
    return f"impact-width{width}{dense}.mlir.z"
