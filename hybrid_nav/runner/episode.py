"""The episode loop: a scenario's tree ticking at a fixed simulated rate over one PyBullet world.

Each tick (10 Hz by default): the tree is ticked once (its ``take_omni_picture`` leaf renders
the panorama, the active leaf commands the robot), then physics runs for the rest of the tick
period (``world.step``; a leaf whose controller runs faster, like the 20 Hz grasp, may run part
of the period itself). Everything reads the simulated clock, and every random choice comes from
the episode's seeded generator, so an episode is reproduced exactly by its seed.

Success rule (ground truth, independent of what the tree believes): the can's bottom at least
5 cm above the table top with a finger on it, continuously for 1 s of simulated time.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Status

from hybrid_nav.behaviours import SimEpisode, landmark_summary, reset_blackboard, scenario_tree
from hybrid_nav.scenario import Scenario

LIFT_SUCCESS_M = 0.05
HOLD_SUCCESS_S = 1.0
TICK_HZ = 10.0


def episode_seeds(seed: int, episodes: int) -> list[int]:
    """Per-episode seeds derived from the scenario seed (stable across runs and machines)."""
    return [int(np.random.SeedSequence([int(seed), i]).generate_state(1)[0])
            for i in range(episodes)]


@dataclass
class EpisodeResult:
    index: int
    seed: int
    success: bool
    phases: list[dict[str, Any]]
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

    @property
    def recovered(self) -> bool | None:
        """Whether the episode succeeded after a fault (None without faults)."""
        return (self.success if self.faults else None)

    @property
    def real_time_factor(self) -> float:
        return self.sim_seconds / self.wall_seconds if self.wall_seconds > 0 else math.inf

    def as_dict(self) -> dict[str, Any]:
        return {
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


DOCKED_REACH_M = 0.25
"""How far the base's front may be from a station's face to count as docked at it (scoring)."""


def station_at(world: Any) -> str | None:
    """Ground truth, for scoring only: the station (``table`` or ``decoys[i]``) whose front
    face the base's front is at (within ``DOCKED_REACH_M``, within its width), else None."""
    x, y, yaw = world.robot.pose()
    half = world.robot.geometry.base_length / 2
    fx, fy = x + half * math.cos(yaw), y + half * math.sin(yaw)
    for name, frame in [("table", world.table),
                        *((f"decoys[{i}]", f) for i, f in enumerate(world.decoy_frames))]:
        lx, ly = frame.to_local(fx, fy)
        gap = -frame.depth / 2 - lx
        if -0.05 <= gap <= DOCKED_REACH_M and abs(ly) <= frame.width / 2 + 0.1:
            return name
    return None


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
        (f"decoys[{i}]", f) for i, (f, d) in enumerate(zip(world.decoy_frames, world.spec.decoys,
                                                          strict=True)) if d.landmark]
    for name, frame in plates:
        d = math.dist((px, py), frame.to_world(world._plate_x(frame), 0.0))
        if d < best_d:
            best, best_d = name, d
    return best


def run_episode(scenario: Scenario, seed: int, index: int = 0, gui: bool = False,
                tick_hz: float = TICK_HZ, record_ticks: bool = True,
                tree_factory: Callable[[Scenario], py_trees.behaviour.Behaviour] | None = None,
                kept: dict[str, Any] | None = None, top_view: bool = False,
                switch_at_tick: tuple[int, Scenario] | None = None) -> EpisodeResult:
    """Run one episode of ``scenario`` with ``seed``; a failed episode is a result, not an error.

    ``kept`` holds the run's controllers that live across episodes (learning online). With
    ``top_view`` the result carries a top-down image of the arena at the start (for the
    per-episode path figure, :func:`hybrid_nav.runner.plots.write_top_path`).
    ``switch_at_tick=(N, changed)``: from tick N on, go on with the scenario ``changed``
    (a counterfactual, :func:`hybrid_nav.runner.replay.switch_scenario`)."""
    from hybrid_nav.sim.faults import FaultInjector
    from hybrid_nav.sim.world import World

    rng = np.random.default_rng(seed)
    wall0 = time.perf_counter()
    world = World(scenario.world, gui=gui)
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
        ctx = SimEpisode(world, scenario.controllers.model_dump(), rng, tick_period=period,
                         kept=kept)
        # the world's faults draw from their own generator: the episode's other random
        # choices are the same with and without them
        faults = FaultInjector(world, list(scenario.faults),
                               np.random.default_rng(np.random.SeedSequence([int(seed), 7])))
        checks: list[dict[str, Any]] = []
        grasps: list[dict[str, Any]] = []
        afar: list[dict[str, Any]] = []
        scored: dict[int, dict[str, Any]] = {}
        reset_blackboard(ctx)
        root = (tree_factory or scenario_tree)(scenario)
        tree = py_trees.trees.BehaviourTree(root)
        steps_per_tick = max(1, int(round(period / world.dt)))
        bb = py_trees.blackboard.Blackboard
        max_sim = scenario.limits.max_sim_seconds
        ticks: list[dict[str, Any]] = []
        path: list[tuple[float, float, float, str | None]] = []
        lifted_since: float | None = None
        success = False
        failure: str | None = None
        status = Status.INVALID
        k = 0
        while True:
            if switch_at_tick is not None and k == switch_at_tick[0]:  # a counterfactual
                from hybrid_nav.runner.replay import switch_scenario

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
                ticks.append({
                    "episode": index, "tick": k, "t": round(t, 4), "status": status.name,
                    "running": running_path(root), "phase": bb.get("/phase"),
                    "landmark": _round(bb.get("/landmark")),
                    "forward_landmark": _round(bb.get("/forward_landmark")),
                    "failure": bb.get("/failure"),
                    "pose": [round(x, 4), round(y, 4), round(math.degrees(yaw), 2)],
                })
            k += 1
            world.step(max(0, steps_per_tick - ctx.steps_this_tick))
            # the success rule, on ground truth after the physics of this tick
            if ctx.can_lift_height() >= LIFT_SUCCESS_M and ctx.can_held():
                lifted_since = world.time if lifted_since is None else lifted_since
                if world.time - lifted_since >= HOLD_SUCCESS_S - 1e-9:
                    success = True
            else:
                lifted_since = None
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
        if success:
            failure = detail = None
        elif failure is None:
            failure = "GRASP_SLIPPED"
            detail = "the tree finished but the can was not held lifted for 1 s"
        sim_s = world.time
        phases = [seg.as_dict() for seg in ctx.segments]
    finally:
        world.close()
        reset_blackboard(None)
    return EpisodeResult(index, seed, success, phases, sim_s, time.perf_counter() - wall0,
                         failure, ticks, failure_detail=detail or failure, path=path,
                         top_view=top_image, faults=faults.log, checks=checks, grasps=grasps,
                         afar=afar, counters=dict(ctx.counters))


def _score(segments: list[Any], world: Any, scored: dict[int, dict[str, Any]],
           checks: list[dict[str, Any]], grasps: list[dict[str, Any]]) -> None:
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


__all__ = ["EpisodeResult", "episode_seeds", "landmark_summary", "run_episode", "running_path",
           "station_at", "station_seen"]
