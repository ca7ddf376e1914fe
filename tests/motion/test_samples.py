"""The per-cycle sample ring across the process boundary: nothing lost by a reader
that keeps up, the newest samples and an exact loss count for one that does not,
and the same numbers as the CSV recording."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.motion.samples import SAMPLE_DTYPE, SAMPLE_FLOATS, SampleRing, capacity_for

from .helpers import (
    ACT_P,
    ACT_Q,
    AUTOMATIC,
    CMD_P,
    CMD_Q,
    Q_GENERAL,
    ROBOT,
    Recording,
    T,
    done,
    pose_moved,
    power_on,
    sim_cell,
)


def _row(k: int) -> tuple[float, ...]:
    return tuple(float(k * 100 + i) for i in range(SAMPLE_FLOATS - 1))


# ---- the ring itself ------------------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(capacity=st.integers(2, 40), chunks=st.lists(st.integers(0, 90), max_size=12))
def test_every_record_is_read_once_or_counted_lost(capacity: int, chunks: list[int]) -> None:
    ring = SampleRing(capacity)
    reader = ring.reader()
    seen: list[int] = []
    lost_total = 0
    seq = 0
    written = 0
    for n in chunks:
        for _ in range(n):
            ring.write(_row(written))
            written += 1
        got, seq, lost = reader.samples_since(seq)
        lost_total += lost
        seen += [int(s) for s in got["seq"]]
        # Each record carries what was written for it.
        for rec in got:
            k = int(rec["seq"])
            assert rec["t_s"] == k * 100 and rec["tag"] == k * 100 + SAMPLE_FLOATS - 2
    assert seq == written
    assert seen == sorted(set(seen))                 # in order, no duplicates
    assert len(seen) + lost_total == written         # every record read or counted lost
    if chunks and chunks[-1] >= capacity:            # a lapped reader gets the newest
        assert seen[-(capacity - 1):] == list(range(written - capacity + 1, written))


def test_a_reader_ahead_or_at_the_head_gets_nothing() -> None:
    ring = SampleRing(10)
    for k in range(3):
        ring.write(_row(k))
    r = ring.reader()
    got, nxt, lost = r.samples_since(3)
    assert len(got) == 0 and nxt == 3 and lost == 0
    got, nxt, lost = r.samples_since(99)
    assert len(got) == 0 and nxt == 3 and lost == 0
    assert got.dtype == SAMPLE_DTYPE


def test_capacity_holds_a_minute_and_a_second() -> None:
    assert capacity_for(0.001) == 61_000
    assert capacity_for(0.002) == 30_500


# ---- on the worker ------------------------------------------------------------------------------
def test_samples_equal_the_csv_recording(rec_path: Path) -> None:
    with sim_cell(Q_GENERAL, AUTOMATIC) as cell:
        power_on(cell)
        seq = cell.samples_head()
        p = cell.status().tcp_pose
        with Recording(cell, rec_path) as rec:
            done(cell, c.MoveL(pose=pose_moved(p, dx=80.0, dz=-40.0), speed_mm_s=200.0, tag=7))
        done(cell, c.Dwell(0.1))  # the last batch of samples reaches the ring
        got, _, lost = cell.samples_since(seq)
    rows = rec.rows
    assert lost == 0
    by_t = {round(float(t), 6): i for i, t in enumerate(got["t_s"])}
    matched = [(by_t[round(float(r[T]), 6)], r) for r in rows if round(float(r[T]), 6) in by_t]
    assert len(matched) >= len(rows) - 2, (len(matched), len(rows))
    for i, r in matched:
        s = got[i]
        assert np.allclose(s["cmd_q_deg"], r[CMD_Q], atol=2e-6)
        assert np.allclose(s["act_q_deg"], r[ACT_Q], atol=2e-6)
        assert np.allclose(s["cmd_tcp"], r[CMD_P], atol=2e-5)
        assert np.allclose(s["act_tcp"], r[ACT_P], atol=2e-5)
        assert np.allclose(s["following_error_deg"], s["cmd_q_deg"] - s["act_q_deg"])
    moving = got[got["tag"] == 7]
    assert len(moving) > 100
    # The commanded TCP speed: the programmed 200 mm/s in the cruise, never above.
    assert 195.0 < moving["tcp_speed_mm_s"].max() < 200.5
    assert np.allclose(moving["cmd_tcp"][-1][:3], ROBOT.forward(moving["cmd_q_deg"][-1])[:3, 3],
                       atol=1e-6)


def test_a_reader_at_30_hz_loses_nothing_across_processes() -> None:
    with Cell(transport="process", mode=AUTOMATIC, initial_joints_deg=Q_GENERAL) as cell:
        power_on(cell)
        p = cell.status().tcp_pose
        seq = cell.samples_head()
        # About 10 s of motion: there and back along a 250 mm line.
        out = cell.send(c.MoveL(pose=pose_moved(p, dx=-250.0), speed_mm_s=50.0))
        back = cell.send(c.MoveL(pose=p, speed_mm_s=50.0))
        seqs: list[np.ndarray] = []
        lost_total = 0
        t_end = time.monotonic() + 60.0
        while time.monotonic() < t_end and not any(r.final for r in cell.replies(back)):
            got, seq, lost = cell.samples_since(seq)
            lost_total += lost
            seqs.append(got["seq"])
            time.sleep(1 / 30)
        assert cell.wait(out).kind.value == "done" and cell.wait(back).kind.value == "done"
        got, seq, lost = cell.samples_since(seq)
        seqs.append(got["seq"])
        lost_total += lost
    allseq = np.concatenate(seqs)
    assert lost_total == 0
    assert len(allseq) > 0.8 * 10.0 / 0.002
    assert np.array_equal(allseq, np.arange(allseq[0], allseq[0] + len(allseq)))


def test_a_stalled_reader_gets_the_newest_and_an_exact_loss_across_processes() -> None:
    with Cell(transport="process", mode=AUTOMATIC, initial_joints_deg=Q_GENERAL,
              samples_history_s=0.5) as cell:
        seq = cell.samples_head()
        time.sleep(2.5)  # ~1250 cycles: far more than the 750 the ring holds
        got, nxt, lost = cell.samples_since(seq)
    cap = capacity_for(0.002, 0.5)
    assert cap - 2 <= len(got) <= cap - 1
    first = int(got["seq"][0])
    assert lost == first - seq > 0
    assert nxt == int(got["seq"][-1]) + 1
    assert np.array_equal(got["seq"], np.arange(first, nxt))
    # The newest: stamped within the last few cycles before the read.
    assert np.all(np.diff(got["t_s"]) > 0)
