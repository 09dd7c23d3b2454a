"""``dock.gentle``: a dock controller that wraps the built-in scripted one.

It builds ``scripted`` through ``hybrid_nav.make_controller`` and slows its forward speed as the
sensed gap to the table face closes (observation entry ``face.gap_m`` of the dock phase, from
the robot's range rays): the same docking, a softer arrival.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import Field

import hybrid_nav


@hybrid_nav.controller("dock", "gentle")
class GentleDock(hybrid_nav.Controller):
    """Scripted docking, its forward speed scaled down within slow_within_m of the face."""

    class Params(hybrid_nav.ControllerParams):
        slow_within_m: float = Field(0.3, gt=0, description="start slowing this close (m)")
        min_factor: float = Field(0.4, gt=0, le=1, description="speed factor at contact")
        max_v: float = Field(0.3, gt=0, le=1, description="the scripted dock's top speed")

    def __init__(
        self, slow_within_m: float = 0.3, min_factor: float = 0.4, max_v: float = 0.3
    ) -> None:
        self.slow_within_m, self.min_factor = slow_within_m, min_factor
        self.inner = hybrid_nav.make_controller("dock", "scripted", max_v=max_v)

    def reset(self, context: Any) -> None:
        super().reset(context)
        self.inner.reset(context)

    def act(self, obs: Any) -> np.ndarray:
        action = np.asarray(self.inner.act(obs), dtype=float).copy()
        gap = float(obs[0])  # face.gap_m: the sensed distance to the table face
        factor = float(np.clip(gap / self.slow_within_m, self.min_factor, 1.0))
        if action[0] > 0:
            action[0] *= factor
        return action

    @property
    def done(self) -> bool:
        return self.inner.done

    @property
    def failure(self) -> str | None:
        return self.inner.failure
