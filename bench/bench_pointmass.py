"""Seed 001's point-mass course: the gaussian_ac checkpoint on held-out spawns, a spawn map, the
reward curve and an SB3 PPO peer at the same number of environment steps. Prints JSON.

    python bench/bench_pointmass.py --run out/gaussian_ac --out out/bench_pointmass
    python bench/bench_pointmass.py --no-peer            # the shipped checkpoint only

``gaussian_ac`` acts greedily (the Gaussian's mean); ``gaussian_ac_sampled`` samples its
actions from the Gaussian, as the seed's robot does in training.

Held-out spawns: ``reset(seed=s)`` for s in 20000..20099 (uniform over the free course); the
trainer's episodes and evaluations use seeds hashed from (run seed, episode), and no spawn of
this range was looked at while choosing the settings. The spawn map starts the greedy policy
at rest from every free point of a regular grid (disturbance seeded by the grid index).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from hybrid_nav.fileio import save_figure_png
from hybrid_nav.neural.checkpoint import load_checkpoint, shipped_checkpoint
from hybrid_nav.neural.gaussian_ac import GaussianACConfig, GaussianActorCritic
from hybrid_nav.rollout import rollout_episode
from hybrid_nav.runner.curves import Panel, Series, write_curves
from hybrid_nav.runner.peers import train_peer
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.tasks.pointmass import PointMassEnv

HELD_OUT = range(20000, 20100)


def load_learner(path: Path) -> GaussianActorCritic:
    """The greedy policy of a gaussian_ac checkpoint (config from the checkpoint)."""
    from hybrid_nav.neural.base import config_from_dict

    ck = load_checkpoint(
        path, learner="gaussian_ac", phase="pointmass", obs_layout=PointMassEnv.obs_layout
    )
    learner = GaussianActorCritic(
        config_from_dict(GaussianACConfig, ck.config), ck.obs_layout, np.random.default_rng(0)
    )
    learner.load_state_dict(ck.weights)
    return learner


def episode(policy, env: PointMassEnv, seed: int, pos=None) -> tuple[bool, int, float]:
    """One greedy episode (the shared rollout, at most the env's ``max_steps``): (success,
    steps, start x)."""
    start: list[float] = []
    ep = rollout_episode(
        policy,
        env,
        seed,
        max_steps=env.max_steps,
        reset_options=None if pos is None else {"pos": pos},
        on_reset=lambda obs, _info: start.append(float(obs[0])),
    )
    return ep.success, ep.steps, start[0]


def held_out(policy, env: PointMassEnv) -> dict[str, Any]:
    res = [episode(policy, env, s) for s in HELD_OUT]
    ok = np.array([r[0] for r in res])
    steps = np.array([r[1] for r in res])
    left = np.array([r[2] < -0.1 for r in res])
    return {
        "spawns": len(res),
        "seeds": f"{HELD_OUT.start}-{HELD_OUT.stop - 1}",
        "success": float(ok.mean()),
        "mean_steps": float(steps.mean()),
        "mean_steps_success": float(steps[ok].mean()) if ok.any() else None,
        "success_left_of_bar": float(ok[left].mean()) if left.any() else None,
        "spawns_left_of_bar": int(left.sum()),
        "success_right_of_bar": float(ok[~left].mean()) if (~left).any() else None,
    }


def _png(fig, path: Path) -> None:

    save_figure_png(fig, path)


def spawn_map(policy, env: PointMassEnv, path: Path, n: int = 25) -> dict[str, Any]:
    """Greedy episodes from an n x n grid of rest starts: colour = steps, x = failure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    g = np.linspace(-0.96, 0.96, n)
    pts, ok, steps = [], [], []
    for i, (x, y) in enumerate((x, y) for y in g for x in g):
        if not env.free(np.array([x, y])):
            continue
        s, k, _ = episode(policy, env, 30000 + i, pos=(x, y))
        pts.append((x, y)), ok.append(s), steps.append(k)
    pts, ok, steps = np.array(pts), np.array(ok), np.array(steps)
    fig, ax = plt.subplots(figsize=(6, 5.4))
    cfg = env.cfg
    ax.add_patch(
        Rectangle(
            (cfg.obstacle[0], cfg.obstacle[2]),
            cfg.obstacle[1] - cfg.obstacle[0],
            cfg.obstacle[3] - cfg.obstacle[2],
            color="0.3",
        )
    )
    ax.add_patch(Circle(cfg.goal, cfg.goal_radius, fill=False, color="C2", lw=2))
    sc = ax.scatter(pts[ok, 0], pts[ok, 1], c=steps[ok], cmap="viridis", s=38, marker="s")
    ax.scatter(pts[~ok, 0], pts[~ok, 1], color="red", marker="x", s=30, label="failure")
    fig.colorbar(sc, ax=ax, label="steps to the goal (dt = 0.1 s)")
    ax.set_xlim(cfg.bounds[0], cfg.bounds[1])
    ax.set_ylim(cfg.bounds[2], cfg.bounds[3])
    ax.set_aspect("equal")
    ax.set_title(
        f"gaussian_ac (greedy) from {len(pts)} rest starts: {ok.mean():.1%} reach the goal",
        fontsize=9,
    )
    if (~ok).any():
        ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    _png(fig, path)
    return {
        "png": str(path),
        "starts": len(pts),
        "success": float(ok.mean()),
        "mean_steps_success": float(steps[ok].mean()) if ok.any() else None,
    }


def reward_curve(run: Path, path: Path, window: int = 20) -> dict[str, Any]:
    """Reward per training episode (seed 001's Fig. 4: its mean over ``window`` episodes) and
    the episode lengths (log scale: a spawn on the goal ends in one step)."""
    rows = [
        json.loads(line)
        for line in (run / "metrics.jsonl").read_text().splitlines()
        if line.strip()
    ]
    ep = np.array([r["episode"] + 1 for r in rows])
    ret = np.array([r["return"] for r in rows])
    steps = np.array([r["steps"] for r in rows])
    write_curves(
        path,
        [
            Panel(
                "reward per episode",
                [
                    Series("episode", ep, ret, colour="0.75"),
                    Series("", ep, ret, window, colour="C0"),
                ],
            ),
            Panel(
                "steps (limit 1800)",
                [Series("", ep, steps, style=".", colour="C1")],
                log=True,
                legend=None,
            ),
        ],
        "gaussian_ac on the point-mass course (seed 001 Fig. 4)",
    )
    return {
        "png": str(path),
        "mean_return_first_20": float(ret[:20].mean()),
        "mean_return_last_20": float(ret[-20:].mean()),
        "mean_steps_first_20": float(steps[:20].mean()),
        "mean_steps_last_20": float(steps[-20:].mean()),
    }


def ppo_peer(steps: int, seed: int) -> dict[str, Any]:
    """SB3 PPO (default hyper-parameters) on the same task for ``steps`` env steps."""
    peer = train_peer("PPO", PointMassEnv(), int(steps), seed)
    res = held_out(peer.policy(), PointMassEnv())
    return {
        "algo": "SB3 PPO (defaults, MlpPolicy 64-64)",
        "env_steps": int(steps),
        "wall_s": round(peer.wall_s, 1),
        **res,
    }


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--checkpoint",
        type=Path,
        default=None,
        help="gaussian_ac checkpoint (default: RUN/checkpoint.npz, else shipped)",
    )
    ap.add_argument(
        "--run",
        type=Path,
        default=None,
        help="a hybrid-nav train output folder (metrics.jsonl for the reward curve)",
    )
    ap.add_argument("--out", type=Path, default=Path("out/bench_pointmass"))
    ap.add_argument("--grid", type=int, default=25)
    ap.add_argument("--no-peer", action="store_true")
    ap.add_argument("--peer-seed", type=int, default=0)
    args = ap.parse_args(argv)
    ckpt = args.checkpoint or (
        args.run / "checkpoint.npz" if args.run else shipped_checkpoint("gaussian_ac", "pointmass")
    )
    args.out.mkdir(parents=True, exist_ok=True)
    learner = load_learner(ckpt)  # its generator seeded 0: the sampled runs are repeatable
    meta = load_checkpoint(ckpt).metrics

    def policy(o):
        return learner.act(o, explore=False)

    out: dict[str, Any] = {
        "checkpoint": str(ckpt),
        "training": {k: meta.get(k) for k in ("episodes", "steps", "wall_s")},
        "gaussian_ac": held_out(policy, PointMassEnv()),
        "gaussian_ac_sampled": held_out(lambda o: learner.act(o, explore=True), PointMassEnv()),
        "spawn_map": spawn_map(policy, PointMassEnv(), args.out / "spawn_map.png", args.grid),
    }
    if args.run is not None:
        out["reward_curve"] = reward_curve(args.run, args.out / "reward_per_episode.png")
        out["learning_curve_png"] = str(args.run / "learning_curve.png")
    if not args.no_peer:
        out["peer"] = ppo_peer(int(meta["steps"]), args.peer_seed)
    emit(
        out,
        list(HELD_OUT),
        clock,
        args.out / "bench_pointmass.json",
        argv=script_argv(__file__, argv),
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
