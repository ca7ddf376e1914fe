"""The Event list page: every event and refusal since the HMI started.

Owns the operator's view of ``ctx.controller.events`` (what was there when the
page was built, then ``event_arrived``; refusals arrive as WARNING events):
local time, severity, code and text (core texts translated through
:func:`er50hmi.hmi.i18n.reason_text`), newest on top; a severity and a text
filter; copy and CSV export of what is shown; Clear view (the controller's log
is kept). A :class:`EventModel` (QAbstractTableModel) behind a
:class:`EventFilter` (QSortFilterProxyModel) keeps 20,000 rows fast: events are
added in batches, rows have a fixed height, and the texts are computed once per
event (again only on a language change).
"""

from __future__ import annotations

import csv
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from PySide6.QtCore import (
    QAbstractItemModel,
    QAbstractTableModel,
    QModelIndex,
    QObject,
    QPersistentModelIndex,
    QSortFilterProxyModel,
    Qt,
    QTimer,
)
from PySide6.QtGui import QColor, QGuiApplication, QKeySequence, QShortcut, QShowEvent
from PySide6.QtWidgets import (
    QAbstractItemView,
    QCheckBox,
    QFileDialog,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QPushButton,
    QTableView,
    QVBoxLayout,
    QWidget,
)

from er50hmi.hmi.context import AppContext
from er50hmi.hmi.i18n import reason_text
from er50hmi.hmi.pages.base import Page
from er50hmi.motion.status import Event, Severity

# Rows kept in the view (the oldest go first); the controller keeps its own log.
MAX_ROWS = 50_000
# Events arriving together are added as one batch after this delay (a flood of
# events is one model insertion, not thousands).
BATCH_MS = 50
# The text filter applies this long after the last keystroke (one pass over the rows,
# not one per character).
FILTER_DELAY_MS = 200
# An event time below this is the motion cycle's clock (seconds since the worker
# started), not the wall clock: the arrival time is shown instead.
_EPOCH_MIN = 1e9
_REFUSAL = re.compile(r"(\w+) (rejected|failed): (.*)", re.DOTALL)
SEVERITY_COLORS = {Severity.INFO: QColor("#2f7fd0"), Severity.WARNING: QColor("#d99a00"),
                   Severity.ERROR: QColor("#d03030")}
_TEXT_COLORS = {Severity.INFO: QColor("#1f2a36"), Severity.WARNING: QColor("#7a5200"),
                Severity.ERROR: QColor("#b01010")}

TIME, SEVERITY, CODE, TEXT = range(4)
_SEVERITIES = tuple(Severity)
_ROOT = QModelIndex()


@dataclass
class _Row:
    wall_s: float
    event: Event
    clock: str = ""      # local time shown
    text: str = ""       # the message as shown (translated, first line)
    full: str = ""       # the whole message as shown (tooltip)
    needle: str = ""     # lower-case code + text for the text filter
    sev: int = 0         # index of the severity in _SEVERITIES (a fast filter test)


class EventModel(QAbstractTableModel):
    """The events as rows, newest first (row 0)."""

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._rows: list[_Row] = []     # oldest first: row r is _rows[-1 - r]
        self._clock_cache: dict[int, str] = {}

    # ---- the rows ---------------------------------------------------------------------
    def row_at(self, row: int) -> _Row:
        return self._rows[len(self._rows) - 1 - row]

    def rows_newest_first(self) -> list[_Row]:
        return self._rows[::-1]

    def add(self, items: list[tuple[float, Event]]) -> None:
        if not items:
            return
        rows = [self._fill(_Row(wall, ev)) for wall, ev in items]
        drop = len(self._rows) + len(rows) - MAX_ROWS
        if drop > 0:
            drop = min(drop, len(self._rows))
            n = len(self._rows)
            self.beginRemoveRows(QModelIndex(), n - drop, n - 1)
            del self._rows[:drop]
            self.endRemoveRows()
            rows = rows[-MAX_ROWS:]
        self.beginInsertRows(QModelIndex(), 0, len(rows) - 1)
        self._rows.extend(rows)
        self.endInsertRows()

    def clear(self) -> None:
        self.beginResetModel()
        self._rows.clear()     # the same list object: the filter holds it
        self.endResetModel()

    @property
    def rows(self) -> list[_Row]:
        """The rows, oldest first (the list itself: for the filter's fast path)."""
        return self._rows

    def retranslate(self) -> None:
        if not self._rows:
            return
        for r in self._rows:
            self._fill(r)
        self.dataChanged.emit(self.index(0, 0), self.index(len(self._rows) - 1, TEXT))
        self.headerDataChanged.emit(Qt.Orientation.Horizontal, 0, TEXT)

    def _fill(self, r: _Row) -> _Row:
        sec = int(r.wall_s)
        hms = self._clock_cache.get(sec)
        if hms is None:
            if len(self._clock_cache) > 10_000:
                self._clock_cache.clear()
            hms = self._clock_cache[sec] = time.strftime("%H:%M:%S", time.localtime(sec))
        r.clock = f"{hms}.{int(r.wall_s * 1000) % 1000:03d}"
        r.sev = _SEVERITIES.index(r.event.severity)
        r.full = self.message_text(r.event.message)
        lines = r.full.splitlines()
        # A multi-line message (a traceback) shows its first line; the tooltip has it all.
        r.text = (lines[0] + " …" if len(lines) > 1 else lines[0]) if lines else ""
        r.needle = (r.event.code + " " + r.full + " " + r.event.message).lower()
        return r

    def message_text(self, message: str) -> str:
        """A core message as shown: translated where known; "Power rejected: why" with the
        reason translated."""
        m = _REFUSAL.fullmatch(message)
        if m is None:
            return reason_text(message)
        command, kind, why = m.groups()
        template = self.tr("{0} rejected: {1}") if kind == "rejected" else self.tr(
            "{0} failed: {1}")
        return template.format(command, reason_text(why))

    def severity_name(self, s: Severity) -> str:
        return {Severity.INFO: self.tr("Info"), Severity.WARNING: self.tr("Warning"),
                Severity.ERROR: self.tr("Error")}[s]

    # ---- QAbstractTableModel -------------------------------------------------------------
    def rowCount(self, parent: QModelIndex | QPersistentModelIndex = _ROOT) -> int:
        return 0 if parent.isValid() else len(self._rows)

    def columnCount(self, parent: QModelIndex | QPersistentModelIndex = _ROOT) -> int:
        return 0 if parent.isValid() else 4

    def headerData(self, section: int, orientation: Qt.Orientation,
                   role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if orientation is Qt.Orientation.Horizontal and role == Qt.ItemDataRole.DisplayRole:
            return (self.tr("Time"), self.tr("Severity"), self.tr("Code"),
                    self.tr("Text"))[section]
        return None

    def data(self, index: QModelIndex | QPersistentModelIndex,
             role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if not index.isValid():
            return None
        r = self.row_at(index.row())
        col = index.column()
        if role == Qt.ItemDataRole.DisplayRole:
            if col == TIME:
                return r.clock
            if col == SEVERITY:
                return self.severity_name(r.event.severity)
            if col == CODE:
                return str(r.event.code)
            return r.text
        if role == Qt.ItemDataRole.ToolTipRole:
            if col == TIME:
                return time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(r.wall_s))
            if col == TEXT:
                return r.full
            return None
        if role == Qt.ItemDataRole.DecorationRole and col == SEVERITY:
            return SEVERITY_COLORS[r.event.severity]
        if role == Qt.ItemDataRole.ForegroundRole and col in (SEVERITY, TEXT):
            return _TEXT_COLORS[r.event.severity]
        return None


class EventFilter(QSortFilterProxyModel):
    """Shows the rows of the chosen severities whose code or text contains the needle."""

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._severities = set(Severity)
        self._sev_ok = [True] * len(_SEVERITIES)
        self._needle = ""
        self._rows: list[_Row] = []

    def setSourceModel(self, model: QAbstractItemModel) -> None:  # type: ignore[override]
        assert isinstance(model, EventModel)
        self._rows = model.rows
        super().setSourceModel(model)

    def set_severities(self, severities: set[Severity]) -> None:
        if severities != self._severities:
            self.beginFilterChange()
            self._severities = set(severities)
            self._sev_ok = [s in self._severities for s in _SEVERITIES]
            self.endFilterChange()

    def set_needle(self, text: str) -> None:
        text = text.strip().lower()
        if text != self._needle:
            self.beginFilterChange()
            self._needle = text
            self.endFilterChange()

    def filterAcceptsRow(self, source_row: int,
                         source_parent: QModelIndex | QPersistentModelIndex) -> bool:
        # Called once per row on every filter change: kept to a few attribute reads.
        rows = self._rows
        r = rows[len(rows) - 1 - source_row]
        return self._sev_ok[r.sev] and (not self._needle or self._needle in r.needle)


class EventsPage(Page):
    key = "events"

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(ctx, parent)
        self.model = EventModel(self)
        self.proxy = EventFilter(self)
        self.proxy.setSourceModel(self.model)
        self._pending: list[tuple[float, Event]] = []
        self._flush_timer = QTimer(self)
        self._flush_timer.setSingleShot(True)
        self._flush_timer.setInterval(BATCH_MS)
        self._flush_timer.timeout.connect(self.flush)

        lay = QVBoxLayout(self)
        lay.setContentsMargins(10, 10, 10, 10)
        lay.setSpacing(6)
        top = QHBoxLayout()
        self.show_label = QLabel()
        top.addWidget(self.show_label)
        self.severity_boxes: dict[Severity, QCheckBox] = {}
        for s in Severity:
            box = QCheckBox()
            box.setObjectName(f"show-{s.value}")
            box.setChecked(True)
            box.toggled.connect(self._severities_changed)
            self.severity_boxes[s] = box
            top.addWidget(box)
        self.filter_edit = QLineEdit()
        self.filter_edit.setObjectName("eventFilter")
        self.filter_edit.setClearButtonEnabled(True)
        self._filter_timer = QTimer(self)
        self._filter_timer.setSingleShot(True)
        self._filter_timer.setInterval(FILTER_DELAY_MS)
        self._filter_timer.timeout.connect(self.apply_text_filter)
        self.filter_edit.textChanged.connect(lambda _: self._filter_timer.start())
        self.filter_edit.returnPressed.connect(self.apply_text_filter)
        top.addWidget(self.filter_edit, 1)
        self.count = QLabel()
        self.count.setObjectName("eventCount")
        top.addWidget(self.count)
        lay.addLayout(top)

        self.table = QTableView()
        self.table.setObjectName("eventTable")
        self.table.setModel(self.proxy)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.setAlternatingRowColors(True)
        self.table.setWordWrap(False)
        self.table.setTextElideMode(Qt.TextElideMode.ElideRight)
        vh = self.table.verticalHeader()
        vh.setVisible(False)
        # Fixed row heights: nothing is measured per row, so 20,000 rows stay fast.
        vh.setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
        vh.setDefaultSectionSize(self.fontMetrics().height() + 8)
        hh = self.table.horizontalHeader()
        hh.setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        hh.setStretchLastSection(True)
        lay.addWidget(self.table, 1)
        copy = QShortcut(QKeySequence.StandardKey.Copy, self.table)
        copy.activated.connect(self.copy_rows)

        bottom = QHBoxLayout()
        self.copy_button = QPushButton()
        self.copy_button.setObjectName("copyEvents")
        self.copy_button.clicked.connect(self.copy_rows)
        self.export_button = QPushButton()
        self.export_button.setObjectName("exportEvents")
        self.export_button.clicked.connect(self._export_clicked)
        self.clear_button = QPushButton()
        self.clear_button.setObjectName("clearEvents")
        self.clear_button.clicked.connect(self.clear_view)
        for b in (self.copy_button, self.export_button, self.clear_button):
            bottom.addWidget(b)
        self.message = QLabel()
        self.message.setObjectName("eventsMessage")
        bottom.addWidget(self.message, 1)
        lay.addLayout(bottom)

        now = time.time()
        self.model.add([(self._wall(ev, now), ev) for ev in ctx.controller.events])
        ctx.controller.event_arrived.connect(self._event_arrived)
        self.proxy.rowsInserted.connect(lambda *_: self._show_count())
        self.proxy.rowsRemoved.connect(lambda *_: self._show_count())
        self.proxy.modelReset.connect(self._show_count)
        self.proxy.layoutChanged.connect(self._show_count)
        self._message_text = ""
        self.retranslate()

    # ---- strings ------------------------------------------------------------------------
    def title(self) -> str:
        return self.tr("Events")

    def retranslate(self) -> None:
        self.show_label.setText(self.tr("Show:"))
        names = {Severity.INFO: self.tr("Info"), Severity.WARNING: self.tr("Warning"),
                 Severity.ERROR: self.tr("Error")}
        for s, box in self.severity_boxes.items():
            box.setText(names[s])
        self.filter_edit.setPlaceholderText(self.tr("Filter by text or code…"))
        self.copy_button.setText(self.tr("Copy"))
        self.copy_button.setToolTip(self.tr("Copy the selected events (or all shown) as text"))
        self.export_button.setText(self.tr("Export CSV…"))
        self.export_button.setToolTip(self.tr("Save the events shown to a CSV file"))
        self.clear_button.setText(self.tr("Clear view"))
        self.clear_button.setToolTip(self.tr(
            "Empty this list; the log keeps every event and new ones still appear"))
        self.model.retranslate()
        self._size_columns()
        self._show_count()

    def showEvent(self, e: QShowEvent) -> None:
        # The style sheet's font is known once shown: the columns are sized then.
        self._size_columns()
        super().showEvent(e)

    def _size_columns(self) -> None:
        """Time, severity and code wide enough for their texts (measured on samples, not on
        the rows: 20,000 rows are never measured)."""
        body = self.table.fontMetrics()
        head = self.table.horizontalHeader().fontMetrics()
        samples = {TIME: ["00:00:00.000"],
                   SEVERITY: [self.model.severity_name(s) for s in Severity],
                   CODE: ["illegal_transition", "startup_failed", "internal_error"]}
        hh = self.table.horizontalHeader()
        for col, texts in samples.items():
            title = str(self.model.headerData(col, Qt.Orientation.Horizontal))
            extra = 40 if col == SEVERITY else 18     # the severity's colour square
            width = max(max(body.horizontalAdvance(t) for t in texts) + extra,
                        head.horizontalAdvance(title) + 24)
            hh.resizeSection(col, width)

    def _show_count(self) -> None:
        self.count.setText(self.tr("{0} of {1} shown").format(
            self.proxy.rowCount(), self.model.rowCount()))

    def _say(self, text: str) -> None:
        self.message.setText(text)

    # ---- events in ------------------------------------------------------------------------
    @staticmethod
    def _wall(ev: Event, now: float) -> float:
        return ev.t_s if ev.t_s >= _EPOCH_MIN else now

    def _event_arrived(self, ev: Event) -> None:
        self._pending.append((self._wall(ev, time.time()), ev))
        if not self._flush_timer.isActive():
            self._flush_timer.start()

    def flush(self) -> None:
        """Add the events that arrived since the last batch."""
        pending, self._pending = self._pending, []
        self._add(pending)

    def _add(self, items: list[tuple[float, Event]]) -> None:
        """New rows go on top; an operator reading further down keeps the same rows in
        view (the list does not jump by the rows added above)."""
        if not items:
            return
        bar = self.table.verticalScrollBar()
        reading = bar.value() > 0
        before = self.proxy.rowCount()
        self.model.add(items)
        if reading:
            added = max(0, self.proxy.rowCount() - before)
            per_item = (self.table.verticalScrollMode()
                        is QAbstractItemView.ScrollMode.ScrollPerItem)
            step = 1 if per_item else self.table.verticalHeader().defaultSectionSize()
            bar.setValue(bar.value() + added * step)

    def add_events(self, events: list[Event]) -> None:
        """Add events at once (as if they had arrived)."""
        now = time.time()
        self.flush()
        self._add([(self._wall(ev, now), ev) for ev in events])

    # ---- filters ----------------------------------------------------------------------------
    def apply_text_filter(self) -> None:
        self._filter_timer.stop()
        self.proxy.set_needle(self.filter_edit.text())
        self._show_count()

    def _severities_changed(self) -> None:
        self.proxy.set_severities({s for s, b in self.severity_boxes.items() if b.isChecked()})
        self._show_count()

    def shown_rows(self, selected_only: bool = False) -> list[_Row]:
        """The rows shown (newest first), or only the selected ones."""
        if selected_only:
            sel = self.table.selectionModel()
            prows = sorted({i.row() for i in sel.selectedRows()}) if sel is not None else []
        else:
            prows = list(range(self.proxy.rowCount()))
        out = []
        for pr in prows:
            src = self.proxy.mapToSource(self.proxy.index(pr, 0))
            out.append(self.model.row_at(src.row()))
        return out

    # ---- copy / export / clear -----------------------------------------------------------------
    def _header(self) -> list[str]:
        return [str(self.model.headerData(c, Qt.Orientation.Horizontal)) for c in range(4)]

    def copy_rows(self) -> None:
        """The selected rows (or every row shown) to the clipboard, tab-separated."""
        rows = self.shown_rows(selected_only=True) or self.shown_rows()
        lines = ["\t".join(self._header())]
        for r in rows:
            lines.append("\t".join((r.clock, self.model.severity_name(r.event.severity),
                                    str(r.event.code), r.full.replace("\n", " ⏎ "))))
        clip = QGuiApplication.clipboard()
        clip.setText("\n".join(lines) + "\n")
        self._say(self.tr("{0} events copied").format(len(rows)))

    def ask_export_path(self) -> str | None:
        """Ask where to save the CSV (tests replace this); None when cancelled."""
        self.release_holds()
        path, _ = QFileDialog.getSaveFileName(
            self, self.tr("Export events"), "events.csv", self.tr("CSV files (*.csv)"))
        return path or None

    def _export_clicked(self) -> None:
        path = self.ask_export_path()
        if path:
            self.export_csv(path)

    def export_csv(self, path: str) -> None:
        """Write the rows shown (oldest first) to ``path`` in a pool thread; the page says
        when it is done."""
        records = [(time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(r.wall_s))
                    + f".{int(r.wall_s * 1000) % 1000:03d}", r.event.severity.value,
                    str(r.event.code), r.event.message, r.full)
                   for r in reversed(self.shown_rows())]

        def write() -> int:
            target = Path(path)
            tmp = target.with_name(target.name + ".part")
            with open(tmp, "w", newline="", encoding="utf-8") as f:
                w = csv.writer(f)
                w.writerow(("time", "severity", "code", "message", "shown"))
                w.writerows(records)
            tmp.replace(target)
            return len(records)

        self._say(self.tr("Exporting…"))
        self.ctx.controller.run_in_background(
            write, lambda n: self._say(self.tr("{0} events exported to {1}").format(n, path)),
            lambda exc: self._say(self.tr("Export failed: {0}").format(exc)))

    def clear_view(self) -> None:
        """Empty the list (the controller's log keeps everything)."""
        self.flush()
        self.model.clear()
        self._say(self.tr("View cleared at {0}; new events still appear").format(
            time.strftime("%H:%M:%S")))
