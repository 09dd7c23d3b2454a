"""The SARSA dock learner's state coding (seed slides SARSA, spec section C.3 and C.6).

Three variables of the dock observation
(:func:`hybrid_nav.sensing.observations.dock_observation`, the robot's own sensors), binned on
the grids of :class:`~hybrid_nav.neural.configs.sarsa.SarsaConfig`: the gap between the base's
front and the table face (the bumper its own first bin), the direction of the face normal and
the landmark's lateral offset (a landmark out of sight its own
value). A lost face is one of a few "face lost" states by the landmark's bearing. Acting
without exploration the bins have hysteresis (``hysteresis_*``). The state vector is one-hot on
the unique state value, or a normalised Gaussian bump over the bin centres (``gaussian``).
"""

from __future__ import annotations

import numpy as np

from hybrid_nav.neural.configs.sarsa import SarsaConfig


class DockStateCoding:
    """State values and vectors of dock observations (a base of
    :class:`~hybrid_nav.neural.sarsa.SarsaDocking`).

    Args:
        config: the learner's config (its grids, ``lost_gap``, hysteresis margins,
            ``gaussian`` and ``sigma_bins``).
    """

    def __init__(self, config: SarsaConfig) -> None:
        c = self.config = config
        self.gap_edges = np.asarray(c.gap_edges, dtype=float)
        self.normal_edges = np.radians(np.asarray(c.normal_edges_deg, dtype=float))
        self.offset_edges = np.asarray(c.offset_edges, dtype=float)
        self.n_gap = len(self.gap_edges) + 2  # + the bumper bin
        self.n_normal = len(self.normal_edges) + 1
        self.n_offset = len(self.offset_edges) + 1
        # seen landmark: gap x normal x offset; not seen: gap x normal
        self.n_seen = self.n_gap * self.n_normal * self.n_offset
        self.n_unseen = self.n_gap * self.n_normal
        self.lost_edges = np.radians(np.asarray(c.lost_bearing_edges_deg, dtype=float))
        self.n_lost = len(self.lost_edges) + 2  # bearing bins + landmark not seen
        self.n_states = self.n_seen + self.n_unseen + self.n_lost
        self._grid_seen = (
            np.stack(
                np.meshgrid(
                    np.arange(self.n_gap),
                    np.arange(self.n_normal),
                    np.arange(self.n_offset),
                    indexing="ij",
                ),
                axis=-1,
            )
            .reshape(-1, 3)
            .astype(float)
        )
        self._grid_unseen = (
            np.stack(
                np.meshgrid(np.arange(self.n_gap), np.arange(self.n_normal), indexing="ij"), axis=-1
            )
            .reshape(-1, 2)
            .astype(float)
        )

    def lost_bin(self, obs: np.ndarray) -> int | None:
        """Face lost (the gap reads the rays' "no face" value, ``lost_gap``): the landmark
        bearing bin, or the last bin if the landmark is not seen either; None if the face is
        found."""
        if float(obs[0]) < self.config.lost_gap:
            return None
        if float(obs[3]) <= 0.5:
            return self.n_lost - 1
        return int(np.searchsorted(self.lost_edges, float(obs[2])))

    @staticmethod
    def _hold(x: float, edges: np.ndarray, k: int, prev: int | None, margin: float) -> int:
        """Hysteresis: the previous bin ``prev`` stays while ``x`` lies within its edges
        widened by ``margin``; otherwise ``x``'s own bin ``k``."""
        if prev is None or prev == k or margin <= 0.0:
            return k
        lo = edges[prev - 1] - margin if prev > 0 else -np.inf
        hi = edges[prev] + margin if prev < len(edges) else np.inf
        return prev if lo <= x <= hi else k

    def bins(
        self, obs: np.ndarray, prev: tuple[int, int, int | None] | None = None
    ) -> tuple[int, int, int | None]:
        """The discrete state variables of a found face (gap bin, normal bin, offset bin or
        None if the landmark is unseen). With ``prev``, the bins of the previous reading, each
        variable keeps its bin until the reading passes the edge by the hysteresis margin (the
        bumper and "landmark seen" are discrete: no hysteresis across them)."""
        c = self.config
        gap, normal, _, seen, offset, bump = (float(x) for x in obs[:6])
        pg, pn, po = prev if prev is not None else (None, None, None)
        if bump > 0.5:
            g = 0
        else:
            k = int(np.searchsorted(self.gap_edges, gap))
            g = 1 + self._hold(gap, self.gap_edges, k, None if not pg else pg - 1, c.hysteresis_gap)
        n = self._hold(
            normal,
            self.normal_edges,
            int(np.searchsorted(self.normal_edges, normal)),
            pn,
            float(np.radians(c.hysteresis_normal_deg)),
        )
        o = None
        if seen > 0.5:
            o = self._hold(
                offset,
                self.offset_edges,
                int(np.searchsorted(self.offset_edges, offset)),
                po,
                c.hysteresis_offset,
            )
        return g, n, o

    def discretise(
        self, obs: np.ndarray, prev: tuple[int, int, int | None] | None = None
    ) -> tuple[int, tuple[int, int, int | None] | None]:
        """(the unique state value, the bins) of a reading, with hysteresis from the previous
        reading's bins ``prev`` (None: none). The bins are None when the face is lost."""
        lost = self.lost_bin(obs)
        if lost is not None:
            return self.n_seen + self.n_unseen + lost, None
        g, n, o = b = self.bins(obs, prev)
        if o is None:
            return self.n_seen + g * self.n_normal + n, b
        return (g * self.n_normal + n) * self.n_offset + o, b

    def state_index(self, obs: np.ndarray, prev: tuple[int, int, int | None] | None = None) -> int:
        """The unique state value of the one-hot encoding (C.3: "encoded into a unique state
        value"): face found and landmark seen, face found and landmark unseen, face lost
        (hysteresis from ``prev``, see :meth:`discretise`)."""
        return self.discretise(obs, prev)[0]

    def _coordinate(self, x: float, edges: np.ndarray, first: int) -> float:
        """Continuous bin coordinate of ``x``: bin ``k`` spans [k - 0.5, k + 0.5] around its
        centre, linear in ``x`` between edges (outer bins as wide as their neighbour)."""
        e = edges
        lo = e[0] - (e[1] - e[0]) if len(e) > 1 else e[0] - 1.0
        hi = e[-1] + (e[-1] - e[-2]) if len(e) > 1 else e[-1] + 1.0
        xs = np.concatenate([[lo], e, [hi]])
        ks = np.arange(len(xs)) - 0.5 + first
        return float(np.interp(x, xs, ks))

    def activation(self, obs: np.ndarray, idx: int | None = None) -> np.ndarray:
        """State vector s: one-hot (on state ``idx``, default the reading's own without
        hysteresis), or the Gaussian state activation of C.6,
        s_l = exp(-||c_l - x||^2 / (2 sigma^2)) over the bin centres c_l (in bin units),
        normalised so that sum_l s_l = 1 (continuous in the reading: no hysteresis)."""
        s = np.zeros(self.n_states)
        if not self.config.gaussian or self.lost_bin(obs) is not None:
            s[self.state_index(obs) if idx is None else idx] = 1.0  # one-hot (lost: discrete)
            return s
        gap, normal, _, seen, offset, bump = (float(x) for x in obs[:6])
        # the bumper bin (0) is discrete: touching is not "a little closer than 3 cm"
        u_gap = 0.0 if bump > 0.5 else max(1.0, self._coordinate(gap, self.gap_edges, 1))
        u_n = self._coordinate(normal, self.normal_edges, 0)
        two_s2 = 2.0 * self.config.sigma_bins**2
        if seen > 0.5:
            x = np.array([u_gap, u_n, self._coordinate(offset, self.offset_edges, 0)])
            act = np.exp(-np.sum((self._grid_seen - x) ** 2, axis=1) / two_s2)
            if bump > 0.5:
                act[self._grid_seen[:, 0] != 0] = 0.0
            else:
                act[self._grid_seen[:, 0] == 0] = 0.0
            s[: self.n_seen] = act
        else:
            x = np.array([u_gap, u_n])
            act = np.exp(-np.sum((self._grid_unseen - x) ** 2, axis=1) / two_s2)
            if bump > 0.5:
                act[self._grid_unseen[:, 0] != 0] = 0.0
            else:
                act[self._grid_unseen[:, 0] == 0] = 0.0
            s[self.n_seen : self.n_seen + self.n_unseen] = act
        return s / s.sum()
