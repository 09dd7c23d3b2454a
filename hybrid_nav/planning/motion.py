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
  costs several times the planning itself. Here it is a fixed, small number of random
  shortcut and vertex-reduction steps (OMPL's ``PathSimplifier``), which is both bounded and
  reproducible (it draws from OMPL's seeded RNG, not from the clock).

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

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

__all__ = ["PlanResult", "plan_rrt_connect", "time_parameterise", "trapezoid_segment",
           "path_length", "segment_is_valid"]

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


def segment_is_valid(a: np.ndarray, b: np.ndarray, is_valid: Callable[[np.ndarray], bool],
                     resolution: float) -> tuple[bool, int]:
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
) -> PlanResult:
    """Plan a path ``start -> goal`` with RRT-Connect; ``is_valid(q)`` checks configurations.

    Args:
        start, goal: configurations (dof,), both within ``[lower, upper]``.
        lower, upper: joint limits (the state space bounds).
        is_valid: ``q -> bool``; any exception it raises fails the query.
        rng_seed: seeds OMPL's RNG, so the same query gives the same path.
        time_limit: planning time budget (s).
        resolution: the largest joint-space step (radians, L2) between checked states along
            an edge, for planning and simplification.
        simplify_steps: bound on the random shortcut attempts (reduceVertices and
            partialShortcutPath each); 0 skips simplification.
        planner_range: RRT-Connect's extension step (radians); 0 lets OMPL choose (20 % of
            the extent).
        try_direct: first check the straight segment ``start -> goal`` (it needs neither
            planning nor simplification when free; its time counts as planning).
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
    if try_direct:
        t0 = time.perf_counter()
        ok, k = segment_is_valid(start, goal, is_valid, resolution)
        counter[0] += k
        if ok:
            path = np.stack([start, goal])
            return PlanResult(True, path, time.perf_counter() - t0, 0.0, "direct", counter[0],
                              {"plan_checks": float(counter[0]), "length": path_length(path),
                               "cpu_s": time.thread_time() - c0})
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)

    def checker(state) -> bool:
        for i in range(n):
            buf[i] = state[i]
        counter[0] += 1
        return bool(is_valid(buf))

    ss.setStateValidityChecker(checker)
    si = ss.getSpaceInformation()
    extent = space.getMaximumExtent()
    si.setStateValidityCheckingResolution(min(1.0, resolution / extent))
    s, g = space.allocState(), space.allocState()
    s[0:n] = [float(x) for x in start]
    g[0:n] = [float(x) for x in goal]
    ss.setStartAndGoalStates(s, g, 1e-9)
    planner = og.RRTConnect(si)
    if planner_range > 0:
        planner.setRange(planner_range)
    ss.setPlanner(planner)
    ou.RNG.setSeed(int(rng_seed) % (2**31 - 1) + 1)  # OMPL rejects seed 0
    t0 = time.perf_counter() if not try_direct else t0
    try:
        solved = ss.solve(float(time_limit))
    except RuntimeError as exc:  # an exception inside the validity checker
        return fail(f"validity checker raised: {exc}", time.perf_counter() - t0)
    plan_s = time.perf_counter() - t0
    if not (solved and ss.haveExactSolutionPath()):
        return fail(f"no path within {time_limit:.3f} s", plan_s)
    path = og.PathGeometric(ss.getSolutionPath())
    n_plan_checks = counter[0]
    t1 = time.perf_counter()
    if simplify_steps > 0 and path.getStateCount() > 2:
        ps = og.PathSimplifier(si)
        ps.reduceVertices(path, simplify_steps, simplify_steps, 0.33)
        if path.getStateCount() > 2:
            ps.partialShortcutPath(path, simplify_steps, simplify_steps, 0.33, 0.005)
            ps.reduceVertices(path, simplify_steps, simplify_steps, 0.33)
    simp_s = time.perf_counter() - t1
    states = path.getStates()
    out = np.array([[st[i] for i in range(n)] for st in states], dtype=float)
    del states, path
    out[0], out[-1] = start, goal
    return PlanResult(True, out, plan_s, simp_s, "ok", counter[0],
                      {"plan_checks": float(n_plan_checks), "length": path_length(out),
                       "cpu_s": time.thread_time() - c0})


def trapezoid_segment(distance: float, max_vel: float, max_acc: float,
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


def _trapezoid_position(t: np.ndarray, t_acc: float, t_cruise: float, v: float,
                        distance: float) -> np.ndarray:
    """Arc length s(t) of the trapezoidal profile (piecewise quadratic / linear)."""
    a = v / t_acc if t_acc > 0 else 0.0
    t_total = 2 * t_acc + t_cruise
    s = np.where(
        t < t_acc, 0.5 * a * t**2,
        np.where(t < t_acc + t_cruise, 0.5 * a * t_acc**2 + v * (t - t_acc),
                 distance - 0.5 * a * np.clip(t_total - t, 0.0, None) ** 2))
    return np.clip(s, 0.0, distance)


def time_parameterise(path: np.ndarray, max_vel: float | np.ndarray, max_acc: float | np.ndarray,
                      dt: float) -> np.ndarray:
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
