"""The search map (Phase I's memory): rays fold into an odometry-frame grid, goals are places not
visited lately, paths go round what the rays saw. Pure numpy: a ray caster on a box room stands
in for the robot's rays, a unicycle integrates the commanded motion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_nav.behaviours.search_map import SearchMap, SearchMapConfig

BEARINGS = np.radians(np.arange(-90.0, 91.0, 10.0))
ORIGINS = np.zeros((len(BEARINGS), 2))


def cast(pose, boxes, max_range=2.0):
    """Ray distances from ``pose`` to axis-aligned ``boxes`` [(x0, y0, x1, y1)] (slab test)."""
    x, y, yaw = pose
    out = np.full(len(BEARINGS), max_range)
    for k, b in enumerate(BEARINGS):
        dx, dy = math.cos(yaw + b), math.sin(yaw + b)
        for x0, y0, x1, y1 in boxes:
            tx = (
                sorted(((x0 - x) / dx, (x1 - x) / dx))
                if abs(dx) > 1e-9
                else ((-math.inf, math.inf) if x0 <= x <= x1 else (math.inf, -math.inf))
            )
            ty = (
                sorted(((y0 - y) / dy, (y1 - y) / dy))
                if abs(dy) > 1e-9
                else ((-math.inf, math.inf) if y0 <= y <= y1 else (math.inf, -math.inf))
            )
            t0, t1 = max(tx[0], ty[0]), min(tx[1], ty[1])
            if t1 >= max(t0, 0.0) and t0 >= 0.0:
                out[k] = min(out[k], t0)
    return out


def room(side=6.0, inner=None):
    """Four 0.1 m walls round a ``side`` square centred on the origin, plus ``inner`` boxes."""
    h = side / 2
    walls = [
        (-h - 0.1, -h - 0.1, h + 0.1, -h),
        (-h - 0.1, h, h + 0.1, h + 0.1),
        (-h - 0.1, -h, -h, h),
        (h, -h, h + 0.1, h),
    ]
    return walls + list(inner or [])


def test_rays_mark_their_end_occupied_and_their_way_free():
    m = SearchMap()
    boxes = room(4.0)
    pose = (1.0, 0.0, 0.0)  # 1 m from the east wall, which the front rays reach
    m.update(pose, ORIGINS, BEARINGS, cast(pose, boxes), 2.0, t=0.0)
    i, j = m.cell(2.05, 0.0)
    assert m.logodds[i, j] > m.cfg.occupied_above
    i, j = m.cell(1.5, 0.0)
    assert m.logodds[i, j] < m.cfg.free_below
    assert m.visited[m.cell(*pose[:2])] == 0.0
    assert not m.seen[m.cell(-1.5, 0.0)]  # behind the robot: the rays look ahead only


def test_the_goal_is_not_where_the_robot_has_been_and_the_path_avoids_obstacles():
    m = SearchMap()
    boxes = room(6.0, [(0.8, -1.0, 1.2, 1.0)])  # a block in front of the robot
    for yaw in np.radians(np.arange(0, 360, 30)):  # look all round from the origin
        pose = (0.0, 0.0, float(yaw))
        m.update(pose, ORIGINS, BEARINGS, cast(pose, boxes), 2.0, t=0.0)
    goal, path = m.plan((0.0, 0.0, 0.0), t=1.0)
    assert math.hypot(*goal) >= m.cfg.visit_radius_m
    # every waypoint keeps off the block (inflated by the robot's clearance)
    for x, y in path:
        assert not (0.8 - 0.2 <= x <= 1.2 + 0.2 and -1.0 - 0.2 <= y <= 1.0 + 0.2)
    steps = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(path, path[1:], strict=False)]
    assert max(steps) <= 0.3  # neighbouring cells: the path is connected
    # a goal behind the block is reached round it, not through it
    _, around = m.plan((0.0, 0.0, 0.0), t=1.0, goal=(1.9, 0.0))
    assert around[-1] == m.centre(*m.cell(1.9, 0.0))
    assert max(abs(y) for _, y in around) > 1.0


def explore(boxes, seconds, explore_on=True, seed=0):
    """A unicycle driving the map's plans (pure pursuit) with rays from ``cast``; returns the
    visited cells' count and the poses."""
    m = SearchMap(SearchMapConfig())
    rng = np.random.default_rng(seed)
    pose = np.array([-2.0, -2.0, 0.3])
    goal, path, replan = None, [], 0.0
    poses = []
    dt = 0.1
    for k in range(int(seconds / dt)):
        t = k * dt
        m.update(tuple(pose), ORIGINS, BEARINGS, cast(tuple(pose), boxes), 2.0, t)
        if explore_on:
            if goal is None or t >= replan or math.hypot(*(np.array(goal) - pose[:2])) < 0.4:
                plan = m.plan(tuple(pose), t)
                goal, path = plan if plan else (None, [])
                replan = t + 1.0
            target = next(
                (w for w in path if math.hypot(w[0] - pose[0], w[1] - pose[1]) >= 0.6),
                path[-1] if path else (pose[0] + 1, pose[1]),
            )
            err = math.atan2(target[1] - pose[1], target[0] - pose[0]) - pose[2]
            err = (err + math.pi) % (2 * math.pi) - math.pi
            v, w = 0.5 * max(0.0, math.cos(err)) ** 2, float(np.clip(2.0 * err, -1.5, 1.5))
        else:  # a random walk bouncing off what the rays see
            d = cast(tuple(pose), boxes)
            v, w = (0.5, rng.uniform(-0.5, 0.5)) if d[7:12].min() > 0.5 else (0.0, 1.5)
        pose[2] += w * dt
        pose[0] += v * math.cos(pose[2]) * dt
        pose[1] += v * math.sin(pose[2]) * dt
        poses.append(pose.copy())
    return int(np.isfinite(m.visited).sum()), np.array(poses)


@pytest.mark.slow
def test_exploring_reaches_the_front_of_a_far_table_and_keeps_off_obstacles():
    """A table in the far corner of a cluttered room, its front facing the room's middle: the
    search reaches the wedge in front of it (within 2.5 m of the face, in front of it), whence
    the plate would be seen, and never drives into anything."""
    table = (2.6, 1.4, 3.2, 2.2)  # front face at x = 2.6, facing -x
    boxes = room(
        8.0,
        [
            table,
            (0.0, -0.5, 0.6, 0.3),
            (-2.0, 1.0, -1.5, 1.6),
            (1.2, -2.5, 1.7, -1.8),
            (-0.5, 2.3, 0.2, 2.8),
        ],
    )
    _, poses = explore(boxes, 90.0)
    ahead = 2.6 - poses[:, 0]
    in_front = (ahead > 0.3) & (ahead < 2.5) & (np.abs(poses[:, 1] - 1.8) < ahead)
    assert in_front.any()
    for x0, y0, x1, y1 in boxes:
        inside = (poses[:, 0] > x0) & (poses[:, 0] < x1) & (poses[:, 1] > y0) & (poses[:, 1] < y1)
        assert not inside.any()
