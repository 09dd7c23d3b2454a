"""Hardened input and outputs (issue 22, items 5-7): every user mistake is one line and exit 2,
outputs never escape ``out/`` or mix, and interrupted work keeps what was finished.

The probes are the issue's "Tracebacks on user mistakes" and "Bad scenarios pass" lists, the
checkpoint cases, and the output-folder rules. The training cases use ``gaussian_ac`` on the
pure-numpy ``pointmass`` task (milliseconds an episode).
"""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from hybrid_nav.cli import main
from hybrid_nav.errors import UsageError
from tests.helpers import ROOT, one_line_error

# ------------------------------------------------------------------------------ scenarios
BASE = """name: probe
world:
  arena: {size: [6.0, 6.0]}
  table: {position: [2.0, 0.0]}
  obstacles: [{position: [0.5, 1.0]}]
  distractors: [{position: [-1.5, -2.0], colour: blue}]
  decoys: [{position: [-1.5, 1.5]}]
"""

BAD_SCENARIOS = {
    "nan arena": ("world: {arena: {size: [.nan, 6.0]}}\n", "world.arena.size[0]", "finite"),
    "inf arena": ("world: {arena: {size: [6.0, .inf]}}\n", "world.arena.size[1]", "finite"),
    "nan position": ("world: {table: {position: [.nan, 0.0]}}\n", "world.table.position", "finite"),
    "inf obstacle": (
        "world: {obstacles: [{position: [-.inf, 0.0]}]}\n",
        "world.obstacles[0].position",
        "finite",
    ),
    "nan yaw": ("world: {table: {yaw_deg: .nan}}\n", "world.table.yaw_deg", "finite"),
    "negative table": ("world: {table: {size: [0.6, -0.8, 0.45]}}\n", "world.table.size[1]", "> 0"),
    "zero table": ("world: {table: {size: [0.0, 0.8, 0.45]}}\n", "world.table.size[0]", "> 0"),
    "zero obstacle": (
        "world: {obstacles: [{position: [0.5, 1.0], size: [0.4, 0, 0.5]}]}\n",
        "world.obstacles[0].size[1]",
        "> 0",
    ),
    "negative distractor": (
        "world: {distractors: [{position: [-1.5, -2.0], colour: blue, size: [0.3, 0.3, -0.6]}]}\n",
        "world.distractors[0].size[2]",
        "> 0",
    ),
    "negative decoy": (
        "world: {decoys: [{position: [-1.5, 1.5], size: [-0.6, 0.8, 0.3]}]}\n",
        "world.decoys[0].size[0]",
        "> 0",
    ),
    "zero landmark": (
        "world: {landmark: {size: [0.25, 0.0, 0.4]}}\n",
        "world.landmark.size[1]",
        "> 0",
    ),
    "negative clutter": (
        "world: {clutter: [{offset: [0.3, 0.1], size: [0.05, -0.05, 0.1]}]}\n",
        "world.clutter[0].size[1]",
        "> 0",
    ),
    "inf fault time": (
        "faults: [{kind: kidnap, phase: approach, after_s: .inf}]\n",
        "faults[0].after_s",
        "finite",
    ),
    "negative fault time": (
        "faults: [{kind: kidnap, phase: approach, after_s: -1}]\n",
        "faults[0].after_s",
        "greater than or equal to 0",
    ),
    "nan fault duration": (
        "faults: [{kind: occlude, phase: approach, duration_s: .nan}]\n",
        "faults[0].duration_s",
        "finite",
    ),
    "inf max_sim_seconds": (
        "limits: {max_sim_seconds: .inf}\n",
        "limits.max_sim_seconds",
        "finite",
    ),
    "nan noise": ("world: {robot: {noise: {image: .nan}}}\n", "world.robot.noise.image", "finite"),
    "negative seed": ("seed: -1\n", "seed (line 1)", "from 0 to 2**63 - 1"),
    "negative poster seed": (
        "world: {arena: {posters: {count: 3, seed: -4}}}\n",
        "world.arena.posters.seed",
        "seed",
    ),
    "huge seed": ("seed: 99999999999999999999\n", "seed (line 1)", "between -2**63"),
    "5000-digit integer": ("seed: " + "7" * 5000 + "\n", "seed (line 1)", "5000 digits"),
    "huge hex": ("episodes: 0x" + "f" * 3000 + "\n", "episodes (line 1)", "digits"),
    "position outside": (
        "world: {table: {position: [9.0, 0.0]}}\n",
        "world.table.position",
        "inside the arena",
    ),
    "start outside": (
        "world: {robot: {start: [0.0, 40.0, 0.0]}}\n",
        "world.robot.start",
        "inside the arena",
    ),
    "start nan": ("world: {robot: {start: [0.0, .nan, 0.0]}}\n", "world.robot.start", "finite"),
    "can off the table": (
        "world: {can: {offset: [0.9, 0.0]}}\n",
        "world.can.offset",
        "on the table top",
    ),
    "colour nan": (
        "world: {landmark: {colour: [1.0, .nan, 0.0]}}\n",
        "world.landmark.colour",
        "colour",
    ),
    "duplicate key": ("seed: 1\nseed: 2\n", "seed (line 2)", "duplicate key (first at line 1)"),
    "nested duplicate": (
        "world:\n  table: {position: [2.0, 0.0]}\n  table: {yaw_deg: 3}\n",
        "world.table (line 3)",
        "duplicate key",
    ),
    "list as a key": ("[1, 2]: 3\n", "(line 1)", "a key that is a list"),
    "number as a key": ("world: {1: 2}\n", "world", "a key that is 1"),
    "boolean as a key": ("on: 1\n", "(line 1)", "boolean true"),
    "nested 3000 deep": ("tree: " + "[" * 3000 + "]" * 3000 + "\n", "<yaml>", "nested"),
    "nested 50 deep": ("tree: " + "{a: " * 50 + "1" + "}" * 50 + "\n", "tree.a.a", "nested"),
    "alias that holds itself": ("&a [1, *a]\n", "[1]", "contains itself"),
    "mapping alias that holds itself": ("tree: &a [1, *a]\n", "(line 1)", "recursive"),
    "nan tree parameter": (
        "tree: {lecture: {dock: {timeout_s: .nan}}}\n",
        "tree.lecture.dock.timeout_s",
        "(line 1)",
    ),
    "nan controller parameter": (
        "controllers: {approach: {name: scripted, cruise: .nan}}\n",
        "controllers.approach.cruise",
        "nan",
    ),
    "non-printable key": ('"a\\nb": 1\n', "a\\nb", "unknown key"),
}


@pytest.mark.parametrize("name", sorted(BAD_SCENARIOS))
def test_bad_scenario_is_one_line_exit_2(name: str, tmp_path: Path, capsys) -> None:
    text, *expected = BAD_SCENARIOS[name]
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert main(["validate", str(path)]) == 2
    one_line_error(capsys, str(path), *expected)


def test_the_base_of_the_probes_is_valid(tmp_path: Path, capsys) -> None:
    path = tmp_path / "base.yaml"
    path.write_text(BASE)
    assert main(["validate", str(path)]) == 0


@pytest.mark.parametrize(
    "raw, expected",
    [
        (b"name: caf\xe9\n", "not UTF-8 text (byte 0xe9 at offset 9)"),
        (b"name: x\nseed: 1\n\xff\xfe\n", "(line 3): not UTF-8"),
        (b"name: x\x00\n", "#x0000 is not allowed"),
    ],
)
def test_unreadable_text_is_one_line(raw: bytes, expected: str, tmp_path: Path, capsys) -> None:
    path = tmp_path / "bytes.yaml"
    path.write_bytes(raw)
    assert main(["validate", str(path)]) == 2
    one_line_error(capsys, str(path), expected)


def test_fifo_and_folder_are_refused_without_hanging(tmp_path: Path, capsys) -> None:
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    t0 = time.perf_counter()
    assert main(["validate", str(fifo)]) == 2
    assert time.perf_counter() - t0 < 5
    one_line_error(capsys, str(fifo), "a FIFO")
    assert main(["run", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    one_line_error(capsys, str(tmp_path), "got a folder")
    assert main(["validate", str(tmp_path / "missing.yaml")]) == 2
    one_line_error(capsys, "missing.yaml", "No such file")


@pytest.mark.parametrize("folder", ["scenarios", "hybrid_nav/scenarios"])
def test_every_packaged_scenario_validates(folder: str, capsys) -> None:
    paths = sorted((ROOT / folder).glob("*.yaml"))
    assert len(paths) >= 10
    for path in paths:
        assert main(["validate", str(path)]) == 0, capsys.readouterr().err
    assert capsys.readouterr().out.count(": ok (") == len(paths)


def test_the_two_scenario_folders_agree() -> None:
    a = {p.name: p.read_bytes() for p in (ROOT / "scenarios").glob("*.yaml")}
    b = {p.name: p.read_bytes() for p in (ROOT / "hybrid_nav" / "scenarios").glob("*.yaml")}
    assert a["composed.yaml"] == b["composed.yaml"]


# ---------------------------------------------------------------------------------- the CLI
@pytest.mark.parametrize(
    "argv, expected",
    [
        (["run", "lecture", "--seed", "-1"], "argument --seed: expected a seed from 0"),
        (["run", "lecture", "--episodes", "0"], "argument --episodes: expected a positive"),
        (["run", "lecture", "--seed", "1e3"], "expected a seed (an integer >= 0), got '1e3'"),
        (["eval", "grasp", "--controller", "ik", "--episodes", "-3"], "--episodes"),
        (["eval", "grasp", "--controller", "ik", "--seed", "-1"], "--seed"),
        (
            [
                "train",
                "gaussian_ac",
                "--task",
                "pointmass",
                "--out",
                "x",
                "--checkpoint-every",
                "0",
            ],
            "--checkpoint-every",
        ),
        (
            [
                "train",
                "gaussian_ac",
                "--task",
                "pointmass",
                "--out",
                "x",
                "--resume",
                "--overwrite",
            ],
            "not allowed with",
        ),
        (["perceive", "lecture", "--out", "x", "--examples", "-1"], "--examples"),
        (["sample-worlds", "--n", "0", "--out", "x"], "--n"),
        (["nonsense"], "invalid choice"),
        ([], "required"),
    ],
)
def test_cli_mistakes_are_one_line(argv: list[str], expected: str, capsys) -> None:
    assert main(argv) == 2
    one_line_error(capsys, expected)


def test_out_that_is_a_file_or_unwritable_is_refused_first(tmp_path: Path, capsys) -> None:
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert main(["run", "lecture", "--out", str(afile), "--quiet"]) == 2
    one_line_error(capsys, "--out", "exists and is not a folder")
    assert main(["run", "lecture", "--out", str(afile / "sub"), "--quiet"]) == 2
    one_line_error(capsys, "--out", "cannot create folder")
    assert (
        main(
            [
                "train",
                "gaussian_ac",
                "--task",
                "pointmass",
                "--out",
                str(afile),
                "--episodes",
                "1",
                "--quiet",
            ]
        )
        == 2
    )
    one_line_error(capsys, "--out", "not a folder")
    t0 = time.perf_counter()
    assert (
        main(
            [
                "eval",
                "pointmass",
                "--controller",
                "gaussian_ac",
                "--episodes",
                "1000",
                "--json",
                str(afile / "e.json"),
                "--no-progress",
            ]
        )
        == 2
    )
    assert time.perf_counter() - t0 < 10  # refused before 1000 episodes, not after
    one_line_error(capsys, "--json", "is not a folder")
    assert (
        main(
            [
                "eval",
                "pointmass",
                "--controller",
                "gaussian_ac",
                "--json",
                str(tmp_path),
                "--no-progress",
            ]
        )
        == 2
    )
    one_line_error(capsys, "--json", "is a folder")
    assert main(["tree", "lecture", "--out", str(afile / "t.txt")]) == 2
    one_line_error(capsys, "--out")


# --------------------------------------------------------------------------- output folders
@pytest.mark.parametrize(
    "name, folder",
    [
        ("/etc/passwd", "_etc_passwd"),
        ("../../x", "_.._x"),
        ("..", "scenario"),
        ("a/b", "a_b"),
        ("lecture", "lecture"),
        ("", "scenario"),
        (".hidden", "hidden"),
        ("x" * 300, "x" * 100),
    ],
)
def test_default_out_stays_inside_out(name: str, folder: str, tmp_path: Path) -> None:
    from hybrid_nav.outdir import default_out

    out = default_out(name, tmp_path / "out")
    assert out == tmp_path / "out" / folder
    assert out.resolve().parent == (tmp_path / "out").resolve()


def test_a_busy_folder_is_refused(tmp_path: Path, capsys) -> None:
    from hybrid_nav.outdir import OutputFolder

    out = tmp_path / "busy"
    with OutputFolder(out, finished=(), outputs=()):
        with pytest.raises(
            UsageError, match=f"in use by another run or train \\(process {os.getpid()}\\)"
        ):
            OutputFolder(out, finished=(), outputs=()).acquire()
        assert (
            main(
                [
                    "train",
                    "gaussian_ac",
                    "--task",
                    "pointmass",
                    "--out",
                    str(out),
                    "--episodes",
                    "1",
                    "--quiet",
                ]
            )
            == 2
        )
        one_line_error(capsys, str(out), "in use")
        assert main(["run", "lecture", "--out", str(out), "--quiet"]) == 2
        one_line_error(capsys, str(out), "in use")
    with OutputFolder(out, finished=(), outputs=()):  # free again
        pass


def test_leftover_temp_files_are_cleaned_when_the_folder_is_taken(tmp_path: Path) -> None:
    from hybrid_nav.outdir import OutputFolder

    (tmp_path / ".results.json.k2j3h4.tmp").write_text("{")
    (tmp_path / ".checkpoint.npz.a1b2c3.tmp").write_bytes(b"PK")
    (tmp_path / "notes.tmp").write_text("mine")
    with OutputFolder(tmp_path, finished=(), outputs=()):
        pass
    assert sorted(p.name for p in tmp_path.iterdir()) == [".hybrid-nav.lock", "notes.tmp"]


def test_finished_folder_needs_overwrite_or_resume(tmp_path: Path) -> None:
    from hybrid_nav.outdir import OutputFolder

    (tmp_path / "results.json").write_text("{}")
    (tmp_path / "timeline_7.png").write_bytes(b"old")
    (tmp_path / "mine.txt").write_text("keep")
    kw = {"finished": ("results.json",), "outputs": ("results.json", "timeline_*.png")}
    with pytest.raises(UsageError, match="holds earlier work \\(results.json\\)"):
        OutputFolder(tmp_path, **kw).acquire()
    with OutputFolder(tmp_path, resume=True, **kw) as folder:
        assert folder.earlier == ["results.json"]
    assert (tmp_path / "timeline_7.png").exists()
    with OutputFolder(tmp_path, overwrite=True, **kw):
        pass
    assert sorted(p.name for p in tmp_path.iterdir()) == [".hybrid-nav.lock", "mine.txt"]


# ------------------------------------------------------------------------------- checkpoints
TRAIN = [
    "train",
    "gaussian_ac",
    "--task",
    "pointmass",
    "--seed",
    "3",
    "--quiet",
    "--eval-every",
    "100",
    "--eval-episodes",
    "1",
]


def _rows(out: Path) -> list[dict]:
    rows = [json.loads(x) for x in (out / "metrics.jsonl").read_text().splitlines()]
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def _checkpoint(path: Path, meta: object, weights: dict | None = None) -> None:
    import io

    buf = io.BytesIO()
    np.savez(
        buf, __meta__=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8), **(weights or {})
    )
    path.write_bytes(buf.getvalue())


def test_bad_checkpoints_are_one_line(tmp_path: Path, capsys) -> None:
    ck = tmp_path / "list.npz"
    _checkpoint(ck, [1, 2, 3])
    npy = tmp_path / "weights.npy"
    np.save(npy, np.zeros(3))
    for path, expected in (
        (ck, "metadata is list; expected a mapping"),
        (npy, "a single NumPy array (.npy)"),
    ):
        assert (
            main(
                [
                    "eval",
                    "pointmass",
                    "--controller",
                    "gaussian_ac",
                    "--checkpoint",
                    str(path),
                    "--episodes",
                    "1",
                    "--no-progress",
                ]
            )
            == 2
        )
        one_line_error(capsys, str(path), expected)
    wrong = tmp_path / "wrong.npz"
    _checkpoint(
        wrong, {"format": 1, "learner": "gaussian_ac", "phase": "pointmass", "obs_layout": {"a": 1}}
    )
    assert (
        main(
            [
                "eval",
                "pointmass",
                "--controller",
                "gaussian_ac",
                "--checkpoint",
                str(wrong),
                "--episodes",
                "1",
                "--no-progress",
            ]
        )
        == 2
    )
    one_line_error(capsys, "obs_layout")


@pytest.mark.slow
def test_resume_needs_trainer_state(tmp_path: Path, capsys) -> None:
    from hybrid_nav.neural.checkpoint import load_checkpoint, save_checkpoint

    out = tmp_path / "run"
    assert main([*TRAIN, "--out", str(out), "--episodes", "1"]) == 0
    ck = load_checkpoint(out / "checkpoint.npz")
    ck.extra = {"learner": ck.extra["learner"]}  # as a checkpoint from elsewhere
    save_checkpoint(out / "checkpoint.npz", ck)
    assert main([*TRAIN, "--out", str(out), "--episodes", "2", "--resume"]) == 2
    one_line_error(capsys, "checkpoint.npz", "no trainer state", "--overwrite")
    assert main([*TRAIN, "--out", str(out), "--episodes", "2"]) == 2
    one_line_error(capsys, "holds earlier work (checkpoint.npz)", "--resume", "--overwrite")
    assert main([*TRAIN, "--out", str(out), "--episodes", "2", "--overwrite"]) == 0
    assert len(_rows(out)) == 2


@pytest.mark.slow
def test_torn_metrics_line_is_dropped_and_redone(tmp_path: Path, capsys) -> None:
    straight, split = tmp_path / "straight", tmp_path / "split"
    assert main([*TRAIN, "--out", str(straight), "--episodes", "2"]) == 0
    assert main([*TRAIN, "--out", str(split), "--episodes", "1"]) == 0
    # a process killed while writing the next episode's line leaves it torn
    with open(split / "metrics.jsonl", "a") as fh:
        fh.write('{"episode": 1, "ste')
    assert main([*TRAIN, "--out", str(split), "--episodes", "2", "--resume"]) == 0
    assert _rows(split) == _rows(straight)
    with open(split / "metrics.jsonl", "r+") as fh:  # a bad line before the last: one line
        lines = fh.read().splitlines()
        lines[0] = "not json"
        fh.seek(0)
        fh.write("\n".join(lines) + "\n")
        fh.truncate()
    assert main([*TRAIN, "--out", str(split), "--episodes", "3", "--resume"]) == 2
    one_line_error(capsys, "metrics.jsonl: line 1")


@pytest.mark.slow
def test_checkpoint_every_sets_the_interval(tmp_path: Path, monkeypatch) -> None:
    from hybrid_nav.neural import train as train_mod

    saved: list[int] = []
    real = train_mod.save_checkpoint

    def spy(path, ckpt):  # the real save, remembering at which episode it came
        saved.append(ckpt.extra["trainer"]["episode"])
        real(path, ckpt)

    monkeypatch.setattr(train_mod, "save_checkpoint", spy)
    assert (
        main([*TRAIN, "--out", str(tmp_path / "a"), "--episodes", "5", "--checkpoint-every", "2"])
        == 0
    )
    assert saved == [2, 4, 5]


def _signal_when(predicate, signum: int = signal.SIGINT, timeout: float = 60.0) -> None:
    """Send ``signum`` to this process once ``predicate()`` holds (from a helper thread; the
    handler runs in the main thread)."""

    def watch() -> None:
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < timeout:
            if predicate():
                os.kill(os.getpid(), signum)
                return
            time.sleep(0.005)

    threading.Thread(target=watch, daemon=True).start()


def _lines(path: Path) -> int:
    try:
        return len(path.read_text().splitlines())
    except OSError:
        return 0


@pytest.mark.parametrize(
    "signum", [signal.SIGINT, pytest.param(signal.SIGTERM, marks=pytest.mark.slow)]
)
@pytest.mark.slow
def test_signal_saves_a_checkpoint_and_resume_goes_on(signum: int, tmp_path: Path, capsys) -> None:
    """SIGINT or SIGTERM mid-run: the checkpoint of the episodes done is saved (exit 128 + N);
    --resume to a few more episodes gives what one run straight through gives."""
    from hybrid_nav.neural.checkpoint import load_checkpoint

    split = tmp_path / "split"
    _signal_when(lambda: _lines(split / "metrics.jsonl") >= 1, signum)
    rc = main([*TRAIN, "--out", str(split), "--episodes", "100000"])
    assert rc == 128 + signum
    assert "continue with --resume" in capsys.readouterr().err
    done = load_checkpoint(split / "checkpoint.npz").extra["trainer"]["episode"]
    assert 1 <= done < 100000 and len(_rows(split)) == done
    assert main([*TRAIN, "--out", str(split), "--episodes", str(done + 1), "--resume"]) == 0
    straight = tmp_path / "straight"
    assert main([*TRAIN, "--out", str(straight), "--episodes", str(done + 1)]) == 0
    assert _rows(split) == _rows(straight)


@pytest.mark.slow
def test_sarsa_stopped_in_teacher_trials_keeps_them(tmp_path: Path, capsys) -> None:
    """SIGINT during SARSA's teacher trials: a checkpoint with the finished trials; --resume
    records only the rest and ends as the run straight through."""
    from hybrid_nav.neural.checkpoint import load_checkpoint
    from hybrid_nav.neural.train import TrainingStopped, TrainOptions, train

    def opts(out: Path, trials: int, resume: bool = False) -> TrainOptions:
        return TrainOptions(
            "sarsa",
            "dock",
            out,
            episodes=1,
            seed=2,
            resume=resume,
            overrides=[f"teacher_trials={trials}"],
            eval_every=5,
            eval_episodes=1,
            progress=False,
            max_episode_steps=30,
        )

    split = tmp_path / "split"
    t_config: list[float] = []

    def late() -> bool:  # 1 s into the teacher trials (config.yaml comes just before)
        if (split / "config.yaml").exists() and not t_config:
            t_config.append(time.perf_counter())
        return bool(t_config) and time.perf_counter() - t_config[0] > 1.0

    _signal_when(late)
    with pytest.raises(TrainingStopped):
        train(opts(split, 10_000))  # far more trials than 1 s holds
    ck = load_checkpoint(split / "checkpoint.npz")
    state = ck.extra["trainer"]
    assert state["pretrain_done"] is False and ck.metrics["episodes"] == 0
    kept = state["pretrain_progress"].get("trials", 0)
    assert kept >= 1
    assert len(ck.weights["__pretrain__/teacher_memory"]) > 0
    # resumed with one trial more to go (the override), against a run of as many trials
    train(opts(split, kept + 1, resume=True))
    straight = tmp_path / "straight"
    train(opts(straight, kept + 1))
    a = load_checkpoint(split / "checkpoint.npz")
    b = load_checkpoint(straight / "checkpoint.npz")
    assert all(np.array_equal(a.weights[k], b.weights[k]) for k in b.weights)
    assert a.extra["trainer"]["pretrain"] == b.extra["trainer"]["pretrain"]

    def rows(out: Path) -> list[dict]:
        return [
            {k: v for k, v in r.items() if k not in ("wall_s", "cpu_s")}
            for r in map(json.loads, (out / "metrics.jsonl").read_text().splitlines())
        ]

    assert rows(split) == rows(straight)


def test_sarsa_teacher_progress_round_trip() -> None:
    """The finished teacher trials, taken up by a fresh learner, end in the same weights as
    one pretraining straight through (the trials are recorded on the real Dock-v0)."""

    from hybrid_nav.neural.base import learner_class
    from hybrid_nav.neural.train import _Envs, obs_layout_of

    cls = learner_class("sarsa")
    env = _Envs("dock", None, 25, cls.task_envs.get("dock")).get(0)
    cfg = cls.default_config("dock").replace(teacher_trials=3)
    layout = obs_layout_of(env)

    def fresh():
        return cls(cfg, layout, np.random.default_rng(5))

    straight = fresh()
    straight.pretrain(env)
    part = fresh()
    part.record_teacher(env, 2)  # two of three trials, then "stopped"
    info, arrays = part.pretrain_progress()
    assert info["trials"] == 2
    resumed = fresh()
    resumed.load_pretrain_progress(info, arrays)
    logs = resumed.pretrain(env)
    env.close()
    assert logs["teacher_trials"] == 3
    assert resumed.teacher_steps == straight.teacher_steps
    assert np.array_equal(resumed.W, straight.W)


# ------------------------------------------------------------------------------------ runs
QUICK = """name: {name}
seed: 4
world:
  arena: {{size: [6.0, 6.0]}}
  robot: {{start: [0.2, 0.4, 10.0], base: planar}}
  table: {{position: [2.0, 0.0]}}
episodes: 3
limits: {{max_sim_seconds: 0.5}}
"""


@pytest.mark.slow
def test_run_stopped_keeps_finished_episodes_and_resume_completes(
    tmp_path: Path, capsys, monkeypatch
) -> None:
    """Ctrl-C after the first episode: results.json says complete false with the finished
    episodes and their plots; --resume runs the rest; --overwrite starts again."""
    from hybrid_nav.runner.recording import strip_wall_fields

    path = tmp_path / "quick.yaml"
    path.write_text(QUICK.format(name="../../escape"))
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out" / "_.._escape"  # the name made safe, inside out/

    def one_done() -> bool:
        try:
            return json.loads((out / "results.json").read_text())["episodes_done"] >= 1
        except (OSError, ValueError, KeyError):
            return False

    _signal_when(one_done)
    assert main(["run", str(path), "--quiet"]) == 130
    assert "continue with --resume" in capsys.readouterr().err
    doc = json.loads((out / "results.json").read_text())
    assert doc["complete"] is False and doc["episodes_requested"] == 3
    k = doc["episodes_done"]
    assert 1 <= k < 3 and len(doc["episodes"]) == k
    assert all((out / f"timeline_{i}.png").exists() for i in range(k))
    capsys.readouterr()
    assert main(["run", str(path), "--quiet"]) == 2
    one_line_error(capsys, "holds earlier work", "--resume")
    assert main(["run", str(path), "--quiet", "--episodes", "2", "--resume"]) == 2
    one_line_error(capsys, "--resume", "with 3 episodes")
    assert main(["run", str(path), "--quiet", "--resume"]) == 0
    resumed = json.loads((out / "results.json").read_text())
    assert resumed["complete"] and resumed["episodes_done"] == 3
    assert resumed["episodes"][:k] == doc["episodes"]
    assert main(["run", str(path), "--quiet", "--overwrite", "--episodes", "1"]) == 0
    again = json.loads((out / "results.json").read_text())
    assert again["complete"] and again["episodes_done"] == 1
    assert strip_wall_fields(again)["episodes"] == strip_wall_fields(resumed)["episodes"][:1]
    assert not (out / "timeline_2.png").exists()  # the old run's files are gone, not mixed
