"""The lecture scenario end to end: success rate and real-time factor over seeded episodes.

Runs ``scenarios/lecture.yaml`` (scripted approach and dock, ``ik`` grasp, omnidirectional
camera every 10 Hz tick) for ``--episodes`` random starts derived from ``--seed``. Prints one
JSON line on stdout (the progress bar goes to stderr). Targets: success >= 0.95, median
real-time factor >= 10. ``cpu_real_time_factor`` (all sim seconds over the process's CPU
seconds) is what the real-time factor would be on an idle core: wall-clock figures on a
shared, loaded machine say more about the load than the code.

    python bench/bench_lecture.py --episodes 50 --seed 0 [--base diff_drive] [--no-noise]
"""

from __future__ import annotations

import argparse
import collections
import statistics
import time
from pathlib import Path

from hybrid_nav.runner import run_scenario
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "lecture.yaml"))
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="also write the run outputs here")
    ap.add_argument(
        "--base", choices=["diff_drive", "planar"], default=None, help="override world.robot.base"
    )
    ap.add_argument("--no-noise", action="store_true", help="switch the sensor noise off")
    args = ap.parse_args(argv)
    scenario = load_scenario(args.scenario)
    robot = scenario.world.robot
    if args.base is not None:
        robot.base = args.base
    if args.no_noise:
        robot.noise.rays_m = robot.noise.image = robot.noise.odometry = 0.0
    t0, c0 = time.perf_counter(), time.process_time()
    doc = run_scenario(
        scenario,
        episodes=args.episodes,
        seed=args.seed,
        out=args.out,
        record_ticks=args.out is not None,
        plots=args.out is not None,
    )
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    eps = doc["episodes"]
    rtf = [e["real_time_factor"] for e in eps]
    sim = [e["sim_seconds"] for e in eps if e["success"]]
    failures = collections.Counter(e["failure"] for e in eps if not e["success"])
    emit(
        {
            "bench": "lecture_end_to_end",
            "scenario": scenario.name,
            "episodes": len(eps),
            "seed": args.seed,
            "base": robot.base,
            "noise": robot.noise.model_dump(),
            "success_rate": doc["success_rate"],
            "median_real_time_factor": round(statistics.median(rtf), 2),
            "min_real_time_factor": round(min(rtf), 2),
            "cpu_real_time_factor": round(sum(e["sim_seconds"] for e in eps) / cpu, 2),
            "median_sim_seconds_success": round(statistics.median(sim), 2) if sim else None,
            "failures": dict(failures),
            "wall_seconds": round(wall, 1),
            "targets": {"success_rate": 0.95, "median_real_time_factor": 10.0},
            "ok": doc["success_rate"] >= 0.95 and statistics.median(rtf) >= 10.0,
        },
        [e["seed"] for e in eps],
        clock,
        argv=script_argv(__file__, argv),
        indent=None,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
