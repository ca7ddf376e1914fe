"""The per-cycle sample ring: every cycle's numbers, across the process boundary.

Owns the fixed-record ring beside the status snapshot (channel 2 of the
architecture): the worker writes one record per cycle (commanded and actual
joints and TCP poses, TCP speed, following error, lateness, the program line)
into preallocated memory, with no pickling and no growth; any reader fetches
what is new by sequence number with :meth:`SampleReader.samples_since`, which
says exactly how many samples it missed when it fell more than the ring's
capacity behind. The same classes work over shared memory (the motion process)
and over a plain buffer (the thread transport).

Layout (native byte order): eight 8-byte header words, then ``capacity``
records of :data:`SAMPLE_DTYPE` (all float64)::

    word 0  magic     identifies a sample ring and its layout version
    word 1  capacity  records
    word 2  head      records written so far (record k lives in slot k % capacity)

The writer fills slot ``head % capacity`` and only then advances ``head``, so
the slots of records ``head - capacity + 1 .. head - 1`` are stable while a
reader copies them; after copying, the reader re-reads ``head`` and drops (as
lost) any record the writer may have reached meanwhile, and checks each
record's own ``seq`` field, which closes the gap on weakly ordered CPUs the
same way the status channel's CRC does.
"""

from __future__ import annotations

import math
from multiprocessing import shared_memory
from typing import Any

import numpy as np

from er50hmi.motion.shm import attach_untracked

_MAGIC = 0x45523530_53414D31  # "ER50SAM1"
_HEADER_WORDS = 8
_HEADER_BYTES = 8 * _HEADER_WORDS
_W_MAGIC, _W_CAPACITY, _W_HEAD = 0, 1, 2

SAMPLE_FIELDS: tuple[tuple[str, int], ...] = (
    ("seq", 1),                  # the record's number (0, 1, 2, ...)
    ("t_s", 1),                  # worker time (simulated or real) of the cycle
    ("mono_s", 1),               # CLOCK_MONOTONIC when it was written (time.monotonic())
    ("cmd_q_deg", 6),            # commanded joints
    ("act_q_deg", 6),            # actual joints (the plant's, where the bus can tell)
    ("cmd_tcp", 6),              # commanded TCP pose, base frame (mm, deg)
    ("act_tcp", 6),              # actual TCP pose
    ("tcp_speed_mm_s", 1),       # commanded TCP speed
    ("following_error_deg", 6),  # commanded - actual joint
    ("lateness_us", 1),          # how late the cycle woke (0 on simulated time)
    ("tag", 1),                  # the active program line (0: none)
)
SAMPLE_DTYPE = np.dtype([(name, "<f8", (n,)) if n > 1 else (name, "<f8")
                         for name, n in SAMPLE_FIELDS])
SAMPLE_FLOATS = sum(n for _, n in SAMPLE_FIELDS)
# The ring holds at least this much history (s).
MIN_HISTORY_S = 60.0


def capacity_for(period_s: float, history_s: float = MIN_HISTORY_S) -> int:
    """Records for ``history_s`` of cycles at ``period_s`` (plus a second of margin)."""
    return math.ceil((history_s + 1.0) / period_s)


def ring_bytes(capacity: int) -> int:
    return _HEADER_BYTES + capacity * SAMPLE_DTYPE.itemsize


class SampleRing:
    """The writer. ``buf=None``: a private buffer (thread transport); else a writable
    shared-memory buffer of at least :func:`ring_bytes` bytes."""

    def __init__(self, capacity: int, buf: Any = None) -> None:
        if capacity < 2:
            raise ValueError(f"a sample ring needs at least 2 records, got {capacity}")
        self.capacity = capacity
        self.buf = bytearray(ring_bytes(capacity)) if buf is None else buf
        self._hdr = np.frombuffer(self.buf, dtype=np.uint64, count=_HEADER_WORDS)
        self._flat = np.frombuffer(self.buf, dtype=np.float64, count=capacity * SAMPLE_FLOATS,
                                   offset=_HEADER_BYTES).reshape(capacity, SAMPLE_FLOATS)
        self._head = 0
        self._hdr[_W_CAPACITY] = capacity
        self._hdr[_W_HEAD] = 0
        self._hdr[_W_MAGIC] = _MAGIC

    @property
    def head(self) -> int:
        return self._head

    def write(self, row: tuple[float, ...]) -> None:
        """One record, the fields in :data:`SAMPLE_FIELDS` order after ``seq`` (the ring
        numbers it). O(1); no allocation beyond the caller's tuple."""
        h = self._head
        flat = self._flat[h % self.capacity]
        flat[0] = h
        flat[1:] = row
        self._head = h + 1
        self._hdr[_W_HEAD] = h + 1

    def write_many(self, block: np.ndarray) -> None:
        """Several records at once: ``block`` is (n, SAMPLE_FLOATS - 1), the fields after
        ``seq``. The head advances once all of them are in place."""
        n = len(block)
        if n == 0:
            return
        h, cap = self._head, self.capacity
        if n > cap:  # only the newest fit; the older ones count as lost to readers
            h += n - cap
            block = block[n - cap:]
            n = cap
        idx = np.arange(h, h + n)
        slots = idx % cap
        self._flat[slots, 0] = idx
        self._flat[slots, 1:] = block
        self._head = h + n
        self._hdr[_W_HEAD] = h + n

    def reader(self) -> SampleReader:
        """A reader over the same buffer (thread transport)."""
        return SampleReader(self.buf)

    def release(self) -> None:
        """Drop the numpy views, so a shared-memory buffer can be closed."""
        del self._hdr, self._flat


class SampleReader:
    """Reads new records by sequence number. Thread-safe: it holds no read position;
    each caller passes its own."""

    def __init__(self, buf: Any) -> None:
        hdr = np.frombuffer(buf, dtype=np.uint64, count=_HEADER_WORDS)
        if int(hdr[_W_MAGIC]) != _MAGIC:
            raise ValueError("not an er50hmi sample ring (bad magic)")
        self.capacity = int(hdr[_W_CAPACITY])
        self._hdr = hdr
        self._rec = np.frombuffer(buf, dtype=SAMPLE_DTYPE, count=self.capacity,
                                  offset=_HEADER_BYTES)

    @property
    def head(self) -> int:
        """Records written so far: the ``seq`` the next record will carry."""
        return int(self._hdr[_W_HEAD])

    def samples_since(self, seq: int) -> tuple[np.ndarray, int, int]:
        """Every record with ``seq`` >= the given one, oldest first.

        Returns (records as a structured array of :data:`SAMPLE_DTYPE`, the ``seq``
        to ask for next, how many records between ``seq`` and the first returned
        were lost because the ring overwrote them).
        """
        cap = self.capacity
        head = self.head
        seq = max(0, min(int(seq), head))
        first = max(seq, head - cap + 1)
        if first >= head:
            return np.empty(0, dtype=SAMPLE_DTYPE), head, first - seq
        idx = np.arange(first, head) % cap
        out = self._rec[idx]  # a copy (fancy indexing)
        # Records the writer reached while we copied are not to be trusted.
        safe_from = self.head - cap + 1
        keep = (out["seq"] >= safe_from) & (out["seq"] == np.arange(first, head))
        if not keep.all():
            # Overwritten records are always the oldest; a torn one (weak memory
            # ordering) counts as lost with everything before it.
            start = len(keep) - int(np.argmin(keep[::-1])) if keep.any() else len(keep)
            out = out[start:]
            first += start
        return out, head, first - seq

    def release(self) -> None:
        del self._hdr, self._rec


class SharedSampleRing(SampleRing):
    """The writer over a named shared-memory segment it creates (the motion process)."""

    def __init__(self, name: str, capacity: int) -> None:
        self._shm = shared_memory.SharedMemory(name=name, create=True,
                                               size=ring_bytes(capacity))
        super().__init__(capacity, self._shm.buf)

    def close(self) -> None:
        self.release()
        self.buf = None
        self._shm.close()
        self._shm.unlink()


class SharedSampleReader(SampleReader):
    """A reader attached to a motion process's ring (read-only, untracked)."""

    def __init__(self, name: str) -> None:
        self._view, self._owner = attach_untracked(name)
        super().__init__(self._view)

    def close(self) -> None:
        self.release()
        self._view.release()
        self._owner.close()
