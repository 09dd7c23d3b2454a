"""Wander's search hand-over: let a searching approach controller look for a lost landmark.

When the approach controller has just lost the landmark and can search for it
(``Controller.searching``: the scripted one heads round to where it was seen from), wandering
hands it the wheel until it gives up, or until it stalls (the wheel odometry moved less than
``search_stall_m`` in ``search_stall_s``).
"""

from __future__ import annotations

import math

import numpy as np

from hybrid_nav.behaviours.base import LibraryBehaviour


class ControllerSearch(LibraryBehaviour):
    """Mixin of :class:`~hybrid_nav.behaviours.wander.Wander`: the controller's search."""

    def _start_search(self) -> None:
        """Take the approach controller as the searcher when it is searching now."""
        self._searcher = None
        self._search_watch: tuple[float, float, float] | None = None
        if self.params.search:
            ctrl = self.ctx.controller("approach")
            if getattr(ctrl, "searching", False):
                self._searcher = ctrl

    def _search(self, p, t: float) -> bool:  # noqa: ANN001 - a NavPercept
        """One tick of the controller's search; False when it is not searching (or stalled)."""
        if self._searcher is not None and self._searcher.searching and self._search_moving(t):
            ctx = self.ctx
            a = np.asarray(self._searcher.act(ctx.approach_obs(p)), dtype=float)
            ctx.drive(float(a[0]), float(a[1]))
            return True
        return False

    def _search_moving(self, t: float) -> bool:
        """Whether the approach controller's search still gets somewhere: False (and the
        wheel taken back for this spell) once the wheel odometry moved less than
        ``search_stall_m`` in ``search_stall_s`` (creeping against something towards a
        waypoint behind it, or sitting at its waypoint facing a landmark it cannot see)."""
        prm = self.params
        x, y, _ = self.ctx.odometry()
        if self._search_watch is None:
            self._search_watch = (t, x, y)
            return True
        t0, x0, y0 = self._search_watch
        if t - t0 < prm.search_stall_s:
            return True
        if math.hypot(x - x0, y - y0) < prm.search_stall_m:
            self.ctx.count("search_stalled")
            self._searcher = None
            return False
        self._search_watch = (t, x, y)
        return True
