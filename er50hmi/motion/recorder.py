"""Per-cycle recording: a bounded ring for live plots and a lossless CSV stream.

Owns the record of commanded and actual joints and TCP poses. The cycle only
appends one tuple of floats (:meth:`Recorder.add`: t, commanded joints, actual
joints, line); the TCP poses (vectorised FK), the formatting and the writing
happen in :meth:`Recorder.flush`, which the worker calls in the slack after
its cycle's work (or every few hundred rows on simulated time), so no row is
ever lost and the cycle's critical path holds no file I/O.

CSV columns (docs/recording.md): t_s, cmd_q1_deg..cmd_q6_deg,
act_q1_deg..act_q6_deg (the plant's physical joints), cmd_x_mm, cmd_y_mm,
cmd_z_mm, cmd_a_deg, cmd_b_deg, cmd_c_deg, the same six with act_, line.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections import deque
from collections.abc import Callable
from typing import TextIO

import numpy as np

COLUMNS: tuple[str, ...] = (
    "t_s",
    *(f"cmd_q{i}_deg" for i in range(1, 7)),
    *(f"act_q{i}_deg" for i in range(1, 7)),
    "cmd_x_mm", "cmd_y_mm", "cmd_z_mm", "cmd_a_deg", "cmd_b_deg", "cmd_c_deg",
    "act_x_mm", "act_y_mm", "act_z_mm", "act_a_deg", "act_b_deg", "act_c_deg",
    "line",
)

# While streaming, check this often (s of the clock given) that the file is still the one on disk at
# its path (a removed folder or file would otherwise swallow the rows silently).
PRESENCE_CHECK_S = 1.0

Row = tuple[float, ...]  # t_s, cmd q1..q6, act q1..q6, line
PosesFn = Callable[[np.ndarray], np.ndarray]  # (N, 6) joints deg -> (N, 6) poses


class Recorder:
    """The ring (always on, bounded) and the optional CSV stream."""

    def __init__(self, poses: PosesFn, ring_rows: int = 5000,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.poses = poses
        self.clock = clock
        self._raw: deque[Row] = deque(maxlen=ring_rows)
        self._pending: list[Row] = []
        self._file: TextIO | None = None
        self.path = ""
        self.rows_written = 0
        self.error = ""
        self._inode: tuple[int, int] | None = None
        self._next_presence_check = 0.0

    @property
    def streaming(self) -> bool:
        return self._file is not None

    def start(self, path: str) -> str:
        """Open the CSV stream; returns an error text or ''."""
        if self._file is not None:
            return f"already recording to {self.path}"
        try:
            folder = os.path.dirname(os.path.abspath(path))
            if not os.path.isdir(folder):
                return f"cannot record to {path}: folder {folder} does not exist"
            f = open(path, "w", encoding="utf-8", newline="")  # noqa: SIM115 - kept open
        except OSError as exc:
            return f"cannot record to {path}: {exc.strerror or exc}"
        try:
            f.write(",".join(COLUMNS) + "\n")
            f.flush()
            st = os.fstat(f.fileno())
        except OSError as exc:
            _close_quietly(f)
            return f"cannot record to {path}: {exc.strerror or exc}"
        self._file = f
        self._inode = (st.st_dev, st.st_ino)
        self._next_presence_check = self.clock() + PRESENCE_CHECK_S
        self.path = path
        self.rows_written = 0
        self.error = ""
        return ""

    def add(self, row: Row) -> None:
        """Called once per cycle: O(1), no formatting."""
        self._raw.append(row)
        if self._file is not None:
            self._pending.append(row)

    def _full(self, rows: list[Row]) -> np.ndarray:
        """Rows with the TCP poses filled in: one row per cycle, columns as COLUMNS."""
        arr = np.array(rows, dtype=float).reshape(-1, 14)
        cmd_pose = self.poses(arr[:, 1:7])
        act_pose = self.poses(arr[:, 7:13])
        return np.hstack((arr[:, :13], cmd_pose, act_pose, arr[:, 13:14]))

    @property
    def ring(self) -> np.ndarray:
        """The last cycles (bounded) as an (N, len(COLUMNS)) array, for live plots/tests."""
        return self._full(list(self._raw))

    @property
    def pending(self) -> int:
        return len(self._pending)

    def flush(self, max_rows: int | None = None) -> None:
        """Format and write pending rows (all, or at most ``max_rows``)."""
        f = self._file
        if f is None or not self._pending:
            return
        rows = self._pending if max_rows is None else self._pending[:max_rows]
        full = self._full(rows)
        fmt = ",".join(["%.6f"] * (full.shape[1] - 1))
        lines = [fmt % tuple(vals[:-1]) + f",{int(vals[-1])}" for vals in full.tolist()]
        try:
            f.write("\n".join(lines) + "\n")
            self._check_presence()
        except OSError as exc:
            self._fail(f"recording to {self.path} failed after {self.rows_written} rows: "
                       f"{exc.strerror or exc}; the recording is stopped")
            return
        self.rows_written += len(rows)
        if max_rows is None:
            self._pending = []
        else:
            del self._pending[:max_rows]

    def _check_presence(self) -> None:
        """Raise when the file at our path is gone or is another file now."""
        now = self.clock()
        if now < self._next_presence_check:
            return
        self._next_presence_check = now + PRESENCE_CHECK_S
        try:
            st = os.stat(self.path)
        except OSError as exc:
            raise OSError(exc.errno, "the file or its folder was removed") from exc
        if (st.st_dev, st.st_ino) != self._inode:
            raise OSError(0, "the file was replaced by another")

    def take_error(self) -> str:
        """The error that stopped the recording since the last call ('' if none)."""
        err, self.error = self.error, ""
        return err

    def stop(self) -> str:
        """Write everything still pending and close; returns the path ('' if it failed)."""
        path = self.path
        if self._file is not None:
            self.flush()
        if self._file is not None:
            try:
                self._close()
            except OSError as exc:
                self.error = f"recording to {path} failed at the end: {exc.strerror or exc}"
                path = ""
        self.path = ""
        return path

    def _fail(self, message: str) -> None:
        """Stop streaming after an I/O error; the ring goes on. Never raises."""
        self.error = message
        with contextlib.suppress(OSError):
            self._close()
        self.path = ""

    def _close(self) -> None:
        """Flush, fsync and close the stream; raises OSError if the data did not make it."""
        f, self._file = self._file, None
        self._pending = []
        if f is None:
            return
        try:
            f.flush()
            os.fsync(f.fileno())
        finally:
            _close_quietly(f)


def _close_quietly(f: TextIO) -> None:
    # The buffered rows are lost either way; the caller reports the error.
    with contextlib.suppress(OSError):
        f.close()
