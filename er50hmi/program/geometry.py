"""Small pose geometry the compiler needs: distances between poses and arc shape.

Owns the comparison of two poses (position in mm, orientation as the angle of
the relative rotation in degrees, which is independent of the Euler
convention and of the gimbal-lock readout), the degenerate-arc test and the
point at a fraction of a line or arc, used to say *where* along a path a
problem lies. Plain floats: it runs once per statement of large programs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

Vec = tuple[float, float, float]
Rows = Sequence[Sequence[float]]  # 3x4 (or 4x4) transform rows


def position(rows: Rows) -> Vec:
    return (rows[0][3], rows[1][3], rows[2][3])


def distance(a: Sequence[float], b: Sequence[float]) -> float:
    return math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2)


def rotation_angle_deg(a: Rows, b: Rows) -> float:
    """Angle of the rotation taking frame ``a`` to frame ``b``."""
    tr = sum(a[i][j] * b[i][j] for i in range(3) for j in range(3))
    c = max(-1.0, min(1.0, (tr - 1.0) / 2.0))
    if c > 0.999999:
        # acos loses precision near 1; the norm of the skew part does not.
        sx = sum((a[k][1] * b[k][2] - a[k][2] * b[k][1]) for k in range(3))
        sy = sum((a[k][2] * b[k][0] - a[k][0] * b[k][2]) for k in range(3))
        sz = sum((a[k][0] * b[k][1] - a[k][1] * b[k][0]) for k in range(3))
        return math.degrees(math.asin(min(1.0, 0.5 * math.sqrt(sx * sx + sy * sy + sz * sz))))
    return math.degrees(math.acos(c))


def pose_gap(a: Rows, b: Rows) -> tuple[float, float]:
    """(position mm, orientation deg) between two transforms."""
    return distance(position(a), position(b)), rotation_angle_deg(a, b)


def _sub(a: Sequence[float], b: Sequence[float]) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _cross(a: Sequence[float], b: Sequence[float]) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a: Sequence[float], b: Sequence[float]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _norm(a: Sequence[float]) -> float:
    return math.sqrt(_dot(a, a))


def arc_degeneracy(p0: Sequence[float], pv: Sequence[float], p1: Sequence[float],
                   names: tuple[str, str, str], tol_mm: float) -> str | None:
    """Why three positions do not define an arc (coincident or collinear), or None."""
    pairs = ((p0, pv, names[0], names[1]), (pv, p1, names[1], names[2]),
             (p0, p1, names[0], names[2]))
    for a, b, na, nb in pairs:
        d = distance(a, b)
        if d < tol_mm:
            return f"{na} and {nb} coincide ({d:.3f} mm apart)"
    chord = _sub(p1, p0)
    off = _norm(_cross(_sub(pv, p0), chord)) / _norm(chord)
    if off < tol_mm:
        return (f"{names[0]}, {names[1]} and {names[2]} are collinear ({names[1]} is "
                f"{off:.3f} mm from the line {names[0]}-{names[2]})")
    return None


def line_point(p0: Sequence[float], p1: Sequence[float], f: float) -> Vec:
    return (p0[0] + f * (p1[0] - p0[0]), p0[1] + f * (p1[1] - p0[1]),
            p0[2] + f * (p1[2] - p0[2]))


def arc_point(p0: Sequence[float], pv: Sequence[float], p1: Sequence[float], f: float) -> Vec:
    """The point at fraction ``f`` of the arc length from p0 through pv to p1."""
    ab, ac = _sub(pv, p0), _sub(p1, p0)
    n = _cross(ab, ac)
    nn = _dot(n, n)
    if nn == 0.0:
        return line_point(p0, p1, f)
    t1 = _cross(n, ab)
    t2 = _cross(ac, n)
    k1, k2 = _dot(ac, ac) / (2.0 * nn), _dot(ab, ab) / (2.0 * nn)
    centre = tuple(p0[i] + t1[i] * k1 + t2[i] * k2 for i in range(3))
    r0 = _sub(p0, centre)
    radius = _norm(r0)
    e1 = tuple(v / radius for v in r0)
    nh = tuple(v / math.sqrt(nn) for v in n)
    e2 = _cross(nh, e1)
    r1 = _sub(p1, centre)
    sweep = math.atan2(_dot(r1, e2), _dot(r1, e1)) % (2.0 * math.pi)
    ang = f * sweep
    return tuple(centre[i] + radius * (math.cos(ang) * e1[i] + math.sin(ang) * e2[i])
                 for i in range(3))  # type: ignore[return-value]
