"""CiA 402 power state machine: the words and the rules, drive side and master side.

Owns the drive states, the statusword and controlword bit layout, the decoding
of a controlword into a command, the drive-side transition table (the standard
transitions 1-16; transition 0 is power-on into NOT_READY_TO_SWITCH_ON), the
master-side table that walks a drive to the power state the master wishes, and
the texts of the drive error codes the cell produces. No I/O and no time: the
simulated drive and the motion worker both build on this module.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import NamedTuple


class DriveState(Enum):
    """The eight states of the CiA 402 power state machine."""

    NOT_READY_TO_SWITCH_ON = "not ready to switch on"
    SWITCH_ON_DISABLED = "switch on disabled"
    READY_TO_SWITCH_ON = "ready to switch on"
    SWITCHED_ON = "switched on"
    OPERATION_ENABLED = "operation enabled"
    QUICK_STOP_ACTIVE = "quick stop active"
    FAULT_REACTION_ACTIVE = "fault reaction active"
    FAULT = "fault"


# ---- statusword (object 6041h) --------------------------------------------------
SW_READY_TO_SWITCH_ON = 0x0001
SW_SWITCHED_ON = 0x0002
SW_OPERATION_ENABLED = 0x0004
SW_FAULT = 0x0008
SW_VOLTAGE_ENABLED = 0x0010
SW_QUICK_STOP = 0x0020  # active low: 0 while a quick stop is in progress
SW_SWITCH_ON_DISABLED = 0x0040
SW_WARNING = 0x0080
SW_REMOTE = 0x0200
SW_TARGET_REACHED = 0x0400
SW_INTERNAL_LIMIT = 0x0800
SW_CSP_FOLLOWING = 0x1000  # CSP: 1 = the drive follows the target position
SW_FOLLOWING_ERROR = 0x2000

# States whose bit 5 is "don't care" are told apart with mask 0x4F, the others
# with 0x6F (the standard's two masks).
SW_STATE_MASK_4F = 0x004F
SW_STATE_MASK_6F = 0x006F

_STATE_BITS: dict[DriveState, int] = {
    DriveState.NOT_READY_TO_SWITCH_ON: 0x0000,
    DriveState.SWITCH_ON_DISABLED: 0x0040,
    DriveState.READY_TO_SWITCH_ON: 0x0021,
    DriveState.SWITCHED_ON: 0x0023,
    DriveState.OPERATION_ENABLED: 0x0027,
    DriveState.QUICK_STOP_ACTIVE: 0x0007,
    DriveState.FAULT_REACTION_ACTIVE: 0x000F,
    DriveState.FAULT: 0x0008,
}
_MASK_4F_STATES = (DriveState.NOT_READY_TO_SWITCH_ON, DriveState.SWITCH_ON_DISABLED,
                   DriveState.FAULT_REACTION_ACTIVE, DriveState.FAULT)


def _build_state_lookup() -> list[DriveState | None]:
    # Bits 0-6 decide the state, so a 128-entry list makes decoding one index
    # operation: cheap enough for every axis in every cycle.
    table: list[DriveState | None] = [None] * 128
    for low in range(128):
        for state, bits in _STATE_BITS.items():
            mask = SW_STATE_MASK_4F if state in _MASK_4F_STATES else SW_STATE_MASK_6F
            if low & mask == bits:
                table[low] = state
    return table


_STATE_OF_LOW_BITS = _build_state_lookup()


def state_bits(state: DriveState) -> int:
    """The statusword bits 0-6 that show ``state`` (bit 5 clear where it is free)."""
    return _STATE_BITS[state]


def state_of(statusword: int) -> DriveState | None:
    """The power state a statusword shows; None for a pattern the standard leaves undefined."""
    return _STATE_OF_LOW_BITS[statusword & 0x7F]


def encode_statusword(state: DriveState, *, voltage_enabled: bool = True,
                      warning: bool = False, remote: bool = True,
                      target_reached: bool = False, internal_limit: bool = False,
                      csp_following: bool = False, following_error: bool = False) -> int:
    """A statusword showing ``state`` and the given flags."""
    sw = _STATE_BITS[state]
    if voltage_enabled:
        sw |= SW_VOLTAGE_ENABLED
    if warning:
        sw |= SW_WARNING
    if remote:
        sw |= SW_REMOTE
    if target_reached:
        sw |= SW_TARGET_REACHED
    if internal_limit:
        sw |= SW_INTERNAL_LIMIT
    if csp_following:
        sw |= SW_CSP_FOLLOWING
    if following_error:
        sw |= SW_FOLLOWING_ERROR
    return sw


@dataclass(frozen=True)
class StatusWord:
    """A decoded statusword (for status snapshots and tests, not the cycle)."""

    state: DriveState | None
    voltage_enabled: bool
    warning: bool
    remote: bool
    target_reached: bool
    internal_limit: bool
    csp_following: bool
    following_error: bool


def decode_statusword(statusword: int) -> StatusWord:
    return StatusWord(
        state=state_of(statusword),
        voltage_enabled=bool(statusword & SW_VOLTAGE_ENABLED),
        warning=bool(statusword & SW_WARNING),
        remote=bool(statusword & SW_REMOTE),
        target_reached=bool(statusword & SW_TARGET_REACHED),
        internal_limit=bool(statusword & SW_INTERNAL_LIMIT),
        csp_following=bool(statusword & SW_CSP_FOLLOWING),
        following_error=bool(statusword & SW_FOLLOWING_ERROR),
    )


# ---- controlword (object 6040h) -------------------------------------------------
CW_BIT_SWITCH_ON = 0x0001
CW_BIT_ENABLE_VOLTAGE = 0x0002
CW_BIT_QUICK_STOP = 0x0004  # active low: clearing it requests a quick stop
CW_BIT_ENABLE_OPERATION = 0x0008
CW_BIT_FAULT_RESET = 0x0080  # acts on its rising edge only

CW_DISABLE_VOLTAGE = 0x0000
CW_QUICK_STOP = 0x0002
CW_SHUTDOWN = 0x0006
CW_SWITCH_ON = 0x0007
CW_DISABLE_OPERATION = 0x0007  # same bits as switch on; the state tells them apart
CW_ENABLE_OPERATION = 0x000F
CW_FAULT_RESET = 0x0080


class Command(Enum):
    """The device-control commands a controlword carries."""

    DISABLE_VOLTAGE = "disable voltage"
    QUICK_STOP = "quick stop"
    SHUTDOWN = "shutdown"
    SWITCH_ON = "switch on"
    # Disable operation is the switch-on bit pattern received in OPERATION_ENABLED.
    DISABLE_OPERATION = "switch on"
    ENABLE_OPERATION = "enable operation"
    FAULT_RESET = "fault reset"


def _decode_low(cw: int) -> Command:
    # Priority as in the standard's command table: a cleared enable-voltage bit
    # wins over everything, then a cleared quick-stop bit, then switch on.
    if not cw & CW_BIT_ENABLE_VOLTAGE:
        return Command.DISABLE_VOLTAGE
    if not cw & CW_BIT_QUICK_STOP:
        return Command.QUICK_STOP
    if not cw & CW_BIT_SWITCH_ON:
        return Command.SHUTDOWN
    if not cw & CW_BIT_ENABLE_OPERATION:
        return Command.SWITCH_ON
    return Command.ENABLE_OPERATION


# Only bits 0-3 and 7 carry commands (bits 4-6 and 8-15 are mode specific).
_COMMAND_OF_BITS = [Command.FAULT_RESET if b & CW_BIT_FAULT_RESET else _decode_low(b)
                    for b in range(256)]


def command_of(controlword: int) -> Command:
    """The command a controlword carries on its own (bit 7 set reads as FAULT_RESET)."""
    return _COMMAND_OF_BITS[controlword & 0xFF]


def drive_command(controlword: int, previous_controlword: int) -> Command:
    """The command a drive acts on, given the word it received the cycle before.

    Fault reset is the rising edge of bit 7 only; while bit 7 stays high the
    drive reads the other bits as if bit 7 were clear, so holding it neither
    repeats the reset nor blocks the next command.
    """
    if controlword & CW_BIT_FAULT_RESET and previous_controlword & CW_BIT_FAULT_RESET:
        return _COMMAND_OF_BITS[controlword & 0x7F]
    return _COMMAND_OF_BITS[controlword & 0xFF]


# ---- drive side: the transition table ----------------------------------------
class Event(Enum):
    """Drive-internal causes of a transition (no controlword involved)."""

    INIT_COMPLETE = "initialisation complete"
    FAULT_DETECTED = "fault detected"
    FAULT_REACTION_COMPLETE = "fault reaction complete"


class Transition(NamedTuple):
    number: int  # the standard's transition number
    target: DriveState


Trigger = Command | Event

_S = DriveState
# The single drive-side table. A (state, trigger) pair that is missing is an
# illegal request: the drive ignores it and stays where it is.
# Quick stop option code 6: decelerate on the quick-stop ramp and stay in
# QUICK_STOP_ACTIVE, which makes transition 16 (back to enabled) legal.
TRANSITIONS: dict[tuple[DriveState, Trigger], Transition] = {
    (_S.NOT_READY_TO_SWITCH_ON, Event.INIT_COMPLETE): Transition(1, _S.SWITCH_ON_DISABLED),
    (_S.SWITCH_ON_DISABLED, Command.SHUTDOWN): Transition(2, _S.READY_TO_SWITCH_ON),
    (_S.READY_TO_SWITCH_ON, Command.SWITCH_ON): Transition(3, _S.SWITCHED_ON),
    # Switch on + enable operation (0x0F) from READY does transition 3; the
    # next cycle's 0x0F then does 4 (one transition per cycle).
    (_S.READY_TO_SWITCH_ON, Command.ENABLE_OPERATION): Transition(3, _S.SWITCHED_ON),
    (_S.SWITCHED_ON, Command.ENABLE_OPERATION): Transition(4, _S.OPERATION_ENABLED),
    (_S.OPERATION_ENABLED, Command.DISABLE_OPERATION): Transition(5, _S.SWITCHED_ON),
    (_S.SWITCHED_ON, Command.SHUTDOWN): Transition(6, _S.READY_TO_SWITCH_ON),
    (_S.READY_TO_SWITCH_ON, Command.DISABLE_VOLTAGE): Transition(7, _S.SWITCH_ON_DISABLED),
    (_S.READY_TO_SWITCH_ON, Command.QUICK_STOP): Transition(7, _S.SWITCH_ON_DISABLED),
    (_S.OPERATION_ENABLED, Command.SHUTDOWN): Transition(8, _S.READY_TO_SWITCH_ON),
    (_S.OPERATION_ENABLED, Command.DISABLE_VOLTAGE): Transition(9, _S.SWITCH_ON_DISABLED),
    (_S.SWITCHED_ON, Command.DISABLE_VOLTAGE): Transition(10, _S.SWITCH_ON_DISABLED),
    (_S.SWITCHED_ON, Command.QUICK_STOP): Transition(10, _S.SWITCH_ON_DISABLED),
    (_S.OPERATION_ENABLED, Command.QUICK_STOP): Transition(11, _S.QUICK_STOP_ACTIVE),
    (_S.QUICK_STOP_ACTIVE, Command.DISABLE_VOLTAGE): Transition(12, _S.SWITCH_ON_DISABLED),
    (_S.NOT_READY_TO_SWITCH_ON, Event.FAULT_DETECTED): Transition(13, _S.FAULT_REACTION_ACTIVE),
    (_S.SWITCH_ON_DISABLED, Event.FAULT_DETECTED): Transition(13, _S.FAULT_REACTION_ACTIVE),
    (_S.READY_TO_SWITCH_ON, Event.FAULT_DETECTED): Transition(13, _S.FAULT_REACTION_ACTIVE),
    (_S.SWITCHED_ON, Event.FAULT_DETECTED): Transition(13, _S.FAULT_REACTION_ACTIVE),
    (_S.OPERATION_ENABLED, Event.FAULT_DETECTED): Transition(13, _S.FAULT_REACTION_ACTIVE),
    (_S.QUICK_STOP_ACTIVE, Event.FAULT_DETECTED): Transition(13, _S.FAULT_REACTION_ACTIVE),
    (_S.FAULT_REACTION_ACTIVE, Event.FAULT_REACTION_COMPLETE): Transition(14, _S.FAULT),
    (_S.FAULT, Command.FAULT_RESET): Transition(15, _S.SWITCH_ON_DISABLED),
    (_S.QUICK_STOP_ACTIVE, Command.ENABLE_OPERATION): Transition(16, _S.OPERATION_ENABLED),
}


def next_transition(state: DriveState, trigger: Trigger) -> Transition | None:
    """The transition ``trigger`` causes in ``state``; None when it is illegal there."""
    return TRANSITIONS.get((state, trigger))


# ---- master side: walking a drive to the wished power state -------------------
class Wish(Enum):
    """What the master wants of one drive's power stage."""

    ENABLED = "enabled"          # walk up to OPERATION_ENABLED
    DISABLED = "disabled"        # walk down to SWITCH_ON_DISABLED
    QUICK_STOP = "quick stop"    # quick stop if enabled, otherwise disable
    FAULT_RESET = "fault reset"  # leave FAULT by a bit-7 rising edge


# In the master table: "send the next half of the fault-reset edge".
_RESET_EDGE = -1

_W = Wish
_NR, _SOD, _RTSO = _S.NOT_READY_TO_SWITCH_ON, _S.SWITCH_ON_DISABLED, _S.READY_TO_SWITCH_ON
_SO, _OE, _QSA = _S.SWITCHED_ON, _S.OPERATION_ENABLED, _S.QUICK_STOP_ACTIVE
_FRA, _F = _S.FAULT_REACTION_ACTIVE, _S.FAULT
# The single master-side table: the controlword to send for (wish, state).
# Each entry moves the drive one standard transition towards the wish. A state
# of None (an undefined statusword) gets disable voltage, the safe word.
MASTER_TABLE: dict[tuple[Wish, DriveState | None], int] = {
    (_W.ENABLED, _NR): CW_DISABLE_VOLTAGE,
    (_W.ENABLED, _SOD): CW_SHUTDOWN,
    (_W.ENABLED, _RTSO): CW_SWITCH_ON,
    (_W.ENABLED, _SO): CW_ENABLE_OPERATION,
    (_W.ENABLED, _OE): CW_ENABLE_OPERATION,
    (_W.ENABLED, _QSA): CW_ENABLE_OPERATION,
    # A fault is never reset behind the user's back: that takes Wish.FAULT_RESET.
    (_W.ENABLED, _FRA): CW_DISABLE_VOLTAGE,
    (_W.ENABLED, _F): CW_DISABLE_VOLTAGE,
    (_W.ENABLED, None): CW_DISABLE_VOLTAGE,
    (_W.DISABLED, _NR): CW_DISABLE_VOLTAGE,
    (_W.DISABLED, _SOD): CW_DISABLE_VOLTAGE,
    (_W.DISABLED, _RTSO): CW_DISABLE_VOLTAGE,
    (_W.DISABLED, _SO): CW_SHUTDOWN,
    # Down the ladder one step at a time (5, 6, 7) rather than 9 in one go.
    (_W.DISABLED, _OE): CW_DISABLE_OPERATION,
    (_W.DISABLED, _QSA): CW_DISABLE_VOLTAGE,
    (_W.DISABLED, _FRA): CW_DISABLE_VOLTAGE,
    (_W.DISABLED, _F): CW_DISABLE_VOLTAGE,
    (_W.DISABLED, None): CW_DISABLE_VOLTAGE,
    (_W.QUICK_STOP, _NR): CW_QUICK_STOP,
    (_W.QUICK_STOP, _SOD): CW_QUICK_STOP,
    (_W.QUICK_STOP, _RTSO): CW_QUICK_STOP,
    (_W.QUICK_STOP, _SO): CW_QUICK_STOP,
    (_W.QUICK_STOP, _OE): CW_QUICK_STOP,
    (_W.QUICK_STOP, _QSA): CW_QUICK_STOP,
    (_W.QUICK_STOP, _FRA): CW_QUICK_STOP,
    (_W.QUICK_STOP, _F): CW_QUICK_STOP,
    (_W.QUICK_STOP, None): CW_DISABLE_VOLTAGE,
    # A reset asked of a drive that is not faulted leaves its power state alone.
    (_W.FAULT_RESET, _NR): CW_DISABLE_VOLTAGE,
    (_W.FAULT_RESET, _SOD): CW_DISABLE_VOLTAGE,
    (_W.FAULT_RESET, _RTSO): CW_SHUTDOWN,
    (_W.FAULT_RESET, _SO): CW_SWITCH_ON,
    (_W.FAULT_RESET, _OE): CW_ENABLE_OPERATION,
    (_W.FAULT_RESET, _QSA): CW_QUICK_STOP,
    # Bit 7 low while the reaction runs, so the edge can follow at once in FAULT.
    (_W.FAULT_RESET, _FRA): CW_DISABLE_VOLTAGE,
    (_W.FAULT_RESET, _F): _RESET_EDGE,
    (_W.FAULT_RESET, None): CW_DISABLE_VOLTAGE,
}

# The states in which a wish counts as fulfilled.
WISH_REACHED: dict[Wish, frozenset[DriveState]] = {
    Wish.ENABLED: frozenset({_OE}),
    Wish.DISABLED: frozenset({_SOD}),
    Wish.QUICK_STOP: frozenset({_QSA, _SOD}),
    Wish.FAULT_RESET: frozenset({_NR, _SOD, _RTSO, _SO, _OE, _QSA}),
}


def wish_reached(wish: Wish, state: DriveState | None) -> bool:
    """True when a drive in ``state`` already is where ``wish`` leads."""
    return state in WISH_REACHED[wish]


class Cia402Master:
    """The master's side of one axis: the controlword to send each cycle.

    Stateless except for the last word sent, which is what makes the fault
    reset a true rising edge: in FAULT it alternates bit 7 low and high, so a
    drive whose fault cause persists gets a fresh reset attempt every second
    cycle (``reset_edges`` counts them for MC_Reset's give-up logic).
    """

    __slots__ = ("_last", "reset_edges")

    def __init__(self) -> None:
        self._last = CW_DISABLE_VOLTAGE
        self.reset_edges = 0

    @property
    def last_controlword(self) -> int:
        return self._last

    def controlword(self, state: DriveState | None, wish: Wish) -> int:
        """The controlword that moves a drive in ``state`` one step towards ``wish``."""
        cw = MASTER_TABLE[(wish, state)]
        if cw == _RESET_EDGE:
            if self._last & CW_BIT_FAULT_RESET:
                cw = CW_DISABLE_VOLTAGE
            else:
                cw = CW_FAULT_RESET
                self.reset_edges += 1
        self._last = cw
        return cw


# ---- drive error codes (object 603Fh) -------------------------------------------
ERR_NONE = 0x0000
ERR_COMM_WATCHDOG = 0x8130       # life guard / heartbeat: process data stopped arriving
ERR_FOLLOWING_ERROR = 0x8611     # position following error beyond its window
ERR_POWER_SECTION = 0x5400       # power stage fault
ERR_MODE_NOT_SUPPORTED = 0x6320  # parameter error: mode of operation not supported

ERROR_TEXTS: dict[int, str] = {
    ERR_NONE: "no error",
    ERR_COMM_WATCHDOG: "communication watchdog: process data stopped arriving",
    ERR_FOLLOWING_ERROR: "following error beyond its window",
    ERR_POWER_SECTION: "power section fault",
    ERR_MODE_NOT_SUPPORTED: "mode of operation not supported (only CSP, mode 8)",
}


def error_text(code: int) -> str:
    """A drive error code as text: the code in hex and, when known, what it means."""
    known = ERROR_TEXTS.get(code)
    return f"0x{code:04X} {known}" if known is not None else f"0x{code:04X} drive error"


def axis_error_text(axis: int, code: int) -> str:
    """The error of the drive at 0-based index ``axis``, named 1-based: 'A3: 0x8611 ...'."""
    return f"A{axis + 1}: {error_text(code)}"
