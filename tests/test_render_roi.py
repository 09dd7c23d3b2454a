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
    phi = [0.5 * (1 + math.erf((x + 0.5) / (2.0 * math.sqrt(2)))) -
           0.5 * (1 + math.erf((x - 0.5) / (2.0 * math.sqrt(2)))) for x in k]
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
