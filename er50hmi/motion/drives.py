"""The worker's side of the drives: CiA 402 power sequencing, feedback, setpoints, faults.

Owns the bus outputs and inputs, one CiA 402 master per axis, what the worker
wishes of the drives (disabled, enabled, fault reset), and the one place where
joint degrees meet axis counts (coupling compensation, gears, encoders) on the
way down and back on the way up. It knows nothing of PLCopen or motions: the
worker asks it for the feedback, hands it the commanded joints, and asks it
whether a fault, a power change or a fault reset has come about.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any

from er50hmi.fieldbus.bus import BusInputs, BusOutputs, DriveBus
from er50hmi.fieldbus.cia402 import (
    CW_ENABLE_OPERATION,
    Cia402Master,
    DriveState,
    Wish,
    axis_error_text,
    state_of,
)
from er50hmi.kinematics.robot import Robot
from er50hmi.motion.status import ErrorKind

Joints = tuple[float, ...]

# The drives must reach the wished state within this time, or the command fails.
POWER_TIMEOUT_S = 2.0
RESET_TIMEOUT_S = 2.0
# A reset after a lost bus brings the bus up again first (EtherCAT: scan, mapping, OP).
BUS_REINIT_TIMEOUT_S = 10.0
# ... and then answers this long before the reset is judged.
REINIT_SETTLE_S = 0.1
# Below this many counts of the coarsest encoder, the actual position is the
# setpoint as far as the drives can tell: the one definition of "settled".
SETTLE_COUNTS = 3.0

_FAULTED = (DriveState.FAULT, DriveState.FAULT_REACTION_ACTIVE)
_OFF = (DriveState.SWITCH_ON_DISABLED, DriveState.NOT_READY_TO_SWITCH_ON, DriveState.FAULT)


@dataclass(frozen=True)
class PowerOp:
    """An MC_Power in progress: the command id, on or off, and its deadline."""

    id: int
    on: bool
    deadline_s: float


@dataclass
class ResetOp:
    """An MC_Reset in progress (drive fault reset; after a lost bus, its re-initialisation
    first)."""

    id: int
    deadline_s: float
    bus_reinit: bool = False
    link_back_s: float | None = None   # when a re-initialised bus answered again


class OpOutcome(Enum):
    PENDING = "pending"
    DONE = "done"
    FAILED = "failed"


@dataclass(frozen=True)
class DriveFault:
    """A reason to stop the group, found in the feedback."""

    kind: ErrorKind
    message: str


class FaultInjection(Enum):
    """Simulated cell only: what :class:`~er50hmi.motion.commands.InjectFault` can do."""

    DRIVE_FAULT = "drive_fault"
    FOLLOWING_ERROR = "following_error"
    COMM_LOSS = "comm_loss"
    COMM_RESTORE = "comm_restore"


_INJECTORS: dict[FaultInjection, str] = {
    FaultInjection.DRIVE_FAULT: "inject_drive_fault",
    FaultInjection.FOLLOWING_ERROR: "inject_following_error",
    FaultInjection.COMM_LOSS: "inject_comm_loss",
    FaultInjection.COMM_RESTORE: "clear_comm_loss",
}


class DriveSet:
    """The six drives as the worker sees them."""

    def __init__(self, robot: Robot, bus: DriveBus) -> None:
        self.robot = robot
        self.bus = bus
        self.dof = robot.dof
        self.out = BusOutputs()
        self.inp = BusInputs()
        self.masters = [Cia402Master() for _ in range(self.dof)]
        self.wish = Wish.DISABLED
        self.states: list[DriveState | None] = [None] * self.dof
        self.compensation = True
        self.settle_tol_deg = SETTLE_COUNTS / min(robot.counts_per_deg)
        self.powered = False      # every drive in operation enabled (from the feedback)
        self.act_q: Joints = (0.0,) * self.dof
        self.act_v: Joints = (0.0,) * self.dof   # per-cycle actual joint velocity
        self.fault_reset = False  # a reset is in progress: faulted drives get a fault reset
        self._has_plant = callable(getattr(bus, "plant_joints_deg", None))

    # ---- the cycle's exchange ---------------------------------------------------------
    def open(self) -> None:
        self.inp = self.bus.open()
        self.read()

    def read(self, dt_s: float = 0.0) -> None:
        inp = self.inp
        prev = self.act_q
        self.act_q = self.robot.joints_from_counts(inp.position_actual, self.compensation)
        if dt_s > 0.0:
            self.act_v = tuple((a - b) / dt_s for a, b in zip(self.act_q, prev, strict=True))
        enabled = True
        for i in range(self.dof):
            st = state_of(inp.statusword[i])
            self.states[i] = st
            enabled = enabled and st is DriveState.OPERATION_ENABLED
        self.powered = enabled

    def write(self, cmd_q: Joints) -> None:
        counts = self.robot.counts_from_joints(cmd_q, self.compensation)
        out = self.out
        enabled = DriveState.OPERATION_ENABLED
        steady = self.wish is Wish.ENABLED and not self.fault_reset
        for i in range(self.dof):
            out.target_position[i] = counts[i]
            master = self.masters[i]
            if (steady and self.states[i] is enabled
                    and master.last_controlword == CW_ENABLE_OPERATION):
                # The common case, without the table lookup: stay in operation enabled.
                out.controlword[i] = CW_ENABLE_OPERATION
            else:
                out.controlword[i] = master.controlword(self.states[i], self._wish_for(i))

    def exchange(self, dt_s: float) -> None:
        self.inp = self.bus.exchange(self.out, dt_s)
        self.read(dt_s)

    def disable_now(self) -> None:
        """Controlword 0 (disable voltage) to every drive with the next exchange:
        only when braking is impossible."""
        self.wish = Wish.DISABLED
        for i in range(self.dof):
            self.out.controlword[i] = 0

    def _wish_for(self, i: int) -> Wish:
        if self.fault_reset and self.states[i] in _FAULTED:
            return Wish.FAULT_RESET
        return self.wish

    # ---- what the feedback says -------------------------------------------------------
    @property
    def any_enabled(self) -> bool:
        return any(s is DriveState.OPERATION_ENABLED for s in self.states)

    def settled(self, cmd_q: Joints) -> bool:
        """The servos stand on the setpoint (to a few encoder counts) or are off."""
        tol = self.settle_tol_deg
        return not self.powered or all(abs(a - b) < tol
                                       for a, b in zip(self.act_q, cmd_q, strict=True))

    def hold_disabled(self, q: Joints) -> Joints:
        """Axes whose drive is not enabled hold their actual position, so the
        next enable starts where the axis really is."""
        enabled = DriveState.OPERATION_ENABLED
        if all(s is enabled for s in self.states):
            return q
        return tuple(q[i] if self.states[i] is enabled else self.act_q[i]
                     for i in range(self.dof))

    def plant_joints(self) -> Joints:
        """The physical joints where the bus can tell (simulated cell), else the feedback."""
        if self._has_plant:
            return tuple(self.bus.plant_joints_deg())  # type: ignore[attr-defined]
        return self.act_q

    def fault(self, expect_powered: bool) -> DriveFault | None:
        """A reason to stop the group now, or None.

        ``expect_powered``: the group relies on the drives being enabled, so a
        drive that left operation enabled by itself is a fault.
        """
        inp = self.inp
        if not inp.link_ok:
            return DriveFault(ErrorKind.COMM_LOSS,
                              f"communication lost: {inp.link_error or 'no frames'}")
        for i in range(self.dof):
            if self.states[i] in _FAULTED:
                if self.fault_reset:
                    return None
                return DriveFault(ErrorKind.DRIVE_FAULT,
                                  f"drive fault {axis_error_text(i, inp.error_code[i])}")
        if expect_powered and self.wish is Wish.ENABLED and not self.powered:
            bad = next(i for i in range(self.dof)
                       if self.states[i] is not DriveState.OPERATION_ENABLED)
            return DriveFault(ErrorKind.DRIVE_DISABLED,
                              f"drive A{bad + 1} left operation enabled ({self.states[bad]})")
        return None

    # ---- MC_Power and MC_Reset ----------------------------------------------------------
    def power_outcome(self, op: PowerOp, t_s: float) -> tuple[OpOutcome, str]:
        """Has the wished power state been reached, or has it timed out (and why)?"""
        if op.on and self.powered:
            return OpOutcome.DONE, ""
        if not op.on and all(s in _OFF for s in self.states):
            return OpOutcome.DONE, ""
        if t_s <= op.deadline_s:
            return OpOutcome.PENDING, ""
        wanted = DriveState.OPERATION_ENABLED if op.on else DriveState.SWITCH_ON_DISABLED
        bad = [f"A{i + 1} {s.value if s else 'unknown'}"
               for i, s in enumerate(self.states) if s is not wanted]
        self.wish = Wish.DISABLED
        return OpOutcome.FAILED, (f"drives did not {'enable' if op.on else 'disable'} within "
                                  f"{POWER_TIMEOUT_S:g} s: {', '.join(bad)}")

    def reset_outcome(self, op: ResetOp, t_s: float) -> tuple[OpOutcome, str]:
        """Have the faulted drives been reset and the link come back?"""
        faulted = [i for i, s in enumerate(self.states) if s in _FAULTED]
        settled = True
        if op.bus_reinit:
            # The drives of a re-initialised bus report their faults (a process-data
            # watchdog that fired while the link was down) a few cycles after it answers:
            # judged only then, and those faults are reset with the same Reset.
            if not self.inp.link_ok:
                op.link_back_s = None
            elif op.link_back_s is None:
                op.link_back_s = t_s
            settled = op.link_back_s is not None and t_s - op.link_back_s >= REINIT_SETTLE_S
        if not faulted and self.inp.link_ok and settled:
            return OpOutcome.DONE, ""
        if t_s <= op.deadline_s:
            return OpOutcome.PENDING, ""
        why = ("communication still lost" if not self.inp.link_ok else
               "; ".join(axis_error_text(i, self.inp.error_code[i]) for i in faulted))
        return OpOutcome.FAILED, f"reset failed: {why}"

    def start_bus_reinit(self) -> bool:
        """A reset with the link lost: a bus that can re-initialise itself starts doing
        so (in its own thread, the drives left disabled, the target at the actual
        position: it never moves the robot). True when it started."""
        fn = getattr(self.bus, "start_reinit", None)
        if self.inp.link_ok or not callable(fn):
            return False
        return bool(fn())

    def take_bus_messages(self) -> list[str]:
        """The bus's own diagnostics since the last call (AL status codes, CoE emergencies,
        drive error codes as text); [] for a bus that has none."""
        fn = getattr(self.bus, "take_messages", None)
        return list(fn()) if callable(fn) else []

    # ---- digital I/O -------------------------------------------------------------------------
    def set_output(self, channel: int, on: bool) -> None:
        """DO ``channel`` (1..16) on or off with the next exchange."""
        bit = 1 << (channel - 1)
        out = self.out
        out.digital_out = (out.digital_out | bit) if on else (out.digital_out & ~bit)

    def set_input(self, channel: int, on: bool) -> str:
        """Simulated cell: drive DI ``channel``; '' when done, else why not."""
        fn = getattr(self.bus, "set_digital_input", None)
        if not callable(fn):
            return (f"setting an input is only possible on the simulated cell, not on the "
                    f"{getattr(self.bus, 'name', 'bus')}")
        fn(channel, on)
        return ""

    # ---- simulated cell ---------------------------------------------------------------------
    def inject(self, kind: str, axis: int) -> str:
        """Inject a fault into the simulated cell; '' when done, else why not."""
        try:
            what = FaultInjection(kind)
        except ValueError:
            what = None
        bus: Any = self.bus
        fn = _INJECTORS.get(what) if what is not None else None
        if fn is None or not hasattr(bus, fn):
            return (f"fault injection {kind!r} is not available on the "
                    f"{getattr(bus, 'name', 'bus')}")
        if not 1 <= axis <= self.dof:
            return f"no axis {axis}: axes are 1 to {self.dof}"
        if what in (FaultInjection.COMM_LOSS, FaultInjection.COMM_RESTORE):
            getattr(bus, fn)()
        else:
            getattr(bus, fn)(axis - 1)
        return ""
