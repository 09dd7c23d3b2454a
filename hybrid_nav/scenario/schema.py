"""The scenario schema: strict pydantic models of every key a scenario file holds, and
:func:`parse_scenario`, which validates loaded YAML data into a :class:`Scenario`."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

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

from hybrid_nav.errors import CheckpointError, ChoiceError
from hybrid_nav.perception.colours import NAMED_COLOURS, resolve_colour
from hybrid_nav.plugins import load_plugin
from hybrid_nav.registry import RegistryError, load_entry_point
from hybrid_nav.scenario.geometry import _GeomError, check_layout
from hybrid_nav.scenario.loader import ScenarioError, _is_finite, _is_number, _kind, error_line
from hybrid_nav.success import Choice as SuccessChoice
from hybrid_nav.success import SuccessSpecError, parse_choices, validate_choice


class _Strict(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=False,
        frozen=False,
        allow_inf_nan=False,
        use_attribute_docstrings=True,
    )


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
                raise ValueError(
                    f"expected 'random' or {what} of finite numbers, got {_kind(value)}"
                )
            return (float(value[0]), float(value[1]))
        raise ValueError(f"expected 'random' or {what}, got {_kind(value)}")

    return check


def _start(value: Any) -> Any:
    if value == "random":
        return value
    if isinstance(value, list | tuple) and len(value) == 3 and all(map(_is_number, value)):
        if not all(map(_is_finite, value)):
            raise ValueError(
                f"expected 'random' or [x, y, yaw_deg] of finite numbers, got {_kind(value)}"
            )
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
    raise ValueError(
        f"expected a colour name ({', '.join(NAMED_COLOURS)}) or [r, g, b] in "
        f"0..1, got {_kind(value)}"
    )


Colour = Annotated[str | list[float], BeforeValidator(_colour)]
Start = Annotated[
    Any,
    BeforeValidator(_start, json_schema_input_type=Literal["random"] | tuple[float, float, float]),
]
CanOffset = Annotated[
    Any,
    BeforeValidator(
        _pair_or_random("[behind, lateral]"),
        json_schema_input_type=Literal["random"] | tuple[float, float],
    ),
]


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


Base = Annotated[
    str, BeforeValidator(_base, json_schema_input_type=Literal["diff_drive", "planar"])
]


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
                raise _GeomError(
                    ("height_m",),
                    "expected no height_m for the omni camera (it is a pan_tilt camera's key)",
                )
            return self
        if self.height_m is None:
            self.height_m = default
        elif not low <= self.height_m <= high:
            raise _GeomError(
                ("height_m",),
                f"expected the {self.platform}'s pan/tilt camera "
                f"height between {low:g} and {high:g} m, got "
                f"{self.height_m:g}",
            )
        return self


Camera = Annotated[
    CameraSpec,
    BeforeValidator(_camera, json_schema_input_type=Literal["omni", "pan_tilt"] | CameraSpec),
]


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
        check_layout(self)
        return self


FAULT_KINDS = ("kidnap", "push", "occlude", "camera_dropout")
PHASES = ("wander", "approach", "staging", "align", "dock", "check", "grasp", "verify", "retreat")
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
    phase: Literal[
        "wander", "approach", "staging", "align", "dock", "check", "grasp", "verify", "retreat"
    ]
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
        extra = {
            "kidnap": ("duration_s", "force_n", "direction_deg"),
            "occlude": ("force_n", "direction_deg"),
            "camera_dropout": ("force_n", "direction_deg"),
            "push": (),
        }[self.kind]
        for key in extra:
            if getattr(self, key) is not None:
                raise _GeomError((key,), f"not a parameter of a {self.kind} fault")
        defaults = {
            "push": {"duration_s": 0.2, "force_n": 150.0, "direction_deg": 90.0},
            "occlude": {"duration_s": 6.0},
            "camera_dropout": {"duration_s": 3.0},
        }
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


_controller_choice = _name_or_mapping("name", "a controller name or a mapping {name: NAME, ...}")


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


Choice = Annotated[
    ControllerChoice,
    BeforeValidator(_controller_choice, json_schema_input_type=str | ControllerChoice),
]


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
    if value is None:
        return None
    try:
        return parse_choices(value)
    except SuccessSpecError as exc:
        raise _GeomError(exc.loc, exc.msg) from None


_SUCCESS_ITEM = {
    "anyOf": [
        {"type": "string"},
        {
            "type": "object",
            "minProperties": 1,
            "maxProperties": 1,
            "additionalProperties": {"type": ["object", "null"]},
        },
    ]
}
Success = Annotated[
    Any,
    BeforeValidator(_success),
    WithJsonSchema(
        {
            "anyOf": [
                _SUCCESS_ITEM,
                {"type": "array", "items": _SUCCESS_ITEM, "minItems": 1},
                {"type": "null"},
            ]
        }
    ),
]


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
        checked.append(SuccessChoice(choice.name, params.model_dump()))
    scenario.success = checked


CONTROLLER_CHECK = "hybrid_nav.controllers.base:check_choice"
"""The entry point that validates a phase's controller choice ``(phase, name, params)``,
raising :class:`~hybrid_nav.errors.ChoiceError`."""


def _check_controllers(scenario: Scenario, data: Any, source: str) -> None:
    """Each phase's controller: a name registered for that phase, parameters its ``Params``
    accepts, a checkpoint file that exists (relative paths are relative to the scenario's
    folder) and fits. Names are checked without importing the controllers (the check itself,
    :func:`hybrid_nav.controllers.base.check_choice`, is reached through the registry's entry
    point :data:`CONTROLLER_CHECK`: the schema sits below the controllers)."""
    check_choice = load_entry_point(CONTROLLER_CHECK, "the controller check")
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
                raise ScenarioError(
                    error_line(
                        source,
                        (*base, "checkpoint"),
                        f"no such checkpoint file '{ckpt}' ({path})",
                        data,
                    )
                )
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
        raise ScenarioError(
            error_line(source, ("plugins",), "expected a list of plugin modules or .py files", data)
        )
    base = Path(source).parent if source != "<memory>" else None
    for i, ref in enumerate(plugins):
        if not isinstance(ref, str) or not ref.strip():
            raise ScenarioError(
                error_line(
                    source,
                    ("plugins", i),
                    f"expected a module name or a path to a .py file, got {_kind(ref)}",
                    data,
                )
            )
        load_plugin(
            ref, base, where=error_line(source, ("plugins", i), "", data).removesuffix(": ")
        )
