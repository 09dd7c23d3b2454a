"""Seed 002's homing figures: goal identification and efficacy over 40 episodes as the seed
counts them, a learning curve, and an SB3 DQN peer at the same step budget. Prints JSON.

    python bench/bench_homing.py --out out/bench_homing              # protocol + shipped + DQN
    python bench/bench_homing.py --out out/bench_homing --no-peer
    python bench/bench_homing.py --out out/bench_homing --seeds --no-shipped --no-peer  # map only
    python bench/bench_homing.py --out out/w7 --seeds 200 --world-seed 7 --no-map --no-shipped \
        --no-peer                                            # protocol in a sampled world

Four parts:

``protocol``  the seed's experiment (§IV-V) on fresh runs: the exploratory PCA episode, 30
    training episodes (learning, epsilon-greedy) and 10 testing episodes (greedy, frozen), one
    robot carried from each episode into the next by the U-shaped abduction; the figures count
    all 40, as the seed does: goal identification = 1 - wrong stops / stops (seed 1 - 2/38 =
    94.7 %), efficacy = episodes ending home / 40 (seed (40 - 4)/40 = 90 %). Run seeds
    ``--seeds`` (default 100, 101: held out; the defaults were chosen on run seeds 0-2).
``shipped``   the shipped checkpoint, greedy, on 40 episodes whose abduction seeds 30000..30039
    were never used in training or tuning (the trainer draws its seeds from hashes of (run seed,
    episode)).
``peer``      SB3 DQN (defaults, MlpPolicy, the same 768 histogram inputs, Discrete(4) with the
    stop as an action of its own) trained on the same task for as many env steps as the first
    protocol run took (exploration included), then 40 greedy episodes as ``shipped``.

``nrb_map``  the shipped checkpoint's similarity NRB (eq. 3) on a grid round the home, at the
    home heading and best of 12 headings: ``nrb_map.png`` and where the goal test fires.

CPU seconds (``time.process_time``) are given beside wall seconds: the machine is shared.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from hybrid_nav.fileio import atomic_write_json, save_figure_png
from hybrid_nav.neural.base import EpisodeStats, apply_overrides
from hybrid_nav.neural.homing import (
    HomingLearner,
    HomingLearnerConfig,
    load_homing_learner,
    seed_counts,
)
from hybrid_nav.neural.train import episode_seed
from hybrid_nav.rollout import rollout
from hybrid_nav.runner.peers import train_peer
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.scenario import WorldSpec
from hybrid_nav.sim.sampling import sample_world
from hybrid_nav.sim.world import TableFrame
from hybrid_nav.tasks import make_env
from hybrid_nav.tasks.homing import STRIPS, HomingConfig, HomingEnv, homing_histograms

HELD_OUT = range(30000, 30040)


def sampled_homing_world(world_seed: int) -> tuple[WorldSpec, tuple[float, float, float]]:
    """A world never tuned on, for the protocol: the navigation benchmarks' sampler
    (:func:`hybrid_nav.sim.sampling.sample_world`: arena 4.5-10 m, table pose, landmark
    colour, obstacles, distractors, decoys) dressed as the homing world is (1.2 m walls, 40
    posters and 30 rugs drawn from ``world_seed``, the planar base), and its home pose: 1.1 m
    in front of the table's face, facing it, as ``HomingConfig.home`` is in the homing world."""
    rng = np.random.default_rng(np.random.SeedSequence([world_seed, 2002]))
    world = sample_world(rng)
    world["arena"].update(
        wall_height=1.2,
        posters={"count": 40, "seed": world_seed, "height_m": [0.3, 1.0]},
        rugs={"count": 30, "seed": world_seed + 1, "width_m": [0.3, 0.9], "height_m": [0.3, 0.9]},
    )
    t = WorldSpec.model_validate(world).table
    frame = TableFrame(t.position[0], t.position[1], math.radians(t.yaw_deg), *t.size)
    # 1.1 m in front of the face, on the table's axis, facing it (as in the homing world)
    home = (*frame.to_world(-(frame.depth / 2 + 1.1), 0.0), float(t.yaw_deg))
    world["robot"] = {"start": list(home), "base": "planar"}
    return WorldSpec.model_validate(world), home


def protocol_run(
    seed: int,
    train_episodes: int = 30,
    test_episodes: int = 10,
    strips: int = STRIPS,
    overrides: tuple[str, ...] = (),
    world_seed: int | None = None,
) -> dict[str, Any]:
    """The seed's 30 + 10 episodes on one fresh robot and learner (``strips``: the task's
    histogram strips, 1 = the seed's whole image; ``overrides``: learner ``KEY=VALUE``s;
    ``world_seed``: in :func:`sampled_homing_world`'s world instead of the homing world)."""
    if world_seed is None:
        env = HomingEnv(config=HomingConfig(strips=strips))
    else:
        world, home = sampled_homing_world(world_seed)
        env = HomingEnv(world, config=HomingConfig(strips=strips, home=home))
    cfg = apply_overrides(HomingLearnerConfig(episodes=train_episodes), list(overrides))
    learner = HomingLearner(
        cfg, env.obs_layout, np.random.default_rng(np.random.SeedSequence([seed, 7]))
    )
    c0, w0 = time.process_time(), time.perf_counter()
    steps0 = learner.config.explore_steps
    pre = learner.pretrain(env)
    stats: list[EpisodeStats] = []
    for ep in range(train_episodes):
        stats.append(learner.run_episode(env, episode_seed(seed, ep)))
    for i in range(test_episodes):
        stats.append(
            learner.run_episode(env, episode_seed(seed, 10**6 + i), explore=False, learn=False)
        )
    env.close()
    return {
        "seed": seed,
        "world_seed": world_seed,
        "strips": strips,
        "overrides": list(overrides),
        **seed_counts(stats),
        "test_only": seed_counts(stats[train_episodes:]),
        "env_steps": steps0 + int(sum(s.steps for s in stats[:train_episodes])),
        "pca_components": pre["pca_components"],
        "steps_per_episode": [s.steps for s in stats],
        "home_distance_m": [round(s.logs.get("home_distance_m", float("nan")), 3) for s in stats],
        "cpu_s": round(time.process_time() - c0, 1),
        "wall_s": round(time.perf_counter() - w0, 1),
    }


def greedy_episodes(
    policy: Any, seeds: range, reset: Any = None, sense: Any = None
) -> dict[str, Any]:
    """Greedy episodes of ``policy(obs) -> action`` on one robot carried from one to the next
    (``reset()``, if given, at each episode's start; ``sense(info)``, if given, after the reset
    and every step: the range rays the homing learner reads, as in its ``run_episode``)."""

    def on_reset(_obs: Any, info: dict[str, Any]) -> None:
        if reset is not None:
            reset()
        if sense is not None:
            sense(info)

    env = make_env("homing")
    eps = rollout(
        policy,
        env,
        seeds,
        on_reset=on_reset,
        on_step=None if sense is None else (lambda step: sense(step.info)),
    )
    env.close()
    return seed_counts(
        [
            EpisodeStats(
                e.steps,
                0.0,
                bool(e.info["is_success"]),
                {"wrong_stop": float(e.info["wrong_stop"]), "timeout": float(not e.terminated)},
            )
            for e in eps
        ]
    )


def dqn_peer(steps: int, seed: int, episodes: int = 40) -> dict[str, Any]:
    w0 = time.perf_counter()
    env = make_env("homing")
    peer = train_peer("DQN", env, steps, seed)
    env.close()
    act = peer.policy()

    def policy(obs: np.ndarray) -> int:
        return int(act(obs))

    out = greedy_episodes(policy, HELD_OUT[:episodes])
    return {
        "config": "SB3 DQN defaults, MlpPolicy, same env; stop is its 4th action",
        "env_steps": steps,
        **out,
        "train_cpu_s": round(peer.cpu_s, 1),
        "wall_s": round(time.perf_counter() - w0, 1),
    }


def nrb_survey(
    learner: HomingLearner, env: Any, half_m: float = 1.5, step_m: float = 0.15, headings: int = 12
) -> dict[str, Any]:
    """The goal test's similarity NRB (eq. 3) over a grid of poses round the home: at the home
    heading, and the largest over ``headings`` headings (what a turning robot could stop on).
    Also the approach similarity NRB_a (``approach_kappa``). Ground-truth poses: a figure."""
    import math

    hx, hy, hyaw = env.cfg.home
    xs = np.arange(-half_m, half_m + 1e-9, step_m)
    robot = env.world.robot
    nrb_home = np.full((len(xs), len(xs)), np.nan)
    nrb_best = np.full_like(nrb_home, np.nan)
    near_home = np.full_like(nrb_home, np.nan)
    free = env.world.spec
    for i, dy in enumerate(xs):
        for j, dx in enumerate(xs):
            x, y = hx + dx, hy + dy
            if abs(x) > free.arena.size[0] / 2 - 0.4 or abs(y) > free.arena.size[1] / 2 - 0.4:
                continue
            best = -1.0
            for k in range(headings):
                yaw = math.radians(hyaw) + 2 * math.pi * k / headings
                robot.reset_pose(x, y, yaw)
                env.world.step(1)
                obs = np.concatenate(
                    [homing_histograms(env.camera.render().rgb, env.cfg.strips), env.home_hist]
                )
                nrb = learner.features(obs)[1]
                if k == 0:
                    nrb_home[i, j] = nrb
                    near_home[i, j] = learner.features(obs, learner.config.approach_kappa)[1]
                best = max(best, nrb)
            nrb_best[i, j] = best
    dist = np.hypot(*np.meshgrid(xs, xs))
    return {
        "offsets_m": xs,
        "nrb_home_heading": nrb_home,
        "nrb_best_heading": nrb_best,
        "nrb_approach_home_heading": near_home,
        "distance_m": dist,
    }


def survey_summary(sv: dict[str, Any], psi_upper: float, radius_m: float) -> dict[str, Any]:
    """Where the goal test fires: poses (any heading) passing psi_upper inside / outside the
    home radius, and NRB by distance band at the home heading."""
    d, best, home = sv["distance_m"], sv["nrb_best_heading"], sv["nrb_home_heading"]
    ok = ~np.isnan(best)
    fires = ok & (best >= psi_upper)
    bands = {}
    for lo in np.arange(0.0, 1.6, 0.25):
        m = ok & (d >= lo) & (d < lo + 0.25)
        if m.any():
            bands[f"{lo:.2f}-{lo + 0.25:.2f} m"] = round(float(np.nanmean(home[m])), 3)
    return {
        "positions": int(ok.sum()),
        "fires_inside_radius": int((fires & (d < radius_m)).sum()),
        "positions_inside_radius": int((ok & (d < radius_m)).sum()),
        "fires_outside_radius": int((fires & (d >= radius_m)).sum()),
        "farthest_firing_m": round(float(d[fires].max()), 2) if fires.any() else None,
        "nrb_home_heading_by_distance": bands,
    }


def plot_nrb_map(sv: dict[str, Any], psi_upper: float, radius_m: float, path: Path) -> None:
    """The NRB map: the goal test's similarity round the home at the home heading and best over
    headings (psi_upper contour, home radius), and NRB against distance."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xs = sv["offsets_m"]
    ext = (xs[0], xs[-1], xs[0], xs[-1])
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.3))
    for ax, key, title in (
        (axes[0], "nrb_home_heading", "NRB facing the home heading"),
        (axes[1], "nrb_best_heading", "NRB, best of 12 headings"),
    ):
        im = ax.imshow(sv[key], origin="lower", extent=ext, vmin=0, vmax=1, cmap="viridis")
        ax.contour(xs, xs, np.nan_to_num(sv[key]), levels=[psi_upper], colors="r", linewidths=1)
        ax.add_patch(plt.Circle((0, 0), radius_m, fill=False, color="w", ls="--"))
        ax.plot(0, 0, "w+")
        ax.set_title(f"{title} (red: psi_upper {psi_upper})", fontsize=9)
        ax.set_xlabel("x - home x (m)")
        ax.set_ylabel("y - home y (m)")
        fig.colorbar(im, ax=ax, fraction=0.046)
    d = sv["distance_m"].ravel()
    for key, lab in (
        ("nrb_home_heading", "NRB (goal test)"),
        ("nrb_approach_home_heading", "NRB_a (approach shaping)"),
        ("nrb_best_heading", "NRB best heading"),
    ):
        axes[2].plot(d, sv[key].ravel(), ".", ms=3, label=lab)
    axes[2].axhline(psi_upper, color="r", lw=0.8)
    axes[2].axvline(radius_m, color="0.5", ls="--", lw=0.8)
    axes[2].set_xlabel("distance from home (m)")
    axes[2].set_ylabel("similarity")
    axes[2].legend(fontsize=8)
    fig.suptitle("homing (seed 002): NRB map round the home", fontsize=10)
    fig.tight_layout()
    save_figure_png(fig, path)


def plot_curve(runs: list[dict[str, Any]], path: Path) -> None:
    """Steps per episode over the 40 episodes of each protocol run, with the seed's cubic fit
    (its Fig. 3); training and testing episodes marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for k, run in enumerate(runs):
        steps = np.array(run["steps_per_episode"], dtype=float)
        ep = np.arange(1, len(steps) + 1)
        ax.plot(ep, steps, "o", ms=3, color=f"C{k}", label=f"run seed {run['seed']}")
        if len(ep) >= 4:
            fit = np.polyval(np.polyfit(ep, steps, 3), ep)
            ax.plot(ep, fit, "-", color=f"C{k}", lw=1)
    ax.axvline(30.5, color="0.5", ls="--", lw=0.8)
    ax.text(31, ax.get_ylim()[1] * 0.9, "testing", fontsize=8)
    ax.set_xlabel("episode (1-30 training, 31-40 testing)")
    ax.set_ylabel("steps to stop (500 = time-out)")
    ax.set_title("homing (seed 002): steps per episode, cubic fit as the seed's Fig. 3")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure_png(fig, path)


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/bench_homing")
    ap.add_argument(
        "--seeds", type=int, nargs="*", default=[100, 101], help="protocol run seeds (held out)"
    )
    ap.add_argument(
        "--strips",
        type=int,
        default=STRIPS,
        help="histogram strips of the protocol runs (1: the seed's whole image)",
    )
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="learner option of the protocol runs (as train --set)",
    )
    ap.add_argument(
        "--world-seed",
        type=int,
        default=None,
        help="protocol runs in a sampled world (other arena, table pose, colours, "
        "clutter, posters) instead of the homing world",
    )
    ap.add_argument("--no-peer", action="store_true")
    ap.add_argument("--no-shipped", action="store_true")
    ap.add_argument("--no-map", action="store_true", help="skip the NRB map")
    ap.add_argument("--map-step", type=float, default=0.15, help="NRB map grid step (m)")
    ap.add_argument(
        "--peer-steps",
        type=int,
        default=None,
        help="DQN env steps (default: the first protocol run's)",
    )
    ap.add_argument("--peer-episodes", type=int, default=40, help="DQN greedy test episodes")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result: dict[str, Any] = {"seed_reported": {"goal_identification": 0.947, "efficacy": 0.90}}

    def save() -> None:  # after every part: a long run keeps what it has measured
        atomic_write_json(out / "bench_homing.json", result)

    if not args.no_map:  # the shipped checkpoint's goal test round the home
        agent = load_homing_learner()
        env = make_env("homing")
        c0 = time.process_time()
        sv = nrb_survey(agent, env, step_m=args.map_step)
        plot_nrb_map(sv, agent.config.psi_upper, env.cfg.home_radius_m, out / "nrb_map.png")
        result["nrb_map"] = {
            **survey_summary(sv, agent.config.psi_upper, env.cfg.home_radius_m),
            "png": str(out / "nrb_map.png"),
            "cpu_s": round(time.process_time() - c0, 1),
        }
        env.close()
        save()
    if not args.no_shipped:
        agent = load_homing_learner()
        c0 = time.process_time()
        result["shipped"] = {
            **greedy_episodes(
                lambda o: int(agent.act(o, explore=False)), HELD_OUT, agent.reset, agent.sense_info
            ),
            "cpu_s": round(time.process_time() - c0, 1),
        }
        save()
    runs = []
    for s in args.seeds:
        runs.append(
            protocol_run(
                s, strips=args.strips, overrides=tuple(args.set), world_seed=args.world_seed
            )
        )
        result["protocol"] = runs
        save()
    if runs:
        result["protocol_mean"] = {
            k: float(np.mean([r[k] for r in runs]))
            for k in ("goal_identification", "efficacy", "mean_steps")
        }
        plot_curve(runs, out / "learning_curve.png")
        result["learning_curve"] = str(out / "learning_curve.png")
        save()
    steps = args.peer_steps or (runs[0]["env_steps"] if runs else None)
    if not args.no_peer and steps:
        result["peer_dqn"] = dqn_peer(steps, args.seeds[0] if args.seeds else 0, args.peer_episodes)
        save()
    emit(
        {k: v for k, v in result.items() if k != "protocol"}
        | {
            "protocol": [
                {k: v for k, v in r.items() if k not in ("steps_per_episode", "home_distance_m")}
                for r in runs
            ]
        },
        list(HELD_OUT),
        clock,
        argv=script_argv(__file__, argv),
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
