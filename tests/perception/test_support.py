"""The plate's support test on synthetic (numpy-drawn) panoramas (issue 22 item 1).

* A same-colour box standing on the floor far behind the table shows the table below it
  only after a band of floor: it does not stand on the table and is rejected.
* A plate whose whole bottom edge (and the table below it) an obstacle in front hides is
  found: below its blob is something else than floor, down to where its bottom edge would be.
* A far plate whose table shows only a few rows below it stands on the table.

Each case failed with the detector before the support test read the rows between a blob and
the table (the hidden plate, the far plate and the box behind the table were seen wrongly).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_nav.perception import NAMED_COLOURS, DetectorConfig, LandmarkDetector, PanoramaModel

PANO = PanoramaModel()
TABLE = (0.52, 0.48, 0.45)
FLOOR = (0.55, 0.55, 0.55)
WALL = (0.78, 0.78, 0.76)
OBSTACLE = (0.35, 0.35, 0.38)
CAM_Z, CENTRE_Z, PLATE_H, TABLE_Z = 1.0, 0.65, 0.4, 0.45
RED = NAMED_COLOURS["red"]
CENTRE_COL = 128


def row(z: float, r: float) -> float:
    """Panorama row of a point at height ``z`` and horizontal range ``r``."""
    return PANO.row_of_elevation(math.degrees(math.atan2(z - CAM_Z, r)))


def cols(width_m: float, r: float, centre: float = CENTRE_COL) -> tuple[int, int]:
    half = math.degrees(math.atan2(width_m / 2, r)) / PANO.deg_per_col
    return int(round(centre - half)), int(round(centre + half))


def fill(
    img: np.ndarray,
    z0: float,
    z1: float,
    r: float,
    c: tuple[int, int],
    rgb: tuple,
    shade: float,
    r1: float | None = None,
) -> None:
    """Paint heights ``z0 > z1`` at range ``r`` (the lower one at ``r1`` if given)."""
    a, b = row(z0, r), row(z1, r if r1 is None else r1)
    img[int(round(a)) : int(round(b)), c[0] : c[1]] = np.asarray(rgb) * 255.0 * shade


def room() -> np.ndarray:
    img = np.empty((PANO.height, PANO.width, 3))
    horizon = int(round(PANO.row_of_elevation(0.0)))
    img[:horizon] = np.asarray(WALL) * 255 * 0.95
    img[horizon:] = np.asarray(FLOOR) * 255 * 0.8
    return img


def table(img: np.ndarray, back: float, width_m: float = 0.8, depth: float = 0.55) -> None:
    """The table's top (from range ``back`` to ``back - depth``) and front face."""
    front = back - depth
    c = cols(width_m, front)
    fill(img, TABLE_Z, TABLE_Z, back, c, TABLE, 0.9, r1=front)
    fill(img, TABLE_Z, 0.0, front, c, TABLE, 0.7)


def plate(img: np.ndarray, r: float) -> None:
    fill(img, CENTRE_Z + PLATE_H / 2, CENTRE_Z - PLATE_H / 2, r, cols(0.4, r), RED, 0.85)


def behind_the_table() -> np.ndarray:
    """A red box 0.5 m wide and 0.65 m tall on the floor 5.5 m away, above a table 2 m away:
    between the box's bottom and the table's far edge lie rows of floor."""
    img = room()
    fill(img, 0.65, 0.0, 5.5, cols(0.5, 5.5), RED, 0.85)
    table(img, 2.0)
    return img


def hidden_bottom() -> np.ndarray:
    """A plate 2 m away whose lower 40 % and the table below it an obstacle 0.7 m wide, 1.2 m
    away, hides (its top at 0.77 m)."""
    img = room()
    table(img, 2.0)
    plate(img, 2.0)
    fill(img, 0.77, 0.0, 1.2, cols(0.7, 1.2), OBSTACLE, 0.8)
    return img


def far_plate() -> np.ndarray:
    """A plate 3.4 m away on a table 0.35 m deep, whose top and front show in few rows, and
    a red-orange box 2.4 m away in front of the table below it (a near hue, not the
    landmark's): three rows of table show between the plate and the box."""
    img = room()
    table(img, 3.45, depth=0.35)
    plate(img, 3.4)
    fill(img, 0.45, 0.0, 2.4, cols(0.6, 2.4), (0.9, 0.45, 0.1), 0.85)
    return img


def noisy(img: np.ndarray, sigma: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.clip(np.round(img + rng.normal(0.0, sigma, img.shape)), 0, 255).astype(np.uint8)


def detector() -> LandmarkDetector:
    cfg = DetectorConfig(
        colour=RED,
        landmark_height_m=PLATE_H,
        landmark_centre_z_m=CENTRE_Z,
        camera_z_m=CAM_Z,
        support_rgb=TABLE,
    )
    return LandmarkDetector(cfg, PANO)


def found(det: LandmarkDetector, img: np.ndarray, r: float) -> bool:
    obs = det.detect(img)
    p0, p1 = cols(0.4, r)
    return obs.in_sight and abs(obs.bearing_deg - PANO.bearing_of_column((p0 + p1 - 1) / 2)) < 5


@pytest.mark.parametrize("sigma", [0.0, 2.0])
def test_a_box_behind_the_table_is_not_on_it(sigma):
    """(With noise of std 8 the smoothing blends a band of floor three rows high into the
    box's and the table's colours: it takes more rows of floor to tell.)"""
    det = detector()
    for seed in range(6):
        assert not det.detect(noisy(behind_the_table(), sigma, seed)).in_sight


@pytest.mark.parametrize("sigma", [0.0, 2.0, 8.0])
def test_a_plate_with_its_bottom_edge_hidden_is_found(sigma):
    det = detector()
    assert sum(found(det, noisy(hidden_bottom(), sigma, s), 2.0) for s in range(6)) >= 5


@pytest.mark.parametrize("sigma", [0.0, 2.0])
def test_a_far_plate_on_a_thin_strip_of_table_is_found(sigma):
    det = detector()
    assert sum(found(det, noisy(far_plate(), sigma, s), 3.4) for s in range(6)) >= 5


def test_the_scenes_are_what_they_say():
    """The hidden plate shows about 60 % of its rows; the box behind the table has floor
    between it and the table; the far plate has three rows of table below it."""
    red = np.asarray(RED) * 255 * 0.85
    is_red = lambda img: np.abs(img - red).sum(axis=2) < 1  # noqa: E731
    full = room()
    plate(full, 2.0)
    assert is_red(hidden_bottom()).sum() / is_red(full).sum() == pytest.approx(0.6, abs=0.1)
    img = behind_the_table()
    c = CENTRE_COL
    bottom = int(np.flatnonzero(is_red(img)[:, c]).max())
    floor = np.asarray(FLOOR) * 255 * 0.8
    assert (np.abs(img[bottom + 1 : bottom + 4, c] - floor).sum(axis=1) < 1).all()
    img = far_plate()
    bottom = int(np.flatnonzero(is_red(img)[:, c]).max())
    tab = [
        np.abs(img[r, c] / img[r, c].sum() - np.asarray(TABLE) / sum(TABLE)).max() < 0.01
        for r in range(bottom + 1, PANO.height)
    ]
    assert sum(tab[:6]) == 3
