"""The arm sees for itself: wrist depth camera, tabletop perception, the perceived planning
scene, clutter on the table, and the Panda's URDF motor limits."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from hybrid_nav.controllers.base import context_for
from hybrid_nav.controllers.ik_grasp import IKGraspController, wrist_depth_frame
from hybrid_nav.perception.tabletop import perceive_tabletop
from hybrid_nav.scenario import CAN_RADIUS_M, WorldSpec
from hybrid_nav.sim.world import CAN_RADIUS
from hybrid_nav.tasks.arm import GraspEnv
from tests.helpers import ROOT

CLUTTER = {
    "clutter": [
        {"offset": [0.06, -0.16], "size": [0.06, 0.06, 0.26], "shape": "cylinder"},
        {"offset": [0.33, 0.05], "size": [0.05, 0.30, 0.28], "shape": "box"},
    ],
    "can": {"offset": [0.15, 0.05]},
}


@pytest.fixture(scope="module")
def clutter_env():
    env = GraspEnv(world_spec=WorldSpec.model_validate(CLUTTER), start="stow")
    yield env
    env.close()


def _look(env: GraspEnv, seed: int) -> tuple[IKGraspController, np.ndarray]:
    """Reset, run the ``ik`` controller through its look; return it and the last obs."""
    obs, _ = env.reset(seed=seed)
    ctl = IKGraspController()
    ctl.reset(context_for(ctl, np.random.default_rng(seed), env.unwrapped.world))
    while ctl._stage == "look":
        obs, *_ = env.step(ctl.act(obs))
    return ctl, obs


def test_can_radius_constants_agree():
    assert CAN_RADIUS_M == CAN_RADIUS


def test_wrist_camera_finds_can_and_clutter(clutter_env):
    env = clutter_env
    ctl, _ = _look(env, 0)
    truth = env.unwrapped.sim.can_position()  # ground truth, for the check only
    assert ctl.perceived_can is not None
    assert np.linalg.norm(ctl.perceived_can - truth) < 0.006
    frame = wrist_depth_frame(ctl.context)
    scene = perceive_tabletop(frame.depth, frame.focal_px, frame.T_base_cam)
    table_top = truth[2] - 0.06
    assert abs(scene.table_z - table_top) < 0.004
    # the clutter cylinder is seen as a cylinder where it stands
    base = env.unwrapped.sim
    t = env.unwrapped.world.table
    cyl = base.to_base(np.array([*t.to_world(-t.depth / 2 + 0.06, -0.16), t.height]))
    cyls = [b for b in scene.obstacles if b.shape == "cylinder"]
    assert any(
        np.linalg.norm(b.centre[:2] - cyl[:2]) < 0.01 and abs(b.size[0] - 0.06) < 0.015
        for b in cyls
    ), [(b.centre, b.size) for b in cyls]
    # and something covers the wall behind the can
    wall = base.to_base(np.array([*t.to_world(-t.depth / 2 + 0.33, 0.05), t.height]))
    assert any(np.linalg.norm(b.centre[:2] - wall[:2]) < 0.16 for b in scene.obstacles)


@pytest.mark.slow
def test_ik_plans_in_its_own_planning_scene(clutter_env):
    env = clutter_env
    ctl, obs = _look(env, 1)
    assert ctl.plan is not None, ctl.stats.message
    from hybrid_nav.controllers.ik_grasp import planning_scene

    scene = planning_scene(env.unwrapped.world.robot.geometry)
    assert scene.client != env.unwrapped.world.client  # never the simulator's true scene
    assert len(scene.static_bodies) >= 3  # table slab + clutter seen
    info = {}
    for _ in range(400):
        obs, _, terminated, truncated, info = env.step(ctl.act(obs))
        if terminated or truncated or ctl.done:
            break
    assert info["is_success"], ctl.stats.as_dict()


def test_urdf_motor_limits(clutter_env):
    robot = clutter_env.unwrapped.world.robot
    assert robot.arm_effort == [87.0] * 4 + [12.0] * 3
    assert robot.finger_effort == 20.0


@pytest.mark.parametrize(
    "clutter, expected",
    [
        ("[{offset: [0.7, 0.0], size: [0.05, 0.05, 0.1]}]", "world.clutter[0].offset (line"),
        ("[{offset: [0.15, 0.02], size: [0.05, 0.05, 0.1]}]", "not to overlap the can"),
        ("[{offset: [0.15, 0.39], size: [0.05, 0.05, 0.1]}]", "on the table top"),
        ("[{offset: [0.02, -0.2], size: [0.06, 0.06, 0.1], shape: cylinder}]", "on the table top"),
        (
            "[{offset: [0.3, 0.0], size: [0.05, 0.05, 0.1]}, {offset: [0.32, 0.02], "
            "size: [0.05, 0.05, 0.1]}]",
            "world.clutter[1].offset",
        ),
        (
            "[{offset: [0.15, 0.3], size: [0.05, 0.05, 0.1], shape: sphere}]",
            "world.clutter[0].shape",
        ),
        ("[{offset: [0.15, 0.3], size: [0.05, 0.0, 0.1]}]", "world.clutter[0].size"),
    ],
)
def test_bad_clutter_is_one_line_exit_2(tmp_path, clutter, expected):
    f = tmp_path / "bad.yaml"
    f.write_text(f"name: bad\nworld:\n  can: {{offset: [0.15, 0.0]}}\n  clutter: {clutter}\n")
    r = subprocess.run(
        [sys.executable, "-m", "hybrid_nav.cli", "validate", str(f)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert r.returncode == 2, r.stderr
    assert expected in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
