"""The learned controller: any registered learner (``registry("learner")``), as a controller of
the phases it trains on, behind the controller registry.

A learner whose ``tasks`` include a phase with a :class:`~hybrid_nav.sensing.phases.PhaseSpec`
(``approach``, ``dock``) is the controller of that phase under the learner's name. In a
scenario::

    controllers: {approach: actor_critic}          # the checkpoint shipped in the package
    controllers:
      approach: {name: actor_critic, checkpoint: out/ac/checkpoint.npz, learning: true}

The checkpoint must be one of this learner, for this phase, trained on the phase's observation
layout (its hash is stored), else a one-line :class:`~hybrid_nav.errors.CheckpointError`.

With ``learning: true`` the learner keeps learning while the tree runs, as the lecture's robots
learned in place: every step it observes the transition from its last observation, with the
reward sensed by the robot itself (:meth:`PhaseSpec.sensed_reward`, or the learner's own
``sensed_reward(obs, next_obs) -> (reward, goal)``: never ground truth); reaching the sensed
goal ends a learning episode, and so does leaving the phase. The controller then lives for the
whole run (not rebuilt each episode) and ``hybrid-nav run`` writes its updated checkpoint into
``--out`` (:func:`online_checkpoint_name`).

A learner whose tasks include ``grasp`` is a grasp controller
(:class:`LearnedGraspController`): it first moves the wrist camera to the look pose and
perceives the can (:class:`~hybrid_nav.sensing.grasp.LookStage`, the step ``ik`` uses),
then acts on :data:`~hybrid_nav.sensing.phases.GRASP`'s encoding of the joints, the gripper and
that perceived can, exactly as in ``hybrid_nav/Grasp-v0`` (which starts at the same look pose).

Listing the learned controllers reads each learner's ``tasks`` from its registry spec (without
importing it), so ``validate``, ``tree`` and ``behaviours`` import no torch.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from hybrid_nav.controllers.base import (
    ChoiceError,
    ControlContext,
    Controller,
    ControllerParams,
)
from hybrid_nav.errors import CheckpointError, ConfigError
from hybrid_nav.neural.base import (
    Transition,
    config_from_dict,
    learner_class,
    learner_summary,  # noqa: F401 - re-exported (listing)
    learner_tasks,
)
from hybrid_nav.neural.checkpoint import (
    Checkpoint,
    load_checkpoint,
    save_checkpoint,
    shipped_checkpoint,
)
from hybrid_nav.registry import Spec, registry
from hybrid_nav.sensing.phases import PHASE_SPECS, VARIANT_SPECS, phase_spec


def learned_controller_specs() -> list[Spec]:
    """A ``controller`` spec per (learner, phase) for every phase with a PhaseSpec a registered
    learner trains on (the controller registry's derived entries, see
    :data:`hybrid_nav.registry.DERIVED`). Nothing is imported but the task specs."""
    out = []
    for lspec in registry("learner"):
        for phase in learner_tasks(lspec.name):
            if phase not in PHASE_SPECS:
                continue
            cls = LearnedGraspController if phase == "grasp" else LearnedController
            out.append(
                Spec(
                    "controller",
                    lspec.name,
                    cls,
                    phases=(phase,),
                    summary=f"learner {lspec.name}: {lspec.summary}".rstrip(": "),
                    source=lspec.source,
                    kwargs={"learner": lspec.name, "phase": phase},
                )
            )
    return out


def online_checkpoint_name(learner: str, phase: str) -> str:
    """The file ``hybrid-nav run`` writes a learning controller's checkpoint to (in ``--out``);
    the shipped checkpoints are named the same way."""
    return f"{learner}_{phase}.npz"


def learner_spec(learner: str, phase: str) -> Any:
    """The :class:`~hybrid_nav.sensing.phases.PhaseSpec` learner ``learner`` sees ``phase`` through:
    its own variant (``Learner.phase_specs``), else the phase's."""
    variant = dict(getattr(learner_class(learner), "phase_specs", {}) or {}).get(phase)
    return VARIANT_SPECS[variant] if variant else phase_spec(phase)


def read_checkpoint(learner: str, phase: str, path: str | Path | None) -> Checkpoint:
    """The checkpoint at ``path`` (default: the shipped one), checked for ``learner``,
    ``phase``, the learner's observation layout of the phase and a config it accepts."""
    spec = learner_spec(learner, phase)
    path = Path(path) if path is not None else shipped_checkpoint(learner, phase)
    ckpt = load_checkpoint(path, learner=learner, phase=phase, obs_layout=spec.obs_layout)
    try:
        cls = learner_class(learner)
        config_from_dict(cls.Config, cls.checkpoint_config(ckpt.config), where=str(path))
    except (ConfigError, TypeError) as exc:
        raise CheckpointError(f"{path}: config does not fit learner '{learner}' ({exc})") from None
    return ckpt


def build_learner(learner: str, phase: str, ckpt: Checkpoint, path: str | Path | None) -> Any:
    """The learner of ``ckpt`` with its weights and state loaded (weights that do not fit the
    learner's config are a CheckpointError naming the file)."""
    cls = learner_class(learner)
    config = config_from_dict(cls.Config, cls.checkpoint_config(ckpt.config), where=str(path))
    agent = cls(config, list(learner_spec(learner, phase).obs_layout), np.random.default_rng(0))
    where = path or f"shipped checkpoint of {learner}"
    try:
        agent.load_state_dict(ckpt.weights)
    except CheckpointError as exc:
        raise CheckpointError(f"{where}: {exc}") from None
    except (KeyError, ValueError, TypeError, IndexError) as exc:
        raise CheckpointError(
            f"{where}: weights do not fit learner '{learner}' ({type(exc).__name__}: {exc})"
        ) from None
    agent.load_extra_state(ckpt.extra.get("learner", {}))
    return agent


class LearnedController(Controller):
    """A trained learner acting greedily (or, when ``learning``, exploring and learning online
    from the sensed reward). See the module docstring."""

    class Params(ControllerParams):
        checkpoint: str | None = Field(
            None, description="Checkpoint file (default: the one shipped in the package)."
        )
        learning: bool = Field(
            False, description="Keep learning online in the tree (the reward sensed by the robot)."
        )
        explore: bool | None = Field(
            None, description="Sample actions as in training (default: when learning)."
        )

    persistent = True

    @classmethod
    def check_params(cls, phase: str, name: str, params: ControllerParams) -> None:
        try:
            path = params.checkpoint  # type: ignore[attr-defined]
            build_learner(name, phase, read_checkpoint(name, phase, path), path)
        except CheckpointError as exc:
            raise ChoiceError(("checkpoint",) if path else (), str(exc), checkpoint=True) from None

    def __init__(
        self,
        learner: str,
        phase: str,
        checkpoint: str | Path | None = None,
        learning: bool = False,
        explore: bool | None = None,
    ) -> None:
        self.name, self.phase = learner, phase
        self.spec = learner_spec(learner, phase)
        """The observation and action it takes (the phase's, or the learner's own variant)."""
        self.env_id = learner_class(learner).task_envs.get(phase)
        """The learner's own variant of the phase's task (``hybrid-nav eval`` runs it)."""
        self.learning = bool(learning)
        self.explore = self.learning if explore is None else bool(explore)
        self.source = checkpoint
        self.ckpt = read_checkpoint(learner, phase, checkpoint)
        self.learner = build_learner(learner, phase, self.ckpt, checkpoint)
        self._reward = getattr(self.learner, "sensed_reward", None) or self.spec.sensed_reward
        self._seeded = False
        self._prev: tuple[np.ndarray, np.ndarray] | None = None
        self._ret = 0.0
        self.online: dict[str, Any] = {"steps": 0, "episodes": 0, "goals": 0, "returns": []}

    # what the tree asks a controller, answered by the learner when it knows (e.g. the
    # actor-critic's search layer going round to find a lost landmark)
    @property
    def searching(self) -> bool:
        return bool(getattr(self.learner, "searching", False))

    @property
    def done(self) -> bool:
        return bool(getattr(self.learner, "done", False))

    @property
    def failure(self) -> str | None:
        return getattr(self.learner, "failure", None)

    def reset(self, context: ControlContext) -> None:
        """The phase starts: a learning episode in progress ends (unfinished), a new one
        begins. The first reset seeds the learner's exploration from the episode's generator."""
        super().reset(context)
        if not self._seeded and context is not None and self.explore:
            seed = int(context.rng.integers(2**63))
            self.learner.rng.bit_generator.state = np.random.default_rng(seed).bit_generator.state
            self._seeded = True
        self._end_episode(success=False)
        self.learner.reset()

    def _end_episode(self, success: bool) -> None:
        if self.learning and self._prev is not None:
            self.learner.end_episode({"is_success": success})
            self.online["episodes"] += 1
            self.online["goals"] += int(success)
            self.online["returns"].append(round(self._ret, 4))
        self._prev, self._ret = None, 0.0

    def act(self, obs: Any) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        if self.learning and self._prev is not None:
            prev_obs, prev_action = self._prev
            reward, goal = self._reward(prev_obs, obs)
            self.learner.observe(
                Transition(
                    prev_obs,
                    prev_action,
                    float(reward),
                    obs,
                    bool(goal),
                    False,
                    {"is_success": bool(goal)},
                )
            )
            self.online["steps"] += 1
            self._ret += float(reward)
            if goal:
                self._end_episode(success=True)
                self.learner.reset()
        action = np.asarray(self.learner.act(obs, explore=self.explore), dtype=np.float32)
        if self.learning:
            self._prev = (obs, action)
        return self.spec.clip_action(action)

    def save(self, path: str | Path) -> None:
        """Write the learner as it is now (with what it learned online) as a checkpoint."""
        c = self.ckpt
        online = {k: v for k, v in self.online.items() if k != "returns"}
        save_checkpoint(
            path,
            Checkpoint(
                learner=self.name,
                phase=self.phase,
                weights=self.learner.state_dict(),
                obs_layout=list(self.spec.obs_layout),
                config=c.config,
                seed=c.seed,
                metrics={**c.metrics, "online": online},
                extra={
                    "learner": self.learner.extra_state(),
                    "online": dict(self.online),
                    "trained_from": str(self.source or "shipped"),
                },
            ),
        )

    def load(self, path: str | Path) -> None:
        fresh = LearnedController(self.name, self.phase, path, self.learning, self.explore)
        self.__dict__.update(fresh.__dict__)


class LearnedGraspController(LearnedController):
    """A learned grasper in the tree (any learner with task ``grasp``).

    The tree hands it the robot's proprioception (q, gripper width, finger forces:
    :func:`hybrid_nav.tasks.arm.grasp_observation`). It moves the hand to the look pose of
    Grasp-v0's episodes (:func:`~hybrid_nav.sensing.grasp.default_look_configuration`)
    with the shared :class:`~hybrid_nav.sensing.grasp.LookStage`, perceives the can with
    the wrist depth camera through its sensor facade, then encodes each observation with
    :data:`~hybrid_nav.sensing.phases.GRASP` and lets the learner act (all but the acting is
    :class:`~hybrid_nav.sensing.grasp_stage.PerceivedGraspStage`, shared with ``sb3``). An
    already encoded observation (in Grasp-v0, whose reset did the look) is passed through as
    it is.

    Done after ``max_steps`` control periods (the thesis: 250 of 50 ms) or once the gripper
    senses a hold with the hand risen 5 cm (forward kinematics) above where it was when the
    hold began, for ``hold_s`` seconds;
    ``CAN_NOT_SEEN`` when the look finds no can.
    """

    class Params(LearnedController.Params):
        max_steps: int = Field(
            250, description="Control periods (20 Hz) the learner acts for after the look."
        )
        hold_s: float = Field(
            1.0,
            description="Sensed hold-and-lift this long ends the grasp (then ``verify_lift`` "
            "checks it).",
        )
        refresh_every: int = Field(
            0,
            description="Look again every this many steps (0: once, at the look pose, as Grasp-v0 "
            "does).",
        )

    def __init__(
        self,
        learner: str,
        phase: str,
        checkpoint: str | Path | None = None,
        learning: bool = False,
        explore: bool | None = None,
        max_steps: int = 250,
        hold_s: float = 1.0,
        refresh_every: int = 0,
    ) -> None:
        super().__init__(learner, phase, checkpoint, learning, explore)
        # the grasp look needs pinocchio and OMPL: only a grasp controller loads them
        from hybrid_nav.sensing.grasp_stage import PerceivedGraspStage

        self.max_steps, self.hold_s = int(max_steps), hold_s
        self.stage = PerceivedGraspStage(self.spec, refresh_every)
        """The look, the perceived can, the encoding and the sensed hold."""

    @property
    def refresh_every(self) -> int:
        """Look again every this many steps (0: once, at the look pose)."""
        return self.stage.refresh_every

    @refresh_every.setter
    def refresh_every(self, n: int) -> None:
        self.stage.refresh_every = int(n)

    @property
    def perceived_can(self) -> np.ndarray | None:
        """The can centre it encodes (arm base frame, m); None before the look or when the look
        found none."""
        return self.stage.can

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        self.stage.reset()

    @property
    def done(self) -> bool:
        return self.stage.done(self.max_steps, self.hold_s) or super().done

    @property
    def failure(self) -> str | None:
        return self.stage.failure or super().failure

    def act(self, obs: Any) -> np.ndarray:
        action, encoded = self.stage.step(obs, getattr(self, "context", None))
        if action is not None:
            return action
        return super().act(encoded)
