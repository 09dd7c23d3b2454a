"""Atomic writes: the usual file mode, and an interrupted write leaves the old file intact."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from hybrid_nav import fileio


def mode_of(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_new_file_gets_the_usual_mode(tmp_path: Path, umask: int) -> None:
    old = os.umask(umask)
    try:
        fileio.atomic_write_bytes(tmp_path / "a.bin", b"data")
        with open(tmp_path / "plain.bin", "wb") as fh:  # what open() would give
            fh.write(b"data")
    finally:
        os.umask(old)
    assert mode_of(tmp_path / "a.bin") == 0o666 & ~umask
    assert mode_of(tmp_path / "a.bin") == mode_of(tmp_path / "plain.bin")


def test_text_and_json_writers_replace_the_file(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "r.json"
    fileio.atomic_write_json(path, {"a": 1})
    fileio.atomic_write_text(path, "new\n")
    assert path.read_text() == "new\n"
    assert os.listdir(path.parent) == ["r.json"]


class Boom(Exception):
    pass


def test_interrupted_write_leaves_old_file_and_no_temp(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "results.json"
    path.write_bytes(b"old contents")
    real_fdopen = os.fdopen

    class Failing:
        def __init__(self, fh):
            self.fh = fh

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()
            return False

        def write(self, data: bytes) -> int:
            self.fh.write(data[: len(data) // 2])  # half written, then the failure
            raise Boom("disk full")

    monkeypatch.setattr(fileio.os, "fdopen", lambda fd, mode: Failing(real_fdopen(fd, mode)))
    with pytest.raises(Boom):
        fileio.atomic_write_bytes(path, b"new contents that never land")
    assert path.read_bytes() == b"old contents"
    assert os.listdir(tmp_path) == ["results.json"]


def test_interrupt_before_rename_leaves_old_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "ckpt.bin"
    path.write_bytes(b"old")

    def no_replace(src: str, dst: str) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(fileio.os, "replace", no_replace)
    with pytest.raises(KeyboardInterrupt):
        fileio.atomic_write_bytes(path, b"new")
    assert path.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["ckpt.bin"]
