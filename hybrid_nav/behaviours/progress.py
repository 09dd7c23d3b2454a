"""Progress watching: approach and wander alternating without getting nearer the landmark.

The lecture tree's reactive selector switches between ``approach`` (landmark in sight) and
``wander`` (not in sight). Where the approach cannot finish (a table wider or deeper than the
one it was tuned on, a face the rays take for an obstacle, the landmark lost at the same spot
each time), the two alternate until the time limit. :class:`ProgressWatch` notices that from
the robot's own readings: the omni camera's landmark range (and the wheel odometry, for the
record) never gets ``progress_m`` below the best so far for ``stall_s`` seconds while the
approach is entered again and again. :class:`NoProgressGuard` wraps the approach branch: when
the watch fires it keeps the approach off for ``away_s`` seconds, so that the wander branch
searches from another place (the scripted approach's recovery heads round the landmark to
another side, the search map to places not visited lately), then lets it approach afresh.

No ground truth: the guard reads ``/percept`` (the landmark range the omni camera estimates)
and the episode's clock only.
"""

from __future__ import annotations

import math
from typing import Any

import py_trees
from py_trees.common import Status
from pydantic import Field

from hybrid_nav.behaviours.registry import BehaviourParams

__all__ = ["NoProgressGuard", "ProgressParams", "ProgressWatch"]


class ProgressParams(BehaviourParams):
    """When alternating approach and wander counts as no progress, and what then."""

    enabled: bool = Field(True, description="watch the approach for progress at all")
    progress_m: float = Field(
        0.15, gt=0, description="a landmark range this much below the best so far is progress")
    stall_s: float = Field(
        30.0, gt=0, description="no progress for this long (sim s) while the approach keeps "
        "being entered is a loop")
    min_entries: int = Field(
        2, ge=1, description="approach entries (after a wander) since the last progress that "
        "a loop needs")
    away_s: float = Field(
        15.0, gt=0, description="once a loop is found, keep the approach off this long (the "
        "wander searches from elsewhere)")


class ProgressWatch:
    """The alternation detector: fed once per tick, True on the tick a loop is found.

    Args:
        params: the thresholds (:class:`ProgressParams`).

    Each :meth:`update` takes the sim time (s), whether the approach branch ran this tick and
    the landmark range the omni camera estimated (m; None or NaN when not in sight). Progress is
    a range ``progress_m`` below the best since the last progress (or since the last loop). A
    loop is ``stall_s`` without progress with at least ``min_entries`` entries into the approach
    (each after a tick of wandering) in that time. After a loop the best range is forgotten:
    the next approach starts from elsewhere.
    """

    def __init__(self, params: ProgressParams | None = None) -> None:
        self.params = params or ProgressParams()
        self.reset()

    def reset(self, t: float | None = None) -> None:
        """Forget the best range and the entries; the stall clock starts at ``t``."""
        self.best = math.inf
        self.since: float | None = t
        self.entries = 0
        self.approaching = False
        self.loops = 0

    def update(self, t: float, approaching: bool, range_m: float | None) -> bool:
        prm = self.params
        if self.since is None or t < self.since:  # first call, or a new episode
            self.reset(t)
        if approaching and not self.approaching:
            self.entries += 1
        self.approaching = approaching
        if range_m is not None and math.isfinite(range_m) and range_m < self.best - prm.progress_m:
            self.best = float(range_m)
            self.since = t
            self.entries = 1 if approaching else 0
            return False
        assert self.since is not None
        if t - self.since >= prm.stall_s and self.entries >= prm.min_entries:
            loops = self.loops + 1
            self.reset(t)
            self.loops = loops
            return True
        return False


class NoProgressGuard(py_trees.decorators.Decorator):
    """The approach branch under a :class:`ProgressWatch`: its child's status, except FAILURE
    (without ticking it) for ``away_s`` after a loop was found, so that the selector above
    wanders instead. Counts each loop in the episode's ``no_progress`` counter.

    Args:
        name: the node's name.
        child: the approach branch (``landmark in sight?`` then ``approach``).
        params: :class:`ProgressParams`.
    """

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour,
                 params: ProgressParams | None = None) -> None:
        super().__init__(name=name, child=child)
        self.params = params or ProgressParams()
        self.watch = ProgressWatch(self.params)
        self.away_until = -math.inf
        self._ctx_seen: Any = None
        self._last_t = -math.inf

    @staticmethod
    def _episode() -> Any:
        return py_trees.blackboard.Blackboard.get("/episode")

    @staticmethod
    def _range() -> float | None:
        p = py_trees.blackboard.Blackboard.get("/percept")
        lm = getattr(p, "landmark", None)
        if lm is None or not lm.in_sight:
            return None
        return float(lm.range_m)

    def tick(self):  # noqa: ANN201 - py_trees' generator protocol
        ctx = self._episode()
        now = float(ctx.time)
        if ctx is not self._ctx_seen or now < self._last_t:
            self._ctx_seen = ctx  # a new episode: a fresh watch
            self.watch.reset(now)
            self.away_until = -math.inf
        self._last_t = now
        if not self.params.enabled:
            yield from self._tick_child()
            return
        if now < self.away_until:
            if self.decorated.status == Status.RUNNING:
                self.decorated.stop(Status.INVALID)
            self.watch.update(now, False, None)
            self.feedback_message = f"no progress: searching elsewhere until {self.away_until:.0f} s"
            self.stop(Status.FAILURE)
            yield self
            return
        yield from self._tick_child()
        approaching = self.status in (Status.RUNNING, Status.SUCCESS)
        if self.watch.update(now, approaching, self._range()):
            ctx.count("no_progress")
            self.away_until = now + self.params.away_s
            self.feedback_message = "no progress: approach and wander alternate"

    def _tick_child(self):  # noqa: ANN202 - a generator of behaviours
        yield from self.decorated.tick()
        new_status = self.decorated.status
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def update(self) -> Status:  # not used by tick(); kept for py_trees' interface
        return self.decorated.status
