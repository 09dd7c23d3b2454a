"""Gymnasium environments per phase, each a ``task`` :class:`~hybrid_nav.registry.Spec`.

Every task is one frozen registry record (:data:`TASK_SPECS`): its Gymnasium id as the name,
the env class as the entry point (imported only on ``gym.make``, so importing ``hybrid_nav``
imports no PyBullet), a one-line summary and ``metadata["max_episode_steps"]``, the step limit
the env truncates at and Gymnasium's ``TimeLimit`` is registered with. They fill
``registry("task")`` and are registered with Gymnasium on import of ``hybrid_nav``. An env
made with another ``max_steps`` through ``gym.make`` needs ``max_episode_steps=`` too (the
``TimeLimit`` wrapper cuts at the registered limit); :func:`make_env` returns the unwrapped env.

==================================  ==========================================================
``hybrid_nav/Approach-v0``          :class:`hybrid_nav.tasks.navigation.ApproachEnv`
``hybrid_nav/Dock-v0``              :class:`hybrid_nav.tasks.navigation.DockEnv`
``hybrid_nav/Reach-v0``             :class:`hybrid_nav.tasks.arm.ReachEnv`
``hybrid_nav/Grasp-v0``             :class:`hybrid_nav.tasks.arm.GraspEnv`
``hybrid_nav/ReachEE-v0``           :class:`hybrid_nav.tasks.ee_target.ReachEEEnv`
``hybrid_nav/Push-v0``              :class:`hybrid_nav.tasks.ee_target.PushEnv`
``hybrid_nav/Push-v1``              :class:`hybrid_nav.tasks.ee_target.PushV1Env`
``hybrid_nav/PointMass-v0``         :class:`hybrid_nav.tasks.pointmass.PointMassEnv`
``hybrid_nav/ThesisReach-v0``       :class:`hybrid_nav.tasks.thesis_reach.ThesisReachEnv`
``hybrid_nav/ThesisGrasp-v0``       :class:`hybrid_nav.tasks.thesis_grasp.ThesisGraspEnv`
``hybrid_nav/Homing-v0``            :class:`hybrid_nav.tasks.homing.HomingEnv`
``hybrid_nav/ApproachPanTilt-v0``   :class:`hybrid_nav.tasks.pan_tilt.ApproachPanTiltEnv`
==================================  ==========================================================

Every env takes ``render_mode="rgb_array"``; ``render()`` then shows the scene from a
third-person camera (``render_camera="scene"``, the default) or what the robot's own camera
sees (``render_camera="robot"``).
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

from hybrid_nav import registry as _registry
from hybrid_nav.registry import Spec


def _task(env_id: str, entry_point: str, max_episode_steps: int, summary: str) -> Spec:
    return Spec(
        "task",
        env_id,
        entry_point,
        summary=summary,
        metadata={"max_episode_steps": max_episode_steps},
    )


TASK_SPECS: tuple[Spec, ...] = (
    _task(
        "hybrid_nav/Approach-v0",
        "hybrid_nav.tasks.navigation:ApproachEnv",
        600,
        "Phase II: from the landmark in sight to the docking zone",
    ),
    _task(
        "hybrid_nav/Dock-v0",
        "hybrid_nav.tasks.navigation:DockEnv",
        300,
        "Phase III: from the staging area to docked square at the table",
    ),
    _task(
        "hybrid_nav/Reach-v0",
        "hybrid_nav.tasks.arm:ReachEnv",
        100,
        "Docked arm: reach a sampled point with the grasp target (joint deltas)",
    ),
    _task(
        "hybrid_nav/Grasp-v0",
        "hybrid_nav.tasks.arm:GraspEnv",
        400,
        "Docked arm: grasp the perceived can and lift it 5 cm",
    ),
    _task(
        "hybrid_nav/ReachEE-v0",
        "hybrid_nav.tasks.ee_target:ReachEEEnv",
        50,
        "Docked arm, goal-conditioned: move the end effector to a goal (seed 003 reach)",
    ),
    _task(
        "hybrid_nav/Push-v0",
        "hybrid_nav.tasks.ee_target:PushEnv",
        50,
        "Docked arm, goal-conditioned: push a marked block to a goal (seed 003, thesis)",
    ),
    _task(
        "hybrid_nav/Push-v1",
        "hybrid_nav.tasks.ee_target:PushV1Env",
        50,
        "Push-v0 with a delta action and the marker's age in the observation",
    ),
    _task(
        "hybrid_nav/PointMass-v0",
        "hybrid_nav.tasks.pointmass:PointMassEnv",
        1800,
        "Seed 001's point mass between walls with a bar in the middle",
    ),
    _task(
        "hybrid_nav/ThesisReach-v0",
        "hybrid_nav.tasks.thesis_reach:ThesisReachEnv",
        250,
        "Seed 004's reach of the docked arm",
    ),
    _task(
        "hybrid_nav/ThesisGrasp-v0",
        "hybrid_nav.tasks.thesis_grasp:ThesisGraspEnv",
        250,
        "Seed 004's grasp of the docked arm",
    ),
    _task(
        "hybrid_nav/Homing-v0",
        "hybrid_nav.tasks.homing:HomingEnv",
        500,
        "Seed 002's visual homing from colour histograms (discrete actions)",
    ),
    _task(
        "hybrid_nav/ApproachPanTilt-v0",
        "hybrid_nav.tasks.pan_tilt:ApproachPanTiltEnv",
        600,
        "The approach seen through a pan/tilt camera (the modular actor-critic)",
    ),
)
"""The package's tasks, one registry record each."""

ENVS: MappingProxyType[str, Spec] = MappingProxyType({s.name: s for s in TASK_SPECS})
"""Gymnasium id -> its task spec."""

TASK_IDS = {
    "approach": "hybrid_nav/Approach-v0",
    "dock": "hybrid_nav/Dock-v0",
    "reach": "hybrid_nav/Reach-v0",
    "grasp": "hybrid_nav/Grasp-v0",
    "push": "hybrid_nav/Push-v0",
    "pointmass": "hybrid_nav/PointMass-v0",
    "homing": "hybrid_nav/Homing-v0",
}
"""A phase or learner task name -> the Gymnasium id of its task."""


def register_task_specs() -> None:
    """Register :data:`TASK_SPECS` in ``registry("task")`` (the ``BUILTINS`` entry; idempotent,
    imports nothing)."""
    reg = _registry.registry("task")
    for spec in TASK_SPECS:
        reg.register(spec)


_BUILTIN = "hybrid_nav.tasks:register_task_specs"
_registry.BUILTINS["task"] = tuple(dict.fromkeys((*_registry.BUILTINS.get("task", ()), _BUILTIN)))
_registry.configure("task", (_BUILTIN,))


def register_envs() -> None:
    """Register every task of ``registry("task")`` with Gymnasium, with its
    ``max_episode_steps`` (idempotent; the env modules load on ``gym.make``)."""
    import gymnasium as gym

    for spec in _registry.registry("task"):
        if spec.name not in gym.registry:
            steps = spec.metadata.get("max_episode_steps")
            gym.register(
                id=spec.name,
                entry_point=spec.entry_point,
                max_episode_steps=int(steps) if steps is not None else None,
                kwargs=dict(spec.kwargs),
            )


WORLD_KWARG = {
    "approach": "scenario",
    "dock": "scenario",
    "reach": "world_spec",
    "grasp": "world_spec",
    "push": "world_spec",
    "homing": "scenario",
}
"""The constructor keyword each task takes its world under (tasks without a world: absent)."""


def make_env(task: str, world: Any = None, env_id: str | None = None, **kwargs: Any) -> Any:
    """The unwrapped Gymnasium env of ``task`` (``approach``, ``dock``, ...), on ``world`` (a
    :class:`~hybrid_nav.scenario.WorldSpec`) when given and the task has a world. ``env_id``
    picks a learner's own variant of the task (e.g. ``hybrid_nav/ReachEE-v0`` for ``reach``)."""
    import warnings

    import gymnasium as gym

    register_envs()
    if world is not None and task in WORLD_KWARG:
        kwargs[WORLD_KWARG[task]] = world
    env_id = env_id or TASK_IDS[task]
    with warnings.catch_warnings():
        if env_id == "hybrid_nav/Push-v0":  # the thesis's, kept beside Push-v1 on purpose
            warnings.filterwarnings("ignore", message=".*is out of date.*")
        return gym.make(env_id, **kwargs).unwrapped
