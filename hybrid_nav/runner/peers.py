"""Stable-Baselines3 peers of the learners: trained at a step budget, scored by the shared rollout.

A learner's figure is set beside an SB3 algorithm (PPO, SAC, DQN, ...) with its default
hyper-parameters and ``MlpPolicy``, trained on the same env for the same number of env steps,
then run greedily on the same held-out seeds through :func:`hybrid_nav.rollout.rollout`.
:func:`train_peer` is the one place that builds and trains such a peer; :func:`peer_policy` is
its greedy policy.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

__all__ = ["Peer", "peer_policy", "train_peer"]


@dataclass
class Peer:
    """A trained SB3 model and what its training cost.

    Attributes:
        model: the SB3 model.
        algo: the SB3 class name (``"PPO"``, ...).
        env_steps: the step budget it was trained for (``total_timesteps``).
        seed: its seed.
        wall_s: wall-clock seconds of training.
        cpu_s: CPU seconds of this process during training.
    """

    model: Any
    algo: str
    env_steps: int
    seed: int
    wall_s: float
    cpu_s: float

    def train_record(self) -> dict[str, Any]:
        """The training figures of a result (seconds rounded to 0.1)."""
        return {
            "algo": self.algo,
            "env_steps": self.env_steps,
            "seed": self.seed,
            "train_wall_s": round(self.wall_s, 1),
            "train_cpu_s": round(self.cpu_s, 1),
        }

    def policy(self) -> Any:
        """The greedy policy (:func:`peer_policy`)."""
        return peer_policy(self.model)


def peer_policy(model: Any) -> Any:
    """``obs -> action`` of an SB3 model, deterministic (``model.predict(obs,
    deterministic=True)[0]``)."""

    def act(obs: Any) -> Any:
        return model.predict(obs, deterministic=True)[0]

    return act


def train_peer(
    algo: str,
    env: Any,
    steps: int,
    seed: int,
    *,
    threads: int | None = 1,
    policy: str = "MlpPolicy",
    **kwargs: Any,
) -> Peer:
    """Build ``stable_baselines3.<algo>(policy, env, seed=seed, verbose=0, device="cpu",
    **kwargs)`` and train it for ``steps`` env steps.

    Args:
        algo: an SB3 algorithm class name (``"PPO"``, ``"SAC"``, ``"DQN"``, ...).
        env: the Gymnasium env to train on (left open).
        steps: the step budget (``total_timesteps``).
        seed: the model's seed.
        threads: torch threads for training (None: leave torch's setting alone); 1 on a shared
            machine, where a small MLP only contends for more.
        policy: the SB3 policy.
        **kwargs: further hyper-parameters (defaults otherwise).

    Returns:
        The :class:`Peer`.
    """
    import stable_baselines3
    import torch

    if threads is not None:
        torch.set_num_threads(threads)
    cls = getattr(stable_baselines3, algo)
    model = cls(policy, env, seed=seed, verbose=0, device="cpu", **kwargs)
    t0, c0 = time.perf_counter(), time.process_time()
    model.learn(total_timesteps=int(steps))
    return Peer(
        model=model,
        algo=algo,
        env_steps=int(steps),
        seed=seed,
        wall_s=time.perf_counter() - t0,
        cpu_s=time.process_time() - c0,
    )
