"""``hybrid-nav tune LEARNER --task T --space SPACE.yaml --out DIR``: Ray Tune with ASHA over a
learner's config, the best config then scored on held-out seeds.

SPACE.yaml has the shape of a sweep's ``random: space:`` (:class:`hybrid_nav.runner.sweep.
RandomSpec`, parsed by the sweep's own models): each key a field of the learner's config model
(:mod:`hybrid_nav.neural.configs`), each value a range or a list of choices::

    actor_lr: {low: 1.0e-5, high: 1.0e-2, log: true}   # log-uniform
    hidden: [32, 64, 128]                               # one of these
    gamma: {low: 0.9, high: 0.999}                      # uniform (integers when both are)

Everything is checked before any work (and without importing torch, Ray or PyBullet): the
learner and its task, every key (a field of the config model, not one of the trainer's
schedule keys ``episodes``, ``eval_every``, ``eval_episodes``), every bound and choice (through
the model's own validation), ``--trials``, ``--workers``, ``--address`` (reachable). A mistake
is one line, exit 2.

The run:

1. **Trials.** ``--trials N`` configs are drawn from the space with the sweep's generator
   (:func:`hybrid_nav.runner.sweep.draw_space`, seeded with ``--seed``), so the same seed
   gives the same configs. Each trial is one Ray Tune trial (1 CPU; at most ``--workers`` at
   once) that trains with :func:`hybrid_nav.neural.train.train`, the trainer of ``hybrid-nav
   train``, in ``DIR/trials/NNN/`` with run seed ``--seed``: it trains ``--eval-every``
   episodes at a time (each chunk resumes the last one's checkpoint, which the trainer makes
   bit-for-bit the same as a straight run) and reports the trainer's held-out evaluation
   (``success``, ``mean_return``, ``mean_steps``, at ``episodes``) to Tune after each.
2. **ASHA.** :class:`ray.tune.schedulers.ASHAScheduler` on ``--metric`` (``success``, the
   default, or ``mean_return``; max) with
   ``time_attr`` ``episodes``, ``max_t`` the episodes per trial, ``grace_period`` the first
   evaluation (``--grace-period``) and ``--reduction-factor``: at each rung a trial below the
   top 1/rf of the trials that reached it so far is stopped. With one worker the trials run in
   order, so the stops are reproducible; with more, which trial reaches a rung first depends on
   timing, and so may a stop (each trial's own reported numbers do not).
3. **Held out.** The best trial (run to the end; the highest last value of the metric, then
   the highest mean over its evaluations, then the lower index) is trained again from scratch
   with run seeds ``--seed + 500000 + k`` (``k < --held-out-runs``; the trials' run seed is
   ``--seed``, so no training or evaluation seed of a trial is reused) and each run's final
   greedy evaluation over ``--held-out-episodes`` episodes is its score; the means are the
   held-out success and return.

Outputs in ``DIR`` (written atomically): ``tune.json`` (every trial: config, reports, episodes
run, stopped early or not, error; the scheduler; the best config with its trial and held-out
scores; the ``train`` command that reproduces it), ``best.yaml`` (the best config's tuned
keys, for ``hybrid-nav train LEARNER --task T --config DIR/best.yaml``), ``curves.png`` (each
trial's evaluations of the metric over episodes, early stops marked), ``trials/NNN/`` and
``held_out/K/`` (each a ``train`` output folder) and ``ray/`` (Tune's own records).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hybrid_nav.errors import HybridNavError, UsageError

HELD_OUT_SEED_OFFSET = 500_000
"""Held-out run ``k`` of a tune seeded ``S`` trains and evaluates with run seed ``S + 500000 +
k``; the trials all use run seed ``S``."""

SCHEDULE_KEYS = ("episodes", "eval_every", "eval_episodes")
"""Learner config keys the trainer reads as its schedule: set with --episodes, --eval-every,
--eval-episodes, not tuned."""

METRICS = ("success", "mean_return")
"""What ``--metric`` may name: fields of the trainer's evaluations (both maximised)."""

TUNE_FINISHED = ("tune.json",)
TUNE_OUTPUTS = ("tune.json", "best.yaml", "curves.png")
TUNE_DIRS = ("trials", "held_out", "ray")


class TuneError(HybridNavError):
    """A mistake in a tune SPACE file: one line naming the file, the key and what was
    expected."""


@dataclass
class TuneOptions:
    """One ``hybrid-nav tune`` run (the CLI's options; see the module docstring).

    Attributes:
        learner: the learner's registered name.
        task: the task it trains on.
        space: the SPACE.yaml path.
        out: the output folder.
        trials: configs drawn from the space (Tune trials).
        episodes: training episodes per trial (None: the learner config's ``episodes``).
        seed: draws the configs and is every trial's run seed.
        workers: trials at once (Ray CPUs when local).
        address: ``local`` or ``HOST:PORT`` of a Ray head.
        eval_every: episodes between the trainer's evaluations, each one report to ASHA
            (None: the config's ``eval_every``).
        eval_episodes: held-out episodes per evaluation (None: the config's).
        grace_period: episodes before ASHA may stop a trial (None: ``eval_every``).
        reduction_factor: ASHA's reduction factor (> 1).
        metric: what ASHA and the choice of the best compare: ``success`` or
            ``mean_return`` of the trainer's evaluations.
        held_out_runs: fresh training runs of the best config for the held-out score.
        held_out_episodes: evaluation episodes of each held-out run (None: ``eval_episodes``).
        max_episode_steps: the task's episode limit (None: the task's own).
        overwrite: replace an earlier tune in ``out``.
        progress: a progress bar on stderr.
        command: the command line, kept in tune.json.
    """

    learner: str
    task: str
    space: str | Path
    out: str | Path
    trials: int = 8
    episodes: int | None = None
    seed: int = 0
    workers: int = 1
    address: str = "local"
    eval_every: int | None = None
    eval_episodes: int | None = None
    grace_period: int | None = None
    reduction_factor: float = 2.0
    metric: str = "success"
    held_out_runs: int = 3
    held_out_episodes: int | None = None
    max_episode_steps: int | None = None
    overwrite: bool = False
    progress: bool = True
    command: str = ""


@dataclass
class Plan:
    """What a validated tune runs: the space, the trials' configs and the schedule."""

    learner: str
    task: str
    space: dict[str, Any]
    space_doc: dict[str, Any]
    configs: list[dict[str, Any]]
    episodes: int
    eval_every: int
    eval_episodes: int
    grace_period: int
    held_out_episodes: int
    extra: dict[str, Any] = field(default_factory=dict)


# ------------------------------------------------------------------------------ validation
def _config_model(learner: str, task: str) -> Any:
    """The learner's config model (no torch: the registry's params entry point)."""
    from hybrid_nav.neural.base import learner_tasks, registered_learner

    spec = registered_learner(learner)
    tasks = learner_tasks(learner)
    if task not in tasks:
        raise UsageError(f"--task {task}: learner '{learner}' trains on {', '.join(tasks)}")
    model = spec.params_model()
    if model is None or not hasattr(model, "model_fields"):
        raise UsageError(f"learner '{learner}': no config model to tune (its spec names no params)")
    return model


def _field_value(model: Any, key: str, value: Any, where: str) -> Any:
    """``value`` for field ``key`` as the config model validates it (JSON-ready), else a
    :class:`TuneError` naming ``where``."""
    from hybrid_nav.config import validate_config
    from hybrid_nav.errors import ConfigError

    if isinstance(value, str):  # YAML 1.1 reads 1e-3 (no dot) as a string
        try:
            value = float(value)
        except ValueError:
            pass
    try:
        cfg = validate_config(model, {key: value}, where=where)
    except ConfigError as exc:
        raise TuneError(str(exc)) from None
    return cfg.model_dump(mode="json")[key]


def load_space(path: str | Path, model: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """Read SPACE.yaml and check it against the learner's config ``model``.

    Returns:
        ``(space, doc)``: the space as the sweep's models hold it (``{KEY: Range | [values]}``,
        choices as the config model validates them) and the same as plain data.

    Raises:
        TuneError: an unreadable or malformed file, an empty space, an unknown or schedule
            key, a range with ``high < low``, a range on a field that is not a number, a bound
            or a choice the config model refuses (one line).
    """
    from pydantic import ValidationError

    from hybrid_nav.runner.sweep import RandomSpec, Range, read_yaml
    from hybrid_nav.scenario import _pydantic_message, error_line

    source = f"--space {path}"
    data = read_yaml(path, source, TuneError)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise TuneError(
            f"{source}: <top>: expected a mapping KEY: {{low, high[, log]}} | "
            f"[choices], got {type(data).__name__}"
        )
    fields = list(model.model_fields)
    for key in data:
        if key in SCHEDULE_KEYS:
            raise TuneError(
                f"{source}: {key}: the trainer's schedule, not tuned (use "
                f"--{key.replace('_', '-')})"
            )
        if key not in model.model_fields:
            raise TuneError(
                f"{source}: {key}: unknown key of {model.__name__}; expected one "
                f"of {', '.join(f for f in fields if f not in SCHEDULE_KEYS)}"
            )
    try:
        space = RandomSpec.model_validate({"n": 1, "space": dict(data)}).space
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = tuple(
            p
            for p in err["loc"][1:]
            if not (
                isinstance(p, str)
                and ("[" in p or p in {"int", "float", "list", "dict", "str", "Range"})
            )
        )
        raise TuneError(error_line(source, loc, _pydantic_message(err), data)) from None
    out: dict[str, Any] = {}
    doc: dict[str, Any] = {}
    for key, choice in space.items():
        where = f"{source}: {key}"
        if isinstance(choice, list):
            values = [_field_value(model, key, v, f"{where}: choice {v!r}") for v in choice]
            out[key], doc[key] = values, values
            continue
        low = _field_value(model, key, choice.low, f"{where}: low")
        high = _field_value(model, key, choice.high, f"{where}: high")
        if isinstance(low, bool) or not isinstance(low, int | float):
            raise TuneError(
                f"{where}: a range needs a number field; {key} takes "
                f"{type(low).__name__}: give a list of choices"
            )
        out[key] = Range(low=low, high=high, log=choice.log)
        doc[key] = {"low": low, "high": high, **({"log": True} if choice.log else {})}
    return out, doc


def _positive(value: int | None, flag: str) -> None:
    if value is not None and (isinstance(value, bool) or int(value) < 1):
        raise UsageError(f"{flag} {value}: expected a positive number")


def plan_tune(opts: TuneOptions) -> Plan:
    """Check every option and the SPACE file (imports no torch, Ray or PyBullet) and draw the
    trials' configs.

    Raises:
        UsageError, TuneError: the first mistake, one line.
    """
    from hybrid_nav.runner.executor import check_reachable, check_workers, parse_address
    from hybrid_nav.runner.sweep import draw_space

    check_workers(opts.workers)
    parse_address(opts.address)
    for value, flag in (
        (opts.trials, "--trials"),
        (opts.episodes, "--episodes"),
        (opts.eval_every, "--eval-every"),
        (opts.eval_episodes, "--eval-episodes"),
        (opts.grace_period, "--grace-period"),
        (opts.held_out_runs, "--held-out-runs"),
        (opts.held_out_episodes, "--held-out-episodes"),
        (opts.max_episode_steps, "--max-episode-steps"),
    ):
        _positive(value, flag)
    if opts.metric not in METRICS:
        raise UsageError(f"--metric {opts.metric}: expected one of {', '.join(METRICS)}")
    if not float(opts.reduction_factor) > 1.0:
        raise UsageError(f"--reduction-factor {opts.reduction_factor}: expected a number above 1")
    model = _config_model(opts.learner, opts.task)
    space, doc = load_space(opts.space, model)
    defaults = model()
    episodes = int(opts.episodes or getattr(defaults, "episodes", 500))
    eval_every = min(int(opts.eval_every or getattr(defaults, "eval_every", 50)), episodes)
    eval_episodes = int(opts.eval_episodes or getattr(defaults, "eval_episodes", 20))
    grace = int(opts.grace_period or eval_every)
    if grace > episodes:
        raise UsageError(f"--grace-period {grace}: expected at most --episodes ({episodes})")
    configs = draw_space(space, int(opts.trials), int(opts.seed))
    check_reachable(opts.address)
    return Plan(
        opts.learner,
        opts.task,
        space,
        doc,
        configs,
        episodes,
        eval_every,
        eval_episodes,
        grace,
        int(opts.held_out_episodes or eval_episodes),
    )


def overrides(config: dict[str, Any]) -> list[str]:
    """A config's keys as ``--set KEY=VALUE`` strings (VALUE as JSON, which is YAML)."""
    return [f"{k}={json.dumps(v)}" for k, v in config.items()]


# ------------------------------------------------------------------------------ training
def _last_eval(out: Path) -> dict[str, Any]:
    lines = [ln for ln in (out / "eval.jsonl").read_text(encoding="utf-8").splitlines() if ln]
    return json.loads(lines[-1])


def train_chunks(
    learner: str,
    task: str,
    config: dict[str, Any],
    out: Path,
    seed: int,
    episodes: int,
    eval_every: int,
    eval_episodes: int,
    max_episode_steps: int | None,
    report: Any = None,
) -> list[dict[str, Any]]:
    """Train ``config`` with ``hybrid-nav train``'s trainer, ``eval_every`` episodes at a time
    (each chunk resumes the last checkpoint), calling ``report(eval)`` after each evaluation
    (the trainer's ``eval.jsonl`` line: ``episode``, ``success``, ``mean_return``,
    ``mean_steps``). Returns the evaluations."""
    from hybrid_nav.neural.train import TrainOptions, train

    done, evals = 0, []
    while done < episodes:
        nxt = min(done + eval_every, episodes)
        train(
            TrainOptions(
                learner=learner,
                task=task,
                out=out,
                episodes=nxt,
                seed=seed,
                overrides=overrides(config),
                resume=done > 0,
                overwrite=done == 0,
                eval_every=eval_every,
                eval_episodes=eval_episodes,
                checkpoint_every=eval_every,
                progress=False,
                max_episode_steps=max_episode_steps,
            )
        )
        ev = _last_eval(out)
        evals.append(ev)
        done = nxt
        if report is not None:
            report(ev)
    return evals


def _trial(params: dict[str, Any]) -> None:
    """The Tune function trainable: trial ``params['index']`` of ``params['plan']``."""
    from ray import tune

    p = params["plan"]
    i = int(params["index"])
    for plugin in p["plugins"]:
        from hybrid_nav.plugins import load_plugin

        load_plugin(plugin)

    def report(ev: dict[str, Any]) -> None:
        tune.report(
            {
                "episodes": int(ev["episode"]),
                "success": float(ev["success"]),
                "mean_return": float(ev["mean_return"]),
                "mean_steps": float(ev["mean_steps"]),
            }
        )

    train_chunks(
        p["learner"],
        p["task"],
        p["configs"][i],
        Path(p["out"]) / f"{i:03d}",
        int(p["seed"]),
        int(p["episodes"]),
        int(p["eval_every"]),
        int(p["eval_episodes"]),
        p["max_episode_steps"],
        report,
    )


def held_out_score(
    learner: str,
    task: str,
    config: dict[str, Any],
    seeds: list[int],
    out: Path,
    episodes: int,
    eval_episodes: int,
    max_episode_steps: int | None = None,
) -> dict[str, Any]:
    """Train ``config`` afresh once per run seed in ``seeds`` (``out/K``) for ``episodes``
    episodes and score each run's final greedy evaluation over ``eval_episodes`` episodes
    (the trainer's evaluation seeds of that run seed). Returns ``{"success": mean,
    "mean_return": mean, "runs": [{seed, success, mean_return, mean_steps}]}``."""
    runs = []
    for k, s in enumerate(seeds):
        ev = train_chunks(
            learner,
            task,
            config,
            Path(out) / str(k),
            int(s),
            episodes,
            episodes,
            eval_episodes,
            max_episode_steps,
        )[-1]
        runs.append(
            {
                "seed": int(s),
                "success": float(ev["success"]),
                "mean_return": float(ev["mean_return"]),
                "mean_steps": float(ev["mean_steps"]),
            }
        )
    return _held_out_summary(runs)


def _held_out_summary(runs: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "success": round(sum(r["success"] for r in runs) / len(runs), 4),
        "mean_return": round(sum(r["mean_return"] for r in runs) / len(runs), 4),
        "runs": runs,
    }


def _held_out_task(args: tuple[Any, ...]) -> dict[str, Any]:
    plugins, *rest = args
    from hybrid_nav.plugins import load_plugin

    for plugin in plugins:
        load_plugin(plugin)
    return held_out_score(*rest)


# ------------------------------------------------------------------------------ the run
def _trial_records(plan: Plan, out: Path, results: dict[int, Any]) -> list[dict[str, Any]]:
    records = []
    for i, config in enumerate(plan.configs):
        folder = out / "trials" / f"{i:03d}"
        evals: list[dict[str, Any]] = []
        if (folder / "eval.jsonl").is_file():
            evals = [
                json.loads(ln)
                for ln in (folder / "eval.jsonl").read_text(encoding="utf-8").splitlines()
                if ln.strip()
            ]
        run = max((e["episode"] for e in evals), default=0)
        error = results.get(i)
        records.append(
            {
                "index": i,
                "config": config,
                "reports": [
                    {
                        "episodes": e["episode"],
                        "success": e["success"],
                        "mean_return": round(e["mean_return"], 4),
                        "mean_steps": round(e["mean_steps"], 2),
                    }
                    for e in evals
                ],
                "episodes_run": run,
                "last_success": evals[-1]["success"] if evals else None,
                "last_mean_return": round(evals[-1]["mean_return"], 4) if evals else None,
                "stopped_early": error is None and run < plan.episodes,
                "error": error,
                "dir": str(Path("trials") / f"{i:03d}"),
            }
        )
    return records


def pick_best(records: list[dict[str, Any]], metric: str = "success") -> dict[str, Any] | None:
    """The trial run to its end with the highest last ``metric`` (then the highest mean of it
    over its reports, then the lowest index); None when no trial ran to the end."""
    done = [r for r in records if not r["stopped_early"] and r["error"] is None and r["reports"]]
    if not done:
        return None
    return max(
        done,
        key=lambda r: (
            r["reports"][-1][metric],
            sum(x[metric] for x in r["reports"]) / len(r["reports"]),
            -r["index"],
        ),
    )


def plot_curves(
    path: Path, records: list[dict[str, Any]], best: int | None, title: str, metric: str = "success"
) -> None:
    """Each trial's ``metric`` (the trainer's evaluations) over training episodes; an early
    stop ends in an x, the best trial is drawn thick."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hybrid_nav.fileio import save_figure_png

    fig, ax = plt.subplots(figsize=(7.5, 4.5), dpi=100)
    for r in records:
        if not r["reports"]:
            continue
        xs = [x["episodes"] for x in r["reports"]]
        ys = [x[metric] for x in r["reports"]]
        label = f"{r['index']}: " + ", ".join(
            f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in r["config"].items()
        )
        is_best = r["index"] == best
        (line,) = ax.plot(
            xs,
            ys,
            "-o",
            lw=2.8 if is_best else 1.2,
            ms=3,
            label=label
            + (" (best)" if is_best else "")
            + (" (stopped)" if r["stopped_early"] else ""),
        )
        if r["stopped_early"]:
            ax.plot(xs[-1:], ys[-1:], "x", color=line.get_color(), ms=10, mew=2)
    ax.set_xlabel("training episodes")
    ax.set_ylabel(f"{metric.replace('_', ' ')} (trainer's held-out eval)")
    if metric == "success":
        ax.set_ylim(-0.05, 1.05)
    ax.set_title(title)
    ax.legend(fontsize=6, loc="best")
    fig.tight_layout()
    save_figure_png(fig, path)


def _progress_callback(bar: Any, plan: Plan, metric: str) -> Any:
    from ray import tune

    per_trial = -(-plan.episodes // plan.eval_every)

    class Progress(tune.Callback):
        """Advances the bar per reported evaluation; a stopped trial's rest is skipped."""

        def __init__(self) -> None:
            self.seen: dict[str, int] = {}
            self.best = float("nan")
            self.stopped = 0

        def on_trial_result(
            self, iteration: int, trials: Any, trial: Any, result: Any, **info: Any
        ) -> None:
            self.seen[trial.trial_id] = self.seen.get(trial.trial_id, 0) + 1
            bar.update(1)
            s = float(result.get(metric, float("nan")))
            self.best = s if self.best != self.best else max(self.best, s)
            bar.set_postfix(best=f"{self.best:.2f}", stopped=self.stopped)

        def on_trial_complete(self, iteration: int, trials: Any, trial: Any, **info: Any) -> None:
            rest = per_trial - self.seen.get(trial.trial_id, 0)
            if rest > 0:
                self.stopped += 1
                bar.update(rest)
            bar.set_postfix(best=f"{self.best:.2f}", stopped=self.stopped)

        def on_trial_error(self, iteration: int, trials: Any, trial: Any, **info: Any) -> None:
            self.on_trial_complete(iteration, trials, trial)

    return Progress(), per_trial


def run_tune(opts: TuneOptions) -> dict[str, Any]:
    """Run a tune (see the module docstring) and return the ``tune.json`` document.

    Raises:
        UsageError, TuneError: a mistake in the options or the SPACE file (before any work);
            an ``out`` holding an earlier tune without ``overwrite``.
    """
    from tqdm import tqdm

    from hybrid_nav.fileio import atomic_write_json, atomic_write_text
    from hybrid_nav.outdir import OutputFolder
    from hybrid_nav.runner.executor import RayExecutor, loaded_plugins

    plan = plan_tune(opts)
    try:
        import ray.tune  # noqa: F401 - Ray Tune needs ray's [tune] extra (pandas, ...)
    except ImportError as exc:
        raise UsageError(
            f"tune: Ray Tune does not import ({exc}); install it with pip "
            f"install 'ray[tune]==2.60.*'"
        ) from None
    out = Path(opts.out).resolve()
    with OutputFolder(
        out,
        finished=TUNE_FINISHED,
        outputs=TUNE_OUTPUTS,
        overwrite=opts.overwrite,
        hint="pass --overwrite to replace it",
    ):
        for d in TUNE_DIRS:
            shutil.rmtree(out / d, ignore_errors=True)
        os.environ.setdefault("TUNE_DISABLE_AUTO_CALLBACK_LOGGERS", "1")
        os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")
        t0 = time.perf_counter()
        plugins = list(loaded_plugins())
        with RayExecutor(int(opts.workers), address=opts.address) as ex:
            import ray
            from ray import tune
            from ray.tune.schedulers import ASHAScheduler

            start_s = round(time.perf_counter() - t0, 2)
            scheduler = ASHAScheduler(
                time_attr="episodes",
                max_t=plan.episodes,
                grace_period=plan.grace_period,
                reduction_factor=float(opts.reduction_factor),
            )
            shared = {
                "learner": plan.learner,
                "task": plan.task,
                "configs": plan.configs,
                "out": str(out / "trials"),
                "seed": int(opts.seed),
                "episodes": plan.episodes,
                "eval_every": plan.eval_every,
                "eval_episodes": plan.eval_episodes,
                "max_episode_steps": opts.max_episode_steps,
                "plugins": plugins,
            }
            n_trials = len(plan.configs)
            bar = tqdm(
                desc=f"tune {plan.learner}/{plan.task}",
                unit="eval",
                disable=not opts.progress,
                file=sys.stderr,
                dynamic_ncols=True,
            )
            progress, per_trial = _progress_callback(bar, plan, opts.metric)
            bar.total = n_trials * per_trial
            tuner = tune.Tuner(
                tune.with_resources(_trial, {"cpu": 1}),
                param_space={"index": tune.grid_search(list(range(n_trials))), "plan": shared},
                tune_config=tune.TuneConfig(
                    metric=opts.metric,
                    mode="max",
                    scheduler=scheduler,
                    max_concurrent_trials=ex.workers,
                ),
                run_config=tune.RunConfig(
                    name="tune",
                    storage_path=str(out / "ray"),
                    verbose=0,
                    callbacks=[progress],
                    log_to_file=True,
                ),
            )
            try:
                grid = tuner.fit()
            finally:
                bar.close()
            errors: dict[int, Any] = {}
            for k in range(len(grid)):
                res = grid[k]
                if res.error is not None:
                    idx = int((res.config or {}).get("index", -1))
                    first = str(res.error).strip().splitlines()
                    errors[idx] = f"{type(res.error).__name__}: {first[-1] if first else ''}"
            records = _trial_records(plan, out, errors)
            best = pick_best(records, opts.metric)
            held: dict[str, Any] | None = None
            seeds = [
                int(opts.seed) + HELD_OUT_SEED_OFFSET + k for k in range(int(opts.held_out_runs))
            ]
            if best is not None:
                if opts.progress:
                    print(
                        f"tune: best trial {best['index']} ({best['config']}); training it "
                        f"on {len(seeds)} held-out seed(s)",
                        file=sys.stderr,
                    )
                remote = ray.remote(num_cpus=1)(_held_out_task)
                refs = [
                    remote.remote(
                        (
                            plugins,
                            plan.learner,
                            plan.task,
                            best["config"],
                            [s],
                            out / "held_out" / str(k),
                            plan.episodes,
                            plan.held_out_episodes,
                            opts.max_episode_steps,
                        )
                    )
                    for k, s in enumerate(seeds)
                ]
                runs = [ray.get(r)["runs"][0] for r in refs]
                held = _held_out_summary(runs)
            backend_workers = ex.workers
        best_yaml = out / "best.yaml"
        train_cmd = None
        if best is not None:
            train_cmd = (
                f"hybrid-nav train {plan.learner} --task {plan.task} --config "
                f"{best_yaml} --episodes {plan.episodes}"
                + (
                    f" --max-episode-steps {opts.max_episode_steps}"
                    if opts.max_episode_steps
                    else ""
                )
                + " --out OUT"
            )
            import yaml

            atomic_write_text(
                best_yaml,
                (
                    f"# best of {n_trials} trials of hybrid-nav tune {plan.learner} --task "
                    f"{plan.task} (trial {best['index']}); held-out success "
                    f"{held['success'] if held else 'n/a'}\n# {train_cmd}\n"
                )
                + yaml.safe_dump(best["config"], sort_keys=False),
            )
        doc = {
            "learner": plan.learner,
            "task": plan.task,
            "space_file": str(opts.space),
            "space": plan.space_doc,
            "seed": int(opts.seed),
            "trials_requested": n_trials,
            "episodes": plan.episodes,
            "eval_every": plan.eval_every,
            "eval_episodes": plan.eval_episodes,
            "max_episode_steps": opts.max_episode_steps,
            "scheduler": {
                "name": "ASHA",
                "metric": opts.metric,
                "mode": "max",
                "time_attr": "episodes",
                "max_t": plan.episodes,
                "grace_period": plan.grace_period,
                "reduction_factor": float(opts.reduction_factor),
            },
            "backend": "ray",
            "workers": backend_workers,
            "address": opts.address,
            "executor_start_s": start_s,
            "stopped_early": sum(r["stopped_early"] for r in records),
            "trials": records,
            "best": None
            if best is None
            else {
                "index": best["index"],
                "config": best["config"],
                "trial_success": best["last_success"],
                "trial_mean_return": best["last_mean_return"],
                "held_out": held,
                "held_out_seeds": seeds,
                "held_out_episodes": plan.held_out_episodes,
                "best_yaml": "best.yaml",
                "train_command": train_cmd,
            },
            "wall_s": round(time.perf_counter() - t0, 1),
            "command": opts.command,
        }
        atomic_write_json(out / "tune.json", doc)
        plot_curves(
            out / "curves.png",
            records,
            None if best is None else best["index"],
            f"tune {plan.learner}/{plan.task}: {n_trials} trials, ASHA "
            f"(rf {opts.reduction_factor:g})",
            opts.metric,
        )
        return doc


# ------------------------------------------------------------------------------ CLI
def cmd_tune(args: argparse.Namespace) -> int:
    command = " ".join(["hybrid-nav", "tune", *sys.argv[2:]]) if len(sys.argv) > 2 else ""
    doc = run_tune(
        TuneOptions(
            learner=args.learner,
            task=args.task,
            space=args.space,
            out=args.out,
            trials=args.trials,
            episodes=args.episodes,
            seed=args.seed,
            workers=args.workers,
            address=args.address,
            eval_every=args.eval_every,
            eval_episodes=args.eval_episodes,
            grace_period=args.grace_period,
            reduction_factor=args.reduction_factor,
            metric=args.metric,
            held_out_runs=args.held_out_runs,
            held_out_episodes=args.held_out_episodes,
            max_episode_steps=args.max_episode_steps,
            overwrite=args.overwrite,
            progress=not args.quiet,
            command=command,
        )
    )
    print(
        f"{doc['learner']}/{doc['task']}: {len(doc['trials'])} trials, "
        f"{doc['stopped_early']} stopped early by ASHA; outputs in {args.out}"
    )
    for r in doc["trials"]:
        state = (
            "stopped early"
            if r["stopped_early"]
            else f"error ({r['error']})"
            if r["error"]
            else "ran to the end"
        )
        print(
            f"  trial {r['index']}: {r['config']}: success {r['last_success']} at "
            f"{r['episodes_run']} episodes ({state})"
        )
    best = doc["best"]
    if best is None:
        print("  no trial ran to the end: no best config")
        return 0
    held = best["held_out"] or {}
    print(
        f"  best: trial {best['index']} {best['config']}: held-out success "
        f"{held.get('success')}, mean return {held.get('mean_return')} over seeds "
        f"{best['held_out_seeds']}; {best['train_command']}"
    )
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """The ``tune`` sub-command."""
    from hybrid_nav.plugins import add_plugin_argument
    from hybrid_nav.runner import argtypes

    p = sub.add_parser(
        "tune",
        help="Ray Tune (ASHA) over a learner's config; the best on held-out seeds",
        description="Draw --trials configs from SPACE.yaml (KEY: {low, high[, log]} | "
        "[choices], keys of the learner's config), train each with the trainer of 'train' "
        "as a Ray Tune trial, let ASHA stop the weak ones at the trainer's evaluations, then "
        "train the best config again on held-out seeds. Writes tune.json, best.yaml (for "
        "'train --config') and curves.png into --out.",
    )
    p.add_argument("learner", help="learner name (e.g. gaussian_ac)")
    p.add_argument("--task", required=True, help="task to train on (e.g. pointmass)")
    p.add_argument("--space", required=True, help="SPACE.yaml: the keys to tune")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--trials", type=int, default=8, help="configs to try (default 8)")
    p.add_argument(
        "--episodes",
        type=int,
        default=None,
        help="training episodes per trial (default: the learner config's)",
    )
    p.add_argument(
        "--seed",
        type=argtypes.seed,
        default=0,
        help="draws the configs; every trial's run seed (default 0)",
    )
    p.add_argument(
        "--eval-every",
        type=int,
        default=None,
        help="episodes between evaluations reported to ASHA (default: the config's)",
    )
    p.add_argument(
        "--eval-episodes",
        type=int,
        default=None,
        help="episodes per evaluation (default: the config's)",
    )
    p.add_argument(
        "--grace-period",
        type=int,
        default=None,
        help="episodes before ASHA may stop a trial (default: --eval-every)",
    )
    p.add_argument(
        "--reduction-factor",
        type=float,
        default=2.0,
        help="ASHA's reduction factor (default 2: half go on at each rung)",
    )
    p.add_argument(
        "--metric",
        default="success",
        choices=METRICS,
        help="what ASHA and the best compare (default success)",
    )
    p.add_argument(
        "--held-out-runs",
        type=int,
        default=3,
        help="fresh runs of the best config on held-out seeds (default 3)",
    )
    p.add_argument(
        "--held-out-episodes",
        type=int,
        default=None,
        help="evaluation episodes per held-out run (default: --eval-episodes)",
    )
    p.add_argument(
        "--max-episode-steps",
        type=int,
        default=None,
        help="the task's episode limit (default: the task's own)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        metavar="N",
        help="trials at once (default 1; Ray always runs the trials)",
    )
    p.add_argument(
        "--address",
        default="local",
        metavar="HOST:PORT",
        help="'local' (default: Ray started here on 127.0.0.1) or the head node "
        "of a running Ray cluster",
    )
    p.add_argument("--overwrite", action="store_true", help="replace an earlier tune in --out")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_tune)
    add_plugin_argument(p)


__all__ = [
    "HELD_OUT_SEED_OFFSET",
    "TuneError",
    "TuneOptions",
    "add_parsers",
    "held_out_score",
    "load_space",
    "overrides",
    "pick_best",
    "plan_tune",
    "run_tune",
    "train_chunks",
]
