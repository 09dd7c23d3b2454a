"""The rejected-station memory (``hybrid_nav.behaviours.stations``) and the from-afar look-alike
test (``SimEpisode.plate_height_afar``): look-alikes once told apart stay hidden although the
odometry drifts, the real landmark behind one is kept, and a low plate is told apart before
docking while the table's is not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_nav.behaviours.stations import StationMemory
from hybrid_nav.runner.sim_episode import SimEpisode
from hybrid_nav.scenario import parse_scenario
from hybrid_nav.sim.world import World

CAM_Z = 1.0
DECOY_PLATE = 0.50  # plate centre on a 0.30 m decoy


def _elevation(height: float, dist: float) -> float:
    return -math.degrees(math.atan2(CAM_Z - height, dist))


def test_a_rejected_station_is_hidden_and_nothing_else():
    mem = StationMemory()
    mem.add((4.0, 0.0), DECOY_PLATE, turned=0.0, travel=0.0)
    el = _elevation(DECOY_PLATE, 4.0)
    assert mem.excludes((0.0, 0.0), 0.0, 0.0, 0.0, 0.0, el, CAM_Z)
    assert not mem.excludes((0.0, 0.0), 0.0, 30.0, 0.0, 0.0, el, CAM_Z)
    # seen from elsewhere, the same place is at another bearing
    assert mem.excludes((4.0, -3.0), 0.0, 90.0, 0.0, 0.0, _elevation(DECOY_PLATE, 3.0), CAM_Z)


def test_the_window_widens_with_the_odometry_turned_since():
    """The odometry's heading drifts with the angle turned (about 2 % on the diff-drive base):
    after a minute of wandering (two full turns) a remembered station 4 m away shows well off
    where the memory puts it (here 17 degrees); it stays hidden then, and not right after."""
    mem = StationMemory()
    mem.add((4.0, 0.0), DECOY_PLATE, turned=1.0, travel=2.0)
    el = _elevation(DECOY_PLATE, 4.0)
    assert not mem.excludes((0.0, 0.0), 0.0, 17.0, 1.0, 2.0, el, CAM_Z)
    assert mem.excludes((0.0, 0.0), 0.0, 17.0, 1.0 + 4 * math.pi, 3.0, el, CAM_Z)
    assert not mem.excludes((0.0, 0.0), 0.0, 30.0, 1.0 + 4 * math.pi, 3.0, el, CAM_Z)


def test_a_landmark_farther_in_the_same_direction_is_kept():
    """The range the elevation gives for a plate at the station's height places the sighting:
    the real table's plate 3 m behind a rejected decoy in line with it, or 1.5 m in front of
    it, is not hidden."""
    mem = StationMemory()
    mem.add((3.0, 0.0), DECOY_PLATE, turned=0.0, travel=0.0)
    assert not mem.excludes((0.0, 0.0), 0.0, 0.0, 0.0, 0.0, _elevation(0.65, 6.0), CAM_Z)
    assert not mem.excludes((0.0, 0.0), 0.0, 0.0, 0.0, 0.0, _elevation(0.65, 1.5), CAM_Z)
    assert mem.excludes((0.0, 0.0), 0.0, 0.0, 0.0, 0.0, _elevation(DECOY_PLATE, 3.0), CAM_Z)


def test_a_station_told_apart_again_is_re_anchored_not_piled_up():
    mem = StationMemory()
    mem.add((4.0, 0.0), DECOY_PLATE, turned=0.0, travel=0.0)
    v = mem.version
    st = mem.add((4.6, 0.5), DECOY_PLATE, turned=6.0, travel=10.0)  # drifted: the same one
    assert len(mem) == 1 and (st.x, st.y) == (4.6, 0.5) and st.turned == 6.0
    assert mem.version == v + 1
    mem.add((0.0, 4.0), DECOY_PLATE, turned=6.0, travel=10.0)  # another station
    assert len(mem) == 2


def test_from_afar_a_station_is_remembered_after_several_readings_at_one_place():
    mem = StationMemory()
    assert not mem.suspect((2.0, 0.0), 0.5, 0.0, 0.0)
    assert not mem.suspect((3.5, 2.0), 0.5, 0.0, 0.0)  # elsewhere: its own count
    assert not mem.suspect((2.1, 0.1), 0.5, 0.0, 0.0)
    assert not mem
    assert mem.suspect((2.0, -0.1), 0.5, 0.0, 0.0)
    assert len(mem) == 1 and mem.stations[0].how == "afar"
    assert math.hypot(mem.stations[0].x - 2.03, mem.stations[0].y) < 0.05


# ------------------------------------------------------------------------------ from afar
@pytest.fixture(scope="module")
def world():
    s = parse_scenario(
        {
            "world": {
                "arena": {"size": [9.0, 9.0]},
                "table": {"position": [2.0, 2.5], "yaw_deg": 0},
                "decoys": [
                    {
                        "position": [-2.0, -1.5],
                        "yaw_deg": 180,
                        "landmark": True,
                        "size": [0.6, 0.8, 0.3],
                    }
                ],
            },
            "controllers": {"approach": "scripted", "dock": "scripted", "grasp": "ik"},
        }
    )
    with World(s.world) as w:
        w.seed_sensors(np.random.default_rng(3))
        yield w


@pytest.mark.parametrize("station", ["table", "decoy"])
def test_a_low_plate_is_told_apart_from_afar_and_the_table_is_not(world, station):
    """The robot 1.4-2.2 m from a plate, facing it: the omni camera's elevation and the range
    rays put a look-alike's plate low, and after three readings the station is remembered
    and hidden; the table's plate, seen the same way, is never hidden."""
    ctx = SimEpisode(world, {"approach": "scripted"}, np.random.default_rng(0))
    sb = world.landmark_setback
    px, py, normal = (1.7 + sb, 2.5, -1.0) if station == "table" else (-1.7 - sb, -1.5, 1.0)
    seen = []
    for dist, off_deg in [(2.2, 10.0), (1.9, 5.0), (1.7, 0.0), (1.5, -5.0), (1.4, -10.0)]:
        a = math.radians(off_deg)
        x, y = px + normal * dist * math.cos(a), py + dist * math.sin(a)
        yaw = math.atan2(py - y, px - x)
        world.robot.reset_pose(x, y, yaw)
        odo = world.robot.sensors.odometry  # as if driven there: one frame for all poses
        odo.x, odo.y, odo.yaw = x, y, yaw
        world.step(1)
        ctx.begin_tick()
        seen.append(ctx.sense(omni=True).landmark.in_sight)
    if station == "table":
        assert all(seen) and not ctx.rejected and "look_alikes_afar" not in ctx.counters
    else:
        assert seen[0] and not seen[-1] and ctx.counters["look_alikes_afar"] == 1
        assert len(ctx.rejected) == 1 and ctx.rejected.stations[0].height_m < 0.58
