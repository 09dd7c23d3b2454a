"""Tests for hybrid_nav.planning.kinematics (PyBullet is used here only as the FK reference)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pybullet as p
import pybullet_data
import pytest

from hybrid_nav.planning.kinematics import (
    PANDA_JOINTS,
    ArmKinematics,
    ArmSpec,
    grasp_candidates,
    pose_error,
    pose_from_pos_quat,
)

PANDA_URDF = str(Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf")


@pytest.fixture(scope="module")
def kin() -> ArmKinematics:
    return ArmKinematics(ArmSpec(PANDA_URDF))


@pytest.fixture(scope="module")
def bullet_panda():
    cid = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(
            PANDA_URDF, [0, 0, 0], [0, 0, 0, 1], useFixedBase=True, physicsClientId=cid
        )
        yield cid, body
    finally:
        p.disconnect(cid)


def _bullet_index(cid, body):
    joints, links = {}, {}
    for j in range(p.getNumJoints(body, physicsClientId=cid)):
        info = p.getJointInfo(body, j, physicsClientId=cid)
        joints[info[1].decode()] = j
        links[info[12].decode()] = j
    return joints, links


def test_spec_defaults():
    s = ArmSpec("x.urdf")
    assert s.joint_names == PANDA_JOINTS == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert s.base_frame == "panda_link0" and s.ee_frame == "panda_grasptarget"


def test_limits(kin):
    assert kin.nq == 7
    assert kin.lower.shape == kin.upper.shape == (7,)
    assert np.all(kin.lower < kin.upper)
    np.testing.assert_allclose(kin.upper[3], 0.0, atol=1e-3)  # panda_joint4 in [-3.07, -0.07]


def test_fk_matches_pybullet(kin, bullet_panda):
    cid, body = bullet_panda
    joints, links = _bullet_index(cid, body)
    ee = links["panda_grasptarget"]
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = kin.random_q(rng)
        for name, qi in zip(PANDA_JOINTS, q, strict=True):
            p.resetJointState(body, joints[name], float(qi), physicsClientId=cid)
        # fingers at random openings must not matter (they are locked in the model)
        for name in ("panda_finger_joint1", "panda_finger_joint2"):
            p.resetJointState(body, joints[name], float(rng.uniform(0, 0.04)), physicsClientId=cid)
        st = p.getLinkState(body, ee, computeForwardKinematics=True, physicsClientId=cid)
        T_pb = pose_from_pos_quat(st[4], st[5])
        T = kin.fk(q)
        np.testing.assert_allclose(T[:3, 3], T_pb[:3, 3], atol=1e-6)
        np.testing.assert_allclose(T[:3, :3], T_pb[:3, :3], atol=1e-6)


def test_jacobian_matches_finite_differences(kin):
    rng = np.random.default_rng(1)
    q = kin.random_q(rng)
    J = kin.jacobian(q)
    T0 = kin.fk(q)
    h = 1e-6
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = h
        T1 = kin.fk(q + dq)
        v = (T1[:3, 3] - T0[:3, 3]) / h
        dR = (T1[:3, :3] - T0[:3, :3]) / h @ T0[:3, :3].T  # skew(w) in base frame
        w = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
        np.testing.assert_allclose(J[:3, i], v, atol=1e-4)
        np.testing.assert_allclose(J[3:, i], w, atol=1e-4)


def _merged_urdf(tmp_path: Path) -> str:
    """Panda on a planar virtual base (base_x, base_y, base_yaw) plus a fixed mount."""
    panda = ET.parse(PANDA_URDF).getroot()
    robot = ET.Element("robot", name="mobile_panda")

    def link(name):
        el = ET.SubElement(robot, "link", name=name)
        inert = ET.SubElement(el, "inertial")
        ET.SubElement(inert, "mass", value="1.0")
        ET.SubElement(inert, "inertia", ixx="0.1", ixy="0", ixz="0", iyy="0.1", iyz="0", izz="0.1")

    def joint(name, jtype, parent, child, xyz="0 0 0", rpy="0 0 0", axis=None, lim=None):
        el = ET.SubElement(robot, "joint", name=name, type=jtype)
        ET.SubElement(el, "parent", link=parent)
        ET.SubElement(el, "child", link=child)
        ET.SubElement(el, "origin", xyz=xyz, rpy=rpy)
        if axis:
            ET.SubElement(el, "axis", xyz=axis)
        if lim:
            ET.SubElement(
                el, "limit", lower=str(lim[0]), upper=str(lim[1]), effort="100", velocity="1"
            )

    for n in ("world", "vx", "vy", "base_link", "mount"):
        link(n)
    joint("base_x", "prismatic", "world", "vx", axis="1 0 0", lim=(-10, 10))
    joint("base_y", "prismatic", "vx", "vy", axis="0 1 0", lim=(-10, 10))
    joint("base_yaw", "revolute", "vy", "base_link", axis="0 0 1", lim=(-3.14, 3.14))
    joint("mount_joint", "fixed", "base_link", "mount", xyz="0.1 -0.05 0.35", rpy="0 0 0.3")
    for el in panda:
        robot.append(el)
    joint("arm_mount", "fixed", "mount", "panda_link0", xyz="0 0 0.02")
    path = tmp_path / "mobile_panda.urdf"
    ET.ElementTree(robot).write(path)
    return str(path)


def test_merged_urdf_same_kinematics(kin, tmp_path):
    kin2 = ArmKinematics(ArmSpec(_merged_urdf(tmp_path)), n_seed_cache=64)
    assert kin2.nq == 7
    np.testing.assert_allclose(kin2.lower, kin.lower)
    rng = np.random.default_rng(2)
    for _ in range(10):
        q = kin.random_q(rng)
        np.testing.assert_allclose(kin2.fk(q), kin.fk(q), atol=1e-9)
        np.testing.assert_allclose(kin2.jacobian(q), kin.jacobian(q), atol=1e-9)
    T = kin.fk(kin.random_q(rng))
    r = kin2.ik(T, None, rng)
    assert r.success


def test_ik_round_trip(kin):
    rng = np.random.default_rng(3)
    n, ok = 100, 0
    for _ in range(n):
        T = kin.fk(kin.random_q(rng))
        r = kin.ik(T, None, rng)
        assert r.q.shape == (7,)
        if r.success:
            ok += 1
            pe, re = pose_error(kin.fk(r.q), T)
            assert pe <= 1e-3 and re <= 1e-2
            assert abs(pe - r.pos_error) < 1e-12 and abs(re - r.rot_error) < 1e-12
            assert kin.within_limits(r.q)
    assert ok / n >= 0.97


def test_ik_pos_quat_target_and_seed(kin):
    rng = np.random.default_rng(4)
    q0 = kin.random_q(rng)
    T = kin.fk(q0)
    # quaternion (x, y, z, w) of T, checked against PyBullet's convention
    quat = pin.Quaternion(T[:3, :3]).coeffs()
    R_pb = np.array(p.getMatrixFromQuaternion(quat.tolist())).reshape(3, 3)
    np.testing.assert_allclose(R_pb, T[:3, :3], atol=1e-9)
    r = kin.ik((T[:3, 3], quat), q0 + 0.05 * rng.standard_normal(7), rng)
    assert r.success and r.restarts == 0
    # exact seed: no iterations needed
    r = kin.ik(T, q0, rng)
    assert r.success and r.iterations == 0


def test_ik_position_only(kin):
    rng = np.random.default_rng(5)
    ok = 0
    for _ in range(30):
        T = kin.fk(kin.random_q(rng))
        r = kin.ik(T, None, rng, position_only=True)
        ok += r.success
        if r.success:
            assert np.linalg.norm(kin.fk(r.q)[:3, 3] - T[:3, 3]) <= 1e-3
            assert kin.within_limits(r.q)
    assert ok == 30


def test_ik_unreachable_fails_fast(kin):
    rng = np.random.default_rng(6)
    T = np.eye(4)
    T[:3, 3] = [3.0, 0.0, 0.5]
    r = kin.ik(T, None, rng, max_restarts=5)
    assert not r.success
    assert r.seconds < 0.2
    assert kin.within_limits(r.q)


def test_grasp_candidates_geometry():
    can = np.array([0.55, 0.2, 0.3])
    radius, height = 0.033, 0.12
    cands = grasp_candidates(can, radius, height, n_yaw=16, n_pitch=3)
    assert len(cands) == 48
    for T in cands:
        R = T[:3, :3]
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        y, z = R[:, 1], R[:, 2]  # y: finger closing axis, z: approach
        assert abs(y[2]) < 1e-12  # closing axis horizontal = perpendicular to the can axis
        assert abs(y @ z) < 1e-12
        assert z[2] <= 1e-12  # never approaching from below
        pos = T[:3, 3]
        # grasp point on the can axis, inside the can's height
        assert np.hypot(*(pos[:2] - can[:2])) < 1e-12
        assert can[2] - height / 2 <= pos[2] <= can[2] + height / 2
        # the closing line passes through the axis: both fingers at +/- radius are on the can
        for s in (-1, 1):
            f = pos + s * radius * y
            assert np.hypot(*(f[:2] - can[:2])) == pytest.approx(radius)
    # pitch range: a side (horizontal) and a top-down approach are present
    zs = np.array([T[2, 2] for T in cands])
    assert np.isclose(zs.max(), 0.0) and np.isclose(zs.min(), -1.0)
    # preference: the first candidate approaches from the robot's side (base origin)
    heading = can[:2] / np.linalg.norm(can[:2])
    a0 = cands[0][:3, 2]
    assert a0[:2] @ heading / np.linalg.norm(a0[:2]) > 0.99
    side = [T for T in cands if T[2, 2] > -0.99]  # heading undefined for top-down
    dots = [T[:2, 2] @ heading / np.linalg.norm(T[:2, 2]) for T in side]
    assert dots[0] >= dots[-1]


def test_grasp_candidates_rng_and_ik(kin):
    can = np.array([0.5, -0.1, 0.25])
    c1 = grasp_candidates(can, 0.03, 0.12, rng=np.random.default_rng(0))
    c2 = grasp_candidates(can, 0.03, 0.12, rng=np.random.default_rng(0))
    for a, b in zip(c1, c2, strict=True):
        np.testing.assert_array_equal(a, b)
    rng = np.random.default_rng(7)
    solved = [kin.ik(T, None, rng, max_restarts=5).success for T in c1[:8]]
    assert sum(solved) >= 6  # the preferred candidates of a can in front of the arm are reachable
