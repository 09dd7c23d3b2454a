"""Faults made by the world (scenario ``faults:``) and look-alike decoys: validation, each fault
really happening in the world, and results.json listing them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from hybrid_nav.behaviours import approach, dock, grasp, leaves, perception, wander
from hybrid_nav.behaviours.base import LibraryBehaviour
from hybrid_nav.cli import main
from hybrid_nav.runner.episode import episode_seeds, run_episode
from hybrid_nav.scenario import PHASES, ScenarioError, load_scenario, parse_scenario
from hybrid_nav.sensing.sensors import NavSensors
from hybrid_nav.sim.faults import FaultInjector
from hybrid_nav.sim.world import World
from tests.helpers import ROOT


@dataclass
class Seg:
    name: str
    start_s: float
    end_s: float | None = None


# ------------------------------------------------------------------------------ validation
BAD = {
    "unknown kind": (
        "faults:\n  - {kind: teleport, phase: approach}\n",
        "faults[0].kind",
        "expected one of kidnap, push, occlude or camera_dropout",
    ),
    "unknown phase": (
        "faults:\n  - {kind: kidnap, phase: flying}\n",
        "faults[0].phase",
        "expected one of wander, approach",
    ),
    "negative duration": (
        "faults:\n  - {kind: occlude, phase: approach, duration_s: -1}\n",
        "faults[0].duration_s",
        "greater than or equal to 0",
    ),
    "negative after": (
        "faults:\n  - {kind: kidnap, phase: approach, after_s: -2}\n",
        "faults[0].after_s",
        "greater than or equal to 0",
    ),
    "zero force": (
        "faults:\n  - {kind: push, phase: dock, force_n: 0}\n",
        "faults[0].force_n",
        "greater than 0",
    ),
    "foreign param": (
        "faults:\n  - {kind: kidnap, phase: approach, force_n: 10}\n",
        "faults[0].force_n",
        "not a parameter of a kidnap fault",
    ),
    "unknown fault key": (
        "faults:\n  - {kind: kidnap, phase: approach, when: 3}\n",
        "faults[0].when",
        "unknown key",
    ),
    "decoy landmark": (
        "world:\n  decoys:\n    - {position: [-1.5, 1.5], landmark: 1}\n",
        "world.decoys[0].landmark",
        "expected true or false",
    ),
    "distractor shape": (
        "world:\n  distractors:\n    - {position: [-1.5, 1.5], colour: red, shape: cone}\n",
        "world.distractors[0].shape",
        "expected one of box, cylinder or sphere",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_fault_decoy_shape_keys_are_one_line_exit_2(case, tmp_path, capsys):
    text, key, expected = BAD[case]
    path = tmp_path / "bad.yaml"
    path.write_text("name: bad\n" + text, encoding="utf-8")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0]
    line = 3 if case not in ("decoy landmark", "distractor shape") else 4
    assert f"{path}: {key} (line {line}): " in err[0] and expected in err[0], err[0]


def test_fault_defaults_and_params():
    s = parse_scenario(
        {
            "faults": [
                {"kind": "push", "phase": "dock", "after_s": 1},
                {"kind": "camera_dropout", "phase": "approach"},
            ]
        }
    )
    assert s.faults[0].params() == {
        "after_s": 1.0,
        "duration_s": 0.2,
        "force_n": 150.0,
        "direction_deg": 90.0,
    }
    assert s.faults[1].duration_s == 3.0


def test_fault_phases_are_the_behaviours_phase_names():
    phases = {
        cls.phase
        for module in (perception, wander, approach, dock, grasp, leaves)
        for cls in vars(module).values()
        if isinstance(cls, type) and issubclass(cls, LibraryBehaviour) and cls.phase
    }
    assert phases == set(PHASES)


# ------------------------------------------------------------------------------ in the world
def world_with(faults: list[dict], **world) -> tuple[World, FaultInjector]:
    s = parse_scenario({"world": world, "faults": faults})
    w = World(s.world)
    return w, FaultInjector(w, list(s.faults), np.random.default_rng(3))


def test_fault_fires_once_by_phase_and_time():
    w, inj = world_with([{"kind": "kidnap", "phase": "approach", "after_s": 1.0}])
    with w:
        w.robot.reset_pose(-1.5, -1.0, 0.0)
        inj.update([Seg("wander", 0.0)])  # another phase: nothing
        w.step(240)  # 2 s
        inj.update([Seg("wander", 0.0, 2.0), Seg("approach", 2.0)])
        assert inj.log == []  # approach has run 0 s
        w.step(121)
        inj.update([Seg("wander", 0.0, 2.0), Seg("approach", 2.0)])
        assert [f["kind"] for f in inj.log] == ["kidnap"]
        assert inj.log[0]["t_s"] == pytest.approx(3.0, abs=0.01)
        moved_to = w.robot.pose()
        w.step(120)
        inj.update([Seg("approach", 2.0)])
        assert len(inj.log) == 1 and w.robot.pose() == pytest.approx(moved_to, abs=1e-3)


def test_kidnap_teleports_to_a_free_pose():
    w, inj = world_with(
        [{"kind": "kidnap", "phase": "approach"}], obstacles=[{"position": [0.5, 1.0]}]
    )
    with w:
        w.robot.reset_pose(-1.5, -1.0, 0.0)
        inj.update([Seg("approach", 0.0)])
        x, y, yaw = w.robot.pose()
        assert math.dist((x, y), (-1.5, -1.0)) > 0.1
        assert inj.log[0]["to"][:2] == pytest.approx([x, y], abs=1e-2)
        assert not w.robot_in_collision(0.1)


def test_push_moves_the_robot_sideways():
    # the planar base's 600 N velocity motors hold against 150 N; a force beyond them slides it
    w, inj = world_with(
        [{"kind": "push", "phase": "dock", "force_n": 1500, "duration_s": 0.2, "direction_deg": 90}]
    )
    with w:
        w.robot.reset_pose(-1.0, -1.0, 0.0)
        w.step(5)
        inj.update([Seg("dock", 0.0)])
        w.step(60)
        x, y, _ = w.robot.pose()
        assert y - (-1.0) > 0.2 and abs(x + 1.0) < 0.05  # to its left (+y), not forward
        assert inj.log[0]["force_xy_n"] == pytest.approx([0.0, 1500.0], abs=1.0)


def landmark_seen(w: World, sensors: NavSensors) -> bool:
    return sensors.detector.detect(sensors.omni.render().rgb).in_sight


def test_occluder_blocks_the_landmark_then_goes():
    w, inj = world_with([{"kind": "occlude", "phase": "approach", "duration_s": 1.0}])
    with w:
        sensors = NavSensors(w)
        w.robot.reset_pose(0.0, 0.0, 0.0)  # 2 m in front of the table, facing it
        assert landmark_seen(w, sensors)
        inj.update([Seg("approach", 0.0)])
        seg = sensors.omni.render(segmentation=True).segmentation
        assert (seg == w.bodies.panel).any() and not (seg == w.bodies.landmark).any()
        assert not landmark_seen(w, sensors)
        w.step(121)
        inj.update([Seg("approach", 0.0)])
        assert landmark_seen(w, sensors)


def test_camera_dropout_blanks_both_cameras_for_its_duration():
    w, inj = world_with([{"kind": "camera_dropout", "phase": "approach", "duration_s": 0.5}])
    with w:
        sensors = NavSensors(w)
        w.robot.reset_pose(0.0, 0.0, 0.0)
        assert sensors.omni.render().rgb.any() and landmark_seen(w, sensors)
        inj.update([Seg("approach", 0.0)])
        assert not sensors.omni.render().rgb.any() and not sensors.forward.render().rgb.any()
        assert not landmark_seen(w, sensors)
        w.step(61)
        inj.update([Seg("approach", 0.0)])
        assert sensors.omni.render().rgb.any() and landmark_seen(w, sensors)


def test_results_list_faults_and_recovery(tmp_path, capsys):
    path = tmp_path / "fault.yaml"
    text = (ROOT / "scenarios" / "lecture.yaml").read_text(encoding="utf-8")
    text = text.replace("episodes: 10", "episodes: 1").replace(
        "max_sim_seconds: 180", "max_sim_seconds: 4"
    )
    text = text.replace("{start: random}", "{start: [-1.0, -0.5, 0.0]}")  # the table ahead
    text += "faults:\n  - {kind: camera_dropout, phase: approach, after_s: 0.5, duration_s: 1}\n"
    path.write_text(text, encoding="utf-8")
    res = run_episode(load_scenario(path), seed=5, record_ticks=False)
    (fault,) = res.faults
    assert fault["kind"] == "camera_dropout" and fault["phase"] == "approach"
    assert fault["t_s"] == pytest.approx(0.5, abs=0.11) and fault["params"]["duration_s"] == 1.0
    doc = res.as_dict()
    assert doc["faults"] == res.faults and doc["recovered"] is False  # 4 s: not done yet


# ------------------------------------------------------------------------------ decoys
def test_look_alike_decoy_builds_a_plate_in_the_landmark_colour():
    s = parse_scenario(
        {"world": {"decoys": [{"position": [-2.0, -1.2], "yaw_deg": 180, "landmark": True}]}}
    )
    with World(s.world) as w:
        assert len(w.bodies.decoy_landmarks) == 1 and len(w.bodies.decoy_hoods) == 4
        sensors = NavSensors(w)
        w.robot.reset_pose(-0.5, -1.2, math.pi)  # facing the decoy's plate
        obs = sensors.detector.detect(sensors.omni.render().rgb)
        assert obs.in_sight and abs(obs.bearing_deg) < 5  # it does look like the landmark


@pytest.mark.slow
def test_phase_iv_catches_a_docking_at_a_look_alike_decoy(monkeypatch):
    """scenarios/false_positive.yaml, an episode whose robot sees the decoy's plate first, with
    the from-afar test off (so that it docks there): the dock at the decoy is rejected (plate
    too low), the robot goes on to the real table, and the grasp happens only there."""
    from hybrid_nav.runner.sim_episode import SimEpisode

    monkeypatch.setattr(SimEpisode, "_look_alike_afar", lambda self, obs, ranges: False)
    scenario = load_scenario(ROOT / "scenarios" / "false_positive.yaml")
    index = 4
    res = run_episode(
        scenario, seed=episode_seeds(scenario.seed, 5)[index], index=index, record_ticks=False
    )
    assert res.checks[0]["station"] == "decoys[0]" and res.checks[0]["accepted"] is False
    assert res.checks[-1] == {**res.checks[-1], "station": "table", "accepted": True}
    assert res.grasps and all(g["station"] == "table" for g in res.grasps)
    assert res.success, res.phases


@pytest.mark.slow
def test_the_look_alike_is_told_apart_from_afar_and_never_docked_at():
    """The same episode as it runs: approaching the decoy, the robot's omni camera and range
    rays put its plate low before any docking; the station is remembered, the robot goes on
    to the table and docks only there."""
    scenario = load_scenario(ROOT / "scenarios" / "false_positive.yaml")
    index = 4
    res = run_episode(
        scenario, seed=episode_seeds(scenario.seed, 5)[index], index=index, record_ticks=False
    )
    assert [a["station"] for a in res.afar] == ["decoys[0]"]
    assert res.checks and all(c["station"] == "table" for c in res.checks)
    assert res.success, res.phases


def test_scenario_error_is_a_scenario_error():
    with pytest.raises(ScenarioError):
        parse_scenario({"faults": "kidnap"})


def test_bench_faults_runs_on_the_sampler_worlds():
    """``bench/bench_faults.py --worlds N --seed S`` uses sampler seeds S..S+N-1, the worlds
    ``bench_generalise.py --seed S`` runs; for ``decoy`` their decoys carry look-alike plates."""
    import importlib.util

    from hybrid_nav.sim.sampling import sample_scenario

    path = ROOT / "bench" / "bench_faults.py"
    spec = importlib.util.spec_from_file_location("bench_faults", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    worlds = bench.make_worlds(2, 1000, "kidnap")
    assert worlds == [sample_scenario(1000)["world"], sample_scenario(1001)["world"]]
    decoys = [d for w in bench.make_worlds(4, 1000, "decoy") for d in w.get("decoys", [])]
    assert decoys and all(d.get("landmark") for d in decoys)
    scenario = bench.scenario_for(worlds[0], "kidnap", 1000, 150.0, 240.0)
    assert [f.kind for f in scenario.faults] == ["kidnap"]
