"""``hybrid-nav show`` and ``hybrid-nav perceive``: look at a scenario and measure perception.

``show SCENARIO --out DIR [--seed S]`` builds the world, puts the robot where the scenario says
(a random start drawn with ``S``, default the scenario's seed) and writes ``top.png`` (top-down
view of the arena), ``omni.png`` (the panorama, enlarged x3, with the detected outline) and
``forward.png``.

``perceive SCENARIO --samples N --seed S --out DIR`` places the robot at N random collision-free
poses, renders the panorama, runs the landmark detector and compares it with the ground truth of
the segmentation mask:

* the landmark is *in sight* when any of its pixels is in the segmentation;
* its *visible fraction* is its pixel count over the count when every other body is hidden
  (:func:`hybrid_nav.sim.groundtruth.unoccluded_segmentation`): occlusion by the hood, the table,
  obstacles and distractors all count;
* the *evaluation subset* is the samples with the landmark within 4 m (horizontal distance from
  the omni camera to the landmark's centre) and at least half visible;
* a detection is a true positive when the landmark is in sight and the bearing error is below
  10 degrees; otherwise it is a false positive. Precision = TP / detections, recall = TP / samples
  with the landmark in sight;
* the bearing error is measured against the circular mean bearing of the landmark's visible
  pixels (what a perfect detector could report); ``*_centre`` figures compare with the bearing of
  the landmark's geometric centre instead. Error statistics are over the detections made while
  the landmark was in sight (a figure with nothing to count is ``null``);
* over the frames where the landmark is absent (not one pixel of it in the segmentation)
  every detection is a false positive: ``absent_samples``, ``absent_detections`` and
  ``absent_correct_rejection`` (the fraction of those frames with no detection).

``DIR/perception.json`` holds the figures for the subset (``precision``, ``recall``,
``median_bearing_error_deg``, ``p95_bearing_error_deg``), the same over all samples (suffix
``_all``), mean render / detection times per frame and the worst cases; PNGs show a few
panoramas with the detected outline, the threshold mask and the Canny edge image.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hybrid_nav.runner import argtypes

EVAL_RANGE_M = 4.0
MIN_VISIBLE_FRACTION = 0.5
TP_BEARING_DEG = 10.0
UPSCALE = 3


def add_parsers(sub: argparse._SubParsersAction) -> None:
    show = sub.add_parser(
        "show",
        help="write top.png, omni.png and forward.png of a scenario",
        description="Render a scenario: top-down view, panorama with the "
        "detected landmark outline, forward camera.",
    )
    show.add_argument("scenario", metavar="SCENARIO", help="scenario YAML file")
    show.add_argument("--out", required=True, metavar="DIR", help="output folder")
    show.add_argument(
        "--seed",
        type=argtypes.seed,
        default=None,
        help="seed for a random robot start (default: the scenario's seed)",
    )
    show.set_defaults(func=cmd_show)

    perceive = sub.add_parser(
        "perceive",
        help="measure landmark perception at random poses",
        description="Render the panorama at N random collision-free "
        "poses, detect the landmark and compare with the segmentation "
        "ground truth; writes DIR/perception.json and example PNGs.",
    )
    perceive.add_argument("scenario", metavar="SCENARIO", help="scenario YAML file")
    perceive.add_argument(
        "--samples",
        type=argtypes.positive,
        default=200,
        metavar="N",
        help="number of random poses (default 200)",
    )
    perceive.add_argument(
        "--seed",
        type=argtypes.seed,
        default=None,
        help="seed of the pose sampler (default: the scenario's seed)",
    )
    perceive.add_argument("--out", required=True, metavar="DIR", help="output folder")
    perceive.add_argument(
        "--examples",
        type=argtypes.non_negative,
        default=4,
        metavar="K",
        help="number of example panoramas to write (default 4)",
    )
    perceive.add_argument("--quiet", action="store_true", help="no progress bar")
    perceive.add_argument(
        "--no-progress", dest="quiet", action="store_true", help=argparse.SUPPRESS
    )  # deprecated alias of --quiet
    perceive.set_defaults(func=cmd_perceive)


# ------------------------------------------------------------------------------------ helpers
def _usage(msg: str) -> Exception:
    from hybrid_nav.errors import UsageError

    return UsageError(msg)


def _out_dir(path: str) -> Path:
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise _usage(f"--out {path}: exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _usage(f"--out {path}: cannot create folder ({exc.strerror})") from None
    return out


def enlarge(img: np.ndarray, factor: int = UPSCALE) -> np.ndarray:
    """Nearest-neighbour enlargement (pixels stay visible as pixels)."""
    return np.repeat(np.repeat(img, factor, axis=0), factor, axis=1)


def angdiff(a: float, b: float) -> float:
    """Absolute difference of two angles in degrees, in ``[0, 180]``."""
    return abs((a - b + 180.0) % 360.0 - 180.0)


def pixel_bearing(segmentation: np.ndarray, body: int, model: Any) -> float | None:
    """Circular mean bearing (deg) of ``body``'s pixels in a panorama segmentation."""
    counts = (segmentation == body).sum(axis=0)
    if not counts.any():
        return None
    cols = np.radians([model.bearing_of_column(u) for u in range(segmentation.shape[1])])
    s, c = float((counts * np.sin(cols)).sum()), float((counts * np.cos(cols)).sum())
    return math.degrees(math.atan2(s, c))


# ------------------------------------------------------------------------------------ show
def cmd_show(args: argparse.Namespace) -> int:
    from hybrid_nav.fileio import atomic_write_png
    from hybrid_nav.scenario import load_scenario
    from hybrid_nav.sensing.sensors import NavSensors
    from hybrid_nav.sim.camera import render_top_view
    from hybrid_nav.sim.world import World

    scenario = load_scenario(args.scenario)
    out = _out_dir(args.out)
    seed = scenario.seed if args.seed is None else args.seed
    with World(scenario.world) as world:
        world.reset_robot(np.random.default_rng(seed))
        sensors = NavSensors(world)
        top = render_top_view(world.client, scenario.world.arena.size)
        pano = sensors.omni.render().rgb
        obs = sensors.detector.detect(pano)
        omni = enlarge(sensors.detector.draw(pano, obs))
        fwd = sensors.forward.render().rgb
        fobs = sensors.forward_detector.detect(fwd)
        forward = sensors.forward_detector.draw(fwd, fobs)
        pose = world.robot.pose()
    atomic_write_png(out / "top.png", top)
    atomic_write_png(out / "omni.png", omni)
    atomic_write_png(out / "forward.png", enlarge(forward, 2))
    seen = (
        f"landmark at bearing {obs.bearing_deg:.1f} deg, range {obs.range_m:.2f} m"
        if obs.in_sight
        else "landmark not in sight"
    )
    print(
        f"robot at x={pose[0]:.2f} y={pose[1]:.2f} yaw={math.degrees(pose[2]):.0f} deg; "
        f"{seen}; wrote {out}/top.png, omni.png, forward.png"
    )
    return 0


# ------------------------------------------------------------------------------------ perceive
@dataclass
class PerceptionSample:
    """One pose of a perception evaluation."""

    index: int
    pose: tuple[float, float, float]
    distance_m: float
    truth_in_sight: bool
    visible_px: int
    unoccluded_px: int
    visible_fraction: float
    truth_bearing_deg: float | None
    centre_bearing_deg: float
    detected: bool
    bearing_deg: float | None
    bearing_error_deg: float | None
    bearing_error_centre_deg: float | None
    true_positive: bool

    @property
    def in_subset(self) -> bool:
        return self.distance_m <= EVAL_RANGE_M and self.visible_fraction >= MIN_VISIBLE_FRACTION


def _figures(samples: list[PerceptionSample], suffix: str) -> dict[str, Any]:
    det = [s for s in samples if s.detected]
    tp = sum(s.true_positive for s in det)
    positives = sum(s.truth_in_sight for s in samples)
    errs = np.array([s.bearing_error_deg for s in det if s.bearing_error_deg is not None])
    errs_c = np.array(
        [s.bearing_error_centre_deg for s in det if s.bearing_error_centre_deg is not None]
    )

    def stat(a: np.ndarray, q: float) -> float | None:
        return round(float(np.percentile(a, q)), 3) if a.size else None

    return {
        f"samples{suffix}": len(samples),
        f"positives{suffix}": positives,
        f"detections{suffix}": len(det),
        f"true_positives{suffix}": tp,
        f"precision{suffix}": round(tp / len(det), 4) if det else None,
        f"recall{suffix}": round(tp / positives, 4) if positives else None,
        f"median_bearing_error_deg{suffix}": stat(errs, 50),
        f"p95_bearing_error_deg{suffix}": stat(errs, 95),
        f"max_bearing_error_deg{suffix}": stat(errs, 100),
        f"median_bearing_error_centre_deg{suffix}": stat(errs_c, 50),
        f"p95_bearing_error_centre_deg{suffix}": stat(errs_c, 95),
    }


@dataclass
class Example:
    sample: PerceptionSample
    rgb: np.ndarray
    segmentation: np.ndarray


def evaluate_perception(
    world: Any,
    sensors: Any,
    rng: np.random.Generator,
    samples: int,
    progress: bool = False,
    keep_examples: int = 0,
) -> tuple[dict[str, Any], list[PerceptionSample], list[Example]]:
    """Run the perception evaluation (see the module docstring) in an existing world.

    Returns the summary figures, the per-sample records and up to ``keep_examples`` frames with
    the landmark in the subset plus up to two failures (false positive or missed landmark).
    """
    from tqdm import tqdm

    from hybrid_nav.sim.groundtruth import unoccluded_segmentation

    omni, detector, model = sensors.omni, sensors.detector, sensors.omni.model
    landmark = world.bodies.landmark
    records: list[PerceptionSample] = []
    examples: list[Example] = []
    failures: list[Example] = []
    t_render = t_seg = t_detect = 0.0
    for i in tqdm(range(samples), desc="perceive", unit="pose", disable=not progress):
        pose = world.random_robot_pose(rng)
        t0 = time.perf_counter()
        frame = omni.render()
        t1 = time.perf_counter()
        obs = detector.detect(frame.rgb)
        t2 = time.perf_counter()
        seg = omni.render(segmentation=True).segmentation
        t3 = time.perf_counter()
        t_render += t1 - t0
        t_detect += t2 - t1
        t_seg += t3 - t2
        assert seg is not None
        visible = int((seg == landmark).sum())
        centre_bearing, dist = world.landmark_bearing()
        unocc = (
            int((unoccluded_segmentation(world, omni, landmark) == landmark).sum())
            if visible
            else 0
        )
        frac = visible / unocc if unocc else 0.0
        truth = pixel_bearing(seg, landmark, model) if visible else None
        err = angdiff(obs.bearing_deg, truth) if obs.in_sight and truth is not None else None
        err_c = angdiff(obs.bearing_deg, centre_bearing) if obs.in_sight and visible else None
        rec = PerceptionSample(
            index=i,
            pose=tuple(round(v, 4) for v in pose),
            distance_m=round(dist, 4),
            truth_in_sight=visible > 0,
            visible_px=visible,
            unoccluded_px=unocc,
            visible_fraction=round(min(frac, 1.0), 4),
            truth_bearing_deg=None if truth is None else round(truth, 3),
            centre_bearing_deg=round(centre_bearing, 3),
            detected=obs.in_sight,
            bearing_deg=round(obs.bearing_deg, 3) if obs.in_sight else None,
            bearing_error_deg=None if err is None else round(err, 3),
            bearing_error_centre_deg=None if err_c is None else round(err_c, 3),
            true_positive=bool(obs.in_sight and err is not None and err < TP_BEARING_DEG),
        )
        records.append(rec)
        failed = (rec.detected or rec.truth_in_sight) and not rec.true_positive
        if failed and len(failures) < 2:
            failures.append(Example(rec, frame.rgb, seg))
        elif rec.in_subset and not failed and len(examples) < keep_examples:
            examples.append(Example(rec, frame.rgb, seg))
    n = max(samples, 1)
    subset = [s for s in records if s.in_subset]
    summary: dict[str, Any] = {"samples": samples}
    summary.update({k: v for k, v in _figures(subset, "").items() if k != "samples"})
    summary["subset_samples"] = len(subset)
    summary.update(_figures(records, "_all"))
    absent = [r for r in records if not r.truth_in_sight]
    wrong = sum(r.detected for r in absent)
    summary.update(
        {  # frames without the landmark: every detection there is a false positive
            "absent_samples": len(absent),
            "absent_detections": wrong,
            "absent_correct_rejection": round(1 - wrong / len(absent), 4) if absent else None,
        }
    )
    summary.update(
        {
            "ms_render": round(1e3 * t_render / n, 3),
            "ms_render_segmentation": round(1e3 * t_seg / n, 3),
            "ms_detect": round(1e3 * t_detect / n, 3),
            "panorama": [model.width, model.height],
            "subset": {
                "max_distance_m": EVAL_RANGE_M,
                "min_visible_fraction": MIN_VISIBLE_FRACTION,
                "true_positive_bearing_deg": TP_BEARING_DEG,
            },
        }
    )
    return summary, records, examples + failures


def _worst(records: list[PerceptionSample], limit: int = 10) -> list[dict[str, Any]]:
    bad = [
        r
        for r in records
        if (r.detected and not r.true_positive) or (r.truth_in_sight and not r.detected)
    ]
    bad.sort(key=lambda r: (not r.in_subset, -(r.visible_px)))
    return [{**asdict(r), "in_subset": r.in_subset} for r in bad[:limit]]


def _write_example(out: Path, name: str, ex: Example, detector: Any) -> list[str]:
    from hybrid_nav.fileio import atomic_write_png

    stages = detector.detect_stages(ex.rgb)
    files = {
        f"{name}_outline.png": enlarge(detector.draw(ex.rgb, stages.observation)),
        f"{name}_mask.png": enlarge(stages.mask),
        f"{name}_edges.png": enlarge(stages.edges),
    }
    for fname, img in files.items():
        atomic_write_png(out / fname, img)
    return list(files)


def cmd_perceive(args: argparse.Namespace) -> int:
    from hybrid_nav.fileio import atomic_write_json
    from hybrid_nav.scenario import load_scenario
    from hybrid_nav.sensing.sensors import NavSensors
    from hybrid_nav.sim.world import World

    scenario = load_scenario(args.scenario)
    if args.samples < 1:
        raise _usage(f"--samples {args.samples}: expected at least 1")
    if args.examples < 0:
        raise _usage(f"--examples {args.examples}: expected 0 or more")
    out = _out_dir(args.out)
    seed = scenario.seed if args.seed is None else args.seed
    with World(scenario.world) as world:
        sensors = NavSensors(world)
        summary, records, examples = evaluate_perception(
            world,
            sensors,
            np.random.default_rng(seed),
            args.samples,
            progress=not args.quiet,
            keep_examples=args.examples,
        )
        images: list[str] = []
        for ex in examples:
            kind = "example" if ex.sample.true_positive else "failure"
            images += _write_example(out, f"{kind}_{ex.sample.index:04d}", ex, sensors.detector)
    summary = {
        "scenario": scenario.source,
        "seed": seed,
        **summary,
        "worst": _worst(records),
        "images": images,
    }
    atomic_write_json(out / "perception.json", summary)
    fmt = lambda v: "n/a" if v is None else f"{v:.3f}"  # noqa: E731
    print(
        f"{args.samples} samples ({summary['subset_samples']} within {EVAL_RANGE_M:g} m and "
        f"at least half visible): precision {fmt(summary['precision'])}, recall "
        f"{fmt(summary['recall'])}, median bearing error "
        f"{fmt(summary['median_bearing_error_deg'])} deg; all samples: precision "
        f"{fmt(summary['precision_all'])}, recall {fmt(summary['recall_all'])}; landmark "
        f"absent: {summary['absent_detections']} false detections in "
        f"{summary['absent_samples']} frames; "
        f"render {summary['ms_render']:.2f} ms + detect {summary['ms_detect']:.2f} ms per "
        f"frame; wrote {out / 'perception.json'}"
    )
    return 0
