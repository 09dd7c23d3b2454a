"""The executor and sweeps: the same per-episode results with any number of workers, resumed
sweeps, and one-line errors for bad input.

Anything that starts Ray runs in a subprocess inside network and PID namespaces of its own
(``unshare -n -p -f --mount-proc``, loopback up): every connection stays on 127.0.0.1 and every
Ray process ends with the namespace.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from hybrid_nav.cli import main
from hybrid_nav.runner.recording import strip_wall_fields
from hybrid_nav.runner.sweep import wilson
from tests.helpers import ROOT

SCENARIO = """
name: short
seed: 3
world:
  arena: {size: [6.0, 6.0]}
  robot: {start: random}
  table: {position: [2.0, 0.0], yaw_deg: 0}
  landmark: {colour: red}
  obstacles:
    - {position: [-1.0, 1.5], size: [0.4, 0.4, 0.5]}
tree: lecture
controllers: {approach: scripted, dock: scripted, grasp: ik}
episodes: 3
limits: {max_sim_seconds: 4}
"""


def _can_isolate() -> bool:
    if not (shutil.which("unshare") and shutil.which("ip")):
        return False
    probe = subprocess.run(
        ["unshare", "-n", "-p", "-f", "--mount-proc", "ip", "link", "set", "lo", "up"],
        capture_output=True,
    )
    return probe.returncode == 0


needs_netns = pytest.mark.skipif(
    not _can_isolate(),
    reason="needs unshare (util-linux), ip (iproute2) and the right to make namespaces",
)


def isolated(script: str, timeout: float = 600) -> subprocess.CompletedProcess:
    """Run a bash ``script`` in network + PID namespaces of its own, loopback up, with this
    tree first on PYTHONPATH and the venv's binaries on PATH."""
    env = dict(
        os.environ,
        PYTHONPATH=str(ROOT),
        PATH=f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}",
    )
    return subprocess.run(
        [
            "unshare",
            "-n",
            "-p",
            "-f",
            "--mount-proc",
            "bash",
            "-c",
            "set -e\nip link set lo up\n" + script,
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=timeout,
    )


def _scenario(tmp_path: Path) -> Path:
    path = tmp_path / "short.yaml"
    path.write_text(SCENARIO)
    return path


def test_wilson_interval():
    assert wilson(5, 10) == (0.2366, 0.7634)
    assert wilson(0, 10) == (0.0, 0.2775)
    assert wilson(10, 10) == (0.7225, 1.0)
    assert wilson(0, 0) == (0.0, 1.0)


@pytest.mark.slow
@needs_netns
def test_run_workers_2_gives_the_workers_1_results(tmp_path: Path):
    scen = _scenario(tmp_path)
    one, two = tmp_path / "one", tmp_path / "two"
    assert main(["run", str(scen), "--out", str(one), "--quiet"]) == 0
    proc = isolated(
        f"{sys.executable} -m hybrid_nav.cli run {scen} --out {two} --quiet --workers 2"
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    a = strip_wall_fields(json.loads((one / "results.json").read_text()))
    b = strip_wall_fields(json.loads((two / "results.json").read_text()))
    assert [e["index"] for e in b["episodes"]] == [0, 1, 2]
    assert len({e["seed"] for e in a["episodes"]}) == 3
    assert a == b
    assert sorted(p.name for p in two.glob("path_*.png")) == [
        "path_0.png",
        "path_1.png",
        "path_2.png",
    ]


@pytest.mark.slow
def test_workers_1_runs_in_process_without_ray(tmp_path: Path):
    scen = _scenario(tmp_path)
    code = (
        f"import sys; from hybrid_nav.cli import main; "
        f"rc = main(['run', '{scen}', '--episodes', '1', '--quiet', '--workers', '1', "
        f"'--out', '{tmp_path / 'o'}']); assert rc == 0; "
        f"assert 'ray' not in sys.modules, 'ray imported'"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]


def _spec(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "spec.yaml"
    path.write_text(body)
    return path


@pytest.mark.slow
def test_sweep_resumes_and_skips_finished_cells(tmp_path: Path, capsys):
    scen = _scenario(tmp_path)
    spec = _spec(
        tmp_path,
        f"scenario: {scen}\ngrid:\n  limits.max_sim_seconds: [1, 2]\nseeds: [0, 1]\nepisodes: 1\n",
    )
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["backend"] == "inprocess" and doc["complete"] and doc["skipped"] == 0
    assert [c["params"] for c in doc["cells"]] == [
        {"limits.max_sim_seconds": 1},
        {"limits.max_sim_seconds": 2},
    ]
    for cell in doc["cells"]:
        assert cell["n"] == 2 and cell["failures"] == {"SIM_TIMEOUT": 2}
        assert cell["ci95"] == [0.0, 0.6576] and cell["median_rtf"] > 0
        assert [e["seed"] for e in cell["episodes"]] == [0, 1]
        assert {e["node"] for e in cell["episodes"]} == {None}
    assert [e["sim_seconds"] for e in doc["cells"][1]["episodes"]] == [2.0, 2.0]
    assert (out / "sweep.png").stat().st_size > 1000
    assert len((out / "sweep.csv").read_text().splitlines()) == 3
    # an interrupted sweep: cell 1 never finished
    first, second = (out / "cells" / f"{c['id']}.json" for c in doc["cells"])
    kept = first.read_text()
    second.unlink()
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    assert "2 cells (1 already done)" in capsys.readouterr().out
    again = json.loads((out / "sweep.json").read_text())
    assert first.read_text() == kept and second.is_file()
    assert again["skipped"] == 1
    strip = [
        [{k: v for k, v in e.items() if k != "rtf"} for e in c["episodes"]] for c in again["cells"]
    ]
    assert strip == [
        [{k: v for k, v in e.items() if k != "rtf"} for e in c["episodes"]] for c in doc["cells"]
    ]


def _one_line_error(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("hybrid-nav: error: ") and "\n" not in err, err
    return err


def test_sweep_bad_input_is_one_line(tmp_path: Path, capsys):
    scen = _scenario(tmp_path)
    out = str(tmp_path / "out")
    spec = _spec(tmp_path, f"scenario: {scen}\ngird:\n  seed: [1]\n")
    err = _one_line_error(capsys, ["sweep", str(spec), "--out", out])
    assert "gird (line 2): unknown key" in err
    spec = _spec(tmp_path, f"scenario: {scen}\ngrid: {{}}\n")
    assert "empty grid" in _one_line_error(capsys, ["sweep", str(spec), "--out", out])
    spec = _spec(tmp_path, f"scenario: {scen}\ngrid:\n  world.robot.noise.image: [0, lots]\n")
    err = _one_line_error(capsys, ["sweep", str(spec), "--out", out])
    assert "cell 1 (world.robot.noise.image=lots)" in err
    assert "world.robot.noise.image" in err.split("short.yaml")[-1]
    spec = _spec(tmp_path, f"scenario: {scen}\ngrid:\n  limits.max_sim_seconds: [1]\n")
    assert "--workers 0" in _one_line_error(
        capsys, ["sweep", str(spec), "--out", out, "--workers", "0"]
    )
    err = _one_line_error(capsys, ["sweep", str(spec), "--out", out, "--address", "127.0.0.1:9"])
    assert "--address 127.0.0.1:9: cannot reach" in err
    assert not (tmp_path / "out" / "sweep.json").exists()


def test_run_bad_workers_and_address_are_one_line(tmp_path: Path, capsys):
    scen = str(_scenario(tmp_path))
    assert "--workers 0" in _one_line_error(capsys, ["run", scen, "--workers", "0"])
    assert "expected 'local' or HOST:PORT" in _one_line_error(
        capsys, ["run", scen, "--address", "somewhere"]
    )
    assert "cannot reach" in _one_line_error(
        capsys, ["run", scen, "--address", "127.0.0.1:9", "--workers", "2"]
    )


def test_online_learner_refuses_more_workers(tmp_path: Path, capsys):
    text = SCENARIO.replace("approach: scripted", "approach: {name: actor_critic, learning: true}")
    scen = tmp_path / "learning.yaml"
    scen.write_text(text)
    err = _one_line_error(capsys, ["run", str(scen), "--workers", "2"])
    assert "approach (actor_critic) learns online" in err and "--workers 1" in err


def test_cells_of_a_grid_random_draws_and_sampled_worlds(tmp_path: Path):
    from hybrid_nav.runner.sweep import build_cells, load_spec

    spec = _spec(
        tmp_path,
        "scenario: lecture\ngrid:\n  controllers.dock: [scripted, sarsa]\n"
        "  world.robot.noise.image: [0, 4, 8]\nseeds: 2\nepisodes: 2\n",
    )
    cells = build_cells(load_spec(spec), str(spec))
    assert len(cells) == 6 and load_spec(spec).seed_list == [0, 1]
    assert cells[4].params == {"controllers.dock": "sarsa", "world.robot.noise.image": 4}
    assert cells[4].scenario.controllers.dock.name == "sarsa"
    assert cells[4].scenario.world.robot.noise.image == 4
    assert cells[0].scenario.world.robot.noise.image == 0  # created where lecture has none
    spec = _spec(
        tmp_path,
        "scenario: lecture\nrandom:\n  n: 5\n  seed: 3\n  space:\n"
        "    world.robot.noise.image: {low: 0, high: 8}\n"
        "    world.obstacles.0.size.2: {low: 0.3, high: 0.9}\n"
        "    controllers.approach: [scripted, actor_critic]\n",
    )
    a = build_cells(load_spec(spec), str(spec))
    b = build_cells(load_spec(spec), str(spec))
    assert [c.params for c in a] == [c.params for c in b]  # seeded
    assert len({c.params["world.robot.noise.image"] for c in a}) > 1
    for c in a:
        assert isinstance(c.params["world.robot.noise.image"], int)
        assert 0.3 <= c.scenario.world.obstacles[0].size[2] <= 0.9
    spec = _spec(
        tmp_path, "worlds: {sampler_seed: 10, n: 2}\ngrid:\n  limits.max_sim_seconds: [5, 9]\n"
    )
    cells = build_cells(load_spec(spec), str(spec))
    assert [c.params for c in cells] == [
        {"world": "sampled_10", "limits.max_sim_seconds": 5},
        {"world": "sampled_10", "limits.max_sim_seconds": 9},
        {"world": "sampled_11", "limits.max_sim_seconds": 5},
        {"world": "sampled_11", "limits.max_sim_seconds": 9},
    ]
    assert cells[0].scenario.world != cells[2].scenario.world


def test_a_controller_parameter_the_controller_does_not_take_names_the_cell(tmp_path, capsys):
    spec = _spec(tmp_path, "scenario: lecture\ngrid:\n  controllers.dock.learning: [true]\n")
    err = _one_line_error(capsys, ["sweep", str(spec), "--out", str(tmp_path / "o")])
    assert "cell 0 (controllers.dock.learning=True)" in err and "controllers.dock" in err


def test_a_cell_scenario_file_keeps_its_checkpoint(tmp_path: Path):
    from hybrid_nav.runner.sweep import build_cells, load_spec, portable
    from hybrid_nav.scenario import parse_scenario

    ckpt = next((ROOT / "hybrid_nav" / "checkpoints").glob("sarsa*dock*"), None)
    if ckpt is None:
        pytest.skip("no shipped sarsa dock checkpoint")
    (tmp_path / "sub").mkdir()
    shutil.copy(ckpt, tmp_path / "sub" / ckpt.name)
    scen = tmp_path / "sub" / "base.yaml"
    scen.write_text(
        SCENARIO.replace("dock: scripted", f"dock: {{name: sarsa, checkpoint: {ckpt.name}}}")
    )
    spec = _spec(tmp_path, "scenario: sub/base.yaml\ngrid:\n  limits.max_sim_seconds: [2]\n")
    cell = build_cells(load_spec(spec), str(spec))[0]
    data = portable(cell)
    assert data["controllers"]["dock"]["checkpoint"] == str(tmp_path / "sub" / ckpt.name)
    assert parse_scenario(data, str(tmp_path / "elsewhere.yaml")).controllers.dock.name == "sarsa"
