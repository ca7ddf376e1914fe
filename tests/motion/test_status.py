"""The status snapshot: immutable, names the last command applied, and already
reflects a command when its reply arrives."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell, status_as_dict
from er50hmi.motion.status import GroupState, ReplyKind, Status

from .helpers import (
    AUTOMATIC,
    MANUAL,
    Q_GENERAL,
    ROBOT,
    expect,
    held,
    rt_cell,
    sim_cell,
)


@pytest.mark.parametrize("make", [rt_cell, sim_cell], ids=["real_time", "sim_time"])
def test_a_reply_implies_the_status_already_reflects_the_command(make) -> None:
    with make(Q_GENERAL, mode=MANUAL) as cell:
        cell: Cell
        r = cell.call(c.Power(on=True))
        st = cell.status()  # read at once: no waiting, no polling
        expect(r, ReplyKind.DONE)
        assert st.powered and st.group_state is GroupState.STANDBY and st.last_id == r.id
        assert all(d == "operation enabled" for d in st.drive_states)
        for cmd, check in (
            (c.SetOverride(35.0), lambda s: s.override_percent == 35.0),
            (c.SetSpeedMode(c.SpeedMode.HIGH), lambda s: s.speed_mode is c.SpeedMode.HIGH),
            (c.DefineFrame(name="fixture", kind="user", pose=(1, 2, 3, 0, 0, 0)),
             lambda s: "fixture" in s.frames),
            (c.SelectFrame("fixture"), lambda s: s.frame == "fixture"),
            (c.SetMode(AUTOMATIC), lambda s: s.mode is AUTOMATIC),
            (c.Power(on=False), lambda s: not s.powered),
        ):
            reply = cell.call(cmd, 10.0)
            st = cell.status()
            expect(reply, ReplyKind.DONE)
            assert check(st), (cmd, st)
            assert st.last_id == cmd.id


def test_last_id_names_the_last_command_applied_even_when_rejected() -> None:
    with sim_cell(Q_GENERAL) as cell:
        first = c.Power(on=True)
        cell.call(first)
        assert cell.status().last_id == first.id
        bad = c.SetOverride(250.0)
        expect(cell.call(bad), ReplyKind.REJECTED, "1..100")
        st = cell.status()
        assert st.last_id == bad.id and st.override_percent == 100.0


def test_heartbeat_and_lease_do_not_count_as_applied_commands() -> None:
    with rt_cell(Q_GENERAL) as cell:
        power = cell.call(c.Power(on=True))
        with held(cell):
            st = cell.wait_until(lambda s: s.lease_alive, 2.0)
            assert st is not None
        assert cell.status().last_id == power.id


def test_a_motion_reply_implies_the_status_shows_the_target() -> None:
    target = (20.0, -10.0, 40.0, 0.0, 50.0, 10.0)
    with sim_cell(Q_GENERAL) as cell:
        cell.call(c.Power(on=True))
        move = c.MoveJ(joints_deg=target, speed_percent=80.0, tag=3)
        expect(cell.call(move), ReplyKind.DONE)
        st = cell.status()
    assert np.abs(np.array(st.cmd_joints_deg) - target).max() < 1e-9
    assert st.group_state is GroupState.STANDBY and st.active_id == 0 and st.queued == 0
    # The actual pose is the forward kinematics of the actual joints.
    assert np.allclose(ROBOT.forward_pose(st.joints_deg)[:3], st.tcp_pose[:3], atol=1e-6)


def test_status_is_immutable_and_serialisable() -> None:
    with sim_cell(Q_GENERAL) as cell:
        st = cell.status()
        with pytest.raises(dataclasses.FrozenInstanceError):
            st.powered = True  # type: ignore[misc]
        d = status_as_dict(st)
        text = json.dumps(d)
        later = cell.wait_until(lambda s: s.seq > st.seq, 2.0)
    assert later is not None and later is not st
    assert json.loads(text)["group_state"] == "GroupDisabled"
    assert d["axis_states"] == ["Disabled"] * 6 and d["mode"] == "AUTOMATIC"
    assert isinstance(Status().cycle.cycles, int)


def test_every_reply_names_its_command() -> None:
    """The alarm pane and the log show replies by command name: each reply for an
    id carries the name of the command that has that id."""
    far = (-60.0, 20.0, 100.0, -80.0, 100.0, -100.0)
    sent: list[c.Command] = []

    def call(cmd: c.Command) -> None:
        sent.append(cmd)
        cell.call(cmd)

    with sim_cell(Q_GENERAL) as cell:
        call(c.Power(on=True))
        p0 = cell.status().tcp_pose
        call(c.MoveL(pose=(p0[0] - 50.0, *p0[1:]), speed_mm_s=200.0))
        call(c.MoveC(via=(p0[0] - 25.0, p0[1] + 25.0, *p0[2:]), pose=p0, speed_mm_s=200.0))
        call(c.Dwell(0.01))
        for k, stopper in enumerate((c.Pause(), c.Abort(), c.Stop())):
            move = c.MoveJ(joints_deg=far if k % 2 == 0 else Q_GENERAL, speed_percent=50.0)
            sent.append(move)
            cell.send(move)
            assert cell.wait_until(lambda s, m=move: s.active_id == m.id and s.progress > 0.1)
            call(stopper)
            if isinstance(stopper, c.Pause):
                call(c.Resume())
            cell.wait(move.id)
        call(c.ReleaseStop())
        call(c.Home(speed_percent=50.0))
        call(c.EmergencyStop())
        call(c.Reset())
        for cmd in sent:
            got = cell.replies(cmd.id)
            assert got, cmd
            for r in got:
                assert r.command == cmd.type_name, (cmd, r)


@pytest.mark.parametrize(("cmd", "says"), [
    (c.MoveJ(joints_deg=(1.0, 2.0, 3.0)), "needs 6 values"),
    (c.MoveJ(joints_deg=(0.0, 0.0, 0.0, 0.0, float("nan"), 0.0)), "joints_deg[5]"),
    (c.MoveJ(), "either joints or a pose"),
    (c.MoveL(pose=(1.0, 2.0, 3.0, 4.0, 5.0, 6.0), speed_mm_s=float("inf")), "speed_mm_s"),
    (c.MoveC(via=(1.0,) * 5, pose=(1.0,) * 6, speed_mm_s=5.0), "MoveC.via: needs 6"),
    (c.Dwell(seconds=-1.0), "Dwell.seconds"),
    (c.MoveJ(pose=(1039.0, 0.0, 1620.0, 180.0, 90.0, 180.0), config=("x", "y", "z")),
     "MoveJ.config: must be"),
    (c.JogJoint(axis=7, direction=1), "no axis 7"),
    (c.SetOverride(percent=0.0), "1..100"),
])
def test_malformed_commands_are_rejected_naming_the_field(cmd: c.Command, says: str) -> None:
    """Bad input never crashes the worker or moves the robot: a reply names the field."""
    with Cell(transport="thread", sim_time=True, mode=c.OperatingMode.AUTOMATIC) as cell:
        assert cell.call(c.Power(on=True)).kind is ReplyKind.DONE
        before = cell.status().cmd_joints_deg
        reply = cell.call(cmd, 10.0)
        assert reply.kind is ReplyKind.REJECTED and says in reply.reason, reply
        assert cell.status().cmd_joints_deg == before
        assert cell.worker.is_alive()
