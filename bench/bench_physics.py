"""Physics benchmark: the robot driving around the lecture scene with the cameras off.

The base follows a seeded sequence of velocity commands (new command every second, re-sent every
physics step as a controller would), bumping into whatever is in the way; the arm holds its
stowed pose under position control. Reports simulated seconds per wall-clock second
(target: at least 20x real time).

Prints only a JSON line on stdout.

    python bench/bench_physics.py --seconds 120 [--base diff_drive]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.scenario import load_scenario
from hybrid_nav.sim.world import World

ROOT = Path(__file__).resolve().parents[1]

TARGET_RTF = 20.0


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "lecture.yaml"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seconds", type=float, default=120.0, help="simulated seconds")
    ap.add_argument(
        "--base", choices=["diff_drive", "planar"], default=None, help="override world.robot.base"
    )
    args = ap.parse_args(argv)

    scenario = load_scenario(args.scenario)
    if args.base is not None:
        scenario.world.robot.base = args.base
    rng = np.random.default_rng(args.seed)
    with World(scenario.world) as world:
        robot = world.robot
        world.reset_robot(rng)
        steps = int(round(args.seconds / world.dt))
        per_command = int(round(1.0 / world.dt))
        bumps = 0
        v = omega = 0.0
        t0, c0 = time.perf_counter(), time.process_time()
        for i in range(steps):
            if i % per_command == 0:
                v, omega = float(rng.uniform(-0.3, 0.8)), float(rng.uniform(-1.0, 1.0))
                bumps += bool(robot.bumper())
            robot.drive(v, omega)
            world.step()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        x, y, _ = robot.pose()
    out = {
        "bench": "physics",
        "scenario": os.path.relpath(args.scenario, ROOT),
        "seed": args.seed,
        "base": scenario.world.robot.base,
        "cpu_seconds": round(cpu, 3),
        "cpu_real_time_factor": round(steps * world.dt / cpu, 2),
        "physics_hz": round(1.0 / world.dt, 3),
        "sim_seconds": round(steps * world.dt, 3),
        "wall_seconds": round(wall, 3),
        "steps_per_second": round(steps / wall, 1),
        "real_time_factor": round(steps * world.dt / wall, 2),
        "seconds_in_contact_sampled": bumps,
        "final_xy": [round(x, 3), round(y, 3)],
        "target_real_time_factor": TARGET_RTF,
        "met": steps * world.dt / wall >= TARGET_RTF,
    }
    emit(out, [args.seed], clock, argv=script_argv(__file__, argv), indent=None)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
