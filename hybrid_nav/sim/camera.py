"""The robot's cameras: an omnidirectional panorama from the mast and a forward perspective view.

The panorama is equirectangular (default 256x64, bearings -180..180, elevations -40..40 degrees),
assembled from four 90-degree perspective faces rendered headless with TinyRenderer and one
precomputed remap. The robot's own links are hidden while its cameras render (they would block
the view and cost most of the render time). Both cameras can return the segmentation mask
(object id per pixel, -1 for background), the ground truth for perception tests.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TYPE_CHECKING

import cv2
import numpy as np
import pybullet as p

from hybrid_nav.perception.panorama import PanoramaModel, PinholeModel
from hybrid_nav.readings import DepthFrame, Frame

if TYPE_CHECKING:
    from hybrid_nav.sim.robot import Robot

# A tiny tilt keeps every view off exact axis alignment (TinyRenderer can hang otherwise).
_TILT = 1e-3
_NEAR, _FAR = 0.05, 25.0

OMNI_FACE_WIDTH = 72
"""Pixels across each of the panorama's four 90-degree faces: the one rendering setting shared
by the tasks and the tree (both build their omni camera through ``NavSensors``), so a policy sees
the same images in training and in the tree. Narrower faces render faster (Approach-v0 158 ->
232 steps/s at 52 px, 245 at 48, ``bench/bench_envs.py --face-width``) but cost perception
(``bench/bench_perception.py --face-width``; at 52 px recall 1.0 -> 0.96, median bearing error
0.08 -> 0.18 degrees, median range error 13 -> 16 %) and fail tests: 44 px a 2.8 degree error on
a face seam, 48 px a missed landmark among distractors, 52 px the plate-outline check
(``tests/perception/test_outline.py``). So 72 stays."""


def _decode_segmentation(seg: np.ndarray) -> np.ndarray:
    """Object ids from PyBullet's packed mask (obj = v & 0xFFFFFF); -1 stays background."""
    seg = np.asarray(seg, dtype=np.int64)
    out = np.where(seg < 0, -1, seg & 0xFFFFFF)
    return out.astype(np.int32)


def _render(
    client: int,
    eye: np.ndarray,
    forward: np.ndarray,
    up: np.ndarray,
    width: int,
    height: int,
    vfov_deg: float,
    segmentation: bool,
    proj: tuple[float, ...] | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    view = p.computeViewMatrix(eye.tolist(), (eye + forward).tolist(), up.tolist())
    if proj is None:
        proj = p.computeProjectionMatrixFOV(vfov_deg, width / height, _NEAR, _FAR)
    flags = (
        p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX if segmentation else p.ER_NO_SEGMENTATION_MASK
    )
    _, _, rgba, _, seg = p.getCameraImage(
        width,
        height,
        view,
        proj,
        shadow=0,
        renderer=p.ER_TINY_RENDERER,
        flags=flags,
        physicsClientId=client,
    )
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
    mask = _decode_segmentation(np.asarray(seg).reshape(height, width)) if segmentation else None
    return rgb, mask


class OmniCamera:
    """Equirectangular panorama from four faces; bearings follow :class:`PanoramaModel`."""

    def __init__(
        self, robot: Robot, model: PanoramaModel | None = None, face_width: int = OMNI_FACE_WIDTH
    ) -> None:
        self.robot = robot
        self.model = model or PanoramaModel()
        m = self.model
        self.face_w = face_width
        # Vertical half-FOV of a face so that the panorama's elevation range is covered even at
        # the faces' corners (azimuth 45 degrees off the face axis): tan(v) = tan(el) / cos(45).
        el = math.radians(max(abs(m.el_min_deg), abs(m.el_max_deg)))
        tan_v = math.tan(el) / math.cos(math.radians(45.0)) * 1.02
        self.face_h = int(math.ceil(face_width * tan_v))
        self.vfov_deg = math.degrees(2 * math.atan(tan_v))
        self._tan_v = tan_v
        self._rows_cache: dict[float, tuple[int, int]] = {}
        self._proj_cache: dict[int, tuple[float, ...]] = {}
        self._hide_rgba: dict[int, list[tuple[int, list[float]]]] = {}
        self._build_maps()

    def _build_maps(self) -> None:
        m = self.model
        u = np.arange(m.width) + 0.5
        v = np.arange(m.height) + 0.5
        bearing = np.radians(180.0 - u * 360.0 / m.width)
        elev = np.radians(m.el_max_deg - v * (m.el_max_deg - m.el_min_deg) / m.height)
        b, e = np.meshgrid(bearing, elev)
        # face k looks along bearing k*90 degrees (0 ahead, 1 left, 2 behind, 3 right)
        k = np.mod(np.round(b / (math.pi / 2)).astype(int), 4)
        local_b = b - k * (math.pi / 2)
        fx = np.cos(e) * np.cos(local_b)
        fy = np.cos(e) * np.sin(local_b)
        fz = np.sin(e)
        w, h = self.face_w, self.face_h
        col = (w / 2) * (1 - (fy / fx)) - 0.5  # tan(hfov/2) = 1
        row = (h / 2) * (1 - (fz / fx) / self._tan_v) - 0.5
        col = np.clip(col, 0, w - 1) + k * w
        row = np.clip(row, 0, h - 1)
        self.map_x = col.astype(np.float32)
        self.map_y = row.astype(np.float32)
        self.idx_x = np.clip(np.round(col), 0, 4 * w - 1).astype(np.intp)
        self.idx_y = np.clip(np.round(row), 0, h - 1).astype(np.intp)
        # the panorama columns each face fills (the face of a column depends on its bearing only)
        self._face_cols = [np.flatnonzero(k[0] == f) for f in range(4)]
        self._face_maps = [
            (np.ascontiguousarray(self.map_x[:, c]), np.ascontiguousarray(self.map_y[:, c]))
            for c in self._face_cols
        ]

    @staticmethod
    def face_of(bearing_deg: float) -> int:
        """The face whose 90-degree span holds ``bearing_deg`` (0 ahead, 1 left, 2 behind, 3
        right)."""
        return int(round(bearing_deg / 90.0)) % 4

    def faces_covering(self, lo_deg: float, hi_deg: float) -> tuple[int, ...]:
        """The faces needed to see every bearing in ``[lo_deg, hi_deg]`` (degrees, robot frame,
        ``lo <= hi``; wraps around)."""
        if hi_deg - lo_deg >= 270.0:
            return (0, 1, 2, 3)
        steps = np.append(np.arange(lo_deg, hi_deg, 5.0), hi_deg)
        return tuple(sorted({self.face_of(float(b)) for b in steps}))

    def render(
        self,
        segmentation: bool = False,
        faces: tuple[int, ...] | None = None,
        below_deg: float | None = None,
        hide: tuple[int, ...] = (),
    ) -> Frame:
        """Render the panorama from the mast (the robot hidden from its own view); black while
        the camera drops out (``robot.camera_blind``; the segmentation stays ground truth).

        ``faces``: render only these of the four faces (a region of interest); the panorama's
        other columns stay black and get no pixel noise. ``None`` renders all four.
        ``below_deg``: render only the panorama rows at elevations up to this (each face only
        from the row that holds it down, :meth:`rows_below`); the rows above stay black and
        get no pixel noise. ``hide``: bodies not drawn (alpha 0 while rendering, as the robot's
        own links), e.g. scenery that can never stand between the camera and what is sought.
        The pixels that are rendered are the full panorama's (``tests/sim/test_render_roi.py``).
        """
        robot = self.robot
        if faces is not None and len(set(faces)) == 4:
            faces = None
        if robot.camera_blind and not segmentation:
            return Frame(np.zeros((self.model.height, self.model.width, 3), np.uint8), faces=faces)
        if faces is not None or below_deg is not None or hide:
            return self._render_faces(
                tuple(sorted(set(faces if faces is not None else range(4)))),
                segmentation,
                below_deg,
                tuple(hide),
            )
        cam, _ = robot.link_pose(robot.omni_link)
        _, _, yaw = robot.pose()
        rgbs, segs = [], []
        robot.set_hidden(True)
        try:
            for k in range(4):
                a = yaw + k * math.pi / 2 + _TILT
                fwd = np.array([math.cos(a), math.sin(a), _TILT])
                rgb, seg = _render(
                    robot.client,
                    cam,
                    fwd,
                    np.array([0.0, 0.0, 1.0]),
                    self.face_w,
                    self.face_h,
                    self.vfov_deg,
                    segmentation,
                )
                rgbs.append(rgb)
                segs.append(seg)
        finally:
            robot.set_hidden(False)
        atlas = np.ascontiguousarray(np.concatenate(rgbs, axis=1))
        pano = cv2.remap(atlas, self.map_x, self.map_y, cv2.INTER_LINEAR)
        if robot.camera_blind:
            pano = np.zeros_like(pano)
        pano = robot.sensors.image_noise(pano)
        seg_pano = None
        if segmentation:
            seg_atlas = np.concatenate([s for s in segs if s is not None], axis=1)
            seg_pano = seg_atlas[self.idx_y, self.idx_x]
        return Frame(pano, seg_pano)

    def rows_below(self, below_deg: float | None) -> tuple[int, int]:
        """``(v0, r0)``: the first panorama row at or below elevation ``below_deg`` and the
        first face row its remap reads (bilinear: the row above the lowest sample), so that
        rendering face rows ``r0..`` fills panorama rows ``v0..`` exactly. ``None``: (0, 0)."""
        if below_deg is None:
            return 0, 0
        key = round(float(below_deg), 6)
        hit = self._rows_cache.get(key)
        if hit is None:
            m = self.model
            v0 = int(min(max(math.ceil(m.row_of_elevation(below_deg)), 0), m.height - 1))
            r0 = int(max(0, math.floor(float(self.map_y[v0:].min()))))
            hit = self._rows_cache[key] = (v0, r0)
        return hit

    def _render_faces(
        self,
        faces: tuple[int, ...],
        segmentation: bool,
        below_deg: float | None = None,
        hide: tuple[int, ...] = (),
    ) -> Frame:
        """:meth:`render` of some faces (and rows) only: each face rendered (from face row
        ``r0`` down: an off-centre frustum, the same pixels as the full face's rows), remapped
        into its own panorama columns (rows ``v0..``) and noised there, as the full panorama
        would be."""
        robot = self.robot
        cam, _ = robot.link_pose(robot.omni_link)
        _, _, yaw = robot.pose()
        w, h = self.face_w, self.face_h
        v0, r0 = self.rows_below(below_deg)
        proj = self._projection(r0)
        atlas = np.zeros((h, 4 * w, 3), np.uint8)
        seg_atlas = np.full((h, 4 * w), -1, np.int32) if segmentation else None
        robot.set_hidden(True)
        hidden = _hide_bodies(robot.client, hide, self._hide_rgba)
        try:
            for k in faces:
                a = yaw + k * math.pi / 2 + _TILT
                fwd = np.array([math.cos(a), math.sin(a), _TILT])
                rgb, seg = _render(
                    robot.client,
                    cam,
                    fwd,
                    np.array([0.0, 0.0, 1.0]),
                    w,
                    h - r0,
                    self.vfov_deg,
                    segmentation,
                    proj,
                )
                atlas[r0:, k * w : (k + 1) * w] = rgb
                if seg_atlas is not None and seg is not None:
                    seg_atlas[r0:, k * w : (k + 1) * w] = seg
        finally:
            _show_bodies(robot.client, hidden)
            robot.set_hidden(False)
        pano = np.zeros((self.model.height, self.model.width, 3), np.uint8)
        if not robot.camera_blind:
            if len(faces) == 4:  # one remap and one noise draw for the whole panorama
                pano[v0:] = robot.sensors.image_noise(
                    cv2.remap(atlas, self.map_x[v0:], self.map_y[v0:], cv2.INTER_LINEAR)
                )
            else:
                for k in faces:
                    mx, my = self._face_maps[k]
                    pano[v0:, self._face_cols[k]] = cv2.remap(
                        atlas, mx[v0:], my[v0:], cv2.INTER_LINEAR
                    )
                cols = (
                    self._face_cols[faces[0]]
                    if len(faces) == 1
                    else np.concatenate([self._face_cols[k] for k in faces])
                )
                pano[v0:, cols] = robot.sensors.image_noise(pano[v0:, cols])
        seg_pano = None
        if seg_atlas is not None:
            seg_pano = np.full((self.model.height, self.model.width), -1, np.int32)
            for k in faces:
                c = self._face_cols[k]
                seg_pano[v0:, c] = seg_atlas[self.idx_y[v0:, c], self.idx_x[v0:, c]]
        return Frame(pano, seg_pano, faces if len(faces) < 4 else None)

    def _projection(self, r0: int) -> tuple[float, ...] | None:
        """The projection of a face's rows ``r0..`` (``None``: the whole face, the default
        field-of-view projection): the full face's frustum with its top edge lowered to row
        ``r0``, so each pixel is the ray it is in the full face."""
        if r0 <= 0:
            return None
        proj = self._proj_cache.get(r0)
        if proj is None:
            w, h = self.face_w, self.face_h
            tv = math.tan(math.radians(self.vfov_deg / 2))
            th = tv * w / h  # computeProjectionMatrixFOV's aspect: w / h
            proj = p.computeProjectionMatrix(
                -_NEAR * th, _NEAR * th, -_NEAR * tv, _NEAR * tv * (1.0 - 2.0 * r0 / h), _NEAR, _FAR
            )
            self._proj_cache[r0] = proj
        return proj


Shape = tuple[int, int, list[float]]
"""A drawn link: ``(body, link, rgba)``."""


def _hide_bodies(
    client: int,
    entries: Iterable[int | Shape],
    cache: dict[int, list[tuple[int, list[float]]]] | None = None,
) -> list[Shape]:
    """Make ``entries`` invisible (alpha 0; TinyRenderer then skips them): a body id hides
    every link of the body (their colours read once into ``cache``; without one, on every
    call), a ``(body, link, rgba)`` entry that one link. Returns the hidden links for
    :func:`_show_bodies` to restore."""
    cache = {} if cache is None else cache
    hidden: list[Shape] = []
    for b in entries:
        if isinstance(b, tuple):
            hidden.append(b)
            continue
        if b not in cache:
            cache[b] = [
                (int(v[1]), list(v[7])) for v in p.getVisualShapeData(b, physicsClientId=client)
            ]
        hidden += [(b, link, rgba) for link, rgba in cache[b]]
    for body, link, rgba in hidden:
        p.changeVisualShape(body, link, rgbaColor=[*rgba[:3], 0.0], physicsClientId=client)
    return hidden


def _show_bodies(client: int, hidden: Iterable[Shape]) -> None:
    """Restore the colours of the links :func:`_hide_bodies` hid."""
    for body, link, rgba in hidden:
        p.changeVisualShape(body, link, rgbaColor=rgba, physicsClientId=client)


class ForwardCamera:
    """A perspective camera at the front of the base, pitched slightly down."""

    def __init__(
        self, robot: Robot, width: int = 160, height: int = 120, hfov_deg: float = 70.0
    ) -> None:
        self.robot = robot
        self.model = PinholeModel(width, height, hfov_deg)
        self.width, self.height = width, height
        tan_h = math.tan(math.radians(hfov_deg / 2))
        self.vfov_deg = math.degrees(2 * math.atan(tan_h * height / width))
        self._hide_rgba: dict[int, list[tuple[int, list[float]]]] = {}

    def render(
        self, segmentation: bool = False, hide: tuple[int, ...] = (), noise: bool = True
    ) -> Frame:
        """Render the forward view; black while the camera drops out (``robot.camera_blind``).
        ``hide``: bodies not drawn (as :meth:`OmniCamera.render`). ``noise=False``: without
        the camera's pixel noise (no draw from the sensors' generator: a view for display)."""
        robot = self.robot
        if robot.camera_blind and not segmentation:
            return Frame(np.zeros((self.height, self.width, 3), np.uint8))
        cam, _ = robot.link_pose(robot.forward_link)
        _, _, yaw = robot.pose()
        pitch = math.radians(robot.geometry.forward_camera_pitch_deg)
        a = yaw + _TILT
        fwd = np.array(
            [math.cos(a) * math.cos(pitch), math.sin(a) * math.cos(pitch), -math.sin(pitch) + _TILT]
        )
        up = np.array(
            [math.cos(a) * math.sin(pitch), math.sin(a) * math.sin(pitch), math.cos(pitch)]
        )
        robot.set_hidden(True)
        hidden = _hide_bodies(robot.client, tuple(hide), self._hide_rgba)
        try:
            rgb, seg = _render(
                robot.client, cam, fwd, up, self.width, self.height, self.vfov_deg, segmentation
            )
        finally:
            _show_bodies(robot.client, hidden)
            robot.set_hidden(False)
        if robot.camera_blind:
            rgb = np.zeros_like(rgb)
        return Frame(robot.sensors.image_noise(rgb) if noise else rgb, seg)


def pose_matrix(pos: object, quat: object) -> np.ndarray:
    """The 4x4 pose of a PyBullet position and quaternion (x, y, z, w)."""
    T = np.eye(4)
    T[:3, :3] = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
    T[:3, 3] = np.asarray(pos, dtype=float)
    return T


def render_top_view(client: int, arena_size: tuple[float, float], pixels: int = 480) -> np.ndarray:
    """A top-down image of the whole arena (robot visible), for ``hybrid-nav show``."""
    half = 0.5 * max(arena_size) + 0.3
    height = 12.0
    fov = math.degrees(2 * math.atan(half / height))
    eye = np.array([0.0, 0.0, height])
    view = p.computeViewMatrix(eye.tolist(), [0.0, 1e-3, 0.0], [0.0, 1.0, 0.0])
    proj = p.computeProjectionMatrixFOV(fov, 1.0, 1.0, 20.0)
    _, _, rgba, _, _ = p.getCameraImage(
        pixels,
        pixels,
        view,
        proj,
        shadow=0,
        renderer=p.ER_TINY_RENDERER,
        flags=p.ER_NO_SEGMENTATION_MASK,
        physicsClientId=client,
    )
    return np.asarray(rgba, dtype=np.uint8).reshape(pixels, pixels, 4)[:, :, :3]


class WristCamera:
    """An eye-in-hand depth camera on the Panda's hand, looking along the gripper's approach axis
    (the hand's z), offset ``offset_m`` along the hand's x so the fingers stay out of the view.

    The robot's links are hidden while it renders, as for the other cameras: the equivalent of
    a self-filter that removes the robot's own points from the depth image.
    """

    def __init__(
        self,
        robot: Robot,
        width: int = 160,
        height: int = 120,
        hfov_deg: float = 70.0,
        offset_m: float = 0.06,
    ) -> None:
        self.robot = robot
        self.width, self.height = width, height
        self.model = PinholeModel(width, height, hfov_deg)
        self.offset_m = offset_m

    def render(self) -> DepthFrame:
        robot = self.robot
        hp, hq = robot.link_pose(robot.hand_link)
        R_hand = pose_matrix(hp, hq)[:3, :3]
        eye = np.asarray(hp) + R_hand @ np.array([self.offset_m, 0.0, 0.0])
        fwd = R_hand[:, 2] + np.array([_TILT, _TILT, 0.0])
        fwd /= np.linalg.norm(fwd)
        up = R_hand[:, 0]
        W, H = self.width, self.height
        vfov = self.model.vfov_deg
        view = p.computeViewMatrix(eye.tolist(), (eye + fwd).tolist(), up.tolist())
        proj = p.computeProjectionMatrixFOV(vfov, W / H, _NEAR, _FAR)
        if robot.camera_blind:
            return DepthFrame(
                np.zeros((H, W, 3), np.uint8),
                np.full((H, W), np.inf),
                self.model.focal_px,
                np.eye(4),
            )
        robot.set_hidden(True)
        try:
            _, _, rgba, zbuf, _ = p.getCameraImage(
                W,
                H,
                view,
                proj,
                shadow=0,
                renderer=p.ER_TINY_RENDERER,
                flags=p.ER_NO_SEGMENTATION_MASK,
                physicsClientId=robot.client,
            )
        finally:
            robot.set_hidden(False)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(H, W, 4)[:, :, :3]
        zb = np.asarray(zbuf, dtype=float).reshape(H, W)
        depth = _FAR * _NEAR / (_FAR - (_FAR - _NEAR) * zb)  # OpenGL depth buffer -> metres
        # camera frame (OpenCV): x right = -left, y down = -up, z forward
        left = np.cross(up, fwd)
        left /= np.linalg.norm(left)
        R_wc = np.stack([-left, -np.cross(fwd, left), fwd], axis=1)
        bp, bq = robot.arm_base_pose()
        T_wb = pose_matrix(bp, bq)
        T_wc = np.eye(4)
        T_wc[:3, :3], T_wc[:3, 3] = R_wc, eye
        return DepthFrame(rgb, depth, self.model.focal_px, np.linalg.inv(T_wb) @ T_wc)


PAN_TILT_PX = (80, 60)
"""The pan/tilt camera's image (width, height): small, so rendering stays cheap."""


class PanTiltCamera:
    """The pan/tilt camera of :attr:`Robot.pan_tilt`: a perspective view from the platform's
    mount (``mount_x`` along the base, ``height_m`` above the floor), turned by the head's pan
    (about the vertical) and tilt (up positive). The robot's links are hidden while it renders."""

    def __init__(
        self, robot: Robot, width: int = PAN_TILT_PX[0], height: int = PAN_TILT_PX[1]
    ) -> None:
        if robot.pan_tilt is None:
            raise ValueError("the robot carries no pan/tilt camera (world.robot.camera)")
        self.robot = robot
        self.head = robot.pan_tilt
        self.width, self.height = width, height
        self.model = PinholeModel(width, height, self.head.platform.hfov_deg)
        self.vfov_deg = self.model.vfov_deg

    def eye(self) -> np.ndarray:
        """The camera's position in the world (its mount on the base)."""
        x, y, yaw = self.robot.pose()
        mx = self.head.platform.mount_x
        return np.array([x + mx * math.cos(yaw), y + mx * math.sin(yaw), self.head.height_m])

    def render(self, segmentation: bool = False) -> Frame:
        robot = self.robot
        if robot.camera_blind and not segmentation:
            return Frame(np.zeros((self.height, self.width, 3), np.uint8))
        _, _, yaw = robot.pose()
        pan_deg, tilt_deg = self.head.angles()
        a = yaw + math.radians(pan_deg) + _TILT
        t = math.radians(tilt_deg) + _TILT
        fwd = np.array([math.cos(a) * math.cos(t), math.sin(a) * math.cos(t), math.sin(t)])
        up = np.array([-math.cos(a) * math.sin(t), -math.sin(a) * math.sin(t), math.cos(t)])
        robot.set_hidden(True)
        try:
            rgb, seg = _render(
                robot.client,
                self.eye(),
                fwd,
                up,
                self.width,
                self.height,
                self.vfov_deg,
                segmentation,
            )
        finally:
            robot.set_hidden(False)
        if robot.camera_blind:
            rgb = np.zeros_like(rgb)
        return Frame(robot.sensors.image_noise(rgb), seg)
