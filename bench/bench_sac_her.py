"""sac_her (seed 003) against Stable-Baselines3's SAC + HerReplayBuffer, on the same envs.

For each task (``reach``: ``hybrid_nav/ReachEE-v0``, ``push``: ``hybrid_nav/Push-v1``, or the
thesis's ``Push-v0`` for a checkpoint trained on its 26-d state):

* ours: a trained checkpoint (default: the shipped one) acting greedily on ``--episodes``
  held-out goals (seeds derived from ``--seed``, never used in training: training used seed 0);
  its training steps and wall time come from the checkpoint's metrics;
* SB3: ``SAC("MultiInputPolicy", replay_buffer_class=HerReplayBuffer)`` with the same
  Appendix B hyper-parameters (Adam 1e-3, gamma 0.99, buffer 1e6, 2 x 256 ReLU, batch 256,
  tau 0.005 = 1 - Polyak 0.995), 4 'future' goals, 1,000 random steps, one update per step,
  and our entropy choices (target entropy -9, initial alpha 0.01: at SB3's default -dim(A)
  neither learner gets within 5 mm, see ``SacHerConfig.target_entropy``; ``--sb3-entropy
  auto`` gives SB3's own defaults), trained for the same number of environment steps as ours
  (``--sb3-steps`` to change), then scored on the same held-out goals.

Success is the final state within the task's tolerance (5 mm, 1 cm). For push the ArUco pose
error (|estimate - truth| of the cube over every step of the evaluation) is reported as median
and p95. Prints one JSON object on stdout.

    python bench/bench_sac_her.py --task reach --episodes 100 --sb3
    python bench/bench_sac_her.py --task push --episodes 100 --sb3
    python bench/bench_sac_her.py --task reach --curve runs/sac_reach docs/img/x.png
    python bench/bench_sac_her.py --task push --series 'runs/w2_ckpts/ep*.npz' \
        --series-json results/x.json --series-png docs/img/x.png   # success vs wall, steps

``--series`` scores each checkpoint of a run kept along the way (the trainer overwrites its
``checkpoint.npz``: copy it as it changes) on the same held-out episodes, in episode order,
writing the JSON after each one; ``--series-png`` draws held-out success against the run's
wall-clock hours and its env steps, with ``--series-ref`` result files (one checkpoint each)
as a second curve.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from hybrid_nav.neural.checkpoint import load_checkpoint, shipped_checkpoint
from hybrid_nav.neural.sac_her import SacHer, SacHerConfig
from hybrid_nav.neural.train import EVAL_SEED_OFFSET, episode_seed, obs_layout_of
from hybrid_nav.tasks import make_env

ENV_IDS = {"reach": "hybrid_nav/ReachEE-v0", "push": "hybrid_nav/Push-v1"}


def push_env_id(ckpt_path: str | None) -> str:
    """``Push-v1`` for a checkpoint trained on its 27-d state, else the thesis's ``Push-v0``
    (the 26-d checkpoints before the delta-action fix)."""
    path = ckpt_path or str(shipped_checkpoint("sac_her", "push"))
    layout = load_checkpoint(path, learner="sac_her", phase="push").obs_layout
    return str(SacHer.task_env_for_checkpoint("push", layout))


def held_out_seeds(seed: int, n: int) -> list[int]:
    return [episode_seed(seed, 2 * 10**6 + i) for i in range(n)]


def score(policy, env, seeds: list[int]) -> dict[str, float]:
    """Greedy episodes; success and distance at the end, pose errors, IK figures."""
    succ, dist, pose_err, n_steps = [], [], [], 0
    ik0, ok0, s0 = env.arm.ik_calls, env.arm.ik_ok, env.arm.ik_seconds
    for s in seeds:
        obs, _ = env.reset(seed=s)
        while True:
            obs, _, term, trunc, info = env.step(policy(obs))
            n_steps += 1
            if np.isfinite(info.get("pose_error", np.nan)):
                pose_err.append(info["pose_error"])
            if term or trunc:
                break
        succ.append(bool(info["is_success"]))
        dist.append(float(info["distance"]))
    calls = env.arm.ik_calls - ik0
    out = {
        "success": float(np.mean(succ)),
        "episodes": len(seeds),
        "median_final_distance_mm": 1e3 * float(np.median(dist)),
        "p95_final_distance_mm": 1e3 * float(np.percentile(dist, 95)),
        "within": {
            f"{int(t * 1e3)}mm": float(np.mean(np.asarray(dist) < t))
            for t in (0.005, 0.01, 0.02, 0.05)
        },
        "ik_solve_rate": (env.arm.ik_ok - ok0) / max(calls, 1),
        "ik_mean_ms": 1e3 * (env.arm.ik_seconds - s0) / max(calls, 1),
    }
    if pose_err:
        e = 1e3 * np.asarray(pose_err)
        out.update(
            {
                "aruco_pose_error_median_mm": float(np.median(e)),
                "aruco_pose_error_p95_mm": float(np.percentile(e, 95)),
                "aruco_measurements": int(len(e)),
                "marker_seen_fraction": round(len(e) / max(n_steps, 1), 3),
            }
        )
    return out


def ours(task: str, env, ckpt_path: str | None, seeds: list[int]) -> dict:
    path = ckpt_path or str(shipped_checkpoint("sac_her", task))
    ck = load_checkpoint(path, learner="sac_her", phase=task, obs_layout=obs_layout_of(env))
    cfg = SacHerConfig(**ck.config)
    learner = SacHer(cfg, ck.obs_layout, np.random.default_rng(0))
    learner.load_state_dict(ck.weights)
    res = score(lambda o: learner.act(o, explore=False), env, seeds)
    res.update(
        {
            "checkpoint": path,
            "train_steps": ck.metrics.get("steps"),
            "workers": ck.extra.get("trainer", {}).get("workers", 1),
            "train_episodes": ck.metrics.get("episodes"),
            "train_wall_s": ck.metrics.get("wall_s"),
        }
    )
    return res


def sb3(
    task: str,
    env,
    steps: int,
    seeds: list[int],
    seed: int,
    entropy: str = "ours",
    milestones: tuple[int, ...] = (),
    held_out_at: tuple[int, ...] = (),
    trainer_eval: int = 20,
    progress_json: str | None = None,
    base: dict | None = None,
) -> dict:
    """Train SB3 SAC + HerReplayBuffer for ``steps`` env steps and score it on ``seeds``.

    At each step count in ``milestones`` (multiples of the 50-step episode) the model is also
    scored, on a second env so the training episode is untouched, on the first
    ``trainer_eval`` eval seeds of our run seed 0 (the episodes of our eval.jsonl): ours at N
    steps beside SB3 at N steps; at those also in ``held_out_at`` (and at ``steps``) on
    ``seeds`` too. Each milestone is written to ``progress_json`` as it
    comes (with ``base``), so a run cut by the clock still leaves its figures.
    """
    import torch
    from stable_baselines3 import SAC, HerReplayBuffer
    from stable_baselines3.common.callbacks import BaseCallback

    from hybrid_nav.fileio import atomic_write_json

    torch.set_num_threads(1)
    cfg = SacHer.default_config(task)  # the same entropy target as our run of this task
    ent = (
        {"ent_coef": f"auto_{cfg.alpha0}", "target_entropy": cfg.target_entropy}
        if entropy == "ours"
        else {"ent_coef": "auto"}
    )
    model = SAC(
        "MultiInputPolicy",
        env,
        learning_rate=1e-3,
        buffer_size=1_000_000,
        batch_size=256,
        gamma=0.99,
        tau=0.005,
        learning_starts=1000,
        train_freq=1,
        gradient_steps=1,
        **ent,
        policy_kwargs={"net_arch": [256, 256]},
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
        seed=seed,
        verbose=0,
        device="cpu",
    )
    policy = lambda o: model.predict(o, deterministic=True)[0]  # noqa: E731
    t0, c0 = time.perf_counter(), time.process_time()
    at: dict[str, dict] = {}
    eval_env = make_env(task, env_id=ENV_IDS[task]) if milestones else None
    train_eval_seeds = [episode_seed(0, EVAL_SEED_OFFSET + i) for i in range(trainer_eval)]

    class Milestones(BaseCallback):
        def _on_step(self) -> bool:
            n = self.num_timesteps
            if n in milestones:
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                row = {
                    "train_wall_s": round(wall, 1),
                    "train_cpu_s": round(cpu, 1),
                    "trainer_eval_seeds": score(policy, eval_env, train_eval_seeds),
                }
                if n in held_out_at or n == steps:
                    row["held_out"] = score(policy, eval_env, seeds)
                at[str(n)] = row
                print(
                    f"sb3 at {n} steps: held-out "
                    f"{row.get('held_out', {}).get('success', float('nan')):.2f}, "
                    f"trainer eval {row['trainer_eval_seeds']['success']:.2f} "
                    f"(cpu {cpu:.0f} s, wall {wall:.0f} s)",
                    file=sys.stderr,
                    flush=True,
                )
                if progress_json:
                    atomic_write_json(
                        progress_json, {**(base or {}), "sb3_at": at, "sb3_entropy": ent}
                    )
            return True

    model.learn(total_timesteps=steps, callback=Milestones() if milestones else None)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if eval_env is not None:
        eval_env.close()
    if str(steps) in at:
        res = dict(at[str(steps)]["held_out"])
    else:
        res = score(policy, env, seeds)
    res.update(
        {
            "train_steps": steps,
            "train_wall_s": round(wall, 1),
            "train_cpu_s": round(cpu, 1),
            "entropy": ent,
        }
    )
    if at:
        res["at"] = at
    return res


def series(
    task: str, paths: list[str], seeds: list[int], out_json: str | None, base: dict
) -> list[dict]:
    """:func:`ours` on each checkpoint in ``paths`` (sorted by training episodes): one row
    each with the run's episodes, env steps and wall seconds at that checkpoint."""
    from hybrid_nav.fileio import atomic_write_json

    def episodes_of(path: str) -> int:
        return int(load_checkpoint(path, learner="sac_her", phase=task).metrics["episodes"])

    rows: list[dict] = []
    env = None
    for path in sorted(paths, key=episodes_of):
        if env is None:
            env = make_env(task, env_id=push_env_id(path) if task == "push" else ENV_IDS[task])
        res = ours(task, env, path, seeds)
        rows.append(res)
        print(
            f"series {path}: {res['train_episodes']} episodes, {res['train_steps']} steps, "
            f"{res['train_wall_s']:.0f} s: {res['success']:.2f}",
            file=sys.stderr,
            flush=True,
        )
        if out_json:
            atomic_write_json(out_json, {**base, "series": rows})
    if env is not None:
        env.close()
    return rows


def throughput(run: Path, since: int = 0, until: int | None = None) -> dict:
    """Env steps and updates per wall-clock hour of a training run's episodes ``since`` to
    ``until`` (excluded; None: to the end) from its ``metrics.jsonl`` (wall from the row
    before them, the collectors' start excluded): each row with losses made
    ``updates_per_episode`` updates."""
    import yaml

    cfg = yaml.safe_load((run / "config.yaml").read_text())
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines() if line]
    new = [r for r in rows if r["episode"] >= since and (until is None or r["episode"] < until)]
    before = [r for r in rows if r["episode"] < since]
    w0 = before[-1]["wall_s"] if before else 0.0
    hours = (new[-1]["wall_s"] - w0) / 3600
    steps = sum(r["steps"] for r in new)
    updates = cfg["config"]["updates_per_episode"] * sum("q_loss" in r for r in new)
    out = {
        "run": str(run),
        "workers": cfg.get("workers", 1),
        "episodes": len(new),
        "first_episode": since,
        "wall_s": round(hours * 3600, 1),
        "env_steps": steps,
        "updates": updates,
        "episodes_per_hour": round(len(new) / hours),
        "env_steps_per_hour": round(steps / hours),
        "updates_per_hour": round(updates / hours),
    }
    # steady state: from the end of the first round (the actors' imports and envs) on
    n = int(out["workers"])
    if len(new) > 2 * n:
        later = new[n:]
        h2 = (later[-1]["wall_s"] - new[n - 1]["wall_s"]) / 3600
        out["after_first_round"] = {
            "episodes": len(later),
            "wall_s": round(h2 * 3600, 1),
            "episodes_per_hour": round(len(later) / h2),
            "env_steps_per_hour": round(sum(r["steps"] for r in later) / h2),
            "updates_per_hour": round(
                cfg["config"]["updates_per_episode"] * sum("q_loss" in r for r in later) / h2
            ),
        }
    return out


def plot_series(rows: list[dict], refs: dict[str, list[dict]], png: str, title: str) -> None:
    """Held-out success against wall-clock hours and env steps (one curve per series)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hybrid_nav.fileio import save_figure_png

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    main = f"--workers {rows[-1].get('workers', 1)} (this run)" if rows else "this run"
    for i, (label, rs) in enumerate({main: rows, **refs}.items()):
        xs_h = [r["train_wall_s"] / 3600 for r in rs]
        xs_k = [r["train_steps"] / 1000 for r in rs]
        ys = [r["within"]["10mm"] for r in rs]
        ax1.plot(xs_h, ys, "o-", color=f"C{i}", label=label)
        ax2.plot(xs_k, ys, "o-", color=f"C{i}", label=label)
    for ax in (ax1, ax2):
        ax.axhline(0.9, color="0.5", ls=":", lw=1)
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    ax1.axvline(2.0, color="0.5", ls=":", lw=1)
    ax1.set_xlabel("training wall-clock (h)")
    ax2.set_xlabel("env steps (k)")
    ax1.set_ylabel("held-out success within 1 cm")
    ax1.legend(fontsize=8, loc="upper left")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    save_figure_png(fig, png)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--task", choices=sorted(ENV_IDS), default="reach")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=12345)
    ap.add_argument("--checkpoint", default=None)
    ap.add_argument(
        "--trainer-eval-seeds",
        type=int,
        default=None,
        metavar="RUN_SEED",
        help="score on the trainer's own held-out eval seeds of a run with this "
        "seed (the episodes of its eval.jsonl) instead of --seed's: to put "
        "SB3 at N steps beside our eval.jsonl row at N steps",
    )
    ap.add_argument("--sb3", action="store_true", help="also train and score SB3 SAC + HER")
    ap.add_argument(
        "--sb3-steps", type=int, default=None, help="SB3 training steps (default: as many as ours)"
    )
    ap.add_argument(
        "--sb3-entropy",
        choices=("ours", "auto"),
        default="ours",
        help="SB3's entropy settings: ours (target -9, alpha0 0.01) or SB3's auto",
    )
    ap.add_argument(
        "--sb3-from",
        default=None,
        help="take the 'sb3' entry of an earlier run's JSON instead of retraining",
    )
    ap.add_argument("--sb3-only", action="store_true", help="train and score SB3 only")
    ap.add_argument(
        "--sb3-at",
        default="",
        metavar="N,N,...",
        help="also score SB3 at these step counts (multiples of 50) on the "
        "held-out seeds and on our trainer's 20 eval seeds",
    )
    ap.add_argument(
        "--sb3-progress",
        default=None,
        metavar="JSON",
        help="write the --sb3-at scores to this file as each one comes",
    )
    ap.add_argument(
        "--sb3-held-out-at",
        default="",
        metavar="N,N,...",
        help="of the --sb3-at step counts, those also scored on the held-out "
        "seeds (always: the last)",
    )
    ap.add_argument(
        "--curve",
        nargs=2,
        metavar=("RUN_DIR", "PNG"),
        default=None,
        help="only draw RUN_DIR's learning curve (metrics.jsonl, eval.jsonl) to PNG",
    )
    ap.add_argument(
        "--marks",
        default="",
        metavar="EP=LABEL;...",
        help="with --curve: labelled vertical lines at these episodes",
    )
    ap.add_argument(
        "--sb3-curve",
        default=None,
        metavar="JSON",
        help="with --curve: SB3's trainer-eval-seed success at each --sb3-at step "
        "count of this JSON (its 'sb3_at' or sb3.at), at episode = steps / 50",
    )
    ap.add_argument(
        "--series",
        default=None,
        metavar="GLOB",
        help="score every checkpoint matching GLOB (a run's kept checkpoints)",
    )
    ap.add_argument(
        "--series-json",
        default=None,
        metavar="JSON",
        help="with --series: write the rows here after each checkpoint",
    )
    ap.add_argument(
        "--series-png",
        default=None,
        metavar="PNG",
        help="with --series (or --series-from): success vs wall time and steps",
    )
    ap.add_argument(
        "--series-from",
        default=None,
        metavar="JSON[,JSON...]",
        help="take the rows from an earlier --series JSON, or from the 'ours' of "
        "bench JSONs of one checkpoint each, instead of scoring",
    )
    ap.add_argument(
        "--series-ref",
        action="append",
        default=[],
        metavar="LABEL=JSON,...",
        help="with --series-png: a second curve from result files (their 'ours')",
    )
    ap.add_argument("--series-title", default="sac_her push", help="with --series-png")
    ap.add_argument(
        "--throughput",
        nargs="+",
        default=None,
        metavar="RUN_DIR[:FROM:TO]",
        help="only report env steps and updates per hour of these runs (of "
        "episodes FROM to TO, excluded, when given)",
    )
    ap.add_argument(
        "--since",
        type=int,
        default=0,
        help="with --throughput: count episodes from this one on (a resumed run)",
    )
    args = ap.parse_args(argv)
    if args.throughput:
        runs = []
        for spec in args.throughput:  # DIR or DIR:FROM:TO (episodes)
            parts = spec.split(":")
            lo = int(parts[1]) if len(parts) > 1 and parts[1] else args.since
            hi = int(parts[2]) if len(parts) > 2 and parts[2] else None
            runs.append(throughput(Path(parts[0]), lo, hi))
        print(json.dumps({"task": args.task, "throughput": runs}, indent=1))
        return 0
    if args.series or args.series_from:
        import glob

        base = {"task": args.task, "held_out_seed": args.seed, "episodes": args.episodes}
        if args.series_from:  # a --series JSON, or bench JSONs of one checkpoint each
            docs = [json.loads(Path(f).read_text()) for f in args.series_from.split(",")]
            rows = (
                docs[0]["series"]
                if len(docs) == 1 and "series" in docs[0]
                else sorted((d["ours"] for d in docs), key=lambda r: r["train_steps"])
            )
            for r in rows:  # the run's --workers, from its checkpoint
                if "workers" not in r and Path(r["checkpoint"]).exists():
                    ck = load_checkpoint(r["checkpoint"], learner="sac_her", phase=args.task)
                    r["workers"] = ck.extra.get("trainer", {}).get("workers", 1)
        else:
            rows = series(
                args.task,
                glob.glob(args.series),
                held_out_seeds(args.seed, args.episodes),
                args.series_json,
                base,
            )
        if args.series_png:
            refs = {}
            for spec in args.series_ref:
                label, files = spec.split("=", 1)
                refs[label] = sorted(
                    (json.loads(Path(f).read_text())["ours"] for f in files.split(",")),
                    key=lambda r: r["train_steps"],
                )
            plot_series(rows, refs, args.series_png, args.series_title)
        print(json.dumps({**base, "series": rows}, indent=1))
        return 0
    if args.curve:
        from hybrid_nav.neural.train import plot_learning_curve

        run, png = Path(args.curve[0]), Path(args.curve[1])
        rows = [
            [json.loads(line) for line in (run / name).read_text().splitlines() if line]
            for name in ("metrics.jsonl", "eval.jsonl")
        ]
        marks = {int(k): v for k, v in (m.split("=", 1) for m in args.marks.split(";") if m)}
        extra = None
        if args.sb3_curve:
            d = json.loads(Path(args.sb3_curve).read_text())
            at = d.get("sb3_at") or d["sb3"]["at"]
            ns = sorted(at, key=int)
            extra = {
                "SB3 SAC + HER, same eval seeds": (
                    [int(n) / 50 for n in ns],
                    [at[n]["trainer_eval_seeds"]["success"] for n in ns],
                )
            }
        plot_learning_curve(
            rows[0],
            rows[1],
            png,
            f"sac_her on {args.task} ({sum(m['steps'] for m in rows[0])} steps)",
            window=20,
            marks=marks,
            extra_evals=extra,
        )
        print(json.dumps({"curve": str(png), "episodes": len(rows[0]), "evals": rows[1]}))
        return 0
    env_id = ENV_IDS[args.task]
    if args.task == "push" and not args.sb3_only:
        env_id = push_env_id(args.checkpoint)
    ENV_IDS[args.task] = env_id  # SB3's scoring env is the same
    env = make_env(args.task, env_id=env_id)
    seeds = held_out_seeds(args.seed, args.episodes)
    out = {"task": args.task, "env": env_id, "held_out_seed": args.seed}
    if args.trainer_eval_seeds is not None:
        seeds = [
            episode_seed(args.trainer_eval_seeds, EVAL_SEED_OFFSET + i)
            for i in range(args.episodes)
        ]
        out["held_out_seed"] = f"trainer eval seeds of run seed {args.trainer_eval_seeds}"
    if not args.sb3_only:
        out["ours"] = ours(args.task, env, args.checkpoint, seeds)
    if args.sb3_from:
        prev = json.loads(Path(args.sb3_from).read_text())
        if prev.get("task") != args.task or prev.get("held_out_seed") != args.seed:
            raise SystemExit(f"{args.sb3_from}: another task or held-out seed")
        out["sb3"] = {**prev["sb3"], "from": args.sb3_from}
    elif args.sb3 or args.sb3_only:
        steps = args.sb3_steps or int(out["ours"]["train_steps"])
        milestones = tuple(int(x) for x in args.sb3_at.split(",") if x)
        out["sb3"] = sb3(
            args.task,
            env,
            steps,
            seeds,
            seed=0,
            entropy=args.sb3_entropy,
            milestones=milestones,
            progress_json=args.sb3_progress,
            held_out_at=tuple(int(x) for x in args.sb3_held_out_at.split(",") if x),
            base={k: out[k] for k in ("task", "env", "held_out_seed")},
        )
    env.close()
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
