"""The ``wander`` behaviour (Phase I): its parameters, the avoid and escape reflexes, and the
order in which its strategies get the wheel each tick.

The strategies live in their own modules: the controller's search
(:mod:`~hybrid_nav.behaviours.wander.search`), the search-map exploring
(:mod:`~hybrid_nav.behaviours.wander.explore`), the wall patrol
(:mod:`~hybrid_nav.behaviours.wander.patrol`) and the random walk
(:mod:`~hybrid_nav.behaviours.wander.random_walk`).
"""

from __future__ import annotations

import math

import numpy as np
from py_trees.common import Status
from pydantic import Field

from hybrid_nav.behaviours.base import FAILURE_KEYS
from hybrid_nav.behaviours.geometry import bump_escape
from hybrid_nav.behaviours.registry import BehaviourParams, behaviour
from hybrid_nav.behaviours.wander.explore import Explore
from hybrid_nav.behaviours.wander.patrol import WallPatrol
from hybrid_nav.behaviours.wander.random_walk import RandomWalk
from hybrid_nav.behaviours.wander.search import ControllerSearch


@behaviour("wander")
class Wander(ControllerSearch, Explore, WallPatrol, RandomWalk):
    """Wander and avoid obstacles with the range rays and bumper; random turns from the seeded rng.

    Reads /percept (rays, bumper). Writes /phase. RUNNING while wandering; FAILURE with
    LANDMARK_NOT_FOUND once the wandering time since the last docking attempt began (the
    ``dock_attempts`` counter: a retry searches afresh), or since the last look-alike station
    was told apart (``ctx.rejections``), exceeds ``max_seconds``.
    When ``search`` is on and the approach controller has just lost the landmark and can search
    for it (``Controller.searching``: the scripted one heads round to where it was seen from),
    wandering hands it the wheel until it gives up, or until it stalls (the wheel odometry
    moved less than ``search_stall_m`` in ``search_stall_s``), then wanders.

    With ``follow_walls`` the wandering is a patrol: straight legs across the open floor, and
    along a wall met on the way, kept on the right at ``follow_distance_m`` (the side rays), for
    up to ``follow_max_s`` before breaking off across the room. The landmark is seen from a wedge
    in front of the table that always reaches some wall, so a patrol along the walls crosses it;
    a random walk may circle elsewhere for minutes.

    With ``explore`` (the default) the wandering remembers where it has been: a
    :class:`~hybrid_nav.behaviours.search_map.SearchMap` in the odometry frame (wheel odometry
    and range rays only), kept by this behaviour for the whole episode, picks the next place to
    look from (a free cell not visited lately, near the ring round something the rays saw, such
    as the table's front), and the robot drives there down the map's wavefront path, the rays
    and bumper still avoiding what is in the way. A goal not reached within ``stuck_s`` of
    progress is given up (marked visited). After a fresh /sighting (the landmark seen, then
    lost: e.g. the approach drifted out of the hood's view) the goals are first points round
    a circle of ``return_m`` about where it was seen, from the line it was seen on outwards.
    When the map has nothing left to visit the patrol above runs for ``replan_s``.
    With ``relocalise`` each reading of the rays is first checked against the map
    (:class:`~hybrid_nav.behaviours.search_map.LossDetector`): rays that keep ending in space
    the map saw free, or passing through what it saw blocked, mean the robot was moved without
    its odometry knowing (a kidnap); the map, the last sighting and the approach controller's
    search round it are then forgotten and the search starts afresh where the robot is.
    Reads /percept and /sighting (explore).
    """

    phase = "wander"

    reads = ("/percept", "/sighting", "/moved_at")
    writes = FAILURE_KEYS

    class Params(BehaviourParams):
        speed: float = Field(0.6, gt=0, le=1, description="normalised forward speed in the open")
        turn: float = Field(0.2, ge=0, le=1, description="largest normalised random turn rate")
        avoid_distance_m: float = Field(
            0.6, gt=0, description="turn away from obstacles nearer than this"
        )
        turn_period_s: float = Field(
            3.0, gt=0, description="sim seconds between random turn changes"
        )
        escape_s: float = Field(1.0, gt=0, description="back-off time after a bump")
        max_seconds: float | None = Field(
            120.0,
            gt=0,
            description="wandering before LANDMARK_NOT_FOUND (per docking "
            "attempt, and afresh after each look-alike told apart)",
        )
        search: bool = Field(
            True, description="let a searching approach controller look for a lost landmark"
        )
        search_stall_s: float = Field(
            4.0,
            gt=0,
            description="take the wheel back from the controller's search when "
            "the wheel odometry moved less than search_stall_m in this long",
        )
        search_stall_m: float = Field(0.3, ge=0, description="see search_stall_s")
        follow_walls: bool = Field(True, description="patrol along walls (kept on the right)")
        follow_distance_m: float = Field(
            0.6, gt=0, description="gap kept to a followed wall (side rays)"
        )
        follow_max_s: float = Field(
            20.0, gt=0, description="break off across the room after following this long"
        )
        break_off_s: float = Field(
            6.0, gt=0, description="how long a break-off leg ignores walls on the side"
        )
        explore: bool = Field(
            True, description="head for places not visited lately (odometry-frame search map)"
        )
        replan_s: float = Field(1.0, gt=0, description="sim seconds between path re-plans")
        lookahead_m: float = Field(0.6, gt=0, description="pure-pursuit lookahead on the path")
        goal_tolerance_m: float = Field(0.4, gt=0, description="a goal this near is reached")
        stuck_s: float = Field(
            5.0, gt=0, description="give up a goal after this long without getting nearer"
        )
        stuck_patrol_s: float = Field(
            3.0, ge=0, description="then patrol this long before the next goal"
        )
        explore_stop_m: float = Field(
            0.35,
            gt=0,
            description="exploring: turn away when the path runs into something "
            "this near (the map keeps paths clear, so nearer than avoid_distance_m)",
        )
        ring_bonus_m: float = Field(
            2.0, ge=0, description="preference (m of path) for goals 1-2.2 m from obstacles"
        )
        forget_s: float = Field(
            60.0, gt=0, description="a place visited this long ago is worth visiting again"
        )
        return_m: float = Field(
            2.0, gt=0, description="radius of the circle round a lost landmark's sighting"
        )
        return_step_deg: float = Field(
            35.0, gt=0, description="step round that circle, either side of the seen line"
        )
        relocalise: bool = Field(
            True,
            description="forget the map and the last sighting when the range rays "
            "contradict the map (the robot was moved without its odometry knowing)",
        )

    params: Params
    _moved_seen: float  # the /moved_at already acted on
    _rejections_seen: int  # ctx.rejections when the return goals were last dropped
    _budget_attempt: tuple[float, int]  # (docking attempts, stations rejected)
    _wandered: float  # sim seconds wandered in this attempt
    _escape_until: float
    _escape_cmd: tuple[float, float]

    def on_start(self) -> None:
        if self.params.explore and getattr(self, "_map_ctx", None) is not self.ctx:
            self._moved_seen = -math.inf  # /moved_at already acted on (a new episode)
            self._rejections_seen = self.ctx.rejections
            self._start_map()
        self._start_patrol()
        self._start_search()
        self._start_walk()
        self._escape_until = -1.0
        self._escape_cmd = (-0.3, 0.8)

    def step(self) -> Status:
        ctx, prm = self.ctx, self.params
        ctx.count("wander_s", ctx.tick_period)
        # the budget is per docking attempt: a retry after a docking that failed (a push, a
        # look-alike) searches afresh, as the retry's own approach timeout does; so does a
        # search whose landmark turned out a new look-alike told apart from afar (not a known one
        # re-anchored: that would restart the budget again and again)
        attempt = (ctx.counters.get("dock_attempts", 0.0), ctx.stations_rejected)
        if getattr(self, "_budget_ctx", None) is not ctx or attempt != self._budget_attempt:
            self._budget_ctx, self._budget_attempt, self._wandered = ctx, attempt, 0.0
        self._wandered += ctx.tick_period
        if prm.max_seconds is not None and self._wandered > prm.max_seconds:
            ctx.stop()
            return self.fail("LANDMARK_NOT_FOUND", f"wandered {self._wandered:.0f} s")
        p = self.sensed()
        t = ctx.time
        moved = self.bb.get("/moved_at") if self.bb.exists("/moved_at") else None
        if prm.explore and moved is not None and moved > self._moved_seen:
            self._moved_seen = moved
            self._forget(t)
        if prm.explore and ctx.rejections != self._rejections_seen:
            # a look-alike station was told apart: no circling back round its sighting
            self._rejections_seen = ctx.rejections
            self._return_goals = []
        b = p.ranges.bearings_deg
        d = p.ranges.distances
        pose = ctx.odometry() if prm.explore else None
        if pose is not None:
            self._observe_map(pose, p, t)
        if self._search(p, t):
            return Status.RUNNING
        left = float(np.mean(d[b > 0])) if np.any(b > 0) else p.ranges.max_range
        right = float(np.mean(d[b < 0])) if np.any(b < 0) else p.ranges.max_range
        if p.bumper:
            # (re)start or steer the escape from the contacts of this tick: a base pressed at
            # its rear (turning on the spot swings the rear corners into what is beside it)
            # drives forward, and it turns the way that lifts the touched corner off
            if t >= self._escape_until:
                self._escape_until = t + prm.escape_s
                self._replan_at = t + prm.escape_s  # re-plan once clear (the bump is on the map)
            self._escape_cmd = bump_escape(p.bumper, 1.0 if left >= right else -1.0)
        if t < self._escape_until:
            ctx.drive(*self._escape_cmd)
            return Status.RUNNING
        front = float(np.min(d[np.abs(b) <= 30.0]))
        if pose is not None and t >= self._patrol_until and self._explore(pose, front, left, right):
            return Status.RUNNING
        side_r = float(np.min(d[b <= -50])) if np.any(b <= -50) else p.ranges.max_range
        patrol = self._patrolling(t)
        if front < prm.avoid_distance_m:
            # turn towards the more open side (patrolling: left, keeping the wall on the
            # right), creeping only if there is room
            omega = 1.0 if (patrol or left >= right) else -1.0
            v = 0.15 if front > 0.5 * prm.avoid_distance_m else 0.0
            self._next_turn = t  # pick a fresh random turn once clear
            ctx.drive(v, 0.8 * omega)
            return Status.RUNNING
        if self._follow_wall(t, front, side_r, patrol):
            return Status.RUNNING
        self._walk(t, front, b, d)
        return Status.RUNNING
