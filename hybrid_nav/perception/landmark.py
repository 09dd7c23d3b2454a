"""Colour-landmark detection: HSV threshold -> morphology -> blob -> Canny outline -> observation.

The pipeline follows the lecture:

1. ``cv2.cvtColor`` RGB -> HSV and ``cv2.inRange`` with a hue window around the target hue
   (handling the red wrap-around at hue 0/180) plus saturation / value minimums.
2. Optional opening (removes speckles; off by default so 2 px wide landmarks survive) and a
   closing (fills holes / specular gaps); a panorama is padded with wrap-around at the seam.
3. ``cv2.connectedComponentsWithStats``; the landmark is the largest blob with
   ``area >= min_area_px`` whose outline is the plate's (:meth:`LandmarkDetector.plate_like`:
   four straight sides, top and bottom edges at the plate's heights, standing on the table or
   its bottom edge hidden by something in front; one standing comes first), so a sphere,
   cylinder or box of the landmark's own colour on the floor is not taken for it. When none
   is, the failing blobs are cut along the image's own Canny edges (a plate merged with a
   same-colour thing overlapping it) and a part standing on the table is the landmark.
   For a 360 degree panorama, blobs touching the left and right image borders are merged (an object
   straddling bearing +/-180 is one object) and the bearing is a circular mean over the blob's
   pixels.
4. ``cv2.Canny`` on the cleaned mask gives the outline image; the observation's ``outline`` is the
   largest external contour of the chosen blob.

Range estimate (horizontal distance, metres). Two cues are available:

* *elevation cue*: the blob centre sits at ``landmark_centre_z_m`` while the camera is at
  ``camera_z_m``, so ``range = (camera_z - centre_z) / tan(-elevation)``. It uses the sub-pixel
  centroid and is therefore precise at mid / long range, but degenerates when the elevation is
  near 0 (far away or camera at landmark height) and is biased when the blob is clipped by the
  top / bottom image border.
* *size cue*: a vertical landmark of height ``H`` spanning elevations ``e_bot..e_top`` is at
  ``range = H / (tan(e_top) - tan(e_bot))``. It works at any elevation but is quantised to whole
  pixel rows (a 4 px tall blob has ~25 % error).

The detector uses the elevation cue when ``|elevation| > 3 deg``, its sign agrees with the camera /
landmark height difference and the blob does not touch the top or bottom image border; otherwise
it falls back to the size cue.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np
from pydantic import Field, field_validator

from hybrid_nav.config import Config
from hybrid_nav.perception.colours import resolve_colour, rgb_to_hsv_target
from hybrid_nav.perception.panorama import PanoramaModel, PinholeModel, wrap_deg

CameraModel = PanoramaModel | PinholeModel

_MIN_ELEVATION_CUE_DEG = 3.0
_DEFAULT_NOISE = 2.0
"""Pixel noise std (8-bit levels) the support test allows for in an image reported noiseless
(below ``noise_floor``): the default camera's."""
_HIDDEN = "hidden"
""":meth:`LandmarkDetector._judge`'s verdict for a plate whose bottom edge is hidden."""
_SPLIT_MIN_PX = 30
"""A blob this large (pixels) that fails the outline test is cut along the image's edges
(:meth:`LandmarkDetector._split`): it may be the plate merged with a thing of its colour."""
_COVER_ROWS = 4
"""Support test: the least number of rows below a blob whose mean colour decides whether
something in front hides the plate's bottom edge."""
_OWN_CHROMA_TOL = 0.1
"""Support test: a window within this chromaticity of the landmark's colour is the blob's own
shaded continuation (a sphere's or cylinder's dark underside), not something in front."""
_SMOOTH_NOISE_GAIN = 0.375
"""Noise std left by the 3 x 3 binomial filter ``[1, 2, 1] / 4`` (both ways) over white noise,
relative to the input's: ``sqrt(sum of the squared weights)``."""


def _percentile_int(values: np.ndarray, q: float) -> int:
    """``int(np.percentile(values, q))`` (linear interpolation) for a small 1-d array, without
    numpy's general machinery (a tenth of the cost)."""
    s = np.sort(values)
    pos = q / 100.0 * (s.size - 1)
    lo = int(pos)
    hi = min(lo + 1, s.size - 1)
    return int(s[lo] + (s[hi] - s[lo]) * (pos - lo))


def estimate_noise(rgb: np.ndarray) -> float:
    """The std (8-bit levels) of an image's pixel noise, estimated from the image alone.

    A rendered image is piecewise smooth, so the horizontal second difference ``d = 2 x[u] -
    x[u-1] - x[u+1]`` of the sum ``x`` of the three channels is noise (std ``sqrt(18) sigma``
    for independent channels) except at edges. Its first quartile of ``|d|`` (``0.3186`` std
    for a Gaussian) is read rather than the median: it ignores edges even where they are half
    the pixels (a region-of-interest render, mostly objects' outlines on black). Only every
    other row is read, and pixels next to one whose green is within 2 levels of 0 or 255
    (clipped noise, or the black unrendered part of such a render and its blended border) are
    left out. Returns 0 when fewer than 64 pixels are usable.

    Args:
        rgb: ``H x W x 3`` (or 4) uint8 image.
    Returns:
        The estimated noise std in 8-bit levels.
    """
    sub = rgb[::2, :, :3]  # every other row: half the cost, plenty of pixels
    usable = cv2.erode(
        cv2.inRange(np.ascontiguousarray(sub[:, :, 1]), 3, 252),
        np.ones((3, 3), np.uint8),
        borderType=cv2.BORDER_CONSTANT,
        borderValue=0,
    )
    x = sub.astype(np.int16).sum(axis=2)
    d = np.abs(2 * x[:, 1:-1] - x[:, :-2] - x[:, 2:])[usable[:, 1:-1] > 0]
    if d.size < 64:
        return 0.0
    q = float(np.partition(d, d.size // 4)[d.size // 4])
    return q / (0.3186 * math.sqrt(18.0))


class DetectorConfig(Config):
    """Tuning of :class:`LandmarkDetector`.

    ``colour`` is the landmark's rgb in ``0..1`` (a colour name or list is resolved on init).
    ``hue_tol`` is in OpenCV hue units (``0..180``). Kernel sizes ``0`` or ``1`` disable the step.
    """

    colour: tuple[float, float, float] = Field(
        description="The landmark's rgb in 0..1 (a colour name or list is resolved)."
    )
    hue_tol: float = Field(
        12, description="Colour threshold: hue tolerance either side (OpenCV hue units, 0..180)."
    )
    sat_min: int = Field(110, description="Colour threshold: least saturation (0..255).")
    val_min: int = Field(50, description="Colour threshold: least value (0..255).")
    open_kernel: int = Field(1, description="Morphological opening kernel size (0 or 1: none).")
    close_kernel: int = Field(3, description="Morphological closing kernel size (0 or 1: none).")
    min_area_px: int = Field(3, description="Smallest blob area (pixels) that can be the landmark.")
    canny_low: int = Field(50, description="Canny edge detector's lower threshold.")
    canny_high: int = Field(150, description="Canny edge detector's upper threshold.")
    min_fill: float = Field(
        0.82,
        description="Outline test: smallest fraction of its fitted quadrilateral a plate's hull "
        "fills.",
    )
    shape_min_px: int = Field(
        5,
        description="Outline test: blobs smaller than this (either way) are too small to show "
        "corners.",
    )
    shape_min_px_noisy: int = Field(
        8,
        description="Outline test: as shape_min_px in an image with pixel noise (above "
        "noise_floor), whose smoothing and opening round a small blob's corners.",
    )
    min_edge_ratio: float = Field(
        0.6,
        description="Outline test: smallest ratio of the ranges the top and bottom edges imply "
        "(panorama).",
    )
    edge_tolerance_rows: float = Field(
        0.5, description="Outline test: pixel quantisation allowed on the edges' rows."
    )
    support_rgb: tuple[float, float, float] | None = Field(
        None,
        description="Outline test: colour (0..1) of the table the plate stands on (None: not "
        "checked).",
    )
    min_support: float = Field(
        0.25,
        description="Outline test: smallest fraction of the columns below the plate (those not "
        "hidden at the bottom edge) with the table's colour.",
    )
    support_tol: float = Field(
        0.012,
        description="Outline test: largest chromaticity difference (r, g, b over their sum) from "
        "the table's.",
    )
    min_size_ratio: float = Field(
        0.5,
        description="Outline test: smallest blob height, as a fraction of a plate's at the blob's "
        "own range (panorama; ``edge_tolerance_rows`` of quantisation allowed on each "
        "edge).",
    )
    edge_heights: bool = Field(
        True,
        description="Outline test: check the top and bottom edges' heights (off for synthetic "
        "images whose rectangles are painted at arbitrary rows).",
    )
    landmark_height_m: float = Field(
        0.4, description="The plate's height (m), for the range from its apparent size."
    )
    landmark_centre_z_m: float = Field(
        0.65, description="Height (m) of the plate's centre above the floor."
    )
    camera_z_m: float = Field(1.0, description="Height (m) of the camera above the floor.")
    # noise and occlusion (issue 22)
    denoise_above: float = Field(
        6.5,
        description="Pixel noise std (8-bit levels, estimated from each image by estimate_noise) "
        "above which the image is smoothed (3 x 3 binomial) before thresholding.",
    )
    support_rows: int = Field(
        4,
        description="Support test: how many pixel rows below the plate's bottom edge are averaged.",
    )
    # below something standing on the table in front of the plate (the can, clutter) the table
    # top shows again, where below a thing standing on the floor only floor does
    support_depth: int = Field(
        8,
        description="Support test: the table is also sought in windows starting up to this many "
        "rows (or the plate's height in rows, if more; half that when noisy) lower.",
    )
    support_skip: int = Field(
        2,
        description="Support test: rows just below the bottom edge not read (they blend the "
        "plate's colour with the table's).",
    )
    # the default camera's 2 levels need neither, and a region-of-interest render (fewer flat
    # pixels to estimate from) then decides as the full panorama does
    noise_floor: float = Field(
        4.0,
        description="Estimated pixel noise std below which an image counts as noiseless (no "
        "opening of the mask, no noise allowance in the support test).",
    )
    floor_tol: float = Field(
        0.005,
        description="Support test: largest chromaticity difference from grey of the floor and "
        "walls.",
    )
    min_hidden: float = Field(
        0.5,
        description="Support test: smallest fraction of the bottom edge's columns hidden by "
        "something in front for a plate not seen standing on the table.",
    )
    support_noise_k: float = Field(
        0.4,
        description="Support test: the chromaticity tolerance grows by this many times the noise "
        "left in a column's mean colour over its brightness (per channel).",
    )

    @field_validator("colour", mode="before")
    @classmethod
    def _resolve_colour(cls, value: Any) -> tuple[float, float, float]:
        return resolve_colour(value)


@dataclass
class LandmarkObservation:
    """What the detector reports about the landmark in one image.

    Angles are degrees in the robot frame (bearing: left positive; elevation: up positive).
    ``apparent_size`` is the fraction of image pixels covered by the blob, ``outline`` an
    ``N x 2`` int32 array of contour points ``(x=col, y=row)``, ``bbox_px`` ``(x, y, w, h)``
    (for a blob straddling the panorama seam ``x + w`` exceeds the image width).
    """

    in_sight: bool
    bearing_deg: float
    elevation_deg: float
    apparent_size: float
    width_deg: float
    height_deg: float
    range_m: float
    centroid_px: tuple[float, float]
    bbox_px: tuple[int, int, int, int]
    outline: np.ndarray = field(repr=False)
    pixels: int

    def as_vector(self) -> np.ndarray:
        """Fixed-size float32 feature vector for learned controllers.

        ``[in_sight, sin(bearing), cos(bearing), elevation / 90, clip(apparent_size * 100, 0, 1),
        range / 10 (0 if nan)]``; all zeros when the landmark is not in sight (so that no fake
        "straight ahead" bearing is reported).
        """
        if not self.in_sight:
            return np.zeros(6, dtype=np.float32)
        b = math.radians(self.bearing_deg)
        rng = 0.0 if math.isnan(self.range_m) else self.range_m / 10.0
        return np.array(
            [
                1.0,
                math.sin(b),
                math.cos(b),
                self.elevation_deg / 90.0,
                min(max(self.apparent_size * 100.0, 0.0), 1.0),
                rng,
            ],
            dtype=np.float32,
        )

    @staticmethod
    def not_seen() -> LandmarkObservation:
        """Observation for an image without the landmark."""
        return LandmarkObservation(
            in_sight=False,
            bearing_deg=0.0,
            elevation_deg=0.0,
            apparent_size=0.0,
            width_deg=0.0,
            height_deg=0.0,
            range_m=float("nan"),
            centroid_px=(float("nan"), float("nan")),
            bbox_px=(0, 0, 0, 0),
            outline=np.zeros((0, 2), dtype=np.int32),
            pixels=0,
        )


@dataclass
class DetectionStages:
    """Intermediate images of the pipeline (for figures / debugging)."""

    mask: np.ndarray
    edges: np.ndarray
    observation: LandmarkObservation


class LandmarkDetector:
    """Detects one colour landmark in an RGB image taken with ``camera``."""

    def __init__(self, config: DetectorConfig, camera: CameraModel) -> None:
        self.config = config
        self.camera = camera
        self._panorama = isinstance(camera, PanoramaModel)
        hue, _, _ = rgb_to_hsv_target(config.colour)
        self.target_hue = hue
        self._ranges = self._hue_ranges(hue, float(config.hue_tol))
        self._open = self._kernel(config.open_kernel)
        self._close = self._kernel(config.close_kernel)
        self._open2 = np.ones((2, 2), np.uint8)
        w, h = camera.width, camera.height
        if self._panorama:
            cols = np.radians([camera.bearing_of_column(u) for u in range(w)])
            self._col_sin = np.sin(cols)
            self._col_cos = np.cos(cols)
        # 16-bit labels are ~2x faster; 8-connected blobs number at most ceil(w/2)*ceil(h/2).
        self._ltype = cv2.CV_16U if ((w + 1) // 2) * ((h + 1) // 2) < 65535 else cv2.CV_32S
        self._n_pixels = float(w * h)
        sup = np.asarray(
            config.support_rgb if config.support_rgb is not None else (1, 1, 1), dtype=np.float32
        )
        self._support_chroma = sup / float(sup.sum())
        own = np.asarray(config.colour, dtype=np.float32)
        self._own_chroma = own / max(float(own.sum()), 1e-6)

    # ------------------------------------------------------------------ set-up helpers
    def _hue_ranges(self, hue: float, tol: float) -> list[tuple[np.ndarray, np.ndarray]]:
        sat, val = int(self.config.sat_min), int(self.config.val_min)
        lo, hi = math.ceil(hue - tol), math.floor(hue + tol)
        spans: list[tuple[int, int]]
        if hi - lo >= 179:
            spans = [(0, 179)]
        elif lo < 0:
            spans = [(0, hi), (180 + lo, 179)]
        elif hi > 179:
            spans = [(lo, 179), (0, hi - 180)]
        else:
            spans = [(lo, hi)]
        return [
            (np.array([a, sat, val], np.uint8), np.array([b, 255, 255], np.uint8))
            for a, b in spans
            if a <= b
        ]

    @staticmethod
    def _kernel(size: int) -> np.ndarray | None:
        if size <= 1:
            return None
        return cv2.getStructuringElement(cv2.MORPH_RECT, (int(size), int(size)))

    # ------------------------------------------------------------------ pipeline
    def _prepare(self, rgb: np.ndarray) -> np.ndarray:
        if rgb.ndim != 3 or rgb.shape[2] not in (3, 4):
            raise ValueError(f"expected an HxWx3 RGB image, got shape {rgb.shape}")
        if rgb.shape[0] != self.camera.height or rgb.shape[1] != self.camera.width:
            raise ValueError(
                f"image is {rgb.shape[1]}x{rgb.shape[0]} but the camera model is "
                f"{self.camera.width}x{self.camera.height}"
            )
        if rgb.dtype != np.uint8:
            raise TypeError(f"expected a uint8 image, got {rgb.dtype}")
        if rgb.shape[2] == 4:
            rgb = rgb[..., :3]
        return np.ascontiguousarray(rgb)

    def denoise(self, rgb: np.ndarray) -> tuple[np.ndarray, float]:
        """``(image, noise)``: ``rgb`` (RGB, uint8), smoothed by the 3 x 3 binomial filter when
        its estimated pixel noise (:func:`estimate_noise`) exceeds ``denoise_above``, and the
        std of the noise left in it (8-bit levels; 0 below ``noise_floor``).

        The binomial filter (``cv2.GaussianBlur`` 3 x 3) rather than a median: a pixel on a
        blob's edge keeps three quarters of its own colour, so a strip 2 px wide keeps its
        hue and saturation (a median filter erodes its ends), and a pixel outside keeps a
        quarter of the blob's, too little saturation to join it."""
        rgb = self._prepare(rgb)
        sigma = estimate_noise(rgb)
        if sigma < self.config.noise_floor:
            return rgb, 0.0
        if sigma > self.config.denoise_above:
            return cv2.GaussianBlur(rgb, (3, 3), 0), sigma * _SMOOTH_NOISE_GAIN
        return rgb, sigma

    def threshold(self, rgb: np.ndarray) -> np.ndarray:
        """Cleaned binary mask (uint8 0/255) of pixels with the landmark's colour (after
        :meth:`denoise`)."""
        clean, noise = self.denoise(rgb)
        return self._mask(clean, noise > 0.0)

    def _mask(self, rgb: np.ndarray, noisy: bool = False) -> np.ndarray:
        """The colour mask of a :meth:`denoise`-d image; ``noisy`` (its noise is above
        ``noise_floor``): also opened with a 2 x 2 square after the closing, which removes the
        single pixels and one-pixel spurs that noise pushes over the thresholds and keeps any
        part at least 2 px wide both ways (the thinnest landmark the detector must see)."""
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
        mask = None
        for lo, hi in self._ranges:
            m = cv2.inRange(hsv, lo, hi)
            mask = m if mask is None else cv2.bitwise_or(mask, m)
        if mask is None:
            mask = np.zeros(hsv.shape[:2], np.uint8)
        if self._open is not None:
            mask = self._morph(mask, cv2.MORPH_OPEN, self._open, cv2.BORDER_REPLICATE)
        if self._close is not None:
            mask = self._morph(mask, cv2.MORPH_CLOSE, self._close, cv2.BORDER_CONSTANT)
        if noisy:  # after the closing, so that a hole noise made does not erode its rim
            mask = self._open_2x2(mask)
        return mask

    def _open_2x2(self, mask: np.ndarray) -> np.ndarray:
        """Opening with a 2 x 2 square: the union of the 2 x 2 squares that fit in ``mask``
        (an even kernel needs mirrored anchors for the erosion and the dilation, else OpenCV
        shifts the result by a pixel). Padded as :meth:`_morph` pads an opening."""
        side = cv2.BORDER_WRAP if self._panorama else cv2.BORDER_REPLICATE
        padded = cv2.copyMakeBorder(mask, 1, 1, 0, 0, cv2.BORDER_REPLICATE)
        padded = cv2.copyMakeBorder(padded, 0, 0, 1, 1, side)
        k = self._open2
        out = cv2.dilate(cv2.erode(padded, k, anchor=(0, 0)), k, anchor=(1, 1))
        return np.ascontiguousarray(out[1:-1, 1:-1])

    def _morph(self, mask: np.ndarray, op: int, kernel: np.ndarray, border: int) -> np.ndarray:
        """Morphology with explicit padding.

        OpenCV's default borders make a closing grow blobs that are one pixel from the image edge
        onto the edge. We pad instead: across the 360 degree seam of a panorama with wrap-around
        (the image is periodic there), elsewhere with zeros for a closing (never invent pixels)
        and replicated pixels for an opening (objects cut by the frame are not eroded away).
        """
        p = kernel.shape[0]
        side = cv2.BORDER_WRAP if self._panorama else border
        padded = cv2.copyMakeBorder(mask, p, p, 0, 0, border, value=0)
        padded = cv2.copyMakeBorder(padded, 0, 0, p, p, side, value=0)
        out = cv2.morphologyEx(padded, op, kernel)
        return np.ascontiguousarray(out[p:-p, p:-p])

    def detect(self, rgb: np.ndarray) -> LandmarkObservation:
        """Detect the landmark in ``rgb`` (uint8 HxWx3, RGBA accepted)."""
        clean, noise = self.denoise(rgb)
        return self._observe(self._mask(clean, noise > 0.0), clean, noise)

    def detect_stages(self, rgb: np.ndarray) -> DetectionStages:
        """Like :meth:`detect` but also returns the cleaned mask and its Canny outline image."""
        clean, noise = self.denoise(rgb)
        mask = self._mask(clean, noise > 0.0)
        edges = cv2.Canny(mask, self.config.canny_low, self.config.canny_high)
        return DetectionStages(
            mask=mask, edges=edges, observation=self._observe(mask, clean, noise)
        )

    def _seam_groups(self, labels: np.ndarray, n: int) -> list[list[int]]:
        """Groups (>= 2 labels) of components joined across the 360 degree seam (8-connected)."""
        left, right = labels[:, 0], labels[:, -1]
        if not (left.any() and right.any()):
            return []
        pairs: set[tuple[int, int]] = set()
        for lft, rgt in ((left, right), (left[:-1], right[1:]), (left[1:], right[:-1])):
            both = (lft > 0) & (rgt > 0)
            if both.any():
                pairs.update(zip(lft[both].tolist(), rgt[both].tolist(), strict=True))
        if not pairs:
            return []
        parent: dict[int, int] = {}

        def find(a: int) -> int:
            parent.setdefault(a, a)
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            return a

        for a, b in pairs:
            ra, rb = find(a), find(b)
            if ra != rb:
                parent[rb] = ra
        groups: dict[int, list[int]] = {}
        for lab in list(parent):
            groups.setdefault(find(lab), []).append(lab)
        return [sorted(g) for g in groups.values() if len(g) > 1]

    def _groups(self, mask: np.ndarray) -> tuple[list[tuple[int, list[int]]], Any]:
        """The mask's blobs (seam-joined in a panorama) as ``(area, labels)``, largest first."""
        n, labels, stats, centroids = cv2.connectedComponentsWithStats(
            mask, connectivity=8, ltype=self._ltype
        )
        if n <= 1:
            return [], None
        areas = stats[:, cv2.CC_STAT_AREA]
        merged = self._seam_groups(labels, n) if self._panorama else []
        joined = {lab for g in merged for lab in g}
        groups = [(int(areas[g].sum()), g) for g in merged]
        groups += [(int(areas[lab]), [lab]) for lab in range(1, n) if lab not in joined]
        groups = [g for g in groups if g[0] >= self.config.min_area_px]
        groups.sort(key=lambda g: (-g[0], g[1][0]))  # largest first, then first found
        return groups, (labels, stats, centroids)

    def _observe(
        self, mask: np.ndarray, rgb: np.ndarray | None = None, noise: float = 0.0
    ) -> LandmarkObservation:
        """The largest blob whose outline is the plate's (:meth:`plate_like`)."""
        groups, parts = self._groups(mask)
        hidden: LandmarkObservation | None = None
        failed: list[list[int]] = []
        for area, group in groups:
            obs = self._observation(parts, group, area)
            verdict = self._judge(obs, rgb, noise)
            if verdict is None:
                return obs
            if verdict == _HIDDEN and hidden is None:
                hidden = obs  # a plate seen standing on the table, if any, comes first
            elif verdict != _HIDDEN and area >= _SPLIT_MIN_PX:
                failed.append(group)
        if hidden is None and failed and rgb is not None:
            for obs in self._split(parts, failed, rgb):
                if self._judge(obs, rgb, noise) is None:  # standing on the table only
                    return obs
        return hidden if hidden is not None else LandmarkObservation.not_seen()

    def _split(
        self, parts: Any, groups: list[list[int]], rgb: np.ndarray
    ) -> list[LandmarkObservation]:
        """The parts of blobs that failed the outline test, cut along the image's own edges.

        A plate and a thing of its colour overlapping it in the image (a sphere in front of
        it) make one blob of the colour mask; their shading differs, so Canny on the image's
        value channel (``max(r, g, b)``, the brightness of a saturated colour) draws the line
        between them. The blobs' pixels less those edge pixels, relabelled, largest first."""
        labels = parts[0]
        lut = np.zeros(int(labels.max()) + 1, np.uint8)
        for group in groups:
            lut[group] = 255
        cut = lut[labels]
        value = np.ascontiguousarray(cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)[:, :, 2])  # max(r, g, b)
        edges = cv2.Canny(value, self.config.canny_low, self.config.canny_high)
        cut[edges > 0] = 0
        sub, sub_parts = self._groups(cut)
        return [self._observation(sub_parts, g, a) for a, g in sub]

    def detect_all(self, rgb: np.ndarray) -> list[LandmarkObservation]:
        """Every plate-like blob of the landmark's colour in ``rgb``, largest first (for a
        caller that must skip some, e.g. look-alike stations it has rejected)."""
        clean, noise = self.denoise(rgb)
        groups, parts = self._groups(self._mask(clean, noise > 0.0))
        out = []
        for area, group in groups:
            obs = self._observation(parts, group, area)
            if self.plate_like(obs, clean, noise):
                out.append(obs)
        return out

    def plate_like(
        self, obs: LandmarkObservation, rgb: np.ndarray | None = None, noise: float = 0.0
    ) -> bool:
        """Whether a blob's outline is the landmark plate's, not only its colour
        (:meth:`rejection` is ``None``)."""
        return self.rejection(obs, rgb, noise) is None

    def rejection(
        self, obs: LandmarkObservation, rgb: np.ndarray | None = None, noise: float = 0.0
    ) -> str | None:
        """Why a blob is not the landmark plate (``"shape"``, ``"border"``, ``"size"``,
        ``"horizon"``, ``"edges"`` or ``"support"``), or ``None`` when its outline is the
        plate's (:meth:`_judge`)."""
        verdict = self._judge(obs, rgb, noise)
        return None if verdict == _HIDDEN else verdict

    def _judge(
        self, obs: LandmarkObservation, rgb: np.ndarray | None = None, noise: float = 0.0
    ) -> str | None:
        """:meth:`rejection`'s reason, or ``None`` for a plate seen standing on the table and
        ``"hidden"`` for one whose bottom edge something in front hides:

        * *Straight sides, four corners*: a plate's outline (seen from any side: a trapezoid)
          is a quadrilateral: its convex hull fills the best four-cornered polygon fitted to
          it (``cv2.approxPolyN``; a disc's hull fills about pi/4 of it), ``fill >=
          min_fill``, once the blob is at least ``shape_min_px`` pixels both ways
          (``shape_min_px_noisy`` with noise; smaller outlines cannot show corners).
        * *Edges at the plate's heights* (panorama only, where elevations are in the robot
          frame): the outline's top edge must be where the plate's top edge (``centre +
          height / 2`` above the floor) and its bottom edge where the plate's bottom edge would
          be, at one and the same range. An object standing on the floor has its bottom edge
          far lower, so the range its top edge implies is shorter than its bottom edge's:
          ``R_top / R_bot`` is about 1 for the plate (more when the hood's roof hides its top)
          and below ``min_edge_ratio`` for a box, cylinder or sphere on the floor.
        * *A plate's size at its range* (panorama): a blob whose range comes from the
          elevation cue must span at least ``min_size_ratio`` of the elevations a plate at
          that range spans (less ``edge_tolerance_rows`` a side for quantisation). A sliver
          of blended pixels on the edge between two other colours (their blend can have the
          landmark's hue) is a row or two tall wherever it is, where a plate a metre or two
          away spans many; the hood's roof hides at most the top third of a plate.
        * *Its bottom edge meets the table, or is hidden* (panorama, when ``support_rgb`` is
          given and the image is passed; :meth:`support`): at least ``min_support`` of the
          bottom edge's columns stand on the table (table colour below, no floor between),
          or at least ``min_hidden`` of them are hidden by something in front down to where a
          plate's bottom edge would be, at the range its top edge implies (at least
          ``min_size_ratio`` of such a plate showing; ``"hidden"``). Below a thing standing on
          the floor is the floor. (A tall thing on the floor passes the edge-height test, its
          top being where a plate's would be; this one it fails.) :meth:`detect` prefers a
          plate seen standing on the table to a hidden one.
        """
        cfg = self.config
        x0, y0, w, h = obs.bbox_px
        min_px = cfg.shape_min_px if noise <= 0.0 else cfg.shape_min_px_noisy
        if w >= min_px and h >= min_px and len(obs.outline) >= 4:
            hull = cv2.convexHull(obs.outline.reshape(-1, 1, 2))
            if len(hull) >= 4:  # a hull of three points has no four corners to fit
                quad = cv2.approxPolyN(hull, 4, ensure_convex=True)
                quad_area = float(cv2.contourArea(quad))
                if quad_area > 0 and float(cv2.contourArea(hull)) / quad_area < cfg.min_fill:
                    return "shape"
        if not (cfg.edge_heights and isinstance(self.camera, PanoramaModel)):
            return None
        if y0 == 0 or y0 + h >= self.camera.height:
            # cut by the image border: the plate hangs between 0.45 and 0.85 m (table height to
            # plate top), which a panorama of +/-40 degrees only cuts within arm's reach, nearer
            # than the robot ever stands; a thing on the floor is cut when close
            return "border"
        z_top = cfg.landmark_centre_z_m + cfg.landmark_height_m / 2
        z_bot = cfg.landmark_centre_z_m - cfg.landmark_height_m / 2
        dz_top, dz_bot = z_top - cfg.camera_z_m, z_bot - cfg.camera_z_m
        r = obs.range_m
        if cfg.min_size_ratio > 0 and math.isfinite(r) and r > 0:
            spans = math.degrees(math.atan2(dz_top, r) - math.atan2(dz_bot, r))
            slack = 2 * cfg.edge_tolerance_rows * self.camera.deg_per_row
            if obs.height_deg + slack < cfg.min_size_ratio * spans:
                return "size"  # far too short for a plate this near: a sliver
        cu = obs.centroid_px[0]
        # each edge may be off by ``edge_tolerance_rows`` (pixel quantisation): the box grows
        tol = cfg.edge_tolerance_rows
        t_top = math.tan(math.radians(self.camera.elevation_of_pixel(cu, y0 - 0.5 - tol)))
        t_bot = math.tan(math.radians(self.camera.elevation_of_pixel(cu, y0 + h - 0.5 + tol)))
        if dz_bot * t_bot <= 0.0:
            return "horizon"  # the bottom edge is on the wrong side of the horizon for a plate
        r_bot = dz_bot / t_bot
        if dz_top * t_top > 1e-9 and abs(t_top) >= 1e-3:  # else no range from the top edge
            if (dz_top / t_top) / r_bot < cfg.min_edge_ratio:
                return "edges"
        if cfg.support_rgb is None or rgb is None:
            return None
        hidden_rows = self._hidden_rows(obs)
        standing, hidden = self.support(rgb, obs, noise, hidden_rows)
        if standing >= cfg.min_support:
            return None
        return _HIDDEN if hidden >= cfg.min_hidden else "support"

    def _hidden_rows(self, obs: LandmarkObservation) -> int | None:
        """How many rows below a blob's bottom edge a plate's bottom edge could be, at the
        nearest range its top edge allows (half a row of quantisation), when at least
        ``min_size_ratio`` of such a plate shows and the blob is not taller than it (by more
        than a row, which smoothing adds); else
        ``None`` (no range from the top edge, or not a plate's size; panorama only)."""
        cfg, cam = self.config, self.camera
        if not isinstance(cam, PanoramaModel):
            return None
        x0, y0, w, h = obs.bbox_px
        if obs.outline.shape[0] >= 4:  # the edges' rows, not a protrusion's (a blob merged
            width = cam.width  # with a sliver of something behind it)
            cols = obs.outline[:, 0] % width
            top = np.full(width, cam.height, np.int64)
            low = np.full(width, -1, np.int64)
            np.minimum.at(top, cols, obs.outline[:, 1])
            np.maximum.at(low, cols, obs.outline[:, 1])
            seen = low >= 0
            y0 = _percentile_int(top[seen], 50)
            h = _percentile_int(low[seen], 75) + 1 - y0
        cu = obs.centroid_px[0]
        dz_top = cfg.landmark_centre_z_m + cfg.landmark_height_m / 2 - cfg.camera_z_m
        t_top = math.tan(math.radians(cam.elevation_of_pixel(cu, y0)))
        if dz_top * t_top <= 0.0 or abs(t_top) < 0.02:
            return None  # no range from the top edge
        r_top = dz_top / t_top
        e_bot = math.degrees(math.atan2(dz_top - cfg.landmark_height_m, r_top))
        plate_rows = cam.row_of_elevation(e_bot) + 0.5 - (y0 - 0.5)
        if h + 1.0 < cfg.min_size_ratio * plate_rows or h > plate_rows + 1.0:  # a row's slack
            return None
        return max(int(round(plate_rows - h)), 0)

    def _support_fraction(
        self, rgb: np.ndarray, obs: LandmarkObservation, noise: float = 0.0
    ) -> float:
        """Fraction of the columns below the plate's bottom edge that stand on the table
        (:meth:`support`'s first figure)."""
        return self.support(rgb, obs, noise)[0]

    def support(
        self,
        rgb: np.ndarray,
        obs: LandmarkObservation,
        noise: float = 0.0,
        hidden_rows: int | None = None,
    ) -> tuple[float, float]:
        """``(supported, occluded)``: the fractions of the columns below a blob's bottom edge
        that stand on the table, and that are hidden there by something in front.

        The columns are the outline's whose bottom is the bottom edge (within a row of the
        upper quartile of the columns' bottoms; a column whose bottom is higher is hidden
        there by something in front of the plate), wrapping round the panorama. Each column is
        read from ``skip`` rows below its own bottom (rows blending the blob's colour with what
        lies below it, which can be grey: cyan and brown), ``skip, n`` = ``1, 2`` without
        noise, else ``support_skip, support_rows``; near the image's bottom both shrink to what
        shows. A colour is *table* when its chromaticity (r, g, b over their sum: shading
        scales a colour but keeps its proportions) is the table's within ``support_tol``,
        *floor* when it is grey within ``floor_tol`` and nearer grey than the table, or dark
        (the floor and the walls are grey; a region-of-interest render leaves them black),
        *own* within ``_OWN_CHROMA_TOL`` of the landmark's colour, and *cover* when it is none
        of these and further than ``floor_tol`` from grey by twice the noise allowance (the
        can, clutter, a dark grey obstacle).

        * A column *stands on the table* when its first table window (``n`` rows, starting at
          each row up to ``support_depth`` rows, or the plate's height, further down; half
          that with ``noise``) ends before its first floor row (single rows, pairs with
          ``noise``), and the rows between it and the blob, taken together, are not floor.
          Below a plate lie the table's top and front; below something standing on the
          table in front of the plate (the can, clutter) the table shows again; below a
          thing standing on the floor, and between a thing far behind the table and the
          table, lies floor.
        * A column is *hidden* when the mean of the rows down to where the plate's bottom edge
          would be (``hidden_rows``, from its top edge; at least ``_COVER_ROWS``) is cover and
          none of those rows is own: a box or obstacle in front of the plate covers its
          lower part (where a sphere's or cylinder's own shaded underside does not).

        With ``noise`` (the image's pixel noise std in 8-bit levels after :meth:`denoise`, 0
        below ``noise_floor``) a row's colour also takes its two neighbouring columns' and the
        tolerances grow by ``support_noise_k`` times the noise left in a mean over its
        brightness (per channel; the default camera's 2 levels when ``noise`` is 0).

        Args:
            rgb: The :meth:`denoise`-d image (``H x W x 3`` uint8).
            obs: The blob's observation (its bounding box and outline).
            noise: The noise left in ``rgb`` (8-bit levels), 0 when below ``noise_floor``.
            hidden_rows: :meth:`_hidden_rows` of the blob; ``None``: no hidden test.
        Returns:
            ``(standing, hidden)``, fractions of the bottom edge's columns in ``[0, 1]``.
        """
        cfg = self.config
        x0, y0, w, h = obs.bbox_px
        row = y0 + h
        if row >= rgb.shape[0]:
            return 0.0, 0.0
        width, height = rgb.shape[1], rgb.shape[0]
        cols = np.arange(x0, x0 + w) % width
        bottom = np.full(cols.shape, row - 1, np.int64)
        if obs.outline.shape[0] >= 4:
            lowest = np.full(width, -1, np.int64)
            np.maximum.at(lowest, obs.outline[:, 0] % width, obs.outline[:, 1])
            bottom = lowest[cols]
            edge = _percentile_int(bottom, 75)  # the bottom edge (a stray pixel is not)
            full = bottom >= edge - 1
            cols, bottom = cols[full], bottom[full]
        if noise > 0.0:
            n_rows, skip = cfg.support_rows, cfg.support_skip
        else:
            n_rows, skip = 2, 1
        left = height - 1 - int(bottom.max())  # rows below the bottom edge in the image
        if left < skip + n_rows:  # near the image's bottom: what shows of the table is read
            skip = min(skip, 1)
            n_rows = max(1, min(n_rows, left - skip))
        depth = max(cfg.support_depth, h)  # how far down the windows may start
        if noise > 0.0:  # fewer windows where noise could pass the floor off as the table
            depth //= 2
        reach = None if hidden_rows is None else max(hidden_rows, 1)
        depth = max(depth, reach or 0)
        # rows from just below each column's bottom: the skipped ones, then the windows'
        rr = bottom[None, :] + 1 + np.arange(skip + depth + n_rows)[:, None]
        valid_rows = rr < height
        px: np.ndarray = rgb[np.minimum(rr, height - 1), cols[None, :], :3].astype(np.float32)
        blur = noise > 0.0 and px.shape[1] >= 3  # a window's mean takes its neighbours'
        if blur:
            px = cv2.blur(np.ascontiguousarray(px), (3, 1), borderType=cv2.BORDER_REFLECT)
        noise_px = (noise if noise > 0.0 else _DEFAULT_NOISE) / math.sqrt(3.0 if blur else 1.0)

        def classes(mean: np.ndarray, n_avg: int) -> tuple[np.ndarray, ...]:
            total = mean.sum(axis=2)
            lit = total > 90.0  # not black: a chromaticity needs light
            chroma = mean / np.maximum(total, 1.0)[..., None]
            slack = (
                cfg.support_noise_k * (noise_px / math.sqrt(n_avg)) / np.maximum(total / 3.0, 1.0)
            )
            grey = np.abs(chroma - 1.0 / 3.0).max(axis=2)
            off_table = np.abs(chroma - self._support_chroma).max(axis=2)
            table = lit & (off_table <= cfg.support_tol + slack)
            floor = ~lit | ((grey <= cfg.floor_tol + slack) & (grey < off_table))
            own = lit & (np.abs(chroma - self._own_chroma).max(axis=2) <= _OWN_CHROMA_TOL)
            cover = lit & ~table & ~own & (grey > cfg.floor_tol + 2 * slack)
            return table, floor, own, cover

        # single rows (pairs with noise): is there floor (or the blob's own shaded colour)?
        n_fl = 2 if noise > 0.0 else 1
        pair = px if n_fl == 1 else np.concatenate([(px[:-1] + px[1:]) / 2, px[-1:]])
        _, floor_row, own_row, _ = classes(pair, n_fl)
        floor_row &= valid_rows
        own_row &= valid_rows
        floor_row[:skip] = False  # the skipped rows blend the blob's colour with the table's,
        own_row[:skip] = False  # which can be grey (cyan and brown)
        n_all = rr.shape[0]
        first_floor = np.where(floor_row.any(axis=0), np.argmax(floor_row, axis=0), n_all)
        # windows of n_rows rows starting at each row after the skipped ones (rows x cols x 3)
        cs = np.concatenate([np.zeros_like(px[:1]), np.cumsum(px[skip:], axis=0)])
        band = (cs[n_rows:] - cs[:-n_rows]) / n_rows
        valid = valid_rows[skip + n_rows - 1 :]  # valid when its last row is in the image
        table, _, _, _ = classes(band, n_rows)
        table &= valid
        # the first table window counts when no floor row comes before its end, and the rows
        # between it and the blob, taken together (less noisy than one), are not floor
        has_table = table.any(axis=0)
        first = np.argmax(table, axis=0)
        standing = has_table & (skip + n_rows + first <= first_floor)
        gap = first > 0
        if gap.any():
            k = np.arange(cols.shape[0])
            gap_mean = (cs[first[gap], k[gap]] / first[gap, None])[None]
            gap_floor = classes(gap_mean, int(first[gap].min()))[1][0]
            standing[np.flatnonzero(gap)[gap_floor]] = False
        if reach is None:
            return float(np.mean(standing)), 0.0
        # the blob's own shaded colour (a sphere's underside) is no cover; the image's bottom
        # border ends a column, not its cover
        first_bad = np.where(own_row.any(axis=0), np.argmax(own_row, axis=0), n_all)
        # the cover's colour: the mean of the rows it must span (at least _COVER_ROWS; those
        # in the image), less noisy than single rows (a dark grey obstacle is 0.02 from grey)
        n_cov = min(max(reach, _COVER_ROWS), n_all - skip)
        inside = valid_rows[skip : skip + n_cov, :, None]
        counted = np.maximum(inside.sum(axis=0), 1)
        mean = ((px[skip : skip + n_cov] * inside).sum(axis=0) / counted)[None]
        cover_table, _, _, cover = classes(mean, int(counted.min()))
        hidden = (
            valid_rows[skip] & cover[0] & ~cover_table[0] & (first_bad >= min(skip + reach, n_all))
        )
        return float(np.mean(standing)), float(np.mean(hidden))

    def _observation(self, parts: Any, group: list[int], area: int) -> LandmarkObservation:
        labels, stats, centroids = parts
        areas = stats[:, cv2.CC_STAT_AREA]
        cam = self.camera
        # Work on each component's bounding box only (no full-image passes).
        cols = np.zeros(cam.width, np.float64) if self._panorama else None
        best_outline: np.ndarray | None = None
        best_key = (-1.0, -1)
        y_top, y_end = cam.height, 0
        for lab in group:
            x0, y0, w, h = (int(v) for v in stats[lab, :4])
            blob = (labels[y0 : y0 + h, x0 : x0 + w] == lab).astype(np.uint8)
            if cols is not None:
                cols[x0 : x0 + w] += blob.sum(axis=0)
            y_top, y_end = min(y_top, y0), max(y_end, y0 + h)
            found = cv2.findContours(
                blob, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE, offset=(x0, y0)
            )
            for ct in found[-2]:
                key = (float(cv2.contourArea(ct)), len(ct))
                if key > best_key:
                    best_key, best_outline = key, ct
        outline = (
            np.zeros((0, 2), np.int32)
            if best_outline is None
            else best_outline.reshape(-1, 2).astype(np.int32)
        )
        weights = areas[group].astype(np.float64)
        cu, cv = (weights @ centroids[group]) / area
        y0, h = y_top, y_end - y_top

        if cols is not None and isinstance(cam, PanoramaModel):
            s = float(cols @ self._col_sin)
            c = float(cols @ self._col_cos)
            bearing = math.degrees(math.atan2(s, c))
            if len(group) > 1:  # straddles the seam: centroid / extent from the circular data
                cu = cam.column_of_bearing(bearing)
                x0, w = self._circular_extent(cols)
            else:
                x0, w = (int(v) for v in stats[group[0], [0, 2]])
            width_deg = w * cam.deg_per_col
        else:
            x0, w = (int(v) for v in stats[group[0], [0, 2]])
            bearing = cam.bearing_of_column(cu)
            width_deg = cam.bearing_of_column(x0 - 0.5) - cam.bearing_of_column(x0 + w - 0.5)
        cu, cv = float(cu), float(cv)
        elevation = cam.elevation_of_pixel(cu, cv)
        e_top = cam.elevation_of_pixel(cu, y0 - 0.5)
        e_bot = cam.elevation_of_pixel(cu, y0 + h - 0.5)
        height_deg = e_top - e_bot
        clipped = y0 == 0 or y0 + h >= cam.height
        range_m = self._estimate_range(elevation, e_top, e_bot, clipped)

        return LandmarkObservation(
            in_sight=True,
            bearing_deg=wrap_deg(bearing),
            elevation_deg=elevation,
            apparent_size=area / self._n_pixels,
            width_deg=width_deg,
            height_deg=height_deg,
            range_m=range_m,
            centroid_px=(cu, cv),
            bbox_px=(x0, y0, w, h),
            outline=outline,
            pixels=area,
        )

    @staticmethod
    def _circular_extent(cols: np.ndarray) -> tuple[int, int]:
        """Start column and width of the occupied columns of a blob wrapping around the seam."""
        idx = np.flatnonzero(cols)
        width = cols.shape[0]
        if idx.size == width:
            return 0, width
        gaps = np.diff(np.append(idx, idx[0] + width)) - 1
        k = int(np.argmax(gaps))
        start = int(idx[(k + 1) % idx.size])
        return start, width - int(gaps[k])

    def _estimate_range(self, elevation: float, e_top: float, e_bot: float, clipped: bool) -> float:
        cfg = self.config
        dz = cfg.camera_z_m - cfg.landmark_centre_z_m
        if abs(elevation) > _MIN_ELEVATION_CUE_DEG and dz * elevation < 0.0 and not clipped:
            return dz / math.tan(math.radians(-elevation))
        span = math.tan(math.radians(e_top)) - math.tan(math.radians(e_bot))
        if span <= 0.0:
            return float("nan")
        return cfg.landmark_height_m / span

    # ------------------------------------------------------------------ visualisation
    def draw(self, rgb: np.ndarray, obs: LandmarkObservation) -> np.ndarray:
        """Copy of ``rgb`` with the outline (complementary colour) and a bearing marker."""
        out = np.ascontiguousarray(self._prepare(rgb)).copy()
        if not obs.in_sight:
            return out
        r, g, b = self.config.colour
        contrast = tuple(int(round(255 * (1.0 - c))) for c in (r, g, b))
        if obs.outline.size:
            cv2.polylines(out, [obs.outline.reshape(-1, 1, 2)], True, contrast, 1)
        u = self.camera.column_of_bearing(obs.bearing_deg)
        col = int(round(u)) % self.camera.width
        tick = max(2, self.camera.height // 8)
        white = (255, 255, 255)
        cv2.line(out, (col, 0), (col, tick), white, 1)
        cv2.line(out, (col, self.camera.height - 1 - tick), (col, self.camera.height - 1), white, 1)
        cv_row = obs.centroid_px[1]
        if not math.isnan(cv_row):
            cv2.drawMarker(out, (col, int(round(cv_row))), white, cv2.MARKER_CROSS, 5, 1)
        return out
