"""Seed 002's feature-action homing: the Homing-v0 task, the learner, the home behaviour."""

from __future__ import annotations

import math

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from hybrid_nav.cli import main
from hybrid_nav.neural.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from hybrid_nav.neural.homing import HomingLearner, HomingLearnerConfig, seed_counts
from hybrid_nav.perception.histogram import colour_histogram, strip_histograms
from hybrid_nav.tasks import make_env
from hybrid_nav.tasks.homing import FORWARD, LEFT, RIGHT, STOP, HomingEnv


@pytest.fixture(scope="module")
def env() -> HomingEnv:
    e = make_env("homing")
    yield e
    e.close()


def test_histogram_bins_sum_to_one_per_channel():
    img = np.zeros((120, 160, 3), np.uint8)
    img[:60, :, 0] = 255
    h = colour_histogram(img, 2)
    assert h.shape == (384,)
    assert np.allclose(h.reshape(3, 128).sum(1), 1.0)
    assert h[127] == pytest.approx(0.5) and h[0] == pytest.approx(0.5)  # red: half 255, half 0
    img[:, :80, 1] = 255  # green on the left half only: the strips tell the side
    left, right = strip_histograms(img, 2, 2).reshape(2, 3, 128)
    assert left[1, 127] == pytest.approx(1.0) and right[1, 0] == pytest.approx(1.0)
    assert np.allclose(strip_histograms(img, 2, 1), colour_histogram(img, 2))


def test_task_snapshot_abduction_and_stop(env):
    assert isinstance(env, HomingEnv) and env.max_steps == 500
    assert env.home_rgb.shape == (120, 160, 3)  # the seed's 160 x 120 forward camera
    obs, info = env.reset(seed=3)
    assert obs.shape == (1536,) and np.allclose(obs[768:], env.home_hist)  # 2 strips x 384
    # the abduction (a U cut to a hook by the base's turn-rate limit) leaves the robot behind
    # the home and turned away from its heading
    assert 0.5 < info["home_distance_m"] < 1.3
    yaw = env.world.robot.pose()[2]
    assert abs(math.remainder(yaw - math.radians(env.cfg.home[2]), 2 * math.pi)) > math.radians(30)
    x0 = env.world.robot.pose()
    _, r, term, trunc, info = env.step(LEFT)
    assert not term and r == pytest.approx(-env.cfg.turn_cost, abs=0.003)  # + a little progress
    assert math.remainder(env.world.robot.pose()[2] - x0[2], 2 * math.pi) == pytest.approx(
        math.radians(env.cfg.turn_deg), abs=math.radians(3)
    )
    _, r, term, _, info = env.step(STOP)  # a stop away from home: a wrong goal, no reward
    assert term and info["wrong_stop"] and not info["is_success"] and r == 0.0
    # the next episode abducts from where the stop left the robot: seeded, reproducible
    a = make_env("homing")
    b = make_env("homing")
    try:
        for e in (a, b):
            e.reset(seed=5)
            e.step(FORWARD)
            e.step(STOP)
            e.reset(seed=6)
        assert np.allclose(a.world.robot.pose(), b.world.robot.pose())
    finally:
        a.close()
        b.close()


def _run(learner: HomingLearner, env: HomingEnv, seeds: range, learn: bool) -> list:
    return [learner.run_episode(env, s, explore=learn, learn=learn) for s in seeds]


@pytest.mark.slow  # 20 training and 24 evaluation episodes: about 45 s on one core
def test_short_training_beats_the_untrained_network_on_the_same_seeds():
    """PCA episode, then 20 short training episodes; the greedy policy on 12 held-out seeds
    earns a higher mean return (costs, the similarity's approach terms, the goal reward) than
    the same network before its training episodes (same PCA layer, same start poses). With 6
    episodes and 4 seeds the outcome turned on the sensors' noise draws (both ways)."""
    # the network's own learning: the compass's +-90 degree look round would take half of
    # these 100-step episodes (with it, bench figures: README's homing section)
    cfg = HomingLearnerConfig(
        episodes=20, decay_start=6, explore_steps=150, scan_stop_quantile=0.0, compass_span=0
    )
    env = HomingEnv(max_steps=100)
    try:
        learner = HomingLearner(cfg, env.obs_layout, np.random.default_rng(0))
        learner.pretrain(env)
        before = dict(theta=learner.theta.copy(), w=learner.w.copy())
        for ep in range(cfg.episodes):
            learner.run_episode(env, 100 + ep)
        after = dict(theta=learner.theta.copy(), w=learner.w.copy())
        assert not np.allclose(before["theta"], after["theta"])

        def score(weights):
            learner.theta, learner.w = weights["theta"].copy(), weights["w"].copy()
            env._episodes = 0  # every evaluation starts from the same first pose
            stats = _run(learner, env, range(9000, 9012), learn=False)
            return float(np.mean([s.ret for s in stats])), np.mean([s.success for s in stats])

        (r0, s0), (r1, s1) = score(before), score(after)
        assert r1 > r0, (r0, s0, r1, s1)
    finally:
        env.close()


def test_seed_counts_follow_the_seed():
    from hybrid_nav.neural.base import EpisodeStats

    stats = (
        [EpisodeStats(10, 0, True, {"wrong_stop": 0.0, "timeout": 0.0})] * 36
        + [EpisodeStats(50, 0, False, {"wrong_stop": 1.0, "timeout": 0.0})] * 2
        + [EpisodeStats(500, 0, False, {"wrong_stop": 0.0, "timeout": 1.0})] * 2
    )
    c = seed_counts(stats)
    assert c["goal_identification"] == pytest.approx(1 - 2 / 38)  # seed: 94.7 %
    assert c["efficacy"] == pytest.approx(0.9)  # seed: 90 %


@pytest.mark.slow
def test_checkpoint_round_trip(tmp_path, env):
    learner = HomingLearner(HomingLearnerConfig(), env.obs_layout, np.random.default_rng(1))
    learner.fit_pca(np.random.default_rng(2).random((50, learner.n_hist)))
    path = tmp_path / "h.npz"
    save_checkpoint(
        path, Checkpoint("homing", "homing", learner.state_dict(), obs_layout=env.obs_layout)
    )
    ck = load_checkpoint(path, learner="homing", phase="homing", obs_layout=env.obs_layout)
    other = HomingLearner(HomingLearnerConfig(), env.obs_layout, np.random.default_rng(9))
    other.load_state_dict(ck.weights)
    obs = env.reset(seed=1)[0]
    assert int(other.act(obs, explore=False)) == int(learner.act(obs, explore=False))
    assert other.features(obs)[1] == pytest.approx(learner.features(obs)[1])


@pytest.mark.slow
def test_scan_stop_calibrated_from_the_exploratory_walk(tmp_path, env):
    """The scan's goal test: max(scan_stop, NRB quantile over the walk + margin), kept in the
    checkpoint; a checkpoint without it falls back to the config's scan_stop."""
    cfg = HomingLearnerConfig(scan_stop_quantile=0.99, scan_stop_margin=0.3)
    learner = HomingLearner(cfg, env.obs_layout, np.random.default_rng(1))
    rng = np.random.default_rng(2)
    phis = rng.random((60, learner.n_hist))
    learner.fit_pca(phis)
    nrb = learner.nrb_of_phi(phis)
    obs = np.concatenate([rng.random(learner.n_hist) * 0.1, np.zeros(learner.n_hist)])
    assert learner.nrb_of_phi(learner.phi(obs)[None])[0] == pytest.approx(
        learner.features(obs)[1]
    )  # the same eq. (3)
    broad = max(0.5, float(np.quantile(nrb, 0.99)) + 0.3)
    assert learner.calibrate_scan_stop(phis) == pytest.approx(broad)
    learner.calibrate_scan_stop(np.ones((5, learner.n_hist)))  # NRB 1 everywhere: strict
    assert learner.scan_stop == pytest.approx(1.3)
    weights = learner.state_dict()
    other = HomingLearner(cfg, env.obs_layout, np.random.default_rng(9))
    other.load_state_dict(weights)
    assert other.scan_stop == pytest.approx(1.3)
    del weights["scan_stop"]
    other.load_state_dict(weights)
    assert other.scan_stop == 0.5
    off = HomingLearner(
        HomingLearnerConfig(scan_stop_quantile=0.0), env.obs_layout, np.random.default_rng(1)
    )
    off.fit_pca(phis)
    assert off.calibrate_scan_stop(phis) == 0.5


def test_bad_set_key_is_one_line_exit_2(tmp_path, capsys):
    code = main(
        ["train", "homing", "--task", "homing", "--out", str(tmp_path), "--set", "no_such_key=1"]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "no_such_key" in err


@pytest.mark.slow
def test_home_behaviour_in_a_tree_returns_to_the_remembered_place():
    """remember_home at the start, back off 0.6 m (retreat), then home with the shipped
    checkpoint: the robot ends nearer the remembered place than the retreat left it."""
    from hybrid_nav.behaviours import registry
    from hybrid_nav.behaviours.base import reset_blackboard
    from hybrid_nav.runner.sim_episode import SimEpisode
    from hybrid_nav.scenario import load_scenario, packaged_scenario
    from hybrid_nav.sim.world import World

    scenario = load_scenario(packaged_scenario("homing"), controllers=False)
    world = World(scenario.world)
    try:
        x, y, yaw = scenario.world.robot.start
        world.robot.reset_pose(x, y, math.radians(yaw))
        ctx = SimEpisode(world, {})
        reset_blackboard(ctx)
        root = py_trees.composites.Sequence(
            "go and come back",
            memory=True,
            children=[
                registry.make("remember_home"),
                registry.make("retreat", distance_m=0.6),
                registry.make("home", max_steps=120),
            ],
        )
        tree = py_trees.trees.BehaviourTree(root)
        away = None
        for _ in range(4000):
            tree.tick()
            world.step(12)
            if root.children[1].status == Status.SUCCESS and away is None:
                away = math.dist(world.robot.pose()[:2], (x, y))
            if root.status in (Status.SUCCESS, Status.FAILURE):
                break
        end = math.dist(world.robot.pose()[:2], (x, y))
        assert away is not None and away > 0.4
        assert root.status == Status.SUCCESS and end < away and end < 0.5, (away, end)
        assert py_trees.blackboard.Blackboard.get("/home_snapshot")["hist"].shape == (768,)
    finally:
        reset_blackboard(None)
        world.close()


def test_goal_tests_and_no_reversal():
    """The goal test fires at NRB >= psi_upper, and just after a forward step lowered NRB from
    a peak >= psi_peak (not after a turn, not below psi_peak); the greedy policy never takes
    the turn that undoes the last one."""
    learner = HomingLearner(
        HomingLearnerConfig(psi_peak=0.55, scan_trigger=0.0, compass_span=0),
        [f"x{i}" for i in range(8)],
        np.random.default_rng(0),
    )
    learner.fit_pca(np.random.default_rng(1).random((40, 4)))
    seq: list[float] = []
    learner.features = lambda obs, kappa=None: (np.zeros(learner.pca_omega.shape[0]), seq.pop(0))
    learner.theta[:] = 0.0
    learner.theta[:, -1] = [-1.0, 1.0, 0.9]  # greedy: left, then right
    learner.w[:] = 1.0
    obs = np.zeros(8)

    def run(nrbs: list[float], forced: list[int | None]) -> list[int]:
        learner.reset()
        seq[:] = list(nrbs)
        out = []
        for f in forced:
            a = int(learner.act(obs, explore=False))
            out.append(a)
            if f is not None:  # pretend the robot took motion f (the test drives the memory)
                learner._last_action = f
        return out

    assert run([0.2, 0.9], [None, None]) == [LEFT, STOP]  # psi_upper 0.88
    assert run([0.6, 0.5], [FORWARD, None]) == [LEFT, STOP]  # past a peak >= 0.55
    assert run([0.6, 0.5], [LEFT, None])[1] != STOP  # NRB fell on a turn: no peak test
    assert run([0.5, 0.4], [FORWARD, None])[1] != STOP  # peak below psi_peak
    # no reversal: greedy is left; after a right turn (say an exploratory one) left would undo
    # it, so the robot goes on turning right; without the rule it turns back left
    assert run([0.2, 0.2], [RIGHT, None]) == [LEFT, RIGHT]
    learner.config.no_reversal = False
    assert run([0.2, 0.2], [RIGHT, None]) == [LEFT, LEFT]


def test_heading_scan_near_home():
    """After a forward step to NRB >= scan_trigger the robot looks round (2 motions right, 4
    left), turns back to the heading of the largest NRB and stops there if it is >= scan_stop,
    else steps forward."""
    learner, seq = _scan_learner()

    def run(values: list[float]) -> list[int]:
        learner.reset()
        seq[:] = list(values)
        return [int(learner.act(np.zeros(8), explore=False)) for _ in values]

    # headings 0, -1, -2, -1, 0, +1, +2: best +1 (0.55): back one right, stop
    assert run([0.2, 0.4, 0.45, 0.3, 0.44, 0.4, 0.55, 0.5, 0.55]) == [
        FORWARD,
        RIGHT,
        RIGHT,
        LEFT,
        LEFT,
        LEFT,
        LEFT,
        RIGHT,
        STOP,
    ]
    # best -1 (0.45 < scan_stop): back three right, then forward
    assert run([0.2, 0.4, 0.45, 0.3, 0.44, 0.4, 0.3, 0.2, 0.3, 0.4, 0.45]) == [
        FORWARD,
        RIGHT,
        RIGHT,
        LEFT,
        LEFT,
        LEFT,
        LEFT,
        RIGHT,
        RIGHT,
        RIGHT,
        FORWARD,
    ]
    # below scan_trigger: no scan
    assert run([0.2, 0.3, 0.3]) == [FORWARD] * 3


FIRST_COMPASS = [RIGHT, RIGHT, LEFT, LEFT, LEFT, LEFT, RIGHT, RIGHT, RIGHT, RIGHT, FORWARD, FORWARD]
"""The first compass look-round of :func:`_first_compass`: best at heading -2, back four right,
then forward."""


def _first_compass(learner: HomingLearner, sims: list[float]) -> list[int]:
    """The learner's network says forward; its compass similarity (whatever the caller's mocks
    pop from ``sims``) at headings 0, -1, -2, -1, 0, +1, +2 is largest (0.6) at -2; 12 acts."""
    learner.theta[:] = 0.0
    learner.theta[:, -1] = [1.0, -1.0, -1.0]  # the network's choice: forward
    learner.w[:] = 1.0
    learner.reset()
    sims[:] = [0.3, 0.4, 0.6, 0.4, 0.3, 0.2, 0.1, 0.2, 0.3, 0.4, 0.5, 0.5]
    return [int(learner.act(np.zeros(8), explore=False)) for _ in range(12)]


def test_compass_scan_at_the_start_and_when_lost():
    """At an episode's start the robot looks round +-compass_span motions (right, then left),
    turns back to the heading where the compass similarity (mean phi, eq. 1) was largest and
    steps forward; after compass_patience steps without a new best it looks round again."""
    cfg = HomingLearnerConfig(scan_trigger=0.0, compass_span=2, compass_patience=4)
    learner = HomingLearner(cfg, [f"x{i}" for i in range(8)], np.random.default_rng(0))
    learner.fit_pca(np.random.default_rng(1).random((40, 4)))
    sims: list[float] = []
    learner.features = lambda obs, kappa=None: (np.zeros(learner.pca_omega.shape[0]), 0.1)
    learner.phi = lambda obs: np.full(4, sims.pop(0))
    assert _first_compass(learner, sims) == FIRST_COMPASS
    # no new best (0.6) for compass_patience steps: lost, a second look round
    sims[:] = [0.5, 0.5, 0.5, 0.5]
    acts = [int(learner.act(np.zeros(8), explore=False)) for _ in range(4)]
    assert acts == [FORWARD, FORWARD, RIGHT, RIGHT]
    learner.config.compass_span = 0  # off: the network drives from the first step
    learner.reset()
    sims[:] = [0.3] * 3
    assert [int(learner.act(np.zeros(8), explore=False)) for _ in range(3)] == [FORWARD] * 3


@pytest.mark.slow
def test_compass_turns_the_abducted_robot_towards_the_home_heading(env):
    """The abduction leaves the robot turned 35-85 degrees from the home heading; an untrained
    network with the compass scan faces within 25 degrees of it after the scan, from the
    robot's own camera alone (the heading is read from the simulator only to score)."""
    cfg = HomingLearnerConfig(explore_steps=60, explore_replay=0, scan_trigger=0.0)
    learner = HomingLearner(cfg, env.obs_layout, np.random.default_rng(2))
    learner.pretrain(env)
    home_yaw = math.radians(env.cfg.home[2])
    for seed in (11, 12):
        obs, _ = env.reset(seed=seed)
        learner.reset()
        off0 = abs(math.remainder(env.world.robot.pose()[2] - home_yaw, 2 * math.pi))
        for _ in range(5 * cfg.compass_span + 2):  # a scan of +-span, then the turn back
            a = int(learner.act(obs, explore=False))
            assert a != STOP, seed
            if a == FORWARD:  # the scan ends with a step forward on the best heading
                break
            obs = env.step(a)[0]
        else:
            raise AssertionError(f"seed {seed}: the compass scan never ended in a step forward")
        off = abs(math.remainder(env.world.robot.pose()[2] - home_yaw, 2 * math.pi))
        assert off0 > math.radians(30) and off < math.radians(25), (seed, off0, off)


def _scan_learner(**kw: float) -> tuple[HomingLearner, list[float]]:
    """A learner whose NRB is a scripted sequence and whose network says forward (the face
    test off unless ``face_yaw_max_deg`` is given: these rays are no straight face)."""
    cfg = HomingLearnerConfig(
        psi_peak=0.0,
        scan_trigger=0.35,
        scan_stop=0.5,
        scan_span=2,
        compass_span=0,
        **{"face_yaw_max_deg": 0.0, **kw},
    )
    learner = HomingLearner(cfg, [f"x{i}" for i in range(8)], np.random.default_rng(0))
    learner.fit_pca(np.random.default_rng(1).random((40, 4)))
    seq: list[float] = []
    learner.features = lambda obs, kappa=None: (np.zeros(learner.pca_omega.shape[0]), seq.pop(0))
    learner.theta[:] = 0.0
    learner.theta[:, -1] = [1.0, -1.0, -1.0]  # the network's choice: forward
    learner.w[:] = 1.0
    return learner, seq


BEARINGS = np.arange(-90.0, 91.0, 10.0)
HOME_RAYS = np.where(np.abs(BEARINGS) <= 20, 0.8, 2.0)  # the table 0.8 m ahead, as at home


def _run_scan(learner: HomingLearner, seq: list[float], ahead_m: float | None) -> list[int]:
    """Forward, a scan whose best heading (0.45) is under scan_stop 0.5, then the decision,
    with the distance ahead ``ahead_m`` (None: no range rays)."""
    learner.reset()
    values = [0.2, 0.4, 0.45, 0.3, 0.44, 0.4, 0.3, 0.2, 0.3, 0.4, 0.45]
    seq[:] = values + [0.2] * 60
    if ahead_m is None:
        learner.sense_ranges(None, None, None)
    else:
        learner.sense_ranges(np.minimum(HOME_RAYS, ahead_m), HOME_RAYS, BEARINGS)
    return [int(learner.act(np.zeros(8), explore=False)) for _ in values]


def test_range_snapshot_accepts_a_scan_just_under_scan_stop_at_the_home_distance():
    """The scan's best NRB 0.45 is under scan_stop 0.5: without range rays, or with the
    distance ahead far from the snapshot's, the robot steps forward (the overshoot); with it
    within range_stop_tol of the snapshot's (0.8 m) and NRB >= scan_stop - range_stop_slack,
    it stops. range_stop_slack 0: off."""
    learner, seq = _scan_learner(range_stop_slack=0.08, range_stop_tol=0.2, past_home_margin=0)
    scan = [FORWARD, RIGHT, RIGHT, LEFT, LEFT, LEFT, LEFT, RIGHT, RIGHT, RIGHT]
    assert _run_scan(learner, seq, None) == scan + [FORWARD]
    assert _run_scan(learner, seq, 0.75) == scan + [STOP]
    assert _run_scan(learner, seq, 0.45) == scan + [FORWARD]  # 0.35 m short: not here
    learner.config.range_stop_slack = 0.03  # 0.45 < 0.5 - 0.03
    assert _run_scan(learner, seq, 0.75) == scan + [FORWARD]
    learner.config.range_stop_slack = 0.0
    assert _run_scan(learner, seq, 0.75) == scan + [FORWARD]


def test_past_home_the_robot_turns_round_drives_back_and_turns_round_again():
    """A scan ending on its best heading with the distance ahead 0.4 m short of the snapshot's
    (past home, facing the table): turn round (turn_round motions), forward
    ceil((0.4 + past_home_extra_m) / step_m) steps, turn round again; at most past_home_max
    times an episode, and only after a near-home scan whose best came within past_home_near
    of scan_stop. past_home_margin 0: off, the robot steps forward into the table."""
    learner, seq = _scan_learner(
        range_stop_slack=0.0,
        past_home_margin=0.25,
        past_home_extra_m=0.2,
        turn_round=4,
        past_home_max=1,
    )
    scan = [FORWARD, RIGHT, RIGHT, LEFT, LEFT, LEFT, LEFT, RIGHT, RIGHT, RIGHT]
    acts = _run_scan(learner, seq, 0.4)
    acts += [int(learner.act(np.zeros(8), explore=False)) for _ in range(4 + 4 + 4)]
    assert acts[:-1] == scan + [LEFT] * 4 + [FORWARD] * 4 + [LEFT] * 4
    assert learner._backoffs == 1
    assert _run_scan(learner, seq, 0.7) == scan + [FORWARD]  # 0.1 m short: not past home
    learner.config.past_home_near = 0.02  # the scan's best 0.45 was not near scan_stop 0.5
    assert _run_scan(learner, seq, 0.4) == scan + [FORWARD]
    learner.config.past_home_margin = 0.0
    assert _run_scan(learner, seq, 0.4) == scan + [FORWARD]


@pytest.mark.parametrize("max_backoffs", [1, 2])
def test_past_home_backs_off_at_most_past_home_max_times_an_episode(max_backoffs):
    """After a back-off, the next action is the network's (forward); a second scan past home
    in the same episode backs off again only while past_home_max allows."""
    learner, seq = _scan_learner(
        range_stop_slack=0.0,
        past_home_margin=0.25,
        past_home_extra_m=0.2,
        turn_round=4,
        past_home_max=max_backoffs,
    )
    _run_scan(learner, seq, 0.4)
    after = [int(learner.act(np.zeros(8), explore=False)) for _ in range(13)]
    assert after[-1] == FORWARD and learner._backoffs == 1
    values = [0.2, 0.4, 0.45, 0.3, 0.44, 0.4, 0.3, 0.2, 0.3, 0.4, 0.45]
    seq[:] = values + [0.2] * 60  # the same episode: another pass, a scan ending past home
    learner.sense_ranges(np.minimum(HOME_RAYS, 0.4), HOME_RAYS, BEARINGS)
    second = [int(learner.act(np.zeros(8), explore=False)) for _ in values]
    assert second[-1] == (LEFT if max_backoffs > 1 else FORWARD)
    assert learner._backoffs == min(2, max_backoffs)


def test_task_info_carries_the_range_rays_now_and_at_the_snapshot(env):
    """The range snapshot's sensor: every info has the rays now and the home pose's; at the
    home the distance ahead is the table's, and a step forward shortens it by the step."""
    hx, hy, hyaw = env.cfg.home
    _, info = env.reset(seed=3)
    home = np.asarray(info["home_ranges_m"])
    ahead = np.abs(np.asarray(info["ray_bearings_deg"])) <= 10
    assert home[ahead].min() < 1.2  # the table the snapshot faces
    env.world.robot.reset_pose(hx, hy, math.radians(hyaw))
    env.world.step(2)
    info = env.step(FORWARD)[4]
    d = home[ahead].min() - np.asarray(info["ranges_m"])[ahead].min()
    assert abs(d - env.cfg.forward_m) < 0.05, d


def test_a_checkpoint_from_before_the_compass_and_the_range_snapshot_acts_as_trained(tmp_path):
    """A file whose stored config lacks compass_span / past_home_margin (written before those
    mechanisms) loads with them off (``load_homing_learner``, the ``home`` behaviour's loader;
    ``eval`` completes a stored config with the same ``checkpoint_config``), instead of taking
    the new defaults; a file that names them keeps its values."""
    from hybrid_nav.neural.checkpoint import shipped_checkpoint
    from hybrid_nav.neural.homing import load_homing_learner

    shipped = load_checkpoint(shipped_checkpoint("homing", "homing"))
    assert shipped.config["past_home_margin"] > 0 and shipped.config["compass_span"] > 0
    newer = ("compass_span", "past_home_margin", "return_to_best", "face_yaw_max_deg")
    old = {k: v for k, v in shipped.config.items() if k not in newer}
    path = tmp_path / "old_homing.npz"
    save_checkpoint(
        path,
        Checkpoint(
            learner="homing",
            phase="homing",
            weights=shipped.weights,
            obs_layout=shipped.obs_layout,
            config=old,
        ),
    )
    agent = load_homing_learner(str(path))
    assert agent.config.compass_span == 0 and agent.config.past_home_margin == 0
    assert agent.config.return_to_best == 0 and agent.config.face_yaw_max_deg == 0
    now = load_homing_learner()
    assert now.config.compass_span == shipped.config["compass_span"]
    assert now.config.past_home_margin == shipped.config["past_home_margin"]
    assert HomingLearner.checkpoint_config(old)["past_home_margin"] == 0


def _lost_walk(
    return_to_best: int, compass_span: int = 2
) -> list[tuple[int, tuple[float, float, float], bool]]:
    """A robot whose compass similarity (mean phi) peaks where it starts, at heading 0, and
    falls with the distance from there and the heading off 0; its network drives forward, away.
    Odometry is the motions' kinematics (0.15 m, 7.5 degrees). Returns (motion, pose before,
    whether the compass look-round runs)."""
    cfg = HomingLearnerConfig(
        scan_trigger=0.0,
        compass_span=compass_span,
        compass_patience=4,
        past_home_margin=0.0,
        return_to_best=return_to_best,
    )
    learner = HomingLearner(cfg, [f"x{i}" for i in range(8)], np.random.default_rng(0))
    learner.fit_pca(np.random.default_rng(1).random((40, 4)))
    pose = [0.0, 0.0, 0.0]

    def phi(obs: np.ndarray) -> np.ndarray:
        return np.full(4, 0.9 - 0.2 * math.hypot(pose[0], pose[1]) - 0.1 * abs(pose[2]))

    learner.features = lambda obs, kappa=None: (np.zeros(learner.pca_omega.shape[0]), 0.1)
    learner.phi = phi
    learner.theta[:] = 0.0
    learner.theta[:, -1] = [1.0, -1.0, -1.0]  # the network's choice: forward
    learner.w[:] = 1.0
    learner.reset()
    out = []
    for _ in range(80):
        learner.sense_odometry(tuple(pose))
        before = tuple(pose)
        a = int(learner.act(np.zeros(8), explore=False))
        out.append((a, before, learner._compass))
        if a == FORWARD:
            pose[0] += 0.15 * math.cos(pose[2])
            pose[1] += 0.15 * math.sin(pose[2])
        elif a in (LEFT, RIGHT):
            pose[2] = math.remainder(
                pose[2] + math.radians(7.5 if a == LEFT else -7.5), 2 * math.pi
            )
    return out


def _second_compass_start(walk: list[tuple[int, tuple[float, float, float], bool]]) -> int:
    """The step where the second compass look-round starts."""
    starts = [i for i in range(1, len(walk)) if walk[i][2] and not walk[i - 1][2]]
    assert walk[0][2] and starts, "no second compass look-round"
    return starts[0]


def test_lost_robot_returns_to_the_best_place_by_odometry_before_looking_round():
    """Lost (no new best mean phi for compass_patience steps) 0.6 m from the episode's best
    place, the robot turns round, drives back there on odometry, turns to the best heading and
    looks round there; with return_to_best 0 it looks round where it got lost."""
    walk = _lost_walk(0)
    x, y, _ = walk[_second_compass_start(walk)][1]
    assert math.hypot(x, y) > 0.5
    walk = _lost_walk(1)
    i = _second_compass_start(walk)
    x, y, yaw = walk[i][1]
    assert math.hypot(x, y) < 0.12 and abs(math.degrees(yaw)) < 4.0, walk[i]
    turns = [a for a, _, compass in walk[:i] if not compass and a in (LEFT, RIGHT)]
    assert len(turns) >= 2 * 24 - 2  # turned round towards the best place, and back to 0


def _face_rays(psi_deg: float, face_m: float = 1.09, half_width_m: float = 0.4) -> np.ndarray:
    """Range rays of the 0.6 x 0.5 m base facing a 0.8 m wide face ``face_m`` ahead of the base
    centre, the robot turned ``psi_deg`` left of square to it (nothing else within 2 m)."""
    out = []
    for b in np.radians(BEARINGS):
        edge = min(0.305 / max(abs(math.cos(b)), 1e-9), 0.255 / max(abs(math.sin(b)), 1e-9))
        a = b + math.radians(psi_deg)
        r = face_m / math.cos(a) if math.cos(a) > 0.2 else math.inf
        ok = abs(r * math.sin(a)) <= half_width_m and r - edge < 2.0
        out.append(r - edge if ok else 2.0)
    return np.array(out)


def _face_scan(psi_deg: float, peak: float = 0.6, **kw: float) -> list[int]:
    """Forward, a near-home scan whose best heading (``peak``; scan_stop 0.5) then what the
    robot does, its rays seeing the snapshot's face turned ``psi_deg``."""
    learner, seq = _scan_learner(past_home_margin=0.0, **{"face_yaw_max_deg": 11.0, **kw})
    learner.reset()
    seq[:] = [0.2, 0.4, 0.39, 0.3, 0.38, peak, 0.3, 0.2, 0.3, 0.4] + [0.2] * 60
    learner.sense_ranges(_face_rays(psi_deg), _face_rays(0.0), BEARINGS)
    acts = []
    for _ in range(40):
        acts.append(int(learner.act(np.zeros(8), explore=False)))
        if acts[-1] == STOP:
            break
    return acts


def test_face_test_refuses_a_stop_turned_from_the_snapshot_and_sidesteps():
    """The range snapshot's face test: turned 5 degrees from the snapshot's face the scan's
    stop stands; turned 15 degrees (the aliased view beside the home) it is refused, and the
    robot turns to the snapshot's heading + 90 degrees, steps 0.3 m, turns back and scans."""
    assert _face_scan(5.0)[-1] == STOP
    acts = _face_scan(15.0)
    assert STOP not in acts
    i = acts.index(FORWARD, 2)  # the scan (rights, lefts, back to the best), then the sidestep
    assert acts[i - 11] != LEFT and acts[i - 10 : i] == [LEFT] * 10  # (90 - 15) / 7.5 turns
    assert acts[i : i + 2] == [FORWARD] * 2
    assert acts[i + 2 : i + 14] == [RIGHT] * 12 and acts[i + 14] == RIGHT  # then the scan
    assert _face_scan(15.0, face_yaw_max_deg=0.0)[-1] == STOP  # off: the stop stands
    acts = _face_scan(-15.0)  # turned right: the sidestep goes right
    i = acts.index(FORWARD, 2)
    # two rights back to the scan's best heading, then the sidestep's ten
    assert acts[i - 13] != RIGHT and acts[i - 12 : i] == [RIGHT] * 12
    assert acts[i + 2 : i + 14] == [LEFT] * 12


def test_beside_the_home_under_scan_stop_the_robot_sidesteps():
    """A near-home scan whose best (0.4) is under scan_stop 0.5 but within sidestep_near (0.2)
    of it, the face turned 15 degrees: the robot is beside the home, turned towards it, and
    steps over; turned 5 degrees, or the best far under scan_stop, it steps forward."""
    acts = _face_scan(15.0, peak=0.4)
    i = acts.index(FORWARD, 2)
    assert acts[i - 11] != LEFT and acts[i - 10 : i] == [LEFT] * 10
    assert acts[i : i + 2] == [FORWARD] * 2
    assert _face_scan(5.0, peak=0.4)[-1] == FORWARD
    assert LEFT not in _face_scan(15.0, peak=0.4, sidestep_near=0.05)[-12:]


def test_no_return_to_the_best_place_without_the_compass():
    """With the compass off (compass_span 0) there is no lost test to end a return on: the
    return stays off, and the network drives."""
    walk = _lost_walk(1, compass_span=0)
    assert [a for a, _, _ in walk] == [FORWARD] * len(walk)


def test_compass_on_nrb_a_ranks_headings_by_the_pca_similarity():
    """compass_similarity "nrb_a": the compass turns to the heading of the largest NRB_a (eq. 3
    through this run's PCA, approach_kappa wide), not mean phi."""
    cfg = HomingLearnerConfig(
        scan_trigger=0.0,
        compass_span=2,
        compass_patience=0,
        compass_similarity="nrb_a",
        return_to_best=0,
    )
    learner = HomingLearner(cfg, [f"x{i}" for i in range(8)], np.random.default_rng(0))
    learner.fit_pca(np.random.default_rng(1).random((40, 4)))
    n = learner.pca_omega.shape[0]
    sims: list[float] = []
    learner.features = lambda obs, kappa=None: (np.full(n, sims.pop(0)), 0.1)
    learner._nrb = lambda z, kappa: float(z[0]) if kappa == cfg.approach_kappa else 0.0
    learner.phi = lambda obs: np.full(4, 0.5)  # flat mean phi: it must not decide
    # (on the flat mean phi the scan's tie would keep heading +2 and step forward at once)
    assert _first_compass(learner, sims) == FIRST_COMPASS
