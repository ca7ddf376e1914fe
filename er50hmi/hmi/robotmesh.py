"""The robot's body for the 3D view, built from the robot file's DH model (no Qt).

Owns the joint frames of a joint vector (base, then the frame of every DH row:
the frame that moves with link i) and the triangle meshes of a recognisable
six-axis arm: pedestal, turret, lower arm, elbow housing, forearm with the
wrist yoke, wrist, flange. Each part is placed in world coordinates at the zero
joint vector, where its end points are the DH frame origins and its directions
the joint axes, and stored in the coordinates of the link that carries it; the
3D view then gives each part the link's frame as its transform, so the body
follows the forward kinematics exactly (frame 6 is the flange:
``joint_frames(robot, q)[6] == robot.forward(q)``). Sizes scale with the arm's
length, so another robot file still gets a body of sensible proportions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from er50hmi.kinematics.frames import invert

Color = tuple[float, float, float, float]

ORANGE: Color = (0.96, 0.55, 0.12, 1.0)
DARK: Color = (0.30, 0.32, 0.35, 1.0)
STEEL: Color = (0.72, 0.74, 0.77, 1.0)
BLACKISH: Color = (0.20, 0.21, 0.23, 1.0)
TOOL: Color = (0.35, 0.70, 0.95, 1.0)

# The ER50's arm length (a2 + d4), mm: the scale the body's sizes are given at.
_REFERENCE_REACH_MM = 1917.0


@dataclass(frozen=True)
class Part:
    """One mesh of the body, in the coordinates of the link frame that carries it."""

    name: str
    link: int                # 0 = the fixed base, i = moves with the frame of DH row i
    vertexes: np.ndarray     # (V, 3) float32
    faces: np.ndarray        # (F, 3) uint32
    color: Color


def joint_frames(robot: Any, q_deg: Sequence[float]) -> np.ndarray:
    """(7, 4, 4): the base frame (identity), then the frame after each joint, mm.

    The same DH products as :meth:`Robot.forward_batch`, keeping every
    intermediate frame (the view draws a link on each)."""
    g = robot.geometry
    theta = np.radians(np.asarray(q_deg, dtype=float)) + np.asarray(g.offsets)
    out = np.empty((len(g.dh) + 1, 4, 4))
    t = np.eye(4)
    out[0] = t
    a_i = np.eye(4)
    for i, ((d, a, ca, sa), th) in enumerate(zip(g.dh, theta, strict=True)):
        c, s = math.cos(th), math.sin(th)
        a_i[0] = (c, -ca * s, sa * s, a * c)
        a_i[1] = (s, ca * c, -sa * c, a * s)
        a_i[2] = (0.0, sa, ca, d)
        t = t @ a_i
        out[i + 1] = t
    return out


# ---- primitives (world coordinates) --------------------------------------------------
def _basis(axis: np.ndarray, hint: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to ``axis`` (the first as close to ``hint`` as
    possible)."""
    w = axis / np.linalg.norm(axis)
    h = np.asarray(hint, dtype=float) if hint is not None else np.array([0.0, 0.0, 1.0])
    h = h - w * float(h @ w)
    if np.linalg.norm(h) < 1e-6:
        h = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        h = h - w * float(h @ w)
    u = h / np.linalg.norm(h)
    return u, np.cross(w, u)


def cylinder(p0: Sequence[float], p1: Sequence[float], radius: float, sides: int = 28
             ) -> tuple[np.ndarray, np.ndarray]:
    """A closed cylinder from ``p0`` to ``p1``; caps have their own vertices so
    smooth shading keeps the rims sharp."""
    a, b = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    u, v = _basis(b - a)
    ang = np.linspace(0.0, 2.0 * math.pi, sides, endpoint=False)
    ring = radius * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v)
    side0, side1 = a + ring, b + ring
    verts = np.concatenate([side0, side1, side0, side1, [a], [b]])
    n = sides
    k = np.arange(n)
    k1 = (k + 1) % n
    faces = [np.stack([k, k1, n + k], 1), np.stack([k1, n + k1, n + k], 1),
             np.stack([np.full(n, 4 * n), 2 * n + k1, 2 * n + k], 1),
             np.stack([np.full(n, 4 * n + 1), 3 * n + k, 3 * n + k1], 1)]
    return verts, np.concatenate(faces)


def box(p0: Sequence[float], p1: Sequence[float], width: float, height: float,
        up: Sequence[float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A box along ``p0 -> p1`` of ``height`` along ``up`` and ``width`` across; every
    face has its own four vertices (flat shading)."""
    a, b = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    hu, wv = _basis(b - a, None if up is None else np.asarray(up, dtype=float))
    hu, wv = hu * height / 2.0, wv * width / 2.0
    c = np.array([a - hu - wv, a + hu - wv, a + hu + wv, a - hu + wv,
                  b - hu - wv, b + hu - wv, b + hu + wv, b - hu + wv])
    quads = ((0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6),
             (3, 0, 4, 7))
    verts = np.concatenate([c[list(q)] for q in quads])
    faces = np.concatenate([np.array([[i, i + 1, i + 2], [i, i + 2, i + 3]])
                            for i in range(0, 24, 4)])
    return verts, faces


# ---- the body --------------------------------------------------------------------------
def body_parts(robot: Any) -> list[Part]:
    """The meshes of the arm, each in its link's frame (see the module docstring)."""
    g = robot.geometry
    home = joint_frames(robot, [0.0] * len(g.dh))
    o = [home[k][:3, 3] for k in range(len(home))]
    z = [home[k][:3, 2] for k in range(len(home))]
    x = [home[k][:3, 0] for k in range(len(home))]
    d1, a2, d4, d6 = g.d1, g.a2, g.d4, g.d6
    s = max(0.3, (abs(a2) + abs(d4)) / _REFERENCE_REACH_MM)
    world: list[tuple[str, int, tuple[np.ndarray, np.ndarray], Color]] = []

    def add(name: str, link: int, mesh: tuple[np.ndarray, np.ndarray], color: Color) -> None:
        world.append((name, link, mesh, color))

    # Base: floor plate and pedestal up to the turret, around the J1 axis.
    h_ped = 0.30 * d1
    add("base plate", 0, box((0, 0, 0), (0, 0, 30 * s), 820 * s, 820 * s, (1, 0, 0)), DARK)
    add("pedestal", 0, cylinder((0, 0, 0), (0, 0, h_ped), 330 * s), DARK)
    # Turret (J1): a drum, the shoulder housing out to the J2 axis, the J2 joint.
    add("turret", 1, cylinder((0, 0, h_ped), (0, 0, 0.62 * d1), 290 * s), ORANGE)
    shoulder_from = np.array([0.0, 0.0, 0.62 * d1]) - 0.08 * (o[1] - np.array([0, 0, o[1][2]]))
    add("shoulder", 1, box(shoulder_from, o[1] + (o[1] - shoulder_from) * 0.05,
                           360 * s, 330 * s, z[1]), ORANGE)
    add("J2 joint", 1, cylinder(o[1] - 240 * s * z[1], o[1] + 240 * s * z[1], 185 * s), DARK)
    # Lower arm (J2) from the J2 axis to the J3 axis.
    lower = o[2] - o[1]
    add("lower arm", 2, box(o[1], o[2], 230 * s, 250 * s, np.cross(z[1], lower)), ORANGE)
    add("J3 joint", 2, cylinder(o[2] - 210 * s * z[2], o[2] + 210 * s * z[2], 160 * s), DARK)
    # Elbow housing (J3): around the J3 axis and the start of the forearm axis.
    off = o[3] - o[2]
    off_n = float(np.linalg.norm(off))
    up3 = off / off_n if off_n > 1e-6 else x[3]
    mid = o[3] - off / 2.0
    add("elbow", 3, box(mid - 0.22 * d4 * z[3], mid + 0.17 * d4 * z[3], 290 * s,
                        off_n + 210 * s, up3), ORANGE)
    # Forearm (J4): the tube, then the yoke either side of the J5 axis.
    wc = o[4]
    tube_end = wc - 0.26 * d4 * z[3]
    add("forearm", 4, cylinder(o[3] + 0.17 * d4 * z[3], tube_end, 112 * s), ORANGE)
    for side in (-1.0, 1.0):
        centre = wc + side * 112 * s * z[4]
        add("yoke", 4, box(centre - 0.27 * d4 * z[3], centre + 70 * s * z[3],
                           36 * s, 210 * s, np.cross(z[3], z[4])), ORANGE)
    # Wrist (J5): the hub on the J5 axis and the neck to the flange.
    add("wrist", 5, cylinder(wc - 92 * s * z[4], wc + 92 * s * z[4], 100 * s), DARK)
    add("neck", 5, cylinder(wc, o[6] - 0.12 * d6 * z[5], 78 * s), STEEL)
    # Flange (J6), with a marker on its +x so J6's turn shows.
    add("flange", 6, cylinder(o[6] - 0.12 * d6 * z[6], o[6], 82 * s), BLACKISH)
    add("flange mark", 6, box(o[6] - 0.06 * d6 * z[6], o[6] - 0.06 * d6 * z[6] + 90 * s * x[6],
                              22 * s, 22 * s, z[6]), (0.9, 0.2, 0.2, 1.0))

    parts = []
    for name, link, (verts, faces), color in world:
        inv = invert(home[link])
        local = verts @ inv[:3, :3].T + inv[:3, 3]
        parts.append(Part(name, link, local.astype(np.float32), faces.astype(np.uint32),
                          color))
    return parts


def tool_mesh(tcp_in_flange: np.ndarray, radius: float = 22.0
              ) -> tuple[np.ndarray, np.ndarray] | None:
    """A rod from the flange to the TCP, in flange coordinates (None for the bare
    flange, where there is nothing to draw)."""
    tip = np.asarray(tcp_in_flange, dtype=float)[:3, 3]
    length = float(np.linalg.norm(tip))
    if length < 1.0:
        return None
    verts, faces = cylinder((0.0, 0.0, 0.0), tip, radius, sides=16)
    return verts.astype(np.float32), faces.astype(np.uint32)


def axes_lines(length: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (6, 3) and colours (6, 4) of an x/y/z triad drawn as three lines."""
    pos = np.array([[0, 0, 0], [length, 0, 0], [0, 0, 0], [0, length, 0], [0, 0, 0],
                    [0, 0, length]], dtype=np.float32)
    col = np.array([[1.0, 0.25, 0.2, 1.0]] * 2 + [[0.2, 0.9, 0.3, 1.0]] * 2
                   + [[0.3, 0.55, 1.0, 1.0]] * 2, dtype=np.float32)
    return pos, col


def bounds(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre and radius of the sphere around ``points`` (N, 3)."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    lo, hi = p.min(axis=0), p.max(axis=0)
    centre = (lo + hi) / 2.0
    return centre, float(max(np.linalg.norm(p - centre, axis=1).max(), 1.0))
