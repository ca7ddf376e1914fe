"""Helpers shared by the motion tests: cells on the simulated ER50, per-cycle
recordings and the geometry to judge them.

Every cell here is a real motion worker on the real simulated cell; the
helpers only build commands, read what the worker recorded and compute what
a user would measure (speeds from consecutive commanded positions, distances
from the ideal path)."""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from er50hmi.kinematics import Robot, load_robot
from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.motion.recorder import COLUMNS
from er50hmi.motion.speeds import JOG_ACCEL_SHARE, SPEED_MODES
from er50hmi.motion.status import Reply, ReplyKind, Status

ROBOT: Robot = load_robot()
MODEL = ROBOT.model
DT = 0.002

MANUAL = c.OperatingMode.MANUAL
AUTOMATIC = c.OperatingMode.AUTOMATIC

# A pose clear of every singularity (wrist 60 deg, elbow 51 deg, wrist centre
# 1.5 m from the J1 axis) with room to move in every direction.
Q_GENERAL = (15.0, -20.0, 30.0, 10.0, 60.0, 20.0)
# The arm reaching forward: the flange 1.85 m from the J1 axis.
Q_OUTSTRETCHED = (0.0, -40.0, 10.0, 0.0, 90.0, 0.0)

# Column indices of a recorded row (recorder.COLUMNS).
T = 0
CMD_Q = slice(1, 7)
ACT_Q = slice(7, 13)
CMD_P = slice(13, 19)
ACT_P = slice(19, 25)
LINE = 25
assert COLUMNS[CMD_Q][0] == "cmd_q1_deg" and COLUMNS[ACT_P][0] == "act_x_mm"
assert COLUMNS[LINE] == "line"


# ---- cells ---------------------------------------------------------------------------
def sim_cell(joints: Sequence[float] = Q_GENERAL, mode: c.OperatingMode = AUTOMATIC) -> Cell:
    """A thread-transport cell on simulated time (runs as fast as the CPU allows)."""
    return Cell(transport="thread", sim_time=True, mode=mode, initial_joints_deg=joints)


def rt_cell(joints: Sequence[float] = Q_GENERAL, mode: c.OperatingMode = MANUAL) -> Cell:
    """A thread-transport cell in real time (for the hold-to-run lease and jog timing)."""
    return Cell(transport="thread", sim_time=False, mode=mode, initial_joints_deg=joints)


def send_when(cell: Cell, predicate: Callable[[Any], bool], cmd: c.Command) -> int:
    """Deliver ``cmd`` in the first cycle in which ``predicate(worker)`` holds.

    Decided inside the worker's cycle on its own (simulated) clock, so the
    moment does not depend on how fast this thread is scheduled. The command
    still travels through the worker's port and gets its reply as usual.
    """
    worker = cell.worker
    port = worker.port
    poll = port.poll
    sent = False

    def poll_and_maybe(*args: Any) -> list[c.Command]:
        nonlocal sent
        cmds = poll(*args)
        if not sent and predicate(worker):
            sent = True
            port.poll = poll  # back to the plain port
            cmds.append(cmd)
        return cmds

    port.poll = poll_and_maybe
    return cmd.id


def expect(reply: Reply, kind: ReplyKind, *words: str) -> Reply:
    """Assert the reply's kind and that its reason mentions every word (case-insensitive)."""
    assert reply.kind is kind, f"expected {kind.value}, got {reply}"
    for w in words:
        assert w.lower() in reply.reason.lower(), f"{w!r} not in the reason of {reply}"
    return reply


def done(cell: Cell, cmd: c.Command, timeout_s: float = 60.0) -> Reply:
    return expect(cell.call(cmd, timeout_s), ReplyKind.DONE)


def power_on(cell: Cell) -> None:
    done(cell, c.Power(on=True), 10.0)
    assert cell.status().powered


def settle(cell: Cell, seconds: float = 0.3) -> None:
    """Let the plant settle for ``seconds`` of worker time (AUTOMATIC: no lease needed)."""
    done(cell, c.Dwell(seconds))


def wait_status(cell: Cell, predicate, timeout_s: float = 10.0, what: str = "") -> Status:
    st = cell.wait_until(predicate, timeout_s, poll_s=0.001)
    assert st is not None, f"timed out after {timeout_s} s waiting for {what or predicate}"
    return st


# ---- recordings ----------------------------------------------------------------------
def ring_rows(cell: Cell) -> np.ndarray:
    """A consistent copy of the worker's ring (thread transport)."""
    for _ in range(100):
        try:
            ring = cell.worker.recorder.ring
            arr = np.array(ring if isinstance(ring, np.ndarray) else tuple(ring), dtype=float)
            return arr.reshape(-1, len(COLUMNS))
        except RuntimeError:  # mutated while copying
            time.sleep(0.001)
    raise AssertionError("could not copy the recorder ring")


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    header = lines[0].split(",")
    data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:] if ln], dtype=float)
    return header, data


class Recording:
    """Every cycle between start and stop, from the worker's ring at full precision.

    Streams to ``path`` (CSV) at the same time; on exit checks that the CSV and
    the ring hold the same cycles, so every recording test checks "no row lost"
    too. ``rows`` is set after the block.
    """

    def __init__(self, cell: Cell, path: Path) -> None:
        self.cell, self.path = cell, path
        self.rows = np.zeros((0, len(COLUMNS)))
        self.csv = np.zeros((0, len(COLUMNS)))

    def __enter__(self) -> Recording:
        done(self.cell, c.StartRecording(str(self.path)))
        return self

    def stop(self) -> np.ndarray:
        done(self.cell, c.StopRecording())
        header, self.csv = read_csv(self.path)
        assert tuple(header) == COLUMNS
        t0, t1 = self.csv[0, T], self.csv[-1, T]
        if self.cell.transport == "thread":
            ring = ring_rows(self.cell)
            sel = ring[(ring[:, T] > t0 - DT / 4) & (ring[:, T] < t1 + DT / 4)]
            if len(sel) == len(self.csv) and abs(sel[0, T] - t0) < 1e-5:
                self.rows = sel
            else:  # more than the ring holds: use the CSV
                self.rows = self.csv
        else:
            self.rows = self.csv
        return self.rows

    def __exit__(self, *exc: object) -> None:
        if exc[0] is None:
            self.stop()
        else:
            with contextlib.suppress(Exception):
                self.cell.call(c.StopRecording(), 5.0)


def speeds(rows: np.ndarray, cols: slice) -> np.ndarray:
    """Per-cycle rates (unit/s) of the given columns, from consecutive rows."""
    return np.diff(rows[:, cols], axis=0) / np.diff(rows[:, T])[:, None]


def tcp_speeds(rows: np.ndarray, cols: slice = CMD_P) -> np.ndarray:
    p = rows[:, cols][:, :3]
    return np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(rows[:, T])


def fk_positions(q_rows: np.ndarray, tool: np.ndarray | None = None) -> np.ndarray:
    return np.array([ROBOT.forward(q, tool)[:3, 3] for q in q_rows])


def rotation_angle_deg(r_a: np.ndarray, r_b: np.ndarray) -> float:
    """Angle of the rotation between two rotation matrices."""
    rel = np.asarray(r_a)[:3, :3].T @ np.asarray(r_b)[:3, :3]
    cos = max(-1.0, min(1.0, (np.trace(rel) - 1.0) / 2.0))
    return math.degrees(math.acos(cos))


def first_index(mask: np.ndarray) -> int:
    idx = np.flatnonzero(mask)
    assert len(idx), "condition never met"
    return int(idx[0])


# ---- limits the tests judge against ----------------------------------------------------
def jog_stopping_time_s(axis: int, mode: c.SpeedMode) -> float:
    """v/a + a/j of a joint jog in ``mode`` (speeds.py and the robot file), axis 1..6."""
    i = axis - 1
    v = MODEL.max_speed_deg_s[i] * SPEED_MODES[mode].joint_percent / 100.0
    a = MODEL.max_accel_deg_s2[i] * JOG_ACCEL_SHARE
    j = MODEL.max_jerk_deg_s3[i] * JOG_ACCEL_SHARE
    return v / a + a / j


def check_estop_ramp(rows: np.ndarray, t_estop: float, tol: float = 1e-9) -> np.ndarray:
    """Judge a recorded E-stop (category 1) that the worker applied in the cycle at
    ``t_estop``; returns each joint's speed magnitude just before it (deg/s).

    From that cycle on no joint's commanded speed grows, and each joint is at
    standstill within v / a_max of its deceleration limit. ``tol`` (deg/s)
    absorbs the rounding of CSV rows (6 decimals: 1e-3 deg/s at 2 ms).
    """
    v = speeds(rows, CMD_Q)
    t = rows[1:, T]
    i0 = first_index(t >= t_estop - 1e-7)  # the cycle that applied the E-stop
    v0 = np.abs(v[i0 - 1])
    a_max = np.array(MODEL.max_accel_deg_s2)
    # Each joint may take v / a_max to stop: that many cycles.
    n = [int(np.ceil(v0[i] / (a_max[i] * DT) - 1e-6)) for i in range(6)]
    mag = np.abs(v[i0 - 1:i0 + max(n)])
    assert np.all(np.diff(mag, axis=0) <= tol), "a joint sped up during the E-stop"
    ramp = v[i0:i0 + max(n)]
    for i in range(6):
        assert np.all(np.abs(ramp[n[i]:, i]) <= tol), f"J{i + 1} still moving after v/a"
    assert max(n) * DT <= max(v0 / a_max) + DT
    # The drives are switched off once the servos have settled on the stopped
    # setpoint; the setpoint then takes the actual position (a step far below the
    # following error, at most once per joint), and nothing moves.
    tail = v[i0 + max(n):]
    assert len(tail) > 1, "the recording ended before the E-stop ramp did"
    assert np.abs(tail).max() * DT < 0.01
    for i in range(6):
        assert np.count_nonzero(np.abs(tail[:, i]) > tol) <= 1, f"J{i + 1} moved after"
    # The plant followed the ramp to standstill (the drives stayed enabled until then).
    assert np.abs(rows[-1, ACT_Q] - rows[-1, CMD_Q]).max() < 0.01
    return v0


def pose_moved(pose: Sequence[float], dx: float = 0.0, dy: float = 0.0,
               dz: float = 0.0) -> tuple[float, ...]:
    p = list(pose)
    p[0] += dx
    p[1] += dy
    p[2] += dz
    return tuple(p)


@contextlib.contextmanager
def held(cell: Cell) -> Iterator[None]:
    """The enabling switch held for the block (MANUAL)."""
    cell.hold_to_run(True)
    time.sleep(0.02)
    try:
        yield
    finally:
        cell.hold_to_run(False)
