"""Phase I/II approach behaviours: the controller's approach, the hard-coded staging and align."""

from __future__ import annotations

import math

import numpy as np
from py_trees.common import Status
from pydantic import Field

from hybrid_nav.behaviours.base import ControllerLeaf, LibraryBehaviour
from hybrid_nav.behaviours.geometry import heading_turn, wrap_angle
from hybrid_nav.behaviours.registry import BehaviourParams, behaviour


@behaviour("approach")
class Approach(ControllerLeaf):
    """Hand control to the approach controller (line 7: the neural actor-critic's place).

    Reads /percept. Writes /phase. Each tick: approach observation -> controller -> drive.
    Always RUNNING: the tree decides when the approach is over (at_table) or lost. The
    controller is reset on entry unless it is searching for the landmark it just lost.
    """

    phase = "approach"

    class Params(BehaviourParams):
        controller: str = Field("approach", description="controller phase to delegate to")

    def keeps_memory(self, controller) -> bool:  # noqa: ANN001 - a Controller
        # back from a search the wander branch handed to this controller: it keeps its memory
        # of the landmark (a flickering sighting must not wipe it); otherwise start afresh
        return bool(getattr(controller, "searching", False))

    def step(self) -> Status:
        self.act(self.ctx.approach_obs(self.percept()))
        return Status.RUNNING


@behaviour("phase1_approach_staging")
class ApproachStaging(LibraryBehaviour):
    """Hard-coded Phase I of the charging example: head for the landmark up to a staging range.

    Reads /percept (landmark, rays). Writes /phase. SUCCESS at ``staging_range_m``; FAILURE with
    LANDMARK_NOT_FOUND when the landmark is not in sight.
    """

    phase = "staging"

    class Params(BehaviourParams):
        staging_range_m: float = Field(1.7, gt=0, description="stop at this landmark range")
        speed: float = Field(0.6, gt=0, le=1, description="normalised forward speed")
        gain: float = Field(1.5, gt=0, description="turn rate per radian of bearing")

    def step(self) -> Status:
        p = self.percept()
        lm = p.landmark
        if not lm.in_sight:
            self.ctx.stop()
            return self.fail("LANDMARK_NOT_FOUND", "landmark not in sight for staging")
        if not math.isnan(lm.range_m) and lm.range_m <= self.params.staging_range_m:
            self.ctx.stop()
            return Status.SUCCESS
        bearing = math.radians(lm.bearing_deg)
        omega = float(np.clip(self.params.gain * bearing, -1, 1))
        front = float(np.min(p.ranges.distances[np.abs(p.ranges.bearings_deg) <= 15.0]))
        v = self.params.speed * max(0.0, math.cos(bearing)) ** 2 * min(1.0, front / 0.6)
        self.ctx.drive(v, omega)
        return Status.RUNNING


@behaviour("phase2_align")
class Align(LibraryBehaviour):
    """Hard-coded Phase II: move to the staging pose square in front of the table, in line with
    the landmark (the charging example's "parallel to the wall, looking at the landmarks").

    Reads /episode (rays, landmark, odometry). Writes /percept, /phase. Measures the table
    face (range rays) and the landmark once, then turns, drives and turns on odometry to the
    pose ``standoff_m`` in front of the face. SUCCESS there; FAILURE with DOCK_FAILED when no
    face is found or after ``timeout_s`` sim seconds.
    """

    phase = "align"

    class Params(BehaviourParams):
        standoff_m: float = Field(0.5, gt=0, description="gap between base front and face")
        tolerance_deg: float = Field(3.0, gt=0, description="final heading tolerance")
        position_tolerance_m: float = Field(0.04, gt=0, description="goal position tolerance")
        speed: float = Field(0.3, gt=0, le=1, description="normalised driving speed")
        search_turn: float = Field(0.3, gt=0, le=1, description="turn rate while no face is seen")
        timeout_s: float = Field(25.0, gt=0, description="DOCK_FAILED after this many sim seconds")

    def on_start(self) -> None:
        self._t0 = self.ctx.time
        self._goal: tuple[float, float, float] | None = None
        self._state = "measure"

    def step(self) -> Status:
        ctx, prm = self.ctx, self.params
        if ctx.time - self._t0 > prm.timeout_s:
            ctx.stop()
            return self.fail("DOCK_FAILED", "alignment timed out")
        if self._state == "measure":
            percept = ctx.sense(omni=True, forward=True)
            self.bb.set("/percept", percept)
            goal = ctx.staging_goal(percept, prm.standoff_m)
            if goal is None:
                ctx.drive(*self._find_face(percept))
                return Status.RUNNING
            self._goal = goal
            self._state = "turn"
        x, y, yaw = ctx.odometry()
        gx, gy, gth = self._goal
        dx, dy = gx - x, gy - y
        dist = math.hypot(dx, dy)
        if self._state in ("turn", "drive") and dist < prm.position_tolerance_m:
            self._state = "face"
        if self._state in ("turn", "drive"):
            direction = math.atan2(dy, dx)
            backwards = abs(wrap_angle(direction - yaw)) > math.pi / 2
            err = wrap_angle(direction + (math.pi if backwards else 0.0) - yaw)
            if self._state == "turn":
                if abs(err) < math.radians(3.0):
                    self._state = "drive"
                else:
                    ctx.drive(0.0, heading_turn(err))
                    return Status.RUNNING
            v = min(prm.speed, 1.5 * dist) * (-1.0 if backwards else 1.0)
            ctx.drive(v, float(np.clip(2.0 * err, -0.5, 0.5)))
            return Status.RUNNING
        err = wrap_angle(gth - yaw)
        if abs(math.degrees(err)) <= prm.tolerance_deg:
            ctx.stop()
            return Status.SUCCESS
        ctx.drive(0.0, heading_turn(err))
        return Status.RUNNING

    def _find_face(self, percept) -> tuple[float, float]:  # noqa: ANN001 - a NavPercept
        """No face in the rays yet: turn towards the landmark; once facing it, move so that
        more rays reach its face (back off when something is very close ahead, else creep in).
        Without a landmark, turn on the spot to look for it."""
        lm = percept.landmark
        if not lm.in_sight:
            return 0.0, self.params.search_turn
        omega = float(np.clip(1.5 * math.radians(lm.bearing_deg), -1, 1))
        if abs(lm.bearing_deg) > 10.0:
            return 0.0, omega
        r = percept.ranges
        front = float(np.min(r.distances[np.abs(r.bearings_deg) <= 30.0]))
        return (-0.15 if front < 0.3 else 0.15), omega
