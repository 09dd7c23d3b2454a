"""The ``sb3`` controller: a Stable-Baselines3 model as the controller of the phase it was
trained on.

A policy trained with SB3 on a phase's Gymnasium task (``hybrid_nav/Approach-v0`` or
``ApproachPanTilt-v0`` for ``approach``, ``Dock-v0`` for ``dock``, ``Reach-v0`` for ``reach``,
``Grasp-v0`` for ``grasp``) runs unchanged in the tree and in ``hybrid-nav eval``::

    controllers:
      dock: {name: sb3, path: results/ppo_dock.zip, algo: PPO}

    hybrid-nav eval dock --controller sb3 --checkpoint results/ppo_dock.zip

It acts on the observation only (the phase's encoding of the robot's own sensors, the numbers
its task gave it in training), greedily (``predict(obs, deterministic=True)``).

Validating reads the model zip's ``data`` entry (its pickled observation and action spaces)
without importing SB3 or torch and without building a world: a missing file, a file that is no
SB3 model zip, an unknown ``algo`` or spaces that do not fit the phase's task are one line. SB3
and torch are imported when the controller is built. SB3 is the optional extra
``hybrid_nav[sb3]``. The spaces are unpickled, as SB3's own ``load`` does: a model file runs
code when read, so name only files you trust.

A relative ``path`` is relative to the current working directory.
"""

from __future__ import annotations

import base64
import json
import pickle
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from hybrid_nav.controllers.base import ChoiceError, ControlContext, Controller, ControllerParams
from hybrid_nav.errors import CheckpointError
from hybrid_nav.sensing.phases import GRASP, PHASE_TASKS

ALGOS: tuple[str, ...] = ("PPO", "SAC", "TD3", "DQN", "A2C", "DDPG")
"""The SB3 algorithms a model may come from (``stable_baselines3.<ALGO>``)."""


class SB3Error(ValueError):
    """A model file that cannot be used (``loc``: the parameter it concerns)."""

    def __init__(self, loc: str, msg: str) -> None:
        super().__init__(msg)
        self.loc, self.msg = loc, msg


@dataclass(frozen=True)
class ModelInfo:
    """What a model zip says about itself, read without SB3 or torch."""

    path: Path
    observation_space: Any
    action_space: Any
    algo: str | None
    """The algorithm the stored data points to (None when it cannot tell)."""


def resolve(path: str) -> Path:
    """``path`` (``~`` expanded; relative to the current working directory)."""
    return Path(path).expanduser().resolve()


def _space(data: dict[str, Any], key: str, where: Path) -> Any:
    entry = data.get(key)
    if not isinstance(entry, dict) or ":serialized:" not in entry:
        raise SB3Error(
            "path", f"{where}: not a Stable-Baselines3 model zip (no {key} in its 'data' entry)"
        )
    try:
        return pickle.loads(base64.b64decode(entry[":serialized:"].encode()))
    except Exception as exc:  # noqa: BLE001 - whatever a foreign pickle raises is the file's
        raise SB3Error(
            "path",
            f"{where}: its {key} does not load ({type(exc).__name__}: {exc})".splitlines()[0],
        ) from None


def _infer_algo(data: dict[str, Any]) -> str | None:
    module = str((data.get("policy_class") or {}).get("__module__", ""))
    if module.startswith("stable_baselines3.sac"):
        return "SAC"
    if module.startswith("stable_baselines3.dqn"):
        return "DQN"
    if module.startswith("stable_baselines3.td3"):
        ddpg = data.get("policy_delay") == 1 and data.get("target_noise_clip") == 0.0
        return "DDPG" if ddpg else "TD3"
    if module.startswith("stable_baselines3.common"):
        return "PPO" if "clip_range" in data else "A2C" if "n_steps" in data else None
    return None


def read_model(path: str) -> ModelInfo:
    """The spaces and algorithm of the SB3 model zip at ``path`` (no SB3, no torch).

    Raises:
        SB3Error: no such file, or not an SB3 model zip (one line naming the file).
    """
    where = resolve(path)
    if not where.is_file():
        raise SB3Error("path", f"no such model file '{path}' ({where})")
    try:
        with zipfile.ZipFile(where) as zf:
            raw = zf.read("data")
        data = json.loads(raw)
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, UnicodeDecodeError, OSError):
        raise SB3Error(
            "path",
            f"{where}: not a Stable-Baselines3 model zip (expected a zip "
            "with a JSON 'data' entry, as model.save writes)",
        ) from None
    if not isinstance(data, dict):
        raise SB3Error("path", f"{where}: not a Stable-Baselines3 model zip")
    return ModelInfo(
        where,
        _space(data, "observation_space", where),
        _space(data, "action_space", where),
        _infer_algo(data),
    )


# ------------------------------------------------------------------------------ spaces
def describe_space(space: Any) -> str:
    """A short description of a Gymnasium space (type, shape, dtype, uniform bounds)."""
    from gymnasium import spaces

    if isinstance(space, spaces.Dict):
        return (
            "Dict(" + ", ".join(f"{k}: {describe_space(v)}" for k, v in space.spaces.items()) + ")"
        )
    if isinstance(space, spaces.Box):
        lo, hi = np.unique(space.low), np.unique(space.high)
        bounds = f" in [{lo[0]:g}, {hi[0]:g}]" if len(lo) == 1 and len(hi) == 1 else ""
        return f"Box{tuple(space.shape)} {space.dtype}{bounds}"
    if isinstance(space, spaces.Discrete):
        return f"Discrete({int(space.n)})"
    return type(space).__name__


def spaces_match(a: Any, b: Any) -> bool:
    """Whether two spaces are the same (type, shape, dtype, bounds; dicts key by key)."""
    from gymnasium import spaces

    if type(a) is not type(b):
        return False
    if isinstance(a, spaces.Dict):
        return a.spaces.keys() == b.spaces.keys() and all(
            spaces_match(a[k], b[k]) for k in a.spaces
        )
    if isinstance(a, spaces.Box):
        return (
            a.shape == b.shape
            and a.dtype == b.dtype
            and np.allclose(a.low, b.low)
            and np.allclose(a.high, b.high)
        )
    if isinstance(a, spaces.Discrete):
        return int(a.n) == int(b.n) and int(a.start) == int(b.start)
    return bool(a == b)


def phase_task(phase: str, info: ModelInfo) -> Any:
    """The :class:`~hybrid_nav.sensing.phases.PhaseTask` of ``phase`` whose spaces the model's
    are; :class:`SB3Error` saying what the phase expects when none is."""
    tasks = PHASE_TASKS.get(phase, ())
    for task in tasks:
        obs, act = task.spaces()
        if spaces_match(info.observation_space, obs) and spaces_match(info.action_space, act):
            return task
    expected = (
        " or ".join(
            f"observation {describe_space(t.spaces()[0])} "
            f"and action {describe_space(t.spaces()[1])} ({t.env_id})"
            for t in tasks
        )
        or "a phase with a task"
    )
    raise SB3Error(
        "path",
        f"{info.path}: the model's observation "
        f"{describe_space(info.observation_space)} and action "
        f"{describe_space(info.action_space)} do not fit the {phase} "
        f"phase; expected {expected}",
    )


def check_model(phase: str, path: str, algo: str | None) -> tuple[ModelInfo, Any, str]:
    """Read the model at ``path`` and check it against ``phase`` and ``algo`` (no SB3, no
    torch, no world). Returns the model's info, its phase task and the algorithm to load it
    with; raises :class:`SB3Error`."""
    if algo is not None and algo.upper() not in ALGOS:
        raise SB3Error("algo", f"unknown algo '{algo}'; expected one of {', '.join(ALGOS)}")
    info = read_model(path)
    task = phase_task(phase, info)
    name = algo.upper() if algo is not None else info.algo
    if name is None:
        raise SB3Error(
            "algo",
            f"{info.path}: cannot tell which algorithm saved the model; "
            f"set algo to one of {', '.join(ALGOS)}",
        )
    if (
        algo is not None
        and info.algo is not None
        and name != info.algo
        and {name, info.algo} not in ({"TD3", "DDPG"},)
    ):
        raise SB3Error("algo", f"{info.path}: the model was saved by {info.algo}, not {name}")
    return info, task, name


# ------------------------------------------------------------------------------ the controller
class SB3Controller(Controller):
    """A Stable-Baselines3 model acting on the phase's observation (module docstring)."""

    class Params(ControllerParams):
        path: str = Field(
            description="the SB3 model zip (model.save), relative to the current working directory"
        )
        algo: str | None = Field(
            None,
            description="the SB3 algorithm that saved it: PPO, SAC, "
            "TD3, DQN, A2C or DDPG (default: read from "
            "the zip)",
        )

    name = "sb3"
    persistent = True
    """Loaded once per run (the model does not change; its episodes each reset it)."""

    @classmethod
    def check_params(cls, phase: str, name: str, params: ControllerParams) -> None:
        p: Any = params
        try:
            check_model(phase, p.path, p.algo)
        except SB3Error as exc:
            raise ChoiceError((exc.loc,), exc.msg, checkpoint=exc.loc == "path") from None

    def __init__(self, path: str, algo: str | None = None) -> None:
        try:
            self.info, self.task, self.algo = check_model(self.phase, path, algo)
        except SB3Error as exc:
            raise CheckpointError(exc.msg) from None
        self.path = self.info.path
        self.spec = self.task.spec
        """The encoding the tree hands it (the approach's own or the pan/tilt camera's)."""
        self.env_id = self.task.env_id
        """The task it was trained on (``hybrid-nav eval`` runs it)."""
        self.steps = 0
        """Actions taken since it was built (over every episode)."""
        self.model = self._load()

    def _load(self) -> Any:
        try:
            import stable_baselines3
        except ImportError:
            raise CheckpointError(
                f"{self.path}: the sb3 controller needs Stable-Baselines3 "
                "(pip install 'hybrid_nav[sb3]')"
            ) from None
        cls = getattr(stable_baselines3, self.algo)
        return cls.load(str(self.path), device="cpu")

    def act(self, obs: Any) -> np.ndarray:
        action, _ = self.model.predict(obs, deterministic=True)
        self.steps += 1
        action = np.asarray(action, dtype=np.float32)
        return self.spec.clip_action(action) if self.spec is not None else action


class SB3Approach(SB3Controller):
    """An SB3 model trained on Approach-v0 (or ApproachPanTilt-v0) as the approach controller."""

    phase = "approach"


class SB3Dock(SB3Controller):
    """An SB3 model trained on Dock-v0 as the dock controller."""

    phase = "dock"


class SB3Reach(SB3Controller):
    """An SB3 model trained on Reach-v0 as the reach controller."""

    phase = "reach"


class SB3Grasp(SB3Controller):
    """An SB3 model trained on Grasp-v0 as the grasp controller.

    In the tree it first moves the wrist camera to Grasp-v0's look pose and perceives the can
    (:class:`~hybrid_nav.sensing.grasp_stage.PerceivedGraspStage`, shared with the learned
    grasp controller; its look is Grasp-v0's reset's), then acts on
    :data:`~hybrid_nav.sensing.phases.GRASP`'s encoding of the joints, the gripper and that
    perceived can. Done after ``max_steps`` control periods or once the gripper senses a hold
    with the hand risen 5 cm (forward kinematics) for ``hold_s``; ``CAN_NOT_SEEN`` when the
    look finds no can. An already encoded observation (in Grasp-v0) is passed through.
    """

    phase = "grasp"

    class Params(SB3Controller.Params):
        max_steps: int = Field(
            250, description="control periods (20 Hz) the model acts for after the look"
        )
        hold_s: float = Field(1.0, description="a sensed hold-and-lift this long ends the grasp")

    def __init__(
        self, path: str, algo: str | None = None, max_steps: int = 250, hold_s: float = 1.0
    ) -> None:
        super().__init__(path, algo)
        # the grasp look needs pinocchio and OMPL: only a grasp controller loads them
        from hybrid_nav.sensing.grasp_stage import PerceivedGraspStage

        self.max_steps, self.hold_s = int(max_steps), float(hold_s)
        self.stage = PerceivedGraspStage(GRASP)
        """The look, the perceived can, the encoding and the sensed hold."""

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        self.stage.reset()

    @property
    def done(self) -> bool:
        return self.stage.done(self.max_steps, self.hold_s)

    @property
    def failure(self) -> str | None:
        return self.stage.failure

    def act(self, obs: Any) -> np.ndarray:
        action, encoded = self.stage.step(obs, getattr(self, "context", None))
        if action is not None:
            return action
        return super().act(np.asarray(encoded, dtype=np.float32))
