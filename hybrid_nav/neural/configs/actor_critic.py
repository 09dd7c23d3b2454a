"""The config of :class:`hybrid_nav.neural.actor_critic.PlaceCellActorCritic`; torch-free,
so listings need no torch.

Defaults reproduce the shipped checkpoint; ``[S]``, ``[U]`` and ``[D]`` mark what the seed
specifies, leaves open, and what was decided here.
"""

from __future__ import annotations

from pydantic import Field

from hybrid_nav.config import Config


class ActorCriticConfig(Config):
    """Hyper-parameters of :class:`PlaceCellActorCritic` (defaults = the shipped checkpoint)."""

    # --- training schedule (read by hybrid_nav.neural.train) ---
    episodes: int = Field(
        150,
        description="Training episodes of the default ``hybrid-nav train actor_critic --task "
        "approach``.",
    )
    eval_every: int = Field(50, description="Training episodes between held-out evaluations.")
    eval_episodes: int = Field(20, description="Episodes per held-out evaluation.")

    # --- place cells (equations I) ---
    extent_m: float = Field(
        6.0,
        description="[U]/[D] Cells on a square grid over x, y in [-extent, extent] (egocentric, "
        "metres): the landmark can be seen all round by the omni camera, and the arena "
        "is 6 m across.",
    )
    spacing_m: float = Field(
        0.5,
        description="[U]/[D] Grid spacing of the centres s_i (25 x 25 = 625 cells at the "
        "defaults).",
    )
    sigma_m: float = Field(
        0.5,
        description='[U]/[D] "Radius of Gaussian" sigma, equal to the spacing (spec A.1: spacing '
        "~ sigma).",
    )

    # --- learning (equations I, II) ---
    gamma: float = Field(
        0.95,
        description="[U]/[D] Discount per 0.1 s control step (spec A.4 [D]; Foster's TDECAY [X]).",
    )
    critic_lr: float = Field(
        0.1, description="[U]/[D] The constant of dw_i ∝ delta f_i (spec A.4 [D])."
    )
    actor_lr: float = Field(
        0.1, description="[U]/[D] The constant of dz_ji ∝ delta f_i g_j (spec A.4 [D])."
    )
    beta: float = Field(
        2.0,
        description="[S] Inverse temperature of the action soft-max: P_j = exp(2 a_j) / sum_k "
        "exp(2 a_k).",
    )
    init_scale: float = Field(
        0.0,
        description="[U]/[D] Initial weights w, z uniform in +-init_scale (0: the spec's zero "
        "start).",
    )

    # --- guidance rules (slide "Guided Actor-Critic") ---
    guidance: bool = Field(True, description="[S] Switch for the guidance rules.")
    guidance_kappa: float = Field(
        0.1, description="[U]/[D] Size of the guidance reward / punishment (spec A.5 [D])."
    )
    guidance_mode: str = Field(
        "replace",
        description="[U]/[D] ``replace``: when R = 0 the actor's delta is +-kappa (spec A.5 [D], "
        "actor only; the critic always learns from the true TD error); ``add``: delta "
        "+ (+-kappa).",
    )
    guidance_target: str = Field(
        "goal_state",
        description='[U]/[D] What "moved closer to the goal state" measures on the perceived '
        "position p: ``goal_state``: the distance from p to the goal state p* = "
        "(goal_range_m, 0) (the landmark dead ahead at docking range; turning to face "
        "the landmark counts as getting closer); ``range``: the perceived range |p| "
        "alone (the landmark nearer, whichever way the robot faces).",
    )
    goal_range_m: float = Field(
        1.0,
        description="[D] The goal state's perceived landmark range (inside the task's 1.4 m "
        "docking zone).",
    )
    # The range estimate (from the landmark's apparent size) jitters by +-15 % (about 0.8 m at 5 m,
    # ten times a step's 8 cm), so with ``perceived`` the sign of "closer" is noise far from the
    # table and the actor learns arbitrary directions there.
    guidance_motion: str = Field(
        "odometry",
        description='[U]/[D] How "moved" is judged: ``odometry``: the robot\'s own movement this '
        "step (dead reckoning of its command) applied to the landmark position "
        "perceived before it, i.e. where the landmark now is by the robot's own "
        "account; ``perceived``: the next perceived position.",
    )
    guidance_size: str = Field(
        "progress",
        description="[U]/[D] The size of the guidance reward / punishment (the seed gives none): "
        "``progress``: kappa x (distance gained / guidance_step_m), clipped to "
        "+-kappa, so that of two actions that both move closer the one that gains more"
        " is rewarded more; ``sign``: +-kappa whatever the progress.",
    )
    guidance_step_m: float = Field(
        0.08,
        description="[D] The progress worth the full kappa with ``progress``: one step at full "
        "speed (0.8 m/s x 0.1 s).",
    )
    guidance_deadband_m: float = Field(
        0.005,
        description="[D] Changes of the guidance distance smaller than this give no guidance "
        "(turning on the spot moves the landmark by about this much at close range).",
    )

    # --- actions: 8 directions -> [v, omega] (spec A.2 [D]) ---
    # So: ahead, ahead-left arc, spin left, back-left arc, back, back-right arc, spin right, ahead-
    # right.
    turn_gain: float = Field(
        1.0,
        description="[D] Direction theta_j = j x 45 degrees (egocentric) is driven as the unicycle "
        "arc that moves the base that way: v = cos(theta_j), omega = turn_gain x "
        "sin(theta_j), with omega's sign flipped when reversing (so 135 degrees backs "
        "away to the left); normalised commands in [-1, 1], x the robot's maximum "
        "speed (0.8 m/s) and turn rate (1.5 rad/s).",
    )

    # --- hybrid arbitration: symbolic avoid and search layers (not learned) ---
    avoid_distance: float = Field(
        0.55,
        description="[D] As the scripted controller: rays shorter than this (x ray range) repel.",
    )
    avoid_gain: float = Field(
        1.2,
        description="[D] As the scripted controller: turn-rate gain of the avoid layer's "
        "repulsion.",
    )
    avoid_speed: float = Field(
        0.15,
        description="[D] The avoid layer takes over when the frontal clearance factor falls below "
        "this (or the bumper is pressed), except within goal_range + 0.9 m of the "
        "landmark (the table itself trips the rays there).",
    )
    escape_steps: int = Field(
        10,
        description="[D] Steps the avoid layer keeps control once clear ahead (drives past the "
        "obstacle).",
    )
    memory_steps: int = Field(
        10,
        description="[D] Steps the dead-reckoned landmark position stands in for a lost sighting "
        "(1 s: a flicker of the detector or a short occlusion); the actor keeps acting "
        "on it.",
    )
    recover_swing_deg: float = Field(
        60.0,
        description="[D] Lost for longer, the search layer (as the scripted controller's recovery) "
        "heads for a point recover_radius_m from the remembered landmark, this far "
        "round it towards the side it was seen from (the landmark is seen only from "
        "the front of its hood, so a robot that lost it has drifted out of the hood's "
        "view cone), then faces it.",
    )
    recover_radius_m: float = Field(
        1.7,
        description="[D] Radius (m) round the remembered landmark of the search layer's goal "
        "point.",
    )
    recover_steps: int = Field(
        200,
        description="[D] After this many steps without the landmark the search layer turns on the "
        "spot.",
    )
    control_dt: float = Field(0.1, description="The task's control period (s), for dead reckoning.")
