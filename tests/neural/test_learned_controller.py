"""Learned controllers: every learner of a controller phase, through the registry, the tree
(fake context), scenario and CLI errors for bad checkpoints, online learning and ``run --out``.

Parametrised over the learners registered in ``registry("learner")`` whose tasks
include a phase with a PhaseSpec (``actor_critic`` for approach, ``sarsa`` for dock); a
checkpoint is written from the learner itself (its real initial weights) or is the shipped one.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hybrid_nav.behaviours import make, reset_blackboard
from hybrid_nav.cli import main
from hybrid_nav.controllers.base import available, make_controller
from hybrid_nav.errors import CheckpointError
from hybrid_nav.neural.base import config_to_dict, learner_class
from hybrid_nav.neural.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from hybrid_nav.neural.controller import (
    LearnedController,
    learned_controller_specs,
    online_checkpoint_name,
)
from hybrid_nav.sensing.phases import APPROACH, phase_spec
from tests.behaviours.test_behaviours import PRESSED, FakeEpisode, landmark, ticker
from tests.helpers import ROOT

HEAVY = ("torch", "pybullet", "pybullet_data", "ompl")
"""Top-level packages that listing and validating must not import (torch only for a scenario
that names a torch learner)."""

TORCH_LEARNERS = ("cacla", "sac_her")
"""The learners built on torch: validating a scenario that names one may import torch."""

ENTRIES = [
    (e.phases[0], e.name)
    for e in learned_controller_specs()
    # learners that see the phase through the phase's own PhaseSpec (the modular
    # actor-critic sees the approach through its pan/tilt camera: tests/neural/test_mac.py)
    if not learner_class(e.name).phase_specs.get(e.phases[0])
]
if not ENTRIES:
    pytest.skip("no learner of a controller phase registered yet", allow_module_level=True)
NAV_ENTRIES = [e for e in ENTRIES if e[0] in ("approach", "dock")]
"""The fake tree context scripts navigation only (a grasper is tested on Grasp-v0 and in the
real tree by its learner's tests)."""


def fresh_checkpoint(
    path: Path, name: str, phase: str, seed: int = 0, meta: dict | None = None
) -> Path:
    """A checkpoint of the learner as built (its own initial weights and config); ``meta``
    overrides the learner, phase or observation layout it claims."""
    cls = learner_class(name)
    spec = phase_spec(phase)
    learner = cls(cls.Config(), list(spec.obs_layout), np.random.default_rng(seed))
    fields = {"learner": name, "phase": phase, "obs_layout": list(spec.obs_layout)} | (meta or {})
    weights = fields.pop("weights", None)
    save_checkpoint(
        path,
        Checkpoint(
            weights=learner.state_dict() if weights is None else weights,
            config=config_to_dict(learner.config),
            seed=seed,
            extra={"learner": learner.extra_state()},
            **fields,
        ),
    )
    return path


def obs_for(phase: str, rng: np.random.Generator) -> np.ndarray:
    spec = phase_spec(phase)
    lo, hi = np.asarray(spec.low), np.asarray(spec.high)
    obs = rng.uniform(lo, hi).astype(np.float32)
    if phase == "approach":  # landmark in sight at a plausible bearing and range
        b = rng.uniform(-1.0, 1.0)
        obs[:6] = [1.0, math.sin(b), math.cos(b), 0.05, 0.2, rng.uniform(0.15, 0.4)]
    return obs


@pytest.mark.parametrize("phase, name", ENTRIES)
def test_registered_under_the_learner_name(phase, name):
    assert (phase, name) in available(phase)


@pytest.mark.parametrize("phase, name", ENTRIES)
def test_checkpoint_round_trip_through_the_controller(tmp_path, phase, name):
    path = fresh_checkpoint(tmp_path / "c.npz", name, phase)
    ctrl = make_controller(phase, name, checkpoint=str(path))
    assert isinstance(ctrl, LearnedController) and (ctrl.phase, ctrl.name) == (phase, name)
    ctrl.reset(None)
    rng = np.random.default_rng(1)
    for _ in range(5):
        a = ctrl.act(obs_for(phase, rng))
        assert a.shape == (len(phase_spec(phase).action_layout),) and np.all(np.abs(a) <= 1.0)
    ctrl.save(tmp_path / "again.npz")
    back = load_checkpoint(
        tmp_path / "again.npz", learner=name, phase=phase, obs_layout=phase_spec(phase).obs_layout
    )
    for k, v in ctrl.learner.state_dict().items():
        np.testing.assert_array_equal(back.weights[k], v)


BAD = ["corrupt", "learner", "phase", "layout", "weights"]


def bad_checkpoint(tmp_path: Path, case: str, name: str, phase: str) -> Path:
    path = tmp_path / f"{case}.npz"
    if case == "corrupt":
        good = fresh_checkpoint(tmp_path / "good.npz", name, phase).read_bytes()
        path.write_bytes(good[: len(good) // 3])
    elif case == "learner":
        fresh_checkpoint(path, name, phase, meta={"learner": "someone_else"})
    elif case == "phase":
        other = "dock" if phase == "approach" else "approach"
        fresh_checkpoint(path, name, phase, meta={"phase": other})
    elif case == "weights":  # right metadata, no weights in it
        fresh_checkpoint(path, name, phase, meta={"weights": {}})
    else:
        layout = list(phase_spec(phase).obs_layout)
        fresh_checkpoint(path, name, phase, meta={"obs_layout": layout[:-1] + ["bumper_renamed"]})
    return path


MESSAGES = {
    "corrupt": "corrupt checkpoint",
    "learner": "a checkpoint of learner 'someone_else'",
    "phase": "a checkpoint for phase",
    "layout": "trained on another observation layout",
    "weights": "weights.npz: ",
}


@pytest.mark.parametrize("case", BAD)
@pytest.mark.parametrize("phase, name", ENTRIES)
def test_bad_checkpoint_is_one_line_exit_2(tmp_path, capsys, phase, name, case):
    path = bad_checkpoint(tmp_path, case, name, phase)
    with pytest.raises(CheckpointError, match=MESSAGES[case]):
        make_controller(phase, name, checkpoint=str(path))
    scen = tmp_path / "s.yaml"
    scen.write_text(
        f"name: s\ncontrollers:\n  {phase}:\n    name: {name}\n    checkpoint: {path.name}\n"
    )
    assert main(["validate", str(scen)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    assert f"s.yaml: controllers.{phase}.checkpoint (line 5): " in err and MESSAGES[case] in err
    assert (
        main(["eval", phase, "--controller", name, "--checkpoint", str(path), "--episodes", "1"])
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and MESSAGES[case] in err, err


# ------------------------------------------------------------------------------ in the tree
class LearnedFake(FakeEpisode):
    """The fake context with the tasks' own observation encoding (PhaseSpec), recording every
    observation a leaf hands its controller."""

    def __init__(self, **kw) -> None:
        super().__init__(**kw)
        self.seen: list[tuple[str, np.ndarray]] = []

    def approach_obs(self, percept):
        obs = APPROACH.encode(percept)
        self.seen.append(("approach", obs))
        return obs

    def dock_obs(self, percept):
        obs = super().dock_obs(percept).astype(np.float32)
        self.seen.append(("dock", obs))
        return obs


def approaching(t: float) -> dict:
    """The landmark in sight, coming closer and swinging across the view (approach only)."""
    return {"landmark": landmark(25.0 * math.sin(t), max(2.0, 4.0 - 0.3 * t))}


def docking(t: float) -> dict:
    """At the table from the start, the face closing slowly, never square (dock runs on)."""
    return {"landmark": landmark(3.0, 1.2), "gap": max(0.05, 0.5 - 0.02 * t), "normal_deg": 12.0}


@pytest.mark.parametrize("phase, name", NAV_ENTRIES)
def test_learned_leaf_drives_the_tree_through_the_fake_context(tmp_path, phase, name):
    path = fresh_checkpoint(tmp_path / "c.npz", name, phase)
    ctx = LearnedFake(script=approaching if phase == "approach" else docking)
    reset_blackboard(ctx)
    try:
        ctrl = make_controller(phase, name, checkpoint=str(path))
        ctx.controllers[phase] = ctrl
        trace = ticker(make("lecture"), ctx, 40)
    finally:
        reset_blackboard(None)
    leaves = [leaf for _, _, leaf in trace]
    assert leaves.count(phase) >= 10, leaves
    seen = [o for p, o in ctx.seen if p == phase]
    assert seen
    # the drives are the learned policy's greedy actions on exactly the observations it got
    twin = make_controller(phase, name, checkpoint=str(path))
    twin.reset(None)
    expected = [tuple(float(x) for x in twin.act(o)) for o in seen]
    got = [(v, w) for _, v, w in ctx.drives]
    for action in expected[-5:]:
        assert pytest.approx(action, abs=1e-6) in got


def docked_in_the_end(t: float) -> dict:
    """At the table, the face closing and squaring up until the bumper touches (the sensed
    dock goal, which ends a learning episode: SARSA learns from its goal reward)."""
    gap = max(0.0, 0.5 - 0.1 * t)
    return {
        "landmark": landmark(2.0, 1.2),
        "gap": gap,
        "normal_deg": max(0.0, 12.0 - 3.0 * t),
        "bumper": PRESSED if gap == 0.0 else [],
    }


@pytest.mark.parametrize("phase, name", NAV_ENTRIES)
def test_learning_true_updates_online_from_the_sensed_reward(tmp_path, phase, name):
    path = fresh_checkpoint(tmp_path / "c.npz", name, phase)
    before = load_checkpoint(path).weights
    ctx = LearnedFake(script=approaching if phase == "approach" else docked_in_the_end)
    reset_blackboard(ctx)
    try:
        ctrl = make_controller(phase, name, checkpoint=str(path), learning=True)
        assert ctrl.learning and ctrl.explore and ctrl.persistent
        ctx.controllers[phase] = ctrl
        ticker(make("lecture"), ctx, 80)
    finally:
        reset_blackboard(None)
    assert ctrl.online["steps"] >= 20
    if phase == "dock":
        assert ctrl.online["goals"] == 1  # the sensed goal, once
    after = ctrl.learner.state_dict()
    assert any(not np.array_equal(before[k], after[k]) for k in before), "nothing learned"
    ctrl.save(tmp_path / "online.npz")
    ck = load_checkpoint(
        tmp_path / "online.npz", learner=name, phase=phase, obs_layout=phase_spec(phase).obs_layout
    )
    assert ck.metrics["online"]["steps"] == ctrl.online["steps"]


@pytest.mark.slow
@pytest.mark.parametrize("phase, name", [e for e in ENTRIES if e[0] == "approach"][:1])
def test_run_writes_the_updated_checkpoint_into_out(tmp_path, capsys, phase, name):
    """A short real episode: the robot starts facing the landmark, the learned approach learns
    online; run writes LEARNER_PHASE.npz into --out and names it in results.json."""
    ckpt = fresh_checkpoint(tmp_path / "start.npz", name, phase)
    scen = tmp_path / "learn.yaml"
    scen.write_text(f"""name: learn
seed: 1
world:
  robot: {{start: [0.4, 0.0, 0.0]}}
  table: {{position: [2.0, 0.0], yaw_deg: 0}}
controllers:
  {phase}: {{name: {name}, checkpoint: start.npz, learning: true}}
episodes: 1
limits: {{max_sim_seconds: 4}}
""")
    out = tmp_path / "out"
    assert main(["run", str(scen), "--out", str(out), "--quiet"]) == 0
    saved = out / online_checkpoint_name(name, phase)
    assert f"updated checkpoint (learned online) {saved}" in capsys.readouterr().out
    doc = json.loads((out / "results.json").read_text())
    assert doc["checkpoints"] == {phase: str(saved)}
    ck = load_checkpoint(saved, learner=name, phase=phase, obs_layout=APPROACH.obs_layout)
    assert ck.metrics["online"]["steps"] > 0
    assert ck.extra["trained_from"] == str(ckpt)


SHIPPED = [
    (p, n) for p, n in ENTRIES if (ROOT / "hybrid_nav" / "checkpoints" / f"{n}_{p}.npz").is_file()
]


@pytest.mark.skipif(
    not {("approach", "actor_critic"), ("dock", "sarsa")} <= set(SHIPPED),
    reason="the actor_critic and sarsa checkpoints are not shipped yet",
)
def test_learned_scenario_validates_without_torch():
    """Validating (and showing the tree of) the learned scenario builds its numpy learners
    (actor_critic, sarsa) to check their checkpoints, and imports no torch, no simulator and
    no OMPL."""
    code = (
        "import sys\nfrom hybrid_nav.cli import main\n"
        f"assert main(['validate', {str(ROOT / 'scenarios/learned.yaml')!r}]) == 0\n"
        "assert main(['validate', 'learned.yaml']) == 0\n"
        f"assert main(['tree', {str(ROOT / 'scenarios/learned.yaml')!r}]) == 0\n"
        f"print('HEAVY', sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))\n"
        "print('SIM', sorted(m for m in sys.modules if m.startswith('hybrid_nav.sim')))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert "HEAVY []" in out.stdout and "SIM []" in out.stdout, out.stdout


def test_the_torch_learners_are_the_ones_that_import_torch():
    """Keeps :data:`TORCH_LEARNERS` (the only exemption below) to learners really built on
    torch."""
    import importlib

    for name in TORCH_LEARNERS:
        module = importlib.import_module(learner_class(name).__module__)
        assert "torch" in vars(module), name


@pytest.mark.slow
def test_every_packaged_scenario_validates_without_the_simulator():
    """``validate`` of each shipped scenario imports no PyBullet and no OMPL, and no torch
    unless the scenario names a torch learner (one process: each scenario's validation is
    checked for what it added; those with a torch learner go last)."""
    import yaml

    def torch_learner(path: Path) -> bool:
        choices = (yaml.safe_load(path.read_text()).get("controllers") or {}).values()
        names = {c if isinstance(c, str) else c.get("name") for c in choices}
        return bool(names & set(TORCH_LEARNERS))

    paths = sorted((ROOT / "scenarios").glob("*.yaml"), key=lambda p: (torch_learner(p), p.name))
    assert len(paths) >= 10
    code = (
        "import sys\nfrom hybrid_nav.cli import main\n"
        f"for path in {[str(p) for p in paths]!r}:\n"
        "    assert main(['validate', path]) == 0, path\n"
        "    print('HEAVY', path, sorted({m.split('.')[0] for m in sys.modules}\n"
        f"                                & set({HEAVY!r})))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        timeout=240,
    )
    assert out.returncode == 0, out.stderr
    heavy = {
        line.split()[1]: line.split(" ", 2)[2]
        for line in out.stdout.splitlines()
        if line.startswith("HEAVY ")
    }
    assert set(heavy) == {str(p) for p in paths}
    for path in paths:
        allowed = "['torch']" if torch_learner(path) else "[]"
        assert heavy[str(path)] in ("[]", allowed), (path.name, heavy[str(path)])


@pytest.mark.parametrize("phase, name", ENTRIES)
def test_a_kept_controller_starts_each_episode_afresh(tmp_path, phase, name):
    """A run keeps a learned controller across episodes; the next episode resets it first (a
    learning episode in progress ends; no search for the last world's landmark goes on)."""
    from hybrid_nav.controllers.base import controller_from_choice

    path = fresh_checkpoint(tmp_path / "c.npz", name, phase)
    choice = {"name": name, "checkpoint": str(path), "learning": True}
    kept: dict = {}
    ctrl = controller_from_choice(phase, choice, kept)
    assert kept == {phase: ctrl}
    ctrl.reset(None)
    rng = np.random.default_rng(2)
    for _ in range(4):
        ctrl.act(obs_for(phase, rng))
    assert ctrl.online["episodes"] == 0
    assert controller_from_choice(phase, choice, kept) is ctrl
    assert ctrl.online["episodes"] == 1 and not ctrl.searching
    assert ctrl.searching == bool(getattr(ctrl.learner, "searching", False))


@pytest.mark.skipif(
    not {("approach", "actor_critic"), ("dock", "sarsa")} <= set(SHIPPED),
    reason="the actor_critic and sarsa checkpoints are not shipped yet",
)
@pytest.mark.slow
def test_lecture_tree_end_to_end_with_the_shipped_learned_leaves(tmp_path):
    """controllers: {approach: actor_critic, dock: sarsa, grasp: ik} with the shipped
    checkpoints, one real episode from a start in sight of the landmark."""
    from hybrid_nav.runner import run_scenario
    from hybrid_nav.scenario import load_scenario

    path = tmp_path / "learned_short.yaml"
    path.write_text("""name: learned_short
seed: 7
world:
  robot: {start: [0.2, 0.4, 10.0]}
  table: {position: [2.0, 0.0], yaw_deg: 0}
  obstacles:
    - {position: [-1.0, 1.5], size: [0.4, 0.4, 0.5]}
controllers: {approach: actor_critic, dock: sarsa, grasp: ik}
limits: {max_sim_seconds: 120}
""")
    doc = run_scenario(load_scenario(path), progress=False, record_ticks=False)
    ep = doc["episodes"][0]
    names = [p["name"] for p in ep["phases"]]
    assert {"approach", "dock", "grasp"} <= set(names), names
    assert ep["success"], ep
