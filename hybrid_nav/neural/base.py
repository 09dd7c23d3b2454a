"""The learner contract, and the registry of learners by name.

A learner is one class in one file of ``neural/``, readable top to bottom, with a config
model (``neural/configs/NAME.py``, torch-free) whose defaults are the shipped configuration (a
description on every field, a comment on every choice the seed leaves open).
The trainer (``neural/train.py``, behind ``hybrid-nav train``) and the learned controller
(``neural/controller.py``, behind the controller registry) drive every learner through this
interface only::

    learner = SomeLearner(config, obs_layout, rng)
    learner.reset()                                    # an episode starts
    action = learner.act(obs, explore=True)            # the env's action (np.ndarray)
    learner.observe(Transition(obs, action, r, obs2, terminated, truncated, info))
    learner.end_episode(info)
    weights = learner.state_dict(); learner.load_state_dict(weights)
    extra = learner.extra_state(); learner.load_extra_state(extra)   # JSON: rng, schedules

Learners never read ground truth: ``info`` carries only what the task reports for scoring
(``is_success``); shaping a learner with privileged ``info`` keys is for ``*_oracle`` learners.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

import numpy as np

from hybrid_nav.config import Config, validate_config
from hybrid_nav.config import apply_overrides as _apply_overrides
from hybrid_nav.errors import UsageError

C = TypeVar("C", bound=Config)

LEARNERS: dict[str, str] = {
    # name: "module:Class" (imported only when used, so listing names imports no torch)
    "actor_critic": "hybrid_nav.neural.actor_critic:PlaceCellActorCritic",
    "cacla": "hybrid_nav.neural.cacla:Cacla",
    "gaussian_ac": "hybrid_nav.neural.gaussian_ac:GaussianActorCritic",
    "homing": "hybrid_nav.neural.homing:HomingLearner",
    "mac": "hybrid_nav.neural.mac:ModularActorCritic",
    "sac_her": "hybrid_nav.neural.sac_her:SacHer",
    "sarsa": "hybrid_nav.neural.sarsa:SarsaDocking",
}
"""Learner name -> entry point. A new learner is one class and one line here."""


@dataclass
class Transition:
    """One environment step as the learner sees it."""

    obs: np.ndarray
    action: np.ndarray
    reward: float
    next_obs: np.ndarray
    terminated: bool
    truncated: bool
    info: dict[str, Any] = field(default_factory=dict)


@dataclass
class EpisodeStats:
    """What one episode gave: its length, return, success and the learner's last logs."""

    steps: int
    ret: float
    success: bool
    logs: dict[str, float] = field(default_factory=dict)


class Learner:
    """Base class of every learner (see the module docstring for the call sequence)."""

    name: ClassVar[str] = ""
    tasks: ClassVar[tuple[str, ...]] = ()
    """The tasks (``approach``, ``dock``, ...) this learner can be trained on."""
    Config: ClassVar[type[Config]] = Config
    """A :class:`hybrid_nav.config.Config` in a torch-free module (``neural/configs/``); its
    defaults reproduce the shipped checkpoint."""
    task_envs: ClassVar[dict[str, str]] = {}
    """Task name -> Gymnasium id, where the learner trains on its own variant of a task
    (absent: the task's env in ``hybrid_nav.tasks.TASK_IDS``)."""
    phase_specs: ClassVar[dict[str, str]] = {}
    """Phase -> the name of its observation in ``hybrid_nav.tasks.spec.VARIANT_SPECS``, where
    the learner sees a phase through other sensors than the phase's own
    :class:`~hybrid_nav.tasks.spec.PhaseSpec` (absent: ``PHASE_SPECS[phase]``)."""

    @classmethod
    def default_config(cls, task: str) -> Any:
        """The config a run on ``task`` starts from (default: ``Config()`` for every task)."""
        return cls.Config()

    @classmethod
    def checkpoint_config(cls, config: dict[str, Any]) -> dict[str, Any]:
        """A checkpoint's stored config, completed so that an older file acts as it was
        trained (default: as stored; a learner whose new fields' defaults would change an old
        file's behaviour fills them with their off values)."""
        return dict(config)

    def __init__(self, config: Any, obs_layout: list[str], rng: np.random.Generator) -> None:
        self.config = config
        self.obs_layout = list(obs_layout)
        self.rng = rng

    def reset(self) -> None:
        """An episode starts (clear traces, remember nothing of the last one)."""

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        raise NotImplementedError

    def observe(self, t: Transition) -> dict[str, float]:
        """Learn from one step (online). Returns scalars worth logging (e.g. ``td_error``)."""
        return {}

    def end_episode(self, info: dict[str, Any]) -> None:
        """An episode ended (decay schedules, off-line updates)."""

    def state_dict(self) -> dict[str, np.ndarray]:
        raise NotImplementedError

    def load_state_dict(self, weights: dict[str, np.ndarray]) -> None:
        raise NotImplementedError

    def extra_state(self) -> dict[str, Any]:
        """JSON-able state beyond the weights that resuming needs (generator, schedules)."""
        return {"rng": self.rng.bit_generator.state}

    def load_extra_state(self, extra: dict[str, Any]) -> None:
        if "rng" in extra:
            self.rng.bit_generator.state = extra["rng"]

    def pretrain(self, env: Any) -> dict[str, Any]:
        """Called once before the first training episode of a fresh run (not on resume): off-line
        stages such as teacher trials, forward-kinematics pre-training or a PCA episode. Its
        effect must live in the weights or :meth:`extra_state`. Returns figures to log."""
        return {}

    def run_episode(self, env: Any, seed: int, explore: bool = True,
                    learn: bool = True) -> EpisodeStats:
        """One episode of ``env`` from ``env.reset(seed=seed)``: act, and when ``learn``,
        observe every transition. Learners with another loop (several collecting agents,
        hindsight relabelling at the end) override this."""
        obs, info = env.reset(seed=seed)
        self.reset()
        total, steps, logs = 0.0, 0, {}
        while True:
            action = self.act(obs, explore=explore)
            next_obs, reward, terminated, truncated, info = env.step(action)
            if learn:
                logs = self.observe(Transition(obs, action, float(reward), next_obs,
                                               bool(terminated), bool(truncated), info))
            total += float(reward)
            steps += 1
            obs = next_obs
            if terminated or truncated:
                break
        if learn:
            self.end_episode(info)
        logs = {**logs, **self.episode_logs(info, bool(terminated))}
        return EpisodeStats(steps, total, bool(info.get("is_success", False)), dict(logs))

    def episode_logs(self, info: dict[str, Any], terminated: bool) -> dict[str, float]:
        """Extra scalars for the episode's logs, from its last ``info`` and whether it
        terminated (rather than being cut by the time limit); none by default."""
        return {}


def learner_class(name: str) -> type[Learner]:
    """The learner registered as ``name``; a one-line :class:`UsageError` names the choices."""
    try:
        entry = LEARNERS[name]
    except KeyError:
        raise UsageError(f"unknown learner '{name}'; expected one of "
                         f"{', '.join(sorted(LEARNERS)) or 'none'}") from None
    module, cls = entry.split(":")
    return getattr(importlib.import_module(module), cls)


def config_to_dict(config: Any) -> dict[str, Any]:
    """A learner config as a plain dict (what checkpoints and ``config.yaml`` store)."""
    return config.model_dump()


def config_from_dict(cls: type[C], values: dict[str, Any], where: str = "config") -> C:
    """Build the learner config ``cls`` (a :class:`hybrid_nav.config.Config`) from ``values``.

    Args:
        cls: the config class.
        values: field -> value, e.g. a checkpoint's stored config (lists stand for tuples).
        where: what an error names first (the checkpoint's path).

    Raises:
        ConfigError: an unknown key or a value of the wrong type (one line).
    """
    return validate_config(cls, values, where=where)


def apply_overrides(config: C, overrides: list[str]) -> C:
    """``--set KEY=VALUE`` on a learner config: VALUE is YAML (``0.1``, ``true``, ``[1, 2]``)
    validated by the config's model; an unknown key, a wrong type or a null where the field
    takes none is a one-line :class:`ConfigError` (:func:`hybrid_nav.config.apply_overrides`)."""
    return _apply_overrides(config, overrides)
