"""``er50hmi frames ...``: the tool and user frames of the cell folder from the command line.

Owns what the ``frames`` command does with its parsed arguments (the grammar
is in :mod:`er50hmi.cli`): ``list``, ``set``, ``delete``, ``select``,
``calibrate-tool`` and ``calibrate-user``, every change through
:class:`er50hmi.cellfolder.CellFolder` (locked, atomic, the last good file
kept as ``frames.toml.bak``).

Calibration takes joints (the command line has no robot to read): the flange
poses are the forward kinematics of the robot file without a tool; the points
of ``calibrate-user --joints-*`` are the TCP of the cell folder's active tool.
A refused calibration (too few or too similar poses, a tip that moved,
collinear points) prints the reason, saves nothing and exits with 1. Bad values
(names, an unknown frame) exit with 1 and one line; a missing option with 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import TextIO

import numpy as np

from er50hmi.cellfolder import CellFolder, CellFolderError, LoadedFrames, SaveResult, name_problem
from er50hmi.kinematics import Robot
from er50hmi.kinematics.calibration import (
    MIN_TCP_POSES,
    calibrate_tcp,
    calibrate_user_frame,
    tool_pose_from_tcp,
)
from er50hmi.kinematics.orientation import pose_to_matrix

EXIT_REFUSED = 1
EXIT_USAGE = 2
_PROG = "er50hmi frames"


class _Refused(Exception):
    """A refusal with its one line; ``code`` is the exit code."""

    def __init__(self, message: str, code: int = EXIT_REFUSED) -> None:
        super().__init__(message)
        self.code = code


def _fmt(values: Sequence[float], digits: int = 3) -> str:
    return " ".join(f"{round(float(v), digits) + 0.0:.{digits}f}" for v in values)


def _warn(problems: Sequence[str]) -> None:
    for p in problems:
        print(f"{_PROG}: warning: {p}", file=sys.stderr)


def frames_main(args: argparse.Namespace, robot: Robot, out: TextIO | None = None) -> int:
    """Run ``frames list|set|delete|select|calibrate-tool|calibrate-user``; the exit code."""
    stream = out if out is not None else sys.stdout
    folder = CellFolder(getattr(args, "cell_dir", None))
    cmd = args.frames_command
    try:
        if cmd == "list":
            return _list(folder, robot, stream)
        if cmd == "set":
            kind, pose = ("tool", args.tool_pose) if args.tool_pose is not None else \
                ("user", args.user_pose)
            _check_name(args.name)
            before = folder.load_frames(robot).table.get(kind, args.name)
            res = folder.define_frame(robot, kind, args.name, pose)
            _said(res, stream, f"{'replaced' if before else 'defined'} {_noun(kind)} "
                               f"{args.name} = {_fmt(pose)} in {res.path}")
        elif cmd == "delete":
            kind = "tool" if args.tool else "user"
            before = folder.load_frames(robot).table
            res = folder.delete_frame(robot, kind, args.name)
            note = f"deleted {_noun(kind)} {args.name} from {res.path}"
            if kind == "tool" and before.active_tool == args.name:
                note += (f"; it was the active tool: the robot file's tool "
                         f"{robot.model.tool_name} is active now")
            if kind == "user" and before.active_frame == args.name:
                note += "; it was the active frame: the base frame is active now"
            _said(res, stream, note)
        elif cmd == "select":
            if args.select_tool is None and args.select_frame is None:
                raise _Refused("select needs --tool NAME or --frame NAME (or both)", EXIT_USAGE)
            res = folder.select(robot, tool=args.select_tool, frame=args.select_frame)
            _said(res, stream, f"active: tool {res.table.active_tool or robot.model.tool_name}"
                               f", frame {res.table.active_frame or 'base'} (saved in "
                               f"{res.path})")
        elif cmd == "calibrate-tool":
            return _calibrate_tool(folder, robot, args, stream)
        elif cmd == "calibrate-user":
            return _calibrate_user(folder, robot, args, stream)
    except _Refused as exc:
        print(f"{_PROG} {cmd}: {exc}", file=sys.stderr)
        return exc.code
    except CellFolderError as exc:
        print(f"{_PROG} {cmd}: {exc}", file=sys.stderr)
        return EXIT_REFUSED
    return 0


def _noun(kind: str) -> str:
    return "tool" if kind == "tool" else "user frame"


def _check_name(name: str) -> None:
    why = name_problem(name)
    if why:
        raise _Refused(why)


def _said(res: SaveResult, stream: TextIO, note: str) -> None:
    _warn(res.notes)
    print(note, file=stream)


def _list(folder: CellFolder, robot: Robot, stream: TextIO) -> int:
    loaded = folder.load_frames(robot)
    _warn(loaded.problems)
    table = loaded.table
    robot_tool = robot.model.tool_name
    active_tool = table.active_tool or robot_tool
    active_frame = table.active_frame or "base"
    if table.empty:
        print(f"no frames in {folder.path} (active: the robot file's tool {robot_tool}, "
              f"frame {active_frame})", file=stream)
        return 0
    rows = [("tool", robot_tool, tuple(robot.model.tool_pose), "robot file")]
    rows += [(e.kind, e.name, e.pose, "") for e in (*table.tools, *table.users)]
    width = max(len(name) for _, name, _, _ in rows)
    source = loaded.source if loaded.source is not None else folder.frames_path
    print(f"frames of {source} (x y z mm, a b c deg, {robot.convention}; * active)",
          file=stream)
    print(f"  kind  {'name':<{width}}  {'x':>10} {'y':>10} {'z':>10} {'a':>9} {'b':>9} "
          f"{'c':>9}", file=stream)
    for kind, name, pose, note in rows:
        active = name == (active_tool if kind == "tool" else active_frame)
        cells = " ".join(f"{round(v, 3) + 0.0:>{10 if i < 3 else 9}.3f}"
                         for i, v in enumerate(pose))
        print(f"{'*' if active else ' '} {kind:<4}  {name:<{width}}  {cells}"
              + (f"  ({note})" if note else ""), file=stream)
    if active_frame == "tool":
        print("* active frame: tool (jog along the active tool)", file=stream)
    elif active_frame == "base":
        print("* active frame: base", file=stream)
    return 0


def _joint_problem(robot: Robot, joints: Sequence[float], what: str) -> None:
    viol = robot.violations(joints)
    if viol:
        raise _Refused(f"{what}: {viol[0].describe()}")


def _calibrate_tool(folder: CellFolder, robot: Robot, args: argparse.Namespace,
                    stream: TextIO) -> int:
    name = args.name
    _check_name(name)
    if name == robot.model.tool_name:
        raise _Refused(f"tool {name!r} is the robot file's tool: change it in the robot "
                       "file, not in the cell folder")
    joints: list[list[float]] = args.joints or []
    if len(joints) < MIN_TCP_POSES:
        raise _Refused(f"--joints given {len(joints)} time(s): at least {MIN_TCP_POSES} "
                       "needed (the same tip touched from different orientations)",
                       EXIT_USAGE)
    for i, q in enumerate(joints, 1):
        _joint_problem(robot, q, f"--joints {i} ({_fmt(q, 3)})")
    flanges = [robot.forward(q) for q in joints]
    res = calibrate_tcp(flanges, args.tolerance)
    if res.residuals_mm:
        for i, (q, r) in enumerate(zip(joints, res.residuals_mm, strict=True), 1):
            print(f"  point {i} (joints {_fmt(q, 3)}): residual {r:.3f} mm", file=stream)
    if not res.ok or res.tcp_offset_mm is None:
        raise _Refused(f"refused: {res.reason}; nothing was saved")
    loaded = folder.load_frames(robot)
    existing = loaded.table.get("tool", name)
    rotation = None
    if existing is not None:
        rotation = pose_to_matrix(existing.pose, robot.convention)[:3, :3]
    pose = tool_pose_from_tcp(res.tcp_offset_mm, robot.convention, rotation)
    print(f"TCP of {name} in the flange frame: x y z = {_fmt(res.tcp_offset_mm)} mm "
          f"(tip at {_fmt(res.tip_base_mm or ())} mm in the base frame; largest residual "
          f"{res.max_residual_mm:.3f} mm, rms {res.rms_residual_mm:.3f} mm)", file=stream)
    saved = folder.define_frame(robot, "tool", name, pose)
    kept = " (orientation of the existing tool kept)" if existing is not None else ""
    _said(saved, stream, f"saved tool {name} = {_fmt(pose)} in {saved.path}{kept}")
    return 0


def _point(robot: Robot, loaded: LoadedFrames, coords: list[float] | None,
           joints: list[float] | None, option: str, joint_option: str) -> list[float]:
    if coords is not None and joints is not None:
        raise _Refused(f"give {option} or {joint_option}, not both", EXIT_USAGE)
    if coords is not None:
        return coords
    if joints is None:
        raise _Refused(f"{option} X Y Z or {joint_option} J1..J6 needed", EXIT_USAGE)
    _joint_problem(robot, joints, f"{joint_option} {_fmt(joints, 3)}")
    return [float(v) for v in robot.forward(joints, _active_tool(robot, loaded))[:3, 3]]


def _active_tool(robot: Robot, loaded: LoadedFrames) -> np.ndarray | None:
    entry = loaded.table.get("tool", loaded.table.active_tool)
    if entry is None:
        return robot.default_tool
    return pose_to_matrix(entry.pose, robot.convention)


def _calibrate_user(folder: CellFolder, robot: Robot, args: argparse.Namespace,
                    stream: TextIO) -> int:
    name = args.name
    _check_name(name)
    loaded = folder.load_frames(robot)
    origin = _point(robot, loaded, args.origin, args.joints_origin, "--origin",
                    "--joints-origin")
    x_point = _point(robot, loaded, args.x_point, args.joints_x, "--x-point", "--joints-x")
    xy_point = _point(robot, loaded, args.xy_point, args.joints_xy, "--xy-point",
                      "--joints-xy")
    if any(j is not None for j in (args.joints_origin, args.joints_x, args.joints_xy)):
        tool = loaded.table.active_tool or robot.model.tool_name
        print(f"points from joints: the TCP of the active tool {tool}", file=stream)
    for label, p in (("origin", origin), ("+x point", x_point), ("xy-plane point", xy_point)):
        print(f"  {label}: {_fmt(p)} mm", file=stream)
    res = calibrate_user_frame(origin, x_point, xy_point, robot.convention)
    if not res.ok or res.pose is None:
        raise _Refused(f"refused: {res.reason}; nothing was saved")
    print(f"user frame {name}: x axis {res.x_length_mm:.1f} mm long, xy-plane point "
          f"{res.xy_distance_mm:.1f} mm off it ({res.xy_angle_deg:.1f} deg)", file=stream)
    saved = folder.define_frame(robot, "user", name, res.pose)
    _said(saved, stream, f"saved user frame {name} = {_fmt(res.pose)} in {saved.path}")
    return 0

