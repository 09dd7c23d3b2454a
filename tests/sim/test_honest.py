"""The honest decision path and the wheeled base: wheel odometry that drifts, slip, bumper
direction, the grasp check from the gripper, the sensor facade, the segmentation-mask ground
truth and the scenario keys ``world.robot.base`` / ``world.robot.noise``."""

from __future__ import annotations

import collections
import functools
import math
import sys
import types
import weakref
from pathlib import Path

import numpy as np
import pybullet as p
import pytest
from py_trees.common import Status

from hybrid_nav.behaviours import make, reset_blackboard
from hybrid_nav.behaviours.geometry import front_contact
from hybrid_nav.controllers.base import context_for, is_privileged, make_controller
from hybrid_nav.runner.grasp_adapter import apply_grasp_action, grasp_observation
from hybrid_nav.runner.sim_episode import SimEpisode
from hybrid_nav.scenario import ScenarioError, WorldSpec, load_scenario, parse_scenario
from hybrid_nav.sensing.sensors import NavSensors
from hybrid_nav.sim.robot import ARM_STOW, FINGER_CLOSED, Robot
from hybrid_nav.sim.world import Bodies, World


def _world(base: str = "diff_drive", **noise: float) -> World:
    spec = WorldSpec()
    spec.robot.base = base
    for k, v in noise.items():
        setattr(spec.robot.noise, k, v)
    return World(spec)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _relative(
    p0: tuple[float, float, float], p1: tuple[float, float, float]
) -> tuple[float, float, float]:
    """``p1`` in the frame of ``p0``."""
    c, s = math.cos(p0[2]), math.sin(p0[2])
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    return c * dx + s * dy, -s * dx + c * dy, _wrap(p1[2] - p0[2])


# ------------------------------------------------------------------------------ wheel odometry
def test_diff_drive_odometry_drifts_but_tracks() -> None:
    with _world("diff_drive", odometry=0.02) as w:
        w.seed_sensors(np.random.default_rng(5))
        r = w.robot
        r.reset_pose(-1.5, -1.5, 0.0)
        w.step(30)
        r.sensors.reset_odometry()
        true0 = r.pose()
        # a loop: ahead, turn, ahead, turn, ahead (about 3.5 m and 200 degrees)
        for v, om, secs in (
            (0.5, 0.0, 3.0),
            (0.0, 1.0, 1.5),
            (0.5, 0.0, 2.0),
            (0.2, 0.6, 2.0),
            (0.4, 0.0, 1.5),
        ):
            for _ in range(int(secs * 120)):
                r.drive(v, om)
                w.step(1)
        truth = _relative(true0, r.pose())
        odom = r.odometry()
        err = math.hypot(truth[0] - odom[0], truth[1] - odom[1])
        travelled = r.sensors.odometry.distance
        assert travelled > 3.0
        assert err > 0.005, "noisy encoders should not reproduce the true pose exactly"
        assert err < 0.1 * travelled, (truth, odom)
        assert abs(_wrap(truth[2] - odom[2])) < math.radians(10)


def test_odometry_is_not_the_simulator_pose() -> None:
    """The odometry frame starts at (0, 0, 0) wherever the robot is put down."""
    with _world("planar") as w:
        w.robot.reset_pose(1.0, -2.0, 1.0)
        w.step(5)
        assert np.allclose(w.robot.odometry(), 0.0, atol=1e-3)


def test_diff_drive_slips_when_pushed_and_when_stalled() -> None:
    with _world("diff_drive", odometry=0.0) as w:
        r = w.robot
        r.reset_pose(-1.5, -1.5, 0.0)
        w.step(30)
        r.sensors.reset_odometry()
        before = r.pose()
        # a hard sideways shove (wheels holding still): the tyres slide, the encoders see nothing
        for _ in range(36):
            r.drive(0.0, 0.0)
            p.applyExternalForce(
                r.body,
                -1,
                [0.0, 1800.0, 0.0],
                [0.0, 0.0, 0.0],
                p.LINK_FRAME,
                physicsClientId=w.client,
            )
            w.step(1)
        w.step(60)
        moved = _relative(before, r.pose())
        assert abs(moved[1]) > 0.03
        assert math.hypot(*r.odometry()[:2]) < 0.01
        # stalled against the wall: the wheels spin, the base stays, the odometry runs on
        half = r.geometry.base_length / 2
        r.reset_pose(3.0 - half - 0.02, 0.0, 0.0)  # 2 cm from the east wall, facing it
        w.step(30)
        x0 = r.pose()[0]
        for _ in range(360):
            r.drive(0.6, 0.0)
            w.step(1)
        moved = r.pose()[0] - x0
        assert moved < 0.08
        assert r.odometry()[0] > moved + 1.0  # travel that did not happen


# ------------------------------------------------------------------------------ bumper
@pytest.mark.parametrize("base", ["planar", "diff_drive"])
def test_bumper_reports_where_the_base_was_hit_from(base: str) -> None:
    with _world(base) as w:
        r = w.robot
        t = w.table
        half = r.geometry.base_length / 2
        r.reset_pose(t.x - t.depth / 2 - half - 0.15, t.y, 0.0)  # facing the table's front
        w.step(10)
        for _ in range(180):
            r.drive(0.3, 0.0)
            w.step(1)
        contacts = r.bumper_contacts()
        assert contacts and front_contact(contacts, half)
        assert all(abs(c.bearing_deg) < 20 for c in contacts)
        assert not hasattr(contacts[0], "body")
        # backing into the table: hit from behind
        r.reset_pose(t.x - t.depth / 2 - half - 0.15, t.y, math.pi)
        w.step(10)
        for _ in range(180):
            r.drive(-0.3, 0.0)
            w.step(1)
        contacts = r.bumper_contacts()
        assert contacts and not front_contact(contacts, half)
        assert all(abs(c.bearing_deg) > 160 for c in contacts)


# ------------------------------------------------------------------------------ both bases
def test_diff_drive_follows_commands_and_holds_still_under_the_arm() -> None:
    with _world("diff_drive", odometry=0.0) as w:
        r = w.robot
        r.reset_pose(-1.5, -0.5, math.radians(30))
        w.step(30)
        p0 = r.pose()
        for _ in range(240):  # 0.5 m/s for 2 s: 1 m, less the 1.5 m/s^2 speed ramp
            r.drive(0.5, 0.0)
            w.step(1)
        moved = _relative(p0, r.pose())
        assert 0.85 < moved[0] < 1.0 and abs(moved[1]) < 0.03 and abs(moved[2]) < 0.03
        p0 = r.pose()
        for _ in range(120):  # turn at 1 rad/s for 1 s
            r.drive(0.0, 1.0)
            w.step(1)
        turned = _relative(p0, r.pose())
        assert math.hypot(turned[0], turned[1]) < 0.12  # still coasting from the straight
        assert math.radians(30) < turned[2] < math.radians(57)  # ramping down, then round
        r.drive(0.0, 0.0)
        w.step(120)
        p0 = r.pose()
        r.set_arm_targets(np.array([0.4, -0.4, 0.3, -2.1, 0.2, 1.9, 0.3]))  # a sudden swing
        w.step(240)
        moved = _relative(p0, r.pose())
        assert math.hypot(moved[0], moved[1]) < 0.03 and abs(moved[2]) < math.radians(2)


def test_diff_drive_cameras_and_rays_work() -> None:
    with _world("diff_drive") as w:
        r = w.robot
        r.reset_pose(0.0, 0.0, 0.0)  # facing the table at x = 2 (lecture defaults)
        w.step(30)
        percept = NavSensors(w).sense(forward=True)
        assert percept.landmark.in_sight and abs(percept.landmark.bearing_deg) < 5
        assert percept.forward is not None and percept.forward.in_sight
        front = percept.ranges.distances[np.abs(percept.ranges.bearings_deg) < 1][0]
        face = w.table.x - w.table.depth / 2 - r.geometry.base_length / 2
        assert abs(front - face) < 0.05


# ------------------------------------------------------------------------------ VerifyLift
def _docked_episode(base: str) -> tuple[World, SimEpisode]:
    w = _world(base)
    r = w.robot
    r.reset_pose(*w.table.docked_pose(r.geometry.base_length / 2), arm=ARM_STOW)
    w.place_can((0.15, 0.05))
    w.step(30)
    ctx = SimEpisode(w, {"grasp": "ik"}, np.random.default_rng(0))
    reset_blackboard(ctx)
    return w, ctx


def _verify(ctx: SimEpisode, ticks: int = 60) -> Status:
    b = make("verify_lift", timeout_s=3.0)
    for _ in range(ticks):
        b.tick_once()
        if b.status in (Status.SUCCESS, Status.FAILURE):
            return b.status
        ctx.advance(0.1)
    return b.status


@pytest.mark.slow
def test_verify_lift_from_the_gripper_real_lift_succeeds() -> None:
    w, ctx = _docked_episode("diff_drive")
    try:
        ctrl = ctx.controller("grasp")  # the perceiving ik, through the sensor facade
        ctrl.reset(ctx.control_context(ctrl))
        while not ctrl.done:
            apply_grasp_action(w, ctrl.act(grasp_observation(w)))
            w.step(6)
        assert w.can_lift_height() > 0.05  # the scorer agrees
        assert _verify(ctx) == Status.SUCCESS
    finally:
        w.close()
        reset_blackboard(None)


def test_verify_lift_from_the_gripper_empty_close_fails() -> None:
    w, ctx = _docked_episode("planar")
    try:
        w.place_can((0.15, 0.38))  # out of the hand's way
        w.robot.set_gripper(FINGER_CLOSED)
        w.step(60)
        assert w.robot.gripper().width < 0.005  # closed fully: nothing between the fingers
        assert _verify(ctx) == Status.FAILURE
        from py_trees.blackboard import Blackboard

        assert Blackboard.get("/failure") == "GRASP_SLIPPED"
    finally:
        w.close()
        reset_blackboard(None)


# ------------------------------------------------------------------------------ the guard
_STOP = frozenset(sys.stdlib_module_names) | {
    "numpy",
    "py_trees",
    "pydantic",
    "pydantic_core",
    "typing_extensions",
    "_pytest",
    "pytest",
}
"""Modules whose dicts (and classes) the walk does not enter: they hold no simulator."""


def _module_name(obj: object) -> str:
    if isinstance(obj, types.ModuleType):
        return obj.__name__
    name = getattr(obj, "__module__", None)
    return name if isinstance(name, str) else ""


def _stopped(name: str) -> bool:
    return name.split(".")[0] in _STOP


def _banned(obj: object) -> str | None:
    """Why ``obj`` must not be reachable from the decision path (None: it may be)."""
    if isinstance(obj, types.ModuleType):
        if obj.__name__.split(".")[0] == "pybullet" or obj.__name__.startswith("hybrid_nav.sim"):
            return f"module {obj.__name__}"
        return None
    if isinstance(obj, (types.FunctionType, types.BuiltinFunctionType, type)):
        mod = _module_name(obj)
        if mod.split(".")[0] == "pybullet" or mod.startswith("hybrid_nav.sim"):
            return f"{type(obj).__name__} {mod}.{getattr(obj, '__qualname__', obj)}"
        return None
    if isinstance(obj, (World, Robot, Bodies, SimEpisode, NavSensors)):
        return f"a {type(obj).__name__}"
    mod = _module_name(type(obj))
    if mod.startswith("hybrid_nav.sim") or mod.split(".")[0] == "pybullet":
        return f"an instance of {mod}.{type(obj).__qualname__}"
    return None


def _children(obj: object) -> list[tuple[str, object]]:
    """The references a walk follows from ``obj``: attributes (``__dict__``, every slot of the
    class and its bases), container items, a function's ``__globals__``, closure cells,
    defaults and ``__wrapped__``, a bound method's ``__func__`` and ``__self__``, a property's
    ``fget``/``fset``/``fdel`` (not evaluated), a class's attributes and bases, a module's dict
    (but not a stdlib, numpy, py_trees or pydantic module's, nor such a class's), weak
    references' referents and callbacks, partials' parts."""
    out: list[tuple[str, object]] = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += [(f"[{k!r}] (key)", k), (f"[{k!r}]", v)]
        return out
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [(f"[{i}]", v) for i, v in enumerate(obj)]
    if isinstance(obj, types.ModuleType):
        return [] if _stopped(obj.__name__) else [(f".{k}", v) for k, v in vars(obj).items()]
    if isinstance(obj, types.FunctionType):
        if _stopped(_module_name(obj)):
            return []
        out += [
            (".__globals__", obj.__globals__),
            (".__defaults__", obj.__defaults__),
            (".__kwdefaults__", obj.__kwdefaults__),
            (".__dict__", obj.__dict__),
        ]
        for name, cell in zip(obj.__code__.co_freevars, obj.__closure__ or (), strict=True):
            try:
                out.append((f".__closure__[{name}]", cell.cell_contents))
            except ValueError:  # an empty cell
                pass
        return out
    if isinstance(obj, (types.MethodType, types.BuiltinMethodType, types.MethodWrapperType)):
        return [(".__self__", getattr(obj, "__self__", None))] + (
            [(".__func__", obj.__func__)] if isinstance(obj, types.MethodType) else []
        )
    if isinstance(obj, property):
        return [(".fget", obj.fget), (".fset", obj.fset), (".fdel", obj.fdel)]
    if isinstance(obj, (classmethod, staticmethod)):
        return [(".__func__", obj.__func__)]
    if isinstance(obj, weakref.ref):
        return [("()", obj()), (".__callback__", obj.__callback__)]
    if isinstance(obj, functools.partial):
        return [(".func", obj.func), (".args", obj.args), (".keywords", obj.keywords)]
    if isinstance(obj, type):
        if _stopped(obj.__module__):
            return []
        return [(f".{k}", v) for k, v in vars(obj).items()] + [
            (f".__bases__[{i}]", b) for i, b in enumerate(obj.__bases__) if b is not object
        ]
    if isinstance(obj, np.ndarray):
        return [("[item]", v) for v in obj.ravel()] if obj.dtype == object else []
    out.append(("(type)", type(obj)))
    if hasattr(obj, "__dict__") and isinstance(vars(obj), dict):
        out += [(f".{k}", v) for k, v in vars(obj).items()]
    for cls in type(obj).__mro__:
        slots = cls.__dict__.get("__slots__", ())
        for name in (slots,) if isinstance(slots, str) else slots:
            try:
                out.append((f".{name}", getattr(obj, name)))
            except AttributeError:
                pass
    return out


def _live(obj: object) -> str | None:
    """The simulator's live objects (not its code): a World, a Robot, its sensors, an episode."""
    from hybrid_nav.sim.sensors import BodySensors, SensorPort

    if isinstance(obj, (World, Robot, Bodies, SimEpisode, NavSensors, BodySensors, SensorPort)):
        return f"a {type(obj).__name__}"
    return None


def _routes(root: object, label: str, limit: int = 300_000, banned=_banned) -> list[str]:
    """Every route (up to 5) from ``root`` to something ``banned``, as an access path."""
    seen: set[int] = set()
    found: list[str] = []
    queue: collections.deque[tuple[object, str]] = collections.deque([(root, label)])
    keep = []  # the objects walked stay alive, so no id is reused
    while queue and len(seen) < limit and len(found) < 5:
        obj, path = queue.popleft()
        if id(obj) in seen or obj is None or isinstance(obj, (int, float, complex, str, bytes)):
            continue
        seen.add(id(obj))
        keep.append(obj)
        why = banned(obj)
        if why is not None:
            found.append(f"{path} -> {why}")
            continue
        queue.extend((child, path + step) for step, child in _children(obj))
    assert len(seen) < limit, f"the walk from {label} did not end in {limit} objects"
    return found


def _reachable(root: object, limit: int = 300_000) -> list[object]:
    """Everything :func:`_routes` would walk from ``root`` (for isinstance checks)."""
    seen: dict[int, object] = {}
    stack = [root]
    while stack and len(seen) < limit:
        obj = stack.pop()
        if id(obj) in seen or obj is None or isinstance(obj, (int, float, complex, str, bytes)):
            continue
        seen[id(obj)] = obj
        stack.extend(child for _, child in _children(obj))
    return list(seen.values())


def test_the_guard_finds_routes_it_is_shown() -> None:
    """The guard itself: routes through a slot, a closure, a function's globals, a bound
    method, a property's getter and a weak reference are all found."""
    with _world("planar") as w:

        class Slotted:
            __slots__ = ("hidden",)

        held = Slotted()
        held.hidden = {"deep": [w.client, (w.robot.sensors,)]}
        assert _routes(held, "h") == [
            "h.hidden['deep'][1][0] -> an instance of hybrid_nav.sim.sensors.BodySensors"
        ]
        robot = w.robot

        def closure() -> object:
            return robot

        assert "f.__closure__[robot] -> a Robot" in _routes(closure, "f")
        assert _routes(types.SimpleNamespace(m=closure.__call__), "n")  # a method wrapper
        assert "n.m.__self__ -> a Robot" in _routes(types.SimpleNamespace(m=robot.drive), "n")
        assert _routes(types.SimpleNamespace(g=_routes), "n")  # the module globals: World
        prop = type("P", (), {"x": property(lambda self: robot)})()
        assert "p(type).x.fget.__closure__[robot] -> a Robot" in _routes(prop, "p")
        assert _routes(weakref.ref(w), "r") == ["r() -> a World"]


@pytest.mark.slow
def test_nothing_reachable_from_the_decision_path_leads_to_the_simulator() -> None:
    """What behaviours get (``/episode``) and what non-privileged controllers get (their
    ControlContext, in the tree and on the evaluation path): no route through attributes,
    slots, closures, globals, bound methods or properties reaches the pybullet module, a World,
    a Robot, an episode, or anything of ``hybrid_nav.sim``."""
    from py_trees.blackboard import Blackboard

    rng = np.random.default_rng(0)
    with _world("planar") as w:
        ctx = SimEpisode(w, {"approach": "actor_critic", "dock": "sarsa", "grasp": "ik"}, rng)
        reset_blackboard(ctx)
        try:
            ctx.sense(forward=True)
            handle = Blackboard.get("/episode")
            roots: dict[str, object] = {"/episode": handle}
            for phase, name in (
                ("approach", "scripted"),
                ("dock", "scripted"),
                ("approach", "actor_critic"),
                ("dock", "sarsa"),
                ("grasp", "ik"),
            ):
                ctrl = make_controller(phase, name)
                assert not is_privileged(ctrl)
                roots[f"{phase}.{name}.context"] = ctx.control_context(ctrl)
                roots[f"context_for({phase}.{name})"] = context_for(ctrl, rng, w)
            roots["ctx.controller('approach').context"] = ctx.control_context(
                ctx.controller("approach")
            )
            # what their calls return is plain data too (hybrid_nav.readings, numpy, perception)
            percept = handle.sense(forward=True)
            s = handle.facade
            roots.update(
                {
                    "sense()": percept,
                    "sense(omni=False)": handle.sense(omni=False, forward=True),
                    "ranges()": s.ranges(),
                    "bumper()": s.bumper(),
                    "odometry()": s.odometry(),
                    "arm_q()": s.arm_q(),
                    "gripper()": s.gripper(),
                    "omni_frame()": s.omni_frame(),
                    "forward_frame()": s.forward_frame(),
                    "omni_landmark()": s.omni_landmark(),
                    "forward_landmark()": s.forward_landmark(),
                    "wrist_depth()": s.wrist_depth(),
                    "forward_picture()": s.forward_picture(160, 120),
                    "geometry": s.geometry,
                    "approach_obs()": handle.approach_obs(percept),
                    "dock_obs()": handle.dock_obs(percept),
                    "face()": handle.face(percept),
                    "staging_goal()": handle.staging_goal(percept, 0.3),
                    "landmark_height()": handle.landmark_height(percept),
                    "grasp_obs()": handle.grasp_obs(),
                    "gripper() (ctx)": handle.gripper(),
                    "segments": handle.segments,
                    "counters": handle.counters,
                }
            )
            routes = [r for label, root in roots.items() for r in _routes(root, label)]
            assert not routes, "\n".join(routes)
            # the controllers a behaviour is handed: their own code may import the simulator's
            # modules, but nothing in them leads to its live objects
            live = [
                r
                for phase in ("approach", "dock", "grasp")
                for r in _routes(handle.controller(phase), phase, banned=_live)
            ]
            assert not live, "\n".join(live)
            # and what they decide from is all there
            assert handle.time == ctx.time and handle.rng is ctx.rng
            percept = handle.sense(omni=False)
            assert percept.ranges.distances.shape == (19,)
            assert handle.odometry() == ctx.odometry()
            assert handle.facade.omni_landmark() is not None
            for name in ("world", "sensors", "can_held", "can_lift_height", "kept", "rejected"):
                assert not hasattr(handle, name), name
            with pytest.raises(AttributeError):
                handle.world = w
        finally:
            reset_blackboard(None)
        # a privileged baseline does get the world, and the guard sees it
        oracle = make_controller("grasp", "ik_oracle")
        assert _routes(context_for(oracle, rng, w), "oracle")[0].startswith("oracle.world")


def test_facade_hides_the_world_from_non_privileged_controllers() -> None:
    with _world("planar") as w:
        ctx = SimEpisode(w, {"approach": "scripted", "grasp": "ik"}, np.random.default_rng(0))
        ctx.sense(forward=True)
        ctrl = ctx.controller("approach")
        assert not is_privileged(ctrl)
        cc = ctx.control_context(ctrl)
        assert cc.world is None
        reach = _reachable(cc)
        banned = (World, Robot, Bodies, SimEpisode, NavSensors)
        assert not [o for o in reach if isinstance(o, banned)]
        # but it does read the robot's sensors
        s = cc.sensors
        assert s.ranges().distances.shape == (19,)
        assert s.omni_landmark() is not None and s.forward_landmark() is not None
        assert s.omni_frame() is not None and s.omni_frame().rgb.ndim == 3
        assert len(s.arm_q()) == 7 and s.gripper().width > 0.07
        assert Path(s.arm_urdf).exists()
        assert not hasattr(s, "world") and not hasattr(s, "robot")
        with pytest.raises(AttributeError):
            s.world = w  # slots: nothing can be hung on the facade either
        # the evaluation path builds the same context
        assert context_for(ctrl, np.random.default_rng(0), w).world is None
        # the perceiving grasp is not privileged: it sees the can with the wrist camera
        ik = ctx.controller("grasp")
        assert not is_privileged(ik) and ctx.control_context(ik).world is None
        assert ctx.control_context(ik).sensors.wrist_depth().depth.ndim == 2
        # a picture of a behaviour's own size (visual homing's 160 x 120), rendered on demand
        assert s.forward_picture(160, 120).rgb.shape == (120, 160, 3)
        assert not [o for o in _reachable(cc) if isinstance(o, banned)]
        # a privileged baseline does get the world
        oracle = make_controller("grasp", "ik_oracle")
        assert is_privileged(oracle) and context_for(oracle, np.random.default_rng(0), w).world is w


# ------------------------------------------------------------------------------ ground truth
def test_ground_truth_ablation_respects_occlusion() -> None:
    spec = WorldSpec.model_validate(
        {"obstacles": [{"position": [0.6, 0.0], "size": [0.3, 1.0, 1.6]}]}
    )
    spec.robot.base = "planar"
    with World(spec) as w:
        gt = NavSensors(w, ground_truth=True)
        r = w.robot
        r.reset_pose(-0.5, 0.0, 0.0)  # the tall box stands between the robot and the landmark
        w.step(2)
        assert not gt.sense().landmark.in_sight
        r.reset_pose(0.3, 1.3, -0.5)  # off to the side, a clear view of the table's front
        w.step(2)
        seen = gt.sense().landmark
        assert seen.in_sight and seen.pixels > 0
        bearing, _ = w.landmark_bearing()
        assert abs(seen.bearing_deg - bearing) < 1e-6
        r.reset_pose(2.9 - 0.35, 0.0, math.pi)  # behind the table: the hood hides the plate
        w.step(2)
        assert not gt.sense().landmark.in_sight


# ------------------------------------------------------------------------------ scenario keys
def test_scenario_base_and_noise_keys(tmp_path: Path) -> None:
    ok = parse_scenario(
        {"world": {"robot": {"base": "diff_drive", "noise": {"rays_m": 0.0, "image": 1.5}}}}
    )
    assert ok.world.robot.base == "diff_drive"
    assert ok.world.robot.noise.rays_m == 0.0 and ok.world.robot.noise.odometry == 0.01
    cases = [
        (
            "world:\n  robot:\n    base: tank\n",
            "world.robot.base (line 3): expected 'diff_drive' or 'planar', got string 'tank'",
        ),
        ("world:\n  robot:\n    noise: {rays_m: -0.1}\n", "world.robot.noise.rays_m (line 3)"),
        (
            "world:\n  robot:\n    noise:\n      odometry: true\n",
            "world.robot.noise.odometry (line 4): expected a number, got boolean true",
        ),
        (
            "world:\n  robot:\n    noise: {wheels: 1}\n",
            "world.robot.noise.wheels (line 3): unknown key",
        ),
    ]
    for text, expected in cases:
        path = tmp_path / "bad.yaml"
        path.write_text(text)
        with pytest.raises(ScenarioError) as exc:
            load_scenario(path)
        msg = str(exc.value)
        assert "\n" not in msg and msg.startswith(str(path)) and expected in msg, msg


def test_validate_reports_a_bad_base_as_a_user_sees_it(tmp_path: Path, capsys) -> None:
    from hybrid_nav.cli import main

    good = tmp_path / "good.yaml"
    good.write_text("world:\n  robot:\n    base: diff_drive\n    noise: {odometry: 0.02}\n")
    assert main(["validate", str(good)]) == 0
    bad = tmp_path / "bad.yaml"
    bad.write_text("world:\n  robot:\n    base: diff_drive\n    noise: {image: -1}\n")
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert f"{bad}: world.robot.noise.image (line 4)" in err


def test_home_behaviour_sees_through_the_sensor_facade() -> None:
    """Visual homing's 160 x 120 forward picture comes from the facade (with the camera's pixel
    noise, as every behaviour's camera), not from the robot object."""
    from hybrid_nav.behaviours import homing

    with _world("planar") as w:
        ctx = SimEpisode(w, {}, np.random.default_rng(0))
        calls = []
        real = ctx.facade

        class Counting:
            def forward_picture(self, width: int, height: int):  # noqa: ANN202
                calls.append((width, height))
                return real.forward_picture(width, height)

        ctx.facade = Counting()
        a, b = homing._picture(ctx), homing._picture(ctx)
        assert calls == [(160, 120), (160, 120)] and a.shape == (120, 160, 3)
        assert not np.array_equal(a, b)  # the pixel noise: two pictures of one pose differ
