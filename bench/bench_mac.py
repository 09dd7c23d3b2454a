"""The modular actor-critic's figures (issue 10, part 4; Muse & Wermter 2009): prints one JSON
line. "No retraining" is the paper's claim: the same weights on two platforms, measured here.

Parts (``--parts``, each also written to ``OUT/PART.json``):

``eval``
    The checkpoint (default: the shipped one, trained on the tall ``peoplebot``) through the
    user's path (``hybrid-nav eval approach --controller mac --scenario scenarios/mac_P.yaml``:
    the learned controller, greedy, the scenario's diff-drive base with sensor noise) on both
    platforms, held-out seeds ``--seed .. --seed + episodes - 1``; beside it the untrained
    modules (zero weights: greedy and uniformly random actions) on the first
    ``--untrained-episodes`` of those seeds.
``worlds``
    The same on ``--worlds`` sampled worlds (``hybrid_nav.sim.sampling``, sampler seeds
    ``--world-seed ..``), ``--world-episodes`` each, both platforms.
``cross``
    Retraining, to compare with: the default training run on the short ``aibo`` (training seed
    ``--train-seed``), evaluated on both platforms on the ``eval`` seeds. If the tall robot's
    weights do as well on the Aibo as the Aibo's own, no retraining is needed.
``ppo``
    SB3 PPO (defaults, ``MlpPolicy``) on ApproachPanTilt-v0 (tall robot, planar base as our
    training) for as many env steps as the checkpoint's training took; evaluated (deterministic)
    on both platforms' scenarios on the first ``--ppo-episodes`` eval seeds.
``curve``
    A default training run on the tall robot, with the greedy policy evaluated on *both*
    platforms every ``--curve-every`` episodes (``--curve-eval`` held-out seeds each):
    ``learning_curve.png`` (training success, moving average; eval success per platform).

    python bench/bench_mac.py --out bench_out/mac                 # all parts, in turn
"""

from __future__ import annotations

import argparse
import json
import resource
import time
from pathlib import Path
from typing import Any

import numpy as np

from hybrid_nav.fileio import atomic_write_text
from hybrid_nav.neural.checkpoint import load_checkpoint
from hybrid_nav.neural.mac import MacConfig, ModularActorCritic
from hybrid_nav.neural.train import TrainOptions, episode_seed, train
from hybrid_nav.rollout import rollout
from hybrid_nav.runner.curves import Panel, Series, write_curves
from hybrid_nav.runner.evaluate import evaluate
from hybrid_nav.runner.peers import train_peer
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.scenario import CameraSpec, load_scenario
from hybrid_nav.tasks import make_env

ROOT = Path(__file__).resolve().parents[1]

SHIPPED = ROOT / "hybrid_nav" / "checkpoints" / "mac_approach.npz"
PLATFORMS = ("peoplebot", "aibo")
ENV_ID = "hybrid_nav/ApproachPanTilt-v0"
TARGET = 0.9


def cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return round(r.ru_utime + r.ru_stime, 1)


def scenario_world(platform: str) -> Any:
    return load_scenario(ROOT / "scenarios" / f"mac_{platform}.yaml", controllers=False).world


def run_learner(
    learner: ModularActorCritic, world: Any, seeds: list[int], explore: bool
) -> dict[str, Any]:
    env = make_env("approach", world, env_id=ENV_ID)
    stats = [learner.run_episode(env, s, explore=explore, learn=False) for s in seeds]
    env.close()
    ok = np.array([s.success for s in stats])
    return {
        "episodes": len(stats),
        "success": round(float(ok.mean()), 4),
        "mean_steps": round(float(np.mean([s.steps for s in stats])), 1),
    }


def untrained() -> ModularActorCritic:
    env = make_env("approach", env_id=ENV_ID)
    layout = list(env.obs_layout)
    env.close()
    return ModularActorCritic(MacConfig(), layout, np.random.default_rng(0))


def eval_checkpoint(ckpt: str, world: Any, seed: int, episodes: int) -> dict[str, Any]:
    r = evaluate("approach", "mac", episodes, seed, progress=False, checkpoint=ckpt, world=world)
    return {
        "episodes": r["episodes"],
        "success": round(r["success_rate"], 4),
        "mean_steps": round(r["mean_steps"], 1),
    }


def part_eval(args: argparse.Namespace) -> dict[str, Any]:
    seeds = list(range(args.seed, args.seed + args.episodes))
    ck = load_checkpoint(args.checkpoint)
    out: dict[str, Any] = {
        "checkpoint": str(args.checkpoint),
        "seeds": [seeds[0], seeds[-1]],
        "trained_on": ck.extra.get("platform", "peoplebot"),
        "training": ck.metrics,
    }
    for pf in PLATFORMS:
        world = scenario_world(pf)
        few = seeds[: args.untrained_episodes]
        out[pf] = {
            "mac": eval_checkpoint(str(args.checkpoint), world, args.seed, args.episodes),
            "untrained_greedy": run_learner(untrained(), world, few, explore=False),
            "untrained_random": run_learner(untrained(), world, few, explore=True),
        }
    out["same_weights_target_met"] = all(out[pf]["mac"]["success"] >= TARGET for pf in PLATFORMS)
    return out


def part_worlds(args: argparse.Namespace) -> dict[str, Any]:
    from hybrid_nav.sim.sampling import sample_scenario, to_scenario, world_seed

    last = args.world_seed + args.worlds - 1
    out: dict[str, Any] = {
        "worlds": args.worlds,
        "sampler_seeds": [args.world_seed, last],
        "episodes_per_world": args.world_episodes,
    }
    for pf in PLATFORMS:
        ok, steps = [], []
        for i in range(args.worlds):
            data = sample_scenario(world_seed(args.world_seed, i))
            data["world"].setdefault("robot", {})["camera"] = {"kind": "pan_tilt", "platform": pf}
            world = to_scenario(data).world
            r = eval_checkpoint(
                str(args.checkpoint), world, args.seed + 1000 * i, args.world_episodes
            )
            ok.append(r["success"])
            steps.append(r["mean_steps"])
        out[pf] = {
            "success": round(float(np.mean(ok)), 4),
            "mean_steps": round(float(np.mean(steps)), 1),
            "per_world": ok,
        }
    return out


def part_cross(args: argparse.Namespace, out_dir: Path) -> dict[str, Any]:
    world = load_scenario(ROOT / "scenarios" / "lecture.yaml", controllers=False).world
    world.robot.base = "planar"
    world.robot.camera = CameraSpec(kind="pan_tilt", platform="aibo")
    t0, c0 = time.perf_counter(), cpu_s()
    run = out_dir / "train_aibo"
    train(
        TrainOptions(
            "mac",
            "approach",
            run,
            seed=args.train_seed,
            worlds=[world],
            progress=False,
            overwrite=True,
        )
    )  # a rerun replaces the last one
    res: dict[str, Any] = {
        "trained_on": "aibo",
        "train_wall_s": round(time.perf_counter() - t0, 1),
        "train_cpu_s": round(cpu_s() - c0, 1),
    }
    for pf in PLATFORMS:
        res[pf] = eval_checkpoint(
            str(run / "checkpoint.npz"), scenario_world(pf), args.seed, args.episodes
        )
    return res


def part_ppo(args: argparse.Namespace) -> dict[str, Any]:
    budget = int(args.ppo_steps or load_checkpoint(args.checkpoint).metrics["steps"])
    env = make_env("approach", env_id=ENV_ID)  # the training world: lecture, planar, peoplebot
    peer = train_peer("PPO", env, budget, args.train_seed)
    res: dict[str, Any] = {
        "env_steps": budget,
        "train_wall_s": round(peer.wall_s, 1),
        "train_cpu_s": round(peer.cpu_s, 1),
        "config": "SB3 PPO defaults, MlpPolicy, ApproachPanTilt-v0 (shaped "
        "task reward), trained on the tall robot",
    }
    env.close()
    seeds = list(range(args.seed, args.seed + args.ppo_episodes))
    for pf in PLATFORMS:
        e = make_env("approach", scenario_world(pf), env_id=ENV_ID)
        eps = rollout(peer.policy(), e, seeds)
        e.close()
        res[pf] = {
            "episodes": len(seeds),
            "success": round(float(np.mean([ep.success for ep in eps])), 4),
            "mean_steps": round(float(np.mean([ep.steps for ep in eps])), 1),
        }
    return res


def part_curve(args: argparse.Namespace, out_dir: Path) -> dict[str, Any]:
    cfg = MacConfig()
    env = make_env("approach", env_id=ENV_ID)
    rng = np.random.default_rng(np.random.SeedSequence([args.train_seed, 7]))
    learner = ModularActorCritic(cfg, list(env.obs_layout), rng)
    worlds = {pf: scenario_world(pf) for pf in PLATFORMS}
    seeds = [episode_seed(args.train_seed + 1, 10**6 + i) for i in range(args.curve_eval)]
    rows, evals = [], []
    t0, c0 = time.perf_counter(), cpu_s()
    for ep in range(cfg.episodes + 1):
        if ep % args.curve_every == 0 or ep == cfg.episodes:
            res = {pf: run_learner(learner, worlds[pf], seeds, False) for pf in PLATFORMS}
            evals.append(
                {
                    "episode": ep,
                    **{pf: r["success"] for pf, r in res.items()},
                    **{f"{pf}_steps": r["mean_steps"] for pf, r in res.items()},
                }
            )
        if ep == cfg.episodes:
            break
        st = learner.run_episode(env, episode_seed(args.train_seed, ep))
        rows.append({"episode": ep, "steps": st.steps, "success": st.success})
    env.close()
    plot_curve(rows, evals, out_dir / "learning_curve.png")
    return {
        "train_seed": args.train_seed,
        "episodes": cfg.episodes,
        "env_steps": sum(r["steps"] for r in rows),
        "wall_s": round(time.perf_counter() - t0, 1),
        "cpu_s": round(cpu_s() - c0, 1),
        "evals": evals,
        "png": str(out_dir / "learning_curve.png"),
    }


def plot_curve(rows: list[dict[str, Any]], evals: list[dict[str, Any]], path: Path) -> None:
    eps = [r["episode"] + 1 for r in rows]
    at = [e["episode"] for e in evals]
    colours = dict(zip(PLATFORMS, ("C0", "C3"), strict=True))
    train_label = "training, peoplebot"
    write_curves(
        path,
        [
            Panel(
                "steps per episode",
                [Series(train_label, eps, [float(r["steps"]) for r in rows], 10, colour="0.6")]
                + [
                    Series(
                        f"held-out greedy, {pf}",
                        at,
                        [e[f"{pf}_steps"] for e in evals],
                        style="o-",
                        colour=colours[pf],
                    )
                    for pf in PLATFORMS
                ],
                legend="upper right",
            ),
            Panel(
                "success rate",
                [Series(train_label, eps, [float(r["success"]) for r in rows], 10, colour="0.6")]
                + [
                    Series(
                        f"held-out greedy, {pf}",
                        at,
                        [e[pf] for e in evals],
                        style="o-",
                        colour=colours[pf],
                    )
                    for pf in PLATFORMS
                ],
                ylim=(-0.05, 1.05),
                legend="lower right",
            ),
        ],
        "mac: trained on the tall robot (peoplebot), same weights on both",
    )


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="bench_out/mac")
    ap.add_argument("--parts", default="eval,worlds,cross,ppo,curve")
    ap.add_argument("--checkpoint", default=str(SHIPPED))
    ap.add_argument("--seed", type=int, default=30000, help="first held-out eval seed")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument(
        "--untrained-episodes",
        type=int,
        default=30,
        help="the untrained baselines run on the first N eval seeds",
    )
    ap.add_argument("--worlds", type=int, default=20)
    ap.add_argument("--world-seed", type=int, default=3000)
    ap.add_argument("--world-episodes", type=int, default=3)
    ap.add_argument("--train-seed", type=int, default=1)
    ap.add_argument("--ppo-steps", type=int, default=0, help="default: the checkpoint's steps")
    ap.add_argument("--ppo-episodes", type=int, default=50)
    ap.add_argument("--curve-every", type=int, default=20)
    ap.add_argument("--curve-eval", type=int, default=20)
    args = ap.parse_args(argv)
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    result: dict[str, Any] = {}
    for part in [p.strip() for p in args.parts.split(",") if p.strip()]:
        fn = {
            "eval": lambda: part_eval(args),
            "worlds": lambda: part_worlds(args),
            "cross": lambda: part_cross(args, out_dir),
            "ppo": lambda: part_ppo(args),
            "curve": lambda: part_curve(args, out_dir),
        }[part]
        t0 = time.perf_counter()
        res = fn()
        res["part_wall_s"] = round(time.perf_counter() - t0, 1)
        atomic_write_text(out_dir / f"{part}.json", json.dumps(res, indent=1))
        result[part] = res
    emit(
        result,
        list(range(args.seed, args.seed + args.episodes)),
        clock,
        argv=script_argv(__file__, argv),
        indent=None,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
