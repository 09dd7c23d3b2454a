"""``hybrid-nav show`` and ``hybrid-nav perceive`` run and write their files."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import pytest

from hybrid_nav.cli import main
from tests.helpers import ROOT

LECTURE = ROOT / "scenarios" / "lecture.yaml"


def test_show_writes_three_images(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "show"
    assert main(["show", str(LECTURE), "--out", str(out), "--seed", "3"]) == 0
    for name in ("top.png", "omni.png", "forward.png"):
        img = cv2.imread(str(out / name))
        assert img is not None and img.size > 0, name
    assert cv2.imread(str(out / "omni.png")).shape[:2] == (64 * 3, 256 * 3)
    assert not list(out.glob(".*.tmp")), "no temporary files left behind"
    assert "wrote" in capsys.readouterr().out


def test_perceive_writes_json_and_images(tmp_path: Path) -> None:
    out = tmp_path / "perc"
    rc = main(
        [
            "perceive",
            str(LECTURE),
            "--samples",
            "5",
            "--seed",
            "1",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    assert rc == 0
    data = json.loads((out / "perception.json").read_text())
    for key in (
        "samples",
        "precision",
        "recall",
        "median_bearing_error_deg",
        "p95_bearing_error_deg",
        "precision_all",
        "recall_all",
        "median_bearing_error_deg_all",
        "p95_bearing_error_deg_all",
        "ms_render",
        "ms_detect",
    ):
        assert key in data, key
    assert data["samples"] == 5 and data["ms_render"] > 0 and data["ms_detect"] > 0
    assert data["images"], "example images are listed"
    for name in data["images"]:
        assert (out / name).is_file(), name
    kinds = {name.rsplit("_", 1)[1] for name in data["images"]}
    assert kinds == {"outline.png", "mask.png", "edges.png"}


def test_perceive_same_seed_same_figures(tmp_path: Path) -> None:
    figures = []
    for run in ("a", "b"):
        out = tmp_path / run
        assert (
            main(
                [
                    "perceive",
                    str(LECTURE),
                    "--samples",
                    "3",
                    "--seed",
                    "2",
                    "--out",
                    str(out),
                    "--no-progress",
                    "--examples",
                    "0",
                ]
            )
            == 0
        )
        data = json.loads((out / "perception.json").read_text())
        figures.append({k: v for k, v in data.items() if not k.startswith("ms_")})
    assert figures[0] == figures[1]


def test_perceive_rejects_zero_samples(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["perceive", str(LECTURE), "--samples", "0", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--samples" in err[0]


# ------------------------------------------------------------------------------ CLI manners
def test_a_closed_pipe_ends_quietly() -> None:
    """``hybrid-nav behaviours | head -1``: the reader is gone before the first write."""
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "hybrid_nav.cli", "behaviours"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait() in (0, 141) and "Traceback" not in err and "BrokenPipe" not in err, err


def test_gui_without_a_display_is_one_line_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import sys

    if not sys.platform.startswith("linux"):
        pytest.skip("DISPLAY is an X11 matter")
    monkeypatch.delenv("DISPLAY", raising=False)
    out = tmp_path / "o"
    assert main(["run", "lecture", "--gui", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hybrid-nav: error: --gui: no display"), err
    assert not out.exists()


@pytest.mark.slow
def test_run_episode_reruns_one_episode_with_its_own_seed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hybrid_nav.runner.recording import strip_wall_fields

    path = tmp_path / "s.yaml"
    path.write_text(
        "name: s\nseed: 4\nepisodes: 3\nworld: {robot: {start: random}}\n"
        "tree: {sequence: {children: [take_omni_picture, {wait: {seconds: 0.3}}]}}\n"
        "success: {at_pose: {x: 0, y: 0, tolerance_m: 1.5}}\n"
        "limits: {max_sim_seconds: 2}\n"
    )
    assert main(["run", str(path), "--out", str(tmp_path / "all"), "--quiet"]) == 0
    full = strip_wall_fields(json.loads((tmp_path / "all" / "results.json").read_text()))
    assert len({e["seed"] for e in full["episodes"]}) == 3
    assert [e["success"] for e in full["episodes"]] == [True, False, False]  # seed 4's starts
    for i in (2, 0):
        out = tmp_path / f"ep{i}"
        assert main(["run", str(path), "--episode", str(i), "--out", str(out), "--quiet"]) == 0
        assert f"s: episode {i} (seed {full['episodes'][i]['seed']})" in capsys.readouterr().out
        one = strip_wall_fields(json.loads((out / "results.json").read_text()))
        assert [e["index"] for e in one["episodes"]] == [i]
        assert one["episodes"][0] == full["episodes"][i]
        assert (out / f"path_{i}.png").is_file()
    assert main(["run", str(path), "--episode", "-1", "--out", str(tmp_path / "neg")]) == 2


def test_quiet_is_the_flag_everywhere_and_no_progress_a_hidden_alias() -> None:
    from hybrid_nav.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name in ("run", "eval", "train", "perceive"):
        p = sub.choices[name]  # type: ignore[index]
        flags = {o for a in p._actions for o in a.option_strings}
        assert "--quiet" in flags, name
        assert "--no-progress" not in p.format_help(), name
    args = parser.parse_args(["eval", "dock", "--controller", "scripted", "--no-progress"])
    assert args.quiet is True
