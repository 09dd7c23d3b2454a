"""BENCHMARKS.md is what bench/make_benchmarks.py writes from results/, and results/ holds only
the files a table cites."""

from __future__ import annotations

import importlib.util
import json
import sys

import pytest

from tests.helpers import ROOT


def _module():
    spec = importlib.util.spec_from_file_location(
        "make_benchmarks", ROOT / "bench" / "make_benchmarks.py"
    )
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


def test_benchmarks_md_is_generated_from_results():
    text = _module().render()
    assert (ROOT / "BENCHMARKS.md").read_text(encoding="utf-8") == text, (
        "BENCHMARKS.md is stale: run python bench/make_benchmarks.py"
    )


def test_every_result_file_is_cited_and_every_row_names_one():
    mod = _module()
    cited = {row.file for table in mod.TABLES for row in table.rows}
    assert cited == {p.name for p in (ROOT / "results").glob("*.json")}
    text = (ROOT / "BENCHMARKS.md").read_text(encoding="utf-8")
    rows = [line for line in text.splitlines() if line.startswith("| ") and "(results/" in line]
    assert len(rows) == sum(len(t.rows) for t in mod.TABLES)
    for line in rows:
        assert "`python " in line or "`hybrid-nav " in line, line


def test_a_changed_result_changes_the_table(tmp_path, monkeypatch):
    mod = _module()
    for p in (ROOT / "results").glob("*.json"):
        (tmp_path / p.name).write_bytes(p.read_bytes())
    data = json.loads((tmp_path / "mac_bench.json").read_text())
    data["eval"]["peoplebot"]["mac"]["success"] = 0.5
    (tmp_path / "mac_bench.json").write_text(json.dumps(data))
    monkeypatch.setattr(mod, "RESULTS", tmp_path)
    assert "| `mac`, shipped weights | 50 %, 115.6 steps |" in mod.render()
    (tmp_path / "stray.json").write_text("{}")
    with pytest.raises(SystemExit, match="stray.json"):
        mod.render()
