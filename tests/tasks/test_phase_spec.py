"""PhaseSpec: one observation encoding for the task and the tree, and its sensed reward."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_nav.neural.checkpoint import layout_hash
from hybrid_nav.runner.sim_episode import SimEpisode
from hybrid_nav.sensing.phases import APPROACH, DOCK, PHASE_SPECS, RAY_BEARINGS_DEG
from hybrid_nav.sim.robot import Robot
from hybrid_nav.tasks import make_env
from hybrid_nav.tasks.navigation import ApproachEnv, DockEnv


def test_layouts_match_the_sensors():
    assert list(RAY_BEARINGS_DEG) == [int(b) for b in Robot.RAY_BEARINGS_DEG]
    assert APPROACH.obs_dim == 26 and DOCK.obs_dim == 6
    for spec in PHASE_SPECS.values():
        assert len(set(spec.obs_layout)) == spec.obs_dim  # names are unique
        assert len(spec.low) == len(spec.high) == spec.obs_dim
    assert layout_hash(APPROACH.obs_layout) != layout_hash(DOCK.obs_layout)


@pytest.mark.parametrize("task", ["approach", "dock"])
def test_task_and_tree_see_the_same_numbers(task):
    """The same world state through the task's observation and through the tree's context."""
    from hybrid_nav.sim.sensors import NO_NOISE

    env = make_env(task)
    # sensing twice must give the same numbers: no fresh noise draws in between
    env.world.robot.sensors.reseed(np.random.default_rng(0), NO_NOISE)
    try:
        spec = env.spec_phase
        assert env.obs_layout == list(spec.obs_layout)
        assert env.observation_space == spec.observation_space()
        ctx = SimEpisode(env.world, sensors=env.sensors)
        for seed in (3, 4):
            obs, _ = env.reset(seed=seed)
            for _ in range(3):
                obs, *_ = env.step(np.array([0.3, 0.2], dtype=np.float32))
            percept = ctx.sense(omni=True, forward=task == "dock")
            tree_obs = ctx.approach_obs(percept) if task == "approach" else ctx.dock_obs(percept)
            assert tree_obs.dtype == obs.dtype == np.float32
            np.testing.assert_array_equal(tree_obs, obs)
            assert env.observation_space.contains(tree_obs)
    finally:
        env.close()


def test_the_tree_clips_the_approach_observation_as_the_task_does():
    """A percept whose raw numbers leave [-1, 1] (the landmark range estimate beyond 10 m)."""
    from hybrid_nav.perception import LandmarkObservation
    from hybrid_nav.readings import NavPercept
    from hybrid_nav.sensing.observations import approach_observation
    from hybrid_nav.sim.robot import RangeReading

    lm = LandmarkObservation.not_seen()
    lm.in_sight, lm.bearing_deg, lm.range_m, lm.elevation_deg = True, 10.0, 14.0, 3.0
    rays = RangeReading(Robot.RAY_BEARINGS_DEG.copy(), np.full(19, 2.0), 2.0)
    percept = NavPercept(lm, rays, [], 0.0)
    assert approach_observation(percept)[5] == pytest.approx(1.4)
    assert APPROACH.encode(percept)[5] == 1.0
    assert ApproachEnv.spec_phase is APPROACH and DockEnv.spec_phase is DOCK


def test_sensed_rewards_come_from_observations_only():
    far = np.zeros(26)
    far[:6] = [1, 0, 1, 0.1, 0.1, 0.30]
    near = far.copy()
    near[5] = 0.25
    r, goal = APPROACH.sensed_reward(far, near)
    assert r == pytest.approx(0.5 - 0.01) and not goal
    at = far.copy()
    at[5] = 0.12
    r_goal, goal = APPROACH.sensed_reward(near, at)
    assert goal and r_goal > 10
    lost = np.zeros(26)
    assert APPROACH.sensed_reward(far, lost)[0] < 0
    # dock: closing the gap square on is rewarded; docked (bumper, square) is the goal
    d0 = np.array([0.4, 0.1, 0.0, 1, 0.05, 0])
    d1 = np.array([0.3, 0.05, 0.0, 1, 0.02, 0])
    r, goal = DOCK.sensed_reward(d0, d1)
    assert r == pytest.approx(0.1 + 0.03 + 0.3 * 0.05 - 0.01) and not goal
    docked = np.array([0.0, math.radians(1.0), 0.0, 1, 0.0, 1])
    assert DOCK.sensed_reward(d1, docked) == (
        pytest.approx(DOCK.sensed_reward(d1, docked)[0]),
        True,
    )
    crooked = np.array([0.0, math.radians(20.0), 0.0, 1, 0.0, 1])
    assert DOCK.sensed_reward(d1, crooked)[0] < -4
