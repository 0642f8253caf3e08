"""Traces of the default impact programs, shipped with the package: a first run compiles
without tracing.

Building an impact program on an empty cache costs ~0.45 s to import diffrax and ~0.7 s to trace
it, before XLA's 0.4–0.7 s compile (docs/performance.md). The programs of the default settings
(:data:`PROGRAMS`: one impact and 512 a call, and one impact with a trajectory, as
``simulate_impact``, ``simulate_impacts`` and the default scene use them) are traced when the
package is made, and their StableHLO text is kept in ``dynamics/programs/``. A process that finds
no compiled program in the cache (:mod:`dynamics.cache`) compiles one of these instead of
tracing it, and then caches the compiled program as usual.

A shipped trace is used only where its key is this process's. ``index.json`` lists each by its
:func:`dynamics.cache.trace_key`, the hash of what the program cache keys on but the CPU (which
only the compilation depends on): the source of every traced module, the versions of the
libraries and of Python, and the program's description (width, settings, columns, client, and
JAX's settings that a trace depends on, :func:`dynamics.executor.jax_settings`: the traces are
JAX's defaults'). A trace whose key is not this process's, or whose text does not match its
SHA-256, is not used: the program is traced as it would be without it. What the key cannot see is
what the cache cannot see either: a library outside its list (jaxtyping, say) of another version.

``tests/test_shipped.py`` traces every shipped program afresh and requires the same text; it fails
while the shipped traces are stale. Any edit of a traced module makes them stale, a comment's
included (the key hashes the files): ``python -m dynamics.shipped`` then writes them anew, and
leaves the files of traces that did not change as they were.
"""

from __future__ import annotations

import functools
import hashlib
import json
import zlib
from pathlib import Path

from . import cache
from .settings import Settings

#: Where the traces are: one zlib-compressed StableHLO text a program, and the index.
FOLDER = Path(__file__).parent / "programs"
INDEX = FOLDER / "index.json"

#: The shipped programs, as (width, settings): one impact, 512 a call (dynamics.executor.WIDE),
#: and one impact with a trajectory of the default 400 samples a phase (the default scene's
#: figures and ``trajectory=True``).
PROGRAMS = ((1, Settings()), (512, Settings()), (1, Settings(samples=400)))


def module(entry: str) -> str | None:
    """The shipped StableHLO text of the program whose trace key is ``entry``, or None if none is
    shipped for it or its file is unreadable or not the text the index names."""
    listed = _index().get(entry)
    if listed is None:
        return None
    try:
        text = zlib.decompress((FOLDER / listed["file"]).read_bytes())
    except (OSError, zlib.error):
        return None
    if hashlib.sha256(text).hexdigest() != listed["sha256"]:
        return None
    return text.decode()


def default_trace_context() -> dict[str, str] | None:
    """JAX's trace context with its defaults (:func:`dynamics.runtime.trace_context`), recorded
    when the traces were written, if this process has that version of JAX; else None."""
    index = _read_index()
    recorded = index.get("jax_defaults")
    if (
        recorded is None
        or index.get("libraries", {}).get("jax") != cache._library_versions()["jax"]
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


def _file_name(width: int, settings: Settings) -> str:
    dense = f"-samples{settings.samples}" if settings.samples else ""
    return f"impact-width{width}{dense}.mlir.z"


def write() -> list[Path]:
    """Trace every program of :data:`PROGRAMS` and write its text and the index anew (for the
    package's makers, after an edit of a traced module); returns the files written."""
    from . import executor, runtime
    from . import program as impact_program

    if executor.jax_settings():
        raise RuntimeError("the shipped traces are traced with JAX's defaults: unset JAX_*")
    if runtime.target().settings["client"] != "own-cpu":
        raise RuntimeError("the shipped traces are those of the CPU client (dynamics.runtime)")
    FOLDER.mkdir(exist_ok=True)
    programs, written = {}, []
    for width, settings in PROGRAMS:
        describe = executor.describe(width, settings, {})
        text = runtime.lower(impact_program.jitted(), executor.shapes(width), settings=settings)
        name = _file_name(width, settings)
        path = FOLDER / name
        payload = zlib.compress(text.encode(), 9)
        if not path.exists() or path.read_bytes() != payload:  # unchanged traces stay untouched
            path.write_bytes(payload)
            written.append(path)
        programs[cache.trace_key("impact", describe)] = dict(
            file=name, sha256=hashlib.sha256(text.encode()).hexdigest(), describe=describe
        )
    made_from = cache.traced_from("impact", {})
    index = dict(
        about="traced impact programs shipped with jkr-impact (dynamics.shipped); "
        "written by `python -m dynamics.shipped`",
        libraries=made_from["libraries"],
        sources=made_from["sources"],
        jax_defaults=runtime.trace_context(),  # (JAX is imported by now, with its defaults)
        programs=programs,
    )
    INDEX.write_text(json.dumps(index, indent=1, sort_keys=True) + "\n")
    _read_index.cache_clear()
    return [*written, INDEX]


if __name__ == "__main__":
    for path in write():
        print(f"wrote {path}")
