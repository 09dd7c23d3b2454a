"""The scenario schema (pydantic, strict) and a loader whose errors name file, key path and line.

A scenario file is YAML::

    name: lecture
    seed: 0
    world:
      arena: {size: [6.0, 6.0]}
      robot: {start: random}            # or [x, y, yaw_deg]
      # robot: {camera: {kind: pan_tilt, platform: aibo, height_m: 0.25}}   # a pan/tilt camera
      table: {position: [2.0, 0.0], yaw_deg: 0}
      landmark: {colour: red}
      obstacles: [{position: [0.5, 1.0], size: [0.4, 0.4, 0.5]}]
      distractors: [{position: [-1.5, -2.0], colour: blue}]
    tree: lecture
    controllers: {approach: scripted, dock: scripted, grasp: ik}
    # or, a learned controller:   approach: actor_critic   (its shipped checkpoint), or
    #   approach: {name: actor_critic, checkpoint: PATH, learning: true}
    success: can_lifted               # or tree, docked, {at_pose: {x: 1, y: 0}}, a list (all)
    episodes: 10
    limits: {max_sim_seconds: 180}

Every user mistake raises :class:`ScenarioError`, whose message is one line:
``FILE: KEY.PATH (line N): what was expected``.

The package holds three modules: :mod:`~hybrid_nav.scenario.schema` (the pydantic models and
:func:`parse_scenario`), :mod:`~hybrid_nav.scenario.geometry` (footprints, the separating-axis
overlap test, the layout checks) and :mod:`~hybrid_nav.scenario.loader` (the line-tracking YAML
loader, the file checks and the error format). :func:`load_scenario` joins them.
"""

from __future__ import annotations

from pathlib import Path

from hybrid_nav.scenario.geometry import (
    CAN_RADIUS_M,
    ROBOT_BASE_SIZE,
    _footprint_radius,
    _GeomError,
    _Rect,
)
from hybrid_nav.scenario.loader import (
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_NODES,
    ScenarioError,
    _check_loaded,
    _LineDict,
    _LineLoader,
    _TooLarge,
    error_line,
    format_loc,
    load_yaml_text,
    packaged_scenario,
    read_scenario_text,
)
from hybrid_nav.scenario.schema import (
    CLUTTER_SHAPES,
    DISTRACTOR_SHAPES,
    FAULT_KINDS,
    PAN_TILT_PLATFORMS,
    PHASES,
    SEED_MAX,
    ArenaSpec,
    CameraSpec,
    CanSpec,
    ClutterSpec,
    ControllerChoice,
    ControllersSpec,
    DecoySpec,
    DistractorSpec,
    FaultSpec,
    LandmarkSpec,
    LimitsSpec,
    NoiseSpec,
    ObstacleSpec,
    PostersSpec,
    RobotSpec,
    Scenario,
    SubstitutionSpec,
    TableSpec,
    WorldSpec,
    _pydantic_message,
    parse_scenario,
)

__all__ = [
    "CAN_RADIUS_M",
    "CLUTTER_SHAPES",
    "DISTRACTOR_SHAPES",
    "FAULT_KINDS",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_NODES",
    "PAN_TILT_PLATFORMS",
    "PHASES",
    "ROBOT_BASE_SIZE",
    "SEED_MAX",
    "ArenaSpec",
    "CameraSpec",
    "CanSpec",
    "ClutterSpec",
    "ControllerChoice",
    "ControllersSpec",
    "DecoySpec",
    "DistractorSpec",
    "FaultSpec",
    "LandmarkSpec",
    "LimitsSpec",
    "NoiseSpec",
    "ObstacleSpec",
    "PostersSpec",
    "RobotSpec",
    "Scenario",
    "ScenarioError",
    "SubstitutionSpec",
    "TableSpec",
    "WorldSpec",
    "_GeomError",
    "_LineDict",
    "_LineLoader",
    "_Rect",
    "_TooLarge",
    "_check_loaded",
    "_footprint_radius",
    "_pydantic_message",
    "error_line",
    "format_loc",
    "load_scenario",
    "load_yaml_text",
    "packaged_scenario",
    "parse_scenario",
    "read_scenario_text",
]


def load_scenario(path: str | Path, controllers: bool = True) -> Scenario:
    """Read and validate a scenario file; every problem is a one-line :class:`ScenarioError`.
    A bare name that is not a file (``lecture``, ``learned.yaml``) is looked up among the
    scenarios shipped in the package."""
    path = Path(path)
    if not path.exists() and len(path.parts) == 1:
        path = packaged_scenario(path.name) or path
    source = str(path)
    data = load_yaml_text(read_scenario_text(path), source)
    if data is None:
        data = {}
    return parse_scenario(data, source, controllers)
