"""Joint jog on the real worker in real time (MANUAL, hold-to-run held):
start, release, the lease, the joint range, and what refuses a jog."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from er50hmi.motion import commands as c
from er50hmi.motion.status import GroupState, ReplyKind

from .helpers import (
    ACT_Q,
    CMD_Q,
    MODEL,
    Q_GENERAL,
    Recording,
    T,
    done,
    expect,
    first_index,
    held,
    jog_stopping_time_s,
    power_on,
    rt_cell,
    sim_cell,
    speeds,
    wait_status,
)

MARGIN_S = 0.01


def test_jog_j1_then_release_decelerates_at_once_and_stops_in_time(rec_path: Path) -> None:
    slow = MODEL.max_speed_deg_s[0] * 0.02
    with rt_cell(Q_GENERAL) as cell:
        power_on(cell)
        q1_start = cell.status().joints_deg[0]
        with held(cell), Recording(cell, rec_path) as rec:
            jog = cell.send(c.JogJoint(axis=1, direction=1))
            expect(cell.wait_accepted(jog), ReplyKind.ACCEPTED)
            cell.keep_alive(0.5)
            t_before = cell.status().t_s
            done(cell, c.JogStop())
            t_reply = cell.status().t_s  # the release cycle is at or before this one
            expect(cell.wait(jog, 5.0), ReplyKind.DONE)
            cell.keep_alive(0.25)
        st = cell.status()
    rows = rec.rows
    v = speeds(rows, CMD_Q)[:, 0]
    t = rows[1:, T]
    # J1 ran forward at the Slow speed (2 % of 170 deg/s) and only J1 moved.
    assert abs(v.max() - slow) < 1e-6
    assert st.joints_deg[0] - q1_start > 0.3 * slow
    others = rows[:, CMD_Q][:, 1:]
    assert np.ptp(others, axis=0).max() < 1e-9
    # Steady speed up to the release; from the release on the speed never rises.
    assert abs(v[t <= t_before][-1] - slow) < 1e-6
    after = v[t >= t_before]
    assert np.all(np.diff(after) <= 1e-9), "J1 speed rose after the jog button was released"
    # The deceleration started no later than the cycle that applied JogStop.
    i_release = first_index((t >= t_before) & (v < slow - 1e-9))
    assert t[i_release] <= t_reply + 1e-9
    # Commanded standstill within v/a + a/j of the Slow mode; the plant follows.
    stop_s = jog_stopping_time_s(1, c.SpeedMode.SLOW)
    i_still = first_index((t > t[i_release]) & (np.abs(v) < 1e-9))
    assert t[i_still] - t[i_release] <= stop_s + MARGIN_S
    assert np.all(np.abs(v[i_still:]) < 1e-9)
    va = speeds(rows, ACT_Q)[:, 0]
    i_act = first_index((t > t[i_release]) & (np.abs(va) < 1e-3))
    assert t[i_act] - t[i_release] <= stop_s + 0.05
    assert st.group_state is GroupState.STANDBY and not st.moving


def test_lease_not_renewed_stops_the_jog_by_itself(rec_path: Path) -> None:
    """Only the holding thread's own calls renew the lease: when it stops calling,
    the jog stops within the lease timeout plus its stopping time."""
    with rt_cell(Q_GENERAL) as cell:
        power_on(cell)
        done(cell, c.SetSpeedMode(c.SpeedMode.MIDDLE))
        with Recording(cell, rec_path) as rec:
            cell.hold_to_run(True)
            cell.keep_alive(0.02)
            jog = cell.send(c.JogJoint(axis=2, direction=-1))
            expect(cell.wait_accepted(jog), ReplyKind.ACCEPTED)
            cell.keep_alive(0.3)
            t_release = cell.status().t_s
            # The holding thread stops renewing (a frozen GUI): the lease runs out.
            time.sleep(0.1 + 0.05 + jog_stopping_time_s(2, c.SpeedMode.MIDDLE) + MARGIN_S)
            cell.hold_to_run(False)
            reply = cell.wait(jog, 5.0)
            cell.keep_alive(0.05)
        events = cell.events()
        st = cell.status()
    expect(reply, ReplyKind.DONE)
    assert any(e.code == "lease" for e in events), events
    assert not st.lease_alive and st.group_state is GroupState.STANDBY
    rows = rec.rows
    v = speeds(rows, CMD_Q)[:, 1]
    t = rows[1:, T]
    assert v.min() < -1.0  # it did jog J2 backwards (Middle, held below 250 mm/s)
    i_still = first_index((t > t_release) & (np.abs(v) < 1e-9))
    limit = t_release + 0.1 + 0.05 + jog_stopping_time_s(2, c.SpeedMode.MIDDLE) + MARGIN_S
    assert t[i_still] <= limit, (t[i_still] - t_release)
    assert np.all(np.abs(v[i_still:]) < 1e-9)


@pytest.mark.parametrize("speed", [c.SpeedMode.HIGH, c.SpeedMode.MIDDLE])
def test_joint_jog_stops_at_the_range_limit_and_never_beyond(rec_path: Path, speed) -> None:
    from er50hmi.motion.guards import AT_LIMIT_DEG

    start = (0.0, -20.0, 30.0, 0.0, 110.0, 0.0)
    hi = MODEL.max_deg[4]
    assert hi == 120.0
    with rt_cell(start) as cell:
        power_on(cell)
        done(cell, c.SetSpeedMode(speed))
        with held(cell), Recording(cell, rec_path) as rec:
            jog = cell.send(c.JogJoint(axis=5, direction=1))
            reply = cell.wait(jog, 5.0)
            cell.keep_alive(0.15)
            st = cell.status()
            # Jogging further toward the limit is refused, naming it.
            again = cell.call(c.JogJoint(axis=5, direction=1), 5.0)
    expect(reply, ReplyKind.DONE, "J5", "range limit", "120")
    rows = rec.rows
    assert rows[:, CMD_Q][:, 4].max() <= hi
    assert rows[:, ACT_Q][:, 4].max() <= hi
    # It ends at the limit (braked with a margin, then crept the rest), so the guard that
    # refuses a further jog toward it agrees with the "stopped at its range limit".
    assert st.cmd_joints_deg[4] >= hi - AT_LIMIT_DEG, st.cmd_joints_deg[4]
    assert any("J5" in w for w in st.warnings), st.warnings
    expect(again, ReplyKind.REJECTED, "J5", "range limit")


def test_jog_in_manual_needs_the_enabling_switch() -> None:
    with rt_cell(Q_GENERAL) as cell:
        power_on(cell)
        reply = cell.call(c.JogJoint(axis=1, direction=1), 5.0)
        expect(reply, ReplyKind.REJECTED, "hold-to-run")
        assert not cell.status().moving


def test_joint_jog_rejected_while_the_group_moves() -> None:
    with rt_cell(Q_GENERAL) as cell:
        power_on(cell)
        with held(cell):
            move = cell.send(c.MoveJ(joints_deg=(15.0, -20.0, 30.0, 10.0, 60.0, 80.0),
                                     speed_percent=5.0))
            expect(cell.wait_accepted(move), ReplyKind.ACCEPTED)
            wait_status(cell, lambda s: s.group_state is GroupState.MOVING, 5.0)
            reply = cell.call(c.JogJoint(axis=3, direction=1), 5.0)
            done(cell, c.Abort(), 5.0)
            expect(cell.wait(move, 5.0), ReplyKind.FAILED, "aborted")
    expect(reply, ReplyKind.REJECTED, "standstill", "GroupMoving")


def test_automatic_refuses_jog_mentioning_manual() -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        expect(cell.call(c.JogJoint(axis=1, direction=1)), ReplyKind.REJECTED, "MANUAL")
        expect(cell.call(c.JogCartesian(axis=c.CartesianAxis.X, direction=1)),
               ReplyKind.REJECTED, "MANUAL")
        assert cell.status().group_state is GroupState.STANDBY


def test_jog_refused_unpowered_mentions_power() -> None:
    with sim_cell(Q_GENERAL, mode=c.OperatingMode.MANUAL) as cell:
        cell.hold_to_run(True)
        reply = cell.call(c.JogJoint(axis=1, direction=1))
        cell.hold_to_run(False)
    expect(reply, ReplyKind.REJECTED, "power")


def test_jog_with_a_bad_direction_or_axis_is_rejected() -> None:
    with rt_cell(Q_GENERAL) as cell:
        power_on(cell)
        with held(cell):
            expect(cell.call(c.JogJoint(axis=1, direction=0), 5.0), ReplyKind.REJECTED,
                   "direction")
            expect(cell.call(c.JogJoint(axis=7, direction=1), 5.0), ReplyKind.REJECTED,
                   "no axis 7")
        assert cell.status().group_state is GroupState.STANDBY
