"""Ground truth for perception tests: what a camera would see of one body if nothing occluded it.

All the PyBullet calls of the ground truth live here. :func:`only_visible` makes every body of the
world except the chosen ones transparent (alpha 0, which TinyRenderer does not draw and which
drops out of the segmentation mask) for the duration of a ``with`` block and restores the
original colours afterwards, even on error.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import pybullet as p

from hybrid_nav.sim.world import World


def _scene_bodies(world: World) -> list[int]:
    b = world.bodies
    return [b.floor, *world.static_bodies, b.can]


@contextmanager
def only_visible(world: World, keep: Iterable[int]) -> Iterator[None]:
    """Within the block, every scene body except ``keep`` is transparent (the robot untouched)."""
    keep = set(keep)
    c = world.client
    saved: list[tuple[int, int, Any]] = []
    try:
        for body in _scene_bodies(world):
            if body in keep or body < 0:
                continue
            for shape in p.getVisualShapeData(body, physicsClientId=c):
                link, rgba = shape[1], shape[7]
                saved.append((body, link, rgba))
                p.changeVisualShape(
                    body, link, rgbaColor=[rgba[0], rgba[1], rgba[2], 0.0], physicsClientId=c
                )
        yield
    finally:
        for body, link, rgba in saved:
            p.changeVisualShape(body, link, rgbaColor=list(rgba), physicsClientId=c)


def unoccluded_segmentation(world: World, camera: Any, body: int) -> np.ndarray:
    """Segmentation (body ids) of ``camera`` with every scene body but ``body`` hidden.

    ``camera`` is an :class:`~hybrid_nav.sim.camera.OmniCamera` or
    :class:`~hybrid_nav.sim.camera.ForwardCamera`.
    """
    with only_visible(world, [body]):
        frame = camera.render(segmentation=True)
    assert frame.segmentation is not None
    return frame.segmentation
