"""Collision checking of arm configurations for the motion planner (all PyBullet calls here).

:class:`ArmCollisionChecker` answers "is the arm at ``q`` clear of the world and of itself?"
by teleporting the seven arm joints of the *real* robot with ``resetJointStatesMultiDof`` and
asking ``getClosestPoints`` for anything closer than a clearance margin. Planning therefore
changes the simulation state: wrap it in ``with checker.preserved_state():``, which saves and
restores the joint positions and velocities (the motors' targets are not touched).

Checked, each with the margin (metres):

* the environment: table, landmark, obstacles, distractors, walls, floor and the can (the can
  may be ignored or given a smaller margin near the grasp, see :meth:`is_valid`);
* the robot itself: arm links against ``base_link`` and against the mast (the mast has only a
  visual shape, so a collision-only *ghost* cylinder that never takes part in the physics is
  placed on it while a :meth:`preserved_state` block is open), and arm links against every
  other arm link except the pairs that are adjacent or always/by default in contact (the
  MoveIt Setup Assistant's rule for disabling pairs, decided once per URDF by sampling).

Speed: link AABBs (``getAABB``, updated by the joint reset) cull the pairs first, per arm link
and environment body (and per self pair with that pair's own clearance), so a typical check
costs one joint reset, a dozen AABB reads and only a few ``getClosestPoints`` calls, each
between one arm link and one body.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import pybullet as p

from hybrid_nav.sim.assets import FINGER_JOINTS, PANDA_JOINTS
from hybrid_nav.sim.robot import ARM_STOW, FINGER_OPEN

_PARK = (0.0, 0.0, -50.0)
"""Where the ghost mast waits, far below the floor, when no planning is going on."""


@dataclass
class CheckerStats:
    """Counters for benchmarking: number of checks and their total wall time."""

    checks: int = 0
    invalid: int = 0


@dataclass(frozen=True)
class _SavedState:
    joints: tuple[int, ...]
    positions: tuple[float, ...]
    velocities: tuple[float, ...]


class ArmCollisionChecker:
    """Validity of arm configurations of ``world.robot`` in ``world`` (see the module doc).

    Args:
        world: the :class:`hybrid_nav.sim.world.World`.
        margin: clearance (m) required from the environment and from the base and mast.
        self_margin: clearance (m) required between non-adjacent arm links.
        fingers: finger opening (m per finger) used while checking; ``None`` keeps the
            fingers where they are.
    """

    def __init__(
        self,
        world,
        margin: float = 0.01,
        self_margin: float = 0.0,
        fingers: float | None = FINGER_OPEN,
    ) -> None:
        self.world = world
        self.robot = world.robot
        self.client = world.client
        self.margin = float(margin)
        self.self_margin = float(self_margin)
        self.fingers = fingers
        self.stats = CheckerStats()
        r = self.robot
        c = self.client
        self.arm_joints = list(r.arm_joints)
        self.finger_joints = list(r.finger_joints)
        self._set_joints = [*self.arm_joints, *self.finger_joints]
        links = [r.link_index[f"panda_link{i}"] for i in range(8)]
        links += [r.link_index["panda_hand"], *r.finger_links]
        self.arm_links = [
            lk for lk in links if p.getCollisionShapeData(r.body, lk, physicsClientId=c)
        ]
        self._arm_link_set = frozenset(self.arm_links)
        g = r.geometry
        mast_len = g.camera_height - g.base_top
        shape = p.createCollisionShape(
            p.GEOM_CYLINDER, radius=0.02, height=mast_len, physicsClientId=c
        )
        self._ghost_mast = p.createMultiBody(0.0, shape, -1, basePosition=_PARK, physicsClientId=c)
        # collision group/mask 0: the ghost never touches anything in the physics
        p.setCollisionFilterGroupMask(self._ghost_mast, -1, 0, 0, physicsClientId=c)
        self._mast_len = mast_len
        key = (r.urdf_path, tuple(self.arm_links), r.base_link, self.self_margin)
        if key not in _PAIR_CACHE:
            _PAIR_CACHE[key] = _self_collision_pairs(
                c, r.body, tuple(self.arm_links), r.base_link, self.self_margin
            )
        self._self_pairs = np.array(_PAIR_CACHE[key], dtype=int).reshape(-1, 2)
        # row index of every link in the AABB array
        self._row = {lk: i for i, lk in enumerate([*self.arm_links, r.base_link])}
        self._pair_rows = np.array(
            [[self._row[a], self._row[b]] for a, b in self._self_pairs], dtype=int
        ).reshape(-1, 2)
        self._pair_base = np.any(self._self_pairs == r.base_link, axis=1)
        self._aabb_links = [*self.arm_links, r.base_link]
        self._depth = 0
        self._env: list[int] = []
        self._env_aabb = np.zeros((0, 2, 3))

    # ------------------------------------------------------------------------------- state
    @property
    def self_pairs(self) -> list[tuple[int, int]]:
        """Robot link index pairs checked for self-collision (``base_link`` included)."""
        return [(int(a), int(b)) for a, b in self._self_pairs]

    def _joints(self) -> list[int]:
        return [*self.arm_joints, *self.finger_joints]

    def save(self) -> _SavedState:
        js = self._joints()
        st = p.getJointStates(self.robot.body, js, physicsClientId=self.client)
        return _SavedState(tuple(js), tuple(s[0] for s in st), tuple(s[1] for s in st))

    def restore(self, saved: _SavedState) -> None:
        p.resetJointStatesMultiDof(
            self.robot.body,
            list(saved.joints),
            [[x] for x in saved.positions],
            targetVelocities=[[v] for v in saved.velocities],
            physicsClientId=self.client,
        )

    @contextmanager
    def preserved_state(self) -> Iterator[ArmCollisionChecker]:
        """Plan inside this block: the robot's joint state is restored on exit, and the ghost
        mast and the environment's bounding boxes are refreshed on entry (nestable)."""
        saved = self.save()
        self._depth += 1
        if self._depth == 1:
            self.sync()
        try:
            yield self
        finally:
            self.restore(saved)
            self._depth -= 1
            if self._depth == 0:
                p.resetBasePositionAndOrientation(
                    self._ghost_mast, _PARK, (0, 0, 0, 1), physicsClientId=self.client
                )

    def sync(self) -> None:
        """Put the ghost mast on the robot's mast; cache the environment bodies' AABBs.

        Called on entering :meth:`preserved_state`; call it again if the world changed (the
        can moved, the base moved) while the block is open.
        """
        r, c = self.robot, self.client
        pos, orn = r.link_pose(r.link_index["mast_link"])
        rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        centre = np.asarray(pos) + rot[:, 2] * (self._mast_len / 2)
        p.resetBasePositionAndOrientation(self._ghost_mast, centre.tolist(), orn, physicsClientId=c)
        b = self.world.bodies
        env = [*self.world.static_bodies, b.floor, self._ghost_mast]
        self._env = env
        self._env_aabb = np.array([p.getAABB(x, physicsClientId=c) for x in env])
        self._can_aabb = np.array(p.getAABB(b.can, physicsClientId=c))
        self._pair_table()

    # ------------------------------------------------------------------------------- checks
    def set_arm(self, q: np.ndarray) -> None:
        """Teleport the arm to ``q`` (and the fingers to :attr:`fingers` unless ``None``)."""
        vals = [[x] for x in np.asarray(q, dtype=float).tolist()]
        if self.fingers is not None:
            js = self._set_joints
            vals += [[self.fingers], [self.fingers]]
        else:
            js = self.arm_joints
        p.resetJointStatesMultiDof(self.robot.body, js, vals, physicsClientId=self.client)

    def is_valid(self, q: np.ndarray, can_margin: float | None = -1.0) -> bool:
        """Whether the arm at ``q`` (7 joints) keeps its clearances.

        ``can_margin``: the clearance from the can; negative (default) means :attr:`margin`,
        ``None`` ignores the can (the last centimetres of a grasp, where the fingers must
        come close to it).
        """
        if self._depth == 0 and not self._env:
            self.sync()
        self.stats.checks += 1
        ok = self._check(q, can_margin)
        if not ok:
            self.stats.invalid += 1
        return ok

    def _pair_table(self) -> None:
        """Every box pair a check culls, in the order it queries them: (arm link, environment
        body), (arm link, can), the self pairs; boxes indexed in ``[arm links, base_link,
        environment bodies, can]``. Built by :meth:`sync` (the environment changed)."""
        n_arm, n_env = len(self.arm_links), len(self._env)
        env0, can_row = n_arm + 1, n_arm + 1 + n_env
        rows, kinds, queries = [], [], []
        for k, b in enumerate(self._env):  # kind 0: environment, clearance margin
            for i, lk in enumerate(self.arm_links):
                rows.append((i, env0 + k))
                kinds.append(0)
                queries.append((b, lk, -1))
        for i, lk in enumerate(self.arm_links):  # kind 1: the can, its own clearance
            rows.append((i, can_row))
            kinds.append(1)
            queries.append((self.world.bodies.can, lk, -1))
        for (la, lb), (ra, rb), base in zip(
            self._self_pairs, self._pair_rows, self._pair_base, strict=True
        ):  # kind 2: base (margin), 3: self
            rows.append((int(ra), int(rb)))
            kinds.append(2 if base else 3)
            queries.append((self.robot.body, int(la), int(lb)))
        r = np.array(rows, dtype=int).reshape(-1, 2)
        self._rows_a, self._rows_b = r[:, 0], r[:, 1]
        self._kinds = np.array(kinds, dtype=int)
        self._queries = queries
        self._static_boxes = np.concatenate(
            [self._env_aabb.reshape(-1, 2, 3), self._can_aabb.reshape(1, 2, 3)]
        )

    def _check(self, q: np.ndarray, can_margin: float | None) -> bool:
        c, body = self.client, self.robot.body
        self.set_arm(q)
        boxes = np.concatenate(
            [
                np.array([p.getAABB(body, lk, physicsClientId=c) for lk in self._aabb_links]),
                self._static_boxes,
            ]
        )
        m = self.margin
        cm = -1e9 if can_margin is None else (m if can_margin < 0 else float(can_margin))
        kind_margin = np.array([m, cm, m, self.self_margin])
        # one box cull for every pair, each with its clearance: the environment per arm link
        # and body (a query of the whole robot would also measure the base and the wheels,
        # always near the table, only to throw those points away), the can, the self pairs
        dist = kind_margin[self._kinds][:, None]
        a, b = boxes[self._rows_a], boxes[self._rows_b]
        hit = np.flatnonzero(
            np.all((a[:, 0] <= b[:, 1] + dist) & (a[:, 1] >= b[:, 0] - dist), axis=1)
        )
        queries, kinds = self._queries, self._kinds
        for i in hit.tolist():
            other, la, lb = queries[i]
            d = float(kind_margin[kinds[i]])
            if lb < 0:
                pts = p.getClosestPoints(body, other, d, linkIndexA=la, physicsClientId=c)
            else:
                pts = p.getClosestPoints(
                    body, body, d, linkIndexA=la, linkIndexB=lb, physicsClientId=c
                )
            if pts:
                return False
        return True

    def path_is_valid(
        self, path: np.ndarray, resolution: float = 0.01, can_margin: float | None = -1.0
    ) -> bool:
        """Check every segment of a joint-space path densely (steps of ``resolution`` rad)."""
        path = np.asarray(path, dtype=float)
        for q in densify(path, resolution):
            if not self.is_valid(q, can_margin):
                return False
        return True

    def remove(self) -> None:
        """Remove the ghost mast from the world."""
        try:
            p.removeBody(self._ghost_mast, physicsClientId=self.client)
        except p.error:
            pass


def densify(path: np.ndarray, resolution: float) -> np.ndarray:
    """Joint-space path resampled so no step exceeds ``resolution`` (max-norm, radians)."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return path.copy()
    out = [path[:1]]
    for a, b in itertools.pairwise(path):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / resolution)))
        s = np.linspace(0.0, 1.0, n + 1)[1:, None]
        out.append(a + s * (b - a))
    return np.concatenate(out)


NEVER_MARGIN = 0.03
"""A self-collision pair none of whose sampled configurations brings it this close (m) is
never checked (more than the largest clearance a planner asks of the base: 2 cm)."""
_PAIR_CACHE: dict[tuple, tuple[tuple[int, int], ...]] = {}
"""Self-collision pairs per (URDF, arm links, base link, margin): computed once a process."""


def _self_collision_pairs(
    client: int,
    body: int,
    arm_links: tuple[int, ...],
    base_link: int,
    self_margin: float,
    samples: int = 200,
    always: float = 0.9,
    never_samples: int = 2000,
    never_margin: float = NEVER_MARGIN,
) -> tuple[tuple[int, int], ...]:
    """Link pairs worth checking for self-collision (MoveIt Setup Assistant's rule).

    Disabled: a link and its parent (fixed collision-less links in between collapsed), the two
    fingers and each finger with the hand, ``base_link`` with ``panda_link0/1`` (bolted
    together), pairs in contact in the default (zero or stowed) pose, pairs in contact in
    at least ``always`` of ``samples`` random configurations, and pairs that never come
    within ``never_margin`` of each other in ``never_samples`` random configurations (the
    Setup Assistant's "never in collision", here with a clearance to spare: e.g.
    ``panda_link3``-``panda_link5``, whose bounding boxes always overlap, so the box cull let
    them through on every check; 27 of 50 pairs remain). A fixed seed, so the list is the
    same in every run. Restores the joint state it found.
    """
    c = client
    n_joints = p.getNumJoints(body, physicsClientId=c)
    info = {j: p.getJointInfo(body, j, physicsClientId=c) for j in range(n_joints)}
    names = {j: inf[12].decode() for j, inf in info.items()}
    names[-1] = p.getBodyInfo(body, physicsClientId=c)[0].decode()  # the root (diff drive)
    parent = {j: inf[16] for j, inf in info.items()}
    parent[-1] = -1
    has_col = {j: bool(p.getCollisionShapeData(body, j, physicsClientId=c)) for j in info}

    def col_parent(link: int) -> int:
        if link < 0:
            return -2
        q = parent[link]
        while q >= 0 and not has_col.get(q, False):
            q = parent[q]
        return q

    links = [*arm_links, base_link]
    cand = []
    for a, b in itertools.combinations(links, 2):
        if col_parent(a) == b or col_parent(b) == a:
            continue
        na, nb = names[a], names[b]
        fingers = {"panda_leftfinger", "panda_rightfinger", "panda_hand"}
        if na in fingers and nb in fingers:
            continue
        if {na, nb} in ({"base_link", "panda_link0"}, {"base_link", "panda_link1"}):
            continue
        cand.append((a, b))

    jidx = {inf[1].decode(): j for j, inf in info.items()}
    arm_j = [jidx[n] for n in PANDA_JOINTS]
    fin_j = [jidx[n] for n in FINGER_JOINTS]
    saved = p.getJointStates(body, arm_j + fin_j, physicsClientId=c)
    lower = np.array([info[j][8] for j in arm_j])
    upper = np.array([info[j][9] for j in arm_j])
    rng = np.random.default_rng(12345)
    default_poses = [np.zeros(7), ARM_STOW]
    qs = rng.uniform(lower, upper, size=(max(samples, never_samples), 7))
    hits = np.zeros(len(cand))
    default_hit = np.zeros(len(cand), dtype=bool)

    near = np.zeros(len(cand), dtype=bool)
    reach = max(self_margin, never_margin)

    def distance(pair: tuple[int, int]) -> float:
        """The pair's closest distance, or inf when farther than ``reach``."""
        pts = p.getClosestPoints(
            body, body, reach, linkIndexA=pair[0], linkIndexB=pair[1], physicsClientId=c
        )
        return min((pt[8] for pt in pts), default=np.inf)

    try:
        for k, q in enumerate([*default_poses, *qs]):
            p.resetJointStatesMultiDof(
                body,
                arm_j + fin_j,
                [[float(x)] for x in q] + [[FINGER_OPEN]] * 2,
                physicsClientId=c,
            )
            counted = k < len(default_poses) + samples
            for i, pr in enumerate(cand):
                if not counted and near[i]:
                    continue  # known to come near: only the "never" test runs this far
                d = distance(pr)
                t = d <= self_margin
                near[i] |= d <= never_margin
                if k < len(default_poses):
                    default_hit[i] |= t
                elif counted:
                    hits[i] += t
    finally:
        p.resetJointStatesMultiDof(
            body,
            arm_j + fin_j,
            [[s[0]] for s in saved],
            targetVelocities=[[s[1]] for s in saved],
            physicsClientId=c,
        )
    keep = (~default_hit) & (hits < always * samples) & near
    return tuple(pr for pr, k in zip(cand, keep, strict=True) if k)


def shared_checker(world) -> ArmCollisionChecker:
    """The world's one :class:`ArmCollisionChecker` (default settings), built on first use and
    kept on the world itself (no module-level cache, from which a controller's globals would
    reach every live world).

    Sharing matters beyond the set-up cost (about 60 ms): the checker adds a body (the ghost
    mast) to the world, and a :class:`WorldSnapshot` restores only a world with the same
    bodies as when it was taken, so build the checker before taking a snapshot.
    """
    checker = getattr(world, "_arm_checker", None)
    if checker is None or checker.client != world.client:
        checker = ArmCollisionChecker(world)
        world._arm_checker = checker
    return checker


class WorldSnapshot:
    """An in-memory copy of the whole simulation state (``saveState`` / ``restoreState``).

    Restoring it also restores the contact caches (the world sets
    ``deterministicOverlappingPairs``), which teleporting bodies does not: episodes that
    start from :meth:`restore` are bit-for-bit reproducible. Motor targets are not part of the
    state: set them after restoring (``Robot.reset_pose`` does). Every body must still exist,
    and no body may have been added since the snapshot was taken.
    """

    def __init__(self, world) -> None:
        self.client = world.client
        self.state_id = p.saveState(physicsClientId=self.client)

    def restore(self) -> None:
        p.restoreState(self.state_id, physicsClientId=self.client)
