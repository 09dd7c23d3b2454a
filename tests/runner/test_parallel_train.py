"""``hybrid-nav train --workers N``: the one-process run unchanged, the parallel schedule
reproducible (the same for Ray actors as in process), resumable, and one-line errors.

Anything that starts Ray runs in a subprocess inside network and PID namespaces of its own
(``isolated`` of ``tests/runner/test_executor.py``): every connection stays on 127.0.0.1.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from hybrid_nav.cli import main
from hybrid_nav.neural.checkpoint import load_checkpoint
from hybrid_nav.neural.train import TrainOptions, in_process_collector, train

TINY = {
    "sac_reach": dict(
        learner="sac_her",
        task="reach",
        episodes=4,
        eval_every=2,
        eval_episodes=1,
        checkpoint_every=2,
        max_episode_steps=10,
        overrides=["hidden=16", "batch_size=16", "learning_starts=20", "updates_per_episode=3"],
    ),
    "sac_push": dict(
        learner="sac_her",
        task="push",
        episodes=3,
        eval_every=3,
        eval_episodes=1,
        checkpoint_every=3,
        max_episode_steps=10,
        overrides=["hidden=16", "batch_size=16", "learning_starts=10", "updates_per_episode=3"],
    ),
    "cacla_reach": dict(
        learner="cacla",
        task="reach",
        episodes=3,
        eval_every=3,
        eval_episodes=1,
        checkpoint_every=3,
        max_episode_steps=20,
        overrides=["hidden=16", "batch_size=8", "pretrain_trials=2"],
    ),
    "cacla_reach_2agents": dict(
        learner="cacla",
        task="reach",
        episodes=2,
        eval_every=2,
        eval_episodes=1,
        checkpoint_every=2,
        max_episode_steps=20,
        overrides=["hidden=16", "batch_size=8", "pretrain_trials=2", "agents=2"],
    ),
}
"""Short seeded runs (seed 0) of the learners that train with workers."""

BEFORE = {
    "sac_reach": "a4ce13f5b3534f150d6a2ec78d3cad8a",
    "sac_push": "0bc67a04f7972936d1f932eb86329f37",
    "cacla_reach": "319773cccc1e6e5a7efd371b1557f515",
    "cacla_reach_2agents": "add544f05d493993c90c0e760d78c42b",
}
""":func:`run_digest` of the :data:`TINY` runs made with the trainer and learners of commit
6f017d8, before ``--workers`` existed (torch 2.13.0 on this machine's CPU; a float that
differs by one ulp changes a digest)."""


def run_digest(out: Path) -> str:
    """A hash of a finished run: every checkpoint array (name, dtype, shape, bytes), the
    learner's extra state, and every metrics and eval row without its wall time."""
    ck = load_checkpoint(Path(out) / "checkpoint.npz")
    h = hashlib.sha256()
    for k in sorted(ck.weights):
        a = np.ascontiguousarray(ck.weights[k])
        h.update(f"{k}|{a.dtype}|{a.shape}|".encode())
        h.update(a.tobytes())
    h.update(json.dumps(ck.extra.get("learner", {}), sort_keys=True).encode())
    for name in ("metrics.jsonl", "eval.jsonl"):
        for line in (Path(out) / name).read_text().splitlines():
            row = {k: v for k, v in json.loads(line).items() if k != "wall_s"}
            h.update(json.dumps(row, sort_keys=True).encode())
    return h.hexdigest()[:32]


def _rows(out: Path, name: str = "metrics.jsonl") -> list[dict]:
    return [
        {k: v for k, v in json.loads(line).items() if k != "wall_s"}
        for line in (out / name).read_text().splitlines()
    ]


def _run(out: Path, name: str, workers: int = 1, **kw) -> Path:
    opts = {**TINY[name], **kw}
    collector = in_process_collector(workers) if workers > 1 else None
    train(TrainOptions(out=out, progress=False, collector=collector, **opts))
    return out


@pytest.mark.parametrize(
    "name",
    [
        "cacla_reach",
        pytest.param("sac_push", marks=pytest.mark.slow),
        pytest.param("sac_reach", marks=pytest.mark.slow),
        pytest.param("cacla_reach_2agents", marks=pytest.mark.slow),
    ],
)
def test_workers_1_is_the_run_before_workers_bit_for_bit(name: str, tmp_path: Path):
    """The default (one process) gives the checkpoint arrays, learner state and metrics of
    the code before ``--workers`` (stored digests), now that the learners' episodes go
    through rollout_episode and split into collect / learn_from."""
    assert run_digest(_run(tmp_path / name, name)) == BEFORE[name]


def test_cli_workers_1_trains_in_process_without_a_collector(tmp_path: Path, monkeypatch):
    import hybrid_nav.neural.train as train_mod

    seen: list = []
    monkeypatch.setattr(
        train_mod,
        "train",
        lambda opts: seen.append(opts) or {"episodes": 0, "steps": 0, "wall_s": 0.0, "eval": None},
    )
    assert (
        main(
            [
                "train",
                "cacla",
                "--task",
                "reach",
                "--out",
                str(tmp_path / "a"),
                "--workers",
                "1",
                "--quiet",
            ]
        )
        == 0
    )
    assert seen and seen[0].collector is None


@pytest.mark.slow
def test_workers_2_schedule_is_reproducible_and_its_own(tmp_path: Path):
    """Two seeded runs with rounds of 2 give the same checkpoint and metrics; they differ
    from the one-process run (the one-round lag), with the same episode seeds."""
    a = run_digest(_run(tmp_path / "a", "cacla_reach", workers=2))
    b = run_digest(_run(tmp_path / "b", "cacla_reach", workers=2))
    assert a == b != BEFORE["cacla_reach"]
    assert [r["episode"] for r in _rows(tmp_path / "a")] == [0, 1, 2]
    assert (tmp_path / "a" / "config.yaml").read_text().count("workers: 2") == 1


@pytest.mark.slow
def test_workers_2_resumed_ends_as_one_run(tmp_path: Path):
    """sac_her (whose checkpoint keeps its buffer) stopped at a round end, the checkpoint
    holding the acting state of the round in flight, and resumed: the metrics, evaluations,
    weights and generators of one run straight through."""
    kw = dict(workers=2, checkpoint_every=2, eval_every=2)
    straight = _run(tmp_path / "straight", "sac_push", episodes=5, **kw)
    split = _run(tmp_path / "split", "sac_push", episodes=2, **kw)
    ck = load_checkpoint(split / "checkpoint.npz")
    assert any(k.startswith("__acting__/") for k in ck.weights)
    _run(split, "sac_push", episodes=5, resume=True, **kw)
    assert _rows(split) == _rows(straight)
    assert [r["episode"] for r in _rows(split)] == [0, 1, 2, 3, 4]
    assert run_digest(split) == run_digest(straight)


@pytest.mark.slow
def test_sac_her_workers_2_learns_to_reach(tmp_path: Path):
    """sac_her with rounds of 2 episodes (one-round lag) on 10-step reach episodes: the
    trained greedy policy ends clearly closer to held-out goals than the untrained one."""
    from hybrid_nav.neural.base import config_from_dict
    from hybrid_nav.neural.sac_her import SacHer, SacHerConfig
    from hybrid_nav.neural.train import EVAL_SEED_OFFSET, episode_seed, obs_layout_of
    from hybrid_nav.tasks import make_env

    out = tmp_path / "r"
    train(
        TrainOptions(
            learner="sac_her",
            task="reach",
            out=out,
            episodes=60,
            eval_every=60,
            eval_episodes=1,
            max_episode_steps=10,
            progress=False,
            overrides=[
                "hidden=64",
                "batch_size=64",
                "learning_starts=100",
                "updates_per_episode=40",
            ],
            collector=in_process_collector(2),
        )
    )
    ck = load_checkpoint(out / "checkpoint.npz")
    env = make_env("reach", env_id="hybrid_nav/ReachEE-v0", max_steps=10)
    cfg = config_from_dict(SacHerConfig, ck.config)
    untrained = SacHer(
        cfg, obs_layout_of(env), np.random.default_rng(np.random.SeedSequence([0, 7]))
    )
    trained = SacHer(cfg, obs_layout_of(env), np.random.default_rng(0))
    trained.load_state_dict(ck.weights)
    seeds = [episode_seed(0, EVAL_SEED_OFFSET + 100 + i) for i in range(6)]

    def dist(learner: SacHer) -> float:
        d = []
        for s in seeds:
            learner.run_episode(env, s, explore=False, learn=False)
            d.append(float(np.linalg.norm(env.arm.ee_pose()[0] - env.goal)))
        return float(np.mean(d))

    try:
        before, after = dist(untrained), dist(trained)
    finally:
        env.close()
    assert after < 0.6 * before, (before, after)


def test_bad_workers_and_addresses_are_one_line_exit_2(tmp_path: Path, capsys):
    base = ["train", "sac_her", "--task", "reach", "--quiet"]
    cases = [
        (["--workers", "0"], "--workers 0: expected a positive number"),
        (["--workers", "2", "--address", "nowhere"], "--address nowhere: expected 'local'"),
        (["--workers", "2", "--address", "127.0.0.1:9"], "--address 127.0.0.1:9: cannot reach"),
    ]
    for i, (extra, msg) in enumerate(cases):
        assert main([*base, "--out", str(tmp_path / str(i)), *extra]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("hybrid-nav: error: ") and msg in err and "\n" not in err, err
    for learner, task, sets, msg in (
        ("actor_critic", "approach", [], "learns from each step"),
        ("cacla", "reach", ["--set", "agents=2"], "not both"),
        ("cacla", "reach", ["--set", "buffer=false"], "buffer=true"),
    ):
        assert (
            main(
                [
                    "train",
                    learner,
                    "--task",
                    task,
                    "--out",
                    str(tmp_path / learner),
                    "--workers",
                    "2",
                    *sets,
                ]
            )
            == 2
        )
        err = capsys.readouterr().err.strip()
        assert msg in err and "\n" not in err, err
        assert not (tmp_path / learner).exists()


@pytest.mark.slow
def test_ray_workers_2_equals_the_in_process_schedule(tmp_path: Path):
    """``--workers 2`` on Ray actors (local Ray on 127.0.0.1, in a namespace of its own) gives
    the run of the in-process reference collector: the result depends on N only."""
    from tests.runner.test_executor import _can_isolate, isolated

    if not _can_isolate():
        pytest.skip("needs unshare, ip and the right to make namespaces")
    sets = " ".join(f"--set {s}" for s in TINY["sac_reach"]["overrides"])
    out = tmp_path / "ray"
    proc = isolated(
        f"{sys.executable} -m hybrid_nav.cli train sac_her --task reach --out {out} "
        f"--episodes 4 --eval-every 2 --eval-episodes 1 --checkpoint-every 2 "
        f"{sets} --workers 2 --quiet"
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    ref = tmp_path / "ref"
    train(
        TrainOptions(
            learner="sac_her",
            task="reach",
            out=ref,
            episodes=4,
            eval_every=2,
            eval_episodes=1,
            checkpoint_every=2,
            progress=False,
            overrides=TINY["sac_reach"]["overrides"],
            collector=in_process_collector(2),
        )
    )
    assert run_digest(out) == run_digest(ref)


@pytest.mark.slow
def test_sigint_in_a_parallel_run_checkpoints_at_the_round_end(tmp_path: Path):
    """SIGINT while rounds are collected: the round finishes, the checkpoint (with the acting
    state of the round in flight) is saved at a round end, and --resume goes on to the end."""
    import os
    import signal
    import threading
    import time

    from hybrid_nav.neural.train import TrainingStopped

    out = tmp_path / "s"

    def watch() -> None:
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < 60:
            try:
                if (out / "metrics.jsonl").read_text().count("\n") >= 1:
                    os.kill(os.getpid(), signal.SIGINT)
                    return
            except OSError:
                pass
            time.sleep(0.002)

    threading.Thread(target=watch, daemon=True).start()
    with pytest.raises(TrainingStopped) as stop:
        _run(out, "cacla_reach", workers=2, episodes=1000, eval_every=1000)
    ck = load_checkpoint(out / "checkpoint.npz")
    done = ck.extra["trainer"]["episode"]
    assert stop.value.episode == done and done % 2 == 0 and 2 <= done < 1000
    assert ck.extra["trainer"]["workers"] == 2
    assert any(k.startswith("__acting__/") for k in ck.weights)
    assert len(_rows(out)) == done
    _run(out, "cacla_reach", workers=2, episodes=done + 3, eval_every=1000, resume=True)
    assert [r["episode"] for r in _rows(out)] == list(range(done + 3))
