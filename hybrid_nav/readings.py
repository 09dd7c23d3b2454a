"""The robot's readings as plain data: what a sensor call hands the decision path.

Range rays, bumper contacts, the gripper's joint sensors, camera frames, the percept of one
sensing step and the robot's own dimensions. This module imports nothing of the simulator, so
no reading (its class, its methods' globals) leads to a PyBullet client, a body, the World or a
true pose; the simulator's modules build these (and re-export them under their old names).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from hybrid_nav.perception import LandmarkObservation


@dataclass
class RangeReading:
    """Distances (m) along horizontal rays from the base, at bearings in degrees (robot frame)."""

    bearings_deg: np.ndarray
    distances: np.ndarray
    max_range: float


@dataclass(frozen=True)
class BumperContact:
    """One bumper contact, in the robot frame (x ahead, y left), as a tactile skin reports it.

    ``point`` is where the base is touched (m), ``normal`` the unit direction of the push on the
    base (pointing into the base, away from whatever touches it), ``force`` the normal force (N).
    """

    point: tuple[float, float]
    normal: tuple[float, float]
    force: float

    @property
    def bearing_deg(self) -> float:
        """The direction the base was hit from (deg, robot frame; 0 = ahead)."""
        return math.degrees(math.atan2(-self.normal[1], -self.normal[0]))


@dataclass
class GripperReading:
    """The gripper as its joint sensors see it: width between the fingers (m) and each finger
    motor's force (N, closing positive)."""

    width: float
    forces: tuple[float, float]


@dataclass
class Frame:
    """One camera image: RGB (HxWx3 uint8) and optionally the segmentation (HxW int32 body ids)."""

    rgb: np.ndarray
    segmentation: np.ndarray | None = None
    faces: tuple[int, ...] | None = None
    """The omni faces rendered (:meth:`OmniCamera.render` with ``faces``); ``None``: all (or a
    perspective camera). Columns of faces not rendered are black and carry no noise."""


@dataclass
class DepthFrame:
    """A wrist-camera image: RGB, depth (m along the optical axis), the pinhole intrinsics and
    the camera pose ``T_base_cam`` in the arm base frame (from the robot's own link frames,
    i.e. forward kinematics of the measured joints)."""

    rgb: np.ndarray
    depth: np.ndarray
    focal_px: float
    T_base_cam: np.ndarray
    """4x4; camera axes: x right in the image, y down, z along the view (OpenCV convention)."""


@dataclass(frozen=True)
class RobotGeometry:
    """Dimensions of the mobile base (metres), in the base frame (x forward, z up)."""

    base_length: float = 0.60
    base_width: float = 0.50
    base_height: float = 0.28
    ground_clearance: float = 0.03
    mast_x: float = -0.26
    camera_height: float = 1.0
    """Height of the omnidirectional camera above the floor."""
    arm_mount_x: float = 0.12
    forward_camera_x: float = -0.18
    forward_camera_height: float = 0.8
    forward_camera_pitch_deg: float = 15.0
    """Downward pitch of the forward camera."""
    base: str = "planar"
    """``planar`` (virtual joints) or ``diff_drive`` (two wheels and casters)."""
    wheel_radius: float = 0.06
    wheel_track: float = 0.42
    """Distance between the two wheels' contact points (m)."""
    wheel_width: float = 0.04
    caster_x: float = 0.24
    """Casters at +-caster_x on the base's centre line."""
    diff_drive_mass: float = 90.0
    """Mass of the wheeled base's body (kg): drives and batteries under a Panda, as on the
    wheeled bases that carry one (the planar base keeps 30 kg)."""

    @property
    def base_top(self) -> float:
        return self.ground_clearance + self.base_height

    @property
    def footprint_radius(self) -> float:
        return 0.5 * (self.base_length**2 + self.base_width**2) ** 0.5


@dataclass
class NavPercept:
    """One sensing step: omnidirectional landmark, range rays, bumper, simulated time.

    ``bumper`` holds the base's contacts as the robot feels them (point and direction in the
    robot frame, :class:`~hybrid_nav.sim.sensors.BumperContact`), never which body touched it.
    """

    landmark: LandmarkObservation
    ranges: RangeReading
    bumper: list[BumperContact]
    time: float
    panorama: np.ndarray | None = None
    forward: LandmarkObservation | None = None
    """The landmark in the forward camera, when :meth:`NavSensors.sense` was asked for it."""
