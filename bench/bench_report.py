"""What the run's recordings cost: the HTML report's and Rerun's share of a run's time, sizes.

For each of ``--episodes`` lecture episodes (``scenarios/lecture.yaml``, random starts from
``--seed``) the same episode is run three times through ``run_scenario`` with an output folder
(ticks.jsonl with the node-status trace and the plots each time): ``report`` as ``run`` does by
default (report_I.html), ``none`` as ``run --no-report``, and ``rerun`` as ``run --no-report
--record rerun`` (episode_I.rrd); the order rotates between episodes so that a change of the
machine's load falls on all three. The real-time factor of a run is its simulated seconds over the
whole call's wall seconds (the episode, the figures and the files written); ``cpu_*`` uses the
process's CPU seconds instead (less sensitive to other processes on a shared machine).

Sizes: ``ticks.jsonl`` bytes per simulated minute (all fields, and the trace's own ``nodes`` and
``bb`` fields), ``report_I.html`` and ``episode_I.rrd`` bytes per simulated minute. ``--long``
adds one 3-minute episode (the landmark forced out of sight with ``substitutions:``, so the
robot wanders until the 180 s limit): its report's size against the 10 MB target.

    python bench/bench_report.py --episodes 9 --seed 0 [--long]

``--worlds N --world-seed S`` runs episode ``i`` in the sampled world ``S + i``
(``hybrid_nav/sim/sampling.py``, the lecture tree and controllers) instead of the lecture world:

    python bench/bench_report.py --worlds 20 --world-seed 7000 --seed 0 --long

Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from hybrid_nav.runner import run_scenario
from hybrid_nav.runner.episode import episode_seeds
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.scenario import load_scenario, parse_scenario
from hybrid_nav.sim.sampling import sample_scenario, to_scenario, world_seed

ROOT = Path(__file__).resolve().parents[1]

LONG_RULES = [{"node": "landmark in sight?", "status": "FAILURE"}]


VARIANTS = {
    "report": {"report": True},
    "none": {"report": False},
    "rerun": {"report": False, "record": ("rerun",)},
}


def _timed(scenario, seed: int, out: Path, variant: str) -> tuple[float, float, float]:
    """(sim seconds, wall seconds, CPU seconds) of one episode run into ``out``."""
    t0, c0 = time.perf_counter(), time.process_time()
    doc = run_scenario(
        scenario, episodes=1, seed=seed, out=out, progress=False, **VARIANTS[variant]
    )
    return doc["episodes"][0]["sim_seconds"], time.perf_counter() - t0, time.process_time() - c0


def _ticks_sizes(path: Path) -> tuple[int, int]:
    """(all bytes, bytes of the trace's nodes/bb fields) of the tick records."""
    total = trace = 0
    for line in path.read_text().splitlines():
        rec = json.loads(line)
        total += len(line) + 1
        for key in ("nodes", "bb"):
            if key in rec:
                trace += len(json.dumps(rec[key], separators=(",", ":"))) + len(key) + 4
    return total, trace


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "lecture.yaml"))
    ap.add_argument("--episodes", type=int, default=9)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--long", action="store_true", help="also a 3-minute episode's report size")
    ap.add_argument(
        "--worlds",
        type=int,
        default=None,
        help="run episode i in sampled world --world-seed + i (N episodes)",
    )
    ap.add_argument("--world-seed", type=int, default=7000)
    args = ap.parse_args(argv)
    scenario = load_scenario(args.scenario)
    n = args.worlds if args.worlds is not None else args.episodes
    seeds = episode_seeds(args.seed, n)
    worlds = (
        [to_scenario(sample_scenario(world_seed(args.world_seed, i))) for i in range(n)]
        if args.worlds is not None
        else [scenario] * n
    )
    names = list(VARIANTS)
    rtf: dict[str, list[float]] = {k: [] for k in names}
    cpu: dict[str, list[float]] = {k: [] for k in names}
    sim_total = ticks_total = trace_total = report_total = rrd_total = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for variant in names:  # imports, caches: not scored
            _timed(worlds[0], seeds[0], Path(tmp) / f"warm-up-{variant}", variant)
        for i, seed in enumerate(seeds):
            for variant in names[i % 3 :] + names[: i % 3]:
                out = Path(tmp) / f"{i}_{variant}"
                sim, wall, cpu_s = _timed(worlds[i], seed, out, variant)
                rtf[variant].append(sim / wall)
                cpu[variant].append(sim / cpu_s)
                if variant == "report":
                    total, trace = _ticks_sizes(out / "ticks.jsonl")
                    sim_total += sim
                    ticks_total += total
                    trace_total += trace
                    report_total += (out / "report_0.html").stat().st_size
                elif variant == "rerun":
                    rrd_total += (out / "episode_0.rrd").stat().st_size
        long = None
        if args.long:
            data = {
                **scenario.raw,
                "substitutions": LONG_RULES,
                "tree": {"lecture": {"approach_timeout_s": 1000, "wander": {"max_seconds": None}}},
                "limits": {"max_sim_seconds": 180},
            }
            sc = parse_scenario(data, scenario.source)
            out = Path(tmp) / "long"
            sim, wall, _ = _timed(sc, seeds[0], out, "report")
            size = (out / "report_0.html").stat().st_size
            long = {
                "sim_seconds": sim,
                "report_bytes": size,
                "report_mb": round(size / 1e6, 2),
                "ticks_bytes": (out / "ticks.jsonl").stat().st_size,
                "target_mb": 10.0,
                "ok": size < 10e6,
            }
    med = {k: statistics.median(v) for k, v in rtf.items()}
    med_cpu = {k: statistics.median(v) for k, v in cpu.items()}
    overhead = {k: round(1.0 - med[k] / med["none"], 4) for k in ("report", "rerun")}
    overhead_cpu = {k: round(1.0 - med_cpu[k] / med_cpu["none"], 4) for k in ("report", "rerun")}
    minutes = sim_total / 60.0
    emit(
        {
            "bench": "recording_overhead",
            "scenario": scenario.name if args.worlds is None else "sampled worlds",
            "world_seeds": None
            if args.worlds is None
            else [args.world_seed, args.world_seed + n - 1],
            "episodes": len(seeds),
            "seed": args.seed,
            "median_real_time_factor": {k: round(v, 2) for k, v in med.items()},
            "overhead": overhead,
            "median_cpu_real_time_factor": {k: round(v, 2) for k, v in med_cpu.items()},
            "overhead_cpu": overhead_cpu,
            "sim_seconds": round(sim_total, 1),
            "ticks_jsonl_bytes_per_sim_minute": round(ticks_total / minutes),
            "trace_bytes_per_sim_minute": round(trace_total / minutes),
            "report_bytes_per_sim_minute": round(report_total / minutes),
            "rrd_bytes_per_sim_minute": round(rrd_total / minutes),
            "long_episode": long,
            "targets": {"report": 0.10, "rerun": 0.25},
            "ok": overhead["report"] < 0.10
            and overhead["rerun"] < 0.25
            and (long is None or long["ok"]),
        },
        seeds,
        clock,
        argv=script_argv(__file__, argv),
        indent=None,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
