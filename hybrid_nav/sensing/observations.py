"""The observation encoders: what the robot sensed, as the numbers a navigation policy sees.

Shared by the Gymnasium tasks and the behaviour tree (through the phase encodings of
:mod:`hybrid_nav.sensing.phases`), so a controller trained on a task runs unchanged inside the
tree. Pure numpy: the encoders read percepts and the world's known dimensions, never a pose.

Approach observation (26 floats, :func:`approach_observation`):
    0-5   landmark from the omnidirectional camera (``LandmarkObservation.as_vector``):
          in_sight, sin(bearing), cos(bearing), elevation/90, apparent size x100, range/10
    6-24  range rays at bearings -90..90 degrees (every 10), divided by the ray range (1 = nothing)
    25    bumper (1 when the base touches something)

Dock observation (6 floats, :func:`dock_observation`), the state variables of the lecture's
docking example, measured by the robot's own sensors:
    0     distance from the base's front to the table face (m, a line fit of the range rays)
    1     direction of the face normal relative to the heading (rad; 0 = square on)
    2     landmark bearing (rad; 0 when not seen): from the forward (standard) camera when it
          sees the landmark, as the lecture's Phase III does, else from the omni camera
    3     landmark in sight (0/1)
    4     where the landmark's bearing line meets the face, along the face from the robot's
          foot point (m, left positive): the lateral offset to correct
    5     bumper (1 when the base touches something)

Pan/tilt approach observation (29 floats, :func:`pan_tilt_observation`; layout in
:mod:`hybrid_nav.tasks.pan_tilt`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from hybrid_nav.readings import BumperContact, NavPercept, PanTiltPercept, RangeReading
from hybrid_nav.sensing.faces import fit_face

if TYPE_CHECKING:
    from hybrid_nav.sim.world import World

APPROACH_OBS_DIM = 6 + 19 + 1
DOCK_OBS_DIM = 6


def approach_observation(percept: NavPercept) -> np.ndarray:
    """The 26-float approach observation (layout in the module docstring)."""
    r = percept.ranges
    return np.concatenate(
        [
            percept.landmark.as_vector().astype(np.float32),
            (r.distances / r.max_range).astype(np.float32),
            np.array([1.0 if percept.bumper else 0.0], dtype=np.float32),
        ]
    )


def dock_observation(world: World, percept: NavPercept) -> np.ndarray:
    """The 6-float dock observation (layout in the module docstring)."""
    g = world.robot.geometry
    lm, cam_x = percept.landmark, g.mast_x
    if percept.forward is not None and percept.forward.in_sight:
        lm, cam_x = percept.forward, g.forward_camera_x
    face = fit_face(
        percept.ranges,
        lm.bearing_deg if lm.in_sight else None,
        g.base_length / 2,
        g.base_width / 2,
        camera_x=cam_x,
        setback=world.landmark_setback,
        table_half_width=world.table.width / 2,
    )
    bearing = math.radians(lm.bearing_deg) if lm.in_sight else 0.0
    bump = 1.0 if percept.bumper else 0.0
    if not face.found:
        return np.array(
            [percept.ranges.max_range, 0.0, bearing, float(lm.in_sight), 0.0, bump],
            dtype=np.float32,
        )
    return np.array(
        [
            face.distance - g.base_length / 2,
            face.normal,
            bearing,
            float(lm.in_sight),
            face.landmark_offset,
            bump,
        ],
        dtype=np.float32,
    )


def pan_tilt_observation(
    pt: PanTiltPercept, ranges: RangeReading, bumper: list[BumperContact]
) -> np.ndarray:
    """The 29-float pan/tilt approach observation (layout in the module docstring)."""
    head = np.array([0.0, 0.0, 0.0, 0.0, pt.pan_deg / 180.0, pt.tilt_deg / 90.0, 0.0, 0.0, 0.0])
    lm = pt.landmark
    if lm.in_sight:
        b = math.radians(pt.bearing_deg)
        head[:4] = (1.0, pt.x, pt.y, min(lm.apparent_size * 10.0, 1.0))
        head[6:] = (
            math.sin(b),
            math.cos(b),
            0.0 if math.isnan(pt.range_m) else min(pt.range_m / 10.0, 1.0),
        )
    return np.concatenate(
        [head, ranges.distances / ranges.max_range, [1.0 if bumper else 0.0]]
    ).astype(np.float32)
