"""Replay and counterfactuals on held-out sampled worlds (issue 20 part 5's figures). Prints JSON.

1. ``--worlds`` sampled worlds (sampler seeds ``--seed`` .. ``--seed + worlds - 1``, the
   worlds of ``hybrid-nav sample-worlds``; tuning used seeds 0-199 and the other benches report
   from 1000, so the default 5000 is held out), one episode each of the lecture tree (scripted
   / scripted / ik), each run as ``hybrid-nav run --out`` does (``run_scenario``), then replayed
   from its run folder by ``hybrid-nav replay RUN --episode 0`` in a fresh process: the figure
   is how many reproduce their recorded outcome (success, failure code, failure reason, phases
   and their times, sim seconds, faults).
2. One counterfactual: the first of those episodes whose scripted dock failed (a ``dock``
   phase segment ending in FAILURE), re-run exactly to the dock's first tick and from there
   with ``controllers.dock=sarsa``. Without such an episode, up to ``--search`` more worlds
   run with the ``sarsa`` dock (each replayed too) and the first failed sarsa dock is re-run
   with ``scripted``.

    nice -n 10 python bench/bench_replay.py --worlds 20 --seed 5000 --out results/replay.json
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from hybrid_nav.runner import run_scenario
from hybrid_nav.runner.replay import counterfactual
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.sim.sampling import sample_scenario, to_scenario, world_seed

ROOT = Path(__file__).resolve().parents[1]


def run_world(seed: int, folder: Path, dock: str = "scripted") -> dict[str, Any]:
    """Sampled world ``seed``, one episode, run into ``folder``; returns its episode record."""
    data = sample_scenario(seed, episodes=1)
    data["controllers"] = {**data["controllers"], "dock": dock}
    scenario = to_scenario(data)
    doc = run_scenario(scenario, out=folder, progress=False, plots=False)
    return doc["episodes"][0]


def replay_cli(folder: Path) -> dict[str, Any]:
    """``hybrid-nav replay FOLDER --episode 0`` in a fresh process; its replay_0.json."""
    proc = subprocess.run(
        [sys.executable, "-m", "hybrid_nav.cli", "replay", str(folder), "--episode", "0"],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"replay of {folder} failed: {proc.stderr.strip()}")
    return json.loads((folder / "replay_0.json").read_text())


def failed_dock(episode: dict[str, Any]) -> dict[str, Any] | None:
    """The first dock phase segment that ended in FAILURE, or None."""
    return next(
        (p for p in episode["phases"] if p["name"] == "dock" and p["status"] == "FAILURE"), None
    )


def first_tick_at(folder: Path, t_s: float) -> int:
    """The first tick of episode 0 at simulated time ``t_s`` (from ``ticks.jsonl``)."""
    with open(folder / "ticks.jsonl", encoding="utf-8") as fh:
        for line in fh:
            rec = json.loads(line)
            if rec.get("episode") == 0 and "tick" in rec and rec.get("t", -1) >= t_s - 1e-6:
                return int(rec["tick"])
    raise RuntimeError(f"{folder}: no tick at t = {t_s}")


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--worlds", type=int, default=20)
    ap.add_argument("--seed", type=int, default=5000, help="first sampler seed (held out)")
    ap.add_argument(
        "--search",
        type=int,
        default=10,
        help="more worlds to try with the sarsa dock when no scripted dock failed",
    )
    ap.add_argument("--out", default=None, help="also write the JSON here (atomically)")
    ap.add_argument("--keep", default=None, help="keep the run folders here")
    args = ap.parse_args(argv)

    wall0 = time.perf_counter()
    tmp = tempfile.TemporaryDirectory(prefix="bench_replay_")
    base = Path(args.keep) if args.keep else Path(tmp.name)
    episodes = []
    candidate = None  # (folder, world seed, segment, other dock)
    for i in range(args.worlds):
        seed = world_seed(args.seed, i)
        folder = base / f"world_{seed}"
        rec = run_world(seed, folder)
        rep = replay_cli(folder)
        episodes.append(
            {
                "world_seed": seed,
                "episode_seed": rep["seed"],
                "success": rec["success"],
                "failure": rec["failure"],
                "sim_seconds": rec["sim_seconds"],
                "phases": len(rec["phases"]),
                "reproduced": rep["reproduced"],
                "differences": rep["differences"],
            }
        )
        seg = failed_dock(rec)
        if candidate is None and seg is not None:
            candidate = (folder, seed, seg, "sarsa")
        print(
            f"[{i + 1}/{args.worlds}] world {seed}: {'ok' if rec['success'] else rec['failure']}"
            f" {rec['sim_seconds']} s; reproduced {rep['reproduced']}",
            file=sys.stderr,
        )
    searched = []
    for j in range(args.search if candidate is None else 0):
        seed = world_seed(args.seed, args.worlds + j)
        folder = base / f"world_{seed}_sarsa"
        rec = run_world(seed, folder, dock="sarsa")
        rep = replay_cli(folder)
        searched.append(
            {
                "world_seed": seed,
                "success": rec["success"],
                "failure": rec["failure"],
                "sim_seconds": rec["sim_seconds"],
                "reproduced": rep["reproduced"],
                "differences": rep["differences"],
            }
        )
        seg = failed_dock(rec)
        print(
            f"[search {j + 1}] world {seed} (sarsa dock): dock failed {seg is not None}",
            file=sys.stderr,
        )
        if seg is not None:
            candidate = (folder, seed, seg, "scripted")
            break
    cf: dict[str, Any] | None = None
    if candidate is not None:
        folder, seed, seg, other = candidate
        tick = first_tick_at(folder, seg["start_s"])
        doc = counterfactual(folder, 0, tick, [f"controllers.dock={other}"])
        cf = {
            "world_seed": seed,
            "dock_failed_at_s": seg["end_s"],
            "from_tick": tick,
            **{k: doc[k] for k in ("from_t_s", "set", "original", "new", "differences")},
        }
    n_rep = sum(e["reproduced"] for e in episodes)
    out = {
        "bench": "replay",
        "worlds_seed": args.seed,
        "episodes": len(episodes),
        "reproduced": n_rep,
        "reproduced_fraction": round(n_rep / max(1, len(episodes)), 4),
        "successes": sum(e["success"] for e in episodes),
        "sim_seconds": round(sum(e["sim_seconds"] for e in episodes), 2),
        "per_episode": episodes,
        "searched_sarsa_worlds": searched,
        "searched_reproduced": sum(e["reproduced"] for e in searched),
        "counterfactual": cf,
        "wall_seconds": round(time.perf_counter() - wall0, 1),
    }
    emit(
        out,
        [e["world_seed"] for e in episodes],
        clock,
        args.out,  # the sampler seeds
        argv=script_argv(__file__, argv),
    )
    tmp.cleanup()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
