"""The place-cell actor-critic (``actor_critic``): its equations on hand-computed examples, the
checkpoint round trip, and a short training run in a small world that demonstrably learns."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hybrid_nav.errors import CheckpointError, ConfigError
from hybrid_nav.neural.actor_critic import ActorCriticConfig, PlaceCellActorCritic
from hybrid_nav.neural.base import Transition, learner_class
from hybrid_nav.neural.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from hybrid_nav.registry import registry

LAYOUT = [f"obs[{i}]" for i in range(26)]


def small(**kw) -> PlaceCellActorCritic:
    """3 x 3 place cells at -0.5, 0, 0.5 m (sigma 0.5)."""
    cfg = ActorCriticConfig(extent_m=0.5, spacing_m=0.5, sigma_m=0.5, **kw)
    return PlaceCellActorCritic(cfg, LAYOUT, np.random.default_rng(0))


def obs_at(x: float, y: float, rays: float = 1.0) -> np.ndarray:
    """An approach observation with the landmark perceived at (x, y) (camera frame)."""
    b, r = math.atan2(y, x), math.hypot(x, y)
    obs = np.zeros(26, dtype=np.float32)
    obs[:6] = [1.0, math.sin(b), math.cos(b), 0.0, 0.1, r / 10.0]
    obs[6:25] = rays
    return obs


def test_registered():
    assert registry("learner").get("actor_critic").entry_point.endswith(":PlaceCellActorCritic")
    assert learner_class("actor_critic") is PlaceCellActorCritic


def test_place_cells_are_gaussians():
    ac = small()
    assert len(ac.centres) == 9
    f = ac.place_cells(np.array([0.0, 0.0]))
    centre = int(np.flatnonzero(np.all(ac.centres == 0.0, axis=1))[0])
    assert f[centre] == pytest.approx(1.0)
    # ||p - s_i|| = 0.5 = sigma: exp(-1/2); the diagonal neighbours (0.5 sqrt 2): exp(-1)
    assert sorted(np.round(f, 6))[-5:-1] == [pytest.approx(math.exp(-0.5))] * 4
    assert np.sort(f)[0] == pytest.approx(math.exp(-1.0))


def test_softmax_has_factor_two():
    ac = small()
    f = np.zeros(9)
    f[0] = 1.0
    ac.z[:, 0] = [1.0, 0, 0, 0, 0, 0, 0, 0]  # a = (1, 0, ..., 0)
    probs = ac.action_probabilities(f)
    assert probs[0] == pytest.approx(math.exp(2) / (math.exp(2) + 7))
    assert probs[1:] == pytest.approx([1 / (math.exp(2) + 7)] * 7)
    assert probs.sum() == pytest.approx(1.0)


def test_td_error_and_updates_on_a_hand_computed_example():
    ac = small(gamma=0.9, critic_lr=0.5, actor_lr=0.25)
    f = np.zeros(9)
    f[0], f[1] = 1.0, 0.5
    f2 = np.zeros(9)
    f2[2] = 1.0
    ac.w[:] = 0.0
    ac.w[0], ac.w[2] = 0.2, 0.4
    # C(p) = 0.2, C(p') = 0.4: delta = 0 + 0.9 x 0.4 - 0.2 = 0.16
    assert ac.td_error(0.0, f, f2) == pytest.approx(0.16)
    # at the goal C(p') = 0: delta = 1 - 0.2
    assert ac.td_error(1.0, f, None) == pytest.approx(0.8)
    ac.update(f, action=3, delta=0.16, delta_actor=-0.1)
    assert ac.w[0] == pytest.approx(0.2 + 0.5 * 0.16 * 1.0)
    assert ac.w[1] == pytest.approx(0.5 * 0.16 * 0.5)
    assert ac.w[2] == pytest.approx(0.4)  # f_2(p) = 0: unchanged
    assert ac.z[3, 0] == pytest.approx(0.25 * -0.1 * 1.0)
    assert ac.z[3, 1] == pytest.approx(0.25 * -0.1 * 0.5)
    assert not ac.z[[0, 1, 2, 4, 5, 6, 7]].any()  # g_j = 0 for the actions not taken


def test_observe_learns_the_critic_from_delta_and_the_actor_from_guidance():
    ac = small(
        guidance_kappa=0.1, goal_range_m=0.0, guidance_target="range", guidance_motion="perceived"
    )
    ac.reset()
    o1, o2 = obs_at(0.5, 0.0), obs_at(0.3, 0.0)  # the landmark got nearer
    a = ac.act(o1)
    j = ac._step[2]
    assert ac.mode == "actor"
    f = ac.place_cells(np.array([0.5, 0.0]))
    logs = ac.observe(Transition(o1, a, 0.0, o2, False, False, {}))
    assert logs["td_error"] == pytest.approx(0.0)  # zero critic: delta = 0
    assert not ac.w.any()
    assert ac.z[j] == pytest.approx(ac.config.actor_lr * 0.1 * f)  # moved closer: rewarded
    # moving away is punished; with guidance off the actor follows delta (0 here)
    ac.reset()
    ac.z[:] = 0.0
    a = ac.act(o2)
    j = ac._step[2]
    ac.observe(Transition(o2, a, 0.0, o1, False, False, {}))
    assert ac.z[j] == pytest.approx(-ac.config.actor_lr * 0.1 * ac.place_cells(np.array([0.3, 0])))
    off = small(guidance=False)
    off.reset()
    off.observe(Transition(o1, off.act(o1), 0.0, o2, False, False, {}))
    assert not off.z.any()
    # the goal: R = 1, C(p') = 0, the actor learns from delta there (no guidance)
    ac.reset()
    ac.w[:] = 0.0
    ac.z[:] = 0.0
    a = ac.act(o1)
    j = ac._step[2]
    logs = ac.observe(Transition(o1, a, 0.0, o2, True, False, {"is_success": True}))
    assert logs["td_error"] == pytest.approx(1.0)
    assert ac.w == pytest.approx(ac.config.critic_lr * f)
    assert ac.z[j] == pytest.approx(ac.config.actor_lr * f)


def test_guidance_judges_the_move_by_odometry():
    """By default "moved closer" is the robot's own motion applied to the landmark perceived
    before it: a jittery next range estimate does not flip the sign."""
    ac = small(guidance_kappa=0.1, goal_range_m=1.0)
    far = obs_at(5.0, 0.0)
    jitter = obs_at(5.6, 0.0)  # the range estimate jumped 0.6 m further away
    for action, sign in ((0, 1.0), (4, -1.0)):  # ahead: closer; back: farther
        ac.reset()
        ac.z[:] = 0.0
        ac.z[action, :] = 5.0  # greedy picks it
        f = ac.place_cells(np.array([5.0, 0.0]))
        a = ac.act(far, explore=False)
        assert ac._step[2] == action
        ac.observe(Transition(far, a, 0.0, jitter, False, False, {}))
        assert ac.z[action] == pytest.approx(5.0 + sign * ac.config.actor_lr * 0.1 * f)


def test_guidance_towards_the_goal_state():
    ac = small(goal_range_m=1.0, guidance_kappa=0.2)
    # facing the landmark more squarely at the same range is closer to p* = (1, 0)
    assert ac.guidance_signal(np.array([0.0, 1.0]), np.array([0.5, 0.85])) == 0.2
    assert ac.guidance_signal(np.array([0.5, 0.85]), np.array([0.0, 1.0])) == -0.2
    assert ac.guidance_signal(np.array([2.0, 0.0]), np.array([2.001, 0.0])) == 0.0  # dead band


def test_eight_directions_map_to_unicycle_arcs():
    ac = small()
    c = ac.commands
    assert c[0] == pytest.approx([1.0, 0.0])  # ahead
    assert c[2] == pytest.approx([0.0, 1.0])  # spin left
    assert c[4] == pytest.approx([-1.0, 0.0])  # back
    assert c[3] == pytest.approx([-math.sqrt(0.5), -math.sqrt(0.5)])  # backs away to the left
    assert c[6] == pytest.approx([0.0, -1.0])
    assert np.all(np.abs(c) <= 1.0)


def test_avoid_layer_takes_over_near_obstacles_and_is_not_learned():
    ac = small()
    ac.reset()
    blocked = obs_at(3.0, 0.0, rays=0.05)  # everything 10 cm away, far from the landmark
    a = ac.act(blocked)
    assert ac.mode == "avoid"
    assert a[0] == pytest.approx(0.0) and abs(a[1]) > 0  # turns away on the spot
    assert ac.observe(Transition(blocked, a, 0.0, blocked, False, False, {})) == {}
    assert not ac.w.any() and not ac.z.any()


def test_lost_landmark_dead_reckoning_then_search():
    ac = small(memory_steps=2)
    ac.reset()
    ac.act(obs_at(0.5, 0.2))
    lost = obs_at(0.5, 0.2)
    lost[:6] = 0.0
    for _ in range(2):
        ac.act(lost)
        assert ac.mode == "actor"  # the remembered position stands in
    ac.act(lost)
    assert ac.mode == "search" and ac.searching
    ac.act(obs_at(0.5, 0.2))
    assert not ac.searching


def test_bad_config_values():
    with pytest.raises(ConfigError):
        small(guidance_mode="sometimes")
    with pytest.raises(ConfigError):
        small(guidance_target="nowhere")
    with pytest.raises(ConfigError):
        small(guidance_motion="telepathy")


def test_checkpoint_round_trip(tmp_path: Path):
    ac = PlaceCellActorCritic(ActorCriticConfig(init_scale=0.3), LAYOUT, np.random.default_rng(3))
    ac.samples = 17
    path = tmp_path / "ac.npz"
    save_checkpoint(
        path,
        Checkpoint(
            "actor_critic", "approach", ac.state_dict(), LAYOUT, extra={"learner": ac.extra_state()}
        ),
    )
    ck = load_checkpoint(path, learner="actor_critic", phase="approach")
    other = PlaceCellActorCritic(ActorCriticConfig(), LAYOUT, np.random.default_rng(9))
    other.load_state_dict(ck.weights)
    other.load_extra_state(ck.extra["learner"])
    assert np.array_equal(other.w, ac.w) and np.array_equal(other.z, ac.z)
    assert other.samples == 17
    o = obs_at(2.0, 1.0)
    ac.reset()
    other.reset()
    assert np.array_equal(ac.act(o, explore=True), other.act(o, explore=True))  # same rng too
    with pytest.raises(CheckpointError):
        small().load_state_dict(ck.weights)  # a 3 x 3 grid cannot take 25 x 25 cells


SMALL_WORLD = """
name: small
world:
  arena: {size: [4.0, 4.0]}
  robot: {start: random}
  table: {position: [1.2, 0.0], yaw_deg: 0}
  landmark: {colour: red}
"""


@pytest.mark.slow
def test_short_training_run_learns(tmp_path: Path):
    """In a 4 x 4 m world with short episodes, a few training episodes lift the greedy
    success on held-out seeds clearly above the untrained learner's (same seeds)."""
    from hybrid_nav.scenario import load_scenario
    from hybrid_nav.tasks import make_env

    path = tmp_path / "small.yaml"
    path.write_text(SMALL_WORLD)
    env = make_env("approach", load_scenario(path).world, max_steps=40)
    try:
        cfg = ActorCriticConfig(actor_lr=0.3)
        ac = PlaceCellActorCritic(cfg, LAYOUT, np.random.default_rng(0))
        held_out = range(500, 512)

        def greedy() -> float:
            return float(
                np.mean(
                    [ac.run_episode(env, s, explore=False, learn=False).success for s in held_out]
                )
            )

        before = greedy()
        for ep in range(25):
            ac.run_episode(env, ep)
        after = greedy()
    finally:
        env.close()
    assert ac.samples > 100
    assert after >= before + 0.3, (before, after)
