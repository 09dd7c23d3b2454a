"""Where the base's range rays start: on the outline of the base (robot frame)."""

from __future__ import annotations

import numpy as np

from hybrid_nav.sensing.geometry import GEOMETRY

_ORIGINS: dict[tuple[float, ...], np.ndarray] = {}


def ray_origins(bearings_deg: np.ndarray) -> np.ndarray:
    """Where each range ray starts in the robot frame: on the base's outline (N x 2, m).

    Args:
        bearings_deg: the rays' bearings (degrees, robot frame: 0 ahead, positive left).
    """
    key = tuple(np.round(np.asarray(bearings_deg, float), 3))
    if key not in _ORIGINS:
        hx, hy = GEOMETRY.base_length / 2, GEOMETRY.base_width / 2
        r = np.radians(bearings_deg)
        c, s = np.abs(np.cos(r)), np.abs(np.sin(r))
        edge = np.minimum(hx / np.maximum(c, 1e-6), hy / np.maximum(s, 1e-6))
        _ORIGINS[key] = np.stack([edge * np.cos(r), edge * np.sin(r)], axis=1)
    return _ORIGINS[key]
