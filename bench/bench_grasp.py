"""Grasp benchmark: a classical grasp controller in ``hybrid_nav/Grasp-v0`` over seeded can
placements.

Episode ``i`` resets the env with ``seed = base_seed + i`` (the can at
``world.random_can_offset``, within reach of the docked arm, clear of any clutter) and gives the
controller ``numpy.random.default_rng(seed)``. ``--controller ik`` (default) perceives the can
and the clutter with its wrist depth camera; ``ik_oracle`` plans on the true scene. Prints one
JSON object on stdout; for ``ik`` it includes the can pose error against ground truth.

    python bench/bench_grasp.py --episodes 50 --seed 1000 --scenario scenarios/clutter.yaml

``--start look`` starts each episode with the arm at the look pose, as ``Grasp-v0`` registered
(what ``hybrid-nav eval grasp`` runs); the default ``stow`` starts it stowed. ``--json PATH``
also writes the JSON there (atomically).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import yaml

from hybrid_nav.controllers.base import context_for, make_controller
from hybrid_nav.controllers.ik_grasp import can_in_arm_base
from hybrid_nav.rollout import Step, rollout_episode
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.scenario import load_scenario
from hybrid_nav.tasks.arm import GraspEnv, blocking_layout


def arm_touches(world) -> list[str]:
    """Ground truth, for the figure: what the arm (links 1-7, hand, fingers) touches other than
    the can: clutter, the table, the landmark and its hood."""
    from hybrid_nav.sim.arm_contacts import arm_links, bodies_touched

    b = world.bodies
    named = [("clutter", x) for x in b.clutter] + [("table", b.table), ("landmark", b.landmark)]
    named += [("hood", x) for x in b.landmark_hood]
    hit = set(bodies_touched(world.robot, arm_links(world.robot), [x for _, x in named]))
    return sorted({name for name, body in named if body in hit})


def run_episode(env: GraspEnv, ctl, seed: int, can_offset=None) -> dict:
    """One seeded episode (:func:`hybrid_nav.rollout.rollout_episode`); the controller plans
    at reset and then drives the env, until it is done or has failed (no step when it failed
    at reset)."""
    # the can's true position (arm base frame; for the figure only) when the controller made
    # its first estimate and its latest one (the docked base may shift as the arm moves)
    truth: dict = {"first": None, "seen": None, "last": None, "t0": 0.0, "steps": 0}
    touched: set[str] = set()
    max_lift = [0.0]

    def act(obs):
        action = ctl.act(obs)
        now = getattr(ctl, "perceived_can", None)
        if now is not None and now is not truth["last"]:
            truth["seen"] = can_in_arm_base(env.unwrapped.world)  # the current base frame
            truth["first"] = truth["seen"] if truth["first"] is None else truth["first"]
            truth["last"] = now
        return action

    def observe(step: Step) -> None:
        truth["steps"] += 1
        touched.update(arm_touches(env.unwrapped.world))
        max_lift[0] = max(max_lift[0], step.info["lift"])

    def reset(_obs, _info) -> None:
        ctl.reset(context_for(ctl, np.random.default_rng(seed), env.unwrapped.world))
        truth["t0"] = time.perf_counter()  # execution: after the controller's reset

    options = {"can_offset": can_offset} if can_offset else None
    ep = rollout_episode(
        act,
        env,
        seed,
        reset_options=options,
        on_reset=reset,
        on_step=observe,
        stop_at_reset=True,
        # no step once the controller has failed (at reset too); done only after a step
        stop=lambda _info: ctl.failure is not None or (truth["steps"] > 0 and ctl.done),
    )
    info = ep.info if ep.steps else {"is_success": False, "lift": 0.0}
    seen = getattr(ctl, "perceived_can", None)
    err = (
        float(np.linalg.norm(seen - truth["seen"]))
        if seen is not None and truth["seen"] is not None
        else None
    )
    first = getattr(ctl, "first_look_can", None)
    err1 = (
        float(np.linalg.norm(first - truth["first"]))
        if first is not None and truth["first"] is not None
        else None
    )
    return {
        "seed": seed,
        "success": bool(info["is_success"]),
        "failure": ctl.failure,
        "arm_touched": sorted(touched),
        "can_error_m": err,
        "first_look_error_m": err1,
        "look_again_points": getattr(ctl, "look_again_points", 0),
        "steps": ep.steps,
        "sim_seconds": ep.steps / 20.0,
        "max_lift": max_lift[0],
        "exec_wall_s": time.perf_counter() - truth["t0"],
        "can_offset": env.can_offset,
        "ik_ms_all": list(ctl.stats.ik_solve_ms),
        **ctl.stats.as_dict(),
    }


def _median_mm(values: list) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.median(v) * 1e3) if v else None


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--per-episode", action="store_true", help="include every episode")
    ap.add_argument("--controller", default="ik", choices=("ik", "ik_oracle"))
    ap.add_argument("--scenario", default=None, help="scenario whose world to use (clutter)")
    ap.add_argument(
        "--layout",
        default="blocking",
        choices=("blocking", "fixed"),
        help="with clutter: 'blocking' re-places it around each episode's can "
        "(clutter[0] between the arm and the can: tasks.arm.blocking_layout); "
        "'fixed' keeps the scenario's clutter and samples the can clear of it",
    )
    ap.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a controller parameter (IKGraspConfig field), as a scenario's "
        "`grasp: {name: ik, KEY: VALUE}` sets it; repeatable",
    )
    ap.add_argument(
        "--start",
        default="stow",
        choices=("stow", "look"),
        help="the arm at reset: stowed, or at the look pose (Grasp-v0's default, "
        "as `hybrid-nav eval grasp` runs it)",
    )
    ap.add_argument("--json", default=None, metavar="PATH", help="also write the JSON here")
    args = ap.parse_args(argv)
    spec = load_scenario(args.scenario).world if args.scenario else None
    blocking = spec is not None and bool(spec.clutter) and args.layout == "blocking"
    params = {}
    for kv in args.param:
        key, _, val = kv.partition("=")
        params[key] = yaml.safe_load(val)
    ctl = make_controller("grasp", args.controller, **params)

    def episode(seed: int) -> dict:
        if not blocking:
            return run_episode(env, ctl, seed)
        world, can = blocking_layout(spec, np.random.default_rng(seed))
        one = GraspEnv(world_spec=world, start=args.start)
        try:
            return run_episode(one, ctl, seed, can_offset=can) | {
                "clutter": [list(c.offset) for c in world.clutter]
            }
        finally:
            one.close()

    env = GraspEnv(world_spec=spec, start=args.start)  # ik looks for itself
    run_episode(env, ctl, 10**6)  # warm-up (imports, caches); not counted
    t0 = time.perf_counter()
    eps = [episode(args.seed + i) for i in range(args.episodes)]
    wall = time.perf_counter() - t0
    env.close()
    ok = [e for e in eps if e["failure"] is None]
    ik_ms = [m for e in eps for m in e.pop("ik_ms_all")]

    def med(key: str, rows: list[dict]) -> float:
        return float(np.median([r[key] for r in rows])) if rows else float("nan")

    errs = np.array([e["can_error_m"] for e in eps if e["can_error_m"] is not None])
    kinds = [k for e in eps for k in ("direct",) * e["plans_direct"] + ("rrt",) * e["plans_rrt"]]
    per_plan = [t for e in eps for t in e["plan_query_seconds"]]
    per_plan_cpu = [t for e in eps for t in e["plan_query_cpu_seconds"]]
    checks = [k for e in eps for k in e["plan_checks"]]
    out = {
        "controller": args.controller,
        "params": params,
        "scenario": args.scenario,
        "layout": args.layout if blocking else "fixed",
        "start": args.start,
        "seeds": [args.seed, args.seed + args.episodes - 1],
        "episodes": len(eps),
        "success_rate": float(np.mean([e["success"] for e in eps])),
        "plan_found_rate": len(ok) / len(eps),
        "arm_contact_rate": float(np.mean([bool(e["arm_touched"]) for e in eps])),
        "success_without_contact_rate": float(
            np.mean([e["success"] and not e["arm_touched"] for e in eps])
        ),
        "failures": {
            f: sum(e["failure"] == f for e in eps)
            for f in sorted({str(e["failure"]) for e in eps if e["failure"]})
        },
        "median_plan_s": med("plan_seconds", ok),
        "median_plan_cpu_s": med("plan_cpu_seconds", ok),
        "p90_plan_s": float(np.percentile([e["plan_seconds"] for e in ok], 90)) if ok else None,
        "max_plan_s": max((e["plan_seconds"] for e in ok), default=None),
        "p90_plan_cpu_s": (
            float(np.percentile([e["plan_cpu_seconds"] for e in ok], 90)) if ok else None
        ),
        "median_plan_per_query_s": float(np.median(per_plan)) if per_plan else None,
        "median_plan_per_query_cpu_s": float(np.median(per_plan_cpu)) if per_plan else None,
        "median_checks_per_query": float(np.median(checks)) if checks else None,
        "dense_repairs": int(sum(e["dense_repairs"] for e in eps)),
        "checks_by_phase": {
            k: int(sum(e["check_phases"].get(k, 0) for e in eps))
            for k in ("direct", "rrt", "simplify", "dense")
        },
        "median_rrt_s": med("rrt_seconds", ok),
        "median_simplify_s": med("simplify_seconds", ok),
        "median_reset_s": med("total_seconds", eps),
        "ik_solve_rate": float(
            np.sum([e["ik_solve_rate"] * e["ik_calls"] for e in eps])
            / max(1, sum(e["ik_calls"] for e in eps))
        ),
        "median_ik_ms": float(np.median(ik_ms)),
        "median_pregrasp_ik_ms": med("median_pregrasp_ik_ms", eps),
        "median_cartesian_ik_ms": med("median_cartesian_ik_ms", eps),
        "median_pregrasp_ik_cpu_ms": med("median_pregrasp_ik_cpu_ms", eps),
        "median_cartesian_ik_cpu_ms": med("median_cartesian_ik_cpu_ms", eps),
        "plans": len(kinds),
        "rrt_plan_share": kinds.count("rrt") / len(kinds) if kinds else 0.0,
        "can_error_median_mm": float(np.median(errs) * 1e3) if len(errs) else None,
        "can_error_p95_mm": float(np.percentile(errs, 95) * 1e3) if len(errs) else None,
        "first_look_error_median_mm": _median_mm([e["first_look_error_m"] for e in eps]),
        "p90_ik_ms": float(np.percentile(ik_ms, 90)),
        "median_ik_calls": med("ik_calls", eps),
        "median_candidates_tried": med("candidates_tried", eps),
        "median_collision_checks": med("collision_checks", eps),
        "median_sim_seconds": med("sim_seconds", eps),
        "median_max_lift_m": med("max_lift", eps),
        "mean_exec_wall_s": float(np.mean([e["exec_wall_s"] for e in eps])),
        "mean_sim_seconds": float(np.mean([e["sim_seconds"] for e in eps])),
        "failed_seeds": {
            str(e["seed"]): e["failure"] or f"max lift {e['max_lift']:.3f} m"
            for e in eps
            if not e["success"]
        },
        "wall_seconds": wall,
    }
    if args.per_episode:
        out["per_episode"] = eps
    emit(
        out, [e["seed"] for e in eps], clock, args.json, argv=script_argv(__file__, argv), indent=1
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
