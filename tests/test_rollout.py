"""The one episode loop: hooks, stop rule and the episode record, on a real Gymnasium env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from hybrid_nav.rollout import Step, rollout, rollout_episode


def test_rollout_episode_runs_to_the_time_limit_and_calls_hooks() -> None:
    env = gym.make("CartPole-v1", max_episode_steps=20)
    seen: list[Step] = []
    resets: list[object] = []
    ep = rollout_episode(
        lambda obs: 0 if obs[2] > 0 else 1,
        env,
        3,
        on_reset=lambda obs, info: resets.append(obs),
        on_step=seen.append,
    )
    assert len(resets) == 1 and ep.steps == len(seen) and ep.seed == 3
    assert ep.ret == sum(s.reward for s in seen)
    assert seen[-1].terminated or seen[-1].truncated
    np.testing.assert_array_equal(seen[0].obs, resets[0])
    for a, b in zip(seen, seen[1:], strict=False):
        np.testing.assert_array_equal(a.next_obs, b.obs)


def test_stop_and_max_steps_end_an_episode_early() -> None:
    env = gym.make("CartPole-v1")
    assert rollout_episode(lambda obs: 0, env, 0, stop=lambda info: True).steps == 1
    assert rollout_episode(lambda obs: 0, env, 0, max_steps=2).steps == 2


def test_stop_at_reset_can_end_an_episode_before_its_first_step() -> None:
    env = gym.make("CartPole-v1")
    asked: list[dict] = []

    def stop(info: dict) -> bool:
        asked.append(info)
        return len(asked) >= 2  # not at reset; after the first step

    ep = rollout_episode(lambda obs: 0, env, 0, stop=stop, stop_at_reset=True)
    assert ep.steps == 1 and len(asked) == 2
    ep = rollout_episode(lambda obs: 0, env, 0, stop=lambda info: True, stop_at_reset=True)
    assert ep.steps == 0 and ep.ret == 0.0 and not ep.terminated


def test_reset_options_reach_the_env() -> None:
    env = gym.make("CartPole-v1")
    starts: list[object] = []
    rollout_episode(
        lambda obs: 0,
        env,
        0,
        reset_options={"low": 0.04, "high": 0.05},
        on_reset=lambda obs, info: starts.append(obs),
        max_steps=1,
    )
    assert np.all((np.asarray(starts[0]) >= 0.04) & (np.asarray(starts[0]) <= 0.05))


def test_rollout_is_one_episode_per_seed_and_seeded() -> None:
    env = gym.make("CartPole-v1")
    first = rollout(lambda obs: int(obs[3] > 0), env, [5, 6])
    again = rollout(lambda obs: int(obs[3] > 0), lambda i: gym.make("CartPole-v1"), [5, 6])
    assert [e.seed for e in first] == [5, 6]
    assert [(e.steps, e.ret) for e in first] == [(e.steps, e.ret) for e in again]
