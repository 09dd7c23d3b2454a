"""The lecture tree on freshly sampled worlds (issue 7): does it work where it was not tuned?

Samples ``--worlds`` scenarios with :mod:`hybrid_nav.sim.sampling` (world ``i`` from sampler
seed ``--seed + i``), runs ``--episodes`` episodes in each (random robot starts from the
world's own seeds) with the given controllers, and prints one JSON document: success rate,
episodes, a count per failure code and per failure reason (``failure_detail``, numbers
replaced by ``#``), median real-time factor (simulated over wall seconds) and, since a shared
machine's load changes wall time, the median simulated seconds per CPU second of the episode's
process, the 1-minute load average, and the per-world results. ``--jobs 2`` runs worlds
in two processes (wall time only; every figure is the same).

Tuned on sampler seeds 0-199; report on held-out seeds from 1000:

    python bench/bench_generalise.py --worlds 50 --episodes 2 --seed 1000 --jobs 2

``--merge A.json B.json`` pools runs over disjoint seed ranges into one document.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import re
import statistics
import sys
import time
from multiprocessing import get_context
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hybrid_nav.sim.sampling import sample_scenario, to_scenario, world_seed  # noqa: E402


def reason_class(detail: str | None) -> str | None:
    """A failure reason with its numbers replaced by ``#``, for counting."""
    if detail is None:
        return None
    return re.sub(r"-?\d+(\.\d+)?", "#", detail)


def run_world(job: tuple[int, int, dict[str, str]]) -> dict[str, Any]:
    """All episodes of one sampled world (a worker process's unit of work)."""
    from hybrid_nav.runner.episode import episode_seeds, run_episode

    seed, episodes, controllers = job
    data = sample_scenario(seed, controllers=controllers, episodes=episodes)
    scenario = to_scenario(data)
    eps = []
    for i, s in enumerate(episode_seeds(seed, episodes)):
        cpu0 = time.process_time()
        res = run_episode(scenario, s, index=i, record_ticks=False)
        cpu = time.process_time() - cpu0
        eps.append({"seed": s, "success": res.success, "failure": res.failure,
                    "failure_detail": res.failure_detail,
                    "sim_seconds": round(res.sim_seconds, 2),
                    "real_time_factor": round(res.real_time_factor, 2),
                    "cpu_real_time_factor": round(res.sim_seconds / max(cpu, 1e-9), 2),
                    "relocalised": int(res.counters.get("relocalise", 0)),
                    "scan_jumps": int(res.counters.get("scan_jump", 0))})
    w = data["world"]
    return {"world_seed": seed, "arena": w["arena"]["size"], "table": w["table"],
            "landmark": w["landmark"]["colour"],
            "counts": {k: len(w.get(k, [])) for k in ("obstacles", "distractors", "decoys")},
            "successes": sum(e["success"] for e in eps), "episodes": eps}


def summarise(worlds: list[dict[str, Any]], controllers: dict[str, str],
              wall_seconds: float) -> dict[str, Any]:
    """The figures over all episodes of ``worlds`` (per-world results from :func:`run_world`)."""
    eps = [e for w in worlds for e in w["episodes"]]
    ok = sum(e["success"] for e in eps)
    rtf = [e["real_time_factor"] for e in eps]
    cpu = [e["cpu_real_time_factor"] for e in eps if "cpu_real_time_factor" in e]
    fails = [e for e in eps if not e["success"]]
    seeds = sorted(w["world_seed"] for w in worlds)
    return {
        "bench": "generalise", "sampler_seeds": [seeds[0], seeds[-1]] if seeds else [],
        "worlds": len(worlds), "episodes": len(eps), "controllers": controllers,
        "success_rate": round(ok / len(eps), 4) if eps else 0.0,
        "failures": dict(collections.Counter(e["failure"] for e in fails)),
        "failure_reasons": dict(collections.Counter(
            f"{e['failure']}: {reason_class(e['failure_detail'])}" for e in fails)),
        "relocalisations": sum(e.get("relocalised", 0) for e in eps),
        "episodes_relocalised": sum(e.get("relocalised", 0) > 0 for e in eps),
        "scan_jumps": sum(e.get("scan_jumps", 0) for e in eps),
        "median_real_time_factor": round(statistics.median(rtf), 2) if rtf else None,
        "median_cpu_real_time_factor": round(statistics.median(cpu), 2) if cpu else None,
        "load_average_1min": round(os.getloadavg()[0], 1),
        "wall_seconds": round(wall_seconds, 1),
        "targets": {"success_rate": 0.95, "median_real_time_factor": 10.0},
        "per_world": worlds,
    }


def parse_controllers(text: str) -> dict[str, str]:
    out = {"approach": "scripted", "dock": "scripted", "grasp": "ik"}
    for part in filter(None, text.split(",")):
        phase, _, name = part.partition("=")
        if phase not in out or not name:
            raise SystemExit(f"--controllers: expected phase=name pairs for approach, dock, "
                             f"grasp; got {part!r}")
        out[phase] = name
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worlds", type=int, default=50)
    ap.add_argument("--episodes", type=int, default=2, help="episodes per world")
    ap.add_argument("--seed", type=int, default=1000, help="first sampler seed")
    ap.add_argument("--controllers", default="approach=scripted,dock=scripted,grasp=ik")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes")
    ap.add_argument("--merge", nargs="+", metavar="JSON", default=None,
                    help="instead of running: pool the per-world results of earlier runs "
                    "(their JSON documents or --partial files)")
    ap.add_argument("--partial", default=None, metavar="JSONL",
                    help="also append each world's results to this file as it finishes")
    args = ap.parse_args(argv)
    controllers = parse_controllers(args.controllers)
    if args.merge:
        worlds, wall = [], 0.0
        for f in args.merge:
            text = Path(f).read_text()
            if f.endswith(".jsonl"):
                worlds += [json.loads(line) for line in text.splitlines() if line.strip()]
            else:
                doc = json.loads(text)
                worlds += doc["per_world"]
                wall += doc["wall_seconds"]
        worlds.sort(key=lambda w: w["world_seed"])
        out = summarise(worlds, controllers, wall)
        out["merged_from"] = list(args.merge)
        print(json.dumps(out, indent=1))
        return 0
    jobs = [(world_seed(args.seed, i), args.episodes, controllers) for i in range(args.worlds)]
    t0 = time.perf_counter()
    worlds = []

    def progress(w: dict[str, Any]) -> None:
        worlds.append(w)
        if args.partial:
            with open(args.partial, "a", encoding="utf-8") as fh:
                fh.write(json.dumps(w) + "\n")
        bad = [f"{e['failure']}: {e['failure_detail']}" for e in w["episodes"] if not e["success"]]
        print(f"[{len(worlds)}/{len(jobs)}] world {w['world_seed']}: {w['successes']}/"
              f"{len(w['episodes'])} {'; '.join(bad)}", file=sys.stderr, flush=True)

    if args.jobs > 1:
        with get_context("spawn").Pool(args.jobs) as pool:
            for w in pool.imap_unordered(run_world, jobs, chunksize=1):
                progress(w)
    else:
        for j in jobs:
            progress(run_world(j))
    worlds.sort(key=lambda w: w["world_seed"])
    print(json.dumps(summarise(worlds, controllers, time.perf_counter() - t0), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
