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
from hybrid_nav.sim.camera import ForwardCamera, OmniCamera
from hybrid_nav.sim.robot import BumperContact, RangeReading
from hybrid_nav.sim.world import TABLE_RGBA, World

APPROACH_OBS_DIM = 6 + 19 + 1
DOCK_OBS_DIM = 6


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

    def __init__(self, world: World, ground_truth: bool = False) -> None:
        self.world = world
        self.ground_truth = ground_truth
        self.last_omni_frame = None
        self.last_forward_frame = None
        self.omni = OmniCamera(world.robot)
        self.forward = ForwardCamera(world.robot)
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

    def sense(self, keep_image: bool = False, forward: bool = False) -> NavPercept:
        """Render and detect (omni camera, and the forward camera when ``forward``), cast the
        range rays and read the bumper."""
        w = self.world
        frame = self.omni.render(segmentation=self.ground_truth)
        self.last_omni_frame = frame
        if self.ground_truth:
            landmark = self._ground_truth_landmark(frame.segmentation)
        else:
            landmark = self.detector.detect(frame.rgb)
        pano = frame.rgb if keep_image else None
        fwd = self.forward_landmark() if forward else None
        return NavPercept(landmark, w.robot.ranges(), w.robot.bumper_contacts(), w.time, pano,
                          fwd)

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

    def forward_landmark(self) -> LandmarkObservation:
        frame = self.forward.render()
        self.last_forward_frame = frame
        return self.forward_detector.detect(frame.rgb)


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
    within ``tol`` of it in one unbroken run (:func:`_contiguous_run`); lines crossed by the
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
    candidates: list[tuple[int, np.ndarray, np.ndarray]] = []  # (inliers, mask, normal)
    for i in range(len(pts)):
        for j in range(i + 1, len(pts)):
            d = pts[j] - pts[i]
            norm = float(np.hypot(*d))
            if norm < 0.05:
                continue
            nrm = np.array([-d[1], d[0]]) / norm
            inl = _contiguous_run(pts, np.abs((pts - pts[i]) @ nrm) < tol, nrm, i)
            count = int(inl.sum())
            if count < 2:
                continue
            if lm_dir is not None and not _ray_crosses(cam, lm_dir, pts[inl], nrm, pts[i]):
                continue
            candidates.append((count, inl, nrm))
    if not candidates:
        return FaceEstimate(False)
    # the most inliers, first found on ties (as a plain RANSAC would keep)
    best = max(candidates, key=lambda c: c[0])
    if table_half_width is not None and lm_dir is not None and best[0] >= 3:
        # the other face of a corner: at right angles (within 15 degrees)
        others = [c for c in candidates
                  if abs(float(c[2] @ best[2])) < math.sin(math.radians(15)) and c[0] >= 3]
        if others:
            other = max(others, key=lambda c: c[0])
            f1 = _refit(pts[best[1]], cam, lm_dir, setback, best[0])
            f2 = _refit(pts[other[1]], cam, lm_dir, setback, other[0])
            r1 = _corner_residual(f1, f2, cam, lm_dir, setback, table_half_width)
            r2 = _corner_residual(f2, f1, cam, lm_dir, setback, table_half_width)
            return f2 if r2 < r1 else f1
    return _refit(pts[best[1]], cam, lm_dir, setback, best[0])


def _contiguous_run(pts: np.ndarray, inliers: np.ndarray, nrm: np.ndarray,
                    seed: int) -> np.ndarray:
    """The inliers in one unbroken run with point ``seed``: a line through the table's face and
    a box that happens to stand in line with it are two runs, not one face.

    Neighbouring hits along the line may be apart by the rays' spacing (10 degrees) at their
    range, doubled for oblique incidence: a gap wider than 0.2 + 0.4 x range breaks the run.
    """
    idx = np.flatnonzero(inliers)
    tangent = np.array([-nrm[1], nrm[0]])
    order = idx[np.argsort(pts[idx] @ tangent)]
    along = pts[order] @ tangent
    ranges = np.hypot(pts[order, 0], pts[order, 1])
    breaks = np.diff(along) > 0.2 + 0.4 * np.maximum(ranges[1:], ranges[:-1])
    run_id = np.concatenate([[0], np.cumsum(breaks)])
    mine = run_id[int(np.flatnonzero(order == seed)[0])]
    out = np.zeros_like(inliers)
    out[order[run_id == mine]] = True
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


def _ray_crosses(start: np.ndarray, direction: np.ndarray, pts: np.ndarray, nrm: np.ndarray,
                 origin: np.ndarray, slack: float = 0.15) -> bool:
    """Whether the ray ``start + s * direction`` (s > 0) meets the line through ``origin`` with
    normal ``nrm`` within ``slack`` of the span of ``pts``."""
    denom = float(direction @ nrm)
    if abs(denom) < 1e-6:
        return False
    s = float((origin - start) @ nrm) / denom
    if s <= 0:
        return False
    tangent = np.array([-nrm[1], nrm[0]])
    proj = pts @ tangent
    h = float((start + direction * s) @ tangent)
    return proj.min() - slack <= h <= proj.max() + slack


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
