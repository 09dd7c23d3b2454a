"""Episode loop, recording (results.json, ticks.jsonl), tree dumps and plots.

``run_scenario(scenario, episodes, seed, out)`` runs the episodes of a loaded scenario and
writes the outputs to ``out`` (see :mod:`hybrid_nav.runner.recording`); with ``plots`` also
``timeline_I.png`` (phases over time) and ``path_I.png`` (the robot's path from above, coloured
by phase, faults marked) per episode. The CLI's ``run`` and :func:`hybrid_nav.api.run` both come
here.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hybrid_nav.scenario import Scenario

if TYPE_CHECKING:
    from hybrid_nav.runner.executor import Executor


def run_scenario(scenario: Scenario, episodes: int | None = None, seed: int | None = None,
                 out: str | Path | None = None, gui: bool = False, progress: bool = True,
                 record_ticks: bool = True, plots: bool = True,
                 on_tick: Callable[[Any], Any] | None = None,
                 episode: int | None = None, executor: Executor | None = None,
                 ) -> dict[str, Any]:
    """Run the episodes of ``scenario`` and return the results document (results.json's).

    Args:
        scenario: a loaded scenario.
        episodes: how many (default: the scenario's ``episodes``).
        seed: the run's base seed (default: the scenario's); episode ``i`` runs with
            ``episode_seeds(seed, n)[i]``.
        out: with a folder, write every output there (results.json after every episode).
        gui: open a PyBullet window.
        progress: show a progress bar on stderr.
        record_ticks: keep the per-tick records (``ticks.jsonl``).
        plots: write the per-episode timeline and path figures (with ``out``).
        on_tick: called with a :class:`hybrid_nav.runner.episode.Tick` after every tree tick.
        episode: rerun only episode ``episode`` of the run, with its own seed (to reproduce a
            failure); the document then holds that one episode, with its ``index``. (A
            controller learning online starts from its checkpoint, not from what the run's
            earlier episodes taught it.)
        executor: where the episodes run (:mod:`hybrid_nav.runner.executor`; default: one
            after another in this process). The results do not depend on it.

    Returns:
        ``{scenario, success_rule, success_rate, episodes}`` (and ``checkpoints`` of
        controllers that learned online).

    Raises:
        UsageError: ``gui`` without a display (no ``DISPLAY`` on Linux); more than one
            worker for a controller that learns online across episodes.
    """
    check_display(gui)
    from tqdm import tqdm

    from hybrid_nav.behaviours import scenario_tree
    from hybrid_nav.runner.episode import episode_seeds
    from hybrid_nav.runner.executor import EpisodeJob, InProcessExecutor, check_parallel
    from hybrid_nav.runner.plots import write_timeline, write_top_path
    from hybrid_nav.runner.recording import (
        results_document,
        write_results,
        write_ticks,
        write_tree_files,
    )

    n = scenario.episodes if episodes is None else int(episodes)
    base_seed = scenario.seed if seed is None else int(seed)
    seeds = list(enumerate(episode_seeds(base_seed, n)))
    if episode is not None:  # episode_seeds is prefix-stable: seed i does not depend on n
        if episode < 0:
            raise ValueError(f"episode index {episode}: expected 0 or more")
        seeds = [(episode, episode_seeds(base_seed, episode + 1)[episode])]
        n = 1
    if executor is not None:
        check_parallel(scenario, executor.workers)
    out_dir = Path(out) if out is not None else None
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        write_tree_files(scenario_tree(scenario), out_dir)
    results: list[dict[str, Any]] = []
    ticks: list[dict[str, Any]] = []
    successes = 0
    bar = tqdm(total=n, desc=scenario.name, unit="ep", disable=not progress, file=sys.stderr,
               dynamic_ncols=True)
    kept: dict[str, Any] = {}  # controllers learning across the episodes of this run
    rule: list[dict[str, Any]] = []
    if executor is None:
        executor = InProcessExecutor(kept=kept, gui=gui, on_tick=on_tick)
    jobs = [EpisodeJob(scenario, s, i, record_ticks=record_ticks,
                       top_view=plots and out_dir is not None) for i, s in seeds]
    try:
        for done, outcome in enumerate(executor.imap(jobs)):
            res, i = outcome.result, outcome.job.index
            rule = res.rule or rule
            results.append(res.as_dict())
            ticks.extend(res.ticks)
            successes += int(res.success)
            if out_dir is not None:
                save_learned(kept, out_dir)  # after every episode: an interrupted run keeps it
                write_results(out_dir, results_document(scenario.name, results, rule))
                if record_ticks:
                    write_ticks(out_dir, ticks)
                if plots and outcome.ran:
                    write_timeline(out_dir / f"timeline_{i}.png", results[-1], scenario.name)
                    write_top_path(out_dir / f"path_{i}.png", results[-1], res.path,
                                   res.top_view, scenario.world.arena.size, scenario.name)
            bar.set_postfix(success=f"{successes}/{done + 1}", last=res.failure or "ok",
                            rtf=f"{res.real_time_factor:.1f}")
            bar.update(1)
    finally:
        bar.close()
    doc = results_document(scenario.name, results, rule)
    if out_dir is not None:
        saved = save_learned(kept, out_dir)
        if saved:
            doc["checkpoints"] = saved
            write_results(out_dir, doc)
    return doc


def check_display(gui: bool) -> None:
    """A PyBullet window needs a display: ``gui`` on Linux without ``DISPLAY`` is a one-line
    :class:`~hybrid_nav.errors.UsageError`."""
    import os

    from hybrid_nav.errors import UsageError

    if gui and sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        raise UsageError("--gui: no display (DISPLAY is not set); run without --gui, or set "
                         "DISPLAY (e.g. under xvfb-run)")


def save_learned(kept: dict[str, Any], out_dir: Path) -> dict[str, str]:
    """Write the checkpoint of every controller that learned online during the run into
    ``out_dir`` (``LEARNER_PHASE.npz``); returns phase -> file."""
    if not kept:
        return {}
    from hybrid_nav.neural.controller import online_checkpoint_name

    saved = {}
    for phase, ctrl in sorted(kept.items()):
        if getattr(ctrl, "learning", False):
            path = out_dir / online_checkpoint_name(ctrl.name, phase)
            ctrl.save(path)
            saved[phase] = str(path)
    return saved
