"""The landmark is accepted on its outline, not only its colour (issue 7 part 5): a distractor
of the landmark's own colour but another shape (sphere, cylinder, box on the floor) is
rejected, the plate in its hood is accepted, in real renders."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_nav.perception import DetectorConfig, LandmarkDetector
from hybrid_nav.scenario import parse_scenario
from hybrid_nav.sensing.sensors import NavSensors
from hybrid_nav.sim.world import World
from tests.helpers import ROOT


def scene(shape: str, size: list[float]) -> World:
    spec = parse_scenario(
        {
            "world": {
                "table": {"position": [2.0, 0.0]},
                "landmark": {"colour": "red"},
                "distractors": [
                    {"position": [0.0, 1.5], "colour": "red", "shape": shape, "size": size}
                ],
            }
        }
    )
    return World(spec.world)


def colour_only(det: LandmarkDetector) -> LandmarkDetector:
    cfg = DetectorConfig(**{**det.config.__dict__, "min_fill": 0.0, "edge_heights": False})
    return LandmarkDetector(cfg, det.camera)


@pytest.mark.parametrize(
    ("shape", "size"),
    [("sphere", [0.5, 0.5, 0.5]), ("cylinder", [0.4, 0.4, 0.6]), ("box", [0.4, 0.4, 0.5])],
)
def test_same_colour_other_shape_is_rejected_and_the_plate_accepted(shape, size):
    with scene(shape, size) as w:
        sensors = NavSensors(w)
        w.robot.reset_pose(0.0, 0.0, 0.0)  # the plate ahead (~2.5 m), the distractor at left
        rgb = sensors.omni.render().rgb
        plate_bearing, _ = w.landmark_bearing()
        # on colour alone the nearer, larger distractor wins ...
        naive = colour_only(sensors.detector).detect(rgb)
        assert naive.in_sight and naive.bearing_deg > 45
        # ... on the outline the plate does
        obs = sensors.detector.detect(rgb)
        assert obs.in_sight and abs(obs.bearing_deg - plate_bearing) < 2.0
        found = sensors.detector.detect_all(rgb)
        assert len(found) == 1  # the distractor is not plate-like at all
        # behind the table's hood only the distractor is in view: nothing is reported
        w.robot.reset_pose(2.5, 1.7, math.pi)
        assert not (sensors.omni.render(segmentation=True).segmentation == w.bodies.landmark).any()
        rgb = sensors.omni.render().rgb
        assert colour_only(sensors.detector).detect(rgb).in_sight
        assert not sensors.detector.detect(rgb).in_sight


def test_plate_accepted_from_many_poses():
    spec = parse_scenario({"world": {"landmark": {"colour": "green"}}})
    with World(spec.world) as w:
        sensors = NavSensors(w)
        rng = np.random.default_rng(11)
        seen = accepted = 0
        for _ in range(30):
            w.random_robot_pose(rng)
            rgb = sensors.omni.render().rgb
            naive = colour_only(sensors.detector).detect(rgb)
            if naive.in_sight and naive.pixels >= 6:
                seen += 1
                accepted += sensors.detector.detect(rgb).in_sight
        assert seen >= 8 and accepted == seen


def test_perceive_on_same_colour_shapes_reports_absent_frames(tmp_path):
    """``hybrid-nav perceive`` as a user runs it, on scenarios/shapes.yaml (a red sphere,
    cylinder and box beside the red plate): no false detection where the landmark is absent."""
    import json

    from hybrid_nav.cli import main

    shapes = ROOT / "scenarios" / "shapes.yaml"
    out = tmp_path / "perc"
    assert (
        main(
            [
                "perceive",
                str(shapes),
                "--samples",
                "12",
                "--seed",
                "3",
                "--out",
                str(out),
                "--no-progress",
                "--examples",
                "0",
            ]
        )
        == 0
    )
    data = json.loads((out / "perception.json").read_text())
    assert data["absent_samples"] + data["positives_all"] == 12
    assert data["absent_detections"] == 0 and data["absent_correct_rejection"] in (1.0, None)
    assert data["precision_all"] in (1.0, None)
