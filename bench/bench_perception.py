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

5. With ``--sweep``: precision and recall (landmark within 4 m, at least half visible)
   against camera pixel noise (``--noise``, std in 8-bit levels, default 0 2 4 6 8) and against
   plate occlusion (the hidden fraction, 1 - the visible fraction of the ground truth, in bins
   0-10, 10-25, 25-50 %). Per noise level, ``--worlds`` varied worlds (item 3; world i from
   seed ``[--seed, i]``), most with clutter on the table in front of the plate (not with a
   blue landmark: :func:`occluded_world`) and some with an obstacle a metre or two in front of
   the table, ``--samples`` poses each, half drawn uniformly over the arena and half in front
   of the table (0.8-4 m from the plate, within 70 degrees of its normal), so the occlusion
   bins fill. The same seed gives the same worlds at every noise level. The detector was
   tuned on ``--seed`` 0, 3, 500 and 501 (``--tuned-on``); report on another (the figure
   file: ``--seed 3000``). Writes ``--json`` (``results/perception_noise.json``) and, with
   ``--png``, the curves (``--replot JSON``: the curves of an earlier run's JSON).

Prints only a JSON line on stdout.

    python bench/bench_perception.py --seed 0 --samples 200
    python bench/bench_perception.py --worlds 20 --samples 60 --seed 100
    python bench/bench_perception.py --seed 0 --samples 200 --roi
    python bench/bench_perception.py --sweep --worlds 16 --samples 30 --seed 3000 \
        --json results/perception_noise.json --png docs/img/perception_noise.png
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

from hybrid_nav.runner.tools import evaluate_perception
from hybrid_nav.scenario import load_scenario
from hybrid_nav.sensing.sensors import NavSensors
from hybrid_nav.sim.camera import OmniCamera
from hybrid_nav.sim.world import World

ROOT = Path(__file__).resolve().parents[1]

TARGETS = {
    "ms_render_detect": 10.0,
    "precision": 0.98,
    "recall": 0.95,
    "median_bearing_error_deg": 2.0,
}

COLOURS = {
    "red": (0.9, 0.1, 0.1),
    "green": (0.1, 0.9, 0.1),
    "blue": (0.1, 0.1, 0.9),
    "yellow": (0.9, 0.9, 0.1),
    "magenta": (0.9, 0.1, 0.9),
    "cyan": (0.1, 0.9, 0.9),
}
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
        table = (
            float(rng.uniform(-w / 2 + 1.3, w / 2 - 1.3)),
            float(rng.uniform(-d / 2 + 1.3, d / 2 - 1.3)),
        )
        things = []
        for _ in range(int(rng.integers(2, 5))):
            things.append(
                {
                    "colour": list(COLOURS[name]),
                    "shape": str(rng.choice(["sphere", "cylinder", "box"])),
                }
            )
        for _ in range(int(rng.integers(1, 4))):
            things.append(
                {
                    "colour": near_hue(rng, COLOURS[name]),
                    "shape": str(rng.choice(["sphere", "cylinder", "box"])),
                }
            )
        distractors = []
        for t in things:
            side = float(rng.uniform(0.25, 0.45))
            xy = [
                float(rng.uniform(-w / 2 + 0.5, w / 2 - 0.5)),
                float(rng.uniform(-d / 2 + 0.5, d / 2 - 0.5)),
            ]
            if np.hypot(xy[0] - table[0], xy[1] - table[1]) < 1.0:
                continue
            distractors.append(
                {
                    **t,
                    "position": [round(v, 2) for v in xy],
                    "size": [side, side, round(float(rng.uniform(0.3, 0.8)), 2)],
                }
            )
        world = {
            "arena": {"size": [round(w, 2), round(d, 2)]},
            "table": {"position": [round(v, 2) for v in table], "yaw_deg": round(yaw, 1)},
            "landmark": {"colour": name},
            "distractors": distractors,
            "obstacles": [
                {
                    "position": [
                        round(float(rng.uniform(-w / 2 + 0.5, w / 2 - 0.5)), 2),
                        round(float(rng.uniform(-d / 2 + 0.5, d / 2 - 0.5)), 2),
                    ]
                }
                for _ in range(int(rng.integers(0, 3)))
            ],
        }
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

    def render(
        segmentation: bool = False, faces: tuple[int, ...] | None = None, **_: object
    ) -> object:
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
    figs.update(
        {
            "worlds": args.worlds,
            "samples_per_world": args.samples,
            "subset_samples": len(subset),
            "absent_samples": absent,
            "absent_detections": wrong,
            "absent_correct_rejection": round(1 - wrong / absent, 4) if absent else None,
            "ms_render_detect": round(float(np.mean(ms)), 3),
        }
    )
    met = {
        "precision": (figs["precision"] or 0.0) >= TARGETS["precision"],
        "recall": (figs["recall"] or 0.0) >= TARGETS["recall"],
        "median_bearing_error_deg": figs["median_bearing_error_deg"] is not None
        and figs["median_bearing_error_deg"] <= TARGETS["median_bearing_error_deg"],
    }
    return {
        "bench": "perception_varied",
        "seed": args.seed,
        "tuned_on_seed": 0,
        "roi": args.roi,
        "perceive": figs,
        "targets": TARGETS,
        "met": met,
        "all_met": all(met.values()),
    }


OCCLUSION_BINS = ((0.0, 0.1), (0.1, 0.25), (0.25, 0.5))
"""Hidden-fraction bins of the sweep (the subset keeps at most half hidden)."""


def occluded_world(rng: np.random.Generator, noise: float) -> dict:
    """A varied world (:func:`varied_perception_world`) with pixel noise ``noise`` and, drawn
    from ``rng``: 1-3 clutter boxes or cylinders on the table in front of the plate (in 3
    worlds of 4) and an obstacle 0.9-1.8 m in front of the table (in 1 of 3).

    No clutter when the landmark is blue: the clutter's colour (``CLUTTER_RGBA``, hue 108) is
    12 hue units from blue's (120), inside the detector's hue window, so a box of it on the
    table is a plate look-alike in colour, shape and support; the worlds keep look-alikes
    ``MIN_HUE_SEPARATION`` away from the landmark's hue, as the sampler does."""
    from hybrid_nav.scenario import ScenarioError, parse_scenario

    base = varied_perception_world(rng)
    for _ in range(200):
        world = {**base, "robot": {"noise": {"image": float(noise)}}, "can": {"offset": "random"}}
        clutter = []
        if rng.uniform() < 0.75 and base["landmark"]["colour"] != "blue":
            for _ in range(int(rng.integers(1, 4))):
                clutter.append(
                    {
                        "offset": [
                            round(float(rng.uniform(0.05, 0.28)), 3),
                            round(float(rng.uniform(-0.22, 0.22)), 3),
                        ],
                        "size": [
                            round(float(rng.uniform(0.04, 0.12)), 3),
                            round(float(rng.uniform(0.04, 0.3)), 3),
                            round(float(rng.uniform(0.1, 0.36)), 3),
                        ],
                        "shape": str(rng.choice(["box", "cylinder"])),
                    }
                )
        world["clutter"] = clutter
        if rng.uniform() < 1 / 3:
            tx, ty = base["table"]["position"]
            yaw = np.radians(base["table"]["yaw_deg"])
            d = float(rng.uniform(0.9, 1.8)) + 0.3  # from the table's centre, past its front
            lat = float(rng.uniform(-0.5, 0.5))
            ox = tx - d * np.cos(yaw) - lat * np.sin(yaw)
            oy = ty - d * np.sin(yaw) + lat * np.cos(yaw)
            world["obstacles"] = [
                *base["obstacles"],
                {
                    "position": [round(float(ox), 2), round(float(oy), 2)],
                    "size": [
                        round(float(rng.uniform(0.2, 0.4)), 2),
                        round(float(rng.uniform(0.2, 0.5)), 2),
                        round(float(rng.uniform(0.4, 0.9)), 2),
                    ],
                },
            ]
        try:
            parse_scenario({"world": world})
        except ScenarioError:
            continue
        return world
    return {**base, "robot": {"noise": {"image": float(noise)}}}


class FrontPoses:
    """``world`` whose :meth:`random_robot_pose` alternates between a uniform arena pose and
    one in front of the table (0.8-4 m from the plate, within 70 degrees of the table's normal,
    collision-free), so that the evaluation subset and its occlusion bins fill."""

    def __init__(self, world: World) -> None:
        self._world = world
        self._n = 0

    def __getattr__(self, name: str) -> object:
        return getattr(self._world, name)

    def random_robot_pose(self, rng: np.random.Generator) -> tuple[float, float, float]:
        w = self._world
        self._n += 1
        if self._n % 2:
            return w.random_robot_pose(rng)
        t = w.table
        lx, _ = t.to_local(*w.landmark_centre[:2])
        for _ in range(200):
            r = float(rng.uniform(0.8, 4.0))
            a = float(rng.uniform(-np.radians(70), np.radians(70)))
            x, y = t.to_world(lx - r * np.cos(a), r * np.sin(a))
            half_w, half_d = w.spec.arena.size[0] / 2 - 0.3, w.spec.arena.size[1] / 2 - 0.3
            if abs(x) > half_w or abs(y) > half_d:
                continue
            yaw = float(rng.uniform(-np.pi, np.pi))
            w.robot.reset_pose(x, y, yaw)
            if not w.robot_in_collision(0.1):
                return x, y, yaw
        return w.random_robot_pose(rng)


def _pr(records: list) -> dict:
    """Precision, recall and their counts over ``records`` (the subset's samples)."""
    det = [r for r in records if r.detected]
    tp = sum(r.true_positive for r in det)
    pos = sum(r.truth_in_sight for r in records)
    return {
        "n": len(records),
        "positives": pos,
        "detections": len(det),
        "true_positives": tp,
        "precision": round(tp / len(det), 4) if det else None,
        "recall": round(tp / pos, 4) if pos else None,
    }


def sweep(args: argparse.Namespace) -> dict:
    """Precision / recall against pixel noise and plate occlusion (module docstring, 5)."""
    from hybrid_nav.scenario import parse_scenario

    by_noise, pooled, ms = {}, [], {}
    for noise in args.noise:
        records, absent, wrong, t_det = [], 0, 0, []
        for i in range(args.worlds):
            rng = np.random.default_rng(np.random.SeedSequence([args.seed, i]))
            spec = parse_scenario({"world": occluded_world(rng, noise)})
            with World(spec.world) as world:
                sensors = NavSensors(world)
                summary, recs, _ = evaluate_perception(
                    FrontPoses(world), sensors, rng, args.samples
                )
            records += recs
            absent += summary["absent_samples"]
            wrong += summary["absent_detections"]
            t_det.append(summary["ms_detect"])
        subset = [r for r in records if r.in_subset]
        pooled += [(noise, r) for r in subset]
        fig = _pr(subset)
        fig.update(
            {
                "absent_samples": absent,
                "absent_detections": wrong,
                "absent_correct_rejection": round(1 - wrong / absent, 4) if absent else None,
                "occlusion": {
                    f"{lo:g}-{hi:g}": _pr(
                        [
                            r
                            for r in subset
                            if lo <= 1 - r.visible_fraction < hi
                            or (hi == 0.5 and 1 - r.visible_fraction == hi)
                        ]
                    )
                    for lo, hi in OCCLUSION_BINS
                },
            }
        )
        by_noise[f"{noise:g}"] = fig
        ms[f"{noise:g}"] = round(float(np.mean(t_det)), 3)
    occ = {}
    for lo, hi in OCCLUSION_BINS:
        occ[f"{lo:g}-{hi:g}"] = _pr(
            [
                r
                for _, r in pooled
                if lo <= 1 - r.visible_fraction < hi or (hi == 0.5 and 1 - r.visible_fraction == hi)
            ]
        )
    targets = {"precision": TARGETS["precision"], "recall": TARGETS["recall"]}
    cells = [*by_noise.values(), *occ.values()]
    met = {k: all(c[k] is not None and c[k] >= v for c in cells) for k, v in targets.items()}
    met["no_empty_denominator"] = all(c["n"] > 0 and c["detections"] > 0 for c in cells)
    return {
        "bench": "perception_noise",
        "seed": args.seed,
        "tuned_on_seeds": args.tuned_on,
        "worlds_per_level": args.worlds,
        "samples_per_world": args.samples,
        "subset": "landmark within 4 m and at least half visible",
        "noise": by_noise,
        "occlusion_all_noise": occ,
        "ms_detect_per_frame": ms,
        "targets": targets,
        "met": met,
        "all_met": all(met.values()),
    }


def plot_sweep(result: dict, path: Path) -> None:
    """The sweep's curves: precision / recall against noise, and against occlusion."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hybrid_nav.fileio import save_figure_png

    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.4))
    noise = [float(k) for k in result["noise"]]
    for key, mark in (("precision", "o-"), ("recall", "s-")):
        a.plot(noise, [v[key] for v in result["noise"].values()], mark, label=key)
    a.plot(
        noise,
        [v["absent_correct_rejection"] for v in result["noise"].values()],
        "^:",
        color="grey",
        label="no landmark: none reported",
    )
    a.axhline(TARGETS["recall"], color="grey", lw=0.8, ls="--")
    a.set(
        xlabel="pixel noise std (8-bit levels)",
        ylabel="fraction",
        ylim=(0, 1.02),
        title="against camera noise",
    )
    bins = list(result["occlusion_all_noise"])
    for key, mark in (("precision", "o-"), ("recall", "s-")):
        b.plot(
            range(len(bins)),
            [v[key] for v in result["occlusion_all_noise"].values()],
            mark,
            label=key,
        )
    b.axhline(TARGETS["recall"], color="grey", lw=0.8, ls="--")
    b.set_xticks(
        range(len(bins)),
        [
            f"{k} %"
            for k in (
                f"{int(100 * float(x.split('-')[0]))}-{int(100 * float(x.split('-')[1]))}"
                for x in bins
            )
        ],
    )
    b.set(xlabel="plate hidden (all noise levels)", ylim=(0, 1.02), title="against occlusion")
    a.legend(loc="lower left")
    tuned = ", ".join(str(t) for t in result["tuned_on_seeds"])
    fig.suptitle(
        f"landmark within 4 m, at least half visible; worlds [{result['seed']}, "
        f"0-{result['worlds_per_level'] - 1}] x {result['samples_per_world']} poses "
        f"(tuned on seeds {tuned})",
        fontsize=9,
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure_png(fig, path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "lecture.yaml"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument(
        "--face-width",
        type=int,
        default=None,
        help="omni face width in pixels (default: camera.OMNI_FACE_WIDTH)",
    )
    ap.add_argument(
        "--worlds",
        type=int,
        default=0,
        help="pool the perceive figures over N varied worlds instead",
    )
    ap.add_argument(
        "--roi",
        action="store_true",
        help="render the omni camera as the tasks' tracked sensing does (rows, no floor or walls)",
    )
    ap.add_argument(
        "--sweep",
        action="store_true",
        help="precision / recall against pixel noise and plate occlusion",
    )
    ap.add_argument(
        "--noise",
        type=float,
        nargs="+",
        default=[0, 2, 4, 6, 8],
        help="--sweep: pixel noise std levels",
    )
    ap.add_argument(
        "--tuned-on",
        type=int,
        nargs="+",
        default=[0, 3, 500, 501],
        help="--sweep: the seeds the detector was tuned on (reported)",
    )
    ap.add_argument("--json", default=None, help="--sweep: also write the JSON here")
    ap.add_argument("--png", default=None, help="--sweep: also plot the curves here")
    ap.add_argument(
        "--replot",
        default=None,
        metavar="JSON",
        help="instead of running: plot an earlier --sweep JSON to --png",
    )
    args = ap.parse_args(argv)
    if args.replot:
        if not args.png:
            ap.error("--replot needs --png")
        plot_sweep(json.loads(Path(args.replot).read_text()), Path(args.png))
        return 0
    if args.sweep:
        args.worlds = args.worlds or 8
        result = sweep(args)
        if args.json:
            from hybrid_nav.fileio import atomic_write_json

            atomic_write_json(Path(args.json), result)
        if args.png:
            plot_sweep(result, Path(args.png))
        print(json.dumps(result))
        return 0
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

        def ms(a: list[float], q: float | None = None) -> float:
            """Milliseconds: the mean of ``a``, or its ``q``-th percentile."""
            return round(1e3 * (float(np.mean(a)) if q is None else float(np.percentile(a, q))), 3)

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
            "median_range_rel_error": round(float(np.median(range_err)), 4) if range_err else None,
            "p95_range_rel_error": round(float(np.percentile(range_err, 95)), 4)
            if range_err
            else None,
        }
        t0 = time.perf_counter()
        summary, _, _ = evaluate_perception(
            world, sensors, np.random.default_rng(args.seed), args.samples
        )
        perceive_s = time.perf_counter() - t0

    keys = [
        "samples",
        "subset_samples",
        "precision",
        "recall",
        "median_bearing_error_deg",
        "p95_bearing_error_deg",
        "median_bearing_error_centre_deg",
        "precision_all",
        "recall_all",
        "median_bearing_error_deg_all",
        "p95_bearing_error_deg_all",
        "ms_render",
        "ms_render_segmentation",
        "ms_detect",
    ]
    perceive = {k: summary[k] for k in keys}
    perceive["wall_s"] = round(perceive_s, 2)
    met = {
        "ms_render_detect": cost["ms_render_detect"] <= TARGETS["ms_render_detect"],
        "precision": (summary["precision"] or 0.0) >= TARGETS["precision"],
        "recall": (summary["recall"] or 0.0) >= TARGETS["recall"],
        "median_bearing_error_deg": summary["median_bearing_error_deg"] is not None
        and summary["median_bearing_error_deg"] <= TARGETS["median_bearing_error_deg"],
    }
    out = {
        "bench": "perception",
        "roi": args.roi,
        "scenario": os.path.relpath(args.scenario, ROOT),
        "seed": args.seed,
        "cpus": os.cpu_count(),
        "render_detect": cost,
        "perceive": perceive,
        "targets": TARGETS,
        "met": met,
        "all_met": all(met.values()),
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
