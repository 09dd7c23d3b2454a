"""``hybrid_nav/Homing-v0``: visual homing to one snapshot (seed 002; docs/learning-spec.md F).

The robot stands in a PyBullet world (default: the ``homing`` scenario's, the lecture world
with coloured posters and rugs, on the ``planar`` base; or any scenario's world). At
construction it drives to the **home pose** (:attr:`HomingConfig.home`)
and takes the **home snapshot** with its forward camera at 160 x 120 (seed §IV.A; its own links
hidden). Every step it takes one picture with the same camera.

Observation: Box float32 (1536,), colour histograms of bin size 2 (seed Table 1 ``b``;
:func:`hybrid_nav.perception.histogram.colour_histogram`) of the picture's left and right
halves (:attr:`HomingConfig.strips`, 2; the seed's whole-image histogram is ``strips=1``, a
768-long observation): the current picture's (2 x 384) and the home snapshot's (2 x 384),
each channel's bins summing to 1. The learner builds its differential
radial-basis features from the pair (seed eq. 1). Layout: ``h[c,f]`` then ``home[c,f]``.

Action: Discrete(4): 0 forward, 1 left, 2 right (seed §III.A, equal turn speeds), 3 **stop**:
the robot declares it is home. Seed 002's agent stops by its own goal test (NRB >= psi_upper,
eq. 3-4); the test lives in the learner (it needs the learner's PCA features), and the learner
says "stop" through action 3. The three motions are the policy's only actions.

Motions (sizes [U], our choice in :class:`HomingConfig`): forward ``forward_m`` (0.15 m), a turn
``turn_deg`` (7.5 degrees) on the spot, each driven through the physics in ``step_s`` seconds.
The **obstacle reflex** (the seed's "reactive behaviour"): a forward step with something within
``reflex_m`` ahead on the range rays is refused and the robot backs off ``reflex_back_m``
instead, at a cost.

Reward (seed §III.A, qualitative; magnitudes [U], ours in :class:`HomingConfig`): a step cost,
a higher cost for turning, ``progress_reward`` per metre gained towards home (ground truth, a
training signal as in Approach-v0), a punishment when the reflex fires, and on a stop at home a goal
reward proportional to how fast the robot got there, ``goal_reward * (1 - steps / max_steps)``.
A stop away from home (a **wrong goal**, "mixed the goal" in seed §V) ends the episode with
``wrong_stop_cost``. The sum stays inside the sigmoid value unit's (0, 1) at gamma = 1 (spec
F.6 [!]). The approach reward of the seed comes from the agent's own similarity (its psi_lower
band), so the learner adds it (:mod:`hybrid_nav.neural.homing`).

Success (terminates, ``info['is_success']``): a stop within ``home_radius_m`` of the home
position (ground truth, for scoring only; ``info['wrong_stop']`` marks a stop elsewhere).
Truncation: ``max_steps`` (500) steps, a **time-out** (seed §IV).

``info`` carries the robot's range rays beside the picture: now (``ranges_m``), at the home
pose when the snapshot was taken (``home_ranges_m``) and their bearings (``ray_bearings_deg``),
for the learner's range snapshot, and the wheel odometry's pose (``odometry``, its own frame:
the learner's return to the best place). Reading them every step draws the rays' noise from the
robot's sensor generator, which the picture noise shares.

Episodes follow the seed's protocol (§IV.B): ``reset`` does **not** teleport the robot. It
"abducts" it from where the last episode left it by a rigid **U-shaped sequence of backward
moves** (back ``leg1``, back along a half circle of radius ``R``, back ``leg2``); as the
base drives it, the half circle is cut short by its turn-rate limit, and the robot ends
0.7-1.2 m behind the home, turned 35-85 degrees away (:attr:`HomingConfig.radius_m`).
The legs, the radius and the side of the U are drawn
from the env's seeded generator within the ranges of :class:`HomingConfig` (the seed: "the
abduction of the robot to a random location"). The first episode of an env starts at the home
pose with a small seeded offset (the pose a successful episode ends in); with
``chain_episodes=False`` every episode does, so one seed gives one episode whatever came before;
after a time-out too (:attr:`HomingConfig.chain_episodes`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from pydantic import ConfigDict, Field

from hybrid_nav.config import Config
from hybrid_nav.perception.histogram import histogram_size
from hybrid_nav.scenario import Scenario, WorldSpec, load_scenario, packaged_scenario
from hybrid_nav.sensing.homing import (  # noqa: F401  (the task's names, re-exported)
    ACTION_NAMES,
    BIN_SIZE,
    CAMERA_PX,
    FORWARD,
    LEFT,
    RIGHT,
    STOP,
    STRIPS,
    homing_histograms,
    homing_obs_layout,
)
from hybrid_nav.sim.camera import ForwardCamera
from hybrid_nav.sim.collision import WorldSnapshot
from hybrid_nav.sim.world import World
from hybrid_nav.tasks.navigation import world_spec_from
from hybrid_nav.tasks.rendering import RenderMixin


def homing_world(scenario: str | Path | Scenario | WorldSpec | None = None) -> WorldSpec:
    """The homing world: by default the packaged ``homing`` scenario's (the lecture world with
    coloured posters on 1.2 m walls, ``arena.posters``) on the ``planar`` base; else
    ``scenario``'s world."""
    if scenario is None:
        path = packaged_scenario("homing")
        if path is not None:
            world = load_scenario(path, controllers=False).world
            world.robot.base = "planar"
            return world
    return world_spec_from(scenario)


class HomingConfig(Config):
    """The homing course. [S] the seed says it, [U] it leaves it open and [D] is our choice."""

    model_config = ConfigDict(frozen=True)

    home: tuple[float, float, float] = Field(
        (0.6, -0.6, 0.0),
        description="Home pose x, y (m), yaw (deg) [U]; [D] in the homing world, 1.1 m in front of "
        "the table and facing it (the red plate in view), with room around for the "
        "U-shaped abduction.",
    )
    home_radius_m: float = Field(
        0.5,
        description="A stop counts as home within this distance of the home position [U] (the seed "
        'verified "what the robot has registered as a target" by eye; its robot was '
        "about 0.3 m long).",
    )
    forward_m: float = Field(0.15, description="Length of a forward step [U].")
    # [D] 7.5: with the two-strip histograms NRB at the home falls to 0.44 at 10 degrees off the
    # home heading, so headings a multiple of 15 degrees from the abducted one were often too far
    # off for the goal test (15 before the strips).
    turn_deg: float = Field(
        7.5, description="Angle of a left or right turn [U] (left and right equal [S])."
    )
    step_s: float = Field(0.5, description="Simulated seconds one motion takes [D].")
    reflex_m: float = Field(
        0.25,
        description="The obstacle reflex fires on a forward step with a range ray (within +-30 "
        "degrees of ahead) shorter than this [D].",
    )
    reflex_back_m: float = Field(0.1, description="How far the reflex backs off [D].")
    step_cost: float = Field(
        0.0005,
        description="Cost of every step [D] (500 steps cost 0.25: returns stay in the value unit's "
        "range).",
    )
    turn_cost: float = Field(
        0.002,
        description='Cost of a turn (instead of the step cost) [D]: "a higher cost ... with '
        "turning\" (four times a forward step's: 0.001 let a spin in place cost next "
        "to nothing).",
    )
    reflex_cost: float = Field(0.02, description="Punishment when the reflex fires [D].")
    goal_reward: float = Field(
        1.0, description="Goal reward at 0 steps [D]; it falls linearly to 0 at ``max_steps``."
    )
    # The seed's approach reward comes from the robot's own similarity (the learner's).
    progress_reward: float = Field(
        0.0,
        description="Reward per metre the robot gets nearer home in a step (ground truth, a "
        "training signal only, as Approach-v0's progress reward) [D]: off.",
    )
    wrong_stop_cost: float = Field(
        0.0,
        description="Reward of a stop away from home [D]: none (it ends the episode without the "
        "goal reward).",
    )
    leg1_m: tuple[float, float] = Field(
        (0.4, 0.8), description="Range of the U's first straight backward leg [D]."
    )
    # As driven, the half circle is commanded at 0.4 m/s and a turn rate of 0.4 / R, which the base
    # clips at ``Robot.MAX_TURN`` (1.5 rad/s): the arc turns only 1.5 pi R / 0.4 rad, 34-81 degrees
    # for these radii, so the "U" is a hook (a J) that leaves the robot 0.7-1.2 m behind the home,
    # turned 35-85 degrees from its heading, not facing straight away (the seed: "as far and
    # disoriented ... as possible"; docs/learners/homing.md has why not a true U).
    radius_m: tuple[float, float] = Field(
        (0.05, 0.12), description="Range of the U's half-circle radius [D]."
    )
    leg2_m: tuple[float, float] = Field(
        (0.1, 0.3),
        description="Range of the U's last straight backward leg [D] (our base is 0.6 m long; the "
        "seed's Lego robot was about half that in an arena of a few metres).",
    )
    start_jitter_m: float = Field(
        0.15,
        description="The first episode's start: home plus up to this offset in x and y [D] ...",
    )
    start_jitter_deg: float = Field(15.0, description="... and up to this heading offset [D].")
    # A whole-image histogram hardly tells where in the picture a colour is, so a view 0.5-0.6 m
    # beside the home, turned back towards the table, matched the snapshot as well as the home's
    # (wrong stops there, docs/learners/homing.md); with two strips (left and right halves)
    # the table's and posters' side in the picture is part of the feature. Ablated in
    # ``bench/bench_homing.py --strips 1``.
    strips: int = Field(
        STRIPS,
        description="Vertical strips of the picture, each with its own colour histogram [D]; a "
        "named deviation: the seed's feature is the whole image's histogram "
        "(``strips=1``).",
    )
    # After a time-out (or an episode cut short) the robot is first put back at the jittered home
    # pose [D]: a time-out can leave it anywhere, and chaining from there made every later episode
    # start across the arena. Only an episode begun by a seeded ``reset(seed=...)`` is chained
    # from: one begun by an unseeded ``reset()`` (a probe, as Gymnasium's ``check_env`` makes)
    # never carries over into the next seeded episode, so a seeded reset after it starts from home.
    chain_episodes: bool = Field(
        True,
        description="Abduct from where the last episode's stop left the robot (the seed's "
        "protocol) [S]; False: from the jittered home pose every episode.",
    )


class HomingEnv(RenderMixin, gym.Env):
    """Seed 002's homing task in PyBullet (module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(
        self,
        scenario: str | Path | Scenario | WorldSpec | None = None,
        max_steps: int = 500,
        config: HomingConfig | None = None,
        render_mode: str | None = None,
        render_camera: str = "scene",
        render_size: tuple[int, int] | None = None,
    ) -> None:
        self._init_render(render_mode, render_camera, render_size)
        self.cfg = config or HomingConfig()
        self.max_steps = int(max_steps)
        self.world = World(homing_world(scenario))
        self.camera = ForwardCamera(self.world.robot, *CAMERA_PX)
        n = histogram_size(BIN_SIZE) * self.cfg.strips
        self.obs_layout = homing_obs_layout(BIN_SIZE, self.cfg.strips)
        self.observation_space = spaces.Box(0.0, 1.0, (2 * n,), dtype=np.float32)
        self.action_space = spaces.Discrete(4)
        self._action_substeps = max(1, int(round(self.cfg.step_s / self.world.dt)))
        hx, hy, hyaw = self.cfg.home
        self.home_xy = np.array([hx, hy], dtype=float)
        self.world.robot.reset_pose(hx, hy, math.radians(hyaw))
        self.world.step(2)
        self.home_rgb = self.camera.render().rgb
        self.home_hist = homing_histograms(self.home_rgb, self.cfg.strips)
        self.home_ranges = self._ranges()  # the range rays at the home pose, with the snapshot
        self._hist = self.home_hist
        self._steps = 0
        self._episodes = 0
        self._stopped = False
        self._seeded = False
        """Whether the current episode began with a seeded reset (only such are chained from)."""
        self._dist = 0.0
        self.last_rgb = self.home_rgb
        self._snapshot = WorldSnapshot(self.world)
        """The physics state at the home pose: an episode that starts from home starts from it
        (contact caches included), so a seed reproduces its episode."""

    # ------------------------------------------------------------------------------- sensing
    def _observe(self) -> np.ndarray:
        self.last_rgb = self.camera.render().rgb
        self._hist = homing_histograms(self.last_rgb, self.cfg.strips)
        return np.concatenate([self._hist, self.home_hist]).astype(np.float32)

    def _ranges(self) -> np.ndarray:
        """The robot's range rays now (m, at ``Robot.RAY_BEARINGS_DEG``, -90..90 degrees)."""
        return np.asarray(self.world.robot.ranges().distances, dtype=float)

    def _sensed(self) -> dict[str, Any]:
        """The range rays, in ``info``: now (``ranges_m``) and at the home pose when the
        snapshot was taken (``home_ranges_m``), and the wheel odometry's pose (``odometry``):
        the robot's own sensors, beside the picture."""
        return {
            "ranges_m": self._ranges(),
            "home_ranges_m": self.home_ranges.copy(),
            "ray_bearings_deg": np.array(self.world.robot.RAY_BEARINGS_DEG, dtype=float),
            "odometry": self.world.robot.odometry(),
        }

    def home_distance(self) -> float:
        """Ground truth: the robot's distance to the home position (scoring only)."""
        x, y, _ = self.world.robot.pose()
        return float(np.hypot(x - self.home_xy[0], y - self.home_xy[1]))

    # ------------------------------------------------------------------------------- motion
    def _drive(self, v: float, omega: float, seconds: float) -> None:
        robot = self.world.robot
        robot.drive(v, omega)
        self.world.step(max(1, int(round(seconds / self.world.dt))))
        robot.drive(0.0, 0.0)
        self.world.step(2)

    def _ahead_blocked(self) -> bool:
        r = self.world.robot.ranges()
        ahead = np.abs(r.bearings_deg) <= 30.0
        return bool(np.min(r.distances[ahead]) < self.cfg.reflex_m)

    def _abduct(self, rng: np.random.Generator) -> None:
        """The seed's U-shaped abduction: back a leg, back round a half circle, back a leg."""
        c = self.cfg
        speed = 0.4
        leg1 = float(rng.uniform(*c.leg1_m))
        radius = float(rng.uniform(*c.radius_m))
        leg2 = float(rng.uniform(*c.leg2_m))
        side = 1.0 if rng.random() < 0.5 else -1.0
        self._drive(-speed, 0.0, leg1 / speed)
        self._drive(-speed, side * speed / radius, math.pi * radius / speed)
        self._drive(-speed, 0.0, leg2 / speed)

    # ------------------------------------------------------------------------------- gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        rng = self.np_random
        c = self.cfg
        if seed is not None:  # the camera's pixel noise and the wheels' miscalibration
            self.world.seed_sensors(np.random.default_rng(np.random.SeedSequence([seed, 1])))
        if self._episodes == 0 or not c.chain_episodes or not self._stopped or not self._seeded:
            self._snapshot.restore()
            hx, hy, hyaw = c.home
            j, jd = c.start_jitter_m, c.start_jitter_deg
            self.world.robot.reset_pose(
                hx + float(rng.uniform(-j, j)),
                hy + float(rng.uniform(-j, j)),
                math.radians(hyaw + float(rng.uniform(-jd, jd))),
            )
            self.world.step(2)
        self._abduct(rng)
        self.world.reset_clock()
        self._episodes += 1
        self._steps = 0
        self._stopped = False
        self._seeded = seed is not None
        self._dist = self.home_distance()
        return self._observe(), {
            "is_success": False,
            "home_distance_m": self._dist,
            **self._sensed(),
        }

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        c = self.cfg
        a = int(np.asarray(action).reshape(-1)[0])
        if not 0 <= a <= 3:
            raise ValueError(f"action {a}: expected 0 (forward), 1 (left), 2 (right), 3 (stop)")
        self._steps += 1
        reward, reflex = 0.0, False
        if a == STOP:
            self._stopped = True
            d = self.home_distance()
            home = d < c.home_radius_m
            reward = (
                c.goal_reward * (1.0 - self._steps / self.max_steps) if home else -c.wrong_stop_cost
            )
            info = {
                "is_success": home,
                "wrong_stop": not home,
                "stopped": True,
                "reflex": False,
                "home_distance_m": d,
                **self._sensed(),
            }
            return (
                np.concatenate([self._hist, self.home_hist]).astype(np.float32),
                float(reward),
                True,
                False,
                info,
            )
        if a == FORWARD:
            if self._ahead_blocked():
                reflex = True
                self._drive(-0.3, 0.0, c.reflex_back_m / 0.3)
                reward -= c.reflex_cost
            else:
                self._drive(c.forward_m / c.step_s, 0.0, c.step_s)
            reward -= c.step_cost
        else:
            sign = 1.0 if a == LEFT else -1.0
            self._drive(0.0, sign * math.radians(c.turn_deg) / c.step_s, c.step_s)
            reward -= c.turn_cost
        d = self.home_distance()
        reward += c.progress_reward * (self._dist - d)
        self._dist = d
        obs = self._observe()
        truncated = self._steps >= self.max_steps
        return (
            obs,
            float(reward),
            False,
            bool(truncated),
            {
                "is_success": False,
                "wrong_stop": False,
                "stopped": False,
                "reflex": reflex,
                "home_distance_m": self.home_distance(),
                **self._sensed(),
            },
        )

    def _robot_view(self) -> np.ndarray:
        """The robot's own camera: the last picture the task's observation was made from."""
        return self.last_rgb.copy()

    def close(self) -> None:
        self.world.close()
