"""Each phase's observation and action, defined once (a :class:`PhaseSpec`): approach, dock and
grasp.

The Gymnasium task (``hybrid_nav/Approach-v0``, ``hybrid_nav/Dock-v0``) and the behaviour tree
(:class:`hybrid_nav.behaviours.context.SimEpisode`) both turn what the robot senses into numbers
with the same :meth:`PhaseSpec.encode`, so a policy sees the same numbers in training and in the
tree (bounds applied in both: the approach observation is clipped to [-1, 1] everywhere).

A spec holds:

- ``obs_layout``: the ordered name of every observation entry. A checkpoint stores it and its
  hash (:func:`hybrid_nav.neural.checkpoint.layout_hash`); a checkpoint trained on another
  layout is refused;
- ``low``/``high``: the observation bounds (the task's ``observation_space``);
- ``action_layout`` and its bounds: normalised ``[v, omega]`` in [-1, 1] for both phases,
  scaled by the robot's maximum speed and turn rate when applied;
- :meth:`PhaseSpec.sensed_reward`: a reward computed from two successive observations only
  (the robot's own sensors, never ground truth), for learners that keep learning in the tree
  (``learning: true``). The tasks' training rewards use ground truth (that is what scoring is
  for); the tree has none, so online learning uses this one. A learner may define its own
  ``sensed_reward(obs, next_obs) -> (reward, goal)`` instead.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from hybrid_nav.readings import (
    BumperContact,
    GripperReading,
    NavPercept,
    PanTiltPercept,
    RangeReading,
)
from hybrid_nav.sensing.observations import (
    approach_observation,
    dock_observation,
    pan_tilt_observation,
)

if TYPE_CHECKING:
    from hybrid_nav.sim.world import World

RAY_BEARINGS_DEG = tuple(range(-90, 91, 10))
"""The range rays' bearings (``Robot.RAY_BEARINGS_DEG``; a test keeps them equal)."""


@dataclass(frozen=True)
class PhaseSpec:
    """One phase's observation layout, bounds, encoding, action and sensed reward."""

    phase: str
    obs_layout: tuple[str, ...]
    low: tuple[float, ...]
    high: tuple[float, ...]
    _encode: Callable[..., np.ndarray]
    _reward: Callable[[np.ndarray, np.ndarray], tuple[float, bool]]
    action_layout: tuple[str, ...] = ("v", "omega")
    action_low: tuple[float, ...] = (-1.0, -1.0)
    action_high: tuple[float, ...] = (1.0, 1.0)

    @property
    def obs_dim(self) -> int:
        return len(self.obs_layout)

    def encode(self, *args: Any) -> np.ndarray:
        """The observation (float32, within bounds) of what the robot sensed: the approach
        phase takes a ``NavPercept``, the dock phase ``(world, percept)``."""
        raw = np.asarray(self._encode(*args), dtype=np.float32)
        return np.clip(raw, np.asarray(self.low, np.float32), np.asarray(self.high, np.float32))

    def clip_action(self, action: ArrayLike) -> np.ndarray:
        clipped: np.ndarray = np.clip(
            np.asarray(action, dtype=float), self.action_low, self.action_high
        )
        return clipped

    def observation_space(self) -> spaces.Box:
        return spaces.Box(
            np.asarray(self.low, np.float32),
            np.asarray(self.high, np.float32),
            shape=(self.obs_dim,),
            dtype=np.float32,
        )

    def action_space(self) -> spaces.Box:
        return spaces.Box(
            np.asarray(self.action_low, np.float32),
            np.asarray(self.action_high, np.float32),
            shape=(len(self.action_layout),),
            dtype=np.float32,
        )

    def index(self, name: str) -> int:
        return self.obs_layout.index(name)

    def sensed_reward(self, obs: np.ndarray, next_obs: np.ndarray) -> tuple[float, bool]:
        """(reward, goal reached) of the step ``obs -> next_obs``, from the observations only."""
        return self._reward(np.asarray(obs, dtype=float), np.asarray(next_obs, dtype=float))


# ------------------------------------------------------------------------------------ approach
_LANDMARK = (
    "landmark.in_sight",
    "landmark.sin_bearing",
    "landmark.cos_bearing",
    "landmark.elevation_per_90",
    "landmark.size_x100",
    "landmark.range_per_10m",
)
APPROACH_LAYOUT = (
    _LANDMARK + tuple(f"ray[{b:+d}deg]_per_range" for b in RAY_BEARINGS_DEG) + ("bumper",)
)

APPROACH_GOAL_RANGE_M = 1.4
"""Sensed approach goal: the landmark at most this far (its range estimate), within
:data:`APPROACH_GOAL_BEARING_DEG` of straight ahead (the docking zone, as the robot sees it)."""
APPROACH_GOAL_BEARING_DEG = 35.0


def _encode_approach(percept: NavPercept) -> np.ndarray:
    return approach_observation(percept)


def _landmark_progress_reward(
    obs: np.ndarray, nxt: np.ndarray, sin_i: int, cos_i: int, range_i: int
) -> tuple[float, bool]:
    """Metres of perceived landmark range gained (the task rewards metres gained towards the
    docking zone), -0.01 a step, -0.1 in contact, -0.05 with the landmark out of sight, +10 at
    the sensed goal. Entry 0 is "in sight", the last the bumper; ``sin_i``, ``cos_i`` and
    ``range_i`` index the landmark's bearing (sin, cos) and range estimate (/ 10 m)."""
    seen, seen2 = obs[0] > 0.5, nxt[0] > 0.5
    reward = -0.01 - (0.1 if nxt[-1] > 0.5 else 0.0)
    if seen and seen2 and obs[range_i] > 0 and nxt[range_i] > 0:
        reward += 10.0 * float(obs[range_i] - nxt[range_i])
    if not seen2:
        return reward - 0.05, False
    bearing = math.degrees(math.atan2(nxt[sin_i], nxt[cos_i]))
    goal = (
        0 < 10.0 * nxt[range_i] <= APPROACH_GOAL_RANGE_M
        and abs(bearing) <= APPROACH_GOAL_BEARING_DEG
    )
    return reward + (10.0 if goal else 0.0), bool(goal)


def _approach_reward(obs: np.ndarray, nxt: np.ndarray) -> tuple[float, bool]:
    """:func:`_landmark_progress_reward` on the omni camera's landmark (entries 1, 2, 5)."""
    return _landmark_progress_reward(obs, nxt, 1, 2, 5)


APPROACH = PhaseSpec(
    phase="approach",
    obs_layout=APPROACH_LAYOUT,
    low=(-1.0,) * len(APPROACH_LAYOUT),
    high=(1.0,) * len(APPROACH_LAYOUT),
    _encode=_encode_approach,
    _reward=_approach_reward,
)

# ---------------------------------------------------------------------------------------- dock
DOCK_LAYOUT = (
    "face.gap_m",
    "face.normal_rad",
    "landmark.bearing_rad",
    "landmark.in_sight",
    "face.landmark_offset_m",
    "bumper",
)
DOCK_HIGH = (2.0, math.pi, math.pi, 1.0, 2.0, 1.0)

DOCK_GOAL_GAP_M = 0.01
DOCK_GOAL_ANGLE_DEG = 4.0
"""Sensed dock goal (the ``dock`` behaviour's rule): square on the face within this angle and
touching it (bumper) or within :data:`DOCK_GOAL_GAP_M` of it."""


def _encode_dock(world: World, percept: NavPercept) -> np.ndarray:
    return dock_observation(world, percept)


def _dock_error(obs: np.ndarray) -> float:
    return abs(float(obs[0])) + abs(float(obs[4])) + 0.3 * abs(float(obs[1]))


def _dock_reward(obs: np.ndarray, nxt: np.ndarray) -> tuple[float, bool]:
    """Decrease of the sensed docking error (face gap + landmark offset + 0.3 x face angle; the
    task's error on ground truth has the same terms), -0.01 a step, +10 at the sensed goal,
    -5 touching the table more than 10 degrees out of square."""
    reward = _dock_error(obs) - _dock_error(nxt) - 0.01
    square = abs(math.degrees(nxt[1])) <= DOCK_GOAL_ANGLE_DEG
    touching = nxt[5] > 0.5 or nxt[0] <= DOCK_GOAL_GAP_M
    if square and touching:
        return reward + 10.0, True
    if nxt[5] > 0.5 and abs(math.degrees(nxt[1])) > 10.0:
        return reward - 5.0, False
    return reward, False


DOCK = PhaseSpec(
    phase="dock",
    obs_layout=DOCK_LAYOUT,
    low=tuple(-h for h in DOCK_HIGH),
    high=DOCK_HIGH,
    _encode=_encode_dock,
    _reward=_dock_reward,
)

# -------------------------------------------------------------- approach through a pan/tilt camera
PAN_TILT_LAYOUT = (
    (
        "pt.in_sight",
        "pt.x_image",
        "pt.y_image",
        "pt.size_x10",
        "pt.pan_per_180",
        "pt.tilt_per_90",
        "landmark.sin_bearing",
        "landmark.cos_bearing",
        "landmark.range_per_10m",
    )
    + tuple(f"ray[{b:+d}deg]_per_range" for b in RAY_BEARINGS_DEG)
    + ("bumper",)
)


def _encode_pan_tilt(
    pt: PanTiltPercept, ranges: RangeReading, bumper: list[BumperContact]
) -> np.ndarray:
    return pan_tilt_observation(pt, ranges, bumper)


def _pan_tilt_reward(obs: np.ndarray, nxt: np.ndarray) -> tuple[float, bool]:
    """:func:`_landmark_progress_reward` on the pan/tilt camera's landmark (bearing from the
    base, range estimate: entries 6-8)."""
    return _landmark_progress_reward(obs, nxt, 6, 7, 8)


PAN_TILT_APPROACH = PhaseSpec(
    phase="approach",
    obs_layout=PAN_TILT_LAYOUT,
    low=(-1.0,) * len(PAN_TILT_LAYOUT),
    high=(1.0,) * len(PAN_TILT_LAYOUT),
    _encode=_encode_pan_tilt,
    _reward=_pan_tilt_reward,
    action_layout=("v", "omega", "pan_rate", "tilt_rate"),
    action_low=(-1.0,) * 4,
    action_high=(1.0,) * 4,
)
"""The approach seen through the pan/tilt camera (``hybrid_nav.tasks.pan_tilt``), for the
modular actor-critic: ``encode(pan_tilt_percept, ranges, bumper)``; the action adds the head's
pan and tilt rates to ``[v, omega]``."""


# --------------------------------------------------------------------------------------- grasp
GRASP_LAYOUT = tuple(f"q[{i}]_rad" for i in range(7)) + (
    "gripper.width_m",
    "gripper.force_left_per_20n",
    "gripper.force_right_per_20n",
    "ee.x_m",
    "ee.y_m",
    "ee.z_m",
    "can.x_m",
    "can.y_m",
    "can.z_m",
    "can_minus_ee.x_m",
    "can_minus_ee.y_m",
    "can_minus_ee.z_m",
    "can.seen",
)
"""The grasp observation (``hybrid_nav/Grasp-v0`` and learned grasp controllers in the tree):
the robot's own sensors only. Joint angles (encoders), the gripper's width and finger motor
forces, the end effector by forward kinematics of the measured joints, and the can as the
wrist depth camera PERCEIVED it (:mod:`hybrid_nav.sensing.grasp`: once, from the look
pose at the start; zeros with ``can.seen = 0`` when it was not found). Arm base frame."""
GRASP_HIGH = (4.0,) * 7 + (0.1, 3.0, 3.0) + (2.0,) * 9 + (1.0,)
GRASP_LOW = (-4.0,) * 7 + (0.0, -3.0, -3.0) + (-2.0,) * 9 + (0.0,)
GRASP_LIFT_M = 0.05


FINGER_EFFORT_N = 20.0
"""The Panda URDF's finger effort: finger forces are encoded per this."""
HOLD_WIDTH_M = (0.04, 0.075)
"""Sensed hold: the fingers stopped this far apart (on a 6 cm can, not closed on nothing)..."""
HOLD_FORCE = 0.25
"""...with both finger motors pushing at least this fraction of their effort."""


def grasp_features(
    q: np.ndarray,
    width: float,
    forces: tuple[float, float],
    can: np.ndarray | None,
    urdf_path: str,
    ee: np.ndarray | None = None,
) -> np.ndarray:
    """The raw grasp observation (see :data:`GRASP_LAYOUT`): joint
    angles, gripper width and finger forces (per :data:`FINGER_EFFORT_N`), the end effector
    by forward kinematics of the measured joints (``ee``: that position when the caller has
    it already), the perceived can centre (zeros when not seen), can minus end effector, and
    whether the can was seen. Arm base frame."""
    q = np.asarray(q, dtype=float)[:7]
    if ee is None:
        # pinocchio, a heavy optional dependency: only a caller without the end effector
        from hybrid_nav.sensing.grasp import arm_kinematics

        ee = arm_kinematics(urdf_path).fk(q)[:3, 3]
    else:
        ee = np.asarray(ee, dtype=float)
    seen = can is not None
    c = np.asarray(can, dtype=float) if seen else np.zeros(3)
    d = c - ee if seen else np.zeros(3)
    f = np.asarray(forces, dtype=float) / FINGER_EFFORT_N
    return np.concatenate([q, [width], f, ee, c, d, [1.0 if seen else 0.0]])


def _encode_grasp(
    q: np.ndarray,
    gripper: GripperReading,
    can: np.ndarray | None,
    urdf_path: str,
    ee: np.ndarray | None = None,
) -> np.ndarray:
    """``(q, gripper reading with width and forces, perceived can or None, arm URDF[, the end
    effector by forward kinematics of q when the caller has it])``."""
    forces = (float(gripper.forces[0]), float(gripper.forces[1]))
    return grasp_features(q, float(gripper.width), forces, can, urdf_path, ee)


def grasp_holding(obs: np.ndarray) -> bool:
    """Sensed hold (the ``verify_lift`` rule): fingers stopped on something can-wide, both
    motors loaded."""
    w, f1, f2 = float(obs[7]), float(obs[8]), float(obs[9])
    return HOLD_WIDTH_M[0] <= w <= HOLD_WIDTH_M[1] and min(f1, f2) >= HOLD_FORCE


def _grasp_reward(obs: np.ndarray, nxt: np.ndarray) -> tuple[float, bool]:
    """Sensed grasp reward: ``-||can - ee||`` (perceived can, ee by forward kinematics)
    ``+ 0.25`` while holding ``+ 5 * clip(rise / 5 cm, 0, 1)`` while holding, where rise is the
    end effector's height above the perceived can centre; the goal: held and risen 5 cm."""
    seen = nxt[GRASP_LAYOUT.index("can.seen")] > 0.5
    c = GRASP_LAYOUT.index("can_minus_ee.x_m")
    dist = float(np.linalg.norm(nxt[c : c + 3])) if seen else 0.0
    held = grasp_holding(nxt)
    rise = (
        float(nxt[GRASP_LAYOUT.index("ee.z_m")] - nxt[GRASP_LAYOUT.index("can.z_m")])
        if seen
        else 0.0
    )
    lifted = float(np.clip(rise / GRASP_LIFT_M, 0.0, 1.0)) if held else 0.0
    return -dist + 0.25 * held + 5.0 * lifted, bool(held and rise >= GRASP_LIFT_M)


GRASP = PhaseSpec(
    phase="grasp",
    obs_layout=GRASP_LAYOUT,
    low=GRASP_LOW,
    high=GRASP_HIGH,
    _encode=_encode_grasp,
    _reward=_grasp_reward,
    action_layout=tuple(f"dq[{i}]_per_0.05rad" for i in range(7)) + ("gripper_open",),
    action_low=(-1.0,) * 8,
    action_high=(1.0,) * 8,
)

PHASE_SPECS: dict[str, PhaseSpec] = {"approach": APPROACH, "dock": DOCK, "grasp": GRASP}
"""The phases whose observation the tree and the tasks share (learned controllers need one)."""

VARIANT_SPECS: dict[str, PhaseSpec] = {"approach_pan_tilt": PAN_TILT_APPROACH}
"""Other observations of a phase, for learners that see it through other sensors (a learner
names its own in ``Learner.phase_specs``)."""


def phase_spec(phase: str) -> PhaseSpec:
    try:
        return PHASE_SPECS[phase]
    except KeyError:
        raise KeyError(
            f"no PhaseSpec for phase '{phase}'; expected one of {', '.join(PHASE_SPECS)}"
        ) from None


# --------------------------------------------------------------------------------------- reach
REACH_OBS_LIMIT = 10.0
"""Bound of every entry of ``hybrid_nav/Reach-v0``'s observation (joints, end effector and its
velocity; achieved and desired goal), arm base frame."""


def reach_spaces() -> tuple[spaces.Dict, spaces.Box]:
    """``hybrid_nav/Reach-v0``'s (observation, action) spaces: a goal dict (13 observation
    entries: 7 joint angles, the end effector and its velocity; 3-d achieved and desired
    goals) and 7 normalised joint deltas in [-1, 1]."""
    lim = REACH_OBS_LIMIT
    obs = spaces.Dict(
        {
            "observation": spaces.Box(-lim, lim, (13,), np.float32),
            "achieved_goal": spaces.Box(-lim, lim, (3,), np.float32),
            "desired_goal": spaces.Box(-lim, lim, (3,), np.float32),
        }
    )
    return obs, spaces.Box(-1.0, 1.0, (7,), np.float32)


@dataclass(frozen=True)
class PhaseTask:
    """A Gymnasium task a controller of ``phase`` may have been trained on, and its spaces."""

    phase: str
    env_id: str
    spec: PhaseSpec | None
    """The encoding the tree uses for it (None: the phase has no tree encoding, e.g. reach)."""

    def spaces(self) -> tuple[spaces.Space[Any], spaces.Space[Any]]:
        """(observation space, action space), built without a world."""
        if self.spec is not None:
            return self.spec.observation_space(), self.spec.action_space()
        return reach_spaces()


PHASE_TASKS: dict[str, tuple[PhaseTask, ...]] = {
    "approach": (
        PhaseTask("approach", "hybrid_nav/Approach-v0", APPROACH),
        PhaseTask("approach", "hybrid_nav/ApproachPanTilt-v0", PAN_TILT_APPROACH),
    ),
    "dock": (PhaseTask("dock", "hybrid_nav/Dock-v0", DOCK),),
    "reach": (PhaseTask("reach", "hybrid_nav/Reach-v0", None),),
    "grasp": (PhaseTask("grasp", "hybrid_nav/Grasp-v0", GRASP),),
}
"""Phase -> the tasks whose observation and action a policy of that phase acts on (the first is
the phase's own task), for checking an outside policy's spaces without building a world."""
