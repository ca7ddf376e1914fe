"""The public kinematics API: :class:`Robot` and :func:`load_robot`.

Degrees at this boundary, radians inside (converted here and nowhere else in
the kinematics package). Expected failures of the inverse kinematics are
values (:class:`IKResult` with a reason), never exceptions.

Least-change metric (used by :meth:`Robot.inverse` and by every motion that
tracks a path): the cost of a candidate q against the previous vector p is
``sum((q_i - p_i)^2)`` in deg^2, plus ``WRIST_FLIP_PENALTY_DEG2`` when the
candidate's wrist flag differs from p's while p is clear of the wrist
singularity. A flip moves J4 and J6 by about 180 deg each anyway; the penalty
makes the preference explicit near the singular band.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from er50hmi.kinematics import solver
from er50hmi.kinematics.frames import invert
from er50hmi.kinematics.orientation import (
    matrices_to_euler,
    matrix_to_pose,
    pose_to_matrix,
)
from er50hmi.kinematics.robotfile import RobotModel, load_robot_model

_DEG = math.pi / 180.0
_RAD = 180.0 / math.pi
WRIST_FLIP_PENALTY_DEG2 = 180.0**2
# Joint values within this of a range limit count as inside (float noise).
RANGE_TOL_DEG = 1e-9


@dataclass(frozen=True)
class RangeViolation:
    joint: int  # 1-based
    value_deg: float
    limit_deg: float

    @property
    def excess_deg(self) -> float:
        return abs(self.value_deg - self.limit_deg)

    def describe(self) -> str:
        side = "above max" if self.value_deg > self.limit_deg else "below min"
        return (f"J{self.joint} = {self.value_deg:.3f} deg is {side} {self.limit_deg:g} deg "
                f"by {self.excess_deg:.3f} deg")


class IKSolution(NamedTuple):
    """One joint vector reaching the pose, with its configuration flags.

    A named tuple rather than a dataclass: IK builds up to 32 per call.
    """

    q: tuple[float, ...]   # joint angles, deg (``q_deg`` gives them as an array)
    arm: str      # "front" | "rear"  (wrist centre in front of / behind joint 1)
    elbow: str    # "up" | "down"
    wrist: str    # "noflip" (q5 >= 0) | "flip" (q5 < 0)
    in_range: bool
    violations: tuple[RangeViolation, ...] = ()
    wrist_singular: bool = False

    @property
    def q_deg(self) -> np.ndarray:
        return np.array(self.q)

    @property
    def config(self) -> tuple[str, str, str]:
        return (self.arm, self.elbow, self.wrist)


@dataclass(frozen=True)
class IKResult:
    """Either joints (``ok``) or the reason why not."""

    ok: bool
    q_deg: np.ndarray | None
    reason: str = ""
    kind: str = "ok"  # "ok" | "unreachable" | "out_of_range"
    solution: IKSolution | None = None
    distance_outside_mm: float = 0.0
    violations: tuple[RangeViolation, ...] = field(default=())


@dataclass(frozen=True)
class SingularityDistances:
    """How far a joint vector is from each singularity."""

    wrist_deg: float     # |q5| from 0 (or 180)
    elbow_deg: float     # stretch angle from the straight arm
    shoulder_mm: float   # wrist centre from the joint 1 axis


# The closed-form inverse kinematics is for six revolute joints with a spherical wrist.
DOF = 6

class Robot:
    """An ER50-type robot built from a validated robot file."""

    def __init__(self, model: RobotModel) -> None:
        self.model = model
        self.geometry = solver.Geometry.from_model(model)
        self.min_deg = np.array(model.min_deg)
        self.max_deg = np.array(model.max_deg)
        self._min = model.min_deg
        self._max = model.max_deg
        self._off_deg = tuple(r.theta_offset_deg for r in model.dh)
        self.convention = model.convention
        self.default_tool = pose_to_matrix(model.tool_pose, model.convention)
        self._r45, self._r46, self._r56 = model.ratio_4_to_5, model.ratio_4_to_6, model.ratio_5_to_6
        self._counts_per_deg = tuple(
            g * c / 360.0 for g, c in zip(model.gear_ratio, model.encoder_counts_per_rev,
                                          strict=True))
        # The straight-arm angle of joint 3 (elbow singularity), deg.
        self.elbow_stretched_q3_deg = (-self.geometry.phi) * _RAD - self._off_deg[2]

    @property
    def dof(self) -> int:
        """The number of joints (axes)."""
        return DOF

    # ---- forward -------------------------------------------------------
    def _theta(self, q_deg: Sequence[float]) -> list[float]:
        off = self._off_deg
        return [(float(q_deg[i]) + off[i]) * _DEG for i in range(DOF)]

    def forward_rows(self, q_deg: Sequence[float], tool: np.ndarray | None = None
                     ) -> list[list[float]]:
        """Flange (or TCP) pose as 3x4 nested lists; the fast form for loops."""
        m = solver.fk_theta(self.geometry, self._theta(q_deg))
        if tool is not None:
            m = _compose_rows(m, tool)
        return m

    def forward(self, q_deg: Sequence[float], tool: np.ndarray | None = None) -> np.ndarray:
        """4x4 transform (mm) of the flange, or of the TCP of ``tool``."""
        m = self.forward_rows(q_deg, tool)
        return np.array([m[0], m[1], m[2], [0.0, 0.0, 0.0, 1.0]])

    def forward_pose(self, q_deg: Sequence[float], tool: np.ndarray | None = None
                     ) -> tuple[float, float, float, float, float, float]:
        """(x, y, z mm, a, b, c deg) of the flange or TCP, in the robot's convention."""
        return matrix_to_pose(self.forward_rows(q_deg, tool), self.convention)

    def forward_batch(self, q_deg: np.ndarray, tool: np.ndarray | None = None) -> np.ndarray:
        """Vectorised FK of N joint vectors (N, 6) deg -> (N, 4, 4) flange or TCP poses."""
        q = np.radians(np.asarray(q_deg, dtype=float) + np.array(self._off_deg))
        n = q.shape[0]
        t = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
        a_i = np.zeros((n, 4, 4))
        a_i[:, 3, 3] = 1.0
        for i, (d, a, ca, sa) in enumerate(self.geometry.dh):
            c, s = np.cos(q[:, i]), np.sin(q[:, i])
            a_i[:, 0, 0], a_i[:, 0, 1], a_i[:, 0, 2], a_i[:, 0, 3] = c, -ca * s, sa * s, a * c
            a_i[:, 1, 0], a_i[:, 1, 1], a_i[:, 1, 2], a_i[:, 1, 3] = s, ca * c, -sa * c, a * s
            a_i[:, 2, 1], a_i[:, 2, 2], a_i[:, 2, 3] = sa, ca, d
            t = t @ a_i
        if tool is not None:
            t = t @ np.asarray(tool, dtype=float)
        return t

    def poses_batch(self, q_deg: np.ndarray, tool: np.ndarray | None = None) -> np.ndarray:
        """(N, 6) poses (x, y, z mm, a, b, c deg) of N joint vectors, robot convention."""
        t = self.forward_batch(q_deg, tool)
        out = np.empty((t.shape[0], 6))
        out[:, :3] = t[:, :3, 3]
        out[:, 3:] = matrices_to_euler(t[:, :3, :3], self.convention)
        return out

    def pose_to_matrix(self, pose: Sequence[float]) -> np.ndarray:
        return pose_to_matrix(pose, self.convention)

    def matrix_to_pose(self, t: np.ndarray) -> tuple[float, float, float, float, float, float]:
        return matrix_to_pose(t, self.convention)

    # ---- ranges ----------------------------------------------------------
    def violations(self, q_deg: Sequence[float]) -> tuple[RangeViolation, ...]:
        out = []
        for i in range(DOF):
            v = float(q_deg[i])
            if v < self._min[i] - RANGE_TOL_DEG:
                out.append(RangeViolation(i + 1, v, self._min[i]))
            elif v > self._max[i] + RANGE_TOL_DEG:
                out.append(RangeViolation(i + 1, v, self._max[i]))
        return tuple(out)

    def in_range(self, q_deg: Sequence[float]) -> bool:
        return not self.violations(q_deg)

    # ---- inverse ----------------------------------------------------------
    def _candidates(self, i: int, v: float, keep_all: bool) -> list[float]:
        """In-range aliases (v, v - 360, v + 360) of a joint value in (-180, 180]."""
        lo = self._min[i] - RANGE_TOL_DEG
        hi = self._max[i] + RANGE_TOL_DEG
        if v <= -180.0 or v > 180.0:
            v = math.remainder(v, 360.0)
        found = []
        if lo <= v <= hi:
            found.append(v)
        if lo <= v - 360.0 <= hi:
            found.append(v - 360.0)
        if lo <= v + 360.0 <= hi:
            found.append(v + 360.0)
        if not found:
            return [v]
        return found if keep_all else found[:1]

    def inverse_all(self, t: np.ndarray | Sequence[Sequence[float]],
                    tool: np.ndarray | None = None,
                    q4_hint_deg: float = 0.0) -> list[IKSolution]:
        """Every joint vector reaching the pose: up to 8 branches, each with its
        in-range aliases of J4 and J6. Out-of-range branches are included once,
        with ``in_range`` False and their violations."""
        return self._solve(t, tool, q4_hint_deg)[0]

    def _solve(self, t: np.ndarray | Sequence[Sequence[float]], tool: np.ndarray | None,
               q4_hint_deg: float) -> tuple[list[IKSolution], float]:
        m = _rows(t)
        if tool is not None:
            m = _compose_rows(m, invert(tool))
        g = self.geometry
        wx, wy, wz = solver.wrist_centre(g, m)
        branches, miss = solver.arm_branches(g, wx, wy, wz)
        off = self._off_deg
        t4_hint = (q4_hint_deg + off[3]) * _DEG
        sols: list[IKSolution] = []
        lo4, hi4 = self._min[3] - RANGE_TOL_DEG, self._max[3] + RANGE_TOL_DEG
        lo6, hi6 = self._min[5] - RANGE_TOL_DEG, self._max[5] + RANGE_TOL_DEG
        for br in branches:
            rw = solver.r36(br.t1, br.t2 + br.t3, m)
            for t4, t5, t6, singular in solver.wrist_solutions(rw, t4_hint):
                base = (br.t1 * _RAD - off[0], br.t2 * _RAD - off[1], br.t3 * _RAD - off[2],
                        t4 * _RAD - off[3], t5 * _RAD - off[4], t6 * _RAD - off[5])
                c1 = self._candidates(0, base[0], False)
                c2 = self._candidates(1, base[1], False)
                c3 = self._candidates(2, base[2], False)
                c5 = self._candidates(4, base[4], False)
                c4 = (self._candidates(3, base[3], True) if not singular
                      else [self._wrap_near(base[3], q4_hint_deg)])
                c6 = self._candidates(5, base[5], True)
                fixed_bad = bool(self.violations((c1[0], c2[0], c3[0], 0.0, c5[0], 0.0)))
                arm = "front" if br.front else "rear"
                elbow = "up" if br.elbow_up else "down"
                wrist = "noflip" if c5[0] >= 0.0 else "flip"
                for v4 in c4:
                    for v6 in c6:
                        q = (c1[0], c2[0], c3[0], v4, c5[0], v6)
                        viol = self.violations(q) if fixed_bad or not (
                            lo4 <= v4 <= hi4 and lo6 <= v6 <= hi6) else ()
                        sols.append(IKSolution(q, arm, elbow, wrist, not viol, viol, singular))
        return sols, miss

    @staticmethod
    def _wrap_near(value: float, hint: float) -> float:
        return value + 360.0 * round((hint - value) / 360.0)

    def inverse(self, t: np.ndarray | Sequence[Sequence[float]],
                near: Sequence[float] | None = None,
                tool: np.ndarray | None = None) -> IKResult:
        """The in-range solution with the least joint change from ``near``
        (default: the home vector); or the reason there is none.

        The cost is separable per joint, so the J4 and J6 aliases are picked
        independently and only the winner becomes an :class:`IKSolution`.
        """
        p = tuple(float(v) for v in (near if near is not None else self.model.home_deg))
        m = _rows(t)
        if tool is not None:
            m = _compose_rows(m, invert(tool))
        g = self.geometry
        wx, wy, wz = solver.wrist_centre(g, m)
        branches, miss = solver.arm_branches(g, wx, wy, wz)
        if not branches:
            return IKResult(False, None, kind="unreachable", distance_outside_mm=miss,
                            reason=f"pose unreachable: the wrist centre is {miss:.3f} mm "
                                   "outside the workspace")
        off = self._off_deg
        lo, hi = self._min, self._max
        tol = RANGE_TOL_DEG
        t4_hint = (p[3] + off[3]) * _DEG
        flip_matters = abs(p[4]) > self.model.singularity.wrist_stop_deg
        near_noflip = p[4] >= 0.0
        best_cost = math.inf
        best: tuple[Any, ...] | None = None
        for br in branches:
            fixed = []
            cost = 0.0
            for i, th in ((0, br.t1), (1, br.t2), (2, br.t3)):
                v = _alias_in_range(th * _RAD - off[i], lo[i] - tol, hi[i] + tol)
                if v is None:
                    break
                fixed.append(v)
                cost += (v - p[i]) ** 2
            else:
                rw = solver.r36(br.t1, br.t2 + br.t3, m)
                for t4, t5, t6, singular in solver.wrist_solutions(rw, t4_hint):
                    v5 = _alias_in_range(t5 * _RAD - off[4], lo[4] - tol, hi[4] + tol)
                    if v5 is None:
                        continue
                    if singular:
                        v4 = self._wrap_near(t4 * _RAD - off[3], p[3])
                        if not lo[3] - tol <= v4 <= hi[3] + tol:
                            continue
                    else:
                        v4 = _nearest_alias(t4 * _RAD - off[3], p[3], lo[3] - tol, hi[3] + tol)
                    v6 = _nearest_alias(t6 * _RAD - off[5], p[5], lo[5] - tol, hi[5] + tol)
                    if v4 is None or v6 is None:
                        continue
                    c = (cost + (v4 - p[3]) ** 2 + (v5 - p[4]) ** 2 + (v6 - p[5]) ** 2)
                    if flip_matters and (v5 >= 0.0) != near_noflip and not singular:
                        c += WRIST_FLIP_PENALTY_DEG2
                    if c < best_cost:
                        best_cost = c
                        best = (fixed[0], fixed[1], fixed[2], v4, v5, v6, br, singular)
        if best is not None:
            q = best[:6]
            br = best[6]
            sol = IKSolution(q, "front" if br.front else "rear", "up" if br.elbow_up else "down",
                             "noflip" if q[4] >= 0.0 else "flip", True, (), best[7])
            return IKResult(True, np.array(q), solution=sol)
        sols, _ = self._solve(m, None, p[3])
        closest = min(sols, key=lambda s: sum(v.excess_deg for v in s.violations))
        worst = max(closest.violations, key=lambda v: v.excess_deg)
        return IKResult(False, None, kind="out_of_range", solution=closest,
                        violations=closest.violations,
                        reason="no solution inside the joint ranges: "
                               f"nearest has {worst.describe()}")

    def inverse_pose(self, pose: Sequence[float], near: Sequence[float] | None = None,
                     tool: np.ndarray | None = None) -> IKResult:
        return self.inverse(pose_to_matrix(pose, self.convention), near=near, tool=tool)

    # ---- batch --------------------------------------------------------------
    def inverse_batch(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised IK of N flange poses (N, 4, 4): all 8 branches.

        Returns ``q_deg`` (N, 8, 6), with J1-J3 and J5 wrapped into range where
        possible, J4/J6 in (-180, 180], and ``valid`` (N, 8): reachable and in range.
        NaN marks an unreachable branch. Branch order: (front, rear) x (up, down)
        x (noflip, flip). At a singular wrist J4 = 0.
        """
        return _batch_ik(self, np.asarray(t, dtype=float))

    # ---- differential ----------------------------------------------------------
    def jacobian(self, q_deg: Sequence[float], tool: np.ndarray | None = None) -> np.ndarray:
        """Geometric Jacobian (6x6) in the base frame: rows vx, vy, vz (mm/rad),
        wx, wy, wz (rad/rad), at the flange or the TCP of ``tool``."""
        frames = solver.joint_frames(self.geometry, self._theta(q_deg))
        if tool is not None:
            m = self.forward_rows(q_deg, tool)
            pe = (m[0][3], m[1][3], m[2][3])
        else:
            pe = frames[6][1]
        jac = np.empty((6, DOF))
        for i in range(DOF):
            z, o = frames[i]
            rx, ry, rz = pe[0] - o[0], pe[1] - o[1], pe[2] - o[2]
            jac[0, i] = z[1] * rz - z[2] * ry
            jac[1, i] = z[2] * rx - z[0] * rz
            jac[2, i] = z[0] * ry - z[1] * rx
            jac[3, i], jac[4, i], jac[5, i] = z
        return jac

    def singularity(self, q_deg: Sequence[float]) -> SingularityDistances:
        g = self.geometry
        th = self._theta(q_deg)
        t5 = abs(math.remainder(th[4], math.pi))
        beta = math.remainder(th[2] + g.phi, math.pi)
        m = solver.fk_theta(g, th)
        wx, wy, _ = solver.wrist_centre(g, m)
        return SingularityDistances(wrist_deg=t5 * _RAD, elbow_deg=abs(beta) * _RAD,
                                    shoulder_mm=math.hypot(wx, wy))

    # ---- coupling and drive counts -------------------------------------------
    def axes_from_joints(self, q_deg: Sequence[float]) -> np.ndarray:
        """Axis angles m (what each drive turns) that put the joints at q."""
        q = [float(v) for v in q_deg]
        m5 = q[4] - self._r45 * q[3]
        m6 = q[5] - self._r46 * q[3] - self._r56 * m5
        return np.array((q[0], q[1], q[2], q[3], m5, m6))

    def joints_from_axes(self, m_deg: Sequence[float]) -> np.ndarray:
        """Joint angles q produced by the axis angles m (the mechanical coupling)."""
        m = [float(v) for v in m_deg]
        return np.array((m[0], m[1], m[2], m[3], m[4] + self._r45 * m[3],
                         m[5] + self._r46 * m[3] + self._r56 * m[4]))

    def counts_from_axes(self, m_deg: Sequence[float]) -> list[int]:
        """Drive position counts (motor side, after gear and encoder) of axis angles."""
        k = self._counts_per_deg
        return [round(float(m_deg[i]) * k[i]) for i in range(DOF)]

    def axes_from_counts(self, counts: Sequence[int]) -> np.ndarray:
        k = self._counts_per_deg
        return np.array([counts[i] / k[i] for i in range(DOF)])

    # The two conversions the motion cycle uses, on plain floats (no arrays):
    # joint degrees -> axis angles (coupling) -> drive counts, and back.
    def counts_from_joints(self, q_deg: Sequence[float], coupled: bool = True) -> list[int]:
        """Drive counts that put the joints at q (``coupled=False``: m = q, no compensation)."""
        k = self._counts_per_deg
        q4, q5, q6 = float(q_deg[3]), float(q_deg[4]), float(q_deg[5])
        if coupled:
            m5 = q5 - self._r45 * q4
            m6 = q6 - self._r46 * q4 - self._r56 * m5
        else:
            m5, m6 = q5, q6
        return [round(float(q_deg[0]) * k[0]), round(float(q_deg[1]) * k[1]),
                round(float(q_deg[2]) * k[2]), round(q4 * k[3]), round(m5 * k[4]),
                round(m6 * k[5])]

    def joints_from_counts(self, counts: Sequence[int], coupled: bool = True
                           ) -> tuple[float, ...]:
        """Joint angles seen through the drive counts (the inverse of the above)."""
        k = self._counts_per_deg
        m = [counts[i] / k[i] for i in range(DOF)]
        if not coupled:
            return tuple(m)
        return (m[0], m[1], m[2], m[3], m[4] + self._r45 * m[3],
                m[5] + self._r46 * m[3] + self._r56 * m[4])

    @property
    def counts_per_deg(self) -> tuple[float, ...]:
        return self._counts_per_deg


def load_robot(path: str | Path | None = None) -> Robot:
    """Load a robot file (default: the shipped ER50) and build its :class:`Robot`."""
    return Robot(load_robot_model(path))


# ---- helpers ----------------------------------------------------------------------
def _alias_in_range(v: float, lo: float, hi: float) -> float | None:
    """The first of v, v - 360, v + 360 (v wrapped into (-180, 180]) inside [lo, hi]."""
    if v <= -180.0 or v > 180.0:
        v = math.remainder(v, 360.0)
    if lo <= v <= hi:
        return v
    if lo <= v - 360.0 <= hi:
        return v - 360.0
    if lo <= v + 360.0 <= hi:
        return v + 360.0
    return None


def _nearest_alias(v: float, near: float, lo: float, hi: float) -> float | None:
    """The alias v + k*360 inside [lo, hi] closest to ``near``."""
    k = round((near - v) / 360.0)
    best = None
    for cand in (v + 360.0 * k, v + 360.0 * (k - 1), v + 360.0 * (k + 1)):
        if lo <= cand <= hi and (best is None or abs(cand - near) < abs(best - near)):
            best = cand
    return best


def _rows(t: np.ndarray | Sequence[Sequence[float]]) -> list[list[float]]:
    if isinstance(t, np.ndarray):
        return t[:3].tolist()
    return [list(map(float, t[0])), list(map(float, t[1])), list(map(float, t[2]))]


def _compose_rows(m: list[list[float]], tool: np.ndarray | Sequence[Sequence[float]]
                  ) -> list[list[float]]:
    """m · tool for 3x4 rows m and a 4x4 tool."""
    b = _rows(tool)
    out = []
    for i in range(3):
        a0, a1, a2, a3 = m[i]
        out.append([a0 * b[0][j] + a1 * b[1][j] + a2 * b[2][j] for j in range(3)]
                   + [a0 * b[0][3] + a1 * b[1][3] + a2 * b[2][3] + a3])
    return out


def _batch_ik(robot: Robot, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    g = robot.geometry
    off = robot._off_deg
    n = t.shape[0]
    # Contiguous columns of the rotation and position.
    r00, r02 = (np.ascontiguousarray(t[:, 0, j]) for j in (0, 2))
    r10, r12 = (np.ascontiguousarray(t[:, 1, j]) for j in (0, 2))
    r20, r22 = (np.ascontiguousarray(t[:, 2, j]) for j in (0, 2))
    wx = t[:, 0, 3] - g.d6 * r02
    wy = t[:, 1, 3] - g.d6 * r12
    wz = t[:, 2, 3] - g.d6 * r22
    rho = np.hypot(wx, wy)
    t1f = np.arctan2(wy, wx)
    y1 = wz - g.d1
    cols: list[list[np.ndarray]] = [[] for _ in range(DOF)]
    reach_all: list[np.ndarray] = []
    for front in (True, False):
        t1 = t1f if front else np.where(t1f <= 0.0, t1f + np.pi, t1f - np.pi)
        x1 = (rho if front else -rho) - g.a1
        cb = (x1 * x1 + y1 * y1 - (g.a2**2 + g.l3**2)) * (1.0 / (2.0 * g.a2 * g.l3))
        reach = np.abs(cb) <= 1.0 + solver.ARM_REACH_EPS
        beta0 = np.arccos(np.clip(cb, -1.0, 1.0))
        sb0 = np.sin(beta0)
        base = np.arctan2(y1, x1)
        den = g.a2 + g.l3 * cb
        c1, s1 = np.cos(t1), np.sin(t1)
        for up in (True, False):
            beta = -beta0 if up else beta0
            t2 = base - np.arctan2(-g.l3 * sb0 if up else g.l3 * sb0, den)
            t3 = beta - g.phi
            t23 = t2 + t3
            c23, s23 = np.cos(t23), np.sin(t23)
            ax, ay = c1 * c23, s1 * c23
            cx, cy = c1 * s23, s1 * s23
            w02 = ax * r02 + ay * r12 + s23 * r22
            w12 = s1 * r02 - c1 * r12
            w22 = cx * r02 + cy * r12 - c23 * r22
            w20 = cx * r00 + cy * r10 - c23 * r20
            s5 = np.hypot(w02, w12)
            t5 = np.arctan2(s5, -w22)
            singular = s5 < solver.WRIST_SINGULAR_EPS
            w00 = ax * r00 + ay * r10 + s23 * r20
            w10 = s1 * r00 - c1 * r10
            if singular.any():
                split = -np.arctan2(w10, w00)
            # theta6 from order-1 entries, as in solver.wrist_solutions.
            with np.errstate(divide="ignore", invalid="ignore"):
                c4, s4 = w02 / s5, w12 / s5
            sn6 = s4 * w00 - c4 * w10
            cs6 = s5 * w20 - w22 * (c4 * w00 + s4 * w10)
            for flip in (False, True):
                if flip:
                    t4 = np.arctan2(-w12, -w02)
                    t6 = np.arctan2(-sn6, -cs6)
                else:
                    t4 = np.arctan2(w12, w02)
                    t6 = np.arctan2(sn6, cs6)
                if singular.any():
                    t4 = np.where(singular, 0.0, t4)
                    t6 = np.where(singular, split, t6)
                for j, v in enumerate((t1, t2, t3, t4, -t5 if flip else t5, t6)):
                    cols[j].append(v)
                reach_all.append(reach)
    qd = np.empty((n, 8, DOF))
    rad = 180.0 / math.pi
    lo, hi = robot.min_deg - RANGE_TOL_DEG, robot.max_deg + RANGE_TOL_DEG
    valid = np.stack(reach_all, axis=1)
    for j in range(DOF):
        col = np.stack(cols[j], axis=1) * rad - off[j]
        if off[j] != 0.0:
            col = np.remainder(col + 180.0, 360.0) - 180.0
        if j in (0, 1, 2, 4):  # single-valued joints: take the in-range alias
            for shift in (360.0, -360.0):
                moved = col + shift
                fix = ((col < lo[j]) | (col > hi[j])) & (moved >= lo[j]) & (moved <= hi[j])
                np.copyto(col, moved, where=fix)
        valid &= (col >= lo[j]) & (col <= hi[j])
        qd[:, :, j] = col
    qd[~valid & ~np.stack(reach_all, axis=1)] = np.nan
    return qd, valid
