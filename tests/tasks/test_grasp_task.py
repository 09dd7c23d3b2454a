"""Grasp-v0 with honest observations: the perceived can (not the true one), the same encoding
and the same look in the task and the tree, the two successes, the surface failure, the
reward hook, and a checkpoint of another task refused for the grasp phase."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from hybrid_nav.controllers.base import context_for, make_controller
from hybrid_nav.sensing.grasp import LookStage, arm_kinematics, default_look_configuration
from hybrid_nav.sensing.phases import GRASP, PHASE_SPECS
from hybrid_nav.sim.sensors import sensor_facade
from hybrid_nav.tasks.arm import (
    GRASP_REWARDS,
    GraspEnv,
    grasp_observation,
    register_grasp_reward,
)


@pytest.fixture(scope="module")
def env():
    e = GraspEnv(max_steps=250, fail_on_surface=True)
    yield e
    e.close()


def _can(obs: np.ndarray) -> np.ndarray:
    return obs[GRASP.index("can.x_m") : GRASP.index("can.z_m") + 1]


def test_observation_is_the_perceived_can_not_the_true_one(env):
    obs, info = env.reset(seed=5)
    assert env.observation_space.contains(obs)
    assert env.obs_layout == list(GRASP.obs_layout) and PHASE_SPECS["grasp"] is GRASP
    truth = info["privileged"]["can"]
    assert obs[GRASP.index("can.seen")] == 1.0
    assert np.linalg.norm(_can(obs) - truth) < 0.006  # perceived within 6 mm
    # move the real can 5 cm: the observation keeps what the camera saw at the look
    w = env.world
    pos, orn = p.getBasePositionAndOrientation(w.bodies.can, physicsClientId=w.client)
    p.resetBasePositionAndOrientation(
        w.bodies.can, [pos[0], pos[1] + 0.05, pos[2]], orn, physicsClientId=w.client
    )
    obs2, *_ = env.step(np.r_[np.zeros(7), 1.0])
    np.testing.assert_allclose(_can(obs2), _can(obs), atol=1e-6)
    assert np.linalg.norm(_can(obs2) - env.sim.can_position()) > 0.04


def test_refresh_follows_the_can():
    e = GraspEnv(refresh_every=1)
    try:
        obs, _ = e.reset(seed=5)
        w = e.world
        pos, orn = p.getBasePositionAndOrientation(w.bodies.can, physicsClientId=w.client)
        p.resetBasePositionAndOrientation(
            w.bodies.can, [pos[0], pos[1] + 0.05, pos[2]], orn, physicsClientId=w.client
        )
        obs2, *_ = e.step(np.r_[np.zeros(7), 1.0])
        assert np.linalg.norm(_can(obs2) - e.sim.can_position()) < 0.006
    finally:
        e.close()


def test_tree_look_and_encoding_match_the_task(env):
    """From the stowed arm, the tree's look stage (shared with ik) reaches Grasp-v0's start
    pose, and the tree's proprioception encoded with GRASP is the task's observation."""
    obs_task, _ = env.reset(seed=7)
    urdf = env.sim.robot.urdf_path
    q_look = default_look_configuration(urdf)
    env2 = GraspEnv(start="stow")
    try:
        env2.reset(seed=7)
        world = env2.world
        look = LookStage(arm_kinematics(urdf), np.random.default_rng(0), q_look=q_look)
        for _ in range(200):
            a = look.action(grasp_observation(world)[:7])
            if a is None:
                break
            env2.step(a)
        assert np.max(np.abs(world.robot.arm_q() - q_look)) < 0.03
        seen = look.perceive(sensor_facade(world.robot))
        assert np.linalg.norm(seen.can - _can(obs_task)) < 0.004
        prop = grasp_observation(world)
        assert prop.shape == (10,)  # q, width, forces: no ground truth
        g = sensor_facade(world.robot).gripper()
        env2.perceived_can = seen.can  # what the task encodes with the same perception
        np.testing.assert_allclose(
            GRASP.encode(prop[:7], g, seen.can, urdf), env2._obs(), atol=1e-6
        )
    finally:
        env2.close()


def test_touch_and_lift_successes_and_which_ends():
    """ik closes on the can: with success='touch' the episode ends at the thesis's touch,
    before any lift; the tree's lift-and-hold is reported beside it."""
    e = GraspEnv(start="stow", success="touch")
    try:
        obs, _ = e.reset(seed=2)
        ctl = make_controller("grasp", "ik")
        ctl.reset(context_for(ctl, np.random.default_rng(2), e.world))
        info = {}
        for _ in range(400):
            obs, _, term, trunc, info = e.step(ctl.act(obs))
            if term or trunc or ctl.done:
                break
        assert term and info["touch_success"] and info["is_success"]
        assert not info["lift_success"] and info["lift"] < 0.02
    finally:
        e.close()


def test_hand_on_the_table_fails_with_minus_one(env):
    env.reset(seed=3)
    a = np.zeros(8)
    a[1] = a[5] = 1.0  # shoulder and wrist forward: the hand goes down onto the table
    for _ in range(120):
        _, r, term, trunc, info = env.step(a)
        if term or trunc:
            break
    assert term and info["surface_contact"] and r == -1.0 and not info["is_success"]


def test_reward_hook_gets_privileged_state():
    seen: list[dict] = []

    def my_reward(obs, action, info):
        seen.append(info)
        return -float(np.linalg.norm(info["privileged"]["can"] - info["privileged"]["ee"]))

    register_grasp_reward("test_distance", my_reward)
    try:
        e = GraspEnv(reward="test_distance")
        e.reset(seed=1)
        _, r, *_ = e.step(np.zeros(8))
        assert seen and r == my_reward(None, None, seen[-1]) and r < -0.2
        e.close()
        with pytest.raises(ValueError, match="unknown grasp reward"):
            GraspEnv(reward="no_such_reward")
    finally:
        GRASP_REWARDS.pop("test_distance", None)


def test_blocking_layout_is_valid_and_blocks_the_way_in():
    from hybrid_nav.scenario import WorldSpec, load_scenario
    from hybrid_nav.tasks.arm import STOW_CLEAR_HEIGHT, STOW_KEEP_OUT, blocking_layout

    spec = load_scenario("scenarios/clutter.yaml").world
    for seed in range(20):
        world, can = blocking_layout(spec, np.random.default_rng(seed))
        assert isinstance(world, WorldSpec) and tuple(world.can.offset) == can
        assert len(world.clutter) == len(spec.clutter)
        blocker = world.clutter[0]
        d, w = blocker.footprint()
        back, lat = blocker.offset
        gap = can[0] - 0.03 - (back + d / 2)  # in front of the can, 4-8 cm clear
        assert 0.04 - 1e-9 <= gap <= 0.08 + 1e-9 and abs(lat - can[1]) <= w / 2 + 1e-9
        for item in world.clutter[1:]:  # beside and behind, not crowding the can
            dd, ww = item.footprint()
            assert (
                abs(item.offset[0] - can[0]) > dd / 2 + 0.03 + 0.08 - 1e-9
                or abs(item.offset[1] - can[1]) > ww / 2 + 0.03 + 0.08 - 1e-9
            )
        for item in world.clutter:  # nothing tall under the stowed hand
            dd, ww = item.footprint()
            if item.size[2] > STOW_CLEAR_HEIGHT:
                assert (
                    item.offset[0] - dd / 2 >= STOW_KEEP_OUT[0]
                    or abs(item.offset[1]) - ww / 2 >= STOW_KEEP_OUT[1]
                )
    # the same seed, the same layout
    a, _ = blocking_layout(spec, np.random.default_rng(3))
    b, _ = blocking_layout(spec, np.random.default_rng(3))
    assert a == b


def test_docked_arm_base_in_the_table_frame(env):
    from hybrid_nav.tasks.arm import DOCKED_ARM_BASE

    env.reset(seed=0, options={"can_offset": (0.15, 0.05)})
    can = env.sim.can_position()  # arm base frame
    assert abs(can[0] - (0.15 - DOCKED_ARM_BASE[0])) < 0.005
    assert abs(can[1] - (0.05 - DOCKED_ARM_BASE[1])) < 0.005


def test_perception_carves_free_space_under_the_landmark_hood(env):
    """The hood's roof is seen from above, and the view under it (to the plate and the table
    behind) shows that the space below is free: no perceived box fills it down to the table."""
    from hybrid_nav.sensing.grasp import perceive

    env.reset(seed=0)
    seen = perceive(env.sensors)
    w = env.world
    lo, hi = (
        env.sim.to_base(np.array(v))
        for v in p.getAABB(w.bodies.landmark_hood[1], physicsClientId=w.client)
    )  # the roof
    plate = env.sim.to_base(np.array(p.getAABB(w.bodies.landmark, physicsClientId=w.client)[0]))
    under = [
        b
        for b in seen.obstacles  # between the roof's front edge and the plate
        if lo[0] <= b.centre[0] < plate[0] - 0.01 and abs(b.centre[1]) < 0.1
    ]
    assert under, "the roof's front edge is in view"
    roof_bottom = min(lo[2], hi[2])
    low = [(b.centre, b.size) for b in under if b.centre[2] - b.size[2] / 2 < roof_bottom - 0.03]
    assert not low, low


def test_view_planes_bound_what_the_look_saw(env):
    """From the look pose the hood's roof edge (above the view) and a point far out to the side
    lie beyond the view; the space over the can and the table in front of the hood does not."""
    from hybrid_nav.sensing.grasp import view_planes

    obs, info = env.reset(seed=4)
    planes = view_planes(env.sensors.wrist_depth())

    def beyond(pt, margin=0.02):
        return any(n @ (np.asarray(pt, float) - c) > -margin for c, n in planes)

    can = info["privileged"]["can"]
    assert not beyond(can + [0.0, 0.0, 0.15]) and not beyond([0.40, 0.0, 0.30])
    w = env.world
    lo, hi = (
        env.sim.to_base(np.array(v))
        for v in p.getAABB(w.bodies.landmark_hood[1], physicsClientId=w.client)
    )  # the roof
    assert beyond([lo[0], 0.1, min(lo[2], hi[2])])
    assert beyond([0.45, 0.45, 0.30])
