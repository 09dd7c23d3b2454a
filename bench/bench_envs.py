"""Environment throughput: steps per second of each task with random actions, one process.

Each env runs ``--steps`` steps of uniformly random actions (seeded), resetting when an episode
ends; reset time is included. The machine is shared, so the JSON also reports the load average
at the start and end, and ``steps_per_cpu_s`` (steps per second of this process's own CPU time:
the rate on one core of its own, which a loaded machine's wall clock cannot show).
``--face-width`` renders the omni panorama's faces at another width (the shipped setting is
:data:`hybrid_nav.sim.camera.OMNI_FACE_WIDTH`) for the before/after comparison.

    python bench/bench_envs.py --steps 600 --envs approach dock
    python bench/bench_envs.py --steps 600 --envs approach --face-width 72
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hybrid_nav.sim.camera import OMNI_FACE_WIDTH, OmniCamera  # noqa: E402
from hybrid_nav.tasks import make_env  # noqa: E402

TARGET_STEPS_PER_S = {"approach": 300.0, "dock": 300.0}


def steps_per_second(task: str, steps: int, seed: int, face_width: int | None) -> dict:
    env = make_env(task)
    sensors = getattr(env, "sensors", None)
    if face_width is not None and sensors is not None:
        sensors.omni = OmniCamera(env.world.robot, sensors.omni.model, face_width)
    rng = np.random.default_rng(seed)
    env.action_space.seed(seed)
    env.reset(seed=seed)
    for _ in range(10):  # warm-up
        env.step(env.action_space.sample())
    env.reset(seed=seed + 1)
    t0, c0 = time.perf_counter(), time.process_time()
    episodes = 0
    for _ in range(steps):
        action = rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32)
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            episodes += 1
            env.reset(seed=int(rng.integers(1 << 31)))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    env.close()
    out = {"steps": steps, "wall_s": round(wall, 3), "cpu_s": round(cpu, 3),
           "steps_per_s": round(steps / wall, 1),
           "steps_per_cpu_s": round(steps / cpu, 1), "resets": episodes}
    if sensors is not None:
        out["omni_face_width"] = face_width or OMNI_FACE_WIDTH
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--envs", nargs="+", default=["approach", "dock", "reach", "grasp"])
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--face-width", type=int, default=None)
    args = ap.parse_args(argv)
    load0 = os.getloadavg()[0]
    res = {task: steps_per_second(task, args.steps, args.seed, args.face_width)
           for task in args.envs}
    out = {"bench": "envs", "cpus": os.cpu_count(), "load_avg_1min": [round(load0, 2),
           round(os.getloadavg()[0], 2)], "envs": res,
           "targets_steps_per_s": {k: v for k, v in TARGET_STEPS_PER_S.items() if k in res}}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
