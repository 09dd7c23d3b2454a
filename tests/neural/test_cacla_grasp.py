"""CACLA's grasp (seed 004, Table 5.10's three networks): ThesisGrasp-v0's staged reward and
physics-free mode, the gripper reflex, and the shipped checkpoint in the real tree's grasp
leaf."""

from __future__ import annotations

import numpy as np
import pytest
from py_trees.common import Status

from hybrid_nav.behaviours import make, reset_blackboard
from hybrid_nav.neural.cacla import Cacla
from hybrid_nav.neural.checkpoint import load_checkpoint, shipped_checkpoint
from hybrid_nav.runner.sim_episode import SimEpisode
from hybrid_nav.scenario import WorldSpec
from hybrid_nav.sensing.phases import GRASP
from hybrid_nav.sim.robot import ARM_STOW
from hybrid_nav.sim.world import World
from hybrid_nav.tasks import make_env
from hybrid_nav.tasks.thesis_grasp import GRASP_ABOVE_CENTRE, staged_target

GRASP_ENV = "hybrid_nav/ThesisGrasp-v0"


@pytest.fixture(scope="module")
def env():
    e = make_env("grasp", env_id=GRASP_ENV)
    yield e
    e.close()


def _shipped() -> Cacla | None:
    try:
        path = shipped_checkpoint("cacla", "grasp")
    except Exception:  # noqa: BLE001 - not shipped yet
        return None
    ck = load_checkpoint(path, learner="cacla", phase="grasp", obs_layout=GRASP.obs_layout)
    from hybrid_nav.neural.base import config_from_dict
    from hybrid_nav.neural.cacla import CaclaConfig

    learner = Cacla(
        config_from_dict(CaclaConfig, ck.config), list(GRASP.obs_layout), np.random.default_rng(0)
    )
    learner.load_state_dict(ck.weights)
    return learner


def test_staged_target_funnels_down_onto_the_grasp_point():
    can = np.array([0.35, 0.05, 0.20])
    g = can + [0.0, 0.0, GRASP_ABOVE_CENTRE]
    assert np.allclose(staged_target(g, can), g)  # over the can: the grasp point itself
    far = staged_target(np.array([0.25, 0.0, 0.6]), can)
    assert far[2] == pytest.approx(g[2] + 0.10) and np.allclose(far[:2], g[:2])


def test_fk_mode_holds_only_between_the_fingers_and_the_can_rises_with_the_hand(env):
    """Physics-free mode: a holding start has the can held (sensed width ~6 cm, both motors
    loaded) and raising the hand raises it; closing at the look pose shuts on nothing."""
    env.use_physics(False)
    try:
        obs, info = env.reset(seed=5, options={"start": "holding"})
        assert info["privileged"]["contacts"] == 2 and 0.055 < obs[7] < 0.065
        a = np.zeros(8, np.float32)
        a[7] = -1.0
        a[1], a[3] = -0.6, 0.6  # shoulder back, elbow open: the hand goes up
        for _ in range(10):
            obs, r, term, trunc, info = env.step(a)
        assert info["lift"] > 0.02 and info["reward_parts"]["distance"] > 0.02
        obs, info = env.reset(seed=5, options={"start": "fixed"})
        for _ in range(6):
            obs, r, term, trunc, info = env.step(np.r_[np.zeros(7), -1.0].astype(np.float32))
        assert obs[7] < 0.005 and info["privileged"]["contacts"] == 0
        assert info["reward_parts"]["distance"] < -0.1  # far above the can
    finally:
        env.use_physics(True)


def test_gripper_reflex_closes_at_the_perceived_grasp_point_only():
    learner = Cacla(Cacla.default_config("grasp"), list(GRASP.obs_layout), np.random.default_rng(0))
    obs = np.zeros(len(GRASP.obs_layout), np.float32)
    obs[7] = 0.08  # open
    obs[GRASP.index("can.seen")] = 1.0
    i = GRASP.index("can_minus_ee.x_m")
    obs[i : i + 3] = [0.0, 0.0, -GRASP_ABOVE_CENTRE]  # the hand at the grasp point
    assert learner.act(obs, explore=True)[7] == -1.0
    obs[i] = 0.03  # 3 cm beside it
    assert learner.act(obs, explore=True)[7] == 1.0
    obs[7], obs[8], obs[9] = 0.061, 1.0, 1.0  # a sensed hold keeps it closed anywhere
    assert learner.act(obs, explore=False)[7] == -1.0


def test_physics_surface_touch_gives_reward_parts(env):
    """A failure in physics has its parts too (so each network gets -1 scaled, not the
    unscaled total)."""
    learner = Cacla(Cacla.default_config("grasp"), list(GRASP.obs_layout), np.random.default_rng(0))
    parts = {"distance": 0.0, "tilt": 0.0, "fingers": 0.0, "action": [0.0] * 8, "failure": -1.0}
    r = learner.net_rewards(-1.0, np.zeros(len(GRASP.obs_layout)), {"reward_parts": parts})
    assert np.allclose(r, -learner.config.reward_scale)


@pytest.mark.skipif(_shipped() is None, reason="cacla_grasp is not shipped yet")
def test_shipped_checkpoint_lifts_in_the_real_trees_grasp_leaf():
    """The real tree's ``grasp`` and ``verify_lift`` leaves with ``controllers: {grasp:
    cacla}`` and the shipped checkpoint, the robot docked: the look, the learned approach and
    lift, the sensed hold; the scorer's ground truth agrees (can 5 cm up)."""
    w = World(WorldSpec())
    try:
        r = w.robot
        r.reset_pose(*w.table.docked_pose(r.geometry.base_length / 2), arm=ARM_STOW)
        w.place_can((0.17, -0.06))
        w.step(30)
        ctx = SimEpisode(w, {"grasp": "cacla"}, np.random.default_rng(0))
        reset_blackboard(ctx)
        steps_per_tick = max(1, int(round(ctx.tick_period / w.dt)))
        for leaf in (make("grasp"), make("verify_lift", timeout_s=3.0)):
            for _ in range(300):
                ctx.begin_tick()
                leaf.tick_once()
                w.step(max(0, steps_per_tick - ctx.steps_this_tick))
                if leaf.status in (Status.SUCCESS, Status.FAILURE):
                    break
            assert leaf.status == Status.SUCCESS, leaf.name
        assert w.can_lift_height() > 0.05
    finally:
        w.close()
        reset_blackboard(None)


def _fk_distance(learner: Cacla, env, seeds) -> float:
    return float(
        np.mean(
            [
                learner.run_episode(env, s, explore=False, learn=False).logs["final_distance"]
                for s in seeds
            ]
        )
    )


@pytest.mark.slow
def test_short_fk_training_brings_the_hand_towards_the_grasp_point():
    """20 physics-free grasp trials of 40 steps, one update per step: the grasp point ends
    clearly closer to G than untrained, on the same held-out placements (measured 43 -> 20 cm;
    learning rates of 0.05 diverge on the centimetre-scale reward)."""

    env = make_env("grasp", env_id=GRASP_ENV, max_steps=40)
    cfg = Cacla.default_config("grasp").replace(updates_per_step=1.0)
    learner = Cacla(cfg, list(env.obs_layout), np.random.default_rng(3))
    env.use_physics(False)
    seeds = range(10**6, 10**6 + 4)
    try:
        before = _fk_distance(learner, env, seeds)
        for ep in range(20):
            learner.run_episode(env, ep)
        after = _fk_distance(learner, env, seeds)
    finally:
        env.close()
    assert after < 0.7 * before, (before, after)


@pytest.mark.slow
def test_train_grasp_from_the_cli(tmp_path):
    """``hybrid-nav train cacla --task grasp`` as a user runs it (tiny schedule): a grasp
    checkpoint with the GRASP layout and the FK pre-training's log."""
    from hybrid_nav.cli import main

    out = tmp_path / "g"
    rc = main(
        [
            "train",
            "cacla",
            "--task",
            "grasp",
            "--out",
            str(out),
            "--quiet",
            "--episodes",
            "1",
            "--eval-episodes",
            "1",
            "--set",
            "pretrain_trials=2",
        ]
    )
    assert rc == 0
    ck = load_checkpoint(
        out / "checkpoint.npz", learner="cacla", phase="grasp", obs_layout=GRASP.obs_layout
    )
    pre = ck.extra["trainer"]["pretrain"]
    assert pre["pretrain_trials"] == 2 and pre["pretrain_steps"] > 0


def test_same_seed_same_weights():
    """The default command reproduces its checkpoint: two runs from the same seed (FK trials
    of every start kind, then physics trials) end with the same weights, bit for bit."""

    env = make_env("grasp", env_id=GRASP_ENV, max_steps=15)
    cfg = Cacla.default_config("grasp").replace(
        pretrain_trials=4, pretrain_random_start=0.4, pretrain_holding_start=0.4, batch_size=16
    )
    weights = []
    try:
        for _ in range(2):
            learner = Cacla(cfg, list(env.obs_layout), np.random.default_rng(11))
            learner.pretrain(env)
            for ep in range(2):
                learner.run_episode(env, 500 + ep)
            weights.append(learner.state_dict())
    finally:
        env.close()
    assert weights[0].keys() == weights[1].keys()
    assert all(np.array_equal(weights[0][k], weights[1][k]) for k in weights[0])
