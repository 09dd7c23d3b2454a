"""Falsification figure: TPE search against plain random sampling at the same episode budget.

Runs ``hybrid_nav.runner.falsify.falsify`` twice on the same scenario (default the lecture
tree with controllers scripted / scripted / ik) with the same budget and seed, once with
Optuna's TPE sampler and once with ``--random``, the two in parallel processes (``--jobs``).
Each run's folder (``--work``, default ``out/bench_falsify``) keeps its ``falsify.json``,
``falsify.md`` and ``failures/``. Prints, and writes to ``--json`` (default
``results/falsify.json``), for each way: the episodes by role, the search episodes that failed
(and per 100), the failure codes, and each distinct failure with its reason, its minimised
scenario (the YAML text), what minimisation removed and how often the failure reproduced
over ``--reproduce`` episode seeds::

    nice -n 10 python bench/bench_falsify.py --budget 200 --seed 11

(Seed 0 is the falsify seed the search was developed on; the figure uses seed 11.) Each run
rewrites its ``falsify.json`` after every episode, so ``--summarise-only`` makes the figure of
runs still going or stopped (marked ``complete: false``).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def _one(job: tuple[str, int, int, str, bool, int]) -> dict[str, Any]:
    from hybrid_nav.runner.falsify import falsify
    from hybrid_nav.scenario import load_scenario

    scenario, budget, seed, out, random, reproduce = job
    t0 = time.perf_counter()
    doc = falsify(
        load_scenario(scenario),
        budget,
        seed,
        out,
        random=random,
        reproduce=reproduce,
        progress=False,
        overwrite=True,
        command=f"hybrid-nav falsify --scenario {scenario} --budget {budget} --seed "
        f"{seed} --out {out}" + (" --random" if random else ""),
    )
    doc["wall_seconds"] = round(time.perf_counter() - t0, 1)
    return doc


def summary(doc: dict[str, Any], out: Path) -> dict[str, Any]:
    """What the figure keeps of one falsification run."""
    search = doc["episodes_by_role"]["search"]
    failures = []
    for f in doc["failures"]:
        rep = f.get("reproduce") or {}
        text = (out / f["file"]).read_text(encoding="utf-8") if f.get("file") else None
        failures.append(
            {
                "code": f["code"],
                "reason": f["reason"],
                "trial": f["trial"],
                "occurrences_in_search": f["occurrences_in_search"],
                "minimised": f["minimised"],
                "removed": f["removed"],
                "objects_left": f["objects_left"],
                "reproduced": (
                    f"{rep['failed_same_code']}/{rep['episodes']}" if rep.get("episodes") else None
                ),
                "episode_0_same_code": rep.get("episode_0_same_code"),
                "reproduce_codes": rep.get("codes"),
                "file": f.get("file"),
                "scenario_yaml": text,
            }
        )
    return {
        "sampler": doc["sampler"],
        "complete": doc.get("complete", True),
        "episodes_used": doc["episodes_used"],
        "episodes_by_role": doc["episodes_by_role"],
        "search_failures": doc["search_failures"],
        "failures_per_100_search_episodes": doc["failures_per_100_search_episodes"],
        "distinct_failures": len(doc["failures"]),
        "distinct_per_100_search_episodes": (
            round(100 * len(doc["failures"]) / search, 2) if search else None
        ),
        "failure_codes": doc["failure_codes"],
        "median_search_sim_seconds": _median(
            [e["sim_seconds"] for e in doc["episodes"] if e["role"] == "search"]
        ),
        "wall_seconds": doc.get("wall_seconds"),
        "failures": failures,
    }


def _median(xs: list[float]) -> float | None:
    xs = sorted(xs)
    if not xs:
        return None
    m = len(xs) // 2
    return xs[m] if len(xs) % 2 else 0.5 * (xs[m - 1] + xs[m])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="lecture")
    ap.add_argument("--budget", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--reproduce", type=int, default=5)
    ap.add_argument("--jobs", type=int, default=2, help="processes (the two ways at once)")
    ap.add_argument("--work", default=str(ROOT / "out" / "bench_falsify"))
    ap.add_argument("--json", default=str(ROOT / "results" / "falsify.json"))
    ap.add_argument(
        "--summarise-only",
        action="store_true",
        help="run nothing: summarise the runs in --work as they stand (a run "
        "still going or stopped is marked complete: false)",
    )
    args = ap.parse_args(argv)
    from hybrid_nav.fileio import atomic_write_json
    from hybrid_nav.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    work = Path(args.work)
    ways = {"tpe": False, "random": True}
    jobs = [
        (args.scenario, args.budget, args.seed, str(work / name), random, args.reproduce)
        for name, random in ways.items()
    ]
    if args.summarise_only:
        docs = [
            json.loads((work / name / "falsify.json").read_text(encoding="utf-8")) for name in ways
        ]
    elif args.jobs > 1:
        with multiprocessing.get_context("spawn").Pool(min(args.jobs, len(jobs))) as pool:
            docs = pool.map(_one, jobs)
    else:
        docs = [_one(j) for j in jobs]
    c = scenario.controllers
    result = {
        "scenario": scenario.name,
        "tree": scenario.tree if isinstance(scenario.tree, str) else "inline",
        "controllers": {p: getattr(c, p).name for p in ("approach", "dock", "grasp")},
        "budget": docs[0]["budget"],
        "seed": docs[0]["seed"],
        "reproduce_episodes": docs[0]["reproduce_episodes"],
        "max_sim_seconds": float(scenario.limits.max_sim_seconds),
        "budget_rule": "every episode counts: search, minimisation (one per removal tried) and "
        "reproduction; the first 60 % of the budget is search only",
        "ways": {name: summary(doc, work / name) for name, doc in zip(ways, docs, strict=True)},
        "command": f"python bench/bench_falsify.py --budget {docs[0]['budget']} --seed "
        f"{docs[0]['seed']}",
    }
    text = json.dumps(result, indent=2)
    print(text)
    if args.json:
        atomic_write_json(args.json, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
