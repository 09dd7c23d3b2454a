"""``ars_linear``: a learner registered with ``hybrid_nav.learner`` (Augmented Random Search).

Basic random search over a linear policy (Mania, Guy and Recht 2018, ARS V1-t): the force is
``a = clip(theta @ [obs, 1])``; each training episode draws ``directions`` perturbations
``delta`` and runs the policies ``theta +- noise * delta`` from the same reset (the trainer's
episode seed, so a pair differs only by its perturbation), then steps
``theta += step_size / (directions * std(returns)) * sum((R+ - R-) * delta)``.

Trained on ``pointmass`` (``hybrid-nav train ars_linear --task pointmass --out DIR``): a few
dozen episodes take the greedy return from about -300 (standing still) to a push towards the
goal. All randomness comes from the learner's generator.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import Field

import hybrid_nav
from hybrid_nav.neural.base import EpisodeStats


class ArsConfig(hybrid_nav.Config):
    """The learner's options (``--set KEY=VALUE``)."""

    episodes: int = Field(
        30, ge=1, description="Training episodes (each runs 2 x directions rollouts)."
    )
    eval_every: int = Field(
        10, ge=1, description="Episodes between held-out greedy evaluations (trainer)."
    )
    eval_episodes: int = Field(10, ge=1, description="Held-out episodes per evaluation.")
    directions: int = Field(2, ge=1, description="Perturbation directions per update.")
    step_size: float = Field(0.2, gt=0, description="Step of the normalised update.")
    noise: float = Field(0.3, gt=0, description="Perturbation scale.")


@hybrid_nav.learner("ars_linear", tasks=["pointmass"])
class ArsLinear(hybrid_nav.Learner):
    """Augmented random search over a linear policy on the observation (ARS V1-t)."""

    Config = ArsConfig

    def __init__(self, config: ArsConfig, obs_layout: list[str], rng: np.random.Generator) -> None:
        super().__init__(config, obs_layout, rng)
        self.theta = np.zeros((2, len(obs_layout) + 1))

    def _action(self, theta: np.ndarray, obs: np.ndarray) -> np.ndarray:
        features = np.append(np.asarray(obs, dtype=float).ravel(), 1.0)
        return np.clip(theta @ features, -1.0, 1.0).astype(np.float32)

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        return self._action(self.theta, obs)

    def _rollout(self, env: Any, seed: int, theta: np.ndarray) -> tuple[float, int, bool]:
        obs, info = env.reset(seed=seed)
        total, steps = 0.0, 0
        while True:
            obs, reward, terminated, truncated, info = env.step(self._action(theta, obs))
            total += float(reward)
            steps += 1
            if terminated or truncated:
                return total, steps, bool(info.get("is_success", False))

    def run_episode(
        self, env: Any, seed: int, explore: bool = True, learn: bool = True
    ) -> EpisodeStats:
        if not learn:
            ret, steps, success = self._rollout(env, seed, self.theta)
            return EpisodeStats(steps, ret, success)
        c = self.config
        deltas = self.rng.standard_normal((c.directions, *self.theta.shape))
        results = [
            (
                self._rollout(env, seed, self.theta + c.noise * d),
                self._rollout(env, seed, self.theta - c.noise * d),
            )
            for d in deltas
        ]
        plus = np.array([p[0] for p, _ in results])
        minus = np.array([m[0] for _, m in results])
        scale = float(np.std(np.concatenate([plus, minus]))) or 1.0
        self.theta = self.theta + c.step_size / (c.directions * scale) * np.tensordot(
            plus - minus, deltas, axes=1
        )
        rollouts = [r for pair in results for r in pair]
        return EpisodeStats(
            steps=sum(r[1] for r in rollouts),
            ret=float(np.mean([r[0] for r in rollouts])),
            success=bool(np.mean([r[2] for r in rollouts]) >= 0.5),
            logs={"reward_std": scale},
        )

    def state_dict(self) -> dict[str, np.ndarray]:
        return {"theta": self.theta.copy()}

    def load_state_dict(self, weights: dict[str, np.ndarray]) -> None:
        theta = np.asarray(weights["theta"], dtype=float)
        if theta.shape != self.theta.shape:
            raise ValueError(f"theta of shape {theta.shape}, expected {self.theta.shape}")
        self.theta = theta.copy()
