"""Planning: plan_movej / plan_cartesian limits and rejections, and on the
real worker a MoveJ whose axes start and end in the same cycle."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from er50hmi.motion import commands as c
from er50hmi.motion.path import LinePath
from er50hmi.motion.planner import (
    CartesianPlan,
    JointPlan,
    PlanContext,
    Rejection,
    plan_cartesian,
    plan_movej,
    run_to_end,
)
from er50hmi.motion.status import ReplyKind

from .helpers import (
    CMD_Q,
    MODEL,
    Q_GENERAL,
    Q_OUTSTRETCHED,
    ROBOT,
    Recording,
    done,
    expect,
    power_on,
    settle,
    sim_cell,
    speeds,
)

AUTO = PlanContext(ROBOT, None, manual=False)
MAN = PlanContext(ROBOT, None, manual=True)
TARGET = (40.0, -5.0, 60.0, -30.0, 80.0, 90.0)


def test_plan_movej_is_paced_by_the_slowest_joint() -> None:
    plan = run_to_end(plan_movej(AUTO, Q_GENERAL, TARGET, 50.0))
    assert isinstance(plan, JointPlan)
    dq = np.abs(np.array(TARGET) - np.array(Q_GENERAL))
    need = dq / (np.array(MODEL.max_speed_deg_s) * 0.5)  # time per joint at 50 %
    slowest = int(np.argmax(need))
    assert plan.limits.v == pytest.approx(1.0 / need[slowest])
    assert plan.limits.limited_by == f"J{slowest + 1} speed (50 %)"
    # No joint is asked for more than its acceleration / jerk.
    assert np.all(plan.limits.a * dq <= np.array(MODEL.max_accel_deg_s2) + 1e-9)
    assert np.all(plan.limits.j * dq <= np.array(MODEL.max_jerk_deg_s3) + 1e-9)


@pytest.mark.parametrize(("target", "speed", "words"), [
    ((0.0, 80.0, 0.0, 0.0, 30.0, 0.0), 10.0, ("out of range", "J2", "above max 70")),
    ((0.0, 0.0, 0.0, 0.0, -130.0, 0.0), 10.0, ("J5", "below min -120")),
    (TARGET, 0.0, ("speed 0 %",)),
    (TARGET, 120.0, ("speed 120 %",)),
])
def test_plan_movej_rejections(target, speed, words) -> None:
    plan = run_to_end(plan_movej(AUTO, Q_GENERAL, target, speed))
    assert isinstance(plan, Rejection)
    for w in words:
        assert w in plan.reason, plan.reason


def test_plan_movej_without_motion() -> None:
    plan = run_to_end(plan_movej(AUTO, Q_GENERAL, Q_GENERAL, 10.0))
    assert isinstance(plan, JointPlan) and plan.limits.limited_by == "no motion"


def test_plan_movej_in_manual_is_held_below_the_reduced_speed() -> None:
    target = (40.0, *Q_OUTSTRETCHED[1:])
    auto = run_to_end(plan_movej(AUTO, Q_OUTSTRETCHED, target, 100.0))
    man = run_to_end(plan_movej(MAN, Q_OUTSTRETCHED, target, 100.0))
    assert isinstance(auto, JointPlan) and isinstance(man, JointPlan)
    assert man.limits.v < auto.limits.v
    assert "MANUAL" in man.limits.limited_by
    # J1 40 deg at the flange radius ~1.85 m: 245 mm/s at most.
    r = np.hypot(*ROBOT.forward(Q_OUTSTRETCHED)[:2, 3])
    tcp = man.limits.v * np.radians(40.0) * r
    assert tcp <= 250.0


def test_plan_cartesian_limits_and_rejections() -> None:
    t0 = ROBOT.forward(Q_GENERAL)
    t1 = t0.copy()
    t1[:3, 3] += (-300.0, 0.0, 0.0)
    line = LinePath(t0, t1)
    plan = run_to_end(plan_cartesian(AUTO, line, Q_GENERAL, 100.0, None))
    assert isinstance(plan, CartesianPlan)
    assert plan.limits.v == pytest.approx(100.0 / 300.0)
    assert plan.limits.limited_by == "programmed speed 100 mm/s"
    assert np.linalg.norm(ROBOT.forward(plan.q1)[:3, 3] - t1[:3, 3]) < 1e-6
    man = run_to_end(plan_cartesian(MAN, line, Q_GENERAL, 1000.0, None))
    assert isinstance(man, CartesianPlan)
    assert man.limits.v * 300.0 <= 250.0 and "MANUAL" in man.limits.limited_by
    for speed, words in ((0.0, "outside"), (2001.0, "2000 mm/s")):
        bad = run_to_end(plan_cartesian(AUTO, line, Q_GENERAL, speed, None))
        assert isinstance(bad, Rejection) and words in bad.reason
    bad = run_to_end(plan_cartesian(AUTO, line, Q_GENERAL, 100.0, 500.0))
    assert isinstance(bad, Rejection) and "orientation speed" in bad.reason


def test_plans_are_generators_that_yield_to_the_cycle() -> None:
    t0 = ROBOT.forward(Q_GENERAL)
    t1 = t0.copy()
    t1[:3, 3] += (-300.0, 0.0, 0.0)
    gen = plan_cartesian(AUTO, LinePath(t0, t1), Q_GENERAL, 100.0, None)
    steps = 0
    while True:
        try:
            next(gen)
            steps += 1
        except StopIteration as stop:
            assert isinstance(stop.value, CartesianPlan)
            break
    assert steps > 5  # spread over several slacks


def test_movej_axes_start_and_reach_their_targets_in_the_same_cycle(rec_path: Path) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        with Recording(cell, rec_path) as rec:
            done(cell, c.MoveJ(joints_deg=TARGET, speed_percent=40.0))
            settle(cell, 0.1)
        st = cell.status()
    q = rec.rows[:, CMD_Q]
    q0, q1 = q[0], np.array(TARGET)  # q0: where the encoders put the start
    starts, ends = set(), set()
    for i in range(6):
        moved = np.flatnonzero(np.abs(q[:, i] - q0[i]) > 1e-9)
        arrived = np.flatnonzero(np.abs(q[:, i] - q1[i]) > 1e-9)
        starts.add(int(moved[0]))
        ends.add(int(arrived[-1]) + 1)  # the first row at the target for good
    assert len(starts) == 1, f"axes started in different cycles: {starts}"
    assert len(ends) == 1, f"axes arrived in different cycles: {ends}"
    # A straight line in joint space: every row is q0 + u (q1 - q0) with one u.
    u = (q - q0) / (q1 - q0)
    assert np.abs(u - u[:, :1]).max() < 1e-9
    assert np.all(np.abs(speeds(rec.rows, CMD_Q)) <= np.array(MODEL.max_speed_deg_s) * 0.4
                  + 1e-6)
    assert np.abs(np.array(st.cmd_joints_deg) - q1).max() < 1e-9


def test_movej_to_a_pose_and_with_a_configuration() -> None:
    pose = ROBOT.forward_pose(TARGET)
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        done(cell, c.MoveJ(pose=pose, speed_percent=50.0))
        st = cell.status()
        both = cell.call(c.MoveJ(joints_deg=TARGET, pose=pose))
        wrong = cell.call(c.MoveJ(pose=pose, config=("front", "up", "nowhere")))
    assert np.linalg.norm(np.array(ROBOT.forward(st.cmd_joints_deg)[:3, 3])
                          - np.array(pose[:3])) < 1e-6
    expect(both, ReplyKind.REJECTED, "either joints or a pose")
    expect(wrong, ReplyKind.REJECTED, "configuration")


Q_NEAR_WRIST = (0.0, 10.0, 30.0, 40.0, 12.0, 0.0)


def test_movel_slows_only_where_a_joint_needs_it(tmp_path: Path) -> None:
    """A fast line passing the wrist singularity at a distance: J4 limits the speed
    in the middle only; elsewhere the TCP runs faster, and no joint exceeds its limit."""
    p0 = ROBOT.forward_pose(Q_NEAR_WRIST)
    end = (p0[0], p0[1] + 600.0, p0[2], *p0[3:])
    path = LinePath(ROBOT.pose_to_matrix(p0), ROBOT.pose_to_matrix(end))
    plan = run_to_end(plan_cartesian(AUTO, path, Q_NEAR_WRIST, 1500.0, None))
    assert isinstance(plan, CartesianPlan)
    seg = np.array(plan.limits.v_segments)
    assert seg.min() < 0.9 * seg.max()  # a local limit, not one speed for the whole path
    with sim_cell(Q_NEAR_WRIST) as cell:
        power_on(cell)
        with Recording(cell, tmp_path / "rec.csv") as rec:
            done(cell, c.MoveL(pose=end, speed_mm_s=1500.0))
    rows = rec.rows
    v = speeds(rows, CMD_Q)
    assert np.all(np.abs(v) <= np.array(MODEL.max_speed_deg_s))
    tcp = np.linalg.norm(np.diff(rows[:, 13:16], axis=0), axis=1) / np.diff(rows[:, 0])
    n = len(tcp)
    middle = tcp[n // 3: 2 * n // 3].min()
    assert tcp.max() > 1.15 * middle  # faster away from the slow zone
    assert max(path.distance_mm(r[13:16]) for r in rows) < 1e-3  # and still on the line
