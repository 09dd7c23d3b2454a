"""Push-v1's PushConfig (issue #10 item 3): delta finger actions (a = 0 holds the finger) and the
cube estimate's age in the state, with the velocity taken over the hidden interval."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from hybrid_nav.tasks import ee_target as et
from hybrid_nav.tasks import make_env


@pytest.fixture(scope="module")
def env():
    e = make_env("push", env_id="hybrid_nav/Push-v1")
    yield e
    e.close()


def test_push_v1_is_the_fixed_config_and_v0_the_thesis(env):
    assert env.config == et.PushConfig() and env.config.action == "delta"
    assert env.observation_space["observation"].shape == (27,)
    assert et.PushConfig.thesis() == et.PushConfig(action="absolute", marker_age=False)


def test_zero_delta_action_holds_the_finger_and_a_small_one_moves_it_a_little(env):
    env.reset(seed=3)
    start = env.arm.ee_pose()[0]
    for _ in range(5):  # absolute (eq. 48): a = 0 is the box centre, 1.5 cm a step away
        env.step(np.zeros(3))
    assert np.linalg.norm(env.arm.ee_pose()[0] - start) < 0.002
    for _ in range(4):  # away from the cube: half the cap a step
        env.step(np.array([-0.5, 0.0, 0.0]))
    moved = env.arm.ee_pose()[0] - start
    # each step from where the finger is: the arm's lag within a step is not made up later
    commanded = 4 * 0.5 * et.PUSH_MAX_EE_STEP
    assert -commanded - 0.004 < moved[0] < -0.7 * commanded, moved
    assert np.linalg.norm(moved[1:]) < 0.003, moved


def test_zero_delta_holds_the_finger_after_it_pushed_the_cube(env):
    """While the cube holds the finger back the delta is taken from the measured finger, so a
    = 0 after a push holds it (a waypoint run on ahead of the finger pushed on 1.7 cm and the
    cube 1.2 cm)."""
    env.reset(seed=4)
    for _ in range(12):  # into the cube and down onto it: the finger is held back
        env.step(np.array([1.0, 0.0, -1.0]))
    ee0 = env.arm.ee_pose()[0]
    for _ in range(2):  # the pushed cube coasts about 1 cm (physics) ...
        env.step(np.zeros(3))
    cube0 = env.cube_position_oracle()
    for _ in range(4):  # ... then lies still beside a finger that stays where it was
        env.step(np.zeros(3))
    assert np.linalg.norm(env.arm.ee_pose()[0] - ee0) < 0.004
    assert np.linalg.norm(env.cube_position_oracle() - cube0) < 0.002


def test_marker_age_counts_hidden_steps_and_velocity_spans_the_gap(env):
    obs, info = env.reset(seed=5)
    assert info["marker_seen"] and obs["observation"][26] == 0.0
    body, c = env.cube.body, env.world.client
    p.changeVisualShape(body, -1, rgbaColor=[1, 1, 1, 0], physicsClientId=c)  # hidden
    try:
        ages = []
        for _ in range(3):
            obs, _, _, _, info = env.step(np.zeros(3))
            assert not info["marker_seen"]
            ages.append(float(obs["observation"][26]))
            assert np.all(obs["observation"][17:20] == 0.0)  # a held pose does not move
        np.testing.assert_allclose(ages, [0.1, 0.2, 0.3], atol=1e-6)
        pos, quat = p.getBasePositionAndOrientation(body, physicsClientId=c)
        shift = env.arm.sim._base_R @ np.array([0.02, 0.0, 0.0])  # 2 cm along base x, unseen
        p.resetBasePositionAndOrientation(
            body, np.add(pos, shift).tolist(), quat, physicsClientId=c
        )
    finally:
        p.changeVisualShape(body, -1, rgbaColor=[1, 1, 1, 1], physicsClientId=c)
    obs, _, _, _, info = env.step(np.zeros(3))
    assert info["marker_seen"] and obs["observation"][26] == 0.0
    v = obs["observation"][17:20]
    # 2 cm over the 4 steps since the last sighting (0.125 m/s), not over one step (0.5 m/s)
    assert abs(v[0] - 0.02 / (4 * env.dt)) < 0.03, v
    assert np.linalg.norm(v[1:]) < 0.03, v


@pytest.mark.slow
def test_eval_cli_runs_the_shipped_push_checkpoint_on_its_own_env(tmp_path):
    """``hybrid-nav eval push --controller sac_her``: a 26-d (Push-v0) checkpoint runs on
    Push-v0, a 27-d one on Push-v1 (``SacHer.task_env_for_checkpoint``), never a layout error."""
    import json

    from hybrid_nav.cli import main
    from hybrid_nav.neural.sac_her import SacHer

    assert (
        SacHer.task_env_for_checkpoint("push", [f"observation[{i}]" for i in range(26)])
        == "hybrid_nav/Push-v0"
    )
    assert (
        SacHer.task_env_for_checkpoint("push", [f"observation[{i}]" for i in range(27)])
        == "hybrid_nav/Push-v1"
    )
    out = tmp_path / "eval.json"
    assert (
        main(
            [
                "eval",
                "push",
                "--controller",
                "sac_her",
                "--episodes",
                "1",
                "--seed",
                "31000",
                "--json",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    assert json.loads(out.read_text())["episodes"] == 1


def test_an_unknown_push_action_interface_is_a_config_error():
    from hybrid_nav.errors import ConfigError

    with pytest.raises(ConfigError, match="PushConfig.action"):
        et.PushEnv(config=et.PushConfig(action="velocity"))
