"""sac_her: HER relabelling, the SAC targets, ArUco pose, checkpoints, and a run that learns."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hybrid_nav.neural.base import apply_overrides
from hybrid_nav.neural.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from hybrid_nav.neural.sac_her import (
    SacHer,
    SacHerConfig,
    export_policy,
    her_goals,
    q_target,
    relabel_episode,
    v_target,
)
from hybrid_nav.tasks import make_env

REACH = "hybrid_nav/ReachEE-v0"


@pytest.fixture(scope="module")
def reach_env():
    env = make_env("reach", env_id=REACH)
    yield env
    env.close()


def _layout(env) -> list[str]:
    from hybrid_nav.neural.train import obs_layout_of

    return obs_layout_of(env)


def _episode(env, seed: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    obs, _ = env.reset(seed=seed)
    ep = {
        "obs": [obs["observation"]],
        "ag": [obs["achieved_goal"]],
        "act": [],
        "rew": [],
        "done": [],
    }
    for _ in range(env.max_steps):
        a = rng.uniform(-1, 1, 3)
        obs, r, term, trunc, _ = env.step(a)
        ep["obs"].append(obs["observation"])
        ep["ag"].append(obs["achieved_goal"])
        ep["act"].append(a)
        ep["rew"].append(r)
        ep["done"].append(float(term))
    out = {k: np.asarray(v, np.float32) for k, v in ep.items()}
    out["goal"] = obs["desired_goal"]
    return out


def test_the_goal_itself_as_the_action_reaches_it_within_tolerance(reach_env):
    """The oracle action (the goal mapped into the action box) ends within 5 mm in a few
    steps: the env is solvable by the policy SAC should find (before the joint speed cap and
    the settle-hold, the arm was still ringing or in transit when the state was recorded)."""
    from hybrid_nav.tasks.ee_target import REACH_ACTION_BOX

    lo, hi = REACH_ACTION_BOX
    h = (hi - lo) / 2
    for seed in (11, 12, 13):
        obs, _ = reach_env.reset(seed=seed)
        a = (obs["desired_goal"].astype(float) - lo - h) / h
        for _ in range(3):
            obs, r, _, _, info = reach_env.step(a)
        assert info["distance"] < 0.005 and r == 0.0, (seed, info["distance"])


@pytest.mark.slow
def test_her_relabelled_reward_is_compute_reward_of_the_achieved_goal(reach_env):
    rng = np.random.default_rng(0)
    ep = _episode(reach_env, 3, rng)
    T, k = len(ep["act"]), 4
    batch = relabel_episode(ep, reach_env.compute_reward, k, "future", np.random.default_rng(1))
    assert len(batch["obs"]) == T * (1 + k)
    # the original transitions first, with the env's own rewards and goal
    np.testing.assert_allclose(batch["rew"][:T, 0], ep["rew"])
    assert np.all(batch["goal"][:T] == ep["goal"])
    # relabelled: r' = compute_reward(achieved_goal(s_{t+1}), g'), and g' is achieved later
    ag_next = np.repeat(ep["ag"][1:], k, axis=0)
    g = batch["goal"][T:]
    np.testing.assert_allclose(batch["rew"][T:, 0], reach_env.compute_reward(ag_next, g))
    np.testing.assert_allclose(batch["next_obs"][T:], np.repeat(ep["obs"][1:], k, axis=0))
    for t in range(T):
        for j in range(k):
            later = ep["ag"][t + 1 :]
            assert np.any(np.all(later == g[t * k + j], axis=1))
    # the last transition's future is s_T only: its relabelled reward is success (0)
    assert np.all(batch["rew"][T + (T - 1) * k :, 0] == 0.0)
    # 'segments': the four segment ends, the last one s_T
    seg = her_goals(ep["ag"], 4, "segments", np.random.default_rng(2))
    assert seg.shape == (T, 4, 3) and np.all(seg[:, -1] == ep["ag"][-1])


def test_sac_targets_on_a_hand_checked_batch():
    r = torch.tensor([-1.0, 0.0, -1.0])
    d = torch.tensor([0.0, 1.0, 0.0])
    v_next = torch.tensor([-2.0, -3.0, -150.0])
    # y = r + 0.99 (1 - d) V': -1 - 1.98, 0 (terminal), -1 - 148.5 clipped to -100
    np.testing.assert_allclose(
        q_target(r, d, v_next, 0.99, clip=True).numpy(), [-2.98, 0.0, -100.0], rtol=1e-6
    )
    np.testing.assert_allclose(
        q_target(r, d, v_next, 0.99, clip=False).numpy()[2], -149.5, rtol=1e-6
    )
    q1, q2 = torch.tensor([-1.0, -5.0]), torch.tensor([-2.0, -4.0])
    logp = torch.tensor([0.5, -1.0])
    # y_v = min(Q1, Q2) - alpha log pi with alpha 0.2: -2 - 0.1, -5 + 0.2
    np.testing.assert_allclose(v_target(q1, q2, logp, 0.2).numpy(), [-2.1, -4.8], rtol=1e-6)


def test_squashed_gaussian_log_likelihood_matches_torch_distributions():
    cfg = SacHerConfig(hidden=8)
    learner = SacHer(
        cfg,
        [f"observation[{i}]" for i in range(10)] + [f"desired_goal[{i}]" for i in range(3)],
        np.random.default_rng(0),
    )
    x = torch.randn(5, 13, generator=torch.Generator().manual_seed(0))
    a, logp = learner.actor.sample(x, torch.Generator().manual_seed(1))
    mu, log_std = learner.actor(x)
    u = torch.atanh(a.clamp(-0.999999, 0.999999))
    ref = torch.distributions.Normal(mu, log_std.exp()).log_prob(u).sum(-1)
    ref = ref - torch.log(1 - a.pow(2) + 1e-6).sum(-1)
    np.testing.assert_allclose(logp.detach().numpy(), ref.detach().numpy(), atol=1e-3)


def test_aruco_pose_of_the_cube_within_tolerance():
    env = make_env("push")
    try:
        errs = []
        for seed in range(4):
            obs, info = env.reset(seed=seed)
            assert info["marker_seen"]
            errs.append(np.linalg.norm(obs["achieved_goal"] - env.cube_position_oracle()))
        assert max(errs) < 0.006, errs  # seed 003 tolerance is 1 cm; the camera gives mm
        # moving the cube away moves the estimate with it (it is measured, not remembered)
        obs, _ = env.reset(seed=9)
        assert np.linalg.norm(obs["achieved_goal"] - env.cube_position_oracle()) < 0.006
    finally:
        env.close()


def _tiny(cfg: SacHerConfig, **kw) -> SacHerConfig:
    return apply_overrides(cfg, [f"{k}={v}" for k, v in kw.items()])


@pytest.mark.slow
def test_checkpoint_round_trip_and_export(reach_env, tmp_path):
    cfg = _tiny(SacHerConfig(), hidden=16, batch_size=32, learning_starts=50, updates_per_episode=3)
    layout = _layout(reach_env)
    a = SacHer(cfg, layout, np.random.default_rng(4))
    reach_env.max_steps = 20
    try:
        for s in range(3):
            a.run_episode(reach_env, s)
    finally:
        reach_env.max_steps = 50
    path = tmp_path / "c.npz"
    save_checkpoint(
        path,
        Checkpoint("sac_her", "reach", a.state_dict(), layout, extra={"learner": a.extra_state()}),
    )
    ck = load_checkpoint(path, learner="sac_her", phase="reach", obs_layout=layout)
    b = SacHer(cfg, layout, np.random.default_rng(99))
    b.load_state_dict(ck.weights)
    b.load_extra_state(ck.extra["learner"])
    obs, _ = reach_env.reset(seed=7)
    greedy = a.act(obs, explore=False)
    np.testing.assert_array_equal(greedy, b.act(obs, explore=False))
    assert b.buffer.size == a.buffer.size and b.env_steps == a.env_steps
    # both continue identically: same sampled batch, same update
    la, lb = a.update(), b.update()
    assert la == lb
    exported = tmp_path / "ship.npz"
    export_policy(str(path), str(exported))
    c = SacHer(cfg, layout, np.random.default_rng(5))
    c.load_state_dict(load_checkpoint(exported).weights)
    np.testing.assert_array_equal(greedy, c.act(obs, explore=False))
    assert exported.stat().st_size < path.stat().st_size / 3


def test_checkpoint_with_an_empty_buffer_loads(reach_env):
    """A run resumed from a checkpoint over ``checkpoint_buffer_max`` goes on with an empty
    buffer and, closed at once, writes an empty one: loading that for evaluation (bench,
    ``hybrid-nav eval``) gives the policy, not a crash."""
    cfg = _tiny(SacHerConfig(), hidden=16, batch_size=32, learning_starts=50, updates_per_episode=3)
    layout = _layout(reach_env)
    a = SacHer(cfg, layout, np.random.default_rng(4))
    weights = a.state_dict()
    assert len(weights["buffer.obs"]) == 0
    b = SacHer(cfg, layout, np.random.default_rng(9))
    b.load_state_dict(weights)
    assert b.buffer.size == 0
    obs, _ = reach_env.reset(seed=3)
    np.testing.assert_array_equal(a.act(obs, explore=False), b.act(obs, explore=False))


def test_the_default_push_run_checkpoints_keep_its_whole_buffer():
    """Exact resume of the default runs: what a run stores (1 + her_k transitions an env step,
    50-step episodes) fits under checkpoint_buffer_max, so no resume restarts from an empty
    buffer; and a buffer over the maximum is left out of the checkpoint (as documented)."""
    for task in SacHer.tasks:
        cfg = SacHer.default_config(task)
        stored = min(cfg.buffer_size, cfg.episodes * 50 * (1 + cfg.her_k))
        assert stored <= cfg.checkpoint_buffer_max, (task, stored)
    layout = [f"observation[{i}]" for i in range(4)] + [f"desired_goal[{i}]" for i in range(3)]
    cfg = _tiny(SacHerConfig(), hidden=8, checkpoint_buffer_max=10)
    a = SacHer(cfg, layout, np.random.default_rng(0))
    batch = {
        "obs": np.ones((10, 4)),
        "goal": np.ones((10, 3)),
        "act": np.ones((10, 3)),
        "rew": -np.ones((10, 1)),
        "next_obs": np.ones((10, 4)),
        "done": np.zeros((10, 1)),
    }
    a.buffer.add(batch)
    assert len(a.state_dict()["buffer.obs"]) == 10
    a.buffer.add(batch)
    assert "buffer.obs" not in a.state_dict()


def _final_distance(learner: SacHer, env, seeds) -> float:
    d = []
    for s in seeds:
        learner.run_episode(env, s, explore=False, learn=False)
        d.append(np.linalg.norm(env.arm.ee_pose()[0] - env.goal))
    return float(np.mean(d))


@pytest.mark.slow
def test_short_training_learns_to_reach_a_nearby_goal(reach_env):
    """Goals in a 4 cm box off the workspace centre, a 5 cm tolerance, 10-step episodes: after
    1,000 steps the greedy policy ends far closer than the untrained one on the same held-out
    seeds (at least halves the mean final distance)."""
    env = reach_env
    lo, hi = env.task.goal_low.copy(), env.task.goal_high.copy()
    env.task.goal_low = np.array([0.50, 0.10, 0.22])
    env.task.goal_high = np.array([0.54, 0.14, 0.26])
    env.max_steps = 10
    env.task.tolerance = 0.05
    try:
        cfg = _tiny(
            SacHerConfig(), hidden=64, batch_size=64, learning_starts=100, updates_per_episode=40
        )
        learner = SacHer(cfg, _layout(env), np.random.default_rng(0))
        held_out = range(1000, 1006)
        before = _final_distance(learner, env, held_out)
        for s in range(100):
            learner.run_episode(env, s)
        after = _final_distance(learner, env, held_out)
    finally:
        env.task.goal_low, env.task.goal_high = lo, hi
        env.max_steps, env.task.tolerance = 50, 0.005
    assert after < 0.5 * before, (before, after)


@pytest.mark.slow
def test_resumed_run_ends_with_the_same_metrics(tmp_path):
    """A run stopped after 2 episodes and resumed (optimisers, generators, buffer restored)
    writes the same metrics as one run straight through."""
    import json

    from hybrid_nav.neural.train import TrainOptions, train

    sets = ["hidden=16", "batch_size=16", "learning_starts=20", "updates_per_episode=3"]

    def run(out, episodes, resume=False):
        return train(
            TrainOptions(
                learner="sac_her",
                task="reach",
                out=out,
                episodes=episodes,
                overrides=sets,
                resume=resume,
                eval_every=3,
                eval_episodes=1,
                checkpoint_every=2,
                progress=False,
                max_episode_steps=10,
            )
        )

    run(tmp_path / "a", 3)
    run(tmp_path / "b", 2)
    run(tmp_path / "b", 3, resume=True)

    def rows(d):
        return [
            {k: v for k, v in json.loads(line).items() if k != "wall_s"}
            for line in (d / "metrics.jsonl").read_text().splitlines()
        ]

    assert rows(tmp_path / "a") == rows(tmp_path / "b")
    assert len(rows(tmp_path / "a")) == 3


def test_eval_reach_runs_the_shipped_sac_her_on_its_own_env(tmp_path):
    """`hybrid-nav eval reach --controller sac_her`: reach is a controller phase, but sac_her
    is no controller of it; eval runs the learner on its own ReachEE-v0."""
    import json

    from hybrid_nav.cli import main

    out = tmp_path / "e.json"
    assert (
        main(
            [
                "eval",
                "reach",
                "--controller",
                "sac_her",
                "--episodes",
                "2",
                "--seed",
                "12345",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    res = json.loads(out.read_text())
    assert res["controller"] == "sac_her" and res["episodes"] == 2 and res["mean_steps"] == 50
