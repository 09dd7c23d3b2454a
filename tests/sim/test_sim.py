"""The simulated world: driving and bumping, the arm, the 360-degree panorama, perception against
the segmentation ground truth, and reproducibility. Headless, seeded, fast."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from hybrid_nav.perception import NAMED_COLOURS
from hybrid_nav.runner.tools import angdiff, evaluate_perception, pixel_bearing
from hybrid_nav.scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from hybrid_nav.sensing.sensors import NavSensors
from hybrid_nav.sim.camera import ForwardCamera, OmniCamera
from hybrid_nav.sim.groundtruth import unoccluded_segmentation
from hybrid_nav.sim.world import World
from tests.helpers import ROOT

LECTURE = ROOT / "scenarios" / "lecture.yaml"


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    return load_scenario(LECTURE)


@pytest.fixture(scope="module")
def world(scenario: Scenario) -> Iterator[World]:
    # the planar base: its motion is exact, so these tests pin it down to the centimetre (the
    # wheeled base, which ramps and slips, is tested in test_honest.py)
    spec = scenario.world.model_copy(deep=True)
    spec.robot.base = "planar"
    # and no sensor noise: these tests check geometry (a 9 x 9 px plate at 2.4 m is at the edge
    # of what the outline test accepts with pixel noise; bench_perception measures noisy frames)
    spec.robot.noise.rays_m = spec.robot.noise.image = spec.robot.noise.odometry = 0.0
    with World(spec) as w:
        yield w


def drive_for(world: World, v: float, seconds: float, omega: float = 0.0) -> None:
    for _ in range(int(round(seconds / world.dt))):
        world.robot.drive(v, omega)
        world.step()


# ------------------------------------------------------------------------------ base
def test_base_drives_forward_when_commanded(world: World) -> None:
    robot = world.robot
    yaw = math.radians(30.0)
    robot.reset_pose(-1.5, -0.5, yaw)
    drive_for(world, 0.5, 2.0)
    x, y, yaw_after = robot.pose()
    dist = math.hypot(x + 1.5, y + 0.5)
    assert dist == pytest.approx(1.0, abs=0.05)
    assert math.degrees(math.atan2(y + 0.5, x + 1.5)) == pytest.approx(30.0, abs=1.0)
    assert angdiff(math.degrees(yaw_after), 30.0) < 1.0
    assert world.robot.bumper() == []
    robot.drive(0.0, 0.0)
    world.step(int(0.5 / world.dt))
    assert math.hypot(*robot.velocity()[:2]) < 0.01, "stops when commanded to"


def test_base_turns_in_place(world: World) -> None:
    robot = world.robot
    robot.reset_pose(-1.5, -0.5, 0.0)
    drive_for(world, 0.0, 1.0, omega=1.0)
    x, y, yaw = robot.pose()
    assert math.hypot(x + 1.5, y + 0.5) < 0.02
    assert math.degrees(yaw) == pytest.approx(math.degrees(1.0), abs=3.0)


@pytest.mark.parametrize("target", ["obstacle", "table"])
def test_base_stops_against_obstacle_and_bumper_reports_it(world: World, target: str) -> None:
    robot = world.robot
    half = robot.geometry.base_length / 2
    if target == "obstacle":
        body = world.bodies.obstacles[0]
        ob = world.spec.obstacles[0]
        face = ob.position[0] - ob.size[0] / 2
        y = ob.position[1]
    else:
        body = world.bodies.table
        face = world.table.x - world.table.depth / 2
        y = world.table.y
    robot.reset_pose(face - half - 0.6, y, 0.0)
    drive_for(world, 0.6, 3.0)  # would travel 1.8 m if nothing were in the way
    x, _, _ = robot.pose()
    assert x == pytest.approx(face - half, abs=0.03), "stopped at the face, not through it"
    assert body in robot.bumper()
    assert math.hypot(*robot.velocity()[:2]) < 0.05


def test_range_rays_see_the_obstacle_ahead(world: World) -> None:
    robot = world.robot
    ob = world.spec.obstacles[0]
    face = ob.position[0] - ob.size[0] / 2
    robot.reset_pose(face - robot.geometry.base_length / 2 - 0.8, ob.position[1], 0.0)
    r = robot.ranges()
    ahead = float(r.distances[np.flatnonzero(r.bearings_deg == 0.0)[0]])
    assert ahead == pytest.approx(0.8, abs=0.03)


# ------------------------------------------------------------------------------ arm
def test_arm_reaches_commanded_joint_pose(world: World) -> None:
    robot = world.robot
    robot.reset_pose(-1.5, -1.0, 0.0)
    q = np.array([0.4, -0.4, 0.3, -2.1, 0.2, 1.9, 0.3])
    assert np.all(q > robot.arm_lower) and np.all(q < robot.arm_upper)
    robot.set_arm_targets(q)
    world.step(int(2.0 / world.dt))
    assert np.max(np.abs(robot.arm_q() - q)) < 0.02
    x, y, _ = robot.pose()
    assert math.hypot(x + 1.5, y + 1.0) < 0.01, "moving the arm does not move the base"


# ------------------------------------------------------------------------------ panorama
@pytest.mark.parametrize("expected", [180.0, 90.0, 0.0, -90.0, -135.0])
def test_panorama_covers_360_degrees(world: World, expected: float) -> None:
    """The landmark seen by the detector and in the segmentation at its true bearing, behind too."""
    sensors = NavSensors(world)
    robot = world.robot
    lm = world.landmark_centre
    x, y = 0.0, -0.3
    yaw = 0.0
    for _ in range(6):  # the mast is behind the base centre: the camera moves as the base turns
        robot.reset_pose(x, y, yaw)
        cam, _ = robot.link_pose(robot.omni_link)
        yaw = math.atan2(lm[1] - cam[1], lm[0] - cam[0]) - math.radians(expected)
    truth, dist = world.landmark_bearing()
    assert angdiff(truth, expected) < 0.5 and dist > 1.5
    frame = sensors.omni.render(segmentation=True)
    assert frame.rgb.shape == (64, 256, 3)
    seg_bearing = pixel_bearing(frame.segmentation, world.bodies.landmark, sensors.omni.model)
    assert seg_bearing is not None and angdiff(seg_bearing, expected) < 2.0
    obs = sensors.detector.detect(frame.rgb)
    assert obs.in_sight
    assert angdiff(obs.bearing_deg, expected) < 2.0
    if expected == 180.0:  # straddles the seam: one blob, both image borders
        cols = np.flatnonzero((frame.segmentation == world.bodies.landmark).any(axis=0))
        assert cols.min() == 0 and cols.max() == frame.rgb.shape[1] - 1
        assert obs.range_m == pytest.approx(dist, rel=0.2)


def test_unoccluded_ground_truth_restores_colours(world: World) -> None:
    from hybrid_nav.sim.sensors import NO_NOISE

    sensors = NavSensors(world)
    world.robot.reset_pose(0.0, -1.0, 0.0)
    noise = world.robot.sensors.noise
    world.robot.sensors.reseed(np.random.default_rng(0), NO_NOISE)  # compare images exactly
    try:
        before = sensors.omni.render(segmentation=True)
        alone = unoccluded_segmentation(world, sensors.omni, world.bodies.landmark)
        after = sensors.omni.render(segmentation=True)
    finally:
        world.robot.sensors.reseed(np.random.default_rng(0), noise)
    assert set(np.unique(alone)) <= {-1, world.bodies.landmark}
    assert (
        (alone == world.bodies.landmark).sum()
        >= (before.segmentation == world.bodies.landmark).sum()
        > 0
    )
    assert np.array_equal(before.rgb, after.rgb)
    assert np.array_equal(before.segmentation, after.segmentation)


# ------------------------------------------------------------------------------ perception
def random_scene(rng: np.random.Generator) -> Scenario:
    """A random valid scene: table anywhere, landmark of some colour, distractors of the others."""
    names = list(NAMED_COLOURS)
    for _ in range(200):
        colour = names[int(rng.integers(len(names)))]
        others = [c for c in names if c != colour]
        data = {
            "name": "random",
            "world": {
                "table": {
                    "position": [float(v) for v in rng.uniform(-2.2, 2.2, 2)],
                    "yaw_deg": float(rng.uniform(-180, 180)),
                },
                "landmark": {"colour": colour},
                "obstacles": [
                    {"position": [float(v) for v in rng.uniform(-2.5, 2.5, 2)]} for _ in range(2)
                ],
                "distractors": [
                    {
                        "position": [float(v) for v in rng.uniform(-2.6, 2.6, 2)],
                        "colour": others[int(rng.integers(len(others)))],
                    }
                    for _ in range(4)
                ],
            },
        }
        try:
            return parse_scenario(data, "random")
        except ScenarioError:
            continue
    raise AssertionError("no valid random scene in 200 tries")


@pytest.mark.slow
def test_perception_precision_recall_on_random_scenes_with_distractors() -> None:
    rng = np.random.default_rng(7)
    subset, all_det, confused = [], 0, 0
    for _ in range(3):
        spec = random_scene(rng)
        with World(spec.world) as w:
            _, records, _ = evaluate_perception(w, NavSensors(w), rng, 20)
        subset += [r for r in records if r.in_subset]
        all_det += sum(r.detected for r in records)
        # a distractor taken for the landmark: a detection far from the landmark's direction
        confused += sum(
            r.detected and abs((r.bearing_deg - r.centre_bearing_deg + 180) % 360 - 180) > 10
            for r in records
        )
    assert len(subset) >= 5, "enough samples with the landmark in range and visible"
    det = [r for r in subset if r.detected]
    tp = sum(r.true_positive for r in subset)
    positives = sum(r.truth_in_sight for r in subset)
    assert tp / max(len(det), 1) >= 0.95
    assert tp / positives >= 0.9
    assert all_det > 0 and confused == 0, "distractors are never taken for the landmark"
    errs = [r.bearing_error_deg for r in subset if r.true_positive]
    assert float(np.median(errs)) < 2.0


def test_perception_in_lecture_scene(world: World) -> None:
    summary, records, _ = evaluate_perception(
        world, NavSensors(world), np.random.default_rng(3), 40
    )
    assert summary["subset_samples"] >= 8
    assert summary["precision"] >= 0.95 and summary["recall"] >= 0.9
    assert summary["precision_all"] >= 0.95
    assert summary["median_bearing_error_deg"] < 2.0
    assert len(records) == 40


# ------------------------------------------------------------------------------ reproducibility
def test_same_seed_gives_same_images(scenario: Scenario) -> None:
    frames = []
    for _ in range(2):
        with World(scenario.world) as w:
            w.reset_robot(np.random.default_rng(11))
            drive_for(w, 0.4, 0.5, omega=0.3)
            omni = OmniCamera(w.robot).render(segmentation=True)
            fwd = ForwardCamera(w.robot).render()
            frames.append((w.robot.pose(), omni, fwd))
    (pose_a, omni_a, fwd_a), (pose_b, omni_b, fwd_b) = frames
    assert pose_a == pose_b
    assert omni_a.rgb.tobytes() == omni_b.rgb.tobytes()
    assert np.array_equal(omni_a.segmentation, omni_b.segmentation)
    assert fwd_a.rgb.tobytes() == fwd_b.rgb.tobytes()


def test_random_poses_follow_the_seed(world: World) -> None:
    a = [world.random_robot_pose(np.random.default_rng(5)) for _ in range(2)]
    assert a[0] == a[1]
    assert not world.robot_in_collision(0.05)


def test_wall_posters_are_seeded_visual_only_and_clear_of_the_landmark() -> None:
    """arena.posters and arena.rugs: the same seed gives the same posters; the range rays pass
    through them (paper on the wall, rugs on the floor); the camera sees them; the landmark
    detector never takes one for the (red) landmark."""
    from hybrid_nav.perception.colours import rgb_to_hsv_target
    from hybrid_nav.scenario import WorldSpec
    from hybrid_nav.sim.world import POSTER_HUE_CLEARANCE, poster_layout, rug_layout

    bare = WorldSpec(arena={"wall_height": 1.2})
    spec = WorldSpec(
        arena={
            "wall_height": 1.2,
            "posters": {"count": 40, "seed": 5},
            "rugs": {"count": 10, "seed": 1},
        }
    )
    layout = poster_layout(spec)
    assert len(layout) == 40 and layout == poster_layout(spec)
    assert layout != poster_layout(WorldSpec(arena={"posters": {"count": 40, "seed": 6}}))
    rugs = rug_layout(spec)
    assert len(rugs) == 10 and all(
        abs(c[0]) <= 3 and abs(c[1]) <= 3 and c[2] < 0.01 for c, _, _ in rugs
    )
    for _, _, rgb in layout + rugs:
        gap = abs(rgb_to_hsv_target(rgb)[0] - rgb_to_hsv_target(NAMED_COLOURS["red"])[0])
        assert min(gap, 180 - gap) >= POSTER_HUE_CLEARANCE - 1e-6
    pictures, rays = [], []
    for s in (bare, spec):
        with World(s) as w:
            w.robot.reset_pose(0.0, -2.0, -math.pi / 2)  # facing the south wall, 1 m off
            w.step(2)
            rays.append(w.robot.ranges().distances)
            pictures.append(ForwardCamera(w.robot, 160, 120).render().rgb.astype(float))
            assert len(w.bodies.posters) == (50 if s is spec else 0)
    assert np.allclose(rays[0], rays[1], atol=0.03)  # noise only: the rays do not see paper
    assert np.abs(pictures[0] - pictures[1]).mean() > 5.0  # the camera does
    with World(spec) as w:
        sensors = NavSensors(w)
        seen = 0
        for k in range(8):  # a full turn at the arena's centre: only the real landmark
            w.robot.reset_pose(-1.0, -1.0, k * math.pi / 4)
            w.step(2)
            lm = sensors.sense().landmark
            if lm.in_sight:
                seen += 1
                true = math.degrees(
                    math.atan2(w.landmark_centre[1] + 1.0, w.landmark_centre[0] + 1.0)
                )
                assert angdiff(lm.bearing_deg, true - 45.0 * k) < 10.0
        assert seen > 0
