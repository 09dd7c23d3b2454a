"""Grasping behaviours: hand the arm to the grasp controller, verify the lift from the gripper."""

from __future__ import annotations

import numpy as np
from py_trees.common import Status
from pydantic import Field

from hybrid_nav.behaviours.base import FAILURE_KEYS, ControllerLeaf, LeafParams, LibraryBehaviour
from hybrid_nav.behaviours.registry import BehaviourParams, behaviour
from hybrid_nav.behaviours.summaries import GraspCheck


@behaviour("grasp")
class Grasp(ControllerLeaf):
    """Hand control to the grasp controller (``ik``, ``ik_oracle`` or the learned ``cacla``).

    Reads /episode. Writes /phase. The controller plans on reset (the robot must be docked);
    SUCCESS when it reports done; FAILURE with its failure code (e.g. NO_GRASP_PLAN) or
    GRASP_FAILED after ``timeout_s`` sim seconds.
    """

    phase = "grasp"

    writes = FAILURE_KEYS

    class Params(LeafParams):
        controller: str = Field("grasp", description="controller phase to delegate to")
        timeout_s: float = Field(30.0, gt=0, description="GRASP_FAILED after this many sim seconds")
        control_hz: float = Field(20.0, gt=0, description="controller rate (Grasp-v0: 20 Hz)")

    params: Params

    def on_start(self) -> None:
        self._t0 = self.ctx.time
        self.ctx.stop()
        super().on_start()

    def command(self, action: np.ndarray) -> None:
        self.ctx.apply_grasp(action)

    def step(self) -> Status:
        ctrl = self.controller
        if ctrl.failure:
            return self.fail(str(ctrl.failure))
        if ctrl.done:
            return Status.SUCCESS
        if self.ctx.time - self._t0 > self.params.timeout_s:
            return self.fail("GRASP_FAILED", f"not done after {self.params.timeout_s:.0f} s")
        # The controller runs faster than the tick: all but the last control period of this
        # tick are simulated here, the last one by the runner after the tick.
        ctx = self.ctx
        substeps = max(1, int(round(ctx.tick_period * self.params.control_hz)))
        for i in range(substeps):
            if ctrl.done:
                break
            self.act(ctx.grasp_obs())
            if i < substeps - 1:
                ctx.advance(1.0 / self.params.control_hz)
        return Status.RUNNING


@behaviour("verify_lift")
class VerifyLift(LibraryBehaviour):
    """Verify the grasp from the gripper's own sensors: the can is held for ``hold_s`` sim seconds.

    Reads /episode (gripper width and finger forces). Writes /phase, /grasp_check. Held means
    the fingers stalled on something about the can's width (``object_width_m``
    -``width_below_m``/+``width_above_m``: not closed on nothing, not blocked open) with both
    finger motors loaded (at least ``min_force_n``), as a robot checks a grasp without seeing
    the can. SUCCESS once held for ``hold_s``; FAILURE with GRASP_SLIPPED when not within
    ``timeout_s``. (The episode's success rule, can height and can contacts, is the scorer's
    ground truth and is not read here.)
    """

    phase = "verify"

    writes = ("/grasp_check", *FAILURE_KEYS)

    class Params(BehaviourParams):
        object_width_m: float = Field(0.06, gt=0, description="width of the grasped object")
        width_below_m: float = Field(
            0.012, ge=0, description="fingers this much narrower than the object: slipped"
        )
        width_above_m: float = Field(
            0.012, ge=0, description="fingers this much wider than the object: not closed"
        )
        min_force_n: float = Field(
            5.0, gt=0, description="finger motor force that counts as loaded"
        )
        hold_s: float = Field(1.0, ge=0, description="how long it must stay held")
        timeout_s: float = Field(4.0, gt=0, description="GRASP_SLIPPED after this many sim seconds")

    params: Params

    def on_start(self) -> None:
        self._t0 = self.ctx.time
        self._since: float | None = None

    def held(self) -> tuple[bool, str]:
        """(held, why not) from one gripper reading."""
        prm = self.params
        g = self.ctx.gripper()
        lo, hi = prm.object_width_m - prm.width_below_m, prm.object_width_m + prm.width_above_m
        check: GraspCheck = {
            "width_m": round(float(g.width), 4),
            "forces_n": [round(float(f), 2) for f in g.forces],
        }
        self.bb.set("/grasp_check", check)
        if g.width < lo:
            return False, f"fingers closed to {g.width * 1000:.0f} mm: nothing held"
        if g.width > hi:
            return False, f"fingers at {g.width * 1000:.0f} mm: not closed on the object"
        if min(g.forces) < prm.min_force_n:
            return False, f"finger forces {min(g.forces):.1f} N: not loaded"
        return True, ""

    def step(self) -> Status:
        ctx, prm = self.ctx, self.params
        t = ctx.time
        ok, why = self.held()
        if ok:
            if self._since is None:
                self._since = t
            if t - self._since >= prm.hold_s - 1e-9:
                return Status.SUCCESS
        else:
            self._since = None
        if t - self._t0 > prm.timeout_s:
            return self.fail("GRASP_SLIPPED", why)
        return Status.RUNNING
