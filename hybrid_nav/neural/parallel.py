"""What the parallel trainer asks of a learner and of a collector (no Ray, no simulator here).

``hybrid-nav train LEARNER --workers N`` (N > 1, or any ``--address``) splits a learner's
episode in three, so that collecting and learning run in different processes:

- :meth:`ParallelLearner.acting_state`: the arrays a copy of the learner needs to act as it
  does now (the actor, an input normaliser, an exploration scale, counters); small, sent to
  the collectors once per round;
- :meth:`ParallelLearner.collect_episode`: on a copy that loaded an acting state, one exploring
  episode without learning; its transitions come back as a :class:`Collected`;
- :meth:`ParallelLearner.learn_from`: in the learner's own process, the collected episode
  joins the replay buffer and the learner makes the updates that episode is worth.

A :class:`Collector` runs :class:`CollectJob` s with one acting state per round and hands
the results back in the jobs' order; :class:`InProcessCollector` is the loop in this process
(the reference the Ray collectors of :mod:`hybrid_nav.runner.parallel_train` must equal).

The schedule (:func:`hybrid_nav.neural.train.train` with a collector) is fixed by N and never
by timing: round r collects episodes ``rN .. rN + N - 1`` (env seeds as in a one-process run,
exploration seeds from :func:`explore_seed`); it is submitted when round r - 1's episodes
arrive, with the learner's acting state of that moment (after the updates of rounds
< r - 1), and the learner then adds round r - 1's episodes to its buffer in episode order and
makes their updates while round r is collected: a one-round lag. The trainer's held-out
evaluations run on the collectors as well (:meth:`Collector.evaluate`, greedy, after the round
in flight), with the acting state of the round end they belong to.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from hybrid_nav.neural.base import EpisodeStats


def explore_seed(seed: int, episode: int) -> int:
    """The seed of the exploration generators of training episode ``episode`` of a run with
    seed ``seed`` when it is collected apart from the learner (another stream than the env's
    :func:`~hybrid_nav.neural.train.episode_seed`)."""
    return int(np.random.SeedSequence([int(seed), int(episode), 1]).generate_state(1)[0])


@dataclass(frozen=True)
class CollectJob:
    """One episode to collect: its index in the run, its env seed and exploration seed."""

    index: int
    seed: int
    explore_seed: int


@dataclass
class Collected:
    """A collected episode: its job, its stats and the learner's payload (its transitions)."""

    job: CollectJob
    stats: EpisodeStats
    data: Any
    node: str | None = None
    """The Ray node that collected it (None in process)."""


@runtime_checkable
class ParallelLearner(Protocol):
    """A learner whose episodes can be collected apart from its updates."""

    def acting_state(self) -> dict[str, np.ndarray]:
        """What a collecting copy needs to act as this learner acts now."""
        ...

    def load_acting_state(self, state: dict[str, np.ndarray]) -> None:
        """Act as the learner whose :meth:`acting_state` ``state`` is."""
        ...

    def collect_episode(self, env: Any, seed: int, explore_seed: int) -> tuple[EpisodeStats, Any]:
        """One exploring episode from ``env.reset(seed=seed)`` with the exploration generators
        seeded by ``explore_seed``, learning nothing: its stats and its transitions."""
        ...

    def learn_from(self, data: Any, stats: EpisodeStats, env: Any) -> dict[str, float]:
        """Add a collected episode to the buffer and make its updates; returns the logs of
        the episode's metrics row (as ``run_episode``'s)."""
        ...


def check_parallel_learner(cls: type, config: Any) -> None:
    """A :class:`~hybrid_nav.errors.UsageError` unless learner class ``cls`` with ``config``
    can be trained with collectors (it implements :class:`ParallelLearner` and its
    ``parallel_refusal(config)`` finds nothing against the config)."""
    from hybrid_nav.errors import UsageError

    if not all(
        hasattr(cls, m)
        for m in ("acting_state", "load_acting_state", "collect_episode", "learn_from")
    ):
        raise UsageError(
            f"--workers: learner '{getattr(cls, 'name', cls.__name__)}' learns "
            f"from each step as it acts; parallel training needs an off-policy "
            f"learner with a replay buffer (sac_her, cacla)"
        )
    why = getattr(cls, "parallel_refusal", lambda _config: None)(config)
    if why:
        raise UsageError(f"--workers: {why}")


@dataclass(frozen=True)
class CollectorSpec:
    """What a collector needs to build its learner copies and envs (picklable)."""

    learner: str
    config: dict[str, Any]
    obs_layout: list[str]
    task: str
    env_id: str | None
    worlds: list[Any] | None
    max_steps: int | None


class Collector(Protocol):
    """Collects rounds of episodes (see the module docstring)."""

    workers: int
    backend: str

    def submit(self, jobs: list[CollectJob], state: dict[str, np.ndarray]) -> None:
        """Start collecting ``jobs`` (at most ``workers``) with the acting state ``state``."""
        ...

    def results(self) -> list[Collected]:
        """The submitted round's episodes, in the jobs' order (waits for them)."""
        ...

    def evaluate(self, jobs: list[CollectJob], state: dict[str, np.ndarray]) -> list[EpisodeStats]:
        """Greedy episodes (no exploration, no learning) with the acting state ``state``,
        spread over the workers after the round in flight; their stats in the jobs' order."""
        ...

    def close(self) -> None:
        """Release the collectors' processes and envs."""
        ...


@dataclass
class InProcessCollector:
    """The collectors' loop in this process, one episode after another (no parallelism):
    what any other :class:`Collector` must give for the same jobs and states.

    Args:
        learner: a spare learner of the run's class, config and layout (its own weights and
            generators are replaced per job).
        env_for: the env of episode ``index`` (a function of the index).
        workers: the round size N.
    """

    learner: Any
    env_for: Callable[[int], Any]
    workers: int = 1
    backend: str = field(default="inprocess", init=False)
    _jobs: list[CollectJob] = field(default_factory=list, init=False)
    _state: dict[str, np.ndarray] = field(default_factory=dict, init=False)

    def submit(self, jobs: list[CollectJob], state: dict[str, np.ndarray]) -> None:
        self._jobs, self._state = list(jobs), state

    def results(self) -> list[Collected]:
        out = [
            collect_one(self.learner, self.env_for(job.index), job, self._state)
            for job in self._jobs
        ]
        self._jobs = []
        return out

    def evaluate(self, jobs: list[CollectJob], state: dict[str, np.ndarray]) -> list[EpisodeStats]:
        return [evaluate_one(self.learner, self.env_for(job.index), job, state) for job in jobs]

    def close(self) -> None:
        """Nothing to release (the envs are the caller's)."""


def collect_one(learner: Any, env: Any, job: CollectJob, state: dict[str, np.ndarray]) -> Collected:
    """One job on a collecting copy: load ``state``, collect the episode."""
    learner.load_acting_state(state)
    stats, data = learner.collect_episode(env, job.seed, job.explore_seed)
    return Collected(job, stats, data)


def evaluate_one(
    learner: Any, env: Any, job: CollectJob, state: dict[str, np.ndarray]
) -> EpisodeStats:
    """One greedy episode on a collecting copy with the acting state ``state`` (what
    :func:`~hybrid_nav.neural.train.evaluate_learner` runs in the learner's process)."""
    learner.load_acting_state(state)
    stats: EpisodeStats = learner.run_episode(env, job.seed, explore=False, learn=False)
    return stats


__all__ = [
    "Collected",
    "CollectJob",
    "Collector",
    "CollectorSpec",
    "InProcessCollector",
    "ParallelLearner",
    "check_parallel_learner",
    "collect_one",
    "evaluate_one",
    "explore_seed",
]
