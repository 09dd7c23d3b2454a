"""The Python API (``hybrid_nav.load_scenario``, ``run``, ``make_env``) and docs/python-api.md."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest

import hybrid_nav
from hybrid_nav.api import Results, Tick
from hybrid_nav.scenario import ScenarioError
from tests.helpers import ROOT

DOCK = {
    "name": "dock_only",
    "seed": 3,
    "world": {"robot": {"start": [0.9, 0.05, 5.0]}},
    "tree": {"sequence": {"children": ["dock", "stop_robot"]}},
    "success": ["docked", "tree"],
    "limits": {"max_sim_seconds": 12},
}


def test_load_scenario_by_name_path_and_dict(tmp_path: Path):
    assert hybrid_nav.load_scenario("lecture").name == "lecture"
    path = tmp_path / "s.yaml"
    path.write_text(json.dumps(DOCK))
    assert hybrid_nav.load_scenario(path).source == str(path)
    sc = hybrid_nav.load_scenario(DOCK)
    assert sc.source == "<memory>" and [c.name for c in sc.success] == ["docked", "tree"]
    assert hybrid_nav.load_scenario(sc) is sc
    with pytest.raises(
        ScenarioError,
        match=r"^<memory>: tree.sequence.children\[0\]: unknown "
        r"behaviour 'nope'",
    ):
        hybrid_nav.load_scenario({**DOCK, "tree": {"sequence": {"children": ["nope"]}}})
    with pytest.raises(ScenarioError, match=r"^<memory>: episodes: "):
        hybrid_nav.load_scenario({**DOCK, "episodes": "two"})


@pytest.mark.slow
def test_run_calls_on_tick_every_tick_with_the_robots_own_readings(tmp_path: Path):
    ticks: list[Tick] = []
    out = tmp_path / "out"
    results = hybrid_nav.run(DOCK, episodes=1, seed=0, out=out, on_tick=ticks.append)
    assert isinstance(results, Results) and results.success_rate == 1.0 and len(results) == 1
    ep = results.episodes[0]
    assert ep["success"] and ep["index"] == 0
    assert len(ticks) == round(ep["sim_seconds"] * 10)
    assert [t.index for t in ticks] == list(range(len(ticks)))
    assert ticks[0].t == 0.0 and ticks[-1].t == pytest.approx(ep["sim_seconds"] - 0.1)
    assert {t.status for t in ticks[:-1]} == {"RUNNING"} and ticks[-1].status == "SUCCESS"
    assert ticks[-1].root.name == "sequence" and ticks[-1].root.status.name == "SUCCESS"
    last = ticks[-1]
    assert last.blackboard["/phase"] == "dock" and "/episode" not in last.blackboard
    with pytest.raises(TypeError):
        last.blackboard["/phase"] = "x"  # type: ignore[index]
    # what the robot sensed: rays shrinking as it closes on the table, odometry moving
    first_rays = ticks[1].sensors.ranges().distances.min()
    assert last.sensors.ranges().distances.min() < first_rays - 0.2
    assert last.sensors.odometry()[0] > ticks[0].sensors.odometry()[0] + 0.2
    assert not hasattr(last.sensors, "world") and not hasattr(last.sensors, "_robot")
    # the returned results are results.json's
    assert json.loads((out / "results.json").read_text()) == results.as_dict()


@pytest.mark.slow
def test_on_tick_watches_without_changing_the_episode():
    seen: list[Any] = []
    watched = hybrid_nav.run(
        DOCK,
        on_tick=lambda t: seen.append(
            (t.sensors.ranges(), t.sensors.odometry(), t.sensors.bumper(), t.sensors.gripper())
        ),
    )
    plain = hybrid_nav.run(DOCK)
    strip = ("wall_seconds", "real_time_factor")
    assert [{k: v for k, v in e.items() if k not in strip} for e in watched.episodes] == [
        {k: v for k, v in e.items() if k not in strip} for e in plain.episodes
    ]


def test_run_one_episode_of_a_run_has_its_seed():
    data = {
        **DOCK,
        "world": {"robot": {"start": "random"}},
        "tree": {"sequence": {"children": [{"wait": {"seconds": 0.2}}, "stop_robot"]}},
        "success": "tree",
    }
    full = hybrid_nav.run(data, episodes=3, seed=5)
    one = hybrid_nav.run(data, seed=5, episode=2)
    assert [e["index"] for e in full.episodes] == [0, 1, 2]
    assert [e["index"] for e in one.episodes] == [2]
    assert one.episodes[0]["seed"] == full.episodes[2]["seed"] != full.episodes[1]["seed"]


def test_make_env_by_task_and_by_id():
    env = hybrid_nav.make_env("dock", world="lecture")
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.close()
    env = hybrid_nav.make_env("Dock-v0")
    assert env.spec.id == "hybrid_nav/Dock-v0"
    env.close()
    from hybrid_nav.errors import UsageError

    with pytest.raises(UsageError, match="unknown task 'nope'"):
        hybrid_nav.make_env("nope")


def test_the_python_api_page_runs(capsys):
    text = (ROOT / "docs" / "python-api.md").read_text()
    code = re.findall(r"```python\n(.*?)```", text, re.S)[0]
    assert len(code.strip().splitlines()) <= 10
    exec(compile(code, "docs/python-api.md", "exec"), {})  # noqa: S102 - the page's own example
    rate, failure, n = capsys.readouterr().out.splitlines()[0].split()
    assert (rate, failure) == ("1.0", "None") and int(n) > 10


def test_gui_without_a_display_is_a_usage_error(monkeypatch: pytest.MonkeyPatch):
    import sys

    from hybrid_nav.errors import UsageError

    if not sys.platform.startswith("linux"):
        pytest.skip("DISPLAY is an X11 matter")
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(UsageError, match="--gui: no display"):
        hybrid_nav.run(DOCK, gui=True)
