"""The PLCopen axis and group state machines: every legal transition and the
illegal ones (no entry: the worker rejects the command with illegal_reason)."""

from __future__ import annotations

import itertools

import pytest

from er50hmi.motion import plcopen
from er50hmi.motion.plcopen import (
    AXIS_TABLE,
    GROUP_TABLE,
    MotionEvent,
    axis_next,
    group_next,
    illegal_reason,
)
from er50hmi.motion.status import AxisState, GroupState

A, G, E = AxisState, GroupState, MotionEvent


@pytest.mark.parametrize(("key", "nxt"), list(AXIS_TABLE.items()),
                         ids=[f"{s.value}-{e.name}" for s, e in AXIS_TABLE])
def test_axis_table_entry_is_legal(key: tuple[AxisState, MotionEvent], nxt: AxisState) -> None:
    assert axis_next(*key) is nxt


@pytest.mark.parametrize(("key", "nxt"), list(GROUP_TABLE.items()),
                         ids=[f"{s.value}-{e.name}" for s, e in GROUP_TABLE])
def test_group_table_entry_is_legal(key: tuple[GroupState, MotionEvent],
                                    nxt: GroupState) -> None:
    assert group_next(*key) is nxt


def test_every_pair_without_an_entry_is_illegal() -> None:
    for s, e in itertools.product(AxisState, MotionEvent):
        if (s, e) not in AXIS_TABLE:
            assert axis_next(s, e) is None, (s, e)
    for s, e in itertools.product(GroupState, MotionEvent):
        if (s, e) not in GROUP_TABLE:
            assert group_next(s, e) is None, (s, e)


@pytest.mark.parametrize(("state", "event"), [
    (G.DISABLED, E.MOVE),
    (G.DISABLED, E.JOG),
    (G.DISABLED, E.HOME),
    (G.MOVING, E.JOG),
    (G.MOVING, E.HOME),
    (G.MOVING, E.POWER_OFF),
    (G.HOMING, E.MOVE),
    (G.STOPPING, E.MOVE),
    (G.STOPPING, E.JOG),
    (G.ERROR_STOP, E.MOVE),
    (G.ERROR_STOP, E.POWER_ON),
    (G.STANDBY, E.RESET_POWERED),
])
def test_sample_of_illegal_group_pairs(state: GroupState, event: MotionEvent) -> None:
    assert group_next(state, event) is None


@pytest.mark.parametrize(("state", "event"), [
    (A.DISABLED, E.MOVE),
    (A.DISABLED, E.JOG),
    (A.HOMING, E.MOVE),
    (A.STOPPING, E.MOVE),
    (A.STOPPING, E.JOG),
    (A.ERROR_STOP, E.MOVE),
    (A.ERROR_STOP, E.POWER_ON),
    (A.CONTINUOUS_MOTION, E.HOME),
])
def test_sample_of_illegal_axis_pairs(state: AxisState, event: MotionEvent) -> None:
    assert axis_next(state, event) is None


def test_every_state_can_reach_error_stop_and_error_stop_only_leaves_by_reset() -> None:
    for s in AxisState:
        assert axis_next(s, E.ERROR) is A.ERROR_STOP
    for s in GroupState:
        assert group_next(s, E.ERROR) is G.ERROR_STOP
    leave = {e for (s, e), n in GROUP_TABLE.items() if s is G.ERROR_STOP and n is not s}
    assert leave == {E.RESET_POWERED, E.RESET_UNPOWERED}
    assert group_next(G.ERROR_STOP, E.RESET_POWERED) is G.STANDBY
    assert group_next(G.ERROR_STOP, E.RESET_UNPOWERED) is G.DISABLED


def test_the_tables_name_only_known_states() -> None:
    for (s, e), n in AXIS_TABLE.items():
        assert isinstance(s, AxisState) and isinstance(e, MotionEvent) and isinstance(n, A)
    for (s, e), n in GROUP_TABLE.items():
        assert isinstance(s, GroupState) and isinstance(e, MotionEvent) and isinstance(n, G)
    # Every state has at least one way out of it or a self loop.
    assert {s for s, _ in AXIS_TABLE} == set(AxisState)
    assert {s for s, _ in GROUP_TABLE} == set(GroupState)


@pytest.mark.parametrize(("state", "hint"), [
    (G.DISABLED, "switch the power on first"),
    (G.MOVING, "wait until the robot stands still, or stop it"),
    (G.HOMING, "wait until homing is done, or stop it"),
    (G.STOPPING, "release the stop first"),
    (G.ERROR_STOP, "reset the error first"),
])
def test_illegal_reason_names_event_state_and_the_way_out(state: GroupState, hint: str) -> None:
    text = illegal_reason(state, E.MOVE)
    assert text == f"discrete motion is not allowed in {state.value}: {hint}"


def test_illegal_reason_in_standby_has_no_hint() -> None:
    assert illegal_reason(G.STANDBY, E.RESET_POWERED) == \
        "reset (powered) is not allowed in GroupStandby"


def test_illegal_reason_covers_every_group_state() -> None:
    for s in GroupState:
        for e in MotionEvent:
            text = plcopen.illegal_reason(s, e)
            assert e.value in text and s.value in text
