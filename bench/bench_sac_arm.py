"""Stable-Baselines3 SAC peers of ``cacla`` on the arm (issue #9 item 6): the same task, the same
reward the CACLA learner sees (and its bootstrapping at a trial's end), the same env-step budget.

Subcommands (each prints one JSON object on stdout and, with ``--out``, writes it there):

* ``reach``: SAC on ``hybrid_nav/ThesisReach-v0`` (random goals in Table 5.5's square, physics),
  trained on CACLA's own reward: :meth:`hybrid_nav.neural.cacla.Cacla.net_rewards` of the reach
  defaults with one network (reward (4.3) with the distance, failure and pain terms in
  centimetres, ``reward_scale`` 100, plus the joint-limit punishment). ``--steps`` defaults to
  the shipped CACLA reach checkpoint's physics steps; its FK pre-training steps (physics-free,
  a mode SB3 has no use of) are reported beside them, not added. ``--gamma`` (default SB3's
  0.99; CACLA uses 0.5). Scored as ``bench_cacla.py reach`` scores CACLA: the greedy policy on
  ``--points`` held-out goals (``episode_seed(seed, 2e6 + i)``), within 2 cm and 4 cm.
* ``grasp``: SAC on ``hybrid_nav/ThesisGrasp-v0`` (reward (4.4), table touch -1 and ends, 250
  steps of 50 ms), CACLA's grasp reward with one network (for the grasp, reward (4.4) as the
  task gives it), ``--steps`` env steps (default 20k), then the greedy policy on held-out
  placements ``--eval-seed`` .. + ``--episodes`` - 1 (default 1000-1049): lift-and-hold (5 cm,
  1 s: the tree's success, which ends the episode) and touch (both finger pads on the can at any
  step: the thesis's). ``--reflex``: cacla's symbolic gripper reflex (``grasp_reflex``, when the
  learner has it) sets the gripper command in training and test, as it does for cacla.

Both wrap the env only to swap the reward (and a terminal end for a bootstrapped one, as CACLA
has it); observations and actions are the task's. Training
draws its episodes from ``episode_seed(seed, i)`` (i < 10^6: never an evaluation seed). CPU
seconds are this process's (``resource``), torch on 1 thread.

    python bench/bench_sac_arm.py reach --points 100 --out results/cacla_reach_sac_peer.json
    python bench/bench_sac_arm.py grasp --steps 20000 --out results/cacla_grasp_sac_peer.json
"""

from __future__ import annotations

import argparse
import resource
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from hybrid_nav.neural.cacla import Cacla
from hybrid_nav.neural.checkpoint import load_checkpoint, shipped_checkpoint
from hybrid_nav.neural.train import episode_seed
from hybrid_nav.rollout import Step, rollout_episode
from hybrid_nav.runner.peers import peer_policy, train_peer
from hybrid_nav.runner.results import Clock, emit, script_argv
from hybrid_nav.tasks import make_env

torch.set_num_threads(1)
REACH_ID = "hybrid_nav/ThesisReach-v0"
GRASP_ID = "hybrid_nav/ThesisGrasp-v0"


def cpu_seconds() -> float:
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


class CaclaReward(gym.Wrapper):
    """The task with the reward a one-network CACLA learner of ``task``'s defaults trains on
    (:meth:`Cacla.net_rewards`: the reward parts, ``reward_scale``, the pain punishment) and
    its TD target (a trial's end bootstraps, ``fail_bootstrap``), and training episodes
    seeded from ``episode_seed(seed, i)``."""

    def __init__(self, env: Any, task: str, seed: int, reflex: bool = False) -> None:
        super().__init__(env)
        cfg = Cacla.default_config(task).replace(networks=1)
        self.rule = Cacla(cfg, list(env.unwrapped.obs_layout), np.random.default_rng(0))
        self.seed, self.episodes = seed, 0
        self.reflex = reflex
        if reflex and getattr(self.rule, "_reflex", None) is None:
            raise SystemExit("--reflex: this cacla has no grasp reflex (grasp_reflex)")
        self._obs: np.ndarray | None = None

    def reset(self, **kwargs: Any) -> Any:
        kwargs.setdefault("seed", episode_seed(self.seed, self.episodes))
        self.episodes += 1
        self._obs, info = self.env.reset(**kwargs)
        return self._obs, info

    def step(self, action: np.ndarray) -> Any:
        if self.reflex:
            # cacla's symbolic gripper reflex decides the gripper, as it does for cacla
            action = np.array(action, dtype=np.float32)
            action[-1] = -1.0 if self.rule._reflex_closes(np.asarray(self._obs)) else 1.0
        obs, reward, term, trunc, info = self.env.step(action)
        self._obs = obs
        r = float(self.rule.net_rewards(reward, obs, info)[0])
        if term and not self.rule.config.fail_bootstrap:
            return obs, r, True, trunc, info
        # CACLA bootstraps gamma V(s') at every end of a trial (``fail_bootstrap``: with a
        # reward negative on every step, a terminal failure is the cheapest way out, and SAC
        # trained with it crashed into the table in 100 of 100 test trials): a truncation
        # is how SB3 is told to bootstrap
        return obs, r, False, trunc or term, info


def train_sac(env: Any, steps: int, seed: int, gamma: float) -> tuple[Any, dict]:
    peer = train_peer("SAC", env, steps, seed, threads=None, gamma=gamma)  # threads: at import
    return peer.model, {
        "steps": steps,
        "episodes": env.episodes,
        "gamma": gamma,
        "train_cpu_s": round(peer.cpu_s, 1),
        "train_wall_s": round(peer.wall_s, 1),
    }


def cmd_reach(args: argparse.Namespace) -> dict:
    from bench_cacla import held_out_seeds, score

    base = make_env("reach", env_id=REACH_ID)
    ck = load_checkpoint(
        shipped_checkpoint("cacla", "reach"),
        learner="cacla",
        phase="reach",
        obs_layout=base.obs_layout,
    )
    physics = int(ck.metrics["steps"])
    fk = 250 * int(ck.extra.get("trainer", {}).get("pretrain", {}).get("pretrain_trials", 0))
    steps = args.steps or physics
    env = CaclaReward(base, "reach", args.seed)
    model, train = train_sac(env, steps, args.seed, args.gamma)
    out = score(
        lambda o: model.predict(o, deterministic=True)[0],
        base,
        held_out_seeds(args.seed, args.points),
    )
    out.update(
        {
            "learner": f"SB3 SAC (MlpPolicy, defaults, gamma {args.gamma})",
            "task": REACH_ID + ", random goals, physics",
            "reward": "cacla's: Cacla.net_rewards, reach defaults (reward_scale 100, pain), "
            "1 network",
            "training": train,
            "cacla_budget": {
                "physics_steps": physics,
                "fk_steps": fk,
                "note": "SAC gets the physics steps; CACLA's FK pre-training "
                "steps are not added (physics-free)",
            },
            "seeds": f"episode_seed({args.seed}, 2e6 + i), i < {args.points} (held out)",
        }
    )
    base.close()
    return out


def grasp_score(model: Any, env: Any, seeds: list[int]) -> dict:
    """Greedy episodes (the shared rollout) on held-out placements: lift-and-hold (ends the
    episode) and touch at any step."""
    lift, touch, fails, closest = [], [], 0, []
    for s in seeds:
        seen = {"touched": False, "near": np.inf}

        def observe(step: Step, seen=seen) -> None:
            seen["touched"] |= bool(step.info["touch_success"])
            g = step.info["privileged"]
            seen["near"] = min(
                seen["near"], float(np.linalg.norm(np.asarray(g["ee"]) - np.asarray(g["can"])))
            )

        info = rollout_episode(peer_policy(model), env, s, on_step=observe).info
        lift.append(bool(info["lift_success"]))
        touch.append(seen["touched"])
        fails += int(bool(info.get("surface_contact")))
        closest.append(seen["near"])
    return {
        "episodes": len(seeds),
        "lift_hold_rate": float(np.mean(lift)),
        "touch_rate": float(np.mean(touch)),
        "surface_failures": fails,
        "median_closest_ee_can_cm": float(np.median(closest) * 100),
    }


def cmd_grasp(args: argparse.Namespace) -> dict:
    base = make_env("grasp", env_id=GRASP_ID)
    env = CaclaReward(base, "grasp", args.seed, reflex=args.reflex)
    model, train = train_sac(env, args.steps, args.seed, args.gamma)
    seeds = list(range(args.eval_seed, args.eval_seed + args.episodes))
    out = grasp_score(model, env, seeds)
    out.update(
        {
            "learner": f"SB3 SAC (MlpPolicy, defaults, gamma {args.gamma})"
            + (" + cacla's gripper reflex" if args.reflex else ""),
            "task": GRASP_ID + " (defaults: success lift, 250 steps)",
            "reward": "cacla's grasp reward (Cacla.net_rewards, grasp defaults), 1 network",
            "training": train,
            "seeds": f"{seeds[0]}-{seeds[-1]} (held out)",
        }
    )
    base.close()
    return out


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("reach")
    r.add_argument("--steps", type=int, help="default: the shipped CACLA run's physics steps")
    r.add_argument("--points", type=int, default=100)
    g = sub.add_parser("grasp")
    g.add_argument("--steps", type=int, default=20_000)
    g.add_argument("--episodes", type=int, default=50)
    g.add_argument("--eval-seed", type=int, default=1000)
    g.add_argument(
        "--reflex",
        action="store_true",
        help="cacla's symbolic gripper reflex drives the gripper (train and test)",
    )
    for s in (r, g):
        s.add_argument("--seed", type=int, default=1)
        s.add_argument("--gamma", type=float, default=0.99)
        s.add_argument("--out", type=Path, help="also write the JSON here")
    args = ap.parse_args(argv)
    out = {"reach": cmd_reach, "grasp": cmd_grasp}[args.cmd](args)
    if args.cmd == "reach":
        from bench_cacla import held_out_seeds

        seeds = held_out_seeds(args.seed, args.points)
    else:
        seeds = list(range(args.eval_seed, args.eval_seed + args.episodes))
    emit(out, seeds, clock, args.out, argv=script_argv(__file__, argv), indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
