"""Tests of the classical grasp stack: collision checking, kinematics on the merged robot URDF,
RRT-Connect, time parameterisation, the ``ik`` grasp controller and the arm envs."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_nav.controllers.base import context_for, make_controller
from hybrid_nav.controllers.ik_grasp import (
    NO_GRASP_PLAN,
    GraspPlanner,
    GraspStats,
    IKGraspController,
    IKGraspOracle,
    arm_kinematics,
    can_in_arm_base,
)
from hybrid_nav.planning.kinematics import pose_error, pose_from_pos_quat
from hybrid_nav.planning.motion import plan_rrt_connect, time_parameterise
from hybrid_nav.scenario import WorldSpec
from hybrid_nav.sim.collision import ArmCollisionChecker, densify
from hybrid_nav.sim.robot import ARM_STOW
from hybrid_nav.sim.world import World
from hybrid_nav.tasks.arm import GraspEnv, ReachEnv, register_arm_envs


@pytest.fixture(scope="module")
def docked_world():
    world = World(WorldSpec())
    r = world.robot
    r.reset_pose(*world.table.docked_pose(r.geometry.base_length / 2), arm=ARM_STOW)
    world.place_can((0.15, 0.05))
    yield world
    world.close()


@pytest.fixture(scope="module")
def grasp_env():
    env = GraspEnv(start="stow")
    yield env
    env.close()


def _base_frame_pose(world, link: int) -> np.ndarray:
    r = world.robot
    bp, bq = r.arm_base_pose()
    lp, lq = r.link_pose(link)
    return np.linalg.inv(pose_from_pos_quat(bp, bq)) @ pose_from_pos_quat(lp, lq)


def test_ik_fk_round_trip_matches_pybullet(docked_world):
    world = docked_world
    r = world.robot
    kin = arm_kinematics(r.urdf_path)
    checker = ArmCollisionChecker(world)
    rng = np.random.default_rng(3)
    with checker.preserved_state():
        for _ in range(15):
            q = kin.random_q(rng)
            checker.set_arm(q)
            T_pb = _base_frame_pose(world, r.grasp_link)
            pe, re = pose_error(kin.fk(q), T_pb)
            assert pe < 1e-6 and re < 1e-6
            res = kin.ik(T_pb, q_seed=None, rng=rng)  # from the seed cache, not from q
            assert res.success
            checker.set_arm(res.q)
            pe, re = pose_error(_base_frame_pose(world, r.grasp_link), T_pb)
            assert pe < 1.5e-3 and re < 1.5e-2
    np.testing.assert_allclose(r.arm_q(), ARM_STOW, atol=1e-9)  # state restored
    checker.remove()


def test_checker_basics(docked_world):
    checker = ArmCollisionChecker(docked_world)
    with checker.preserved_state():
        assert checker.is_valid(ARM_STOW)
        q_table = np.array([0.0, 1.2, 0.0, -0.5, 0.0, 1.0, 0.785])  # hand through the table
        assert not checker.is_valid(q_table)
        q_self = np.array([0.0, 0.0, 0.0, -3.0, 0.0, 0.0, 0.0])  # hand folded into the arm
        assert not checker.is_valid(q_self)
    checker.remove()


def test_self_pairs_follow_the_setup_assistant(docked_world):
    """MoveIt's rules: adjacent links and pairs never within reach of each other (3 cm in 2,000
    random configurations) are not checked; the hand against the arm's base still is."""
    checker = ArmCollisionChecker(docked_world)
    name = {i: n for n, i in docked_world.robot.link_index.items()}
    pairs = {frozenset((name.get(a), name.get(b))) for a, b in checker.self_pairs}
    assert frozenset(("panda_link3", "panda_link5")) not in pairs  # boxes overlap, never near
    assert frozenset(("panda_link3", "panda_link4")) not in pairs  # adjacent
    assert frozenset(("panda_link0", "panda_hand")) in pairs
    assert frozenset(("panda_link1", "panda_link7")) in pairs
    assert 20 <= len(pairs) <= 35
    checker.remove()


def test_planned_path_is_collision_free(docked_world):
    world = docked_world
    checker = ArmCollisionChecker(world, margin=0.01)
    exact = ArmCollisionChecker(world, margin=0.0)
    planner = GraspPlanner(arm_kinematics(world.robot.urdf_path), checker)
    stats = GraspStats()
    plan = planner.plan(ARM_STOW, can_in_arm_base(world), np.random.default_rng(0), stats)
    assert plan is not None
    kin = planner.kin
    with checker.preserved_state():
        # a goal that needs a real plan: from the pre-grasp pose over to the other side
        goal = np.array([1.2, 0.4, 0.3, -1.6, 0.0, 2.0, 0.785])
        assert checker.is_valid(goal)
        res = plan_rrt_connect(
            plan.q_pregrasp,
            goal,
            kin.lower,
            kin.upper,
            checker.is_valid,
            rng_seed=7,
            time_limit=2.0,
            resolution=0.02,
            try_direct=False,
        )
        assert res.success and len(res.path) >= 2
        np.testing.assert_allclose(res.path[0], plan.q_pregrasp)
        np.testing.assert_allclose(res.path[-1], goal)
        dense = densify(res.path, 0.005)
        assert all(exact.is_valid(q) for q in dense)
        # and the executed reference of the grasp plan (free move only: the can is grasped)
        n_move = int(np.argmax(plan.gripper < 0))
        assert all(exact.is_valid(q, can_margin=None) for q in densify(plan.q_ref[:n_move], 0.005))
    checker.remove()
    exact.remove()


def test_plan_reproducible(docked_world):
    checker = ArmCollisionChecker(docked_world)
    kin = arm_kinematics(docked_world.robot.urdf_path)
    goal = np.array([1.2, 0.4, 0.3, -1.6, 0.0, 2.0, 0.785])
    with checker.preserved_state():
        a, b = (
            plan_rrt_connect(
                ARM_STOW,
                goal,
                kin.lower,
                kin.upper,
                checker.is_valid,
                rng_seed=11,
                try_direct=False,
            )
            for _ in range(2)
        )
    assert a.success and b.success
    np.testing.assert_allclose(a.path, b.path)
    checker.remove()


def test_time_parameterise_respects_limits():
    path = np.array([[0.0, 0.0], [1.0, -0.5], [1.0, 0.5]])
    dt, vmax, amax = 0.05, 0.8, 2.0
    traj = time_parameterise(path, vmax, amax, dt)
    np.testing.assert_allclose(traj[0], path[0])
    np.testing.assert_allclose(traj[-1], path[-1])
    vel = np.diff(traj, axis=0) / dt
    assert np.abs(vel).max() <= vmax + 1e-9
    assert np.abs(np.diff(vel, axis=0) / dt).max() <= 2 * amax + 1e-6  # sampled profile
    assert any(np.allclose(q, path[1]) for q in traj)  # stops at the via point


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ik", "ik_oracle"])
def test_ik_controller_lifts_and_holds(grasp_env, name):
    env = grasp_env
    ctl = make_controller("grasp", name)
    assert isinstance(ctl, IKGraspOracle)
    assert ctl.privileged == (name == "ik_oracle")
    obs, _ = env.reset(seed=5)
    ctl.reset(context_for(ctl, np.random.default_rng(5), env.unwrapped.world))
    assert ctl.failure is None
    info = {}
    for _ in range(400):
        obs, _, terminated, truncated, info = env.step(ctl.act(obs))
        if terminated or truncated or ctl.done:
            break
    assert info["is_success"] and info["lift"] >= 0.05 and info["held_seconds"] >= 1.0
    s = ctl.stats.as_dict()
    assert s["ik_calls"] > 0 and 0 < s["ik_solve_rate"] <= 1 and s["plan_seconds"] > 0


@pytest.mark.slow
def test_ik_controller_reports_no_plan(grasp_env):
    env = grasp_env
    obs, _ = env.reset(seed=0)
    q0 = obs[:7].copy()
    ctl = IKGraspOracle(lift_height=1.5)  # no candidate can lift the can that high
    ctl.reset(context_for(ctl, np.random.default_rng(0), env.unwrapped.world))
    assert ctl.failure == NO_GRASP_PLAN and ctl.done
    np.testing.assert_allclose(env.unwrapped.world.robot.arm_q(), q0, atol=1e-6)
    np.testing.assert_allclose(ctl.act(obs)[:7], 0.0)
    # the perceiving one finds out after its look, and then holds still
    ctl = IKGraspController(lift_height=1.5)
    ctl.reset(context_for(ctl, np.random.default_rng(0), env.unwrapped.world))
    for _ in range(200):
        obs, *_ = env.step(ctl.act(obs))
        if ctl.done:
            break
    assert ctl.failure == NO_GRASP_PLAN and ctl.perceived_can is not None
    np.testing.assert_allclose(ctl.act(obs)[:7], 0.0)


def test_envs_pass_check_env(grasp_env):
    from gymnasium.utils.env_checker import check_env

    check_env(grasp_env, skip_render_check=True)
    reach = ReachEnv()
    check_env(reach, skip_render_check=True)
    a, _ = reach.reset(seed=3)
    b, _ = reach.reset(seed=3)
    np.testing.assert_array_equal(a["desired_goal"], b["desired_goal"])
    r = reach.compute_reward(np.zeros((4, 3)), np.full((4, 3), 0.001), {})
    assert r.shape == (4,) and np.all(r == 0.0)
    reach.close()


@pytest.mark.slow
def test_sac_her_trains_on_reach():
    import gymnasium as gym
    import torch
    from stable_baselines3 import SAC, HerReplayBuffer

    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # tiny nets: more threads only contend (10x slower on 2 cores)
    register_arm_envs()
    register_arm_envs()  # idempotent
    env = gym.make("hybrid_nav/Reach-v0")
    model = SAC(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
        learning_starts=100,
        batch_size=64,
        seed=0,
        device="cpu",
        policy_kwargs={"net_arch": [64, 64]},
    )
    try:
        model.learn(total_timesteps=200)
        assert model.replay_buffer.size() > 0
    finally:
        torch.set_num_threads(threads)
        env.close()
