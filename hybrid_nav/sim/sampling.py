"""A seeded sampler of valid random worlds (scenario dicts), for testing where nothing was tuned.

Pure Python and numpy (no PyBullet): :func:`sample_scenario` draws one scenario from a seeded
``numpy.random.Generator`` and checks it with :func:`hybrid_nav.scenario.parse_scenario`, so
every sampled world passes the same validation a user's file does. World ``i`` of a run seeded
``S`` is drawn from seed ``S + i`` alone (:func:`world_seed`), so a world does not depend on
how many were asked for, and "sampler seeds 0-199" names exactly 200 worlds.

What is drawn (:class:`SamplerConfig`):

* the arena, each side independently in 4.5..10 m;
* the table anywhere at any yaw, its footprint at least 0.8 m from every wall, and its
  *docking area* (the floor in front of its face where the robot stages, turns and docks)
  inside the arena and free of every other body;
* the landmark: a named colour or a random saturated RGB;
* 0-6 obstacles, 0-4 distractors, 0-2 decoys (table-grey blocks lower than the table), each
  kept a robot's width clear of the others so the table stays reachable;
* distractor colours: about half are *near hues* of the landmark (orange or pink beside red,
  teal beside green or cyan...), the rest any hue. None is closer in hue to the landmark than
  :attr:`SamplerConfig.min_hue_separation` (OpenCV hue units, 0..180): the landmark detector
  accepts ``hue_tol = 12`` units either side of the landmark's hue, and 8 units more keep a
  distractor out of that window under shading and anti-aliased edges. A colour closer than that
  would be the landmark's colour to any camera: it is a decoy, not a distractor;
* distractor shapes: box, cylinder or sphere (:attr:`SamplerConfig.distractor_shapes`);
  optionally distractors of the landmark's own colour and decoys with a look-alike plate
  (:attr:`SamplerConfig.same_colour_p`, :attr:`SamplerConfig.lookalike_decoy_p`, off by default);
* the robot start is ``random`` (each episode draws a collision-free pose from its own seed).

:meth:`SamplerConfig.wide` switches on the wider ranges, each a field that defaults to off
(nothing more is drawn, so a default world is the same, byte for byte): sensor noise
(``noise_*``), table sizes (``table_size_range``), docking faces that look at a wall from
1.1-1.4 m (``tight_dock_p``), 0.6 m passages, long high walls near the table across the view
of its face (``long_walls``), arenas up to 14 m and clutter on the table top (``clutter``).
``hybrid-nav sample-worlds --wide`` and ``bench/bench_generalise.py --wide`` use it.
"""

from __future__ import annotations

import colorsys
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import Field

from hybrid_nav.config import Config
from hybrid_nav.perception.colours import NAMED_COLOURS, resolve_colour, rgb_to_hsv_target
from hybrid_nav.scenario import Scenario, _Rect, parse_scenario


class SamplerConfig(Config):
    """Bounds of the sampled worlds (metres, degrees, counts)."""

    arena_side_m: tuple[float, float] = Field(
        (4.5, 10.0), description="Range of each arena side, width and depth drawn apart (m)."
    )
    table_wall_margin_m: float = Field(
        0.8, description="Smallest gap between the table's footprint and any wall."
    )
    table_size: tuple[float, float, float] = Field(
        (0.6, 0.8, 0.45),
        description="The table's depth, width and height (m), as ``TableSpec``'s default.",
    )
    dock_area_depth_m: float = Field(
        1.4,
        description="Depth of the free floor in front of the table's face (staging at 0.5 m from "
        "the face, plus room for the base to turn there).",
    )
    dock_area_margin_m: float = Field(
        0.3, description="How much wider than the table the free docking area is, on each side."
    )
    dock_area_wall_margin_m: float = Field(
        0.1, description="Smallest gap between the free docking area and any wall (m)."
    )
    obstacles: tuple[int, int] = Field(
        (0, 6), description="Range (inclusive) of the number of box obstacles."
    )
    obstacle_size: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] = Field(
        ((0.2, 0.7), (0.2, 0.7), (0.3, 0.8)),
        description="Ranges of an obstacle's depth, width and height (m).",
    )
    distractors: tuple[int, int] = Field(
        (0, 4), description="Range (inclusive) of the number of coloured distractors."
    )
    distractor_size: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] = Field(
        ((0.2, 0.4), (0.2, 0.4), (0.4, 0.8)),
        description="Ranges of a distractor's depth, width and height (m).",
    )
    decoys: tuple[int, int] = Field(
        (0, 2), description="Range (inclusive) of the number of decoy stations."
    )
    decoy_height_m: tuple[float, float] = Field(
        (0.2, 0.35), description="Range of a decoy's height (m; lower than the table)."
    )
    passage_m: float = Field(
        0.7,
        description="Smallest gap between any two bodies on the floor (the base is 0.5 m wide).",
    )
    named_landmark_p: float = Field(
        0.5,
        description="Probability that the landmark is a named colour (else a random saturated "
        "RGB).",
    )
    near_hue_p: float = Field(
        0.5, description="Probability that a distractor takes a hue near the landmark's."
    )
    min_hue_separation: float = Field(
        20.0,
        description="OpenCV hue units (0..180) between a distractor's hue and the landmark's, at "
        "least.",
    )
    near_hue_band: float = Field(
        14.0, description="A near hue lies within this many units beyond ``min_hue_separation``."
    )
    distractor_shapes: tuple[str, ...] = Field(
        ("box", "cylinder", "sphere"),
        description="Shapes a distractor may take (a sphere's or cylinder's diameter is the "
        "smaller side of the footprint it was placed with).",
    )
    # Off by default.
    same_colour_p: float = Field(
        0.0,
        description="Probability that a distractor takes the landmark's own colour (another shape "
        "than the plate: only the outline tells them apart).",
    )
    # Off by default.
    lookalike_decoy_p: float = Field(
        0.0,
        description="Probability that a decoy carries a look-alike plate (``decoys[].landmark``).",
    )
    max_tries: int = Field(
        200,
        description="Placement attempts per object (and per arena) before a sampled world is given "
        "up.",
    )
    max_sim_seconds: float = Field(
        180.0, description="The sampled scenario's ``limits.max_sim_seconds``."
    )
    # The wider ranges (issue 22), off by default: None or 0 leaves a world as it was drawn
    # before they existed (byte for byte, since nothing more is drawn).
    noise_image: tuple[float, float] | None = Field(
        None,
        description="Range of the cameras' pixel noise std (8-bit levels); None: the "
        "scenario default (2).",
    )
    noise_rays_m: tuple[float, float] | None = Field(
        None, description="Range of the range rays' noise std (m); None: the scenario default."
    )
    noise_odometry: tuple[float, float] | None = Field(
        None, description="Range of the relative odometry error; None: the scenario default."
    )
    table_size_range: (
        tuple[tuple[float, float], tuple[float, float], tuple[float, float]] | None
    ) = Field(
        None,
        description="Ranges of the table's depth, width and height (m); None: the fixed "
        "``table_size``.",
    )
    tight_dock_p: float = Field(
        0.0,
        ge=0.0,
        le=1.0,
        description="Probability that the table's face looks at a wall from "
        "``tight_dock_m`` away (else it is placed anywhere).",
    )
    tight_dock_m: tuple[float, float] = Field(
        (1.1, 1.4),
        description="Range of the distance from a tight docking face to the wall it faces (m).",
    )
    long_walls: tuple[int, int] = Field(
        (0, 0),
        description="Range (inclusive) of the number of long walls standing near the "
        "table, across the view of its face.",
    )
    long_wall_length_m: tuple[float, float] = Field(
        (2.0, 4.0), description="Range of a long wall's length (m)."
    )
    long_wall_height_m: tuple[float, float] = Field(
        (1.2, 1.5), description="Range of a long wall's height (m; above the 1 m camera)."
    )
    long_wall_distance_m: tuple[float, float] = Field(
        (1.6, 3.0),
        description="Range of the distance from the table's centre to a long wall's centre (m).",
    )
    long_wall_end_margin_m: float = Field(
        0.8,
        description="Smallest gap between a long wall and any arena wall (m), so that no "
        "wall cuts the arena in two.",
    )
    clutter: tuple[int, int] = Field(
        (0, 0), description="Range (inclusive) of the number of objects on the table top."
    )
    clutter_size: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] = Field(
        ((0.04, 0.08), (0.04, 0.08), (0.08, 0.22)),
        description="Ranges of a clutter object's depth, width and height (m).",
    )

    @classmethod
    def wide(cls, **changes: Any) -> SamplerConfig:
        """The wider worlds of issue 22: noisy sensors (pixel noise 0-8, rays 0-0.02 m,
        odometry 0-0.04), tables 0.5-0.9 x 0.7-1.4 x 0.4-0.7 m, docking faces down to 1.1 m
        from a wall, passages down to 0.6 m, long walls up to 4 m near the table, arenas up to
        14 m and clutter on the table (``changes`` override any of these)."""
        base: dict[str, Any] = dict(
            arena_side_m=(4.5, 14.0),
            noise_image=(0.0, 8.0),
            noise_rays_m=(0.0, 0.02),
            noise_odometry=(0.0, 0.04),
            table_size_range=((0.5, 0.9), (0.7, 1.4), (0.4, 0.7)),
            tight_dock_p=0.3,
            passage_m=0.6,
            long_walls=(0, 2),
            obstacles=(0, 8),
            clutter=(0, 3),
            max_sim_seconds=240.0,
        )
        base.update(changes)
        return cls(**base)


def world_seed(seed: int, index: int) -> int:
    """The sampler seed of world ``index`` in a run seeded ``seed``: ``seed + index``."""
    return int(seed) + int(index)


def hue_distance(a: float, b: float) -> float:
    """Circular distance between two OpenCV hues (0..180)."""
    d = abs(a - b) % 180.0
    return min(d, 180.0 - d)


def _hsv_rgb(hue_cv: float, s: float, v: float) -> list[float]:
    r, g, b = colorsys.hsv_to_rgb((hue_cv % 180.0) / 180.0, s, v)
    return [round(float(c), 3) for c in (r, g, b)]


def _landmark_colour(rng: np.random.Generator, cfg: SamplerConfig) -> str | list[float]:
    if rng.random() < cfg.named_landmark_p:
        return str(rng.choice(list(NAMED_COLOURS)))
    return _hsv_rgb(rng.uniform(0, 180), rng.uniform(0.8, 0.92), rng.uniform(0.8, 0.92))


def _distractor_colour(
    rng: np.random.Generator, landmark_hue: float, cfg: SamplerConfig
) -> list[float]:
    """A saturated colour whose hue is at least ``min_hue_separation`` from the landmark's:
    near (just beyond the margin, either side) or anywhere else."""
    sep = cfg.min_hue_separation
    if rng.random() < cfg.near_hue_p:
        hue = landmark_hue + rng.choice([-1.0, 1.0]) * (sep + rng.uniform(0, cfg.near_hue_band))
    else:
        hue = landmark_hue + sep + rng.uniform(0, 180.0 - 2 * sep)
    return _hsv_rgb(hue, rng.uniform(0.6, 0.92), rng.uniform(0.7, 0.92))


def _inside(rect: _Rect, half_w: float, half_d: float, margin: float) -> bool:
    """Whether an oriented rectangle lies inside the arena with ``margin`` to every wall."""
    ex = rect._radius_along((1.0, 0.0))
    ey = rect._radius_along((0.0, 1.0))
    cx, cy = rect.centre
    return abs(cx) + ex <= half_w - margin and abs(cy) + ey <= half_d - margin


_WALL_NORMALS = ((1.0, 0.0, 180.0), (-1.0, 0.0, 0.0), (0.0, 1.0, -90.0), (0.0, -1.0, 90.0))
"""The arena walls as (outward normal x, y; the table yaw whose face looks at that wall)."""


def _sample_table(
    rng: np.random.Generator,
    half_w: float,
    half_d: float,
    cfg: SamplerConfig,
    size: tuple[float, float] | None = None,
    tight: bool = False,
) -> tuple[dict[str, Any], _Rect, _Rect] | None:
    """The table's pose (and its footprint and free docking area), or None after
    ``max_tries``. ``size``: its depth and width (default ``cfg.table_size``). ``tight``: its
    face looks at a wall (yaw within 15 degrees) from ``cfg.tight_dock_m`` away."""
    depth, width = size or cfg.table_size[:2]
    for _ in range(cfg.max_tries):
        if tight:
            nx, ny, yaw0 = _WALL_NORMALS[int(rng.integers(0, 4))]
            gap = float(rng.uniform(*cfg.tight_dock_m))
            yaw = yaw0 + float(rng.uniform(-15.0, 15.0))
            if nx:
                x = nx * (half_w - gap - depth / 2)
                y = float(rng.uniform(-half_d, half_d))
            else:
                x = float(rng.uniform(-half_w, half_w))
                y = ny * (half_d - gap - depth / 2)
        else:
            yaw = float(rng.uniform(-180.0, 180.0))
            x = float(rng.uniform(-half_w, half_w))
            y = float(rng.uniform(-half_d, half_d))
        table = _Rect((x, y), (depth, width), yaw)
        if not _inside(table, half_w, half_d, cfg.table_wall_margin_m):
            continue
        # the docking area: the floor in front of the face (the table's local -x side); a tight
        # dock's is as deep as its gap to the wall allows
        a = math.radians(yaw)
        area_depth = cfg.dock_area_depth_m
        if tight:
            area_depth = min(area_depth, cfg.tight_dock_m[0] - cfg.dock_area_wall_margin_m)
        along = depth / 2 + area_depth / 2
        centre = (x - along * math.cos(a), y - along * math.sin(a))
        area = _Rect(centre, (area_depth, width + 2 * cfg.dock_area_margin_m), yaw)
        if not _inside(area, half_w, half_d, cfg.dock_area_wall_margin_m):
            continue
        # the validator checks the table by its footprint circle
        r = 0.5 * math.hypot(depth, width)
        if abs(x) + r > half_w or abs(y) + r > half_d:
            continue
        spec = {"position": [round(x, 3), round(y, 3)], "yaw_deg": round(yaw, 2)}
        return spec, table, area
    return None


def _sample_long_wall(
    rng: np.random.Generator,
    half_w: float,
    half_d: float,
    table_spec: dict[str, Any],
    keep_clear: list[_Rect],
    cfg: SamplerConfig,
) -> dict[str, Any] | None:
    """A long, high, thin wall near the table, across the line of sight to its face (within
    90 degrees of the face's normal), so that most of the arena does not see the plate: clear
    of every body by ``passage_m`` and of the arena walls by ``long_wall_end_margin_m``."""
    tx, ty = table_spec["position"]
    face = math.radians(table_spec["yaw_deg"]) + math.pi  # the face's outward normal
    for _ in range(cfg.max_tries):
        length = float(rng.uniform(*cfg.long_wall_length_m))
        thick = float(rng.uniform(0.1, 0.2))
        height = float(rng.uniform(*cfg.long_wall_height_m))
        bearing = face + math.radians(float(rng.uniform(-90.0, 90.0)))
        dist = float(rng.uniform(*cfg.long_wall_distance_m))
        x, y = tx + dist * math.cos(bearing), ty + dist * math.sin(bearing)
        yaw = math.degrees(bearing)  # depth along the bearing: the wall's length across it
        size = [round(thick, 3), round(length, 3), round(height, 3)]
        x, y, yaw = round(x, 3), round(y, 3), round((yaw + 180.0) % 360.0 - 180.0, 2)
        rect = _Rect((x, y), tuple(size), yaw)
        if not _inside(rect, half_w, half_d, cfg.long_wall_end_margin_m):
            continue
        # the validator checks obstacles by their footprint circle
        r = 0.5 * math.hypot(size[0], size[1])
        if abs(x) + r > half_w or abs(y) + r > half_d:
            continue
        if math.dist((x, y), (tx, ty)) < r + 0.5 * math.hypot(*table_spec["_size"]):
            continue
        grown = _Rect((x, y), tuple(size), yaw, margin=cfg.passage_m / 2)
        if any(grown.overlaps(_grow(o, cfg.passage_m / 2)) for o in keep_clear):
            continue
        keep_clear.append(rect)
        return {"position": [x, y], "size": size, "yaw_deg": yaw}
    return None


def _place(
    rng: np.random.Generator,
    half_w: float,
    half_d: float,
    size: Sequence[float],
    yawed: bool,
    keep_clear: list[_Rect],
    cfg: SamplerConfig,
    table_centre: tuple[float, float],
    table_radius: float,
) -> tuple[_Rect, float] | None:
    """A free floor position for a body of ``size``: inside the arena, ``passage_m`` clear of
    every rectangle in ``keep_clear`` and of the table's footprint circle (as validated)."""
    radius = 0.5 * math.hypot(size[0], size[1]) + 0.01  # + rounding to mm
    for _ in range(cfg.max_tries):
        yaw = float(rng.uniform(-180.0, 180.0)) if yawed else 0.0
        x = float(rng.uniform(-half_w + radius, half_w - radius))
        y = float(rng.uniform(-half_d + radius, half_d - radius))
        if math.dist((x, y), table_centre) < radius + table_radius + 0.05:
            continue
        grown = _Rect((x, y), tuple(size), yaw, margin=cfg.passage_m / 2)
        if any(grown.overlaps(_grow(o, cfg.passage_m / 2)) for o in keep_clear):
            continue
        return _Rect((x, y), tuple(size), yaw), yaw
    return None


def _grow(rect: _Rect, margin: float) -> _Rect:
    out = _Rect(rect.centre, (0.0, 0.0), 0.0)
    out.half = (rect.half[0] + margin, rect.half[1] + margin)
    out.axes = rect.axes
    return out


def sample_world(rng: np.random.Generator, cfg: SamplerConfig | None = None) -> dict[str, Any]:
    """One random world (the ``world:`` mapping of a scenario), drawn from ``rng``."""
    cfg = cfg or SamplerConfig()
    # the wider ranges draw only when switched on: a default world is drawn as before
    table_size = tuple(cfg.table_size)
    if cfg.table_size_range is not None:
        table_size = tuple(round(float(rng.uniform(*b)), 3) for b in cfg.table_size_range)
    tight = cfg.tight_dock_p > 0 and bool(rng.random() < cfg.tight_dock_p)
    for _ in range(cfg.max_tries):
        w = float(rng.uniform(*cfg.arena_side_m))
        d = float(rng.uniform(*cfg.arena_side_m))
        placed = _sample_table(rng, w / 2, d / 2, cfg, (table_size[0], table_size[1]), tight)
        if placed is not None:
            break
    else:  # pragma: no cover - the bounds always admit a table
        raise RuntimeError("could not place the table")
    table_spec, table, area = placed
    if cfg.table_size_range is not None:
        table_spec["size"] = list(table_size)
    t_centre = table.centre
    t_radius = 0.5 * math.hypot(table_size[0], table_size[1])
    landmark = _landmark_colour(rng, cfg)
    lm_hue = rgb_to_hsv_target(resolve_colour(landmark))[0]
    keep_clear = [table, area]
    world: dict[str, Any] = {
        "arena": {"size": [round(w, 3), round(d, 3)]},
        "robot": {"start": "random"},
        "table": table_spec,
        "landmark": {"colour": landmark},
        "obstacles": [],
        "distractors": [],
        "decoys": [],
    }

    def size_from(bounds: Any) -> list[float]:
        return [round(float(rng.uniform(*b)), 3) for b in bounds]

    def place(size: list[float], yawed: bool) -> tuple[list[float], float] | None:
        """A free floor position for ``size`` (:func:`_place`), kept clear from then on:
        ``([x, y], yaw_deg)`` rounded as a scenario writes them, or None."""
        got = _place(rng, w / 2, d / 2, size, yawed, keep_clear, cfg, t_centre, t_radius)
        if got is None:
            return None
        rect, yaw = got
        keep_clear.append(rect)
        return [round(rect.centre[0], 3), round(rect.centre[1], 3)], round(yaw, 2)

    if cfg.long_walls[1] > 0:
        for _ in range(int(rng.integers(cfg.long_walls[0], cfg.long_walls[1] + 1))):
            got_wall = _sample_long_wall(
                rng, w / 2, d / 2, {**table_spec, "_size": table_size}, keep_clear, cfg
            )
            if got_wall is not None:
                world["obstacles"].append(got_wall)
    for _ in range(int(rng.integers(cfg.decoys[0], cfg.decoys[1] + 1))):
        size = [table_size[0], table_size[1], round(float(rng.uniform(*cfg.decoy_height_m)), 3)]
        if (got := place(size, True)) is not None:
            world["decoys"].append({"position": got[0], "yaw_deg": got[1], "size": size})
    for _ in range(int(rng.integers(cfg.obstacles[0], cfg.obstacles[1] + 1))):
        size = size_from(cfg.obstacle_size)
        if (got := place(size, True)) is not None:
            world["obstacles"].append({"position": got[0], "size": size, "yaw_deg": got[1]})
    for _ in range(int(rng.integers(cfg.distractors[0], cfg.distractors[1] + 1))):
        size = size_from(cfg.distractor_size)
        if (got := place(size, False)) is not None:
            world["distractors"].append(
                {"position": got[0], "colour": _distractor_colour(rng, lm_hue, cfg), "size": size}
            )
    _dress(world, landmark, cfg, rng.spawn(1)[0])
    _extras(world, table_size, cfg, rng)
    for key in ("obstacles", "distractors", "decoys"):
        if not world[key]:
            del world[key]
    return world


def _dress(
    world: dict[str, Any], landmark: Any, cfg: SamplerConfig, rng: np.random.Generator
) -> None:
    """Distractor shapes (and optionally the landmark's colour), look-alike decoy plates, drawn
    from their own generator so the layout of a seed does not depend on these options."""
    for d in world["distractors"]:
        shape = str(rng.choice(list(cfg.distractor_shapes)))
        if shape != "box":
            d["shape"] = shape
            diameter = min(d["size"][:2])  # shrink, never grow: stays where it was placed
            d["size"] = [diameter] * 3 if shape == "sphere" else [diameter, diameter, d["size"][2]]
        if rng.random() < cfg.same_colour_p:
            d["colour"] = landmark
    for dec in world["decoys"]:
        if rng.random() < cfg.lookalike_decoy_p:
            dec["landmark"] = True


def _extras(
    world: dict[str, Any],
    table_size: tuple[float, ...],
    cfg: SamplerConfig,
    rng: np.random.Generator,
) -> None:
    """Sensor noise and clutter on the table, when their ranges are switched on (nothing is
    drawn otherwise)."""
    noise = {}
    for key, bounds, digits in (
        ("image", cfg.noise_image, 2),
        ("rays_m", cfg.noise_rays_m, 4),
        ("odometry", cfg.noise_odometry, 4),
    ):
        if bounds is not None:
            noise[key] = round(float(rng.uniform(*bounds)), digits)
    if noise:
        world["robot"]["noise"] = noise
    if cfg.clutter[1] > 0:
        clutter = _sample_clutter(
            rng, table_size, int(rng.integers(cfg.clutter[0], cfg.clutter[1] + 1)), cfg
        )
        if clutter:
            world["clutter"] = clutter


def _sample_clutter(
    rng: np.random.Generator, table_size: tuple[float, ...], n: int, cfg: SamplerConfig
) -> list[dict[str, Any]]:
    """Up to ``n`` objects on the table top (offsets in the table frame as ``can.offset``),
    2 cm or more clear of the can (at its default offset), of each other and of the
    landmark's hood at the back; in front of the hood one may hide part of the plate."""
    from hybrid_nav.scenario import CAN_RADIUS_M, CanSpec, LandmarkSpec

    depth, width = table_size[0], table_size[1]
    can_back, can_lat = CanSpec().offset
    hood_depth = LandmarkSpec().size[0] + 0.06 + 0.01  # hood + stand + plate set-back, + 1 cm
    hood_half_w = LandmarkSpec().size[1] / 2 + 0.03 + 0.01
    can = _Rect((can_back, can_lat), (2 * CAN_RADIUS_M,) * 2, 0.0, margin=0.02)
    placed: list[_Rect] = []
    out: list[dict[str, Any]] = []
    for _ in range(n):
        for _ in range(cfg.max_tries):
            size = [round(float(rng.uniform(*b)), 3) for b in cfg.clutter_size]
            shape = "cylinder" if rng.random() < 0.5 else "box"
            fd, fw = (max(size[:2]),) * 2 if shape == "cylinder" else (size[0], size[1])
            back = round(float(rng.uniform(fd / 2 + 0.01, depth - fd / 2 - 0.01)), 3)
            lat = round(
                float(rng.uniform(-width / 2 + fw / 2 + 0.01, width / 2 - fw / 2 - 0.01)), 3
            )
            rect = _Rect((back, lat), (fd, fw), 0.0)
            hood = _Rect((depth - hood_depth / 2, 0.0), (hood_depth, 2 * hood_half_w), 0.0)
            if rect.overlaps(can) or rect.overlaps(hood):
                continue
            if any(rect.overlaps(_grow(o, 0.02)) for o in placed):
                continue
            placed.append(rect)
            out.append({"offset": [back, lat], "size": size, "shape": shape})
            break
    return out


def sample_scenario(
    seed: int,
    cfg: SamplerConfig | None = None,
    name: str | None = None,
    episodes: int = 1,
    controllers: dict[str, str] | None = None,
    tree: str | dict[str, Any] = "lecture",
) -> dict[str, Any]:
    """The scenario of sampler seed ``seed`` as a plain dict (YAML-ready), validated."""
    cfg = cfg or SamplerConfig()
    rng = np.random.default_rng(int(seed))
    data = {
        "name": name or f"sampled_{int(seed)}",
        "seed": int(seed),
        "world": sample_world(rng, cfg),
        "tree": tree,
        "controllers": dict(
            controllers or {"approach": "scripted", "dock": "scripted", "grasp": "ik"}
        ),
        "episodes": int(episodes),
        "limits": {"max_sim_seconds": float(cfg.max_sim_seconds)},
    }
    parse_scenario(data, f"<sampled world {seed}>")  # a sampler bug is a ScenarioError here
    return data


def sample_scenarios(
    n: int, seed: int, cfg: SamplerConfig | None = None, **kwargs: Any
) -> list[dict[str, Any]]:
    """``n`` scenarios: world ``i`` from sampler seed ``seed + i``."""
    return [sample_scenario(world_seed(seed, i), cfg, **kwargs) for i in range(int(n))]


def to_scenario(data: dict[str, Any]) -> Scenario:
    return parse_scenario(data, f"<{data.get('name', 'sampled')}>")


def scenario_yaml(data: dict[str, Any]) -> str:
    """The scenario as YAML (short lists inline), with a header naming its sampler seed."""
    body = yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)
    return f"# sampled by hybrid-nav sample-worlds (sampler seed {data['seed']})\n{body}"


def write_scenarios(scenarios: list[dict[str, Any]], out: str | Path) -> list[Path]:
    """Write each scenario to ``out/NAME.yaml`` (atomically)."""
    from hybrid_nav.fileio import atomic_write_text

    out = Path(out)
    paths = []
    for data in scenarios:
        path = out / f"{data['name']}.yaml"
        atomic_write_text(path, scenario_yaml(data))
        paths.append(path)
    return paths


__all__ = [
    "SamplerConfig",
    "hue_distance",
    "sample_scenario",
    "sample_scenarios",
    "sample_world",
    "scenario_yaml",
    "to_scenario",
    "world_seed",
    "write_scenarios",
]
