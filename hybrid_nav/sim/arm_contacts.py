"""Ground-truth contacts of the arm with the scene, for scoring and task terminations only
(``Grasp-v0``'s hand-on-the-table failure, the grasp bench's contact figure): never a sensor."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import pybullet as p


def bodies_touched(robot: Any, links: Iterable[int], bodies: Iterable[int]) -> list[int]:
    """The bodies among ``bodies`` that any of the robot's ``links`` touches now (contact
    points of the last physics step)."""
    links = set(links)
    return [
        b
        for b in bodies
        if b >= 0
        and any(
            c[3] in links
            for c in p.getContactPoints(bodyA=robot.body, bodyB=b, physicsClientId=robot.client)
        )
    ]


def arm_links(robot: Any) -> list[int]:
    """The Panda's moving links: link1-7, the hand and the fingers."""
    return [robot.link_index[f"panda_link{i}"] for i in range(1, 8)] + [
        robot.hand_link,
        *robot.finger_links,
    ]
