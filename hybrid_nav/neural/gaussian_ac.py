"""Gaussian-policy one-step actor-critic on the 2-D point mass (seed 001; docs/learning-spec.md E).

Seed 001 §3-4 (after van Hasselt's lecture, the report's Fig. 3), one update per environment
step, no replay, no batches::

    a_t ~ pi_theta(.|s_t) = N(mu_theta(s_t), sigma_theta(s_t))              (1)
    delta_t = R_{t+1} + gamma v_w(s_{t+1}) - v_w(s_t)      (one-step TD error = advantage)
    w     <- w     + beta  delta_t grad_w v_w(s_t)         (TD(0); critic loss 1/2 delta^2, §3.3)
    theta <- theta + alpha delta_t grad_theta log pi_theta(a_t|s_t)
                                                           (actor loss -log pi * delta, §3.3)

with gamma = 0.99, v(goal) = 0 (the episode terminates there) and bootstrapping through the
1,800-step time limit (a truncation is not a terminal state). The TD target is held fixed
(semi-gradient TD(0): Fig. 3 differentiates only v_w(S_t)); delta is a constant in the actor
loss. Both gradients step through Adam (the seed names no optimiser [D]).

The networks are two small NumPy MLPs with the backward pass written out (:class:`MLP`) and a
flat Adam (:class:`Adam`): one-step updates of two 4-64-64 networks are all per-call overhead
in torch (docs/learners/gaussian_ac.md has the timings and the stability of the defaults).

All randomness comes from the learner's NumPy generator (initial weights, the exploration
noise ``a = mu + sigma * eps``), so a run resumed from a checkpoint (weights, Adam moments,
generator) continues exactly as one run straight through.
"""

from __future__ import annotations

import numpy as np

from hybrid_nav.errors import CheckpointError
from hybrid_nav.neural.base import Learner, Transition
from hybrid_nav.neural.configs.gaussian_ac import GaussianACConfig


# ------------------------------------------------------------------------------- networks
class MLP:
    """Three fully connected layers (seed §3.1), tanh between them, linear output.

    The parameters live in one flat vector ``theta`` (the layers are views into it), so the
    optimiser and the checkpoint see a single array. Initialised as torch's ``nn.Linear``
    (uniform in +-1/sqrt(fan_in)) from the given generator.
    """

    def __init__(self, sizes: tuple[int, int, int, int], rng: np.random.Generator) -> None:
        shapes = [(sizes[i], sizes[i + 1]) for i in range(3)]
        n = sum(a * b + b for a, b in shapes)
        self.theta = np.zeros(n)
        self.layers: list[tuple[np.ndarray, np.ndarray]] = []
        k = 0
        for fan_in, fan_out in shapes:
            w = self.theta[k : k + fan_in * fan_out].reshape(fan_in, fan_out)
            k += fan_in * fan_out
            b = self.theta[k : k + fan_out]
            k += fan_out
            bound = 1.0 / np.sqrt(fan_in)
            w[:] = rng.uniform(-bound, bound, w.shape)
            b[:] = rng.uniform(-bound, bound, b.shape)
            self.layers.append((w, b))

    def forward(self, x: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """Output for input ``x`` (one state), and the activations backward() needs."""
        (w1, b1), (w2, b2), (w3, b3) = self.layers
        h1 = np.tanh(x @ w1 + b1)
        h2 = np.tanh(h1 @ w2 + b2)
        return h2 @ w3 + b3, [x, h1, h2]

    def backward(self, acts: list[np.ndarray], g_out: np.ndarray) -> np.ndarray:
        """d loss / d theta (flat) from d loss / d output ``g_out`` (backpropagation)."""
        (_, _), (w2, _), (w3, _) = self.layers
        x, h1, h2 = acts
        g2 = (w3 @ g_out) * (1.0 - h2 * h2)  # through layer 3 and tanh
        g1 = (w2 @ g2) * (1.0 - h1 * h1)  # through layer 2 and tanh
        return np.concatenate(
            [
                np.outer(x, g1).ravel(),
                g1,
                np.outer(h1, g2).ravel(),
                g2,
                np.outer(h2, g_out).ravel(),
                g_out,
            ]
        )


class Adam:
    """Adam (Kingma & Ba 2015) on one flat parameter vector, minimising a loss."""

    def __init__(
        self, n: int, lr: float, betas: tuple[float, float] = (0.9, 0.999), eps: float = 1e-8
    ) -> None:
        self.lr, self.b1, self.b2, self.eps = lr, betas[0], betas[1], eps
        self.m, self.v, self.t = np.zeros(n), np.zeros(n), 0

    def step(self, theta: np.ndarray, grad: np.ndarray) -> None:
        self.t += 1
        self.m *= self.b1
        self.m += (1.0 - self.b1) * grad
        self.v *= self.b2
        self.v += (1.0 - self.b2) * grad * grad
        m_hat = self.m / (1.0 - self.b1**self.t)
        v_hat = self.v / (1.0 - self.b2**self.t)
        theta -= self.lr * m_hat / (np.sqrt(v_hat) + self.eps)


# ------------------------------------------------------------------------------- learner
class GaussianActorCritic(Learner):
    """Actor N(mu(s), sigma(s)) over the 2-D force and critic v(s), updated every step."""

    name = "gaussian_ac"
    tasks = ("pointmass",)
    Config = GaussianACConfig

    def __init__(
        self, config: GaussianACConfig, obs_layout: list[str], rng: np.random.Generator
    ) -> None:
        super().__init__(config, obs_layout, rng)
        c = config
        n_obs, self.n_act = len(obs_layout), 2
        self.actor = MLP((n_obs, c.hidden, c.hidden, 2 * self.n_act), rng)  # mu and sigma heads
        self.critic = MLP((n_obs, c.hidden, c.hidden, 1), rng)
        w3, b3 = self.actor.layers[2]  # small initial mean, sigma starting at sigma_init
        w3 *= 0.01
        b3[: self.n_act] = 0.0
        u = (c.sigma_init - c.sigma_min) / (c.sigma_max - c.sigma_min)
        b3[self.n_act :] = np.log(u / (1.0 - u))
        self.actor_opt = Adam(self.actor.theta.size, c.actor_lr, eps=c.adam_eps)  # alpha, Fig. 3
        self.critic_opt = Adam(self.critic.theta.size, c.critic_lr, eps=c.adam_eps)  # beta
        self.episodes_done = 0  # training episodes seen (the step-size schedule)
        self.obs_offset = np.asarray(c.obs_offset, dtype=float)
        self.obs_scale = np.asarray(c.obs_scale, dtype=float)

    # --------------------------------------------------------------------------- policy
    def _inputs(self, obs: np.ndarray) -> np.ndarray:
        return (np.asarray(obs, dtype=float) - self.obs_offset) / self.obs_scale

    def _policy(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, list]:
        """(mu, sigma) of eq. (1): mu linear (the task clips the force to its box), sigma in
        [sigma_min, sigma_max] by a sigmoid. Also the sigmoid and the activations.

        [D] The mean is not squashed by tanh: a saturated tanh mean pushing into a wall has no
        gradient left (1 - mu^2 -> 0), and the point mass stayed parked at the bar."""
        c = self.config
        out, acts = self.actor.forward(s)
        mu = out[: self.n_act]
        sig = 1.0 / (1.0 + np.exp(-out[self.n_act :]))
        return mu, c.sigma_min + (c.sigma_max - c.sigma_min) * sig, sig, acts

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Sample a_t ~ N(mu(s_t), sigma(s_t)) (eq. 1); the mean when not exploring."""
        mu, sigma, _, _ = self._policy(self._inputs(obs))
        if not explore:
            return mu
        return mu + sigma * self.rng.standard_normal(self.n_act)

    # --------------------------------------------------------------------------- learning
    def observe(self, t: Transition) -> dict[str, float]:
        """One step of Fig. 3: TD error, then the critic's and the actor's gradient steps."""
        c = self.config
        s, s2 = self._inputs(t.obs), self._inputs(t.next_obs)
        v, v_acts = self.critic.forward(s)
        v_next = 0.0 if t.terminated else float(self.critic.forward(s2)[0][0])  # v(goal) = 0
        target = c.reward_scale * t.reward + c.gamma * v_next  # TD = r + gamma V(s') (§4.2)
        delta = target - float(v[0])  # delta_t = R + gamma v(s') - v(s)

        # critic: L = 1/2 (TD - v(s))^2 (§3.3), dL/dv = -delta  ->  w += beta delta grad v
        self.critic_opt.step(self.critic.theta, self.critic.backward(v_acts, np.array([-delta])))

        # actor: L = -log pi(a|s) delta (§3.3), log pi = sum -1/2 ((a-mu)/sigma)^2 - log sigma
        mu, sigma, sig, a_acts = self._policy(s)
        a = np.asarray(t.action, dtype=float)
        z = (a - mu) / sigma
        d_mu = -delta * z / sigma  # dL/dmu
        d_sigma = -delta * (z * z - 1.0) / sigma  # dL/dsigma
        excess = np.abs(mu) - 1.0  # mean-bound penalty (config.mean_bound_coef)
        d_mu += 2.0 * c.mean_bound_coef * np.maximum(excess, 0.0) * np.sign(mu)
        g_out = np.concatenate([d_mu, d_sigma * (c.sigma_max - c.sigma_min) * sig * (1.0 - sig)])
        self.actor_opt.step(self.actor.theta, self.actor.backward(a_acts, g_out))
        return {"td_error": delta, "sigma": float(sigma.mean())}

    def end_episode(self, info: dict) -> None:
        """Count the episode and decay both step sizes (config ``lr_decay_episodes``)."""
        self.episodes_done += 1
        self._set_lr()

    def _set_lr(self) -> None:
        c = self.config
        frac = 1.0
        if c.lr_decay_episodes > 0:
            frac = max(
                c.lr_final, 1.0 - (1.0 - c.lr_final) * self.episodes_done / c.lr_decay_episodes
            )
        self.actor_opt.lr, self.critic_opt.lr = c.actor_lr * frac, c.critic_lr * frac

    # --------------------------------------------------------------------------- state
    def extra_state(self) -> dict:
        return {**super().extra_state(), "episodes_done": self.episodes_done}

    def load_extra_state(self, extra: dict) -> None:
        super().load_extra_state(extra)
        self.episodes_done = int(extra.get("episodes_done", 0))
        self._set_lr()

    def state_dict(self) -> dict[str, np.ndarray]:
        """Both networks' flat weights and Adam's moments (needed for an exact resume)."""
        out: dict[str, np.ndarray] = {}
        for tag, net, opt in (
            ("actor", self.actor, self.actor_opt),
            ("critic", self.critic, self.critic_opt),
        ):
            out[f"{tag}.theta"] = net.theta.copy()
            out[f"{tag}.adam_m"] = opt.m.copy()
            out[f"{tag}.adam_v"] = opt.v.copy()
            out[f"{tag}.adam_t"] = np.array(opt.t, dtype=np.int64)
        return out

    def load_state_dict(self, weights: dict[str, np.ndarray]) -> None:
        for tag, net, opt in (
            ("actor", self.actor, self.actor_opt),
            ("critic", self.critic, self.critic_opt),
        ):
            theta = weights.get(f"{tag}.theta")
            if theta is None or theta.shape != net.theta.shape:
                raise CheckpointError(
                    f"gaussian_ac: weights '{tag}.theta' missing or of "
                    f"another network size (expected {net.theta.shape})"
                )
            net.theta[:] = theta  # in place: the layers are views into theta
            if f"{tag}.adam_m" in weights:
                opt.m[:] = weights[f"{tag}.adam_m"]
                opt.v[:] = weights[f"{tag}.adam_v"]
                opt.t = int(np.asarray(weights[f"{tag}.adam_t"]).reshape(-1)[0])
