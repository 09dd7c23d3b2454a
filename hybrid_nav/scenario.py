"""The scenario schema (pydantic, strict) and a loader whose errors name file, key path and line.

A scenario file is YAML::

    name: lecture
    seed: 0
    world:
      arena: {size: [6.0, 6.0]}
      robot: {start: random}            # or [x, y, yaw_deg]
      table: {position: [2.0, 0.0], yaw_deg: 0}
      landmark: {colour: red}
      obstacles: [{position: [0.5, 1.0], size: [0.4, 0.4, 0.5]}]
      distractors: [{position: [-1.5, -2.0], colour: blue}]
    tree: lecture
    controllers: {approach: scripted, dock: scripted, grasp: ik}
    episodes: 10
    limits: {max_sim_seconds: 180}

Every user mistake raises :class:`ScenarioError`, whose message is one line:
``FILE: KEY.PATH (line N): what was expected``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)

from hybrid_nav.perception.colours import NAMED_COLOURS

Colour = str | list[float]


class ScenarioError(Exception):
    """A user's mistake in a scenario file: the message is one line naming file, key and line."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=False, frozen=False)


def _check_colour(value: Colour) -> Colour:
    if isinstance(value, str):
        if value not in NAMED_COLOURS:
            raise ValueError(
                f"unknown colour '{value}'; expected one of {', '.join(NAMED_COLOURS)} "
                "or [r, g, b] in 0..1"
            )
        return value
    if len(value) != 3 or not all(0.0 <= float(c) <= 1.0 for c in value):
        raise ValueError("expected a colour name or [r, g, b] with each value in 0..1")
    return [float(c) for c in value]


class ArenaSpec(_Strict):
    size: tuple[float, float] = (6.0, 6.0)
    wall_height: float = Field(0.5, gt=0)

    @field_validator("size")
    @classmethod
    def _positive(cls, v: tuple[float, float]) -> tuple[float, float]:
        if min(v) < 2.0 or max(v) > 50.0:
            raise ValueError("expected [width, depth] in metres, each between 2 and 50")
        return v


class RobotSpec(_Strict):
    start: Literal["random"] | tuple[float, float, float] = "random"


class TableSpec(_Strict):
    position: tuple[float, float] = (2.0, 0.0)
    yaw_deg: float = 0.0
    size: tuple[float, float, float] = (0.6, 0.8, 0.45)
    """Depth (along the table's own x, towards the robot when docked), width, height in metres."""


class LandmarkSpec(_Strict):
    colour: Colour = "red"
    size: tuple[float, float, float] = (0.25, 0.4, 0.4)
    """Hood depth, plate width and plate height (m) of the landmark on the back of the table:
    a coloured plate facing the table's front, set back in a grey hood of this depth."""

    @field_validator("colour")
    @classmethod
    def _colour(cls, v: Colour) -> Colour:
        return _check_colour(v)


class CanSpec(_Strict):
    offset: tuple[float, float] | Literal["random"] = (0.15, 0.0)
    """Can position on the table top: distance behind the front edge and lateral offset (m)."""


class ObstacleSpec(_Strict):
    position: tuple[float, float]
    size: tuple[float, float, float] = (0.4, 0.4, 0.5)
    yaw_deg: float = 0.0


class DistractorSpec(_Strict):
    position: tuple[float, float]
    colour: Colour
    size: tuple[float, float, float] = (0.3, 0.3, 0.6)

    @field_validator("colour")
    @classmethod
    def _colour(cls, v: Colour) -> Colour:
        return _check_colour(v)


class FalsePositiveSpec(_Strict):
    """A decoy docking station: a grey block in front of which a dock looks done but is not."""

    position: tuple[float, float]
    yaw_deg: float = 0.0


class WorldSpec(_Strict):
    arena: ArenaSpec = Field(default_factory=ArenaSpec)
    robot: RobotSpec = Field(default_factory=RobotSpec)
    table: TableSpec = Field(default_factory=TableSpec)
    landmark: LandmarkSpec = Field(default_factory=LandmarkSpec)
    can: CanSpec = Field(default_factory=CanSpec)
    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    distractors: list[DistractorSpec] = Field(default_factory=list)

    @model_validator(mode="after")
    def _geometry(self) -> WorldSpec:
        half_w, half_d = self.arena.size[0] / 2, self.arena.size[1] / 2
        t = self.table
        tr = _footprint_radius(t.size[0], t.size[1])
        if abs(t.position[0]) + tr > half_w or abs(t.position[1]) + tr > half_d:
            raise _GeomError(("table", "position"), "expected the table to lie inside the arena")
        if isinstance(self.robot.start, tuple):
            x, y, _ = self.robot.start
            if abs(x) > half_w - 0.35 or abs(y) > half_d - 0.35:
                raise _GeomError(("robot", "start"), "expected a start inside the arena")
        for i, ob in enumerate(self.obstacles):
            r = _footprint_radius(ob.size[0], ob.size[1])
            if abs(ob.position[0]) + r > half_w or abs(ob.position[1]) + r > half_d:
                raise _GeomError(("obstacles", i, "position"),
                                 "expected the obstacle to lie inside the arena")
            if math.dist(ob.position, t.position) < r + tr:
                raise _GeomError(("obstacles", i, "position"),
                                 "expected the obstacle not to overlap the table")
        for i, d in enumerate(self.distractors):
            r = _footprint_radius(d.size[0], d.size[1])
            if abs(d.position[0]) + r > half_w or abs(d.position[1]) + r > half_d:
                raise _GeomError(("distractors", i, "position"),
                                 "expected the distractor to lie inside the arena")
            if math.dist(d.position, t.position) < r + tr:
                raise _GeomError(("distractors", i, "position"),
                                 "expected the distractor not to overlap the table")
        return self


class LimitsSpec(_Strict):
    max_sim_seconds: float = Field(180.0, gt=0)


class ControllersSpec(_Strict):
    approach: str = "scripted"
    dock: str = "scripted"
    grasp: str = "ik"


class Scenario(_Strict):
    name: str = "scenario"
    seed: int = 0
    world: WorldSpec = Field(default_factory=WorldSpec)
    tree: str | dict[str, Any] = "lecture"
    controllers: ControllersSpec = Field(default_factory=ControllersSpec)
    episodes: int = Field(1, ge=1)
    limits: LimitsSpec = Field(default_factory=LimitsSpec)
    source: str = Field("<memory>", exclude=True)
    _raw: Any = PrivateAttr(default=None)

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


class _LineLoader(yaml.SafeLoader):
    """A YAML loader that records the line of every mapping key (1-based)."""


def _construct_mapping(loader: _LineLoader, node: yaml.MappingNode) -> dict[str, Any]:
    mapping = _LineDict()
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        mapping[key] = loader.construct_object(value_node, deep=True)
        mapping.lines[key] = key_node.start_mark.line + 1
    return mapping


class _LineDict(dict):
    def __init__(self) -> None:
        super().__init__()
        self.lines: dict[Any, int] = {}


_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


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
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "<top>"


def error_line(source: str, loc: tuple[Any, ...], msg: str, data: Any = None) -> str:
    """Format ``FILE: KEY.PATH (line N): msg``."""
    line = _line_of(data, loc) if data is not None else None
    where = f" (line {line})" if line else ""
    return f"{source}: {format_loc(loc)}{where}: {msg}"


def _pydantic_message(err: dict[str, Any]) -> str:
    kind = err.get("type", "")
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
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


def parse_scenario(data: Any, source: str = "<memory>") -> Scenario:
    """Validate already-loaded YAML data, raising :class:`ScenarioError` on the first problem."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: <top>: expected a mapping of scenario keys")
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
    return scenario


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; every problem is a one-line :class:`ScenarioError`."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read file ({exc.strerror})") from None
    try:
        data = yaml.load(text, Loader=_LineLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "malformed YAML"
        raise ScenarioError(f"{source}: <yaml>{where}: malformed YAML: {problem}") from None
    if data is None:
        data = {}
    return parse_scenario(data, source)
