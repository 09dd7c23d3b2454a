"""``hybrid-nav show`` and ``hybrid-nav perceive`` run and write their files."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import pytest

from hybrid_nav.cli import main

LECTURE = Path(__file__).resolve().parents[1] / "scenarios" / "lecture.yaml"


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
    rc = main(["perceive", str(LECTURE), "--samples", "5", "--seed", "1", "--out", str(out),
               "--no-progress"])
    assert rc == 0
    data = json.loads((out / "perception.json").read_text())
    for key in ("samples", "precision", "recall", "median_bearing_error_deg",
                "p95_bearing_error_deg", "precision_all", "recall_all",
                "median_bearing_error_deg_all", "p95_bearing_error_deg_all", "ms_render",
                "ms_detect"):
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
        assert main(["perceive", str(LECTURE), "--samples", "3", "--seed", "2", "--out",
                     str(out), "--no-progress", "--examples", "0"]) == 0
        data = json.loads((out / "perception.json").read_text())
        figures.append({k: v for k, v in data.items() if not k.startswith("ms_")})
    assert figures[0] == figures[1]


def test_perceive_rejects_zero_samples(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["perceive", str(LECTURE), "--samples", "0", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--samples" in err[0]
