"""Where a scenario's objects lie: oriented footprints on the floor, a separating-axis
overlap test and the world's layout checks (inside the arena, clear of each other)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from hybrid_nav.sensing.geometry import ROBOT_BASE_SIZE

if TYPE_CHECKING:
    from hybrid_nav.scenario.schema import WorldSpec


CAN_RADIUS_M = 0.03
"""The can's radius (``sim.world.CAN_RADIUS``; a test keeps them equal), for clutter checks."""


class _GeomError(ValueError):
    def __init__(self, loc: tuple[Any, ...], msg: str) -> None:
        super().__init__(msg)
        self.loc = loc
        self.msg = msg


def _footprint_radius(depth: float, width: float) -> float:
    """Half the diagonal of a footprint: a conservative radius for overlap checks."""
    return 0.5 * math.hypot(depth, width)


def check_layout(world: WorldSpec) -> None:
    """The table, obstacles, decoys and distractors inside the arena and clear of each other,
    a fixed start clear of them all, the can and the clutter on the table top; a
    :class:`_GeomError` names the first that is not."""
    check_clutter(world)
    half_w, half_d = world.arena.size[0] / 2, world.arena.size[1] / 2

    def outside(pos: tuple[float, float], size: tuple[float, ...]) -> bool:
        r = _footprint_radius(size[0], size[1])
        return abs(pos[0]) + r > half_w or abs(pos[1]) + r > half_d

    t = world.table
    tr = _footprint_radius(t.size[0], t.size[1])
    table = _Rect(t.position, t.size, t.yaw_deg)
    if outside(t.position, t.size):
        raise _GeomError(("table", "position"), "expected the table to lie inside the arena")
    obstacles = [_Rect(o.position, o.size, o.yaw_deg) for o in world.obstacles]
    for i, ob in enumerate(world.obstacles):
        if outside(ob.position, ob.size):
            raise _GeomError(
                ("obstacles", i, "position"), "expected the obstacle to lie inside the arena"
            )
        if math.dist(ob.position, t.position) < _footprint_radius(*ob.size[:2]) + tr:
            raise _GeomError(
                ("obstacles", i, "position"), "expected the obstacle not to overlap the table"
            )
    decoys = [_Rect(d.position, d.size, d.yaw_deg) for d in world.decoys]
    for i, rect in enumerate(decoys):
        loc: tuple[str | int, ...] = ("decoys", i, "position")
        if outside(world.decoys[i].position, world.decoys[i].size):
            raise _GeomError(loc, "expected the decoy to lie inside the arena")
        if rect.overlaps(table):
            raise _GeomError(loc, "expected the decoy not to overlap the table")
        for j, orect in enumerate(obstacles):
            if rect.overlaps(orect):
                raise _GeomError(loc, f"expected the decoy not to overlap obstacles[{j}]")
    distractors = [_Rect(d.position, d.size, 0.0) for d in world.distractors]
    for i, d in enumerate(world.distractors):
        loc = ("distractors", i, "position")
        if outside(d.position, d.size):
            raise _GeomError(loc, "expected the distractor to lie inside the arena")
        if math.dist(d.position, t.position) < _footprint_radius(*d.size[:2]) + tr:
            raise _GeomError(loc, "expected the distractor not to overlap the table")
        for what, rects in (("obstacles", obstacles), ("decoys", decoys)):
            for j, other in enumerate(rects):
                if distractors[i].overlaps(other):
                    raise _GeomError(loc, f"expected the distractor not to overlap {what}[{j}]")
    if isinstance(world.robot.start, tuple):
        x, y, yaw = world.robot.start
        loc = ("robot", "start")
        if abs(x) > half_w - 0.35 or abs(y) > half_d - 0.35:
            raise _GeomError(loc, "expected a start inside the arena")
        robot = _Rect((x, y), ROBOT_BASE_SIZE, yaw, margin=0.02)
        if robot.overlaps(table):
            raise _GeomError(
                loc,
                "expected a start clear of the table (the robot's base "
                f"is {ROBOT_BASE_SIZE[0]} x {ROBOT_BASE_SIZE[1]} m)",
            )
        for what, rects in (
            ("obstacles", obstacles),
            ("distractors", distractors),
            ("decoys", decoys),
        ):
            for j, other in enumerate(rects):
                if robot.overlaps(other):
                    raise _GeomError(
                        loc,
                        f"expected a start clear of {what}[{j}] (the "
                        f"robot's base is {ROBOT_BASE_SIZE[0]} x "
                        f"{ROBOT_BASE_SIZE[1]} m)",
                    )


def check_clutter(world: WorldSpec) -> None:
    """A fixed can and the clutter lie on the table top, the clutter clear of the can (and
    of each other)."""
    t = world.table
    depth, width = t.size[0], t.size[1]
    if world.can.offset != "random":
        back, lat = world.can.offset
        r = CAN_RADIUS_M
        if back - r < 0 or back + r > depth or abs(lat) + r > width / 2:
            raise _GeomError(
                ("can", "offset"),
                f"expected the can on the table top (its centre {r:g} m or "
                f"more inside: {r:g}..{depth - r:g} m behind the front edge, "
                f"within +-{width / 2 - r:g} m)",
            )
    rects: list[_Rect] = []
    for i, c in enumerate(world.clutter):
        loc = ("clutter", i, "offset")
        back, lat = c.offset
        d, w = c.footprint()
        if back - d / 2 < 0 or back + d / 2 > depth or abs(lat) + w / 2 > width / 2:
            raise _GeomError(
                loc,
                f"expected the clutter on the table top (0..{depth:g} m "
                f"behind the front edge, within +-{width / 2:g} m)",
            )
        rect = _Rect((back, lat), (d, w), 0.0)
        if world.can.offset != "random":
            can = _Rect(tuple(world.can.offset), (2 * CAN_RADIUS_M,) * 2, 0.0, margin=0.01)
            if rect.overlaps(can):
                raise _GeomError(
                    loc, "expected the clutter not to overlap the can (1 cm clear of it)"
                )
        for j, other in enumerate(rects):
            if rect.overlaps(other):
                raise _GeomError(loc, f"expected the clutter not to overlap clutter[{j}]")
        rects.append(rect)


class _Rect:
    """An oriented rectangle on the floor (centre, depth x width, yaw), for overlap checks."""

    def __init__(
        self,
        centre: tuple[float, float],
        size: tuple[float, ...],
        yaw_deg: float,
        margin: float = 0.0,
    ) -> None:
        self.centre = (float(centre[0]), float(centre[1]))
        self.half = (size[0] / 2 + margin, size[1] / 2 + margin)
        a = math.radians(yaw_deg)
        self.axes = ((math.cos(a), math.sin(a)), (-math.sin(a), math.cos(a)))

    def _radius_along(self, axis: tuple[float, float]) -> float:
        return sum(
            h * abs(ax[0] * axis[0] + ax[1] * axis[1])
            for h, ax in zip(self.half, self.axes, strict=True)
        )

    def overlaps(self, other: _Rect) -> bool:
        """Separating-axis test: overlapping unless some edge normal separates the two."""
        d = (other.centre[0] - self.centre[0], other.centre[1] - self.centre[1])
        for axis in (*self.axes, *other.axes):
            gap = abs(d[0] * axis[0] + d[1] * axis[1])
            if gap >= self._radius_along(axis) + other._radius_along(axis) - 1e-9:
                return False
        return True
