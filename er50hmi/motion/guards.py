"""Guards: pure functions of a status snapshot saying whether a command may run.

The worker enforces them before it accepts a command; the HMI calls the same
functions to enable its buttons and to write the disabled tooltip. Each
returns a :class:`Verdict` that is truthy when allowed and carries the reason
when not. A command that makes no sense in the current state (power on while
on, off while off, reset with nothing to reset, the mode it is already in) is
refused here, so it disturbs nothing. Whether the fields are well formed is
:func:`er50hmi.motion.commands.validate`'s business, checked before any guard.
"""

from __future__ import annotations

from dataclasses import dataclass

from er50hmi.motion.commands import CartesianAxis, OperatingMode
from er50hmi.motion.status import GroupState, Status


@dataclass(frozen=True)
class Verdict:
    ok: bool
    reason: str = ""

    def __bool__(self) -> bool:
        return self.ok


OK = Verdict(True)


def _no(reason: str) -> Verdict:
    return Verdict(False, reason)


# A joint this close to a range limit counts as at the limit (no jog toward it).
AT_LIMIT_DEG = 0.05
# The incremental jog steps an operator can choose (mm or deg).
JOG_STEPS = (0.01, 0.1, 1.0, 10.0)


def _unreachable(s: Status) -> Verdict | None:
    """The controller cannot be told anything reliably (only the E-stop is sent anyway)."""
    if s.controller_lost:
        return _no("controller lost: the motion process is not running")
    if s.controller_not_responding:
        return _no("controller not responding: no new status from the motion process")
    return None


def _common(s: Status) -> Verdict | None:
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if s.estop_latched:
        return _no("emergency stop is latched: reset first")
    if s.group_state is GroupState.ERROR_STOP:
        return _no(f"the robot is in error stop ({s.error or 'error'}): reset first")
    return None


# CiA 402 states (Status.drive_states carries their names) in which a drive's
# power stage is off; a drive in fault is not counted: Power off still settles
# what the others do after a reset.
_DRIVE_OFF = ("switch on disabled", "not ready to switch on")
_DRIVE_ENABLED = "operation enabled"


def can_power(s: Status, on: bool) -> Verdict:
    """Power on only when something is off; power off only when something is on
    and nothing is moving or braking (switching off while braking is a stop
    without a ramp)."""
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if on:
        if s.estop_latched:
            return _no("emergency stop is latched: reset first")
        if s.group_state is GroupState.ERROR_STOP:
            return _no(f"the robot is in error stop ({s.error or 'error'}): reset first")
        if s.powered:
            return _no("the drives are already on")
        return OK
    if s.group_state in (GroupState.MOVING, GroupState.HOMING):
        return _no("the robot is moving: stop it before switching the power off")
    if s.active_command:
        # Stopping or an emergency-stop ramp: the drives go off once it stands still.
        return _no("the robot is braking: switch the power off when it stands still")
    if not s.powered and all(d in _DRIVE_OFF for d in s.drive_states):
        return _no("the drives are already off")
    return OK


def can_reset(s: Status) -> Verdict:
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if s.braking:
        return _no("the robot is still braking: reset when it stands still and the drives "
                   "are off")
    if s.estop_chain == "open":
        return _no("the emergency stop chain is open: close it (release the E-stop buttons) "
                   "before the reset")
    if (s.group_state is GroupState.ERROR_STOP or s.estop_latched
            or any(s.drive_errors)):
        return OK
    return _no("nothing to reset: no error")


def can_set_mode(s: Status, mode: OperatingMode) -> Verdict:
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if s.mode_key:
        return _no(f"the operating mode follows the mode key switch (at {s.mode_key}): "
                   "turn the key")
    if s.mode is mode:
        return _no(f"already in {mode.value}")
    if s.moving or s.queued:
        return _no("the operating mode can only change at standstill")
    return OK


def _ready_to_move(s: Status) -> Verdict | None:
    bad = _common(s)
    if bad is not None:
        return bad
    if not s.powered:
        return _no("the drives are not powered: switch the power on first")
    if s.stop_held or s.group_state is GroupState.STOPPING:
        return _no("a stop is active: release the stop first")
    return None


def _can_start_jog(s: Status) -> Verdict:
    bad = _ready_to_move(s)
    if bad is not None:
        return bad
    if s.mode is not OperatingMode.MANUAL:
        return _no("jog is only allowed in MANUAL mode")
    if s.group_state is not GroupState.STANDBY:
        return _no(f"jog needs the group at standstill (it is {s.group_state.value})")
    if s.queued:
        return _no("motion is queued: let it finish or stop it before jogging")
    return OK


def _at_limit(s: Status, axis: int, direction: int) -> Verdict | None:
    """Refused: a jog of ``axis`` toward the range limit it already stands at."""
    if direction not in (1, -1) or len(s.joint_max_deg) < axis:
        return None
    q = s.cmd_joints_deg[axis - 1]
    hi, lo = s.joint_max_deg[axis - 1], s.joint_min_deg[axis - 1]
    if direction > 0 and q >= hi - AT_LIMIT_DEG:
        return _no(f"J{axis} is at its range limit {hi:g} deg: jog it the other way")
    if direction < 0 and q <= lo + AT_LIMIT_DEG:
        return _no(f"J{axis} is at its range limit {lo:g} deg: jog it the other way")
    return None


def can_jog(s: Status, axis: int, direction: int = 0) -> Verdict:
    """Joint jog of axis 1..6 (``direction`` +1 / -1: refused toward a limit reached)."""
    if not 1 <= axis <= 6:
        return _no(f"no axis {axis}: axes are 1 to 6")
    v = _can_start_jog(s)
    if not v:
        return v
    limit = _at_limit(s, axis, direction)
    return limit if limit is not None else OK


def can_jog_cartesian(s: Status, axis: CartesianAxis) -> Verdict:
    """Cartesian jog along / about ``axis`` of the selected frame; refused at a
    singularity, naming the way out."""
    if not isinstance(axis, CartesianAxis):
        return _no(f"no Cartesian axis {axis!r}: use X, Y, Z, A, B or C")
    v = _can_start_jog(s)
    if not v:
        return v
    if s.cartesian_jog_refusal:
        return _no(s.cartesian_jog_refusal)
    return OK


def can_jog_step(s: Status, axis: int | CartesianAxis, direction: int, step: float) -> Verdict:
    """One incremental jog step (joint axis 1..6 in deg, or a Cartesian axis in mm / deg
    of the selected frame): as a jog, and the step must keep the joint in its range."""
    if step not in JOG_STEPS:
        return _no(f"jog step {step:g} is not one of {', '.join(f'{x:g}' for x in JOG_STEPS)}")
    if isinstance(axis, CartesianAxis):
        return can_jog_cartesian(s, axis)
    v = can_jog(s, axis, direction)
    if not v:
        return v
    q = s.cmd_joints_deg[axis - 1] + direction * step
    hi, lo = s.joint_max_deg[axis - 1], s.joint_min_deg[axis - 1]
    if q > hi or q < lo:
        return _no(f"a {step:g} deg step would take J{axis} past its range limit "
                   f"{hi if direction > 0 else lo:g} deg")
    return OK


def can_move(s: Status) -> Verdict:
    """MoveJ / MoveL / MoveC / Dwell (queued behind running motion)."""
    bad = _ready_to_move(s)
    if bad is not None:
        return bad
    if s.group_state not in (GroupState.STANDBY, GroupState.MOVING):
        return _no(f"motion is not allowed in {s.group_state.value}")
    if s.group_state is GroupState.MOVING and s.active_command.startswith("Jog"):
        return _no("a jog is active: release it first")
    return OK


def can_home(s: Status) -> Verdict:
    bad = _ready_to_move(s)
    if bad is not None:
        return bad
    if s.group_state is not GroupState.STANDBY:
        return _no(f"homing needs the group at standstill (it is {s.group_state.value})")
    if s.queued or s.active_command:
        return _no("homing needs the group at standstill with no motion queued")
    return OK


def can_stop(s: Status) -> Verdict:
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if not s.powered:
        return _no("the drives are not powered")
    if s.group_state is GroupState.ERROR_STOP:
        return _no("the robot is in error stop")
    return OK


def can_pause(s: Status) -> Verdict:
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if s.paused:
        return _no("already paused")
    if s.group_state not in (GroupState.MOVING, GroupState.HOMING):
        return _no("nothing is moving")
    return OK


def can_resume(s: Status) -> Verdict:
    bad = _ready_to_move(s)
    if bad is not None:
        return bad
    if not s.paused:
        return _no("nothing is paused")
    return OK


def can_estop(s: Status) -> Verdict:
    return OK


# ---- settings the worker holds (the same answers as its handlers give) -------------------
def _busy(s: Status) -> bool:
    """Something moves, brakes, is queued or is being planned."""
    return s.moving or bool(s.queued) or bool(s.active_command)


def can_select_tool(s: Status, name: str) -> Verdict:
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if name not in s.tools:
        return _no(f"no tool {name!r} (known: {', '.join(s.tools)})")
    if _busy(s):
        return _no("the tool can only change at standstill with no motion queued")
    return OK


def can_select_frame(s: Status, name: str) -> Verdict:
    """The frame Cartesian jog uses; a running jog keeps its frame."""
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if name not in s.frames:
        return _no(f"no frame {name!r} (known: {', '.join(s.frames)})")
    if s.active_command.startswith("Jog"):
        return _no("the jog frame cannot change during a jog")
    return OK


def can_define_frame(s: Status, name: str, kind: str) -> Verdict:
    """Replacing the active tool changes what the TCP means: only at standstill."""
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if kind == "tool" and name == s.tool and _busy(s):
        return _no("the active tool cannot change while moving")
    return OK


def can_delete_frame(s: Status, name: str, kind: str) -> Verdict:
    """The active tool or jog frame only at standstill (the TCP or the jog axes would
    change meaning under a motion)."""
    bad = _unreachable(s)
    if bad is not None:
        return bad
    known = s.tools if kind == "tool" else s.frames
    if name not in known:
        return _no(f"no {'tool' if kind == 'tool' else 'user frame'} {name!r}")
    active = s.tool if kind == "tool" else s.frame
    if name == active and _busy(s):
        return _no(f"the active {'tool' if kind == 'tool' else 'frame'} {name!r} cannot be "
                   "deleted while moving")
    return OK


def can_release_stop(s: Status) -> Verdict:
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if not s.stop_held:
        return _no("no stop is held")
    return OK


def can_start_recording(s: Status) -> Verdict:
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if s.recording:
        return _no(f"already recording to {s.recording}")
    return OK


def can_stop_recording(s: Status) -> Verdict:
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if not s.recording:
        return _no("not recording")
    return OK


def can_set_output(s: Status, program: bool) -> Verdict:
    """A program's SetDO: any mode, not in an e-stop or error stop. An operator forcing
    an output: MANUAL only."""
    if program:
        bad = _common(s)
        return bad if bad is not None else OK
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if s.mode is not OperatingMode.MANUAL:
        return _no("outputs can be forced only in MANUAL mode (in AUTOMATIC the program "
                   "sets them)")
    return OK


def can_set_compensation(s: Status, enabled: bool) -> Verdict:
    """The coupling compensation maps joints to counts: changing it under enabled
    drives would make the setpoints jump."""
    bad = _unreachable(s)
    if bad is not None:
        return bad
    if any(d == _DRIVE_ENABLED for d in s.drive_states):
        return _no("switch the power off before changing the coupling compensation "
                   "(the setpoints would jump)")
    if s.compensation is enabled:
        return _no(f"the coupling compensation is already {'on' if enabled else 'off'}")
    return OK
