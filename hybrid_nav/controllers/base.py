"""The controller protocol and the registry.

A controller maps an observation to an action. It is reset at the start of every episode with
a :class:`ControlContext`: a seeded random generator and the robot's sensor facade
(:class:`~hybrid_nav.sealed.RobotSensors`: rays, bumper contacts, wheel odometry, camera
frames and detections, the wrist depth camera, joint states, gripper; sealed: nothing
reachable from it leads to the simulator). Only a *privileged*
controller (registered under a name ending in ``_oracle``, or a class with
``privileged = True``) also gets the simulator's :class:`~hybrid_nav.sim.world.World`: ground
truth is for oracles and baselines. Learned controllers may also be trained and saved; the
behaviour that holds a controller knows nothing of how it was made.

A new controller is one class and one registry entry (:func:`controller`, public as
``hybrid_nav.controller``)::

    @hybrid_nav.controller("approach", "my_servo")
    class MyServo(hybrid_nav.Controller):
        def act(self, obs):
            return np.array([0.3, -0.5 * obs[1]])
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pydantic import ValidationError

from hybrid_nav.controllers.params import ControllerParams, config_params  # noqa: F401
from hybrid_nav.errors import CheckpointError, ChoiceError
from hybrid_nav.registry import RegistryError, Spec, current_source, registry, summary_of
from hybrid_nav.sealed import ControlContext

PHASES = ("approach", "dock", "reach", "grasp")


def is_privileged(controller: Any) -> bool:
    """Whether ``controller`` (an instance or class) may see the world: a name ending in
    ``_oracle`` or a class attribute ``privileged = True``."""
    if controller is None:
        return False
    return bool(
        getattr(controller, "privileged", False)
        or str(getattr(controller, "name", "")).endswith("_oracle")
    )


def context_for(controller: Any, rng: np.random.Generator, world: Any = None) -> ControlContext:
    """The :class:`ControlContext` for ``controller`` over ``world``: the robot's sensor facade,
    and the world itself only when the controller is privileged."""
    sensors = None
    if world is not None:
        # the simulator (PyBullet) only with a world: listing and validating import none
        from hybrid_nav.sim.sensors import sensor_facade

        sensors = sensor_facade(world.robot)
    return ControlContext(
        rng=rng, sensors=sensors, world=world if is_privileged(controller) else None
    )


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
# Controllers are :class:`~hybrid_nav.registry.Spec` records of kind ``"controller"``, keyed
# ``PHASE.NAME``, in ``registry("controller")``. The built-in ones are named by their entry
# points (``"module:Class"``, imported only when the controller is built or its parameters
# checked, as Gymnasium's ``envs/__init__.py`` registers environments; so listing and validating
# names imports neither OMPL nor torch). Every learner whose ``tasks`` include a phase with a
# :class:`~hybrid_nav.sensing.phases.PhaseSpec` is a controller of that phase under the learner's
# name (derived from the learner registry by ``hybrid_nav.neural.controller``).
# A user's controller is one class and the :func:`controller` decorator (``hybrid_nav.controller``)
# in a plugin, or an entry point of the group ``hybrid_nav.controllers`` named ``PHASE.NAME``::
#
#     @hybrid_nav.controller("approach", "my_servo")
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
BUILTIN_CONTROLLERS: tuple[Spec, ...] = (
    Spec(
        "controller",
        "scripted",
        "hybrid_nav.controllers.scripted:ScriptedApproach",
        summary="steer to the omni camera's landmark bearing, avoid with the range rays",
        phases=("approach",),
    ),
    Spec(
        "controller",
        "scripted",
        "hybrid_nav.controllers.scripted:ScriptedDock",
        summary="drive square onto the table face the sensors fit",
        phases=("dock",),
    ),
    Spec(
        "controller",
        "ik",
        "hybrid_nav.controllers.ik_grasp:IKGraspController",
        summary="perceive the can with the wrist camera, plan (IK, OMPL) and grasp",
        phases=("grasp",),
    ),
    Spec(
        "controller",
        "ik_oracle",
        "hybrid_nav.controllers.ik_grasp:IKGraspOracle",
        summary="the IK grasp on the simulator's can pose (a privileged baseline)",
        phases=("grasp",),
    ),
    *(
        Spec(
            "controller",
            "sb3",
            f"hybrid_nav.controllers.sb3:SB3{phase.capitalize()}",
            summary="a Stable-Baselines3 model (path, algo) trained on the phase's task",
            phases=(phase,),
        )
        for phase in ("approach", "dock", "reach", "grasp")
    ),
)
"""The built-in controllers (imported when used)."""


def register_builtins() -> None:
    """Register :data:`BUILTIN_CONTROLLERS` (the controller registry's builtins)."""
    reg = registry("controller")
    for spec in BUILTIN_CONTROLLERS:
        reg.register(spec)


def controller(phase: str, name: str) -> Callable[[type[Controller]], type[Controller]]:
    """Class decorator (``hybrid_nav.controller``): register ``cls`` as controller ``name`` of
    ``phase``; its scenario parameters are its ``Params`` model.

    Args:
        phase: one of :data:`PHASES`.
        name: the name a scenario's ``controllers: {PHASE: NAME}`` uses.

    Raises:
        RegistryError: an unknown phase, a class that is no :class:`Controller`, or the key
            ``PHASE.NAME`` already registered by another source.
    """
    if phase not in PHASES:
        raise RegistryError(
            f"controller '{name}': unknown phase '{phase}'; expected one of {', '.join(PHASES)}"
        )

    def deco(cls: type[Controller]) -> type[Controller]:
        if not (isinstance(cls, type) and issubclass(cls, Controller)):
            raise RegistryError(
                f"controller '{phase}.{name}': {cls!r} is not a subclass of hybrid_nav.Controller"
            )
        params = getattr(cls, "Params", None)
        if not (isinstance(params, type) and issubclass(params, ControllerParams)):
            raise RegistryError(
                f"controller '{phase}.{name}': {cls.__qualname__}.Params is not "
                f"a hybrid_nav.ControllerParams model"
            )
        registry("controller").register(
            Spec(
                "controller",
                name,
                cls,
                summary=summary_of(cls),
                phases=(phase,),
                source=current_source(cls),
            )
        )
        cls.phase, cls.name = phase, name
        return cls

    return deco


def available(phase: str | None = None) -> list[tuple[str, str]]:
    """(phase, name) of every controller (of ``phase``), without importing any of them."""
    return sorted(
        (s.phases[0], s.name)
        for s in registry("controller")
        if phase is None or s.phases[0] == phase
    )


def controller_spec(phase: str, name: str) -> Spec:
    """The spec of controller ``name`` of ``phase``; :class:`ChoiceError` names the choices."""
    spec = registry("controller").find(f"{phase}.{name}")
    if spec is None:
        names = ", ".join(n for p, n in available(phase)) or "none"
        raise ChoiceError((), f"unknown {phase} controller '{name}'; expected one of {names}")
    return spec


controller_entry = controller_spec
"""The name callers used before controllers were Specs (the same function)."""


def _load(spec: Spec) -> type[Controller]:
    try:
        return spec.load()
    except RegistryError as exc:  # an entry point that does not import
        raise ChoiceError((), str(exc)) from None


_KINDS = {
    float: "a number",
    int: "an integer",
    bool: "true or false",
    str: "a string",
    type(None): "null",
}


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
    spec = controller_spec(phase, name)
    if not params and not spec.loaded:
        return None
    cls = _load(spec)
    try:
        validated = cls.Params.model_validate(dict(params))
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = tuple(err["loc"])
        if err["type"] == "extra_forbidden":
            fields = ", ".join(["name", *cls.Params.model_fields]) or "name"
            raise ChoiceError(
                loc, f"unknown key for {phase} controller '{name}'; expected one of {fields}"
            ) from None
        field_ = cls.Params.model_fields.get(str(loc[0])) if loc else None
        raise ChoiceError(
            loc,
            f"expected {_expected(getattr(field_, 'annotation', None))}, "
            f"got {_describe(err.get('input'))}",
        ) from None
    cls.check_params(phase, name, validated)
    return validated


def make_controller(phase: str, name: str, **params: Any) -> Controller:
    """Build the controller registered as ``name`` for ``phase`` with scenario ``params``
    (:class:`ChoiceError`, a ValueError, names the choices or the bad parameter; a checkpoint
    that does not fit is a :class:`~hybrid_nav.errors.CheckpointError`)."""
    spec = controller_spec(phase, name)
    cls = _load(spec)
    try:
        validated = (check_choice(phase, name, params) if params else None) or cls.Params()
    except ChoiceError as exc:
        if exc.checkpoint:
            raise CheckpointError(exc.msg) from None
        raise
    ctrl = cls.from_params(validated, **spec.kwargs)
    if not ctrl.name:
        ctrl.phase, ctrl.name = phase, name
    return ctrl


def split_choice(choice: str | dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """A scenario's ``name`` or ``{name: NAME, ...}`` as (name, parameters)."""
    if isinstance(choice, str):
        return choice, {}
    params = dict(choice)
    return str(params.pop("name")), params


def controller_from_choice(
    phase: str,
    choice: str | dict[str, Any],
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
        # no context_for: reset with None, which Controller.reset's type does not admit yet
        ctrl.reset(context_for(ctrl) if context_for is not None else None)  # type: ignore[arg-type]
        return ctrl
    name, params = split_choice(choice)
    ctrl = make_controller(phase, name, **params)
    if kept is not None and ctrl.persistent:
        kept[phase] = ctrl
    return ctrl
