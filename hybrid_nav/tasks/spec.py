"""Old home of the phase encodings, kept only as names for the modules not moved yet.

The encodings (:class:`~hybrid_nav.sensing.phases.PhaseSpec`, ``APPROACH``, ``DOCK``, ``GRASP``,
...) live in :mod:`hybrid_nav.sensing.phases`. ``behaviours/`` and ``neural/cacla.py`` still
import them from here (issue 23: their owners' branches move them); delete this module once
nothing does.
"""

from __future__ import annotations

from hybrid_nav.sensing.phases import (
    APPROACH,
    APPROACH_LAYOUT,
    DOCK,
    DOCK_LAYOUT,
    GRASP,
    GRASP_LAYOUT,
    PAN_TILT_APPROACH,
    PAN_TILT_LAYOUT,
    PHASE_SPECS,
    PHASE_TASKS,
    VARIANT_SPECS,
    PhaseSpec,
    PhaseTask,
    grasp_holding,
    phase_spec,
    reach_spaces,
)

__all__ = ["APPROACH", "APPROACH_LAYOUT", "DOCK", "DOCK_LAYOUT", "GRASP", "GRASP_LAYOUT",
           "PAN_TILT_APPROACH", "PAN_TILT_LAYOUT", "PHASE_SPECS", "PHASE_TASKS", "VARIANT_SPECS",
           "PhaseSpec", "PhaseTask", "grasp_holding", "phase_spec", "reach_spaces"]
