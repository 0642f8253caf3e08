"""The chunk store of a streamed sweep (:mod:`dynamics.app.sweep`): finished chunks kept on disk
under their content keys, so that a sweep killed part-way resumes from them.

A chunk is stored whole or not at all: its tables are written into a temporary folder inside the
store, which is then renamed to the chunk's key (a rename is atomic), so a folder with a chunk's
name always holds its finished tables. The store lives beside the output folder, not in its staging
folder (which a later run removes), and goes once the sweep's output is in place.

The key of a chunk hashes the key of its sweep (the scene's computing fields, the chunk size and
:func:`dynamics.engine.provenance.code_version`) with its index: a changed scene, chunk size or code
never reuses a chunk."""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import columns

if TYPE_CHECKING:
    import pyarrow as pa


def chunk_key(key: str, index: int) -> str:
    """The key of chunk ``index`` of the sweep whose key is ``key``."""
    return hashlib.sha256(f"{key}:{index}".encode()).hexdigest()[:20]


class ChunkStore:
    """Finished chunks of one sweep, a folder per chunk named by its content key."""

    def __init__(self, folder: Path, key: str):
        self.folder, self.key = Path(folder), key
        self.folder.mkdir(parents=True, exist_ok=True)

    def path(self, index: int) -> Path:
        return self.folder / f"chunk-{index:07d}-{chunk_key(self.key, index)}"

    def has(self, index: int) -> bool:
        """Whether chunk ``index`` is stored and readable. A folder whose files do not read (a
        crash of the machine can leave renamed files without their data) is removed, so that
        the chunk is computed again."""
        path = self.path(index)
        if not path.is_dir():
            return False
        try:
            for file in path.glob("*.parquet"):
                columns.check_readable(file)
        except Exception:  # a damaged file, whatever pyarrow calls it: not a finished chunk
            shutil.rmtree(path, ignore_errors=True)
            return False
        return True

    def put(self, index: int, tables: dict[str, dict[str, np.ndarray]]) -> None:
        """Store a chunk whole: its files into a temporary folder, flushed to disk, renamed to
        its key."""
        partial = Path(tempfile.mkdtemp(prefix=f".partial-{index:07d}-", dir=self.folder))
        for name, cols in tables.items():
            columns.write(partial / f"{name}.parquet", cols)
        _sync(partial)
        try:
            os.rename(partial, self.path(index))
        except OSError:
            shutil.rmtree(partial, ignore_errors=True)
            if not self.has(index):  # not "another process stored the same chunk first"
                raise

    def table(self, index: int, name: str) -> pa.Table:
        return columns.read(self.path(index) / f"{name}.parquet")

    def remove(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)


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


def store_folder(out: Path, key: str) -> Path:
    """Where the chunks of a sweep into output folder ``out`` are kept: beside it, by scene key."""
    return out.parent / f".{out.name}.sweep-{key[:16]}"
