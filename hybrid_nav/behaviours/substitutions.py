"""A scenario's ``substitutions:``: forced statuses and replaced nodes, for testing trees.

As BehaviorTree.CPP's substitution rules (``TestNodeConfig``): each rule names nodes by name or
``fnmatch`` glob (``node: dock``, ``node: "*check*"``) and either forces their status or
replaces them by a library behaviour::

    substitutions:
      - {node: dock, status: SUCCESS}                 # the dock succeeds at its first tick
      - {node: approach, status: FAILURE, after_s: 3, failure: APPROACH_TIMEOUT}
      - {node: "landmark in sight?", status: FAILURE, duration_s: 10}
      - {node: dock, behaviour: {dock: {timeout_s: 0.5}}}

A forced status wraps the node in :class:`Forced`: the node runs as usual until it has run for
``after_s`` simulated seconds in one run (0: at once), then the wrapper returns the forced status
without ticking it for ``duration_s`` simulated seconds (default: the rest of the episode), after
which the node runs again. Rules apply in order to the tree as the earlier rules left it; a
rule's glob does not match the wrappers earlier rules made.
"""

from __future__ import annotations

from collections.abc import Iterator
from fnmatch import fnmatchcase
from typing import TYPE_CHECKING, Any

import py_trees
from py_trees.common import Status

from hybrid_nav.behaviours.context import FAILURE_CODES
from hybrid_nav.behaviours.decorators import _ctx
from hybrid_nav.behaviours.yaml_tree import build_tree
from hybrid_nav.scenario import ScenarioError, error_line

if TYPE_CHECKING:
    from hybrid_nav.scenario import Scenario


class Forced(py_trees.decorators.Decorator):
    """Its child's status, except in the forced window: ``status`` without ticking the child.

    The window opens when the child's current run has lasted ``after_s`` simulated seconds
    (a child still running then is stopped) and stays open ``duration_s`` simulated seconds
    (None: for good); it opens once per episode. A forced FAILURE sets ``/failure`` to
    ``failure`` (when given) and ``/failure_detail`` to say the rule forced it."""

    def __init__(
        self,
        name: str,
        child: py_trees.behaviour.Behaviour,
        status: Status,
        after_s: float = 0.0,
        duration_s: float | None = None,
        failure: str | None = None,
        rule: str = "substitution",
    ) -> None:
        super().__init__(name=name, child=child)
        self.forced = status
        self.after_s = float(after_s)
        self.duration_s = None if duration_s is None else float(duration_s)
        self.failure = failure
        self.rule = rule
        self.run_start = 0.0
        self.opened_at: float | None = None

    def initialise(self) -> None:
        self.run_start = _now()

    def _in_window(self, now: float) -> bool:
        if self.opened_at is None:
            if now - self.run_start + 1e-9 < self.after_s:
                return False
            self.opened_at = now
        return self.duration_s is None or now < self.opened_at + self.duration_s - 1e-9

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        if self.status != Status.RUNNING:
            self.initialise()
        if self._in_window(_now()):
            if self.decorated.status == Status.RUNNING:
                self.decorated.stop(Status.INVALID)
            new_status = self.forced
            self.feedback_message = f"forced {new_status.name} ({self.rule})"
            if new_status == Status.FAILURE:
                bb = py_trees.blackboard.Blackboard
                if self.failure:
                    bb.set("/failure", self.failure)
                bb.set("/failure_detail", f"{self.decorated.name}: {self.feedback_message}")
        else:
            self.feedback_message = ""
            yield from self.decorated.tick()
            new_status = self.decorated.status
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def update(self) -> Status:  # not used by tick(); kept for py_trees' interface
        return self.decorated.status


def _now() -> float:
    ctx = _ctx()
    return float(ctx.time) if ctx is not None else 0.0


def _preorder(root: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    out, stack = [], [root]
    while stack:
        node = stack.pop()
        out.append(node)
        stack.extend(reversed(node.children))
    return out


def _replace(
    root: py_trees.behaviour.Behaviour,
    old: py_trees.behaviour.Behaviour,
    new: py_trees.behaviour.Behaviour,
    parent: py_trees.behaviour.Behaviour | None,
) -> py_trees.behaviour.Behaviour:
    """Put ``new`` where ``old`` was under ``parent`` (its parent before ``new`` was built: a
    wrapper takes ``old`` as its child); returns the (perhaps new) root."""
    if parent is None:
        return new
    if isinstance(parent, py_trees.decorators.Decorator):
        parent.decorated = new
        parent.children = [new]
    else:
        index = parent.children.index(old)
        parent.children[index] = new
    new.parent = parent
    return root


def apply_substitutions(
    root: py_trees.behaviour.Behaviour, scenario: Scenario
) -> py_trees.behaviour.Behaviour:
    """Apply ``scenario.substitutions`` to the tree ``root``; returns the root (a new one when a
    rule replaced it).

    Raises:
        ScenarioError: a rule whose pattern matches no node, an unknown behaviour or bad
            parameters, an unknown failure code (one line: file, ``substitutions[i].KEY``,
            line).
    """
    rules = list(getattr(scenario, "substitutions", None) or [])
    if not rules:
        return root
    source, raw = scenario.source, scenario.raw
    for i, rule in enumerate(rules):
        loc = ("substitutions", i)
        nodes = [n for n in _preorder(root) if not isinstance(n, Forced)]
        matched = [n for n in nodes if fnmatchcase(n.name, rule.node)]
        # a node inside a matched subtree is not matched again (the subtree is replaced)
        ids = {id(n) for n in matched}
        top = [n for n in matched if not _has_ancestor_in(n, ids)]
        if not top:
            names = ", ".join(repr(n) for n in dict.fromkeys(n.name for n in nodes))
            raise ScenarioError(
                error_line(
                    source,
                    (*loc, "node"),
                    f"no node named or matching '{rule.node}'; the tree's nodes: {names}",
                    raw,
                )
            )
        if rule.failure is not None and rule.failure not in FAILURE_CODES:
            raise ScenarioError(
                error_line(
                    source,
                    (*loc, "failure"),
                    f"unknown failure code; expected one of {', '.join(FAILURE_CODES)}",
                    raw,
                )
            )
        for node in top:
            parent = node.parent
            if rule.status is not None:
                new: py_trees.behaviour.Behaviour = Forced(
                    f"{node.name} (forced {rule.status})",
                    node,
                    Status[rule.status],
                    after_s=rule.after_s or 0.0,
                    duration_s=rule.duration_s,
                    failure=rule.failure,
                    rule=f"substitutions[{i}]",
                )
            else:
                new = build_tree(rule.behaviour, source, raw, (*loc, "behaviour"))
                if not _named(rule.behaviour):
                    new.name = node.name
            root = _replace(root, node, new, parent)
    return root


def _has_ancestor_in(node: py_trees.behaviour.Behaviour, ids: set[int]) -> bool:
    parent = node.parent
    while parent is not None:
        if id(parent) in ids:
            return True
        parent = parent.parent
    return False


def _named(spec: Any) -> bool:
    """Whether an inline node spec gives its own ``name``."""
    if isinstance(spec, dict) and len(spec) == 1:
        body = next(iter(spec.values()))
        return isinstance(body, dict) and "name" in body
    return False


__all__ = ["Forced", "apply_substitutions"]
