"""The master-side helper: one table entry per (wish, state), each moving a real
simulated drive one standard transition towards the wish."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from er50hmi.fieldbus.cia402 import (
    MASTER_TABLE,
    Cia402Master,
    DriveState,
    Wish,
    state_of,
    wish_reached,
)
from er50hmi.fieldbus.simdrive import SimDrive

S = DriveState
W = Wish

# Where one cycle of the master's word takes a drive, written out per wish.
NEXT: dict[Wish, dict[DriveState, DriveState]] = {
    W.ENABLED: {
        S.NOT_READY_TO_SWITCH_ON: S.NOT_READY_TO_SWITCH_ON,
        S.SWITCH_ON_DISABLED: S.READY_TO_SWITCH_ON,
        S.READY_TO_SWITCH_ON: S.SWITCHED_ON,
        S.SWITCHED_ON: S.OPERATION_ENABLED,
        S.OPERATION_ENABLED: S.OPERATION_ENABLED,
        S.QUICK_STOP_ACTIVE: S.OPERATION_ENABLED,
        S.FAULT_REACTION_ACTIVE: S.FAULT,
        S.FAULT: S.FAULT,  # never an automatic reset
    },
    W.DISABLED: {
        S.NOT_READY_TO_SWITCH_ON: S.NOT_READY_TO_SWITCH_ON,
        S.SWITCH_ON_DISABLED: S.SWITCH_ON_DISABLED,
        S.READY_TO_SWITCH_ON: S.SWITCH_ON_DISABLED,
        S.SWITCHED_ON: S.READY_TO_SWITCH_ON,
        S.OPERATION_ENABLED: S.SWITCHED_ON,
        S.QUICK_STOP_ACTIVE: S.SWITCH_ON_DISABLED,
        S.FAULT_REACTION_ACTIVE: S.FAULT,
        S.FAULT: S.FAULT,
    },
    W.QUICK_STOP: {
        S.NOT_READY_TO_SWITCH_ON: S.NOT_READY_TO_SWITCH_ON,
        S.SWITCH_ON_DISABLED: S.SWITCH_ON_DISABLED,
        S.READY_TO_SWITCH_ON: S.SWITCH_ON_DISABLED,
        S.SWITCHED_ON: S.SWITCH_ON_DISABLED,
        S.OPERATION_ENABLED: S.QUICK_STOP_ACTIVE,
        S.QUICK_STOP_ACTIVE: S.QUICK_STOP_ACTIVE,
        S.FAULT_REACTION_ACTIVE: S.FAULT,
        S.FAULT: S.FAULT,
    },
    W.FAULT_RESET: {
        S.NOT_READY_TO_SWITCH_ON: S.NOT_READY_TO_SWITCH_ON,
        S.SWITCH_ON_DISABLED: S.SWITCH_ON_DISABLED,
        S.READY_TO_SWITCH_ON: S.READY_TO_SWITCH_ON,
        S.SWITCHED_ON: S.SWITCHED_ON,
        S.OPERATION_ENABLED: S.OPERATION_ENABLED,
        S.QUICK_STOP_ACTIVE: S.QUICK_STOP_ACTIVE,
        S.FAULT_REACTION_ACTIVE: S.FAULT,
        S.FAULT: S.SWITCH_ON_DISABLED,
    },
}
CASES = [(w, s) for w in W for s in S]


def test_table_covers_every_wish_and_state() -> None:
    assert set(MASTER_TABLE) == {(w, s) for w in W for s in [*S, None]}


@pytest.mark.parametrize("case", CASES, ids=[f"{w.name}-{s.name}" for w, s in CASES])
def test_one_cycle_moves_one_step(case: tuple[Wish, DriveState],
                                  make_drive: Callable[..., SimDrive]) -> None:
    wish, state = case
    d = make_drive(state)
    master = Cia402Master()
    cw = master.controlword(state_of(d.statusword), wish)
    d.step(cw, 8, d.position_actual, 0.001)
    assert d.state is NEXT[wish][state]


@pytest.mark.parametrize("wish", list(W))
def test_undefined_statusword_gets_a_word_without_enable_voltage(wish: Wish) -> None:
    assert Cia402Master().controlword(None, wish) == 0x00


def _run(d: SimDrive, master: Cia402Master, wish: Wish, max_cycles: int = 20
         ) -> list[DriveState]:
    seen = []
    for _ in range(max_cycles):
        if wish_reached(wish, d.state):
            break
        d.step(master.controlword(state_of(d.statusword), wish), 8, d.position_actual, 0.001)
        seen.append(d.state)
    return seen


def test_enable_then_disable_walks_the_ladder(make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.SWITCH_ON_DISABLED)
    m = Cia402Master()
    assert _run(d, m, W.ENABLED) == [S.READY_TO_SWITCH_ON, S.SWITCHED_ON, S.OPERATION_ENABLED]
    assert _run(d, m, W.DISABLED) == [S.SWITCHED_ON, S.READY_TO_SWITCH_ON,
                                      S.SWITCH_ON_DISABLED]


def test_quick_stop_and_back(make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.OPERATION_ENABLED)
    m = Cia402Master()
    assert _run(d, m, W.QUICK_STOP) == [S.QUICK_STOP_ACTIVE]
    assert _run(d, m, W.ENABLED) == [S.OPERATION_ENABLED]
    _run(d, m, W.QUICK_STOP)
    assert _run(d, m, W.DISABLED) == [S.SWITCH_ON_DISABLED]


def test_reset_from_fault_then_enable(make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.FAULT)
    m = Cia402Master()
    assert _run(d, m, W.FAULT_RESET) == [S.SWITCH_ON_DISABLED]
    assert m.reset_edges == 1
    assert _run(d, m, W.ENABLED) == [S.READY_TO_SWITCH_ON, S.SWITCHED_ON, S.OPERATION_ENABLED]


def test_reset_edge_is_low_one_cycle_then_high(make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.OPERATION_ENABLED)
    d.inject_fault(0x5400, persistent=True)
    m = Cia402Master()
    words = []
    for _ in range(8):
        cw = m.controlword(state_of(d.statusword), W.FAULT_RESET)
        words.append(cw)
        d.step(cw, 8, d.position_actual, 0.001)
    # OE, then the reaction cycle (bit 7 low), then edges every second cycle in FAULT.
    assert words == [0x0F, 0x00, 0x80, 0x00, 0x80, 0x00, 0x80, 0x00]
    assert m.reset_edges == 3
    assert d.state is S.FAULT
    d.clear_fault_cause()
    for _ in range(2):
        d.step(m.controlword(state_of(d.statusword), W.FAULT_RESET), 8, d.position_actual,
               0.001)
    assert d.state is S.SWITCH_ON_DISABLED
    assert m.reset_edges == 4


def test_reset_after_a_word_with_bit7_high_starts_low() -> None:
    m = Cia402Master()
    assert m.controlword(S.FAULT, W.FAULT_RESET) == 0x80
    assert m.controlword(S.FAULT, W.FAULT_RESET) == 0x00
    assert m.last_controlword == 0x00


@pytest.mark.parametrize(("wish", "reached"), [
    (W.ENABLED, {S.OPERATION_ENABLED}),
    (W.DISABLED, {S.SWITCH_ON_DISABLED}),
    (W.QUICK_STOP, {S.QUICK_STOP_ACTIVE, S.SWITCH_ON_DISABLED}),
    (W.FAULT_RESET, set(S) - {S.FAULT, S.FAULT_REACTION_ACTIVE}),
])
def test_wish_reached(wish: Wish, reached: set[DriveState]) -> None:
    for s in S:
        assert wish_reached(wish, s) is (s in reached)
    assert not wish_reached(wish, None)
