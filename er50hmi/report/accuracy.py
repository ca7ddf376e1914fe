"""Accuracy report of a recorded run: reached vs taught points, path deviation, 3D plot.

Owns the counterpart of the published experiment's Table 3: for every taught
point, the distance between the taught position and the position the
simulated drives actually reached (an end point: where the robot settles; a
via point: the actual path's closest approach), and for every MoveL / MoveC
the deviation of the commanded and the actual TCP from the ideal line or
circle. Plots use matplotlib's Agg backend (no Qt, no display).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from er50hmi.kinematics.orientation import pose_to_matrix
from er50hmi.motion.path import ArcPath, CartesianPath, LinePath
from er50hmi.motion.recorder import COLUMNS
from er50hmi.program.model import MoveC, MoveJ, MoveL, Program

# Commanded TCP this close to a point counts as "commanded at the point".
AT_POINT_MM = 1e-4
COL = {name: i for i, name in enumerate(COLUMNS)}
CMD_XYZ = [COL["cmd_x_mm"], COL["cmd_y_mm"], COL["cmd_z_mm"]]
ACT_XYZ = [COL["act_x_mm"], COL["act_y_mm"], COL["act_z_mm"]]


@dataclass(frozen=True)
class PointResult:
    name: str
    role: str  # "end" (settled) | "via" (closest approach)
    taught_mm: tuple[float, float, float]
    reached_mm: tuple[float, float, float]
    error_mm: float


@dataclass(frozen=True)
class PathResult:
    line: int
    kind: str  # "line" | "arc"
    label: str
    length_mm: float
    cmd_max_mm: float
    cmd_rms_mm: float
    act_max_mm: float
    act_rms_mm: float
    samples: int


@dataclass(frozen=True)
class Report:
    file: str
    points: tuple[PointResult, ...]
    paths: tuple[PathResult, ...]
    duration_s: float
    cycles: int


def load_recording(path: str | Path) -> np.ndarray:
    """The rows of a recording CSV as an (N, len(COLUMNS)) array; checks the header."""
    p = Path(path)
    with p.open(encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    if tuple(header) != COLUMNS:
        raise ValueError(f"{p}: not an er50hmi recording (header {header[:3]}...)")
    data = np.loadtxt(p, delimiter=",", skiprows=1, ndmin=2)
    return data


def _path_of(step: MoveL | MoveC) -> CartesianPath:
    if isinstance(step, MoveL):
        return LinePath(pose_to_matrix(step.start), pose_to_matrix(step.end))
    return ArcPath(pose_to_matrix(step.start), pose_to_matrix(step.via),
                   pose_to_matrix(step.end))


def _distances(path: CartesianPath, xyz: np.ndarray) -> np.ndarray:
    if isinstance(path, LinePath):
        p0, d = np.array(path.p0), np.array(path.d)
        if path.length_mm == 0:
            return np.linalg.norm(xyz - p0, axis=1)
        u = np.clip(((xyz - p0) @ d) / (path.length_mm**2), 0.0, 1.0)
        return np.linalg.norm(xyz - (p0 + u[:, None] * d), axis=1)
    assert isinstance(path, ArcPath)
    w = xyz - np.array(path.centre)
    h = w @ np.array(path.normal)
    inplane = np.sqrt(np.maximum(0.0, np.einsum("ij,ij->i", w, w) - h * h))
    return np.hypot(h, inplane - path.radius_mm)


def analyse(program: Program, rows: np.ndarray) -> Report:
    """Compute the point table and the path deviations from recorded rows."""
    line_col = rows[:, COL["line"]]
    cmd = rows[:, CMD_XYZ]
    act = rows[:, ACT_XYZ]
    ends: dict[str, tuple[float, ...]] = {}
    vias: dict[str, tuple[int, tuple[float, ...]]] = {}
    paths: list[PathResult] = []
    for step in program.steps:
        if isinstance(step, MoveJ) and step.target in {p.name for p in program.points}:
            ends[step.target] = program.point(step.target).pose  # type: ignore[union-attr]
        if isinstance(step, MoveL | MoveC):
            if step.end_name:
                ends[step.end_name] = step.end
            if step.start_name:
                ends.setdefault(step.start_name, step.start)
            if isinstance(step, MoveC) and step.via_name:
                vias[step.via_name] = (step.line, step.via)
            mask = line_col == step.line
            if not mask.any():
                continue
            path = _path_of(step)
            dc = _distances(path, cmd[mask])
            da = _distances(path, act[mask])
            label = (f"{type(step).__name__} [{step.start_name or 'start'}, "
                     + (f"{step.via_name or 'via'}, " if isinstance(step, MoveC) else "")
                     + f"{step.end_name or 'end'}]")
            paths.append(PathResult(step.line, path.kind, label, path.length_mm,
                                    float(dc.max()), float(np.sqrt(np.mean(dc**2))),
                                    float(da.max()), float(np.sqrt(np.mean(da**2))),
                                    int(mask.sum())))
    points: list[PointResult] = []
    for name, pose in ends.items():
        target = np.array(pose[:3])
        at = np.linalg.norm(cmd - target, axis=1) < AT_POINT_MM
        if not at.any():
            continue
        # The last cycle of the last stay at the point: the most settled one.
        idx = int(np.flatnonzero(at)[-1])
        reached = act[idx]
        points.append(PointResult(name, "end", tuple(target.tolist()), tuple(reached.tolist()),
                                  float(np.linalg.norm(reached - target))))
    for name, (line, pose) in vias.items():
        if name in ends:
            continue
        target = np.array(pose[:3])
        mask = line_col == line
        if not mask.any():
            continue
        reached, dist = _closest_on_polyline(act[mask], target)
        points.append(PointResult(name, "via", tuple(target.tolist()), tuple(reached.tolist()),
                                  dist))
    order = {p.name: i for i, p in enumerate(program.points)}
    points.sort(key=lambda p: order.get(p.name, 1 << 30))
    t = rows[:, COL["t_s"]]
    return Report(program.file, tuple(points), tuple(paths),
                  float(t[-1] - t[0]) if len(t) else 0.0, len(rows))


def _closest_on_polyline(pts: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, float]:
    """The point of the recorded path (its cycles joined by segments) closest to target."""
    if len(pts) == 1:
        return pts[0], float(np.linalg.norm(pts[0] - target))
    a, b = pts[:-1], pts[1:]
    d = b - a
    dd = np.einsum("ij,ij->i", d, d)
    u = np.clip(np.einsum("ij,ij->i", target - a, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    closest = a + u[:, None] * d
    dist = np.linalg.norm(closest - target, axis=1)
    k = int(np.argmin(dist))
    return closest[k], float(dist[k])


def render_markdown(report: Report, targets_mm: tuple[float, float] = (0.01, 0.001)) -> str:
    """The report as Markdown (the counterpart of the source's Table 3)."""
    reach_target, path_target = targets_mm
    out = [f"# Accuracy report: {report.file}", "",
           f"Recorded {report.cycles} cycles over {report.duration_s:.3f} s of robot time. "
           "Reached positions are the simulated drives' actual positions (FK of the plant's "
           "physical joints): end points where the robot settles, via points at the actual "
           "path's closest approach.", "",
           "## Positioning accuracy", "",
           "| point | role | taught x, y, z (mm) | reached x, y, z (mm) | error (mm) |",
           "|---|---|---|---|---|"]
    for p in report.points:
        out.append(f"| {p.name} | {p.role} | {_xyz(p.taught_mm)} | {_xyz(p.reached_mm)} | "
                   f"{p.error_mm:.6f} |")
    worst = max((p.error_mm for p in report.points), default=math.nan)
    ok = all(p.error_mm <= reach_target for p in report.points)
    out += ["", f"Largest error {worst:.6f} mm (target <= {reach_target} mm): "
            f"{'met' if ok else 'NOT met'}.", "", "## Path deviation", "",
            "| line | motion | length (mm) | commanded max / RMS (mm) | actual max / RMS (mm) |",
            "|---|---|---|---|---|"]
    for pr in report.paths:
        out.append(f"| {pr.line} | {pr.label} | {pr.length_mm:.3f} | "
                   f"{pr.cmd_max_mm:.6f} / {pr.cmd_rms_mm:.6f} | "
                   f"{pr.act_max_mm:.6f} / {pr.act_rms_mm:.6f} |")
    cmd_ok = all(pr.cmd_max_mm <= path_target for pr in report.paths)
    out += ["", f"Commanded path within {path_target} mm of the ideal line / circle: "
            f"{'met' if cmd_ok else 'NOT met'}.", ""]
    return "\n".join(out)


def _xyz(v: tuple[float, float, float]) -> str:
    return ", ".join(f"{x:.4f}" for x in v)


def plot_path(program: Program, rows: np.ndarray, out_png: str | Path,
              title: str = "TCP path") -> None:
    """3D plot of the actual and commanded TCP path with the taught points (PNG)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(8, 7), dpi=110)
    ax = fig.add_subplot(111, projection="3d")
    line_col = rows[:, COL["line"]]
    cart_lines = [st.line for st in program.steps if isinstance(st, MoveL | MoveC)]
    cart = np.isin(line_col, cart_lines)
    other = (line_col != 0) & ~cart
    every = max(1, len(rows) // 8000)
    if other.any():
        joint = rows[other][::every][:, ACT_XYZ]
        ax.plot(joint[:, 0], joint[:, 1], joint[:, 2], color="#bbbbbb", lw=0.8, ls="--",
                label="joint moves (MoveJ, approach)")
    for line_no in cart_lines:
        sel = line_col == line_no
        if not sel.any():
            continue
        cmd = rows[sel][::every][:, CMD_XYZ]
        act = rows[sel][::every][:, ACT_XYZ]
        first = line_no == cart_lines[0]
        ax.plot(cmd[:, 0], cmd[:, 1], cmd[:, 2], color="#999999", lw=3,
                label="commanded TCP" if first else None)
        ax.plot(act[:, 0], act[:, 1], act[:, 2], color="#1f77b4", lw=1.2,
                label="actual TCP (simulated drives)" if first else None)
    for p in program.points:
        ax.scatter(*p.pose[:3], color="#d62728", s=30)
        ax.text(p.pose[0], p.pose[1], p.pose[2], f"  {p.name}", color="#d62728")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.set_title(title)
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(str(out_png))
    plt.close(fig)
