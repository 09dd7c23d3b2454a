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
:class:`~hybrid_nav.sensing.grasp_stage.PerceivedGraspStage` is the whole tree side of a grasper
that acts in Grasp-v0's terms (the look, the perceived can, the encoding and the sensed
hold-and-lift), shared by the learned and the ``sb3`` grasp controllers.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Protocol

import numpy as np

from hybrid_nav.perception.tabletop import TabletopScene, perceive_tabletop
from hybrid_nav.planning.kinematics import ArmKinematics, ArmSpec
from hybrid_nav.planning.motion import time_parameterise
from hybrid_nav.readings import DepthFrame
from hybrid_nav.sensing.geometry import ARM_STOW


class WristDepthSensor(Protocol):
    """What :func:`perceive` reads: the robot's sensor facade, or anything with
    ``wrist_depth()``."""

    def wrist_depth(self) -> DepthFrame: ...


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


def look_configuration(
    kin: ArmKinematics, cfg: LookConfig, q_seed: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Joint angles of the look pose (IK from ``q_seed``; ``q_seed`` itself when it fails)."""
    res = kin.ik(look_pose(cfg), q_seed=q_seed, rng=rng, time_budget=0.05)
    return res.q if res.success else np.asarray(q_seed, dtype=float)


@lru_cache(maxsize=8)
def _default_look_q(urdf_path: str, cfg_key: tuple[Any, ...]) -> np.ndarray:
    cfg = LookConfig(*cfg_key)
    return look_configuration(arm_kinematics(urdf_path), cfg, ARM_STOW, np.random.default_rng(0))


def default_look_configuration(urdf_path: str, cfg: LookConfig | None = None) -> np.ndarray:
    """The look configuration reached from the stowed arm (deterministic, cached): where
    Grasp-v0's episodes start."""
    cfg = cfg or LookConfig()
    key = (
        tuple(cfg.look_position),
        cfg.look_pitch_deg,
        cfg.look_vel,
        cfg.max_acc,
        cfg.look_settle_seconds,
        cfg.lookahead,
    )
    return _default_look_q(urdf_path, key).copy()


def perceive(sensors: WristDepthSensor) -> TabletopScene:
    """One look of the wrist depth camera (``sensors``: the robot's sensor facade, or anything
    with ``wrist_depth()``): the table, the can and the clutter in the arm base frame."""
    return perceive_with_frame(sensors)[0]


def perceive_with_frame(sensors: WristDepthSensor) -> tuple[TabletopScene, DepthFrame]:
    """:func:`perceive` and the depth frame it looked at."""
    frame = sensors.wrist_depth()
    return perceive_tabletop(frame.depth, frame.focal_px, frame.T_base_cam), frame


def view_planes(frame: DepthFrame) -> list[tuple[np.ndarray, np.ndarray]]:
    """The boundaries of a look's field of view beyond which the camera has not looked: the
    planes through the camera centre along the image's far edge (the one that looks farthest
    over the table) and its two side edges, each as ``(c, n)`` (arm base frame) with
    ``n . (p - c) > 0`` outside (e.g. a canopy roof above the view, a wall beside it). The near
    edge, towards the robot, is left open: the arm comes from there."""
    h, w = frame.depth.shape
    f = frame.focal_px
    R, c = frame.T_base_cam[:3, :3], frame.T_base_cam[:3, 3]

    def ray(u: float, v: float) -> np.ndarray:
        out: np.ndarray = R @ np.array([(u + 0.5 - w / 2) / f, (v + 0.5 - h / 2) / f, 1.0])
        return out

    rows = (0.0, h - 1.0)
    far = max(rows, key=lambda v: ray(w / 2, v)[0])  # the edge that looks farthest forward
    near = rows[1] if far == rows[0] else rows[0]
    centre = ray(w / 2, h / 2)
    out = []
    for a, b in (
        (ray(0.0, far), ray(w - 1.0, far)),
        (ray(0.0, far), ray(0.0, near)),
        (ray(w - 1.0, far), ray(w - 1.0, near)),
    ):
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

    def __init__(
        self,
        kin: ArmKinematics,
        rng: np.random.Generator,
        cfg: LookConfig | None = None,
        q_look: np.ndarray | None = None,
    ) -> None:
        self.kin, self.rng, self.cfg = kin, rng, cfg or LookConfig()
        self.q_look = q_look
        """The look configuration to go to (default: IK of :func:`look_pose` from where the
        arm is when the stage starts)."""
        self._path: np.ndarray | None = None
        self._k = 0

    def _trajectory(self, q: np.ndarray) -> np.ndarray:
        cfg = self.cfg
        q_look = (
            look_configuration(self.kin, cfg, q, self.rng)
            if self.q_look is None
            else np.asarray(self.q_look, dtype=float)
        )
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
        return np.concatenate([np.clip((q_cmd - q) / JOINT_STEP, -1, 1), [1.0]]).astype(np.float32)

    @staticmethod
    def perceive(sensors: WristDepthSensor) -> TabletopScene:
        return perceive(sensors)
