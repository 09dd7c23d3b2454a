"""Every registered ``hybrid_nav/`` task conforms to Gymnasium: the step limit in its spec,
``render_mode="rgb_array"`` (the scene or the robot's camera), Gymnasium's and SB3's checkers."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hybrid_nav  # noqa: F401 - registers the tasks
from hybrid_nav.registry import registry

IDS = [s.name for s in registry("task") if s.name.startswith("hybrid_nav/")]

ALLOWED_WARNINGS = {
    # the point mass's velocity is unbounded (walls stop it, nothing else): SB3 accepts an
    # unbounded Box, Gymnasium's checker warns about the infinite bounds
    "hybrid_nav/PointMass-v0": (
        "observation space minimum value is -infinity",
        "observation space maximum value is infinity",
    ),
}
"""Checker warnings an id may raise (and why); any other warning fails the test."""


def _make(env_id: str, **kwargs: object) -> gym.Env:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*is out of date.*")  # Push-v0 beside v1
        return gym.make(env_id, **kwargs)


def test_every_task_is_registered_with_gymnasium():
    assert len(IDS) == 12
    assert set(IDS) <= set(gym.registry)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.slow
def test_task_conforms(env_id: str) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    limit = registry("task").get(env_id).metadata["max_episode_steps"]
    assert gym.spec(env_id).max_episode_steps == limit > 0
    env = _make(env_id, render_mode="rgb_array")
    env_u = env.unwrapped
    try:
        assert env.spec is not None and env.spec.max_episode_steps == limit
        assert getattr(env_u, "max_steps", limit) == limit  # the env's own truncation agrees
        env_u.reset(seed=0)
        frame = env_u.render()
        assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
        assert frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 0  # not blank
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env_u)
            sb3_check_env(env_u, warn=True)
    finally:
        env.close()
    allowed = ALLOWED_WARNINGS.get(env_id, ())
    unexpected = [str(w.message) for w in caught if not any(a in str(w.message) for a in allowed)]
    assert not unexpected, unexpected


@pytest.mark.parametrize(
    "env_id", ["hybrid_nav/Dock-v0", "hybrid_nav/Grasp-v0", "hybrid_nav/Homing-v0"]
)
def test_render_shows_the_robots_camera_on_request(env_id: str) -> None:
    scene = _make(env_id, render_mode="rgb_array", render_size=(64, 48)).unwrapped
    robot = _make(env_id, render_mode="rgb_array", render_camera="robot").unwrapped
    try:
        scene.reset(seed=1)
        robot.reset(seed=1)
        a, b = scene.render(), robot.render()
        assert a.shape == (48, 64, 3) and b.dtype == np.uint8 and b.shape[2] == 3
        if b.shape == (48, 64, 3):
            assert not np.array_equal(a, b)
    finally:
        scene.close()
        robot.close()


def test_rendering_does_not_change_an_episode() -> None:
    """The scene camera draws no random number: the same seed and actions give the same
    observations with and without a render every step."""
    plain = _make("hybrid_nav/Dock-v0").unwrapped
    shown = _make("hybrid_nav/Dock-v0", render_mode="rgb_array", render_size=(32, 24)).unwrapped
    try:
        obs = [plain.reset(seed=4)[0]], [shown.reset(seed=4)[0]]
        for action in np.random.default_rng(0).uniform(-1, 1, (5, 2)).astype(np.float32):
            obs[0].append(plain.step(action)[0])
            obs[1].append(shown.step(action)[0])
            shown.render()
            shown.render_camera = "robot"
            shown.render()
            shown.render_camera = "scene"
        np.testing.assert_array_equal(np.array(obs[0]), np.array(obs[1]))
    finally:
        plain.close()
        shown.close()


@pytest.mark.parametrize("kwargs", [{"render_mode": "human"}, {"render_camera": "overhead"}])
def test_bad_render_options_are_refused(kwargs: dict) -> None:
    env_cls = registry("task").get("hybrid_nav/Dock-v0").load()
    with pytest.raises(ValueError, match="expected"):
        env_cls(**kwargs)
