"""Push-v0 (seed 003): the cheap control step, the finger's trajectory, the culled camera and the
ArUco pose over an episode of random pushes."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_nav.sim.pushing import FixedCamera
from hybrid_nav.tasks import ee_target as et
from hybrid_nav.tasks import make_env


@pytest.fixture(scope="module")
def push_env():
    env = make_env("push")
    yield env.unwrapped
    env.close()


def _action_for(target: np.ndarray) -> np.ndarray:
    lo, hi = et.PUSH_ACTION_BOX
    return (np.asarray(target) - lo) / ((hi - lo) / 2) - 1


def test_finger_goes_straight_to_a_far_target_at_the_speed_cap(push_env):
    env = push_env
    env.reset(seed=3)
    start = env.arm.ee_pose()[0]
    lo, hi = et.PUSH_ACTION_BOX
    target = np.array([lo[0] + 0.02, hi[1] - 0.02, hi[2]])  # away from the cube, 20 cm off
    path = [start]
    for _ in range(25):
        env.step(_action_for(target))
        path.append(env.arm.ee_pose()[0])
    path = np.array(path)
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    assert steps.max() < et.PUSH_MAX_EE_STEP + 0.004, steps  # bounded speed
    assert np.linalg.norm(path[-1] - target) < 0.005  # and there in the end
    # straight: every point within 1 cm of the segment start -> target
    u = (target - start) / np.linalg.norm(target - start)
    rel = path - start
    off = np.linalg.norm(rel - np.outer(rel @ u, u), axis=1)
    assert off.max() < 0.01, off


def test_frustum_culling_leaves_the_image_unchanged(push_env):
    env = push_env
    cam = env.camera
    plain = FixedCamera(
        env.world.client,
        cam.eye,
        cam.target - np.array([1e-3, 1e-3, 0]),
        width=cam.width,
        height=cam.height,
        vfov_deg=cam.vfov_deg,
        far=cam.far,
        cull=False,
    )
    assert np.allclose(plain.K, cam.K) and np.allclose(plain.R_wc, cam.R_wc)
    rng = np.random.default_rng(0)
    env.reset(seed=5)
    for _ in range(6):
        env.step(rng.uniform(-1, 1, 3))
        np.testing.assert_array_equal(cam.render(), plain.render())


@pytest.mark.slow
def test_aruco_estimates_over_random_pushes_are_within_a_few_mm(push_env):
    """The marker is sometimes hidden by the arm (the last estimate is kept then), but what is
    seen, top face or side face, puts the cube within a few mm (no face-flip outliers)."""
    env = push_env
    rng = np.random.default_rng(1)
    errs, seen = [], 0
    for seed in (11, 12):
        env.reset(seed=seed)
        for _ in range(25):
            _, _, _, _, info = env.step(rng.uniform(-1, 1, 3))
            if info["marker_seen"]:
                seen += 1
                errs.append(info["pose_error"])
    assert seen >= 20, seen
    assert max(errs) < 0.008, max(errs)
    assert np.median(errs) < 0.003, np.median(errs)
