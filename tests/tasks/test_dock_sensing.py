"""Dock-v0's sensing (shared with the tree's Dock behaviour): forward camera first, the omni
camera only as a low-resolution fallback, the same observation as rendering everything."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from hybrid_nav.sensing.observations import dock_observation
from hybrid_nav.sensing.sensors import FORWARD_CAMERA_PX, NavSensors
from hybrid_nav.tasks import make_env


@pytest.fixture(scope="module")
def env():
    e = make_env("dock")
    yield e
    e.close()


def test_no_omni_render_while_the_forward_camera_sees_the_landmark(env, monkeypatch):
    env.reset(seed=3)
    sensors = env.sensors
    assert (sensors.forward.width, sensors.forward.height) == FORWARD_CAMERA_PX

    def boom(*a, **k):
        raise AssertionError("omni camera rendered")

    monkeypatch.setattr(sensors.omni, "render", boom)
    monkeypatch.setattr(sensors.omni_fallback, "render", boom)
    p = sensors.sense(forward=True, omni_fallback=True)
    assert p.forward.in_sight
    # the omni landmark of both cameras rendered does not change the observation
    omni = NavSensors(env.world).sense(forward=True).landmark
    assert omni.in_sight
    np.testing.assert_array_equal(
        dock_observation(env.world, p), dock_observation(env.world, replace(p, landmark=omni))
    )


def test_fallback_omni_finds_the_landmark_out_of_the_forward_view(env):
    t = env.world.table
    x, y = t.to_world(-t.depth / 2 - 0.6, 0.0)
    env.reset(seed=0, options={"pose": (x, y, t.yaw + math.radians(70))})
    p = env.sensors.sense(forward=True, omni_fallback=True)
    assert not p.forward.in_sight
    assert p.landmark.in_sight and -80 < p.landmark.bearing_deg < -60
    obs = dock_observation(env.world, p)
    assert obs[3] == 1.0 and obs[2] == pytest.approx(math.radians(p.landmark.bearing_deg))
