"""The mobile manipulator: base driven by velocity commands, bumper, range rays, arm and gripper.

All of the robot's PyBullet calls live here. The base is commanded in its own frame
(forward speed ``v`` in m/s, turn rate ``omega`` in rad/s); the velocity motors of the virtual
planar joints have bounded force, so the robot stops when it bumps into an obstacle and the
bumper reports the contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

from hybrid_nav.sim.assets import (
    BASE_JOINTS,
    FINGER_JOINTS,
    GEOMETRY,
    PANDA_JOINTS,
    RobotGeometry,
    robot_urdf_path,
)

# A stowed arm pose: hand folded above the base, clear of the mast and the cameras' views.
ARM_STOW = np.array([0.0, -1.2, 0.0, -2.7, 0.0, 1.6, 0.785])
FINGER_OPEN = 0.04
FINGER_CLOSED = 0.0


@dataclass
class RangeReading:
    """Distances (m) along horizontal rays from the base, at bearings in degrees (robot frame)."""

    bearings_deg: np.ndarray
    distances: np.ndarray
    max_range: float


class Robot:
    """The robot in a PyBullet client. Reads and writes nothing but its own bodies' state."""

    MAX_SPEED = 0.8  # m/s
    MAX_TURN = 1.5  # rad/s
    RAY_BEARINGS_DEG = np.arange(-90.0, 91.0, 10.0)
    RAY_RANGE = 2.0

    def __init__(self, client: int, geometry: RobotGeometry = GEOMETRY) -> None:
        self.client = client
        self.geometry = geometry
        self._ray_edges: np.ndarray | None = None  # ray start offsets, fixed by the base shape
        self.urdf_path = robot_urdf_path(geometry)
        self.body = p.loadURDF(
            self.urdf_path, basePosition=[0, 0, 0], useFixedBase=True,
            flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client,
        )
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {}
        for j in range(p.getNumJoints(self.body, physicsClientId=client)):
            info = p.getJointInfo(self.body, j, physicsClientId=client)
            self.joint_index[info[1].decode()] = j
            self.link_index[info[12].decode()] = j
        self.base_joints = [self.joint_index[n] for n in BASE_JOINTS]
        self.arm_joints = [self.joint_index[n] for n in PANDA_JOINTS]
        self.finger_joints = [self.joint_index[n] for n in FINGER_JOINTS]
        self.base_link = self.link_index["base_link"]
        self.omni_link = self.link_index["omni_camera_link"]
        self.forward_link = self.link_index["forward_camera_link"]
        self.hand_link = self.link_index["panda_hand"]
        self.grasp_link = self.link_index["panda_grasptarget"]
        self.finger_links = [self.link_index["panda_leftfinger"],
                             self.link_index["panda_rightfinger"]]
        self.arm_lower = np.array([p.getJointInfo(self.body, j, physicsClientId=client)[8]
                                   for j in self.arm_joints])
        self.arm_upper = np.array([p.getJointInfo(self.body, j, physicsClientId=client)[9]
                                   for j in self.arm_joints])
        for link in self.finger_links:
            p.changeDynamics(self.body, link, lateralFriction=1.5, spinningFriction=0.01,
                             frictionAnchor=True, physicsClientId=client)
        # Arm links must not collide with the base they are bolted to.
        for link in [self.link_index["panda_link0"], self.link_index["panda_link1"]]:
            p.setCollisionFilterPair(self.body, self.body, self.base_link, link, 0,
                                     physicsClientId=client)
        self._visual_rgba = {
            v[1]: v[7] for v in p.getVisualShapeData(self.body, physicsClientId=client)
        }
        self._hidden = False
        self.camera_blind = False
        """Set by a ``camera_dropout`` fault: both cameras give black images."""
        self.reset_pose(0.0, 0.0, 0.0)

    # ------------------------------------------------------------------------------- base
    def reset_pose(self, x: float, y: float, yaw: float, arm: np.ndarray | None = None) -> None:
        """Teleport the base (and put the arm in ``arm`` or the stowed pose), at rest."""
        c = self.client
        for j, val in zip(self.base_joints, (x, y, yaw), strict=True):
            p.resetJointState(self.body, j, val, 0.0, physicsClientId=c)
        q = ARM_STOW if arm is None else arm
        for j, val in zip(self.arm_joints, q, strict=True):
            p.resetJointState(self.body, j, float(val), 0.0, physicsClientId=c)
        for j in self.finger_joints:
            p.resetJointState(self.body, j, FINGER_OPEN, 0.0, physicsClientId=c)
        self.drive(0.0, 0.0)
        self.set_arm_targets(q)
        self.set_gripper(FINGER_OPEN)

    def drive(self, v: float, omega: float) -> None:
        """Command forward speed ``v`` (m/s) and turn rate ``omega`` (rad/s) in the base frame."""
        v = float(np.clip(v, -self.MAX_SPEED, self.MAX_SPEED))
        omega = float(np.clip(omega, -self.MAX_TURN, self.MAX_TURN))
        yaw = self.pose()[2]
        c = self.client
        p.setJointMotorControlArray(
            self.body, self.base_joints, p.VELOCITY_CONTROL,
            targetVelocities=[v * math.cos(yaw), v * math.sin(yaw), omega],
            forces=[600.0, 600.0, 500.0], physicsClientId=c,
        )

    def pose(self) -> tuple[float, float, float]:
        """Base pose ``(x, y, yaw)`` in the world (metres, radians)."""
        states = p.getJointStates(self.body, self.base_joints, physicsClientId=self.client)
        x, y, yaw = (s[0] for s in states)
        return float(x), float(y), float(math.atan2(math.sin(yaw), math.cos(yaw)))

    def velocity(self) -> tuple[float, float, float]:
        """World-frame base velocity ``(vx, vy, omega)``."""
        states = p.getJointStates(self.body, self.base_joints, physicsClientId=self.client)
        return tuple(float(s[1]) for s in states)  # type: ignore[return-value]

    def bumper(self, ignore: set[int] | None = None) -> list[int]:
        """Bodies touching the base (the bumper), excluding ``ignore``."""
        pts = p.getContactPoints(bodyA=self.body, linkIndexA=self.base_link,
                                 physicsClientId=self.client)
        ignore = ignore or set()
        return sorted({pt[2] for pt in pts if pt[2] != self.body and pt[2] not in ignore})

    def ranges(self) -> RangeReading:
        """Cast horizontal rays from the base edge at bearings :attr:`RAY_BEARINGS_DEG`."""
        x, y, yaw = self.pose()
        g = self.geometry
        z = g.ground_clearance + g.base_height * 0.5
        if self._ray_edges is None:
            r0 = 0.5 * min(g.base_length, g.base_width) - 0.01
            self._ray_edges = np.array([self._edge_distance(b, r0)
                                        for b in np.radians(self.RAY_BEARINGS_DEG)])
        a = yaw + np.radians(self.RAY_BEARINGS_DEG)
        d = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)
        # start just inside the base outline along the ray
        starts = np.array([x, y, z]) + d * self._ray_edges[:, None]
        ends = starts + d * self.RAY_RANGE
        hits = p.rayTestBatch(starts.tolist(), ends.tolist(), physicsClientId=self.client)
        dist = np.array([h[2] * self.RAY_RANGE if h[0] >= 0 else self.RAY_RANGE for h in hits])
        return RangeReading(self.RAY_BEARINGS_DEG.copy(), dist, self.RAY_RANGE)

    def _edge_distance(self, bearing: float, fallback: float) -> float:
        hx, hy = self.geometry.base_length / 2 + 0.005, self.geometry.base_width / 2 + 0.005
        c, s = abs(math.cos(bearing)), abs(math.sin(bearing))
        tx = hx / c if c > 1e-6 else math.inf
        ty = hy / s if s > 1e-6 else math.inf
        return min(tx, ty) if min(tx, ty) < math.inf else fallback

    # ------------------------------------------------------------------------------- arm
    def arm_q(self) -> np.ndarray:
        states = p.getJointStates(self.body, self.arm_joints, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def set_arm_targets(self, q: np.ndarray, max_velocity: float | None = None) -> None:
        """Position-control the seven arm joints towards ``q``."""
        kwargs = {}
        if max_velocity is not None:
            kwargs["maxVelocity"] = max_velocity
        for j, val in zip(self.arm_joints, q, strict=True):
            p.setJointMotorControl2(self.body, j, p.POSITION_CONTROL, targetPosition=float(val),
                                    force=200.0, positionGain=0.3, velocityGain=1.0,
                                    physicsClientId=self.client, **kwargs)

    def set_gripper(self, opening: float, force: float = 40.0) -> None:
        """Command each finger to ``opening`` metres from the centre (0 closed, 0.04 open)."""
        for j in self.finger_joints:
            p.setJointMotorControl2(self.body, j, p.POSITION_CONTROL, targetPosition=opening,
                                    force=force, physicsClientId=self.client)

    def gripper_opening(self) -> float:
        states = p.getJointStates(self.body, self.finger_joints, physicsClientId=self.client)
        return float(sum(s[0] for s in states))

    def link_pose(self, link: int) -> tuple[np.ndarray, np.ndarray]:
        """World pose of a link's URDF frame: position and quaternion (x, y, z, w)."""
        st = p.getLinkState(self.body, link, computeForwardKinematics=True,
                            physicsClientId=self.client)
        return np.array(st[4]), np.array(st[5])

    def arm_base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        return self.link_pose(self.link_index["panda_link0"])

    def finger_contacts(self, body: int) -> int:
        """Number of fingers touching ``body``."""
        n = 0
        for link in self.finger_links:
            if p.getContactPoints(bodyA=self.body, bodyB=body, linkIndexA=link,
                                  physicsClientId=self.client):
                n += 1
        return n

    # ------------------------------------------------------------------------------- rendering
    def set_hidden(self, hidden: bool) -> None:
        """Hide the robot's own links (alpha 0) so its cameras see past it, and cheaply."""
        if hidden == self._hidden:
            return
        for link, rgba in self._visual_rgba.items():
            colour = [rgba[0], rgba[1], rgba[2], 0.0 if hidden else rgba[3]]
            p.changeVisualShape(self.body, link, rgbaColor=colour, physicsClientId=self.client)
        self._hidden = hidden
