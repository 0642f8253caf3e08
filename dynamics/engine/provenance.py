"""What this package's results are computed by: its version, its source and the libraries it
computes with, as hashes for the keys of the program cache (:mod:`dynamics.engine.cache`), the
shipped traces (:mod:`dynamics.engine.shipped`) and the chunks of streamed sweeps
(:mod:`dynamics.app.chunks`), and for the check that Dask workers run the same code
(:mod:`dynamics.engine.distributed`).

Sources are hashed by layer folder (``dynamics/physics``, ``dynamics/numerics``, ...), every
``*.py`` file below it, so a new module is covered the day it is added: no list of files to keep.
"""

from __future__ import annotations

import hashlib
import json
from functools import cache
from importlib import metadata
from pathlib import Path

#: The package's folder.
PACKAGE = Path(__file__).resolve().parent.parent
#: The layers a compiled program is traced from: its StableHLO text depends on nothing else of
#: this package (dynamics.numerics.program imports only these).
TRACED = ("physics", "numerics")
#: The libraries a program is traced and compiled with.
LIBRARIES = ("jax", "jaxlib", "diffrax", "equinox", "optimistix", "lineax", "numpy")


@cache
def installed_version() -> str:
    """The installed distribution's version (``dynamics.__version__``)."""
    try:
        return metadata.version("jkr-impact")
    except metadata.PackageNotFoundError:  # a source tree that was never installed
        return "0+unknown"


@cache
def library_versions() -> dict[str, str]:
    """The versions of :data:`LIBRARIES`, "absent" for one that is not installed."""
    versions = {}
    for name in LIBRARIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "absent"
    return versions


@cache
def source_hash(*layers: str) -> str:
    """SHA-256 of every ``*.py`` file under the package's folders ``layers`` (all of the package,
    its top-level modules included, when none is named), by path and content."""
    roots = [PACKAGE / layer for layer in layers] if layers else [PACKAGE]
    digest = hashlib.sha256()
    for root in roots:
        for path in sorted(root.rglob("*.py")):
            digest.update(path.relative_to(PACKAGE).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def digest(made_from: dict) -> str:
    """A key: the SHA-256 of ``made_from`` as sorted JSON, 40 hex digits."""
    text = json.dumps(made_from, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:40]


@cache
def code_version() -> str:
    """The whole package's source, its version and the libraries' versions: what computes a
    result, for the keys of stored results."""
    digest = hashlib.sha256(installed_version().encode())
    digest.update(source_hash().encode())
    digest.update(json.dumps(library_versions(), sort_keys=True).encode())
    return digest.hexdigest()
