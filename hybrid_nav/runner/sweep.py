"""``hybrid-nav sweep SPEC.yaml --out DIR``: a scenario's success over a grid of its keys.

A sweep SPEC (:class:`SweepSpec`)::

    scenario: lecture            # a packaged name or a path; or worlds: {sampler_seed: S, n: N}
    grid:                        # or random: {n: N, seed: S, space: {KEY: {low, high} | [choices]}}
      controllers.dock: [scripted, sarsa]
      world.robot.noise.image: [0, 4, 8]
    seeds: [0, 1]                # run seeds, or a count (0 .. count-1)
    episodes: 2                  # per seed

Each cell is the base scenario with the cell's values set at their dotted key paths (created
where the base has none; a list item by its index, ``world.obstacles.0.size``); with
``worlds:``, every sampled world is crossed with every grid cell. Every cell's scenario is
validated before anything runs. A range may add ``log: true`` (drawn uniformly in its
logarithm; both bounds above 0). A cell runs ``episodes`` episodes for each run seed ``s``:
episode ``i`` of seed ``s`` has the episode seed ``episode_seeds(s, episodes)[i]``, exactly as
``hybrid-nav run CELL.yaml --seed s`` would run it, on whichever executor
(:mod:`hybrid_nav.runner.executor`).

Outputs in ``DIR`` (all written atomically):

- ``cells/ID.json`` per finished cell (``ID``: a hash of the cell's scenario, seeds and
  episodes), ``cells/ID.yaml`` its scenario. A sweep run again over the same ``DIR`` skips the
  cells whose file is there: an interrupted sweep resumes.
- ``sweep.json``: ``backend`` (``ray`` or ``inprocess``), ``workers``, ``address``,
  ``executor_start_s`` (wall seconds to start or join Ray, 0 in process), ``nodes``
  (episodes per Ray node), ``complete`` and ``cells``, each with ``params``, ``success_rate``,
  ``ci95`` (95 % Wilson interval), ``median_rtf`` (median real-time factor), ``failures``
  (code -> count) and ``episodes`` (``seed``: the run seed, ``index``, ``episode_seed``,
  ``success``, ``failure``, ``failure_detail``, ``sim_seconds``, ``rtf``, ``node``: the id of
  the Ray node that ran it, None in process, ``node_ip``).
- ``sweep.csv``: one row per cell. ``sweep.png``: success per cell with its interval.
"""

from __future__ import annotations

import argparse
import copy
import csv
import hashlib
import io
import itertools
import json
import math
import statistics
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from hybrid_nav.errors import HybridNavError
from hybrid_nav.fileio import atomic_write_json, atomic_write_text, save_figure_png
from hybrid_nav.runner.argtypes import add_executor_options
from hybrid_nav.scenario import (
    Scenario,
    ScenarioError,
    _LineLoader,
    _pydantic_message,
    error_line,
    load_scenario,
    parse_scenario,
)

Z95 = 1.959963984540054


class SweepError(HybridNavError):
    """A mistake in a sweep SPEC: one line naming the file, the key (and the cell)."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Range(_Strict):
    """A number drawn uniformly in ``[low, high]`` (an integer when both are integers);
    ``log: true`` draws it uniformly in its logarithm (both bounds then above 0)."""

    low: float | int
    high: float | int
    log: bool = False

    @model_validator(mode="after")
    def _ordered(self) -> Range:
        if self.high < self.low:
            raise ValueError(f"high {self.high} is below low {self.low}")
        if self.log and self.low <= 0:
            raise ValueError(f"log: expected low above 0, got {self.low}")
        return self


class RandomSpec(_Strict):
    """``random:``: ``n`` cells, each key drawn from its range or list with generator
    ``seed``."""

    n: int = Field(ge=1)
    seed: int = 0
    space: dict[str, Range | list[Any]]

    @field_validator("space")
    @classmethod
    def _not_empty(cls, v: dict[str, Any]) -> dict[str, Any]:
        if not v:
            raise ValueError("empty space: name at least one key to vary")
        for key, choices in v.items():
            if isinstance(choices, list) and not choices:
                raise ValueError(f"{key}: empty list of choices")
        return v


class WorldsSpec(_Strict):
    """``worlds:``: ``n`` sampled worlds, world ``i`` from sampler seed ``sampler_seed + i``
    (as ``hybrid-nav sample-worlds --seed S --n N``)."""

    sampler_seed: int = 0
    n: int = Field(ge=1)


class SweepSpec(_Strict):
    """A sweep SPEC (the module docstring shows one)."""

    name: str | None = None
    scenario: str | None = None
    worlds: WorldsSpec | None = None
    grid: dict[str, list[Any]] | None = None
    random: RandomSpec | None = None
    seeds: list[int] | int = Field(default_factory=lambda: [0])
    episodes: int = Field(1, ge=1)

    @field_validator("grid")
    @classmethod
    def _grid(cls, v: dict[str, list[Any]] | None) -> dict[str, list[Any]] | None:
        if v is None:
            return v
        if not v:
            raise ValueError("empty grid: name at least one key with a list of values")
        for key, values in v.items():
            if not values:
                raise ValueError(f"{key}: empty list of values")
        return v

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v: list[int] | int) -> list[int] | int:
        if isinstance(v, int) and v < 1:
            raise ValueError("expected a positive count of seeds or a list of seeds")
        if isinstance(v, list) and not v:
            raise ValueError("expected at least one seed")
        return v

    @model_validator(mode="after")
    def _one_base(self) -> SweepSpec:
        if (self.scenario is None) == (self.worlds is None):
            raise ValueError(
                "give exactly one of scenario: (a name or path) and worlds: {sampler_seed, n}"
            )
        if self.grid is not None and self.random is not None:
            raise ValueError("give grid: or random:, not both")
        return self

    @property
    def seed_list(self) -> list[int]:
        return list(range(self.seeds)) if isinstance(self.seeds, int) else list(self.seeds)


@dataclass
class Cell:
    """One cell of a sweep: its parameters and validated scenario."""

    index: int
    params: dict[str, Any]
    scenario: Scenario
    data: dict[str, Any]
    id: str = ""
    episodes: list[dict[str, Any]] = field(default_factory=list)


# ---------------------------------------------------------------------------------- the spec
def read_yaml(path: str | Path, source: str, error: type[Exception]) -> Any:
    """The YAML document in ``path``, read with the line-tracking loader (so an error can name
    a key's line); ``error`` with one line naming ``source`` when the file cannot be read or
    is not YAML."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise error(f"{source}: cannot read file ({exc.strerror or exc})") from None
    try:
        return yaml.load(text, Loader=_LineLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        raise error(f"{source}: <yaml>{where}: malformed YAML") from None


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep SPEC (:class:`SweepError`, one line, on any mistake)."""
    source = str(path)
    data = read_yaml(path, source, SweepError)
    if not isinstance(data, dict):
        raise SweepError(
            f"{source}: <top>: expected a mapping with scenario: or worlds:, "
            f"grid: or random:, seeds:, episodes:"
        )
    try:
        return SweepSpec.model_validate(dict(data))
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = tuple(
            p
            for p in err["loc"]
            if not (
                isinstance(p, str)
                and ("[" in p or p in {"int", "float", "list", "dict", "str", "Range"})
            )
        )
        msg = _pydantic_message(err)
        if loc[:1] == ("seeds",):
            msg = "expected a positive count of seeds or a list of integer seeds"
        if err["type"] == "extra_forbidden" and len(loc) == 1:
            msg = "unknown key; expected one of " + ", ".join(SweepSpec.model_fields)
        raise SweepError(error_line(source, loc, msg, data)) from None


def set_key(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``value`` at the dotted ``key`` of scenario data (intermediate mappings created;
    a digit indexes a list; a controller named by a string becomes ``{name: ...}`` to take a
    parameter)."""
    parts = key.split(".")
    node: Any = data
    for depth, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise KeyError(
                    f"{'.'.join(parts[: depth + 1])}: no list item {part} "
                    f"(the base has {len(node)})"
                )
            node = node[int(part)]
            continue
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        elif isinstance(child, str) and depth == 1 and parts[0] == "controllers":
            child = node[part] = {"name": child}
        elif not isinstance(child, dict | list):
            raise KeyError(f"{'.'.join(parts[: depth + 1])}: is {child!r}, not a mapping")
        node = child
    last = parts[-1]
    if isinstance(node, list):
        if not last.isdigit() or int(last) >= len(node):
            raise KeyError(f"{key}: no list item {last}")
        node[int(last)] = value
    else:
        node[last] = value


def _plain(data: Any) -> Any:
    """YAML data as plain dicts and lists (the loader's line-keeping mappings dropped)."""
    if isinstance(data, dict):
        return {k: _plain(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_plain(v) for v in data]
    return data


def _draw(rng: Any, choice: Range | list[Any]) -> Any:
    if isinstance(choice, list):
        return choice[int(rng.integers(len(choice)))]
    integer = isinstance(choice.low, int) and isinstance(choice.high, int)
    if choice.log:
        value = math.exp(float(rng.uniform(math.log(choice.low), math.log(choice.high))))
        return min(max(round(value), choice.low), choice.high) if integer else float(f"{value:.6g}")
    if integer:
        return int(rng.integers(choice.low, choice.high + 1))
    return round(float(rng.uniform(choice.low, choice.high)), 6)


def draw_space(space: dict[str, Range | list[Any]], n: int, seed: int) -> list[dict[str, Any]]:
    """``n`` points of a random space (``{KEY: Range | [choices]}``), each key drawn in turn
    from one generator seeded with ``seed`` (what ``random:`` cells and ``hybrid-nav tune``'s
    trials take)."""
    import numpy as np

    rng = np.random.default_rng(seed)
    return [{k: _draw(rng, c) for k, c in space.items()} for _ in range(n)]


def grid_params(spec: SweepSpec) -> list[dict[str, Any]]:
    """The values of each cell (before the worlds): the grid's product in the order its keys
    are listed, ``random.n`` draws, or one empty cell."""
    if spec.grid is not None:
        keys = list(spec.grid)
        return [
            dict(zip(keys, combo, strict=True))
            for combo in itertools.product(*(spec.grid[k] for k in keys))
        ]
    if spec.random is not None:
        return draw_space(spec.random.space, spec.random.n, spec.random.seed)
    return [{}]


def base_scenarios(
    spec: SweepSpec, spec_path: str
) -> list[tuple[dict[str, Any], dict[str, Any], str]]:
    """``(params, data, source)`` of each base: the named scenario, or each sampled world
    (its params ``{"world": NAME}``)."""
    if spec.worlds is not None:
        from hybrid_nav.sim.sampling import sample_scenarios

        worlds = sample_scenarios(spec.worlds.n, spec.worlds.sampler_seed)
        return [({"world": d["name"]}, _plain(d), f"<sampled world {d['seed']}>") for d in worlds]
    name = str(spec.scenario)
    path = Path(name)
    if not path.is_absolute() and not path.exists() and len(path.parts) > 1:
        path = Path(spec_path).parent / name  # a path relative to the SPEC
    try:
        base = load_scenario(path if path.exists() else name)
    except ScenarioError as exc:
        raise SweepError(f"{spec_path}: scenario: {exc}") from None
    return [({}, _plain(base.raw), base.source)]


def build_cells(spec: SweepSpec, spec_path: str) -> list[Cell]:
    """Every cell, its scenario validated (:class:`SweepError` names the cell and the key)."""
    from hybrid_nav.behaviours import scenario_tree

    cells: list[Cell] = []
    for base_params, base, source in base_scenarios(spec, spec_path):
        for values in grid_params(spec):
            index = len(cells)
            params = {**base_params, **values}
            label = f"{spec_path}: cell {index} ({_params_text(params)})"
            data = copy.deepcopy(base)
            for key, value in values.items():
                try:
                    set_key(data, key, value)
                except KeyError as exc:
                    raise SweepError(f"{label}: {exc.args[0]}") from None
            try:
                scenario = parse_scenario(data, source)
                scenario_tree(scenario)
            except ScenarioError as exc:
                raise SweepError(f"{label}: {exc}") from None
            cells.append(Cell(index, params, scenario, data))
    return cells


def _params_text(params: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in params.items()) or "base"


def portable(cell: Cell) -> dict[str, Any]:
    """The cell's scenario data with its checkpoint files as absolute paths (so that
    ``cells/ID.yaml`` runs from where it is written)."""
    data = copy.deepcopy(cell.data)
    for phase, choice in (data.get("controllers") or {}).items():
        chosen = getattr(cell.scenario.controllers, phase, None)
        if isinstance(choice, dict) and "checkpoint" in choice and chosen is not None:
            choice["checkpoint"] = chosen.params.get("checkpoint", choice["checkpoint"])
    return data


def cell_id(cell: Cell, seeds: list[int], episodes: int) -> str:
    """A stable id of what a cell runs: its scenario data, seeds and episodes per seed."""
    blob = json.dumps(
        {"scenario": cell.data, "seeds": seeds, "episodes": episodes}, sort_keys=True, default=str
    )
    return hashlib.sha1(blob.encode()).hexdigest()[:12]


# ---------------------------------------------------------------------------------- scoring
def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95 % by default); ``(0, 1)`` for n = 0."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (round(max(0.0, centre - half), 4), round(min(1.0, centre + half), 4))


def cell_record(cell: Cell) -> dict[str, Any]:
    """The cell as sweep.json lists it."""
    eps = sorted(cell.episodes, key=lambda e: (e["seed"], e["index"]))
    n = len(eps)
    k = sum(1 for e in eps if e["success"])
    rtfs = [e["rtf"] for e in eps if e["rtf"] is not None]
    return {
        "id": cell.id,
        "index": cell.index,
        "params": cell.params,
        "scenario": cell.scenario.name,
        "n": n,
        "successes": k,
        "success_rate": round(k / n, 4) if n else 0.0,
        "ci95": list(wilson(k, n)),
        "median_rtf": round(statistics.median(rtfs), 3) if rtfs else None,
        "failures": dict(Counter(e["failure"] for e in eps if not e["success"]).most_common()),
        "episodes": eps,
    }


def episode_record(outcome: Any) -> dict[str, Any]:
    res = outcome.result
    run_seed = outcome.job.key[1]
    return {
        "seed": run_seed,
        "index": res.index,
        "episode_seed": res.seed,
        "success": bool(res.success),
        "failure": res.failure,
        "failure_detail": res.failure_detail,
        "sim_seconds": round(res.sim_seconds, 3),
        "rtf": round(res.real_time_factor, 3) if outcome.ran else None,
        "node": outcome.node,
        "node_ip": outcome.node_ip,
    }


# ---------------------------------------------------------------------------------- outputs
CSV_FIELDS = (
    "index",
    "id",
    "params",
    "n",
    "successes",
    "success_rate",
    "ci95_low",
    "ci95_high",
    "median_rtf",
    "failures",
)


def sweep_csv(records: list[dict[str, Any]]) -> str:
    """One row per cell (``params`` and ``failures`` as JSON)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_FIELDS)
    for r in records:
        w.writerow(
            [
                r["index"],
                r["id"],
                json.dumps(r["params"]),
                r["n"],
                r["successes"],
                r["success_rate"],
                r["ci95"][0],
                r["ci95"][1],
                r["median_rtf"],
                json.dumps(r["failures"]),
            ]
        )
    return buf.getvalue()


def sweep_png(path: Path, records: list[dict[str, Any]], title: str) -> None:
    """Success rate per cell with its 95 % Wilson interval."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = max(len(records), 1)
    fig, ax = plt.subplots(figsize=(min(2.0 + 0.7 * n, 24.0), 4.6), dpi=100)
    xs = list(range(len(records)))
    rates = [r["success_rate"] for r in records]
    lo = [r["success_rate"] - r["ci95"][0] for r in records]
    hi = [r["ci95"][1] - r["success_rate"] for r in records]
    ax.bar(xs, rates, color="#1565c0", alpha=0.8)
    ax.errorbar(xs, rates, yerr=[lo, hi], fmt="none", ecolor="black", capsize=4)
    ax.set_xticks(xs)
    ax.set_xticklabels(
        [
            "\n".join(f"{k.split('.')[-1]}={v}" for k, v in r["params"].items()) or "base"
            for r in records
        ],
        fontsize=7,
        rotation=0,
    )
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate (95 % Wilson interval)")
    ax.set_title(title)
    fig.tight_layout()
    save_figure_png(fig, path)


# ---------------------------------------------------------------------------------- running
def run_sweep(
    spec_path: str | Path,
    out: str | Path,
    workers: int | None = 1,
    address: str = "local",
    progress: bool = True,
) -> dict[str, Any]:
    """Run (or resume) the sweep of ``spec_path`` into ``out`` and return sweep.json's document.

    Args:
        spec_path: the sweep SPEC (YAML).
        out: the output folder (its ``cells/`` are the resume state).
        workers: episodes at once (:func:`hybrid_nav.runner.executor.make_executor`).
        address: ``"local"`` or a Ray head node's ``HOST:PORT``.
        progress: a progress bar on stderr (cells and episodes done).

    Raises:
        SweepError: the SPEC or one of its cells is invalid (nothing has run yet).
        UsageError: ``workers`` < 1, an unreachable address, or an online learner with
            more than one worker.
    """
    from tqdm import tqdm

    from hybrid_nav.runner.episode import episode_seeds
    from hybrid_nav.runner.executor import (
        EpisodeJob,
        check_parallel,
        check_reachable,
        check_workers,
        make_executor,
        parse_address,
    )

    check_workers(workers)
    parse_address(address)
    spec_path = str(spec_path)
    spec = load_spec(spec_path)
    cells = build_cells(spec, spec_path)
    seeds = spec.seed_list
    parallel = address != "local" or (workers or 1) > 1
    for cell in cells:
        cell.id = cell_id(cell, seeds, spec.episodes)
        if parallel:
            check_parallel(
                cell.scenario,
                workers or 2,
                where=f"{spec_path}: cell {cell.index} ({_params_text(cell.params)})",
            )
    check_reachable(address)
    out_dir = Path(out)
    cells_dir = out_dir / "cells"
    cells_dir.mkdir(parents=True, exist_ok=True)
    records: dict[int, dict[str, Any]] = {}
    for cell in cells:
        done_file = cells_dir / f"{cell.id}.json"
        if done_file.is_file():
            try:
                rec = json.loads(done_file.read_text())
                rec["index"], rec["params"] = cell.index, cell.params
                records[cell.index] = rec
            except (OSError, json.JSONDecodeError):
                pass  # a damaged record: run the cell again
    todo = [c for c in cells if c.index not in records]
    per_cell = len(seeds) * spec.episodes
    jobs = []
    for cell in todo:
        atomic_write_text(
            cells_dir / f"{cell.id}.yaml",
            yaml.safe_dump(portable(cell), sort_keys=False, default_flow_style=None, width=100),
        )
        for s in seeds:
            for i, es in enumerate(episode_seeds(s, spec.episodes)):
                jobs.append(EpisodeJob(cell.scenario, es, i, key=(cell.index, s)))
    title = spec.name or Path(spec_path).stem
    doc: dict[str, Any] = {
        "spec": spec_path,
        "name": title,
        "backend": "inprocess",
        "workers": workers,
        "address": address,
        "seeds": seeds,
        "episodes_per_seed": spec.episodes,
    }

    def write_all(complete: bool) -> None:
        recs = [records[c.index] for c in cells if c.index in records]
        nodes = Counter(e["node"] for r in recs for e in r["episodes"])
        doc.update(
            complete=complete,
            cells_done=len(recs),
            cells_total=len(cells),
            nodes=dict(nodes.most_common()) if any(nodes) else {},
            cells=recs,
        )
        atomic_write_json(out_dir / "sweep.json", doc)
        atomic_write_text(out_dir / "sweep.csv", sweep_csv(recs))

    by_index = {c.index: c for c in cells}
    skipped = len(records)
    doc["skipped"] = skipped
    bar = tqdm(
        total=len(cells) * per_cell,
        initial=skipped * per_cell,
        desc=title,
        unit="ep",
        disable=not progress,
        file=sys.stderr,
        dynamic_ncols=True,
    )
    bar.set_postfix(cells=f"{skipped}/{len(cells)}")
    executor = None
    try:
        if jobs:
            t0 = time.perf_counter()
            executor = make_executor(workers, address)
            doc["executor_start_s"] = round(time.perf_counter() - t0, 2)
            doc["backend"] = executor.backend
            doc["workers"] = executor.workers
            for outcome in executor.imap(jobs, ordered=False):
                cell = by_index[outcome.job.key[0]]
                cell.episodes.append(episode_record(outcome))
                bar.update(1)
                if len(cell.episodes) == per_cell:
                    rec = cell_record(cell)
                    atomic_write_json(cells_dir / f"{cell.id}.json", rec)
                    records[cell.index] = rec
                    write_all(complete=False)
                    bar.set_postfix(cells=f"{len(records)}/{len(cells)}")
        elif (out_dir / "sweep.json").is_file():  # keep the backend that ran the cells
            try:
                old = json.loads((out_dir / "sweep.json").read_text())
                doc["backend"], doc["workers"] = (
                    old.get("backend", "inprocess"),
                    old.get("workers", workers),
                )
            except (OSError, json.JSONDecodeError):
                pass
    finally:
        bar.close()
        if executor is not None:
            executor.close()
    write_all(complete=True)
    ordered = [records[c.index] for c in cells]
    sweep_png(out_dir / "sweep.png", ordered, title)
    return doc


def cmd_sweep(args: argparse.Namespace) -> int:
    doc = run_sweep(
        args.spec, args.out, workers=args.workers, address=args.address, progress=not args.quiet
    )
    cells = doc["cells"]
    print(
        f"{doc['name']}: {len(cells)} cells ({doc['skipped']} already done), "
        f"{sum(c['n'] for c in cells)} episodes on {doc['backend']} "
        f"(workers {doc['workers']}); outputs in {args.out}"
    )
    for c in cells:
        lo, hi = c["ci95"]
        print(
            f"  cell {c['index']}: {_params_text(c['params'])}: success {c['successes']}/"
            f"{c['n']} ({c['success_rate']:.2f}, 95 % CI {lo:.2f}-{hi:.2f})"
        )
    if len(doc.get("nodes", {})) > 1:
        print("  episodes per node: " + ", ".join(f"{k[:8]}: {v}" for k, v in doc["nodes"].items()))
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The ``sweep`` sub-command."""
    p = sub.add_parser(
        "sweep",
        help="run a scenario over a grid of its keys, seeds and worlds",
        description="Run every cell of a sweep SPEC (a base scenario, the keys "
        "to vary, seeds and episodes per seed) and write sweep.json, sweep.csv "
        "and sweep.png; run again to resume (finished cells are skipped).",
    )
    p.add_argument("spec", help="sweep SPEC (YAML)")
    p.add_argument("--out", required=True, help="output directory (also the resume state)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_executor_options(p)
    p.set_defaults(func=cmd_sweep)


__all__ = [
    "Range",
    "RandomSpec",
    "SweepError",
    "SweepSpec",
    "build_cells",
    "cell_id",
    "draw_space",
    "grid_params",
    "load_spec",
    "run_sweep",
    "set_key",
    "wilson",
]
