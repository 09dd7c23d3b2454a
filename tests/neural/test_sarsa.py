"""SARSA docking (neural/sarsa.py): the delta rule, Gaussian state activation, checkpoints, and a
short training run near the table that learns."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_nav.neural.base import learner_class
from hybrid_nav.neural.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from hybrid_nav.neural.sarsa import ACTING_FIELDS, SarsaConfig, SarsaDocking

LAYOUT = [f"obs[{i}]" for i in range(6)]


def _learner(**kw) -> SarsaDocking:
    return SarsaDocking(SarsaConfig(**kw), LAYOUT, np.random.default_rng(0))


def _obs(gap=0.2, normal=0.0, offset=0.0, seen=1.0, bump=0.0) -> np.ndarray:
    return np.array([gap, normal, 0.0, seen, offset, bump], dtype=np.float32)


def test_registered():
    assert learner_class("sarsa") is SarsaDocking


def test_delta_rule_hand_computed():
    lrn = _learner(supervised=False, gamma=0.9, lr=0.5)
    s, s2 = np.zeros(lrn.n_states), np.zeros(lrn.n_states)
    s[3], s2[7] = 1.0, 1.0
    lrn.W[2, 3] = 0.2  # Q(s, a=2) = 0.2
    lrn.W[4, 7] = 0.6  # Q(s', a'=4) = 0.6
    # (5) r = 0: delta = 0.9 * 0.6 - 0.2 = 0.34; (6) dW[2, 3] = 0.5 * 0.34 * 1
    delta = lrn.delta_rule(s, 2, 0.0, s2, 4)
    assert delta == pytest.approx(0.34)
    assert lrn.W[2, 3] == pytest.approx(0.2 + 0.17)
    assert lrn.W[4, 7] == pytest.approx(0.6)  # only the performed action's row, active state
    assert np.count_nonzero(lrn.W) == 2
    # (5) at the goal: delta = r - Q(s, a) = 1 - 0.37; W[2, 3] = 0.37 + 0.5 * 0.63
    delta = lrn.delta_rule(s, 2, 1.0, None, None)
    assert delta == pytest.approx(0.63)
    assert lrn.W[2, 3] == pytest.approx(0.685)
    # punishment is terminal too: delta = -1 - Q
    assert lrn.delta_rule(s2, 1, -1.0, None, None) == pytest.approx(-1.0)
    assert lrn.W[1, 7] == pytest.approx(-0.5)


def test_supervised_update_goes_towards_the_action_into_a_known_state():
    lrn = _learner(supervised=True, gamma=0.9, lr=1.0, known_threshold=0.5)
    s, s2 = np.zeros(lrn.n_states), np.zeros(lrn.n_states)
    s[0], s2[1] = 1.0, 1.0
    lrn.W[5, 1] = 0.8  # s' is known to lead to the goal (max_a Q = 0.8 > 0.5)
    # a' = 0 (exploratory, Q(s', 0) = 0), but the update uses the known state's value
    assert lrn.delta_rule(s, 3, 0.0, s2, 0) == pytest.approx(0.72)
    plain = _learner(supervised=False, gamma=0.9, lr=1.0)
    plain.W[5, 1] = 0.8
    assert plain.delta_rule(s, 3, 0.0, s2, 0) == pytest.approx(0.0)


def test_one_hot_state_is_unique_per_bin():
    lrn = _learner()
    seen = {
        lrn.state_index(_obs(g, math.radians(n), o))
        for g in (0.01, 0.05, 0.1, 0.2, 0.4, 0.8)
        for n in (-20, -8, -4, 0, 4, 8, 20)
        for o in (-0.2, -0.1, -0.04, 0.0, 0.04, 0.1, 0.2)
    }
    assert len(seen) == 6 * 7 * 7
    assert lrn.state_index(_obs(bump=1.0, gap=0.0)) not in seen
    assert lrn.state_index(_obs(seen=0.0)) >= lrn.n_seen
    assert max(seen) < lrn.n_seen


def test_hysteresis_keeps_a_bin_until_the_reading_passes_its_edge_by_the_margin():
    lrn = _learner(hysteresis_offset=0.01, hysteresis_normal_deg=1.0, hysteresis_gap=0.005)
    raw = _learner(hysteresis_offset=0.0, hysteresis_normal_deg=0.0, hysteresis_gap=0.0)
    # in line (offset bin -2..2 cm), then readings flickering across the 2 cm edge
    _, b = lrn.discretise(_obs(0.07, 0.0, 0.015))
    flicker = [0.025, 0.018, 0.029, 0.021]
    idx = []
    for o in flicker:
        i, b = lrn.discretise(_obs(0.07, 0.0, o), b)
        idx.append(i)
    assert len(set(idx)) == 1 and idx[0] == lrn.state_index(_obs(0.07, 0.0, 0.0))
    assert len({raw.state_index(_obs(0.07, 0.0, o)) for o in flicker}) == 2  # without: flicker
    i, b = lrn.discretise(_obs(0.07, 0.0, 0.031), b)  # past the edge by more than 1 cm
    assert i == lrn.state_index(_obs(0.07, 0.0, 0.04))
    i, b = lrn.discretise(_obs(0.07, 0.0, 0.012), b)  # and back: within 1 cm of the edge
    assert i == lrn.state_index(_obs(0.07, 0.0, 0.04))
    # the face angle: 2-degree edge, 1 degree margin
    _, b = lrn.discretise(_obs(0.07, math.radians(1.0), 0.0))
    i, b = lrn.discretise(_obs(0.07, math.radians(2.8), 0.0), b)
    assert i == lrn.state_index(_obs(0.07, 0.0, 0.0))
    # the bumper is discrete: touching changes the state at once, and so does leaving it
    i, b = lrn.discretise(_obs(0.0, 0.0, 0.0, bump=1.0), b)
    assert i == lrn.state_index(_obs(0.0, 0.0, 0.0, bump=1.0))
    i, b = lrn.discretise(_obs(0.03, 0.0, 0.0), b)
    assert i == lrn.state_index(_obs(0.03, 0.0, 0.0))
    # acting: the learner keeps the last reading's bins, and a new episode forgets them
    lrn.act(_obs(0.07, 0.0, 0.015), explore=False)
    assert lrn._sense(_obs(0.07, 0.0, 0.025)) == lrn.state_index(_obs(0.07, 0.0, 0.0))
    lrn.reset()
    assert lrn._sense(_obs(0.07, 0.0, 0.025)) == lrn.state_index(_obs(0.07, 0.0, 0.04))


def test_face_lost_has_states_of_its_own_by_landmark_bearing():
    lrn = _learner()
    found = lrn.state_index(_obs(gap=0.95, normal=0.0, offset=0.0))  # far, square, in line
    lost = [
        np.array([2.0, 0.0, math.radians(b), 1.0, 0.0, 0.0], dtype=np.float32)
        for b in (-40, -15, -5, 0, 5, 15, 40)
    ]
    idx = [lrn.state_index(o) for o in lost]
    unseen = lrn.state_index(np.array([2.0, 0.0, 0.0, 0.0, 0.0, 0.0], dtype=np.float32))
    assert len(set(idx + [unseen])) == 8 == lrn.n_lost
    assert found not in idx and unseen != found
    assert min(idx + [unseen]) >= lrn.n_seen + lrn.n_unseen and max(idx) < lrn.n_states
    g = _learner(gaussian=True).activation(lost[3])  # discrete: one-hot also with Gaussians
    assert g.sum() == 1.0 and g[idx[3]] == 1.0


@pytest.mark.parametrize(
    "obs",
    [
        _obs(),
        _obs(0.05, 0.05, -0.03),
        _obs(0.9, -0.4, 0.3),
        _obs(seen=0.0),
        _obs(0.0, 0.01, 0.01, bump=1.0),
    ],
)
def test_gaussian_activation_is_normalised_and_peaks_at_the_active_state(obs):
    lrn = _learner(gaussian=True, sigma_bins=1.0)
    s = lrn.activation(obs)
    assert s.shape == (lrn.n_states,)
    assert np.all(s >= 0)
    assert s.sum() == pytest.approx(1.0)
    assert int(np.argmax(s)) == lrn.state_index(obs)
    assert np.count_nonzero(s > 1e-3) > 1  # spread over neighbours, unlike one-hot
    one_hot = _learner(gaussian=False).activation(obs)
    assert one_hot.sum() == 1.0 and one_hot[lrn.state_index(obs)] == 1.0


def test_gaussian_width_follows_sigma():
    narrow = _learner(gaussian=True, sigma_bins=0.5).activation(_obs())
    wide = _learner(gaussian=True, sigma_bins=2.0).activation(_obs())
    assert narrow.max() > wide.max()


def test_checkpoint_round_trip(tmp_path):
    lrn = _learner()
    lrn.W = np.random.default_rng(3).normal(size=lrn.W.shape)
    path = tmp_path / "sarsa.npz"
    save_checkpoint(
        path,
        Checkpoint(
            "sarsa",
            "dock",
            lrn.state_dict(),
            LAYOUT,
            {"gamma": 0.9},
            0,
            {},
            {"learner": lrn.extra_state()},
        ),
    )
    ck = load_checkpoint(path, learner="sarsa", phase="dock", obs_layout=LAYOUT)
    other = _learner()
    other.load_state_dict(ck.weights)
    other.load_extra_state(ck.extra["learner"])
    np.testing.assert_array_equal(other.W, lrn.W)
    for obs in (_obs(), _obs(0.05, 0.1, 0.02), _obs(seen=0.0)):
        np.testing.assert_array_equal(other.act(obs, explore=False), lrn.act(obs, explore=False))


class _NearTable:
    """Dock-v0 with an easy start: 10-25 cm from the face, within 3 cm and 8 degrees."""

    def __init__(self, max_steps: int = 80) -> None:
        from hybrid_nav.tasks import make_env

        self.env = make_env("dock", max_steps=max_steps)
        self.world = self.env.world

    def reset(self, seed: int):
        rng = np.random.default_rng(seed)
        t, half = self.world.table, self.world.robot.geometry.base_length / 2
        x, y = t.to_world(-t.depth / 2 - rng.uniform(0.10, 0.25) - half, rng.uniform(-0.03, 0.03))
        yaw = t.yaw + math.radians(rng.uniform(-8.0, 8.0))
        return self.env.reset(seed=seed, options={"pose": (x, y, yaw)})

    def step(self, action):
        return self.env.step(action)


@pytest.mark.slow
def test_short_training_run_learns():
    env = _NearTable()
    seeds = range(900, 920)
    cfg = SarsaConfig(teacher_trials=6)  # supervised: six teacher trials, then its own

    def success(lrn):
        return np.mean([lrn.run_episode(env, s, explore=False, learn=False).success for s in seeds])

    untrained = SarsaDocking(cfg, LAYOUT, np.random.default_rng(1))
    base = success(untrained)
    lrn = SarsaDocking(cfg, LAYOUT, np.random.default_rng(1))
    lrn.pretrain(env)
    for ep in range(20):
        lrn.run_episode(env, 100 + ep)
    after = success(lrn)
    env.env.close()
    assert after >= base + 0.2, (base, after)  # seeded: 0.40 -> 0.65
    assert lrn.learning_steps > 0


def test_replay_memory_survives_a_checkpoint(tmp_path):
    lrn = _learner(replay_memory=2, gaussian=True)
    o1, o2, o3 = _obs(0.2, 0.05, 0.03), _obs(0.1, 0.02, 0.01), _obs(0.0, 0.0, 0.0, bump=1.0)

    def step(o, a, r, o2, moved):
        return (
            lrn.activation(o),
            a,
            r,
            None if o2 is None else lrn.activation(o2),
            moved,
            o.astype(float),
            None if o2 is None else o2.astype(float),
        )

    for trial in (
        [step(o1, 0, 0.0, o2, True), step(o2, 4, 1.0, None, True)],
        [step(o2, 1, 0.0, o3, True)],
        [step(o3, 2, -1.0, None, True)],
    ):
        lrn._trial = trial
        lrn.end_episode({})
    assert len(lrn.memory) == 2 and lrn.episodes_done == 3  # the oldest episode dropped
    path = tmp_path / "sarsa.npz"
    save_checkpoint(
        path,
        Checkpoint(
            "sarsa", "dock", lrn.state_dict(), LAYOUT, {}, 0, {}, {"learner": lrn.extra_state()}
        ),
    )
    ck = load_checkpoint(path)
    other = _learner(replay_memory=2, gaussian=True)
    other.load_state_dict(ck.weights)
    other.load_extra_state(ck.extra["learner"])
    assert other.episodes_done == 3 and other.beta() == lrn.beta()
    assert [len(t) for t in other.memory] == [len(t) for t in lrn.memory]
    for ta, tb in zip(lrn.memory, other.memory, strict=True):
        for sa, sb in zip(ta, tb, strict=True):
            np.testing.assert_allclose(sa[0], sb[0])
            assert sa[1:3] == sb[1:3] and (sa[3] is None) == (sb[3] is None)
    # the same replay from both: identical weights
    lrn.replay(lrn.memory, 1)
    other.replay(other.memory, 1)
    np.testing.assert_allclose(other.W, lrn.W)


def test_temperature_schedule_and_config_checks():
    from hybrid_nav.errors import ConfigError

    lrn = _learner(beta=10.0, beta_final=50.0, beta_episodes=4)
    assert lrn.beta() == 10.0
    lrn.episodes_done = 2
    assert lrn.beta() == pytest.approx(30.0)
    lrn.episodes_done = 9
    assert lrn.beta() == 50.0
    with pytest.raises(ConfigError):
        _learner(replay_next="sometimes")


def test_acting_soft_max_warms_in_a_state_decided_in_again_and_again():
    lrn = _learner(beta_final=100.0, revisit_free=3, revisit_decay=0.5)
    assert [lrn.acting_beta(v) for v in (0, 3, 4, 5)] == [100.0, 100.0, 50.0, 25.0]
    assert _learner(beta_final=70.0, revisit_free=0).acting_beta(50) == 70.0  # off
    # two states whose best actions differ by 0.1: near-greedy at first, then not
    obs = _obs(0.3, 0.0, 0.0)
    idx = lrn.state_index(obs)
    lrn.W[0, idx], lrn.W[1, idx] = 0.5, 0.4
    lrn.reset()
    picks = []
    for _ in range(40):  # each call decides anew (the state "changed": new episode bins)
        lrn._a = None
        lrn.act(obs, explore=False)
        picks.append(lrn._a)
    assert lrn._visits[idx] == 40
    assert set(picks[:3]) == {0} and 1 in picks[3:]


def test_gaussian_step_size_moves_q_like_one_hot():
    lrn = _learner(gaussian=True, lr=0.2)
    obs = _obs(0.07, 0.0, 0.0)
    s = lrn.activation(obs)
    lrn.delta_rule(s, 0, 1.0, None, None)
    assert float(lrn.W[0] @ s) == pytest.approx(0.2)
    raw = _learner(gaussian=True, lr=0.2, gaussian_lr_scaled=False)
    raw.delta_rule(s, 0, 1.0, None, None)
    assert float(raw.W[0] @ s) < 0.02


def test_sidestep_is_one_fixed_manoeuvre():
    from hybrid_nav.sim.robot import Robot

    lrn = _learner()
    n = lrn.sidestep_steps()
    cmds = np.array([lrn.command(4, _obs(), k) for k in range(n)], dtype=float)
    v, w = cmds[:, 0] * Robot.MAX_SPEED, cmds[:, 1] * Robot.MAX_TURN
    # integrate the unicycle: about 4 cm to the left, heading and gap unchanged
    x = y = th = 0.0
    for vk, wk in zip(v, w, strict=True):
        x, y, th = x + 0.1 * vk * math.cos(th), y + 0.1 * vk * math.sin(th), th + 0.1 * wk
    assert abs(th) < 1e-9 and abs(x) < 0.015 and 0.03 < y < 0.06
    right = np.array([lrn.command(5, _obs(), k) for k in range(n)], dtype=float)
    np.testing.assert_allclose(right[:, 1], -cmds[:, 1])
    # the learning step of a side-step ends when the manoeuvre is complete, not on a change
    assert not lrn._ends(True, n - 1, 4) and lrn._ends(False, n, 4)
    assert lrn._ends(True, lrn.config.min_hold, 0)
    arcs = _learner(lateral="arc")
    assert not arcs.is_sidestep(4) and arcs.command(4, _obs())[1] > 0


def test_shipped_checkpoint_is_the_default_train_command():
    """The shipped file is ``hybrid-nav train sarsa --task dock`` with every default (seed 0,
    the default config, the default episodes), so that command reproduces it."""
    from hybrid_nav.neural.base import config_to_dict
    from hybrid_nav.neural.checkpoint import shipped_checkpoint

    ck = load_checkpoint(shipped_checkpoint("sarsa", "dock"), learner="sarsa", phase="dock")
    # the fields that change only acting (hysteresis, the revisit schedule) came after it was
    # trained: it loads with their defaults; every other field is the default
    trained = {k: v for k, v in config_to_dict(SarsaConfig()).items() if k not in ACTING_FIELDS}
    assert {k: v for k, v in ck.config.items() if k not in ACTING_FIELDS} == trained
    assert set(ck.config) - set(trained) <= set(ACTING_FIELDS)
    assert ck.seed == 0
    assert ck.metrics["episodes"] == SarsaConfig().episodes
    lrn = SarsaDocking(SarsaConfig(), ck.obs_layout, np.random.default_rng(0))
    lrn.load_state_dict(ck.weights)  # the default state space fits the shipped weights
    # keep_best: W is the run's best evaluation's weights, W_train its last ones
    assert ck.config["keep_best"] and "W_train" in ck.weights
    best = ck.extra["learner"]["best"]
    assert 0 < best["episode"] <= ck.metrics["episodes"] and best["episodes"] > 0


@pytest.mark.slow
def test_training_is_deterministic_for_a_seed():
    """Same seed, same weights after teacher trials and episodes (what makes the default train
    command reproduce the shipped checkpoint bit for bit)."""
    env = _NearTable(max_steps=80)
    runs = []
    # the second run acts with other acting-only fields (hysteresis, revisit schedule): they
    # do not touch learning, so the weights are the same
    for acting in (
        {},
        {
            "hysteresis_offset": 0.03,
            "hysteresis_normal_deg": 3.0,
            "revisit_free": 1,
            "revisit_decay": 0.1,
        },
    ):
        lrn = SarsaDocking(
            SarsaConfig(teacher_trials=3, **acting), LAYOUT, np.random.default_rng(1)
        )
        lrn.pretrain(env)
        for ep in range(2):
            lrn.run_episode(env, 300 + ep)
        runs.append(lrn.W.copy())
    # an evaluation episode neither uses nor advances the training run's generator
    state = lrn.rng.bit_generator.state
    a = lrn.run_episode(env, 900, explore=False, learn=False)
    b = lrn.run_episode(env, 900, explore=False, learn=False)
    assert lrn.rng.bit_generator.state == state and (a.steps, a.success) == (b.steps, b.success)
    env.env.close()
    np.testing.assert_array_equal(runs[0], runs[1])
    assert np.count_nonzero(runs[0]) > 0


@pytest.mark.slow
def test_keep_best_exports_the_best_evaluated_weights_and_resumes_from_the_last():
    """``keep_best``: the checkpoint's W is the W of the best held-out evaluation (ties: the
    later), W_train the last; resuming trains on from W_train exactly; a learner that learns
    online (the tree) exports its present W."""
    from hybrid_nav.neural.base import Transition

    env = _NearTable(max_steps=60)
    cfg = SarsaConfig(teacher_trials=3)
    lrn = SarsaDocking(cfg, LAYOUT, np.random.default_rng(1))
    lrn.pretrain(env)
    ws, rates = [], []
    for k in range(3):  # as the trainer does: a training episode, then an evaluation
        lrn.run_episode(env, 300 + k)
        ws.append(lrn.W.copy())
        rates.append(
            float(
                np.mean(
                    [
                        lrn.run_episode(env, 900 + i, explore=False, learn=False).success
                        for i in range(4)
                    ]
                )
            )
        )
    assert len(set(rates)) > 1, rates  # seeded: the evaluations differ
    best = max(k for k in range(3) if rates[k] == max(rates))
    weights, extra = lrn.state_dict(), lrn.extra_state()
    np.testing.assert_array_equal(weights["W"], ws[best])
    np.testing.assert_array_equal(weights["W_train"], ws[-1])
    assert extra["best"] == {"episode": best + 1, "success": max(rates), "episodes": 4}

    other = SarsaDocking(cfg, LAYOUT, np.random.default_rng(99))
    other.load_state_dict(weights)
    other.load_extra_state(extra)
    np.testing.assert_array_equal(other.W, ws[best])  # the tree and the bench act with it
    lrn.run_episode(env, 303)  # resumed training goes on from the last weights
    other.run_episode(env, 303)
    np.testing.assert_array_equal(other.W, lrn.W)
    assert other.best == lrn.best

    lrn.config.keep_best = False
    last = lrn.state_dict()
    assert "W_train" not in last
    np.testing.assert_array_equal(last["W"], lrn.W)

    tree = SarsaDocking(cfg, LAYOUT, np.random.default_rng(2))
    tree.load_state_dict(weights)
    obs = _obs(0.2, 0.02, 0.01)
    tree.reset()
    action = tree.act(obs, explore=True)
    tree.observe(Transition(obs, action, 0.0, _obs(0.15, 0.02, 0.01), False, False, {}))
    tree.W[0, 0] += 1.0  # whatever it learns online is what it exports
    np.testing.assert_array_equal(tree.state_dict()["W"], tree.W)
    env.env.close()
