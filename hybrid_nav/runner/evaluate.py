"""``hybrid-nav eval TASK --controller NAME [--checkpoint PATH]``: run a controller on a phase
task for N episodes. A learned controller (any learner of the task) uses its shipped checkpoint
or ``--checkpoint`` (one of that learner, for that task, on the task's observation layout).

Writes a JSON summary (atomically): ``success_rate``, ``episodes``, ``mean_steps``,
``mean_final_distance_m`` (where the task reports a distance) and, for controllers that keep
planning statistics (the classical ``ik`` grasp), ``ik_solve_rate``, ``median_ik_ms`` and
``median_plan_s``. The exit status is 0 whenever the evaluation ran, whatever the success rate.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from hybrid_nav.controllers.base import ControlContext, available, make_controller
from hybrid_nav.fileio import atomic_write_json
from hybrid_nav.scenario import load_scenario
from hybrid_nav.tasks import TASK_IDS, make_env


def evaluate(task: str, controller: str, episodes: int, seed: int,
             scenario: str | None = None, progress: bool = True,
             checkpoint: str | None = None) -> dict[str, Any]:
    """Run ``episodes`` seeded episodes of ``task`` with ``controller`` (greedy; a learned one
    from ``checkpoint`` when given); return the summary."""
    world = load_scenario(scenario).world if scenario is not None else None
    ctrl = make_controller(task, controller, **({"checkpoint": checkpoint} if checkpoint else {}))
    env = make_env(task, world)
    successes, steps, distances = [], [], []
    ik_solved: list[bool] = []
    ik_ms: list[float] = []
    plan_s: list[float] = []
    t0 = time.perf_counter()
    bar = tqdm(range(episodes), desc=f"eval {task}/{controller}", disable=not progress,
               unit="ep")
    for ep in bar:
        ep_seed = seed + ep
        obs, info = env.reset(seed=ep_seed)
        ctrl.reset(ControlContext(np.random.default_rng(ep_seed), getattr(env, "world", None)))
        n = 0
        while True:
            obs, _, terminated, truncated, info = env.step(ctrl.act(obs))
            n += 1
            if terminated or truncated or ctrl.done and info.get("is_success", False):
                break
        successes.append(bool(info.get("is_success", False)))
        steps.append(n)
        if "distance_m" in info:
            distances.append(float(info["distance_m"]))
        stats = getattr(ctrl, "stats", None)
        if stats is not None:
            ik_solved.extend(getattr(stats, "ik_solved", []))
            ik_ms.extend(getattr(stats, "ik_solve_ms", []))
            if getattr(stats, "plan_seconds", None) is not None:
                plan_s.append(float(stats.plan_seconds))
        bar.set_postfix(success=f"{np.mean(successes):.2f}")
    env.close()
    out: dict[str, Any] = {
        "task": task,
        "controller": controller,
        "seed": seed,
        "episodes": episodes,
        "checkpoint": checkpoint,
        "success_rate": float(np.mean(successes)) if successes else 0.0,
        "mean_steps": float(np.mean(steps)) if steps else 0.0,
        "wall_seconds": time.perf_counter() - t0,
    }
    if distances:
        out["mean_final_distance_m"] = float(np.mean(distances))
    if ik_solved:
        out["ik_solve_rate"] = float(np.mean(ik_solved))
        out["median_ik_ms"] = float(np.median(ik_ms))
    if plan_s:
        out["median_plan_s"] = float(np.median(plan_s))
    return out


def _cmd_eval(args: argparse.Namespace) -> int:
    from hybrid_nav.controllers.base import ChoiceError, check_choice
    from hybrid_nav.errors import CheckpointError, UsageError

    names = [n for p, n in available(args.task)]
    if args.controller not in names:
        raise UsageError(f"--controller: unknown {args.task} controller '{args.controller}'; "
                         f"expected one of {', '.join(names) or 'none'}")
    if args.episodes < 1:
        raise UsageError("--episodes: expected a positive number of episodes")
    if args.checkpoint is not None:
        if not Path(args.checkpoint).is_file():
            raise UsageError(f"--checkpoint {args.checkpoint}: no such file")
        try:
            check_choice(args.task, args.controller, {"checkpoint": args.checkpoint})
        except ChoiceError as exc:
            if exc.checkpoint:
                raise CheckpointError(f"--checkpoint {exc.msg}") from None
            raise UsageError(f"--checkpoint: {args.task} controller '{args.controller}' takes "
                             "no checkpoint") from None
    summary = evaluate(args.task, args.controller, args.episodes, args.seed, args.scenario,
                       progress=not args.no_progress, checkpoint=args.checkpoint)
    if args.json:
        atomic_write_json(Path(args.json), summary)
    print(f"{args.task}/{args.controller}: success {summary['success_rate']:.1%} over "
          f"{summary['episodes']} episodes")
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("eval", help="evaluate a controller on a phase task",
                       description="Run N seeded episodes of a phase task with a controller and "
                       "write a JSON summary.")
    p.add_argument("task", choices=sorted(TASK_IDS))
    p.add_argument("--controller", required=True,
                   help="registered controller name (scripted, ik, or a learner's name)")
    p.add_argument("--checkpoint", default=None,
                   help="a learned controller's checkpoint (default: the shipped one)")
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", help="write the summary here")
    p.add_argument("--scenario", help="scenario whose world to use (default: lecture)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_eval)
