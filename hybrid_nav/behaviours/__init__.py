"""py_trees behaviours (conditions, actions), sim-clock decorators and trees (the lecture tree).

By concept: :mod:`~hybrid_nav.behaviours.perception` (the omni picture, landmark conditions),
:mod:`~hybrid_nav.behaviours.wander` (Phase I; one module per strategy),
:mod:`~hybrid_nav.behaviours.approach`, :mod:`~hybrid_nav.behaviours.dock` (and Phase IV's
check), :mod:`~hybrid_nav.behaviours.grasp`, :mod:`~hybrid_nav.behaviours.leaves` (retreat, wait,
stop), :mod:`~hybrid_nav.behaviours.homing`, :mod:`~hybrid_nav.behaviours.trees` (the built-in
trees); the interface in :mod:`~hybrid_nav.behaviours.context` and
:mod:`~hybrid_nav.behaviours.base`, blackboard records in
:mod:`~hybrid_nav.behaviours.summaries`, the tree grammar in
:mod:`~hybrid_nav.behaviours.yaml_tree` and :mod:`~hybrid_nav.behaviours.btcpp`.

Public API::

    from hybrid_nav.behaviours import build_tree, make, describe, reset_blackboard
    from hybrid_nav.runner.sim_episode import SimEpisode   # the simulator binding
    root = build_tree("lecture")                      # or an inline tree (a dict)
    reset_blackboard(SimEpisode(world, {"approach": "scripted", ...}, rng))

The package never imports the simulator (``hybrid_nav.sim``): behaviours see the episode
through :class:`EpisodeView` (the sealed ``/episode`` handle).
"""

from hybrid_nav.behaviours.base import KEYS, Condition, LibraryBehaviour, reset_blackboard
from hybrid_nav.behaviours.context import FAILURE_CODES, EpisodeContext, EpisodeView, PhaseSegment
from hybrid_nav.behaviours.decorators import SimRate, SimTimeout
from hybrid_nav.behaviours.registry import (
    BehaviourParams,
    all_entries,
    behaviour,
    builtin_tree,
    describe,
    lookup,
    make,
)
from hybrid_nav.behaviours.summaries import landmark_summary
from hybrid_nav.behaviours.yaml_tree import build_tree, scenario_tree

__all__ = [
    "FAILURE_CODES",
    "KEYS",
    "BehaviourParams",
    "Condition",
    "EpisodeContext",
    "EpisodeView",
    "LibraryBehaviour",
    "PhaseSegment",
    "SimRate",
    "SimTimeout",
    "all_entries",
    "behaviour",
    "build_tree",
    "builtin_tree",
    "describe",
    "landmark_summary",
    "lookup",
    "make",
    "reset_blackboard",
    "scenario_tree",
]
