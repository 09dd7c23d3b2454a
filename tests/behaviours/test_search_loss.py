"""The wander search's localisation-loss detector on a synthetic room (numpy, seeded)."""

from __future__ import annotations

import math

import numpy as np

from hybrid_nav.behaviours.search_map import LossDetector, ScanJump, SearchMap

BEARINGS = np.radians(np.arange(-180, 180, 15.0))
MAX_RANGE = 4.0
BOX = (0.8, 1.6, -2.0, -0.6)  # x0, x1, y0, y1 of an obstacle in a 7 x 5 m room


def cast(
    x: float,
    y: float,
    yaw: float,
    rng: np.random.Generator,
    boxes: tuple[tuple[float, float, float, float], ...] = (BOX,),
) -> np.ndarray:
    """Range rays from the true pose in a room [-3.5, 3.5] x [-2.5, 2.5] with one box (or
    ``boxes``)."""
    out = np.full(len(BEARINGS), MAX_RANGE)
    for k, b in enumerate(BEARINGS):
        dx, dy = math.cos(yaw + b), math.sin(yaw + b)
        for d in np.arange(0.05, MAX_RANGE, 0.02):
            px, py = x + d * dx, y + d * dy
            if (
                abs(px) >= 3.5
                or abs(py) >= 2.5
                or any(b0 <= px <= b1 and c0 <= py <= c1 for b0, b1, c0, c1 in boxes)
            ):
                out[k] = d
                break
    return np.minimum(out + rng.normal(0.0, 0.02, len(out)), MAX_RANGE)


def mapped(rng: np.random.Generator) -> SearchMap:
    """A map built from readings along a short drive (odometry = truth)."""
    m = SearchMap()
    origins = np.zeros((len(BEARINGS), 2))
    for k in range(30):
        pose = (-2.0 + 0.1 * k, 0.5, 0.05 * k)
        m.update(pose, origins, BEARINGS, cast(*pose, rng), MAX_RANGE, 0.1 * k)
    return m


def fires(
    m: SearchMap,
    odom: list[tuple[float, float, float]],
    true: list[tuple[float, float, float]],
    rng: np.random.Generator,
) -> int:
    """How many times the detector calls the map lost over these readings."""
    det, origins, n = LossDetector(), np.zeros((len(BEARINGS), 2)), 0
    for k, (po, pt) in enumerate(zip(odom, true, strict=True)):
        d = cast(*pt, rng)
        if det.observe(*m.disagreement(po, origins, BEARINGS, d, MAX_RANGE)):
            n += 1
            m = SearchMap()  # relocalise by forgetting, as the wander search does
        if not det.holding:
            m.update(po, origins, BEARINGS, d, MAX_RANGE, 3.0 + 0.1 * k)
    return n


def test_consistent_readings_never_call_the_map_lost() -> None:
    rng = np.random.default_rng(0)
    m = mapped(rng)
    # driving on with a little odometry drift (2 cm and 0.5 degrees per reading)
    true = [(1.0 - 0.1 * k, 0.6 + 0.02 * k, 1.5 + 0.03 * k) for k in range(25)]
    odom = [
        (x + 0.02 * k, y - 0.01 * k, yaw + math.radians(0.5) * k)
        for k, (x, y, yaw) in enumerate(true)
    ]
    assert fires(m, odom, true, rng) == 0


def test_a_kidnap_is_caught_within_a_few_readings() -> None:
    rng = np.random.default_rng(1)
    m = mapped(rng)
    # odometry says the robot is near (0.9, 0.5); it was put down at (-2.5, -1.5), turned
    odom = [(0.9, 0.5, 1.5 + 0.1 * k) for k in range(8)]
    true = [(-2.5, -1.5, -0.4 + 0.1 * k) for k in range(8)]
    assert fires(m, odom, true, rng) >= 1
    # and the same readings from where odometry says it is agree with the map
    m2 = mapped(np.random.default_rng(1))
    assert fires(m2, odom, odom, rng) == 0


def test_scan_jump_catches_a_teleport_not_a_drive() -> None:
    rng = np.random.default_rng(2)
    jump, origins = ScanJump(), np.zeros((len(BEARINGS), 2))
    assert jump.disagreement((0.0, 0.0, 0.0), origins, BEARINGS, cast(0, 0, 0, rng), MAX_RANGE) == (
        0,
        0,
    )  # nothing to compare with yet
    # driving and turning at full speed for 0.1 s per reading, odometry a little off
    poses = [(-2.0 + 0.05 * k, 0.5 + 0.01 * k, 0.08 * k) for k in range(30)]
    seen = [
        jump.observe((x + 0.003 * k, y, yaw), origins, BEARINGS, cast(x, y, yaw, rng), MAX_RANGE)
        for k, (x, y, yaw) in enumerate(poses)
    ]
    assert not any(seen)
    # put down 2.5 m away, turned, while the odometry stands still
    x, y, yaw = poses[-1]
    assert jump.observe((x, y, yaw), origins, BEARINGS, cast(1.8, -1.4, yaw + 2.0, rng), MAX_RANGE)
    # and the next reading, from where it now is, agrees with that one
    assert not jump.observe(
        (x, y, yaw), origins, BEARINGS, cast(1.8, -1.4, yaw + 2.0, rng), MAX_RANGE
    )


def test_scan_jump_ignores_a_panel_put_in_the_way_but_not_a_teleport_beside_it() -> None:
    rng = np.random.default_rng(3)
    jump, origins = ScanJump(), np.zeros((len(BEARINGS), 2))
    # facing the box from 1.6 m, a 0.9 m wide panel appears 0.7 m ahead (the occlude fault)
    pose = (-0.4, -1.3, 0.0)
    panel = (0.28, 0.32, -1.75, -0.85)
    assert not jump.observe(pose, origins, BEARINGS, cast(*pose, rng), MAX_RANGE)
    assert (
        jump.disagreement(pose, origins, BEARINGS, cast(*pose, rng, (BOX, panel)), MAX_RANGE)[0]
        <= 1
    )
    assert not jump.observe(pose, origins, BEARINGS, cast(*pose, rng, (BOX, panel)), MAX_RANGE)
    assert not jump.observe(pose, origins, BEARINGS, cast(*pose, rng), MAX_RANGE)  # taken away
    # the same panel while the robot is put down elsewhere: still a jump
    assert jump.observe(pose, origins, BEARINGS, cast(2.0, 1.5, 2.5, rng, (BOX, panel)), MAX_RANGE)
