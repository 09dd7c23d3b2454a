"""``hybrid_nav.runner.results``: every result file carries its provenance and is written
atomically."""

from __future__ import annotations

import json
import shlex
import subprocess
import sys

import pytest

from hybrid_nav.fileio import temp_files
from hybrid_nav.runner.results import Clock, emit, git_state, seed_ranges, write_result
from tests.helpers import ROOT

FIELDS = {
    "git_sha",
    "git_dirty",
    "seeds",
    "wall_s",
    "cpu_s",
    "command",
    "python",
    "hybrid_nav",
    "finished_utc",
}


def test_a_written_result_carries_its_provenance(tmp_path):
    clock = Clock()
    sum(i * i for i in range(200_000))  # some CPU time to measure
    path = tmp_path / "sub" / "r.json"
    text = write_result(
        path,
        {"success_rate": 0.5, "provenance": "stale"},
        [3, 4, 5, 9],
        clock,
        argv=["bench/x.py", "--seed", "3", "a b"],
    )
    doc = json.loads(path.read_text())
    assert text == path.read_text()
    assert doc["success_rate"] == 0.5
    prov = doc["provenance"]
    assert set(prov) == FIELDS
    assert list(doc)[-1] == "provenance"  # the caller's stale one replaced, at the end
    assert prov["seeds"] == [[3, 5], [9, 9]]
    assert prov["command"] == "python bench/x.py --seed 3 'a b'"
    assert shlex.split(prov["command"])[-1] == "a b"
    assert prov["wall_s"] >= 0 and prov["cpu_s"] > 0
    head = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True
    )
    if head.returncode == 0:  # a git checkout: the commit that ran
        assert prov["git_sha"] == head.stdout.strip() and isinstance(prov["git_dirty"], bool)


def test_outside_a_git_checkout_the_sha_is_none(tmp_path):
    assert git_state(tmp_path) == (None, None)


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "r.json"
    write_result(path, {"x": 1}, None, Clock(), argv=[])
    before = path.read_text()
    with pytest.raises(TypeError):
        write_result(path, {"x": object()}, None, Clock(), argv=[])
    assert path.read_text() == before and json.loads(before)["provenance"]["seeds"] is None
    assert temp_files(tmp_path) == []


def test_emit_prints_what_it_writes(tmp_path, capsys):
    path = tmp_path / "r.json"
    emit({"a": [1, 2]}, range(10, 13), Clock(), path, argv=sys.argv[:1])
    out = capsys.readouterr().out
    assert out == path.read_text()
    assert json.loads(out)["provenance"]["seeds"] == [[10, 12]]


def test_seed_ranges_keep_the_order():
    assert seed_ranges([]) == []
    assert seed_ranges([5, 6, 7, 1, 2, 4]) == [[5, 7], [1, 2], [4, 4]]
