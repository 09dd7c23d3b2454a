"""``hybrid-nav eval TASK --controller NAME``: run a controller on a phase task for N episodes.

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

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from hybrid_nav.controllers.base import available, context_for, make_controller
from hybrid_nav.fileio import atomic_write_json
from hybrid_nav.scenario import Scenario, load_scenario
from hybrid_nav.tasks import TASK_IDS


def evaluate(task: str, controller: str, episodes: int, seed: int,
             scenario: str | Scenario | None = None, progress: bool = True) -> dict[str, Any]:
    """Run ``episodes`` seeded episodes of ``task`` with ``controller``; return the summary."""
    kwargs: dict[str, Any] = {}
    if scenario is not None:
        world = (scenario if isinstance(scenario, Scenario) else load_scenario(scenario)).world
        kwargs["world_spec" if task in ("reach", "grasp") else "scenario"] = world
    env = gym.make(TASK_IDS[task], **kwargs).unwrapped
    ctrl = make_controller(task, controller)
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
        ctrl.reset(context_for(ctrl, np.random.default_rng(ep_seed), getattr(env, "world", None)))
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
    from hybrid_nav.errors import UsageError

    names = [n for p, n in available(args.task)]
    if args.controller not in names:
        raise UsageError(f"--controller: unknown {args.task} controller '{args.controller}'; "
                         f"expected one of {', '.join(names) or 'none'}")
    if args.episodes < 1:
        raise UsageError("--episodes: expected a positive number of episodes")
    summary = evaluate(args.task, args.controller, args.episodes, args.seed, args.scenario,
                       progress=not args.no_progress)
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
    p.add_argument("--controller", required=True, help="registered controller name")
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", help="write the summary here")
    p.add_argument("--scenario", help="scenario whose world to use (default: lecture)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_eval)
