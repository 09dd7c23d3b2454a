"""The approach task seen through the pan/tilt camera (``ApproachPanTilt-v0``),
for the modular actor-critic (Muse & Wermter 2009, seed 000; docs/learning-spec.md section B).

Sensing (:class:`~hybrid_nav.sensing.sensors.PanTiltSensors`): the robot's pan/tilt camera
(``world.robot.camera: {kind: pan_tilt, platform: peoplebot | aibo, height_m: H}``) renders
80 x 60; the landmark detector (colour threshold, outline) finds the plate in it. What the
robot knows of the landmark:

- its image position ``(X, Y)`` in [-1, 1] (X right, Y up, 0 at the image centre) [S];
- the head's pan ``P`` and tilt ``T`` from the servos' encoders [S];
- derived: the bearing from the base (``P`` + the pixel's bearing in the camera) and a range
  estimate from the absolute elevation (``T`` + the pixel's elevation) and the known height
  difference between camera and plate centre (the omni detector's cue), else from the plate's
  angular height.

Observation (29 floats, :data:`hybrid_nav.sensing.phases.PAN_TILT_APPROACH`, bounds [-1, 1]):

    0  pt.in_sight          1 pt.x_image          2 pt.y_image        3 pt.size_x10
    4  pt.pan_per_180       5 pt.tilt_per_90
    6  landmark.sin_bearing 7 landmark.cos_bearing 8 landmark.range_per_10m   (from 0-5)
    9-27 range rays at -90..90 degrees / ray range; 28 bumper

Action (4 floats in [-1, 1]): ``[v, omega, pan_rate, tilt_rate]``: the base's normalised
command (x the robot's maximum speed and turn rate) and the head's servo rates (x the
platform's servo speed; pan left, tilt up positive).

``hybrid_nav/ApproachPanTilt-v0`` is Approach-v0 (same start distribution: a random pose from
which the omni camera sees the landmark; same success: the docking zone, ground truth for
scoring; same shaped reward, 600 steps) with this observation and action, and starts where the
pan/tilt camera, turned to the omni camera's bearing, sees the landmark too. Each step renders the
pan/tilt camera only (the omni camera renders only at reset, to draw the start). The head starts
at pan 0 and the platform's home tilt. A world without a pan/tilt camera gets the default one
(``peoplebot``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hybrid_nav.readings import PanTiltPercept
from hybrid_nav.scenario import CameraSpec, Scenario, WorldSpec
from hybrid_nav.sensing.phases import PAN_TILT_APPROACH
from hybrid_nav.sensing.sensors import PanTiltSensors
from hybrid_nav.sim.robot import PanTiltHead
from hybrid_nav.tasks.navigation import ApproachEnv, apply_base_action, world_spec_from


def with_pan_tilt(world: WorldSpec) -> WorldSpec:
    """``world``, with the default pan/tilt camera when it carries none."""
    if world.robot.camera.kind == "pan_tilt":
        return world
    world = world.model_copy(deep=True)
    world.robot.camera = CameraSpec(kind="pan_tilt")
    return world


class ApproachPanTiltEnv(ApproachEnv):
    """Approach-v0 seen through the pan/tilt camera, with the head in the action (module doc)."""

    spec_phase = PAN_TILT_APPROACH

    def __init__(
        self,
        scenario: str | Path | Scenario | WorldSpec | None = None,
        ground_truth: bool = False,
        max_steps: int = 600,
        render_mode: str | None = None,
        render_camera: str = "scene",
        render_size: tuple[int, int] | None = None,
    ) -> None:
        super().__init__(
            with_pan_tilt(world_spec_from(scenario)),
            ground_truth,
            max_steps,
            render_mode,
            render_camera=render_camera,
            render_size=render_size,
        )
        self.pan_tilt = PanTiltSensors(self.world)
        self._pt: PanTiltPercept | None = None

    @property
    def head(self) -> PanTiltHead:
        """The robot's pan/tilt head (:func:`with_pan_tilt` gives it one)."""
        head = self.world.robot.pan_tilt
        if head is None:
            raise RuntimeError("the robot has no pan/tilt head")
        return head

    @property
    def platform(self) -> str:
        return self.head.platform.name

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        head = self.head
        for attempt in range(50):
            self._pt = None
            _, info = super().reset(seed=seed if attempt == 0 else None, options=options)
            # the start must also show the landmark to the pan/tilt camera turned towards the
            # omni camera's bearing (the hood hides it from the side; the cameras sit apart)
            head.reset()
            head.pan_deg = float(
                np.clip(self.percept.landmark.bearing_deg, *head.platform.pan_limits_deg)
            )
            if self.pan_tilt.sense().landmark.in_sight:
                break
        head.reset()
        self._pt = self.pan_tilt.sense()
        return self._obs(), self._info()

    def _obs(self) -> np.ndarray:
        if self._pt is None:  # during the base class's reset
            return np.zeros(PAN_TILT_APPROACH.obs_dim, np.float32)
        robot = self.world.robot
        return PAN_TILT_APPROACH.encode(self._pt, robot.ranges(), robot.bumper_contacts())

    def _info(self) -> dict[str, Any]:
        info = super()._info()
        if self._pt is not None:
            info["landmark_in_sight"] = bool(self._pt.landmark.in_sight)
        return info

    def _advance(self, action: np.ndarray) -> None:
        a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        apply_base_action(self.world.robot, a[:2])
        self.head.command(a[2], a[3])
        self.world.step(self._substeps)
        self._steps += 1
        self._pt = self.pan_tilt.sense()

    def _bumped(self) -> bool:
        """The bumper now (this env's step refreshes the pan/tilt percept, not the omni one)."""
        return bool(self.world.robot.bumper_contacts())
