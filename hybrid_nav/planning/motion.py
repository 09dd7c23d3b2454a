"""Joint-space motion planning (OMPL 2.0 RRT-Connect) and time parameterisation (numpy only).

:func:`plan_rrt_connect` plans a collision-free path between two arm configurations with
RRT-Connect (Kuffner & LaValle 2000, "RRT-Connect: An efficient approach to single-query path
planning") in a ``RealVectorStateSpace`` bounded by the joint limits. The validity checker is
any ``q -> bool`` (the simulator's :class:`hybrid_nav.sim.collision.ArmCollisionChecker`), so
this module needs no PyBullet.

Two settings matter more than the planner (see ``notes/dependencies.md``):

* the motion-check resolution: OMPL's default (1 % of the space's extent, about 0.14 rad on
  the Panda) lets edges graze obstacles; ``resolution`` is given in radians (L2 norm in joint
  space) and converted to OMPL's fraction of the extent;
* the simplification: OMPL's default ``simplifySolution`` runs until its time budget, and
  costs several times the planning itself. Here it is rounds of a fixed, small number of
  random shortcut and vertex-reduction steps (OMPL's ``PathSimplifier``), run only while the
  path is much longer than the straight distance: bounded and reproducible (it draws from
  OMPL's seeded RNG, not from the clock).

Validity checks are nearly all the cost (a check is a joint reset and a few collision
queries, about 0.1 ms; a query needs hundreds), so two more settings bound them:
``coarse_resolution`` (lazy motion checking: tentative edges checked coarsely, the final path
at ``resolution``, a failing segment planned again on its own) and ``max_checks`` (a check
budget for RRT-Connect, which unlike the wall clock does not depend on the machine's load).

:func:`time_parameterise` turns the path into samples at a fixed period with a trapezoidal
velocity profile per segment (stop at every via point: simple, and exact along the checked
straight joint-space segments).

OMPL 2.0 uses nanobind bindings: states come from ``space.allocState()`` and are read and
written by index (``s[i]``), never with ``ScopedState``.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

__all__ = [
    "PlanResult",
    "plan_rrt_connect",
    "time_parameterise",
    "trapezoid_segment",
    "path_length",
    "segment_is_valid",
]

ou.setLogLevel(ou.LOG_NONE)
# Start OMPL's random number machinery once: after that, RNG.setSeed(n) before a plan makes
# the plan reproducible (it prints a harmless "already started" error, silenced above).
ou.RNG.setSeed(1)
_WARM_RNG = ou.RNG()


@dataclass
class PlanResult:
    """Outcome of a motion planning query."""

    success: bool
    path: np.ndarray
    """Way-points, N x dof (start first, goal last); empty (0 x dof) on failure."""
    plan_seconds: float
    simplify_seconds: float
    message: str = ""
    checks: int = 0
    """Number of validity checks (planning plus simplification)."""
    info: dict[str, float] = field(default_factory=dict)

    @property
    def total_seconds(self) -> float:
        return self.plan_seconds + self.simplify_seconds


def path_length(path: np.ndarray) -> float:
    """Sum of the L2 joint-space lengths of a path's segments (radians)."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))


def segment_is_valid(
    a: np.ndarray, b: np.ndarray, is_valid: Callable[[np.ndarray], bool], resolution: float
) -> tuple[bool, int]:
    """Check the straight joint-space segment ``a -> b`` (end points excluded) at
    ``resolution`` (radians, L2), in bisection order as OMPL's ``DiscreteMotionValidator``
    does, so a blocked segment is usually rejected after a few checks.

    Returns ``(valid, checks)``.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    n = int(math.ceil(float(np.linalg.norm(b - a)) / resolution))
    if n <= 1:
        return True, 0
    # breadth-first bisection of the intervals (1..n-1): midpoints of ever finer halves
    order: list[int] = []
    queue = [(1, n - 1)]
    while queue:
        nxt = []
        for lo, hi in queue:
            if lo > hi:
                continue
            mid = (lo + hi) // 2
            order.append(mid)
            nxt += [(lo, mid - 1), (mid + 1, hi)]
        queue = nxt
    for k, i in enumerate(order):
        if not is_valid(a + (i / n) * (b - a)):
            return False, k + 1
    return True, len(order)


def plan_rrt_connect(
    start: np.ndarray,
    goal: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    is_valid: Callable[[np.ndarray], bool],
    rng_seed: int,
    time_limit: float = 1.0,
    resolution: float = 0.02,
    simplify_steps: int = 20,
    planner_range: float = 0.0,
    try_direct: bool = True,
    coarse_resolution: float = 0.0,
    max_checks: int = 0,
    simplify_rounds: int = 1,
    stretch: float = 0.0,
) -> PlanResult:
    """Plan a path ``start -> goal`` with RRT-Connect; ``is_valid(q)`` checks configurations.

    Args:
        start, goal: configurations (dof,), both within ``[lower, upper]``.
        lower, upper: joint limits (the state space bounds).
        is_valid: ``q -> bool``; any exception it raises fails the query.
        rng_seed: seeds OMPL's RNG, so the same query gives the same path.
        time_limit: planning time budget (s, wall clock: a backstop on a loaded machine;
            ``max_checks`` is the budget that does not depend on the load).
        resolution: the largest joint-space step (radians, L2) between checked states along
            every segment of the returned path.
        simplify_steps: bound on the random shortcut attempts (reduceVertices and
            partialShortcutPath each) of a simplification round; 0 skips simplification.
        simplify_rounds, stretch: up to ``simplify_rounds`` rounds, each only while the
            path is longer than ``stretch`` times the straight distance ``|goal - start|``
            (0: every round runs).
        planner_range: RRT-Connect's extension step (radians); 0 lets OMPL choose (20 % of
            the extent).
        try_direct: first check the straight segment ``start -> goal`` (it needs neither
            planning nor simplification when free; its time counts as planning).
        coarse_resolution: when larger than ``resolution``, RRT-Connect and the simplifier
            check their edges at this coarser step (lazy motion checking: most edges they try
            are thrown away), and only the final path's segments are then checked at
            ``resolution``; one that fails is planned again on its own, at half the step
            and checked the same way (``info["dense_repairs"]`` counts them), and a repaired
            path is simplified again at ``resolution``.
        max_checks: RRT-Connect stops after this many validity checks (0: no bound): a
            budget that, unlike the time limit, gives the same answer on a loaded machine.
    Returns:
        :class:`PlanResult`; ``path`` is the simplified way-point path (segments are straight
        in joint space and were checked at ``resolution``).
    """
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    n = len(start)
    empty = np.zeros((0, n))
    counter = [0]
    buf = np.empty(n)

    def fail(msg: str, plan_s: float = 0.0) -> PlanResult:
        return PlanResult(False, empty, plan_s, 0.0, msg, counter[0])

    if np.any(start < lower - 1e-9) or np.any(start > upper + 1e-9):
        return fail("start outside the joint limits")
    if np.any(goal < lower - 1e-9) or np.any(goal > upper + 1e-9):
        return fail("goal outside the joint limits")
    start = np.clip(start, lower, upper)
    goal = np.clip(goal, lower, upper)
    if not is_valid(start):
        return fail("start in collision")
    if not is_valid(goal):
        return fail("goal in collision")

    c0 = time.thread_time()  # CPU time of this thread: a shared machine does not inflate it
    t0 = time.perf_counter()
    # where the checks go (the profile of a query): the direct segment, RRT-Connect, the
    # simplifier, the final dense check
    tally = {"direct": 0.0, "rrt": 0.0, "simplify": 0.0, "dense": 0.0}
    repairs = [0]

    def profile(path: np.ndarray | None = None, plan_checks: float = 0.0) -> dict[str, float]:
        """``PlanResult.info``: with a path, the checks until it was found and its length;
        the CPU time, the repairs, and where the checks went (``checks_<phase>``)."""
        found = (
            {} if path is None else {"plan_checks": float(plan_checks), "length": path_length(path)}
        )
        return {
            **found,
            "cpu_s": time.thread_time() - c0,
            "dense_repairs": float(repairs[0]),
            **{f"checks_{key}": v for key, v in tally.items()},
        }

    if try_direct:
        ok, k = segment_is_valid(start, goal, is_valid, resolution)
        counter[0] += k
        tally["direct"] = float(k)
        if ok:
            path = np.stack([start, goal])
            return PlanResult(
                True,
                path,
                time.perf_counter() - t0,
                0.0,
                "direct",
                counter[0],
                profile(path, counter[0]),
            )

    def checker(state) -> bool:
        for i in range(n):
            buf[i] = state[i]
        counter[0] += 1
        return bool(is_valid(buf))

    plan_s, simp_s = time.perf_counter() - t0, 0.0  # the failed direct check counts
    first_checks = [0]
    messages: list[str] = []

    def lazy(a: np.ndarray, b: np.ndarray, step: float, seed: int) -> np.ndarray | None:
        """Plan ``a -> b`` with edges checked every ``step``; then check the result's
        segments every ``resolution``, each failing one planned again on its own at half
        the step (lazy motion checking)."""
        nonlocal plan_s, simp_s
        t1 = time.perf_counter()
        before = counter[0]
        out, n_checks, simp_dt, msg = _solve(
            n,
            lower,
            upper,
            a,
            b,
            checker,
            counter,
            step,
            seed,
            time_limit,
            simplify_steps,
            planner_range,
            max_checks,
            simplify_rounds,
            stretch,
        )
        plan_s += time.perf_counter() - t1 - simp_dt
        simp_s += simp_dt
        first_checks[0] = first_checks[0] or n_checks
        tally["rrt"] += n_checks - before
        tally["simplify"] += counter[0] - n_checks
        if out is None or step <= resolution:
            messages.append(msg)
            return out
        t1 = time.perf_counter()
        dense = [out[0]]
        for x, y in itertools.pairwise(out):
            ok, k = segment_is_valid(x, y, is_valid, resolution)
            counter[0] += k
            tally["dense"] += k
            if ok:
                dense.append(y)
                continue
            simp_s += time.perf_counter() - t1
            repairs[0] += 1
            sub = lazy(x, y, max(resolution, step / 2), seed + 1)
            t1 = time.perf_counter()
            if sub is None:
                return None
            dense.extend(sub[1:])
        simp_s += time.perf_counter() - t1
        return np.array(dense)

    step = coarse_resolution if coarse_resolution > resolution else resolution
    out = lazy(start, goal, step, rng_seed)
    if out is None:
        return PlanResult(
            False,
            empty,
            plan_s,
            simp_s,
            messages[-1] if messages else "failed",
            counter[0],
            profile(),
        )
    if repairs[0]:
        t1, before = time.perf_counter(), counter[0]
        out = _resimplify(
            n, lower, upper, checker, out, resolution, simplify_steps, simplify_rounds, stretch
        )
        simp_s += time.perf_counter() - t1
        tally["simplify"] += counter[0] - before
    out[0], out[-1] = start, goal
    return PlanResult(True, out, plan_s, simp_s, "ok", counter[0], profile(out, first_checks[0]))


def _setup(
    n: int, lower: np.ndarray, upper: np.ndarray, checker: Callable[[Any], bool], step: float
) -> tuple[Any, Any, Any]:
    """OMPL's space (joint-limit bounds), SimpleSetup and SpaceInformation, edges checked
    every ``step`` rad."""
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(checker)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(min(1.0, step / space.getMaximumExtent()))
    return space, ss, si


def _simplify(si: Any, path: Any, steps: int, rounds: int, stretch: float, direct: float) -> None:
    """Simplification only as needed: rounds of random shortcuts (vertex reduction, partial
    shortcuts, vertex reduction) while the path is longer than ``stretch`` times the straight
    distance ``direct``."""
    ps = og.PathSimplifier(si)
    for _ in range(rounds if steps > 0 else 0):
        if path.getStateCount() <= 2 or path.length() <= stretch * direct:
            break
        ps.reduceVertices(path, steps, steps, 0.33)
        if path.getStateCount() > 2:
            ps.partialShortcutPath(path, steps, steps, 0.33, 0.005)
            ps.reduceVertices(path, steps, steps, 0.33)


def _states(path: Any, n: int) -> np.ndarray:
    states = path.getStates()
    out = np.array([[st[i] for i in range(n)] for st in states], dtype=float)
    del states
    return out


def _resimplify(
    n: int,
    lower: np.ndarray,
    upper: np.ndarray,
    checker: Callable[[Any], bool],
    path: np.ndarray,
    resolution: float,
    steps: int,
    rounds: int,
    stretch: float,
) -> np.ndarray:
    """Simplify a way-point path again with every edge checked at ``resolution`` (after
    repairs: their detours add way-points, and the arm stops at each)."""
    space, _, si = _setup(n, lower, upper, checker, resolution)
    si.setup()
    geo = og.PathGeometric(si)
    for q in path:
        st = space.allocState()
        st[0:n] = [float(x) for x in q]
        geo.append(st)
    _simplify(si, geo, steps, rounds, stretch, float(np.linalg.norm(path[-1] - path[0])))
    out = _states(geo, n)
    del geo
    return out


def _solve(
    n: int,
    lower: np.ndarray,
    upper: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    checker: Callable[[Any], bool],
    counter: list[int],
    step: float,
    rng_seed: int,
    time_limit: float,
    simplify_steps: int,
    planner_range: float,
    max_checks: int,
    simplify_rounds: int = 1,
    stretch: float = 0.0,
) -> tuple[np.ndarray | None, int, float, str]:
    """One RRT-Connect query and its simplification, edges checked every ``step`` rad.
    Returns ``(path or None, checks when the plan was found, simplification seconds,
    message)``."""
    space, ss, si = _setup(n, lower, upper, checker, step)
    s, g = space.allocState(), space.allocState()
    s[0:n] = [float(x) for x in start]
    g[0:n] = [float(x) for x in goal]
    ss.setStartAndGoalStates(s, g, 1e-9)
    planner = og.RRTConnect(si)
    if planner_range > 0:
        planner.setRange(planner_range)
    ss.setPlanner(planner)
    ou.RNG.setSeed(int(rng_seed) % (2**31 - 1) + 1)  # OMPL rejects seed 0
    deadline = time.perf_counter() + float(time_limit)
    budget = counter[0] + max_checks if max_checks > 0 else math.inf
    ptc = ob.PlannerTerminationCondition(
        lambda: counter[0] >= budget or time.perf_counter() >= deadline
    )
    try:
        solved = ss.solve(ptc)
    except RuntimeError as exc:  # an exception inside the validity checker
        return None, counter[0], 0.0, f"validity checker raised: {exc}"
    if not (solved and ss.haveExactSolutionPath()):
        why = (
            f"no path within {max_checks} checks"
            if counter[0] >= budget
            else f"no path within {time_limit:.3f} s"
        )
        return None, counter[0], 0.0, why
    path = og.PathGeometric(ss.getSolutionPath())
    n_plan_checks = counter[0]
    t1 = time.perf_counter()
    _simplify(
        si, path, simplify_steps, simplify_rounds, stretch, float(np.linalg.norm(goal - start))
    )
    simp_s = time.perf_counter() - t1
    out = _states(path, n)
    del path
    return out, n_plan_checks, simp_s, "ok"


def trapezoid_segment(
    distance: float,
    max_vel: float,
    max_acc: float,
) -> tuple[float, float, float]:
    """Timing of a rest-to-rest move over ``distance`` (scalar, >= 0).

    Returns ``(t_acc, t_cruise, v_peak)``: accelerate at ``max_acc`` for ``t_acc``, cruise at
    ``v_peak`` for ``t_cruise``, decelerate for ``t_acc``. A triangular profile
    (``t_cruise = 0``, ``v_peak = sqrt(d a)``) when the distance is too short to reach
    ``max_vel`` (the distance covered while accelerating and braking, ``v^2 / a``, exceeds d).
    """
    if distance <= 0.0:
        return 0.0, 0.0, 0.0
    if distance * max_acc <= max_vel * max_vel:
        v = math.sqrt(distance * max_acc)
        return v / max_acc, 0.0, v
    t_acc = max_vel / max_acc
    return t_acc, (distance - max_vel * t_acc) / max_vel, max_vel


def _trapezoid_position(
    t: np.ndarray, t_acc: float, t_cruise: float, v: float, distance: float
) -> np.ndarray:
    """Arc length s(t) of the trapezoidal profile (piecewise quadratic / linear)."""
    a = v / t_acc if t_acc > 0 else 0.0
    t_total = 2 * t_acc + t_cruise
    s = np.where(
        t < t_acc,
        0.5 * a * t**2,
        np.where(
            t < t_acc + t_cruise,
            0.5 * a * t_acc**2 + v * (t - t_acc),
            distance - 0.5 * a * np.clip(t_total - t, 0.0, None) ** 2,
        ),
    )
    return np.clip(s, 0.0, distance)


def time_parameterise(
    path: np.ndarray, max_vel: float | np.ndarray, max_acc: float | np.ndarray, dt: float
) -> np.ndarray:
    """Sample a way-point path every ``dt`` seconds, stopping at each way-point.

    Each straight segment ``q_a -> q_b`` follows a trapezoidal velocity profile in its
    normalised arc parameter, scaled so that no joint exceeds its velocity or acceleration
    bound: with ``d = q_b - q_a`` the binding joint gives the segment's scalar limits
    ``v = min_i v_i / |d_i|`` and ``a = min_i a_i / |d_i|`` over a unit-length parameter.
    Returns an (M x dof) array, first row the start, last row exactly the goal.
    """
    path = np.asarray(path, dtype=float)
    if len(path) == 0:
        raise ValueError("empty path")
    dof = path.shape[1]
    vmax = np.broadcast_to(np.asarray(max_vel, dtype=float), (dof,))
    amax = np.broadcast_to(np.asarray(max_acc, dtype=float), (dof,))
    if np.any(vmax <= 0) or np.any(amax <= 0) or dt <= 0:
        raise ValueError("max_vel, max_acc and dt must be positive")
    samples = [path[:1]]
    for qa, qb in itertools.pairwise(path):
        d = qb - qa
        ad = np.abs(d)
        if np.max(ad) < 1e-12:
            continue
        mask = ad > 1e-12
        v = float(np.min(vmax[mask] / ad[mask]))  # parameter rate bound (1/s)
        a = float(np.min(amax[mask] / ad[mask]))
        t_acc, t_cruise, vp = trapezoid_segment(1.0, v, a)
        t_total = 2 * t_acc + t_cruise
        k = max(1, int(math.ceil(t_total / dt - 1e-9)))
        t = np.arange(1, k + 1) * dt
        s = _trapezoid_position(t, t_acc, t_cruise, vp, 1.0)
        s[-1] = 1.0
        samples.append(qa + s[:, None] * d)
    return np.concatenate(samples)
