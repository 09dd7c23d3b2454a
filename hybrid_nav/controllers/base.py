"""The controller protocol and the registry.

A controller maps an observation to an action. It is reset at the start of every episode with
a :class:`ControlContext`: a seeded random generator and the robot's sensor facade
(:class:`~hybrid_nav.sim.sensors.RobotSensors`: rays, bumper contacts, wheel odometry, camera
frames and detections, joint states, gripper). Only a *privileged* controller (registered
under a name ending in ``_oracle``, or a class with ``privileged = True``) also gets the
simulator's :class:`~hybrid_nav.sim.world.World`: ground truth is for oracles and baselines.
Learned controllers may also be trained and saved; the behaviour that holds a controller
knows nothing of how it was made.

A new controller is one class and one registry entry::

    @register("approach", "my_servo")
    class MyServo(Controller):
        def act(self, obs):
            return np.array([0.3, -0.5 * obs[1]])
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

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

        robot = world.robot
        sensors = RobotSensors(robot.sensors, robot.urdf_path, robot.geometry)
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


_REGISTRY: dict[tuple[str, str], Callable[..., Controller]] = {}


def register(phase: str, name: str) -> Callable[[type[Controller]], type[Controller]]:
    """Class decorator: make ``cls`` available as controller ``name`` for ``phase``."""
    if phase not in PHASES:
        raise ValueError(f"unknown phase '{phase}'; expected one of {', '.join(PHASES)}")

    def deco(cls: type[Controller]) -> type[Controller]:
        cls.phase, cls.name = phase, name
        _REGISTRY[(phase, name)] = cls
        return cls

    return deco


def available(phase: str | None = None) -> list[tuple[str, str]]:
    _ensure_builtin()
    return sorted(k for k in _REGISTRY if phase is None or k[0] == phase)


def make_controller(phase: str, name: str, **kwargs: Any) -> Controller:
    """Build the controller registered as ``name`` for ``phase``; ValueError names the choices."""
    _ensure_builtin()
    try:
        factory = _REGISTRY[(phase, name)]
    except KeyError:
        names = ", ".join(n for p, n in sorted(_REGISTRY) if p == phase) or "none"
        raise ValueError(f"unknown {phase} controller '{name}'; expected one of {names}") from None
    return factory(**kwargs)


def _ensure_builtin() -> None:
    # Importing the package's controller modules registers the built-in controllers.
    import hybrid_nav.controllers.builtin  # noqa: F401
