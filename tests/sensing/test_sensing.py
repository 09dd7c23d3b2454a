"""The sensing layer (hybrid_nav.sensing): one home for the robot's geometry and limits and the
shared reflexes, importing no simulator, torch or OMPL."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np

from hybrid_nav.sensing import geometry
from hybrid_nav.sensing.reflexes import AvoidLayer, Escape, Odometry, avoidance_turn
from tests.helpers import ROOT


def test_the_sensing_layer_imports_no_simulator_torch_or_ompl() -> None:
    code = (
        "import sys\n"
        "import hybrid_nav.sensing.geometry, hybrid_nav.sensing.reflexes\n"
        "import hybrid_nav.neural.actor_critic, hybrid_nav.neural.sarsa\n"
        "import hybrid_nav.neural.mac, hybrid_nav.neural.homing\n"
        "import hybrid_nav.neural.gaussian_ac\n"
        "print('HEAVY', sorted(m for m in sys.modules if m.split('.')[0] in\n"
        "      ('pybullet', 'pybullet_data', 'torch', 'ompl')\n"
        "      or m.startswith(('hybrid_nav.sim', 'hybrid_nav.controllers.scripted'))))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert "HEAVY []" in out.stdout, out.stdout


def test_the_simulator_and_the_schema_take_the_geometry_from_the_sensing_layer() -> None:
    from hybrid_nav.scenario import ROBOT_BASE_SIZE
    from hybrid_nav.sim.assets import GEOMETRY, RobotGeometry
    from hybrid_nav.sim.robot import Robot
    from hybrid_nav.sim.sensors import BodySensors

    assert GEOMETRY is geometry.GEOMETRY and RobotGeometry is geometry.RobotGeometry
    assert ROBOT_BASE_SIZE == geometry.ROBOT_BASE_SIZE == (0.60, 0.50)
    assert (
        (Robot.MAX_SPEED, Robot.MAX_TURN) == (geometry.MAX_SPEED, geometry.MAX_TURN) == (0.8, 1.5)
    )
    # sim/sensors.py casts the rays with its own copy of these (until it takes them from here)
    np.testing.assert_array_equal(BodySensors.RAY_BEARINGS_DEG, geometry.RAY_BEARINGS_DEG)
    np.testing.assert_array_equal(Robot.RAY_BEARINGS_DEG, geometry.RAY_BEARINGS_DEG)
    assert (BodySensors.RAY_RANGE, BodySensors.RAY_INSET) == (
        geometry.RAY_RANGE,
        geometry.RAY_INSET,
    )


def test_the_scripted_controllers_re_export_the_reflexes() -> None:
    from hybrid_nav.controllers import scripted

    assert (scripted.AvoidLayer, scripted.Escape, scripted.Odometry, scripted.avoidance_turn) == (
        AvoidLayer,
        Escape,
        Odometry,
        avoidance_turn,
    )


def test_avoidance_turns_away_from_an_obstacle_on_the_left() -> None:
    rays = np.ones(len(geometry.RAY_BEARINGS_DEG))
    left = geometry.RAY_BEARINGS_DEG == 30.0
    rays[left] = 0.2
    turn, speed = avoidance_turn(rays, threshold=0.55, gain=1.2)
    assert turn < 0  # right, away from it
    assert 0.0 < speed < 1.0
    assert avoidance_turn(np.ones_like(rays), 0.55, 1.2) == (0.0, 1.0)


def test_odometry_integrates_a_quarter_circle() -> None:
    odo = Odometry()
    for _ in range(100):  # 1 m/s, pi/2 rad in 1 s
        odo.integrate(1.0, math.pi / 2, 0.01)
    r = 2 / math.pi
    assert math.isclose(odo.x, r, abs_tol=1e-4) and math.isclose(odo.y, r, abs_tol=1e-4)
    assert math.isclose(odo.yaw, math.pi / 2)
