"""The approach controllers' shared escape (``controllers.scripted.Escape``): out of a pocket
where no heading is clear by the cautious frontal test (``make demo``'s learned episode 0)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_nav.controllers.scripted import (
    Escape,
    StallBackOff,
    avoidance_turn,
    corridor_clearance,
)
from hybrid_nav.sim.robot import Robot

_B = np.radians(Robot.RAY_BEARINGS_DEG)


def _rays(
    segments: list[tuple[tuple[float, float], tuple[float, float]]], yaw: float
) -> np.ndarray:
    """Normalised rays of a base at the origin heading ``yaw`` among wall ``segments``
    (world frame); rays start on the base's outline, as the robot's."""
    from hybrid_nav.sim.assets import GEOMETRY

    hx, hy = GEOMETRY.base_length / 2, GEOMETRY.base_width / 2
    c, s = np.cos(_B), np.sin(_B)
    edge = np.minimum(hx / np.maximum(np.abs(c), 1e-6), hy / np.maximum(np.abs(s), 1e-6))
    out = np.full(len(_B), Robot.RAY_RANGE)
    for k, b in enumerate(_B):
        o = edge[k] * np.array([math.cos(yaw + b), math.sin(yaw + b)])
        d = np.array([math.cos(yaw + b), math.sin(yaw + b)])
        for p, q in segments:
            p, q = np.asarray(p, float), np.asarray(q, float)
            e = q - p
            den = d[0] * (-e[1]) - d[1] * (-e[0])
            if abs(den) < 1e-12:
                continue
            r = p - o
            t = (r[0] * (-e[1]) - r[1] * (-e[0])) / den
            u = (d[0] * r[1] - d[1] * r[0]) / den
            if 0 <= u <= 1 and 0 <= t < out[k]:
                out[k] = t
    return np.clip(out / Robot.RAY_RANGE, 0.0, 1.0)


def _box(cx: float, cy: float, h: float) -> list:
    a, b, c, d = (cx - h, cy - h), (cx + h, cy - h), (cx + h, cy + h), (cx - h, cy + h)
    return [(a, b), (b, c), (c, d), (d, a)]


def _walls(*spec: tuple[float, float]) -> list:
    """Long walls: ``(normal angle, distance)``."""
    out = []
    for na, dist in spec:
        n = np.array([math.cos(na), math.sin(na)])
        t = np.array([-n[1], n[0]])
        out.append((tuple(n * dist - 9 * t), tuple(n * dist + 9 * t)))
    return out


def test_corridor_clearance_sees_only_what_is_in_the_bases_way():
    free = np.ones(len(_B))
    assert corridor_clearance(free) == Robot.RAY_RANGE
    wall_ahead = _rays(_walls((0.0, 0.8)), 0.0)
    assert abs(corridor_clearance(wall_ahead) - 0.5) < 0.02  # 0.8 m - 0.3 m half length
    side_wall = _rays(_walls((math.pi / 2, 0.45)), 0.0)  # a wall alongside, 0.2 m off
    _, speed = avoidance_turn(side_wall, 0.55, 1.2)
    assert speed < 0.6 and corridor_clearance(side_wall) == Robot.RAY_RANGE


def test_a_clear_heading_within_one_turn_is_as_before():
    esc = Escape(10)
    esc.start(1.0)
    blocked, clear = _rays(_walls((0.0, 0.5)), 0.0), np.ones(len(_B))
    for _ in range(5):
        turn, speed = avoidance_turn(blocked, 0.55, 1.2)
        assert np.allclose(esc.command(blocked, turn, speed), [0.0, 0.8])
    turn, speed = avoidance_turn(clear, 0.55, 1.2)
    assert np.allclose(esc.command(clear, turn, speed), [0.6 * speed, 0.3 * turn])
    assert esc.left == 9 and not esc.stalled


def test_in_a_pocket_it_leaves_by_the_freest_corridor_after_a_full_turn():
    """The demo's corner: walls 0.44 m to the left and 0.41 m behind, a 0.3 m box across the
    diagonal. No heading has the frontal clearance the plain escape waits for (along a wall
    the oblique rays hit it), so it used to turn for ever; after one full turn it drives out
    along a free corridor."""
    pocket = _walls((math.pi / 2, 0.44), (math.pi, 0.41)) + _box(0.59, -0.76, 0.15)
    for yaw in np.linspace(-math.pi, math.pi, 73):
        rays = _rays(pocket, float(yaw))
        assert avoidance_turn(rays, 0.55, 1.2)[1] < 0.6  # never clear by the frontal test
    esc = Escape(10)
    esc.start(1.0)
    yaw, drove, turns = 1.69, 0, 0
    for _ in range(200):
        rays = _rays(pocket, yaw)
        turn, speed = avoidance_turn(rays, 0.55, 1.2)
        v, w = esc.command(rays, turn, speed)
        yaw += w * Robot.MAX_TURN * 0.1
        turns += v == 0.0
        if v > 0:
            drove += 1
            assert corridor_clearance(rays) >= 0.4
        if not esc.active:
            break
    assert drove == 10 and not esc.active
    assert esc.stalled and turns <= 80  # one turn (53 steps at 0.8) and a little


@pytest.mark.slow
def test_actor_critic_leaves_the_demo_corner():
    """``scenarios/learned.yaml``'s episode 0 start: the corner with the green distractor
    across it. The place-cell actor-critic's avoid layer turned on the spot there for the
    whole episode; now the robot is out within 25 s (ground truth, for the check only)."""
    from hybrid_nav.controllers.base import context_for, make_controller
    from hybrid_nav.scenario import load_scenario, packaged_scenario
    from hybrid_nav.sensing.phases import APPROACH
    from hybrid_nav.sensing.sensors import NavSensors
    from hybrid_nav.sim.world import World

    spec = load_scenario(packaged_scenario("learned"), controllers=False).world
    world = World(spec)
    try:
        world.seed_sensors(np.random.default_rng(0))
        world.robot.reset_pose(-2.588, 2.563, math.radians(96.7))
        world.step(1)
        sens = NavSensors(world)
        ctrl = make_controller("approach", "actor_critic")
        ctrl.reset(context_for(ctrl, np.random.default_rng(0), world))
        start = np.array(world.robot.pose()[:2])
        for _ in range(250):
            a = ctrl.act(APPROACH.encode(sens.sense()))
            world.robot.drive(float(a[0]) * Robot.MAX_SPEED, float(a[1]) * Robot.MAX_TURN)
            world.step(12)
        moved = float(np.hypot(*(np.array(world.robot.pose()[:2]) - start)))
        assert moved > 0.8, moved
    finally:
        world.close()


def test_a_held_bumper_is_a_stall_that_backs_off_towards_the_landmark():
    stall = StallBackOff()
    for _ in range(9):
        assert not stall.stalled(True)
    assert not stall.stalled(False)  # released: the count starts again
    for _ in range(9):
        stall.stalled(True)
    assert stall.stalled(True) and stall.active
    landmark = np.array([1.0, -0.7])  # ahead right
    cmds = []
    while stall.active:
        cmds.append(stall.command(landmark))
    assert len(cmds) == stall.back_steps
    assert all(v < 0 and w < 0 for v, w in cmds)  # backwards, turning right, towards it


def test_actor_critic_backs_off_when_pressed_near_the_goal():
    """Near the goal the avoid layer ignores the rays (the table trips them); a base pressed
    against the table for a second backs off instead of pushing on (a sampled world timed
    out so)."""
    from hybrid_nav.controllers.base import make_controller

    ctrl = make_controller("approach", "actor_critic")
    ctrl.reset(None)
    learner = ctrl.learner if hasattr(ctrl, "learner") else ctrl
    obs = np.zeros(26, np.float32)
    b = math.radians(-35.0)
    obs[:6] = [1.0, math.sin(b), math.cos(b), -0.1, 0.5, 0.12]  # seen 1.2 m away, 35 deg right
    obs[6:25] = 1.0
    obs[6 + 5] = 0.0  # the table's corner against the front right
    obs[25] = 1.0  # bumper
    acts = [np.asarray(learner.act(obs, explore=False)) for _ in range(16)]
    assert any(a[0] < 0 for a in acts[9:16]), acts
