"""The modular actor-critic (``mac``, Muse & Wermter 2009) and the pan/tilt camera it sees through:
scenario keys, the camera's geometry on both platforms, the modules' equations, a short run that
learns, the checkpoint through the learned-controller path, the CLI's errors and the leaf in the
lecture tree."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from hybrid_nav.cli import main
from hybrid_nav.controllers.base import available, make_controller
from hybrid_nav.neural.base import Transition, learner_class
from hybrid_nav.neural.checkpoint import load_checkpoint
from hybrid_nav.neural.mac import MacConfig, ModularActorCritic
from hybrid_nav.neural.train import TrainOptions, episode_seed, train
from hybrid_nav.scenario import PAN_TILT_PLATFORMS, ScenarioError, load_scenario, parse_scenario
from hybrid_nav.sensing.phases import PAN_TILT_APPROACH, PAN_TILT_LAYOUT
from hybrid_nav.tasks import make_env
from tests.helpers import ROOT

ENV_ID = "hybrid_nav/ApproachPanTilt-v0"


def world_of(platform: str, base: str = "planar", **robot):
    data = yaml.safe_load((ROOT / "scenarios" / f"mac_{platform}.yaml").read_text())
    data["world"]["robot"].update({"base": base, **robot})
    data["world"]["robot"]["noise"] = {"rays_m": 0.0, "image": 0.0, "odometry": 0.0}
    return parse_scenario(data, f"mac_{platform}", controllers=False).world


# ------------------------------------------------------------------------------ scenario keys
def test_platform_heights_agree_with_the_simulator():
    from hybrid_nav.sim.robot import PAN_TILT_PLATFORMS as SIM

    for name, (low, high, default) in PAN_TILT_PLATFORMS.items():
        assert SIM[name].height_range_m == (low, high)
        assert SIM[name].default_height_m == default


def test_camera_key_defaults_and_heights():
    data = {"world": {"robot": {"camera": {"kind": "pan_tilt", "platform": "aibo"}}}}
    cam = parse_scenario(data, controllers=False).world.robot.camera
    assert (cam.kind, cam.platform, cam.height_m) == ("pan_tilt", "aibo", 0.25)
    assert parse_scenario({}, controllers=False).world.robot.camera.kind == "omni"


@pytest.mark.parametrize(
    "camera, key, expected",
    [
        (
            {"kind": "pan_tilt", "platform": "aibo", "height_m": 1.1},
            "height_m",
            "between 0.15 and 0.4",
        ),
        ({"kind": "pan_tilt", "height_m": 0.3}, "height_m", "between 0.8 and 1.5"),
        ({"kind": "pan_tilt", "platform": "nao"}, "platform", "peoplebot or aibo"),
        ({"kind": "omni", "height_m": 1.0}, "height_m", "no height_m"),
        ({"kind": "fisheye"}, "kind", "omni or pan_tilt"),
    ],
)
def test_bad_camera_is_one_line_naming_the_key(camera, key, expected):
    with pytest.raises(ScenarioError) as err:
        parse_scenario({"world": {"robot": {"camera": camera}}}, "s.yaml", controllers=False)
    msg = str(err.value)
    assert "\n" not in msg and f"world.robot.camera.{key}" in msg and expected in msg, msg


def test_cli_bad_pan_tilt_height_exits_2_with_one_line(tmp_path, capsys):
    data = yaml.safe_load((ROOT / "scenarios" / "mac_aibo.yaml").read_text())
    data["world"]["robot"]["camera"]["height_m"] = 0.9
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "world.robot.camera.height_m" in err, err
    assert (
        main(
            ["eval", "approach", "--controller", "mac", "--scenario", str(path), "--episodes", "1"]
        )
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "between 0.15 and 0.4" in err, err


def test_cli_unknown_set_key_exits_2_with_one_line(tmp_path, capsys):
    rc = main(
        [
            "train",
            "mac",
            "--task",
            "approach",
            "--out",
            str(tmp_path / "o"),
            "--set",
            "no_such_option=1",
            "--quiet",
        ]
    )
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no_such_option" in err and "camera_rate" in err, err


# ------------------------------------------------------------------------------ the camera
@pytest.mark.parametrize("platform", ["peoplebot", "aibo"])
def test_pan_tilt_camera_sees_and_follows_the_landmark(platform):
    env = make_env("approach", world_of(platform), env_id=ENV_ID)
    try:
        w = env.world
        head = w.robot.pan_tilt
        assert head.platform.name == platform
        w.robot.reset_pose(-0.5, 0.0, 0.0)  # 2.5 m in front of the table, facing it
        head.reset()
        pt = env.pan_tilt.sense()
        assert pt.landmark.in_sight and abs(pt.x) < 0.1 and abs(pt.bearing_deg) < 3.0
        # the tall camera looks down on the plate, the short one up (camera alignments)
        elev = head.tilt_deg + env.pan_tilt.camera.model.elevation_of_pixel(
            *pt.landmark.centroid_px
        )
        assert (elev < 0) == (platform == "peoplebot")
        true = float(np.hypot(*(w.landmark_centre[:2] - env.pan_tilt.camera.eye()[:2])))
        assert abs(pt.range_m - true) < 0.25 * true, (pt.range_m, true)
        head.command(1.0, 0.0)  # pan left: the landmark moves right in the image
        w.step(12)
        moved = env.pan_tilt.sense()
        assert head.pan_deg == pytest.approx(6.0, abs=0.6)
        assert moved.x > pt.x + 0.1 and moved.bearing_deg == pytest.approx(pt.bearing_deg, abs=1.5)
        w.step(12)  # the rate command lapsed after one control period
        assert head.pan_deg == pytest.approx(6.0, abs=0.6)
    finally:
        env.close()


# ------------------------------------------------------------------------------ the modules
def test_registered_as_the_approach_controller_with_its_own_spec():
    assert ("approach", "mac") in available("approach")
    cls = learner_class("mac")
    assert cls.tasks == ("approach",) and cls.phase_specs == {"approach": "approach_pan_tilt"}
    ctrl = make_controller("approach", "mac")  # the shipped checkpoint
    assert ctrl.spec is PAN_TILT_APPROACH and ctrl.env_id == ENV_ID
    ctrl.reset(None)
    obs = np.zeros(len(PAN_TILT_LAYOUT), np.float32)
    obs[[0, 1, 2, 4, 5, 6, 7, 8]] = [1.0, 0.5, 0.0, 0.1, -0.1, 0.3, 0.95, 0.3]
    obs[9:28] = 1.0
    a = ctrl.act(obs)
    assert a.shape == (4,) and np.all(np.abs(a) <= 1.0)
    ck = load_checkpoint(ROOT / "hybrid_nav" / "checkpoints" / "mac_approach.npz")
    assert ck.obs_layout == list(PAN_TILT_LAYOUT) and ck.learner == "mac"


def test_camera_module_td_and_guidance_on_a_hand_example():
    agent = ModularActorCritic(MacConfig(), list(PAN_TILT_LAYOUT), np.random.default_rng(0))
    obs = np.zeros(len(PAN_TILT_LAYOUT), np.float32)
    obs[[0, 1, 2, 6, 7, 8]] = [1.0, 0.5, 0.0, 0.0, 1.0, 0.3]
    obs[9:28] = 1.0
    agent.act(obs, explore=True)
    _, jc, jb = agent._step
    nxt = obs.copy()
    nxt[1] = 0.4  # nearer the image centre: guidance +kappa for the camera's action
    f = agent.camera.place_cells(np.array([0.5, 0.0]))
    agent.observe(Transition(obs, np.zeros(4), 0.0, nxt, False, False, {}))
    c = agent.config
    # critic: delta = 0 + gamma C(s') - C(s) = 0 at zero weights; actor: +kappa (replace rule)
    assert np.allclose(agent.camera.w, 0.0)
    assert np.allclose(agent.camera.z[jc], c.actor_lr * c.guidance_kappa * f)
    # reaching the central window is R = 1, terminal for the camera's TD
    agent.act(nxt, explore=True)
    jc2 = agent._step[1]
    w_before = agent.camera.w.copy()
    f2 = agent.camera.place_cells(np.array([0.4, 0.0]))
    centred = nxt.copy()
    centred[1] = 0.05
    agent.observe(Transition(nxt, np.zeros(4), 0.0, centred, False, False, {}))
    delta = 1.0 - float(w_before @ f2)
    assert np.allclose(agent.camera.w, w_before + c.critic_lr * delta * f2)
    assert jc2 >= 0


def test_base_guidance_prefers_turning_to_a_landmark_off_to_the_side():
    agent = ModularActorCritic(MacConfig(), list(PAN_TILT_LAYOUT), np.random.default_rng(0))
    side = np.array([2.0 * math.cos(0.6), 2.0 * math.sin(0.6)])  # 34 degrees left, 2 m
    ahead = np.array([2.0, 0.05])
    forward = np.array([-0.04, 0.0])
    turn_left = 0.045  # one RL step
    rot = np.array(
        [[math.cos(turn_left), math.sin(turn_left)], [-math.sin(turn_left), math.cos(turn_left)]]
    )
    assert agent.base_guidance(side, side + forward) < 0  # driving on with it to the side
    assert agent.base_guidance(side, rot @ side) > 0  # turning towards it
    assert agent.base_guidance(ahead, ahead + forward) > 0  # driving at it


@pytest.mark.slow
def test_short_training_run_learns(tmp_path):
    """A few short episodes of the real task: the greedy modules after training keep the
    landmark in the image and reach the table more often than the untrained ones, on the same
    held-out seeds."""
    world = world_of("peoplebot")
    run = tmp_path / "run"
    train(
        TrainOptions(
            "mac",
            "approach",
            run,
            episodes=8,
            seed=3,
            worlds=[world],
            eval_every=100,
            eval_episodes=1,
            progress=False,
            max_episode_steps=150,
        )
    )
    ck = load_checkpoint(run / "checkpoint.npz")
    env = make_env("approach", world, env_id=ENV_ID, max_steps=150)
    trained = ModularActorCritic(MacConfig(), list(env.obs_layout), np.random.default_rng(0))
    trained.load_state_dict(ck.weights)
    fresh = ModularActorCritic(MacConfig(), list(env.obs_layout), np.random.default_rng(0))

    def score(agent):
        wins, seen = 0, 0
        for i in range(4):
            obs, info = env.reset(seed=episode_seed(99, i))
            agent.reset()
            for _ in range(150):
                obs, _, term, trunc, info = env.step(agent.act(obs, explore=False))
                seen += int(obs[0] > 0.5)
                if term or trunc:
                    break
            wins += int(info["is_success"])
        return wins, seen

    try:
        (w1, s1), (w0, s0) = score(trained), score(fresh)
    finally:
        env.close()
    assert w1 > w0 and w1 >= 3, (w1, w0, s1, s0)


# ------------------------------------------------------------------------------ in the tree
@pytest.mark.parametrize("platform", ["peoplebot", "aibo"])
def test_mac_leaf_approaches_in_the_lecture_tree(platform):
    from hybrid_nav.runner.episode import run_episode

    data = yaml.safe_load((ROOT / "scenarios" / f"mac_{platform}.yaml").read_text())
    data["world"]["robot"].update({"base": "planar", "start": [-0.2, -0.8, 20.0]})
    data["limits"] = {"max_sim_seconds": 12.0}
    sc = parse_scenario(data, f"mac_{platform}.yaml")
    assert sc.controllers.approach.name == "mac"
    res = run_episode(sc, seed=5, record_ticks=False)
    approach = [p for p in res.phases if p["name"] == "approach"]
    assert approach and approach[0]["status"] == "SUCCESS", res.phases


def test_scenarios_validate_and_tree_shows_the_mac_leaf(capsys):
    for platform in ("peoplebot", "aibo"):
        sc = load_scenario(ROOT / "scenarios" / f"mac_{platform}.yaml")
        assert sc.world.robot.camera.platform == platform
        assert main(["validate", str(ROOT / "scenarios" / f"mac_{platform}.yaml")]) == 0
    capsys.readouterr()
    assert main(["tree", str(ROOT / "scenarios" / "mac_aibo.yaml")]) == 0
    out = capsys.readouterr().out
    assert "--> approach" in out, out
    sc = load_scenario(ROOT / "scenarios" / "mac_aibo.yaml")
    ctrl = make_controller("approach", sc.controllers.approach.name)
    assert ctrl.name == "mac" and ctrl.spec is PAN_TILT_APPROACH
