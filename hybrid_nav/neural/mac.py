"""Modular actor-critic (MAC) for approaching the landmark with a pan/tilt camera on two robot
types (Muse & Wermter, Cognitive Computation 1, 2009; seed 000, slides "Development of the MAC
Architecture (Muse et al.)" and "... Separate control"; docs/learning-spec.md section B).

Read top to bottom:

1. :class:`MacConfig`: every hyper-parameter; the defaults are the shipped checkpoint.
2. Two modules, each a Foster place-cell actor-critic (the equations of
   :class:`~hybrid_nav.neural.actor_critic.FosterEquations`, spec B.4 [D]): Gaussian place cells
   over the module's two inputs, a critic cell C and action cells, soft-max ``exp(2 a_j)``.

   - **Camera module** [S]: input the landmark's image position (X, Y) (right and up positive,
     in [-1, 1]); actions {U tilt up, D tilt down, PL pan left, PR pan right}, a fixed servo
     step each. Reward ``R = 1`` when the landmark lies in the central window (spec B.5 [D]);
     losing it from the image ends the module's trial without reward.
   - **Base module** [S]: input the camera's pan and tilt (P, T) from the servos; actions
     {F forward, B backward, RL rotate left, RR rotate right}. Reward ``R = 1`` at the approach
     goal (the task's success, which terminates; spec B.5 [D]).

3. Learning in each module (equations I-II, as the place-cell learner): ``delta = R + gamma
   C(s') - C(s)`` (``C(s') = 0`` at a terminal), critic ``dw_i = alpha_c delta f_i(s)``, actor
   ``dz_ji = alpha_a delta_actor f_i(s) g_j`` for the action taken. The guidance rules (slide
   "Guided Actor-Critic") replace ``delta`` in the actor when no reward came: +kappa when the
   module moved closer to its goal state, -kappa otherwise. Camera: closer to the image centre.
   Base: the landmark position perceived from the camera (bearing = P + the pixel's bearing;
   range from the elevation), carried by the robot's own motion this step (dead reckoning of
   its command), closer to the goal state (the landmark dead ahead at ``goal_range_m``; the
   distance weighs the bearing, :meth:`ModularActorCritic.goal_distance`, so that driving on
   with the landmark well off to the side is not "closer").
4. Both modules act every step ("dynamically coupled": when the base moves, the landmark moves in
   the image and the camera module pans to keep it), so the action is ``[v, omega, pan_rate,
   tilt_rate]`` (:data:`hybrid_nav.sensing.phases.PAN_TILT_APPROACH`).
5. Hybrid arbitration (not learned, as in the place-cell learner): with the landmark not in the
   image, a search layer pans the head back to the front (at the tilt it last saw the landmark
   at) and turns the base on the spot towards the side it was last seen on (a full turn, then
   a short drive ahead, and again: a low camera loses the landmark behind obstacles); near obstacles
   (frontal rays, bumper) an avoid layer drives the base (turning away no faster than the camera
   module can follow, then driving on past), while the camera module keeps tracking. Steps the
   layers chose are not learned from by the module they overrode.

Nothing in the learner knows the platform: the same weights drive the tall and the short robot
("no retraining", the paper's claim; measured by ``bench/bench_mac.py``). The platform's camera
alignment (height, mount, field of view, tilt limits and home tilt) lives in the simulator
(``hybrid_nav.sim.robot.PAN_TILT_PLATFORMS``); the learner reads image coordinates and servo
angles only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from hybrid_nav.errors import CheckpointError
from hybrid_nav.neural.actor_critic import FosterEquations, _moved
from hybrid_nav.neural.base import Learner, Transition
from hybrid_nav.neural.configs.mac import MacConfig
from hybrid_nav.sensing.geometry import MAX_SPEED, MAX_TURN, RAY_BEARINGS_DEG
from hybrid_nav.sensing.reflexes import AvoidLayer, Escape, Odometry, avoidance_turn

# Pan/tilt approach observation layout (hybrid_nav.sensing.phases.PAN_TILT_LAYOUT)
_SEEN, _X, _Y, _PAN, _TILT, _SIN_B, _COS_B, _RANGE = 0, 1, 2, 4, 5, 6, 7, 8
_RAYS = slice(9, 9 + len(RAY_BEARINGS_DEG))
_BUMPER = 9 + len(RAY_BEARINGS_DEG)

CAMERA_ACTIONS = ("U", "D", "PL", "PR")
"""The camera module's action cells [S]: tilt up, tilt down, pan left, pan right."""
BASE_ACTIONS = ("F", "B", "RL", "RR")
"""The base module's action cells [S]: forward, backward, rotate left, rotate right."""


@dataclass
class _ModuleConfig:
    """One module's :class:`FosterEquations` settings (inputs scaled to [-1, 1])."""

    extent_m: float
    sigma_m: float
    beta: float
    gamma: float
    critic_lr: float
    actor_lr: float
    guidance_target: str
    goal_range_m: float
    guidance_kappa: float
    guidance_deadband_m: float


class Module(FosterEquations):
    """One actor-critic module: Gaussian place cells on a square grid over its two inputs, a
    critic cell and ``n_actions`` action cells (all weights start at zero, spec A.3 [D])."""

    def __init__(self, config: _ModuleConfig, spacing: float, n_actions: int) -> None:
        self.config = config
        axis = np.arange(-config.extent_m, config.extent_m + 1e-9, spacing)
        gx, gy = np.meshgrid(axis, axis, indexing="ij")
        self.centres = np.stack([gx.ravel(), gy.ravel()], axis=1)
        self.w = np.zeros(len(self.centres))
        self.z = np.zeros((n_actions, len(self.centres)))

    def choose(self, f: np.ndarray, explore: bool, rng: np.random.Generator) -> int:
        """Sample j from P_j (exploring) or take argmax a_j (greedy)."""
        if explore:
            return int(rng.choice(len(self.z), p=self.action_probabilities(f)))
        return int(np.argmax(self.action_cells(f)))

    def learn(
        self,
        f: np.ndarray,
        j: int,
        reward: float,
        f_next: np.ndarray | None,
        guidance: float | None,
    ) -> float:
        """One TD step (equations I-II); ``guidance`` (when not None) replaces delta in the
        actor's update (the guidance rules, applied when R = 0)."""
        delta = self.td_error(reward, f, f_next)
        self.update(f, j, delta, delta if guidance is None else guidance)
        return delta


class ModularActorCritic(Learner):
    """Two actor-critics: camera (X, Y) -> {U, D, PL, PR}, base (P, T) -> {F, B, RL, RR}.

    Each module is a Foster place-cell actor-critic with guidance; both act every step,
    dynamically coupled (module docstring)."""

    name: ClassVar[str] = "mac"
    tasks: ClassVar[tuple[str, ...]] = ("approach",)
    Config: ClassVar[type] = MacConfig
    task_envs: ClassVar[dict[str, str]] = {"approach": "hybrid_nav/ApproachPanTilt-v0"}
    phase_specs: ClassVar[dict[str, str]] = {"approach": "approach_pan_tilt"}
    """The phase observation it sees (``hybrid_nav.sensing.phases.VARIANT_SPECS``)."""

    def __init__(self, config: MacConfig, obs_layout: list[str], rng: np.random.Generator) -> None:
        super().__init__(config, obs_layout, rng)
        c = config
        self.camera = Module(
            _ModuleConfig(
                1.0,
                c.camera_sigma,
                c.beta,
                c.camera_gamma,
                c.critic_lr,
                c.actor_lr,
                "range",
                0.0,
                c.guidance_kappa,
                c.camera_deadband,
            ),
            c.camera_spacing,
            len(CAMERA_ACTIONS),
        )
        self.base = Module(
            _ModuleConfig(
                1.0,
                c.base_sigma,
                c.beta,
                c.base_gamma,
                c.critic_lr,
                c.actor_lr,
                "goal_state",
                c.goal_range_m,
                c.guidance_kappa,
                c.base_deadband,
            ),
            c.base_spacing,
            len(BASE_ACTIONS),
        )
        r = c.camera_rate
        self.camera_commands = np.array([[0.0, r], [0.0, -r], [r, 0.0], [-r, 0.0]])
        """U, D, PL, PR as [pan_rate, tilt_rate]."""
        v, w = c.forward_speed, c.rotate_rate
        self.base_commands = np.array([[v, 0.0], [-v, 0.0], [0.0, w], [0.0, -w]])
        """F, B, RL, RR as normalised [v, omega]."""
        self.samples = 0
        self.reset()

    # ------------------------------------------------------------------ module inputs
    @staticmethod
    def camera_input(obs: np.ndarray) -> np.ndarray:
        """(X, Y): the landmark's image position."""
        return np.array([float(obs[_X]), float(obs[_Y])])

    def base_input(self, obs: np.ndarray) -> np.ndarray:
        """(P, T): the servos' pan and tilt, scaled by pan_scale_deg and tilt_scale_deg."""
        c = self.config
        return np.array(
            [
                float(obs[_PAN]) * 180.0 / c.pan_scale_deg,
                float(obs[_TILT]) * 90.0 / c.tilt_scale_deg,
            ]
        )

    @staticmethod
    def perceived_landmark(obs: np.ndarray) -> np.ndarray | None:
        """The landmark's position in the base frame (x ahead, y left, m), from the camera's
        bearing and range estimate; None when not seen or without a range."""
        rng = float(obs[_RANGE]) * 10.0
        if obs[_SEEN] < 0.5 or rng <= 0.0:
            return None
        b = math.atan2(float(obs[_SIN_B]), float(obs[_COS_B]))
        return np.array([rng * math.cos(b), rng * math.sin(b)])

    # ------------------------------------------------------------------ acting
    def reset(self) -> None:
        self._side = 1.0
        c = self.config
        self._avoid_layer = AvoidLayer(
            Escape(c.escape_steps, c.avoid_turn, control_dt=c.control_dt)
        )
        self._step: tuple[str, int, int] = ("none", -1, -1)
        self._last_cmd = np.zeros(2)
        self._lost = 0
        self._seen_tilt: float | None = None
        """The head's tilt when the landmark was last in the image (at first: the tilt the
        episode starts at)."""

    def _avoid(self, obs: np.ndarray) -> np.ndarray | None:
        """The symbolic avoid layer's base command, or None when the way is clear (as the
        place-cell learner's)."""
        c = self.config
        rays = np.asarray(obs[_RAYS], dtype=float)
        turn, speed = avoidance_turn(rays, c.avoid_distance, c.avoid_gain)
        p = self.perceived_landmark(obs)
        near_goal = p is not None and float(np.hypot(*p)) < c.goal_range_m + 0.9
        bumped = bool(obs[_BUMPER] > 0.5)
        # rays count while the landmark is seen (the base drives); searching, the base turns on
        # the spot and only the bumper counts; the escape turns no faster than the camera
        # module can follow (``avoid_turn``)
        blocked = ((speed < c.avoid_speed and obs[_SEEN] > 0.5) or bumped) and not near_goal
        return self._avoid_layer.command(rays, turn, speed, blocked, bumped, p)

    def _search(self, obs: np.ndarray) -> np.ndarray:
        """The symbolic search layer's base command: turn on the spot towards the side the
        landmark was last seen on for ``search_spin_steps`` (a full turn), then drive ahead
        for ``search_drive_steps`` (steering off obstacles: a low camera loses the landmark
        behind an obstacle that a tall one sees over), and so on."""
        c = self.config
        k = self._lost % (c.search_spin_steps + c.search_drive_steps)
        if k < c.search_spin_steps:
            return np.array([0.0, c.search_turn * self._side])
        turn, speed = avoidance_turn(
            np.asarray(obs[_RAYS], dtype=float), c.avoid_distance, c.avoid_gain
        )
        return np.array([0.5 * speed, float(np.clip(turn, -0.8, 0.8))])

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Both modules choose (sampled from P_j when exploring, argmax a_j otherwise); the
        search layer replaces both while the landmark is out of the image, the avoid layer
        replaces the base module near obstacles."""
        obs = np.asarray(obs, dtype=np.float32)
        c = self.config
        tilt = float(obs[_TILT]) * 90.0
        if self._seen_tilt is None:
            self._seen_tilt = tilt
        seen = obs[_SEEN] > 0.5
        jc = jb = -1
        if seen:
            self._side = 1.0 if obs[_SIN_B] >= 0 else -1.0
            self._seen_tilt = tilt
            jc = self.camera.choose(
                self.camera.place_cells(self.camera_input(obs)), explore, self.rng
            )
            head = self.camera_commands[jc]
        else:  # search: the head back to the front, at the tilt it last saw the landmark at
            pan = float(obs[_PAN]) * 180.0
            rate = 60.0 * c.control_dt  # degrees a full-rate servo command moves in one step
            head = np.clip([-pan / rate, (self._seen_tilt - tilt) / rate], -1.0, 1.0)
        base = self._avoid(obs)
        if base is not None:
            mode = "avoid"
        elif seen:
            jb = self.base.choose(self.base.place_cells(self.base_input(obs)), explore, self.rng)
            base, mode = self.base_commands[jb], "modules"
        else:
            base, mode = self._search(obs), "search"
        self._lost = 0 if seen else self._lost + 1
        self._step = (mode, jc, jb)
        self._last_cmd = np.clip(np.asarray(base, dtype=float), -1.0, 1.0)
        return np.concatenate([self._last_cmd, head]).astype(np.float32)

    @property
    def mode(self) -> str:
        """Which layer chose the base's last action: ``modules``, ``avoid`` or ``search``."""
        return self._step[0]

    # ------------------------------------------------------------------ learning
    def observe(self, t: Transition) -> dict[str, float]:
        """One TD step for each module that chose this step's action (module docstring)."""
        mode, jc, jb = self._step
        if jc < 0:  # the search layer moved the head
            return {}
        c = self.config
        obs, nxt = np.asarray(t.obs, dtype=float), np.asarray(t.next_obs, dtype=float)
        seen_next = nxt[_SEEN] > 0.5
        logs: dict[str, float] = {}
        # camera module: R = 1 with the landmark in the central window (terminal for its TD);
        # out of the image: terminal without reward
        s, s2 = self.camera_input(obs), self.camera_input(nxt)
        f = self.camera.place_cells(s)
        centred = seen_next and max(abs(s2[0]), abs(s2[1])) <= c.centre_window
        r_cam = 1.0 if centred else 0.0
        f2 = None if (centred or not seen_next) else self.camera.place_cells(s2)
        g = None
        if c.guidance and not centred and seen_next:
            g = self.camera.guidance_signal(s, s2)
        logs["camera_td"] = self.camera.learn(f, jc, r_cam, f2, g)
        # base module: R = 1 at the approach goal (the task's success, terminal)
        if jb >= 0:
            goal = bool(t.terminated and t.info.get("is_success", False))
            fb = self.base.place_cells(self.base_input(obs))
            fb2 = None
            if not t.terminated and seen_next:
                fb2 = self.base.place_cells(self.base_input(nxt))
            if goal or fb2 is not None:
                gb = None
                p = self.perceived_landmark(obs)
                if c.guidance and not goal and p is not None:
                    odo = Odometry()  # the robot's own motion this step, from its command
                    odo.integrate(
                        self._last_cmd[0] * MAX_SPEED, self._last_cmd[1] * MAX_TURN, c.control_dt
                    )
                    gb = self.base_guidance(p, _moved(p, (0.0, 0.0, 0.0), (odo.x, odo.y, odo.yaw)))
                logs["base_td"] = self.base.learn(fb, jb, 1.0 if goal else 0.0, fb2, gb)
        self.samples += 1
        return logs

    def goal_distance(self, p: np.ndarray) -> float:
        """How far the perceived landmark ``p`` is from the base module's goal state (dead
        ahead at goal_range_m): ``bearing_weight |bearing| + |ln(range / goal_range)|``, so
        that driving forward counts as closer only within atan(1 / bearing_weight) of the
        landmark (18 degrees at 3), and turning towards it counts as closer."""
        c = self.config
        d = max(float(np.hypot(*p)), 1e-3)
        return c.bearing_weight * abs(math.atan2(float(p[1]), float(p[0]))) + abs(
            math.log(d / c.goal_range_m)
        )

    def base_guidance(self, p: np.ndarray, p_next: np.ndarray) -> float:
        """The guidance rules for the base module: +kappa if the robot moved closer to the goal
        state (:meth:`goal_distance`), -kappa otherwise (0 inside the dead band)."""
        c = self.config
        d, d_next = self.goal_distance(p), self.goal_distance(p_next)
        if abs(d - d_next) < c.base_deadband:
            return 0.0
        return c.guidance_kappa if d_next < d else -c.guidance_kappa

    # ------------------------------------------------------------------ state
    def state_dict(self) -> dict[str, np.ndarray]:
        return {
            "camera_w": self.camera.w.copy(),
            "camera_z": self.camera.z.copy(),
            "base_w": self.base.w.copy(),
            "base_z": self.base.z.copy(),
        }

    def load_state_dict(self, weights: dict[str, np.ndarray]) -> None:
        for key, ref in (
            ("camera_w", self.camera.w),
            ("camera_z", self.camera.z),
            ("base_w", self.base.w),
            ("base_z", self.base.z),
        ):
            if key not in weights or np.shape(weights[key]) != ref.shape:
                raise CheckpointError(f"mac weights: '{key}' missing or not of shape {ref.shape}")
        self.camera.w = np.array(weights["camera_w"], dtype=float)
        self.camera.z = np.array(weights["camera_z"], dtype=float)
        self.base.w = np.array(weights["base_w"], dtype=float)
        self.base.z = np.array(weights["base_z"], dtype=float)

    def extra_state(self) -> dict[str, Any]:
        return {**super().extra_state(), "samples": self.samples}

    def load_extra_state(self, extra: dict[str, Any]) -> None:
        super().load_extra_state(extra)
        self.samples = int(extra.get("samples", 0))
