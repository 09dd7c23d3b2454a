"""Scripted approach and dock over seeded episodes (issue 3's figures; issue 7: sampled worlds).
Prints JSON.

    python bench/bench_nav.py --episodes 100 --seed 1000 [--base diff_drive] [--no-noise]
    python bench/bench_nav.py --worlds 50 --episodes 2 --seed 1000   # held-out sampled worlds

``--base`` / ``--no-noise`` override the world's ``world.robot.base`` and ``world.robot.noise``
(default: as the scenario or the sampler says). With ``--worlds N`` each task runs
``--episodes`` episodes in each of N worlds sampled by :mod:`hybrid_nav.sim.sampling` (world
``i`` from sampler seed ``--seed + i``; the scripted controllers were tuned on sampler seeds
0-199), and reports the pooled success rate, the worlds where something failed, and per-world
results.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hybrid_nav.runner.evaluate import evaluate
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def _override(world, base: str | None, no_noise: bool):
    if base is not None:
        world.robot.base = base
    if no_noise:
        n = world.robot.noise
        n.rays_m = n.image = n.odometry = 0.0
    return world


def on_sampled_worlds(
    task: str, worlds: int, episodes: int, seed: int, base: str | None, no_noise: bool
) -> dict:
    from hybrid_nav.sim.sampling import sample_scenario, to_scenario, world_seed

    per_world = []
    for i in range(worlds):
        ws = world_seed(seed, i)
        spec = _override(to_scenario(sample_scenario(ws)).world, base, no_noise)
        r = evaluate(task, "scripted", episodes, ws, progress=False, world=spec)
        per_world.append(
            {"world_seed": ws, "success_rate": r["success_rate"], "mean_steps": r["mean_steps"]}
        )
    n = worlds * episodes
    ok = sum(round(w["success_rate"] * episodes) for w in per_world)
    return {
        "task": task,
        "controller": "scripted",
        "sampler_seeds": [seed, seed + worlds - 1],
        "worlds": worlds,
        "episodes": n,
        "success_rate": round(ok / n, 4) if n else 0.0,
        "failed_worlds": [w["world_seed"] for w in per_world if w["success_rate"] < 1.0],
        "per_world": per_world,
    }


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--episodes", type=int, default=100, help="episodes (per world)")
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument(
        "--worlds", type=int, default=None, help="sampled worlds (default: the scenario's world)"
    )
    ap.add_argument("--tasks", nargs="+", default=["approach", "dock"])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "lecture.yaml"))
    ap.add_argument("--base", choices=["diff_drive", "planar"], default=None)
    ap.add_argument("--no-noise", action="store_true", help="switch the sensor noise off")
    args = ap.parse_args(argv)
    if args.worlds:
        out = {
            t: on_sampled_worlds(t, args.worlds, args.episodes, args.seed, args.base, args.no_noise)
            for t in args.tasks
        }
        out["config"] = {
            "seed": args.seed,
            "worlds": args.worlds,
            "episodes": args.episodes,
            "base": args.base or "sampler default",
            "no_noise": args.no_noise,
        }
    else:
        scenario = load_scenario(args.scenario)
        world = _override(scenario.world, args.base, args.no_noise)
        out = {
            task: evaluate(
                task, "scripted", args.episodes, args.seed, scenario=scenario, progress=False
            )
            for task in args.tasks
        }
        out["config"] = {
            "seed": args.seed,
            "episodes": args.episodes,
            "base": world.robot.base,
            "noise": world.robot.noise.model_dump(),
        }
    emit(
        out,
        list(range(args.seed, args.seed + args.episodes)),
        clock,
        argv=script_argv(__file__, argv),
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
