"""The place-cell actor-critic's figures (issue 8, part 3): prints one JSON line.

Parts (``--parts``, each also written to ``OUT/PART.json`` so they can run separately):

``scripted``, ``eval``
    The scripted controller and the shipped checkpoint (greedy, no learning) on ``--episodes``
    held-out seeds ``--seed .. --seed + episodes - 1`` of Approach-v0 (the lecture world):
    success, mean steps (all episodes and successful ones); the training wall time and env
    steps stored in the checkpoint.
``ppo``
    SB3 PPO (default hyper-parameters, ``MlpPolicy``) trained on Approach-v0 for as many env
    steps as the checkpoint's training took, then evaluated (deterministic) on the same
    held-out seeds.
``curves_guidance``, ``curves_no_guidance``
    Training runs of the default config (seed ``--train-seed``, ``--curve-episodes``), with
    and without the guidance rules; the run with guidance goes on until 50 x 500 samples.
``plot``
    From those: ``learning_curves.png`` (training success and steps per episode, moving
    averages) and ``critic_maps.png``: the critic C(p) over the perceived landmark position
    after 0, 1, 500 and 50 x 500 learning samples (the lecture's "Training of the critic"
    slides).

    python bench/bench_actor_critic.py --out bench_out/actor_critic   # all parts, in turn
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from hybrid_nav.controllers.base import context_for, make_controller
from hybrid_nav.fileio import atomic_write_text, save_figure_png
from hybrid_nav.neural.actor_critic import ActorCriticConfig, PlaceCellActorCritic
from hybrid_nav.neural.checkpoint import load_checkpoint
from hybrid_nav.neural.train import episode_seed, obs_layout_of
from hybrid_nav.rollout import Step, rollout_episode
from hybrid_nav.runner.curves import Panel, Series, write_curves
from hybrid_nav.runner.peers import train_peer
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.tasks import make_env

ROOT = Path(__file__).resolve().parents[1]

SHIPPED = ROOT / "hybrid_nav" / "checkpoints" / "actor_critic_approach.npz"
SNAPSHOTS = (0, 1, 500, 50 * 500)
TARGETS = {"success": 0.95, "steps_vs_scripted": 1.5, "train_wall_s": 1200.0}


def _summary(success: list[bool], steps: list[int]) -> dict[str, Any]:
    s, n = np.array(success, dtype=bool), np.array(steps, dtype=float)
    return {
        "episodes": len(s),
        "success": round(float(s.mean()), 4),
        "mean_steps": round(float(n.mean()), 2),
        "mean_steps_successful": round(float(n[s].mean()), 2) if s.any() else None,
    }


def run_policy(env: Any, act: Any, reset: Any, seeds: list[int]) -> dict[str, Any]:
    """Greedy episodes of ``act`` on ``seeds`` (``reset(seed)`` after each env reset)."""
    eps = [
        rollout_episode(act, env, seed, on_reset=lambda _obs, _info, s=seed: reset(s))
        for seed in seeds
    ]
    return _summary([e.success for e in eps], [e.steps for e in eps])


def load_learner(path: Path) -> tuple[PlaceCellActorCritic, Any]:
    ck = load_checkpoint(path, learner="actor_critic", phase="approach")
    cfg = ActorCriticConfig(**ck.config)
    learner = PlaceCellActorCritic(cfg, ck.obs_layout, np.random.default_rng(0))
    learner.load_state_dict(ck.weights)
    return learner, ck


def part_eval(args: argparse.Namespace, seeds: list[int]) -> dict[str, Any]:
    learner, ck = load_learner(Path(args.checkpoint))
    env = make_env("approach")
    t0 = time.perf_counter()
    ours = run_policy(
        env, lambda o: learner.act(o, explore=False), lambda s: learner.reset(), seeds
    )
    ours["eval_wall_s"] = round(time.perf_counter() - t0, 1)
    env.close()
    done = Path(args.out) / "scripted.json"
    ref = (
        json.loads(done.read_text())["scripted"]
        if done.exists()
        else part_scripted(args, seeds)["scripted"]
    )
    ratio = (
        ours["mean_steps_successful"] / ref["mean_steps_successful"]
        if ours["mean_steps_successful"] and ref["mean_steps_successful"]
        else None
    )
    m = ck.metrics
    return {
        "actor_critic": ours,
        "scripted": ref,
        "steps_vs_scripted": round(ratio, 3) if ratio else None,
        "training": {
            "episodes": m.get("episodes"),
            "env_steps": m.get("steps"),
            "wall_s": m.get("wall_s"),
            "seed": ck.seed,
            "last_eval": m.get("eval"),
        },
    }


def part_scripted(args: argparse.Namespace, seeds: list[int]) -> dict[str, Any]:
    """The scripted controller on the held-out seeds (``eval`` reuses it when present)."""
    env = make_env("approach")
    scripted = make_controller("approach", "scripted")
    ref = run_policy(
        env,
        scripted.act,
        lambda s: scripted.reset(context_for(scripted, np.random.default_rng(s), env.world)),
        seeds,
    )
    env.close()
    return {"scripted": ref}


def part_ppo(args: argparse.Namespace, seeds: list[int]) -> dict[str, Any]:
    if args.ppo_steps:
        budget = int(args.ppo_steps)
    else:
        budget = int(load_learner(Path(args.checkpoint))[1].metrics["steps"])
    env = make_env("approach")  # truncates itself at its 600-step limit
    peer = train_peer("PPO", env, budget, args.train_seed)
    res = run_policy(env, peer.policy(), lambda s: None, seeds[: args.ppo_episodes])
    env.close()
    return {
        "ppo": res,
        "env_steps": budget,
        "train_wall_s": round(peer.wall_s, 1),
        "train_cpu_s": round(peer.cpu_s, 1),
        "config": "SB3 PPO defaults, MlpPolicy, same env (shaped task reward)",
    }


def _map_grid() -> tuple[np.ndarray, np.ndarray]:
    ext = ActorCriticConfig().extent_m
    return np.linspace(-ext, ext, 97), np.linspace(-ext, ext, 97)


def part_curve_run(args: argparse.Namespace, guidance: bool) -> dict[str, Any]:
    """One training run of the default config (with or without guidance), episode by episode
    as ``hybrid-nav train`` runs it; with guidance, on until 50 x 500 samples for the maps."""
    episodes = int(args.curve_episodes or ActorCriticConfig().episodes)
    xs, ys = _map_grid()
    maps: dict[int, np.ndarray] = {}
    env = make_env("approach")
    learner = PlaceCellActorCritic(
        ActorCriticConfig(guidance=guidance),
        obs_layout_of(env),
        np.random.default_rng(np.random.SeedSequence([args.train_seed, 7])),
    )
    rows = []
    t0 = time.perf_counter()
    ep = 0
    pending = list(SNAPSHOTS) if guidance else []
    while ep < episodes or (pending and ep < 10 * episodes):  # on to 50 x 500 samples
        if pending and pending[0] == 0:
            maps[pending.pop(0)] = learner.critic_map(xs, ys)
        # snapshots at exact sample counts: step the episode by hand
        stats = _episode_with_snapshots(
            learner, env, episode_seed(args.train_seed, ep), pending, maps, xs, ys
        )
        rows.append(
            {
                "episode": ep,
                "steps": stats.steps,
                "success": stats.success,
                "samples": learner.samples,
            }
        )
        ep += 1
        if ep % 10 == 0:  # a partial record, so a run cut short still plots
            atomic_write_text(
                Path(args.out) / f"curves_{'guidance' if guidance else 'no_guidance'}.json",
                json.dumps(_curve_doc(guidance, ep, t0, learner, rows, maps)),
            )
    env.close()
    return _curve_doc(guidance, ep, t0, learner, rows, maps)


def _curve_doc(
    guidance: bool,
    ep: int,
    t0: float,
    learner: PlaceCellActorCritic,
    rows: list[dict[str, Any]],
    maps: dict[int, np.ndarray],
) -> dict[str, Any]:
    return {
        "guidance": guidance,
        "episodes": ep,
        "wall_s": round(time.perf_counter() - t0, 1),
        "samples": learner.samples,
        "env_steps": sum(r["steps"] for r in rows),
        "success_first_100": round(float(np.mean([r["success"] for r in rows[:100]])), 3),
        "success_last_25": round(float(np.mean([r["success"] for r in rows[-25:]])), 3),
        "first_episode_90pct_of_25": _first_window(rows, 25, 0.9),
        "rows": rows,
        "maps": {str(k): m.round(5).tolist() for k, m in maps.items()},
    }


def part_plot(args: argparse.Namespace, out: Path) -> dict[str, Any]:
    """The PNGs from the curve runs; ``--guidance-metrics`` (a ``hybrid-nav train`` run's
    metrics.jsonl, default config) stands in for the run with guidance, and ``--map-checkpoint``
    adds the critic of a checkpoint (e.g. that run continued to 50 x 500 samples)."""
    runs: dict[str, Any] = {}
    for name in ("guidance", "no_guidance"):
        f = out / f"curves_{name}.json"
        if f.exists():
            runs[name] = json.loads(f.read_text())
    maps = {int(k): np.array(v) for k, v in runs.get("guidance", {}).get("maps", {}).items()}
    if args.guidance_metrics:
        rows = [
            json.loads(line)
            for line in Path(args.guidance_metrics).read_text().splitlines()
            if line.strip()
        ]
        runs["guidance"] = {"rows": rows, "source": str(args.guidance_metrics)}
    if not runs:
        return {"error": "no curves_*.json yet"}
    xs, ys = _map_grid()
    if args.map_checkpoint:
        learner, ck = load_learner(Path(args.map_checkpoint))
        maps[int(ck.extra["learner"]["samples"])] = learner.critic_map(xs, ys)
    _plot_curves(runs, out / "learning_curves.png")
    pngs = ["learning_curves.png"]
    if maps:
        _plot_maps(maps, xs, ys, out / "critic_maps.png")
        pngs.append("critic_maps.png")
    summary = {
        name: {
            "episodes": len(r["rows"]),
            "success_first_25": round(float(np.mean([x["success"] for x in r["rows"][:25]])), 3),
            "success_last_25": round(float(np.mean([x["success"] for x in r["rows"][-25:]])), 3),
            "mean_steps_last_25": round(float(np.mean([x["steps"] for x in r["rows"][-25:]])), 1),
            "first_episode_90pct_of_25": _first_window(r["rows"], 25, 0.9),
        }
        for name, r in runs.items()
    }
    return {"pngs": pngs, "critic_map_samples": sorted(maps), "curves": summary}


def _episode_with_snapshots(
    learner: PlaceCellActorCritic,
    env: Any,
    seed: int,
    pending: list[int],
    maps: dict[int, np.ndarray],
    xs: np.ndarray,
    ys: np.ndarray,
) -> Any:
    """One training episode, the critic mapped as soon as the samples reach each pending
    count."""
    from hybrid_nav.neural.base import EpisodeStats, Transition

    def observe(step: Step) -> None:
        learner.observe(
            Transition(
                step.obs,
                step.action,
                step.reward,
                step.next_obs,
                step.terminated,
                step.truncated,
                step.info,
            )
        )
        while pending and learner.samples >= pending[0]:
            maps[pending.pop(0)] = learner.critic_map(xs, ys)

    ep = rollout_episode(
        lambda obs: learner.act(obs, explore=True),
        env,
        seed,
        on_reset=lambda _obs, _info: learner.reset(),
        on_step=observe,
    )
    learner.end_episode(ep.info)
    return EpisodeStats(ep.steps, ep.ret, ep.success)


def _first_window(rows: list[dict[str, Any]], k: int, level: float) -> int | None:
    s = np.array([r["success"] for r in rows], dtype=float)
    for i in range(k, len(s) + 1):
        if s[i - k : i].mean() >= level:
            return i
    return None


def _save(fig: Any, path: Path) -> None:

    save_figure_png(fig, path)


def _plot_curves(runs: dict[str, Any], path: Path, window: int = 10) -> None:
    success, steps = [], []
    for i, (name, run) in enumerate(runs.items()):
        rows = run["rows"]
        eps = list(range(1, len(rows) + 1))
        label = name.replace("_", " ")
        success.append(
            Series(label, eps, [float(r["success"]) for r in rows], window, colour=f"C{i}")
        )
        steps.append(Series(label, eps, [float(r["steps"]) for r in rows], window, colour=f"C{i}"))
    write_curves(
        path,
        [
            Panel("success", success, ylim=(-0.05, 1.05), legend="lower right"),
            Panel("steps / episode", steps, legend=None),
        ],
        "actor_critic on Approach-v0: with and without the guidance rules",
    )


def _plot_maps(maps: dict[int, np.ndarray], xs: np.ndarray, ys: np.ndarray, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = sorted(maps)
    fig, axes = plt.subplots(1, len(keys), figsize=(3.4 * len(keys), 3.4))
    axes = np.atleast_1d(axes)
    vmax = max(1e-6, max(float(np.abs(m).max()) for m in maps.values()))
    for ax, key in zip(axes, keys, strict=True):
        im = ax.imshow(
            maps[key],
            origin="lower",
            extent=(xs[0], xs[-1], ys[0], ys[-1]),
            cmap="viridis",
            vmin=min(0.0, min(float(m.min()) for m in maps.values())),
            vmax=vmax,
        )
        title = {
            0: "0 samples",
            1: "1 sample",
            500: "1 epoch of 500 samples",
            25000: "50 epochs of 500 samples",
        }.get(key, f"{key} samples ({key / 500:.0f} epochs)")
        ax.set_title(f"critic after\n{title}", fontsize=9)
        ax.set_xlabel("landmark ahead x (m)")
        ax.plot([0], [0], "w^", ms=6)
    axes[0].set_ylabel("landmark left y (m)")
    fig.colorbar(im, ax=list(axes), shrink=0.8, label="C(p)")
    _save(fig, path)


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument(
        "--parts",
        nargs="+",
        default=["scripted", "eval", "ppo", "curves_guidance", "curves_no_guidance", "plot"],
        choices=["scripted", "eval", "ppo", "curves_guidance", "curves_no_guidance", "plot"],
    )
    ap.add_argument("--checkpoint", default=str(SHIPPED))
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument(
        "--seed",
        type=int,
        default=20000,
        help="first held-out seed (never used in training or tuning)",
    )
    ap.add_argument("--train-seed", type=int, default=0)
    ap.add_argument(
        "--ppo-steps",
        type=int,
        default=None,
        help="PPO env steps (default: the checkpoint's training steps)",
    )
    ap.add_argument(
        "--ppo-episodes",
        type=int,
        default=100,
        help="held-out episodes for PPO (the first of --seed ..)",
    )
    ap.add_argument("--curve-episodes", type=int, default=None)
    ap.add_argument(
        "--guidance-metrics",
        default=None,
        help="plot: metrics.jsonl of a default training run as the guided curve",
    )
    ap.add_argument(
        "--map-checkpoint", default=None, help="plot: also map the critic of this checkpoint"
    )
    ap.add_argument("--out", default=str(ROOT / "bench_out" / "actor_critic"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(args.seed, args.seed + args.episodes))
    for part in args.parts:
        fn = {
            "eval": lambda: part_eval(args, seeds),
            "ppo": lambda: part_ppo(args, seeds),
            "scripted": lambda: part_scripted(args, seeds),
            "curves_guidance": lambda: part_curve_run(args, True),
            "curves_no_guidance": lambda: part_curve_run(args, False),
            "plot": lambda: part_plot(args, out),
        }[part]
        res = {
            "part": part,
            "load_avg_1min": round(os.getloadavg()[0], 2),
            **fn(),
            "load_avg_1min_end": round(os.getloadavg()[0], 2),
        }
        atomic_write_text(out / f"{part}.json", json.dumps(res))
    result: dict[str, Any] = {
        "bench": "actor_critic",
        "held_out_seeds": [seeds[0], seeds[-1]],
        "cpus": os.cpu_count(),
        "targets": TARGETS,
    }
    for part in ("scripted", "eval", "ppo", "curves_guidance", "curves_no_guidance", "plot"):
        f = out / f"{part}.json"
        if f.exists():
            doc = json.loads(f.read_text())
            result[part] = {k: v for k, v in doc.items() if k not in ("rows", "maps")}
    emit(result, seeds, clock, argv=script_argv(__file__, argv), indent=None)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
