"""The sealed decision path: what behaviours and non-privileged controllers hold.

* :class:`RobotSensors`: the robot's sensor facade (``ControlContext.sensors`` and
  ``ctx.facade``): rays, bumper contacts, wheel odometry, joint states, gripper, camera frames
  and detections, the wrist depth camera, the robot's own model.
* :class:`Episode`: the episode context a behaviour reads from ``/episode``: the clock, senses,
  drive and head commands, the phase's controller, the phase bookkeeping.
* :class:`ControlContext`: a controller's seeded generator and sensor facade (the world only for
  a privileged ``*_oracle`` controller).

A sealed object holds one port number (``__slots__``) and nothing else. Its methods are plain
functions of this module, whose globals lead nowhere near the simulator: a call looks its
port up in :mod:`hybrid_nav._ports` (imported inside the call) and forwards to the runner-side
object there (a :class:`~hybrid_nav.sim.sensors.SensorPort`, a
:class:`~hybrid_nav.runner.sim_episode.SimEpisode`). So no attribute, slot, closure, property
or module global reachable from a sealed object leads to a PyBullet client, a body id, the
World, the Robot or a true pose; what a call returns is a reading.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


def _target(port: int) -> Any:
    # in the call, not a module global: nothing reachable from a sealed object leads to a port
    from hybrid_nav import _ports

    return _ports.target(port)


def seal(cls: type, target: Any) -> Any:
    """A new sealed ``cls`` (a subclass of this module's sealed classes) whose port opens onto
    ``target`` (held weakly: the caller keeps it alive)."""
    # in the call, not a module global: nothing reachable from a sealed object leads to a port
    from hybrid_nav import _ports

    obj: Any = object.__new__(cls)
    object.__setattr__(obj, "_port", _ports.open_port(target))
    return obj


def _method(name: str, doc: str) -> Any:
    def method(self: Any, *args: Any, **kwargs: Any) -> Any:
        return getattr(_target(self._port), name)(*args, **kwargs)

    method.__name__ = method.__qualname__ = name
    method.__doc__ = doc
    return method


def _reading(name: str, doc: str) -> property:
    def get(self: Any) -> Any:
        return getattr(_target(self._port), name)

    get.__name__ = name
    return property(get, doc=doc)


class _Sealed:
    __slots__ = ("_port",)

    def __init__(self) -> None:
        raise TypeError(f"a {type(self).__name__} is made by its provider, not directly")

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"{type(self).__name__} is sealed: it has no attribute '{name}'")

    def __reduce__(self) -> Any:
        raise TypeError(f"a {type(self).__name__} cannot be pickled")

    def __repr__(self) -> str:
        return f"<{type(self).__name__} port {object.__getattribute__(self, '_port')}>"


class RobotSensors(_Sealed):
    """The robot's sensor facade (what a non-privileged controller gets as
    ``ControlContext.sensors``): readings only, computed by the runner-side
    :class:`~hybrid_nav.sim.sensors.SensorPort` when called.

    ``ranges()`` (:class:`~hybrid_nav.sim.sensors.RangeReading`, m), ``bumper()``
    (:class:`~hybrid_nav.sim.sensors.BumperContact` list, robot frame, no body ids),
    ``odometry()`` ((x, y, yaw), odometry frame), ``arm_q()`` (rad), ``gripper()`` (width m,
    finger forces N), ``omni_frame()`` / ``forward_frame()`` / ``omni_landmark()`` /
    ``forward_landmark()`` (the latest the episode rendered), ``wrist_depth()`` and
    ``forward_picture(width, height)`` (rendered now), ``arm_urdf`` (path of the robot's URDF)
    and ``geometry`` (its dimensions).
    """

    __slots__ = ()

    ranges = _method("ranges", "Range rays from the base's edge, with noise.")
    bumper = _method("bumper", "Contacts on the base, robot frame, no body ids.")
    odometry = _method("odometry", "The wheel odometry's pose (x, y, yaw), odometry frame.")
    arm_q = _method("arm_q", "The arm's joint angles (rad).")
    gripper = _method("gripper", "The gripper's width (m) and finger motor forces (N).")
    wrist_depth = _method("wrist_depth", "Render the wrist depth camera now.")
    forward_picture = _method(
        "forward_picture",
        "Render the forward camera now at ``width`` x ``height``, with the camera's pixel noise.",
    )
    omni_frame = _method("omni_frame", "The omni camera's latest frame (or None).")
    forward_frame = _method("forward_frame", "The forward camera's latest frame (or None).")
    omni_landmark = _method("omni_landmark", "The omni camera's latest landmark detection.")
    forward_landmark = _method("forward_landmark", "The forward camera's latest detection.")
    arm_urdf = _reading("arm_urdf", "Path of the robot's URDF (the arm chain's kinematics).")
    geometry = _reading("geometry", "The robot's dimensions (RobotGeometry).")


_EPISODE_METHODS = {
    "sense": "A NavPercept (omni landmark, rays, bumper, forward landmark when asked).",
    "advance": "Run physics for ``seconds`` inside a tick.",
    "drive": "Drive at normalised (v, omega) in -1..1.",
    "stop": "Drive (0, 0).",
    "point_head": "Turn the pan/tilt head at normalised rates for one tick.",
    "controller": "The controller of ``phase``.",
    "control_context": "The ControlContext ``controller`` is reset with.",
    "approach_obs": "The approach controller's observation of ``percept``.",
    "dock_obs": "The Dock-v0 observation of ``percept``.",
    "face": "(gap m, face normal rad, found) from the range rays.",
    "bumper_on_table": "Whether the bumper is pressed at the base's front.",
    "odometry": "The wheel odometry's pose (x, y, yaw), odometry frame.",
    "gripper": "The gripper's own sensors (width, forces).",
    "staging_goal": "The odometry-frame pose ``standoff`` m in front of the face seen.",
    "landmark_height": "(measured, expected) landmark plate height (m), or None.",
    "reject_station": "Remember the station the forward camera sees as a look-alike.",
    "grasp_obs": "The grasp controller's observation (joints, gripper, forces).",
    "apply_grasp": "Apply a Grasp-v0 action (no physics step).",
    "phase_start": "Open the phase segment ``name``.",
    "phase_end": "Close the phase segment ``name`` with ``status``.",
    "count": "Add ``by`` to counter ``key``; returns the new value.",
}
_EPISODE_READINGS = {
    "time": "The simulated clock (s).",
    "rng": "The episode's seeded numpy Generator.",
    "tick_period": "Seconds per tick.",
    "max_speed": "m/s at a normalised forward command of 1.",
    "rejections": "How often a look-alike station was remembered or re-anchored.",
    "stations_rejected": "How many distinct look-alike stations are remembered.",
    "counters": "The episode's counters (false positives, wander time, ...).",
    "segments": "The phase segments so far.",
    "facade": "The robot's sensor facade (RobotSensors).",
}


class Episode(_Sealed):
    """The episode context a behaviour gets (``/episode``): the
    :class:`~hybrid_nav.behaviours.context.EpisodeContext` methods a behaviour may call and its
    clock, generator and bookkeeping, forwarded through a port. The scorer's ground truth
    (``can_lift_height``, ``can_held``) and the world are not offered."""

    __slots__ = ()

    @classmethod
    def of(cls, context: Any) -> Episode:
        """The sealed handle of ``context`` (an EpisodeContext; held weakly)."""
        handle: Episode = seal(cls, context)
        return handle


for _name, _doc in _EPISODE_METHODS.items():
    setattr(Episode, _name, _method(_name, _doc))
for _name, _doc in _EPISODE_READINGS.items():
    setattr(Episode, _name, _reading(_name, _doc))
del _name, _doc


TABLE_DEPTH_KEY = "table_depth_m"
"""``ControlContext.info`` key: the sought table's depth by design (m), which sets how far
behind its face the plate stands (prior knowledge, as the plate's design height is)."""

TUNED_TABLE_DEPTH_M = 0.6
"""The table depth (``TableSpec``'s default) the approach's ranges were tuned on: the scripted
approach's stop range and ``at_table``'s range count from the plate of a table this deep."""


@dataclass
class ControlContext:
    """What a controller may use besides its observation."""

    rng: np.random.Generator
    """The episode's seeded ``numpy.random.Generator``."""
    sensors: Any = None
    """The robot's sensor facade (:class:`RobotSensors`)."""
    world: Any = None
    """The :class:`hybrid_nav.sim.world.World`: set only for privileged controllers
    (:func:`hybrid_nav.controllers.base.is_privileged`), None for every other."""
    info: dict[str, Any] = field(default_factory=dict)
    """Prior knowledge of the station sought, by design (never a sensed pose):
    ``info[TABLE_DEPTH_KEY]``, the table's depth (m)."""
