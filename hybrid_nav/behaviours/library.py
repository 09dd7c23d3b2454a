"""The behaviour library by its old name: a re-export kept for code that imports from here.

The behaviours live by concept in :mod:`~hybrid_nav.behaviours.perception`,
:mod:`~hybrid_nav.behaviours.wander`, :mod:`~hybrid_nav.behaviours.approach`,
:mod:`~hybrid_nav.behaviours.dock`, :mod:`~hybrid_nav.behaviours.grasp` and
:mod:`~hybrid_nav.behaviours.leaves`; the geometry helpers in
:mod:`~hybrid_nav.behaviours.geometry`. Import from those.
"""

from hybrid_nav.behaviours.approach import Align, Approach, ApproachStaging
from hybrid_nav.behaviours.dock import Dock, SensorCheck
from hybrid_nav.behaviours.geometry import bump_escape
from hybrid_nav.behaviours.grasp import Grasp, VerifyLift
from hybrid_nav.behaviours.leaves import Retreat, StopRobot, Wait
from hybrid_nav.behaviours.perception import AtTable, LandmarkInSight, TakeOmniPicture
from hybrid_nav.behaviours.wander import Wander

__all__ = [
    "Align",
    "Approach",
    "ApproachStaging",
    "AtTable",
    "Dock",
    "Grasp",
    "LandmarkInSight",
    "Retreat",
    "SensorCheck",
    "StopRobot",
    "TakeOmniPicture",
    "VerifyLift",
    "Wait",
    "Wander",
    "bump_escape",
]
