"""The episode loop: a scenario's tree ticking at a fixed simulated rate over one PyBullet world.

Each tick (10 Hz by default): the tree is ticked once (its ``take_omni_picture`` leaf renders
the panorama, the active leaf commands the robot), then physics runs for the rest of the tick
period (``world.step``; a leaf whose controller runs faster, like the 20 Hz grasp, may run part
of the period itself). Everything reads the simulated clock, and every random choice comes from
the episode's seeded generator, so an episode is reproduced exactly by its seed.

Success (ground truth, independent of what the tree believes) is the scenario's ``success:``
rule (:mod:`hybrid_nav.success`), by default the tree's: ``can_lifted`` (the can's bottom at
least 5 cm above the table top with a finger on it, continuously for 1 s of simulated time) for
a tree with a grasp, ``tree`` (the root returned SUCCESS) for any other. The conditions are
updated after every tick's physics and judged when the episode ends.

``on_tick(tick)`` (:class:`Tick`) is called after every tree tick, before that tick's physics:
an observer (it gets the tree, a snapshot of the blackboard and the robot's own sensor readings,
never the world).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Status

from hybrid_nav.behaviours import landmark_summary, reset_blackboard, scenario_tree
from hybrid_nav.behaviours.context import SegmentRecord
from hybrid_nav.behaviours.substitutions import apply_substitutions
from hybrid_nav.runner.sim_episode import SimEpisode
from hybrid_nav.runner.switch import switch_scenario
from hybrid_nav.scenario import Scenario
from hybrid_nav.success import (
    DOCKED_REACH_M,
    CanLiftedParams,
    Truth,
    build_conditions,
    default_choices,
    rule_record,
    station_at,
)

LIFT_SUCCESS_M = CanLiftedParams.model_fields["height_m"].default
HOLD_SUCCESS_S = CanLiftedParams.model_fields["hold_s"].default
TICK_HZ = 10.0


class TickSensors:
    """The robot's sensor readings at one tick, a snapshot taken without drawing noise (an
    observer must not change the episode): the range rays, bumper and landmark percept the tree
    last sensed (``/percept``, None before its first picture), the latest camera frames and
    landmark detections, and the wheel odometry, arm joints, gripper and bumper at the tick.
    Methods mirror :class:`~hybrid_nav.sim.sensors.RobotSensors`; nothing leads to the world.

    Args:
        facade: the robot's :class:`~hybrid_nav.sim.sensors.RobotSensors`.
        percept: the blackboard's ``/percept`` (a :class:`~hybrid_nav.readings.NavPercept`).
    """

    __slots__ = ("_arm_q", "_bumper", "_frames", "_gripper", "_landmarks", "_odometry", "percept")

    def __init__(self, facade: Any, percept: Any) -> None:
        self.percept = percept
        x, y, yaw = facade.odometry()
        self._odometry = (float(x), float(y), float(yaw))
        self._bumper = list(facade.bumper())
        self._arm_q = np.array(facade.arm_q())
        self._gripper = facade.gripper()
        self._frames = (facade.omni_frame(), facade.forward_frame())
        self._landmarks = (facade.omni_landmark(), facade.forward_landmark())

    def ranges(self) -> Any:
        """The range rays the tree last sensed (a ``RangeReading``), or None."""
        return getattr(self.percept, "ranges", None)

    def bumper(self) -> list[Any]:
        """The base's contacts (robot frame)."""
        return list(self._bumper)

    def odometry(self) -> tuple[float, float, float]:
        """The wheel odometry's pose ``(x, y, yaw_rad)`` (its own frame; it drifts)."""
        return self._odometry

    def arm_q(self) -> Any:
        """The arm's joint angles (rad)."""
        return self._arm_q.copy()

    def gripper(self) -> Any:
        """The gripper's width and finger forces (a ``GripperReading``)."""
        return self._gripper

    def omni_frame(self) -> Any:
        return self._frames[0]

    def forward_frame(self) -> Any:
        return self._frames[1]

    def omni_landmark(self) -> Any:
        return self._landmarks[0]

    def forward_landmark(self) -> Any:
        return self._landmarks[1]


@dataclass(frozen=True)
class Tick:
    """What ``on_tick`` gets after every tree tick.

    Attributes:
        episode: the episode's index in the run.
        index: the tick's number in the episode (0, 1, ...).
        t: simulated time of the tick (s).
        root: the tree's root behaviour (``root.status``, ``root.tip()``, ...).
        status: the root's status name after the tick.
        blackboard: a read-only snapshot of the blackboard (``/phase``, ``/landmark``,
            ``/failure``, ...; ``/episode`` left out: it leads to the world).
        sensors: the robot's sensor readings (:class:`TickSensors`).
    """

    episode: int
    index: int
    t: float
    root: py_trees.behaviour.Behaviour
    status: str
    blackboard: Mapping[str, Any]
    sensors: TickSensors


OnTick = Callable[[Tick], Any]


def episode_seeds(seed: int, episodes: int) -> list[int]:
    """Per-episode seeds derived from the scenario seed (stable across runs and machines)."""
    return [
        int(np.random.SeedSequence([int(seed), i]).generate_state(1)[0]) for i in range(episodes)
    ]


@dataclass
class EpisodeResult:
    index: int
    seed: int
    success: bool
    phases: list[SegmentRecord]
    sim_seconds: float
    wall_seconds: float
    failure: str | None
    ticks: list[dict[str, Any]] = field(default_factory=list, repr=False)
    failure_detail: str | None = None
    """Why it failed: the failing behaviour's reason string (``/failure_detail``)."""
    path: list[tuple[float, float, float, str | None]] = field(default_factory=list, repr=False)
    """The robot's true path, one ``(t, x, y, phase)`` per tick (ground truth, for figures)."""
    top_view: Any = field(default=None, repr=False)
    """A top-down image of the arena at the start (``run_episode(top_view=True)``)."""
    faults: list[dict[str, Any]] = field(default_factory=list)
    """The faults the world made (``hybrid_nav.sim.faults``): kind, phase, t_s, params."""
    checks: list[dict[str, Any]] = field(default_factory=list)
    """Each Phase IV verdict with where the robot really was (ground truth, for scoring):
    ``{t_s, station: table | decoys[i] | null, accepted}``."""
    grasps: list[dict[str, Any]] = field(default_factory=list)
    """Each grasp attempt's start with where the robot really was: ``{t_s, station}``."""
    afar: list[dict[str, Any]] = field(default_factory=list)
    """Each look-alike told apart from afar (``ctx.sense``'s plate-height test) with the
    station the sighting really pointed at (ground truth, for scoring): ``{t_s, station}``."""
    counters: dict[str, float] = field(default_factory=dict)
    """The behaviours' counters (e.g. ``relocalise``: times the wander search forgot its map)."""
    rule: list[dict[str, Any]] = field(default_factory=list)
    """The success rule scored (``[{name, params}]``, all must hold; results.json's
    ``success_rule``)."""
    conditions: list[dict[str, Any]] = field(default_factory=list)
    """Each condition of the rule in order: ``{name, met}``."""
    tree: list[dict[str, Any]] = field(default_factory=list, repr=False)
    """The tree's structure (:func:`hybrid_nav.runner.recording.tree_structure`), the ids the
    ticks' ``nodes`` entries use (with ``record_ticks``)."""
    frames: Any = field(default=None, repr=False)
    """The camera frames of each tick (:class:`hybrid_nav.runner.report.FrameCapture`, with
    ``capture_frames``), for the HTML report."""

    @property
    def recovered(self) -> bool | None:
        """Whether the episode succeeded after a fault (None without faults)."""
        return self.success if self.faults else None

    @property
    def real_time_factor(self) -> float:
        return self.sim_seconds / self.wall_seconds if self.wall_seconds > 0 else math.inf

    def as_dict(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "seed": self.seed,
            "success": self.success,
            "phases": self.phases,
            "sim_seconds": round(self.sim_seconds, 4),
            "wall_seconds": round(self.wall_seconds, 4),
            "real_time_factor": round(self.real_time_factor, 3),
            "failure": self.failure,
            "failure_detail": self.failure_detail,
            "faults": self.faults,
            "recovered": self.recovered,
            "checks": self.checks,
            "grasps": self.grasps,
            "afar": self.afar,
            "success_conditions": self.conditions,
        }


def running_path(root: py_trees.behaviour.Behaviour) -> str | None:
    """``root/.../leaf`` names down to the running tip (None when nothing runs)."""
    tip = root.tip()
    if tip is None or tip.status != Status.RUNNING:
        return None
    names = []
    node: Any = tip
    while node is not None:
        names.append(node.name)
        node = node.parent
    return "/".join(reversed(names))


def _round(v: Any) -> Any:
    if isinstance(v, float):
        return round(v, 4)
    if isinstance(v, dict):
        return {k: _round(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_round(x) for x in v]
    return v


def station_seen(world: Any, bearing_deg: float, range_m: float) -> str | None:
    """Ground truth, for scoring only: the station (``table`` or ``decoys[i]`` with a plate)
    whose plate lies within 0.6 m of the point ``range_m`` along ``bearing_deg`` from the omni
    camera, the nearest; else None."""
    x, y, yaw = world.robot.pose()
    mx = world.robot.geometry.mast_x
    a = yaw + math.radians(bearing_deg)
    px = x + mx * math.cos(yaw) + range_m * math.cos(a)
    py = y + mx * math.sin(yaw) + range_m * math.sin(a)
    best, best_d = None, 0.6
    plates = [("table", world.table)] + [
        (f"decoys[{i}]", f)
        for i, (f, d) in enumerate(zip(world.decoy_frames, world.spec.decoys, strict=True))
        if d.landmark
    ]
    for name, frame in plates:
        d = math.dist((px, py), frame.to_world(world._plate_x(frame), 0.0))
        if d < best_d:
            best, best_d = name, d
    return best


def run_episode(
    scenario: Scenario,
    seed: int,
    index: int = 0,
    gui: bool = False,
    tick_hz: float = TICK_HZ,
    record_ticks: bool = True,
    tree_factory: Callable[[Scenario], py_trees.behaviour.Behaviour] | None = None,
    kept: dict[str, Any] | None = None,
    top_view: bool = False,
    on_tick: OnTick | None = None,
    capture_frames: bool = False,
    rerun: str | Path | None = None,
    rerun_live: bool = False,
    switch_at_tick: tuple[int, Scenario] | None = None,
) -> EpisodeResult:
    """Run one episode of ``scenario`` with ``seed``; a failed episode is a result, not an error.

    ``kept`` holds the run's controllers that live across episodes (learning online). With
    ``top_view`` the result carries a top-down image of the arena at the start (for the
    per-episode path figure, :func:`hybrid_nav.runner.plots.write_top_path`). ``on_tick`` is
    called with a :class:`Tick` after every tree tick. Success is the scenario's ``success:``
    rule, else the tree's default (:func:`hybrid_nav.success.default_choices`). With
    ``record_ticks`` each tick's record carries the node-status trace
    (:class:`~hybrid_nav.runner.recording.StatusTrace`); with ``capture_frames`` the result
    carries each tick's camera frames, downscaled JPEGs (for the HTML report); with ``rerun``
    (a path, and ``record_ticks``) the episode is logged to that Rerun ``.rrd`` file
    (:class:`~hybrid_nav.runner.rerun_log.RerunRecorder`), with ``rerun_live`` also streamed
    tick by tick to a Rerun viewer it spawns. ``switch_at_tick=(N, changed)``: from
    tick N on, go on with the scenario ``changed`` (a counterfactual,
    :func:`hybrid_nav.runner.replay.switch_scenario`)."""
    from hybrid_nav.behaviours.homing import HOME_KEY
    from hybrid_nav.sim.faults import FaultInjector
    from hybrid_nav.sim.world import World

    rng = np.random.default_rng(seed)
    wall0 = time.perf_counter()
    world = World(scenario.world, gui=gui)
    rrec = None
    try:
        # the sensors' noise has its own stream, so noise settings do not change the episode's
        # other random choices (start pose, can, wander turns)
        world.seed_sensors(np.random.default_rng(np.random.SeedSequence([int(seed), 1])))
        world.reset_robot(rng)
        if scenario.world.can.offset == "random":
            world.place_can(world.random_can_offset(rng))
        world.step(1)
        world.reset_clock()
        top_image = None
        if top_view:
            from hybrid_nav.sim.camera import render_top_view

            top_image = render_top_view(world.client, scenario.world.arena.size)
        period = 1.0 / tick_hz
        ctx = SimEpisode(
            world, scenario.controllers.model_dump(), rng, tick_period=period, kept=kept
        )
        # the world's faults draw from their own generator: the episode's other random
        # choices are the same with and without them
        faults = FaultInjector(
            world,
            list(scenario.faults),
            np.random.default_rng(np.random.SeedSequence([int(seed), 7])),
        )
        checks: list[dict[str, Any]] = []
        grasps: list[dict[str, Any]] = []
        afar: list[dict[str, Any]] = []
        scored: dict[int, dict[str, Any]] = {}
        reset_blackboard(ctx)
        root = apply_substitutions((tree_factory or scenario_tree)(scenario), scenario)
        tree = py_trees.trees.BehaviourTree(root)
        conditions = build_conditions(scenario.success or default_choices(root))
        truth = Truth(world, t=world.time, home=world.robot.pose())
        home_snapshot: Any = None
        trace, frames = _recorders(root, ctx, record_ticks, capture_frames)
        if rerun is not None and trace is not None:
            from hybrid_nav.runner.rerun_log import RerunRecorder

            rrec = RerunRecorder(
                rerun,
                ctx,
                trace.structure,
                top_image,
                scenario.world.arena.size,
                faults.log,
                f"{scenario.name}_{index}",
                live=rerun_live,
            )
        steps_per_tick = max(1, int(round(period / world.dt)))
        bb = py_trees.blackboard.Blackboard
        max_sim = scenario.limits.max_sim_seconds
        ticks: list[dict[str, Any]] = []
        path: list[tuple[float, float, float, str | None]] = []
        failure: str | None = None
        status = Status.INVALID
        k = 0
        while True:
            if switch_at_tick is not None and k == switch_at_tick[0]:  # a counterfactual
                root, tree = switch_scenario(switch_at_tick[1], scenario, ctx, root, tree, faults)
                scenario, max_sim = switch_at_tick[1], switch_at_tick[1].limits.max_sim_seconds
            t = world.time
            if t >= max_sim - 1e-9:
                tree.interrupt()
                failure = "SIM_TIMEOUT"
                break
            faults.update(ctx.segments)
            ctx.begin_tick()
            tree.tick()
            status = root.status
            x, y, yaw = world.robot.pose()
            path.append((round(t, 3), round(x, 4), round(y, 4), bb.get("/phase")))
            _score(ctx.segments, world, scored, checks, grasps)
            while len(afar) < len(getattr(ctx, "afar_log", ())):
                t_s, bearing, rng_m = ctx.afar_log[len(afar)]
                afar.append({"t_s": round(t_s, 4), "station": station_seen(world, bearing, rng_m)})
            if record_ticks:
                ticks.append(
                    {
                        "episode": index,
                        "tick": k,
                        "t": round(t, 4),
                        "status": status.name,
                        "running": running_path(root),
                        "phase": bb.get("/phase"),
                        "landmark": _round(bb.get("/landmark")),
                        "forward_landmark": _round(bb.get("/forward_landmark")),
                        "failure": bb.get("/failure"),
                        "pose": [round(x, 4), round(y, 4), round(math.degrees(yaw), 2)],
                        **trace.delta(),
                    }
                )
                if frames is not None:
                    frames.capture(k)
                if rrec is not None:
                    rrec.tick(k, ticks[-1])
            snapshot = bb.storage.get(HOME_KEY)
            if snapshot is not None and snapshot is not home_snapshot:  # home is here (truth)
                home_snapshot, truth.home = snapshot, (x, y, yaw)
            if on_tick is not None:
                view = MappingProxyType(
                    {key: v for key, v in bb.storage.items() if key != "/episode"}
                )
                on_tick(
                    Tick(
                        index,
                        k,
                        round(t, 6),
                        root,
                        status.name,
                        view,
                        TickSensors(ctx.facade, bb.storage.get("/percept")),
                    )
                )
            k += 1
            world.step(max(0, steps_per_tick - ctx.steps_this_tick))
            # the success rule, on ground truth after the physics of this tick
            truth.t, truth.status = world.time, status.name
            for cond in conditions:
                cond.update(truth)
            if gui:
                _pace(wall0, world.time)
            if status in (Status.SUCCESS, Status.FAILURE):
                break
        detail: str | None = None
        if status == Status.FAILURE:
            failure = bb.get("/failure") or "UNKNOWN"
            detail = bb.get("/failure_detail")
        elif failure == "SIM_TIMEOUT":
            detail = f"{max_sim:g} sim s reached in phase {bb.get('/phase')}"
        ctx.close_segments("INTERRUPTED" if failure == "SIM_TIMEOUT" else status.name)
        _score(ctx.segments, world, scored, checks, grasps)
        truth.t, truth.status, truth.finished = world.time, status.name, True
        verdicts = [(cond, cond.met(truth)) for cond in conditions]
        success = all(ok for _, ok in verdicts)
        if success:
            failure = detail = None
        elif failure is None:  # the tree finished, yet a condition does not hold
            cond = next(c for c, ok in verdicts if not ok)
            failure = cond.failure_code()
            detail = f"success condition {cond.name}: {cond.explain(truth)}"
        sim_s = world.time
        phases = [seg.as_dict() for seg in ctx.segments]
        if rrec is not None:
            rrec.close(
                {
                    "sim_seconds": sim_s,
                    "success": success,
                    "failure": failure,
                    "failure_detail": detail or failure,
                },
                path,
            )
            rrec = None
    finally:
        if rrec is not None:
            rrec.discard()
        world.close()
        reset_blackboard(None)
    return EpisodeResult(
        index,
        seed,
        success,
        phases,
        sim_s,
        time.perf_counter() - wall0,
        failure,
        ticks,
        failure_detail=detail or failure,
        path=path,
        top_view=top_image,
        faults=faults.log,
        checks=checks,
        grasps=grasps,
        afar=afar,
        counters=dict(ctx.counters),
        rule=rule_record(conditions),
        conditions=[{"name": c.name, "met": ok} for c, ok in verdicts],
        tree=trace.structure if trace is not None else [],
        frames=frames,
    )


def _recorders(
    root: py_trees.behaviour.Behaviour, ctx: Any, record_ticks: bool, capture_frames: bool
) -> tuple[Any, Any]:
    """The node-status trace (with ``record_ticks``) and the frame capture (with both)."""
    from hybrid_nav.runner.recording import StatusTrace

    trace = StatusTrace(root) if record_ticks else None
    frames = None
    if record_ticks and capture_frames:
        from hybrid_nav.runner.report import FrameCapture

        frames = FrameCapture(ctx)
    return trace, frames


def _score(
    segments: list[Any],
    world: Any,
    scored: dict[int, dict[str, Any]],
    checks: list[dict[str, Any]],
    grasps: list[dict[str, Any]],
) -> None:
    """Ground-truth scoring of Phase IV and grasps: where the robot really stands when a sensor
    check or a grasp starts (the docked pose), and the check's verdict when it ends."""
    for i, seg in enumerate(segments):
        if seg.name not in ("check", "grasp"):
            continue
        if i not in scored:
            entry = {"t_s": round(seg.start_s, 4), "station": station_at(world)}
            if seg.name == "check":
                entry["accepted"] = None
                checks.append(entry)
            else:
                grasps.append(entry)
            scored[i] = entry
        entry = scored[i]
        if seg.name == "check" and entry["accepted"] is None and seg.end_s is not None:
            entry["accepted"] = seg.status == "SUCCESS"


def _pace(wall0: float, sim_t: float) -> None:
    """With a window open, do not run faster than real time."""
    ahead = sim_t - (time.perf_counter() - wall0)
    if ahead > 0:
        time.sleep(ahead)


__all__ = [
    "DOCKED_REACH_M",
    "EpisodeResult",
    "OnTick",
    "Tick",
    "TickSensors",
    "episode_seeds",
    "landmark_summary",
    "run_episode",
    "running_path",
    "station_at",
    "station_seen",
]
