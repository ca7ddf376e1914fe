"""The Teach page: the points of the open program as a table, and the lines built from them.

Owns the operator's teach work on the program the Program page has open (it
announces it through ``hub.program_document_changed``): record the current pose
(actual joints, active tool), insert before/after, delete (refused while used,
naming the lines), rename (the uses too), edit a cell (validated by
:mod:`er50hmi.hmi.pointtable`: refused with the reason, nothing changed), move
to a point (a MoveJ, hold-to-run in MANUAL, a click in AUTOMATIC), save, and
program lines (MoveJ / MoveL / MoveC + speed + the selected points) sent to the
editor's cursor through ``hub.insert_program_text``. Every edit is one undo
step of the shared :class:`~er50hmi.hmi.document.ProgramDocument`.
"""

from __future__ import annotations

import contextlib
from typing import Any

from PySide6.QtCore import QItemSelectionModel, Qt, QTimer
from PySide6.QtGui import QShowEvent
from PySide6.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QDoubleSpinBox,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QHeaderView,
    QInputDialog,
    QLabel,
    QPushButton,
    QStackedWidget,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from er50hmi.hmi import pointtable as pt
from er50hmi.hmi.context import AppContext
from er50hmi.hmi.document import ProgramDocument
from er50hmi.hmi.i18n import reason_text
from er50hmi.hmi.pages.base import Page
from er50hmi.hmi.widgets import HoldButton, show_verdict
from er50hmi.motion import commands as c
from er50hmi.motion import guards
from er50hmi.motion.guards import Verdict
from er50hmi.motion.status import Reply, ReplyKind, Status
from er50hmi.program import teach
from er50hmi.program.executor import RunState
from er50hmi.program.teach import TeachError, TeachPoint

# Parsing the program on every keystroke of the editor is wasted while the page is
# hidden; visible, the table follows the text this long after the last change.
RELOAD_DELAY_MS = 150
MOTIONS = ("MoveJ", "MoveL", "MoveC")
# Up to this size a program is read for the table at once (a few ms); longer ones in a
# pool thread (a 15 kB program with 100 points takes about 0.2 s, 300 kB several s).
SYNC_PARSE_CHARS = 6000
Config = tuple[str, str, str] | None


class TeachPage(Page):
    key = "teach"

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(ctx, parent)
        self.document: ProgramDocument | None = None
        self.points: list[TeachPoint] = []
        self._dirty = False
        self._building = False
        self._move_target: tuple[float, ...] | None = None
        self._after_abort: tuple[int, c.Command] | None = None
        self._config_cache: dict[tuple[float, ...], tuple[str, str, str] | None] = {}
        self._reload_gen = 0
        self._run_state: Any = None     # the Program page's ExecutorStatus
        robot = ctx.robot

        self.stack = QStackedWidget()
        outer = QVBoxLayout(self)
        outer.setContentsMargins(10, 10, 10, 10)
        outer.addWidget(self.stack)

        # ---- no program open --------------------------------------------------------
        empty = QWidget()
        el = QVBoxLayout(empty)
        el.addStretch(1)
        self.empty_label = QLabel()
        self.empty_label.setWordWrap(True)
        self.empty_label.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.go_program = QPushButton()
        self.go_program.clicked.connect(lambda: ctx.hub.show_page.emit("program"))
        el.addWidget(self.empty_label)
        row = QHBoxLayout()
        row.addStretch(1)
        row.addWidget(self.go_program)
        row.addStretch(1)
        el.addLayout(row)
        el.addStretch(2)
        self.stack.addWidget(empty)

        # ---- the table and its actions ------------------------------------------------
        body = QWidget()
        bl = QVBoxLayout(body)
        bl.setContentsMargins(0, 0, 0, 0)
        top = QHBoxLayout()
        self.program_label = QLabel()
        self.program_label.setStyleSheet("font-weight: bold;")
        self.undo = QPushButton()
        self.undo.clicked.connect(lambda: self._undo(True))
        self.redo = QPushButton()
        self.redo.clicked.connect(lambda: self._undo(False))
        self.save = QPushButton()
        self.save.clicked.connect(self.save_program)
        top.addWidget(self.program_label, 1)
        self.columns_label = QLabel()
        self.columns = QComboBox()
        self.columns.addItems(["", "", ""])
        self.columns.currentIndexChanged.connect(self._show_columns)
        top.addWidget(self.columns_label)
        top.addWidget(self.columns)
        top.addSpacing(12)
        for b in (self.undo, self.redo, self.save):
            top.addWidget(b)
        bl.addLayout(top)

        self.table = QTableWidget(0, len(pt.COLUMNS))
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.DoubleClicked
                                   | QAbstractItemView.EditTrigger.EditKeyPressed
                                   | QAbstractItemView.EditTrigger.AnyKeyPressed)
        self.table.setAlternatingRowColors(True)
        self.table.setHorizontalScrollMode(QAbstractItemView.ScrollMode.ScrollPerPixel)
        hh = self.table.horizontalHeader()
        hh.setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        hh.setStretchLastSection(True)
        fm = self.table.fontMetrics()
        number_w = fm.horizontalAdvance("-12345.678") + 18
        self._name_min_w = fm.horizontalAdvance("Name__P00") + 18
        self.table.setColumnWidth(pt.NAME_COL, self._name_min_w)
        for col in (*pt.POSE_COLS, *pt.JOINT_COLS):
            self.table.setColumnWidth(col, number_w)
        self.table.setColumnWidth(pt.TOOL_COL, fm.horizontalAdvance("gripper") + 24)
        self.table.itemChanged.connect(self._item_changed)
        self.table.itemSelectionChanged.connect(self._selection_changed)
        bl.addWidget(self.table, 1)

        acts = QGridLayout()
        self.record = QPushButton()
        self.record.clicked.connect(lambda: self.record_point(None))
        self.insert_before = QPushButton()
        self.insert_before.clicked.connect(lambda: self.record_point("before"))
        self.insert_after = QPushButton()
        self.insert_after.clicked.connect(lambda: self.record_point("after"))
        self.rename = QPushButton()
        self.rename.clicked.connect(self._rename_clicked)
        self.delete = QPushButton()
        self.delete.clicked.connect(self.delete_selected)
        for i, b in enumerate((self.record, self.insert_before, self.insert_after, self.rename,
                               self.delete)):
            acts.addWidget(b, 0, i)
        self.move_speed_label = QLabel()
        self.move_speed = QDoubleSpinBox()
        self.move_speed.setRange(1.0, 100.0)
        self.move_speed.setDecimals(0)
        self.move_speed.setValue(20.0)
        self.move_speed.setSuffix(" %")
        self.move = HoldButton()
        self.move.setMinimumHeight(40)
        self.move.hold_started.connect(self._move_pressed)
        self.move.hold_ended.connect(lambda: ctx.controller.motion_release(self.move))
        mv = QHBoxLayout()
        mv.addWidget(self.move_speed_label)
        mv.addWidget(self.move_speed)
        mv.addWidget(self.move, 1)
        acts.addLayout(mv, 1, 0, 1, 5)
        bl.addLayout(acts)

        self.build_box = QGroupBox()
        gl = QHBoxLayout(self.build_box)
        self.motion = QComboBox()
        self.motion.addItems(MOTIONS)
        self.motion.currentIndexChanged.connect(self._motion_changed)
        self.line_speed_label = QLabel()
        self.line_speed = QDoubleSpinBox()
        self.line_speed.setDecimals(1)
        self.insert_line = QPushButton()
        self.insert_line.clicked.connect(self.insert_lines)
        self.line_preview = QLabel()
        self.line_preview.setProperty("readout", True)
        self.line_preview.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        gl.addWidget(self.motion)
        gl.addWidget(self.line_speed_label)
        gl.addWidget(self.line_speed)
        gl.addWidget(self.insert_line)
        gl.addWidget(self.line_preview, 1)
        self.line_speed.valueChanged.connect(lambda _: self._update_preview())
        bl.addWidget(self.build_box)

        self.message = QLabel()
        self.message.setWordWrap(True)
        bl.addWidget(self.message)
        self.stack.addWidget(body)

        self._reload_timer = QTimer(self)
        self._reload_timer.setSingleShot(True)
        self._reload_timer.setInterval(RELOAD_DELAY_MS)
        self._reload_timer.timeout.connect(self.reload)

        self._max_tcp = float(robot.model.cartesian.max_tcp_speed_mm_s)
        self._motion_speeds = {"MoveJ": 30.0, "MoveL": 100.0, "MoveC": 100.0}
        ctx.hub.program_document_changed.connect(self.set_document)
        self._status_key: tuple[Any, ...] | None = None
        ctx.controller.status_changed.connect(self._status_changed)
        ctx.controller.connection_changed.connect(
            lambda _: self._refresh_controls(ctx.controller.status))
        ctx.hub.frames_changed.connect(self._frames_changed)
        ctx.controller.reply_arrived.connect(self._reply)
        ctx.hub.executor_status.connect(self._executor_status)
        self._motion_changed()
        self.retranslate()
        self._show_columns(self.columns.currentIndex())
        self.set_document(None)

    # ---- strings ----------------------------------------------------------------------
    def title(self) -> str:
        return self.tr("Teach")

    def retranslate(self) -> None:
        self.empty_label.setText(self.tr(
            "No program is open. Open or create one on the Program page; its points "
            "appear here."))
        self.go_program.setText(self.tr("Go to the Program page"))
        self.undo.setText(self.tr("Undo"))
        self.redo.setText(self.tr("Redo"))
        self.save.setText(self.tr("Save"))
        self.save.setToolTip(self.tr("Save the program (the same atomic save as the editor)"))
        heads = [self.tr("Name"), "x (mm)", "y (mm)", "z (mm)", "a (°)", "b (°)", "c (°)",
                 "J1 (°)", "J2 (°)", "J3 (°)", "J4 (°)", "J5 (°)", "J6 (°)",
                 self.tr("Tool"), self.tr("Configuration")]
        self.table.setHorizontalHeaderLabels(heads)
        self.columns_label.setText(self.tr("Show"))
        for i, text in enumerate((self.tr("Pose"), self.tr("Joints"),
                                  self.tr("Pose and joints"))):
            self.columns.setItemText(i, text)
        self.record.setText(self.tr("Record"))
        self.insert_before.setText(self.tr("Insert before"))
        self.insert_after.setText(self.tr("Insert after"))
        self.rename.setText(self.tr("Rename…"))
        self.delete.setText(self.tr("Delete"))
        self._tips = {
            "record": self.tr("Record the current pose (actual joints, active tool) as a new "
                              "point"),
            "before": self.tr("Record the current pose as a new point before the selected one"),
            "after": self.tr("Record the current pose as a new point after the selected one"),
            "rename": self.tr("Rename the selected point and every line using it"),
            "delete": self.tr("Delete the selected point (refused while it is used)")}
        self.move_speed_label.setText(self.tr("Speed"))
        self.build_box.setTitle(self.tr("Program lines from the selected points"))
        self.insert_line.setText(self.tr("Insert at cursor"))
        self.insert_line.setToolTip(self.tr("Insert the line(s) at the editor's cursor"))
        self._update_program_label()
        self._motion_changed()
        self._refresh_controls(self.ctx.controller.status)

    # ---- the document -------------------------------------------------------------------
    def set_document(self, doc: ProgramDocument | None) -> None:
        """The Program page's current program (None: none is open)."""
        if self.document is not None:
            for sig, slot in ((self.document.changed, self._doc_changed),
                              (self.document.saved, self._update_program_label),
                              (self.document.renamed, self._renamed),
                              (self.document.destroyed, self._document_gone),
                              (self.document.lock_changed, self._lock_changed)):
                with contextlib.suppress(RuntimeError, TypeError):
                    sig.disconnect(slot)
        self.document = doc
        if doc is not None:
            doc.changed.connect(self._doc_changed)
            doc.saved.connect(self._update_program_label)
            doc.renamed.connect(self._renamed)
            doc.destroyed.connect(self._document_gone)
            doc.lock_changed.connect(self._lock_changed)
        self.stack.setCurrentIndex(0 if doc is None else 1)
        self.set_message("")
        self.reload()

    def _document_gone(self, *_: object) -> None:
        # Only the current document's signal is connected.
        self.document = None
        self.points = []
        self.stack.setCurrentIndex(0)

    def _lock_changed(self, _reason: str) -> None:
        self._refresh_controls(self.ctx.controller.status)

    def _renamed(self, _name: str) -> None:
        self._update_program_label()

    def _doc_changed(self) -> None:
        self._update_program_label()
        if self.isVisible():
            self._reload_timer.start()
        else:
            self._dirty = True

    def showEvent(self, e: QShowEvent) -> None:
        super().showEvent(e)
        if self._dirty:
            self.reload()
        else:
            self._refresh_controls(self.ctx.controller.status)

    def _update_program_label(self) -> None:
        doc = self.document
        if doc is None:
            self.program_label.setText("")
            return
        mark = " *" if doc.modified else ""
        self.program_label.setText(self.tr("Program: {0}{1} — {2} points").format(
            doc.name, mark, len(self.points)))
        self.undo.setEnabled(doc.qdoc.isUndoAvailable())
        self.redo.setEnabled(doc.qdoc.isRedoAvailable())

    def _undo(self, undo: bool) -> None:
        doc = self.document
        if doc is None:
            return
        if doc.lock_reason:
            self.set_message(self.tr("Not changed: {0}").format(reason_text(doc.lock_reason)),
                             error=True)
            return
        (doc.qdoc.undo if undo else doc.qdoc.redo)()
        self.reload()

    def reload(self, select: list[str] | None = None) -> None:
        """Rebuild the table from the document's text, keeping the selected points (or
        selecting ``select``). A long program is read in a pool thread (parsing it takes
        longer than a GUI tick may), a short one at once."""
        self._reload_timer.stop()
        self._dirty = False
        doc = self.document
        want = select if select is not None else self.selected_names()
        text = doc.text() if doc is not None else ""
        self._reload_gen += 1
        if len(text) <= SYNC_PARSE_CHARS:
            points = teach.list_points(text) if text else []
            self._show_points(points, self._missing_configs(points), want)
            return
        gen = self._reload_gen
        robot = self.ctx.robot
        known = set(self._config_cache)

        def work() -> tuple[list[TeachPoint], dict[tuple[float, ...], Config]]:
            points = teach.list_points(text)
            return points, _configs(robot, points, known)

        def done(out: tuple[list[TeachPoint], dict[tuple[float, ...], Config]]) -> None:
            if gen == self._reload_gen and self.document is doc:
                self._show_points(out[0], out[1], want)

        self.ctx.controller.run_in_background(work, done)

    def _missing_configs(self, points: list[TeachPoint]) -> dict[tuple[float, ...], Config]:
        return _configs(self.ctx.robot, points, set(self._config_cache))

    def _show_points(self, points: list[TeachPoint], configs: dict[tuple[float, ...], Config],
                     select: list[str]) -> None:
        if len(self._config_cache) > 5000:
            self._config_cache.clear()
        self._config_cache.update(configs)
        self.points = points
        self._fill_table()
        if select:
            self.select_points(select)
        self._update_program_label()
        self._refresh_controls(self.ctx.controller.status)

    def _fill_table(self) -> None:
        self._building = True
        try:
            t = self.table
            t.setRowCount(len(self.points))
            for r, p in enumerate(self.points):
                cells: list[str] = [p.name, *(_num(v, 3) for v in p.pose)]
                cells += ([_num(v, 3) for v in p.joints] if p.joints is not None else [""] * 6)
                cells += [p.tool or self.ctx.robot.model.tool_name, self._config_text(p)]
                for col, text in enumerate(cells):
                    item = t.item(r, col)
                    if item is None:
                        item = QTableWidgetItem()
                        t.setItem(r, col, item)
                    if col not in (pt.NAME_COL, pt.TOOL_COL, pt.CONFIG_COL):
                        item.setTextAlignment(Qt.AlignmentFlag.AlignRight
                                              | Qt.AlignmentFlag.AlignVCenter)
                    flags = Qt.ItemFlag.ItemIsSelectable | Qt.ItemFlag.ItemIsEnabled
                    if col not in (pt.TOOL_COL, pt.CONFIG_COL):
                        flags |= Qt.ItemFlag.ItemIsEditable
                    item.setFlags(flags)
                    if item.text() != text:
                        item.setText(text)
                vh = t.verticalHeaderItem(r) or QTableWidgetItem()
                vh.setText(self.tr("line {0}").format(p.line))
                t.setVerticalHeaderItem(r, vh)
            # Names are what the operator reads first: never elided (long tables are
            # measured on the rows Qt samples, so this stays cheap).
            t.resizeColumnToContents(pt.NAME_COL)
            if t.columnWidth(pt.NAME_COL) < self._name_min_w:
                t.setColumnWidth(pt.NAME_COL, self._name_min_w)
        finally:
            self._building = False

    def _config_text(self, p: TeachPoint) -> str:
        if p.joints is None:
            return self.tr("(pose only)")
        q = tuple(p.joints)
        if q not in self._config_cache:
            self._config_cache.update(_configs(self.ctx.robot, [p], set()))
        flags = self._config_cache.get(q)
        if flags is None:
            return "?"
        words = {"front": self.tr("front"), "rear": self.tr("rear"), "up": self.tr("up"),
                 "down": self.tr("down"), "noflip": self.tr("noflip"), "flip": self.tr("flip")}
        return " ".join(words.get(f, f) for f in flags)

    def _show_columns(self, which: int) -> None:
        """Pose (0), joints (1) or both (2): both do not fit beside the 3D view."""
        for col in pt.POSE_COLS:
            self.table.setColumnHidden(col, which == 1)
        for col in pt.JOINT_COLS:
            self.table.setColumnHidden(col, which == 0)

    # ---- selection -------------------------------------------------------------------
    def selected_rows(self) -> list[int]:
        rows = sorted({i.row() for i in self.table.selectedIndexes()})
        return [r for r in rows if r < len(self.points)]

    def selected_names(self) -> list[str]:
        return [self.points[r].name for r in self.selected_rows()]

    def current_point(self) -> TeachPoint | None:
        """The first selected point: only a highlighted row is acted on (never the row the
        keyboard focus was left on, which after a delete is a neighbour)."""
        rows = self.selected_rows()
        return self.points[rows[0]] if rows else None

    def select_points(self, names: list[str]) -> None:
        """Select the rows of these points (tests and the page itself)."""
        self.table.clearSelection()
        model = self.table.selectionModel()
        first = True
        for r, p in enumerate(self.points):
            if p.name in names:
                idx = self.table.model().index(r, 0)
                flag = (QItemSelectionModel.SelectionFlag.Select
                        | QItemSelectionModel.SelectionFlag.Rows)
                model.select(idx, flag)
                if first:
                    model.setCurrentIndex(idx, QItemSelectionModel.SelectionFlag.NoUpdate)
                    first = False

    def _selection_changed(self) -> None:
        self._update_preview()
        self._refresh_controls(self.ctx.controller.status)

    # ---- messages and dialogs (tests replace the dialogs) ----------------------------------
    def set_message(self, text: str, error: bool = False) -> None:
        self.message.setText(text)
        if self.message.property("warning") != error:
            self.message.setProperty("warning", error)
            self.message.style().unpolish(self.message)
            self.message.style().polish(self.message)

    def ask_name(self, title: str, label: str, text: str) -> str | None:
        """Ask for a point name (None: cancelled)."""
        release = getattr(self.window(), "release_holds", None)
        if release is not None:
            release()
        value, ok = QInputDialog.getText(self, title, label, text=text)
        return value if ok else None

    # ---- edits -----------------------------------------------------------------------
    def _apply(self, new_text: str, message: str, select: list[str] | None = None) -> str:
        """Put the edited text into the document (one undo step); "" or why not (the
        program runs and is locked)."""
        doc = self.document
        assert doc is not None
        why = doc.set_text(new_text) or ""
        self.reload(select=None if why else select)
        if why:
            self.set_message(self.tr("Not changed: {0}").format(reason_text(why)), error=True)
        else:
            self.set_message(message)
        return why

    def _tool(self, name: str | None) -> Any:
        st = self.ctx.controller.status
        return pt.tool_matrix(self.ctx.robot, name, st.frame_poses, self.ctx.plan.tools)

    def record_verdict(self) -> Verdict:
        if self.document is None:
            return Verdict(False, self.tr("no program is open"))
        if self.document.lock_reason:
            return Verdict(False, self.document.lock_reason)
        v = self.ctx.controller.verdict(lambda s: guards.OK)
        if not v:
            return v
        st = self.ctx.controller.status
        if st.moving:
            return Verdict(False, self.tr("the robot is moving: record at standstill"))
        if self._tool(st.tool) is None:
            return Verdict(False, self.tr("the active tool {0} has no known pose").format(st.tool))
        return guards.OK

    def record_point(self, where: str | None) -> str:
        """Record the current pose as a new point: at the end (``where`` None), or
        "before" / "after" the selected point. Returns "" or the reason it was refused."""
        v = self.record_verdict()
        ref = self.current_point()
        if v and where is not None and ref is None:
            v = Verdict(False, self.tr("select the point to insert next to first"))
        if not v:
            why = reason_text(v.reason)
            self.set_message(self.tr("Not recorded: {0}").format(why), error=True)
            return v.reason
        assert self.document is not None
        st = self.ctx.controller.status
        q = tuple(float(x) + 0.0 for x in st.joints_deg)
        pose = self.ctx.robot.forward_pose(q, self._tool(st.tool))
        src = self.document.text()
        try:
            if where is None:
                new, name = teach.add_point(src, None, pose, q, st.tool)
            elif where == "before":
                assert ref is not None
                new, name = teach.insert_point(src, None, pose, q, st.tool, before=ref.name)
            else:
                assert ref is not None
                new, name = teach.insert_point(src, None, pose, q, st.tool, after=ref.name)
        except TeachError as exc:
            self.set_message(self.tr("Not recorded: {0}").format(str(exc)), error=True)
            return str(exc)
        return self._apply(new, self.tr("Recorded {0} (tool {1})").format(name, st.tool),
                           select=[name])

    def delete_selected(self) -> str:
        """Delete the selected points; refused (nothing deleted) while one is used."""
        names = self.selected_names()
        if self.document is None or not names:
            return "nothing selected"
        src = self.document.text()
        try:
            for n in names:
                src = teach.delete_point(src, n)
        except TeachError as exc:
            self.set_message(self.tr("Not deleted: {0}").format(str(exc)), error=True)
            return str(exc)
        return self._apply(src, self.tr("Deleted {0}").format(", ".join(names)))

    def _rename_clicked(self) -> None:
        p = self.current_point()
        if p is None:
            return
        new = self.ask_name(self.tr("Rename point"),
                            self.tr("New name for {0} (its uses are renamed too):").format(
                                p.name), p.name)
        if new is not None:
            self.rename_point(p.name, new)

    def rename_point(self, old: str, new: str) -> str:
        if self.document is None:
            return "no program is open"
        try:
            text = teach.rename_point(self.document.text(), old, new.strip())
        except TeachError as exc:
            self.set_message(self.tr("Not renamed: {0}").format(str(exc)), error=True)
            self.reload()
            return str(exc)
        return self._apply(text, self.tr("Renamed {0} to {1}").format(old, new.strip()),
                           select=[new.strip()])

    def _item_changed(self, item: QTableWidgetItem) -> None:
        if self._building:
            return
        self.edit_cell(item.row(), item.column(), item.text())

    def edit_cell(self, row: int, col: int, text: str) -> str:
        """Apply a typed cell value; returns "" or the reason (the table shows the old
        value again and the program is unchanged)."""
        if self.document is None or not 0 <= row < len(self.points):
            return "no such point"
        p = self.points[row]
        src = self.document.text()
        try:
            new, note = pt.edit_cell(self.ctx.robot, src, p, col, text, self._tool(p.tool))
        except TeachError as exc:
            # Back to what the program says (the typed text is not kept).
            self.reload()
            self.set_message(self.tr("Refused: {0}").format(str(exc)), error=True)
            return str(exc)
        if new == src:
            self.reload()
            return ""
        return self._apply(new, note or self.tr("{0} changed").format(
            text.strip() if col == pt.NAME_COL else p.name))

    def save_program(self) -> str:
        doc = self.document
        if doc is None:
            return "no program is open"
        why = doc.save()
        if why:
            self.set_message(self.tr("Not saved: {0}").format(why), error=True)
        else:
            self.set_message(self.tr("Saved {0}").format(doc.name))
        self._update_program_label()
        return why

    # ---- move to point ---------------------------------------------------------------------
    def move_verdict(self) -> Verdict:
        p = self.current_point()
        if p is None:
            return Verdict(False, self.tr("select a point first"))
        run = self._run_state
        if run is not None and run.state in (RunState.RUNNING, RunState.PAUSED,
                                             RunState.STEPPING):
            return Verdict(False, self.tr("a program is running: stop it on the Program page "
                                          "first"))
        v = self.ctx.controller.verdict(guards.can_move)
        s = self.ctx.controller.status
        own_pause = s.paused and s.active_command == "MoveJ"
        if v and (s.moving or s.queued or s.active_command) and not own_pause:
            # can_move queues behind a running motion; a move to a point must not.
            return Verdict(False, self.tr("the robot is busy: wait until it stands still"))
        return v

    def _executor_status(self, st: Any) -> None:
        self._run_state = st
        self._status_key = None
        self._status_changed(self.ctx.controller.status)

    def _move_pressed(self) -> None:
        ctl = self.ctx.controller
        p = self.current_point()
        if p is None:
            return
        st = ctl.status
        try:
            q = pt.target_joints(self.ctx.robot, p, st.joints_deg, self._tool(p.tool))
        except TeachError as exc:
            self.set_message(self.tr("Cannot move: {0}").format(str(exc)), error=True)
            return
        cmd = c.MoveJ(joints_deg=q, speed_percent=float(self.move_speed.value()))
        resumable = st.paused and st.active_command == "MoveJ"
        if resumable and self._move_target != q:
            # A motion to another target is paused: it must not resume towards it. The new
            # MoveJ goes once the abort is done (sent with it, the abort could discard it).
            if st.mode is c.OperatingMode.MANUAL:
                ctl.press_hold(self.move)
            self._after_abort = (ctl.send(c.Abort()), cmd)
        else:
            ctl.motion_press(cmd, self.move)
        self._move_target = q
        self.set_message(self.tr("Moving to {0}").format(p.name))

    def _reply(self, reply: Reply) -> None:
        pending = self._after_abort
        if pending is None or reply.id != pending[0]:
            return
        if reply.kind is ReplyKind.DONE:
            self._after_abort = None
            ctl = self.ctx.controller
            if self.move.holding or ctl.status.mode is not c.OperatingMode.MANUAL:
                ctl.send(pending[1])
        elif reply.kind in (ReplyKind.REJECTED, ReplyKind.FAILED):
            self._after_abort = None
            self.set_message(self.tr("Cannot move: {0}").format(reason_text(reply.reason)),
                             error=True)

    # ---- program lines -----------------------------------------------------------------
    def _motion_changed(self) -> None:
        kind = self.motion.currentText() or "MoveJ"
        self.line_speed.blockSignals(True)
        if kind == "MoveJ":
            self.line_speed.setDecimals(0)
            self.line_speed.setRange(1.0, 100.0)
            self.line_speed.setSuffix(" %")
            self.line_speed_label.setText(self.tr("Speed"))
        else:
            self.line_speed.setDecimals(1)
            self.line_speed.setRange(0.1, self._max_tcp)
            self.line_speed.setSuffix(" mm/s")
            self.line_speed_label.setText(self.tr("Speed"))
        self.line_speed.setValue(self._motion_speeds.get(kind, 30.0))
        self.line_speed.blockSignals(False)
        self._update_preview()

    def lines_text(self) -> str:
        kind = self.motion.currentText()
        return pt.motion_lines(kind, self.selected_names(), float(self.line_speed.value()))

    def _update_preview(self) -> None:
        self._motion_speeds[self.motion.currentText()] = float(self.line_speed.value())
        n = len(self.selected_names())
        hint = ""
        if n == 0:
            hint = self.tr("select one or more points in the table")
        elif self.motion.currentText() == "MoveC" and n not in (2, 3):
            hint = self.tr("MoveC needs 2 points (via, end) or 3 (start, via, end); {0} "
                           "selected").format(n)
        try:
            text = self.lines_text() if not hint else ""
        except TeachError as exc:
            hint = str(exc)
        if self.line_preview.property("readout") != (not hint):
            self.line_preview.setProperty("readout", not hint)   # the line monospaced
            self.line_preview.style().unpolish(self.line_preview)
            self.line_preview.style().polish(self.line_preview)
        if hint:
            self.line_preview.setText(hint)
            self.insert_line.setEnabled(False)
            self.insert_line.setToolTip(hint)
            return
        first = text.split("\n")
        self.line_preview.setText(first[0] + (f"  (+{len(first) - 1})" if len(first) > 1
                                              else ""))
        self.insert_line.setEnabled(self.document is not None)
        self.insert_line.setToolTip(self.tr("Insert the line(s) at the editor's cursor"))

    def insert_lines(self) -> str:
        """Send the program lines to the editor's cursor; returns "" or the reason."""
        if self.document is None:
            return "no program is open"
        try:
            text = self.lines_text()
        except TeachError as exc:
            self.set_message(self.tr("No line: {0}").format(str(exc)), error=True)
            return str(exc)
        self.ctx.hub.insert_program_text.emit(text)
        n = text.count("\n") + 1
        self.set_message(self.tr("Inserted {0} line(s) at the editor's cursor").format(n))
        return ""

    # ---- enabling ----------------------------------------------------------------------
    def _frames_changed(self) -> None:
        self._refresh_controls(self.ctx.controller.status)

    def _status_changed(self, s: Status) -> None:
        key = (*pt.status_key(s), self.ctx.controller.connection)
        if key != self._status_key:
            self._status_key = key
            self._refresh_controls(s)

    def _refresh_controls(self, s: Status) -> None:
        if self.document is None or not self.isVisible():
            return
        has = self.current_point() is not None
        v = self.record_verdict()
        tips = self._tips
        show_verdict(self.record, v, tips["record"])
        for key, b in (("before", self.insert_before), ("after", self.insert_after)):
            vb = v if not v or has else Verdict(False, self.tr("select a point first"))
            show_verdict(b, vb, tips[key])
        sel = Verdict(True) if has else Verdict(False, self.tr("select a point first"))
        locked = self.document.lock_reason
        if locked:
            sel = Verdict(False, locked)
        show_verdict(self.rename, sel, tips["rename"])
        show_verdict(self.delete, sel, tips["delete"])
        manual = s.mode is c.OperatingMode.MANUAL
        self.move.setText(self.tr("Move to point (hold)") if manual
                          else self.tr("Move to point"))
        if not self.move.holding:
            show_verdict(self.move, self.move_verdict(),
                         self.tr("MoveJ to the selected point's joints") + (
                             self.tr(" (hold to move; release stops)") if manual else ""))
        self.save.setEnabled(self.document is not None)


def _configs(robot: Any, points: list[TeachPoint], known: set[tuple[float, ...]]
             ) -> dict[tuple[float, ...], Config]:
    """The configuration flags of the points' joints not in ``known`` (pool-thread safe)."""
    out: dict[tuple[float, ...], Config] = {}
    for p in points:
        if p.joints is None:
            continue
        q = tuple(p.joints)
        if q not in known and q not in out:
            out[q] = pt.config_flags(robot, q)
    return out


def _num(v: float, decimals: int) -> str:
    return f"{round(float(v), decimals) + 0.0:.{decimals}f}"
