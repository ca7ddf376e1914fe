"""The motion-process transport (the HMI's default): the same jog, MoveL and
E-stop as in-process, and either side noticing when the other is gone."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.motion.path import LinePath
from er50hmi.motion.status import GroupState, ReplyKind

from .helpers import (
    AUTOMATIC,
    CMD_P,
    CMD_Q,
    MODEL,
    Q_GENERAL,
    ROBOT,
    Recording,
    T,
    check_estop_ramp,
    done,
    expect,
    held,
    pose_moved,
    power_on,
    speeds,
    wait_status,
)

FAR = (-60.0, 20.0, 100.0, -80.0, 100.0, -100.0)
CSV_TOL = 2e-3  # deg/s: speeds from 6-decimal CSV positions at 2 ms


def test_jog_movel_and_estop_through_the_motion_process(tmp_path: Path) -> None:
    with Cell(transport="process", initial_joints_deg=Q_GENERAL) as cell:
        # A reply implies the status already shows it (no waiting, no polling).
        power = cell.send(c.Power(on=True))
        expect(cell.wait(power), ReplyKind.DONE)
        st = cell.status()
        assert st.powered and st.group_state is GroupState.STANDBY and st.last_id == power
        # Jog +J1 for 0.3 s (MANUAL, enabling switch held), then release.
        q1 = st.joints_deg[0]
        with held(cell), Recording(cell, tmp_path / "jog.csv") as jog_rec:
            jog = cell.send(c.JogJoint(axis=1, direction=1))
            expect(cell.wait_accepted(jog), ReplyKind.ACCEPTED)
            cell.keep_alive(0.3)
            done(cell, c.JogStop())
            expect(cell.wait(jog), ReplyKind.DONE)
            cell.keep_alive(0.1)
        v = speeds(jog_rec.rows, CMD_Q)[:, 0]
        assert abs(v.max() - MODEL.max_speed_deg_s[0] * 0.02) < CSV_TOL
        assert np.all(np.abs(v[-20:]) <= CSV_TOL)  # at standstill again
        assert cell.status().joints_deg[0] - q1 > 0.5
        # A MoveL in AUTOMATIC: on the line every cycle, at the target at the end.
        mode = cell.send(c.SetMode(AUTOMATIC))
        expect(cell.wait(mode), ReplyKind.DONE)
        assert cell.status().mode is AUTOMATIC
        q_start = cell.status().cmd_joints_deg
        target = pose_moved(cell.status().tcp_pose, -150.0, 80.0, 40.0)
        with Recording(cell, tmp_path / "movel.csv") as line_rec:
            move = cell.send(c.MoveL(pose=target, speed_mm_s=500.0, tag=7))
            expect(cell.wait(move), ReplyKind.DONE)
            assert cell.status().last_id == move
        rows = line_rec.rows
        line = LinePath(ROBOT.forward(q_start), ROBOT.pose_to_matrix(target))
        assert max(line.distance_mm(p) for p in rows[:, CMD_P][:, :3]) < 0.001
        assert np.linalg.norm(rows[-1, CMD_P][:3] - np.array(target[:3])) < 0.001
        assert 7 in rows[:, -1]
        # The E-stop during a fast MoveJ brakes as in-process and disables the drives.
        with Recording(cell, tmp_path / "estop.csv") as estop_rec:
            fast = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=100.0))
            wait_status(cell, lambda s: s.progress > 0.3, what="30 % of the MoveJ")
            done(cell, c.EmergencyStop())
            expect(cell.wait(fast), ReplyKind.FAILED, "emergency stop")
            st = wait_status(cell, lambda s: all(d == "switch on disabled"
                                                 for d in s.drive_states), 5.0)
        events = cell.events()
        assert st.estop_latched and not st.powered
        t_estop = next(e.t_s for e in events if e.code == "estop")
        v0 = check_estop_ramp(estop_rec.rows, t_estop, CSV_TOL)
        assert v0.max() > 100.0
        expect(cell.call(c.Power(on=True)), ReplyKind.REJECTED, "emergency stop")
        q_before = np.array(cell.status().joints_deg)
        done(cell, c.Reset())
        assert np.abs(np.array(cell.status().joints_deg) - q_before).max() < 0.001


CLIENT = textwrap.dedent("""
    import os, sys, time
    from er50hmi.motion import commands as c
    from er50hmi.motion.cell import Cell

    def main():
        pid_file, rec_file = sys.argv[1], sys.argv[2]
        cell = Cell(transport="process", mode=c.OperatingMode.AUTOMATIC,
                    initial_joints_deg={q0!r})
        cell.start()
        assert cell.call(c.Power(on=True)).kind.value == "done"
        assert cell.call(c.StartRecording(rec_file)).kind.value == "done"
        move = cell.send(c.MoveJ(joints_deg={far!r}, speed_percent=20.0))
        assert cell.wait_accepted(move).kind.value == "accepted"
        while cell.status().progress < 0.1:
            time.sleep(0.01)
        with open(pid_file + ".tmp", "w") as f:
            f.write(str(cell._proc.pid))
        os.replace(pid_file + ".tmp", pid_file)
        cell.keep_alive(600)

    if __name__ == "__main__":
        main()
""")


def _alive(pid: int) -> bool:
    """Running (a zombie left to an init that does not reap counts as gone)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


def test_killing_the_client_stops_the_motion_and_ends_the_motion_process(
        tmp_path: Path) -> None:
    script = tmp_path / "client.py"
    script.write_text(CLIENT.format(q0=Q_GENERAL, far=FAR))
    pid_file, rec_file = tmp_path / "motion.pid", tmp_path / "cycles.csv"
    client = subprocess.Popen([sys.executable, str(script), str(pid_file), str(rec_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    motion_pid = None
    try:
        deadline = time.monotonic() + 30.0
        while not pid_file.exists():
            assert client.poll() is None, client.stderr.read().decode() if client.stderr else ""
            assert time.monotonic() < deadline, "the client never started its motion"
            time.sleep(0.02)
        motion_pid = int(pid_file.read_text())
        assert _alive(motion_pid)
        client.send_signal(signal.SIGKILL)
        client.wait(10)
        t_kill = time.monotonic()
        while _alive(motion_pid) and time.monotonic() - t_kill < 10.0:
            time.sleep(0.05)
        gone_after = time.monotonic() - t_kill
        assert not _alive(motion_pid), "the motion process outlived its client by 10 s"
    finally:
        if client.poll() is None:
            client.kill()
            client.wait(10)
        if client.stderr:
            client.stderr.close()
        if motion_pid is not None and _alive(motion_pid):
            os.kill(motion_pid, signal.SIGKILL)
    assert gone_after > 0.3  # it waited for the heartbeat to time out, then stopped
    # The recording was closed on the way out: the MoveJ was braked to a standstill
    # short of its target, not left running or finished.
    lines = rec_file.read_text().splitlines()
    data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    v = speeds(data, CMD_Q)
    assert np.abs(v).max() > 1.0  # it was moving
    # Braked along the MoveJ to a standstill (the last row is the setpoint taking
    # the actual position when the drives switched off: at most the following error).
    mag = np.abs(v[-60:-1])
    assert np.all(np.diff(mag, axis=0) <= CSV_TOL), "it did not brake to a stop"
    assert mag[-1].max() <= CSV_TOL
    assert np.abs(v[-1]).max() * 0.002 < 0.01
    assert np.abs(data[-1, CMD_Q] - np.array(FAR)).max() > 1.0
    assert np.all(np.abs(v) <= np.array(MODEL.max_speed_deg_s))
    assert np.all(np.diff(data[:, T]) > 0)


@pytest.mark.parametrize("then", ["call", "send"])
def test_killing_the_motion_process_is_reported_as_controller_lost(then: str) -> None:
    with Cell(transport="process", initial_joints_deg=Q_GENERAL,
              mode=AUTOMATIC) as cell:
        power_on(cell)
        cell.kill_motion_process()
        deadline = time.monotonic() + 5.0
        while not cell.status().controller_lost and time.monotonic() < deadline:
            time.sleep(0.02)
        st = cell.status()
        events = cell.events()
        if then == "call":
            reply = cell.call(c.MoveJ(joints_deg=FAR), 5.0)
        else:
            reply = cell.wait(cell.send(c.Power(on=False)), 5.0)
    assert st.controller_lost and "controller lost" in st.error
    assert any(e.code == "controller_lost" for e in events), events
    assert reply.kind in (ReplyKind.REJECTED, ReplyKind.FAILED)
    assert "controller lost" in reply.reason
