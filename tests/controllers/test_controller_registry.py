"""The controller registry (lazy entry points, Params), scenario controller choices, checkpoint
files (round trip, every bad-checkpoint error) and the commands that must stay light."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hybrid_nav.cli import main
from hybrid_nav.controllers.base import (
    ChoiceError,
    available,
    check_choice,
    controller_from_choice,
    make_controller,
    split_choice,
)
from hybrid_nav.errors import CheckpointError
from hybrid_nav.neural.checkpoint import (
    Checkpoint,
    layout_hash,
    load_checkpoint,
    save_checkpoint,
)
from hybrid_nav.registry import registry
from hybrid_nav.scenario import ScenarioError, load_scenario
from hybrid_nav.sensing.phases import APPROACH, DOCK
from tests.helpers import ROOT, write_scenario


def weights(seed: int = 0) -> dict[str, np.ndarray]:
    """Real weight arrays of a place-cell actor-critic's shape: critic w_i, actor z_ji."""
    rng = np.random.default_rng(seed)
    return {
        "critic_w": rng.normal(size=100),
        "actor_z": rng.normal(size=(8, 100)),
        "steps": np.array(12, dtype=np.int64),
    }


def write(
    path: Path,
    learner: str = "actor_critic",
    phase: str = "approach",
    layout: tuple[str, ...] = APPROACH.obs_layout,
) -> Path:
    save_checkpoint(
        path,
        Checkpoint(
            learner=learner,
            phase=phase,
            weights=weights(),
            obs_layout=list(layout),
            config={"gamma": 0.95},
            seed=3,
            metrics={"episodes": 10},
        ),
    )
    return path


# ------------------------------------------------------------------------------ checkpoints
def test_checkpoint_round_trip(tmp_path):
    path = write(tmp_path / "c.npz")
    ck = load_checkpoint(
        path, learner="actor_critic", phase="approach", obs_layout=APPROACH.obs_layout
    )
    for k, v in weights().items():
        np.testing.assert_array_equal(ck.weights[k], v)
        assert ck.weights[k].dtype == v.dtype
    assert ck.obs_layout == list(APPROACH.obs_layout)
    assert ck.meta()["obs_layout_hash"] == layout_hash(APPROACH.obs_layout)
    assert ck.config == {"gamma": 0.95} and ck.seed == 3 and ck.metrics == {"episodes": 10}
    assert ck.package_version
    assert path.stat().st_size < 5_000_000


@pytest.mark.parametrize(
    "case, match",
    [
        ("missing", "no such checkpoint file"),
        ("garbage", "corrupt checkpoint"),
        ("truncated", "corrupt checkpoint"),
        ("no_meta", "not a hybrid_nav checkpoint"),
        ("learner", "a checkpoint of learner 'sarsa', expected 'actor_critic'"),
        ("phase", "a checkpoint for phase 'dock', expected 'approach'"),
        ("layout", "trained on another observation layout"),
    ],
)
def test_every_bad_checkpoint_is_one_checkpoint_error(tmp_path, case, match):
    path = tmp_path / "c.npz"
    if case == "garbage":
        path.write_bytes(b"not a zip file at all")
    elif case == "truncated":
        data = write(tmp_path / "full.npz").read_bytes()
        path.write_bytes(data[: len(data) // 2])
    elif case == "no_meta":
        np.savez(path, **weights())
    elif case == "learner":
        write(path, learner="sarsa")
    elif case == "phase":
        write(path, phase="dock", layout=DOCK.obs_layout)
    elif case == "layout":
        write(path, layout=APPROACH.obs_layout[:-1] + ("bumper_v2",))
    with pytest.raises(CheckpointError, match=match) as exc:
        load_checkpoint(
            path, learner="actor_critic", phase="approach", obs_layout=APPROACH.obs_layout
        )
    assert "\n" not in str(exc.value) and str(path) in str(exc.value)


# ------------------------------------------------------------------------------ the registry
def test_registry_lists_builtins_by_entry_point_without_importing_them():
    assert ("approach", "scripted") in available("approach")
    assert ("grasp", "ik") in available()
    assert (
        registry("controller").get("grasp.ik").entry_point
        == "hybrid_nav.controllers.ik_grasp:IKGraspController"
    )
    assert split_choice("scripted") == ("scripted", {})
    assert split_choice({"name": "x", "learning": True}) == ("x", {"learning": True})


def test_choice_errors_name_the_key():
    with pytest.raises(ChoiceError, match="unknown approach controller 'nope'; expected one of"):
        check_choice("approach", "nope", {})
    with pytest.raises(ChoiceError) as exc:
        check_choice("approach", "scripted", {"gain": 2})
    assert exc.value.loc == ("gain",) and "unknown key" in exc.value.msg
    ctrl = make_controller("dock", "scripted")
    assert (ctrl.phase, ctrl.name, ctrl.persistent) == ("dock", "scripted", False)


def test_light_commands_import_neither_torch_nor_ompl(tmp_path):
    """validate, tree and behaviours check controller names by entry point only."""
    code = (
        "import sys\n"
        "from hybrid_nav.cli import main\n"
        f"for argv in (['validate', {str(ROOT / 'scenarios/lecture.yaml')!r}],\n"
        f"             ['tree', {str(ROOT / 'scenarios/lecture.yaml')!r}],\n"
        "             ['behaviours']):\n"
        "    assert main(argv) == 0, argv\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('torch', 'ompl'))\n"
        "print('HEAVY', bad)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert "HEAVY []" in out.stdout, out.stdout


# ------------------------------------------------------------------------------ scenarios
def scenario(tmp_path: Path, controllers: str) -> Path:
    return write_scenario(
        tmp_path, f"name: s\ntree: lecture\ncontrollers:\n{controllers}\n", "s.yaml"
    )


@pytest.mark.parametrize(
    "controllers, expected",
    [
        (
            "  approach: nope",
            "s.yaml: controllers.approach (line 4): unknown approach controller "
            "'nope'; expected one of",
        ),
        ("  approach: {name: nope}", "controllers.approach.name (line 4): unknown approach"),
        (
            "  approach: {name: scripted, speed: 2}",
            "controllers.approach.speed (line 4): unknown key for approach controller 'scripted'; "
            "expected one of name, k_bearing, cruise",
        ),
        (
            "  dock: [scripted]",
            "controllers.dock (line 4): expected a controller name or a mapping",
        ),
        (
            "  dock:\n    name: scripted\n    checkpoint: nowhere.npz",
            "controllers.dock.checkpoint (line 6): no such checkpoint file 'nowhere.npz'",
        ),
        ("  grasp: {learning: true}", "controllers.grasp.name (line 4): required key is missing"),
        (
            "  approach: {name: scripted, cruise: fast}",
            "controllers.approach.cruise (line 4): expected a number, got string 'fast'",
        ),
        (
            "  grasp: {name: ik, n_yaw: 2.5}",
            "controllers.grasp.n_yaw (line 4): expected an integer, got float 2.5",
        ),
    ],
)
def test_bad_controller_choices_are_one_line_with_key_and_line(
    tmp_path, capsys, controllers, expected
):
    path = scenario(tmp_path, controllers)
    with pytest.raises(ScenarioError, match=re.escape(expected)):
        load_scenario(path)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and expected in err, err


def test_both_controller_forms_parse_and_params_reach_the_controller(tmp_path):
    s = load_scenario(
        scenario(tmp_path, "  approach: scripted\n  dock: {name: scripted, max_v: 0.2}")
    )
    assert s.controllers.approach.name == s.controllers.dock.name == "scripted"
    assert s.controllers.model_dump()["dock"] == {"name": "scripted", "max_v": 0.2}
    choices = s.controllers.model_dump()
    kept: dict = {}
    dock = controller_from_choice("dock", choices["dock"], kept)
    assert dock.gains.max_v == 0.2 and not kept  # scripted ones are rebuilt every episode
    assert controller_from_choice("approach", choices["approach"]).gains.cruise == 0.7
    assert make_controller("approach", "scripted", cruise=0.5).gains.cruise == 0.5


def test_eval_checkpoint_errors_are_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"garbage")
    assert main(["eval", "approach", "--controller", "scripted", "--checkpoint", str(bad)]) == 2
    assert "takes no checkpoint" in capsys.readouterr().err
    assert (
        main(
            [
                "eval",
                "approach",
                "--controller",
                "scripted",
                "--checkpoint",
                str(tmp_path / "none.npz"),
            ]
        )
        == 2
    )
    assert "no such file" in capsys.readouterr().err


def test_world_only_callers_do_not_need_the_controllers(tmp_path):
    """Training or a task's world reads a scenario's world only: a controller that is not
    available yet (a checkpoint still to be trained) does not stop them."""
    from hybrid_nav.tasks.navigation import world_spec_from

    path = scenario(tmp_path, "  approach: {name: actor_critic_next, checkpoint: later.npz}")
    with pytest.raises(ScenarioError):
        load_scenario(path)
    assert load_scenario(path, controllers=False).world.table.position == (2.0, 0.0)
    assert world_spec_from(str(path)).table.position == (2.0, 0.0)
