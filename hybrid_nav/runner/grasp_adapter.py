"""The Grasp-v0 adapter of the tree's grasp leaf: the grasp controller's observation of the
simulated robot, and its action applied to the arm and gripper."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from hybrid_nav.sim.world import World


def grasp_observation(world: World) -> np.ndarray:
    """What the tree hands a grasp controller each control period: the robot's own sensors
    only (:func:`hybrid_nav.tasks.arm.grasp_observation`: joints, gripper width, finger
    forces). Imported lazily, so building a tree does not import the tasks layer."""
    from hybrid_nav.tasks.arm import grasp_observation as observe

    return observe(world)


def apply_grasp_action(world: World, action: np.ndarray) -> None:
    """Apply a Grasp-v0 action (7 joint deltas x ``JOINT_STEP`` rad from the measured q, and the
    gripper: > 0 open, <= 0 close) without stepping physics."""
    from hybrid_nav.sim.robot import FINGER_CLOSED, FINGER_OPEN
    from hybrid_nav.tasks.arm import JOINT_STEP

    robot = world.robot
    a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
    target = np.clip(robot.arm_q() + JOINT_STEP * a[:7], robot.arm_lower, robot.arm_upper)
    robot.set_arm_targets(target)
    robot.set_gripper(FINGER_OPEN if a[7] > 0 else FINGER_CLOSED)
