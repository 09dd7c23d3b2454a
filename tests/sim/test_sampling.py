"""The world sampler: seeded, valid, within its bounds; the sample-worlds command."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import yaml

from hybrid_nav.perception.colours import resolve_colour, rgb_to_hsv_target
from hybrid_nav.scenario import _Rect, load_scenario, parse_scenario
from hybrid_nav.sim.sampling import (
    SamplerConfig,
    hue_distance,
    sample_scenario,
    sample_scenarios,
    world_seed,
)
from tests.helpers import ROOT


def test_same_seed_same_world_and_world_independent_of_count():
    assert sample_scenario(17) == sample_scenario(17)
    assert sample_scenario(17) != sample_scenario(18)
    assert sample_scenarios(3, 40) == [sample_scenario(world_seed(40, i)) for i in range(3)]
    assert sample_scenarios(5, 40)[:3] == sample_scenarios(3, 40)


def test_sampler_needs_no_pybullet():
    import subprocess

    code = ("import sys; import hybrid_nav.sim.sampling as s; s.sample_scenarios(3, 0); "
            "sys.exit(int('pybullet' in sys.modules))")
    root = ROOT
    assert subprocess.run([sys.executable, "-c", code], cwd=root,
                          env={"PYTHONPATH": str(root)}).returncode == 0


def test_sampled_worlds_validate_and_respect_the_bounds():
    cfg = SamplerConfig()
    counts = {"obstacles": set(), "distractors": set(), "decoys": set()}
    yaws = []
    for data in sample_scenarios(150, 0):
        scenario = parse_scenario(data)  # raises on anything invalid
        w = scenario.world
        assert all(4.5 <= s <= 10.0 for s in w.arena.size)
        for key in counts:
            counts[key].add(len(getattr(w, key)))
        assert len(w.obstacles) <= 6 and len(w.distractors) <= 4 and len(w.decoys) <= 2
        # the table: 0.8 m from every wall
        t = w.table
        rect = _Rect(t.position, t.size, t.yaw_deg)
        ex, ey = rect._radius_along((1.0, 0.0)), rect._radius_along((0.0, 1.0))
        assert abs(t.position[0]) + ex <= w.arena.size[0] / 2 - 0.8 + 1e-6
        assert abs(t.position[1]) + ey <= w.arena.size[1] / 2 - 0.8 + 1e-6
        yaws.append(t.yaw_deg)
        # the docking area in front of the face is free of every other body
        a = math.radians(t.yaw_deg)
        along = t.size[0] / 2 + cfg.dock_area_depth_m / 2
        area = _Rect((t.position[0] - along * math.cos(a), t.position[1] - along * math.sin(a)),
                     (cfg.dock_area_depth_m, t.size[1] + 2 * cfg.dock_area_margin_m), t.yaw_deg)
        bodies = ([_Rect(o.position, o.size, o.yaw_deg) for o in w.obstacles]
                  + [_Rect(d.position, d.size, d.yaw_deg) for d in w.decoys]
                  + [_Rect(d.position, d.size, 0.0) for d in w.distractors])
        assert not any(area.overlaps(b) for b in bodies)
        # distractors keep their hue margin from the landmark
        lm_hue = rgb_to_hsv_target(resolve_colour(w.landmark.colour))[0]
        for d in w.distractors:
            hue = rgb_to_hsv_target(resolve_colour(d.colour))[0]
            assert hue_distance(hue, lm_hue) >= cfg.min_hue_separation - 0.5
    assert counts["obstacles"] >= {0, 6} and counts["distractors"] >= {0, 4}
    assert counts["decoys"] == {0, 1, 2}
    assert min(yaws) < -150 and max(yaws) > 150


def test_near_hues_are_sampled():
    cfg = SamplerConfig()
    near = 0
    for data in sample_scenarios(60, 500):
        w = data["world"]
        lm_hue = rgb_to_hsv_target(resolve_colour(w["landmark"]["colour"]))[0]
        for d in w.get("distractors", []):
            gap = hue_distance(rgb_to_hsv_target(resolve_colour(d["colour"]))[0], lm_hue)
            near += gap <= cfg.min_hue_separation + cfg.near_hue_band + 0.5
    assert near >= 20


def test_shapes_and_options_do_not_move_the_layout():
    plain = sample_scenario(3)["world"]
    cfg = SamplerConfig(same_colour_p=1.0, lookalike_decoy_p=1.0)
    dressed = [sample_scenario(s, cfg)["world"] for s in range(3, 40)]
    assert [d["position"] for d in dressed[0].get("distractors", [])] == [
        d["position"] for d in plain.get("distractors", [])]
    distractors = [d for w in dressed for d in w.get("distractors", [])]
    assert {d.get("shape", "box") for d in distractors} == {"box", "cylinder", "sphere"}
    assert all(d["colour"] == w["landmark"]["colour"] for w in dressed
               for d in w.get("distractors", []))
    assert all(dec["landmark"] is True for w in dressed for dec in w.get("decoys", []))
    for w in dressed:
        parse_scenario({"world": w})


def test_sample_worlds_command_writes_files_that_validate(tmp_path: Path, capsys):
    from hybrid_nav.cli import main

    out = tmp_path / "worlds"
    assert main(["sample-worlds", "--n", "4", "--seed", "1000", "--out", str(out)]) == 0
    files = sorted(out.glob("*.yaml"))
    assert [f.name for f in files] == [f"sampled_{s}.yaml" for s in range(1000, 1004)]
    capsys.readouterr()
    for f in files:
        assert main(["validate", str(f)]) == 0
        assert ": ok (tree lecture" in capsys.readouterr().out
        assert yaml.safe_load(f.read_text()) == sample_scenario(int(f.stem.split("_")[1]))
        assert load_scenario(f).world.robot.start == "random"


def test_sample_worlds_rejects_bad_count(tmp_path: Path, capsys):
    from hybrid_nav.cli import main

    assert main(["sample-worlds", "--n", "0", "--out", str(tmp_path / "w")]) == 2
    assert "--n: expected a positive integer" in capsys.readouterr().err
    assert not (tmp_path / "w").exists()
