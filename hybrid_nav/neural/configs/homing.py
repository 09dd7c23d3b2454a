"""The config of :class:`hybrid_nav.neural.homing.HomingLearner`; torch-free,
so listings need no torch.

Defaults reproduce the shipped checkpoint; ``[S]``, ``[U]`` and ``[D]`` mark what the seed
specifies, leaves open, and what was decided here.
"""

from __future__ import annotations

from pydantic import Field

from hybrid_nav.config import Config


class HomingLearnerConfig(Config):
    """Defaults reproduce ``checkpoints/homing_homing.npz`` ([S] seed, [U] open, [D] ours)."""

    episodes: int = Field(30, description="Training episodes, Table 1 ``Max_e`` [S].")
    eval_every: int = Field(
        30, description="Episodes between the trainer's held-out greedy evaluations."
    )
    eval_episodes: int = Field(
        10, description="Testing episodes, seed §V (30 training + 10 testing) [S]."
    )
    bin_size: int = Field(
        2, description="Histogram bin size ``b`` [S] (the task's observation uses the same)."
    )
    rbf_sigma: float = Field(
        0.02,
        description="sigma-hat of eq. (1) [U]; [D] in histogram-fraction units (a bin's share of "
        "the picture).",
    )
    explore_steps: int = Field(
        500,
        description="Length of the exploratory PCA episode [D] (the seed's first episode was "
        '"long").',
    )
    # 0: the network starts untrained (no replay of the exploratory episode).
    explore_replay: int = Field(
        3,
        description="Passes of the TD(lambda) updates over the exploratory episode's recorded "
        'transitions, once the PCA layer exists [D] (the seed: updates "committed in '
        'a mixture of online and off-line fashion"; its network learnt during that '
        "first episode, ours cannot before the PCA is fitted).",
    )
    pca_variance: float = Field(
        0.99,
        description="Keep the leading components explaining this share of phi's variance [U]; [D] "
        "...",
    )
    pca_max: int = Field(
        40, description="... and at most this many (n << dim phi = 768, two strips of 384) [D]."
    )
    # With psi_upper 0.88 it sets how close to the snapshot a view must be for the goal test to
    # fire.
    nrb_kappa: float = Field(
        0.5,
        description="Width of the per-component similarity Fbar_k, in standard deviations [U] (the "
        "seed's normalisation of F is unnamed) [D].",
    )
    psi_upper: float = Field(
        0.88,
        description="Stop threshold, Table 1 [S]. (The text's 0.894 and eq. (4)'s 0.8939 / 0.8993 "
        "differ; Table 1's values are the ones used: docs/learning-spec.md "
        "F.4.)",
    )
    psi_lower: float = Field(
        0.87, description="Approach threshold, Table 1 [S] (text 0.879, eq. (4) 0.8875 / 0.8939)."
    )
    approach_reward: float = Field(
        0.01,
        description='Reward per step with psi_lower <= NRB < psi_upper [D] ("approaching" the '
        "goal).",
    )
    progress_reward: float = Field(
        5.0,
        description="Reward x (NRB_a(s') - NRB_a(s)) [D]: potential-based approach shaping from "
        "the robot's own similarity (seed: \"a reward for going towards (approaching) "
        'the goal") ...',
    )
    approach_kappa: float = Field(
        1.5,
        description="... where NRB_a is eq. (3) with this wider Fbar width [D]: the goal test's "
        "NRB is flat beyond half a metre from home, the wider one still rises all the "
        "way in.",
    )
    alpha0: float = Field(0.1, description="Initial learning rate alpha_0, Table 1 [S].")
    alpha_final: float = Field(
        0.02,
        description="alpha falls linearly from alpha0 at ``decay_start`` to this at ``episodes`` "
        "[U]; [D].",
    )
    epsilon0: float = Field(
        0.3,
        description='Initial exploration rate, Table 1 [S] (the row\'s "0.3 x EP" is the next '
        "row's; 0.3).",
    )
    epsilon_final: float = Field(
        0.0, description="epsilon falls linearly to this at ``episodes`` [U]; [D]."
    )
    decay_start: int = Field(
        9,
        description="ep_0 = 0.3 x EP = 9: the episode from which alpha and epsilon decrease, Table "
        "1 [S].",
    )
    gamma: float = Field(1.0, description="Discount, Table 1 [S].")
    lam: float = Field(0.8, description="Eligibility-trace decay lambda, Table 1 [S].")
    weight_decay: float = Field(
        0.99999,
        description='Both parameter sets are multiplied by this every update [U] ("two '
        'regularizers ... discount the old values"); [D].',
    )
    init_scale: float = Field(
        0.01,
        description='Initial actor weights theta uniform in +-init_scale ("random small values '
        'close to zero") [S].',
    )
    # All equal [D]: the greedy ranking w(i) Q_i then starts from the actor layer's small random
    # theta, not from the one motion whose w came out largest.
    w_init: tuple[float, float] = Field(
        (0.75, 0.75),
        description="Initial value-unit weights w, uniform in this range [D]: with w near 0 the "
        "gradient into the actor layer (proportional to w) vanishes, and the value "
        "unit should start as a positive mixture of the action units.",
    )
    reward_scale: float = Field(
        0.4,
        description="The learner's reward is reward_scale x (the task's reward + the approach "
        "terms) [D] ...",
    )
    # Returns then stay inside the sigmoid value unit's range (spec F.6 [!]): a time-out or a wrong
    # stop near 0.5, a quick homing near 1, so V(1 - V) (every gradient's factor) never saturates at
    # V = 0.
    terminal_value: float = Field(0.6, description="... and an episode's end is worth this [D].")
    feature_gain: float = Field(
        1.0, description="Multiplies the whitened PCA features before the actor layer [D]."
    )
    greedy_on: str = Field(
        "wq",
        description="Rank the motions by ``wq`` (w(i) Q_i, [D], see the module docstring) or ``q`` "
        "(Q_i).",
    )
    # 0 or above 1: off.
    psi_peak: float = Field(
        0.0,
        description="A second goal test, on a local NRB maximum [D] (the seed's test is NRB >= "
        "psi_upper alone): stop when a forward step *lowered* NRB from a value >= "
        "psi_peak, i.e. the robot has just driven through the place most like the "
        "snapshot on its line.",
    )
    # Every motion of the scan is a step of the episode and a TD update of the motion carried out.
    # 0 or above 1: off.
    scan_trigger: float = Field(
        0.35,
        description="The heading scan near home [D] (the seed's agent turns only when its policy "
        "says so): after a forward step that brought NRB to at least this, the robot "
        "looks round on the spot, ``scan_span`` turn motions right and left of its "
        "heading, NRB at each, and turns to the heading where NRB was largest; there "
        "it stops if that NRB >= ``scan_stop`` (goal test), else it steps forward.",
    )
    scan_stop: float = Field(
        0.5,
        description="Stop after a scan whose best NRB reaches this [D] (the floor of the "
        "calibrated threshold, ``scan_stop_quantile``).",
    )
    # 0: off, ``scan_stop`` alone (the checkpoints before this field).
    scan_stop_quantile: float = Field(
        0.99,
        description="Calibrate the scan's goal test from the robot's own exploratory walk [D]: the "
        "effective threshold is max(``scan_stop``, this quantile of NRB over the "
        "exploratory episode's pictures + ``scan_stop_margin``).",
    )
    scan_stop_margin: float = Field(0.3, description="... plus this margin [D].")
    scan_span: int = Field(
        2, description="Turn motions each side of the heading in a scan [D] (2 x 7.5 = 15 degrees)."
    )
    # With this, the greedy policy carries on turning until it picks forward; exploration is
    # untouched.
    no_reversal: bool = Field(
        True,
        description="The greedy policy never takes the turn that undoes the previous turn [D].",
    )
    # Every motion of it is a step of the episode and a TD update of the motion carried out, as the
    # near-home scan's. 0: off.
    compass_span: int = Field(
        12,
        description="The visual-compass scan [D] (beyond the seed; the rotational image difference "
        "function of insect view homing, Zeil, Hofmann & Chahl 2003): at an episode's "
        "start the robot turns ``compass_span`` motions right and then 2 "
        "``compass_span`` left (12: +-90 degrees), notes the similarity "
        "``compass_similarity`` (default mean phi) at each heading, turns back to the "
        "heading where it was largest and steps forward; then the network drives.",
    )
    compass_similarity: str = Field(
        "phi",
        description="What the compass (and its lost test) compares [D]: ``phi``, the mean of eq. "
        "(1)'s differential RBF features over all bins (the picture's similarity to "
        "the snapshot before the PCA, the same whatever the exploratory walk), or "
        "``nrb_a``, NRB_a through this run's PCA layer.",
    )
    compass_patience: int = Field(
        60,
        description="... and again whenever the compass similarity has not exceeded its best since "
        "the last compass scan for this many steps [D] (the robot is lost: it has "
        "wandered off, is pushing into an obstacle against the reflex, or spins on the "
        "spot). 0: at the episode's start only.",
    )
    # Used by the fields below (the ``home`` behaviour passes the rays ``remember_home`` kept with
    # the snapshot); without range rays (:meth:`HomingLearner.sense_ranges` None) they are off.
    range_ahead_deg: float = Field(
        10.0,
        description="The range snapshot [D] (beyond the seed, whose robot homed on vision alone): "
        "with the home picture the robot keeps its range rays at the home pose (the "
        "task's ``info['home_ranges_m']``), and compares the distance ahead, the "
        "shortest ray within this many degrees of straight ahead (at the home: 0.79 m "
        "to the table the snapshot faces, along the home's axis 0.79 m minus the "
        "distance past the home), with the snapshot's.",
    )
    # 0: off.
    range_stop_slack: float = Field(
        0.0,
        description="A second acceptance of the near-home scan [D], off by default: stop also when "
        "the best heading's NRB is >= scan_stop - this and the distance ahead there is "
        "within ``range_stop_tol`` of the snapshot's.",
    )
    range_stop_tol: float = Field(
        0.2, description="... the distance-ahead tolerance (m) of that acceptance [D]."
    )
    # 0: off.
    past_home_margin: float = Field(
        0.25,
        description="Past home [D]: when a scan (near-home or compass) ends on its best heading, "
        "i.e. facing the way the snapshot faced, with the distance ahead shorter than "
        "the snapshot's by more than this (m), the home is behind the robot: it turns "
        "round (``turn_round`` motions), drives forward back past the home (the "
        "distance ahead's shortfall + ``past_home_extra_m``, in ``step_m`` steps), "
        "turns round again and approaches anew.",
    )
    past_home_extra_m: float = Field(
        0.3, description="... how far beyond the home the back-off drives (m) [D] ..."
    )
    # Above 1: after any scan.
    past_home_near: float = Field(
        0.15,
        description="... and only after a near-home scan of this episode whose best NRB came "
        "within this of scan_stop [D] (the robot has passed close to the home; a robot "
        "lost far off facing a wall is not past home).",
    )
    past_home_max: int = Field(3, description="... at most this many back-offs an episode [D].")
    step_m: float = Field(
        0.15,
        description="The task's forward step (``HomingConfig.forward_m``), to count the back-off's "
        "steps.",
    )
    turn_round: int = Field(
        24,
        description="Turn motions that turn the robot round (180 / ``HomingConfig.turn_deg`` 7.5).",
    )
    # The stop tests are unchanged. Needs ``info['odometry']`` (:meth:`sense_info`). The number of
    # returns per episode; 0: off (and off without the compass, ``compass_span`` 0).
    return_to_best: int = Field(
        3,
        description="Return to the episode's best place by wheel odometry [D] (beyond the seed): "
        "the robot remembers the odometry pose (and heading) where the compass "
        "similarity (``compass_similarity``, by default mean phi, eq. 1) was the "
        "largest of the episode; when the lost test fires (``compass_patience``) "
        "farther than ``return_min_m`` from there, it drives back on odometry (turn "
        "towards it, forward steps, turn to the remembered heading, each a motion of "
        "the episode and a TD update) and looks round there with the visual compass "
        "instead of where it got lost.",
    )
    return_min_m: float = Field(
        0.4,
        description="... only when the best place is farther than this from the robot (m, "
        "odometry) [D].",
    )
    return_tolerance_m: float = Field(
        0.1,
        description="... the return has arrived this close to the best place (m; a forward step is "
        "0.15) [D] ...",
    )
    return_max_motions: int = Field(
        60, description="... or gives up (and looks round where it is) after this many motions [D]."
    )
    # Off when the snapshot's rays see no face. 0: off.
    face_yaw_max_deg: float = Field(
        11.0,
        description="The range snapshot's face test [D] (beyond the seed): a scan's goal test is "
        "refused when the rays' straight face ahead (the line with the most ray hits "
        "within ``face_sector_deg`` of ahead, found as the docking task's table face, "
        ":func:`hybrid_nav.sensing.faces.fit_face`; at the home the table's edge the "
        "snapshot faces) is turned more than this from the snapshot's, or is not seen.",
    )
    face_min_hits: int = Field(
        3, description="... a face is at least this many neighbouring rays on one line [D] ..."
    )
    face_sector_deg: float = Field(
        50.0,
        description="... among the rays within this many degrees of straight ahead [D]: the face "
        "the snapshot faces, not a wall beside it.",
    )
    sidestep_m: float = Field(
        0.3,
        description="... and after a refusal with the face turned psi from the snapshot's (psi "
        "within 45 degrees: the same face), the robot turns to the snapshot's heading "
        "+ 90 degrees (towards psi's side), drives this far (m), turns back and scans "
        "again [D]; 0: no sidestep (it steps forward).",
    )
    sidestep_max: int = Field(4, description="... at most this many sidesteps an episode [D].")
    sidestep_near: float = Field(
        0.2,
        description="... the same sidestep after a scan that does not pass the goal test, if its "
        "best NRB came within this of scan_stop (near the home) and the face is turned"
        " more than ``face_yaw_max_deg`` [D].",
    )
    base_half_length: float = Field(
        0.3,
        description="The robot's own body, to put its range rays' hits in its frame [D] (the "
        "homing robot's 0.6 x 0.5 m base; the ``home`` behaviour sets both from the "
        "robot's geometry) ...",
    )
    base_half_width: float = Field(0.25, description="... half the base's width (m).")
    ray_max_m: float = Field(
        2.0, description="... and the rays' maximum range (m): a ray this long saw nothing."
    )
