"""The mobile manipulator: base driven by velocity commands, bumper, range rays, arm and gripper.

All of the robot's PyBullet calls live here and in :mod:`hybrid_nav.sim.sensors`. The base is
commanded in its own frame (forward speed ``v`` in m/s, turn rate ``omega`` in rad/s):

* ``planar``: the velocity motors of the virtual planar joints have bounded force, so the robot
  stops when it bumps into an obstacle and the bumper reports the contact;
* ``diff_drive``: the command becomes two wheel speeds ``(v -+ omega * track / 2) / r``, tracked
  by velocity motors with a bounded torque (:attr:`Robot.WHEEL_TORQUE`); the wheels grip the
  floor by friction, so a stalled or pushed base slips and its encoders (the odometry) drift.

:meth:`Robot.pose` is the simulator's truth (for scoring, cameras' placement and figures); the
robot's decision path reads :attr:`Robot.sensors` (:class:`~hybrid_nav.sim.sensors.BodySensors`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

from hybrid_nav.sensing import geometry as _geometry
from hybrid_nav.sim.assets import (
    BASE_JOINTS,
    FINGER_JOINTS,
    GEOMETRY,
    PANDA_JOINTS,
    WHEEL_JOINTS,
    RobotGeometry,
    robot_urdf_path,
)
from hybrid_nav.sim.sensors import (
    NO_NOISE,
    BodySensors,
    BumperContact,
    GripperReading,
    RangeReading,
    SensorNoise,
    _Layout,
)

ARM_STOW = _geometry.ARM_STOW
"""A stowed arm pose (:data:`hybrid_nav.sensing.geometry.ARM_STOW`)."""
FINGER_OPEN = 0.04
FINGER_CLOSED = 0.0


__all__ = [
    "ARM_STOW",
    "PAN_TILT_PLATFORMS",
    "BumperContact",
    "GripperReading",
    "PanTiltHead",
    "PanTiltPlatform",
    "RangeReading",
    "Robot",
    "SensorNoise",
]


@dataclass(frozen=True)
class PanTiltPlatform:
    """A pan/tilt camera's alignment on one robot type (seed 000, "Camera alignments for two
    robot types"; Muse & Wermter 2009). Angles in degrees: pan left positive, tilt up positive;
    the mount is in the base frame (x ahead), the height above the floor."""

    name: str
    height_range_m: tuple[float, float]
    default_height_m: float
    mount_x: float
    """Where the camera sits along the base (m; the base is 0.6 m long, centred)."""
    hfov_deg: float
    pan_limits_deg: tuple[float, float]
    tilt_limits_deg: tuple[float, float]
    home_tilt_deg: float
    """The tilt the head starts at (and returns to while searching): the landmark's height
    seen from this camera at 1-6 m lies in the view (looking down on a tall robot, up on a
    short one)."""
    max_rate_deg_s: float = 60.0
    """Servo speed at a full (1.0) rate command."""


PAN_TILT_PLATFORMS: dict[str, PanTiltPlatform] = {
    # PeopleBot: a Canon VC-C4 on the top deck, at the front (pan +-100, tilt -30..+90 deg,
    # 47.5 deg at the wide end); the landmark (0.45-0.85 m up) is seen looking down
    "peoplebot": PanTiltPlatform(
        "peoplebot", (0.8, 1.5), 1.1, 0.15, 48.0, (-100.0, 100.0), (-30.0, 90.0), -12.0
    ),
    # Aibo ERS-7: the camera in the nose of the head (56.9 x 45.2 deg; head pan +-93, tilt
    # and nod together -75..+45); the landmark is seen looking up
    "aibo": PanTiltPlatform(
        "aibo", (0.15, 0.4), 0.25, 0.30, 57.0, (-90.0, 90.0), (-75.0, 45.0), 10.0
    ),
}
"""The two platforms (their heights as ``hybrid_nav.scenario.PAN_TILT_PLATFORMS``)."""


class PanTiltHead:
    """The pan/tilt unit's servos: rate commands in, joint angles (the servos' encoders) out.
    Kinematic: the angles integrate the commanded rates with every physics step, within the
    platform's limits."""

    def __init__(self, platform: PanTiltPlatform, height_m: float | None = None) -> None:
        self.platform = platform
        self.height_m = float(platform.default_height_m if height_m is None else height_m)
        self.reset()

    def reset(self) -> None:
        """Back to pan 0 and the platform's home tilt, at rest."""
        self.pan_deg = 0.0
        self.tilt_deg = self.platform.home_tilt_deg
        self._rate = (0.0, 0.0)
        self._hold = 0.0

    def command(self, pan_rate: float, tilt_rate: float, hold_s: float = 0.1) -> None:
        """Normalised rates in [-1, 1] (x the servo's maximum speed; pan left, tilt up), held
        for ``hold_s`` (one control period) and then stopped, as a servo's command watchdog."""
        self._rate = (float(np.clip(pan_rate, -1.0, 1.0)), float(np.clip(tilt_rate, -1.0, 1.0)))
        self._hold = float(hold_s)

    def angles(self) -> tuple[float, float]:
        """(pan, tilt) in degrees, as the servos report them."""
        return self.pan_deg, self.tilt_deg

    def after_step(self, dt: float) -> None:
        if self._hold <= 1e-9:
            return
        self._hold -= dt
        pf = self.platform
        step = pf.max_rate_deg_s * dt
        self.pan_deg = float(np.clip(self.pan_deg + self._rate[0] * step, *pf.pan_limits_deg))
        self.tilt_deg = float(np.clip(self.tilt_deg + self._rate[1] * step, *pf.tilt_limits_deg))


class Robot:
    """The robot in a PyBullet client. Reads and writes nothing but its own bodies' state."""

    MAX_SPEED = _geometry.MAX_SPEED  # m/s
    MAX_TURN = _geometry.MAX_TURN  # rad/s
    RAY_BEARINGS_DEG = BodySensors.RAY_BEARINGS_DEG
    RAY_RANGE = BodySensors.RAY_RANGE
    RAY_INSET = BodySensors.RAY_INSET
    WHEEL_ACCEL = 1.5
    """The wheel speed controller's ramp (m/s^2 at the tyre), as a motor driver limits it:
    a step in the command would spin the tyres on the floor."""
    WHEEL_TORQUE = 30.0
    """Torque limit of each wheel motor (N m): 300 N at the tyre, more than its grip (about
    0.5 x 520 N), so a stalled base's wheels spin; a shove beyond the grip slides the base."""
    WHEEL_FRICTION = 1.6
    """Tyres on a smooth floor: PyBullet multiplies the two bodies' coefficients, 0.5 on the
    0.5 floor; a stalled wheel spins (and its encoder counts travel that did not happen)."""

    def __init__(
        self,
        client: int,
        geometry: RobotGeometry = GEOMETRY,
        noise: SensorNoise = NO_NOISE,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.client = client
        self.geometry = geometry
        self.planar = geometry.base == "planar"
        self.urdf_path = robot_urdf_path(geometry)
        self.body = p.loadURDF(
            self.urdf_path,
            basePosition=[0, 0, 0],
            useFixedBase=self.planar,
            flags=p.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client,
        )
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {}
        for j in range(p.getNumJoints(self.body, physicsClientId=client)):
            info = p.getJointInfo(self.body, j, physicsClientId=client)
            self.joint_index[info[1].decode()] = j
            self.link_index[info[12].decode()] = j
        self.base_joints = [self.joint_index[n] for n in BASE_JOINTS] if self.planar else []
        self.wheel_joints = [] if self.planar else [self.joint_index[n] for n in WHEEL_JOINTS]
        self.arm_joints = [self.joint_index[n] for n in PANDA_JOINTS]
        self.finger_joints = [self.joint_index[n] for n in FINGER_JOINTS]
        self.base_link = self.link_index.get("base_link", -1)  # the root on a diff drive
        self.omni_link = self.link_index["omni_camera_link"]
        self.forward_link = self.link_index["forward_camera_link"]
        self.hand_link = self.link_index["panda_hand"]
        self.grasp_link = self.link_index["panda_grasptarget"]
        self.finger_links = [
            self.link_index["panda_leftfinger"],
            self.link_index["panda_rightfinger"],
        ]
        self.arm_lower = np.array(
            [p.getJointInfo(self.body, j, physicsClientId=client)[8] for j in self.arm_joints]
        )
        self.arm_upper = np.array(
            [p.getJointInfo(self.body, j, physicsClientId=client)[9] for j in self.arm_joints]
        )
        # motor limits as the Panda's URDF gives them (effort: 87 / 12 N m, fingers 20 N)
        self.arm_effort = [
            float(p.getJointInfo(self.body, j, physicsClientId=client)[10]) for j in self.arm_joints
        ]
        self.finger_effort = float(
            min(
                p.getJointInfo(self.body, j, physicsClientId=client)[10] for j in self.finger_joints
            )
        )
        for link in self.finger_links:
            p.changeDynamics(
                self.body,
                link,
                lateralFriction=1.5,
                spinningFriction=0.01,
                frictionAnchor=True,
                physicsClientId=client,
            )
        # Arm links must not collide with the base they are bolted to.
        for link in [self.link_index["panda_link0"], self.link_index["panda_link1"]]:
            p.setCollisionFilterPair(
                self.body, self.body, self.base_link, link, 0, physicsClientId=client
            )
        self._visual_rgba = {
            v[1]: v[7] for v in p.getVisualShapeData(self.body, physicsClientId=client)
        }
        self._hidden = False
        self._inertial_offset = tuple(p.getDynamicsInfo(self.body, -1, physicsClientId=client)[3])
        self._wheel_target: tuple[float, ...] = (0.0, 0.0)
        self._wheel_cmd: tuple[float, ...] = (0.0, 0.0)
        if not self.planar:
            self._setup_wheels()
        g = geometry
        self.sensors = BodySensors(
            _Layout(
                client,
                self.body,
                self.base_link,
                self.base_joints,
                self.wheel_joints,
                self.arm_joints,
                self.finger_joints,
                g.base_length / 2,
                g.base_width / 2,
                g.ground_clearance + g.base_height * 0.5,
                g.wheel_radius,
                g.wheel_track,
                self._inertial_offset,
                self.planar,
            ),
            noise,
            rng,
        )
        """The robot's own sensors: the only thing its decision path reads."""
        self.camera_blind = False
        """Set by a ``camera_dropout`` fault: both cameras give black images."""
        self.pan_tilt: PanTiltHead | None = None
        """The pan/tilt camera's head, when the robot carries one (``mount_pan_tilt``)."""
        self.reset_pose(0.0, 0.0, 0.0)

    def _setup_wheels(self) -> None:
        c = self.client
        for j in self.wheel_joints:
            p.changeDynamics(
                self.body,
                j,
                lateralFriction=self.WHEEL_FRICTION,
                rollingFriction=0.0,
                spinningFriction=0.0,
                physicsClientId=c,
            )
            p.changeDynamics(self.body, j, jointDamping=0.0, physicsClientId=c)
        for name in ("caster_front_link", "caster_rear_link"):
            # a ball caster: rolls freely in every direction
            p.changeDynamics(
                self.body,
                self.link_index[name],
                lateralFriction=0.0,
                rollingFriction=0.0,
                spinningFriction=0.0,
                physicsClientId=c,
            )

    # ------------------------------------------------------------------------------- base
    def reset_pose(
        self,
        x: float,
        y: float,
        yaw: float,
        arm: np.ndarray | None = None,
        reset_odometry: bool = True,
    ) -> None:
        """Teleport the base (and put the arm in ``arm`` or the stowed pose), at rest.

        The odometry starts afresh at (0, 0, 0) unless ``reset_odometry`` is False (a kidnapped
        robot does not know it was moved)."""
        c = self.client
        if self.planar:
            for j, val in zip(self.base_joints, (x, y, yaw), strict=True):
                p.resetJointState(self.body, j, val, 0.0, physicsClientId=c)
        else:
            orn = p.getQuaternionFromEuler([0.0, 0.0, yaw])
            rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
            com = np.array([x, y, 0.0]) + rot @ np.asarray(self._inertial_offset)
            p.resetBasePositionAndOrientation(self.body, com.tolist(), orn, physicsClientId=c)
            p.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0], physicsClientId=c)
            for j in self.wheel_joints:
                p.resetJointState(self.body, j, 0.0, 0.0, physicsClientId=c)
            self._wheel_target = self._wheel_cmd = (0.0, 0.0)
            p.setJointMotorControlArray(
                self.body,
                self.wheel_joints,
                p.VELOCITY_CONTROL,
                targetVelocities=[0.0, 0.0],
                forces=[self.WHEEL_TORQUE] * 2,
                physicsClientId=c,
            )
        q = ARM_STOW if arm is None else arm
        for j, val in zip(self.arm_joints, q, strict=True):
            p.resetJointState(self.body, j, float(val), 0.0, physicsClientId=c)
        for j in self.finger_joints:
            p.resetJointState(self.body, j, FINGER_OPEN, 0.0, physicsClientId=c)
        self.drive(0.0, 0.0)
        self.set_arm_targets(q)
        self.set_gripper(FINGER_OPEN)
        if reset_odometry:
            self.sensors.reset_odometry()
        else:
            self.sensors.resync()

    def drive(self, v: float, omega: float) -> None:
        """Command forward speed ``v`` (m/s) and turn rate ``omega`` (rad/s) in the base frame."""
        v = float(np.clip(v, -self.MAX_SPEED, self.MAX_SPEED))
        omega = float(np.clip(omega, -self.MAX_TURN, self.MAX_TURN))
        c = self.client
        if not self.planar:
            g = self.geometry
            half = 0.5 * g.wheel_track * omega
            self._wheel_target = ((v - half) / g.wheel_radius, (v + half) / g.wheel_radius)
            return
        yaw = self.pose()[2]
        p.setJointMotorControlArray(
            self.body,
            self.base_joints,
            p.VELOCITY_CONTROL,
            targetVelocities=[v * math.cos(yaw), v * math.sin(yaw), omega],
            forces=[600.0, 600.0, 500.0],
            physicsClientId=c,
        )

    def pose(self) -> tuple[float, float, float]:
        """Ground truth: base pose ``(x, y, yaw)`` in the world (metres, radians)."""
        return self.sensors._frame()

    def velocity(self) -> tuple[float, float, float]:
        """Ground truth: world-frame base velocity ``(vx, vy, omega)``."""
        if self.planar:
            states = p.getJointStates(self.body, self.base_joints, physicsClientId=self.client)
            return tuple(float(s[1]) for s in states)  # type: ignore[return-value]
        lin, ang = p.getBaseVelocity(self.body, physicsClientId=self.client)
        return float(lin[0]), float(lin[1]), float(ang[2])

    def odometry(self) -> tuple[float, float, float]:
        """The wheel odometry's pose estimate (odometry frame: (0, 0, 0) where it was reset)."""
        return self.sensors.odometry.pose()

    def after_step(self, dt: float) -> None:
        """Read the wheel encoders and ramp the wheel speed commands (the world calls this
        after every physics step)."""
        self.sensors.update(dt)
        if self.pan_tilt is not None:
            self.pan_tilt.after_step(dt)
        if not self.planar and self._wheel_cmd != self._wheel_target:
            step = self.WHEEL_ACCEL * dt / self.geometry.wheel_radius
            self._wheel_cmd = tuple(
                c + float(np.clip(t - c, -step, step))
                for c, t in zip(self._wheel_cmd, self._wheel_target, strict=True)
            )
            p.setJointMotorControlArray(
                self.body,
                self.wheel_joints,
                p.VELOCITY_CONTROL,
                targetVelocities=list(self._wheel_cmd),
                forces=[self.WHEEL_TORQUE] * 2,
                physicsClientId=self.client,
            )

    def base_com(self) -> np.ndarray:
        """Ground truth: the base body's centre of mass in the world (where a push acts)."""
        if self.planar:
            return np.asarray(
                p.getLinkState(self.body, self.base_link, physicsClientId=self.client)[0]
            )
        return np.asarray(
            p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)[0]
        )

    def bumper_contacts(self) -> list[BumperContact]:
        """The bumper as the robot feels it: contact points and directions, no body ids."""
        return self.sensors.bumper()

    def bumper(self, ignore: set[int] | None = None) -> list[int]:
        """Ground truth: bodies touching the base, excluding ``ignore`` (for scoring/rewards)."""
        pts = p.getContactPoints(
            bodyA=self.body, linkIndexA=self.base_link, physicsClientId=self.client
        )
        ignore = ignore or set()
        return sorted({pt[2] for pt in pts if pt[2] != self.body and pt[2] not in ignore})

    def ranges(self) -> RangeReading:
        """Cast horizontal rays from the base edge at :attr:`RAY_BEARINGS_DEG` (with noise)."""
        return self.sensors.ranges()

    def mount_pan_tilt(self, platform: str, height_m: float | None = None) -> PanTiltHead:
        """Carry a pan/tilt camera aligned as on ``platform`` (``PAN_TILT_PLATFORMS``)."""
        self.pan_tilt = PanTiltHead(PAN_TILT_PLATFORMS[platform], height_m)
        return self.pan_tilt

    # ------------------------------------------------------------------------------- arm
    def arm_q(self) -> np.ndarray:
        states = p.getJointStates(self.body, self.arm_joints, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def set_arm_targets(self, q: np.ndarray, max_velocity: float | None = None) -> None:
        """Position-control the seven arm joints towards ``q``."""
        kwargs = {}
        if max_velocity is not None:
            kwargs["maxVelocity"] = max_velocity
        for j, val, effort in zip(self.arm_joints, q, self.arm_effort, strict=True):
            p.setJointMotorControl2(
                self.body,
                j,
                p.POSITION_CONTROL,
                targetPosition=float(val),
                force=effort,
                positionGain=0.3,
                velocityGain=1.0,
                physicsClientId=self.client,
                **kwargs,
            )

    def set_gripper(self, opening: float, force: float | None = None) -> None:
        """Command each finger to ``opening`` metres from the centre (0 closed, 0.04 open),
        with the URDF's finger effort unless ``force`` is given."""
        force = self.finger_effort if force is None else force
        for j in self.finger_joints:
            p.setJointMotorControl2(
                self.body,
                j,
                p.POSITION_CONTROL,
                targetPosition=opening,
                force=force,
                physicsClientId=self.client,
            )

    def gripper_opening(self) -> float:
        states = p.getJointStates(self.body, self.finger_joints, physicsClientId=self.client)
        return float(sum(s[0] for s in states))

    def gripper(self) -> GripperReading:
        """The gripper's own sensors: width and finger motor forces."""
        return self.sensors.gripper()

    def link_pose(self, link: int) -> tuple[np.ndarray, np.ndarray]:
        """World pose of a link's URDF frame: position and quaternion (x, y, z, w)."""
        if link == -1:
            pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
            rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
            return np.asarray(pos) - rot @ np.asarray(self._inertial_offset), np.asarray(orn)
        st = p.getLinkState(
            self.body, link, computeForwardKinematics=True, physicsClientId=self.client
        )
        return np.array(st[4]), np.array(st[5])

    def arm_base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        return self.link_pose(self.link_index["panda_link0"])

    def finger_contacts(self, body: int) -> int:
        """Ground truth: number of fingers touching ``body`` (for scoring)."""
        n = 0
        for link in self.finger_links:
            if p.getContactPoints(
                bodyA=self.body, bodyB=body, linkIndexA=link, physicsClientId=self.client
            ):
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
