"""``hybrid-nav eval TASK --controller NAME [--checkpoint PATH]``: run a controller on a phase
task for N episodes. A learned controller (any learner of the task) uses its shipped checkpoint
or ``--checkpoint`` (one of that learner, for that task, on the task's observation layout).

Controllers and learners share one loop (:func:`run_episodes` over
:func:`controller_episode`, a :func:`hybrid_nav.rollout.rollout_episode`, or
:func:`learner_episode`, the learner's own greedy episode) and one summary (:func:`summary`),
written as JSON (atomically): ``success_rate``, ``episodes``, ``mean_steps``, ``mean_return``,
``mean_final_distance_m`` (where the task reports a distance), ``wall_seconds`` and, for
controllers that keep planning statistics (the classical ``ik`` grasp), ``ik_solve_rate``,
``median_ik_ms`` and ``median_plan_s``. The exit status is 0 whenever the evaluation ran,
whatever the success rate.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from hybrid_nav.controllers.base import PHASES, available, context_for, make_controller
from hybrid_nav.fileio import atomic_write_json
from hybrid_nav.plugins import add_plugin_argument
from hybrid_nav.rollout import Episode, rollout_episode
from hybrid_nav.runner import argtypes
from hybrid_nav.scenario import Scenario, load_scenario
from hybrid_nav.tasks import TASK_IDS, make_env


class _LastInfo:
    """``env`` as it is, but keeping the ``info`` of its last ``reset`` or ``step`` and whether
    that step terminated the episode (a learner's own episode loop hands back neither; the
    summary's distances come from the ``info``)."""

    def __init__(self, env: Any) -> None:
        self.env = env
        self.info: dict[str, Any] = {}
        self.terminated = False

    def reset(self, **kwargs: Any) -> Any:
        obs, self.info = self.env.reset(**kwargs)
        self.terminated = False
        return obs, self.info

    def step(self, action: Any) -> Any:
        out = self.env.step(action)
        self.info, self.terminated = out[-1], bool(out[2])
        return out

    def __getattr__(self, name: str) -> Any:
        return getattr(self.env, name)


def controller_episode(env: Any, ctrl: Any, seed: int) -> Episode:
    """One greedy episode of the controller ``ctrl`` in ``env``, both seeded with ``seed``
    (the controller's context draws from ``default_rng(seed)``), until the env ends it or the
    controller is done with a success."""
    return rollout_episode(
        ctrl.act,
        env,
        seed,
        on_reset=lambda _obs, _info: ctrl.reset(
            context_for(ctrl, np.random.default_rng(seed), getattr(env, "world", None))
        ),
        stop=lambda info: bool(ctrl.done and info.get("is_success", False)),
    )


def run_episode(env: Any, ctrl: Any, seed: int) -> tuple[dict[str, Any], int]:
    """:func:`controller_episode`'s last ``info`` and number of steps."""
    episode = controller_episode(env, ctrl, seed)
    return episode.info, episode.steps


def learner_episode(agent: Any, env: Any, seed: int) -> Episode:
    """One greedy episode of a learner (``agent.run_episode(..., explore=False,
    learn=False)``, the loop its trainer evaluates with) as an :class:`Episode`."""
    t0, c0 = time.perf_counter(), time.process_time()
    seen = env if isinstance(env, _LastInfo) else _LastInfo(env)
    stats = agent.run_episode(seen, seed, explore=False, learn=False)
    return Episode(
        seed=seed,
        steps=int(stats.steps),
        ret=float(stats.ret),
        success=bool(stats.success),
        terminated=seen.terminated,
        info=dict(seen.info),
        wall_s=time.perf_counter() - t0,
        cpu_s=time.process_time() - c0,
        logs=dict(stats.logs),
    )


def run_episodes(
    one: Callable[[int], Episode],
    seeds: list[int],
    desc: str,
    progress: bool = True,
    after: Callable[[Episode], None] | None = None,
) -> list[Episode]:
    """``one(seed)`` for each seed in order, with a progress bar showing the success so far;
    ``after`` sees each finished episode (a controller's planning statistics)."""
    episodes: list[Episode] = []
    bar = tqdm(seeds, desc=desc, disable=not progress, unit="ep")
    for seed in bar:
        episodes.append(one(int(seed)))
        if after is not None:
            after(episodes[-1])
        bar.set_postfix(success=f"{np.mean([e.success for e in episodes]):.2f}")
    return episodes


def summary(
    task: str,
    controller: str,
    seed: int,
    checkpoint: str | None,
    episodes: list[Episode],
    wall_s: float,
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The evaluation summary of ``episodes`` (the module docstring lists its keys); ``extra``
    (planning statistics) is added after the episode figures."""
    distances = [float(e.info["distance_m"]) for e in episodes if "distance_m" in e.info]
    out: dict[str, Any] = {
        "task": task,
        "controller": controller,
        "seed": seed,
        "episodes": len(episodes),
        "checkpoint": checkpoint,
        "success_rate": float(np.mean([e.success for e in episodes])) if episodes else 0.0,
        "mean_steps": float(np.mean([e.steps for e in episodes])) if episodes else 0.0,
        "mean_return": float(np.mean([e.ret for e in episodes])) if episodes else 0.0,
    }
    if distances:
        out["mean_final_distance_m"] = float(np.mean(distances))
    out.update(extra or {})
    out["wall_seconds"] = wall_s
    return out


def evaluate(
    task: str,
    controller: str,
    episodes: int,
    seed: int,
    scenario: str | Scenario | None = None,
    progress: bool = True,
    checkpoint: str | None = None,
    world: Any = None,
) -> dict[str, Any]:
    """Run ``episodes`` seeded episodes of ``task`` with ``controller`` (greedy; a learned one
    from ``checkpoint`` when given); return the summary. The world is ``world`` (a
    ``WorldSpec``, e.g. a sampled one) or that of the ``scenario`` (a file or a
    :class:`Scenario`; default: the task's). Episode ``i`` runs seed ``seed + i``."""
    if world is None and scenario is not None:
        world = (
            scenario.world
            if isinstance(scenario, Scenario)
            else load_scenario(scenario, controllers=False).world
        )
    if task not in PHASES or controller not in {n for _, n in available(task)}:
        # a learner's own task (pointmass, push, ...), or a learner of a phase's task that is
        # no controller of it (sac_her's reach runs on its own ReachEE-v0)
        return evaluate_learner(task, controller, episodes, seed, world, checkpoint, progress)
    ctrl = make_controller(task, controller, **checkpoint_params(task, controller, checkpoint))
    env = make_env(task, world, env_id=getattr(ctrl, "env_id", None))  # a learner's variant
    ik_solved: list[bool] = []
    ik_ms: list[float] = []
    plan_s: list[float] = []

    def planning(_episode: Episode) -> None:
        stats = getattr(ctrl, "stats", None)
        if stats is not None:
            ik_solved.extend(getattr(stats, "ik_solved", []))
            ik_ms.extend(getattr(stats, "ik_solve_ms", []))
            if getattr(stats, "plan_seconds", None) is not None:
                plan_s.append(float(stats.plan_seconds))

    t0 = time.perf_counter()
    eps = run_episodes(
        lambda s: controller_episode(env, ctrl, s),
        list(range(seed, seed + episodes)),
        f"eval {task}/{controller}",
        progress,
        after=planning,
    )
    wall = time.perf_counter() - t0
    env.close()
    extra: dict[str, Any] = {}
    if ik_solved:
        extra["ik_solve_rate"] = float(np.mean(ik_solved))
        extra["median_ik_ms"] = float(np.median(ik_ms))
    if plan_s:
        extra["median_plan_s"] = float(np.median(plan_s))
    return summary(task, controller, seed, checkpoint, eps, wall, extra)


def checkpoint_params(task: str, controller: str, checkpoint: str | None) -> dict[str, Any]:
    """The controller parameters ``--checkpoint`` sets: ``path`` for a controller whose
    parameters name its model file so (``sb3``), else ``checkpoint``; none without one."""
    if checkpoint is None:
        return {}
    from hybrid_nav.controllers.base import controller_entry

    fields = controller_entry(task, controller).load().Params.model_fields
    return {"path" if "path" in fields and "checkpoint" not in fields else "checkpoint": checkpoint}


def task_learners(task: str) -> list[str]:
    """The learners that train on ``task`` (read without importing them)."""
    from hybrid_nav.neural.base import learner_tasks
    from hybrid_nav.registry import registry

    return [n for n in registry("learner").keys() if task in learner_tasks(n)]


def evaluate_learner(
    task: str,
    learner: str,
    episodes: int,
    seed: int,
    world: Any = None,
    checkpoint: str | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """The greedy policy of ``learner`` (its shipped checkpoint, or ``checkpoint``) on a task
    that is no controller phase (``pointmass``, ...): ``episodes`` episodes seeded ``seed + i``."""
    from hybrid_nav.neural.base import config_from_dict, learner_class
    from hybrid_nav.neural.checkpoint import check_obs_layout, load_checkpoint, shipped_checkpoint
    from hybrid_nav.neural.train import obs_layout_of

    cls = learner_class(learner)
    path = checkpoint or shipped_checkpoint(learner, task)
    ckpt = load_checkpoint(path, learner=learner, phase=task)
    env_id = getattr(cls, "task_envs", {}).get(task)
    env_for = getattr(cls, "task_env_for_checkpoint", None)
    if env_for is not None:  # a learner whose older checkpoints ran on another env variant
        env_id = env_for(task, ckpt.obs_layout)
    env = make_env(task, world, env_id=env_id)
    layout = obs_layout_of(env)
    check_obs_layout(ckpt, layout, path)
    stored = cls.checkpoint_config(ckpt.config)  # older files' missing fields
    agent = cls(
        config_from_dict(cls.Config, stored, where=str(path)), layout, np.random.default_rng(seed)
    )
    agent.load_state_dict(ckpt.weights)
    t0 = time.perf_counter()
    seen = _LastInfo(env)
    eps = run_episodes(
        lambda s: learner_episode(agent, seen, s),
        list(range(seed, seed + episodes)),
        f"eval {task}/{learner}",
        progress,
    )
    wall = time.perf_counter() - t0
    env.close()
    return summary(task, learner, seed, str(path), eps, wall)


def _cmd_eval(args: argparse.Namespace) -> int:
    from hybrid_nav.controllers.base import ChoiceError, check_choice
    from hybrid_nav.errors import CheckpointError, UsageError

    names = [n for p, n in available(args.task)] if args.task in PHASES else []
    is_controller = args.controller in names  # else a learner run on its own task's env
    names += [n for n in task_learners(args.task) if n not in names]
    if args.controller not in names:
        raise UsageError(
            f"--controller: unknown {args.task} controller '{args.controller}'; "
            f"expected one of {', '.join(names) or 'none'}"
        )
    if args.episodes < 1:
        raise UsageError("--episodes: expected a positive number of episodes")
    if args.json:  # before the evaluation, not after it
        from hybrid_nav.outdir import check_out_file

        check_out_file(args.json, "--json")
    if args.checkpoint is not None:
        if not Path(args.checkpoint).is_file():
            raise UsageError(f"--checkpoint {args.checkpoint}: no such file")
    if args.checkpoint is not None and is_controller:
        try:
            check_choice(
                args.task,
                args.controller,
                checkpoint_params(args.task, args.controller, args.checkpoint),
            )
        except ChoiceError as exc:
            if exc.checkpoint:
                raise CheckpointError(f"--checkpoint {exc.msg}") from None
            if not exc.msg.startswith("unknown key"):
                raise UsageError(f"--checkpoint {args.checkpoint}: {exc.msg}") from None
            raise UsageError(
                f"--checkpoint: {args.task} controller '{args.controller}' takes no checkpoint"
            ) from None
    if args.checkpoint is None and is_controller:
        from hybrid_nav.controllers.base import controller_entry

        fields = controller_entry(args.task, args.controller).load().Params.model_fields
        if any(f.is_required() for f in fields.values()):
            raise UsageError(
                f"--checkpoint: {args.task} controller '{args.controller}' needs a model file"
            )
    summary = evaluate(
        args.task,
        args.controller,
        args.episodes,
        args.seed,
        args.scenario,
        progress=not args.quiet,
        checkpoint=args.checkpoint,
    )
    if args.json:
        atomic_write_json(Path(args.json), summary)
    print(
        f"{args.task}/{args.controller}: success {summary['success_rate']:.1%} over "
        f"{summary['episodes']} episodes"
    )
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "eval",
        help="evaluate a controller on a phase task",
        description="Run N seeded episodes of a phase task with a controller and "
        "write a JSON summary.",
    )
    p.add_argument("task", choices=sorted(TASK_IDS))
    p.add_argument(
        "--controller",
        required=True,
        help="registered controller name (scripted, ik, or a learner's name)",
    )
    p.add_argument(
        "--checkpoint",
        default=None,
        help="a learned controller's checkpoint (default: the shipped one)",
    )
    p.add_argument("--episodes", type=argtypes.positive, default=10)
    p.add_argument("--seed", type=argtypes.seed, default=0)
    p.add_argument("--json", help="write the summary here")
    p.add_argument("--scenario", help="scenario whose world to use (default: lecture)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--no-progress", dest="quiet", action="store_true", help=argparse.SUPPRESS
    )  # deprecated alias of --quiet
    p.set_defaults(func=_cmd_eval)
    add_plugin_argument(p)
