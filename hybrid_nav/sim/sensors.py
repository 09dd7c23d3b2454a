"""The robot's own sensors, as a robot has them: what its decision path may read.

:class:`BodySensors` reads the robot's body in PyBullet the way its hardware would and nothing
else: range rays cast from the base's edge, bumper contacts (any body, as a contact point and
the direction it was hit from, in the robot frame; never which body), wheel encoders
integrated into odometry (:class:`WheelOdometry`, which drifts), arm joint states, the gripper's
width and its finger motor forces. It holds the PyBullet client and the robot's own body and
joint indices, never the :class:`~hybrid_nav.sim.world.World`, the robot object (whose pose is
the simulator's truth) or another body's id.

:class:`SensorPort` is the runner-side end of the sealed facade a controller holds
(:class:`~hybrid_nav.sealed.RobotSensors`): it answers the facade's calls from the robot's
sensors. The readings themselves are plain data (:mod:`hybrid_nav.readings`).

Sensor noise (:class:`SensorNoise`, the scenario's ``world.robot.noise``) is drawn from a seeded
``numpy.random.Generator``:

* ``rays_m``: standard deviation of the Gaussian range noise (m);
* ``image``: standard deviation of the Gaussian pixel noise (8-bit levels) on camera images;
* ``odometry``: relative wheel-travel error: each wheel's effective radius is off by a fixed
  N(0, odometry) factor for the episode (miscalibration, the drift) and every encoder reading
  by a further N(0, odometry) (jitter).
"""

from __future__ import annotations

import functools
import math
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
import pybullet as p

from hybrid_nav.readings import BumperContact, GripperReading, RangeReading
from hybrid_nav.sealed import RobotSensors, seal
from hybrid_nav.sim.camera import ForwardCamera, WristCamera

__all__ = [
    "BodySensors",
    "BumperContact",
    "GripperReading",
    "NO_NOISE",
    "RangeReading",
    "RobotSensors",
    "SensorNoise",
    "SensorPort",
    "WheelOdometry",
]


@dataclass(frozen=True)
class SensorNoise:
    """Noise levels of the robot's sensors (see the module docstring); zeros switch it off."""

    rays_m: float = 0.005
    image: float = 2.0
    odometry: float = 0.01


NO_NOISE = SensorNoise(0.0, 0.0, 0.0)


@dataclass
class WheelOdometry:
    """Dead reckoning from two wheel encoders (differential-drive kinematics), odometry frame.

    Per step, wheel travels ``dl``, ``dr`` give ``ds = (dl + dr) / 2`` and
    ``dtheta = (dr - dl) / track``; the pose integrates ``x += ds cos(theta + dtheta / 2)``,
    ``y += ds sin(theta + dtheta / 2)``, ``theta += dtheta`` (midpoint rule). The frame starts at
    (0, 0, 0) wherever the robot is put down.
    """

    track: float
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    distance: float = 0.0
    """Total travel the encoders counted (m)."""

    def integrate(self, dl: float, dr: float) -> None:
        ds = 0.5 * (dl + dr)
        dth = (dr - dl) / self.track
        mid = self.yaw + 0.5 * dth
        self.x += ds * math.cos(mid)
        self.y += ds * math.sin(mid)
        self.yaw = math.atan2(math.sin(self.yaw + dth), math.cos(self.yaw + dth))
        self.distance += 0.5 * (abs(dl) + abs(dr))

    def reset(self) -> None:
        self.x = self.y = self.yaw = self.distance = 0.0

    def pose(self) -> tuple[float, float, float]:
        return self.x, self.y, self.yaw


@dataclass
class _Layout:
    """The robot's own indices (ints only): what the sensor hardware is wired to."""

    client: int
    body: int
    base_link: int
    base_joints: list[int]
    wheel_joints: list[int]
    arm_joints: list[int]
    finger_joints: list[int]
    half_length: float
    half_width: float
    ray_z: float
    wheel_radius: float
    track: float
    inertial_offset: tuple[float, float, float]
    planar: bool


class BodySensors:
    """The robot's sensors, reading its own body only (see the module docstring)."""

    RAY_BEARINGS_DEG = np.arange(-90.0, 91.0, 10.0)
    RAY_RANGE = 2.0
    RAY_INSET = 0.03
    """Rays start this far inside the base outline (m): see :meth:`ranges`."""

    def __init__(
        self, layout: _Layout, noise: SensorNoise = NO_NOISE, rng: np.random.Generator | None = None
    ) -> None:
        self._l = layout
        self.noise = noise
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self.odometry = WheelOdometry(layout.track)
        self._scale = (1.0, 1.0)
        self._last_enc: tuple[float, float] | None = None
        self._ray_edge: np.ndarray | None = None
        self.reseed(self._rng)

    def reseed(self, rng: np.random.Generator, noise: SensorNoise | None = None) -> None:
        """New noise draws (and the episode's wheel-radius miscalibration) from ``rng``."""
        if noise is not None:
            self.noise = noise
        self._rng = rng
        s = self.noise.odometry
        self._scale = (
            (1.0 + float(rng.normal(0.0, s)), 1.0 + float(rng.normal(0.0, s)))
            if s > 0
            else (1.0, 1.0)
        )

    # ------------------------------------------------------------------ the body's own frame
    def _frame(self) -> tuple[float, float, float]:
        """Where the sensors are mounted (the base frame), to cast rays from: (x, y, yaw)."""
        lay = self._l
        if lay.planar:
            st = p.getJointStates(lay.body, lay.base_joints, physicsClientId=lay.client)
            yaw = st[2][0]
            return st[0][0], st[1][0], math.atan2(math.sin(yaw), math.cos(yaw))
        pos, orn = p.getBasePositionAndOrientation(lay.body, physicsClientId=lay.client)
        rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        origin = np.asarray(pos) - rot @ np.asarray(lay.inertial_offset)
        return float(origin[0]), float(origin[1]), math.atan2(rot[1, 0], rot[0, 0])

    # ------------------------------------------------------------------ range rays
    def ranges(self) -> RangeReading:
        """Horizontal rays from the base's edge at :attr:`RAY_BEARINGS_DEG`, with range noise.

        Distances are measured from just outside the base outline (0 = touching). The rays are
        cast from ``RAY_INSET`` inside the base (the sensors sit behind the bumper shell): a ray
        that starts inside a body does not see it, so a ray starting on the outline would miss
        a face the bumper is pressed against."""
        lay = self._l
        x, y, yaw = self._frame()
        inset = self.RAY_INSET
        if self._ray_edge is None:  # the outline's distance along each ray (fixed)
            self._ray_edge = (
                np.array(
                    [
                        _edge_distance(b, lay.half_length, lay.half_width)
                        for b in np.radians(self.RAY_BEARINGS_DEG)
                    ]
                )
                - inset
            )
        a = yaw + np.radians(self.RAY_BEARINGS_DEG)
        d = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)
        starts = np.array([x, y, lay.ray_z]) + d * self._ray_edge[:, None]
        ends = starts + d * (self.RAY_RANGE + inset)
        hits = p.rayTestBatch(starts.tolist(), ends.tolist(), physicsClientId=lay.client)
        dist = np.array(
            [
                max(0.0, h[2] * (self.RAY_RANGE + inset) - inset) if h[0] >= 0 else self.RAY_RANGE
                for h in hits
            ]
        )
        if self.noise.rays_m > 0:
            hit = dist < self.RAY_RANGE
            dist = np.where(hit, dist + self._rng.normal(0.0, self.noise.rays_m, dist.shape), dist)
            dist = np.clip(dist, 0.0, self.RAY_RANGE)
        return RangeReading(self.RAY_BEARINGS_DEG.copy(), dist, self.RAY_RANGE)

    # ------------------------------------------------------------------ bumper
    def bumper(self) -> list[BumperContact]:
        """Contacts on the base (any body), in the robot frame; no body ids."""
        lay = self._l
        pts = p.getContactPoints(
            bodyA=lay.body, linkIndexA=lay.base_link, physicsClientId=lay.client
        )
        x, y, yaw = self._frame()
        c, s = math.cos(yaw), math.sin(yaw)
        out = []
        for pt in pts:
            if pt[2] == lay.body:
                continue
            px, py = pt[5][0] - x, pt[5][1] - y
            # contact normal points from B to A: the push on the base
            nx, ny = pt[7][0], pt[7][1]
            norm = math.hypot(nx, ny)
            if norm < 1e-6:
                continue
            out.append(
                BumperContact(
                    (c * px + s * py, -s * px + c * py),
                    ((c * nx + s * ny) / norm, (-s * nx + c * ny) / norm),
                    float(pt[9]),
                )
            )
        return out

    # ------------------------------------------------------------------ wheel odometry
    def _wheel_travel(self, dt: float) -> tuple[float, float] | None:
        """The wheels' travel this step (m), from the encoders (diff drive) or, on the planar
        base, from the virtual joints' velocities mapped onto two virtual wheels."""
        lay = self._l
        if lay.planar:
            st = p.getJointStates(lay.body, lay.base_joints, physicsClientId=lay.client)
            vx, vy, om = st[0][1], st[1][1], st[2][1]
            yaw = st[2][0]
            v = math.cos(yaw) * vx + math.sin(yaw) * vy
            half = 0.5 * lay.track * om
            return (v - half) * dt, (v + half) * dt
        st = p.getJointStates(lay.body, lay.wheel_joints, physicsClientId=lay.client)
        enc = (st[0][0], st[1][0])
        last, self._last_enc = self._last_enc, enc
        if last is None:
            return None
        r = lay.wheel_radius
        return (enc[0] - last[0]) * r, (enc[1] - last[1]) * r

    def update(self, dt: float) -> None:
        """Read the encoders once (called every physics step) and integrate the odometry."""
        travel = self._wheel_travel(dt)
        if travel is None:
            return
        dl, dr = travel[0] * self._scale[0], travel[1] * self._scale[1]
        s = self.noise.odometry
        if s > 0 and (dl != 0.0 or dr != 0.0):
            jitter = self._rng.normal(0.0, s, 2)
            dl, dr = dl * (1.0 + jitter[0]), dr * (1.0 + jitter[1])
        self.odometry.integrate(dl, dr)

    def reset_odometry(self) -> None:
        self.odometry.reset()
        self.resync()

    def resync(self) -> None:
        """Take the encoders' present counts as the reference (after the wheels were reset)."""
        self._last_enc = None
        self._wheel_travel(0.0)

    # ------------------------------------------------------------------ arm and gripper
    def arm_q(self) -> np.ndarray:
        lay = self._l
        st = p.getJointStates(lay.body, lay.arm_joints, physicsClientId=lay.client)
        return np.array([s[0] for s in st])

    def gripper(self) -> GripperReading:
        """Finger width (sum of the two finger joints) and the finger motors' forces: the
        position motors push with up to their force limit against whatever stops them."""
        lay = self._l
        st = p.getJointStates(lay.body, lay.finger_joints, physicsClientId=lay.client)
        return GripperReading(float(st[0][0] + st[1][0]), (float(-st[0][3]), float(-st[1][3])))

    # ------------------------------------------------------------------ cameras
    def image_noise(self, rgb: np.ndarray) -> np.ndarray:
        """The camera's pixel noise added to a rendered image (uint8 in, uint8 out)."""
        if self.noise.image <= 0:
            return rgb
        # rgb + N(0, sigma), rounded and clipped, is rgb + k clipped, k a rounded Gaussian:
        # k drawn by table lookup from 16-bit uniforms (3.5x faster than normals, the same
        # distribution to 2^-16)
        n = _rounded_gaussian_table(self.noise.image)[
            self._rng.integers(0, 65536, rgb.shape, dtype=np.uint16)
        ]
        n += rgb
        np.clip(n, 0, 255, out=n)
        return n.astype(np.uint8)


@functools.lru_cache(maxsize=8)
def _rounded_gaussian_table(sigma: float) -> np.ndarray:
    """``table[u]`` for ``u`` uniform on 0..65535 is ``round(N(0, sigma))`` (int16): the
    inverse of the rounded Gaussian's cumulative distribution, P(k) = Phi((k + 1/2) / sigma) -
    Phi((k - 1/2) / sigma)."""
    k_max = int(math.ceil(8 * sigma)) + 1
    ks = np.arange(-k_max, k_max + 1)
    cdf = np.array([0.5 * (1.0 + math.erf((k + 0.5) / (sigma * math.sqrt(2.0)))) for k in ks])
    table = ks[np.minimum(np.searchsorted(cdf * 65536.0, np.arange(65536) + 0.5), len(ks) - 1)]
    table = table.astype(np.int16)
    table.setflags(write=False)
    return table


def _edge_distance(bearing: float, half_length: float, half_width: float) -> float:
    """Distance from the base centre to its outline (+5 mm) along ``bearing``."""
    hx, hy = half_length + 0.005, half_width + 0.005
    c, s = abs(math.cos(bearing)), abs(math.sin(bearing))
    tx = hx / c if c > 1e-6 else math.inf
    ty = hy / s if s > 1e-6 else math.inf
    return min(tx, ty)


@dataclass
class _Latest:
    """Camera products the episode publishes once per sensing step (frames, detections)."""

    omni: object = None
    forward: object = None
    omni_landmark: object = None
    forward_landmark: object = None


def sensor_facade(robot: Any) -> RobotSensors:
    """A new sealed sensor facade of ``robot`` (a :class:`~hybrid_nav.sim.robot.Robot`)."""
    return SensorPort(robot).facade


class SensorPort:
    """The runner-side end of one :class:`~hybrid_nav.sealed.RobotSensors` facade: it reads the
    robot's own sensors (:class:`BodySensors`, the cameras) when the facade is called, and keeps
    the camera products the episode publishes. The facade holds only this port's number
    (:mod:`hybrid_nav._ports`), so nothing reachable from it leads here."""

    def __init__(self, robot: Any) -> None:
        # in the call: no module global of the sensors leads to the ports (honest sensing)
        from hybrid_nav import _ports

        self._robot = weakref.ref(robot)
        self._latest = _Latest()
        self.arm_urdf = robot.urdf_path
        self.geometry = robot.geometry
        _ports.keep(robot, self)  # alive as long as the robot (which it holds weakly)
        self.facade: RobotSensors = seal(RobotSensors, self)
        """The sealed facade a controller gets."""

    def _the_robot(self) -> Any:
        robot = self._robot()
        if robot is None:
            raise RuntimeError("this facade's robot is gone")
        return robot

    def ranges(self) -> RangeReading:
        return self._the_robot().sensors.ranges()

    def bumper(self) -> list[BumperContact]:
        return self._the_robot().sensors.bumper()

    def odometry(self) -> tuple[float, float, float]:
        return self._the_robot().sensors.odometry.pose()

    def arm_q(self) -> np.ndarray:
        return self._the_robot().sensors.arm_q()

    def gripper(self) -> GripperReading:
        return self._the_robot().sensors.gripper()

    def wrist_depth(self) -> Any:
        """Render the wrist depth camera now (:class:`~hybrid_nav.sim.camera.WristCamera`)."""
        return WristCamera(self._the_robot()).render()

    def forward_picture(self, width: int = 160, height: int = 120) -> Any:
        """Render the forward camera now at ``width`` x ``height`` (a
        :class:`~hybrid_nav.sim.camera.Frame`, with the camera's pixel noise), for a behaviour
        that needs its own picture size (visual homing's 160 x 120 snapshots)."""
        return ForwardCamera(self._the_robot(), width, height).render()

    def omni_frame(self) -> object:
        return self._latest.omni

    def forward_frame(self) -> object:
        return self._latest.forward

    def omni_landmark(self) -> object:
        return self._latest.omni_landmark

    def forward_landmark(self) -> object:
        return self._latest.forward_landmark

    def publish(
        self,
        omni: object = None,
        forward: object = None,
        omni_landmark: object = None,
        forward_landmark: object = None,
    ) -> None:
        """The episode's sensing step hands over what the cameras just produced."""
        lt = self._latest
        if omni is not None:
            lt.omni = omni
        if forward is not None:
            lt.forward = forward
        if omni_landmark is not None:
            lt.omni_landmark = omni_landmark
        if forward_landmark is not None:
            lt.forward_landmark = forward_landmark
