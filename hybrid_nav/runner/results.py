"""Result files of benchmarks and evaluations, with the provenance every result needs.

A figure is only as good as what can be said about how it was made. :func:`write_result`
(and :func:`emit`, which also prints it) adds a ``provenance`` record to a result document and
writes it atomically:

- ``git_sha``: the commit of the source tree that ran (``None`` outside a git checkout), and
  ``git_dirty``: whether that tree had uncommitted changes to tracked files;
- ``seeds``: the seeds the result is over, as runs of consecutive seeds ``[first, last]``
  (``[[7000, 7099]]`` for seeds 7000..7099; ``[[3, 3], [9, 10]]`` for 3, 9 and 10);
- ``wall_s`` and ``cpu_s``: wall-clock and CPU seconds since the :class:`Clock` started (CPU
  of this process and of its waited-for child processes; work in other processes, such as Ray
  workers, is in the wall time only);
- ``command``: the command line (``sys.argv``, shell-quoted);
- ``python``, ``hybrid_nav`` (the package version) and ``finished_utc``.
"""

from __future__ import annotations

import datetime as _dt
import json
import platform
import resource
import shlex
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hybrid_nav.fileio import atomic_write_text

__all__ = [
    "Clock",
    "emit",
    "git_state",
    "provenance",
    "result_text",
    "script_argv",
    "seed_ranges",
    "write_result",
]

PROVENANCE_KEY = "provenance"
"""The key of the provenance record in a result document."""


def _cpu_now() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


@dataclass
class Clock:
    """Wall and CPU time since it was made (``Clock()`` at the start of a benchmark)."""

    wall0: float = field(default_factory=time.perf_counter)
    cpu0: float = field(default_factory=_cpu_now)

    @property
    def wall_s(self) -> float:
        """Wall-clock seconds since the start."""
        return time.perf_counter() - self.wall0

    @property
    def cpu_s(self) -> float:
        """CPU seconds (user + system, this process and its reaped children) since the start."""
        return _cpu_now() - self.cpu0


def git_state(where: str | Path | None = None) -> tuple[str | None, bool | None]:
    """The commit checked out at ``where`` (default: the package's source tree) and whether
    tracked files differ from it; ``(None, None)`` when that is no git checkout or git is
    missing."""
    root = Path(where) if where is not None else Path(__file__).resolve().parents[2]
    try:
        sha = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = (
            subprocess.run(
                ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                capture_output=True,
                text=True,
                timeout=10,
                check=True,
            ).stdout.strip()
            != ""
        )
    except (OSError, subprocess.SubprocessError):
        return None, None
    return (sha or None), (dirty if sha else None)


def seed_ranges(seeds: Sequence[int]) -> list[list[int]]:
    """``seeds`` (in their order) as runs of consecutive seeds, ``[first, last]`` each."""
    runs: list[list[int]] = []
    for seed in (int(s) for s in seeds):
        if runs and seed == runs[-1][1] + 1:
            runs[-1][1] = seed
        else:
            runs.append([seed, seed])
    return runs


def script_argv(script: str | Path, argv: Sequence[str] | None) -> list[str]:
    """The command line of a script whose ``main(argv)`` was called: ``sys.argv`` when
    ``argv`` is None (run from the shell), else the script's path (relative to the working
    folder where it lies below it) followed by ``argv`` (called from Python)."""
    if argv is None:
        return list(sys.argv)
    path = Path(script).resolve()
    try:
        shown = str(path.relative_to(Path.cwd()))
    except ValueError:
        shown = str(path)
    return [shown, *argv]


def provenance(
    seeds: Sequence[int] | None, clock: Clock, argv: Sequence[str] | None = None
) -> dict[str, Any]:
    """The provenance record of a result (see the module docstring).

    Args:
        seeds: the seeds the result is over (None: none apply).
        clock: started when the work began; its wall and CPU seconds so far are recorded.
        argv: the command line (default: ``sys.argv``).

    Returns:
        A JSON-serialisable dict.
    """
    import hybrid_nav

    sha, dirty = git_state()
    args = list(sys.argv if argv is None else argv)
    return {
        "git_sha": sha,
        "git_dirty": dirty,
        "seeds": None if seeds is None else seed_ranges(seeds),
        "wall_s": round(clock.wall_s, 3),
        "cpu_s": round(clock.cpu_s, 3),
        "command": shlex.join(["python", *args]) if args else "",
        "python": platform.python_version(),
        "hybrid_nav": getattr(hybrid_nav, "__version__", None),
        "finished_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }


def result_text(
    result: dict[str, Any],
    seeds: Sequence[int] | None,
    clock: Clock,
    argv: Sequence[str] | None = None,
    indent: int | None = 2,
) -> str:
    """``result`` with its provenance (under :data:`PROVENANCE_KEY`, last) as JSON text."""
    doc = {k: v for k, v in result.items() if k != PROVENANCE_KEY}
    doc[PROVENANCE_KEY] = provenance(seeds, clock, argv)
    return json.dumps(doc, indent=indent) + "\n"


def write_result(
    path: str | Path,
    result: dict[str, Any],
    seeds: Sequence[int] | None,
    clock: Clock,
    argv: Sequence[str] | None = None,
    indent: int | None = 2,
) -> str:
    """Write ``result`` with its provenance to ``path`` atomically; return the text written.

    Args:
        path: the JSON file (its folder is made).
        result: the result document (not modified).
        seeds: the seeds it is over.
        clock: started when the work began.
        argv: the command line (default: ``sys.argv``).
        indent: JSON indent.
    """
    text = result_text(result, seeds, clock, argv, indent)
    atomic_write_text(path, text)
    return text


def emit(
    result: dict[str, Any],
    seeds: Sequence[int] | None,
    clock: Clock,
    path: str | Path | None = None,
    argv: Sequence[str] | None = None,
    indent: int | None = 2,
) -> str:
    """Print ``result`` with its provenance as JSON on stdout (a bench script's output) and,
    with ``path``, write the same text there atomically. Returns the text."""
    text = result_text(result, seeds, clock, argv, indent)
    if path is not None:
        atomic_write_text(path, text)
    sys.stdout.write(text)
    sys.stdout.flush()
    return text
