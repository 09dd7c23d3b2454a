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

Grasp (``hybrid_nav/Grasp-v0``), with honest observations:
    Start (``start='look'``, default): the arm at the wrist camera's look pose
    (:func:`~hybrid_nav.sensing.grasp.default_look_configuration`, the pose ``ik`` and the
    learned grasp controllers look from), gripper open, the can at
    ``world.random_can_offset(rng)``; the wrist depth camera looks once
    (:func:`~hybrid_nav.sensing.grasp.perceive`, through the robot's sensor facade) and
    the perceived can centre is what the observation holds (``refresh_every=N`` looks again
    every N steps, keeping the estimate when the can is not found). ``start='stow'``: the arm
    stowed and no look (for controllers that look themselves, e.g. ``ik``; ``can.seen = 0``).
    Observation: Box float32 (20,), :data:`hybrid_nav.sensing.phases.GRASP_LAYOUT`
    (``env.obs_layout``),
    encoded by :data:`hybrid_nav.sensing.phases.GRASP` exactly as the tree encodes it: q (7),
    gripper width (1), finger motor forces / 20 N (2), ee by forward kinematics (3), perceived
    can (3), can minus ee (3), can seen (1). No ground truth.
    Action: Box(-1, 1, (8,)): 7 joint deltas (x 0.05 rad) + gripper (> 0 open, <= 0 close).
    Control at ``control_hz`` (20 Hz: the thesis's 50 ms steps); ``max_steps`` (400; the
    thesis: 250).
    Reward: ``reward`` names an entry of :data:`GRASP_REWARDS` or is a callable
    ``reward(obs, action, info) -> float`` (the thesis's (4.3)/(4.4) plug in here); default
    ``'shaped'``: ``r = -||p_can - p_ee|| + 0.25 * contacts + 5 * clip(lift / 0.05, 0, 1)`` on
    ground truth (rewards may use it; the actor never sees it).
    Privileged state for a critic: ``info['privileged']`` (true can and ee positions in the arm
    base frame, lift height, finger contacts with the can) -- the actor's observation has none.
    Success: ``info['touch_success']`` (the thesis's: every finger pad touches the can) and
    ``info['lift_success']`` (the tree's: lifted >= 5 cm and held 1 s of simulated time);
    ``success='lift'`` (default) or ``'touch'`` picks which one is ``info['is_success']`` and
    terminates. ``fail_on_surface=True``: the hand or a finger touching the table or the floor
    ends the episode with reward ``surface_reward`` (-1, the thesis) and
    ``info['surface_contact']``.
    Truncation: ``max_steps``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from hybrid_nav.planning.kinematics import pose_from_pos_quat
from hybrid_nav.scenario import ScenarioError, WorldSpec
from hybrid_nav.sensing.grasp import default_look_configuration, perceive
from hybrid_nav.sensing.phases import GRASP, reach_spaces
from hybrid_nav.sim.arm_contacts import bodies_touched
from hybrid_nav.sim.collision import WorldSnapshot, shared_checker
from hybrid_nav.sim.robot import ARM_STOW, FINGER_CLOSED, FINGER_OPEN
from hybrid_nav.sim.sensors import sensor_facade
from hybrid_nav.sim.world import World
from hybrid_nav.tasks.rendering import ArmRenderMixin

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
GRASP_OBS_DIM = len(GRASP.obs_layout)


# ----------------------------------------------------------------------------------- sim + robot
class DockedArm:
    """The world with the robot docked at the table, seen from the arm base.

    Owns one :class:`World`; converts between world and arm-base frames and applies the
    joint-delta action.
    """

    def __init__(
        self, spec: WorldSpec | None = None, gui: bool = False, control_hz: float = CONTROL_HZ
    ) -> None:
        self.world = World(spec or WorldSpec(), gui=gui)
        self.robot = self.world.robot
        self.physics_steps = max(1, int(round(self.world.config.physics_hz / control_hz)))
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
        assert self.goal_low is not None and self.goal_high is not None  # set by __post_init__
        return rng.uniform(self.goal_low, self.goal_high)

    def is_success(self, achieved: np.ndarray, desired: np.ndarray) -> np.ndarray:
        d = np.linalg.norm(np.asarray(achieved) - np.asarray(desired), axis=-1)
        return d < self.tolerance

    def compute_reward(
        self, achieved: np.ndarray, desired: np.ndarray, info: Any = None
    ) -> np.ndarray | float:
        """Vectorised over leading axes (HER relabels batches): -1/0 or -distance."""
        d = np.linalg.norm(np.asarray(achieved) - np.asarray(desired), axis=-1)
        if self.reward_type == "sparse":
            r = -(d >= self.tolerance).astype(np.float32)
        else:
            r = -d.astype(np.float32)
        return r if np.ndim(r) else float(r)


@dataclass
class GraspTask:
    """Lift the can >= 5 cm and hold it 1 s (the tree's success), or touch it with every finger
    pad (the thesis's); the default dense shaped reward."""

    lift_success: float = LIFT_SUCCESS
    hold_seconds: float = HOLD_SECONDS
    contact_weight: float = 0.25
    lift_weight: float = 5.0

    def reward(self, ee: np.ndarray, can: np.ndarray, lift: float, contacts: int) -> float:
        """``-||p_can - p_ee|| + w_c * contacts + w_l * clip(lift / lift_success, 0, 1)``."""
        d = float(np.linalg.norm(can - ee))
        lifted = float(np.clip(lift / self.lift_success, 0.0, 1.0))
        return -d + self.contact_weight * contacts + self.lift_weight * lifted


GraspReward = Callable[[np.ndarray, np.ndarray, dict], float]
"""``reward(obs, action, info) -> float``: ``info`` holds ``privileged`` (ground truth: ``can``,
``ee``, ``lift``, ``contacts``), ``touch_success``, ``lift_success``, ``held_seconds``,
``surface_contact`` and ``steps``."""


def shaped_grasp_reward(obs: np.ndarray, action: np.ndarray, info: dict) -> float:
    """The default: :meth:`GraspTask.reward` on the privileged state."""
    g = info["privileged"]
    return GraspTask().reward(g["ee"], g["can"], g["lift"], int(g["contacts"]))


GRASP_REWARDS: dict[str, GraspReward] = {"shaped": shaped_grasp_reward}
"""Grasp-v0's rewards by name (``gym.make('hybrid_nav/Grasp-v0', reward=NAME)``); a learner adds
its own with :func:`register_grasp_reward` (e.g. the thesis's (4.3) and (4.4))."""


def register_grasp_reward(name: str, fn: GraspReward) -> None:
    """Make ``fn`` available as ``GraspEnv(reward=name)``."""
    GRASP_REWARDS[name] = fn


def grasp_proprioception(robot: Any) -> np.ndarray:
    """What the tree hands a grasp controller each control period (the robot's own sensors):
    q (7), gripper width (1), finger motor forces in N (2)."""
    g = robot.gripper()
    return np.concatenate([robot.sensors.arm_q(), [g.width], g.forces]).astype(np.float32)


def grasp_observation(world: Any) -> np.ndarray:
    """The tree's grasp observation (``runner.grasp_adapter.grasp_observation`` calls this):
    :func:`grasp_proprioception`. Grasp controllers add what they perceived themselves (a
    learned one encodes with :data:`~hybrid_nav.sensing.phases.GRASP`, as Grasp-v0 does)."""
    return grasp_proprioception(world.robot)


# ----------------------------------------------------------------------------------- envs
class ReachEnv(ArmRenderMixin, gym.Env):
    """``hybrid_nav/Reach-v0``: see the module docstring."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": CONTROL_HZ}

    def __init__(
        self,
        reward_type: str = "sparse",
        max_steps: int = 100,
        world_spec: WorldSpec | None = None,
        render_mode: str | None = None,
        render_camera: str = "scene",
        render_size: tuple[int, int] | None = None,
    ) -> None:
        self._init_render(render_mode, render_camera, render_size)
        self.sim = DockedArm(world_spec)
        self.task = ReachTask(reward_type)
        self.max_steps = int(max_steps)
        self.observation_space, self.action_space = reach_spaces()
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

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict]:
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

    def compute_reward(
        self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any = None
    ) -> np.ndarray | float:
        return self.task.compute_reward(achieved_goal, desired_goal, info)

    def close(self) -> None:
        self.sim.close()


class GraspEnv(ArmRenderMixin, gym.Env):
    """``hybrid_nav/Grasp-v0``: see the module docstring."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": CONTROL_HZ}

    def __init__(
        self,
        max_steps: int = 400,
        world_spec: WorldSpec | None = None,
        start: str = "look",
        success: str = "lift",
        reward: str | GraspReward = "shaped",
        fail_on_surface: bool = False,
        surface_reward: float = -1.0,
        refresh_every: int = 0,
        control_hz: float = CONTROL_HZ,
        render_mode: str | None = None,
        render_camera: str = "scene",
        render_size: tuple[int, int] | None = None,
    ) -> None:
        self._init_render(render_mode, render_camera, render_size)
        if start not in ("look", "stow"):
            raise ValueError(f"start must be 'look' or 'stow', not {start!r}")
        if success not in ("lift", "touch"):
            raise ValueError(f"success must be 'lift' or 'touch', not {success!r}")
        if not callable(reward) and reward not in GRASP_REWARDS:
            raise ValueError(
                f"unknown grasp reward {reward!r}; expected a callable or one of "
                f"{', '.join(sorted(GRASP_REWARDS))}"
            )
        self.sim = DockedArm(world_spec, control_hz=control_hz)
        self.task = GraspTask()
        self.spec_phase = GRASP
        self.obs_layout = list(GRASP.obs_layout)
        self.max_steps = int(max_steps)
        self.start, self.success_kind = start, success
        self.reward_fn: GraspReward = reward if callable(reward) else GRASP_REWARDS[reward]
        self.fail_on_surface, self.surface_reward = bool(fail_on_surface), float(surface_reward)
        self.refresh_every = int(refresh_every)
        self.control_hz = float(control_hz)
        self.observation_space = GRASP.observation_space()
        self.action_space = GRASP.action_space()
        self.sensors = sensor_facade(self.sim.robot)
        """The robot's sensor facade: the wrist camera and the gripper are read through it."""
        self._urdf = self.sim.robot.urdf_path
        self._steps = 0
        self._held_steps = 0
        self.hold_steps = int(round(self.task.hold_seconds * self.control_hz))
        self.can_offset: tuple[float, float] = (0.15, 0.0)
        self.perceived_can: np.ndarray | None = None
        r, w = self.sim.robot, self.world
        self._surface_links = [r.hand_link, *r.finger_links]
        self._surfaces = [w.bodies.table, w.bodies.floor]

    @property
    def world(self) -> World:
        return self.sim.world

    def _look(self) -> None:
        """The wrist depth camera looks (from wherever the hand is); a can found replaces the
        estimate, a miss keeps it."""
        seen = perceive(self.sensors)
        if seen.can is not None:
            self.perceived_can = np.asarray(seen.can, dtype=float)

    def _obs(self) -> np.ndarray:
        g = self.sensors.gripper()
        return GRASP.encode(self.sensors.arm_q(), g, self.perceived_can, self._urdf)

    def _privileged(self) -> dict[str, Any]:
        """Ground truth for rewards, a privileged critic and scoring (never the actor)."""
        s = self.sim
        return {
            "can": s.can_position(),
            "ee": s.ee_position(),
            "lift": self.world.can_lift_height(),
            "contacts": int(s.robot.finger_contacts(self.world.bodies.can)),
        }

    def _start_arm(self) -> np.ndarray:
        """The arm's configuration at reset: the look pose, or stowed (``start='stow'``)."""
        return default_look_configuration(self._urdf) if self.start == "look" else ARM_STOW

    def _begin(self, options: dict[str, Any]) -> None:
        """After the world's reset: what the robot knows of the can at the start (one look
        with ``start='look'``)."""
        self.perceived_can = None
        if self.start == "look":
            self._look()

    def _apply(self, a: np.ndarray) -> None:
        """One control period of the clipped action ``a`` (7 joint deltas, gripper)."""
        self.sim.apply(a[:7], float(a[7]))

    def _surface_contact(self) -> bool:
        return bool(bodies_touched(self.sim.robot, self._surface_links, self._surfaces))

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        offset = (options or {}).get("can_offset")
        if offset is None:
            offset = self.world.random_can_offset(self.np_random)
        self.can_offset = (float(offset[0]), float(offset[1]))
        self.sim.reset(self._start_arm(), self.can_offset)
        self._begin(options or {})
        self._steps = 0
        self._held_steps = 0
        priv = self._privileged()
        return self._obs(), {
            "is_success": False,
            "touch_success": False,
            "lift_success": False,
            "lift": priv["lift"],
            "can_offset": self.can_offset,
            "privileged": priv,
            "perceived_can": self.perceived_can,
        }

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        a = GRASP.clip_action(action)
        self._apply(a)
        self._steps += 1
        if self.refresh_every > 0 and self._steps % self.refresh_every == 0:
            self._look()
        obs = self._obs()
        priv = self._privileged()
        lifted = priv["lift"] >= self.task.lift_success
        self._held_steps = self._held_steps + 1 if lifted else 0
        touch = priv["contacts"] >= len(self.sim.robot.finger_links)
        lift_ok = self._held_steps >= self.hold_steps
        surface = self.fail_on_surface and self._surface_contact()
        success = (touch if self.success_kind == "touch" else lift_ok) and not surface
        info = {
            "is_success": bool(success),
            "touch_success": bool(touch),
            "lift_success": bool(lift_ok),
            "lift": float(priv["lift"]),
            "contacts": priv["contacts"],
            "held_seconds": self._held_steps / self.control_hz,
            "surface_contact": bool(surface),
            "steps": self._steps,
            "privileged": priv,
        }
        reward = self.surface_reward if surface else float(self.reward_fn(obs, a, info))
        terminated = bool(success or surface)
        truncated = self._steps >= self.max_steps and not terminated
        return obs, float(reward), terminated, bool(truncated), info

    def close(self) -> None:
        self.sim.close()


# ----------------------------------------------------------------------------------- clutter
DOCKED_ARM_BASE = (-0.20, 0.0)
"""Where the docked arm's base stands in the table frame (behind the front edge, lateral; m):
0.20 m in front of the table's front edge, on its centre line (a test measures it)."""


STOW_KEEP_OUT = (0.07, 0.12)
"""The stowed hand hangs over the table's front edge: nothing taller than
:data:`STOW_CLEAR_HEIGHT` may stand within this far behind the edge and this far either side
of the centre line (m; the fingertips are 0.28 m above the table there)."""
STOW_CLEAR_HEIGHT = 0.26


def blocking_layout(
    spec: WorldSpec,
    rng: np.random.Generator,
    gap: tuple[float, float] = (0.04, 0.08),
    can_box: tuple[tuple[float, float], tuple[float, float]] = ((0.10, 0.22), (-0.12, 0.12)),
    others_back: float = 0.42,
    others_lat: float = 0.19,
    others_clear: float = 0.08,
    along: str = "front",
    tries: int = 500,
) -> tuple[WorldSpec, tuple[float, float]]:
    """A world like ``spec`` with its clutter re-placed around a sampled can so that the arm's
    way in is blocked: ``clutter[0]`` (the blocker) stands in front of the can (towards the
    table's front edge, where the docked arm reaches in from), ``gap`` metres clear of it,
    with a lateral jitter of up to half its width, and clear of the stowed hand
    (:data:`STOW_KEEP_OUT`); every other object on the table top in front of and under the
    landmark's hood (``others_back`` behind the front edge, ``others_lat`` either side),
    ``others_clear`` clear of the can (beside and behind it, not crowding it), 2 cm clear of
    each other and, like the blocker, of the stowed hand. The can is within reach
    (``can_box``: behind the front edge, lateral). Validated as a scenario would be (on the
    table, no overlap). Returns the world and the can offset."""
    if not spec.clutter:
        raise ValueError("blocking_layout needs a world with clutter")
    t = spec.table
    depth, width = float(t.size[0]), float(t.size[1])
    r_can = 0.03
    for _ in range(tries):
        can = np.array([rng.uniform(*can_box[0]), rng.uniform(*can_box[1])])
        first = spec.clutter[0]
        d0, w0 = first.footprint()
        u = np.array([1.0, 0.0])
        if along == "line":  # from the arm base to the can
            u = can - np.asarray(DOCKED_ARM_BASE)
            u /= np.linalg.norm(u)
        n = np.array([-u[1], u[0]])
        reach = r_can + float(rng.uniform(*gap)) + 0.5 * float(np.hypot(d0 * u[0], w0 * u[1]))
        centre = can - reach * u + float(rng.uniform(-0.5, 0.5)) * w0 * n
        if (
            first.size[2] > STOW_CLEAR_HEIGHT
            and centre[0] - d0 / 2 < STOW_KEEP_OUT[0]
            and abs(centre[1]) - w0 / 2 < STOW_KEEP_OUT[1]
        ):
            continue  # it would stand where the stowed hand hangs over the table
        placed = [(centre, (d0, w0))]
        ok = True
        for item in spec.clutter[1:]:
            d, w = item.footprint()
            for _ in range(100):
                lat = min(others_lat, width / 2) - w / 2
                c = np.array(
                    [
                        rng.uniform(d / 2 + 0.01, min(others_back, depth) - d / 2),
                        rng.uniform(-lat, lat),
                    ]
                )
                clear_can = (
                    abs(c[0] - can[0]) > d / 2 + r_can + others_clear
                    or abs(c[1] - can[1]) > w / 2 + r_can + others_clear
                )
                clear = all(
                    abs(c[0] - q[0]) > (d + s[0]) / 2 + 0.02
                    or abs(c[1] - q[1]) > (w + s[1]) / 2 + 0.02
                    for q, s in placed
                )
                stow_free = (
                    item.size[2] <= STOW_CLEAR_HEIGHT
                    or c[0] - d / 2 >= STOW_KEEP_OUT[0]
                    or abs(c[1]) - w / 2 >= STOW_KEEP_OUT[1]
                )
                if clear_can and clear and stow_free:
                    placed.append((c, (d, w)))
                    break
            else:
                ok = False
                break
        if not ok:
            continue
        data = spec.model_dump()
        data["can"] = {"offset": [float(can[0]), float(can[1])]}
        for item, (c, _) in zip(data["clutter"], placed, strict=True):
            item["offset"] = [float(c[0]), float(c[1])]
        try:
            world = WorldSpec.model_validate(data)
        except (ScenarioError, ValueError):
            continue
        return world, (float(can[0]), float(can[1]))
    raise ValueError("could not place the clutter around the can (table too small?)")


REACH_ID = "hybrid_nav/Reach-v0"
GRASP_ID = "hybrid_nav/Grasp-v0"


def register_arm_envs() -> None:
    """Register ``hybrid_nav/Reach-v0`` and ``hybrid_nav/Grasp-v0`` (idempotent)."""
    if REACH_ID not in gym.registry:
        gym.register(REACH_ID, entry_point="hybrid_nav.tasks.arm:ReachEnv", max_episode_steps=None)
    if GRASP_ID not in gym.registry:
        gym.register(GRASP_ID, entry_point="hybrid_nav.tasks.arm:GraspEnv", max_episode_steps=None)
