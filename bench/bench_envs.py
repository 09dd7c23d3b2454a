"""Environment throughput with random actions, one process (one core). Prints JSON.

    python bench/bench_envs.py --steps 600 --seed 0
    python bench/bench_envs.py --envs dock --accuracy 100   # also what low-res sensing costs
    python bench/bench_envs.py --envs approach --face-width 52  # narrower omni faces

``steps_per_s`` is wall-clock; ``steps_per_cpu_s`` divides by this process's CPU time, the fairer
figure on a shared machine (the wall figure falls when other jobs share the core).

``--accuracy N`` (Dock-v0 only): on N states visited by random actions, the forward-camera
landmark bearing and the dock observation with the shipped sensing (forward camera at
``FORWARD_CAMERA_PX``, omni camera only as fallback) against the full sensing of before (160x120
forward camera, omni camera every step): how often the landmark is seen by both, the bearing
difference, and the difference of every observation entry. Approach-v0: the landmark the
tracked omni camera reports (``NavSensors.sense(track=True)``: only the faces around the last
sighting, only the rows that can hold the plate, without the floor and walls) against a full
four-face panorama of the same state, beside two full panoramas of the same state
(``noise_floor``: the pixel noise alone).

``--physics N``: the scripted approach and dock controllers on N episodes (seeds 3000..) of
each task at the tasks' physics rate (``NAV_PHYSICS_HZ``, 60 Hz) and at the tree's 120 Hz:
success, mean steps and final distance.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.sim.camera import OmniCamera
from hybrid_nav.tasks import make_env


def throughput(task: str, steps: int, seed: int, face_width: int | None = None) -> dict[str, float]:
    env = make_env(task)
    sensors = getattr(env, "sensors", None)
    if face_width is not None and sensors is not None:  # the omni faces at another width
        sensors.omni = OmniCamera(env.world.robot, sensors.omni.model, face_width)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    env.action_space.seed(seed)  # the same random actions every run
    for _ in range(5):  # warm-up
        env.step(env.action_space.sample())
    w0, c0 = time.perf_counter(), time.process_time()
    episode = 0
    for _ in range(steps):
        a = rng.uniform(-1.0, 1.0, size=env.action_space.shape).astype(np.float32)
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            episode += 1
            env.reset(seed=seed + episode)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    env.close()
    return {
        "steps": steps,
        "steps_per_s": round(steps / wall, 1),
        "steps_per_cpu_s": round(steps / max(cpu, 1e-9), 1),
    }


def dock_accuracy(states: int, seed: int) -> dict[str, float]:
    """Shipped dock sensing against full sensing on the same states (see module docstring)."""
    from hybrid_nav.sensing.sensors import NavSensors, dock_observation

    env = make_env("dock")
    full = NavSensors(env.world, forward_px=(160, 120))
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    both, only_full, only_low, d_bearing, d_obs = 0, 0, 0, [], []
    episode = 0
    for _ in range(states):
        a = rng.uniform(-1.0, 1.0, size=2).astype(np.float32)
        _, _, terminated, truncated, _ = env.step(a)
        low = env._percept
        ref = full.sense(forward=True)
        fl, fr = low.forward, ref.forward
        if fl.in_sight and fr.in_sight:
            both += 1
            d_bearing.append(abs(fl.bearing_deg - fr.bearing_deg))
        elif fr.in_sight:
            only_full += 1
        elif fl.in_sight:
            only_low += 1
        d_obs.append(np.abs(dock_observation(env.world, low) - dock_observation(env.world, ref)))
        if terminated or truncated:
            episode += 1
            env.reset(seed=seed + episode)
    env.close()
    d = np.array(d_obs)
    return {
        "states": states,
        "forward_seen_by_both": both,
        "seen_only_at_160x120": only_full,
        "seen_only_at_low_res": only_low,
        "bearing_abs_diff_deg_median": round(float(np.median(d_bearing)), 3) if d_bearing else None,
        "bearing_abs_diff_deg_p95": round(float(np.percentile(d_bearing, 95)), 3)
        if d_bearing
        else None,
        "obs_abs_diff_median": [round(float(x), 4) for x in np.median(d, axis=0)],
        "obs_abs_diff_p95": [round(float(x), 4) for x in np.percentile(d, 95, axis=0)],
    }


def approach_accuracy(states: int, seed: int) -> dict[str, object]:
    """Tracked omni sensing against the full panorama on the same states (module docstring)."""
    env = make_env("approach")
    sens = env.sensors
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    agree, seen_only_full, seen_only_tracked = 0, 0, 0
    d_track: list[list[float]] = []
    d_noise: list[list[float]] = []
    floor_agree = 0
    episode = 0

    def diff(a, b) -> list[float]:
        return [
            abs(a.bearing_deg - b.bearing_deg),
            abs(a.elevation_deg - b.elevation_deg),
            abs(a.range_m - b.range_m),
        ]

    for _ in range(states):
        a = rng.uniform(-1.0, 1.0, size=2).astype(np.float32)
        _, _, terminated, truncated, _ = env.step(a)
        tracked = env._percept.landmark
        full = sens.detector.detect(sens.omni.render().rgb)
        full2 = sens.detector.detect(sens.omni.render().rgb)
        if tracked.in_sight == full.in_sight:
            agree += 1
            if full.in_sight:
                d_track.append(diff(tracked, full))
        elif full.in_sight:
            seen_only_full += 1
        else:
            seen_only_tracked += 1
        if full.in_sight == full2.in_sight:
            floor_agree += 1
            if full.in_sight:
                d_noise.append(diff(full, full2))
        if terminated or truncated:
            episode += 1
            env.reset(seed=seed + episode)
    out: dict[str, object] = {
        "states": states,
        "in_sight_agree": agree,
        "seen_only_full": seen_only_full,
        "seen_only_tracked": seen_only_tracked,
        "tracked_renders": sens.tracked_renders,
        "full_renders": sens.full_renders,
        "noise_floor_in_sight_agree": floor_agree,
    }
    for name, d in (("tracked_vs_full", d_track), ("noise_floor", d_noise)):
        arr = np.array(d) if d else np.zeros((1, 3))
        for q, label in ((50, "median"), (95, "p95")):
            v = np.nanpercentile(arr, q, axis=0)
            out[f"{name}_{label}"] = {
                "bearing_deg": round(float(v[0]), 3),
                "elevation_deg": round(float(v[1]), 3),
                "range_m": round(float(v[2]), 3),
            }
    env.close()
    return out


def physics_accuracy(episodes: int, seed: int = 3000) -> dict[str, object]:
    """The scripted controllers at the tasks' physics rate and at the tree's (docstring)."""
    from hybrid_nav.controllers.base import make_controller
    from hybrid_nav.runner.evaluate import run_episode
    from hybrid_nav.sim.world import WorldConfig
    from hybrid_nav.tasks.navigation import NAV_PHYSICS_HZ

    out: dict[str, object] = {}
    for task in ("approach", "dock"):
        for hz in (NAV_PHYSICS_HZ, WorldConfig().physics_hz):
            env = make_env(task, physics_hz=hz)
            ctrl = make_controller(task, "scripted")
            succ, steps, dist = [], [], []
            for ep in range(episodes):
                info, n = run_episode(env, ctrl, seed + ep)
                succ.append(bool(info["is_success"]))
                steps.append(n)
                dist.append(float(info["distance_m"]))
            env.close()
            out[f"{task}_{int(hz)}hz"] = {
                "success": float(np.mean(succ)),
                "mean_steps": round(float(np.mean(steps)), 1),
                "mean_final_distance_m": round(float(np.mean(dist)), 4),
            }
    return out


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--envs", nargs="+", default=["approach", "dock", "reach", "grasp"])
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--face-width",
        type=int,
        default=None,
        help="omni panorama face width (px; default: the shipped one)",
    )
    ap.add_argument(
        "--accuracy",
        type=int,
        default=0,
        help="also compare Dock-v0 and Approach-v0 sensing on this many states",
    )
    ap.add_argument(
        "--physics",
        type=int,
        default=0,
        help="also run the scripted controllers at both physics rates, N episodes",
    )
    args = ap.parse_args(argv)
    out: dict[str, object] = {
        t: throughput(t, args.steps, args.seed, args.face_width) for t in args.envs
    }
    if args.accuracy:
        out["dock_sensing_accuracy"] = dock_accuracy(args.accuracy, args.seed)
        out["approach_tracking_accuracy"] = approach_accuracy(args.accuracy, args.seed)
    if args.physics:
        out["physics_rate"] = physics_accuracy(args.physics)
    emit(out, [args.seed], clock, argv=script_argv(__file__, argv))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
