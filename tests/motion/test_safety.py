"""Safety on the real worker: the emergency stop (category 1), the MANUAL
reduced speed at the TCP and flange, the operating mode, and the wrist
coupling compensation seen on the plant's physical joints."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np
import pytest

from er50hmi.kinematics.orientation import pose_to_matrix
from er50hmi.motion import commands as c
from er50hmi.motion.status import GroupState, ReplyKind

from .helpers import (
    ACT_Q,
    CMD_Q,
    MANUAL,
    MODEL,
    Q_GENERAL,
    Q_OUTSTRETCHED,
    ROBOT,
    Recording,
    check_estop_ramp,
    done,
    expect,
    fk_positions,
    held,
    pose_moved,
    power_on,
    ring_rows,
    rt_cell,
    send_when,
    settle,
    sim_cell,
    tcp_speeds,
    wait_status,
)

MANUAL_CAP = MODEL.manual_tcp_speed_max_mm_s
LONG_TOOL = (300.0, 0.0, 400.0, 0.0, 0.0, 0.0)  # the TCP 0.5 m from the flange
FAR = (-60.0, 20.0, 100.0, -80.0, 100.0, -100.0)
DISABLED = "switch on disabled"


# ---- emergency stop ---------------------------------------------------------------------
def test_estop_during_a_fast_movej_brakes_at_once_and_disables_the_drives(
        rec_path: Path) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        with Recording(cell, rec_path) as rec:
            move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=100.0))
            # At 40 % of the MoveJ (its cruise), decided on the worker's clock.
            estop = send_when(cell, lambda w: w.motion is not None and w.motion.progress > 0.4,
                              c.EmergencyStop())
            expect(cell.wait(estop), ReplyKind.DONE)
            failed = cell.wait(move)
            st = wait_status(cell, lambda s: all(d == DISABLED for d in s.drive_states),
                             5.0, "drives disabled")
            events = cell.events()
        rows = rec.rows
        refused = cell.call(c.Power(on=True))
        q_before = np.array(cell.status().joints_deg)
        reset = cell.call(c.Reset())
        time.sleep(0.1)
        after = cell.status()
        power_again = cell.call(c.Power(on=True))
    expect(failed, ReplyKind.FAILED, "emergency stop")
    assert st.estop_latched and st.group_state is GroupState.ERROR_STOP and not st.powered
    t_estop = next(e.t_s for e in events if e.code == "estop")
    v0 = check_estop_ramp(rows, t_estop)
    assert v0.max() > 0.9 * MODEL.max_speed_deg_s[0]  # it was moving fast (J1 ~ 170 deg/s)
    assert np.all(np.array(st.cmd_joints_deg) >= np.array(MODEL.min_deg))
    # Power on is refused while latched; Reset does not move the robot.
    expect(refused, ReplyKind.REJECTED, "emergency stop")
    expect(reset, ReplyKind.DONE)
    assert np.abs(np.array(after.joints_deg) - q_before).max() < 0.001
    assert not after.estop_latched
    assert after.group_state in (GroupState.DISABLED, GroupState.STANDBY)
    expect(power_again, ReplyKind.DONE)


def test_estop_at_standstill_latches_and_is_always_accepted() -> None:
    with sim_cell(Q_GENERAL) as cell:
        done(cell, c.EmergencyStop())  # even unpowered
        st = cell.status()
        assert st.estop_latched
        expect(cell.call(c.Power(on=True)), ReplyKind.REJECTED, "emergency stop", "reset")
        expect(cell.call(c.MoveJ(joints_deg=FAR)), ReplyKind.REJECTED)
        done(cell, c.Reset())
        assert not cell.status().estop_latched
        power_on(cell)


# ---- MANUAL reduced speed -----------------------------------------------------------------
def test_manual_joint_jog_high_outstretched_never_exceeds_250_mm_s(rec_path: Path) -> None:
    p = ROBOT.forward(Q_OUTSTRETCHED)[:3, 3]
    assert np.hypot(p[0], p[1]) > 1800.0  # far from the J1 axis
    # High is 25 % of 170 deg/s: 42.5 deg/s would drive the flange at ~1370 mm/s.
    with rt_cell(Q_OUTSTRETCHED) as cell:
        power_on(cell)
        done(cell, c.SetSpeedMode(c.SpeedMode.HIGH))
        with held(cell), Recording(cell, rec_path) as rec:
            jog = cell.send(c.JogJoint(axis=1, direction=1))
            expect(cell.wait_accepted(jog), ReplyKind.ACCEPTED)
            cell.keep_alive(0.5)
            done(cell, c.JogStop())
            expect(cell.wait(jog), ReplyKind.DONE)
        st = cell.status()
    rows = rec.rows
    speed = tcp_speeds(rows)
    assert speed.max() <= MANUAL_CAP
    assert speed.max() > 0.9 * MANUAL_CAP  # it did jog at the cap, not far below it
    assert st.group_state is GroupState.STANDBY, st.error


@pytest.mark.parametrize("jog", [c.JogJoint(axis=6, direction=1),
                                 c.JogCartesian(axis=c.CartesianAxis.A, direction=1)],
                         ids=["J6", "A"])
def test_manual_cap_holds_at_the_tcp_and_the_flange_with_a_long_tool(
        jog: c.Command, rec_path: Path) -> None:
    tool = pose_to_matrix(LONG_TOOL, ROBOT.convention)
    with rt_cell(Q_GENERAL) as cell:
        done(cell, c.DefineFrame(name="lance", kind="tool", pose=LONG_TOOL))
        done(cell, c.SelectTool("lance"))
        power_on(cell)
        done(cell, c.SetSpeedMode(c.SpeedMode.HIGH))
        with held(cell), Recording(cell, rec_path) as rec:
            jog = dataclasses.replace(jog, id=c.next_id())
            expect(cell.wait_accepted(cell.send(jog)), ReplyKind.ACCEPTED)
            cell.keep_alive(0.8)  # the rotation ramp takes about 0.6 s to full speed
            done(cell, c.JogStop())
            expect(cell.wait(jog.id), ReplyKind.DONE)
        st = cell.status()
    q = rec.rows[:, CMD_Q]
    worst = 0.0
    for t in (tool, None):
        p = fk_positions(q, t)
        worst = max(worst, (np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(
            rec.rows[:, 0])).max())
    assert worst <= MANUAL_CAP
    assert worst > 0.9 * MANUAL_CAP
    assert st.group_state is GroupState.STANDBY, st.error


def test_manual_movel_requested_at_1000_mm_s_is_slowed_to_250(rec_path: Path) -> None:
    with rt_cell(Q_GENERAL) as cell:
        power_on(cell)
        target = pose_moved(cell.status().tcp_pose, -150.0, 100.0, -100.0)
        with held(cell), Recording(cell, rec_path) as rec:
            reply = cell.call(c.MoveL(pose=target, speed_mm_s=1000.0), 10.0)
        st = cell.status()
    expect(reply, ReplyKind.DONE)
    speed = tcp_speeds(rec.rows)
    assert speed.max() <= MANUAL_CAP
    assert speed.max() > 0.9 * MANUAL_CAP
    assert np.linalg.norm(np.array(st.tcp_pose[:3]) - target[:3]) < 0.05


def test_manual_motion_without_the_enabling_switch_is_refused() -> None:
    with rt_cell(Q_GENERAL) as cell:
        power_on(cell)
        target = pose_moved(cell.status().tcp_pose, -50.0)
        reply = cell.call(c.MoveL(pose=target, speed_mm_s=100.0), 5.0)
    expect(reply, ReplyKind.REJECTED, "hold-to-run")


def test_manual_move_pauses_on_its_path_when_the_switch_is_released() -> None:
    with rt_cell(Q_GENERAL) as cell:
        power_on(cell)
        target = pose_moved(cell.status().tcp_pose, -200.0)
        cell.hold_to_run(True)
        cell.keep_alive(0.02)
        move = cell.send(c.MoveL(pose=target, speed_mm_s=200.0))
        wait_status(cell, lambda s: s.progress > 0.2, what="20 % of the line")
        cell.hold_to_run(False)
        st = wait_status(cell, lambda s: s.paused and s.tcp_speed_mm_s < 1e-9, 2.0, "pause")
        assert 0.2 < st.progress < 1.0
        # Hold again and resume: the line is finished.
        with held(cell):
            done(cell, c.Resume(), 5.0)
            expect(cell.wait(move, 10.0), ReplyKind.DONE)
        events = cell.events()
        end = cell.status()
    assert any(e.code == "lease" for e in events)
    assert np.linalg.norm(np.array(end.tcp_pose[:3]) - target[:3]) < 0.05


# ---- operating mode ------------------------------------------------------------------------
def test_mode_switch_refused_while_moving_and_allowed_at_standstill() -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=20.0))
        wait_status(cell, lambda s: s.group_state is GroupState.MOVING, what="moving")
        refused = cell.call(c.SetMode(MANUAL))
        moving_mode = cell.status().mode
        expect(cell.wait(move), ReplyKind.DONE)
        switched = cell.call(c.SetMode(MANUAL))
        st = cell.status()
    expect(refused, ReplyKind.REJECTED, "standstill")
    assert moving_mode is c.OperatingMode.AUTOMATIC
    expect(switched, ReplyKind.DONE)
    assert st.mode is MANUAL and not st.lease_alive


# ---- coupling compensation -------------------------------------------------------------------
def test_with_compensation_the_physical_joints_follow_the_commanded_ones() -> None:
    with sim_cell((0.0,) * 6) as cell:
        power_on(cell)
        assert cell.status().compensation
        done(cell, c.MoveJ(joints_deg=(0.0, 0.0, 0.0, 90.0, 0.0, 0.0), speed_percent=50.0))
        settle(cell, 0.5)
        plant = ring_rows(cell)[-1, ACT_Q]
    assert abs(plant[3] - 90.0) < 0.001
    assert abs(plant[4]) < 0.001 and abs(plant[5]) < 0.001


def test_without_compensation_the_coupling_turns_j5_and_j6() -> None:
    with sim_cell((0.0,) * 6) as cell:
        done(cell, c.SetCompensation(enabled=False))
        assert not cell.status().compensation
        power_on(cell)
        # Changing it while powered would make the setpoints jump: refused.
        expect(cell.call(c.SetCompensation(enabled=True)), ReplyKind.REJECTED, "power off")
        done(cell, c.MoveJ(joints_deg=(0.0, 0.0, 0.0, 90.0, 0.0, 0.0), speed_percent=50.0))
        settle(cell, 0.5)
        plant = ring_rows(cell)[-1, ACT_Q]
    assert abs(plant[3] - 90.0) < 0.001
    assert abs(plant[4] - (-1.3235)) < 0.001
    assert abs(plant[5] - (-1.4754)) < 0.001


def test_toggling_the_compensation_unpowered_does_not_trip_the_manual_monitor() -> None:
    """With J4 at 90 deg the compensation changes what the controller believes the
    joints are; the robot does not move, so power on must not see it as speed."""
    with sim_cell((0.0, 0.0, 0.0, 90.0, 30.0, 0.0), mode=MANUAL) as cell:
        power_on(cell)
        done(cell, c.Power(on=False))
        done(cell, c.SetCompensation(enabled=False))
        power_on(cell)
        later = cell.status().t_s + 0.006
        st = wait_status(cell, lambda s: s.t_s > later)
    assert st.group_state is GroupState.STANDBY, st.error
