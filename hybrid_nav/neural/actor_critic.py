"""Foster place-cell actor-critic for approaching the table (seed 000, slides "Neural Actor
Critic Learning (Foster et al)" to "Actor Critic Equations II"; docs/learning-spec.md section A).

Read top to bottom:

1. :class:`ActorCriticConfig`: every hyper-parameter; the defaults are the shipped checkpoint.
2. Perceived landmark position ``p``: egocentric (x ahead, y left, metres, from the omni camera)
   out of the Approach observation's bearing and range estimate (never ground truth); while
   the landmark is briefly lost, ``p`` is carried on by dead reckoning from the robot's own
   commands (:class:`~hybrid_nav.sensing.reflexes.Odometry`).
3. Place cells (equations I): ``f_i(p) = exp(-||p - s_i||^2 / 2 sigma^2)`` on a square grid.
4. Critic ``C(p) = sum_i w_i f_i(p)`` and eight action cells ``a_j(p) = sum_i z_ji f_i(p)``
   (equations II), ``P_j = exp(2 a_j) / sum_k exp(2 a_k)``.
5. TD error ``delta = R + gamma C(p') - C(p)`` (``C(p') = 0`` at the goal), critic
   ``dw_i = alpha_c delta f_i(p)``, actor ``dz_ji = alpha_a delta f_i(p) g_j`` with
   ``g_j = 1`` for the action taken; the guidance rules (slide "Guided Actor-Critic") replace
   ``delta`` in the actor's update when no reward came: +kappa when the robot moved closer to
   the goal state, -kappa otherwise ("moved" by its own odometry, applied to the perceived p).
6. The hybrid arbitration (lecture, section 0 of the spec): the learned actor drives only while
   the way is clear. Near obstacles (short frontal range rays, or the bumper) a reactive,
   symbolic avoid layer takes over, as the lecture's "wander and avoid obstacles" does; with
   the landmark lost for longer than the dead-reckoning memory (1 s), a symbolic search goes
   round, by dead reckoning, to the side it was seen from (the landmark's hood hides it from
   the sides), and turns on the spot when it gives up. Steps taken by those layers are *not*
   learned from: the actor did not choose them (``g_j`` is undefined), and the critic is kept
   to the actor's own policy. In the tree, wander takes over when the landmark is not in sight
   and may hand the wheel back while :attr:`PlaceCellActorCritic.searching`.

Reward: the seed's ``R_t = 1`` at the goal, else 0: the task's success (which terminates) in
training, the sensed goal (``PhaseSpec``) when learning online in the tree; the task's shaped
reward is not used (it is computed from ground truth).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from hybrid_nav.errors import CheckpointError, ConfigError
from hybrid_nav.neural.base import Learner, Transition
from hybrid_nav.neural.configs.actor_critic import ActorCriticConfig
from hybrid_nav.sensing.geometry import GEOMETRY, MAX_SPEED, MAX_TURN, RAY_BEARINGS_DEG
from hybrid_nav.sensing.reflexes import AvoidLayer, Escape, Odometry, avoidance_turn

# Approach observation layout (hybrid_nav.sensing.observations.approach_observation)
_IN_SIGHT, _SIN_B, _COS_B, _RANGE = 0, 1, 2, 5
_RAYS = slice(6, 6 + len(RAY_BEARINGS_DEG))
_BUMPER = 6 + len(RAY_BEARINGS_DEG)

N_ACTIONS = 8
"""Eight action cells, one per direction [S]."""


def _moved(
    p: np.ndarray, before: tuple[float, float, float], after: tuple[float, float, float]
) -> np.ndarray:
    """A landmark seen at ``p`` (camera frame) from camera pose ``before`` (odometry frame), as
    seen from camera pose ``after``."""
    bx, by, byaw = before
    ax, ay, ayaw = after
    lx = bx + math.cos(byaw) * p[0] - math.sin(byaw) * p[1]
    ly = by + math.sin(byaw) * p[0] + math.cos(byaw) * p[1]
    dx, dy = lx - ax, ly - ay
    return np.array(
        [math.cos(ayaw) * dx + math.sin(ayaw) * dy, -math.sin(ayaw) * dx + math.cos(ayaw) * dy]
    )


class FosterEquations:
    """The place-cell actor-critic's equations (Foster et al.; slides "Actor critic equations
    I/II"), shared by :class:`PlaceCellActorCritic` and the modules of the modular actor-critic
    (``hybrid_nav.neural.mac``). A user holds ``centres`` (s_i, N x d), ``w`` (critic, N),
    ``z`` (action cells, A x N) and a ``config`` with ``extent_m``, ``sigma_m``, ``beta``,
    ``gamma``, ``critic_lr``, ``actor_lr`` and, for the guidance rules, ``guidance_target``,
    ``goal_range_m``, ``guidance_kappa``, ``guidance_deadband_m``."""

    centres: np.ndarray
    w: np.ndarray
    z: np.ndarray
    config: Any

    def place_cells(self, p: np.ndarray) -> np.ndarray:
        """f_i(p) = exp(-||p - s_i||^2 / (2 sigma^2)) (equations I); p beyond the grid is
        clipped to its edge (the farthest cells keep firing)."""
        lim = self.config.extent_m
        d2 = np.sum((self.centres - np.clip(p, -lim, lim)) ** 2, axis=1)
        return np.exp(-d2 / (2.0 * self.config.sigma_m**2))

    def critic(self, f: np.ndarray) -> float:
        """C(p) = sum_i w_i f_i(p) (equations I)."""
        return float(self.w @ f)

    def action_cells(self, f: np.ndarray) -> np.ndarray:
        """a_j(p) = sum_i z_ji f_i(p) (equations II)."""
        return self.z @ f

    def action_probabilities(self, f: np.ndarray) -> np.ndarray:
        """P_j = exp(2 a_j) / sum_k exp(2 a_k) (equations II; 2 = ``beta``)."""
        x = self.config.beta * self.action_cells(f)
        x = np.exp(x - x.max())
        return x / x.sum()

    def td_error(self, reward: float, f: np.ndarray, f_next: np.ndarray | None) -> float:
        """delta_t = R_t + gamma C(p_t+1) - C(p_t); C(p_t+1) = 0 at the goal (``f_next`` None)
        (equations I)."""
        c_next = 0.0 if f_next is None else self.critic(f_next)
        return reward + self.config.gamma * c_next - self.critic(f)

    def update(self, f: np.ndarray, action: int, delta: float, delta_actor: float) -> None:
        """Critic dw_i = alpha_c delta f_i(p_t) (equations I); actor dz_ji = alpha_a
        delta_actor f_i(p_t) g_j(t), g_j = 1 for the action taken, else 0 (equations II)."""
        c = self.config
        self.w += c.critic_lr * delta * f
        self.z[action] += c.actor_lr * delta_actor * f

    def guidance_signal(self, p: np.ndarray, p_next: np.ndarray) -> float:
        """The guidance rules: a reward if the robot moved closer to the goal state, a
        punishment otherwise (0 inside the dead band); of size kappa (``guidance_size`` ``sign``,
        the default of configs without the field) or kappa x the progress in steps at full
        speed, clipped to +-kappa (``progress``)."""
        c = self.config
        if c.guidance_target == "range":
            d, d_next = float(np.hypot(*p)), float(np.hypot(*p_next))
        else:
            goal = np.array([c.goal_range_m, 0.0])
            d, d_next = float(np.hypot(*(p - goal))), float(np.hypot(*(p_next - goal)))
        if abs(d - d_next) < c.guidance_deadband_m:
            return 0.0
        if getattr(c, "guidance_size", "sign") == "progress":
            return c.guidance_kappa * float(np.clip((d - d_next) / c.guidance_step_m, -1, 1))
        return c.guidance_kappa if d_next < d else -c.guidance_kappa


class PlaceCellActorCritic(FosterEquations, Learner):
    """Place cells -> critic C and eight action cells; TD learning with guidance (module doc)."""

    name: ClassVar[str] = "actor_critic"
    tasks: ClassVar[tuple[str, ...]] = ("approach",)
    Config: ClassVar[type] = ActorCriticConfig

    def __init__(
        self, config: ActorCriticConfig, obs_layout: list[str], rng: np.random.Generator
    ) -> None:
        super().__init__(config, obs_layout, rng)
        c = config
        if c.guidance_mode not in ("replace", "add"):
            raise ConfigError(f"guidance_mode: expected replace or add, got {c.guidance_mode!r}")
        if c.guidance_motion not in ("odometry", "perceived"):
            raise ConfigError(
                f"guidance_motion: expected odometry or perceived, got {c.guidance_motion!r}"
            )
        if c.guidance_size not in ("sign", "progress"):
            raise ConfigError(f"guidance_size: expected sign or progress, got {c.guidance_size!r}")
        if c.guidance_target not in ("goal_state", "range"):
            raise ConfigError(
                f"guidance_target: expected goal_state or range, got {c.guidance_target!r}"
            )
        axis = np.arange(-c.extent_m, c.extent_m + 1e-9, c.spacing_m)
        gx, gy = np.meshgrid(axis, axis, indexing="ij")
        self.centres = np.stack([gx.ravel(), gy.ravel()], axis=1)  # s_i, (N, 2)
        n = len(self.centres)
        self.w = rng.uniform(-c.init_scale, c.init_scale, n) if c.init_scale else np.zeros(n)
        self.z = (
            rng.uniform(-c.init_scale, c.init_scale, (N_ACTIONS, n))
            if c.init_scale
            else np.zeros((N_ACTIONS, n))
        )
        theta = np.radians(np.arange(N_ACTIONS) * 45.0)
        reverse = np.where(np.cos(theta) < -1e-9, -1.0, 1.0)
        self.commands = np.stack(
            [np.cos(theta), c.turn_gain * np.sin(theta) * reverse], axis=1
        ).round(6)  # (8, 2) normalised [v, omega]
        self.samples = 0
        """Learning steps taken (the slides' "samples")."""
        self.reset()

    # ------------------------------------------------------------------ perception
    def reset(self) -> None:
        c = self.config
        self._odom = Odometry()
        self._last_cmd = np.zeros(2)
        self._landmark: np.ndarray | None = None  # odometry frame (camera's landmark estimate)
        self._seen_dir: np.ndarray | None = None  # mean direction landmark -> robot while seen
        self._lost = 0
        self._side = 1.0
        self._avoid_layer = AvoidLayer(Escape(c.escape_steps, 0.8, control_dt=c.control_dt))
        self._cached: tuple[np.ndarray, np.ndarray | None] | None = None
        self._step: tuple[str, np.ndarray | None, int] = ("none", None, -1)

    def _camera(self) -> tuple[float, float, float]:
        o = self._odom
        return (
            o.x + GEOMETRY.mast_x * math.cos(o.yaw),
            o.y + GEOMETRY.mast_x * math.sin(o.yaw),
            o.yaw,
        )

    def _perceive(self, obs: np.ndarray, keep: bool = False) -> np.ndarray | None:
        """The perceived landmark position p (camera frame, x ahead, y left) for a new
        observation, after dead reckoning the last command; None when it is unknown. With
        ``keep`` (from :meth:`observe`) the next :meth:`act` on the same observation reuses it
        rather than dead reckoning twice."""
        if self._cached is not None and np.array_equal(self._cached[0], obs):
            p_cached, self._cached = self._cached[1], None  # observe() saw this one already
            return p_cached
        c = self.config
        self._odom.integrate(
            self._last_cmd[0] * MAX_SPEED, self._last_cmd[1] * MAX_TURN, c.control_dt
        )
        cx, cy, yaw = self._camera()
        p: np.ndarray | None = None
        range_m = float(obs[_RANGE]) * 10.0
        if obs[_IN_SIGHT] > 0.5 and range_m > 0.0:
            bearing = math.atan2(float(obs[_SIN_B]), float(obs[_COS_B]))
            p = np.array([range_m * math.cos(bearing), range_m * math.sin(bearing)])
            self._landmark = np.array(
                [
                    cx + math.cos(yaw) * p[0] - math.sin(yaw) * p[1],
                    cy + math.sin(yaw) * p[0] + math.cos(yaw) * p[1],
                ]
            )
            self._lost = 0
            self._side = 1.0 if p[1] >= 0 else -1.0
            d = np.array([cx, cy]) - self._landmark
            d /= max(float(np.hypot(*d)), 1e-9)
            self._seen_dir = d if self._seen_dir is None else 0.9 * self._seen_dir + 0.1 * d
        elif self._landmark is not None:
            self._lost += 1
            if self._lost <= c.memory_steps:  # dead-reckoned stand-in for the lost sighting
                dx, dy = self._landmark[0] - cx, self._landmark[1] - cy
                p = np.array(
                    [
                        math.cos(yaw) * dx + math.sin(yaw) * dy,
                        -math.sin(yaw) * dx + math.cos(yaw) * dy,
                    ]
                )
        self._cached = (np.array(obs, copy=True), p) if keep else None
        return p

    # ------------------------------------------------------------------ acting (arbitration)
    def _avoid(self, obs: np.ndarray, p: np.ndarray | None) -> np.ndarray | None:
        """The symbolic avoid layer's command, or None when the way is clear."""
        c = self.config
        rays = np.asarray(obs[_RAYS], dtype=float)
        turn, speed = avoidance_turn(rays, c.avoid_distance, c.avoid_gain)
        near_goal = p is not None and float(np.hypot(*p)) < c.goal_range_m + 0.9
        bumped = bool(obs[_BUMPER] > 0.5)
        blocked = (speed < c.avoid_speed or bumped) and not near_goal
        return self._avoid_layer.command(rays, turn, speed, blocked, bumped, p)

    def _search(self) -> np.ndarray:
        """The symbolic search layer: go round to the side the landmark was seen from (dead
        reckoning), face it; never seen or given up: turn on the spot."""
        c = self.config
        if self._landmark is None or self._seen_dir is None or self._lost > c.recover_steps:
            return np.array([0.0, 0.6 * self._side])
        cx, cy, yaw = self._camera()
        lm = self._landmark
        here = math.atan2(cy - lm[1], cx - lm[0])
        seen = math.atan2(self._seen_dir[1], self._seen_dir[0])
        side = 1.0 if (seen - here + math.pi) % (2 * math.pi) - math.pi >= 0 else -1.0
        target = here + side * math.radians(c.recover_swing_deg)
        goal = lm + c.recover_radius_m * np.array([math.cos(target), math.sin(target)])
        wx, wy = self._odom.to_robot(*goal)
        if math.hypot(wx, wy) > 0.15:
            b = math.atan2(wy, wx)
            return np.array([0.7 * max(0.0, math.cos(b)) ** 4, 1.6 * b])
        lx, ly = self._odom.to_robot(*lm)
        return np.array([0.0, 1.6 * math.atan2(ly, lx)])

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Arbitrate: avoid layer if an obstacle is near, search layer if the landmark is
        unknown, else the actor (sampled from P_j when exploring, argmax a_j otherwise)."""
        obs = np.asarray(obs, dtype=np.float32)
        p = self._perceive(obs)
        cmd = self._avoid(obs, p)
        if cmd is not None:
            self._step = ("avoid", p, -1)
        elif p is None:
            cmd = self._search()
            self._step = ("search", None, -1)
        else:
            f = self.place_cells(p)
            if explore:
                j = int(self.rng.choice(N_ACTIONS, p=self.action_probabilities(f)))
            else:
                j = int(np.argmax(self.action_cells(f)))
            cmd = self.commands[j]
            self._step = ("actor", p, j)
        self._last_cmd = np.clip(np.asarray(cmd, dtype=float), -1.0, 1.0)
        return self._last_cmd.astype(np.float32)

    @property
    def searching(self) -> bool:
        """The landmark was seen and is lost, and the search layer has not given up yet (as
        :attr:`hybrid_nav.controllers.base.Controller.searching`: in the tree, wander may hand
        this controller the wheel while it goes round to find the landmark again)."""
        return (
            self._landmark is not None
            and self._lost > 0
            and self._lost <= self.config.recover_steps
        )

    @property
    def mode(self) -> str:
        """Which layer chose the last action: ``actor``, ``avoid`` or ``search``."""
        return self._step[0]

    # ------------------------------------------------------------------ learning
    def observe(self, t: Transition) -> dict[str, float]:
        """One TD step on an actor-chosen transition (avoid and search steps are not learned)."""
        mode, p, j = self._step
        goal = bool(t.terminated and t.info.get("is_success", False))
        reward = 1.0 if goal else 0.0  # R_t = 1 at the goal location [S]
        before = self._camera()
        p_next = self._perceive(np.asarray(t.next_obs, dtype=np.float32), keep=True)
        if mode != "actor" or p is None or (p_next is None and not t.terminated):
            return {}
        p_moved = p_next
        if self.config.guidance_motion == "odometry":  # p carried by the robot's own motion
            p_moved = _moved(p, before, self._camera())
        f = self.place_cells(p)
        f_next = None if t.terminated or p_next is None else self.place_cells(p_next)
        delta = self.td_error(reward, f, f_next)
        delta_actor = delta
        if self.config.guidance and reward == 0.0 and p_moved is not None:
            g = self.guidance_signal(p, p_moved)
            delta_actor = g if self.config.guidance_mode == "replace" else delta + g
        self.update(f, j, delta, delta_actor)
        self.samples += 1
        return {"td_error": delta}

    # ------------------------------------------------------------------ state
    def critic_map(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """C(p) on a grid of perceived positions (rows ys, columns xs), for the critic plots."""
        out = np.empty((len(ys), len(xs)))
        for r, y in enumerate(ys):
            for k, x in enumerate(xs):
                out[r, k] = self.critic(self.place_cells(np.array([x, y])))
        return out

    def state_dict(self) -> dict[str, np.ndarray]:
        return {"w": self.w.copy(), "z": self.z.copy(), "centres": self.centres.copy()}

    def load_state_dict(self, weights: dict[str, np.ndarray]) -> None:
        for key, ref in (("w", self.w), ("z", self.z)):
            if key not in weights or np.shape(weights[key]) != ref.shape:
                raise CheckpointError(
                    f"actor_critic weights: '{key}' missing or not of shape {ref.shape}"
                )
        self.w = np.array(weights["w"], dtype=float)
        self.z = np.array(weights["z"], dtype=float)

    def extra_state(self) -> dict[str, Any]:
        return {**super().extra_state(), "samples": self.samples}

    def load_extra_state(self, extra: dict[str, Any]) -> None:
        super().load_extra_state(extra)
        self.samples = int(extra.get("samples", 0))
