"""Two frames of the perception sweep's sampled worlds (``bench/bench_perception.py --sweep``,
seed 500, a tuning seed), rendered without pixel noise, that the detector before issue 22's
support test got wrong (issue 22 item 1):

* a cyan plate 1 m away whose bottom edge a clutter cylinder on the table hides, the cylinder
  running to the panorama's bottom border, so that no table shows below the plate: missed;
* a blue cylinder of the landmark's colour on the floor 5.7 m away, seen above the table
  (the landmark's hood turned away): a band of floor lies between the two, yet it was taken
  for the plate standing on the table.
"""

from __future__ import annotations

import pytest

from hybrid_nav.scenario import parse_scenario
from hybrid_nav.sensing.sensors import NavSensors
from hybrid_nav.sim.world import World

pytestmark = pytest.mark.slow  # a PyBullet world each (about a second)

CYAN, BLUE = [0.1, 0.9, 0.9], [0.1, 0.1, 0.9]


def box(colour: list[float], xy: list[float], side: float, h: float, shape: str = "box") -> dict:
    return {"colour": colour, "shape": shape, "position": xy, "size": [side, side, h]}


HIDDEN_BOTTOM = {
    "arena": {"size": [5.29, 5.22]},
    "table": {"position": [1.26, 0.37], "yaw_deg": -14.2},
    "landmark": {"colour": "cyan"},
    "distractors": [
        box(CYAN, [1.66, -0.71], 0.436, 0.51),
        box(CYAN, [1.71, -1.71], 0.431, 0.63, "cylinder"),
        box(CYAN, [-1.4, -0.49], 0.43, 0.75),
        box([0.147, 0.1, 0.9], [0.12, 1.74], 0.292, 0.46),
        box([0.1, 0.302, 0.9], [0.0, -1.99], 0.425, 0.53),
        box([0.2, 0.9, 0.1], [1.15, -1.6], 0.399, 0.63, "cylinder"),
    ],
    "obstacles": [{"position": [-0.5, 1.03], "size": [0.25, 0.33, 0.62]}],
    "robot": {"noise": {"image": 0.0}},
    "can": {"offset": "random"},
    "clutter": [{"offset": [0.192, -0.115], "size": [0.097, 0.271, 0.157], "shape": "cylinder"}],
}
BEHIND_THE_TABLE = {
    "arena": {"size": [6.44, 7.81]},
    "table": {"position": [-0.6, 1.55], "yaw_deg": 85.8},
    "landmark": {"colour": "blue"},
    "distractors": [
        box(BLUE, [-0.45, -3.29], 0.418, 0.51),
        box(BLUE, [-2.44, 1.34], 0.401, 0.66, "cylinder"),
        box(BLUE, [1.53, -3.09], 0.386, 0.48, "sphere"),
        box([0.1, 0.782, 0.9], [1.68, 0.73], 0.33, 0.7, "cylinder"),
    ],
    "obstacles": [{"position": [-2.64, 2.93]}],
    "robot": {"noise": {"image": 0.0}},
    "can": {"offset": "random"},
    "clutter": [],
}


def look(world: dict, pose: tuple[float, float, float]) -> tuple[object, float, bool]:
    """The detection at ``pose``, the landmark's true bearing and whether it is in view."""
    with World(parse_scenario({"world": world}).world) as w:
        sensors = NavSensors(w)
        w.robot.reset_pose(*pose)
        obs = sensors.detector.detect(sensors.omni.render().rgb)
        seen = bool(
            (sensors.omni.render(segmentation=True).segmentation == w.bodies.landmark).any()
        )
        bearing, _ = w.landmark_bearing()
    return obs, bearing, seen


def test_a_plate_whose_bottom_edge_clutter_hides_is_found():
    obs, bearing, seen = look(HIDDEN_BOTTOM, (0.3217, 0.0938, -2.256))
    assert seen
    assert obs.in_sight and abs(obs.bearing_deg - bearing) < 3.0


def test_a_same_colour_cylinder_far_behind_the_table_is_not_the_plate():
    obs, _, seen = look(BEHIND_THE_TABLE, (-0.0156, 2.9037, -0.0587))
    assert not seen  # the hood is turned away: nothing to find
    assert not obs.in_sight
