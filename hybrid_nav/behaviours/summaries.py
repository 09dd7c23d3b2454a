"""What the behaviours put on the blackboard besides the percept: JSON-friendly records (they
go into ticks.jsonl as they are), typed."""

from __future__ import annotations

import math
from typing import TypedDict

from hybrid_nav.perception import LandmarkObservation


class LandmarkSummary(TypedDict, total=False):
    """``/landmark`` and ``/forward_landmark``: ``{"in_sight": False}`` or the bearing (deg,
    robot frame) and range (m; None when unknown) of the landmark seen."""

    in_sight: bool
    bearing_deg: float
    range_m: float | None


class Sighting(TypedDict):
    """``/sighting``: where the landmark was last seen (odometry frame, m) and from where."""

    t: float
    """Sim time of the picture (s)."""
    from_xy: tuple[float, float]
    """The omni camera's position then."""
    landmark_xy: tuple[float, float]
    """The landmark's position as seen."""


class SensorVerdict(TypedDict):
    """``/sensor_check``: Phase IV's verdict on the docked pose (m, deg)."""

    ok: bool
    reasons: list[str]
    distance_m: float
    face_deg: float
    contact: bool
    bearing_deg: float | None
    plate_height_m: float | None
    look_alike: bool


class GraspCheck(TypedDict):
    """``/grasp_check``: the last gripper reading of ``verify_lift`` (m, N)."""

    width_m: float
    forces_n: list[float]


def landmark_summary(obs: LandmarkObservation | None) -> LandmarkSummary | None:
    """The landmark observation as JSON-friendly numbers (for the blackboard and ticks.jsonl)."""
    if obs is None:
        return None
    if not obs.in_sight:
        return {"in_sight": False}
    rng = None if math.isnan(obs.range_m) else round(float(obs.range_m), 3)
    return {"in_sight": True, "bearing_deg": round(float(obs.bearing_deg), 2), "range_m": rng}
