"""The training loop behind ``hybrid-nav train``: episodes, metrics, held-out evaluation, resume.

One run writes into its output folder:

- ``checkpoint.npz``: the learner's weights and metadata (every ``checkpoint_every`` episodes, at
  the end, and when the run is stopped by SIGINT or SIGTERM, atomically), with the trainer's own
  state in ``extra`` so ``--resume`` can go on;
- ``metrics.jsonl``: one line per training episode, ``episode``, ``steps``, ``return``,
  ``success``, ``wall_s`` (plus the learner's logged scalars);
- ``eval.jsonl``: every ``eval_every`` episodes, the success rate (and mean steps, return) of the
  greedy policy on a fixed set of held-out seeds, never used for training;
- ``learning_curve.png``: return and success (moving averages) over episodes, eval success;
- ``config.yaml``: the learner's config and the run's options.

Seeds: training episode ``e`` of a run with seed ``S`` resets its env with the seed derived from
``(S, e)``; evaluation uses seeds derived from ``(S, 10**6 + i)``, disjoint from training. The
learner's generator is derived from ``S`` and saved in the checkpoint, so a run stopped and
resumed from its last checkpoint ends with the same metrics as one run straight through (as far
as the environment itself is deterministic after a reset; the pure-numpy tasks are).

Parallel training (``TrainOptions.collector``, behind ``--workers N``): a
:class:`~hybrid_nav.neural.parallel.Collector` collects the training episodes in rounds of N
with a one-round lag while this process learns (:mod:`hybrid_nav.neural.parallel` gives the
schedule); evaluations and checkpoints come at the round ends, and a checkpoint also keeps
the acting state the round in flight was collected with, so ``resume`` collects that round
again and ends as one run straight through. Without a collector the loop is the one-process
one above, unchanged.

Stopping: the run holds a lock on its folder (:class:`hybrid_nav.outdir.OutputFolder`); a folder
with a checkpoint is continued only with ``resume`` or replaced with ``overwrite``. The first
SIGINT or SIGTERM during a training episode or an evaluation lets it finish, then saves a
checkpoint and raises :class:`TrainingStopped`; during the learner's :meth:`~hybrid_nav.neural.
base.Learner.pretrain` (teacher trials, pre-training) it stops at once and saves a checkpoint
marked ``pretrain_done: false`` with whatever :meth:`~hybrid_nav.neural.base.Learner.
pretrain_progress` the learner kept, from which ``resume`` runs the rest of the pretraining. A
second signal stops at once (the last checkpoint stays). A torn last line of ``metrics.jsonl``
or ``eval.jsonl`` (a process killed mid-write) is dropped on resume and its episode redone.
"""

from __future__ import annotations

import json
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from hybrid_nav.errors import CheckpointError, UsageError
from hybrid_nav.fileio import atomic_write_text, save_figure_png
from hybrid_nav.neural.base import (
    Learner,
    apply_overrides,
    config_from_dict,
    config_to_dict,
    learner_class,
)
from hybrid_nav.neural.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from hybrid_nav.neural.parallel import (
    CollectJob,
    Collector,
    CollectorSpec,
    InProcessCollector,
    check_parallel_learner,
    explore_seed,
)
from hybrid_nav.outdir import OutputFolder

EVAL_SEED_OFFSET = 10**6


def episode_seed(seed: int, episode: int) -> int:
    """The env seed of training episode ``episode`` (``EVAL_SEED_OFFSET + i`` for eval)."""
    return int(np.random.SeedSequence([int(seed), int(episode)]).generate_state(1)[0])


@dataclass
class TrainOptions:
    """One ``hybrid-nav train`` run."""

    learner: str
    task: str
    out: Path
    episodes: int | None = None
    """Training episodes (default: the learner config's ``episodes``)."""
    seed: int = 0
    overrides: list[str] = field(default_factory=list)
    resume: bool = False
    eval_every: int | None = None
    """Evaluate every this many episodes (default: the config's ``eval_every``, else 50)."""
    eval_episodes: int | None = None
    """Held-out episodes per evaluation (default: the config's ``eval_episodes``, else 20)."""
    checkpoint_every: int = 50
    """Save a checkpoint every this many episodes (and at the end, and when stopped)."""
    overwrite: bool = False
    """Replace the run already in ``out`` (its outputs are removed first)."""
    progress: bool = True
    worlds: list[Any] | None = None
    """World specs to train on (``--scenario`` gives one, ``--worlds N`` N sampled ones): training
    episode ``e`` runs on world ``e % len(worlds)``, evaluation episode ``i`` on ``i % len``."""
    max_episode_steps: int | None = None
    """Episode limit passed to the task (default: the task's own)."""
    collector: Callable[[CollectorSpec], Collector] | None = None
    """Parallel training (``--workers N``): builds the :class:`~hybrid_nav.neural.parallel.
    Collector` that collects the episodes in rounds of its ``workers`` while this process
    learns (see :mod:`hybrid_nav.neural.parallel`). None: one process, each episode collected
    and learnt from in turn."""


TRAIN_FINISHED = ("checkpoint.npz",)
TRAIN_OUTPUTS = (
    "checkpoint.npz",
    "metrics.jsonl",
    "eval.jsonl",
    "learning_curve.png",
    "config.yaml",
)


class TrainingStopped(KeyboardInterrupt):
    """A training run stopped by SIGINT or SIGTERM after saving its checkpoint."""

    def __init__(self, signum: int, episode: int, path: Path) -> None:
        super().__init__(
            f"stopped by {signal.Signals(signum).name} at episode {episode}; checkpoint {path}"
        )
        self.signum, self.episode, self.path = signum, episode, path


class _PretrainStop(BaseException):
    """Raised from the signal handler to leave a learner's pretraining at once."""


class _Signals:
    """SIGINT/SIGTERM while training: the first is remembered (``at_once``: raised as
    :class:`_PretrainStop`), the second raises KeyboardInterrupt. Installed only in the main
    thread; the previous handlers come back on exit."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self.at_once = False
        self._old: dict[int, Any] = {}

    def _handle(self, signum: int, frame: Any) -> None:
        if self.signum is not None:
            raise KeyboardInterrupt
        self.signum = signum
        if self.at_once:
            raise _PretrainStop
        import sys

        print(
            f"\nhybrid-nav: {signal.Signals(signum).name}: saving a checkpoint after this "
            f"episode (again to stop at once)",
            file=sys.stderr,
            flush=True,
        )

    def __enter__(self) -> _Signals:
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc: Any) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


def checkpoint_path(out: Path) -> Path:
    return Path(out) / "checkpoint.npz"


def obs_layout_of(env: Any) -> list[str]:
    """The env's observation layout (its ``obs_layout`` names, else ``obs[i]`` per entry)."""
    layout = getattr(env, "obs_layout", None)
    if layout:
        return list(layout)
    space = env.observation_space
    if hasattr(space, "spaces"):  # a Dict space (goal-conditioned tasks)
        return [
            f"{k}[{i}]" for k, sub in space.spaces.items() for i in range(int(np.prod(sub.shape)))
        ]
    return [f"obs[{i}]" for i in range(int(np.prod(space.shape)))]


class _Envs:
    """One env per world, built on first use (PyBullet worlds are costly to build)."""

    def __init__(
        self, task: str, worlds: list[Any] | None, max_steps: int | None, env_id: str | None = None
    ) -> None:
        self.task, self.worlds, self.max_steps = task, worlds or [None], max_steps
        self.env_id = env_id
        self._envs: dict[int, Any] = {}

    def get(self, index: int) -> Any:
        from hybrid_nav.tasks import make_env

        k = index % len(self.worlds)
        if k not in self._envs:
            kwargs = {} if self.max_steps is None else {"max_steps": self.max_steps}
            self._envs[k] = make_env(self.task, self.worlds[k], env_id=self.env_id, **kwargs)
        return self._envs[k]

    def close(self) -> None:
        for env in self._envs.values():
            env.close()


def evaluate_learner(
    learner: Learner, env_for: Callable[[int], Any], seed: int, episodes: int
) -> dict[str, float]:
    """Greedy policy (no exploration, no learning) on ``episodes`` held-out seeds."""
    stats = [
        learner.run_episode(
            env_for(i), episode_seed(seed, EVAL_SEED_OFFSET + i), explore=False, learn=False
        )
        for i in range(episodes)
    ]
    return _summary(stats)


def _summary(stats: list[Any]) -> dict[str, float]:
    """Success rate, mean steps and mean return of evaluation episodes."""
    return {
        "success": float(np.mean([s.success for s in stats])),
        "mean_steps": float(np.mean([s.steps for s in stats])),
        "mean_return": float(np.mean([s.ret for s in stats])),
    }


def _read_jsonl(path: Path, below: int) -> list[dict[str, Any]]:
    """The lines of ``path`` whose ``episode`` is below ``below`` (what a checkpoint covers). A
    torn last line (a write cut short) is dropped; a bad line before it is a one-line
    :class:`CheckpointError`."""
    if not path.exists():
        return []
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise CheckpointError(
            f"{path}: cannot read ({type(exc).__name__}); pass --overwrite to train afresh"
        ) from None
    rows = []
    last = max((i for i, line in enumerate(lines) if line.strip()), default=-1)
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
            episode = row["episode"]
            if isinstance(episode, bool) or not isinstance(episode, int):
                raise TypeError
        except (ValueError, KeyError, TypeError):
            if i == last:
                break  # torn by an interrupted write: its episode is redone
            raise CheckpointError(
                f"{path}: line {i + 1}: expected a JSON object with an integer 'episode'"
            ) from None
        if episode < below:
            rows.append(row)
    return rows


def _trainer_state(ckpt: Checkpoint, path: Path) -> dict[str, Any]:
    """The trainer's state in a checkpoint to resume from (one-line error without it)."""
    state = ckpt.extra.get("trainer")
    ok = (
        isinstance(state, dict)
        and isinstance(state.get("episode"), int)
        and not isinstance(state.get("episode"), bool)
        and state["episode"] >= 0
        and isinstance(state.get("wall_s", 0.0), int | float)
        and isinstance(state.get("pretrain", {}), dict)
    )
    if not ok or not isinstance(state, dict):
        raise CheckpointError(
            f"{path}: no trainer state (extra.trainer with episode, wall_s), "
            f"so it cannot be resumed; pass --overwrite to train afresh"
        )
    return state


def _jsonl(rows: list[dict[str, Any]]) -> str:
    return "".join(json.dumps(r, sort_keys=True) + "\n" for r in rows)


def train(opts: TrainOptions) -> dict[str, Any]:
    """Run (or resume) a training run; returns the summary also stored in the checkpoint.
    Stopped by SIGINT/SIGTERM, it saves a checkpoint and raises :class:`TrainingStopped`."""
    cls = learner_class(opts.learner)
    if opts.task not in cls.tasks:
        raise UsageError(
            f"--task {opts.task}: learner '{opts.learner}' trains on {', '.join(cls.tasks)}"
        )
    if int(opts.checkpoint_every) < 1:
        raise UsageError("--checkpoint-every: expected a positive number of episodes")
    out = Path(opts.out)
    ckpt_file = checkpoint_path(out)
    if opts.resume and not ckpt_file.exists():
        raise UsageError(f"--resume: no checkpoint in {out} to resume from")
    with OutputFolder(
        out,
        finished=TRAIN_FINISHED,
        outputs=TRAIN_OUTPUTS,
        overwrite=opts.overwrite,
        resume=opts.resume,
        hint="pass --resume to continue it or --overwrite to replace it",
    ):
        return _train(opts, cls, out, ckpt_file)


def _train(opts: TrainOptions, cls: type[Learner], out: Path, ckpt_file: Path) -> dict[str, Any]:
    config = cls.default_config(opts.task)
    resumed: Checkpoint | None = None
    trainer: dict[str, Any] = {}
    if opts.resume:
        resumed = load_checkpoint(ckpt_file, learner=opts.learner, phase=opts.task)
        trainer = _trainer_state(resumed, ckpt_file)
        config = config_from_dict(cls.Config, resumed.config, where=str(ckpt_file))
    config = apply_overrides(config, opts.overrides)
    episodes = int(opts.episodes if opts.episodes is not None else getattr(config, "episodes", 500))
    eval_every = int(opts.eval_every or getattr(config, "eval_every", 50))
    eval_episodes = int(opts.eval_episodes or getattr(config, "eval_episodes", 20))
    if episodes < 1 or eval_every < 1 or eval_episodes < 1:
        raise UsageError("--episodes: expected a positive number of episodes")

    envs = _Envs(opts.task, opts.worlds, opts.max_episode_steps, cls.task_envs.get(opts.task))
    layout = obs_layout_of(envs.get(0))
    learner = cls(config, layout, np.random.default_rng(np.random.SeedSequence([opts.seed, 7])))
    start, wall0 = 0, 0.0
    pretrain_logs: dict[str, Any] = {}
    pretrain_done = False
    if resumed is not None:
        if resumed.obs_layout != layout:
            raise CheckpointError(f"{ckpt_file}: trained on another observation layout")
        pretrain_done = bool(trainer.get("pretrain_done", True))
        start = int(trainer["episode"])
        wall0 = float(trainer.get("wall_s", 0.0))
        if pretrain_done:
            learner.load_state_dict(resumed.weights)
            learner.load_extra_state(resumed.extra.get("learner", {}))
            pretrain_logs = dict(trainer.get("pretrain", {}))
        else:  # stopped during pretraining: a fresh learner (the same seed) takes its progress
            start = 0
            learner.load_pretrain_progress(
                trainer.get("pretrain_progress") or {}, _prefixed(resumed.weights, _PROGRESS)
            )
    collector: Collector | None = None
    acting0: dict[str, np.ndarray] | None = None
    if opts.collector is not None:
        check_parallel_learner(cls, config)
        if resumed is not None and pretrain_done:  # the acting state of the round in flight
            acting0 = _prefixed(resumed.weights, _ACTING) or None
        collector = opts.collector(
            CollectorSpec(
                learner=opts.learner,
                config=config_to_dict(config),
                obs_layout=layout,
                task=opts.task,
                env_id=cls.task_envs.get(opts.task),
                worlds=opts.worlds,
                max_steps=opts.max_episode_steps,
            )
        )
    try:
        return _train_loop(
            opts,
            cls,
            out,
            ckpt_file,
            config,
            learner,
            envs,
            layout,
            start,
            wall0,
            pretrain_logs,
            pretrain_done,
            episodes,
            eval_every,
            eval_episodes,
            collector,
            acting0,
        )
    finally:
        if collector is not None:
            collector.close()


def _train_loop(
    opts: TrainOptions,
    cls: type[Learner],
    out: Path,
    ckpt_file: Path,
    config: Any,
    learner: Learner,
    envs: _Envs,
    layout: list[str],
    start: int,
    wall0: float,
    pretrain_logs: dict[str, Any],
    pretrain_done: bool,
    episodes: int,
    eval_every: int,
    eval_episodes: int,
    collector: Collector | None,
    acting0: dict[str, np.ndarray] | None,
) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    metrics_file, eval_file = out / "metrics.jsonl", out / "eval.jsonl"
    metrics = _read_jsonl(metrics_file, start)
    evals = _read_jsonl(eval_file, start + 1)
    atomic_write_text(metrics_file, _jsonl(metrics))
    atomic_write_text(eval_file, _jsonl(evals))
    parallel = (
        {} if collector is None else {"workers": collector.workers, "collector": collector.backend}
    )
    atomic_write_text(
        out / "config.yaml",
        yaml.safe_dump(
            {
                "learner": opts.learner,
                "task": opts.task,
                "seed": opts.seed,
                "episodes": episodes,
                "eval_every": eval_every,
                "eval_episodes": eval_episodes,
                "checkpoint_every": int(opts.checkpoint_every),
                "worlds": len(opts.worlds or [None]),
                **parallel,
                "config": config_to_dict(config),
            },
            sort_keys=False,
        ),
    )

    t0 = time.perf_counter() - wall0

    def save(episode: int, acting: dict[str, np.ndarray] | None = None) -> None:
        """The checkpoint after ``episode`` episodes; ``acting``: the acting state the round
        in flight was collected with (parallel training), for ``--resume`` to collect it
        again."""
        recent = metrics[-100:]
        summary = {
            "episodes": episode,
            "steps": int(sum(m["steps"] for m in metrics)),
            "success_last_100": float(np.mean([m["success"] for m in recent])) if recent else 0.0,
            "eval": evals[-1] if evals else None,
            "wall_s": round(time.perf_counter() - t0, 3),
        }
        weights = learner.state_dict()
        if acting is not None:
            weights.update({_ACTING + k: v for k, v in acting.items()})
        save_checkpoint(
            ckpt_file,
            Checkpoint(
                learner=opts.learner,
                phase=opts.task,
                weights=weights,
                obs_layout=layout,
                config=config_to_dict(config),
                seed=opts.seed,
                metrics=summary,
                extra={
                    "learner": learner.extra_state(),
                    "trainer": {
                        "episode": episode,
                        "wall_s": summary["wall_s"],
                        "pretrain": pretrain_logs,
                        "pretrain_done": True,
                        **parallel,
                    },
                },
            ),
        )

    def save_pretrain_stop(weights: dict[str, np.ndarray], extra: dict[str, Any]) -> None:
        """A checkpoint of a run stopped in pretraining: the learner as it was before, the
        pretraining's progress beside it."""
        info, arrays = learner.pretrain_progress()
        wall = round(time.perf_counter() - t0, 3)
        save_checkpoint(
            ckpt_file,
            Checkpoint(
                learner=opts.learner,
                phase=opts.task,
                weights={**weights, **{_PROGRESS + k: v for k, v in arrays.items()}},
                obs_layout=layout,
                config=config_to_dict(config),
                seed=opts.seed,
                metrics={
                    "episodes": 0,
                    "steps": 0,
                    "success_last_100": 0.0,
                    "eval": None,
                    "wall_s": wall,
                    "pretrain_done": False,
                },
                extra={
                    "learner": extra,
                    "trainer": {
                        "episode": 0,
                        "wall_s": wall,
                        "pretrain": {},
                        "pretrain_done": False,
                        "pretrain_progress": info,
                    },
                },
            ),
        )

    from tqdm import tqdm

    with _Signals() as signals:
        if not pretrain_done:
            weights0 = {k: np.array(v, copy=True) for k, v in learner.state_dict().items()}
            extra0 = json.loads(json.dumps(learner.extra_state()))
            signals.at_once = True
            try:
                pretrain_logs = learner.pretrain(envs.get(0)) or {}
            except _PretrainStop:
                signals.at_once = False
                envs.close()
                save_pretrain_stop(weights0, extra0)
                raise TrainingStopped(int(signals.signum or signal.SIGINT), 0, ckpt_file) from None
            finally:
                signals.at_once = False
            if signals.signum is not None:  # the signal came as the pretraining ended
                save(start)
                envs.close()
                raise TrainingStopped(signals.signum, start, ckpt_file)
            if pretrain_logs:
                save(start)  # the pretraining is not lost to a stop before the first episodes
        bar = tqdm(
            range(start, episodes),
            initial=start,
            total=episodes,
            disable=not opts.progress,
            desc=f"train {opts.learner}/{opts.task}",
            unit="ep",
        )
        try:
            with open(metrics_file, "a") as mf, open(eval_file, "a") as ef:
                if collector is not None:
                    _rounds(
                        opts,
                        learner,
                        envs,
                        collector,
                        acting0,
                        start,
                        episodes,
                        eval_every,
                        eval_episodes,
                        metrics,
                        evals,
                        mf,
                        ef,
                        save,
                        signals,
                        bar,
                        t0,
                        ckpt_file,
                    )
                for ep in bar if collector is None else ():
                    stats = learner.run_episode(envs.get(ep), episode_seed(opts.seed, ep))
                    row = {
                        "episode": ep,
                        "steps": stats.steps,
                        "return": round(stats.ret, 6),
                        "success": stats.success,
                        "wall_s": round(time.perf_counter() - t0, 3),
                    }
                    row.update({k: round(float(v), 6) for k, v in stats.logs.items()})
                    metrics.append(row)
                    mf.write(json.dumps(row, sort_keys=True) + "\n")
                    mf.flush()
                    done = ep + 1
                    if done % eval_every == 0 or done == episodes:
                        ev = {
                            "episode": done,
                            **evaluate_learner(learner, envs.get, opts.seed, eval_episodes),
                        }
                        evals.append(ev)
                        ef.write(json.dumps(ev, sort_keys=True) + "\n")
                        ef.flush()
                    if (
                        done % opts.checkpoint_every == 0
                        or done == episodes
                        or signals.signum is not None
                    ):
                        save(done)
                    if signals.signum is not None:
                        raise TrainingStopped(signals.signum, done, ckpt_file)
                    recent = metrics[-50:]
                    bar.set_postfix(
                        success=f"{np.mean([m['success'] for m in recent]):.2f}",
                        eval=f"{evals[-1]['success']:.2f}" if evals else "-",
                    )
        finally:
            bar.close()
            envs.close()
            if metrics or evals:
                plot_learning_curve(
                    metrics, evals, out / "learning_curve.png", f"{opts.learner} on {opts.task}"
                )
    if start >= episodes:
        save(episodes, acting=acting0)
    return load_checkpoint(ckpt_file).metrics


_PROGRESS = "__pretrain__/"
"""Prefix of the pretraining-progress arrays in a checkpoint of a run stopped in pretraining."""

_ACTING = "__acting__/"
"""Prefix of the acting state the round in flight was collected with (parallel training)."""


def _rounds(
    opts: TrainOptions,
    learner: Any,
    envs: _Envs,
    collector: Collector,
    acting0: dict[str, np.ndarray] | None,
    start: int,
    episodes: int,
    eval_every: int,
    eval_episodes: int,
    metrics: list[dict[str, Any]],
    evals: list[dict[str, Any]],
    mf: Any,
    ef: Any,
    save: Callable[..., None],
    signals: _Signals,
    bar: Any,
    t0: float,
    ckpt_file: Path,
) -> None:
    """Parallel training's rounds (:mod:`hybrid_nav.neural.parallel`): round r + 1 is
    submitted with the acting state of the moment round r arrives, then round r's episodes
    join the buffer in episode order with their updates; evaluations and checkpoints at the
    round ends where ``eval_every`` / ``checkpoint_every`` is crossed."""
    n = int(collector.workers)

    def jobs(first: int) -> list[CollectJob]:
        return [
            CollectJob(i, episode_seed(opts.seed, i), explore_seed(opts.seed, i))
            for i in range(first, min(first + n, episodes))
        ]

    def crossed(done: int, k: int, got: int) -> bool:
        return done // k > (done - got) // k

    state = acting0 or learner.acting_state()
    ep = start
    if ep < episodes:
        collector.submit(jobs(ep), state)
    while ep < episodes:
        got = collector.results()
        done = ep + len(got)
        state = learner.acting_state()
        if done < episodes:
            collector.submit(jobs(done), state)  # collected while this round is learnt from
        for c in got:
            logs = learner.learn_from(c.data, c.stats, envs.get(c.job.index))
            row = {
                "episode": c.job.index,
                "steps": c.stats.steps,
                "return": round(c.stats.ret, 6),
                "success": c.stats.success,
                "wall_s": round(time.perf_counter() - t0, 3),
            }
            row.update({k: round(float(v), 6) for k, v in {**c.stats.logs, **logs}.items()})
            metrics.append(row)
            mf.write(json.dumps(row, sort_keys=True) + "\n")
        mf.flush()
        bar.update(len(got))
        if crossed(done, eval_every, len(got)) or done == episodes:
            ev = {
                "episode": done,
                **_summary(
                    collector.evaluate(
                        [
                            CollectJob(i, episode_seed(opts.seed, EVAL_SEED_OFFSET + i), 0)
                            for i in range(eval_episodes)
                        ],
                        learner.acting_state(),
                    )
                ),
            }
            evals.append(ev)
            ef.write(json.dumps(ev, sort_keys=True) + "\n")
            ef.flush()
        if (
            crossed(done, opts.checkpoint_every, len(got))
            or done == episodes
            or signals.signum is not None
        ):
            save(done, acting=state)  # a resume with more episodes collects as here
        if signals.signum is not None:
            raise TrainingStopped(signals.signum, done, ckpt_file)
        recent = metrics[-50:]
        bar.set_postfix(
            success=f"{np.mean([m['success'] for m in recent]):.2f}",
            eval=f"{evals[-1]['success']:.2f}" if evals else "-",
        )
        ep = done


def in_process_collector(workers: int) -> Callable[[CollectorSpec], Collector]:
    """A :attr:`TrainOptions.collector` factory: the rounds of ``workers`` episodes collected
    in this process (:class:`~hybrid_nav.neural.parallel.InProcessCollector`), the reference
    schedule of ``--workers`` without Ray."""

    def make(spec: CollectorSpec) -> Collector:
        cls = learner_class(spec.learner)
        config = config_from_dict(cls.Config, spec.config)
        spare = cls(config, spec.obs_layout, np.random.default_rng(0))
        envs = _Envs(spec.task, spec.worlds, spec.max_steps, spec.env_id)
        return _ClosingCollector(InProcessCollector(spare, envs.get, workers), envs)

    return make


class _ClosingCollector:
    """An :class:`InProcessCollector` that closes its envs with itself."""

    def __init__(self, inner: InProcessCollector, envs: _Envs) -> None:
        self.inner, self.envs = inner, envs
        self.workers, self.backend = inner.workers, inner.backend

    def submit(self, jobs: list[CollectJob], state: dict[str, np.ndarray]) -> None:
        self.inner.submit(jobs, state)

    def results(self) -> list[Any]:
        return self.inner.results()

    def evaluate(self, jobs: list[CollectJob], state: dict[str, np.ndarray]) -> list[Any]:
        return self.inner.evaluate(jobs, state)

    def close(self) -> None:
        self.envs.close()


def _prefixed(weights: dict[str, np.ndarray], prefix: str) -> dict[str, np.ndarray]:
    return {k[len(prefix) :]: v for k, v in weights.items() if k.startswith(prefix)}


def plot_learning_curve(
    metrics: list[dict[str, Any]],
    evals: list[dict[str, Any]],
    path: Path,
    title: str,
    window: int = 50,
    marks: dict[int, str] | None = None,
    extra_evals: dict[str, tuple[list[float], list[float]]] | None = None,
) -> None:
    """Return and success (moving averages over ``window`` episodes) and held-out success;
    ``marks`` draws a labelled vertical line at those episodes (e.g. resumes), ``extra_evals``
    more success curves (label -> (episodes, success)) beside the held-out eval."""

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    eps = np.array([m["episode"] + 1 for m in metrics])
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    if len(eps):
        ret = np.array([m["return"] for m in metrics], dtype=float)
        suc = np.array([m["success"] for m in metrics], dtype=float)
        k = max(1, min(window, len(eps)))
        kernel = np.ones(k) / k
        ax1.plot(eps, ret, color="0.8", lw=0.6, label="episode")
        ax1.plot(eps[k - 1 :], np.convolve(ret, kernel, "valid"), color="C0", label=f"mean of {k}")
        ax2.plot(
            eps[k - 1 :],
            np.convolve(suc, kernel, "valid"),
            color="C0",
            label=f"training (mean of {k})",
        )
    if evals:
        ax2.plot(
            [e["episode"] for e in evals],
            [e["success"] for e in evals],
            "o-",
            color="C3",
            label="held-out eval (greedy)",
        )
    for label, (xs, ys) in (extra_evals or {}).items():
        ax2.plot(xs, ys, "s--", color="C2", label=label)
    for ep, label in (marks or {}).items():
        for ax in (ax1, ax2):
            ax.axvline(ep, color="0.4", ls=":", lw=1)
        ax1.text(
            ep,
            0.03,
            f" {label}",
            fontsize=7,
            va="bottom",
            color="0.2",
            transform=ax1.get_xaxis_transform(),
            bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1},
        )
    ax1.set_ylabel("return")
    ax1.legend(loc="upper left" if marks else "lower right", fontsize=8)
    ax2.set_ylabel("success rate")
    ax2.set_ylim(-0.05, 1.05)
    ax2.set_xlabel("episode")
    ax2.legend(loc="upper left" if extra_evals else "lower right", fontsize=8)
    ax1.set_title(title)
    fig.tight_layout()
    save_figure_png(fig, path)
