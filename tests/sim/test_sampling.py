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

    code = (
        "import sys; import hybrid_nav.sim.sampling as s; s.sample_scenarios(3, 0); "
        "sys.exit(int('pybullet' in sys.modules))"
    )
    root = ROOT
    assert (
        subprocess.run(
            [sys.executable, "-c", code], cwd=root, env={"PYTHONPATH": str(root)}
        ).returncode
        == 0
    )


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
        area = _Rect(
            (t.position[0] - along * math.cos(a), t.position[1] - along * math.sin(a)),
            (cfg.dock_area_depth_m, t.size[1] + 2 * cfg.dock_area_margin_m),
            t.yaw_deg,
        )
        bodies = (
            [_Rect(o.position, o.size, o.yaw_deg) for o in w.obstacles]
            + [_Rect(d.position, d.size, d.yaw_deg) for d in w.decoys]
            + [_Rect(d.position, d.size, 0.0) for d in w.distractors]
        )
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
        d["position"] for d in plain.get("distractors", [])
    ]
    distractors = [d for w in dressed for d in w.get("distractors", [])]
    assert {d.get("shape", "box") for d in distractors} == {"box", "cylinder", "sphere"}
    assert all(
        d["colour"] == w["landmark"]["colour"] for w in dressed for d in w.get("distractors", [])
    )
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


# The digest of sample_scenario(s) as YAML for sampler seeds 0-99, 1000-1099 and 6000-6049,
# taken before the wider ranges existed (issue 22): the default config draws the same worlds.
DEFAULT_DIGEST = "dc37222793d6fe324a64ffb62a73b800dcedbfc7e573a804e88400a356ee9c7e"


def test_default_samples_are_byte_identical_to_before_the_wide_ranges():
    import hashlib

    from hybrid_nav.sim.sampling import scenario_yaml

    h = hashlib.sha256()
    for s in [*range(0, 100), *range(1000, 1100), *range(6000, 6050)]:
        h.update(scenario_yaml(sample_scenario(s)).encode())
    assert h.hexdigest() == DEFAULT_DIGEST


def test_wide_flags_default_to_todays_ranges():
    cfg = SamplerConfig()
    assert cfg.noise_image is None and cfg.noise_rays_m is None and cfg.noise_odometry is None
    assert cfg.table_size_range is None and cfg.tight_dock_p == 0.0
    assert cfg.long_walls == (0, 0) and cfg.clutter == (0, 0)
    assert cfg.arena_side_m == (4.5, 10.0) and cfg.passage_m == 0.7
    assert cfg.dock_area_depth_m == 1.4
    for data in sample_scenarios(40, 0):
        w = data["world"]
        assert "noise" not in w["robot"] and "size" not in w["table"] and "clutter" not in w
    wide = SamplerConfig.wide(clutter=(1, 1))  # the preset takes overrides
    assert wide.clutter == (1, 1) and wide.noise_image == (0.0, 8.0)


def _face_wall_gap(t, half_w: float, half_d: float) -> float:
    """Distance from the centre of the table's face to the wall it looks at most directly."""
    a = math.radians(t.yaw_deg)
    nx, ny = -math.cos(a), -math.sin(a)
    fx, fy = t.position[0] + t.size[0] / 2 * nx, t.position[1] + t.size[0] / 2 * ny
    if abs(nx) >= abs(ny):
        return half_w - fx if nx > 0 else fx + half_w
    return half_d - fy if ny > 0 else fy + half_d


def test_wide_preset_ranges_are_honoured():
    cfg = SamplerConfig.wide()
    seen = {
        "arena": [],
        "image": [],
        "rays": [],
        "odo": [],
        "depth": [],
        "width": [],
        "height": [],
        "gap": [],
        "walls": [],
        "clutter": 0,
        "passage": [],
    }
    for data in sample_scenarios(200, 0, cfg):
        w = parse_scenario(data).world  # every wide world validates
        half_w, half_d = w.arena.size[0] / 2, w.arena.size[1] / 2
        seen["arena"] += list(w.arena.size)
        n = w.robot.noise
        seen["image"].append(n.image)
        seen["rays"].append(n.rays_m)
        seen["odo"].append(n.odometry)
        t = w.table
        seen["depth"].append(t.size[0])
        seen["width"].append(t.size[1])
        seen["height"].append(t.size[2])
        assert all(d.size[:2] == t.size[:2] for d in w.decoys)  # decoys as big as the table
        gap = _face_wall_gap(t, half_w, half_d)
        seen["gap"].append(gap)
        assert gap >= 1.1 - 1e-6
        for o in w.obstacles:
            if max(o.size[:2]) > 1.5:
                seen["walls"].append(o)
                assert 2.0 <= o.size[1] <= 4.0 + 1e-6 and o.size[2] >= 1.2
                rect = _Rect(o.position, o.size, o.yaw_deg)  # 0.8 m clear of the arena walls
                ex, ey = rect._radius_along((1.0, 0.0)), rect._radius_along((0.0, 1.0))
                assert abs(o.position[0]) + ex <= half_w - 0.8 + 1e-6
                assert abs(o.position[1]) + ey <= half_d - 0.8 + 1e-6
        seen["clutter"] += len(w.clutter)  # clutter validated on the table, clear of the can
        bodies = (
            [_Rect(o.position, o.size, o.yaw_deg) for o in w.obstacles]
            + [_Rect(d.position, d.size, d.yaw_deg) for d in w.decoys]
            + [_Rect(d.position, d.size, 0.0) for d in w.distractors]
        )
        for i, a in enumerate(bodies):  # passages of at least 0.6 m between floor bodies
            for b in bodies[i + 1 :]:
                grown = _Rect(a.centre, (0.0, 0.0), 0.0, margin=0.0)
                grown.half, grown.axes = (a.half[0] + 0.3 - 1e-6, a.half[1] + 0.3 - 1e-6), a.axes
                other = _Rect(b.centre, (0.0, 0.0), 0.0)
                other.half, other.axes = (b.half[0] + 0.3 - 1e-6, b.half[1] + 0.3 - 1e-6), b.axes
                assert not grown.overlaps(other)
    assert 4.5 <= min(seen["arena"]) and max(seen["arena"]) <= 14.0 and max(seen["arena"]) > 12.5
    assert 0.0 <= min(seen["image"]) < 1.0 and 7.0 < max(seen["image"]) <= 8.0
    assert 0.0 <= min(seen["rays"]) and 0.017 < max(seen["rays"]) <= 0.02
    assert 0.0 <= min(seen["odo"]) and 0.035 < max(seen["odo"]) <= 0.04
    for key, (lo, hi) in (("depth", (0.5, 0.9)), ("width", (0.7, 1.4)), ("height", (0.4, 0.7))):
        assert lo <= min(seen[key]) < lo + 0.05 and hi - 0.05 < max(seen[key]) <= hi
    assert min(seen["gap"]) < 1.2 and sum(g < 1.4 for g in seen["gap"]) >= 30  # tight docks
    assert len(seen["walls"]) >= 50 and max(o.size[1] for o in seen["walls"]) > 3.8
    assert seen["clutter"] >= 100


def test_sample_worlds_wide_flag(tmp_path: Path, capsys):
    from hybrid_nav.cli import main

    out = tmp_path / "wide"
    assert main(["sample-worlds", "--n", "2", "--seed", "5", "--out", str(out), "--wide"]) == 0
    assert "2 sampled wide scenarios" in capsys.readouterr().out
    data = yaml.safe_load((out / "sampled_5.yaml").read_text())
    assert data == sample_scenario(5, SamplerConfig.wide())
    assert "noise" in data["world"]["robot"] and "size" in data["world"]["table"]
