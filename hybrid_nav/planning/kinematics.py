"""Arm kinematics for the classical grasp baseline (Pinocchio + numpy only).

The arm is the Franka Panda chain (``panda_joint1..7``) inside ANY URDF that contains it
(the plain ``franka_panda/panda.urdf`` or our merged mobile-base URDF). Every other joint is
locked at its neutral value with ``pinocchio.buildReducedModel`` and every pose is expressed
in the arm base frame ``panda_link0``.

Conventions
-----------
* ``q`` is ordered as ``ArmSpec.joint_names``.
* Poses are 4x4 homogeneous matrices ``T_base_ee`` (ee frame expressed in the base frame).
  ``ik`` also accepts ``(pos, quat_xyzw)``.
* Jacobians are 6x7, rows ``[v; w]``. ``jacobian(q)`` is expressed in the base frame at the
  ee origin (LOCAL_WORLD_ALIGNED w.r.t. ``panda_link0``); the IK internally uses the LOCAL
  (ee-frame) Jacobian together with the LOCAL SE(3) log error so that both live in the same
  frame (Pinocchio CLIK convention).

IK method (see ``ArmKinematics.ik``)
------------------------------------
Levenberg-Marquardt damped least squares on the SE(3) log error, with
* error-dependent adaptive damping (Sugihara 2011: lambda^2 = E(q) + lambda_bar),
* a trust-region accept/reject test (step is taken only when the error decreases,
  otherwise the damping is increased),
* joint limits handled by bounded steps: joints whose step would leave [lower, upper] stop
  at the bound and the free joints re-solve the remaining error (one active-set pass),
  plus a null-space joint-limit avoidance term (redundant 7-dof arm),
* seeding: the caller's q_seed first, then the nearest configurations (in task space) of a
  precomputed FK sample cache, then uniform random restarts from ``rng``,
* fast exits: per-seed iteration cap (15) and a stagnation test (E must halve every 4
  iterations), plus a CPU-time budget.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

PANDA_JOINTS: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))

__all__ = [
    "PANDA_JOINTS",
    "ArmSpec",
    "IKResult",
    "ArmKinematics",
    "pose_from_pos_quat",
    "pose_error",
    "grasp_candidates",
]


@dataclass
class ArmSpec:
    urdf_path: str
    joint_names: tuple[str, ...] = PANDA_JOINTS
    base_frame: str = "panda_link0"
    ee_frame: str = "panda_grasptarget"


@dataclass
class IKResult:
    success: bool
    q: np.ndarray
    pos_error: float  # ||p - p_target|| [m]
    rot_error: float  # angle of R^T R_target [rad] (reported, not enforced, if position_only)
    iterations: int  # total LM iterations over all seeds
    restarts: int  # number of seeds tried after the first one
    seconds: float  # wall time of the call
    cpu_seconds: float = 0.0  # CPU time of the call (this thread's; a loaded machine does not
    # inflate it)


# ----------------------------------------------------------------------------------------
# small SE(3) helpers
# ----------------------------------------------------------------------------------------
def pose_from_pos_quat(pos, quat_xyzw) -> np.ndarray:
    """4x4 pose from a position and an (x, y, z, w) quaternion (PyBullet order)."""
    x, y, z, w = (float(v) for v in quat_xyzw)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    T = np.eye(4)
    T[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    T[:3, 3] = np.asarray(pos, dtype=float)
    return T


def _rot_angle(R: np.ndarray) -> float:
    """Geodesic angle of a rotation matrix: theta = arccos((tr R - 1) / 2)."""
    c = 0.5 * (np.trace(R) - 1.0)
    return float(math.acos(min(1.0, max(-1.0, c))))


def pose_error(T: np.ndarray, T_target: np.ndarray) -> tuple[float, float]:
    """(position error [m], rotation error [rad]) between two 4x4 poses."""
    pe = float(np.linalg.norm(T[:3, 3] - T_target[:3, 3]))
    re = _rot_angle(T[:3, :3].T @ T_target[:3, :3])
    return pe, re


def _as_pose(target) -> np.ndarray:
    if isinstance(target, np.ndarray) and target.shape == (4, 4):
        return target.astype(float, copy=False)
    if isinstance(target, (tuple, list)) and len(target) == 2:
        return pose_from_pos_quat(target[0], target[1])
    arr = np.asarray(target, dtype=float)
    if arr.shape == (4, 4):
        return arr
    raise ValueError("target must be a 4x4 pose or a (pos, quat_xyzw) pair")


# ----------------------------------------------------------------------------------------
# kinematics
# ----------------------------------------------------------------------------------------
class ArmKinematics:
    """FK / Jacobian / IK of the arm chain of ``spec`` (all other joints locked at neutral)."""

    # LM parameters (Sugihara 2011 style)
    _LAMBDA_BAR = 1e-4  # bias damping lambda_bar (keeps J^T J + lambda^2 I well conditioned)
    _ITERS_PER_SEED = 15
    _STAGNATION = 0.5  # a seed is dropped when E has not halved over _STAG_WINDOW iters
    _STAG_WINDOW = 4
    _NULL_GAIN = 0.05  # gain k of the null-space joint-limit avoidance
    _ROT_W = 0.3  # seed distance weight of the orientation term [m^2]

    def __init__(self, spec: ArmSpec, n_seed_cache: int = 4096, cache_seed: int = 0):
        self.spec = spec
        full = pin.buildModelFromUrdf(spec.urdf_path)
        missing = [n for n in spec.joint_names if not full.existJointName(n)]
        if missing:
            raise ValueError(f"joints {missing} not in {spec.urdf_path}")
        keep = set(spec.joint_names)
        lock = [jid for jid in range(1, full.njoints) if full.names[jid] not in keep]
        q_ref = pin.neutral(full)
        model = pin.buildReducedModel(full, lock, q_ref) if lock else full
        self.model = model
        self.data = model.createData()

        # map spec order -> pinocchio q indices (all joints must be 1-dof)
        idx = []
        for n in spec.joint_names:
            jid = model.getJointId(n)
            if model.nqs[jid] != 1 or model.nvs[jid] != 1:
                raise ValueError(f"joint {n} is not a 1-dof joint")
            idx.append(model.idx_qs[jid])
        if model.nq != len(idx):
            raise ValueError("reduced model has unexpected extra dofs")
        self._perm = np.asarray(idx, dtype=int)  # q_pin[perm[i]] = q[i]
        self._identity_perm = bool(np.all(self._perm == np.arange(len(idx))))

        for fname in (spec.base_frame, spec.ee_frame):
            if not model.existFrame(fname):
                raise ValueError(f"frame {fname} not in {spec.urdf_path}")
        self._fid = model.getFrameId(spec.ee_frame)
        bid = model.getFrameId(spec.base_frame)
        if model.frames[bid].parentJoint != 0:
            raise ValueError(
                f"base frame {spec.base_frame} must be upstream of the arm joints "
                "(it is attached to a moving joint of the reduced model)"
            )
        pin.framesForwardKinematics(model, self.data, pin.neutral(model))
        self._oMb = self.data.oMf[bid].copy()  # constant: base frame is fixed in the reduced model
        self._bMo = self._oMb.inverse()
        self._R_bo = self._bMo.rotation.copy()

        lo = np.asarray(model.lowerPositionLimit, dtype=float)[self._perm]
        hi = np.asarray(model.upperPositionLimit, dtype=float)[self._perm]
        # unbounded joints: sample / clip within one turn either way
        lo = np.where(np.isfinite(lo) & (lo > -1e10), lo, -math.pi)
        hi = np.where(np.isfinite(hi) & (hi < 1e10), hi, math.pi)
        self._lo, self._hi = lo, hi
        self._mid = 0.5 * (lo + hi)

        # task-space seed cache: FK of uniformly random configurations
        # own seed stream (spawn_key) so it never coincides with a user's default_rng(k)
        crng = np.random.default_rng(np.random.SeedSequence(cache_seed, spawn_key=(0x1C0,)))
        Q = crng.uniform(lo, hi, size=(max(0, n_seed_cache), self.nq))
        P = np.empty((len(Q), 3))
        R = np.empty((len(Q), 9))
        for i, q in enumerate(Q):
            T = self.fk(q)
            P[i] = T[:3, 3]
            R[i] = T[:3, :3].ravel()
        self._cache_q, self._cache_p, self._cache_r = Q, P, R
        w = self._ROT_W
        self._cache_f = np.hstack((2.0 * P, w * R))
        self._cache_c_pos = np.sum(P * P, axis=1)
        self._cache_c = self._cache_c_pos + 3.0 * w

    # -- properties ------------------------------------------------------------------------
    @property
    def lower(self) -> np.ndarray:
        return self._lo.copy()

    @property
    def upper(self) -> np.ndarray:
        return self._hi.copy()

    @property
    def nq(self) -> int:
        return len(self._perm)

    def random_q(self, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(self._lo, self._hi)

    def within_limits(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self._lo - tol) and np.all(q <= self._hi + tol))

    # -- internal --------------------------------------------------------------------------
    def _to_pin(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if self._identity_perm:
            return q
        qp = np.empty(self.nq)
        qp[self._perm] = q
        return qp

    def _from_pin_cols(self, J: np.ndarray) -> np.ndarray:
        return J if self._identity_perm else J[:, self._perm]

    def _oMe(self, qp: np.ndarray) -> pin.SE3:
        pin.forwardKinematics(self.model, self.data, qp)
        return pin.updateFramePlacement(self.model, self.data, self._fid)

    # -- public kinematics -----------------------------------------------------------------
    def fk(self, q: np.ndarray) -> np.ndarray:
        """T_base_ee (4x4): ee_frame pose in base_frame, T = oMb^-1 * oMe."""
        return (self._bMo * self._oMe(self._to_pin(q))).homogeneous

    def jacobian(self, q: np.ndarray, local: bool = False) -> np.ndarray:
        """6x7 geometric Jacobian, rows [v; w], columns in spec joint order.

        Default: velocity of the ee origin expressed in the base frame
        (LOCAL_WORLD_ALIGNED rotated into base_frame). ``local=True``: in the ee frame.
        """
        qp = self._to_pin(q)
        if local:
            J = pin.computeFrameJacobian(self.model, self.data, qp, self._fid, pin.LOCAL)
        else:
            J = pin.computeFrameJacobian(
                self.model, self.data, qp, self._fid, pin.LOCAL_WORLD_ALIGNED
            ).copy()
            J[:3] = self._R_bo @ J[:3]
            J[3:] = self._R_bo @ J[3:]
        return self._from_pin_cols(np.array(J))

    # -- IK --------------------------------------------------------------------------------
    def _nearest_seeds(self, T_target: np.ndarray, k: int, position_only: bool) -> np.ndarray:
        if len(self._cache_q) == 0 or k <= 0:
            return np.zeros((0, self.nq))
        # task-space distance d = ||p - p_t||^2 + w (3 - tr(R^T R_t)), 3 - tr = 2 (1 - cos theta)
        # expanded as d = c - F g with c = ||p||^2 + 3w, F = [2p, w vec(R)], g = [p_t, vec(R_t)]
        # (||p_t||^2 dropped: same for every entry)
        if position_only:
            d = self._cache_c_pos - self._cache_f[:, :3] @ T_target[:3, 3]
        else:
            g = np.concatenate((T_target[:3, 3], T_target[:3, :3].ravel()))
            d = self._cache_c - self._cache_f @ g
        k = min(k, len(d))
        idx = np.argpartition(d, k - 1)[:k]
        idx = idx[np.argsort(d[idx])]
        return self._cache_q[idx]

    def ik(
        self,
        target,
        q_seed: np.ndarray | None = None,
        rng: np.random.Generator | None = None,
        position_only: bool = False,
        pos_tol: float = 1e-3,
        rot_tol: float = 1e-2,
        max_restarts: int = 50,
        time_budget: float = 0.1,
        n_cache_seeds: int = 32,
    ) -> IKResult:
        """Solve T_base_ee(q) = target within joint limits.

        target: 4x4 pose in base_frame, or (pos, quat_xyzw).
        q_seed: tried first (e.g. the current configuration); None -> cache seeds only.
        rng: random restarts (uniform in limits) after the cache seeds; default seed 0.
        position_only: solve only the 3 position rows (orientation free).
        max_restarts: maximum number of extra seeds after the first one.
        time_budget: CPU-time budget in seconds (this thread's, checked between iterations):
            a loaded machine that holds the process back no longer cuts a solve short (the
            wall clock did: the same seeded episode planned differently under load).
        Returns the best configuration found even on failure (success=False).
        """
        t0 = time.perf_counter()
        c0 = time.thread_time()

        def out_of_time() -> bool:
            """CPU time over the budget; the thread clock (a system call, and a chance for a
            loaded machine's scheduler to switch) is read only once the wall clock, never
            below it, is over the budget too."""
            return time.perf_counter() - t0 > time_budget and time.thread_time() - c0 > time_budget

        if rng is None:
            rng = np.random.default_rng(0)
        T_t = _as_pose(target)
        Mt = self._oMb * pin.SE3(T_t[:3, :3].copy(), T_t[:3, 3].copy())  # target in model world
        pt = Mt.translation.copy()
        model, data, fid = self.model, self.data, self._fid
        lo, hi = self._to_pin(self._lo), self._to_pin(self._hi)
        eye = np.eye(3 if position_only else 6)
        lam_bar = self._LAMBDA_BAR
        null_gain = self._NULL_GAIN
        mid = self._to_pin(self._mid)
        inv_half = 2.0 / (hi - lo)
        it_cap = self._ITERS_PER_SEED
        # convergence: ||p - p_t||^2 <= pos_tol^2 and theta^2 <= rot_tol^2
        pos_tol2 = pos_tol * pos_tol
        rot_tol2 = rot_tol * rot_tol

        def residual(qp):
            """e(q): LOCAL SE(3) log error e = log6(oMe(q)^-1 oMt) (ee frame), or the
            world position error e = p_t - p(q) when position_only."""
            pin.forwardKinematics(model, data, qp)
            M = pin.updateFramePlacement(model, data, fid)
            if position_only:
                return pt - M.translation, M
            return pin.log6(M.actInv(Mt)).vector, M

        def converged(e, M):
            """||p - p_t|| <= pos_tol and theta <= rot_tol, with theta = ||w|| of the log
            error (the angular part of log6(M^-1 M_t) is theta * axis of R^T R_t)."""
            d = M.translation - pt
            if d @ d > pos_tol2:
                return False
            if position_only:
                return True
            w = e[3:]
            return w @ w <= rot_tol2

        seeds: list[np.ndarray] = []
        if q_seed is not None:
            seeds.append(np.clip(self._to_pin(q_seed), lo, hi))
        for qs in self._nearest_seeds(T_t, n_cache_seeds, position_only):
            seeds.append(self._to_pin(qs))
        n_fixed = len(seeds)

        best_q, best_E = None, math.inf
        total_it = 0
        n_tried = 0
        success = False
        rf = pin.LOCAL_WORLD_ALIGNED if position_only else pin.LOCAL
        while n_tried <= max_restarts and not success:
            if n_tried < n_fixed:
                q = seeds[n_tried].copy()
            else:
                q = self._to_pin(rng.uniform(self._lo, self._hi))
            n_tried += 1
            e, M = residual(q)
            E = 0.5 * float(e @ e)  # E(q) = 1/2 e^T e
            if converged(e, M):
                success = True
                best_q, best_E = q, E
                break
            E_ref, it_ref = E, 0
            lam_scale = 1.0
            for it in range(it_cap):
                total_it += 1
                J = pin.computeFrameJacobian(model, data, q, fid, rf)
                if position_only:
                    J = J[:3]
                # Sugihara damping: lambda^2 = lam_scale * (E(q) + lambda_bar)
                lam2 = lam_scale * (E + lam_bar)
                A = J @ J.T + lam2 * eye
                if null_gain > 0.0:
                    # joint-limit avoidance in the null space (Liegeois 1977):
                    # z = -k dH/dq, H = sum(((q - q_mid) / half_range)^4)
                    u = (q - mid) * inv_half
                    z = (-null_gain * 4.0) * u * u * u * inv_half
                    # DLS step + projected z: dq = J^T A^-1 e + z - J^T A^-1 J z,
                    # A = J J^T + lambda^2 I  (N = I - J^T A^-1 J, damped null-space projector)
                    #    = J^T A^-1 (e - J z) + z   (one solve)
                    dq = J.T @ np.linalg.solve(A, e - J @ z) + z
                else:
                    # DLS / LM step: dq = J^T (J J^T + lambda^2 I)^-1 e
                    dq = J.T @ np.linalg.solve(A, e)
                q_new = q + dq
                # bounded step (active set): joints driven past a bound stop at the bound,
                # their motion is removed from the error, e' = e - J_B dq_B, and the free
                # joints F take the DLS step dq_F = J_F^T (J_F J_F^T + lambda^2 I)^-1 e'
                out = (q_new < lo) | (q_new > hi)
                if out.any():
                    free = ~out
                    q_b = np.clip(q_new, lo, hi)
                    e2 = e - J[:, out] @ (q_b[out] - q[out])
                    Jf = J[:, free]
                    q_new = q_b
                    q_new[free] = q[free] + Jf.T @ np.linalg.solve(Jf @ Jf.T + lam2 * eye, e2)
                    np.clip(q_new, lo, hi, out=q_new)
                e_new, M_new = residual(q_new)
                E_new = 0.5 * float(e_new @ e_new)
                if E_new < E:  # accept: trust region succeeds, relax damping
                    q, e, E, M = q_new, e_new, E_new, M_new
                    lam_scale = max(lam_scale * 0.5, 1e-3)
                    if converged(e, M):
                        success = True
                        break
                else:  # reject: increase damping, keep q
                    lam_scale = min(lam_scale * 4.0, 1e6)
                # stagnation: E must halve every _STAG_WINDOW iterations
                if it - it_ref >= self._STAG_WINDOW:
                    if E > self._STAGNATION * E_ref:
                        break
                    E_ref, it_ref = E, it
                if out_of_time():
                    break
            if E < best_E or success:
                best_q, best_E = q.copy(), E
            if out_of_time():
                break

        q_out = np.asarray(best_q, dtype=float)
        q_out = q_out if self._identity_perm else q_out[self._perm]
        T = self.fk(q_out)
        pe, re = pose_error(T, T_t)
        if position_only:
            success = success or pe <= pos_tol
        else:
            success = success or (pe <= pos_tol and re <= rot_tol)
        return IKResult(
            success=bool(success),
            q=q_out.copy(),
            pos_error=pe,
            rot_error=re,
            iterations=total_it,
            restarts=max(0, n_tried - 1),
            seconds=time.perf_counter() - t0,
            cpu_seconds=time.thread_time() - c0,
        )


# ----------------------------------------------------------------------------------------
# grasp candidates
# ----------------------------------------------------------------------------------------
def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def grasp_candidates(
    can_pos: np.ndarray,
    can_radius: float,
    can_height: float,
    n_yaw: int = 16,
    n_pitch: int = 3,
    rng: np.random.Generator | None = None,
    top_depth: float = 0.02,
    pitch_weight: float = 0.3,
) -> list[np.ndarray]:
    """Grasp poses (4x4, panda_grasptarget in the base frame) around a vertical cylinder.

    can_pos: centre of the cylinder (mid-height, on its axis) in the base frame.
    The approach axis is the grasp frame's +z (panda_hand convention); the fingers close
    along the grasp frame's +/-y, which is kept horizontal (perpendicular to the can axis and
    to the approach), so the fingers close across the can's diameter.

    Approach heading psi (n_yaw values around the can axis, yaw grid randomly phased if rng
    is given) and pitch theta (n_pitch values from 0 = horizontal side grasp to pi/2 =
    top-down):  a = cos(theta) [cos psi, sin psi, 0] + sin(theta) [0, 0, -1].
    The grasp point lies on the can axis: at mid-height for a side grasp, moving up to
    ``top_depth`` below the top for a top-down grasp (z = z_c + sin(theta) (h/2 - depth)).

    Order: preference cost |wrap(psi - psi_0)| + pitch_weight * theta, psi_0 = heading from
    the base origin to the can (approaching from the robot's side first, side grasps
    slightly preferred over top-down at equal heading).
    """
    c = np.asarray(can_pos, dtype=float).reshape(3)
    psi0 = math.atan2(c[1], c[0]) if np.hypot(c[0], c[1]) > 1e-9 else 0.0
    phase = 0.0 if rng is None else float(rng.uniform(-np.pi / n_yaw, np.pi / n_yaw))
    psis = psi0 + phase + 2 * np.pi * np.arange(n_yaw) / n_yaw
    thetas = np.linspace(0.0, np.pi / 2, n_pitch) if n_pitch > 1 else np.array([0.0])
    depth = min(top_depth, 0.5 * can_height)
    z_axis = np.array([0.0, 0.0, 1.0])
    cands: list[tuple[float, int, np.ndarray]] = []
    for psi in psis:
        d = np.array([math.cos(psi), math.sin(psi), 0.0])  # horizontal approach heading
        y = np.cross(z_axis, d)  # closing axis: horizontal, perpendicular to d and can axis
        for th in thetas:
            a = math.cos(th) * d - math.sin(th) * z_axis  # approach direction (grasp +z)
            x = np.cross(y, a)  # right-handed frame: x = y x z
            T = np.eye(4)
            T[:3, 0], T[:3, 1], T[:3, 2] = x, y, a
            T[:3, 3] = c + np.array([0.0, 0.0, math.sin(th) * (0.5 * can_height - depth)])
            cost = abs(_wrap(psi - psi0)) + pitch_weight * th
            cands.append((cost, len(cands), T))
    cands.sort(key=lambda t: (t[0], t[1]))
    return [T for _, _, T in cands]
