"""One executor for many episodes: in this process, or as Ray tasks on this machine or a cluster.

:func:`make_executor` picks the backend from ``--workers N`` and ``--address``:

- ``workers == 1`` with ``address == "local"`` (the default): :class:`InProcessExecutor`, the
  plain loop over :func:`~hybrid_nav.runner.episode.run_episode` in this process. Ray is not
  imported.
- ``workers > 1`` or an ``address``: :class:`RayExecutor`. ``"local"`` starts Ray in this
  process bound to 127.0.0.1 with ``num_cpus=workers``; ``HOST:PORT`` joins a running cluster
  (``ray start --head``). At most ``workers`` episodes run at once. :func:`make_executor`
  starts a local Ray on a thread and runs the first episodes in this process meanwhile, so
  Ray's start (seconds) costs no episode time.

Every episode is one :class:`EpisodeJob` (a scenario, the episode's own seed and its index) and
runs as one Ray task, so a result depends on the job only, never on which worker ran it or how
many there are: episode ``i`` of a run always has seed ``episode_seeds(seed, n)[i]``. A world
is built per episode anyway (:func:`run_episode`), and Ray reuses its worker processes, so an
actor per worker would save nothing but imports, which a reused worker has already done.

A worker process that dies mid-episode (killed, out of memory, a crash in native code) is
retried once (``max_retries=1``); if the retry dies too, the episode's result is a failure
with code :data:`WORKER_DIED` and the rest go on. An exception raised by the episode itself is
not retried: it propagates, as it would in process.

Controllers that learn online across the episodes of a run (``persistent`` and ``learning``
or ``explore``) carry state from one episode to the next, so their episodes cannot be spread
over workers: :func:`check_parallel` refuses them with more than one worker.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import socket
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import hybrid_nav
from hybrid_nav.errors import UsageError
from hybrid_nav.runner.episode import EpisodeResult, run_episode
from hybrid_nav.scenario import Scenario

WORKER_DIED = "WORKER_DIED"
"""The failure code of an episode whose worker process died twice (first run and retry)."""

CONNECT_TIMEOUT_S = 3.0
"""How long to wait for a TCP connection to ``--address`` before calling it unreachable."""


@dataclass(frozen=True)
class EpisodeJob:
    """One episode to run.

    Attributes:
        scenario: the validated scenario.
        seed: the episode's own seed (``episode_seeds(run_seed, n)[index]``).
        index: the episode's index in its run.
        key: the caller's tag, handed back with the outcome (a sweep's cell and run seed).
        record_ticks: keep the per-tick records.
        top_view: render the arena from above at the start (for the path figure).
        options: further keyword arguments of :func:`~hybrid_nav.runner.episode.run_episode`.
        plugins: plugins to import before the episode (a worker process's registries start
            with the package's own entries only); set by :class:`RayExecutor`.
    """

    scenario: Scenario
    seed: int
    index: int
    key: Any = None
    record_ticks: bool = False
    top_view: bool = False
    options: dict[str, Any] = field(default_factory=dict)
    plugins: tuple[str, ...] = ()


@dataclass
class EpisodeOutcome:
    """A finished job: its result and the Ray node that ran it (None in process)."""

    job: EpisodeJob
    result: EpisodeResult
    node: str | None = None
    node_ip: str | None = None
    ran: bool = True
    """False when no result came back (:data:`WORKER_DIED`): ``result`` is then a failure
    record without phases, path or picture."""


@dataclass
class Executor:
    """Runs :class:`EpisodeJob` s; use as a context manager (``close`` releases Ray)."""

    workers: int = 1
    backend: str = field(default="inprocess", init=False)

    def imap(self, jobs: Iterable[EpisodeJob], ordered: bool = True) -> Iterator[EpisodeOutcome]:
        """Run ``jobs``, yielding each outcome as it is known: in the jobs' order with
        ``ordered``, else as they finish."""
        raise NotImplementedError

    def close(self) -> None:
        """Release what the executor holds (a Ray instance it started)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass
class InProcessExecutor(Executor):
    """The plain loop in this process: one job after another, in order.

    Args:
        kept: the run's controllers that live across its episodes (learning online).
        gui: open a PyBullet window.
        on_tick: called after every tree tick (:class:`~hybrid_nav.runner.episode.Tick`).
    """

    kept: dict[str, Any] | None = None
    gui: bool = False
    on_tick: Callable[[Any], Any] | None = None

    def imap(self, jobs: Iterable[EpisodeJob], ordered: bool = True) -> Iterator[EpisodeOutcome]:
        for job in jobs:
            res = run_episode(
                job.scenario,
                job.seed,
                index=job.index,
                gui=self.gui,
                record_ticks=job.record_ticks,
                kept=self.kept,
                top_view=job.top_view,
                on_tick=self.on_tick,
                **job.options,
            )
            yield EpisodeOutcome(job, res)


def _run_here(job: EpisodeJob) -> EpisodeResult:
    """One episode of ``job`` in this process, as a Ray task would run it."""
    return run_episode(
        job.scenario,
        job.seed,
        index=job.index,
        record_ticks=job.record_ticks,
        top_view=job.top_view,
        **job.options,
    )


def _run_job(job: EpisodeJob) -> tuple[EpisodeResult, str]:
    """The Ray task: one episode, and the id of the node that ran it."""
    import ray

    if job.plugins:
        from hybrid_nav.plugins import load_plugin

        for ref in job.plugins:
            load_plugin(ref)
    return _run_here(job), ray.get_runtime_context().get_node_id()


def loaded_plugins() -> tuple[str, ...]:
    """The plugins this process has imported (absolute file paths or module names: the
    scenario's ``plugins:`` and ``--plugin``), for the workers to import too."""
    try:
        from hybrid_nav import plugins
    except ImportError:
        return ()
    return tuple(getattr(plugins, "_LOADED", {}))


def parse_address(address: str) -> tuple[str, int] | None:
    """``"local"`` -> None; ``HOST:PORT`` -> ``(host, port)``; anything else is a
    :class:`UsageError`."""
    if address == "local":
        return None
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise UsageError(
            f"--address {address}: expected 'local' or HOST:PORT of a Ray head "
            f"node (ray start --head --port PORT)"
        )
    return host.strip("[]"), int(port)


def check_reachable(address: str, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    """A :class:`UsageError` unless a TCP connection to ``HOST:PORT`` opens within
    ``timeout_s``."""
    hp = parse_address(address)
    if hp is None:
        return
    try:
        with socket.create_connection(hp, timeout=timeout_s):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        if isinstance(exc, TimeoutError | socket.timeout):
            reason = f"no answer within {timeout_s:g} s"
        raise UsageError(
            f"--address {address}: cannot reach a Ray head node there "
            f"({reason}); start one with 'ray start --head --port "
            f"{hp[1]}'"
        ) from None


@dataclass
class RayExecutor(Executor):
    """Episodes as Ray tasks, at most ``workers`` at once.

    Args:
        workers: the bound on episodes running at once (``local``: also Ray's CPUs).
        address: ``"local"`` (start Ray here, bound to 127.0.0.1) or ``HOST:PORT`` of a running
            cluster's head node.
    """

    address: str = "local"
    start_in_background: bool = False
    _started: bool = field(default=False, init=False, repr=False)
    _remote: Any = field(default=None, init=False, repr=False)
    _node_ips: dict[str, str] = field(default_factory=dict, init=False, repr=False)
    _up: threading.Event = field(default_factory=threading.Event, init=False, repr=False)
    _keep: threading.Event = field(default_factory=threading.Event, init=False, repr=False)
    _start_error: BaseException | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        self.backend = "ray"
        check_reachable(self.address)
        if self.address != "local":  # something answers TCP but not as Ray: 2 tries
            os.environ.setdefault("RAY_gcs_server_port_wait_time_s", "2")
        import ray

        if self.start_in_background and self.address == "local" and not ray.is_initialized():
            # Ray's processes die with the thread that started them (their parent-death
            # signal), so the thread stays until close()
            threading.Thread(target=self._start_and_keep, daemon=True, name="ray-start").start()
        else:
            self._start()

    def _start_and_keep(self) -> None:
        try:
            self._start()
        except BaseException as exc:  # handed to the caller by _wait_up
            self._start_error = exc
            self._up.set()
            return
        self._keep.wait()

    def _wait_up(self) -> None:
        self._up.wait()
        if self._start_error is not None:
            raise self._start_error

    def _start(self) -> None:
        import ray

        kwargs: dict[str, Any] = dict(
            include_dashboard=False,
            logging_level=logging.ERROR,
            log_to_driver=False,
            configure_logging=True,
        )
        if ray.is_initialized():  # someone else's Ray in this process: use it, leave it be
            pass
        elif self.address == "local":
            # the workers import this very hybrid_nav (a source tree on sys.path, not an
            # installed copy of another version)
            root = str(Path(hybrid_nav.__file__).resolve().parents[1])
            path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
            ray.init(
                num_cpus=self.workers,
                _node_ip_address="127.0.0.1",
                runtime_env={"env_vars": {"PYTHONPATH": path}},
                **kwargs,
            )
            self._started = True
        else:
            try:
                ray.init(address=self.address, **kwargs)
            except (
                ConnectionError,
                RuntimeError,
                TimeoutError,
                ray.exceptions.RayError,
            ) as exc:  # refused, versions, authentication
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                raise UsageError(
                    f"--address {self.address}: cannot join the Ray cluster "
                    f"({type(exc).__name__}: {first[:160]}); is it a Ray head "
                    f"of the same Ray version, and is its auth token this "
                    f"machine's (~/.ray/auth_token or RAY_AUTH_TOKEN_PATH)?"
                ) from None
            self._started = True
        self._remote = ray.remote(max_retries=1, num_cpus=1)(_run_job)
        self._node_ips = {n["NodeID"]: n.get("NodeManagerAddress", "") for n in ray.nodes()}
        self._up.set()

    def imap(self, jobs: Iterable[EpisodeJob], ordered: bool = True) -> Iterator[EpisodeOutcome]:
        import ray
        from ray.exceptions import RayTaskError

        extra = loaded_plugins()
        pending = [dataclasses.replace(job, plugins=extra) if extra else job for job in jobs]
        pending.reverse()
        inflight: dict[Any, tuple[int, EpisodeJob, float]] = {}
        ready: dict[int, EpisodeOutcome] = {}
        here: list[tuple[EpisodeJob, EpisodeResult]] = []
        while pending and not self._up.is_set():  # Ray still starting: run episodes here
            job = pending.pop()
            here.append((job, _run_here(job)))
        self._wait_up()
        node = ray.get_runtime_context().get_node_id() if here else ""
        for job, res in here:  # the first jobs, in order either way
            yield EpisodeOutcome(job, res, node, self._node_ip(node))
        submitted = next_out = len(here)
        while pending or inflight:
            while pending and len(inflight) < self.workers:
                job = pending.pop()
                inflight[self._remote.remote(job)] = (submitted, job, time.perf_counter())
                submitted += 1
            done, _ = ray.wait(list(inflight), num_returns=1)
            ref = done[0]
            k, job, t0 = inflight.pop(ref)
            try:
                res, node = ray.get(ref)
                outcome = EpisodeOutcome(job, res, node, self._node_ip(node))
            except RayTaskError as exc:  # the episode itself raised: as in process
                cause = getattr(exc, "cause", None)
                if isinstance(cause, BaseException):
                    raise cause from None
                raise
            except (
                ray.exceptions.WorkerCrashedError,
                ray.exceptions.NodeDiedError,
                ray.exceptions.ObjectLostError,
                ray.exceptions.LocalRayletDiedError,
            ) as exc:
                outcome = EpisodeOutcome(job, died(job, time.perf_counter() - t0, exc), ran=False)
            if not ordered:
                yield outcome
                continue
            ready[k] = outcome
            while next_out in ready:
                yield ready.pop(next_out)
                next_out += 1

    def _node_ip(self, node: str) -> str | None:
        if node not in self._node_ips:
            import ray

            self._node_ips = {n["NodeID"]: n.get("NodeManagerAddress", "") for n in ray.nodes()}
        return self._node_ips.get(node) or None

    def close(self) -> None:
        self._up.wait(timeout=120.0)  # a start still under way: let it finish, then stop it
        if self._started:
            import ray

            ray.shutdown()
            self._started = False
        self._keep.set()


def died(job: EpisodeJob, wall_s: float, exc: BaseException) -> EpisodeResult:
    """The failure record of an episode whose worker died on both tries."""
    reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return EpisodeResult(
        job.index,
        job.seed,
        False,
        [],
        0.0,
        max(wall_s, 1e-9),
        WORKER_DIED,
        failure_detail=f"the worker running it died twice ({type(exc).__name__}: {reason[:200]})",
    )


def check_workers(workers: int | None) -> None:
    """``--workers``: a positive integer (else a :class:`UsageError`)."""
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise UsageError(f"--workers {workers}: expected a positive number of workers")


def online_learners(scenario: Scenario) -> list[str]:
    """The phases whose controller learns across the episodes of a run (``persistent`` and
    ``learning`` or ``explore``): ``"phase (name)"`` each."""
    from hybrid_nav.controllers.base import controller_entry

    found = []
    for phase in type(scenario.controllers).model_fields:
        choice = getattr(scenario.controllers, phase)
        params = choice.params
        if not (params.get("learning") or params.get("explore")):
            continue
        cls = controller_entry(phase, choice.name).load()
        if getattr(cls, "persistent", False):
            found.append(f"{phase} ({choice.name})")
    return found


def check_parallel(scenario: Scenario, workers: int, where: str = "") -> None:
    """Refuse (:class:`UsageError`) more than one worker for a scenario whose controllers
    learn online across episodes (one episode's learning feeds the next)."""
    if workers <= 1:
        return
    learners = online_learners(scenario)
    if learners:
        prefix = f"{where}: " if where else ""
        raise UsageError(
            f"{prefix}--workers {workers}: controller {', '.join(learners)} "
            f"learns online across episodes; run it with --workers 1"
        )


def make_executor(
    workers: int | None = 1,
    address: str = "local",
    *,
    kept: dict[str, Any] | None = None,
    gui: bool = False,
    on_tick: Callable[[Any], Any] | None = None,
) -> Executor:
    """The executor for ``--workers`` and ``--address`` (see the module docstring).

    Args:
        workers: episodes at once; None: 1 locally, the cluster's CPUs with an address.
        address: ``"local"`` or ``HOST:PORT`` of a Ray head node.
        kept, gui, on_tick: for the in-process executor only (a GUI window and a tick
            observer need the episode in this process).

    Raises:
        UsageError: ``workers`` < 1, a malformed or unreachable address, or ``gui`` /
            ``on_tick`` with Ray.
    """
    check_workers(workers)
    parse_address(address)
    if address == "local" and (workers is None or workers == 1):
        return InProcessExecutor(1, kept=kept, gui=gui, on_tick=on_tick)
    if gui:
        raise UsageError("--gui: needs --workers 1 (the window is this process's)")
    if on_tick is not None:
        raise UsageError("on_tick: needs one worker in process (workers=1, address local)")
    if workers is None:
        check_reachable(address)
        ex = RayExecutor(1, address=address)
        import ray

        ex.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        return ex
    return RayExecutor(int(workers), address=address, start_in_background=True)


__all__ = [
    "WORKER_DIED",
    "EpisodeJob",
    "EpisodeOutcome",
    "Executor",
    "InProcessExecutor",
    "RayExecutor",
    "check_parallel",
    "check_reachable",
    "check_workers",
    "make_executor",
    "online_learners",
    "parse_address",
]
