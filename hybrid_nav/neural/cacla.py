"""CACLA, the continuous actor-critic learning automaton (van Hasselt & Wiering 2007), as seed
004 (Timmers 2018, spec D2) uses it on an arm, with the lecture's joint pain (seed 000, spec D1).

Read top to bottom, CleanRL style (the config: :mod:`hybrid_nav.neural.configs.cacla`): the
networks, the exploration, the replay buffer, then the learner (act, collect a trial, update),
then the collecting-agent processes.

* Critic V(s) and actor Ac(s): MLPs of 2 x 150 units (D2.4), actor ReLU hidden and tanh output
  (one unit per actuator, the fingers share one), critic tanh hidden and a linear output;
  initial weights U(-0.05, 0.05); plain SGD, learning rate 0.01 for both.
* TD error (3.6): ``delta_t = r_{t+1} + gamma V(s_{t+1}) - V(s_t)``, ``V(terminal) = 0``.
* Critic target (3.7): ``tau_c = V(s_t) + delta_t``; squared error.
* Actor target (3.8): ``tau_a = a_t`` (the executed action, actor output plus exploration),
  **only when delta_t > 0**; squared error.
* Exploration (3.13/3.14, D2.6): Gaussian with sigma = 30 degrees decaying per trial, or the
  Ornstein-Uhlenbeck process ``o_t = K o_{t-1} + g_t`` with K = 0.15; each actuator explores on a
  step with probability ``explore_prob`` (D2.3, [U] -> [D] 0.5). Tests use neither exploration
  nor learning.
* Replay (D2.7): a FIFO buffer of 10^4 transitions, mini-batches of 64 sampled uniformly, or
  Algorithm 1's one-step online update (``buffer=false``). Each agent acts with the actor it
  fetched at the start of its trial, frozen during the trial.
* Agents (D2.7): ``agents=N`` runs N - 1 collecting agents as processes (each its own PyBullet
  DIRECT client) beside this one; all fill the same buffer, each with its own exploration; the
  trainer (this process) updates the networks between its own steps.
* Networks (D2.9): ``networks`` = 1, 2 or 3 actor/critic pairs over the actuator subsets of
  Tables 5.6, 5.9, 5.10, each with its own reward: the distance and failure terms, its own
  actuators' action costs, and the finger term only for the network that drives the fingers
  (from the task's ``info["reward_parts"]``).
* Joint pain (seed 000, D1.2/D1.5; the reach task gives it): the task's per-joint pain
  inputs ``exp(kappa (|q - mid| / half - 1))`` go to both networks, and every joint at its limit
  (pain >= ``pain_limit``) costs ``pain_punishment`` on that step. ``pain=false`` zeroes the
  pain inputs and drops the punishment (the ablation).
* Reward scale ([D], ``reward_scale``): the reach measures (4.3)'s distance (and the failure
  and pain terms) in centimetres, the action cost c2 = 0.2 as it is; see the field's comment.
* FK pre-training (D2.8): :meth:`Cacla.pretrain` runs ``pretrain_trials`` trials in the task's
  physics-free forward-kinematics mode before the physics trials (the grasp's FK mode models
  the gripper too: :mod:`hybrid_nav.tasks.thesis_grasp`).
* Grasp ([D], a hybrid split): the gripper is a symbolic reflex on what the robot senses
  (``grasp_reflex``: close at the perceived top-down grasp point, stay closed while a hold is
  sensed); the arm's every motion is the three networks'. ThesisGrasp-v0's default ``staged``
  reward builds on (4.4) with a funnel onto the grasp point and a lift term.

The observation is the task's (the robot's joints, gripper, the end effector from its own
forward kinematics, the goal or the perceived can, pain); the critic takes the same input (no
privileged state).
"""

from __future__ import annotations

import copy
import math
import multiprocessing as mp
import sys
import time
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch
import torch.nn as nn

from hybrid_nav.errors import CheckpointError, ConfigError
from hybrid_nav.neural.base import EpisodeStats, Learner, Transition, config_to_dict
from hybrid_nav.neural.configs.cacla import CaclaConfig
from hybrid_nav.rollout import Step, rollout_episode
from hybrid_nav.sensing.phases import grasp_holding

torch.set_num_threads(1)  # two cores shared by many: one thread per process


def actuator_subsets(n_act: int, networks: int, fingers: bool) -> list[list[int]]:
    """The actuators each network drives (D2.9). Reach (6 joints): 1 net all; 2 nets
    {j1-j3}, {j4-j6} (Table 5.6); 3 nets {j1, j2}, {j3, j4}, {j5, j6}. With fingers (the last
    actuator, after the joints): Table 5.9 {j1-j3}, {j4.. + fingers}; Table 5.10 {j1, j2},
    {j3, j4}, {j5.. + fingers} (the Panda's 7th joint goes with j5, j6)."""
    idx = list(range(n_act))
    if networks == 1:
        return [idx]
    if networks == 2:
        return [idx[:3], idx[3:]]
    if networks == 3:
        return [idx[:2], idx[2:4], idx[4:]]
    raise ConfigError(f"--set networks={networks}: expected 1, 2 or 3")


# ----------------------------------------------------------------------------------- networks
_Net = TypeVar("_Net", bound=nn.Module)


def _init(net: _Net, r: float) -> _Net:
    """Initial weights U(-0.05, 0.05) (D2.4)."""
    for prm in net.parameters():
        nn.init.uniform_(prm, -r, r)
    return net


def make_actor(n_in: int, n_out: int, hidden: int, r: float) -> nn.Sequential:
    """Ac(s): 2 x ``hidden`` ReLU, tanh output (D2.4)."""
    return _init(
        nn.Sequential(
            nn.Linear(n_in, hidden),
            nn.ReLU(),
            nn.Linear(hidden, hidden),
            nn.ReLU(),
            nn.Linear(hidden, n_out),
            nn.Tanh(),
        ),
        r,
    )


def make_critic(n_in: int, hidden: int, r: float) -> nn.Sequential:
    """V(s): 2 x ``hidden`` tanh, linear output (D2.4)."""
    return _init(
        nn.Sequential(
            nn.Linear(n_in, hidden),
            nn.Tanh(),
            nn.Linear(hidden, hidden),
            nn.Tanh(),
            nn.Linear(hidden, 1),
        ),
        r,
    )


# ----------------------------------------------------------------------------------- exploration
class Exploration:
    """Per-actuator exploration noise g_t (3.13) or the OU process o_t = K o_{t-1} + g_t (3.14),
    applied to each actuator with probability ``explore_prob``."""

    def __init__(self, cfg: CaclaConfig, n_act: int) -> None:
        if cfg.exploration not in ("gaussian", "ou"):
            raise ConfigError(f"--set exploration={cfg.exploration}: expected gaussian or ou")
        self.cfg, self.n_act = cfg, n_act
        self.o = np.zeros(n_act)

    def reset(self) -> None:
        self.o = np.zeros(self.n_act)

    def noise(self, sigma: float, rng: np.random.Generator) -> np.ndarray:
        g = rng.normal(0.0, sigma, self.n_act)  # (3.13), mu = 0, added to the action
        if self.cfg.exploration == "ou":
            self.o = self.cfg.ou_k * self.o + g  # (3.14)
            g = self.o
        return g * (rng.random(self.n_act) < self.cfg.explore_prob)


# ----------------------------------------------------------------------------------- replay
class Buffer:
    """FIFO of at most ``capacity`` transitions (s, a, r per network, s', terminal) (D2.7)."""

    def __init__(self, capacity: int, n_obs: int, n_act: int, n_nets: int) -> None:
        self.capacity = int(capacity)
        self.s = np.zeros((capacity, n_obs), np.float32)
        self.a = np.zeros((capacity, n_act), np.float32)
        self.r = np.zeros((capacity, n_nets), np.float32)
        self.s2 = np.zeros((capacity, n_obs), np.float32)
        self.d = np.zeros((capacity, 1), np.float32)
        self.ptr, self.size = 0, 0

    def add(self, s: np.ndarray, a: np.ndarray, r: np.ndarray, s2: np.ndarray, d: float) -> None:
        i = self.ptr
        self.s[i], self.a[i], self.r[i], self.s2[i], self.d[i] = s, a, r, s2, d
        self.ptr = (i + 1) % self.capacity
        self.size = min(self.capacity, self.size + 1)

    def sample(self, rng: np.random.Generator, n: int) -> tuple[torch.Tensor, ...]:
        idx = rng.integers(0, self.size, n)
        return tuple(torch.as_tensor(x[idx]) for x in (self.s, self.a, self.r, self.s2, self.d))


# ----------------------------------------------------------------------------------- learner
class Cacla(Learner):
    """CACLA with 1-3 actor/critic pairs, replay, FK pre-training, agents and joint pain."""

    name: ClassVar[str] = "cacla"
    tasks: ClassVar[tuple[str, ...]] = ("reach", "grasp")
    task_envs: ClassVar[dict[str, str]] = {
        "reach": "hybrid_nav/ThesisReach-v0",
        "grasp": "hybrid_nav/ThesisGrasp-v0",
    }
    """The thesis's position task (250 x 50 ms, velocity actions, reward 4.3) and grasp
    (Grasp-v0 with 250 steps, reward 4.4, table touch -1): their own env ids, so
    ``hybrid_nav/Reach-v0`` and ``Grasp-v0`` of the other learners stay as they are."""
    Config: ClassVar[type] = CaclaConfig

    @classmethod
    def default_config(cls, task: str) -> CaclaConfig:
        """The config a run on ``task`` starts from.

        Grasp: Table 5.10's 3 networks, Gaussian exploration, the distance in centimetres,
        1,500 FK trials (a share ``pretrain_random_start`` from random starts around the look
        pose, ``pretrain_holding_start`` holding the can) then 100 physics trials, the gripper
        reflex [D]. Reach: the distance in centimetres (``reward_scale`` 100). The results of
        these defaults are on docs/learners/cacla.md.
        """
        if task == "grasp":
            return CaclaConfig(
                networks=3,
                reward_scale=100.0,
                pretrain_trials=1500,
                pretrain_random_start=0.3,
                pretrain_holding_start=0.2,
                episodes=100,
                eval_every=50,
                eval_episodes=10,
            )
        return CaclaConfig(reward_scale=100.0)

    def __init__(
        self, config: CaclaConfig, obs_layout: list[str], rng: np.random.Generator
    ) -> None:
        super().__init__(config, obs_layout, rng)
        cfg = config
        if cfg.agents < 1:
            raise ConfigError(f"--set agents={cfg.agents}: expected 1 or more")
        if cfg.goals not in ("random", "fixed", "near"):
            raise ConfigError(f"--set goals={cfg.goals}: expected random, fixed or near")
        self.n_obs = len(obs_layout)
        joints = [i for i, n in enumerate(obs_layout) if _is_joint(n)]
        self.fingers = "gripper.width_m" in obs_layout
        self.n_act = len(joints) + int(self.fingers)
        self.subsets = actuator_subsets(self.n_act, cfg.networks, self.fingers)
        self.pain_idx = np.array(
            [i for i, n in enumerate(obs_layout) if n.startswith("pain")], dtype=int
        )
        self.scale = np.array([_input_scale(n, cfg.diff_gain) for n in obs_layout], np.float32)
        if not cfg.pain:
            self.scale[self.pain_idx] = 0.0  # the ablation: no pain inputs
        with torch.random.fork_rng():  # initial weights from the run's seed, no global state
            torch.manual_seed(int(rng.integers(2**31)))
            self.actors = [
                make_actor(self.n_obs, len(sub), cfg.hidden, cfg.init_range) for sub in self.subsets
            ]
            self.critics = [
                make_critic(self.n_obs, cfg.hidden, cfg.init_range) for _ in self.subsets
            ]
        self.opt_a = [torch.optim.SGD(a.parameters(), lr=cfg.lr_actor) for a in self.actors]
        self.opt_c = [torch.optim.SGD(c.parameters(), lr=cfg.lr_critic) for c in self.critics]
        self.behaviour = self.actors  # the actor the agent acts with (frozen copy per trial)
        self.explorer = Exploration(cfg, self.n_act)
        self.sigma = math.radians(cfg.sigma_deg)  # 1 action unit = 1 rad/s
        self.buffer = Buffer(cfg.buffer_size, self.n_obs, self.n_act, len(self.subsets))
        self.trials = 0
        self.updates = 0
        self._update_credit = 0.0
        self._pool: _AgentPool | None = None
        self._reflex: tuple[int, int] | None = None
        if cfg.grasp_reflex and self.fingers and "can_minus_ee.x_m" in obs_layout:
            self._reflex = (obs_layout.index("can_minus_ee.x_m"), obs_layout.index("can.seen"))

    # -- inputs and rewards
    def _input(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(obs, np.float32) * self.scale

    def net_rewards(self, reward: float, next_obs: np.ndarray, info: dict) -> np.ndarray:
        """Each network's reward (D2.9) plus the pain punishment (D1.5): from the task's
        ``reward_parts`` when it gives them, else the task's reward for every network."""
        parts = info.get("reward_parts")
        if parts is None:
            r = np.full(len(self.subsets), float(reward))
        else:
            cost = np.asarray(parts["action"], dtype=float)
            base = (
                float(parts["distance"]) + float(parts.get("tilt", 0.0)) + float(parts["failure"])
            ) * self.config.reward_scale
            r = np.array(
                [
                    base
                    - cost[sub].sum()
                    + (
                        float(parts.get("fingers", 0.0))
                        if self.n_act - 1 in sub and self.fingers
                        else 0.0
                    )
                    for sub in self.subsets
                ]
            )
        if self.config.pain and len(self.pain_idx):
            at_limit = int(np.sum(np.asarray(next_obs)[self.pain_idx] >= self.config.pain_limit))
            r = r - self.config.pain_punishment * self.config.reward_scale * at_limit
        return r.astype(np.float32)

    # -- acting
    def reset(self) -> None:
        """A trial starts: fetch the newest actor and keep it frozen (D2.7), reset the OU
        process."""
        self.explorer.reset()
        if self.config.buffer:
            self.behaviour = [copy.deepcopy(a) for a in self.actors]
        else:
            self.behaviour = self.actors

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """``a_t = Ac(s_t) + g_t`` (Algorithm 1), clipped to [-1, 1]; greedy: ``Ac(s_t)``."""
        x = torch.as_tensor(self._input(obs))[None]
        a = np.zeros(self.n_act)
        with torch.no_grad():
            for actor, sub in zip(self.behaviour, self.subsets, strict=True):
                a[sub] = actor(x)[0].numpy()
        if explore:
            a = np.clip(a + self.explorer.noise(self.sigma, self.rng), -1.0, 1.0)
        if self._reflex is not None:
            a[-1] = -1.0 if self._reflex_closes(np.asarray(obs, dtype=float)) else 1.0
        return a.astype(np.float32)

    def _reflex_closes(self, obs: np.ndarray) -> bool:
        """The gripper reflex (``grasp_reflex``): close at the perceived grasp point, or while
        a hold is sensed."""
        # the task module loads PyBullet; only a grasp learner with the reflex needs its constant
        from hybrid_nav.tasks.thesis_grasp import GRASP_ABOVE_CENTRE

        assert self._reflex is not None  # set when grasp_reflex is on, the only caller
        i_d, i_seen = self._reflex
        if grasp_holding(obs):
            return True
        if obs[i_seen] < 0.5:
            return False
        off = -obs[i_d : i_d + 3] - np.array([0.0, 0.0, GRASP_ABOVE_CENTRE])  # ee - G
        return bool(
            np.hypot(off[0], off[1]) < self.config.reflex_xy and abs(off[2]) < self.config.reflex_z
        )

    # -- learning
    def _train(
        self, s: torch.Tensor, a: torch.Tensor, r: torch.Tensor, s2: torch.Tensor, d: torch.Tensor
    ) -> dict[str, float]:
        """One CACLA update of every network on a batch (rows of s, a, r, s', terminal)."""
        g = self.config.gamma
        logs = {"td_error": 0.0, "actor_updates": 0.0}
        for k, sub in enumerate(self.subsets):
            critic, actor = self.critics[k], self.actors[k]
            v = critic(s)[:, 0]
            with torch.no_grad():
                v2 = critic(s2)[:, 0]
                delta = r[:, k] + g * (1.0 - d[:, 0]) * v2 - v.detach()  # (3.6)
                tau_c = v.detach() + delta  # (3.7)
            self.opt_c[k].zero_grad()
            (0.5 * (v - tau_c).pow(2).mean()).backward()
            self.opt_c[k].step()
            pos = delta > 0  # (3.8): train the actor towards a_t only when delta > 0
            if bool(pos.any()):
                out = actor(s[pos])
                self.opt_a[k].zero_grad()
                (0.5 * (out - a[pos][:, sub]).pow(2).sum(1).sum() / len(s)).backward()
                self.opt_a[k].step()
            logs["td_error"] += float(delta.abs().mean()) / len(self.subsets)
            logs["actor_updates"] += float(pos.float().mean()) / len(self.subsets)
        self.updates += 1
        return logs

    def _learn_step(
        self, s: np.ndarray, a: np.ndarray, r: np.ndarray, s2: np.ndarray, d: bool, n_steps: int = 1
    ) -> dict[str, float]:
        """Store and update: online (Algorithm 1, the transition itself) or from the buffer
        (``updates_per_step`` mini-batches per collected step)."""
        cfg = self.config
        if not cfg.buffer:
            t = [
                torch.as_tensor(np.asarray(x, np.float32).reshape(1, -1))
                for x in (self._input(s), a, r, self._input(s2), [float(d)])
            ]
            return self._train(*t)
        self.buffer.add(self._input(s), a, r, self._input(s2), float(d))
        logs: dict[str, float] = {}
        if self.buffer.size < cfg.batch_size:
            return logs
        self._update_credit += cfg.updates_per_step * n_steps
        while self._update_credit >= 1.0:
            self._update_credit -= 1.0
            logs = self._train(*self.buffer.sample(self.rng, cfg.batch_size))
        return logs

    def observe(self, t: Transition) -> dict[str, float]:
        r = self.net_rewards(t.reward, t.next_obs, t.info)
        return self._learn_step(
            t.obs, t.action, r, t.next_obs, self._terminal(t.terminated), n_steps=self.config.agents
        )

    def _terminal(self, terminated: bool) -> bool:
        """Whether the TD target drops ``gamma V(s')``: a terminal state that is not a failure
        the agent could escape the costs by (see ``fail_bootstrap``)."""
        return bool(terminated) and not self.config.fail_bootstrap

    def end_episode(self, info: dict[str, Any]) -> None:
        """Decay sigma once per training trial (D2.6 [D])."""
        self.trials += 1
        self.sigma = max(
            math.radians(self.config.sigma_min_deg), self.sigma * self.config.sigma_decay
        )

    # -- one trial (and the other agents' trials)
    def run_episode(
        self, env: Any, seed: int, explore: bool = True, learn: bool = True, start: str = "fixed"
    ) -> EpisodeStats:
        """One trial of this agent; with ``agents > 1`` and learning, the other agents run a
        trial each at the same time in their processes and their transitions join the
        buffer afterwards."""
        pool = None
        if learn and self.config.agents > 1:
            pool = self._agents(env)
            pool.start_trials(self, seed, getattr(env, "physics", True), start)
        stats = self._trial(env, seed, explore, learn, start=start)
        if pool is not None:
            for rows, worker_stats in pool.results():
                for s, a, r, s2, d in rows:
                    self._learn_step(s, a, r, s2, d, n_steps=0)
                stats.logs["agent_success"] = float(worker_stats["success"])
        if learn:
            self.end_episode({})
        stats.logs["sigma_deg"] = math.degrees(self.sigma)
        return stats

    def _trial(
        self,
        env: Any,
        seed: int,
        explore: bool,
        learn: bool,
        collect: list | None = None,
        start: str = "fixed",
    ) -> EpisodeStats:
        known = _reset_options(env)
        opts = (
            {"goals": self.config.goals, "start": start}
            if "goals" in known
            else {"start": start}
            if "start" in known
            else None
        )
        last: list[dict[str, float]] = [{}]
        hits = [0]

        def on_step(t: Step) -> None:
            if learn or collect is not None:
                r = self.net_rewards(t.reward, t.next_obs, t.info)
                if collect is not None:
                    collect.append((t.obs, t.action, r, t.next_obs, self._terminal(t.terminated)))
                else:
                    last[0] = self._learn_step(
                        t.obs,
                        t.action,
                        r,
                        t.next_obs,
                        self._terminal(t.terminated),
                        n_steps=self.config.agents,
                    )
            hits[0] += int(t.info.get("limit_hits", 0))

        episode = rollout_episode(
            lambda obs: self.act(obs, explore=explore),
            _ResetWith(env, opts),
            seed,
            on_reset=lambda _obs, _info: self.reset(),
            on_step=on_step,
        )
        info = episode.info
        logs = dict(last[0])
        logs["final_distance"] = float(info.get("distance", float("nan")))
        logs["limit_hits"] = float(hits[0])
        logs["failed"] = float(bool(info.get("failed", False)))
        return EpisodeStats(episode.steps, episode.ret, episode.success, logs)

    # -- collecting apart from learning (hybrid_nav.neural.parallel)
    @classmethod
    def parallel_refusal(cls, config: Any) -> str | None:
        """Why this config cannot be trained with collectors (None: it can)."""
        if not config.buffer:
            return (
                "cacla with buffer=false learns online from each step (Algorithm 1); "
                "collecting agents need the replay buffer (buffer=true)"
            )
        if config.agents > 1:
            return (
                f"--set agents={config.agents} starts its own collecting processes; "
                f"give the agents as --workers N instead (not both)"
            )
        return None

    def acting_state(self) -> dict[str, np.ndarray]:
        """The networks and the exploration's sigma (the agent fetches the newest actor at
        the start of its trial, D2.7)."""
        return {**self.state_dict(), "sigma": np.array([self.sigma])}

    def load_acting_state(self, state: dict[str, np.ndarray]) -> None:
        self.load_state_dict({k: v for k, v in state.items() if k != "sigma"})
        self.sigma = float(state["sigma"][0])

    def collect_episode(
        self, env: Any, seed: int, explore_seed: int
    ) -> tuple[EpisodeStats, dict[str, np.ndarray]]:
        """One exploring trial from the fixed start, no learning; its exploration noise from
        a generator seeded by ``explore_seed``. The transitions as arrays (s, a, per-network
        r, s', terminal)."""
        self.rng = np.random.default_rng(explore_seed)
        rows: list = []
        stats = self._trial(env, seed, explore=True, learn=False, collect=rows)
        data = {
            "s": np.stack([r[0] for r in rows]),
            "a": np.stack([r[1] for r in rows]),
            "r": np.stack([r[2] for r in rows]),
            "s2": np.stack([r[3] for r in rows]),
            "d": np.array([r[4] for r in rows], bool),
        }
        return stats, data

    def learn_from(
        self, data: dict[str, np.ndarray], stats: EpisodeStats, env: Any
    ) -> dict[str, float]:
        """A collected trial's transitions join the buffer in order, each worth
        ``updates_per_step`` updates; then sigma decays (one trial). Returns the last
        transition's update logs and ``sigma_deg``."""
        logs: dict[str, float] = {}
        for i in range(len(data["d"])):
            logs = self._learn_step(
                data["s"][i],
                data["a"][i],
                data["r"][i],
                data["s2"][i],
                bool(data["d"][i]),
                n_steps=1,
            )
        self.end_episode({})
        return {**logs, "sigma_deg": math.degrees(self.sigma)}

    # -- FK pre-training (D2.8)
    def pretrain(self, env: Any) -> dict[str, Any]:
        """``pretrain_trials`` trials in the task's physics-free forward-kinematics mode
        (no dynamics, no collisions), learning as in the physics trials."""
        n = int(self.config.pretrain_trials)
        if n <= 0 or not hasattr(env, "use_physics"):
            return {}
        env.use_physics(False)
        cpu0 = time.process_time()
        succ, dist, steps = [], [], 0
        first: int | None = None
        try:
            for i in range(n):
                seed = int(self.rng.integers(2**31))
                u = self.rng.random()
                start = (
                    "random"
                    if u < self.config.pretrain_random_start
                    else "holding"
                    if u < self.config.pretrain_random_start + self.config.pretrain_holding_start
                    else "fixed"
                )
                st = self.run_episode(env, seed, explore=True, learn=True, start=start)
                succ.append(st.success)
                dist.append(st.logs["final_distance"])
                steps += st.steps
                if first is None and st.success and start != "holding":
                    first = i + 1
                if (i + 1) % 100 == 0:
                    print(
                        f"cacla pretrain {i + 1}/{n}: success {np.mean(succ[-100:]):.2f} "
                        f"distance {np.mean(dist[-100:]) * 100:.1f} cm "
                        f"sigma {math.degrees(self.sigma):.1f} deg "
                        f"cpu {time.process_time() - cpu0:.0f} s",
                        file=sys.stderr,
                        flush=True,
                    )
        finally:
            env.use_physics(True)
        return {
            "pretrain_trials": n,
            "pretrain_steps": steps,
            "pretrain_first_success": first,
            "pretrain_cpu_s": round(time.process_time() - cpu0, 1),
            "pretrain_success_last_100": float(np.mean(succ[-100:])),
            "pretrain_distance_last_100": float(np.mean(dist[-100:])),
        }

    # -- agents
    def _agents(self, env: Any) -> _AgentPool:
        if self._pool is None:
            self._pool = _AgentPool(self, env)
        return self._pool

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass

    # -- checkpoints
    def state_dict(self) -> dict[str, np.ndarray]:
        w: dict[str, np.ndarray] = {}
        for k in range(len(self.subsets)):
            for name, net in (("actor", self.actors[k]), ("critic", self.critics[k])):
                for key, t in net.state_dict().items():
                    w[f"{name}{k}.{key}"] = t.detach().numpy().copy()
        return w

    def load_state_dict(self, weights: dict[str, np.ndarray]) -> None:
        """The actors and critics; weights that do not fit (another network count, sizes or
        task) are a one-line CheckpointError."""
        if any(k.startswith(f"actor{len(self.subsets)}.") for k in weights):
            raise CheckpointError(
                f"cacla: the checkpoint has more than {len(self.subsets)} networks"
            )
        for k in range(len(self.subsets)):
            for name, net in (("actor", self.actors[k]), ("critic", self.critics[k])):
                sd = {
                    key[len(name) + len(str(k)) + 1 :]: torch.as_tensor(v)
                    for key, v in weights.items()
                    if key.startswith(f"{name}{k}.")
                }
                try:
                    net.load_state_dict(sd)
                except (RuntimeError, ValueError, KeyError):
                    raise CheckpointError(
                        f"cacla: the checkpoint's {name}{k} weights do not "
                        "fit this network (another task, size or network "
                        "count)"
                    ) from None
        self.behaviour = self.actors

    def extra_state(self) -> dict[str, Any]:
        """The generator, sigma and counters; the replay buffer is not saved (a resumed run
        starts with an empty buffer)."""
        return {
            "rng": self.rng.bit_generator.state,
            "sigma": self.sigma,
            "trials": self.trials,
            "updates": self.updates,
        }

    def load_extra_state(self, extra: dict[str, Any]) -> None:
        super().load_extra_state(extra)
        self.sigma = float(extra.get("sigma", self.sigma))
        self.trials = int(extra.get("trials", 0))
        self.updates = int(extra.get("updates", 0))


def _is_joint(name: str) -> bool:
    """A joint position entry: ``q3/2pi`` (the thesis reach) or ``q[2]_rad`` (Grasp-v0)."""
    return (name.startswith("q") and name.endswith("/2pi")) or (
        name.startswith("q[") and name.endswith("_rad")
    )


def _input_scale(name: str, diff_gain: float) -> float:
    """The thesis's input normalisation (D2.2): joints in radians / 2 pi, the gripper over its
    full opening (0.08 m, the Mico's 60 degrees); goal/can minus end effector x ``diff_gain``
    ([D]); the rest (metres, pain, finger forces / 20 N) as they come."""
    if name.endswith("_rad"):
        return 1.0 / (2 * math.pi)
    if name == "gripper.width_m":
        return 1.0 / 0.08
    if name.startswith(("goal_minus_ee", "can_minus_ee")):
        return diff_gain
    return 1.0


class _ResetWith:
    """``env`` whose ``reset(seed=)`` passes the trial's reset ``options`` (goals, start), for
    :func:`~hybrid_nav.rollout.rollout_episode`, which resets with a seed only."""

    def __init__(self, env: Any, options: dict[str, Any] | None) -> None:
        self.env, self.options = env, options

    def reset(self, *, seed: int | None = None) -> Any:
        return self.env.reset(seed=seed, options=self.options)

    def step(self, action: Any) -> Any:
        return self.env.step(action)


def _reset_options(env: Any) -> tuple[str, ...]:
    """The reset options a task understands (the thesis reach takes ``goals`` and ``start``,
    the thesis grasp ``start``)."""
    if hasattr(env, "goals"):
        return ("goals", "start")
    return ("start",) if hasattr(env, "use_physics") else ()


# ----------------------------------------------------------------------------------- agents
def _agent_main(conn: Any, env_id: str, env_kwargs: dict, config: dict, layout: list[str]) -> None:
    """A collecting agent's process: its own env (own PyBullet DIRECT client); per job, load
    the newest actor, run one exploring trial, send its transitions back."""
    torch.set_num_threads(1)
    import gymnasium as gym

    from hybrid_nav.tasks import register_envs

    register_envs()
    env = gym.make(env_id, **env_kwargs).unwrapped
    cfg = CaclaConfig(**{**config, "agents": 1})
    agent = Cacla(cfg, layout, np.random.default_rng(0))
    while True:
        job = conn.recv()
        if job is None:
            break
        weights, seed, sigma, physics, start = job
        agent.load_state_dict(weights)
        agent.sigma = sigma
        agent.rng = np.random.default_rng(seed)  # each agent its own exploration
        if hasattr(env, "use_physics"):
            env.use_physics(physics)
        rows: list = []
        st = agent._trial(env, seed, explore=True, learn=False, collect=rows, start=start)
        conn.send((rows, {"success": st.success, "steps": st.steps}))
    env.close()


class _AgentPool:
    """The other collecting agents (D2.7): processes fed the newest actor at each trial."""

    def __init__(self, learner: Cacla, env: Any) -> None:
        spec = getattr(env, "spec", None)
        if spec is None:
            raise ConfigError("--set agents: the task was not made by gym.make (no env spec)")
        ctx = mp.get_context("spawn")
        self.conns, self.procs = [], []
        for _ in range(learner.config.agents - 1):
            parent, child = ctx.Pipe()
            proc = ctx.Process(
                target=_agent_main,
                daemon=True,
                args=(
                    child,
                    spec.id,
                    dict(spec.kwargs),
                    config_to_dict(learner.config),
                    learner.obs_layout,
                ),
            )
            proc.start()
            self.conns.append(parent)
            self.procs.append(proc)

    def start_trials(self, learner: Cacla, seed: int, physics: bool, start: str) -> None:
        weights = learner.state_dict()
        for i, conn in enumerate(self.conns):
            s = int(np.random.SeedSequence([seed, i + 1]).generate_state(1)[0])
            conn.send((weights, s, learner.sigma, physics, start))

    def results(self) -> list[tuple[list, dict]]:
        return [conn.recv() for conn in self.conns]

    def close(self) -> None:
        for conn in self.conns:
            try:
                conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        for proc in self.procs:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.terminate()
        self.conns, self.procs = [], []
