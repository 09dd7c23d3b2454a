"""The behaviour library: the lecture's perception, wandering, approach, docking and grasping.

Every behaviour is registered by name (``hybrid-nav behaviours`` lists them with their
parameters), reads the episode context from ``/episode`` and reads or writes the keys its
docstring names. Timers and timeouts read the simulation clock (``ctx.time``), never wall time.
"""

from __future__ import annotations

import math

import numpy as np
from py_trees.common import Access, Status
from pydantic import Field

from hybrid_nav.behaviours.base import Condition, ControllerLeaf, LibraryBehaviour
from hybrid_nav.behaviours.context import landmark_summary
from hybrid_nav.behaviours.rays import ray_origins
from hybrid_nav.behaviours.registry import BehaviourParams, behaviour


def bump_escape(contacts, open_side: float, speed: float = 0.3,
                turn: float = 0.8) -> tuple[float, float]:  # noqa: ANN001 - BumperContacts
    """Normalised (v, omega) that moves the base off what its bumper touches.

    ``contacts`` are :class:`~hybrid_nav.sim.sensors.BumperContact` (robot frame: point, and
    the unit push on the base, pointing away from what touches it); their force-weighted mean
    gives one point ``p`` and push ``n``. The touched point moves at ``(v - omega p_y,
    omega p_x)``; it leaves the contact when that has a positive component along ``n``, so
    ``v`` takes the sign of ``n_x`` (backs off a hit in front, drives on from a hit behind)
    and ``omega`` the sign of ``p_x n_y - p_y n_x`` (the turn that lifts the corner off). A
    hit square in front or behind (no turn helps) turns to ``open_side`` (+1 left, -1 right).
    """
    w = np.array([max(c.force, 1e-3) for c in contacts])
    pts = np.array([c.point for c in contacts])
    nrm = np.array([c.normal for c in contacts])
    px, py = (w[:, None] * pts).sum(axis=0) / w.sum()
    nx, ny = (w[:, None] * nrm).sum(axis=0) / w.sum()
    v = speed if nx > 0.3 else -speed
    lever = px * ny - py * nx
    omega = math.copysign(turn, lever) if abs(lever) > 0.05 else turn * open_side
    return v, omega


# ================================================================================ perception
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
            True, description="detect being moved (rays jump from one reading to the next)")

    def __init__(self, name: str, params: BehaviourParams | None = None) -> None:
        super().__init__(name, params)
        self.bb.register_key(key="/sighting", access=Access.WRITE)
        self.bb.register_key(key="/moved_at", access=Access.WRITE)
        self._jump = None
        self._jump_ctx = None

    def step(self) -> Status:
        ctx = self.ctx
        percept = ctx.sense(omni=True)
        self.bb.set("/percept", percept)
        if getattr(self, "_rej_ctx", None) is not ctx:  # a new episode
            self._rej_ctx, self._rejections = ctx, ctx.rejections
        if ctx.rejections != self._rejections:
            # a look-alike station was just told apart: the sighting and the approach
            # controller's search may point at it (the memory, ctx.rejected, hides it now)
            self._rejections = ctx.rejections
            self.bb.set("/sighting", None)
            ctrl = ctx.controller("approach") if "approach" in getattr(
                ctx, "controller_names", {}) else None
            if getattr(ctrl, "searching", False):
                ctrl.reset(ctx.control_context(ctrl))
        if self.params.scan_jump:
            from hybrid_nav.behaviours.search_map import ScanJump

            if self._jump_ctx is not ctx:  # a new episode
                self._jump, self._jump_ctx = ScanJump(), ctx
            r = percept.ranges
            if self._jump.observe(ctx.odometry(), ray_origins(r.bearings_deg),
                                  np.radians(r.bearings_deg), r.distances, r.max_range):
                ctx.count("scan_jump")
                self.bb.set("/moved_at", ctx.time)
                self.bb.set("/sighting", None)
        self.bb.set("/landmark", landmark_summary(percept.landmark))
        lm = percept.landmark
        if lm.in_sight and math.isfinite(lm.range_m):
            from hybrid_nav.sim.assets import GEOMETRY

            x, y, yaw = ctx.odometry()
            cx, cy = x + GEOMETRY.mast_x * math.cos(yaw), y + GEOMETRY.mast_x * math.sin(yaw)
            a = yaw + math.radians(lm.bearing_deg)
            self.bb.set("/sighting", {"t": ctx.time, "from_xy": (cx, cy), "landmark_xy": (
                cx + lm.range_m * math.cos(a), cy + lm.range_m * math.sin(a))})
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

    class Params(BehaviourParams):
        min_pixels: int = Field(1, ge=1, description="smallest landmark blob that counts")
        hold_s: float = Field(0.5, ge=0, description="still in sight this long after the "
                                                      "last picture that showed it")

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
    landmark, horizontal) and ``max_bearing_deg`` of straight ahead (line 10: hand over to docking);
    the running approach's timeline segment then ends as SUCCESS. (A sliver of blended pixels
    with the landmark's hue is not a landmark at all: the detector's outline test rejects a
    blob far shorter than a plate at its range, ``DetectorConfig.min_size_ratio``.)
    """

    class Params(BehaviourParams):
        max_range_m: float = Field(
            1.6, gt=0, description="landmark range that counts as at the table")
        max_bearing_deg: float = Field(
            30.0, gt=0, le=180, description="landmark within this of ahead")

    def check(self) -> bool:
        p = self.percept()
        if p is None or not p.landmark.in_sight:
            return False
        lm = p.landmark
        if math.isnan(lm.range_m):
            return False
        prm = self.params
        ok = lm.range_m <= prm.max_range_m and abs(lm.bearing_deg) <= prm.max_bearing_deg
        if ok:  # the approach that brought the robot here has done its job
            self.ctx.phase_end("approach", "SUCCESS")
        return ok


# ================================================================================ Phase I
@behaviour("wander")
class Wander(LibraryBehaviour):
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

    class Params(BehaviourParams):
        speed: float = Field(0.6, gt=0, le=1, description="normalised forward speed in the open")
        turn: float = Field(0.2, ge=0, le=1, description="largest normalised random turn rate")
        avoid_distance_m: float = Field(
            0.6, gt=0, description="turn away from obstacles nearer than this")
        turn_period_s: float = Field(
            3.0, gt=0, description="sim seconds between random turn changes")
        escape_s: float = Field(1.0, gt=0, description="back-off time after a bump")
        max_seconds: float | None = Field(
            120.0, gt=0, description="wandering before LANDMARK_NOT_FOUND (per docking "
            "attempt, and afresh after each look-alike told apart)")
        search: bool = Field(
            True, description="let a searching approach controller look for a lost landmark")
        search_stall_s: float = Field(
            4.0, gt=0, description="take the wheel back from the controller's search when "
            "the wheel odometry moved less than search_stall_m in this long")
        search_stall_m: float = Field(0.3, ge=0, description="see search_stall_s")
        follow_walls: bool = Field(True, description="patrol along walls (kept on the right)")
        follow_distance_m: float = Field(
            0.6, gt=0, description="gap kept to a followed wall (side rays)")
        follow_max_s: float = Field(
            20.0, gt=0, description="break off across the room after following this long")
        break_off_s: float = Field(
            6.0, gt=0, description="how long a break-off leg ignores walls on the side")
        explore: bool = Field(
            True, description="head for places not visited lately (odometry-frame search map)")
        replan_s: float = Field(1.0, gt=0, description="sim seconds between path re-plans")
        lookahead_m: float = Field(0.6, gt=0, description="pure-pursuit lookahead on the path")
        goal_tolerance_m: float = Field(0.4, gt=0, description="a goal this near is reached")
        stuck_s: float = Field(
            5.0, gt=0, description="give up a goal after this long without getting nearer")
        stuck_patrol_s: float = Field(
            3.0, ge=0, description="then patrol this long before the next goal")
        explore_stop_m: float = Field(
            0.35, gt=0, description="exploring: turn away when the path runs into something "
            "this near (the map keeps paths clear, so nearer than avoid_distance_m)")
        ring_bonus_m: float = Field(
            2.0, ge=0, description="preference (m of path) for goals 1-2.2 m from obstacles")
        forget_s: float = Field(
            60.0, gt=0, description="a place visited this long ago is worth visiting again")
        return_m: float = Field(
            2.0, gt=0, description="radius of the circle round a lost landmark's sighting")
        return_step_deg: float = Field(
            35.0, gt=0, description="step round that circle, either side of the seen line")
        relocalise: bool = Field(
            True, description="forget the map and the last sighting when the range rays "
            "contradict the map (the robot was moved without its odometry knowing)")

    def __init__(self, name: str, params: BehaviourParams | None = None) -> None:
        super().__init__(name, params)
        self.bb.register_key(key="/sighting", access=Access.READ)
        self.bb.register_key(key="/moved_at", access=Access.READ)

    def on_start(self) -> None:
        if self.params.explore and getattr(self, "_map_ctx", None) is not self.ctx:
            self._moved_seen = -math.inf  # /moved_at already acted on (a new episode)
            self._rejections_seen = self.ctx.rejections
            self._start_map()
        self._follow_since: float | None = None
        self._break_until = -1.0
        self._searcher = None
        self._search_watch: tuple[float, float, float] | None = None
        if self.params.search:
            ctrl = self.ctx.controller("approach")
            if getattr(ctrl, "searching", False):
                self._searcher = ctrl
        self._omega = 0.0
        self._next_turn = self.ctx.time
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
        p = self.percept()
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
            origins = self._ray_origins(b)
            if prm.relocalise and self._loss.observe(*self._map.disagreement(
                    pose, origins, np.radians(b), d, p.ranges.max_range)):
                self._forget(t)
            if not self._loss.holding:
                self._map.update(pose, origins, np.radians(b), d, p.ranges.max_range, t)
        if self._searcher is not None and self._searcher.searching and self._search_moving(t):
            a = np.asarray(self._searcher.act(ctx.approach_obs(p)), dtype=float)
            ctx.drive(float(a[0]), float(a[1]))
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
        if pose is not None and t >= self._patrol_until and self._explore(pose, front, left,
                                                                          right):
            return Status.RUNNING
        side_r = float(np.min(d[b <= -50])) if np.any(b <= -50) else p.ranges.max_range
        patrol = prm.follow_walls and t >= self._break_until
        if front < prm.avoid_distance_m:
            # turn towards the more open side (patrolling: left, keeping the wall on the
            # right), creeping only if there is room
            omega = 1.0 if (patrol or left >= right) else -1.0
            v = 0.15 if front > 0.5 * prm.avoid_distance_m else 0.0
            self._next_turn = t  # pick a fresh random turn once clear
            ctx.drive(v, 0.8 * omega)
            return Status.RUNNING
        if patrol and side_r < 1.5 * prm.follow_distance_m:
            if self._follow_since is None:
                self._follow_since = t
            if t - self._follow_since <= prm.follow_max_s:
                slow = min(1.0, front / (2.0 * prm.avoid_distance_m))
                # > 0: too close, turn left; towards the wall only gently (a sharp turn
                # towards a small obstacle on the right would circle round it)
                err = prm.follow_distance_m - side_r
                ctx.drive(prm.speed * slow, float(np.clip(1.5 * err, -0.15, 0.5)))
                return Status.RUNNING
            # followed long enough (perhaps round an obstacle): a leg across the room
            self._follow_since = None
            self._break_until = t + prm.break_off_s
            self._omega = float(ctx.rng.uniform(0.0, prm.turn))
            self._next_turn = t + prm.break_off_s
        elif patrol:
            self._follow_since = None
        if t >= self._next_turn:
            self._omega = float(ctx.rng.uniform(-prm.turn, prm.turn))
            self._next_turn = t + prm.turn_period_s
        # keep off side walls: bias away from the nearer side
        side = (float(np.min(d[b >= 45])) if np.any(b >= 45) else 9.0,
                float(np.min(d[b <= -45])) if np.any(b <= -45) else 9.0)
        bias = 0.0
        if min(side) < 0.5 * prm.avoid_distance_m:
            bias = -0.4 if side[0] < side[1] else 0.4
        slow = min(1.0, front / (2.0 * prm.avoid_distance_m))
        ctx.drive(prm.speed * slow, float(np.clip(self._omega + bias, -1, 1)))
        return Status.RUNNING


    def _search_moving(self, t: float) -> bool:
        """Whether the approach controller's search still gets somewhere: False (and the
        wheel taken back for this spell) once the wheel odometry moved less than
        ``search_stall_m`` in ``search_stall_s`` (creeping against something towards a
        waypoint behind it, or sitting at its waypoint facing a landmark it cannot see)."""
        prm = self.params
        x, y, _ = self.ctx.odometry()
        if self._search_watch is None:
            self._search_watch = (t, x, y)
            return True
        t0, x0, y0 = self._search_watch
        if t - t0 < prm.search_stall_s:
            return True
        if math.hypot(x - x0, y - y0) < prm.search_stall_m:
            self.ctx.count("search_stalled")
            self._searcher = None
            return False
        self._search_watch = (t, x, y)
        return True

    # ------------------------------------------------------------------ explore mode
    def _start_map(self) -> None:
        from hybrid_nav.behaviours.search_map import LossDetector, SearchMap, SearchMapConfig

        prm = self.params
        self._map = SearchMap(SearchMapConfig(ring_bonus_m=prm.ring_bonus_m,
                                              forget_s=prm.forget_s))
        self._map_ctx = self.ctx
        self._goal: tuple[float, float] | None = None
        self._path: list[tuple[float, float]] = []
        self._replan_at = -1.0
        self._patrol_until = -1.0
        self._best = (math.inf, 0.0)  # (nearest to the goal so far, when)
        self._turn_until, self._turn_dir = -1.0, 1.0
        self._returned = -math.inf  # sim time of the last sighting the search went back to
        self._return_goals: list[tuple[float, float]] = []  # round it, still to visit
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
        if getattr(ctrl, "searching", False):
            ctrl.reset(self.ctx.control_context(ctrl))  # its landmark memory is stale too
        self._searcher = None

    def _ray_origins(self, bearings_deg: np.ndarray) -> np.ndarray:
        return ray_origins(bearings_deg)

    def _return_plan(self, pose: tuple[float, float, float], t: float):
        """A plan back to the landmark's last sighting: round a circle of ``return_m`` about
        where it was seen (the brief circling of a table at viewing range), starting on the line
        it was seen on and stepping ``return_step_deg`` either side in turn; one circle per
        sighting. None without a fresh sighting or when every point on it is cut off."""
        sighting = self.bb.get("/sighting") if self.bb.exists("/sighting") else None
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

    def _explore(self, pose: tuple[float, float, float], front: float, left: float,
                 right: float) -> bool:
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
        err = _wrap(math.atan2(target[1] - y, target[0] - x) - yaw)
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
        v = prm.speed * max(0.0, math.cos(err)) ** 2 * slow if front >= prm.explore_stop_m \
            else 0.0  # something near ahead, the path elsewhere: turn on the spot
        ctx.drive(v, float(np.clip(1.5 * err, -1.0, 1.0)))
        return True


# ================================================================================ Phase II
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
            backwards = abs(_wrap(direction - yaw)) > math.pi / 2
            err = _wrap(direction + (math.pi if backwards else 0.0) - yaw)
            if self._state == "turn":
                if abs(err) < math.radians(3.0):
                    self._state = "drive"
                else:
                    ctx.drive(0.0, _turn(err))
                    return Status.RUNNING
            v = min(prm.speed, 1.5 * dist) * (-1.0 if backwards else 1.0)
            ctx.drive(v, float(np.clip(2.0 * err, -0.5, 0.5)))
            return Status.RUNNING
        err = _wrap(gth - yaw)
        if abs(math.degrees(err)) <= prm.tolerance_deg:
            ctx.stop()
            return Status.SUCCESS
        ctx.drive(0.0, _turn(err))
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


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _turn(err: float) -> float:
    """Normalised turn command towards a heading error (rad), with a floor against stalling."""
    omega = float(np.clip(1.2 * err, -0.5, 0.5))
    return math.copysign(max(abs(omega), 0.06), err)


# ================================================================================ Phase III
@behaviour("dock")
class Dock(ControllerLeaf):
    """Phase III: hand control to the dock controller with the forward camera and range rays.

    Reads /episode. Writes /percept (rays, bumper), /forward_landmark, /phase. SUCCESS when the
    controller says done or the rays show the base square at ``done_distance_m`` from the face;
    FAILURE with DOCK_FAILED after ``timeout_s`` sim seconds. (Its false positives come from
    the world: a decoy with a look-alike plate, a push, a bumper tripped by something else.)
    A docking that takes longer than ``lookalike_after_s`` (squaring up to a decoy by a wall,
    say) also measures the plate's height as Phase IV does (``ctx.landmark_height``) within
    ``lookalike_range_m`` of the face: ``lookalike_ticks`` readings in a row off the station's
    design end the docking with DOCK_FAILED and reject the station (``ctx.reject_station``),
    so that the retry heads for another landmark instead of timing out against a decoy.
    """

    phase = "dock"

    class Params(BehaviourParams):
        controller: str = Field("dock", description="controller phase to delegate to")
        timeout_s: float = Field(40.0, gt=0, description="DOCK_FAILED after this many sim seconds")
        done_angle_deg: float = Field(4.0, gt=0, description="face angle that counts as docked")
        done_distance_m: float = Field(
            0.01, ge=0, description="gap that counts as docked without contact")
        settle_ticks: int = Field(2, ge=1, description="ticks the docked reading must hold")
        omni: bool = Field(
            True, description="re-render the omni camera (bearing fallback) on ticks when the "
            "forward camera does not see the landmark, as Dock-v0 does")
        forward_every: int = Field(1, ge=1, description="render the forward camera every N ticks")
        lookalike_after_s: float = Field(
            15.0, ge=0, description="docking this long, check the plate's height as Phase IV "
            "does (a normal docking is left to Phase IV)")
        lookalike_range_m: float = Field(
            0.3, ge=0, description="... within this gap of the face (0: never)")
        max_height_error_m: float = Field(
            0.07, gt=0, description="a plate off its design height by more is a look-alike")
        lookalike_ticks: int = Field(
            5, ge=1, description="consecutive look-alike readings that end the docking")

    def on_start(self) -> None:
        self._t0 = self.ctx.time
        self._ticks = 0
        self._lookalike = 0
        self._settled = 0
        self._forward = None
        self.ctx.count("dock_attempts")
        super().on_start()

    def step(self) -> Status:
        ctx, prm = self.ctx, self.params
        if ctx.time - self._t0 > prm.timeout_s:
            ctx.stop()
            return self.fail("DOCK_FAILED", f"not docked after {prm.timeout_s:.0f} s")
        render_forward = self._ticks % prm.forward_every == 0
        omni = ("fallback" if render_forward else True) if prm.omni else False
        percept = ctx.sense(omni=omni, forward=render_forward)
        if render_forward:
            self._forward = percept.forward
            self.bb.set("/forward_landmark", landmark_summary(self._forward))
        else:
            percept.forward = self._forward
        self.bb.set("/percept", percept)
        if prm.omni:
            self.bb.set("/landmark", landmark_summary(percept.landmark))
        self._ticks += 1
        obs = ctx.dock_obs(percept)
        gap, normal = float(obs[0]), float(obs[1])
        if render_forward and gap <= prm.lookalike_range_m \
                and ctx.time - self._t0 >= prm.lookalike_after_s:
            # Phase IV's height test, early: a look-alike plate on a lower decoy (perhaps by a
            # wall, where squaring up takes long) need not be docked to be told apart
            height = ctx.landmark_height(percept)
            off = height is not None and abs(height[0] - height[1]) > prm.max_height_error_m
            self._lookalike = self._lookalike + 1 if off else 0
            if self._lookalike >= prm.lookalike_ticks:
                ctx.stop()
                ctx.count("look_alikes")
                ctx.reject_station(percept)
                return self.fail("DOCK_FAILED", f"a look-alike station: plate at "
                                 f"{height[0]:.2f} m, expected {height[1]:.2f} m")
        square = abs(math.degrees(normal)) <= prm.done_angle_deg
        touching = ctx.bumper_on_table(percept) or gap <= prm.done_distance_m
        self._settled = self._settled + 1 if (square and touching) else 0
        if self.controller.done or self._settled >= prm.settle_ticks:
            ctx.stop()
            return Status.SUCCESS
        self.act(obs)
        return Status.RUNNING


# ================================================================================ Phase IV
@behaviour("sensor_check")
class SensorCheck(LibraryBehaviour):
    """Phase IV: verify the docked pose from the robot's own sensors; recover from false positives.

    Reads /episode (rays, bumper, forward camera). Writes /percept, /forward_landmark,
    /sensor_check, /phase. After ``settle_s`` at rest it checks: bumper on the table or face
    within ``max_gap_m``; face angle (rays) within ``max_face_angle_deg``; landmark bearing in
    the forward camera within ``max_bearing_deg``; the plate's height above the floor (forward
    camera elevation x the distance the rays give, ``ctx.landmark_height``) within
    ``max_height_error_m`` of the station's design: a look-alike plate on a lower decoy fails
    this, and the station is rejected (``ctx.reject_station``: the omni detector ignores it from
    then on, so the retry heads for another landmark). SUCCESS when all hold. A false positive
    backs off ``backoff_m`` (pose correction) when the base is close to the face, then FAILS with
    SENSOR_CHECK_FAILED so that an enclosing retry returns to Phase III (bounded retries).
    """

    phase = "check"

    class Params(BehaviourParams):
        settle_s: float = Field(0.3, ge=0, description="wait at rest before measuring")
        max_gap_m: float = Field(0.06, gt=0, description="largest face distance without contact")
        max_face_angle_deg: float = Field(5.0, gt=0, description="largest face angle (rays)")
        max_bearing_deg: float = Field(
            8.0, gt=0, description="largest forward-camera landmark bearing")
        require_landmark: bool = Field(True, description="the forward camera must see the landmark")
        max_height_error_m: float = Field(
            0.07, gt=0, description="largest error of the plate's height above the floor")
        backoff_m: float = Field(0.3, ge=0, description="pose correction: back off this far")
        backoff_speed: float = Field(0.3, gt=0, le=1, description="normalised back-off speed")

    def on_start(self) -> None:
        self._t0 = self.ctx.time
        self._state = "settle"
        self._backoff_until = 0.0
        self.ctx.stop()

    def step(self) -> Status:
        ctx, prm = self.ctx, self.params
        if self._state == "settle":
            ctx.stop()
            if ctx.time - self._t0 < prm.settle_s:
                return Status.RUNNING
            verdict = self.measure()
            self.bb.set("/sensor_check", verdict)
            if verdict["ok"]:
                return Status.SUCCESS
            ctx.count("false_positives")
            if verdict["look_alike"]:
                ctx.count("look_alikes")
                ctx.reject_station(self.percept())
            if prm.backoff_m > 0 and verdict["distance_m"] < prm.backoff_m:
                self._state = "backoff"
                speed = prm.backoff_speed * ctx.max_speed
                self._backoff_until = ctx.time + prm.backoff_m / speed
            else:
                return self.fail("SENSOR_CHECK_FAILED", ", ".join(verdict["reasons"]))
        if self._state == "backoff":
            if ctx.time < self._backoff_until:
                ctx.drive(-prm.backoff_speed, 0.0)
                return Status.RUNNING
            ctx.stop()
            reasons = self.bb.get("/sensor_check")["reasons"]
            return self.fail("SENSOR_CHECK_FAILED", ", ".join(reasons))
        return Status.FAILURE  # pragma: no cover

    def measure(self) -> dict:
        ctx, prm = self.ctx, self.params
        percept = ctx.sense(omni=False, forward=True)
        self.bb.set("/percept", percept)
        forward = percept.forward
        self.bb.set("/forward_landmark", landmark_summary(forward))
        dist, angle, found = ctx.face(percept)
        contact = ctx.bumper_on_table(percept)
        reasons = []
        if not found:
            reasons.append("no table face in the range rays")
        elif not contact and dist > prm.max_gap_m:
            reasons.append(f"gap {dist:.3f} m")
        if abs(math.degrees(angle)) > prm.max_face_angle_deg:
            reasons.append(f"face angle {math.degrees(angle):.1f} deg")
        bearing = forward.bearing_deg if forward is not None and forward.in_sight else None
        if bearing is None:
            if prm.require_landmark:
                reasons.append("landmark not in forward camera")
        elif abs(bearing) > prm.max_bearing_deg:
            reasons.append(f"landmark bearing {bearing:.1f} deg")
        # measured whenever the forward camera sees a plate and the rays or the front bumper
        # give the distance to the face (rays starting inside a pressed face miss it)
        height = ctx.landmark_height(percept) if bearing is not None else None
        look_alike = height is not None and abs(height[0] - height[1]) > prm.max_height_error_m
        if look_alike:
            reasons.append(f"plate at {height[0]:.2f} m, expected {height[1]:.2f} m "
                           f"(a look-alike station)")
        return {"ok": not reasons, "reasons": reasons, "distance_m": round(float(dist), 4),
                "face_deg": round(math.degrees(angle), 2), "contact": bool(contact),
                "bearing_deg": None if bearing is None else round(float(bearing), 2),
                "plate_height_m": None if height is None else round(float(height[0]), 3),
                "look_alike": look_alike}


# ================================================================================ grasping
@behaviour("grasp")
class Grasp(ControllerLeaf):
    """Hand control to the grasp controller (``ik``, ``ik_oracle`` or the learned ``cacla``).

    Reads /episode. Writes /phase. The controller plans on reset (the robot must be docked);
    SUCCESS when it reports done; FAILURE with its failure code (e.g. NO_GRASP_PLAN) or
    GRASP_FAILED after ``timeout_s`` sim seconds.
    """

    phase = "grasp"

    class Params(BehaviourParams):
        controller: str = Field("grasp", description="controller phase to delegate to")
        timeout_s: float = Field(30.0, gt=0, description="GRASP_FAILED after this many sim seconds")
        control_hz: float = Field(20.0, gt=0, description="controller rate (Grasp-v0: 20 Hz)")

    def on_start(self) -> None:
        self._t0 = self.ctx.time
        self.ctx.stop()
        super().on_start()

    def command(self, action: np.ndarray) -> None:
        self.ctx.apply_grasp(action)

    def step(self) -> Status:
        ctrl = self.controller
        if ctrl.failure:
            return self.fail(str(ctrl.failure))
        if ctrl.done:
            return Status.SUCCESS
        if self.ctx.time - self._t0 > self.params.timeout_s:
            return self.fail("GRASP_FAILED", f"not done after {self.params.timeout_s:.0f} s")
        # The controller runs faster than the tick: all but the last control period of this
        # tick are simulated here, the last one by the runner after the tick.
        ctx = self.ctx
        substeps = max(1, int(round(ctx.tick_period * self.params.control_hz)))
        for i in range(substeps):
            if ctrl.done:
                break
            self.act(ctx.grasp_obs())
            if i < substeps - 1:
                ctx.advance(1.0 / self.params.control_hz)
        return Status.RUNNING


@behaviour("verify_lift")
class VerifyLift(LibraryBehaviour):
    """Verify the grasp from the gripper's own sensors: the can is held for ``hold_s`` sim seconds.

    Reads /episode (gripper width and finger forces). Writes /phase, /grasp_check. Held means
    the fingers stalled on something about the can's width (``object_width_m``
    -``width_below_m``/+``width_above_m``: not closed on nothing, not blocked open) with both
    finger motors loaded (at least ``min_force_n``), as a robot checks a grasp without seeing
    the can. SUCCESS once held for ``hold_s``; FAILURE with GRASP_SLIPPED when not within
    ``timeout_s``. (The episode's success rule, can height and can contacts, is the scorer's
    ground truth and is not read here.)
    """

    phase = "verify"

    class Params(BehaviourParams):
        object_width_m: float = Field(0.06, gt=0, description="width of the grasped object")
        width_below_m: float = Field(
            0.012, ge=0, description="fingers this much narrower than the object: slipped")
        width_above_m: float = Field(
            0.012, ge=0, description="fingers this much wider than the object: not closed")
        min_force_n: float = Field(5.0, gt=0, description="finger motor force that counts as "
                                   "loaded")
        hold_s: float = Field(1.0, ge=0, description="how long it must stay held")
        timeout_s: float = Field(4.0, gt=0, description="GRASP_SLIPPED after this many sim seconds")

    def on_start(self) -> None:
        self._t0 = self.ctx.time
        self._since: float | None = None

    def held(self) -> tuple[bool, str]:
        """(held, why not) from one gripper reading."""
        prm = self.params
        g = self.ctx.gripper()
        lo, hi = prm.object_width_m - prm.width_below_m, prm.object_width_m + prm.width_above_m
        self.bb.set("/grasp_check", {"width_m": round(float(g.width), 4),
                                     "forces_n": [round(float(f), 2) for f in g.forces]})
        if g.width < lo:
            return False, f"fingers closed to {g.width * 1000:.0f} mm: nothing held"
        if g.width > hi:
            return False, f"fingers at {g.width * 1000:.0f} mm: not closed on the object"
        if min(g.forces) < prm.min_force_n:
            return False, f"finger forces {min(g.forces):.1f} N: not loaded"
        return True, ""

    def step(self) -> Status:
        ctx, prm = self.ctx, self.params
        t = ctx.time
        ok, why = self.held()
        if ok:
            if self._since is None:
                self._since = t
            if t - self._since >= prm.hold_s - 1e-9:
                return Status.SUCCESS
        else:
            self._since = None
        if t - self._t0 > prm.timeout_s:
            return self.fail("GRASP_SLIPPED", why)
        return Status.RUNNING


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


# ================================================================================ utilities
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
