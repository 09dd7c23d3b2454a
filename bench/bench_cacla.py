"""CACLA (seed 004, Timmers 2018) figures: reach and grasp on held-out goals and placements, the
pain ablation, SB3 SAC.

Subcommands (each prints one JSON object on stdout):

* ``reach``: a checkpoint (default: the shipped ``cacla_reach``) acting greedily, in physics, on
  ``--points`` random goals of Table 5.5's 20 x 20 cm square drawn from seeds derived from
  ``--seed`` at offset 2 * 10^6 (never used in training: training and its evaluation use offsets
  below 10^6 + 10^3). Success = final distance < 2 cm (the issue's figure) and < 4 cm (the
  thesis's radius); mean and std distance as in Table 5.5; the run's training CPU and wall
  seconds from the checkpoint.
* ``grasp``: a checkpoint (default: the shipped ``cacla_grasp``) acting greedily (its gripper
  reflex included), in physics, on ``hybrid_nav/ThesisGrasp-v0`` placements ``reset(seed=s)``
  for s in ``--seed`` .. ``--seed + --placements - 1`` (default 1000-1049: held out; training
  draws its seeds from SeedSequence, the design was tuned on seeds below 1000). Lift success
  (5 cm held 1 s, the tree's), the thesis's touch success (every finger pad on the can at some
  step), table touches, the final grasp-point distance as in Table 5.10, steps.
* ``pain``: ``--runs`` training runs with pain and without (``pain=false``), each ``--trials``
  trials from scratch (``--fk``: physics-free) on the ``near`` goal by the arm's base, which
  folds the elbow towards its limit (from the start pose the square's goals never bring a
  joint near a limit: 0 hits in every run we logged);
  per run the trials to the first success (final distance < ``--radius``, 4 cm) and the
  joint-limit hits (steps x joints with pain >= 0.8, summed over training). ``--plot``: a PNG.
* ``sac``: Stable-Baselines3 SAC on ``hybrid_nav/ThesisReach-v0`` (random goals, physics) for
  ``--steps`` environment steps (default: the shipped CACLA run's physics steps plus its FK
  steps, the same step budget), scored like ``reach``.

    python bench/bench_cacla.py reach --points 100
    python bench/bench_cacla.py grasp --placements 50 --seed 1000
    python bench/bench_cacla.py pain --runs 3 --trials 150 --plot docs/img/cacla_pain.png
* ``variants``: the thesis's experiments (Tables 5.1-5.6, 5.10) retrained from scratch, each at
  a budget far below the thesis's (stated per row), ``--runs`` runs each (default 1), scored
  greedy in physics on ``--points`` held-out seeds as ``reach`` (random goals: held-out goals;
  fixed goals: the one goal). Success = final distance < 4 cm (the thesis's radius; its extra
  "action length < 0.001" is not checked). ``--only`` picks variants by name prefix.

    python bench/bench_cacla.py sac --points 100
    python bench/bench_cacla.py variants --points 20 --runs 1
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time
from pathlib import Path

import numpy as np
import torch

from hybrid_nav.fileio import save_figure_png
from hybrid_nav.neural.base import apply_overrides, config_from_dict
from hybrid_nav.neural.cacla import Cacla, CaclaConfig
from hybrid_nav.neural.checkpoint import load_checkpoint, shipped_checkpoint
from hybrid_nav.neural.train import episode_seed
from hybrid_nav.rollout import Step, rollout, rollout_episode
from hybrid_nav.runner.peers import train_peer
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.tasks import make_env

ENV_ID = "hybrid_nav/ThesisReach-v0"
GRASP_ENV_ID = "hybrid_nav/ThesisGrasp-v0"
torch.set_num_threads(1)


def held_out_seeds(seed: int, n: int) -> list[int]:
    return [episode_seed(seed, 2 * 10**6 + i) for i in range(n)]


def cpu_seconds() -> float:
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


def score(policy, env, seeds: list[int], goals: str = "random") -> dict[str, float]:
    """Greedy trials (the shared rollout); distance to the goal at the end of each."""
    hits = [0]

    def count(step: Step) -> None:
        hits[0] += step.info["limit_hits"]

    eps = rollout(policy, env, seeds, on_step=count, reset_options={"goals": goals})
    d = np.array([float(e.info["distance"]) for e in eps])
    fails = sum(int(e.info["failed"]) for e in eps)
    return {
        "points": len(d),
        "success_2cm": float(np.mean(d < 0.02)),
        "success_4cm": float(np.mean(d < 0.04)),
        "mean_dist_cm": float(d.mean() * 100),
        "std_dist_cm": float(d.std() * 100),
        "p95_dist_cm": float(np.percentile(d, 95) * 100),
        "max_dist_cm": float(d.max() * 100),
        "table_touches": fails,
        "limit_hits": int(hits[0]),
    }


def load_learner(path: Path | None, env) -> tuple[Cacla, dict]:
    ck = load_checkpoint(
        path or shipped_checkpoint("cacla", "reach"),
        learner="cacla",
        phase="reach",
        obs_layout=env.obs_layout,
    )
    cfg = config_from_dict(CaclaConfig, ck.config)
    learner = Cacla(cfg, list(env.obs_layout), np.random.default_rng(0))
    learner.load_state_dict(ck.weights)
    return learner, ck.metrics | {"pretrain": ck.extra.get("trainer", {}).get("pretrain", {})}


def cmd_reach(args: argparse.Namespace) -> dict:
    env = make_env("reach", env_id=ENV_ID)
    learner, metrics = load_learner(args.checkpoint, env)
    out = score(
        lambda o: learner.act(o, explore=False), env, held_out_seeds(args.seed, args.points)
    )
    out.update(
        {
            "task": "random goals, 20 x 20 cm square at z = 0.25 m (Table 5.5)",
            "seeds": f"episode_seed({args.seed}, 2e6 + i), i < {args.points} (held out)",
            "training": metrics,
            "thesis_table_5_5": "85-100 % (4 cm), 1.40-2.79 cm mean",
        }
    )
    env.close()
    return out


def arm_touches(world) -> list[str]:
    """Ground truth, for the figure (as ``bench_grasp.py``): what the arm touches other than the
    can: clutter, the table, the landmark and its hood."""
    from hybrid_nav.sim.arm_contacts import arm_links, bodies_touched

    b = world.bodies
    named = [("clutter", x) for x in b.clutter] + [("table", b.table), ("landmark", b.landmark)]
    named += [("hood", x) for x in b.landmark_hood]
    hit = set(bodies_touched(world.robot, arm_links(world.robot), [x for _, x in named]))
    return sorted({name for name, body in named if body in hit})


def cmd_grasp(args: argparse.Namespace) -> dict:
    from hybrid_nav.scenario import load_scenario
    from hybrid_nav.tasks.arm import blocking_layout

    spec = load_scenario(args.scenario).world if args.scenario else None
    blocking = spec is not None and bool(spec.clutter) and args.layout == "blocking"
    env = make_env("grasp", spec, env_id=GRASP_ENV_ID)
    ck = load_checkpoint(
        args.checkpoint or shipped_checkpoint("cacla", "grasp"),
        learner="cacla",
        phase="grasp",
        obs_layout=env.obs_layout,
    )
    learner = Cacla(
        config_from_dict(CaclaConfig, ck.config), list(env.obs_layout), np.random.default_rng(0)
    )
    learner.load_state_dict(ck.weights)
    c0 = cpu_seconds()
    rows = []
    for s in range(args.seed, args.seed + args.placements):
        one, opts = env, None
        if blocking:  # bench_grasp.py's placements: clutter[0] in front of the can
            world, can = blocking_layout(spec, np.random.default_rng(s))
            one, opts = make_env("grasp", world, env_id=GRASP_ENV_ID), {"can_offset": can}
        seen = {"touched": False, "hit": set()}

        def observe(step: Step, one=one, seen=seen) -> None:
            seen["touched"] |= bool(step.info["touch_success"])
            seen["hit"] |= set(arm_touches(one.world))

        ep = rollout_episode(
            lambda obs: learner.act(obs, explore=False),
            one,
            s,
            on_reset=lambda _obs, _info: learner.reset(),
            on_step=observe,
            reset_options=opts,
        )
        info, steps, touched, hit = ep.info, ep.steps, seen["touched"], seen["hit"]
        rows.append(
            {
                "seed": s,
                "lift": bool(info["lift_success"]),
                "touch": touched,
                "table": bool(info["surface_contact"]),
                "arm_touched": sorted(hit),
                "steps": steps,
                "distance_cm": round(float(info["distance"]) * 100, 2),
                "can_offset": [round(float(v), 3) for v in one.can_offset],
            }
        )
        if one is not env:
            one.close()
    env.close()
    d = np.array([r["distance_cm"] for r in rows])
    lift = [r for r in rows if r["lift"]]
    return {
        "task": "ThesisGrasp-v0, physics, greedy, 3 networks + gripper reflex",
        "scenario": str(args.scenario) if args.scenario else None,
        "layout": args.layout if blocking else "fixed",
        "placements": len(rows),
        "seeds": f"{args.seed}-{args.seed + args.placements - 1}",
        "lift_and_hold_success": float(np.mean([r["lift"] for r in rows])),
        "touch_success": float(np.mean([r["touch"] for r in rows])),
        "table_touches": int(sum(r["table"] for r in rows)),
        "arm_touched_anything": int(sum(bool(r["arm_touched"]) for r in rows)),
        "arm_touched": {
            k: sum(k in r["arm_touched"] for r in rows)
            for k in sorted({k for r in rows for k in r["arm_touched"]})
        },
        "mean_dist_cm": float(d.mean()),
        "std_dist_cm": float(d.std()),
        "mean_steps_to_success": float(np.mean([r["steps"] for r in lift])) if lift else None,
        "failures": [r for r in rows if not r["lift"]],
        "eval_cpu_s": round(cpu_seconds() - c0, 1),
        "training": ck.metrics | {"pretrain": ck.extra.get("trainer", {}).get("pretrain", {})},
        "thesis_table_5_10": "100 % touch (OUP and Gaussian), 2.87 / 2.51 cm, > 10 h",
    }


def pain_run(pain: bool, seed: int, trials: int, env, radius: float) -> dict:
    cfg = Cacla.default_config("reach").replace(pain=pain, goals="near", pretrain_trials=0)
    learner = Cacla(cfg, list(env.obs_layout), np.random.default_rng(seed))
    first, hits, dists = None, 0, []
    for t in range(trials):
        st = learner.run_episode(env, episode_seed(seed, t))
        hits += int(st.logs["limit_hits"])
        dists.append(st.logs["final_distance"])
        if first is None and st.logs["final_distance"] < radius:
            first = t + 1
    return {
        "pain": pain,
        "seed": seed,
        "trials_to_first_success": first,
        "limit_hits": hits,
        "hits_per_trial": hits / trials,
        "mean_final_distance_last_20_cm": float(np.mean(dists[-20:]) * 100),
    }


def cmd_pain(args: argparse.Namespace) -> dict:
    env = make_env("reach", env_id=ENV_ID)
    if args.fk:
        env.use_physics(False)
    c0, w0 = cpu_seconds(), time.perf_counter()
    runs = [
        pain_run(pain, 100 + r, args.trials, env, args.radius)
        for r in range(args.runs)
        for pain in (True, False)
    ]
    env.close()
    summary = {}
    for pain in (True, False):
        rs = [r for r in runs if r["pain"] == pain]
        firsts = [r["trials_to_first_success"] for r in rs]
        summary["pain" if pain else "no_pain"] = {
            "runs": len(rs),
            "succeeded_runs": sum(f is not None for f in firsts),
            "median_trials_to_first_success": (
                float(np.median([f for f in firsts if f])) if any(firsts) else None
            ),
            "mean_limit_hits": float(np.mean([r["limit_hits"] for r in rs])),
        }
    out = {
        "runs": runs,
        "summary": summary,
        "trials_per_run": args.trials,
        "mode": "fk" if args.fk else "physics",
        "seeds": "learner seeds 100..",
        "cpu_s": round(cpu_seconds() - c0, 1),
        "wall_s": round(time.perf_counter() - w0, 1),
    }
    if args.plot:
        plot_pain(runs, args.trials, Path(args.plot))
        out["plot"] = args.plot
    return out


def plot_pain(runs: list[dict], trials: int, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(8, 3.5))
    for i, pain in enumerate((True, False)):
        rs = [r for r in runs if r["pain"] == pain]
        first = [r["trials_to_first_success"] or trials for r in rs]
        hits = [r["limit_hits"] for r in rs]
        x = np.full(len(rs), i) + np.linspace(-0.1, 0.1, len(rs))
        ax1.scatter(x, first, color=f"C{i}")
        ax1.bar(i, np.median(first), color=f"C{i}", alpha=0.3)
        ax2.scatter(x, hits, color=f"C{i}")
        ax2.bar(i, np.mean(hits), color=f"C{i}", alpha=0.3)
    for ax, label in (
        (ax1, f"trials to first success (cap {trials})"),
        (ax2, "joint-limit hits in training"),
    ):
        ax.set_xticks([0, 1], ["pain", "no pain"])
        ax.set_ylabel(label)
    fig.suptitle("CACLA reach: the lecture's joint pain, on and off")
    fig.tight_layout()
    save_figure_png(fig, path)


def cmd_sac(args: argparse.Namespace) -> dict:
    env = make_env("reach", env_id=ENV_ID)
    steps = args.steps
    if steps is None:
        _, m = load_learner(args.checkpoint, env)
        steps = int(m["steps"]) + 250 * int(m["pretrain"].get("pretrain_trials", 0))
    peer = train_peer("SAC", env, steps, args.seed, threads=None)  # threads: set at import
    out = score(peer.policy(), env, held_out_seeds(args.seed, args.points))
    out.update(
        {
            "learner": "SB3 SAC (MlpPolicy, defaults)",
            "steps": steps,
            "train_cpu_s": round(peer.cpu_s, 1),
            "train_wall_s": round(peer.wall_s, 1),
            "note": "physics steps only (SB3 has no FK pre-training)",
        }
    )
    env.close()
    return out


JOINT_OFFSETS = np.array([0.4, 0.3, -0.3, 0.3, 0.4, 0.4])
"""Tables 5.1/5.2's n-joint goals: the forward kinematics of the start pose with its first n
joints turned by these (rad), so the goal is reachable with exactly those joints ([D]; the
thesis's goal coordinates are only in its figures)."""


def joints_env(n: int):
    """ThesisReach-v0 with only the first ``n`` joints actuated (the others' commands zeroed)
    and the goal on those joints' reach (Tables 5.1/5.2: 1-6 joints)."""
    from hybrid_nav.tasks.arm import ARM_READY
    from hybrid_nav.tasks.thesis_reach import ThesisReachEnv

    class JointsReach(ThesisReachEnv):
        def reset(self, *, seed=None, options=None):
            obs, info = super().reset(seed=seed, options=options)
            q = ARM_READY.copy()
            q[:n] += JOINT_OFFSETS[:n]
            self.goal = self.kin.fk(q)[:3, 3].copy()
            obs, ee = self._obs(self._measure())
            info["distance"] = float(np.linalg.norm(self._true_ee(ee) - self.goal))
            return obs, info

        def step(self, action):
            a = np.array(action, dtype=float).reshape(-1)
            a[n:] = 0.0
            return super().step(a)

    return JointsReach(goals="fixed")


ONLINE = ["buffer=false", "goals=fixed", "pretrain_random_start=0.0", "episodes=0"]
PRETRAIN = ["goals=fixed", "pretrain_trials=200", "episodes=10"]
VARIANTS: list[tuple[str, str | None, list[str], int | None]] = (
    [(f"online_gaussian_{n}j", "5.1", ONLINE + ["pretrain_trials=120"], n) for n in range(1, 7)]
    + [
        (f"online_ou_{n}j", "5.2", ONLINE + ["exploration=ou", "pretrain_trials=120"], n)
        for n in range(1, 7)
    ]
    + [
        (
            "buffer_2agents_gaussian",
            "5.3",
            [
                "goals=fixed",
                "agents=2",
                "pretrain_trials=200",
                "pretrain_random_start=0.0",
                "episodes=0",
            ],
            None,
        ),
        (
            "buffer_2agents_ou",
            "5.3",
            [
                "goals=fixed",
                "agents=2",
                "exploration=ou",
                "pretrain_trials=200",
                "pretrain_random_start=0.0",
                "episodes=0",
            ],
            None,
        ),
        ("fk_pretrain_physics_gaussian", "5.4", PRETRAIN, None),
        ("fk_pretrain_physics_ou", "5.4", PRETRAIN + ["exploration=ou"], None),
        ("random_goals", "5.5", ["pretrain_trials=200", "episodes=10"], None),
        ("networks_2", "5.6", PRETRAIN + ["networks=2"], None),
        ("networks_3", "5.10", PRETRAIN + ["networks=3"], None),
        ("pain_on", None, ["pretrain_trials=200", "episodes=10"], None),
        ("pain_off", None, ["pretrain_trials=200", "episodes=10", "pain=false"], None),
    ]
)
"""(name, thesis table, --set overrides on the reach default, active joints or None)."""

THESIS = {  # (success %, mean cm, std cm, trials) from docs/learning-spec.md D2.12
    ("5.1", 1): (100, 0.84, 0.21, 5000),
    ("5.1", 2): (50, 4.42, 2.10, 5000),
    ("5.1", 3): (40, 6.73, 4.21, 5000),
    ("5.1", 4): (20, 14.08, 11.19, 5000),
    ("5.1", 5): (0, 21.39, 13.62, 5000),
    ("5.1", 6): (10, 13.5, 11.89, 5000),
    ("5.2", 1): (100, 0.77, 0.21, 5000),
    ("5.2", 2): (80, 3.67, 1.60, 5000),
    ("5.2", 3): (30, 9.91, 8.68, 5000),
    ("5.2", 4): (0, 15.78, 11.73, 5000),
    ("5.2", 5): (10, 12.10, 6.56, 5000),
    ("5.2", 6): (20, 15.51, 13.29, 5000),
    ("5.3", "gaussian"): (60, 9.20, 10.20, 5000),
    ("5.3", "ou"): (80, 5.49, 6.31, 10000),
    ("5.4", "gaussian"): (90, 3.01, 2.19, 9000),
    ("5.4", "ou"): (100, 2.25, 0.35, 9000),
    ("5.5", None): ("85-100 (per run)", "1.40-2.79", "0.28-1.09", 9000),
    ("5.6", None): (70, 3.64, 3.40, 9000),
    ("5.10", None): ("100 (grasp, OUP and Gaussian)", "2.87 / 2.51", 0.9, 10000),
}


def thesis_row(table: str | None, cfg: CaclaConfig, joints: int | None) -> dict | None:
    if table is None:
        return None
    key = (
        joints
        if table in ("5.1", "5.2")
        else (cfg.exploration if table in ("5.3", "5.4") else None)
    )
    succ, mean, std, trials = THESIS[(table, key)]
    return {
        "table": table,
        "success_pct": succ,
        "mean_dist_cm": mean,
        "std_dist_cm": std,
        "trials": trials,
        "runs": 10,
    }


def variant_run(sets: list[str], joints: int | None, seed: int, points: int) -> dict:
    cfg = apply_overrides(Cacla.default_config("reach"), sets)
    env = joints_env(joints) if joints else make_env("reach", env_id=ENV_ID)
    c0, w0 = cpu_seconds(), time.perf_counter()
    learner = Cacla(cfg, list(env.obs_layout), np.random.default_rng(seed))
    pre = learner.pretrain(env)
    for t in range(cfg.episodes):  # physics trials
        learner.run_episode(env, episode_seed(seed, t))
    learner.close()
    cpu, wall = cpu_seconds() - c0, time.perf_counter() - w0
    out = score(
        lambda o: learner.act(o, explore=False), env, held_out_seeds(seed, points), goals=cfg.goals
    )
    env.close()
    return {
        "cpu_s": cpu,
        "wall_s": wall,
        "fk_trials": int(pre.get("pretrain_trials", 0)),
        "physics_trials": cfg.episodes,
        **out,
    }


def cmd_variants(args: argparse.Namespace) -> dict:
    rows = []
    for name, table, sets, joints in VARIANTS:
        if args.only and not any(name.startswith(p) for p in args.only):
            continue
        sets = sets + list(args.set or [])
        runs = [variant_run(sets, joints, 100 + r, args.points) for r in range(args.runs)]
        cfg = apply_overrides(Cacla.default_config("reach"), sets)
        d = [r["mean_dist_cm"] for r in runs]
        row = {
            "variant": name,
            "sets": sets,
            "joints": joints or 6,
            "thesis": thesis_row(table, cfg, joints),
            "ours": {
                "success_4cm_pct": round(100 * float(np.mean([r["success_4cm"] for r in runs])), 1),
                "mean_dist_cm": round(float(np.mean(d)), 2),
                "std_dist_cm": round(float(np.mean([r["std_dist_cm"] for r in runs])), 2),
                "std_dist_over_runs_cm": round(float(np.std(d)), 2),
                "fk_trials": runs[0]["fk_trials"],
                "physics_trials": runs[0]["physics_trials"],
                "cpu_s": round(sum(r["cpu_s"] for r in runs), 1),
                "wall_s": round(sum(r["wall_s"] for r in runs), 1),
                "runs": args.runs,
                "points": args.points,
            },
        }
        print(json.dumps(row), file=sys.stderr, flush=True)
        rows.append(row)
    return {
        "task": "ThesisReach-v0 (Panda's first 6 joints), scored greedy in physics",
        "success": "final distance < 4 cm (thesis radius); over points and runs",
        "std_dist_cm": "std over the points of a run, averaged over runs (the thesis: "
        "over 10 runs; with fixed goals and a fixed start our points "
        "repeat one trial, so it is ~0)",
        "seeds": "learner seeds 100..; eval episode_seed(seed, 2e6 + i) (held out)",
        "agents_cpu_note": "agents=2 rows: the second agent's process CPU is not counted",
        "rows": rows,
    }


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("reach")
    r.add_argument("--checkpoint", type=Path)
    r.add_argument("--points", type=int, default=100)
    r.add_argument("--seed", type=int, default=1)
    g = sub.add_parser("grasp")
    g.add_argument("--checkpoint", type=Path)
    g.add_argument("--placements", type=int, default=50)
    g.add_argument("--seed", type=int, default=1000)
    g.add_argument("--scenario", type=Path, help="the world (e.g. scenarios/clutter.yaml)")
    g.add_argument(
        "--layout",
        default="blocking",
        choices=("blocking", "fixed"),
        help="with clutter: bench_grasp.py's blocking placements, or the "
        "scenario's clutter with the can sampled clear of it",
    )
    p = sub.add_parser("pain")
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--trials", type=int, default=150)
    p.add_argument("--fk", action="store_true", help="physics-free trials (faster)")
    p.add_argument("--plot")
    p.add_argument(
        "--radius",
        type=float,
        default=0.04,
        help="first success: final distance below this (m; the thesis's 4 cm)",
    )
    s = sub.add_parser("sac")
    s.add_argument("--checkpoint", type=Path)
    s.add_argument("--steps", type=int)
    s.add_argument("--points", type=int, default=100)
    s.add_argument("--seed", type=int, default=1)
    v = sub.add_parser("variants")
    v.add_argument("--runs", type=int, default=1)
    v.add_argument("--points", type=int, default=20)
    v.add_argument("--only", nargs="*", help="variant name prefixes (default: all)")
    v.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="a CaclaConfig override applied after each variant's own",
    )
    args = ap.parse_args(argv)
    out = {
        "reach": cmd_reach,
        "grasp": cmd_grasp,
        "pain": cmd_pain,
        "sac": cmd_sac,
        "variants": cmd_variants,
    }[args.cmd](args)
    seeds = {
        "reach": lambda: held_out_seeds(args.seed, args.points),
        "sac": lambda: held_out_seeds(args.seed, args.points),
        "grasp": lambda: list(range(args.seed, args.seed + args.placements)),
    }.get(args.cmd, lambda: None)()
    emit(out, seeds, clock, argv=script_argv(__file__, argv), indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
