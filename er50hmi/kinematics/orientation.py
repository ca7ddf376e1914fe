"""Euler-angle conventions for the (a, b, c) of a pose, in one place.

Conventions (angles in degrees at this boundary):

- ``zyz`` (the default, SPEC section 6): R = Rz(c)·Ry(b)·Rz(a) about fixed
  base axes. Read back with b in [0, 180], a and c in (-180, 180].
  At gimbal lock (b = 0 or b = 180) only a + c (resp. c - a) is defined:
  we report a = 0 and put the whole rotation into c.
- ``ZYX`` (intrinsic, "yaw-pitch-roll"): R = Rz(a)·Ry(b)·Rx(c): a about Z,
  then b about the new Y, then c about the new X. b in [-90, 90]. At
  b = ±90 we report c = 0 and put the rotation into a.
- ``xyz`` (fixed axes x, y, z): R = Rz(c)·Ry(b)·Rx(a); the same matrix as
  ZYX with a and c swapped; at b = ±90 a = 0.
- ``XYZ`` (intrinsic): R = Rx(a)·Ry(b)·Rz(c). b in [-90, 90]; at b = ±90 we
  report c = 0.

Every angle that is read back lies in (-180, 180] (b as stated above).
The functions work on plain floats so they can run in the motion cycle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from er50hmi.kinematics.robotfile import CONVENTIONS

_DEG = math.pi / 180.0
_RAD = 180.0 / math.pi
# Below this |sin(b)| (resp. |cos(b)|) the free angle is fixed by convention.
_GIMBAL_EPS = 1e-12

Matrix3 = list[list[float]]


def _norm_deg(x: float) -> float:
    """Wrap degrees into (-180, 180]."""
    x = math.fmod(x, 360.0)
    if x <= -180.0:
        x += 360.0
    elif x > 180.0:
        x -= 360.0
    # Keep -0.0 and tiny negatives at the boundary out of the readout.
    if x == 0.0:
        return 0.0
    if abs(x + 180.0) < 1e-12:
        return 180.0
    return x


def _rz(t: float) -> Matrix3:
    c, s = math.cos(t), math.sin(t)
    return [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]


def _ry(t: float) -> Matrix3:
    c, s = math.cos(t), math.sin(t)
    return [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]


def _rx(t: float) -> Matrix3:
    c, s = math.cos(t), math.sin(t)
    return [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]


def _mul(a: Matrix3, b: Matrix3) -> Matrix3:
    return [[a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] for j in range(3)]
            for i in range(3)]


def euler_to_matrix(a_deg: float, b_deg: float, c_deg: float, convention: str = "zyz") -> Matrix3:
    """The rotation matrix (nested lists) of Euler angles in a convention."""
    a, b, c = a_deg * _DEG, b_deg * _DEG, c_deg * _DEG
    if convention == "zyz":
        return _mul(_mul(_rz(c), _ry(b)), _rz(a))
    if convention == "ZYX":
        return _mul(_mul(_rz(a), _ry(b)), _rx(c))
    if convention == "xyz":
        return _mul(_mul(_rz(c), _ry(b)), _rx(a))
    if convention == "XYZ":
        return _mul(_mul(_rx(a), _ry(b)), _rz(c))
    raise ValueError(f"unknown orientation convention {convention!r}; use one of {CONVENTIONS}")


def matrix_to_euler(r: Sequence[Sequence[float]] | np.ndarray,
                    convention: str = "zyz") -> tuple[float, float, float]:
    """Euler angles (deg) of a rotation matrix, normalised as documented above."""
    if isinstance(r, np.ndarray):
        r = r.tolist()
    if convention == "zyz":
        sb = math.hypot(r[0][2], r[1][2])
        b = math.atan2(sb, r[2][2])
        if sb > _GIMBAL_EPS:
            c = math.atan2(r[1][2], r[0][2])
            # a from Rz(-c)·R = Ry(b)·Rz(a), row 1 = (sin a, cos a, 0): entries of order 1,
            # consistent with c (row 2 alone is ~sin b and inaccurate near gimbal lock).
            cc, sc = math.cos(c), math.sin(c)
            a = math.atan2(cc * r[1][0] - sc * r[0][0], cc * r[1][1] - sc * r[0][1])
        elif r[2][2] > 0:  # b = 0: R = Rz(a + c)
            a, c = 0.0, math.atan2(r[1][0], r[0][0])
        else:  # b = 180: R = Rz(c)·diag(-1, 1, -1)·Rz(a)
            a, c = 0.0, math.atan2(-r[1][0], -r[0][0])
        return _norm_deg(a * _RAD), b * _RAD, _norm_deg(c * _RAD)
    if convention in ("ZYX", "xyz"):
        cb = math.hypot(r[0][0], r[1][0])
        b = math.atan2(-r[2][0], cb)
        if cb > _GIMBAL_EPS:
            first = math.atan2(r[1][0], r[0][0])   # about Z
            # about X from Rz(-first)·R = Ry(b)·Rx(last), row 1 = (0, cos, -sin): order-1
            # entries consistent with first (row 2 alone is ~cos b near gimbal lock).
            cz, sz = math.cos(first), math.sin(first)
            last = math.atan2(sz * r[0][2] - cz * r[1][2], cz * r[1][1] - sz * r[0][1])
        else:
            first, last = math.atan2(-r[0][1], r[1][1]), 0.0
        z_deg, x_deg = _norm_deg(first * _RAD), _norm_deg(last * _RAD)
        if convention == "ZYX":
            return z_deg, b * _RAD, x_deg
        # xyz: (a about x, b about y, c about z); the free angle goes to c.
        if cb > _GIMBAL_EPS:
            return x_deg, b * _RAD, z_deg
        return 0.0, b * _RAD, z_deg
    if convention == "XYZ":
        cb = math.hypot(r[1][2], r[2][2])
        b = math.atan2(r[0][2], cb)
        if cb > _GIMBAL_EPS:
            a = math.atan2(-r[1][2], r[2][2])
            # c from Rx(-a)·R = Ry(b)·Rz(c), row 1 = (sin c, cos c, 0): order-1 entries
            # consistent with a (row 0 alone is ~cos b near gimbal lock).
            ca, sa = math.cos(a), math.sin(a)
            c = math.atan2(ca * r[1][0] + sa * r[2][0], ca * r[1][1] + sa * r[2][1])
        else:
            a, c = math.atan2(r[2][1], r[1][1]), 0.0
        return _norm_deg(a * _RAD), b * _RAD, _norm_deg(c * _RAD)
    raise ValueError(f"unknown orientation convention {convention!r}; use one of {CONVENTIONS}")


def pose_to_matrix(pose: Sequence[float], convention: str = "zyz") -> np.ndarray:
    """4x4 homogeneous transform (mm) of a pose (x, y, z mm, a, b, c deg)."""
    x, y, z, a, b, c = (float(v) for v in pose)
    r = euler_to_matrix(a, b, c, convention)
    return np.array([[r[0][0], r[0][1], r[0][2], x],
                     [r[1][0], r[1][1], r[1][2], y],
                     [r[2][0], r[2][1], r[2][2], z],
                     [0.0, 0.0, 0.0, 1.0]])


def matrix_to_pose(t: np.ndarray | Sequence[Sequence[float]],
                   convention: str = "zyz") -> tuple[float, float, float, float, float, float]:
    """The pose (x, y, z mm, a, b, c deg) of a 4x4 transform."""
    rows = t.tolist() if isinstance(t, np.ndarray) else t
    a, b, c = matrix_to_euler([rows[0][:3], rows[1][:3], rows[2][:3]], convention)
    return (float(rows[0][3]), float(rows[1][3]), float(rows[2][3]), a, b, c)


def rotation_angle_deg(r1: np.ndarray, r2: np.ndarray) -> float:
    """The angle (deg) of the rotation that takes r1 to r2."""
    m = np.asarray(r1)[:3, :3].T @ np.asarray(r2)[:3, :3]
    cos = (float(np.trace(m)) - 1.0) / 2.0
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def axis_angle_rows(axis: Sequence[float], angle_rad: float) -> list[list[float]]:
    """The rotation by ``angle_rad`` about the unit ``axis`` (Rodrigues), as nested
    lists: the fast form for per-cycle loops."""
    x, y, z = axis
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    v = 1.0 - c
    return [[c + x * x * v, x * y * v - z * s, x * z * v + y * s],
            [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
            [z * x * v - y * s, z * y * v + x * s, c + z * z * v]]


def matrices_to_euler(rots: np.ndarray, convention: str = "zyz") -> np.ndarray:
    """(N, 3) Euler angles (deg) of (N, 3, 3) rotations, as :func:`matrix_to_euler` gives
    them row by row; the default convention vectorised (the cycle's sample batches)."""
    rots = np.asarray(rots, dtype=float)
    if convention != "zyz":
        return np.array([matrix_to_euler(r, convention) for r in rots.tolist()]).reshape(-1, 3)
    r00, r01, r02 = rots[:, 0, 0], rots[:, 0, 1], rots[:, 0, 2]
    r10, r11, r12 = rots[:, 1, 0], rots[:, 1, 1], rots[:, 1, 2]
    r22 = rots[:, 2, 2]
    sb = np.hypot(r02, r12)
    b = np.arctan2(sb, r22)
    c = np.arctan2(r12, r02)
    cc, sc = np.cos(c), np.sin(c)
    a = np.arctan2(cc * r10 - sc * r00, cc * r11 - sc * r01)
    lock = sb <= _GIMBAL_EPS
    if lock.any():
        up = r22 > 0
        a = np.where(lock, 0.0, a)
        c = np.where(lock & up, np.arctan2(r10, r00), c)
        c = np.where(lock & ~up, np.arctan2(-r10, -r00), c)
    out = np.empty((len(rots), 3))
    out[:, 0] = _norm_deg_array(a * _RAD)
    out[:, 1] = b * _RAD
    out[:, 2] = _norm_deg_array(c * _RAD)
    return out


def _norm_deg_array(x: np.ndarray) -> np.ndarray:
    """:func:`_norm_deg` for arrays: wrap into (-180, 180], no -0.0."""
    x = np.fmod(x, 360.0)
    x = np.where(x <= -180.0, x + 360.0, np.where(x > 180.0, x - 360.0, x))
    x = np.where(np.abs(x + 180.0) < 1e-12, 180.0, x)
    return x + 0.0
