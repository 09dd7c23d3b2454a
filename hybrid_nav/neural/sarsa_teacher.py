"""Teacher trials of the SARSA dock learner's supervised variant (spec section C.6).

The teacher is the dock phase's ``scripted`` controller, built by name from the controller
registry (the learner imports no controller's module). It sees every control step of a trial;
at each decision of the learner (a state change after ``min_hold`` steps, ``max_hold`` steps or
a finished sidestep) its command, quantised to the learner's six actions, is performed. Each
trial runs through :func:`hybrid_nav.rollout.rollout_episode`.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np

from hybrid_nav.controllers.base import Controller, context_for, make_controller
from hybrid_nav.neural.base import Transition
from hybrid_nav.rollout import Step, rollout_episode

if TYPE_CHECKING:
    from hybrid_nav.neural.sarsa import SarsaDocking

TEACHER = ("dock", "scripted")
"""(phase, name) of the teacher controller in the controller registry."""


class _Trial:
    """One teacher trial's hooks and policy: the learner performs its action being held, the
    teacher picks the next one at each decision; the learning steps are recorded."""

    def __init__(self, learner: SarsaDocking, teacher: Controller, env: Any, seed: int) -> None:
        self.learner, self.teacher, self.env, self.seed = learner, teacher, env, seed
        self.steps: list[tuple] = []
        self.idx, self.held, self.a = 0, 0, 0
        self.s = np.zeros(0)
        self.o = np.zeros(0)

    def on_reset(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        lrn = self.learner
        self.teacher.reset(
            context_for(
                self.teacher, np.random.default_rng(self.seed), getattr(self.env, "world", None)
            )
        )
        self.idx, self.held = lrn.state_index(obs), 0
        self.s, self.a = lrn.activation(obs, self.idx), lrn._teach(self.teacher.act(obs))
        self.o = np.asarray(obs, dtype=float)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.learner.command(self.a, obs, self.held)

    def on_step(self, step: Step) -> None:
        lrn = self.learner
        lrn.teacher_steps += 1
        self.held += 1
        t = Transition(
            step.obs, np.zeros(2), 0.0, step.next_obs, step.terminated, step.truncated, step.info
        )
        obs = step.next_obs
        command = self.teacher.act(obs)  # the teacher sees every step
        if step.terminated or step.truncated:
            if step.terminated:
                self.steps.append(
                    (self.s, self.a, lrn.reward(t), None, True, self.o, None, self.idx, -1)
                )
            return
        idx2 = lrn.state_index(obs)
        if lrn._ends(idx2 != self.idx, self.held, self.a):
            s2, o2 = lrn.activation(obs, idx2), np.asarray(obs, dtype=float)
            self.steps.append(
                (self.s, self.a, 0.0, s2, idx2 != self.idx, self.o, o2, self.idx, idx2)
            )
            self.s, self.a, self.idx, self.held, self.o = s2, lrn._teach(command), idx2, 0, o2


def record_teacher(learner: SarsaDocking, env: Any, n: int) -> tuple[list[list[tuple]], int]:
    """Run the teacher trials ``learner`` has not finished yet, up to ``n``.

    Args:
        learner: the SARSA dock learner (its generator draws each trial's seed; a stopped run's
            finished trials, ``learner._teacher``, are kept).
        env: a Dock-v0 env.
        n: the number of trials in all.

    Returns:
        (the trials, each a list of learning steps (s, a, r, s2 or None, moved, obs, obs2 or
        None, state, next state); how many of them the task scored a success).
    """
    teacher = make_controller(*TEACHER)
    cpu0 = time.process_time()
    trials: list[list[tuple]] = []
    successes = 0
    if learner._teacher is not None:  # resumed: the trials a stopped run finished
        trials, successes = list(learner._teacher[0]), int(learner._teacher[1]["successes"])
    for _ in range(len(trials), n):
        seed = int(learner.rng.integers(2**31))
        trial = _Trial(learner, teacher, env, seed)
        episode = rollout_episode(trial, env, seed, on_reset=trial.on_reset, on_step=trial.on_step)
        successes += int(bool(episode.info.get("is_success", False)))
        trials.append(trial.steps)
        learner._teacher = (
            trials,
            {
                "trials": len(trials),
                "successes": successes,
                "rng": learner.rng.bit_generator.state,
                "teacher_steps": learner.teacher_steps,
                "cpu_s": learner.cpu_s + time.process_time() - cpu0,
            },
        )
    return trials, successes
