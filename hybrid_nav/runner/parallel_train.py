"""``hybrid-nav train ... --workers N``: the collecting agents as Ray actors.

Each of the N actors holds a copy of the learner (built from the run's config and observation
layout) and its own envs; per job it loads the round's acting state (sent once per round
through Ray's object store), collects one exploring episode and returns its transitions
(:class:`~hybrid_nav.neural.parallel.Collected`). Job ``i`` of a round goes to actor
``i mod N``; its result depends on the job and the acting state only, never on the actor, so
the schedule of :mod:`hybrid_nav.neural.parallel` gives the same run for the same N however
the actors are timed (and equals :func:`~hybrid_nav.neural.train.in_process_collector`'s).

Ray is started and joined as by :class:`~hybrid_nav.runner.executor.RayExecutor`: ``local``
starts it in this process bound to 127.0.0.1 with N CPUs; ``HOST:PORT`` joins a running
cluster (the actors then need hybrid_nav importable on every node). An actor process that dies
is restarted and its episode retried once; a second death stops the run with a one-line
error (the last checkpoint stays; ``--resume`` goes on from it).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

import numpy as np

from hybrid_nav.errors import HybridNavError
from hybrid_nav.neural.base import EpisodeStats
from hybrid_nav.neural.parallel import (
    Collected,
    CollectJob,
    Collector,
    CollectorSpec,
    collect_one,
    evaluate_one,
)
from hybrid_nav.runner.executor import RayExecutor, check_workers, loaded_plugins, parse_address


class CollectorDied(HybridNavError):
    """A collecting actor died on its episode twice (first run and retry)."""


class _CollectorActor:
    """One collecting agent (a Ray actor): a learner copy and its envs."""

    def __init__(self, spec: CollectorSpec, plugins: tuple[str, ...]) -> None:
        from hybrid_nav.neural.base import config_from_dict, learner_class
        from hybrid_nav.neural.train import _Envs

        if plugins:
            from hybrid_nav.plugins import load_plugin

            for ref in plugins:
                load_plugin(ref)
        cls = learner_class(spec.learner)
        self.learner = cls(
            config_from_dict(cls.Config, spec.config), spec.obs_layout, np.random.default_rng(0)
        )
        self.envs = _Envs(spec.task, spec.worlds, spec.max_steps, spec.env_id)

    def collect(self, job: CollectJob, state: dict[str, np.ndarray]) -> Collected:
        import ray

        got = collect_one(self.learner, self.envs.get(job.index), job, state)
        got.node = ray.get_runtime_context().get_node_id()
        return got

    def evaluate(self, job: CollectJob, state: dict[str, np.ndarray]) -> EpisodeStats:
        return evaluate_one(self.learner, self.envs.get(job.index), job, state)

    def close(self) -> None:
        self.envs.close()


class RayCollector:
    """N collecting actors on Ray (a :class:`~hybrid_nav.neural.parallel.Collector`).

    Args:
        spec: what the actors build (learner, config, layout, task, worlds).
        workers: the actors (the round size); None with an address: the cluster's CPUs.
        address: ``"local"`` or ``HOST:PORT`` of a Ray head node.
    """

    backend = "ray"

    def __init__(self, spec: CollectorSpec, workers: int | None, address: str = "local") -> None:
        import ray

        check_workers(workers)
        # Ray starts its workers 15 nice levels below its raylet (``worker_niceness``): on a
        # busy machine the actors would starve while this process waits for their episodes
        os.environ.setdefault("RAY_worker_niceness", "0")
        self._ray = RayExecutor(int(workers or 1), address=address)
        if workers is None:
            self._ray.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self.workers = self._ray.workers
        actor = ray.remote(num_cpus=1, max_restarts=1, max_task_retries=1)(_CollectorActor)
        plugins = loaded_plugins()
        self.actors: list[Any] = [actor.remote(spec, plugins) for _ in range(self.workers)]
        self._refs: list[Any] = []

    def submit(self, jobs: list[CollectJob], state: dict[str, np.ndarray]) -> None:
        import ray

        ref = ray.put(state)
        self._refs = [
            self.actors[i % self.workers].collect.remote(job, ref) for i, job in enumerate(jobs)
        ]

    def results(self) -> list[Collected]:
        refs, self._refs = self._refs, []
        return self._get(refs)

    def evaluate(self, jobs: list[CollectJob], state: dict[str, np.ndarray]) -> list[EpisodeStats]:
        """Greedy episodes on the actors, queued after the round in flight."""
        import ray

        ref = ray.put(state)
        return self._get(
            [self.actors[i % self.workers].evaluate.remote(job, ref) for i, job in enumerate(jobs)]
        )

    def _get(self, refs: list[Any]) -> list[Any]:
        import ray
        from ray.exceptions import RayActorError, RayTaskError

        try:
            return list(ray.get(refs))
        except RayTaskError as exc:  # the episode itself raised: as in process
            cause = getattr(exc, "cause", None)
            if isinstance(cause, BaseException):
                raise cause from None
            raise
        except RayActorError as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            raise CollectorDied(
                f"--workers: a collecting worker died twice on one episode "
                f"({type(exc).__name__}: {first[:160]}); the last checkpoint "
                f"stays, --resume goes on from it"
            ) from None

    def close(self) -> None:
        """Shut down the Ray this collector started or joined (its actors end with it; a
        round in flight is dropped); in someone else's Ray, kill the actors."""
        import ray

        if not self._ray._started and ray.is_initialized():
            for a in self.actors:
                ray.kill(a, no_restart=True)
        self.actors = []
        self._ray.close()


def ray_collector(
    workers: int | None, address: str = "local"
) -> Callable[[CollectorSpec], Collector]:
    """A :attr:`~hybrid_nav.neural.train.TrainOptions.collector` factory for ``--workers``
    and ``--address`` (checked here: one line, exit 2, for ``--workers 0`` or a malformed
    address)."""
    check_workers(workers)
    parse_address(address)

    def make(spec: CollectorSpec) -> Collector:
        return RayCollector(spec, workers, address)

    return make


def wants_collectors(workers: int | None, address: str) -> bool:
    """Whether ``--workers`` / ``--address`` ask for collecting actors (N > 1 or a cluster);
    ``--workers 1`` on this machine is the one-process loop."""
    return address != "local" or (workers or 1) > 1


__all__ = ["CollectorDied", "RayCollector", "ray_collector", "wants_collectors"]
