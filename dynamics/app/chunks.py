"""The chunk store of a streamed sweep (:mod:`dynamics.app.sweep`): finished chunks kept on disk
under their content keys, so that a sweep killed part-way resumes from them.

A chunk is stored whole or not at all: its tables are written into a temporary folder inside the
store, which is then renamed to the chunk's key (a rename is atomic). A chunk counts as finished
only when its folder holds every table a chunk of its sweep has and each of them reads back
(:meth:`ChunkStore.has`); anything less is set aside and computed again. The store lives beside the
output folder, not in its staging folder (which a later run removes), and goes once the sweep's
output is in place.

Removal is safe against a kill at any point: a folder that goes (the whole store, or a damaged
chunk) is first renamed out of the way in one atomic step, then emptied; a kill while it is being
emptied leaves it under a name no run reads (``.removed-``), and the next run into the same output
removes it. One run at a time uses a store: the run holds the claim of its output folder
(:class:`dynamics.app.output.OutputFolder`), so whatever a killed run left half-done in the store
is the next run's to clear.

The key of a chunk hashes the key of its sweep (the scene's computing fields, the chunk size and
:func:`dynamics.engine.provenance.code_version`) with its index: a changed scene, chunk size or code
never reuses a chunk."""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import columns
from .output import remove_tree

if TYPE_CHECKING:
    import pyarrow as pa

#: Names of what a store holds besides finished chunks: chunks being written (left by a kill while
#: one was stored), and folders set aside to be removed. Neither is ever read.
PARTIAL = ".partial-"
REMOVED = ".removed-"


def chunk_key(key: str, index: int) -> str:
    """The key of chunk ``index`` of the sweep whose key is ``key``."""
    return hashlib.sha256(f"{key}:{index}".encode()).hexdigest()[:20]


class ChunkStore:
    """Finished chunks of one sweep, a folder per chunk named by its content key, each holding
    the tables ``tables`` (``NAME.parquet``). Opening it clears what a killed run left half-done
    in it (the caller holds the claim of the sweep's output, so no other run is writing)."""

    def __init__(self, folder: Path, key: str, tables: Sequence[str]):
        self.folder, self.key, self.tables = Path(folder), key, tuple(tables)
        self.folder.mkdir(parents=True, exist_ok=True)
        for entry in self.folder.iterdir():
            if entry.name.startswith(PARTIAL) or REMOVED in entry.name:
                remove_tree(entry)

    def path(self, index: int) -> Path:
        return self.folder / f"chunk-{index:07d}-{chunk_key(self.key, index)}"

    def has(self, index: int) -> bool:
        """Whether chunk ``index`` is finished: its folder holds every table of ``tables``, and
        each reads back (its footer and schema). A folder with a table missing (what a kill while
        an earlier version removed the store left) or a file that does not read (a crash of the
        machine can leave renamed files without their data) is set aside, and the chunk is
        computed again."""
        path = self.path(index)
        if not path.is_dir():
            return False
        try:
            for name in self.tables:
                columns.check_readable(path / f"{name}.parquet")
        except Exception:  # missing or damaged, whatever pyarrow calls it: not a finished chunk
            _set_aside_and_remove(path, self.folder)
            return False
        return True

    def put(self, index: int, tables: dict[str, dict[str, np.ndarray]]) -> None:
        """Store a chunk whole: its files into a temporary folder, flushed to disk, renamed to
        its key."""
        partial = Path(tempfile.mkdtemp(prefix=f"{PARTIAL}{index:07d}-", dir=self.folder))
        for name, cols in tables.items():
            columns.write(partial / f"{name}.parquet", cols)
        _sync(partial)
        try:
            os.rename(partial, self.path(index))
        except OSError:
            remove_tree(partial)
            if not self.has(index):  # not "another process stored the same chunk first"
                raise

    def table(self, index: int, name: str) -> pa.Table:
        return columns.read(self.path(index) / f"{name}.parquet")

    def remove(self) -> None:
        """The whole store, renamed out of the way first: a kill at any point leaves either the
        store whole or a folder no run reads, which :func:`remove_abandoned` clears."""
        _set_aside_and_remove(self.folder, self.folder.parent)


def _set_aside_and_remove(path: Path, within: Path) -> None:
    """Rename ``path`` into a new folder of ``within`` named ``path``'s name and ``.removed-`` (one
    atomic step: its name is gone at once), then remove that folder."""
    aside = Path(tempfile.mkdtemp(prefix=f"{path.name}{REMOVED}", dir=within))
    try:
        os.rename(path, aside / path.name)
    except OSError:
        remove_tree(path)  # where it cannot be renamed: removed in place, as far as it goes
    remove_tree(aside)


def _sync(folder: Path) -> None:
    """fsync every file of ``folder`` and the folder itself, so that the rename which publishes it
    never gets to disk before its contents."""
    for file in folder.iterdir():
        with open(file, "rb") as f:
            os.fsync(f.fileno())
    descriptor = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def _store_prefix(out: Path) -> str:
    return f".{out.name}.sweep-"


def store_folder(out: Path, key: str) -> Path:
    """Where the chunks of a sweep into output folder ``out`` are kept: beside it, by scene key."""
    return out.parent / f"{_store_prefix(out)}{key[:16]}"


def remove_abandoned(out: Path) -> None:
    """Stores of sweeps into ``out`` whose removal a kill interrupted (set aside, half emptied).
    The caller holds the claim of ``out``: no run is removing them now."""
    prefix = _store_prefix(out)
    for entry in out.parent.iterdir():
        if entry.name.startswith(prefix) and REMOVED in entry.name:
            remove_tree(entry)
