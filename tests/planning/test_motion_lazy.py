"""Lazy motion checking and the check budget of ``plan_rrt_connect`` on a 2-D toy space (no
PyBullet: the planner takes any ``q -> bool``)."""

from __future__ import annotations

import numpy as np

from hybrid_nav.planning.motion import plan_rrt_connect

LOWER, UPPER = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
START, GOAL = np.array([-0.5, 0.0]), np.array([0.5, 0.0])


def thin_wall(q: np.ndarray) -> bool:
    """A wall 1 cm thick at x = 0 with a gap above y = 0.6: far thinner than the coarse step,
    so coarse edges hop over it."""
    return not (abs(q[0]) < 0.005 and q[1] < 0.6)


def dense_valid(path: np.ndarray, step: float = 0.001) -> bool:
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = int(np.ceil(np.linalg.norm(b - a) / step))
        if not all(thin_wall(a + s * (b - a)) for s in np.linspace(0.0, 1.0, n + 1)):
            return False
    return True


def test_lazy_plan_never_crosses_a_thin_wall():
    repairs = 0
    for seed in range(6):
        res = plan_rrt_connect(
            START,
            GOAL,
            LOWER,
            UPPER,
            thin_wall,
            rng_seed=seed,
            resolution=0.004,
            coarse_resolution=0.3,
            simplify_steps=4,
            simplify_rounds=2,
            stretch=1.1,
        )
        assert res.success, res.message
        np.testing.assert_allclose(res.path[0], START)
        np.testing.assert_allclose(res.path[-1], GOAL)
        assert dense_valid(res.path)
        # over the gap: the path must climb above the wall's top
        assert res.path[:, 1].max() >= 0.6
        repairs += int(res.info["dense_repairs"])
        phases = sum(res.info[f"checks_{k}"] for k in ("direct", "rrt", "simplify", "dense"))
        assert phases == res.checks
    assert repairs > 0  # coarse plans did hop the wall and were repaired


def test_coarse_checking_costs_fewer_checks():
    def thick_wall(q: np.ndarray) -> bool:  # thicker than the coarse step
        return not (abs(q[0]) < 0.15 and q[1] < 0.6)

    def total(coarse: float) -> int:
        return sum(
            plan_rrt_connect(
                START,
                GOAL,
                LOWER,
                UPPER,
                thick_wall,
                rng_seed=s,
                resolution=0.004,
                coarse_resolution=coarse,
                simplify_steps=4,
            ).checks
            for s in range(4)
        )

    assert total(0.04) < 0.5 * total(0.0)


def test_check_budget_ends_an_impossible_query():
    def boxed_in(q: np.ndarray) -> bool:  # the goal sits in a closed ring
        return not (0.15 < np.linalg.norm(q - GOAL) < 0.2)

    res = plan_rrt_connect(
        START,
        GOAL,
        LOWER,
        UPPER,
        boxed_in,
        rng_seed=3,
        time_limit=30.0,
        resolution=0.01,
        max_checks=2000,
    )
    assert not res.success
    assert "2000 checks" in res.message
    assert res.checks < 2000 + 500  # stops soon after the budget (one extension's checks)
