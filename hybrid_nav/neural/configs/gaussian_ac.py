"""The config of :class:`hybrid_nav.neural.gaussian_ac.GaussianActorCritic`; torch-free,
so listings need no torch.

Defaults reproduce the shipped checkpoint; ``[S]``, ``[U]`` and ``[D]`` mark what the seed
specifies, leaves open, and what was decided here.
"""

from __future__ import annotations

from pydantic import Field

from hybrid_nav.config import Config


class GaussianACConfig(Config):
    """Defaults reproduce ``checkpoints/gaussian_ac_pointmass.npz``. [S] = the seed says it,
    [U] = the seed leaves it open, [D] = our choice for it."""

    episodes: int = Field(
        400,
        description='Training episodes (of <= 1800 steps each) [U]: "episodes vary based on the '
        'session".',
    )
    eval_every: int = Field(
        50, description="Episodes between held-out greedy evaluations (trainer)."
    )
    eval_episodes: int = Field(20, description="Held-out uniform spawns per evaluation (trainer).")
    gamma: float = Field(0.99, description="Discount [S] (§4.2 step 4).")
    # Three fully connected layers [S].
    hidden: int = Field(64, description="Width of both hidden layers [U]; [D] 64 (spec E.3).")
    actor_lr: float = Field(3e-4, description="Adam step alpha of the actor [U]; [D].")
    critic_lr: float = Field(
        3e-3,
        description="Adam step beta of the critic [U]; [D] (the critic learns faster than the "
        "actor).",
    )
    lr_decay_episodes: int = Field(
        400,
        description="Both step sizes fall linearly to ``lr_final`` x their start over this many "
        "episodes, then stay (0: constant) [D].",
    )
    lr_final: float = Field(0.1, description="The step sizes' final fraction when decaying [D].")
    # Adam rescales every gradient to the step size, so while the mass sits stuck for hundreds of
    # steps (TD errors ~1e-3) the default 1e-8 keeps taking full steps on near-identical states; a
    # larger epsilon lets steps shrink with the TD error, as Fig. 3's plain delta-scaled updates do.
    adam_eps: float = Field(1e-2, description="Adam's epsilon [D].")
    sigma_min: float = Field(0.3, description="Smallest exploration std [U]; [D].")
    sigma_max: float = Field(
        1.0,
        description="Largest exploration std [U]; [D] sigma = sigma_min + (sigma_max - sigma_min) "
        "* sigmoid(z): with one-step updates and a critic that starts pessimistic, "
        "negative TD errors would otherwise inflate sigma without bound.",
    )
    sigma_init: float = Field(
        0.5,
        description="Initial sigma (the bias of the sigma head) [U]; [D] broad first exploration.",
    )
    # The task clips the force to [-1, 1]; a mean that drifts beyond it gives saturated actions
    # whose TD errors no longer depend on the sample, and the policy stayed parked in a corner
    # (seen: mu = (3, -7) at (1, -1)). The penalty keeps the mean inside the force box.
    mean_bound_coef: float = Field(
        1.0,
        description="Weight of a penalty coef * sum(max(|mu| - 1, 0)^2) added to the actor loss "
        "[D].",
    )
    # The reward itself (distance, time and goal terms) is the task's, weights in
    # :class:`hybrid_nav.tasks.pointmass.PointMassConfig`: -0.1 x distance - 0.1 per step, +10 at
    # the goal; scaled, values stay within about [-2, 1].
    reward_scale: float = Field(
        0.1, description="The learner's reward normalisation: delta uses reward_scale * R [D]."
    )
    obs_offset: tuple[float, float, float, float] = Field(
        (0.8, 0.0, 0.0, 0.0),
        description="[D] Subtracted from the observation (x, y, vx, vy) before the networks.",
    )
    obs_scale: tuple[float, float, float, float] = Field(
        (1.0, 1.0, 1.0, 1.0),
        description="The network inputs are (obs - obs_offset) / obs_scale, obs = (x, y, vx, vy) "
        '[D]: centred on the goal (input normalisation; the goal is fixed), so "push '
        "towards -x beyond the goal\" is one tanh unit's sign: a greedy mass that "
        "overshot would sit at the right wall pushing +x.",
    )
