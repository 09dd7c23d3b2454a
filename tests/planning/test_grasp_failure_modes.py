"""Seeded ``eval grasp --controller ik`` episodes (``Grasp-v0`` as registered: the arm starts at
the look pose) that used to fail, one per failure mode fixed, each scored on ground truth."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_nav.controllers.base import make_controller
from hybrid_nav.runner.evaluate import run_episode
from hybrid_nav.sim.collision import shared_checker
from hybrid_nav.tasks import make_env


@pytest.fixture(scope="module")
def env():
    e = make_env("grasp")
    yield e
    e.close()


def _plan(env, ctrl, seed: int):
    """Reset with ``seed`` and step until the controller has looked and planned."""
    from hybrid_nav.controllers.base import context_for

    obs, _ = env.reset(seed=seed)
    ctrl.reset(context_for(ctrl, np.random.default_rng(seed), env.world))
    for _ in range(100):
        obs, *_ = env.step(ctrl.act(obs))
        if ctrl.plan is not None or ctrl.failure is not None:
            break
    assert ctrl.plan is not None, ctrl.stats.message


@pytest.mark.slow
def test_free_move_keeps_out_of_what_the_look_did_not_see(env):
    """Seed 9123: the hood's side panel is seen only by its inner face (a 1 cm slab in the
    planning scene, 3 cm in truth). The free move used to pass through the unseen part of the
    panel, shove the docked robot and miss the can; it must now keep clear of the true hood
    (checked on the true world) and the grasp must lift the can."""
    ctrl = make_controller("grasp", "ik")
    _plan(env, ctrl, 9123)
    hood = set(env.world.bodies.landmark_hood) | {env.world.bodies.landmark}
    checker = shared_checker(env.world)
    free = ctrl.plan.q_ref[: ctrl.plan.approach_start]
    import pybullet as p

    robot = env.world.robot
    with checker.preserved_state():
        hits = 0
        for q in free:
            checker.set_arm(q)
            hits += any(
                p.getClosestPoints(robot.body, b, 0.0, physicsClientId=robot.client) for b in hood
            )
    assert hits == 0
    # without the test (and taking the first trajectory, however long) it goes through
    off = make_controller("grasp", "ik", occlusion_tolerance_m=0.0, max_trajectory_seconds=1e3)
    _plan(env, off, 9123)
    with checker.preserved_state():
        through = 0
        for q in off.plan.q_ref[: off.plan.approach_start]:
            checker.set_arm(q)
            through += any(
                p.getClosestPoints(robot.body, b, 0.0, physicsClientId=robot.client) for b in hood
            )
    assert through > 0
    info, _ = run_episode(env, ctrl, 9123)
    assert info["is_success"]


def test_second_look_moves_the_grasp_when_the_planned_approach_cannot(env):
    """Seed 9130: the docked base shifts as the arm moves, the can is 1.8 cm off the first
    estimate at the pre-grasp pose; the straight approach from the planned pre-grasp pose onto
    the correction had no full lift, so the stale grasp knocked the can over. Now the grasp
    follows the second look (a shifted pre-grasp, a lower lift) and lifts the can. (The long
    first trajectory is kept, as it was: ``max_trajectory_seconds`` would now pick another.)"""
    ctrl = make_controller("grasp", "ik", max_trajectory_seconds=1e3)
    info, _ = run_episode(env, ctrl, 9130)
    assert info["is_success"]
    assert np.linalg.norm(ctrl.perceived_can - ctrl.first_look_can) > 0.01


def test_second_look_follows_a_tight_fit_beyond_two_centimetres(env):
    """Seed 9800: the base shifted 2.2 cm under the can while the arm moved; a correction over
    ``look_again_max_m`` used to be distrusted and the stale grasp pushed the can off the
    table. A circle fit of the can's side within ``look_again_fit_rms_m`` is now followed
    (with the first, long trajectory kept, as it was)."""
    ctrl = make_controller("grasp", "ik", max_trajectory_seconds=1e3)
    info, _ = run_episode(env, ctrl, 9800)
    assert info["is_success"]
    moved = np.linalg.norm(ctrl.perceived_can - ctrl.first_look_can)
    assert moved > ctrl.config.look_again_max_m
    assert ctrl.look_again_rms is not None and ctrl.look_again_rms < 0.002


@pytest.mark.slow
def test_a_too_long_trajectory_does_not_end_the_search(env):
    """Seed 9722: the first candidate's free move was 17.5 s and the whole grasp 26 s, past
    Grasp-v0's 20 s. Now the search goes on and the grasp finishes within the episode."""
    ctrl = make_controller("grasp", "ik")
    _plan(env, ctrl, 9722)
    assert len(ctrl.plan.q_ref) * 0.05 <= ctrl.config.max_trajectory_seconds
    info, _ = run_episode(env, ctrl, 9722)
    assert info["is_success"]
