"""The Python API for notebooks and scripts: load a scenario, run it, watch it tick, make an env.

::

    import hybrid_nav

    scenario = hybrid_nav.load_scenario("lecture")          # a packaged name, a path or a dict
    results = hybrid_nav.run(scenario, episodes=2, seed=0, on_tick=print)
    print(results.success_rate, results.episodes[0]["failure"])
    env = hybrid_nav.make_env("dock")                       # a Gymnasium env

:func:`run` is what ``hybrid-nav run`` calls (:func:`hybrid_nav.runner.run_scenario`): the same
episodes, seeds and results.json. The page ``docs/python-api.md`` is the guide.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hybrid_nav.runner.episode import Tick, TickSensors
from hybrid_nav.scenario import Scenario, ScenarioError, parse_scenario
from hybrid_nav.scenario import load_scenario as _load_file
from hybrid_nav.success import SuccessCondition, SuccessParams, Truth, success_condition


def load_scenario(scenario: str | Path | Mapping[str, Any] | Scenario) -> Scenario:
    """A validated scenario from a packaged name (``"lecture"``), a YAML path or a dict.

    Args:
        scenario: a name shipped in the package, a path to a YAML file, the scenario's data as
            a mapping (as YAML would load it), or an already loaded :class:`Scenario`.

    Returns:
        The :class:`~hybrid_nav.scenario.Scenario` (its tree, controllers and success conditions
        checked, as ``hybrid-nav validate`` checks them).

    Raises:
        ScenarioError: one line naming the file (``<memory>`` for a dict), key path and line.
    """
    from hybrid_nav.behaviours import scenario_tree

    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, Mapping):
        loaded = parse_scenario(dict(scenario), "<memory>")
    elif isinstance(scenario, str | Path):
        loaded = _load_file(scenario)
    else:
        raise ScenarioError(
            f"<memory>: expected a scenario name, path or mapping, got {type(scenario).__name__}"
        )
    scenario_tree(loaded)  # the tree's mistakes now, not at the first episode
    return loaded


@dataclass(frozen=True)
class Results:
    """A run's results: what ``results.json`` holds.

    Attributes:
        scenario: the scenario's name.
        success_rate: the fraction of episodes that met the success rule.
        success_rule: the conditions scored (``[{name, params}]``, all must hold).
        episodes: one dict per episode, the fields of results.json (``index``, ``seed``,
            ``success``, ``failure``, ``failure_detail``, ``phases``, ``sim_seconds``, ...).
        out: the folder the outputs were written to (None without ``out``).
        checkpoints: phase -> checkpoint file of controllers that learned online.
        complete: whether every requested episode was run (false for a stopped run).
        episodes_requested: how many episodes the run was asked for.
    """

    scenario: str
    success_rate: float
    success_rule: list[dict[str, Any]]
    episodes: list[dict[str, Any]]
    out: Path | None = None
    checkpoints: dict[str, str] = field(default_factory=dict)
    complete: bool = True
    episodes_requested: int | None = None

    @property
    def successes(self) -> int:
        """How many episodes succeeded."""
        return sum(1 for e in self.episodes if e["success"])

    def __len__(self) -> int:
        return len(self.episodes)

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return iter(self.episodes)

    def as_dict(self) -> dict[str, Any]:
        """The results document (as results.json)."""
        requested = (
            len(self.episodes) if self.episodes_requested is None else self.episodes_requested
        )
        doc: dict[str, Any] = {
            "scenario": self.scenario,
            "complete": self.complete,
            "episodes_requested": requested,
            "episodes_done": len(self.episodes),
            "success_rule": self.success_rule,
            "success_rate": self.success_rate,
            "episodes": self.episodes,
        }
        if self.checkpoints:
            doc["checkpoints"] = dict(self.checkpoints)
        return doc


def run(
    scenario: str | Path | Mapping[str, Any] | Scenario,
    episodes: int | None = 1,
    seed: int | None = 0,
    out: str | Path | None = None,
    on_tick: Callable[[Tick], Any] | None = None,
    *,
    episode: int | None = None,
    progress: bool = False,
    gui: bool = False,
) -> Results:
    """Run a scenario's episodes in PyBullet and return their results.

    Args:
        scenario: anything :func:`load_scenario` takes.
        episodes: how many episodes (None: the scenario's ``episodes``).
        seed: the run's base seed (None: the scenario's); episode ``i`` runs with
            ``hybrid_nav.runner.episode.episode_seeds(seed, n)[i]``, as ``hybrid-nav run``.
        out: a folder to write results.json, ticks.jsonl, the tree and the figures into
            (None: nothing is written).
        on_tick: called after every tree tick with a :class:`~hybrid_nav.runner.episode.Tick`
            (sim time, the tree root, a blackboard snapshot, the robot's sensor readings).
        episode: rerun only this episode of the run (its own seed), as ``run --episode I``.
        progress: show a progress bar on stderr.
        gui: open a PyBullet window.

    Returns:
        :class:`Results`.

    Raises:
        ScenarioError: the scenario is invalid (one line).
    """
    from hybrid_nav.errors import UsageError
    from hybrid_nav.runner import run_scenario

    loaded = load_scenario(scenario)
    if episodes is not None and (isinstance(episodes, bool) or int(episodes) < 1):
        raise UsageError(f"episodes={episodes!r}: expected a positive integer")
    if episode is not None and int(episode) < 0:
        raise UsageError(f"episode={episode!r}: expected an episode index, 0 or more")
    out_dir = Path(out) if out is not None else None
    doc = run_scenario(
        loaded,
        episodes=episodes,
        seed=seed,
        out=out_dir,
        gui=gui,
        progress=progress,
        record_ticks=out_dir is not None,
        plots=out_dir is not None,
        on_tick=on_tick,
        episode=episode,
    )
    return Results(
        doc["scenario"],
        doc["success_rate"],
        doc["success_rule"],
        doc["episodes"],
        out_dir,
        dict(doc.get("checkpoints", {})),
        bool(doc["complete"]),
        int(doc["episodes_requested"]),
    )


def make_env(task: str, **kwargs: Any) -> Any:
    """A Gymnasium environment of a task.

    Args:
        task: a phase task (``approach``, ``dock``, ``reach``, ``grasp``, ``homing``, ...;
            ``hybrid_nav.tasks.TASK_IDS``) or a registered Gymnasium id (``hybrid_nav/Dock-v0``
            or ``Dock-v0``).
        **kwargs: the env's keyword arguments; ``world`` may be a ``WorldSpec`` or anything
            :func:`load_scenario` takes (its world is used), ``env_id`` picks a learner's
            variant of a phase task (:func:`hybrid_nav.tasks.make_env`).

    Returns:
        The ``gymnasium.Env`` (a phase task's unwrapped, as :func:`hybrid_nav.tasks.make_env`;
        an id's as ``gymnasium.make`` wraps it).

    Raises:
        UsageError: an unknown task or id (one line).
    """
    import gymnasium

    from hybrid_nav.errors import UsageError
    from hybrid_nav.tasks import TASK_IDS, register_envs
    from hybrid_nav.tasks import make_env as make_task_env

    world = kwargs.get("world")
    if isinstance(world, str | Path | Mapping | Scenario):
        kwargs["world"] = load_scenario(world).world
    if task in TASK_IDS:
        return make_task_env(task, **kwargs)
    register_envs()
    env_id = task if task in gymnasium.registry else f"hybrid_nav/{task}"
    if env_id not in gymnasium.registry:
        raise UsageError(
            f"make_env: unknown task '{task}'; expected one of "
            f"{', '.join(sorted(TASK_IDS))} or a Gymnasium id"
        )
    return gymnasium.make(env_id, **kwargs)


__all__ = [
    "Results",
    "SuccessCondition",
    "SuccessParams",
    "Tick",
    "TickSensors",
    "Truth",
    "load_scenario",
    "make_env",
    "run",
    "success_condition",
]
