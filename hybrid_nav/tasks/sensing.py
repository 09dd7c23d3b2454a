"""Old home of the navigation sensing, kept only as names for the modules not moved yet.

The sensing lives in the sensing layer now: :mod:`hybrid_nav.sensing.sensors` (the cameras'
senses), :mod:`hybrid_nav.sensing.observations` (the observation encoders),
:mod:`hybrid_nav.sensing.faces` (face fitting), :mod:`hybrid_nav.readings` (the percept) and
:mod:`hybrid_nav.success` (the docking tasks' ground truth, for scoring). ``behaviours/``,
``runner/tools.py``, ``bench/bench_envs.py`` and ``bench/bench_perception.py`` still import these
names from here (issue 23: their owners' branches move them); delete this module once nothing
does.
"""

from __future__ import annotations

from hybrid_nav.readings import NavPercept
from hybrid_nav.sensing.faces import FaceEstimate, fit_face, ray_points
from hybrid_nav.sensing.observations import (
    APPROACH_OBS_DIM,
    DOCK_OBS_DIM,
    approach_observation,
    dock_observation,
)
from hybrid_nav.sensing.sensors import (
    FALLBACK_OMNI_PX,
    FORWARD_CAMERA_PX,
    ROI_TOP_MARGIN_DEG,
    TRACK_EDGE_DEG,
    TRACK_MARGIN_DEG,
    TRACK_MAX_AGE_S,
    NavSensors,
    landmark_top_elevation_deg,
)
from hybrid_nav.success import (
    docking_error,
    in_docking_zone,
    in_front_of_table,
    is_docked,
    table_local_pose,
)

__all__ = ["APPROACH_OBS_DIM", "DOCK_OBS_DIM", "FALLBACK_OMNI_PX", "FORWARD_CAMERA_PX",
           "ROI_TOP_MARGIN_DEG", "TRACK_EDGE_DEG", "TRACK_MARGIN_DEG", "TRACK_MAX_AGE_S",
           "FaceEstimate", "NavPercept", "NavSensors", "approach_observation", "dock_observation",
           "docking_error", "fit_face", "in_docking_zone", "in_front_of_table", "is_docked",
           "landmark_top_elevation_deg", "ray_points", "table_local_pose"]
