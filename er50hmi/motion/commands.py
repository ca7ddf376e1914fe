"""Commands into the motion worker: frozen dataclasses, each with an id.

Owns channel 1 of the worker boundary. A client builds a command, sends it
through :class:`er50hmi.motion.cell.Cell` and gets answers per id on the
event channel (accepted, rejected with a reason, done, failed with a reason).
Commands are plain data so they pickle across the process boundary.

Angles are degrees, lengths millimetres, times seconds.
"""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass, field
from enum import Enum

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


@dataclass(frozen=True)
class Command:
    id: int = field(default_factory=next_id, kw_only=True)

    @property
    def type_name(self) -> str:
        return type(self).__name__


# ---- power, reset, modes ------------------------------------------------------
@dataclass(frozen=True)
class Power(Command):
    """MC_Power: enable (True) or disable (False) all six drives."""

    on: bool


@dataclass(frozen=True)
class Reset(Command):
    """MC_Reset: ErrorStop -> StandStill when powered, else Disabled; fault-resets drives."""


@dataclass(frozen=True)
class SetMode(Command):
    mode: OperatingMode


@dataclass(frozen=True)
class SetOverride(Command):
    percent: float  # 1..100, scales every motion along its path


@dataclass(frozen=True)
class SetSpeedMode(Command):
    mode: SpeedMode


@dataclass(frozen=True)
class DefineFrame(Command):
    """Add or replace a named tool or user frame (pose in the robot's convention)."""

    name: str
    kind: str  # "tool" | "user"
    pose: tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class SelectFrame(Command):
    """Select the frame that Cartesian jog uses: "base", "tool" or a user frame name."""

    name: str


@dataclass(frozen=True)
class SelectTool(Command):
    name: str


@dataclass(frozen=True)
class Heartbeat(Command):
    """The client is alive (sent about every 100 ms by the Cell client)."""


@dataclass(frozen=True)
class HoldToRun(Command):
    """Renews the hold-to-run lease (the enabling switch) for ``duration_s``."""

    duration_s: float = 0.1


# ---- motion ----------------------------------------------------------------------
@dataclass(frozen=True)
class JogJoint(Command):
    """MC_Jog on one axis (1..6), direction +1 or -1, while the lease lives."""

    axis: int
    direction: int


@dataclass(frozen=True)
class JogCartesian(Command):
    """Cartesian jog along / about one axis of the selected frame."""

    axis: CartesianAxis
    direction: int


@dataclass(frozen=True)
class JogStop(Command):
    """Release of a jog button: ramps the jog to a stop."""


@dataclass(frozen=True)
class MoveJ(Command):
    """Joint-space PTP. Exactly one of ``joints_deg`` / ``pose``; ``config``
    optionally fixes (arm, elbow, wrist) for a pose target."""

    joints_deg: tuple[float, ...] | None = None
    pose: tuple[float, ...] | None = None
    speed_percent: float = 10.0
    config: tuple[str, str, str] | None = None
    tag: int = 0  # the program line, recorded with every cycle


@dataclass(frozen=True)
class MoveL(Command):
    """Straight TCP line from where the previous motion ends to ``pose``."""

    pose: tuple[float, ...]
    speed_mm_s: float
    orient_speed_deg_s: float | None = None
    tag: int = 0


@dataclass(frozen=True)
class MoveC(Command):
    """Circular arc through ``via`` (position only) to ``pose``."""

    via: tuple[float, ...]
    pose: tuple[float, ...]
    speed_mm_s: float
    orient_speed_deg_s: float | None = None
    tag: int = 0


@dataclass(frozen=True)
class Dwell(Command):
    """Hold still for ``seconds`` of worker time, in order with the motion queue."""

    seconds: float
    tag: int = 0


@dataclass(frozen=True)
class Home(Command):
    """MC_Home: a MoveJ to the robot file's home vector."""

    speed_percent: float = 10.0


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


# ---- recording and tests -----------------------------------------------------------
@dataclass(frozen=True)
class StartRecording(Command):
    """Stream every cycle to a CSV file (see docs/recording.md)."""

    path: str


@dataclass(frozen=True)
class StopRecording(Command):
    pass


@dataclass(frozen=True)
class InjectFault(Command):
    """Simulated cell only: ``kind`` is drive_fault | following_error | comm_loss."""

    kind: str
    axis: int = 1


@dataclass(frozen=True)
class SetCompensation(Command):
    """Turn the software joint-coupling compensation on (default) or off.

    Off exists to show the coupling's effect on the simulated cell."""

    enabled: bool


@dataclass(frozen=True)
class ResetCycleStats(Command):
    """Start the cycle statistics (lateness, overruns) afresh: a measurement window."""


@dataclass(frozen=True)
class Shutdown(Command):
    """End the worker: stops motion, disables the drives, leaves the cycle."""


MOTION_COMMANDS = (MoveJ, MoveL, MoveC, Dwell, Home)


def _bad_vector(name: str, value: object, n: int) -> str:
    if not isinstance(value, tuple | list) or len(value) != n:
        return f"{name} needs {n} values, got {value!r}"
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            return f"{name}[{i + 1}] is not a finite number: {v!r}"
    return ""


def _bad_number(name: str, value: object) -> str:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        return f"{name} is not a finite number: {value!r}"
    return ""


def validate(cmd: Command) -> str:
    """Why a command's fields are malformed ('' when they are well formed).

    Checks shape and finiteness only; whether the command may run now is the
    guards' business, whether the motion is feasible the planner's.
    """
    checks: list[str] = []
    if isinstance(cmd, MoveJ):
        if (cmd.joints_deg is None) == (cmd.pose is None):
            return "MoveJ needs either joints or a pose (joints_deg= or pose=), not both"
        if cmd.joints_deg is not None:
            checks.append(_bad_vector("MoveJ joints_deg", cmd.joints_deg, 6))
        if cmd.pose is not None:
            checks.append(_bad_vector("MoveJ pose", cmd.pose, 6))
        checks.append(_bad_number("MoveJ speed_percent", cmd.speed_percent))
        if cmd.config is not None and (len(cmd.config) != 3
                                       or cmd.config[0] not in ("front", "rear")
                                       or cmd.config[1] not in ("up", "down")
                                       or cmd.config[2] not in ("noflip", "flip")):
            checks.append("MoveJ configuration must be (front|rear, up|down, noflip|flip), "
                          f"not {cmd.config!r}")
    elif isinstance(cmd, MoveL):
        checks += [_bad_vector("MoveL pose", cmd.pose, 6),
                   _bad_number("MoveL speed_mm_s", cmd.speed_mm_s)]
        if cmd.orient_speed_deg_s is not None:
            checks.append(_bad_number("MoveL orient_speed_deg_s", cmd.orient_speed_deg_s))
    elif isinstance(cmd, MoveC):
        checks += [_bad_vector("MoveC via", cmd.via, 6), _bad_vector("MoveC pose", cmd.pose, 6),
                   _bad_number("MoveC speed_mm_s", cmd.speed_mm_s)]
        if cmd.orient_speed_deg_s is not None:
            checks.append(_bad_number("MoveC orient_speed_deg_s", cmd.orient_speed_deg_s))
    elif isinstance(cmd, Dwell):
        checks.append(_bad_number("Dwell seconds", cmd.seconds))
        if not checks[-1] and cmd.seconds < 0:
            checks.append(f"Dwell seconds must be >= 0, not {cmd.seconds}")
    elif isinstance(cmd, Home):
        checks.append(_bad_number("Home speed_percent", cmd.speed_percent))
    elif isinstance(cmd, DefineFrame):
        checks.append(_bad_vector(f"frame {cmd.name!r} pose", cmd.pose, 6))
    elif isinstance(cmd, HoldToRun):
        checks.append(_bad_number("HoldToRun duration_s", cmd.duration_s))
    elif isinstance(cmd, SetOverride):
        bad = _bad_number("override percent", cmd.percent)
        checks.append(bad and f"{bad} (use 1..100 %)")
    elif isinstance(cmd, JogJoint | InjectFault) and (isinstance(cmd.axis, bool)
                                                     or not isinstance(cmd.axis, int)):
        checks.append(f"axis must be an integer 1..6, not {cmd.axis!r}")
    return next((c for c in checks if c), "")
