"""Phase III docking and the Phase IV check of the docked pose."""

from __future__ import annotations

import math

from py_trees.common import Status
from pydantic import Field

from hybrid_nav.behaviours.base import FAILURE_KEYS, ControllerLeaf, LeafParams, LibraryBehaviour
from hybrid_nav.behaviours.registry import BehaviourParams, behaviour
from hybrid_nav.behaviours.summaries import SensorVerdict, landmark_summary
from hybrid_nav.perception import LandmarkObservation


@behaviour("dock")
class Dock(ControllerLeaf):
    """Phase III: hand control to the dock controller with the forward camera and range rays.

    Reads /episode. Writes /percept (rays, bumper), /forward_landmark, /phase. SUCCESS when the
    controller says done or the rays show the base square at ``done_distance_m`` from the face;
    FAILURE with DOCK_FAILED after ``timeout_s`` sim seconds. (Its false positives come from
    the world: a decoy with a look-alike plate, a push, a bumper tripped by something else.)
    A docking that takes longer than ``lookalike_after_s`` (squaring up to a decoy by a wall,
    say) also measures the plate's height as Phase IV does (``ctx.landmark_height``) within
    ``lookalike_range_m`` of the face: ``lookalike_ticks`` readings in a row off the station's
    design end the docking with DOCK_FAILED and reject the station (``ctx.reject_station``),
    so that the retry heads for another landmark instead of timing out against a decoy.
    """

    phase = "dock"

    writes = ("/percept", "/landmark", "/forward_landmark", *FAILURE_KEYS)

    class Params(LeafParams):
        controller: str = Field("dock", description="controller phase to delegate to")
        timeout_s: float = Field(40.0, gt=0, description="DOCK_FAILED after this many sim seconds")
        done_angle_deg: float = Field(4.0, gt=0, description="face angle that counts as docked")
        done_distance_m: float = Field(
            0.01, ge=0, description="gap that counts as docked without contact"
        )
        settle_ticks: int = Field(2, ge=1, description="ticks the docked reading must hold")
        omni: bool = Field(
            True,
            description="re-render the omni camera (bearing fallback) on ticks when the "
            "forward camera does not see the landmark, as Dock-v0 does",
        )
        forward_every: int = Field(1, ge=1, description="render the forward camera every N ticks")
        lookalike_after_s: float = Field(
            15.0,
            ge=0,
            description="docking this long, check the plate's height as Phase IV "
            "does (a normal docking is left to Phase IV)",
        )
        lookalike_range_m: float = Field(
            0.3, ge=0, description="... within this gap of the face (0: never)"
        )
        max_height_error_m: float = Field(
            0.07, gt=0, description="a plate off its design height by more is a look-alike"
        )
        lookalike_ticks: int = Field(
            5, ge=1, description="consecutive look-alike readings that end the docking"
        )

    params: Params

    def on_start(self) -> None:
        self._t0 = self.ctx.time
        self._ticks = 0
        self._lookalike = 0
        self._settled = 0
        self._forward: LandmarkObservation | None = None
        self.ctx.count("dock_attempts")
        super().on_start()

    def step(self) -> Status:
        ctx, prm = self.ctx, self.params
        if ctx.time - self._t0 > prm.timeout_s:
            ctx.stop()
            return self.fail("DOCK_FAILED", f"not docked after {prm.timeout_s:.0f} s")
        render_forward = self._ticks % prm.forward_every == 0
        omni = ("fallback" if render_forward else True) if prm.omni else False
        percept = ctx.sense(omni=omni, forward=render_forward)
        if render_forward:
            self._forward = percept.forward
            self.bb.set("/forward_landmark", landmark_summary(self._forward))
        else:
            percept.forward = self._forward
        self.bb.set("/percept", percept)
        if prm.omni:
            self.bb.set("/landmark", landmark_summary(percept.landmark))
        self._ticks += 1
        obs = ctx.dock_obs(percept)
        gap, normal = float(obs[0]), float(obs[1])
        if (
            render_forward
            and gap <= prm.lookalike_range_m
            and ctx.time - self._t0 >= prm.lookalike_after_s
        ):
            # Phase IV's height test, early: a look-alike plate on a lower decoy (perhaps by a
            # wall, where squaring up takes long) need not be docked to be told apart
            height = ctx.landmark_height(percept)
            off = height is not None and abs(height[0] - height[1]) > prm.max_height_error_m
            self._lookalike = self._lookalike + 1 if off else 0
            if self._lookalike >= prm.lookalike_ticks and height is not None:
                ctx.stop()
                ctx.count("look_alikes")
                ctx.reject_station(percept)
                return self.fail(
                    "DOCK_FAILED",
                    f"a look-alike station: plate at {height[0]:.2f} m, expected {height[1]:.2f} m",
                )
        square = abs(math.degrees(normal)) <= prm.done_angle_deg
        touching = ctx.bumper_on_table(percept) or gap <= prm.done_distance_m
        self._settled = self._settled + 1 if (square and touching) else 0
        if self.controller.done or self._settled >= prm.settle_ticks:
            ctx.stop()
            return Status.SUCCESS
        self.act(obs)
        return Status.RUNNING


@behaviour("sensor_check")
class SensorCheck(LibraryBehaviour):
    """Phase IV: verify the docked pose from the robot's own sensors; recover from false positives.

    Reads /episode (rays, bumper, forward camera). Writes /percept, /forward_landmark,
    /sensor_check, /phase. After ``settle_s`` at rest it checks: bumper on the table or face
    within ``max_gap_m``; face angle (rays) within ``max_face_angle_deg``; landmark bearing in
    the forward camera within ``max_bearing_deg``; the plate's height above the floor (forward
    camera elevation x the distance the rays give, ``ctx.landmark_height``) within
    ``max_height_error_m`` of the station's design: a look-alike plate on a lower decoy fails
    this, and the station is rejected (``ctx.reject_station``: the omni detector ignores it from
    then on, so the retry heads for another landmark). SUCCESS when all hold. A false positive
    backs off ``backoff_m`` (pose correction) when the base is close to the face, then FAILS with
    SENSOR_CHECK_FAILED so that an enclosing retry returns to Phase III (bounded retries).
    """

    phase = "check"

    writes = ("/percept", "/forward_landmark", "/sensor_check", *FAILURE_KEYS)

    class Params(BehaviourParams):
        settle_s: float = Field(0.3, ge=0, description="wait at rest before measuring")
        max_gap_m: float = Field(0.06, gt=0, description="largest face distance without contact")
        max_face_angle_deg: float = Field(5.0, gt=0, description="largest face angle (rays)")
        max_bearing_deg: float = Field(
            8.0, gt=0, description="largest forward-camera landmark bearing"
        )
        require_landmark: bool = Field(True, description="the forward camera must see the landmark")
        max_height_error_m: float = Field(
            0.07, gt=0, description="largest error of the plate's height above the floor"
        )
        backoff_m: float = Field(0.3, ge=0, description="pose correction: back off this far")
        backoff_speed: float = Field(0.3, gt=0, le=1, description="normalised back-off speed")

    params: Params

    def on_start(self) -> None:
        self._t0 = self.ctx.time
        self._state = "settle"
        self._backoff_until = 0.0
        self.ctx.stop()

    def step(self) -> Status:
        ctx, prm = self.ctx, self.params
        if self._state == "settle":
            ctx.stop()
            if ctx.time - self._t0 < prm.settle_s:
                return Status.RUNNING
            verdict = self.measure()
            self.bb.set("/sensor_check", verdict)
            if verdict["ok"]:
                return Status.SUCCESS
            ctx.count("false_positives")
            if verdict["look_alike"]:
                ctx.count("look_alikes")
                ctx.reject_station(self.sensed())
            if prm.backoff_m > 0 and verdict["distance_m"] < prm.backoff_m:
                self._state = "backoff"
                speed = prm.backoff_speed * ctx.max_speed
                self._backoff_until = ctx.time + prm.backoff_m / speed
            else:
                return self.fail("SENSOR_CHECK_FAILED", ", ".join(verdict["reasons"]))
        if self._state == "backoff":
            if ctx.time < self._backoff_until:
                ctx.drive(-prm.backoff_speed, 0.0)
                return Status.RUNNING
            ctx.stop()
            reasons = self.bb.get("/sensor_check")["reasons"]
            return self.fail("SENSOR_CHECK_FAILED", ", ".join(reasons))
        return Status.FAILURE  # pragma: no cover

    def measure(self) -> SensorVerdict:
        """Phase IV's verdict from one forward-camera picture and the rays (``/sensor_check``)."""
        ctx, prm = self.ctx, self.params
        percept = ctx.sense(omni=False, forward=True)
        self.bb.set("/percept", percept)
        forward = percept.forward
        self.bb.set("/forward_landmark", landmark_summary(forward))
        dist, angle, found = ctx.face(percept)
        contact = ctx.bumper_on_table(percept)
        reasons: list[str] = []
        if not found:
            reasons.append("no table face in the range rays")
        elif not contact and dist > prm.max_gap_m:
            reasons.append(f"gap {dist:.3f} m")
        if abs(math.degrees(angle)) > prm.max_face_angle_deg:
            reasons.append(f"face angle {math.degrees(angle):.1f} deg")
        bearing = forward.bearing_deg if forward is not None and forward.in_sight else None
        if bearing is None:
            if prm.require_landmark:
                reasons.append("landmark not in forward camera")
        elif abs(bearing) > prm.max_bearing_deg:
            reasons.append(f"landmark bearing {bearing:.1f} deg")
        # measured whenever the forward camera sees a plate and the rays or the front bumper
        # give the distance to the face (rays starting inside a pressed face miss it)
        height = ctx.landmark_height(percept) if bearing is not None else None
        look_alike = height is not None and abs(height[0] - height[1]) > prm.max_height_error_m
        if look_alike and height is not None:
            reasons.append(
                f"plate at {height[0]:.2f} m, expected {height[1]:.2f} m (a look-alike station)"
            )
        verdict: SensorVerdict = {
            "ok": not reasons,
            "reasons": reasons,
            "distance_m": round(float(dist), 4),
            "face_deg": round(math.degrees(angle), 2),
            "contact": bool(contact),
            "bearing_deg": None if bearing is None else round(float(bearing), 2),
            "plate_height_m": None if height is None else round(float(height[0]), 3),
            "look_alike": look_alike,
        }
        return verdict
