"""Episode loop, recording (results.json, ticks.jsonl), tree dumps and plots.

``run_scenario(scenario, episodes, seed, out)`` runs the episodes of a loaded scenario and
writes the outputs to ``out`` (see :mod:`hybrid_nav.runner.recording`); with ``plots`` also
``timeline_I.png`` (phases over time) and ``path_I.png`` (the robot's path from above, coloured
by phase, faults marked) per episode.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from hybrid_nav.scenario import Scenario


def run_scenario(scenario: Scenario, episodes: int | None = None, seed: int | None = None,
                 out: str | Path | None = None, gui: bool = False, progress: bool = True,
                 record_ticks: bool = True, plots: bool = True) -> dict[str, Any]:
    """Run ``episodes`` (default: the scenario's) seeded from ``seed`` (default: the scenario's);
    returns the results document and, with ``out``, writes every output there."""
    from tqdm import tqdm

    from hybrid_nav.behaviours import scenario_tree
    from hybrid_nav.runner.episode import episode_seeds, run_episode
    from hybrid_nav.runner.plots import write_timeline, write_top_path
    from hybrid_nav.runner.recording import (
        results_document,
        write_results,
        write_ticks,
        write_tree_files,
    )

    n = scenario.episodes if episodes is None else int(episodes)
    base_seed = scenario.seed if seed is None else int(seed)
    seeds = episode_seeds(base_seed, n)
    out_dir = Path(out) if out is not None else None
    record = None
    if out_dir is not None:
        from hybrid_nav.runner.episode import TICK_HZ
        from hybrid_nav.runner.replay import RunRecord

        out_dir.mkdir(parents=True, exist_ok=True)
        write_tree_files(scenario_tree(scenario), out_dir)
        record = RunRecord(out_dir, scenario, base_seed, seeds, TICK_HZ)  # what replay needs
    results: list[dict[str, Any]] = []
    ticks: list[dict[str, Any]] = []
    successes = 0
    bar = tqdm(total=n, desc=scenario.name, unit="ep", disable=not progress, file=sys.stderr,
               dynamic_ncols=True)
    kept: dict[str, Any] = {}  # controllers learning across the episodes of this run
    try:
        for i, s in enumerate(seeds):
            res = run_episode(scenario, s, index=i, gui=gui, record_ticks=record_ticks,
                              kept=kept, top_view=plots and out_dir is not None)
            results.append(res.as_dict())
            ticks.extend(res.ticks)
            successes += int(res.success)
            if out_dir is not None:
                save_learned(kept, out_dir)  # after every episode: an interrupted run keeps it
                if record is not None:
                    record.episode_done(i, len(res.path), kept)
                write_results(out_dir, results_document(scenario.name, results))
                if record_ticks:
                    write_ticks(out_dir, ticks)
                if plots:
                    write_timeline(out_dir / f"timeline_{i}.png", results[-1], scenario.name)
                    write_top_path(out_dir / f"path_{i}.png", results[-1], res.path,
                                   res.top_view, scenario.world.arena.size, scenario.name)
            bar.set_postfix(success=f"{successes}/{i + 1}", last=res.failure or "ok",
                            rtf=f"{res.real_time_factor:.1f}")
            bar.update(1)
    finally:
        bar.close()
    doc = results_document(scenario.name, results)
    if out_dir is not None:
        saved = save_learned(kept, out_dir)
        if saved:
            doc["checkpoints"] = saved
            write_results(out_dir, doc)
    return doc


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
