"""One episode loop for every Gymnasium env and every policy.

``eval``, the learners, the trainer and ``bench/`` all step an env through
:func:`rollout_episode` (one episode) or :func:`rollout` (one per seed), so an episode means the
same thing everywhere: ``env.reset(seed=seed)``, then ``action = policy(obs)`` and
``env.step(action)`` until the env terminates or truncates it, or ``stop(info)`` says the
policy is done. What differs between callers is passed in as hooks: ``on_reset`` (a
controller's context, a learner's traces) and ``on_step`` (a learner observing each
transition, a recorder).

This module knows no simulator and no learner: it needs only the Gymnasium API.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

__all__ = ["Episode", "Policy", "Step", "rollout", "rollout_episode"]


class Policy(Protocol):
    """What :func:`rollout_episode` asks of a policy: an action for an observation."""

    def __call__(self, obs: Any, /) -> Any: ...


@dataclass(frozen=True)
class Step:
    """One transition ``(s, a, r, s')`` as ``env.step`` returned it."""

    obs: Any
    action: Any
    reward: float
    next_obs: Any
    terminated: bool
    truncated: bool
    info: dict[str, Any]


@dataclass
class Episode:
    """One finished episode.

    Attributes:
        seed: the seed passed to ``env.reset``.
        steps: ``env.step`` calls made.
        ret: the undiscounted return (sum of rewards).
        success: ``info["is_success"]`` of the last step (False when absent).
        terminated: whether the env terminated it (rather than a time limit or ``stop``).
        info: the last ``info`` (of ``reset`` when no step was taken).
        wall_s: wall-clock seconds, reset included.
        cpu_s: CPU seconds of this process, reset included.
        logs: scalars a caller adds (learner losses, distances); empty by default.
    """

    seed: int
    steps: int
    ret: float
    success: bool
    terminated: bool
    info: dict[str, Any]
    wall_s: float
    cpu_s: float
    logs: dict[str, float] = field(default_factory=dict)


def rollout_episode(
    policy: Policy,
    env: Any,
    seed: int,
    *,
    on_reset: Callable[[Any, dict[str, Any]], None] | None = None,
    on_step: Callable[[Step], None] | None = None,
    stop: Callable[[dict[str, Any]], bool] | None = None,
    max_steps: int | None = None,
    stop_at_reset: bool = False,
    reset_options: dict[str, Any] | None = None,
) -> Episode:
    """Run one episode of ``env`` from ``env.reset(seed=seed)``.

    Args:
        policy: maps an observation to an action.
        env: a Gymnasium env (``reset(seed=)``, ``step(action)``).
        seed: the reset seed.
        on_reset: called with ``(obs, info)`` of the reset, before the first action.
        on_step: called with every :class:`Step`, in order.
        stop: called with each step's ``info``; True ends the episode (a controller that
            reports it is done).
        max_steps: an upper bound on steps besides the env's own limits (None: none).
        stop_at_reset: also ask ``stop`` with the reset's ``info`` (after ``on_reset``); True
            there ends the episode with no step (a controller that failed while planning at
            reset).
        reset_options: passed as ``env.reset(seed=seed, options=reset_options)`` when given
            (an env's own choice of start: a can placement, a start position, goals).

    Returns:
        The :class:`Episode`.
    """
    t0, c0 = time.perf_counter(), time.process_time()
    obs, info = (
        env.reset(seed=seed)
        if reset_options is None
        else env.reset(seed=seed, options=reset_options)
    )
    if on_reset is not None:
        on_reset(obs, info)
    total, steps, terminated = 0.0, 0, False
    done = stop_at_reset and stop is not None and stop(info)
    while not done and (max_steps is None or steps < max_steps):
        action = policy(obs)
        next_obs, reward, term, trunc, info = env.step(action)
        terminated, truncated = bool(term), bool(trunc)
        if on_step is not None:
            on_step(Step(obs, action, float(reward), next_obs, terminated, truncated, info))
        total += float(reward)
        steps += 1
        obs = next_obs
        if terminated or truncated or (stop is not None and stop(info)):
            break
    return Episode(
        seed=seed,
        steps=steps,
        ret=total,
        success=bool(info.get("is_success", False)),
        terminated=terminated,
        info=dict(info),
        wall_s=time.perf_counter() - t0,
        cpu_s=time.process_time() - c0,
    )


def rollout(
    policy: Policy,
    env: Any | Callable[[int], Any],
    seeds: Iterable[int] | Sequence[int],
    **hooks: Any,
) -> list[Episode]:
    """One :func:`rollout_episode` per seed, in order.

    Args:
        policy: maps an observation to an action.
        env: one env for every episode, or a function of the episode's index (0, 1, ...)
            giving that episode's env (a different world each).
        seeds: the reset seeds, one episode each.
        **hooks: ``on_reset``, ``on_step``, ``stop``, ``max_steps``, ``stop_at_reset`` and
            ``reset_options`` of :func:`rollout_episode`.

    Returns:
        The episodes, in the order of ``seeds``.
    """
    env_for = env if callable(env) and not hasattr(env, "step") else (lambda _i: env)
    return [rollout_episode(policy, env_for(i), int(seed), **hooks) for i, seed in enumerate(seeds)]
