"""Seed 003's (Merva 2020) goal-conditioned arm tasks, on the docked Panda: Reach and Push with an
absolute end-effector target action, solved by inverse kinematics each step.

Both follow the thesis's set-up (spec G.5, G.6) with the Panda standing in for the KUKA KR 6:

``hybrid_nav/ReachEE-v0`` (the ``reach`` task of the ``sac_her`` learner), spec G.5:
    Action: Box(-1, 1, (3,)), an absolute gripper target mapped affinely (eq. 47's form) onto
    :data:`REACH_ACTION_BOX`; the fixed downward orientation and the target go to the project's
    damped-least-squares IK (:class:`~hybrid_nav.planning.kinematics.ArmKinematics`, the
    TRAC-IK stand-in), seeded with the fixed rest pose, so one target is one joint
    configuration whatever the path; the joint targets go to the position servo with a joint
    speed cap (:data:`REACH_MAX_JOINT_VELOCITY`, the role of the thesis's Joint Trajectory
    Controller's limits) and are held for :data:`HOLD_STEPS_REACH` = 24 physics steps of
    1/120 s (200 ms), then on while the arm still moves, up to 1 s: the state is recorded with
    the arm at rest at the waypoint (the thesis holds them 30 ms, see below).
    Why not 30 ms: the arm does not get there in 30 ms, and the absolute action then acts like
    a saturated velocity command. Held until the arm rests, the action is the target, as in the
    thesis's set-up, and the pose is a Markov state (docs/tasks.md has the measurements).
    Observation (dict): ``observation`` (7) = ee position (3), ee quaternion (4, x y z w);
    ``achieved_goal`` = ee position; ``desired_goal`` = a point uniform in
    :data:`~hybrid_nav.tasks.arm.REACH_GOAL_BOX`. All in the arm base frame. The thesis's state
    (10) also holds "goal minus gripper": it is left out because HER relabels only the goal, so
    a goal-relative entry inside ``observation`` would describe the old goal in 4 of 5 stored
    transitions (the policy sees ee and goal, and the difference is one linear layer away).
    No velocity: held 200 ms the arm ends a step (nearly) at rest, so the pose is the state.
    Reward (45): 0 within 5 mm (Euclidean [D]), else -1. ``info['is_success']``: within 5 mm now.
    Episodes: 50 steps, never terminated early (done only at 50 steps, [D] G.5).

``hybrid_nav/Push-v0`` (task ``push``), spec G.6:
    A 4 cm cube (:class:`~hybrid_nav.sim.pushing.MarkedCube`) on the table with an ArUco marker on
    every face; the gripper closed is the "one finger". Action: Box(-1, 1, (3,)) mapped onto
    :data:`PUSH_ACTION_BOX` (above the table top), IK as for Reach (seeded with the start
    pose), held :data:`HOLD_STEPS_PUSH` = 24 physics steps (200 ms; the thesis's 40 ms is too
    short for the speed-capped arm to get to its target, as in Reach).
    Observation (dict): ``observation`` (26) = ee position (3), ee quaternion (4), cube position
    (3), cube quaternion (4), cube minus ee (3), cube linear velocity (3), cube angular velocity
    (3), ee linear velocity (3); velocities are finite differences of consecutive poses over a
    step. The cube's pose is NOT read from the simulator: a fixed calibrated camera beside the
    table renders an RGB image each step and :class:`~hybrid_nav.perception.aruco.
    ArucoCubeEstimator` recovers the pose from the marker (the last estimate is kept while the
    marker is hidden). ``achieved_goal`` = the estimated cube position; ``desired_goal`` = a
    point on the table.
    Reward (45): 0 within 1 cm of the goal, else -1, from the achieved goal (the estimate, as on
    the real robot). ``info['is_success']`` is scored on the true cube position (ground truth
    for scoring only); ``info['pose_error']`` = |estimate - truth| (m), for the report.
    Starts and goals in small ranges (:data:`PUSH_CUBE_RANGE`, :data:`PUSH_GOAL_RANGE`): "the
    agent could not learn if the space of initial positions was too large" (§5.5).
    Episodes: 50 steps.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from pydantic import Field

from hybrid_nav.config import Config
from hybrid_nav.errors import ConfigError
from hybrid_nav.perception.aruco import ArucoCubeEstimator, CameraModel, quat_from_matrix
from hybrid_nav.planning.kinematics import ArmKinematics, ArmSpec, pose_from_pos_quat
from hybrid_nav.scenario import WorldSpec
from hybrid_nav.sim.collision import WorldSnapshot
from hybrid_nav.sim.pushing import CUBE_SIZE, FixedCamera, MarkedCube
from hybrid_nav.sim.robot import FINGER_CLOSED
from hybrid_nav.tasks.arm import ARM_READY, REACH_CAN_OFFSET, DockedArm, ReachTask
from hybrid_nav.tasks.rendering import ArmRenderMixin

TABLE_TOP_Z = 0.14
"""Table top in the arm base frame (m)."""
REACH_MAX_JOINT_VELOCITY = 1.0
"""rad/s cap of the joint motors in Reach ([D]): uncapped, the 12 N m wrist joints overshoot a
jump of the target and ring for about a second."""
REACH_ACTION_BOX = (np.array([0.25, -0.25, 0.17]), np.array([0.60, 0.25, 0.50]))
"""The workspace cuboid of the Reach action (eq. 46-47's role; [D] scaled to the Panda's reach,
a little larger than the goal box so every goal lies strictly inside)."""
PUSH_ACTION_BOX = (
    np.array([0.27, -0.15, TABLE_TOP_Z + 0.012]),
    np.array([0.57, 0.15, TABLE_TOP_Z + 0.08]),
)
"""Push action cuboid (eq. 48's role, [D]): 30 x 30 cm around :data:`PUSH_CENTRE` (the start
and goal ranges plus room to get behind the cube), and only 7 cm high: the lowest target keeps
the closed fingertips just clear of the table, so the finger meets the 4 cm cube at mid
height, the highest lifts them just over the cube (to get round it). The thesis's box is 20 cm
high (eq. 48); a finger that can rise 12 cm spent most of its random exploration in the air
above a cube it never touched."""
PUSH_CENTRE = np.array([0.42, 0.0])
PUSH_CUBE_RANGE = np.array([0.03, 0.03])
"""Cube start: uniform within +- this of :data:`PUSH_CENTRE` ([U] in the seed; [D] small: "the
agent could not learn if the space of initial positions was too large", §5.5)."""
PUSH_GOAL_RANGE = np.array([0.06, 0.06])
"""Goal: uniform within +- this of :data:`PUSH_CENTRE`, on the table, and at least 2 cm (two
tolerances) from the cube's start ([U]; [D] small, as the start range)."""
PUSH_TOLERANCE = 0.01
PUSH_START_EE = np.array([0.33, 0.0, TABLE_TOP_Z + 0.03])
"""Where the finger starts (arm base frame): behind the cube's start range, low (within the
action box's height)."""
CAMERA_EYE = np.array([0.65, 0.0, 0.55])
"""The fixed camera (arm base frame): beyond the far end of the push area, 41 cm above the
table, looking back at :data:`PUSH_CENTRE` (about 60 degrees down), so the arm, which comes
from the other side, hides the cube less."""
PUSH_MAX_JOINT_VELOCITY = 1.0
PUSH_MAX_EE_STEP = 0.015
"""m per 40 ms step (0.375 m/s): the Cartesian speed cap of the finger's trajectory (see
:attr:`_EETargetArm.max_ee_step`); 50 steps cover 75 cm, several times a push across the goal
range and round the cube."""
PUSH_CAMERA: dict[str, Any] = {"width": 200, "height": 150, "vfov_deg": 31.0, "far": 1.2}
"""The fixed camera's image (px) and frustum (vertical field of view in degrees, far plane in m,
just past the table: meshes beyond it are culled)."""
"""rad/s cap of the joint motors in Push ([D]): the unbounded position servo swings the finger
fast enough to throw the 4 cm cube off the table (the thesis's 3-finger gripper "threw the block
away"); the cap keeps the finger's speed near that of a pushing industrial arm."""
HOLD_STEPS_REACH = 24
HOLD_STEPS_PUSH = 5
"""Push's control step: 5 physics steps of 1/120 s = 40 ms, the thesis's 25 Hz (§5.5), and no
waiting for the arm to rest: the finger moves towards the target at the joint speed cap (at
most about 2 cm a step) and the finite-difference velocities of the state (which the thesis
found "crucial") say where it is going. (It held 200 ms and on until the arm rested: 65 ms of
CPU per step and a 10 s episode.)"""
EPISODE_STEPS = 50
SETTLE_TOL = 1e-3
"""rad: a joint moving less than this over a hold counts as at rest."""
SETTLE_MAX_STEPS = 120
"""At most 1 s of physics per step: a jump across the whole box takes about that long at the
joint speed cap."""


@lru_cache(maxsize=4)
def _kinematics(urdf_path: str) -> ArmKinematics:
    return ArmKinematics(ArmSpec(urdf_path))


def scale_action(action: np.ndarray, box: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Eq. (47): ``x = (h a + h) + lo`` with ``h = (hi - lo) / 2``, for ``a`` in [-1, 1]."""
    lo, hi = box
    h = (hi - lo) / 2.0
    a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
    return h * a + h + lo


class _EETargetArm:
    """The docked arm driven by absolute gripper targets through IK (shared by both tasks)."""

    def __init__(
        self,
        spec: WorldSpec | None,
        box: tuple[np.ndarray, np.ndarray],
        hold_steps: int,
        max_joint_velocity: float | None = None,
        ik_seed: np.ndarray = ARM_READY,
        settle: bool = True,
        max_ee_step: float | None = None,
    ) -> None:
        self.sim = DockedArm(spec)
        self.robot = self.sim.robot
        self.kin = _kinematics(self.robot.urdf_path)
        self.box, self.hold_steps, self.settle = box, int(hold_steps), bool(settle)
        self.max_ee_step = max_ee_step
        """With a value (m): a Cartesian trajectory generator between the action and IK. The
        waypoint moves from the last waypoint straight towards the target by at most this much
        per step (a speed cap), so a far target is a straight line at bounded speed, not the
        curve that joint-space motion at the joint speed cap makes (which can dip into the cube)."""
        self.waypoint: np.ndarray | None = None
        self.max_joint_velocity = max_joint_velocity
        self.ik_seed = np.asarray(ik_seed, dtype=float).copy()
        """IK starts from this fixed pose, not from the measured joints: the 7-DoF arm has a
        null space, and seeded from where it happens to be, the same target gave a different
        elbow every step (the joint targets drifted while the action stood still)."""
        self.orientation = self.kin.fk(ARM_READY)[:3, :3].copy()
        """The fixed gripper orientation (pointing down), as the thesis fixes it."""
        self.ik_calls = 0
        self.ik_ok = 0
        self.ik_seconds = 0.0

    def ee_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The gripper's position and quaternion in the arm base frame, from the joint states
        (forward kinematics of the measured q: proprioception)."""
        T = self.kin.fk(self.robot.arm_q())
        return T[:3, 3].copy(), quat_from_matrix(T[:3, :3])

    def move_to(self, target: np.ndarray, rng: np.random.Generator) -> bool:
        """IK for ``target`` (fixed orientation), then hold the joint targets for
        ``hold_steps`` physics steps, and on in chunks of ``hold_steps`` while the arm still
        moves (a joint moved more than :data:`SETTLE_TOL` rad over the chunk), up to
        :data:`SETTLE_MAX_STEPS`: the state is recorded once the arm has come to rest at its
        waypoint (``settle``; without it, after ``hold_steps`` whatever the arm does). Returns
        whether IK met its tolerance."""
        if self.max_ee_step is not None:
            if self.waypoint is None:
                self.waypoint = self.ee_pose()[0]
            step = np.asarray(target, dtype=float) - self.waypoint
            n = float(np.linalg.norm(step))
            if n > self.max_ee_step:
                step *= self.max_ee_step / n
            target = self.waypoint = self.waypoint + step
        T = np.eye(4)
        T[:3, :3] = self.orientation
        T[:3, 3] = target
        res = self.kin.ik(
            T,
            q_seed=self.ik_seed,
            rng=rng,
            pos_tol=2e-4,
            rot_tol=2e-2,
            max_restarts=4,
            time_budget=1.0,
            n_cache_seeds=4,
        )
        # (bounded by iterations, not by the wall clock: a loaded machine must not change the
        # episode)
        self.ik_calls += 1
        self.ik_ok += int(res.success)
        self.ik_seconds += res.seconds
        self.robot.set_arm_targets(
            np.clip(res.q, self.robot.arm_lower, self.robot.arm_upper),
            max_velocity=self.max_joint_velocity,
        )
        q = self.robot.arm_q()
        for _ in range(max(1, SETTLE_MAX_STEPS // self.hold_steps) if self.settle else 1):
            self.sim.world.step(self.hold_steps)
            q, q_prev = self.robot.arm_q(), q
            if np.max(np.abs(q - q_prev)) < SETTLE_TOL:
                break
        return bool(res.success)


class _GoalArmEnv(ArmRenderMixin, gym.Env):
    """What both goal-conditioned tasks share: the sparse reach-style task (eq. 45), the episode
    limit, the HER-ready dict observation (``obs_dim`` state entries, 3-d goals), a 3-d action,
    ``compute_reward`` and ``close``. Subclasses set ``self.arm`` (an :class:`_EETargetArm`)."""

    arm: _EETargetArm

    def _init_goal_spaces(self, obs_dim: int, tolerance: float, max_steps: int) -> None:
        self.task = ReachTask("sparse", tolerance=tolerance)
        self.max_steps = int(max_steps)
        lim = 10.0
        self.observation_space = spaces.Dict(
            {
                "observation": spaces.Box(-lim, lim, (obs_dim,), np.float32),
                "achieved_goal": spaces.Box(-lim, lim, (3,), np.float32),
                "desired_goal": spaces.Box(-lim, lim, (3,), np.float32),
            }
        )
        self.action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.goal = np.zeros(3)
        self._steps = 0

    def compute_reward(
        self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any = None
    ) -> np.ndarray | float:
        """Eq. (45) at the task's tolerance, vectorised over leading axes (HER relabels
        batches)."""
        return self.task.compute_reward(achieved_goal, desired_goal, info)

    def close(self) -> None:
        self.arm.sim.close()


class ReachEEEnv(_GoalArmEnv):
    """``hybrid_nav/ReachEE-v0``: see the module docstring."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 120.0 / HOLD_STEPS_REACH}

    def __init__(
        self,
        max_steps: int = EPISODE_STEPS,
        world_spec: WorldSpec | None = None,
        tolerance: float = 0.005,
        render_mode: str | None = None,
        render_camera: str = "scene",
        render_size: tuple[int, int] | None = None,
    ) -> None:
        self._init_render(render_mode, render_camera, render_size)
        self.arm = _EETargetArm(
            world_spec,
            REACH_ACTION_BOX,
            HOLD_STEPS_REACH,
            max_joint_velocity=REACH_MAX_JOINT_VELOCITY,
        )
        self._init_goal_spaces(7, tolerance, max_steps)

    @property
    def world(self) -> Any:
        return self.arm.sim.world

    def _obs(self) -> dict[str, np.ndarray]:
        ee, quat = self.arm.ee_pose()
        return {
            "observation": np.concatenate([ee, quat]).astype(np.float32),
            "achieved_goal": ee.astype(np.float32),
            "desired_goal": self.goal.astype(np.float32),
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict]:
        super().reset(seed=seed)
        self.arm.sim.reset(ARM_READY, REACH_CAN_OFFSET)
        self.goal = self.task.sample_goal(self.np_random)
        if options and "goal" in options:
            self.goal = np.asarray(options["goal"], dtype=float)
        self._steps = 0
        return self._obs(), {"is_success": False}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        ik_ok = self.arm.move_to(scale_action(action, self.arm.box), self.np_random)
        self._steps += 1
        obs = self._obs()
        d = float(np.linalg.norm(obs["achieved_goal"] - self.goal))
        info = {"is_success": d < self.task.tolerance, "distance": d, "ik_ok": ik_ok}
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
        return obs, reward, False, self._steps >= self.max_steps, info


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    x1, y1, z1, w1 = a
    x2, y2, z2, w2 = b
    return np.array(
        [
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        ]
    )


def angular_velocity(q_prev: np.ndarray, q_now: np.ndarray, dt: float) -> np.ndarray:
    """Finite-difference angular velocity (world frame) between two unit quaternions:
    ``w = axis * angle / dt`` of ``q_now * q_prev^-1`` (shortest way round)."""
    inv = np.array([-q_prev[0], -q_prev[1], -q_prev[2], q_prev[3]])
    d = _quat_mul(q_now, inv)
    if d[3] < 0:
        d = -d
    s = float(np.linalg.norm(d[:3]))
    if s < 1e-12:
        return np.zeros(3)
    angle = 2.0 * np.arctan2(s, d[3])
    return d[:3] / s * angle / dt


MARKER_AGE_CAP = 10
"""Steps: the marker-age entry of the observation saturates here (1.0 = hidden 10+ steps)."""


class PushConfig(Config):
    """The two interface choices of Push that limit its precision (issue #10 item 3).

    ``hybrid_nav/Push-v0`` is :meth:`thesis` (the shipped checkpoint's env); ``Push-v1`` is the
    default here."""

    # ``delta``: the target is the measured finger moved by ``a * PUSH_MAX_EE_STEP`` (per axis, then
    # capped at that norm and clipped to the box; re-anchored every step, so a finger held back by
    # the cube leaves no hidden lead), so a = 0 holds the finger where it is and a small a is a
    # small move. [D] Why: with the absolute target and the speed cap, holding still needs the
    # policy to output its own position to a few mm through eq. (48); with ``delta`` it is a = 0
    # (the Fetch / panda-gym push interface).
    action: Literal["absolute", "delta"] = Field(
        "delta",
        description="``absolute``: eq. (48)'s target in :data:`PUSH_ACTION_BOX`, then the 1.5 "
        "cm-per-step trajectory cap (:data:`PUSH_MAX_EE_STEP`).",
    )
    # [D] Why: the finger hides the marker while pushing, the held estimate is then stale, and
    # nothing in the 26-d state says so.
    marker_age: bool = Field(
        True,
        description="Append the cube estimate's age (steps since the marker was last seen, / and "
        "capped at :data:`MARKER_AGE_CAP`) to the observation (27 entries), and take "
        "the cube's finite-difference velocity over the whole interval since the last "
        "sighting instead of over one step.",
    )

    @classmethod
    def thesis(cls) -> PushConfig:
        """The thesis's interface: absolute targets, the 26-d state (``Push-v0``)."""
        return cls(action="absolute", marker_age=False)


class PushEnv(_GoalArmEnv):
    """``hybrid_nav/Push-v0`` (``config`` None: :meth:`PushConfig.thesis`) and ``Push-v1``
    (:class:`PushV1Env`): see the module docstring and :class:`PushConfig`."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 120.0 / HOLD_STEPS_PUSH}

    def __init__(
        self,
        max_steps: int = EPISODE_STEPS,
        world_spec: WorldSpec | None = None,
        tolerance: float = PUSH_TOLERANCE,
        marker_id: int = 7,
        config: PushConfig | None = None,
        render_mode: str | None = None,
        render_camera: str = "scene",
        render_size: tuple[int, int] | None = None,
    ) -> None:
        self._init_render(render_mode, render_camera, render_size)
        self.config = config if config is not None else PushConfig.thesis()
        if self.config.action not in ("absolute", "delta"):
            raise ConfigError(
                f"PushConfig.action: expected 'absolute' or 'delta', got {self.config.action!r}"
            )
        self.arm = _EETargetArm(
            world_spec,
            PUSH_ACTION_BOX,
            HOLD_STEPS_PUSH,
            max_joint_velocity=PUSH_MAX_JOINT_VELOCITY,
            settle=False,
            max_ee_step=PUSH_MAX_EE_STEP,
        )
        sim = self.arm.sim
        self.dt = HOLD_STEPS_PUSH * sim.world.dt
        self.cube = MarkedCube(sim.world.client, marker_id=marker_id)
        sim._snapshot = WorldSnapshot(sim.world)  # the snapshot must know the cube
        sim.reset(ARM_READY, REACH_CAN_OFFSET)
        centre = np.array([*PUSH_CENTRE, TABLE_TOP_Z])
        self.camera = FixedCamera(
            sim.world.client,
            self._to_world(CAMERA_EYE),
            self._to_world(centre),
            cull=True,
            **PUSH_CAMERA,
        )
        cam = self.camera
        self.estimator = ArucoCubeEstimator(
            CameraModel(K=cam.K, R_wc=cam.R_wc, t_wc=cam.t_wc),
            marker_id,
            CUBE_SIZE,
            top_height=float(self._to_world(np.array([0, 0, TABLE_TOP_Z + CUBE_SIZE]))[2]),
            upright=True,
        )
        self._init_goal_spaces(27 if self.config.marker_age else 26, tolerance, max_steps)
        self._start_q: np.ndarray | None = None
        self._age = 0

    # frames: the world is built around the docked robot; the tasks live in the arm base frame
    def _to_world(self, p_base: np.ndarray) -> np.ndarray:
        s = self.arm.sim
        return s._base_R @ np.asarray(p_base, dtype=float) + s._base_p

    @property
    def world(self) -> Any:
        return self.arm.sim.world

    def _measure_cube(self) -> tuple[np.ndarray, np.ndarray, bool]:
        """The cube's pose in the arm base frame from the camera (last estimate if unseen)."""
        est = self.estimator.estimate(self.camera.render())
        if est is None:
            return self._cube_p, self._cube_q, False
        s = self.arm.sim
        R = s._base_R.T @ pose_from_pos_quat(np.zeros(3), est.quaternion)[:3, :3]
        return s.to_base(est.position), quat_from_matrix(R), True

    def cube_position_oracle(self) -> np.ndarray:
        """Ground truth, for scoring and the pose-error figure only."""
        return self.arm.sim.to_base(self.cube.pose_oracle()[0])

    def _obs(self) -> dict[str, np.ndarray]:
        ee, eq = self.arm.ee_pose()
        cp, cq = self._cube_p, self._cube_q
        parts = [ee, eq, cp, cq, cp - ee, self._cube_v, self._cube_w, self._ee_v]
        if self.config.marker_age:
            parts.append([min(self._age, MARKER_AGE_CAP) / MARKER_AGE_CAP])
        state = np.concatenate(parts)
        return {
            "observation": state.astype(np.float32),
            "achieved_goal": cp.astype(np.float32),
            "desired_goal": self.goal.astype(np.float32),
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict]:
        super().reset(seed=seed)
        rng = self.np_random
        sim = self.arm.sim
        sim.reset(ARM_READY, REACH_CAN_OFFSET)
        if self._start_q is None:
            T = np.eye(4)
            T[:3, :3] = self.arm.orientation
            T[:3, 3] = PUSH_START_EE
            self._start_q = self.arm.kin.ik(T, q_seed=ARM_READY, pos_tol=1e-4).q
            self.arm.ik_seed = self._start_q.copy()  # the finger's IK starts from its start
        sim.reset(self._start_q, REACH_CAN_OFFSET)
        self.arm.waypoint = None  # the trajectory starts from the measured finger
        self.arm.robot.set_gripper(FINGER_CLOSED)
        cube_xy = PUSH_CENTRE + rng.uniform(-PUSH_CUBE_RANGE, PUSH_CUBE_RANGE)
        yaw = float(rng.uniform(-np.pi / 4, np.pi / 4))
        self.cube.place(
            self._to_world(np.array([*cube_xy, TABLE_TOP_Z + CUBE_SIZE / 2 + 1e-4])),
            yaw + float(np.arctan2(sim._base_R[1, 0], sim._base_R[0, 0])),
        )
        z = TABLE_TOP_Z + CUBE_SIZE / 2
        while True:  # a goal at least 2 tolerances away from the start
            goal_xy = PUSH_CENTRE + rng.uniform(-PUSH_GOAL_RANGE, PUSH_GOAL_RANGE)
            if np.linalg.norm(goal_xy - cube_xy) > 2 * self.task.tolerance:
                break
        self.goal = np.array([*goal_xy, z])
        sim.world.step(12)  # fingers close, the cube settles
        self._steps = 0
        self._cube_p, self._cube_q = self.cube_position_oracle(), np.array([0, 0, 0, 1.0])
        self._cube_p, self._cube_q, seen = self._measure_cube()
        if not seen:  # the camera sees the whole start range; keep the prior, say so
            self._cube_p = np.array([*PUSH_CENTRE, z])
        self._age = 0 if seen else MARKER_AGE_CAP
        self._seen_p, self._seen_q = self._cube_p, self._cube_q
        self._sighted = seen  # False: the held pose is the prior, not a sighting to difference
        self._cube_v, self._cube_w, self._ee_v = np.zeros(3), np.zeros(3), np.zeros(3)
        self._ee_prev = self.arm.ee_pose()[0]
        return self._obs(), {"is_success": False, "marker_seen": seen}

    def action_target(self, action: np.ndarray) -> np.ndarray:
        """The finger target of ``action``: eq. (48) (``absolute``) or the measured finger
        moved by ``action * PUSH_MAX_EE_STEP`` (``delta``, see :attr:`PushConfig.action`)."""
        if self.config.action == "absolute":
            return scale_action(action, self.arm.box)
        a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        return np.clip(self.arm.ee_pose()[0] + PUSH_MAX_EE_STEP * a, *self.arm.box)

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        if self.config.action == "delta":
            # the delta is taken from the measured finger (as panda-gym does), not from the last
            # waypoint: while the cube holds the finger back, a waypoint run on by every step
            # would lie centimetres ahead of it, unseen in the state, and a = 0 would still push
            self.arm.waypoint = None
        ik_ok = self.arm.move_to(self.action_target(action), self.np_random)
        self._steps += 1
        p_prev, q_prev = self._cube_p, self._cube_q
        self._cube_p, self._cube_q, seen = self._measure_cube()
        if self.config.marker_age:
            # finite differences over the whole interval since the last sighting (no spike
            # when the marker reappears); 0 while hidden (the held pose does not move)
            # (zero on the first sighting after a reset that saw no marker: the prior is no pose)
            span = (self._age + 1) * self.dt
            moved = seen and self._sighted
            self._cube_v = (self._cube_p - self._seen_p) / span if moved else np.zeros(3)
            self._cube_w = (
                angular_velocity(self._seen_q, self._cube_q, span) if moved else np.zeros(3)
            )
            self._age = 0 if seen else self._age + 1
            if seen:
                self._seen_p, self._seen_q, self._sighted = self._cube_p, self._cube_q, True
        else:
            self._cube_v = (self._cube_p - p_prev) / self.dt
            self._cube_w = angular_velocity(q_prev, self._cube_q, self.dt)
        ee = self.arm.ee_pose()[0]
        self._ee_v = (ee - self._ee_prev) / self.dt
        self._ee_prev = ee
        obs = self._obs()
        truth = self.cube_position_oracle()
        d_true = float(np.linalg.norm(truth - self.goal))
        info = {
            "is_success": d_true < self.task.tolerance,
            "distance": d_true,
            "pose_error": float(np.linalg.norm(truth - self._cube_p)) if seen else float("nan"),
            "marker_seen": seen,
            "ik_ok": ik_ok,
        }
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
        return obs, reward, False, self._steps >= self.max_steps, info


class PushV1Env(PushEnv):
    """``hybrid_nav/Push-v1``: Push with :class:`PushConfig`'s defaults (delta actions, the
    marker age in a 27-d state); what ``sac_her`` trains on for ``push``."""

    def __init__(
        self,
        max_steps: int = EPISODE_STEPS,
        world_spec: WorldSpec | None = None,
        tolerance: float = PUSH_TOLERANCE,
        marker_id: int = 7,
        config: PushConfig | None = None,
        render_mode: str | None = None,
        render_camera: str = "scene",
        render_size: tuple[int, int] | None = None,
    ) -> None:
        super().__init__(
            max_steps,
            world_spec,
            tolerance,
            marker_id,
            config if config is not None else PushConfig(),
            render_mode,
            render_camera,
            render_size,
        )
