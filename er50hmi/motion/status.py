"""What comes out of the motion worker: the status snapshot and the events.

Owns channels 2 and 3 of the worker boundary. :class:`Status` is one
immutable snapshot, replaced as a whole (never mutated); :class:`Reply` and
:class:`Event` travel on the lossless event queue.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum, StrEnum

from er50hmi.motion.commands import OperatingMode, SpeedMode


class AxisState(Enum):
    DISABLED = "Disabled"
    STANDSTILL = "StandStill"
    HOMING = "Homing"
    DISCRETE_MOTION = "DiscreteMotion"
    CONTINUOUS_MOTION = "ContinuousMotion"
    STOPPING = "Stopping"
    ERROR_STOP = "ErrorStop"


class GroupState(Enum):
    DISABLED = "GroupDisabled"
    STANDBY = "GroupStandby"
    MOVING = "GroupMoving"
    HOMING = "GroupHoming"
    STOPPING = "GroupStopping"
    ERROR_STOP = "GroupErrorStop"


class ReplyKind(Enum):
    ACCEPTED = "accepted"
    REJECTED = "rejected"
    DONE = "done"
    FAILED = "failed"


@dataclass(frozen=True)
class Reply:
    """The worker's answer about one command id."""

    id: int
    kind: ReplyKind
    reason: str = ""
    command: str = ""

    @property
    def final(self) -> bool:
        return self.kind is not ReplyKind.ACCEPTED


class ErrorKind(Enum):
    """Why the group is in ErrorStop: a value to branch on, never parsed from text."""

    NONE = ""
    EMERGENCY_STOP = "emergency_stop"
    DRIVE_FAULT = "drive_fault"
    COMM_LOSS = "comm_loss"
    DRIVE_DISABLED = "drive_disabled"      # a drive left operation enabled by itself
    RANGE = "range"                        # safety monitor: a joint command outside its range
    JOINT_SPEED = "joint_speed"            # safety monitor: a joint commanded too fast
    MANUAL_SPEED = "manual_speed"          # safety monitor: TCP/flange above the MANUAL cap
    MOTION = "motion"                      # the active motion could not go on
    SAFETY_INPUT = "safety_input"          # enabling device pushed through, mode key turned
    INTERNAL = "internal"                  # a bug in the controller: braked, see the event


class EventCode(StrEnum):
    """The event codes (a ``str`` enum: ``event.code == "estop"`` holds)."""

    ESTOP = "estop"
    ERROR_STOP = "error_stop"
    RESET = "reset"
    MODE = "mode"
    LEASE = "lease"
    CLIENT_LOST = "client_lost"
    CLIENT_BACK = "client_back"
    NOT_RESPONDING = "not_responding"      # client side: no new status for a while
    RESPONDING = "responding"
    CONTROLLER_LOST = "controller_lost"    # client side: the motion process is gone
    STARTUP_FAILED = "startup_failed"      # the motion process could not start (why)
    MOTION = "motion"
    BAD_COMMAND = "bad_command"
    INTERNAL_ERROR = "internal_error"      # an exception in the cycle, with its traceback
    ILLEGAL_TRANSITION = "illegal_transition"
    RECORDING = "recording"                # the recording stopped by itself (disk full, ...)
    SAFETY_INPUT = "safety_input"          # an E-stop chain, enabling device or mode key change
    OUTPUT = "output"                      # a digital output forced by the operator
    BUS = "bus"                            # the bus's own diagnostics (AL codes, emergencies)
    WORKER_CRASH = "worker_crash"          # the last resort: the cycle itself ended


class PauseReason(Enum):
    """Why the motion is paused on its path (``Status.paused``)."""

    NONE = ""
    COMMAND = "command"        # a Pause command
    LEASE = "lease"            # MANUAL: the hold-to-run lease lapsed
    HEARTBEAT = "heartbeat"    # the client's heartbeat stopped


class Severity(Enum):
    INFO = "info"
    WARNING = "warning"
    ERROR = "error"


@dataclass(frozen=True)
class Event:
    """Something an operator should see in the alarm pane / log."""

    t_s: float
    severity: Severity
    code: EventCode
    message: str


@dataclass(frozen=True)
class CycleInfo:
    period_us: float = 0.0
    lateness_p50_us: float = 0.0
    lateness_p99_us: float = 0.0
    lateness_max_us: float = 0.0
    exec_p99_us: float = 0.0
    overruns: int = 0
    skipped: int = 0              # deadlines lost to overruns
    cycles: int = 0
    realtime: bool = False
    realtime_message: str = ""
    sim_time: bool = False


@dataclass(frozen=True)
class Status:
    """One immutable snapshot of the controller."""

    seq: int = 0
    t_s: float = 0.0
    joints_deg: tuple[float, ...] = (0.0,) * 6        # actual (from the drives)
    cmd_joints_deg: tuple[float, ...] = (0.0,) * 6    # commanded
    tcp_pose: tuple[float, ...] = (0.0,) * 6          # actual TCP, base frame
    tcp_pose_frame: tuple[float, ...] = (0.0,) * 6    # actual TCP in the selected frame
    cmd_tcp_pose: tuple[float, ...] = (0.0,) * 6      # commanded TCP, base frame
    tcp_speed_mm_s: float = 0.0                       # commanded TCP speed
    cmd_joint_vel_deg_s: tuple[float, ...] = (0.0,) * 6   # commanded joint velocities
    act_joint_vel_deg_s: tuple[float, ...] = (0.0,) * 6   # actual (per cycle, quantised)
    following_error_deg: tuple[float, ...] = (0.0,) * 6   # commanded - actual joint
    axis_states: tuple[AxisState, ...] = (AxisState.DISABLED,) * 6
    group_state: GroupState = GroupState.DISABLED
    drive_states: tuple[str, ...] = ("",) * 6         # CiA 402 state names
    drive_errors: tuple[int, ...] = (0,) * 6
    drive_error_texts: tuple[str, ...] = ("",) * 6    # decoded, "" when no error
    powered: bool = False
    estop_latched: bool = False
    stop_held: bool = False
    paused: bool = False
    pause_reason: PauseReason = PauseReason.NONE
    mode: OperatingMode = OperatingMode.MANUAL
    speed_mode: SpeedMode = SpeedMode.SLOW
    override_percent: float = 100.0
    frame: str = "base"
    tool: str = "flange"
    frames: tuple[str, ...] = ("base", "tool")
    tools: tuple[str, ...] = ("flange",)
    # (kind, name, pose) of every tool (flange -> TCP) and user frame (user -> base)
    frame_poses: tuple[tuple[str, str, tuple[float, ...]], ...] = ()
    lease_alive: bool = False
    active_command: str = ""
    active_id: int = 0
    active_tag: int = 0
    progress: float = 0.0           # of the active motion, 0..1
    queued: int = 0
    last_id: int = 0                # the last command id applied
    warnings: tuple[str, ...] = ()  # limit / singularity warnings now
    cartesian_jog_refusal: str = ""  # why a Cartesian jog cannot start here ("" = it can)
    braking: bool = False           # an e-stop / error-stop ramp or its drive-off wait
    joint_min_deg: tuple[float, ...] = ()   # the robot file's ranges (for the guards)
    joint_max_deg: tuple[float, ...] = ()
    error: str = ""                 # why the group is in ErrorStop
    error_kind: ErrorKind = ErrorKind.NONE
    compensation: bool = True
    recording: str = ""
    cycle: CycleInfo = field(default_factory=CycleInfo)
    controller_lost: bool = False
    controller_not_responding: bool = False
    # Digital I/O as the bus last delivered it: bit n - 1 is DI n / DO n (1..16).
    digital_in: int = 0
    digital_out: int = 0
    digital_channels: int = 16
    missed_frames: int = 0          # consecutive lost bus frames now (0: the last came back)
    # The safety inputs where the cell maps them ("" = not mapped; motion/safety_inputs.py):
    estop_chain: str = ""           # "closed" | "open"
    enabling_device: str = ""       # "released" | "middle" | "panic" | "discrepancy"
    mode_key: str = ""              # "MANUAL" | "AUTOMATIC"

    def input_on(self, channel: int) -> bool:
        """Digital input DI ``channel`` (1..16) is on."""
        return bool(self.digital_in >> (channel - 1) & 1)

    def output_on(self, channel: int) -> bool:
        """Digital output DO ``channel`` (1..16) is on."""
        return bool(self.digital_out >> (channel - 1) & 1)

    @property
    def moving(self) -> bool:
        return self.group_state in (GroupState.MOVING, GroupState.HOMING, GroupState.STOPPING)
