"""Where a compiled program will take the TCP: a polyline for the 3D view's preview.

Owns the geometry of a preview (no Qt): the path of the whole program, or of
one statement, as an ``(N, 3)`` float array of TCP positions in the base frame
(mm). A MoveL is its straight segment, a MoveC its arc (the same
:class:`~er50hmi.motion.path.ArcPath` the planner follows), a MoveJ the forward
kinematics of the synchronised joint-space line the planner runs (every joint
moves in proportion), sampled finely enough to look smooth.

The program is walked in text order, not execution order: a loop is drawn
once. A MoveL or MoveC whose start is not where the previous motion ended is
preceded by the executor's approach MoveJ to its taught start joints, so the
preview shows what the robot will do. A MoveJ's TCP is that of the tool of the
nearest Cartesian statement (the one before it, else the one after it, else the
program's starting tool from ``tools``), since a MoveJ names no tool itself.

Bounded: at most :data:`MAX_POINTS` points for a whole program however many
statements it has (fewer samples per statement on long programs).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from er50hmi.kinematics import Robot
from er50hmi.motion.path import ArcPath, PathError
from er50hmi.program.model import MoveC, MoveJ, MoveL, Program, Step

# Sample spacing along lines and arcs, and of joint moves (largest joint), and caps.
LINE_STEP_MM = 10.0
ARC_STEP_DEG = 2.0
JOINT_STEP_DEG = 1.0
MAX_SEGMENT_POINTS = 200
MAX_POINTS = 50_000
# Joint vectors closer than this (every joint) are the same: no approach is drawn.
SAME_JOINTS_DEG = 0.01

Joints = Sequence[float]
_MOTIONS = (MoveJ, MoveL, MoveC)


def motion_step_at_line(program: Program, line: int) -> int | None:
    """The index of the motion statement on ``line`` (a MoveJ, MoveL or MoveC), or None."""
    for i, step in enumerate(program.steps):
        if step.line == line and isinstance(step, _MOTIONS):
            return i
    return None


def program_path(program: Program, robot: Robot, start_joints: Joints | None = None,
                 tools: Mapping[str, Any] | None = None) -> np.ndarray:
    """The TCP path of every motion of ``program`` in text order, ``(N, 3)`` mm.

    ``start_joints``: where the robot stands before the first motion (its
    travel to the first MoveJ target is included); None starts the path at the
    first motion's start. An empty array ``(0, 3)`` when nothing moves."""
    motions = [i for i, s in enumerate(program.steps) if isinstance(s, _MOTIONS)]
    if not motions:
        return np.zeros((0, 3))
    budget = max(2, min(MAX_SEGMENT_POINTS, MAX_POINTS // (2 * len(motions))))
    parts: list[np.ndarray] = []
    q_prev = None if start_joints is None else tuple(float(v) for v in start_joints)
    tool_of = _movej_tools(program, robot, tools)
    with _BatchedFK(robot) as fk:
        for i in motions:
            parts.extend(_step_parts(program, i, robot, q_prev, tool_of, budget, fk))
            q_prev = _end_joints(program.steps[i])
    return _join([p.points if isinstance(p, _Deferred) else p for p in parts])


def step_path(program: Program, index: int, robot: Robot, start_joints: Joints | None = None,
              tools: Mapping[str, Any] | None = None) -> np.ndarray:
    """The TCP path of the motion statement ``index``, ``(N, 3)`` mm (empty when it is not
    a motion). A MoveJ starts where the previous motion in the text ended, else at
    ``start_joints`` (a MoveJ with neither is drawn as its target point)."""
    if not 0 <= index < len(program.steps) or not isinstance(program.steps[index], _MOTIONS):
        return np.zeros((0, 3))
    q_prev = next((_end_joints(s) for s in reversed(program.steps[:index])
                   if isinstance(s, _MOTIONS)), None)
    if q_prev is None and start_joints is not None:
        q_prev = tuple(float(v) for v in start_joints)
    step = program.steps[index]
    if isinstance(step, MoveL | MoveC):
        q_prev = None  # the statement itself, not the approach
    tool_of = {index: _tool_near(program, index, robot, tools)} if isinstance(step, MoveJ) else {}
    return _join(_step_parts(program, index, robot, q_prev, tool_of, MAX_SEGMENT_POINTS))


# ---- internals ------------------------------------------------------------------------

def _end_joints(step: Step) -> tuple[float, ...]:
    if isinstance(step, MoveJ):
        return tuple(step.q_deg)
    assert isinstance(step, MoveL | MoveC)
    return tuple(step.q_end_deg)


class _Deferred:
    """Joint samples whose FK is computed later, in one batch with the others."""

    __slots__ = ("points", "q", "tool")

    def __init__(self, q: np.ndarray, tool: np.ndarray) -> None:
        self.q, self.tool = q, tool
        self.points = np.zeros((0, 3))


class _BatchedFK:
    """Collects joint samples per tool; on exit one FK batch per tool fills them in."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.pending: dict[int, tuple[np.ndarray, list[_Deferred]]] = {}

    def __call__(self, q: np.ndarray, tool: np.ndarray) -> _Deferred:
        d = _Deferred(q, tool)
        self.pending.setdefault(id(tool), (tool, []))[1].append(d)
        return d

    def __enter__(self) -> _BatchedFK:
        return self

    def __exit__(self, *exc: object) -> None:
        for tool, items in self.pending.values():
            pts = _fk(self.robot, np.concatenate([d.q for d in items]), tool)
            at = 0
            for d in items:
                d.points = pts[at:at + len(d.q)]
                at += len(d.q)


def _now(robot: Robot) -> Any:
    def fk(q: np.ndarray, tool: np.ndarray) -> np.ndarray:
        return _fk(robot, q, tool)
    return fk


def _step_parts(program: Program, i: int, robot: Robot, q_prev: tuple[float, ...] | None,
                tool_of: Mapping[int, np.ndarray], budget: int, fk: Any = None
                ) -> list[Any]:
    fk = fk or _now(robot)
    step = program.steps[i]
    if isinstance(step, MoveJ):
        tool = tool_of[i]
        if q_prev is None:
            return [fk(np.array([step.q_deg], dtype=float), tool)]
        return [fk(_joint_samples(q_prev, step.q_deg, budget), tool)]
    assert isinstance(step, MoveL | MoveC)
    parts: list[Any] = []
    if q_prev is not None and _gap(q_prev, step.q_start_deg) > SAME_JOINTS_DEG:
        parts.append(fk(_joint_samples(q_prev, step.q_start_deg, budget),
                        robot.pose_to_matrix(step.tool_pose)))
    if isinstance(step, MoveL):
        parts.append(_line(step.start, step.end, budget))
    else:
        parts.append(_arc(robot, step, budget))
    return parts


def _gap(a: Sequence[float], b: Sequence[float]) -> float:
    return max(abs(float(x) - float(y)) for x, y in zip(a, b, strict=True))


def _movej_tools(program: Program, robot: Robot, tools: Mapping[str, Any] | None
                 ) -> dict[int, np.ndarray]:
    """The TCP of every MoveJ (see the module text), in two passes over the steps."""
    steps = program.steps
    cart = [i for i, s in enumerate(steps) if isinstance(s, MoveL | MoveC)]
    matrices: dict[Any, np.ndarray] = {}

    def matrix(step: MoveL | MoveC) -> np.ndarray:
        key = tuple(step.tool_pose)
        if key not in matrices:
            matrices[key] = robot.pose_to_matrix(step.tool_pose)
        return matrices[key]

    default = _tool_near(program, -1, robot, tools) if not cart else None
    out: dict[int, np.ndarray] = {}
    prev: int | None = None
    nxt = 0
    for i, step in enumerate(steps):
        if isinstance(step, MoveL | MoveC):
            prev = i
            continue
        if not isinstance(step, MoveJ):
            continue
        if prev is not None:
            out[i] = matrix(steps[prev])   # type: ignore[arg-type]
            continue
        while nxt < len(cart) and cart[nxt] < i:
            nxt += 1
        out[i] = matrix(steps[cart[nxt]]) if nxt < len(cart) else default  # type: ignore
    return out


def _tool_near(program: Program, i: int, robot: Robot, tools: Mapping[str, Any] | None
               ) -> np.ndarray:
    steps = program.steps
    for step in (*reversed(steps[:i]), *steps[i + 1:]):
        if isinstance(step, MoveL | MoveC):
            return robot.pose_to_matrix(step.tool_pose)
    pose = (tools or {}).get(program.tool)
    if pose is None:
        return np.eye(4)
    pose = getattr(pose, "pose", pose)   # a kinematics Frame, or the pose itself
    return robot.pose_to_matrix(tuple(float(v) for v in pose))


def _fk(robot: Robot, q: np.ndarray, tool: np.ndarray) -> np.ndarray:
    return np.asarray(robot.forward_batch(q, tool)[:, :3, 3], dtype=float)


def _joint_samples(q0: Sequence[float], q1: Sequence[float], budget: int) -> np.ndarray:
    """Joint vectors along the synchronised joint line q0 -> q1 (ends included)."""
    a, b = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    n = int(min(budget, max(2, math.ceil(float(np.max(np.abs(b - a))) / JOINT_STEP_DEG) + 1)))
    u = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(a + u * (b - a))


def _line(start: Sequence[float], end: Sequence[float], budget: int) -> np.ndarray:
    p0, p1 = np.asarray(start[:3], dtype=float), np.asarray(end[:3], dtype=float)
    n = int(min(budget, max(2, math.ceil(float(np.linalg.norm(p1 - p0)) / LINE_STEP_MM) + 1)))
    u = np.linspace(0.0, 1.0, n)[:, None]
    return p0 + u * (p1 - p0)


def _arc(robot: Robot, step: MoveC, budget: int) -> np.ndarray:
    try:
        arc = ArcPath(robot.pose_to_matrix(step.start), robot.pose_to_matrix(step.via),
                      robot.pose_to_matrix(step.end))
    except PathError:  # the compiler refuses these; drawn as the chords if one slips by
        return np.array([step.start[:3], step.via[:3], step.end[:3]], dtype=float)
    n = int(min(budget, max(8, math.ceil(math.degrees(arc.sweep) / ARC_STEP_DEG) + 1)))
    return np.array([arc.position(float(u)) for u in np.linspace(0.0, 1.0, n)], dtype=float)


def _join(parts: list[np.ndarray]) -> np.ndarray:
    """One polyline; a point repeated where two parts meet is dropped."""
    out: list[np.ndarray] = []
    last: np.ndarray | None = None
    for p in parts:
        if not len(p):
            continue
        if last is not None and float(np.max(np.abs(p[0] - last))) <= 1e-6:
            p = p[1:]
        if len(p):
            out.append(p)
            last = p[-1]
    return np.concatenate(out).reshape(-1, 3) if out else np.zeros((0, 3))
