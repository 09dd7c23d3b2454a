"""Faults made by the world, over varied worlds (issue 7 part 4's figures). Prints JSON.

Each of ``--worlds`` seeded worlds runs ``--episodes`` episodes of the lecture tree
(scripted / scripted / ik) with one fault of ``--kind``:

* ``kidnap``: ``{kind: kidnap, phase: approach, after_s: 4}``;
* ``push``: ``{kind: push, phase: dock, after_s: 1, force_n: F, duration_s: 0.2,
  direction_deg: 90}`` (``--force-n``, default 150);
* ``occlude``: ``{kind: occlude, phase: approach, after_s: 2, duration_s: 6}``;
* ``camera_dropout``: ``{kind: camera_dropout, phase: approach, after_s: 2, duration_s: 3}``;
* ``decoy``: no fault, but one or two decoys carrying a look-alike plate
  (``decoys[].landmark: true``), placed in front of the robot's likely path;
* ``none``: the same worlds without a fault (the baseline).

Figures: ``success`` (episodes that lifted the can), ``fired`` (episodes in which the fault
really happened: a fault whose phase is never reached does not), ``recovered`` (succeeded after
the fault, over ``fired``), failure codes; for ``push`` the median distance the push moved
the base; for ``decoy`` the dockings at a decoy (ground truth), how many Phase IV caught,
and grasps attempted at a decoy; in every kind the look-alikes told apart from afar (before
any docking: ``afar_rejections``) and which station each really was (``afar_at_decoy``,
``afar_at_table``: the table wrongly taken for a look-alike).

The decoy figure, ``decoy_rate``: ``{"n", "told_apart", "rate"}`` over every decoy
encounter, i.e. each docking at a decoy plus each look-alike told apart from afar, the decoys
told apart (from afar, or docked and rejected by Phase IV) over ``n``; with ``n == 0`` the rate
is None and ``note`` says "no encounters", and the target counts as not shown (``met`` says
"no encounters", never true). Beside it: ``decoys_passed_unnoticed`` (a decoy the robot's base
came within ``NEAR_M`` of, ground truth from its path, neither told apart from afar nor docked
at in that episode) over ``decoys_passed_near``, and ``table_wrongly_rejected`` (the real
table told apart from afar or rejected by Phase IV) over ``table_encounters`` (those plus the
table dockings Phase IV accepted).

Worlds (``--family``): ``sampled`` (default): world ``i`` is sampler seed ``--seed + i``
(``hybrid_nav.sim.sampling``, the worlds ``bench_generalise.py`` runs: 4.5-10 m arenas, the
table anywhere at any yaw, diff_drive base, default noise), for ``decoy`` with one or two decoys
carrying look-alike plates; ``walls``: 5.5-6.5 m arenas, the table by any wall facing the
centre; ``wide``: 5-8 m arenas, the table anywhere at four headings +/- 20 degrees. Tuned on
sampler seeds 0-199; report from seed 1000:

    python bench/bench_faults.py --kind kidnap --worlds 20 --seed 1000

``--workers N`` runs N episodes at once through :mod:`hybrid_nav.runner.executor` (Ray tasks;
``--address`` joins a cluster); every figure is the same for any N.
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import re
import statistics
import sys
from types import SimpleNamespace
from typing import Any

import numpy as np

from hybrid_nav.runner import argtypes
from hybrid_nav.runner.episode import episode_seeds
from hybrid_nav.runner.executor import EpisodeJob, EpisodeOutcome, make_executor
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.scenario import Scenario, ScenarioError, parse_scenario

KINDS = ("kidnap", "push", "occlude", "camera_dropout", "decoy", "none")
COLOURS = ("red", "green", "blue", "yellow", "magenta", "cyan", "orange")
TARGETS = {"success": 0.90, "decoy_rate": 0.95, "decoy_grasps": 0}
NEAR_M = 1.0
"""A decoy is passed when the robot's base centre comes within this of the decoy's footprint
(its centre less half its diagonal)."""


def fault_for(kind: str, force_n: float) -> list[dict[str, Any]]:
    return {
        "kidnap": [{"kind": "kidnap", "phase": "approach", "after_s": 4}],
        "push": [
            {
                "kind": "push",
                "phase": "dock",
                "after_s": 1,
                "force_n": force_n,
                "duration_s": 0.2,
                "direction_deg": 90,
            }
        ],
        "occlude": [{"kind": "occlude", "phase": "approach", "after_s": 2, "duration_s": 6}],
        "camera_dropout": [
            {"kind": "camera_dropout", "phase": "approach", "after_s": 2, "duration_s": 3}
        ],
    }.get(kind, [])


def _front(pos: tuple[float, float], yaw_deg: float, ahead: float) -> tuple[float, float]:
    """The point ``ahead`` metres in front of a station's front face (its local -x side)."""
    a = math.radians(yaw_deg)
    return pos[0] - ahead * math.cos(a), pos[1] - ahead * math.sin(a)


def varied_world(rng: np.random.Generator, decoys: int, family: str = "walls") -> dict[str, Any]:
    """One seeded world (until the sampler lands on main): see the module docstring."""
    for _ in range(200):
        if family == "wide":
            w, d = float(rng.uniform(5.0, 8.0)), float(rng.uniform(5.0, 8.0))
            yaw = float(rng.choice([0.0, 90.0, 180.0, -90.0]) + rng.uniform(-20, 20))
            m = 0.8 + 0.5
            table = (
                float(rng.uniform(-w / 2 + m, w / 2 - m)),
                float(rng.uniform(-d / 2 + m, d / 2 - m)),
            )
        else:  # "walls": 5.5-6.5 m arenas, the table by a wall facing the centre
            w, d = float(rng.uniform(5.5, 6.5)), float(rng.uniform(5.5, 6.5))
            side = int(rng.integers(0, 4))
            yaw = (0.0, 90.0, 180.0, -90.0)[side]
            along = float(rng.uniform(-1.0, 1.0))
            table = [
                (w / 2 - 1.0, along),
                (along, d / 2 - 1.0),
                (-w / 2 + 1.0, along),
                (along, -d / 2 + 1.0),
            ][side]
        colour = str(rng.choice(COLOURS))
        dock_zone = _front(table, yaw, 1.0)
        world: dict[str, Any] = {
            "arena": {"size": [round(w, 2), round(d, 2)]},
            "robot": {"start": "random"},
            "table": {
                "position": [round(table[0], 2), round(table[1], 2)],
                "yaw_deg": round(yaw, 1),
            },
            "landmark": {"colour": colour},
            "obstacles": [],
            "distractors": [],
            "decoys": [],
        }

        def free_xy(
            margin: float,
            w: float = w,
            d: float = d,
            table: tuple = table,
            dock_zone: tuple = dock_zone,
        ) -> tuple[float, float] | None:
            for _ in range(50):
                xy = (
                    float(rng.uniform(-w / 2 + margin, w / 2 - margin)),
                    float(rng.uniform(-d / 2 + margin, d / 2 - margin)),
                )
                if math.dist(xy, table) > 1.2 and math.dist(xy, dock_zone) > 1.3:
                    return xy
            return None

        for _ in range(int(rng.integers(0, 4))):
            xy = free_xy(0.4)
            if xy:
                world["obstacles"].append(
                    {"position": [round(v, 2) for v in xy], "size": [0.4, 0.4, 0.5]}
                )
        for _ in range(int(rng.integers(0, 3))):
            xy = free_xy(0.4)
            if xy:
                world["distractors"].append(
                    {
                        "position": [round(v, 2) for v in xy],
                        "colour": str(rng.choice([c for c in COLOURS if c != colour])),
                        "shape": str(rng.choice(["box", "cylinder", "sphere"])),
                    }
                )
        for _ in range(decoys):
            xy = free_xy(0.8)
            if xy:
                # facing the arena's centre, so that it is seen and approached
                dyaw = math.degrees(math.atan2(xy[1], xy[0]))
                world["decoys"].append(
                    {
                        "position": [round(v, 2) for v in xy],
                        "yaw_deg": round(dyaw, 1),
                        "landmark": True,
                    }
                )
        try:
            parse_scenario({"world": world})
        except ScenarioError:
            continue
        if decoys and not world["decoys"]:
            continue
        return world
    raise RuntimeError("could not sample a valid world")


def make_worlds(
    n: int, seed: int, kind: str, family: str = "sampled", start: int = 0
) -> list[dict[str, Any]]:
    """World ``i`` (``start <= i < start + n``): for ``sampled``, sampler seed ``seed + i``
    (:func:`hybrid_nav.sim.sampling.world_seed`, the worlds ``bench_generalise.py --seed``
    names), with one or two decoys carrying look-alike plates for ``decoy``; else a seeded
    world of the family."""
    from hybrid_nav.sim.sampling import SamplerConfig, sample_scenario, world_seed

    cfg = (
        SamplerConfig(decoys=(1, 2), lookalike_decoy_p=1.0) if kind == "decoy" else SamplerConfig()
    )
    out = []
    for i in range(start, start + n):
        if family == "sampled":
            out.append(sample_scenario(world_seed(seed, i), cfg)["world"])
            continue
        rng = np.random.default_rng(np.random.SeedSequence([seed, i]))
        n_decoys = int(rng.integers(1, 3)) if kind == "decoy" else 0
        out.append(varied_world(rng, n_decoys, family))
    return out


def scenario_for(world: Any, kind: str, seed: int, force_n: float, max_s: float) -> Scenario:
    data = world if isinstance(world, dict) and "world" in world else {"world": world}
    data = {
        **data,
        "name": f"faults-{kind}",
        "seed": seed,
        "tree": "lecture",
        "controllers": {"approach": "scripted", "dock": "scripted", "grasp": "ik"},
        "faults": fault_for(kind, force_n),
        "limits": {"max_sim_seconds": max_s},
    }
    return parse_scenario(data)


def world_jobs(w: int, world: Any, args: argparse.Namespace) -> list[EpisodeJob]:
    """The episodes of world ``w``: its scenario (seed ``--seed + w``) with episode seeds
    ``episode_seeds(--seed * 1000 + w, --episodes)``."""
    scenario = scenario_for(world, args.kind, args.seed + w, args.force_n, args.max_sim_seconds)
    return [
        EpisodeJob(scenario, seed, index=k, key=w)
        for k, seed in enumerate(episode_seeds(args.seed * 1000 + w, args.episodes))
    ]


def episode_row(outcome: EpisodeOutcome) -> dict[str, Any]:
    """One finished episode as the figures read it (a plain dict)."""
    res, scenario = outcome.result, outcome.job.scenario
    near = [
        j
        for j, d in enumerate(scenario.world.decoys)
        if res.path
        and min(math.dist((x, y), d.position) for _, x, y, _ in res.path)
        - 0.5 * math.hypot(d.size[0], d.size[1])
        < NEAR_M
    ]
    return {
        "world": outcome.job.key,
        "episode": outcome.job.index,
        "success": res.success,
        "failure": res.failure,
        "decoys_near": near,
        "failure_detail": res.failure_detail,
        "faults": res.faults,
        "checks": res.checks,
        "grasps": res.grasps,
        "afar": res.afar,
        "sim_seconds": res.sim_seconds,
        "relocalised": int(res.counters.get("relocalise", 0)),
        "scan_jumps": int(res.counters.get("scan_jump", 0)),
    }


def decoy_figures(episodes: list[Any]) -> dict[str, Any]:
    """The decoy figures of the module docstring from the episodes' checks (Phase IV at the
    station docked at), afar rejections and the decoys passed near (ground truth)."""
    checks = [c for e in episodes for c in e.checks]
    at_decoy = [c for c in checks if (c["station"] or "").startswith("decoys")]
    afar = [a for e in episodes for a in e.afar]
    afar_decoy = sum((a["station"] or "").startswith("decoys") for a in afar)
    caught = sum(c["accepted"] is False for c in at_decoy)
    n = afar_decoy + len(at_decoy)
    rate: dict[str, Any] = {
        "n": n,
        "told_apart": afar_decoy + caught,
        "told_apart_afar": afar_decoy,
        "dockings": len(at_decoy),
        "caught_at_dock": caught,
        "rate": round((afar_decoy + caught) / n, 4) if n else None,
    }
    if n == 0:
        rate["note"] = "no encounters"
    passed = unnoticed = 0
    for e in episodes:
        seen = {a["station"] for a in e.afar} | {c["station"] for c in e.checks}
        for j in getattr(e, "decoys_near", []):
            passed += 1
            unnoticed += f"decoys[{j}]" not in seen
    table_rejected = sum(a["station"] == "table" for a in afar) + sum(
        c["station"] == "table" and c["accepted"] is False for c in checks
    )
    table_met = table_rejected + sum(
        c["station"] == "table" and c["accepted"] is not False for c in checks
    )
    return {
        "decoy_encounters": n,
        "decoy_rate": rate,
        "decoys_passed_near": passed,
        "decoys_passed_unnoticed": unnoticed,
        "table_wrongly_rejected": table_rejected,
        "table_encounters": table_met,
        "table_wrongly_rejected_rate": (
            round(table_rejected / table_met, 4) if table_met else None
        ),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--kind", choices=KINDS, required=True)
    ap.add_argument("--worlds", type=int, default=20)
    ap.add_argument("--episodes", type=int, default=1, help="episodes per world")
    ap.add_argument(
        "--start",
        type=int,
        default=0,
        help="first world index (to split a run: --start 10 --worlds 10)",
    )
    ap.add_argument("--seed", type=int, default=100)
    ap.add_argument(
        "--family",
        choices=("sampled", "walls", "wide"),
        default="sampled",
        help="world family (sampled: hybrid_nav.sim.sampling's seeds --seed + i)",
    )
    ap.add_argument("--force-n", type=float, default=150.0, help="push force (N)")
    ap.add_argument("--max-sim-seconds", type=float, default=240.0)
    ap.add_argument("--verbose", action="store_true", help="one line per episode on stderr")
    ap.add_argument(
        "--workers",
        type=argtypes.positive,
        default=1,
        help="episodes at once (hybrid_nav.runner.executor: 1 in process, more as "
        "Ray tasks; wall time only, every figure is the same)",
    )
    ap.add_argument(
        "--jobs", dest="workers", type=argtypes.positive, help=argparse.SUPPRESS
    )  # the old name of --workers
    ap.add_argument(
        "--address",
        default="local",
        help="Ray: 'local' (start one here) or HOST:PORT of a running cluster",
    )
    args = ap.parse_args(argv)

    clock = Clock()
    worlds = make_worlds(args.worlds, args.seed, args.kind, args.family, args.start)
    jobs = [
        job
        for w, world in enumerate(worlds, start=args.start)
        for job in world_jobs(w, world, args)
    ]
    episodes: list[dict[str, Any]] = []
    with make_executor(args.workers, args.address) as executor:
        for outcome in executor.imap(jobs, ordered=True):
            e = episode_row(outcome)
            episodes.append(e)
            if args.verbose:
                print(
                    json.dumps(
                        {
                            **{k: v for k, v in e.items() if k != "grasps"},
                            "sim_seconds": round(e["sim_seconds"], 1),
                        }
                    ),
                    file=sys.stderr,
                    flush=True,
                )
    episodes = [SimpleNamespace(**e) for e in episodes]
    n = len(episodes)
    fired = [e for e in episodes if e.faults]
    out: dict[str, Any] = {
        "bench": "faults",
        "kind": args.kind,
        "worlds": args.worlds,
        "first_world": args.start,
        "episodes": n,
        "seed": args.seed,
        "sampler_seeds": (
            [args.seed + args.start, args.seed + args.start + args.worlds - 1]
            if args.family == "sampled"
            else None
        ),
        "world_family": args.family,
        "success": round(sum(e.success for e in episodes) / n, 4) if n else None,
        "fired": len(fired),
        "recovered": round(sum(e.success for e in fired) / len(fired), 4) if fired else None,
        "failures": dict(collections.Counter(e.failure for e in episodes if not e.success)),
        "failure_reasons": dict(
            collections.Counter(
                f"{e.failure}: {re.sub(r'-?[0-9]+([.][0-9]+)?', '#', e.failure_detail or '')}"
                for e in episodes
                if not e.success
            )
        ),
        "relocalisations": sum(e.relocalised for e in episodes),
        "episodes_relocalised": sum(e.relocalised > 0 for e in episodes),
        "scan_jumps": sum(e.scan_jumps for e in episodes),
        "false_alarm_episodes": sum(
            e.scan_jumps + e.relocalised > 0 for e in episodes if not e.faults
        ),
        "median_sim_s": round(statistics.median(e.sim_seconds for e in episodes), 1),
    }
    if args.kind == "push":
        moved = [f["moved_m"] for e in fired for f in e.faults if "moved_m" in f]
        out["force_n"] = args.force_n
        out["median_push_moved_m"] = round(statistics.median(moved), 3) if moved else None
    checks = [c for e in episodes for c in e.checks]
    at_decoy = [c for c in checks if (c["station"] or "").startswith("decoys")]
    out["decoy_dockings"] = len(at_decoy)
    out["decoy_caught"] = (
        round(sum(c["accepted"] is False for c in at_decoy) / len(at_decoy), 4)
        if at_decoy
        else None
    )
    out["decoy_grasps"] = sum(
        (g["station"] or "").startswith("decoys") for e in episodes for g in e.grasps
    )
    out["table_checks_rejected"] = sum(
        c["station"] == "table" and c["accepted"] is False for c in checks
    )
    afar = [a for e in episodes for a in e.afar]
    out["afar_rejections"] = len(afar)
    out["afar_at_decoy"] = sum((a["station"] or "").startswith("decoys") for a in afar)
    out["afar_at_table"] = sum(a["station"] == "table" for a in afar)
    out.update(decoy_figures(episodes))
    met: dict[str, Any] = {"success": (out["success"] or 0) >= TARGETS["success"]}
    if args.kind == "decoy":
        rate = out["decoy_rate"]
        met["decoy_rate"] = (
            "no encounters" if rate["n"] == 0 else rate["rate"] >= TARGETS["decoy_rate"]
        )
        met["decoy_grasps"] = out["decoy_grasps"] == 0
    out["targets"] = TARGETS
    out["met"] = met
    out["wall_s"] = round(clock.wall_s, 1)
    emit(out, [j.seed for j in jobs], clock, argv=script_argv(__file__, argv), indent=None)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
