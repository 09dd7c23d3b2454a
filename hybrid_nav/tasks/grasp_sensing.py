"""What a grasper knows of the can: the wrist depth camera's look, shared by ``ik``, the
``hybrid_nav/Grasp-v0`` task and every learned grasp controller in the tree.

A robot with an eye-in-hand camera looks before it grasps:

1. the hand goes to the *look pose* (:func:`look_pose`: the wrist camera about 0.5 m above the
   table top of a docked robot, pitched forward so the far half of the table is in view);
2. :func:`perceive` renders the wrist depth camera (through the robot's sensor facade, never
   the world) and turns the image into the table plane, the can and the other objects
   (:func:`~hybrid_nav.perception.tabletop.perceive_tabletop`), in the arm base frame.

:class:`LookStage` drives step 1 as a controller does (joint-delta actions along a
time-parameterised joint path, in Grasp-v0's action space) and then perceives; ``ik``
(:class:`~hybrid_nav.controllers.ik_grasp.IKGraspController`) and the learned grasp controller
(:class:`~hybrid_nav.neural.controller.LearnedGraspController`) both use it, and Grasp-v0
starts its episodes at :func:`look_configuration` after the same :func:`perceive`.
:class:`PerceivedGraspStage` is the whole tree side of a grasper that acts in Grasp-v0's terms
(the look, the perceived can, the encoding and the sensed hold-and-lift), shared by the learned
and the ``sb3`` grasp controllers.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from hybrid_nav.perception.tabletop import TabletopScene, perceive_tabletop
from hybrid_nav.planning.kinematics import ArmKinematics, ArmSpec
from hybrid_nav.planning.motion import time_parameterise
from hybrid_nav.sim.robot import ARM_STOW

CONTROL_DT = 0.05
"""Control period of the arm envs and of the grasp controllers (20 Hz)."""
JOINT_STEP = 0.05
"""Radians per unit action (Grasp-v0's joint-delta scale)."""


@dataclass
class LookConfig:
    """Where the wrist camera looks from and how the hand gets there."""

    look_position: tuple[float, float, float] = (0.25, 0.0, 0.65)
    """Hand position of the look pose (arm base frame, m): about 0.5 m above the table top of
    a docked robot."""
    look_pitch_deg: float = 25.0
    """The view is tilted this much forward from straight down, so the table's far half is in
    view too (what the arm reaches over must have been seen)."""
    look_vel: float = 0.8
    """Joint speed bound of the move to the look pose (rad/s)."""
    max_acc: float = 2.0
    look_settle_seconds: float = 0.3
    lookahead: int = 1
    """Command the reference this many samples ahead (compensates the position loop's lag)."""


@lru_cache(maxsize=4)
def arm_kinematics(urdf_path: str) -> ArmKinematics:
    """One :class:`ArmKinematics` per URDF (the seed cache costs a few milliseconds)."""
    return ArmKinematics(ArmSpec(urdf_path))


def look_pose(cfg: LookConfig) -> np.ndarray:
    """The hand's look pose (4x4, arm base frame): approach axis down, pitched forward."""
    a = -np.radians(cfg.look_pitch_deg)
    R_down = np.diag([1.0, -1.0, -1.0])
    R_pitch = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    T = np.eye(4)
    T[:3, :3] = R_pitch @ R_down
    T[:3, 3] = cfg.look_position
    return T


def look_configuration(kin: ArmKinematics, cfg: LookConfig, q_seed: np.ndarray,
                       rng: np.random.Generator) -> np.ndarray:
    """Joint angles of the look pose (IK from ``q_seed``; ``q_seed`` itself when it fails)."""
    res = kin.ik(look_pose(cfg), q_seed=q_seed, rng=rng, time_budget=0.05)
    return res.q if res.success else np.asarray(q_seed, dtype=float)


@lru_cache(maxsize=8)
def _default_look_q(urdf_path: str, cfg_key: tuple) -> np.ndarray:
    cfg = LookConfig(*cfg_key)
    return look_configuration(arm_kinematics(urdf_path), cfg, ARM_STOW, np.random.default_rng(0))


def default_look_configuration(urdf_path: str, cfg: LookConfig | None = None) -> np.ndarray:
    """The look configuration reached from the stowed arm (deterministic, cached): where
    Grasp-v0's episodes start."""
    cfg = cfg or LookConfig()
    key = (tuple(cfg.look_position), cfg.look_pitch_deg, cfg.look_vel, cfg.max_acc,
           cfg.look_settle_seconds, cfg.lookahead)
    return _default_look_q(urdf_path, key).copy()


def perceive(sensors: Any) -> TabletopScene:
    """One look of the wrist depth camera (``sensors``: the robot's sensor facade, or anything
    with ``wrist_depth()``): the table, the can and the clutter in the arm base frame."""
    return perceive_with_frame(sensors)[0]


def perceive_with_frame(sensors: Any) -> tuple[TabletopScene, Any]:
    """:func:`perceive` and the depth frame it looked at."""
    frame = sensors.wrist_depth()
    return perceive_tabletop(frame.depth, frame.focal_px, frame.T_base_cam), frame


def view_planes(frame: Any) -> list[tuple[np.ndarray, np.ndarray]]:
    """The boundaries of a look's field of view beyond which the camera has not looked: the
    planes through the camera centre along the image's far edge (the one that looks farthest
    over the table) and its two side edges, each as ``(c, n)`` (arm base frame) with
    ``n . (p - c) > 0`` outside (e.g. a canopy roof above the view, a wall beside it). The near
    edge, towards the robot, is left open: the arm comes from there."""
    h, w = frame.depth.shape
    f = frame.focal_px
    R, c = frame.T_base_cam[:3, :3], frame.T_base_cam[:3, 3]

    def ray(u: float, v: float) -> np.ndarray:
        return R @ np.array([(u + 0.5 - w / 2) / f, (v + 0.5 - h / 2) / f, 1.0])

    rows = (0.0, h - 1.0)
    far = max(rows, key=lambda v: ray(w / 2, v)[0])  # the edge that looks farthest forward
    near = rows[1] if far == rows[0] else rows[0]
    centre = ray(w / 2, h / 2)
    out = []
    for a, b in ((ray(0.0, far), ray(w - 1.0, far)), (ray(0.0, far), ray(0.0, near)),
                 (ray(w - 1.0, far), ray(w - 1.0, near))):
        n = np.cross(a, b)
        n = -n if n @ centre > 0 else n
        out.append((c, n / np.linalg.norm(n)))
    return out


class LookStage:
    """The first stage of a grasp: move the wrist camera to the look pose, then perceive.

    ``action(q)`` returns Grasp-v0 actions (7 joint deltas, gripper open) along a
    time-parameterised joint path to the look configuration, then a settling pause; it
    returns None once the hand is there, and the caller calls :meth:`perceive`.
    """

    def __init__(self, kin: ArmKinematics, rng: np.random.Generator,
                 cfg: LookConfig | None = None, q_look: np.ndarray | None = None) -> None:
        self.kin, self.rng, self.cfg = kin, rng, cfg or LookConfig()
        self.q_look = q_look
        """The look configuration to go to (default: IK of :func:`look_pose` from where the
        arm is when the stage starts)."""
        self._path: np.ndarray | None = None
        self._k = 0

    def _trajectory(self, q: np.ndarray) -> np.ndarray:
        cfg = self.cfg
        q_look = (look_configuration(self.kin, cfg, q, self.rng) if self.q_look is None
                  else np.asarray(self.q_look, dtype=float))
        move = time_parameterise(np.stack([q, q_look]), cfg.look_vel, cfg.max_acc, CONTROL_DT)
        settle = np.repeat(q_look[None], int(round(cfg.look_settle_seconds / CONTROL_DT)), 0)
        return np.concatenate([move, settle])

    def action(self, q: np.ndarray) -> np.ndarray | None:
        """The next joint-delta action towards the look pose, None when arrived."""
        q = np.asarray(q, dtype=float)
        if self._path is None:
            self._path = self._trajectory(q)
        n = len(self._path)
        if self._k >= n:
            return None
        q_cmd = self._path[min(self._k + self.cfg.lookahead, n - 1)]
        self._k += 1
        return np.concatenate([np.clip((q_cmd - q) / JOINT_STEP, -1, 1), [1.0]]).astype(
            np.float32)

    @staticmethod
    def perceive(sensors: Any) -> TabletopScene:
        return perceive(sensors)


FINGER_EFFORT_N = 20.0
"""The Panda URDF's finger effort: finger forces are encoded per this."""
HOLD_WIDTH_M = (0.04, 0.075)
"""Sensed hold: the fingers stopped this far apart (on a 6 cm can, not closed on nothing)..."""
HOLD_FORCE = 0.25
"""...with both finger motors pushing at least this fraction of their effort."""


def grasp_features(q: np.ndarray, width: float, forces: tuple[float, float],
                   can: np.ndarray | None, urdf_path: str,
                   ee: np.ndarray | None = None) -> np.ndarray:
    """The raw grasp observation (see :data:`hybrid_nav.tasks.spec.GRASP_LAYOUT`): joint
    angles, gripper width and finger forces (per :data:`FINGER_EFFORT_N`), the end effector
    by forward kinematics of the measured joints (``ee``: that position when the caller has
    it already), the perceived can centre (zeros when not seen), can minus end effector, and
    whether the can was seen. Arm base frame."""
    q = np.asarray(q, dtype=float)[:7]
    ee = arm_kinematics(urdf_path).fk(q)[:3, 3] if ee is None else np.asarray(ee, dtype=float)
    seen = can is not None
    c = np.asarray(can, dtype=float) if seen else np.zeros(3)
    d = c - ee if seen else np.zeros(3)
    f = np.asarray(forces, dtype=float) / FINGER_EFFORT_N
    return np.concatenate([q, [width], f, ee, c, d, [1.0 if seen else 0.0]])


CAN_NOT_SEEN = "CAN_NOT_SEEN"
"""The failure of a grasp whose look found no can."""


class PerceivedGraspStage:
    """The tree side of a grasp controller that acts in Grasp-v0's terms (the learned and the
    Stable-Baselines3 graspers): look, perceive, encode, and sense the hold-and-lift.

    Each :meth:`step` takes what the tree hands a grasp controller (the robot's proprioception,
    :func:`hybrid_nav.tasks.arm.grasp_observation`: 7 joint angles, gripper width, two finger
    forces). First it moves the wrist camera to the look pose of Grasp-v0's episodes
    (:func:`default_look_configuration`, with a :class:`LookStage`) and perceives the can through
    the robot's sensor facade (:func:`perceive`); ``failure`` is :data:`CAN_NOT_SEEN` when the
    look finds none. Then it encodes each observation with ``spec`` (the joints, the gripper and
    the perceived can) for the policy to act on. An observation already of ``spec``'s length (in
    Grasp-v0, whose reset did the look) is passed through as it is.

    Every encoded step counts (``steps``) and tracks the sensed hold: ``held`` is the number of
    consecutive steps the gripper has sensed a hold (:func:`~hybrid_nav.tasks.spec.grasp_holding`)
    with the hand (forward kinematics) at least 5 cm above where it was when the hold began.

    Args:
        spec: the :class:`~hybrid_nav.tasks.spec.PhaseSpec` to encode with (default:
            :data:`~hybrid_nav.tasks.spec.GRASP`).
        refresh_every: perceive again every this many encoded steps after the look (0: only
            once, at the look pose, as Grasp-v0 does); a look that finds no can keeps the last.
    """

    LIFT_M = 0.05
    """How far the hand must have risen above where the sensed hold began (m)."""

    def __init__(self, spec: Any = None, refresh_every: int = 0) -> None:
        if spec is None:
            from hybrid_nav.tasks.spec import GRASP

            spec = GRASP
        self.spec = spec
        self.refresh_every = int(refresh_every)
        self.reset()

    def reset(self) -> None:
        """A new grasp: look again, forget the can, the steps, the hold and the failure."""
        self._look: LookStage | None = None
        self.can: np.ndarray | None = None
        """The perceived can centre the encoding uses (arm base frame, m), None before the look
        or when it found none."""
        self.looked = False
        self.steps = 0
        """Encoded steps (control periods the policy acted for after the look)."""
        self.held = 0
        """Consecutive steps of a sensed hold with the hand risen :attr:`LIFT_M`."""
        self._hold_z: float | None = None
        self.failure: str | None = None

    def done(self, max_steps: int, hold_s: float) -> bool:
        """Failed, ``max_steps`` encoded steps taken, or a sensed hold-and-lift for ``hold_s``
        seconds (of :data:`CONTROL_DT` periods)."""
        return (self.failure is not None or self.steps >= max_steps
                or self.held >= int(round(hold_s / CONTROL_DT)))

    def _perceive(self, sensors: Any) -> None:
        seen = perceive(sensors)
        if seen.can is not None:
            self.can = np.asarray(seen.can, dtype=float)

    def step(self, obs: Any, context: Any) -> tuple[np.ndarray | None, np.ndarray | None]:
        """One control period.

        Args:
            obs: the tree's grasp observation (or one already encoded with ``spec``).
            context: the controller's control context (``sensors``: the robot's sensor facade,
                ``rng``: the episode's generator); read only when ``obs`` is not encoded.

        Returns:
            ``(action, None)`` while moving to the look pose, and once (gripper open, arm
            still) when the look found no can; else ``(None, encoded)``: the policy acts on
            ``encoded``.
        """
        from hybrid_nav.sim.sensors import GripperReading
        from hybrid_nav.tasks.spec import grasp_holding

        o = np.asarray(obs, dtype=float)
        if len(o) == self.spec.obs_dim:  # already encoded (Grasp-v0)
            encoded = o
        else:
            sensors = context.sensors
            if not self.looked:
                if self._look is None:
                    urdf = sensors.arm_urdf
                    self._look = LookStage(arm_kinematics(urdf), context.rng,
                                           q_look=default_look_configuration(urdf))
                action = self._look.action(o[:7])
                if action is not None:
                    return action, None
                self.looked = True
                self._perceive(sensors)
                if self.can is None:
                    self.failure = CAN_NOT_SEEN
                    return np.concatenate([np.zeros(7), [1.0]]).astype(np.float32), None
            elif self.refresh_every > 0 and self.steps % self.refresh_every == 0:
                self._perceive(sensors)
            grip = GripperReading(float(o[7]), (float(o[8]), float(o[9])))
            encoded = self.spec.encode(o[:7], grip, self.can, sensors.arm_urdf)
        self.steps += 1
        z = float(encoded[self.spec.index("ee.z_m")])
        if not grasp_holding(encoded):
            self._hold_z = None
        elif self._hold_z is None:
            self._hold_z = z  # where the hand was when the hold began
        lifted = self._hold_z is not None and z - self._hold_z >= self.LIFT_M
        self.held = self.held + 1 if lifted else 0
        return None, encoded
