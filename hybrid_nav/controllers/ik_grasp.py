"""The classical grasp: grasp candidates, fast IK, RRT-Connect, a time-parameterised trajectory.

``ik`` (phase ``grasp``) plans the whole grasp at :meth:`IKGraspController.reset`, in the
simulator, with the robot docked:

1. the can's pose in the arm base frame (``panda_link0``);
2. grasp candidates around the can (:func:`~hybrid_nav.planning.kinematics.grasp_candidates`:
   approach headings around the can axis times approach pitches, the robot's side first), as
   the thesis of seed 004 (section 5.3) sampled 9000 candidates for MoveIt; with an IK
   solve well under a millisecond a few dozen are plenty;
3. per candidate, IK for the pre-grasp pose (:attr:`IKGraspConfig.pregrasp_distance` back
   along the approach axis), a straight Cartesian approach to the grasp pose (IK of
   intermediate poses, each seeded by the previous solution) and a straight lift
   (:attr:`IKGraspConfig.lift_height` up); every configuration collision-checked
   (:class:`~hybrid_nav.sim.collision.ArmCollisionChecker`: clearance from the can too,
   except on the approach and lift, where the fingers must reach it);
4. RRT-Connect from the current configuration to the pre-grasp configuration;
5. the trajectory: move (gripper open), approach, close, lift, hold — each segment
   time-parameterised (trapezoidal, joint speeds within the env's 1 rad/s action range).

:meth:`act` follows it in ``hybrid_nav/Grasp-v0``'s action space: joint deltas
``(q_ref - q) / 0.05`` clipped to [-1, 1] plus the gripper command. If no candidate yields a
plan, nothing moves: :attr:`failure` is ``'NO_GRASP_PLAN'`` and :attr:`done` is True.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
from pydantic import Field

from hybrid_nav.config import Config
from hybrid_nav.controllers.base import ControlContext, Controller, config_params
from hybrid_nav.perception.tabletop import TabletopConfig, back_project, refine_can
from hybrid_nav.planning.kinematics import (
    ArmKinematics,
    grasp_candidates,
    pose_from_pos_quat,
)
from hybrid_nav.planning.motion import plan_rrt_connect, time_parameterise
from hybrid_nav.sensing.geometry import ARM_STOW
from hybrid_nav.sensing.grasp import (
    LookConfig,
    LookStage,
    arm_kinematics,
    perceive_with_frame,
    view_planes,
)
from hybrid_nav.sim.collision import ArmCollisionChecker, shared_checker
from hybrid_nav.sim.world import CAN_HEIGHT, CAN_RADIUS

__all__ = ["arm_kinematics"]  # re-exported: tests and benches import it from here

NO_GRASP_PLAN = "NO_GRASP_PLAN"
CONTROL_DT = 0.05
"""Control period of the arm envs (20 Hz)."""
JOINT_STEP = 0.05
"""Radians per unit action in the arm envs."""


class IKGraspConfig(Config):
    """Parameters of the ``ik`` grasp."""

    pregrasp_distance: float = Field(
        0.09, description="Back-off of the pre-grasp pose along the approach axis (m)."
    )
    lift_height: float = Field(
        0.12, description="Lift of the grasped can above the grasp pose (m)."
    )
    min_lift_height: float = Field(
        0.08,
        description="A lower lift (m), planned when the second look moves the grasp and the full "
        ":attr:`lift_height` from there has no IK or is not clear.",
    )
    approach_steps: int = Field(
        6, description="Intermediate IK poses on the straight approach and on the lift."
    )
    n_yaw: int = Field(
        24, description="Approach headings sampled round the can for grasp candidates."
    )
    n_pitch: int = Field(
        4, description="Approach pitches sampled per heading for grasp candidates."
    )
    max_candidates: int = Field(
        96,
        description="Grasp candidates tried in order of preference (``ik`` and ``ik_oracle`` "
        "search the same set: they differ only in what they know of the scene).",
    )
    max_plans: int = Field(
        6,
        description="RRT-Connect queries before giving up (each tried candidate with valid IK "
        "costs one).",
    )
    # Within ``free_margin_near`` rad of the start or the pre-grasp (slow, settling) the checker's
    # own clearance applies.
    max_trajectory_seconds: float = Field(
        17.0,
        description="A grasp trajectory longer than this (s; Grasp-v0 ends after 20 s) does not "
        "end the search: the next candidates are planned too (up to ``max_plans``) "
        "and the shortest trajectory found is followed.",
    )
    free_margin: float = Field(
        0.02,
        description="Clearance (m) the free move (stow to pre-grasp, direct or RRT-Connect) keeps "
        "from the scene away from its ends: it runs at up to ``max_vel`` and the "
        "position loop lags behind its reference there, so a path that grazes an "
        "obstacle would touch it.",
    )
    free_margin_near: float = Field(
        0.15,
        description="Distance (rad) from the free move's ends within which the checker's own "
        "clearance applies.",
    )
    plan_time_limit: float = Field(
        10.0,
        description="Wall-clock backstop of one RRT-Connect query (s); :attr:`plan_max_checks` is "
        "the budget that gives the same plans on a loaded machine.",
    )
    plan_max_checks: int = Field(
        3000,
        description="RRT-Connect stops after this many validity checks (0: only the time limit).",
    )
    resolution: float = Field(
        0.02, description="Motion-check step (rad) of every path the arm follows."
    )
    coarse_resolution: float = Field(
        0.08,
        description="RRT-Connect and the simplifier check their tentative edges at this step; the "
        "final free path is then checked at :attr:`resolution` (a segment that fails "
        "is planned again): lazy motion checking, see "
        ":func:`~hybrid_nav.planning.motion.plan_rrt_connect`.",
    )
    planner_range: float = Field(
        0.0,
        description="RRT-Connect's extension step (rad); 0: OMPL's default (20 % of the space's "
        "extent, about 2.6 rad on the Panda). 1.5 halved RRT-Connect's checks, but its "
        "paths brushed the landmark's hood in 4 of 50 held-out episodes (grasp 92 %).",
    )
    simplify_steps: int = Field(
        4,
        description="Random shortcut attempts per simplification round (OMPL's reduceVertices and "
        "partialShortcutPath).",
    )
    simplify_rounds: int = Field(
        3,
        description="Most path simplification rounds (each of ``simplify_steps`` shortcut "
        "attempts).",
    )
    simplify_stretch: float = Field(
        1.2,
        description="Simplification rounds run only while the free path is longer than this times "
        "the straight joint distance: a long path costs execution time (the episode's "
        "400 steps).",
    )
    margin: float = Field(
        0.01,
        description="Not read: the collision checker keeps its own clearance (the field stays so "
        "scenarios setting it load).",
    )
    max_vel: float = Field(
        0.7,
        description="Joint speed bound of the free move (rad/s; the env's action range allows 1 "
        "rad/s).",
    )
    max_acc: float = Field(
        2.0, description="Joint acceleration bound of every timed segment (rad/s^2)."
    )
    approach_vel: float = Field(
        0.3, description="Joint speed bound of the straight approach and the lift (rad/s)."
    )
    settle_seconds: float = Field(
        0.4,
        description="Pause at the pre-grasp pose, so the tracking lag is gone before the approach.",
    )
    lookahead: int = Field(
        1,
        description="Command the reference this many samples ahead (compensates the position "
        "loop's lag).",
    )
    close_seconds: float = Field(
        0.6, description="Time the gripper is given to close at the grasp pose (s)."
    )
    hold_seconds: float = Field(
        1.4, description="Time the lifted can is held at the top before the grasp ends (s)."
    )
    ik_time_budget: float = Field(0.02, description="Wall-clock budget of one IK solve (s).")
    dense_retry: bool = Field(
        True,
        description="When no candidate gives a plan, try once more with twice the headings, two "
        "more pitches and four times the candidates.",
    )


@dataclass
class GraspPlan:
    """A planned grasp: reference joint positions and gripper commands at 20 Hz."""

    q_ref: np.ndarray
    gripper: np.ndarray
    """+1 open, -1 closed, per sample."""
    grasp_pose: np.ndarray
    candidate: int
    q_pregrasp: np.ndarray
    q_grasp: np.ndarray
    q_lift: np.ndarray
    approach_start: int = 0
    """Sample index where the straight approach from the pre-grasp pose begins."""
    close_start: int = 0
    """Sample index where the gripper starts closing (at the grasp pose)."""
    lift_start: int = 0
    """Sample index where the lift begins."""


@dataclass
class GraspStats:
    """What the eval reports: IK and planning effort of one episode's plan."""

    ik_solve_ms: list[float] = field(default_factory=list)
    ik_cpu_ms: list[float] = field(default_factory=list)
    """The same calls' CPU time (ms)."""
    ik_solved: list[bool] = field(default_factory=list)
    ik_kind: list[str] = field(default_factory=list)
    """Per IK call: ``pregrasp`` (a free solve with restarts) or ``cartesian`` (one step of a
    straight approach or lift, seeded by the previous solution)."""
    plan_kinds: list[str] = field(default_factory=list)
    """Per motion-planning query: ``direct`` (the straight joint path was free) or ``rrt``."""
    plan_seconds: float = 0.0
    """Planning wall time: RRT-Connect plus simplification, over all queries."""
    plan_cpu_seconds: float = 0.0
    """The same queries' CPU time (this thread's): unlike the wall time, a loaded machine does
    not inflate it."""
    rrt_seconds: float = 0.0
    simplify_seconds: float = 0.0
    total_seconds: float = 0.0
    """All of reset(): candidates, IK, checks and planning."""
    plan_checks: list[int] = field(default_factory=list)
    """Validity checks per motion-planning query (direct check, RRT-Connect, simplification,
    the final dense check)."""
    check_phases: dict[str, int] = field(default_factory=dict)
    """The queries' validity checks by phase: ``direct`` (the straight segment), ``rrt``,
    ``simplify`` and ``dense`` (the final check of a coarse plan)."""
    plan_query_seconds: list[float] = field(default_factory=list)
    """Per query: wall time (RRT-Connect plus simplification, or the direct check)."""
    plan_query_cpu_seconds: list[float] = field(default_factory=list)
    """Per query: the same in CPU time (failed queries included, unlike
    :attr:`plan_cpu_seconds`)."""
    dense_repairs: int = 0
    """Segments of coarse plans that failed the final dense check and were planned again on
    their own."""
    candidates_tried: int = 0
    plans_tried: int = 0
    collision_checks: int = 0
    message: str = ""

    def as_dict(self) -> dict[str, Any]:
        ms = np.asarray(self.ik_solve_ms, dtype=float)
        kinds = np.asarray(self.ik_kind)

        cpu = np.asarray(self.ik_cpu_ms, dtype=float)

        def median_of(kind: str, values: np.ndarray = ms) -> float:
            sel = values[kinds == kind] if len(kinds) == len(values) else values[:0]
            return float(np.median(sel)) if len(sel) else 0.0

        return {
            "ik_calls": len(self.ik_solve_ms),
            "ik_solve_rate": float(np.mean(self.ik_solved)) if self.ik_solved else 0.0,
            "median_ik_ms": float(np.median(ms)) if len(ms) else 0.0,
            "median_pregrasp_ik_ms": median_of("pregrasp"),
            "median_cartesian_ik_ms": median_of("cartesian"),
            "median_pregrasp_ik_cpu_ms": median_of("pregrasp", cpu),
            "median_cartesian_ik_cpu_ms": median_of("cartesian", cpu),
            "plans_direct": self.plan_kinds.count("direct"),
            "plans_rrt": self.plan_kinds.count("rrt"),
            "plan_seconds": self.plan_seconds,
            "plan_cpu_seconds": self.plan_cpu_seconds,
            "rrt_seconds": self.rrt_seconds,
            "simplify_seconds": self.simplify_seconds,
            "total_seconds": self.total_seconds,
            "plan_checks": list(self.plan_checks),
            "check_phases": dict(self.check_phases),
            "plan_query_seconds": list(self.plan_query_seconds),
            "plan_query_cpu_seconds": list(self.plan_query_cpu_seconds),
            "dense_repairs": self.dense_repairs,
            "candidates_tried": self.candidates_tried,
            "plans_tried": self.plans_tried,
            "collision_checks": self.collision_checks,
            "message": self.message,
        }


def can_in_arm_base(world) -> np.ndarray:
    """The can's centre in the arm base frame: ``R^T (p_can - t_base)``."""
    t, q = world.robot.arm_base_pose()
    return pose_from_pos_quat(t, q)[:3, :3].T @ (world.can_position() - t)


class GraspPlanner:
    """Plans :class:`GraspPlan` s for the docked robot (see the module docstring) around a can
    at a given position, collision-checked by ``checker`` (on the true world for ``ik_oracle``,
    on the perceived :class:`~hybrid_nav.sim.planning_scene.PlanningScene` for ``ik``)."""

    def __init__(
        self, kin: ArmKinematics, checker: ArmCollisionChecker, config: IKGraspConfig | None = None
    ) -> None:
        self.config = config or IKGraspConfig()
        self.kin = kin
        self.checker = checker
        self.seen: Any = None
        """Optional ``() -> bool`` asked of the free move's states away from its ends, after
        the checker has set the arm: whether the arm is where the camera has looked (the
        perceiving ``ik``: unseen space is not assumed free)."""

    # ----------------------------------------------------------------------------- IK
    def _ik(
        self,
        T: np.ndarray,
        seed: np.ndarray,
        rng: np.random.Generator,
        stats: GraspStats,
        max_restarts: int = 20,
        kind: str = "pregrasp",
    ) -> np.ndarray | None:
        res = self.kin.ik(
            T,
            q_seed=seed,
            rng=rng,
            time_budget=self.config.ik_time_budget,
            max_restarts=max_restarts,
        )
        stats.ik_solve_ms.append(res.seconds * 1e3)
        stats.ik_cpu_ms.append(res.cpu_seconds * 1e3)
        stats.ik_solved.append(bool(res.success))
        stats.ik_kind.append(kind)
        return res.q if res.success else None

    def _cartesian(
        self,
        T_from: np.ndarray,
        T_to: np.ndarray,
        q_from: np.ndarray,
        rng: np.random.Generator,
        stats: GraspStats,
    ) -> np.ndarray | None:
        """Joint way-points of a straight-line move (same orientation), each IK seeded by
        the previous solution; None when an IK fails or a joint jumps (a branch change)."""
        cfg = self.config
        qs = [q_from]
        for s in np.linspace(0.0, 1.0, cfg.approach_steps + 1)[1:]:
            T = T_to.copy()
            T[:3, 3] = (1 - s) * T_from[:3, 3] + s * T_to[:3, 3]
            q = self._ik(T, qs[-1], rng, stats, max_restarts=0, kind="cartesian")
            if q is None or np.max(np.abs(q - qs[-1])) > 0.35:
                return None
            qs.append(q)
        return np.array(qs)

    def _lift(
        self,
        T_grasp: np.ndarray,
        q_grasp: np.ndarray,
        rng: np.random.Generator,
        stats: GraspStats,
        lower: bool = False,
    ) -> np.ndarray | None:
        """Joint way-points of the straight lift from the grasp pose: :attr:`lift_height` up,
        or (``lower``), when that has no IK or is not clear, :attr:`min_lift_height` (still
        above the task's 5 cm); None when none works."""
        cfg = self.config
        heights = [cfg.lift_height]
        if lower and cfg.min_lift_height < cfg.lift_height:
            heights.append(cfg.min_lift_height)
        for height in heights:
            T_lift = T_grasp.copy()
            T_lift[2, 3] += height
            lift = self._cartesian(T_grasp, T_lift, q_grasp, rng, stats)
            if lift is not None and self.checker.path_is_valid(
                lift, cfg.resolution, can_margin=None
            ):
                return lift
        return None

    # ----------------------------------------------------------------------------- plan
    def plan(
        self,
        q_start: np.ndarray,
        can: np.ndarray,
        rng: np.random.Generator,
        stats: GraspStats,
        ik_seed: np.ndarray | None = None,
    ) -> GraspPlan | None:
        """Try candidates in order of preference around the can centre ``can`` (arm base
        frame); the first complete plan wins. Pre-grasp IK starts from ``ik_seed`` (default
        ``q_start``): the posture the solutions tend to keep."""
        seed = q_start if ik_seed is None else ik_seed
        cfg = self.config
        t0 = time.perf_counter()
        checker = self.checker
        checks0 = checker.stats.checks
        cands = grasp_candidates(
            can, CAN_RADIUS, CAN_HEIGHT, n_yaw=cfg.n_yaw, n_pitch=cfg.n_pitch, rng=rng
        )[: cfg.max_candidates]
        lower, upper = self.kin.lower, self.kin.upper
        result = None
        with checker.preserved_state():
            for k, T_grasp in enumerate(cands):
                if stats.plans_tried >= cfg.max_plans:
                    break
                stats.candidates_tried += 1
                approach = T_grasp[:3, 2]
                T_pre = T_grasp.copy()
                T_pre[:3, 3] -= cfg.pregrasp_distance * approach
                q_pre = self._ik(T_pre, seed, rng, stats)
                if q_pre is None or not checker.is_valid(q_pre):
                    continue
                approach_path = self._cartesian(T_pre, T_grasp, q_pre, rng, stats)
                if approach_path is None or not checker.path_is_valid(
                    approach_path, cfg.resolution, can_margin=None
                ):
                    continue
                lift_path = self._lift(T_grasp, approach_path[-1], rng, stats)
                if lift_path is None:
                    continue
                stats.plans_tried += 1
                res = plan_rrt_connect(
                    q_start,
                    q_pre,
                    lower,
                    upper,
                    self._free_validity(q_start, q_pre),
                    rng_seed=int(rng.integers(1, 2**31 - 1)),
                    time_limit=cfg.plan_time_limit,
                    resolution=cfg.resolution,
                    simplify_steps=cfg.simplify_steps,
                    coarse_resolution=cfg.coarse_resolution,
                    max_checks=cfg.plan_max_checks,
                    simplify_rounds=cfg.simplify_rounds,
                    stretch=cfg.simplify_stretch,
                    planner_range=cfg.planner_range,
                )
                stats.dense_repairs += int(res.info.get("dense_repairs", 0))
                stats.plan_checks.append(int(res.checks))
                for key in ("direct", "rrt", "simplify", "dense"):
                    stats.check_phases[key] = stats.check_phases.get(key, 0) + int(
                        res.info.get(f"checks_{key}", 0)
                    )
                stats.plan_query_seconds.append(res.total_seconds)
                stats.plan_query_cpu_seconds.append(float(res.info.get("cpu_s", 0.0)))
                stats.plan_kinds.append("direct" if res.message == "direct" else "rrt")
                stats.rrt_seconds += res.plan_seconds
                stats.simplify_seconds += res.simplify_seconds
                stats.plan_seconds += res.total_seconds
                stats.plan_cpu_seconds += float(res.info.get("cpu_s", 0.0))
                if not res.success:
                    stats.message = res.message
                    continue
                timed = self._trajectory(res.path, approach_path, lift_path, T_grasp, k)
                if result is None or len(timed.q_ref) < len(result.q_ref):
                    result = timed
                if len(timed.q_ref) * CONTROL_DT <= cfg.max_trajectory_seconds:
                    break
                stats.message = "trajectory longer than max_trajectory_seconds"
        stats.collision_checks += checker.stats.checks - checks0
        stats.total_seconds += time.perf_counter() - t0
        if result is None and not stats.message:
            stats.message = "no candidate with a valid IK solution"
        return result

    def plan_with_retry(
        self,
        q_start: np.ndarray,
        can: np.ndarray,
        rng: np.random.Generator,
        stats: GraspStats,
        ik_seed: np.ndarray | None = None,
    ) -> GraspPlan | None:
        """:meth:`plan`, then (``dense_retry``) once more over a denser candidate set: twice
        the headings, two more pitches, four times the candidates and twice the plans."""
        plan = self.plan(q_start, can, rng, stats, ik_seed=ik_seed)
        if plan is None and self.config.dense_retry:
            cfg = self.config
            dense = cfg.replace(
                n_yaw=2 * cfg.n_yaw,
                n_pitch=cfg.n_pitch + 2,
                max_candidates=4 * cfg.max_candidates,
                max_plans=2 * cfg.max_plans,
            )
            planner = GraspPlanner(self.kin, self.checker, dense)
            planner.seen = self.seen
            plan = planner.plan(q_start, can, rng, stats, ik_seed=ik_seed)
        return plan

    def _free_validity(self, q_start: np.ndarray, q_goal: np.ndarray) -> Any:
        """The free move's validity: :attr:`IKGraspConfig.free_margin` of clearance, except
        near its ends (see there)."""
        cfg, checker = self.config, self.checker
        q_start, q_goal = np.asarray(q_start, float).copy(), np.asarray(q_goal, float).copy()
        margin = cfg.free_margin

        def valid(q: np.ndarray) -> bool:
            near = min(np.linalg.norm(q - q_start), np.linalg.norm(q - q_goal))
            if near < cfg.free_margin_near or margin <= checker.margin:
                return checker.is_valid(q)
            base = checker.margin
            checker.margin = margin
            try:
                return checker.is_valid(q) and (self.seen is None or self.seen())
            finally:
                checker.margin = base

        return valid

    def _trajectory(
        self,
        free_path: np.ndarray,
        approach: np.ndarray,
        lift: np.ndarray,
        T_grasp: np.ndarray,
        k: int,
    ) -> GraspPlan:
        cfg = self.config
        seg_move = time_parameterise(free_path, cfg.max_vel, cfg.max_acc, CONTROL_DT)
        # follow the IK way-points (a Cartesian straight line), one trapezoid overall
        seg_in = _retime(approach, cfg.approach_vel, cfg.max_acc)
        seg_up = _retime(lift, cfg.approach_vel, cfg.max_acc)
        n_settle = int(round(cfg.settle_seconds / CONTROL_DT))
        n_close = int(round(cfg.close_seconds / CONTROL_DT))
        n_hold = int(round(cfg.hold_seconds / CONTROL_DT))
        q_pre, q_grasp, q_lift = approach[0], approach[-1], lift[-1]
        parts = [
            seg_move,
            np.repeat(q_pre[None], n_settle, axis=0),
            seg_in[1:],
            np.repeat(q_grasp[None], n_close, axis=0),
            seg_up[1:],
            np.repeat(q_lift[None], n_hold, axis=0),
        ]
        grip = [
            np.ones(len(seg_move) + n_settle),
            np.ones(len(seg_in) - 1),
            -np.ones(n_close),
            -np.ones(len(seg_up) - 1),
            -np.ones(n_hold),
        ]
        approach_start = len(seg_move) + n_settle
        close_start = approach_start + len(seg_in) - 1
        return GraspPlan(
            np.concatenate(parts),
            np.concatenate(grip),
            T_grasp,
            k,
            free_path[-1],
            q_grasp,
            q_lift,
            approach_start,
            close_start,
            close_start + n_close,
        )

    def replan_approach(
        self, plan: GraspPlan, shift: np.ndarray, rng: np.random.Generator, stats: GraspStats
    ) -> GraspPlan | None:
        """The plan's approach, close, lift and hold again from its pre-grasp configuration,
        to the grasp pose moved by ``shift`` (arm base frame, m): first the straight approach
        from the planned pre-grasp pose; when that has no IK or is not clear, a short straight
        move of the pre-grasp pose by ``shift`` and the approach from there (the approach axis
        kept). None when neither works."""
        cfg, checker = self.config, self.checker
        T_grasp = plan.grasp_pose.copy()
        T_grasp[:3, 3] += shift
        T_pre0 = plan.grasp_pose.copy()
        T_pre0[:3, 3] -= cfg.pregrasp_distance * T_pre0[:3, 2]
        with checker.preserved_state():
            for moved in (False, True):
                T_pre, q_pre = T_pre0, plan.q_pregrasp
                free = plan.q_pregrasp[None]
                if moved:
                    T_pre = T_pre0.copy()
                    T_pre[:3, 3] += shift
                    step = self._cartesian(T_pre0, T_pre, plan.q_pregrasp, rng, stats)
                    if step is None or not checker.path_is_valid(step, cfg.resolution):
                        continue
                    free, q_pre = step, step[-1]
                approach = self._cartesian(T_pre, T_grasp, q_pre, rng, stats)
                if approach is None or not checker.path_is_valid(
                    approach, cfg.resolution, can_margin=None
                ):
                    continue
                lift = self._lift(T_grasp, approach[-1], rng, stats, lower=True)
                if lift is None:
                    continue
                return self._trajectory(free, approach, lift, T_grasp, plan.candidate)
        return None


def _retime(waypoints: np.ndarray, max_vel: float, max_acc: float) -> np.ndarray:
    """Samples along a polyline with one trapezoidal profile over its whole arc length
    (no stops at the intermediate IK way-points), every :data:`CONTROL_DT`."""
    waypoints = np.asarray(waypoints, dtype=float)
    seg = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(arc[-1])
    if total < 1e-9:
        return waypoints[:1].copy()
    # a single straight "segment" in the arc parameter, then map arc -> polyline
    s = time_parameterise(np.array([[0.0], [total]]), max_vel, max_acc, CONTROL_DT)[:, 0]
    return np.stack([np.interp(s, arc, waypoints[:, j]) for j in range(waypoints.shape[1])], axis=1)


class IKGraspOracle(Controller):
    """Classical grasp by IK and RRT-Connect, planned at reset on the simulator's TRUE can pose
    and TRUE scene (privileged: a baseline for comparison, see ``ik`` for the perceiving one).

    ``stats`` (a :class:`GraspStats`, also ``stats.as_dict()``) records ``ik_solve_ms``,
    ``ik_solved`` and ``plan_seconds`` for the eval.
    """

    Params = config_params(IKGraspConfig)
    """A scenario may set any :class:`IKGraspConfig` field: ``grasp: {name: ik, n_yaw: 8}``."""
    privileged = True

    def __init__(self, config: IKGraspConfig | None = None, **overrides: Any) -> None:
        cfg = config or IKGraspConfig()
        for key, val in overrides.items():
            if not hasattr(cfg, key):
                raise ValueError(f"unknown ik grasp parameter '{key}'")
            setattr(cfg, key, val)
        self.config = cfg
        self.plan: GraspPlan | None = None
        self.stats = GraspStats()
        self._k = 0
        self._failure: str | None = None

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        world = context.world
        if world is None:
            raise ValueError(f"the {self.name} grasp controller needs context.world")
        self.stats = GraspStats()
        self._k = 0
        planner = GraspPlanner(
            arm_kinematics(world.robot.urdf_path), shared_checker(world), self.config
        )
        self.plan = planner.plan_with_retry(
            world.robot.arm_q(), can_in_arm_base(world), context.rng, self.stats, ik_seed=ARM_STOW
        )
        self._failure = None if self.plan is not None else NO_GRASP_PLAN

    def _follow(self, q: np.ndarray) -> np.ndarray:
        """The joint-delta action towards the plan's reference (one sample per call)."""
        assert self.plan is not None
        n = len(self.plan.q_ref)
        k = min(self._k, n - 1)
        self._k += 1
        q_cmd = self.plan.q_ref[min(k + self.config.lookahead, n - 1)]
        dq = (q_cmd - q) / JOINT_STEP
        return np.concatenate([np.clip(dq, -1.0, 1.0), [self.plan.gripper[k]]]).astype(np.float32)

    def act(self, obs: Any) -> np.ndarray:
        q = np.asarray(obs, dtype=float)[:7]
        if self.plan is None:
            return np.concatenate([np.zeros(7), [1.0]]).astype(np.float32)
        return self._follow(q)

    @property
    def done(self) -> bool:
        return self.plan is None or self._k >= len(self.plan.q_ref)

    @property
    def failure(self) -> str | None:
        return self._failure


class PerceivingGraspConfig(IKGraspConfig):
    """The ``ik`` grasp's parameters: the oracle's, plus how it looks and closes."""

    look_position: tuple[float, float, float] = Field(
        (0.25, 0.0, 0.65),
        description="Where the wrist camera looks from (arm base frame, m): about 0.5 m above the "
        "table top of a docked robot.",
    )
    look_pitch_deg: float = Field(
        25.0,
        description="The view is tilted this much forward from straight down, so the table's far "
        "half is in view too (what the arm reaches over must have been seen).",
    )
    look_vel: float = Field(
        0.8, description="Joint speed bound of the move to the look pose (rad/s)."
    )
    look_settle_seconds: float = Field(
        0.3, description="Pause at the look pose before the depth image is taken (s)."
    )
    look_again: bool = Field(
        True,
        description="Look again from the pre-grasp pose (the can close, ahead along the approach) "
        "and move the grasp by the correction when it exceeds ``look_again_min_m``.",
    )
    look_again_min_m: float = Field(
        0.002, description="Smallest correction (m) of the second look that moves the grasp."
    )
    look_again_max_m: float = Field(
        0.02,
        description="A larger correction is distrusted (a wrong point set): the first estimate "
        "stands, unless the fit is tight (``look_again_fit_rms_m``) and the correction "
        "below ``look_again_far_m``.",
    )
    look_again_far_m: float = Field(
        0.04,
        description="Largest correction of the second look ever followed (m): the docked base "
        "shifts by up to a few centimetres as the arm moves.",
    )
    look_again_fit_rms_m: float = Field(
        0.002,
        description="A correction beyond ``look_again_max_m`` is followed when the refined "
        "circle fits the can's side points within this RMS (m).",
    )
    stall_m: float = Field(
        0.0005,
        description="Gripper feedback: the opening (m) changing less than this in a control period "
        "counts as stalled; after ``stall_periods`` stalled periods the grasp lifts.",
    )
    stall_periods: int = Field(
        3, description="Stalled control periods of the gripper after which the grasp lifts."
    )
    closed_by_m: float = Field(
        0.005,
        description="...counted only once the fingers have closed at least this much (they are "
        "moving).",
    )
    occlusion_tolerance_m: float = Field(
        0.01,
        description="The free move keeps the arm out of the space the look's depth image did not "
        "see (behind a seen surface, e.g. inside the thickness of a wall seen from "
        "one side): a point of the hand, wrist or fingers more than this behind the "
        "depth the image measured along its ray is unseen (0 or less: no test).",
    )


@lru_cache(maxsize=2)
def planning_scene(geometry: Any) -> Any:
    """One :class:`~hybrid_nav.sim.planning_scene.PlanningScene` per robot geometry and
    process (building its robot and self-collision pairs costs ~0.1 s)."""
    # in the call: the controller's globals lead to no Robot (honest sensing, tests/sim/test_honest)
    from hybrid_nav.sim.planning_scene import PlanningScene

    return PlanningScene(geometry, CAN_RADIUS, CAN_HEIGHT)


def wrist_depth_frame(context: ControlContext) -> Any:
    """A wrist-camera depth frame, from the robot's sensor facade (``context.sensors``)."""
    return context.sensors.wrist_depth()


class IKGraspController(IKGraspOracle):
    """The classical grasp on what the robot sees (``ik``): move the wrist camera to a look
    pose, perceive the table, the can and the objects beside it in the depth image
    (:func:`~hybrid_nav.perception.tabletop.perceive_tabletop`), plan the grasp (IK +
    RRT-Connect) in a planning scene built from that perception, follow it, and close on
    gripper feedback (lift as soon as the fingers stall on the can).

    Unseen space is not assumed free: away from its ends the free move keeps the hand inside
    the look's field of view and the forearm, hand and fingers out of what the depth image did
    not see behind a seen surface (:func:`unoccluded`). A second look from the pre-grasp pose
    moves the grasp onto the refined can (:meth:`GraspPlanner.replan_approach`).

    ``perceived_can`` is the can centre it planned on (arm base frame), for the error figure.
    """

    Params = config_params(PerceivingGraspConfig)
    privileged = False
    config: PerceivingGraspConfig

    def __init__(self, config: PerceivingGraspConfig | None = None, **overrides: Any) -> None:
        super().__init__(config or PerceivingGraspConfig(), **overrides)
        self.perceived_can: np.ndarray | None = None
        self.first_look_can: np.ndarray | None = None
        self.scene: Any = None

    def reset(self, context: ControlContext) -> None:
        Controller.reset(self, context)
        self.stats = GraspStats()
        self.plan = None
        self.perceived_can = self.first_look_can = None
        self._failure = None
        self._stage = "look"
        self.look_again_points = 0
        self.look_again_rms: float | None = None
        self._look: LookStage | None = None
        self._k = 0
        self._last_opening: float | None = None
        self._opening_at_close = np.inf
        self._stalled = 0

    def _look_stage(self) -> LookStage:
        """The shared look (:class:`~hybrid_nav.sensing.grasp.LookStage`) with this
        controller's look pose and speeds."""
        cfg = self.config
        look = LookConfig(
            cfg.look_position,
            cfg.look_pitch_deg,
            cfg.look_vel,
            cfg.max_acc,
            cfg.look_settle_seconds,
            cfg.lookahead,
        )
        urdf = planning_scene(robot_geometry(self.context)).robot.urdf_path
        return LookStage(arm_kinematics(urdf), self.context.rng, look)

    def _perceive_and_plan(self, q: np.ndarray) -> None:
        seen, frame = perceive_with_frame(self.context.sensors)
        if seen.can is None:
            self._failure = NO_GRASP_PLAN
            self.stats.message = "no can in the wrist camera's view"
            return
        self.perceived_can = self.first_look_can = seen.can
        scene = planning_scene(robot_geometry(self.context))
        scene.update(seen)
        self.scene = seen
        planner = GraspPlanner(arm_kinematics(scene.robot.urdf_path), scene.checker, self.config)
        in_view = scene.within_view(view_planes(frame))
        planner.seen = in_view
        if self.config.occlusion_tolerance_m > 0:
            unhidden = unoccluded(scene.robot, frame, self.config.occlusion_tolerance_m)
            planner.seen = lambda: in_view() and unhidden()
        self._planner = planner
        # pre-grasp IK seeded from the stowed posture (elbow up), as the oracle's
        self.plan = planner.plan_with_retry(
            q, seen.can, self.context.rng, self.stats, ik_seed=ARM_STOW
        )
        if self.plan is None:
            self._failure = NO_GRASP_PLAN

    def act(self, obs: Any) -> np.ndarray:
        o = np.asarray(obs, dtype=float)
        q, opening = o[:7], float(o[7])
        hold = np.concatenate([np.zeros(7), [1.0]]).astype(np.float32)
        if self._failure is not None:
            return hold
        if self._stage == "look":
            if self._look is None:
                self._look = self._look_stage()
            action = self._look.action(q)
            if action is not None:
                return action
            self._perceive_and_plan(q)
            self._stage, self._k = "grasp", 0
            if self.plan is None:
                return hold
        assert self.plan is not None
        if self._stage == "grasp" and self._k == self.plan.approach_start:
            self._stage = "approach"
            if self.config.look_again:
                self._look_again()
        self._close_on_feedback(opening)
        return self._follow(q)

    def _look_again(self) -> None:
        """The second look (at the pre-grasp pose, settled): refine the can, re-plan the
        straight approach onto the correction."""
        assert self.perceived_can is not None and self.plan is not None  # the approach stage
        frame = wrist_depth_frame(self.context)
        refined, n = refine_can(
            frame.depth, frame.focal_px, frame.T_base_cam, self.perceived_can, self.scene.table_z
        )
        self.look_again_points = n
        if refined is None:
            return
        shift = refined - self.perceived_can
        shift[2] = 0.0
        cfg, size = self.config, float(np.linalg.norm(shift))
        if size <= cfg.look_again_min_m or size >= cfg.look_again_far_m:
            return
        if size >= cfg.look_again_max_m:
            rms = _circle_fit_rms(frame, refined, self.scene.table_z)
            self.look_again_rms = rms
            if not rms < cfg.look_again_fit_rms_m:
                return
        new = self._planner.replan_approach(self.plan, shift, self.context.rng, self.stats)
        if new is not None:
            self.perceived_can = refined
            # from the planned pre-grasp pose straight on; else first the short pre-grasp move
            same = np.allclose(new.q_pregrasp, self.plan.q_pregrasp)
            self.plan, self._k = new, new.approach_start if same else 0

    def _close_on_feedback(self, opening: float) -> None:
        """While closing, skip to the lift once the fingers have stalled (on the can)."""
        plan = self.plan
        assert plan is not None  # called once the grasp is planned
        k = self._k
        closing = plan.close_start <= k < plan.lift_start
        if k == plan.close_start:
            self._opening_at_close = opening
        moved = closing and opening < self._opening_at_close - self.config.closed_by_m
        if (
            moved
            and self._last_opening is not None
            and abs(opening - self._last_opening) < self.config.stall_m
        ):
            self._stalled += 1
            if self._stalled >= self.config.stall_periods:
                self._k = plan.lift_start
        elif not closing:
            self._stalled = 0
        self._last_opening = opening

    @property
    def done(self) -> bool:
        if self._failure is not None:
            return True
        return self.plan is not None and self._k >= len(self.plan.q_ref)


def _circle_fit_rms(
    frame: Any, centre: np.ndarray, table_z: float, window_m: float = 0.06
) -> float:
    """RMS (m) of the can's side points (within ``window_m`` of ``centre``, between the table
    and 1 cm below the can's top, so not its top disc) from a circle of the can's radius about
    ``centre``; inf with fewer than 30 points."""
    cfg = TabletopConfig()
    pts = back_project(frame.depth, frame.focal_px, frame.T_base_cam, cfg.max_range_m)
    near = (
        (np.linalg.norm(pts[:, :2] - centre[:2], axis=1) < window_m)
        & (pts[:, 2] > table_z + cfg.min_object_height_m)
        & (pts[:, 2] < table_z + cfg.can_height_m - 0.01)
    )
    if np.count_nonzero(near) < 30:
        return float("inf")
    resid = np.linalg.norm(pts[near, :2] - centre[:2], axis=1) - cfg.can_radius_m
    return float(np.sqrt(np.mean(resid**2)))


def unoccluded(robot: Any, frame: Any, tolerance: float, ahead: float = 0.05) -> Any:
    """``() -> bool``: whether the arm of ``robot`` (a planning scene's, as its checker last set
    it) is where the depth image ``frame`` (a wrist-camera look, ``T_base_cam`` in the arm base
    frame) has seen free space: no sample point of the forearm, hand and fingers (their link
    origins and the corners of their bounding boxes) that projects into the image more than
    ``ahead`` (m) in front of the camera lies more than ``tolerance`` (m) behind the depth the
    pixel measured. Space behind a seen surface (a wall's thickness, what an object hides) is
    not assumed free; pixels with no return (nothing within range) are free along the ray."""
    import pybullet as p

    names = ("panda_link5", "panda_link6", "panda_link7")
    links = [robot.link_index[n] for n in names] + [
        robot.hand_link,
        *robot.finger_links,
        robot.grasp_link,
    ]
    boxed = links[:-1]
    T_wb = pose_from_pos_quat(*robot.arm_base_pose())
    T_cw = np.linalg.inv(T_wb @ np.asarray(frame.T_base_cam, dtype=float))
    R, t = T_cw[:3, :3], T_cw[:3, 3]
    depth = np.asarray(frame.depth, dtype=float)
    depth = np.where(np.isfinite(depth), depth, 0.0)  # no return: free along the ray
    h, w = depth.shape
    f = float(frame.focal_px)
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float)[
        None
    ]
    body, client = robot.body, robot.client
    lim = np.array([w, h])

    def seen() -> bool:
        states = p.getLinkStates(body, links, computeForwardKinematics=True, physicsClientId=client)
        boxes = np.array([p.getAABB(body, lk, physicsClientId=client) for lk in boxed])
        lo, span = boxes[:, :1], boxes[:, 1:] - boxes[:, :1]
        pw = np.concatenate([[st[4] for st in states], (lo + corners * span).reshape(-1, 3)])
        pc = pw @ R.T + t
        pc = pc[pc[:, 2] > ahead]
        uv = np.floor(f * pc[:, :2] / pc[:, 2:] + lim / 2).astype(int)
        inside = np.all((uv >= 0) & (uv < lim), axis=1)
        d = depth[uv[inside, 1], uv[inside, 0]]
        return not bool(np.any((d > 0) & (pc[inside, 2] > d + tolerance)))

    return seen


def robot_geometry(context: ControlContext) -> Any:
    """The robot's own dimensions (its self-model), from its sensor facade."""
    return context.sensors.geometry
