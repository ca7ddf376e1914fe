"""The drive-side transition table and the simulated drive against CiA 402:
every (state, trigger) pair, legal and illegal."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from er50hmi.fieldbus.cia402 import (
    TRANSITIONS,
    Command,
    DriveState,
    Event,
    Transition,
    next_transition,
    state_of,
)
from er50hmi.fieldbus.simdrive import SimDrive, SimDriveParams

S = DriveState
C = Command
E = Event

# CiA 402 transitions 1-16 (quick stop option code 6), written from the standard.
STANDARD: dict[tuple[DriveState, Command | Event], tuple[int, DriveState]] = {
    (S.NOT_READY_TO_SWITCH_ON, E.INIT_COMPLETE): (1, S.SWITCH_ON_DISABLED),
    (S.SWITCH_ON_DISABLED, C.SHUTDOWN): (2, S.READY_TO_SWITCH_ON),
    (S.READY_TO_SWITCH_ON, C.SWITCH_ON): (3, S.SWITCHED_ON),
    (S.READY_TO_SWITCH_ON, C.ENABLE_OPERATION): (3, S.SWITCHED_ON),
    (S.SWITCHED_ON, C.ENABLE_OPERATION): (4, S.OPERATION_ENABLED),
    (S.OPERATION_ENABLED, C.DISABLE_OPERATION): (5, S.SWITCHED_ON),
    (S.SWITCHED_ON, C.SHUTDOWN): (6, S.READY_TO_SWITCH_ON),
    (S.READY_TO_SWITCH_ON, C.QUICK_STOP): (7, S.SWITCH_ON_DISABLED),
    (S.READY_TO_SWITCH_ON, C.DISABLE_VOLTAGE): (7, S.SWITCH_ON_DISABLED),
    (S.OPERATION_ENABLED, C.SHUTDOWN): (8, S.READY_TO_SWITCH_ON),
    (S.OPERATION_ENABLED, C.DISABLE_VOLTAGE): (9, S.SWITCH_ON_DISABLED),
    (S.SWITCHED_ON, C.DISABLE_VOLTAGE): (10, S.SWITCH_ON_DISABLED),
    (S.SWITCHED_ON, C.QUICK_STOP): (10, S.SWITCH_ON_DISABLED),
    (S.OPERATION_ENABLED, C.QUICK_STOP): (11, S.QUICK_STOP_ACTIVE),
    (S.QUICK_STOP_ACTIVE, C.DISABLE_VOLTAGE): (12, S.SWITCH_ON_DISABLED),
    **{(s, E.FAULT_DETECTED): (13, S.FAULT_REACTION_ACTIVE)
       for s in (S.NOT_READY_TO_SWITCH_ON, S.SWITCH_ON_DISABLED, S.READY_TO_SWITCH_ON,
                 S.SWITCHED_ON, S.OPERATION_ENABLED, S.QUICK_STOP_ACTIVE)},
    (S.FAULT_REACTION_ACTIVE, E.FAULT_REACTION_COMPLETE): (14, S.FAULT),
    (S.FAULT, C.FAULT_RESET): (15, S.SWITCH_ON_DISABLED),
    (S.QUICK_STOP_ACTIVE, C.ENABLE_OPERATION): (16, S.OPERATION_ENABLED),
}

COMMANDS = list(Command)  # the alias DISABLE_OPERATION is SWITCH_ON
TRIGGERS: list[Command | Event] = [*COMMANDS, *Event]
PAIRS = [(s, t) for s in S for t in TRIGGERS]


def _id(pair: tuple[DriveState, Command | Event]) -> str:
    return f"{pair[0].name}-{pair[1].name}"


@pytest.mark.parametrize("pair", PAIRS, ids=[_id(p) for p in PAIRS])
def test_table_pair(pair: tuple[DriveState, Command | Event]) -> None:
    expected = STANDARD.get(pair)
    got = next_transition(*pair)
    if expected is None:
        assert got is None, "illegal request must not move the drive"
    else:
        assert got == Transition(*expected)


def test_table_holds_nothing_else() -> None:
    assert set(TRANSITIONS) == set(STANDARD)
    assert {t.number for t in TRANSITIONS.values()} == set(range(1, 17))


# One controlword per command; all have bit 7 low except the reset, and every
# drive_in() state was reached with bit 7 low, so 0x80 is a true rising edge.
WORD = {C.DISABLE_VOLTAGE: 0x00, C.QUICK_STOP: 0x02, C.SHUTDOWN: 0x06, C.SWITCH_ON: 0x07,
        C.ENABLE_OPERATION: 0x0F, C.FAULT_RESET: 0x80}
DRIVE_PAIRS = [(s, c) for s in S for c in COMMANDS]


@pytest.mark.parametrize("pair", DRIVE_PAIRS, ids=[_id(p) for p in DRIVE_PAIRS])
def test_simulated_drive_obeys_the_table(pair: tuple[DriveState, Command],
                                         make_drive: Callable[..., SimDrive]) -> None:
    state, command = pair
    d = make_drive(state)
    d.step(WORD[command], 8, d.position_actual, 0.001)
    if state is S.FAULT_REACTION_ACTIVE:
        # The reaction completes on its own in one cycle, whatever is commanded.
        expected = S.FAULT
    else:
        legal = STANDARD.get((state, command))
        expected = legal[1] if legal else state
    assert d.state is expected
    assert state_of(d.statusword) is expected


@pytest.mark.parametrize("state", [s for s in S if s not in (
    S.NOT_READY_TO_SWITCH_ON, S.FAULT_REACTION_ACTIVE, S.FAULT)])
def test_a_detected_fault_leads_to_fault_reaction_from(
        state: DriveState, make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(state)
    d.inject_fault(0x5400)
    d.step(0x0F, 8, d.position_actual, 0.001)
    assert d.state is S.FAULT_REACTION_ACTIVE
    assert d.error_code == 0x5400
    d.step(0x0F, 8, d.position_actual, 0.001)
    assert d.state is S.FAULT
    assert d.error_code == 0x5400


def test_a_fault_during_init_waits_for_init_then_reacts(a1_params: SimDriveParams) -> None:
    d = SimDrive(SimDriveParams(**{**a1_params.__dict__, "init_cycles": 2}))
    d.inject_fault(0x5400)
    states = []
    for _ in range(4):
        d.step(0, 8, d.position_actual, 0.001)
        states.append(d.state)
    assert states == [S.NOT_READY_TO_SWITCH_ON, S.SWITCH_ON_DISABLED,
                      S.FAULT_REACTION_ACTIVE, S.FAULT]


def test_a_second_fault_keeps_the_first_code(make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.FAULT)
    d.inject_fault(0x8611)
    d.step(0x00, 8, d.position_actual, 0.001)
    assert d.state is S.FAULT
    assert d.error_code == 0x5400


def test_power_up_is_not_ready_then_switch_on_disabled(a1_params: SimDriveParams) -> None:
    d = SimDrive(a1_params)
    assert d.state is S.NOT_READY_TO_SWITCH_ON
    assert d.statusword == 0x0000
    d.step(0x0F, 8, d.position_actual, 0.001)  # commands are ignored while initialising
    assert d.state is S.SWITCH_ON_DISABLED
    assert d.statusword == 0x0250  # switch on disabled, voltage enabled, remote


def test_not_ready_ignores_commands_for_its_init_cycles(a1_params: SimDriveParams) -> None:
    d = SimDrive(SimDriveParams(**{**a1_params.__dict__, "init_cycles": 3}))
    for word in (0x06, 0x80):
        d.step(word, 8, d.position_actual, 0.001)
        assert d.state is S.NOT_READY_TO_SWITCH_ON
    d.step(0x06, 8, d.position_actual, 0.001)
    assert d.state is S.SWITCH_ON_DISABLED


class TestFaultReset:
    def test_rising_edge_resets(self, make_drive: Callable[..., SimDrive]) -> None:
        d = make_drive(S.FAULT)
        d.step(0x80, 8, d.position_actual, 0.001)
        assert d.state is S.SWITCH_ON_DISABLED
        assert d.error_code == 0

    def test_held_high_does_not_reset(self, make_drive: Callable[..., SimDrive]) -> None:
        d = make_drive(S.FAULT_REACTION_ACTIVE)
        d.step(0x80, 8, d.position_actual, 0.001)  # edge swallowed by the reaction cycle
        assert d.state is S.FAULT
        for _ in range(5):
            d.step(0x80, 8, d.position_actual, 0.001)
            assert d.state is S.FAULT
        d.step(0x00, 8, d.position_actual, 0.001)
        d.step(0x80, 8, d.position_actual, 0.001)
        assert d.state is S.SWITCH_ON_DISABLED

    def test_edge_with_shutdown_bits_resets_then_shuts_down(
            self, make_drive: Callable[..., SimDrive]) -> None:
        d = make_drive(S.FAULT)
        d.step(0x86, 8, d.position_actual, 0.001)
        assert d.state is S.SWITCH_ON_DISABLED
        d.step(0x86, 8, d.position_actual, 0.001)  # bit 7 held: read as shutdown
        assert d.state is S.READY_TO_SWITCH_ON

    def test_persistent_cause_refuses_reset_until_cleared(
            self, make_drive: Callable[..., SimDrive]) -> None:
        d = make_drive(S.OPERATION_ENABLED)
        d.inject_fault(0x5400, persistent=True)
        hold_words = [0x0F, 0x00, 0x80, 0x00, 0x80]
        for word in hold_words:
            d.step(word, 8, d.position_actual, 0.001)
        assert d.state is S.FAULT
        d.clear_fault_cause()
        d.step(0x00, 8, d.position_actual, 0.001)
        d.step(0x80, 8, d.position_actual, 0.001)
        assert d.state is S.SWITCH_ON_DISABLED
