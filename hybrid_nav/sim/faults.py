"""Faults the world makes during an episode (a scenario's ``faults:`` list).

The runner calls :meth:`FaultInjector.update` once per tick with the episode's phase segments
(``name``, ``start_s``, ``end_s``: what the behaviours recorded). A fault fires once, the first
time a segment of its ``phase`` has been running for ``after_s`` simulated seconds, and acts on
the world only (never on a behaviour's decisions):

* ``kidnap``: the robot is teleported to a random collision-free pose (the injector's own
  seeded generator, so the episode's other random choices are unchanged);
* ``push``: a horizontal force of ``force_n`` N on the base for ``duration_s`` s, from
  ``direction_deg`` in the robot frame at the moment it fires;
* ``occlude``: an opaque, solid panel stands between the robot and the landmark for
  ``duration_s`` s (``OCCLUDER_DISTANCE_M`` from the robot's mast camera, or half way when the
  landmark is nearer, but clear of the robot), then is taken away;
* ``camera_dropout``: both cameras give black images for ``duration_s`` s.

Each fired fault is logged as ``{kind, phase, t_s, params}`` (plus what it did: the kidnap's
target pose, the push's world-frame force and, ground truth for figures, how far it moved the
base ``moved_m``, measured ``PUSH_SETTLE_S`` after the push) for ``results.json``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hybrid_nav.scenario import FaultSpec
from hybrid_nav.sim.world import World

PUSH_SETTLE_S = 0.5
OCCLUDER_DISTANCE_M = 0.9
OCCLUDER_SIZE = (0.04, 0.9, 1.4)
"""Thickness, width and height (m) of the occluding panel: taller than the mast camera."""


@dataclass
class _Pending:
    spec: FaultSpec
    fired: bool = False
    ends_at: float | None = None


@dataclass
class FaultInjector:
    """Fires a scenario's faults into a :class:`World` by phase and simulated time."""

    world: World
    specs: list[FaultSpec]
    rng: np.random.Generator
    log: list[dict[str, Any]] = field(default_factory=list)
    _pending: list[_Pending] = field(default_factory=list, init=False)
    _push_from: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        self._pending = [_Pending(s) for s in self.specs]

    def update(self, segments: list[Any]) -> None:
        """Fire due faults and end the ones whose duration is over (call once per tick)."""
        t = self.world.time
        for f in self._pending:
            if f.fired:
                if f.ends_at is not None and t >= f.ends_at - 1e-9:
                    self._end(f.spec)
                    f.ends_at = None
                continue
            running = [s for s in segments if s.name == f.spec.phase and s.end_s is None]
            if running and t - running[-1].start_s >= f.spec.after_s - 1e-9:
                f.fired = True
                self.log.append(
                    {
                        "kind": f.spec.kind,
                        "phase": f.spec.phase,
                        "t_s": round(t, 4),
                        "params": f.spec.params(),
                        **self._fire(f.spec),
                    }
                )
                if f.spec.duration_s is not None:
                    # a push is scored (how far it moved the base) once the base has settled
                    f.ends_at = (
                        t + f.spec.duration_s + (PUSH_SETTLE_S if f.spec.kind == "push" else 0.0)
                    )

    @property
    def first_fault_s(self) -> float | None:
        return self.log[0]["t_s"] if self.log else None

    def _fire(self, spec: FaultSpec) -> dict[str, Any]:
        w = self.world
        robot = w.robot
        if spec.kind == "kidnap":
            # the odometry does not learn of the teleport: a kidnapped robot does not know
            x, y, yaw = w.random_robot_pose(self.rng, clearance=0.15, reset_odometry=False)
            return {"to": [round(x, 3), round(y, 3), round(math.degrees(yaw), 1)]}
        if spec.kind == "push":
            # FaultSpec requires these of a push
            assert (
                spec.direction_deg is not None
                and spec.force_n is not None
                and spec.duration_s is not None
            )
            x, y, yaw = robot.pose()
            self._push_from = (x, y)
            a = yaw + math.radians(float(spec.direction_deg))
            f = float(spec.force_n)
            force = (f * math.cos(a), f * math.sin(a))
            w.push(force, float(spec.duration_s))
            return {"force_xy_n": [round(force[0], 2), round(force[1], 2)]}
        if spec.kind == "occlude":
            cam, _ = robot.link_pose(robot.omni_link)
            lm = w.landmark_centre
            dx, dy = float(lm[0] - cam[0]), float(lm[1] - cam[1])
            dist = math.hypot(dx, dy)
            # never closer than 0.65 m: the base's far corner is 0.61 m from the mast camera
            along = max(0.65, min(OCCLUDER_DISTANCE_M, 0.5 * dist))
            ux, uy = (dx / dist, dy / dist) if dist > 1e-6 else (1.0, 0.0)
            centre = (float(cam[0]) + ux * along, float(cam[1]) + uy * along)
            w.show_panel(centre, math.atan2(uy, ux), OCCLUDER_SIZE)
            return {"panel_xy": [round(centre[0], 3), round(centre[1], 3)]}
        if spec.kind == "camera_dropout":
            robot.camera_blind = True
            return {}
        raise ValueError(f"unknown fault kind {spec.kind!r}")  # pragma: no cover

    def _end(self, spec: FaultSpec) -> None:
        if spec.kind == "push":  # ground truth, for figures: how far the push moved the base
            x, y, _ = self.world.robot.pose()
            entry = next(e for e in reversed(self.log) if e["kind"] == "push")
            entry["moved_m"] = round(math.dist((x, y), self._push_from), 3)
        elif spec.kind == "occlude":
            self.world.hide_panel()
        elif spec.kind == "camera_dropout":
            self.world.robot.camera_blind = False


__all__ = ["OCCLUDER_DISTANCE_M", "OCCLUDER_SIZE", "FaultInjector"]
