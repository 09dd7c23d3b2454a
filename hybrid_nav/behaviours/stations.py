"""Rejected stations: where look-alike landmarks were found, remembered across docking attempts.

A decoy carrying a look-alike plate (``decoys[].landmark``) looks like the landmark to the omni
camera. Once the robot has told it apart (Phase IV, the dock, or from afar: the plate's height
above the floor, from a camera's elevation and the range rays' distance), it should not be
approached again: :class:`StationMemory` keeps each such station's plate position in the
wheel odometry's frame, and the omni sightings pointing at one are skipped.

The odometry drifts: its heading error grows with how far the base has turned (about 1.5-3 %
of the angle turned with the default noise, measured on tuning sampler seeds 0 and 2011; a
wander turns a thousand degrees and more a minute) and with the distance driven. A remembered
position is therefore trusted less as the robot turns and drives after it was placed: the
window round it widens by ``turn_drift`` of the angle turned and ``travel_drift_deg`` a metre
driven since, but only up to ``max_extra_deg``: a wider window hid the real table beside a
decoy (tuning world 2019: the table's plate 30 degrees from a rejected decoy's, 1.5 m nearer).
Each time a station is told apart again near a remembered one (within ``merge_m`` plus the
drift), the entry is *re-anchored*: moved to where it was seen now, its drift reset, instead
of piling up a second entry; the from-afar test makes that cheap (no docking).

Pure Python; positions are the odometry frame's (metres), bearings in the robot frame.

Who reads and writes it: :class:`~hybrid_nav.runner.sim_episode.SimEpisode` owns one memory
per episode (``ctx.rejected``). ``ctx.reject_station`` (called by ``sensor_check`` and
``dock``) and the from-afar test inside ``ctx.sense`` write it; ``ctx.sense`` reads it to
skip omni sightings of rejected stations (so ``landmark_in_sight``, ``at_table``, the
approach controller and ``align`` never see them); ``take_omni_picture`` and ``wander`` read
its :attr:`StationMemory.version` to drop the sighting and the approach controller's search
that pointed at a station just rejected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from pydantic import Field

from hybrid_nav.config import Config


class StationMemoryConfig(Config):
    """Bearing windows (degrees), drift rates and merge distances (metres)."""

    half_width_m: float = Field(
        0.4, description="A sighting within this of a station (half a station's width) is it."
    )
    min_window_deg: float = Field(
        6.0,
        description="Bearing-only comparison (no plate height known): the least window either "
        "side.",
    )
    range_frac: float = Field(
        0.08,
        description="Placed by its elevation, a sighting may be off by this fraction of the "
        "distance.",
    )
    turn_drift: float = Field(
        0.02,
        description="Extra bearing (degrees) per degree the odometry turned since the station was "
        "placed.",
    )
    travel_drift_deg: float = Field(
        1.0, description="Extra bearing (degrees) per metre driven since."
    )
    max_extra_deg: float = Field(
        10.0,
        description="At most: wider, a window hides the real landmark beside a station "
        "(re-anchoring, when the station is told apart again, resets the drift "
        "instead).",
    )
    merge_m: float = Field(
        1.0,
        description="A station told apart this near a remembered one (plus the drift) re-anchors "
        "it.",
    )
    suspect_frames: int = Field(
        3,
        description="From afar: readings of a look-alike at about one place before it is "
        "remembered.",
    )
    suspect_radius_m: float = Field(
        0.6, description="From afar: readings within this of each other count as one place."
    )


@dataclass
class Station:
    """One rejected station: plate position (odometry frame), the plate height measured (m,
    or None), and the odometry's turning (rad) and travel (m) totals when it was placed."""

    x: float
    y: float
    height_m: float | None
    turned: float
    travel: float
    how: str = "docked"
    """``docked`` (Phase IV or the dock) or ``afar`` (the from-afar test)."""


@dataclass
class StationMemory:
    """The episode's rejected stations (see the module docstring)."""

    config: StationMemoryConfig = field(default_factory=StationMemoryConfig)
    stations: list[Station] = field(default_factory=list)
    version: int = 0
    """Incremented whenever a station is added or re-anchored (readers compare it)."""
    _suspects: list[list[float]] = field(default_factory=list)

    def __bool__(self) -> bool:
        return bool(self.stations)

    def __len__(self) -> int:
        return len(self.stations)

    def extra_deg(self, st: Station, turned: float, travel: float) -> float:
        """How far the odometry may have drifted (degrees of bearing) since ``st`` was placed."""
        cfg = self.config
        extra = cfg.turn_drift * math.degrees(
            max(0.0, turned - st.turned)
        ) + cfg.travel_drift_deg * max(0.0, travel - st.travel)
        return min(cfg.max_extra_deg, extra)

    def add(
        self,
        xy: tuple[float, float],
        height: float | None,
        turned: float,
        travel: float,
        how: str = "docked",
    ) -> Station:
        """Remember a station told apart at ``xy``; re-anchor the nearest remembered one when it
        lies within ``merge_m`` plus its drift (the same station seen again)."""
        cfg = self.config
        best, best_d = None, math.inf
        for st in self.stations:
            d = math.hypot(st.x - xy[0], st.y - xy[1])
            # drift moves a remembered point by about its distance x the heading error
            slack = cfg.merge_m + math.radians(self.extra_deg(st, turned, travel)) * 3.0
            if d <= slack and d < best_d:
                best, best_d = st, d
        self.version += 1
        if best is not None:
            best.x, best.y, best.turned, best.travel = xy[0], xy[1], turned, travel
            best.height_m = height if height is not None else best.height_m
            best.how = how
            return best
        st = Station(float(xy[0]), float(xy[1]), height, turned, travel, how)
        self.stations.append(st)
        return st

    def suspect(
        self, xy: tuple[float, float], height: float | None, turned: float, travel: float
    ) -> bool:
        """One from-afar reading of a look-alike at ``xy``: True (and the station remembered)
        once ``suspect_frames`` readings fell within ``suspect_radius_m`` of each other."""
        cfg = self.config
        for s in self._suspects:
            if math.hypot(s[0] - xy[0], s[1] - xy[1]) <= cfg.suspect_radius_m:
                n = s[2] + 1
                s[0] += (xy[0] - s[0]) / n
                s[1] += (xy[1] - s[1]) / n
                s[2] = n
                if n >= cfg.suspect_frames:
                    self._suspects.remove(s)
                    self.add((s[0], s[1]), height, turned, travel, how="afar")
                    return True
                return False
        self._suspects.append([float(xy[0]), float(xy[1]), 1])
        del self._suspects[:-4]  # a few places at once, the latest
        return False

    def excludes(
        self,
        cam: tuple[float, float],
        yaw: float,
        bearing_deg: float,
        turned: float,
        travel: float,
        elevation_deg: float | None = None,
        camera_z: float | None = None,
    ) -> bool:
        """Whether a sighting from the camera at ``cam`` (odometry frame, robot heading
        ``yaw``) at ``bearing_deg`` is a rejected station.

        With the sighting's ``elevation_deg`` and the camera's height ``camera_z``, and the
        station's plate height measured, the sighting is placed where a plate at that height
        would be, at range ``(camera_z - height) / tan(-elevation)``; it is the station when
        that point lies within ``half_width_m`` plus ``range_frac`` of the station's distance
        plus the drift since it was placed (the distance x the sine of :meth:`extra_deg`). So
        the real landmark seen behind a rejected station in the same direction, or well in
        front of it, is kept. Otherwise only the bearing is compared: within the station's
        half-width seen from here (at least ``min_window_deg``) plus the drift."""
        cfg = self.config
        a = yaw + math.radians(bearing_deg)
        usable = elevation_deg is not None and camera_z is not None and elevation_deg < -1.0
        for st in self.stations:
            dist = math.hypot(st.x - cam[0], st.y - cam[1])
            extra = self.extra_deg(st, turned, travel)
            if (
                usable
                and elevation_deg is not None
                and camera_z is not None
                and st.height_m is not None
                and camera_z > st.height_m
            ):
                r_if = (camera_z - st.height_m) / math.tan(math.radians(-elevation_deg))
                px, py = cam[0] + r_if * math.cos(a), cam[1] + r_if * math.sin(a)
                radius = cfg.half_width_m + dist * (cfg.range_frac + math.sin(math.radians(extra)))
                if math.hypot(px - st.x, py - st.y) <= radius:
                    return True
                continue
            expected = math.degrees(math.atan2(st.y - cam[1], st.x - cam[0]) - yaw)
            tol = (
                max(cfg.min_window_deg, math.degrees(math.atan2(cfg.half_width_m, max(dist, 1e-3))))
                + extra
            )
            if abs((bearing_deg - expected + 180.0) % 360.0 - 180.0) <= tol:
                return True
        return False


__all__ = ["Station", "StationMemory", "StationMemoryConfig"]
