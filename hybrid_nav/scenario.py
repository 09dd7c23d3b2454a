"""The scenario schema (pydantic, strict) and a loader whose errors name file, key path and line.

A scenario file is YAML::

    name: lecture
    seed: 0
    world:
      arena: {size: [6.0, 6.0]}
      robot: {start: random}            # or [x, y, yaw_deg]
      # robot: {camera: {kind: pan_tilt, platform: aibo, height_m: 0.25}}   # a pan/tilt camera
      table: {position: [2.0, 0.0], yaw_deg: 0}
      landmark: {colour: red}
      obstacles: [{position: [0.5, 1.0], size: [0.4, 0.4, 0.5]}]
      distractors: [{position: [-1.5, -2.0], colour: blue}]
    tree: lecture
    controllers: {approach: scripted, dock: scripted, grasp: ik}
    # or, a learned controller:   approach: actor_critic   (its shipped checkpoint), or
    #   approach: {name: actor_critic, checkpoint: PATH, learning: true}
    success: can_lifted               # or tree, docked, {at_pose: {x: 1, y: 0}}, a list (all)
    episodes: 10
    limits: {max_sim_seconds: 180}

Every user mistake raises :class:`ScenarioError`, whose message is one line:
``FILE: KEY.PATH (line N): what was expected``.
"""

from __future__ import annotations

import math
import os
import re
import stat
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    WithJsonSchema,
    field_serializer,
    field_validator,
    model_validator,
)

from hybrid_nav.errors import HybridNavError
from hybrid_nav.perception.colours import NAMED_COLOURS, resolve_colour
from hybrid_nav.sensing.geometry import ROBOT_BASE_SIZE


class ScenarioError(HybridNavError):
    """A user's mistake in a scenario file: the message is one line naming file, key and line."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=False, frozen=False, allow_inf_nan=False,
                              use_attribute_docstrings=True)


def _kind(value: Any) -> str:
    """How YAML spelled a value, for error messages: ``'6'`` is a string, ``true`` a boolean."""
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"string {value[:60]!r}" + (" (cut)" if len(value) > 60 else "")
    if isinstance(value, int) and abs(value) >= 2**63:
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list | tuple):
        odd = [v for v in value if not _is_number(v)]
        return f"a list of {len(value)}" + (f" holding {_kind(odd[0])}" if odd else "")
    if value is None:
        return "nothing (null)"
    return repr(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _is_finite(value: Any) -> bool:
    """A number that is neither NaN nor infinite (and fits a float)."""
    try:
        return _is_number(value) and math.isfinite(float(value))
    except OverflowError:
        return False


def _number(value: Any) -> Any:
    """A finite YAML number (int or float; not a boolean, a quoted string, NaN or infinity)."""
    if not _is_number(value):
        raise ValueError(f"expected a number, got {_kind(value)}")
    if not _is_finite(value):
        raise ValueError(f"expected a finite number, got {_kind(value)}")
    return value


def _positive(value: Any) -> Any:
    """A finite number > 0 (a size in metres)."""
    _number(value)
    if value <= 0:
        raise ValueError(f"expected a size > 0 (metres), got {value!r}")
    return value


def _integer(value: Any) -> Any:
    """A YAML integer (not a boolean, a float or a quoted string)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"expected an integer, got {_kind(value)}")
    return value


SEED_MAX = 2**63 - 1


def _seed(value: Any) -> Any:
    """A seed: an integer from 0 to 2**63 - 1."""
    _integer(value)
    if not 0 <= value <= SEED_MAX:
        raise ValueError(f"expected a seed from 0 to 2**63 - 1, got {_kind(value)}")
    return value


def _string(value: Any) -> Any:
    if not isinstance(value, str):
        raise ValueError(f"expected a name (string), got {_kind(value)}")
    return value


Num = Annotated[float, BeforeValidator(_number)]
"""A finite float field that takes ints and floats but not ``"6"``, ``true``, NaN or inf."""
Pos = Annotated[float, BeforeValidator(_positive)]
"""A size (m): a finite number > 0."""
Int = Annotated[int, BeforeValidator(_integer)]
Seed = Annotated[int, BeforeValidator(_seed)]
"""A seed: an integer from 0 to 2**63 - 1."""
Name = Annotated[str, BeforeValidator(_string)]


def _pair_or_random(what: str) -> Any:
    def check(value: Any) -> Any:
        if value == "random":
            return value
        if isinstance(value, list | tuple) and len(value) == 2 and all(map(_is_number, value)):
            if not all(map(_is_finite, value)):
                raise ValueError(f"expected 'random' or {what} of finite numbers, got "
                                 f"{_kind(value)}")
            return (float(value[0]), float(value[1]))
        raise ValueError(f"expected 'random' or {what}, got {_kind(value)}")
    return check


def _start(value: Any) -> Any:
    if value == "random":
        return value
    if isinstance(value, list | tuple) and len(value) == 3 and all(map(_is_number, value)):
        if not all(map(_is_finite, value)):
            raise ValueError(f"expected 'random' or [x, y, yaw_deg] of finite numbers, got "
                             f"{_kind(value)}")
        return tuple(float(v) for v in value)
    raise ValueError(f"expected 'random' or [x, y, yaw_deg], got {_kind(value)}")


def _colour(value: Any) -> Any:
    """A colour name (case-insensitive, as ``resolve_colour``), stored lower-case, or [r, g, b]."""
    if isinstance(value, str):
        resolve_colour(value)  # ValueError: unknown colour '...'; expected one of ...
        return value.strip().lower()
    if isinstance(value, list | tuple) and all(map(_is_finite, value)):
        resolve_colour(value)  # ValueError for a wrong length or a value outside 0..1
        return [float(c) for c in value]
    raise ValueError(f"expected a colour name ({', '.join(NAMED_COLOURS)}) or [r, g, b] in "
                     f"0..1, got {_kind(value)}")


Colour = Annotated[str | list[float], BeforeValidator(_colour)]
Start = Annotated[Any, BeforeValidator(
    _start, json_schema_input_type=Literal["random"] | tuple[float, float, float])]
CanOffset = Annotated[Any, BeforeValidator(_pair_or_random("[behind, lateral]"),
                                           json_schema_input_type=Literal["random"]
                                           | tuple[float, float])]


class PostersSpec(_Strict):
    """Coloured posters hung on the arena's inner walls, drawn from ``seed`` (visual only: the
    range rays and the bumper do not feel paper). A world feature that gives pictures
    position-dependent colour, as the lab seed 002's robot homed in; the hues keep clear of the
    landmark's (``hybrid_nav.sim.world.poster_layout``)."""

    count: Int = Field(0, ge=0, le=400)
    """How many posters (0: bare walls)."""
    seed: Seed = 0
    """Seed of their walls, places, sizes and colours."""
    width_m: tuple[Num, Num] = (0.3, 1.0)
    """Range of a poster's width (m)."""
    height_m: tuple[Num, Num] = (0.2, 0.8)
    """Range of a poster's height (m), cut to the wall's height."""

    @field_validator("width_m", "height_m")
    @classmethod
    def _range(cls, v: tuple[Num, Num]) -> tuple[Num, Num]:
        if not 0.0 < v[0] <= v[1] <= 10.0:
            raise ValueError("expected [min, max] in metres, 0 < min <= max <= 10")
        return v


class ArenaSpec(_Strict):
    size: tuple[Pos, Pos] = (6.0, 6.0)
    """Inner width and depth of the arena (m), each between 2 and 50."""
    wall_height: Num = Field(0.5, gt=0)
    """Height of the arena's walls (m)."""
    posters: PostersSpec = Field(default_factory=PostersSpec)
    """Coloured posters on the walls (none by default)."""
    rugs: PostersSpec = Field(default_factory=PostersSpec)
    """Coloured rugs on the floor, drawn as the posters are (``width_m`` and ``height_m``:
    the rug's two sides); none by default. Visual only, like the posters."""

    @field_validator("size")
    @classmethod
    def _positive(cls, v: tuple[Num, Num]) -> tuple[Num, Num]:
        if min(v) < 2.0 or max(v) > 50.0:
            raise ValueError("expected [width, depth] in metres, each between 2 and 50")
        return v


def _base(value: Any) -> Any:
    if value not in ("diff_drive", "planar"):
        raise ValueError(f"expected 'diff_drive' or 'planar', got {_kind(value)}")
    return value


Base = Annotated[str, BeforeValidator(
    _base, json_schema_input_type=Literal["diff_drive", "planar"])]


class NoiseSpec(_Strict):
    """Seeded sensor noise (``hybrid_nav.sim.sensors.SensorNoise``); 0 switches one off."""

    rays_m: Num = Field(0.005, ge=0)
    """Standard deviation of the range rays' noise (m)."""
    image: Num = Field(2.0, ge=0)
    """Standard deviation of the cameras' pixel noise (8-bit levels)."""
    odometry: Num = Field(0.01, ge=0)
    """Relative wheel-travel error (each wheel's radius off by N(0, odometry) per episode,
    and every encoder reading jittered by as much)."""


PAN_TILT_PLATFORMS: dict[str, tuple[float, float, float]] = {
    "peoplebot": (0.8, 1.5, 1.1),
    "aibo": (0.15, 0.4, 0.25),
}
"""Pan/tilt camera platforms (Muse & Wermter 2009, seed 000 "Camera alignments for two robot
types"): name -> (lowest, highest, default) camera height above the floor (m). The rest of each
platform's camera alignment (mount, field of view, pan and tilt limits, home tilt) is in
``hybrid_nav.sim.robot.PAN_TILT_PLATFORMS`` (a test keeps the heights equal)."""


def _name_or_mapping(key: str, expected: str) -> Callable[[Any], Any]:
    """A field validator: a bare string stands for ``{key: string}``; a mapping passes; anything
    else is "expected ``expected``, got ..."."""
    def coerce(value: Any) -> Any:
        if isinstance(value, str):
            return {key: value}
        if not isinstance(value, dict):
            raise ValueError(f"expected {expected}, got {_kind(value)}")
        return value
    return coerce


_camera = _name_or_mapping("kind", "a camera mapping {kind: omni | pan_tilt, ...}")


class CameraSpec(_Strict):
    """The robot's extra camera. ``omni`` (the default): the omnidirectional and forward
    cameras only. ``pan_tilt``: also a pan/tilt camera (80 x 60) mounted as on ``platform``
    (``peoplebot``: tall, ~1.1 m, at the front of the top deck; ``aibo``: short, ~0.25 m, in
    the nose), at ``height_m`` (default: the platform's), which must lie in the platform's
    range. The modular actor-critic (``mac``) sees through it; the other leaves keep the omni
    camera."""

    kind: Literal["omni", "pan_tilt"] = "omni"
    """``omni`` (omnidirectional and forward cameras only) or ``pan_tilt`` (also a pan/tilt
    camera)."""
    platform: Literal["peoplebot", "aibo"] = "peoplebot"
    """The pan/tilt camera's platform: ``peoplebot`` (tall) or ``aibo`` (short)."""
    height_m: Num | None = None
    """The pan/tilt camera's height above the floor (m; default: the platform's)."""

    @model_validator(mode="after")
    def _height(self) -> CameraSpec:
        low, high, default = PAN_TILT_PLATFORMS[self.platform]
        if self.kind == "omni":
            if self.height_m is not None:
                raise _GeomError(("height_m",), "expected no height_m for the omni camera "
                                                "(it is a pan_tilt camera's key)")
            return self
        if self.height_m is None:
            self.height_m = default
        elif not low <= self.height_m <= high:
            raise _GeomError(("height_m",), f"expected the {self.platform}'s pan/tilt camera "
                                            f"height between {low:g} and {high:g} m, got "
                                            f"{self.height_m:g}")
        return self


Camera = Annotated[CameraSpec, BeforeValidator(
    _camera, json_schema_input_type=Literal["omni", "pan_tilt"] | CameraSpec)]


class RobotSpec(_Strict):
    start: Start = "random"
    """``random`` (a free pose drawn from the episode seed) or ``[x, y, yaw_deg]`` (m, degrees)."""
    base: Base = "diff_drive"
    """``diff_drive`` (two wheels, casters, slip; the default) or ``planar`` (virtual joints,
    no slip: faster, for training)."""
    noise: NoiseSpec = Field(default_factory=NoiseSpec)
    """Seeded sensor noise of the rays, the cameras and the odometry."""
    camera: Camera = Field(default_factory=CameraSpec)
    """``{kind: omni}`` (default) or ``{kind: pan_tilt, platform: peoplebot | aibo,
    height_m: H}`` (see :class:`CameraSpec`)."""


class TableSpec(_Strict):
    position: tuple[Num, Num] = (2.0, 0.0)
    """Centre of the table on the floor, ``[x, y]`` (m, world frame)."""
    yaw_deg: Num = 0.0
    """Heading of the table's front (degrees)."""
    size: tuple[Pos, Pos, Pos] = (0.6, 0.8, 0.45)
    """Depth (along the table's own x, towards the robot when docked), width, height in metres."""


class LandmarkSpec(_Strict):
    colour: Colour = "red"
    """A colour name or ``[r, g, b]`` in 0..1."""
    size: tuple[Pos, Pos, Pos] = (0.25, 0.4, 0.4)
    """Hood depth, plate width and plate height (m) of the landmark on the back of the table:
    a coloured plate facing the table's front, set back in a grey hood of this depth."""


class CanSpec(_Strict):
    offset: CanOffset = (0.15, 0.0)
    """Can position on the table top: distance behind the front edge and lateral offset (m)."""


class ObstacleSpec(_Strict):
    position: tuple[Num, Num]
    """Centre on the floor, ``[x, y]`` (m)."""
    size: tuple[Pos, Pos, Pos] = (0.4, 0.4, 0.5)
    """Depth, width, height (m)."""
    yaw_deg: Num = 0.0
    """Heading (degrees)."""


DISTRACTOR_SHAPES = ("box", "cylinder", "sphere")


class DistractorSpec(_Strict):
    """A coloured object that is not the landmark, standing on the floor."""

    position: tuple[Num, Num]
    """Centre on the floor, ``[x, y]`` (m)."""
    colour: Colour
    """A colour name or ``[r, g, b]`` in 0..1."""
    size: tuple[Pos, Pos, Pos] = (0.3, 0.3, 0.6)
    """Box: depth, width, height (m). Cylinder: diameter = max(depth, width), height. Sphere:
    diameter = max of the three."""
    shape: Literal["box", "cylinder", "sphere"] = "box"
    """``box``, ``cylinder`` or ``sphere``."""


class DecoySpec(_Strict):
    """A false-positive docking station: a grey block, table-coloured but lower than the table,
    that a robot can dock against by mistake (Phase IV must catch it)."""

    position: tuple[Num, Num]
    """Centre on the floor, ``[x, y]`` (m)."""
    yaw_deg: Num = 0.0
    """Heading of the decoy's front (degrees)."""
    size: tuple[Pos, Pos, Pos] = (0.6, 0.8, 0.3)
    """Depth, width, height (m), as the table's."""
    landmark: bool = False
    """Carry a look-alike plate: the landmark's colour and size, in the same hood, on the
    decoy's back edge (so it stands lower than the real one by the height difference)."""

    @field_validator("landmark", mode="before")
    @classmethod
    def _boolean(cls, v: Any) -> Any:
        if not isinstance(v, bool):
            raise ValueError(f"expected true or false, got {_kind(v)}")
        return v


CLUTTER_SHAPES = ("box", "cylinder")
CAN_RADIUS_M = 0.03
"""The can's radius (``sim.world.CAN_RADIUS``; a test keeps them equal), for clutter checks."""


class ClutterSpec(_Strict):
    """An object on the table top beside or behind the can (the arm must plan around it)."""

    offset: tuple[Num, Num]
    """Behind the table's front edge and lateral (m), in the table frame like ``can.offset``."""
    size: tuple[Pos, Pos, Pos] = (0.06, 0.06, 0.15)
    """Depth, width, height (m); a cylinder's diameter is max(depth, width)."""
    shape: Literal["box", "cylinder"] = "box"
    """``box`` or ``cylinder``."""

    @field_validator("size")
    @classmethod
    def _positive(cls, v: tuple[Num, Num, Num]) -> tuple[Num, Num, Num]:
        if min(v) <= 0 or max(v) > 0.5:
            raise ValueError("expected [depth, width, height] in metres, each in (0, 0.5]")
        return v

    def footprint(self) -> tuple[float, float]:
        if self.shape == "cylinder":
            d = max(self.size[0], self.size[1])
            return d, d
        return float(self.size[0]), float(self.size[1])


class WorldSpec(_Strict):
    arena: ArenaSpec = Field(default_factory=ArenaSpec)
    """The walled arena (size, wall height, posters, rugs)."""
    robot: RobotSpec = Field(default_factory=RobotSpec)
    """The robot: start pose, base, sensor noise and extra camera."""
    table: TableSpec = Field(default_factory=TableSpec)
    """The table carrying the landmark and the can."""
    landmark: LandmarkSpec = Field(default_factory=LandmarkSpec)
    """The coloured landmark on the back of the table."""
    can: CanSpec = Field(default_factory=CanSpec)
    """The can on the table top."""
    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    """Grey box obstacles on the floor."""
    distractors: list[DistractorSpec] = Field(default_factory=list)
    """Coloured objects that are not the landmark."""
    decoys: list[DecoySpec] = Field(default_factory=list)
    """False-positive docking stations (lower grey blocks)."""
    clutter: list[ClutterSpec] = Field(default_factory=list)
    """Objects on the table top (table frame offsets, like ``can.offset``)."""

    @model_validator(mode="after")
    def _geometry(self) -> WorldSpec:
        self._check_clutter()
        half_w, half_d = self.arena.size[0] / 2, self.arena.size[1] / 2

        def outside(pos: tuple[float, float], size: tuple[float, ...]) -> bool:
            r = _footprint_radius(size[0], size[1])
            return abs(pos[0]) + r > half_w or abs(pos[1]) + r > half_d

        t = self.table
        tr = _footprint_radius(t.size[0], t.size[1])
        table = _Rect(t.position, t.size, t.yaw_deg)
        if outside(t.position, t.size):
            raise _GeomError(("table", "position"), "expected the table to lie inside the arena")
        obstacles = [_Rect(o.position, o.size, o.yaw_deg) for o in self.obstacles]
        for i, ob in enumerate(self.obstacles):
            if outside(ob.position, ob.size):
                raise _GeomError(("obstacles", i, "position"),
                                 "expected the obstacle to lie inside the arena")
            if math.dist(ob.position, t.position) < _footprint_radius(*ob.size[:2]) + tr:
                raise _GeomError(("obstacles", i, "position"),
                                 "expected the obstacle not to overlap the table")
        decoys = [_Rect(d.position, d.size, d.yaw_deg) for d in self.decoys]
        for i, rect in enumerate(decoys):
            loc: tuple[str | int, ...] = ("decoys", i, "position")
            if outside(self.decoys[i].position, self.decoys[i].size):
                raise _GeomError(loc, "expected the decoy to lie inside the arena")
            if rect.overlaps(table):
                raise _GeomError(loc, "expected the decoy not to overlap the table")
            for j, orect in enumerate(obstacles):
                if rect.overlaps(orect):
                    raise _GeomError(loc, f"expected the decoy not to overlap obstacles[{j}]")
        distractors = [_Rect(d.position, d.size, 0.0) for d in self.distractors]
        for i, d in enumerate(self.distractors):
            loc = ("distractors", i, "position")
            if outside(d.position, d.size):
                raise _GeomError(loc, "expected the distractor to lie inside the arena")
            if math.dist(d.position, t.position) < _footprint_radius(*d.size[:2]) + tr:
                raise _GeomError(loc, "expected the distractor not to overlap the table")
            for what, rects in (("obstacles", obstacles), ("decoys", decoys)):
                for j, other in enumerate(rects):
                    if distractors[i].overlaps(other):
                        raise _GeomError(loc, f"expected the distractor not to overlap "
                                              f"{what}[{j}]")
        if isinstance(self.robot.start, tuple):
            x, y, yaw = self.robot.start
            loc = ("robot", "start")
            if abs(x) > half_w - 0.35 or abs(y) > half_d - 0.35:
                raise _GeomError(loc, "expected a start inside the arena")
            robot = _Rect((x, y), ROBOT_BASE_SIZE, yaw, margin=0.02)
            if robot.overlaps(table):
                raise _GeomError(loc, "expected a start clear of the table (the robot's base "
                                      f"is {ROBOT_BASE_SIZE[0]} x {ROBOT_BASE_SIZE[1]} m)")
            for what, rects in (("obstacles", obstacles), ("distractors", distractors),
                                ("decoys", decoys)):
                for j, other in enumerate(rects):
                    if robot.overlaps(other):
                        raise _GeomError(loc, f"expected a start clear of {what}[{j}] (the "
                                              f"robot's base is {ROBOT_BASE_SIZE[0]} x "
                                              f"{ROBOT_BASE_SIZE[1]} m)")
        return self


    def _check_clutter(self) -> None:
        """A fixed can and the clutter lie on the table top, the clutter clear of the can (and
        of each other)."""
        t = self.table
        depth, width = t.size[0], t.size[1]
        if self.can.offset != "random":
            back, lat = self.can.offset
            r = CAN_RADIUS_M
            if back - r < 0 or back + r > depth or abs(lat) + r > width / 2:
                raise _GeomError(("can", "offset"),
                                 f"expected the can on the table top (its centre {r:g} m or "
                                 f"more inside: {r:g}..{depth - r:g} m behind the front edge, "
                                 f"within +-{width / 2 - r:g} m)")
        rects: list[_Rect] = []
        for i, c in enumerate(self.clutter):
            loc = ("clutter", i, "offset")
            back, lat = c.offset
            d, w = c.footprint()
            if back - d / 2 < 0 or back + d / 2 > depth or abs(lat) + w / 2 > width / 2:
                raise _GeomError(loc, f"expected the clutter on the table top (0..{depth:g} m "
                                      f"behind the front edge, within +-{width / 2:g} m)")
            rect = _Rect((back, lat), (d, w), 0.0)
            if self.can.offset != "random":
                can = _Rect(tuple(self.can.offset), (2 * CAN_RADIUS_M,) * 2, 0.0, margin=0.01)
                if rect.overlaps(can):
                    raise _GeomError(loc, "expected the clutter not to overlap the can "
                                          "(1 cm clear of it)")
            for j, other in enumerate(rects):
                if rect.overlaps(other):
                    raise _GeomError(loc, f"expected the clutter not to overlap clutter[{j}]")
            rects.append(rect)


class _Rect:
    """An oriented rectangle on the floor (centre, depth x width, yaw), for overlap checks."""

    def __init__(self, centre: tuple[float, float], size: tuple[float, ...], yaw_deg: float,
                 margin: float = 0.0) -> None:
        self.centre = (float(centre[0]), float(centre[1]))
        self.half = (size[0] / 2 + margin, size[1] / 2 + margin)
        a = math.radians(yaw_deg)
        self.axes = ((math.cos(a), math.sin(a)), (-math.sin(a), math.cos(a)))

    def _radius_along(self, axis: tuple[float, float]) -> float:
        return sum(h * abs(ax[0] * axis[0] + ax[1] * axis[1])
                   for h, ax in zip(self.half, self.axes, strict=True))

    def overlaps(self, other: _Rect) -> bool:
        """Separating-axis test: overlapping unless some edge normal separates the two."""
        d = (other.centre[0] - self.centre[0], other.centre[1] - self.centre[1])
        for axis in (*self.axes, *other.axes):
            gap = abs(d[0] * axis[0] + d[1] * axis[1])
            if gap >= self._radius_along(axis) + other._radius_along(axis) - 1e-9:
                return False
        return True


FAULT_KINDS = ("kidnap", "push", "occlude", "camera_dropout")
PHASES = ("wander", "approach", "staging", "align", "dock", "check", "grasp", "verify",
          "retreat")
"""The phase segment names the behaviours record (``LibraryBehaviour.phase``; a test keeps
them equal): a fault is triggered ``after_s`` sim seconds into a segment of its ``phase``."""


class FaultSpec(_Strict):
    """A fault the world makes during an episode (``hybrid_nav.sim.faults``), once, when a
    segment of ``phase`` has run for ``after_s`` simulated seconds:

    * ``kidnap``: the robot is teleported to a random free pose (drawn from the episode seed);
    * ``push``: a horizontal force of ``force_n`` newtons on the base for ``duration_s``, at
      ``direction_deg`` in the robot frame (0 = from behind, pushing it forward; 90 = to its
      left);
    * ``occlude``: an opaque panel stands between the robot and the landmark for
      ``duration_s``;
    * ``camera_dropout``: both cameras give black images for ``duration_s``.
    """

    kind: Literal["kidnap", "push", "occlude", "camera_dropout"]
    """``kidnap``, ``push``, ``occlude`` or ``camera_dropout``."""
    phase: Literal["wander", "approach", "staging", "align", "dock", "check", "grasp", "verify",
                   "retreat"]
    """The phase segment whose start the fault is timed from."""
    after_s: Num = Field(0.0, ge=0)
    """Simulated seconds into a segment of ``phase`` when the fault happens."""
    duration_s: Num | None = Field(None, ge=0)
    """How long a push, occlusion or dropout lasts (s; defaults 0.2, 6, 3)."""
    force_n: Num | None = Field(None, gt=0)
    """A push's horizontal force on the base (N; default 150)."""
    direction_deg: Num | None = None
    """A push's direction in the robot frame (degrees; 0 from behind, 90 to its left;
    default 90)."""

    @model_validator(mode="after")
    def _params(self) -> FaultSpec:
        extra = {"kidnap": ("duration_s", "force_n", "direction_deg"),
                 "occlude": ("force_n", "direction_deg"),
                 "camera_dropout": ("force_n", "direction_deg"),
                 "push": ()}[self.kind]
        for key in extra:
            if getattr(self, key) is not None:
                raise _GeomError((key,), f"not a parameter of a {self.kind} fault")
        defaults = {"push": {"duration_s": 0.2, "force_n": 150.0, "direction_deg": 90.0},
                    "occlude": {"duration_s": 6.0}, "camera_dropout": {"duration_s": 3.0}}
        for key, val in defaults.get(self.kind, {}).items():
            if getattr(self, key) is None:
                setattr(self, key, val)
        return self

    def params(self) -> dict[str, float]:
        """The kind's parameters (for results.json)."""
        keys = ("after_s", "duration_s", "force_n", "direction_deg")
        return {k: float(getattr(self, k)) for k in keys if getattr(self, k) is not None}


class SubstitutionSpec(_Strict):
    """A forced status or a replacement for the tree's nodes named ``node`` (a name or an
    ``fnmatch`` glob over names), applied when the tree is built
    (:mod:`hybrid_nav.behaviours.substitutions`):

    * ``{node, status: SUCCESS | FAILURE | RUNNING, after_s, duration_s, failure}``: once the
      node has run for ``after_s`` sim seconds (0: at its first tick), it returns ``status``
      without being ticked, for ``duration_s`` sim seconds (default: the rest of the episode);
      a forced FAILURE records ``failure`` (a failure code) as ``/failure`` when given;
    * ``{node, behaviour: NAME | {NAME: {params}}}``: the node is replaced by that library
      behaviour (or any node an inline tree may hold), keeping the node's name.
    """

    node: Name
    """The node's name, or an ``fnmatch`` glob over the tree's node names."""
    status: Literal["SUCCESS", "FAILURE", "RUNNING"] | None = None
    """The status forced on the matching nodes (or give ``behaviour``)."""
    behaviour: str | dict[str, Any] | None = None
    """A behaviour ``NAME`` or ``{NAME: {params}}`` that replaces the matching nodes."""
    after_s: Num | None = Field(None, ge=0)
    """Force the status once the node has run this many sim seconds (default 0)."""
    duration_s: Num | None = Field(None, gt=0)
    """Force it for this many sim seconds (default: the rest of the episode)."""
    failure: Name | None = None
    """A failure code a forced FAILURE records as ``/failure``."""

    @model_validator(mode="after")
    def _one_kind(self) -> SubstitutionSpec:
        if (self.status is None) == (self.behaviour is None):
            raise _GeomError((), "expected one of 'status' or 'behaviour'")
        if self.behaviour is not None:
            for key in ("after_s", "duration_s", "failure"):
                if getattr(self, key) is not None:
                    raise _GeomError((key,), "only a forced 'status' takes this key")
        if self.failure is not None and self.status != "FAILURE":
            raise _GeomError(("failure",), "only a forced FAILURE records a failure code")
        return self


class LimitsSpec(_Strict):
    max_sim_seconds: Num = Field(180.0, gt=0)
    """An episode ends (timed out) after this many simulated seconds."""


_controller_choice = _name_or_mapping("name",
                                     "a controller name or a mapping {name: NAME, ...}")


class ControllerChoice(_Strict):
    """A controller as a scenario names it: ``NAME`` or ``{name: NAME, PARAM: VALUE, ...}``.
    The parameters (``checkpoint``, ``learning``, ...) are checked against the controller's
    ``Params`` once the whole scenario is read (:func:`_check_controllers`)."""

    model_config = ConfigDict(extra="allow")
    name: Name
    """The controller's registered name; the other keys are its ``Params``."""

    @property
    def params(self) -> dict[str, Any]:
        return dict(self.model_extra or {})


Choice = Annotated[ControllerChoice, BeforeValidator(
    _controller_choice, json_schema_input_type=str | ControllerChoice)]


class ControllersSpec(_Strict):
    approach: Choice = Field(default_factory=lambda: ControllerChoice(name="scripted"))
    """The approach phase's controller (default ``scripted``)."""
    dock: Choice = Field(default_factory=lambda: ControllerChoice(name="scripted"))
    """The dock phase's controller (default ``scripted``)."""
    grasp: Choice = Field(default_factory=lambda: ControllerChoice(name="ik"))
    """The grasp phase's controller (default ``ik``)."""


def _success(value: Any) -> Any:
    """``success:``: a condition name, ``{NAME: {params}}`` or a list (shape only; the names
    and parameters are checked against the registry by :func:`_check_success`)."""
    from hybrid_nav.success import SuccessSpecError, parse_choices

    if value is None:
        return None
    try:
        return parse_choices(value)
    except SuccessSpecError as exc:
        raise _GeomError(exc.loc, exc.msg) from None


_SUCCESS_ITEM = {"anyOf": [{"type": "string"},
                           {"type": "object", "minProperties": 1, "maxProperties": 1,
                            "additionalProperties": {"type": ["object", "null"]}}]}
Success = Annotated[Any, BeforeValidator(_success), WithJsonSchema(
    {"anyOf": [_SUCCESS_ITEM, {"type": "array", "items": _SUCCESS_ITEM, "minItems": 1},
               {"type": "null"}]})]


class Scenario(_Strict):
    name: Name = "scenario"
    """The scenario's name (output folder ``out/NAME`` by default)."""
    seed: Seed = 0
    """Base seed: episode i runs from seed + i."""
    world: WorldSpec = Field(default_factory=WorldSpec)
    """The world: arena, robot, table, landmark, can, obstacles and other objects."""
    tree: str | dict[str, Any] = "lecture"
    """A built-in tree's name (``lecture``), ``{NAME: {params}}``, an inline tree mapping, or a
    BT.CPP XML file."""
    controllers: ControllersSpec = Field(default_factory=ControllersSpec)
    """The controller of each phase: ``NAME`` or ``{name: NAME, PARAM: VALUE, ...}``."""
    episodes: Int = Field(1, ge=1, le=1_000_000)
    """Episodes to run (``run --episodes`` overrides)."""
    limits: LimitsSpec = Field(default_factory=LimitsSpec)
    """Per-episode limits."""
    plugins: list[str] = Field(default_factory=list)
    """Modules or ``.py`` files (relative to the scenario file) imported before the tree and
    the controllers are checked (:mod:`hybrid_nav.plugins`)."""
    faults: list[FaultSpec] = Field(default_factory=list)
    """Faults the world makes during an episode (kidnap, push, occlude, camera dropout)."""
    success: Success = None
    """What counts as success (:mod:`hybrid_nav.success`): a list of conditions, all must hold;
    None: the tree's default (``can_lifted`` for a tree with a grasp, else ``tree``)."""
    substitutions: list[SubstitutionSpec] = Field(default_factory=list)
    """Forced statuses or replaced nodes for testing a tree (:mod:`hybrid_nav.behaviours.
    substitutions`): ``{node: PATTERN, status: ...}`` or ``{node: PATTERN, behaviour: ...}``."""
    source: str = Field("<memory>", exclude=True)
    """Where the scenario was read from (set by the loader, not a YAML key)."""
    _raw: Any = PrivateAttr(default=None)

    @field_serializer("success")
    def _dump_success(self, value: Any) -> Any:
        """As YAML writes it (``[{NAME: {params}}]``), so that a dump loads back."""
        if value is None:
            return None
        return [{c.name: dict(c.params)} for c in value]

    @property
    def raw(self) -> Any:
        """The YAML data as loaded (mappings remember their lines), for later error messages."""
        return self._raw


class _GeomError(ValueError):
    def __init__(self, loc: tuple[Any, ...], msg: str) -> None:
        super().__init__(msg)
        self.loc = loc
        self.msg = msg


def _footprint_radius(depth: float, width: float) -> float:
    """Half the diagonal of a footprint: a conservative radius for overlap checks."""
    return 0.5 * math.hypot(depth, width)


# ---------------------------------------------------------------------------------------- loading


MAX_FILE_BYTES = 4 * 1024 * 1024
"""The largest scenario file read (bytes)."""
MAX_DEPTH = 40
"""The deepest nesting of mappings and lists a scenario may have."""
MAX_NODES = 200_000
"""The most values a scenario may hold, YAML aliases counted as often as they are used."""
_MERGE_TAG = "tag:yaml.org,2002:merge"


class _LineLoader(yaml.SafeLoader):
    """A YAML loader that records the line of every mapping key (1-based) and, instead of
    failing mid-construction, the problems it meets (a duplicate key, a key that is not a
    string, an integer too large), so the loader can report them with their key path."""


class _TooLarge:
    """An integer that does not fit 64 bits (or Python's int-to-str limit), as YAML spelt it."""

    def __init__(self, text: str, line: int) -> None:
        self.digits = sum(c.isalnum() for c in text)
        self.line = line

    def __repr__(self) -> str:
        return f"an integer of {self.digits} digits"


class _LineDict(dict):
    def __init__(self) -> None:
        super().__init__()
        self.lines: dict[Any, int] = {}
        self.problems: list[tuple[str, int, str]] = []
        """(key as shown, line, what is wrong) for keys left out of the mapping."""


def _construct_mapping(loader: _LineLoader, node: yaml.MappingNode) -> dict[str, Any]:
    mapping = _LineDict()
    explicit = {id(k) for k, _ in node.value if k.tag != _MERGE_TAG}
    if len(explicit) != len(node.value):
        loader.flatten_mapping(node)  # YAML merge keys (<<): merged pairs first, then explicit
    first_line: dict[str, int] = {}
    for key_node, value_node in node.value:
        line = key_node.start_mark.line + 1
        if not isinstance(key_node, yaml.ScalarNode):
            what = "a list" if isinstance(key_node, yaml.SequenceNode) else "a mapping"
            mapping.problems.append((f"<{what} key>", line,
                                     f"a key that is {what}; expected a name (string)"))
            continue
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, str):
            shown = _kind(key) if not isinstance(key, _TooLarge) else repr(key)
            mapping.problems.append((f"<key {key_node.value[:30]!s}>", line,
                                     f"a key that is {shown}; expected a name (string): "
                                     f"quote it"))
            continue
        if id(key_node) in explicit:
            if key in first_line:
                mapping.problems.append((key, line, f"duplicate key (first at line "
                                                    f"{first_line[key]})"))
                continue
            first_line[key] = line
        mapping[key] = loader.construct_object(value_node, deep=True)
        mapping.lines[key] = line
    return mapping


def _construct_int(loader: _LineLoader, node: yaml.ScalarNode) -> Any:
    """An integer; one beyond 64 bits (or too long for ``int()``) becomes a :class:`_TooLarge`
    that the loader reports with its key path."""
    line = node.start_mark.line + 1
    if len(node.value) > 100:
        return _TooLarge(node.value, line)
    value = yaml.constructor.SafeConstructor.construct_yaml_int(loader, node)
    if abs(value) >= 2**63:
        return _TooLarge(node.value, line)
    return value


_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_LineLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def _check_loaded(data: Any, source: str) -> None:
    """The problems the loader recorded, with their key path and line; nesting deeper than
    :data:`MAX_DEPTH`, a YAML alias that contains itself, more than :data:`MAX_NODES` values."""
    verified: dict[int, tuple[int, int]] = {}  # id -> (depth verified at, values below)
    on_path: set[int] = set()

    def fail(loc: tuple[Any, ...], msg: str, line: int | None = None) -> None:
        line = line or _line_of(data, loc)
        where = f" (line {line})" if line else ""
        raise ScenarioError(f"{source}: {format_loc(loc)}{where}: {msg}")

    def walk(node: Any, loc: tuple[Any, ...], depth: int) -> int:
        if isinstance(node, _TooLarge):
            fail(loc, f"{node!r}; expected a number between -2**63 and 2**63", node.line)
        if not isinstance(node, dict | list):
            return 1
        key = id(node)
        if key in on_path:
            fail(loc, "a YAML alias that contains itself; expected a finite value")
        if depth > MAX_DEPTH:
            fail(loc, f"nested deeper than {MAX_DEPTH} levels")
        seen = verified.get(key)
        if seen is not None and depth <= seen[0]:  # fine that deep: fine here too
            return seen[1]
        on_path.add(key)
        count = 1
        if isinstance(node, _LineDict) and node.problems:
            shown, line, msg = node.problems[0]
            fail((*loc, shown), msg, line)
        items = node.items() if isinstance(node, dict) else enumerate(node)
        for k, v in items:
            count += walk(v, (*loc, k), depth + 1)
            if count > MAX_NODES:
                fail(loc, f"more than {MAX_NODES} values (YAML aliases counted each time "
                          f"they are used)")
        on_path.discard(key)
        verified[key] = (depth, count)
        return count

    walk(data, (), 0)


def _line_of(data: Any, loc: tuple[Any, ...]) -> int | None:
    line = None
    node = data
    for part in loc:
        if isinstance(node, _LineDict) and part in node:
            line = node.lines.get(part, line)
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and part < len(node):
            node = node[part]
            if isinstance(node, _LineDict) and node.lines:
                line = min(node.lines.values())
        else:
            break
    return line


def format_loc(loc: tuple[Any, ...]) -> str:
    """``a.b[2].c``; a key holding characters that are not printable is shown escaped (an
    error stays on one line)."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            text = str(part)
            if not text.isprintable():
                text = repr(text)[1:-1]
            out += ("." if out else "") + text[:80]
    return out or "<top>"


def error_line(source: str, loc: tuple[Any, ...], msg: str, data: Any = None) -> str:
    """Format ``FILE: KEY.PATH (line N): msg``."""
    line = _line_of(data, loc) if data is not None else None
    where = f" (line {line})" if line else ""
    return f"{source}: {format_loc(loc)}{where}: {msg}"


def _pydantic_message(err: Mapping[str, Any]) -> str:
    kind = err.get("type", "")
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
    if kind == "literal_error":
        expected = str(err.get("ctx", {}).get("expected", "")).replace("'", "")
        return f"expected one of {expected}, got {_kind(err.get('input'))}"
    msg = str(err.get("msg", "invalid value"))
    msg = msg.removeprefix("Value error, ")
    return msg


def _clean_loc(loc: tuple[Any, ...]) -> tuple[Any, ...]:
    # pydantic adds union-branch tags (e.g. 'str', 'list[float]', 'tuple[...]') to locations
    out = []
    for part in loc:
        if isinstance(part, str) and ("[" in part or part in {"str", "dict", "function-after"}):
            continue
        if isinstance(part, str) and part.startswith("literal["):
            continue
        out.append(part)
    return tuple(out)


def parse_scenario(data: Any, source: str = "<memory>", controllers: bool = True) -> Scenario:
    """Validate already-loaded YAML data, raising :class:`ScenarioError` on the first problem.
    ``controllers=False`` skips checking the controller choices against the registry (for
    callers that use only the world: training, a task's world)."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: <top>: expected a mapping of scenario keys")
    _load_plugins(data, source)
    try:
        scenario = Scenario.model_validate(dict(data))
    except ValidationError as exc:
        errors = exc.errors()
        geom = [e for e in errors if isinstance(e.get("ctx", {}).get("error"), _GeomError)]
        if geom:
            ge: _GeomError = geom[0]["ctx"]["error"]
            loc = _clean_loc(tuple(geom[0]["loc"])) + ge.loc
            raise ScenarioError(error_line(source, loc, ge.msg, data)) from None
        first = errors[0]
        loc = _clean_loc(tuple(first["loc"]))
        raise ScenarioError(error_line(source, loc, _pydantic_message(first), data)) from None
    scenario.source = source
    scenario._raw = data
    if controllers:
        _check_controllers(scenario, data, source)
    _check_success(scenario, data, source)
    return scenario


def _check_success(scenario: Scenario, data: Any, source: str) -> None:
    """Each ``success:`` condition: a registered name (the package's, an entry point's or a
    plugin's imported before) and parameters its model accepts; stores them validated."""
    from hybrid_nav.registry import RegistryError
    from hybrid_nav.success import Choice, SuccessSpecError, validate_choice

    if scenario.success is None:
        return
    listed = isinstance(data, dict) and isinstance(data.get("success"), list)
    checked = []
    for i, choice in enumerate(scenario.success):
        base: tuple[Any, ...] = ("success", i) if listed else ("success",)
        try:
            params = validate_choice(choice)
        except SuccessSpecError as exc:
            raise ScenarioError(error_line(source, base + exc.loc, exc.msg, data)) from None
        except RegistryError as exc:  # a plugin's condition that does not import
            raise ScenarioError(error_line(source, base, str(exc), data)) from None
        checked.append(Choice(choice.name, params.model_dump()))
    scenario.success = checked


def _check_controllers(scenario: Scenario, data: Any, source: str) -> None:
    """Each phase's controller: a name registered for that phase, parameters its ``Params``
    accepts, a checkpoint file that exists (relative paths are relative to the scenario's
    folder) and fits. Names are checked without importing the controllers."""
    from hybrid_nav.controllers.base import ChoiceError, check_choice
    from hybrid_nav.errors import CheckpointError

    raw = data.get("controllers") if isinstance(data, dict) else None
    for phase in ControllersSpec.model_fields:
        choice: ControllerChoice = getattr(scenario.controllers, phase)
        mapping = isinstance(raw, dict) and isinstance(raw.get(phase), dict)
        base = ("controllers", phase)
        ckpt = choice.params.get("checkpoint")
        if isinstance(ckpt, str):
            path = Path(ckpt).expanduser()
            if not path.is_absolute() and source != "<memory>":
                path = Path(source).parent / path
            if not path.is_file():
                raise ScenarioError(error_line(source, (*base, "checkpoint"),
                                               f"no such checkpoint file '{ckpt}' ({path})",
                                               data))
            extra = choice.model_extra  # a dict: extra="allow"
            assert extra is not None
            extra["checkpoint"] = str(path)
        try:
            check_choice(phase, choice.name, choice.params)
        except ChoiceError as exc:
            loc = base + (exc.loc if exc.loc else (("name",) if mapping else ()))
            line = error_line(source, loc, exc.msg, data)
            raise (CheckpointError(line) if exc.checkpoint else ScenarioError(line)) from None


def _load_plugins(data: dict[str, Any], source: str) -> None:
    """Import the scenario's ``plugins:`` (before anything they may register is checked); a
    relative file path is relative to the scenario's folder."""
    plugins = data.get("plugins")
    if plugins is None:
        return
    if not isinstance(plugins, list):
        raise ScenarioError(error_line(source, ("plugins",), "expected a list of plugin modules "
                                       "or .py files", data))
    from hybrid_nav.plugins import load_plugin

    base = Path(source).parent if source != "<memory>" else None
    for i, ref in enumerate(plugins):
        if not isinstance(ref, str) or not ref.strip():
            raise ScenarioError(error_line(source, ("plugins", i), "expected a module name or "
                                           f"a path to a .py file, got {_kind(ref)}", data))
        load_plugin(ref, base,
                    where=error_line(source, ("plugins", i), "", data).removesuffix(": "))


def packaged_scenario(name: str) -> Path | None:
    """The scenario ``NAME`` (or ``NAME.yaml``) shipped in the package (``hybrid_nav/scenarios``,
    found through importlib.resources, so an installed wheel has them), or None."""
    from importlib.resources import files

    stem = name[:-5] if name.endswith(".yaml") else name
    path = Path(str(files("hybrid_nav") / "scenarios" / f"{stem}.yaml"))
    return path if path.is_file() else None


_FILE_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
               (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a character device"),
               (stat.S_ISBLK, "a block device"))


def read_scenario_text(path: str | Path) -> str:
    """The UTF-8 text of a scenario file. A path that is not a regular file (a folder, a FIFO:
    opened without blocking, then refused), a file over :data:`MAX_FILE_BYTES` or one that is
    not UTF-8 is a one-line :class:`ScenarioError`."""
    source = str(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read file ({exc.strerror})") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = next((what for test, what in _FILE_KINDS if test(mode)), "not a file")
            raise ScenarioError(f"{source}: expected a scenario file (YAML), got {kind}")
        chunks, size = [], 0
        while chunk := os.read(fd, 1 << 20):
            chunks.append(chunk)
            size += len(chunk)
            if size > MAX_FILE_BYTES:
                raise ScenarioError(f"{source}: expected a scenario file of at most "
                                    f"{MAX_FILE_BYTES // (1024 * 1024)} MB")
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read file ({exc.strerror})") from None
    finally:
        os.close(fd)
    raw = b"".join(chunks)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise ScenarioError(f"{source}: <file> (line {line}): not UTF-8 text (byte "
                            f"0x{raw[exc.start]:02x} at offset {exc.start}); expected a UTF-8 "
                            f"YAML file") from None


def _code(character: Any) -> int:
    """A reader error's character as a code point (PyYAML gives an int or a str)."""
    return character if isinstance(character, int) else ord(str(character)[:1] or "\0")


def _flow_too_deep(text: str, limit: int) -> int | None:
    """The line where ``[`` / ``{`` brackets first nest deeper than ``limit``, or None. A cheap
    scan before PyYAML, whose scanner takes seconds (quadratic) on thousands of open brackets;
    brackets inside quoted strings count too, so ``limit`` is kept well above
    :data:`MAX_DEPTH` (the loaded data's own check is exact)."""
    if text.count("[") + text.count("{") <= limit:
        return None
    depth = 0
    for match in re.finditer(r"[\[\]{}]", text):
        depth += 1 if match.group() in "[{" else -1
        if depth > limit:
            return text.count("\n", 0, match.start()) + 1
        depth = max(depth, 0)
    return None


def load_yaml_text(text: str, source: str) -> Any:
    """Parse scenario YAML (safe: no tags that build objects); every problem, the loader's
    recorded ones included, is a one-line :class:`ScenarioError` with the line."""
    line = _flow_too_deep(text, 3 * MAX_DEPTH)
    if line is not None:
        raise ScenarioError(f"{source}: <yaml> (line {line}): brackets nested deeper than "
                            f"{3 * MAX_DEPTH} levels; expected at most {MAX_DEPTH}")
    try:
        data = yaml.load(text, Loader=_LineLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.reader.ReaderError as exc:
        line = text[:exc.position].count("\n") + 1
        raise ScenarioError(f"{source}: <yaml> (line {line}): malformed YAML: character "
                            f"#x{_code(exc.character):04x} is not allowed") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "malformed YAML"
        raise ScenarioError(f"{source}: <yaml>{where}: malformed YAML: {problem}") from None
    except RecursionError:
        raise ScenarioError(f"{source}: <yaml>: nested too deeply to read; expected at most "
                            f"{MAX_DEPTH} levels") from None
    _check_loaded(data, source)
    return data


def load_scenario(path: str | Path, controllers: bool = True) -> Scenario:
    """Read and validate a scenario file; every problem is a one-line :class:`ScenarioError`.
    A bare name that is not a file (``lecture``, ``learned.yaml``) is looked up among the
    scenarios shipped in the package."""
    path = Path(path)
    if not path.exists() and len(path.parts) == 1:
        path = packaged_scenario(path.name) or path
    source = str(path)
    data = load_yaml_text(read_scenario_text(path), source)
    if data is None:
        data = {}
    return parse_scenario(data, source, controllers)
