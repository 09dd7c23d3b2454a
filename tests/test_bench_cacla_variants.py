"""``bench/bench_cacla.py variants``: the subcommand as a user runs it, on one tiny variant, and
the n-joint task it builds for Tables 5.1/5.2."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from tests.helpers import ROOT

BENCH = ROOT / "bench" / "bench_cacla.py"


def _run(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, str(BENCH), *args], capture_output=True, text=True, env=env, timeout=120
    )


@pytest.mark.slow
def test_variants_prints_thesis_and_ours_rows():
    out = _run("variants", "--only", "online_ou_2j", "--points", "2", "--set", "pretrain_trials=3")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    (row,) = res["rows"]
    assert row["variant"] == "online_ou_2j" and row["joints"] == 2
    assert row["thesis"] == {
        "table": "5.2",
        "success_pct": 80,
        "mean_dist_cm": 3.67,
        "std_dist_cm": 1.60,
        "trials": 5000,
        "runs": 10,
    }
    ours = row["ours"]
    assert ours["fk_trials"] == 3 and ours["physics_trials"] == 0 and ours["runs"] == 1
    assert 0.0 <= ours["success_4cm_pct"] <= 100.0 and ours["mean_dist_cm"] > 0.0
    assert "exploration=ou" in row["sets"] and row["sets"][-1] == "pretrain_trials=3"


@pytest.mark.slow
def test_variants_rejects_a_bad_option():
    out = _run("variants", "--runs", "x")
    assert out.returncode == 2 and "invalid int value" in out.stderr


def test_joints_env_moves_only_the_active_joints_to_a_reachable_goal():
    import importlib.util

    spec = importlib.util.spec_from_file_location("bench_cacla", BENCH)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    env = bench.joints_env(2)
    env.use_physics(False)
    obs, info = env.reset(seed=0)
    q0 = env.q.copy()
    env.step(np.ones(6))
    moved = np.abs(env.q[:6] - q0[:6]) > 1e-9
    assert moved.tolist() == [True, True, False, False, False, False]
    assert 0.05 < info["distance"] < 0.5  # the goal is off the start, within the 2 joints' reach
    env.close()
