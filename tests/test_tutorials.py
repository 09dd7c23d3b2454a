"""The tutorials' code runs: each page's files are written and its commands run as it says.

A fenced block with a ``title="FILE"`` attribute (```` ```python title="spin.py" ````) is a file
the tutorial writes; each line of a ```` ```sh ```` block is a command the reader runs in that
folder (``hybrid-nav ...`` through :func:`hybrid_nav.cli.main`, ``python FILE`` through
:mod:`runpy`). Untitled Python blocks are fragments: they must compile. A ``pyproject.toml``
block's entry points must name objects the tutorial's files define. After the commands, what the
page says came out is checked (the outputs, the success rates, the training curve).
"""

from __future__ import annotations

import ast
import json
import re
import runpy
import shlex
import tomllib
from pathlib import Path

import pytest

from hybrid_nav.cli import main
from hybrid_nav.registry import ENTRY_POINT_GROUPS, KINDS, registry
from tests.helpers import ROOT

PAGES = ROOT / "docs" / "tutorials"
NAMES = ["behaviour", "controller", "learner", "task", "success"]
FENCE = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```\s*$", re.S | re.M)
TITLE = re.compile(r'title="([^"]+)"')


def blocks(name: str) -> list[tuple[str, str | None, str]]:
    """(language, file name or None, body) of every fenced block of tutorial ``name``."""
    text = (PAGES / f"{name}.md").read_text(encoding="utf-8")
    out = []
    for lang, attrs, body in FENCE.findall(text):
        title = TITLE.search(attrs)
        out.append((lang, title.group(1) if title else None, body))
    return out


def commands(name: str) -> list[str]:
    return [
        line.strip()
        for lang, _, body in blocks(name)
        if lang == "sh"
        for line in body.splitlines()
        if line.strip() and not line.startswith("#")
    ]


@pytest.fixture
def clean_registries():
    """Unregister what a tutorial's plugins registered, so tests stay independent."""
    import gymnasium

    before = {kind: set(registry(kind).keys()) for kind in KINDS}
    envs = set(gymnasium.registry)
    yield
    for kind in KINDS:
        for key in set(registry(kind).keys()) - before[kind]:
            registry(kind).unregister(key)
    for env_id in set(gymnasium.registry) - envs:
        gymnasium.registry.pop(env_id, None)


def run_tutorial(name: str, folder: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Write the page's files into ``folder`` and run its commands there."""
    for _lang, title, body in blocks(name):
        if title:
            path = folder / title
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(body, encoding="utf-8")
    monkeypatch.chdir(folder)
    cmds = commands(name)
    assert cmds, f"{name}.md has no commands"
    for cmd in cmds:
        argv = shlex.split(cmd)
        if argv[0] == "hybrid-nav":
            assert main(argv[1:]) == 0, cmd
        elif argv[0] == "python":
            runpy.run_path(str(folder / argv[1]), run_name="__main__")
        else:
            pytest.fail(f"{name}.md: a command the test cannot run: {cmd}")


def results(folder: Path, out: str) -> dict:
    return json.loads((folder / out / "results.json").read_text())


@pytest.mark.parametrize("name", NAMES)
def test_fragments_compile_and_files_are_named(name):
    found = blocks(name)
    assert any(title for _, title, _ in found), f"{name}.md writes no file"
    for lang, title, body in found:
        if lang == "python":
            compile(body, f"{name}.md:{title or 'fragment'}", "exec")
        assert lang in {"python", "yaml", "toml", "sh"}, (name, lang)


@pytest.mark.parametrize("name", NAMES)
def test_entry_points_name_the_tutorials_objects(name):
    files = {title: body for _, title, body in blocks(name) if title}
    if "pyproject.toml" not in files:
        pytest.skip("no pyproject.toml")
    project = tomllib.loads(files["pyproject.toml"])["project"]
    groups = project["entry-points"]
    assert groups and set(groups) <= set(ENTRY_POINT_GROUPS.values())
    for group, entries in groups.items():
        for entry_name, value in entries.items():
            target = value.split()[0]
            module, _, attr = target.partition(":")
            source = files.get(module.replace(".", "/") + ".py")
            assert source is not None, f"{group} {entry_name}: no file for module {module}"
            top = {
                n.name
                for n in ast.parse(source).body
                if isinstance(n, ast.ClassDef | ast.FunctionDef)
            }
            assert attr in top, f"{group} {entry_name}: {module} defines no {attr}"
            if group == "hybrid_nav.controllers":
                assert "." in entry_name  # PHASE.NAME


@pytest.mark.slow
def test_behaviour_tutorial(tmp_path, monkeypatch, capsys, clean_registries):
    run_tutorial("behaviour", tmp_path, monkeypatch)
    out = capsys.readouterr().out
    assert "spin.yaml: ok (tree inline, 4 nodes; 1 episodes; success tree)" in out
    assert re.search(r"^spin\s+\[behaviour\]", out, re.M)
    doc = results(tmp_path, "out/spin")
    assert doc["success_rate"] == 1.0 and doc["success_rule"] == [{"name": "tree", "params": {}}]
    assert (tmp_path / "out" / "spin" / "report.html").is_file()
    assert out.rstrip().endswith("1.0")  # run_spin.py's success rate
    # the mistake the page names is one line naming the key path, exit status 2
    bad = tmp_path / "spin.yaml"
    bad.write_text(bad.read_text().replace("turn: -0.3", "turn: 3"))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "tree.sequence.children[1].spin.turn" in err and len(err.splitlines()) == 1


@pytest.mark.slow
def test_controller_tutorial(tmp_path, monkeypatch, capsys, clean_registries):
    run_tutorial("controller", tmp_path, monkeypatch)
    out = capsys.readouterr().out
    assert re.search(r"approach: [^;]*\bsteer\b", out)  # listed among the approach controllers
    doc = results(tmp_path, "out/steer")
    assert doc["success_rate"] == 1.0
    phases = doc["episodes"][0]["phases"]
    assert [p["name"] for p in phases] == ["approach"] and phases[0]["status"] == "SUCCESS"
    assert phases[0]["end_s"] < 10.0
    bad = tmp_path / "steer.yaml"
    bad.write_text(bad.read_text().replace("gain: 2.0", "gian: 2"))
    assert main(["validate", str(bad)]) == 2
    assert "controllers.approach" in capsys.readouterr().err


def test_learner_tutorial(tmp_path, monkeypatch, capsys, clean_registries):
    run_tutorial("learner", tmp_path, monkeypatch)
    out = capsys.readouterr().out
    assert re.search(r"^place_ac\s+\[pointmass\]", out, re.M)
    run = tmp_path / "out" / "place_ac"
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in rows] == [0, 1, 2] and all("td_error" in r for r in rows)
    assert (run / "checkpoint.npz").is_file() and (run / "eval.jsonl").is_file()
    assert "pointmass/place_ac" in out
    # --set validates through the Config model
    assert (
        main(
            [
                "train",
                "place_ac",
                "--plugin",
                "place_ac.py",
                "--task",
                "pointmass",
                "--out",
                "out/bad",
                "--set",
                "sigma=fast",
            ]
        )
        == 2
    )
    assert "sigma" in capsys.readouterr().err


def test_task_tutorial(tmp_path, monkeypatch, capsys, clean_registries):
    run_tutorial("task", tmp_path, monkeypatch)
    assert "['x', 'vx']" in capsys.readouterr().out
    evals = [
        json.loads(line)
        for line in (tmp_path / "out" / "line" / "eval.jsonl").read_text().splitlines()
    ]
    assert [e["episode"] for e in evals] == [10, 20, 30, 40]
    assert all(e["success"] == 1.0 for e in evals)
    assert evals[-1]["mean_steps"] < 0.5 * evals[0]["mean_steps"]  # the gains improved


@pytest.mark.slow
def test_success_tutorial(tmp_path, monkeypatch, capsys, clean_registries):
    run_tutorial("success", tmp_path, monkeypatch)
    assert "success tree + travelled + west_of" in capsys.readouterr().out
    doc = results(tmp_path, "out/back_off")
    assert doc["success_rate"] == 1.0
    assert [r["name"] for r in doc["success_rule"]] == ["tree", "travelled", "west_of"]
    assert doc["success_rule"][1]["params"] == {"min_m": 0.3}
    # the page's failing variant fails with its condition's code
    scenario = tmp_path / "back_off.yaml"
    scenario.write_text(scenario.read_text().replace("x: -0.2", "x: -1.0"))
    assert main(["run", str(scenario), "--out", "out/far", "--quiet", "--no-report"]) == 0
    episode = results(tmp_path, "out/far")["episodes"][0]
    assert episode["failure"] == "WEST_OF_NOT_MET"
