"""Built-in trees: the lecture's hybrid approaching loop and the four-phase charging example.

``lecture`` (seed 000, "Hybrid approaching: neural code in symbolic control algorithm")::

    lecture                                   Sequence (memory)
     attempts                                 Retry(dock_attempts): a false positive found in
      reach, dock, check                      Phase IV goes back round the loop (Sequence)
      reach table (timeout)                   SimTimeout: APPROACH_TIMEOUT
        reach table   [Phases I-II]           Sequence (reactive: re-ticked from the top)
          take omni picture                   line 2
          at table or go there                Selector (reactive)
            at table?                         line 10 -> leave the loop
            approach while in sight           Sequence (reactive)
              landmark in sight?              lines 3, 8
              making progress?                approach and wander alternating without getting
                                              nearer -> wander elsewhere a while (progress.py)
              approach                        line 7 (the approach controller)
            wander                            lines 5, 9 (LANDMARK_NOT_FOUND)
      align                                   Phase II: staging pose in front of the face
      dock                                    line 11 (Phase III)
      sensor check                            Phase IV (false positive -> back off, retry)
      grasp
      verify lift

The selectors and the loop sequence have no memory: every tick starts from the top, so the
tick the landmark is lost, ``landmark in sight?`` fails, the running approach is interrupted
and ``wander`` runs in the same tick.
"""

from __future__ import annotations

import py_trees
from pydantic import Field

from hybrid_nav.behaviours.approach import Align, Approach, ApproachStaging
from hybrid_nav.behaviours.decorators import SimTimeout
from hybrid_nav.behaviours.dock import Dock, SensorCheck
from hybrid_nav.behaviours.grasp import Grasp, VerifyLift
from hybrid_nav.behaviours.leaves import Retreat
from hybrid_nav.behaviours.perception import AtTable, LandmarkInSight, TakeOmniPicture
from hybrid_nav.behaviours.progress import MakingProgress, ProgressParams
from hybrid_nav.behaviours.registry import BehaviourParams, builtin_tree
from hybrid_nav.behaviours.wander import Wander


class _FetchParams(BehaviourParams):
    """What both built-in trees share: docking attempts and the dock-check-grasp leaves."""

    dock_attempts: int = Field(
        5,
        ge=1,
        description="dock + sensor check attempts (each look-alike station Phase IV "
        "or the dock rejects costs one: up to two decoys, each perhaps met twice, then the "
        "table)",
    )
    retreat: bool = Field(False, description="back away holding the can at the end")
    wander: Wander.Params = Field(
        default_factory=Wander.Params, description="the wander leaf's parameters"
    )
    align: Align.Params = Field(
        default_factory=Align.Params, description="the align (Phase II) leaf's parameters"
    )
    dock: Dock.Params = Field(
        default_factory=Dock.Params, description="the dock (Phase III) leaf's parameters"
    )
    sensor_check: SensorCheck.Params = Field(
        default_factory=SensorCheck.Params, description="the sensor check's parameters"
    )
    grasp: Grasp.Params = Field(
        default_factory=Grasp.Params, description="the grasp leaf's parameters"
    )
    verify_lift: VerifyLift.Params = Field(
        default_factory=VerifyLift.Params, description="the verify lift leaf's parameters"
    )
    retreat_params: Retreat.Params = Field(
        default_factory=Retreat.Params, description="the retreat leaf's parameters"
    )


class LectureParams(_FetchParams):
    approach_timeout_s: float = Field(
        150.0, gt=0, description="APPROACH_TIMEOUT when the table is not reached in this time"
    )
    stage: bool = Field(True, description="Phase II alignment to the staging pose before docking")
    at_table: AtTable.Params = Field(
        default_factory=AtTable.Params, description="the at table? leaf's parameters"
    )
    landmark_in_sight: LandmarkInSight.Params = Field(
        default_factory=LandmarkInSight.Params, description="the sight test's parameters"
    )
    approach: Approach.Params = Field(
        default_factory=Approach.Params, description="the approach leaf's parameters"
    )
    progress: ProgressParams = Field(
        default_factory=ProgressParams,
        description="the progress guard's parameters (approach "
        "and wander alternating without getting nearer)",
    )


class ChargingParams(_FetchParams):
    staging: ApproachStaging.Params = Field(
        default_factory=ApproachStaging.Params, description="the staging leaf's parameters"
    )


def _dock_steps(prm: _FetchParams, align: bool) -> list[py_trees.behaviour.Behaviour]:
    """[Phase II align,] Phase III dock, Phase IV sensor check."""
    steps: list[py_trees.behaviour.Behaviour] = [
        Dock("dock", prm.dock),
        SensorCheck("sensor check", prm.sensor_check),
    ]
    if align:
        steps.insert(0, Align("align", prm.align))
    return steps


def _manipulate(prm: _FetchParams) -> list[py_trees.behaviour.Behaviour]:
    out: list[py_trees.behaviour.Behaviour] = [
        Grasp("grasp", prm.grasp),
        VerifyLift("verify lift", prm.verify_lift),
    ]
    if prm.retreat:
        out.append(Retreat("retreat", prm.retreat_params))
    return out


@builtin_tree("lecture", LectureParams)
def lecture_tree(label: str, prm: LectureParams) -> py_trees.behaviour.Behaviour:
    """The lecture's loop: wander until the landmark is seen, approach, dock, check, grasp,
    verify."""
    in_sight = py_trees.composites.Sequence(
        "approach while in sight",
        memory=False,
        children=[
            LandmarkInSight("landmark in sight?", prm.landmark_in_sight),
            MakingProgress("making progress?", prm.progress),
            Approach("approach", prm.approach),
        ],
    )
    navigate = py_trees.composites.Selector(
        "at table or go there",
        memory=False,
        children=[AtTable("at table?", prm.at_table), in_sight, Wander("wander", prm.wander)],
    )
    reach = SimTimeout(
        "reach table (timeout)",
        py_trees.composites.Sequence(
            "reach table", memory=False, children=[TakeOmniPicture("take omni picture"), navigate]
        ),
        prm.approach_timeout_s,
        "APPROACH_TIMEOUT",
    )
    attempt = py_trees.composites.Sequence(
        "reach, dock, check", memory=True, children=[reach, *_dock_steps(prm, prm.stage)]
    )
    return py_trees.composites.Sequence(
        label,
        memory=True,
        children=[
            py_trees.decorators.Retry("attempts", attempt, prm.dock_attempts),
            *_manipulate(prm),
        ],
    )


@builtin_tree("charging", ChargingParams)
def charging_tree(label: str, prm: ChargingParams) -> py_trees.behaviour.Behaviour:
    """The charging example's Phases I-IV (hard-coded staging and alignment), then grasp, verify.

    Phase I: wander until the landmark is seen, then head for it to the staging range; Phase II:
    align at the staging pose; Phase III: dock; Phase IV: sensor check (retried)."""
    staging = py_trees.composites.Sequence(
        "stage while in sight",
        memory=False,
        children=[
            LandmarkInSight("landmark in sight?"),
            ApproachStaging("phase I staging", prm.staging),
        ],
    )
    phase1 = py_trees.composites.Sequence(
        "phase I",
        memory=False,
        children=[
            TakeOmniPicture("take omni picture"),
            py_trees.composites.Selector(
                "stage or search", memory=False, children=[staging, Wander("wander", prm.wander)]
            ),
        ],
    )
    dock_check = py_trees.composites.Sequence(
        "dock then check", memory=True, children=_dock_steps(prm, align=True)
    )
    return py_trees.composites.Sequence(
        label,
        memory=True,
        children=[
            phase1,
            py_trees.decorators.Retry("dock and check", dock_check, prm.dock_attempts),
            *_manipulate(prm),
        ],
    )
