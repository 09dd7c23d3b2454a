"""The controller protocol and the registry.

A controller maps an observation to an action. It is reset at the start of every episode with
a :class:`ControlContext` (a seeded random generator and, for controllers that plan in the
simulator like the classical ``ik`` grasp, the world). Learned controllers may also be trained
and saved; the behaviour that holds a controller knows nothing of how it was made.

A new controller is one class and one line in :data:`CONTROLLERS` (its entry point,
``"module:Class"``, imported only when the controller is built or its parameters checked, as
Gymnasium's ``envs/__init__.py`` registers environments; so listing and validating names
imports neither OMPL nor torch). A class registered at import with ``@register(phase, name)``
works too. Every learner of ``neural/`` whose ``tasks`` include a phase with a
:class:`~hybrid_nav.tasks.spec.PhaseSpec` is a controller of that phase under the learner's name
(:mod:`hybrid_nav.neural.controller`, found through :data:`PROVIDERS`)::

    class MyServo(Controller):
        class Params(ControllerParams):
            gain: float = 0.5

        def __init__(self, gain: float = 0.5) -> None:
            self.gain = gain

        def act(self, obs):
            return np.array([0.3, -self.gain * obs[1]])

A scenario names a controller as ``name`` or ``{name: NAME, PARAM: VALUE, ...}``; the
parameters are validated against the controller's ``Params`` (unknown key, wrong type).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError

PHASES = ("approach", "dock", "reach", "grasp")


@dataclass
class ControlContext:
    """What a controller may use besides its observation."""

    rng: np.random.Generator
    world: Any = None
    """The :class:`hybrid_nav.sim.world.World`, for controllers that plan in the simulator."""
    info: dict[str, Any] = field(default_factory=dict)


class ControllerParams(BaseModel):
    """A controller's parameters in a scenario (``{name: NAME, ...}``); none by default."""

    model_config = ConfigDict(extra="forbid", strict=True)


class Controller:
    """Observation to action. Subclasses override :meth:`act` and, when they keep state,
    :meth:`reset`; learned ones :meth:`train`, :meth:`save` and :meth:`load`."""

    phase: str = ""
    name: str = ""
    Params: ClassVar[type[ControllerParams]] = ControllerParams
    persistent: ClassVar[bool] = False
    """Kept for a whole run rather than rebuilt each episode (a learner that keeps learning)."""
    learning: bool = False
    """Updating online while it runs (its checkpoint is then worth saving after a run)."""

    @classmethod
    def check_params(cls, phase: str, name: str, params: ControllerParams) -> None:
        """Further checks of validated parameters (e.g. that a checkpoint fits): raise
        :class:`ChoiceError` naming the key."""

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


# ------------------------------------------------------------------------------ the registry
CONTROLLERS: dict[tuple[str, str], str] = {
    ("approach", "scripted"): "hybrid_nav.controllers.scripted:ScriptedApproach",
    ("dock", "scripted"): "hybrid_nav.controllers.scripted:ScriptedDock",
    ("grasp", "ik"): "hybrid_nav.controllers.ik_grasp:IKGraspController",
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
        kind = getattr(field_, "annotation", None)
        want = getattr(kind, "__name__", None) or str(kind).replace("typing.", "")
        raise ChoiceError(loc, f"expected {want}, got {_describe(err.get('input'))}") from None
    cls.check_params(phase, name, validated)
    return validated


def make_controller(phase: str, name: str, **params: Any) -> Controller:
    """Build the controller registered as ``name`` for ``phase`` with scenario ``params``
    (ValueError names the choices or the bad parameter)."""
    entry = controller_entry(phase, name)
    cls = entry.load()
    try:
        validated = (check_choice(phase, name, params) if params else None) or cls.Params()
    except ChoiceError as exc:
        if exc.checkpoint:  # a bad checkpoint file is a CheckpointError, as loading one is
            from hybrid_nav.errors import CheckpointError

            raise CheckpointError(exc.msg) from None
        raise
    ctrl = cls(**entry.kwargs, **validated.model_dump(exclude_unset=True))
    if not ctrl.name:
        ctrl.phase, ctrl.name = phase, name
    return ctrl


def split_choice(choice: str | dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """A scenario's ``name`` or ``{name: NAME, ...}`` as (name, parameters)."""
    if isinstance(choice, str):
        return choice, {}
    params = dict(choice)
    return str(params.pop("name")), params
