"""The scenario fuzzer on 100 seeded cases: every mutated scenario ends in exit 0 with one line
or exit 2 with one ``hybrid-nav: error:`` line; no traceback, no hang
(``bench/fuzz_scenarios.py --n 1000`` is the full figure)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from tests.helpers import ROOT

sys.path.insert(0, str(ROOT / "bench"))

import fuzz_scenarios  # noqa: E402


@pytest.mark.slow
def test_hundred_mutated_scenarios_end_in_one_line(tmp_path: Path) -> None:
    doc = fuzz_scenarios.fuzz(100, seed=7, timeout_s=20.0)
    assert doc["failures"] == [], doc["failures"][:3]
    assert doc["tracebacks"] == doc["hangs"] == doc["bad_output"] == 0
    assert doc["exit_0"] + doc["exit_2"] == 100
    assert doc["exit_2"] > 50 and doc["exit_0"] > 0  # the mutations bite, and some pass
    assert set(doc["by_mutation"]) == set(fuzz_scenarios.MUTATIONS)


def test_the_fuzzer_counts_a_traceback_and_a_hang(tmp_path: Path, monkeypatch) -> None:
    """The verdicts can fail: an exception out of main is a traceback, a case past its
    timeout a hang (a FIFO opened the blocking way stands in for a loader that hangs)."""
    import hybrid_nav.scenario as scenario

    path = tmp_path / "s.yaml"
    path.write_text("name: x\n")
    assert fuzz_scenarios.verdict(fuzz_scenarios.run_case(str(path), 5.0)) == "exit_0"

    def broken(p):
        raise RuntimeError("a bug")

    monkeypatch.setattr(scenario, "read_scenario_text", broken)
    assert fuzz_scenarios.verdict(fuzz_scenarios.run_case(str(path), 5.0)) == "traceback"

    import os

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    monkeypatch.setattr(scenario, "read_scenario_text", lambda p: open(p).read())
    res = fuzz_scenarios.run_case(str(fifo), 0.5)
    assert fuzz_scenarios.verdict(res) == "hang"
