"""Seed 001's point-mass course and its Gaussian one-step actor-critic (docs/learning-spec.md E)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from hybrid_nav.cli import main
from hybrid_nav.neural.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from hybrid_nav.neural.gaussian_ac import GaussianACConfig, GaussianActorCritic
from hybrid_nav.tasks import make_env
from hybrid_nav.tasks.pointmass import PointMassConfig, PointMassEnv


def test_env_checker_and_registry():
    env = make_env("pointmass")
    assert isinstance(env, PointMassEnv) and env.max_steps == 1800
    assert env.obs_layout == ["x", "y", "vx", "vy"]
    check_env(env, skip_render_check=True)


def test_explicit_euler_uses_the_old_velocity():
    env = PointMassEnv(config=PointMassConfig(noise_std=0.0))
    env.reset(seed=0, options={"pos": (-0.6, 0.7)})
    obs, *_ = env.step(np.array([1.0, 0.0]))
    assert np.allclose(obs, [-0.6, 0.7, 0.1, 0.0], atol=1e-6)  # p moved with v_0 = 0
    obs, *_ = env.step(np.array([1.0, -0.5]))
    assert np.allclose(obs, [-0.59, 0.7, 0.2, -0.05], atol=1e-6)  # p += v_1 dt


def test_disturbance_is_seeded_and_drawn_each_step():
    def roll(seed):
        env = PointMassEnv()
        env.reset(seed=seed, options={"pos": (0.5, 0.7)})
        return np.array([env.step(np.zeros(2))[0] for _ in range(5)])

    a, b, c = roll(3), roll(3), roll(4)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    dv = np.diff(np.vstack([[0.5, 0.7, 0, 0], a])[:, 2:], axis=0)  # (f - rho) dt with f = 0
    assert np.all(np.abs(dv) > 0) and np.std(dv) < 0.05  # N(0, 0.1) * 0.1


def test_obstacle_and_walls_stop_the_blocked_axis():
    env = PointMassEnv(config=PointMassConfig(noise_std=0.0))
    env.reset(seed=0, options={"pos": (-0.12, 0.0)})
    env.vel = np.array([0.5, 0.3])  # into the bar's left face, and upwards
    obs, *_ = env.step(np.zeros(2))
    assert np.allclose(obs, [-0.12, 0.03, 0.0, 0.3])  # x stopped, y slides along the face
    env.reset(seed=0, options={"pos": (0.95, -0.98)})
    env.vel = np.array([1.0, -1.0])
    obs, *_ = env.step(np.zeros(2))
    assert np.allclose(obs, [0.95, -0.98, 0.0, 0.0])  # the corner of two walls
    with pytest.raises(ValueError):
        env.reset(options={"pos": (0.0, 0.0)})  # inside the bar
    env.reset(seed=1)
    for _ in range(300):
        obs, *_ = env.step(env.np_random.uniform(-1, 1, 2))
        assert env.free(obs[:2])


def test_uniform_spawns_at_rest_cover_both_sides_and_avoid_the_bar():
    env = PointMassEnv()
    starts = np.array([env.reset(seed=s)[0] for s in range(400)])
    assert np.all(starts[:, 2:] == 0)
    assert all(env.free(p) for p in starts[:, :2])
    assert (starts[:, 0] < -0.1).mean() > 0.35 and (starts[:, 0] > 0.1).mean() > 0.35


def test_goal_terminates_with_the_goal_reward():
    env = PointMassEnv(config=PointMassConfig(noise_std=0.0))
    env.reset(seed=0, options={"pos": (0.8, 0.0)})
    _, r, term, trunc, info = env.step(np.zeros(2))
    assert term and not trunc and info["is_success"] and r == pytest.approx(10 - 0.1)
    env = PointMassEnv(max_steps=3)
    env.reset(seed=0, options={"pos": (-0.8, 0.0)})
    outs = [env.step(np.zeros(2)) for _ in range(3)]
    assert [o[3] for o in outs] == [False, False, True]
    assert outs[0][1] == pytest.approx(-0.1 * 1.6 - 0.1, abs=1e-3)


def _greedy_success(learner, env, seeds):
    return np.mean([learner.run_episode(env, s, explore=False, learn=False).success for s in seeds])


@pytest.mark.slow
def test_one_step_actor_critic_learns_from_nearby_spawns():
    """After 30 short episodes of one-step updates from spawns 0.25-0.4 m short of the goal,
    the greedy policy reaches it clearly more often than the untrained one, on the same
    held-out seeds (averaged over four learner seeds: one-step actor-critic is noisy, and a
    single seed can still fail)."""
    env = PointMassEnv(max_steps=100, spawn_box=(0.4, 0.55, -0.08, 0.08))
    held_out = range(1000, 1030)
    before, after = [], []
    for seed in range(4):
        learner = GaussianActorCritic(
            GaussianACConfig(), env.obs_layout, np.random.default_rng(seed)
        )
        before.append(_greedy_success(learner, env, held_out))
        for ep in range(30):
            learner.run_episode(env, ep)
        after.append(_greedy_success(learner, env, held_out))
    assert np.mean(after) >= np.mean(before) + 0.3, (before, after)


def test_checkpoint_round_trip_restores_the_policy(tmp_path):
    env = PointMassEnv()
    learner = GaussianActorCritic(GaussianACConfig(), env.obs_layout, np.random.default_rng(5))
    learner.run_episode(env, 0)  # some updates, so Adam has moments
    path = tmp_path / "ck.npz"
    save_checkpoint(
        path,
        Checkpoint("gaussian_ac", "pointmass", learner.state_dict(), obs_layout=env.obs_layout),
    )
    ck = load_checkpoint(path, learner="gaussian_ac", phase="pointmass", obs_layout=env.obs_layout)
    other = GaussianActorCritic(GaussianACConfig(), env.obs_layout, np.random.default_rng(9))
    other.load_state_dict(ck.weights)
    obs = np.array([-0.5, 0.3, 0.1, -0.2], np.float32)
    assert np.array_equal(other.act(obs, explore=False), learner.act(obs, explore=False))
    sd = other.state_dict()
    assert sd.keys() == learner.state_dict().keys()
    assert all(np.array_equal(sd[k], v) for k, v in learner.state_dict().items())


def _metrics(out):
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    for r in rows:
        r.pop("wall_s")
    return rows


@pytest.mark.slow
def test_cli_train_resumed_equals_straight_through(tmp_path):
    common = [
        "train",
        "gaussian_ac",
        "--task",
        "pointmass",
        "--seed",
        "3",
        "--quiet",
        "--eval-every",
        "10",
        "--eval-episodes",
        "1",
    ]
    straight, split = tmp_path / "straight", tmp_path / "split"
    assert main([*common, "--out", str(straight), "--episodes", "3"]) == 0
    assert main([*common, "--out", str(split), "--episodes", "2"]) == 0
    assert main([*common, "--out", str(split), "--episodes", "3", "--resume"]) == 0
    assert len(_metrics(straight)) == 3
    assert _metrics(split) == _metrics(straight)
    a = load_checkpoint(straight / "checkpoint.npz").weights
    b = load_checkpoint(split / "checkpoint.npz").weights
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert (straight / "learning_curve.png").stat().st_size > 0


def test_cli_bad_set_key_is_one_line_exit_2(tmp_path, capsys):
    rc = main(
        [
            "train",
            "gaussian_ac",
            "--task",
            "pointmass",
            "--out",
            str(tmp_path / "x"),
            "--episodes",
            "1",
            "--set",
            "no_such_key=1",
        ]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "no_such_key" in err


def test_eval_cli_runs_the_shipped_checkpoint(tmp_path):
    """``hybrid-nav eval pointmass --controller gaussian_ac``: the shipped policy, greedy."""
    import json

    from hybrid_nav.cli import main

    out = tmp_path / "eval.json"
    assert (
        main(
            [
                "eval",
                "pointmass",
                "--controller",
                "gaussian_ac",
                "--episodes",
                "5",
                "--seed",
                "31000",
                "--json",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    doc = json.loads(out.read_text())
    assert doc["episodes"] == 5 and doc["success_rate"] >= 0.8
    assert main(["eval", "pointmass", "--controller", "nope", "--episodes", "1"]) == 2
