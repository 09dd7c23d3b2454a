"""The config of :class:`hybrid_nav.neural.mac.ModularActorCritic`; torch-free,
so listings need no torch.

Defaults reproduce the shipped checkpoint; ``[S]``, ``[U]`` and ``[D]`` mark what the seed
specifies, leaves open, and what was decided here.
"""

from __future__ import annotations

from pydantic import Field

from hybrid_nav.config import Config


class MacConfig(Config):
    """Hyper-parameters of :class:`ModularActorCritic` (defaults = the shipped checkpoint)."""

    # --- training schedule (read by hybrid_nav.neural.train) ---
    episodes: int = Field(
        120,
        description="Training episodes of the default ``hybrid-nav train mac --task approach`` (on "
        "the tall robot, ``peoplebot``, the task's default pan/tilt camera).",
    )
    eval_every: int = Field(40, description="Training episodes between held-out evaluations.")
    eval_episodes: int = Field(10, description="Episodes per held-out evaluation.")

    # --- shared by both modules (equations I, II) ---
    beta: float = Field(
        2.0,
        description="[S] Inverse temperature of the soft-max P_j = exp(2 a_j) / sum_k exp(2 a_k).",
    )
    critic_lr: float = Field(
        0.1, description="[U]/[D] The constant of dw_i ∝ delta f_i (spec A.4 [D])."
    )
    actor_lr: float = Field(
        0.1, description="[U]/[D] The constant of dz_ji ∝ delta f_i g_j (spec A.4 [D])."
    )
    guidance: bool = Field(
        True,
        description="[S] The guidance rules (replace the actor's delta by +-kappa when R = 0).",
    )
    guidance_kappa: float = Field(
        0.1, description="[U]/[D] Size of the guidance reward / punishment (spec A.5 [D])."
    )

    # --- camera module: (X, Y) -> {U, D, PL, PR} ---
    camera_spacing: float = Field(
        0.25,
        description="[U]/[D] Place-cell grid spacing over the image square [-1, 1]^2 (9 x 9 "
        "cells).",
    )
    camera_sigma: float = Field(
        0.25, description="[U]/[D] Width of the camera module's Gaussian cells (image half-widths)."
    )
    camera_gamma: float = Field(
        0.8,
        description="[U]/[D] The camera module's discount per 0.1 s step (its goal is a few steps "
        "away).",
    )
    camera_rate: float = Field(
        0.5,
        description="[U]/[D] One camera action's servo rate (x the platform's 60 deg/s): 3 degrees "
        "a step.",
    )
    centre_window: float = Field(
        0.15,
        description="[D] R = 1 for the camera module when |X| and |Y| are within this (spec B.5 "
        "[D]).",
    )
    camera_deadband: float = Field(
        0.01, description="[D] Image moves smaller than this give no guidance."
    )

    # --- base module: (P, T) -> {F, B, RL, RR} ---
    pan_scale_deg: float = Field(
        45.0,
        description="[D] P enters the place cells as pan / this (clipped to [-1, 1]: beyond 45 "
        'degrees the edge cells fire, "far to the side").',
    )
    tilt_scale_deg: float = Field(45.0, description="[D] T enters the place cells as tilt / this.")
    base_spacing: float = Field(
        0.25,
        description="[U]/[D] Place-cell grid spacing over (P, T) scaled to [-1, 1]^2 (9 x 9 "
        "cells).",
    )
    base_sigma: float = Field(
        0.25, description="[U]/[D] Width of the base module's Gaussian cells (scaled (P, T) units)."
    )
    base_gamma: float = Field(
        0.95, description="[U]/[D] The base module's discount per 0.1 s step (spec A.4 [D])."
    )
    forward_speed: float = Field(0.5, description="[U]/[D] F and B: normalised speed (x 0.8 m/s).")
    rotate_rate: float = Field(
        0.3,
        description="[U]/[D] RL and RR: normalised turn rate (x 1.5 rad/s: 2.6 degrees a step, "
        "within what one camera action compensates).",
    )
    goal_range_m: float = Field(
        1.0,
        description="[D] The base module's goal state for guidance: the landmark dead ahead at "
        "this range.",
    )
    bearing_weight: float = Field(
        3.0,
        description="[D] Weight of the bearing (rad) against the log range ratio in the distance "
        "to the goal state (:meth:`ModularActorCritic.goal_distance`).",
    )
    base_deadband: float = Field(
        0.002,
        description="[D] Changes of the distance to the goal state smaller than this give no "
        "guidance.",
    )

    # --- hybrid arbitration (not learned) ---
    search_turn: float = Field(
        0.6,
        description="[D] The search layer's turn rate (normalised) with the landmark out of the "
        "image.",
    )
    search_spin_steps: int = Field(
        70, description="[D] Steps the search layer turns on the spot (a full turn at search_turn)."
    )
    search_drive_steps: int = Field(
        25,
        description="[D] Then steps it drives ahead (steering off obstacles) before turning again.",
    )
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
        description="[D] The avoid layer takes over when the frontal clearance falls below this "
        "(or the bumper is pressed), unless the landmark is within goal_range + 0.9 m "
        "(the table trips the rays there).",
    )
    avoid_turn: float = Field(
        0.3,
        description="[D] The avoid layer's turn rate on the spot (normalised): as RL/RR, so that "
        "the camera module keeps the landmark in the image while the base turns away "
        "from an obstacle.",
    )
    escape_steps: int = Field(
        15,
        description="[D] Steps the avoid layer keeps the base once clear ahead (drives on past "
        "it).",
    )
    control_dt: float = Field(0.1, description="The task's control period (s), for dead reckoning.")
