"""``hybrid_nav/PointMass-v0``: the 2-D point-mass course of seed 001 (docs/learning-spec.md, E).

Pure NumPy (no PyBullet), so one step costs a few microseconds.

Dynamics (seed 001 §1, spec E.1), explicit Euler with ``dt = 0.1`` s, unit mass::

    v_{t+1} = v_t + (f_t - rho_t) dt          rho_t ~ N(0, noise_std) per axis, per step
    p_{t+1} = p_t + v_t dt                    (the OLD velocity v_t: explicit Euler)

``rho`` is drawn from the env's ``np_random`` (seeded by ``reset(seed=...)``); 0.1 is read as a
standard deviation [D] (spec J.4). There is no damping (the seed has none).

Course (spec E.2, [D]): the workspace is the square ``[-1, 1]^2`` with walls; an obstacle bar
``[-0.1, 0.1] x [-0.5, 0.5]`` stands in the middle, so a robot spawned left of it must travel
above or below it. The robot is a point. A move that would end outside the walls or inside the
bar is stopped per axis (a frictionless wall): the blocked coordinate keeps its old value and
its velocity is set to zero, the free coordinate moves on (the robot slides along the face).

Observation: Box float32 (4,), :data:`OBS_LAYOUT` = ``x, y, vx, vy`` (m, m/s). The point mass's
own state, as the seed's actor reads it (§3.1).
Action: Box(-1, 1, (2,)): the force ``(f_x, f_y)`` in units of ``force_scale`` (N, unit mass),
clipped to the box.
Start: position uniform over the free workspace (rejection of spawns inside the bar), velocity 0
(§2). A spawn inside the goal disc can happen, as in the seed, and ends on the first step.
Reward (§4.1, weights [D] in :class:`PointMassConfig`)::

    r_t = -w_dist * ||p_{t+1} - goal|| - w_time  (+ goal_reward on reaching the goal)

Termination: the move ``p_t -> p_{t+1}`` passes within ``goal_radius`` of the goal
(``info['is_success'] = True``). [D] The swept segment, not only its end point, is tested: at
2 m/s one step covers 0.2 m, the goal disc's diameter, so an end-point test would let a mass
fly through the goal unseen.
Truncation: ``max_steps`` steps (1800, spec E.6).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from pydantic import ConfigDict, Field

from hybrid_nav.config import Config

OBS_LAYOUT = ["x", "y", "vx", "vy"]
"""The observation's entries, in order."""


class PointMassConfig(Config):
    """The course and its reward. Every value the seed leaves open is marked [D] (our choice)."""

    model_config = ConfigDict(frozen=True)

    dt: float = Field(0.1, description="Euler step (s), seed §1.")
    noise_std: float = Field(
        0.1, description="Disturbance force std per axis, N(0, 0.1) of §1 read as a std [D]."
    )
    force_scale: float = Field(
        1.0,
        description="Force per unit action (N on a unit mass) [D]: crossing the course takes ~3-4 "
        "s.",
    )
    bounds: tuple[float, float, float, float] = Field(
        (-1.0, 1.0, -1.0, 1.0),
        description="Workspace walls x_min, x_max, y_min, y_max [D] (spec E.2).",
    )
    obstacle: tuple[float, float, float, float] = Field(
        (-0.1, 0.1, -0.5, 0.5),
        description="The bar in the middle, x_min, x_max, y_min, y_max [D] (0.2 x 1.0 centred at "
        "the origin).",
    )
    goal: tuple[float, float] = Field((0.8, 0.0), description="Goal position, seed §2.")
    goal_radius: float = Field(0.1, description="Success radius (the seed's epsilon 0.1), §2.")
    # Kept small beside the time penalty: the seed notes that a distance-dominated reward parks the
    # robot on the near side of the bar.
    w_dist: float = Field(0.1, description="Linear distance-to-goal penalty per step [D].")
    w_time: float = Field(0.1, description="Time penalty per step [D].")
    goal_reward: float = Field(
        10.0, description="Reward on reaching the goal (the seed's implied third term) [D]."
    )


def _segment_distance(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance from point ``q`` to the segment ``a -> b``."""
    ab = b - a
    denom = float(ab @ ab)
    t = 0.0 if denom == 0.0 else float(np.clip((q - a) @ ab / denom, 0.0, 1.0))
    return float(np.linalg.norm(a + t * ab - q))


class PointMassEnv(gym.Env):
    """The seed-001 point mass between walls with a bar in the middle (module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    obs_layout = list(OBS_LAYOUT)

    def __init__(
        self,
        max_steps: int = 1800,
        config: PointMassConfig | None = None,
        spawn_box: tuple[float, float, float, float] | None = None,
        render_mode: str | None = None,
        render_size: int = 120,
    ) -> None:
        """``spawn_box`` (x_min, x_max, y_min, y_max) narrows the uniform spawn region (tests
        and figures use it); by default spawns cover the whole free workspace.
        ``render_mode="rgb_array"``: :meth:`render` draws the course from above
        (``render_size`` pixels square)."""
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r}: expected None or 'rgb_array'")
        self.render_mode = render_mode
        self.render_size = int(render_size)
        self.cfg = config or PointMassConfig()
        self.max_steps = int(max_steps)
        self.spawn_box = tuple(spawn_box) if spawn_box is not None else self.cfg.bounds
        self.goal = np.array(self.cfg.goal, dtype=float)
        vmax = np.float32(np.inf)
        self.observation_space = spaces.Box(
            low=np.array([self.cfg.bounds[0], self.cfg.bounds[2], -vmax, -vmax], np.float32),
            high=np.array([self.cfg.bounds[1], self.cfg.bounds[3], vmax, vmax], np.float32),
            dtype=np.float32,
        )
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self.pos = np.zeros(2)
        self.vel = np.zeros(2)
        self._steps = 0

    # ------------------------------------------------------------------------------- geometry
    def free(self, p: np.ndarray) -> bool:
        """Whether point ``p`` lies inside the walls and outside the bar."""
        x0, x1, y0, y1 = self.cfg.bounds
        if not (x0 <= p[0] <= x1 and y0 <= p[1] <= y1):
            return False
        ox0, ox1, oy0, oy1 = self.cfg.obstacle
        return not (ox0 <= p[0] <= ox1 and oy0 <= p[1] <= oy1)

    def distance(self, p: np.ndarray | None = None) -> float:
        p = self.pos if p is None else p
        return float(np.linalg.norm(p - self.goal))

    def _obs(self) -> np.ndarray:
        return np.array([*self.pos, *self.vel], dtype=np.float32)

    def render(self) -> np.ndarray | None:
        """The course from above (``render_size`` square, uint8 RGB): the walls' interior
        white, the bar grey, the goal disc green, the point mass red; None without a render
        mode."""
        if self.render_mode != "rgb_array":
            return None
        n = self.render_size
        x0, x1, y0, y1 = self.cfg.bounds
        xs = x0 + (np.arange(n) + 0.5) * (x1 - x0) / n
        ys = y1 - (np.arange(n) + 0.5) * (y1 - y0) / n  # image rows top-down
        gx, gy = np.meshgrid(xs, ys)
        img = np.full((n, n, 3), 255, np.uint8)
        ox0, ox1, oy0, oy1 = self.cfg.obstacle
        img[(gx >= ox0) & (gx <= ox1) & (gy >= oy0) & (gy <= oy1)] = (120, 120, 120)
        img[np.hypot(gx - self.goal[0], gy - self.goal[1]) <= self.cfg.goal_radius] = (0, 170, 0)
        dot = max(0.03, 2.5 * (x1 - x0) / n)
        img[np.hypot(gx - self.pos[0], gy - self.pos[1]) <= dot] = (220, 0, 0)
        img[[0, -1], :] = img[:, [0, -1]] = (0, 0, 0)  # the walls
        return img

    # ------------------------------------------------------------------------------- gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Uniform spawn over the free part of ``spawn_box``, at rest (seed §2). ``options``
        may give ``{"pos": (x, y)}`` to start at a chosen free point (spawn maps)."""
        super().reset(seed=seed)
        if options and "pos" in options:
            p = np.asarray(options["pos"], dtype=float)
            if not self.free(p):
                raise ValueError(f"start {tuple(p)} is not in the free workspace")
        else:
            x0, x1, y0, y1 = self.spawn_box
            while True:
                p = self.np_random.uniform([x0, y0], [x1, y1])
                if self.free(p):
                    break
        self.pos, self.vel, self._steps = p.astype(float), np.zeros(2), 0
        return self._obs(), {"is_success": False}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        c = self.cfg
        f = np.clip(np.asarray(action, dtype=float), -1.0, 1.0) * c.force_scale
        rho = self.np_random.normal(0.0, c.noise_std, size=2)
        # seed §1: v_{t+1} = v_t + (f_t - rho_t) dt ; p_{t+1} = p_t + v_t dt (old velocity)
        new_vel = self.vel + (f - rho) * c.dt
        cand = self.pos + self.vel * c.dt
        if self.free(cand):
            new_pos = cand
        else:  # contact: stop the blocked axis, slide along the other (module docstring)
            new_pos = self.pos.copy()
            for axis in (0, 1):
                trial = new_pos.copy()
                trial[axis] = cand[axis]
                if self.free(trial):
                    new_pos = trial
                else:
                    new_vel[axis] = 0.0
        old_pos, self.pos, self.vel = self.pos, new_pos, new_vel
        self._steps += 1
        d = self.distance()
        success = _segment_distance(self.goal, old_pos, new_pos) < c.goal_radius
        reward = -c.w_dist * d - c.w_time + (c.goal_reward if success else 0.0)
        truncated = self._steps >= self.max_steps and not success
        return (
            self._obs(),
            float(reward),
            bool(success),
            bool(truncated),
            {"is_success": bool(success), "distance": d},
        )
