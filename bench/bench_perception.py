"""Perception benchmark in the lecture scene: render + detect cost, and the perceive figures.

1. Omnidirectional render (256x64, no segmentation) plus landmark detection per frame, over
   ``--frames`` random poses (target: at most 10 ms together).
2. The ``hybrid-nav perceive`` figures over ``--samples`` random poses (targets on the subset
   within 4 m and at least half visible: precision >= 0.98, recall >= 0.95, median bearing error
   <= 2 deg).

3. With ``--worlds N``: the perceive figures pooled over N seeded varied worlds (any
   landmark colour; 2-4 distractors of the landmark's own colour but another shape (sphere,
   cylinder, box) and 1-3 of a near hue (orange / pink beside red, pink beside magenta, teal
   beside cyan and green, ...), 0-2 obstacles), ``--samples`` poses each; precision is also
   reported over the frames where the landmark is absent.

4. With ``--roi``: the omni camera renders as the tasks' tracked sensing does, all four faces
   but only the rows that can hold the plate and without the floor and arena walls
   (``NavSensors.roi_below_deg``, ``roi_hidden``): what that region of interest costs in
   recall, precision and bearing / range error (the ground-truth segmentation renders in
   full).

Prints only a JSON line on stdout.

    python bench/bench_perception.py --seed 0 --samples 200
    python bench/bench_perception.py --worlds 20 --samples 60 --seed 100
    python bench/bench_perception.py --seed 0 --samples 200 --roi
"""

from __future__ import annotations

import argparse
import colorsys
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

COLOURS = {"red": (0.9, 0.1, 0.1), "green": (0.1, 0.9, 0.1), "blue": (0.1, 0.1, 0.9),
           "yellow": (0.9, 0.9, 0.1), "magenta": (0.9, 0.1, 0.9), "cyan": (0.1, 0.9, 0.9)}
MIN_HUE_SEPARATION = 20.0
"""Near hues stay this many OpenCV hue units (0..180) from the landmark's: the detector's
``hue_tol`` (12) plus 8 for shading and anti-aliasing, as ``hybrid_nav.sim.sampling`` does."""


def near_hue(rng: np.random.Generator, rgb: tuple[float, float, float]) -> list[float]:
    """A saturated colour 20-34 hue units from ``rgb`` (orange beside red, teal beside cyan)."""
    h, s, v = colorsys.rgb_to_hsv(*rgb)
    step = (MIN_HUE_SEPARATION + float(rng.uniform(0.0, 14.0))) / 180.0
    hue = (h + float(rng.choice([-1.0, 1.0])) * step) % 1.0
    return [round(c, 3) for c in colorsys.hsv_to_rgb(hue, s, v)]


def varied_perception_world(rng: np.random.Generator) -> dict:
    """A seeded world for the perceive figures: same-colour other-shape distractors and near
    hues (module docstring, item 3)."""
    from hybrid_nav.scenario import ScenarioError, parse_scenario

    for _ in range(200):
        w, d = float(rng.uniform(5.0, 8.0)), float(rng.uniform(5.0, 8.0))
        name = str(rng.choice(list(COLOURS)))
        yaw = float(rng.uniform(-180, 180))
        table = (float(rng.uniform(-w / 2 + 1.3, w / 2 - 1.3)),
                 float(rng.uniform(-d / 2 + 1.3, d / 2 - 1.3)))
        things = []
        for _ in range(int(rng.integers(2, 5))):
            things.append({"colour": list(COLOURS[name]),
                           "shape": str(rng.choice(["sphere", "cylinder", "box"]))})
        for _ in range(int(rng.integers(1, 4))):
            things.append({"colour": near_hue(rng, COLOURS[name]),
                           "shape": str(rng.choice(["sphere", "cylinder", "box"]))})
        distractors = []
        for t in things:
            side = float(rng.uniform(0.25, 0.45))
            xy = [float(rng.uniform(-w / 2 + 0.5, w / 2 - 0.5)),
                  float(rng.uniform(-d / 2 + 0.5, d / 2 - 0.5))]
            if np.hypot(xy[0] - table[0], xy[1] - table[1]) < 1.0:
                continue
            distractors.append({**t, "position": [round(v, 2) for v in xy],
                                "size": [side, side, round(float(rng.uniform(0.3, 0.8)), 2)]})
        world = {"arena": {"size": [round(w, 2), round(d, 2)]},
                 "table": {"position": [round(v, 2) for v in table], "yaw_deg": round(yaw, 1)},
                 "landmark": {"colour": name}, "distractors": distractors,
                 "obstacles": [{"position": [round(float(rng.uniform(-w / 2 + 0.5, w / 2 - 0.5)),
                                                   2),
                                             round(float(rng.uniform(-d / 2 + 0.5, d / 2 - 0.5)),
                                                   2)]}
                               for _ in range(int(rng.integers(0, 3)))]}
        try:
            parse_scenario({"world": world})
        except ScenarioError:
            continue
        return world
    raise RuntimeError("could not sample a perception world")


def use_roi(sensors: NavSensors) -> None:
    """Make ``sensors.omni`` render as the tasks' tracked sensing (module docstring, 4)."""
    cam = sensors.omni
    plain = cam.render

    def render(segmentation: bool = False, faces: tuple[int, ...] | None = None,
               **_: object) -> object:
        if segmentation:
            return plain(segmentation=True, faces=faces)
        return plain(faces=faces, below_deg=sensors.roi_below_deg, hide=sensors.roi_hidden)

    cam.render = render


def varied_worlds(args: argparse.Namespace) -> dict:
    """Pooled perceive figures over ``args.worlds`` varied worlds (a JSON-ready dict)."""
    from hybrid_nav.runner.tools import _figures
    from hybrid_nav.scenario import parse_scenario

    records, absent, wrong, ms = [], 0, 0, []
    for i in range(args.worlds):
        rng = np.random.default_rng(np.random.SeedSequence([args.seed, i]))
        spec = parse_scenario({"world": varied_perception_world(rng)})
        with World(spec.world) as world:
            sensors = NavSensors(world)
            if args.roi:
                use_roi(sensors)
            summary, recs, _ = evaluate_perception(world, sensors, rng, args.samples)
        records += recs
        absent += summary["absent_samples"]
        wrong += summary["absent_detections"]
        ms.append(summary["ms_render"] + summary["ms_detect"])
    subset = [r for r in records if r.in_subset]
    figs = {k: v for k, v in _figures(subset, "").items() if k != "samples"}
    figs.update(_figures(records, "_all"))
    figs.update({"worlds": args.worlds, "samples_per_world": args.samples,
                 "subset_samples": len(subset), "absent_samples": absent,
                 "absent_detections": wrong,
                 "absent_correct_rejection": round(1 - wrong / absent, 4) if absent else None,
                 "ms_render_detect": round(float(np.mean(ms)), 3)})
    met = {"precision": (figs["precision"] or 0.0) >= TARGETS["precision"],
           "recall": (figs["recall"] or 0.0) >= TARGETS["recall"],
           "median_bearing_error_deg": figs["median_bearing_error_deg"] is not None
           and figs["median_bearing_error_deg"] <= TARGETS["median_bearing_error_deg"]}
    return {"bench": "perception_varied", "seed": args.seed, "tuned_on_seed": 0, "roi": args.roi,
            "perceive": figs, "targets": TARGETS, "met": met, "all_met": all(met.values())}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "lecture.yaml"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--face-width", type=int, default=None,
                    help="omni face width in pixels (default: camera.OMNI_FACE_WIDTH)")
    ap.add_argument("--worlds", type=int, default=0,
                    help="pool the perceive figures over N varied worlds instead")
    ap.add_argument("--roi", action="store_true",
                    help="render the omni camera as the tasks' tracked sensing does (rows, "
                    "no floor or walls)")
    args = ap.parse_args(argv)
    if args.worlds > 0:
        print(json.dumps(varied_worlds(args)))
        return 0

    scenario = load_scenario(args.scenario)
    with World(scenario.world) as world:
        sensors = NavSensors(world)
        if args.face_width is not None:
            sensors.omni = OmniCamera(world.robot, sensors.omni.model, args.face_width)
        if args.roi:
            use_roi(sensors)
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
    out = {"bench": "perception", "roi": args.roi,
           "scenario": os.path.relpath(args.scenario, ROOT),
           "seed": args.seed, "cpus": os.cpu_count(), "render_detect": cost,
           "perceive": perceive, "targets": TARGETS, "met": met, "all_met": all(met.values())}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
