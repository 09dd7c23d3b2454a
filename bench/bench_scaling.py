"""Scaling of the executor: episodes per hour of one sweep with ``--workers 1`` and ``--workers 2``.

Runs the same sweep (``--episodes`` episodes of ``--scenario``, one cell, run seed
``--seed``) once per ``--workers`` value through :func:`hybrid_nav.runner.sweep.run_sweep`,
each into a fresh folder, and prints one JSON document: per worker count the wall seconds
(end to end, Ray's start included), episodes per hour (end to end, and after the executor has
started: ``executor_start_s`` is Ray's start), the backend, the 1-minute load average
before and after; the speed-up of each over the first; and whether the per-episode results
(seed, success, failure code and reason, simulated seconds) are identical across worker
counts. A shared machine's load depresses the speed-up: read the load averages beside it.

The figure (40 lecture episodes, its default 180 s limit), on a quiet 2-core machine:

    python bench/bench_scaling.py --episodes 40 --workers 1 2 --out results/scaling.json

A quick check that it works: ``--episodes 6 --max-sim-seconds 20``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path
from typing import Any

from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.runner.sweep import run_sweep

ROOT = Path(__file__).resolve().parents[1]

SAME = ("seed", "index", "episode_seed", "success", "failure", "failure_detail", "sim_seconds")


def spec_text(scenario: str, episodes: int, seed: int, max_sim_s: float | None) -> str:
    """The sweep: one cell (the scenario, or its limit changed), ``episodes`` episodes."""
    grid = f"grid:\n  limits.max_sim_seconds: [{max_sim_s}]\n" if max_sim_s is not None else ""
    return f"name: scaling\nscenario: {scenario}\n{grid}seeds: [{seed}]\nepisodes: {episodes}\n"


def run_once(spec: Path, workers: int, out: Path) -> dict[str, Any]:
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    doc = run_sweep(spec, out, workers=workers, progress=False)
    wall = time.perf_counter() - t0
    eps = [e for c in doc["cells"] for e in c["episodes"]]
    return {
        "workers": workers,
        "backend": doc["backend"],
        "episodes": len(eps),
        "wall_s": round(wall, 2),
        "episodes_per_hour": round(len(eps) * 3600 / wall, 1),
        "executor_start_s": doc.get("executor_start_s", 0.0),
        "episodes_per_hour_after_start": round(
            len(eps) * 3600 / max(wall - doc.get("executor_start_s", 0.0), 1e-9), 1
        ),
        "successes": sum(e["success"] for e in eps),
        "load1_before": round(load0, 2),
        "load1_after": round(os.getloadavg()[0], 2),
        "nodes": doc["nodes"],
        "_episodes": [{k: e[k] for k in SAME} for e in eps],
    }


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="lecture", help="a packaged name or a path")
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0, help="the run seed")
    ap.add_argument(
        "--max-sim-seconds",
        type=float,
        default=None,
        help="override the scenario's limit (default: the scenario's)",
    )
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--out", default=None, help="also write the JSON here (results/...)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="scaling") as tmp:
        spec = Path(tmp) / "spec.yaml"
        spec.write_text(spec_text(args.scenario, args.episodes, args.seed, args.max_sim_seconds))
        runs = [run_once(spec, w, Path(tmp) / f"w{w}") for w in args.workers]
    first = runs[0]
    identical = all(r["_episodes"] == first["_episodes"] for r in runs)
    doc = {
        "scenario": args.scenario,
        "episodes": args.episodes,
        "seed": args.seed,
        "max_sim_seconds": args.max_sim_seconds,
        "cpus": os.cpu_count(),
        "runs": [{k: v for k, v in r.items() if not k.startswith("_")} for r in runs],
        "speedup": {
            str(r["workers"]): round(r["episodes_per_hour"] / first["episodes_per_hour"], 3)
            for r in runs
        },
        "speedup_after_start": {
            str(r["workers"]): round(
                r["episodes_per_hour_after_start"] / first["episodes_per_hour_after_start"], 3
            )
            for r in runs
        },
        "identical_episodes": identical,
        "sim_seconds": [e["sim_seconds"] for e in first["_episodes"]],
    }
    emit(doc, [args.seed], clock, args.out, argv=script_argv(__file__, argv))  # the run seed
    return 0 if identical else 1


if __name__ == "__main__":
    raise SystemExit(main())
