"""Camera models mapping pixel coordinates to robot-frame bearing / elevation angles.

Conventions shared by both models: bearing in degrees, counter-clockwise (robot's left) positive,
0 = straight ahead; elevation in degrees, up positive. Pixel ``u`` is the column, ``v`` the row,
integer values denote pixel centres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def wrap_deg(angle: float) -> float:
    """Wrap an angle in degrees to ``(-180, 180]``."""
    a = math.fmod(angle + 180.0, 360.0)
    if a <= 0.0:
        a += 360.0
    return a - 180.0


@dataclass(frozen=True)
class PanoramaModel:
    """Equirectangular 360 degree panorama: columns linear in bearing, rows linear in elevation.

    The image centre column looks straight ahead, the left half of the image is the robot's left
    and columns ``0`` / ``width - 1`` look behind (the 360 degree seam is at bearing +/-180).
    """

    width: int = 256
    height: int = 64
    el_min_deg: float = -40.0
    el_max_deg: float = 40.0

    @property
    def deg_per_col(self) -> float:
        """Horizontal angular size of one pixel."""
        return 360.0 / self.width

    @property
    def deg_per_row(self) -> float:
        """Vertical angular size of one pixel."""
        return (self.el_max_deg - self.el_min_deg) / self.height

    def bearing_of_column(self, u: float) -> float:
        """Bearing (deg) of column ``u``: ``180 - (u + 0.5) * 360 / width``."""
        return 180.0 - (u + 0.5) * 360.0 / self.width

    def column_of_bearing(self, b: float) -> float:
        """Inverse of :meth:`bearing_of_column`, wrapped to ``[-0.5, width - 0.5)``."""
        return ((180.0 - b) % 360.0) * self.width / 360.0 - 0.5

    def elevation_of_row(self, v: float) -> float:
        """Elevation (deg) of row ``v``: ``el_max - (v + 0.5) * (el_max - el_min) / height``."""
        return self.el_max_deg - (v + 0.5) * self.deg_per_row

    def row_of_elevation(self, e: float) -> float:
        """Inverse of :meth:`elevation_of_row` (not clipped to the image)."""
        return (self.el_max_deg - e) / self.deg_per_row - 0.5

    def elevation_of_pixel(self, u: float, v: float) -> float:
        """Elevation of pixel ``(u, v)``; independent of ``u`` for a panorama."""
        return self.elevation_of_row(v)


@dataclass(frozen=True)
class PinholeModel:
    """Forward-looking perspective camera with square pixels (vertical focal = horizontal).

    The optical axis (bearing 0, elevation 0) passes through the image centre.
    """

    width: int = 160
    height: int = 120
    hfov_deg: float = 60.0

    @property
    def focal_px(self) -> float:
        """Focal length in pixels."""
        return 0.5 * self.width / math.tan(math.radians(0.5 * self.hfov_deg))

    @property
    def vfov_deg(self) -> float:
        """Vertical field of view implied by the square-pixel focal length."""
        return math.degrees(2.0 * math.atan(0.5 * self.height / self.focal_px))

    def bearing_of_column(self, u: float) -> float:
        """Bearing (deg) of column ``u``; left of the image centre is positive."""
        return math.degrees(math.atan((0.5 * self.width - (u + 0.5)) / self.focal_px))

    def column_of_bearing(self, b: float) -> float:
        """Inverse of :meth:`bearing_of_column` (``|b| < 90``)."""
        return 0.5 * self.width - 0.5 - self.focal_px * math.tan(math.radians(b))

    def elevation_of_row(self, v: float) -> float:
        """Elevation (deg) of row ``v`` on the image's central column; up positive."""
        return math.degrees(math.atan((0.5 * self.height - (v + 0.5)) / self.focal_px))

    def row_of_elevation(self, e: float) -> float:
        """Inverse of :meth:`elevation_of_row` (``|e| < 90``)."""
        return 0.5 * self.height - 0.5 - self.focal_px * math.tan(math.radians(e))

    def elevation_of_pixel(self, u: float, v: float) -> float:
        """True elevation of the ray through pixel ``(u, v)`` (accounts for off-axis columns)."""
        dx = 0.5 * self.width - (u + 0.5)
        dy = 0.5 * self.height - (v + 0.5)
        return math.degrees(math.atan2(dy, math.hypot(self.focal_px, dx)))
