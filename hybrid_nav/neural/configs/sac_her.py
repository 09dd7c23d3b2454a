"""The config of :class:`hybrid_nav.neural.sac_her.SacHer`; torch-free,
so listings need no torch.

Defaults reproduce the shipped checkpoint; ``[S]``, ``[U]`` and ``[D]`` mark what the seed
specifies, leaves open, and what was decided here.
"""

from __future__ import annotations

from pydantic import Field

from hybrid_nav.config import Config


class SacHerConfig(Config):
    """Appendix B hyper-parameters ([S]) and every choice the seed leaves open ([U] -> [D])."""

    # --- Appendix B [S]
    lr: float = Field(
        1e-3,
        description="Adam learning rate of every network (and of log alpha, [U] -> [D] the same).",
    )
    gamma: float = Field(0.99, description="[S] Discount factor.")
    buffer_size: int = Field(1_000_000, description="[S] Replay buffer capacity (transitions).")
    hidden: int = Field(
        256, description="2 hidden layers of this many ReLU units in every network."
    )
    batch_size: int = Field(256, description="[S] Mini-batch size of every update.")
    polyak: float = Field(0.995, description="rho of eq. (39).")
    # --- G.1 policy [U] -> [D]
    log_std_min: float = Field(
        -20.0, description="[U] -> [D] Lower clamp of the policy's log standard deviation."
    )
    log_std_max: float = Field(
        2.0, description="[U] -> [D] Upper clamp of the policy's log standard deviation."
    )
    # --- G.2 temperature [U] -> [D]
    # [U]; the spec's [D] 1.0 spends the first thousands of updates of a 20k-step budget on entropy,
    # and the entropy target below needs alpha far under 0.05 anyway, so 0.01.
    alpha0: float = Field(0.01, description="Initial alpha; log alpha is the optimised variable.")
    # [D] -3 dim(A) = -9: the tolerance is 5 mm in a 0.35 m action box, and at -dim(A) the policy's
    # own noise (about 1.6 cm per axis) moves the arm off a reached goal at the next step, so the
    # critic (which values states under the stochastic policy, eq. 41) learns that being at the
    # goal is worth little and Q stays flat in the action.
    target_entropy: float | None = Field(
        -9.0, description="H_bar ([U] in the seed); None means the usual -dim(A) (= -3)."
    )
    autotune: bool = Field(
        True,
        description="[U] -> [D] Optimise log alpha towards ``target_entropy`` (false: alpha stays "
        "``alpha0``).",
    )
    # --- G.3 HER [S] k = 4; strategy [U] -> [D] 'future'
    her_k: int = Field(4, description="[S] Relabelled goals per stored transition.")
    her_strategy: str = Field(
        "future",
        description="'future': each relabelled goal is the achieved goal of a random later step of "
        "the same episode (Andrychowicz et al. 2017); 'segments': the thesis's "
        "reading, the achieved goals at the ends of four random segments of the "
        "episode.",
    )
    # --- update schedule [U] -> [D]
    updates_per_episode: int = Field(
        50,
        description="Mini-batch updates after each 50-step episode (ratio 1 update per environment "
        "step).",
    )
    learning_starts: int = Field(
        1000,
        description="Environment steps of uniform random actions before the policy acts and "
        "learning starts.",
    )
    clip_target: bool = Field(
        True,
        description="Clip the Q target to [-1 / (1 - gamma), 0], the range of a -1/0 reward (as "
        "HER's baselines do).",
    )
    obs_clip: float = Field(
        5.0,
        description="The running mean/std input normaliser clips standardised inputs to +- this.",
    )
    # --- trainer fields
    episodes: int = Field(
        100,
        description="Training episodes: 100 x 50 = 5k environment steps (the issue's Reach budget "
        "is <= 20k).",
    )
    eval_every: int = Field(50, description="Training episodes between held-out evaluations.")
    eval_episodes: int = Field(20, description="Episodes per held-out evaluation.")
    # [D] = ``buffer_size``, so a run checkpoint always holds its buffer: every env step stores 1 +
    # ``her_k`` = 5 transitions (the default push run's 60k steps: 300k), about 34 bytes each
    # compressed. Shipped checkpoints are exported without it (:func:`export_policy`).
    checkpoint_buffer_max: int = Field(
        1_000_000,
        description="Save the replay buffer in the checkpoint while it holds at most this many "
        "transitions (exact resume); beyond, resume restarts with an empty buffer and "
        "says so on stderr.",
    )
