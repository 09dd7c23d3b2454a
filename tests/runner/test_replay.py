"""Replay of a run's episodes and counterfactuals from a tick (short seeded runs)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from hybrid_nav.cli import main
from hybrid_nav.runner import run_scenario
from hybrid_nav.runner.replay import counterfactual, replay_episode
from hybrid_nav.scenario import load_scenario

SHORT = """name: short
seed: 3
tree: lecture
episodes: 2
limits: {max_sim_seconds: 8}
"""


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("replay")
    (tmp / "short.yaml").write_text(SHORT)
    out = tmp / "run"
    run_scenario(load_scenario(tmp / "short.yaml"), out=out, progress=False, plots=False)
    return out


@pytest.mark.slow
def test_run_writes_what_replay_needs(run_dir: Path) -> None:
    record = json.loads((run_dir / "run.json").read_text())
    results = json.loads((run_dir / "results.json").read_text())
    assert record["seeds"] == [e["seed"] for e in results["episodes"]]
    assert len(record["ticks"]) == 2 and all(t > 50 for t in record["ticks"])
    scenario = yaml.safe_load((run_dir / "scenario.yaml").read_text())
    assert scenario["limits"]["max_sim_seconds"] == 8
    assert scenario["controllers"]["dock"] == {"name": "scripted"}
    assert scenario["world"]["arena"]["size"] == [6.0, 6.0]  # defaults filled in


@pytest.mark.slow
def test_replay_reproduces_both_episodes(run_dir: Path, capsys: pytest.CaptureFixture) -> None:
    for i in (0, 1):
        assert main(["replay", str(run_dir), "--episode", str(i)]) == 0
        assert "reproduced" in capsys.readouterr().out
        doc = json.loads((run_dir / f"replay_{i}.json").read_text())
        assert doc["reproduced"] is True and doc["differences"] == []
        assert doc["replayed"]["phases"] == doc["recorded"]["phases"]
        assert doc["replayed"]["sim_seconds"] == pytest.approx(8.0)


@pytest.mark.slow
def test_replay_reports_differences(run_dir: Path, tmp_path: Path) -> None:
    # a run whose recorded outcome was changed is not reproduced, and says where
    copy = tmp_path / "run"
    copy.mkdir()
    for f in ("run.json", "scenario.yaml"):
        (copy / f).write_text((run_dir / f).read_text())
    results = json.loads((run_dir / "results.json").read_text())
    results["episodes"][0]["sim_seconds"] = 7.5
    results["episodes"][0]["phases"][0]["end_s"] = 1.0
    (copy / "results.json").write_text(json.dumps(results))
    doc = replay_episode(copy, 0)
    assert doc["reproduced"] is False
    keys = {d["key"] for d in doc["differences"]}
    assert keys == {"phases[0]", "sim_seconds"}
    assert json.loads((copy / "replay_0.json").read_text())["reproduced"] is False


def test_counterfactual_from_tick(run_dir: Path, capsys: pytest.CaptureFixture) -> None:
    code = main(
        [
            "replay",
            str(run_dir),
            "--episode",
            "1",
            "--from-tick",
            "40",
            "--set",
            "controllers.dock=sarsa",
            "--set",
            "limits.max_sim_seconds=11",
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "original:" in out and "new:" in out
    doc = json.loads((run_dir / "replay_1_from_40.json").read_text())
    assert doc["from_tick"] == 40 and doc["from_t_s"] == pytest.approx(4.0)
    assert doc["set"] == {"controllers.dock": "sarsa", "limits.max_sim_seconds": 11}
    assert doc["original"]["sim_seconds"] == pytest.approx(8.0)
    assert doc["new"]["sim_seconds"] == pytest.approx(11.0)
    assert {"key": "sim_seconds", "original": 8.0, "new": 11.0} in doc["differences"]
    # the episode up to tick 40 is the recorded one: phases that ended before it are equal
    early = [p for p in doc["original"]["phases"] if p["end_s"] is not None and p["end_s"] <= 4.0]
    assert doc["new"]["phases"][: len(early)] == early


@pytest.mark.slow
def test_counterfactual_without_change_is_the_episode(run_dir: Path) -> None:
    doc = counterfactual(run_dir, 0, 25, [])
    assert doc["differences"] == [] and doc["new"] == doc["original"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--episode", "2"], "--episode 2: not in this run (it holds episodes 0..1)"),
        (["--episode", "0", "--from-tick", "100000"], "--from-tick 100000: beyond episode 0"),
        (
            ["--episode", "0", "--set", "controllers.dokc=sarsa"],
            "--set controllers.dokc: no key 'controllers.dokc'; "
            "expected one of approach, dock, grasp",
        ),
        (["--episode", "0", "--set", "limits.max_sim=3"], "no key 'limits.max_sim'"),
        (
            ["--episode", "0", "--set", "controllers.dock=nosuch"],
            "controllers.dock: unknown dock controller 'nosuch'",
        ),
        (
            ["--episode", "0", "--from-tick", "5", "--set", "world.table.yaw_deg=30"],
            "--set world.table.yaw_deg: cannot change from tick 5",
        ),
        (["--episode", "0", "--set", "seed=4"], "--set seed: the episode's seed is the run's"),
        (["--episode", "0", "--set", "oops"], "--set oops: expected KEY=VALUE"),
    ],
)
@pytest.mark.slow
def test_bad_replay_requests_are_one_line(
    run_dir: Path, argv: list[str], message: str, capsys: pytest.CaptureFixture
) -> None:
    assert main(["replay", str(run_dir), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_replay_of_no_run(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["replay", str(tmp_path / "nothing"), "--episode", "0"]) == 2
    assert "no such run folder" in capsys.readouterr().err
    assert main(["replay", str(tmp_path), "--episode", "0"]) == 2
    assert "not a run folder: no results.json" in capsys.readouterr().err


def test_recorded_scenario_has_the_xml_tree_inline(tmp_path: Path) -> None:
    from hybrid_nav.behaviours import build_tree, scenario_tree
    from hybrid_nav.behaviours.btcpp import to_xml
    from hybrid_nav.runner.recording import tree_ascii
    from hybrid_nav.runner.replay import RunRecord

    (tmp_path / "t.xml").write_text(to_xml(build_tree("charging")))
    (tmp_path / "s.yaml").write_text("tree: {file: t.xml}\nepisodes: 1\n")
    sc = load_scenario(tmp_path / "s.yaml")
    RunRecord(tmp_path / "run", sc, 0, [7], 10.0)
    recorded = load_scenario(tmp_path / "run" / "scenario.yaml")
    assert "file" not in recorded.tree  # the tree itself, not a path to it
    assert tree_ascii(scenario_tree(recorded)) == tree_ascii(build_tree("charging"))
    assert recorded.model_dump(exclude={"tree"}) == sc.model_dump(exclude={"tree"})


def test_counterfactual_tree_from_tick(run_dir: Path) -> None:
    doc = counterfactual(run_dir, 0, 30, ["tree=charging"], write=False)
    new = doc["new"]["phases"]
    # the lecture tree's running leaf ends at tick 30 (3 s), the charging tree starts there
    assert new[0]["name"] == doc["original"]["phases"][0]["name"]
    assert new[0]["end_s"] == pytest.approx(3.0) and new[0]["status"] == "INTERRUPTED"
    assert new[1]["start_s"] == pytest.approx(3.0)
    assert "staging" in [p["name"] for p in new]


@pytest.mark.slow
def test_replay_writes_a_groot2_btlog(run_dir: Path) -> None:
    from hybrid_nav.behaviours import build_tree
    from hybrid_nav.behaviours.btcpp import parse_xml, read_btlog

    assert main(["replay", str(run_dir), "--episode", "0", "--btlog"]) == 0
    xml, first, transitions = read_btlog((run_dir / "episode_0.btlog").read_bytes())
    root = build_tree(parse_xml(xml, "episode_0.btlog"))  # the log's tree (with _uid) loads
    names = [n.name for n in _preorder(root)]
    assert xml.count("_uid=") == len(names)
    assert first == 0 and transitions
    times = [t for t, _, _ in transitions]
    assert times == sorted(times) and times[-1] <= 8_000_000
    assert all(1 <= uid <= len(names) and status in (0, 1, 2, 3) for _, uid, status in transitions)
    # the first tick: the root runs, the omni picture is taken (SUCCESS)
    at_zero = {names[uid - 1]: status for t, uid, status in transitions if t == 0}
    assert at_zero["lecture"] == 1 and at_zero["take omni picture"] == 2


def _preorder(node):
    yield node
    for child in node.children:
        yield from _preorder(child)


@pytest.mark.slow
def test_replay_after_online_learning_reruns_the_earlier_episodes(tmp_path: Path) -> None:
    # a controller learning online lives across the run's episodes: episode 1 starts from
    # what episode 0 learned, so its replay re-runs episode 0 first
    (tmp_path / "learn.yaml").write_text(
        "name: learn\nseed: 5\nepisodes: 2\nlimits: {max_sim_seconds: 5}\n"
        "controllers: {approach: {name: actor_critic, learning: true}}\n"
    )
    out = tmp_path / "run"
    run_scenario(load_scenario(tmp_path / "learn.yaml"), out=out, progress=False, plots=False)
    assert json.loads((out / "run.json").read_text())["kept"] == ["approach"]
    doc = replay_episode(out, 1)
    assert doc["reproduced"] is True, doc["differences"]


def test_set_paths() -> None:
    from hybrid_nav.runner.replay import ReplayError, apply_sets, parse_sets

    data = {
        "faults": [{"after_s": 1}],
        "controllers": {"dock": {"name": "scripted"}},
        "limits": {"max_sim_seconds": 180},
    }
    sets = parse_sets(
        [
            "faults.0.after_s=3",
            "controllers.dock.learning=true",
            "limits.max_sim_seconds=2.5",
            "controllers.grasp={name: ik}",
        ]
    )
    with pytest.raises(ReplayError, match=r"no key 'controllers.grasp'"):
        apply_sets(data, sets, "s.yaml")
    out = apply_sets(data, sets[:3], "s.yaml")
    assert out["faults"][0]["after_s"] == 3 and data["faults"][0]["after_s"] == 1
    assert out["controllers"]["dock"] == {"name": "scripted", "learning": True}
    assert out["limits"]["max_sim_seconds"] == 2.5
    with pytest.raises(ReplayError, match=r"no item 'faults.4' \(the list has 1\)"):
        apply_sets(data, parse_sets(["faults[4].after_s=1"]), "s.yaml")


def test_a_running_controller_leaf_takes_the_new_controller(run_dir: Path) -> None:
    from hybrid_nav.behaviours import scenario_tree
    from hybrid_nav.runner.episode import run_episode
    from hybrid_nav.runner.replay import Run, apply_sets, parse_sets
    from hybrid_nav.scenario import parse_scenario

    run = Run(run_dir)
    original = run.scenario()
    changed = parse_scenario(
        apply_sets(run.scenario_data(), parse_sets(["controllers.approach=actor_critic"]), "s")
    )
    roots = []

    def capture(scenario):
        roots.append(scenario_tree(scenario))
        return roots[-1]

    res = run_episode(
        original,
        run.seed(0),
        record_ticks=False,
        tree_factory=capture,
        switch_at_tick=(20, changed),
    )
    approach = next(n for n in roots[0].iterate() if n.name == "approach")
    # the approach ran through tick 20 (one phase segment), with the learned controller after
    assert res.phases[0]["name"] == "approach" and res.phases[0]["end_s"] > 2.0
    assert approach.controller.name == "actor_critic"
