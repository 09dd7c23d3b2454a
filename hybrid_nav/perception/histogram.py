"""Colour histograms of a camera image, the raw material of seed 002's homing features.

Pure NumPy. :func:`colour_histogram` bins each RGB channel of an 8-bit image with bins of
``bin_size`` grey levels and returns the three histograms side by side, as fractions of the
image's pixels (so images of any size compare). With bin size 2 (seed 002, Table 1 ``b``) that is
3 x 128 = 384 numbers (docs/learning-spec.md F.2 [D]).
"""

from __future__ import annotations

import numpy as np


def histogram_size(bin_size: int = 2) -> int:
    """Length of :func:`colour_histogram`'s vector: 3 channels x ``256 / bin_size`` bins."""
    if bin_size < 1 or 256 % bin_size:
        raise ValueError(f"bin_size {bin_size}: expected a divisor of 256")
    return 3 * (256 // bin_size)


def colour_histogram(rgb: np.ndarray, bin_size: int = 2) -> np.ndarray:
    """h_f(s(c)) of seed 002 eq. (1): per-channel histograms of ``rgb`` (HxWx3 uint8), bins of
    ``bin_size`` levels, each channel's bins summing to 1; channels R, G, B concatenated."""
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[2] < 3:
        raise ValueError(f"expected an HxWx3 image, got shape {img.shape}")
    bins = 256 // bin_size
    n = img.shape[0] * img.shape[1]
    out = np.empty(3 * bins, dtype=np.float64)
    for c in range(3):
        idx = img[:, :, c].astype(np.int64).ravel() // bin_size
        out[c * bins : (c + 1) * bins] = np.bincount(idx, minlength=bins)[:bins] / max(n, 1)
    return out


def strip_histograms(rgb: np.ndarray, bin_size: int = 2, strips: int = 1) -> np.ndarray:
    """:func:`colour_histogram` of each of ``strips`` equal vertical strips of ``rgb``, left to
    right, concatenated (``strips`` x :func:`histogram_size`). ``strips=1`` is the whole image
    (seed 002's feature); more strips keep where in the picture a colour is, coarsely."""
    img = np.asarray(rgb)
    if strips < 1 or img.ndim < 2 or img.shape[1] < strips:
        raise ValueError(f"strips {strips}: expected 1 to the image width")
    edges = np.linspace(0, img.shape[1], strips + 1).round().astype(int)
    return np.concatenate(
        [
            colour_histogram(img[:, a:b], bin_size)
            for a, b in zip(edges[:-1], edges[1:], strict=True)
        ]
    )
