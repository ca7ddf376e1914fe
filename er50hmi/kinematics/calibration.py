"""Calibration arithmetic: the tool centre point from four or more flange poses
touching one fixed tip, and a user frame from three touched points.

Pure functions over numbers, mm and degrees at the boundary like the rest of
``kinematics``. Expected failures (too few or too similar poses, coincident or
collinear points, a tip that moved) are values with ``ok=False``, a ``kind``
and a ``reason`` for the operator, never exceptions. Point numbers in a reason
count from 1, as the operator recorded them ("point 2 of 4"); the index fields
count from 0, as the input sequence.

The thresholds below are documented with their reasons in docs/calibration.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from er50hmi.kinematics.frames import Frame
from er50hmi.kinematics.orientation import matrix_to_pose, rotation_angle_deg
from er50hmi.kinematics.robotfile import CONVENTIONS

Vec3 = tuple[float, float, float]
Pose = tuple[float, float, float, float, float, float]

# ---- TCP (4-point method) ---------------------------------------------------------
MIN_TCP_POSES = 4
# An operator records 4 to about 12; the bound keeps the O(N^2) pair check short.
MAX_TCP_POSES = 100
# The largest angle between two of the orientations must reach this: below it a
# touch error of e mm moves the TCP by several e.
MIN_PAIR_ANGLE_DEG = 30.0
# The spread in the weakest direction of the flange frame (see ToolCalibration.spread_deg)
# must reach this: below it the poses turn (nearly) about one axis only. The TCP error
# along that direction is sqrt(2/(N-1)) / (2 sin(spread/2)) times the touch error
# (per coordinate, one sigma): 3.1x for 4 poses at 15 deg, 1.6x at 30 deg.
MIN_SPREAD_DEG = 15.0
# A careful touch-up on a sharp tip repeats to a few tenths of a mm; beyond 1 mm the
# tip moved or a point was recorded badly.
DEFAULT_TCP_TOLERANCE_MM = 1.0
# The rotation part of an input transform must be a rotation to this (Robot.forward
# and pose_to_matrix give 1e-15; a matrix stored with 5 decimals about 1e-5).
ROTATION_TOL = 1e-4

# ---- user frame (3-point method) -----------------------------------------------------
# Points closer than this are one point touched twice.
MIN_POINT_DISTANCE_MM = 10.0
# The xy-plane point must lie at least this far from the x axis line, else the
# plane (and so z and y) is not defined by the points.
MIN_LINE_DISTANCE_MM = 10.0

_POINT_NAMES = ("origin", "+x point", "xy-plane point")


@dataclass(frozen=True)
class ToolCalibration:
    """The outcome of :func:`calibrate_tcp`; a value, never an exception.

    ``kind``: ``"ok"``, ``"bad_input"`` (shape, not a rigid transform, bad
    tolerance), ``"not_finite"``, ``"too_few"``, ``"too_many"``,
    ``"too_similar"`` (largest pairwise angle below ``MIN_PAIR_ANGLE_DEG``),
    ``"one_axis"`` (spread in the weakest direction below ``MIN_SPREAD_DEG``),
    ``"residual"`` (the points do not meet at one tip within the tolerance;
    the solution fields are filled so the operator sees which point).

    Fields that could not be computed for a refusal are ``None`` (or ``()``).
    """

    ok: bool
    kind: str = "ok"
    reason: str = ""
    tcp_offset_mm: Vec3 | None = None   # TCP in the flange frame
    tip_base_mm: Vec3 | None = None     # the fixed tip in the base frame
    residuals_mm: tuple[float, ...] = ()  # per input pose: |R_i t + p_i - tip|
    max_residual_mm: float | None = None
    rms_residual_mm: float | None = None
    # The pose that fits worst, each residual weighted by how much of it the fit can
    # absorb at that pose (a bad point pulls the fit towards itself, so the largest
    # plain residual can sit at a good point).
    suspect_index: int | None = None
    max_pair_angle_deg: float | None = None
    # Equivalent rotation angle between the poses in the direction of the flange frame
    # they constrain least: two poses turned by theta about an axis perpendicular to a
    # direction give theta there, and 0 along the axis itself.
    spread_deg: float | None = None
    weakest_axis: Vec3 | None = None    # that direction, unit vector in the flange frame
    condition_number: float | None = None  # of the 3N x 6 least-squares matrix
    # One-sigma 3D uncertainty of the TCP estimated from the residuals (mm).
    tcp_uncertainty_mm: float | None = None


@dataclass(frozen=True)
class UserFrameCalibration:
    """The outcome of :func:`calibrate_user_frame`; a value, never an exception.

    ``kind``: ``"ok"``, ``"bad_input"``, ``"not_finite"``, ``"coincident"``,
    ``"collinear"``. ``user2base`` maps user coordinates into the base frame,
    the same matrix as ``Frame(name, "user", pose, convention).matrix``.
    """

    ok: bool
    kind: str = "ok"
    reason: str = ""
    user2base: np.ndarray | None = field(default=None, compare=False, repr=False)
    pose: Pose | None = None            # (x, y, z mm, a, b, c deg) in ``convention``
    convention: str = "zyz"
    x_length_mm: float | None = None    # |+x point - origin|
    xy_distance_mm: float | None = None  # xy-plane point from the x axis line
    xy_angle_deg: float | None = None   # angle at the origin between +x and the xy point

    def frame(self, name: str) -> Frame:
        """The calibrated frame as a :class:`Frame` of kind "user"."""
        if not self.ok or self.pose is None:
            raise ValueError(f"user frame {name!r} not calibrated: {self.reason}")
        return Frame(name, "user", self.pose, self.convention)


def _refuse_tool(kind: str, reason: str, **values: Any) -> ToolCalibration:
    return ToolCalibration(False, kind, reason, **values)


def _check_transforms(flange2base: Any) -> ToolCalibration | np.ndarray:
    try:
        t = np.asarray(flange2base, dtype=float)
    except (TypeError, ValueError) as exc:
        return _refuse_tool("bad_input", f"flange poses: expected N 4x4 transforms ({exc})")
    if t.ndim != 3 or t.shape[1:] != (4, 4):
        return _refuse_tool("bad_input", "flange poses: expected N 4x4 transforms, got an "
                                         f"array of shape {t.shape}")
    n = t.shape[0]
    if n < MIN_TCP_POSES:
        return _refuse_tool("too_few", f"{MIN_TCP_POSES} flange poses needed (the same tip "
                                       f"touched from {MIN_TCP_POSES} orientations), got {n}")
    if n > MAX_TCP_POSES:
        return _refuse_tool("too_many", f"at most {MAX_TCP_POSES} flange poses, got {n}")
    bad = np.argwhere(~np.isfinite(t))
    if bad.size:
        i, r, c = (int(v) for v in bad[0])
        return _refuse_tool("not_finite", f"point {i + 1} of {n}: entry [{r}][{c}] of its "
                                          f"flange pose is {t[i, r, c]}")
    for i in range(n):
        rot = t[i, :3, :3]
        ortho = float(np.abs(rot.T @ rot - np.eye(3)).max())
        det = float(np.linalg.det(rot))
        if ortho > ROTATION_TOL or det < 0.0:
            return _refuse_tool("bad_input", f"point {i + 1} of {n}: the flange pose is not a "
                                             f"rigid transform (|R^T R - I| = {ortho:.3g}, "
                                             f"det R = {det:.6g})")
        if np.abs(t[i, 3] - (0.0, 0.0, 0.0, 1.0)).max() > 1e-9:
            return _refuse_tool("bad_input", f"point {i + 1} of {n}: the last row of the flange "
                                             f"pose is {t[i, 3].tolist()}, not [0, 0, 0, 1]")
    return t


def _orientation_spread(rots: np.ndarray) -> tuple[float, Vec3]:
    """The spread angle (deg) in the least constrained flange direction, and that direction.

    With D the stack of all pairwise differences R_i - R_j (P = N(N-1)/2 pairs),
    D^T D = N^2 (I - Rm^T Rm), Rm the mean rotation matrix; the RMS pairwise
    singular value in a direction is then s = sqrt(2N/(N-1) * lambda), and
    s = 2 sin(theta/2) for two poses turned by theta about a perpendicular axis.
    """
    n = rots.shape[0]
    rm = rots.mean(axis=0)
    lam, vec = np.linalg.eigh(np.eye(3) - rm.T @ rm)
    s = math.sqrt(max(0.0, 2.0 * n / (n - 1) * float(lam[0])))
    axis = vec[:, 0]
    if axis[int(np.argmax(np.abs(axis)))] < 0.0:
        axis = -axis
    return math.degrees(2.0 * math.asin(min(1.0, s / 2.0))), _vec3(axis)


def _vec3(v: np.ndarray) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))


def _fmt(v: Vec3) -> str:
    # round first so that -1e-17 is shown as 0.00, not -0.00
    return "(" + ", ".join(f"{round(c, 2) + 0.0:.2f}" for c in v) + ")"


def _clean(pose: Pose) -> Pose:
    """The pose with -0.0 shown as 0.0 (b = atan2(-0.0, 1) in some conventions)."""
    x, y, z, a, b, c = (v + 0.0 for v in pose)
    return (x, y, z, a, b, c)


def calibrate_tcp(flange2base: Sequence[np.ndarray] | np.ndarray,
                  tolerance_mm: float = DEFAULT_TCP_TOLERANCE_MM) -> ToolCalibration:
    """The TCP offset (flange frame) from N >= 4 flange poses touching one fixed tip.

    ``flange2base``: N transforms base <- flange (4x4, mm), e.g. ``Robot.forward(q)``
    for the joints recorded at each touch. Solves R_i·t + p_i = tip for t and tip
    by linear least squares; refuses (``ok=False``) with the reason when the poses
    cannot determine t or when a residual exceeds ``tolerance_mm``.
    """
    try:
        tol = float(tolerance_mm) if not isinstance(tolerance_mm, bool | str) else math.nan
    except (TypeError, ValueError):
        tol = math.nan
    if not (math.isfinite(tol) and tol > 0.0):
        return _refuse_tool("bad_input", f"residual tolerance must be a number > 0 mm, "
                                         f"got {tolerance_mm!r}")
    checked = _check_transforms(flange2base)
    if isinstance(checked, ToolCalibration):
        return checked
    t = checked
    n = t.shape[0]
    rots = t[:, :3, :3]

    best = (0.0, 0, 1)
    for i in range(n):
        for j in range(i + 1, n):
            angle = rotation_angle_deg(rots[i], rots[j])
            if angle > best[0]:
                best = (angle, i, j)
    max_angle = best[0]
    spread, axis = _orientation_spread(rots)
    geometry = {"max_pair_angle_deg": max_angle, "spread_deg": spread, "weakest_axis": axis}
    if max_angle < MIN_PAIR_ANGLE_DEG:
        return _refuse_tool(
            "too_similar",
            f"orientations too similar: the largest angle between two of the {n} poses is "
            f"{max_angle:.1f} deg (points {best[1] + 1} and {best[2] + 1}); at least "
            f"{MIN_PAIR_ANGLE_DEG:g} deg needed: touch the tip from clearly different "
            "orientations", **geometry)
    if spread < MIN_SPREAD_DEG:
        return _refuse_tool(
            "one_axis",
            f"the poses turn about one axis only: along the flange direction {_fmt(axis)} "
            f"they differ by {spread:.1f} deg, "
            f"at least {MIN_SPREAD_DEG:g} deg needed, so the TCP offset along it is not "
            "determined: tilt the tool about a second axis", **geometry)

    # Unknowns x = (t, tip): [R_i  -I] x = -p_i, three rows per pose.
    a = np.zeros((3 * n, 6))
    a[:, 3:] = np.tile(-np.eye(3), (n, 1))
    a[:, :3] = rots.reshape(3 * n, 3)
    b = -t[:, :3, 3].reshape(3 * n)
    x, _, _, sv = np.linalg.lstsq(a, b, rcond=None)
    tcp, tip = x[:3], x[3:]
    r = (a @ x - b).reshape(n, 3)
    res = np.linalg.norm(r, axis=1)
    ssr = float((r * r).sum())
    # Which pose to blame: a bad pose pulls the fit towards itself, so its plain residual
    # can be smaller than a good pose's. Weighting each residual by the inverse of its
    # block of the residual projector I - Q Q^T (what the fit cannot absorb there) names it.
    q, _ = np.linalg.qr(a)
    score = np.empty(n)
    for i in range(n):
        qi = q[3 * i:3 * i + 3]
        block = np.eye(3) - qi @ qi.T
        score[i] = float(r[i] @ np.linalg.pinv(block, rcond=1e-9, hermitian=True) @ r[i])
    suspect = int(np.argmax(score))
    cov = np.linalg.inv(a.T @ a) * (ssr / (3 * n - 6))
    worst = int(np.argmax(res))
    values = dict(
        tcp_offset_mm=_vec3(tcp), tip_base_mm=_vec3(tip),
        residuals_mm=tuple(float(v) for v in res), max_residual_mm=float(res[worst]),
        rms_residual_mm=float(math.sqrt(float((res * res).mean()))), suspect_index=suspect,
        condition_number=float(sv[0] / sv[-1]),
        tcp_uncertainty_mm=float(math.sqrt(max(0.0, float(np.trace(cov[:3, :3]))))),
        **geometry)
    if res[worst] > tol:
        return _refuse_tool(
            "residual",
            f"the {n} points do not meet at one tip: largest residual {res[worst]:.3f} mm at "
            f"point {worst + 1}, tolerance {tol:g} mm; point {suspect + 1} fits "
            "worst: the tip moved or that point was recorded badly, record it again",
            **values)
    return ToolCalibration(True, **values)


def tool_pose_from_tcp(tcp_offset_mm: Sequence[float], convention: str = "zyz",
                       rotation: np.ndarray | None = None) -> Pose:
    """The tool pose (x, y, z mm, a, b, c deg) of a TCP offset in the flange frame.

    The orientation is the flange's (the identity, read back as (0, 0, 0) in
    every convention) unless ``rotation`` gives the tool2flange rotation to keep,
    e.g. ``Frame(...).matrix[:3, :3]`` of the tool being re-calibrated. Raises
    ValueError with the reason on non-finite or malformed input.
    """
    if convention not in CONVENTIONS:
        raise ValueError(f"unknown orientation convention {convention!r}; "
                         f"use one of {CONVENTIONS}")
    try:
        offset = np.asarray(tcp_offset_mm, dtype=float)
    except (TypeError, ValueError):
        offset = np.empty(0)
    if offset.shape != (3,) or not np.isfinite(offset).all():
        raise ValueError(f"TCP offset: expected 3 finite numbers (x, y, z mm), "
                         f"got {tcp_offset_mm!r}")
    m = np.eye(4)
    if rotation is not None:
        rot = np.asarray(rotation, dtype=float)
        if (rot.shape != (3, 3) or not np.isfinite(rot).all()
                or np.abs(rot.T @ rot - np.eye(3)).max() > ROTATION_TOL
                or np.linalg.det(rot) < 0.0):
            raise ValueError("tool rotation: expected a 3x3 rotation matrix")
        m[:3, :3] = rot
    m[:3, 3] = offset
    return _clean(matrix_to_pose(m, convention))


# ---- user frame ----------------------------------------------------------------------
def _refuse_user(kind: str, reason: str, convention: str, **values: Any
                 ) -> UserFrameCalibration:
    return UserFrameCalibration(False, kind, reason, convention=convention, **values)


def calibrate_user_frame(origin_mm: Sequence[float], x_point_mm: Sequence[float],
                         xy_point_mm: Sequence[float], convention: str = "zyz"
                         ) -> UserFrameCalibration:
    """A user frame from three points touched in the base frame (mm).

    ``origin_mm`` becomes the frame's origin, ``x_point_mm`` lies on its +x axis
    and ``xy_point_mm`` anywhere in its xy plane on the +y side:
    x = normalize(p_x - o), z = normalize(x × (p_xy - o)), y = z × x.
    """
    if convention not in CONVENTIONS:
        return _refuse_user("bad_input", f"unknown orientation convention {convention!r}; "
                                         f"use one of {CONVENTIONS}", "zyz")
    pts = []
    for name, raw in zip(_POINT_NAMES, (origin_mm, x_point_mm, xy_point_mm), strict=True):
        try:
            p = np.asarray(raw, dtype=float)
        except (TypeError, ValueError):
            p = np.empty(0)
        if p.shape != (3,):
            return _refuse_user("bad_input", f"{name}: expected 3 numbers (x, y, z mm), "
                                             f"got {raw!r}", convention)
        for axis, v in zip("xyz", p, strict=True):
            if not math.isfinite(v):
                return _refuse_user("not_finite", f"{name}: {axis} is {v}", convention)
        pts.append(p)
    o, px, pxy = pts
    pairs = ((0, 1), (0, 2), (1, 2))
    dists = [float(np.linalg.norm(pts[j] - pts[i])) for i, j in pairs]
    k = int(np.argmin(dists))
    if dists[k] < MIN_POINT_DISTANCE_MM:
        i, j = pairs[k]
        return _refuse_user(
            "coincident",
            f"the {_POINT_NAMES[i]} and the {_POINT_NAMES[j]} are {dists[k]:.3f} mm apart; "
            f"at least {MIN_POINT_DISTANCE_MM:g} mm needed (several hundred for an accurate "
            "frame)", convention)
    x_len = dists[0]
    x = (px - o) / x_len
    v = pxy - o
    along = float(v @ x)
    off_line = float(np.linalg.norm(v - along * x))
    angle = math.degrees(math.atan2(off_line, along))
    measured = {"x_length_mm": x_len, "xy_distance_mm": off_line, "xy_angle_deg": angle}
    if off_line < MIN_LINE_DISTANCE_MM:
        return _refuse_user(
            "collinear",
            f"the three points are (nearly) on one line: the xy-plane point is "
            f"{off_line:.3f} mm from the x axis line ({angle:.2f} deg off +x at the origin); "
            f"at least {MIN_LINE_DISTANCE_MM:g} mm needed: touch a point well to the +y side",
            convention, **measured)
    z = np.cross(x, v)
    z /= np.linalg.norm(z)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, o
    m.setflags(write=False)
    return UserFrameCalibration(True, user2base=m, pose=_clean(matrix_to_pose(m, convention)),
                                convention=convention, **measured)
