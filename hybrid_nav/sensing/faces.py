"""Face fitting: the table's front face as the robot's range rays see it.

:func:`fit_face` fits the face (RANSAC over the rays' hit points, refined by SVD) into a
:class:`FaceEstimate` in the robot frame (x ahead, y left, metres, radians). Pure numpy: it reads
a range reading (bearings, distances, reach) and the base's half size, nothing of the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from hybrid_nav.readings import RangeReading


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
        edge = np.minimum(
            np.where(c > 1e-6, (half_length + 0.005) / c, np.inf),
            np.where(s > 1e-6, (half_width + 0.005) / s, np.inf),
        )
    r = ranges.distances + edge
    pts = np.stack([r * np.cos(b), r * np.sin(b)], axis=1)
    return pts[hit]


def fit_face(
    ranges: RangeReading,
    landmark_bearing_deg: float | None,
    half_length: float,
    half_width: float,
    camera_x: float = 0.0,
    setback: float = 0.0,
    tol: float = 0.03,
    table_half_width: float | None = None,
) -> FaceEstimate:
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
        others = cand[
            (np.abs(nrm[cand] @ nrm[best]) < math.sin(math.radians(15))) & (count[cand] >= 3)
        ]
        if len(others):
            other = int(others[np.argmax(count[others])])
            f1 = _refit(pts[inl[best]], cam, lm_dir, setback, int(count[best]))
            f2 = _refit(pts[inl[other]], cam, lm_dir, setback, int(count[other]))
            r1 = _corner_residual(f1, f2, cam, lm_dir, setback, table_half_width)
            r2 = _corner_residual(f2, f1, cam, lm_dir, setback, table_half_width)
            return f2 if r2 < r1 else f1
    return _refit(pts[inl[best]], cam, lm_dir, setback, int(count[best]))


def _contiguous_runs(
    pts: np.ndarray, inliers: np.ndarray, nrm: np.ndarray, seeds: np.ndarray
) -> np.ndarray:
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


def _corner_residual(
    front: FaceEstimate,
    side: FaceEstimate,
    cam: np.ndarray,
    lm_dir: np.ndarray,
    setback: float,
    half_width: float,
) -> float:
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


def _refit(
    sel: np.ndarray, cam: np.ndarray, lm_dir: np.ndarray | None, setback: float, count: int
) -> FaceEstimate:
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


def _rays_cross(
    start: np.ndarray,
    direction: np.ndarray,
    pts: np.ndarray,
    inliers: np.ndarray,
    nrm: np.ndarray,
    origin: np.ndarray,
    slack: float = 0.15,
) -> np.ndarray:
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
    crosses: np.ndarray = (np.abs(denom) >= 1e-6) & (s > 0) & (lo - slack <= h) & (h <= hi + slack)
    return crosses
