"""Geometry helpers of the behaviours: angle wrapping, turn commands, the bumper escape and the
bumper's front-contact test."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hybrid_nav.readings import BumperContact


def bump_escape(
    contacts: Sequence[BumperContact], open_side: float, speed: float = 0.3, turn: float = 0.8
) -> tuple[float, float]:
    """Normalised (v, omega) that moves the base off what its bumper touches.

    ``contacts`` are :class:`~hybrid_nav.readings.BumperContact` (robot frame: point, and
    the unit push on the base, pointing away from what touches it); their force-weighted mean
    gives one point ``p`` and push ``n``. The touched point moves at ``(v - omega p_y,
    omega p_x)``; it leaves the contact when that has a positive component along ``n``, so
    ``v`` takes the sign of ``n_x`` (backs off a hit in front, drives on from a hit behind)
    and ``omega`` the sign of ``p_x n_y - p_y n_x`` (the turn that lifts the corner off). A
    hit square in front or behind (no turn helps) turns to ``open_side`` (+1 left, -1 right).
    """
    w = np.array([max(c.force, 1e-3) for c in contacts])
    pts = np.array([c.point for c in contacts])
    nrm = np.array([c.normal for c in contacts])
    px, py = (w[:, None] * pts).sum(axis=0) / w.sum()
    nx, ny = (w[:, None] * nrm).sum(axis=0) / w.sum()
    v = speed if nx > 0.3 else -speed
    lever = px * ny - py * nx
    omega = math.copysign(turn, lever) if abs(lever) > 0.05 else turn * open_side
    return v, omega


def wrap_angle(a: float) -> float:
    """``a`` (rad) wrapped into [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def heading_turn(err: float) -> float:
    """Normalised turn command towards a heading error (rad), with a floor against stalling."""
    omega = float(np.clip(1.2 * err, -0.5, 0.5))
    return math.copysign(max(abs(omega), 0.06), err)


def front_contact(
    contacts: Sequence[BumperContact],
    half_length: float,
    tol: float = 0.03,
    max_angle_deg: float = 30.0,
) -> bool:
    """Whether any bumper contact is on the base's front face, pushed back roughly square
    (the contact point within ``tol`` of the front edge, the push within ``max_angle_deg`` of
    straight back)."""
    cos_max = math.cos(math.radians(max_angle_deg))
    for c in contacts:
        if c.point[0] >= half_length - tol and -c.normal[0] >= cos_max:
            return True
    return False
