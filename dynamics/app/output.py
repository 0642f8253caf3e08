"""The output folder of a scene run, replaced as a whole: at every instant its path holds the
complete earlier run or the complete new one, never a mix and never half of one. It writes only
what it owns and deletes nothing else.

What it may replace: a new path, an empty folder, or a folder that holds an earlier run of this
package and nothing else. A run marks its folder with :data:`MARKER`, a file listing every file
the run wrote, put into the staging folder last and so published by the same swap as the rest. A
folder that holds anything else (no marker, a file its marker does not list, a folder, a mount
point or a file of another filesystem) is refused before any work, naming the folder and what is
in it; it is checked again just before the swap, so that files put there during the run are not
replaced either.

One run at a time: a run claims its output path with an exclusive ``flock`` on a lock file beside
it (:data:`LOCK_SUFFIX`) and holds it until its staging folder and what it replaced are removed; a
second run into the same path is refused at once, naming the process that holds it. The kernel
drops the claim of a killed process, so a kill never blocks the next run; the lock file is
removed by the run that held it (and left by a killed one, for the next to take).

A run reserves a staging folder beside the output first (so that an unusable location fails
before any work), writes every file there, and then swaps it in: on Linux with one
``renameat2(RENAME_EXCHANGE)`` (atomic), elsewhere with two renames (the path is absent for an
instant between them, never mixed). A symlinked output folder is resolved first: the folder it
points to is replaced and the link kept. The working folder, a folder above it and a mount point
cannot be replaced as a whole and are refused. The earlier run's files go with the old folder;
staging folders left by killed runs are removed by the next run (which holds the claim, so no
other run is using them). Every removal is :func:`remove_tree`, which never follows a symlink or
enters another filesystem.
"""

from __future__ import annotations

import ctypes
import errno
import fcntl
import json
import os
import re
import stat
import sys
import tempfile
from pathlib import Path

from ..physics.validation import InputError

#: The file that marks a folder as an earlier run of this package: JSON naming the writer and
#: every other file the run wrote.
MARKER = ".jkr-impact"
#: The ``written_by`` of a marker: what a folder's marker must say to be taken as ours.
WRITTEN_BY = "jkr-impact"
#: The lock file of output folder D is D's parent / f".{D.name}{LOCK_SUFFIX}".
LOCK_SUFFIX = ".jkr-impact.lock"
#: At most this many of a refused folder's entries are named in the message.
NAMED = 5


class OutputFolder:
    """A staging folder beside ``path``, swapped in by :meth:`commit`; :meth:`discard` removes
    what is left and ends the claim of ``path``."""

    def __init__(self, path: str | os.PathLike):
        self.given = str(path)
        try:  # a symlink: replace the folder it points to, keep the link
            self.path = Path(path).resolve()
            _refuse_unreplaceable(self.path, self.given)
        except (OSError, RuntimeError) as exc:  # (RuntimeError: a symlink loop, Python < 3.13)
            raise InputError(f"out = {self.given!r} cannot be used: {unusable(exc)}") from None
        self.staging: Path | None = None
        self._old: Path | None = None
        self._claim: int | None = None
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._claim = _claim(_lock_path(self.path), self.given)
            self._refuse_foreign(during=False)
            _remove_stale(self.path)
            self.staging = Path(
                tempfile.mkdtemp(prefix=f"{_prefix(self.path)}{os.getpid()}-", dir=self.path.parent)
            )
            umask = os.umask(0)
            os.umask(umask)
            self.staging.chmod(0o777 & ~umask)  # mkdtemp's folder is private; the output is not
        except OSError as exc:
            self.discard()
            raise InputError(
                f"out = {str(self.path)!r} cannot be written: {unusable(exc)}"
            ) from None
        except BaseException:
            self.discard()
            raise

    def write_failed(self, exc: OSError) -> str:
        """What a run says when writing its files into the staging folder failed with ``exc``."""
        return (
            f"out = {self.given!r}: the run's files could not be written: {unusable(exc)} "
            f"({self.given} is as it was)"
        )

    def commit(self) -> None:
        """Put the staged files at ``path``, replacing what was there as a whole, and remove the
        earlier run. The claim of ``path`` is kept until :meth:`discard` (the caller may have
        more to remove first, e.g. a sweep's chunk store)."""
        if self.staging is None:
            raise RuntimeError(
                "nothing is staged: the output folder was committed or discarded already"
            )
        _mark(self.staging)
        self._refuse_foreign(during=True)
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
        self._remove_leftovers()

    def discard(self) -> None:
        """Remove the staging folder (after a swap: the earlier run) and any leftover of a
        fallback, then end the claim of ``path``. Safe to call more than once."""
        try:
            self._remove_leftovers()
        finally:
            if self._claim is not None:
                _release(self._claim, _lock_path(self.path))
                self._claim = None

    def _remove_leftovers(self) -> None:
        for folder in (self.staging, self._old):
            if folder is not None:
                remove_tree(folder)
        self.staging = self._old = None

    def _refuse_foreign(self, *, during: bool) -> None:
        """InputError if the folder at ``path`` holds anything this package did not write; with
        ``during``, what was put there while this run computed (the new run is not written)."""
        foreign = foreign_entries(self.path)
        if not foreign:
            return
        named = ", ".join(foreign[:NAMED]) + (
            f" and {len(foreign) - NAMED} more" if len(foreign) > NAMED else ""
        )
        when = (
            " (put there while this run computed; this run's files were not written)"
            if during
            else ""
        )
        raise InputError(
            f"out = {self.given!r} holds what jkr-impact did not write: {named}{when}. It writes "
            "only into a new or empty folder or over an earlier run of its own (marked by its "
            f"file {MARKER}), and never deletes anything else: give another output folder, or "
            "move those away"
        )


def foreign_entries(folder: Path) -> list[str]:
    """What in ``folder`` an earlier run of this package did not write, by name (a folder with a
    trailing ``/``): every entry of a folder without a valid :data:`MARKER`; else the entries its
    marker does not list, and any folder (a run writes none), mount point or file of another
    filesystem, whatever their names. Nothing for a path that is not a folder."""
    try:
        device = os.stat(folder).st_dev
        with os.scandir(folder) as scan:
            entries = sorted(scan, key=lambda e: e.name)
    except (FileNotFoundError, NotADirectoryError):
        return []
    owned = _marked_files(folder)
    foreign = []
    for entry in entries:
        info = entry.stat(follow_symlinks=False)
        if info.st_dev != device:
            foreign.append(f"{entry.name} (a mount point or another filesystem)")
        elif stat.S_ISDIR(info.st_mode):
            foreign.append(f"{entry.name}/")
        elif owned is None or entry.name not in owned:
            foreign.append(entry.name)
    return foreign


def _marked_files(folder: Path) -> frozenset[str] | None:
    """The names a valid marker in ``folder`` lists, the marker itself included; None without
    one (missing, a symlink, not JSON, or another writer's)."""
    marker = folder / MARKER
    try:
        if not stat.S_ISREG(os.lstat(marker).st_mode):
            return None
        about = json.loads(marker.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(about, dict) or about.get("written_by") != WRITTEN_BY:
        return None
    files = about.get("files")
    if not isinstance(files, list) or not all(isinstance(name, str) for name in files):
        return None
    return frozenset(files) | {MARKER}


def _mark(staging: Path) -> None:
    """The marker of a run, listing every file in its staging folder: written last, so that it
    is published by the same swap as the files it lists."""
    files = sorted(p.name for p in staging.iterdir() if p.name != MARKER)
    about = {
        "written_by": WRITTEN_BY,
        "files": files,
        "note": "the next jkr-impact run into this folder replaces it as a whole; it does so "
        "only while the folder holds these files and nothing else",
    }
    (staging / MARKER).write_text(json.dumps(about, indent=1) + "\n", encoding="utf-8")


def unusable(exc: OSError | RuntimeError) -> str:
    """Why a path cannot be written, in words, and what to do: for the errors a file system gives
    (a full disk, a name too long, a symlink loop, no permission, ...)."""
    if isinstance(exc, RuntimeError) or exc.errno == errno.ELOOP:
        return "it is a loop of symbolic links; give a folder path"
    advice = {
        errno.ENOSPC: "no space is left on its file system; free some space or give a folder on "
        "another file system",
        errno.EDQUOT: "the disk quota there is spent; free some space or give another folder",
        errno.ENAMETOOLONG: "its name, or one of its folders' names, is longer than the file "
        "system allows; give a shorter path",
        errno.EROFS: "its file system is read-only; give a writable folder",
    }.get(exc.errno or 0)
    return advice or f"{exc.strerror or exc}; give a writable folder"


def _refuse_unreplaceable(path: Path, given: str) -> None:
    """InputError for an output path that is a file, or a folder that cannot be replaced as a
    whole (the working folder, one above it, a mount point)."""
    if path.exists() and not path.is_dir():
        raise InputError(f"out = {given!r} is an existing file, not a folder; give a folder path")
    cwd = Path.cwd().resolve()
    if path == cwd or path in cwd.parents or os.path.ismount(path):
        raise InputError(
            f"out = {given!r} is the working folder, one above it or a mount point, which "
            "cannot be replaced as a whole; give a folder inside it, e.g. "
            "out = 'jkr-impact-output'"
        )


def _prefix(path: Path) -> str:
    return f".{path.name}.staging-"


def _lock_path(path: Path) -> Path:
    return path.parent / f".{path.name}{LOCK_SUFFIX}"


def _claim(lock: Path, given: str) -> int:
    """An exclusive, non-blocking ``flock`` of ``lock`` (created if missing), as an open file
    descriptor; InputError naming the holder if another run has it. The file holds the pid of
    its holder, for that message."""
    while True:
        # (not through a symlink: its target would be truncated to hold the pid)
        descriptor = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(descriptor, 32).decode(errors="replace").strip()
            os.close(descriptor)
            raise InputError(
                f"out = {given!r} is being written by another jkr-impact run right now "
                f"(process {holder or 'unknown'}; claimed by {str(lock)!r}); wait for it to "
                "end, or give another output folder"
            ) from None
        except BaseException:
            os.close(descriptor)
            raise
        if _still_named(descriptor, lock):
            os.ftruncate(descriptor, 0)
            os.write(descriptor, f"{os.getpid()}\n".encode())
            return descriptor
        # a run that ended between the open and the lock removed this file: claim the file
        # that is there now (or a new one), not the removed one that no other run can see
        os.close(descriptor)


def _still_named(descriptor: int, lock: Path) -> bool:
    """Whether ``lock`` still names the file open as ``descriptor``."""
    try:
        named = os.stat(lock)
    except FileNotFoundError:
        return False
    opened = os.fstat(descriptor)
    return (named.st_dev, named.st_ino) == (opened.st_dev, opened.st_ino)


def _release(descriptor: int, lock: Path) -> None:
    """End a claim: the lock file is removed while still held (so that no run can claim it
    after the removal: see :func:`_claim`), then closed."""
    try:
        if _still_named(descriptor, lock):
            lock.unlink(missing_ok=True)
    except OSError:
        pass  # a lock file left behind is claimed by the next run; nothing depends on its removal
    finally:
        os.close(descriptor)


def _remove_stale(path: Path) -> None:
    """Staging folders of earlier runs into ``path`` (killed part-way), named as
    :class:`OutputFolder` names them (the prefix, a pid, a dash): the caller holds the claim of
    ``path``, so no run is using them."""
    staged = re.compile(re.escape(_prefix(path)) + r"[0-9]+-")
    for entry in path.parent.iterdir():
        if staged.match(entry.name):
            remove_tree(entry)


def remove_tree(path: Path) -> None:
    """Remove ``path`` and everything below it, as ``shutil.rmtree(ignore_errors=True)`` would,
    but never through a symlink (a symlink is removed itself) and never into another
    filesystem: a mount point below ``path`` is left mounted and whole, with the folders above
    it, where rmtree would delete the mounted files and then fail on the mount point. Folders are
    opened relative to their parent's descriptor without following symlinks, so that a folder
    swapped for a link while this runs is not followed either."""
    try:
        parent = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return
    try:
        try:
            info = os.stat(path.name, dir_fd=parent, follow_symlinks=False)
        except OSError:
            return
        if stat.S_ISDIR(info.st_mode):
            _remove_folder(parent, path.name, os.fstat(parent).st_dev)
        else:
            _quietly(os.unlink, path.name, dir_fd=parent)
    finally:
        os.close(parent)


def _remove_folder(parent: int, name: str, device: int) -> None:
    """The folder ``name`` of the folder open as ``parent``, and what is in it, on ``device``."""
    try:
        descriptor = os.open(name, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW, dir_fd=parent)
    except OSError:
        return
    try:
        if os.fstat(descriptor).st_dev != device:
            return  # a mount point: neither entered nor removed
        with os.scandir(descriptor) as scan:
            entries = list(scan)
        for entry in entries:
            if entry.is_dir(follow_symlinks=False):
                _remove_folder(descriptor, entry.name, device)
            else:
                _quietly(os.unlink, entry.name, dir_fd=descriptor)
    except OSError:
        pass  # removed as far as it goes, as rmtree(ignore_errors=True)
    finally:
        os.close(descriptor)
    _quietly(os.rmdir, name, dir_fd=parent)


def _quietly(remove, name: str, *, dir_fd: int) -> None:
    try:
        remove(name, dir_fd=dir_fd)
    except OSError:
        pass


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
