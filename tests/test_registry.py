"""The one registry pattern: Specs of every kind, the package's builtins listed without importing
them, learned controllers derived from the learner registry, entry points, clashes."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import py_trees
import pytest

import hybrid_nav
from hybrid_nav.behaviours import build_tree, describe
from hybrid_nav.controllers.base import (
    ChoiceError,
    ControllerParams,
    available,
    check_choice,
    make_controller,
)
from hybrid_nav.neural.base import Learner, learner_class, learner_summary, learner_tasks
from hybrid_nav.registry import (
    Registry,
    RegistryError,
    Spec,
    registry,
    scratch,
    summary_of,
)
from hybrid_nav.scenario import ScenarioError
from tests.helpers import ROOT

LEARNERS = ("actor_critic", "cacla", "gaussian_ac", "homing", "mac", "sac_her", "sarsa")


@pytest.fixture
def fresh():
    """Registrations made by the test are undone afterwards."""
    with scratch():
        yield


def _modules_after(code: str) -> set[str]:
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            textwrap.dedent(code) + "\nimport sys; print(' '.join(sorted(sys.modules)))",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=True,
    )
    return set(out.stdout.split())


# ------------------------------------------------------------------------------ listing
def test_listing_every_kind_imports_no_entry():
    """Names, phases and summaries of controllers and learners come from their specs."""
    mods = _modules_after("""
        from hybrid_nav.controllers.base import available
        from hybrid_nav.neural.base import learner_summary, learner_tasks
        from hybrid_nav.registry import registry
        assert ("dock", "sarsa") in available("dock") and ("grasp", "ik") in available()
        assert learner_tasks("sac_her") == ("reach", "push") and learner_summary("sarsa")
        assert "lecture" in registry("tree") and "wander" in registry("behaviour")
    """)
    heavy = {
        "torch",
        "ompl",
        "pybullet",
        "hybrid_nav.controllers.scripted",
        "hybrid_nav.controllers.ik_grasp",
        "hybrid_nav.neural.sarsa",
        "hybrid_nav.neural.sac_her",
        "hybrid_nav.neural.actor_critic",
    }
    assert not heavy & mods


def test_builtin_learner_specs_match_their_classes():
    """The registry line of each learner (tasks, summary, config) says what the class says."""
    assert registry("learner").keys() == sorted(LEARNERS)
    for name in LEARNERS:
        spec = registry("learner").get(name)
        cls = learner_class(name)
        assert spec.kind == "learner" and spec.source == "hybrid_nav"
        assert learner_tasks(name) == tuple(cls.tasks), name
        assert learner_summary(name) == summary_of(cls), name
        assert spec.params_model() is cls.Config, name


def test_learned_controllers_are_derived_from_the_learner_registry():
    keys = registry("controller").keys()
    assert {"approach.actor_critic", "approach.mac", "dock.sarsa", "grasp.cacla"} <= set(keys)
    assert not any(k.endswith(".sac_her") or k.endswith(".gaussian_ac") for k in keys)
    spec = registry("controller").get("dock.sarsa")
    assert spec.kwargs == {"learner": "sarsa", "phase": "dock"}
    builtin = registry("controller").get("dock.scripted")
    assert builtin.entry_point == "hybrid_nav.controllers.scripted:ScriptedDock"
    assert not builtin.loaded


def test_a_learner_registered_later_is_a_controller_of_its_phase(fresh):
    assert ("dock", "later") not in available("dock")

    @hybrid_nav.learner("later", tasks=["dock", "pointmass"])
    class Later(Learner):
        """A learner registered after the controllers were listed."""

    assert ("dock", "later") in available("dock")
    assert ("pointmass", "later") not in available()
    assert Later.name == "later" and Later.tasks == ("dock", "pointmass")
    assert registry("controller").get("dock.later").source == "module test_registry"


# ------------------------------------------------------------------------------ controllers
def test_controller_decorator_params_and_wrapping(fresh):
    @hybrid_nav.controller("dock", "half_speed")
    class HalfSpeed(hybrid_nav.Controller):
        """The scripted dock at half its speed."""

        class Params(ControllerParams):
            factor: float = 0.5

        def __init__(self, factor: float = 0.5) -> None:
            self.factor = factor
            self.inner = hybrid_nav.make_controller("dock", "scripted", max_v=0.2)

        def act(self, obs):
            return self.factor * np.asarray(self.inner.act(obs))

    spec = registry("controller").get("dock.half_speed")
    assert spec.summary == "The scripted dock at half its speed." and spec.loaded
    ctrl = make_controller("dock", "half_speed", factor=0.25)
    assert isinstance(ctrl, HalfSpeed) and ctrl.factor == 0.25 and ctrl.name == "half_speed"
    assert ctrl.inner.name == "scripted"
    with pytest.raises(ChoiceError, match="expected a number, got string 'fast'"):
        check_choice("dock", "half_speed", {"factor": "fast"})
    with pytest.raises(ChoiceError, match="unknown key for dock controller 'half_speed'"):
        check_choice("dock", "half_speed", {"gain": 1.0})


def test_a_key_registered_twice_by_two_sources_is_one_line(fresh):
    class A(hybrid_nav.Controller):
        pass

    class B(hybrid_nav.Controller):
        pass

    hybrid_nav.controller("dock", "twice")(A)
    hybrid_nav.controller("dock", "twice")(A)  # the same class again: no clash
    with pytest.raises(RegistryError) as exc:
        registry("controller").register(
            Spec("controller", "twice", B, phases=("dock",), source="plugin b.py")
        )
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg == (
        "controller 'dock.twice' is registered twice: by module test_registry and by plugin b.py"
    )
    with pytest.raises(RegistryError, match="controller 'dock.scripted' is registered twice"):
        hybrid_nav.controller("dock", "scripted")(B)
    with pytest.raises(RegistryError, match="unknown phase 'dance'"):
        hybrid_nav.controller("dance", "x")


# ------------------------------------------------------------------------------ behaviours
def test_plain_py_trees_behaviour_params_from_its_signature(fresh):
    @hybrid_nav.behaviour("count_to")
    class CountTo(py_trees.behaviour.Behaviour):
        """SUCCESS after n ticks."""

        def __init__(self, name: str, n: int = 3, label: str = "x") -> None:
            super().__init__(name=name)
            self.n, self.label, self.k = n, label, 0

        def update(self):
            self.k += 1
            return (
                py_trees.common.Status.SUCCESS
                if self.k >= self.n
                else py_trees.common.Status.RUNNING
            )

    node = build_tree({"count_to": {"n": 2, "name": "two"}})
    assert isinstance(node, CountTo) and node.n == 2 and node.name == "two"
    entry = next(e for e in describe() if e["name"] == "count_to")
    assert [p["name"] for p in entry["params"]] == ["n", "label"]
    assert (
        entry["summary"] == "SUCCESS after n ticks." and entry["source"] == "module test_registry"
    )
    data = {"tree": {"count_to": {"n": "many"}}}
    with pytest.raises(ScenarioError) as exc:
        build_tree(data["tree"], "s.yaml", data)
    assert str(exc.value).startswith("s.yaml: tree.count_to.n: ")
    assert "valid integer" in str(exc.value)
    with pytest.raises(
        ScenarioError,
        match=r"unknown parameter of 'count_to'; expected n, "
        r"label",
    ):
        build_tree({"count_to": {"m": 1}}, "s.yaml")


def test_untyped_init_parameter_is_one_line_naming_class_and_parameter(fresh):
    class Loose(py_trees.behaviour.Behaviour):
        def __init__(self, name: str, speed=0.3) -> None:
            super().__init__(name=name)

    with pytest.raises(RegistryError) as exc:
        hybrid_nav.behaviour("loose")(Loose)
    msg = str(exc.value)
    assert "\n" not in msg and "Loose" in msg and "'speed'" in msg and "no type annotation" in msg
    assert "loose" not in registry("behaviour")


def test_behaviours_and_trees_share_one_namespace(fresh):
    class Lecture(py_trees.behaviour.Behaviour):
        def __init__(self, name: str) -> None:
            super().__init__(name=name)

    with pytest.raises(
        RegistryError,
        match="behaviour 'lecture' is registered twice: by hybrid_nav \\(as a tree\\)",
    ):
        hybrid_nav.behaviour("lecture")(Lecture)


def test_library_behaviours_keep_their_params_model():
    spec = registry("behaviour").get("wander")
    from hybrid_nav.behaviours.wander import Wander

    assert spec.entry_point is Wander and spec.params is Wander.Params
    assert spec.metadata["style"] == "params"


# ------------------------------------------------------------------------------ entry points
def _distribution(tmp_path: Path, groups: dict[str, dict[str, str]]) -> Path:
    info = tmp_path / "site" / "fake_dist-1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-dist\nVersion: 1.0\n")
    lines = []
    for group, entries in groups.items():
        lines.append(f"[{group}]")
        lines += [f"{k} = {v}" for k, v in entries.items()]
    (info / "entry_points.txt").write_text("\n".join(lines) + "\n")
    return tmp_path / "site"


def test_entry_points_register_lazily_with_their_distribution(tmp_path, monkeypatch):
    pkg = tmp_path / "site" / "fake_plugin_mod.py"
    site = _distribution(
        tmp_path,
        {
            "hybrid_nav.controllers": {"dock.ep_servo": "fake_plugin_mod:Servo"},
            "hybrid_nav.learners": {
                "ep_learner": "fake_plugin_mod:Tiny [dock,pointmass]",
                "ep_plain": "fake_plugin_mod:Tiny",
            },
        },
    )
    pkg.write_text(
        textwrap.dedent("""
        import hybrid_nav
        from hybrid_nav.neural.base import Learner

        class Servo(hybrid_nav.Controller):
            '''An entry point's dock controller.'''

        class Tiny(Learner):
            '''An entry point's learner.'''
            tasks = ("dock",)
    """)
    )
    monkeypatch.syspath_prepend(str(site))
    controllers = Registry("controller")
    spec = controllers.get("dock.ep_servo")
    assert spec.source == "entry point fake-dist" and spec.phases == ("dock",)
    assert not spec.loaded and "fake_plugin_mod" not in sys.modules
    learners = Registry("learner")
    tiny = learners.get("ep_learner")  # its tasks as the entry point's extras
    assert tiny.entry_point == "fake_plugin_mod:Tiny" and tiny.phases == ("dock", "pointmass")
    assert learners.get("ep_plain").phases == ()  # its tasks are its class's
    assert "fake_plugin_mod" not in sys.modules
    assert spec.load().__name__ == "Servo" and "fake_plugin_mod" in sys.modules
    del sys.modules["fake_plugin_mod"]


def test_an_entry_point_controller_name_without_phase_is_one_line(tmp_path, monkeypatch):
    site = _distribution(tmp_path, {"hybrid_nav.controllers": {"servo": "x:Y"}})
    monkeypatch.syspath_prepend(str(site))
    with pytest.raises(
        RegistryError,
        match=r"entry point 'servo' of group "
        r"hybrid_nav.controllers \(distribution fake-dist\): "
        r"expected PHASE.NAME",
    ):
        Registry("controller").keys()


def test_top_level_api_is_lazy():
    mods = _modules_after("""
        import hybrid_nav
        assert "make_controller" in dir(hybrid_nav)
    """)
    assert not {"hybrid_nav.controllers.base", "hybrid_nav.behaviours", "torch", "pybullet"} & mods
    assert hybrid_nav.Controller.__name__ == "Controller"
    assert hybrid_nav.ControllerParams is ControllerParams
    with pytest.raises(AttributeError):
        hybrid_nav.no_such_thing  # noqa: B018
