"""Commands into the motion worker: frozen dataclasses, each with an id, and
the one check of their fields.

Owns channel 1 of the worker boundary. A client builds a command, sends it
through :class:`er50hmi.motion.cell.Cell` and gets answers per id on the
event channel (accepted, rejected with a reason, done, failed with a reason).
Commands are plain data so they pickle across the process boundary.

Every field carries a :class:`Spec` in its dataclass metadata (declared with
:func:`spec`): its kind (bool, integer range, finite number range, enum
member, choice of words, name, file path, fixed-length vector, optional) and
its bounds. :func:`validate` checks every field of a command against its spec
before the worker lets any handler touch it, and names the command and the
field in its answer ("MoveJ.config: must be ..., got 5"). A field without a
spec is itself reported as malformed, and ``tests/motion/test_commands_validate.py``
fails on it, so a new field cannot slip through unchecked. Types are checked
exactly (``True`` is not an int, a ``str`` subclass is not a name): the
worker must never run code that a command brought along.

Angles are degrees, lengths millimetres, times seconds.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import pathlib
import reprlib
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import MISSING, dataclass, field
from enum import Enum
from typing import Any

import numpy as np

# ---- bounds (validate() applies them; the program compiler imports them) ----------
# Names of frames and tools: what fits a button and a status line.
NAME_MAX_LEN = 64
# A recording path: Linux PATH_MAX.
PATH_MAX_LEN = 4096
# The longest Dwell (and program Wait): an hour; longer waits belong to the cell PLC.
DWELL_MAX_S = 3600.0
# A hold-to-run lease renewal longer than this would outlive a released button.
HOLD_TO_RUN_MAX_S = 1.0
# Beyond any reach (the ER50 reaches about 2 m): a typo or a unit mistake.
POSITION_MAX_MM = 1e5
# Orientation angles and joint angles: a few turns, never more.
ANGLE_MAX_DEG = 1e4
JOINT_MAX_DEG = 1e4
# Cartesian speeds: far above any robot's; the planner applies the robot file's own.
SPEED_MAX_MM_S = 1e4
ORIENT_SPEED_MAX_DEG_S = 1e4
# Tags are program line numbers (negative: the approach to that line); int32.
TAG_MAX = 2**31 - 1
ID_MAX = 2**63 - 1
FRAME_KINDS = ("tool", "user")
RESERVED_FRAME_NAMES = ("base", "tool")
FAULT_KINDS = ("drive_fault", "following_error", "comm_loss", "comm_restore")
# The cell's digital inputs and outputs, numbered 1..16 as on the terminals' labels
# (fieldbus.bus.DIGITAL_CHANNELS; a test checks the two agree).
DIGITAL_CHANNELS = 16
# The longest WaitInput (the program's WaitDI timeout): the Dwell limit.
WAIT_INPUT_MAX_S = DWELL_MAX_S
CONFIGURATIONS = (("front", "rear"), ("up", "down"), ("noflip", "flip"))

SPEC_KEY = "er50hmi.spec"

# Ids are unique per client process: pid in the high bits, a counter below.
_counter = itertools.count(1)


def next_id() -> int:
    return (os.getpid() % 100_000) * 10_000_000 + next(_counter)


class OperatingMode(Enum):
    MANUAL = "MANUAL"        # reduced speed (250 mm/s), hold-to-run, jog allowed
    AUTOMATIC = "AUTOMATIC"  # programs at programmed speed, no lease, no jog


class SpeedMode(Enum):
    SLOW = "Slow"
    MIDDLE = "Middle"
    HIGH = "High"


class CartesianAxis(Enum):
    X = "X"
    Y = "Y"
    Z = "Z"
    A = "A"  # rotation about the frame's x axis through the TCP
    B = "B"  # ... about its y axis
    C = "C"  # ... about its z axis


# ---- field specs ----------------------------------------------------------------------
# Exact numeric types only: a subclass could bring comparison or conversion
# methods that raise inside the cycle. numpy scalars are welcome (the planner and
# the programs compute with numpy).
_NUMPY_INTS = frozenset(np.dtype(ch).type for ch in "bhilqpBHILQP")
_NUMPY_FLOATS = frozenset(np.dtype(ch).type for ch in "efd")


class _Repr(reprlib.Repr):
    """reprlib, but an object whose repr raises is named by its type, and a huge
    int by its size (repr would raise past 4300 digits)."""

    def repr_instance(self, x: object, level: int) -> str:
        try:
            text = repr(x)
        except Exception:
            return f"<{type(x).__name__} object>"
        if len(text) > self.maxother:
            return text[:self.maxother // 2 - 2] + "..." + text[-(self.maxother // 2 - 1):]
        return text

    def repr_int(self, x: int, level: int) -> str:
        if abs(x) >= 10**self.maxlong:
            return f"<int of {x.bit_length()} bits>"
        return repr(x)


_SHOW = _Repr()
_SHOW.maxstring = 48
_SHOW.maxother = 48
_SHOW.maxlong = 24
_SHOW.maxlevel = 2
_SHOW.maxtuple = _SHOW.maxlist = 7


def show(value: object) -> str:
    """A short repr that never raises (hostile ``__repr__``, 10**5000, deep nesting)."""
    try:
        return _SHOW.repr(value)
    except Exception:
        try:
            return f"<{type(value).__name__} object>"
        except Exception:
            return "<object>"


def _int_of(value: object) -> int | None:
    t = type(value)
    if t is int:
        return value  # type: ignore[return-value]
    if t in _NUMPY_INTS:
        return int(value)  # type: ignore[call-overload]
    return None


def _real_of(value: object) -> int | float | None:
    """The number in ``value`` if it is an exact int or float (or numpy's), else None."""
    t = type(value)
    if t is float:
        return value  # type: ignore[return-value]
    if t in _NUMPY_FLOATS:
        return float(value)  # type: ignore[arg-type]
    return _int_of(value)


def _num(x: float) -> str:
    return f"{x:g}" if abs(x) < 1e6 else f"{x:.0e}"


class Spec(ABC):
    """How one field is checked. ``problem`` returns None when the value is fine,
    '' when it is of the wrong kind altogether (the caller says "must be <what>,
    got <value>"), or a full sentence about a part of it."""

    what = ""

    @abstractmethod
    def problem(self, value: object) -> str | None:
        """None: fine; '': the wrong kind of value; else a sentence about a part."""

    def message(self, value: object) -> str:
        """'' when ``value`` is fine, else why not (without the field name)."""
        why = self.problem(value)
        if why is None:
            return ""
        return why or f"must be {self.what}, got {show(value)}"


@dataclass(frozen=True)
class Flag(Spec):
    """Only ``True`` or ``False``: "off" is not False."""

    what: str = "True or False"

    def problem(self, value: object) -> str | None:
        return None if type(value) is bool else ""


@dataclass(frozen=True)
class Integer(Spec):
    """An int (not a bool) in lo..hi; ``noun`` words the out-of-range answer
    ("no axis 7")."""

    lo: int
    hi: int
    noun: str = ""

    @property
    def what(self) -> str:  # type: ignore[override]
        return f"an integer in {self.lo}..{self.hi}"

    def problem(self, value: object) -> str | None:
        n = _int_of(value)
        if n is None:
            return ""
        if self.lo <= n <= self.hi:
            return None
        if self.noun:
            return f"no {self.noun} {show(n)}: must be {self.what}"
        return ""


@dataclass(frozen=True)
class OneOf(Spec):
    """One of a few ints (a jog direction: +1 or -1)."""

    values: tuple[int, ...]
    what: str = ""

    def problem(self, value: object) -> str | None:
        n = _int_of(value)
        return None if n is not None and n in self.values else ""


@dataclass(frozen=True)
class Real(Spec):
    """A finite int or float in lo..hi (``lo_open``: above lo)."""

    lo: float
    hi: float
    unit: str = ""
    lo_open: bool = False

    @property
    def what(self) -> str:  # type: ignore[override]
        unit = f" {self.unit}" if self.unit else ""
        if self.lo_open:
            return f"a finite number above {_num(self.lo)} and at most {_num(self.hi)}{unit}"
        return f"a finite number in {_num(self.lo)}..{_num(self.hi)}{unit}"

    def problem(self, value: object) -> str | None:
        x = _real_of(value)
        if x is None or (type(x) is float and not math.isfinite(x)):
            return ""
        ok = (self.lo < x if self.lo_open else self.lo <= x) and x <= self.hi
        return None if ok else ""


@dataclass(frozen=True)
class Member(Spec):
    """A member of ``enum`` (not its value: "High" is not SpeedMode.HIGH)."""

    enum: type[Enum]

    @property
    def what(self) -> str:  # type: ignore[override]
        names = [m.name for m in self.enum]
        listed = ", ".join(names[:-1]) + f" or {names[-1]}" if len(names) > 1 else names[0]
        article = "an" if self.enum.__name__[0] in "AEIOU" else "a"
        return f"{article} {self.enum.__name__} ({listed})"

    def problem(self, value: object) -> str | None:
        return None if type(value) is self.enum else ""


@dataclass(frozen=True)
class Choice(Spec):
    """One of a few words, as an exact ``str``."""

    options: tuple[str, ...]

    @property
    def what(self) -> str:  # type: ignore[override]
        quoted = [repr(o) for o in self.options]
        return ", ".join(quoted[:-1]) + f" or {quoted[-1]}" if len(quoted) > 1 else quoted[0]

    def problem(self, value: object) -> str | None:
        return None if type(value) is str and value in self.options else ""


@dataclass(frozen=True)
class Name(Spec):
    """A frame or tool name: an exact ``str`` of 1..NAME_MAX_LEN printable
    characters, no space at either end, none of ``reserved``."""

    reserved: tuple[str, ...] = ()
    max_len: int = NAME_MAX_LEN

    @property
    def what(self) -> str:  # type: ignore[override]
        return (f"a name of 1 to {self.max_len} printable characters without spaces "
                "at either end")

    def problem(self, value: object) -> str | None:
        if type(value) is not str:
            return ""
        if not 1 <= len(value) <= self.max_len or not value.isprintable():
            return ""
        if value != value.strip():
            return ""
        if value in self.reserved:
            return f"{value!r} is reserved ({', '.join(self.reserved)})"
        return None


@dataclass(frozen=True)
class FilePath(Spec):
    """A file path: an exact ``str`` or a :mod:`pathlib` path, 1..PATH_MAX_LEN
    characters, no NUL, encodable for the file system. Other ``os.PathLike``
    objects are refused: their ``__fspath__`` would run in the cycle."""

    max_len: int = PATH_MAX_LEN

    @property
    def what(self) -> str:  # type: ignore[override]
        return (f"a file path (a str or pathlib path of 1 to {self.max_len} characters, "
                "no NUL)")

    def problem(self, value: object) -> str | None:
        if type(value) is str:
            text = value
        elif isinstance(value, pathlib.PurePath) and type(value).__module__.startswith(
                "pathlib"):
            text = os.fspath(value)
        else:
            return ""
        if not 1 <= len(text) <= self.max_len or "\x00" in text:
            return ""
        try:
            os.fsencode(text)
        except UnicodeError:
            return "cannot be encoded for the file system: " + show(value)
        return None


@dataclass(frozen=True)
class Vector(Spec):
    """A fixed-length tuple or list (or 1-D numpy array) whose elements each
    meet their own spec; ``labels`` name the elements in the answers."""

    items: tuple[Spec, ...]
    labels: tuple[str, ...]
    what: str = ""
    # A bad element gets the whole-vector answer (words, not numbers).
    whole: bool = False

    def problem(self, value: object) -> str | None:
        n = len(self.items)
        t = type(value)
        wrong = "" if self.whole else f"needs {self.what}, got {show(value)}"
        if t is tuple or t is list:
            if len(value) != n:  # type: ignore[arg-type]
                return wrong
            elements: list[Any] = list(value)  # type: ignore[call-overload]
        elif t is np.ndarray:
            arr: np.ndarray = value  # type: ignore[assignment]
            if arr.shape != (n,) or arr.dtype.kind not in "fiu":
                return wrong
            elements = arr.tolist()
        else:
            return wrong
        for i, (item, v) in enumerate(zip(self.items, elements, strict=True)):
            why = item.message(v)
            if why:
                if self.whole:
                    return (f"must be {self.what}, got {show(value)} "
                            f"(no {self.labels[i]} {show(v)})")
                return f"[{i + 1}]: {self.labels[i]} {why}"
        return None


@dataclass(frozen=True)
class Optional(Spec):
    """``None`` or a value meeting ``inner``."""

    inner: Spec

    @property
    def what(self) -> str:  # type: ignore[override]
        return self.inner.what

    def problem(self, value: object) -> str | None:
        return None if value is None else self.inner.problem(value)


def spec(s: Spec, *, default: Any = MISSING, default_factory: Any = MISSING,
         kw_only: Any = MISSING) -> Any:
    """A dataclass field carrying its :class:`Spec` (ruff's RUF009 does not know
    it is :func:`dataclasses.field` where the annotation is an enum)."""
    return field(default=default, default_factory=default_factory, kw_only=kw_only,
                 metadata={SPEC_KEY: s})


def field_spec(f: dataclasses.Field[Any]) -> Spec | None:
    s = f.metadata.get(SPEC_KEY)
    return s if isinstance(s, Spec) else None


_POSITION = Real(-POSITION_MAX_MM, POSITION_MAX_MM, "mm")
_ANGLE = Real(-ANGLE_MAX_DEG, ANGLE_MAX_DEG, "deg")
_JOINT = Real(-JOINT_MAX_DEG, JOINT_MAX_DEG, "deg")
POSE = Vector((_POSITION,) * 3 + (_ANGLE,) * 3, ("x", "y", "z", "a", "b", "c"),
              what=(f"6 values (x, y, z mm in ±{_num(POSITION_MAX_MM)}, a, b, c deg "
                    f"in ±{_num(ANGLE_MAX_DEG)}, each finite)"))
JOINTS = Vector((_JOINT,) * 6, tuple(f"J{i}" for i in range(1, 7)),
                what=f"6 values (J1..J6 deg in ±{_num(JOINT_MAX_DEG)}, each finite)")
CONFIG = Vector(tuple(Choice(opts) for opts in CONFIGURATIONS),
                tuple(f"{part} configuration" for part in ("arm", "elbow", "wrist")),
                what="(" + ", ".join("|".join(o) for o in CONFIGURATIONS) + ")", whole=True)
PERCENT_SPEED = Real(0.0, 100.0, "%", lo_open=True)
LINEAR_SPEED = Real(0.0, SPEED_MAX_MM_S, "mm/s", lo_open=True)
ANGULAR_SPEED = Real(0.0, ORIENT_SPEED_MAX_DEG_S, "deg/s", lo_open=True)
TAG = Integer(-TAG_MAX, TAG_MAX)
AXIS = Integer(1, 6, noun="axis")
DIRECTION = OneOf((1, -1), what="+1 or -1")
NAME = Name()
CHANNEL = Integer(1, DIGITAL_CHANNELS, noun="digital channel")
ID = Integer(1, ID_MAX)
OPERATING_MODE = Member(OperatingMode)
SPEED_MODE = Member(SpeedMode)
CARTESIAN_AXIS = Member(CartesianAxis)


# ---- the commands -------------------------------------------------------------------------
@dataclass(frozen=True)
class Command:
    id: int = spec(ID, default_factory=next_id, kw_only=True)

    @property
    def type_name(self) -> str:
        return type(self).__name__


# ---- power, reset, modes ------------------------------------------------------
@dataclass(frozen=True)
class Power(Command):
    """MC_Power: enable (True) or disable (False) all six drives."""

    on: bool = spec(Flag())


@dataclass(frozen=True)
class Reset(Command):
    """MC_Reset: ErrorStop -> StandStill when powered, else Disabled; fault-resets drives."""


@dataclass(frozen=True)
class SetMode(Command):
    mode: OperatingMode = spec(OPERATING_MODE)  # noqa: RUF009 - spec() is dataclasses.field


@dataclass(frozen=True)
class SetOverride(Command):
    percent: float = spec(Real(1.0, 100.0, "%"))  # scales every motion along its path


@dataclass(frozen=True)
class SetSpeedMode(Command):
    mode: SpeedMode = spec(SPEED_MODE)  # noqa: RUF009 - spec() is dataclasses.field


@dataclass(frozen=True)
class DefineFrame(Command):
    """Add or replace a named tool or user frame (pose in the robot's convention)."""

    name: str = spec(Name(reserved=RESERVED_FRAME_NAMES))
    kind: str = spec(Choice(FRAME_KINDS))
    pose: tuple[float, float, float, float, float, float] = spec(POSE)


@dataclass(frozen=True)
class DeleteFrame(Command):
    """Remove a named tool or user frame (the robot file's tool stays; the active one
    only at standstill, and then the robot file's tool / the base frame takes over)."""

    name: str = spec(Name(reserved=RESERVED_FRAME_NAMES))
    kind: str = spec(Choice(FRAME_KINDS))


@dataclass(frozen=True)
class SelectFrame(Command):
    """Select the frame that Cartesian jog uses: "base", "tool" or a user frame name."""

    name: str = spec(NAME)


@dataclass(frozen=True)
class SelectTool(Command):
    name: str = spec(NAME)


@dataclass(frozen=True)
class Heartbeat(Command):
    """The client is alive (sent about every 100 ms by the Cell client)."""


@dataclass(frozen=True)
class HoldToRun(Command):
    """Renews the hold-to-run lease (the enabling switch) for ``duration_s``."""

    duration_s: float = spec(Real(0.0, HOLD_TO_RUN_MAX_S, "s"), default=0.1)


# ---- motion ----------------------------------------------------------------------
@dataclass(frozen=True)
class JogJoint(Command):
    """MC_Jog on one axis (1..6), direction +1 or -1, while the lease lives."""

    axis: int = spec(AXIS)
    direction: int = spec(DIRECTION)


@dataclass(frozen=True)
class JogCartesian(Command):
    """Cartesian jog along / about one axis of the selected frame."""

    axis: CartesianAxis = spec(CARTESIAN_AXIS)  # noqa: RUF009 - spec() is dataclasses.field
    direction: int = spec(DIRECTION)


@dataclass(frozen=True)
class JogJointStep(Command):
    """Incremental jog: one step of one axis (deg; 0.01, 0.1, 1 or 10) at the speed
    mode's joint speed; hold-to-run in MANUAL (a release pauses it on its way)."""

    axis: int = spec(AXIS)
    direction: int = spec(DIRECTION)
    step_deg: float = spec(Real(0.01, 10.0, "deg"))


@dataclass(frozen=True)
class JogCartesianStep(Command):
    """Incremental jog: one step along (mm) or about (deg) an axis of the selected frame
    through the TCP (0.01, 0.1, 1 or 10), at the speed mode's Cartesian speed."""

    axis: CartesianAxis = spec(CARTESIAN_AXIS)  # noqa: RUF009 - spec() is dataclasses.field
    direction: int = spec(DIRECTION)
    step: float = spec(Real(0.01, 10.0, "mm or deg"))


@dataclass(frozen=True)
class JogStop(Command):
    """Release of a jog button: ramps the jog to a stop."""


@dataclass(frozen=True)
class MoveJ(Command):
    """Joint-space PTP. Exactly one of ``joints_deg`` / ``pose``; ``config``
    optionally fixes (arm, elbow, wrist) for a pose target."""

    joints_deg: tuple[float, ...] | None = spec(Optional(JOINTS), default=None)
    pose: tuple[float, ...] | None = spec(Optional(POSE), default=None)
    speed_percent: float = spec(PERCENT_SPEED, default=10.0)
    config: tuple[str, str, str] | None = spec(Optional(CONFIG), default=None)
    tag: int = spec(TAG, default=0)  # the program line, recorded with every cycle


@dataclass(frozen=True)
class MoveL(Command):
    """Straight TCP line from where the previous motion ends to ``pose``."""

    pose: tuple[float, ...] = spec(POSE)
    speed_mm_s: float = spec(LINEAR_SPEED)
    orient_speed_deg_s: float | None = spec(Optional(ANGULAR_SPEED), default=None)
    tag: int = spec(TAG, default=0)


@dataclass(frozen=True)
class MoveC(Command):
    """Circular arc through ``via`` (position only) to ``pose``."""

    via: tuple[float, ...] = spec(POSE)
    pose: tuple[float, ...] = spec(POSE)
    speed_mm_s: float = spec(LINEAR_SPEED)
    orient_speed_deg_s: float | None = spec(Optional(ANGULAR_SPEED), default=None)
    tag: int = spec(TAG, default=0)


@dataclass(frozen=True)
class Dwell(Command):
    """Hold still for ``seconds`` of worker time, in order with the motion queue."""

    seconds: float = spec(Real(0.0, DWELL_MAX_S, "s"))
    tag: int = spec(TAG, default=0)


@dataclass(frozen=True)
class Home(Command):
    """MC_Home: a MoveJ to the robot file's home vector."""

    speed_percent: float = spec(PERCENT_SPEED, default=10.0)


@dataclass(frozen=True)
class Stop(Command):
    """MC_Stop: controlled stop on the path (category 2); the group stays in
    Stopping until :class:`ReleaseStop`. Aborts the queue."""


@dataclass(frozen=True)
class ReleaseStop(Command):
    pass


@dataclass(frozen=True)
class Pause(Command):
    """Interrupt: controlled stop on the path, keeping the motion and the queue."""


@dataclass(frozen=True)
class Resume(Command):
    """Continue an interrupted motion along its path."""


@dataclass(frozen=True)
class Abort(Command):
    """Controlled stop on the path, then discard the active and queued motion."""


@dataclass(frozen=True)
class EmergencyStop(Command):
    """Category 1: fastest deceleration within the joint limits, then drives
    disabled; latched until Reset."""


# ---- digital I/O ---------------------------------------------------------------------
@dataclass(frozen=True)
class SetOutput(Command):
    """Switch digital output DO ``channel`` (1..16) on or off, at once (not queued
    behind motion: a program sends it after the motion before it is done).

    ``program`` True: a program's ``SetDO`` (any mode; refused during an emergency
    stop or an error stop, when the program has stopped anyway). False: an
    operator forcing the output from the HMI, allowed in MANUAL only."""

    channel: int = spec(CHANNEL)
    on: bool = spec(Flag())
    program: bool = spec(Flag(), default=False)
    tag: int = spec(TAG, default=0)  # the program line


@dataclass(frozen=True)
class WaitInput(Command):
    """Hold still, in order with the motion queue, until digital input DI ``channel``
    reads ``on`` (the program's ``WaitDI``). Fails after ``timeout_s`` of worker time
    (None: waits as long as it takes) and aborts what is queued behind it. Pause,
    Stop, Abort and the emergency stop act on it as on a Dwell."""

    channel: int = spec(CHANNEL)
    on: bool = spec(Flag())
    timeout_s: float | None = spec(Optional(Real(0.0, WAIT_INPUT_MAX_S, "s")), default=None)
    tag: int = spec(TAG, default=0)


@dataclass(frozen=True)
class SetInput(Command):
    """Simulated cell only: drive digital input DI ``channel`` (a sensor, or the
    E-stop chain, enabling device or mode key where the cell maps them)."""

    channel: int = spec(CHANNEL)
    on: bool = spec(Flag())


# ---- recording and tests -----------------------------------------------------------
@dataclass(frozen=True)
class StartRecording(Command):
    """Stream every cycle to a CSV file (see docs/recording.md)."""

    path: str = spec(FilePath())


@dataclass(frozen=True)
class StopRecording(Command):
    pass


@dataclass(frozen=True)
class InjectFault(Command):
    """Simulated cell only: ``kind`` is drive_fault | following_error | comm_loss |
    comm_restore."""

    kind: str = spec(Choice(FAULT_KINDS))
    axis: int = spec(AXIS, default=1)


@dataclass(frozen=True)
class SetCompensation(Command):
    """Turn the software joint-coupling compensation on (default) or off.

    Off exists to show the coupling's effect on the simulated cell."""

    enabled: bool = spec(Flag())


@dataclass(frozen=True)
class ResetCycleStats(Command):
    """Start the cycle statistics (lateness, overruns) afresh: a measurement window."""


@dataclass(frozen=True)
class Shutdown(Command):
    """End the worker: stops motion, disables the drives, leaves the cycle."""


# ---- validation ------------------------------------------------------------------------------
def command_types() -> tuple[type[Command], ...]:
    """Every command class of this module (the subclasses of :class:`Command`)."""
    out: list[type[Command]] = []
    todo = list(Command.__subclasses__())
    while todo:
        cls = todo.pop(0)
        if cls.__module__ == __name__:
            out.append(cls)
        todo.extend(cls.__subclasses__())
    return tuple(out)


def _movej_target(cmd: MoveJ) -> str:
    if (cmd.joints_deg is None) == (cmd.pose is None):
        return ("MoveJ.joints_deg/pose: needs either joints or a pose (joints_deg= or pose=), "
                + ("not both" if cmd.pose is not None else "got neither"))
    if cmd.config is not None and cmd.pose is None:
        return "MoveJ.config: applies to a pose target only (pose=), not to joints_deg="
    return ""


# Checks across fields, after every field passed its own.
_ACROSS: dict[type[Command], Callable[[Any], str]] = {MoveJ: _movej_target}


def _type_name(cmd: object) -> str:
    try:
        return type(cmd).__name__
    except Exception:
        return "command"


def check_id(cmd: object) -> str:
    """Why the command's ``id`` is unusable ('' when it is fine). A command with
    such an id cannot be answered by id: the worker reports it as an event."""
    try:
        why = ID.message(object.__getattribute__(cmd, "id"))
    except AttributeError:
        why = "missing"
    except Exception as exc:
        why = f"cannot be read ({type(exc).__name__})"
    return f"{_type_name(cmd)}.id: {why}" if why else ""


def validate(cmd: object) -> str:
    """Why a command's fields are malformed ('' when they are well formed).

    Checks every field's type and range against its spec, then the few rules
    across fields; never raises. Whether the command may run now is the guards'
    business, whether the motion is feasible the planner's.
    """
    try:
        return _validate(cmd)
    except Exception as exc:  # a hostile object beat the specs: still an answer
        return f"{_type_name(cmd)}: malformed command ({type(exc).__name__})"


def _validate(cmd: object) -> str:
    if not isinstance(cmd, Command):
        return f"not a command: {show(cmd)}"
    cls = type(cmd)
    name = cls.__name__
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        s = field_spec(f)
        if s is None:
            return f"{name}.{f.name}: the field has no spec (declare it with commands.spec)"
        try:
            value = object.__getattribute__(cmd, f.name)
        except AttributeError:
            return f"{name}.{f.name}: missing"
        why = s.message(value)
        if why:
            sep = "" if why.startswith("[") else ": "
            return f"{name}.{f.name}{sep}{why}"
    for base, check in _ACROSS.items():
        if isinstance(cmd, base):
            why = check(cmd)
            if why:
                return why
    return ""
