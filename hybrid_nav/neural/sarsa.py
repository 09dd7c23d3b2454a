"""SARSA docking (Navarro-Guerrero; seed 000 slides "Reinforcement learning - SARSA (1)-(4)").

Phase III of the lecture's hybrid docking: Phases I and II (hard-coded) leave the robot in the
staging area in front of the table; this network learns to manoeuvre from there into contact,
square on and in line with the landmark. Spec: ``docs/learning-spec.md`` section C.

State (C.3). Three variables measured by the robot's own dock sensors (the Dock-v0 observation,
:func:`hybrid_nav.sensing.observations.dock_observation`): the gap between the base's front and the
table face and the direction of the face normal (a line fit of the range rays), and the lateral
offset of the landmark (where its bearing line, forward camera first, meets the face), binned
on the grids of :class:`SarsaConfig`. The bumper puts the gap in its own first bin; a landmark
out of sight is its own offset value. When the rays find no face (the observation's gap reads
the sensor's maximum range), the state is one of a few "face lost" states, by the landmark's
bearing (or not seen either), so that losing the face does not read as "far, square, in
line". Acting without exploration (held-out evaluation, the tree), the discretisation has
hysteresis: a variable leaves its bin only when the reading passes the bin's edge by a margin
(``hysteresis_*``), so the sensors' noise does not make a robot standing at an edge flicker
between two states (the learner keeps the last reading's bins; it is the same learner in
Dock-v0 and in the tree, reset at each episode's start). Learning reads the bins without it.
The state vector ``s`` (length L) is one-hot, or with
Gaussian state activation (C.6) a normalised Gaussian bump over the bin centres.

Actions (C.4). Six basic actions, ``a`` one-hot: forward, backward, turn left, turn right,
side-step left, side-step right (the differential base performs a side-step as one fixed
manoeuvre: two backward arcs of opposite curvature, then straight ahead; ``lateral = "arc"``
gives forward arcs instead). Action strength ``h_i = sum_l W_il s_l`` (slide SARSA (2));
soft-max selection ``P(i) = exp(beta h_i) / sum_k exp(beta h_k)`` (slide (3)), beta rising over
the training episodes (a temperature schedule); acting without exploration (evaluation, the
tree) uses the final beta, falling in a state the robot has decided in more than
``revisit_free`` times this episode (:meth:`SarsaDocking.acting_beta`: a warmer soft-max
breaks a loop between two states whose best actions lead into each other).

Learning (C.5, slide SARSA (4)), one-step SARSA with the delta rule::

    (4)  Q(s, a) = sum_kl W_kl a_k s_l
    (5)  delta = gamma Q(s', a') - Q(s, a)   if r = 0
         delta = r - Q(s, a)                 if r != 0 (goal r = 1, punishment r = -1: terminal)
    (6)  dW_ij = eps delta a_i s_j

A learning step (C.2: sense S, perform A, sense S', perform A') lasts from one decision to the
next: the action is performed at 10 Hz until the active state changes (after at least
``min_hold`` control steps) or for ``max_hold`` steps (a side-step: until its manoeuvre is
complete). At the end of an episode the learning steps of the last ``replay_memory`` episodes
are replayed off-line, last first (``replay_own`` sweeps), with a' the action the network
would now select in s' (``replay_next = "greedy"``) or the one performed.

Reward: r = 1 when the task reports the docked pose reached (``is_success``), r = -1 when the
episode terminates otherwise (the base hit the table badly misaligned), else 0. The shaped
reward of Dock-v0 is not used (the seed's reward is sparse).

Model selection (``keep_best``, [D]; not in the seed): the trainer evaluates the policy every
``eval_every`` episodes on held-out seeds, acting as the tree acts; the run's exported weights
``W`` are those of its best evaluation (ties: the later), the last weights ride along as
``W_train`` so that ``--resume`` trains on from them. One run's last weights are a lottery.

Supervised variant (C.6): ``pretrain`` runs teacher trials with the scripted dock controller
(its command quantised to the six actions and executed, so the trials are in this learner's
action set) and replays them off-line through (5)-(6), last step first, several sweeps. Online,
"when the executed action places the agent in the terminal state or a state known to lead to
the terminal state, the network is updated towards this action": for s' in K (max_a Q(s', a) >
``known_threshold``) the target of (5) is gamma max_a Q(s', a) (that known state's value) instead
of gamma Q(s', a') with the exploratory a'.
"""

from __future__ import annotations

import time
from typing import Any, ClassVar

import numpy as np

from hybrid_nav.errors import CheckpointError, ConfigError
from hybrid_nav.neural.base import EpisodeStats, Learner, Transition
from hybrid_nav.neural.configs.sarsa import SarsaConfig
from hybrid_nav.neural.sarsa_state import DockStateCoding
from hybrid_nav.neural.sarsa_teacher import record_teacher
from hybrid_nav.sensing.geometry import MAX_SPEED, MAX_TURN
from hybrid_nav.sensing.reflexes import sidestep_command

ACTION_NAMES = ("forward", "backward", "turn_left", "turn_right", "sidestep_left", "sidestep_right")
"""The six basic actions with ``lateral = "sidestep"`` (the default); with ``"arc"`` the last
two are forward arcs left and right."""

ACTING_FIELDS = (
    "hysteresis_gap",
    "hysteresis_normal_deg",
    "hysteresis_offset",
    "revisit_free",
    "revisit_decay",
)
"""The :class:`SarsaConfig` fields that change only acting without exploration (held-out
evaluation, the tree), never learning: a checkpoint trained before they existed loads with
their defaults, and the same training run gives the same weights whatever their values."""


class SarsaDocking(DockStateCoding, Learner):
    """Navarro-Guerrero's SARSA docking network: W (6 x L) maps state to action strength."""

    name: ClassVar[str] = "sarsa"
    tasks: ClassVar[tuple[str, ...]] = ("dock",)
    Config: ClassVar[type] = SarsaConfig

    def __init__(
        self, config: SarsaConfig, obs_layout: list[str], rng: np.random.Generator
    ) -> None:
        Learner.__init__(self, config, obs_layout, rng)
        DockStateCoding.__init__(self, config)
        c = config
        if c.lateral not in ("sidestep", "arc"):
            raise ConfigError(f"sarsa: lateral '{c.lateral}'; expected sidestep or arc")
        if c.replay_next not in ("performed", "greedy"):
            raise ConfigError(f"sarsa: replay_next '{c.replay_next}'; expected performed or greedy")
        self.W = np.full((len(ACTION_NAMES), self.n_states), float(c.w_init))
        self.learning_steps = 0
        """Weight updates (6) so far, online and off-line (teacher replay) together."""
        self.teacher_steps = 0
        """Environment steps the teacher trials took (counted towards the learning budget)."""
        self._teacher: tuple[list[list[tuple]], dict[str, Any]] | None = None
        """The teacher trials finished in a :meth:`pretrain` that is under way (or resumed)."""
        self.episodes_done = 0
        """Training episodes ended (the soft-max temperature schedule's clock)."""
        self.cpu_s = 0.0
        """CPU seconds of learning so far (teacher trials and training episodes, with their
        off-line replays; not the held-out evaluations)."""
        self.memory: list[list[tuple]] = []
        """The last ``replay_memory`` episodes' learning steps, for the off-line replay."""
        self.best_W: np.ndarray | None = None
        """``keep_best``: the weights of the best held-out evaluation so far (None: none yet,
        or the learner learned online in the tree since: then ``W`` is exported)."""
        self.best: dict[str, float] = {"episode": -1, "success": -1.0, "episodes": 0}
        """That evaluation: after how many training episodes, its success rate, its episodes."""
        self._eval_block: list[bool] = []  # successes of the evaluation going on (same W)
        self._train_W: np.ndarray | None = None  # resume: the last weights, taken up by training
        self._in_training = False  # inside the trainer's run_episode(learn=True)
        self.reset()

    # ----------------------------------------------------------------- actions (C.4)
    def is_sidestep(self, action: int) -> bool:
        return self.config.lateral == "sidestep" and action >= 4

    def sidestep_steps(self) -> int:
        c = self.config
        return 2 * c.sidestep_arc_steps + c.sidestep_forward_steps

    def command(self, action: int, obs: np.ndarray, k: int = 0) -> np.ndarray:
        """The normalised base command ``[v, omega]`` of basic action ``action`` at its control
        step ``k`` (a side-step is a fixed sequence of steps; the others are constant)."""
        c = self.config
        if self.is_sidestep(action):
            return sidestep_command(
                k,
                1.0 if action == 4 else -1.0,
                c.sidestep_arc_steps,
                c.sidestep_speed,
                c.sidestep_turn_rate,
            )
        far = float(obs[0]) > c.far_gap and float(obs[5]) < 0.5
        v = c.far_speed if far else c.speed
        w = c.far_turn_rate if far else c.turn_rate
        cmd = {
            0: (v, 0.0),
            1: (-v, 0.0),
            2: (0.0, w),
            3: (0.0, -w),
            4: (v, c.arc_turn_rate),
            5: (v, -c.arc_turn_rate),
        }[action]
        return np.array([cmd[0] / MAX_SPEED, cmd[1] / MAX_TURN], dtype=np.float32)

    def strengths(self, s: np.ndarray) -> np.ndarray:
        """Action strengths h_i = sum_l W_il s_l (slide SARSA (2))."""
        return self.W @ s

    def beta(self) -> float:
        """The soft-max inverse temperature of this episode (linear schedule, [D])."""
        c = self.config
        k = min(1.0, self.episodes_done / max(1, c.beta_episodes))
        return float(c.beta + k * (c.beta_final - c.beta))

    def acting_beta(self, visits: int = 0) -> float:
        """beta of acting without exploration in a state decided in ``visits`` times before
        in this episode: ``beta_final``, decaying by ``revisit_decay`` per decision beyond the
        first ``revisit_free`` (the schedule that breaks loops, [D])."""
        c = self.config
        extra = visits - c.revisit_free if c.revisit_free > 0 else 0
        return float(c.beta_final * c.revisit_decay ** max(0, extra))

    def select(self, s: np.ndarray, explore: bool, visits: int = 0) -> int:
        """Soft-max selection P(i) = exp(beta h_i) / sum_k exp(beta h_k) (slide SARSA (3));
        without exploration at :meth:`acting_beta` (winner-takes-all with ``greedy``)."""
        h = self.strengths(s)
        if not explore and self.config.greedy:
            best = np.flatnonzero(h >= h.max() - 1e-12)
            return int(best[0]) if len(best) == 1 else int(self.rng.choice(best))
        z = (self.beta() if explore else self.acting_beta(visits)) * (h - h.max())
        p = np.exp(z)
        return int(self.rng.choice(len(h), p=p / p.sum()))

    # ----------------------------------------------------------------- learning (C.5)
    def delta_rule(
        self,
        s: np.ndarray,
        a: int,
        r: float,
        s2: np.ndarray | None,
        a2: int | None,
        moved: bool = True,
    ) -> float:
        """One SARSA step: (4) Q = sum W a s; (5) delta; (6) dW = eps delta a s.

        ``s2 = None`` marks a terminal step (goal or punishment): delta = r - Q(s, a).
        Supervised variant: when the action ``moved`` the agent into a state s2 known to lead
        to the goal (max_a Q(s2, a) above ``known_threshold``), the update goes towards this
        action with that state's value, delta = gamma max_a Q(s2, a) - Q(s, a)."""
        c = self.config
        q = float(self.W[a] @ s)  # (4): Q(s, a) = sum_kl W_kl a_k s_l, a one-hot
        if s2 is None:
            delta = r - q  # (5), r != 0 (terminal)
        else:
            h2 = self.strengths(s2)
            if c.supervised and moved and float(h2.max()) > c.known_threshold:
                delta = c.gamma * float(h2.max()) - q  # C.6: towards this action
            else:
                delta = c.gamma * float(h2[a2]) - q  # (5), r = 0
        eps = c.lr / float(s @ s) if c.gaussian and c.gaussian_lr_scaled else c.lr
        self.W[a] += eps * delta * s  # (6): dW_ij = eps delta a_i s_j
        self.learning_steps += 1
        return delta

    @staticmethod
    def reward(t: Transition) -> float:
        """r = 1 at the goal, -1 for any other termination (punishment, C.5 [D]), else 0."""
        if t.terminated:
            return 1.0 if t.info.get("is_success", False) else -1.0
        return 0.0

    # ----------------------------------------------------------------- the Learner contract
    def reset(self) -> None:
        self._s: np.ndarray | None = None  # activation at the current decision
        self._a: int | None = None  # the action being performed
        self._idx: int | None = None  # active state of the current decision
        self._held = 0  # control steps the action has been performed
        self._next: tuple | None = None  # (s', a', idx', obs') chosen by observe
        self._obs: np.ndarray | None = None  # the observation of the current decision
        self._bins: tuple | None = None  # the last reading's bins (hysteresis)
        self._explored = True  # whether act() read its last state without hysteresis
        self._visits: dict[int, int] = {}  # decisions per state this episode (acting_beta)
        self._trial: list[tuple] = []  # this episode's learning steps, for the off-line replay

    def _ends(self, changed: bool, held: int, action: int | None = None) -> bool:
        """Whether the learning step ends after ``held`` control steps (state ``changed``) of
        ``action`` (a side-step ends when its manoeuvre is complete)."""
        c = self.config
        if action is not None and self.is_sidestep(action):
            return held >= self.sidestep_steps()
        return (changed and held >= c.min_hold) or held >= c.max_hold

    def _decide(self, s: np.ndarray, a: int, idx: int, obs: np.ndarray) -> None:
        self._s, self._a, self._idx, self._held = s, a, idx, 0
        self._obs = np.asarray(obs, dtype=float)

    def _sense(self, obs: np.ndarray) -> int:
        """The active state of the reading ``obs`` when acting without exploration, with
        hysteresis from the last reading (repeating a reading keeps the bins it gave)."""
        idx, self._bins = self.discretise(obs, self._bins)
        return idx

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """The action being performed, or a new one when the active state changed (or the
        action was held ``max_hold`` steps): a learning step is one state transition."""
        if self._next is not None:
            self._decide(*self._next)  # a' chosen with the last update is the one performed
            self._next = None
        else:
            self._explored = explore
            idx = self.state_index(obs) if explore else self._sense(obs)
            if self._a is None or self._ends(idx != self._idx, self._held, self._a):
                s = self.activation(obs, idx)
                visits = self._visits.get(idx, 0)
                self._visits[idx] = visits + 1
                self._decide(s, self.select(s, explore, visits), idx, obs)
        assert self._a is not None
        cmd = self.command(self._a, obs, self._held)
        self._held += 1
        return cmd

    def observe(self, t: Transition) -> dict[str, float]:
        """(5)-(6) at the end of each learning step: when the episode terminates, the active
        state changes or the action has been held ``max_hold`` steps."""
        if not self._in_training:
            self.best_W, self._train_W = None, None  # learning online (the tree): export W
        if self._s is None or self._a is None:
            return {}
        r = self.reward(t)
        if t.terminated:
            self._trial.append((self._s, self._a, r, None, True, self._obs, None, self._idx, -1))
            return {"td_error": self.delta_rule(self._s, self._a, r, None, None)}
        if t.truncated:
            return {}
        # the state as act() reads it: learning online without exploration (the tree with
        # learning: true) compares hysteresis states with hysteresis states
        idx = self.state_index(t.next_obs) if self._explored else self._sense(t.next_obs)
        if not self._ends(idx != self._idx, self._held, self._a):
            return {}  # the learning step goes on: same state (or held too briefly)
        s2 = self.activation(t.next_obs, idx)
        a2 = self.select(s2, explore=True)
        obs2 = np.asarray(t.next_obs, dtype=float)
        delta = self.delta_rule(self._s, self._a, r, s2, a2, moved=idx != self._idx)
        self._trial.append(
            (self._s, self._a, r, s2, idx != self._idx, self._obs, obs2, self._idx, idx)
        )
        self._next = (s2, a2, idx, obs2)
        return {"td_error": delta}

    def end_episode(self, info: dict[str, Any]) -> None:
        """Off-line replay of the last ``replay_memory`` episodes' learning steps, this one
        first (``replay_own`` sweeps); the temperature schedule advances."""
        c = self.config
        if self._trial:
            self.memory = ([self._trial] + self.memory)[: max(1, c.replay_memory)]
        if c.replay_own > 0 and self.memory:
            self.replay(self.memory, c.replay_own)
        self._trial = []
        self.episodes_done += 1

    # the replay memory in a checkpoint: one row per learning step, trial number, obs (6),
    # action, r, whether s' exists, moved, obs' (6), the active states of s and s' (their
    # bins depend on the readings before, with hysteresis; -1: none). Files of 17 columns
    # (before hysteresis) load with the states read from obs and obs'.
    _MEM_COLS = 19

    def _indices(self, st: tuple) -> tuple[int, int]:
        if len(st) > 8:
            return int(st[7]), int(st[8])
        return (self.state_index(st[5]), self.state_index(st[6]) if st[6] is not None else -1)

    def _close_evaluation(self) -> None:
        """``keep_best``: the evaluation just run (the episodes without learning since the last
        training episode, all with the present ``W``) becomes the best when its success rate is
        at least the best's (ties: the later one)."""
        block, self._eval_block = self._eval_block, []
        if not block or self._train_W is not None:
            return  # nothing evaluated, or the loaded (exported) W was, not training's
        rate = float(np.mean(block))
        if rate >= self.best["success"]:
            self.best_W = self.W.copy()
            self.best = {"episode": self.episodes_done, "success": rate, "episodes": len(block)}

    def _rows(self, trials: list[list[tuple]]) -> np.ndarray:
        """Trials of learning steps as the checkpoint's rows (see ``_MEM_COLS``)."""
        rows = [
            [
                k,
                *st[5],
                st[1],
                st[2],
                st[6] is not None,
                st[4],
                *(st[6] if st[6] is not None else np.zeros(6)),
                *self._indices(st),
            ]
            for k, trial in enumerate(trials)
            for st in trial
        ]
        return np.asarray(rows, dtype=np.float64).reshape(-1, self._MEM_COLS)

    def _trials(self, mem: np.ndarray) -> list[list[tuple]]:
        """The inverse of :meth:`_rows` (files of 17 columns: states read from obs, obs')."""
        trials = []
        for k in np.unique(mem[:, 0]).astype(int) if len(mem) else []:
            trial = []
            for row in mem[mem[:, 0] == k]:
                obs, a, r, has2, moved, obs2 = (
                    row[1:7],
                    int(row[7]),
                    float(row[8]),
                    bool(row[9]),
                    bool(row[10]),
                    row[11:17],
                )
                i1, i2 = (
                    (int(row[17]), int(row[18]))
                    if len(row) > 17
                    else (self.state_index(obs), self.state_index(obs2) if has2 else -1)
                )
                trial.append(
                    (
                        self.activation(obs, i1),
                        a,
                        r,
                        self.activation(obs2, i2) if has2 else None,
                        moved,
                        obs,
                        obs2 if has2 else None,
                        i1,
                        i2,
                    )
                )
            trials.append(trial)
        return trials

    def state_dict(self) -> dict[str, np.ndarray]:
        """``W``: the weights to act with (``keep_best``: the best evaluated ones); with
        ``keep_best`` also ``W_train``, the last weights, from which ``--resume`` goes on."""
        self._close_evaluation()
        mem = self._rows(self.memory)
        last = self._train_W if self._train_W is not None else self.W
        if not self.config.keep_best:
            return {"W": last.copy(), "memory": mem}
        act = self.best_W if self.best_W is not None else last
        return {"W": act.copy(), "W_train": last.copy(), "memory": mem}

    def load_state_dict(self, weights: dict[str, np.ndarray]) -> None:
        w = np.asarray(weights.get("W"))
        if w.shape != self.W.shape:
            raise CheckpointError(
                f"sarsa weights of shape {w.shape}, this config needs {self.W.shape}"
            )
        self.W = w.astype(float).copy()  # the weights to act with
        self.best_W, self._train_W, self._eval_block = None, None, []
        if "W_train" in weights:  # keep_best: W is the best evaluated, W_train the last
            w_train = np.asarray(weights["W_train"])
            if w_train.shape != self.W.shape:
                raise CheckpointError(
                    f"sarsa W_train of shape {w_train.shape}, this config needs {self.W.shape}"
                )
            self.best_W = self.W.copy()
            self._train_W = w_train.astype(float).copy()  # taken up by the next training episode
        mem = np.asarray(weights.get("memory", np.zeros((0, self._MEM_COLS))), dtype=float)
        if mem.ndim != 2 or mem.shape[1] not in (17, self._MEM_COLS):
            raise CheckpointError(
                f"sarsa replay memory of shape {mem.shape}, expected (n, {self._MEM_COLS})"
            )
        self.memory = self._trials(mem)

    def extra_state(self) -> dict[str, Any]:
        return {
            **super().extra_state(),
            "learning_steps": self.learning_steps,
            "teacher_steps": self.teacher_steps,
            "episodes_done": self.episodes_done,
            "cpu_s": self.cpu_s,
            "best": dict(self.best),
        }

    def load_extra_state(self, extra: dict[str, Any]) -> None:
        super().load_extra_state(extra)
        self.learning_steps = int(extra.get("learning_steps", 0))
        self.teacher_steps = int(extra.get("teacher_steps", 0))
        self.episodes_done = int(extra.get("episodes_done", 0))
        self.cpu_s = float(extra.get("cpu_s", 0.0))
        best = extra.get("best", {})
        self.best = {
            "episode": int(best.get("episode", -1)),
            "success": float(best.get("success", -1.0)),
            "episodes": int(best.get("episodes", 0)),
        }
        if self.best["episode"] < 0:  # written before any evaluation: export the last W, as
            self.best_W = None  # the run straight through would

    # ----------------------------------------------------------------- supervised (C.6)
    def teacher_action(self, command: np.ndarray) -> int:
        """The basic action nearest to a teacher's normalised command (by its signs)."""
        v, w = float(command[0]), float(command[1])
        if abs(v) < 0.02:
            return 2 if w >= 0 else 3
        if v < 0:
            return 1
        if abs(w) < 0.05:
            return 0
        if self.config.lateral == "sidestep":  # no forward arcs: turn, then drive
            return 0 if abs(w) < 0.1 else (2 if w > 0 else 3)
        return 4 if w > 0 else 5

    def _teach(self, command: np.ndarray) -> int:
        if self.rng.random() < self.config.teacher_noise:
            return int(self.rng.integers(len(ACTION_NAMES)))
        return self.teacher_action(command)

    def pretrain(self, env: Any) -> dict[str, Any]:
        """Supervised variant: teacher trials with the scripted dock, replayed off-line. A run
        stopped during the trials keeps the finished ones (:meth:`pretrain_progress`); resumed,
        it records only the rest, with the generator as it was after the last finished one."""
        if not self.config.supervised or self.config.teacher_trials <= 0:
            return {}
        t0 = time.process_time()
        trials, successes = self.record_teacher(env, self.config.teacher_trials)
        self.replay(trials)
        self.cpu_s += time.process_time() - t0
        self._teacher = None
        return {
            "teacher_trials": len(trials),
            "teacher_successes": successes,
            "teacher_steps": self.teacher_steps,
        }

    def pretrain_progress(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """The teacher trials finished so far, the generator's state and the step and CPU
        counts after the last of them."""
        if self._teacher is None:
            return {}, {}
        trials, info = self._teacher
        return dict(info), {"teacher_memory": self._rows(trials)}

    def load_pretrain_progress(self, info: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        if not info:
            return
        mem = np.asarray(arrays.get("teacher_memory", np.zeros((0, self._MEM_COLS))), float)
        if mem.ndim != 2 or mem.shape[1] != self._MEM_COLS:
            raise CheckpointError(
                f"sarsa teacher trials of shape {mem.shape}, expected (n, {self._MEM_COLS})"
            )
        try:
            trials = self._trials(mem)
            done = int(info["trials"])
            self.rng.bit_generator.state = info["rng"]
            self.teacher_steps = int(info["teacher_steps"])
            self.cpu_s = float(info.get("cpu_s", 0.0))
            successes = int(info["successes"])
        except (KeyError, TypeError, ValueError) as exc:
            raise CheckpointError(
                f"sarsa teacher-trial progress unreadable ({type(exc).__name__})"
            ) from None
        trials += [[] for _ in range(done - len(trials))]  # trials with no learning step
        self._teacher = (trials, {**info, "successes": successes})

    def record_teacher(self, env: Any, n: int) -> tuple[list[list[tuple]], int]:
        """``n`` teacher trials (:func:`hybrid_nav.neural.sarsa_teacher.record_teacher`): the
        scripted dock's commands quantised to the six actions, the learning steps recorded.
        Each trial is a list of learning steps (s, a, r, s2 or None, moved, obs, obs2 or None,
        state, next state)."""
        return record_teacher(self, env, n)

    def replay(self, trials: list[list[tuple]], sweeps: int | None = None) -> None:
        """Off-line reinforcement learning on recorded trials: (5)-(6) along each trial, last
        step first, ``sweeps`` (default ``replay_sweeps``) times; a' is the action that was
        performed next."""
        greedy = self.config.replay_next == "greedy"
        for _ in range(self.config.replay_sweeps if sweeps is None else sweeps):
            for steps in trials:
                for i in range(len(steps) - 1, -1, -1):
                    s, a, r, s2, moved = steps[i][:5]
                    a2 = steps[i + 1][1] if s2 is not None and i + 1 < len(steps) else None
                    if s2 is not None and greedy:
                        a2 = int(np.argmax(self.strengths(s2)))
                    if s2 is not None and a2 is None:
                        continue  # truncated: no successor to bootstrap from
                    self.delta_rule(s, a, r, s2, a2, moved=moved)

    def run_episode(
        self, env: Any, seed: int, explore: bool = True, learn: bool = True
    ) -> EpisodeStats:
        """One episode. Without learning (the trainer's held-out evaluations, the bench) the
        soft-max draws come from a generator of the episode's seed, not the learner's: an
        evaluation then neither depends on nor changes the training run's random stream (the
        default train command gives the same weights whatever ``eval_every`` is)."""
        t0 = time.process_time()
        if learn:
            self._close_evaluation()  # keep_best: the evaluation before this episode
            if self._train_W is not None:  # resumed: training goes on from the last weights
                self.W, self._train_W = self._train_W, None
            self._in_training = True
            try:
                stats = super().run_episode(env, seed, explore=explore, learn=learn)
            finally:
                self._in_training = False
            self.cpu_s += time.process_time() - t0
        else:
            own, self.rng = self.rng, np.random.default_rng(np.random.SeedSequence([seed, 1]))
            try:
                stats = super().run_episode(env, seed, explore=explore, learn=learn)
            finally:
                self.rng = own
            self._eval_block.append(bool(stats.success))
        stats.logs.update(
            {
                "learning_steps": float(self.learning_steps),
                "teacher_steps": float(self.teacher_steps),
                "beta": self.beta(),
                "cpu_s": round(self.cpu_s, 2),
            }
        )
        return stats
