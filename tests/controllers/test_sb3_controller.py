"""The ``sb3`` controller: an SB3 model trained on a phase's task, validated and run in the tree."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import hybrid_nav  # noqa: F401 - registers the tasks
from hybrid_nav.cli import main
from hybrid_nav.scenario import load_scenario, packaged_scenario

pytest.importorskip("stable_baselines3")


def _train(env_id: str, steps: int, path: Path) -> Path:
    import torch
    from stable_baselines3 import PPO

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    env = gym.make(env_id)
    try:
        model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu")
        model.learn(total_timesteps=steps)
        model.save(str(path))
    finally:
        env.close()
        torch.set_num_threads(threads)
    return path


@pytest.fixture(scope="module")
def models(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("sb3")
    return {
        "dock": _train("hybrid_nav/Dock-v0", 128, d / "ppo_dock.zip"),
        "pointmass": _train("hybrid_nav/PointMass-v0", 64, d / "ppo_pointmass.zip"),
    }


def _scenario(
    tmp_path: Path, dock: object, start: tuple[float, float, float] | None = None, **extra: object
) -> Path:
    lecture = packaged_scenario("lecture")
    assert lecture is not None
    data = yaml.safe_load(lecture.read_text(encoding="utf-8"))
    data["controllers"] = {"approach": "scripted", "dock": dock, "grasp": "ik"}
    data.update(extra)
    if start is not None:
        data["world"]["robot"]["start"] = list(start)
    path = tmp_path / "sb3.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def test_validate_accepts_a_model_of_the_dock_task(models, tmp_path, capsys):
    path = _scenario(tmp_path, {"name": "sb3", "path": str(models["dock"]), "algo": "PPO"})
    assert main(["validate", str(path)]) == 0, capsys.readouterr().err
    assert ": ok (" in capsys.readouterr().out


def test_validating_imports_neither_sb3_nor_torch(models, tmp_path):
    """Reading the model's spaces needs no SB3, torch or PyBullet (a fresh interpreter)."""
    path = _scenario(tmp_path, {"name": "sb3", "path": str(models["dock"])})
    code = (
        "import sys; from hybrid_nav.scenario import load_scenario; "
        f"load_scenario({str(path)!r}); "
        "bad = [m for m in ('torch', 'stable_baselines3', 'pybullet') if m in sys.modules]; "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr


@pytest.mark.parametrize("case", ["mismatch", "missing", "not_zip", "algo", "wrong_algo"])
def test_a_model_that_does_not_fit_is_one_line(case, models, tmp_path, capsys):
    dock = {"name": "sb3", "path": str(models["dock"]), "algo": "PPO"}
    key, expect = "controllers.dock.path", ""
    if case == "mismatch":
        dock["path"] = str(models["pointmass"])
        expect = "expected observation Box(6,) float32"
    elif case == "missing":
        dock["path"] = str(tmp_path / "nothere.zip")
        expect = "no such model file"
    elif case == "not_zip":
        junk = tmp_path / "junk.zip"
        junk.write_text("not a zip", encoding="utf-8")
        dock["path"] = str(junk)
        expect = "not a Stable-Baselines3 model zip"
    elif case == "algo":
        dock["algo"] = "XYZ"
        key, expect = "controllers.dock.algo", "expected one of PPO, SAC, TD3, DQN, A2C, DDPG"
    else:
        dock["algo"] = "SAC"
        key, expect = "controllers.dock.algo", "saved by PPO, not SAC"
    path = _scenario(tmp_path, dock)
    rc = main(["validate", str(path)])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert rc == 2 and len(lines) == 1, captured
    assert str(path) in lines[0] and key in lines[0] and expect in lines[0], lines[0]


def test_a_relative_path_is_relative_to_the_working_directory(
    models, tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(models["dock"].parent)
    path = _scenario(tmp_path, {"name": "sb3", "path": models["dock"].name})
    assert main(["validate", str(path)]) == 0, capsys.readouterr().err


def test_importing_the_module_imports_no_sb3():
    code = (
        "import sys, hybrid_nav.controllers.sb3; "
        "sys.exit(1 if {'torch', 'stable_baselines3'} & set(sys.modules) else 0)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr


def test_it_acts_as_the_model_predicts(models):
    from stable_baselines3 import PPO

    from hybrid_nav.controllers.base import make_controller

    ctrl = make_controller("dock", "sb3", path=str(models["dock"]))
    model = PPO.load(str(models["dock"]), device="cpu")
    obs = np.random.default_rng(0).uniform(-1, 1, 6).astype(np.float32)
    assert ctrl.env_id == "hybrid_nav/Dock-v0"
    np.testing.assert_allclose(
        ctrl.act(obs), np.clip(model.predict(obs, deterministic=True)[0], -1, 1)
    )


@pytest.mark.slow
def test_the_lecture_tree_runs_it_in_the_dock_phase(models, tmp_path):
    """A short episode started in front of the table: the dock phase runs and its controller is
    the SB3 model (whether it docks is not asserted: the model trained 128 steps)."""
    from hybrid_nav.controllers.sb3 import SB3Dock
    from hybrid_nav.runner.episode import run_episode

    path = _scenario(
        tmp_path,
        {"name": "sb3", "path": str(models["dock"]), "algo": "PPO"},
        start=(0.8, 0.2, 5.0),
        limits={"max_sim_seconds": 30},
    )
    scenario = load_scenario(path)
    kept: dict = {}
    res = run_episode(scenario, 0, record_ticks=False, kept=kept)
    phases = [ph["name"] for ph in res.as_dict()["phases"]]
    assert "dock" in phases, res.as_dict()
    assert isinstance(kept.get("dock"), SB3Dock), kept
    assert kept["dock"].steps > 0


@pytest.mark.slow
def test_eval_runs_it_on_its_task(models, tmp_path, capsys):
    out = tmp_path / "eval.json"
    rc = main(
        [
            "eval",
            "dock",
            "--controller",
            "sb3",
            "--checkpoint",
            str(models["dock"]),
            "--episodes",
            "1",
            "--no-progress",
            "--json",
            str(out),
        ]
    )
    assert rc == 0, capsys.readouterr().err
    assert "dock/sb3: success" in capsys.readouterr().out and out.is_file()


def test_eval_without_a_model_is_one_line(capsys):
    assert main(["eval", "dock", "--controller", "sb3", "--no-progress"]) == 2
    assert "needs a model file" in capsys.readouterr().err
