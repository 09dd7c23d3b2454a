"""The episode context: what the behaviours act on, kept on the blackboard under ``/episode``.

Behaviours never call PyBullet: they go through an :class:`EpisodeContext`, whose simulated
implementation (:class:`SimEpisode`) wraps the world, the sensors and the controllers. Tests
drive the same behaviours with a fake context (scripted percepts, recorded commands), so the
tree's control flow is tested without physics. A behaviour never holds the context itself:
``/episode`` is its sealed handle (:class:`hybrid_nav.sealed.Episode`, set by
:func:`~hybrid_nav.behaviours.base.reset_blackboard`), from which nothing leads to the world.

The context also keeps the episode's bookkeeping: the simulated clock, the phase segments
(``{name, start_s, end_s, status}``), counters (false positives, wander time) and the failure code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hybrid_nav.behaviours.rays import ray_origins
from hybrid_nav.behaviours.stations import StationMemory
from hybrid_nav.perception import LandmarkObservation
from hybrid_nav.sealed import TABLE_DEPTH_KEY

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


@dataclass
class PhaseSegment:
    name: str
    start_s: float
    end_s: float | None = None
    status: str = "RUNNING"

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "start_s": round(self.start_s, 4),
                "end_s": None if self.end_s is None else round(self.end_s, 4),
                "status": self.status}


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

    def sense(self, omni: bool | str = True, forward: bool = False) -> Any:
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

    def controller(self, phase: str) -> Any:
        raise NotImplementedError

    def control_context(self, controller: Any = None) -> Any:
        """What ``controller`` may use besides its observation: the seeded generator, the
        sensor facade and the sought table's design depth (``info["table_depth_m"]``); the
        world only for a privileged controller (``*_oracle``)."""
        from hybrid_nav.controllers.base import ControlContext, is_privileged

        live = getattr(self, "world", None)
        world = live if is_privileged(controller) else None
        # prior knowledge of the station sought (its design, as the plate's design height):
        # the table's depth, which sets how far behind the face the plate stands
        info = {} if live is None else {TABLE_DEPTH_KEY: float(live.spec.table.size[0])}
        return ControlContext(rng=self.rng, sensors=getattr(self, "facade", None), world=world,
                              info=info)

    def approach_obs(self, percept: Any) -> np.ndarray:
        raise NotImplementedError

    def dock_obs(self, percept: Any) -> np.ndarray:
        raise NotImplementedError

    def face(self, percept: Any) -> tuple[float, float, bool]:
        """(gap from the base's front to the table face in m, face-normal direction in rad,
        whether the face was found), from the range rays."""
        raise NotImplementedError

    def bumper_on_table(self, percept: Any) -> bool:
        """Whether the bumper is pressed at the base's front (where the table is when docking),
        from the contacts' points and directions."""
        raise NotImplementedError

    def odometry(self) -> tuple[float, float, float]:
        """The base pose (x, y, yaw) from the wheel odometry (odometry frame; it drifts)."""
        raise NotImplementedError

    def gripper(self) -> Any:
        """The gripper's own sensors: ``width`` (m) and ``forces`` (N, per finger motor)."""
        raise NotImplementedError

    def staging_goal(self, percept: Any, standoff: float) -> tuple[float, float, float] | None:
        """The odometry-frame pose ``standoff`` m in front of the table face seen by the rays,
        in line with the landmark and facing the face; None when no face is found."""
        raise NotImplementedError

    def landmark_height(self, percept: Any) -> tuple[float, float] | None:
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

    def reject_station(self, percept: Any) -> None:
        """Remember the landmark the forward camera sees now as a look-alike (Phase IV): the omni
        detector ignores landmarks in its direction from then on."""

    def grasp_obs(self) -> Any:
        raise NotImplementedError

    def apply_grasp(self, action: np.ndarray) -> None:
        raise NotImplementedError

    def can_lift_height(self) -> float:
        """Ground truth, for the scorer only."""
        raise NotImplementedError

    def can_held(self) -> bool:
        """Ground truth, for the scorer only."""
        raise NotImplementedError


def front_contact(contacts: Any, half_length: float, tol: float = 0.03,
                  max_angle_deg: float = 30.0) -> bool:
    """Whether any bumper contact is on the base's front face, pushed back roughly square
    (the contact point within ``tol`` of the front edge, the push within ``max_angle_deg`` of
    straight back)."""
    cos_max = math.cos(math.radians(max_angle_deg))
    for c in contacts:
        if c.point[0] >= half_length - tol and -c.normal[0] >= cos_max:
            return True
    return False


class SimEpisode(EpisodeContext):
    """The context of one simulated episode: a :class:`World`, its sensors and controllers."""

    def __init__(self, world: Any, controllers: dict[str, Any] | None = None,
                 rng: np.random.Generator | None = None, tick_period: float = 0.1,
                 sensors: Any = None, kept: dict[str, Any] | None = None) -> None:
        """``controllers``: phase -> ``name`` or ``{name: NAME, PARAM: VALUE}`` (a scenario's
        choice). ``kept``: a run's controllers that live across episodes (``persistent`` ones,
        such as a learner learning online), shared by the episodes of one run."""
        super().__init__(rng=rng if rng is not None else np.random.default_rng(0),
                         tick_period=tick_period)
        from hybrid_nav.sim.robot import Robot
        from hybrid_nav.sim.sensors import SensorPort
        from hybrid_nav.tasks.sensing import NavSensors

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

    def sense(self, omni: bool | str = True, forward: bool = False) -> Any:
        from hybrid_nav.tasks.sensing import NavPercept

        sensors = self.sensors
        if omni:
            # omni == "fallback": only when the forward camera misses the landmark (Dock-v0's
            # way); a rejected station needs the panorama, so then the omni camera renders
            percept = sensors.sense(keep_image=bool(self.rejected), forward=forward,
                                    omni_fallback=omni == "fallback")
            if self.rejected and percept.panorama is not None:  # skip rejected stations' blobs
                candidates = sensors.detector.detect_all(percept.panorama)
                percept.panorama = None
            else:
                candidates = [percept.landmark] if percept.landmark.in_sight else []
            fresh = omni is True  # a panorama rendered now (the fallback may reuse the last)
            percept.landmark = next(
                (c for c in candidates if not self._at_rejected(c)
                 and not (fresh and self._look_alike_afar(c, percept.ranges))),
                LandmarkObservation.not_seen())
            self._last_landmark = percept.landmark
        else:
            robot = self.world.robot
            fwd = sensors.forward_landmark() if forward else None
            percept = NavPercept(self._last_landmark, robot.ranges(), robot.bumper_contacts(),
                                 self.world.time, None, fwd)
        self._sensor_port.publish(getattr(sensors, "last_omni_frame", None) if omni else None,
                                  getattr(sensors, "last_forward_frame", None) if forward
                                  else None,
                                  percept.landmark if omni else None, percept.forward)
        return percept

    def drive(self, v: float, omega: float) -> None:
        from hybrid_nav.sim.robot import Robot

        v = float(np.clip(v, -1.0, 1.0))
        omega = float(np.clip(omega, -1.0, 1.0))
        self.world.robot.drive(v * Robot.MAX_SPEED, omega * Robot.MAX_TURN)

    def controller(self, phase: str) -> Any:
        if phase not in self._controllers:
            from hybrid_nav.controllers.base import controller_from_choice

            choice = self.controller_names.get(phase)
            if choice is None:
                raise KeyError(f"no controller configured for phase '{phase}'")
            self._controllers[phase] = controller_from_choice(phase, choice, self.kept,
                                                              self.control_context)
        return self._controllers[phase]

    def approach_obs(self, percept: Any) -> np.ndarray:
        """The Approach-v0 observation of ``percept`` (the task's own encoding and bounds), or,
        for an approach controller that sees through the pan/tilt camera (the modular
        actor-critic), ApproachPanTilt-v0's: the pan/tilt camera renders then."""
        from hybrid_nav.tasks.spec import APPROACH, PAN_TILT_APPROACH

        ctrl = self._controllers.get("approach")
        if ctrl is None and self.controller_names.get("approach") is not None:
            ctrl = self.controller("approach")
        if getattr(ctrl, "spec", APPROACH) is PAN_TILT_APPROACH:
            return PAN_TILT_APPROACH.encode(self._pan_tilt().sense(), percept.ranges,
                                            percept.bumper)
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

    def dock_obs(self, percept: Any) -> np.ndarray:
        """The Dock-v0 observation of ``percept`` (the task's own encoding and bounds)."""
        from hybrid_nav.tasks.spec import DOCK

        return DOCK.encode(self.world, percept)

    def face(self, percept: Any) -> tuple[float, float, bool]:
        obs = self.dock_obs(percept)
        found = float(obs[0]) < percept.ranges.max_range - 1e-6
        return float(obs[0]), float(obs[1]), found

    def bumper_on_table(self, percept: Any) -> bool:
        # the bumper cannot tell what it touched (a decoy presses it as the table does), only
        # where: on the base's front, pushed back
        return front_contact(percept.bumper, self.world.robot.geometry.base_length / 2)

    def odometry(self) -> tuple[float, float, float]:
        return self.world.robot.odometry()

    def gripper(self) -> Any:
        return self.world.robot.gripper()

    def staging_goal(self, percept: Any, standoff: float) -> tuple[float, float, float] | None:
        from hybrid_nav.tasks.sensing import FaceEstimate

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

    def _forward_ray(self, obs: LandmarkObservation) -> tuple[float, float]:
        """Bearing and elevation (rad, robot frame) of the forward camera's ray through the
        blob centre: the camera is pitched down ``forward_camera_pitch_deg``."""
        model = self.sensors.forward.model
        pitch = math.radians(self.world.robot.geometry.forward_camera_pitch_deg)
        cu, cv = obs.centroid_px
        dx = 0.5 * model.width - (cu + 0.5)
        dy = 0.5 * model.height - (cv + 0.5)
        f = model.focal_px
        up = dy * math.cos(pitch) - f * math.sin(pitch)
        ahead = f * math.cos(pitch) + dy * math.sin(pitch)
        return math.atan2(dx, ahead), math.atan2(up, math.hypot(ahead, dx))

    def _plate_distance(self, percept: Any, bearing: float) -> float | None:
        """Horizontal distance (m) from the forward camera to the plate along ``bearing``: the
        face the rays see (0 when the bumper is pressed: rays that start inside the face do
        not see it), plus the plate's known setback behind it."""
        gap, normal, found = self.face(percept)
        if self.bumper_on_table(percept):  # pressed at the front
            gap, normal, found = 0.0, 0.0, True
        if not found:
            return None
        g = self.world.robot.geometry
        along = g.base_length / 2 + gap - g.forward_camera_x + self.world.landmark_setback
        return along / max(0.2, math.cos(bearing - normal))

    def landmark_height(self, percept: Any) -> tuple[float, float] | None:
        fwd = percept.forward
        if fwd is None or not fwd.in_sight:
            return None
        bearing, elevation = self._forward_ray(fwd)
        dist = self._plate_distance(percept, bearing)
        if dist is None:
            return None
        g = self.world.robot.geometry
        measured = g.forward_camera_height + dist * math.tan(elevation)
        expected = self.design_plate_height()
        return measured, expected

    def reject_station(self, percept: Any) -> None:
        fwd = percept.forward
        if fwd is None or not fwd.in_sight:
            return
        bearing, _ = self._forward_ray(fwd)
        dist = self._plate_distance(percept, bearing)
        if dist is None:
            return
        x, y, yaw = self.odometry()
        cx = x + self.world.robot.geometry.forward_camera_x * math.cos(yaw)
        cy = y + self.world.robot.geometry.forward_camera_x * math.sin(yaw)
        height = self.landmark_height(percept)
        plate = (cx + dist * math.cos(yaw + bearing), cy + dist * math.sin(yaw + bearing))
        self.rejected.add(plate, None if height is None else height[0], self._turned,
                          self._travel)

    def _camera_xy(self) -> tuple[float, float, float]:
        """The omni camera's position and the robot's heading, odometry frame."""
        x, y, yaw = self.odometry()
        mx = self.world.robot.geometry.mast_x
        return x + mx * math.cos(yaw), y + mx * math.sin(yaw), yaw

    def _at_rejected(self, obs: LandmarkObservation) -> bool:
        """Whether an omni sighting points at a rejected station (:class:`StationMemory`)."""
        if not self.rejected:
            return False
        cx, cy, yaw = self._camera_xy()
        return self.rejected.excludes((cx, cy), yaw, obs.bearing_deg, self._turned, self._travel,
                                      obs.elevation_deg, self.world.robot.geometry.camera_height)

    def design_plate_height(self) -> float:
        """The landmark plate's centre height above the floor by design (the scenario's table
        height plus half the plate): prior knowledge of the station sought, not a sensed pose."""
        spec = self.world.spec
        return float(spec.table.size[2]) + float(spec.landmark.size[2]) / 2

    def plate_height_afar(self, obs: LandmarkObservation, ranges: Any
                          ) -> tuple[float, float, float] | None:
        """(measured, expected, range) of an omni sighting's plate, judged from afar: the
        plate's height above the floor from the omni camera's elevation of the blob centre and
        the plate's distance along its bearing, which the range rays give (Phase IV's test
        before docking: a look-alike plate on a lower decoy sits lower than the table's).

        The two hit rays either side of the bearing (seen from the camera) give the face
        crossing the line of sight at ``t``; the plate stands ``setback`` behind the face, so
        its range is at least ``R = t + setback`` (``setback / cos(theta)`` through the front
        face at ``theta`` off its normal; less through a side face) and its height
        ``camera_z + R tan(elevation)``: the least range reads the plate at its highest, so a
        table seen obliquely is not read low. None when the rays do not reach a face there
        (beyond their 2 m), the face is seen too obliquely (more than 60 degrees off the
        line of sight), or the elevation is too flat to measure."""
        if not obs.in_sight or obs.elevation_deg > -1.0:
            return None
        g = self.world.robot.geometry
        b = math.radians(obs.bearing_deg)
        ux, uy = math.cos(b), math.sin(b)
        rb = np.radians(ranges.bearings_deg)
        d = np.asarray(ranges.distances, float)
        pts = ray_origins(ranges.bearings_deg) + d[:, None] * np.stack(
            [np.cos(rb), np.sin(rb)], axis=1)
        hit = d < ranges.max_range - 1e-6
        alpha = np.arctan2(pts[:, 1], pts[:, 0] - g.mast_x)
        for i in range(len(d) - 1):
            if not (hit[i] and hit[i + 1]):
                continue
            lo, hi = sorted((float(alpha[i]), float(alpha[i + 1])))
            if not lo <= b <= hi:
                continue
            p0, p1 = pts[i], pts[i + 1]
            seg = p1 - p0
            length = float(np.hypot(*seg))
            if length < 1e-6 or length > 0.45:  # not one face
                return None
            det = seg[0] * uy - seg[1] * ux  # camera + t u = p0 + s seg
            if abs(det) < 1e-9:
                return None
            qx, qy = p0[0] - g.mast_x, p0[1]
            t = (seg[0] * qy - seg[1] * qx) / det
            cos_th = abs(-seg[1] * ux + seg[0] * uy) / length
            if t <= 0 or cos_th < 0.5:
                return None
            # the plate stands ``setback`` behind the face along its normal, so at least that
            # far beyond the crossing: the least is taken (a line of sight that enters the
            # table through its side, seen obliquely, would read too far, the plate too low)
            rng = t + self.world.landmark_setback
            measured = g.camera_height + rng * math.tan(math.radians(obs.elevation_deg))
            expected = self.design_plate_height()
            return measured, expected, rng
        return None

    def _look_alike_afar(self, obs: LandmarkObservation, ranges: Any) -> bool:
        """Whether an omni sighting has just been told apart from afar as a look-alike: its
        plate below the design height (:meth:`plate_height_afar`) in ``suspect_frames``
        readings at about one place; the station is then remembered (``ctx.rejected``)."""
        h = self.plate_height_afar(obs, ranges)
        if h is None or h[0] - h[1] >= -self.afar_drop_m:
            return False
        cx, cy, yaw = self._camera_xy()
        a = yaw + math.radians(obs.bearing_deg)
        xy = (cx + h[2] * math.cos(a), cy + h[2] * math.sin(a))
        if self.rejected.suspect(xy, h[0], self._turned, self._travel):
            self.count("look_alikes_afar")
            self.afar_log.append((self.time, float(obs.bearing_deg), float(h[2])))
            return True
        return False

    def grasp_obs(self) -> Any:
        return grasp_observation(self.world)

    def apply_grasp(self, action: np.ndarray) -> None:
        apply_grasp_action(self.world, action)

    def can_lift_height(self) -> float:  # the scorer's ground truth
        return self.world.can_lift_height()

    def can_held(self) -> bool:  # the scorer's ground truth
        return self.world.robot.finger_contacts(self.world.bodies.can) >= 1


# ------------------------------------------------------------------ Grasp-v0 adapter
def grasp_observation(world: Any) -> np.ndarray:
    """What the tree hands a grasp controller each control period: the robot's own sensors
    only (:func:`hybrid_nav.tasks.arm.grasp_observation`: joints, gripper width, finger
    forces). Imported lazily, so building a tree does not import the tasks layer."""
    from hybrid_nav.tasks.arm import grasp_observation as observe

    return observe(world)


def apply_grasp_action(world: Any, action: np.ndarray) -> None:
    """Apply a Grasp-v0 action (7 joint deltas x ``JOINT_STEP`` rad from the measured q, and the
    gripper: > 0 open, <= 0 close) without stepping physics."""
    from hybrid_nav.sim.robot import FINGER_CLOSED, FINGER_OPEN
    from hybrid_nav.tasks.arm import JOINT_STEP

    robot = world.robot
    a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
    target = np.clip(robot.arm_q() + JOINT_STEP * a[:7], robot.arm_lower, robot.arm_upper)
    robot.set_arm_targets(target)
    robot.set_gripper(FINGER_OPEN if a[7] > 0 else FINGER_CLOSED)


def landmark_summary(obs: LandmarkObservation | None) -> dict[str, Any] | None:
    """The landmark observation as JSON-friendly numbers (for the blackboard and ticks.jsonl)."""
    if obs is None:
        return None
    if not obs.in_sight:
        return {"in_sight": False}
    rng = None if math.isnan(obs.range_m) else round(float(obs.range_m), 3)
    return {"in_sight": True, "bearing_deg": round(float(obs.bearing_deg), 2), "range_m": rng}
