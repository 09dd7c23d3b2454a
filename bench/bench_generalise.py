"""The lecture tree on freshly sampled worlds (issue 7): does it work where it was not tuned?

Samples ``--worlds`` scenarios with :mod:`hybrid_nav.sim.sampling` (world ``i`` from sampler
seed ``--seed + i``), runs ``--episodes`` episodes in each (random robot starts from the
world's own seeds) with the given controllers, and prints one JSON document: success rate,
episodes, a count per failure code and per failure reason (``failure_detail``, numbers
replaced by ``#``), median real-time factor (simulated over wall seconds), the 1-minute load
average, and the per-world results. ``--wide`` samples from :meth:`SamplerConfig.wide`
(noisy sensors, big tables, tight docks, narrow passages, long walls, big arenas, clutter).

Every episode is one job of :mod:`hybrid_nav.runner.executor`: ``--workers N`` runs N at once
(Ray; wall time only, every figure is the same for any N). ``--figures DIR`` writes the path
picture of every failed episode there.

Default sampler: tuned on sampler seeds 0-199; report on held-out seeds from 1000:

    python bench/bench_generalise.py --worlds 50 --episodes 2 --seed 1000 --workers 2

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
from pathlib import Path
from typing import Any

from hybrid_nav.sim.sampling import (
    SamplerConfig,
    sample_scenario,
    to_scenario,
    world_seed,
)

ROOT = Path(__file__).resolve().parents[1]


def reason_class(detail: str | None) -> str | None:
    """A failure reason with its numbers replaced by ``#``, for counting."""
    if detail is None:
        return None
    return re.sub(r"-?\d+(\.\d+)?", "#", detail)


def episode_record(res: Any) -> dict[str, Any]:
    """The per-episode figures of one :class:`~hybrid_nav.runner.episode.EpisodeResult`."""
    return {
        "seed": res.seed,
        "success": res.success,
        "failure": res.failure,
        "failure_detail": res.failure_detail,
        "sim_seconds": round(res.sim_seconds, 2),
        "real_time_factor": round(res.real_time_factor, 2),
        "relocalised": int(res.counters.get("relocalise", 0)),
        "scan_jumps": int(res.counters.get("scan_jump", 0)),
        "restrategised": int(res.counters.get("no_progress", 0)),
    }


def world_record(data: dict[str, Any], eps: list[dict[str, Any]]) -> dict[str, Any]:
    """One sampled world (its scenario ``data``) and its episodes' records."""
    w = data["world"]
    rec = {
        "world_seed": data["seed"],
        "arena": w["arena"]["size"],
        "table": w["table"],
        "landmark": w["landmark"]["colour"],
        "counts": {k: len(w.get(k, [])) for k in ("obstacles", "distractors", "decoys", "clutter")},
        "successes": sum(e["success"] for e in eps),
        "episodes": eps,
    }
    if "noise" in w["robot"]:
        rec["noise"] = w["robot"]["noise"]
    return rec


def run_worlds(
    seeds: list[int],
    episodes: int,
    controllers: dict[str, str],
    cfg: SamplerConfig | None,
    workers: int = 1,
    figures: str | None = None,
    on_world: Any = None,
) -> list[dict[str, Any]]:
    """All episodes of the worlds of sampler ``seeds`` through one executor (``workers`` at
    once); each world's record (:func:`world_record`) is handed to ``on_world`` as soon as its
    last episode is in. The records are in seed order and do not depend on ``workers``."""
    from hybrid_nav.runner.episode import episode_seeds
    from hybrid_nav.runner.executor import EpisodeJob, make_executor

    datas = {s: sample_scenario(s, cfg, controllers=controllers, episodes=episodes) for s in seeds}
    jobs = [
        EpisodeJob(to_scenario(datas[s]), es, i, key=s, top_view=figures is not None)
        for s in seeds
        for i, es in enumerate(episode_seeds(s, episodes))
    ]
    got: dict[int, dict[int, dict[str, Any]]] = {s: {} for s in seeds}
    records: dict[int, dict[str, Any]] = {}
    with make_executor(workers) as ex:
        for out in ex.imap(jobs, ordered=False):
            s, res = out.job.key, out.result
            got[s][out.job.index] = episode_record(res)
            if figures is not None and not res.success and res.path:
                write_failure_figure(Path(figures), datas[s], res)
            if len(got[s]) == episodes:
                records[s] = world_record(datas[s], [got[s][i] for i in range(episodes)])
                if on_world is not None:
                    on_world(records[s])
    return [records[s] for s in seeds]


def write_failure_figure(folder: Path, data: dict[str, Any], res: Any) -> Path:
    """The path picture of a failed episode: ``folder/world_SEED_epI.png``."""
    from hybrid_nav.runner.plots import write_top_path

    ep = {
        "index": res.index,
        "seed": res.seed,
        "success": res.success,
        "failure": res.failure,
        "phases": res.phases,
    }
    return write_top_path(
        folder / f"world_{data['seed']}_ep{res.index}.png",
        ep,
        res.path,
        res.top_view,
        tuple(data["world"]["arena"]["size"]),
        title=f"world {data['seed']} ep {res.index}: {res.failure}: {res.failure_detail}",
    )


def summarise(
    worlds: list[dict[str, Any]], controllers: dict[str, str], wall_seconds: float
) -> dict[str, Any]:
    """The figures over all episodes of ``worlds`` (per-world results from :func:`run_world`)."""
    eps = [e for w in worlds for e in w["episodes"]]
    ok = sum(e["success"] for e in eps)
    rtf = [e["real_time_factor"] for e in eps]
    cpu = [e["cpu_real_time_factor"] for e in eps if "cpu_real_time_factor" in e]
    fails = [e for e in eps if not e["success"]]
    seeds = sorted(w["world_seed"] for w in worlds)
    return {
        "bench": "generalise",
        "sampler_seeds": [seeds[0], seeds[-1]] if seeds else [],
        "worlds": len(worlds),
        "episodes": len(eps),
        "controllers": controllers,
        "success_rate": round(ok / len(eps), 4) if eps else 0.0,
        "failures": dict(collections.Counter(e["failure"] for e in fails)),
        "failure_reasons": dict(
            collections.Counter(
                f"{e['failure']}: {reason_class(e['failure_detail'])}" for e in fails
            )
        ),
        "relocalisations": sum(e.get("relocalised", 0) for e in eps),
        "episodes_relocalised": sum(e.get("relocalised", 0) > 0 for e in eps),
        "scan_jumps": sum(e.get("scan_jumps", 0) for e in eps),
        "median_real_time_factor": round(statistics.median(rtf), 2) if rtf else None,
        "median_cpu_real_time_factor": round(statistics.median(cpu), 2) if cpu else None,
        "load_average_1min": round(os.getloadavg()[0], 1),
        "wall_seconds": round(wall_seconds, 1),
        "targets": {"success_rate": 0.95, "median_real_time_factor": 10.0},
        "restrategised": sum(e.get("restrategised", 0) for e in eps),
        "per_world": worlds,
    }


def parse_controllers(text: str) -> dict[str, str]:
    out = {"approach": "scripted", "dock": "scripted", "grasp": "ik"}
    for part in filter(None, text.split(",")):
        phase, _, name = part.partition("=")
        if phase not in out or not name:
            raise SystemExit(
                f"--controllers: expected phase=name pairs for approach, dock, grasp; got {part!r}"
            )
        out[phase] = name
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--worlds", type=int, default=50)
    ap.add_argument("--episodes", type=int, default=2, help="episodes per world")
    ap.add_argument("--seed", type=int, default=1000, help="first sampler seed")
    ap.add_argument("--controllers", default="approach=scripted,dock=scripted,grasp=ik")
    ap.add_argument(
        "--workers",
        "--jobs",
        dest="workers",
        type=int,
        default=1,
        help="episodes at once (hybrid_nav.runner.executor; figures independent of N)",
    )
    ap.add_argument(
        "--wide",
        action="store_true",
        help="sample from SamplerConfig.wide() (the wider ranges of issue 22)",
    )
    ap.add_argument(
        "--figures",
        default=None,
        metavar="DIR",
        help="write the path picture of every failed episode to DIR",
    )
    ap.add_argument(
        "--merge",
        nargs="+",
        metavar="JSON",
        default=None,
        help="instead of running: pool the per-world results of earlier runs "
        "(their JSON documents or --partial files)",
    )
    ap.add_argument(
        "--partial",
        default=None,
        metavar="JSONL",
        help="also append each world's results to this file as it finishes",
    )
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
        out["sampler"] = "wide" if args.wide else "default"
        print(json.dumps(out, indent=1))
        return 0
    if args.workers < 1:
        raise SystemExit("--workers: expected a positive number of workers")
    cfg = SamplerConfig.wide() if args.wide else None
    seeds = [world_seed(args.seed, i) for i in range(args.worlds)]
    t0 = time.perf_counter()
    done: list[dict[str, Any]] = []

    def progress(w: dict[str, Any]) -> None:
        done.append(w)
        if args.partial:
            with open(args.partial, "a", encoding="utf-8") as fh:
                fh.write(json.dumps(w) + "\n")
        bad = [f"{e['failure']}: {e['failure_detail']}" for e in w["episodes"] if not e["success"]]
        print(
            f"[{len(done)}/{len(seeds)}] world {w['world_seed']}: {w['successes']}/"
            f"{len(w['episodes'])} {'; '.join(bad)}",
            file=sys.stderr,
            flush=True,
        )

    worlds = run_worlds(
        seeds, args.episodes, controllers, cfg, args.workers, args.figures, progress
    )
    worlds.sort(key=lambda w: w["world_seed"])
    out = summarise(worlds, controllers, time.perf_counter() - t0)
    out["sampler"] = "wide" if args.wide else "default"
    out["workers"] = args.workers
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
