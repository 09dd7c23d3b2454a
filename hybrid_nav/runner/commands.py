"""``run``, ``tree``, ``behaviours``, ``validate``: the orchestration's sub-commands."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hybrid_nav.errors import UsageError
from hybrid_nav.fileio import atomic_write_bytes, atomic_write_text
from hybrid_nav.outdir import check_out_dir, check_out_file, default_out
from hybrid_nav.plugins import add_plugin_argument
from hybrid_nav.registry import registry
from hybrid_nav.runner import argtypes
from hybrid_nav.runner.argtypes import add_executor_options
from hybrid_nav.runner.sweep import add_parser as add_sweep_parser
from hybrid_nav.scenario import Scenario, load_scenario
from hybrid_nav.success import default_choices

if TYPE_CHECKING:
    from py_trees.behaviour import Behaviour


def _load(path: str, substitutions: bool = False) -> tuple[Scenario, Behaviour]:
    """Load a scenario (its controllers checked too) and build its tree, with the scenario's
    ``substitutions:`` applied when ``substitutions`` (ScenarioError or CheckpointError: exit
    2)."""
    from hybrid_nav.behaviours import scenario_tree

    scenario = load_scenario(path)
    root = scenario_tree(scenario)
    if substitutions:
        from hybrid_nav.behaviours.substitutions import apply_substitutions

        root = apply_substitutions(root, scenario)
    return scenario, root


def _check_spawn(args: argparse.Namespace) -> None:
    """``--spawn`` streams to a Rerun viewer it starts: it needs ``--record rerun`` and a
    display (one-line :class:`~hybrid_nav.errors.UsageError` otherwise, before any work)."""
    from hybrid_nav.runner import has_display

    if "rerun" not in (args.record or ()):
        raise UsageError(
            "--spawn: expected --record rerun with it (the viewer shows that recording live)"
        )
    if not has_display():
        raise UsageError(
            "--spawn: no display (DISPLAY is not set) for the Rerun viewer; run "
            "without --spawn and open episode_I.rrd with `rerun` where there is one"
        )


def cmd_run(args: argparse.Namespace) -> int:
    from hybrid_nav.runner import run_scenario

    if args.spawn:
        _check_spawn(args)
    scenario, _ = _load(args.scenario, substitutions=True)
    if args.episodes is not None and args.episodes < 1:
        raise UsageError("--episodes: expected a positive integer")
    if args.episode is not None and args.episode < 0:
        raise UsageError("--episode: expected an episode index, 0 or more")
    out = Path(args.out) if args.out else default_out(scenario.name)
    from hybrid_nav.runner.executor import check_parallel, check_workers, make_executor

    check_workers(args.workers)
    executor = None  # in process (run_scenario keeps online learners across episodes)
    if args.address != "local" or (args.workers or 1) > 1:
        check_parallel(scenario, args.workers or 2)
        executor = make_executor(args.workers, args.address, gui=args.gui)
    stopped = _Stopped()
    try:
        with stopped:
            doc = run_scenario(
                scenario,
                episodes=args.episodes,
                seed=args.seed,
                out=out,
                gui=args.gui,
                progress=not args.quiet,
                episode=args.episode,
                overwrite=args.overwrite,
                resume=args.resume,
                report=not args.no_report,
                record=tuple(args.record or ()) + (("spawn",) if args.spawn else ()),
                executor=executor,
            )
    except KeyboardInterrupt:
        done = _episodes_done(out / "results.json")
        print(
            f"hybrid-nav: interrupted; {out / 'results.json'} holds {done} finished "
            f"episodes (complete: false); continue with --resume",
            file=sys.stderr,
        )
        return 128 + stopped.signum
    finally:
        if executor is not None:
            executor.close()
    n = len(doc["episodes"])
    if args.episode is not None:
        e = doc["episodes"][0]
        print(
            f"{scenario.name}: episode {e['index']} (seed {e['seed']}): "
            f"{'succeeded' if e['success'] else 'failed: ' + str(e['failure'])}"
        )
    ok = sum(e["success"] for e in doc["episodes"])
    print(
        f"{scenario.name}: {ok}/{n} episodes succeeded (success rate {doc['success_rate']:.2f});"
        f" outputs in {out}"
    )
    for phase, path in doc.get("checkpoints", {}).items():
        print(f"{phase}: updated checkpoint (learned online) {path}")
    summary = failure_summary(doc["episodes"])
    if summary:
        print(summary)
    return 0


class _Stopped:
    """While a run goes on, SIGTERM stops it as Ctrl-C does (a KeyboardInterrupt, so the
    finished episodes are on disk and the folder's lock is let go); ``signum`` says which."""

    def __init__(self) -> None:
        import signal

        self.signum = int(signal.SIGINT)
        self._old: Any = None  # the SIGTERM handler before (signal.signal's return)

    def _term(self, signum: int, frame: object) -> None:
        self.signum = signum
        raise KeyboardInterrupt

    def __enter__(self) -> _Stopped:
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGTERM, self._term)
        return self

    def __exit__(self, *exc: object) -> None:
        import signal

        if self._old is not None:
            signal.signal(signal.SIGTERM, self._old)


def _episodes_done(path: Path) -> int:
    try:
        return int(json.loads(path.read_text(encoding="utf-8"))["episodes_done"])
    except (OSError, ValueError, KeyError, TypeError):
        return 0


def failure_summary(episodes: list[dict]) -> str:
    """Failed episodes counted per failure code and, under each, per reason (failure_detail)."""
    from collections import Counter

    failed = [e for e in episodes if not e["success"]]
    if not failed:
        return ""
    lines = ["failures:"]
    codes = Counter(e["failure"] for e in failed)
    for code, n in codes.most_common():
        lines.append(f"  {code}: {n}")
        reasons = Counter(e.get("failure_detail") or code for e in failed if e["failure"] == code)
        for reason, m in reasons.most_common():
            lines.append(f"    {m} x {reason}")
    return "\n".join(lines)


def cmd_sample_worlds(args: argparse.Namespace) -> int:
    from hybrid_nav.sim.sampling import sample_scenarios, write_scenarios

    if args.n < 1:
        raise UsageError("--n: expected a positive number of worlds")
    if args.episodes < 1:
        raise UsageError("--episodes: expected a positive number of episodes")
    check_out_dir(args.out)
    from hybrid_nav.sim.sampling import SamplerConfig

    cfg = SamplerConfig.wide() if args.wide else None
    scenarios = sample_scenarios(args.n, args.seed, cfg, episodes=args.episodes)
    paths = write_scenarios(scenarios, args.out)
    print(
        f"wrote {len(paths)} sampled {'wide ' if args.wide else ''}scenarios (sampler seeds "
        f"{args.seed}..{args.seed + args.n - 1}) to {args.out}"
    )
    return 0


def cmd_tree(args: argparse.Namespace) -> int:
    from hybrid_nav.runner.recording import tree_ascii, tree_dot, tree_image

    if args.out:
        check_out_file(args.out, "--out")
    _, root = _load(args.scenario)
    fmt = args.format
    if fmt in ("ascii", "dot", "btcpp"):
        if fmt == "btcpp":
            from hybrid_nav.behaviours.btcpp import to_xml

            text = to_xml(root)
        else:
            text = tree_ascii(root) if fmt == "ascii" else tree_dot(root)
        if args.out:
            atomic_write_text(args.out, text)
            print(f"wrote {args.out}")
        else:
            sys.stdout.write(text if text.endswith("\n") else text + "\n")
        return 0
    out = args.out or f"tree.{fmt}"
    check_out_file(out, "--out")
    try:
        data = tree_image(root, fmt)
    except RuntimeError as exc:
        raise UsageError(f"--format {fmt}: {exc}") from None
    atomic_write_bytes(out, data)
    print(f"wrote {out}")
    return 0


def cmd_behaviours(args: argparse.Namespace) -> int:
    from hybrid_nav.behaviours import describe

    entries = describe()
    if args.json:
        print(json.dumps(entries, indent=2, default=str))
        return 0
    print(format_library(entries, markdown=args.markdown))
    return 0


def format_library(entries: list[dict], markdown: bool = False) -> str:
    """The behaviour library as text (or Markdown, for the README)."""
    lines: list[str] = []
    for e in entries:
        kind = "tree" if e["kind"] == "tree" else "behaviour"
        if markdown:
            lines.append(f"### `{e['name']}` ({kind})\n\n{e['summary']}\n")
            if e["params"]:
                lines.append("| parameter | type | default | meaning |")
                lines.append("| --- | --- | --- | --- |")
                for p in e["params"]:
                    default = json.dumps(p["default"], default=str)
                    if len(default) > 40:
                        default = "(see `hybrid-nav behaviours --json`)"
                    kind_md = str(p["type"]).replace("|", "\\|")  # "str | None" in a table cell
                    lines.append(
                        f"| `{p['name']}` | {kind_md} | `{default}` | {p['description']} |"
                    )
                lines.append("")
            continue
        source = e.get("source", "hybrid_nav")
        shown = "" if source == "hybrid_nav" else f"  ({source})"
        lines.append(f"{e['name']}  [{kind}]  {e['summary']}{shown}")
        for p in e["params"]:
            default = p["default"]
            shown = json.dumps(default, default=str) if not isinstance(default, dict) else "{...}"
            desc = f"  {p['description']}" if p["description"] else ""
            lines.append(f"    {p['name']}: {p['type']} = {shown}{desc}")
    return "\n".join(lines)


def cmd_validate(args: argparse.Namespace) -> int:
    scenario, root = _load(args.scenario, substitutions=True)
    nodes = sum(1 for _ in root.iterate())
    if isinstance(scenario.tree, str):
        tree = scenario.tree
    elif list(scenario.tree) == ["file"]:
        tree = f"BehaviorTree.CPP XML {scenario.tree['file']}"
    elif len(scenario.tree) == 1 and next(iter(scenario.tree)) in registry("tree"):
        tree = f"{next(iter(scenario.tree))} (with parameters)"
    else:
        tree = "inline"
    rule = " + ".join(c.name for c in scenario.success or default_choices(root))
    print(
        f"{scenario.source}: ok (tree {tree}, {nodes} nodes; {scenario.episodes} episodes; "
        f"success {rule})"
    )
    return 0


def scenario_json_schema() -> dict:
    """The scenario file's JSON Schema (draft 2020-12) with a description on every field, from
    :class:`hybrid_nav.scenario.Scenario` (``source`` is the loader's, not a YAML key)."""
    schema = Scenario.model_json_schema()
    schema.get("properties", {}).pop("source", None)
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://hybrid-nav.invalid/scenario.schema.json",
        **schema,
        "title": "hybrid_nav scenario",
    }


def cmd_schema(args: argparse.Namespace) -> int:
    """Print the scenario JSON Schema, or write it atomically to ``--out``."""
    text = json.dumps(scenario_json_schema(), indent=2, ensure_ascii=False) + "\n"
    if args.out:
        atomic_write_text(Path(args.out), text)
        print(f"wrote {args.out}")
    else:
        sys.stdout.write(text)
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "schema",
        help="print the scenario file's JSON Schema (for editors)",
        description="The JSON Schema of a scenario YAML file, every field "
        "described; point an editor's YAML language server at it.",
    )
    p.add_argument("--out", default=None, help="write it to this file (default: stdout)")
    p.set_defaults(func=cmd_schema)

    p = sub.add_parser("run", help="run a scenario's episodes and write results")
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument(
        "--episodes",
        type=argtypes.positive,
        default=None,
        help="number of episodes (default: file)",
    )
    p.add_argument("--seed", type=argtypes.seed, default=None, help="base seed (default: file)")
    p.add_argument(
        "--out",
        default=None,
        help="output directory (default: out/NAME, NAME made a safe folder name)",
    )
    p.add_argument(
        "--episode",
        type=int,
        default=None,
        metavar="I",
        help="rerun only episode I of the run, with its own seed (to reproduce a "
        "failure); results.json then holds that episode",
    )
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the run already in --out (its outputs are removed first)",
    )
    g.add_argument(
        "--resume",
        action="store_true",
        help="continue the stopped run in --out: keep its finished episodes, run "
        "the rest (same scenario, --seed and --episodes)",
    )
    p.add_argument("--gui", action="store_true", help="open a PyBullet window")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--no-report", action="store_true", help="no HTML report (report.html, report_I.html)"
    )
    p.add_argument(
        "--record",
        action="append",
        choices=("rerun",),
        default=None,
        help="also record each episode: rerun = episode_I.rrd (open with `rerun`)",
    )
    p.add_argument(
        "--spawn",
        action="store_true",
        help="with --record rerun: also stream each episode live to a Rerun viewer "
        "started for it (needs a display)",
    )
    add_executor_options(p)
    p.set_defaults(func=cmd_run)
    add_plugin_argument(p)

    add_sweep_parser(sub)

    p = sub.add_parser("tree", help="show or draw a scenario's behaviour tree")
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument(
        "--format",
        choices=("ascii", "dot", "svg", "png", "btcpp"),
        default="ascii",
        help="btcpp: BehaviorTree.CPP v4 XML for Groot2 (load it back with "
        "'tree: {file: FILE.xml}')",
    )
    p.add_argument("--out", default=None, help="output file (default: stdout; tree.svg/png)")
    p.set_defaults(func=cmd_tree)
    add_plugin_argument(p)

    p = sub.add_parser("behaviours", help="list the behaviour library with parameters")
    p.add_argument("--json", action="store_true", help="as JSON")
    p.add_argument("--markdown", action="store_true", help="as Markdown (for the README)")
    p.set_defaults(func=cmd_behaviours)
    add_plugin_argument(p)

    p = sub.add_parser(
        "sample-worlds",
        help="write N random valid scenario files",
        description="Sample N random worlds (arena, table pose, landmark colour, "
        "obstacles, distractors, decoys) as scenario YAML files; world i comes "
        "from sampler seed S + i.",
    )
    p.add_argument("--n", type=argtypes.positive, required=True, help="number of worlds")
    p.add_argument("--seed", type=argtypes.seed, default=0, help="first sampler seed (default 0)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument(
        "--episodes", type=argtypes.positive, default=1, help="episodes per scenario file"
    )
    p.add_argument(
        "--wide",
        action="store_true",
        help="the wider ranges (SamplerConfig.wide(): sensor noise, table sizes, "
        "tight docks, narrow passages, long walls, arenas to 14 m, clutter)",
    )
    p.set_defaults(func=cmd_sample_worlds)

    p = sub.add_parser("validate", help="check a scenario file and its tree")
    p.add_argument("scenario", help="scenario YAML file")
    p.set_defaults(func=cmd_validate)
    add_plugin_argument(p)
