"""The config of :class:`hybrid_nav.neural.sarsa.SarsaDocking`; torch-free,
so listings need no torch.

Defaults reproduce the shipped checkpoint; ``[S]``, ``[U]`` and ``[D]`` mark what the seed
specifies, leaves open, and what was decided here.
"""

from __future__ import annotations

from pydantic import Field

from hybrid_nav.config import Config


class SarsaConfig(Config):
    """SARSA docking; defaults are the shipped checkpoint's. [U] = the seed leaves it open,
    [D] = our choice (docs/learning-spec.md section C)."""

    # [D]
    episodes: int = Field(
        300,
        description="Training episodes of the default ``hybrid-nav train sarsa --task dock`` "
        "(after the teacher trials).",
    )
    eval_every: int = Field(25, description="Training episodes between held-out evaluations.")
    eval_episodes: int = Field(20, description="Episodes per held-out evaluation.")
    # One run's last weights are a lottery (the evaluations swing 0.45-1.0 between marks), the best
    # evaluated ones much less so. False: the last weights.
    keep_best: bool = Field(
        True,
        description="[D] Model selection on a validation set: the run's exported weights ``W`` "
        "(the checkpoint the tree and the bench act with) are those of its best "
        "held-out evaluation (the trainer's, every ``eval_every`` episodes on "
        "``eval_episodes`` seeds disjoint from training and from the bench's seeds; "
        "acting as the tree acts, with the acting fields), ties going to the later "
        "one; the last weights are kept beside them (``W_train``) for ``--resume``.",
    )
    supervised: bool = Field(
        True,
        description="Teacher trials off-line + updates towards actions into known states (C.6).",
    )
    gaussian: bool = Field(False, description="Gaussian state activation instead of one-hot (C.6).")
    # [D]
    gamma: float = Field(
        0.95,
        description="[U] Discount of (5), per learning step (a state transition, see "
        "``max_hold``).",
    )
    max_hold: int = Field(
        10,
        description="[D] A learning step (C.2: sense S, perform A, sense S') lasts until the "
        "active state changes, or this many 10 Hz control steps: with states that span "
        "several centimetres, a per-control-step update would value every action that "
        "stays in the state alike.",
    )
    min_hold: int = Field(
        2,
        description="[D] ...and at least this many control steps: a state read at a bin boundary "
        "flickers with the rays' noise, and deciding anew on every flicker lets the "
        "robot dither there.",
    )
    # [D]
    lr: float = Field(0.2, description="[U] epsilon of (6), the learning rate.")
    # [D]
    beta: float = Field(
        30.0,
        description="[U] Soft-max inverse temperature on h (Q lies in [-1, 1]) at the first "
        "episode.",
    )
    beta_final: float = Field(
        100.0,
        description="[D] Temperature schedule: beta rises linearly to this over ``beta_episodes`` "
        "training episodes (explore broadly first, then exploit what was learned).",
    )
    beta_episodes: int = Field(
        200,
        description="[D] Training episodes over which beta rises linearly from ``beta`` to "
        "``beta_final``.",
    )
    greedy: bool = Field(
        False,
        description="[D] Acting without exploration (held-out evaluation, the tree): soft-max at "
        "``beta_final`` (the seed's selection; it breaks the loops a winner-takes-all "
        "choice can fall into between two aliased states), or winner-takes-all when "
        "true.",
    )
    # Two neighbouring states whose best actions lead into each other (a turn left in one, a turn
    # right in the other) trap a near-greedy soft-max until the time-out; a state decided in again
    # and again is the robot's own sign of such a loop, and a warmer soft-max there tries the other
    # actions. 0 = off.
    revisit_free: int = Field(
        3,
        description="[D] Temperature schedule while acting without exploration: the first "
        "``revisit_free`` decisions in a state in an episode use ``beta_final``; each "
        "further decision in that state multiplies beta by ``revisit_decay``.",
    )
    revisit_decay: float = Field(
        0.7,
        description="[D] Factor on beta per decision in a state beyond ``revisit_free`` (acting "
        "without exploration).",
    )
    # [D] 0: an untried action is worth nothing.
    w_init: float = Field(0.0, description="[U] Initial weights W (every entry).")
    known_threshold: float = Field(
        0.5,
        description='[D] theta_K: a state with max_a Q(s, a) above this is "known to lead to the '
        'goal" (C.6).',
    )
    teacher_trials: int = Field(
        250,
        description="[U] Teacher trials of the scripted dock replayed off-line (supervised "
        "variant).",
    )
    teacher_noise: float = Field(
        0.2,
        description="[D] At each decision the teacher performs a random action with this "
        "probability, so its trials also show the way back from states a perfect "
        "teacher never visits.",
    )
    replay_sweeps: int = Field(
        5, description="[D] Off-line sweeps over the teacher trials (each trial last step first)."
    )
    replay_own: int = Field(
        2,
        description="[D] At the end of each episode the learning steps of the last "
        "``replay_memory`` episodes are replayed off-line, last step first, this many "
        "times (as the teacher trials are): the goal reward reaches the start of the "
        "trajectory in one episode instead of one state per episode. 0 = one-step "
        "SARSA only.",
    )
    replay_memory: int = Field(
        20,
        description="[D] Episodes (the learner's own) kept for the off-line replay (1 = this "
        "episode only).",
    )
    replay_next: str = Field(
        "greedy",
        description="[D] a' of (5) in the off-line replay: ``performed`` (the action recorded "
        "next, as online) or ``greedy`` (the action the current network would select "
        "in s', winner-takes-all: the replay then values the greedy policy the robot "
        "runs after training).",
    )
    sigma_bins: float = Field(1.0, description="[D] Gaussian activation width, in bins (C.6).")
    # With s normalised to sum 1 over about 16 neighbours, the plain ``lr`` would move Q 45 times
    # less (epsilon is [U] in the seed); a fixed larger epsilon would overshoot at the grid's edges,
    # where s has fewer neighbours.
    gaussian_lr_scaled: bool = Field(
        True,
        description="[D] With Gaussian activation, epsilon of (6) is ``lr / sum_l s_l^2`` for the "
        "active s: an update then moves Q(s, a) by ``lr * delta``, as a one-hot update "
        "does (where the sum is 1).",
    )
    # [D]
    gap_edges: list[float] = Field(
        default_factory=lambda: [0.02, 0.05, 0.1, 0.18, 0.3, 0.42, 0.56, 0.72, 0.9],
        description="[U] Gap bin edges (m), fine near the face and widening with the gap (12-18 cm "
        "bins from 30 cm to the staging area's 90 cm: a single bin beyond 50 cm "
        "aliased every far pose); bin 0 is the bumper touching, so 11 gap bins.",
    )
    # [D]
    normal_edges_deg: list[float] = Field(
        default_factory=lambda: [
            -45.0,
            -30.0,
            -18.0,
            -10.0,
            -5.0,
            -2.0,
            2.0,
            5.0,
            10.0,
            18.0,
            30.0,
            45.0,
        ],
        description="[U] Face-normal direction bin edges (degrees, 0 = square on): 4 degrees wide "
        "at square (the docked tolerance is 5), widening to 12-15 beyond 18 degrees, "
        "and a bin each side beyond 45 (13 bins).",
    )
    # Such readings get states of their own (below) instead of aliasing with "far, square, in line".
    lost_gap: float = Field(
        1.5,
        description="[D] A gap reading at or beyond this is the dock observation's \"no face "
        "found\" value (the range sensor's maximum, 2 m; a found face is never that "
        "far in Phase III): the face is lost, and normal and offset read 0.",
    )
    lost_bearing_edges_deg: list[float] = Field(
        default_factory=lambda: [-25.0, -10.0, -3.0, 3.0, 10.0, 25.0],
        description="[D] Face lost: the landmark's bearing (forward camera first, else omni) in "
        'these bins, plus one state for "landmark not seen either" (8 lost states).',
    )
    # [D]
    offset_edges: list[float] = Field(
        default_factory=lambda: [-0.3, -0.2, -0.1, -0.05, -0.02, 0.02, 0.05, 0.1, 0.2, 0.3],
        description="[U] Landmark lateral offset bin edges (m, left positive): 4 cm wide in line "
        "(the docked tolerance is 4 cm either side), a bin each side beyond 30 cm (the "
        "staging area's lateral 25 cm plus its heading); one more value: not seen.",
    )
    hysteresis_gap: float = Field(
        0.005,
        description="[D] Hysteresis of the state discretisation while acting without exploration "
        "(held-out evaluation, the tree): a state variable leaves its bin only when "
        "the reading passes the bin's edge by this margin (m, face gap; the gap reads "
        "with about 2 mm noise)...",
    )
    hysteresis_normal_deg: float = Field(
        0.5,
        description="[D] ...face-normal direction (degrees; about 0.4 degrees noise; 1 degree let "
        "the robot dock up to 3 degrees out of square)...",
    )
    # Without it the reading of a robot standing still flickers across a bin edge, and a robot 2-4
    # cm out of line loops forward and backward in front of the face, the two bins it alternates
    # between valuing opposite actions. Learning (exploring: training, ``learning: true`` in the
    # tree) reads the bins without hysteresis: the seed's MDP (C.2) has the next state independent
    # of the history, and a state that depends on the readings before breaks that. 0 = none.
    hysteresis_offset: float = Field(
        0.01, description="[D] ...and landmark offset (m; about 7 mm noise at the face)."
    )
    # [D]
    speed: float = Field(
        0.1,
        description="[U] Forward/backward speed (m/s) of the actions: 1 cm a 10 Hz step near the "
        "table.",
    )
    far_speed: float = Field(
        0.25,
        description="[D] The same actions' speed while the gap exceeds ``far_gap`` (a coarser "
        "increment far from the table, where the state bins are coarse too).",
    )
    far_gap: float = Field(
        0.18, description="[D] Gap (m) beyond which the far-range speed and turn rate apply."
    )
    # [D]
    turn_rate: float = Field(
        0.2,
        description="[U] Turn rate (rad/s) of the turning actions near the table: 1.1 degrees a "
        "step, so ``min_hold`` steps stay inside the 4-degree square bin.",
    )
    far_turn_rate: float = Field(
        0.4, description="[D] The turning actions' rate while the gap exceeds ``far_gap``."
    )
    arc_turn_rate: float = Field(
        0.3,
        description="[D] Turn rate of the two arcs (driven at the forward speed), with ``lateral = "
        '"arc"``.',
    )
    # ``sidestep``: Navarro-Guerrero's humanoid side-stepped; the differential base performs a side-
    # step as one fixed manoeuvre (two backward arcs of opposite curvature, then straight forward:
    # about 4 cm sideways, gap and heading unchanged), so the offset can be corrected at the face
    # without backing off far. ``arc``: forward arcs left and right.
    lateral: str = Field(
        "sidestep",
        description="[D] Basic actions 4 and 5 (C.4: six basic actions; their identity is [U]).",
    )
    sidestep_speed: float = Field(
        0.15, description="[D] Side-step: speed (m/s) of its three legs..."
    )
    sidestep_turn_rate: float = Field(
        0.8, description="[D] ...turn rate (rad/s) of its two arcs..."
    )
    sidestep_arc_steps: int = Field(6, description="[D] ...control steps of each arc...")
    sidestep_forward_steps: int = Field(
        11, description="[D] ...and of the straight leg (cancels the arcs' backward travel)."
    )
