"""Who keeps the robot moving, on the process transport: only the caller's own calls.

The hold-to-run lease is renewed only by the thread that pressed it; the client
heartbeat only by the cell's caller thread. When that thread stops calling (a
frozen GUI), braking starts within the timeout plus two cycles plus the transit,
judged on the per-cycle samples' monotonic clock against the moment of the last
renewal, and the robot stands still within its stopping time.
"""

from __future__ import annotations

import contextlib
import threading
import time

import numpy as np
import pytest

from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.motion.speeds import LEASE_TIMEOUT_S
from er50hmi.motion.status import PauseReason, ReplyKind

from .helpers import AUTOMATIC, MANUAL, Q_GENERAL, done, expect, pose_moved, power_on

PERIOD_S = 0.002
# Lease timeout + 2 cycles + transit (the bound at 2 ms).
LEASE_BOUND_S = 0.150


def _speeds(got: np.ndarray) -> np.ndarray:
    """Commanded joint-space speed per sample (deg/s, the fastest joint)."""
    dq = np.diff(got["cmd_q_deg"], axis=0)
    return np.abs(dq).max(axis=1) / PERIOD_S


def _first_braking(got: np.ndarray, t_last: float, tcp: bool = False) -> tuple[float, float]:
    """(mono_s of the first sample after ``t_last`` slower than the cruise before it,
    mono_s when it stands still). ``tcp``: judge the TCP speed (a line's joint speeds
    change along it), else the fastest joint's."""
    v = got["tcp_speed_mm_s"][1:] if tcp else _speeds(got)
    mono = got["mono_s"][1:]
    before = v[mono <= t_last]
    cruise = float(np.median(before[-50:]))
    assert cruise > 1.0, f"not moving at the last renewal ({cruise} deg/s)"
    after = np.nonzero((mono > t_last) & (v < 0.99 * cruise))[0]
    assert len(after), "it never braked"
    i = int(after[0])
    still = np.nonzero((mono > mono[i]) & (v < 1e-9))[0]
    assert len(still), "it never stood still"
    return float(mono[i]), float(mono[int(still[0])])


def _stopped_renewing(cell: Cell, seconds: float) -> tuple[float, np.ndarray]:
    """The caller's thread stops calling the cell for ``seconds`` (after one last
    renewal); returns the time of that renewal and the samples since a while before."""
    seq = max(0, cell.samples_head() - 200)
    cell.keep_alive(0.05)
    cell.heartbeat()
    with contextlib.suppress(RuntimeError):  # renew the lease too, where this thread holds
        cell.renew_lease()
    t_last = time.monotonic()
    time.sleep(seconds)  # frozen: no call at all
    got, _, lost = cell.samples_since(seq)
    assert lost == 0
    return t_last, got


@pytest.fixture
def manual_cell():
    with Cell(transport="process", mode=MANUAL, initial_joints_deg=Q_GENERAL) as cell:
        power_on(cell)
        done(cell, c.SetSpeedMode(c.SpeedMode.MIDDLE))
        yield cell


def test_a_caller_that_stops_renewing_stops_a_manual_joint_jog(manual_cell: Cell) -> None:
    cell = manual_cell
    cell.hold_to_run(True)
    jog = cell.send(c.JogJoint(axis=1, direction=1))
    expect(cell.wait_accepted(jog), ReplyKind.ACCEPTED)
    cell.keep_alive(0.6)  # up to jog speed
    t_last, got = _stopped_renewing(cell, 1.0)
    t_brake, t_still = _first_braking(got, t_last)
    cell.hold_to_run(False)
    expect(cell.wait(jog, 5.0), ReplyKind.DONE)
    assert LEASE_TIMEOUT_S - 0.01 < t_brake - t_last <= LEASE_BOUND_S, t_brake - t_last
    assert t_still - t_brake < 0.5  # the Middle jog's stopping time (docs/motion.md)


def test_a_caller_that_stops_renewing_pauses_a_manual_movej(manual_cell: Cell) -> None:
    cell = manual_cell
    cell.hold_to_run(True)
    target = tuple(q + d for q, d in zip(Q_GENERAL, (40.0, 10.0, -20.0, 30.0, -20.0, 40.0),
                                          strict=True))
    move = cell.send(c.MoveJ(joints_deg=target, speed_percent=5.0))
    expect(cell.wait_accepted(move), ReplyKind.ACCEPTED)
    cell.keep_alive(1.0)
    t_last, got = _stopped_renewing(cell, 1.0)
    t_brake, t_still = _first_braking(got, t_last)
    assert LEASE_TIMEOUT_S - 0.01 < t_brake - t_last <= LEASE_BOUND_S, t_brake - t_last
    assert t_still - t_brake < 1.0
    st = cell.status()
    assert st.paused and 0.0 < st.progress < 1.0 and st.pause_reason is PauseReason.LEASE
    # Held again and resumed, it finishes on its path.
    done(cell, c.Resume())
    expect(cell.wait(move, 60.0), ReplyKind.DONE)
    cell.hold_to_run(False)


def test_a_caller_whose_heartbeat_stops_pauses_an_automatic_movel() -> None:
    with Cell(transport="process", mode=AUTOMATIC, initial_joints_deg=Q_GENERAL,
              heartbeat_timeout_s=0.3) as cell:
        power_on(cell)
        p = cell.status().tcp_pose
        move = cell.send(c.MoveL(pose=pose_moved(p, dx=-250.0), speed_mm_s=100.0))
        expect(cell.wait_accepted(move), ReplyKind.ACCEPTED)
        cell.keep_alive(0.8)
        t_last, got = _stopped_renewing(cell, 1.2)
        t_brake, t_still = _first_braking(got, t_last, tcp=True)
        events = [e for e in cell.events() if e.code == "client_lost"]
        st = cell.status()
        assert st.paused and 0.0 < st.progress < 1.0 and events
        assert st.pause_reason is PauseReason.HEARTBEAT
        assert 0.3 - 0.01 < t_brake - t_last <= 0.3 + LEASE_BOUND_S - LEASE_TIMEOUT_S
        assert t_still - t_brake < 1.0
        # The pause holds until an explicit Resume; then the line is finished.
        cell.keep_alive(0.3)
        assert cell.status().paused
        done(cell, c.Resume())
        expect(cell.wait(move, 30.0), ReplyKind.DONE)


def test_only_the_caller_thread_can_beat_and_only_the_holder_can_renew() -> None:
    with Cell(transport="thread", sim_time=True, initial_joints_deg=Q_GENERAL) as cell:
        errors: list[str] = []

        def other() -> None:
            for fn in (cell.heartbeat, cell.renew_lease):
                try:
                    fn()
                except RuntimeError as exc:
                    errors.append(str(exc))

        cell.hold_to_run(True)
        t = threading.Thread(target=other)
        t.start()
        t.join()
        cell.hold_to_run(False)
    assert len(errors) == 2 and "caller" in errors[0] and "hold" in errors[1]


def test_a_stalled_motion_process_is_reported_as_not_responding() -> None:
    import os
    import signal

    from er50hmi.motion import guards

    with Cell(transport="process", mode=AUTOMATIC, initial_joints_deg=Q_GENERAL,
              not_responding_s=0.3) as cell:
        assert not cell.status().controller_not_responding
        os.kill(cell._proc.pid, signal.SIGSTOP)  # alive but stalled
        try:
            time.sleep(0.5)
            st = cell.status()
            assert st.controller_not_responding and not st.controller_lost
            assert "not responding" in guards.can_move(st).reason
        finally:
            os.kill(cell._proc.pid, signal.SIGCONT)
        back = cell.wait_until(lambda s: not s.controller_not_responding, 5.0)
        assert back is not None
        codes = [e.code for e in cell.events()]
    assert codes.index("not_responding") < codes.index("responding")


def test_status_reads_from_several_client_threads_never_tear() -> None:
    with Cell(transport="process", mode=AUTOMATIC, initial_joints_deg=Q_GENERAL) as cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=(0.0, 0.0, 20.0, 0.0, 30.0, 0.0),
                                 speed_percent=20.0))
        bad: list[str] = []

        def reader() -> None:
            last = 0
            for _ in range(2000):
                st = cell.status()
                if st.seq < last or len(st.joints_deg) != 6:
                    bad.append(f"seq {st.seq} after {last}")
                last = st.seq

        threads = [threading.Thread(target=reader) for _ in range(3)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        expect(cell.wait(move, 60.0), ReplyKind.DONE)
    assert not bad, bad[:5]
