"""The package's layers: no import cycles, and no lower layer importing a higher one.

Every module's imports are parsed (``ast``: at module top level and inside functions and
methods; an ``if TYPE_CHECKING:`` block is never imported at run time and is left out) by
``bench/house_figures.py``, whose :data:`LAYERS` ranks every module. Two things are not an import
of a higher layer, and both are stated here rather than allowlisted:

- the package root ``hybrid_nav`` itself (``from hybrid_nav import __version__``): Python has
  imported it before any submodule, so naming it adds no dependency;
- a registry entry point (``"module:attr"`` resolved by :mod:`hybrid_nav.registry`): that is how
  a lower layer reaches what a higher one registers (``BUILTINS``, ``DERIVED``, the scenario's
  controller check), and it is no import statement.
"""

from __future__ import annotations

import subprocess
import sys

from tests.helpers import ROOT

sys.path.insert(0, str(ROOT / "bench"))

import house_figures  # noqa: E402

IMPORTS = house_figures.module_imports(ROOT)


def _runtime(top_level_only: bool) -> dict[str, set[str]]:
    graph = house_figures.import_graph(IMPORTS, top_level_only=top_level_only)
    return {m: {t for t in ts if t != house_figures.PACKAGE} for m, ts in graph.items()}


def test_the_parser_sees_top_level_function_and_type_only_imports() -> None:
    """The parse is not vacuous: it finds the imports a reader sees in three known places."""
    found = {(i.module, i.target, i.top_level, i.type_only) for i in IMPORTS}
    assert ("hybrid_nav.sensing.phases", "hybrid_nav.sensing.observations", True, False) in found
    assert ("hybrid_nav.sensing.phases", "hybrid_nav.sensing.grasp", False, False) in found
    assert ("hybrid_nav.sensing.faces", "hybrid_nav.readings", True, True) in found
    lazy = [i for i in IMPORTS if i.module == "hybrid_nav.sensing.phases" and not i.top_level]
    assert [i.reason.split(",")[0] for i in lazy] == ["pinocchio"]  # its comment, read


def test_the_cycle_finder_finds_a_cycle() -> None:
    assert house_figures.cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [
        ["a", "b", "c"]
    ]
    assert house_figures.cycles({"a": {"b"}, "b": set()}) == []


def test_every_module_has_a_layer() -> None:
    for module in house_figures.modules(ROOT):
        house_figures.layer_of(module)  # KeyError names a module LAYERS does not place


def test_no_cycle_among_top_level_imports() -> None:
    assert house_figures.cycles(_runtime(top_level_only=True)) == []


def test_no_cycle_at_all_counting_imports_inside_functions() -> None:
    """Not even through an import inside a function."""
    assert house_figures.cycles(_runtime(top_level_only=False)) == []


def test_no_lower_layer_imports_a_higher_one() -> None:
    """At module top level or inside a function: a lower layer never imports a higher one."""
    bad = [
        f"{i.module} (line {i.line}) imports {i.target}"
        for i in house_figures.layer_violations(IMPORTS)
        if i.target != house_figures.PACKAGE
    ]
    assert bad == []


def test_learners_import_no_simulator_and_no_scripted_controller() -> None:
    bad = [
        f"{i.module} (line {i.line}) imports {i.target}"
        for i in IMPORTS
        if i.module.startswith("hybrid_nav.neural")
        and not i.type_only
        and (
            i.target.startswith("hybrid_nav.sim")
            or i.target in ("hybrid_nav.controllers.scripted", "hybrid_nav.controllers.ik_grasp")
        )
    ]
    assert bad == []


def test_controllers_import_the_sensing_layer_not_tasks() -> None:
    bad = [
        f"{i.module} (line {i.line}) imports {i.target}"
        for i in IMPORTS
        if i.module.startswith("hybrid_nav.controllers")
        and not i.type_only
        and i.target.startswith("hybrid_nav.tasks")
    ]
    assert bad == []


LIGHT_SENSING = (
    "hybrid_nav.sensing.geometry",
    "hybrid_nav.sensing.faces",
    "hybrid_nav.sensing.reflexes",
    "hybrid_nav.sensing.observations",
    "hybrid_nav.sensing.phases",
    "hybrid_nav.sensing.homing",
    "hybrid_nav.readings",
    "hybrid_nav.sealed",
)
"""The sensing layer but its renderers (``sensors``) and the grasp look (``grasp``,
``grasp_stage``: inverse kinematics and time parameterisation, pinocchio and OMPL)."""


def test_the_light_sensing_modules_import_no_simulator_torch_pinocchio_or_ompl() -> None:
    """Listing and validating read phase encodings and build learners: never PyBullet."""
    code = (
        "import sys\n"
        + "".join(f"import {m}\n" for m in LIGHT_SENSING)
        + "print(sorted(m for m in ('pybullet', 'torch', 'pinocchio', 'ompl') "
        "if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True
    )
    assert out.stdout.strip() == "[]"


def test_every_import_left_inside_a_function_says_why() -> None:
    """Below the learners (the scenario, the sensing layer, tasks/, controllers/) an import of
    the package inside a function is one that must stay lazy, and a comment on its line or the
    line above says why (a heavy optional dependency, the listing path, honest sensing)."""
    below = (
        "hybrid_nav.scenario",
        "hybrid_nav.sensing",
        "hybrid_nav.readings",
        "hybrid_nav.sealed",
        "hybrid_nav._ports",
        "hybrid_nav.tasks",
        "hybrid_nav.controllers",
    )
    bad = [
        f"{i.module} (line {i.line}) imports {i.target}"
        for i in IMPORTS
        if i.module.startswith(below) and not i.top_level and not i.type_only and not i.reason
    ]
    assert bad == []
