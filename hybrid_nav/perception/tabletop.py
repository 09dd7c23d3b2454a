"""What the wrist depth camera sees on the table: the table plane, the can and other objects.

Pure numpy/OpenCV (no simulator): a depth image, the camera's intrinsics and its pose in the
arm base frame in; a :class:`TabletopScene` out, in the arm base frame.

1. Back-project every pixel: ``p_cam = depth * ((u + 0.5 - W/2) / f, (v + 0.5 - H/2) / f, 1)``
   and move it into the arm base frame with ``T_base_cam``.
2. The table plane is the most populated 1 cm height bin of points that face up (the view is
   from above), refined to the median height of the points within ``plane_tolerance_m``.
3. Points more than ``min_object_height_m`` above the plane, binned on a 1 cm grid, give
   objects as connected components (segmentation by shape: height and footprint).
4. The can is the component whose footprint and height match a can (radius 3 cm, height
   12 cm) best; its centre is the centre of its top disc (the points near its top), which the
   camera sees whole from above. A component whose top is a disc is an upright cylinder; other
   components are obstacles covered by upright boxes,
   one per occupied 3 cm cell, each from the table plane up to the highest point seen in it:
   what the camera cannot see below a top face is assumed full, unless the depth image
   shows it free: a box's column is sampled every ``carve_step_m`` below its top, and a sample
   that a pixel's ray passed on its way to something farther (depth beyond the sample) is free
   space (the view under a canopy, an overhang or a shelf). Each box keeps the part from its top
   down to its first free sample (and, below a free gap, whatever unseen part rests on the
   table).
5. The table itself: the plane's points' extent (its front edge is where they stop towards
   the robot); behind the far edge of the view it is assumed to go on (``table_beyond_m``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from pydantic import Field

from hybrid_nav.config import Config


@dataclass
class Box:
    """An upright oriented box in the arm base frame: centre, size (x, y, z) and yaw (rad);
    with ``shape == "cylinder"`` an upright cylinder of diameter ``size[0]``."""

    centre: np.ndarray
    size: np.ndarray
    yaw: float = 0.0
    shape: str = "box"
    group: int = -1
    """The object (connected component) the box covers part of; -1 for none."""


@dataclass
class TabletopScene:
    table_z: float | None
    """Height of the table top in the arm base frame (None: no table seen)."""
    can: np.ndarray | None
    """The can's centre (x, y, z) in the arm base frame, None when no can was found."""
    can_points: int = 0
    table: Box | None = None
    obstacles: list[Box] = field(default_factory=list)


class TabletopConfig(Config):
    can_radius_m: float = Field(
        0.03, description="The can's radius (m) a cylinder is compared with."
    )
    can_height_m: float = Field(
        0.12, description="The can's height (m) a cylinder is compared with."
    )
    plane_tolerance_m: float = Field(
        0.006, description="Points within this of the table plane are on it (m)."
    )
    min_object_height_m: float = Field(
        0.012, description="Points more than this above the plane belong to objects (m)."
    )
    cell_m: float = Field(
        0.01, description="Grid cell (m) on which object points are binned into components."
    )
    max_range_m: float = Field(
        2.0, description="Depth beyond this (m) is dropped before back-projection."
    )
    can_height_tolerance_m: float = Field(
        0.03, description="Largest height difference (m) of a cylinder from the can's."
    )
    can_radius_tolerance_m: float = Field(
        0.015, description="Largest radius difference (m) of a cylinder from the can's."
    )
    top_band_m: float = Field(
        0.01, description="Points within this of a component's highest point form its top face."
    )
    box_cell_m: float = Field(
        0.015, description="Obstacles are covered by one box per occupied cell of this size."
    )
    min_disc_fill: float = Field(
        0.72,
        description="A top face is a disc when its convex hull covers this much of its enclosing "
        "circle.",
    )
    circle_tolerance_m: float = Field(
        0.004,
        description="...and every point of the component lies inside that circle, give or take "
        "this.",
    )
    max_cylinder_radius_m: float = Field(
        0.1, description="A top face wider than this radius (m) is no cylinder."
    )
    grow_m: float = Field(
        0.008, description="Obstacle boxes are this much larger than their points' footprint."
    )
    table_beyond_m: float = Field(
        0.6, description="How far the table is assumed to go on past what the camera saw."
    )
    carve_step_m: float = Field(
        0.02, description="Free-space carving: the height step of the samples in a box's column."
    )
    carve_tolerance_m: float = Field(
        0.015,
        description="...a sample is free when the pixel's depth is beyond it by at least this.",
    )


def back_project(
    depth: np.ndarray, focal_px: float, T_base_cam: np.ndarray, max_range: float
) -> np.ndarray:
    """Every valid pixel of ``depth`` as a point (N x 3) in the arm base frame."""
    h, w = depth.shape
    u, v = np.meshgrid(np.arange(w) + 0.5 - w / 2, np.arange(h) + 0.5 - h / 2)
    ok = np.isfinite(depth) & (depth > 0) & (depth < max_range)
    z = depth[ok]
    pts = np.stack([u[ok] / focal_px * z, v[ok] / focal_px * z, z], axis=1)
    return pts @ T_base_cam[:3, :3].T + T_base_cam[:3, 3]


def perceive_tabletop(
    depth: np.ndarray, focal_px: float, T_base_cam: np.ndarray, cfg: TabletopConfig | None = None
) -> TabletopScene:
    """The scene on the table as seen in one depth image (see the module docstring)."""
    cfg = cfg or TabletopConfig()
    pts = back_project(depth, focal_px, T_base_cam, cfg.max_range_m)
    if len(pts) < 50:
        return TabletopScene(None, None)
    # 2. the table plane: the most populated height bin, refined
    z = pts[:, 2]
    bins = np.floor(z / 0.01).astype(int)
    vals, counts = np.unique(bins, return_counts=True)
    z0 = (vals[np.argmax(counts)] + 0.5) * 0.01
    on_plane = np.abs(z - z0) < 0.01
    table_z = float(np.median(z[on_plane]))
    on_plane = np.abs(z - table_z) < cfg.plane_tolerance_m
    plane = pts[on_plane]
    table = _table_box(plane, table_z, cfg)
    # 3. objects above the plane, as connected components on a grid
    above = pts[z > table_z + cfg.min_object_height_m]
    if table is not None and len(above):  # only what stands on the table (not the floor)
        lo = table.centre[:2] - table.size[:2] / 2 - 0.02
        above = above[np.all(above[:, :2] >= lo, axis=1)]
    comps = _components(above, cfg.cell_m)
    # 4. the can: the component that looks most like one (height and top-disc radius)
    scores = [_can_score(c, table_z, cfg) for c in comps]
    k = int(np.argmin(scores)) if comps and min(scores) < np.inf else -1
    can, n_can = None, 0
    if k >= 0:
        top = _top(comps[k], cfg)
        cx, cy = top[:, :2].mean(axis=0)
        can, n_can = np.array([cx, cy, table_z + cfg.can_height_m / 2]), len(comps[k])
    obstacles = []
    for i, c in enumerate(comps):
        if i != k:
            for b in _shapes_of(c, table_z, cfg):
                b.group = i
                obstacles.append(b)
    obstacles = [
        piece for b in obstacles for piece in _carve(b, depth, focal_px, T_base_cam, table_z, cfg)
    ]
    return TabletopScene(table_z, can, n_can, table, obstacles)


def _carve(
    box: Box,
    depth: np.ndarray,
    focal_px: float,
    T_base_cam: np.ndarray,
    table_z: float,
    cfg: TabletopConfig,
) -> list[Box]:
    """The parts of an upright box's column not seen free (see the module docstring, step 4).

    Samples the column's centre line and its four corners every ``carve_step_m`` below the
    top; a height is free when every sample at it projects into the image with a depth beyond
    it by ``carve_tolerance_m`` (the ray passed through). Cylinders (solid objects with a disc
    top) are kept whole."""
    if box.shape != "box":
        return [box]
    top = float(box.centre[2] + box.size[2] / 2)
    heights = np.arange(top - cfg.carve_step_m, table_z + 0.5 * cfg.carve_step_m, -cfg.carve_step_m)
    if len(heights) == 0:
        return [box]
    hx, hy = box.size[0] / 2, box.size[1] / 2
    offs = np.array([[0, 0], [-hx, -hy], [-hx, hy], [hx, -hy], [hx, hy]])
    pts = np.array(
        [[box.centre[0] + dx, box.centre[1] + dy, z] for z in heights for dx, dy in offs]
    )
    T_cam_base = np.linalg.inv(T_base_cam)
    pc = pts @ T_cam_base[:3, :3].T + T_cam_base[:3, 3]
    h, w = depth.shape
    free = np.zeros(len(pts), dtype=bool)
    ahead = pc[:, 2] > 1e-3
    u = np.floor(focal_px * pc[ahead, 0] / pc[ahead, 2] + w / 2).astype(int)
    v = np.floor(focal_px * pc[ahead, 1] / pc[ahead, 2] + h / 2).astype(int)
    inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    idx = np.flatnonzero(ahead)[inside]
    d = depth[v[inside], u[inside]]
    free[idx] = np.isfinite(d) & (d > pc[idx, 2] + cfg.carve_tolerance_m)
    free_at = np.asarray(free.reshape(len(heights), len(offs)).all(axis=1))
    if not free_at.any():
        return [box]
    first = int(np.argmax(free_at))  # heights go down from the top
    pieces = [(heights[first] + cfg.carve_step_m / 2, top)]
    below = np.flatnonzero(~free_at[first:]) + first
    if len(below):  # unseen again lower down: it may rest on the table
        pieces.append((table_z, heights[below[0]] + cfg.carve_step_m / 2))
    return [
        Box(
            np.array([box.centre[0], box.centre[1], (z0 + z1) / 2]),
            np.array([box.size[0], box.size[1], z1 - z0]),
            box.yaw,
            group=box.group,
        )
        for z0, z1 in pieces
        if z1 - z0 > 1e-3
    ]


def _top(comp: np.ndarray, cfg: TabletopConfig) -> np.ndarray:
    return comp[comp[:, 2] > comp[:, 2].max() - cfg.top_band_m]


def _can_score(comp: np.ndarray, table_z: float, cfg: TabletopConfig) -> float:
    """How far a component is from a can's height and top radius (inf: not a can)."""
    top = _top(comp, cfg)
    centre = top[:, :2].mean(axis=0)
    radius = float(np.percentile(np.linalg.norm(top[:, :2] - centre, axis=1), 95))
    dh = abs(float(comp[:, 2].max()) - table_z - cfg.can_height_m)
    dr = abs(radius - cfg.can_radius_m)
    if dh > cfg.can_height_tolerance_m or dr > cfg.can_radius_tolerance_m:
        return np.inf
    return dh / cfg.can_height_tolerance_m + dr / cfg.can_radius_tolerance_m


def _components(points: np.ndarray, cell: float) -> list[np.ndarray]:
    """Connected components (8-neighbour) of the points' occupied grid cells."""
    if len(points) == 0:
        return []
    ij = np.floor(points[:, :2] / cell).astype(int)
    lo = ij.min(axis=0)
    ij -= lo
    grid = np.zeros(ij.max(axis=0) + 1, dtype=np.uint8)
    grid[ij[:, 0], ij[:, 1]] = 1
    n, labels = cv2.connectedComponents(grid, connectivity=8)
    lab = labels[ij[:, 0], ij[:, 1]]
    return [points[lab == k] for k in range(1, n) if np.count_nonzero(lab == k) >= 5]


def _shapes_of(comp: np.ndarray, table_z: float, cfg: TabletopConfig) -> list[Box]:
    """A component whose top face is a disc (its convex hull fills its smallest enclosing
    circle: a square fills 2/pi of it) is one upright cylinder; anything else is covered by
    boxes (:func:`_boxes_of`)."""
    top = _top(comp, cfg)
    if len(top) >= 12:
        xy = top[:, :2].astype(np.float32)
        (a, b), r = cv2.minEnclosingCircle(xy)
        fill = cv2.contourArea(cv2.convexHull(xy)) / (np.pi * r * r) if r > 0 else 0.0
        inside = np.hypot(comp[:, 0] - a, comp[:, 1] - b) <= r + cfg.circle_tolerance_m
        if r < cfg.max_cylinder_radius_m and fill > cfg.min_disc_fill and np.all(inside):
            z = float(comp[:, 2].max())
            d = 2 * r + cfg.grow_m
            return [
                Box(
                    np.array([a, b, (z + table_z) / 2]),
                    np.array([d, d, z - table_z]),
                    shape="cylinder",
                )
            ]
    return _boxes_of(comp, table_z, cfg)


def _boxes_of(comp: np.ndarray, table_z: float, cfg: TabletopConfig) -> list[Box]:
    """Upright boxes covering a component: one per occupied ``box_cell_m`` cell, each the
    extent of its points grown by ``grow_m``, from the table plane up to its highest point
    (so two objects side by side stay two shapes, not one box over the free space between)."""
    ij = np.floor(comp[:, :2] / cfg.box_cell_m).astype(int)
    cells, inverse = np.unique(ij, axis=0, return_inverse=True)
    boxes = []
    for k in range(len(cells)):
        pts = comp[inverse.ravel() == k]
        lo = pts[:, :2].min(axis=0) - cfg.grow_m / 2
        hi = pts[:, :2].max(axis=0) + cfg.grow_m / 2
        z = float(pts[:, 2].max())
        boxes.append(
            Box(np.array([*(lo + hi) / 2, (z + table_z) / 2]), np.array([*(hi - lo), z - table_z]))
        )
    return boxes


def _table_box(plane: np.ndarray, table_z: float, cfg: TabletopConfig) -> Box | None:
    """The table top's slab: from where its points start (its front edge) to past the view."""
    if len(plane) < 50:
        return None
    x0 = float(np.percentile(plane[:, 0], 1))
    x1 = float(plane[:, 0].max()) + cfg.table_beyond_m
    y0 = float(plane[:, 1].min()) - cfg.table_beyond_m
    y1 = float(plane[:, 1].max()) + cfg.table_beyond_m
    thick = 0.05
    return Box(
        np.array([(x0 + x1) / 2, (y0 + y1) / 2, table_z - thick / 2]),
        np.array([x1 - x0, y1 - y0, thick]),
    )


def refine_can(
    depth: np.ndarray,
    focal_px: float,
    T_base_cam: np.ndarray,
    can: np.ndarray,
    table_z: float,
    cfg: TabletopConfig | None = None,
    window_m: float = 0.06,
) -> tuple[np.ndarray | None, int]:
    """A second, close look at the can (from the pre-grasp pose, along the approach): fit a
    circle of the can's known radius to the xy of the surface points near the first estimate
    ``can`` (Gauss-Newton on ``|p - c| - r``). Returns the refined centre (None when too few
    points) and the number of points used."""
    cfg = cfg or TabletopConfig()
    pts = back_project(depth, focal_px, T_base_cam, cfg.max_range_m)
    near = (
        (np.linalg.norm(pts[:, :2] - can[:2], axis=1) < window_m)
        & (pts[:, 2] > table_z + cfg.min_object_height_m)
        & (pts[:, 2] < table_z + cfg.can_height_m + cfg.top_band_m)
    )
    xy = pts[near, :2]
    if len(xy) < 30:
        return None, len(xy)
    c = can[:2].astype(float).copy()
    for _ in range(10):
        d = xy - c
        dist = np.maximum(np.linalg.norm(d, axis=1), 1e-9)
        resid = dist - cfg.can_radius_m
        J = -d / dist[:, None]
        step, *_ = np.linalg.lstsq(J, -resid, rcond=None)
        c += step
        if np.linalg.norm(step) < 1e-5:
            break
    return np.array([c[0], c[1], can[2]]), len(xy)
