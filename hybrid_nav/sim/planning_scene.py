"""The planning scene (as MoveIt keeps one): what the arm's planner believes is around it.

A :class:`PlanningScene` is a PyBullet client of its own holding a copy of the robot (the same
URDF, base at the origin), the floor the robot stands on, and the objects perception reported
(:class:`~hybrid_nav.perception.tabletop.TabletopScene`: the table top, the can, obstacles),
each placed from the arm base frame. :class:`~hybrid_nav.sim.collision.ArmCollisionChecker`
runs on it exactly as on the real world (it needs ``robot``, ``client``, ``bodies.floor``,
``bodies.can`` and ``static_bodies``), so a planner that plans here knows only what the robot's
camera saw: nothing of the simulator's true scene.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet as p

from hybrid_nav.sim.assets import GEOMETRY, RobotGeometry
from hybrid_nav.sim.camera import pose_matrix
from hybrid_nav.sim.collision import ArmCollisionChecker
from hybrid_nav.sim.robot import Robot

_PARK = (0.0, 0.0, -40.0)


@dataclass
class _Bodies:
    floor: int = -1
    can: int = -1
    objects: list[int] = field(default_factory=list)


class PlanningScene:
    """A collision world for the planner, rebuilt from each perception (see the module doc)."""

    def __init__(
        self,
        geometry: RobotGeometry = GEOMETRY,
        can_radius: float = 0.03,
        can_height: float = 0.12,
        margin: float = 0.004,
    ) -> None:
        self.client = p.connect(p.DIRECT)
        c = self.client
        self.robot = Robot(c, geometry)
        self.bodies = _Bodies()
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[20, 20, 0.05], physicsClientId=c)
        self.bodies.floor = p.createMultiBody(
            0.0, col, -1, basePosition=[0, 0, -0.05], physicsClientId=c
        )
        col = p.createCollisionShape(
            p.GEOM_CYLINDER, radius=can_radius, height=can_height, physicsClientId=c
        )
        self.bodies.can = p.createMultiBody(0.0, col, -1, basePosition=_PARK, physicsClientId=c)
        bp, bq = self.robot.arm_base_pose()
        self._T_wb = pose_matrix(bp, bq)
        # perceived shapes are already grown by the pixel footprint, so the clearance asked of
        # them is smaller than the true-scene checker's 1 cm
        self.checker = ArmCollisionChecker(self, margin=margin)

    @property
    def static_bodies(self) -> list[int]:
        return list(self.bodies.objects)

    def _to_world(self, p_base: np.ndarray) -> list[float]:
        return (self._T_wb[:3, :3] @ np.asarray(p_base, dtype=float) + self._T_wb[:3, 3]).tolist()

    def _yaw_quat(self, yaw: float) -> list[float]:
        base_yaw = float(np.arctan2(self._T_wb[1, 0], self._T_wb[0, 0]))
        return list(p.getQuaternionFromEuler([0.0, 0.0, base_yaw + yaw]))

    def update(self, scene: Any) -> None:
        """Replace the scene's objects with those of a perceived ``TabletopScene``."""
        c = self.client
        for b in self.bodies.objects:
            p.removeBody(b, physicsClientId=c)
        self.bodies.objects = []
        # one body per perceived object: its covering boxes as one compound shape (far fewer
        # bodies for the checker to query than one per box)
        groups: dict[int, list[Any]] = {}
        singles = [scene.table] if scene.table is not None else []
        for box in scene.obstacles:
            if box.shape == "box" and box.group >= 0:
                groups.setdefault(box.group, []).append(box)
            else:
                singles.append(box)
        for box in singles:
            half = [max(float(s) / 2, 0.005) for s in box.size]
            if box.shape == "cylinder":
                col = p.createCollisionShape(
                    p.GEOM_CYLINDER, radius=half[0], height=2 * half[2], physicsClientId=c
                )
            else:
                col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
            self.bodies.objects.append(
                p.createMultiBody(
                    0.0,
                    col,
                    -1,
                    basePosition=self._to_world(box.centre),
                    baseOrientation=self._yaw_quat(box.yaw),
                    physicsClientId=c,
                )
            )
        for members in groups.values():
            ref = np.mean([b.centre for b in members], axis=0)
            col = p.createCollisionShapeArray(
                [p.GEOM_BOX] * len(members),
                halfExtents=[[max(float(s) / 2, 0.005) for s in b.size] for b in members],
                collisionFramePositions=[(b.centre - ref).tolist() for b in members],
                physicsClientId=c,
            )
            self.bodies.objects.append(
                p.createMultiBody(
                    0.0,
                    col,
                    -1,
                    basePosition=self._to_world(ref),
                    baseOrientation=self._yaw_quat(0.0),
                    physicsClientId=c,
                )
            )
        pos = self._to_world(scene.can) if scene.can is not None else list(_PARK)
        p.resetBasePositionAndOrientation(self.bodies.can, pos, [0, 0, 0, 1], physicsClientId=c)
        self.checker.sync()

    def within_view(
        self, planes: list[tuple[np.ndarray, np.ndarray]], margin: float = 0.02, ahead: float = 0.05
    ) -> Any:
        """``() -> bool``: whether the hand of the scene's robot (as the checker last set it:
        the origins of its hand and grasp target) is at least ``margin`` on the seen side of
        every plane ``(c, n)`` (arm base frame; see
        :func:`~hybrid_nav.sensing.grasp.view_planes`), where it is more than ``ahead``
        in front of the camera (nearer, over the robot's own front, the arm comes and goes)."""
        r = self.robot
        T_bw = np.linalg.inv(self._T_wb)
        links = [r.hand_link, r.grasp_link]
        cs = np.array([c for c, _ in planes], dtype=float)
        ns = np.array([n for _, n in planes], dtype=float)

        R_bw, t_bw = T_bw[:3, :3], T_bw[:3, 3]
        # plane test n . (p - c) > -margin for every plane and link at once: n . p > n . c - m
        nc = np.einsum("ij,ij->i", ns, cs) - margin
        x_ahead = cs[0][0] + ahead

        def seen() -> bool:
            states = p.getLinkStates(
                r.body, links, computeForwardKinematics=True, physicsClientId=r.client
            )
            pb = np.array([st[4] for st in states]) @ R_bw.T + t_bw  # link frames, base frame
            out = (pb @ ns.T > nc).any(axis=1) & (pb[:, 0] > x_ahead)
            return not bool(out.any())

        return seen

    def close(self) -> None:
        try:
            p.disconnect(self.client)
        except p.error:
            pass
