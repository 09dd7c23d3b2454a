"""``substitutions:``: forced statuses and replaced nodes, in real episodes, and their checks.

The robot starts in sight of the table (the short scenario of test_runner), so each episode
takes a few seconds.
"""

from __future__ import annotations

from pathlib import Path

import py_trees
import pytest

from hybrid_nav.runner.episode import run_episode
from hybrid_nav.scenario import load_scenario
from tests.helpers import write_scenario

SCENARIO = """\
name: subst
seed: 7
world:
  arena: {{size: [6.0, 6.0]}}
  robot: {{start: [0.2, 0.4, 10.0]}}
  table: {{position: [2.0, 0.0], yaw_deg: 0}}
  landmark: {{colour: red}}
tree: {tree}
controllers: {{approach: scripted, dock: scripted, grasp: ik}}
limits: {{max_sim_seconds: {limit}}}
substitutions:
{rules}
"""


def write(
    tmp_path: Path, rules: str, tree: str = "lecture", limit: float = 60, name: str = "subst"
) -> Path:
    text = SCENARIO.format(tree=tree, limit=limit, rules=rules or "  []")
    return write_scenario(tmp_path, text, f"{name}.yaml")


def phases(res) -> list[tuple[str, str]]:
    return [(p["name"], p["status"]) for p in res.phases]


@pytest.mark.slow
def test_forcing_the_dock_to_success_goes_on_to_the_grasp(tmp_path: Path):
    """A dock that must finish in 0.5 s fails the episode (DOCK_FAILED); forced to SUCCESS
    (and the sensor check with it: the robot is not docked), the tree goes on to the grasp."""
    tree = "{lecture: {dock_attempts: 1, dock: {timeout_s: 0.5}}}"
    plain = run_episode(
        load_scenario(write(tmp_path, "", tree, name="plain")), seed=3, record_ticks=False
    )
    assert plain.failure == "DOCK_FAILED"
    assert "grasp" not in {n for n, _ in phases(plain)}
    rules = "  - {node: dock, status: SUCCESS}\n  - {node: sensor check, status: SUCCESS}"
    forced = run_episode(load_scenario(write(tmp_path, rules, tree)), seed=3)
    names = [n for n, _ in phases(forced)]
    assert "dock" not in names and "check" not in names  # never ran: forced at once
    assert "grasp" in names
    assert forced.failure != "DOCK_FAILED"
    structure = {n["name"]: n for n in forced.tree}
    assert structure["dock (forced SUCCESS)"]["type"] == "Forced"
    dock_id = structure["dock (forced SUCCESS)"]["id"]
    changes = [c for tk in forced.ticks for c in tk.get("nodes", []) if c["id"] == dock_id]
    assert changes[0]["status"] == "SUCCESS" and "substitutions[0]" in changes[0]["msg"]


@pytest.mark.slow
def test_forcing_a_condition_to_failure_changes_the_path(tmp_path: Path):
    """``landmark in sight?`` forced to FAILURE for 3 s: the robot wanders instead of
    approaching, then approaches when the window closes."""
    plain = run_episode(
        load_scenario(write(tmp_path, "", limit=5, name="plain")), seed=3, record_ticks=False
    )
    rules = "  - {node: 'landmark in sight?', status: FAILURE, duration_s: 3}"
    forced = run_episode(load_scenario(write(tmp_path, rules, limit=5)), seed=3, record_ticks=False)
    assert phases(plain)[0][0] == "approach" and "wander" not in {n for n, _ in phases(plain)}
    assert phases(forced)[0][0] == "wander"
    assert phases(forced)[0][1] == "INTERRUPTED" and phases(forced)[1][0] == "approach"
    assert forced.phases[1]["start_s"] == pytest.approx(3.0, abs=0.11)
    assert [p[1:3] for p in forced.path] != [p[1:3] for p in plain.path]


@pytest.mark.slow
def test_replacing_a_node_by_a_behaviour(tmp_path: Path):
    """The dock replaced by the library's dock with a 0.5 s timeout: the episode fails there,
    every attempt."""
    rules = "  - {node: dock, behaviour: {dock: {timeout_s: 0.5}}}"
    res = run_episode(
        load_scenario(write(tmp_path, rules, "{lecture: {dock_attempts: 2}}")),
        seed=3,
        record_ticks=False,
    )
    assert res.failure == "DOCK_FAILED", res.failure_detail
    docks = [p for p in res.phases if p["name"] == "dock"]
    assert len(docks) == 2 and all(p["status"] == "FAILURE" for p in docks)
    assert all(p["end_s"] - p["start_s"] < 0.75 for p in docks)


def test_forced_window_after_some_running_time():
    """``after_s``: the child runs until it has run that long, then the forced status holds
    for ``duration_s``, then the child runs again."""
    from hybrid_nav.behaviours.substitutions import Forced

    class Clock:
        time = 0.0

    clock = Clock()
    py_trees.blackboard.Blackboard.clear()
    py_trees.blackboard.Blackboard.set("/episode", clock)
    child = py_trees.behaviours.Running("child")
    forced = Forced("f", child, py_trees.common.Status.SUCCESS, after_s=0.3, duration_s=0.2)
    tree = py_trees.trees.BehaviourTree(forced)
    seen = []
    for _ in range(8):
        tree.tick()
        seen.append((round(clock.time, 1), forced.status.name, child.status.name))
        clock.time += 0.1
    py_trees.blackboard.Blackboard.clear()
    assert [s[1] for s in seen] == ["RUNNING"] * 3 + ["SUCCESS"] * 2 + ["RUNNING"] * 3
    assert seen[3][2] == "INVALID"  # the running child was stopped when the window opened


@pytest.mark.parametrize(
    ("rule", "where", "message"),
    [
        ("{node: dok, status: SUCCESS}", "substitutions[0].node (line 12)", "no node named"),
        ("{node: 'zz*', status: SUCCESS}", "substitutions[0].node (line 12)", "matching 'zz*'"),
        ("{node: dock, status: DONE}", "substitutions[0].status", "expected one of SUCCESS"),
        ("{node: dock, behaviour: docker}", "substitutions[0].behaviour", "unknown behaviour"),
        (
            "{node: dock, behaviour: {dock: {speed: 2}}}",
            "substitutions[0].behaviour.dock.speed",
            "unknown parameter",
        ),
        ("{node: dock}", "substitutions[0] (line 12)", "expected one of 'status' or 'behaviour'"),
        (
            "{node: dock, status: FAILURE, failure: OOPS}",
            "substitutions[0].failure",
            "unknown failure code",
        ),
        (
            "{node: dock, behaviour: wander, after_s: 1}",
            "substitutions[0].after_s",
            "only a forced 'status'",
        ),
    ],
)
def test_validate_names_the_rule(tmp_path: Path, capsys, rule: str, where: str, message: str):
    from hybrid_nav.cli import main

    path = write(tmp_path, f"  - {rule}")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"hybrid-nav: error: {path}: {where}"), err
    assert message in err, err


def test_validate_accepts_globs(tmp_path: Path, capsys):
    from hybrid_nav.cli import main

    path = write(
        tmp_path,
        "  - {node: '*check*', status: SUCCESS}\n"
        "  - {node: wander, behaviour: {wander: {speed: 0.3}}}",
    )
    assert main(["validate", str(path)]) == 0
    assert "ok" in capsys.readouterr().out
