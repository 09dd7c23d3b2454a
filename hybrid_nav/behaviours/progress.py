"""Progress watching: approach and wander alternating without getting nearer the landmark.

The lecture tree's reactive selector switches between ``approach`` (landmark in sight) and
``wander`` (not in sight). Where the approach cannot finish (a table wider or deeper than the
one it was tuned on, a face the rays take for an obstacle, the landmark lost at the same spot
each time), the two alternate until the time limit. :class:`ProgressWatch` notices that from
the robot's own readings: the omni camera's landmark range (its median over a few seconds)
never gets ``progress_m`` below the best so far for ``stall_s`` seconds while the approach is
entered again and again. :class:`MakingProgress`, a condition before the approach:
when the watch fires it keeps the approach off for ``away_s`` seconds, so that the wander
branch searches from another place (the scripted approach's recovery heads round the landmark
to another side, the search map to places not visited lately), then lets it approach afresh.

No ground truth: the condition reads ``/percept`` (the landmark range the omni camera
estimates) and the episode's clock only.
"""

from __future__ import annotations

import collections
import math
import statistics

from pydantic import Field

from hybrid_nav.behaviours.base import Condition
from hybrid_nav.behaviours.registry import BehaviourParams, behaviour

__all__ = ["MakingProgress", "ProgressParams", "ProgressWatch"]


class ProgressParams(BehaviourParams):
    """When alternating approach and wander counts as no progress, and what then."""

    enabled: bool = Field(True, description="watch the approach for progress at all")
    progress_m: float = Field(
        0.15, gt=0, description="a landmark range this much below the best so far is progress"
    )
    stall_s: float = Field(
        40.0,
        gt=0,
        description="no progress for this long (sim s) while the approach keeps "
        "being entered is a loop",
    )
    min_entries: int = Field(
        3,
        ge=1,
        description="approach entries (after a wander) since the last progress that a loop needs",
    )
    smooth_s: float = Field(
        3.0,
        gt=0,
        description="progress is judged on the median landmark range over this "
        "long (sim s): single readings flicker",
    )
    away_s: float = Field(
        15.0,
        gt=0,
        description="once a loop is found, keep the approach off this long (the "
        "wander searches from elsewhere)",
    )


class ProgressWatch:
    """The alternation detector: fed once per tick, True on the tick a loop is found.

    Args:
        params: the thresholds (:class:`ProgressParams`).

    Each :meth:`update` takes the sim time (s), whether the approach branch ran this tick and
    the landmark range the omni camera estimated (m; None or NaN when not in sight). Progress is
    the median of the ranges read in the last ``smooth_s`` falling ``progress_m`` below its
    best since the last progress (or since the last loop). A
    loop is ``stall_s`` without progress with at least ``min_entries`` entries into the approach
    (each after a tick of wandering) in that time. After a loop the best range is forgotten:
    the next approach starts from elsewhere.
    """

    def __init__(self, params: ProgressParams | None = None) -> None:
        self.params = params or ProgressParams()
        self._last_observed: float | None = None
        self.reset()

    def reset(self, t: float | None = None) -> None:
        """Forget the best range and the entries; the stall clock starts at ``t``."""
        self.best = math.inf
        self.since: float | None = t
        self.entries = 0
        self.approaching = False
        self.loops = 0
        self.recent: collections.deque[tuple[float, float]] = collections.deque()

    def observe(self, t: float, range_m: float | None, tick_period: float) -> bool:
        """One tick of the approach (the landmark in sight): :meth:`update`, after a tick of
        wandering when more than 1.5 ``tick_period`` passed since the last observation (the
        selector wandered in between). True on the tick a loop is found."""
        last = self._last_observed
        if last is not None and last <= t and t - last > 1.5 * tick_period:
            self.update(last + 1e-6, False, None)
        self._last_observed = t
        return self.update(t, True, range_m)

    def update(self, t: float, approaching: bool, range_m: float | None) -> bool:
        prm = self.params
        if self.since is None or t < self.since:  # first call, or a new episode
            self.reset(t)
        if approaching and not self.approaching:
            self.entries += 1
        self.approaching = approaching
        recent = self.recent
        if range_m is not None and math.isfinite(range_m):
            recent.append((t, float(range_m)))
        while recent and recent[0][0] < t - prm.smooth_s:
            recent.popleft()
        if range_m is not None and recent:
            median = statistics.median(r for _, r in recent)
            if median < self.best - prm.progress_m:
                self.best = median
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


@behaviour("making_progress")
class MakingProgress(Condition):
    """Condition: the approach is getting somewhere (the lecture tree's guard before
    ``approach``, after ``landmark in sight?``).

    Reads /percept. Ticked only while the landmark is in sight, it feeds a
    :class:`ProgressWatch` (a tick after a gap in its ticks is a new entry into the approach:
    the selector wandered in between). SUCCESS, except for ``away_s`` after the watch found a
    loop: then FAILURE, so the selector above wanders instead and searches from elsewhere;
    each loop counts in the episode's ``no_progress`` counter. Honest: the omni camera's
    landmark range and the sim clock only.
    """

    reads = ("/percept",)
    Params = ProgressParams
    params: ProgressParams

    def __init__(self, name: str, params: BehaviourParams | None = None) -> None:
        super().__init__(name, params)
        self.watch = ProgressWatch(self.params)
        self.away_until = -math.inf
        self._last_t: float | None = None

    def check(self) -> bool:
        prm = self.params
        if not prm.enabled:
            return True
        t = float(self.ctx.time)
        if self._last_t is None or t < self._last_t:  # a new episode: a fresh watch
            self.watch = ProgressWatch(prm)
            self.away_until = -math.inf
        self._last_t = t
        if t < self.away_until:
            self.feedback_message = (
                f"no progress: searching elsewhere until {self.away_until:.0f} s"
            )
            return False
        p = self.percept()
        lm = p.landmark if p is not None else None
        rng = float(lm.range_m) if lm is not None and lm.in_sight else None
        if self.watch.observe(t, rng, float(self.ctx.tick_period)):
            self.ctx.count("no_progress")
            self.away_until = t + prm.away_s
            self.feedback_message = "no progress: approach and wander alternate"
            return False
        return True
