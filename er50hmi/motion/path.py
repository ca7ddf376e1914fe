"""Path geometry for MoveL/MoveC and the along-the-path reach check.

Owns the *shape* of Cartesian motions, separate from their timing: a path
maps a parameter u in [0, 1] to a TCP pose (position mm, rotation matrix).
Position and orientation share u; the time scaler (see ``planner``) turns
u into u(t) under the TCP, orientation and joint limits. Orientation goes
from the start to the end rotation by slerp (a constant-axis rotation).

``check_path`` tracks a path with the least-change IK from a start joint
vector and reports, as a value, where (fraction of the path, joint, value)
it would leave the joint ranges, change configuration, jump, or cross a
singularity: the failure's kind is a :class:`PathFailure` member, its
``detail`` the reason without the location, so callers compose their own
messages from fields. ``find_start`` finds a start configuration that keeps
the whole path feasible when one exists. :func:`drive` runs any of these
generators to its end (headless callers and tests).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Generator, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TypeVar

import numpy as np

from er50hmi.kinematics.orientation import axis_angle_rows
from er50hmi.kinematics.robot import Robot

# Points closer than this (mm) are coincident; a via point closer than this
# to the chord makes the arc degenerate (collinear).
COINCIDENT_MM = 1e-3
COLLINEAR_MM = 1e-3
# Sampling of the reach check: at most this far apart along the path.
CHECK_STEP_MM = 2.0
CHECK_STEP_DEG = 1.0
# A joint moving more than this per check sample while the TCP moves at most
# CHECK_STEP_MM means the IK jumped (a branch switch or a singular crossing).
JUMP_DEG_PER_SAMPLE = 10.0


class PathError(ValueError):
    """A path that cannot be built (coincident or collinear points)."""


class PathFailure(StrEnum):
    """Why a path check failed (``OK`` when it did not).

    A ``str`` Enum: ``check.kind == "singular"`` keeps working for callers
    that compare with the old strings.
    """

    OK = "ok"
    START_MISMATCH = "start_mismatch"  # the start joints are not at the path start
    UNREACHABLE = "unreachable"        # a pose along the path is outside the workspace
    OUT_OF_RANGE = "out_of_range"      # a joint would leave its range
    CONFIG_CHANGE = "config_change"    # arm, elbow or wrist configuration would change
    JUMP = "jump"                      # a joint would jump (a singularity crossed)
    SINGULAR = "singular"              # too close to a wrist, elbow or shoulder singularity


_T = TypeVar("_T")


def drive(gen: Generator[None, None, _T]) -> _T:
    """Run a planning generator to its end and return its value."""
    while True:
        try:
            next(gen)
        except StopIteration as stop:
            return stop.value  # type: ignore[no-any-return]


Vec3 = tuple[float, float, float]
Rot3 = list[list[float]]


def _matmul(a: Rot3, b: Rot3) -> Rot3:
    return [[a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] for j in range(3)]
            for i in range(3)]


def _rot_log(r: Rot3) -> tuple[Vec3, float]:
    """Axis and angle (rad) of a rotation matrix, robust near 0 and pi."""
    cos = (r[0][0] + r[1][1] + r[2][2] - 1.0) / 2.0
    cos = max(-1.0, min(1.0, cos))
    angle = math.acos(cos)
    if angle < 1e-12:
        return (0.0, 0.0, 1.0), 0.0
    if angle > math.pi - 1e-6:
        # Near pi the skew part vanishes: take the axis from the diagonal.
        d = [max(0.0, (r[i][i] + 1.0) / 2.0) for i in range(3)]
        k = max(range(3), key=lambda i: d[i])
        axis = [0.0, 0.0, 0.0]
        axis[k] = math.sqrt(d[k])
        for j in range(3):
            if j != k:
                axis[j] = (r[k][j] + r[j][k]) / (4.0 * axis[k])
        n = math.sqrt(sum(a * a for a in axis))
        return (axis[0] / n, axis[1] / n, axis[2] / n), angle
    s = 2.0 * math.sin(angle)
    return ((r[2][1] - r[1][2]) / s, (r[0][2] - r[2][0]) / s, (r[1][0] - r[0][1]) / s), angle


class _Slerp:
    """R(u) = R0 · Rot(axis, u·angle): constant-axis interpolation R0 -> R1."""

    def __init__(self, r0: Rot3, r1: Rot3) -> None:
        self.r0 = r0
        rel = _matmul([list(row) for row in zip(*r0, strict=True)], r1)
        self.axis, self.angle = _rot_log(rel)

    def at(self, u: float) -> Rot3:
        if self.angle == 0.0:
            return [row[:] for row in self.r0]
        return _matmul(self.r0, axis_angle_rows(self.axis, u * self.angle))


def _split(t: np.ndarray | Sequence[Sequence[float]]) -> tuple[Vec3, Rot3]:
    a = np.asarray(t, dtype=float)
    return (float(a[0, 3]), float(a[1, 3]), float(a[2, 3])), a[:3, :3].tolist()


def _rows(p: Vec3, r: Rot3) -> list[list[float]]:
    return [[r[0][0], r[0][1], r[0][2], p[0]],
            [r[1][0], r[1][1], r[1][2], p[1]],
            [r[2][0], r[2][1], r[2][2], p[2]]]


class CartesianPath(ABC):
    """Common interface: ``pose_rows(u)``, ``position(u)``, lengths."""

    kind = "path"
    length_mm: float
    angle_deg: float

    @abstractmethod
    def position(self, u: float) -> Vec3:
        """TCP position (mm) at u in [0, 1]."""

    @abstractmethod
    def distance_mm(self, p: Sequence[float]) -> float:
        """Distance of a point from the ideal path."""

    def rotation(self, u: float) -> Rot3:
        return self._slerp.at(u)

    def pose_rows(self, u: float) -> list[list[float]]:
        """The TCP pose at u as 3x4 nested lists (the fast form)."""
        return _rows(self.position(u), self.rotation(u))

    def pose(self, u: float) -> np.ndarray:
        m = self.pose_rows(u)
        return np.array([m[0], m[1], m[2], [0.0, 0.0, 0.0, 1.0]])

    _slerp: _Slerp


class LinePath(CartesianPath):
    """A straight TCP line from T0 to T1, orientation by slerp."""

    kind = "line"

    def __init__(self, t0: np.ndarray, t1: np.ndarray) -> None:
        self.p0, r0 = _split(t0)
        self.p1, r1 = _split(t1)
        self.d = (self.p1[0] - self.p0[0], self.p1[1] - self.p0[1], self.p1[2] - self.p0[2])
        self.length_mm = math.sqrt(sum(v * v for v in self.d))
        self._slerp = _Slerp(r0, r1)
        self.angle_deg = math.degrees(self._slerp.angle)
        if self.length_mm < COINCIDENT_MM and self.angle_deg < 1e-6:
            raise PathError("line start and end coincide (no motion)")

    def position(self, u: float) -> Vec3:
        p, d = self.p0, self.d
        return (p[0] + u * d[0], p[1] + u * d[1], p[2] + u * d[2])

    def distance_mm(self, p: Sequence[float]) -> float:
        """Distance of a point from the ideal segment."""
        if self.length_mm == 0.0:
            return math.dist(p, self.p0)
        w = [p[i] - self.p0[i] for i in range(3)]
        u = sum(w[i] * self.d[i] for i in range(3)) / self.length_mm**2
        u = max(0.0, min(1.0, u))
        return math.dist(p, self.position(u))


class ArcPath(CartesianPath):
    """A circular TCP arc from T0 through the via point to T1.

    Only the via point's position matters (its orientation is ignored);
    orientation goes from T0's to T1's rotation by slerp.
    """

    kind = "arc"

    def __init__(self, t0: np.ndarray, tvia: np.ndarray, t1: np.ndarray) -> None:
        p0, r0 = _split(t0)
        pv, _ = _split(tvia)
        p1, r1 = _split(t1)
        a, v, b = np.array(p0), np.array(pv), np.array(p1)
        for n1, x1, n2, x2 in (("start", a, "via", v), ("via", v, "end", b),
                               ("start", a, "end", b)):
            if np.linalg.norm(x1 - x2) < COINCIDENT_MM:
                raise PathError(f"degenerate arc: {n1} and {n2} points coincide")
        chord = b - a
        off = (v - a) - chord * (np.dot(v - a, chord) / np.dot(chord, chord))
        if np.linalg.norm(off) < COLLINEAR_MM:
            raise PathError("degenerate arc: start, via and end points are collinear "
                            f"(via point {np.linalg.norm(off):.4f} mm from the chord)")
        # Circumcentre of the triangle a, v, b.
        u1, u2 = v - a, b - a
        n = np.cross(u1, u2)
        nn = float(np.dot(n, n))
        c = a + (np.dot(u1, u1) * np.cross(u2, n) + np.dot(u2, u2) * np.cross(n, u1)) / (2 * nn)
        self.centre = tuple(float(x) for x in c)
        self.radius_mm = float(np.linalg.norm(a - c))
        self.normal = tuple(float(x) for x in n / math.sqrt(nn))
        e1 = (a - c) / self.radius_mm
        e2 = np.cross(np.array(self.normal), e1)
        self.e1 = tuple(float(x) for x in e1)
        self.e2 = tuple(float(x) for x in e2)

        def ang(p: np.ndarray) -> float:
            w = p - c
            t = math.atan2(float(np.dot(w, e2)), float(np.dot(w, e1)))
            return t if t >= 0.0 else t + 2.0 * math.pi

        # With the normal from (v - a) x (b - a) the via lies before the end.
        self.via_angle = ang(v)
        self.sweep = ang(b)
        self.length_mm = self.radius_mm * self.sweep
        self._slerp = _Slerp(r0, r1)
        self.angle_deg = math.degrees(self._slerp.angle)
        self.p0, self.pvia, self.p1 = p0, pv, p1

    def position(self, u: float) -> Vec3:
        t = u * self.sweep
        ct, st = math.cos(t), math.sin(t)
        c, r, e1, e2 = self.centre, self.radius_mm, self.e1, self.e2
        return (c[0] + r * (ct * e1[0] + st * e2[0]),
                c[1] + r * (ct * e1[1] + st * e2[1]),
                c[2] + r * (ct * e1[2] + st * e2[2]))

    def distance_mm(self, p: Sequence[float]) -> float:
        """Distance of a point from the ideal circle (its plane and radius)."""
        w = [p[i] - self.centre[i] for i in range(3)]
        h = sum(w[i] * self.normal[i] for i in range(3))
        inplane = math.sqrt(max(0.0, sum(x * x for x in w) - h * h))
        return math.hypot(h, inplane - self.radius_mm)


@dataclass(frozen=True)
class PathCheck:
    """The outcome of tracking a path with IK; a value, never an exception.

    ``reason`` is the full text ("at 42.0 % of the line: J5 = ..."), what the
    worker replies; ``detail`` the same without the location prefix, naming
    the joint whenever ``joint`` is set; ``fraction`` says where.
    """

    ok: bool
    kind: PathFailure = PathFailure.OK
    fraction: float = 1.0
    joint: int | None = None       # 1-based
    value_deg: float | None = None
    reason: str = ""
    q_end_deg: tuple[float, ...] | None = None
    samples_u: tuple[float, ...] = field(default=(), repr=False)
    samples_q: tuple[tuple[float, ...], ...] = field(default=(), repr=False)
    detail: str = ""


def _failed(kind: PathFailure, u: float, where: str, detail: str, joint: int | None = None,
            value_deg: float | None = None) -> PathCheck:
    return PathCheck(False, kind, u, joint, value_deg,
                     reason=f"{where}: {detail}" if where else detail, detail=detail)


def sample_count(path: CartesianPath, step_mm: float = CHECK_STEP_MM,
                 step_deg: float = CHECK_STEP_DEG) -> int:
    return max(8, math.ceil(path.length_mm / step_mm), math.ceil(path.angle_deg / step_deg))


def check_path(robot: Robot, path: CartesianPath, q_start_deg: Sequence[float],
               tool: np.ndarray | None = None, n_samples: int | None = None) -> PathCheck:
    """Track ``path`` from ``q_start_deg`` with the least-change IK.

    The start joints must reach the path's start pose (within 0.01 mm); the
    configuration (arm, elbow, wrist) must stay the same all along, no joint
    may leave its range or jump, and the wrist, elbow and shoulder must stay
    outside the robot file's stop thresholds.
    """
    return drive(iter_check_path(robot, path, q_start_deg, tool, n_samples))


YIELD_EVERY = 2


def iter_check_path(robot: Robot, path: CartesianPath, q_start_deg: Sequence[float],
                    tool: np.ndarray | None = None, n_samples: int | None = None
                    ) -> Generator[None, None, PathCheck]:
    """:func:`check_path` as a generator that yields every few samples, so the
    motion worker can spread a plan over the slack of several cycles."""
    thr = robot.model.singularity
    q_prev = tuple(float(v) for v in q_start_deg)
    m0 = robot.forward_rows(q_prev, tool)
    p_start = path.position(0.0)
    gap = math.dist((m0[0][3], m0[1][3], m0[2][3]), p_start)
    if gap > 0.01:
        return _failed(PathFailure.START_MISMATCH, 0.0, "",
                       f"the start joints are {gap:.3f} mm away from the path start")
    n = n_samples or sample_count(path)
    first = robot.inverse(path.pose_rows(0.0), near=q_prev, tool=tool)
    config = first.solution.config if first.ok and first.solution else None
    us: list[float] = [0.0]
    qs: list[tuple[float, ...]] = [q_prev]
    for k in range(1, n + 1):
        if k % YIELD_EVERY == 0:
            yield
        u = k / n
        res = robot.inverse(path.pose_rows(u), near=q_prev, tool=tool)
        where = f"at {100.0 * u:.1f} % of the {path.kind}"
        if not res.ok:
            if res.kind == "unreachable":
                return _failed(PathFailure.UNREACHABLE, u, where, res.reason)
            v = max(res.violations, key=lambda x: x.excess_deg)
            return _failed(PathFailure.OUT_OF_RANGE, u, where, v.describe(), v.joint,
                           v.value_deg)
        assert res.q_deg is not None and res.solution is not None
        q = tuple(float(x) for x in res.q_deg)
        if config is not None and res.solution.config != config:
            changed = [n for n, a, b in zip(("arm", "elbow", "wrist"), config,
                                            res.solution.config, strict=True) if a != b]
            return _failed(PathFailure.CONFIG_CHANGE, u, where,
                           f"needs a configuration change ({', '.join(changed)}: {config} -> "
                           f"{res.solution.config})")
        jumps = [abs(a - b) for a, b in zip(q, q_prev, strict=True)]
        worst = max(range(len(jumps)), key=lambda i: jumps[i])
        if jumps[worst] > JUMP_DEG_PER_SAMPLE:
            wrapped = abs(jumps[worst] - 360.0) < JUMP_DEG_PER_SAMPLE
            if wrapped:
                # The joint went round through +-180 deg: it would pass its range limit.
                limit = robot.model.max_deg[worst] if q_prev[worst] > 0 else \
                    robot.model.min_deg[worst]
                return _failed(PathFailure.OUT_OF_RANGE, u, where,
                               f"J{worst + 1} would pass its range limit {limit:g} deg",
                               worst + 1, limit)
            return _failed(PathFailure.JUMP, u, where,
                           f"J{worst + 1} would jump {jumps[worst]:.1f} deg (singularity "
                           f"crossed)", worst + 1, q[worst])
        sd = robot.singularity(q)
        if sd.wrist_deg < thr.wrist_stop_deg and not (k == n and sd.wrist_deg == 0.0):
            return _failed(PathFailure.SINGULAR, u, where,
                           f"wrist singularity (J5 = {q[4]:.3f} deg)", 5, q[4])
        if sd.elbow_deg < thr.elbow_stop_deg:
            return _failed(PathFailure.SINGULAR, u, where,
                           f"elbow singularity (arm stretched, J3 = {q[2]:.3f} deg)", 3, q[2])
        if sd.shoulder_mm < thr.shoulder_stop_mm:
            return _failed(PathFailure.SINGULAR, u, where,
                           f"shoulder singularity (wrist centre {sd.shoulder_mm:.1f} mm from "
                           f"the J1 axis)", 1, q[0])
        us.append(u)
        qs.append(q)
        q_prev = q
    return PathCheck(True, q_end_deg=q_prev, samples_u=tuple(us), samples_q=tuple(qs))


def find_start(robot: Robot, path: CartesianPath, near_deg: Sequence[float],
               tool: np.ndarray | None = None) -> tuple[tuple[float, ...] | None, PathCheck]:
    """A start joint vector from which the whole path is feasible.

    Tries the least-change solution at the start pose first, then every other
    in-range solution, nearest first. Returns (q_start, its check) or
    (None, the first failure).
    """
    return drive(iter_find_start(robot, path, near_deg, tool))


def iter_find_start(robot: Robot, path: CartesianPath, near_deg: Sequence[float],
                    tool: np.ndarray | None = None
                    ) -> Generator[None, None, tuple[tuple[float, ...] | None, PathCheck]]:
    """:func:`find_start` as a generator for planning in the worker's slack."""
    start = path.pose_rows(0.0)
    near = tuple(float(v) for v in near_deg)
    sols = [s for s in robot.inverse_all(start, tool=tool, q4_hint_deg=near[3]) if s.in_range]
    sols.sort(key=lambda s: sum((a - b) ** 2 for a, b in zip(s.q, near, strict=True)))
    first_fail: PathCheck | None = None
    for s in sols:
        chk = yield from iter_check_path(robot, path, s.q, tool)
        if chk.ok:
            return tuple(float(v) for v in s.q), chk
        if first_fail is None:
            first_fail = chk
    if first_fail is None:
        res = robot.inverse(start, near=near, tool=tool)
        kind = (PathFailure.OUT_OF_RANGE if res.kind == "out_of_range"
                else PathFailure.UNREACHABLE)
        first_fail = _failed(kind, 0.0, "at the start", res.reason)
    return None, first_fail
