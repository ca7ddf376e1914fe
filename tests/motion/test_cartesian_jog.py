"""Cartesian jog on the real worker in real time (MANUAL, hold-to-run held):
straight along the axis of the selected frame, orientation untouched, and
refused at the wrist singularity with the way out."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from er50hmi.kinematics.orientation import pose_to_matrix
from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.motion.status import GroupState, ReplyKind

from .helpers import (
    ACT_Q,
    CMD_Q,
    Q_GENERAL,
    ROBOT,
    Recording,
    done,
    expect,
    held,
    power_on,
    rotation_angle_deg,
    rt_cell,
    speeds,
    tcp_speeds,
)

X, Y, Z, A = c.CartesianAxis.X, c.CartesianAxis.Y, c.CartesianAxis.Z, c.CartesianAxis.A
TOOL_POSE = (30.0, -20.0, 150.0, 0.0, 30.0, 45.0)
USER_POSE = (500.0, 200.0, 300.0, 30.0, 0.0, 0.0)  # zyz: turned 30 deg about base z


def _jog(cell: Cell, axis: c.CartesianAxis, direction: int, seconds: float,
         path: Path) -> tuple[np.ndarray, object]:
    with held(cell), Recording(cell, path) as rec:
        jog = cell.send(c.JogCartesian(axis=axis, direction=direction))
        expect(cell.wait_accepted(jog), ReplyKind.ACCEPTED)
        cell.keep_alive(seconds)
        done(cell, c.JogStop())
        reply = cell.wait(jog, 5.0)
        cell.keep_alive(0.15)  # let the plant settle
    return rec.rows, reply


def _line_check(rows: np.ndarray, direction: np.ndarray, tool: np.ndarray | None,
                min_mm: float) -> None:
    """Commanded and actual TCP: along ``direction`` only, orientation unchanged."""
    t0 = ROBOT.forward(rows[0, CMD_Q], tool)
    p0 = t0[:3, 3]
    u = direction / np.linalg.norm(direction)
    for cols in (CMD_Q, ACT_Q):
        poses = [ROBOT.forward(q, tool) for q in rows[:, cols]]
        d = np.array([t[:3, 3] for t in poses]) - p0
        along = d @ u
        across = np.linalg.norm(d - np.outer(along, u), axis=1)
        assert across.max() < 0.01, f"{cols}: {across.max():.5f} mm off the jog axis"
        assert max(rotation_angle_deg(t0, t) for t in poses) < 0.001
        assert along[-1] > min_mm, f"moved only {along[-1]:.3f} mm along the axis"
        assert along.min() > -1e-6  # never backwards


def test_cartesian_x_in_the_base_frame_is_a_straight_line(rec_path: Path) -> None:
    with rt_cell(Q_GENERAL) as cell:
        power_on(cell)
        done(cell, c.SetSpeedMode(c.SpeedMode.MIDDLE))
        rows, reply = _jog(cell, X, +1, 0.4, rec_path)
    expect(reply, ReplyKind.DONE)
    _line_check(rows, np.array([1.0, 0.0, 0.0]), None, min_mm=10.0)
    assert tcp_speeds(rows).max() <= 50.0 + 1e-6  # the Middle mode's 50 mm/s


def test_cartesian_jog_at_home_is_refused_naming_the_wrist_and_j5() -> None:
    with rt_cell(ROBOT.model.home_deg) as cell:
        power_on(cell)
        with held(cell):
            reply = cell.call(c.JogCartesian(axis=X, direction=1), 5.0)
        st = cell.status()
    expect(reply, ReplyKind.REJECTED, "wrist", "singular", "J5")
    assert st.group_state is GroupState.STANDBY
    assert any("wrist" in w for w in st.warnings)


def test_cartesian_jog_in_the_tool_frame_moves_along_the_tool_axis(rec_path: Path) -> None:
    tool = pose_to_matrix(TOOL_POSE, ROBOT.convention)
    with rt_cell(Q_GENERAL) as cell:
        # The tool is selected before power on: see the next test for why.
        done(cell, c.DefineFrame(name="gripper", kind="tool", pose=TOOL_POSE))
        done(cell, c.SelectTool("gripper"))
        done(cell, c.SelectFrame("tool"))
        power_on(cell)
        done(cell, c.SetSpeedMode(c.SpeedMode.MIDDLE))
        st = cell.status()
        assert st.tool == "gripper" and st.frame == "tool"
        rows, reply = _jog(cell, Z, -1, 0.3, rec_path)
    expect(reply, ReplyKind.DONE)
    r_tcp = ROBOT.forward(rows[0, CMD_Q], tool)[:3, :3]
    _line_check(rows, -r_tcp[:, 2], tool, min_mm=5.0)


def test_selecting_a_tool_at_standstill_in_manual_does_not_stop_the_robot() -> None:
    """Nothing moves when the tool changes: the MANUAL speed monitor must not see
    the jump of the TCP from the old tool's to the new tool's point as speed."""
    with rt_cell(Q_GENERAL) as cell:
        power_on(cell)
        done(cell, c.DefineFrame(name="gripper", kind="tool", pose=TOOL_POSE))
        done(cell, c.SelectTool("gripper"))
        time.sleep(0.05)
        st = cell.status()
    assert st.tool == "gripper"
    assert st.group_state is GroupState.STANDBY, st.error
    assert st.tcp_speed_mm_s < 1e-6


def test_cartesian_jog_in_a_user_frame_moves_along_its_axis(rec_path: Path) -> None:
    r_user = pose_to_matrix(USER_POSE, ROBOT.convention)[:3, :3]
    assert np.allclose(r_user[:, 1], (-math.sin(math.radians(30)), math.cos(math.radians(30)),
                                      0.0))
    with rt_cell(Q_GENERAL) as cell:
        power_on(cell)
        done(cell, c.DefineFrame(name="table", kind="user", pose=USER_POSE))
        done(cell, c.SelectFrame("table"))
        done(cell, c.SetSpeedMode(c.SpeedMode.MIDDLE))
        assert cell.status().frame == "table"
        rows, reply = _jog(cell, Y, +1, 0.3, rec_path)
    expect(reply, ReplyKind.DONE)
    _line_check(rows, r_user[:, 1], None, min_mm=5.0)


def test_cartesian_rotation_jog_keeps_the_tcp_in_place(rec_path: Path) -> None:
    with rt_cell(Q_GENERAL) as cell:
        power_on(cell)
        done(cell, c.SetSpeedMode(c.SpeedMode.MIDDLE))
        rows, reply = _jog(cell, A, +1, 0.3, rec_path)
    expect(reply, ReplyKind.DONE)
    t0 = ROBOT.forward(rows[0, CMD_Q])
    t1 = ROBOT.forward(rows[-1, CMD_Q])
    assert np.linalg.norm(t1[:3, 3] - t0[:3, 3]) < 0.01
    # A turns about the base x axis: R1 = Rx(angle) R0.
    rel = t1[:3, :3] @ t0[:3, :3].T
    angle = math.degrees(math.acos((np.trace(rel) - 1.0) / 2.0))
    assert angle > 1.0
    axis = np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]])
    axis /= np.linalg.norm(axis)
    assert np.allclose(axis, (1.0, 0.0, 0.0), atol=1e-6)


def test_selecting_an_unknown_frame_is_rejected() -> None:
    with rt_cell(Q_GENERAL) as cell:
        expect(cell.call(c.SelectFrame("nowhere"), 5.0), ReplyKind.REJECTED, "no frame",
               "base")
        expect(cell.call(c.DefineFrame(name="base", kind="user", pose=USER_POSE), 5.0),
               ReplyKind.REJECTED, "reserved")
        assert cell.status().frame == "base"


def test_cartesian_jog_toward_the_wrist_singularity_stops_smoothly_before_it(
        rec_path: Path) -> None:
    """Turning about base y from J5 = 8 deg drives J5 toward 0 (and J4, J6 faster
    and faster): the jog must stop before the singular band, naming the cause,
    with every joint within its speed and acceleration limits on the way."""
    q0 = (15.0, -20.0, 30.0, 10.0, 8.0, 20.0)
    jac = ROBOT.jacobian(q0)
    dq5_per_b = np.linalg.solve(jac, np.eye(6))[4, 4]
    assert dq5_per_b > 0.5  # -B turns J5 toward 0
    with rt_cell(q0) as cell:
        power_on(cell)
        done(cell, c.SetSpeedMode(c.SpeedMode.HIGH))
        with held(cell), Recording(cell, rec_path) as rec:
            jog = cell.send(c.JogCartesian(axis=c.CartesianAxis.B, direction=-1))
            expect(cell.wait_accepted(jog), ReplyKind.ACCEPTED)
            reply = cell.wait(jog, 10.0)
        st = cell.status()
    expect(reply, ReplyKind.DONE, "jog stopped")
    rows = rec.rows
    q5 = rows[:, CMD_Q][:, 4]
    assert q5.min() > ROBOT.model.singularity.wrist_stop_deg
    assert st.group_state is GroupState.STANDBY
    v = speeds(rows, CMD_Q)
    assert np.all(np.abs(v) <= np.array(ROBOT.model.max_speed_deg_s))
    acc = np.abs(np.diff(v, axis=0)) / np.diff(rows[1:, 0])[:, None]
    worst = acc.max(axis=0) / np.array(ROBOT.model.max_accel_deg_s2)
    assert np.all(worst <= 1.0), f"joint acceleration / limit: {np.round(worst, 1)}"
