"""The behaviour library and trees without physics: a fake episode context on the blackboard.

Each branch of the lecture's pseudo-code is driven by scripted percepts; the sim clock is the
fake's own counter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import py_trees
import pytest
import yaml
from py_trees.common import Status

from hybrid_nav.behaviours import (
    EpisodeContext,
    SimTimeout,
    build_tree,
    describe,
    make,
    reset_blackboard,
    scenario_tree,
)
from hybrid_nav.behaviours.dock import Dock
from hybrid_nav.behaviours.geometry import front_contact
from hybrid_nav.behaviours.yaml_tree import DECORATORS
from hybrid_nav.perception import LandmarkObservation
from hybrid_nav.scenario import ScenarioError, parse_scenario
from hybrid_nav.sim.robot import RangeReading
from hybrid_nav.sim.sensors import BumperContact
from tests.helpers import ROOT

BEARINGS = np.arange(-90.0, 91.0, 10.0)


def landmark(bearing: float | None = None, range_m: float = 3.0) -> LandmarkObservation:
    obs = LandmarkObservation.not_seen()
    if bearing is not None:
        obs.in_sight, obs.bearing_deg, obs.range_m, obs.pixels = True, bearing, range_m, 20
        obs.height_deg = math.degrees(2 * math.atan(0.2 / range_m))  # a 0.4 m plate
    return obs


HALF_LENGTH = 0.3
"""Half the fake robot's base length (m): where its front bumper is."""
PRESSED = [BumperContact((HALF_LENGTH, 0.0), (-1.0, 0.0), 20.0)]
"""A script's ``bumper``: the base's front pressed straight back, as the real bumper reports
it (a point and a direction in the robot frame, never which body pressed)."""


@dataclass
class Percept:
    landmark: LandmarkObservation
    ranges: RangeReading
    bumper: list[BumperContact]
    time: float
    forward: LandmarkObservation | None = None


class FakeController:
    def __init__(self, action=(0.5, 0.0)) -> None:
        self.action = np.asarray(action)
        self.resets = 0
        self.acts = 0
        self.done = False
        self.failure = None

    def reset(self, context) -> None:
        self.resets += 1

    def act(self, obs):
        self.acts += 1
        return self.action


@dataclass
class FakeEpisode(EpisodeContext):
    """Scripted senses: ``script(t) -> dict`` gives landmark / ranges / bumper / dock gap."""

    script: object = None
    t: float = 0.0
    drives: list = field(default_factory=list)
    controllers: dict = field(default_factory=dict)
    lift: float = 0.0
    held: bool = False

    @property
    def time(self) -> float:
        return self.t

    def now(self) -> dict:
        return self.script(self.t) if self.script else {}

    def sense(self, omni: bool = True, forward: bool = False):
        s = self.now()
        d = np.full(len(BEARINGS), 2.0)
        for b, dist in s.get("rays", {}).items():
            d[list(BEARINGS).index(b)] = dist
        fwd = s.get("forward", landmark(0.0, 1.0)) if forward else None
        return Percept(
            s.get("landmark", landmark()),
            RangeReading(BEARINGS, d, 2.0),
            s.get("bumper", []),
            self.t,
            fwd,
        )

    def advance(self, seconds: float) -> None:
        self.t += seconds

    def drive(self, v: float, omega: float) -> None:
        self.drives.append((round(self.t, 3), float(v), float(omega)))

    def controller(self, phase: str):
        return self.controllers.setdefault(phase, FakeController())

    def control_context(self, controller=None):
        return None

    def approach_obs(self, percept):
        return np.zeros(26)

    def dock_obs(self, percept):
        s = self.now()
        return np.array(
            [
                s.get("gap", 0.5),
                math.radians(s.get("normal_deg", 0.0)),
                0,
                1,
                0,
                1.0 if percept.bumper else 0.0,
            ]
        )

    def face(self, percept):
        s = self.now()
        return s.get("gap", 0.5), math.radians(s.get("normal_deg", 0.0)), s.get("face", True)

    def bumper_on_table(self, percept) -> bool:
        return front_contact(percept.bumper, HALF_LENGTH)  # as SimEpisode: where, not what

    def odometry(self):
        return (0.0, 0.0, 0.0)

    def staging_goal(self, percept, standoff):
        return (0.0, 0.0, 0.0)  # already at the staging pose

    def grasp_obs(self):
        return np.zeros(19)

    def apply_grasp(self, action) -> None:
        pass

    def can_lift_height(self) -> float:
        return self.lift

    def can_held(self) -> bool:
        return self.held

    def gripper(self):
        from hybrid_nav.sim.sensors import GripperReading

        # held: fingers stalled on the 6 cm can and loaded; otherwise closed on nothing
        return GripperReading(0.058, (20.0, 20.0)) if self.held else GripperReading(0.0, (0.3, 0.3))


def ticker(root, ctx: FakeEpisode, n: int, period: float = 0.1):
    """Tick ``n`` times, advancing the fake clock; returns [(t, status, running leaf name)]."""
    trace = []
    for _ in range(n):
        root.tick_once()
        tip = root.tip()
        trace.append((round(ctx.t, 3), root.status, tip.name if tip else None))
        ctx.t = round(ctx.t + period, 6)
        if root.status in (Status.SUCCESS, Status.FAILURE):
            break
    return trace


@pytest.fixture
def ctx():
    c = FakeEpisode()
    reset_blackboard(c)
    yield c
    reset_blackboard(None)


def lecture(**params):
    return make("lecture", **params)


# ------------------------------------------------------------------------------ registry
def test_registry_lists_library_with_params():
    names = {e["name"] for e in describe()}
    for n in (
        "take_omni_picture",
        "landmark_in_sight",
        "wander",
        "approach",
        "at_table",
        "phase1_approach_staging",
        "phase2_align",
        "dock",
        "sensor_check",
        "grasp",
        "verify_lift",
        "retreat",
        "wait",
        "lecture",
        "charging",
    ):
        assert n in names
    wander = next(e for e in describe() if e["name"] == "wander")
    assert wander["summary"].startswith("Wander and avoid obstacles")
    assert {"name": "max_seconds", "default": 120.0}.items() <= next(
        p for p in wander["params"] if p["name"] == "max_seconds"
    ).items()
    for e in describe():
        if e["kind"] == "behaviour":
            assert "Reads" in e["doc"] or "reads" in e["doc"], e["name"]


# ------------------------------------------------------------------------------ lecture tree
def test_no_landmark_wanders(ctx):
    ctx.script = lambda t: {}
    root = lecture()
    trace = ticker(root, ctx, 5)
    assert all(leaf == "wander" and st == Status.RUNNING for _, st, leaf in trace)
    assert py_trees.blackboard.Blackboard.get("/phase") == "wander"
    assert ctx.segments[0].name == "wander"


def test_wander_hands_the_wheel_to_a_searching_approach_controller(ctx):
    """Landmark lost: the wander branch runs (within one tick), and while the approach
    controller says it is searching for the lost landmark, wandering lets it steer."""
    searcher = FakeController(action=(0.2, -0.7))
    searcher.searching = True
    ctx.controllers["approach"] = searcher
    ctx.script = lambda t: {}
    root = lecture()
    trace = ticker(root, ctx, 3)
    assert all(leaf == "wander" for _, _, leaf in trace)
    assert searcher.acts == 3
    assert ctx.drives[-1][1:] == (0.2, -0.7)
    searcher.searching = False  # gave up: wander on its own again
    ticker(root, ctx, 2)
    assert searcher.acts == 3


def test_wander_takes_the_wheel_back_from_a_stalled_search(ctx):
    """The search drives, but the wheel odometry (the fake's stands still) says it gets
    nowhere: after search_stall_s the wander search steers again."""
    searcher = FakeController(action=(0.2, -0.7))
    searcher.searching = True
    ctx.controllers["approach"] = searcher
    ctx.script = lambda t: {}
    root = lecture(wander={"search_stall_s": 2.0, "explore": False})
    ticker(root, ctx, 40)
    assert 20 <= searcher.acts <= 22
    assert ctx.counters["search_stalled"] == 1
    assert ctx.drives[-1][1:] != (0.2, -0.7)


def test_landmark_in_sight_approaches_with_controller(ctx):
    ctx.script = lambda t: {"landmark": landmark(20.0, 4.0)}
    root = lecture()
    trace = ticker(root, ctx, 4)
    assert [leaf for _, _, leaf in trace] == ["approach"] * 4
    ctrl = ctx.controllers["approach"]
    assert ctrl.resets == 1 and ctrl.acts == 4
    assert ctx.drives[-1][1:] == (0.5, 0.0)


def test_landmark_lost_holds_the_approach_for_hold_s_then_wanders(ctx):
    """Far away the blob flickers: a lost frame keeps the approach for ``hold_s`` (0.5 s), so
    the tree does not switch approach and wander every frame; then wander takes over."""
    ctx.script = lambda t: {"landmark": landmark(10.0, 4.0)} if t < 0.55 else {}
    root = lecture()
    leaves = [leaf for _, _, leaf in ticker(root, ctx, 12)]
    assert leaves[:10] == ["approach"] * 10  # seen at 0.0-0.5 s, held until 1.0 s
    assert leaves[10] == "wander"


def test_landmark_lost_returns_to_wander_within_one_tick(ctx):
    """With ``hold_s: 0`` the lecture's rule literally: the first tick without the landmark
    wanders."""
    ctx.script = lambda t: (
        {"landmark": landmark(10.0, 4.0) if t < 0.55 else None} if t < 0.55 else {}
    )
    root = lecture(landmark_in_sight={"hold_s": 0.0})
    trace = ticker(root, ctx, 10)
    leaves = [leaf for _, _, leaf in trace]
    assert leaves[:6] == ["approach"] * 6
    assert leaves[6] == "wander"  # the first tick without the landmark
    approach_seg = ctx.segments[0]
    assert approach_seg.name == "approach" and approach_seg.status == "INTERRUPTED"
    assert approach_seg.end_s == pytest.approx(0.6)
    # and back to the approach as soon as it is seen again
    ctx.script = lambda t: {"landmark": landmark(-5.0, 4.0)}
    trace = ticker(root, ctx, 1)
    assert trace[0][2] == "approach"


def test_at_table_hands_over_to_docking_then_check_grasp_verify(ctx):
    def script(t):
        if t < 0.25:
            return {"landmark": landmark(5.0, 3.0)}
        if t < 1.05:  # at the table, docking: gap closes
            return {"landmark": landmark(2.0, 1.5), "gap": max(0.0, 0.5 - 0.5 * (t - 0.3))}
        return {"landmark": landmark(0.0, 1.2), "gap": 0.0, "bumper": PRESSED}

    ctx.script = script
    ctx.held, ctx.lift = True, 0.08
    root = lecture()
    trace = ticker(root, ctx, 80)
    names = [s.name for s in ctx.segments]
    assert names == ["approach", "align", "dock", "check", "grasp"]
    assert ctx.segments[0].status == "SUCCESS"  # ended by at_table, not lost
    # grasp runs until the controller says done: make it so after a while
    assert trace[-1][1] == Status.RUNNING
    ctx.controllers["grasp"].done = True
    trace = ticker(root, ctx, 30)
    assert trace[-1][1] == Status.SUCCESS
    assert [s.name for s in ctx.segments] == [
        "approach",
        "align",
        "dock",
        "check",
        "grasp",
        "verify",
    ]
    assert [s.status for s in ctx.segments] == ["SUCCESS"] * 6
    verify = ctx.segments[-1]
    assert verify.end_s - verify.start_s == pytest.approx(1.0, abs=0.11)


def test_wander_gives_up_with_landmark_not_found(ctx):
    ctx.script = lambda t: {}
    root = lecture(wander={"max_seconds": 1.0})
    trace = ticker(root, ctx, 30)
    assert trace[-1][1] == Status.FAILURE
    assert py_trees.blackboard.Blackboard.get("/failure") == "LANDMARK_NOT_FOUND"


def test_wander_budget_is_per_docking_attempt(ctx):
    ctx.script = lambda t: {}
    root = wander_tree(max_seconds=1.0, explore=False)
    assert ticker(root, ctx, 6)[-1][1] == Status.RUNNING  # 0.6 s wandered
    ctx.count("dock_attempts")  # a docking came and failed: the retry searches afresh
    assert ticker(root, ctx, 8)[-1][1] == Status.RUNNING  # 1.4 s in all, 0.8 s this attempt
    trace = ticker(root, ctx, 10)
    assert trace[-1][1] == Status.FAILURE and trace[-1][0] == pytest.approx(1.6, abs=0.11)
    assert py_trees.blackboard.Blackboard.get("/failure") == "LANDMARK_NOT_FOUND"


def test_approach_timeout_on_sim_clock(ctx):
    ctx.script = lambda t: {"landmark": landmark(10.0, 5.0)}
    root = lecture(approach_timeout_s=2.0, dock_attempts=1)
    trace = ticker(root, ctx, 40)
    assert trace[-1][1] == Status.FAILURE
    assert trace[-1][0] == pytest.approx(2.1)
    assert py_trees.blackboard.Blackboard.get("/failure") == "APPROACH_TIMEOUT"


def wander_tree(**params):
    return build_tree(
        {"sequence": {"memory": False, "children": ["take_omni_picture", {"wander": params}]}}
    )


def test_wander_avoids_obstacle_ahead(ctx):
    ctx.script = lambda t: {
        "rays": {0.0: 0.3, 10.0: 0.3, -10.0: 0.3, 20.0: 0.35, -20.0: 0.5, -60.0: 0.4}
    }
    root = wander_tree(explore=False)
    ticker(root, ctx, 1)
    _, v, omega = ctx.drives[-1]
    assert v == 0.0 and omega > 0  # turns towards the open (left) side, not forward
    reset_blackboard(ctx)
    ticker(wander_tree(), ctx, 5)  # exploring: never forward into it either
    assert all(v == 0.0 for _, v, _ in ctx.drives[1:])


def test_wander_is_seeded(ctx):
    def run(seed):
        c = FakeEpisode(rng=np.random.default_rng(seed))
        reset_blackboard(c)
        root = wander_tree(turn_period_s=0.3, explore=False)  # the random walk
        ticker(root, c, 20)
        return c.drives

    assert run(1) == run(1)
    assert run(1) != run(2)


# ------------------------------------------------------------------------------ Phase IV
class EarlyDock(Dock):
    """Test-only wrapper: the first ``early_attempts`` docks report success as soon as the face
    is within ``early_m`` (a bumper tripped by something else), a false positive for Phase IV.
    The production Dock has no such parameter: in a real episode false positives come from the
    world (a look-alike decoy)."""

    early_m = 0.25
    early_attempts = 1

    def on_start(self) -> None:
        super().on_start()
        self._attempt = int(self.ctx.counters.get("dock_attempts", 0))

    def step(self) -> Status:
        gap = float(self.ctx.dock_obs(self.ctx.sense(omni=False))[0])
        if self._attempt <= self.early_attempts and gap <= self.early_m:
            self.ctx.stop()
            return Status.SUCCESS
        return super().step()


@pytest.fixture
def early_dock(monkeypatch):
    import hybrid_nav.behaviours.trees as trees

    monkeypatch.setattr(trees, "Dock", EarlyDock)
    yield EarlyDock
    EarlyDock.early_m, EarlyDock.early_attempts = 0.25, 1


def false_positive_script(t):
    # the first dock ends early (gap 0.2 m: the dock reports success at 0.25 m); after the
    # back-off the second dock reaches contact
    if t < 0.15:
        return {"landmark": landmark(0.0, 3.0)}
    return {
        "landmark": landmark(0.0, 1.4),
        "gap": 0.2 if t < 3.0 else 0.0,
        "bumper": [] if t < 3.0 else PRESSED,
    }


def test_production_dock_has_no_false_positive_parameter():
    assert "early_success_distance_m" not in Dock.Params.model_fields
    with pytest.raises(ScenarioError, match="early_success_distance_m: unknown parameter"):
        scenario_tree(
            parse_scenario({"tree": {"lecture": {"dock": {"early_success_distance_m": 0.25}}}})
        )


def test_sensor_check_catches_false_positive_and_redocks(ctx, early_dock):
    ctx.script = false_positive_script
    ctx.held, ctx.lift = True, 0.08
    root = lecture()
    ticker(root, ctx, 60)
    names = [(s.name, s.status) for s in ctx.segments if s.name != "align"]
    assert names[:4] == [
        ("approach", "SUCCESS"),
        ("dock", "SUCCESS"),
        ("check", "FAILURE"),
        ("dock", "SUCCESS"),
    ]
    assert names[4] == ("check", "SUCCESS")
    assert [s.name for s in ctx.segments].count("align") == 2  # re-staged before re-docking
    assert ctx.counters["false_positives"] == 1
    # the pose correction backed off before re-docking
    assert any(v < 0 for _, v, _ in ctx.drives)


def test_sensor_check_bounded_retries(ctx, early_dock):
    early_dock.early_m, early_dock.early_attempts = 0.35, 99
    ctx.script = lambda t: {"landmark": landmark(0.0, 1.4), "gap": 0.3}
    root = lecture(dock_attempts=2)
    trace = ticker(root, ctx, 200)
    assert trace[-1][1] == Status.FAILURE
    assert py_trees.blackboard.Blackboard.get("/failure") == "SENSOR_CHECK_FAILED"
    assert [s.name for s in ctx.segments].count("check") == 2


class LookAlikeEpisode(FakeEpisode):
    """A fake context whose forward camera puts the plate at ``plate_m`` above the floor until
    the station is rejected (then the approach finds the real one at 0.65 m)."""

    plate_m: float = 0.50

    def landmark_height(self, percept):
        return (self.plate_m if not self.counters.get("rejected") else 0.65), 0.65

    def reject_station(self, percept) -> None:
        self.count("rejected")


def test_sensor_check_catches_a_look_alike_and_no_grasp_is_tried_there():
    c = LookAlikeEpisode()
    c.script = lambda t: {"landmark": landmark(0.0, 1.4), "gap": 0.0, "bumper": PRESSED}
    c.held, c.lift = True, 0.08
    reset_blackboard(c)
    try:
        ticker(lecture(), c, 80)
        checks = [s.status for s in c.segments if s.name == "check"]
        grasps = [s.start_s for s in c.segments if s.name == "grasp"]
        first_check_end = next(s.end_s for s in c.segments if s.name == "check")
    finally:
        reset_blackboard(None)
    assert checks[:2] == ["FAILURE", "SUCCESS"]
    assert c.counters["look_alikes"] == 1 and c.counters["rejected"] == 1
    assert grasps and min(grasps) > first_check_end  # the grasp only after the real check


def test_dock_gives_up_early_on_a_look_alike_it_cannot_square_up_to():
    """Near a decoy's face but not docked (e.g. a wall in the way of squaring up): the plate's
    height tells it is a look-alike; the docking ends and the station is rejected, long before
    the dock's timeout. The real table's plate (right height) is docked as before."""
    c = LookAlikeEpisode()
    c.script = lambda t: {"gap": 0.2, "normal_deg": 20.0}
    reset_blackboard(c)
    try:
        trace = ticker(make("dock", lookalike_after_s=1.0), c, 40)
        detail = py_trees.blackboard.Blackboard.get("/failure_detail")
    finally:
        reset_blackboard(None)
    assert trace[-1][1] == Status.FAILURE and len(trace) == 15  # from 1 s on, 5 readings
    assert "look-alike" in detail and c.counters["rejected"] == 1
    c = LookAlikeEpisode()
    c.plate_m = 0.66
    c.script = lambda t: {"gap": 0.2, "normal_deg": 20.0}
    reset_blackboard(c)
    try:
        trace = ticker(make("dock", timeout_s=2.0, lookalike_after_s=1.0), c, 40)
    finally:
        reset_blackboard(None)
    assert len(trace) > 20 and "rejected" not in c.counters  # timed out, not rejected


def test_sensor_check_rejects_misaligned_and_accepts_docked(ctx):
    check = make("sensor_check", settle_s=0.0)
    ctx.script = lambda t: {"gap": 0.0, "bumper": PRESSED, "normal_deg": 9.0}
    ticker(check, ctx, 1)
    verdict = py_trees.blackboard.Blackboard.get("/sensor_check")
    assert not verdict["ok"] and "face angle" in verdict["reasons"][0]
    check = make("sensor_check", settle_s=0.0)
    ctx.script = lambda t: {"gap": 0.0, "bumper": PRESSED, "forward": landmark(1.0, 1.0)}
    assert ticker(check, ctx, 1)[-1][1] == Status.SUCCESS


def test_dock_timeout_is_dock_failed(ctx):
    ctx.script = lambda t: {"gap": 0.4}
    dock = make("dock", timeout_s=1.0)
    trace = ticker(dock, ctx, 30)
    assert trace[-1][1] == Status.FAILURE
    assert py_trees.blackboard.Blackboard.get("/failure") == "DOCK_FAILED"


def test_grasp_no_plan(ctx):
    ctx.controllers["grasp"] = FakeController()
    ctx.controllers["grasp"].failure = "NO_GRASP_PLAN"
    trace = ticker(make("grasp"), ctx, 3)
    assert trace[-1][1] == Status.FAILURE
    assert py_trees.blackboard.Blackboard.get("/failure") == "NO_GRASP_PLAN"


def test_grasp_runs_controller_at_its_rate(ctx):
    grasp = make("grasp")
    ticker(grasp, ctx, 3)
    assert ctx.controllers["grasp"].acts == 6  # 20 Hz controller, 10 Hz ticks


def test_verify_lift_slipped(ctx):
    ctx.lift, ctx.held = 0.01, False
    trace = ticker(make("verify_lift", timeout_s=1.0), ctx, 30)
    assert trace[-1][1] == Status.FAILURE
    assert py_trees.blackboard.Blackboard.get("/failure") == "GRASP_SLIPPED"


# ------------------------------------------------------------------------------ sim clock
def test_sim_timeout_follows_the_sim_clock_not_wall_time(ctx):
    root = SimTimeout("t", make("wait", seconds=100.0), 0.5, "DOCK_FAILED")
    trace = ticker(root, ctx, 20, period=0.1)
    assert [st for _, st, _ in trace][:6] == [Status.RUNNING] * 6
    assert trace[-1][1] == Status.FAILURE and trace[-1][0] == pytest.approx(0.6)
    # a clock that never moves never times out, however long the wall clock runs
    ctx.t = 0.0
    root = SimTimeout("t", make("wait", seconds=100.0), 0.5)
    trace = ticker(root, ctx, 50, period=0.0)
    assert all(st == Status.RUNNING for _, st, _ in trace)


def test_wait_and_rate(ctx):
    trace = ticker(make("wait", seconds=0.3), ctx, 10)
    assert trace[-1] == (0.3, Status.SUCCESS, "wait")
    ctx.t = 0.0
    ctx.script = lambda t: {}
    root = build_tree({"rate": {"hz": 2.0, "child": "take_omni_picture"}})
    calls = []
    orig = ctx.sense
    ctx.sense = lambda **kw: calls.append(ctx.t) or orig(**kw)
    for _ in range(10):
        root.tick_once()
        root.stop(Status.INVALID) if root.status != Status.RUNNING else None
        ctx.t = round(ctx.t + 0.1, 6)
    assert calls == [0.0, 0.5]  # ticked at most twice per sim second


# ------------------------------------------------------------------------------ YAML trees
INLINE = """
name: inline
tree:
  sequence:
    name: my tree
    children:
      - take_omni_picture
      - selector:
          children:
            - landmark_in_sight
            - inverter: {child: wander}
      - timeout:
          seconds: 0.3
          failure: DOCK_FAILED
          child: {wait: {seconds: 5}}
"""


def test_inline_yaml_tree_builds_and_runs(ctx):
    from hybrid_nav.scenario import _LineLoader

    data = yaml.load(INLINE, Loader=_LineLoader)  # noqa: S506
    sc = parse_scenario(data, "inline.yaml")
    root = build_tree(sc.tree, sc.source, sc.raw)
    assert root.name == "my tree" and isinstance(root, py_trees.composites.Sequence)
    ctx.script = lambda t: {"landmark": landmark(0.0, 2.0)}
    trace = ticker(root, ctx, 20)
    assert trace[-1][1] == Status.FAILURE
    assert py_trees.blackboard.Blackboard.get("/failure") == "DOCK_FAILED"


def test_builtin_tree_with_params_inline():
    root = build_tree({"lecture": {"dock_attempts": 5, "dock": {"timeout_s": 9}}})
    retry = next(n for n in root.iterate() if n.name == "attempts")
    assert retry.num_failures == 5
    dock = next(n for n in root.iterate() if n.name == "dock")
    assert dock.params.timeout_s == 9


def test_every_decorator_builds():
    for kind in DECORATORS:
        body = {"child": "success", "attempts": 2, "count": 2, "seconds": 1, "hz": 5}
        keep = {
            "retry": ("attempts",),
            "repeat": ("count",),
            "timeout": ("seconds",),
            "rate": ("hz",),
        }.get(kind, ())
        node = build_tree({kind: {k: v for k, v in body.items() if k == "child" or k in keep}})
        assert node.children[0].name == "success"


BAD = [
    ("tree: lectur\n", "tree (line 1): unknown behaviour 'lectur'"),
    (
        "tree:\n  sequence:\n    children:\n      - wander: {speedd: 1}\n",
        "tree.sequence.children[0].wander.speedd (line 4): unknown parameter of 'wander'",
    ),
    (
        "tree:\n  sequence:\n    children:\n      - wander: {speed: fast}\n",
        "tree.sequence.children[0].wander.speed (line 4):",
    ),
    (
        "tree:\n  selector:\n    memory: 3\n    children: [wander]\n",
        "tree.selector.memory (line 3): expected true or false",
    ),
    ("tree:\n  sequence: {children: []}\n", "tree.sequence.children (line 2): expected"),
    ("tree:\n  retry: {attempts: 0, child: wander}\n", "tree.retry.attempts (line 2)"),
    (
        "tree:\n  timeout: {seconds: 1, failure: OOPS, child: wander}\n",
        "tree.timeout.failure (line 2): unknown failure code",
    ),
    ("tree:\n  lecture: {dock: {timeout_s: -1}}\n", "tree.lecture.dock.timeout_s (line 2)"),
    (
        "tree:\n  sequence:\n    children:\n      - frobnicate\n",
        "tree.sequence.children[0] (line 3): unknown behaviour 'frobnicate'",
    ),
]


@pytest.mark.parametrize("text,expected", BAD)
def test_bad_trees_name_key_path_and_line(tmp_path: Path, text: str, expected: str, capsys):
    from hybrid_nav.cli import main

    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert expected in err, err
    assert len(err.strip().splitlines()) == 1


def test_tree_dumps(tmp_path: Path, capsys):
    from hybrid_nav.cli import main

    scen = ROOT / "scenarios" / "lecture.yaml"
    assert main(["tree", str(scen), "--format", "ascii"]) == 0
    out = capsys.readouterr().out
    assert "take omni picture" in out and "wander" in out and "sensor check" in out
    assert main(["tree", str(scen), "--format", "dot", "--out", str(tmp_path / "t.dot")]) == 0
    assert (tmp_path / "t.dot").read_text().startswith("digraph")
    import shutil

    if shutil.which("dot"):
        for fmt in ("svg", "png"):
            assert (
                main(["tree", str(scen), "--format", fmt, "--out", str(tmp_path / f"t.{fmt}")]) == 0
            )
        assert (tmp_path / "t.svg").read_text().lstrip().startswith("<?xml")
        assert (tmp_path / "t.png").read_bytes()[:4] == b"\x89PNG"


def test_behaviours_command(capsys):
    from hybrid_nav.cli import main

    assert main(["behaviours"]) == 0
    out = capsys.readouterr().out
    assert "sensor_check  [behaviour]" in out and "max_face_angle_deg: float = 5.0" in out


def test_tree_ticks_are_cheap(ctx):
    import time

    ctx.script = None
    const = {"landmark": landmark(10.0, 4.0)}
    ctx.script = lambda t: const
    root = lecture()
    root.tick_once()
    t0 = time.perf_counter()
    for _ in range(200):
        root.tick_once()
    per_tick = (time.perf_counter() - t0) / 200
    assert per_tick < 2e-3  # the bench target is 0.5 ms; generous here for slow CI


def test_scenario_error_type():
    with pytest.raises(ScenarioError):
        build_tree({"sequence": {"children": "wander"}})


def test_bump_escape_drives_off_the_touched_corner() -> None:
    from hybrid_nav.behaviours.geometry import bump_escape
    from hybrid_nav.sim.sensors import BumperContact

    def hit(point, from_deg, force=100.0):
        a = math.radians(from_deg)  # the push points away from what touches the base
        return BumperContact(point, (-math.cos(a), -math.sin(a)), force)

    # rear right corner pressed from behind-right (turning on the spot swung it into a box):
    # drive forward and turn clockwise, which lifts that corner off; backing off would not
    v, omega = bump_escape([hit((-0.3, -0.25), -110.0), hit((-0.3, -0.25), -110.0, 30.0)], 1.0)
    assert v > 0 and omega < 0
    # the mirror image: rear left corner -> forward, anticlockwise
    v, omega = bump_escape([hit((-0.3, 0.25), 110.0)], -1.0)
    assert v > 0 and omega > 0
    # square in front: back off, turning to the open side
    assert bump_escape([hit((0.3, 0.0), 0.0)], -1.0) == (-0.3, -0.8)
    # front left corner hit from the left: back off, turning so that the corner leaves
    v, omega = bump_escape([hit((0.3, 0.25), 80.0)], 1.0)
    assert v < 0 and omega < 0
