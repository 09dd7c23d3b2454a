"""Seed 004's (Timmers 2018) position task on the docked Panda: ``hybrid_nav/ThesisReach-v0``.

The thesis's Mico becomes the Panda's first six joints (spec D2.1); joint 7 turns the hand
about the axis through the grasp point, so it moves nothing a position task scores and is held
at its start value. Everything else follows spec D2.2-D2.10:

* Start: the fixed pose :data:`~hybrid_nav.tasks.arm.ARM_READY` (D2.10: "start pose is fixed").
* Start (reset ``options={"start": ...}``): ``"fixed"`` (the default); ``"random"``, in the
  FK mode only, :data:`ARM_READY` plus U(-:data:`START_SPREAD`, +:data:`START_SPREAD`) rad on
  each of the six joints (resampled until the grasp point is clear of the table): the
  pre-training's "sample joint configurations" ([D]).
* Goal (reset ``options={"goals": ...}``, default ``"random"``): ``"fixed"`` is
  :data:`FIXED_GOAL`; ``"random"`` is uniform in the 20 x 20 cm square :data:`GOAL_SQUARE` at the
  fixed height :data:`GOAL_HEIGHT` (Table 5.5). Arm base frame, 11 cm above the table top.
  ``"near"`` is :data:`NEAR_GOAL`, close to the arm's base: reaching it folds the elbow
  (joint 4) towards its limit, the pain ablation's goal ([D]).
* Action: Box(-1, 1, (6,)), one joint velocity per joint, 1 unit = 1 rad/s ([D], D2.3), held for
  one step of 50 ms (D2.8): the position servo's target is ``q + a * 0.05 s``.
* Observation (the robot's own sensors only, :data:`OBS_LAYOUT`): joint positions / 2 pi (D2.2),
  the end effector from the forward kinematics of the measured joints (Pinocchio, the robot's
  model of itself, not the simulator's link state), the goal, goal minus end effector ([D], the
  difference the actor would otherwise have to learn), and the lecture's joint pain per joint
  (seed 000, spec D1.2 [D]): ``pain_j = exp(kappa (|q_j - mid_j| / half_j - 1))``, kappa = 10,
  about 0 mid-range and 1 at the limit.
* Reward (4.3): ``r = -c1 * dist(EEF, goal) - c2 * sum_i a_i^2`` with c1 = 1, c2 = 0.2; the end
  effector (hand or fingers) touching the table or the floor fails the trial: -1 on that step and
  the episode terminates (D2.10). ``info["reward_parts"]`` gives the terms (distance, the
  per-actuator action costs, failure), so a learner with several networks can give each its own
  reward (D2.9).
* Episodes: 250 steps (12.5 s, D2.8), not ended on success ([D]: the test scores where the arm
  stays). ``info["is_success"]``: within :data:`TOLERANCE` of the goal now; ``info["distance"]``
  (true, for scoring), ``info["limit_hits"]`` (joints whose pain is at least
  :data:`PAIN_AT_LIMIT`).
* Physics-free forward-kinematics mode (D2.8 pre-training): :meth:`ThesisReachEnv.use_physics`
  ``(False)`` integrates ``q <- clip(q + a * 0.05)`` and takes the end effector from the FK, with
  no PyBullet step (no dynamics, no collisions); the table is "touched" when the grasp point
  comes within :data:`TABLE_CLEARANCE` of the table top.

The training world uses the planar base (``RobotSpec.base``: "for training"): the diff-drive
base slides about 5 cm on its wheels under a swinging arm, which would move the goal; the Mico
in the thesis stands on a fixed mount.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hybrid_nav.planning.kinematics import ArmKinematics, ArmSpec
from hybrid_nav.scenario import WorldSpec
from hybrid_nav.sim.arm_contacts import bodies_touched
from hybrid_nav.tasks.arm import ARM_READY, CONTROL_HZ, REACH_CAN_OFFSET, DockedArm
from hybrid_nav.tasks.rendering import ArmRenderMixin

N_JOINTS = 6
DT = 1.0 / CONTROL_HZ
"""50 ms per step (D2.8)."""
MAX_STEPS = 250
GOAL_HEIGHT = 0.25
"""Arm base frame z of the goals (m): 11 cm above the table top (z = 0.14)."""
GOAL_SQUARE = (np.array([0.35, -0.10]), np.array([0.55, 0.10]))
"""x, y bounds of the random goals: a 20 x 20 cm square (Table 5.5)."""
FIXED_GOAL = np.array([0.50, 0.08, GOAL_HEIGHT])
NEAR_GOAL = np.array([0.12, 0.0, GOAL_HEIGHT])
START_SPREAD = 0.3
TOLERANCE = 0.02
"""Success radius (m): the issue's 2 cm (the thesis's position success is 4 cm, D2.10)."""
C1, C2 = 1.0, 0.2
"""Constants of reward (4.3)."""
FAIL_REWARD = -1.0
PAIN_KAPPA = 10.0
PAIN_AT_LIMIT = 0.8
"""Pain at or above this counts as "at the limit" (within 2.2 % of the half range)."""
TABLE_TOP_Z = 0.14
TABLE_CLEARANCE = 0.02
"""FK mode: the fingertips reach about 1 cm below the grasp point; 2 cm above the top fails."""
_LINKS = ("panda_hand", "panda_leftfinger", "panda_rightfinger")

OBS_LAYOUT: list[str] = (
    [f"q{j + 1}/2pi" for j in range(N_JOINTS)]
    + [f"ee_{a}" for a in "xyz"]
    + [f"goal_{a}" for a in "xyz"]
    + [f"goal_minus_ee_{a}" for a in "xyz"]
    + [f"pain{j + 1}" for j in range(N_JOINTS)]
)
PAIN_SLICE = slice(OBS_LAYOUT.index("pain1"), OBS_LAYOUT.index("pain1") + N_JOINTS)


@lru_cache(maxsize=2)
def kinematics(urdf_path: str) -> ArmKinematics:
    return ArmKinematics(ArmSpec(urdf_path), n_seed_cache=0)


def joint_pain(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray, kappa: float = PAIN_KAPPA
) -> np.ndarray:
    """Seed 000's exponential joint pain (spec D1.2 [D]):
    ``exp(kappa (|q - mid| / half - 1))``, clipped to [0, 1]."""
    mid, half = 0.5 * (lower + upper), 0.5 * (upper - lower)
    return np.clip(np.exp(kappa * (np.abs(q - mid) / half - 1.0)), 0.0, 1.0)


def reach_reward(dist: float, action: np.ndarray, failed: bool) -> tuple[float, dict]:
    """Reward (4.3) ``-c1 d - c2 sum a_i^2`` plus -1 on a failure, and its parts."""
    costs = C2 * np.square(np.asarray(action, dtype=float))
    parts = {
        "distance": -C1 * dist,
        "action": costs.tolist(),
        "failure": FAIL_REWARD if failed else 0.0,
    }
    return parts["distance"] - float(costs.sum()) + parts["failure"], parts


class ThesisReachEnv(ArmRenderMixin, gym.Env):
    """``hybrid_nav/ThesisReach-v0``: see the module docstring."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": CONTROL_HZ}
    obs_layout = OBS_LAYOUT

    def __init__(
        self,
        max_steps: int = MAX_STEPS,
        world_spec: WorldSpec | None = None,
        goals: str = "random",
        render_mode: str | None = None,
        render_camera: str = "scene",
        render_size: tuple[int, int] | None = None,
    ) -> None:
        self._init_render(render_mode, render_camera, render_size)
        if goals not in ("random", "fixed", "near"):
            raise ValueError(f"goals must be 'random', 'fixed' or 'near', not {goals!r}")
        spec = world_spec or WorldSpec.model_validate({"robot": {"base": "planar"}})
        self.sim = DockedArm(spec)
        self.max_steps = int(max_steps)
        self.goals = goals
        r = self.sim.robot
        self.kin = kinematics(r.urdf_path)
        self.lower, self.upper = r.arm_lower[:N_JOINTS], r.arm_upper[:N_JOINTS]
        self.observation_space = spaces.Box(-10.0, 10.0, (len(OBS_LAYOUT),), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (N_JOINTS,), np.float32)
        self.physics = True
        self.q = ARM_READY.copy()
        self.goal = FIXED_GOAL.copy()
        self._steps = 0
        w = self.sim.world
        self._touch_bodies = [w.bodies.table, w.bodies.floor]
        self._touch_links = [r.link_index[n] for n in _LINKS]

    @property
    def world(self) -> Any:
        return self.sim.world

    def use_physics(self, physics: bool) -> None:
        """``False``: the physics-free forward-kinematics mode of the pre-training (D2.8)."""
        self.physics = bool(physics)

    # -- sensing
    def _measure(self) -> np.ndarray:
        if self.physics:
            self.q = self.sim.robot.arm_q()
        return self.q

    def _obs(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ee = self.kin.fk(q)[:3, 3]  # the robot's model of itself on its joint encoders
        qj = q[:N_JOINTS]
        obs = np.concatenate(
            [
                qj / (2 * math.pi),
                ee,
                self.goal,
                self.goal - ee,
                joint_pain(qj, self.lower, self.upper),
            ]
        )
        return obs.astype(np.float32), ee

    def _true_ee(self, ee_fk: np.ndarray) -> np.ndarray:
        """Ground truth for the reward and the score (the simulator's link), FK without it."""
        return self.sim.ee_position() if self.physics else ee_fk

    def _touching(self, ee: np.ndarray) -> bool:
        if not self.physics:
            return bool(ee[2] < TABLE_TOP_Z + TABLE_CLEARANCE)
        return bool(bodies_touched(self.sim.robot, self._touch_links, self._touch_bodies))

    # -- gym
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        goals = (options or {}).get("goals", self.goals)
        if goals in ("fixed", "near"):
            self.goal = (FIXED_GOAL if goals == "fixed" else NEAR_GOAL).copy()
        else:
            lo, hi = GOAL_SQUARE
            self.goal = np.r_[self.np_random.uniform(lo, hi), GOAL_HEIGHT]
        if self.physics:
            self.sim.reset(ARM_READY, REACH_CAN_OFFSET)
        self.q = ARM_READY.copy()
        if not self.physics and (options or {}).get("start") == "random":
            for _ in range(100):
                q = ARM_READY.copy()
                q[:N_JOINTS] = np.clip(
                    q[:N_JOINTS] + self.np_random.uniform(-START_SPREAD, START_SPREAD, N_JOINTS),
                    self.lower,
                    self.upper,
                )
                if self.kin.fk(q)[2, 3] > TABLE_TOP_Z + 2 * TABLE_CLEARANCE:
                    self.q = q
                    break
        self._steps = 0
        obs, ee = self._obs(self._measure())
        d = float(np.linalg.norm(self._true_ee(ee) - self.goal))
        return obs, {"is_success": d < TOLERANCE, "distance": d, "limit_hits": 0}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        a = np.clip(np.asarray(action, dtype=float).reshape(N_JOINTS), -1.0, 1.0)
        if self.physics:
            self.sim.apply(np.r_[a, 0.0])  # target q + 0.05 rad x a: a rad/s for 50 ms
        else:
            self.q = self.q.copy()
            self.q[:N_JOINTS] = np.clip(self.q[:N_JOINTS] + a * DT, self.lower, self.upper)
        self._steps += 1
        obs, ee_fk = self._obs(self._measure())
        ee = self._true_ee(ee_fk)
        d = float(np.linalg.norm(ee - self.goal))
        failed = self._touching(ee)
        reward, parts = reach_reward(d, a, failed)
        hits = int(np.sum(obs[PAIN_SLICE] >= PAIN_AT_LIMIT))
        info = {
            "is_success": bool(d < TOLERANCE and not failed),
            "distance": d,
            "limit_hits": hits,
            "failed": failed,
            "reward_parts": parts,
        }
        truncated = self._steps >= self.max_steps and not failed
        return obs, float(reward), bool(failed), bool(truncated), info

    def close(self) -> None:
        self.sim.close()
