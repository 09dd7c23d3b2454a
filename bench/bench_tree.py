"""Per-tick overhead of the lecture tree itself: no physics, no rendering.

The tree runs over a context whose senses are precomputed (so only the tree, the blackboard
and the behaviours' own logic are timed) in three regimes: wandering (no landmark), approaching
(landmark in sight, a constant controller) and docking. Prints one JSON line; the target is a
median under 0.5 ms a tick.

    python bench/bench_tree.py --ticks 5000
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import dataclass

import numpy as np
import py_trees

from hybrid_nav.behaviours import EpisodeContext, make, reset_blackboard
from hybrid_nav.perception import LandmarkObservation
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.sim.robot import RangeReading

TARGET_MS = 0.5


@dataclass
class _Percept:
    landmark: LandmarkObservation
    ranges: RangeReading
    bumper: list
    time: float
    forward: LandmarkObservation | None = None


class _Const:
    done = False
    failure = None

    def reset(self, context):
        pass

    def act(self, obs):
        return np.array([0.4, 0.1])


class BenchEpisode(EpisodeContext):
    def __init__(self, landmark: LandmarkObservation, gap: float) -> None:
        super().__init__(rng=np.random.default_rng(0))
        b = np.arange(-90.0, 91.0, 10.0)
        self.percept = _Percept(
            landmark, RangeReading(b, np.full(len(b), 1.5), 2.0), [], 0.0, landmark
        )
        self.t = 0.0
        self.gap = gap
        self.ctrl = _Const()
        self.obs = np.zeros(26, dtype=np.float32)

    @property
    def time(self) -> float:
        return self.t

    def sense(self, omni=True, forward=False):
        return self.percept

    def drive(self, v, omega):
        pass

    def controller(self, phase):
        return self.ctrl

    def control_context(self, controller=None):
        return None

    def approach_obs(self, percept):
        return self.obs

    def dock_obs(self, percept):
        return np.array([self.gap, 0.1, 0.0, 1.0, 0.0, 0.0], dtype=np.float32)

    def face(self, percept):
        return self.gap, 0.1, True

    def bumper_on_table(self, percept):
        return False

    def odometry(self):
        return (0.0, 0.0, 0.0)

    def staging_goal(self, percept, standoff):
        return (0.0, 0.0, 0.0)


def seen(bearing: float, range_m: float) -> LandmarkObservation:
    obs = LandmarkObservation.not_seen()
    obs.in_sight, obs.bearing_deg, obs.range_m, obs.pixels = True, bearing, range_m, 30
    return obs


def bench(name: str, ctx: BenchEpisode, ticks: int, warmup: int = 20) -> dict:
    reset_blackboard(ctx)
    tree = py_trees.trees.BehaviourTree(
        make(
            "lecture", approach_timeout_s=1e9, wander={"max_seconds": None}, dock={"timeout_s": 1e9}
        )
    )
    times = []
    for k in range(warmup + ticks):
        t0 = time.perf_counter()
        tree.tick()
        dt = time.perf_counter() - t0
        ctx.t += 0.1
        if k >= warmup:
            times.append(dt * 1e3)
    leaf = tree.root.tip().name
    times.sort()
    return {
        "regime": name,
        "leaf": leaf,
        "median_ms": round(statistics.median(times), 4),
        "p95_ms": round(times[int(0.95 * len(times))], 4),
        "mean_ms": round(statistics.fmean(times), 4),
    }


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--ticks", type=int, default=5000)
    args = ap.parse_args(argv)
    regimes = [
        bench("wander", BenchEpisode(LandmarkObservation.not_seen(), 2.0), args.ticks),
        bench("approach", BenchEpisode(seen(15.0, 4.0), 2.0), args.ticks),
        bench("dock", BenchEpisode(seen(0.0, 1.4), 0.3), args.ticks),
    ]
    worst = max(r["median_ms"] for r in regimes)
    emit(
        {
            "bench": "tree_tick_overhead",
            "py_trees": py_trees.version.__version__,
            "ticks": args.ticks,
            "regimes": regimes,
            "worst_median_ms": worst,
            "target_ms": TARGET_MS,
            "ok": worst < TARGET_MS,
        },
        None,
        clock,
        argv=script_argv(__file__, argv),
        indent=None,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
