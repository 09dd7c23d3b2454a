"""``run --record rerun``: episode_I.rrd read back through Rerun's own API (rerun.chunk)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

SCENARIO = """\
name: rr
seed: 7
world:
  arena: {size: [6.0, 6.0]}
  robot: {start: [0.2, 0.4, 10.0]}
  table: {position: [2.0, 0.0], yaw_deg: 0}
  landmark: {colour: red}
tree: lecture
controllers: {approach: scripted, dock: scripted, grasp: ik}
limits: {max_sim_seconds: 60}
faults:
  - {kind: push, phase: approach, after_s: 1, force_n: 150, duration_s: 0.2}
"""

ENTITIES = {
    "/camera/omni",
    "/camera/omni/outline",
    "/camera/forward",
    "/camera/forward/outline",
    "/top/arena",
    "/top/robot",
    "/top/rays",
    "/top/path",
    "/top/faults",
    "/tree",
    "/events",
    "/controller/v",
    "/controller/omega",
    "/controller/grasp",
    "/blackboard",
}


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from hybrid_nav.cli import main

    tmp = tmp_path_factory.mktemp("rerun")
    path = tmp / "rr.yaml"
    path.write_text(SCENARIO)
    out = tmp / "out"
    assert (
        main(["run", str(path), "--out", str(out), "--quiet", "--no-report", "--record", "rerun"])
        == 0
    )
    return out


def _column(store, entity: str, name: str) -> list:
    values = []
    for chunk in store.stream().to_chunks():
        if chunk.entity_path == entity and not chunk.is_static:
            batch = chunk.to_record_batch()
            if name in batch.schema.names:
                values += batch.column(batch.schema.names.index(name)).to_pylist()
    return values


@pytest.mark.slow
def test_recording_has_the_entities_and_the_sim_time_timeline(run: Path):
    from rerun.chunk import RrdReader

    episode = json.loads((run / "results.json").read_text())["episodes"][0]
    assert episode["success"]
    assert not (run / "report_0.html").exists()
    store = RrdReader(run / "episode_0.rrd").store()
    schema = store.schema()
    assert ENTITIES <= set(schema.entity_paths())
    assert "sim_time" in {c.name for c in schema.index_columns()}
    times = [t.total_seconds() for t in _column(store, "/top/robot", "sim_time")]
    ticks = round(episode["sim_seconds"] * 10)
    assert len(times) == ticks  # one pose per tick, on the simulated clock
    assert times[0] == 0.0 and times[-1] == pytest.approx(episode["sim_seconds"] - 0.1, abs=1e-6)
    events = [t for row in _column(store, "/events", "TextLog:text") for t in row]
    assert "phase dock" in events and "phase grasp" in events
    assert any(e.startswith("fault push") for e in events)
    assert events[-1] == "episode success"


@pytest.mark.slow
def test_tree_nodes_change_colour(run: Path):
    from rerun.chunk import RrdReader

    store = RrdReader(run / "episode_0.rrd").store()
    records = [json.loads(line) for line in (run / "ticks.jsonl").read_text().splitlines()]
    structure = records[0]["tree"]
    labels = _column(store, "/tree", "GraphNodes:labels")
    colours = _column(store, "/tree", "GraphNodes:colors")
    assert labels[0] == [n["name"] for n in structure]
    assert len({tuple(c) for c in colours}) > 3  # the statuses moved on over the episode
    v = [x for row in _column(store, "/controller/v", "Scalars:scalars") for x in row]
    assert max(v) > 0.1  # the approach drove forward


def test_spawn_needs_record_rerun_and_a_display(tmp_path, capsys, monkeypatch):
    """``--spawn`` (a live viewer) is one line, exit 2, before any work: without
    ``--record rerun``, and without a display."""
    from hybrid_nav.cli import main

    monkeypatch.delenv("DISPLAY", raising=False)
    out = tmp_path / "o"
    assert main(["run", "lecture", "--spawn", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--spawn: expected --record rerun" in err, err
    assert (
        main(["run", "lecture", "--record", "rerun", "--spawn", "--out", str(out), "--quiet"]) == 2
    )
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--spawn: no display" in err, err
    assert not out.exists()
