"""The config of :class:`hybrid_nav.neural.cacla.Cacla`; torch-free,
so listings need no torch.

Defaults reproduce the shipped checkpoint; ``[S]``, ``[U]`` and ``[D]`` mark what the seed
specifies, leaves open, and what was decided here.
"""

from __future__ import annotations

from pydantic import Field

from hybrid_nav.config import Config


class CaclaConfig(Config):
    """Seed 004's settings ([S]) and every choice it leaves open ([U] -> [D])."""

    # --- networks and SGD (D2.4) [S]
    hidden: int = Field(
        150,
        description="[S] Units in each of the two hidden layers of every actor and critic (D2.4).",
    )
    lr_actor: float = Field(0.01, description="[S] SGD learning rate of the actors (D2.4).")
    lr_critic: float = Field(0.01, description="[S] SGD learning rate of the critics (D2.4).")
    init_range: float = Field(
        0.05, description="[S] Initial weights are drawn from U(-init_range, init_range) (D2.4)."
    )
    # The distance reward (4.3) is shaped, so a short horizon loses little: a step closer is always
    # better, and with the distance in cm (``reward_scale`` 100) the one-step optimum is to move
    # straight onto the goal.
    gamma: float = Field(
        0.5,
        description="Discount per step [U] in the thesis; [D] 0.5 (the spec's 0.99 and 0.9 learnt "
        "nothing: docs/learners/cacla.md).",
    )
    fail_bootstrap: bool = Field(
        True,
        description="Bootstrap ``gamma V(s')`` on a failure too, as on the time-out ([U] in D2.5 "
        "-> [D]): with ``V(terminal) = 0`` and a reward that is negative on every "
        "step, touching the table would end the costs and the actor would learn to "
        "crash.",
    )
    networks: int = Field(
        1,
        description="1, 2 or 3 actor/critic pairs over the actuator subsets of Tables 5.6 / 5.9 / "
        "5.10.",
    )
    # --- replay and agents (D2.7) [S]
    buffer: bool = Field(
        True,
        description="FIFO replay + mini-batches (Table 5.3 on); false: Algorithm 1's online "
        "update.",
    )
    buffer_size: int = Field(
        10_000, description="[S] Replay buffer capacity in transitions (D2.7)."
    )
    batch_size: int = Field(
        64, description="[S] Mini-batch size sampled uniformly from the buffer (D2.7)."
    )
    updates_per_step: float = Field(
        0.5,
        description="Mini-batch updates per collected step ([D]: the thesis trains at about 100 Hz "
        "beside 20 Hz agents; on 2 shared cores one update every second step is what "
        "fits).",
    )
    # The default is 1: on 2 cores shared with other jobs a second process does not make training
    # faster.
    agents: int = Field(1, description="Collecting agents; N > 1 starts N - 1 worker processes.")
    # --- exploration (D2.6) [S] sigma0, K; [U] decay, probability -> [D]
    exploration: str = Field("gaussian", description="'gaussian' (3.13) or 'ou' (3.14).")
    sigma_deg: float = Field(
        30.0,
        description="[S] Initial exploration standard deviation (degrees of joint motion, D2.6).",
    )
    sigma_decay: float = Field(
        0.999, description="Multiply sigma by this after every training trial ([D])."
    )
    sigma_min_deg: float = Field(
        3.0, description="[D] Floor of the decaying exploration sigma (degrees)."
    )
    ou_k: float = Field(
        0.15,
        description="[S] K of the Ornstein-Uhlenbeck exploration o_t = K o_{t-1} + g_t (3.14).",
    )
    explore_prob: float = Field(
        0.5, description="Probability that an actuator explores on a step ([U] -> [D])."
    )
    # --- inputs [D]
    diff_gain: float = Field(
        10.0,
        description="Scale of the ``goal_minus_ee`` inputs (metres -> decimetres), so 1 cm moves "
        "an input by 0.1 rather than 0.01 ([D]).",
    )
    # The reach default is 100: the distance in centimetres (c1 = 1 per cm), c2 = 0.2 kept, so the
    # distance dominates the explored action's cost until the last millimetres. CACLA is invariant
    # to scaling the whole reward, not to the ratio of its terms; this is equivalent to c2 = 0.002
    # per (rad/s)^2 in metres. The grasp keeps 1.
    reward_scale: float = Field(
        1.0,
        description="Factor on the distance, failure and pain terms of each network's reward, not "
        "on the action cost ``c2 sum a^2`` ([D]; 1 = the thesis's (4.3) in metres).",
    )
    # --- joint pain (seed 000) [D]
    pain: bool = Field(
        True,
        description="[D] Feed the joint-pain inputs and punish joints at their limits (false: the "
        "ablation).",
    )
    pain_punishment: float = Field(
        0.5, description="Reward added per joint at its limit (D1.5 [D] -0.5)."
    )
    pain_limit: float = Field(
        0.8, description="[D] Pain input at or above which a joint counts as at its limit."
    )
    # --- schedule
    # The thesis ran 6,000 + 3,000 (Table 5.4/5.5); 800 + 40 is what 2 cores shared by many ran in
    # the time there was ([D]).
    pretrain_trials: int = Field(
        800, description="Physics-free FK trials before the physics trials (D2.8; 0 = none)."
    )
    pretrain_random_start: float = Field(
        0.5,
        description="Fraction of the FK trials that start from a sampled joint configuration "
        "around the start pose rather than the start pose itself ([D]: the states near "
        "every goal get visited early).",
    )
    episodes: int = Field(40, description="Physics trials (the trainer's episodes).")
    eval_every: int = Field(20, description="Training episodes between held-out evaluations.")
    eval_episodes: int = Field(10, description="Episodes per held-out evaluation.")
    goals: str = Field(
        "random",
        description="Reach only: 'random' (Table 5.5's square), 'fixed', or 'near' (the pain "
        "ablation's goal by the arm's base).",
    )
    # --- grasp only [D]
    pretrain_holding_start: float = Field(
        0.0,
        description="Grasp: fraction of the FK trials that start with the can already held in a "
        "top-down grasp (the lift gets practised from the first trials; "
        'ThesisGrasp-v0\'s ``start="holding"``).',
    )
    # Everything the arm does (towards, around and up with the can) is the networks'; the finger
    # output still learns (towards the executed, reflex, command when delta > 0). False: the finger
    # network's sign drives the gripper (Table 5.10 as it is).
    grasp_reflex: bool = Field(
        True,
        description="Grasp: the gripper is a symbolic reflex, not the finger network's output: "
        "close when the end effector (forward kinematics) is within ``reflex_xy`` / "
        "``reflex_z`` of the perceived top-down grasp point (4 cm above the perceived "
        "can's centre), and stay closed while the gripper senses a hold (fingers "
        "stopped can-wide, both motors loaded); open otherwise.",
    )
    reflex_xy: float = Field(
        0.008,
        description="[D] Grasp reflex: horizontal distance (m) to the grasp point within which the "
        "gripper closes.",
    )
    reflex_z: float = Field(
        0.012,
        description="[D] Grasp reflex: vertical distance (m) to the grasp point within which the "
        "gripper closes.",
    )
