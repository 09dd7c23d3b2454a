"""``bench/bench_sarsa.py``: its main() on a tiny case writes the figures with provenance, and
the scripted dock episodes it scores are the shared rollout's."""

from __future__ import annotations

import importlib.util
import json

import pytest

from hybrid_nav.controllers.base import make_controller
from hybrid_nav.runner.evaluate import run_episode
from hybrid_nav.tasks import make_env
from tests.helpers import ROOT


def _bench():
    spec = importlib.util.spec_from_file_location("bench_sarsa", ROOT / "bench" / "bench_sarsa.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_main_scores_the_scripted_dock_on_held_out_seeds(tmp_path, capsys):
    bench = _bench()
    assert (
        bench.main(
            ["--only", "scripted", "--episodes-eval", "2", "--seed", "7000", "--out", str(tmp_path)]
        )
        == 0
    )
    printed = json.loads(capsys.readouterr().out)
    written = json.loads((tmp_path / "bench_sarsa.json").read_text())
    assert printed == written
    assert written["held_out_seeds"] == [7000, 7001]
    part = written["scripted"]
    assert part["episodes"] == 2 and len(part["per_episode"]) == 2
    prov = written["provenance"]
    assert prov["seeds"] == [[7000, 7001]] and prov["cpu_s"] > 0
    assert prov["command"].startswith("python ") and prov["command"].endswith(
        "bench/bench_sarsa.py --only scripted --episodes-eval 2 --seed 7000 --out " + str(tmp_path)
    )
    # the per-episode rows are what eval's controller episode gives on the same seeds
    env = make_env("dock")
    ctrl = make_controller("dock", "scripted")
    for row, seed in zip(part["per_episode"], (7000, 7001), strict=True):
        info, steps = run_episode(env, ctrl, seed)
        assert row[:3] == [bool(info["is_success"]), steps, round(float(info["distance_m"]), 4)]
    env.close()
