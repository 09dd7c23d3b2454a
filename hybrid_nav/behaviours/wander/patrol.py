"""Wander's patrol: straight legs across the open floor, and along a wall met on the way.

A wall met is kept on the right at ``follow_distance_m`` (the side rays) for up to
``follow_max_s`` before a leg of ``break_off_s`` across the room. The landmark is seen from a
wedge in front of the table that always reaches some wall, so a patrol along the walls crosses
it; a random walk may circle elsewhere for minutes.
"""

from __future__ import annotations

import numpy as np

from hybrid_nav.behaviours.base import LibraryBehaviour


class WallPatrol(LibraryBehaviour):
    """Mixin of :class:`~hybrid_nav.behaviours.wander.Wander`: following walls."""

    def _start_patrol(self) -> None:
        self._follow_since: float | None = None
        self._break_until = -1.0

    def _patrolling(self, t: float) -> bool:
        """Whether the patrol follows walls now (not on a break-off leg)."""
        return self.params.follow_walls and t >= self._break_until

    def _follow_wall(self, t: float, front: float, side_r: float, patrol: bool) -> bool:
        """One tick of following the wall on the right; False when there is none to follow
        (or it was followed long enough: a break-off leg starts, with a fresh random turn)."""
        ctx, prm = self.ctx, self.params
        if patrol and side_r < 1.5 * prm.follow_distance_m:
            if self._follow_since is None:
                self._follow_since = t
            if t - self._follow_since <= prm.follow_max_s:
                slow = min(1.0, front / (2.0 * prm.avoid_distance_m))
                # > 0: too close, turn left; towards the wall only gently (a sharp turn
                # towards a small obstacle on the right would circle round it)
                err = prm.follow_distance_m - side_r
                ctx.drive(prm.speed * slow, float(np.clip(1.5 * err, -0.15, 0.5)))
                return True
            # followed long enough (perhaps round an obstacle): a leg across the room
            self._follow_since = None
            self._break_until = t + prm.break_off_s
            self._omega = float(ctx.rng.uniform(0.0, prm.turn))
            self._next_turn = t + prm.break_off_s
        elif patrol:
            self._follow_since = None
        return False
