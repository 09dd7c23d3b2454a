"""Gymnasium tasks for the arm phases: ``reach`` and ``grasp`` (robot docked at the table).

Laid out as panda-gym does (Gallouedec et al. 2021, "panda-gym: Open-source goal-conditioned
environments for robotic learning"): a simulation wrapper (:class:`DockedArm`, over the
:class:`~hybrid_nav.sim.world.World` the behaviour tree drives), the robot's action and
observation (joint-delta control, in :class:`DockedArm`), and the task (:class:`ReachTask`,
:class:`GraspTask`: goal, reward, success) kept apart; the environments only compose them.
Every position is in the arm base frame ``panda_link0`` (x forward over the table, z up).
Both envs expose the world as ``env.unwrapped.world`` for controllers that plan in it.

Reach (``hybrid_nav/Reach-v0``), goal-conditioned for HER:
    Start: the arm in :data:`ARM_READY` above the table edge; the can set aside.
    Observation (dict): ``observation`` = q (7), ee position (3), ee velocity (3, finite
    difference over a control step); ``achieved_goal`` = ee position (3); ``desired_goal`` =
    a point sampled uniformly in :data:`REACH_GOAL_BOX` (above the table, within reach).
    Action: Box(-1, 1, (7,)): joint position deltas, x 0.05 rad, from the measured q.
    Control at 20 Hz (6 physics steps of 1/120 s).
    Reward: sparse ``-1`` / ``0`` with a 5 mm tolerance (``reward_type='sparse'``), or
    ``-distance`` (``'dense'``). Success (``info['is_success']``, terminates): within 5 mm.
    Truncation: 100 steps.

Grasp (``hybrid_nav/Grasp-v0``):
    Start: the arm stowed (:data:`~hybrid_nav.sim.robot.ARM_STOW`), gripper open, the can at
    ``world.random_can_offset(rng)`` on the table.
    Observation: Box float32 (19,), see :data:`GRASP_OBS_LAYOUT`: q (7), gripper opening
    (1, both fingers, 0..0.08 m), ee position (3), can position (3), can minus ee (3), can
    lift height (1, bottom above the table top, m), fingers touching the can (1, 0..2).
    Action: Box(-1, 1, (8,)): 7 joint deltas (x 0.05 rad) + gripper (> 0 open, <= 0 close).
    Control at 20 Hz.
    Reward (dense, shaped as reach-then-lift rewards are, e.g. seed 004 eq. 4.3/4.4):
    ``r = -||p_can - p_ee|| + 0.25 * contacts + 5 * clip(lift / 0.05, 0, 1)``.
    Success (terminates): the can lifted >= 5 cm and held there for 1 s of simulated time.
    Truncation: 400 steps (20 s).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hybrid_nav.planning.kinematics import pose_from_pos_quat
from hybrid_nav.scenario import WorldSpec
from hybrid_nav.sim.collision import WorldSnapshot, shared_checker
from hybrid_nav.sim.robot import ARM_STOW, FINGER_CLOSED, FINGER_OPEN
from hybrid_nav.sim.world import World

CONTROL_HZ = 20.0
JOINT_STEP = 0.05
"""Radians per unit action (panda-gym's joint control scale)."""
ARM_READY = np.array([0.0, -0.35, 0.0, -2.3, 0.0, 1.95, 0.785])
"""Reach start: hand above the table's front edge, pointing down."""
REACH_GOAL_BOX = (np.array([0.30, -0.20, 0.22]), np.array([0.55, 0.20, 0.45]))
"""Reach goals (arm base frame, m): above the table top (z = 0.14 in this frame)."""
REACH_TOLERANCE = 0.005
REACH_CAN_OFFSET = (0.45, 0.33)
"""Where the can stands during Reach: beside the landmark, out of the way."""
LIFT_SUCCESS = 0.05
HOLD_SECONDS = 1.0
GRASP_OBS_LAYOUT: dict[str, slice] = {
    "q": slice(0, 7),
    "gripper": slice(7, 8),
    "ee": slice(8, 11),
    "can": slice(11, 14),
    "can_minus_ee": slice(14, 17),
    "lift": slice(17, 18),
    "contacts": slice(18, 19),
}
GRASP_OBS_DIM = 19


# ----------------------------------------------------------------------------------- sim + robot
class DockedArm:
    """The world with the robot docked at the table, seen from the arm base.

    Owns one :class:`World`; converts between world and arm-base frames and applies the
    joint-delta action.
    """

    def __init__(self, spec: WorldSpec | None = None, gui: bool = False) -> None:
        self.world = World(spec or WorldSpec(), gui=gui)
        self.robot = self.world.robot
        self.physics_steps = int(round(self.world.config.physics_hz / CONTROL_HZ))
        self._q_target = ARM_STOW.copy()
        # The planner's collision checker adds a body: build it before the snapshot.
        self.checker = shared_checker(self.world)
        r = self.robot
        r.reset_pose(*self.world.table.docked_pose(r.geometry.base_length / 2), arm=ARM_STOW)
        self.world.place_can()
        self.world.step(12)
        self._snapshot = WorldSnapshot(self.world)

    def reset(self, arm: np.ndarray, can_offset: tuple[float, float]) -> None:
        """Dock the robot, set the arm to ``arm`` (gripper open), place the can, settle.

        Starts from the snapshot taken at construction, so that equal arguments give
        bit-for-bit equal episodes (contact caches included).
        """
        w, r = self.world, self.robot
        self._snapshot.restore()
        r.reset_pose(*w.table.docked_pose(r.geometry.base_length / 2), arm=arm)
        w.place_can(can_offset)
        self._q_target = np.asarray(arm, dtype=float).copy()
        w.step(12)  # let the can settle on the table (0.1 s)
        w.reset_clock()
        base_p, base_q = r.arm_base_pose()
        self._base_p = base_p
        self._base_R = pose_from_pos_quat(base_p, base_q)[:3, :3]

    def to_base(self, p_world: np.ndarray) -> np.ndarray:
        """A world point in the arm base frame: ``R^T (p - t)``."""
        return self._base_R.T @ (np.asarray(p_world, dtype=float) - self._base_p)

    def ee_position(self) -> np.ndarray:
        return self.to_base(self.robot.link_pose(self.robot.grasp_link)[0])

    def can_position(self) -> np.ndarray:
        return self.to_base(self.world.can_position())

    def apply(self, joint_action: np.ndarray, gripper: float | None = None) -> None:
        """Joint targets ``q + 0.05 * a`` (clipped to the limits), gripper, then one control
        period of physics."""
        r = self.robot
        a = np.clip(np.asarray(joint_action, dtype=float), -1.0, 1.0)
        q = r.arm_q()
        self._q_target = np.clip(q + JOINT_STEP * a, r.arm_lower, r.arm_upper)
        r.set_arm_targets(self._q_target)
        if gripper is not None:
            r.set_gripper(FINGER_OPEN if gripper > 0 else FINGER_CLOSED)
        self.world.step(self.physics_steps)

    def close(self) -> None:
        self.world.close()


# ----------------------------------------------------------------------------------- tasks
@dataclass
class ReachTask:
    """Reach a sampled point with the grasp target (sparse or dense reward)."""

    reward_type: str = "sparse"
    tolerance: float = REACH_TOLERANCE
    goal_low: np.ndarray | None = None
    goal_high: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.reward_type not in ("sparse", "dense"):
            raise ValueError(f"reward_type must be 'sparse' or 'dense', not {self.reward_type!r}")
        lo, hi = REACH_GOAL_BOX
        self.goal_low = lo.copy() if self.goal_low is None else np.asarray(self.goal_low)
        self.goal_high = hi.copy() if self.goal_high is None else np.asarray(self.goal_high)

    def sample_goal(self, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(self.goal_low, self.goal_high)

    def is_success(self, achieved: np.ndarray, desired: np.ndarray) -> np.ndarray:
        d = np.linalg.norm(np.asarray(achieved) - np.asarray(desired), axis=-1)
        return d < self.tolerance

    def compute_reward(self, achieved: np.ndarray, desired: np.ndarray,
                       info: Any = None) -> np.ndarray | float:
        """Vectorised over leading axes (HER relabels batches): -1/0 or -distance."""
        d = np.linalg.norm(np.asarray(achieved) - np.asarray(desired), axis=-1)
        if self.reward_type == "sparse":
            r = -(d >= self.tolerance).astype(np.float32)
        else:
            r = -d.astype(np.float32)
        return r if np.ndim(r) else float(r)


@dataclass
class GraspTask:
    """Lift the can >= 5 cm and hold it 1 s; dense shaped reward."""

    lift_success: float = LIFT_SUCCESS
    hold_seconds: float = HOLD_SECONDS
    contact_weight: float = 0.25
    lift_weight: float = 5.0

    def reward(self, ee: np.ndarray, can: np.ndarray, lift: float, contacts: int) -> float:
        """``-||p_can - p_ee|| + w_c * contacts + w_l * clip(lift / lift_success, 0, 1)``."""
        d = float(np.linalg.norm(can - ee))
        lifted = float(np.clip(lift / self.lift_success, 0.0, 1.0))
        return -d + self.contact_weight * contacts + self.lift_weight * lifted


# ----------------------------------------------------------------------------------- envs
class ReachEnv(gym.Env):
    """``hybrid_nav/Reach-v0``: see the module docstring."""

    metadata = {"render_modes": [], "render_fps": CONTROL_HZ}

    def __init__(self, reward_type: str = "sparse", max_steps: int = 100,
                 world_spec: WorldSpec | None = None) -> None:
        self.sim = DockedArm(world_spec)
        self.task = ReachTask(reward_type)
        self.max_steps = int(max_steps)
        lim = 10.0
        self.observation_space = spaces.Dict({
            "observation": spaces.Box(-lim, lim, (13,), np.float32),
            "achieved_goal": spaces.Box(-lim, lim, (3,), np.float32),
            "desired_goal": spaces.Box(-lim, lim, (3,), np.float32),
        })
        self.action_space = spaces.Box(-1.0, 1.0, (7,), np.float32)
        self.goal = np.zeros(3)
        self._steps = 0
        self._ee_prev = np.zeros(3)

    @property
    def world(self) -> World:
        return self.sim.world

    def _obs(self, ee: np.ndarray, vel: np.ndarray) -> dict[str, np.ndarray]:
        q = self.sim.robot.arm_q()
        return {
            "observation": np.concatenate([q, ee, vel]).astype(np.float32),
            "achieved_goal": ee.astype(np.float32),
            "desired_goal": self.goal.astype(np.float32),
        }

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict]:
        super().reset(seed=seed)
        self.sim.reset(ARM_READY, REACH_CAN_OFFSET)
        self.goal = self.task.sample_goal(self.np_random)
        self._steps = 0
        ee = self.sim.ee_position()
        self._ee_prev = ee
        return self._obs(ee, np.zeros(3)), {"is_success": False}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        self.sim.apply(action)
        self._steps += 1
        ee = self.sim.ee_position()
        vel = (ee - self._ee_prev) * CONTROL_HZ
        self._ee_prev = ee
        obs = self._obs(ee, vel)
        success = bool(self.task.is_success(ee, self.goal))
        info = {"is_success": success}
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
        truncated = self._steps >= self.max_steps
        return obs, reward, success, truncated, info

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                       info: Any = None) -> np.ndarray | float:
        return self.task.compute_reward(achieved_goal, desired_goal, info)

    def close(self) -> None:
        self.sim.close()


class GraspEnv(gym.Env):
    """``hybrid_nav/Grasp-v0``: see the module docstring."""

    metadata = {"render_modes": [], "render_fps": CONTROL_HZ}

    def __init__(self, max_steps: int = 400, world_spec: WorldSpec | None = None) -> None:
        self.sim = DockedArm(world_spec)
        self.task = GraspTask()
        self.max_steps = int(max_steps)
        self.observation_space = spaces.Box(-10.0, 10.0, (GRASP_OBS_DIM,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (8,), np.float32)
        self._steps = 0
        self._held_steps = 0
        self.hold_steps = int(round(self.task.hold_seconds * CONTROL_HZ))
        self.can_offset: tuple[float, float] = (0.15, 0.0)

    @property
    def world(self) -> World:
        return self.sim.world

    def _measure(self) -> tuple[np.ndarray, dict[str, float]]:
        s = self.sim
        q = s.robot.arm_q()
        ee = s.ee_position()
        can = s.can_position()
        lift = self.world.can_lift_height()
        contacts = s.robot.finger_contacts(self.world.bodies.can)
        obs = np.concatenate([q, [s.robot.gripper_opening()], ee, can, can - ee, [lift],
                              [contacts]]).astype(np.float32)
        return obs, {"ee": ee, "can": can, "lift": lift, "contacts": contacts}

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        offset = (options or {}).get("can_offset")
        if offset is None:
            offset = self.world.random_can_offset(self.np_random)
        self.can_offset = (float(offset[0]), float(offset[1]))
        self.sim.reset(ARM_STOW, self.can_offset)
        self._steps = 0
        self._held_steps = 0
        obs, m = self._measure()
        return obs, {"is_success": False, "lift": m["lift"], "can_offset": self.can_offset}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        a = np.asarray(action, dtype=float)
        self.sim.apply(a[:7], float(a[7]))
        self._steps += 1
        obs, m = self._measure()
        lifted = m["lift"] >= self.task.lift_success
        self._held_steps = self._held_steps + 1 if lifted else 0
        success = self._held_steps >= self.hold_steps
        reward = self.task.reward(m["ee"], m["can"], m["lift"], int(m["contacts"]))
        info = {"is_success": bool(success), "lift": float(m["lift"]),
                "contacts": int(m["contacts"]), "held_seconds": self._held_steps / CONTROL_HZ}
        truncated = self._steps >= self.max_steps and not success
        return obs, float(reward), bool(success), bool(truncated), info

    def close(self) -> None:
        self.sim.close()


REACH_ID = "hybrid_nav/Reach-v0"
GRASP_ID = "hybrid_nav/Grasp-v0"


def register_arm_envs() -> None:
    """Register ``hybrid_nav/Reach-v0`` and ``hybrid_nav/Grasp-v0`` (idempotent)."""
    if REACH_ID not in gym.registry:
        gym.register(REACH_ID, entry_point="hybrid_nav.tasks.arm:ReachEnv", max_episode_steps=None)
    if GRASP_ID not in gym.registry:
        gym.register(GRASP_ID, entry_point="hybrid_nav.tasks.arm:GraspEnv", max_episode_steps=None)
