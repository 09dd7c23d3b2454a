"""Phase I's memory: an odometry-frame grid of what the range rays saw and where the robot was.

The lecture's wandering (lines 5, 9) has no memory: a random walk or a wall patrol may circle
one half of a big or cluttered arena for minutes while the landmark, seen only from the front
of its hood, is in the other. :class:`SearchMap` remembers, from the robot's own sensors only
(wheel odometry and the range rays, never the simulator's pose):

* *occupancy*: per cell a log-odds of "something stands here", raised at each ray's end and
  lowered along the cells the ray crossed (clamped, so that the map forgets what odometry drift
  smeared: a cell seen free often enough becomes free again);
* *visits*: the sim time each cell was last within ``visit_radius_m`` of the robot.

:meth:`SearchMap.plan` picks where to look from next: a free cell not visited for
``forget_s`` seconds, reachable on the inflated grid (a wavefront from the robot), the nearest
by path length, with bonuses for the *ring* around things the rays saw (``ring_m`` from an
occupied cell: the table is one of them, and its front, whence the plate is seen, lies on its
ring) and for *frontier* cells (free beside unknown), and a penalty for turning away from the
current heading. The omni panorama sees all round, so a goal is a position, not a view
direction. It also gives the cells to drive through (waypoints in the odometry frame), traced
down the same wavefront.

*Localisation loss*: the map is only as good as the odometry under it. A robot picked up and
put down elsewhere (a kidnap) or shoved hard keeps its odometry, so its map and everything
remembered in that frame are wrong. :meth:`SearchMap.disagreement` compares a reading of the
rays with the map before it is folded in: a ray that ends inside space the map saw free many
times (its end cell and the cells round it sure-free), or that passes through a cell the map is
sure is blocked, contradicts it. :class:`LossDetector` calls the map lost when most judged rays
contradict it for several readings in a row (a contradicting reading is held back from the
map meanwhile, or it would overwrite the evidence); the wander search then forgets it
("relocalise by forgetting").

A kidnap is also caught where no map is yet, in any phase: :class:`ScanJump` predicts each
reading of the rays from the one before, moved by the odometry between them (a tick is 0.1 s:
the robot moves a few centimetres); most rays far from their prediction at once mean the robot
was moved without its wheels turning.

Pure numpy; the frame is the wheel odometry's (it starts where the robot was put down).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from hybrid_nav.config import Config

_NEIGHBOURS = (
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 1, math.sqrt(2)),
    (1, -1, math.sqrt(2)),
    (-1, 1, math.sqrt(2)),
    (-1, -1, math.sqrt(2)),
)


class SearchMapConfig(Config):
    """Grid and goal-choice settings (metres, seconds, log-odds)."""

    resolution_m: float = Field(0.2, description="Side of one grid cell (m).")
    size_m: float = Field(
        32.0,
        description="Side of the square grid, centred on the odometry origin (an arena is at most "
        "10 m).",
    )
    hit: float = Field(0.9, description="Log-odds added at a ray's end (something is there).")
    miss: float = Field(0.4, description="Log-odds removed along a ray (free space).")
    clamp: tuple[float, float] = Field(
        (-2.0, 3.0), description="Lowest and highest log-odds a cell may hold."
    )
    occupied_above: float = Field(
        0.5, description="Log-odds above which a cell counts as occupied."
    )
    free_below: float = Field(-0.3, description="Log-odds below which a seen cell counts as free.")
    inflate_m: float = Field(
        0.3,
        description="Cells this near an occupied one are not driven through (the base is 0.5 m "
        "wide and the sampled worlds keep 0.7 m passages).",
    )
    clear_m: float = Field(
        0.5,
        description="Cells this near an occupied one cost ``1 + near_cost`` per step: paths keep "
        "this clear where there is room.",
    )
    near_cost: float = Field(
        2.0,
        description="Extra path cost per step through a cell within ``clear_m`` of an occupied "
        "one.",
    )
    visit_radius_m: float = Field(
        1.0, description="Cells within this of the robot are marked visited."
    )
    forget_s: float = Field(
        60.0, description="A cell visited longer ago than this is worth visiting again."
    )
    ring_m: tuple[float, float] = Field(
        (1.0, 2.2),
        description="Distances (m) from obstacles between which a goal earns ``ring_bonus_m``.",
    )
    ring_bonus_m: float = Field(
        2.0,
        description="Preference (m of path) for goals in the ring round obstacles (where a table "
        "stands).",
    )
    frontier_bonus_m: float = Field(
        1.0, description="Preference (m of path) for goals next to unseen cells."
    )
    turn_cost_m: float = Field(
        0.6, description="Path-length equivalent of turning half round (per radian: this / pi)."
    )
    min_goal_m: float = Field(
        1.2, description="Goals nearer than this (path length) are not worth a leg."
    )
    sure_free: float = Field(
        -1.5,
        description="Log-odds at or below which a cell is sure-free (seen free on several "
        "readings).",
    )
    sure_blocked: float = Field(
        2.0,
        description="Log-odds at or above which a cell is sure-blocked (hit on several readings).",
    )
    pass_margin_m: float = Field(
        0.4,
        description='A ray "passes through" a cell only this far short of its end (drift, noise).',
    )


class SearchMap:
    """Occupancy log-odds and last-visit times on an odometry-frame grid (see module)."""

    def __init__(self, config: SearchMapConfig | None = None) -> None:
        self.cfg = config or SearchMapConfig()
        n = int(math.ceil(self.cfg.size_m / self.cfg.resolution_m))
        self.n = n
        self.logodds = np.zeros((n, n), np.float32)
        self.seen = np.zeros((n, n), bool)
        self.visited = np.full((n, n), -np.inf)
        self._lo = np.array([n, n])  # bounding box of seen cells (inclusive lo, exclusive hi)
        self._hi = np.array([0, 0])
        r = int(math.ceil(self.cfg.visit_radius_m / self.cfg.resolution_m))
        oi, oj = np.mgrid[-r : r + 1, -r : r + 1]
        keep = np.hypot(oi, oj) * self.cfg.resolution_m <= self.cfg.visit_radius_m
        self._visit_offsets = (oi[keep], oj[keep])

    # ------------------------------------------------------------------ frames
    def cell(self, x: float, y: float) -> tuple[int, int]:
        """Grid index (i along x, j along y) of an odometry-frame point (clipped to the grid)."""
        res, half = self.cfg.resolution_m, self.n // 2
        i = int(np.clip(math.floor(x / res) + half, 0, self.n - 1))
        j = int(np.clip(math.floor(y / res) + half, 0, self.n - 1))
        return i, j

    def centre(self, i: int, j: int) -> tuple[float, float]:
        res, half = self.cfg.resolution_m, self.n // 2
        return (i - half + 0.5) * res, (j - half + 0.5) * res

    def _cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        res, half = self.cfg.resolution_m, self.n // 2
        ij = np.floor(xy / res).astype(int) + half
        ij = np.clip(ij, 0, self.n - 1)
        return ij[:, 0], ij[:, 1]

    # ------------------------------------------------------------------ sensing
    def update(
        self,
        pose: tuple[float, float, float],
        origins: np.ndarray,
        bearings_rad: np.ndarray,
        distances: np.ndarray,
        max_range: float,
        t: float,
    ) -> None:
        """Fold one reading of the rays in, and mark the cells near the robot visited.

        ``pose`` is the odometry pose (x, y, yaw); ``origins`` each ray's start in the robot
        frame (N x 2); ``bearings_rad`` its direction (robot frame); ``distances`` its reading.
        """
        cfg = self.cfg
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        ox, oy, dx, dy = self._ray_frame(pose, origins, bearings_rad)
        step = 0.5 * cfg.resolution_m
        free_pts, hit_pts = [], []
        for k in range(len(distances)):
            d = float(distances[k])
            hit = d < max_range - 1e-3
            # free up to half a cell short of the hit (the hit cell itself stays occupied)
            along = np.arange(0.0, max(d - (step if hit else 0.0), 0.0), step)
            free_pts.append(np.stack([ox[k] + along * dx[k], oy[k] + along * dy[k]], axis=1))
            if hit:
                hit_pts.append((ox[k] + d * dx[k], oy[k] + d * dy[k]))
        # the robot's own footprint is free
        free_pts.append(np.array([[x, y], [x + 0.2 * c, y + 0.2 * s], [x - 0.2 * c, y - 0.2 * s]]))
        fi, fj = self._cells(np.concatenate(free_pts))
        flat_free = np.unique(fi * self.n + fj)
        flat_hit = np.array([], int)
        if hit_pts:
            hi_, hj = self._cells(np.array(hit_pts))
            flat_hit = np.unique(hi_ * self.n + hj)
            flat_free = np.setdiff1d(flat_free, flat_hit, assume_unique=True)
        lo_, hi_clamp = cfg.clamp
        lo = self.logodds.reshape(-1)
        lo[flat_free] = np.maximum(lo[flat_free] - cfg.miss, lo_)
        lo[flat_hit] = np.minimum(lo[flat_hit] + cfg.hit, hi_clamp)
        seen = self.seen.reshape(-1)
        seen[flat_free] = True
        seen[flat_hit] = True
        both = np.concatenate([flat_free, flat_hit])
        bi, bj = both // self.n, both % self.n
        self._lo = np.minimum(self._lo, [bi.min(), bj.min()])
        self._hi = np.maximum(self._hi, [bi.max() + 1, bj.max() + 1])
        ci, cj = self.cell(x, y)
        vi = np.clip(ci + self._visit_offsets[0], 0, self.n - 1)
        vj = np.clip(cj + self._visit_offsets[1], 0, self.n - 1)
        self.visited[vi, vj] = t

    def _ray_frame(
        self, pose: tuple[float, float, float], origins: np.ndarray, bearings_rad: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        ox = x + c * origins[:, 0] - s * origins[:, 1]
        oy = y + s * origins[:, 0] + c * origins[:, 1]
        ang = yaw + bearings_rad
        return ox, oy, np.cos(ang), np.sin(ang)

    def disagreement(
        self,
        pose: tuple[float, float, float],
        origins: np.ndarray,
        bearings_rad: np.ndarray,
        distances: np.ndarray,
        max_range: float,
    ) -> tuple[int, int]:
        """How many rays of one reading contradict the map, and how many it could judge.

        Same arguments as :meth:`update` (call it before folding the reading in). A ray is
        judged when the map has seen the cells it speaks of; it contradicts the map when it
        ends (a hit) where the map is sure-free all round (3 x 3 cells: one cell of drift is
        forgiven), or when its free stretch, ``pass_margin_m`` short of its end, crosses a
        sure-blocked cell.
        """
        cfg = self.cfg
        ox, oy, dx, dy = self._ray_frame(pose, origins, bearings_rad)
        step = 0.5 * cfg.resolution_m
        lo = self.logodds
        pad = np.pad(lo, 1, constant_values=0.0)  # off the grid: unknown, never sure
        seen_pad = np.pad(self.seen, 1, constant_values=False)
        bad = judged = 0
        for k in range(len(distances)):
            d = float(distances[k])
            hit = d < max_range - 1e-3
            this_judged = this_bad = False
            if hit:
                i, j = self.cell(ox[k] + d * dx[k], oy[k] + d * dy[k])
                block = pad[i : i + 3, j : j + 3]
                if seen_pad[i : i + 3, j : j + 3].all():
                    this_judged = True
                    this_bad = bool(block.max() <= cfg.sure_free)
            along = np.arange(0.2, d - cfg.pass_margin_m, step)
            if len(along):
                ci, cj = self._cells(
                    np.stack([ox[k] + along * dx[k], oy[k] + along * dy[k]], axis=1)
                )
                seen = self.seen[ci, cj]
                if seen.any():
                    this_judged = True
                    this_bad = this_bad or bool((lo[ci, cj][seen] >= cfg.sure_blocked).any())
            judged += this_judged
            bad += this_bad
        return bad, judged

    def mark_visited(self, x: float, y: float, t: float) -> None:
        """Mark the disc round (x, y) visited (e.g. a goal that could not be reached)."""
        ci, cj = self.cell(x, y)
        vi = np.clip(ci + self._visit_offsets[0], 0, self.n - 1)
        vj = np.clip(cj + self._visit_offsets[1], 0, self.n - 1)
        self.visited[vi, vj] = t

    # ------------------------------------------------------------------ planning
    def _window(self, *points: tuple[float, ...]) -> tuple[slice, slice]:
        """The part of the grid worth planning on: the seen cells' box and ``points`` (the
        robot, a goal), plus a margin."""
        m = 3
        lo, hi = self._lo.copy(), self._hi.copy()
        for pt in points:
            c = np.array(self.cell(pt[0], pt[1]))
            lo, hi = np.minimum(lo, c), np.maximum(hi, c + 1)
        return (
            slice(max(0, int(lo[0]) - m), min(self.n, int(hi[0]) + m)),
            slice(max(0, int(lo[1]) - m), min(self.n, int(hi[1]) + m)),
        )

    @staticmethod
    def _dilate(mask: np.ndarray, cells: int) -> np.ndarray:
        """``mask`` grown by ``cells`` (a square neighbourhood, shift by shift)."""
        out = mask.copy()
        for _ in range(cells):
            grown = out.copy()
            grown[1:, :] |= out[:-1, :]
            grown[:-1, :] |= out[1:, :]
            grown[:, 1:] |= out[:, :-1]
            grown[:, :-1] |= out[:, 1:]
            out = grown
        return out

    @staticmethod
    def wavefront(
        passable: np.ndarray,
        start: tuple[int, int],
        weight: np.ndarray | None = None,
        max_iter: int = 1000,
    ) -> np.ndarray:
        """Path cost (cells, 8-connected; a step into a cell costs its ``weight``, default 1)
        from ``start`` to every passable cell (inf if cut off), by repeated relaxation over
        the eight shifts of the array."""
        dist: np.ndarray = np.full(passable.shape, np.inf)
        dist[start] = 0.0
        w = np.ones(passable.shape) if weight is None else weight
        for _ in range(max_iter):
            new = dist.copy()
            for di, dj, c in _NEIGHBOURS:
                src = dist[
                    max(0, -di) : dist.shape[0] - max(0, di),
                    max(0, -dj) : dist.shape[1] - max(0, dj),
                ]
                dst = new[max(0, di) :, max(0, dj) :][: src.shape[0], : src.shape[1]]
                wd = w[max(0, di) :, max(0, dj) :][: src.shape[0], : src.shape[1]]
                np.minimum(dst, src + c * wd, out=dst)
            new[~passable] = np.inf
            new[start] = 0.0
            if np.array_equal(new, dist):
                break
            dist = new
        return dist

    def _plan_grids(
        self, pose: tuple[float, float, float], *also: tuple[float, float]
    ) -> tuple[slice, slice, np.ndarray, np.ndarray, np.ndarray, tuple[int, int], np.ndarray]:
        cfg = self.cfg
        wi, wj = self._window(pose, *also)
        lo = self.logodds[wi, wj]
        occupied = lo > cfg.occupied_above
        free = self.seen[wi, wj] & (lo < cfg.free_below)
        blocked = self._dilate(occupied, int(round(cfg.inflate_m / cfg.resolution_m)))
        ci, cj = self.cell(pose[0], pose[1])
        start = (ci - wi.start, cj - wj.start)
        # the robot stands where it stands: its own cell and the cells round it may be left
        passable = ~blocked
        si, sj = start
        passable[max(0, si - 1) : si + 2, max(0, sj - 1) : sj + 2] = True
        passable &= ~occupied
        passable[start] = True
        near = self._dilate(occupied, int(round(cfg.clear_m / cfg.resolution_m)))
        weight = 1.0 + cfg.near_cost * near
        return wi, wj, occupied, free, passable, start, weight

    def plan(
        self, pose: tuple[float, float, float], t: float, goal: tuple[float, float] | None = None
    ) -> tuple[tuple[float, float], list[tuple[float, float]]] | None:
        """The next place to look from and the waypoints there (odometry frame), or None when
        nothing is left to visit (or ``goal``, when given, is cut off).

        Without ``goal``: choose it (see the module docstring). One wavefront from the robot
        gives both the path lengths that rank the candidates and the path, traced back from
        the goal down the wavefront."""
        cfg = self.cfg
        res = cfg.resolution_m
        wi, wj, occupied, free, passable, start, weight = self._plan_grids(
            pose, *([] if goal is None else [goal])
        )
        dist = self.wavefront(passable, start, weight)
        if goal is None:
            stale = (t - self.visited[wi, wj]) >= cfg.forget_s
            cand = free & passable & stale & np.isfinite(dist) & (dist * res >= cfg.min_goal_m)
            if not cand.any():
                return None
            ring_lo = self._dilate(occupied, int(round(cfg.ring_m[0] / res)))
            ring_hi = self._dilate(occupied, int(round(cfg.ring_m[1] / res)))
            ring = ring_hi & ~ring_lo
            frontier = self._dilate(~self.seen[wi, wj], 1) & free
            ii, jj = np.nonzero(cand)
            gx = (ii + wi.start - self.n // 2 + 0.5) * res
            gy = (jj + wj.start - self.n // 2 + 0.5) * res
            heading = np.arctan2(gy - pose[1], gx - pose[0])
            turn = np.abs((heading - pose[2] + np.pi) % (2 * np.pi) - np.pi)
            cost = (
                dist[ii, jj] * res
                + cfg.turn_cost_m * turn / np.pi
                - cfg.ring_bonus_m * ring[ii, jj]
                - cfg.frontier_bonus_m * frontier[ii, jj]
            )
            k = int(np.argmin(cost))
            gi, gj = int(ii[k]), int(jj[k])
        else:
            gi, gj = self.cell(*goal)
            gi, gj = gi - wi.start, gj - wj.start
            if not (0 <= gi < dist.shape[0] and 0 <= gj < dist.shape[1]) or not np.isfinite(
                dist[gi, gj]
            ):
                return None
        cells = [(gi, gj)]
        i, j = gi, gj
        for _ in range(4 * sum(dist.shape)):  # down the wavefront to the robot
            if (i, j) == start:
                break
            best, nxt = dist[i, j], None
            for di, dj, c in _NEIGHBOURS:
                a, b = i + di, j + dj
                if (
                    0 <= a < dist.shape[0]
                    and 0 <= b < dist.shape[1]
                    and dist[a, b] + c * weight[i, j] <= best
                ):
                    best, nxt = dist[a, b] + c * weight[i, j], (a, b)
            if nxt is None:
                break
            i, j = nxt
            cells.append(nxt)
        path = [self.centre(a + wi.start, b + wj.start) for a, b in reversed(cells)]
        return self.centre(gi + wi.start, gj + wj.start), path


class LossDetectorConfig(Config):
    """When a run of readings that contradict the map means the map is lost."""

    min_judged: int = Field(
        5,
        description="Readings judging fewer rays than this say nothing (the map is still thin "
        "there).",
    )
    min_bad: int = Field(
        3,
        description="A reading is bad only when at least this many judged rays contradict the map.",
    )
    fraction: float = Field(
        0.4,
        description="A reading is *bad* when at least ``min_bad`` and this fraction of judged rays "
        "contradict the map.",
    )
    run: int = Field(4, description="This many bad readings in a row: the map is lost.")


class LossDetector:
    """Localisation loss from the rays against the map (see the module docstring)."""

    def __init__(self, config: LossDetectorConfig | None = None) -> None:
        self.cfg = config or LossDetectorConfig()
        self.streak = 0

    @property
    def holding(self) -> bool:
        """The last readings contradicted the map: keep them out of it until the verdict."""
        return self.streak > 0

    def observe(self, bad: int, judged: int) -> bool:
        """Fold in one reading's :meth:`SearchMap.disagreement`; True when the map is lost
        (the streak then starts afresh)."""
        cfg = self.cfg
        if judged < cfg.min_judged:
            return False  # no verdict: neither breaks nor extends the streak
        if bad >= cfg.min_bad and bad >= cfg.fraction * judged:
            self.streak += 1
        else:
            self.streak = 0
        if self.streak >= cfg.run:
            self.streak = 0
            return True
        return False


def _ray_world(
    pose: tuple[float, float, float], origins: np.ndarray, bearings_rad: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Each ray's start and unit direction in the odometry frame (N x 2 each)."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    start = np.stack(
        [x + c * origins[:, 0] - s * origins[:, 1], y + s * origins[:, 0] + c * origins[:, 1]],
        axis=1,
    )
    ang = yaw + bearings_rad
    return start, np.stack([np.cos(ang), np.sin(ang)], axis=1)


class ScanJumpConfig(Config):
    """When one reading of the rays is too far from the one before to be the same place."""

    match_m: float = Field(
        0.3,
        description="A hit point is matched by one of the other reading's within this (the rays "
        "are 10 degrees apart: 0.35 m at their 2 m range; pushes and slip move less in "
        "a tick).",
    )
    fov_deg: float = Field(
        80.0,
        description="Only points this far either side of ahead, and ``range_margin_m`` inside the "
        "rays' range, of the other reading are judged (points at the edge of view come "
        "and go).",
    )
    range_margin_m: float = Field(
        0.3, description="Points within this of the rays' range are not judged (m)."
    )
    min_judged: int = Field(3, description="Fewer judged points than this say nothing.")
    fraction: float = Field(
        0.7, description="A jump when at least this fraction of the judged points is unmatched."
    )
    object_m: float = Field(
        1.2,
        description="Unmatched new hit points that all lie where the reading before saw free "
        "space, within this of each other, are one thing that appeared (a panel put in "
        "the way, a person), not a jump: they, and the old points now in their shadow, "
        "are not judged.",
    )
    min_matched: int = Field(
        4,
        description="... and only when this many judged points of the two readings still match "
        "(the rest of the scene says the robot did not move; a kidnap next to one box "
        "matches nothing).",
    )
    beam_deg: float = Field(
        6.0,
        description="A point lies on a ray when it is this near the ray's direction (the rays are "
        "10 degrees apart).",
    )


_Rays = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""Rays as (start points N x 2, unit directions N x 2, readings N, hit N)."""


class ScanJump:
    """Scan-to-scan consistency of the range rays under the odometry (see module docstring)."""

    def __init__(self, config: ScanJumpConfig | None = None) -> None:
        self.cfg = config or ScanJumpConfig()
        self._prev: tuple[tuple[float, float, float], np.ndarray, _Rays] | None = None

    def _in_view(
        self, pose: tuple[float, float, float], pts: np.ndarray, max_range: float
    ) -> np.ndarray:
        x, y, yaw = pose
        rel = pts - np.array([x, y])
        r = np.hypot(rel[:, 0], rel[:, 1])
        b = np.abs((np.arctan2(rel[:, 1], rel[:, 0]) - yaw + np.pi) % (2 * np.pi) - np.pi)
        seen: np.ndarray = (b <= math.radians(self.cfg.fov_deg)) & (
            r <= max_range - self.cfg.range_margin_m
        )
        return seen

    def _along(self, rays: _Rays, pts: np.ndarray, beyond: bool) -> np.ndarray:
        """Which ``pts`` lie on one of ``rays`` (start, unit direction, reading) short of its
        end (``beyond`` False: in the free space it saw) or behind its hit (``beyond`` True: in
        its shadow), by more than ``match_m``."""
        start, u, d, hit = rays
        rel = pts[:, None, :] - start[None, :, :]
        along = (rel * u[None]).sum(axis=2)
        perp = np.abs(rel[..., 0] * u[None, :, 1] - rel[..., 1] * u[None, :, 0])
        on = (along > 0) & (perp <= along * math.tan(math.radians(self.cfg.beam_deg)) + 0.05)
        if beyond:
            on &= hit[None] & (along > d[None] + self.cfg.match_m)
        else:
            on &= along < d[None] - self.cfg.match_m
        hits: np.ndarray = on.any(axis=1)
        return hits

    def disagreement(
        self,
        pose: tuple[float, float, float],
        origins: np.ndarray,
        bearings_rad: np.ndarray,
        distances: np.ndarray,
        max_range: float,
    ) -> tuple[int, int]:
        """(unmatched hit points, judged hit points), then remember this reading.

        Both readings' hit points go into the odometry frame; a point of either that lies
        well inside the other reading's view is judged, and is unmatched when no hit point
        of the other lies within ``match_m``. Except something that appeared: when the new
        unmatched points all lie in space the reading before saw free (its rays passed them)
        and within ``object_m`` of each other, and at least ``min_matched`` judged points
        still match, they and the old points now in their shadow are left unjudged (one body
        put in the way, not the robot moved)."""
        cfg = self.cfg
        start, u = _ray_world(pose, origins, bearings_rad)
        d = np.asarray(distances, float)
        hit = d < max_range - 1e-3
        pts = start[hit] + d[hit, None] * u[hit]
        rays = (start, u, d, hit)
        bad = judged = 0
        if self._prev is not None:
            prev_pose, prev, prev_rays = self._prev
            unmatched, view = [], []
            for a, b, b_pose in ((prev, pts, pose), (pts, prev, prev_pose)):
                v = self._in_view(b_pose, a, max_range) if len(a) else np.zeros(0, bool)
                un = v.copy()
                if len(a) and len(b) and v.any():
                    gap = np.hypot(
                        a[v, None, 0] - b[None, :, 0], a[v, None, 1] - b[None, :, 1]
                    ).min(axis=1)
                    un[v] = gap > cfg.match_m
                view.append(v)
                unmatched.append(un)
            new_un = pts[unmatched[1]]
            if (
                len(new_un)
                and math.hypot(*np.ptp(new_un, axis=0)) <= cfg.object_m
                and self._along(prev_rays, new_un, beyond=False).all()
            ):
                # one compact thing where the last reading saw free space: it appeared, if
                # the rest of the scene agrees (points still matching) or everything the last
                # reading saw and this one does not is hidden right behind it
                matched = int((view[0] & ~unmatched[0]).sum() + (view[1] & ~unmatched[1]).sum())
                hidden = (
                    (unmatched[0] & self._along(rays, prev, beyond=True))
                    if len(prev)
                    else np.zeros(0, bool)
                )
                if matched >= cfg.min_matched or (
                    hidden.any() and np.array_equal(hidden, unmatched[0])
                ):
                    view[1] = view[1] & ~unmatched[1]
                    unmatched[1] = np.zeros_like(unmatched[1])
                    view[0] = view[0] & ~hidden
                    unmatched[0] = unmatched[0] & ~hidden
            judged = int(view[0].sum() + view[1].sum())
            bad = int(unmatched[0].sum() + unmatched[1].sum())
        self._prev = (pose, pts, rays)
        return bad, judged

    def observe(
        self,
        pose: tuple[float, float, float],
        origins: np.ndarray,
        bearings_rad: np.ndarray,
        distances: np.ndarray,
        max_range: float,
    ) -> bool:
        """True when this reading jumped from the last one (the robot was moved)."""
        bad, judged = self.disagreement(pose, origins, bearings_rad, distances, max_range)
        return judged >= self.cfg.min_judged and bad >= self.cfg.fraction * judged
