"""Wander's exploring strategy: head for places not visited lately on an odometry-frame map.

A :class:`~hybrid_nav.behaviours.search_map.SearchMap` (wheel odometry and range rays only),
kept for the whole episode, picks the next place to look from; the robot drives there down the
map's wavefront path by pure pursuit. After a fresh /sighting the goals are first points round
the place the landmark was seen. With ``relocalise`` rays that contradict the map (a kidnap)
make it forget the map and start afresh (:meth:`Explore._forget`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from hybrid_nav.behaviours.base import LibraryBehaviour
from hybrid_nav.behaviours.context import EpisodeView
from hybrid_nav.behaviours.geometry import wrap_angle
from hybrid_nav.behaviours.rays import ray_origins
from hybrid_nav.behaviours.search_map import LossDetector, SearchMap, SearchMapConfig
from hybrid_nav.behaviours.summaries import Sighting
from hybrid_nav.readings import NavPercept

if TYPE_CHECKING:
    from hybrid_nav.behaviours.wander.behaviour import Wander
    from hybrid_nav.controllers.base import Controller

Plan = tuple[tuple[float, float], list[tuple[float, float]]]
"""A search-map plan: the goal and the waypoints there (odometry frame, m)."""


class Explore(LibraryBehaviour):
    """Mixin of :class:`~hybrid_nav.behaviours.wander.Wander`: the search-map exploring."""

    params: Wander.Params
    _map: SearchMap
    _map_ctx: EpisodeView
    _loss: LossDetector
    _goal: tuple[float, float] | None
    _path: list[tuple[float, float]]
    _replan_at: float
    _patrol_until: float
    _best: tuple[float, float]
    _turn_until: float
    _turn_dir: float
    _returned: float
    _return_goals: list[tuple[float, float]]
    _searcher: Controller | None  # the controller's search (search.py) is reset on forgetting

    def _observe_map(self, pose: tuple[float, float, float], p: NavPercept, t: float) -> None:
        """Check this reading of the rays against the map (relocalise), then add it."""
        prm = self.params
        b = p.ranges.bearings_deg
        d = p.ranges.distances
        origins = self._ray_origins(b)
        if prm.relocalise and self._loss.observe(
            *self._map.disagreement(pose, origins, np.radians(b), d, p.ranges.max_range)
        ):
            self._forget(t)
        if not self._loss.holding:
            self._map.update(pose, origins, np.radians(b), d, p.ranges.max_range, t)

    def _start_map(self) -> None:
        prm = self.params
        self._map = SearchMap(SearchMapConfig(ring_bonus_m=prm.ring_bonus_m, forget_s=prm.forget_s))
        self._map_ctx = self.ctx
        self._goal = None
        self._path = []
        self._replan_at = -1.0
        self._patrol_until = -1.0
        self._best = (math.inf, 0.0)  # (nearest to the goal so far, when)
        self._turn_until, self._turn_dir = -1.0, 1.0
        self._returned = -math.inf  # sim time of the last sighting the search went back to
        self._return_goals = []  # round it, still to visit
        self._loss = LossDetector()

    def _forget(self, t: float) -> None:
        """Relocalise by forgetting: the robot was moved without its odometry knowing (the
        rays contradict the map, or jumped between two readings), so the map, the last
        sighting and the approach controller's search round it are all in a frame that no
        longer holds. Start a fresh map here."""
        self.ctx.count("relocalise")
        self._start_map()
        self._returned = t  # sightings up to now are in the lost frame
        ctrl = self._searcher
        if ctrl is None and self.params.search:
            ctrl = self.ctx.controller("approach")
        if ctrl is not None and getattr(ctrl, "searching", False):
            ctrl.reset(self.ctx.control_context(ctrl))  # its landmark memory is stale too
        self._searcher = None

    def _ray_origins(self, bearings_deg: np.ndarray) -> np.ndarray:
        return ray_origins(bearings_deg)

    def _return_plan(self, pose: tuple[float, float, float], t: float) -> Plan | None:
        """A plan back to the landmark's last sighting: round a circle of ``return_m`` about
        where it was seen (the brief circling of a table at viewing range), starting on the line
        it was seen on and stepping ``return_step_deg`` either side in turn; one circle per
        sighting. None without a fresh sighting or when every point on it is cut off."""
        sighting: Sighting | None = (
            self.bb.get("/sighting") if self.bb.exists("/sighting") else None
        )
        if sighting is not None and sighting["t"] > self._returned:
            self._returned = sighting["t"]
            (lx, ly), (fx, fy) = sighting["landmark_xy"], sighting["from_xy"]
            seen = math.atan2(fy - ly, fx - lx)
            step = math.radians(self.params.return_step_deg)
            r = self.params.return_m
            angles = [seen] + [seen + k * sgn * step for k in range(1, 4) for sgn in (1, -1)]
            self._return_goals = [(lx + r * math.cos(a), ly + r * math.sin(a)) for a in angles]
        while self._return_goals:
            plan = self._map.plan(pose, t, self._return_goals.pop(0))
            if plan is not None:
                return plan
        return None

    def _explore(
        self, pose: tuple[float, float, float], front: float, left: float, right: float
    ) -> bool:
        """One tick of heading for the search map's goal; False when it has none (patrol)."""
        ctx, prm = self.ctx, self.params
        t = ctx.time
        x, y, yaw = pose
        if self._goal is not None:
            gd = math.hypot(self._goal[0] - x, self._goal[1] - y)
            if gd < self._best[0] - 0.2:
                self._best = (gd, t)
            if gd < prm.goal_tolerance_m:
                self._goal = None
            elif t - self._best[1] > prm.stuck_s:  # no progress: give it up, patrol a while
                self._map.mark_visited(*self._goal, t)
                self._goal = None
                self._patrol_until = t + prm.stuck_patrol_s
                return False
        if self._goal is None:
            plan = self._return_plan(pose, t)
            if plan is not None:
                self._best = (math.inf, t)
                self._goal, self._path = plan
                self._replan_at = t + prm.replan_s
        if self._goal is None or t >= self._replan_at:
            plan = self._map.plan(pose, t, self._goal)
            if plan is None and self._goal is not None:  # cut off: choose another
                self._map.mark_visited(*self._goal, t)
                plan = self._map.plan(pose, t)
            if plan is None:
                self._goal = None
                self._patrol_until = t + prm.replan_s
                return False
            if plan[0] != self._goal:
                self._best = (math.inf, t)
            self._goal, self._path = plan
            self._replan_at = t + prm.replan_s
        # pure pursuit: the first waypoint at least ``lookahead_m`` away
        target = self._path[-1]
        for wx, wy in self._path:
            if math.hypot(wx - x, wy - y) >= prm.lookahead_m:
                target = (wx, wy)
                break
        err = wrap_angle(math.atan2(target[1] - y, target[0] - x) - yaw)
        if t < self._turn_until:  # finish a turn away from something in the way
            ctx.drive(0.0, 0.8 * self._turn_dir)
            return True
        if front < prm.explore_stop_m and abs(err) < math.radians(60):
            # the path leads into something the map has not got yet: turn to the open side
            # for a moment (it is on the map by then) and re-plan
            self._turn_dir = 1.0 if left >= right else -1.0
            self._turn_until = t + 0.6
            self._replan_at = t + 0.6
            ctx.drive(0.0, 0.8 * self._turn_dir)
            return True
        slow = min(1.0, front / (2.0 * prm.avoid_distance_m))
        v = (
            prm.speed * max(0.0, math.cos(err)) ** 2 * slow if front >= prm.explore_stop_m else 0.0
        )  # something near ahead, the path elsewhere: turn on the spot
        ctx.drive(v, float(np.clip(1.5 * err, -1.0, 1.0)))
        return True
