"""Seed 004's (Timmers 2018) grasp task on the honest ``hybrid_nav/Grasp-v0``:
``hybrid_nav/ThesisGrasp-v0``.

The same env as Grasp-v0 (the observation is :data:`hybrid_nav.sensing.phases.GRASP_LAYOUT`: the
robot's joints, gripper width and finger forces, the end effector by forward kinematics, the can
as the wrist camera perceived it), with the thesis's settings (spec D2.8, D2.10):

* 250 steps of 50 ms;
* the hand or a finger touching the table or the floor fails the trial with -1 (D2.10);
* success: the can lifted 5 cm and held 1 s (the tree's; ``success="touch"``: every finger pad
  touching, the thesis's).

Rewards (``reward=``; ground truth from ``info["privileged"]``: rewards may use it, the actor
never sees it). ``info["reward_parts"]`` gives the terms so that a learner with several
networks can give each its own reward (D2.9):

* ``"thesis_4_4"``: reward (4.4),
  ``r = -c1 dist(EEF, can) + sgn(dist) c2 theta_fingers - c3 sum_i a_i^2``, c1 = 1, c2 = 0.5,
  c3 = 0.2, sgn = -1 beyond 5 cm and +1 within; the distance is to the can's centre;
  ``theta_fingers`` is the gripper's closure ``1 - width / 0.08`` in [0, 1] (the thesis's
  finger angle over its 60 degree range; [U] raw or normalised -> [D] normalised). It scores
  the thesis's touch, not a lift: nothing in it pays for raising the can.
* ``"staged"`` (the default, [D]: (4.4) extended to the tree's lift-and-hold success): the
  distance term of (4.4) measured to a *staged* target, the top-down grasp point ``G`` (on the
  can's axis, :data:`GRASP_DEPTH` below its top, i.e. 4 cm above its centre) raised by
  ``min(FUNNEL_HEIGHT, FUNNEL_SLOPE x horizontal distance to G)``: a funnel that brings the
  hand over the can before it goes down between the fingers' reach; minus
  :data:`C_TILT` ``(1 + z_approach . z_world)``, the hand's tilt from pointing straight down
  (the fingers straddle the can only from above); while both finger pads hold the can
  (privileged contacts) the distance term is replaced by ``HOLD_BONUS + min(lift, LIFT_GOAL)``
  (the can's rise above the table, m), so closing on the can and raising it pay; (4.4)'s
  finger and action terms as they are.

Physics-free mode (:meth:`ThesisGraspEnv.use_physics` ``(False)``, the FK pre-training of D2.8
extended to the gripper, [D]): the can is placed by the physics reset (the world is reset, no
step is taken after it), the joints integrate ``q <- clip(q + 0.05 a)`` and the end effector
comes from the forward kinematics; there is no camera (the perceived can is the true one plus
N(0, :data:`FK_PERCEPTION_SIGMA`) per axis, the wrist camera's measured error) and no contact
dynamics. The gripper is a kinematic model of what the physics shows (the fingers stop about
6.1 cm apart on the can with both motors at their full 20 N): closing with the grasp
point within :data:`FK_HOLD_XY` / :data:`FK_HOLD_Z` of ``G`` holds the can (width 0.061, forces
1, 1 per 20 N), which then rises with the hand; closing elsewhere shuts the fingers on nothing
(width 0); opening drops it. The table fails the trial when the grasp point comes within
:data:`FK_TABLE_CLEARANCE` of the table top, as the thesis's FK mode has no collisions.
Reset ``options={"start": "fixed" | "random" | "holding"}`` (FK mode only): the look pose, the
look pose plus U(-0.3, 0.3) rad per joint, or a top-down grasp of the can already closed
(IK) so that the lift gets practised from the first trials.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hybrid_nav.planning.kinematics import grasp_candidates
from hybrid_nav.sensing.grasp import arm_kinematics, default_look_configuration
from hybrid_nav.sensing.phases import GRASP, GRASP_LAYOUT
from hybrid_nav.sim.sensors import GripperReading
from hybrid_nav.sim.world import CAN_HEIGHT, CAN_RADIUS
from hybrid_nav.tasks.arm import GraspEnv, register_grasp_reward

C1, C2, C3 = 1.0, 0.5, 0.2
NEAR = 0.05
"""sgn(dist) turns positive within 5 cm."""
FULL_OPEN = 0.08
_WIDTH = GRASP_LAYOUT.index("gripper.width_m")

GRASP_DEPTH = 0.02
"""The top-down grasp point is this far below the can's top (as ``ik``'s top-down candidates)."""
GRASP_ABOVE_CENTRE = CAN_HEIGHT / 2 - GRASP_DEPTH
"""Height of the grasp point ``G`` above the can's centre (0.04 m)."""
FUNNEL_SLOPE = 3.0
FUNNEL_HEIGHT = 0.10
C_TILT = 0.1
HOLD_BONUS = 0.02
LIFT_GOAL = 0.10
TABLE_TOP_Z = 0.14
"""The table top in the arm base frame of the docked robot (m)."""
FK_TABLE_CLEARANCE = 0.02
FK_PERCEPTION_SIGMA = 0.003
FK_HOLD_XY = 0.012
FK_HOLD_Z = 0.015
FK_HOLD_WIDTH = 0.061
FK_FINGER_SPEED = 0.02
"""m of width per 50 ms step (the fingers shut in 2-4 steps, measured)."""
START_SPREAD = 0.3


def thesis_grasp_reward(obs: np.ndarray, action: np.ndarray, info: dict) -> float:
    """Reward (4.4); writes its terms into ``info["reward_parts"]``."""
    g = info["privileged"]
    d = float(np.linalg.norm(np.asarray(g["ee"]) - np.asarray(g["can"])))
    closure = float(np.clip(1.0 - float(obs[_WIDTH]) / FULL_OPEN, 0.0, 1.0))
    sgn = 1.0 if d <= NEAR else -1.0
    costs = C3 * np.square(np.asarray(action, dtype=float))
    parts = {
        "distance": -C1 * d,
        "fingers": sgn * C2 * closure,
        "action": costs.tolist(),
        "failure": 0.0,
    }
    info["reward_parts"] = parts
    return parts["distance"] + parts["fingers"] - float(costs.sum())


def grasp_point(can: np.ndarray) -> np.ndarray:
    """The top-down grasp point ``G`` of a can centred at ``can``: on its axis,
    :data:`GRASP_ABOVE_CENTRE` above the centre."""
    return np.asarray(can, dtype=float) + np.array([0.0, 0.0, GRASP_ABOVE_CENTRE])


def staged_target(ee: np.ndarray, can: np.ndarray) -> np.ndarray:
    """The staged target of the ``"staged"`` reward: ``G`` raised by the funnel."""
    grasp = grasp_point(can)
    dh = float(np.hypot(*(np.asarray(ee)[:2] - grasp[:2])))
    return grasp + np.array([0.0, 0.0, min(FUNNEL_HEIGHT, FUNNEL_SLOPE * dh)])


def hand_tilt(q: np.ndarray, urdf_path: str) -> float:
    """``1 + z_approach . z_world`` from the forward kinematics of ``q``: 0 pointing straight
    down, 1 horizontal."""
    return float(1.0 + arm_kinematics(urdf_path).fk(np.asarray(q, dtype=float)[:7])[2, 2])


def make_staged_reward(urdf_path: str):  # noqa: ANN201 - a GraspReward
    """The ``"staged"`` reward (see the module docstring) for the arm of ``urdf_path``."""

    def staged_reward(obs: np.ndarray, action: np.ndarray, info: dict) -> float:
        g = info["privileged"]
        ee, can = np.asarray(g["ee"]), np.asarray(g["can"])
        holding = int(g["contacts"]) >= 2
        if holding:
            dist_term = HOLD_BONUS + min(max(float(g["lift"]), 0.0), LIFT_GOAL)
        else:
            dist_term = -C1 * float(np.linalg.norm(ee - staged_target(ee, can)))
        d = float(np.linalg.norm(ee - can))
        closure = float(np.clip(1.0 - float(obs[_WIDTH]) / FULL_OPEN, 0.0, 1.0))
        costs = C3 * np.square(np.asarray(action, dtype=float))
        parts = {
            "distance": dist_term,
            "tilt": -C_TILT * hand_tilt(obs[:7], urdf_path),
            "fingers": (1.0 if d <= NEAR else -1.0) * C2 * closure,
            "action": costs.tolist(),
            "failure": 0.0,
        }
        info["reward_parts"] = parts
        return parts["distance"] + parts["tilt"] + parts["fingers"] - float(costs.sum())

    return staged_reward


register_grasp_reward("thesis_4_4", thesis_grasp_reward)


class ThesisGraspEnv(GraspEnv):
    """``hybrid_nav/ThesisGrasp-v0``: Grasp-v0 with the thesis's steps, reward and failure, and a
    physics-free mode for the pre-training (see the module docstring)."""

    def __init__(
        self, max_steps: int = 250, success: str = "lift", reward: Any = "staged", **kwargs: Any
    ) -> None:
        kwargs.setdefault("fail_on_surface", True)
        staged = reward == "staged"
        super().__init__(
            max_steps=max_steps, success=success, reward="shaped" if staged else reward, **kwargs
        )
        if staged:
            self.reward_fn = make_staged_reward(self._urdf)
        self.reward_name = reward if isinstance(reward, str) else "callable"
        self.physics = True
        self._kin = arm_kinematics(self._urdf)
        self._q = np.zeros(7)
        self._fk_can = np.zeros(3)
        self._fk_rest = np.zeros(3)
        self._width, self._held = FULL_OPEN, False
        self._pose_key: bytes | None = None
        self._pose = np.eye(4)

    def use_physics(self, physics: bool) -> None:
        """``False``: the physics-free mode of the pre-training (see the module docstring)."""
        self.physics = bool(physics)

    # -- GraspEnv's hooks: the physics, or the physics-free mode
    def _start_arm(self) -> np.ndarray:
        return super()._start_arm() if self.physics else default_look_configuration(self._urdf)

    def _begin(self, options: dict[str, Any]) -> None:
        if self.physics:
            super()._begin(options)
        else:
            self._fk_begin(str(options.get("start", "fixed")))

    def _look(self) -> None:
        if self.physics:  # the physics-free mode has no camera
            super()._look()

    def _apply(self, a: np.ndarray) -> None:
        if self.physics:
            super()._apply(a)
        else:
            self._fk_step(a)

    def _obs(self) -> np.ndarray:
        return super()._obs() if self.physics else self._fk_obs()

    def _privileged(self) -> dict[str, Any]:
        return super()._privileged() if self.physics else self._fk_privileged()

    def _surface_contact(self) -> bool:
        if self.physics:
            return super()._surface_contact()
        return bool(self._ee_pose()[2, 3] < TABLE_TOP_Z + FK_TABLE_CLEARANCE)

    # -- physics-free mode
    def _ee_pose(self) -> np.ndarray:
        """``T_base_ee`` of the joints ``q`` by forward kinematics, kept per joint state: the
        move to a state and the next one from it, the observation, the privileged state and
        the table check all ask for the same one."""
        key = self._q.tobytes()
        if key != self._pose_key:
            self._pose_key, self._pose = key, self._kin.fk(self._q)
        return self._pose

    def _fk_obs(self) -> np.ndarray:
        forces = (20.0, 20.0) if self._held else (0.0, 0.0)  # 1 or 0, x 20
        return GRASP.encode(
            self._q,
            GripperReading(self._width, forces),
            self.perceived_can,
            self._urdf,
            self._ee_pose()[:3, 3],
        )

    def _fk_privileged(self) -> dict[str, Any]:
        """The held can has both finger pads on it (``contacts`` 2: GraspEnv's touch); a can
        not held stands on the table (``lift`` 0), so GraspEnv's lift count is the held one."""
        return {
            "can": self._fk_can.copy(),
            "ee": self._ee_pose()[:3, 3].copy(),
            "lift": float(self._fk_can[2] - self._fk_rest[2]),
            "contacts": 2 if self._held else 0,
        }

    def _fk_start(self, start: str) -> None:
        q_look = default_look_configuration(self._urdf)
        lo, hi = self.sim.robot.arm_lower[:7], self.sim.robot.arm_upper[:7]
        self._q = q_look.copy()
        if start == "random":
            for _ in range(100):
                q = np.clip(q_look + self.np_random.uniform(-START_SPREAD, START_SPREAD, 7), lo, hi)
                if self._kin.fk(q)[2, 3] > TABLE_TOP_Z + 2 * FK_TABLE_CLEARANCE + 0.05:
                    self._q = q
                    break
        elif start == "holding":
            cands = [
                T
                for T in grasp_candidates(
                    self._fk_can, CAN_RADIUS, CAN_HEIGHT, n_yaw=8, n_pitch=2, rng=self.np_random
                )
                if T[2, 2] < -0.99
            ]
            T = cands[int(self.np_random.integers(len(cands)))]
            res = self._kin.ik(T, q_seed=q_look, rng=self.np_random, time_budget=0.05)
            if res.success:
                self._q = np.clip(res.q, lo, hi)
                self._held, self._width = True, FK_HOLD_WIDTH

    def _fk_begin(self, start: str) -> None:
        """The physics-free episode's start: the can where the physics reset placed it, seen
        with the wrist camera's error, the gripper open, the arm at ``start``."""
        self._fk_can = self.sim.can_position()
        self._fk_rest = self._fk_can.copy()
        self.perceived_can = self._fk_can + self.np_random.normal(0.0, FK_PERCEPTION_SIGMA, 3)
        self._width, self._held = FULL_OPEN, False
        self._fk_start(start)

    def _fk_step(self, a: np.ndarray) -> None:
        lo, hi = self.sim.robot.arm_lower[:7], self.sim.robot.arm_upper[:7]
        ee0 = self._ee_pose()[:3, 3].copy()
        self._q = np.clip(self._q + 0.05 * a[:7], lo, hi)
        ee = self._ee_pose()[:3, 3]
        if a[7] > 0:  # open: a held can drops back onto the table where it is
            self._held = False
            self._fk_can = np.r_[self._fk_can[:2], self._fk_rest[2]]
            self._width = min(FULL_OPEN, self._width + FK_FINGER_SPEED)
        elif not self._held:
            grasp = grasp_point(self._fk_can)
            between = (
                float(np.hypot(*(ee0[:2] - grasp[:2]))) < FK_HOLD_XY
                and abs(float(ee0[2] - grasp[2])) < FK_HOLD_Z
            )
            if between and self._width > FK_HOLD_WIDTH:
                self._width = max(FK_HOLD_WIDTH, self._width - FK_FINGER_SPEED)
                self._held = self._width <= FK_HOLD_WIDTH
            else:
                self._width = max(0.0, self._width - FK_FINGER_SPEED)
        if self._held:
            self._fk_can = self._fk_can + (ee - ee0)
            self._fk_can[2] = max(self._fk_can[2], self._fk_rest[2])

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = super().step(action)
        if info["surface_contact"]:
            info["reward_parts"] = {
                "distance": 0.0,
                "tilt": 0.0,
                "fingers": 0.0,
                "action": [0.0] * 8,
                "failure": self.surface_reward,
            }
        info["distance"] = _grasp_distance(info["privileged"])
        info["failed"] = bool(info["surface_contact"])
        return obs, reward, terminated, truncated, info


def _grasp_distance(priv: dict[str, Any]) -> float:
    """The grasp point's distance from ``G`` (true; for scoring, m)."""
    return float(np.linalg.norm(np.asarray(priv["ee"]) - grasp_point(priv["can"])))
