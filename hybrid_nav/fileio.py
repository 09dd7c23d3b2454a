"""Atomic file writes: a result or checkpoint is either the old file or the complete new one."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any


def _default_mode() -> int:
    """The mode ``open()`` gives a new file: ``0o666`` less the process umask."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


TEMP_PREFIX = "."
TEMP_SUFFIX = ".tmp"


def temp_files(folder: str | Path) -> list[Path]:
    """The temporary files :func:`atomic_write_bytes` leaves in ``folder`` if the process dies
    between creating one and renaming it (``.NAME.XXXXXXXX.tmp``)."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    return sorted(
        p
        for p in folder.glob(f"{TEMP_PREFIX}*{TEMP_SUFFIX}")
        if p.is_file() and p.name.count(".") >= 3
    )


def clean_temp_files(folder: str | Path) -> list[Path]:
    """Remove the leftover temporary files of interrupted atomic writes in ``folder`` (call it
    while holding the folder's lock, so no live writer's file goes); returns what went."""
    removed = []
    for path in temp_files(folder):
        try:
            path.unlink()
            removed.append(path)
        except FileNotFoundError:
            pass
    return removed


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename).

    The file gets the usual mode of a new file (``0o666`` less the umask), not the ``0o600``
    of :func:`tempfile.mkstemp`. If anything fails, the old file is left as it was and the
    temporary file is removed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        dir=path.parent, prefix=f"{TEMP_PREFIX}{path.name}.", suffix=TEMP_SUFFIX
    )
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fchmod(fh.fileno(), _default_mode())
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=False) + "\n")


def atomic_write_png(path: str | Path, rgb: Any) -> None:
    """Write an RGB uint8 image as PNG atomically."""
    import cv2
    import numpy as np

    img = np.ascontiguousarray(rgb)
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".png", img)
    if not ok:
        raise OSError(f"could not encode {path}")
    atomic_write_bytes(path, buf.tobytes())


def save_figure_png(fig: Any, path: str | Path, dpi: int = 110) -> None:
    """Render a matplotlib figure to PNG, close it, and write the file atomically."""
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
