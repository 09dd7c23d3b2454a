"""Scenario files: valid ones load; each user mistake is one line (file, key path, line), exit 2."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from hybrid_nav.cli import main
from hybrid_nav.scenario import ScenarioError, load_scenario, parse_scenario
from tests.helpers import ROOT, one_line_error

LECTURE = ROOT / "scenarios" / "lecture.yaml"


def variant(tmp_path: Path, old: str, new: str, name: str = "bad.yaml") -> Path:
    text = LECTURE.read_text(encoding="utf-8")
    assert old in text, f"{old!r} not in lecture.yaml"
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


def line_of(path: Path, needle: str) -> int:
    for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if needle in line:
            return i
    raise AssertionError(f"{needle!r} not in {path}")


def run_cli_error(path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> str:
    out = tmp_path / "out"
    rc = main(["show", str(path), "--out", str(out)])
    msg = one_line_error(capsys, str(path))
    assert rc == 2
    assert not out.exists(), "nothing is written for a bad scenario"
    return msg


# (old text in lecture.yaml, replacement, key path, text marking the line, expected message)
BAD_CASES = {
    "unknown_key": (
        "  arena: {size: [6.0, 6.0]}",
        "  arena: {size: [6.0, 6.0], colour: red}",
        "world.arena.colour",
        "arena:",
        "unknown key",
    ),
    "unknown_top_key": ("episodes: 10", "episode: 10", "episode", "episode:", "unknown key"),
    "wrong_type_int": (
        "episodes: 10",
        "episodes: ten",
        "episodes",
        "episodes:",
        "expected an integer, got string 'ten'",
    ),
    "wrong_type_tuple": (
        "size: [6.0, 6.0]",
        "size: big",
        "world.arena.size",
        "arena:",
        "valid tuple",
    ),
    "wrong_type_nested": (
        "position: [0.5, 1.0]",
        "position: [0.5, one]",
        "world.obstacles[0].position[1]",
        "position: [0.5, one]",
        "expected a number, got string 'one'",
    ),
    "table_outside": (
        "table: {position: [2.0, 0.0]",
        "table: {position: [2.9, 0.0]",
        "world.table.position",
        "table:",
        "table to lie inside the arena",
    ),
    "obstacle_outside": (
        "position: [0.5, 1.0]",
        "position: [3.5, 1.0]",
        "world.obstacles[0].position",
        "position: [3.5, 1.0]",
        "obstacle to lie inside the arena",
    ),
    "obstacle_overlaps_table": (
        "position: [0.5, 1.0]",
        "position: [2.0, 0.3]",
        "world.obstacles[0].position",
        "position: [2.0, 0.3]",
        "not to overlap the table",
    ),
    "unknown_colour": (
        "colour: red}",
        "colour: purple}",
        "world.landmark.colour",
        "landmark:",
        "unknown colour 'purple'; expected one of red, green",
    ),
    "colour_out_of_range": (
        "colour: blue}",
        "colour: [0.1, 2.0, 0.3]}",
        "world.distractors[0].colour",
        "[0.1, 2.0, 0.3]",
        "0..1",
    ),
}


DECOY = "  decoys:\n    - {position: [%s]}\n  distractors:"

# Through `hybrid-nav validate`: no coercion of quoted numbers or booleans, one message for a
# bad start, geometry of fixed starts, distractors and decoys.
VALIDATE_CASES = {
    "seed_bool": (
        "seed: 0",
        "seed: true",
        "seed",
        "seed:",
        "expected an integer, got boolean true",
    ),
    "episodes_quoted": (
        "episodes: 10",
        'episodes: "10"',
        "episodes",
        "episodes:",
        "expected an integer, got string '10'",
    ),
    "arena_size_quoted": (
        "size: [6.0, 6.0]",
        'size: ["6", "6"]',
        "world.arena.size[0]",
        "arena:",
        "expected a number, got string '6'",
    ),
    "table_yaw_bool": (
        "yaw_deg: 0}",
        "yaw_deg: no}",
        "world.table.yaw_deg",
        "table:",
        "expected a number, got boolean false",
    ),
    "name_not_string": (
        "name: lecture",
        "name: 12",
        "name",
        "name:",
        "expected a name (string), got 12",
    ),
    "start_pair": (
        "start: random",
        "start: [0, 0]",
        "world.robot.start",
        "robot:",
        "expected 'random' or [x, y, yaw_deg], got a list of 2",
    ),
    "start_typo": (
        "start: random",
        "start: randm",
        "world.robot.start",
        "robot:",
        "expected 'random' or [x, y, yaw_deg], got string 'randm'",
    ),
    "start_on_obstacle": (
        "start: random",
        "start: [0.3, 0.6, 45]",
        "world.robot.start",
        "robot:",
        "expected a start clear of obstacles[0]",
    ),
    "start_on_table": (
        "start: random",
        "start: [1.5, 0.2, 0]",
        "world.robot.start",
        "robot:",
        "expected a start clear of the table",
    ),
    "distractor_on_obstacle": (
        "position: [-1.5, -2.0], colour: blue",
        "position: [0.7, 1.2], colour: blue",
        "world.distractors[0].position",
        "[0.7, 1.2], colour: blue",
        "expected the distractor not to overlap obstacles[0]",
    ),
    "decoy_on_table": (
        "  distractors:",
        DECOY % "1.5, 0.2",
        "world.decoys[0].position",
        "- {position: [1.5, 0.2]}",
        "expected the decoy not to overlap the table",
    ),
    "decoy_on_obstacle": (
        "  distractors:",
        DECOY % "0.5, 0.5",
        "world.decoys[0].position",
        "- {position: [0.5, 0.5]}",
        "expected the decoy not to overlap obstacles[0]",
    ),
    "decoy_outside": (
        "  distractors:",
        DECOY % "-2.9, 0.0",
        "world.decoys[0].position",
        "- {position: [-2.9, 0.0]}",
        "expected the decoy to lie inside the arena",
    ),
    "posters_negative_count": (
        "  arena: {size: [6.0, 6.0]}",
        "  arena: {size: [6.0, 6.0], posters: {count: -3}}",
        "world.arena.posters.count",
        "arena:",
        "greater than or equal to 0",
    ),
    "posters_bad_range": (
        "  arena: {size: [6.0, 6.0]}",
        "  arena: {size: [6.0, 6.0], posters: {count: 4, width_m: [1.0, 0.2]}}",
        "world.arena.posters.width_m",
        "arena:",
        "expected [min, max] in metres",
    ),
    "decoy_unknown_key": (
        "  distractors:",
        DECOY % "0.5, -1.0], colour: [1, 0, 0",
        "world.decoys[0].colour",
        "- {position: [0.5, -1.0]",
        "unknown key",
    ),
}


@pytest.mark.parametrize("case", sorted(VALIDATE_CASES))
def test_validate_rejects_with_one_line(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    old, new, key, marker, expected = VALIDATE_CASES[case]
    path = variant(tmp_path, old, new)
    rc = main(["validate", str(path)])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and captured.out == "", captured
    assert "Traceback" not in captured.err
    line = line_of(path, marker)
    assert lines[0].startswith(f"hybrid-nav: error: {path}: {key} (line {line}): "), lines[0]
    assert expected in lines[0], lines[0]


def test_validate_accepts_colour_names_in_any_case_and_clear_starts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = variant(tmp_path, "colour: red}", "colour: Red}", "ok.yaml")
    text = path.read_text().replace("colour: blue}", "colour: BLUE}")
    text = text.replace("start: random", "start: [-0.5, 1.0, 0]")  # beside the obstacle
    text = text.replace("size: [6.0, 6.0]", "size: [6, 6]")  # ints where floats are expected
    path.write_text(text.replace("  distractors:", DECOY % "1.0, -1.2"))
    assert main(["validate", str(path)]) == 0, capsys.readouterr().err
    assert ": ok (" in capsys.readouterr().out
    s = load_scenario(path)
    assert s.world.landmark.colour == "red" and s.world.distractors[0].colour == "blue"
    assert s.world.robot.start == (-0.5, 1.0, 0.0) and s.world.arena.size == (6.0, 6.0)
    assert [(d.position, d.size) for d in s.world.decoys] == [((1.0, -1.2), (0.6, 0.8, 0.3))]


def test_robot_base_size_matches_the_robot() -> None:
    from hybrid_nav.scenario import ROBOT_BASE_SIZE
    from hybrid_nav.sim.assets import GEOMETRY

    assert ROBOT_BASE_SIZE == (GEOMETRY.base_length, GEOMETRY.base_width)


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_bad_scenario_is_one_line_with_key_path_and_line(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    old, new, key, marker, expected = BAD_CASES[case]
    path = variant(tmp_path, old, new)
    msg = run_cli_error(path, tmp_path, capsys)
    line = line_of(path, marker)
    assert f"{path}: {key} (line {line}): " in msg, msg
    assert expected in msg, msg


def test_malformed_yaml_names_the_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = variant(tmp_path, "tree: lecture", "tree: [lecture")
    msg = run_cli_error(path, tmp_path, capsys)
    # PyYAML notices the unclosed list where the next key starts
    assert re.search(
        rf"{re.escape(str(path))}: <yaml> \(line {line_of(path, 'controllers')}\)"
        r": malformed YAML: ",
        msg,
    ), msg


def test_bad_indentation_is_malformed_yaml(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = variant(tmp_path, "  table: {position", "   table: {position")
    msg = run_cli_error(path, tmp_path, capsys)
    assert "malformed YAML" in msg and "(line " in msg


def test_top_level_must_be_a_mapping(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "list.yaml"
    path.write_text("- a\n- b\n", encoding="utf-8")
    msg = run_cli_error(path, tmp_path, capsys)
    assert "expected a mapping" in msg


def test_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    msg = run_cli_error(tmp_path / "nope.yaml", tmp_path, capsys)
    assert "cannot read file" in msg


def test_perceive_reports_bad_scenario_too(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = variant(tmp_path, "colour: red}", "colour: purple}")
    rc = main(["perceive", str(path), "--samples", "1", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "world.landmark.colour" in err[0]


# ------------------------------------------------------------------------------ valid files
def test_lecture_scenario_loads() -> None:
    s = load_scenario(LECTURE)
    assert s.name == "lecture" and s.seed == 0
    w = s.world
    assert w.arena.size == (6.0, 6.0)
    assert w.robot.start == "random"
    assert w.table.position == (2.0, 0.0) and w.table.yaw_deg == 0
    assert w.landmark.colour == "red"
    assert [(o.position, o.size) for o in w.obstacles] == [((0.5, 1.0), (0.4, 0.4, 0.5))]
    assert [(d.position, d.colour) for d in w.distractors][0] == ((-1.5, -2.0), "blue")
    assert {d.colour for d in w.distractors} >= {"blue", "green"}
    assert s.tree == "lecture"
    assert (s.controllers.approach.name, s.controllers.dock.name, s.controllers.grasp.name) == (
        "scripted",
        "scripted",
        "ik",
    )
    assert s.episodes == 10 and s.limits.max_sim_seconds == 180


def test_fixed_start_and_rgb_colour_load(tmp_path: Path) -> None:
    path = variant(tmp_path, "start: random", "start: [-1.0, 0.5, 90]", "ok.yaml")
    path.write_text(path.read_text().replace("colour: red}", "colour: [1.0, 0.5, 0.0]}"))
    s = load_scenario(path)
    assert s.world.robot.start == (-1.0, 0.5, 90.0)
    assert s.world.landmark.colour == [1.0, 0.5, 0.0]


def test_minimal_scenario_uses_defaults() -> None:
    s = parse_scenario({"name": "tiny", "world": {"obstacles": []}}, "tiny.yaml")
    assert s.world.arena.size == (6.0, 6.0) and s.world.distractors == []


def test_parse_error_without_lines_has_no_line() -> None:
    with pytest.raises(
        ScenarioError,
        match=r"^f\.yaml: world\.table\.position: expected the "
        r"table to lie inside the arena$",
    ):
        parse_scenario({"world": {"table": {"position": [9.0, 0.0]}}}, "f.yaml")
