"""Soft actor-critic with hindsight experience replay (seed 003, Merva 2020; spec section G).

Read top to bottom, CleanRL style (the config, Appendix B, is
:mod:`hybrid_nav.neural.configs.sac_her`): the networks, the replay buffer with HER relabelling,
then the learner (collect an episode, relabel it, run the updates of Tab. 4).

* Policy (G.1): squashed Gaussian, ``a = tanh(mu(s, g) + sigma(s, g) * z)``, z ~ N(0, I) (42);
  log-likelihood (5) plus the tanh change-of-variables correction.
* Critics (G.2): twin Q networks, a state-value network V and its Polyak target V_targ.
  - Q loss (38): ``(Q_i(s, a) - (r + gamma (1 - d) V_targ(s')))^2``;
  - V loss (41): ``(V(s) - (min_i Q_i(s, a~) - alpha log pi(a~|s)))^2``, a~ fresh from pi;
  - policy (43): maximise ``min_i Q_i(s, a~) - alpha log pi(a~|s)`` (min, ascent; the seed's
    Tab. 4 line 16 uses Q_1 and says "descent": erratum J.6);
  - temperature (44): ``J(alpha) = E[-alpha log pi - alpha H_bar]``, a step every update;
  - target (39): ``psi_targ <- rho psi_targ + (1 - rho) psi``.
* HER (G.3, Tab. 3): every transition is stored with the episode's goal and again with
  ``her_k`` = 4 substituted goals, ``r' = compute_reward(achieved_goal(s_{t+1}), g')``.

Checkpoints hold every network, the optimisers' moments, the input normaliser, both generators
and (up to ``checkpoint_buffer_max`` transitions) the replay buffer, so a resumed run ends with
the metrics of a run straight through. :func:`export_policy` keeps only what acting needs (the
actor and the normaliser): the shipped checkpoints are exported that way.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any, ClassVar

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from hybrid_nav.neural.base import EpisodeStats, Learner, Transition
from hybrid_nav.neural.configs.sac_her import SacHerConfig
from hybrid_nav.rollout import Step, rollout_episode

torch.set_num_threads(1)  # two cores shared by many: one thread per process


# ----------------------------------------------------------------------------------- networks
def mlp(n_in: int, n_out: int, hidden: int) -> nn.Sequential:
    """2 x ``hidden`` ReLU layers (Appendix B), linear output."""
    return nn.Sequential(
        nn.Linear(n_in, hidden),
        nn.ReLU(),
        nn.Linear(hidden, hidden),
        nn.ReLU(),
        nn.Linear(hidden, n_out),
    )


class Actor(nn.Module):
    """pi_theta(a | s, g): the mean and log std of a Gaussian, squashed by tanh (42)."""

    def __init__(self, n_in: int, n_act: int, cfg: SacHerConfig) -> None:
        super().__init__()
        self.body = mlp(n_in, 2 * n_act, cfg.hidden)
        self.lo, self.hi = cfg.log_std_min, cfg.log_std_max

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mu, log_std = self.body(x).chunk(2, dim=-1)
        return mu, log_std.clamp(self.lo, self.hi)

    def sample(
        self, x: torch.Tensor, gen: torch.Generator | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Reparameterised ``a = tanh(mu + sigma z)`` and ``log pi(a|s)``: eq. (5) for the
        Gaussian, minus ``sum log(1 - tanh^2 u + 1e-6)`` for the squashing ([U] -> [D])."""
        mu, log_std = self(x)
        std = log_std.exp()
        z = torch.randn(mu.shape, generator=gen)
        u = mu + std * z
        a = torch.tanh(u)
        logp = (-0.5 * (z**2 + 2 * log_std + math.log(2 * math.pi))).sum(-1)
        logp = logp - torch.log(1 - a.pow(2) + 1e-6).sum(-1)
        return a, logp


class Normaliser:
    """Running mean and std of the inputs (s || g), standardised and clipped ([D], as HER)."""

    def __init__(self, n: int, clip: float) -> None:
        self.n, self.clip = n, clip
        self.count = 0.0
        self.sum = np.zeros(n)
        self.sumsq = np.zeros(n)

    def update(self, x: np.ndarray) -> None:
        x = np.asarray(x, dtype=np.float64).reshape(-1, self.n)
        self.count += len(x)
        self.sum += x.sum(0)
        self.sumsq += (x * x).sum(0)

    def stats(self) -> tuple[np.ndarray, np.ndarray]:
        if self.count == 0:
            return np.zeros(self.n), np.ones(self.n)
        mean = self.sum / self.count
        var = np.maximum(self.sumsq / self.count - mean**2, 1e-4)
        return mean, np.sqrt(var)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        mean, std = self.stats()
        return np.clip((x - mean) / std, -self.clip, self.clip).astype(np.float32)


# ----------------------------------------------------------------------------------- replay + HER
class ReplayBuffer:
    """A FIFO of transitions (s, g, a, r, s', d); grows in chunks up to ``capacity``."""

    FIELDS = ("obs", "goal", "act", "rew", "next_obs", "done")

    def __init__(self, capacity: int, n_obs: int, n_goal: int, n_act: int) -> None:
        self.capacity = int(capacity)
        self.dims = {
            "obs": n_obs,
            "goal": n_goal,
            "act": n_act,
            "rew": 1,
            "next_obs": n_obs,
            "done": 1,
        }
        self.data = {k: np.zeros((0, d), np.float32) for k, d in self.dims.items()}
        self.ptr, self.size = 0, 0

    def add(self, batch: dict[str, np.ndarray]) -> None:
        n = len(batch["obs"])
        if n == 0:  # a run checkpoint over checkpoint_buffer_max stores an empty buffer
            return
        need = min(self.capacity, self.size + n)
        if need > len(self.data["obs"]):  # grow by doubling (the cap is 10^6 transitions)
            new = min(self.capacity, max(need, 2 * len(self.data["obs"]), 4096))
            for k, arr in self.data.items():
                grown = np.zeros((new, self.dims[k]), np.float32)
                grown[: len(arr)] = arr
                self.data[k] = grown
        idx = (self.ptr + np.arange(n)) % self.capacity
        for k in self.FIELDS:
            self.data[k][idx] = np.asarray(batch[k], np.float32).reshape(n, -1)
        self.ptr = int((self.ptr + n) % self.capacity)
        self.size = int(min(self.capacity, self.size + n))

    def sample(self, rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
        idx = rng.integers(0, self.size, n)
        return {k: self.data[k][idx] for k in self.FIELDS}


def her_goals(achieved: np.ndarray, k: int, strategy: str, rng: np.random.Generator) -> np.ndarray:
    """Substituted goals for each step of one episode: shape (T, k, goal_dim).

    ``achieved[t]`` is the achieved goal of s_t, t = 0..T. 'future' picks, for transition t,
    the achieved goals of k random states s_{t'} with t < t' <= T; 'segments' (G.3's [D]) cuts
    the episode at k - 1 random points and gives every transition the k segment ends.
    """
    T = len(achieved) - 1
    if strategy == "future":
        lo = np.arange(1, T + 1)[:, None]
        t_future = lo + np.floor(rng.random((T, k)) * (T + 1 - lo)).astype(int)
        return achieved[t_future]
    if strategy == "segments":
        cuts = np.sort(rng.choice(np.arange(1, T), size=k - 1, replace=False))
        ends = np.append(cuts, T)
        return np.broadcast_to(achieved[ends], (T, k, achieved.shape[1])).copy()
    raise ValueError(f"unknown HER strategy {strategy!r}")


def relabel_episode(
    ep: dict[str, np.ndarray], compute_reward: Any, k: int, strategy: str, rng: np.random.Generator
) -> dict[str, np.ndarray]:
    """Tab. 3: the episode's transitions with the original goal and with k substituted goals;
    ``r' = compute_reward(achieved_goal(s_{t+1}), g')`` (the env's own reward function)."""
    T = len(ep["act"])
    goals = her_goals(ep["ag"], k, strategy, rng)  # (T, k, G)
    rep = lambda x: np.repeat(x[:, None], k, axis=1).reshape(T * k, *x.shape[1:])  # noqa: E731
    new_goal = goals.reshape(T * k, -1)
    ag_next = rep(ep["ag"][1:])
    new_rew = np.asarray(compute_reward(ag_next, new_goal, None), np.float32).reshape(-1, 1)
    return {
        "obs": np.concatenate([ep["obs"][:-1], rep(ep["obs"][:-1])]),
        "goal": np.concatenate([np.repeat(ep["goal"][None], T, 0), new_goal]),
        "act": np.concatenate([ep["act"], rep(ep["act"])]),
        "rew": np.concatenate([np.reshape(ep["rew"], (-1, 1)), new_rew]),
        "next_obs": np.concatenate([ep["obs"][1:], rep(ep["obs"][1:])]),
        "done": np.concatenate(
            [np.reshape(ep["done"], (-1, 1)), rep(np.reshape(ep["done"], (-1, 1)))]
        ),
    }


# ----------------------------------------------------------------------------------- targets
def q_target(
    r: torch.Tensor, d: torch.Tensor, v_next: torch.Tensor, gamma: float, clip: bool
) -> torch.Tensor:
    """Eq. (38)'s target ``y_q = r + gamma (1 - d) V_targ(s')``, clipped to the return range
    [-1 / (1 - gamma), 0] of a -1/0 reward when ``clip``."""
    y = r + gamma * (1 - d) * v_next
    return y.clamp(-1.0 / (1.0 - gamma), 0.0) if clip else y


def v_target(
    q1: torch.Tensor, q2: torch.Tensor, logp: torch.Tensor, alpha: torch.Tensor | float
) -> torch.Tensor:
    """Eq. (41)'s target ``y_v = min_i Q_i(s, a~) - alpha log pi(a~|s)`` (a~ fresh from pi)."""
    return torch.min(q1, q2) - alpha * logp


# ----------------------------------------------------------------------------------- learner
class SacHer(Learner):
    """SAC (twin Q, V with target, automatic entropy) + HER, on goal-conditioned dict obs."""

    name: ClassVar[str] = "sac_her"
    tasks: ClassVar[tuple[str, ...]] = ("reach", "push")
    task_envs: ClassVar[dict[str, str]] = {
        "reach": "hybrid_nav/ReachEE-v0",
        "push": "hybrid_nav/Push-v1",
    }
    """The thesis's Reach (absolute ee target + IK, 50 steps) is its own env id, so the joint-
    delta ``hybrid_nav/Reach-v0`` of the other learners stays as it is. Push trains on
    ``Push-v1`` (delta finger actions, the marker age in the state: see
    :class:`~hybrid_nav.tasks.ee_target.PushConfig`); the thesis's ``Push-v0`` (absolute
    targets, 26-d) is the env of the checkpoints before 2026-12-13 (a 26-d checkpoint on
    ``Push-v1`` is a CheckpointError, not a silent mismatch)."""
    Config: ClassVar[type] = SacHerConfig

    @classmethod
    def task_env_for_checkpoint(cls, task: str, obs_layout: list[str]) -> str | None:
        """The env id a checkpoint of ``task`` runs on: ``Push-v0`` for a push policy trained
        on the thesis's 26-d state (before ``Push-v1``), else :attr:`task_envs`'s."""
        if task == "push" and obs_layout and "observation[26]" not in obs_layout:
            return "hybrid_nav/Push-v0"
        return cls.task_envs.get(task)

    @classmethod
    def default_config(cls, task: str) -> SacHerConfig:
        """Reach: 100 episodes (5k steps). Push (``Push-v1``, delta finger actions): 3600
        episodes (180k steps, the shipped file: about 2.1 h on one core, the issue's 2-hour
        budget; its buffer kept at every checkpoint, so a run stopped at episode 2000 and
        resumed with ``--resume --episodes 3600``, as the shipped one was, ends bit for bit as
        one straight run), and
        ``target_entropy`` -3 (= -dim(A), the SAC default) instead of Reach's -9. [D] Why -3:
        with delta actions the policy's own noise is its exploration of small finger moves; at
        -9 (tuned for Reach's absolute targets) it is about 0.012 action units, 0.2 mm a step,
        at -3 about 1.3 mm. Far from converged (panda-gym's push takes about 1M steps)."""
        if task == "push":
            return SacHerConfig(
                episodes=3600, eval_every=100, eval_episodes=20, target_entropy=-3.0
            )
        return SacHerConfig()

    def __init__(
        self, config: SacHerConfig, obs_layout: list[str], rng: np.random.Generator
    ) -> None:
        super().__init__(config, obs_layout, rng)
        self.n_obs = sum(1 for n in obs_layout if n.startswith("observation["))
        self.n_goal = sum(1 for n in obs_layout if n.startswith("desired_goal["))
        self.n_act = 3
        cfg = config
        n_in = self.n_obs + self.n_goal
        with torch.random.fork_rng():  # initial weights from the run's seed, no global state
            torch.manual_seed(int(rng.integers(2**31)))
            self.actor = Actor(n_in, self.n_act, cfg)
            self.q1 = mlp(n_in + self.n_act, 1, cfg.hidden)
            self.q2 = mlp(n_in + self.n_act, 1, cfg.hidden)
            self.v = mlp(n_in, 1, cfg.hidden)
            self.v_targ = mlp(n_in, 1, cfg.hidden)
        self.gen = torch.Generator().manual_seed(int(rng.integers(2**31)))
        self.v_targ.load_state_dict(self.v.state_dict())
        self.log_alpha = torch.tensor([math.log(cfg.alpha0)], requires_grad=True)
        self.target_entropy = (
            -float(self.n_act) if cfg.target_entropy is None else float(cfg.target_entropy)
        )
        self.opt_actor = torch.optim.Adam(self.actor.parameters(), lr=cfg.lr)
        self.opt_q = torch.optim.Adam([*self.q1.parameters(), *self.q2.parameters()], lr=cfg.lr)
        self.opt_v = torch.optim.Adam(self.v.parameters(), lr=cfg.lr)
        self.opt_alpha = torch.optim.Adam([self.log_alpha], lr=cfg.lr)
        self.norm = Normaliser(n_in, cfg.obs_clip)
        self.buffer = ReplayBuffer(cfg.buffer_size, self.n_obs, self.n_goal, self.n_act)
        self.env_steps = 0
        self.updates = 0

    # -- acting
    def _input(self, obs: np.ndarray, goal: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(self.norm(np.concatenate([obs, goal], axis=-1)))

    # a goal-conditioned learner acts on the dict observation (HER), not Learner.act's array
    def act(self, obs: dict[str, np.ndarray], explore: bool = True) -> np.ndarray:  # type: ignore[override]
        """Explore: uniform random before ``learning_starts``, then a ~ pi(.|s, g); greedy:
        ``tanh(mu(s, g))``."""
        if explore and self.env_steps < self.config.learning_starts:
            return self.rng.uniform(-1.0, 1.0, self.n_act).astype(np.float32)
        x = self._input(obs["observation"], obs["desired_goal"])[None]
        with torch.no_grad():
            if explore:
                a, _ = self.actor.sample(x, self.gen)
            else:
                a = torch.tanh(self.actor(x)[0])
        return a[0].numpy().astype(np.float32)

    # -- one episode: collect, relabel (Tab. 3), update (Tab. 4)
    def run_episode(
        self, env: Any, seed: int, explore: bool = True, learn: bool = True
    ) -> EpisodeStats:
        """Collect one episode (:meth:`_rollout`) and, when ``learn``, add it to the buffer
        and update (:meth:`learn_from`): the parts the parallel trainer runs apart."""
        stats, ep = self._rollout(env, seed, explore)
        if learn:
            stats.logs.update(self.learn_from(ep, stats, env))
        else:
            stats.logs.pop("final_distance", None)
        return stats

    def _rollout(
        self, env: Any, seed: int, explore: bool
    ) -> tuple[EpisodeStats, dict[str, np.ndarray]]:
        """One episode acting with :meth:`act`: its stats and its arrays (``obs``, ``ag``:
        T + 1 rows; ``act``, ``rew``, ``done``: T; ``goal``)."""
        ep: dict[str, list] = {"obs": [], "ag": [], "act": [], "rew": [], "done": []}
        goal: list[np.ndarray] = []

        def on_reset(obs: dict[str, np.ndarray], _info: dict[str, Any]) -> None:
            ep["obs"].append(obs["observation"])
            ep["ag"].append(obs["achieved_goal"])
            goal.append(obs["desired_goal"])

        def on_step(step: Step) -> None:
            for k, v in (
                ("obs", step.next_obs["observation"]),
                ("ag", step.next_obs["achieved_goal"]),
                ("act", step.action),
                ("rew", step.reward),
                ("done", float(step.terminated)),
            ):
                ep[k].append(v)

        episode = rollout_episode(
            lambda obs: self.act(obs, explore=explore),
            env,
            seed,
            on_reset=on_reset,
            on_step=on_step,
        )
        info = episode.info
        logs: dict[str, float] = {}
        if "distance" in info:
            logs["final_distance"] = float(info["distance"])
        if "pose_error" in info and np.isfinite(info["pose_error"]):
            logs["pose_error"] = float(info["pose_error"])
        arr = {k: np.asarray(v, np.float32) for k, v in ep.items()}
        arr["goal"] = np.asarray(goal[0], np.float32)
        return EpisodeStats(episode.steps, episode.ret, episode.success, logs), arr

    def learn_from(
        self, data: dict[str, np.ndarray], stats: EpisodeStats, env: Any
    ) -> dict[str, float]:
        """Relabel a collected episode (Tab. 3, with ``env.compute_reward``), add it to the
        buffer and the normaliser, then make ``updates_per_episode`` updates (Tab. 4) once
        ``learning_starts`` steps are in. Returns the last update's losses and alpha."""
        self.env_steps += stats.steps
        batch = relabel_episode(
            data, env.compute_reward, self.config.her_k, self.config.her_strategy, self.rng
        )
        self.buffer.add(batch)
        self.norm.update(np.concatenate([batch["obs"], batch["goal"]], axis=1))
        logs: dict[str, float] = {}
        if self.env_steps >= self.config.learning_starts:
            for _ in range(self.config.updates_per_episode):
                logs = self.update()
        logs["alpha"] = float(self.log_alpha.detach().exp())
        return logs

    # -- collecting apart from learning (hybrid_nav.neural.parallel)
    def acting_state(self) -> dict[str, np.ndarray]:
        """The actor, the normaliser and the step counter (random actions before
        ``learning_starts``)."""
        w = {f"actor.{k}": t.detach().numpy().copy() for k, t in self.actor.state_dict().items()}
        w["norm.stats"] = np.concatenate([[self.norm.count], self.norm.sum, self.norm.sumsq])
        w["counters"] = np.array([self.env_steps, self.updates], np.int64)
        return w

    def load_acting_state(self, state: dict[str, np.ndarray]) -> None:
        self.load_state_dict(state)

    def collect_episode(
        self, env: Any, seed: int, explore_seed: int
    ) -> tuple[EpisodeStats, dict[str, np.ndarray]]:
        """One exploring episode, no learning; the uniform actions before ``learning_starts``
        and the policy's noise come from generators seeded by ``explore_seed``."""
        self.rng = np.random.default_rng(explore_seed)
        self.gen = torch.Generator().manual_seed(int(explore_seed))
        return self._rollout(env, seed, explore=True)

    @classmethod
    def parallel_refusal(cls, config: Any) -> str | None:
        """Why this config cannot be trained with collectors (None: it can)."""
        return None

    def observe(self, t: Transition) -> dict[str, float]:
        raise NotImplementedError("sac_her learns from whole episodes (run_episode)")

    def update(self, batch: dict[str, np.ndarray] | None = None) -> dict[str, float]:
        """One pass of Tab. 4 steps 12-17 on a mini-batch B from the buffer."""
        cfg = self.config
        b = batch if batch is not None else self.buffer.sample(self.rng, cfg.batch_size)
        x = self._input(b["obs"], b["goal"])
        x2 = self._input(b["next_obs"], b["goal"])
        a = torch.as_tensor(b["act"])
        r = torch.as_tensor(b["rew"]).reshape(-1)
        d = torch.as_tensor(b["done"]).reshape(-1)
        alpha = self.log_alpha.exp().detach()
        # y_q = r + gamma (1 - d) V_targ(s')  (38)
        with torch.no_grad():
            y_q = q_target(r, d, self.v_targ(x2).reshape(-1), cfg.gamma, cfg.clip_target)
        xa = torch.cat([x, a], -1)
        q_loss = F.mse_loss(self.q1(xa).reshape(-1), y_q) + F.mse_loss(self.q2(xa).reshape(-1), y_q)
        self.opt_q.zero_grad()
        q_loss.backward()
        self.opt_q.step()
        # a~ ~ pi(.|s) fresh; y_v = min_i Q_i(s, a~) - alpha log pi(a~|s)  (41)
        a_new, logp = self.actor.sample(x, self.gen)
        xa_new = torch.cat([x, a_new], -1)
        q1_new, q2_new = self.q1(xa_new).reshape(-1), self.q2(xa_new).reshape(-1)
        q_new = torch.min(q1_new, q2_new)
        y_v = v_target(q1_new, q2_new, logp, alpha).detach()
        v_loss = F.mse_loss(self.v(x).reshape(-1), y_v)
        self.opt_v.zero_grad()
        v_loss.backward()
        self.opt_v.step()
        # J(alpha) = E[-alpha log pi - alpha H_bar]  (44)
        if cfg.autotune:
            alpha_loss = -(self.log_alpha.exp() * (logp.detach() + self.target_entropy)).mean()
            self.opt_alpha.zero_grad()
            alpha_loss.backward()
            self.opt_alpha.step()
        # maximise min_i Q_i(s, a~) - alpha log pi (43): descend its negative
        pi_loss = (alpha * logp - q_new).mean()
        self.opt_actor.zero_grad()
        pi_loss.backward()
        self.opt_actor.step()
        # psi_targ <- rho psi_targ + (1 - rho) psi  (39)
        with torch.no_grad():
            for pt, p in zip(self.v_targ.parameters(), self.v.parameters(), strict=True):
                pt.mul_(cfg.polyak).add_((1 - cfg.polyak) * p)
        self.updates += 1
        return {
            "q_loss": q_loss.item(),
            "v_loss": v_loss.item(),
            "pi_loss": pi_loss.item(),
            "entropy": -logp.mean().item(),
        }

    # -- checkpoints
    def _modules(self) -> dict[str, nn.Module]:
        return {
            "actor": self.actor,
            "q1": self.q1,
            "q2": self.q2,
            "v": self.v,
            "v_targ": self.v_targ,
        }

    def _optims(self) -> dict[str, torch.optim.Optimizer]:
        return {
            "opt_actor": self.opt_actor,
            "opt_q": self.opt_q,
            "opt_v": self.opt_v,
            "opt_alpha": self.opt_alpha,
        }

    def state_dict(self) -> dict[str, np.ndarray]:
        w: dict[str, np.ndarray] = {}
        for name, m in self._modules().items():
            for k, t in m.state_dict().items():
                w[f"{name}.{k}"] = t.detach().numpy().copy()
        w["log_alpha"] = self.log_alpha.detach().numpy().copy()
        w["norm.stats"] = np.concatenate([[self.norm.count], self.norm.sum, self.norm.sumsq])
        for name, opt in self._optims().items():
            for i, st in opt.state_dict()["state"].items():
                for k, t in st.items():
                    w[f"{name}.{i}.{k}"] = np.asarray(t.detach().numpy()).copy()
        w["torch_gen"] = self.gen.get_state().numpy().copy()
        w["counters"] = np.array([self.env_steps, self.updates], np.int64)
        if self.buffer.size <= self.config.checkpoint_buffer_max:
            for k in ReplayBuffer.FIELDS:
                w[f"buffer.{k}"] = self.buffer.data[k][: self.buffer.size].copy()
            w["buffer.ptr"] = np.array([self.buffer.ptr], np.int64)
        return w

    def load_state_dict(self, weights: dict[str, np.ndarray]) -> None:
        """Full checkpoints restore everything; exported ones (actor + normaliser) suffice to
        act greedily."""
        for name, m in self._modules().items():
            sd = {
                k[len(name) + 1 :]: torch.as_tensor(v)
                for k, v in weights.items()
                if k.startswith(name + ".")
            }
            if sd:
                m.load_state_dict(sd)
        if "norm.stats" in weights:
            s, n = weights["norm.stats"], self.norm.n
            self.norm.count, self.norm.sum, self.norm.sumsq = float(s[0]), s[1 : 1 + n], s[1 + n :]
        if "log_alpha" in weights:
            with torch.no_grad():
                self.log_alpha.copy_(torch.as_tensor(weights["log_alpha"]))
        for name, opt in self._optims().items():
            osd = opt.state_dict()
            state: dict[int, dict[str, torch.Tensor]] = {}
            for k, v in weights.items():
                if k.startswith(name + "."):
                    _, i, key = k.split(".", 2)
                    state.setdefault(int(i), {})[key] = torch.as_tensor(v)
            if state:
                osd["state"] = state
                opt.load_state_dict(osd)
        if "torch_gen" in weights:
            self.gen.set_state(torch.as_tensor(weights["torch_gen"], dtype=torch.uint8))
        if "counters" in weights:
            self.env_steps, self.updates = (int(v) for v in weights["counters"])
        if "buffer.obs" in weights:
            self.buffer = ReplayBuffer(self.config.buffer_size, self.n_obs, self.n_goal, self.n_act)
            self.buffer.add({k: weights[f"buffer.{k}"] for k in ReplayBuffer.FIELDS})
            self.buffer.ptr = int(weights["buffer.ptr"][0])
        elif "opt_q.0.step" in weights:
            print(
                "sac_her: the checkpoint holds no replay buffer (over checkpoint_buffer_max); "
                "resuming with an empty one",
                file=sys.stderr,
            )


def export_policy(src: str, dst: str) -> dict[str, Any]:
    """Copy a training checkpoint keeping only the actor and the normaliser (what ``act``
    needs): the shipped checkpoints. Returns the checkpoint's metrics."""
    from hybrid_nav.neural.checkpoint import Checkpoint, load_checkpoint, save_checkpoint

    ck = load_checkpoint(src, learner=SacHer.name)
    keep = {
        k: v
        for k, v in ck.weights.items()
        if k.startswith("actor.") or k in ("norm.stats", "log_alpha")
    }
    save_checkpoint(
        dst,
        Checkpoint(
            learner=ck.learner,
            phase=ck.phase,
            weights=keep,
            obs_layout=ck.obs_layout,
            config=ck.config,
            seed=ck.seed,
            metrics=ck.metrics,
            extra={"exported_from": str(src)},
        ),
    )
    return ck.metrics


if __name__ == "__main__":  # python -m hybrid_nav.neural.sac_her export RUN/checkpoint.npz OUT
    if len(sys.argv) != 4 or sys.argv[1] != "export":
        print("usage: python -m hybrid_nav.neural.sac_her export SRC.npz DST.npz", file=sys.stderr)
        sys.exit(2)
    print(json.dumps(export_policy(sys.argv[2], sys.argv[3]), indent=1))
