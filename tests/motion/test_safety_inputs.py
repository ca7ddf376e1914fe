"""Safety inputs read from mapped digital inputs on the simulated cell: the
E-stop chain (open -> the latched category-1 stop of the button), the
three-position enabling device (MANUAL motion needs its middle position as well
as the hold-to-run lease; released or pushed through -> stop) and the mode key
(the mode follows it). Unmapped, nothing changes (the other motion tests)."""

from __future__ import annotations

from collections.abc import Sequence

import pytest

from er50hmi.motion import commands as c
from er50hmi.motion import process
from er50hmi.motion.cell import Cell
from er50hmi.motion.safety_inputs import SafetyInputMap, SafetyInputs
from er50hmi.motion.status import AxisState, ErrorKind, GroupState, ReplyKind

from .helpers import (
    AUTOMATIC,
    MANUAL,
    Q_GENERAL,
    done,
    expect,
    held,
    power_on,
    wait_status,
)

FAR = (-40.0, 10.0, 60.0, -30.0, 80.0, -60.0)
CHAIN, EN_A, EN_B, PANIC, KEY = 1, 2, 3, 4, 5
MAPPING = SafetyInputMap(estop_chain=CHAIN, enabling=(EN_A, EN_B), enabling_panic=PANIC,
                         mode_key=KEY)


@pytest.fixture
def mapped(monkeypatch: pytest.MonkeyPatch):
    """cell(mapping, inputs_on, mode, sim_time): a cell whose worker maps the safety
    inputs, with the given DI channels on from the first cycle."""

    def make(mapping: SafetyInputMap = MAPPING, inputs_on: Sequence[int] = (CHAIN, KEY),
             mode: c.OperatingMode = AUTOMATIC, sim_time: bool = True) -> Cell:
        original = process.build_worker

        def build(*args: object, **kwargs: object) -> object:
            worker = original(*args, **kwargs)
            worker.use_safety_inputs(mapping)
            for ch in inputs_on:
                worker.bus.set_digital_input(ch, True)
            return worker

        monkeypatch.setattr(process, "build_worker", build)
        return Cell(transport="thread", sim_time=sim_time, mode=mode,
                    initial_joints_deg=Q_GENERAL)

    return make


def set_input(cell: Cell, channel: int, on: bool) -> None:
    """Drive a DI; the worker acts on it in its next cycle (the reply comes with the
    cycle whose exchange read it)."""
    done(cell, c.SetInput(channel=channel, on=on))


# ---- the E-stop chain -------------------------------------------------------------------
def test_opening_the_chain_stops_and_latches_like_the_button(mapped) -> None:
    with mapped() as cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=30.0))
        wait_status(cell, lambda s: s.progress > 0.2, what="20 %")
        set_input(cell, CHAIN, False)
        failed = cell.wait(move)
        st = wait_status(cell, lambda s: not s.braking and not s.powered, 5.0, "drives off")
        refused_power = cell.call(c.Power(on=True))
        refused_reset = cell.call(c.Reset())
        set_input(cell, CHAIN, True)
        closed = wait_status(cell, lambda s: s.estop_chain == "closed", 5.0, "closed")
        reset = cell.call(c.Reset())
        after = cell.status()
        events = cell.events()
    expect(failed, ReplyKind.FAILED, "E-stop chain (DI1) is open")
    assert st.estop_latched and st.error_kind is ErrorKind.EMERGENCY_STOP
    assert st.estop_chain == "open" and st.group_state is GroupState.ERROR_STOP
    assert all(a is AxisState.ERROR_STOP for a in st.axis_states)
    expect(refused_power, ReplyKind.REJECTED, "latched")
    expect(refused_reset, ReplyKind.REJECTED, "chain is open")
    assert closed.estop_latched and closed.estop_chain == "closed"  # closing does not unlatch
    expect(reset, ReplyKind.DONE)
    assert not after.estop_latched and after.group_state is GroupState.DISABLED
    assert any(e.code == "estop" and "E-stop chain (DI1)" in e.message for e in events)


def test_an_open_chain_at_start_is_latched_at_once(mapped) -> None:
    with mapped(inputs_on=(KEY,)) as cell:
        st = wait_status(cell, lambda s: s.estop_latched, 5.0, "latched")
        refused = cell.call(c.Power(on=True))
    assert st.estop_chain == "open"
    expect(refused, ReplyKind.REJECTED, "emergency stop")


def test_without_a_mapping_the_inputs_mean_nothing() -> None:
    with Cell(transport="thread", sim_time=True, mode=AUTOMATIC,
              initial_joints_deg=Q_GENERAL) as cell:
        power_on(cell)
        st = cell.status()
        reply = cell.call(c.MoveJ(joints_deg=FAR, speed_percent=50.0))
    assert st.estop_chain == st.enabling_device == st.mode_key == ""
    expect(reply, ReplyKind.DONE)


# ---- the enabling device ----------------------------------------------------------------------
def test_manual_motion_needs_the_enabling_device_in_its_middle_position(mapped) -> None:
    with mapped(inputs_on=(CHAIN,), mode=MANUAL, sim_time=False) as cell:
        power_on(cell)
        with held(cell):
            st = cell.status()
            refused = cell.call(c.JogJoint(axis=1, direction=1))
            set_input(cell, EN_A, True)
            set_input(cell, EN_B, True)
            middle = wait_status(cell, lambda s: s.enabling_device == "middle", 2.0, "middle")
            jog = cell.call(c.JogJoint(axis=1, direction=1), 2.0)
            cell.keep_alive(0.1)
            set_input(cell, EN_B, False)  # let go: the contacts open (one first)
            stopped = wait_status(cell, lambda s: s.group_state is GroupState.STANDBY, 3.0,
                                  "jog stopped")
            events = cell.events()
    assert st.enabling_device == "released" and not st.lease_alive
    expect(refused, ReplyKind.REJECTED, "middle position", "released")
    assert middle.enabling_device == "middle" and middle.lease_alive
    assert jog.kind is not ReplyKind.REJECTED
    assert stopped.enabling_device == "discrepancy" and not stopped.error
    assert any(e.code == "lease" and "enabling device discrepancy: jog stopping" in e.message
               for e in events)


def test_releasing_the_device_pauses_a_manual_move_on_its_path(mapped) -> None:
    with mapped(inputs_on=(CHAIN, EN_A, EN_B), mode=MANUAL, sim_time=False) as cell:
        power_on(cell)
        with held(cell):
            move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=20.0))
            wait_status(cell, lambda s: s.progress > 0.05, 10.0, "moving")
            set_input(cell, EN_A, False)
            set_input(cell, EN_B, False)
            st = wait_status(cell, lambda s: s.paused and s.tcp_speed_mm_s == 0.0, 3.0,
                             "paused")
            refused = cell.call(c.Resume())
            done(cell, c.Abort())
            cell.wait(move, 5.0)
    assert st.pause_reason.value == "lease" and not st.error
    expect(refused, ReplyKind.REJECTED, "middle position")


def test_pushing_the_device_through_stops_a_manual_move(mapped) -> None:
    with mapped(inputs_on=(CHAIN, EN_A, EN_B), mode=MANUAL, sim_time=False) as cell:
        power_on(cell)
        with held(cell):
            move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=20.0))
            wait_status(cell, lambda s: s.progress > 0.05, 10.0, "moving")
            set_input(cell, PANIC, True)
            failed = cell.wait(move, 5.0)
            st = wait_status(cell, lambda s: not s.braking, 3.0, "braked")
    expect(failed, ReplyKind.FAILED, "pushed through")
    assert st.error_kind is ErrorKind.SAFETY_INPUT and st.enabling_device == "panic"
    assert st.group_state is GroupState.ERROR_STOP and not st.estop_latched


def test_automatic_ignores_the_enabling_device(mapped) -> None:
    with mapped(inputs_on=(CHAIN, KEY)) as cell:
        power_on(cell)
        reply = cell.call(c.MoveJ(joints_deg=FAR, speed_percent=50.0))
        st = cell.status()
    expect(reply, ReplyKind.DONE)
    assert st.enabling_device == "released"


# ---- the mode key ---------------------------------------------------------------------------
def test_the_mode_follows_the_key(mapped) -> None:
    with mapped(inputs_on=(CHAIN,), mode=AUTOMATIC) as cell:
        start = wait_status(cell, lambda s: s.mode is MANUAL, 5.0, "MANUAL by the key")
        refused = cell.call(c.SetMode(AUTOMATIC))
        set_input(cell, KEY, True)
        auto = wait_status(cell, lambda s: s.mode is AUTOMATIC, 5.0, "AUTOMATIC by the key")
        events = cell.events()
    assert start.mode_key == "MANUAL"
    expect(refused, ReplyKind.REJECTED, "mode key")
    assert auto.mode is AUTOMATIC and auto.mode_key == "AUTOMATIC"
    assert any(e.code == "mode" and "mode key (DI5)" in e.message for e in events)


def test_turning_the_key_while_moving_stops(mapped) -> None:
    with mapped(inputs_on=(CHAIN, KEY)) as cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=30.0))
        wait_status(cell, lambda s: s.progress > 0.2, what="20 %")
        set_input(cell, KEY, False)
        failed = cell.wait(move)
        st = cell.status()
    expect(failed, ReplyKind.FAILED, "mode key (DI5) was turned to MANUAL")
    assert st.mode is MANUAL and st.error_kind is ErrorKind.SAFETY_INPUT


# ---- the mapping --------------------------------------------------------------------------------
@pytest.mark.parametrize(("mapping", "words"), [
    (SafetyInputMap(estop_chain=17), "estop_chain = 17"),
    (SafetyInputMap(estop_chain=0), "DI1..DI16"),
    (SafetyInputMap(estop_chain=2, mode_key=2), "both on DI2"),
    (SafetyInputMap(enabling_panic=4), "needs the enabling device"),
    (SafetyInputMap(enabling=(1,)), "two DI channels"),  # type: ignore[arg-type]
    (SafetyInputMap(mode_key=True), "mode_key = True"),  # type: ignore[arg-type]
])
def test_bad_mappings_are_refused_naming_the_signal(mapping: SafetyInputMap,
                                                    words: str) -> None:
    with pytest.raises(ValueError, match="safety inputs") as info:
        SafetyInputs(mapping)
    assert words in str(info.value)


def test_decoding() -> None:
    si = SafetyInputs(MAPPING)
    bit = {ch: 1 << (ch - 1) for ch in range(1, 17)}
    assert si.chain(0) == "open" and si.chain(bit[CHAIN]) == "closed"
    assert si.enabling(0) == "released"
    assert si.enabling(bit[EN_A]) == "discrepancy"
    assert si.enabling(bit[EN_A] | bit[EN_B]) == "middle"
    assert si.enabling(bit[EN_A] | bit[EN_B] | bit[PANIC]) == "panic"
    assert si.mode_key(bit[KEY]) is AUTOMATIC and si.mode_key(0) is MANUAL
    one = SafetyInputs(SafetyInputMap(enabling=(EN_A, EN_A)))  # a one-contact device
    assert one.enabling(bit[EN_A]) == "middle" and one.enabling(0) == "released"
    none = SafetyInputs(SafetyInputMap())
    assert not none.any_mapped and none.chain(0) == none.enabling(0) == ""
    assert none.mode_key(0) is None


def test_the_map_pickles() -> None:
    import pickle

    assert pickle.loads(pickle.dumps(MAPPING)) == MAPPING



def test_the_guards_read_the_safety_inputs_from_the_status() -> None:
    from er50hmi.motion import guards
    from er50hmi.motion.status import Status

    latched = Status(estop_chain="open", estop_latched=True)
    assert "chain is open" in guards.can_reset(latched).reason
    assert guards.can_reset(Status(estop_chain="closed", estop_latched=True))
    assert "mode key" in guards.can_set_mode(Status(mode_key="MANUAL"), AUTOMATIC).reason
    assert not guards.can_set_output(Status(mode=AUTOMATIC), program=False)
    assert guards.can_set_output(Status(mode=MANUAL), program=False)
    assert guards.can_set_output(Status(mode=AUTOMATIC), program=True)
    assert not guards.can_set_output(Status(mode=AUTOMATIC, estop_latched=True), program=True)


def test_opening_the_chain_during_a_reset_leaves_the_stop_latched(mapped) -> None:
    with mapped() as cell:
        power_on(cell)
        done(cell, c.InjectFault(kind="drive_fault", axis=2))
        wait_status(cell, lambda s: s.group_state is GroupState.ERROR_STOP and not s.braking,
                    5.0, "error stop")
        # The drives' fault reset takes a cycle or two: the chain opens meanwhile.
        reset = cell.send(c.Reset())
        opened = cell.send(c.SetInput(channel=CHAIN, on=False))
        reply = cell.wait(reset, 5.0)
        expect(cell.wait(opened, 5.0), ReplyKind.DONE)
        st = wait_status(cell, lambda s: s.estop_latched and s.estop_chain == "open", 5.0,
                         "latched")
    assert st.group_state is GroupState.ERROR_STOP
    if reply.kind is not ReplyKind.DONE:  # the usual order: both in one cycle's commands
        expect(reply, ReplyKind.FAILED, "chain opened during the reset")
