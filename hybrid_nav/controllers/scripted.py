"""Scripted (hand-written) controllers for the approach and dock phases.

Both output normalised base commands ``[v, omega]`` in [-1, 1] (scaled by the robot's maximum
speed and turn rate), from the observations defined in :mod:`hybrid_nav.sensing.observations`.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from hybrid_nav.config import Config
from hybrid_nav.controllers.base import Controller, ControllerParams, config_params
from hybrid_nav.sealed import TABLE_DEPTH_KEY, TUNED_TABLE_DEPTH_M
from hybrid_nav.sensing.faces import FaceEstimate
from hybrid_nav.sensing.geometry import GEOMETRY, MAX_SPEED, MAX_TURN, RAY_BEARINGS_DEG
from hybrid_nav.sensing.reflexes import (  # noqa: F401  (re-exported under their old names)
    AvoidLayer,
    Escape,
    Odometry,
    StallBackOff,
    avoidance_turn,
    corridor_clearance,
)

_RAYS = slice(6, 6 + len(RAY_BEARINGS_DEG))  # layout of approach_observation


class ApproachGains(Config):
    """Gains of the scripted approach: landmark bearing servo, obstacle repulsion, recovery."""

    k_bearing: float = Field(
        1.6, description="Turn-rate gain on the landmark bearing (normalised omega per radian)."
    )
    cruise: float = Field(
        0.7,
        description="Forward speed (fraction of the maximum) when the way is clear and the bearing "
        "small.",
    )
    stop_range_m: float = Field(
        1.45,
        description="Stop when the landmark's estimated range falls below this (docking zone), "
        "for the 0.6 m deep table; a deeper one (ControlContext.info "
        "table_depth_m) adds its extra depth.",
    )
    avoid_distance: float = Field(
        0.55,
        description="Rays shorter than this (x ray range) push the robot away (obstacle "
        "avoidance).",
    )
    k_avoid: float = Field(
        1.2,
        description="Turn-rate gain of the obstacle repulsion (normalised omega per unit of ray "
        "deficit).",
    )
    control_dt: float = Field(
        0.1,
        description="Control period (s), for dead reckoning from the controller's own commands.",
    )
    recover_swing_deg: float = Field(
        60.0,
        description="When the landmark is lost, head for a point this far round the landmark "
        "towards where it was seen from (the front of its hood).",
    )
    recover_radius_m: float = Field(
        1.7, description="Radius (m) round the last seen landmark of the recovery goal point."
    )
    recover_steps: int = Field(
        200,
        description="Give up recovering (turn on the spot) after this many steps without the "
        "landmark.",
    )


class ScriptedApproach(Controller):
    """Visual servoing on the landmark bearing with reactive obstacle avoidance.

    Turn towards the landmark (omega = k * bearing), drive forward when roughly facing it and
    the way is clear, slow down near obstacles and stop inside the docking zone (estimated
    landmark range below ``stop_range_m``).

    The landmark is seen only from the front of its hood, so a robot that loses it on the way
    has drifted out of the hood's view cone, sideways. Dead reckoning from its own commands
    remembers where the landmark is and from which side it was seen; the robot then heads for a
    point ``recover_swing_deg`` further round the landmark towards that side, facing it, until
    the landmark is back in sight. Never seen, it turns on the spot.
    """

    escape_steps: int = 15
    """Steps driven clear in the escape manoeuvre once blocked (after turning away)."""
    Params = config_params(ApproachGains)
    """A scenario may set any gain: ``approach: {name: scripted, cruise: 0.5}``."""

    @classmethod
    def from_params(cls, params: ControllerParams, **kwargs: object) -> ScriptedApproach:
        return cls(ApproachGains(**params.model_dump()))

    def __init__(self, gains: ApproachGains | None = None) -> None:
        self.gains = gains or ApproachGains()
        self._clear()

    def _clear(self) -> None:
        self._extra = 0.0  # how much further back the plate stands than on the tuned table
        self._escape = Escape(self.escape_steps, 0.8, control_dt=self.gains.control_dt)
        self._odom = Odometry()
        self._last = np.zeros(2)
        self._landmark: np.ndarray | None = None  # odometry-frame estimate
        self._seen_dir: np.ndarray | None = None  # mean direction landmark -> robot while seen
        self._lost = 0

    def reset(self, context) -> None:  # noqa: ANN001 - see Controller.reset
        super().reset(context)
        self._clear()
        info = getattr(context, "info", None) or {}
        # a deeper table sets its plate further back behind the face: the stop range and the
        # zone where the table trips the rays count from the face, so they move back with it
        self._extra = float(info.get(TABLE_DEPTH_KEY, TUNED_TABLE_DEPTH_M)) - TUNED_TABLE_DEPTH_M

    @property
    def searching(self) -> bool:
        """A landmark was seen and lost, and the recovery has not given up yet."""
        return self._landmark is not None and self._lost < self.gains.recover_steps

    def act(self, obs: np.ndarray) -> np.ndarray:
        g = self.gains
        self._odom.integrate(self._last[0] * MAX_SPEED, self._last[1] * MAX_TURN, g.control_dt)
        action = self._decide(np.asarray(obs, dtype=float))
        self._last = action.astype(float)
        return action

    def _remember(self, bearing: float, range_m: float) -> None:
        """Update the landmark estimate and the side it is seen from (odometry frame)."""
        o = self._odom
        cam_x = o.x + GEOMETRY.mast_x * math.cos(o.yaw)
        cam_y = o.y + GEOMETRY.mast_x * math.sin(o.yaw)
        a = o.yaw + bearing
        est = np.array([cam_x + range_m * math.cos(a), cam_y + range_m * math.sin(a)])
        self._landmark = est if self._landmark is None else 0.7 * self._landmark + 0.3 * est
        d = np.array([-math.cos(a), -math.sin(a)])
        self._seen_dir = d if self._seen_dir is None else 0.9 * self._seen_dir + 0.1 * d

    def _recover_goal(self) -> tuple[float, float, float, float]:
        """Recovery waypoint and landmark, both in the robot frame."""
        g, o, lm = self.gains, self._odom, self._landmark
        assert lm is not None and self._seen_dir is not None
        here = math.atan2(o.y - lm[1], o.x - lm[0])
        seen = math.atan2(self._seen_dir[1], self._seen_dir[0])
        side = 1.0 if _wrap(seen - here) >= 0 else -1.0
        target = here + side * math.radians(g.recover_swing_deg)
        tx = lm[0] + g.recover_radius_m * math.cos(target)
        ty = lm[1] + g.recover_radius_m * math.sin(target)
        return (*o.to_robot(tx, ty), *o.to_robot(lm[0], lm[1]))

    def _decide(self, obs: np.ndarray) -> np.ndarray:
        g = self.gains
        in_sight = obs[0] > 0.5
        rays = obs[_RAYS]
        turn_avoid, speed = avoidance_turn(rays, g.avoid_distance, g.k_avoid)
        range_m = float(obs[5]) * 10.0 if in_sight else np.inf
        stop_range = g.stop_range_m + self._extra
        blocked = speed < 0.15 and range_m > stop_range + 0.4
        if blocked and not self._escape.active:
            # a local minimum between servo and avoidance: turn away, then drive clear
            self._escape.start(turn_avoid)
        if self._escape.active:
            return self._escape.command(rays, turn_avoid, speed).astype(np.float32)
        if not in_sight:
            self._lost += 1
            if self._landmark is None or self._lost > g.recover_steps:
                return np.array([0.0, 0.5], dtype=np.float32)
            return self._go_round(turn_avoid, speed)
        self._lost = 0
        bearing = math.atan2(float(obs[1]), float(obs[2]))
        if math.isfinite(range_m) and range_m > 0:
            self._remember(bearing, range_m)
        omega = g.k_bearing * bearing
        v = g.cruise * max(0.0, math.cos(bearing)) ** 4 * speed
        if range_m < stop_range:
            v = 0.0
        elif range_m < stop_range + 0.6:
            v *= 0.4 + (range_m - stop_range) / 0.6 * 0.6
        # near the goal the table itself trips the rays: trust the servo there
        if range_m > stop_range + 0.4:
            omega += turn_avoid * (1.0 - abs(bearing) / math.pi)
        return np.clip(np.array([v, omega], dtype=np.float32), -1.0, 1.0)

    def _go_round(self, turn_avoid: float, speed: float) -> np.ndarray:
        """Head for the recovery waypoint, then face the remembered landmark."""
        g = self.gains
        wx, wy, lx, ly = self._recover_goal()
        if math.hypot(wx, wy) > 0.15:
            b = math.atan2(wy, wx)
            v = g.cruise * max(0.0, math.cos(b)) ** 4 * speed
            omega = g.k_bearing * b + turn_avoid * (1.0 - abs(b) / math.pi)
        else:
            v, omega = 0.0, g.k_bearing * math.atan2(ly, lx)
        return np.clip(np.array([v, omega], dtype=np.float32), -1.0, 1.0)


class DockGains(Config):
    """Gains of the polar-coordinate pose controller (Siegwart et al., Introduction to
    Autonomous Mobile Robots, sec. 3.6.2.4): stable when k_rho > 0, k_beta < 0,
    k_alpha - k_rho > 0."""

    k_rho: float = Field(
        0.6, description="Polar law gain on rho, the distance to the pre-dock goal (v = k_rho rho)."
    )
    k_alpha: float = Field(
        3.0, description="Polar law gain on alpha, the angle to the goal direction."
    )
    k_beta: float = Field(
        -1.5, description="Polar law gain on beta, the goal heading error (negative for stability)."
    )
    pre_dock_gap: float = Field(
        0.12, description="The pre-dock pose: this far (m) between the base's front and the face."
    )
    max_v: float = Field(0.3, description="Largest normalised forward speed of the alignment.")
    creep_v: float = Field(
        0.1, description="Normalised forward speed of the final creep into contact."
    )
    lateral_tol: float = Field(
        0.025, description="Creep into contact only when the landmark is in line within this (m)."
    )
    backoff_margin: float = Field(
        0.08,
        description="Back off until this much room beyond the need (m) before curving in again.",
    )
    half_length: float = Field(
        GEOMETRY.base_length / 2,
        description="Half the base's length (m): the base's front lies this far ahead of its "
        "centre.",
    )


class ScriptedDock(Controller):
    """Align at a pre-dock pose, then creep straight into contact (the lecture's Phase III
    done by hand).

    The pre-dock goal (``pre_dock_gap`` in front of the face, in line with the landmark, facing
    the face) is computed in the robot frame from the dock observation; the polar-coordinate law
    drives ``rho`` (distance to the goal), ``alpha`` (angle to the goal direction) and ``beta``
    (goal heading error) to zero: v = k_rho * rho, omega = k_alpha * alpha + k_beta * beta
    (reversing when the goal is behind). Inside the pre-dock gap, once in line with the
    landmark, it squares up and creeps until the bumper touches. Too close to the face to
    correct a lateral offset (or touching it out of line), it backs off straight first.
    """

    Params = config_params(DockGains)
    """A scenario may set any gain: ``dock: {name: scripted, max_v: 0.2}``."""

    @classmethod
    def from_params(cls, params: ControllerParams, **kwargs: object) -> ScriptedDock:
        return cls(DockGains(**params.model_dump()))

    def __init__(self, gains: DockGains | None = None) -> None:
        self.gains = gains or DockGains()
        self._backing = False

    def reset(self, context) -> None:  # noqa: ANN001 - see Controller.reset
        super().reset(context)
        self._backing = False

    def act(self, obs: np.ndarray) -> np.ndarray:
        g = self.gains
        gap, normal, bearing, seen, offset, bump = (float(x) for x in obs[:6])
        if gap >= 1.9:  # face not found: turn towards the landmark
            return np.array([0.0, np.clip(1.5 * bearing, -1, 1) if seen else 0.4], dtype=np.float32)
        offset = offset if seen else 0.0
        in_line = abs(offset) < g.lateral_tol
        square = abs(normal) < math.radians(3)
        if bump > 0.5 and in_line and square:
            return np.array([0.0, 0.0], dtype=np.float32)  # docked
        # room needed to remove the lateral offset with a curve (about 1.5x the offset)
        room = gap - g.pre_dock_gap
        if bump > 0.5 or (not in_line and room < 1.5 * abs(offset)):
            self._backing = True
        elif self._backing and room > 1.5 * abs(offset) + g.backoff_margin:
            self._backing = False
        if self._backing and abs(normal) < math.radians(35):
            v, omega = -g.creep_v * 1.5, 3.0 * normal
        elif abs(normal) > math.radians(35):
            # facing well away from the face: turn on the spot towards it first
            v, omega = 0.0, 2.0 * normal
        elif gap < g.pre_dock_gap + 0.03 and abs(normal) < math.radians(4) and in_line:
            # creep: square up on the face and roll into contact
            v, omega = g.creep_v, 3.0 * normal
        else:
            face = FaceEstimate(True, normal, gap + g.half_length, offset, 2)
            gx, gy, gth = face.goal_in_robot_frame(g.half_length + g.pre_dock_gap)
            rho = math.hypot(gx, gy)
            direction = math.atan2(gy, gx)
            backwards = abs(direction) > math.pi / 2
            alpha = _wrap(direction + (math.pi if backwards else 0.0))
            beta = _wrap(gth - direction - (math.pi if backwards else 0.0))
            v = g.k_rho * rho * (-1.0 if backwards else 1.0)
            omega = g.k_alpha * alpha + g.k_beta * beta
            if rho < 0.03:  # at the pre-dock point: turn on the spot to face the face
                v, omega = 0.0, 4.0 * normal
        v = float(np.clip(v, -g.max_v, g.max_v))
        return np.clip(np.array([v / MAX_SPEED, omega / MAX_TURN], dtype=np.float32), -1.0, 1.0)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi
