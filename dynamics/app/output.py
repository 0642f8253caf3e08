"""The output folder of a scene run, replaced as a whole: at every instant its path holds the
complete earlier run or the complete new one, never a mix and never half of one.

A run reserves a staging folder beside the output first (so that an unusable location fails
before any work), writes every file there, and then swaps it in: on Linux with one
``renameat2(RENAME_EXCHANGE)`` (atomic), elsewhere with two renames (the path is absent for an
instant between them, never mixed). A symlinked output folder is resolved first: the folder it
points to is replaced and the link kept. The working folder, a folder above it and a mount point
cannot be replaced as a whole and are refused. The earlier run's files go with the old folder;
staging folders left by killed runs (their process is gone) are removed by the next run.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import sys
import tempfile
from pathlib import Path

from ..physics.validation import InputError


class OutputFolder:
    """A staging folder beside ``path``, swapped in by :meth:`commit`, removed by
    :meth:`discard`."""

    def __init__(self, path: str | os.PathLike):
        given = str(path)
        # a symlink: replace the folder it points to, keep the link
        self.path = Path(path).resolve()
        if self.path.exists() and not self.path.is_dir():
            raise InputError(
                f"out = {given!r} is an existing file, not a folder; give a folder path"
            )
        if (
            self.path == Path.cwd().resolve()
            or self.path in Path.cwd().resolve().parents
            or os.path.ismount(self.path)
        ):
            raise InputError(
                f"out = {given!r} is the working folder, one above it or a mount point, which "
                "cannot be replaced as a whole; give a folder inside it, e.g. "
                "out = 'jkr-impact-output'"
            )
        self.staging: Path | None = None
        self._old: Path | None = None
        _remove_stale(self.path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.staging = Path(
                tempfile.mkdtemp(prefix=f"{_prefix(self.path)}{os.getpid()}-", dir=self.path.parent)
            )
            umask = os.umask(0)
            os.umask(umask)
            self.staging.chmod(0o777 & ~umask)  # mkdtemp's folder is private; the output is not
        except OSError as exc:
            raise InputError(
                f"out = {str(self.path)!r} cannot be written ({exc.strerror or exc}); give a "
                "writable folder"
            ) from None

    def commit(self) -> None:
        """Put the staged files at ``path``, replacing what was there as a whole."""
        if self.staging is None:
            raise RuntimeError(
                "nothing is staged: the output folder was committed or discarded already"
            )
        try:
            if not self.path.is_dir():
                os.rename(self.staging, self.path)
                self.staging = None
            elif not _exchange(self.staging, self.path):
                # two renames: the earlier run is kept until the second
                self._old = Path(
                    tempfile.mkdtemp(
                        prefix=f"{_prefix(self.path)}{os.getpid()}-old-", dir=self.path.parent
                    )
                )
                os.rename(self.path, self._old / "run")
                try:
                    os.rename(self.staging, self.path)
                except OSError:
                    os.rename(self._old / "run", self.path)  # put the earlier run back
                    raise
        except OSError as exc:
            raise InputError(
                f"out = {str(self.path)!r} could not be replaced ({exc.strerror or exc}); the "
                "earlier run there is unchanged"
            ) from None
        self.discard()

    def discard(self) -> None:
        """Remove the staging folder (after a swap: the earlier run) and any leftover of a
        fallback."""
        for folder in (self.staging, self._old):
            if folder is not None:
                _remove(folder)
        self.staging = self._old = None


def _prefix(path: Path) -> str:
    return f".{path.name}.staging-"


def _remove_stale(path: Path) -> None:
    """Staging folders of runs whose process is gone (killed part-way)."""
    if not path.parent.is_dir():
        return
    for folder in path.parent.glob(_prefix(path) + "*"):
        pid = folder.name.removeprefix(_prefix(path)).split("-", 1)[0]
        if pid.isdigit() and not _alive(int(pid)):
            _remove(folder)


def _remove(path: Path) -> None:
    """A folder and what is in it; a symlink itself, never what it points to."""
    if path.is_symlink():
        path.unlink(missing_ok=True)
    else:
        shutil.rmtree(path, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux's renameat2 with RENAME_EXCHANGE); False where
    unavailable."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except AttributeError:  # a C library without it (glibc < 2.28, musl)
        return False
    at_fdcwd, rename_exchange = -100, 2
    return renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0
