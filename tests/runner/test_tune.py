"""``hybrid-nav tune``: one-line errors before any work (no torch, Ray or PyBullet imported),
the space drawn with the sweep's generator, and (slow) a real tune where ASHA stops a trial
of a learning rate of ~0 and the best config beats it on held-out seeds."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from hybrid_nav.cli import main
from hybrid_nav.runner.sweep import Range, draw_space
from tests.helpers import ROOT
from tests.runner.test_executor import isolated, needs_netns

TUNE = ["tune", "gaussian_ac", "--task", "pointmass"]


def _space(tmp_path, text: str):
    path = tmp_path / "space.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "extra", "expected"),
    [
        ("no_such_key: [1, 2]\n", [], "no_such_key: unknown key of GaussianACConfig"),
        ("{}\n", [], "empty space"),
        ("actor_lr: {low: 0.1, high: 0.01}\n", [], "high 0.01 is below low 0.1"),
        ("actor_lr: {low: 0.0, high: 0.1, log: true}\n", [], "log: expected low above 0"),
        ("actor_lr: []\n", [], "actor_lr: empty list of choices"),
        ("hidden: [32, abc]\n", [], "hidden: choice 'abc'"),
        ("hidden: {low: 1.5, high: 4}\n", [], "hidden: low"),
        ("obs_offset: {low: 0, high: 1}\n", [], "obs_offset: low"),
        ("episodes: [10, 20]\n", [], "episodes: the trainer's schedule, not tuned"),
        ("actor_lr: [0.1]\n", ["--workers", "0"], "--workers 0: expected a positive number"),
        ("actor_lr: [0.1]\n", ["--trials", "0"], "--trials 0: expected a positive number"),
        ("actor_lr: [0.1]\n", ["--address", "127.0.0.1:1"], "--address 127.0.0.1:1: cannot reach"),
        ("actor_lr: [0.1]\n", ["--address", "nohost"], "expected 'local' or HOST:PORT"),
        ("actor_lr: [0.1]\n", ["--reduction-factor", "1"], "expected a number above 1"),
    ],
)
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, text, extra, expected):
    space = _space(tmp_path, text)
    out = tmp_path / "out"
    assert main([*TUNE, "--space", str(space), "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("hybrid-nav: error: ") and expected in err, err
    assert not out.exists()  # nothing was written


def test_bad_learner_and_task_are_one_line(tmp_path, capsys):
    space = _space(tmp_path, "actor_lr: [0.1]\n")
    assert (
        main(
            [
                "tune",
                "nope",
                "--task",
                "pointmass",
                "--space",
                str(space),
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 2
    )
    assert "unknown learner 'nope'" in capsys.readouterr().err
    assert (
        main(
            [
                "tune",
                "gaussian_ac",
                "--task",
                "dock",
                "--space",
                str(space),
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 2
    )
    assert "learner 'gaussian_ac' trains on pointmass" in capsys.readouterr().err
    assert (
        main([*TUNE, "--space", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "o")]) == 2
    )
    assert "cannot read file" in capsys.readouterr().err


def test_validation_imports_no_torch_ray_or_pybullet(tmp_path):
    space = _space(tmp_path, "actor_lr: {low: 1.0e-5, high: 1.0e-2, log: true}\nhidden: [32, 64]\n")
    code = (
        "import sys\n"
        "from hybrid_nav.runner.tune import TuneOptions, plan_tune\n"
        f"plan = plan_tune(TuneOptions('gaussian_ac', 'pointmass', {str(space)!r}, 'x', "
        "trials=5, seed=3))\n"
        "assert len(plan.configs) == 5, plan.configs\n"
        "assert all(1e-5 <= c['actor_lr'] <= 1e-2 and c['hidden'] in (32, 64) "
        "for c in plan.configs)\n"
        "heavy = [m for m in ('torch', 'ray', 'pybullet') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    got = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )
    assert got.returncode == 0, got.stderr


def test_log_range_is_drawn_in_the_logarithm_and_seeded():
    space = {
        "lr": Range(low=1e-6, high=1e-2, log=True),
        "n": Range(low=1, high=1000, log=True),
        "c": ["a", "b"],
    }
    a = draw_space(space, 400, seed=5)
    assert a == draw_space(space, 400, seed=5) and a != draw_space(space, 400, seed=6)
    lrs = [p["lr"] for p in a]
    assert min(lrs) >= 1e-6 and max(lrs) <= 1e-2
    # log-uniform: about a quarter of the draws in each decade of the four
    below_1e4 = sum(x < 1e-4 for x in lrs) / len(lrs)
    assert 0.4 < below_1e4 < 0.6, below_1e4
    assert all(isinstance(p["n"], int) and 1 <= p["n"] <= 1000 for p in a)
    assert {p["c"] for p in a} == {"a", "b"}


@pytest.mark.slow
@needs_netns
def test_asha_stops_the_zero_learning_rate_and_the_best_wins_held_out(tmp_path):
    """Four trials over actor_lr in {1e-3, 1e-9} (the critic's rate and the decay fixed), the
    trainer's held-out mean return as ASHA's metric: ASHA stops both trials of the rate of ~0
    at its rung, behind the working one; the best config is the working rate, and
    on held-out seeds (no trial used them) its return is clearly above the rate of ~0's, its
    success no lower. (The point mass's greedy success after 60 short episodes swings between
    0 and 0.75 with the seed, its return much less: the test compares the return.)"""
    space = _space(
        tmp_path, "actor_lr: [1.0e-3, 1.0e-9]\ncritic_lr: [0.01]\nlr_decay_episodes: [40]\n"
    )
    out = tmp_path / "tune"
    got = isolated(
        f"{sys.executable} -m hybrid_nav.cli tune gaussian_ac --task pointmass "
        f"--space {space} --out {out} --trials 4 --episodes 60 --eval-every 20 "
        f"--eval-episodes 20 --max-episode-steps 150 --grace-period 40 "
        f"--metric mean_return --held-out-runs 2 --seed 6 --quiet",
        timeout=1200,
    )
    assert got.returncode == 0, got.stderr[-3000:]
    doc = json.loads((out / "tune.json").read_text())
    trials = doc["trials"]
    assert [t["config"]["actor_lr"] for t in trials] == [1e-3, 1e-9, 1e-9, 1e-3]
    assert doc["scheduler"]["name"] == "ASHA" and doc["scheduler"]["metric"] == "mean_return"
    # at the rung (40 episodes) each trial of the rate of ~0 is below the median of those
    # recorded there before it ([trial 0] for trial 1, [trial 0, trial 1] for trial 2)
    stopped = [t["index"] for t in trials if t["stopped_early"]]
    assert stopped == [1, 2] and trials[1]["episodes_run"] == trials[2]["episodes_run"] == 40
    assert all(t["episodes_run"] == 60 for t in trials if not t["stopped_early"])
    best = doc["best"]
    assert best["config"]["actor_lr"] == pytest.approx(1e-3)
    seeds = best["held_out_seeds"]
    assert seeds == [500006, 500007]
    from hybrid_nav.runner.tune import held_out_score

    bad = held_out_score(
        "gaussian_ac",
        "pointmass",
        {"actor_lr": 1e-9, "critic_lr": 0.01, "lr_decay_episodes": 40},
        seeds,
        tmp_path / "bad",
        60,
        20,
        150,
    )
    held = best["held_out"]
    assert held["mean_return"] >= bad["mean_return"] + 3.0, (held, bad)
    assert held["success"] >= bad["success"], (held, bad)
    assert (out / "curves.png").stat().st_size > 0
    # best.yaml trains with `train --config`
    assert "actor_lr: 0.001" in (out / "best.yaml").read_text()
    assert (
        main(
            [
                "train",
                "gaussian_ac",
                "--task",
                "pointmass",
                "--config",
                str(out / "best.yaml"),
                "--episodes",
                "1",
                "--max-episode-steps",
                "5",
                "--out",
                str(tmp_path / "again"),
                "--quiet",
                "--eval-episodes",
                "1",
            ]
        )
        == 0
    )
    cfg = (tmp_path / "again" / "config.yaml").read_text()
    assert "actor_lr: 0.001" in cfg and "lr_decay_episodes: 40" in cfg


def test_train_config_file_that_is_not_a_mapping_is_one_line(tmp_path, capsys):
    bad = tmp_path / "best.yaml"
    bad.write_text("- actor_lr: 0.1\n")
    assert (
        main(
            [
                "train",
                "gaussian_ac",
                "--task",
                "pointmass",
                "--config",
                str(bad),
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert err == (
        f"hybrid-nav: error: --config {bad}: expected a mapping of learner options, got list"
    )
