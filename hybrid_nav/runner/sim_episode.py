"""The simulator binding of an episode: :class:`SimEpisode`, the
:class:`~hybrid_nav.behaviours.context.EpisodeContext` of one PyBullet world, its sensors and
its controllers.

The runner makes one per episode and puts its sealed handle on the blackboard
(:func:`~hybrid_nav.behaviours.base.reset_blackboard`); behaviours reach it only through that
handle (:class:`hybrid_nav.sealed.Episode`), so the behaviours package never imports the
simulator. Look-alike stations are told apart by :class:`~hybrid_nav.runner.lookalike.LookAlikes`
(mixed in), the grasp controller's observation and action go through
:mod:`hybrid_nav.runner.grasp_adapter`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from hybrid_nav.behaviours.geometry import front_contact
from hybrid_nav.behaviours.stations import StationMemory
from hybrid_nav.perception import LandmarkObservation
from hybrid_nav.readings import GripperReading, NavPercept
from hybrid_nav.runner.grasp_adapter import apply_grasp_action, grasp_observation
from hybrid_nav.runner.lookalike import LookAlikes
from hybrid_nav.sensing.faces import FaceEstimate
from hybrid_nav.sensing.phases import APPROACH, DOCK, PAN_TILT_APPROACH

if TYPE_CHECKING:
    from hybrid_nav.controllers.base import Controller
    from hybrid_nav.sensing.sensors import NavSensors
    from hybrid_nav.sim.world import World


class SimEpisode(LookAlikes):
    """The context of one simulated episode: a :class:`World`, its sensors and controllers."""

    def __init__(
        self,
        world: World,
        controllers: Mapping[str, Any] | None = None,
        rng: np.random.Generator | None = None,
        tick_period: float = 0.1,
        sensors: NavSensors | None = None,
        kept: dict[str, Controller] | None = None,
    ) -> None:
        """``controllers``: phase -> ``name`` or ``{name: NAME, PARAM: VALUE}`` (a scenario's
        choice). ``kept``: a run's controllers that live across episodes (``persistent`` ones,
        such as a learner learning online), shared by the episodes of one run."""
        super().__init__(
            rng=rng if rng is not None else np.random.default_rng(0), tick_period=tick_period
        )
        # the simulator only with a world (validating a scenario imports this module)
        from hybrid_nav.sensing.sensors import NavSensors
        from hybrid_nav.sim.robot import Robot
        from hybrid_nav.sim.sensors import SensorPort

        self.max_speed = Robot.MAX_SPEED
        self.world = world
        self.sensors = sensors if sensors is not None else NavSensors(world)
        robot = world.robot
        self._sensor_port = SensorPort(robot)
        self.facade = self._sensor_port.facade
        """What non-privileged controllers get (:class:`~hybrid_nav.sealed.RobotSensors`)."""
        self.controller_names = dict(controllers or {})
        self._controllers: dict[str, Any] = {}
        self.kept = kept
        self._last_landmark = LandmarkObservation.not_seen()
        self.steps_this_tick = 0
        self.rejected = StationMemory()
        """Look-alike stations told apart (Phase IV, the dock, or from afar): plate positions
        in the odometry frame (:class:`~hybrid_nav.behaviours.stations.StationMemory`)."""
        self.afar_drop_m = 0.02
        """From afar (:meth:`plate_height_afar`): a plate read more than this below its design
        height is a look-alike. The omni estimate reads high: the table's plate 0.011-0.24 m
        above its design and a 0.35 m decoy's (the highest the sampler makes, 0.10 m low)
        0.025-0.076 m below, over 40 random poses each 1.1-3 m from the plate, up to 58
        degrees off its normal (a test world, not a sampled one; 24-31 measured each)."""
        self.afar_log: list[tuple[float, float, float]] = []
        """Each from-afar rejection as ``(t, bearing_deg, range_m)`` (robot frame), for the
        runner's ground-truth scoring of which station it was."""
        self._turned = 0.0  # odometry totals: the memory's drift grows with both
        self._travel = 0.0
        self._last_odometry: tuple[float, float, float] | None = None

    @property
    def time(self) -> float:
        return self.world.time

    def begin_tick(self) -> None:
        self.steps_this_tick = 0
        pose = self.odometry()
        if self._last_odometry is not None:
            x0, y0, yaw0 = self._last_odometry
            self._turned += abs((pose[2] - yaw0 + math.pi) % (2 * math.pi) - math.pi)
            self._travel += math.hypot(pose[0] - x0, pose[1] - y0)
        self._last_odometry = pose

    @property
    def rejections(self) -> int:
        return self.rejected.version

    @property
    def stations_rejected(self) -> int:
        return len(self.rejected)

    def advance(self, seconds: float) -> None:
        n = max(1, int(round(seconds / self.world.dt)))
        self.world.step(n)
        self.steps_this_tick += n

    def sense(self, omni: bool | str = True, forward: bool = False) -> NavPercept:
        sensors = self.sensors
        if omni:
            # omni == "fallback": only when the forward camera misses the landmark (Dock-v0's
            # way); a rejected station needs the panorama, so then the omni camera renders
            percept = sensors.sense(
                keep_image=bool(self.rejected), forward=forward, omni_fallback=omni == "fallback"
            )
            if self.rejected and percept.panorama is not None:  # skip rejected stations' blobs
                candidates = sensors.detector.detect_all(percept.panorama)
                percept.panorama = None
            else:
                candidates = [percept.landmark] if percept.landmark.in_sight else []
            fresh = omni is True  # a panorama rendered now (the fallback may reuse the last)
            percept.landmark = next(
                (
                    c
                    for c in candidates
                    if not self._at_rejected(c)
                    and not (fresh and self._look_alike_afar(c, percept.ranges))
                ),
                LandmarkObservation.not_seen(),
            )
            self._last_landmark = percept.landmark
        else:
            robot = self.world.robot
            fwd = sensors.forward_landmark() if forward else None
            percept = NavPercept(
                self._last_landmark,
                robot.ranges(),
                robot.bumper_contacts(),
                self.world.time,
                None,
                fwd,
            )
        self._sensor_port.publish(
            getattr(sensors, "last_omni_frame", None) if omni else None,
            getattr(sensors, "last_forward_frame", None) if forward else None,
            percept.landmark if omni else None,
            percept.forward,
        )
        return percept

    def drive(self, v: float, omega: float) -> None:
        from hybrid_nav.sim.robot import Robot

        v = float(np.clip(v, -1.0, 1.0))
        omega = float(np.clip(omega, -1.0, 1.0))
        self.world.robot.drive(v * Robot.MAX_SPEED, omega * Robot.MAX_TURN)

    def controller(self, phase: str) -> Controller:
        if phase not in self._controllers:
            from hybrid_nav.controllers.base import controller_from_choice

            choice = self.controller_names.get(phase)
            if choice is None:
                raise KeyError(f"no controller configured for phase '{phase}'")
            self._controllers[phase] = controller_from_choice(
                phase, choice, self.kept, self.control_context
            )
        return self._controllers[phase]

    def approach_obs(self, percept: NavPercept) -> np.ndarray:
        """The Approach-v0 observation of ``percept`` (the task's own encoding and bounds), or,
        for an approach controller that sees through the pan/tilt camera (the modular
        actor-critic), ApproachPanTilt-v0's: the pan/tilt camera renders then."""
        ctrl = self._controllers.get("approach")
        if ctrl is None and self.controller_names.get("approach") is not None:
            ctrl = self.controller("approach")
        if getattr(ctrl, "spec", APPROACH) is PAN_TILT_APPROACH:
            return PAN_TILT_APPROACH.encode(
                self._pan_tilt().sense(), percept.ranges, percept.bumper
            )
        return APPROACH.encode(percept)

    def _pan_tilt(self) -> Any:
        """The pan/tilt camera's sensing (a robot without one gets the default, as
        ApproachPanTilt-v0 does)."""
        if getattr(self, "_pan_tilt_sensors", None) is None:
            from hybrid_nav.tasks.pan_tilt import PanTiltSensors

            if self.world.robot.pan_tilt is None:
                self.world.robot.mount_pan_tilt("peoplebot")
            self._pan_tilt_sensors = PanTiltSensors(self.world)
        return self._pan_tilt_sensors

    def point_head(self, pan_rate: float, tilt_rate: float) -> None:
        head = self.world.robot.pan_tilt
        if head is not None:
            head.command(pan_rate, tilt_rate, hold_s=self.tick_period)

    def dock_obs(self, percept: NavPercept) -> np.ndarray:
        """The Dock-v0 observation of ``percept`` (the task's own encoding and bounds)."""
        return DOCK.encode(self.world, percept)

    def face(self, percept: NavPercept) -> tuple[float, float, bool]:
        obs = self.dock_obs(percept)
        found = float(obs[0]) < percept.ranges.max_range - 1e-6
        return float(obs[0]), float(obs[1]), found

    def bumper_on_table(self, percept: NavPercept) -> bool:
        # the bumper cannot tell what it touched (a decoy presses it as the table does), only
        # where: on the base's front, pushed back
        return front_contact(percept.bumper, self.world.robot.geometry.base_length / 2)

    def odometry(self) -> tuple[float, float, float]:
        return self.world.robot.odometry()

    def gripper(self) -> GripperReading:
        return self.world.robot.gripper()

    def staging_goal(
        self, percept: NavPercept, standoff: float
    ) -> tuple[float, float, float] | None:
        gap, normal, found = self.face(percept)
        if not found:
            return None
        obs = self.dock_obs(percept)
        half = self.world.robot.geometry.base_length / 2
        face = FaceEstimate(True, normal, gap + half, float(obs[4]) if obs[3] > 0.5 else 0.0, 2)
        lx, ly, lth = face.goal_in_robot_frame(half + standoff)
        x, y, yaw = self.odometry()
        c, s = math.cos(yaw), math.sin(yaw)
        return x + c * lx - s * ly, y + s * lx + c * ly, yaw + lth

    def grasp_obs(self) -> np.ndarray:
        return grasp_observation(self.world)

    def apply_grasp(self, action: np.ndarray) -> None:
        apply_grasp_action(self.world, action)

    def can_lift_height(self) -> float:  # the scorer's ground truth
        return self.world.can_lift_height()

    def can_held(self) -> bool:  # the scorer's ground truth
        return self.world.robot.finger_contacts(self.world.bodies.can) >= 1
