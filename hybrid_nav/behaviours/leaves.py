"""Small leaves: back away from the table, a sim-clock wait, stop the base."""

from __future__ import annotations

from py_trees.common import Status
from pydantic import Field

from hybrid_nav.behaviours.base import LibraryBehaviour
from hybrid_nav.behaviours.registry import BehaviourParams, behaviour


@behaviour("retreat")
class Retreat(LibraryBehaviour):
    """Back away from the table by ``distance_m`` (sim-clock timed), then stop.

    Reads /episode. Writes /phase. SUCCESS when done.
    """

    phase = "retreat"

    class Params(BehaviourParams):
        distance_m: float = Field(0.4, gt=0, description="how far to back off")
        speed: float = Field(0.25, gt=0, le=1, description="normalised reverse speed")

    def on_start(self) -> None:
        prm = self.params
        self._until = self.ctx.time + prm.distance_m / (prm.speed * self.ctx.max_speed)

    def step(self) -> Status:
        if self.ctx.time >= self._until - 1e-9:
            self.ctx.stop()
            return Status.SUCCESS
        self.ctx.drive(-self.params.speed, 0.0)
        return Status.RUNNING


@behaviour("wait")
class Wait(LibraryBehaviour):
    """A simulation-clock timer: RUNNING for ``seconds`` sim seconds, then SUCCESS.

    Reads /episode. Writes nothing. (py_trees' own Timer reads wall time.)
    """

    class Params(BehaviourParams):
        seconds: float = Field(1.0, ge=0, description="sim seconds to wait")

    def on_start(self) -> None:
        self._until = self.ctx.time + self.params.seconds

    def step(self) -> Status:
        return Status.SUCCESS if self.ctx.time >= self._until - 1e-9 else Status.RUNNING


@behaviour("stop_robot")
class StopRobot(LibraryBehaviour):
    """Command the base to stand still. Reads /episode. Always SUCCESS."""

    class Params(BehaviourParams):
        pass

    def step(self) -> Status:
        self.ctx.stop()
        return Status.SUCCESS
