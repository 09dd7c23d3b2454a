"""``back_off_odometry``: a plain py_trees behaviour registered with ``hybrid_nav.behaviour``.

Its ``__init__``'s typed keyword arguments are its scenario parameters::

    - back_off_odometry: {distance_m: 0.4, speed: 0.3, timeout_s: 8}
"""

from __future__ import annotations

import math
from typing import Annotated

import py_trees
from py_trees.common import Access, Status
from pydantic import Field

import hybrid_nav


@hybrid_nav.behaviour("back_off_odometry")
class BackOffOdometry(py_trees.behaviour.Behaviour):
    """Reverse straight until the wheel odometry says the base moved distance_m, then stop.

    Reads /episode (the robot's odometry and drive). SUCCESS once the odometry has moved
    ``distance_m`` from where the behaviour started; FAILURE after ``timeout_s`` sim seconds.
    """

    def __init__(
        self,
        name: str,
        distance_m: Annotated[float, Field(gt=0, description="how far to reverse (m)")] = 0.4,
        speed: Annotated[float, Field(gt=0, le=1, description="normalised speed")] = 0.3,
        timeout_s: float = 10.0,
    ) -> None:
        super().__init__(name=name)
        self.distance_m, self.speed, self.timeout_s = distance_m, speed, timeout_s
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key="/episode", access=Access.READ)

    def initialise(self) -> None:
        ctx = self.bb.get("/episode")
        self._start = ctx.odometry()[:2]
        self._until = ctx.time + self.timeout_s

    def update(self) -> Status:
        ctx = self.bb.get("/episode")
        x, y, _ = ctx.odometry()
        if math.hypot(x - self._start[0], y - self._start[1]) >= self.distance_m:
            ctx.stop()
            return Status.SUCCESS
        if ctx.time >= self._until - 1e-9:
            ctx.stop()
            self.feedback_message = f"did not reverse {self.distance_m} m in {self.timeout_s} s"
            return Status.FAILURE
        ctx.drive(-self.speed, 0.0)
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        ctx = self.bb.get("/episode") if self.bb.exists("/episode") else None
        if ctx is not None and new_status == Status.INVALID:
            ctx.stop()
