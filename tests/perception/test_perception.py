"""Tests for hybrid_nav.perception on synthetic (numpy-drawn) images."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_nav.perception import (
    NAMED_COLOURS,
    DetectorConfig,
    LandmarkDetector,
    LandmarkObservation,
    PanoramaModel,
    PinholeModel,
    resolve_colour,
    rgb_to_hsv_target,
)

PANO = PanoramaModel()
OTHERS = {name: [c for c in NAMED_COLOURS if c != name] for name in NAMED_COLOURS}


def angdiff(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def background(rng: np.random.Generator, h: int = 64, w: int = 256) -> np.ndarray:
    grey = rng.uniform(90, 170)
    return np.full((h, w, 3), grey, dtype=np.float64)


def paint(
    img: np.ndarray,
    rng: np.random.Generator,
    colour: tuple[float, float, float],
    c0: int,
    width: int,
    r0: int,
    height: int,
) -> None:
    """Lambertian-shaded rectangle; columns wrap around (panorama seam)."""
    s0, s1 = rng.uniform(0.5, 1.0, size=2)
    shade = np.linspace(s0, s1, width)
    cols = (c0 + np.arange(width)) % img.shape[1]
    rgb = np.asarray(colour) * 255.0
    img[r0 : r0 + height, cols] = shade[None, :, None] * rgb[None, None, :]


def finish(img: np.ndarray, rng: np.random.Generator, sigma: float = 6.0) -> np.ndarray:
    img = img + rng.normal(0.0, sigma, size=img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


def drawn_bearing(cam: PanoramaModel, c0: int, width: int) -> float:
    return cam.bearing_of_column(c0 + (width - 1) / 2.0)


def detector(name: str = "red", cam: PanoramaModel | PinholeModel = PANO) -> LandmarkDetector:
    # painted rectangles stand at arbitrary rows, not at a plate's height: no edge-height test
    return LandmarkDetector(DetectorConfig(colour=NAMED_COLOURS[name], edge_heights=False), cam)


# ------------------------------------------------------------------ colours
def test_named_colours_and_hsv_targets() -> None:
    assert set(NAMED_COLOURS) == {"red", "green", "blue", "yellow", "magenta", "cyan"}
    expected = {"red": 0, "yellow": 30, "green": 60, "cyan": 90, "blue": 120, "magenta": 150}
    for name, hue in expected.items():
        h, s, v = rgb_to_hsv_target(NAMED_COLOURS[name])
        assert h == pytest.approx(hue, abs=0.5)
        assert s > 200 and v > 200


def test_resolve_colour() -> None:
    assert resolve_colour("Red") == NAMED_COLOURS["red"]
    assert resolve_colour([0.2, 0.3, 0.4]) == (0.2, 0.3, 0.4)
    for bad in ("purple", [0.1, 0.2], [0.1, 2.0, 0.3], ["a", "b", "c"]):
        with pytest.raises(ValueError, match="unknown colour .*expected one of red, green"):
            resolve_colour(bad)  # type: ignore[arg-type]
    assert DetectorConfig(colour="blue").colour == NAMED_COLOURS["blue"]  # type: ignore[arg-type]


# ------------------------------------------------------------------ camera models
def test_panorama_conventions_and_round_trips() -> None:
    cam = PANO
    assert cam.bearing_of_column(cam.width / 2 - 0.5) == pytest.approx(0.0)
    assert cam.bearing_of_column(0) > 0 and cam.bearing_of_column(cam.width - 1) < 0
    assert cam.bearing_of_column(cam.width / 4 - 0.5) == pytest.approx(90.0)  # robot's left
    assert abs(cam.bearing_of_column(0)) > 178 and abs(cam.bearing_of_column(cam.width - 1)) > 178
    for u in np.linspace(-0.5, cam.width - 0.51, 97):
        assert cam.column_of_bearing(cam.bearing_of_column(u)) == pytest.approx(u, abs=1e-9)
    for b in np.linspace(-179.0, 180.0, 101):
        assert angdiff(cam.bearing_of_column(cam.column_of_bearing(b)), b) < 1e-9
    assert cam.elevation_of_row(-0.5) == pytest.approx(40.0)
    assert cam.elevation_of_row(cam.height - 0.5) == pytest.approx(-40.0)
    for v in np.linspace(0, cam.height - 1, 33):
        assert cam.row_of_elevation(cam.elevation_of_row(v)) == pytest.approx(v)


def test_pinhole_model() -> None:
    cam = PinholeModel(160, 120, 60.0)
    assert cam.bearing_of_column(79.5) == pytest.approx(0.0)
    assert cam.bearing_of_column(-0.5) == pytest.approx(30.0)
    assert cam.bearing_of_column(159.5) == pytest.approx(-30.0)
    assert cam.elevation_of_row(-0.5) > 0 > cam.elevation_of_row(119.5)
    for u in (0.0, 33.3, 159.0):
        assert cam.column_of_bearing(cam.bearing_of_column(u)) == pytest.approx(u)
    for v in (0.0, 61.2, 119.0):
        assert cam.row_of_elevation(cam.elevation_of_row(v)) == pytest.approx(v)


# ------------------------------------------------------------------ detection
@pytest.mark.parametrize("name", ["red", "green", "blue"])
def test_bearing_accuracy_random_placements(name: str) -> None:
    rng = np.random.default_rng(1234 + len(name))
    det = detector(name)
    for _ in range(150):
        img = background(rng)
        w, h = int(rng.integers(2, 24)), int(rng.integers(5, 40))
        c0, r0 = int(rng.integers(0, PANO.width)), int(rng.integers(0, PANO.height - h))
        paint(img, rng, NAMED_COLOURS[name], c0, w, r0, h)
        obs = det.detect(finish(img, rng))
        assert obs.in_sight
        assert angdiff(obs.bearing_deg, drawn_bearing(PANO, c0, w)) < 1.5
        assert obs.pixels == pytest.approx(w * h, rel=0.1)
        assert obs.width_deg == pytest.approx(w * 360 / PANO.width, abs=1.5)


def test_landmark_across_seam() -> None:
    rng = np.random.default_rng(7)
    det = detector("red")
    for c0, w in ((250, 12), (252, 8), (255, 2), (246, 10)):
        img = background(rng)
        paint(img, rng, NAMED_COLOURS["red"], c0, w, 20, 16)
        obs = det.detect(finish(img, rng))
        assert obs.in_sight
        assert angdiff(obs.bearing_deg, drawn_bearing(PANO, c0, w)) < 1.5
        assert obs.pixels == w * 16  # both halves merged into one object
        assert obs.width_deg == pytest.approx(w * 360 / PANO.width)
    img = background(rng)
    paint(img, rng, NAMED_COLOURS["red"], 250, 12, 20, 16)
    obs = det.detect(finish(img, rng))
    assert angdiff(obs.bearing_deg, 180.0) < 1.5


@pytest.mark.parametrize("name", list(NAMED_COLOURS))
def test_distractors_rejected(name: str) -> None:
    rng = np.random.default_rng(99)
    det = detector(name)
    for trial in range(10):
        img = background(rng)
        for k, other in enumerate(OTHERS[name]):
            c0 = 20 + 45 * k + int(rng.integers(0, 10))
            paint(img, rng, NAMED_COLOURS[other], c0, 14, 10 + trial, 30)
        absent = finish(img.copy(), rng)
        assert not det.detect(absent).in_sight
        c0 = int(rng.integers(0, 14)) if trial % 2 else 240
        paint(img, rng, NAMED_COLOURS[name], c0, 5, 30, 20)
        obs = det.detect(finish(img, rng))
        assert obs.in_sight
        assert angdiff(obs.bearing_deg, drawn_bearing(PANO, c0, 5)) < 1.5
        assert obs.pixels == pytest.approx(100, rel=0.1)


def test_orange_and_near_hues_rejected_for_red() -> None:
    rng = np.random.default_rng(5)
    det = detector("red")
    import colorsys

    for hue_units in (25, 30, 155, -25):  # OpenCV hue distance >= 25 from red
        r, g, b = colorsys.hsv_to_rgb((hue_units % 180) / 180.0, 0.9, 0.9)
        img = background(rng)
        paint(img, rng, (r, g, b), 100, 20, 10, 30)
        assert not det.detect(finish(img, rng)).in_sight


def test_partial_occlusion() -> None:
    rng = np.random.default_rng(11)
    det = detector("red")
    for _ in range(20):
        img = background(rng)
        c0, w = int(rng.integers(10, 220)), int(rng.integers(8, 24))
        paint(img, rng, NAMED_COLOURS["red"], c0, w, 15, 30)
        half = w // 2
        if rng.random() < 0.5:  # occluder covers the left half
            img[5:55, c0 : c0 + half] = 120.0
            vis0, vis_w = c0 + half, w - half
        else:
            img[5:55, c0 + w - half : c0 + w] = 120.0
            vis0, vis_w = c0, w - half
        obs = det.detect(finish(img, rng))
        assert obs.in_sight
        assert angdiff(obs.bearing_deg, drawn_bearing(PANO, vis0, vis_w)) < 1.5


def test_tiny_landmark() -> None:
    rng = np.random.default_rng(3)
    det = detector("red")
    for c0 in (3, 77, 128, 200):
        img = background(rng)
        paint(img, rng, NAMED_COLOURS["red"], c0, 2, 40, 5)
        obs = det.detect(finish(img, rng))
        assert obs.in_sight and obs.pixels == 10
        assert angdiff(obs.bearing_deg, drawn_bearing(PANO, c0, 2)) < 1.5


def test_empty_scene_and_not_seen_vector() -> None:
    rng = np.random.default_rng(0)
    obs = detector("red").detect(finish(background(rng), rng, sigma=12.0))
    assert not obs.in_sight and math.isnan(obs.range_m)
    vec = LandmarkObservation.not_seen().as_vector()
    assert vec.dtype == np.float32 and vec.shape == (6,) and not vec.any()


def test_stages_outline_and_vector() -> None:
    rng = np.random.default_rng(21)
    det = detector("green")
    img = background(rng)
    paint(img, rng, NAMED_COLOURS["green"], 60, 12, 20, 24)
    img = finish(img, rng)
    st = det.detect_stages(img)
    assert st.mask.dtype == np.uint8 and set(np.unique(st.mask)) <= {0, 255}
    assert st.edges.dtype == np.uint8 and st.edges.any()
    # The Canny edges lie on the blob's boundary, not inside it.
    assert not st.edges[24:40, 63:69].any()
    obs = st.observation
    assert obs.outline.dtype == np.int32 and obs.outline.shape[1] == 2
    xs, ys = obs.outline[:, 0], obs.outline[:, 1]
    assert (xs.min(), xs.max(), ys.min(), ys.max()) == (60, 71, 20, 43)
    assert obs.bbox_px == (60, 20, 12, 24)
    vec = obs.as_vector()
    b = math.radians(obs.bearing_deg)
    assert vec[0] == 1.0 and vec[1] == pytest.approx(math.sin(b), abs=1e-6)
    assert vec[2] == pytest.approx(math.cos(b), abs=1e-6)
    drawn = det.draw(img, obs)
    assert drawn.shape == img.shape and not np.array_equal(drawn, img)
    assert det.draw(img, LandmarkObservation.not_seen()).shape == img.shape


def render_at_range(cam: PanoramaModel | PinholeModel, cfg: DetectorConfig, rng_m: float, u: float):
    """Landmark of the configured height / centre at horizontal range ``rng_m``, column ``u``."""
    gen = np.random.default_rng(int(rng_m * 100))
    img = background(gen, cam.height, cam.width)
    half = cfg.landmark_height_m / 2
    dz_top = cfg.landmark_centre_z_m + half - cfg.camera_z_m
    dz_bot = cfg.landmark_centre_z_m - half - cfg.camera_z_m
    r_top = cam.row_of_elevation(math.degrees(math.atan2(dz_top, rng_m)))
    r_bot = cam.row_of_elevation(math.degrees(math.atan2(dz_bot, rng_m)))
    r0, r1 = int(round(r_top + 0.5)), int(round(r_bot - 0.5))
    paint(img, gen, cfg.colour, int(u), 4, r0, r1 - r0 + 1)
    return finish(img, gen)


@pytest.mark.parametrize("range_m", [0.8, 1.5, 3.0, 6.0])
def test_range_estimate(range_m: float) -> None:
    cfg = DetectorConfig(colour=NAMED_COLOURS["red"])
    det = LandmarkDetector(cfg, PANO)
    obs = det.detect(render_at_range(PANO, cfg, range_m, 100))
    assert obs.range_m == pytest.approx(range_m, rel=0.2)
    assert obs.as_vector()[5] == pytest.approx(obs.range_m / 10, rel=1e-5)


def test_range_from_size_when_level() -> None:
    cfg = DetectorConfig(colour=NAMED_COLOURS["red"], camera_z_m=0.65)  # camera at landmark height
    det = LandmarkDetector(cfg, PANO)
    obs = det.detect(render_at_range(PANO, cfg, 1.5, 100))
    assert abs(obs.elevation_deg) < 3.0
    assert obs.range_m == pytest.approx(1.5, rel=0.2)


def test_pinhole_detector() -> None:
    cam = PinholeModel(160, 120, 60.0)
    rng = np.random.default_rng(8)
    det = detector("blue", cam)
    for _ in range(30):
        img = background(rng, cam.height, cam.width)
        c0, w = int(rng.integers(0, 150)), int(rng.integers(2, 10))
        paint(img, rng, NAMED_COLOURS["blue"], c0, w, 50, 20)
        paint(img, rng, NAMED_COLOURS["red"], (c0 + 40) % 150, 6, 30, 20)
        obs = det.detect(finish(img, rng))
        assert obs.in_sight
        expected = cam.bearing_of_column(c0 + (w - 1) / 2)
        assert abs(obs.bearing_deg - expected) < 1.0
        assert (obs.bearing_deg > 0) == (c0 + (w - 1) / 2 < 79.5)
    cfg = DetectorConfig(colour=NAMED_COLOURS["red"])
    red = LandmarkDetector(cfg, cam)
    img = render_at_range(cam, cfg, 2.0, 78)
    obs = red.detect(img)
    assert obs.range_m == pytest.approx(2.0, rel=0.15)
    assert red.draw(img, obs).shape == img.shape


def test_image_shape_mismatch() -> None:
    with pytest.raises(ValueError):
        detector("red").detect(np.zeros((32, 32, 3), np.uint8))


@pytest.mark.parametrize("range_m", [1.2, 2.0])
def test_a_sliver_far_shorter_than_a_plate_at_its_range_is_rejected(range_m: float) -> None:
    """A few rows of the landmark's hue (blended pixels on the edge between two other colours)
    centred where a plate ``range_m`` away would be: by the elevation cue it is that near, but a
    plate that near spans many rows. The plate itself, painted at the same range, passes."""
    cfg = DetectorConfig(colour=NAMED_COLOURS["red"], min_edge_ratio=0.0)  # size test alone
    det = LandmarkDetector(cfg, PANO)
    plate = det.detect(render_at_range(PANO, cfg, range_m, 100))
    assert plate.in_sight and plate.range_m == pytest.approx(range_m, rel=0.2)
    gen = np.random.default_rng(3)
    img = background(gen)
    row = int(round(PANO.row_of_elevation(plate.elevation_deg)))
    paint(img, gen, cfg.colour, 100, 12, row - 1, 3)
    sliver = det.detect(finish(img, gen))
    assert not sliver.in_sight
    off = LandmarkDetector(
        DetectorConfig(colour=NAMED_COLOURS["red"], min_edge_ratio=0.0, min_size_ratio=0.0), PANO
    )
    assert off.detect(finish(img, np.random.default_rng(3))).in_sight  # colour and shape alone
