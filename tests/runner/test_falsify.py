"""``hybrid-nav falsify``: the search space, the budget, minimisation, the written failures."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from hybrid_nav.cli import main
from hybrid_nav.runner.falsify import (
    Proposal,
    SearchSpace,
    failure_key,
    failure_score,
    world_and_faults,
)
from hybrid_nav.scenario import packaged_scenario, parse_scenario


def _quick_scenario(tmp_path: Path, seconds: float = 2.0) -> Path:
    """The lecture scenario with a limit so short that every episode times out."""
    data = yaml.safe_load(packaged_scenario("lecture").read_text(encoding="utf-8"))
    data["name"] = "quick"
    data["limits"] = {"max_sim_seconds": seconds}
    path = tmp_path / "quick.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def _draws(seed: int, n: int, random: bool, space: SearchSpace) -> list[dict]:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = (
        optuna.samplers.RandomSampler(seed=seed)
        if random
        else optuna.samplers.TPESampler(seed=seed, n_startup_trials=3)
    )
    study = optuna.create_study(direction="maximize", sampler=sampler)
    out = []
    for i in range(n):
        trial = study.ask()
        p = Proposal(trial, space).draw()
        study.tell(trial, float(p["obstacles"]) + 0.01 * i)
        out.append(p)
    return out


def test_the_search_space_gives_valid_scenarios_and_is_seeded() -> None:
    space = SearchSpace()
    draws = _draws(3, 12, False, space)
    assert draws == _draws(3, 12, False, space)  # TPE seeded: the same points again
    assert draws != _draws(4, 12, False, space)
    for p in draws + _draws(5, 12, True, space):
        world, faults = world_and_faults(p, 30.0)
        data = {
            "name": "x",
            "seed": 1,
            "world": world,
            "faults": faults,
            "limits": {"max_sim_seconds": 30.0},
        }
        sc = parse_scenario(data)  # every point is a world the validator accepts
        assert sc.world.arena.size == (round(p["arena_side_m"], 3),) * 2
        assert len(sc.world.obstacles) <= p["obstacles"]
        assert len(sc.faults) == p["faults"]
        assert sc.world.robot.noise.image == pytest.approx(p["noise_image"], abs=1e-3)
    # a fixed range is not searched
    fixed = SearchSpace(obstacles=(2, 2), faults=(0, 0))
    assert {p["obstacles"] for p in _draws(0, 5, True, fixed)} == {2}
    with pytest.raises(ValueError, match="low <= high"):
        SearchSpace(decoys=(2, 1))


def test_failure_score_and_key() -> None:
    ok = {"success": True, "sim_seconds": 90.0, "failure": None}
    assert failure_score(ok, 180.0) == pytest.approx(0.45)
    bad = {
        "success": False,
        "sim_seconds": 3.0,
        "failure": "SIM_TIMEOUT",
        "failure_detail": "180 sim s reached in phase wander",
    }
    assert failure_score(bad, 180.0) == 1.0
    assert failure_key(bad) == "SIM_TIMEOUT: # sim s reached in phase wander"


@pytest.mark.slow
def test_falsify_finds_minimises_and_writes_a_failure_run_reproduces(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = _quick_scenario(tmp_path)
    space = tmp_path / "space.yaml"
    space.write_text(
        yaml.safe_dump(
            {
                "obstacles": [1, 1],
                "distractors": [1, 1],
                "decoys": [0, 0],
                "faults": [0, 0],
                "arena_side_m": [5.0, 6.0],
            }
        ),
        encoding="utf-8",
    )
    out = tmp_path / "f"
    rc = main(
        [
            "falsify",
            "--scenario",
            str(scenario),
            "--budget",
            "6",
            "--seed",
            "1",
            "--out",
            str(out),
            "--space",
            str(space),
            "--reproduce",
            "1",
            "--search-fraction",
            "0.3",
            "--quiet",
        ]
    )
    assert rc == 0, capsys.readouterr().err
    doc = json.loads((out / "falsify.json").read_text(encoding="utf-8"))
    assert doc["complete"] and doc["episodes_used"] == 6 == len(doc["episodes"])
    assert doc["episodes_by_role"] == {"search": 2, "minimise": 3, "reproduce": 1}
    assert doc["failures_per_100_search_episodes"] == 100.0
    f = doc["failures"][0]
    assert f["code"] == "SIM_TIMEOUT" and f["minimised"] == "1-minimal"
    # a time-out after 2 s needs none of the objects: minimisation took them all away
    assert sorted(f["removed"]) == ["distractors[0]", "noise (back to defaults)", "obstacles[0]"]
    assert f["reproduce"]["episode_0_same_code"] is True
    assert (out / f["picture"]).stat().st_size > 1000
    report = (out / "falsify.md").read_text(encoding="utf-8")
    assert "SIM_TIMEOUT" in report and f["picture"] in report
    # the written file validates, and its run fails the same way from the seed it holds
    path = out / f["file"]
    written = yaml.safe_load(path.read_text(encoding="utf-8"))
    assert "obstacles" not in written["world"] and "distractors" not in written["world"]
    capsys.readouterr()
    assert main(["validate", str(path)]) == 0
    assert main(["run", str(path), "--out", str(tmp_path / "run"), "--quiet", "--no-report"]) == 0
    run = json.loads((tmp_path / "run" / "results.json").read_text(encoding="utf-8"))
    rep = next(e for e in doc["episodes"] if e["role"] == "reproduce")
    assert run["episodes"][0]["failure"] == "SIM_TIMEOUT"
    assert run["episodes"][0]["seed"] == rep["episode_seed"]
    # the folder holds a falsification now: a second one needs --overwrite
    rc = main(
        ["falsify", "--scenario", str(scenario), "--budget", "1", "--out", str(out), "--quiet"]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "--overwrite" in err and "\n" not in err


@pytest.mark.parametrize(
    "argv, says",
    [
        (["--scenario", "no_such_scenario", "--budget", "3"], "no_such_scenario"),
        (["--scenario", "lecture", "--budget", "0"], "--budget"),
        (["--scenario", "lecture", "--budget", "2", "--search-fraction", "0"], "--search-fraction"),
        (["--scenario", "lecture", "--budget", "2", "--workers", "0"], "--workers 0"),
    ],
)
def test_bad_input_is_one_line(
    argv: list[str], says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rc = main(["falsify", *argv, "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.startswith("hybrid-nav: error:") and "\n" not in err
    assert says in err
    assert not (tmp_path / "o" / "falsify.json").exists()


def test_unwritable_out_and_bad_space_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a_file = tmp_path / "file"
    a_file.write_text("x", encoding="utf-8")
    for out in (a_file, a_file / "sub"):
        rc = main(
            ["falsify", "--scenario", "lecture", "--budget", "2", "--out", str(out), "--quiet"]
        )
        err = capsys.readouterr().err.strip()
        assert rc == 2 and "--out" in err and "\n" not in err
    space = tmp_path / "space.yaml"
    space.write_text("obstacles: [3, 1]\n", encoding="utf-8")
    rc = main(
        [
            "falsify",
            "--scenario",
            "lecture",
            "--budget",
            "2",
            "--space",
            str(space),
            "--out",
            str(tmp_path / "o"),
            "--quiet",
        ]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "space.yaml" in err and "low <= high" in err and "\n" not in err
    space.write_text("obstacle: [1, 1]\n", encoding="utf-8")
    rc = main(
        [
            "falsify",
            "--scenario",
            "lecture",
            "--budget",
            "2",
            "--space",
            str(space),
            "--out",
            str(tmp_path / "o"),
            "--quiet",
        ]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "unknown key 'obstacle'" in err
