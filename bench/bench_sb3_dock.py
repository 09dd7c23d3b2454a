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
   each dock in its own process with ``--workers 3``. Each dock's episodes so far are written to
   ``results/sb3_dock/<dock>.json`` after every episode (an interrupted run keeps them).

Reported per dock: the task's success rate (the lecture's rule: the can lifted and held), the
failure codes, and how the ``dock`` phase itself ended in the episodes that reached it.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import yaml

from hybrid_nav.fileio import atomic_write_json, atomic_write_text
from hybrid_nav.scenario import load_scenario, packaged_scenario

ROOT = Path(__file__).resolve().parent.parent


def train_ppo(steps: int, seed: int, path: Path) -> dict[str, Any]:
    """Train PPO on Dock-v0 for ``steps`` env steps (seeded) and save it to ``path``."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO

    import hybrid_nav  # noqa: F401 - registers the tasks

    torch.set_num_threads(1)  # a tiny MLP: more threads only contend
    t0 = time.perf_counter()
    env = gym.make("hybrid_nav/Dock-v0")
    model = PPO("MlpPolicy", env, n_steps=500, batch_size=100, seed=seed, device="cpu",
                verbose=0)
    model.learn(total_timesteps=steps)
    env.close()
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(str(path))
    return {"algo": "PPO", "env": "hybrid_nav/Dock-v0", "steps": int(model.num_timesteps),
            "seed": seed, "n_steps": 500, "batch_size": 100,
            "train_seconds": round(time.perf_counter() - t0, 1), "path": str(path)}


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
    return {"episodes": len(eps),
            "success_rate": float(sum(e["success"] for e in eps) / len(eps)),
            "failures": dict(sorted(Counter(e["failure"] or "none" for e in eps).items())),
            "dock_phase": dict(sorted(docks.items())),
            "wall_seconds": round(sum(e["wall_seconds"] for e in eps), 1)}


def run_dock(dock: str, choice: Any, work: Path, episodes: int, seed: int) -> dict[str, Any]:
    """The lecture scenario with ``choice`` as its dock, from its YAML: ``episodes`` episodes
    seeded as ``hybrid-nav run --seed SEED`` seeds them; returns the results document."""
    from hybrid_nav.runner.episode import episode_seeds, run_episode
    from hybrid_nav.runner.recording import results_document

    if dock == "sb3":
        import torch

        torch.set_num_threads(1)  # a tiny MLP: more threads only contend
    path = scenario_yaml(choice, work, dock, episodes, seed)
    scenario = load_scenario(path)
    kept: dict[str, Any] = {}
    results: list[dict[str, Any]] = []
    for i, s in enumerate(episode_seeds(scenario.seed, scenario.episodes)):
        res = run_episode(scenario, s, index=i, record_ticks=False, kept=kept)
        results.append(res.as_dict())
        atomic_write_json(work / f"{dock}.json", results_document(scenario.name, results))
        print(f"{dock} {i + 1}/{episodes}: {res.failure or 'ok'}", file=sys.stderr, flush=True)
    doc = results_document(scenario.name, results)
    doc["scenario_file"] = str(path)
    return doc


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="PPO training env steps")
    ap.add_argument("--train-seed", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=700, help="scenario seed of the episodes")
    ap.add_argument("--docks", nargs="+", default=["sb3", "sarsa", "scripted"],
                    choices=["sb3", "sarsa", "scripted"])
    ap.add_argument("--workers", type=int, default=1, help="docks run in parallel")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "sb3_dock.json")
    args = ap.parse_args(argv)
    work = args.out.parent / args.out.stem
    model = work / "ppo_dock.zip"
    result: dict[str, Any] = {"scenario": "lecture", "scenario_seed": args.seed,
                              "episodes": args.episodes, "docks": {}}
    if "sb3" in args.docks:
        result["ppo"] = train_ppo(args.steps, args.train_seed, model)
        print(json.dumps({"ppo": result["ppo"]}), file=sys.stderr)
    choices = {"sb3": {"name": "sb3", "path": str(model), "algo": "PPO"},
               "sarsa": "sarsa", "scripted": "scripted"}
    spawn = multiprocessing.get_context("spawn")  # no fork after torch trained the model
    with ProcessPoolExecutor(max_workers=max(1, args.workers), mp_context=spawn) as pool:
        runs = {dock: pool.submit(run_dock, dock, choices[dock], work, args.episodes, args.seed)
                for dock in args.docks}
        for dock, run in runs.items():
            doc = run.result()
            path = Path(doc["scenario_file"])
            result["docks"][dock] = {"controller": choices[dock],
                                     "scenario_file": str(path.relative_to(ROOT))
                                     if path.is_relative_to(ROOT) else str(path),
                                     **summarise(doc)}
            result["episode_seeds"] = [e["seed"] for e in doc["episodes"]]
            print(json.dumps({dock: result["docks"][dock]}), file=sys.stderr)
            atomic_write_json(args.out, result)
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
