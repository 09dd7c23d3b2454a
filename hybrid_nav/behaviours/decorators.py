"""Simulation-clock decorators (py_trees' own ``Timeout`` reads wall time).

:class:`SimTimeout` fails its child after ``seconds`` of simulated time and records a failure
code; :class:`SimRate` ticks its child at most ``hz`` times per simulated second.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import py_trees
from py_trees.common import Status


def _ctx() -> Any:
    return py_trees.blackboard.Blackboard.get("/episode")


class SimTimeout(py_trees.decorators.Decorator):
    """FAILURE (and ``/failure`` = ``failure``) when the child runs longer than ``seconds`` of
    simulated time; otherwise the child's status. The check comes before the child's tick, so a
    timed-out child is not ticked again."""

    def __init__(
        self,
        name: str,
        child: py_trees.behaviour.Behaviour,
        seconds: float,
        failure: str | None = None,
    ) -> None:
        super().__init__(name=name, child=child)
        self.seconds = float(seconds)
        self.failure = failure
        self.deadline = 0.0
        self.timed_out = False

    def initialise(self) -> None:
        self.deadline = _ctx().time + self.seconds
        self.timed_out = False
        self.feedback_message = ""

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        if self.status != Status.RUNNING:
            self.initialise()
        if _ctx().time > self.deadline + 1e-9:
            self.timed_out = True
            if self.decorated.status == Status.RUNNING:
                self.decorated.stop(Status.INVALID)
            self.feedback_message = f"timed out after {self.seconds:g} sim s"
            if self.failure:
                py_trees.blackboard.Blackboard.set("/failure", self.failure)
                py_trees.blackboard.Blackboard.set(
                    "/failure_detail", f"{self.name}: {self.feedback_message}"
                )
            self.stop(Status.FAILURE)
            yield self
            return
        yield from self.decorated.tick()
        new_status = self.decorated.status
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def update(self) -> Status:  # not used by tick(); kept for py_trees' interface
        return self.decorated.status


class SimRate(py_trees.decorators.Decorator):
    """Tick the child at most ``hz`` times per simulated second; in between, repeat its last
    status (RUNNING until the child has been ticked once). The throttle persists when the
    decorator finishes and is entered again."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, hz: float) -> None:
        super().__init__(name=name, child=child)
        self.period = 1.0 / float(hz)
        self.next_tick = -1.0

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        # the throttle persists across re-entries: a child that finishes every tick is still
        # ticked at most ``hz`` times per simulated second
        now = _ctx().time
        if now + 1e-9 >= self.next_tick:
            self.next_tick = now + self.period
            yield from self.decorated.tick()
            new_status = self.decorated.status
        else:
            new_status = self.decorated.status
            if new_status == Status.INVALID:
                new_status = Status.RUNNING
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def update(self) -> Status:
        return self.decorated.status
