"""Replay a run's episode exactly, or from tick N with a changed scenario (counterfactuals).

``hybrid-nav run --out RUN_DIR`` writes what a replay needs beside ``results.json``:

* ``scenario.yaml``: the resolved scenario (every default filled in, a ``tree: {file: ...}``
  read into the inline tree, checkpoint paths absolute), so the replay does not depend on the
  original files;
* ``run.json``: the base seed, the per-episode seeds, the tick rate, each finished episode's
  number of ticks and the phases whose controllers live across episodes (``kept``).

An episode is a deterministic function of its scenario and seed (every random choice draws
from generators seeded by it), so :func:`replay_episode` re-runs it and compares the outcome
with the recorded one. A counterfactual (:func:`counterfactual`) is an exact re-run to tick N
with the recorded scenario, then the changed scenario from tick N on
(``run_episode(switch_at_tick=(N, changed))``): the state at tick N is the recorded episode's
own, with no simulator snapshot needed. From tick N > 0 a change may touch ``controllers``
(running controller leaves take the new controller, reset), ``limits``, ``faults`` (those
already fired stay fired) and ``tree`` (the old tree is interrupted, the new one starts); the
world is built at tick 0, so ``world`` keys need ``--from-tick 0`` (the whole episode re-run
with the change).

When controllers learned online across the run's episodes (``kept``), episode I depends on
episodes 0..I-1: the replay re-runs those first, with the recorded scenario.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import yaml

from hybrid_nav.errors import UsageError
from hybrid_nav.fileio import atomic_write_bytes, atomic_write_json, atomic_write_text
from hybrid_nav.plugins import resolve_plugin_ref
from hybrid_nav.runner.switch import switch_scenario
from hybrid_nav.scenario import Scenario, ScenarioError, parse_scenario

RUN_FILE = "run.json"
SCENARIO_FILE = "scenario.yaml"
FORMAT = 1
COMPARED = ("success", "failure", "failure_detail", "phases", "sim_seconds", "faults")
"""The outcome fields a replay must reproduce (results.json's episode record)."""
SWITCHABLE = ("name", "controllers", "limits", "faults", "tree")
"""Top-level scenario keys a counterfactual may change from a tick N > 0."""


class ReplayError(UsageError):
    """A replay request that cannot be served (no run folder, no such episode or tick, a bad
    ``--set``): one line, exit 2."""


# ------------------------------------------------------------------------------ recording
def resolved_scenario(scenario: Scenario) -> dict[str, Any]:
    """The scenario as plain data with every default filled in, no file references in the
    tree and plugin files as absolute paths (``parse_scenario`` of it, from any folder, gives the
    same scenario)."""
    from hybrid_nav.behaviours.yaml_tree import expand_files

    data = scenario.model_dump(mode="json")
    data["tree"] = expand_files(scenario.tree, scenario.source)
    base = Path(scenario.source).parent if scenario.source != "<memory>" else None
    data["plugins"] = [resolve_plugin_ref(p, base) for p in scenario.plugins]
    return json.loads(json.dumps(data))  # plain dicts and lists (no line-remembering dicts)


class RunRecord:
    """Writes ``scenario.yaml`` and ``run.json`` into a run folder and keeps ``run.json``
    current after each episode (atomically)."""

    def __init__(
        self,
        out: str | Path,
        scenario: Scenario,
        base_seed: int,
        seeds: list[int],
        tick_hz: float,
        keep: int = 0,
    ) -> None:
        self.out = Path(out)
        self.doc: dict[str, Any] = {
            "format": FORMAT,
            "scenario": SCENARIO_FILE,
            "source": scenario.source,
            "seed": int(base_seed),
            "seeds": [int(s) for s in seeds],
            "tick_hz": float(tick_hz),
            "ticks": [],
            "kept": [],
        }
        if keep:  # a resumed run: the finished episodes' tick counts from the run.json it had
            self.doc["ticks"] = self._earlier_ticks()[:keep]
        atomic_write_text(
            self.out / SCENARIO_FILE, yaml.safe_dump(resolved_scenario(scenario), sort_keys=False)
        )
        self.write()

    def _earlier_ticks(self) -> list[Any]:
        """The ``ticks`` of the ``run.json`` already in the folder (empty if none or torn)."""
        try:
            old = json.loads((self.out / RUN_FILE).read_text(encoding="utf-8"))
            return list(old.get("ticks", []))
        except (OSError, ValueError, AttributeError, TypeError):
            return []

    def episode_done(self, index: int, ticks: int, kept: dict[str, Any]) -> None:
        """Episode ``index`` ran ``ticks`` ticks; ``kept``: the run's cross-episode
        controllers so far."""
        ticks_list = self.doc["ticks"]
        while len(ticks_list) <= index:
            ticks_list.append(None)
        ticks_list[index] = int(ticks)
        self.doc["kept"] = sorted(set(self.doc["kept"]) | set(kept))
        self.write()

    def write(self) -> None:
        atomic_write_json(self.out / RUN_FILE, self.doc)


# ------------------------------------------------------------------------------ loading
class Run:
    """A run folder as a replay reads it."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        where = str(self.path)
        if not self.path.is_dir():
            raise ReplayError(
                f"{where}: no such run folder (expected the --out folder of 'hybrid-nav run')"
            )
        results = self.path / "results.json"
        record = self.path / RUN_FILE
        if not results.is_file():
            raise ReplayError(
                f"{where}: not a run folder: no results.json (expected the --out "
                "folder of 'hybrid-nav run')"
            )
        if not record.is_file() or not (self.path / SCENARIO_FILE).is_file():
            raise ReplayError(
                f"{where}: no {RUN_FILE} / {SCENARIO_FILE} (expected a run "
                "written by a hybrid-nav with replay; run it again)"
            )
        self.results = self._json(results)
        self.record = self._json(record)
        if not isinstance(self.record, dict) or self.record.get("format") != FORMAT:
            raise ReplayError(f"{record}: format: expected {FORMAT}")
        episodes = self.results.get("episodes") if isinstance(self.results, dict) else None
        if not isinstance(episodes, list):
            raise ReplayError(f"{results}: episodes: expected a list of episode records")
        self.episodes: list[dict[str, Any]] = episodes
        self.scenario_file = self.path / SCENARIO_FILE

    @staticmethod
    def _json(path: Path) -> Any:
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise ReplayError(f"{path}: cannot read JSON ({exc})") from None

    def scenario_data(self) -> dict[str, Any]:
        try:
            data = yaml.safe_load(self.scenario_file.read_text(encoding="utf-8"))
        except (OSError, yaml.YAMLError) as exc:
            raise ReplayError(f"{self.scenario_file}: cannot read ({exc})") from None
        if not isinstance(data, dict):
            raise ReplayError(f"{self.scenario_file}: expected a mapping of scenario keys")
        return data

    def scenario(self) -> Scenario:
        return parse_scenario(self.scenario_data(), str(self.scenario_file))

    def check_episode(self, index: int) -> dict[str, Any]:
        n = len(self.episodes)
        if not 0 <= index < n:
            held = f"episodes 0..{n - 1}" if n else "no episodes"
            raise ReplayError(f"{self.path}: --episode {index}: not in this run (it holds {held})")
        return self.episodes[index]

    def seed(self, index: int) -> int:
        seeds = self.record.get("seeds", [])
        if index >= len(seeds):
            raise ReplayError(f"{self.path / RUN_FILE}: seeds: no seed for episode {index}")
        return int(seeds[index])

    def ticks(self, index: int) -> int | None:
        ticks = self.record.get("ticks", [])
        return ticks[index] if index < len(ticks) else None


# ------------------------------------------------------------------------------ comparing
def outcome(episode: dict[str, Any]) -> dict[str, Any]:
    """The compared fields of an episode record."""
    return {k: episode.get(k) for k in COMPARED}


def differences(recorded: dict[str, Any], replayed: dict[str, Any]) -> list[dict[str, Any]]:
    """Each compared field that differs: ``{key, recorded, replayed}`` (phases item by item)."""
    out: list[dict[str, Any]] = []
    for key in COMPARED:
        a, b = recorded.get(key), replayed.get(key)
        if key == "phases" and isinstance(a, list) and isinstance(b, list):
            for i in range(max(len(a), len(b))):
                pa = a[i] if i < len(a) else None
                pb = b[i] if i < len(b) else None
                if pa != pb:
                    out.append({"key": f"phases[{i}]", "recorded": pa, "replayed": pb})
            continue
        if a != b:
            out.append({"key": key, "recorded": a, "replayed": b})
    return out


def _warm_up(run: Run, scenario: Scenario, index: int) -> dict[str, Any]:
    """The cross-episode controllers as they were at the start of episode ``index`` (episodes
    0..index-1 re-run when the run kept any)."""
    from hybrid_nav.runner.episode import run_episode

    kept: dict[str, Any] = {}
    if run.record.get("kept"):
        for j in range(index):
            run_episode(scenario, run.seed(j), index=j, record_ticks=False, kept=kept)
    return kept


def _logged_tree(logs: list[Any]) -> Any:
    """A ``run_episode`` tree factory whose root records a :class:`~hybrid_nav.behaviours.
    btcpp.BtLog` snapshot after every tick (appended to ``logs``)."""
    import py_trees

    from hybrid_nav.behaviours import scenario_tree
    from hybrid_nav.behaviours.btcpp import BtLog

    def factory(scenario: Scenario) -> Any:
        root = scenario_tree(scenario)
        log = BtLog(root)
        logs.append(log)
        tick = root.tick

        def logged_tick() -> Any:  # the tree's own tick, then the statuses it left
            t0 = py_trees.blackboard.Blackboard.get("/episode").time
            yield from tick()
            log.snapshot(t0)

        root.tick = logged_tick  # type: ignore[method-assign]  # wraps this tree's own tick
        return root

    return factory


def replay_episode(
    run_dir: str | Path, index: int, write: bool = True, btlog: bool = False
) -> dict[str, Any]:
    """Re-run episode ``index`` of the run in ``run_dir`` from its recorded scenario and seed;
    returns (and with ``write`` saves as ``RUN_DIR/replay_I.json``) ``{episode, seed,
    reproduced, differences, recorded, replayed}``. With ``btlog`` also writes the tree's
    status transitions as ``RUN_DIR/episode_I.btlog`` (Groot2's log format, simulated time)."""
    from hybrid_nav.runner.episode import run_episode

    run = Run(run_dir)
    recorded = run.check_episode(index)
    scenario = run.scenario()
    seed = run.seed(index)
    kept = _warm_up(run, scenario, index)
    logs: list[Any] = []
    res = run_episode(
        scenario,
        seed,
        index=index,
        record_ticks=False,
        kept=kept,
        tree_factory=_logged_tree(logs) if btlog else None,
    )
    if logs:
        logs[0].snapshot(res.sim_seconds)  # the statuses the episode's end left
        atomic_write_bytes(run.path / f"episode_{index}.btlog", logs[0].to_bytes())
    replayed = res.as_dict()
    diffs = differences(outcome(recorded), outcome(replayed))
    doc = {
        "run": str(run.path),
        "episode": index,
        "seed": seed,
        "reproduced": not diffs,
        "differences": diffs,
        "recorded": outcome(recorded),
        "replayed": outcome(replayed),
        "ticks": len(res.path),
        "wall_seconds": round(res.wall_seconds, 3),
    }
    if write:
        atomic_write_json(run.path / f"replay_{index}.json", doc)
    return doc


# ------------------------------------------------------------------------------ counterfactuals
_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*|\[\d+\]")


def _split_key(key: str) -> list[str | int]:
    """``faults[0].after_s`` / ``faults.0.after_s`` -> ``['faults', 0, 'after_s']``."""
    parts: list[str | int] = []
    for piece in key.split("."):
        if piece.isdigit():
            parts.append(int(piece))
            continue
        tokens = _KEY.findall(piece)
        if not piece or "".join(tokens) != piece or tokens[0].startswith("["):
            raise ReplayError(f"--set {key}: expected KEY.PATH=VALUE (keys, [i] or .i indices)")
        for tok in tokens:
            parts.append(int(tok[1:-1]) if tok.startswith("[") else tok)
    return parts


def parse_sets(items: list[str]) -> list[tuple[str, Any]]:
    """``KEY=VALUE`` strings -> ``(KEY, value)``; the value is read as YAML (``sarsa``, ``3``,
    ``true``, ``{name: sarsa, learning: true}``)."""
    out = []
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ReplayError(f"--set {item}: expected KEY=VALUE (e.g. controllers.dock=sarsa)")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ReplayError(
                f"--set {item}: the value is not YAML ({exc.__class__.__name__})"
            ) from None
        out.append((key.strip(), value))
    return out


def apply_sets(data: dict[str, Any], sets: list[tuple[str, Any]], source: str) -> dict[str, Any]:
    """The resolved scenario data with each ``(KEY, value)`` set; a key must exist (or be a
    controller parameter, ``controllers.PHASE.PARAM``). Validation is the caller's."""
    data = json.loads(json.dumps(data))
    for key, value in sets:
        parts = _split_key(key)
        if parts[0] in ("seed", "episodes"):
            raise ReplayError(
                f"--set {key}: the episode's seed is the run's; expected a key of "
                "world, tree, controllers, limits or faults"
            )
        node: Any = data
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            at = ".".join(str(p) for p in parts[: depth + 1])
            if isinstance(node, dict) and isinstance(part, str):
                controller_param = depth == 2 and parts[0] == "controllers"
                if part not in node and not (last and controller_param):
                    keys = ", ".join(map(str, node)) or "none"
                    raise ReplayError(
                        f"{source}: --set {key}: no key '{at}'; expected one of {keys}"
                    )
                if last:
                    node[part] = value
                else:
                    node = node[part]
            elif isinstance(node, list) and isinstance(part, int):
                if not 0 <= part < len(node):
                    raise ReplayError(
                        f"{source}: --set {key}: no item '{at}' (the list has {len(node)})"
                    )
                if last:
                    node[part] = value
                else:
                    node = node[part]
            else:
                raise ReplayError(
                    f"{source}: --set {key}: '{at}' does not exist (its parent "
                    f"is {type(node).__name__})"
                )
    return data


def counterfactual(
    run_dir: str | Path, index: int, from_tick: int, sets: list[str], write: bool = True
) -> dict[str, Any]:
    """Episode ``index`` re-run exactly to tick ``from_tick``, then with ``sets`` applied to
    its scenario; returns (and with ``write`` saves as ``RUN_DIR/replay_I_from_N.json``) the
    recorded outcome beside the new one. ``sets``: ``KEY=VALUE`` strings (:func:`parse_sets`).
    """
    from hybrid_nav.runner.episode import run_episode

    run = Run(run_dir)
    recorded = run.check_episode(index)
    ticks = run.ticks(index)
    if from_tick < 0:
        raise ReplayError(f"--from-tick {from_tick}: expected a tick >= 0")
    if ticks is not None and from_tick >= ticks:
        raise ReplayError(
            f"{run.path}: --from-tick {from_tick}: beyond episode {index}, which "
            f"ran ticks 0..{ticks - 1}"
        )
    parsed = parse_sets(list(sets))
    source = str(run.scenario_file)
    data = run.scenario_data()
    original = parse_scenario(data, source)
    changed_data = apply_sets(data, parsed, source)
    what = ", ".join(f"{k}={json.dumps(v)}" for k, v in parsed) or "no change"
    try:
        changed = parse_scenario(changed_data, f"{source} with --set {what}")
    except ScenarioError as exc:
        raise ReplayError(str(exc)) from None
    if from_tick > 0:
        for key, _ in parsed:
            if _split_key(key)[0] not in SWITCHABLE:
                raise ReplayError(
                    f"--set {key}: cannot change from tick {from_tick} (the "
                    "world is built at tick 0); expected --from-tick 0 or a key "
                    f"of {', '.join(SWITCHABLE)}"
                )
    seed = run.seed(index)
    kept = _warm_up(run, original, index)
    if from_tick == 0:
        res = run_episode(changed, seed, index=index, record_ticks=True, kept=kept)
    else:
        res = run_episode(
            original,
            seed,
            index=index,
            record_ticks=True,
            kept=kept,
            switch_at_tick=(from_tick, changed),
        )
    if from_tick >= len(res.path):
        raise ReplayError(
            f"{run.path}: --from-tick {from_tick}: beyond episode {index}, which "
            f"ran ticks 0..{len(res.path) - 1}"
        )
    new = res.as_dict()
    doc = {
        "run": str(run.path),
        "episode": index,
        "seed": seed,
        "from_tick": from_tick,
        "from_t_s": res.path[from_tick][0],
        "set": {k: v for k, v in parsed},
        "original": outcome(recorded),
        "new": outcome(new),
        "differences": [
            {"key": d["key"], "original": d["recorded"], "new": d["replayed"]}
            for d in differences(outcome(recorded), outcome(new))
        ],
        "ticks": {"original": ticks, "new": len(res.path)},
    }
    if write:
        atomic_write_json(run.path / f"replay_{index}_from_{from_tick}.json", doc)
    return doc


# ------------------------------------------------------------------------------ CLI
def _describe(o: dict[str, Any]) -> str:
    phases = o.get("phases") or []
    names = ",".join(p.get("name", "?") for p in phases[:12]) + ("..." if len(phases) > 12 else "")
    verdict = "success" if o.get("success") else f"failure {o.get('failure')}"
    return f"{verdict}, {o.get('sim_seconds')} sim s, {len(phases)} phases ({names})"


def cmd_replay(args: Any) -> int:
    if args.episode is None:
        raise ReplayError("--episode: expected the index of an episode of the run")
    if args.btlog and (args.from_tick is not None or args.set):
        raise ReplayError("--btlog: expected an exact replay (no --from-tick or --set)")
    if args.from_tick is None and not args.set:
        doc = replay_episode(args.run_dir, args.episode, btlog=args.btlog)
        out = Path(args.run_dir) / f"replay_{args.episode}.json"
        if doc["reproduced"]:
            print(
                f"episode {args.episode} (seed {doc['seed']}): reproduced: "
                f"{_describe(doc['replayed'])}; wrote {out}"
            )
            return 0
        print(
            f"episode {args.episode} (seed {doc['seed']}): NOT reproduced, "
            f"{len(doc['differences'])} differences; wrote {out}"
        )
        for d in doc["differences"][:10]:
            print(
                f"  {d['key']}: recorded {json.dumps(d['recorded'])}, replayed "
                f"{json.dumps(d['replayed'])}"
            )
        return 1
    tick = args.from_tick or 0
    doc = counterfactual(args.run_dir, args.episode, tick, list(args.set or []))
    out = Path(args.run_dir) / f"replay_{args.episode}_from_{tick}.json"
    change = ", ".join(f"{k}={json.dumps(v)}" for k, v in doc["set"].items()) or "no change"
    print(f"episode {args.episode} from tick {tick} (t = {doc['from_t_s']} s) with {change}:")
    print(f"  original: {_describe(doc['original'])}")
    print(f"  new:      {_describe(doc['new'])}")
    print(f"wrote {out}")
    return 0


def add_parsers(sub: Any) -> None:
    p = sub.add_parser(
        "replay",
        help="re-run a run's episode (exactly, or from a tick with changes)",
        description="Re-run episode I of a run folder from its recorded scenario and seed and "
        "check the outcome is the recorded one (RUN_DIR/replay_I.json); with --from-tick N "
        "and/or --set KEY=VALUE, re-run it exactly to tick N, then with the change, and write "
        "both outcomes (RUN_DIR/replay_I_from_N.json).",
    )
    p.add_argument("run_dir", help="the --out folder of 'hybrid-nav run'")
    p.add_argument("--episode", type=int, required=True, help="episode index (0-based)")
    p.add_argument(
        "--from-tick",
        type=int,
        default=None,
        help="switch to the changed scenario at this tick (default 0 with --set)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a scenario key to change, e.g. controllers.dock=sarsa (repeatable; YAML values)",
    )
    p.add_argument(
        "--btlog",
        action="store_true",
        help="also write RUN_DIR/episode_I.btlog: the tree's status transitions for "
        "Groot2's log replay (simulated time)",
    )
    p.set_defaults(func=cmd_replay)


__all__ = [
    "COMPARED",
    "ReplayError",
    "Run",
    "RunRecord",
    "apply_sets",
    "counterfactual",
    "differences",
    "parse_sets",
    "replay_episode",
    "resolved_scenario",
    "switch_scenario",
]
