"""Every refusal the worker gives at command time is a guard of the status, and the
worker uses it: for each case, the guard's verdict on the status read just before
sending is exactly the worker's reply. Plus the incremental jog, one step a press."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from er50hmi.motion import commands as c
from er50hmi.motion import guards
from er50hmi.motion.cell import Cell
from er50hmi.motion.status import ReplyKind, Status

from .helpers import AUTOMATIC, MANUAL, MODEL, Q_GENERAL, ROBOT, done, expect, power_on, wait_status

AT_J1_MAX = (MODEL.max_deg[0], -20.0, 30.0, 10.0, 60.0, 20.0)
WRIST_SINGULAR = (10.0, -20.0, 30.0, 0.0, 0.0, 0.0)
FAR = (-60.0, 20.0, 100.0, -80.0, 100.0, -100.0)


def _estop_braking(cell: Cell) -> None:
    done(cell, c.Dwell(0.0))
    move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=100.0))
    wait_status(cell, lambda s: s.active_id == move and s.progress > 0.3, 20.0, "moving")
    cell.send(c.EmergencyStop())
    wait_status(cell, lambda s: s.braking, 5.0, "braking")


def _queued(cell: Cell) -> None:
    cell.send(c.MoveJ(joints_deg=FAR, speed_percent=20.0))
    cell.send(c.MoveJ(joints_deg=Q_GENERAL, speed_percent=20.0))
    wait_status(cell, lambda s: s.moving and s.queued, 20.0, "moving with a queue")


def _jogging(cell: Cell) -> None:
    cell.send(c.JogJoint(axis=2, direction=1))
    wait_status(cell, lambda s: s.active_command == "JogJoint", 5.0, "jogging")


CASES: list[tuple[str, tuple[float, ...], c.OperatingMode, Callable[[Cell], None] | None,
                  Callable[[], c.Command], Callable[[Status], guards.Verdict], str]] = [
    ("jog toward a limit reached", AT_J1_MAX, MANUAL, None,
     lambda: c.JogJoint(axis=1, direction=1),
     lambda s: guards.can_jog(s, 1, 1), "J1 is at its range limit 180"),
    ("Cartesian jog at the wrist singularity", WRIST_SINGULAR, MANUAL, None,
     lambda: c.JogCartesian(axis=c.CartesianAxis.X, direction=1),
     lambda s: guards.can_jog_cartesian(s, c.CartesianAxis.X), "jog J5 away from 0 first"),
    ("reset while braking", Q_GENERAL, AUTOMATIC, _estop_braking, c.Reset,
     guards.can_reset, "still braking"),
    ("home while motion is queued", Q_GENERAL, AUTOMATIC, _queued, c.Home,
     guards.can_home, "homing needs the group at standstill"),
    ("tool change while moving", Q_GENERAL, AUTOMATIC, _queued,
     lambda: c.SelectTool("flange"),
     lambda s: guards.can_select_tool(s, "flange"), "only change at standstill"),
    ("frame change during a jog", Q_GENERAL, MANUAL, _jogging,
     lambda: c.SelectFrame("tool"),
     lambda s: guards.can_select_frame(s, "tool"), "cannot change during a jog"),
    ("a step past the range", AT_J1_MAX, MANUAL, None,
     lambda: c.JogJointStep(axis=1, direction=1, step_deg=1.0),
     lambda s: guards.can_jog_step(s, 1, 1, 1.0), "range limit 180"),
    ("a step size not offered", Q_GENERAL, MANUAL, None,
     lambda: c.JogJointStep(axis=1, direction=1, step_deg=0.5),
     lambda s: guards.can_jog_step(s, 1, 1, 0.5), "not one of 0.01, 0.1, 1, 10"),
]


@pytest.mark.parametrize(("what", "joints", "mode", "setup", "make", "guard", "says"), CASES,
                         ids=[case[0] for case in CASES])
def test_the_guard_says_what_the_worker_answers(what: str, joints: tuple[float, ...],
                                                mode: c.OperatingMode, setup: Any, make: Any,
                                                guard: Any, says: str) -> None:
    # A jog lives on the lease, renewed in real time: that case runs on real time.
    sim = setup is not _jogging
    with Cell(transport="thread", sim_time=sim, mode=mode, initial_joints_deg=joints) as cell:
        power_on(cell)
        with cell.held():
            if setup is not None:
                setup(cell)
            before = cell.status()
            verdict = guard(before)
            reply = cell.call(make(), 10.0)
    assert not verdict and says in verdict.reason, (what, verdict)
    assert reply.kind is ReplyKind.REJECTED and reply.reason == verdict.reason, (what, reply)


# ---- incremental jog --------------------------------------------------------------------------
def _step(cell: Cell, cmd: c.Command) -> Status:
    with cell.held():
        expect(cell.call(cmd, 20.0), ReplyKind.DONE)
        done(cell, c.Dwell(0.1))  # the servos settle
    return cell.status()


def test_one_press_moves_one_joint_step_exactly() -> None:
    # MANUAL motion on real time: the lease is worker time, renewed in real time.
    with Cell(transport="thread", mode=MANUAL, initial_joints_deg=Q_GENERAL) as cell:
        power_on(cell)
        q0 = np.array(cell.status().cmd_joints_deg)
        for step in guards.JOG_STEPS:
            st = _step(cell, c.JogJointStep(axis=3, direction=-1, step_deg=step))
            q1 = np.array(st.cmd_joints_deg)
            assert q1[2] - q0[2] == pytest.approx(-step, abs=1e-9)
            assert np.all(np.delete(q1 - q0, 2) == 0.0)
            q0 = q1
        expect(cell.call(c.JogJointStep(axis=3, direction=1, step_deg=1.0)), ReplyKind.REJECTED,
               "hold-to-run")  # released: refused at once


def test_one_cartesian_press_moves_the_tcp_one_step_along_base_x() -> None:
    with Cell(transport="thread", mode=MANUAL, initial_joints_deg=Q_GENERAL) as cell:
        power_on(cell)
        p0 = ROBOT.forward(cell.status().cmd_joints_deg)
        st = _step(cell, c.JogCartesianStep(axis=c.CartesianAxis.X, direction=1, step=10.0))
        p1 = ROBOT.forward(st.cmd_joints_deg)
        assert p1[0, 3] - p0[0, 3] == pytest.approx(10.0, abs=0.01)
        assert np.allclose(p1[1:3, 3], p0[1:3, 3], atol=0.01)
        assert np.allclose(p1[:3, :3], p0[:3, :3], atol=1e-6)
        st = _step(cell, c.JogCartesianStep(axis=c.CartesianAxis.C, direction=1, step=1.0))
        p2 = ROBOT.forward(st.cmd_joints_deg)
        assert np.allclose(p2[:3, 3], p1[:3, 3], atol=0.01)  # turned about the TCP
        angle = np.degrees(np.arccos((np.trace(p1[:3, :3].T @ p2[:3, :3]) - 1.0) / 2.0))
        assert angle == pytest.approx(1.0, abs=0.01)
