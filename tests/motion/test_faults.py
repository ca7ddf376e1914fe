"""Faults on the real simulated cell (AUTOMATIC, simulated time): a drive
fault mid-move puts the group in ErrorStop and fails the motion naming the
axis; Reset recovers without moving the robot; MC_Stop holds until released."""

from __future__ import annotations

import numpy as np
import pytest

from er50hmi.motion import commands as c
from er50hmi.motion.status import AxisState, GroupState, ReplyKind

from .helpers import Q_GENERAL, done, expect, power_on, settle, sim_cell, wait_status

FAR = (-60.0, 20.0, 100.0, -80.0, 100.0, -100.0)


def _error_stopped(s) -> bool:
    return s.group_state is GroupState.ERROR_STOP and s.tcp_speed_mm_s < 1e-9


@pytest.mark.parametrize("kind", ["drive_fault", "following_error"])
def test_fault_mid_move_error_stops_fails_the_queue_and_reset_recovers(kind: str) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=30.0))
        queued = cell.send(c.MoveJ(joints_deg=Q_GENERAL, speed_percent=30.0))
        wait_status(cell, lambda s: s.progress > 0.3 and s.active_id == move, what="30 %")
        done(cell, c.InjectFault(kind=kind, axis=3))
        failed = cell.wait(move)
        dropped = cell.wait(queued)
        st = wait_status(cell, _error_stopped, 5.0, "ErrorStop at standstill")
        events = cell.events()
        # Nothing moves in ErrorStop.
        expect(cell.call(c.MoveJ(joints_deg=Q_GENERAL)), ReplyKind.REJECTED)
        expect(cell.call(c.Power(on=True)), ReplyKind.REJECTED, "error stop", "reset")
        q_before = np.array(cell.status().joints_deg)
        done(cell, c.Reset())
        after = wait_status(cell, lambda s: s.group_state in (GroupState.DISABLED,
                                                                  GroupState.STANDBY),
                            2.0, "Disabled or Standby")
        q_after = np.array(after.joints_deg)
        power_on(cell)
        powered = cell.status()
        back = cell.call(c.MoveJ(joints_deg=Q_GENERAL, speed_percent=50.0))
    expect(failed, ReplyKind.FAILED, "A3")
    expect(dropped, ReplyKind.FAILED)
    assert "A3" in st.error
    assert all(a is AxisState.ERROR_STOP for a in st.axis_states)
    assert any(e.code == "error_stop" and "A3" in e.message for e in events)
    assert np.abs(q_after - q_before).max() < 0.001, "Reset moved the robot"
    assert not after.error and not any(after.drive_errors)
    assert powered.group_state is GroupState.STANDBY
    assert np.abs(np.array(powered.joints_deg) - q_before).max() < 0.001
    expect(back, ReplyKind.DONE)


def test_communication_loss_error_stops_and_reset_after_restore_recovers() -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=30.0))
        wait_status(cell, lambda s: s.progress > 0.2, what="20 %")
        done(cell, c.InjectFault(kind="comm_loss"))
        failed = cell.wait(move)
        # A reset is refused while the robot still brakes: wait for the ramp's end.
        wait_status(cell, lambda s: s.group_state is GroupState.ERROR_STOP
                    and not s.active_command, 5.0, "braked")
        reset_lost = cell.call(c.Reset())
        done(cell, c.InjectFault(kind="comm_restore"))
        reset = cell.call(c.Reset())
        st = cell.status()
    expect(failed, ReplyKind.FAILED, "communication")
    expect(reset_lost, ReplyKind.FAILED, "communication")
    expect(reset, ReplyKind.DONE)
    assert st.group_state in (GroupState.DISABLED, GroupState.STANDBY)


def test_reset_with_nothing_to_reset_is_rejected() -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        expect(cell.call(c.Reset()), ReplyKind.REJECTED, "nothing to reset")


def test_unknown_fault_injection_is_rejected() -> None:
    with sim_cell(Q_GENERAL) as cell:
        expect(cell.call(c.InjectFault(kind="meteor", axis=1)), ReplyKind.REJECTED, "meteor")
        expect(cell.call(c.InjectFault(kind="drive_fault", axis=9)), ReplyKind.REJECTED,
               "no axis 9")


def test_mc_stop_halts_on_the_path_and_holds_until_released() -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=30.0))
        queued = cell.send(c.MoveJ(joints_deg=Q_GENERAL, speed_percent=30.0))
        wait_status(cell, lambda s: s.progress > 0.2 and s.active_id == move, what="20 %")
        done(cell, c.Stop())
        failed = cell.wait(move)
        dropped = cell.wait(queued)
        st = cell.status()
        refused = cell.call(c.MoveJ(joints_deg=Q_GENERAL))
        done(cell, c.ReleaseStop())
        settle(cell, 0.05)
        released = cell.status()
    expect(failed, ReplyKind.FAILED, "MC_Stop")
    assert dropped.kind in (ReplyKind.FAILED, ReplyKind.REJECTED)
    assert st.group_state is GroupState.STOPPING and st.stop_held
    assert st.tcp_speed_mm_s < 1e-9
    expect(refused, ReplyKind.REJECTED, "stop")
    assert released.group_state is GroupState.STANDBY and not released.stop_held
