"""Per-cycle recording: a bounded ring for live plots and a lossless CSV stream.

Owns the record of commanded and actual joints and TCP poses. The cycle only
appends one tuple of floats (:meth:`Recorder.add`); formatting and writing
happen in :meth:`Recorder.flush`, which the worker calls in the slack after
its cycle's work (or every few hundred rows on simulated time), so no row is
ever lost and the cycle's critical path holds no file I/O.

CSV columns (docs/recording.md): t_s, cmd_q1_deg..cmd_q6_deg,
act_q1_deg..act_q6_deg (the plant's physical joints), cmd_x_mm, cmd_y_mm,
cmd_z_mm, cmd_a_deg, cmd_b_deg, cmd_c_deg, the same six with act_, line.
"""

from __future__ import annotations

import os
from collections import deque
from typing import TextIO

COLUMNS: tuple[str, ...] = (
    "t_s",
    *(f"cmd_q{i}_deg" for i in range(1, 7)),
    *(f"act_q{i}_deg" for i in range(1, 7)),
    "cmd_x_mm", "cmd_y_mm", "cmd_z_mm", "cmd_a_deg", "cmd_b_deg", "cmd_c_deg",
    "act_x_mm", "act_y_mm", "act_z_mm", "act_a_deg", "act_b_deg", "act_c_deg",
    "line",
)

Row = tuple[float, ...]


class Recorder:
    """The ring (always on, bounded) and the optional CSV stream."""

    def __init__(self, ring_rows: int = 5000) -> None:
        self.ring: deque[Row] = deque(maxlen=ring_rows)
        self._pending: list[Row] = []
        self._file: TextIO | None = None
        self.path = ""
        self.rows_written = 0
        self.error = ""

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
            return f"cannot record to {path}: {exc.strerror}"
        f.write(",".join(COLUMNS) + "\n")
        self._file = f
        self.path = path
        self.rows_written = 0
        self.error = ""
        return ""

    def add(self, row: Row) -> None:
        """Called once per cycle: O(1), no formatting."""
        self.ring.append(row)
        if self._file is not None:
            self._pending.append(row)

    @property
    def pending(self) -> int:
        return len(self._pending)

    def flush(self, max_rows: int | None = None) -> None:
        """Format and write pending rows (all, or at most ``max_rows``)."""
        f = self._file
        if f is None or not self._pending:
            return
        rows = self._pending if max_rows is None else self._pending[:max_rows]
        lines = []
        for r in rows:
            lines.append(",".join([f"{r[0]:.6f}"] + [f"{v:.6f}" for v in r[1:-1]]
                                  + [str(int(r[-1]))]))
        try:
            f.write("\n".join(lines) + "\n")
        except OSError as exc:
            self.error = f"recording to {self.path} failed: {exc.strerror}"
            self._close()
            return
        self.rows_written += len(rows)
        if max_rows is None:
            self._pending = []
        else:
            del self._pending[:max_rows]

    def stop(self) -> str:
        """Write everything still pending and close; returns the path."""
        path = self.path
        if self._file is not None:
            self.flush()
        if self._file is not None:
            self._close()
        self.path = ""
        return path

    def _close(self) -> None:
        f, self._file = self._file, None
        self._pending = []
        if f is None:
            return
        try:
            f.flush()
            os.fsync(f.fileno())
        except OSError:
            pass
        f.close()
