"""What the run's recordings cost: report.html's share of a run's time, and the output sizes.

For each of ``--episodes`` lecture episodes (``scenarios/lecture.yaml``, random starts from
``--seed``) the same episode is run twice through ``run_scenario`` with an output folder: once
as ``run`` does by default (ticks.jsonl with the node-status trace, plots, report_I.html) and
once with ``--no-report``; the order alternates between episodes so that a change of the
machine's load falls on both. The real-time factor of a run is its simulated seconds over the
whole call's wall seconds (the episode, the figures and the files written); ``cpu_*`` uses the
process's CPU seconds instead (less sensitive to other processes on a shared machine).

Sizes: ``ticks.jsonl`` bytes per simulated minute (all fields, and the trace's own ``nodes`` and
``bb`` fields), and ``report_I.html`` bytes per simulated minute. ``--long`` adds one 3-minute
episode (the landmark forced out of sight with ``substitutions:``, so the robot wanders until
the 180 s limit): its report's size against the 10 MB target.

    python bench/bench_report.py --episodes 6 --seed 0 [--long]

Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hybrid_nav.runner import run_scenario  # noqa: E402
from hybrid_nav.runner.episode import episode_seeds  # noqa: E402
from hybrid_nav.scenario import load_scenario, parse_scenario  # noqa: E402

LONG_RULES = [{"node": "landmark in sight?", "status": "FAILURE"}]


def _timed(scenario, seed: int, out: Path, report: bool) -> tuple[float, float, float]:
    """(sim seconds, wall seconds, CPU seconds) of one episode run into ``out``."""
    t0, c0 = time.perf_counter(), time.process_time()
    doc = run_scenario(scenario, episodes=1, seed=seed, out=out, progress=False, report=report)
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
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "lecture.yaml"))
    ap.add_argument("--episodes", type=int, default=6)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--long", action="store_true", help="also a 3-minute episode's report size")
    args = ap.parse_args(argv)
    scenario = load_scenario(args.scenario)
    seeds = episode_seeds(args.seed, args.episodes)
    rtf = {True: [], False: []}
    cpu = {True: [], False: []}
    sim_total = ticks_total = trace_total = report_total = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        _timed(scenario, seeds[0], Path(tmp) / "warm-up", True)  # imports, caches: not scored
        for i, seed in enumerate(seeds):
            for report in ((True, False) if i % 2 == 0 else (False, True)):
                out = Path(tmp) / f"{i}_{int(report)}"
                sim, wall, cpu_s = _timed(scenario, seed, out, report)
                rtf[report].append(sim / wall)
                cpu[report].append(sim / cpu_s)
                if report:
                    total, trace = _ticks_sizes(out / "ticks.jsonl")
                    sim_total += sim
                    ticks_total += total
                    trace_total += trace
                    report_total += (out / "report_0.html").stat().st_size
        long = None
        if args.long:
            data = {**scenario.raw, "substitutions": LONG_RULES,
                    "tree": {"lecture": {"approach_timeout_s": 1000,
                                             "wander": {"max_seconds": None}}},
                    "limits": {"max_sim_seconds": 180}}
            sc = parse_scenario(data, scenario.source)
            out = Path(tmp) / "long"
            sim, wall, _ = _timed(sc, seeds[0], out, True)
            size = (out / "report_0.html").stat().st_size
            long = {"sim_seconds": sim, "report_bytes": size, "report_mb": round(size / 1e6, 2),
                    "ticks_bytes": (out / "ticks.jsonl").stat().st_size,
                    "target_mb": 10.0, "ok": size < 10e6}
    med = {k: statistics.median(v) for k, v in rtf.items()}
    med_cpu = {k: statistics.median(v) for k, v in cpu.items()}
    overhead = 1.0 - med[True] / med[False]
    overhead_cpu = 1.0 - med_cpu[True] / med_cpu[False]
    minutes = sim_total / 60.0
    print(json.dumps({
        "bench": "report_overhead", "scenario": scenario.name, "episodes": len(seeds),
        "seed": args.seed,
        "median_real_time_factor": {"report": round(med[True], 2),
                                    "no_report": round(med[False], 2)},
        "report_overhead": round(overhead, 4),
        "median_cpu_real_time_factor": {"report": round(med_cpu[True], 2),
                                        "no_report": round(med_cpu[False], 2)},
        "report_overhead_cpu": round(overhead_cpu, 4),
        "sim_seconds": round(sim_total, 1),
        "ticks_jsonl_bytes_per_sim_minute": round(ticks_total / minutes),
        "trace_bytes_per_sim_minute": round(trace_total / minutes),
        "report_bytes_per_sim_minute": round(report_total / minutes),
        "long_episode": long,
        "target_overhead": 0.10, "ok": overhead < 0.10 and (long is None or long["ok"]),
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
