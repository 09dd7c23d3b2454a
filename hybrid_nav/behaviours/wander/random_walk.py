"""Wander's random walk: random turns from the seeded rng, biased away from side walls."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hybrid_nav.behaviours.base import LibraryBehaviour

if TYPE_CHECKING:
    from hybrid_nav.behaviours.wander.behaviour import Wander


class RandomWalk(LibraryBehaviour):
    """Mixin of :class:`~hybrid_nav.behaviours.wander.Wander`: the random walk."""

    params: Wander.Params
    _omega: float
    _next_turn: float

    def _start_walk(self) -> None:
        self._omega = 0.0
        self._next_turn = self.ctx.time

    def _walk(self, t: float, front: float, b: np.ndarray, d: np.ndarray) -> None:
        """One tick of the random walk: a fresh random turn rate every ``turn_period_s``."""
        ctx, prm = self.ctx, self.params
        if t >= self._next_turn:
            self._omega = float(ctx.rng.uniform(-prm.turn, prm.turn))
            self._next_turn = t + prm.turn_period_s
        # keep off side walls: bias away from the nearer side
        side = (
            float(np.min(d[b >= 45])) if np.any(b >= 45) else 9.0,
            float(np.min(d[b <= -45])) if np.any(b <= -45) else 9.0,
        )
        bias = 0.0
        if min(side) < 0.5 * prm.avoid_distance_m:
            bias = -0.4 if side[0] < side[1] else 0.4
        slow = min(1.0, front / (2.0 * prm.avoid_distance_m))
        ctx.drive(prm.speed * slow, float(np.clip(self._omega + bias, -1, 1)))
