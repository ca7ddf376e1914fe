"""What the compiler produces: immutable program steps, the points table, the result.

Owns the executable form of a program (:class:`Program`, a tuple of frozen
steps that each carry their source line and column) and the
:class:`CompileResult` that pairs it with the diagnostics. Poses are
``(x, y, z mm, a, b, c deg)`` tuples in the robot's Euler convention; joint
vectors are 6-tuples in degrees. The executor runs steps in the order
:func:`execution_order` defines; it needs no other knowledge of the language.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

from er50hmi.program.diagnostics import Diagnostic, Severity, render_all

Pose = tuple[float, float, float, float, float, float]
Joints = tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class PointDecl:
    """A point declaration: the pose, the taught joints (``None`` for a pose-only
    point) and the tool it was taught with."""

    name: str
    pose: Pose
    joints: Joints | None
    tool: str
    line: int
    col: int


@dataclass(frozen=True)
class MoveJ:
    """Joint-space motion to ``q_deg`` at ``speed_pct`` % of every joint's maximum speed."""

    line: int
    col: int
    q_deg: Joints
    speed_pct: float
    target: str  # what the statement named: a point, or the literal as written


@dataclass(frozen=True)
class MoveL:
    """Straight TCP line from ``start`` to ``end`` at ``speed_mm_s``.

    ``q_start_deg`` is where the joints are when the line starts (the previous
    motion's end); ``q_end_deg`` is the configuration the line arrives in (the
    taught joints when the end is a taught point). ``tool`` names the TCP the
    poses refer to; ``tool_pose`` is that tool's flange -> TCP pose.
    """

    line: int
    col: int
    start: Pose
    end: Pose
    speed_mm_s: float
    q_start_deg: Joints
    q_end_deg: Joints
    tool: str
    tool_pose: Pose
    start_name: str
    end_name: str


@dataclass(frozen=True)
class MoveC:
    """Circular TCP arc from ``start`` through ``via`` to ``end`` at ``speed_mm_s``."""

    line: int
    col: int
    start: Pose
    via: Pose
    end: Pose
    speed_mm_s: float
    q_start_deg: Joints
    q_end_deg: Joints
    tool: str
    tool_pose: Pose
    start_name: str
    via_name: str
    end_name: str


@dataclass(frozen=True)
class Wait:
    line: int
    col: int
    seconds: float


@dataclass(frozen=True)
class Jump:
    """Continue at step ``target``.

    ``repeat`` None jumps every time. ``repeat`` n jumps n times, then falls
    through once and re-arms (so a counted inner loop repeats fully on every
    pass of an outer loop). ``target == len(program.steps)`` ends the program.
    """

    line: int
    col: int
    target: int
    label: str
    repeat: int | None


@dataclass(frozen=True)
class SetDO:
    """Switch digital output DO ``output`` (1-based, as on the terminal) on or off."""

    line: int
    col: int
    output: int
    on: bool


@dataclass(frozen=True)
class WaitDI:
    """Wait until digital input DI ``input`` (1-based) reads ``on``; the program stops
    with an error after ``timeout_s`` (None: no timeout)."""

    line: int
    col: int
    input: int
    on: bool
    timeout_s: float | None


Step = MoveJ | MoveL | MoveC | Wait | Jump | SetDO | WaitDI
MOTION_STEPS = (MoveJ, MoveL, MoveC)


@dataclass(frozen=True)
class Program:
    """An executable program: its steps, the points table and the labels."""

    steps: tuple[Step, ...]
    points: tuple[PointDecl, ...]
    labels: tuple[tuple[str, int], ...]  # (label, step index)
    file: str = "<program>"
    tool: str = "flange"  # the active tool when the program starts

    def __len__(self) -> int:
        return len(self.steps)

    def __iter__(self) -> Iterator[Step]:
        return iter(self.steps)

    def __getitem__(self, index: int) -> Step:
        return self.steps[index]

    def point(self, name: str) -> PointDecl | None:
        for p in self.points:
            if p.name == name:
                return p
        return None

    def label_index(self, name: str) -> int | None:
        for label, index in self.labels:
            if label == name:
                return index
        return None


def execution_order(program: Program, max_steps: int | None = None) -> Iterator[int]:
    """The indices of the steps in the order they run (Jump steps included).

    This is the reference semantics of Jump for the executor: each counted
    Jump keeps its own counter, which re-arms when it falls through.
    ``max_steps`` bounds an endless program.
    """
    steps = program.steps
    left: dict[int, int] = {}
    i = 0
    done = 0
    while 0 <= i < len(steps):
        if max_steps is not None and done >= max_steps:
            return
        yield i
        done += 1
        step = steps[i]
        if isinstance(step, Jump):
            if step.repeat is None:
                i = step.target
                continue
            remaining = left.get(i, step.repeat)
            if remaining > 0:
                left[i] = remaining - 1
                i = step.target
                continue
            left.pop(i, None)
        i += 1


@dataclass(frozen=True)
class CompileResult:
    """The outcome of :func:`~er50hmi.program.compile_program`.

    ``program`` is None when there are errors; ``points`` is the points table
    as far as it could be read (the teach page shows it even then).
    """

    ok: bool
    diagnostics: tuple[Diagnostic, ...]
    program: Program | None
    points: tuple[PointDecl, ...] = field(default=())

    @property
    def errors(self) -> tuple[Diagnostic, ...]:
        return tuple(d for d in self.diagnostics if d.severity == Severity.ERROR)

    @property
    def warnings(self) -> tuple[Diagnostic, ...]:
        return tuple(d for d in self.diagnostics if d.severity == Severity.WARNING)

    @property
    def notes(self) -> tuple[Diagnostic, ...]:
        return tuple(d for d in self.diagnostics if d.severity == Severity.NOTE)

    def render(self) -> str:
        return render_all(self.diagnostics)
