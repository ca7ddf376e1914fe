"""The compiler: syntax tree -> checked, executable :class:`Program` plus diagnostics.

Owns the meaning of every statement form, the argument and unit checks, the
points table with its taught-configuration rules, the reach checks (IK and
joint ranges, via :class:`~er50hmi.kinematics.Robot`), the MoveL/MoveC path
checks (delegated to the motion package's planner, isolated in
:meth:`_Compiler._check_path`) and the control-flow warnings.

Rules (docs/language.md is the manual):

- The program is checked in text order: a statement starts where the
  statement written before it ended. A Jump must bring the robot back to where
  the statements after its label were checked from (when they start with a
  MoveL or MoveC; a MoveJ goes to fixed joints from anywhere).
- Point declarations are global (order-independent). A taught point's joints
  win over its pose; the pose must match their FK to 0.01 mm / 0.01 deg.
- ``Speed`` and ``Tool`` take effect in text order.
- After an error the robot's position is "lost" until the next MoveJ, so one
  mistake does not cascade into a diagnostic on every later line.

Bounded on any input (docs/language.md, "Limits"): a program over
:data:`MAX_PROGRAM_BYTES` is refused before parsing; every number is checked
where it is read (finite, and inside the range its use allows, see the
limits below) before it reaches the kinematics; repeats of one kind of
diagnostic stop after :data:`DIAGNOSTICS_PER_KIND` with one "... and N more";
did-you-mean searches are indexed (:class:`~er50hmi.program.syntax.NameIndex`).

:func:`compile_program` never raises: a bug inside becomes an "internal
compiler error" diagnostic at the statement being compiled, and every other
statement is still checked (the fuzz tests look for these).
"""

from __future__ import annotations

import math
import traceback
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np

from er50hmi.kinematics import Frame, Robot, load_robot
from er50hmi.kinematics.orientation import matrix_to_pose
from er50hmi.motion.commands import DIGITAL_CHANNELS, DWELL_MAX_S, WAIT_INPUT_MAX_S
from er50hmi.motion.path import ArcPath, LinePath, PathError, PathFailure, check_path
from er50hmi.motion.planner import MOVEJ_SPEED_MAX_PERCENT
from er50hmi.program import geometry as geo
from er50hmi.program.diagnostics import DIAGNOSTICS_PER_KIND, Diagnostic, Severity, sort_key
from er50hmi.program.lexer import CANONICAL, STATEMENT_KEYWORDS, shown, split_lines
from er50hmi.program.model import (
    CompileResult,
    Joints,
    Jump,
    MoveC,
    MoveJ,
    MoveL,
    PointDecl,
    Pose,
    Program,
    SetDO,
    Step,
    Wait,
    WaitDI,
)
from er50hmi.program.syntax import (
    Arg,
    BadStatement,
    Command,
    JointsLit,
    Label,
    Lst,
    Name,
    NameIndex,
    Num,
    PointSyntax,
    Span,
    Str,
    Tup,
    parse,
    suggest,
)

DEFAULT_LINEAR_SPEED_MM_S = 5.0
# A taught pose must match the FK of its joints this closely (SPEC: playback
# keeps the taught configuration, the joints win).
POSE_TOL_MM = 0.01
POSE_TOL_DEG = 0.01
# Two joint vectors closer than this (every joint) are the same configuration.
JOINT_TOL_DEG = 0.01

# ---- limits of the language (docs/language.md, "Limits") ------------------------------
# Larger program text is refused before it is parsed (time and memory stay bounded).
MAX_PROGRAM_BYTES = 1_048_576
# |x|, |y|, |z| of a pose: far beyond any arm's reach, small enough that the
# kinematics and the path geometry (squares of distances) stay finite.
POSE_POSITION_LIMIT_MM = 100_000.0
# |a|, |b|, |c| of a pose: one full turn either way.
POSE_ANGLE_LIMIT_DEG = 360.0
# A Wait is the worker's Dwell: the same bound, so what the controller would refuse
# (and a typo like Wait 1e9) fails here, not on the robot.
WAIT_MAX_S = DWELL_MAX_S
# A Jump's repeat count: a whole number from 0 to this.
JUMP_REPEAT_MAX = 1_000_000_000
# A WaitDI timeout: the worker's WaitInput limit (the Dwell limit).
WAITDI_TIMEOUT_MAX_S = WAIT_INPUT_MAX_S
# Statements that neither move the robot nor change where it is.
_IN_PLACE = (Wait, SetDO, WaitDI)

ToolSpec = str | Frame | None


@cache
def _default_robot() -> Robot:
    return load_robot()


def compile_program(source: str, file: str = "<program>", robot: Robot | None = None,
                    tool: ToolSpec = None,
                    tools: Mapping[str, Sequence[float] | Frame] | None = None,
                    start_joints: Sequence[float] | None = None,
                    digital_inputs: int = DIGITAL_CHANNELS,
                    digital_outputs: int = DIGITAL_CHANNELS) -> CompileResult:
    """Compile program text; never raises.

    ``tool``: the active tool at the start (a name from ``tools`` or the robot
    file's tool, or a :class:`Frame`); default the robot file's tool
    ("flange"). ``tools``: extra tool frames (flange -> TCP poses) by name.
    ``start_joints``: the joints the least-change IK of a first pose-form
    MoveJ starts from (default: the robot's home vector). ``digital_inputs`` /
    ``digital_outputs``: how many DI / DO the cell has (WaitDI and SetDO take
    1 to that many; default 16 each).
    """
    too_big = _size_problem(source, file)
    if too_big is not None:
        return CompileResult(False, (too_big,), None)
    compiler: _Compiler | None = None
    try:
        rob = robot if robot is not None else _default_robot()
        compiler = _Compiler(source, file, rob, tool, tools, start_joints,
                             (int(digital_inputs), int(digital_outputs)))
        return compiler.run()
    except Exception as exc:  # outside any statement (the options): keep what was found
        diags = list(compiler.diags) if compiler is not None else []
        diags.append(Diagnostic(file, 1, 1, f"internal compiler error: {_exc_text(exc)}"))
        return CompileResult(False, tuple(sorted(dict.fromkeys(diags), key=sort_key)), None)


def program_size_message(file: str, size: int, exact: bool = True) -> str:
    """Why a program is refused unparsed; ``exact=False``: at least ``size`` bytes."""
    what = f"{size:,} bytes" if exact else f"more than {MAX_PROGRAM_BYTES:,} bytes"
    return (f"{file} is {what}, larger than the limit of {MAX_PROGRAM_BYTES:,} bytes (1 MiB) "
            f"for a program: it was not checked; split it into smaller programs")


def _size_problem(source: str, file: str) -> Diagnostic | None:
    # A character is 1 to 4 bytes of UTF-8: only count bytes when it matters.
    if len(source) * 4 <= MAX_PROGRAM_BYTES:
        return None
    size = len(source) if len(source) > MAX_PROGRAM_BYTES else \
        len(source.encode("utf-8", "surrogatepass"))
    if size <= MAX_PROGRAM_BYTES:
        return None
    return Diagnostic(file, 1, 1, program_size_message(file, size))


def _exc_text(exc: BaseException) -> str:
    where = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    at = f" (at {where.filename.rsplit('/', 1)[-1]}:{where.lineno})" if where else ""
    return f"{type(exc).__name__}: {str(exc)[:200]}{at}"


# ---- helpers -------------------------------------------------------------------------
def _num(v: float, digits: int = 3) -> str:
    s = f"{v:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _fmt(values: Sequence[float], digits: int = 3) -> str:
    return "(" + ", ".join(_num(v, digits) for v in values) + ")"


def _describe(node: Arg) -> str:
    if isinstance(node, Num):
        return f"number {shown(node.text)}"
    if isinstance(node, Name):
        return f"name '{shown(node.text)}'"
    if isinstance(node, Str):
        return f'string "{shown(node.text)}"'
    if isinstance(node, Tup):
        return f"a list of {len(node.items)} values in ( )"
    if isinstance(node, Lst):
        return f"a list of {len(node.items)} points in [ ]"
    return "joints (...)"


def _max_joint_gap(a: Sequence[float], b: Sequence[float]) -> tuple[float, int]:
    gap, joint = 0.0, 0
    for i in range(len(a)):
        d = abs(a[i] - b[i])
        if d > gap:
            gap, joint = d, i + 1
    return gap, joint


@dataclass(frozen=True)
class _Tool:
    name: str
    pose: Pose
    matrix: np.ndarray | None  # None: identity (the flange itself)


@dataclass(frozen=True)
class _Here:
    """Where the robot is at a point of the text, as far as the compiler knows."""

    status: str               # "start" (nothing moved yet) | "known" | "lost" (after an error)
    q: Joints | None = None
    name: str = ""            # a point name or a description, for messages
    line: int = 0             # the statement that left the robot here


_POSE_LIMITS = (*((axis, POSE_POSITION_LIMIT_MM, "mm") for axis in "xyz"),
                *((axis, POSE_ANGLE_LIMIT_DEG, "deg") for axis in "abc"))

_START = _Here("start")
_LOST = _Here("lost")


@dataclass(frozen=True)
class _Target:
    """A resolved Cartesian target: a pose and, for taught points, the joints."""

    pose: Pose
    joints: Joints | None
    name: str
    span: Span


@dataclass(frozen=True)
class _PathOutcome:
    ok: bool
    q_end: Joints | None = None
    kind: PathFailure = PathFailure.OK
    fraction: float = 0.0
    detail: str = ""               # the planner's reason without its location
    construct_error: bool = False  # the path could not be built (or the planner failed)


@dataclass(frozen=True)
class _PendingJump:
    index: int
    label: Name
    repeat: int | None
    here: _Here
    line: int
    col: int


@dataclass(frozen=True)
class _LabelInfo:
    index: int
    span: Span


_KIND_PHRASE: dict[PathFailure, str] = {
    PathFailure.SINGULAR: "crosses a singularity",
    PathFailure.JUMP: "crosses a singularity",
    PathFailure.CONFIG_CHANGE: "needs a configuration change",
    PathFailure.OUT_OF_RANGE: "leaves the joint ranges",
    PathFailure.UNREACHABLE: "leaves the workspace",
}


# ---- the compiler -----------------------------------------------------------------------
class _Compiler:
    def __init__(self, source: str, file: str, robot: Robot, tool: ToolSpec,
                 tools: Mapping[str, Sequence[float] | Frame] | None,
                 start_joints: Sequence[float] | None,
                 io: tuple[int, int] = (DIGITAL_CHANNELS, DIGITAL_CHANNELS)) -> None:
        self.source = source
        self.n_inputs, self.n_outputs = io
        self.file = file
        self.robot = robot
        self.lines = split_lines(source)
        self.diags: list[Diagnostic] = []
        self._kind_count: dict[tuple[str, Severity], int] = {}
        self._first_omitted: dict[tuple[str, Severity], tuple[int, int]] = {}
        self._point_index: NameIndex | None = None
        self.tools = self._tool_table(tools)
        self.initial_tool = self._initial_tool(tool)
        self.tool = self.initial_tool
        self.speed = DEFAULT_LINEAR_SPEED_MM_S
        self.cart = robot.model.cartesian
        self.manual_cap = robot.model.manual_tcp_speed_max_mm_s
        seed = start_joints if start_joints is not None else robot.model.home_deg
        self.seed: Joints = tuple(float(v) for v in seed)  # type: ignore[assignment]
        self.here: _Here = _START
        self.last_q: Joints = self.seed
        self.points: dict[str, PointDecl] = {}
        self.point_lines: dict[str, int] = {}
        self.broken_points: set[str] = set()
        self.labels: dict[str, _LabelInfo] = {}
        self.steps: list[Step | None] = []
        self.jumps: list[_PendingJump] = []
        self.spellings: set[tuple[str, str]] = set()
        self._ik_cache: dict[tuple, tuple[Joints | None, str]] = {}
        self._fk_cache: dict[tuple, tuple[Pose, list[list[float]]]] = {}
        self._mat_cache: dict[Pose, list[list[float]]] = {}
        self._path_cache: dict[tuple, _PathOutcome] = {}

    # ---- diagnostics -------------------------------------------------------------------
    def _line_text(self, line: int) -> str:
        if 1 <= line <= len(self.lines):
            text = self.lines[line - 1].rstrip("\r")
            return text[1:] if line == 1 and text.startswith("\ufeff") else text
        return ""

    def room(self, kind: str, severity: Severity = Severity.ERROR) -> bool:
        """Whether one more diagnostic of ``kind`` is still listed (not just counted)."""
        return self._kind_count.get((kind, severity), 0) < DIAGNOSTICS_PER_KIND

    def add(self, line: int, col: int, message: str,
            severity: Severity = Severity.ERROR, kind: str = "") -> None:
        key = (kind, severity)
        n = self._kind_count.get(key, 0)
        self._kind_count[key] = n + 1
        if n >= DIAGNOSTICS_PER_KIND:
            self._first_omitted.setdefault(key, (line, col))
            return
        self.diags.append(Diagnostic(self.file, line, col, message, severity,
                                     self._line_text(line)))

    def at(self, span: Span, message: str, severity: Severity = Severity.ERROR,
           kind: str = "") -> None:
        self.add(span.line, span.col, message, severity, kind)

    def _omitted(self) -> None:
        """One "... and N more" per kind that went over the cap, where the first omitted was."""
        for key, (line, col) in self._first_omitted.items():
            kind, severity = key
            more = self._kind_count[key] - DIAGNOSTICS_PER_KIND
            what = f" of this kind ({kind})" if kind else ""
            self.diags.append(Diagnostic(
                self.file, line, col, f"... and {more:,} more {severity}s{what}, from here on "
                                      f"(only the first {DIAGNOSTICS_PER_KIND} are listed)",
                severity, self._line_text(line)))

    def _internal(self, span: Span, what: str, exc: BaseException) -> None:
        """A compiler bug in one statement: say which, keep everything else."""
        self.at(span, f"internal compiler error while checking the {what} at "
                      f"{self.file}:{span.line}:{span.col}: {_exc_text(exc)}; the other "
                      f"statements were still checked", kind="internal compiler error")

    # ---- tools -------------------------------------------------------------------------
    def _make_tool(self, name: str, pose: Sequence[float]) -> _Tool:
        p: Pose = tuple(float(v) for v in pose)  # type: ignore[assignment]
        matrix = None if not any(p) else self.robot.pose_to_matrix(p)
        return _Tool(name, p, matrix)

    def _tool_table(self, tools: Mapping[str, Sequence[float] | Frame] | None) -> dict[str, _Tool]:
        model = self.robot.model
        table = {model.tool_name: self._make_tool(model.tool_name, model.tool_pose)}
        for name, spec in (tools or {}).items():
            pose = spec.pose if isinstance(spec, Frame) else spec
            table[name] = self._make_tool(name, pose)
        return table

    def _initial_tool(self, tool: ToolSpec) -> _Tool:
        default = self.tools[self.robot.model.tool_name]
        if tool is None:
            return default
        if isinstance(tool, Frame):
            self.tools[tool.name] = self._make_tool(tool.name, tool.pose)
            return self.tools[tool.name]
        if tool in self.tools:
            return self.tools[tool]
        self.add(1, 1, f"the compile option tool='{tool}' names an unknown tool; known tools: "
                       f"{', '.join(sorted(self.tools))}")
        return default

    def _unknown_tool(self, span: Span, name: str, what: str) -> None:
        msg = f"{what}unknown tool '{shown(name)}'"
        if self.room("unknown tool"):
            guess = suggest(name, list(self.tools))
            if guess:
                msg += f"; did you mean '{guess}'?"
            msg += f" (known tools: {', '.join(sorted(self.tools))})"
        self.at(span, msg, kind="unknown tool")

    # ---- kinematics, cached ---------------------------------------------------------------
    def _matrix(self, pose: Pose) -> list[list[float]]:
        m = self._mat_cache.get(pose)
        if m is None:
            m = self.robot.pose_to_matrix(pose)[:3].tolist()
            self._mat_cache[pose] = m
        return m

    def _fk(self, q: Joints, tool: _Tool) -> tuple[Pose, list[list[float]]]:
        key = (q, tool.name)
        hit = self._fk_cache.get(key)
        if hit is None:
            rows = self.robot.forward_rows(q, tool.matrix)
            pose: Pose = matrix_to_pose(rows, self.robot.convention)
            hit = (pose, rows)
            self._fk_cache[key] = hit
        return hit

    def _ik(self, pose: Pose, near: Joints, tool: _Tool) -> tuple[Joints | None, str]:
        key = (pose, near, tool.name)
        hit = self._ik_cache.get(key)
        if hit is None:
            res = self.robot.inverse(self.robot.pose_to_matrix(pose), near=near, tool=tool.matrix)
            if res.ok and res.q_deg is not None:
                hit = (tuple(float(v) for v in res.q_deg), "")  # type: ignore[assignment]
            else:
                hit = (None, res.reason)
            self._ik_cache[key] = hit
        return hit

    def _range_problem(self, q: Sequence[float]) -> str | None:
        bad = self.robot.violations(q)
        if not bad:
            return None
        return "; ".join(v.describe() for v in bad)

    # ---- argument helpers --------------------------------------------------------------
    def _numbers(self, tup: Tup, n: int, count_msg: str, what: str,
                 limits: Sequence[tuple[str, float, str]] = ()) -> tuple[float, ...] | None:
        """``n`` plain numbers; ``limits[i]`` = (name, bound, unit) bounds value i to ±bound.

        A number too large for a double was reported by the scanner at its own
        position: it only fails the tuple here.
        """
        if len(tup.items) != n:
            self.at(tup.span, count_msg.format(got=len(tup.items)), kind="value count")
            return None
        out: list[float] = []
        ok = True
        for i, item in enumerate(tup.items):
            if not isinstance(item, Num):
                self.at(item.span, f"{what} {i + 1} must be a number, got {_describe(item)}",
                        kind="value type")
                ok = False
            elif item.unit:
                self.at(item.span, f"{what} {i + 1} takes no unit, got '{item.unit}'",
                        kind="value type")
                ok = False
            elif not math.isfinite(item.value):
                ok = False
            elif limits and abs(item.value) > limits[i][1]:
                name, bound, unit = limits[i]
                self.at(item.span, f"{what} {i + 1} ({name}) is {shown(item.text)} "
                                   f"{unit}, outside -{_num(bound)} .. {_num(bound)} {unit}",
                        kind="number out of range")
                ok = False
            else:
                out.append(item.value)
        return tuple(out) if ok else None

    def _pose_of(self, tup: Tup, what: str) -> Pose | None:
        return self._numbers(tup, 6, what + " has 6 values (x, y, z, a, b, c), got {got}",
                             "pose value", _POSE_LIMITS)  # type: ignore[return-value]

    def _joints_of(self, tup: Tup, what: str) -> Joints | None:
        q = self._numbers(tup, 6, what + " need 6 values (q1, ..., q6), got {got}", "joint value")
        if q is None:
            return None
        problem = self._range_problem(q)
        if problem:
            self.at(tup.span, f"{what} are outside the joint ranges: {problem}")
            return None
        return q  # type: ignore[return-value]

    def _speed_pct(self, node: Arg) -> float | None:
        if not isinstance(node, Num):
            self.at(node.span, f"MoveJ speed must be a number (% of the maximum joint speeds), "
                               f"got {_describe(node)}", kind="speed")
            return None
        if node.unit not in ("", "%"):
            self.at(node.span, f"MoveJ speed is in % of the maximum joint speeds, not "
                               f"'{node.unit}'", kind="speed")
            return None
        if not math.isfinite(node.value):
            return None  # the scanner said the number is too large
        if node.value <= 0.0:
            self.at(node.span, f"MoveJ speed must be above 0 %, got "
                               f"{shown(node.text)}", kind="speed")
            return None
        if node.value > MOVEJ_SPEED_MAX_PERCENT:
            self.at(node.span, f"MoveJ speed must be at most {_num(MOVEJ_SPEED_MAX_PERCENT)} % "
                               f"(of the maximum joint speeds), got "
                               f"{shown(node.text)} %", kind="speed")
            return None
        return node.value

    def _speed_mm_s(self, node: Arg, kind: str) -> float | None:
        what = "Speed" if kind == "Speed" else f"{kind} speed"
        if not isinstance(node, Num):
            self.at(node.span, f"{what} must be a number (mm/s), got {_describe(node)}",
                    kind="speed")
            return None
        if node.unit not in ("", "mm/s"):
            self.at(node.span, f"{what} is in mm/s, not '{node.unit}'", kind="speed")
            return None
        v = node.value
        if not math.isfinite(v):
            return None  # the scanner said the number is too large
        if v <= 0.0:
            self.at(node.span, f"{what} must be above 0 mm/s, got {shown(node.text)}",
                    kind="speed")
            return None
        # The planner refuses the same: 0 < speed <= the robot file's maximum TCP speed.
        vmax = self.cart.max_tcp_speed_mm_s
        if v > vmax:
            written = _num(v) if v < 1e9 else shown(node.text)
            self.at(node.span, f"{what} {written} mm/s is above the robot's maximum TCP "
                               f"speed of {_num(vmax)} mm/s", kind="speed")
            return None
        if v > self.manual_cap:
            who = ("the MoveL and MoveC statements after it run" if kind == "Speed"
                   else f"this {kind} runs")
            self.at(node.span, f"in MANUAL mode the TCP speed is capped at "
                               f"{_num(self.manual_cap)} mm/s: {who} at {_num(self.manual_cap)} "
                               f"instead of {_num(v)} mm/s there", Severity.NOTE)
        return v

    def _use_point(self, node: Name) -> PointDecl | None:
        name = node.text
        p = self.points.get(name)
        if p is None:
            if name not in self.broken_points:
                msg = f"undefined point '{shown(name)}'"
                if self.room("undefined point"):
                    if self._point_index is None:  # all points are declared by now
                        self._point_index = NameIndex([*self.points, *self.broken_points])
                    guess = self._point_index.suggest(name)
                    if guess:
                        msg += f"; did you mean {guess}?"
                self.at(node.span, msg, kind="undefined point")
            return None
        if p.tool != self.tool.name:
            self.at(node.span, f"point {name} was taught with tool '{p.tool}' but the active "
                               f"tool is '{self.tool.name}'", kind="tool mismatch")
            return None
        return p

    def _cart_target(self, node: Arg, kind: str) -> _Target | None:
        """A MoveL/MoveC target: a point name, a pose literal or joints (...)."""
        if isinstance(node, Name):
            p = self._use_point(node)
            if p is None:
                return None
            if p.joints is None:
                return _Target(p.pose, None, p.name, node.span)
            # The joints win: the path runs to where the taught joints put the TCP
            # (within 0.01 mm / 0.01 deg of the written pose, see _declare).
            return _Target(self._fk(p.joints, self.tool)[0], p.joints, p.name, node.span)
        if isinstance(node, Tup):
            pose = self._pose_of(node, f"a {kind} pose")
            if pose is None:
                return None
            return _Target(pose, None, _fmt(pose), node.span)
        if isinstance(node, JointsLit):
            q = self._joints_of(node.values, f"{kind} joints")
            if q is None:
                return None
            pose, _ = self._fk(q, self.tool)
            return _Target(pose, q, "joints " + _fmt(q), node.span)
        self.at(node.span, f"{kind} target must be a point name or a pose (x, y, z, a, b, c), "
                           f"got {_describe(node)}")
        return None

    def _lose(self) -> None:
        if self.here.q is not None:
            self.last_q = self.here.q
        self.here = _LOST

    def _arrive(self, q: Joints, name: str, line: int) -> None:
        self.here = _Here("known", q, name, line)
        self.last_q = q

    # ---- run ---------------------------------------------------------------------------
    def run(self) -> CompileResult:
        parsed = parse(self.source)
        for issue in parsed.issues:
            self.add(issue.line, issue.col, issue.message, Severity(issue.severity), issue.kind)
        for kind, severity, count, line, col in parsed.omitted:
            key = (kind, Severity(severity))
            self._kind_count[key] = self._kind_count.get(key, 0) + count
            self._first_omitted.setdefault(key, (line, col))
        items = parsed.items
        for item in items:
            if isinstance(item, PointSyntax):
                try:
                    self._declare(item)
                except Exception as exc:
                    self._internal(item.span, f"declaration of point {item.name.text}", exc)
                    self.broken_points.add(item.name.text)
        for item in items:
            if isinstance(item, Label):
                self._label(item)
            elif isinstance(item, Command):
                self._spelling(item.keyword, item.kind, item.span)
                steps = len(self.steps)
                try:
                    self._command(item)
                except Exception as exc:
                    self._internal(item.span, f"{item.kind} statement", exc)
                    del self.steps[steps:]  # keep one slot per statement, as the handlers do
                    self._fail()
            elif isinstance(item, PointSyntax):
                self._spelling(item.keyword, "Point", item.span)
            elif isinstance(item, BadStatement):
                self._lose()
        self._resolve_jumps()
        if parsed.statement_count == 0:
            self.add(1, 1, "empty program: there are no statements")
        elif not self.steps:
            first = next(it for it in items if not isinstance(it, Label))
            self.at(first.span, "the program has no MoveJ, MoveL, MoveC, Wait, Jump, SetDO or "
                                "WaitDI statement: there is nothing to run", Severity.WARNING)
        try:
            self._flow_checks()
        except Exception as exc:
            self.add(1, 1, f"internal compiler error in the control-flow checks: "
                           f"{_exc_text(exc)}", kind="internal compiler error")
        self._omitted()
        diags = sorted(dict.fromkeys(self.diags), key=sort_key)
        ok = not any(d.severity == Severity.ERROR for d in diags)
        points = tuple(self.points.values())
        program = None
        if ok:
            steps = tuple(s for s in self.steps if s is not None)
            labels = tuple((name, info.index) for name, info in self.labels.items())
            program = Program(steps, points, labels, self.file, self.initial_tool.name)
        return CompileResult(ok, tuple(diags), program, points)

    def _spelling(self, written: str, canonical: str, span: Span) -> None:
        if written != canonical and (written, canonical) not in self.spellings:
            self.spellings.add((written, canonical))
            self.at(span, f"'{written}' is written '{canonical}' (keywords are "
                          f"case-insensitive)", Severity.NOTE)

    # ---- points ------------------------------------------------------------------------
    def _declare(self, item: PointSyntax) -> None:
        name = item.name.text
        if name in self.point_lines:
            self.at(item.name.span, f"duplicate point '{name}': already declared at line "
                                    f"{self.point_lines[name]}", kind="duplicate point")
            return
        self.point_lines[name] = item.name.span.line
        pose = self._pose_of(item.pose, f"point {name}: the pose")
        joints: Joints | None = None
        ok = pose is not None
        if item.joints is not None:
            joints = self._joints_of(item.joints, f"point {name}: the joints")
            ok = ok and joints is not None
        tool = self.initial_tool
        if item.tool is not None:
            known = self.tools.get(item.tool.text)
            if known is None:
                self._unknown_tool(item.tool.span, item.tool.text, f"point {name}: ")
                ok = False
            else:
                tool = known
        if ok and pose is not None and joints is not None:
            _, rows = self._fk(joints, tool)
            dp, da = geo.pose_gap(rows, self._matrix(pose))
            if dp > POSE_TOL_MM or da > POSE_TOL_DEG:
                fk_pose, _ = self._fk(joints, tool)
                self.at(item.name.span,
                        f"point {name}: the pose differs from the forward kinematics of its "
                        f"joints by {dp:.3f} mm and {da:.3f} deg (the joints give "
                        f"{_fmt(fk_pose)}); the joints win at playback, so correct the pose "
                        f"or teach the point again")
                ok = False
        elif ok and pose is not None:
            q, reason = self._ik(pose, self.seed, tool)
            if q is None:
                self.at(item.name.span, f"point {name} cannot be reached: {reason}")
                ok = False
        if not ok or pose is None:
            self.broken_points.add(name)
            return
        self.points[name] = PointDecl(name, pose, joints, tool.name, item.span.line,
                                      item.span.col)

    # ---- statements --------------------------------------------------------------------
    def _label(self, item: Label) -> None:
        if item.name in self.labels:
            first = self.labels[item.name].span.line
            self.at(item.span, f"duplicate label '{item.name}': already defined at line {first}",
                    kind="duplicate label")
            return
        self.labels[item.name] = _LabelInfo(len(self.steps), item.span)

    def _command(self, c: Command) -> None:
        handler = getattr(self, "_do_" + c.kind.lower())
        handler(c)

    def _do_movej(self, c: Command) -> None:
        shape = self._movej_shape(c)
        if shape is None:
            self._fail()
            return
        target_node, speed_node = shape
        speed = self._speed_pct(speed_node)
        q, shown = self._movej_target(target_node)
        if q is None or speed is None:
            self._fail()
            return
        self.steps.append(MoveJ(c.span.line, c.span.col, q, speed, shown))
        self._arrive(q, shown, c.span.line)

    def _movej_shape(self, c: Command) -> tuple[Arg, Arg] | None:
        """(target, speed) of the MoveJ forms, or None after reporting the misfit."""
        args = c.args
        if len(args) == 2:
            return args[0], args[1]
        if len(args) == 1 and isinstance(args[0], Tup):
            tup = args[0]
            if len(tup.items) == 7:  # the original form: six pose values, then the speed
                return Tup(tup.items[:6], tup.span), tup.items[6]
            self.at(tup.span, f"MoveJ expects 7 values (x, y, z, a, b, c, speed), "
                              f"got {len(tup.items)}")
            return None
        usage = ("MoveJ expects a target and a speed: MoveJ (x, y, z, a, b, c, speed); "
                 "MoveJ P1, speed; or MoveJ joints (q1, ..., q6), speed")
        if len(args) == 1 and isinstance(args[0], (Name, JointsLit)):
            node = args[0]
            shown = node.text if isinstance(node, Name) else "joints (...)"
            self.at(node.span, f"MoveJ {shown} needs a speed: MoveJ {shown}, <speed %>")
        elif len(args) == 1:
            self.at(args[0].span, f"{usage}; got {_describe(args[0])}")
        else:
            self.at(c.span, f"{usage}; got {'nothing' if not args else f'{len(args)} arguments'}")
        return None

    def _movej_target(self, node: Arg) -> tuple[Joints | None, str]:
        """The joint target of a MoveJ and how to name it in messages."""
        near = self.here.q if self.here.q is not None else self.last_q
        if isinstance(node, Name):
            p = self._use_point(node)
            if p is None:
                return None, ""
            if p.joints is not None:
                return p.joints, p.name
            q, reason = self._ik(p.pose, near, self.tool)
            if q is None:
                self.at(node.span, f"MoveJ target {p.name} cannot be reached: {reason}")
            return q, p.name
        if isinstance(node, JointsLit):
            q = self._joints_of(node.values, "MoveJ joints")
            return q, ("joints " + _fmt(q) if q is not None else "")
        if isinstance(node, Tup):
            pose = self._pose_of(node, "a MoveJ pose")
            if pose is None:
                return None, ""
            shown = _fmt(pose)
            q, reason = self._ik(pose, near, self.tool)
            if q is None:
                self.at(node.span, f"MoveJ target {shown} cannot be reached: {reason}")
            return q, shown
        self.at(node.span, f"MoveJ target must be a point name, a pose (x, y, z, a, b, c) or "
                           f"joints (q1, ..., q6), got {_describe(node)}")
        return None, ""

    def _split_speed(self, args: tuple[Arg, ...]) -> tuple[tuple[Arg, ...], Arg | None]:
        if args and isinstance(args[-1], Num):
            return args[:-1], args[-1]
        return args, None

    def _start_from(self, c: Command, st: _Target | None, kind: str) -> Joints | None:
        """Joints at the start of a MoveL/MoveC; checks the start is where the robot is."""
        here = self.here
        if st is None:
            if here.status == "start":
                self.at(c.span, f"{kind} starts where the previous motion ended, but no motion "
                                f"comes before it: start the program with a MoveJ (or give the "
                                f"start point, e.g. {kind} [P0, ...])")
                return None
            return here.q  # None when lost: the earlier error said why
        if here.status == "known" and here.q is not None:
            q_here = here.q
            _, here_rows = self._fk(q_here, self.tool)
            dp, da = geo.pose_gap(here_rows, self._matrix(st.pose))
            if st.joints is not None:
                gap, joint = _max_joint_gap(st.joints, q_here)
                if gap <= JOINT_TOL_DEG:
                    return st.joints
                if dp <= POSE_TOL_MM and da <= POSE_TOL_DEG:
                    self.at(st.span, f"{kind} starts at {st.name} in another configuration than "
                                     f"the robot has after line {here.line}: J{joint} = "
                                     f"{st.joints[joint - 1]:.3f} deg there but "
                                     f"{q_here[joint - 1]:.3f} deg now; reach {st.name} with "
                                     f"'MoveJ {st.name}, <speed>' first")
                    return st.joints
            elif dp <= POSE_TOL_MM and da <= POSE_TOL_DEG:
                return q_here
            self.at(st.span, f"{kind} starts at {st.name}, but after line {here.line} the robot "
                             f"is at {here.name}, {dp:.3f} mm and {da:.3f} deg away; move there "
                             f"first, e.g. 'MoveJ {st.name}, <speed>'")
        elif here.status == "start":
            self.at(st.span, f"the program's first motion is a {kind} from {st.name}: the robot "
                             f"must already stand at {st.name} when the program starts; begin "
                             f"with 'MoveJ {st.name}, <speed>'", Severity.WARNING)
        if st.joints is not None:
            return st.joints
        q, reason = self._ik(st.pose, self.last_q, self.tool)
        if q is None:
            self.at(st.span, f"{kind} start {st.name} cannot be reached: {reason}")
        return q

    def _reach(self, t: _Target, near: Joints, kind: str, role: str) -> Joints | None:
        if t.joints is not None:
            return t.joints
        q, reason = self._ik(t.pose, near, self.tool)
        if q is None:
            self.at(t.span, f"{kind} {role} {t.name} cannot be reached: {reason}")
        return q

    def _do_movel(self, c: Command) -> None:
        targets, speed_node = self._split_speed(c.args)
        start_node: Arg | None = None
        if len(targets) == 1 and isinstance(targets[0], Lst):
            lst = targets[0]
            if len(lst.items) != 2:
                self.at(lst.span, f"MoveL expects 2 points [start, end], got {len(lst.items)}")
                self._fail()
                return
            start_node, end_node = lst.items
        elif len(targets) == 1:
            end_node = targets[0]
        else:
            self._bad_shape(c, targets, "MoveL", "MoveL [P0, P1]; or MoveL P1; (then an "
                                                 "optional speed in mm/s)", 2)
            return
        speed = self.speed if speed_node is None else self._speed_mm_s(speed_node, "MoveL")
        st = self._cart_target(start_node, "MoveL") if start_node is not None else None
        if start_node is not None and st is None:
            self._cart_target_failed_rest(end_node, "MoveL")
            return
        et = self._cart_target(end_node, "MoveL")
        q0 = self._start_from(c, st, "MoveL") if et is not None or st is not None else None
        if et is None or q0 is None or speed is None:
            self._fail()
            return
        start_pose, start_name = self._start_pose(st, q0)
        q1_guess = self._reach(et, q0, "MoveL", "target")
        if q1_guess is None:
            self._fail()
            return
        dp, da = geo.pose_gap(self._matrix(start_pose), self._matrix(et.pose))
        if dp <= POSE_TOL_MM and da <= POSE_TOL_DEG:
            self.at(c.span, f"MoveL does not move: {start_name} and {et.name} are the same pose",
                    Severity.WARNING)
            q_end: Joints | None = self._arrival(q0, et, "MoveL")
        else:
            q_end = self._path_checked(c, "line", (start_pose, et.pose), (start_name, et.name),
                                       q0, et, q1_guess)
        if q_end is None:
            self._fail()
            return
        self.steps.append(MoveL(c.span.line, c.span.col, start_pose, et.pose, speed, q0, q_end,
                                self.tool.name, self.tool.pose, start_name, et.name))
        self._arrive(q_end, et.name, c.span.line)

    def _do_movec(self, c: Command) -> None:
        targets, speed_node = self._split_speed(c.args)
        start_node: Arg | None = None
        if len(targets) == 1 and isinstance(targets[0], Lst):
            lst = targets[0]
            if len(lst.items) != 3:
                self.at(lst.span, f"MoveC expects 3 points [start, via, end], got "
                                  f"{len(lst.items)}")
                self._fail()
                return
            start_node, via_node, end_node = lst.items
        elif len(targets) == 2 and not any(isinstance(t, Lst) for t in targets):
            via_node, end_node = targets
        else:
            self._bad_shape(c, targets, "MoveC", "MoveC [P1, P2, P3]; or MoveC P2, P3; (then an "
                                                 "optional speed in mm/s)", 3)
            return
        speed = self.speed if speed_node is None else self._speed_mm_s(speed_node, "MoveC")
        st = self._cart_target(start_node, "MoveC") if start_node is not None else None
        vt = self._cart_target(via_node, "MoveC")
        et = self._cart_target(end_node, "MoveC")
        if (start_node is not None and st is None) or vt is None or et is None:
            self._fail()
            return
        q0 = self._start_from(c, st, "MoveC")
        if q0 is None or speed is None:
            self._fail()
            return
        start_pose, start_name = self._start_pose(st, q0)
        names = (start_name, vt.name, et.name)
        why = geo.arc_degeneracy(start_pose[:3], vt.pose[:3], et.pose[:3], names, POSE_TOL_MM)
        if why is not None:
            self.at(c.span, f"MoveC: the arc is degenerate: {why}")
            self._fail()
            return
        qv = self._reach(vt, q0, "MoveC", "via point")
        q1_guess = self._reach(et, qv or q0, "MoveC", "target")
        if qv is None or q1_guess is None:
            self._fail()
            return
        q_end = self._path_checked(c, "arc", (start_pose, vt.pose, et.pose), names, q0, et,
                                   q1_guess)
        if q_end is None:
            self._fail()
            return
        self.steps.append(MoveC(c.span.line, c.span.col, start_pose, vt.pose, et.pose, speed,
                                q0, q_end, self.tool.name, self.tool.pose, start_name, vt.name,
                                et.name))
        self._arrive(q_end, et.name, c.span.line)

    def _start_pose(self, st: _Target | None, q0: Joints) -> tuple[Pose, str]:
        if st is not None:
            return st.pose, st.name
        pose, _ = self._fk(q0, self.tool)
        return pose, self.here.name or _fmt(pose)

    def _fail(self) -> None:
        self._lose()
        self.steps.append(None)

    def _cart_target_failed_rest(self, node: Arg, kind: str) -> None:
        self._cart_target(node, kind)
        self._fail()

    def _bad_shape(self, c: Command, targets: tuple[Arg, ...], kind: str, forms: str,
                   points: int) -> None:
        if not targets:
            self.at(c.span, f"{kind} expects a target: {forms}")
        elif len(targets) == points and all(isinstance(t, Name) for t in targets):
            names = ", ".join(t.text for t in targets)  # type: ignore[union-attr]
            self.at(targets[0].span, f"{kind} expects one target or a [ ] list of points; did "
                                     f"you mean {kind} [{names}]?")
        else:
            self.at(targets[0].span, f"{kind} expects {forms}; got "
                                     f"{', '.join(_describe(t) for t in targets)}")
        self._fail()

    def _path_checked(self, c: Command, kind: str, poses: tuple[Pose, ...],
                      names: tuple[str, ...], q0: Joints, et: _Target,
                      q1_guess: Joints) -> Joints | None:
        """Run the planner's path check; report a failure; return the end joints."""
        stmt = "MoveL" if kind == "line" else "MoveC"
        out = self._check_path(kind, poses, q0, self.tool)
        if not out.ok:
            if out.construct_error:
                self.at(c.span, f"{stmt}: {out.detail}", kind="path")
                return None
            f = min(max(out.fraction, 0.0), 1.0)
            p = (geo.line_point(poses[0], poses[1], f) if kind == "line"
                 else geo.arc_point(poses[0], poses[1], poses[2], f))
            route = " to ".join((names[0], names[-1])) if kind == "line" else \
                f"{names[0]} via {names[1]} to {names[2]}"
            # The planner's detail names the joint when one is at fault; we say where.
            phrase = _KIND_PHRASE.get(out.kind, "cannot be followed")
            self.at(c.span, f"{stmt} path from {route} {phrase} at {100.0 * f:.1f} % of the "
                            f"way, near {_fmt(p, 1)} mm: {out.detail or out.kind.value}",
                    kind="path")
            return None
        else:
            q_end = out.q_end if out.q_end is not None else q1_guess
        return self._arrival(q_end, et, stmt)

    def _arrival(self, q_end: Joints, et: _Target, stmt: str) -> Joints | None:
        """The end joints; a taught end must be reached in its taught configuration."""
        if et.joints is None:
            return q_end
        gap, joint = _max_joint_gap(q_end, et.joints)
        if gap > JOINT_TOL_DEG:
            self.at(et.span, f"{stmt} arrives at {et.name} in another configuration than "
                             f"{et.name} was taught in: J{joint} = {q_end[joint - 1]:.3f} deg "
                             f"instead of {et.joints[joint - 1]:.3f} deg; teach {et.name} "
                             f"again or reach it with MoveJ")
            return None
        return et.joints

    def _check_path(self, kind: str, poses: tuple[Pose, ...], q0: Joints,
                    tool: _Tool) -> _PathOutcome:
        """The one place that talks to the motion planner (``er50hmi.motion.path``):
        the same path geometry and IK tracking the worker plans with."""
        key = (kind, poses, q0, tool.name)
        hit = self._path_cache.get(key)
        if hit is not None:
            return hit
        mats = [self.robot.pose_to_matrix(p) for p in poses]
        try:
            path = LinePath(*mats) if kind == "line" else ArcPath(*mats)
        except PathError as exc:
            out = _PathOutcome(False, detail=str(exc), construct_error=True)
        else:
            try:
                pc = check_path(self.robot, path, q0, tool=tool.matrix)
            except Exception as exc:  # a planner bug is reported, not raised
                out = _PathOutcome(False, detail=f"the path planner failed: {_exc_text(exc)}",
                                   construct_error=True)
            else:
                q_end = tuple(float(v) for v in pc.q_end_deg) if pc.q_end_deg else None
                out = _PathOutcome(pc.ok, q_end, PathFailure(pc.kind), float(pc.fraction),
                                   pc.detail)
        self._path_cache[key] = out
        return out

    def _do_wait(self, c: Command) -> None:
        args = c.args
        node: Arg | None = args[0] if len(args) == 1 else None
        if isinstance(node, Tup):
            node = node.items[0] if len(node.items) == 1 else None
            if node is None:
                self.at(c.args[0].span, f"Wait expects 1 value (seconds), got "
                                        f"{len(c.args[0].items)}")  # type: ignore[union-attr]
                self.steps.append(None)
                return
        if node is None:
            got = "nothing" if not args else f"{len(args)} arguments"
            self.at(c.span, f"Wait expects 1 value (seconds), e.g. Wait 1.5; got {got}")
            self.steps.append(None)
            return
        if not isinstance(node, Num):
            self.at(node.span, f"Wait time must be a number of seconds, got {_describe(node)}")
            self.steps.append(None)
            return
        if node.unit not in ("", "s", "ms"):
            self.at(node.span, f"Wait time is in seconds (s or ms), not '{node.unit}'")
            self.steps.append(None)
            return
        seconds = node.value / 1000.0 if node.unit == "ms" else node.value
        if not math.isfinite(seconds):  # the scanner said the number is too large
            self.steps.append(None)
            return
        if seconds < 0.0:
            self.at(node.span, f"Wait time must be 0 s or more, got {shown(node.text)}",
                    kind="wait time")
            self.steps.append(None)
            return
        if seconds > WAIT_MAX_S:
            self.at(node.span, f"Wait time must be at most {_num(WAIT_MAX_S)} s (the "
                               "controller's Dwell limit), got "
                               f"{shown(node.text)}", kind="wait time")
            self.steps.append(None)
            return
        self.steps.append(Wait(c.span.line, c.span.col, seconds))

    def _do_jump(self, c: Command) -> None:
        args = c.args
        if not args or len(args) > 2:
            got = "nothing" if not args else f"{len(args)} arguments"
            self.at(c.span, f"Jump expects a label and an optional repeat count: Jump loop; or "
                            f"Jump loop, 3; got {got}")
            self.steps.append(None)
            return
        label = args[0]
        ok = True
        if not isinstance(label, Name):
            self.at(label.span, f"Jump expects a label name, got {_describe(label)}")
            ok = False
        repeat: int | None = None
        if len(args) == 2:
            node = args[1]
            if isinstance(node, Num) and not math.isfinite(node.value):
                ok = False  # the scanner said the number is too large
            elif (not isinstance(node, Num) or node.unit or node.value < 0
                    or node.value != math.floor(node.value)):
                written = shown(node.text) if isinstance(node, Num) else _describe(node)
                self.at(node.span, f"Jump repeat count must be a whole number 0 or more, "
                                   f"got {written}", kind="jump count")
                ok = False
            elif node.value > JUMP_REPEAT_MAX:
                self.at(node.span, f"Jump repeat count must be at most {JUMP_REPEAT_MAX:,}, got "
                                   f"{shown(node.text)}", kind="jump count")
                ok = False
            else:
                repeat = int(node.value)
                if repeat == 0:
                    self.at(node.span, "Jump with a repeat count of 0 never jumps",
                            Severity.WARNING)
        index = len(self.steps)
        self.steps.append(None)
        if ok and isinstance(label, Name):
            self.jumps.append(_PendingJump(index, label, repeat, self.here, c.span.line,
                                           c.span.col))

    def _do_speed(self, c: Command) -> None:
        if len(c.args) != 1:
            got = "nothing" if not c.args else f"{len(c.args)} arguments"
            self.at(c.span, f"Speed expects 1 value (the default MoveL/MoveC speed in mm/s), "
                            f"got {got}")
            return
        v = self._speed_mm_s(c.args[0], "Speed")
        if v is not None:
            self.speed = v

    def _do_tool(self, c: Command) -> None:
        if len(c.args) != 1 or not isinstance(c.args[0], (Name, Str)):
            got = "nothing" if not c.args else ", ".join(_describe(a) for a in c.args)
            self.at(c.span, f"Tool expects one tool name, e.g. Tool flange; got {got}")
            return
        node = c.args[0]
        tool = self.tools.get(node.text)
        if tool is None:
            self._unknown_tool(node.span, node.text, "")
            return
        self.tool = tool

    # ---- digital I/O ----------------------------------------------------------------------
    def _channel(self, node: Arg, kind: str, what: str, prefix: str, count: int) -> int | None:
        """A DI / DO number: a whole number 1..count (the terminal's numbering)."""
        if isinstance(node, Num) and not math.isfinite(node.value):
            return None  # the scanner said the number is too large
        if (not isinstance(node, Num) or node.unit or node.value != math.floor(node.value)):
            written = shown(node.text) if isinstance(node, Num) else _describe(node)
            self.at(node.span, f"{kind} {what} must be a whole number 1 to {count} "
                               f"({prefix}1..{prefix}{count}), got {written}",
                    kind="digital channel")
            return None
        if not 1 <= node.value <= count:
            self.at(node.span, f"{kind}: digital {what} {shown(node.text)} does not exist: "
                               f"the cell has {prefix}1..{prefix}{count}",
                    kind="digital channel")
            return None
        return int(node.value)

    def _on_off(self, node: Arg, kind: str) -> bool | None:
        if isinstance(node, Name) and node.text.lower() in ("on", "off"):
            return node.text.lower() == "on"
        self.at(node.span, f"{kind} state must be on or off, got {_describe(node)}")
        return None

    def _do_setdo(self, c: Command) -> None:
        args = c.args
        if len(args) != 2:
            got = "nothing" if not args else _count(len(args), "argument")
            self.at(c.span, f"SetDO expects an output and on or off, e.g. SetDO 1, on; "
                            f"got {got}")
            self.steps.append(None)
            return
        channel = self._channel(args[0], "SetDO", "output", "DO", self.n_outputs)
        on = self._on_off(args[1], "SetDO")
        if channel is None or on is None:
            self.steps.append(None)
            return
        self.steps.append(SetDO(c.span.line, c.span.col, channel, on))

    def _do_waitdi(self, c: Command) -> None:
        args = c.args
        if not 2 <= len(args) <= 3:
            got = "nothing" if not args else _count(len(args), "argument")
            self.at(c.span, f"WaitDI expects an input, on or off and an optional timeout in "
                            f"seconds, e.g. WaitDI 3, on, 5; got {got}")
            self.steps.append(None)
            return
        channel = self._channel(args[0], "WaitDI", "input", "DI", self.n_inputs)
        on = self._on_off(args[1], "WaitDI")
        timeout: float | None = None
        ok = True
        if len(args) == 3:
            timeout = self._timeout(args[2])
            ok = timeout is not None
        if channel is None or on is None or not ok:
            self.steps.append(None)
            return
        self.steps.append(WaitDI(c.span.line, c.span.col, channel, on, timeout))

    def _timeout(self, node: Arg) -> float | None:
        if not isinstance(node, Num):
            self.at(node.span, f"WaitDI timeout must be a number of seconds, got "
                               f"{_describe(node)}")
            return None
        if node.unit not in ("", "s", "ms"):
            self.at(node.span, f"WaitDI timeout is in seconds (s or ms), not '{node.unit}'")
            return None
        seconds = node.value / 1000.0 if node.unit == "ms" else node.value
        if not math.isfinite(seconds):  # the scanner said the number is too large
            return None
        if seconds <= 0.0:
            self.at(node.span, f"WaitDI timeout must be above 0 s (leave it out to wait "
                               f"without a limit), got {shown(node.text)}", kind="wait time")
            return None
        if seconds > WAITDI_TIMEOUT_MAX_S:
            self.at(node.span, f"WaitDI timeout must be at most {_num(WAITDI_TIMEOUT_MAX_S)} s "
                               f"(the controller's limit), got {shown(node.text)}",
                    kind="wait time")
            return None
        return seconds

    # ---- after the pass ----------------------------------------------------------------
    def _resolve_jumps(self) -> None:
        index: NameIndex | None = None
        for pj in self.jumps:
            info = self.labels.get(pj.label.text)
            if info is None:
                msg = f"undefined label '{shown(pj.label.text)}'"
                if self.room("undefined label"):
                    index = index or NameIndex(self.labels)
                    guess = index.suggest(pj.label.text)
                    if guess:
                        msg += f"; did you mean {guess}?"
                self.at(pj.label.span, msg, kind="undefined label")
                continue
            self.steps[pj.index] = Jump(pj.line, pj.col, info.index, pj.label.text, pj.repeat)
            try:
                self._check_arrival(pj, info)
            except Exception as exc:
                self._internal(pj.label.span, f"Jump to {pj.label.text}", exc)

    def _check_arrival(self, pj: _PendingJump, info: _LabelInfo) -> None:
        """A Jump must land where the MoveL/MoveC after its label was checked from."""
        if pj.here.status != "known" or pj.here.q is None:
            return
        for step in self.steps[info.index:]:
            if isinstance(step, _IN_PLACE):
                continue
            if not isinstance(step, (MoveL, MoveC)):
                return
            gap, _ = _max_joint_gap(step.q_start_deg, pj.here.q)
            if gap <= JOINT_TOL_DEG:
                return
            _, rows_here = self._fk(pj.here.q, self.tools.get(step.tool, self.tool))
            dp, da = geo.pose_gap(rows_here, self._matrix(step.start))
            kind = "MoveL" if isinstance(step, MoveL) else "MoveC"
            away = (f"{dp:.3f} mm and {da:.3f} deg away" if dp > POSE_TOL_MM or da > POSE_TOL_DEG
                    else "the same pose in another configuration")
            self.add(pj.line, pj.col,
                     f"Jump {pj.label.text} arrives with the robot at {pj.here.name} (after line "
                     f"{pj.here.line}), but the {kind} at line {step.line} after "
                     f"'{pj.label.text}' starts at {step.start_name}, {away}; move there before "
                     f"the Jump, e.g. 'MoveJ {step.start_name}, <speed>'")
            return

    def _successors(self, i: int) -> list[int]:
        step = self.steps[i]
        if isinstance(step, Jump):
            if step.repeat is None:
                return [step.target]
            return [step.target, i + 1] if step.repeat > 0 else [i + 1]
        return [i + 1]

    def _flow_checks(self) -> None:
        n = len(self.steps)
        if n == 0:
            return
        seen = [False] * (n + 1)
        todo = [0]
        while todo:
            i = todo.pop()
            if i > n or seen[i]:
                continue
            seen[i] = True
            if i < n:
                todo.extend(self._successors(i))
        i = 0
        while i < n:
            if seen[i] or self.steps[i] is None:
                i += 1
                continue
            step = self.steps[i]
            before = self.steps[i - 1] if i > 0 else None
            why = ""
            if isinstance(before, Jump) and before.repeat is None:
                why = f": the Jump at line {before.line} before it never falls through"
            self.add(step.line, step.col, f"unreachable statement{why}",  # type: ignore[union-attr]
                     Severity.WARNING)
            while i < n and not seen[i]:
                i += 1
        for j, step in enumerate(self.steps):
            if isinstance(step, Jump) and step.repeat is None and step.target <= j:
                body = self.steps[step.target:j]
                if not any(isinstance(s, (MoveJ, MoveL, MoveC, Wait, WaitDI)) or s is None
                           for s in body):
                    self.add(step.line, step.col, "this Jump loops forever without any motion, "
                                                  "Wait or WaitDI in between", Severity.WARNING)


# Kept for callers that want the canonical keyword list (the HMI's completer).
KEYWORDS: tuple[str, ...] = tuple(dict.fromkeys([*STATEMENT_KEYWORDS.values(),
                                                 *CANONICAL.values()]))
