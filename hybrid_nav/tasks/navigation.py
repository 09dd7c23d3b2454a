"""Gymnasium tasks for the navigation phases: ``approach`` and ``dock``.

Both drive the same :class:`~hybrid_nav.sim.world.World` the behaviour tree drives, through the
same observations (:mod:`hybrid_nav.sensing.observations`), so a controller trained here runs
unchanged in the tree.

Approach (``hybrid_nav/Approach-v0``)
    Start: a random collision-free pose from which the landmark is in sight (omni camera).
    Observation: 26 floats (``hybrid_nav.sensing.phases.APPROACH``: layout, bounds [-1, 1] and
    encoding shared with the tree; ``env.obs_layout`` names them), from perception;
    ``ground_truth=True`` substitutes the true landmark bearing and range.
    Action: ``[v, omega]`` in [-1, 1], scaled by the robot's maximum speed and turn rate.
    Control at 10 Hz (one panorama per step: only the faces around the tracked landmark
    render, all four when it is not found well inside them, and of those only the rows that
    can hold the plate, without the floor and walls; ``NavSensors.sense(track=True)``).
    Physics at :data:`NAV_PHYSICS_HZ` (60 Hz; the tree's world runs at 120 Hz).
    Reward: progress towards the docking zone (metres gained), -0.01 a step, -0.1 a step in
    contact with something, +10 on success.
    Success (terminates): :func:`~hybrid_nav.success.in_docking_zone`.
    Truncation: 600 steps (60 s).

Dock (``hybrid_nav/Dock-v0``)
    Start: a random pose in the staging area in front of the table (0.3-0.9 m from the face,
    +-0.25 m laterally, heading +-25 degrees), as Phases I and II of the lecture's charging
    example leave it.
    Observation: 6 floats (``hybrid_nav.sensing.phases.DOCK``, shared with the tree), sensed as
    the tree's Dock behaviour senses: the forward camera at
    :data:`~hybrid_nav.sensing.sensors.FORWARD_CAMERA_PX`, the omni camera only when the forward
    camera does not see the landmark (one render a step, not five; the floor and walls not
    drawn, ``NavSensors.forward_landmark(track=True)``).
    Action: ``[v, omega]`` in [-1, 1]. Control at 10 Hz.
    Reward: decrease of the docking error (distance + lateral + 0.3 x heading), -0.01 a step,
    +10 on success, -5 when the base touches the table badly misaligned (> 10 degrees).
    Success (terminates): docked within 4 cm and 5 degrees, base touching the table.
    Truncation: 300 steps (30 s).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from hybrid_nav.readings import NavPercept
from hybrid_nav.scenario import Scenario, WorldSpec, load_scenario, packaged_scenario
from hybrid_nav.sensing.phases import APPROACH, DOCK, PhaseSpec
from hybrid_nav.sensing.sensors import NavSensors
from hybrid_nav.sim.collision import WorldSnapshot
from hybrid_nav.sim.robot import Robot
from hybrid_nav.sim.world import World, WorldConfig
from hybrid_nav.success import docking_error, in_docking_zone, is_docked, table_local_pose
from hybrid_nav.tasks.rendering import RenderMixin

CONTROL_HZ = 10.0
NAV_PHYSICS_HZ = 60.0
"""Physics rate of the navigation tasks (the tree's world keeps ``WorldConfig.physics_hz``,
120 Hz, which grasps need). The base's velocity motors reach their command within a substep at
either rate, so 6 substeps a control step instead of 12 move the robot alike at half the cost;
``bench/bench_envs.py --accuracy`` measures the difference (scripted controllers, same seeds)."""


def world_spec_from(scenario: str | Path | Scenario | WorldSpec | None) -> WorldSpec:
    """The world of a scenario (path or object); by default the lecture scenario's world on the
    ``planar`` base (fast, no slip: for training; pass a scenario for its own base)."""
    if scenario is None:
        default = packaged_scenario("lecture")
        world = (
            load_scenario(default, controllers=False).world if default is not None else WorldSpec()
        )
        world.robot.base = "planar"
        return world
    if isinstance(scenario, WorldSpec):
        return scenario
    if isinstance(scenario, Scenario):
        return scenario.world
    return load_scenario(scenario, controllers=False).world


def apply_base_action(robot: Robot, action: np.ndarray) -> None:
    """Normalised ``[v, omega]`` in [-1, 1] to a velocity command."""
    a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
    robot.drive(a[0] * Robot.MAX_SPEED, a[1] * Robot.MAX_TURN)


class _BaseNavEnv(RenderMixin, gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": CONTROL_HZ}
    spec_phase: PhaseSpec
    """The phase's observation and action (shared with the behaviour tree)."""

    def __init__(
        self,
        scenario: str | Path | Scenario | WorldSpec | None = None,
        ground_truth: bool = False,
        max_steps: int = 600,
        render_mode: str | None = None,
        physics_hz: float = NAV_PHYSICS_HZ,
        render_camera: str = "scene",
        render_size: tuple[int, int] | None = None,
    ) -> None:
        self._init_render(render_mode, render_camera, render_size)
        self.world = World(world_spec_from(scenario), WorldConfig(physics_hz=physics_hz))
        self.sensors = NavSensors(self.world, ground_truth=ground_truth)
        self.max_steps = max_steps
        self.action_space = self.spec_phase.action_space()
        self.observation_space = self.spec_phase.observation_space()
        self.obs_layout = list(self.spec_phase.obs_layout)
        self._substeps = int(round(1.0 / (CONTROL_HZ * self.world.dt)))
        self._steps = 0
        self._percept: NavPercept | None = None
        self._snapshot: WorldSnapshot | None = None

    def _restore_physics(self) -> None:
        """Start every episode from the same physics state, contact caches included, so that a
        seed reproduces its episode (the wheels' floor contacts would carry over otherwise)."""
        if self._snapshot is None:
            self._snapshot = WorldSnapshot(self.world)
            return
        try:
            self._snapshot.restore()
        except Exception:  # noqa: BLE001 - pybullet.error: a body was added since, take anew
            self._snapshot = WorldSnapshot(self.world)

    def _advance(self, action: np.ndarray) -> None:
        apply_base_action(self.world.robot, action)
        self.world.step(self._substeps)
        self._steps += 1
        self._percept = self.sensors.sense(
            forward=self.uses_forward_camera,
            omni_fallback=self.uses_forward_camera,
            track=self.track_landmark,
        )

    uses_forward_camera = False
    track_landmark = True
    """Render only the omni faces around the tracked landmark (``NavSensors.sense(track=)``);
    ``bench/bench_envs.py --accuracy`` measures what it changes against the full panorama."""

    def _seed_sensors(self, seed: int | None) -> None:
        """Sensor noise from its own stream of the episode seed (start poses unchanged)."""
        self._restore_physics()
        self.sensors.forget_track()  # an episode never depends on the one before
        if seed is not None:
            self.world.seed_sensors(np.random.default_rng(np.random.SeedSequence([seed, 1])))

    def close(self) -> None:
        self.world.close()

    @property
    def percept(self) -> NavPercept:
        """What the robot's sensors read after the last step (or reset)."""
        if self._percept is None:
            raise RuntimeError("the environment has not been reset")
        return self._percept


class ApproachEnv(_BaseNavEnv):
    """Phase II: from landmark in sight to the docking zone (module docstring has details)."""

    spec_phase = APPROACH

    def __init__(
        self,
        scenario: str | Path | Scenario | WorldSpec | None = None,
        ground_truth: bool = False,
        max_steps: int = 600,
        render_mode: str | None = None,
        physics_hz: float = NAV_PHYSICS_HZ,
        render_camera: str = "scene",
        render_size: tuple[int, int] | None = None,
    ) -> None:
        super().__init__(
            scenario, ground_truth, max_steps, render_mode, physics_hz, render_camera, render_size
        )
        self._progress = 0.0

    def _zone_distance(self) -> float:
        t = self.world.table
        lx, ly, _ = table_local_pose(self.world)
        staging = -t.depth / 2 - 0.8
        return math.hypot(lx - staging, ly)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._seed_sensors(seed)
        rng = self.np_random
        w = self.world
        w.place_can()
        for _ in range(300):
            w.random_robot_pose(rng)
            self._percept = self.sensors.sense()
            if self._percept.landmark.in_sight and not in_docking_zone(w):
                break
        w.reset_clock()
        self.sensors.restamp_track()  # the start's sighting, at the reset clock
        self._steps = 0
        self._progress = self._zone_distance()
        return self._obs(), self._info()

    def _obs(self) -> np.ndarray:
        return APPROACH.encode(self.percept)

    def _bumped(self) -> bool:
        """The bumper after this step, as the observation's sensing read it."""
        return bool(self.percept.bumper)

    def _info(self) -> dict[str, Any]:
        return {
            "is_success": in_docking_zone(self.world),
            "distance_m": self._zone_distance(),
            "landmark_in_sight": bool(self.percept.landmark.in_sight),
        }

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self._advance(action)
        d = self._zone_distance()
        reward = (self._progress - d) - 0.01
        self._progress = d
        if self._bumped():
            reward -= 0.1
        info = self._info()
        terminated = bool(info["is_success"])
        if terminated:
            reward += 10.0
        truncated = self._steps >= self.max_steps
        return self._obs(), float(reward), terminated, truncated, info


class DockEnv(_BaseNavEnv):
    """Phase III: from the staging area to the docked pose (module docstring has details)."""

    uses_forward_camera = True
    spec_phase = DOCK

    def __init__(
        self,
        scenario: str | Path | Scenario | WorldSpec | None = None,
        ground_truth: bool = False,
        max_steps: int = 300,
        render_mode: str | None = None,
        physics_hz: float = NAV_PHYSICS_HZ,
        render_camera: str = "scene",
        render_size: tuple[int, int] | None = None,
    ) -> None:
        super().__init__(
            scenario, ground_truth, max_steps, render_mode, physics_hz, render_camera, render_size
        )
        self._err = 0.0

    def _error(self) -> float:
        along, lateral, yaw = docking_error(self.world)
        return abs(along) + abs(lateral) + 0.3 * abs(yaw)

    def sample_staging_pose(self, rng: np.random.Generator) -> tuple[float, float, float]:
        t = self.world.table
        half = self.world.robot.geometry.base_length / 2
        gap = float(rng.uniform(0.3, 0.9))
        lateral = float(rng.uniform(-0.25, 0.25))
        heading = float(rng.uniform(-math.radians(25), math.radians(25)))
        x, y = t.to_world(-t.depth / 2 - gap - half, lateral)
        return x, y, t.yaw + heading

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._seed_sensors(seed)
        w = self.world
        w.place_can()
        pose = (options or {}).get("pose")
        if pose is None:
            for _ in range(100):
                pose = self.sample_staging_pose(self.np_random)
                w.robot.reset_pose(*pose)
                if not w.robot_in_collision(0.02):
                    break
        else:
            w.robot.reset_pose(*pose)
        w.step(1)
        w.reset_clock()
        self._steps = 0
        self._percept = self.sensors.sense(forward=True, omni_fallback=True)
        self._err = self._error()
        return self._obs(), self._info()

    def _obs(self) -> np.ndarray:
        return DOCK.encode(self.world, self.percept)

    def _info(self) -> dict[str, Any]:
        along, lateral, yaw = docking_error(self.world)
        touching = self.world.bodies.table in self.world.robot.bumper()  # truth, for the reward
        return {
            "is_success": bool(is_docked(self.world) and touching),
            "distance_m": math.hypot(along, lateral),
            "heading_error_deg": math.degrees(yaw),
            "touching": touching,
        }

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self._advance(action)
        err = self._error()
        reward = (self._err - err) - 0.01
        self._err = err
        info = self._info()
        terminated = bool(info["is_success"])
        if terminated:
            reward += 10.0
        elif info["touching"] and abs(info["heading_error_deg"]) > 10:
            reward -= 5.0
            terminated = True
        truncated = self._steps >= self.max_steps
        return self._obs(), float(reward), terminated, truncated, info
