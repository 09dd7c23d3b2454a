"""One PyBullet world built from a scenario's ``world:`` part.

A walled arena (origin at the centre), a solid table carrying the coloured landmark and a can
(radius 3 cm, height 12 cm), box obstacles, coloured distractors (boxes, upright cylinders or
spheres), decoys (table-grey blocks, lower than the table: false-positive docking stations,
optionally carrying a look-alike plate in a hood) and the robot. Headless by default
(``p.DIRECT``); ``gui=True`` opens a window. The world owns the simulation clock, and the
physical side of the faults (``hybrid_nav.sim.faults``): a push on the base, the occluding
panel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pybullet as p
from pydantic import Field

from hybrid_nav.config import Config
from hybrid_nav.perception.colours import resolve_colour, rgb_to_hsv_target
from hybrid_nav.scenario import WorldSpec
from hybrid_nav.sim.assets import GEOMETRY
from hybrid_nav.sim.robot import Robot
from hybrid_nav.sim.sensors import SensorNoise

CAN_RADIUS = 0.03
CAN_HEIGHT = 0.12
CAN_MASS = 0.25
FLOOR_RGBA = (0.55, 0.55, 0.55, 1.0)
WALL_RGBA = (0.78, 0.78, 0.76, 1.0)
TABLE_RGBA = (0.52, 0.48, 0.45, 1.0)
OBSTACLE_RGBA = (0.35, 0.35, 0.38, 1.0)
CAN_RGBA = (0.85, 0.85, 0.88, 1.0)
CLUTTER_RGBA = (0.25, 0.45, 0.75, 1.0)


class WorldConfig(Config):
    """Physics settings. 120 Hz with 20 solver iterations keeps grasps stable and runs fast."""

    physics_hz: float = Field(120.0, description="Physics steps per simulated second.")
    solver_iterations: int = Field(
        20, description="PyBullet constraint solver iterations per step."
    )
    gravity: float = Field(-9.81, description="Gravity along z (m/s^2).")


@dataclass
class TableFrame:
    """The table's pose and size, and the docking geometry derived from it."""

    x: float
    y: float
    yaw: float
    depth: float
    width: float
    height: float

    def to_world(self, lx: float, ly: float) -> tuple[float, float]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return self.x + c * lx - s * ly, self.y + s * lx + c * ly

    def to_local(self, wx: float, wy: float) -> tuple[float, float]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = wx - self.x, wy - self.y
        return c * dx + s * dy, -s * dx + c * dy

    def docked_pose(self, base_half_length: float, gap: float = 0.02) -> tuple[float, float, float]:
        """Base pose facing the table's front (its local -x side), ``gap`` metres from the edge."""
        lx = -(self.depth / 2 + gap + base_half_length)
        x, y = self.to_world(lx, 0.0)
        return x, y, self.yaw


POSTER_HUE_CLEARANCE = 30.0
"""Poster hues keep this far (OpenCV hue units, 0..180) from the landmark's hue, so the
landmark detector (hue tolerance 12) never takes a poster for the landmark."""


def poster_layout(
    spec: WorldSpec,
) -> list[
    tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]
]:
    """The posters of ``spec.arena.posters`` as (centre, box size, rgb), drawn from its seed.

    Each poster picks a wall (weighted by the wall's length), a place along it, a width and a
    height (inside the wall), and a saturated colour whose hue keeps
    :data:`POSTER_HUE_CLEARANCE` from the landmark's. Later posters lie a little proud of
    earlier ones, so overlaps render cleanly.
    """
    ps, arena = spec.arena.posters, spec.arena
    if ps.count == 0:
        return []
    rng = np.random.default_rng(ps.seed)
    w, d = arena.size
    h_wall = float(arena.wall_height)
    land_hue = rgb_to_hsv_target(resolve_colour(spec.landmark.colour))[0]
    out = []
    for i in range(ps.count):
        wall = int(rng.choice(4, p=np.array([w, w, d, d]) / (2 * (w + d))))
        length = w if wall < 2 else d
        width = min(float(rng.uniform(*ps.width_m)), length)
        height = min(float(rng.uniform(*ps.height_m)), max(0.05, h_wall - 0.04))
        along = float(rng.uniform(-length / 2 + width / 2, length / 2 - width / 2))
        z_lo = 0.02 + height / 2
        z = float(rng.uniform(z_lo, max(z_lo, h_wall - 0.02 - height / 2)))
        rgb = _poster_colour(rng, land_hue)
        t = 0.004 + 0.001 * i  # thickness: proud of the wall, later posters in front
        if wall == 0:  # north (+y) wall, inner face at y = d/2
            centre, size = (along, d / 2 - t / 2, z), (width, t, height)
        elif wall == 1:  # south (-y)
            centre, size = (along, -d / 2 + t / 2, z), (width, t, height)
        elif wall == 2:  # east (+x)
            centre, size = (w / 2 - t / 2, along, z), (t, width, height)
        else:  # west (-x)
            centre, size = (-w / 2 + t / 2, along, z), (t, width, height)
        out.append((centre, size, rgb))
    return out


def _poster_colour(rng: np.random.Generator, land_hue: float) -> tuple[float, float, float]:
    """A saturated colour whose hue keeps :data:`POSTER_HUE_CLEARANCE` from ``land_hue``."""
    import colorsys

    while True:  # rejection sampling, seeded
        hue = float(rng.uniform(0.0, 180.0))
        gap = abs(hue - land_hue) % 180.0
        if min(gap, 180.0 - gap) >= POSTER_HUE_CLEARANCE:
            break
    sat, val = float(rng.uniform(0.55, 1.0)), float(rng.uniform(0.45, 1.0))
    r, g, b = colorsys.hsv_to_rgb(hue / 180.0, sat, val)
    return float(r), float(g), float(b)


def rug_layout(
    spec: WorldSpec,
) -> list[
    tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]
]:
    """The rugs of ``spec.arena.rugs`` as (centre, box size, rgb), drawn from its seed: a place
    on the floor inside the walls, two sides, a yaw-free rectangle, a colour as the posters'.
    Later rugs lie a little above earlier ones."""
    rs, arena = spec.arena.rugs, spec.arena
    if rs.count == 0:
        return []
    rng = np.random.default_rng(rs.seed)
    w, d = arena.size
    land_hue = rgb_to_hsv_target(resolve_colour(spec.landmark.colour))[0]
    out = []
    for i in range(rs.count):
        sx = min(float(rng.uniform(*rs.width_m)), w)
        sy = min(float(rng.uniform(*rs.height_m)), d)
        x = float(rng.uniform(-w / 2 + sx / 2, w / 2 - sx / 2))
        y = float(rng.uniform(-d / 2 + sy / 2, d / 2 - sy / 2))
        t = 0.001 + 0.0002 * i
        out.append(((x, y, t / 2), (sx, sy, t), _poster_colour(rng, land_hue)))
    return out


@dataclass
class Bodies:
    floor: int = -1
    walls: list[int] = field(default_factory=list)
    table: int = -1
    landmark: int = -1
    landmark_hood: list[int] = field(default_factory=list)
    can: int = -1
    obstacles: list[int] = field(default_factory=list)
    distractors: list[int] = field(default_factory=list)
    clutter: list[int] = field(default_factory=list)
    decoys: list[int] = field(default_factory=list)
    decoy_landmarks: list[int] = field(default_factory=list)
    """Look-alike plates on decoys (``decoys[].landmark``), in their own hoods."""
    decoy_hoods: list[int] = field(default_factory=list)
    posters: list[int] = field(default_factory=list)
    """Coloured posters on the walls and rugs on the floor (visual only, ``arena.posters``,
    ``arena.rugs``)."""
    panel: int = -1
    """The occluding panel of an ``occlude`` fault (parked below the floor when not in use)."""


class World:
    """The simulated world: bodies, robot, clock. Every random choice takes a Generator."""

    def __init__(
        self, spec: WorldSpec, config: WorldConfig | None = None, gui: bool = False
    ) -> None:
        self.spec = spec
        self.config = config or WorldConfig()
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        c = self.client
        p.resetSimulation(physicsClientId=c)
        p.setGravity(0, 0, self.config.gravity, physicsClientId=c)
        self.dt = 1.0 / self.config.physics_hz
        p.setPhysicsEngineParameter(
            fixedTimeStep=self.dt,
            numSolverIterations=self.config.solver_iterations,
            deterministicOverlappingPairs=1,
            physicsClientId=c,
        )
        if gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=c)
        self.bodies = Bodies()
        self.landmark_rgb = resolve_colour(spec.landmark.colour)
        t = spec.table
        self.table = TableFrame(
            t.position[0], t.position[1], math.radians(t.yaw_deg), t.size[0], t.size[1], t.size[2]
        )
        self._build_static()
        rs = spec.robot
        self.robot = Robot(
            c,
            replace(GEOMETRY, base=rs.base),
            SensorNoise(rs.noise.rays_m, rs.noise.image, rs.noise.odometry),
            np.random.default_rng(0),
        )
        cam = getattr(rs, "camera", None)
        if cam is not None and cam.kind == "pan_tilt":
            self.robot.mount_pan_tilt(cam.platform, cam.height_m)
        self.steps = 0
        self._push: tuple[np.ndarray, int] | None = None  # (world force, last step)
        offset = spec.can.offset
        self._can_offset = (0.15, 0.0) if offset == "random" else tuple(offset)
        self.place_can()

    # ------------------------------------------------------------------------------- building
    def _box(
        self,
        size: tuple[float, float, float],
        pos: tuple[float, float, float],
        rgba: tuple[float, float, float, float],
        yaw: float = 0.0,
        mass: float = 0.0,
    ) -> int:
        half = [s / 2 for s in size]
        c = self.client
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=c)
        return p.createMultiBody(
            mass,
            col,
            vis,
            basePosition=pos,
            baseOrientation=p.getQuaternionFromEuler([0, 0, yaw]),
            physicsClientId=c,
        )

    def _build_static(self) -> None:
        s = self.spec
        w, d = s.arena.size
        h = s.arena.wall_height
        b = self.bodies
        b.floor = self._box((w + 1.0, d + 1.0, 0.1), (0, 0, -0.05), FLOOR_RGBA)
        th = 0.1
        b.walls = [
            self._box((w + 2 * th, th, h), (0, d / 2 + th / 2, h / 2), WALL_RGBA),
            self._box((w + 2 * th, th, h), (0, -d / 2 - th / 2, h / 2), WALL_RGBA),
            self._box((th, d, h), (w / 2 + th / 2, 0, h / 2), WALL_RGBA),
            self._box((th, d, h), (-w / 2 - th / 2, 0, h / 2), WALL_RGBA),
        ]
        b.posters = [self._poster(*poster) for poster in poster_layout(s) + rug_layout(s)]
        t = self.table
        b.table = self._box(
            (t.depth, t.width, t.height), (t.x, t.y, t.height / 2), TABLE_RGBA, yaw=t.yaw
        )
        b.landmark, b.landmark_hood = self._build_landmark(t)
        self.landmark_setback = self._plate_x(t) + t.depth / 2
        """How far the plate stands behind the table's front face (m)."""
        for ob in s.obstacles:
            b.obstacles.append(
                self._box(
                    ob.size,
                    (ob.position[0], ob.position[1], ob.size[2] / 2),
                    OBSTACLE_RGBA,
                    yaw=math.radians(ob.yaw_deg),
                )
            )
        for dec in s.decoys:  # false-positive docking stations: table-grey, lower
            b.decoys.append(
                self._box(
                    dec.size,
                    (dec.position[0], dec.position[1], dec.size[2] / 2),
                    TABLE_RGBA,
                    yaw=math.radians(dec.yaw_deg),
                )
            )
            if dec.landmark:  # a look-alike plate in a hood, on the decoy's lower top
                frame = TableFrame(
                    dec.position[0],
                    dec.position[1],
                    math.radians(dec.yaw_deg),
                    dec.size[0],
                    dec.size[1],
                    dec.size[2],
                )
                plate, hood = self._build_landmark(frame)
                b.decoy_landmarks.append(plate)
                b.decoy_hoods.extend(hood)
        for dis in s.distractors:
            rgb = resolve_colour(dis.colour)
            b.distractors.append(self._shape(dis.shape, dis.size, dis.position, (*rgb, 1.0)))
        t = self.table
        for item in s.clutter:  # objects on the table top, in the table frame
            xy = t.to_world(-t.depth / 2 + item.offset[0], item.offset[1])
            b.clutter.append(
                self._shape(item.shape, item.size, xy, CLUTTER_RGBA, z0=t.height, yaw=t.yaw)
            )
        c = self.client
        col = p.createCollisionShape(
            p.GEOM_CYLINDER, radius=CAN_RADIUS, height=CAN_HEIGHT, physicsClientId=c
        )
        vis = p.createVisualShape(
            p.GEOM_CYLINDER,
            radius=CAN_RADIUS,
            length=CAN_HEIGHT,
            rgbaColor=CAN_RGBA,
            physicsClientId=c,
        )
        b.can = p.createMultiBody(CAN_MASS, col, vis, basePosition=[0, 0, 1], physicsClientId=c)
        p.changeDynamics(
            b.can,
            -1,
            lateralFriction=1.2,
            spinningFriction=0.005,
            rollingFriction=0.0005,
            physicsClientId=c,
        )

    def _poster(
        self,
        centre: tuple[float, float, float],
        size: tuple[float, float, float],
        rgb: tuple[float, float, float],
    ) -> int:
        """A visual-only box (no collision shape: rays, bumper and contacts ignore it)."""
        c = self.client
        vis = p.createVisualShape(
            p.GEOM_BOX, halfExtents=[v / 2 for v in size], rgbaColor=(*rgb, 1.0), physicsClientId=c
        )
        return p.createMultiBody(0.0, -1, vis, basePosition=centre, physicsClientId=c)

    def _shape(
        self,
        shape: str,
        size: tuple[float, float, float],
        xy: tuple[float, float],
        rgba: tuple[float, float, float, float],
        z0: float = 0.0,
        yaw: float = 0.0,
    ) -> int:
        """A static box, upright cylinder or sphere standing at height ``z0`` (the floor) at
        ``xy``."""
        if shape == "box":
            return self._box(size, (xy[0], xy[1], z0 + size[2] / 2), rgba, yaw=yaw)
        c = self.client
        if shape == "cylinder":
            r, h = max(size[0], size[1]) / 2, size[2]
            col = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=h, physicsClientId=c)
            vis = p.createVisualShape(
                p.GEOM_CYLINDER, radius=r, length=h, rgbaColor=rgba, physicsClientId=c
            )
            z = h / 2
        else:
            r = max(size) / 2
            col = p.createCollisionShape(p.GEOM_SPHERE, radius=r, physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_SPHERE, radius=r, rgbaColor=rgba, physicsClientId=c)
            z = r
        return p.createMultiBody(
            0.0, col, vis, basePosition=(xy[0], xy[1], z0 + z), physicsClientId=c
        )

    _PLATE = 0.02
    _STAND = 0.04

    def _plate_x(self, t: TableFrame) -> float:
        """The plate's centre along the frame's x (a hair off the stand: no coplanar faces)."""
        return t.depth / 2 - 0.02 - self._STAND - self._PLATE / 2 - 0.003

    def _build_landmark(self, t: TableFrame) -> tuple[int, list[int]]:
        """A coloured plate facing the front of ``t`` (the table, or a decoy carrying a
        look-alike), set back in a grey hood.

        The hood's side panels make the plate visible only from the front half-plane (fading
        out beyond about 60 degrees off the table's normal), so a robot that sees the landmark
        is in front of the table, where it can dock.
        """
        depth, lw, lh = self.spec.landmark.size
        plate = self._PLATE
        back = t.depth / 2 - 0.02  # the stand's back face, in table coordinates
        stand = self._STAND
        lx = self._plate_x(t)
        x_plate, y_plate = t.to_world(lx, 0.0)
        landmark = self._box(
            (plate, lw - 0.006, lh),
            (x_plate, y_plate, t.height + lh / 2),
            (*self.landmark_rgb, 1.0),
            yaw=t.yaw,
        )
        hood_h = lh + 0.03
        sx, sy = t.to_world(back - stand / 2, 0.0)
        hood = [
            self._box(
                (stand, lw + 0.06, hood_h), (sx, sy, t.height + hood_h / 2), TABLE_RGBA, yaw=t.yaw
            )
        ]
        # a roof, so the plate's top edge does not show from the side
        rx, ry = t.to_world(back - (depth + stand) / 2, 0.0)
        hood.append(
            self._box(
                (depth + stand, lw + 0.06, 0.02),
                (rx, ry, t.height + hood_h + 0.01),
                TABLE_RGBA,
                yaw=t.yaw,
            )
        )
        lx_panel = back - stand - depth / 2
        for side in (-1, 1):
            px, py = t.to_world(lx_panel, side * (lw / 2 + 0.015))
            hood.append(
                self._box(
                    (depth, 0.03, hood_h), (px, py, t.height + hood_h / 2), TABLE_RGBA, yaw=t.yaw
                )
            )
        return landmark, hood

    @property
    def landmark_centre(self) -> np.ndarray:
        pos, _ = p.getBasePositionAndOrientation(self.bodies.landmark, physicsClientId=self.client)
        return np.array(pos)

    @property
    def static_bodies(self) -> list[int]:
        b = self.bodies
        return [
            *b.walls,
            b.table,
            b.landmark,
            *b.landmark_hood,
            *b.obstacles,
            *b.distractors,
            *b.decoys,
            *b.decoy_landmarks,
            *b.decoy_hoods,
            *b.clutter,
        ]

    @property
    def decoy_frames(self) -> list[TableFrame]:
        """Each decoy's pose and size, as a :class:`TableFrame` (for scoring dockings)."""
        return [
            TableFrame(d.position[0], d.position[1], math.radians(d.yaw_deg), *d.size)
            for d in self.spec.decoys
        ]

    # ------------------------------------------------------------------------------- faults
    def push(self, force_xy: tuple[float, float], duration_s: float) -> None:
        """Push the base with a horizontal world-frame force (N) for ``duration_s`` sim seconds
        (applied at every physics step, as PyBullet clears external forces after each)."""
        last = self.steps + max(1, int(round(duration_s / self.dt)))
        self._push = (np.array([force_xy[0], force_xy[1], 0.0]), last)

    def show_panel(
        self, centre: tuple[float, float], yaw: float, size: tuple[float, float, float]
    ) -> None:
        """Stand the opaque (and solid) occluding panel at ``centre``, facing ``yaw``."""
        c = self.client
        if self.bodies.panel < 0:
            self.bodies.panel = self._box(size, (0.0, 0.0, -5.0), WALL_RGBA)
        p.resetBasePositionAndOrientation(
            self.bodies.panel,
            (centre[0], centre[1], size[2] / 2),
            p.getQuaternionFromEuler([0, 0, yaw]),
            physicsClientId=c,
        )

    def hide_panel(self) -> None:
        if self.bodies.panel >= 0:
            p.resetBasePositionAndOrientation(
                self.bodies.panel, (0.0, 0.0, -5.0), (0, 0, 0, 1), physicsClientId=self.client
            )

    # ------------------------------------------------------------------------------- can
    def place_can(self, offset: tuple[float, float] | None = None) -> np.ndarray:
        """Put the can upright on the table: ``offset`` = (behind front edge, lateral) metres."""
        if offset is not None:
            self._can_offset = offset
        back, lat = self._can_offset
        t = self.table
        x, y = t.to_world(-t.depth / 2 + back, lat)
        pos = [x, y, t.height + CAN_HEIGHT / 2 + 1e-4]
        p.resetBasePositionAndOrientation(
            self.bodies.can, pos, [0, 0, 0, 1], physicsClientId=self.client
        )
        p.resetBaseVelocity(self.bodies.can, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)
        return np.array(pos)

    def random_can_offset(self, rng: np.random.Generator) -> tuple[float, float]:
        """A can placement within the arm's reach from the docked pose, 2 cm clear of the
        clutter on the table."""
        for _ in range(200):
            back, lat = float(rng.uniform(0.08, 0.24)), float(rng.uniform(-0.15, 0.15))
            if all(
                abs(back - c.offset[0]) > c.footprint()[0] / 2 + CAN_RADIUS + 0.02
                or abs(lat - c.offset[1]) > c.footprint()[1] / 2 + CAN_RADIUS + 0.02
                for c in self.spec.clutter
            ):
                return back, lat
        return back, lat

    def can_position(self) -> np.ndarray:
        pos, _ = p.getBasePositionAndOrientation(self.bodies.can, physicsClientId=self.client)
        return np.array(pos)

    def can_lift_height(self) -> float:
        """How far the can's bottom is above the table top (m)."""
        return float(self.can_position()[2] - CAN_HEIGHT / 2 - self.table.height)

    # ------------------------------------------------------------------------------- clock
    @property
    def time(self) -> float:
        """Simulated seconds since the world was built (or reset)."""
        return self.steps * self.dt

    def step(self, n: int = 1) -> None:
        robot = self.robot
        for _ in range(n):
            if self._push is not None:
                force, last = self._push
                if self.steps >= last:
                    self._push = None
                else:
                    at = robot.base_com()
                    p.applyExternalForce(
                        robot.body,
                        robot.base_link,
                        force.tolist(),
                        at.tolist(),
                        p.WORLD_FRAME,
                        physicsClientId=self.client,
                    )
            p.stepSimulation(physicsClientId=self.client)
            robot.after_step(self.dt)  # encoders and wheel speed ramps tick with the physics
            self.steps += 1

    def seed_sensors(self, rng: np.random.Generator) -> None:
        """Draw the robot's sensor noise (and its wheel miscalibration) from ``rng``."""
        self.robot.sensors.reseed(rng)

    def reset_clock(self) -> None:
        self.steps = 0

    # ------------------------------------------------------------------------------- poses
    def robot_in_collision(self, margin: float = 0.05) -> bool:
        """Whether the robot is within ``margin`` of any static body or the can."""
        c = self.client
        p.performCollisionDetection(physicsClientId=c)
        for body in [*self.static_bodies, self.bodies.can]:
            if p.getClosestPoints(self.robot.body, body, margin, physicsClientId=c):
                return True
        return False

    def random_robot_pose(
        self,
        rng: np.random.Generator,
        clearance: float = 0.1,
        max_tries: int = 500,
        reset_odometry: bool = True,
    ) -> tuple[float, float, float]:
        """A collision-free base pose, uniform over the arena (landmark not guaranteed visible).
        ``reset_odometry=False``: the robot's odometry does not learn it was moved (kidnap)."""
        w, d = self.spec.arena.size
        r = self.robot.geometry.footprint_radius
        for _ in range(max_tries):
            x = float(rng.uniform(-w / 2 + r, w / 2 - r))
            y = float(rng.uniform(-d / 2 + r, d / 2 - r))
            yaw = float(rng.uniform(-math.pi, math.pi))
            self.robot.reset_pose(x, y, yaw, reset_odometry=reset_odometry)
            if not self.robot_in_collision(clearance):
                return x, y, yaw
        raise RuntimeError("could not find a collision-free robot pose: arena too cluttered")

    def reset_robot(self, rng: np.random.Generator) -> tuple[float, float, float]:
        """Place the robot as the scenario's ``robot.start`` says."""
        start = self.spec.robot.start
        if start == "random":
            return self.random_robot_pose(rng)
        x, y, yaw_deg = start
        self.robot.reset_pose(x, y, math.radians(yaw_deg))
        return x, y, math.radians(yaw_deg)

    def landmark_bearing(self) -> tuple[float, float]:
        """Ground truth: bearing (deg, robot frame) and horizontal distance from the omni camera."""
        cam, _ = self.robot.link_pose(self.robot.omni_link)
        lm = self.landmark_centre
        _, _, yaw = self.robot.pose()
        dx, dy = lm[0] - cam[0], lm[1] - cam[1]
        b = math.degrees(math.atan2(dy, dx) - yaw)
        return (b + 180.0) % 360.0 - 180.0, math.hypot(dx, dy)

    def close(self) -> None:
        if self.client >= 0:
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass
            self.client = -1

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
