"""Run outputs, all written atomically: results.json, ticks.jsonl and the tree dumps.

``results.json``: ``scenario``, ``complete`` (false while the run goes on or after it was
stopped), ``episodes_requested``, ``episodes_done``, ``success_rule`` (the conditions scored,
``[{name, params}]``, all must hold: :mod:`hybrid_nav.success`), ``success_rate`` and
``episodes`` (per episode ``index``, ``seed``,
``success``, ``phases`` ``[{name, start_s, end_s, status}]``, ``sim_seconds``,
``wall_seconds``, ``real_time_factor``, ``failure``, ``failure_detail``: the failing
behaviour's reason, e.g. ``DOCK_FAILED`` / ``not docked after 40 s``, or the condition that did
not hold, e.g. ``AT_POSE_NOT_MET``; None on success; ``success_conditions``: ``[{name, met}]``).
``ticks.jsonl``: one JSON object per tick (episode, tick, t, status, running, phase,
landmark, forward_landmark, failure, pose).
``tree.dot`` / ``tree.svg`` / ``tree.png``: the py_trees display of the tree (svg and png need
the graphviz ``dot`` binary and are skipped with a warning without it).
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path
from typing import Any

import py_trees

from hybrid_nav.fileio import atomic_write_bytes, atomic_write_json, atomic_write_text

WALL_FIELDS = ("wall_seconds", "real_time_factor")


def results_document(scenario_name: str, episodes: list[dict[str, Any]],
                     requested: int | None = None,
                     rule: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """The results of the ``episodes`` done so far out of ``requested`` (default: as many as
    done), scored by ``rule`` (the success conditions, ``success_rule``). ``complete`` is true
    once every requested episode is done; a run that was stopped leaves ``complete: false``
    with the episodes it finished. ``success_rate`` is over the episodes done."""
    n = len(episodes)
    requested = n if requested is None else int(requested)
    rate = sum(1 for e in episodes if e["success"]) / n if n else 0.0
    return {"scenario": scenario_name, "complete": n >= requested,
            "episodes_requested": requested, "episodes_done": n,
            "success_rule": list(rule or []),
            "success_rate": round(rate, 4), "episodes": episodes}


def write_results(out: Path, doc: dict[str, Any]) -> Path:
    path = Path(out) / "results.json"
    atomic_write_json(path, doc)
    return path


def write_ticks(out: Path, ticks: list[dict[str, Any]]) -> Path:
    path = Path(out) / "ticks.jsonl"
    atomic_write_text(path, "".join(json.dumps(t, separators=(",", ":")) + "\n" for t in ticks))
    return path


def strip_wall_fields(doc: dict[str, Any]) -> dict[str, Any]:
    """A results document without the wall-clock fields (for determinism checks)."""
    return {**doc, "episodes": [{k: v for k, v in e.items() if k not in WALL_FIELDS}
                                for e in doc["episodes"]]}


# ------------------------------------------------------------------------------ tree dumps
def tree_ascii(root: py_trees.behaviour.Behaviour) -> str:
    return py_trees.display.ascii_tree(root)


def tree_dot(root: py_trees.behaviour.Behaviour) -> str:
    return py_trees.display.dot_tree(root).to_string()


def have_graphviz() -> bool:
    return shutil.which("dot") is not None


def tree_image(root: py_trees.behaviour.Behaviour, fmt: str) -> bytes:
    """The tree rendered by graphviz as ``svg`` or ``png`` bytes (RuntimeError without dot)."""
    if not have_graphviz():
        raise RuntimeError("graphviz 'dot' is not installed")
    graph = py_trees.display.dot_tree(root)
    return graph.create(format=fmt)


def write_tree_files(root: py_trees.behaviour.Behaviour, out: Path) -> list[Path]:
    out = Path(out)
    written = [out / "tree.dot"]
    atomic_write_text(written[0], tree_dot(root))
    if not have_graphviz():
        print("hybrid-nav: warning: graphviz 'dot' not found; tree.svg/tree.png skipped",
              file=sys.stderr)
        return written
    for fmt in ("svg", "png"):
        path = out / f"tree.{fmt}"
        atomic_write_bytes(path, tree_image(root, fmt))
        written.append(path)
    return written
