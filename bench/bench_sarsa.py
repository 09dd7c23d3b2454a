"""SARSA docking figures (issue 8, part 4): variants, the shipped checkpoint, peers. Prints JSON.

    python bench/bench_sarsa.py --out results/bench_sarsa            # everything (long)
    python bench/bench_sarsa.py --only shipped scripted               # the quick part

Parts (``--only``):

``variants``  trains each variant (plain, supervised, gaussian, supervised+gaussian) with
    ``hybrid-nav train``'s loop for ``--episodes`` episodes (seed ``--train-seed``) and reports
    the episodes and learning steps to 90 % held-out success: the first evaluation (every
    ``--eval-every`` episodes, ``--eval-episodes`` greedy episodes on the trainer's held-out
    seeds) at or above 0.9. ``env_steps_to_90`` counts every environment step that fed learning:
    the training episodes' steps up to that evaluation plus the teacher trials' steps (the
    supervised variants' off-line data); evaluation steps are not counted (no learning).
    ``updates_to_90`` counts weight updates (6) instead (teacher replay sweeps included). A
    learning-curve PNG per variant is written into ``--out``.
``shipped``   the shipped checkpoint (hybrid_nav/checkpoints/sarsa_dock.npz), greedy, on
    ``--episodes-eval`` held-out seeds ``--seed``.. (never used in training or tuning): success,
    final distance and heading error (Dock-v0's info, ground truth for scoring), steps; plus
    its training time and steps from its metadata.
``scripted``  the scripted dock controller on the same seeds.
``ppo``       SB3 PPO (default hyper-parameters, MlpPolicy) trained on Dock-v0 for as many env
    steps as the shipped checkpoint used (teacher steps included), then on the same seeds.
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np

from hybrid_nav.rollout import Episode, rollout
from hybrid_nav.runner.evaluate import controller_episode, learner_episode, run_episodes
from hybrid_nav.runner.peers import train_peer
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.tasks import make_env

VARIANTS = {
    "plain": ["supervised=false", "gaussian=false"],
    "supervised": ["supervised=true", "gaussian=false"],
    "gaussian": ["supervised=false", "gaussian=true"],
    "supervised_gaussian": ["supervised=true", "gaussian=true"],
}


def _final(info: dict[str, Any]) -> tuple[float, float]:
    return float(info["distance_m"]), abs(float(info["heading_error_deg"]))


def summarise(results: list[tuple[bool, int, float, float]]) -> dict[str, Any]:
    ok = [r for r in results if r[0]]
    out: dict[str, Any] = {
        "episodes": len(results),
        "success_rate": float(np.mean([r[0] for r in results])),
        "mean_steps": float(np.mean([r[1] for r in results])),
    }
    if ok:
        d = np.array([r[2] for r in ok])
        h = np.array([r[3] for r in ok])
        for name, x, nd in (("distance_m", d, 4), ("heading_deg", h, 3)):
            out.update(
                {
                    f"successes_final_{name}_mean": round(float(x.mean()), nd),
                    f"successes_final_{name}_median": round(float(np.median(x)), nd),
                    f"successes_final_{name}_p95": round(float(np.percentile(x, 95)), nd),
                    f"successes_final_{name}_max": round(float(x.max()), nd),
                }
            )
    d_all = np.array([r[2] for r in results])
    h_all = np.array([r[3] for r in results])
    out.update(
        {
            "all_final_distance_m_median": round(float(np.median(d_all)), 4),
            "all_final_heading_deg_median": round(float(np.median(h_all)), 3),
            "per_episode": [
                [bool(r[0]), int(r[1]), round(r[2], 4), round(r[3], 3)] for r in results
            ],
        }
    )
    return out


def combine(files: list[Path]) -> dict[str, Any]:
    """Joint figures of several runs' parts (``per_episode`` lists concatenated)."""
    parts: dict[str, list] = {}
    seeds: list[int] = []
    extra: dict[str, Any] = {}
    for f in files:
        data = json.loads(Path(f).read_text())
        seeds += data.get("held_out_seeds", [])
        for key, part in data.items():
            if isinstance(part, dict) and "per_episode" in part:
                parts.setdefault(key, []).extend(tuple(r) for r in part["per_episode"])
                extra.setdefault(key, {k: v for k, v in part.items() if k == "training"})
            elif key == "variants":
                extra["variants"] = part
    out: dict[str, Any] = {"held_out_seeds": [min(seeds), max(seeds)] if seeds else None}
    for key, rows in parts.items():
        out[key] = {**summarise(rows), **extra.get(key, {})}
    if "variants" in extra:
        out["variants"] = extra["variants"]
    return out


def _row(ep: Episode) -> tuple[bool, int, float, float]:
    return (ep.success, ep.steps, *_final(ep.info))


def eval_learner(path: Path, seeds: list[int]) -> dict[str, Any]:
    from hybrid_nav.neural.base import config_from_dict
    from hybrid_nav.neural.checkpoint import load_checkpoint
    from hybrid_nav.neural.sarsa import SarsaConfig, SarsaDocking

    ck = load_checkpoint(path, learner="sarsa", phase="dock")
    lrn = SarsaDocking(
        config_from_dict(SarsaConfig, ck.config), ck.obs_layout, np.random.default_rng(0)
    )
    lrn.load_state_dict(ck.weights)
    env = make_env("dock")
    t0 = time.perf_counter()
    # as the trainer evaluates: soft-max draws from the episode's seed
    res = [
        _row(ep)
        for ep in run_episodes(
            lambda s: learner_episode(lrn, env, s), seeds, "sarsa shipped", progress=False
        )
    ]
    env.close()
    out = summarise(res)
    out["eval_wall_s"] = round(time.perf_counter() - t0, 1)
    m = ck.metrics
    out["training"] = {
        "episodes": m.get("episodes"),
        "env_steps": m.get("steps"),
        "teacher_steps": ck.extra.get("learner", {}).get("teacher_steps", 0),
        "wall_s": m.get("wall_s"),
        "config": ck.config,
        "best_evaluation": ck.extra.get("learner", {}).get("best"),
    }
    return out


def eval_scripted(seeds: list[int]) -> dict[str, Any]:
    from hybrid_nav.controllers.base import make_controller

    env = make_env("dock")
    ctrl = make_controller("dock", "scripted")
    res = [
        _row(ep)
        for ep in run_episodes(
            lambda s: controller_episode(env, ctrl, s), seeds, "scripted", progress=False
        )
    ]
    env.close()
    return summarise(res)


def eval_ppo(steps: int, seeds: list[int], seed: int) -> dict[str, Any]:
    env = make_env("dock")
    peer = train_peer("PPO", env, steps, seed)
    res = [_row(ep) for ep in rollout(peer.policy(), env, seeds)]
    env.close()
    return {
        "train_env_steps": steps,
        "train_wall_s": round(peer.wall_s, 1),
        "train_cpu_s": round(peer.cpu_s, 1),
        "seed": seed,
        **summarise(res),
    }


def run_variants(args: argparse.Namespace, out: Path) -> dict[str, Any]:
    from hybrid_nav.neural.train import TrainOptions, plot_learning_curve, train

    figures = {}
    for name in args.variants:
        run = out / f"run_{name}"
        t0 = time.perf_counter()
        if not (args.reuse and (run / "eval.jsonl").exists()):
            if run.exists():
                shutil.rmtree(run)
            train(
                TrainOptions(
                    "sarsa",
                    "dock",
                    run,
                    episodes=args.episodes,
                    seed=args.train_seed,
                    overrides=VARIANTS[name],
                    eval_every=args.eval_every,
                    eval_episodes=args.eval_episodes,
                    progress=False,
                )
            )
        wall = time.perf_counter() - t0
        metrics = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines() if x]
        evals = [json.loads(x) for x in (run / "eval.jsonl").read_text().splitlines() if x]
        teacher = int(metrics[0].get("teacher_steps", 0)) if metrics else 0
        hit = next((e for e in evals if e["success"] >= 0.9), None)
        row: dict[str, Any] = {
            "episodes": len(metrics),
            "wall_s": metrics[-1]["wall_s"] if metrics else round(wall, 1),
            "learning_cpu_s": metrics[-1].get("cpu_s") if metrics else None,
            "teacher_steps": teacher,
            "env_steps": teacher + sum(m["steps"] for m in metrics),
            "final_eval_success": evals[-1]["success"] if evals else None,
            "eval_curve": [(e["episode"], e["success"]) for e in evals],
        }
        if hit is None:
            row.update(
                {
                    "episodes_to_90": None,
                    "env_steps_to_90": None,
                    "updates_to_90": None,
                    "note": f"not reached in {len(metrics)} episodes",
                }
            )
        else:
            k = hit["episode"]
            row.update(
                {
                    "episodes_to_90": k,
                    "env_steps_to_90": teacher + sum(m["steps"] for m in metrics[:k]),
                    "updates_to_90": int(metrics[k - 1]["learning_steps"]),
                    "learning_cpu_s_to_90": metrics[k - 1].get("cpu_s"),
                }
            )
        # drawn from the run's own files (also for a run stopped before its end)
        plot_learning_curve(
            metrics, evals, out / f"sarsa_{name}_learning_curve.png", f"sarsa ({name}) on dock"
        )
        figures[name] = row
    plain = figures.get("plain")
    for name in ("supervised", "gaussian", "supervised_gaussian"):
        row = figures.get(name)
        if not (row and plain and row["env_steps_to_90"]):
            continue
        for unit in ("env_steps", "updates"):
            figures[f"plain_over_{name}_{unit}"] = (
                None
                if plain[f"{unit}_to_90"] is None
                else round(plain[f"{unit}_to_90"] / row[f"{unit}_to_90"], 2)
            )
    return figures


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", type=Path, default=Path("results/bench_sarsa"))
    ap.add_argument("--only", nargs="+", default=["variants", "shipped", "scripted", "ppo"])
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS))
    ap.add_argument("--episodes", type=int, default=300, help="training episodes per variant")
    ap.add_argument("--eval-every", type=int, default=25)
    ap.add_argument("--eval-episodes", type=int, default=20)
    ap.add_argument(
        "--train-seed",
        type=int,
        default=0,
        help="training seed of the variants (0: the supervised variant is the "
        "default hybrid-nav train run, the shipped checkpoint)",
    )
    ap.add_argument("--seed", type=int, default=7000, help="first held-out evaluation seed")
    ap.add_argument("--episodes-eval", type=int, default=100)
    ap.add_argument("--ppo-episodes", type=int, default=30)
    ap.add_argument(
        "--ppo-steps",
        type=int,
        default=None,
        help="PPO's env steps (default: the checkpoint's, teacher steps included)",
    )
    ap.add_argument("--checkpoint", type=Path, default=None)
    ap.add_argument(
        "--reuse",
        action="store_true",
        help="read finished runs OUT/run_VARIANT (hybrid-nav train --out) instead "
        "of training them again",
    )
    ap.add_argument(
        "--combine",
        nargs="+",
        type=Path,
        default=None,
        help="merge the per-episode results of several bench_sarsa.json files (runs "
        "on disjoint seed ranges, e.g. in parallel) and print the joint figures",
    )
    args = ap.parse_args(argv)
    if args.combine:
        print(json.dumps(combine(args.combine), indent=2))
        return 0
    args.out.mkdir(parents=True, exist_ok=True)
    from hybrid_nav.neural.checkpoint import load_checkpoint, shipped_checkpoint

    needs = "shipped" in args.only or ("ppo" in args.only and args.ppo_steps is None)
    ckpt = args.checkpoint or (shipped_checkpoint("sarsa", "dock") if needs else None)
    seeds = list(range(args.seed, args.seed + args.episodes_eval))
    out: dict[str, Any] = {"held_out_seeds": [seeds[0], seeds[-1]]}
    if "shipped" in args.only:
        out["sarsa_shipped"] = eval_learner(ckpt, seeds)
    if "scripted" in args.only:
        out["scripted"] = eval_scripted(seeds)
    if "ppo" in args.only:
        budget = args.ppo_steps
        if budget is None:
            ck = load_checkpoint(ckpt)
            budget = int(ck.metrics.get("steps", 0)) + int(
                ck.extra.get("learner", {}).get("teacher_steps", 0)
            )
        out["ppo"] = eval_ppo(budget, seeds[: args.ppo_episodes], args.train_seed)
    if "variants" in args.only:
        out["variants"] = run_variants(args, args.out)
    emit(out, seeds, clock, args.out / "bench_sarsa.json", argv=script_argv(__file__, argv))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
