"""Perception benchmark in the lecture scene: render + detect cost, and the perceive figures.

1. Omnidirectional render (256x64, no segmentation) plus landmark detection per frame, over
   ``--frames`` random poses (target: at most 10 ms together).
2. The ``hybrid-nav perceive`` figures over ``--samples`` random poses (targets on the subset
   within 4 m and at least half visible: precision >= 0.98, recall >= 0.95, median bearing error
   <= 2 deg).

Prints only a JSON line on stdout.

    python bench/bench_perception.py --seed 0 --samples 200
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

from hybrid_nav.runner.tools import evaluate_perception  # noqa: E402
from hybrid_nav.scenario import load_scenario  # noqa: E402
from hybrid_nav.sim.camera import OmniCamera  # noqa: E402
from hybrid_nav.sim.world import World  # noqa: E402
from hybrid_nav.tasks.sensing import NavSensors  # noqa: E402

TARGETS = {"ms_render_detect": 10.0, "precision": 0.98, "recall": 0.95,
           "median_bearing_error_deg": 2.0}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "lecture.yaml"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--face-width", type=int, default=None,
                    help="omni face width in pixels (default: camera.OMNI_FACE_WIDTH)")
    args = ap.parse_args(argv)

    scenario = load_scenario(args.scenario)
    with World(scenario.world) as world:
        sensors = NavSensors(world)
        if args.face_width is not None:
            sensors.omni = OmniCamera(world.robot, sensors.omni.model, args.face_width)
        rng = np.random.default_rng(args.seed + 1000)
        poses = [world.random_robot_pose(rng) for _ in range(args.frames)]
        for pose in poses[:10]:  # warm-up
            world.robot.reset_pose(*pose)
            sensors.detector.detect(sensors.omni.render().rgb)
        render, detect, total, range_err = [], [], [], []
        for pose in poses:
            world.robot.reset_pose(*pose)
            t0 = time.perf_counter()
            rgb = sensors.omni.render().rgb
            t1 = time.perf_counter()
            obs = sensors.detector.detect(rgb)
            t2 = time.perf_counter()
            if obs.in_sight and np.isfinite(obs.range_m):
                _, true_range = world.landmark_bearing()
                range_err.append(abs(obs.range_m - true_range) / true_range)
            render.append(t1 - t0)
            detect.append(t2 - t1)
            total.append(t2 - t0)
        ms = lambda a, q=None: round(1e3 * (float(np.mean(a)) if q is None  # noqa: E731
                                            else float(np.percentile(a, q))), 3)
        cost = {
            "frames": args.frames,
            "panorama": [sensors.omni.model.width, sensors.omni.model.height],
            "faces": 4,
            "face_px": [sensors.omni.face_w, sensors.omni.face_h],
            "ms_render": ms(render),
            "ms_detect": ms(detect),
            "ms_render_detect": ms(total),
            "ms_render_detect_p95": ms(total, 95),
            # the range estimate (from the landmark's apparent height) over the frames that
            # detect it: relative error |estimate - truth| / truth
            "range_detected": len(range_err),
            "median_range_rel_error": round(float(np.median(range_err)), 4) if range_err
            else None,
            "p95_range_rel_error": round(float(np.percentile(range_err, 95)), 4) if range_err
            else None,
        }
        t0 = time.perf_counter()
        summary, _, _ = evaluate_perception(world, sensors, np.random.default_rng(args.seed),
                                            args.samples)
        perceive_s = time.perf_counter() - t0

    keys = ["samples", "subset_samples", "precision", "recall", "median_bearing_error_deg",
            "p95_bearing_error_deg", "median_bearing_error_centre_deg", "precision_all",
            "recall_all", "median_bearing_error_deg_all", "p95_bearing_error_deg_all",
            "ms_render", "ms_render_segmentation", "ms_detect"]
    perceive = {k: summary[k] for k in keys}
    perceive["wall_s"] = round(perceive_s, 2)
    met = {
        "ms_render_detect": cost["ms_render_detect"] <= TARGETS["ms_render_detect"],
        "precision": (summary["precision"] or 0.0) >= TARGETS["precision"],
        "recall": (summary["recall"] or 0.0) >= TARGETS["recall"],
        "median_bearing_error_deg": summary["median_bearing_error_deg"] is not None
        and summary["median_bearing_error_deg"] <= TARGETS["median_bearing_error_deg"],
    }
    out = {"bench": "perception", "scenario": os.path.relpath(args.scenario, ROOT),
           "seed": args.seed, "cpus": os.cpu_count(), "render_detect": cost,
           "perceive": perceive, "targets": TARGETS, "met": met, "all_met": all(met.values())}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
