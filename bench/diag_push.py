"""Diagnose what limits the shipped sac_her Push policy's precision (issue #10 item 3).

Runs the greedy shipped (or given) policy on Push-v0 for ``--steps`` steps per episode and
records, every step, the true cube pose (oracle, for the diagnosis only), the pose in the
observation, whether the marker was seen, the finger and the action target. ``--cube-pose
oracle`` feeds the ground-truth cube pose (as the estimator would report it: position and yaw
mod 90 degrees) into the observation instead of ArUco: an ``*_oracle`` diagnostic, never a
controller. Prints one JSON object (success within 1 cm at step 50 and at ``--steps``, final
distance histogram, failure kinds) and writes the per-step arrays to ``--npz``.

    python bench/diag_push.py --episodes 60 --seed 777 --steps 100 --cube-pose aruco
    python bench/diag_push.py --episodes 60 --seed 777 --steps 100 --cube-pose oracle
"""

from __future__ import annotations

import argparse
import io
import math
import time

import numpy as np
from bench_sac_her import push_env_id

from hybrid_nav.fileio import atomic_write_bytes
from hybrid_nav.neural.checkpoint import load_checkpoint, shipped_checkpoint
from hybrid_nav.neural.sac_her import SacHer, SacHerConfig
from hybrid_nav.neural.train import episode_seed, obs_layout_of
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.tasks import make_env


def yaw_quat_mod90(quat_xyzw: np.ndarray) -> np.ndarray:
    """The cube's yaw, reduced mod 90 degrees, as the upright ArUco estimator reports it."""
    x, y, z, w = quat_xyzw
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    yaw = (yaw + math.pi / 4) % (math.pi / 2) - math.pi / 4
    return np.array([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)])


def cube_truth_base(env) -> tuple[np.ndarray, np.ndarray]:
    """Ground-truth cube position and (yaw mod 90) quaternion in the arm base frame."""
    import pybullet as p

    pos, quat = env.cube.pose_oracle()
    s = env.arm.sim
    R = s._base_R.T @ np.asarray(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
    from hybrid_nav.perception.aruco import quat_from_matrix

    return s.to_base(pos), yaw_quat_mod90(quat_from_matrix(R))


def failure_kinds(rec: dict[str, np.ndarray], goals: np.ndarray, T: int, cap: float) -> dict:
    """What the failures at step ``T`` look like (all distances in the table plane, mm)."""
    tr, ob, ee, tg = rec["truth"], rec["obs_cube"], rec["ee"], rec["target"]
    seen = rec["seen"][..., 0] > 0.5
    d_true = np.linalg.norm(tr[:, :, :2] - goals[:, None, :2], axis=2)
    d_obs = np.linalg.norm(ob[:, :, :2] - goals[:, None, :2], axis=2)
    fail = d_true[:, T] >= 0.01
    was_in = (d_true[:, 1 : T + 1] < 0.01).any(axis=1)
    exits = [
        (int(seen[i, t]), d_obs[i, t] < 0.01)
        for i in range(len(goals))
        for t in range(1, T)
        if d_true[i, t] < 0.01 <= d_true[i, t + 1]
    ]
    in_tol = d_obs[:, 1:T] < 0.01  # the policy sees the cube in tolerance at t
    finger_step = np.linalg.norm(np.diff(ee[:, 1 : T + 1], axis=1), axis=2)
    cube_step = np.linalg.norm(np.diff(tr[:, 1 : T + 1, :2], axis=1), axis=2)
    finger_cube = np.linalg.norm(ee[:, 1:T, :2] - tr[:, 1:T, :2], axis=2)
    touching = in_tol & (finger_cube < 0.03)
    target_gap = np.linalg.norm(tg[:, 1 : T + 1] - ee[:, 0:T], axis=2)
    s = seen[:, 1 : T + 1]
    near = np.linalg.norm(ee[:, 1 : T + 1, :2] - tr[:, 1 : T + 1, :2], axis=2) < 0.035
    err = np.linalg.norm(tr[:, 1 : T + 1] - ob[:, 1 : T + 1], axis=2)
    z = tr[:, 1 : T + 1, 2]

    def med(x: np.ndarray) -> float | None:
        return round(1e3 * float(np.median(x)), 1) if x.size else None

    return {
        "fails": int(fail.sum()),
        "fails_that_had_been_within_1cm": int((fail & was_in).sum()),
        "exits_from_tolerance": len(exits),
        "exits_while_obs_said_within_1cm": int(sum(o for _, o in exits)),
        "obs_success_true_fail_at_T": int((fail & (d_obs[:, T] < 0.01)).sum()),
        "obs_fail_true_success_at_T": int((~fail & (d_obs[:, T] >= 0.01)).sum()),
        "target_beyond_step_cap_fraction": round(float((target_gap > cap).mean()), 3),
        "target_from_finger_median_mm": med(target_gap),
        "finger_step_mm_when_obs_in_tolerance": med(finger_step[in_tol]),
        "finger_step_mm_otherwise": med(finger_step[~in_tol]),
        "cube_moved_1mm_when_in_tolerance_and_touching": (
            round(float((cube_step[touching] > 1e-3).mean()), 3) if touching.any() else None
        ),
        "cube_last10_motion_mm_fail": med(
            np.linalg.norm(tr[fail, T, :2] - tr[fail, T - 10, :2], axis=1)
        ),
        "cube_last10_motion_mm_success": med(
            np.linalg.norm(tr[~fail, T, :2] - tr[~fail, T - 10, :2], axis=1)
        ),
        "unseen_fraction_finger_within_35mm": round(float((~s[near]).mean()), 3)
        if near.any()
        else None,
        "unseen_fraction_otherwise": round(float((~s[~near]).mean()), 3),
        "held_pose_error_mm_median": med(err[~s]),
        "held_pose_error_mm_p95": (
            round(1e3 * float(np.percentile(err[~s], 95)), 1) if (~s).any() else None
        ),
        "seen_pose_error_mm_median": med(err[s]),
        "cube_pressed_into_table_steps": round(float((z < 0.155).mean()), 3),
        "episodes_cube_tipped_or_lifted": int((z > 0.163).any(axis=1).sum()),
    }


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=int, default=60)
    ap.add_argument("--seed", type=int, default=777)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--cube-pose", choices=("aruco", "oracle"), default="aruco")
    ap.add_argument("--checkpoint", default=None)
    ap.add_argument("--npz", default=None)
    ap.add_argument(
        "--env-id", default=None, help="default: Push-v1 for a 27-d checkpoint, else Push-v0"
    )
    ap.add_argument(
        "--max-ee-step",
        type=float,
        default=None,
        help="override the finger's Cartesian speed cap (m per step)",
    )
    args = ap.parse_args(argv)
    if args.steps < 50:
        ap.error("--steps: expected at least 50 (the episode's length is scored at step 50)")
    path = args.checkpoint or str(shipped_checkpoint("sac_her", "push"))
    env_id = args.env_id or push_env_id(path)
    env = make_env("push", env_id=env_id).unwrapped
    env.max_steps = args.steps
    if args.max_ee_step is not None:
        env.arm.max_ee_step = args.max_ee_step
    if args.cube_pose == "oracle":
        env._measure_cube = lambda: (*cube_truth_base(env), True)  # diagnostic oracle
    ck = load_checkpoint(path, learner="sac_her", phase="push", obs_layout=obs_layout_of(env))
    learner = SacHer(SacHerConfig(**ck.config), ck.obs_layout, np.random.default_rng(0))
    learner.load_state_dict(ck.weights)
    seeds = [episode_seed(args.seed, 3 * 10**6 + i) for i in range(args.episodes)]
    T, n = args.steps, len(seeds)
    rec = {
        k: np.full((n, T + 1, d), np.nan)
        for k, d in (
            ("truth", 3),
            ("obs_cube", 3),
            ("ee", 3),
            ("target", 3),
            ("waypoint", 3),
            ("seen", 1),
            ("yaw_true", 1),
        )
    }
    goals = np.zeros((n, 3))
    t0, c0 = time.perf_counter(), time.process_time()
    for i, s in enumerate(seeds):
        obs, info = env.reset(seed=s)
        goals[i] = env.goal

        def put(t, obs, seen, tgt, i=i):
            tr, tq = cube_truth_base(env)
            rec["truth"][i, t] = tr
            rec["yaw_true"][i, t] = 2 * math.atan2(tq[2], tq[3])
            rec["obs_cube"][i, t] = obs["observation"][7:10]
            rec["ee"][i, t] = obs["observation"][0:3]
            rec["seen"][i, t] = float(seen)
            if tgt is not None:
                rec["target"][i, t] = tgt
            if env.arm.waypoint is not None:
                rec["waypoint"][i, t] = env.arm.waypoint

        put(0, obs, info.get("marker_seen", True), None)
        for t in range(1, T + 1):
            a = learner.act(obs, explore=False)
            tgt = env.action_target(a)
            obs, _, term, trunc, info = env.step(a)
            put(t, obs, info["marker_seen"], tgt)
            if term or trunc:
                break
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    d_true = np.linalg.norm(rec["truth"][:, :, :2] - goals[None, :, :2].transpose(1, 0, 2), axis=2)
    d_obs = np.linalg.norm(rec["obs_cube"][:, :, :2] - goals[:, None, :2], axis=2)
    est_err = np.linalg.norm(rec["truth"] - rec["obs_cube"], axis=2)
    seen = rec["seen"][..., 0] > 0.5

    def summ(t: int) -> dict:
        d = d_true[:, t]
        return {
            "within_1cm": float(np.mean(d < 0.01)),
            "within_2cm": float(np.mean(d < 0.02)),
            "within_5cm": float(np.mean(d < 0.05)),
            "median_mm": 1e3 * float(np.median(d)),
            "obs_within_1cm": float(np.mean(d_obs[:, t] < 0.01)),
        }

    out = {
        "checkpoint": path,
        "cube_pose": args.cube_pose,
        "seed": args.seed,
        "env": env_id,
        "max_ee_step": env.arm.max_ee_step,
        "episodes": n,
        "steps": T,
        "cpu_s": round(cpu, 1),
        "wall_s": round(wall, 1),
        "at_50": summ(50),
        f"at_{T}": summ(T),
        "ever_within_1cm_by_50": float(np.mean((d_true[:, 1:51] < 0.01).any(axis=1))),
        "final_hist_mm_at_50": np.histogram(
            1e3 * d_true[:, 50], [0, 5, 10, 15, 20, 30, 50, 100, 300]
        )[0].tolist(),
        "marker_seen_fraction": float(seen[:, 1:].mean()),
        "est_err_seen_median_mm": 1e3 * float(np.median(est_err[:, 1:][seen[:, 1:]])),
        "est_err_all_median_mm": 1e3 * float(np.nanmedian(est_err[:, 1:])),
        "est_err_all_p95_mm": 1e3 * float(np.nanpercentile(est_err[:, 1:], 95)),
    }
    out["failures"] = failure_kinds(rec, goals, T=50, cap=float(env.arm.max_ee_step or 0.0))
    lag = 1e3 * np.linalg.norm(rec["waypoint"][:, 1:51] - rec["ee"][:, 1:51], axis=2)
    out["failures"]["waypoint_finger_lag_mm_median_p90_max"] = [
        round(float(np.nanmedian(lag)), 1),
        round(float(np.nanpercentile(lag, 90)), 1),
        round(float(np.nanmax(lag)), 1),
    ]
    if args.npz:
        buf = io.BytesIO()
        np.savez_compressed(buf, goals=goals, seeds=np.asarray(seeds), **rec)
        atomic_write_bytes(args.npz, buf.getvalue())
    env.close()
    emit(out, seeds, clock, argv=script_argv(__file__, argv), indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
