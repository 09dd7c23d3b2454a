"""Learning curves: panels of series over episodes (or steps), smoothed by a moving average.

The bench scripts draw their learning curves through :func:`write_curves`: a figure of
:class:`Panel` s stacked over one shared x axis, each holding :class:`Series` (training success
and held-out evaluations, steps per episode, return), written as a PNG atomically.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hybrid_nav.fileio import save_figure_png

__all__ = ["Panel", "Series", "moving_average", "write_curves"]


@dataclass(frozen=True)
class Series:
    """One line of a panel.

    Attributes:
        label: its legend entry (empty: none); with ``window > 1`` `` (mean of K)`` is added
            (``mean of K`` for an empty label).
        x: x values (episode numbers, env steps).
        y: y values, one per x.
        window: moving-average window (1: the values as they are).
        style: a matplotlib format (``"-"``, ``"o-"``, ``"."``, ...).
        colour: a matplotlib colour (None: the next of the cycle).
        raw: also draw the unsmoothed values, faint.
    """

    label: str
    x: Sequence[float]
    y: Sequence[float]
    window: int = 1
    style: str = "-"
    colour: str | None = None
    raw: bool = False


@dataclass(frozen=True)
class Panel:
    """One axis of the figure.

    Attributes:
        ylabel: the y axis label.
        series: its lines.
        ylim: y limits (None: automatic).
        log: a logarithmic y axis.
        legend: the legend's place (None: no legend).
    """

    ylabel: str
    series: Sequence[Series]
    ylim: tuple[float, float] | None = None
    log: bool = False
    legend: str | None = "best"


def moving_average(
    x: Sequence[float], y: Sequence[float], window: int
) -> tuple[np.ndarray, np.ndarray, int]:
    """The mean of each ``window`` consecutive values of ``y`` (fewer when there are fewer),
    placed at the last x of each window. Returns ``(x, mean, k)`` with ``k`` the window used."""
    xs, ys = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    k = max(1, min(int(window), len(ys)))
    if len(ys) == 0:
        return xs, ys, k
    return xs[k - 1 :], np.convolve(ys, np.ones(k) / k, "valid"), k


def write_curves(
    path: str | Path,
    panels: Sequence[Panel],
    title: str = "",
    xlabel: str = "training episode",
    figsize: tuple[float, float] = (7.0, 5.0),
) -> Path:
    """Draw ``panels`` (top to bottom, x shared) and write the PNG to ``path`` atomically.

    Args:
        path: the PNG file.
        panels: the axes, top first.
        title: above the first panel.
        xlabel: below the last panel.
        figsize: inches.

    Returns:
        ``path``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(panels), 1, figsize=figsize, sharex=True, squeeze=False)
    for ax, panel in zip(axes[:, 0], panels, strict=True):
        for s in panel.series:
            if s.raw:
                ax.plot(s.x, s.y, color="0.8", lw=0.6)
            xs, ys, k = moving_average(s.x, s.y, s.window)
            label = s.label
            if s.window > 1:
                label = f"{s.label} (mean of {k})" if s.label else f"mean of {k}"
            kwargs = {"color": s.colour} if s.colour is not None else {}
            ax.plot(xs, ys, s.style, label=label, ms=3, **kwargs)
        if panel.log:
            ax.set_yscale("log")
        if panel.ylim is not None:
            ax.set_ylim(*panel.ylim)
        ax.set_ylabel(panel.ylabel)
        if panel.legend is not None and any(s.label for s in panel.series):
            ax.legend(loc=panel.legend, fontsize=8)
    if title:
        axes[0, 0].set_title(title, fontsize=10)
    axes[-1, 0].set_xlabel(xlabel)
    fig.tight_layout()
    save_figure_png(fig, path)
    return Path(path)
