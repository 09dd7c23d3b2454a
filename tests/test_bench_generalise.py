"""``bench/bench_generalise.py``: its episodes go through the one executor, world records in
seed order whatever the number of workers; ``--wide`` samples the wide preset."""

from __future__ import annotations

import importlib.util

import pytest

from hybrid_nav.sim.sampling import SamplerConfig, sample_scenario
from tests.helpers import ROOT


def _bench():
    spec = importlib.util.spec_from_file_location(
        "bench_generalise", ROOT / "bench" / "bench_generalise.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _figures(worlds: list[dict]) -> list[tuple]:
    """What must not depend on the workers (the wall-clock real-time factor may)."""
    return [
        (
            w["world_seed"],
            w["successes"],
            [(e["seed"], e["success"], e["failure"], e["sim_seconds"]) for e in w["episodes"]],
        )
        for w in worlds
    ]


@pytest.mark.slow
def test_run_worlds_records_every_episode_in_seed_order():
    bench = _bench()
    cfg = SamplerConfig(max_sim_seconds=0.5)  # a tick or five each: the plumbing, not the tree
    seen = []
    worlds = bench.run_worlds(
        [31, 30],
        2,
        bench.parse_controllers(""),
        cfg,
        workers=1,
        on_world=lambda w: seen.append(w["world_seed"]),
    )
    assert [w["world_seed"] for w in worlds] == [31, 30] and sorted(seen) == [30, 31]
    for w in worlds:
        data = sample_scenario(w["world_seed"], cfg)
        assert w["arena"] == data["world"]["arena"]["size"] and len(w["episodes"]) == 2
        assert all(e["failure"] == "SIM_TIMEOUT" and e["sim_seconds"] <= 1.0 for e in w["episodes"])
    out = bench.summarise(worlds, bench.parse_controllers(""), 1.0)
    assert out["episodes"] == 4 and out["failures"] == {"SIM_TIMEOUT": 4}


@pytest.mark.slow
def test_results_do_not_depend_on_the_workers():
    bench = _bench()
    cfg = SamplerConfig.wide(max_sim_seconds=3.0)
    one = bench.run_worlds([5, 6, 7], 1, bench.parse_controllers(""), cfg, workers=1)
    two = bench.run_worlds([5, 6, 7], 1, bench.parse_controllers(""), cfg, workers=2)
    assert _figures(one) == _figures(two)
    assert all("noise" in w for w in one)  # the wide preset's worlds
