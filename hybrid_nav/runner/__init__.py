"""Episode loop, recording (results.json, ticks.jsonl), tree dumps and plots.

``run_scenario(scenario, episodes, seed, out)`` runs the episodes of a loaded scenario and
writes the outputs to ``out`` (see :mod:`hybrid_nav.runner.recording`); with ``plots`` also
``timeline_I.png`` (phases over time) and ``path_I.png`` (the robot's path from above, coloured
by phase, faults marked) per episode; with ``report`` (and ``record_ticks``) the HTML report
``report_I.html`` per episode and its index ``report.html``
(:mod:`hybrid_nav.runner.report`); with ``"rerun"`` in ``record`` a Rerun recording
``episode_I.rrd`` per episode (:mod:`hybrid_nav.runner.rerun_log`). The CLI's ``run`` and
:func:`hybrid_nav.api.run` both come here.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hybrid_nav.errors import UsageError
from hybrid_nav.outdir import OutputFolder
from hybrid_nav.scenario import Scenario

if TYPE_CHECKING:
    from hybrid_nav.runner.executor import Executor

RUN_FINISHED = ("results.json",)
"""A folder holding one of these has a run in it (finished or stopped)."""
RUN_OUTPUTS = (
    "results.json",
    "ticks.jsonl",
    "tree.dot",
    "tree.svg",
    "tree.png",
    "timeline_*.png",
    "path_*.png",
    "report.html",
    "report_*.html",
    "*.rrd",
    "scenario.yaml",
    "run.json",
    "replay_*.json",
    "*.btlog",
)
"""What a run writes into its folder (and ``overwrite`` removes first)."""


def run_scenario(
    scenario: Scenario,
    episodes: int | None = None,
    seed: int | None = None,
    out: str | Path | None = None,
    gui: bool = False,
    progress: bool = True,
    record_ticks: bool = True,
    plots: bool = True,
    on_tick: Callable[[Any], Any] | None = None,
    episode: int | None = None,
    overwrite: bool = False,
    resume: bool = False,
    report: bool = True,
    record: tuple[str, ...] = (),
    executor: Executor | None = None,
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
        overwrite: replace a run already in ``out``.
        resume: continue the stopped run in ``out``.
        report: write the HTML run report (with ``out`` and ``record_ticks``).
        record: extra recordings: ``"rerun"`` writes ``episode_I.rrd`` per episode; with
            ``"spawn"`` too, each episode also streams live to a Rerun viewer it starts.
        executor: where the episodes run (:mod:`hybrid_nav.runner.executor`; default: one
            after another in this process). The results do not depend on it.

    Returns:
        ``{scenario, complete, episodes_requested, episodes_done, success_rule, success_rate,
        episodes}`` (and ``checkpoints`` of controllers that learned online).

    Raises:
        UsageError: ``gui`` without a display (no ``DISPLAY`` on Linux); a busy or finished
            ``out`` (see below); more than one worker for a controller that learns online
            across episodes.

    With ``out`` the folder is locked for the run (:class:`~hybrid_nav.outdir.
    OutputFolder`: a second run on it is a :class:`~hybrid_nav.errors.UsageError`), and
    ``results.json`` is rewritten after every episode with ``complete: false`` until the last,
    so a run stopped at any point keeps every finished episode, its plots and ticks. A folder
    that already holds a run is refused unless ``overwrite`` (its outputs are removed first)
    or ``resume``: the stopped run's finished episodes are kept and the rest are run (the same
    scenario name, episode count and seeds; not when a controller learns online, whose
    state between episodes is not restored)."""
    from hybrid_nav.runner.episode import episode_seeds

    check_display(gui)
    if executor is not None:
        from hybrid_nav.runner.executor import check_parallel

        check_parallel(scenario, executor.workers)
    n = scenario.episodes if episodes is None else int(episodes)
    base_seed = scenario.seed if seed is None else int(seed)
    seeds = list(enumerate(episode_seeds(base_seed, n)))
    if episode is not None:  # episode_seeds is prefix-stable: seed i does not depend on n
        if episode < 0:
            raise ValueError(f"episode index {episode}: expected 0 or more")
        seeds = [(episode, episode_seeds(base_seed, episode + 1)[episode])]
    if out is None:
        return _run_episodes(
            scenario,
            seeds,
            None,
            gui,
            progress,
            record_ticks,
            plots,
            [],
            [],
            on_tick,
            executor=executor,
        )
    out_dir = Path(out)
    outputs = RUN_OUTPUTS + tuple(_online_checkpoints(out_dir))
    with OutputFolder(
        out_dir,
        finished=RUN_FINISHED,
        outputs=outputs,
        overwrite=overwrite,
        resume=resume,
        hint="pass --resume to continue it or --overwrite to replace it",
    ) as folder:
        done: list[dict[str, Any]] = []
        ticks: list[dict[str, Any]] = []
        if resume and folder.earlier:
            done, ticks = _resumable(scenario, out_dir, [s for _, s in seeds], record_ticks)
        from hybrid_nav.runner.episode import TICK_HZ
        from hybrid_nav.runner.replay import RunRecord

        last = max(i for i, _ in seeds)  # what replay needs: the run's seeds by episode index
        run_record = RunRecord(
            out_dir,
            scenario,
            base_seed,
            episode_seeds(base_seed, last + 1),
            TICK_HZ,
            keep=len(done),
        )
        return _run_episodes(
            scenario,
            seeds,
            out_dir,
            gui,
            progress,
            record_ticks,
            plots,
            done,
            ticks,
            on_tick,
            report,
            record,
            run_record,
            executor,
        )


def _online_checkpoints(out_dir: Path) -> list[str]:
    """The online-learned checkpoints an earlier run in ``out_dir`` named in its results."""
    import json

    try:
        doc = json.loads((out_dir / "results.json").read_text(encoding="utf-8"))
        return [
            Path(p).name
            for p in (doc.get("checkpoints") or {}).values()
            if Path(p).parent == out_dir
        ]
    except (OSError, ValueError, AttributeError, TypeError):
        return []


def _resumable(
    scenario: Scenario, out_dir: Path, seeds: list[int], record_ticks: bool
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The finished episodes (and their ticks) of the stopped run in ``out_dir``, checked to
    be the first episodes of this one; a :class:`UsageError` otherwise."""
    import json

    path = out_dir / "results.json"
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        episodes = list(doc["episodes"])
        name, requested = doc["scenario"], int(doc.get("episodes_requested", len(episodes)))
        got = [int(e["seed"]) for e in episodes]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise UsageError(
            f"--resume: {path} is not a results file this version can continue "
            f"({type(exc).__name__}); pass --overwrite to replace it"
        ) from None
    if name != scenario.name or requested != len(seeds) or got != seeds[: len(got)]:
        raise UsageError(
            f"--resume: {path} is a run of '{name}' with {requested} episodes "
            f"from other seeds; expected '{scenario.name}' with {len(seeds)} "
            f"(same --seed and --episodes), or pass --overwrite"
        )
    learning = [
        p
        for p in ("approach", "dock", "grasp")
        if getattr(scenario.controllers, p).params.get("learning")
    ]
    if learning and len(got) < len(seeds):
        raise UsageError(
            f"--resume: the {', '.join(learning)} controller learns online, whose "
            f"state between episodes a resumed run cannot restore; pass "
            f"--overwrite to start again"
        )
    ticks: list[dict[str, Any]] = []
    if record_ticks and (out_dir / "ticks.jsonl").exists():
        for line in (out_dir / "ticks.jsonl").read_text(encoding="utf-8").splitlines():
            try:
                row = json.loads(line)
            except ValueError:
                continue  # a torn line: that episode is redone
            if (
                isinstance(row, dict)
                and isinstance(row.get("episode"), int)
                and row["episode"] < len(got)
            ):
                ticks.append(row)
    return episodes, ticks


def _run_episodes(
    scenario: Scenario,
    seeds: list[tuple[int, int]],
    out_dir: Path | None,
    gui: bool,
    progress: bool,
    record_ticks: bool,
    plots: bool,
    results: list[dict[str, Any]],
    ticks: list[dict[str, Any]],
    on_tick: Callable[[Any], Any] | None = None,
    report: bool = False,
    record: tuple[str, ...] = (),
    run_record: Any = None,
    executor: Executor | None = None,
) -> dict[str, Any]:
    """Run the episodes of ``seeds`` (``(index, seed)`` pairs) after the ``results`` already
    done; write the outputs into ``out_dir`` (held by the caller) after every episode."""
    from tqdm import tqdm

    from hybrid_nav.behaviours import scenario_tree
    from hybrid_nav.behaviours.substitutions import apply_substitutions
    from hybrid_nav.runner.executor import EpisodeJob, InProcessExecutor
    from hybrid_nav.runner.plots import write_timeline, write_top_path
    from hybrid_nav.runner.recording import (
        results_document,
        tree_record,
        write_results,
        write_ticks,
        write_tree_files,
    )

    n = len(seeds)
    rule: list[dict[str, Any]] = []  # the success rule scored, known after the first episode
    report = report and record_ticks and out_dir is not None
    rerun = "rerun" in record and record_ticks and out_dir is not None
    if out_dir is not None:
        write_tree_files(apply_substitutions(scenario_tree(scenario), scenario), out_dir)
        write_results(out_dir, results_document(scenario.name, results, n, rule))
    successes = sum(1 for e in results if e["success"])
    bar = tqdm(
        total=n,
        initial=len(results),
        desc=scenario.name,
        unit="ep",
        disable=not progress,
        file=sys.stderr,
        dynamic_ncols=True,
    )
    kept: dict[str, Any] = {}  # controllers learning across the episodes of this run
    if executor is None:
        executor = InProcessExecutor(kept=kept, gui=gui, on_tick=on_tick)
    jobs = [
        EpisodeJob(
            scenario,
            episode_seed,
            i,
            record_ticks=record_ticks,
            top_view=(plots or report or rerun) and out_dir is not None,
            options={
                "capture_frames": report,
                "rerun": out_dir / f"episode_{i}.rrd" if rerun and out_dir else None,
                "rerun_live": rerun and "spawn" in record,
            },
        )
        for i, episode_seed in seeds[len(results) :]
    ]
    try:
        for k, outcome in enumerate(executor.imap(jobs), start=len(results)):
            res, i = outcome.result, outcome.job.index
            rule = res.rule or rule
            results.append(res.as_dict())
            if record_ticks:
                ticks.append(tree_record(i, res.tree))
                ticks.extend(res.ticks)
            successes += int(res.success)
            if out_dir is not None:
                save_learned(kept, out_dir)  # after every episode: an interrupted run keeps it
                if run_record is not None:
                    run_record.episode_done(i, len(res.path), kept)
                if record_ticks:
                    write_ticks(out_dir, ticks)
                if plots and outcome.ran:
                    write_timeline(out_dir / f"timeline_{i}.png", results[-1], scenario.name)
                    write_top_path(
                        out_dir / f"path_{i}.png",
                        results[-1],
                        res.path,
                        res.top_view,
                        scenario.world.arena.size,
                        scenario.name,
                    )
                if report and outcome.ran:
                    _write_report(out_dir, scenario, res, results)
                write_results(out_dir, results_document(scenario.name, results, n, rule))
            bar.set_postfix(
                success=f"{successes}/{k + 1}",
                last=res.failure or "ok",
                rtf=f"{res.real_time_factor:.1f}",
            )
            bar.update(1)
    finally:
        bar.close()
    doc = results_document(scenario.name, results, n, rule)
    if out_dir is not None:
        saved = save_learned(kept, out_dir)
        if saved:
            doc["checkpoints"] = saved
            write_results(out_dir, doc)
    return doc


def _write_report(
    out_dir: Path, scenario: Scenario, res: Any, results: list[dict[str, Any]]
) -> None:
    """``report_I.html`` of the episode just run and the run's index ``report.html``."""
    from hybrid_nav.runner.report import write_index, write_report

    write_report(
        out_dir / f"report_{res.index}.html",
        f"{scenario.name}: episode {res.index}",
        results[-1],
        res.tree,
        res.ticks,
        res.frames,
        res.top_view,
        scenario.world.arena.size,
    )
    write_index(out_dir / "report.html", scenario.name, results)


def has_display() -> bool:
    """Whether a window can open here: on Linux, ``DISPLAY`` is set (elsewhere: assumed)."""
    import os

    return not sys.platform.startswith("linux") or bool(os.environ.get("DISPLAY"))


def check_display(gui: bool) -> None:
    """A PyBullet window needs a display: ``gui`` on Linux without ``DISPLAY`` is a one-line
    :class:`~hybrid_nav.errors.UsageError`."""
    if gui and not has_display():
        raise UsageError(
            "--gui: no display (DISPLAY is not set); run without --gui, or set "
            "DISPLAY (e.g. under xvfb-run)"
        )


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
