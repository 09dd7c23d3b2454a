"""Falsification: search the world sampler's parameters and the faults for worlds where a
scenario's tree and controllers fail, minimise each failing world and write it as a scenario.

``falsify(scenario, budget, seed, out)`` (the CLI's ``hybrid-nav falsify``):

1. **Search.** Each trial draws a point of the :class:`SearchSpace` (a pydantic model: arena
   side, how many obstacles, distractors and decoys, how near the distractors' hues lie to the
   landmark's, a named or an RGB landmark, sensor noise, up to two faults with their kind,
   phase, time, duration and force, and a *layout seed* from which
   :func:`hybrid_nav.sim.sampling.sample_world` places the table, its yaw and every object)
   with Optuna's TPE sampler seeded with ``seed`` (its random start-up trials: 10, or a
   fifth of the search episodes when fewer, at least 3; ``random=True``: Optuna's
   ``RandomSampler``, the same space and budget, for comparison). The point becomes one
   scenario (the base scenario's tree, controllers, success rule, substitutions, plugins and
   limits with the sampled world and faults, checked by :func:`hybrid_nav.scenario.
   parse_scenario`) run for one episode. The objective the sampler maximises is the
   *failure score* (:func:`failure_score`): 1 for a failed episode, else ``0.9 * sim_seconds /
   max_sim_seconds`` (an episode that needed nearly all its time was nearly a time-out), so the
   search has a gradient before its first failure.
2. **Minimise.** The first failing world of each distinct failure (its code and its reason
   with the numbers taken out, :func:`failure_key`) is minimised greedily: each fault, decoy,
   distractor, obstacle and clutter object in turn is removed, then the sensor noise is put
   back to its default, and each removal is kept when the episode (same seed) still fails with
   the same code. The result is 1-minimal in those parts (no single one of them can go) when
   the budget lasts; otherwise it is marked ``partial``.
3. **Reproduce.** The minimised world runs again from its own seed (episode 0 of the written
   scenario, which must fail with the same code, as ``hybrid-nav run FILE`` will) and from the
   next ``reproduce - 1`` episode seeds of that scenario (``hybrid-nav run FILE --episodes
   5``): how often the failure comes back over other start poses and noise.

The budget counts episodes: every search, minimisation and reproduction episode is one.
The first ``search_fraction`` of the budget is search only; after it, a pending failure is
minimised and reproduced before any further search. Outputs in ``out``: ``falsify.json``
(rewritten after every episode: every episode tried with its role, params, seeds, outcome,
failure code, reason and score; the failures; the minimised files), ``failures/NAME.yaml`` (a
scenario ``hybrid-nav validate`` accepts and whose ``hybrid-nav run`` reproduces the failure:
the seed is in the file) with ``failures/NAME.png`` (the path of its reproduction episode from
above, :func:`hybrid_nav.runner.plots.write_top_path`) and the report ``falsify.md``.

Every episode goes through one function, ``run_jobs`` (default :func:`run_jobs_in_process`):
a batch of :class:`EpisodeJob` in, one :class:`EpisodeOutcome` each out, the seam at which an
executor that runs episodes elsewhere is plugged in.

What was taken from the anchors:

* VerifAI (Dreossi et al., CAV 2019): falsification as optimisation over a *semantic feature
  space* (here the sampler's parameters, not pixels) with interchangeable samplers (its
  cross-entropy, Bayesian-optimisation and random samplers: here TPE and random, compared at
  the same budget), a *robustness value* to steer the search (the failure score), and the
  counter-examples kept as a table of the parameters that failed.
* Scenic (Fremont et al., PLDI 2019; Scenic 3's falsification with VerifAI): a counter-example
  is a concrete, re-runnable *scenario* (here a scenario YAML with its seed), and the search
  space is the scenario program's random choices (the sampler's, drawn from the layout seed)
  under hard constraints (the sampled world must pass the same validation a user's file does).
* CARLA ScenarioRunner: failure is judged by *criteria* evaluated on ground truth during and at
  the end of the run, each with a name and a verdict (here the scenario's success rule and the
  tree's failure codes, ``SIM_TIMEOUT`` as its timeout criterion), and a report lists each
  criterion that failed.
"""

from __future__ import annotations

import copy
import json
import math
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field, model_validator

from hybrid_nav.config import Config
from hybrid_nav.scenario import Scenario, parse_scenario

FAULT_KINDS = ("kidnap", "push", "occlude", "camera_dropout")
REMOVABLE = ("faults", "decoys", "distractors", "obstacles", "clutter")
"""What minimisation removes, in this order (world lists and the scenario's ``faults:``)."""
WORKER_DIED = "WORKER_DIED"
"""The executor's code for an episode whose worker died twice: not a failure of the tree."""
FALSIFY_OUTPUTS = ("falsify.json", "falsify.md", "failures/*.yaml", "failures/*.png")


class SearchSpace(Config):
    """The space falsification searches. A ``(low, high)`` pair is a range searched (integers
    inclusive); ``low == high`` fixes the value; a tuple of names is a set of choices."""

    arena_side_m: tuple[float, float] = Field(
        (4.5, 10.0), description="Side of the (square) arena (m)."
    )
    obstacles: tuple[int, int] = Field(
        (0, 6), description="Number of box obstacles asked of the sampler (it places what fits)."
    )
    distractors: tuple[int, int] = Field((0, 4), description="Number of coloured distractors.")
    decoys: tuple[int, int] = Field((0, 2), description="Number of decoy stations.")
    near_hue_p: tuple[float, float] = Field(
        (0.0, 1.0), description="Probability that a distractor takes a hue near the landmark's."
    )
    lookalike_decoy_p: tuple[float, float] = Field(
        (0.0, 0.0), description="Probability that a decoy carries a look-alike plate."
    )
    landmark: tuple[str, ...] = Field(
        ("named", "rgb"),
        description="Landmark colour: a named colour or a random saturated "
        "RGB (drawn from the layout seed).",
    )
    noise_image: tuple[float, float] = Field(
        (0.0, 8.0), description="Cameras' pixel noise (8-bit levels, standard deviation)."
    )
    noise_rays_m: tuple[float, float] = Field(
        (0.0, 0.02), description="Range rays' noise (m, standard deviation)."
    )
    noise_odometry: tuple[float, float] = Field(
        (0.0, 0.04), description="Relative wheel-travel error of the odometry."
    )
    faults: tuple[int, int] = Field((0, 2), description="Number of faults.")
    fault_kinds: tuple[str, ...] = Field(FAULT_KINDS, description="Fault kinds to choose from.")
    fault_phases: tuple[str, ...] = Field(
        ("wander", "approach", "dock", "grasp"), description="Phases a fault is timed from."
    )
    fault_after_s: tuple[float, float] = Field(
        (0.0, 15.0), description="Simulated seconds into the phase when a fault fires."
    )
    fault_duration_s: tuple[float, float] = Field(
        (0.5, 8.0), description="How long an occlusion or camera dropout lasts (s)."
    )
    push_force_n: tuple[float, float] = Field(
        (50.0, 400.0), description="A push's force (N; it lasts 0.2 s)."
    )
    layout_seeds: int = Field(
        1_000_000,
        ge=1,
        description="The layout seed (table pose and yaw, object places, "
        "sizes and colours) is drawn from 0..layout_seeds-1.",
    )

    @model_validator(mode="after")
    def _ranges(self) -> SearchSpace:
        for name in type(self).model_fields:
            value = getattr(self, name)
            if (
                isinstance(value, tuple)
                and len(value) == 2
                and all(isinstance(v, int | float) for v in value)
                and value[0] > value[1]
            ):
                raise ValueError(
                    f"{name}: expected (low, high) with low <= high, got {list(value)}"
                )
            if isinstance(value, tuple) and not value:
                raise ValueError(f"{name}: expected at least one choice")
        if min(self.arena_side_m) < 4.5:
            raise ValueError(
                "arena_side_m: expected sides of at least 4.5 m (the sampler "
                "needs room for the table and its docking area)"
            )
        bad = [k for k in self.fault_kinds if k not in FAULT_KINDS]
        if bad:
            raise ValueError(
                f"fault_kinds: unknown {bad[0]!r}; expected some of {', '.join(FAULT_KINDS)}"
            )
        bad = [k for k in self.landmark if k not in ("named", "rgb")]
        if bad:
            raise ValueError(f"landmark: unknown {bad[0]!r}; expected 'named' and/or 'rgb'")
        return self


class Proposal:
    """Draws a point of a :class:`SearchSpace` through a suggest function (an Optuna trial's
    ``suggest_*``), so the same code serves TPE and random search."""

    def __init__(self, trial: Any, space: SearchSpace) -> None:
        self.trial, self.space = trial, space

    def num(self, name: str, bounds: tuple[float, float], integer: bool = False) -> Any:
        lo, hi = bounds
        if lo == hi:
            return int(lo) if integer else float(lo)
        if integer:
            return int(self.trial.suggest_int(name, int(lo), int(hi)))
        return float(self.trial.suggest_float(name, float(lo), float(hi)))

    def choice(self, name: str, options: Sequence[str]) -> str:
        if len(options) == 1:
            return str(options[0])
        return str(self.trial.suggest_categorical(name, list(options)))

    def draw(self) -> dict[str, Any]:
        """The point as a flat dict of parameters (faults as ``fault_I_*``)."""
        s = self.space
        p: dict[str, Any] = {
            "layout_seed": self.num("layout_seed", (0, s.layout_seeds - 1), integer=True),
            "arena_side_m": self.num("arena_side_m", s.arena_side_m),
            "obstacles": self.num("obstacles", s.obstacles, integer=True),
            "distractors": self.num("distractors", s.distractors, integer=True),
            "decoys": self.num("decoys", s.decoys, integer=True),
            "near_hue_p": self.num("near_hue_p", s.near_hue_p),
            "lookalike_decoy_p": self.num("lookalike_decoy_p", s.lookalike_decoy_p),
            "landmark": self.choice("landmark", s.landmark),
            "noise_image": self.num("noise_image", s.noise_image),
            "noise_rays_m": self.num("noise_rays_m", s.noise_rays_m),
            "noise_odometry": self.num("noise_odometry", s.noise_odometry),
            "faults": self.num("faults", s.faults, integer=True),
        }
        for i in range(p["faults"]):
            kind = self.choice(f"fault_{i}_kind", s.fault_kinds)
            p[f"fault_{i}_kind"] = kind
            p[f"fault_{i}_phase"] = self.choice(f"fault_{i}_phase", s.fault_phases)
            p[f"fault_{i}_after_s"] = self.num(f"fault_{i}_after_s", s.fault_after_s)
            if kind in ("occlude", "camera_dropout"):
                p[f"fault_{i}_duration_s"] = self.num(f"fault_{i}_duration_s", s.fault_duration_s)
            elif kind == "push":
                p[f"fault_{i}_force_n"] = self.num(f"fault_{i}_force_n", s.push_force_n)
                p[f"fault_{i}_direction_deg"] = self.num(
                    f"fault_{i}_direction_deg", (-180.0, 180.0)
                )
        return p


def world_and_faults(
    params: dict[str, Any], max_sim_seconds: float
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The ``world:`` mapping and ``faults:`` list of a point of the search space: the world
    from :func:`~hybrid_nav.sim.sampling.sample_world` (seeded with ``layout_seed``, the
    counts and probabilities fixed by ``params``), the noise and faults from ``params``."""
    from hybrid_nav.sim.sampling import SamplerConfig, sample_world

    side = round(float(params["arena_side_m"]), 3)
    cfg = SamplerConfig(
        arena_side_m=(side, side),
        obstacles=(params["obstacles"],) * 2,
        distractors=(params["distractors"],) * 2,
        decoys=(params["decoys"],) * 2,
        near_hue_p=float(params["near_hue_p"]),
        lookalike_decoy_p=float(params["lookalike_decoy_p"]),
        named_landmark_p=1.0 if params["landmark"] == "named" else 0.0,
        max_sim_seconds=max_sim_seconds,
    )
    world = sample_world(np.random.default_rng(int(params["layout_seed"])), cfg)
    world["robot"]["noise"] = {
        "image": round(float(params["noise_image"]), 3),
        "rays_m": round(float(params["noise_rays_m"]), 4),
        "odometry": round(float(params["noise_odometry"]), 4),
    }
    faults = []
    for i in range(int(params["faults"])):
        f: dict[str, Any] = {
            "kind": params[f"fault_{i}_kind"],
            "phase": params[f"fault_{i}_phase"],
            "after_s": round(float(params[f"fault_{i}_after_s"]), 2),
        }
        for key in ("duration_s", "force_n", "direction_deg"):
            if f"fault_{i}_{key}" in params:
                f[key] = round(float(params[f"fault_{i}_{key}"]), 2)
        faults.append(f)
    return world, faults


def base_data(scenario: Scenario) -> dict[str, Any]:
    """What a falsified scenario keeps of the base scenario (plain data): tree, controllers,
    success rule, substitutions, plugins and limits; relative file references (a BT.CPP tree,
    ``.py`` plugins) made absolute, so the written file loads from anywhere."""
    raw = (
        scenario.raw
        if isinstance(scenario.raw, dict)
        else scenario.model_dump(mode="json", exclude_none=True)
    )
    raw = json.loads(json.dumps(raw))
    here = Path(scenario.source).parent if scenario.source != "<memory>" else Path.cwd()
    out: dict[str, Any] = {
        k: raw[k]
        for k in ("tree", "controllers", "success", "substitutions", "plugins")
        if k in raw
    }
    tree = out.get("tree")
    if isinstance(tree, dict) and list(tree) == ["file"] and not Path(tree["file"]).is_absolute():
        out["tree"] = {"file": str((here / tree["file"]).resolve())}
    if "plugins" in out:
        out["plugins"] = [
            str((here / p).resolve()) if str(p).endswith(".py") and not Path(p).is_absolute() else p
            for p in out["plugins"]
        ]
    out["limits"] = {"max_sim_seconds": float(scenario.limits.max_sim_seconds)}
    return out


def make_scenario_data(
    base: dict[str, Any], name: str, seed: int, world: dict[str, Any], faults: list[dict[str, Any]]
) -> dict[str, Any]:
    """A one-episode scenario (plain data, YAML-ready) of ``base`` with ``world`` and
    ``faults``, run from scenario seed ``seed``."""
    data: dict[str, Any] = {"name": name, "seed": int(seed), "world": copy.deepcopy(world)}
    data.update({k: copy.deepcopy(v) for k, v in base.items() if k != "limits"})
    data["episodes"] = 1
    data["limits"] = dict(base["limits"])
    if faults:
        data["faults"] = copy.deepcopy(faults)
    return data


# --- the one place episodes run -------------------------------------------------------------


@dataclass(frozen=True)
class EpisodeJob:
    """One episode to run: episode ``episode`` of the scenario ``data`` (plain data, its
    ``seed`` the run's base seed, as ``hybrid-nav run --episode``), with a top view for the
    path picture when ``top_view``."""

    data: dict[str, Any]
    episode: int = 0
    top_view: bool = False


@dataclass
class EpisodeOutcome:
    """What falsification keeps of an episode: the results.json record (``as_dict``), and the
    true path and top view (ground truth, for the path picture; with ``top_view`` only)."""

    result: dict[str, Any]
    path: list[Any] = field(default_factory=list)
    top_view: Any = None


RunJobs = Callable[[Sequence[EpisodeJob]], list[EpisodeOutcome]]


def run_jobs_in_process(jobs: Sequence[EpisodeJob]) -> list[EpisodeOutcome]:
    """Run each job in this process, one after the other (the episode seed is
    ``episode_seeds(data.seed, episode + 1)[episode]``, as ``hybrid-nav run`` has it)."""
    from hybrid_nav.runner.episode import episode_seeds, run_episode

    out = []
    for job in jobs:
        scenario = parse_scenario(job.data, f"<{job.data.get('name', 'falsify')}>")
        seed = episode_seeds(int(job.data["seed"]), job.episode + 1)[job.episode]
        res = run_episode(
            scenario, seed, index=job.episode, record_ticks=False, top_view=job.top_view
        )
        out.append(EpisodeOutcome(res.as_dict(), res.path if job.top_view else [], res.top_view))
    return out


def executor_jobs(executor: Any) -> RunJobs:
    """``run_jobs`` on an executor of :mod:`hybrid_nav.runner.executor` (its ``imap`` of its
    own ``EpisodeJob`` s, in order): the same seeds as :func:`run_jobs_in_process`, so the
    results do not depend on where the episodes ran."""
    from hybrid_nav.runner.episode import episode_seeds
    from hybrid_nav.runner.executor import EpisodeJob as ExecutorJob

    def run(jobs: Sequence[EpisodeJob]) -> list[EpisodeOutcome]:
        batch = [
            ExecutorJob(
                parse_scenario(j.data, f"<{j.data.get('name', 'falsify')}>"),
                episode_seeds(int(j.data["seed"]), j.episode + 1)[j.episode],
                j.episode,
                top_view=j.top_view,
            )
            for j in jobs
        ]
        out = []
        for got in executor.imap(batch, ordered=True):
            res = got.result
            out.append(
                EpisodeOutcome(res.as_dict(), res.path if got.job.top_view else [], res.top_view)
            )
        return out

    return run


# --- scoring --------------------------------------------------------------------------------


def failure_score(result: dict[str, Any], max_sim_seconds: float) -> float:
    """The objective falsification maximises: 1.0 for a failed episode, else
    ``0.9 * sim_seconds / max_sim_seconds`` (in [0, 0.9]: a success that took longer was
    nearer a time-out)."""
    if not result["success"]:
        return 1.0
    return round(0.9 * min(1.0, float(result["sim_seconds"]) / float(max_sim_seconds)), 4)


def failure_key(result: dict[str, Any]) -> str:
    """A failure's identity: its code and its reason with the numbers replaced by ``#``
    (``SIM_TIMEOUT: # sim s reached in phase wander``)."""
    reason = str(result.get("failure_detail") or "")
    reason = re.sub(r"-?\d+(\.\d+)?", "#", reason)
    return (
        f"{result['failure']}: {reason}"
        if reason and reason != result["failure"]
        else str(result["failure"])
    )


def _seed_of(seed: int, trial: int) -> int:
    """The scenario seed of trial ``trial`` of a falsification seeded ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(trial), 31]).generate_state(1)[0])


def _counts(world: dict[str, Any], faults: list[Any]) -> dict[str, int]:
    return {
        **{k: len(world.get(k) or []) for k in REMOVABLE if k != "faults"},
        "faults": len(faults),
    }


# --- the search -----------------------------------------------------------------------------


@dataclass(eq=False)
class _Failure:
    index: int
    key: str
    code: str
    reason: str
    trial: int
    seed: int
    world: dict[str, Any]
    faults: list[dict[str, Any]]
    params: dict[str, Any]
    occurrences: int = 1
    removed: list[str] = field(default_factory=list)
    kept: list[str] = field(default_factory=list)
    untried: list[str] = field(default_factory=list)
    minimised: str = "pending"
    file: str | None = None
    picture: str | None = None
    reproduce: dict[str, Any] | None = None

    def record(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "code": self.code,
            "reason": self.reason,
            "trial": self.trial,
            "scenario_seed": self.seed,
            "occurrences_in_search": self.occurrences,
            "params": self.params,
            "minimised": self.minimised,
            "removed": self.removed,
            "kept": self.kept,
            "untried": self.untried,
            "objects_left": _counts(self.world, self.faults),
            "file": self.file,
            "picture": self.picture,
            "reproduce": self.reproduce,
        }


class Falsifier:
    """One falsification run (see the module docstring); :func:`falsify` drives it.

    Args:
        scenario: the base scenario (its tree, controllers, success rule, limits).
        budget: episodes in all (search, minimisation, reproduction).
        seed: seeds the sampler (TPE or random) and every trial's scenario seed.
        out: the output folder (held by the caller).
        space: the search space (default :class:`SearchSpace`).
        random: plain random sampling instead of TPE.
        reproduce: episodes per reproduction check (the written file's episode 0 first).
        search_fraction: the share of the budget spent on search before any minimisation.
        progress: a progress bar on stderr.
        run_jobs: where episodes run (default :func:`run_jobs_in_process`).
        command: the command line, for the report.
        batch: search points asked of the sampler at once and run as one batch (the
            executor's workers; 1: strictly sequential, each point told before the next).
    """

    def __init__(
        self,
        scenario: Scenario,
        budget: int,
        seed: int,
        out: Path,
        space: SearchSpace | None = None,
        random: bool = False,
        reproduce: int = 5,
        search_fraction: float = 0.6,
        progress: bool = True,
        run_jobs: RunJobs | None = None,
        command: str = "",
        batch: int = 1,
    ) -> None:
        import optuna

        self.scenario, self.budget, self.seed, self.out = scenario, int(budget), int(seed), out
        self.space = space or SearchSpace()
        self.random, self.reproduce = random, max(1, int(reproduce))
        self.n_search = max(1, math.ceil(float(search_fraction) * self.budget))
        # TPE's random start-up trials: Optuna's 10, fewer when the search is short
        self.startup_trials = max(3, min(10, self.n_search // 5))
        self.run_jobs = run_jobs or run_jobs_in_process
        self.command = command
        self.batch = max(1, int(batch))
        self.base = base_data(scenario)
        self.max_sim = float(scenario.limits.max_sim_seconds)
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        sampler = (
            optuna.samplers.RandomSampler(seed=self.seed)
            if random
            else optuna.samplers.TPESampler(seed=self.seed, n_startup_trials=self.startup_trials)
        )
        self.study = optuna.create_study(direction="maximize", sampler=sampler)
        self.episodes: list[dict[str, Any]] = []
        self.failures: list[_Failure] = []
        self.trials = 0
        self.search_failed = 0
        self._bar: Any = None
        self._progress = progress

    @property
    def used(self) -> int:
        return len(self.episodes)

    @property
    def left(self) -> int:
        return self.budget - self.used

    def run(self) -> dict[str, Any]:
        """Spend the budget; write the outputs; return the ``falsify.json`` document."""
        from tqdm import tqdm

        self._bar = tqdm(
            total=self.budget,
            desc=f"falsify {self.scenario.name}",
            unit="ep",
            disable=not self._progress,
            file=sys.stderr,
            dynamic_ncols=True,
        )
        try:
            while self.left > 0:
                pending = next((f for f in self.failures if f.minimised == "pending"), None)
                if self.used >= self.n_search and pending is not None:
                    self._minimise(pending)
                    self._reproduce(pending)
                else:
                    room = self.n_search - self.used if self.used < self.n_search else self.left
                    self._search(max(1, min(self.batch, room)))
        finally:
            self._bar.close()
        for f in self.failures:  # found too late for the budget
            if f.minimised == "pending":
                f.minimised = "not started (budget spent)"
        doc = self.document()
        self._write(doc, final=True)
        return doc

    # -- episodes

    def _run(
        self, jobs: list[EpisodeJob], role: str, extra: list[dict[str, Any]]
    ) -> list[EpisodeOutcome]:
        outcomes = self.run_jobs(jobs)
        for job, got, more in zip(jobs, outcomes, extra, strict=True):
            r = got.result
            self.episodes.append(
                {
                    "n": self.used,
                    "role": role,
                    "scenario_seed": int(job.data["seed"]),
                    "episode": job.episode,
                    "episode_seed": int(r["seed"]),
                    "success": bool(r["success"]),
                    "failure": r["failure"],
                    "reason": r.get("failure_detail"),
                    "sim_seconds": r["sim_seconds"],
                    "wall_seconds": r["wall_seconds"],
                    "score": failure_score(r, self.max_sim),
                    "objects": _counts(job.data["world"], job.data.get("faults") or []),
                    "faults_fired": [f["kind"] for f in r.get("faults") or []],
                    **more,
                }
            )
            self._bar.update(1)
        self._bar.set_postfix(
            failed=f"{self.search_failed}/{self.trials}", distinct=len(self.failures)
        )
        self._write(self.document(), final=False)
        return outcomes

    def _search(self, k: int) -> None:
        """Ask the sampler for ``k`` points (one batch for the executor), run them, tell it
        their failure scores."""
        asked = []
        for _ in range(k):
            trial = self.study.ask()
            params = Proposal(trial, self.space).draw()
            t = self.trials
            self.trials += 1
            world, faults = world_and_faults(params, self.max_sim)
            seed = _seed_of(self.seed, t)
            data = make_scenario_data(
                self.base, f"{self.scenario.name}_trial_{t}", seed, world, faults
            )
            asked.append((trial, t, params, seed, world, faults, data))
        outcomes = self._run(
            [EpisodeJob(a[-1]) for a in asked],
            "search",
            [{"trial": a[1], "params": a[2]} for a in asked],
        )
        for (trial, t, params, seed, world, faults, _), got in zip(asked, outcomes, strict=True):
            r = got.result
            self.study.tell(trial, failure_score(r, self.max_sim))
            if r["success"] or r["failure"] == WORKER_DIED:
                continue
            self.search_failed += 1
            key = failure_key(r)
            known = next((f for f in self.failures if f.key == key), None)
            if known is not None:
                known.occurrences += 1
                continue
            self.failures.append(
                _Failure(
                    len(self.failures),
                    key,
                    str(r["failure"]),
                    str(r.get("failure_detail") or r["failure"]),
                    t,
                    seed,
                    world,
                    faults,
                    params,
                )
            )

    def _candidate(
        self, f: _Failure, world: dict[str, Any], faults: list[dict[str, Any]]
    ) -> dict[str, Any]:
        name = f"falsify_{self.scenario.name}_{f.index}_{f.code.lower()}"
        return make_scenario_data(self.base, name, f.seed, world, faults)

    def _minimise(self, f: _Failure) -> None:
        """Remove the parts of ``f``'s world one at a time while it fails with its code."""
        f.minimised = "running"
        steps: list[tuple[str, int | None]] = []
        for kind in REMOVABLE:
            items = f.faults if kind == "faults" else f.world.get(kind) or []
            steps += [(kind, i) for i in reversed(range(len(items)))]
        if f.world["robot"].get("noise"):
            steps.append(("noise", None))
        for kind, i in steps:
            label = f"{kind}[{i}]" if i is not None else "noise (back to defaults)"
            if self.left <= self.reproduce:  # what is left is the reproduction check's
                f.minimised = "partial (budget spent)"
                f.untried.append(label)
                continue
            world, faults = copy.deepcopy(f.world), copy.deepcopy(f.faults)
            if kind == "noise":
                del world["robot"]["noise"]
            elif i is None:  # pragma: no cover - only the noise step has no index
                continue
            elif kind == "faults":
                del faults[i]
            else:
                del world[kind][i]
                if not world[kind]:
                    del world[kind]
            data = self._candidate(f, world, faults)
            got = self._run(
                [EpisodeJob(data)], "minimise", [{"failure_index": f.index, "removed": label}]
            )[0]
            r = got.result
            if not r["success"] and r["failure"] == f.code:
                f.world, f.faults = world, faults
                f.removed.append(label)
            else:
                f.kept.append(label)
        if f.minimised == "running":
            f.minimised = "1-minimal"
        self._write_failure(f, None)

    def _reproduce(self, f: _Failure) -> None:
        """Run the minimised world's episode 0 (with the path picture) and more episodes."""
        n = min(self.reproduce, self.left)
        if n <= 0:
            f.reproduce = {"episodes": 0, "failed_same_code": 0, "episode_0_same_code": None}
            return
        data = self._candidate(f, f.world, f.faults)
        jobs = [EpisodeJob(data, episode=i, top_view=(i == 0)) for i in range(n)]
        outcomes = self._run(jobs, "reproduce", [{"failure_index": f.index} for _ in jobs])
        codes = [o.result["failure"] for o in outcomes]
        f.reproduce = {
            "episodes": n,
            "failed_same_code": sum(c == f.code for c in codes),
            "episode_0_same_code": codes[0] == f.code,
            "codes": codes,
            "reasons": [o.result.get("failure_detail") for o in outcomes],
        }
        self._write_failure(f, outcomes[0])

    # -- outputs

    def _write_failure(self, f: _Failure, first: EpisodeOutcome | None) -> None:
        from hybrid_nav.fileio import atomic_write_text
        from hybrid_nav.sim.sampling import scenario_yaml

        i = f.index
        data = self._candidate(f, f.world, f.faults)
        parse_scenario(data, f"<{data['name']}>")  # what validate will say
        stem = f"{i:02d}_{f.code.lower()}"
        path = self.out / "failures" / f"{stem}.yaml"
        body = scenario_yaml(data).split("\n", 1)[1]
        header = (
            f"# found by hybrid-nav falsify ({'random' if self.random else 'TPE'} search, "
            f"seed {self.seed}), trial {f.trial}: {f.code}: {f.reason}\n"
            f"# minimised ({f.minimised}): removed {', '.join(f.removed) or 'nothing'}\n"
            f"# reproduce: hybrid-nav run {path.name} (episode 0 fails with {f.code})\n"
        )
        atomic_write_text(path, header + body)
        f.file = str(Path("failures") / path.name)
        if first is not None:
            from hybrid_nav.runner.plots import write_top_path

            size = tuple(data["world"]["arena"]["size"])
            write_top_path(
                self.out / "failures" / f"{stem}.png",
                first.result,
                first.path,
                first.top_view,
                size,
                data["name"],
            )
            f.picture = str(Path("failures") / f"{stem}.png")

    def document(self) -> dict[str, Any]:
        search = [e for e in self.episodes if e["role"] == "search"]
        failed = [e for e in search if not e["success"]]
        return {
            "scenario": self.scenario.name,
            "source": self.scenario.source,
            "sampler": "random" if self.random else "tpe",
            "seed": self.seed,
            "budget": self.budget,
            "episodes_used": self.used,
            "episodes_by_role": {
                r: sum(1 for e in self.episodes if e["role"] == r)
                for r in ("search", "minimise", "reproduce")
            },
            "search_fraction_episodes": self.n_search,
            "reproduce_episodes": self.reproduce,
            "max_sim_seconds": self.max_sim,
            "space": self.space.model_dump(mode="json"),
            "search_failures": len(failed),
            "failures_per_100_search_episodes": (
                round(100 * len(failed) / len(search), 2) if search else None
            ),
            "failure_codes": _tally(e["failure"] for e in failed),
            "failures": [f.record() for f in self.failures],
            "files": [f.file for f in self.failures if f.file],
            "episodes": self.episodes,
        }

    def _write(self, doc: dict[str, Any], final: bool) -> None:
        from hybrid_nav.fileio import atomic_write_json, atomic_write_text

        doc = {**doc, "complete": final}
        atomic_write_json(self.out / "falsify.json", doc)
        if final:
            atomic_write_text(self.out / "falsify.md", report_markdown(doc, self.command))


def _tally(codes: Any) -> dict[str, int]:
    out: dict[str, int] = {}
    for c in codes:
        out[str(c)] = out.get(str(c), 0) + 1
    return dict(sorted(out.items(), key=lambda kv: (-kv[1], kv[0])))


def report_markdown(doc: dict[str, Any], command: str = "") -> str:
    """``falsify.md``: the failure codes and reasons found, each minimised world's file, its
    reproduction count and its path picture."""
    roles = doc["episodes_by_role"]
    lines = [f"# Falsification of `{doc['scenario']}`", ""]
    if command:
        lines += [f"`{command}`", ""]
    lines += [
        f"{doc['sampler'].upper()} search (seed {doc['seed']}), budget {doc['budget']} "
        f"episodes: {roles['search']} search, {roles['minimise']} minimisation, "
        f"{roles['reproduce']} reproduction. Search episodes that failed: "
        f"{doc['search_failures']} ({doc['failures_per_100_search_episodes']} per 100).",
        "",
        "| failure code | search episodes |",
        "| --- | --- |",
    ]
    lines += [f"| `{c}` | {n} |" for c, n in doc["failure_codes"].items()] or ["| none | 0 |"]
    lines.append("")
    for i, f in enumerate(doc["failures"]):
        rep = f.get("reproduce") or {}
        lines += [
            f"## {i}. `{f['code']}`: {f['reason']}",
            "",
            f"- first seen in search trial {f['trial']} (scenario seed "
            f"{f['scenario_seed']}); {f['occurrences_in_search']} search episode(s) "
            f"failed this way",
            f"- minimised ({f['minimised']}): removed {', '.join(f['removed']) or 'nothing'};"
            f" left {', '.join(f'{k} {v}' for k, v in f['objects_left'].items())}",
        ]
        if f.get("file"):
            lines.append(f"- scenario: [`{f['file']}`]({f['file']}) (`hybrid-nav run {f['file']}`)")
        if rep:
            lines.append(
                f"- reproduces: {rep['failed_same_code']}/{rep['episodes']} episode "
                f"seeds fail with `{f['code']}` (episode 0, the file's own: "
                f"{'yes' if rep.get('episode_0_same_code') else 'no'})"
            )
        if f.get("picture"):
            lines += ["", f"![path of {f['file']}]({f['picture']})"]
        lines.append("")
    return "\n".join(lines)


def falsify(
    scenario: Scenario,
    budget: int,
    seed: int,
    out: str | Path,
    space: SearchSpace | None = None,
    random: bool = False,
    reproduce: int = 5,
    search_fraction: float = 0.6,
    progress: bool = True,
    overwrite: bool = False,
    run_jobs: RunJobs | None = None,
    command: str = "",
    workers: int = 1,
    address: str = "local",
) -> dict[str, Any]:
    """Search ``space`` for worlds where ``scenario``'s tree and controllers fail, within
    ``budget`` episodes (see the module docstring); write the outputs into ``out``.

    Args:
        scenario: the base scenario (tree, controllers, success rule, limits).
        budget: episodes in all, at least 1.
        seed: seeds the search and every trial's scenario seed.
        out: output folder (locked for the run; earlier outputs need ``overwrite``).
        space: the search space (default :class:`SearchSpace`).
        random: plain random sampling instead of TPE.
        reproduce: episodes per reproduction check, at least 1.
        search_fraction: share of the budget spent on search before minimising, in (0, 1].
        progress: a progress bar on stderr.
        overwrite: replace an earlier falsification in ``out``.
        run_jobs: where episodes run (default :func:`run_jobs_in_process`).
        command: the command line, quoted in the report.
        workers: episodes at once; with more than 1 (or an ``address``) the episodes run on
            :func:`hybrid_nav.runner.executor.make_executor`'s Ray executor and the search
            asks for ``workers`` points per batch (1: in this process, strictly sequential).
        address: ``local`` or ``HOST:PORT`` of a Ray cluster's head.

    Returns:
        The ``falsify.json`` document.

    Raises:
        UsageError: a budget below 1, a ``search_fraction`` outside (0, 1], an ``out`` that
            cannot be written or holds earlier work (without ``overwrite``).
    """
    from hybrid_nav.errors import UsageError
    from hybrid_nav.outdir import OutputFolder
    from hybrid_nav.runner.executor import check_workers, make_executor

    if int(budget) < 1:
        raise UsageError(f"--budget: expected a positive number of episodes, got {budget}")
    if not 0.0 < float(search_fraction) <= 1.0:
        raise UsageError(f"--search-fraction: expected a number in (0, 1], got {search_fraction}")
    if int(reproduce) < 1:
        raise UsageError(f"--reproduce: expected a positive number of episodes, got {reproduce}")
    check_workers(workers)
    with OutputFolder(
        Path(out),
        finished=("falsify.json",),
        outputs=FALSIFY_OUTPUTS,
        overwrite=overwrite,
        hint="pass --overwrite to replace it",
    ):

        def falsify(jobs: Any, batch: int = 1) -> dict[str, Any]:
            return Falsifier(
                scenario,
                budget,
                seed,
                Path(out),
                space,
                random,
                reproduce,
                search_fraction,
                progress,
                jobs,
                command,
                batch=batch,
            ).run()

        if run_jobs is not None or (int(workers) == 1 and address == "local"):
            return falsify(run_jobs)
        with make_executor(int(workers), address) as ex:
            return falsify(executor_jobs(ex), batch=ex.workers)


def load_space(path: str | Path) -> SearchSpace:
    """A :class:`SearchSpace` from a YAML mapping (unknown keys and bad values: one line)."""
    import yaml

    from hybrid_nav.config import validate_config
    from hybrid_nav.errors import UsageError

    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise UsageError(f"--space {path}: cannot read file ({exc.strerror or exc})") from None
    except yaml.YAMLError as exc:
        raise UsageError(f"--space {path}: malformed YAML ({' '.join(str(exc).split())})") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise UsageError(
            f"--space {path}: expected a mapping of search-space keys, got {type(data).__name__}"
        )
    return validate_config(SearchSpace, data, where=f"--space {path}")


def cmd_falsify(args: Any) -> int:
    from hybrid_nav.runner.commands import _load

    scenario, _ = _load(args.scenario, substitutions=True)
    space = load_space(args.space) if args.space else None
    command = (
        f"hybrid-nav falsify --scenario {args.scenario} --budget {args.budget} "
        f"--seed {args.seed} --out {args.out}" + (" --random" if args.random else "")
    )
    doc = falsify(
        scenario,
        args.budget,
        args.seed,
        args.out,
        space=space,
        random=args.random,
        reproduce=args.reproduce,
        search_fraction=args.search_fraction,
        progress=not args.quiet,
        overwrite=args.overwrite,
        command=command,
        workers=args.workers,
        address=args.address,
    )
    roles = doc["episodes_by_role"]
    print(
        f"{scenario.name}: {doc['sampler']} search, {doc['episodes_used']} episodes "
        f"({roles['search']} search, {roles['minimise']} minimise, {roles['reproduce']} "
        f"reproduce); {doc['search_failures']} search episodes failed, "
        f"{len(doc['failures'])} distinct failures; outputs in {args.out}"
    )
    for f in doc["failures"]:
        rep = f.get("reproduce") or {}
        shown = (
            f"reproduces {rep['failed_same_code']}/{rep['episodes']}" if rep else "not reproduced"
        )
        print(
            f"  {f['code']}: {f['reason']} -> {f['file'] or '(not written)'} "
            f"({f['minimised']}; {shown})"
        )
    return 0


def add_parsers(sub: Any) -> None:
    from hybrid_nav.plugins import add_plugin_argument
    from hybrid_nav.runner import argtypes

    p = sub.add_parser(
        "falsify",
        help="search for worlds where a scenario's tree and controllers fail",
        description="Search the world sampler's parameters and faults (Optuna TPE, or "
        "--random) for worlds where the scenario's tree and controllers fail; minimise each "
        "failing world and write it as a scenario under OUT/failures/, with OUT/falsify.json "
        "and the report OUT/falsify.md. The budget counts every episode run.",
    )
    p.add_argument(
        "--scenario",
        required=True,
        help="scenario name (e.g. lecture) or YAML file: the tree and controllers",
    )
    p.add_argument(
        "--budget",
        type=argtypes.positive,
        required=True,
        help="episodes in all (search + minimisation + reproduction)",
    )
    p.add_argument("--seed", type=argtypes.seed, default=0, help="search seed (default 0)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument(
        "--random",
        action="store_true",
        help="plain random sampling of the same space instead of TPE",
    )
    p.add_argument(
        "--space",
        default=None,
        help="YAML mapping overriding the search space's bounds (see docs/falsify.md)",
    )
    p.add_argument(
        "--reproduce",
        type=argtypes.positive,
        default=5,
        help="episode seeds per reproduction check (default 5)",
    )
    p.add_argument(
        "--search-fraction",
        type=float,
        default=0.6,
        help="share of the budget searched before minimising (default 0.6)",
    )
    p.add_argument(
        "--overwrite", action="store_true", help="replace an earlier falsification in --out"
    )
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        help="episodes at once (Ray; default 1: in this process, no Ray)",
    )
    p.add_argument(
        "--address", default="local", help="'local' (default) or HOST:PORT of a Ray cluster's head"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_falsify)
    add_plugin_argument(p)


__all__ = [
    "EpisodeJob",
    "EpisodeOutcome",
    "Falsifier",
    "executor_jobs",
    "Proposal",
    "SearchSpace",
    "add_parsers",
    "base_data",
    "failure_key",
    "failure_score",
    "falsify",
    "load_space",
    "make_scenario_data",
    "run_jobs_in_process",
    "world_and_faults",
]
