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

from hybrid_nav.sensing.geometry import RobotGeometry as _RobotGeometry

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


RobotGeometry = _RobotGeometry
"""The base's dimensions (:class:`hybrid_nav.sensing.geometry.RobotGeometry`, one class)."""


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


@dataclass
class PanTiltPercept:
    """The landmark in the pan/tilt image and the head's angles (degrees), as sensed."""

    landmark: LandmarkObservation
    pan_deg: float
    tilt_deg: float
    x: float
    """Image position of the landmark, right positive, in [-1, 1] (0 when not seen)."""
    y: float
    """Image position of the landmark, up positive, in [-1, 1] (0 when not seen)."""
    bearing_deg: float
    """From the base (pan + the pixel's bearing), left positive."""
    range_m: float
    """Estimated horizontal distance (nan when not seen)."""
