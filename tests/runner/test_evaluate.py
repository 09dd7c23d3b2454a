"""``hybrid_nav.runner.evaluate``: controllers and learners go through one loop and one summary,
and a learner's greedy episode there is the one its trainer evaluates with."""

from __future__ import annotations

import numpy as np

from hybrid_nav.neural.checkpoint import load_checkpoint, shipped_checkpoint
from hybrid_nav.neural.gaussian_ac import GaussianActorCritic
from hybrid_nav.rollout import Episode
from hybrid_nav.runner.evaluate import evaluate, learner_episode, run_episodes, summary
from hybrid_nav.tasks.pointmass import PointMassEnv


def _learner() -> GaussianActorCritic:
    from hybrid_nav.neural.base import config_from_dict
    from hybrid_nav.neural.configs.gaussian_ac import GaussianACConfig

    ck = load_checkpoint(
        shipped_checkpoint("gaussian_ac", "pointmass"),
        learner="gaussian_ac",
        phase="pointmass",
        obs_layout=PointMassEnv.obs_layout,
    )
    agent = GaussianActorCritic(
        config_from_dict(GaussianACConfig, ck.config), ck.obs_layout, np.random.default_rng(0)
    )
    agent.load_state_dict(ck.weights)
    return agent


def test_a_learner_episode_is_its_run_episode_with_the_last_info():
    agent, env = _learner(), PointMassEnv()
    ep = learner_episode(agent, env, 5)
    stats = agent.run_episode(env, 5, explore=False, learn=False)
    assert (ep.steps, ep.ret, ep.success) == (stats.steps, stats.ret, stats.success)
    assert ep.info["is_success"] == ep.success and ep.terminated == ep.success
    env.close()


def test_the_summary_of_both_paths_has_the_same_keys():
    learned = evaluate("pointmass", "gaussian_ac", 3, 10, progress=False)
    eps = run_episodes(
        lambda s: learner_episode(_learner(), PointMassEnv(), s), [10, 11, 12], "x", progress=False
    )
    again = summary("pointmass", "gaussian_ac", 10, learned["checkpoint"], eps, 0.0)
    strip = {"wall_seconds"}
    assert {k: v for k, v in learned.items() if k not in strip} == {
        k: v for k, v in again.items() if k not in strip
    }
    assert {"success_rate", "mean_steps", "mean_return", "episodes"} <= set(learned)
    empty = summary("dock", "scripted", 0, None, [], 0.0, {"ik_solve_rate": 1.0})
    assert empty["success_rate"] == 0.0 and empty["ik_solve_rate"] == 1.0
    one = Episode(
        seed=1,
        steps=4,
        ret=2.0,
        success=True,
        terminated=True,
        info={"distance_m": 0.25},
        wall_s=0.0,
        cpu_s=0.0,
    )
    assert summary("dock", "scripted", 1, None, [one, one], 1.0)["mean_final_distance_m"] == 0.25
