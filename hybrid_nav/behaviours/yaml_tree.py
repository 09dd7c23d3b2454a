"""Trees from a scenario's ``tree:`` value: a built-in name or an inline tree.

A node is either a name (a library behaviour or built-in tree, with default parameters) or a
one-key mapping ``KIND: BODY``::

    tree:
      sequence:                       # composites: sequence, selector, parallel
        name: my tree                 # optional label, on any node
        memory: true                  # sequence default true, selector default false
        children:
          - take_omni_picture
          - selector:
              children:
                - at_table
                - timeout: {seconds: 60, failure: APPROACH_TIMEOUT, child: approach}
                - wander: {speed: 0.5}        # a behaviour with parameters
          - retry: {attempts: 3, child: {sequence: {children: [dock, sensor_check]}}}
          - file: fetch.xml           # a BehaviorTree.CPP v4 XML file (Groot2), relative to
                                      # the scenario file (hybrid_nav.behaviours.btcpp)

``parallel`` takes ``policy: success_on_all | success_on_one`` (and ``synchronise``).
Decorators take ``child:`` and their own keys: ``retry {attempts}``, ``repeat {count}``,
``timeout {seconds, failure}`` and ``rate {hz}`` (simulation clock), ``inverter``,
``failure_is_success``, ``success_is_failure``, ``failure_is_running``, ``success_is_running``,
``running_is_failure``, ``running_is_success``.

Every mistake raises :class:`~hybrid_nav.scenario.ScenarioError` naming the key path and line.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import py_trees
from pydantic import ValidationError

import hybrid_nav.behaviours.registry as registry
from hybrid_nav.behaviours.btcpp import load_xml
from hybrid_nav.behaviours.context import FAILURE_CODES
from hybrid_nav.behaviours.decorators import SimRate, SimTimeout
from hybrid_nav.scenario import ScenarioError, error_line

if TYPE_CHECKING:
    from hybrid_nav.scenario import Scenario

COMPOSITES = ("sequence", "selector", "parallel")
_SIMPLE_DECORATORS: dict[str, Callable[..., py_trees.behaviour.Behaviour]] = {
    "inverter": py_trees.decorators.Inverter,
    "failure_is_success": py_trees.decorators.FailureIsSuccess,
    "success_is_failure": py_trees.decorators.SuccessIsFailure,
    "failure_is_running": py_trees.decorators.FailureIsRunning,
    "success_is_running": py_trees.decorators.SuccessIsRunning,
    "running_is_failure": py_trees.decorators.RunningIsFailure,
    "running_is_success": py_trees.decorators.RunningIsSuccess,
}
DECORATORS = ("retry", "repeat", "timeout", "rate", *_SIMPLE_DECORATORS)
LEAVES = {
    "success": py_trees.behaviours.Success,
    "failure": py_trees.behaviours.Failure,
    "running": py_trees.behaviours.Running,
}


class _Builder:
    def __init__(self, source: str, raw: Any) -> None:
        self.source = source
        self.raw = raw

    def error(self, loc: tuple[Any, ...], msg: str) -> ScenarioError:
        return ScenarioError(error_line(self.source, loc, msg, self.raw))

    # ------------------------------------------------------------------------------ nodes
    def node(self, spec: Any, loc: tuple[Any, ...]) -> py_trees.behaviour.Behaviour:
        if isinstance(spec, str):
            return self.leaf(spec, None, loc)
        if not isinstance(spec, dict) or len(spec) != 1:
            raise self.error(
                loc,
                "expected a behaviour name or a one-key mapping "
                "{sequence|selector|parallel|DECORATOR|BEHAVIOUR: ...}",
            )
        kind, body = next(iter(spec.items()))
        if not isinstance(kind, str):
            raise self.error(loc, "expected a node kind (a string key)")
        loc = (*loc, kind)
        if kind == "file":
            return self.node(self.xml_file(body, loc), loc)
        if body is not None and not isinstance(body, dict):
            raise self.error(loc, f"expected a mapping of '{kind}' settings")
        body = dict(body or {})
        if kind in COMPOSITES:
            return self.composite(kind, body, loc)
        if kind in DECORATORS:
            return self.decorator(kind, body, loc)
        return self.leaf(kind, body, loc)

    def xml_file(self, body: Any, loc: tuple[Any, ...]) -> Any:
        """``{file: PATH}``: a BehaviorTree.CPP XML file (relative to the scenario's folder),
        read into an inline spec (:mod:`hybrid_nav.behaviours.btcpp`)."""
        if not isinstance(body, str) or not body:
            raise self.error(loc, "expected the path of a BehaviorTree.CPP XML file")
        path = xml_path(body, self.source)
        if not path.is_file():
            raise self.error(loc, f"no such tree file '{body}' ({path})")
        return load_xml(path)

    def _label(self, body: dict[str, Any], default: str, loc: tuple[Any, ...]) -> str:
        label = body.pop("name", default)
        if not isinstance(label, str) or not label:
            raise self.error((*loc, "name"), "expected a non-empty string label")
        return label

    def _check_keys(
        self, body: dict[str, Any], allowed: tuple[str, ...], loc: tuple[Any, ...], kind: str
    ) -> None:
        for key in body:
            if key not in allowed:
                expected = ", ".join(("name", *allowed))
                raise self.error((*loc, key), f"unknown key for '{kind}'; expected {expected}")

    def composite(
        self, kind: str, body: dict[str, Any], loc: tuple[Any, ...]
    ) -> py_trees.behaviour.Behaviour:
        label = self._label(body, kind, loc)
        allowed = (
            ("children", "policy", "synchronise") if kind == "parallel" else ("children", "memory")
        )
        self._check_keys(body, allowed, loc, kind)
        children = body.get("children")
        if not isinstance(children, list) or not children:
            raise self.error(
                (*loc, "children") if "children" in body else loc,
                f"expected '{kind}' to have a non-empty list of children",
            )
        kids = [self.node(c, (*loc, "children", i)) for i, c in enumerate(children)]
        if kind == "parallel":
            policy = body.get("policy", "success_on_all")
            sync = body.get("synchronise", True)
            if not isinstance(sync, bool):
                raise self.error((*loc, "synchronise"), "expected true or false")
            pol: py_trees.common.ParallelPolicy.Base
            if policy == "success_on_all":
                pol = py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=sync)
            elif policy == "success_on_one":
                pol = py_trees.common.ParallelPolicy.SuccessOnOne()
            else:
                raise self.error((*loc, "policy"), "expected success_on_all or success_on_one")
            return py_trees.composites.Parallel(label, policy=pol, children=kids)
        memory = body.get("memory", kind == "sequence")
        if not isinstance(memory, bool):
            raise self.error((*loc, "memory"), "expected true or false")
        cls = py_trees.composites.Sequence if kind == "sequence" else py_trees.composites.Selector
        return cls(label, memory=memory, children=kids)

    def decorator(
        self, kind: str, body: dict[str, Any], loc: tuple[Any, ...]
    ) -> py_trees.behaviour.Behaviour:
        label = self._label(body, kind, loc)
        own = {
            "retry": ("attempts",),
            "repeat": ("count",),
            "timeout": ("seconds", "failure"),
            "rate": ("hz",),
        }.get(kind, ())
        self._check_keys(body, ("child", *own), loc, kind)
        if "child" not in body:
            raise self.error(loc, f"expected '{kind}' to have a child")
        child = self.node(body["child"], (*loc, "child"))

        def number(key: str, integer: bool, default: Any = None) -> Any:
            value = body.get(key, default)
            if value is None:
                raise self.error(
                    (*loc, key) if key in body else loc, f"expected '{kind}' to have '{key}'"
                )
            ok = isinstance(value, int) if integer else isinstance(value, int | float)
            if isinstance(value, bool) or not ok or value <= 0:
                what = "a positive integer" if integer else "a positive number"
                raise self.error((*loc, key), f"expected {what}")
            return value

        if kind == "retry":
            return py_trees.decorators.Retry(label, child, number("attempts", True))
        if kind == "repeat":
            return py_trees.decorators.Repeat(label, child, number("count", True))
        if kind == "timeout":
            seconds = float(number("seconds", False))
            failure = body.get("failure")
            if failure is not None and failure not in FAILURE_CODES:
                codes = ", ".join(FAILURE_CODES)
                raise self.error(
                    (*loc, "failure"), f"unknown failure code; expected one of {codes}"
                )
            return SimTimeout(label, child, seconds, failure)
        if kind == "rate":
            return SimRate(label, child, float(number("hz", False)))
        return _SIMPLE_DECORATORS[kind](name=label, child=child)

    def leaf(
        self, kind: str, body: dict[str, Any] | None, loc: tuple[Any, ...]
    ) -> py_trees.behaviour.Behaviour:
        body = dict(body or {})
        label = self._label(body, kind, loc) if body else kind
        if kind in LEAVES:
            self._check_keys(body, (), loc, kind)
            return LEAVES[kind](name=label)
        entry = registry.lookup(kind)
        if entry is None:
            names = [e.name for e in registry.all_entries()]
            raise self.error(
                loc,
                f"unknown behaviour '{kind}'; expected one of "
                f"{', '.join([*COMPOSITES, *DECORATORS, *LEAVES, *names])}",
            )
        model = entry.params_model()
        try:
            params = model.model_validate(body)
        except ValidationError as exc:
            err = exc.errors()[0]
            ploc = tuple(err["loc"])
            if err["type"] == "extra_forbidden":
                fields = ", ".join(model.model_fields) or "none"
                msg = f"unknown parameter of '{kind}'; expected {fields}"
            elif err["type"] == "missing":
                msg = f"required parameter of '{kind}' is missing"
            else:
                msg = str(err["msg"]).removeprefix("Value error, ")
            raise self.error((*loc, *ploc), msg) from None
        return registry.build(entry, params, label)


def xml_path(path: str, source: str) -> Path:
    """A ``tree: {file: PATH}`` path: relative paths are relative to the scenario's folder."""
    p = Path(path).expanduser()
    if not p.is_absolute() and source != "<memory>":
        p = Path(source).parent / p
    return p


def expand_files(spec: Any, source: str = "<memory>") -> Any:
    """``spec`` with every ``{file: PATH}`` node replaced by the inline spec read from its XML
    (a tree that no longer depends on files, e.g. for a run's recorded scenario)."""
    if not isinstance(spec, dict) or len(spec) != 1:
        return spec
    kind, body = next(iter(spec.items()))
    if kind == "file" and isinstance(body, str):
        return load_xml(xml_path(body, source))
    if isinstance(body, dict) and kind in (*COMPOSITES, *DECORATORS):
        body = dict(body)
        if isinstance(body.get("children"), list):
            body["children"] = [expand_files(c, source) for c in body["children"]]
        if "child" in body:
            body["child"] = expand_files(body["child"], source)
        return {kind: body}
    return spec


def build_tree(
    spec: str | dict[str, Any],
    source: str = "<memory>",
    raw: Any = None,
    loc: tuple[Any, ...] = ("tree",),
) -> py_trees.behaviour.Behaviour:
    """Build the root behaviour from a ``tree:`` value (a name or an inline node).

    ``raw`` is the whole YAML document as loaded (for line numbers), ``loc`` the value's key path.
    """
    return _Builder(source, raw).node(spec, loc)


def scenario_tree(scenario: Scenario) -> py_trees.behaviour.Behaviour:
    """Build the tree of a loaded :class:`~hybrid_nav.scenario.Scenario`."""
    return build_tree(scenario.tree, scenario.source, scenario.raw)
