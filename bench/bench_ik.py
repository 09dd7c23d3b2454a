"""IK benchmark: solve rate and time over random reachable panda poses.

Poses are FK of uniformly random joint configurations within limits; each query is solved
from scratch (q_seed=None). Prints only a JSON line on stdout.

    python bench/bench_ik.py --seed 0 --queries 1000
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pybullet_data

from hybrid_nav.planning.kinematics import ArmKinematics, ArmSpec, pose_error
from hybrid_nav.runner.results import Clock, emit, script_argv


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--queries", type=int, default=1000)
    default_urdf = Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"
    ap.add_argument("--urdf", default=str(default_urdf))
    ap.add_argument("--position-only", action="store_true")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    kin = ArmKinematics(ArmSpec(args.urdf))
    init_s = time.perf_counter() - t0
    rng = np.random.default_rng(args.seed)
    targets = [kin.fk(kin.random_q(rng)) for _ in range(args.queries)]
    for T in targets[:20]:  # warm-up (not timed)
        kin.ik(T, None, np.random.default_rng(0), position_only=args.position_only)

    times, ok, iters, restarts = [], 0, [], []
    for T in targets:
        t = time.perf_counter()
        r = kin.ik(T, None, rng, position_only=args.position_only)
        times.append(time.perf_counter() - t)
        if r.success:
            # independent check of the returned solution
            pe, re = pose_error(kin.fk(r.q), T)
            good = pe <= 1e-3 and (args.position_only or re <= 1e-2) and kin.within_limits(r.q)
            ok += int(good)
        iters.append(r.iterations)
        restarts.append(r.restarts)
    ms = np.asarray(times) * 1e3
    out = {
        "queries": args.queries,
        "ik_solve_rate": ok / args.queries,
        "median_ik_ms": round(float(np.median(ms)), 4),
        "p95_ik_ms": round(float(np.percentile(ms, 95)), 4),
        "mean_ik_ms": round(float(ms.mean()), 4),
        "max_ik_ms": round(float(ms.max()), 4),
        "median_iterations": float(np.median(iters)),
        "mean_restarts": round(float(np.mean(restarts)), 3),
        "seed": args.seed,
        "position_only": args.position_only,
        "init_ms": round(init_s * 1e3, 2),
    }
    emit(out, [args.seed], clock, argv=script_argv(__file__, argv), indent=None)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
