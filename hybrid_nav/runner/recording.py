"""Run outputs, all written atomically: results.json, ticks.jsonl and the tree dumps.

``results.json``: ``scenario``, ``complete`` (false while the run goes on or after it was
stopped), ``episodes_requested``, ``episodes_done``, ``success_rule`` (the conditions scored,
``[{name, params}]``, all must hold: :mod:`hybrid_nav.success`), ``success_rate`` and
``episodes`` (per episode ``index``, ``seed``,
``success``, ``phases`` ``[{name, start_s, end_s, status}]``, ``sim_seconds``,
``wall_seconds``, ``real_time_factor``, ``failure``, ``failure_detail``: the failing
behaviour's reason, e.g. ``DOCK_FAILED`` / ``not docked after 40 s``, or the condition that did
not hold, e.g. ``AT_POSE_NOT_MET``; None on success; ``success_conditions``: ``[{name, met}]``).
``ticks.jsonl``: per episode, first a tree record ``{episode, tree: [{id, name, type,
children}]}`` (:func:`tree_structure`: the nodes in pre-order, ``id`` = pre-order number, stable
across runs of the same tree), then one JSON object per tick (episode, tick, t, status, running,
phase, landmark, forward_landmark, failure, pose, and the node-status trace of
:class:`StatusTrace`: ``nodes`` = ``[{id, name, status, msg}]`` of the nodes whose status or
feedback message changed since the previous tick, ``bb`` = the other blackboard keys whose
JSON-safe value changed, ``{key: value}``; both absent when nothing changed; the record's
``phase``, ``landmark``, ``forward_landmark`` and ``failure`` are those blackboard keys' values
at every tick, so ``bb`` leaves them out).
``tree.dot`` / ``tree.svg`` / ``tree.png``: the py_trees display of the tree (svg and png need
the graphviz ``dot`` binary and are skipped with a warning without it).
"""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np
import py_trees

from hybrid_nav.fileio import atomic_write_bytes, atomic_write_json, atomic_write_text

WALL_FIELDS = ("wall_seconds", "real_time_factor")


def results_document(
    scenario_name: str,
    episodes: list[dict[str, Any]],
    requested: int | None = None,
    rule: list[dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """The results of the ``episodes`` done so far out of ``requested`` (default: as many as
    done), scored by ``rule`` (the success conditions, ``success_rule``). ``complete`` is true
    once every requested episode is done; a run that was stopped leaves ``complete: false``
    with the episodes it finished. ``success_rate`` is over the episodes done."""
    n = len(episodes)
    requested = n if requested is None else int(requested)
    rate = sum(1 for e in episodes if e["success"]) / n if n else 0.0
    return {
        "scenario": scenario_name,
        "complete": n >= requested,
        "episodes_requested": requested,
        "episodes_done": n,
        "success_rule": list(rule or []),
        "success_rate": round(rate, 4),
        "episodes": episodes,
    }


def write_results(out: Path, doc: dict[str, Any]) -> Path:
    path = Path(out) / "results.json"
    atomic_write_json(path, doc)
    return path


def write_ticks(out: Path, ticks: list[dict[str, Any]]) -> Path:
    path = Path(out) / "ticks.jsonl"
    atomic_write_text(path, "".join(json.dumps(t, separators=(",", ":")) + "\n" for t in ticks))
    return path


# ------------------------------------------------------------------------- node-status trace
BB_SKIPPED = ("/episode", "/percept")
"""Blackboard keys the trace leaves out: the episode context and the raw percept (images)."""
BB_IN_RECORD = ("/phase", "/landmark", "/forward_landmark", "/failure")
"""Blackboard keys every tick record carries anyway (as ``phase``, ``landmark``, ...)."""
MAX_ITEMS = 16
"""Arrays and lists longer than this are summarised (``{shape, dtype, min, max}`` /
``{len}``) rather than written out."""


def tree_structure(root: py_trees.behaviour.Behaviour) -> list[dict[str, Any]]:
    """The tree's nodes in pre-order: ``{id, name, type, children}`` (``id`` = pre-order
    number; ``children`` = their ids). The same tree gives the same ids in every run."""
    nodes = _preorder(root)
    index = {id(n): i for i, n in enumerate(nodes)}
    return [
        {
            "id": i,
            "name": n.name,
            "type": type(n).__name__,
            "children": [index[id(c)] for c in n.children],
        }
        for i, n in enumerate(nodes)
    ]


def _preorder(root: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    out: list[py_trees.behaviour.Behaviour] = []
    stack = [root]
    while stack:
        node = stack.pop()
        out.append(node)
        stack.extend(reversed(node.children))
    return out


def json_safe(value: Any, depth: int = 0) -> Any:
    """``value`` as JSON-safe data: floats rounded to 4 digits (non-finite ones as None), numpy
    scalars as numbers, small arrays and lists as lists, long ones summarised, dataclasses as
    mappings, other objects as ``"<TypeName>"``."""
    if value is None or isinstance(value, bool | int | str):
        return value[:200] if isinstance(value, str) else value
    if isinstance(value, float):
        return round(value, 4) if math.isfinite(value) else None
    if isinstance(value, np.generic):
        return json_safe(value.item(), depth)
    if depth > 4:
        return f"<{type(value).__name__}>"
    if isinstance(value, np.ndarray):
        if value.size <= MAX_ITEMS:
            return json_safe(value.tolist(), depth + 1)
        summary: dict[str, Any] = {"shape": list(value.shape), "dtype": str(value.dtype)}
        if value.dtype.kind in "fiu" and value.size:
            summary.update(min=json_safe(float(value.min())), max=json_safe(float(value.max())))
        return summary
    if isinstance(value, dict):
        if len(value) > 2 * MAX_ITEMS:
            return {"len": len(value)}
        return {str(k): json_safe(v, depth + 1) for k, v in value.items()}
    if isinstance(value, list | tuple):
        if len(value) > MAX_ITEMS:
            return {"len": len(value)}
        return [json_safe(v, depth + 1) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {
            f.name: json_safe(getattr(value, f.name), depth + 1) for f in dataclasses.fields(value)
        }
    return f"<{type(value).__name__}>"


class StatusTrace:
    """What changed in a tree and on the blackboard since the previous :meth:`delta`.

    ``StatusTrace(root)`` remembers every node (pre-order, ids as :func:`tree_structure`);
    :meth:`delta` after each tick returns ``{"nodes": [...], "bb": {...}}`` with only the
    nodes whose ``(status, feedback_message)`` changed and the blackboard keys whose
    :func:`json_safe` value changed (all keys but ``skipped``: :data:`BB_SKIPPED` and
    :data:`BB_IN_RECORD` by default); empty parts are left out."""

    def __init__(
        self,
        root: py_trees.behaviour.Behaviour,
        skipped: tuple[str, ...] = BB_SKIPPED + BB_IN_RECORD,
    ) -> None:
        self.nodes = _preorder(root)
        self.structure = tree_structure(root)
        self.skipped = set(skipped)
        self._status: list[tuple[str, str]] = [("INVALID", "")] * len(self.nodes)
        self._bb: dict[str, Any] = {}

    def delta(self) -> dict[str, Any]:
        changed = []
        for i, node in enumerate(self.nodes):
            now = (node.status.name, str(node.feedback_message or ""))
            if now != self._status[i]:
                self._status[i] = now
                entry: dict[str, Any] = {"id": i, "name": node.name, "status": now[0]}
                if now[1]:
                    entry["msg"] = now[1][:200]
                changed.append(entry)
        bb: dict[str, Any] = {}
        storage = py_trees.blackboard.Blackboard.storage
        for key in sorted(storage):
            if key in self.skipped:
                continue
            value = json_safe(storage[key])
            if key not in self._bb or self._bb[key] != value:
                self._bb[key] = value
                bb[key] = value
        for key in [k for k in self._bb if k not in storage]:
            del self._bb[key]
            bb[key] = None
        out: dict[str, Any] = {}
        if changed:
            out["nodes"] = changed
        if bb:
            out["bb"] = bb
        return out


def tree_record(episode: int, structure: list[dict[str, Any]]) -> dict[str, Any]:
    """The first record of an episode in ``ticks.jsonl``: its tree's structure."""
    return {"episode": episode, "tree": structure}


def strip_wall_fields(doc: dict[str, Any]) -> dict[str, Any]:
    """A results document without the wall-clock fields (for determinism checks)."""
    return {
        **doc,
        "episodes": [{k: v for k, v in e.items() if k not in WALL_FIELDS} for e in doc["episodes"]],
    }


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
    return graph.create(format=fmt)  # type: ignore[return-value]  # pydot says str: it is bytes


def write_tree_files(root: py_trees.behaviour.Behaviour, out: Path) -> list[Path]:
    out = Path(out)
    written = [out / "tree.dot"]
    atomic_write_text(written[0], tree_dot(root))
    if not have_graphviz():
        print(
            "hybrid-nav: warning: graphviz 'dot' not found; tree.svg/tree.png skipped",
            file=sys.stderr,
        )
        return written
    for fmt in ("svg", "png"):
        path = out / f"tree.{fmt}"
        atomic_write_bytes(path, tree_image(root, fmt))
        written.append(path)
    return written
