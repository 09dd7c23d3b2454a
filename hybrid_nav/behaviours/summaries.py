"""JSON-friendly summaries of what the behaviours sense (the blackboard and ticks.jsonl)."""

from __future__ import annotations

import math
from typing import Any

from hybrid_nav.perception import LandmarkObservation


def landmark_summary(obs: LandmarkObservation | None) -> dict[str, Any] | None:
    """The landmark observation as JSON-friendly numbers (for the blackboard and ticks.jsonl)."""
    if obs is None:
        return None
    if not obs.in_sight:
        return {"in_sight": False}
    rng = None if math.isnan(obs.range_m) else round(float(obs.range_m), 3)
    return {"in_sight": True, "bearing_deg": round(float(obs.bearing_deg), 2), "range_m": rng}
