"""The episode context: what the behaviours act on, kept on the blackboard under ``/episode``.

Behaviours never call PyBullet: they see the episode as an :class:`EpisodeView` (a
:class:`typing.Protocol`: the clock, senses, drive and head commands, the phase's controller,
the bookkeeping). :class:`EpisodeContext` is its base implementation (the bookkeeping), whose
simulated subclass (:class:`~hybrid_nav.runner.sim_episode.SimEpisode`, in the runner) wraps
the world, the sensors and the controllers. Tests
drive the same behaviours with a fake context (scripted percepts, recorded commands), so the
tree's control flow is tested without physics. A behaviour never holds the context itself:
``/episode`` is its sealed handle (:class:`hybrid_nav.sealed.Episode`, set by
:func:`~hybrid_nav.behaviours.base.reset_blackboard`), from which nothing leads to the world.

The context also keeps the episode's bookkeeping: the simulated clock, the phase segments
(``{name, start_s, end_s, status}``), counters (false positives, wander time) and the failure code.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, TypedDict

import numpy as np

from hybrid_nav.controllers.base import Controller, is_privileged
from hybrid_nav.readings import GripperReading, NavPercept
from hybrid_nav.sealed import TABLE_DEPTH_KEY, ControlContext, RobotSensors

FAILURE_CODES = (
    "LANDMARK_NOT_FOUND",
    "APPROACH_TIMEOUT",
    "DOCK_FAILED",
    "SENSOR_CHECK_FAILED",
    "NO_GRASP_PLAN",
    "GRASP_FAILED",
    "GRASP_SLIPPED",
    "SIM_TIMEOUT",
)


class SegmentRecord(TypedDict):
    """A phase segment as results.json lists it (sim seconds, rounded to 0.1 ms)."""

    name: str
    start_s: float
    end_s: float | None
    status: str


@dataclass
class PhaseSegment:
    """One phase of the episode's timeline: its behaviour's ``phase``, when it ran (sim s) and
    how it ended (``RUNNING`` while open, then ``SUCCESS``, ``FAILURE`` or ``INTERRUPTED``)."""

    name: str
    start_s: float
    end_s: float | None = None
    status: str = "RUNNING"

    def as_dict(self) -> SegmentRecord:
        """The record results.json lists."""
        return {
            "name": self.name,
            "start_s": round(self.start_s, 4),
            "end_s": None if self.end_s is None else round(self.end_s, 4),
            "status": self.status,
        }


class EpisodeView(Protocol):
    """The episode as a behaviour sees it (``/episode``: the sealed
    :class:`~hybrid_nav.sealed.Episode` handle of an :class:`EpisodeContext`).

    Commands are normalised (-1..1), times in simulated seconds, poses in the odometry frame
    (m, rad). The world and the scorer's ground truth are not part of it.
    """

    @property
    def time(self) -> float:
        """The simulated clock (s)."""

    @property
    def rng(self) -> np.random.Generator:
        """The episode's seeded generator."""

    @property
    def tick_period(self) -> float:
        """Seconds per tick."""

    @property
    def max_speed(self) -> float:
        """m/s at a normalised forward command of 1."""

    @property
    def rejections(self) -> int:
        """How often a look-alike station was remembered or re-anchored."""

    @property
    def stations_rejected(self) -> int:
        """How many distinct look-alike stations are remembered."""

    @property
    def counters(self) -> Mapping[str, float]:
        """The episode's counters (false positives, wander time, ...)."""

    @property
    def segments(self) -> Sequence[PhaseSegment]:
        """The phase segments so far."""

    @property
    def facade(self) -> RobotSensors | None:
        """The robot's sensor facade."""

    def sense(self, omni: bool | str = True, forward: bool = False) -> NavPercept:
        """Omni landmark (re-rendered when ``omni``; ``"fallback"``: only when the forward camera
        misses it), rays, bumper, and the forward-camera landmark when ``forward``."""

    def advance(self, seconds: float) -> None:
        """Run physics for ``seconds`` inside a tick."""

    def drive(self, v: float, omega: float) -> None:
        """Drive at normalised forward speed ``v`` and turn rate ``omega`` (-1..1)."""

    def stop(self) -> None:
        """Drive (0, 0)."""

    def point_head(self, pan_rate: float, tilt_rate: float) -> None:
        """Turn the pan/tilt head at normalised rates for one tick."""

    def controller(self, phase: str) -> Controller:
        """The episode's controller of ``phase``."""

    def control_context(self, controller: Controller | None = None) -> ControlContext:
        """The :class:`~hybrid_nav.sealed.ControlContext` ``controller`` is reset with."""

    def approach_obs(self, percept: NavPercept) -> np.ndarray:
        """The approach controller's observation of ``percept``."""

    def dock_obs(self, percept: NavPercept) -> np.ndarray:
        """The Dock-v0 observation of ``percept``."""

    def face(self, percept: NavPercept) -> tuple[float, float, bool]:
        """(gap m, face normal rad, found) from the range rays."""

    def bumper_on_table(self, percept: NavPercept) -> bool:
        """Whether the bumper is pressed at the base's front."""

    def odometry(self) -> tuple[float, float, float]:
        """The wheel odometry's pose (x m, y m, yaw rad)."""

    def gripper(self) -> GripperReading:
        """The gripper's own sensors (width m, finger forces N)."""

    def staging_goal(
        self, percept: NavPercept, standoff: float
    ) -> tuple[float, float, float] | None:
        """The pose ``standoff`` m in front of the face seen, or None."""

    def landmark_height(self, percept: NavPercept) -> tuple[float, float] | None:
        """(measured, expected) height (m) of the landmark plate, or None."""

    def reject_station(self, percept: NavPercept) -> None:
        """Remember the station the forward camera sees as a look-alike."""

    def grasp_obs(self) -> np.ndarray:
        """The grasp controller's observation (joints, gripper width, finger forces)."""

    def apply_grasp(self, action: np.ndarray) -> None:
        """Apply a Grasp-v0 action (no physics step)."""

    def phase_start(self, name: str) -> None:
        """Open the phase segment ``name``."""

    def phase_end(self, name: str, status: str) -> None:
        """Close the open phase segment ``name`` with ``status``."""

    def count(self, key: str, by: float = 1.0) -> float:
        """Add ``by`` to counter ``key``; returns the new value."""


@dataclass
class EpisodeContext:
    """Base context: the clock, a seeded generator, bookkeeping. Subclasses add the robot.

    Methods a behaviour may call (the sim or a fake implements them):
    ``sense(omni, forward)``, ``advance(seconds)``, ``drive(v, omega)`` (normalised -1..1),
    ``controller(phase)``, ``control_context(controller)``, ``approach_obs(percept)``,
    ``dock_obs(percept)``, ``face(percept)``, ``bumper_on_table(percept)``, ``odometry()``,
    ``gripper()``, ``grasp_obs()``, ``apply_grasp(action)``.

    ``can_lift_height()`` and ``can_held()`` are the scorer's ground truth (the episode's
    success rule); no behaviour decides from them.
    """

    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    tick_period: float = 0.1
    max_speed: float = 0.8
    """m/s at a normalised forward command of 1 (for distance-by-time manoeuvres)."""
    segments: list[PhaseSegment] = field(default_factory=list)
    counters: dict[str, float] = field(default_factory=dict)

    # --------------------------------------------------------------------- clock
    @property
    def time(self) -> float:
        raise NotImplementedError

    # --------------------------------------------------------------------- bookkeeping
    def phase_start(self, name: str) -> None:
        self.segments.append(PhaseSegment(name, self.time))

    def phase_end(self, name: str, status: str) -> None:
        for seg in reversed(self.segments):
            if seg.name == name and seg.end_s is None:
                seg.end_s = self.time
                seg.status = status
                return

    def close_segments(self, status: str) -> None:
        for seg in self.segments:
            if seg.end_s is None:
                seg.end_s = self.time
                seg.status = status

    def count(self, key: str, by: float = 1.0) -> float:
        self.counters[key] = self.counters.get(key, 0.0) + by
        return self.counters[key]

    # --------------------------------------------------------------------- the robot
    def begin_tick(self) -> None:
        """Called by the runner before each tick."""

    def advance(self, seconds: float) -> None:
        """Run physics for ``seconds`` inside a tick (for controllers faster than the tick)."""
        raise NotImplementedError

    facade: RobotSensors | None = None
    """The robot's sensor facade (None without a robot)."""

    def sense(self, omni: bool | str = True, forward: bool = False) -> NavPercept:
        """A NavPercept: omni landmark (re-rendered when ``omni``, else the last one; when
        ``"fallback"``, only if the forward camera does not see the landmark), rays, bumper, and
        the forward-camera landmark when ``forward``."""
        raise NotImplementedError

    def drive(self, v: float, omega: float) -> None:
        raise NotImplementedError

    def stop(self) -> None:
        self.drive(0.0, 0.0)

    def point_head(self, pan_rate: float, tilt_rate: float) -> None:
        """Turn the pan/tilt camera's head (normalised rates, for one tick)."""
        raise NotImplementedError

    def controller(self, phase: str) -> Controller:
        raise NotImplementedError

    def control_context(self, controller: Controller | None = None) -> ControlContext:
        """What ``controller`` may use besides its observation: the seeded generator, the
        sensor facade and the sought station's model (its design, as the plate's design
        height: the table's depth, ``info["table_depth_m"]``, which sets how far behind the
        face the plate stands); the world only for a privileged controller (``*_oracle``)."""
        live = getattr(self, "world", None)
        world = live if is_privileged(controller) else None
        info = {} if live is None else {TABLE_DEPTH_KEY: float(live.spec.table.size[0])}
        return ControlContext(rng=self.rng, sensors=self.facade, world=world, info=info)

    def approach_obs(self, percept: NavPercept) -> np.ndarray:
        raise NotImplementedError

    def dock_obs(self, percept: NavPercept) -> np.ndarray:
        raise NotImplementedError

    def face(self, percept: NavPercept) -> tuple[float, float, bool]:
        """(gap from the base's front to the table face in m, face-normal direction in rad,
        whether the face was found), from the range rays."""
        raise NotImplementedError

    def bumper_on_table(self, percept: NavPercept) -> bool:
        """Whether the bumper is pressed at the base's front (where the table is when docking),
        from the contacts' points and directions."""
        raise NotImplementedError

    def odometry(self) -> tuple[float, float, float]:
        """The base pose (x, y, yaw) from the wheel odometry (odometry frame; it drifts)."""
        raise NotImplementedError

    def gripper(self) -> GripperReading:
        """The gripper's own sensors: ``width`` (m) and ``forces`` (N, per finger motor)."""
        raise NotImplementedError

    def staging_goal(
        self, percept: NavPercept, standoff: float
    ) -> tuple[float, float, float] | None:
        """The odometry-frame pose ``standoff`` m in front of the table face seen by the rays,
        in line with the landmark and facing the face; None when no face is found."""
        raise NotImplementedError

    def landmark_height(self, percept: NavPercept) -> tuple[float, float] | None:
        """(measured, expected) height in m of the landmark plate's centre above the floor, from
        the forward camera's elevation of the plate and the plate's distance given by the range
        rays; the expected height is the station's design. None when it cannot be measured."""
        return None

    @property
    def rejections(self) -> int:
        """How often a look-alike station was remembered or re-anchored (readers compare it to
        drop what pointed at the station: a sighting, a search)."""
        return int(self.counters.get("rejected", 0))

    @property
    def stations_rejected(self) -> int:
        """How many distinct look-alike stations are remembered (a re-anchoring does not count:
        the wander budget restarts for a new look-alike, not for seeing a known one again).
        Without a station memory every rejection counts as a new station."""
        return self.rejections

    def reject_station(self, percept: NavPercept) -> None:
        """Remember the landmark the forward camera sees now as a look-alike (Phase IV): the omni
        detector ignores landmarks in its direction from then on."""

    def grasp_obs(self) -> np.ndarray:
        raise NotImplementedError

    def apply_grasp(self, action: np.ndarray) -> None:
        raise NotImplementedError

    def can_lift_height(self) -> float:
        """Ground truth, for the scorer only."""
        raise NotImplementedError

    def can_held(self) -> bool:
        """Ground truth, for the scorer only."""
        raise NotImplementedError


if TYPE_CHECKING:

    def _conforms(context: EpisodeContext) -> EpisodeView:
        return context  # mypy: every EpisodeContext is an EpisodeView
