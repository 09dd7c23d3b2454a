"""The node-status trace of ticks.jsonl (stable node ids, changes only, JSON-safe blackboard) and
the report page's data (no NaN, nothing that closes its script element)."""

from __future__ import annotations

import json

import numpy as np
import py_trees
from py_trees.common import Status

from hybrid_nav.runner.recording import StatusTrace, json_safe, tree_structure


def _tree() -> py_trees.behaviour.Behaviour:
    # succeeds on its third tick: a queue that runs twice, then the selector
    count = py_trees.behaviours.StatusQueue(
        "queue", queue=[Status.RUNNING, Status.RUNNING, Status.SUCCESS], eventually=None
    )
    return py_trees.composites.Sequence(
        "root",
        memory=True,
        children=[
            count,
            py_trees.composites.Selector(
                "pick",
                memory=False,
                children=[py_trees.behaviours.Failure("no"), py_trees.behaviours.Success("yes")],
            ),
        ],
    )


def test_structure_is_pre_order_and_stable():
    a, b = tree_structure(_tree()), tree_structure(_tree())
    assert a == b
    assert [n["name"] for n in a] == ["root", "queue", "pick", "no", "yes"]
    assert a[0]["children"] == [1, 2] and a[2]["children"] == [3, 4]
    assert a[2]["type"] == "Selector"


def test_deltas_hold_only_changes_and_rebuild_every_status():
    py_trees.blackboard.Blackboard.clear()
    root = _tree()
    tree = py_trees.trees.BehaviourTree(root)
    trace = StatusTrace(root)
    nodes = trace.nodes
    rebuilt = ["INVALID"] * len(nodes)
    deltas = []
    storage = py_trees.blackboard.Blackboard
    for k in range(4):
        storage.set("/count", k // 2)
        storage.set("/big", np.zeros((10, 10)))
        storage.set("/phase", f"p{k}")  # in every tick record anyway: not in "bb"
        tree.tick()
        d = trace.delta()
        deltas.append(d)
        for c in d.get("nodes", []):
            rebuilt[c["id"]] = c["status"]
            assert nodes[c["id"]].name == c["name"]
        assert rebuilt == [n.status.name for n in nodes]
    json.dumps(deltas, allow_nan=False)
    # tick 1 changes no node: the queue is still running and nothing else was ticked
    assert "nodes" not in deltas[1]
    assert deltas[0]["bb"]["/count"] == 0 and "/count" not in deltas[1].get("bb", {})
    assert deltas[2]["bb"] == {"/count": 1}
    assert all("/phase" not in d.get("bb", {}) for d in deltas)
    assert deltas[0]["bb"]["/big"] == {
        "shape": [10, 10],
        "dtype": "float64",
        "min": 0.0,
        "max": 0.0,
    }
    ids = {c["id"] for c in deltas[2]["nodes"]}
    assert ids == {0, 1, 2, 3, 4}  # root succeeded: every node got a status that tick
    py_trees.blackboard.Blackboard.clear()


def test_json_safe():
    assert json_safe(float("nan")) is None
    assert json_safe(np.float32(0.123456)) == 0.1235
    assert json_safe(np.arange(3)) == [0, 1, 2]
    assert json_safe(list(range(40))) == {"len": 40}
    assert json_safe(object()) == "<object>"
    assert json_safe({"a": (1.23456, None)}) == {"a": [1.2346, None]}


def test_report_data_has_no_nan():
    from hybrid_nav.runner.report import report_html

    tree = [{"id": 0, "name": "__DATA__ </script>", "type": "Success", "children": []}]
    ticks = [
        {
            "t": 0.0,
            "status": "SUCCESS",
            "running": None,
            "phase": None,
            "pose": [0.0, 0.0, 0.0],
            "failure": None,
            "landmark": {"range_m": float("nan")},
            "nodes": [{"id": 0, "name": "x", "status": "SUCCESS"}],
        }
    ]
    episode = {"seed": 1, "success": True, "phases": [], "sim_seconds": 0.1, "faults": []}
    page = report_html("t", episode, tree, ticks)
    assert "NaN" not in page and '"range_m":null' in page
    assert page.count("</script>") == 2  # the node's name cannot close the data element
