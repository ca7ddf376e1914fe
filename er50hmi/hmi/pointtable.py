"""The arithmetic behind the Teach page's point table (no widgets here).

Owns how a table cell edit becomes a program text edit: the columns, parsing
and range-checking a typed value, re-solving the joints by inverse kinematics
near the old ones when a pose value changes and recomputing the pose by forward
kinematics when a joint changes, the configuration flags of a joint vector, the
tool matrix of a point's tool, and the program lines built from points. Every
refusal raises :class:`~er50hmi.program.teach.TeachError` with the reason and
leaves the text alone; every text edit goes through :mod:`er50hmi.program.teach`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from er50hmi.kinematics import Robot
from er50hmi.kinematics.orientation import pose_to_matrix
from er50hmi.motion.commands import POSITION_MAX_MM
from er50hmi.program import teach
from er50hmi.program.teach import TeachError, TeachPoint

AXES = ("x", "y", "z", "a", "b", "c")
JOINTS = ("J1", "J2", "J3", "J4", "J5", "J6")
COLUMNS = ("name", *AXES, *JOINTS, "tool", "config")
NAME_COL = 0
POSE_COLS = range(1, 7)
JOINT_COLS = range(7, 13)
TOOL_COL = 13
CONFIG_COL = 14
# The program language's limits for a pose (docs/language.md, 3b).
ANGLE_LIMIT_DEG = 360.0
# Two joint vectors closer than this (every joint, deg) are the same solution.
_SAME_Q_DEG = 1e-4

FramePoses = Iterable[tuple[str, str, Sequence[float]]]


def tool_matrix(robot: Robot, name: str | None, frame_poses: FramePoses = (),
                extra: Mapping[str, Sequence[float]] | None = None) -> np.ndarray | None:
    """flange -> TCP of tool ``name`` (None: the robot file's tool): from the controller's
    tool table first, then ``extra`` (the cell folder's); None when unknown."""
    if name is None or name == robot.model.tool_name:
        return robot.default_tool
    for kind, n, pose in frame_poses:
        if kind == "tool" and n == name:
            return pose_to_matrix(tuple(pose), robot.convention)
    if extra and name in extra:
        return pose_to_matrix(tuple(extra[name]), robot.convention)
    return None


def config_flags(robot: Robot, q: Sequence[float]) -> tuple[str, str, str] | None:
    """(arm, elbow, wrist) of the joint vector ``q`` as the kinematics names them."""
    sols = robot.inverse_all(robot.forward(q))
    best, best_d = None, math.inf
    for s in sols:
        d = max(abs(a - b) for a, b in zip(s.q, q, strict=True))
        if d < best_d:
            best, best_d = s, d
    if best is None:
        return None
    if best_d > 1e-3:
        # Only the J4/J6 aliases differ (a full turn): the branch is still the same.
        best_arm = min(sols, key=lambda s: sum(abs(a - b) for a, b in zip(s.q[:3], q[:3],
                                                                          strict=True)))
        return (best_arm.arm, best_arm.elbow, "noflip" if q[4] >= 0.0 else "flip")
    return best.config


def parse_value(text: str, what: str) -> float:
    """A typed number; refused when it is not a finite number."""
    s = text.strip()
    try:
        v = float(s)
    except ValueError:
        raise TeachError(f"{what}: '{s}' is not a number") from None
    if not math.isfinite(v):
        raise TeachError(f"{what}: '{s}' is not a finite number")
    return v


def check_pose(pose: Sequence[float], name: str) -> None:
    for axis, v in zip(AXES, pose, strict=True):
        if not math.isfinite(v):
            raise TeachError(f"{name}.{axis}: {v} is not a finite number")
        limit, unit = (POSITION_MAX_MM, "mm") if axis in "xyz" else (ANGLE_LIMIT_DEG, "deg")
        if abs(v) > limit:
            raise TeachError(f"{name}.{axis} = {v:g} {unit} is outside -{limit:g} .. "
                             f"{limit:g} {unit}")


def check_joints(robot: Robot, q: Sequence[float], name: str) -> None:
    for i, v in enumerate(q):
        if not math.isfinite(v):
            raise TeachError(f"{name}.J{i + 1}: {v} is not a finite number")
    viol = robot.violations(q)
    if viol:
        raise TeachError(f"{name}: {viol[0].describe()}")


def solve_joints(robot: Robot, pose: Sequence[float], near: Sequence[float] | None,
                 tool: np.ndarray, name: str) -> tuple[float, ...]:
    """The in-range joints reaching ``pose`` with the least change from ``near``."""
    ik = robot.inverse(pose_to_matrix(tuple(pose), robot.convention), near=near, tool=tool)
    if not ik.ok or ik.q_deg is None:
        raise TeachError(f"{name}: {ik.reason}")
    return tuple(float(v) + 0.0 for v in ik.q_deg)


def _need_tool(robot: Robot, point: TeachPoint, tool: np.ndarray | None) -> np.ndarray:
    if tool is None:
        raise TeachError(f"{point.name}: tool '{point.tool}' is not known in this cell, so "
                         "its pose and joints cannot be related: define the tool on the "
                         "Frames page")
    return tool


def edit_cell(robot: Robot, source: str, point: TeachPoint, col: int, text: str,
              tool: np.ndarray | None) -> tuple[str, str]:
    """The program text after typing ``text`` into column ``col`` of ``point``'s row, and a
    note for the operator ("" or what else changed); raises TeachError, text unchanged."""
    name = point.name
    if col == NAME_COL:
        new = text.strip()
        return teach.rename_point(source, name, new), ""
    if col in POSE_COLS:
        i = col - POSE_COLS.start
        pose = list(point.pose)
        pose[i] = parse_value(text, f"{name}.{AXES[i]}")
        check_pose(pose, name)
        t = _need_tool(robot, point, tool)
        near = point.joints if point.joints is not None else robot.model.home_deg
        q = solve_joints(robot, pose, near, t, name)
        if point.joints is None:   # a pose-only point stays one: it is reachable
            return teach.update_point(source, name, pose=pose), ""
        note = ""
        old_cfg, new_cfg = config_flags(robot, point.joints), config_flags(robot, q)
        if old_cfg != new_cfg and new_cfg is not None:
            note = f"{name}: the configuration changed to {' '.join(new_cfg)}"
        return teach.update_point(source, name, pose=pose, joints=q), note
    if col in JOINT_COLS:
        j = col - JOINT_COLS.start
        t = _need_tool(robot, point, tool)
        value = parse_value(text, f"{name}.J{j + 1}")
        q = list(point.joints) if point.joints is not None else list(
            solve_joints(robot, point.pose, robot.model.home_deg, t, name))
        q[j] = value
        check_joints(robot, q, name)
        pose = robot.forward_pose(q, t)
        check_pose(pose, name)
        return teach.update_point(source, name, pose=pose, joints=q), ""
    raise TeachError(f"column {COLUMNS[col] if 0 <= col < len(COLUMNS) else col} cannot be "
                     "edited: record the point again with the right tool")


def target_joints(robot: Robot, point: TeachPoint, near: Sequence[float],
                  tool: np.ndarray | None) -> tuple[float, ...]:
    """Where a MoveJ to ``point`` goes: its taught joints (pose-only: IK near ``near``)."""
    if point.joints is not None:
        check_joints(robot, point.joints, point.name)
        return tuple(point.joints)
    return solve_joints(robot, point.pose, near, _need_tool(robot, point, tool), point.name)


def motion_lines(kind: str, names: Sequence[str], speed: float) -> str:
    """Program lines for ``kind`` (MoveJ / MoveL / MoveC) through ``names`` at ``speed``
    (% for MoveJ, mm/s otherwise); raises TeachError when the points do not fit."""
    if not names:
        raise TeachError("select one or more points first")
    if not (math.isfinite(speed) and speed > 0.0):
        raise TeachError(f"the speed must be above 0, got {speed:g}")
    v = f"{speed:g}"
    if kind == "MoveJ":
        return "\n".join(f"MoveJ {n}, {v};" for n in names)
    if kind == "MoveL":
        if len(names) == 2:
            return f"MoveL [{names[0]}, {names[1]}], {v};"
        return "\n".join(f"MoveL {n}, {v};" for n in names)
    if kind == "MoveC":
        if len(names) == 2:
            return f"MoveC {names[0]}, {names[1]}, {v};"
        if len(names) == 3:
            return f"MoveC [{names[0]}, {names[1]}, {names[2]}], {v};"
        raise TeachError(f"MoveC needs 2 points (via, end) or 3 (start, via, end); "
                         f"{len(names)} selected")
    raise TeachError(f"unknown motion {kind!r}")


def status_key(s: Any) -> tuple[Any, ...]:
    """The fields of a Status that the Teach and Frames pages' guards read: their controls
    are re-evaluated only when one of these changes, not on every 60 Hz snapshot."""
    return (s.powered, s.estop_latched, s.stop_held, s.paused, s.mode, s.group_state,
            s.moving, bool(s.queued), s.active_command, bool(s.error), s.tool, s.frame,
            s.tools, s.frames, s.frame_poses, s.braking, s.controller_lost,
            s.controller_not_responding)
