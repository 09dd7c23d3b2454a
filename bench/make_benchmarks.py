"""Write ``BENCHMARKS.md`` from the result files in ``results/`` (no hybrid_nav import).

Every table row reads its figures from one JSON file in ``results/`` and names that file and
the command that printed it. ``results/`` holds exactly the files some row cites: a file no row
cites, or a row whose file is missing, is an error.

    python bench/make_benchmarks.py            # rewrite BENCHMARKS.md
    python bench/make_benchmarks.py --check    # exit 1 if BENCHMARKS.md is not up to date
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
OUT = ROOT / "BENCHMARKS.md"


def pct(x: float | None, digits: int = 1) -> str:
    """A fraction in [0, 1] as a percentage, trailing zeros dropped (``0.975`` -> ``97.5 %``)."""
    if x is None:
        return "-"
    return f"{round(100 * x, digits):g} %"


def num(x: float | None, digits: int = 1) -> str:
    """A number rounded to ``digits`` places, trailing zeros dropped."""
    return "-" if x is None else f"{round(x, digits):g}"


def get(d: Any, path: str) -> Any:
    """``d["a"]["b"]`` for ``path`` ``"a.b"`` (keys may hold dots only at the last level)."""
    for part in path.split("."):
        d = d[part]
    return d


def failures(counts: dict[str, int]) -> str:
    """Failure codes with their counts, or ``none``."""
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) or "none"


@dataclass(frozen=True)
class Row:
    """One table row: its cells from ``cells(json)``, the file and the command that printed it."""

    file: str
    command: str
    cells: Callable[[Any], list[str]]


@dataclass(frozen=True)
class Table:
    """A titled table: a sentence on what was measured, the column heads, the rows."""

    title: str
    intro: str
    columns: list[str]
    rows: list[Row]


def _tree_wide(d: dict) -> list[str]:
    """:func:`_tree` for a run of the wide sampler (``bench_generalise.py --wide``)."""
    cells = _tree(d)
    return [f"{cells[0]} (wide sampler)", *cells[1:]]


def _tree(d: dict) -> list[str]:
    c = d["controllers"]
    lo, hi = d["sampler_seeds"]
    return [
        f"{c['approach']} / {c['dock']} / {c['grasp']}",
        f"{lo}-{hi}, {d['episodes']} episodes",
        f"**{pct(d['success_rate'])}**",
        failures(d["failures"]),
        f"{num(d['median_real_time_factor'], 2)} / {num(d['median_cpu_real_time_factor'], 2)}",
    ]


def _falsify(way: str) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        w = d["ways"][way]
        r = w["episodes_by_role"]
        found = (
            "; ".join(
                f"`{f['code']}` ({f['reason']}): {f['occurrences_in_search']} in search, "
                f"minimised {f['minimised']}, reproduces {f['reproduced'] or '-'}"
                for f in w["failures"]
            )
            or "none"
        )
        c = d["controllers"]
        run = "" if w.get("complete", True) else f" (stopped after {w['episodes_used']} episodes)"
        return [
            f"{way} ({d['scenario']}, {c['approach']} / {c['dock']} / {c['grasp']})",
            f"{d['budget']}{run}: {r['search']} / {r['minimise']} / {r['reproduce']}",
            f"**{num(w['failures_per_100_search_episodes'])}**",
            found,
        ]

    return cells


def _house(which: str) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        h = d[which]
        a = h["any_at_public_interfaces"]
        return [
            which,
            str(h["readme_lines"]),
            f"{h['lab_lines']['docstrings']} / {h['lab_lines']['comments']}",
            f"{h['import_cycles']} / {h['import_cycles_all']}",
            str(h["imports_inside_functions"]),
            str(h["layer_violations"]),
            "-" if h["mypy_errors"] is None else str(h["mypy_errors"]),
            f"{a['parameters']} / {a['returns']}",
        ]

    return cells


def _eval(d: dict) -> list[str]:
    """A ``hybrid-nav eval --json`` file: controller, task, seeds, success, mean steps."""
    lo = d["seed"]
    return [
        f"`{d['controller']}`",
        d["task"],
        f"{lo}-{lo + d['episodes'] - 1}",
        f"**{pct(d['success_rate'])}**",
        num(d["mean_steps"]),
    ]


def _fault(key: str) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        r = get(d, key)
        lo = r["seed"]
        seeds = f"{lo}-{lo + r['worlds'] - 1}"
        if r["kind"] == "decoy":
            what = (
                f"look-alikes told apart from afar: {r['afar_rejections']} (at the table "
                f"{r['afar_at_table']}); dockings at a decoy {r['decoy_dockings']}; "
                f"grasps at a decoy {r['decoy_grasps']}"
            )
        else:
            what = (
                f"fired {r['fired']} of {r['episodes']}, recovered {pct(r['recovered'])}; "
                f"relocalisations {r['relocalisations']}"
            )
        return [r["kind"], seeds, f"**{pct(r['success'])}**", what, failures(r["failures"])]

    return cells


def _grasp(d: dict) -> list[str]:
    return [
        f"`{d['controller']}`",
        f"{d['seeds'][0]}-{d['seeds'][-1]}" if isinstance(d["seeds"], list) else str(d["seeds"]),
        f"**{pct(d['success_rate'])}**",
        pct(d["arm_contact_rate"]),
        pct(d["rrt_plan_share"], 0),
        f"{num(d['median_plan_cpu_s'], 3)} s / {num(d['median_plan_s'], 3)} s",
        (
            f"{num(d['can_error_median_mm'])} / {num(d['can_error_p95_mm'])} mm"
            if d.get("can_error_median_mm") is not None
            else "(true pose)"
        ),
    ]


def _plain_grasp(d: dict) -> list[str]:
    fails = d.get("failures") or {}
    lifts = len(d.get("failed_seeds", {})) - sum(fails.values())
    parts = [f"{k} {v}" for k, v in fails.items()] + ([f"no lift {lifts}"] if lifts else [])
    return [
        f"`{d['controller']}`",
        f"{d['seeds'][0]}-{d['seeds'][-1]}",
        f"**{pct(d['success_rate'])}**",
        ", ".join(parts) or "none",
        pct(d["arm_contact_rate"]),
        f"{num(d['mean_sim_seconds'], 1)} s",
        f"{num(d['median_plan_cpu_s'], 3)} s / {num(d['median_plan_s'], 3)} s",
    ]


def _mac(part: str, who: str) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        p = d[part]
        if part == "eval":
            pb, ai = p["peoplebot"][who], p["aibo"][who]
        else:
            pb, ai = p["peoplebot"], p["aibo"]
        eps = pb.get("episodes", f"{p.get('worlds')} worlds x {p.get('episodes_per_world')}")
        return [
            f"{pct(pb['success'])}, {num(pb['mean_steps'])} steps",
            f"{pct(ai['success'])}, {num(ai['mean_steps'])} steps",
            str(eps),
        ]

    return cells


def _dock(key: str) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        r = d[key]
        train = r.get("training") or {}
        steps = (train.get("env_steps", 0) + train.get("teacher_steps", 0)) or r.get(
            "train_env_steps"
        )
        return [
            f"**{pct(r['success_rate'])}** ({r['episodes']} episodes)",
            (
                f"{num(100 * r['successes_final_distance_m_mean'])} cm (max "
                f"{num(100 * r['successes_final_distance_m_max'])}), "
                f"{num(r['successes_final_heading_deg_mean'], 2)} deg (max "
                f"{num(r['successes_final_heading_deg_max'], 2)})"
            ),
            num(r["mean_steps"]),
            f"{num(steps / 1000)}k" if steps else "-",
        ]

    return cells


def _sarsa_variant(name: str) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        v = d["variants"][name]
        curve = ", ".join(f"{e}: {pct(s, 0)}" for e, s in v["eval_curve"])
        to90 = (
            f"{v['episodes_to_90']} episodes, {num(v['env_steps_to_90'] / 1000)}k env steps"
            if v["episodes_to_90"] is not None
            else v.get("note", "not reached")
        )
        return [
            name,
            curve,
            to90,
            f"{num(v['env_steps'] / 1000)}k",
            f"{num(v['learning_cpu_s'], 0)} s",
        ]

    return cells


def _within(r: dict, mm: int) -> str:
    return pct(r["within"][f"{mm}mm"])


def _sac(key: str, tol: int) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        r = d[key]
        steps = r.get("train_steps")
        aruco = (
            f"; ArUco pose error median {num(r['aruco_pose_error_median_mm'])} mm"
            if "aruco_pose_error_median_mm" in r
            else ""
        )
        return [
            d["env"].removeprefix("hybrid_nav/"),
            "ours" if key == "ours" else "SB3 SAC + HER",
            f"{num(steps / 1000)}k" if steps else "-",
            f"**{_within(r, tol)}** within {tol} mm",
            f"median {num(r['median_final_distance_mm'])} mm, p95 "
            f"{num(r['p95_final_distance_mm'])} mm{aruco}",
        ]

    return cells


def _sac_workers_series(d: dict) -> list[str]:
    rows = d["series"]
    last = rows[-1]
    return [
        f"`--workers {last.get('workers', 1)}`, default push config, checkpoints of one run",
        f"{last['train_episodes']} episodes, {num(last['train_steps'] / 1000)}k steps, "
        f"{num(last['train_wall_s'] / 3600, 2)} h",
        "; ".join(
            f"{r['train_episodes']} episodes ({num(r['train_wall_s'] / 3600, 2)} h): "
            f"**{pct(r['within']['10mm'])}**"
            for r in rows
        ),
    ]


def _sac_workers_throughput(d: dict) -> list[str]:
    runs = d["throughput"]
    return [
        "throughput, default push config, past `learning_starts`, the same minutes",
        " / ".join(
            f"`--workers {r['workers']}` episodes {r['first_episode']}-"
            f"{r['first_episode'] + r['episodes'] - 1}"
            for r in runs
        ),
        "; ".join(
            f"`--workers {r['workers']}`: **{r['episodes_per_hour']} episodes/h**, "
            f"{r['env_steps_per_hour']} env steps/h, {r['updates_per_hour']} updates/h"
            for r in runs
        ),
    ]


def _sb3_long(d: dict) -> list[str]:
    at = d["sb3_at"]
    trainer = ", ".join(
        f"{int(k) // 1000}k: {pct(v['trainer_eval_seeds']['success'], 0)}" for k, v in at.items()
    )
    held = [
        f"{int(k) // 1000}k: {pct(v['held_out']['success'], 0)}"
        for k, v in at.items()
        if "held_out" in v
    ]
    return [
        d["env"].removeprefix("hybrid_nav/"),
        "SB3 SAC + HER",
        f"up to {max(int(k) for k in at) // 1000}k",
        f"held-out, within 10 mm: {', '.join(held)}",
        f"trainer's 20 eval seeds: {trainer}",
    ]


def _cacla_reach(label: str) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        return [
            label,
            f"**{pct(d['success_2cm'])}**",
            pct(d["success_4cm"]),
            f"{num(10 * d['mean_dist_cm'], 2)} mm (p95 {num(10 * d['p95_dist_cm'], 2)})",
            str(d["table_touches"]),
        ]

    return cells


def _cacla_grasp(label: str) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        lift = d.get("lift_and_hold_success", d.get("lift_hold_rate"))
        touch = d.get("touch_success", d.get("touch_rate"))
        table = d.get("table_touches", d.get("surface_failures"))
        return [label, f"**{pct(lift)}**", pct(touch), str(table)]

    return cells


def _cacla_pain(d: dict) -> list[str]:
    s = d["summary"]
    return [
        f"{d['trials_per_run']} trials x {s['pain']['runs']} runs, {d['mode']}",
        f"{num(s['pain']['mean_limit_hits'], 0)} / {num(s['no_pain']['mean_limit_hits'], 0)}",
        f"{s['pain']['succeeded_runs']} / {s['no_pain']['succeeded_runs']}",
    ]


def _cacla_variant(i: int) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        r = d["rows"][i]
        t, o = r["thesis"], r["ours"]
        thesis = (
            f"{t['table']}: {t['success_pct']} %, {t['mean_dist_cm']} cm"
            if t and t.get("table")
            else "none"
        )
        return [
            r["variant"],
            thesis,
            f"{num(o['success_4cm_pct'])} %, {num(o['mean_dist_cm'], 2)} cm",
            f"{o['fk_trials']} + {o['physics_trials']}",
        ]

    return cells


def _homing_run(label: str, key: str) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        r = get(d, key)
        extra = ""
        if "wrong_stops" in r:
            extra = f"{r['wrong_stops']} wrong stops, {r['timeouts']} time-outs"
        return [label, f"**{pct(r['goal_identification'])}**", f"**{pct(r['efficacy'])}**", extra]

    return cells


def _homing_runs(label: str, key: str, mean: str) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        runs, m = get(d, key), get(d, mean)
        per = ", ".join(f"{pct(r['goal_identification'])} / {pct(r['efficacy'])}" for r in runs)
        return [
            label,
            f"**{pct(m['goal_identification'])}**",
            f"**{pct(m['efficacy'])}**",
            f"per run: {per}",
        ]

    return cells


HOMING = "python bench/bench_homing.py --seeds S --no-map --no-shipped --no-peer"
SAC_PUSH = "python bench/bench_sac_her.py --task push --episodes 100"


def _replay(d: dict) -> list[str]:
    return [
        f"sampled worlds {d['worlds_seed']}-{d['worlds_seed'] + d['episodes'] - 1}, "
        f"{d['episodes']} episodes ({d['successes']} succeeded)",
        f"{d['reproduced']} of {d['episodes']} reproduced "
        f"(and {d['searched_reproduced']} of {len(d['searched_sarsa_worlds'])} sarsa-dock "
        "episodes)",
    ]


def _counterfactual(d: dict) -> list[str]:
    c = d["counterfactual"]
    change = ", ".join(f"{k}={v}" for k, v in c["set"].items())

    def outcome(o: dict) -> str:
        docks = [p for p in o["phases"] if p["name"] == "dock"]
        return (
            f"{'success' if o['success'] else o['failure']} at {num(o['sim_seconds'])} s, "
            f"{len(docks)} dock attempt(s)"
        )

    return [
        f"world {c['world_seed']}, from tick {c['from_tick']} ({num(c['from_t_s'])} s), {change}",
        f"recorded (sarsa dock): {outcome(c['original'])}; new: {outcome(c['new'])}",
    ]


def _scaling(workers: str) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        r = next(x for x in d["runs"] if str(x["workers"]) == workers)
        return [
            f"{workers} ({r['backend']})",
            f"{d['scenario']}, {d['episodes']} episodes, seed {d['seed']}",
            f"{num(r['episodes_per_hour'], 0)} ({num(r['episodes_per_hour_after_start'], 0)} "
            f"after Ray's {num(r['executor_start_s'])} s start)",
            f"{num(d['speedup'][workers], 2)}x ({num(d['speedup_after_start'][workers], 2)}x)",
            "identical" if d["identical_episodes"] else "DIFFER",
        ]

    return cells


def _outside_dock(name: str) -> Callable[[dict], list[str]]:
    def cells(d: dict) -> list[str]:
        r = d["docks"][name]
        fails = {k: v for k, v in r["failures"].items() if k != "none"}
        label = f"{name} (PPO {d['ppo']['steps']} steps)" if name == "sb3" else name
        return [
            label,
            f"lecture, scenario seed {d['scenario_seed']}, {r['episodes']} episodes",
            pct(r["success_rate"]),
            failures(fails),
        ]

    return cells


def _fuzz(d: dict) -> list[str]:
    return [
        f"{d['cases']} mutated scenarios (seed {d['seed']})",
        f"exit 0: {d['exit_0']}, exit 2: {d['exit_2']}",
        f"tracebacks {d['tracebacks']}, hangs {d['hangs']}, bad output {d['bad_output']}",
    ]


def _recording(d: dict) -> list[str]:
    o, rtf = d["overhead"], d["median_real_time_factor"]
    where = (
        f"sampled worlds {d['world_seeds'][0]}-{d['world_seeds'][1]}"
        if d.get("world_seeds")
        else d["scenario"]
    )
    return [
        f"{where}, {d['episodes']} episodes (seed {d['seed']})",
        f"median RTF none {num(rtf['none'], 2)}, report {num(rtf['report'], 2)}, rerun "
        f"{num(rtf['rerun'], 2)} (wall overhead {pct(o['report'])} / {pct(o['rerun'])})",
        f"per sim minute: ticks.jsonl {d['ticks_jsonl_bytes_per_sim_minute'] // 1000} kB, "
        f"report {d['report_bytes_per_sim_minute'] // 1000} kB, .rrd "
        f"{d['rrd_bytes_per_sim_minute'] // 1000} kB; 3-min report "
        f"{num(d['long_episode']['report_mb'], 2)} MB",
    ]


def _perception(part: str, key: str, label: str) -> Callable[[dict], list[str]]:
    """A ``bench_perception.py --sweep`` cell group: one noise level or occlusion bin."""

    def cells(d: dict) -> list[str]:
        r = d[part][key]
        return [
            label,
            f"[{d['seed']}, 0-{d['worlds_per_level'] - 1}] (tuned on "
            + ", ".join(f"[{s}, ...]" for s in d["tuned_on_seeds"])
            + ")",
            f"**{pct(r['precision'])}**",
            f"**{pct(r['recall'])}**",
            f"{r['n']} ({r['detections']} detections)",
        ]

    return cells


TABLES = [
    Table(
        "The lecture tree on sampled worlds",
        "Each world is a fresh sampled scenario (`hybrid_nav/sim/sampling.py`), never used for "
        "tuning (the scripted controllers were tuned on sampler seeds 0-199). Real-time factor: "
        "sim seconds per wall second / per CPU second of the process.",
        [
            "controllers (approach / dock / grasp)",
            "sampler seeds, episodes",
            "success",
            "failures",
            "median real-time factor (wall / CPU)",
        ],
        [
            Row(
                "generalise_6000_quiet.json",
                "python bench/bench_generalise.py --worlds 50 --episodes 2 --seed 6000 --workers 2",
                _tree,
            ),
            Row(
                "faults_decoy2.json",
                "python bench/bench_generalise.py --worlds 50 --episodes 2 --seed 5000 --jobs 2",
                lambda d: _tree(d["generalise_5000"]),
            ),
            Row(
                "learned_tree_generalise_1000_final.json",
                "python bench/bench_generalise.py --worlds 20 --episodes 2 --seed 1000 "
                "--controllers approach=actor_critic,dock=sarsa,grasp=ik --jobs 2",
                _tree,
            ),
            Row(
                "cacla_grasp_tree_1000_1049.json",
                "python bench/bench_generalise.py --worlds 20 --episodes 1 --seed 1000 "
                "--controllers approach=scripted,dock=scripted,grasp=cacla; the same with "
                "--worlds 30 --seed 1020; --merge A.json B.json",
                _tree,
            ),
            Row(
                "generalise_7000.json",
                "python bench/bench_generalise.py --worlds 50 --episodes 2 --seed 7000 --workers 1",
                _tree,
            ),
            Row(
                "generalise_wide_20000.json",
                "python bench/bench_generalise.py --wide --episodes 1 --partial P.jsonl over "
                "sampler seeds 20000-20099 in five processes side by side (--worlds 100 --seed "
                "20000 stopped after world 20035, --worlds 4 --seed 20036, --worlds 10 --seed "
                "20040, --worlds 50 --seed 20050 stopped after 20084, --worlds 15 --seed 20085); "
                "--wide --merge of the five .jsonl files, each cut to its range",
                _tree_wide,
            ),
        ],
    ),
    Table(
        "Landmark perception under camera noise and occlusion",
        "`perceive`'s figures on the samples with the landmark within 4 m and at least half "
        "visible, over varied worlds (same-colour distractors of other shapes, near hues, clutter "
        "on the table in front of the plate, obstacles before the table), half the poses in "
        "front of the table. Occlusion: the hidden fraction of the plate (ground truth, for "
        "scoring only), pooled over the noise levels. Target: precision >= 98 %, recall >= 95 %.",
        ["condition", "world seeds", "precision", "recall", "samples"],
        [
            Row(
                "perception_noise.json",
                "python bench/bench_perception.py --sweep --worlds 16 --samples 30 --seed 3000 "
                "--json results/perception_noise.json --png docs/img/perception_noise.png",
                _perception("noise", k, f"pixel noise std {k}"),
            )
            for k in ("0", "2", "4", "6", "8")
        ]
        + [
            Row(
                "perception_noise.json",
                "python bench/bench_perception.py --sweep --worlds 16 --samples 30 --seed 3000 "
                "--json results/perception_noise.json --png docs/img/perception_noise.png",
                _perception("occlusion_all_noise", k, f"plate {label} hidden"),
            )
            for k, label in (("0-0.1", "0-10 %"), ("0.1-0.25", "10-25 %"), ("0.25-0.5", "25-50 %"))
        ],
    ),
    Table(
        "Faults and look-alike stations",
        "One episode per sampled world, scripted / scripted / ik; each fault kind fires once "
        "(`faults:` in the scenario reference). `decoy`: one or two of the world's decoys carry a "
        "look-alike plate.",
        ["kind", "sampler seeds", "success", "what happened", "failures"],
        [
            Row(
                "faults_decoy2.json",
                f"python bench/bench_faults.py --kind {k} --worlds 20 --seed 4000 --jobs 2",
                _fault(f"faults_4000.{k}"),
            )
            for k in ("kidnap", "push", "occlude", "camera_dropout", "decoy")
        ]
        + [
            Row(
                "faults_decoy2.json",
                "python bench/bench_faults.py --kind decoy --worlds 20 --seed 2000 --jobs 2",
                _fault("decoy_2000"),
            )
        ],
    ),
    Table(
        "The classical grasp among clutter",
        "`Grasp-v0` on `scenarios/clutter.yaml`, clutter re-placed round the can each episode "
        "(`--layout blocking`); tuned on seeds 0-99. Planning time is per episode (all of its "
        "queries), CPU / wall, on a machine at load ~10.",
        [
            "controller",
            "seeds",
            "grasp (lift 5 cm, hold 1 s)",
            "arm touched anything but the can",
            "plans needing RRT-Connect",
            "median planning time",
            "can position error median / p95",
        ],
        [
            Row(
                "ik_grasp_bench_1000.json",
                "python bench/bench_grasp.py --controller ik --scenario scenarios/clutter.yaml "
                "--episodes 50 --seed 1000",
                _grasp,
            ),
            Row(
                "ik_grasp_bench_2000.json",
                "python bench/bench_grasp.py --controller ik --scenario scenarios/clutter.yaml "
                "--episodes 50 --seed 2000",
                _grasp,
            ),
            Row(
                "ik_oracle_grasp_bench_1000.json",
                "python bench/bench_grasp.py --controller ik_oracle --scenario "
                "scenarios/clutter.yaml --episodes 50 --seed 1000",
                _grasp,
            ),
        ],
    ),
    Table(
        "The plain grasp: `Grasp-v0` as `hybrid-nav eval grasp` runs it",
        "No clutter, the arm starting at the look pose; 400 steps (20 s). Tuned on seeds "
        "9000-9199; the row is held-out seeds. Planning time is per episode, CPU / wall, on a "
        "loaded machine.",
        [
            "controller",
            "seeds",
            "grasp (lift 5 cm, hold 1 s)",
            "failures",
            "arm touched anything but the can",
            "mean episode (sim)",
            "median planning time",
        ],
        [
            Row(
                "ik_grasp_9500.json",
                "python bench/bench_grasp.py --controller ik --start look --episodes 200 "
                "--seed 9500 --json results/ik_grasp_9500.json",
                _plain_grasp,
            ),
        ],
    ),
    Table(
        "Approach and the point mass: `hybrid-nav eval`",
        "Greedy episodes of the shipped checkpoints on held-out seeds (episode `i` runs seed "
        "`S + i`); mean steps over all episodes.",
        ["controller", "task", "seeds", "success", "mean steps"],
        [
            Row(
                "actor_critic_approach_eval.json",
                "hybrid-nav eval approach --controller actor_critic --episodes 100 --seed 20000 "
                "--json results/actor_critic_approach_eval.json",
                _eval,
            ),
            Row(
                "scripted_approach_eval.json",
                "hybrid-nav eval approach --controller scripted --episodes 100 --seed 20000 "
                "--json results/scripted_approach_eval.json",
                _eval,
            ),
            Row(
                "gaussian_ac_pointmass_eval.json",
                "hybrid-nav eval pointmass --controller gaussian_ac --episodes 100 --seed 20000 "
                "--json results/gaussian_ac_pointmass_eval.json",
                _eval,
            ),
        ],
    ),
    Table(
        "Approach through a pan/tilt camera: `mac` on two robots",
        "`ApproachPanTilt-v0`, lecture world, diff drive, sensor noise; held-out seeds 30000 on. "
        "The modules were trained once, on the tall robot (`peoplebot`) unless the row says "
        "otherwise.",
        ["controller", "`peoplebot` (tall)", "`aibo` (short)", "episodes"],
        [
            Row(
                "mac_bench.json",
                "python bench/bench_mac.py --out bench_out/mac --parts eval",
                lambda d: ["`mac`, shipped weights"] + _mac("eval", "mac")(d),
            ),
            Row(
                "mac_bench.json",
                "python bench/bench_mac.py --out bench_out/mac --parts eval",
                lambda d: (
                    ["untrained modules, greedy, same symbolic layers"]
                    + _mac("eval", "untrained_greedy")(d)
                ),
            ),
            Row(
                "mac_bench.json",
                "python bench/bench_mac.py --out bench_out/mac --parts eval",
                lambda d: (
                    ["untrained modules, sampling uniformly"] + _mac("eval", "untrained_random")(d)
                ),
            ),
            Row(
                "mac_bench.json",
                "python bench/bench_mac.py --out bench_out/mac --parts ppo --ppo-episodes 30",
                lambda d: (
                    [f"SB3 PPO, same {d['ppo']['env_steps']:,} env steps"] + _mac("ppo", "")(d)
                ),
            ),
            Row(
                "mac_bench.json",
                "python bench/bench_mac.py --out bench_out/mac --parts cross --episodes 50",
                lambda d: ["`mac` trained on `aibo` instead"] + _mac("cross", "")(d),
            ),
            Row(
                "mac_bench.json",
                "python bench/bench_mac.py --out bench_out/mac --parts worlds --worlds 10 "
                "--world-episodes 2",
                lambda d: (
                    ["`mac`, shipped weights, sampled worlds 3000-3009"] + _mac("worlds", "")(d)
                ),
            ),
        ],
    ),
    Table(
        "Docking: `sarsa` against the scripted dock and PPO",
        "`Dock-v0`, held-out seeds 7000-7099 (PPO: the first 30). Final errors are Dock-v0's "
        "ground-truth distance and heading error of the successes. Env steps of training include "
        "the teacher's.",
        [
            "controller",
            "success",
            "final error of the successes (mean)",
            "mean steps",
            "env steps of training",
        ],
        [
            Row(
                "sarsa6_dock_bench_keep_best.json",
                "python bench/bench_sarsa.py --only shipped",
                lambda d: ["`sarsa` (shipped)"] + _dock("sarsa_shipped")(d),
            ),
            Row(
                "sarsa_dock_bench.json",
                "python bench/bench_sarsa.py --only shipped scripted",
                lambda d: ["`scripted`"] + _dock("scripted")(d),
            ),
            Row(
                "sarsa_ppo_116k.json",
                "python bench/bench_sarsa.py --only ppo",
                lambda d: ["SB3 PPO, the shipped run's env steps"] + _dock("ppo")(d),
            ),
        ],
    ),
    Table(
        "Docking: SARSA with and without the teacher",
        "Held-out success on the trainer's 20 eval seeds during training (seed 0).",
        ["variant", "held-out success by episode", "to 90 %", "env steps", "learning CPU"],
        [
            Row(
                "sarsa_variants_bench.json",
                "python bench/bench_sarsa.py --only variants --variants supervised plain gaussian "
                "--episodes 60 --eval-every 30",
                _sarsa_variant("supervised"),
            ),
            Row(
                "sarsa_variants_bench.json",
                "python bench/bench_sarsa.py --only variants --variants plain gaussian "
                "--episodes 60 --eval-every 30",
                _sarsa_variant("plain"),
            ),
            Row(
                "sarsa_plain_long_bench.json",
                "python bench/bench_sarsa.py --only variants --variants plain --episodes 350 "
                "--eval-every 50",
                _sarsa_variant("plain"),
            ),
            Row(
                "sarsa_gaussian_long_bench.json",
                "python bench/bench_sarsa.py --only variants --variants gaussian --episodes 350 "
                "--eval-every 50",
                _sarsa_variant("gaussian"),
            ),
        ],
    ),
    Table(
        "Reach and push: `sac_her` against SB3 SAC + HER",
        "100 held-out episodes (goals from seed 12345), greedy; training seed 0. Reach counts a "
        "success within 5 mm, push within 10 mm (1 cm) of the goal. `PUSH_100K.npz` and "
        "`PUSH_20K.npz` are the default push run's checkpoints after 2,000 and 400 episodes; "
        "`v0.npz` is the Push-v0 file (`git show 1f92f72:hybrid_nav/checkpoints/sac_her_push.npz"
        " > v0.npz`).",
        ["task", "learner", "training steps", "success", "final distance"],
        [
            Row(
                "sac_her_reach_bench.json",
                "python bench/bench_sac_her.py --task reach --episodes 100",
                _sac("ours", 5),
            ),
            Row(
                "sac_her_reach_sb3.json",
                "python bench/bench_sac_her.py --task reach --episodes 100 --sb3",
                _sac("sb3", 5),
            ),
            Row("sac_her_push_bench.json", SAC_PUSH, _sac("ours", 10)),
            Row(
                "sac_her_push_v1_bench_100k.json",
                SAC_PUSH + " --checkpoint PUSH_100K.npz",
                _sac("ours", 10),
            ),
            Row(
                "sac_her_push_v1_bench_20k.json",
                SAC_PUSH + " --checkpoint PUSH_20K.npz",
                _sac("ours", 10),
            ),
            Row(
                "sac_her_push_v1_sb3_long.json",
                SAC_PUSH + " --sb3-only --sb3-steps 180000 "
                "--sb3-at 10000,20000,...,180000 --sb3-held-out-at 100000,180000 "
                "--sb3-progress results/sac_her_push_v1_sb3_long.json",
                _sb3_long,
            ),
            Row("sac_her_push_v0_bench.json", SAC_PUSH + " --checkpoint v0.npz", _sac("ours", 10)),
            Row(
                "sac_her_push_sb3_60k.json",
                SAC_PUSH + " --sb3-only --sb3-steps 60000 "
                "--sb3-at 10000,20000,30000,40000,50000,60000 (at 1f92f72, Push-v0)",
                _sac("sb3", 10),
            ),
        ],
    ),
    Table(
        "Push: parallel training (`sac_her --workers 2`) on a loaded machine",
        "The 2-core machine was shared with 6 other engineers' jobs (load average 20-45) while "
        "these ran, so the wall times are not the quiet machine's; held-out success within 1 cm "
        "on the 100 episodes of seed 12345, training seed 0. `RUN` is `hybrid-nav train sac_her "
        "--task push --workers 2 --checkpoint-every 200` (each checkpoint copied as it came).",
        ["run", "budget", "figures"],
        [
            Row(
                "sac_her_push_workers2_series.json",
                SAC_PUSH + " --checkpoint RUN/epN.npz (each), then --series-from "
                "ep200.json,ep316.json --series-png docs/img/sac_her_push_workers2.png "
                "--series-ref=LABEL=results/sac_her_push_v1_bench_20k.json,...(the shipped run)",
                _sac_workers_series,
            ),
            Row(
                "sac_her_push_workers_throughput.json",
                "python bench/bench_sac_her.py --task push --throughput W1_RUN:47 W2_RUN:72:100",
                _sac_workers_throughput,
            ),
        ],
    ),
    Table(
        "Reach: `cacla` against SB3 SAC",
        "`ThesisReach-v0`, 100 random goals in Table 5.5's square, physics, held-out goals "
        "`episode_seed(1, 2e6 + i)`; training seed 0.",
        [
            "learner",
            "within 2 cm",
            "within 4 cm",
            "mean final distance",
            "trials ending on the table",
        ],
        [
            Row(
                "cacla_reach_bench.json",
                "python bench/bench_cacla.py reach --points 100",
                _cacla_reach("`cacla` (shipped: 800 FK + 40 physics trials)"),
            ),
            Row(
                "cacla_reach_sac_peer.json",
                "python bench/bench_sac_arm.py reach --points 100",
                _cacla_reach("SB3 SAC on cacla's reward, 10k physics steps"),
            ),
            Row(
                "cacla_reach_sac_peer_gamma05.json",
                "python bench/bench_sac_arm.py reach --points 100 --gamma 0.5",
                _cacla_reach("the same with cacla's gamma 0.5"),
            ),
            Row(
                "cacla_reach_sac.json",
                "python bench/bench_cacla.py sac --steps 10000 --points 100",
                _cacla_reach("SB3 SAC on (4.3) in metres, 10k physics steps"),
            ),
        ],
    ),
    Table(
        "Grasp: `cacla` against SB3 SAC",
        "`ThesisGrasp-v0`, 50 held-out placements (seeds 1000-1049), physics, greedy; success "
        "is a lift of 5 cm held 1 s, touch the thesis's both finger pads on the can.",
        ["learner", "lift and hold", "touch", "trials ending on the table"],
        [
            Row(
                "cacla_grasp_bench.json",
                "python bench/bench_cacla.py grasp --placements 50 --seed 1000",
                _cacla_grasp("`cacla` (shipped), no clutter"),
            ),
            Row(
                "cacla_grasp_bench_clutter.json",
                "python bench/bench_cacla.py grasp --scenario scenarios/clutter.yaml",
                _cacla_grasp("`cacla` (shipped), blocking clutter"),
            ),
            Row(
                "cacla_grasp_sac_peer_reflex.json",
                "python bench/bench_sac_arm.py grasp --steps 6522 --reflex",
                _cacla_grasp("SB3 SAC + cacla's gripper reflex, 6,522 physics steps"),
            ),
            Row(
                "cacla_grasp_sac_peer.json",
                "python bench/bench_sac_arm.py grasp --steps 6522",
                _cacla_grasp("SB3 SAC driving the gripper too"),
            ),
        ],
    ),
    Table(
        "Joint pain ablation (`cacla`)",
        "`near` goal by the base, FK mode, runs from scratch per arm, the reach defaults.",
        ["runs", "joint-limit hits, mean (pain / no pain)", "runs reaching 4 cm (pain / no pain)"],
        [
            Row(
                "cacla_pain.json",
                "python bench/bench_cacla.py pain --runs 2 --trials 400 --fk "
                "--plot docs/img/cacla_pain.png",
                _cacla_pain,
            )
        ],
    ),
    Table(
        "The thesis's CACLA variants at small budgets",
        "Each variant retrained from scratch once (learner seed 100; the thesis: 10 runs), scored "
        "greedy in physics on 20 held-out seeds, success within 4 cm.",
        ["variant", "thesis table: success, mean", "ours: success, mean", "FK + physics trials"],
        [
            Row(
                "cacla_variants.json",
                "python bench/bench_cacla.py variants --points 20 --runs 1",
                _cacla_variant(i),
            )
            for i in range(21)
        ],
    ),
    Table(
        "Homing: `homing` against the seed and DQN",
        "Seed 002's protocol (30 training + 10 testing episodes from scratch, abducted starts), "
        "counted as the seed counts: goal identification = 1 - wrong stops / stops, efficacy = "
        "episodes ending home / episodes. The seed reported 94.7 % / 90 %. Run seeds 125 on were "
        "never seen before they were run.",
        ["run", "goal identification", "efficacy", "notes"],
        [
            Row(
                "homing_bench_sidestep_shipped.json",
                "hybrid-nav eval homing --controller homing --episodes 40 --seed 30000",
                _homing_run("shipped checkpoint, 40 greedy episodes", "shipped"),
            ),
            Row(
                "homing_bench_sidestep_seed125-129.json",
                HOMING + " (S = 125..129)",
                _homing_runs("protocol, run seeds 125-129", "on", "mean_on"),
            ),
            Row(
                "homing_bench_sidestep_seed125-129.json",
                HOMING + " --set return_to_best=0 --set face_yaw_max_deg=0 (S = 125..129)",
                _homing_runs("the same without return and face test", "off", "mean_off"),
            ),
            Row(
                "homing_bench_sidestep_seed130-134.json",
                HOMING + " (S = 130..134)",
                _homing_runs("protocol, run seeds 130-134", "runs", "mean"),
            ),
            Row(
                "homing_bench_face_ahead_seed135-139_worlds.json",
                HOMING + " (S = 135..139)",
                _homing_runs("protocol, run seeds 135-139", "homing_world", "homing_world_mean"),
            ),
            Row(
                "homing_bench_face_ahead_seed135-139_worlds.json",
                HOMING + " --world-seed K (K = 6..10, S = 199 + K)",
                _homing_runs("sampled worlds 6-10", "sampled_6_10", "sampled_6_10_mean"),
            ),
            Row(
                "homing_bench_face_ahead_seed135-139_worlds.json",
                HOMING + " --world-seed K (K = 11..15, S = 199 + K)",
                _homing_runs("sampled worlds 11-15", "sampled_11_15", "sampled_11_15_mean"),
            ),
            Row(
                "homing_bench_strips1_seed0.json",
                "python bench/bench_homing.py --seeds 0 --strips 1 --no-map --no-shipped --no-peer",
                _homing_run("ablation: whole-image histograms, run seed 0", "protocol_mean"),
            ),
            Row(
                "homing_bench.json",
                "python bench/bench_homing.py --seeds 100 --map-step 0.25 --peer-episodes 20",
                _homing_run(
                    "SB3 DQN (defaults, stop as a 4th action), 2,721 env steps, 20 greedy episodes",
                    "peer_dqn",
                ),
            ),
        ],
    ),
    Table(
        "Outside policies: a Stable-Baselines3 dock in the lecture tree",
        "A PPO trained 2,000 steps on `hybrid_nav/Dock-v0` runs as the tree's dock from YAML "
        "(`{name: sb3, path, algo: PPO}`), beside the shipped docks on the same 20 episode "
        "seeds (scenario seed 700, never tuned on). 2,000 steps are too few for PPO to dock.",
        ["dock", "episodes", "success", "failures"],
        [
            Row("sb3_dock.json", "python bench/bench_sb3_dock.py", _outside_dock(n))
            for n in ("sb3", "sarsa", "scripted")
        ],
    ),
    Table(
        "Falsification: TPE search against random sampling",
        "`hybrid-nav falsify` at the same episode budget and seed, Optuna's TPE sampler and "
        "plain random sampling of the same space (sampler parameters, noise, faults). Every "
        "episode counts: search, minimisation (one per removal tried) and reproduction (5 "
        "episode seeds of the minimised file). Failures per 100 are of the search episodes. "
        "Budget 200, falsify seed 11 (seed 0 was the one developed on). The first 60 % of the "
        "budget is search only; a run stopped before its budget (the shared machine ran about "
        "1 episode a minute per process) says so and lists its failures as far as they got.",
        [
            "search",
            "budget: search / minimise / reproduce",
            "failures per 100",
            "distinct failures",
        ],
        [
            Row("falsify.json", "python bench/bench_falsify.py --budget 200 --seed 11", _falsify(w))
            for w in ("tpe", "random")
        ],
    ),
    Table(
        "Input hardening: fuzzed scenarios",
        "Each case is a shipped scenario mutated (wrong types, NaN/inf, negative sizes, huge "
        "integers, deleted or duplicated keys, deep nesting, random bytes, unknown keys, "
        "out-of-arena positions, FIFOs and folders) and given to `hybrid-nav validate` in "
        "process; every case must end in exit 0, or exit 2 with one line.",
        ["cases", "exit status", "tracebacks / hangs"],
        [Row("fuzz.json", "python bench/fuzz_scenarios.py --n 1000 --seed 0", _fuzz)],
    ),
    Table(
        "Recording cost: HTML report, Rerun and the node-status trace",
        "Each episode (a sampled world) run three ways in rotating order (no report, report, "
        "Rerun) on a shared, "
        "loaded 2-core machine; overhead is the relative drop of the median real-time factor.",
        ["episodes", "real-time factor", "sizes"],
        [
            Row(
                "bench_report.json",
                "python bench/bench_report.py --worlds 20 --world-seed 7000 --seed 0 --long",
                _recording,
            )
        ],
    ),
    Table(
        "Replay and counterfactuals",
        "`hybrid-nav replay RUN --episode I` re-runs a recorded episode from its scenario and "
        "seed in a fresh process and compares success, failure, every phase with its times, sim "
        "seconds and faults; `--from-tick N --set KEY=VALUE` re-runs from tick N with a change.",
        ["episodes", "outcome"],
        [
            Row(
                "replay.json",
                "python bench/bench_replay.py --worlds 20 --seed 5000 --search 20 "
                "--out results/replay.json",
                _replay,
            ),
            Row(
                "replay.json",
                "python bench/bench_replay.py --worlds 20 --seed 5000 --search 20 "
                "--out results/replay.json",
                _counterfactual,
            ),
        ],
    ),
    Table(
        "Scaling: one sweep with 1 and 2 workers",
        "The same 40 lecture episodes (its default 180 s limit) as one sweep, with `--workers 1` "
        "(in process, no Ray) and `--workers 2` (Ray, local, 127.0.0.1) on this 2-core machine, "
        "quiet (load 1.1 before). Per-episode results (seed, success, failure, sim seconds) are "
        "compared across the two.",
        ["workers", "sweep", "episodes per hour", "speed-up", "per-episode results"],
        [
            Row(
                "scaling.json",
                "python bench/bench_scaling.py --episodes 40 --workers 1 2 "
                "--out results/scaling.json",
                _scaling(w),
            )
            for w in ("1", "2")
        ],
    ),
    Table(
        "The house: how the package reads and hangs together (issue 23)",
        "`bench/house_figures.py` on the main this round started from (6f017d8, checked out by "
        "`git worktree add /tmp/h6_before 6f017d8`) and on the branch: README lines; docstring "
        "and comment lines that read as lab entries "
        "(`bench/count_lab_lines.py`'s heuristic); import cycles among top-level imports and "
        "counting imports inside functions; imports of the package inside functions (one per "
        "statement and target module; `TYPE_CHECKING` blocks apart); imports of a higher layer by "
        "a lower one; `mypy hybrid_nav` errors with each tree's own configuration; `Any` in the "
        "parameters and returns of public functions and methods.",
        [
            "tree",
            "README lines",
            "lab lines (docstrings / comments)",
            "cycles (top / all)",
            "imports in functions",
            "layer violations",
            "mypy errors",
            "Any (params / returns)",
        ],
        [
            Row(
                "house.json",
                "python bench/house_figures.py --before /tmp/h6_before --out results/house.json",
                _house(k),
            )
            for k in ("before", "after")
        ],
    ),
]


def render() -> str:
    """The text of BENCHMARKS.md; raises ``SystemExit`` if results/ and the tables disagree."""
    cited = {row.file for t in TABLES for row in t.rows}
    present = {p.name for p in RESULTS.glob("*.json")}
    if cited - present or present - cited:
        raise SystemExit(
            f"make_benchmarks: results/ missing {sorted(cited - present)}, "
            f"cited by no table {sorted(present - cited)}"
        )
    data = {name: json.loads((RESULTS / name).read_text(encoding="utf-8")) for name in cited}
    out = [
        "# Benchmarks",
        "",
        "Generated by `python bench/make_benchmarks.py` from the JSON files in `results/`; do not",
        "edit by hand. Every row names its file and the command that printed it. Seeds are held",
        "out (never trained or tuned on) unless a row says otherwise. Method, choices and limits",
        "of each learner: `docs/learners/`. Figures without a kept result file (the PPO peers of",
        "the approach and the point mass) are on their learner's page with their commands.",
        "",
    ]
    for t in TABLES:
        out += [
            f"## {t.title}",
            "",
            t.intro,
            "",
            "| " + " | ".join(t.columns + ["result", "command"]) + " |",
            "| " + " | ".join("---" for _ in range(len(t.columns) + 2)) + " |",
        ]
        for row in t.rows:
            cells = row.cells(data[row.file]) + [
                f"[`{row.file}`](results/{row.file})",
                f"`{row.command}`",
            ]
            out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        out.append("")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if BENCHMARKS.md is stale")
    args = ap.parse_args(argv)
    text = render()
    if args.check:
        if not OUT.exists() or OUT.read_text(encoding="utf-8") != text:
            print("BENCHMARKS.md is stale: run python bench/make_benchmarks.py", file=sys.stderr)
            return 1
        return 0
    tmp = OUT.with_suffix(".md.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(OUT)
    return 0


if __name__ == "__main__":
    sys.exit(main())
