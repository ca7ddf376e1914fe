"""Recording every cycle to CSV on the real worker: exact header, one row per
cycle with nothing lost (simulated and real time), the program line in `line`."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.motion.recorder import COLUMNS
from er50hmi.motion.status import ReplyKind

from .helpers import (
    CMD_P,
    CMD_Q,
    DT,
    LINE,
    Q_GENERAL,
    ROBOT,
    T,
    done,
    expect,
    pose_moved,
    power_on,
    read_csv,
    ring_rows,
    rt_cell,
    settle,
    sim_cell,
)


def _check_one_row_per_cycle(data: np.ndarray) -> None:
    dts = np.diff(data[:, T])
    # t_s is written with 6 decimals: consecutive rows differ by the period exactly.
    assert np.all(np.abs(dts - DT) < 1.5e-6), f"gaps or repeats: {sorted(set(dts.round(6)))}"
    assert len(data) == round((data[-1, T] - data[0, T]) / DT) + 1


def _record_a_movel(cell: Cell, path: Path, tag: int) -> tuple[np.ndarray, int, float, float]:
    target = pose_moved(cell.status().tcp_pose, -120.0, 40.0)
    done(cell, c.StartRecording(str(path)))
    assert cell.status().recording == str(path)
    t_start = cell.status().t_s
    done(cell, c.MoveL(pose=target, speed_mm_s=400.0, tag=tag))
    settle(cell, 0.1)
    t_stop = cell.status().t_s
    reply = done(cell, c.StopRecording())
    assert reply.reason == str(path)
    assert cell.status().recording == ""
    rows_written = cell.worker.recorder.rows_written
    return ring_rows(cell), rows_written, t_start, t_stop


def test_csv_has_the_columns_one_row_per_cycle_and_the_movel_tag(rec_path: Path) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        ring, rows_written, t_start, t_stop = _record_a_movel(cell, rec_path, tag=42)
    header, data = read_csv(rec_path)
    assert tuple(header) == COLUMNS
    assert len(header) == 26
    _check_one_row_per_cycle(data)
    assert rows_written == len(data)
    # The recording spans the whole command window (first row at the start, last at the stop).
    assert data[0, T] <= t_start + DT and data[-1, T] >= t_stop - DT
    # Nothing lost: every cycle the worker ran while streaming is in the file, equal
    # to what it kept in its ring.
    sel = ring[(ring[:, T] >= data[0, T] - 1e-7) & (ring[:, T] <= data[-1, T] + 1e-7)]
    assert len(sel) == len(data)
    assert np.abs(sel[:, :LINE] - data[:, :LINE]).max() < 1e-5
    # The line column carries the tag during the MoveL, 0 before and after it.
    tags = data[:, LINE]
    assert set(np.unique(tags)) == {0.0, 42.0}
    moving = np.flatnonzero(tags == 42)
    assert np.all(np.diff(moving) == 1), "the tagged rows are not contiguous"
    assert tags[0] == 0 and tags[-1] == 0
    p = data[:, CMD_P][:, :3]
    assert np.linalg.norm(p[moving[-1]] - p[moving[0]]) > 100.0  # the line moved there
    # Poses in the file are the forward kinematics of the joints in the same row.
    for row in data[:: max(1, len(data) // 20)]:
        pose = ROBOT.forward_pose(row[CMD_Q])
        assert np.allclose(pose[:3], row[CMD_P][:3], atol=2e-6)


def test_recording_in_real_time_loses_no_cycle(rec_path: Path) -> None:
    with rt_cell(Q_GENERAL, mode=c.OperatingMode.AUTOMATIC) as cell:
        power_on(cell)
        done(cell, c.StartRecording(str(rec_path)))
        done(cell, c.MoveJ(joints_deg=(25.0, -15.0, 35.0, 20.0, 50.0, 30.0),
                           speed_percent=30.0), 10.0)
        time.sleep(0.1)
        done(cell, c.StopRecording())
        rows_written = cell.worker.recorder.rows_written
    header, data = read_csv(rec_path)
    assert tuple(header) == COLUMNS
    _check_one_row_per_cycle(data)
    assert rows_written == len(data) and len(data) > 100


def test_recording_errors_are_rejected_with_the_reason(tmp_path: Path) -> None:
    with sim_cell(Q_GENERAL) as cell:
        expect(cell.call(c.StopRecording()), ReplyKind.REJECTED, "not recording")
        expect(cell.call(c.StartRecording(str(tmp_path / "missing" / "x.csv"))),
               ReplyKind.REJECTED, "does not exist")
        done(cell, c.StartRecording(str(tmp_path / "a.csv")))
        expect(cell.call(c.StartRecording(str(tmp_path / "b.csv"))), ReplyKind.REJECTED,
               "already recording")
        done(cell, c.StopRecording())
    assert (tmp_path / "a.csv").read_text().splitlines()[0] == ",".join(COLUMNS)


def test_closing_the_cell_while_recording_writes_everything(rec_path: Path) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        done(cell, c.StartRecording(str(rec_path)))
        done(cell, c.MoveJ(joints_deg=(25.0, -15.0, 35.0, 20.0, 50.0, 30.0)))
        t_last = cell.status().t_s
    _, data = read_csv(rec_path)
    _check_one_row_per_cycle(data)
    assert data[-1, T] >= t_last - DT
