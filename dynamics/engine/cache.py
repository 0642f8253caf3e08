"""The on-disk cache of compiled impact programs: a warm run neither traces nor compiles.

Tracing and compiling one impact program takes seconds (docs/performance.md); loading it takes
~50 ms. So every compiled program is stored, as XLA's serialized executable, in one file per
program in the user cache directory, and read back by later processes.

Where: ``$JKR_IMPACT_CACHE`` if set, else ``platformdirs.user_cache_dir("jkr-impact")`` (on Linux
``$XDG_CACHE_HOME/jkr-impact``, by default ``~/.cache/jkr-impact``), folder ``programs/``. The one
switch: ``JKR_IMPACT_CACHE=off`` (or ``0``, ``false``, ``no``, ``none``, or empty) turns it off;
any other value moves it. :func:`set_directory` does the same from Python for this process.

A cached entry can never give a wrong number or a crash:

* its **key** hashes everything the program is made from: the source of the folders a program is
  traced from (``physics`` and ``numerics``) and of the ``engine`` that compiles it, the
  versions of the libraries it is traced and compiled with and of Python, the solver settings and
  width, JAX's settings that its trace depends on where they are not the defaults
  (:func:`dynamics.engine.executor.jax_settings`), the CPU (an executable is compiled for the host's
  instruction set) and ``XLA_FLAGS``;
* the **file** carries that key, its input and output shapes, the SHA-256 of its payload and the
  outputs of a fixed canary impact; on load each is checked, and the loaded executable must
  reproduce the canary bit for bit. Any mismatch, a truncated or foreign file, or any exception
  while loading means the entry is discarded and the program compiled again (and stored anew);
* files are written to a temporary name and renamed into place, so a reader sees a whole entry
  or none, and concurrent writers of one key leave one whole entry;
* a directory that cannot be created or written gives one :class:`CacheWarning` and the process
  goes on without storing (entries that can be read are still read);
* a directory or entry that is not the user's own, or that others may write to, is not used at all
  (one CacheWarning): loading an entry runs XLA's deserializer on its bytes, which can run code,
  so it must come from nobody but the user.
  The folder is created private (mode 700).

The closed form that results are checked against is computed outside the cached program
(:mod:`dynamics.numerics.program`), so a faulty program cannot pass its own check.

A program that is not in the cache is compiled from the trace shipped with the package where
there is one (:mod:`dynamics.engine.shipped`: the default settings), else traced; either way it is
then stored here, under a key that names the shipped trace it was compiled from."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import platform
import stat
import sys
import tempfile
import warnings
from collections import Counter
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import TypeVar

import platformdirs

from . import provenance

ENV = "JKR_IMPACT_CACHE"
OFF = frozenset({"", "0", "off", "false", "no", "none"})
#: Bumped whenever the entry layout or what the key covers changes.
FORMAT = 1
MAGIC = b"jkr-impact compiled program\n"

#: What happened to entries in this process: ``loaded``, ``stored``, ``compiled`` (a program built
#: because no valid entry was found; also counted with the cache off), ``traced`` (of those, the
#: ones traced here, not compiled from a trace shipped with the package, dynamics.engine.shipped),
#: ``rejected`` (an entry found and discarded) and ``unwritable``. Tests read it; so can a user who
#: wonders.
stats: Counter[str] = Counter()

_UNSET = object()
_override: object = _UNSET
_warned: set[str] = set()


class CacheWarning(UserWarning):
    """The program cache cannot be used as configured; the run goes on without it."""


def set_directory(path: str | os.PathLike | None | object = _UNSET) -> None:
    """Use ``path`` as the cache directory for this process, or no cache for ``None``; with no
    argument, go back to ``$JKR_IMPACT_CACHE`` and the default."""
    global _override
    _override = _UNSET if path is _UNSET else (None if path is None else Path(path))  # type: ignore[arg-type]
    _warned.clear()


def directory() -> Path | None:
    """The folder that holds the programs, or None when the cache is off."""
    root: Path | None
    if _override is None or isinstance(_override, Path):
        root = _override
    else:
        value = os.environ.get(ENV)
        if value is None:
            root = Path(platformdirs.user_cache_dir("jkr-impact", appauthor=False))
        elif value.strip().lower() in OFF:
            root = None
        else:
            root = Path(value).expanduser()
    return None if root is None else Path(root) / "programs"


def key(name: str, identity: dict) -> str:
    """The key of a program: ``name`` (its kind) and ``identity`` (its settings, width and client,
    the JAX settings it is traced with and the shipped trace it is compiled from, if any:
    dynamics.engine.executor.describe) together with everything else it is made from (see the
    module docstring): this cache's format, the libraries' versions, Python's, the source of the
    folders programs are traced from and of the engine that compiles them, the CPU and
    ``XLA_FLAGS``."""
    return provenance.digest(
        dict(
            format=FORMAT,
            name=name,
            identity=identity,
            libraries=provenance.library_versions(),
            sources=provenance.source_hash(*provenance.TRACED),
            python=f"{sys.version_info.major}.{sys.version_info.minor}",
            engine=provenance.source_hash("engine"),
            cpu=_cpu_identity(),
            xla_flags=os.environ.get("XLA_FLAGS", ""),
        )
    )


#: What a cache entry's ``check`` makes of its payload: the program.
_Program = TypeVar("_Program")


def load(
    entry_key: str, describe: dict, check: Callable[[bytes, dict], _Program]
) -> _Program | None:
    """The program stored under ``entry_key``, or None. ``check(payload, header)`` turns a payload
    whose header matched into the program, or raises if it does not do what the header says; any
    failure discards the entry."""
    folder = directory()
    if folder is None or not _trusted(folder):
        return None
    path = folder / f"{entry_key}.jkrprog"
    if path.exists() and not _trusted(path):
        return None
    try:
        blob = _read_regular_file(path)
    except (FileNotFoundError, NotADirectoryError):  # no entry (or no folder) yet
        return None
    except OSError as exc:
        _warn_once(
            "read",
            f"cannot read the program cache entry {path} ({exc.strerror}); compiling instead",
        )
        return None
    try:
        header, payload = _unpack(blob)
        if header.get("key") != entry_key or header.get("describe") != describe:
            raise ValueError("the entry is not the program its key names")
        if hashlib.sha256(payload).hexdigest() != header.get("payload_sha256"):
            raise ValueError("the payload does not match its hash")
        program = check(payload, header)
    except Exception:  # a damaged, truncated, foreign or failing entry: build the program again
        stats["rejected"] += 1
        return None
    stats["loaded"] += 1
    return program


def store(entry_key: str, describe: dict, payload: bytes, extra: dict) -> bool:
    """Write an entry atomically (a temporary file renamed into place); False, with one
    CacheWarning a process, if the cache cannot be written."""
    folder = directory()
    if folder is None or (folder.exists() and not _trusted(folder)):
        return False
    header = dict(
        key=entry_key,
        describe=describe,
        payload_sha256=hashlib.sha256(payload).hexdigest(),
        payload_bytes=len(payload),
        **extra,
    )
    head = json.dumps(header, sort_keys=True).encode()
    temporary: str | None = None  # the temporary file's name, once it exists
    try:
        folder.mkdir(parents=True, exist_ok=True, mode=0o700)
        with tempfile.NamedTemporaryFile(
            dir=folder, prefix=f".{entry_key}.", suffix=".tmp", delete=False
        ) as f:
            temporary = f.name
            f.write(MAGIC + len(head).to_bytes(8, "little") + head + payload)
        os.replace(temporary, folder / f"{entry_key}.jkrprog")
    except OSError as exc:
        stats["unwritable"] += 1
        _warn_once(
            "write",
            f"the program cache at {folder} cannot be written ({exc.strerror or exc}); going on "
            f"without storing compiled programs (set {ENV}=off to silence this, or {ENV}=DIR to "
            "move the cache)",
        )
        if temporary is not None:
            try:
                os.unlink(temporary)
            except OSError:
                pass
        return False
    stats["stored"] += 1
    return True


def _trusted(path: Path) -> bool:
    """Whether ``path`` is this user's and nobody else may write it: loading an entry deserializes
    what the file holds (XLA's executable bytes, dynamics.engine.runtime), so a cache folder that
    others can write to is not read from (one CacheWarning), whatever its entries' hashes say."""
    if not hasattr(os, "getuid"):  # no POSIX ownership to check
        return True
    try:
        st = path.stat()
    except OSError:
        return False
    if st.st_uid == os.getuid() and not st.st_mode & 0o022:
        return True
    _warn_once(
        "trust",
        f"the program cache at {path} is not yours alone (owner uid {st.st_uid}, mode "
        f"{st.st_mode & 0o777:o}); it is not used (set {ENV}=DIR to a folder of your own)",
    )
    return False


def _read_regular_file(path: Path) -> bytes:
    """The bytes of ``path``, or OSError if it is not a regular file. Opened without blocking and
    checked before it is read: a FIFO, socket or device put in the cache would otherwise block the
    read (a FIFO with no writer waits for ever) or never end."""
    descriptor = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    try:
        if not stat.S_ISREG(os.fstat(descriptor).st_mode):
            raise OSError(errno.EINVAL, "not a regular file")
        with os.fdopen(descriptor, "rb", closefd=False) as f:
            return f.read()
    finally:
        os.close(descriptor)


def _unpack(blob: bytes) -> tuple[dict, bytes]:
    if not blob.startswith(MAGIC):
        raise ValueError("not a program cache entry")
    at = len(MAGIC)
    size = int.from_bytes(blob[at : at + 8], "little")
    header = json.loads(blob[at + 8 : at + 8 + size])
    payload = blob[at + 8 + size :]
    if not isinstance(header, dict) or len(payload) != header.get("payload_bytes"):
        raise ValueError("truncated entry")
    return header, payload


def _warn_once(kind: str, message: str) -> None:
    if kind not in _warned:
        _warned.add(kind)
        warnings.warn(message, CacheWarning, stacklevel=4)


@cache
def _cpu_identity() -> str:
    """The machine and its CPU's feature flags: an XLA:CPU executable uses the host's instruction
    set."""
    flags = ""
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith(("flags", "Features", "model name")):
                    flags += line
                if line.strip() == "":  # the first processor's block is enough
                    break
    except OSError:
        flags = platform.processor()
    return platform.machine() + ":" + hashlib.sha256(flags.encode()).hexdigest()[:16]
