"""Statusword and controlword encoding against the CiA 402 bit definitions."""

from __future__ import annotations

import pytest

from er50hmi.fieldbus import cia402
from er50hmi.fieldbus.cia402 import Command, DriveState, command_of, drive_command, state_of

S = DriveState

# The standard's state table: (mask, value) on bits 0, 1, 2, 3, 5, 6.
STANDARD_STATES = [
    (0x4F, 0x00, S.NOT_READY_TO_SWITCH_ON),
    (0x4F, 0x40, S.SWITCH_ON_DISABLED),
    (0x6F, 0x21, S.READY_TO_SWITCH_ON),
    (0x6F, 0x23, S.SWITCHED_ON),
    (0x6F, 0x27, S.OPERATION_ENABLED),
    (0x6F, 0x07, S.QUICK_STOP_ACTIVE),
    (0x4F, 0x0F, S.FAULT_REACTION_ACTIVE),
    (0x4F, 0x08, S.FAULT),
]


def test_every_statusword_decodes_as_the_standard_masks_say() -> None:
    for sw in range(0x10000):
        matches = [s for mask, value, s in STANDARD_STATES if sw & mask == value]
        assert len(matches) <= 1
        assert state_of(sw) is (matches[0] if matches else None), hex(sw)


@pytest.mark.parametrize("state", list(S))
def test_encoded_state_decodes_back_whatever_the_flags(state: DriveState) -> None:
    for flags in range(1 << 7):
        kw = dict(zip(("voltage_enabled", "warning", "remote", "target_reached",
                       "internal_limit", "csp_following", "following_error"),
                      (bool(flags >> b & 1) for b in range(7)), strict=True))
        sw = cia402.encode_statusword(state, **kw)
        decoded = cia402.decode_statusword(sw)
        assert decoded.state is state
        for name, value in kw.items():
            assert getattr(decoded, name) is value


def test_quick_stop_bit_is_low_only_while_quick_stopping() -> None:
    for state in (S.READY_TO_SWITCH_ON, S.SWITCHED_ON, S.OPERATION_ENABLED):
        assert cia402.state_bits(state) & cia402.SW_QUICK_STOP
    assert not cia402.state_bits(S.QUICK_STOP_ACTIVE) & cia402.SW_QUICK_STOP


@pytest.mark.parametrize(("flag", "bit"), [
    ("voltage_enabled", 4), ("warning", 7), ("remote", 9), ("target_reached", 10),
    ("internal_limit", 11), ("csp_following", 12), ("following_error", 13)])
def test_flag_bit_positions(flag: str, bit: int) -> None:
    off = {"voltage_enabled": False, "remote": False}
    base = cia402.encode_statusword(S.FAULT, **off)
    with_flag = cia402.encode_statusword(S.FAULT, **{**off, flag: True})
    assert with_flag ^ base == 1 << bit


def _standard_command(cw: int) -> Command:
    # The standard's command table with its "x" (don't care) bits, bits 7,3,2,1,0.
    if cw & 0x80:
        return Command.FAULT_RESET
    found = []
    if cw & 0x87 == 0x06:
        found.append(Command.SHUTDOWN)
    if cw & 0x8F == 0x07:
        found.append(Command.SWITCH_ON)
    if cw & 0x8F == 0x0F:
        found.append(Command.ENABLE_OPERATION)
    if cw & 0x82 == 0x00:
        found.append(Command.DISABLE_VOLTAGE)
    if cw & 0x86 == 0x02:
        found.append(Command.QUICK_STOP)
    assert len(found) == 1, hex(cw)
    return found[0]


def test_every_controlword_decodes_as_the_standard_table_says() -> None:
    for cw in range(0x10000):
        assert command_of(cw) is _standard_command(cw & 0xFF), hex(cw)


@pytest.mark.parametrize(("word", "command"), [
    (cia402.CW_SHUTDOWN, Command.SHUTDOWN),
    (cia402.CW_SWITCH_ON, Command.SWITCH_ON),
    (cia402.CW_ENABLE_OPERATION, Command.ENABLE_OPERATION),
    (cia402.CW_DISABLE_VOLTAGE, Command.DISABLE_VOLTAGE),
    (cia402.CW_QUICK_STOP, Command.QUICK_STOP),
    (cia402.CW_DISABLE_OPERATION, Command.DISABLE_OPERATION),
    (cia402.CW_FAULT_RESET, Command.FAULT_RESET),
])
def test_named_words(word: int, command: Command) -> None:
    assert command_of(word) is command


def test_disable_operation_is_the_switch_on_pattern() -> None:
    assert Command.DISABLE_OPERATION is Command.SWITCH_ON
    assert cia402.CW_DISABLE_OPERATION == cia402.CW_SWITCH_ON == 0x07


def test_fault_reset_acts_on_the_rising_edge_only() -> None:
    assert drive_command(0x80, 0x00) is Command.FAULT_RESET
    assert drive_command(0x86, 0x06) is Command.FAULT_RESET
    # Held high: the other bits are read as if bit 7 were clear.
    assert drive_command(0x80, 0x80) is Command.DISABLE_VOLTAGE
    assert drive_command(0x86, 0x80) is Command.SHUTDOWN
    assert drive_command(0x8F, 0x8F) is Command.ENABLE_OPERATION
    # Falling edge: an ordinary command.
    assert drive_command(0x06, 0x80) is Command.SHUTDOWN


def test_error_texts_name_the_axis_one_based() -> None:
    assert cia402.error_text(0x8611) == "0x8611 following error beyond its window"
    assert cia402.error_text(0x1234) == "0x1234 drive error"
    assert cia402.axis_error_text(2, 0x8130).startswith("A3: 0x8130 communication watchdog")
