"""``bench/bench_grasp.py``: main() on one seeded episode lifts the can, and writes what it
prints, with provenance."""

from __future__ import annotations

import importlib.util
import json

import pytest

from tests.helpers import ROOT


@pytest.mark.slow
def test_main_lifts_the_can_on_one_seed(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("bench_grasp", ROOT / "bench" / "bench_grasp.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    path = tmp_path / "grasp.json"
    assert (
        bench.main(
            [
                "--episodes",
                "1",
                "--seed",
                "9500",
                "--start",
                "look",
                "--per-episode",
                "--json",
                str(path),
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert printed == path.read_text()
    doc = json.loads(printed)
    (ep,) = doc["per_episode"]
    assert doc["success_rate"] == 1.0 and ep["success"] and ep["failure"] is None
    assert ep["max_lift"] > 0.05 and ep["steps"] == round(ep["sim_seconds"] * 20)
    assert doc["provenance"]["seeds"] == [[9500, 9500]]
    assert doc["provenance"]["command"].endswith(f"--json {path}")
