"""ArUco marker pose estimation (pure numpy + cv2): the cube's pose for the Push task.

Seed 003 §5.5 measures the object's pose on the real robot with a Kinect v2 colour image and an
ArUco marker, after a chessboard intrinsic calibration and an eye-on-base hand-eye calibration.
Here the camera model is the calibrated pinhole ``K`` and the camera's pose in the world
``(R_wc, t_wc)``; the marker's four corners found by ``cv2.aruco.ArucoDetector`` go through
``cv2.solvePnP`` (IPPE_SQUARE) to the marker's pose in the camera frame, then to the world.
The marker lies on a face of a cube, so the cube's centre is half an edge behind the marker
along the marker's normal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

DICTIONARY = cv2.aruco.DICT_4X4_50
MARKER_FRACTION = 0.75
"""Black marker edge as a fraction of the cube face (the rest is the white quiet zone); the
texture is drawn to match by :func:`hybrid_nav.sim.pushing.marker_texture`."""


@dataclass
class CameraModel:
    """Pinhole intrinsics ``K`` and the camera frame (OpenCV axes) in the world."""

    K: np.ndarray
    R_wc: np.ndarray
    t_wc: np.ndarray


@dataclass
class MarkerPose:
    """A detected marker: the cube's centre and orientation in the world, and the corners."""

    position: np.ndarray
    quaternion: np.ndarray
    """(x, y, z, w), of the marker frame (z out of the face, x along its first edge)."""
    corners: np.ndarray


def quat_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of a rotation matrix (Shepperd's method)."""
    t = np.trace(R)
    if t > 0:
        s = 2.0 * np.sqrt(t + 1.0)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0, 0.0, 0.0, (R[k, j] - R[j, k]) / s]
        q[i] = s / 4
        q[j] = (R[j, i] + R[i, j]) / s
        q[k] = (R[k, i] + R[i, k]) / s
    quat = np.asarray(q, dtype=float)
    return quat / np.linalg.norm(quat)


class ArucoCubeEstimator:
    """Find marker ``marker_id`` in an RGB image and return the cube's pose in the world."""

    def __init__(
        self,
        camera: CameraModel,
        marker_id: int,
        cube_size: float,
        top_height: float | None = None,
        upright: bool = False,
    ) -> None:
        self.camera, self.marker_id, self.cube_size = camera, marker_id, cube_size
        self.top_height = top_height
        self.upright = upright
        """Assume the cube stands upright on the table (``top_height`` given): a marker counts
        only as the top face (normal within 18 degrees of up) or as a side face (normal within
        12 degrees of horizontal), taking the IPPE solution that fits (its PnP centre, a few
        pixels of marker deep, must also be within ``plane_tol`` of that face's plane); its
        centre is the ray through the marker's centre met with that plane, the cube's centre
        half an edge behind it, and the orientation is the cube's yaw (mod 90 degrees, as all
        faces wear the same marker), the same whichever face is seen. Without it, seen at a
        slant, a side face's IPPE pose can come out facing up (the square's two-fold
        ambiguity) and put the cube an edge off (measured in Push: p95 40 mm), and the
        quaternion jumps between face frames."""
        self.plane_tol = 0.035
        """World height of the cube's top face when it lies on the table (the calibrated table
        plane plus one edge), or None. When given, a marker facing up is located by
        intersecting the ray through its centre with that plane (a few pixels of marker give a
        poor PnP depth, the plane gives it exactly); PnP still gives the orientation."""
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        self.detector = cv2.aruco.ArucoDetector(
            cv2.aruco.getPredefinedDictionary(DICTIONARY), params
        )
        h = cube_size * MARKER_FRACTION / 2
        # Marker corners in the marker frame, in ArUco's order (top-left, clockwise).
        self.object_points = np.array(
            [[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]], dtype=np.float64
        )

    def estimate(self, rgb: np.ndarray) -> MarkerPose | None:
        """The cube's pose from the marker facing the camera best, or None when not seen."""
        gray = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2GRAY)
        corners, ids, _ = self.detector.detectMarkers(gray)
        if ids is None:
            return None
        best: MarkerPose | None = None
        best_score = 0.0
        for c, i in zip(corners, ids.ravel(), strict=True):
            if int(i) != self.marker_id:
                continue
            pts = c.reshape(4, 2).astype(np.float64)
            area = abs(cv2.contourArea(pts.astype(np.float32)))
            # IPPE gives both poses of a small planar square (they differ by a flip of the
            # normal); with a known table plane prefer the one facing up when it fits as well.
            n_sol, rvecs, tvecs, errs = cv2.solvePnPGeneric(
                self.object_points, pts, self.camera.K, None, flags=cv2.SOLVEPNP_IPPE_SQUARE
            )
            if not n_sol:
                continue
            cands: list[tuple[float, np.ndarray, np.ndarray]] = []
            for rvec, tvec, err in zip(rvecs, tvecs, np.ravel(errs), strict=True):
                R_cm, _ = cv2.Rodrigues(rvec)
                R_wm = self.camera.R_wc @ R_cm
                p_wm = self.camera.R_wc @ tvec.ravel() + self.camera.t_wc
                cands.append((float(err), R_wm, p_wm))
            err0, R_wm, p_wm = cands[0]
            if self.upright:
                pose = self._upright_pose(cands, pts)
                if pose is not None:
                    score = area * (4.0 if pose[2] else 1.0)
                    if score > best_score:
                        best = MarkerPose(pose[0], pose[1], pts)
                        best_score = score
                continue
            if self.top_height is not None:
                for err1, R, pw in cands[1:]:
                    if R[2, 2] > R_wm[2, 2] and err1 < 2.0 * err0 + 0.5:
                        R_wm, p_wm = R, pw
            up = R_wm[2, 2]
            if self.top_height is not None and up > 0.8:
                p_wm = self._on_plane(_diagonal_crossing(pts), self.top_height)
            centre = p_wm - R_wm[:, 2] * (self.cube_size / 2)
            score = area * (4.0 if up > 0.8 else 1.0)  # prefer the top face
            if score > best_score:
                best = MarkerPose(centre, quat_from_matrix(R_wm), pts)
                best_score = score
        return best

    def _upright_pose(
        self, cands: list, pts: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, bool] | None:
        """(centre, yaw quaternion, is top face) from the first IPPE solution that fits an
        upright cube on the table (see ``upright``), or None."""
        assert self.top_height is not None
        h = self.cube_size / 2
        err0 = cands[0][0]
        for err, R, pw in cands:
            if err > 2.0 * err0 + 0.5:
                continue
            n = R[:, 2]
            if n[2] > 0.95 and abs(pw[2] - self.top_height) < self.plane_tol:
                centre = self._on_plane(_diagonal_crossing(pts), self.top_height)
                centre[2] -= h
                yaw, top = math.atan2(R[1, 0], R[0, 0]), True
            elif abs(n[2]) < 0.2 and abs(pw[2] - (self.top_height - h)) < self.plane_tol:
                nh = n[:2] / np.linalg.norm(n[:2])
                centre = self._on_plane(_diagonal_crossing(pts), self.top_height - h)
                centre[:2] -= nh * h
                yaw, top = math.atan2(nh[1], nh[0]), False
            else:
                continue
            yaw = (yaw + math.pi / 4) % (math.pi / 2) - math.pi / 4
            return centre, np.array([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]), top
        return None

    def _on_plane(self, uv: np.ndarray, z: float) -> np.ndarray:
        """Where the camera ray through pixel ``uv`` meets the horizontal plane at height z."""
        c = self.camera
        ray = c.R_wc @ np.linalg.solve(c.K, np.array([uv[0], uv[1], 1.0]))
        s = (z - c.t_wc[2]) / ray[2]
        return c.t_wc + s * ray


def _diagonal_crossing(pts: np.ndarray) -> np.ndarray:
    """The image of a square's centre: where its two diagonals cross (projective-exact)."""
    p0, p1, p2, p3 = pts
    a = np.cross(np.append(p0, 1.0), np.append(p2, 1.0))
    b = np.cross(np.append(p1, 1.0), np.append(p3, 1.0))
    x = np.cross(a, b)
    return x[:2] / x[2]
