"""Plugins: a user's file or module from ``--plugin`` or a scenario's ``plugins:``, the example
package (``examples/plugin``), the one-line errors, and listing that stays light. The wheel test
(``slow``) installs hybrid_nav and the example into a fresh venv and uses them from outside."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

import hybrid_nav
import hybrid_nav.plugins as plugins
from hybrid_nav.cli import main
from hybrid_nav.registry import registry, scratch
from tests.helpers import ROOT, one_line_error

EXAMPLE = ROOT / "examples" / "plugin"
HAS_SUCCESS = (Path(hybrid_nav.__file__).parent / "success.py").is_file()
"""Whether this hybrid_nav scores a scenario's ``success:`` (issue 19, item 4)."""

PLUGIN = '''
import numpy as np
import py_trees
from py_trees.common import Access, Status

import hybrid_nav


@hybrid_nav.behaviour("{name}")
class Pause(py_trees.behaviour.Behaviour):
    """Stop the base and wait seconds of sim time, then SUCCESS."""

    def __init__(self, name: str, seconds: float = 0.5, note: str = "") -> None:
        super().__init__(name=name)
        self.seconds = seconds
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key="/episode", access=Access.READ)

    def initialise(self) -> None:
        self.until = self.bb.get("/episode").time + self.seconds

    def update(self) -> Status:
        ctx = self.bb.get("/episode")
        ctx.stop()
        return Status.SUCCESS if ctx.time >= self.until - 1e-9 else Status.RUNNING


@hybrid_nav.controller("dock", "{name}_dock")
class SlowDock(hybrid_nav.Controller):
    """The scripted dock, slower."""

    class Params(hybrid_nav.ControllerParams):
        factor: float = 0.5

    def __init__(self, factor: float = 0.5) -> None:
        self.factor = factor
        self.inner = hybrid_nav.make_controller("dock", "scripted")

    def reset(self, context):
        super().reset(context)
        self.inner.reset(context)

    def act(self, obs):
        return self.factor * np.asarray(self.inner.act(obs))
'''

SCENARIO = """name: plugged
seed: 3
world:
  arena: {{size: [4.0, 4.0]}}
  robot: {{start: [0.0, 0.0, 0.0]}}
  table: {{position: [1.5, 0.0], yaw_deg: 0}}
{plugins}tree:
  sequence:
    children:
      - {name}: {{seconds: 0.3}}
      - stop_robot
controllers: {{dock: {{name: {name}_dock, factor: 0.4}}}}
episodes: 1
limits: {{max_sim_seconds: 5}}
"""


@pytest.fixture(autouse=True)
def fresh(monkeypatch):
    """Every test starts from the package's registrations and no plugin imported."""
    monkeypatch.setattr(plugins, "_LOADED", {})
    with scratch():
        yield


def _write(tmp_path: Path, name: str, plugins_key: str = "", file: str = "plug.py") -> Path:
    (tmp_path / file).write_text(PLUGIN.format(name=name))
    path = tmp_path / "scenario.yaml"
    path.write_text(SCENARIO.format(name=name, plugins=plugins_key))
    return path


# ------------------------------------------------------------------------------ --plugin
def test_plugin_file_from_the_command_line_validates_and_runs(tmp_path, capsys):
    scenario = _write(tmp_path, "pause_cli")
    plug = str(tmp_path / "plug.py")
    assert main(["validate", str(scenario), "--plugin", plug]) == 0
    assert "ok (tree inline, 3 nodes; 1 episodes" in capsys.readouterr().out
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--plugin", plug, "--out", str(out), "--quiet"]) == 0
    doc = json.loads((out / "results.json").read_text())
    assert len(doc["episodes"]) == 1
    assert 0.3 <= doc["episodes"][0]["sim_seconds"] < 1.0  # the plugin's pause, then the stop
    assert registry("behaviour").get("pause_cli").source == f"plugin {plug}"
    assert registry("controller").get("dock.pause_cli_dock").source == f"plugin {plug}"


def test_without_the_plugin_its_names_are_unknown(tmp_path, capsys):
    scenario = _write(tmp_path, "pause_none")
    assert main(["validate", str(scenario)]) == 2
    err = one_line_error(capsys)
    assert "unknown dock controller 'pause_none_dock'" in err


def test_plugins_key_loads_a_file_relative_to_the_scenario(tmp_path, capsys, monkeypatch):
    scenario = _write(tmp_path, "pause_yaml", "plugins: [plug.py]\n")
    monkeypatch.chdir(ROOT)  # the path is relative to the scenario's folder, not the cwd
    assert main(["validate", str(scenario)]) == 0
    assert "ok (tree inline" in capsys.readouterr().out
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out), "--quiet"]) == 0
    assert json.loads((out / "results.json").read_text())["episodes"][0]["sim_seconds"] >= 0.3
    assert main(["tree", str(scenario)]) == 0
    assert "pause_yaml" in capsys.readouterr().out


def test_a_plugin_named_by_both_is_imported_once(tmp_path, capsys):
    scenario = _write(tmp_path, "pause_both", "plugins: [plug.py]\n")
    assert main(["validate", str(scenario), "--plugin", str(tmp_path / "plug.py")]) == 0


# ------------------------------------------------------------------------------ bad plugins
def test_a_plugin_that_does_not_import_is_one_line(tmp_path, capsys):
    (tmp_path / "broken.py").write_text("import no_such_module_here\n")
    scenario = _write(tmp_path, "pause_broken", "plugins:\n  - plug.py\n  - broken.py\n")
    assert main(["validate", str(scenario)]) == 2
    err = one_line_error(capsys)
    assert err == (
        f"hybrid-nav: error: {scenario}: plugins[1] (line 7): plugin 'broken.py' "
        "does not import: ModuleNotFoundError: No module named "
        "'no_such_module_here'"
    )
    assert main(["behaviours", "--plugin", "no_such_plugin_module"]) == 2
    assert one_line_error(capsys) == (
        "hybrid-nav: error: --plugin: plugin "
        "'no_such_plugin_module' does not import: "
        "ModuleNotFoundError: No module named "
        "'no_such_plugin_module'"
    )
    assert main(["learners", "--plugin", str(tmp_path / "missing.py")]) == 2
    assert "plugin file" in one_line_error(capsys)


def test_a_plugins_key_that_is_not_a_list_is_one_line(tmp_path, capsys):
    scenario = _write(tmp_path, "pause_bad", "plugins: plug.py\n")
    assert main(["validate", str(scenario)]) == 2
    assert one_line_error(capsys).endswith(
        "plugins (line 7): expected a list of plugin modules or .py files"
    )


def test_a_name_two_plugins_register_is_one_line_naming_both(tmp_path, capsys):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    _write(tmp_path / "a", "pause_clash")
    _write(tmp_path / "b", "pause_clash")
    a, b = str(tmp_path / "a" / "plug.py"), str(tmp_path / "b" / "plug.py")
    assert main(["behaviours", "--plugin", a, "--plugin", b]) == 2
    err = one_line_error(capsys)
    assert err == (
        f"hybrid-nav: error: --plugin: plugin '{b}': behaviour 'pause_clash' is "
        f"registered twice: by plugin {a} and by plugin {b}"
    )


def test_a_plugin_behaviour_with_an_untyped_parameter_is_one_line(tmp_path, capsys):
    (tmp_path / "loose.py").write_text(
        textwrap.dedent("""
        import py_trees
        import hybrid_nav

        @hybrid_nav.behaviour("loose")
        class Loose(py_trees.behaviour.Behaviour):
            def __init__(self, name: str, speed=0.5) -> None:
                super().__init__(name=name)
    """)
    )
    assert main(["validate", "scenarios/lecture.yaml", "--plugin", str(tmp_path / "loose.py")]) == 2
    err = one_line_error(capsys)
    assert "plugin '" in err and "loose.py" in err and "Loose" in err and "'speed'" in err
    assert "no type annotation" in err


@pytest.mark.parametrize(
    "params, expected",
    [
        (
            "{seconds: 0.3, colour: red}",
            "tree.sequence.children[0].pause_p.colour (line 11): "
            "unknown parameter of 'pause_p'; expected seconds, note",
        ),
        (
            "{seconds: soon}",
            "tree.sequence.children[0].pause_p.seconds (line 11): Input should be a valid number",
        ),
    ],
)
def test_a_plugin_behaviours_parameters_are_validated(tmp_path, capsys, params, expected):
    scenario = _write(tmp_path, "pause_p", "plugins: [plug.py]\n")
    scenario.write_text(scenario.read_text().replace("{seconds: 0.3}", params))
    assert main(["validate", str(scenario)]) == 2
    err = one_line_error(capsys)
    assert err.startswith(f"hybrid-nav: error: {scenario}: {expected}"), err


def test_a_plugin_controllers_parameters_are_validated(tmp_path, capsys):
    scenario = _write(tmp_path, "pause_c", "plugins: [plug.py]\n")
    scenario.write_text(scenario.read_text().replace("factor: 0.4", "factor: slow"))
    assert main(["validate", str(scenario)]) == 2
    assert one_line_error(capsys).endswith(
        "controllers.dock.factor (line 13): expected a number, got string 'slow'"
    )


# ------------------------------------------------------------------------------ the example
@pytest.fixture
def example_path(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLE))
    yield
    for name in [m for m in sys.modules if m == "hn_example" or m.startswith("hn_example.")]:
        del sys.modules[name]


def _example_scenario(tmp_path: Path) -> tuple[Path, list[str]]:
    """The example scenario, and the plugins naming all it uses (without ``success:`` on a
    hybrid_nav that has none)."""
    if HAS_SUCCESS:
        return EXAMPLE / "scenario.yaml", [
            "--plugin",
            "hn_example",
            "--plugin",
            "hn_example.success",
        ]
    data = yaml.safe_load((EXAMPLE / "scenario.yaml").read_text())
    data.pop("success")
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path, ["--plugin", "hn_example"]


def test_example_plugin_lists_and_validates(example_path, tmp_path, capsys):
    assert main(["behaviours", "--plugin", "hn_example"]) == 0
    out = capsys.readouterr().out
    assert "back_off_odometry  [behaviour]  Reverse straight until the wheel odometry" in out
    assert "(plugin hn_example)" in out
    assert "    distance_m: float = 0.4  how far to reverse (m)" in out
    assert main(["learners", "--plugin", "hn_example"]) == 0
    out = capsys.readouterr().out
    assert "ars_linear  [pointmass]  Augmented random search" in out
    docks = out.split("; dock: ", 1)[1].split(";", 1)[0].split(", ")
    assert {"gentle", "sarsa", "scripted"} <= set(docks), out
    path, args = _example_scenario(tmp_path)
    assert main(["validate", str(path), *args]) == 0
    assert "ok (tree inline, 13 nodes; 1 episodes" in capsys.readouterr().out


@pytest.mark.slow
def test_example_learner_really_learns(example_path, tmp_path, capsys):
    """Ten ARS updates on pointmass beat the untrained (zero) policy on held-out seeds."""
    assert (
        main(
            [
                "train",
                "ars_linear",
                "--task",
                "pointmass",
                "--out",
                str(tmp_path),
                "--episodes",
                "10",
                "--plugin",
                "hn_example",
                "--quiet",
            ]
        )
        == 0
    )
    assert "ars_linear/pointmass: 10 episodes" in capsys.readouterr().out
    from hn_example.learner import ArsConfig, ArsLinear

    from hybrid_nav.neural.checkpoint import load_checkpoint
    from hybrid_nav.tasks import make_env

    trained = ArsLinear(ArsConfig(), ["x", "y", "vx", "vy"], np.random.default_rng(0))
    trained.load_state_dict(load_checkpoint(tmp_path / "checkpoint.npz").weights)
    untrained = ArsLinear(ArsConfig(), ["x", "y", "vx", "vy"], np.random.default_rng(0))
    env = make_env("pointmass")
    seeds = range(5000, 5008)
    after = [trained.run_episode(env, s, learn=False) for s in seeds]
    before = [untrained.run_episode(env, s, learn=False) for s in seeds]
    assert np.mean([s.success for s in after]) >= 0.75 > np.mean([s.success for s in before])
    assert np.mean([s.ret for s in after]) > np.mean([s.ret for s in before]) + 100


# ------------------------------------------------------------------------------ lightness
@pytest.mark.parametrize(
    "argv", [["behaviours"], ["learners"], ["validate", "scenarios/lecture.yaml"]]
)
def test_listing_and_validating_import_no_torch_ompl_or_pybullet(argv):
    code = textwrap.dedent(f"""
        import contextlib, io, sys, time
        t0 = time.perf_counter()
        from hybrid_nav.cli import main
        with contextlib.redirect_stdout(io.StringIO()):
            rc = main({argv!r})
        heavy = [m for m in ("torch", "ompl", "pybullet") if m in sys.modules]
        print(rc, ",".join(heavy) or "-", round(time.perf_counter() - t0, 3))
    """)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env, check=True
    ).stdout.split()
    assert out[:2] == ["0", "-"], out


# ------------------------------------------------------------------------------ the wheel
def _sh(cmd: list[str], cwd: Path, env: dict[str, str], log: list[str]) -> str:
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    log.append(
        f"$ {' '.join(cmd)}  ({time.perf_counter() - t0:.1f} s, exit "
        f"{done.returncode})\n{done.stdout}{done.stderr}"
    )
    assert done.returncode == 0, log[-1]
    return done.stdout


@pytest.mark.slow
def test_wheel_and_example_plugin_in_a_fresh_venv(tmp_path):
    """hybrid_nav's wheel and examples/plugin installed with pip into a fresh venv (the shared
    dependencies through a .pth file), used through their entry points from outside the repo."""
    import shutil
    import sysconfig
    import venv

    log: list[str] = []
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    src = tmp_path / "src"  # build from a copy: setuptools writes build/ into the tree
    shutil.copytree(
        ROOT,
        src,
        ignore=shutil.ignore_patterns(
            ".git",
            ".venv",
            "out",
            "bench_out",
            "build",
            "*.egg-info",
            "__pycache__",
            "results",
            "docs",
            ".pytest_cache",
            ".ruff_cache",
        ),
    )
    wheels = tmp_path / "wheels"
    _sh(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(wheels),
            str(src),
        ],
        tmp_path,
        env,
        log,
    )
    wheel = next(wheels.glob("hybrid_nav-*.whl"))
    venv_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(venv_dir)
    py = venv_dir / "bin" / "python"
    site = Path(
        subprocess.run(
            [py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    )
    shared = Path(sysconfig.get_paths()["purelib"])
    lines = [str(shared)] + (["import cmeel_pth"] if (shared / "cmeel.pth").exists() else [])
    (site / "zz_shared_deps.pth").write_text("\n".join(lines) + "\n")
    pip = [str(py), "-m", "pip", "install", "--no-deps", "--no-build-isolation", "-q"]
    _sh([*pip, str(wheel)], tmp_path, env, log)
    example = tmp_path / "example_plugin"  # a copy: setuptools writes build/ into the tree
    shutil.copytree(
        EXAMPLE, example, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__")
    )
    _sh([*pip, str(example)], tmp_path, env, log)
    outside = tmp_path / "user"
    outside.mkdir()
    shutil.copy(EXAMPLE / "scenario.yaml", outside / "scenario.yaml")
    if not HAS_SUCCESS:
        data = yaml.safe_load((outside / "scenario.yaml").read_text())
        data.pop("success")
        (outside / "scenario.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    where = _sh(
        [
            str(py),
            "-c",
            "import hybrid_nav, hn_example; print(hybrid_nav.__file__); print(hn_example.__file__)",
        ],
        outside,
        env,
        log,
    )
    assert all(line.startswith(str(venv_dir)) for line in where.split()), where
    cli = str(venv_dir / "bin" / "hybrid-nav")
    out = _sh([cli, "behaviours"], outside, env, log)
    assert "back_off_odometry  [behaviour]" in out and "(entry point hn-example-plugin)" in out
    assert "ars_linear  [pointmass]" in _sh([cli, "learners"], outside, env, log)
    assert "ok (tree inline, 13 nodes" in _sh([cli, "validate", "scenario.yaml"], outside, env, log)
    out = _sh([cli, "run", "scenario.yaml", "--out", "out", "--quiet"], outside, env, log)
    doc = json.loads((outside / "out" / "results.json").read_text())
    assert doc["episodes"][0]["phases"][-1]["name"] == "dock"
    if HAS_SUCCESS:
        assert "1/1 episodes succeeded" in out, out
    out = _sh(
        [
            cli,
            "train",
            "ars_linear",
            "--task",
            "pointmass",
            "--out",
            "ars",
            "--episodes",
            "10",
            "--quiet",
        ],
        outside,
        env,
        log,
    )
    assert "ars_linear/pointmass: 10 episodes" in out
    print("\n".join(log))  # the command log (pytest -s shows it)
