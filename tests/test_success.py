"""Success conditions (``success:``), scored on ground truth in real PyBullet episodes.

Every episode here is a few simulated seconds of a small inline tree (``can_lifted`` on the
lecture tree is covered by tests/runner/test_runner.py).
"""

from __future__ import annotations

import json
import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest

from hybrid_nav.registry import RegistryError, registry
from hybrid_nav.runner import run_scenario
from hybrid_nav.scenario import ScenarioError, load_scenario, parse_scenario
from hybrid_nav.success import success_condition

START = [0.2, 0.4, 10.0]
WAIT_STOP = {"sequence": {"children": [{"wait": {"seconds": 0.5}}, "stop_robot"]}}
WALK = {
    "failure_is_success": {
        "child": {
            "timeout": {
                "seconds": 2.0,
                "child": {
                    "sequence": {
                        "memory": False,
                        "children": ["take_omni_picture", {"wander": {"speed": 0.5}}],
                    }
                },
            }
        }
    }
}
"""Wander for 2 sim seconds (moves the robot about 0.35 m), then go on."""


def scenario(
    tree: Any, success: Any = None, start: Any = START, seconds: float = 4.0, **extra: Any
) -> dict[str, Any]:
    data = {
        "name": "succ",
        "seed": 7,
        "world": {"robot": {"start": start}},
        "tree": tree,
        "limits": {"max_sim_seconds": seconds},
        **extra,
    }
    if success is not None:
        data["success"] = success
    return data


def episode(data: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    doc = run_scenario(parse_scenario(data), progress=False, record_ticks=False, plots=False)
    return doc, doc["episodes"][0]


def test_a_tree_without_a_grasp_defaults_to_tree_and_no_grasp_failure():
    doc, ep = episode(scenario(WAIT_STOP))
    assert doc["success_rule"] == [{"name": "tree", "params": {}}]
    assert ep["success"] and ep["failure"] is None, ep
    assert ep["success_conditions"] == [{"name": "tree", "met": True}]


def test_a_tree_with_a_grasp_defaults_to_can_lifted():
    from hybrid_nav.behaviours import scenario_tree
    from hybrid_nav.success import default_choices

    for tree in ("lecture", "charging", {"sequence": {"children": ["dock", "grasp"]}}):
        sc = parse_scenario(scenario(tree))
        assert [c.name for c in default_choices(scenario_tree(sc))] == ["can_lifted"], tree
    assert [
        c.name for c in default_choices(scenario_tree(parse_scenario(scenario(WAIT_STOP))))
    ] == ["tree"]


def test_at_pose_reads_where_the_robot_really_is():
    here = {
        "at_pose": {"x": 0.2, "y": 0.4, "yaw_deg": 10.0, "tolerance_m": 0.05, "tolerance_deg": 3.0}
    }
    _, ep = episode(scenario(WAIT_STOP, here))
    assert ep["success"], ep
    _, ep = episode(scenario({"sequence": {"children": [WALK, "stop_robot"]}}, here))
    assert not ep["success"] and ep["failure"] == "AT_POSE_NOT_MET", ep
    assert ep["failure_detail"].startswith("success condition at_pose: the robot ended ")
    far = {"at_pose": {"x": 1.5, "y": -1.0}}
    _, ep = episode(scenario(WAIT_STOP, far))
    assert ep["failure"] == "AT_POSE_NOT_MET" and "1.91 m from (1.5, -1)" in ep["failure_detail"]


def test_docked_after_a_dock_and_not_after_a_stop():
    near = [0.9, 0.05, 5.0]  # the base's front 0.4 m from the table's face: not docked yet
    _, ep = episode(
        scenario(
            {"sequence": {"children": ["dock", "stop_robot"]}},
            ["docked", "tree"],
            start=near,
            seconds=12.0,
        )
    )
    assert ep["success"], ep
    assert [p["name"] for p in ep["phases"]] == ["dock"]
    _, ep = episode(scenario(WAIT_STOP, "docked", start=near))
    assert not ep["success"] and ep["failure"] == "DOCKED_NOT_MET", ep


@pytest.mark.slow
def test_home_is_where_the_snapshot_was_taken():
    walk_then_home = {"sequence": {"children": [WALK, "remember_home", "stop_robot"]}}
    home_then_walk = {"sequence": {"children": ["remember_home", WALK, "stop_robot"]}}
    near_home = {"home_reached": {"radius_m": 0.1}}
    _, ep = episode(scenario(walk_then_home, near_home))
    assert ep["success"], ep
    _, ep = episode(scenario(home_then_walk, near_home))
    assert ep["failure"] == "HOME_REACHED_NOT_MET", ep
    _, ep = episode(scenario(home_then_walk, {"home_reached": {"radius_m": 2.0}}))
    assert ep["success"], ep


def test_a_list_needs_all_and_the_failure_names_the_one_that_failed():
    doc, ep = episode(
        scenario(WAIT_STOP, ["tree", {"at_pose": {"x": 2.5, "y": 2.5}}, "home_reached"])
    )
    assert [c["name"] for c in doc["success_rule"]] == ["tree", "at_pose", "home_reached"]
    assert ep["success_conditions"] == [
        {"name": "tree", "met": True},
        {"name": "at_pose", "met": False},
        {"name": "home_reached", "met": True},
    ]
    assert not ep["success"] and ep["failure"] == "AT_POSE_NOT_MET"
    _, ep = episode(scenario(WAIT_STOP, ["tree", "home_reached"]))
    assert ep["success"]


def test_a_failed_tree_keeps_its_own_code():
    failing = {"sequence": {"children": [{"wait": {"seconds": 0.3}}, "failure"]}}
    _, ep = episode(scenario(failing, "tree"))
    assert not ep["success"] and ep["success_conditions"] == [{"name": "tree", "met": False}]
    _, ep = episode(scenario(failing, "home_reached"))  # ground truth: the robot is home
    assert ep["success"] and ep["failure"] is None


def test_a_dumped_scenario_loads_back_with_its_rule():
    sc = parse_scenario(scenario(WAIT_STOP, ["tree", {"at_pose": {"x": 1, "y": 2}}]))
    again = parse_scenario(sc.model_dump())
    assert again.success == sc.success and again.success[1].params["tolerance_m"] == 0.2


def test_results_json_names_the_rule(tmp_path: Path):
    from hybrid_nav.cli import main

    path = tmp_path / "s.yaml"
    path.write_text(json.dumps(scenario(WAIT_STOP, [{"at_pose": {"x": 0.2, "y": 0.4}}])))
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    doc = json.loads((tmp_path / "o" / "results.json").read_text())
    assert doc["success_rule"] == [
        {
            "name": "at_pose",
            "params": {
                "x": 0.2,
                "y": 0.4,
                "yaw_deg": None,
                "tolerance_m": 0.2,
                "tolerance_deg": 15.0,
            },
        }
    ]
    assert doc["success_rate"] == 1.0


@pytest.mark.parametrize(
    ("text", "where"),
    [
        (
            "success: bogus\n",
            "success (line 2): unknown success condition 'bogus'; expected one of "
            "at_pose, can_lifted, docked",
        ),
        (
            "success:\n  - tree\n  - at_pose: {x: 1, y: 2, z: 3}\n",
            "success[1].at_pose.z (line 4): unknown parameter of 'at_pose'; expected x, y, yaw_deg",
        ),
        ("success: {at_pose: {x: 1}}\n", "success.at_pose.y (line 2): required parameter"),
        ("success: {can_lifted: {height_m: -1}}\n", "success.can_lifted.height_m (line 2): "),
        (
            "success: []\n",
            "success (line 2): expected a condition name, {NAME: {params}} or a list",
        ),
        (
            "success: {docked: 3}\n",
            "success.docked (line 2): expected a mapping of 'docked' parameters",
        ),
    ],
)
def test_bad_success_is_one_line_exit_2(tmp_path: Path, capsys, text: str, where: str):
    from hybrid_nav.cli import main

    path = tmp_path / "bad.yaml"
    path.write_text("name: bad\n" + text)
    with pytest.raises(ScenarioError):
        load_scenario(path)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"hybrid-nav: error: {path}: {where}"), err


PLUGIN = '''
from pydantic import Field

import hybrid_nav.success as success


@success.success_condition("east_of")
def east_of(truth, *, x: float = Field(0.0, description="the line (m)")) -> bool:
    """The robot ends east of X = x."""
    return truth.pose()[0] > x


@success.success_condition("stood_still")
class StoodStill(success.SuccessCondition):
    """The robot never moved more than limit_m from its start."""

    class Params(success.SuccessParams):
        limit_m: float = Field(0.05, description="largest distance from the start (m)")

    def __init__(self, params=None):
        super().__init__(params)
        self.start = None
        self.moved = 0.0

    def update(self, truth):
        x, y, _ = truth.pose()
        self.start = self.start or (x, y)
        self.moved = max(self.moved, ((x - self.start[0]) ** 2 + (y - self.start[1]) ** 2) ** 0.5)

    def met(self, truth):
        return self.moved <= self.params.limit_m
'''


@pytest.fixture
def plugin(tmp_path: Path, monkeypatch):
    (tmp_path / "my_success.py").write_text(textwrap.dedent(PLUGIN))
    monkeypatch.syspath_prepend(str(tmp_path))
    import importlib

    module = importlib.import_module("my_success")
    yield module
    for name in ("east_of", "stood_still"):
        registry("success").unregister(name)
    sys.modules.pop("my_success", None)


def test_a_plugin_condition_is_found_validated_and_scored(plugin, tmp_path: Path):
    spec = registry("success").get("east_of")
    assert spec.source == "module my_success" and spec.summary == "The robot ends east of X = x."
    assert spec.params.model_fields["x"].description == "the line (m)"
    _, ep = episode(scenario(WAIT_STOP, [{"east_of": {"x": 0.0}}, "stood_still"]))
    assert ep["success"], ep
    _, ep = episode(
        scenario({"sequence": {"children": [WALK, "stop_robot"]}}, ["east_of", "stood_still"])
    )
    assert ep["success_conditions"][1] == {"name": "stood_still", "met": False}
    assert ep["failure"] == "STOOD_STILL_NOT_MET"
    with pytest.raises(ScenarioError, match=r"success.east_of.y: unknown parameter of 'east_of'"):
        parse_scenario(scenario(WAIT_STOP, {"east_of": {"y": 1}}))


def test_an_entry_point_condition_imports_when_a_scenario_names_it(tmp_path: Path, monkeypatch):
    """As an installed distribution's ``hybrid_nav.success`` entry point registers it: a spec
    whose entry point is a string, imported only when a scenario uses it."""
    from hybrid_nav.registry import Spec

    (tmp_path / "ep_success.py").write_text(
        textwrap.dedent('''
        from hybrid_nav.success import success_condition

        @success_condition("west_of")
        def west_of(truth, *, x: float = 0.0) -> bool:
            """The robot ends west of X = x."""
            return truth.pose()[0] < x
    ''')
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    reg = registry("success")
    reg.register(Spec("success", "west_of", "ep_success:west_of", source="entry point ep"))
    try:
        assert "ep_success" not in sys.modules
        _, ep = episode(scenario(WAIT_STOP, {"west_of": {"x": 1.0}}))
        assert ep["success"] and "ep_success" in sys.modules
        assert reg.get("west_of").entry_point is sys.modules["ep_success"].west_of
    finally:
        reg.unregister("west_of")
        sys.modules.pop("ep_success", None)


def test_a_name_taken_twice_and_an_untyped_parameter_are_registry_errors():
    with pytest.raises(RegistryError, match="success 'docked' is registered twice"):
        success_condition("docked")(lambda truth: True)
    with pytest.raises(RegistryError, match="parameter 'radius' has no type annotation"):

        @success_condition("untyped")
        def untyped(truth, radius=1.0):  # noqa: ANN001
            return True

    assert "untyped" not in registry("success")


def test_listing_the_conditions_imports_no_simulator():
    import subprocess

    code = (
        "import sys; from hybrid_nav.registry import registry; "
        "print(registry('success').keys()); "
        "print([m for m in ('pybullet', 'torch', 'ompl') if m in sys.modules])"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    assert out == ["['at_pose', 'can_lifted', 'docked', 'home_reached', 'tree']", "[]"]
