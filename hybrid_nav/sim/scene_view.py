"""A third-person view of a world: what a task's ``render()`` shows (TinyRenderer, headless).

The camera follows the robot: behind it and above, looking past it along its heading, so the
robot (links included: nothing is hidden), what is ahead of it and, for a docked robot, the
table, the can and the arm all show. The robot's pose places the camera; no sensor is read and
no sensor noise is drawn, so rendering never changes an episode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

SCENE_PX = (160, 120)
"""Default width, height of a scene render (small: a render costs a few milliseconds)."""


@dataclass(frozen=True)
class ChaseCamera:
    """Where the third-person camera sits relative to the robot's base (metres, degrees).

    Attributes:
        back_m: distance behind the base along its heading.
        side_m: offset to the robot's left (negative: right).
        height_m: eye height above the floor.
        ahead_m: the point looked at, this far ahead of the base.
        target_height_m: the height of the point looked at.
        vfov_deg: vertical field of view.
    """

    back_m: float = 1.8
    side_m: float = 0.6
    height_m: float = 1.6
    ahead_m: float = 0.6
    target_height_m: float = 0.4
    vfov_deg: float = 60.0


CHASE = ChaseCamera()
"""Following a driving robot."""
ARM_VIEW = ChaseCamera(
    back_m=0.9, side_m=0.9, height_m=1.3, ahead_m=0.45, target_height_m=0.75, vfov_deg=55.0
)
"""Beside and behind a robot docked at the table: the arm, the can and the table top."""


def render_scene(
    client: int,
    pose: tuple[float, float, float],
    width: int = SCENE_PX[0],
    height: int = SCENE_PX[1],
    camera: ChaseCamera = CHASE,
) -> np.ndarray:
    """An RGB image (``height x width x 3``, uint8) of the world on ``client`` from ``camera``
    placed relative to a robot at ``pose`` (x, y metres, yaw radians)."""
    x, y, yaw = (float(v) for v in pose)
    c, s = math.cos(yaw), math.sin(yaw)
    eye = [
        x - camera.back_m * c - camera.side_m * s,
        y - camera.back_m * s + camera.side_m * c,
        camera.height_m,
    ]
    target = [x + camera.ahead_m * c, y + camera.ahead_m * s, camera.target_height_m]
    view = p.computeViewMatrix(eye, target, [0.0, 0.0, 1.0])
    proj = p.computeProjectionMatrixFOV(camera.vfov_deg, width / height, 0.05, 30.0)
    _, _, rgba, _, _ = p.getCameraImage(
        int(width),
        int(height),
        view,
        proj,
        shadow=0,
        renderer=p.ER_TINY_RENDERER,
        flags=p.ER_NO_SEGMENTATION_MASK,
        physicsClientId=client,
    )
    return np.ascontiguousarray(
        np.asarray(rgba, dtype=np.uint8).reshape(int(height), int(width), 4)[:, :, :3]
    )
