"""The robot's camera senses for navigation: what one sensing step renders and detects.

:class:`NavSensors` renders the omnidirectional camera (and the forward camera, for the dock)
through the simulator, detects the landmark in each picture, casts the range rays and reads the
bumper, into a :class:`~hybrid_nav.readings.NavPercept`. :class:`PanTiltSensors` does the same
for the pan/tilt camera (a :class:`~hybrid_nav.readings.PanTiltPercept`). The Gymnasium tasks
and the behaviour tree share them, so a controller trained on a task senses the same in the tree.

The only module of the sensing layer that renders: it imports the simulator's cameras, so
nothing on the listing and validating path imports it.
"""

from __future__ import annotations

import math

import numpy as np

from hybrid_nav.perception import DetectorConfig, LandmarkDetector, LandmarkObservation
from hybrid_nav.perception.panorama import PanoramaModel
from hybrid_nav.readings import NavPercept, PanTiltPercept
from hybrid_nav.sim.camera import ForwardCamera, Frame, OmniCamera, PanTiltCamera
from hybrid_nav.sim.world import TABLE_RGBA, World

FORWARD_CAMERA_PX = (80, 60)
"""Forward-camera resolution (width, height) for navigation, shared by the Dock task and the
tree's Dock and SensorCheck behaviours. 80x60 renders in a quarter of the time of 160x120; what
it costs in bearing and observation accuracy is measured by ``bench/bench_envs.py --accuracy``."""
TRACK_MARGIN_DEG = 12.0
"""Region of interest of the tracked omni camera (``NavSensors.sense(track=True)``): the
faces covering the landmark's last blob, widened by this on each side after the turn measured
by odometry (a 0.1 s step turns at most 9.2 degrees; the rest covers translation)."""
TRACK_EDGE_DEG = 3.0
"""A blob found in the region of interest is kept only if it ends this far inside it; one
touching the edge might be cut, so then all four faces render."""
TRACK_MAX_AGE_S = 0.25
"""A landmark seen longer ago than this does not steer the region of interest."""
ROI_TOP_MARGIN_DEG = 3.0
"""The tracked omni camera renders the panorama's rows up to this far above the highest
elevation the landmark plate can show at (:func:`landmark_top_elevation_deg`)."""
FALLBACK_OMNI_PX = (128, 32, 36)
"""The omni camera used as the dock's bearing fallback (panorama width, height, face width):
a quarter of the approach panorama's pixels, ample for a landmark within 1.5 m."""


class NavSensors:
    """The robot's navigation senses: omni camera + landmark detector, rays, bumper."""

    def __init__(
        self,
        world: World,
        ground_truth: bool = False,
        forward_px: tuple[int, int] = FORWARD_CAMERA_PX,
    ) -> None:
        self.world = world
        self.ground_truth = ground_truth
        self.last_omni_frame: Frame | None = None
        self.last_forward_frame: Frame | None = None
        self.omni = OmniCamera(world.robot)
        self.forward = ForwardCamera(world.robot, *forward_px)
        g = world.robot.geometry
        lm = world.spec.landmark
        cfg = DetectorConfig(
            colour=world.landmark_rgb,
            landmark_height_m=lm.size[2],
            landmark_centre_z_m=world.table.height + lm.size[2] / 2,
            camera_z_m=g.camera_height,
            support_rgb=TABLE_RGBA[:3],
        )
        self.detector = LandmarkDetector(cfg, self.omni.model)
        fcfg = DetectorConfig(
            colour=world.landmark_rgb,
            landmark_height_m=lm.size[2],
            landmark_centre_z_m=world.table.height + lm.size[2] / 2,
            camera_z_m=g.forward_camera_height,
        )
        self.forward_detector = LandmarkDetector(fcfg, self.forward.model)
        pw, ph, fw = FALLBACK_OMNI_PX
        self.omni_fallback = OmniCamera(world.robot, PanoramaModel(pw, ph), face_width=fw)
        self.fallback_detector = LandmarkDetector(cfg, self.omni_fallback.model)
        self._last_omni = LandmarkObservation.not_seen()
        self._track: dict[int, tuple[float, float, float, float]] = {}
        """Per omni camera: (bearing, half width, odometry yaw, time) of its last sighting."""
        self.tracked_renders = 0
        """Omni renders served by the region of interest alone (``track=True``)."""
        self.full_renders = 0
        top = landmark_top_elevation_deg(cfg, self.omni.model.el_max_deg)
        self.roi_below_deg = None if top is None else top + ROI_TOP_MARGIN_DEG
        """``track=True``: the omni camera renders only rows at elevations up to this (the
        plate never shows higher: the mast is above it); ``None``: all rows."""
        b = world.bodies
        self.roi_hidden = (b.floor, *b.walls)
        """``track=True``: bodies the omni camera does not draw. The arena is convex and the
        camera and the landmark stand inside it, above the floor, so the floor and the arena's
        walls never stand between them; neither has the landmark's or the table's colour, so
        no blob and no plate's support test changes (only the pixels bilinearly blended at a
        blob's edge with what lies behind it: ``bench/bench_envs.py --accuracy``). They cover
        most of each face's pixels, and TinyRenderer's cost is per drawn pixel."""

    def sense(
        self,
        keep_image: bool = False,
        forward: bool = False,
        omni_fallback: bool = False,
        track: bool = False,
    ) -> NavPercept:
        """Render and detect (omni camera, and the forward camera when ``forward``), cast the
        range rays and read the bumper.

        ``omni_fallback`` (with ``forward``; the dock's sensing): the omni landmark comes from
        the low-resolution fallback panorama (:data:`FALLBACK_OMNI_PX`), rendered only when the
        forward camera does not see the landmark, the only case in which
        :func:`dock_observation` reads it; otherwise the percept carries the last omni landmark.
        One render a step instead of five when the forward camera sees the landmark.

        ``track`` (the tasks' sensing): an omni camera renders only the faces around where it
        last saw the landmark (:meth:`_detect_tracked`), all four when the landmark is not found
        well inside them; and of those only the rows at or below :attr:`roi_below_deg`, without
        the floor and walls (:attr:`roi_hidden`). Ignored with ``keep_image`` or
        ``ground_truth`` (full panorama). The forward camera then skips the floor and walls too.
        """
        w = self.world
        fwd = self.forward_landmark(track=track) if forward else None
        if omni_fallback and fwd is not None and not keep_image and not self.ground_truth:
            if not fwd.in_sight:
                self._last_omni, _ = self._detect_tracked(
                    self.omni_fallback, self.fallback_detector, track
                )
            landmark, pano = self._last_omni, None
        elif not self.ground_truth and not keep_image:
            landmark, frame = self._detect_tracked(self.omni, self.detector, track)
            self.last_omni_frame = frame
            self._last_omni = landmark
            pano = None
        else:
            frame = self.omni.render(segmentation=self.ground_truth)
            self.last_omni_frame = frame
            if self.ground_truth:
                assert frame.segmentation is not None  # rendered with segmentation=True
                landmark = self._ground_truth_landmark(frame.segmentation)
            else:
                landmark = self.detector.detect(frame.rgb)
                self._remember(self.omni, landmark)
            self._last_omni = landmark
            pano = frame.rgb if keep_image else None
        return NavPercept(landmark, w.robot.ranges(), w.robot.bumper_contacts(), w.time, pano, fwd)

    def _remember(self, cam: OmniCamera, obs: LandmarkObservation) -> None:
        if obs.in_sight:
            yaw = self.world.robot.odometry()[2]
            self._track[id(cam)] = (obs.bearing_deg, obs.width_deg / 2, yaw, self.world.time)
        else:
            self._track.pop(id(cam), None)

    def forget_track(self) -> None:
        """Drop every tracked sighting (the robot was moved by hand: a task's reset)."""
        self._track.clear()

    def restamp_track(self) -> None:
        """Date the tracked sightings now (after the world's clock was reset)."""
        t = self.world.time
        self._track = {k: (b, h, yaw, t) for k, (b, h, yaw, _) in self._track.items()}

    def _detect_tracked(
        self, cam: OmniCamera, detector: LandmarkDetector, track: bool
    ) -> tuple[LandmarkObservation, Frame]:
        """Detect the landmark with ``cam``; with ``track``, first on the faces around its
        predicted bearing (the last sighting's, minus the turn since then measured by wheel
        odometry, widened by the blob's half width and :data:`TRACK_MARGIN_DEG`). The result
        stands when the blob lies :data:`TRACK_EDGE_DEG` inside those faces; otherwise all four
        faces render, as without ``track``. The region of interest only decides which pixels
        are rendered: the detector, its thresholds and the panorama geometry are unchanged.
        """
        last = self._track.get(id(cam)) if track else None
        if last is not None and abs(self.world.time - last[3]) <= TRACK_MAX_AGE_S + 1e-9:
            bearing, half, yaw0, _ = last
            turn = math.degrees(self.world.robot.odometry()[2] - yaw0)
            pred = (bearing - turn + 180.0) % 360.0 - 180.0
            span = half + TRACK_MARGIN_DEG
            faces = cam.faces_covering(pred - span, pred + span)
            if len(faces) < 4:
                frame = cam.render(faces=faces, below_deg=self.roi_below_deg, hide=self.roi_hidden)
                obs = detector.detect(frame.rgb)
                if obs.in_sight:
                    edge = obs.width_deg / 2 + TRACK_EDGE_DEG
                    if set(
                        cam.faces_covering(obs.bearing_deg - edge, obs.bearing_deg + edge)
                    ) <= set(faces):
                        self.tracked_renders += 1
                        self._remember(cam, obs)
                        return obs, frame
        frame = (
            cam.render(below_deg=self.roi_below_deg, hide=self.roi_hidden)
            if track
            else cam.render()
        )
        obs = detector.detect(frame.rgb)
        self.full_renders += 1
        self._remember(cam, obs)
        return obs, frame

    def _ground_truth_landmark(self, segmentation: np.ndarray) -> LandmarkObservation:
        """The landmark as a perfect detector would report it (for ablations): seen when its
        plate shows in the rendered panorama's segmentation mask (so not through the hood or
        an obstacle), then with the true bearing and range."""
        w = self.world
        pixels = int(np.count_nonzero(segmentation == w.bodies.landmark))
        if pixels == 0:
            return LandmarkObservation.not_seen()
        bearing, dist = w.landmark_bearing()
        obs = LandmarkObservation.not_seen()
        obs.in_sight = True
        obs.bearing_deg = bearing
        cam_z = w.robot.geometry.camera_height
        obs.elevation_deg = math.degrees(math.atan2(w.landmark_centre[2] - cam_z, dist))
        obs.range_m = dist
        obs.apparent_size = 0.05 / max(dist, 0.3) ** 2
        obs.pixels = pixels
        return obs

    def forward_landmark(self, track: bool = False) -> LandmarkObservation:
        """The landmark in the forward camera; with ``track`` (the tasks' sensing) the floor
        and walls are not drawn (:attr:`roi_hidden`: the forward detector reads only the
        plate's own pixels, which are unchanged)."""
        frame = self.forward.render(hide=self.roi_hidden if track else ())
        self.last_forward_frame = frame
        return self.forward_detector.detect(frame.rgb)


def landmark_top_elevation_deg(
    cfg: DetectorConfig, el_max_deg: float, nearest_m: float = 0.3
) -> float | None:
    """The highest elevation (deg) the plate's top edge shows at from the camera, at any
    range from ``nearest_m`` out: 0 (the horizon, approached from below far away) when the
    camera is above the plate's top, else its elevation at ``nearest_m``; ``None`` when that
    is above the panorama (every row may hold the plate)."""
    dz = cfg.landmark_centre_z_m + cfg.landmark_height_m / 2 - cfg.camera_z_m
    top = 0.0 if dz <= 0 else math.degrees(math.atan2(dz, nearest_m))
    return None if top >= el_max_deg else top


class PanTiltSensors:
    """The pan/tilt camera and its landmark detector (the robot must carry one)."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.camera = PanTiltCamera(world.robot)
        lm = world.spec.landmark
        self.landmark_z = world.table.height + lm.size[2] / 2
        self.plate_h = lm.size[2]
        cfg = DetectorConfig(
            colour=world.landmark_rgb,
            landmark_height_m=lm.size[2],
            landmark_centre_z_m=self.landmark_z,
            camera_z_m=self.camera.head.height_m,
        )
        self.detector = LandmarkDetector(cfg, self.camera.model)
        self.last_frame: Frame | None = None

    def sense(self) -> PanTiltPercept:
        frame = self.camera.render()
        self.last_frame = frame
        obs = self.detector.detect(frame.rgb)
        pan, tilt = self.camera.head.angles()
        if not obs.in_sight:
            return PanTiltPercept(obs, pan, tilt, 0.0, 0.0, 0.0, float("nan"))
        m = self.camera.model
        cx, cy = obs.centroid_px
        x = (cx + 0.5 - m.width / 2) / (m.width / 2)
        y = (m.height / 2 - cy - 0.5) / (m.height / 2)
        bearing = pan + m.bearing_of_column(cx)
        elev = math.radians(tilt + m.elevation_of_pixel(cx, cy))
        dz = self.landmark_z - self.camera.head.height_m
        if abs(elev) >= math.radians(2.0) and elev * dz > 0:
            rng = dz / math.tan(elev)
        else:  # nearly level: from the plate's angular height (rows x degrees per row)
            h = math.radians(max(obs.bbox_px[3], 1) * m.vfov_deg / m.height)
            rng = self.plate_h / (2.0 * math.tan(h / 2))
        return PanTiltPercept(
            obs,
            pan,
            tilt,
            float(np.clip(x, -1, 1)),
            float(np.clip(y, -1, 1)),
            float(bearing),
            float(rng),
        )
