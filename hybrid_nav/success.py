"""Success conditions: what counts as a successful episode, named by a scenario's ``success:``.

A scenario says what success is::

    success: tree                                   # the root returned SUCCESS
    success: {at_pose: {x: 1.2, y: 0.0, tolerance_m: 0.15}}
    success: [docked, {can_lifted: {height_m: 0.08}}]   # a list: all must hold

Without ``success:`` the tree's default applies: a tree with a grasp (a behaviour of phase
``grasp`` or ``verify``, as the built-in ``lecture`` and ``charging`` trees) is scored
``can_lifted``, any other tree ``tree``.

Conditions are scored on ground truth (the runner's world), never on what the tree believes:
after every tick's physics the runner calls :meth:`SuccessCondition.update` with a
:class:`Truth`, and once the episode is over :meth:`SuccessCondition.met`. A condition that does
not hold fails the episode with the code ``NAME_NOT_MET`` (e.g. ``AT_POSE_NOT_MET``), unless the
tree failed or timed out first (then its own code, or ``SIM_TIMEOUT``).

A user's condition is a class or a function registered with :func:`success_condition`::

    import hybrid_nav

    @hybrid_nav.success_condition("near_home_x")
    def near_home_x(truth, *, x: float = 0.0, tolerance_m: float = 0.2) -> bool:
        '''The robot ends within tolerance_m of the line X = x.'''
        return abs(truth.pose()[0] - x) <= tolerance_m

The function's keyword parameters (typed; a default makes one optional) are its YAML parameters
(a pydantic model with ``extra="forbid"``); a ``pydantic.Field(default, description=...)``
default documents one. The module that defines it must be imported before the scenario is
validated (``plugins:``, ``--plugin`` or an import in the user's script).

This module imports nothing heavy (no PyBullet, torch or OMPL): the world is duck-typed.
"""

from __future__ import annotations

import inspect
import math
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model

from hybrid_nav.config import Config
from hybrid_nav.registry import RegistryError, Spec, current_source, registry, summary_of

if TYPE_CHECKING:
    from hybrid_nav.readings import NavPercept
    from hybrid_nav.sim.world import World

KIND = "success"
DOCKED_REACH_M = 0.25
"""How far the base's front may be from a station's face to count as docked at it (scoring)."""
GRASP_PHASES = ("grasp", "verify")
"""A tree holding a behaviour of one of these phases defaults to ``can_lifted``."""


# ------------------------------------------------------------------------------ ground truth
def station_at(world: Any, reach_m: float = DOCKED_REACH_M) -> str | None:
    """Ground truth, for scoring only: the station (``table`` or ``decoys[i]``) whose front
    face the base's front is at (within ``reach_m``, within its width), else None.

    Args:
        world: the runner's :class:`~hybrid_nav.sim.world.World`.
        reach_m: the largest gap (m) between the base's front and the station's front face.
    """
    x, y, yaw = world.robot.pose()
    half = world.robot.geometry.base_length / 2
    fx, fy = x + half * math.cos(yaw), y + half * math.sin(yaw)
    for name, frame in [
        ("table", world.table),
        *((f"decoys[{i}]", f) for i, f in enumerate(world.decoy_frames)),
    ]:
        lx, ly = frame.to_local(fx, fy)
        gap = -frame.depth / 2 - lx
        if -0.05 <= gap <= reach_m and abs(ly) <= frame.width / 2 + 0.1:
            return name
    return None


# ------------------------------------------------------------- ground truth of the dock tasks
def table_local_pose(world: World) -> tuple[float, float, float]:
    """The robot pose in the table frame: (x, y, heading relative to the table's +x)."""
    x, y, yaw = world.robot.pose()
    lx, ly = world.table.to_local(x, y)
    rel = (yaw - world.table.yaw + math.pi) % (2 * math.pi) - math.pi
    return lx, ly, rel


def in_front_of_table(world: World) -> bool:
    lx, _, _ = table_local_pose(world)
    return lx < -world.table.depth / 2


def docking_error(world: World) -> tuple[float, float, float]:
    """Ground truth: (distance along the normal, lateral offset, heading error) to docked."""
    dx, dy, dyaw = world.table.docked_pose(world.robot.geometry.base_length / 2)
    x, y, yaw = world.robot.pose()
    lx, ly = world.table.to_local(x, y)
    gx, gy = world.table.to_local(dx, dy)
    err = (yaw - dyaw + math.pi) % (2 * math.pi) - math.pi
    return gx - lx, ly - gy, err


def in_docking_zone(world: World, percept: NavPercept | None = None) -> bool:
    """Approach success: in front of the table, within 1.4 m of its front edge's centre,
    within 70 degrees of its normal and facing the landmark (within 35 degrees)."""
    t = world.table
    lx, ly, rel = table_local_pose(world)
    front = -t.depth / 2
    dist = math.hypot(lx - front, ly)
    if lx > front - 0.2 or dist > 1.4:
        return False
    if abs(math.atan2(ly, front - lx)) > math.radians(70):
        return False
    bearing, _ = world.landmark_bearing()
    return abs(bearing) <= 35.0


def is_docked(world: World, pos_tol: float = 0.04, yaw_tol_deg: float = 5.0) -> bool:
    """Ground truth: docked pose reached (for task success, not for the robot's own check)."""
    along, lateral, err = docking_error(world)
    return (
        abs(along) <= pos_tol and abs(lateral) <= pos_tol and abs(math.degrees(err)) <= yaw_tol_deg
    )


@dataclass
class Truth:
    """What a success condition reads: the episode's ground truth (scoring only).

    Attributes:
        world: the runner's world (:class:`~hybrid_nav.sim.world.World`).
        t: simulated time (s) after this tick's physics.
        status: the tree root's status name (``RUNNING``, ``SUCCESS``, ``FAILURE``, ``INVALID``).
        home: the true pose ``(x, y, yaw_rad)`` of home: where the tree last took its home
            snapshot (``remember_home``), else where the robot started.
        finished: True at the final evaluation (:meth:`SuccessCondition.met`).
    """

    world: Any
    t: float = 0.0
    status: str = "INVALID"
    home: tuple[float, float, float] = (0.0, 0.0, 0.0)
    finished: bool = False

    def pose(self) -> tuple[float, float, float]:
        """The robot's true pose ``(x, y, yaw_rad)`` (m, rad)."""
        x, y, yaw = self.world.robot.pose()
        return float(x), float(y), float(yaw)

    def station(self, reach_m: float = DOCKED_REACH_M) -> str | None:
        """The station the robot is docked at (:func:`station_at`)."""
        return station_at(self.world, reach_m)

    def can_lift_height(self) -> float:
        """How far the can's bottom is above the table top (m)."""
        return float(self.world.can_lift_height())

    def can_held(self) -> bool:
        """Whether a finger touches the can."""
        return self.world.robot.finger_contacts(self.world.bodies.can) >= 1


# ------------------------------------------------------------------------------ conditions
class SuccessParams(Config):
    """Base of every condition's parameter model (a :class:`hybrid_nav.config.Config`): unknown
    keys are errors, every field has a description."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class SuccessCondition:
    """One success condition of an episode, scored on ground truth.

    Subclasses set ``Params`` (a :class:`SuccessParams` model) and implement :meth:`met`; a
    condition over time (a hold) also :meth:`update`. One instance scores one episode.

    Args:
        params: the validated parameters.
    """

    Params: ClassVar[type[SuccessParams]] = SuccessParams
    name: str = ""
    """The registry name (set by :func:`success_condition`)."""

    def __init__(self, params: SuccessParams | None = None) -> None:
        self.params = params if params is not None else self.Params()

    def update(self, truth: Truth) -> None:
        """Called after every tick's physics (default: nothing)."""

    def met(self, truth: Truth) -> bool:
        """Whether the condition holds, once the episode is over."""
        raise NotImplementedError

    def failure_code(self) -> str:
        """The episode's failure code when this condition does not hold: ``NAME_NOT_MET``."""
        return f"{self.name.upper()}_NOT_MET"

    def explain(self, truth: Truth) -> str:
        """Why it does not hold (``failure_detail``); default: the first docstring line."""
        return summary_of(type(self)) or f"success condition {self.name} not met"


class _FunctionCondition(SuccessCondition):
    """A condition given as a function ``fn(truth, **params) -> bool`` (scored at the end)."""

    fn: ClassVar[Callable[..., bool]]

    def met(self, truth: Truth) -> bool:
        return bool(type(self).fn(truth, **dict(self.params)))

    def explain(self, truth: Truth) -> str:
        summary = summary_of(type(self).fn)
        return f"success condition {self.name} not met" + (f" ({summary})" if summary else "")


def _params_from_signature(name: str, fn: Callable[..., Any]) -> type[SuccessParams]:
    """A function condition's parameter model from its typed parameters after the first."""
    sig = inspect.signature(fn)
    params = list(sig.parameters.values())
    if not params or params[0].kind not in (
        inspect.Parameter.POSITIONAL_ONLY,
        inspect.Parameter.POSITIONAL_OR_KEYWORD,
    ):
        raise RegistryError(
            f"success condition '{name}' ({fn.__module__}.{fn.__qualname__}): "
            "expected a function whose first parameter takes the Truth"
        )
    try:
        hints = typing.get_type_hints(fn)
    except Exception as exc:  # noqa: BLE001 - an unresolvable annotation is the user's
        raise RegistryError(
            f"success condition '{name}': cannot read its type hints "
            f"({type(exc).__name__}: {exc})".splitlines()[0]
        ) from None
    fields: dict[str, Any] = {}
    for p in params[1:]:
        if p.kind in (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD):
            raise RegistryError(
                f"success condition '{name}': parameter '{p.name}': expected "
                "named keyword parameters, not *args or **kwargs"
            )
        if p.name not in hints:
            raise RegistryError(
                f"success condition '{name}': parameter '{p.name}' has no type "
                "annotation (expected e.g. 'radius_m: float = 0.5')"
            )
        default = ... if p.default is inspect.Parameter.empty else p.default
        fields[p.name] = (hints[p.name], default)
    model = create_model(f"{name}_params", __base__=SuccessParams, **fields)
    return typing.cast(type[SuccessParams], model)


def _as_condition_class(
    name: str, obj: Any, params: type[SuccessParams] | None
) -> type[SuccessCondition]:
    if isinstance(obj, type) and issubclass(obj, SuccessCondition):
        model = params or obj.Params
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            raise RegistryError(f"success condition '{name}': Params is not a pydantic model")
        if params is not None:
            obj.Params = params
        obj.name = name
        return obj
    if callable(obj) and not isinstance(obj, type):
        model = params or _params_from_signature(name, obj)
        cls = type(
            f"{name}_condition",
            (_FunctionCondition,),
            {
                "Params": model,
                "name": name,
                "fn": staticmethod(obj),
                "__doc__": obj.__doc__,
                "__module__": obj.__module__,
                "__qualname__": getattr(obj, "__qualname__", name),
            },
        )
        return typing.cast(type[SuccessCondition], cls)
    raise RegistryError(
        f"success condition '{name}': expected a SuccessCondition subclass or a "
        f"function, got {type(obj).__name__}"
    )


def _spec(name: str, obj: Any, cls: type[SuccessCondition], source: str) -> Spec:
    return Spec(
        KIND,
        name,
        obj,
        summary=summary_of(obj),
        params=cls.Params,
        source=source,
        metadata={"condition": cls},
    )


def success_condition(name: str, params: type[SuccessParams] | None = None) -> Callable[[Any], Any]:
    """Decorator: register a success condition under ``name`` (returns the object unchanged).

    Args:
        name: the name a scenario's ``success:`` uses.
        params: its parameter model (default: a class's ``Params``, or a function's typed
            keyword parameters).

    Returns:
        The decorator. It registers a :class:`~hybrid_nav.registry.Spec` of kind ``success``
        in ``hybrid_nav.registry.registry("success")``; a name another object holds is a
        :class:`~hybrid_nav.registry.RegistryError`.
    """
    if not isinstance(name, str) or not name.strip():
        raise RegistryError(f"success condition: expected a non-empty name, got {name!r}")

    def deco(obj: Any) -> Any:
        cls = _as_condition_class(name, obj, params)
        source = current_source(obj)  # the plugin being loaded names the clash, as other kinds
        reg = registry(KIND)
        reg.find(name)  # the package's own conditions first: a clash is caught now
        reg.register(_spec(name, obj, cls, source))
        return obj

    return deco


def condition_class(spec: Spec) -> type[SuccessCondition]:
    """The :class:`SuccessCondition` class of a registered spec (loading an entry point)."""
    cls = spec.metadata.get("condition")
    if cls is not None:
        return typing.cast(type[SuccessCondition], cls)
    return _as_condition_class(spec.name, spec.load(), None)


# ------------------------------------------------------------------------------ built-ins
class TreeSucceeded(SuccessCondition):
    """The tree's root returned SUCCESS."""

    def met(self, truth: Truth) -> bool:
        return truth.status == "SUCCESS"


class CanLiftedParams(SuccessParams):
    height_m: float = Field(
        0.05, gt=0, description="the can's bottom at least this far above the table top (m)"
    )
    hold_s: float = Field(1.0, ge=0, description="continuously for this long (sim s)")


class CanLifted(SuccessCondition):
    """The can's bottom held at least height_m above the table top, a finger on it, for
    hold_s of sim time without a break (at any time in the episode)."""

    Params = CanLiftedParams

    def __init__(self, params: SuccessParams | None = None) -> None:
        super().__init__(params)
        self._since: float | None = None
        self._achieved = False

    def update(self, truth: Truth) -> None:
        p = typing.cast(CanLiftedParams, self.params)
        if truth.can_lift_height() >= p.height_m and truth.can_held():
            self._since = truth.t if self._since is None else self._since
            if truth.t - self._since >= p.hold_s - 1e-9:
                self._achieved = True
        else:
            self._since = None

    def met(self, truth: Truth) -> bool:
        return self._achieved

    def explain(self, truth: Truth) -> str:
        p = typing.cast(CanLiftedParams, self.params)
        return f"the can was not held {p.height_m * 100:g} cm above the table for {p.hold_s:g} s"


class DockedParams(SuccessParams):
    reach_m: float = Field(
        DOCKED_REACH_M,
        gt=0,
        description="the largest gap between the base's front and the table's front face (m)",
    )


class Docked(SuccessCondition):
    """The robot ends docked at the real table (its front at the table's front face)."""

    Params = DockedParams

    def met(self, truth: Truth) -> bool:
        return truth.station(typing.cast(DockedParams, self.params).reach_m) == "table"

    def explain(self, truth: Truth) -> str:
        where = truth.station(typing.cast(DockedParams, self.params).reach_m)
        if where:
            return f"the robot ended docked at {where}, not at the table"
        return "the robot ended not docked at the table"


class HomeReachedParams(SuccessParams):
    radius_m: float = Field(0.5, gt=0, description="within this distance of home (m)")


class HomeReached(SuccessCondition):
    """The robot ends within radius_m of home (where the tree took its home snapshot with
    remember_home, else where it started)."""

    Params = HomeReachedParams

    def _distance(self, truth: Truth) -> float:
        x, y, _ = truth.pose()
        return math.hypot(x - truth.home[0], y - truth.home[1])

    def met(self, truth: Truth) -> bool:
        return self._distance(truth) <= typing.cast(HomeReachedParams, self.params).radius_m

    def explain(self, truth: Truth) -> str:
        r = typing.cast(HomeReachedParams, self.params).radius_m
        return (
            f"the robot ended {self._distance(truth):.2f} m from home "
            f"({truth.home[0]:.2f}, {truth.home[1]:.2f}); expected within {r:g} m"
        )


class AtPoseParams(SuccessParams):
    x: float = Field(description="goal x in the world frame (m)")
    y: float = Field(description="goal y in the world frame (m)")
    yaw_deg: float | None = Field(None, description="goal heading (degrees; null: any)")
    tolerance_m: float = Field(0.2, gt=0, description="largest distance from (x, y) (m)")
    tolerance_deg: float = Field(15.0, gt=0, description="largest heading error (degrees)")


class AtPose(SuccessCondition):
    """The robot ends within tolerance_m of (x, y) and, with yaw_deg, within tolerance_deg of
    that heading."""

    Params = AtPoseParams

    def _errors(self, truth: Truth) -> tuple[float, float | None]:
        p = typing.cast(AtPoseParams, self.params)
        x, y, yaw = truth.pose()
        dist = math.hypot(x - p.x, y - p.y)
        if p.yaw_deg is None:
            return dist, None
        err = (math.degrees(yaw) - p.yaw_deg + 180.0) % 360.0 - 180.0
        return dist, abs(err)

    def met(self, truth: Truth) -> bool:
        p = typing.cast(AtPoseParams, self.params)
        dist, yaw_err = self._errors(truth)
        return dist <= p.tolerance_m and (yaw_err is None or yaw_err <= p.tolerance_deg)

    def explain(self, truth: Truth) -> str:
        p = typing.cast(AtPoseParams, self.params)
        dist, yaw_err = self._errors(truth)
        heading = "" if yaw_err is None else f", {yaw_err:.1f} deg off {p.yaw_deg:g} deg"
        return (
            f"the robot ended {dist:.2f} m from ({p.x:g}, {p.y:g}){heading}; expected "
            f"within {p.tolerance_m:g} m"
            + ("" if yaw_err is None else f" and {p.tolerance_deg:g} deg")
        )


BUILTIN_CONDITIONS: dict[str, type[SuccessCondition]] = {
    "tree": TreeSucceeded,
    "can_lifted": CanLifted,
    "docked": Docked,
    "home_reached": HomeReached,
    "at_pose": AtPose,
}


def register_builtins() -> None:
    """Register the package's own conditions (``hybrid_nav.registry.BUILTINS["success"]``)."""
    reg = registry(KIND)
    for name, cls in BUILTIN_CONDITIONS.items():
        cls.name = name
        reg.register(_spec(name, cls, cls, "hybrid_nav"))


# ------------------------------------------------------------------------------ the rule
@dataclass(frozen=True)
class Choice:
    """One condition as a scenario names it: ``NAME`` or ``{NAME: {params}}``."""

    name: str
    params: Mapping[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "params": dict(self.params)}


class SuccessSpecError(ValueError):
    """A malformed or unknown ``success:`` entry; ``loc`` is its key path below ``success``."""

    def __init__(self, loc: tuple[Any, ...], msg: str) -> None:
        super().__init__(msg)
        self.loc = loc
        self.msg = msg


EXPECTED = "a condition name, {NAME: {params}} or a list of these"


def parse_choices(value: Any) -> list[Choice]:
    """The ``success:`` value as a list of :class:`Choice` (shape only, names unchecked).

    Raises:
        SuccessSpecError: not a name, a one-key mapping or a list of these.
    """
    items = value if isinstance(value, list | tuple) else [value]
    if isinstance(value, list | tuple) and not value:
        raise SuccessSpecError((), f"expected {EXPECTED}, got an empty list")
    out = []
    for i, item in enumerate(items):
        loc: tuple[Any, ...] = (i,) if isinstance(value, list | tuple) else ()
        if isinstance(item, Choice):
            out.append(item)
        elif isinstance(item, str) and item:
            out.append(Choice(item, {}))
        elif isinstance(item, Mapping) and len(item) == 1:
            name, params = next(iter(item.items()))
            if not isinstance(name, str):
                raise SuccessSpecError(
                    loc, f"expected {EXPECTED}, got a mapping whose key is not a name"
                )
            if params is None:
                params = {}
            if not isinstance(params, Mapping):
                raise SuccessSpecError(
                    (*loc, name), f"expected a mapping of '{name}' parameters, got {params!r}"
                )
            out.append(Choice(name, dict(params)))
        else:
            shown = f"a mapping of {len(item)} keys" if isinstance(item, Mapping) else repr(item)
            raise SuccessSpecError(loc, f"expected {EXPECTED}, got {shown}")
    return out


def validate_choice(choice: Choice) -> SuccessParams:
    """The choice's parameters validated by its condition's model.

    Raises:
        SuccessSpecError: an unknown condition (loc ``()``) or parameter (loc ``(NAME, KEY)``).
    """
    reg = registry(KIND)
    spec = reg.find(choice.name)
    if spec is None:
        raise SuccessSpecError(
            (),
            f"unknown success condition '{choice.name}'; expected one of "
            f"{', '.join(reg.keys()) or 'none'}",
        )
    model = condition_class(spec).Params
    try:
        return model.model_validate(dict(choice.params))
    except ValidationError as exc:
        err = exc.errors()[0]
        ploc = tuple(err["loc"])
        if err["type"] == "extra_forbidden":
            fields = ", ".join(model.model_fields) or "none"
            msg = f"unknown parameter of '{choice.name}'; expected {fields}"
        elif err["type"] == "missing":
            msg = f"required parameter of '{choice.name}' is missing"
        else:
            msg = str(err["msg"]).removeprefix("Value error, ")
        raise SuccessSpecError((choice.name, *ploc), msg) from None


def default_choices(root: Any) -> list[Choice]:
    """The default rule of a tree (no ``success:``): ``can_lifted`` when it holds a behaviour of
    a grasp phase (:data:`GRASP_PHASES`), else ``tree``."""
    for node in root.iterate():
        if getattr(node, "phase", None) in GRASP_PHASES:
            return [Choice("can_lifted")]
    return [Choice("tree")]


def build_conditions(choices: list[Choice]) -> list[SuccessCondition]:
    """One fresh condition per choice (for one episode), parameters validated."""
    out = []
    for choice in choices:
        cls = condition_class(registry(KIND).get(choice.name, "success condition"))
        cond = cls(validate_choice(choice))
        cond.name = choice.name
        out.append(cond)
    return out


def rule_record(conditions: list[SuccessCondition]) -> list[dict[str, Any]]:
    """The rule as ``results.json`` names it: ``[{name, params}]`` (all must hold)."""
    return [{"name": c.name, "params": c.params.model_dump()} for c in conditions]


__all__ = [
    "BUILTIN_CONDITIONS",
    "DOCKED_REACH_M",
    "Choice",
    "SuccessCondition",
    "SuccessParams",
    "SuccessSpecError",
    "Truth",
    "build_conditions",
    "default_choices",
    "parse_choices",
    "register_builtins",
    "rule_record",
    "station_at",
    "success_condition",
    "validate_choice",
]
