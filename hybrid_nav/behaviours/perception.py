"""Perception behaviours: the omnidirectional picture and the conditions read from it.

``take_omni_picture`` senses and writes /percept, /landmark and /sighting; ``landmark_in_sight``
and ``at_table`` are conditions on the latest /percept.
"""

from __future__ import annotations

import math

import numpy as np
from py_trees.common import Status
from pydantic import Field

from hybrid_nav.behaviours.base import Condition, LibraryBehaviour
from hybrid_nav.behaviours.context import EpisodeView
from hybrid_nav.behaviours.rays import ray_origins
from hybrid_nav.behaviours.registry import BehaviourParams, behaviour
from hybrid_nav.behaviours.search_map import ScanJump
from hybrid_nav.behaviours.summaries import Sighting, landmark_summary
from hybrid_nav.sealed import TABLE_DEPTH_KEY, TUNED_TABLE_DEPTH_M
from hybrid_nav.sensing.geometry import GEOMETRY


@behaviour("take_omni_picture")
class TakeOmniPicture(LibraryBehaviour):
    """Take an omnidirectional picture and detect the landmark (pseudo-code line 2).

    Reads /episode. Writes /percept (landmark, range rays, bumper), /landmark (summary) and,
    when the landmark is in sight with a range, /sighting: where it was seen and from where, in
    the odometry frame (``{t, landmark_xy, from_xy}``; the wander search heads back there).
    With ``scan_jump`` each reading of the range rays is checked against the one before
    under the odometry (:class:`~hybrid_nav.behaviours.search_map.ScanJump`); a jump (the
    robot was moved without its wheels turning: a kidnap) drops /sighting and writes
    /moved_at (the sim time), so that the wander search forgets what it remembered. When a
    look-alike station was remembered since the last tick (``ctx.rejections`` changed: see
    :mod:`hybrid_nav.behaviours.stations`), /sighting is dropped and a searching approach
    controller reset: both may point at the station just rejected. Always SUCCESS.
    """

    class Params(BehaviourParams):
        scan_jump: bool = Field(
            True, description="detect being moved (rays jump from one reading to the next)"
        )

    params: Params

    writes = ("/percept", "/landmark", "/sighting", "/moved_at")

    def __init__(self, name: str, params: BehaviourParams | None = None) -> None:
        super().__init__(name, params)
        self._jump: ScanJump | None = None
        self._jump_ctx: EpisodeView | None = None
        self._rej_ctx: EpisodeView | None = None
        self._rejections = 0

    def step(self) -> Status:
        ctx = self.ctx
        percept = ctx.sense(omni=True)
        self.bb.set("/percept", percept)
        if self._rej_ctx is not ctx:  # a new episode
            self._rej_ctx, self._rejections = ctx, ctx.rejections
        if ctx.rejections != self._rejections:
            # a look-alike station was just told apart: the sighting and the approach
            # controller's search may point at it (the memory, ctx.rejected, hides it now)
            self._rejections = ctx.rejections
            self.bb.set("/sighting", None)
            ctrl = (
                ctx.controller("approach")
                if "approach" in getattr(ctx, "controller_names", {})
                else None
            )
            if ctrl is not None and getattr(ctrl, "searching", False):
                ctrl.reset(ctx.control_context(ctrl))
        if self.params.scan_jump:
            if self._jump is None or self._jump_ctx is not ctx:  # a new episode
                self._jump, self._jump_ctx = ScanJump(), ctx
            r = percept.ranges
            if self._jump.observe(
                ctx.odometry(),
                ray_origins(r.bearings_deg),
                np.radians(r.bearings_deg),
                r.distances,
                r.max_range,
            ):
                ctx.count("scan_jump")
                self.bb.set("/moved_at", ctx.time)
                self.bb.set("/sighting", None)
        self.bb.set("/landmark", landmark_summary(percept.landmark))
        lm = percept.landmark
        if lm.in_sight and math.isfinite(lm.range_m):
            x, y, yaw = ctx.odometry()
            cx, cy = x + GEOMETRY.mast_x * math.cos(yaw), y + GEOMETRY.mast_x * math.sin(yaw)
            a = yaw + math.radians(lm.bearing_deg)
            sighting: Sighting = {
                "t": ctx.time,
                "from_xy": (cx, cy),
                "landmark_xy": (cx + lm.range_m * math.cos(a), cy + lm.range_m * math.sin(a)),
            }
            self.bb.set("/sighting", sighting)
        return Status.SUCCESS


@behaviour("landmark_in_sight")
class LandmarkInSight(Condition):
    """Condition: the landmark is in the latest omnidirectional picture (lines 3-4, 8).

    Reads /percept. SUCCESS when the landmark blob has at least ``min_pixels`` pixels, and for
    ``hold_s`` sim seconds after the last picture that showed it: far away (6 m) the blob
    flickers in and out of detection, and without a hold the reactive tree would switch
    approach and wander every frame, restarting both (the approach controllers carry a
    briefly lost landmark on by dead reckoning).
    """

    reads = ("/percept",)

    class Params(BehaviourParams):
        min_pixels: int = Field(1, ge=1, description="smallest landmark blob that counts")
        hold_s: float = Field(
            0.5, ge=0, description="still in sight this long after the last picture that showed it"
        )

    params: Params

    def __init__(self, name: str, params: BehaviourParams | None = None) -> None:
        super().__init__(name, params)
        self._last_seen: float | None = None

    def check(self) -> bool:
        p = self.percept()
        t = float(self.ctx.time)
        if self._last_seen is not None and t < self._last_seen:  # a new episode
            self._last_seen = None
        if p is not None and p.landmark.in_sight and p.landmark.pixels >= self.params.min_pixels:
            self._last_seen = t
            return True
        return self._last_seen is not None and t - self._last_seen < self.params.hold_s - 1e-9


@behaviour("at_table")
class AtTable(Condition):
    """Condition: the robot is at the table, judged from its own omni landmark range and bearing.

    Reads /percept. SUCCESS when the landmark is in sight within ``max_range_m`` (camera to
    landmark, horizontal; for the 0.6 m deep table, a deeper table's plate standing further
    behind its face adds the extra depth, known by design) and ``max_bearing_deg`` of straight
    ahead (line 10: hand over to docking);
    the running approach's timeline segment then ends as SUCCESS. (A sliver of blended pixels
    with the landmark's hue is not a landmark at all: the detector's outline test rejects a
    blob far shorter than a plate at its range, ``DetectorConfig.min_size_ratio``.)
    """

    reads = ("/percept",)

    class Params(BehaviourParams):
        max_range_m: float = Field(
            1.6, gt=0, description="landmark range that counts as at the table"
        )
        max_bearing_deg: float = Field(
            30.0, gt=0, le=180, description="landmark within this of ahead"
        )

    params: Params

    def check(self) -> bool:
        p = self.percept()
        if p is None or not p.landmark.in_sight:
            return False
        lm = p.landmark
        if math.isnan(lm.range_m):
            return False
        prm = self.params
        info = getattr(self.ctx.control_context(), "info", None) or {}
        depth = info.get(TABLE_DEPTH_KEY, TUNED_TABLE_DEPTH_M)
        max_range = prm.max_range_m + float(depth) - TUNED_TABLE_DEPTH_M
        ok = lm.range_m <= max_range and abs(lm.bearing_deg) <= prm.max_bearing_deg
        if ok:  # the approach that brought the robot here has done its job
            self.ctx.phase_end("approach", "SUCCESS")
        return ok
