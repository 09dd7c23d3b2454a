"""The reactive layers shared by the approach controllers, scripted and learned.

Dead reckoning from the commands sent (:class:`Odometry`), Braitenberg-style avoidance from the
normalised range rays (:func:`avoidance_turn`), the free corridor ahead
(:func:`corridor_clearance`), the escape from a local minimum (:class:`Escape`), the bumper stall
back-off (:class:`StallBackOff`), the avoid layer that combines the two (:class:`AvoidLayer`),
and the fixed manoeuvres of the dock and homing learners: a differential base's sidestep
(:func:`sidestep_command`) and the homing learner's sidestep and back-off past the home
(:func:`homing_sidestep`, :func:`homing_back_off`, sequences of its discrete motions).
They read only the robot's own sensing (normalised rays, bumper, its own commands) and
:mod:`hybrid_nav.sensing.geometry`; commands are normalised ``[v, omega]`` in [-1, 1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hybrid_nav.sensing.geometry import GEOMETRY, MAX_SPEED, MAX_TURN, RAY_BEARINGS_DEG, RAY_RANGE

_RAY_BEARINGS = np.radians(RAY_BEARINGS_DEG)


@dataclass
class Odometry:
    """Dead reckoning of the base pose from the velocity commands actually sent (odom frame)."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    def integrate(self, v: float, omega: float, dt: float) -> None:
        """Unicycle model: x' = v cos(yaw), y' = v sin(yaw), yaw' = omega (midpoint rule)."""
        mid = self.yaw + 0.5 * omega * dt
        self.x += v * math.cos(mid) * dt
        self.y += v * math.sin(mid) * dt
        self.yaw += omega * dt

    def to_robot(self, px: float, py: float) -> tuple[float, float]:
        """An odometry-frame point in the robot frame."""
        dx, dy = px - self.x, py - self.y
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return c * dx + s * dy, -s * dx + c * dy


def avoidance_turn(rays: np.ndarray, threshold: float, gain: float) -> tuple[float, float]:
    """Braitenberg-style avoidance from normalised rays: (turn command, speed factor).

    Each ray shorter than ``threshold`` pushes the heading away from its side, more strongly the
    nearer and the more frontal it is; the speed factor falls with the nearest frontal ray.
    """
    push = np.clip(1.0 - rays / threshold, 0.0, 1.0) * np.cos(_RAY_BEARINGS)
    turn = -gain * float(np.sum(push * np.sign(np.sin(_RAY_BEARINGS) + 1e-9)))
    frontal = rays[np.abs(_RAY_BEARINGS) <= math.radians(35)]
    speed = float(np.clip((frontal.min() - 0.12) / threshold, 0.0, 1.0))
    return turn, speed


def corridor_clearance(rays: np.ndarray, margin_m: float = 0.05) -> float:
    """How far (m) the base can drive straight on before a ray hit lies in its way: the hits
    (normalised rays, :data:`~hybrid_nav.sensing.geometry.RAY_BEARINGS_DEG` from the base's
    outline) within the base's half width + ``margin_m`` of its centre line, their distance
    ahead of its front edge; the rays' range when none is."""
    g = GEOMETRY
    rng = RAY_RANGE
    hx, hy = g.base_length / 2, g.base_width / 2
    c, s = np.cos(_RAY_BEARINGS), np.sin(_RAY_BEARINGS)
    edge = np.minimum(hx / np.maximum(np.abs(c), 1e-6), hy / np.maximum(np.abs(s), 1e-6))
    r = edge + np.asarray(rays, dtype=float) * rng
    ahead, lateral = r * c - hx, np.abs(r * s)
    in_way = (np.asarray(rays) < 1.0 - 1e-6) & (lateral <= hy + margin_m) & (ahead > -1e-6)
    return float(ahead[in_way].min()) if np.any(in_way) else rng


@dataclass
class Escape:
    """The avoid layer's escape from a local minimum, shared by the approach controllers
    (scripted, the place-cell actor-critic, the modular actor-critic): blocked, turn away on
    the spot until the way ahead is clear, then drive on past the obstacle for ``steps``
    steps.

    Clear means a frontal clearance factor (:func:`avoidance_turn`: the nearest ray within 35
    degrees of ahead) of ``clear_speed``. In a pocket no heading may be that clear (a corner
    with an obstacle across its mouth: ``make demo``'s learned episode 0, where the robot
    turned on the spot for the whole episode). So the layer counts the turn it has made, by
    dead reckoning of its own commands, and once that has come full circle (a stall) it asks
    only for a free corridor: :func:`corridor_clearance`, the base's own width, free for
    ``corridor_m`` (or ``relax`` x the freest corridor met in the circle, if less); it drives
    out along it while the corridor stays free for half that, steering off the sides. An
    escape that finds a clear heading within one turn is unchanged by this.
    """

    steps: int
    """Steps driven on once clear."""
    turn_rate: float = 0.8
    """Normalised turn rate on the spot (x :data:`~hybrid_nav.sensing.geometry.MAX_TURN`)."""
    clear_speed: float = 0.6
    corridor_m: float = 0.8
    relax: float = 0.9
    drive_speed: float = 0.4
    """Normalised speed out along a corridor (after a stall)."""
    control_dt: float = 0.1

    def __post_init__(self) -> None:
        self.left = 0
        self.direction = 1.0
        self._turned = 0.0
        self._best = 0.0
        self._driving = False

    @property
    def active(self) -> bool:
        return self.left > 0

    @property
    def stalled(self) -> bool:
        """A full turn made without a clear heading: leaving by the freest corridor."""
        return self._turned >= 2.0 * math.pi

    def start(self, turn: float) -> None:
        """Blocked: escape, turning the way ``turn`` (the avoidance turn) points."""
        self.left = self.steps
        self.direction = 1.0 if turn >= 0 else -1.0
        self._turned = 0.0
        self._best = 0.0
        self._driving = False

    def cancel(self) -> None:
        self.left = 0

    def command(self, rays: np.ndarray, turn: float, speed: float) -> np.ndarray:
        """This step's ``[v, omega]`` (while :attr:`active`) from the normalised rays and
        their avoidance turn and frontal clearance factor (:func:`avoidance_turn`)."""
        corridor = corridor_clearance(rays)
        if self.stalled:
            need = min(self.corridor_m, self.relax * self._best)
            if self._driving:
                need *= 0.5
            if corridor >= need:
                self.left -= 1
                self._driving = True
                return np.array(
                    [self.drive_speed * min(1.0, corridor / self.corridor_m), 0.3 * turn]
                )
        elif speed >= self.clear_speed:
            self.left -= 1  # clear ahead: drive on to get past it
            return np.array([0.6 * speed, 0.3 * turn])
        # still facing the obstacle: keep turning away
        self._best = max(self._best, corridor)
        self._turned += abs(self.turn_rate) * MAX_TURN * self.control_dt
        self._driving = False
        return np.array([0.0, self.turn_rate * self.direction])


@dataclass
class StallBackOff:
    """A stall the avoid layer would not see: near the goal it stands aside (the table itself
    trips the rays there), so a learned actor can press the base into the table's corner and
    stay there, its chosen arc turning it towards the landmark but the corner stopping it. The
    bumper pressed on ``stall_steps`` steps in a row is the stall (the robot's
    own touch sensor); the layer then backs off for ``back_steps`` steps, turning towards the
    landmark's perceived bearing, and hands back."""

    stall_steps: int = 10
    back_steps: int = 6
    back_speed: float = 0.4
    turn_gain: float = 1.6
    max_turn: float = 0.6

    def __post_init__(self) -> None:
        self._pressed = 0
        self.left = 0

    @property
    def active(self) -> bool:
        return self.left > 0

    def stalled(self, bumped: bool) -> bool:
        """Count a step's bumper reading; True when a back-off starts."""
        self._pressed = self._pressed + 1 if bumped else 0
        if self._pressed >= self.stall_steps and not self.active:
            self._pressed = 0
            self.left = self.back_steps
            return True
        return False

    def command(self, landmark: np.ndarray | None) -> np.ndarray:
        """This step's ``[v, omega]`` while :attr:`active`; ``landmark``: its perceived
        position (robot frame, x ahead, y left), or None."""
        self.left -= 1
        bearing = (
            math.atan2(float(landmark[1]), float(landmark[0])) if landmark is not None else 0.0
        )
        return np.array(
            [
                -self.back_speed,
                float(np.clip(self.turn_gain * bearing, -self.max_turn, self.max_turn)),
            ]
        )


@dataclass
class AvoidLayer:
    """The learned approach controllers' avoid layer (the place-cell actor-critic, the modular
    actor-critic): a bumper stall backs off (:class:`StallBackOff`) unless an escape is under
    way; blocked, an escape starts (:class:`Escape`) and runs to its end."""

    escape: Escape
    stall: StallBackOff = field(default_factory=StallBackOff)

    def command(
        self,
        rays: np.ndarray,
        turn: float,
        speed: float,
        blocked: bool,
        bumped: bool,
        landmark: np.ndarray | None,
    ) -> np.ndarray | None:
        """This step's ``[v, omega]``, or None when the way is clear (the other layers act).
        ``rays``, ``turn``, ``speed``: the normalised rays and their :func:`avoidance_turn`;
        ``blocked``: the caller's reason to escape; ``bumped``: the bumper (counted for a
        stall only while no escape runs); ``landmark``: its perceived position or None."""
        esc, stall = self.escape, self.stall
        if not esc.active and (stall.active or stall.stalled(bumped)):
            return stall.command(landmark)  # pressed against something: back off
        if blocked and not esc.active:
            esc.start(turn)
        if not esc.active:
            return None
        # turn away on the spot, then drive on past it (after a full turn in a pocket with no
        # clear heading: out by the clearest one)
        return esc.command(rays, turn, speed)


# ------------------------------------------------------------------------ fixed manoeuvres
def sidestep_command(
    k: int, side: float, arc_steps: int, speed: float, turn_rate: float
) -> np.ndarray:
    """Control step ``k`` of a differential base's sidestep: two backward arcs of opposite
    curvature, ``arc_steps`` control steps each, then straight ahead.

    Args:
        k: the manoeuvre's control step (0 first).
        side: +1 a sidestep to the left (back-arc right, back-arc left, ahead), -1 to the right.
        arc_steps: control steps of each arc.
        speed: forward speed of the arcs and of the straight part (m/s).
        turn_rate: turn rate of the arcs (rad/s).

    Returns:
        The normalised command ``[v, omega]`` (float32; x :data:`MAX_SPEED`, :data:`MAX_TURN`).
    """
    n = arc_steps
    v, w = speed, turn_rate
    cmd = (-v, -side * w) if k < n else (-v, side * w) if k < 2 * n else (v, 0.0)
    return np.array([cmd[0] / MAX_SPEED, cmd[1] / MAX_TURN], dtype=np.float32)


def homing_sidestep(psi_deg: float, turn_round: int, sidestep_m: float, step_m: float) -> list[int]:
    """The homing learner's sidestep, as its discrete motions (0 forward, 1 left, 2 right):
    turn to the snapshot's heading + 90 degrees on ``psi_deg``'s side, forward ``sidestep_m``,
    turn back to the snapshot's heading.

    Args:
        psi_deg: the robot's heading off the snapshot's (deg, left positive).
        turn_round: turn motions of a half turn (180 degrees).
        sidestep_m: how far to drive sideways (m).
        step_m: how far one forward motion drives (m).
    """
    turn = 180.0 / max(1, turn_round)
    side = 1.0 if psi_deg > 0 else -1.0
    out = int(round(abs(side * 90.0 - psi_deg) / turn))
    back = int(round(90.0 / turn))
    first, second = (1, 2) if side > 0 else (2, 1)
    n = int(math.ceil(sidestep_m / step_m - 1e-6))
    return [first] * out + [0] * n + [second] * back


def homing_back_off(short_m: float, extra_m: float, turn_round: int, step_m: float) -> list[int]:
    """The homing learner's back-off past the home, as its discrete motions (0 forward, 1 left):
    turn round, forward the shortfall ``short_m`` + ``extra_m``, turn round again.

    Args:
        short_m: how much shorter the distance ahead is than at the home (m).
        extra_m: how much farther to drive (m).
        turn_round: turn motions of a half turn.
        step_m: how far one forward motion drives (m).
    """
    n = int(math.ceil((short_m + extra_m) / step_m - 1e-6))
    return [1] * turn_round + [0] * n + [1] * turn_round
