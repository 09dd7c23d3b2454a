"""Gymnasium environments per phase, registered (lazily, by entry point) on import of hybrid_nav.

======================  ==========================================
``hybrid_nav/Approach-v0``  :class:`hybrid_nav.tasks.navigation.ApproachEnv`
``hybrid_nav/Dock-v0``      :class:`hybrid_nav.tasks.navigation.DockEnv`
``hybrid_nav/Reach-v0``     :class:`hybrid_nav.tasks.arm.ReachEnv`
``hybrid_nav/Grasp-v0``     :class:`hybrid_nav.tasks.arm.GraspEnv`
``hybrid_nav/ReachEE-v0``   :class:`hybrid_nav.tasks.ee_target.ReachEEEnv` (seed 003 reach)
``hybrid_nav/Push-v0``      :class:`hybrid_nav.tasks.ee_target.PushEnv` (seed 003 push, thesis)
``hybrid_nav/Push-v1``      :class:`hybrid_nav.tasks.ee_target.PushV1Env` (delta action, age)
``hybrid_nav/PointMass-v0`` :class:`hybrid_nav.tasks.pointmass.PointMassEnv`
``hybrid_nav/ThesisReach-v0`` :class:`hybrid_nav.tasks.thesis_reach.ThesisReachEnv` (seed 004)
``hybrid_nav/ThesisGrasp-v0`` :class:`hybrid_nav.tasks.thesis_grasp.ThesisGraspEnv` (seed 004)
``hybrid_nav/Homing-v0``    :class:`hybrid_nav.tasks.homing.HomingEnv` (seed 002 homing)
``hybrid_nav/ApproachPanTilt-v0`` :class:`hybrid_nav.tasks.pan_tilt.ApproachPanTiltEnv` (mac)
======================  ==========================================
"""

from __future__ import annotations

from typing import Any

ENVS = {
    "hybrid_nav/Approach-v0": ("hybrid_nav.tasks.navigation:ApproachEnv", 600),
    "hybrid_nav/Dock-v0": ("hybrid_nav.tasks.navigation:DockEnv", 300),
    "hybrid_nav/Reach-v0": ("hybrid_nav.tasks.arm:ReachEnv", 100),
    "hybrid_nav/Grasp-v0": ("hybrid_nav.tasks.arm:GraspEnv", 400),
    "hybrid_nav/ReachEE-v0": ("hybrid_nav.tasks.ee_target:ReachEEEnv", 50),
    "hybrid_nav/Push-v0": ("hybrid_nav.tasks.ee_target:PushEnv", 50),
    "hybrid_nav/Push-v1": ("hybrid_nav.tasks.ee_target:PushV1Env", 50),
    "hybrid_nav/PointMass-v0": ("hybrid_nav.tasks.pointmass:PointMassEnv", 1800),
    "hybrid_nav/ThesisReach-v0": ("hybrid_nav.tasks.thesis_reach:ThesisReachEnv", 250),
    "hybrid_nav/ThesisGrasp-v0": ("hybrid_nav.tasks.thesis_grasp:ThesisGraspEnv", 250),
    "hybrid_nav/Homing-v0": ("hybrid_nav.tasks.homing:HomingEnv", 500),
    "hybrid_nav/ApproachPanTilt-v0": ("hybrid_nav.tasks.pan_tilt:ApproachPanTiltEnv", 600),
}

TASK_IDS = {"approach": "hybrid_nav/Approach-v0", "dock": "hybrid_nav/Dock-v0",
            "reach": "hybrid_nav/Reach-v0", "grasp": "hybrid_nav/Grasp-v0",
            "push": "hybrid_nav/Push-v0", "pointmass": "hybrid_nav/PointMass-v0",
            "homing": "hybrid_nav/Homing-v0"}


def register_envs() -> None:
    """Register the tasks with Gymnasium (idempotent; modules load on ``gym.make``)."""
    import gymnasium as gym

    for env_id, (entry, _) in ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry)


WORLD_KWARG = {"approach": "scenario", "dock": "scenario", "reach": "world_spec",
               "grasp": "world_spec", "push": "world_spec", "homing": "scenario"}
"""The constructor keyword each task takes its world under (tasks without a world: absent)."""


def make_env(task: str, world: Any = None, env_id: str | None = None, **kwargs: Any) -> Any:
    """The unwrapped Gymnasium env of ``task`` (``approach``, ``dock``, ...), on ``world`` (a
    :class:`~hybrid_nav.scenario.WorldSpec`) when given and the task has a world. ``env_id``
    picks a learner's own variant of the task (e.g. ``hybrid_nav/ReachEE-v0`` for ``reach``)."""
    import gymnasium as gym

    register_envs()
    if world is not None and task in WORLD_KWARG:
        kwargs[WORLD_KWARG[task]] = world
    import warnings

    env_id = env_id or TASK_IDS[task]
    with warnings.catch_warnings():
        if env_id == "hybrid_nav/Push-v0":  # the thesis's, kept beside Push-v1 on purpose
            warnings.filterwarnings("ignore", message=".*is out of date.*")
        return gym.make(env_id, **kwargs).unwrapped
