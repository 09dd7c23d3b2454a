"""Deep feature-action homing (seed 002, "Towards a deep feature-action architecture for robot
homing"; docs/learning-spec.md F), on ``hybrid_nav/Homing-v0``.

Top to bottom, what one step does (NumPy only)::

    phi_f   = exp(-(h_f(s_t) - h_f(v))^2 / (2 sigma^2))      differential RBF histogram
                                                            features vs the home snapshot v (1)
    F_k     = Omega_k . (phi - mu)                           PCA features (2), Omega fitted once
                                                            on the exploratory first episode
    Fbar_k  = exp(-(z_k - z_k(v))^2 / (2 kappa^2))           normalised similarity per component
    NRB     = sum_k Fbar_k / n                               the goal similarity (3)
    stop    if NRB >= psi_upper (0.88)                       the goal test (4), Table 1
            or a heading scan's best NRB >= scan_stop        [D] (scan_trigger)
    compass: at the start / when lost, turn to the       [D] (compass_span)
            heading of the largest mean phi (eq. 1), then one step forward
    past home: a scan ends with the range rays' distance   [D] (past_home_margin)
            ahead short of the snapshot's: turn round, drive back past the home, turn round
    best place: lost, drive back on wheel odometry to where   [D] (return_to_best)
            mean phi was the episode's largest, and look round there
    face test: a scan's stop is refused when the range rays'  [D] (face_yaw_max_deg)
            straight face is turned > 11 deg from the snapshot's; then, or near scan_stop,
            a sidestep of 0.3 m towards the home's axis           (sidestep_m)
    Q_i     = sigmoid(sum_k theta(i,k) x_k)                  actor layer, 3 action units (7)
    V       = sigmoid(sum_i w(i) Q_i)                        value unit over the actor layer (6)
    a       = eps-greedy over the motions                    Table 1 epsilon, decaying from ep 9
    delta   = r + r_approach + gamma V(s') - V(s)            TD error (14), gamma = 1
    e(i)    = gamma lambda e(i) + dV/dw(i)                   eligibility trace of w (17)
    e(a,k)  = gamma lambda e(a,k) + dV/dtheta(a,k)           eligibility trace of theta (18)
    w      += alpha delta e(i);   theta += alpha delta e     (15)-(16), lambda = 0.8

with dV/dw(i) = V(1-V) Q_i and dV/dtheta(i,k) = V(1-V) w(i) Q_i(1-Q_i) x_k (chain rule through the
two sigmoids). ``x`` is the whitened PCA feature vector z (F_k divided by its standard deviation
on the exploratory episode) plus a constant bias input [D].

Choices the seed leaves open ([U] in docs/learning-spec.md F, [D] our answer) are fields of
:class:`HomingLearnerConfig`, each with a description (the evidence for each default is on
docs/learners/homing.md). The ones that shape the algorithm:

- The theta trace grows only in the row of the action carried out: the seed computes "the error
  signal for the actor layer (which is responsible for taking the actions; its decision is the
  one that is being carried out)" (§III "B"). With every row traced, all three action units
  would move together and no action could be preferred over another in a state.
- Greedy over ``w(i) Q_i``, the action unit's contribution to the value unit: once w(i) < 0 (a
  value below 1/2 needs one), a TD error that makes action i look better *lowers* Q_i, so the
  unit's contribution, not Q_i alone, is what the updates rank. ``greedy_on="q"`` is the
  literal reading.
- The approach reward ("a reward for going towards (approaching) the goal") comes from the
  agent's own similarity, as the seed's robot had no position: ``approach_reward`` inside the
  psi band [psi_lower, psi_upper) and ``progress_reward`` x the rise of NRB (potential-based
  shaping: it does not change which policy is best). The step, turn, reflex and goal rewards
  are the task's.

Beyond the seed, named and each a config field that turns it off (docs/learners/homing.md has
the measurements): the task's histograms of the picture's left and right halves
(``HomingConfig.strips``, the seed's feature is the whole image); a heading scan near home
whose best heading's NRB is a second goal test (``scan_trigger``); the greedy policy never
undoes its last turn (``no_reversal``); the exploratory episode's transitions replayed
through the TD updates once the PCA exists (``explore_replay``); a visual-compass scan at an
episode's start and when lost, turning to the heading whose picture is most like the snapshot
(``compass_span``); a range snapshot, the range rays at the home pose beside the picture (the
seed is vision alone): a scan that ends with the distance ahead well short of the snapshot's
after a pass near home means the robot has overshot, and it turns round, drives back past the
home and approaches again (``past_home_margin``); a return to the episode's best place by
wheel odometry when the robot is lost, so that the compass looks round there, not where the
network's drive left it (``return_to_best``); a face test on the range rays, the robot's
heading off the snapshot's from the straight face both see, which refuses a stop beside the
home turned towards it and steps over towards the home's axis (``face_yaw_max_deg``,
``sidestep_m``).

The exploratory first episode (seed §III.A) runs in :meth:`HomingLearner.pretrain`: random
motions from the first abduction for ``explore_steps`` steps, every picture's phi collected,
the PCA fitted at its end. The seed counts that episode among its 30; here it comes before
them (the trainer's pretrain stage), and the benchmark says so.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hybrid_nav.errors import CheckpointError, ConfigError
from hybrid_nav.neural.base import EpisodeStats, Learner, Transition, config_from_dict
from hybrid_nav.neural.checkpoint import load_checkpoint, shipped_checkpoint
from hybrid_nav.neural.configs.homing import HomingLearnerConfig
from hybrid_nav.readings import RangeReading
from hybrid_nav.rollout import Step, rollout_episode
from hybrid_nav.sensing.faces import fit_face
from hybrid_nav.sensing.homing import homing_obs_layout
from hybrid_nav.sensing.reflexes import homing_back_off, homing_sidestep

STOP = 3  # the task's "I am home" action (hybrid_nav.sensing.homing.STOP)


class _RangeSensing:
    """The env as the learner's episode sees it: every ``info``'s range rays and wheel
    odometry go to the learner (:meth:`HomingLearner.sense_info`) as the observation comes
    back."""

    def __init__(self, env: Any, learner: HomingLearner) -> None:
        self.env, self.learner = env, learner

    def _sense(self, info: dict[str, Any]) -> None:
        self.learner.sense_info(info)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._sense(info)
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        out = self.env.step(action)
        self._sense(out[4])
        return out

    def __getattr__(self, name: str) -> Any:
        if name == "env":  # not set yet (copy, unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.env, name)


def _sigmoid(x: np.ndarray | float) -> Any:
    return 1.0 / (1.0 + np.exp(-np.clip(x, -30.0, 30.0)))


class HomingLearner(Learner):
    """Seed 002's combined actor/value network with two eligibility traces (module docstring)."""

    name = "homing"
    tasks = ("homing",)
    Config = HomingLearnerConfig
    n_actions = 3

    def __init__(
        self, config: HomingLearnerConfig, obs_layout: list[str], rng: np.random.Generator
    ) -> None:
        super().__init__(config, obs_layout, rng)
        if config.greedy_on not in ("wq", "q"):
            raise ConfigError(f"greedy_on: expected 'wq' or 'q', got {config.greedy_on!r}")
        if config.compass_similarity not in ("phi", "nrb_a"):
            raise ConfigError(
                f"compass_similarity: expected 'phi' or 'nrb_a', got {config.compass_similarity!r}"
            )
        self.n_hist = len(obs_layout) // 2
        self.episodes_done = 0
        self._counts = np.zeros(4)  # actions taken this episode (a log)
        # the PCA layer (fitted in pretrain) and the network sized to it
        self.pca_mean = np.zeros(self.n_hist)
        self.pca_omega = np.zeros((0, self.n_hist))
        self.pca_std = np.ones(0)
        self._build(0)
        self.scan_stop = config.scan_stop  # the scan's goal test, calibrated in pretrain
        self._ranges: np.ndarray | None = None  # the range rays now, the snapshot's, bearings
        self._home_ranges: np.ndarray | None = None
        self._bearings: np.ndarray | None = None
        self._odom: tuple[float, float, float] | None = None  # wheel odometry's pose
        self.reset()  # the goal tests' and the scan's memory

    @classmethod
    def checkpoint_config(cls, config: dict[str, Any]) -> dict[str, Any]:
        """A checkpoint's stored config, completed so that a file acts as it was trained: one
        written before the visual compass runs without it, one written before the range
        snapshot without the past-home back-off, one before the return to the best place or the
        face test without them (the fields' defaults would switch them on)."""
        return {
            "compass_span": 0,
            "past_home_margin": 0.0,
            "return_to_best": 0,
            "face_yaw_max_deg": 0.0,
            "sidestep_near": 0.0,
            **config,
        }

    # --------------------------------------------------------------------------- layers
    def _build(self, n: int) -> None:
        """Shrink the network to ``n`` PCA inputs (+1 bias): theta (3 x n+1), w (3), traces."""
        c = self.config
        self.theta = self.rng.uniform(-c.init_scale, c.init_scale, (self.n_actions, n + 1))
        self.w = self.rng.uniform(c.w_init[0], c.w_init[1], self.n_actions)
        self.e_theta = np.zeros_like(self.theta)
        self.e_w = np.zeros_like(self.w)

    def phi(self, obs: np.ndarray) -> np.ndarray:
        """Eq. (1): differential RBF features of the current histogram vs the snapshot's."""
        obs = np.asarray(obs, dtype=float)
        h, home = obs[: self.n_hist], obs[self.n_hist :]
        return np.exp(-((h - home) ** 2) / (2.0 * self.config.rbf_sigma**2))

    def features(self, obs: np.ndarray, kappa: float | None = None) -> tuple[np.ndarray, float]:
        """Whitened PCA features z (eq. 2 / std) and the similarity NRB (eq. 3) with Fbar of
        width ``kappa`` (default: the goal test's ``nrb_kappa``)."""
        phi = self.phi(obs)
        z = (self.pca_omega @ (phi - self.pca_mean)) / self.pca_std
        k = self.config.nrb_kappa if kappa is None else kappa
        nrb = float(self._nrb(z, k)) if z.size else 0.0
        return z, nrb

    def _nrb(self, z: np.ndarray, kappa: float) -> np.ndarray | float:
        """Eq. (3): NRB, the mean of Fbar = exp(-(z - z_home)^2 / 2 kappa^2) over the whitened
        PCA features ``z`` (last axis), z_home being the home snapshot's (phi(v) = 1)."""
        z_home = (self.pca_omega @ (1.0 - self.pca_mean)) / self.pca_std
        return np.exp(-((z - z_home) ** 2) / (2.0 * kappa**2)).mean(axis=-1)

    def _forward(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        q = _sigmoid(self.theta @ x)  # eq. (7)
        v = float(_sigmoid(self.w @ q))  # eq. (6)
        return q, v

    def _inputs(self, z: np.ndarray) -> np.ndarray:
        return np.append(self.config.feature_gain * z, 1.0)

    # --------------------------------------------------------------------------- policy
    def reset(self) -> None:
        """Start of an episode: traces cleared, the goal tests' memory (last motion, NRB)."""
        self._counts = np.zeros(4)
        self._last_action = -1
        self._last_nrb = 0.0
        self._scan: list[int] = []  # the scan's remaining motions
        self._scan_seen: list[tuple[float, int]] = []  # (NRB, heading in turn motions)
        self._heading = 0  # turn motions from where the scan started
        self._scan_best, self._at_best = 0.0, False
        self._compass = False  # the running scan is the visual compass (else the near one)
        self._compass_due = self.config.compass_span > 0  # at the episode's start
        self._best_a, self._since_best = -math.inf, 0  # NRB_a's best since the last compass
        self._backing, self._backoffs = False, 0  # the past-home back-off running, how many
        self._near_best = 0.0  # the episode's best near-home scan NRB (the past-home test)
        self._best_phi = -math.inf  # the episode's best place (odometry)
        self._best_pose: tuple[float, float, float] | None = None
        self._returning, self._returns, self._return_motions = False, 0, 0
        self._rescan, self._sidesteps = False, 0  # the face test's sidestep
        self.e_theta[:] = 0.0
        self.e_w[:] = 0.0

    def _epsilon(self) -> float:
        c = self.config
        return c.epsilon0 + (c.epsilon_final - c.epsilon0) * self._decay_frac()

    def _alpha(self) -> float:
        c = self.config
        return c.alpha0 + (c.alpha_final - c.alpha0) * self._decay_frac()

    def _decay_frac(self) -> float:
        c = self.config
        span = max(1, c.episodes - c.decay_start)
        return float(np.clip((self.episodes_done - c.decay_start) / span, 0.0, 1.0))

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Stop when NRB >= psi_upper (eq. 4) or just past a local NRB maximum >= psi_peak,
        else the eps-greedy motion of the actor layer. Call :meth:`reset` at each episode's
        start (the peak test remembers the last motion and NRB)."""
        c = self.config
        z, nrb = self.features(obs)
        last, last_nrb = self._last_action, self._last_nrb
        self._last_nrb = nrb
        fitted = self.pca_omega.shape[0] > 0
        peaked = last == 0 and last_nrb >= c.psi_peak and nrb < last_nrb and c.psi_peak > 0
        if fitted and (nrb >= c.psi_upper or peaked):
            self._last_action = STOP
            return np.array(STOP)
        # the compass's similarity only matters with the compass on (its scan, its lost test)
        near = self._compass_similarity(obs, z) if c.compass_span > 0 else 0.0
        a = self._scan_step(nrb, near, last) if fitted else None
        if a is None:
            if explore and self.rng.random() < self._epsilon():
                a = int(self.rng.integers(self.n_actions))
            else:
                q, _ = self._forward(self._inputs(z))
                score = self.w * q if c.greedy_on == "wq" else q
                if c.no_reversal and last in (1, 2):
                    score[3 - last] = -np.inf  # left (1) after right (2) and back: a dither
                a = int(np.argmax(score))
        self._last_action = a
        return np.array(a)

    def _compass_similarity(self, obs: np.ndarray, z: np.ndarray) -> float:
        """The compass's similarity (config ``compass_similarity``): mean phi (eq. 1) or NRB_a
        (eq. 3 with ``approach_kappa``)."""
        if self.config.compass_similarity == "phi":
            return float(self.phi(obs).mean())
        return float(self._nrb(z, self.config.approach_kappa))

    def _scan_step(self, nrb: float, near_a: float, last: int) -> int | None:
        """The two heading scans. Near home (config ``scan_trigger``): right ``scan_span``
        motions, left 2 ``scan_span``, NRB noted at each heading; then back to the heading of
        the largest; stop there if it is >= ``scan_stop`` and the face test agrees, else the
        past-home back-off, a sidestep (config ``sidestep_m``) or one forward step. The visual
        compass (config ``compass_span``; at the start and when lost, ``compass_patience``):
        the same over ``compass_span`` with the similarity ``near_a`` (config
        ``compass_similarity``), then one forward step. None: the network decides."""
        c = self.config
        if near_a > self._best_a + 1e-3:  # the lost test: its best since the last compass
            self._best_a, self._since_best = near_a, 0
        else:
            self._since_best += 1
        if near_a > self._best_phi and self._odom is not None:  # the episode's best place
            self._best_phi, self._best_pose = near_a, self._odom
        if self._scan_seen:  # looking round: note this heading's similarity
            self._heading += 1 if last == 1 else -1
            self._scan_seen.append((near_a if self._compass else nrb, self._heading))
            if self._scan:
                return self._scan.pop(0)
            best, heading = max(self._scan_seen)
            self._scan_seen, self._scan_best, self._at_best = [], best, True
            if not self._compass:
                self._near_best = max(self._near_best, best)
            n = heading - self._heading
            self._scan = [1 if n > 0 else 2] * abs(n)  # back to the best heading
        if self._scan:
            return self._scan.pop(0)
        if self._backing:  # the back-off is done: the lost test starts afresh
            self._backing, self._best_a, self._since_best = False, -math.inf, 0
        if self._rescan:  # the sidestep is done: look round again here
            self._rescan = False
            self._heading, self._scan_seen = 0, [(nrb, 0)]
            self._scan = [2] * c.scan_span + [1] * (2 * c.scan_span)
            return self._scan.pop(0)
        if self._at_best:  # the goal test on the best heading's NRB, else a step forward
            self._at_best = False
            if self._compass:  # the lost test restarts from the best heading's similarity
                self._compass, self._since_best = False, 0
            else:  # the near-home scan: the goal test, the face test, the sidestep
                psi = self._face_offset_deg()
                passed = self._scan_best >= self.scan_stop or self._range_accepts()
                if passed and (psi is None or abs(psi) <= c.face_yaw_max_deg):
                    return STOP
                near = passed or (
                    self._scan_best >= self.scan_stop - c.sidestep_near and not self._past_home()
                )
                if near and self._may_sidestep(psi):
                    return self._sidestep(psi)  # type: ignore[arg-type]
            return self._back_off() if self._past_home() else 0
        lost = 0 < c.compass_patience <= self._since_best and not self._backing
        if lost and not self._returning and self._return_due():
            self._returning, self._returns, self._return_motions = True, self._returns + 1, 0
        if self._returning:  # back to the best place, then the compass there
            a = self._return_motion()
            if a is not None:
                return a
            self._returning, lost = False, True
        if c.compass_span > 0 and (self._compass_due or lost):
            self._compass_due, self._compass = False, True
            self._best_a, self._since_best = -math.inf, 0
            self._heading, self._scan_seen = 0, [(near_a, 0)]
            self._scan = [2] * c.compass_span + [1] * (2 * c.compass_span)
            return self._scan.pop(0)
        if 0 < c.scan_trigger <= nrb and last == 0:
            self._heading, self._scan_seen = 0, [(nrb, 0)]
            self._scan = [2] * c.scan_span + [1] * (2 * c.scan_span)
            return self._scan.pop(0)
        return None

    # --------------------------------------------------------------------------- best place
    def _return_due(self) -> bool:
        """Lost with a return left and the episode's best place farther than
        ``return_min_m`` (config ``return_to_best``)."""
        c = self.config
        if (
            c.return_to_best <= self._returns
            or c.compass_span <= 0
            or self._best_pose is None
            or self._odom is None
        ):
            return False
        bx, by, _ = self._best_pose
        return math.hypot(bx - self._odom[0], by - self._odom[1]) > c.return_min_m

    def _return_motion(self) -> int | None:
        """One motion of the return to the best place on odometry: turn towards it, forward,
        then turn to its heading; None once there (or after ``return_max_motions``)."""
        c = self.config
        if self._odom is None or self._best_pose is None:  # odometry lost: look round here
            return None
        x, y, yaw = self._odom
        bx, by, byaw = self._best_pose
        half = math.radians(90.0 / max(1, c.turn_round))  # half a turn motion
        self._return_motions += 1
        if self._return_motions > c.return_max_motions:
            return None
        if math.hypot(bx - x, by - y) > c.return_tolerance_m:
            err = math.remainder(math.atan2(by - y, bx - x) - yaw, 2 * math.pi)
        else:
            err = math.remainder(byaw - yaw, 2 * math.pi)
            if abs(err) <= half:
                return None
        if abs(err) <= half:
            return 0
        return 1 if err > 0 else 2

    def sense_odometry(self, pose: Any) -> None:
        """The wheel odometry's pose (x, y, yaw in its own frame; None: no odometry), for the
        return to the best place (config ``return_to_best``)."""
        self._odom = None if pose is None else (float(pose[0]), float(pose[1]), float(pose[2]))

    # --------------------------------------------------------------------------- face test
    def _face_offset_deg(self) -> float | None:
        """The robot's heading off the snapshot's (deg, left positive) from the straight face
        its range rays and the snapshot's see (config ``face_yaw_max_deg``); None: the test
        is off (no rays, no face in the snapshot); inf: the snapshot's face is not seen now."""
        c = self.config
        if c.face_yaw_max_deg <= 0 or self._ranges is None or self._home_ranges is None:
            return None
        assert self._bearings is not None
        bearings = self._bearings
        ahead = np.abs(bearings) <= c.face_sector_deg

        def face(distances: np.ndarray) -> Any:
            f = fit_face(
                RangeReading(bearings[ahead], distances[ahead], c.ray_max_m),
                None,
                c.base_half_length,
                c.base_half_width,
            )
            return f if f.found and f.inliers >= c.face_min_hits else None

        home = face(self._home_ranges)
        if home is None:
            return None
        now = face(self._ranges)
        if now is None:
            return math.inf
        # a left turn of psi turns the face's normal by -psi in the robot's frame
        return math.degrees(math.remainder(home.normal - now.normal, 2 * math.pi))

    def _may_sidestep(self, psi: float | None) -> bool:
        """The face is turned more than ``face_yaw_max_deg`` (up to 45 degrees: the same face)
        and a sidestep is left this episode (config ``sidestep_m``)."""
        c = self.config
        return (
            psi is not None
            and c.face_yaw_max_deg < abs(psi) <= 45.0
            and c.sidestep_m > 0
            and self._sidesteps < c.sidestep_max
        )

    def _sidestep(self, psi: float) -> int:
        """Turn to the snapshot's heading + 90 degrees on psi's side, forward ``sidestep_m``,
        turn back to the snapshot's heading, then a near-home scan (config ``sidestep_m``);
        returns the first motion."""
        c = self.config
        self._sidesteps += 1
        self._scan = homing_sidestep(psi, c.turn_round, c.sidestep_m, c.step_m)
        self._rescan = True
        return self._scan.pop(0)

    # --------------------------------------------------------------------------- range snapshot
    def sense_ranges(self, ranges: Any, home_ranges: Any, bearings_deg: Any) -> None:
        """The range rays now and at the home pose (config ``range_ahead_deg``); None: none."""
        ok = ranges is not None and home_ranges is not None and bearings_deg is not None
        self._ranges = np.asarray(ranges, dtype=float) if ok else None
        self._home_ranges = np.asarray(home_ranges, dtype=float) if ok else None
        self._bearings = np.asarray(bearings_deg, dtype=float) if ok else None

    def sense_info(self, info: dict[str, Any]) -> None:
        """:meth:`sense_ranges` and :meth:`sense_odometry` from a Homing-v0 ``info``
        (``ranges_m``, ``home_ranges_m``, ``ray_bearings_deg``, ``odometry``; absent: none)."""
        self.sense_ranges(
            info.get("ranges_m"), info.get("home_ranges_m"), info.get("ray_bearings_deg")
        )
        self.sense_odometry(info.get("odometry"))

    def _ahead(self, ranges: np.ndarray) -> float:
        assert self._bearings is not None
        return float(np.min(ranges[np.abs(self._bearings) <= self.config.range_ahead_deg]))

    def _range_accepts(self) -> bool:
        """The scan's second acceptance (config ``range_stop_slack``): best NRB a little under
        scan_stop, and the distance ahead as at the home."""
        c = self.config
        if c.range_stop_slack <= 0 or self._ranges is None or self._home_ranges is None:
            return False
        near = abs(self._ahead(self._ranges) - self._ahead(self._home_ranges))
        return self._scan_best >= self.scan_stop - c.range_stop_slack and near <= c.range_stop_tol

    def _past_home(self) -> bool:
        """Facing the snapshot's way with the distance ahead short of the snapshot's by more
        than ``past_home_margin`` (config): the home is behind."""
        c = self.config
        if (
            c.past_home_margin <= 0
            or self._ranges is None
            or self._home_ranges is None
            or self._backoffs >= c.past_home_max
            or (c.past_home_near <= 1 and self._near_best < self.scan_stop - c.past_home_near)
        ):
            return False
        return self._ahead(self._ranges) < self._ahead(self._home_ranges) - c.past_home_margin

    def _back_off(self) -> int:
        """Turn round, forward past the home (the shortfall ahead + ``past_home_extra_m``),
        turn round again (config ``past_home_margin``); returns the first motion."""
        c = self.config
        assert self._ranges is not None and self._home_ranges is not None
        short = self._ahead(self._home_ranges) - self._ahead(self._ranges)
        self._backing, self._backoffs = True, self._backoffs + 1
        self._scan = homing_back_off(short, c.past_home_extra_m, c.turn_round, c.step_m)
        return self._scan.pop(0)

    def run_episode(
        self, env: Any, seed: int, explore: bool = True, learn: bool = True
    ) -> EpisodeStats:
        """The base class's episode, the range rays and odometry of each ``info`` (the
        task's ``ranges_m``, ``home_ranges_m``, ``odometry``) handed to :meth:`sense_info`
        before each act."""
        return super().run_episode(_RangeSensing(env, self), seed, explore=explore, learn=learn)

    # --------------------------------------------------------------------------- learning
    def observe(self, t: Transition) -> dict[str, float]:
        """One backward-view TD(lambda) step through both layers, eqs. (14)-(18)."""
        c = self.config
        a = int(np.asarray(t.action).reshape(-1)[0])
        z, nrb = self.features(t.obs)
        x = self._inputs(z)
        q, v = self._forward(x)
        if t.terminated:
            v_next, nrb_next = c.terminal_value, nrb  # V(terminal), config terminal_value
        else:
            z2, nrb_next = self.features(t.next_obs)
            v_next = self._forward(self._inputs(z2))[1]
        near = float(self._nrb(z, c.approach_kappa)) if z.size else 0.0
        near_next = (
            near if t.terminated else (float(self._nrb(z2, c.approach_kappa)) if z2.size else 0.0)
        )
        r = t.reward + c.progress_reward * (near_next - near)
        if c.psi_lower <= nrb_next < c.psi_upper and not t.terminated:
            r += c.approach_reward
        r *= c.reward_scale
        delta = r + c.gamma * v_next - v  # (14)
        dv = v * (1.0 - v)
        self.e_w *= c.gamma * c.lam
        self.e_w += dv * q  # (17): dV/dw(i)
        self.e_theta *= c.gamma * c.lam
        if a < self.n_actions:  # the stop is the goal test, no actor unit of its own
            self.e_theta[a] += dv * self.w[a] * q[a] * (1.0 - q[a]) * x  # (18), chosen row
        alpha = self._alpha()
        self.w *= c.weight_decay
        self.theta *= c.weight_decay
        self.w += alpha * delta * self.e_w  # (15)
        self.theta += alpha * delta * self.e_theta  # (16)
        self._counts[a] += 1
        return {"td_error": float(delta), "value": v, "nrb": nrb}

    def end_episode(self, info: dict[str, Any]) -> None:
        self.episodes_done += 1

    def episode_logs(self, info: dict[str, Any], terminated: bool) -> dict[str, float]:
        """The seed's counts in the logs: a stop away from home (``wrong_stop``) and a
        time-out (``timeout``)."""
        return {
            "wrong_stop": float(bool(info.get("wrong_stop", False))),
            "timeout": float(not terminated),
            "forward_share": float(self._counts[0] / max(1.0, self._counts.sum())),
            "home_distance_m": float(info.get("home_distance_m", math.nan)),
        }

    # --------------------------------------------------------------------------- PCA stage
    def pretrain(self, env: Any) -> dict[str, Any]:
        """The exploratory episode (seed §III.A: random motions for ``explore_steps`` steps, or
        fewer when the env ends the episode first), phi of every picture, then
        the PCA (eigenvectors of phi's covariance), and the network shrunk to its size. Then
        the episode's transitions go through the TD(lambda) updates ``explore_replay`` times
        (the seed's "mixture of online and off-line fashion", see the config field)."""
        c = self.config
        seed = int(self.rng.integers(2**31))
        phis: list[np.ndarray] = []
        steps: list[Transition] = []

        def record(step: Step) -> None:
            steps.append(
                Transition(
                    step.obs,
                    np.array(step.action),
                    step.reward,
                    step.next_obs,
                    step.terminated,
                    step.truncated,
                    step.info,
                )
            )
            phis.append(self.phi(step.next_obs))

        rollout_episode(
            lambda _obs: int(self.rng.integers(self.n_actions)),
            env,
            seed,
            on_reset=lambda obs, _info: phis.append(self.phi(obs)),
            on_step=record,
            max_steps=c.explore_steps,
        )
        self.fit_pca(np.array(phis))
        self.calibrate_scan_stop(np.array(phis))
        for _ in range(c.explore_replay):
            self.reset()
            for t in steps:
                self.observe(t)
        self.reset()
        return {
            "explore_steps": c.explore_steps,
            "pca_components": int(self.pca_omega.shape[0]),
            "explore_replay": c.explore_replay,
            "scan_stop": self.scan_stop,
        }

    def nrb_of_phi(self, phis: np.ndarray) -> np.ndarray:
        """Eq. (3)'s NRB of each row of ``phis`` (eq. 1 features), through the PCA (eq. 2)."""
        z = ((phis - self.pca_mean) @ self.pca_omega.T) / self.pca_std
        return np.asarray(self._nrb(z, self.config.nrb_kappa))

    def calibrate_scan_stop(self, phis: np.ndarray) -> float:
        """The scan's goal test from the exploratory walk's own pictures (config
        ``scan_stop_quantile``): max(scan_stop, quantile of their NRB + margin)."""
        c = self.config
        self.scan_stop = c.scan_stop
        if c.scan_stop_quantile > 0 and len(phis) and self.pca_omega.shape[0]:
            q = float(np.quantile(self.nrb_of_phi(phis), c.scan_stop_quantile))
            self.scan_stop = max(c.scan_stop, q + c.scan_stop_margin)
        return self.scan_stop

    def fit_pca(self, phis: np.ndarray) -> None:
        """Eigen-decomposition of the explored phi's covariance; keep ``pca_variance``."""
        c = self.config
        mean = phis.mean(axis=0)
        cov = np.cov(phis - mean, rowvar=False)
        vals, vecs = np.linalg.eigh(cov)
        order = np.argsort(vals)[::-1]
        vals, vecs = np.clip(vals[order], 0.0, None), vecs[:, order]
        share = np.cumsum(vals) / max(float(vals.sum()), 1e-12)
        n = int(
            min(
                c.pca_max,
                np.searchsorted(share, c.pca_variance) + 1,
                np.count_nonzero(vals > 1e-9 * max(float(vals[0]), 1e-12)),
            )
        )
        self.pca_mean = mean
        self.pca_omega = vecs[:, :n].T.copy()
        self.pca_std = np.sqrt(np.maximum(vals[:n], 1e-12))
        self._build(n)

    # --------------------------------------------------------------------------- state
    def extra_state(self) -> dict[str, Any]:
        return {**super().extra_state(), "episodes_done": self.episodes_done}

    def load_extra_state(self, extra: dict[str, Any]) -> None:
        super().load_extra_state(extra)
        self.episodes_done = int(extra.get("episodes_done", 0))

    def state_dict(self) -> dict[str, np.ndarray]:
        return {
            "pca.mean": self.pca_mean.copy(),
            "pca.omega": self.pca_omega.copy(),
            "pca.std": self.pca_std.copy(),
            "theta": self.theta.copy(),
            "w": self.w.copy(),
            "scan_stop": np.array([self.scan_stop]),
        }

    def load_state_dict(self, weights: dict[str, np.ndarray]) -> None:
        try:
            omega = np.asarray(weights["pca.omega"], dtype=float)
            theta = np.asarray(weights["theta"], dtype=float)
            w = np.asarray(weights["w"], dtype=float)
            mean = np.asarray(weights["pca.mean"], dtype=float)
            std = np.asarray(weights["pca.std"], dtype=float)
        except KeyError as exc:
            raise CheckpointError(f"homing: weights '{exc.args[0]}' missing") from None
        n = omega.shape[0]
        if (
            omega.ndim != 2
            or omega.shape[1] != self.n_hist
            or mean.shape != (self.n_hist,)
            or theta.shape != (self.n_actions, n + 1)
            or w.shape != (self.n_actions,)
            or std.shape != (n,)
        ):
            raise CheckpointError("homing: weights of another network or histogram size")
        self.pca_mean, self.pca_omega, self.pca_std = mean, omega, std
        self.theta, self.w = theta.copy(), w.copy()
        # the calibrated goal test of the scan; checkpoints before it: the config's
        self.scan_stop = float(np.asarray(weights.get("scan_stop", [self.config.scan_stop]))[0])
        self.e_theta = np.zeros_like(self.theta)
        self.e_w = np.zeros_like(self.w)


def seed_counts(stats: list[EpisodeStats]) -> dict[str, float]:
    """Seed 002 §V's figures over episodes: goal identification = 1 - wrong stops / stops
    (their 1 - 2/38), efficacy = episodes ending at home / episodes (their (40 - 4)/40)."""
    n = len(stats)
    wrong = sum(int(s.logs.get("wrong_stop", 0.0)) for s in stats)
    timeouts = sum(int(s.logs.get("timeout", 0.0)) for s in stats)
    stops = n - timeouts
    return {
        "episodes": n,
        "wrong_stops": wrong,
        "timeouts": timeouts,
        "goal_identification": 1.0 - wrong / stops if stops else 0.0,
        "efficacy": (n - wrong - timeouts) / n if n else 0.0,
        "mean_steps": float(np.mean([s.steps for s in stats])) if n else math.nan,
    }


def load_homing_learner(checkpoint: str | None = None) -> HomingLearner:
    """The homing learner of ``checkpoint`` (default: the shipped ``homing_homing.npz``), for
    greedy use (the ``home`` behaviour, evaluation)."""
    layout = homing_obs_layout()
    path = checkpoint or shipped_checkpoint("homing", "homing")
    ckpt = load_checkpoint(path, learner="homing", phase="homing", obs_layout=layout)
    config = HomingLearner.checkpoint_config(ckpt.config)
    agent = HomingLearner(
        config_from_dict(HomingLearnerConfig, config, where=str(path)),
        layout,
        np.random.default_rng(0),
    )
    agent.load_state_dict(ckpt.weights)
    return agent
