"""The robot's geometry and motion limits, in one place.

The simulator builds the robot from these (:mod:`hybrid_nav.sim.assets`,
:class:`hybrid_nav.sim.robot.Robot`), the scenario schema checks a fixed start against them
(:data:`ROBOT_BASE_SIZE`) and the controllers and learners scale their normalised commands and
read their range rays by them. Pure data: this module imports nothing of the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
        return float(0.5 * (self.base_length**2 + self.base_width**2) ** 0.5)


GEOMETRY = RobotGeometry()
"""The robot's default geometry (``hybrid_nav.sim.assets.GEOMETRY`` is this object)."""

ROBOT_BASE_SIZE: tuple[float, float] = (GEOMETRY.base_length, GEOMETRY.base_width)
"""Length and width (m) of the default robot's base."""

MAX_SPEED = 0.8
"""The base's speed limit (m/s): a normalised forward command of 1 (``Robot.MAX_SPEED``)."""
MAX_TURN = 1.5
"""The base's turn-rate limit (rad/s): a normalised turn command of 1 (``Robot.MAX_TURN``)."""

RAY_BEARINGS_DEG = np.arange(-90.0, 91.0, 10.0)
"""Bearings (deg, left positive, 0 ahead) of the horizontal range rays cast from the base's
outline (``Robot.RAY_BEARINGS_DEG``); observation layouts hold one entry per ray."""
RAY_RANGE = 2.0
"""The range rays' reach (m): a normalised ray of 1 saw nothing (``Robot.RAY_RANGE``)."""
RAY_INSET = 0.03
"""Rays start this far inside the base outline (m)."""

ARM_STOW = np.array([0.0, -1.2, 0.0, -2.7, 0.0, 1.6, 0.785])
"""A stowed arm pose (rad): the hand folded above the base, clear of the mast and the cameras'
views (``hybrid_nav.sim.robot.ARM_STOW`` is this array)."""
