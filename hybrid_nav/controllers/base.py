"""The controller protocol and the registry.

A controller maps an observation to an action. It is reset at the start of every episode with
a :class:`ControlContext`: a seeded random generator and the robot's sensor facade
(:class:`~hybrid_nav.sim.sensors.RobotSensors`: rays, bumper contacts, wheel odometry, camera
frames and detections, the wrist depth camera, joint states, gripper). Only a *privileged*
controller (registered under a name ending in ``_oracle``, or a class with
``privileged = True``) also gets the simulator's :class:`~hybrid_nav.sim.world.World`: ground
truth is for oracles and baselines. Learned controllers may also be trained and saved; the
behaviour that holds a controller knows nothing of how it was made.

A new controller is one class and one registry entry::

    @register("approach", "my_servo")
    class MyServo(Controller):
        def act(self, obs):
            return np.array([0.3, -0.5 * obs[1]])
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pydantic import ValidationError

from hybrid_nav.controllers.params import ControllerParams, config_params  # noqa: F401

PHASES = ("approach", "dock", "reach", "grasp")


@dataclass
class ControlContext:
    """What a controller may use besides its observation."""

    rng: np.random.Generator
    sensors: Any = None
    """The robot's sensor facade (:class:`hybrid_nav.sim.sensors.RobotSensors`)."""
    world: Any = None
    """The :class:`hybrid_nav.sim.world.World`: set only for privileged controllers
    (:func:`is_privileged`), None for every other."""
    info: dict[str, Any] = field(default_factory=dict)


def is_privileged(controller: Any) -> bool:
    """Whether ``controller`` (an instance or class) may see the world: a name ending in
    ``_oracle`` or a class attribute ``privileged = True``."""
    if controller is None:
        return False
    return bool(getattr(controller, "privileged", False)
                or str(getattr(controller, "name", "")).endswith("_oracle"))


def context_for(controller: Any, rng: np.random.Generator, world: Any = None) -> ControlContext:
    """The :class:`ControlContext` for ``controller`` over ``world``: the robot's sensor facade,
    and the world itself only when the controller is privileged."""
    sensors = None
    if world is not None:
        from hybrid_nav.sim.sensors import RobotSensors

        sensors = RobotSensors.of(world.robot)
    return ControlContext(rng=rng, sensors=sensors,
                          world=world if is_privileged(controller) else None)


class Controller:
    """Observation to action. Subclasses override :meth:`act` and, when they keep state,
    :meth:`reset`; learned ones :meth:`train`, :meth:`save` and :meth:`load`."""

    phase: str = ""
    name: str = ""
    privileged: bool = False
    """True for a controller that reads the simulator's ground truth (it gets the world)."""

    def reset(self, context: ControlContext) -> None:
        """Start a new episode."""
        self.context = context

    def act(self, obs: Any) -> np.ndarray:
        raise NotImplementedError

    @property
    def done(self) -> bool:
        """A controller that knows it has finished (e.g. a grasp executed) says so here."""
        return False

    @property
    def searching(self) -> bool:
        """A controller that can carry on without its cue (e.g. head back to where a lost
        landmark was seen from) says so here; a wandering behaviour may then hand it the wheel."""
        return False

    @property
    def failure(self) -> str | None:
        """A semantic failure code when the controller gave up (e.g. ``NO_GRASP_PLAN``)."""
        return None

    def train(self, env: Any, steps: int, rng: np.random.Generator) -> dict[str, Any]:
        raise NotImplementedError(f"controller '{self.name}' is not trainable")

    def save(self, path: str | Path) -> None:
        raise NotImplementedError(f"controller '{self.name}' has no checkpoint")

    def load(self, path: str | Path) -> None:
        raise NotImplementedError(f"controller '{self.name}' has no checkpoint")

    # ------------------------------------------------------------------ scenario parameters
    Params: ClassVar[type[ControllerParams]] = ControllerParams
    persistent: ClassVar[bool] = False
    """Kept for a whole run rather than rebuilt each episode (a learner that keeps learning)."""
    learning: bool = False
    """Updating online while it runs (its checkpoint is then worth saving after a run)."""

    @classmethod
    def from_params(cls, params: ControllerParams, **kwargs: Any) -> Controller:
        """Build from validated scenario parameters (default: as keyword arguments)."""
        return cls(**kwargs, **params.model_dump(exclude_unset=True))

    @classmethod
    def check_params(cls, phase: str, name: str, params: ControllerParams) -> None:
        """Further checks of validated parameters (e.g. that a checkpoint fits): raise
        :class:`ChoiceError` naming the key."""


# ------------------------------------------------------------------------------ the registry
# A new controller is one class and one line in :data:`CONTROLLERS` (its entry point,
# ``"module:Class"``, imported only when the controller is built or its parameters checked, as
# Gymnasium's ``envs/__init__.py`` registers environments; so listing and validating names
# imports neither OMPL nor torch). A class registered at import with ``@register(phase, name)``
# works too. Every learner of ``neural/`` whose ``tasks`` include a phase with a
# :class:`~hybrid_nav.tasks.spec.PhaseSpec` is a controller of that phase under the learner's name
# (:mod:`hybrid_nav.neural.controller`, found through :data:`PROVIDERS`)::
#
#     class MyServo(Controller):
#         class Params(ControllerParams):
#             gain: float = 0.5
#
#         def __init__(self, gain: float = 0.5) -> None:
#             self.gain = gain
#
#         def act(self, obs):
#             return np.array([0.3, -self.gain * obs[1]])
#
# A scenario names a controller as ``name`` or ``{name: NAME, PARAM: VALUE, ...}``; the
# parameters are validated against the controller's ``Params`` (unknown key, wrong type).
CONTROLLERS: dict[tuple[str, str], str] = {
    ("approach", "scripted"): "hybrid_nav.controllers.scripted:ScriptedApproach",
    ("dock", "scripted"): "hybrid_nav.controllers.scripted:ScriptedDock",
    ("grasp", "ik"): "hybrid_nav.controllers.ik_grasp:IKGraspController",
    ("grasp", "ik_oracle"): "hybrid_nav.controllers.ik_grasp:IKGraspOracle",
    ("approach", "sb3"): "hybrid_nav.controllers.sb3:SB3Approach",
    ("dock", "sb3"): "hybrid_nav.controllers.sb3:SB3Dock",
    ("reach", "sb3"): "hybrid_nav.controllers.sb3:SB3Reach",
    ("grasp", "sb3"): "hybrid_nav.controllers.sb3:SB3Grasp",
}
"""(phase, name) -> ``"module:Class"``: the built-in controllers, imported when used."""

PROVIDERS: tuple[str, ...] = ("hybrid_nav.neural.controller:learned_controllers",)
"""Entry points of functions yielding more :class:`ControllerEntry` (the learned controllers);
each must list its names without importing heavy modules."""


@dataclass(frozen=True)
class ControllerEntry:
    """One registered controller: where its class is and the arguments it is built with."""

    phase: str
    name: str
    entry: str | type[Controller]
    """``"module:Class"`` (imported on :meth:`load`) or the class itself."""
    kwargs: dict[str, Any] = field(default_factory=dict)

    def load(self) -> type[Controller]:
        if not isinstance(self.entry, str):
            return self.entry
        module, _, cls = self.entry.partition(":")
        return getattr(importlib.import_module(module), cls)


class ChoiceError(ValueError):
    """A scenario's controller choice that does not fit: ``loc`` is the key path under the
    phase (``()`` for the name itself, ``("checkpoint",)``, ...)."""

    def __init__(self, loc: tuple[Any, ...], msg: str, checkpoint: bool = False) -> None:
        super().__init__(msg)
        self.loc, self.msg = loc, msg
        self.checkpoint = checkpoint
        """The problem is the checkpoint itself (reported as a CheckpointError)."""


_REGISTERED: dict[tuple[str, str], ControllerEntry] = {}


def register(phase: str, name: str) -> Callable[[type[Controller]], type[Controller]]:
    """Class decorator: make ``cls`` available as controller ``name`` for ``phase``."""
    if phase not in PHASES:
        raise ValueError(f"unknown phase '{phase}'; expected one of {', '.join(PHASES)}")

    def deco(cls: type[Controller]) -> type[Controller]:
        cls.phase, cls.name = phase, name
        _REGISTERED[(phase, name)] = ControllerEntry(phase, name, cls)
        return cls

    return deco


def _entries() -> dict[tuple[str, str], ControllerEntry]:
    """Every controller: providers' (learned) first, built-in and registered ones win a clash."""
    out: dict[tuple[str, str], ControllerEntry] = {}
    for provider in PROVIDERS:
        module, _, fn = provider.partition(":")
        produced: Iterable[ControllerEntry] = getattr(importlib.import_module(module), fn)()
        for e in produced:
            out[(e.phase, e.name)] = e
    for key, entry in CONTROLLERS.items():
        out[key] = ControllerEntry(key[0], key[1], entry)
    out.update(_REGISTERED)
    return out


def available(phase: str | None = None) -> list[tuple[str, str]]:
    """(phase, name) of every controller (of ``phase``), without importing any of them."""
    return sorted(k for k in _entries() if phase is None or k[0] == phase)


def controller_entry(phase: str, name: str) -> ControllerEntry:
    """The entry of ``name`` for ``phase``; :class:`ChoiceError` names the choices."""
    entries = _entries()
    try:
        return entries[(phase, name)]
    except KeyError:
        names = ", ".join(n for p, n in sorted(entries) if p == phase) or "none"
        raise ChoiceError((), f"unknown {phase} controller '{name}'; expected one of "
                              f"{names}") from None


_KINDS = {float: "a number", int: "an integer", bool: "true or false", str: "a string",
          type(None): "null"}


def _expected(annotation: Any) -> str:
    import typing

    args = typing.get_args(annotation)
    if args and type(None) in args:
        return " or ".join(_expected(a) for a in args)
    return _KINDS.get(annotation, getattr(annotation, "__name__", None) or str(annotation))


def _describe(value: Any) -> str:
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"string '{value}'"
    if value is None:
        return "null"
    return f"{type(value).__name__} {value!r}"


def check_choice(phase: str, name: str, params: dict[str, Any]) -> ControllerParams | None:
    """Validate a scenario's controller choice: the name for the phase, the parameters against
    the controller's ``Params``, then the controller's own checks. Raises :class:`ChoiceError`
    (its ``loc`` is the key path below the phase); returns the validated parameters, or None
    for a controller named by an entry-point string without parameters (not imported: a name
    check costs no OMPL or torch import)."""
    entry = controller_entry(phase, name)
    if not params and isinstance(entry.entry, str):
        return None
    cls = entry.load()
    try:
        validated = cls.Params.model_validate(dict(params))
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = tuple(err["loc"])
        if err["type"] == "extra_forbidden":
            fields = ", ".join(["name", *cls.Params.model_fields]) or "name"
            raise ChoiceError(loc, f"unknown key for {phase} controller '{name}'; expected "
                                   f"one of {fields}") from None
        field_ = cls.Params.model_fields.get(str(loc[0])) if loc else None
        raise ChoiceError(loc, f"expected {_expected(getattr(field_, 'annotation', None))}, "
                               f"got {_describe(err.get('input'))}") from None
    cls.check_params(phase, name, validated)
    return validated


def make_controller(phase: str, name: str, **params: Any) -> Controller:
    """Build the controller registered as ``name`` for ``phase`` with scenario ``params``
    (:class:`ChoiceError`, a ValueError, names the choices or the bad parameter; a checkpoint
    that does not fit is a :class:`~hybrid_nav.errors.CheckpointError`)."""
    from hybrid_nav.errors import CheckpointError

    entry = controller_entry(phase, name)
    cls = entry.load()
    try:
        validated = (check_choice(phase, name, params) if params else None) or cls.Params()
    except ChoiceError as exc:
        if exc.checkpoint:
            raise CheckpointError(exc.msg) from None
        raise
    ctrl = cls.from_params(validated, **entry.kwargs)
    if not ctrl.name:
        ctrl.phase, ctrl.name = phase, name
    return ctrl


def split_choice(choice: str | dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """A scenario's ``name`` or ``{name: NAME, ...}`` as (name, parameters)."""
    if isinstance(choice, str):
        return choice, {}
    params = dict(choice)
    return str(params.pop("name")), params


def controller_from_choice(phase: str, choice: str | dict[str, Any],
                           kept: dict[str, Controller] | None = None,
                           context_for: Callable[[Controller], ControlContext] | None = None,
                           ) -> Controller:
    """The controller of a scenario's choice for ``phase``; a ``persistent`` one is kept in
    (and reused from) ``kept``, the controllers one run shares across its episodes. A kept
    controller taken up by a new episode is reset first with ``context_for(controller)`` (the
    new episode's control context), so nothing of the last world (a landmark it was searching
    for) carries over."""
    if kept is not None and phase in kept:
        ctrl = kept[phase]
        ctrl.reset(context_for(ctrl) if context_for is not None else None)
        return ctrl
    name, params = split_choice(choice)
    ctrl = make_controller(phase, name, **params)
    if kept is not None and ctrl.persistent:
        kept[phase] = ctrl
    return ctrl
