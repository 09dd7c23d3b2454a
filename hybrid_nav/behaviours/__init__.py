"""py_trees behaviours (conditions, actions), sim-clock decorators and trees (the lecture tree).

Public API::

    from hybrid_nav.behaviours import build_tree, make, describe, reset_blackboard
    from hybrid_nav.runner.sim_episode import SimEpisode   # the simulator binding
    root = build_tree("lecture")                      # or an inline tree (a dict)
    reset_blackboard(SimEpisode(world, {"approach": "scripted", ...}, rng))

The package never imports the simulator (``hybrid_nav.sim``): behaviours see the episode
through :class:`EpisodeView` (the sealed ``/episode`` handle).
"""

from hybrid_nav.behaviours.base import KEYS, Condition, LibraryBehaviour, reset_blackboard
from hybrid_nav.behaviours.context import FAILURE_CODES, EpisodeContext, PhaseSegment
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
