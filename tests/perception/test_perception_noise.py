"""Detection under camera noise and occlusion on synthetic (numpy-drawn) panoramas (issue 22
item 1): the noise is estimated from the image itself; a plate drawn with pixel noise of std 8
levels and half hidden by a box in front of it (or a third, with the table below it) is found;
a same-colour disc (a sphere on the floor) or bar (a post) is not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_nav.perception import NAMED_COLOURS, DetectorConfig, LandmarkDetector, PanoramaModel
from hybrid_nav.perception.landmark import estimate_noise

PANO = PanoramaModel()
TABLE = (0.52, 0.48, 0.45)
FLOOR = (0.55, 0.55, 0.55)
WALL = (0.78, 0.78, 0.76)
CLUTTER = (0.25, 0.45, 0.75)
CAM_Z, CENTRE_Z, PLATE_H, TABLE_Z = 1.0, 0.65, 0.4, 0.45
RANGE = 2.0
CENTRE_COL = 128


def row(z: float, r: float) -> float:
    """Panorama row of a point at height ``z`` and horizontal range ``r``."""
    return PANO.row_of_elevation(math.degrees(math.atan2(z - CAM_Z, r)))


def cols(width_m: float, r: float, centre: float = CENTRE_COL) -> tuple[int, int]:
    half = math.degrees(math.atan2(width_m / 2, r)) / PANO.deg_per_col
    return int(round(centre - half)), int(round(centre + half))


def fill(img: np.ndarray, r0: float, r1: float, c0: int, c1: int, rgb: tuple, shade: float) -> None:
    img[int(round(r0)) : int(round(r1)), c0:c1] = np.asarray(rgb) * 255.0 * shade


def scene(thing: str = "plate", occlusion: str = "none") -> np.ndarray:
    """A float panorama: walls, floor, the table with ``thing``: the "plate" on its back edge,
    or beside the table a same-colour "disc" (a sphere on the floor) or "bar" (a post on the
    floor as tall as the plate's top); ``occlusion``: "none", "side" (a box hides the plate's
    right half) or "bottom" (a box hides the lower 60 % of the plate's middle half of columns
    and the table below them)."""
    img = np.empty((PANO.height, PANO.width, 3))
    horizon = int(round(PANO.row_of_elevation(0.0)))
    img[:horizon] = np.asarray(WALL) * 255 * 0.95
    img[horizon:] = np.asarray(FLOOR) * 255 * 0.8
    red = NAMED_COLOURS["red"]
    front = RANGE - 0.55
    t0, t1 = cols(0.8, front)
    fill(img, row(TABLE_Z, RANGE), row(TABLE_Z, front), t0, t1, TABLE, 0.9)  # the top
    fill(img, row(TABLE_Z, front), row(0.0, front), t0, t1, TABLE, 0.7)  # the front face
    top, bot = row(CENTRE_Z + PLATE_H / 2, RANGE), row(CENTRE_Z - PLATE_H / 2, RANGE)
    p0, p1 = cols(0.4, RANGE)
    if thing == "plate":
        fill(img, top, bot, p0, p1, red, 0.85)
    elif thing == "disc":  # a sphere 0.5 m across on the floor beside the table, 1.6 m away
        rr, cc = np.mgrid[: PANO.height, : PANO.width]
        d0, d1 = cols(0.5, 1.6, CENTRE_COL - 40)
        dtop, dbot = row(0.5, 1.6), row(0.0, 1.6)
        cy, cx, ry, rx = (dtop + dbot) / 2, (d0 + d1 - 1) / 2, (dbot - dtop) / 2, (d1 - d0) / 2
        img[((rr - cy) / ry) ** 2 + ((cc - cx) / rx) ** 2 <= 1.0] = np.asarray(red) * 255 * 0.85
    elif thing == "bar":
        b0, b1 = cols(0.12, RANGE, CENTRE_COL + 40)
        fill(img, top, row(0.0, RANGE), b0, b1, red, 0.85)
    if occlusion == "side":  # a tall box on the table in front of the plate's right half
        near = RANGE - 0.25
        fill(
            img,
            row(CENTRE_Z + PLATE_H / 2 + 0.05, near),
            row(TABLE_Z, near),
            (p0 + p1) // 2,
            p1 + 1,
            CLUTTER,
            0.8,
        )
    elif occlusion == "bottom":  # a lower box hiding the middle of the plate's bottom
        near, w = RANGE - 0.25, p1 - p0
        fill(
            img, top + 0.4 * (bot - top), row(TABLE_Z, near), p0 + w // 4, p1 - w // 4, CLUTTER, 0.8
        )
    return img


def noisy(img: np.ndarray, sigma: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.clip(np.round(img + rng.normal(0.0, sigma, img.shape)), 0, 255).astype(np.uint8)


def detector() -> LandmarkDetector:
    cfg = DetectorConfig(
        colour=NAMED_COLOURS["red"],
        landmark_height_m=PLATE_H,
        landmark_centre_z_m=CENTRE_Z,
        camera_z_m=CAM_Z,
        support_rgb=TABLE,
    )
    return LandmarkDetector(cfg, PANO)


def plate_bearing() -> float:
    p0, p1 = cols(0.4, RANGE)
    return PANO.bearing_of_column((p0 + p1 - 1) / 2)


@pytest.mark.parametrize("sigma", [0.0, 2.0, 4.0, 8.0])
def test_noise_is_estimated_from_the_image(sigma):
    est = estimate_noise(noisy(scene(), sigma, 1))
    assert est == pytest.approx(sigma, abs=0.3 + 0.25 * sigma)


def test_noise_estimate_ignores_black_unrendered_parts():
    img = noisy(scene(), 0.0, 1)
    img[:, :160] = 0  # a region-of-interest render: most columns not drawn
    assert estimate_noise(img) < 1.0


@pytest.mark.parametrize("occlusion", ["none", "side", "bottom"])
@pytest.mark.parametrize("sigma", [2.0, 8.0])
def test_plate_found_under_noise_and_occlusion(sigma, occlusion):
    det = detector()
    hits = 0
    for seed in range(10):
        obs = det.detect(noisy(scene("plate", occlusion), sigma, seed))
        hits += obs.in_sight and abs(obs.bearing_deg - plate_bearing()) < 5.0
    assert hits >= 9


@pytest.mark.parametrize("thing", ["disc", "bar"])
@pytest.mark.parametrize("sigma", [2.0, 8.0])
def test_same_colour_disc_and_bar_rejected_under_noise(thing, sigma):
    det = detector()
    for seed in range(10):
        img = noisy(scene(thing), sigma, seed)
        assert not det.detect(img).in_sight
        assert det.detect_all(img) == []


def test_the_scenes_are_what_they_say():
    """The drawn plate covers about as many pixels as a plate 0.4 m square at 2 m; the side
    occluder hides half of it, the bottom one a third and the table below it."""
    red = np.asarray(NAMED_COLOURS["red"]) * 255 * 0.85
    full = (np.abs(scene() - red).sum(axis=2) < 1).sum()
    assert 60 <= full <= 100
    for occ, hidden in (("side", 0.5), ("bottom", 1 / 3)):
        shown = (np.abs(scene("plate", occ) - red).sum(axis=2) < 1).sum()
        assert 1 - shown / full == pytest.approx(hidden, abs=0.05)
