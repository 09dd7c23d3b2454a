"""Output folders and files: where a command writes, checked before any work starts.

- :func:`default_out`: ``out/`` plus the scenario's name made safe (no folder separators, no
  leading dots), so a ``name:`` such as ``/etc`` or ``../../x`` stays inside ``out/``.
- :func:`check_out_dir` / :func:`check_out_file`: an ``--out`` that is an existing file, a
  folder that cannot be created or written, a ``--json`` file whose folder cannot be written:
  one-line :class:`~hybrid_nav.errors.UsageError` before the first episode.
- :class:`OutputFolder`: a ``run`` or ``train`` holds an exclusive ``fcntl.flock`` on
  ``DIR/.hybrid-nav.lock`` for its whole life (the kernel drops it when the process ends, however
  it ends). A second command on a busy folder is one line, exit 2. A folder that holds a
  finished (or interrupted) piece of work is reused only with ``overwrite`` (its previous
  outputs are removed first, so old and new files never mix) or continued with ``resume``.
  Temporary files of interrupted atomic writes are removed once the lock is held.
"""

from __future__ import annotations

import errno
import fcntl
import os
import re
import tempfile
from collections.abc import Iterable
from pathlib import Path
from types import TracebackType

from hybrid_nav.errors import UsageError
from hybrid_nav.fileio import clean_temp_files

LOCK_NAME = ".hybrid-nav.lock"
OUT_ROOT = Path("out")


def sanitise_name(name: str) -> str:
    """A scenario name as one safe folder name: characters other than letters, digits, ``.``,
    ``_`` and ``-`` become ``_``, leading dots go (no ``..``, no hidden folder), at most 100
    characters; ``scenario`` if nothing is left."""
    safe = re.sub(r"[^A-Za-z0-9._-]", "_", str(name)).lstrip(".")[:100]
    return safe or "scenario"


def default_out(name: str, root: str | Path = OUT_ROOT) -> Path:
    """``root / sanitise_name(name)``: always a direct child of ``root``."""
    return Path(root) / sanitise_name(name)


def _probe_writable(folder: Path, flag: str) -> None:
    """Create and remove a file in ``folder`` (``os.access`` says yes to root on a read-only
    file system)."""
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".hybrid-nav-probe.", suffix=".tmp")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise UsageError(
            f"{flag} {folder}: cannot write in this folder ({exc.strerror or exc})"
        ) from None


def check_out_dir(path: str | Path, flag: str = "--out") -> Path:
    """Create the output folder ``path`` if needed and check it can be written; an existing
    file, a path through a file or a folder that cannot be written is a one-line
    :class:`UsageError`."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UsageError(f"{flag} {out}: exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        what = (
            "a part of the path is a file"
            if exc.errno in (errno.ENOTDIR, errno.EEXIST)
            else exc.strerror or str(exc)
        )
        raise UsageError(f"{flag} {out}: cannot create folder ({what})") from None
    _probe_writable(out, flag)
    return out


def check_out_file(path: str | Path, flag: str = "--json") -> Path:
    """Check that the file ``path`` can be written (atomically: its folder must take a new
    file); its folder is created if missing. A folder at ``path`` is a :class:`UsageError`."""
    target = Path(path)
    if target.is_dir():
        raise UsageError(f"{flag} {target}: is a folder; expected a file name")
    folder = target.parent if str(target.parent) else Path(".")
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"{flag} {target}: {folder} is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(
            f"{flag} {target}: cannot create its folder ({exc.strerror or exc})"
        ) from None
    _probe_writable(folder, flag)
    return target


class OutputFolder:
    """An output folder held for one ``run`` or ``train`` (a context manager).

    Args:
        path: the folder (created if missing).
        finished: file names whose presence means the folder holds earlier work
            (``results.json``; ``checkpoint.npz``).
        outputs: glob patterns of the files the command writes; with ``overwrite`` they are
            removed before the new work starts.
        overwrite: reuse a folder holding earlier work, removing its outputs.
        resume: continue the earlier work (the command reads what is there).
        flag: the option that named the folder, for messages.
        hint: what to say when earlier work is found and neither flag is given.

    Entering takes the lock (a :class:`UsageError` if another process holds it), refuses a
    folder with earlier work unless ``overwrite`` or ``resume``, removes leftover temporary files
    and, with ``overwrite``, the old outputs. Leaving releases the lock.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        finished: Iterable[str],
        outputs: Iterable[str],
        overwrite: bool = False,
        resume: bool = False,
        flag: str = "--out",
        hint: str | None = None,
    ) -> None:
        if overwrite and resume:
            raise UsageError("--overwrite and --resume: expected at most one of them")
        self.path = Path(path)
        self.finished = tuple(finished)
        self.outputs = tuple(outputs)
        self.overwrite, self.resume, self.flag = overwrite, resume, flag
        self.hint = hint
        self._fd: int | None = None
        self.earlier: list[str] = []
        """The ``finished`` files found when the folder was taken."""

    def __enter__(self) -> OutputFolder:
        self.acquire()
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.release()

    def acquire(self) -> None:
        check_out_dir(self.path, self.flag)
        lock = self.path / LOCK_NAME
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
        except OSError as exc:
            raise UsageError(
                f"{self.flag} {self.path}: cannot create the lock file "
                f"{LOCK_NAME} ({exc.strerror or exc})"
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = _read_pid(fd)
            os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                who = f" (process {holder})" if holder else ""
                raise UsageError(
                    f"{self.flag} {self.path}: in use by another run or "
                    f"train{who}; wait for it or choose another folder"
                ) from None
            raise UsageError(
                f"{self.flag} {self.path}: cannot lock the folder ({exc.strerror or exc})"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        try:
            self._take()
        except BaseException:
            self.release()
            raise

    def _take(self) -> None:
        clean_temp_files(self.path)
        self.earlier = [name for name in self.finished if (self.path / name).exists()]
        if self.earlier and not (self.overwrite or self.resume):
            hint = self.hint or "pass --overwrite to replace it"
            raise UsageError(
                f"{self.flag} {self.path}: holds earlier work ({', '.join(self.earlier)}); {hint}"
            )
        if self.overwrite:
            self.remove_outputs()

    def remove_outputs(self) -> list[Path]:
        """Remove the files matching ``outputs`` (the lock file stays); returns them."""
        removed = []
        for pattern in self.outputs:
            for path in sorted(self.path.glob(pattern)):
                if path.is_file() and path.name != LOCK_NAME:
                    path.unlink()
                    removed.append(path)
        return removed

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None


def _read_pid(fd: int) -> int | None:
    try:
        text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
        return int(text) if text.isdigit() else None
    except OSError:
        return None
