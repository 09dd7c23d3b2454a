"""The robot's URDF: a mobile base with a mast, two cameras and a Franka Panda arm.

Two bases (``RobotGeometry.base``):

``planar``
    The base moves through physics on three virtual joints (``base_x``, ``base_y`` prismatic
    and ``base_yaw`` revolute) driven by velocity motors with bounded force, so it stops when
    it bumps into something. No wheels, no slip: fast, for training.
``diff_drive``
    A free-floating base on two driven wheels (``wheel_left``, ``wheel_right``, continuous
    joints on the base's lateral axis) and two ball casters (frictionless spheres fore and
    aft). The wheels are velocity motors with a bounded torque and rubber friction on the
    floor, so the base slips when pushed hard or stalled against a wall.
 The arm is pybullet_data's ``franka_panda/panda.urdf`` merged into the same file
by a fixed joint (``arm_mount``), so PyBullet and Pinocchio load exactly the same kinematics.

The merged file is generated once per process into a cache directory (its name carries a hash of
its content) and written atomically.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

import pybullet_data

from hybrid_nav.fileio import atomic_write_text
from hybrid_nav.sensing.geometry import GEOMETRY, RobotGeometry

PANDA_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
BASE_JOINTS = ("base_x", "base_y", "base_yaw")


def _inertial(mass: float, ixx: float, iyy: float, izz: float, z: float = 0.0) -> str:
    return (
        f'<inertial><origin xyz="0 0 {z}"/><mass value="{mass}"/>'
        f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>'
    )


def _box_link(
    name: str,
    size: tuple[float, float, float],
    xyz: tuple[float, float, float],
    rgba: str,
    mass: float,
) -> str:
    sx, sy, sz = size
    ixx = mass * (sy**2 + sz**2) / 12
    iyy = mass * (sx**2 + sz**2) / 12
    izz = mass * (sx**2 + sy**2) / 12
    geom = f'<geometry><box size="{sx} {sy} {sz}"/></geometry>'
    origin = f'<origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}"/>'
    return (
        f'<link name="{name}">{_inertial(mass, ixx, iyy, izz, xyz[2])}'
        f'<visual>{origin}{geom}<material name="{name}_m"><color rgba="{rgba}"/></material>'
        f"</visual><collision>{origin}{geom}</collision></link>"
    )


WHEEL_JOINTS = ("wheel_left", "wheel_right")
BASES = ("diff_drive", "planar")


def _planar_joints() -> list[str]:
    tiny = _inertial(0.5, 1e-3, 1e-3, 1e-3)
    return [
        f'<link name="odom">{_inertial(0.0, 0.0, 0.0, 0.0)}</link>',
        f'<link name="base_x_link">{tiny}</link>',
        f'<link name="base_y_link">{tiny}</link>',
        '<joint name="base_x" type="prismatic"><parent link="odom"/><child link="base_x_link"/>'
        '<axis xyz="1 0 0"/><limit lower="-50" upper="50" effort="400" velocity="2"/></joint>',
        '<joint name="base_y" type="prismatic"><parent link="base_x_link"/>'
        '<child link="base_y_link"/><axis xyz="0 1 0"/>'
        '<limit lower="-50" upper="50" effort="400" velocity="2"/></joint>',
        '<joint name="base_yaw" type="continuous"><parent link="base_y_link"/>'
        '<child link="base_link"/><axis xyz="0 0 1"/><limit effort="200" velocity="3"/></joint>',
    ]


def _wheels(g: RobotGeometry) -> list[str]:
    """Two driven wheels (axis = the base's y) and two ball casters, children of base_link."""
    r, w = g.wheel_radius, g.wheel_width
    m = 1.5
    ixx = m * (3 * r * r + w * w) / 12
    parts = []
    for name, side in (("left", 1), ("right", -1)):
        geom = f'<geometry><cylinder radius="{r}" length="{w}"/></geometry>'
        origin = '<origin rpy="1.5707963 0 0"/>'
        # the tyre touches the floor at one point under the axle (a sphere of the wheel's
        # radius): a cylinder's flat tread would scrub when turning, at two points that
        # Bullet picks at its edges
        tyre = f'<geometry><sphere radius="{r}"/></geometry>'
        parts += [
            f'<link name="wheel_{name}_link">{_inertial(m, ixx, m * r * r / 2, ixx)}'
            f'<visual>{origin}{geom}<material name="wheel_m"><color rgba="0.1 0.1 0.1 1"/>'
            f"</material></visual><collision>{tyre}</collision></link>",
            f'<joint name="wheel_{name}" type="continuous"><parent link="base_link"/>'
            f'<child link="wheel_{name}_link"/><origin xyz="0 {side * g.wheel_track / 2} {r}"/>'
            '<axis xyz="0 1 0"/><limit effort="12" velocity="20"/></joint>',
        ]
    rc = 0.025
    for name, x in (("front", g.caster_x), ("rear", -g.caster_x)):
        geom = f'<geometry><sphere radius="{rc}"/></geometry>'
        parts += [
            f'<link name="caster_{name}_link">{_inertial(0.2, 1e-4, 1e-4, 1e-4)}'
            f"<visual>{geom}</visual><collision>{geom}</collision></link>",
            f'<joint name="caster_{name}" type="fixed"><parent link="base_link"/>'
            f'<child link="caster_{name}_link"/><origin xyz="{x} 0 {rc}"/></joint>',
        ]
    return parts


def _base_urdf(g: RobotGeometry) -> str:
    tiny = _inertial(0.5, 1e-3, 1e-3, 1e-3)
    zc = g.ground_clearance + g.base_height / 2
    mast_len = g.camera_height - g.base_top
    if g.base not in BASES:
        raise ValueError(f"unknown base '{g.base}'; expected one of {', '.join(BASES)}")
    parts = [
        *(_planar_joints() if g.base == "planar" else []),
        _box_link(
            "base_link",
            (g.base_length, g.base_width, g.base_height),
            (0, 0, zc),
            "0.25 0.27 0.30 1",
            30.0 if g.base == "planar" else g.diff_drive_mass,
        ),
        f'<link name="mast_link">{_inertial(0.5, 1e-3, 1e-3, 1e-4, mast_len / 2)}'
        f'<visual><origin xyz="0 0 {mast_len / 2}"/><geometry><cylinder radius="0.02" '
        f'length="{mast_len}"/></geometry><material name="mast_m"><color rgba="0.6 0.6 0.6 1"/>'
        "</material></visual></link>",
        f'<joint name="mast_joint" type="fixed"><parent link="base_link"/><child link="mast_link"/>'
        f'<origin xyz="{g.mast_x} 0 {g.base_top}"/></joint>',
        f'<link name="omni_camera_link">{tiny}<visual><geometry><sphere radius="0.04"/>'
        '</geometry><material name="omni_m"><color rgba="0.1 0.1 0.1 1"/></material></visual>'
        "</link>",
        '<joint name="omni_camera_joint" type="fixed"><parent link="mast_link"/>'
        f'<child link="omni_camera_link"/><origin xyz="0 0 {mast_len}"/></joint>',
        f'<link name="forward_camera_link">{tiny}</link>',
        '<joint name="forward_camera_joint" type="fixed"><parent link="base_link"/>'
        f'<child link="forward_camera_link"/><origin xyz="{g.forward_camera_x} 0 '
        f'{g.forward_camera_height}"/></joint>',
        '<joint name="arm_mount" type="fixed"><parent link="base_link"/>'
        f'<child link="panda_link0"/><origin xyz="{g.arm_mount_x} 0 {g.base_top}"/></joint>',
        *(_wheels(g) if g.base == "diff_drive" else []),
    ]
    return "\n".join(parts)


def build_robot_urdf(g: RobotGeometry = GEOMETRY) -> str:
    """Return the merged robot URDF text (base + mast + cameras + panda, absolute mesh paths)."""
    panda_dir = Path(pybullet_data.getDataPath()) / "franka_panda"
    tree = ET.parse(panda_dir / "panda.urdf")
    root = tree.getroot()
    for mesh in root.iter("mesh"):
        fname = mesh.get("filename", "").removeprefix("package://")
        if not os.path.isabs(fname):
            mesh.set("filename", str((panda_dir / fname).resolve()))
    panda_body = "\n".join(ET.tostring(child, encoding="unicode") for child in root)
    body = _base_urdf(g) + "\n" + panda_body
    return f'<?xml version="1.0"?>\n<robot name="hybrid_nav_robot">\n{body}\n</robot>\n'


def _cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    path = Path(base) / "hybrid_nav"
    try:
        path.mkdir(parents=True, exist_ok=True)
        return path
    except OSError:
        path = Path(tempfile.gettempdir()) / "hybrid_nav"
        path.mkdir(parents=True, exist_ok=True)
        return path


@lru_cache(maxsize=4)
def robot_urdf_path(g: RobotGeometry = GEOMETRY) -> str:
    """Path of the merged robot URDF, generated on first use (content-addressed, atomic)."""
    text = build_robot_urdf(g)
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    path = _cache_dir() / f"robot_{digest}.urdf"
    if not path.exists():
        atomic_write_text(path, text)
    return str(path)
