"""CACLA (seed 004 / van Hasselt & Wiering 2007) on the thesis's position task."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hybrid_nav.cli import main
from hybrid_nav.neural.base import apply_overrides
from hybrid_nav.neural.cacla import Cacla, CaclaConfig, Exploration, actuator_subsets
from hybrid_nav.neural.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from hybrid_nav.tasks import make_env
from hybrid_nav.tasks.thesis_reach import OBS_LAYOUT, joint_pain

EVAL_SEEDS = range(10**6, 10**6 + 4)


@pytest.fixture(scope="module")
def env():
    e = make_env("reach", env_id="hybrid_nav/ThesisReach-v0")
    yield e
    e.close()


def _mean_distance(learner: Cacla, env, goals: str) -> float:
    learner.config.goals = goals
    return float(
        np.mean(
            [
                learner.run_episode(env, s, explore=False, learn=False).logs["final_distance"]
                for s in EVAL_SEEDS
            ]
        )
    )


@pytest.mark.slow
def test_short_fk_training_learns_to_reach_the_fixed_goal():
    """Physics-free trials (D2.8) of 50 steps on the fixed goal, learning rates 0.05 to be quick:
    clearly closer than untrained, on the same held-out seeds (measured 15.1 -> 11.2 cm)."""
    env = make_env("reach", env_id="hybrid_nav/ThesisReach-v0", max_steps=50)
    cfg = CaclaConfig(goals="fixed", updates_per_step=1.0, lr_actor=0.05, lr_critic=0.05)
    learner = Cacla(cfg, list(env.obs_layout), np.random.default_rng(3))
    env.use_physics(False)
    try:
        before = _mean_distance(learner, env, "fixed")
        for ep in range(60):
            learner.run_episode(env, ep)
        after = _mean_distance(learner, env, "fixed")
    finally:
        env.close()
    assert after < 0.85 * before, (before, after)


@pytest.mark.slow
def test_physics_trial_and_reward_parts(env):
    """A physics trial runs 250 steps of 50 ms (or fails on the table) and its reward is (4.3)."""
    learner = Cacla(CaclaConfig(), list(env.obs_layout), np.random.default_rng(0))
    obs, info = env.reset(seed=1)
    assert obs.shape == (len(OBS_LAYOUT),)
    a = np.full(6, 0.5, np.float32)
    obs, r, term, trunc, info = env.step(a)
    parts = info["reward_parts"]
    assert r == pytest.approx(-info["distance"] - 0.2 * 6 * 0.25 + parts["failure"], abs=1e-9)
    stats = learner.run_episode(env, 2, explore=True, learn=True)
    assert stats.steps == 250 or stats.logs["failed"] == 1.0
    assert learner.buffer.size == stats.steps


def test_networks_split_the_actuators_and_get_their_own_rewards(env):
    assert actuator_subsets(6, 2, False) == [[0, 1, 2], [3, 4, 5]]  # Table 5.6
    assert actuator_subsets(8, 3, True) == [[0, 1], [2, 3], [4, 5, 6, 7]]  # Table 5.10
    learner = Cacla(CaclaConfig(networks=3), list(env.obs_layout), np.random.default_rng(0))
    assert len(learner.actors) == 3 and learner.act(env.reset(seed=0)[0]).shape == (6,)
    info = {
        "reward_parts": {"distance": -0.1, "failure": 0.0, "action": [0.2, 0.0, 0.0, 0.0, 0.0, 0.8]}
    }
    obs = np.zeros(len(OBS_LAYOUT), np.float32)
    np.testing.assert_allclose(learner.net_rewards(-1.1, obs, info), [-0.3, -0.1, -0.9])
    reach = Cacla.default_config("reach")  # the distance in cm, the action cost c2 as it is
    assert reach.reward_scale == 100.0 and Cacla.default_config("grasp").reward_scale == 100.0
    cm = Cacla(reach, list(env.obs_layout), np.random.default_rng(0))
    np.testing.assert_allclose(cm.net_rewards(-1.1, obs, info), [-10.0 - 1.0])


def test_joint_pain_input_and_punishment(env):
    lo, hi = np.array([-1.0, 0.0]), np.array([1.0, 2.0])
    pain = joint_pain(np.array([0.0, 1.999]), lo, hi)
    assert pain[0] < 1e-4 and pain[1] > 0.99
    obs = np.zeros(len(OBS_LAYOUT), np.float32)
    obs[OBS_LAYOUT.index("pain2")] = 1.0  # joint 2 at its limit
    info = {"reward_parts": {"distance": -0.1, "failure": 0.0, "action": [0.0] * 6}}
    with_pain = Cacla(CaclaConfig(), list(env.obs_layout), np.random.default_rng(0))
    without = Cacla(CaclaConfig(pain=False), list(env.obs_layout), np.random.default_rng(0))
    assert with_pain.net_rewards(-0.1, obs, info)[0] == pytest.approx(-0.6)
    assert without.net_rewards(-0.1, obs, info)[0] == pytest.approx(-0.1)
    assert not without._input(obs)[OBS_LAYOUT.index("pain2")]  # the ablation sees no pain


def test_ou_exploration_is_the_decayed_sum_and_respects_the_probability():
    cfg = CaclaConfig(exploration="ou", explore_prob=1.0)
    ex = Exploration(cfg, 3)
    rng, ref = np.random.default_rng(5), np.random.default_rng(5)
    g1 = ex.noise(0.5, rng)
    ref_g1 = ref.normal(0, 0.5, 3)
    ref.random(3)
    g2 = ex.noise(0.5, rng)
    np.testing.assert_allclose(g1, ref_g1)
    np.testing.assert_allclose(g2, 0.15 * ref_g1 + ref.normal(0, 0.5, 3))
    never = Exploration(CaclaConfig(explore_prob=0.0), 3)
    assert not never.noise(0.5, rng).any()


def test_checkpoint_round_trip(env, tmp_path):
    learner = Cacla(CaclaConfig(networks=2), list(env.obs_layout), np.random.default_rng(1))
    path = tmp_path / "c.npz"
    save_checkpoint(
        path,
        Checkpoint(
            learner="cacla",
            phase="reach",
            weights=learner.state_dict(),
            obs_layout=list(OBS_LAYOUT),
            extra={"learner": learner.extra_state()},
        ),
    )
    ck = load_checkpoint(path, learner="cacla", phase="reach", obs_layout=OBS_LAYOUT)
    other = Cacla(CaclaConfig(networks=2), list(env.obs_layout), np.random.default_rng(9))
    other.load_state_dict(ck.weights)
    other.load_extra_state(ck.extra["learner"])
    obs = env.reset(seed=4)[0]
    np.testing.assert_array_equal(learner.act(obs, explore=False), other.act(obs, explore=False))
    assert other.rng.bit_generator.state == learner.rng.bit_generator.state


@pytest.mark.slow
def test_two_agents_fill_one_buffer(env):
    """agents=2: a second collecting process (own PyBullet client) adds its trial."""
    torch.set_num_threads(1)
    cfg = apply_overrides(CaclaConfig(), ["agents=2"])
    learner = Cacla(cfg, list(env.obs_layout), np.random.default_rng(0))
    env.use_physics(False)
    try:
        stats = learner.run_episode(env, 0)
    finally:
        env.use_physics(True)
        learner.close()
    assert learner.buffer.size > stats.steps  # this agent's steps plus the other's
    assert "agent_success" in stats.logs


def test_unknown_set_option_is_one_line_exit_2(capsys, tmp_path):
    rc = main(
        ["train", "cacla", "--task", "reach", "--out", str(tmp_path), "--set", "no_such_option=1"]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "no_such_option" in err[0]
    rc = main(["train", "cacla", "--task", "reach", "--out", str(tmp_path), "--set", "networks=4"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "networks" in err[0]


def test_grasp_trial_with_three_networks_and_reward_4_4():
    """ThesisGrasp-v0 (the honest Grasp-v0, the staged reward built on 4.4): Table 5.10's
    three networks act and learn; only the finger network gets the finger term."""
    env = make_env("grasp", env_id="hybrid_nav/ThesisGrasp-v0", max_steps=8)
    try:
        learner = Cacla(
            Cacla.default_config("grasp"), list(env.obs_layout), np.random.default_rng(0)
        )
        assert [len(s) for s in learner.subsets] == [2, 2, 4]
        obs, _ = env.reset(seed=0)
        obs, r, term, trunc, info = env.step(learner.act(obs))
        parts = info["reward_parts"]
        nets = learner.net_rewards(r, obs, info)
        assert nets[2] - nets[0] == pytest.approx(
            parts["fingers"] + sum(parts["action"][:2]) - sum(parts["action"][4:]), abs=1e-4
        )
        stats = learner.run_episode(env, 1)
        assert stats.steps <= 8 and learner.buffer.size == stats.steps
    finally:
        env.close()
