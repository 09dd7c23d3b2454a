"""Scripted approach and dock over seeded episodes (issue 3's figures). Prints JSON.

    python bench/bench_nav.py --episodes 100 --seed 1000 [--base diff_drive] [--no-noise]

``--base`` / ``--no-noise`` override the lecture scenario's ``world.robot.base`` and
``world.robot.noise`` (default: as the scenario says).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hybrid_nav.runner.evaluate import evaluate
from hybrid_nav.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--tasks", nargs="+", default=["approach", "dock"])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "lecture.yaml"))
    ap.add_argument("--base", choices=["diff_drive", "planar"], default=None)
    ap.add_argument("--no-noise", action="store_true", help="switch the sensor noise off")
    args = ap.parse_args()
    scenario = load_scenario(args.scenario)
    robot = scenario.world.robot
    if args.base is not None:
        robot.base = args.base
    if args.no_noise:
        robot.noise.rays_m = robot.noise.image = robot.noise.odometry = 0.0
    out = {task: evaluate(task, "scripted", args.episodes, args.seed, scenario=scenario,
                          progress=False)
           for task in args.tasks}
    out["config"] = {"seed": args.seed, "episodes": args.episodes, "base": robot.base,
                     "noise": robot.noise.model_dump()}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
