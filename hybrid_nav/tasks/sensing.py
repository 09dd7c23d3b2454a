"""What the robot senses for navigation, and the observations the approach and dock tasks use.

Shared by the Gymnasium tasks and the behaviour tree, so a controller trained on a task runs
unchanged inside the tree.

Approach observation (26 floats, :func:`approach_observation`):
    0-5   landmark from the omnidirectional camera (``LandmarkObservation.as_vector``):
          in_sight, sin(bearing), cos(bearing), elevation/90, apparent size x100, range/10
    6-24  range rays at bearings -90..90 degrees (every 10), divided by the ray range (1 = nothing)
    25    bumper (1 when the base touches something)

Dock observation (6 floats, :func:`dock_observation`), the state variables of the lecture's
docking example, measured by the robot's own sensors:
    0     distance from the base's front to the table face (m, a line fit of the range rays)
    1     direction of the face normal relative to the heading (rad; 0 = square on)
    2     landmark bearing (rad; 0 when not seen): from the forward (standard) camera when it
          sees the landmark, as the lecture's Phase III does, else from the omni camera
    3     landmark in sight (0/1)
    4     where the landmark's bearing line meets the face, along the face from the robot's
          foot point (m, left positive): the lateral offset to correct
    5     bumper (1 when the base touches something)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid_nav.perception import DetectorConfig, LandmarkDetector, LandmarkObservation
from hybrid_nav.perception.panorama import PanoramaModel
from hybrid_nav.sim.camera import ForwardCamera, Frame, OmniCamera
from hybrid_nav.sim.robot import BumperContact, RangeReading
from hybrid_nav.sim.world import TABLE_RGBA, World

APPROACH_OBS_DIM = 6 + 19 + 1
DOCK_OBS_DIM = 6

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


@dataclass
class NavPercept:
    """One sensing step: omnidirectional landmark, range rays, bumper, simulated time.

    ``bumper`` holds the base's contacts as the robot feels them (point and direction in the
    robot frame, :class:`~hybrid_nav.sim.sensors.BumperContact`), never which body touched it.
    """

    landmark: LandmarkObservation
    ranges: RangeReading
    bumper: list[BumperContact]
    time: float
    panorama: np.ndarray | None = None
    forward: LandmarkObservation | None = None
    """The landmark in the forward camera, when :meth:`NavSensors.sense` was asked for it."""


class NavSensors:
    """The robot's navigation senses: omni camera + landmark detector, rays, bumper."""

    def __init__(self, world: World, ground_truth: bool = False,
                 forward_px: tuple[int, int] = FORWARD_CAMERA_PX) -> None:
        self.world = world
        self.ground_truth = ground_truth
        self.last_omni_frame: Frame | None = None
        self.last_forward_frame: Frame | None = None
        self.omni = OmniCamera(world.robot)
        self.forward = ForwardCamera(world.robot, *forward_px)
        g = world.robot.geometry
        lm = world.spec.landmark
        cfg = DetectorConfig(colour=world.landmark_rgb, landmark_height_m=lm.size[2],
                             landmark_centre_z_m=world.table.height + lm.size[2] / 2,
                             camera_z_m=g.camera_height, support_rgb=TABLE_RGBA[:3])
        self.detector = LandmarkDetector(cfg, self.omni.model)
        fcfg = DetectorConfig(colour=world.landmark_rgb, landmark_height_m=lm.size[2],
                              landmark_centre_z_m=world.table.height + lm.size[2] / 2,
                              camera_z_m=g.forward_camera_height)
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

    def sense(self, keep_image: bool = False, forward: bool = False,
              omni_fallback: bool = False, track: bool = False) -> NavPercept:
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
                self._last_omni, _ = self._detect_tracked(self.omni_fallback,
                                                          self.fallback_detector, track)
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
        return NavPercept(landmark, w.robot.ranges(), w.robot.bumper_contacts(), w.time, pano,
                          fwd)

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

    def _detect_tracked(self, cam: OmniCamera, detector: LandmarkDetector,
                        track: bool) -> tuple[LandmarkObservation, Frame]:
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
                frame = cam.render(faces=faces, below_deg=self.roi_below_deg,
                                   hide=self.roi_hidden)
                obs = detector.detect(frame.rgb)
                if obs.in_sight:
                    edge = obs.width_deg / 2 + TRACK_EDGE_DEG
                    if set(cam.faces_covering(obs.bearing_deg - edge,
                                              obs.bearing_deg + edge)) <= set(faces):
                        self.tracked_renders += 1
                        self._remember(cam, obs)
                        return obs, frame
        frame = (cam.render(below_deg=self.roi_below_deg, hide=self.roi_hidden) if track
                 else cam.render())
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


def landmark_top_elevation_deg(cfg: DetectorConfig, el_max_deg: float,
                               nearest_m: float = 0.3) -> float | None:
    """The highest elevation (deg) the plate's top edge shows at from the camera, at any
    range from ``nearest_m`` out: 0 (the horizon, approached from below far away) when the
    camera is above the plate's top, else its elevation at ``nearest_m``; ``None`` when that
    is above the panorama (every row may hold the plate)."""
    dz = cfg.landmark_centre_z_m + cfg.landmark_height_m / 2 - cfg.camera_z_m
    top = 0.0 if dz <= 0 else math.degrees(math.atan2(dz, nearest_m))
    return None if top >= el_max_deg else top


def approach_observation(percept: NavPercept) -> np.ndarray:
    """The 26-float approach observation (layout in the module docstring)."""
    r = percept.ranges
    return np.concatenate([
        percept.landmark.as_vector().astype(np.float32),
        (r.distances / r.max_range).astype(np.float32),
        np.array([1.0 if percept.bumper else 0.0], dtype=np.float32),
    ])


@dataclass
class FaceEstimate:
    """The table's front face as the range rays see it, in the robot frame (x ahead, y left).

    ``normal`` is the direction (rad) of the face normal pointing from the robot to the face,
    ``distance`` the perpendicular distance from the base centre, ``landmark_offset`` where the
    landmark's bearing line meets the face, measured along the face tangent from the foot of the
    perpendicular (m, left positive). ``inliers`` counts the rays on the line.
    """

    found: bool
    normal: float = 0.0
    distance: float = math.inf
    landmark_offset: float = 0.0
    inliers: int = 0

    def goal_in_robot_frame(self, standoff: float) -> tuple[float, float, float]:
        """The pose ``standoff`` metres in front of the face, facing it, in line with the
        landmark: (x, y, heading) in the robot frame."""
        n = np.array([math.cos(self.normal), math.sin(self.normal)])
        t = np.array([-n[1], n[0]])
        p = n * self.distance + t * self.landmark_offset - n * standoff
        return float(p[0]), float(p[1]), self.normal


def ray_points(ranges: RangeReading, half_length: float, half_width: float) -> np.ndarray:
    """Hit points (robot frame) of the rays that hit something; rays start at the base edge."""
    b = np.radians(ranges.bearings_deg)
    hit = ranges.distances < ranges.max_range - 1e-6
    c, s = np.abs(np.cos(b)), np.abs(np.sin(b))
    with np.errstate(divide="ignore"):
        edge = np.minimum(np.where(c > 1e-6, (half_length + 0.005) / c, np.inf),
                          np.where(s > 1e-6, (half_width + 0.005) / s, np.inf))
    r = ranges.distances + edge
    pts = np.stack([r * np.cos(b), r * np.sin(b)], axis=1)
    return pts[hit]


def fit_face(ranges: RangeReading, landmark_bearing_deg: float | None, half_length: float,
             half_width: float, camera_x: float = 0.0, setback: float = 0.0,
             tol: float = 0.03, table_half_width: float | None = None) -> FaceEstimate:
    """Find the table face: the straight run of ray hits that the landmark's bearing crosses.

    A deterministic RANSAC: every pair of hit points proposes a line, whose inliers are the hits
    within ``tol`` of it in one unbroken run (:func:`_contiguous_runs`); lines crossed by the
    landmark bearing (when one is given) within the span of their inliers are kept; the one with
    most inliers wins and is refitted by total least squares (SVD). The landmark's bearing is
    measured from the camera at ``(camera_x, 0)`` in the robot frame; the landmark stands
    ``setback`` metres behind the face (where its bearing line is intersected).

    Near a corner of the table the bearing may cross the side face rather than the front. When
    the rays also see a second face at right angles, the table's known shape decides: the
    landmark stands ``setback`` behind the front face and ``table_half_width`` inside the side
    faces, so under each hypothesis (this face is the front, the other a side) the bearing
    fixes the landmark on the first condition and the second is checked; the hypothesis with
    the smaller residual wins.
    """
    cam = np.array([camera_x, 0.0])
    pts = ray_points(ranges, half_length, half_width)
    if len(pts) < 2:
        return FaceEstimate(False)
    lm_dir = None
    if landmark_bearing_deg is not None:
        lb = math.radians(landmark_bearing_deg)
        lm_dir = np.array([math.cos(lb), math.sin(lb)])
    # every pair (i < j, in loop order) proposes a line; all pairs at once (vectorised)
    first, second = np.triu_indices(len(pts), 1)
    d = pts[second] - pts[first]
    norm = np.hypot(d[:, 0], d[:, 1])
    keep = norm >= 0.05
    first, d, norm = first[keep], d[keep], norm[keep]
    nrm = np.stack([-d[:, 1], d[:, 0]], axis=1) / norm[:, None]
    near = np.abs(np.einsum("pnk,pk->pn", pts[None, :, :] - pts[first][:, None, :], nrm)) < tol
    inl = _contiguous_runs(pts, near, nrm, first)
    count = inl.sum(axis=1)
    ok = count >= 2
    if lm_dir is not None:
        ok &= _rays_cross(cam, lm_dir, pts, inl, nrm, pts[first])
    cand = np.flatnonzero(ok)  # candidates, in the order a loop over the pairs finds them
    if len(cand) == 0:
        return FaceEstimate(False)
    # the most inliers, first found on ties (as a plain RANSAC would keep)
    best = int(cand[np.argmax(count[cand])])
    if table_half_width is not None and lm_dir is not None and count[best] >= 3:
        # the other face of a corner: at right angles (within 15 degrees)
        others = cand[(np.abs(nrm[cand] @ nrm[best]) < math.sin(math.radians(15)))
                      & (count[cand] >= 3)]
        if len(others):
            other = int(others[np.argmax(count[others])])
            f1 = _refit(pts[inl[best]], cam, lm_dir, setback, int(count[best]))
            f2 = _refit(pts[inl[other]], cam, lm_dir, setback, int(count[other]))
            r1 = _corner_residual(f1, f2, cam, lm_dir, setback, table_half_width)
            r2 = _corner_residual(f2, f1, cam, lm_dir, setback, table_half_width)
            return f2 if r2 < r1 else f1
    return _refit(pts[inl[best]], cam, lm_dir, setback, int(count[best]))


def _contiguous_runs(pts: np.ndarray, inliers: np.ndarray, nrm: np.ndarray,
                     seeds: np.ndarray) -> np.ndarray:
    """For each proposed line (row of ``inliers``, normal ``nrm``, through point ``seeds``):
    the inliers in one unbroken run with its seed point: a line through the table's face and
    a box that happens to stand in line with it are two runs, not one face.

    Neighbouring hits along the line may be apart by the rays' spacing (10 degrees) at their
    range, doubled for oblique incidence: a gap wider than 0.2 + 0.4 x range breaks the run.
    """
    tangent = np.stack([-nrm[:, 1], nrm[:, 0]], axis=1)
    along = tangent @ pts.T  # (lines, points)
    key = np.where(inliers, along, np.inf)  # inliers first, in order along the line
    order = np.argsort(key, axis=1)
    s_along = np.take_along_axis(along, order, axis=1)
    s_in = np.take_along_axis(inliers, order, axis=1)
    rng = np.hypot(pts[:, 0], pts[:, 1])[order]
    gap = np.diff(s_along, axis=1) > 0.2 + 0.4 * np.maximum(rng[:, 1:], rng[:, :-1])
    breaks = gap & s_in[:, 1:]  # only between two inliers (non-inliers sort last)
    run_id = np.concatenate([np.zeros((len(order), 1), int), np.cumsum(breaks, axis=1)], 1)
    mine = run_id[order == seeds[:, None]]
    members = s_in & (run_id == mine[:, None])
    out = np.zeros_like(inliers)
    np.put_along_axis(out, order, members, axis=1)
    return out


def _corner_residual(front: FaceEstimate, side: FaceEstimate, cam: np.ndarray,
                     lm_dir: np.ndarray, setback: float, half_width: float) -> float:
    """How badly "``front`` is the front face, ``side`` a side face" explains the bearing:
    the landmark placed ``setback`` behind ``front`` on the bearing line should stand
    ``half_width`` inside ``side``."""
    nf = np.array([math.cos(front.normal), math.sin(front.normal)])
    ns = np.array([math.cos(side.normal), math.sin(side.normal)])
    denom = float(lm_dir @ nf)
    if denom < 1e-6:
        return math.inf
    landmark = cam + lm_dir * ((front.distance + setback - float(cam @ nf)) / denom)
    return abs(float(landmark @ ns) - side.distance - half_width)


def _refit(sel: np.ndarray, cam: np.ndarray, lm_dir: np.ndarray | None, setback: float,
           count: int) -> FaceEstimate:
    """Total-least-squares line through ``sel``; the landmark's offset along it."""
    centre = sel.mean(axis=0)
    _, _, vt = np.linalg.svd(sel - centre)
    normal = np.array([-vt[0][1], vt[0][0]])
    dist = float(centre @ normal)
    if dist < 0:
        normal, dist = -normal, -dist
    offset = 0.0
    if lm_dir is not None:
        denom = float(lm_dir @ normal)
        if denom > 1e-6:
            hit = cam + lm_dir * ((dist + setback - float(cam @ normal)) / denom)
            offset = float(hit @ np.array([-normal[1], normal[0]]))
    return FaceEstimate(True, math.atan2(normal[1], normal[0]), dist, offset, count)


def _rays_cross(start: np.ndarray, direction: np.ndarray, pts: np.ndarray,
                inliers: np.ndarray, nrm: np.ndarray, origin: np.ndarray,
                slack: float = 0.15) -> np.ndarray:
    """For each line (normal ``nrm[k]`` through ``origin[k]``): whether the ray
    ``start + s * direction`` (s > 0) meets it within ``slack`` of the span of its inliers."""
    denom = nrm @ direction
    safe = np.where(np.abs(denom) < 1e-6, 1.0, denom)
    s = np.einsum("pk,pk->p", origin - start, nrm) / safe
    tangent = np.stack([-nrm[:, 1], nrm[:, 0]], axis=1)
    proj = tangent @ pts.T
    lo = np.where(inliers, proj, np.inf).min(axis=1)
    hi = np.where(inliers, proj, -np.inf).max(axis=1)
    h = np.einsum("pk,pk->p", start + direction * s[:, None], tangent)
    return (np.abs(denom) >= 1e-6) & (s > 0) & (lo - slack <= h) & (h <= hi + slack)


def dock_observation(world: World, percept: NavPercept) -> np.ndarray:
    """The 6-float dock observation (layout in the module docstring)."""
    g = world.robot.geometry
    lm, cam_x = percept.landmark, g.mast_x
    if percept.forward is not None and percept.forward.in_sight:
        lm, cam_x = percept.forward, g.forward_camera_x
    face = fit_face(percept.ranges, lm.bearing_deg if lm.in_sight else None,
                    g.base_length / 2, g.base_width / 2, camera_x=cam_x,
                    setback=world.landmark_setback, table_half_width=world.table.width / 2)
    bearing = math.radians(lm.bearing_deg) if lm.in_sight else 0.0
    bump = 1.0 if percept.bumper else 0.0
    if not face.found:
        return np.array([percept.ranges.max_range, 0.0, bearing, float(lm.in_sight), 0.0, bump],
                        dtype=np.float32)
    return np.array([face.distance - g.base_length / 2, face.normal, bearing, float(lm.in_sight),
                     face.landmark_offset, bump], dtype=np.float32)


# --------------------------------------------------------------------------- geometry (truth)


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
    return (abs(along) <= pos_tol and abs(lateral) <= pos_tol
            and abs(math.degrees(err)) <= yaw_tol_deg)
