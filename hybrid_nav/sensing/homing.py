"""The visual homing observation (Homing-v0's, the ``home`` behaviour's and the homing
learner's): the forward camera's picture as colour histograms of vertical strips, the current
picture's and the home snapshot's, and the four discrete motions.

Pure numpy (:mod:`hybrid_nav.perception.histogram`): the task renders, this module names and
encodes.
"""

from __future__ import annotations

import numpy as np

from hybrid_nav.perception.histogram import histogram_size, strip_histograms

FORWARD, LEFT, RIGHT, STOP = 0, 1, 2, 3
ACTION_NAMES = ("forward", "left", "right", "stop")
CAMERA_PX = (160, 120)
"""The forward camera's resolution, seed §IV.A."""
BIN_SIZE = 2
"""Histogram bin size ``b``, seed Table 1."""
STRIPS = 2
"""Vertical strips of the picture with a histogram each (the default of Homing-v0's
``HomingConfig.strips``)."""


def homing_obs_layout(bin_size: int = BIN_SIZE, strips: int = STRIPS) -> list[str]:
    """Names of the observation's entries: current histograms (strip by strip), then the home
    snapshot's. One strip: ``h[r0]`` ...; more: ``h[s0.r0]`` ... (strip s, channel, bin)."""
    bins = histogram_size(bin_size) // 3
    names = [f"{c}{f}" for c in "rgb" for f in range(bins)]
    if strips > 1:
        names = [f"s{k}.{n}" for k in range(strips) for n in names]
    return [f"h[{n}]" for n in names] + [f"home[{n}]" for n in names]


def homing_histograms(rgb: np.ndarray, strips: int = STRIPS) -> np.ndarray:
    """The picture's feature histograms as the task observes them: bin size ``BIN_SIZE``, one
    per vertical strip (:func:`hybrid_nav.perception.histogram.strip_histograms`)."""
    return strip_histograms(rgb, BIN_SIZE, strips)
