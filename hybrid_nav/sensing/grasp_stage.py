"""The tree side of a grasp controller that acts in Grasp-v0's terms: look, perceive, encode,
and sense the hold-and-lift (:class:`PerceivedGraspStage`, shared by the learned and the
``sb3`` grasp controllers)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from hybrid_nav.readings import GripperReading
from hybrid_nav.sealed import ControlContext
from hybrid_nav.sensing.grasp import (
    CONTROL_DT,
    LookStage,
    arm_kinematics,
    default_look_configuration,
    perceive,
)
from hybrid_nav.sensing.phases import GRASP, PhaseSpec, grasp_holding

CAN_NOT_SEEN = "CAN_NOT_SEEN"
"""The failure of a grasp whose look found no can."""


class PerceivedGraspStage:
    """The tree side of a grasp controller that acts in Grasp-v0's terms (the learned and the
    Stable-Baselines3 graspers): look, perceive, encode, and sense the hold-and-lift.

    Each :meth:`step` takes what the tree hands a grasp controller (the robot's proprioception,
    :func:`hybrid_nav.tasks.arm.grasp_observation`: 7 joint angles, gripper width, two finger
    forces). First it moves the wrist camera to the look pose of Grasp-v0's episodes
    (:func:`default_look_configuration`, with a :class:`LookStage`) and perceives the can through
    the robot's sensor facade (:func:`perceive`); ``failure`` is :data:`CAN_NOT_SEEN` when the
    look finds none. Then it encodes each observation with ``spec`` (the joints, the gripper and
    the perceived can) for the policy to act on. An observation already of ``spec``'s length (in
    Grasp-v0, whose reset did the look) is passed through as it is.

    Every encoded step counts (``steps``) and tracks the sensed hold: ``held`` is the number of
    consecutive steps the gripper has sensed a hold
    (:func:`~hybrid_nav.sensing.phases.grasp_holding`) with the hand (forward kinematics) at
    least 5 cm above where it was when the hold began.

    Args:
        spec: the :class:`~hybrid_nav.sensing.phases.PhaseSpec` to encode with (default:
            :data:`~hybrid_nav.sensing.phases.GRASP`).
        refresh_every: perceive again every this many encoded steps after the look (0: only
            once, at the look pose, as Grasp-v0 does); a look that finds no can keeps the last.
    """

    LIFT_M = 0.05
    """How far the hand must have risen above where the sensed hold began (m)."""

    def __init__(self, spec: PhaseSpec | None = None, refresh_every: int = 0) -> None:
        if spec is None:
            spec = GRASP
        self.spec = spec
        self.refresh_every = int(refresh_every)
        self.reset()

    def reset(self) -> None:
        """A new grasp: look again, forget the can, the steps, the hold and the failure."""
        self._look: LookStage | None = None
        self.can: np.ndarray | None = None
        """The perceived can centre the encoding uses (arm base frame, m), None before the look
        or when it found none."""
        self.looked = False
        self.steps = 0
        """Encoded steps (control periods the policy acted for after the look)."""
        self.held = 0
        """Consecutive steps of a sensed hold with the hand risen :attr:`LIFT_M`."""
        self._hold_z: float | None = None
        self.failure: str | None = None

    def done(self, max_steps: int, hold_s: float) -> bool:
        """Failed, ``max_steps`` encoded steps taken, or a sensed hold-and-lift for ``hold_s``
        seconds (of :data:`CONTROL_DT` periods)."""
        return (
            self.failure is not None
            or self.steps >= max_steps
            or self.held >= int(round(hold_s / CONTROL_DT))
        )

    def _perceive(self, sensors: Any) -> None:
        seen = perceive(sensors)
        if seen.can is not None:
            self.can = np.asarray(seen.can, dtype=float)

    def step(
        self, obs: ArrayLike, context: ControlContext | None
    ) -> tuple[np.ndarray | None, np.ndarray | None]:
        """One control period.

        Args:
            obs: the tree's grasp observation (or one already encoded with ``spec``).
            context: the controller's control context (``sensors``: the robot's sensor facade,
                ``rng``: the episode's generator); read only when ``obs`` is not encoded.

        Returns:
            ``(action, None)`` while moving to the look pose, and once (gripper open, arm
            still) when the look found no can; else ``(None, encoded)``: the policy acts on
            ``encoded``.
        """
        o = np.asarray(obs, dtype=float)
        if len(o) == self.spec.obs_dim:  # already encoded (Grasp-v0)
            encoded = o
        else:
            if context is None:
                raise ValueError(
                    "a grasp observation that is not encoded needs the control "
                    "context (the sensor facade)"
                )
            sensors = context.sensors
            if not self.looked:
                if self._look is None:
                    urdf = sensors.arm_urdf
                    self._look = LookStage(
                        arm_kinematics(urdf), context.rng, q_look=default_look_configuration(urdf)
                    )
                action = self._look.action(o[:7])
                if action is not None:
                    return action, None
                self.looked = True
                self._perceive(sensors)
                if self.can is None:
                    self.failure = CAN_NOT_SEEN
                    return np.concatenate([np.zeros(7), [1.0]]).astype(np.float32), None
            elif self.refresh_every > 0 and self.steps % self.refresh_every == 0:
                self._perceive(sensors)
            grip = GripperReading(float(o[7]), (float(o[8]), float(o[9])))
            encoded = self.spec.encode(o[:7], grip, self.can, sensors.arm_urdf)
        self.steps += 1
        z = float(encoded[self.spec.index("ee.z_m")])
        if not grasp_holding(encoded):
            self._hold_z = None
        elif self._hold_z is None:
            self._hold_z = z  # where the hand was when the hold began
        lifted = self._hold_z is not None and z - self._hold_z >= self.LIFT_M
        self.held = self.held + 1 if lifted else 0
        return None, encoded
