"""The tasks' cheaper sensing: omni faces rendered only around the tracked landmark, the
vectorised table-face fit and the table-lookup pixel noise give what the full versions give."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_nav.sim.sensors import _rounded_gaussian_table
from hybrid_nav.tasks import make_env
from hybrid_nav.tasks.navigation import world_spec_from


@pytest.fixture(scope="module")
def env():
    spec = world_spec_from(None)
    spec.robot.noise.image = 0.0  # noiseless images: the rendered pixels must match exactly
    e = make_env("approach", spec)
    yield e
    e.close()


def test_some_faces_render_the_same_pixels_as_all_four(env):
    env.reset(seed=4)
    cam = env.sensors.omni
    full = cam.render().rgb
    for faces in ((0,), (1, 2), (3,)):
        part = cam.render(faces=faces)
        assert part.faces == faces
        cols = np.concatenate([cam._face_cols[k] for k in faces])
        rest = np.setdiff1d(np.arange(full.shape[1]), cols)
        np.testing.assert_array_equal(part.rgb[:, cols], full[:, cols])
        assert not part.rgb[:, rest].any()  # the faces not rendered stay black


def test_faces_covering_wraps_round_behind():
    from hybrid_nav.sim.camera import OmniCamera

    assert OmniCamera.face_of(0.0) == 0 and OmniCamera.face_of(179.0) == 2
    assert OmniCamera.face_of(-100.0) == 3
    cam = OmniCamera.__new__(OmniCamera)
    assert cam.faces_covering(-10, 10) == (0,)
    assert cam.faces_covering(30, 60) == (0, 1)
    assert cam.faces_covering(170, 200) == (2,)
    assert cam.faces_covering(-200, 100) == (0, 1, 2, 3)


def test_tracked_sensing_reports_the_full_panorama_landmark(env):
    env.reset(seed=5)
    sens = env.sensors
    rng = np.random.default_rng(0)
    before = sens.tracked_renders
    for _ in range(25):
        env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        tracked = env._percept.landmark
        full = sens.detector.detect(sens.omni.render().rgb)
        assert tracked.in_sight == full.in_sight
        if full.in_sight:
            assert tracked.bearing_deg == pytest.approx(full.bearing_deg, abs=1e-9)
            assert tracked.range_m == pytest.approx(full.range_m, abs=1e-9)
    assert sens.tracked_renders - before >= 15  # most steps rendered fewer than four faces


def test_table_noise_is_the_rounded_gaussian():
    table = _rounded_gaussian_table(2.0)
    k, counts = np.unique(table, return_counts=True)
    p = counts / counts.sum()
    phi = [
        0.5 * (1 + math.erf((x + 0.5) / (2.0 * math.sqrt(2))))
        - 0.5 * (1 + math.erf((x - 0.5) / (2.0 * math.sqrt(2))))
        for x in k
    ]
    np.testing.assert_allclose(p, phi, atol=2e-5)
    assert abs(float((k * p).sum())) < 1e-4


@pytest.mark.parametrize("task", ["approach", "dock"])
def test_an_episode_does_not_depend_on_the_one_before(task):
    """Tracking state is dropped at reset: seed 7 gives the same episode, first or after
    another (the omni region of interest, and so the noise drawn, would differ otherwise)."""
    e = make_env(task)
    actions = np.random.default_rng(1).uniform(-1, 1, (12, 2)).astype(np.float32)

    def episode(seed):
        obs = [e.reset(seed=seed)[0]]
        obs += [e.step(a)[0] for a in actions]
        return np.array(obs)

    first = episode(7)
    episode(8)
    np.testing.assert_array_equal(first, episode(7))
    e.close()


def test_rows_below_render_the_same_pixels_as_the_full_panorama(env):
    """The off-centre frustum renders each face's lower rows exactly as the full face does."""
    env.reset(seed=4)
    cam = env.sensors.omni
    full = cam.render().rgb
    for below in (3.0, -10.0):
        v0, r0 = cam.rows_below(below)
        assert 0 < v0 < full.shape[0] and 0 < r0 < cam.face_h
        part = cam.render(below_deg=below, faces=(0, 3) if below < 0 else None).rgb
        cols = np.concatenate([cam._face_cols[k] for k in (0, 3)]) if below < 0 else slice(None)
        np.testing.assert_array_equal(part[v0:, cols], full[v0:, cols])
        assert not part[:v0].any()  # the rows above stay black


def test_hidden_scenery_is_drawn_again_afterwards(env):
    env.reset(seed=4)
    cam, sens = env.sensors.omni, env.sensors
    before = cam.render().rgb
    part = cam.render(hide=sens.roi_hidden).rgb
    assert not np.array_equal(part, before)  # the floor and walls were not drawn
    np.testing.assert_array_equal(cam.render().rgb, before)


def test_the_plate_never_shows_above_the_region_of_interest():
    from hybrid_nav.perception import DetectorConfig
    from hybrid_nav.sensing.sensors import landmark_top_elevation_deg

    cfg = DetectorConfig(
        colour="red", landmark_height_m=0.4, landmark_centre_z_m=0.65, camera_z_m=1.0
    )
    assert landmark_top_elevation_deg(cfg, 40.0) == 0.0  # the mast is above the plate's top
    low = DetectorConfig(
        colour="red", landmark_height_m=0.4, landmark_centre_z_m=0.65, camera_z_m=0.7
    )
    top = landmark_top_elevation_deg(low, 40.0)
    assert top == pytest.approx(math.degrees(math.atan2(0.15, 0.3)))
    assert landmark_top_elevation_deg(low, 20.0) is None  # above the panorama: every row


def test_tracked_sensing_renders_fewer_pixels_and_finds_the_same_landmark():
    """Noisy, the shipped task: the tracked landmark agrees with a full panorama's about as
    often as two full panoramas of the same state agree with each other."""
    e = make_env("approach")
    e.reset(seed=11)
    sens = e.sensors
    assert sens.roi_below_deg == pytest.approx(3.0)
    rng = np.random.default_rng(3)
    agree = floor = 0
    n = 40
    for _ in range(n):
        e.step(rng.uniform(-1, 1, 2).astype(np.float32))
        tracked = e._percept.landmark
        a = sens.detector.detect(sens.omni.render().rgb)
        b = sens.detector.detect(sens.omni.render().rgb)
        agree += tracked.in_sight == a.in_sight
        floor += a.in_sight == b.in_sight
        if tracked.in_sight and a.in_sight:
            assert abs(tracked.bearing_deg - a.bearing_deg) < 1.0
    assert agree >= floor - 2 and agree >= n - 3
    e.close()
