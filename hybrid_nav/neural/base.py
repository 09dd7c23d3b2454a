"""The learner contract, and the learners' registry entries (``registry("learner")``).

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

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

import numpy as np

from hybrid_nav.config import Config, validate_config
from hybrid_nav.config import apply_overrides as _apply_overrides
from hybrid_nav.errors import UsageError
from hybrid_nav.neural.configs import LEARNER_CONFIGS
from hybrid_nav.registry import RegistryError, Spec, current_source, registry, summary_of
from hybrid_nav.rollout import Step, rollout_episode

C = TypeVar("C", bound=Config)

_BUILTIN_LEARNERS: tuple[tuple[str, str, tuple[str, ...], str], ...] = (
    # name, "module:Class" (imported only when used, so listing names imports no torch),
    # the tasks it trains on (the class's ``tasks``), the class docstring's first line
    (
        "actor_critic",
        "hybrid_nav.neural.actor_critic:PlaceCellActorCritic",
        ("approach",),
        "Place cells -> critic C and eight action cells; TD learning with guidance (module doc).",
    ),
    (
        "cacla",
        "hybrid_nav.neural.cacla:Cacla",
        ("reach", "grasp"),
        "CACLA with 1-3 actor/critic pairs, replay, FK pre-training, agents and joint pain.",
    ),
    (
        "gaussian_ac",
        "hybrid_nav.neural.gaussian_ac:GaussianActorCritic",
        ("pointmass",),
        "Actor N(mu(s), sigma(s)) over the 2-D force and critic v(s), updated every step.",
    ),
    (
        "homing",
        "hybrid_nav.neural.homing:HomingLearner",
        ("homing",),
        "Seed 002's combined actor/value network with two eligibility traces (module docstring).",
    ),
    (
        "mac",
        "hybrid_nav.neural.mac:ModularActorCritic",
        ("approach",),
        "Two actor-critics: camera (X, Y) -> {U, D, PL, PR}, base (P, T) -> {F, B, RL, RR}.",
    ),
    (
        "sac_her",
        "hybrid_nav.neural.sac_her:SacHer",
        ("reach", "push"),
        "SAC (twin Q, V with target, automatic entropy) + HER, on goal-conditioned dict obs.",
    ),
    (
        "sarsa",
        "hybrid_nav.neural.sarsa:SarsaDocking",
        ("dock",),
        "Navarro-Guerrero's SARSA docking network: W (6 x L) maps state to action strength.",
    ),
)
"""The package's learners. A new one is one class and one line here (or, outside the package,
the :func:`learner` decorator in a plugin, or an entry point of the group
``hybrid_nav.learners``)."""


def register_builtins() -> None:
    """Register :data:`_BUILTIN_LEARNERS` as ``learner`` specs (the learner registry's
    builtins): ``phases`` are the tasks, ``params`` the config model's entry point (a
    torch-free module of :mod:`hybrid_nav.neural.configs`)."""
    reg = registry("learner")
    for name, entry, tasks, summary in _BUILTIN_LEARNERS:
        reg.register(
            Spec(
                "learner", name, entry, summary=summary, phases=tasks, params=LEARNER_CONFIGS[name]
            )
        )


def learner(name: str, tasks: list[str] | tuple[str, ...]) -> Callable[[type], type]:
    """Class decorator (``hybrid_nav.learner``): register a :class:`Learner` subclass as learner
    ``name`` trained on ``tasks`` (``hybrid-nav train NAME --task TASK``). A task that is a
    phase with a :class:`~hybrid_nav.sensing.phases.PhaseSpec` makes it that phase's controller too.

    Raises:
        RegistryError: not a Learner subclass, no tasks, or ``name`` taken by another source.
    """
    tasks = tuple(tasks)
    if not tasks or not all(isinstance(t, str) and t for t in tasks):
        raise RegistryError(f"learner '{name}': expected tasks=[TASK, ...] (non-empty names)")

    def deco(cls: type) -> type:
        if not (isinstance(cls, type) and issubclass(cls, Learner)):
            raise RegistryError(
                f"learner '{name}': {cls!r} is not a subclass of hybrid_nav.neural.base.Learner"
            )
        cls.name, cls.tasks = name, tasks
        registry("learner").register(
            Spec(
                "learner",
                name,
                cls,
                summary=summary_of(cls),
                phases=tasks,
                source=current_source(cls),
            )
        )
        return cls

    return deco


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
    """Phase -> the name of its observation in ``hybrid_nav.sensing.phases.VARIANT_SPECS``, where
    the learner sees a phase through other sensors than the phase's own
    :class:`~hybrid_nav.sensing.phases.PhaseSpec` (absent: ``PHASE_SPECS[phase]``)."""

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

    def pretrain_progress(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """What a :meth:`pretrain` stopped part-way (by a signal, raised from inside it) has
        done that :meth:`load_pretrain_progress` can take up: (JSON-able dict, named arrays).
        The default keeps nothing: a resumed run pretrains from the start."""
        return {}, {}

    def load_pretrain_progress(self, info: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        """Take up :meth:`pretrain_progress` of a stopped run, on a fresh learner built as that
        one was; the next :meth:`pretrain` goes on from there."""

    def run_episode(
        self, env: Any, seed: int, explore: bool = True, learn: bool = True
    ) -> EpisodeStats:
        """One episode of ``env`` from ``env.reset(seed=seed)``: act, and when ``learn``,
        observe every transition. Learners with another loop (several collecting agents,
        hindsight relabelling at the end) override this."""
        last: list[dict[str, float]] = [{}]  # the last transition's logs

        def observe(step: Step) -> None:
            if learn:
                last[0] = self.observe(
                    Transition(
                        step.obs,
                        step.action,
                        step.reward,
                        step.next_obs,
                        step.terminated,
                        step.truncated,
                        step.info,
                    )
                )

        episode = rollout_episode(
            lambda obs: self.act(obs, explore=explore),
            env,
            seed,
            on_reset=lambda _obs, _info: self.reset(),
            on_step=observe,
        )
        info = episode.info
        if learn:
            self.end_episode(info)
        logs = {**last[0], **self.episode_logs(info, episode.terminated)}
        return EpisodeStats(episode.steps, episode.ret, episode.success, dict(logs))

    def episode_logs(self, info: dict[str, Any], terminated: bool) -> dict[str, float]:
        """Extra scalars for the episode's logs, from its last ``info`` and whether it
        terminated (rather than being cut by the time limit); none by default."""
        return {}


def registered_learner(name: str) -> Spec:
    """The spec of learner ``name``; a one-line :class:`UsageError` names the choices."""
    spec = registry("learner").find(name)
    if spec is None:
        raise UsageError(
            f"unknown learner '{name}'; expected one of "
            f"{', '.join(registry('learner').keys()) or 'none'}"
        )
    return spec


def learner_class(name: str) -> type[Learner]:
    """The learner registered as ``name`` (imported now); a one-line :class:`UsageError` names
    the choices, a :class:`~hybrid_nav.registry.RegistryError` an entry that does not import."""
    return registered_learner(name).load()


def learner_tasks(name: str) -> tuple[str, ...]:
    """The tasks of learner ``name``: its spec's (no import), else (an entry point that names
    only its class) the class's ``tasks``."""
    spec = registered_learner(name)
    return spec.phases or tuple(getattr(spec.load(), "tasks", ()))


def learner_summary(name: str) -> str:
    """The one-line summary of learner ``name`` (its spec's, else its class docstring's)."""
    spec = registered_learner(name)
    return spec.summary or summary_of(spec.load())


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
