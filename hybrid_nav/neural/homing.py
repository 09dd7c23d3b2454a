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
:class:`HomingLearnerConfig`, each with its reason. The ones that shape the algorithm:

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

Beyond the seed, named and each a config field that turns it off (the README's homing section
has the measurements): the task's histograms of the picture's left and right halves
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
from dataclasses import dataclass
from typing import Any

import numpy as np

from hybrid_nav.errors import CheckpointError
from hybrid_nav.neural.base import EpisodeStats, Learner, Transition

STOP = 3  # the task's "I am home" action (hybrid_nav.tasks.homing.STOP)


@dataclass
class HomingLearnerConfig:
    """Defaults reproduce ``checkpoints/homing_homing.npz`` ([S] seed, [U] open, [D] ours)."""

    episodes: int = 30
    """Training episodes, Table 1 ``Max_e`` [S]."""
    eval_every: int = 30
    """Episodes between the trainer's held-out greedy evaluations."""
    eval_episodes: int = 10
    """Testing episodes, seed §V (30 training + 10 testing) [S]."""
    bin_size: int = 2
    """Histogram bin size ``b`` [S] (the task's observation uses the same)."""
    rbf_sigma: float = 0.02
    """sigma-hat of eq. (1) [U]; [D] in histogram-fraction units: a bin holding 2 % more or
    less of the picture than the snapshot's drops phi to exp(-1/2)."""
    explore_steps: int = 500
    """Length of the exploratory PCA episode [D] (the seed's first episode was "long")."""
    explore_replay: int = 3
    """Passes of the TD(lambda) updates over the exploratory episode's recorded transitions,
    once the PCA layer exists [D] (the seed: updates "committed in a mixture of online and
    off-line fashion"; its network learnt during that first episode, ours cannot before the
    PCA is fitted). The similarity's approach shaping then teaches the actor layer which
    motions raise NRB in which views before the first training episode; 0: the network starts
    untrained, as before. [D] 3 (run seed 0 only, the seed's 30 + 10 episodes with psi_peak
    0.55: 1 pass, 19 of 40 home; 3 passes, 21 of 40; the difference is small)."""
    pca_variance: float = 0.99
    """Keep the leading components explaining this share of phi's variance [U]; [D] 99 %
    (95 % kept 7 components on run seed 0, and with them the goal test passed views 1.1-1.5 m
    from home) ..."""
    pca_max: int = 40
    """... and at most this many (n << dim phi = 768, two strips of 384) [D]."""
    nrb_kappa: float = 0.5
    """Width of the per-component similarity Fbar_k, in standard deviations [U] (the seed's
    normalisation of F is unnamed) [D]. With psi_upper 0.88 it sets how close to the snapshot
    a view must be for the goal test to fire."""
    psi_upper: float = 0.88
    """Stop threshold, Table 1 [S]. (The text's 0.894 and eq. (4)'s 0.8939 / 0.8993 differ;
    Table 1's values are the ones used: docs/learning-spec.md F.4.)"""
    psi_lower: float = 0.87
    """Approach threshold, Table 1 [S] (text 0.879, eq. (4) 0.8875 / 0.8939)."""
    approach_reward: float = 0.01
    """Reward per step with psi_lower <= NRB < psi_upper [D] ("approaching" the goal)."""
    progress_reward: float = 5.0
    """Reward x (NRB_a(s') - NRB_a(s)) [D]: potential-based approach shaping from the robot's
    own similarity (seed: "a reward for going towards (approaching) the goal") ... (0.5
    before the homing world had posters and rugs: the actor's rows then hardly moved in 30
    episodes, run seed 0.)"""
    approach_kappa: float = 1.5
    """... where NRB_a is eq. (3) with this wider Fbar width [D]: the goal test's NRB is flat
    beyond half a metre from home, the wider one still rises all the way in."""
    alpha0: float = 0.1
    """Initial learning rate alpha_0, Table 1 [S]."""
    alpha_final: float = 0.02
    """alpha falls linearly from alpha0 at ``decay_start`` to this at ``episodes`` [U]; [D]."""
    epsilon0: float = 0.3
    """Initial exploration rate, Table 1 [S] (the row's "0.3 x EP" is the next row's; 0.3)."""
    epsilon_final: float = 0.0
    """epsilon falls linearly to this at ``episodes`` [U]; [D]."""
    decay_start: int = 9
    """ep_0 = 0.3 x EP = 9: the episode from which alpha and epsilon decrease, Table 1 [S]."""
    gamma: float = 1.0
    """Discount, Table 1 [S]."""
    lam: float = 0.8
    """Eligibility-trace decay lambda, Table 1 [S]."""
    weight_decay: float = 0.99999
    """Both parameter sets are multiplied by this every update [U] ("two regularizers ...
    discount the old values"); [D] 0.99999 (docs/learning-spec.md F.7's 0.9999 shrank theta by 1/e
    over a run's 10^4 steps, faster than the actor learned)."""
    init_scale: float = 0.01
    """Initial actor weights theta uniform in +-init_scale ("random small values close to
    zero") [S]."""
    w_init: tuple[float, float] = (0.75, 0.75)
    """Initial value-unit weights w, uniform in this range [D]: with w near 0 the gradient into
    the actor layer (proportional to w) vanishes, and the value unit should start as a positive
    mixture of the action units. All equal [D]: the greedy ranking w(i) Q_i then starts from the
    actor layer's small random theta (a different motion in different views), not from one
    motion whose w came out largest (drawn in (0.5, 1), that motion was taken everywhere for
    hundreds of steps: driving off across the arena, or spinning in place)."""
    reward_scale: float = 0.4
    """The learner's reward is reward_scale x (the task's reward + the approach terms) [D] ...
    """
    terminal_value: float = 0.6
    """... and an episode's end is worth this [D]. Returns then stay inside the sigmoid value
    unit's range (spec F.6 [!]): a time-out or a wrong stop near 0.5, a quick homing near 1,
    so V(1 - V) (every gradient's factor) never saturates at V = 0."""
    feature_gain: float = 1.0
    """Multiplies the whitened PCA features before the actor layer [D]. (3 saturated the action
    units near home, where the whitened features lie several standard deviations out: Q(1-Q),
    every actor gradient's factor, fell to 0.02 and the greedy policy stayed a left/right
    dither beside the home heading.)"""
    greedy_on: str = "wq"
    """Rank the motions by ``wq`` (w(i) Q_i, [D], see the module docstring) or ``q`` (Q_i)."""
    psi_peak: float = 0.0
    """A second goal test, on a local NRB maximum [D] (the seed's test is NRB >= psi_upper
    alone): stop when a forward step *lowered* NRB from a value >= psi_peak, i.e. the robot
    has just driven through the place most like the snapshot on its line. [D] 0: off, the
    heading scan (``scan_trigger``) does its work. Measured with 15-degree turns before the
    scan existed (greedy, a run-seed-0 checkpoint, abduction seeds 20200-20219): none, 5
    time-outs of 20; 0.45, 3 time-outs and no wrong stop; 0.4, 3 wrong stops; with the scan,
    0.45 added 3 wrong stops. 0 or above 1: off."""
    scan_trigger: float = 0.35
    """The heading scan near home [D] (the seed's agent turns only when its policy says so):
    after a forward step that brought NRB to at least this, the robot looks round on the
    spot, ``scan_span`` turn motions right and left of its heading, NRB at each, and turns to
    the heading where NRB was largest; there it stops if that NRB >= ``scan_stop`` (goal
    test), else it steps forward. The two-strip histograms make NRB sharp in heading: at the
    home position NRB falls from 1 to 0.44 at 10 degrees off the home heading, so a robot
    crossing the home 10 degrees askew saw NRB 0.4 and drove on (6 of 40 greedy tuning
    episodes, abduction seeds 20200-20239, a run-seed-0 checkpoint without the scan). The best
    heading also points a robot beside the home's axis back towards it (0.3 m beside the home
    NRB peaks 10-12.5 degrees inwards). With the scan (and 7.5-degree turns) the default run
    seed 0 homed 38 of those 40 greedy episodes, 0 wrong stops (28 of 40 and 1 wrong stop
    without it, 15-degree turns, psi_peak 0.45). Every motion of the scan is a step of the
    episode and a TD update of the motion carried out. 0 or above 1: off."""
    scan_stop: float = 0.5
    """Stop after a scan whose best NRB reaches this [D]: within 0.3 m of the home the best
    heading's NRB was >= 0.70, 0.6 m beside it <= 0.48 (run-seed-0 PCA layer, headings +-15
    degrees in 2.5-degree steps); 0.6 missed a best of 0.598 0.37 m beside the home, and on
    the seed's protocol, run seed 1, gave the same 80 % efficacy with 2 wrong stops for 1."""
    scan_stop_quantile: float = 0.99
    """Calibrate the scan's goal test from the robot's own exploratory walk [D]: the
    effective threshold is max(``scan_stop``, this quantile of NRB over the exploratory
    episode's pictures + ``scan_stop_margin``). The walk starts 0.7-1.2 m from home and
    wanders on: how high NRB runs over its pictures tells how broad this run's PCA layer
    makes the similarity away from home (run seed 101's PCA gave NRB >= 0.5 up to 1.46 m out:
    wrong stops). 0: off, ``scan_stop`` alone (the checkpoints before this field)."""
    scan_stop_margin: float = 0.3
    """... plus this margin [D]. The walk's 99 % NRB quantile was 0.26-0.29 on run seeds 1,
    2, 101 and 0.23 on 102 (it never came within 0.55 m of home), so 0.3 puts the test at
    0.53-0.59 (tuned on run seed 1 only: 100 % / 82.5 % against 97 % / 80 % with 0.5)."""
    scan_span: int = 2
    """Turn motions each side of the heading in a scan [D] (2 x 7.5 = 15 degrees)."""
    no_reversal: bool = True
    """The greedy policy never takes the turn that undoes the previous turn [D]. The greedy
    policy is a function of the view alone, in a static world: with left chosen at one heading
    and right at the next one 15 degrees on, it dithered between the two until the time-out
    (the old checkpoint: 2 of 8 greedy episodes, and the README's measured limit (2)). With
    this, it carries on turning until it picks forward. Exploration is untouched."""
    compass_span: int = 12
    """The visual-compass scan [D] (beyond the seed; the rotational image difference function
    of insect view homing, Zeil, Hofmann & Chahl 2003): at an episode's start the robot turns
    ``compass_span`` motions right and then 2 ``compass_span`` left (12: +-90 degrees), notes
    the similarity ``compass_similarity`` (default mean phi) at each heading, turns back to
    the heading where it was largest and steps forward; then the network drives. The
    abduction leaves the robot turned 35-85 degrees from the home heading; NRB_a's best
    heading was 4-36 degrees off the home heading, within about 20 degrees of the bearing to
    home on 10 of 12 abducted starts (run-seed-0 PCA layer). Without it, on tuning run seeds
    1-4, 27 % of the protocol's episodes timed out, most of them a policy that drove forward
    from the abducted heading away from home, into a wall or the arena's edge (the README's
    homing section). Every motion of it is a step of the episode and a TD update of the
    motion carried out, as the near-home scan's. 0: off."""
    compass_similarity: str = "phi"
    """What the compass (and its lost test) compares [D]: ``phi``, the mean of eq. (1)'s
    differential RBF features over all bins (the picture's similarity to the snapshot before
    the PCA, the same whatever the exploratory walk), or ``nrb_a``, NRB_a through this run's
    PCA layer. With ``phi`` the best heading was -5 to +17 degrees off the home heading on 16
    abducted starts (``nrb_a``, run-seed-0 PCA: 4-36); on run seed 3 ``nrb_a`` pointed
    the robot past the home's side (72.5 % efficacy against 75 % without a compass)."""
    compass_patience: int = 60
    """... and again whenever the compass similarity has not exceeded its best since the last
    compass scan for this many steps [D] (the robot is lost: it has wandered off, is pushing
    into an obstacle against the reflex, or spins on the spot). 0: at the episode's start only."""
    range_ahead_deg: float = 10.0
    """The range snapshot [D] (beyond the seed, whose robot homed on vision alone): with the
    home picture the robot keeps its range rays at the home pose (the task's
    ``info['home_ranges_m']``), and compares the distance ahead, the shortest ray within this
    many degrees of straight ahead (at the home: 0.79 m to the table the snapshot faces, along
    the home's axis 0.79 m minus the distance past the home), with the snapshot's. Used by the
    fields below (the ``home`` behaviour passes the rays ``remember_home`` kept with the
    snapshot); without range rays (:meth:`HomingLearner.sense_ranges` None) they are off."""
    range_stop_slack: float = 0.0
    """A second acceptance of the near-home scan [D], off by default: stop also when the best
    heading's NRB is >= scan_stop - this and the distance ahead there is within
    ``range_stop_tol`` of the snapshot's. Meant for the overshoot (robots crossing 0.2-0.4 m
    from home with the scan's best NRB just under the run's scan_stop, 0.45-0.58 against
    0.55-0.63). Measured on tuning run seeds: the distance ahead does not see a sideways
    offset, and robots 0.5-0.9 m beside the home at the home's depth matched it: with 0.15
    (tolerance 0.12) run seed 1 gave 9 wrong stops (73.5 % / 62.5 %, without 91.2 / 77.5),
    run seed 2 one more. 0: off."""
    range_stop_tol: float = 0.2
    """... the distance-ahead tolerance (m) of that acceptance [D]."""
    past_home_margin: float = 0.25
    """Past home [D]: when a scan (near-home or compass) ends on its best heading, i.e. facing
    the way the snapshot faced, with the distance ahead shorter than the snapshot's by more
    than this (m), the home is behind the robot: it turns round (``turn_round`` motions), drives
    forward back past the home (the distance ahead's shortfall + ``past_home_extra_m``, in
    ``step_m`` steps), turns round again and approaches anew. Without it an overshooting robot
    pushed against the table's reflex till the time-out, the compass there facing the table as
    the snapshot does. Held-out run seeds 105-109 (the seed's protocol, each once, paired with
    this field 0 in the same code): efficacy 82.5, 90, 77.5, 87.5, 72.5 % (mean 82 %) against
    75, 75, 80, 87.5, 80 (mean 79.5 %; within the run-to-run noise, README). 0: off."""
    past_home_extra_m: float = 0.3
    """... how far beyond the home the back-off drives (m) [D] ..."""
    past_home_near: float = 0.15
    """... and only after a near-home scan of this episode whose best NRB came within this of
    scan_stop [D] (the robot has passed close to the home; a robot lost far off facing a wall
    is not past home). Above 1: after any scan."""
    past_home_max: int = 3
    """... at most this many back-offs an episode [D]."""
    step_m: float = 0.15
    """The task's forward step (``HomingConfig.forward_m``), to count the back-off's steps."""
    turn_round: int = 24
    """Turn motions that turn the robot round (180 / ``HomingConfig.turn_deg`` 7.5)."""
    return_to_best: int = 3
    """Return to the episode's best place by wheel odometry [D] (beyond the seed): the robot
    remembers the odometry pose (and heading) where the compass similarity
    (``compass_similarity``, by default mean phi, eq. 1) was the largest of the episode;
    when the lost test fires (``compass_patience``) farther than ``return_min_m`` from there,
    it drives back on odometry (turn towards it, forward steps, turn to the remembered
    heading, each a motion of the episode and a TD update) and looks round there with the
    visual compass instead of where it got lost. The stop tests
    are unchanged (no relative test: that was branch homing6's return to the NRB peak, whose
    relative stop made wrong stops 1.6-2 m out). Against the far time-outs: the network drove
    off from 0.05-0.85 m of home, and 60 steps later the compass looked round 1.7-2.4 m out,
    where mean phi is flat. Needs ``info['odometry']`` (:meth:`sense_info`). The number of
    returns per episode; 0: off (and off without the compass, ``compass_span`` 0)."""
    return_min_m: float = 0.4
    """... only when the best place is farther than this from the robot (m, odometry) [D]."""
    return_tolerance_m: float = 0.1
    """... the return has arrived this close to the best place (m; a forward step is 0.15) [D]
    ..."""
    return_max_motions: int = 60
    """... or gives up (and looks round where it is) after this many motions [D]."""
    face_yaw_max_deg: float = 11.0
    """The range snapshot's face test [D] (beyond the seed): a scan's goal test is refused
    when the rays' straight face ahead (the line with the most ray hits within
    ``face_sector_deg`` of ahead, found as the docking task's table face,
    :func:`hybrid_nav.tasks.sensing.fit_face`; at the home the table's edge the snapshot
    faces) is turned more
    than this from the snapshot's, or is not seen. The histograms alias a robot 0.5-0.7 m
    beside the home, turned 12-17 degrees towards it, with the home: on tuning run seeds 2
    and 3 (with the return to the best place) all 20 wrong stops were such, and the test
    refused all 20 and 12 of the 54 right stops (0.39-0.50 m out, turned 8-17 degrees). Off
    when the snapshot's rays see no face. 0: off."""
    face_min_hits: int = 3
    """... a face is at least this many neighbouring rays on one line [D] ..."""
    face_sector_deg: float = 50.0
    """... among the rays within this many degrees of straight ahead [D]: the face the
    snapshot faces, not a wall beside it (in a sampled world, world seed 4, a wall 1.6 m to
    the home's left made a line of as many rays as the table's, the fit took the wall in
    most views near the home, psi came out near -80 degrees and every stop was refused: 19
    time-outs, 10 of them within 0.3 m of the home)."""
    sidestep_m: float = 0.3
    """... and after a refusal with the face turned psi from the snapshot's (psi within 45
    degrees: the same face), the robot steps sideways towards the home's axis, which lies on
    the side it is turned to: it turns to the snapshot's heading + 90 degrees (towards psi's
    side), drives this far, turns back to the snapshot's heading and scans again [D] (a
    robot 0.5 m beside the home was turned 13 degrees). 0: no sidestep (it steps forward)."""
    sidestep_max: int = 4
    """... at most this many sidesteps an episode [D]."""
    sidestep_near: float = 0.2
    """... the same sidestep after a scan that does not pass the goal test, if its best NRB
    came within this of scan_stop (near the home) and the face is turned more than
    ``face_yaw_max_deg`` [D]: on tuning run seeds 1 and 6 (with the face test) every
    time-out ended 0.3-0.8 m to one side of the home, the robot turned 10-28 degrees
    towards it (psi measured within 1-2 degrees of the truth), the scans' best NRB 0.38-0.54
    under scan_stop 0.58, again and again as the return to the best place brought it back."""
    base_half_length: float = 0.3
    """The robot's own body, to put its range rays' hits in its frame [D] (the homing robot's
    0.6 x 0.5 m base; the ``home`` behaviour sets both from the robot's geometry) ..."""
    base_half_width: float = 0.25
    """... half the base's width (m)."""
    ray_max_m: float = 2.0
    """... and the rays' maximum range (m): a ray this long saw nothing."""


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

    def __init__(self, config: HomingLearnerConfig, obs_layout: list[str],
                 rng: np.random.Generator) -> None:
        super().__init__(config, obs_layout, rng)
        if config.greedy_on not in ("wq", "q"):
            from hybrid_nav.errors import ConfigError
            raise ConfigError(f"greedy_on: expected 'wq' or 'q', got {config.greedy_on!r}")
        if config.compass_similarity not in ("phi", "nrb_a"):
            from hybrid_nav.errors import ConfigError
            raise ConfigError("compass_similarity: expected 'phi' or 'nrb_a', got "
                              f"{config.compass_similarity!r}")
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
        return {"compass_span": 0, "past_home_margin": 0.0, "return_to_best": 0,
                "face_yaw_max_deg": 0.0, "sidestep_near": 0.0, **config}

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
        h, home = obs[: self.n_hist], obs[self.n_hist:]
        return np.exp(-((h - home) ** 2) / (2.0 * self.config.rbf_sigma ** 2))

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
        return np.exp(-((z - z_home) ** 2) / (2.0 * kappa ** 2)).mean(axis=-1)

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
        self._best_phi, self._best_pose = -math.inf, None  # the episode's best place (odometry)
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
                near = passed or (self._scan_best >= self.scan_stop - c.sidestep_near
                                  and not self._past_home())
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
        if (c.return_to_best <= self._returns or c.compass_span <= 0
                or self._best_pose is None or self._odom is None):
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
        from hybrid_nav.sim.sensors import RangeReading
        from hybrid_nav.tasks.sensing import fit_face

        assert self._bearings is not None
        ahead = np.abs(self._bearings) <= c.face_sector_deg

        def face(distances: np.ndarray) -> Any:
            f = fit_face(RangeReading(self._bearings[ahead], distances[ahead], c.ray_max_m),
                         None, c.base_half_length, c.base_half_width)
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
        return (psi is not None and c.face_yaw_max_deg < abs(psi) <= 45.0 and c.sidestep_m > 0
                and self._sidesteps < c.sidestep_max)

    def _sidestep(self, psi: float) -> int:
        """Turn to the snapshot's heading + 90 degrees on psi's side, forward ``sidestep_m``,
        turn back to the snapshot's heading, then a near-home scan (config ``sidestep_m``);
        returns the first motion."""
        c = self.config
        turn = 180.0 / max(1, c.turn_round)
        side = 1.0 if psi > 0 else -1.0
        out = int(round(abs(side * 90.0 - psi) / turn))
        back = int(round(90.0 / turn))
        first, second = (1, 2) if side > 0 else (2, 1)
        n = int(math.ceil(c.sidestep_m / c.step_m - 1e-6))
        self._sidesteps += 1
        self._scan = [first] * out + [0] * n + [second] * back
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
        self.sense_ranges(info.get("ranges_m"), info.get("home_ranges_m"),
                          info.get("ray_bearings_deg"))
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
        if (c.past_home_margin <= 0 or self._ranges is None or self._home_ranges is None
                or self._backoffs >= c.past_home_max
                or (c.past_home_near <= 1 and self._near_best < self.scan_stop - c.past_home_near)):
            return False
        return self._ahead(self._ranges) < self._ahead(self._home_ranges) - c.past_home_margin

    def _back_off(self) -> int:
        """Turn round, forward past the home (the shortfall ahead + ``past_home_extra_m``),
        turn round again (config ``past_home_margin``); returns the first motion."""
        c = self.config
        assert self._ranges is not None and self._home_ranges is not None
        short = self._ahead(self._home_ranges) - self._ahead(self._ranges)
        n = int(math.ceil((short + c.past_home_extra_m) / c.step_m - 1e-6))
        self._backing, self._backoffs = True, self._backoffs + 1
        self._scan = [1] * c.turn_round + [0] * n + [1] * c.turn_round
        return self._scan.pop(0)

    def run_episode(self, env: Any, seed: int, explore: bool = True,
                    learn: bool = True) -> EpisodeStats:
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
        near_next = near if t.terminated else (
            float(self._nrb(z2, c.approach_kappa)) if z2.size else 0.0)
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
        return {"wrong_stop": float(bool(info.get("wrong_stop", False))),
                "timeout": float(not terminated),
                "forward_share": float(self._counts[0] / max(1.0, self._counts.sum())),
                "home_distance_m": float(info.get("home_distance_m", math.nan))}

    # --------------------------------------------------------------------------- PCA stage
    def pretrain(self, env: Any) -> dict[str, Any]:
        """The exploratory episode (seed §III.A): random motions, phi of every picture, then
        the PCA (eigenvectors of phi's covariance), and the network shrunk to its size. Then
        the episode's transitions go through the TD(lambda) updates ``explore_replay`` times
        (the seed's "mixture of online and off-line fashion", see the config field)."""
        c = self.config
        seed = int(self.rng.integers(2**31))
        obs, _ = env.reset(seed=seed)
        phis = [self.phi(obs)]
        steps: list[Transition] = []
        for _ in range(c.explore_steps):
            a = int(self.rng.integers(self.n_actions))
            nxt, r, terminated, truncated, info = env.step(a)
            steps.append(Transition(obs, np.array(a), float(r), nxt, bool(terminated),
                                    bool(truncated), info))
            phis.append(self.phi(nxt))
            obs = nxt
        self.fit_pca(np.array(phis))
        self.calibrate_scan_stop(np.array(phis))
        for _ in range(c.explore_replay):
            self.reset()
            for t in steps:
                self.observe(t)
        self.reset()
        return {"explore_steps": c.explore_steps, "pca_components": int(self.pca_omega.shape[0]),
                "explore_replay": c.explore_replay, "scan_stop": self.scan_stop}

    def nrb_of_phi(self, phis: np.ndarray) -> np.ndarray:
        """Eq. (3)'s NRB of each row of ``phis`` (eq. 1 features), through the PCA (eq. 2)."""
        z = ((phis - self.pca_mean) @ self.pca_omega.T) / self.pca_std
        return self._nrb(z, self.config.nrb_kappa)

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
        n = int(min(c.pca_max, np.searchsorted(share, c.pca_variance) + 1,
                    np.count_nonzero(vals > 1e-9 * max(float(vals[0]), 1e-12))))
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
        return {"pca.mean": self.pca_mean.copy(), "pca.omega": self.pca_omega.copy(),
                "pca.std": self.pca_std.copy(), "theta": self.theta.copy(), "w": self.w.copy(),
                "scan_stop": np.array([self.scan_stop])}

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
        if (omega.ndim != 2 or omega.shape[1] != self.n_hist or mean.shape != (self.n_hist,)
                or theta.shape != (self.n_actions, n + 1) or w.shape != (self.n_actions,)
                or std.shape != (n,)):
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
    return {"episodes": n, "wrong_stops": wrong, "timeouts": timeouts,
            "goal_identification": 1.0 - wrong / stops if stops else 0.0,
            "efficacy": (n - wrong - timeouts) / n if n else 0.0,
            "mean_steps": float(np.mean([s.steps for s in stats])) if n else math.nan}


def load_homing_learner(checkpoint: str | None = None) -> HomingLearner:
    """The homing learner of ``checkpoint`` (default: the shipped ``homing_homing.npz``), for
    greedy use (the ``home`` behaviour, evaluation)."""
    from hybrid_nav.neural.base import config_from_dict
    from hybrid_nav.neural.checkpoint import load_checkpoint, shipped_checkpoint
    from hybrid_nav.tasks.homing import homing_obs_layout

    layout = homing_obs_layout()
    path = checkpoint or shipped_checkpoint("homing", "homing")
    ckpt = load_checkpoint(path, learner="homing", phase="homing", obs_layout=layout)
    config = HomingLearner.checkpoint_config(ckpt.config)
    agent = HomingLearner(config_from_dict(HomingLearnerConfig, config, where=str(path)),
                          layout, np.random.default_rng(0))
    agent.load_state_dict(ckpt.weights)
    return agent
