"""Seed 004's (Timmers 2018) grasp task on the honest ``hybrid_nav/Grasp-v0``:
``hybrid_nav/ThesisGrasp-v0``.

The same env as Grasp-v0 (the observation is :data:`hybrid_nav.tasks.spec.GRASP_LAYOUT`: the
robot's joints, gripper width and finger forces, the end effector by forward kinematics, the can
as the wrist camera perceived it), with the thesis's settings (spec D2.8, D2.10):

* 250 steps of 50 ms;
* reward (4.4): ``r = -c1 dist(EEF, can) + sgn(dist) c2 theta_fingers - c3 sum_i a_i^2``, c1 = 1,
  c2 = 0.5, c3 = 0.2, sgn = -1 beyond 5 cm and +1 within; the distance is to the can's centre
  (ground truth: rewards may use it, the actor never sees it); ``theta_fingers`` is the
  gripper's closure, ``1 - width / 0.08`` in [0, 1] (the thesis's finger angle over its 60 degree
  range; [U] raw or normalised -> [D] normalised);
* the hand or a finger touching the table or the floor fails the trial with -1 (D2.10);
* success: the can lifted 5 cm and held 1 s (the tree's; ``success="touch"``: every finger pad
  touching, the thesis's).

``info["reward_parts"]`` gives the terms so that a learner with several networks can give each
its own reward (D2.9).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hybrid_nav.tasks.arm import GraspEnv, register_grasp_reward
from hybrid_nav.tasks.spec import GRASP_LAYOUT

C1, C2, C3 = 1.0, 0.5, 0.2
NEAR = 0.05
"""sgn(dist) turns positive within 5 cm."""
FULL_OPEN = 0.08
_WIDTH = GRASP_LAYOUT.index("gripper.width_m")


def thesis_grasp_reward(obs: np.ndarray, action: np.ndarray, info: dict) -> float:
    """Reward (4.4); writes its terms into ``info["reward_parts"]``."""
    g = info["privileged"]
    d = float(np.linalg.norm(np.asarray(g["ee"]) - np.asarray(g["can"])))
    closure = float(np.clip(1.0 - float(obs[_WIDTH]) / FULL_OPEN, 0.0, 1.0))
    sgn = 1.0 if d <= NEAR else -1.0
    costs = C3 * np.square(np.asarray(action, dtype=float))
    parts = {"distance": -C1 * d, "fingers": sgn * C2 * closure, "action": costs.tolist(),
             "failure": 0.0}
    info["reward_parts"] = parts
    return parts["distance"] + parts["fingers"] - float(costs.sum())


register_grasp_reward("thesis_4_4", thesis_grasp_reward)


class ThesisGraspEnv(GraspEnv):
    """``hybrid_nav/ThesisGrasp-v0``: Grasp-v0 with the thesis's steps, reward and failure."""

    def __init__(self, max_steps: int = 250, success: str = "lift", **kwargs: Any) -> None:
        kwargs.setdefault("reward", "thesis_4_4")
        kwargs.setdefault("fail_on_surface", True)
        super().__init__(max_steps=max_steps, success=success, **kwargs)
