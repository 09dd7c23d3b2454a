"""``parked``: a success condition registered with ``hybrid_nav.success_condition``.

Scored on ground truth at the end of the episode (as every success condition): the robot
stands between ``min_gap_m`` and ``max_gap_m`` back from the table's front face, within
``max_off_m`` of its centre line and facing it within ``max_yaw_deg``.
"""

from __future__ import annotations

import math
from typing import Any

import hybrid_nav


@hybrid_nav.success_condition("parked")
def parked(
    truth: Any,
    *,
    min_gap_m: float = 0.2,
    max_gap_m: float = 0.8,
    max_off_m: float = 0.3,
    max_yaw_deg: float = 25.0,
) -> bool:
    """The robot ends parked in front of the table (a gap in range, facing it)."""
    world = truth.world
    x, y, yaw = truth.pose()
    half = world.robot.geometry.base_length / 2
    fx, fy = x + half * math.cos(yaw), y + half * math.sin(yaw)  # the base's front
    lx, ly = world.table.to_local(fx, fy)
    gap = -world.table.depth / 2 - lx
    yaw_err = math.degrees((yaw - world.table.yaw + math.pi) % (2 * math.pi) - math.pi)
    return min_gap_m <= gap <= max_gap_m and abs(ly) <= max_off_m and abs(yaw_err) <= max_yaw_deg
