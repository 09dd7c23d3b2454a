"""Look-alike stations told apart from the robot's own sensors: a mixin of
:class:`~hybrid_nav.runner.sim_episode.SimEpisode`.

A plate's height above the floor is measured from the forward camera's elevation of the blob
and the face distance the rays give (Phase IV and the dock: :meth:`LookAlikes.landmark_height`),
or from afar from the omni camera (:meth:`LookAlikes.plate_height_afar`); a plate off its
design height is a look-alike, remembered in the episode's
:class:`~hybrid_nav.behaviours.stations.StationMemory` (``rejected``) so that the omni
detector ignores it from then on.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from hybrid_nav.behaviours.context import EpisodeContext
from hybrid_nav.behaviours.rays import ray_origins
from hybrid_nav.behaviours.stations import StationMemory
from hybrid_nav.perception import LandmarkObservation
from hybrid_nav.readings import NavPercept, RangeReading

if TYPE_CHECKING:
    from hybrid_nav.sensing.sensors import NavSensors
    from hybrid_nav.sim.world import World


class LookAlikes(EpisodeContext):
    """Look-alike detection over ``self.world``, ``self.sensors``, ``self.rejected`` and the
    odometry totals of a :class:`~hybrid_nav.runner.sim_episode.SimEpisode`."""

    world: World
    sensors: NavSensors
    rejected: StationMemory
    afar_drop_m: float
    afar_log: list[tuple[float, float, float]]
    _turned: float
    _travel: float

    def _forward_ray(self, obs: LandmarkObservation) -> tuple[float, float]:
        """Bearing and elevation (rad, robot frame) of the forward camera's ray through the
        blob centre: the camera is pitched down ``forward_camera_pitch_deg``."""
        model = self.sensors.forward.model
        pitch = math.radians(self.world.robot.geometry.forward_camera_pitch_deg)
        cu, cv = obs.centroid_px
        dx = 0.5 * model.width - (cu + 0.5)
        dy = 0.5 * model.height - (cv + 0.5)
        f = model.focal_px
        up = dy * math.cos(pitch) - f * math.sin(pitch)
        ahead = f * math.cos(pitch) + dy * math.sin(pitch)
        return math.atan2(dx, ahead), math.atan2(up, math.hypot(ahead, dx))

    def _plate_distance(self, percept: NavPercept, bearing: float) -> float | None:
        """Horizontal distance (m) from the forward camera to the plate along ``bearing``: the
        face the rays see (0 when the bumper is pressed: rays that start inside the face do
        not see it), plus the plate's known setback behind it."""
        gap, normal, found = self.face(percept)
        if self.bumper_on_table(percept):  # pressed at the front
            gap, normal, found = 0.0, 0.0, True
        if not found:
            return None
        g = self.world.robot.geometry
        along = g.base_length / 2 + gap - g.forward_camera_x + self.world.landmark_setback
        return along / max(0.2, math.cos(bearing - normal))

    def landmark_height(self, percept: NavPercept) -> tuple[float, float] | None:
        fwd = percept.forward
        if fwd is None or not fwd.in_sight:
            return None
        bearing, elevation = self._forward_ray(fwd)
        dist = self._plate_distance(percept, bearing)
        if dist is None:
            return None
        g = self.world.robot.geometry
        measured = g.forward_camera_height + dist * math.tan(elevation)
        expected = self.design_plate_height()
        return measured, expected

    def reject_station(self, percept: NavPercept) -> None:
        fwd = percept.forward
        if fwd is None or not fwd.in_sight:
            return
        bearing, _ = self._forward_ray(fwd)
        dist = self._plate_distance(percept, bearing)
        if dist is None:
            return
        x, y, yaw = self.odometry()
        cx = x + self.world.robot.geometry.forward_camera_x * math.cos(yaw)
        cy = y + self.world.robot.geometry.forward_camera_x * math.sin(yaw)
        height = self.landmark_height(percept)
        plate = (cx + dist * math.cos(yaw + bearing), cy + dist * math.sin(yaw + bearing))
        self.rejected.add(plate, None if height is None else height[0], self._turned, self._travel)

    def _camera_xy(self) -> tuple[float, float, float]:
        """The omni camera's position and the robot's heading, odometry frame."""
        x, y, yaw = self.odometry()
        mx = self.world.robot.geometry.mast_x
        return x + mx * math.cos(yaw), y + mx * math.sin(yaw), yaw

    def _at_rejected(self, obs: LandmarkObservation) -> bool:
        """Whether an omni sighting points at a rejected station (:class:`StationMemory`)."""
        if not self.rejected:
            return False
        cx, cy, yaw = self._camera_xy()
        return self.rejected.excludes(
            (cx, cy),
            yaw,
            obs.bearing_deg,
            self._turned,
            self._travel,
            obs.elevation_deg,
            self.world.robot.geometry.camera_height,
        )

    def design_plate_height(self) -> float:
        """The landmark plate's centre height above the floor by design (the scenario's table
        height plus half the plate): prior knowledge of the station sought, not a sensed pose."""
        spec = self.world.spec
        return float(spec.table.size[2]) + float(spec.landmark.size[2]) / 2

    def plate_height_afar(
        self, obs: LandmarkObservation, ranges: RangeReading
    ) -> tuple[float, float, float] | None:
        """(measured, expected, range) of an omni sighting's plate, judged from afar: the
        plate's height above the floor from the omni camera's elevation of the blob centre and
        the plate's distance along its bearing, which the range rays give (Phase IV's test
        before docking: a look-alike plate on a lower decoy sits lower than the table's).

        The two hit rays either side of the bearing (seen from the camera) give the face
        crossing the line of sight at ``t``; the plate stands ``setback`` behind the face, so
        its range is at least ``R = t + setback`` (``setback / cos(theta)`` through the front
        face at ``theta`` off its normal; less through a side face) and its height
        ``camera_z + R tan(elevation)``: the least range reads the plate at its highest, so a
        table seen obliquely is not read low. None when the rays do not reach a face there
        (beyond their 2 m), the face is seen too obliquely (more than 60 degrees off the
        line of sight), or the elevation is too flat to measure."""
        if not obs.in_sight or obs.elevation_deg > -1.0:
            return None
        g = self.world.robot.geometry
        b = math.radians(obs.bearing_deg)
        ux, uy = math.cos(b), math.sin(b)
        rb = np.radians(ranges.bearings_deg)
        d = np.asarray(ranges.distances, float)
        pts = ray_origins(ranges.bearings_deg) + d[:, None] * np.stack(
            [np.cos(rb), np.sin(rb)], axis=1
        )
        hit = d < ranges.max_range - 1e-6
        alpha = np.arctan2(pts[:, 1], pts[:, 0] - g.mast_x)
        for i in range(len(d) - 1):
            if not (hit[i] and hit[i + 1]):
                continue
            lo, hi = sorted((float(alpha[i]), float(alpha[i + 1])))
            if not lo <= b <= hi:
                continue
            p0, p1 = pts[i], pts[i + 1]
            seg = p1 - p0
            length = float(np.hypot(*seg))
            if length < 1e-6 or length > 0.45:  # not one face
                return None
            det = seg[0] * uy - seg[1] * ux  # camera + t u = p0 + s seg
            if abs(det) < 1e-9:
                return None
            qx, qy = p0[0] - g.mast_x, p0[1]
            t = (seg[0] * qy - seg[1] * qx) / det
            cos_th = abs(-seg[1] * ux + seg[0] * uy) / length
            if t <= 0 or cos_th < 0.5:
                return None
            # the plate stands ``setback`` behind the face along its normal, so at least that
            # far beyond the crossing: the least is taken (a line of sight that enters the
            # table through its side, seen obliquely, would read too far, the plate too low)
            rng = t + self.world.landmark_setback
            measured = g.camera_height + rng * math.tan(math.radians(obs.elevation_deg))
            expected = self.design_plate_height()
            return measured, expected, rng
        return None

    def _look_alike_afar(self, obs: LandmarkObservation, ranges: RangeReading) -> bool:
        """Whether an omni sighting has just been told apart from afar as a look-alike: its
        plate below the design height (:meth:`plate_height_afar`) in ``suspect_frames``
        readings at about one place; the station is then remembered (``ctx.rejected``)."""
        h = self.plate_height_afar(obs, ranges)
        if h is None or h[0] - h[1] >= -self.afar_drop_m:
            return False
        cx, cy, yaw = self._camera_xy()
        a = yaw + math.radians(obs.bearing_deg)
        xy = (cx + h[2] * math.cos(a), cy + h[2] * math.sin(a))
        if self.rejected.suspect(xy, h[0], self._turned, self._travel):
            self.count("look_alikes_afar")
            self.afar_log.append((self.time, float(obs.bearing_deg), float(h[2])))
            return True
        return False
