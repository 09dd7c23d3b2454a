"""``hybrid-nav train LEARNER --task TASK --out DIR``: the CLI of :mod:`hybrid_nav.neural.train`.

torch and the learners are imported only when the command runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from hybrid_nav.errors import UsageError
from hybrid_nav.plugins import add_plugin_argument
from hybrid_nav.runner import argtypes

TRAINING_WORLD_SEEDS = 100_000
"""``--worlds N --seed S`` trains on sampler seeds ``TRAINING_WORLD_SEEDS + 1000 S`` onwards, a
range no benchmark reports on (benchmarks tune on sampler seeds 0-999 and report on 1000+ below
this)."""


def training_worlds(n: int, seed: int) -> list[Any]:
    """``n`` sampled worlds to train on (:mod:`hybrid_nav.sim.sampling`), from their own range."""
    from hybrid_nav.sim.sampling import sample_scenarios, to_scenario

    return [
        to_scenario(d).world for d in sample_scenarios(n, TRAINING_WORLD_SEEDS + 1000 * int(seed))
    ]


def config_file_sets(path: str | None) -> list[str]:
    """``--config FILE``: its mapping of learner options as ``KEY=VALUE`` strings (JSON
    values) for :func:`hybrid_nav.neural.base.apply_overrides`; a one-line
    :class:`UsageError` for a file that cannot be read or is not a mapping."""
    if path is None:
        return []
    import json

    import yaml

    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise UsageError(f"--config {path}: cannot read file ({exc.strerror or exc})") from None
    except yaml.YAMLError:
        raise UsageError(f"--config {path}: malformed YAML") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise UsageError(
            f"--config {path}: expected a mapping of learner options, got {type(data).__name__}"
        )
    return [f"{k}={json.dumps(v)}" for k, v in data.items()]


def _cmd_train(args: argparse.Namespace) -> int:
    from hybrid_nav.neural.base import registered_learner
    from hybrid_nav.neural.train import TrainingStopped, TrainOptions, train
    from hybrid_nav.scenario import load_scenario

    registered_learner(args.learner)  # an unknown name: one line naming the choices
    from hybrid_nav.runner.executor import check_reachable, check_workers, parse_address

    check_workers(args.workers)
    parse_address(args.address)
    if args.episodes is not None and args.episodes < 1:
        raise UsageError("--episodes: expected a positive number of episodes")
    from hybrid_nav.neural.base import apply_overrides, learner_class
    from hybrid_nav.outdir import check_out_dir

    sets = config_file_sets(args.config) + list(args.set or [])
    # a bad --set is refused before anything is written (the same model checks it again later)
    config = apply_overrides(learner_class(args.learner).default_config(args.task), sets)
    collector = None
    from hybrid_nav.runner.parallel_train import ray_collector, wants_collectors

    if wants_collectors(args.workers, args.address):  # refused before anything is written
        from hybrid_nav.neural.parallel import check_parallel_learner

        check_parallel_learner(learner_class(args.learner), config)
        check_reachable(args.address)
        collector = ray_collector(args.workers, args.address)
    check_out_dir(args.out)  # before the worlds are built; train() then locks it
    worlds = None
    if args.scenario is not None:
        worlds = [load_scenario(args.scenario, controllers=False).world]
    elif args.worlds is not None:
        if args.worlds < 1:
            raise UsageError("--worlds: expected a positive number of worlds")
        worlds = training_worlds(args.worlds, args.seed)
    try:
        summary = train(
            TrainOptions(
                learner=args.learner,
                task=args.task,
                out=Path(args.out),
                episodes=args.episodes,
                seed=args.seed,
                overrides=sets,
                resume=args.resume,
                overwrite=args.overwrite,
                checkpoint_every=args.checkpoint_every,
                eval_every=args.eval_every,
                eval_episodes=args.eval_episodes,
                progress=not args.quiet,
                worlds=worlds,
                collector=collector,
                max_episode_steps=args.max_episode_steps,
            )
        )
    except TrainingStopped as stop:
        import sys

        print(f"hybrid-nav: {stop}; continue with --resume", file=sys.stderr)
        return 128 + int(stop.signum)
    ev = summary.get("eval") or {}
    print(
        f"{args.learner}/{args.task}: {summary['episodes']} episodes, {summary['steps']} steps, "
        f"{summary['wall_s']:.0f} s; held-out success {ev.get('success', float('nan')):.1%}; "
        f"checkpoint {Path(args.out) / 'checkpoint.npz'}"
    )
    return 0


def format_learner_configs(names: list[str]) -> str:
    """Each learner's config as Markdown (as ``behaviours --markdown``): a heading with its
    tasks and summary, then a table of field, type, default and description. Imports no torch.

    Args:
        names: the learners to document (keys of ``registry("learner")``).
    """
    import json

    from hybrid_nav.config import fields_table
    from hybrid_nav.neural.base import learner_summary, learner_tasks
    from hybrid_nav.registry import registry

    lines: list[str] = []
    for name in names:
        lines.append(f"### `{name}` (learner; tasks: {', '.join(learner_tasks(name))})\n")
        lines.append(f"{learner_summary(name)}\n")
        model = registry("learner").get(name).params_model()
        if model is None or not hasattr(model, "model_fields"):
            lines.append("(no documented config)\n")
            continue
        lines.append(
            f"Config `{model.__module__}:{model.__name__}`; set a field with "
            f"`hybrid-nav train {name} --set FIELD=VALUE`.\n"
        )
        lines.append("| field | type | default | description |")
        lines.append("| --- | --- | --- | --- |")
        for field, kind, _, desc in fields_table(model):
            default = json.dumps(model.model_fields[field].get_default(call_default_factory=True))
            if len(default) > 40:
                default = default[:37] + "..."
            kind_md, desc_md = (t.replace("|", "\\|") for t in (kind, desc))  # table cells
            lines.append(f"| `{field}` | {kind_md} | `{default}` | {desc_md} |")
        lines.append("")
    return "\n".join(lines)


def _cmd_learners(args: argparse.Namespace) -> int:
    """List the learners: tasks, whether a checkpoint ships, the controllers they provide
    (``--markdown``: every learner's config fields instead)."""
    if args.markdown:
        from hybrid_nav.registry import registry

        print(format_learner_configs(registry("learner").keys()))
        return 0
    from hybrid_nav.controllers.base import available
    from hybrid_nav.errors import CheckpointError
    from hybrid_nav.neural.base import learner_summary, learner_tasks
    from hybrid_nav.neural.checkpoint import load_checkpoint, shipped_checkpoint
    from hybrid_nav.registry import registry

    names = registry("learner").keys()
    if not names:
        print("no learners registered")
    for name in names:
        tasks = learner_tasks(name)
        source = registry("learner").get(name).source
        shown = "" if source == "hybrid_nav" else f"  ({source})"
        print(f"{name}  [{', '.join(tasks)}]  {learner_summary(name)}{shown}")
        for task in tasks:
            try:
                path = shipped_checkpoint(name, task)
                m = load_checkpoint(path).metrics
                ev = (m.get("eval") or {}).get("success")
                shown = (
                    f"{ev:.0%} success in the trainer's last held-out eval"
                    if isinstance(ev, float)
                    else "no eval"
                )
                print(
                    f"    {task}: shipped checkpoint {path.name} ({m.get('episodes')} "
                    f"episodes, {shown})"
                )
            except CheckpointError:
                print(f"    {task}: no shipped checkpoint")
    print(
        "controllers: "
        + "; ".join(
            f"{phase}: {', '.join(n for p, n in available(phase))}"
            for phase in ("approach", "dock", "grasp")
        )
    )
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("learners", help="list the learners, their tasks and shipped checkpoints")
    p.add_argument(
        "--markdown",
        action="store_true",
        help="document every learner's config fields as Markdown tables",
    )
    p.set_defaults(func=_cmd_learners)
    add_plugin_argument(p)

    p = sub.add_parser(
        "train",
        help="train a learner on a phase task",
        description="Train LEARNER on TASK; write checkpoint.npz, metrics.jsonl, "
        "eval.jsonl, learning_curve.png and config.yaml into --out. Ctrl-C or "
        "SIGTERM saves a checkpoint (after the running episode; at once in "
        "teacher trials and other pretraining) that --resume continues.",
    )
    p.add_argument("learner", help="learner name (e.g. actor_critic, sarsa)")
    p.add_argument("--task", required=True, help="task to train on (e.g. approach, dock)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--episodes",
        type=argtypes.positive,
        default=None,
        help="training episodes (default: the learner's config)",
    )
    p.add_argument("--seed", type=argtypes.seed, default=0)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--scenario", help="train on this scenario's world")
    g.add_argument("--worlds", type=argtypes.positive, help="train on N sampled worlds")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="continue from --out's checkpoint")
    g.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the run already in --out (its outputs are removed first)",
    )
    p.add_argument(
        "--checkpoint-every",
        type=argtypes.positive,
        default=50,
        metavar="K",
        help="save a checkpoint every K episodes (default 50; also at the end and "
        "on SIGINT/SIGTERM)",
    )
    p.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="override a learner option (repeatable)"
    )
    p.add_argument(
        "--config",
        default=None,
        metavar="FILE",
        help="YAML mapping of learner options (e.g. tune's best.yaml), applied before --set",
    )
    p.add_argument(
        "--max-episode-steps",
        type=argtypes.positive,
        default=None,
        help="the task's episode limit (default: the task's own)",
    )
    p.add_argument(
        "--eval-every", type=argtypes.positive, default=None, help="episodes between evaluations"
    )
    p.add_argument(
        "--eval-episodes", type=argtypes.positive, default=None, help="held-out eval episodes"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="collecting agents (default 1: one process, each episode collected "
        "and learnt from in turn; N > 1, sac_her and cacla: N Ray actors collect "
        "rounds of N episodes while this process learns; with --address: the "
        "cluster's CPUs)",
    )
    p.add_argument(
        "--address",
        default="local",
        metavar="HOST:PORT",
        help="'local' (default: Ray started here on 127.0.0.1 when N > 1) or the "
        "head node of a running Ray cluster (ray start --head)",
    )
    p.set_defaults(func=_cmd_train)
    add_plugin_argument(p)
