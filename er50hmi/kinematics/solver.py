"""Closed-form forward and inverse kinematics of the ER50 arm (scalar, fast).

Owns the arithmetic on one pose at a time, in radians and millimetres, on
plain floats (no numpy in the hot path: it runs once per motion cycle).
The public, degree-based API lives in :mod:`er50hmi.kinematics.robot`.

Geometry (standard DH, see SPEC section 1): joint 1 is a vertical axis with
an offset a1 and height d1; joints 2 and 3 are parallel; the wrist is
spherical, its centre sits d4 along z3 from frame 3 and the flange d6 along
the flange z axis beyond it. The wrist centre therefore lies in the vertical
plane of joint 1, and the arm problem is a planar two-link problem with the
second link ``L3 = hypot(a3, d4)`` bent by ``phi = atan2(-d4, a3)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from er50hmi.kinematics.robotfile import RobotModel

TWO_PI = 2.0 * math.pi
# |sin(theta5)| below this: the wrist is treated as exactly singular and
# only theta4 - theta6 (or theta4 + theta6) is defined.
WRIST_SINGULAR_EPS = 1e-10
# At the stretched (or folded) elbow cos(beta) comes out up to ~2e-15 beyond
# +-1 by rounding; that much (about 5e-10 mm of reach) is the boundary itself.
ARM_REACH_EPS = 1e-12


@dataclass(frozen=True)
class Geometry:
    d1: float
    a1: float
    a2: float
    a3: float
    d4: float
    d6: float
    l3: float
    phi: float
    offsets: tuple[float, ...]  # theta offsets, rad
    dh: tuple[tuple[float, float, float, float], ...]  # (d, a, cos alpha, sin alpha)

    @classmethod
    def from_model(cls, model: RobotModel) -> Geometry:
        r = model.dh
        a3, d4 = r[2].a_mm, r[3].d_mm
        dh = []
        for row in r:
            al = math.radians(row.alpha_deg)
            ca, sa = math.cos(al), math.sin(al)
            # Exact zeros for the right angles so FK has no 6e-17 noise.
            ca = 0.0 if abs(ca) < 1e-15 else ca
            sa = 0.0 if abs(sa) < 1e-15 else sa
            dh.append((row.d_mm, row.a_mm, ca, sa))
        return cls(
            d1=r[0].d_mm, a1=r[0].a_mm, a2=r[1].a_mm, a3=a3, d4=d4, d6=r[5].d_mm,
            l3=math.hypot(a3, d4), phi=math.atan2(-d4, a3),
            offsets=tuple(math.radians(row.theta_offset_deg) for row in r),
            dh=tuple(dh),
        )


Mat = list[list[float]]  # 3x4: rotation columns then position


def fk_theta(g: Geometry, theta: tuple[float, ...] | list[float]) -> Mat:
    """Flange pose (3x4 row lists, mm) from DH angles theta (rad).

    A generic DH chain, unrolled: for each joint the new x and y/z axes are
    combinations of the previous frame's axes, which avoids full 4x4 products.
    """
    # Frame axes as columns x, y, z and origin p, kept as scalars.
    xx, xy, xz = 1.0, 0.0, 0.0
    yx, yy, yz = 0.0, 1.0, 0.0
    zx, zy, zz = 0.0, 0.0, 1.0
    px = py = pz = 0.0
    cos, sin = math.cos, math.sin
    for (d, a, ca, sa), t in zip(g.dh, theta, strict=True):
        c, s = cos(t), sin(t)
        # Rot(z, t) then Trans(z, d): origin moves d along the old z.
        px += d * zx
        py += d * zy
        pz += d * zz
        ux, uy, uz = c * xx + s * yx, c * xy + s * yy, c * xz + s * yz      # new x
        vx, vy, vz = -s * xx + c * yx, -s * xy + c * yy, -s * xz + c * yz   # rotated y
        px += a * ux
        py += a * uy
        pz += a * uz
        # Rot(x, alpha): y' = ca*v + sa*z, z' = -sa*v + ca*z
        nyx, nyy, nyz = ca * vx + sa * zx, ca * vy + sa * zy, ca * vz + sa * zz
        zx, zy, zz = -sa * vx + ca * zx, -sa * vy + ca * zy, -sa * vz + ca * zz
        xx, xy, xz = ux, uy, uz
        yx, yy, yz = nyx, nyy, nyz
    return [[xx, yx, zx, px], [xy, yy, zy, py], [xz, yz, zz, pz]]


def joint_frames(g: Geometry, theta: list[float]) -> list[tuple[tuple[float, float, float],
                                                            tuple[float, float, float]]]:
    """(z axis, origin) of frames 0..6, for the Jacobian."""
    xx, xy, xz = 1.0, 0.0, 0.0
    yx, yy, yz = 0.0, 1.0, 0.0
    zx, zy, zz = 0.0, 0.0, 1.0
    px = py = pz = 0.0
    out = [((zx, zy, zz), (px, py, pz))]
    for (d, a, ca, sa), t in zip(g.dh, theta, strict=True):
        c, s = math.cos(t), math.sin(t)
        px += d * zx
        py += d * zy
        pz += d * zz
        ux, uy, uz = c * xx + s * yx, c * xy + s * yy, c * xz + s * yz
        vx, vy, vz = -s * xx + c * yx, -s * xy + c * yy, -s * xz + c * yz
        px += a * ux
        py += a * uy
        pz += a * uz
        nyx, nyy, nyz = ca * vx + sa * zx, ca * vy + sa * zy, ca * vz + sa * zz
        zx, zy, zz = -sa * vx + ca * zx, -sa * vy + ca * zy, -sa * vz + ca * zz
        xx, xy, xz = ux, uy, uz
        yx, yy, yz = nyx, nyy, nyz
        out.append(((zx, zy, zz), (px, py, pz)))
    return out


class ArmBranch(NamedTuple):
    """One solution of the position sub-problem (joints 1-3)."""

    t1: float
    t2: float
    t3: float
    front: bool
    elbow_up: bool


def wrist_centre(g: Geometry, m: Mat) -> tuple[float, float, float]:
    return (m[0][3] - g.d6 * m[0][2], m[1][3] - g.d6 * m[1][2], m[2][3] - g.d6 * m[2][2])


def arm_branches(g: Geometry, wx: float, wy: float, wz: float) -> tuple[list[ArmBranch], float]:
    """All (theta1, theta2, theta3) placing the wrist centre at w.

    Returns the branches and, when there are none, how far (mm) the wrist
    centre lies outside the reachable annulus of the nearest shoulder branch.
    """
    rho = math.hypot(wx, wy)
    t1f = math.atan2(wy, wx) if rho > 1e-12 else 0.0
    y1 = wz - g.d1
    a2, l3 = g.a2, g.l3
    out: list[ArmBranch] = []
    miss = math.inf
    for front in (True, False):
        t1 = t1f if front else (t1f + math.pi if t1f <= 0.0 else t1f - math.pi)
        x1 = (rho if front else -rho) - g.a1
        rr2 = x1 * x1 + y1 * y1
        cb = (rr2 - a2 * a2 - l3 * l3) / (2.0 * a2 * l3)
        if cb > 1.0 + ARM_REACH_EPS or cb < -1.0 - ARM_REACH_EPS:
            rr = math.sqrt(rr2)
            miss = min(miss, rr - (a2 + l3) if cb > 1.0 else abs(a2 - l3) - rr)
            continue
        beta0 = math.acos(min(1.0, max(-1.0, cb)))
        base = math.atan2(y1, x1)
        for up in (True, False):
            beta = -beta0 if up else beta0
            t2 = base - math.atan2(l3 * math.sin(beta), a2 + l3 * math.cos(beta))
            out.append(ArmBranch(t1, t2, beta - g.phi, front, up))
    return out, (0.0 if out else miss)


def r36(t1: float, t23: float, m: Mat) -> tuple[float, ...]:
    """Entries (00, 10, 02, 12, 22, 20, 21) of R36 = R03^T R for the ER50 axes."""
    c1, s1 = math.cos(t1), math.sin(t1)
    c23, s23 = math.cos(t23), math.sin(t23)
    # Columns of R03 (alpha1 = alpha3 = 90 deg, alpha2 = 0).
    ax, ay, az = c1 * c23, s1 * c23, s23
    bx, by = s1, -c1
    cx, cy, cz = c1 * s23, s1 * s23, -c23
    r00 = ax * m[0][0] + ay * m[1][0] + az * m[2][0]
    r10 = bx * m[0][0] + by * m[1][0]
    r02 = ax * m[0][2] + ay * m[1][2] + az * m[2][2]
    r12 = bx * m[0][2] + by * m[1][2]
    r22 = cx * m[0][2] + cy * m[1][2] + cz * m[2][2]
    r20 = cx * m[0][0] + cy * m[1][0] + cz * m[2][0]
    r21 = cx * m[0][1] + cy * m[1][1] + cz * m[2][1]
    return r00, r10, r02, r12, r22, r20, r21


def wrist_solutions(r: tuple[float, ...], t4_hint: float) -> list[tuple[float, float, float, bool]]:
    """(theta4, theta5, theta6, singular) for R36 = Rz4·Rx90·Rz5·Rx90·Rz6.

    R36[:,2] = (c4 s5, s4 s5, -c5) and R36[2,:2] = (s5 c6, -s5 s6). At the
    singular wrist (s5 = 0) theta4 is held at ``t4_hint`` and theta6 carries
    the rest, so no NaN appears and the wrist does not spin.
    """
    r00, r10, r02, r12, r22, r20, _r21 = r
    s5 = math.hypot(r02, r12)
    if s5 < WRIST_SINGULAR_EPS:
        if r22 < 0.0:  # theta5 = 0: R36 = Rz(theta4 - theta6)·diag(1,-1,-1)
            t5 = 0.0
            t6 = t4_hint - math.atan2(r10, r00)
        else:  # theta5 = pi: only theta4 + theta6 is defined
            t5 = math.pi
            t6 = math.atan2(-r10, -r00) - t4_hint
        return [(t4_hint, t5, t6, True)]
    t5 = math.atan2(s5, -r22)
    # theta6 from entries of order 1, consistent with the theta4 chosen here:
    # R36[2,:2] alone is ~s5 and loses accuracy near the singular wrist.
    c4, s4 = r02 / s5, r12 / s5
    sn6 = s4 * r00 - c4 * r10
    cs6 = s5 * r20 - r22 * (c4 * r00 + s4 * r10)
    return [
        (math.atan2(r12, r02), t5, math.atan2(sn6, cs6), False),
        (math.atan2(-r12, -r02), -t5, math.atan2(-sn6, -cs6), False),
    ]
