"""Writes the traces shipped with the package (:mod:`dynamics.engine.shipped`), for its makers:
``python -m dynamics.shipped`` after an edit in a traced folder (a test says when they are stale).
"""

from __future__ import annotations

import hashlib
import json
import zlib
from pathlib import Path

from . import executor, provenance, runtime, shipped


def write() -> list[Path]:
    """Trace every program of :data:`~dynamics.engine.shipped.PROGRAMS` and write its text and the
    index anew; returns the files written (a trace that did not change keeps its file as it was).
    """
    if executor.jax_settings():
        raise RuntimeError("the shipped traces are traced with JAX's defaults: unset JAX_*")
    if runtime.target().settings["client"] != "own-cpu":
        raise RuntimeError(
            "the shipped traces are those of the CPU client (dynamics.engine.runtime)"
        )
    shipped.FOLDER.mkdir(exist_ok=True)
    programs, written = {}, []
    for width, settings in shipped.PROGRAMS:
        described = executor.describe(width, settings, {})
        text = executor.trace(width, settings)
        name = shipped.file_name(width, settings)
        path = shipped.FOLDER / name
        payload = zlib.compress(text.encode(), 9)
        if not path.exists() or path.read_bytes() != payload:
            path.write_bytes(payload)
            written.append(path)
        programs[shipped.key(described)] = dict(
            file=name, sha256=hashlib.sha256(text.encode()).hexdigest(), describe=described
        )
    index = dict(
        about="traced impact programs shipped with jkr-impact (dynamics.engine.shipped); "
        "written by `python -m dynamics.shipped`",
        libraries=provenance.library_versions(),  # what traced them (only jaxlib is in the keys)
        sources=provenance.source_hash(*provenance.TRACED),
        jax_defaults=runtime.trace_context(),  # (JAX is imported by now, with its defaults)
        programs=programs,
    )
    shipped.INDEX.write_text(json.dumps(index, indent=1, sort_keys=True) + "\n")
    shipped._read_index.cache_clear()
    return [*written, shipped.INDEX]


def main() -> None:
    for path in write():
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
