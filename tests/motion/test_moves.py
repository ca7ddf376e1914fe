"""MoveL, MoveC and their time scaling on the real worker (AUTOMATIC, simulated
time): on the ideal path every cycle, at the target, within every joint's
speed and range; override, pause, resume and abort act along the path."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.motion.path import ArcPath, CartesianPath, LinePath
from er50hmi.motion.status import GroupState, ReplyKind

from .helpers import (
    ACT_P,
    CMD_P,
    CMD_Q,
    LINE,
    MODEL,
    Q_GENERAL,
    ROBOT,
    Recording,
    T,
    done,
    expect,
    first_index,
    pose_moved,
    power_on,
    rotation_angle_deg,
    settle,
    sim_cell,
    speeds,
    tcp_speeds,
    wait_status,
)

MAX_SPEED = np.array(MODEL.max_speed_deg_s)


def _path_deviation(path: CartesianPath, rows: np.ndarray, cols: slice = CMD_P) -> float:
    return max(path.distance_mm(p) for p in rows[:, cols][:, :3])


def _check_joint_limits(rows: np.ndarray) -> np.ndarray:
    """No joint above its speed limit or outside its range; returns speed / limit."""
    q = rows[:, CMD_Q]
    assert np.all(q >= np.array(MODEL.min_deg)) and np.all(q <= np.array(MODEL.max_deg))
    share = np.abs(speeds(rows, CMD_Q)).max(axis=0) / MAX_SPEED
    assert np.all(share <= 1.0), f"joint speed / limit: {share}"
    return share


def _at(rows: np.ndarray, target: Sequence[float], cols: slice) -> float:
    return float(np.linalg.norm(rows[-1, cols][:3] - np.array(target[:3])))


def _run(cell: Cell, cmd: c.Command, rec_path: Path, settle_s: float = 0.3) -> np.ndarray:
    with Recording(cell, rec_path) as rec:
        done(cell, cmd)
        settle(cell, settle_s)
    return rec.rows


def test_movel_stays_on_the_line_and_ends_at_the_target(rec_path: Path) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        q_start = cell.status().cmd_joints_deg
        target = pose_moved(cell.status().tcp_pose, 200.0, -150.0, -100.0)
        rows = _run(cell, c.MoveL(pose=target, speed_mm_s=1500.0, tag=12), rec_path)
        st = cell.status()
    line = LinePath(ROBOT.forward(q_start), ROBOT.pose_to_matrix(target))
    assert _path_deviation(line, rows) < 0.001
    assert _path_deviation(line, rows, ACT_P) < 0.05
    assert _at(rows, target, CMD_P) < 0.001
    assert _at(rows, target, ACT_P) < 0.01
    assert rotation_angle_deg(ROBOT.forward(rows[-1, CMD_Q]), ROBOT.pose_to_matrix(target)) < 0.001
    # Orientation held constant along the whole line (start and target share it).
    r0 = ROBOT.forward(q_start)
    assert max(rotation_angle_deg(r0, ROBOT.forward(q)) for q in rows[::10, CMD_Q]) < 0.001
    _check_joint_limits(rows)
    assert tcp_speeds(rows).max() <= 1500.0 * 1.001
    assert 12 in rows[:, LINE] and st.group_state is GroupState.STANDBY
    assert np.linalg.norm(np.array(st.tcp_pose[:3]) - target[:3]) < 0.01


def test_movel_past_the_shoulder_is_slowed_to_the_joint_speed_limit(rec_path: Path) -> None:
    """Near the J1 axis a fast line needs J1 at most of its speed: never above."""
    q_mid = (0.0, 0.0, 90.0, 0.0, 30.0, 0.0)
    p_mid = ROBOT.forward_pose(q_mid)
    start, end = pose_moved(p_mid, dy=-150.0), pose_moved(p_mid, dy=150.0)
    q0 = tuple(float(v) for v in ROBOT.inverse_pose(start, near=q_mid).q_deg)
    with sim_cell(q0) as cell:
        power_on(cell)
        rows = _run(cell, c.MoveL(pose=end, speed_mm_s=2000.0), rec_path)
    line = LinePath(ROBOT.pose_to_matrix(start), ROBOT.pose_to_matrix(end))
    assert _path_deviation(line, rows) < 0.001
    share = _check_joint_limits(rows)
    assert share[0] > 0.5, "J1 should have run near its limit here"
    assert tcp_speeds(rows).max() < 1000.0  # far below the programmed 2000 mm/s
    assert _at(rows, end, CMD_P) < 0.001 and _at(rows, end, ACT_P) < 0.01


def test_movec_stays_on_the_arc_through_the_via_point(rec_path: Path) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        q_start = cell.status().cmd_joints_deg
        p0 = cell.status().tcp_pose
        via, end = pose_moved(p0, -150.0, 150.0, -50.0), pose_moved(p0, -300.0, 0.0, -100.0)
        rows = _run(cell, c.MoveC(via=via, pose=end, speed_mm_s=800.0, tag=5), rec_path)
    arc = ArcPath(ROBOT.forward(q_start), ROBOT.pose_to_matrix(via), ROBOT.pose_to_matrix(end))
    assert _path_deviation(arc, rows) < 0.001
    assert _path_deviation(arc, rows, ACT_P) < 0.05
    # It passes through the via point (not only along its circle).
    p = rows[:, CMD_P][:, :3]
    assert np.linalg.norm(p - np.array(via[:3]), axis=1).min() < 1.0
    assert _at(rows, end, CMD_P) < 0.001 and _at(rows, end, ACT_P) < 0.01
    _check_joint_limits(rows)
    assert tcp_speeds(rows).max() <= 800.0 * 1.001
    assert 5 in rows[:, LINE]


def test_movec_with_collinear_points_is_rejected() -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        p0 = cell.status().tcp_pose
        reply = cell.call(c.MoveC(via=pose_moved(p0, 50.0), pose=pose_moved(p0, 100.0),
                                  speed_mm_s=100.0), 10.0)
        lost = cell.lost
        follow = cell.call(c.MoveL(pose=pose_moved(p0, 10.0), speed_mm_s=100.0), 10.0)
    expect(reply, ReplyKind.REJECTED)
    assert "degenerate" in reply.reason or "collinear" in reply.reason, reply
    assert not lost, "the controller died on a degenerate arc"
    expect(follow, ReplyKind.DONE)


def test_movel_to_where_the_robot_is_is_rejected() -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        reply = cell.call(c.MoveL(pose=cell.status().tcp_pose, speed_mm_s=100.0), 10.0)
        lost = cell.lost
    expect(reply, ReplyKind.REJECTED, "coincide")
    assert not lost, "the controller died on a zero-length line"


def test_movel_leaving_the_joint_range_is_rejected_naming_where_and_the_joint() -> None:
    q0 = (0.0, -20.0, 30.0, 0.0, 115.0, 0.0)
    beyond = ROBOT.forward_pose((0.0, -20.0, 30.0, 0.0, 125.0, 0.0))
    with sim_cell(q0) as cell:
        power_on(cell)
        reply = cell.call(c.MoveL(pose=beyond, speed_mm_s=100.0))
        st = cell.status()
    expect(reply, ReplyKind.REJECTED, "%", "J5", "above max 120")
    assert st.group_state is GroupState.STANDBY
    assert np.allclose(st.cmd_joints_deg, q0, atol=1e-4)


def test_movel_across_the_wrist_singularity_is_rejected_naming_where_and_the_joint() -> None:
    q0 = (15.0, -20.0, 30.0, 10.0, 10.0, 20.0)
    other_side = ROBOT.forward_pose((15.0, -20.0, 30.0, 10.0, -10.0, 20.0))
    with sim_cell(q0) as cell:
        power_on(cell)
        reply = cell.call(c.MoveL(pose=other_side, speed_mm_s=100.0))
    expect(reply, ReplyKind.REJECTED, "50.0 %", "wrist singularity", "J5")


@pytest.mark.parametrize(("speed", "says"), [
    (0.0, "MoveL.speed_mm_s: must be a finite number above 0"),   # malformed: the field
    (-5.0, "MoveL.speed_mm_s: must be a finite number above 0"),
    (2500.0, "2000 mm/s"),                                        # the robot's TCP limit
])
def test_movel_speed_outside_the_limits_is_rejected(speed: float, says: str) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        target = pose_moved(cell.status().tcp_pose, 10.0)
        reply = cell.call(c.MoveL(pose=target, speed_mm_s=speed))
    expect(reply, ReplyKind.REJECTED, "speed", says)


def test_override_mid_movel_slows_the_tcp_and_keeps_it_on_the_line(rec_path: Path) -> None:
    v = 200.0
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        q_start = cell.status().cmd_joints_deg
        target = pose_moved(cell.status().tcp_pose, -400.0)
        with Recording(cell, rec_path) as rec:
            move = cell.send(c.MoveL(pose=target, speed_mm_s=v))
            wait_status(cell, lambda s: s.progress > 0.25, what="25 % of the line")
            done(cell, c.SetOverride(50.0))
            st = cell.status()
            assert st.override_percent == 50.0
            t_override = st.t_s
            assert st.progress < 0.9
            expect(cell.wait(move), ReplyKind.DONE)
        rows = rec.rows
    line = LinePath(ROBOT.forward(q_start), ROBOT.pose_to_matrix(target))
    assert _path_deviation(line, rows) < 0.001
    assert _at(rows, target, CMD_P) < 0.001
    speed = tcp_speeds(rows)
    t = rows[1:, T]
    before = speed[t < t_override - 0.05]
    assert abs(before.max() - v) < 0.01 * v
    # Within a short ramp after the override the TCP runs at half the speed until
    # it brakes for the end of the line.
    i_end = first_index(t >= t[-1] - 0.3)
    cruise = speed[(t > t_override + 0.2) & (np.arange(len(t)) < i_end)]
    assert len(cruise) > 100
    assert abs(np.median(cruise) - v / 2) < 0.01 * v
    assert cruise.max() <= v / 2 * 1.001
    assert speed.max() <= v * 1.001


def test_pause_and_resume_stay_on_the_path(rec_path: Path) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        q_start = cell.status().cmd_joints_deg
        target = pose_moved(cell.status().tcp_pose, -300.0, 100.0, 50.0)
        with Recording(cell, rec_path) as rec:
            move = cell.send(c.MoveL(pose=target, speed_mm_s=300.0))
            wait_status(cell, lambda s: s.progress > 0.3, what="30 % of the line")
            done(cell, c.Pause())
            paused = cell.status()
            assert paused.paused and paused.group_state is GroupState.MOVING
            assert paused.tcp_speed_mm_s < 1e-9
            held_at = paused.cmd_joints_deg
            wait_status(cell, lambda s: s.t_s > paused.t_s + 0.2, what="0.2 s of pause")
            still = cell.status()
            assert still.cmd_joints_deg == held_at, "the robot moved while paused"
            assert still.progress < 1.0
            done(cell, c.Resume())
            expect(cell.wait(move), ReplyKind.DONE)
        rows = rec.rows
    line = LinePath(ROBOT.forward(q_start), ROBOT.pose_to_matrix(target))
    assert _path_deviation(line, rows) < 0.001
    assert _at(rows, target, CMD_P) < 0.001
    assert line.distance_mm(ROBOT.forward(held_at)[:3, 3]) < 0.001
    _check_joint_limits(rows)


def test_abort_ends_the_motion_failed_at_standstill_on_the_path(rec_path: Path) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        q_start = cell.status().cmd_joints_deg
        target = pose_moved(cell.status().tcp_pose, 0.0, 300.0, -200.0)
        with Recording(cell, rec_path) as rec:
            move = cell.send(c.MoveL(pose=target, speed_mm_s=400.0))
            queued = cell.send(c.MoveL(pose=pose_moved(target, 50.0), speed_mm_s=400.0))
            wait_status(cell, lambda s: s.progress > 0.3 and s.active_id == move,
                        what="30 % of the line")
            done(cell, c.Abort())
            failed = cell.wait(move)
            dropped = cell.wait(queued)
            settle(cell, 0.2)
            st = cell.status()
        rows = rec.rows
    expect(failed, ReplyKind.FAILED, "aborted")
    assert dropped.kind in (ReplyKind.FAILED, ReplyKind.REJECTED), dropped
    assert st.group_state is GroupState.STANDBY and not st.moving and st.queued == 0
    line = LinePath(ROBOT.forward(q_start), ROBOT.pose_to_matrix(target))
    assert _path_deviation(line, rows) < 0.001
    end = rows[-1, CMD_P][:3]
    assert np.linalg.norm(end - np.array(target[:3])) > 10.0  # stopped short of the target
    assert np.all(np.abs(speeds(rows[-20:], CMD_Q)) < 1e-9)  # standstill
    _check_joint_limits(rows)


def test_movel_queued_back_to_back_ends_at_each_target(rec_path: Path) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        p0 = cell.status().tcp_pose
        a, b = pose_moved(p0, -100.0), pose_moved(p0, -100.0, 100.0)
        with Recording(cell, rec_path) as rec:
            first = cell.send(c.MoveL(pose=a, speed_mm_s=300.0, tag=1))
            second = cell.send(c.MoveL(pose=b, speed_mm_s=300.0, tag=2))
            expect(cell.wait(first), ReplyKind.DONE)
            expect(cell.wait(second), ReplyKind.DONE)
            settle(cell, 0.2)
        rows = rec.rows
    seg1, seg2 = rows[rows[:, LINE] == 1], rows[rows[:, LINE] == 2]
    assert len(seg1) and len(seg2) and seg1[-1, T] < seg2[0, T]
    l1 = LinePath(ROBOT.pose_to_matrix(p0), ROBOT.pose_to_matrix(a))
    l2 = LinePath(ROBOT.pose_to_matrix(a), ROBOT.pose_to_matrix(b))
    assert _path_deviation(l1, seg1) < 0.001 and _path_deviation(l2, seg2) < 0.001
    assert np.linalg.norm(seg1[-1, CMD_P][:3] - np.array(a[:3])) < 0.001
    assert _at(rows, b, CMD_P) < 0.001


def test_a_movel_queued_behind_a_movej_starts_where_the_movej_ends(rec_path: Path) -> None:
    via_joints = (25.0, -15.0, 35.0, 20.0, 50.0, 30.0)
    p_via = ROBOT.forward_pose(via_joints)
    target = pose_moved(p_via, -100.0, 50.0)
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        with Recording(cell, rec_path) as rec:
            first = cell.send(c.MoveJ(joints_deg=via_joints, speed_percent=60.0, tag=1))
            second = cell.send(c.MoveL(pose=target, speed_mm_s=300.0, tag=2))
            expect(cell.wait(first), ReplyKind.DONE)
            expect(cell.wait(second), ReplyKind.DONE)
        rows = rec.rows
    seg = rows[rows[:, LINE] == 2]
    line = LinePath(ROBOT.pose_to_matrix(p_via), ROBOT.pose_to_matrix(target))
    assert _path_deviation(line, seg) < 0.001
    assert _at(rows, target, CMD_P) < 0.001


def test_home_moves_every_joint_to_the_home_vector() -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        home = cell.send(c.Home(speed_percent=50.0))
        homing = wait_status(cell, lambda s: s.group_state is GroupState.HOMING, what="homing")
        refused = cell.call(c.Home())
        expect(cell.wait(home), ReplyKind.DONE)
        settle(cell, 0.3)
        st = cell.status()
    assert homing.active_command == "Home"
    expect(refused, ReplyKind.REJECTED, "standstill")
    assert np.abs(np.array(st.cmd_joints_deg) - MODEL.home_deg).max() < 1e-9
    assert np.abs(np.array(st.joints_deg) - MODEL.home_deg).max() < 0.001
    assert st.group_state is GroupState.STANDBY


def test_refusals_while_moving_and_bad_values() -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        expect(cell.call(c.Pause()), ReplyKind.REJECTED, "nothing is moving")
        expect(cell.call(c.Resume()), ReplyKind.REJECTED, "nothing is paused")
        for bad in (0.0, 100.5, float("nan")):
            expect(cell.call(c.SetOverride(bad)), ReplyKind.REJECTED, "1..100")
        move = cell.send(c.MoveJ(joints_deg=(-60.0, 20.0, 100.0, -80.0, 100.0, -100.0),
                                 speed_percent=20.0))
        wait_status(cell, lambda s: s.group_state is GroupState.MOVING, what="moving")
        power_off = cell.call(c.Power(on=False))
        tool = cell.call(c.SelectTool("flange"))
        expect(cell.wait(move), ReplyKind.DONE)
    expect(power_off, ReplyKind.REJECTED, "moving")
    expect(tool, ReplyKind.REJECTED, "standstill")


def test_closing_the_cell_mid_move_brakes_and_ends_the_worker() -> None:
    cell = sim_cell(Q_GENERAL)
    with cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=(-60.0, 20.0, 100.0, -80.0, 100.0, -100.0),
                                 speed_percent=50.0))
        wait_status(cell, lambda s: s.progress > 0.3, what="30 %")
    # Leaving the block shut the worker down: the move failed, the drives are off.
    assert not cell.worker.is_alive()
    expect(cell.wait(move, 1.0), ReplyKind.FAILED, "shut down")
    st = cell.worker.latest
    assert not st.powered
    assert np.abs(np.array(st.cmd_joints_deg) - np.array(st.joints_deg)).max() < 0.01


def test_movel_turns_the_orientation_in_step_with_the_position(rec_path: Path) -> None:
    """Position and orientation share the path parameter: at every cycle the TCP's
    rotation is the slerp at the share of the line already travelled."""
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        q_start = cell.status().cmd_joints_deg
        target = ROBOT.forward_pose((25.0, -15.0, 35.0, 30.0, 40.0, 50.0))
        rows = _run(cell, c.MoveL(pose=target, speed_mm_s=300.0), rec_path, 0.05)
    line = LinePath(ROBOT.forward(q_start), ROBOT.pose_to_matrix(target))
    assert line.angle_deg > 30.0
    p0, d = np.array(line.p0), np.array(line.d)
    worst = 0.0
    for q in rows[::5, CMD_Q]:
        t = ROBOT.forward(q)
        u = float(np.dot(t[:3, 3] - p0, d)) / line.length_mm ** 2
        worst = max(worst, rotation_angle_deg(t, line.pose(u)))
    assert worst < 0.001
    assert _path_deviation(line, rows) < 0.001
    assert rotation_angle_deg(ROBOT.forward(rows[-1, CMD_Q]), ROBOT.pose_to_matrix(target)) \
        < 0.001
