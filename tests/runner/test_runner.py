"""The runner end to end: seeded episodes in PyBullet with the scripted / ik controllers.

Short scenarios (the robot starts in sight of the landmark) keep this file well under 90 s.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hybrid_nav.runner import run_scenario
from hybrid_nav.runner.episode import episode_seeds, run_episode
from hybrid_nav.runner.recording import WALL_FIELDS, strip_wall_fields
from hybrid_nav.scenario import load_scenario
from tests.helpers import ROOT, write_scenario

SCENARIO = """
name: {name}
seed: 7
world:
  arena: {{size: [6.0, 6.0]}}
  robot: {{start: [0.2, 0.4, 10.0]}}
  table: {{position: [2.0, 0.0], yaw_deg: 0}}
  landmark: {{colour: red}}
  obstacles:
    - {{position: [-1.0, 1.5], size: [0.4, 0.4, 0.5]}}
tree: {tree}
controllers: {{approach: scripted, dock: scripted, grasp: ik}}
episodes: 1
limits: {{max_sim_seconds: 90}}
"""


def write(tmp_path: Path, name: str = "short", tree: str = "lecture") -> Path:
    return write_scenario(tmp_path, SCENARIO.format(name=name, tree=tree), f"{name}.yaml")


def test_episode_seeds_are_derived_and_stable():
    assert episode_seeds(0, 3) == episode_seeds(0, 3)
    assert episode_seeds(0, 3)[:2] == episode_seeds(0, 2)
    assert episode_seeds(0, 2) != episode_seeds(1, 2)


@pytest.mark.slow
def test_run_command_writes_outputs_and_episode_succeeds(tmp_path: Path, capsys):
    from hybrid_nav.cli import main

    out = tmp_path / "out"
    assert main(["run", str(write(tmp_path)), "--out", str(out), "--quiet"]) == 0
    doc = json.loads((out / "results.json").read_text())
    assert set(doc) == {
        "scenario",
        "complete",
        "episodes_requested",
        "episodes_done",
        "success_rule",
        "success_rate",
        "episodes",
    }
    assert doc["complete"] and doc["episodes_requested"] == doc["episodes_done"] == 1
    assert doc["success_rule"] == [
        {"name": "can_lifted", "params": {"height_m": 0.05, "hold_s": 1.0}}
    ]
    ep = doc["episodes"][0]
    assert set(ep) == {
        "index",
        "seed",
        "success",
        "phases",
        "sim_seconds",
        "wall_seconds",
        "real_time_factor",
        "failure",
        "failure_detail",
        "faults",
        "recovered",
        "checks",
        "grasps",
        "afar",
        "success_conditions",
    }
    assert ep["index"] == 0 and ep["success_conditions"] == [{"name": "can_lifted", "met": True}]
    assert ep["faults"] == [] and ep["recovered"] is None and ep["afar"] == []
    assert [c["station"] for c in ep["checks"]] == ["table"] and ep["checks"][0]["accepted"]
    assert [g["station"] for g in ep["grasps"]] == ["table"]
    assert ep["success"] is True and ep["failure"] is None, ep
    assert ep["failure_detail"] is None
    assert doc["success_rate"] == 1.0
    names = [p["name"] for p in ep["phases"]]
    assert names[-4:] == ["dock", "check", "grasp", "verify"]
    assert all(set(p) == {"name", "start_s", "end_s", "status"} for p in ep["phases"])
    assert ep["phases"][-1]["status"] == "SUCCESS"
    records = [json.loads(line) for line in (out / "ticks.jsonl").read_text().splitlines()]
    tree, ticks = records[0], records[1:]
    assert tree["episode"] == 0 and tree["tree"][0]["name"] == "lecture"
    assert len(ticks) == round(ep["sim_seconds"] * 10)
    assert {"t", "status", "running", "phase", "landmark"} <= set(ticks[0])
    assert ticks[0]["running"].startswith("lecture/")
    assert ticks[-1]["status"] == "SUCCESS"
    for name in ("tree.dot", "timeline_0.png", "path_0.png"):
        assert (out / name).stat().st_size > 0
    import shutil

    if shutil.which("dot"):
        assert (out / "tree.svg").stat().st_size > 0 and (out / "tree.png").stat().st_size > 0


@pytest.mark.slow
def test_same_seed_same_results(tmp_path: Path):
    scenario = load_scenario(write(tmp_path, "det"))
    a = run_scenario(scenario, progress=False, record_ticks=False)
    b = run_scenario(scenario, progress=False, record_ticks=False)
    assert strip_wall_fields(a) == strip_wall_fields(b)
    assert all(k in a["episodes"][0] for k in WALL_FIELDS)


@pytest.mark.slow
def test_false_positive_is_caught_by_the_sensor_check(monkeypatch):
    """scenarios/false_positive.yaml as shipped (a look-alike decoy), with the from-afar test
    off so that it docks there: an episode that docks at the decoy first is caught by Phase
    IV, backs off, and succeeds at the table."""
    from hybrid_nav.runner.sim_episode import SimEpisode

    monkeypatch.setattr(SimEpisode, "_look_alike_afar", lambda self, obs, ranges: False)
    scenario = load_scenario(ROOT / "scenarios" / "false_positive.yaml")
    assert scenario.world.decoys and scenario.world.decoys[0].landmark
    index = 0
    res = run_episode(
        scenario, seed=episode_seeds(scenario.seed, scenario.episodes)[index], index=index
    )
    phases = [(p["name"], p["status"]) for p in res.phases]
    first_check = phases.index(("check", "FAILURE"))
    assert ("dock", "SUCCESS") in phases[:first_check]
    assert ("dock", "SUCCESS") in phases[first_check + 1 :]
    assert ("check", "SUCCESS") in phases[first_check + 1 :]
    assert "SENSOR_CHECK_FAILED" in {t["failure"] for t in res.ticks}
    assert [c["station"] for c in res.checks] == ["decoys[0]", "table"]
    assert res.success and res.failure is None, phases


def test_sim_timeout_is_a_result_not_an_error(tmp_path: Path):
    path = tmp_path / "tiny.yaml"
    path.write_text(
        SCENARIO.format(name="tiny", tree="lecture").replace(
            "max_sim_seconds: 90", "max_sim_seconds: 1.0"
        )
    )
    res = run_episode(load_scenario(path), seed=1, record_ticks=False)
    assert not res.success and res.failure == "SIM_TIMEOUT"
    assert res.sim_seconds == pytest.approx(1.0)
    assert res.phases and res.phases[-1]["status"] == "INTERRUPTED"


@pytest.mark.slow
def test_failure_detail_reaches_results_and_summary(tmp_path: Path, capsys):
    """A dock that must finish in 0.5 s fails: results.json says why, the run prints it, and the
    episode's top-view path figure is written."""
    from hybrid_nav.cli import main

    path = tmp_path / "quick.yaml"
    path.write_text(
        SCENARIO.format(name="quick", tree="{lecture: {dock_attempts: 1, dock: {timeout_s: 0.5}}}")
    )
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    ep = json.loads((out / "results.json").read_text())["episodes"][0]
    assert ep["failure"] == "DOCK_FAILED"
    assert ep["failure_detail"] == "not docked after 0 s" or "not docked" in ep["failure_detail"]
    printed = capsys.readouterr().out
    assert "DOCK_FAILED: 1" in printed and ep["failure_detail"] in printed
    from PIL import Image

    img = Image.open(out / "path_0.png")
    assert img.size[0] >= 400 and img.size[1] >= 400


def test_path_figure_marks_faults():
    from hybrid_nav.runner.plots import top_path_png

    episode = {
        "seed": 1,
        "success": False,
        "failure": "DOCK_FAILED",
        "failure_detail": "x",
        "faults": [{"kind": "push", "t_s": 1.0}],
    }
    path = [(0.1 * k, 0.1 * k, 0.0, "approach" if k < 10 else "dock") for k in range(20)]
    with_fault = top_path_png(episode, path, None, (6.0, 6.0))
    without = top_path_png({**episode, "faults": []}, path, None, (6.0, 6.0))
    assert with_fault[:8] == b"\x89PNG\r\n\x1a\n" and with_fault != without


def test_bad_scenario_exit_2(tmp_path: Path, capsys):
    from hybrid_nav.cli import main

    path = tmp_path / "bad.yaml"
    path.write_text("tree:\n  lecture: {dock: {timeout: 3}}\n")
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "tree.lecture.dock.timeout (line 2)" in err
    assert not (tmp_path / "o").exists()
