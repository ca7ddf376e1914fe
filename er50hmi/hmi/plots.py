"""The live plots: joint positions and velocities, TCP speed, following error.

Owns :class:`SampleHistory` (a preallocated ring of the last minute of
samples, no Qt: every record of ``CellController.samples_arrived`` is kept,
the joint velocities differentiated from the actual joints as they arrive) and
:class:`PlotsPanel` (the plots dock: four pyqtgraph plots over the last
10-60 s, redrawn by their own timer at :data:`REDRAW_HZ`, only when new samples
came and within :data:`GUI_SHARE` of the GUI thread, peak-decimated to the
pixels they have (:func:`peak_decimate`, all columns in one numpy pass; a
window that stays flat is not redrawn); pause; export of what is
shown to CSV and PNG). Exports are built and written in a pool thread
(``CellController.run_in_background``) and saved atomically (temp file, fsync,
``os.replace``); the file dialogs are :meth:`PlotsPanel.choose_csv_path` and
:meth:`PlotsPanel.choose_png_path`, which tests replace.
"""

from __future__ import annotations

import io
import math
import time
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QBuffer, QByteArray, QIODevice, Qt, QTimer
from PySide6.QtGui import QImage
from PySide6.QtWidgets import (
    QComboBox,
    QFileDialog,
    QGraphicsItem,
    QGraphicsView,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from er50hmi.atomicfile import atomic_write
from er50hmi.hmi.context import AppContext
from er50hmi.motion.samples import SAMPLE_DTYPE

REDRAW_HZ = 12.0
WINDOWS_S = (10, 20, 30, 60)
DEFAULT_WINDOW_S = 20
HISTORY_S = 61.0
# A fast cycle keeps less than HISTORY_S rather than hundreds of MB (2 ms: 30,500 rows).
MAX_ROWS = 125_000
JOINT_COLORS = ("#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#00a3a3")
REDRAW_HISTORY = 300
# At most this share of the GUI thread goes to the plots (redraw and paint): when
# they get dear (a starved CPU) they slow down before the controller's timer does.
GUI_SHARE = 0.3

# Columns of the history (and of the CSV, in this order).
COLUMNS: tuple[str, ...] = (
    "t_s",
    *(f"cmd_q{i}_deg" for i in range(1, 7)),
    *(f"act_q{i}_deg" for i in range(1, 7)),
    *(f"vel{i}_deg_s" for i in range(1, 7)),
    "tcp_speed_mm_s",
    *(f"ferr{i}_deg" for i in range(1, 7)),
)
_T, _CMD, _ACT, _VEL, _SPEED, _FERR = 0, 1, 7, 13, 19, 20


class SampleHistory:
    """The last ``capacity`` samples as one float array (``COLUMNS``), oldest first.

    A double-length buffer: appends write at the end; when it is full, the
    newest ``capacity`` rows move to the front, so the live part is always one
    contiguous slice and nothing is allocated after construction."""

    def __init__(self, capacity: int) -> None:
        self.capacity = max(2, int(capacity))
        self._buf = np.zeros((2 * self.capacity, len(COLUMNS)))
        self._lo = self._hi = 0
        self.total = 0   # records appended since the start (or the last clear)
        # Time of the newest record that differed from the one before it: a window
        # that starts after it is flat, and redrawing it would show the same picture.
        self.last_change_t = -math.inf

    def __len__(self) -> int:
        return self._hi - self._lo

    def clear(self) -> None:
        self._lo = self._hi = 0
        self.total = 0
        self.last_change_t = -math.inf

    @property
    def data(self) -> np.ndarray:
        """The live rows (a view)."""
        return self._buf[self._lo:self._hi]

    def append(self, records: np.ndarray) -> int:
        """Append SAMPLE_DTYPE records; returns how many were taken. Time going
        backwards (a new motion process) starts the history again."""
        if len(records) == 0:
            return 0
        t = np.asarray(records["t_s"], dtype=float)
        if len(self) and t[0] < self._buf[self._hi - 1, _T]:
            self.clear()
        recs = records[-self.capacity:]
        t = t[-self.capacity:]
        n = len(recs)
        if self._hi + n > len(self._buf):
            keep = min(len(self), self.capacity - n)
            self._buf[:keep] = self._buf[self._hi - keep:self._hi]
            self._lo, self._hi = 0, keep
        rows = self._buf[self._hi:self._hi + n]
        rows[:, _T] = t
        rows[:, _CMD:_CMD + 6] = recs["cmd_q_deg"]
        rows[:, _ACT:_ACT + 6] = recs["act_q_deg"]
        rows[:, _SPEED] = recs["tcp_speed_mm_s"]
        rows[:, _FERR:_FERR + 6] = recs["following_error_deg"]
        # Velocity by backward difference, continuing from the previous batch.
        q = rows[:, _ACT:_ACT + 6]
        if len(self):
            prev_t = self._buf[self._hi - 1, _T]
            prev_q = self._buf[self._hi - 1, _ACT:_ACT + 6]
            dt = np.diff(np.concatenate([[prev_t], t]))
            dq = np.diff(np.vstack([prev_q, q]), axis=0)
        else:
            dt = np.diff(np.concatenate([[t[0]], t]))
            dq = np.diff(np.vstack([q[:1], q]), axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            v = np.where(dt[:, None] > 0.0, dq / dt[:, None], 0.0)
        rows[:, _VEL:_VEL + 6] = v
        values = rows[:, _CMD:]
        ref = self._buf[self._hi - 1, _CMD:] if len(self) else values[0]
        changed = np.flatnonzero((values != np.vstack([ref, values[:-1]])).any(axis=1))
        if len(changed) or not len(self):
            self.last_change_t = float(t[changed[-1]] if len(changed) else t[0])
        self._hi += n
        self._lo = max(self._lo, self._hi - self.capacity)
        self.total += n
        return n

    def window(self, seconds: float, end_t: float | None = None) -> np.ndarray:
        """The rows of the ``seconds`` up to ``end_t`` (default: the newest), a view."""
        d = self.data
        if len(d) == 0:
            return d
        end = len(d) if end_t is None else int(np.searchsorted(d[:, _T], end_t, side="right"))
        if end == 0:
            return d[:0]
        start = int(np.searchsorted(d[:, _T], d[end - 1, _T] - seconds, side="left"))
        return d[start:end]


def peak_decimate(rows: np.ndarray, max_points: int) -> np.ndarray:
    """At most ``max_points`` rows: each bin of consecutive rows becomes its minimum
    and its maximum (every column alike; time: the bin's first and last), so a
    spike survives. One pass over all columns at once: pyqtgraph then has two
    points a pixel to draw instead of thousands."""
    n = len(rows)
    if n <= max_points or max_points < 4:
        return rows
    k = math.ceil(n / (max_points // 2))
    m = n // k
    bins = rows[n - m * k:].reshape(m, k, rows.shape[1])
    out = np.empty((2 * m, rows.shape[1]))
    out[0::2] = bins.min(axis=1)
    out[1::2] = bins.max(axis=1)
    out[0::2, _T] = bins[:, 0, _T]
    out[1::2, _T] = bins[:, -1, _T]
    return out


def csv_bytes(rows: np.ndarray) -> bytes:
    """The CSV text of history rows, with the ``COLUMNS`` header."""
    out = io.StringIO()
    out.write(",".join(COLUMNS) + "\n")
    if len(rows):
        np.savetxt(out, rows, delimiter=",", fmt="%.9g")
    return out.getvalue().encode("utf-8")


def png_bytes(img: QImage) -> bytes:
    data = QByteArray()
    buf = QBuffer(data)
    buf.open(QIODevice.OpenModeFlag.WriteOnly)
    if not img.save(buf, "PNG"):
        raise OSError("the image could not be encoded as PNG")
    buf.close()
    return bytes(data.data())


class PlotsPanel(QWidget):
    """The plots dock's widget (see the module docstring)."""

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctx = ctx
        self.setObjectName("plotsPanel")
        period = float(getattr(getattr(ctx.plan, "choice", None), "period_s", 0.002) or 0.002)
        self.history = SampleHistory(min(MAX_ROWS, math.ceil(HISTORY_S / max(period, 1e-4))))
        self.paused = False
        self._frozen: np.ndarray | None = None
        self._dirty = False
        self._drawn_flat = False
        self.redraw_times: deque[float] = deque(maxlen=REDRAW_HISTORY)
        self.redraw_count = 0
        self.exports_running = 0

        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 2, 4, 2)
        lay.setSpacing(2)
        bar = QHBoxLayout()
        bar.setSpacing(6)
        self.window_label = QLabel()
        self.window_box = QComboBox()
        for s in WINDOWS_S:
            self.window_box.addItem("", s)
        saved = _int(ctx.settings.value("plots/window_s", DEFAULT_WINDOW_S), DEFAULT_WINDOW_S)
        self.window_box.setCurrentIndex(WINDOWS_S.index(saved) if saved in WINDOWS_S
                                        else WINDOWS_S.index(DEFAULT_WINDOW_S))
        self.window_box.currentIndexChanged.connect(self._window_changed)
        self.pause_button = QPushButton()
        self.pause_button.setCheckable(True)
        self.pause_button.toggled.connect(self.set_paused)
        self.csv_button = QPushButton()
        self.csv_button.clicked.connect(self._export_csv_clicked)
        self.png_button = QPushButton()
        self.png_button.clicked.connect(self._export_png_clicked)
        self.legend = QLabel(" ".join(
            f'<span style="color:{c}; font-weight:bold">&#9632; J{i + 1}</span>'
            for i, c in enumerate(JOINT_COLORS)))
        self.legend.setTextFormat(Qt.TextFormat.RichText)
        self.message = QLabel()
        self.message.setMinimumWidth(200)
        for w in (self.window_label, self.window_box, self.pause_button, self.csv_button,
                  self.png_button):
            bar.addWidget(w)
        bar.addSpacing(12)
        bar.addWidget(self.legend)
        bar.addStretch(1)
        bar.addWidget(self.message)
        for b in (self.pause_button, self.csv_button, self.png_button):
            b.setFocusPolicy(Qt.FocusPolicy.NoFocus)
            b.setStyleSheet("QPushButton { padding: 2px 10px; font-size: 10pt; }")
        lay.addLayout(bar)

        self.glw = _TimedLayout()
        self.glw.setBackground("w")
        # Every curve changes at each redraw: one full repaint is cheaper than
        # working out the union of 19 changed regions (measured).
        self.glw.setViewportUpdateMode(QGraphicsView.ViewportUpdateMode.FullViewportUpdate)
        self.glw.ci.setContentsMargins(2, 2, 2, 2)
        lay.addWidget(self.glw, 1)
        self.plot_pos = self._plot(0)
        self.plot_vel = self._plot(1)
        self.plot_speed = self._plot(2)
        self.plot_ferr = self._plot(3)
        self.plot_items = (self.plot_pos, self.plot_vel, self.plot_speed, self.plot_ferr)
        self.pos_curves = [self._curve(self.plot_pos, c) for c in JOINT_COLORS]
        self.vel_curves = [self._curve(self.plot_vel, c) for c in JOINT_COLORS]
        self.speed_curve = self._curve(self.plot_speed, "#1f2a36")
        self.ferr_curves = [self._curve(self.plot_ferr, c) for c in JOINT_COLORS]

        self._timer = QTimer(self)
        self._timer.setInterval(round(1000.0 / REDRAW_HZ))
        self._timer.timeout.connect(self._redraw_tick)
        self._timer.start()
        ctx.controller.samples_arrived.connect(self.add_samples)
        self.retranslate()
        self._apply_window()

    # ---- building --------------------------------------------------------------------
    def _plot(self, col: int) -> pg.PlotItem:
        p = self.glw.addPlot(row=0, col=col)
        p.showGrid(x=True, y=True, alpha=0.25)
        # No pyqtgraph downsampling/clipping: redraw() hands over only the window,
        # already peak-decimated to the pixels (measured: PlotDataItem's own path
        # cost ~5x a bare PlotCurveItem per curve and update).
        # The ranges are set by redraw() (y with hysteresis): pyqtgraph's auto-range
        # re-measured every curve on every paint and re-laid the axes each frame.
        p.setMouseEnabled(x=False, y=False)
        p.disableAutoRange()
        p.hideButtons()
        p.setMenuEnabled(False)
        # A fixed width: tick labels of another length do not re-lay the whole row.
        p.getAxis("left").setWidth(46)
        for name in ("left", "bottom"):
            ax = p.getAxis(name)
            ax.setTextPen("#333")
            ax.setPen("#888")
            # An axis whose range did not change is blitted, not re-played.
            ax.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)
        return p

    @staticmethod
    def _curve(plot: pg.PlotItem, color: str) -> pg.PlotCurveItem:
        curve = pg.PlotCurveItem(pen=pg.mkPen(color, width=1), skipFiniteCheck=True)
        plot.addItem(curve)
        return curve

    # ---- data ------------------------------------------------------------------------
    def add_samples(self, records: Any) -> None:
        if records is None or len(records) == 0 or records.dtype != SAMPLE_DTYPE:
            return
        if self.history.append(records):
            self._dirty = True

    @property
    def window_s(self) -> float:
        return float(self.window_box.currentData() or DEFAULT_WINDOW_S)

    def shown_rows(self) -> np.ndarray:
        """What the plots show now: the frozen rows while paused, else the window."""
        if self.paused and self._frozen is not None:
            return self._frozen
        return self.history.window(self.window_s)

    def set_paused(self, paused: bool) -> None:
        """Freeze the plots (samples keep being recorded) or let them run again."""
        self.paused = paused
        if self.pause_button.isChecked() != paused:
            self.pause_button.setChecked(paused)
        self._frozen = self.history.window(self.window_s).copy() if paused else None
        self._dirty = True
        self.retranslate()

    def _window_changed(self, _index: int) -> None:
        self._drawn_flat = False
        self.ctx.settings.setValue("plots/window_s", int(self.window_s))
        if self.paused and self._frozen is not None and len(self._frozen):
            # Still the moment of the pause, with the new window (as far as the
            # history reaches back).
            self._frozen = self.history.window(self.window_s,
                                               end_t=float(self._frozen[-1, _T])).copy()
        self._apply_window()
        self._dirty = True
        self.redraw()

    def _apply_window(self) -> None:
        for p in self.plot_items:
            p.setXRange(-self.window_s, 0.0, padding=0.0)

    def _redraw_tick(self) -> None:
        if not self._dirty or self.paused or not self.isVisible():
            return
        if self.redraw_times and (time.monotonic() - self.redraw_times[-1]
                                  < self.glw.cost_s / GUI_SHARE):
            return
        d = self.history.data
        flat = len(d) > 0 and self.history.last_change_t < d[-1, _T] - self.window_s
        if flat and self._drawn_flat:
            self._dirty = False     # the same flat lines again: nothing to repaint
            return
        self.redraw()
        self._drawn_flat = flat

    def redraw(self) -> None:
        """Give every curve the rows of the window, time relative to the newest."""
        self._dirty = False
        rows = self.shown_rows()
        width = max(100, int(self.plot_pos.getViewBox().width()))
        rows = peak_decimate(rows, width)
        if len(rows) == 0:
            for c in (*self.pos_curves, *self.vel_curves, self.speed_curve, *self.ferr_curves):
                c.setData(np.zeros(0), np.zeros(0))
            return
        t0 = time.perf_counter()
        x = rows[:, _T] - rows[-1, _T]
        for i in range(6):
            self.pos_curves[i].setData(x, rows[:, _ACT + i])
            self.vel_curves[i].setData(x, rows[:, _VEL + i])
            self.ferr_curves[i].setData(x, rows[:, _FERR + i])
        self.speed_curve.setData(x, rows[:, _SPEED])
        for plot, lo, hi, floor in (
                (self.plot_pos, _ACT, _ACT + 6, 1.0), (self.plot_vel, _VEL, _VEL + 6, 1.0),
                (self.plot_speed, _SPEED, _SPEED + 1, 10.0),
                (self.plot_ferr, _FERR, _FERR + 6, 0.001)):
            block = rows[:, lo:hi]
            finite = block[np.isfinite(block)]
            if len(finite):
                _fit_y(plot, float(finite.min()), float(finite.max()), floor)
        self.glw.add_cost(time.perf_counter() - t0)
        self.redraw_times.append(time.monotonic())
        self.redraw_count += 1

    def redraw_hz(self, window_s: float = 2.0) -> float:
        now = time.monotonic()
        return sum(1 for t in self.redraw_times if now - t <= window_s) / window_s

    # ---- export ----------------------------------------------------------------------
    def _start_dir(self) -> str:
        return str(self.ctx.settings.value("plots/export_dir", str(Path.home())))

    def choose_csv_path(self) -> str:
        """Where to save the CSV ("" = cancelled). Tests replace this."""
        path, _ = QFileDialog.getSaveFileName(
            self, self.tr("Export plots as CSV"), str(Path(self._start_dir()) / "plots.csv"),
            self.tr("CSV files (*.csv)"))
        return path

    def choose_png_path(self) -> str:
        """Where to save the PNG ("" = cancelled). Tests replace this."""
        path, _ = QFileDialog.getSaveFileName(
            self, self.tr("Export plots as PNG"), str(Path(self._start_dir()) / "plots.png"),
            self.tr("PNG images (*.png)"))
        return path

    def _export_csv_clicked(self) -> None:
        path = self.choose_csv_path()
        if path:
            self.export_csv(path)

    def _export_png_clicked(self) -> None:
        path = self.choose_png_path()
        if path:
            self.export_png(path)

    def export_csv(self, path: str) -> None:
        """Write the shown rows as CSV, in a pool thread, atomically."""
        rows = self.shown_rows().copy()
        target = Path(path)
        self._run_export(target, lambda: atomic_write(target, csv_bytes(rows)))

    def export_png(self, path: str) -> None:
        """Write the plots as they look now as PNG (encoded and written in a pool thread)."""
        img = self.glw.grab().toImage()
        target = Path(path)
        self._run_export(target, lambda: atomic_write(target, png_bytes(img)))

    def _run_export(self, target: Path, job: Any) -> None:
        self.ctx.settings.setValue("plots/export_dir", str(target.parent))
        self.exports_running += 1
        self.message.setText(self.tr("Saving {0}…").format(target.name))

        def done(_result: Any) -> None:
            self.exports_running -= 1
            self.message.setText(self.tr("Saved {0}").format(target.name))
            self.message.setToolTip(str(target))

        def failed(exc: BaseException) -> None:
            self.exports_running -= 1
            self.message.setText(self.tr("Export failed: {0}").format(str(exc)))
            self.message.setToolTip(str(target))

        self.ctx.controller.run_in_background(job, done, failed)

    # ---- texts -----------------------------------------------------------------------
    def retranslate(self) -> None:
        self.window_label.setText(self.tr("Last"))
        for i, s in enumerate(WINDOWS_S):
            self.window_box.setItemText(i, self.tr("{0} s").format(s))
        self.pause_button.setText(self.tr("Resume") if self.paused else self.tr("Pause"))
        self.pause_button.setToolTip(self.tr("Freeze the plots (recording goes on)"))
        self.csv_button.setText(self.tr("Export CSV"))
        self.csv_button.setToolTip(self.tr("Save the samples shown as a CSV file"))
        self.png_button.setText(self.tr("Export PNG"))
        self.png_button.setToolTip(self.tr("Save the plots as an image"))
        titles = (self.tr("Joint position (deg)"), self.tr("Joint velocity (deg/s)"),
                  self.tr("TCP speed (mm/s)"), self.tr("Following error (deg)"))
        for p, title in zip(self.plot_items, titles, strict=True):
            p.setTitle(title, color="#222", size="9pt")
        self.glw.setToolTip(self.tr("Time axis: seconds before now"))


class _TimedLayout(pg.GraphicsLayoutWidget):  # type: ignore[misc]
    """The plots' view, keeping what a redraw costs (setting the data + painting)."""

    def __init__(self) -> None:
        super().__init__()
        self.cost_s = 0.0          # EMA of one redraw's GUI-thread time
        self._pending = 0.0

    def add_cost(self, seconds: float) -> None:
        self._pending += seconds

    def paintEvent(self, ev: Any) -> None:
        t0 = time.perf_counter()
        super().paintEvent(ev)
        cost = self._pending + time.perf_counter() - t0
        self._pending = 0.0
        self.cost_s += 0.2 * (cost - self.cost_s)


def y_range(current: tuple[float, float], lo: float, hi: float, min_span: float
            ) -> tuple[float, float] | None:
    """The new y range for data in [lo, hi], or None to keep ``current``: kept while
    the data fits inside (clear of the edges) and fills at least a third of it (the
    axes then stay still instead of twitching every frame)."""
    span = max(hi - lo, min_span)
    mid = (lo + hi) / 2.0
    c_lo, c_hi = current
    margin = 0.04 * (c_hi - c_lo)      # a line on the frame's edge is hard to see
    if c_lo + margin <= lo and hi <= c_hi - margin and (c_hi - c_lo) <= 3.0 * span * 1.1:
        return None
    half = span * 0.6
    return mid - half, mid + half


def _fit_y(plot: pg.PlotItem, lo: float, hi: float, min_span: float) -> None:
    (c_lo, c_hi) = plot.getViewBox().viewRange()[1]
    new = y_range((c_lo, c_hi), lo, hi, min_span)
    if new is not None:
        plot.setYRange(new[0], new[1], padding=0.0)


def _int(value: Any, default: int) -> int:
    try:
        return int(value)
    except (TypeError, ValueError):
        return default
