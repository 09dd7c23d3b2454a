"""An SB3 PPO trained on Dock-v0 as the lecture tree's dock, beside the shipped docks. Prints JSON.

    nice -n 10 python bench/bench_sb3_dock.py                      # writes results/sb3_dock.json

1. Trains SB3 PPO (``MlpPolicy``, ``n_steps=500``, ``batch_size=100``, otherwise SB3's defaults,
   one torch thread) on ``hybrid_nav/Dock-v0`` for ``--steps`` (2,000) environment steps, seed
   ``--train-seed`` (0), and saves it as ``results/sb3_dock/ppo_dock.zip``.
2. Writes one scenario YAML per dock into ``results/sb3_dock/``: the packaged ``lecture``
   scenario with ``controllers.dock`` set to ``{name: sb3, path: <the zip>, algo: PPO}``, to
   ``sarsa`` (the shipped checkpoint) and to ``scripted``; approach ``scripted`` and grasp ``ik``
   in all three.
3. Loads each YAML (validated as ``hybrid-nav run`` validates it) and runs ``--episodes`` (20)
   episodes of the lecture tree from scenario seed ``--seed`` (700: seeds nothing was trained or
   tuned on), so the three docks meet the same 20 worlds and start poses: the episodes of
   ``hybrid-nav run`` (its per-episode seeds, one run's controllers kept across its episodes),
   run by ``--workers`` at once through :mod:`hybrid_nav.runner.executor` (Ray tasks beyond
   one; ``--address`` joins a cluster). Each dock's episodes so far are in
   ``results/sb3_dock/<dock>.0of1.json`` (written after every episode: an interrupted run
   keeps them; ``--collect`` summarises what is there).

Reported per dock: the task's success rate (the lecture's rule: the can lifted and held), the
failure codes, and how the ``dock`` phase itself ended in the episodes that reached it.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import yaml

from hybrid_nav.fileio import atomic_write_json, atomic_write_text
from hybrid_nav.runner import argtypes
from hybrid_nav.runner.episode import episode_seeds
from hybrid_nav.runner.executor import EpisodeJob, make_executor
from hybrid_nav.runner.peers import train_peer
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.scenario import load_scenario, packaged_scenario

ROOT = Path(__file__).resolve().parent.parent


def train_ppo(steps: int, seed: int, path: Path) -> dict[str, Any]:
    """Train PPO on Dock-v0 for ``steps`` env steps (seeded) and save it to ``path``."""
    import gymnasium as gym

    import hybrid_nav  # noqa: F401 - registers the tasks

    env = gym.make("hybrid_nav/Dock-v0")
    peer = train_peer("PPO", env, steps, seed, n_steps=500, batch_size=100)
    env.close()
    path.parent.mkdir(parents=True, exist_ok=True)
    peer.model.save(str(path))
    return {
        "algo": "PPO",
        "env": "hybrid_nav/Dock-v0",
        "steps": int(peer.model.num_timesteps),
        "seed": seed,
        "n_steps": 500,
        "batch_size": 100,
        "train_seconds": round(peer.wall_s, 1),
        "path": str(path),
    }


def scenario_yaml(dock: Any, out: Path, name: str, episodes: int, seed: int) -> Path:
    """The packaged lecture scenario with ``dock`` as its dock controller, written to ``out``."""
    lecture = packaged_scenario("lecture")
    assert lecture is not None
    data = yaml.safe_load(lecture.read_text(encoding="utf-8"))
    data["controllers"] = {"approach": "scripted", "dock": dock, "grasp": "ik"}
    data["episodes"], data["seed"] = episodes, seed
    path = out / f"lecture_{name}.yaml"
    atomic_write_text(path, yaml.safe_dump(data, sort_keys=False))
    return path


def summarise(doc: dict[str, Any]) -> dict[str, Any]:
    """Success rate, failure codes and the dock phase's outcomes of a run's results."""
    eps = doc["episodes"]
    docks = Counter()
    for e in eps:
        statuses = [ph["status"] for ph in e["phases"] if ph["name"] == "dock"]
        docks[statuses[-1] if statuses else "not reached"] += 1
    return {
        "episodes": len(eps),
        "success_rate": float(sum(e["success"] for e in eps) / len(eps)),
        "failures": dict(sorted(Counter(e["failure"] or "none" for e in eps).items())),
        "dock_phase": dict(sorted(docks.items())),
        "wall_seconds": round(sum(e["wall_seconds"] for e in eps), 1),
    }


def dock_jobs(
    dock: str, choice: Any, work: Path, episodes: int, seed: int
) -> tuple[Path, list[EpisodeJob]]:
    """The lecture scenario with ``choice`` as its dock, from its YAML, and the episodes of
    ``hybrid-nav run --seed SEED --episodes EPISODES`` as executor jobs (the docks keep no
    state between episodes, so the episodes may run anywhere, in any order)."""
    path = scenario_yaml(choice, work, dock, episodes, seed)
    scenario = load_scenario(path)
    seeds = episode_seeds(scenario.seed, scenario.episodes)
    return path, [EpisodeJob(scenario, s, index=i, key=dock) for i, s in enumerate(seeds)]


def run_docks(
    jobs: dict[str, tuple[Path, list[EpisodeJob]]], work: Path, workers: int, address: str
) -> None:
    """Run every dock's episodes through the executor; each dock's episodes so far are written
    to ``work/<dock>.0of1.json`` after every episode (an interrupted run keeps them)."""
    from hybrid_nav.runner.recording import results_document

    if "sb3" in jobs and workers == 1:
        import torch

        torch.set_num_threads(1)  # a tiny MLP: more threads only contend
    done: dict[str, list[dict[str, Any]]] = {dock: [] for dock in jobs}
    everything = [job for _, js in jobs.values() for job in js]
    with make_executor(workers, address) as executor:
        for outcome in executor.imap(everything, ordered=False):
            dock, res = outcome.job.key, outcome.result
            done[dock].append({"index": outcome.job.index, **res.as_dict()})
            doc = results_document(
                outcome.job.scenario.name, sorted(done[dock], key=lambda e: e["index"])
            )
            doc["scenario_file"] = str(jobs[dock][0])
            atomic_write_json(work / f"{dock}.0of1.json", doc)
            print(
                f"{dock} episode {outcome.job.index}: {res.failure or 'ok'}",
                file=sys.stderr,
                flush=True,
            )


def collect(work: Path, docks: list[str], episodes: int) -> dict[str, dict[str, Any]]:
    """Each dock's episodes from its chunk files in ``work`` (ordered by index), summarised."""
    out: dict[str, dict[str, Any]] = {}
    for dock in docks:
        eps: dict[int, dict[str, Any]] = {}
        scenario_file = ""
        for f in sorted(work.glob(f"{dock}.*of*.json")):
            doc = json.loads(f.read_text(encoding="utf-8"))
            scenario_file = doc.get("scenario_file", scenario_file)
            eps.update({int(e["index"]): e for e in doc["episodes"]})
        if not eps:
            continue
        path = Path(scenario_file)
        ordered = [eps[i] for i in sorted(eps)]
        out[dock] = {
            "scenario_file": str(path.relative_to(ROOT))
            if path.is_relative_to(ROOT)
            else str(path),
            "complete": sorted(eps) == list(range(episodes)),
            **summarise({"episodes": ordered}),
            "episode_seeds": [e["seed"] for e in ordered],
        }
    return out


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="PPO training env steps")
    ap.add_argument("--train-seed", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=700, help="scenario seed of the episodes")
    ap.add_argument(
        "--docks",
        nargs="+",
        default=["sb3", "sarsa", "scripted"],
        choices=["sb3", "sarsa", "scripted"],
    )
    ap.add_argument(
        "--workers",
        type=argtypes.positive,
        default=1,
        help="episodes at once (hybrid_nav.runner.executor: 1 in process, more as "
        "Ray tasks); every result is the same for any N",
    )
    ap.add_argument(
        "--address",
        default="local",
        help="Ray: 'local' (start one here) or HOST:PORT of a running cluster",
    )
    ap.add_argument(
        "--collect",
        action="store_true",
        help="run nothing: summarise the chunk files already written",
    )
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "sb3_dock.json")
    args = ap.parse_args(argv)
    work = args.out.parent / args.out.stem
    model = work / "ppo_dock.zip"
    choices = {
        "sb3": {"name": "sb3", "path": str(model), "algo": "PPO"},
        "sarsa": "sarsa",
        "scripted": "scripted",
    }
    if not args.collect:
        if "sb3" in args.docks:
            ppo = train_ppo(args.steps, args.train_seed, model)
            atomic_write_json(work / "ppo.json", ppo)
            print(json.dumps({"ppo": ppo}), file=sys.stderr)
        for stale in work.glob("*of*.json"):  # a run starts afresh (--collect reads them)
            stale.unlink()
        run_docks(
            {
                dock: dock_jobs(dock, choices[dock], work, args.episodes, args.seed)
                for dock in args.docks
            },
            work,
            args.workers,
            args.address,
        )
    result: dict[str, Any] = {
        "scenario": "lecture",
        "scenario_seed": args.seed,
        "episodes": args.episodes,
    }
    ppo_file = work / "ppo.json"
    if ppo_file.is_file():
        result["ppo"] = json.loads(ppo_file.read_text(encoding="utf-8"))
    result["docks"] = {
        dock: {"controller": choices[dock], **summary}
        for dock, summary in collect(work, list(choices), args.episodes).items()
    }
    seeds = sorted({s for d in result["docks"].values() for s in d["episode_seeds"]})
    emit(result, seeds, clock, args.out, argv=script_argv(__file__, argv))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
