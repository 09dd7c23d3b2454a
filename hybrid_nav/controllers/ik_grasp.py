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

from hybrid_nav.controllers.base import ControlContext, Controller, register
from hybrid_nav.planning.kinematics import (
    ArmKinematics,
    ArmSpec,
    grasp_candidates,
    pose_from_pos_quat,
)
from hybrid_nav.planning.motion import plan_rrt_connect, time_parameterise
from hybrid_nav.sim.collision import ArmCollisionChecker, shared_checker
from hybrid_nav.sim.world import CAN_HEIGHT, CAN_RADIUS

NO_GRASP_PLAN = "NO_GRASP_PLAN"
CONTROL_DT = 0.05
"""Control period of the arm envs (20 Hz)."""
JOINT_STEP = 0.05
"""Radians per unit action in the arm envs."""


@dataclass
class IKGraspConfig:
    """Parameters of the ``ik`` grasp."""

    pregrasp_distance: float = 0.09
    """Back-off of the pre-grasp pose along the approach axis (m)."""
    lift_height: float = 0.12
    approach_steps: int = 6
    """Intermediate IK poses on the straight approach and on the lift."""
    n_yaw: int = 16
    n_pitch: int = 3
    max_candidates: int = 48
    max_plans: int = 6
    """RRT-Connect queries before giving up (each tried candidate with valid IK costs one)."""
    plan_time_limit: float = 0.5
    resolution: float = 0.02
    simplify_steps: int = 20
    margin: float = 0.01
    max_vel: float = 0.7
    """Joint speed bound of the free move (rad/s; the env's action range allows 1 rad/s)."""
    max_acc: float = 2.0
    approach_vel: float = 0.3
    settle_seconds: float = 0.4
    """Pause at the pre-grasp pose, so the tracking lag is gone before the approach."""
    lookahead: int = 1
    """Command the reference this many samples ahead (compensates the position loop's lag)."""
    close_seconds: float = 0.6
    hold_seconds: float = 1.4
    ik_time_budget: float = 0.02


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


@dataclass
class GraspStats:
    """What the eval reports: IK and planning effort of one episode's plan."""

    ik_solve_ms: list[float] = field(default_factory=list)
    ik_solved: list[bool] = field(default_factory=list)
    plan_seconds: float = 0.0
    """Planning wall time: RRT-Connect plus simplification, over all queries."""
    rrt_seconds: float = 0.0
    simplify_seconds: float = 0.0
    total_seconds: float = 0.0
    """All of reset(): candidates, IK, checks and planning."""
    candidates_tried: int = 0
    plans_tried: int = 0
    collision_checks: int = 0
    message: str = ""

    def as_dict(self) -> dict[str, Any]:
        ms = np.asarray(self.ik_solve_ms, dtype=float)
        return {
            "ik_calls": len(self.ik_solve_ms),
            "ik_solve_rate": float(np.mean(self.ik_solved)) if self.ik_solved else 0.0,
            "median_ik_ms": float(np.median(ms)) if len(ms) else 0.0,
            "plan_seconds": self.plan_seconds,
            "rrt_seconds": self.rrt_seconds,
            "simplify_seconds": self.simplify_seconds,
            "total_seconds": self.total_seconds,
            "candidates_tried": self.candidates_tried,
            "plans_tried": self.plans_tried,
            "collision_checks": self.collision_checks,
            "message": self.message,
        }


@lru_cache(maxsize=4)
def arm_kinematics(urdf_path: str) -> ArmKinematics:
    """One :class:`ArmKinematics` per URDF (the seed cache costs a few milliseconds)."""
    return ArmKinematics(ArmSpec(urdf_path))


def can_in_arm_base(world) -> np.ndarray:
    """The can's centre in the arm base frame: ``R^T (p_can - t_base)``."""
    t, q = world.robot.arm_base_pose()
    return pose_from_pos_quat(t, q)[:3, :3].T @ (world.can_position() - t)


class GraspPlanner:
    """Plans :class:`GraspPlan` s for the docked robot (see the module docstring)."""

    def __init__(self, world, config: IKGraspConfig | None = None,
                 checker: ArmCollisionChecker | None = None) -> None:
        self.world = world
        self.config = config or IKGraspConfig()
        self.kin = arm_kinematics(world.robot.urdf_path)
        self.checker = checker or shared_checker(world)

    # ----------------------------------------------------------------------------- IK
    def _ik(self, T: np.ndarray, seed: np.ndarray, rng: np.random.Generator,
            stats: GraspStats, max_restarts: int = 20) -> np.ndarray | None:
        res = self.kin.ik(T, q_seed=seed, rng=rng, time_budget=self.config.ik_time_budget,
                          max_restarts=max_restarts)
        stats.ik_solve_ms.append(res.seconds * 1e3)
        stats.ik_solved.append(bool(res.success))
        return res.q if res.success else None

    def _cartesian(self, T_from: np.ndarray, T_to: np.ndarray, q_from: np.ndarray,
                   rng: np.random.Generator, stats: GraspStats) -> np.ndarray | None:
        """Joint way-points of a straight-line move (same orientation), each IK seeded by
        the previous solution; None when an IK fails or a joint jumps (a branch change)."""
        cfg = self.config
        qs = [q_from]
        for s in np.linspace(0.0, 1.0, cfg.approach_steps + 1)[1:]:
            T = T_to.copy()
            T[:3, 3] = (1 - s) * T_from[:3, 3] + s * T_to[:3, 3]
            q = self._ik(T, qs[-1], rng, stats, max_restarts=0)
            if q is None or np.max(np.abs(q - qs[-1])) > 0.35:
                return None
            qs.append(q)
        return np.array(qs)

    # ----------------------------------------------------------------------------- plan
    def plan(self, q_start: np.ndarray, rng: np.random.Generator,
             stats: GraspStats) -> GraspPlan | None:
        """Try candidates in order of preference; the first complete plan wins."""
        cfg = self.config
        t0 = time.perf_counter()
        checker = self.checker
        checks0 = checker.stats.checks
        can = can_in_arm_base(self.world)
        cands = grasp_candidates(can, CAN_RADIUS, CAN_HEIGHT, n_yaw=cfg.n_yaw,
                                 n_pitch=cfg.n_pitch, rng=rng)[: cfg.max_candidates]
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
                q_pre = self._ik(T_pre, q_start, rng, stats)
                if q_pre is None or not checker.is_valid(q_pre):
                    continue
                approach_path = self._cartesian(T_pre, T_grasp, q_pre, rng, stats)
                if approach_path is None or not checker.path_is_valid(
                        approach_path, cfg.resolution, can_margin=None):
                    continue
                q_grasp = approach_path[-1]
                T_lift = T_grasp.copy()
                T_lift[2, 3] += cfg.lift_height
                lift_path = self._cartesian(T_grasp, T_lift, q_grasp, rng, stats)
                if lift_path is None or not checker.path_is_valid(
                        lift_path, cfg.resolution, can_margin=None):
                    continue
                stats.plans_tried += 1
                res = plan_rrt_connect(
                    q_start, q_pre, lower, upper, checker.is_valid,
                    rng_seed=int(rng.integers(1, 2**31 - 1)), time_limit=cfg.plan_time_limit,
                    resolution=cfg.resolution, simplify_steps=cfg.simplify_steps)
                stats.rrt_seconds += res.plan_seconds
                stats.simplify_seconds += res.simplify_seconds
                stats.plan_seconds += res.total_seconds
                if not res.success:
                    stats.message = res.message
                    continue
                result = self._trajectory(res.path, approach_path, lift_path, T_grasp, k)
                break
        stats.collision_checks += checker.stats.checks - checks0
        stats.total_seconds += time.perf_counter() - t0
        if result is None and not stats.message:
            stats.message = "no candidate with a valid IK solution"
        return result

    def _trajectory(self, free_path: np.ndarray, approach: np.ndarray, lift: np.ndarray,
                    T_grasp: np.ndarray, k: int) -> GraspPlan:
        cfg = self.config
        seg_move = time_parameterise(free_path, cfg.max_vel, cfg.max_acc, CONTROL_DT)
        # follow the IK way-points (a Cartesian straight line), one trapezoid overall
        seg_in = _retime(approach, cfg.approach_vel, cfg.max_acc)
        seg_up = _retime(lift, cfg.approach_vel, cfg.max_acc)
        n_settle = int(round(cfg.settle_seconds / CONTROL_DT))
        n_close = int(round(cfg.close_seconds / CONTROL_DT))
        n_hold = int(round(cfg.hold_seconds / CONTROL_DT))
        q_pre, q_grasp, q_lift = approach[0], approach[-1], lift[-1]
        parts = [seg_move, np.repeat(q_pre[None], n_settle, axis=0), seg_in[1:],
                 np.repeat(q_grasp[None], n_close, axis=0), seg_up[1:],
                 np.repeat(q_lift[None], n_hold, axis=0)]
        grip = [np.ones(len(seg_move) + n_settle), np.ones(len(seg_in) - 1), -np.ones(n_close),
                -np.ones(len(seg_up) - 1), -np.ones(n_hold)]
        return GraspPlan(np.concatenate(parts), np.concatenate(grip), T_grasp, k,
                         free_path[-1], q_grasp, q_lift)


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
    return np.stack([np.interp(s, arc, waypoints[:, j]) for j in range(waypoints.shape[1])],
                    axis=1)


@register("grasp", "ik")
class IKGraspController(Controller):
    """Classical grasp by IK and RRT-Connect, planned at reset (see the module docstring).

    Privileged until can perception lands (#9): it plans on the can's true pose and
    collision-checks against the world's bodies, so it is handed the world
    (``privileged = True``). The same planner is registered as ``ik_oracle``, the name it keeps
    once ``ik`` perceives the can.

    ``stats`` (a :class:`GraspStats`, also ``stats.as_dict()``) records ``ik_solve_ms``,
    ``ik_solved`` and ``plan_seconds`` for the eval.
    """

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

    privileged = True
    """Privileged until can perception lands (#9): reads the can's true pose and the world."""

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        world = context.world
        if world is None:
            raise ValueError(f"the {self.name} grasp controller is privileged and needs "
                             "context.world")
        self.stats = GraspStats()
        self._k = 0
        planner = GraspPlanner(world, self.config)
        self.plan = planner.plan(world.robot.arm_q(), context.rng, self.stats)
        self._failure = None if self.plan is not None else NO_GRASP_PLAN

    def act(self, obs: Any) -> np.ndarray:
        q = np.asarray(obs, dtype=float)[:7]
        if self.plan is None:
            return np.concatenate([np.zeros(7), [1.0]]).astype(np.float32)
        n = len(self.plan.q_ref)
        k = min(self._k, n - 1)
        self._k += 1
        q_cmd = self.plan.q_ref[min(k + self.config.lookahead, n - 1)]
        dq = (q_cmd - q) / JOINT_STEP
        return np.concatenate([np.clip(dq, -1.0, 1.0), [self.plan.gripper[k]]]).astype(
            np.float32)

    @property
    def done(self) -> bool:
        return self.plan is None or self._k >= len(self.plan.q_ref)

    @property
    def failure(self) -> str | None:
        return self._failure


@register("grasp", "ik_oracle")
class IKGraspOracle(IKGraspController):
    """The ``ik`` grasp planned on the can's true pose and the world: a privileged baseline."""

    privileged = True
