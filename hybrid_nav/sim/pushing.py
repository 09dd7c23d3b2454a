"""PyBullet pieces of the seed-003 Push set-up: a 4 cm cube wearing an ArUco marker and a fixed
camera above the table (the thesis's Kinect v2, eye-on-base, calibrated).

The marker texture is a PNG written at run time (``cv2.aruco.generateImageMarker`` through
:func:`marker_texture`) into a cache folder, then loaded as a
PyBullet texture. The camera returns RGB only; the pose of the cube is recovered from the image by
:mod:`hybrid_nav.perception.aruco`. :meth:`MarkedCube.pose_oracle` is ground truth, for scoring
and figures only.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pybullet as p

from hybrid_nav.fileio import atomic_write_bytes, atomic_write_text
from hybrid_nav.sim.camera import Shape, _hide_bodies, _show_bodies

CUBE_SIZE = 0.04
"""Edge of the pushed cube (m), seed 003 §5.5."""
CUBE_MASS = 0.1
MARKER_FRACTION = 0.75
"""Black marker edge over cube edge (kept equal to ``perception.aruco.MARKER_FRACTION``)."""
_TILT = 1e-3  # keep views off exact axis alignment (TinyRenderer can hang otherwise)


def marker_texture(marker_id: int, pixels: int = 256) -> bytes:
    """PNG bytes of marker ``marker_id`` centred on a white square (a cube-face texture)."""
    inner = int(round(pixels * MARKER_FRACTION))
    marker = cv2.aruco.generateImageMarker(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), marker_id, inner
    )
    img = np.full((pixels, pixels), 255, np.uint8)
    o = (pixels - inner) // 2
    img[o : o + inner, o : o + inner] = marker
    ok, buf = cv2.imencode(".png", cv2.cvtColor(img, cv2.COLOR_GRAY2RGB))
    if not ok:
        raise RuntimeError("could not encode the marker texture")
    return buf.tobytes()


def _cache_dir() -> Path:
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(tempfile.gettempdir(), "hybrid_nav")
    path = Path(root) / "hybrid_nav" / "textures"
    path.mkdir(parents=True, exist_ok=True)
    return path


def _cube_obj(size: float) -> Path:
    """A cube mesh whose six faces each map the whole texture (u, v in 0..1), as an OBJ file
    (PyBullet's built-in box maps only part of a texture onto each face)."""
    path = _cache_dir() / f"cube_{size:.4f}.obj"
    if path.exists():
        return path
    h = size / 2
    faces = [  # outward normal, then two in-face axes (u, v) so that u x v = normal
        ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
        ((0, 0, -1), (-1, 0, 0), (0, 1, 0)),
        ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
        ((-1, 0, 0), (0, -1, 0), (0, 0, 1)),
        ((0, 1, 0), (-1, 0, 0), (0, 0, 1)),
        ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
    ]
    lines = ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1"]
    fl = []
    for k, (n, u, v) in enumerate(faces):
        nv, uv, vv = (np.asarray(a, float) for a in (n, u, v))
        for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            c = h * (nv + du * uv + dv * vv)
            lines.append(f"v {c[0]:.6f} {c[1]:.6f} {c[2]:.6f}")
        lines.append(f"vn {n[0]:.0f} {n[1]:.0f} {n[2]:.0f}")
        b = 4 * k
        fl.append(f"f {b + 1}/1/{k + 1} {b + 2}/2/{k + 1} {b + 3}/3/{k + 1}")
        fl.append(f"f {b + 1}/1/{k + 1} {b + 3}/3/{k + 1} {b + 4}/4/{k + 1}")
    atomic_write_text(path, "\n".join(lines + fl) + "\n")
    return path


class MarkedCube:
    """A dynamic cube whose every face shows ArUco marker ``marker_id`` (white-bordered)."""

    def __init__(
        self, client: int, marker_id: int = 7, size: float = CUBE_SIZE, mass: float = CUBE_MASS
    ) -> None:
        self.client, self.size, self.marker_id = client, size, marker_id
        half = [size / 2] * 3
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
        vis = p.createVisualShape(
            p.GEOM_MESH,
            fileName=str(_cube_obj(size)),
            rgbaColor=[1, 1, 1, 1],
            physicsClientId=client,
        )
        self.body = p.createMultiBody(
            mass, col, vis, basePosition=[0, 0, -1], physicsClientId=client
        )
        p.changeDynamics(
            self.body,
            -1,
            lateralFriction=0.5,
            spinningFriction=0.001,
            rollingFriction=0.0,
            physicsClientId=client,
        )
        png = _cache_dir() / f"aruco_4x4_50_id{marker_id}.png"
        if not png.exists():
            atomic_write_bytes(png, marker_texture(marker_id))
        tex = p.loadTexture(str(png), physicsClientId=client)
        p.changeVisualShape(
            self.body, -1, textureUniqueId=tex, rgbaColor=[1, 1, 1, 1], physicsClientId=client
        )

    def place(self, pos: np.ndarray, yaw: float) -> None:
        p.resetBasePositionAndOrientation(
            self.body,
            [float(v) for v in pos],
            p.getQuaternionFromEuler([0, 0, yaw]),
            physicsClientId=self.client,
        )
        p.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)

    def pose_oracle(self) -> tuple[np.ndarray, np.ndarray]:
        """Ground-truth world position and quaternion (x, y, z, w): scoring and figures only."""
        pos, quat = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        return np.array(pos), np.array(quat)


@dataclass
class FixedCamera:
    """A calibrated camera fixed in the world (eye-on-base): pinhole, TinyRenderer, RGB."""

    client: int
    eye: np.ndarray
    target: np.ndarray
    width: int = 320
    height: int = 240
    vfov_deg: float = 45.0
    near: float = 0.05
    far: float = 5.0
    cull: bool = False
    """Leave the links wholly outside the view frustum out of the draw (:meth:`render`)."""

    def __post_init__(self) -> None:
        self._shapes: list[Shape] | None = None
        self.eye = np.asarray(self.eye, dtype=float)
        self.target = np.asarray(self.target, dtype=float) + np.array([_TILT, _TILT, 0.0])
        fwd = self.target - self.eye
        fwd /= np.linalg.norm(fwd)
        up0 = np.array([1.0, 0.0, 0.0]) if abs(fwd[2]) > 0.9 else np.array([0.0, 0.0, 1.0])
        right = np.cross(fwd, up0)
        right /= np.linalg.norm(right)
        self.up = np.cross(right, fwd)
        self._view = p.computeViewMatrix(self.eye.tolist(), self.target.tolist(), self.up.tolist())
        self._proj = p.computeProjectionMatrixFOV(
            self.vfov_deg, self.width / self.height, self.near, self.far
        )
        # Camera frame (OpenCV: x right, y down, z forward) expressed in the world.
        R_wc = np.column_stack([right, -self.up, fwd])
        fy = (self.height / 2) / math.tan(math.radians(self.vfov_deg) / 2)
        # Principal point half a pixel up-left of the centre: pixel (i, j) samples the ray
        # through its centre, which OpenCV calls (i, j) (measured: 1 px less bias).
        cx, cy = self.width / 2 - 0.5, self.height / 2 - 0.5
        K = np.array([[fy, 0.0, cx], [0.0, fy, cy], [0, 0, 1.0]])
        self.K, self.R_wc, self.t_wc = K, R_wc, self.eye.copy()
        """Intrinsics and extrinsics (OpenCV camera axes in the world), what the thesis's
        chessboard and hand-eye calibration give (here exact, from the renderer's matrices)."""

    def _visual_shapes(self) -> list[Shape]:
        """Every (body, link, rgba) drawn in the world (read once, when first rendering)."""
        c = self.client
        shapes = []
        for i in range(p.getNumBodies(physicsClientId=c)):
            body = p.getBodyUniqueId(i, physicsClientId=c)
            for v in p.getVisualShapeData(body, physicsClientId=c):
                if v[7][3] > 0:
                    shapes.append((body, int(v[1]), list(v[7])))
        return shapes

    def outside_view(self, lo: np.ndarray, hi: np.ndarray, margin: float = 0.02) -> bool:
        """Whether the box [lo, hi] (world, grown by ``margin``) lies wholly outside the view
        frustum: all 8 corners beyond one of its planes (near, far, the four image edges)."""
        corners = np.array(
            [
                [x, y, z]
                for x in (lo[0] - margin, hi[0] + margin)
                for y in (lo[1] - margin, hi[1] + margin)
                for z in (lo[2] - margin, hi[2] + margin)
            ]
        )
        pc = (corners - self.t_wc) @ self.R_wc  # camera frame (x right, y down, z forward)
        x, y, z = pc[:, 0], pc[:, 1], pc[:, 2]
        f, cx, cy = self.K[0, 0], self.K[0, 2], self.K[1, 2]
        planes = (
            z < self.near,
            z > self.far,
            x < z * (-0.5 - cx) / f,
            x > z * (self.width - 0.5 - cx) / f,
            y < z * (-0.5 - cy) / f,
            y > z * (self.height - 0.5 - cy) / f,
        )
        return any(bool(np.all(pl)) for pl in planes)

    def render(self) -> np.ndarray:
        """The RGB image. With ``cull``, every link whose bounding box lies wholly outside the
        view frustum is left out of the draw (TinyRenderer transforms every vertex of the world,
        in view or not: the Panda's meshes and the 7 m floor cost most of a frame). A shape out
        of the frustum contributes no pixel, so the image is the same (checked in the tests)."""
        c = self.client
        culled: list[Shape] = []
        if self.cull:
            if self._shapes is None:
                self._shapes = self._visual_shapes()
            for body, link, rgba in self._shapes:
                lo, hi = p.getAABB(body, link, physicsClientId=c)
                if self.outside_view(np.asarray(lo), np.asarray(hi)):
                    culled.append((body, link, rgba))
        hidden = _hide_bodies(c, culled)
        try:
            _, _, rgba_img, _, _ = p.getCameraImage(
                self.width,
                self.height,
                self._view,
                self._proj,
                shadow=0,
                renderer=p.ER_TINY_RENDERER,
                flags=p.ER_NO_SEGMENTATION_MASK,
                physicsClientId=c,
            )
        finally:
            _show_bodies(c, hidden)
        return np.asarray(rgba_img, dtype=np.uint8).reshape(self.height, self.width, 4)[:, :, :3]
