"""A counterfactual's switch: an episode goes on with another scenario from a given tick.

:func:`~hybrid_nav.runner.episode.run_episode` calls :func:`switch_scenario` at the tick
``switch_at_tick`` names; ``hybrid-nav replay --from-tick N --set KEY=VALUE``
(:mod:`hybrid_nav.runner.replay`) builds that call.
"""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Status

from hybrid_nav.behaviours import scenario_tree
from hybrid_nav.behaviours.base import ControllerLeaf
from hybrid_nav.scenario import Scenario


def switch_scenario(
    new: Scenario, old: Scenario, ctx: Any, root: Any, tree: Any, faults: Any
) -> tuple[Any, Any]:
    """At the start of a tick, go on with ``new`` instead of ``old`` (``run_episode``'s
    ``switch_at_tick``). Changed controllers replace the episode's (a running controller leaf
    takes the new one, reset); changed faults keep the fired state of those unchanged; a
    changed tree interrupts the old tree and starts the new one. Returns ``(root, tree)``."""
    new_choices = new.controllers.model_dump()
    old_choices = old.controllers.model_dump()
    changed = {p for p in new_choices if new_choices[p] != old_choices.get(p)}
    if changed:
        ctx.controller_names = dict(new_choices)
        for phase in changed:
            ctx._controllers.pop(phase, None)
            if ctx.kept is not None:
                ctx.kept.pop(phase, None)
        for node in root.iterate():
            if (
                isinstance(node, ControllerLeaf)
                and node.status == Status.RUNNING
                and node.params.controller in changed
            ):
                node._ctrl = ctx.controller(node.params.controller)
                node._ctrl.reset(ctx.control_context(node._ctrl))
    if list(new.faults) != list(old.faults):
        from hybrid_nav.sim.faults import _Pending  # the simulator only in an episode

        pending = list(faults._pending)
        fresh = []
        for spec in new.faults:
            same = next((p for p in pending if p.spec == spec), None)
            if same is not None:
                pending.remove(same)
            fresh.append(same or _Pending(spec))
        faults.specs = list(new.faults)
        faults._pending = fresh
    if new.tree != old.tree:
        root.stop(Status.INVALID)  # the running leaves end (their phases INTERRUPTED)
        root = scenario_tree(new)
        tree = py_trees.trees.BehaviourTree(root)
    return root, tree
