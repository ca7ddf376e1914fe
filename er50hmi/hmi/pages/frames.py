"""The Frames page: the cell's tools and user frames, their calibration, and which are active.

Owns defining (an entered pose, or a guided calibration from
:mod:`er50hmi.hmi.calibwizard`), deleting and selecting tools and user frames.
Every change is written to the cell folder first (:class:`~er50hmi.cellfolder.CellFolder`:
locked, atomic, in a pool thread) and then applied to the running controller
(``DefineFrame`` / ``DeleteFrame`` / ``SelectTool`` / ``SelectFrame``), so what
the robot uses now is what the next start uses; a refusal of either is shown
with its reason. Controls are enabled from the guards of the latest status.
After a write ``hub.frames_changed`` is emitted.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from PySide6.QtCore import Qt
from PySide6.QtGui import QFont, QShowEvent
from PySide6.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QDoubleSpinBox,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from er50hmi.cellfolder import (
    CellFolderError,
    FrameTable,
    LoadedFrames,
    SaveResult,
    name_problem,
    pose_problem,
)
from er50hmi.hmi import pointtable as pt
from er50hmi.hmi.calibwizard import ToolCalibrationPanel, UserFrameCalibrationPanel
from er50hmi.hmi.context import AppContext
from er50hmi.hmi.i18n import reason_text
from er50hmi.hmi.pages.base import Page
from er50hmi.hmi.widgets import show_verdict
from er50hmi.motion import commands as c
from er50hmi.motion import guards
from er50hmi.motion.commands import ANGLE_MAX_DEG, POSITION_MAX_MM, RESERVED_FRAME_NAMES
from er50hmi.motion.guards import Verdict
from er50hmi.motion.status import Reply, ReplyKind, Status

AXES = ("x", "y", "z", "a", "b", "c")


class PoseForm(QWidget):
    """A name and six numbers (x y z mm, a b c deg) with a Define button."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        lay = QGridLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        self.name_label = QLabel()
        self.name = QLineEdit()
        lay.addWidget(self.name_label, 0, 0)
        lay.addWidget(self.name, 0, 1, 1, 5)
        self.spins: list[QDoubleSpinBox] = []
        for i, axis in enumerate(AXES):
            s = QDoubleSpinBox()
            s.setDecimals(3)
            if i < 3:
                s.setRange(-POSITION_MAX_MM + 0.001, POSITION_MAX_MM - 0.001)
                s.setSuffix(" mm")
            else:
                s.setRange(-min(ANGLE_MAX_DEG, 360.0), min(ANGLE_MAX_DEG, 360.0))
                s.setSuffix(" °")
            s.setMinimumWidth(110)
            label = QLabel(axis)
            label.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
            lay.addWidget(label, 1 + i // 3, 2 * (i % 3))
            lay.addWidget(s, 1 + i // 3, 2 * (i % 3) + 1)
            self.spins.append(s)
        self.define = QPushButton()
        self.define.setMinimumHeight(36)
        lay.addWidget(self.define, 3, 0, 1, 6)

    def pose(self) -> tuple[float, ...]:
        return tuple(float(s.value()) for s in self.spins)

    def set_values(self, name: str, pose: Sequence[float]) -> None:
        self.name.setText(name)
        for s, v in zip(self.spins, pose, strict=True):
            s.setValue(float(v))


class FramesPage(Page):
    key = "frames"

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(ctx, parent)
        self.loaded: LoadedFrames | None = None
        self._pending: dict[int, str] = {}   # command id -> what it applies
        self._writing = 0
        self._shown_key: tuple[Any, ...] | None = None
        ctl = ctx.controller
        lay = QVBoxLayout(self)
        lay.setContentsMargins(10, 10, 10, 10)

        # ---- active tool and frame -------------------------------------------------------
        self.active_box = QGroupBox()
        al = QGridLayout(self.active_box)
        self.tool_label = QLabel()
        self.tool_combo = QComboBox()
        self.tool_combo.setMinimumWidth(160)
        self.select_tool = QPushButton()
        self.select_tool.clicked.connect(lambda: self.select("tool", self.tool_combo.currentText()))
        self.frame_label = QLabel()
        self.frame_combo = QComboBox()
        self.frame_combo.setMinimumWidth(160)
        self.select_frame = QPushButton()
        self.select_frame.clicked.connect(
            lambda: self.select("user", self.frame_combo.currentText()))
        for combo in (self.tool_combo, self.frame_combo):
            combo.currentTextChanged.connect(lambda _: self._refresh_controls(ctl.status))
        self.active_now = QLabel()
        self.active_now.setStyleSheet("font-weight: bold;")
        al.addWidget(self.tool_label, 0, 0)
        al.addWidget(self.tool_combo, 0, 1)
        al.addWidget(self.select_tool, 0, 2)
        al.addWidget(self.frame_label, 1, 0)
        al.addWidget(self.frame_combo, 1, 1)
        al.addWidget(self.select_frame, 1, 2)
        al.addWidget(self.active_now, 0, 3, 2, 1)
        al.setColumnStretch(3, 1)
        lay.addWidget(self.active_box)

        # ---- tabs ------------------------------------------------------------------------
        self.tabs = QTabWidget()
        lay.addWidget(self.tabs, 1)
        self.tools_tab, self.tool_table, self.tool_form, self.delete_tool = self._frame_tab("tool")
        self.users_tab, self.user_table, self.user_form, self.delete_user = self._frame_tab("user")
        self.tool_calib = ToolCalibrationPanel(ctx, self.define)
        self.user_calib = UserFrameCalibrationPanel(ctx, self.define)
        for panel in (self.tool_calib, self.user_calib):
            panel.name.textChanged.connect(lambda _: self._refresh_controls(ctl.status))
        self.tabs.addTab(self.tools_tab, "")
        self.tabs.addTab(self.tool_calib, "")
        self.tabs.addTab(self.users_tab, "")
        self.tabs.addTab(self.user_calib, "")

        self.message = QLabel()
        self.message.setWordWrap(True)
        self.message.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        lay.addWidget(self.message)

        ctl.status_changed.connect(self._status_changed)
        ctl.connection_changed.connect(lambda _: self._status_changed(ctl.status))
        ctl.reply_arrived.connect(self._reply)
        ctx.hub.frames_changed.connect(self.reload)
        self.retranslate()
        self.reload()

    def _frame_tab(self, kind: str) -> tuple[QWidget, QTableWidget, PoseForm, QPushButton]:
        w = QWidget()
        vl = QVBoxLayout(w)
        table = QTableWidget(0, 9)
        table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        table.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        table.verticalHeader().setVisible(False)
        hh = table.horizontalHeader()
        hh.setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        hh.setStretchLastSection(True)
        vl.addWidget(table, 1)
        form = PoseForm()
        delete = QPushButton()
        row = QHBoxLayout()
        row.addStretch(1)
        row.addWidget(delete)
        vl.addLayout(row)
        box = QGroupBox()
        QVBoxLayout(box).addWidget(form)
        vl.addWidget(box)
        table.itemSelectionChanged.connect(lambda: self._row_selected(kind))
        form.name.textChanged.connect(lambda _: self._refresh_controls(
            self.ctx.controller.status))
        delete.clicked.connect(lambda: self.delete(kind, self._selected_name(kind) or ""))
        form.define.clicked.connect(lambda: self.define(kind, form.name.text().strip(),
                                                        form.pose()))
        setattr(self, f"_{kind}_box", box)
        return w, table, form, delete

    # ---- strings ----------------------------------------------------------------------
    def title(self) -> str:
        return self.tr("Frames")

    def retranslate(self) -> None:
        self.active_box.setTitle(self.tr("Active"))
        self.tool_label.setText(self.tr("Tool"))
        self.frame_label.setText(self.tr("Frame"))
        self.select_tool.setText(self.tr("Select tool"))
        self.select_frame.setText(self.tr("Select frame"))
        self.tabs.setTabText(0, self.tr("Tools"))
        self.tabs.setTabText(1, self.tr("Calibrate tool (4 points)"))
        self.tabs.setTabText(2, self.tr("User frames"))
        self.tabs.setTabText(3, self.tr("Calibrate frame (3 points)"))
        for kind, table, form, delete in (
                ("tool", self.tool_table, self.tool_form, self.delete_tool),
                ("user", self.user_table, self.user_form, self.delete_user)):
            table.setHorizontalHeaderLabels(
                [self.tr("Active"), self.tr("Name"), "x (mm)", "y (mm)", "z (mm)", "a (°)",
                 "b (°)", "c (°)", self.tr("Where")])
            form.name_label.setText(self.tr("Name"))
            box: QGroupBox = getattr(self, f"_{kind}_box")
            if kind == "tool":
                box.setTitle(self.tr("Enter a tool: the TCP in the flange frame"))
                form.define.setText(self.tr("Define tool"))
                delete.setText(self.tr("Delete tool"))
            else:
                box.setTitle(self.tr("Enter a user frame: its pose in the base frame"))
                form.define.setText(self.tr("Define user frame"))
                delete.setText(self.tr("Delete user frame"))
        self.tool_calib.retranslate()
        self.user_calib.retranslate()
        self._shown_key = None
        self._status_changed(self.ctx.controller.status)

    # ---- reading ---------------------------------------------------------------------
    def reload(self) -> None:
        """Re-read the cell folder's frames (small file) and show them."""
        self.loaded = self.ctx.cell_folder.load_frames(self.ctx.robot)
        if self.loaded.problems:
            self.set_message(self.tr("The cell folder's frames have problems: {0}").format(
                "; ".join(self.loaded.problems)), error=True)
        self._shown_key = None
        self._status_changed(self.ctx.controller.status)

    def showEvent(self, e: QShowEvent) -> None:
        super().showEvent(e)
        self.reload()

    def rows(self, kind: str) -> list[tuple[str, tuple[float, ...], str]]:
        """(name, pose, where) of the tools or user frames: saved in the cell folder,
        known to the controller, or both."""
        robot = self.ctx.robot
        table = self.loaded.table if self.loaded is not None else FrameTable()
        s = self.ctx.controller.status
        live = {n: tuple(p) for k, n, p in s.frame_poses if k == kind}
        out: list[tuple[str, tuple[float, ...], str]] = []
        if kind == "tool":
            out.append((robot.model.tool_name, tuple(robot.model.tool_pose),
                        self.tr("robot file")))
            live.pop(robot.model.tool_name, None)
        for e in table.entries(kind):
            pose = tuple(e.pose)
            where = self.tr("cell folder")
            if self.ctx.controller.connected:
                cur = live.pop(e.name, None)
                if cur is None:
                    where = self.tr("cell folder (not in the controller)")
                elif max(abs(a - b) for a, b in zip(cur, pose, strict=True)) > 1e-6:
                    where = self.tr("cell folder (the controller has another pose)")
            out.append((e.name, pose, where))
        for n, p in live.items():
            out.append((n, p, self.tr("controller only (not saved)")))
        return out

    def _status_changed(self, s: Status) -> None:
        if not self.isVisible() and self._shown_key is not None:
            return
        key = (*pt.status_key(s), self.ctx.controller.connection, id(self.loaded))
        if key != self._shown_key:
            self._shown_key = key
            self._fill()
            self._refresh_controls(s)

    def _fill(self) -> None:
        s = self.ctx.controller.status
        active = {"tool": s.tool, "user": s.frame}
        for kind, table in (("tool", self.tool_table), ("user", self.user_table)):
            keep = self._selected_name(kind)
            rows = self.rows(kind)
            table.blockSignals(True)
            # Selection by name, never by row: a deleted row must not pass its selection on.
            table.clearSelection()
            table.setRowCount(len(rows))
            for r, (name, pose, where) in enumerate(rows):
                mark = "●" if name == active[kind] else ""
                cells = [mark, name, *(f"{v:.3f}" for v in pose), where]
                for col, text in enumerate(cells):
                    item = table.item(r, col)
                    if item is None:
                        item = QTableWidgetItem()
                        table.setItem(r, col, item)
                    item.setText(text)
                    if 2 <= col <= 7:
                        item.setTextAlignment(Qt.AlignmentFlag.AlignRight
                                              | Qt.AlignmentFlag.AlignVCenter)
                    elif col == 0:
                        item.setTextAlignment(Qt.AlignmentFlag.AlignCenter)
                    font = QFont(item.font())
                    font.setBold(bool(mark))
                    item.setFont(font)
                if name == keep:
                    table.selectRow(r)
            table.blockSignals(False)
        connected = self.ctx.controller.connected
        tools = list(s.tools) if connected else [r[0] for r in self.rows("tool")]
        frames = list(s.frames) if connected else [*RESERVED_FRAME_NAMES,
                                                    *(r[0] for r in self.rows("user"))]
        for combo, names, cur in ((self.tool_combo, tools, s.tool),
                                  (self.frame_combo, frames, s.frame)):
            chosen = combo.currentText()
            if [combo.itemText(i) for i in range(combo.count())] != names:
                combo.blockSignals(True)
                combo.clear()
                combo.addItems(names)
                combo.setCurrentText(chosen if chosen in names else cur)
                combo.blockSignals(False)
        self.active_now.setText(self.tr("Now: tool {0}, frame {1}").format(s.tool, s.frame))

    def _selected_name(self, kind: str) -> str | None:
        table = self.tool_table if kind == "tool" else self.user_table
        rows = {i.row() for i in table.selectedIndexes()}
        if not rows:
            return None
        item = table.item(min(rows), 1)
        return item.text() if item is not None else None

    def _row_selected(self, kind: str) -> None:
        name = self._selected_name(kind)
        if name is not None:
            pose = next((p for n, p, _ in self.rows(kind) if n == name), None)
            if pose is not None:
                (self.tool_form if kind == "tool" else self.user_form).set_values(name, pose)
        self._refresh_controls(self.ctx.controller.status)

    # ---- enabling ----------------------------------------------------------------------
    def _refresh_controls(self, s: Status) -> None:
        ctl = self.ctx.controller
        idle = Verdict(False, self.tr("a change is being saved")) if self._writing else guards.OK
        robot_tool = self.ctx.robot.model.tool_name
        for kind, form, delete in (("tool", self.tool_form, self.delete_tool),
                                   ("user", self.user_form, self.delete_user)):
            name = form.name.text().strip()
            v = idle if not idle else self.define_verdict(kind, name)
            show_verdict(form.define, v, self.tr("Save in the cell folder and apply to the "
                                                 "controller"))
            sel = self._selected_name(kind)
            if sel is None:
                dv = Verdict(False, self.tr("select one in the table first"))
            elif kind == "tool" and sel == robot_tool:
                dv = Verdict(False, self.tr("the robot file's tool cannot be deleted"))
            else:
                dv = idle if not idle else ctl.verdict(guards.can_delete_frame, sel, kind)
            show_verdict(delete, dv, self.tr("Delete from the cell folder and the controller"))
        tool = self.tool_combo.currentText()
        frame = self.frame_combo.currentText()
        vt = idle if not idle else ctl.verdict(guards.can_select_tool, tool)
        if vt and tool == s.tool:
            vt = Verdict(False, self.tr("{0} is the active tool").format(tool))
        vf = idle if not idle else ctl.verdict(guards.can_select_frame, frame)
        if vf and frame == s.frame:
            vf = Verdict(False, self.tr("{0} is the active frame").format(frame))
        show_verdict(self.select_tool, vt, self.tr("Make it the active tool (saved)"))
        show_verdict(self.select_frame, vf, self.tr("Make it the active frame (saved)"))
        self.tool_calib.refresh(s)
        self.user_calib.refresh(s)

    def define_verdict(self, kind: str, name: str, pose: Sequence[float] | None = None
                       ) -> Verdict:
        why = name_problem(name)
        if why:
            return Verdict(False, why)
        if kind == "tool" and name == self.ctx.robot.model.tool_name:
            return Verdict(False, self.tr("tool {0} is the robot file's tool: change it in "
                                          "the robot file").format(name))
        if pose is not None:
            why = pose_problem(list(pose))
            if why:
                return Verdict(False, why)
        return self.ctx.controller.verdict(guards.can_define_frame, name, kind)

    # ---- writing -----------------------------------------------------------------------
    def set_message(self, text: str, error: bool = False) -> None:
        self.message.setText(text)
        if self.message.property("warning") != error:
            self.message.setProperty("warning", error)
            self.message.style().unpolish(self.message)
            self.message.style().polish(self.message)

    def _write(self, save: Callable[[], SaveResult], command: c.Command, done_text: str) -> None:
        """Save in the cell folder (pool thread), then apply to the controller."""
        self._writing += 1
        self._refresh_controls(self.ctx.controller.status)

        def saved(res: SaveResult) -> None:
            self._writing -= 1
            cid = self.ctx.controller.send(command)
            self._pending[cid] = done_text
            notes = (" " + " ".join(res.notes)) if res.notes else ""
            self.set_message(done_text + notes)
            self.ctx.hub.frames_changed.emit()

        def failed(exc: BaseException) -> None:
            self._writing -= 1
            text = str(exc) if isinstance(exc, CellFolderError | OSError) else repr(exc)
            self.set_message(self.tr("Not saved: {0}").format(text), error=True)
            self._refresh_controls(self.ctx.controller.status)

        self.ctx.controller.run_in_background(save, saved, failed)

    def _reply(self, reply: Reply) -> None:
        what = self._pending.get(reply.id)
        if what is None:
            return
        if reply.kind in (ReplyKind.REJECTED, ReplyKind.FAILED):
            del self._pending[reply.id]
            self.set_message(self.tr("{0} — saved in the cell folder, but the controller "
                                     "refused it: {1}").format(what, reason_text(reply.reason)),
                             error=True)
        elif reply.kind is ReplyKind.DONE:
            del self._pending[reply.id]

    def define(self, kind: str, name: str, pose: Sequence[float]) -> str:
        """Define (or replace) a tool or user frame; "" or the reason it was refused."""
        v = self.define_verdict(kind, name, pose)
        if not v or self._writing:
            why = v.reason if not v else "a change is being saved"
            self.set_message(self.tr("Not defined: {0}").format(reason_text(why)), error=True)
            return why
        robot, folder = self.ctx.robot, self.ctx.cell_folder
        p = tuple(float(x) + 0.0 for x in pose)
        noun = self.tr("tool") if kind == "tool" else self.tr("user frame")
        self._write(lambda: folder.define_frame(robot, kind, name, p),
                    c.DefineFrame(name=name, kind=kind, pose=p),  # type: ignore[arg-type]
                    self.tr("Saved {0} {1} = {2}").format(
                        noun, name, "  ".join(f"{v:.3f}" for v in p)))
        return ""

    def delete(self, kind: str, name: str) -> str:
        v = self.ctx.controller.verdict(guards.can_delete_frame, name, kind)
        if v and kind == "tool" and name == self.ctx.robot.model.tool_name:
            v = Verdict(False, self.tr("the robot file's tool cannot be deleted"))
        if not v or self._writing:
            why = v.reason if not v else "a change is being saved"
            self.set_message(self.tr("Not deleted: {0}").format(reason_text(why)), error=True)
            return why
        if not self.confirm(self.tr("Delete {0} from the cell folder and the controller?")
                            .format(name)):
            return "cancelled"
        robot, folder = self.ctx.robot, self.ctx.cell_folder
        self._write(lambda: folder.delete_frame(robot, kind, name),
                    c.DeleteFrame(name=name, kind=kind),
                    self.tr("Deleted {0}").format(name))
        return ""

    def select(self, kind: str, name: str) -> str:
        """Make ``name`` the active tool (kind "tool") or frame (kind "user": base, tool or
        a user frame)."""
        ctl = self.ctx.controller
        guard = guards.can_select_tool if kind == "tool" else guards.can_select_frame
        v = ctl.verdict(guard, name)
        if not v or self._writing:
            why = v.reason if not v else "a change is being saved"
            self.set_message(self.tr("Not selected: {0}").format(reason_text(why)), error=True)
            return why
        robot, folder = self.ctx.robot, self.ctx.cell_folder
        if kind == "tool":
            self._write(lambda: folder.select(robot, tool=name), c.SelectTool(name=name),
                        self.tr("Active tool: {0}").format(name))
        else:
            self._write(lambda: folder.select(robot, frame=name), c.SelectFrame(name=name),
                        self.tr("Active frame: {0}").format(name))
        return ""

    def confirm(self, text: str) -> bool:
        """Ask before deleting (tests replace this)."""
        from PySide6.QtWidgets import QMessageBox

        release = getattr(self.window(), "release_holds", None)
        if release is not None:
            release()
        answer = QMessageBox.question(self, self.tr("Delete"), text)
        return answer == QMessageBox.StandardButton.Yes
