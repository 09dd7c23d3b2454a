"""The behaviours package sits below the runner and above the sensing layer: no module of it
imports the simulator (``hybrid_nav.sim``, PyBullet), the runner or the CLI, not even inside a
function; the simulator binding of an episode is :mod:`hybrid_nav.runner.sim_episode`."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

from tests.helpers import ROOT

PACKAGE = ROOT / "hybrid_nav" / "behaviours"
BANNED = ("hybrid_nav.sim", "hybrid_nav.runner", "hybrid_nav.cli", "pybullet")


def _imports(path: Path) -> list[tuple[int, str]]:
    """Every module an ``import`` or ``from ... import`` in ``path`` names (absolute)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.lineno, node.module))
            out += [(node.lineno, f"{node.module}.{a.name}") for a in node.names]
    return out


def _banned(name: str) -> bool:
    return any(name == b or name.startswith(b + ".") for b in BANNED)


def test_no_behaviours_module_imports_the_simulator_or_the_runner() -> None:
    files = sorted(PACKAGE.rglob("*.py"))
    assert len(files) > 10
    bad = [
        f"{f.relative_to(ROOT)}:{line} imports {name}"
        for f in files
        for line, name in _imports(f)
        if _banned(name)
    ]
    assert not bad, "\n".join(bad)


def test_the_scan_sees_a_lazy_import(tmp_path: Path) -> None:
    """The check itself: an import inside a function counts as much as one at the top."""
    path = tmp_path / "probe.py"
    path.write_text("def f():\n    from hybrid_nav.sim.robot import Robot\n    return Robot\n")
    assert [n for _, n in _imports(path) if _banned(n)] == [
        "hybrid_nav.sim.robot",
        "hybrid_nav.sim.robot.Robot",
    ]


def test_building_and_describing_trees_loads_no_simulator() -> None:
    code = (
        "import sys; from hybrid_nav.behaviours import build_tree, describe; "
        "describe(); build_tree('lecture'); build_tree('charging'); "
        "print(sorted(m for m in sys.modules if m.startswith(('hybrid_nav.sim', "
        "'hybrid_nav.runner', 'pybullet'))))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == "[]", out
