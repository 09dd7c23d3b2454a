"""The navigation phase tasks: Gymnasium conformance, scripted approach and dock, eval CLI."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hybrid_nav  # noqa: F401 - registers the environments
from hybrid_nav.cli import main
from hybrid_nav.controllers.base import context_for, make_controller
from hybrid_nav.sensing.faces import fit_face
from hybrid_nav.success import docking_error


@pytest.fixture(scope="module")
def approach_env():
    env = gym.make("hybrid_nav/Approach-v0").unwrapped
    yield env
    env.close()


@pytest.fixture(scope="module")
def dock_env():
    env = gym.make("hybrid_nav/Dock-v0").unwrapped
    yield env
    env.close()


def _run(env, controller, seed):
    obs, info = env.reset(seed=seed)
    controller.reset(context_for(controller, np.random.default_rng(seed), env.world))
    for _ in range(env.max_steps):
        obs, _, term, trunc, info = env.step(controller.act(obs))
        if term or trunc:
            break
    return info


@pytest.mark.parametrize("env_id", ["hybrid_nav/Approach-v0", "hybrid_nav/Dock-v0"])
def test_env_checker(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_reset_is_reproducible(approach_env):
    a, _ = approach_env.reset(seed=7)
    pose_a = approach_env.world.robot.pose()
    b, _ = approach_env.reset(seed=7)
    assert np.array_equal(a, b)
    assert pose_a == approach_env.world.robot.pose()


@pytest.mark.parametrize("seed", [0, 2, 3])
def test_scripted_approach_reaches_docking_zone(approach_env, seed):
    info = _run(approach_env, make_controller("approach", "scripted"), seed)
    assert info["is_success"], info


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_scripted_dock_docks(dock_env, seed):
    info = _run(dock_env, make_controller("dock", "scripted"), seed)
    assert info["is_success"], info
    along, lateral, yaw = docking_error(dock_env.world)
    assert abs(lateral) < 0.04 and abs(math.degrees(yaw)) < 5


def test_face_fit_measures_the_table(dock_env):
    """The ray line fit recovers the face distance and orientation the truth says."""
    for seed in range(5):
        dock_env.reset(seed=seed)
        p = dock_env._percept
        g = dock_env.world.robot.geometry
        assert p.forward.in_sight  # Dock-v0 reads the forward camera (omni only as fallback)
        face = fit_face(
            p.ranges,
            p.forward.bearing_deg,
            g.base_length / 2,
            g.base_width / 2,
            camera_x=g.forward_camera_x,
            setback=dock_env.world.landmark_setback,
        )
        along, lateral, yaw = docking_error(dock_env.world)
        assert face.found
        assert abs(face.normal + yaw) < math.radians(3)
        assert abs((face.distance - g.base_length / 2) - (along + 0.02)) < 0.03


def test_sb3_runs_unchanged_on_dock():
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    env = gym.make("hybrid_nav/Dock-v0")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0, verbose=0)
    model.learn(total_timesteps=128)
    env.close()


def test_eval_cli_writes_summary(tmp_path, capsys):
    out = tmp_path / "dock.json"
    rc = main(
        [
            "eval",
            "dock",
            "--controller",
            "scripted",
            "--episodes",
            "2",
            "--seed",
            "0",
            "--json",
            str(out),
            "--no-progress",
        ]
    )
    assert rc == 0
    data = json.loads(out.read_text())
    for key in ("success_rate", "episodes", "mean_steps", "mean_final_distance_m"):
        assert key in data
    assert data["episodes"] == 2


def test_eval_cli_unknown_controller_exits_2(capsys):
    rc = main(["eval", "dock", "--controller", "nope", "--episodes", "1"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nope" in err[0]


def test_odometry_integrates_a_circle():
    from hybrid_nav.controllers.scripted import Odometry

    odo = Odometry()
    for _ in range(100):  # 0.5 m/s, 0.5 rad/s for 4 pi seconds: one full circle of radius 1
        odo.integrate(0.5, 0.5, 4 * math.pi / 100)
    assert abs(odo.x) < 1e-3 and abs(odo.y) < 1e-3
    assert abs(odo.yaw - 2 * math.pi) < 1e-9
    assert odo.to_robot(odo.x + 1.0, odo.y) == pytest.approx((1.0, 0.0), abs=1e-9)


def test_scripted_approach_recovers_a_lost_landmark(approach_env):
    """From the edge of the hood's view cone the landmark is lost on the way; dead reckoning
    takes the robot round to the front, where it is seen again and the approach succeeds."""
    controller = make_controller("approach", "scripted")
    obs, info = approach_env.reset(seed=1017)
    controller.reset(context_for(controller, np.random.default_rng(0), approach_env.world))
    lost = 0
    for _ in range(approach_env.max_steps):
        obs, _, term, trunc, info = approach_env.step(controller.act(obs))
        lost += obs[0] < 0.5
        if term or trunc:
            break
    assert lost > 0, "the landmark was lost at some point"
    assert info["is_success"], info


def test_face_fit_tells_the_front_from_the_side_at_a_corner(dock_env):
    """Near the table's corner the landmark's bearing enters through the side face; the table's
    known shape (landmark setback behind the front, half the width inside the sides) picks the
    front face all the same."""
    from hybrid_nav.sensing.observations import dock_observation

    w = dock_env.world
    w.robot.reset_pose(1.286, -0.778, math.radians(73.2))
    obs = dock_observation(w, dock_env.sensors.sense(forward=True))
    # the front face's normal points along the table's +x: -73.2 degrees from the heading
    assert abs(math.degrees(float(obs[1])) + 73.2) < 4.0


def test_face_fit_ignores_a_box_standing_in_line_with_the_face():
    """A distractor 2 m away whose face lies (almost) on the table face's line must not join
    the fit: the face is an unbroken run of hits (rays measured in the distractors scene)."""
    from hybrid_nav.sim.robot import RangeReading, Robot

    near = [2.0, 2.0, 2.0, 2.0, 2.0, 1.923, 0.489, 0.493, 0.51, 0.542, 0.595] + [2.0] * 8
    with_box = list(near)
    with_box[1] = 1.988  # the ray at -80 degrees hits the distractor
    fits = [
        fit_face(
            RangeReading(Robot.RAY_BEARINGS_DEG.copy(), np.array(d), 2.0),
            math.degrees(-0.172),
            0.3,
            0.25,
            camera_x=-0.18,
            setback=0.527,
            table_half_width=0.4,
        )
        for d in (near, with_box)
    ]
    assert fits[0].inliers == fits[1].inliers == 5
    assert fits[1].normal == pytest.approx(fits[0].normal, abs=1e-9)
