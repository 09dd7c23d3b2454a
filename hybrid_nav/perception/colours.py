"""Named landmark colours and their HSV targets (OpenCV conventions).

OpenCV's 8-bit HSV uses hue in ``0..180`` (degrees / 2) and saturation / value in ``0..255``.
"""

from __future__ import annotations

import colorsys
from collections.abc import Sequence

NAMED_COLOURS: dict[str, tuple[float, float, float]] = {
    "red": (0.9, 0.1, 0.1),
    "green": (0.1, 0.9, 0.1),
    "blue": (0.1, 0.1, 0.9),
    "yellow": (0.9, 0.9, 0.1),
    "magenta": (0.9, 0.1, 0.9),
    "cyan": (0.1, 0.9, 0.9),
}


def _error_message(spec: object) -> str:
    names = ", ".join(NAMED_COLOURS)
    return f"unknown colour {spec!r}; expected one of {names} or [r, g, b] in 0..1"


def rgb_to_hsv_target(rgb: Sequence[float]) -> tuple[float, float, float]:
    """Convert an ``rgb`` colour in ``0..1`` to OpenCV HSV: hue ``0..180``, sat/val ``0..255``."""
    r, g, b = (float(c) for c in rgb)
    h, s, v = colorsys.rgb_to_hsv(r, g, b)
    return (h * 180.0) % 180.0, s * 255.0, v * 255.0


def resolve_colour(spec: str | Sequence[float]) -> tuple[float, float, float]:
    """Resolve a colour name (case-insensitive) or an ``[r, g, b]`` list in ``0..1``.

    Raises:
        ValueError: for an unknown name, a wrong length, non-numeric or out-of-range components.
    """
    if isinstance(spec, str):
        key = spec.strip().lower()
        if key in NAMED_COLOURS:
            return NAMED_COLOURS[key]
        raise ValueError(_error_message(spec))
    try:
        values = [float(c) for c in spec]
    except (TypeError, ValueError):
        raise ValueError(_error_message(spec)) from None
    if len(values) != 3 or not all(0.0 <= c <= 1.0 for c in values):
        raise ValueError(_error_message(spec))
    return values[0], values[1], values[2]
