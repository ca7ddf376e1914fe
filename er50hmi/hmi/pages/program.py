"""The Program page: the online editor with its file manager, diagnostics and run controls.

Owns the open programs (one tab and :class:`~er50hmi.hmi.document.ProgramDocument`
each), the file actions (New, Open, Save, Save as, Rename, Close, Delete: every
name goes through the :class:`~er50hmi.program.files.ProgramStore`, which refuses
names leaving the programs folder; its message is shown), the rule that unsaved
changes are never lost without a prompt (closing a tab, opening over it, closing
the window: :meth:`ProgramPage.may_close`), the detection of a file changed on
disk (a 1 s check of each open file's fingerprint, offered to reload in a bar
above the editor), live diagnostics (a background compile 300 ms after the last
keystroke; underlines in the editor, the problems pane), the run controls through
:class:`~er50hmi.hmi.runpanel.ProgramRunner`, and what the other pages hear from
it: ``hub.program_document_changed`` (the current tab), ``hub.insert_program_text``
(the Teach page's lines, at the cursor), ``hub.executor_status`` and
``hub.preview_path`` (the compiled program's path, or the statement's under the
cursor when it is a motion).

Every dialog goes through a small method (:meth:`ask_name`, :meth:`confirm`,
:meth:`ask_unsaved`, :meth:`ask_open`, :meth:`show_message`) that tests replace.
Nothing here blocks: compiles and previews run in the controller's pool; program
files are small and saved directly.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QKeySequence, QShortcut
from PySide6.QtWidgets import (
    QFrame,
    QHBoxLayout,
    QInputDialog,
    QLabel,
    QLineEdit,
    QMessageBox,
    QPushButton,
    QSplitter,
    QTabWidget,
    QToolButton,
    QTreeWidget,
    QTreeWidgetItem,
    QVBoxLayout,
    QWidget,
)

from er50hmi.hmi.context import AppContext
from er50hmi.hmi.document import DiskState, ProgramDocument
from er50hmi.hmi.editor import CodeEditor, FindBar
from er50hmi.hmi.filemanager import ProgramFiles
from er50hmi.hmi.highlighter import ProgramHighlighter
from er50hmi.hmi.i18n import reason_text
from er50hmi.hmi.pages.base import Page
from er50hmi.hmi.recovery import RecoveryKeeper
from er50hmi.hmi.runpanel import ACTIVE_STATES, ProgramRunner, RunPanel
from er50hmi.hmi.widgets import HoldButton, show_verdict
from er50hmi.motion import commands as c
from er50hmi.motion import guards
from er50hmi.motion.guards import Verdict
from er50hmi.motion.status import Status
from er50hmi.program.compiler import compile_program
from er50hmi.program.diagnostics import Diagnostic, Severity, count_by_severity
from er50hmi.program.executor import ExecutorStatus, RunState
from er50hmi.program.files import ProgramFileError
from er50hmi.program.model import CompileResult, Jump, MoveC, MoveJ, MoveL, SetDO, Wait, WaitDI
from er50hmi.program.preview import motion_step_at_line, program_path, step_path

LIVE_COMPILE_MS = 300
DISK_CHECK_MS = 1000
CONTROLS_REFRESH_MS = 100
# How long a MANUAL press waits for the worker to show the lease before giving up.
LEASE_WAIT_S = 2.0
NEW_PROGRAM_TEXT = "// New program\n"
SETTINGS_KEY = "program/splitter"
OPEN_KEY = "program/open"            # the programs open at the last close (JSON list)
FIRST_PROGRAM = "paper_experiment.txt"  # shown at the very first start


@dataclass
class _Pending:
    """A pressed run control waiting for its compile and (MANUAL) the lease."""

    action: str
    button: QWidget
    tab: _Tab
    line: int
    deadline: float     # monotonic time after which a MANUAL press gives up on the lease


class _DiskBar(QFrame):
    """"The file changed on disk" above the editor, with Reload and Keep mine."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("diskBar")
        self.setStyleSheet("QFrame#diskBar{background:#fff1c2;border:1px solid #d99a00;}")
        lay = QHBoxLayout(self)
        lay.setContentsMargins(8, 3, 8, 3)
        self.text = QLabel()
        self.text.setWordWrap(True)
        self.reload = QPushButton()
        self.keep = QPushButton()
        lay.addWidget(self.text, 1)
        lay.addWidget(self.reload)
        lay.addWidget(self.keep)
        self.hide()


class _Tab(QWidget):
    """One open program: its document, editor, disk bar and last compile."""

    def __init__(self, doc: ProgramDocument) -> None:
        super().__init__()
        self.doc = doc
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(0)
        self.bar = _DiskBar()
        self.editor = CodeEditor(doc.qdoc)
        self.editor.setObjectName("programEditor")
        self.highlighter = ProgramHighlighter(doc.qdoc)
        lay.addWidget(self.bar)
        lay.addWidget(self.editor, 1)
        doc.cursor_provider = self.editor.textCursor
        self.result: CompileResult | None = None
        self.source: str | None = None      # the text ``result`` was compiled from
        self.revision = -1                   # qdoc.revision() of that text
        self.path: np.ndarray | None = None  # the whole program's preview
        self.compiling = False
        self.again = False                   # edited while compiling: compile once more
        self.disk_notice: DiskState = DiskState.SAME
        self.explicit = False                # the queued compile was asked for by Compile

    @property
    def current(self) -> bool:
        """The last compile is of the text as it is now."""
        # The revision, not the text: this is asked at 10 Hz, a text compare costs O(size).
        return self.result is not None and self.revision == self.doc.qdoc.revision()


class ProgramPage(Page):
    key = "program"

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(ctx, parent)
        self.runner = ProgramRunner(ctx.controller, self)
        self._pending: _Pending | None = None
        self._last_preview_key: tuple[Any, ...] | None = None
        self.last_message = ""
        self._build()
        ctl = ctx.controller
        self.runner.status_changed.connect(self._exec_status)
        self.runner.notice.connect(lambda line, text: self._say(text))
        ctl.status_changed.connect(self._robot_status)
        ctl.connection_changed.connect(lambda _: self._schedule_controls())
        ctx.hub.insert_program_text.connect(self.insert_text)
        ctx.hub.frames_changed.connect(self._recompile_all)
        self._compile_timer = QTimer(self)
        self._compile_timer.setSingleShot(True)
        self._compile_timer.setInterval(LIVE_COMPILE_MS)
        self._compile_timer.timeout.connect(self._compile_dirty)
        self._dirty: list[_Tab] = []
        self._disk_timer = QTimer(self)
        self._disk_timer.setInterval(DISK_CHECK_MS)
        self._disk_timer.timeout.connect(self.check_disk)
        self._disk_timer.start()
        self._controls_timer = QTimer(self)
        self._controls_timer.setSingleShot(True)
        self._controls_timer.setInterval(CONTROLS_REFRESH_MS)
        self._controls_timer.timeout.connect(self.refresh_controls)
        self.retranslate()
        self._restore_splitters()
        self._restore_open()
        self.recovery = RecoveryKeeper(self)   # autosave; offers the last session's leftovers
        self.refresh_controls()

    # ---- layout ------------------------------------------------------------------------
    def _build(self) -> None:
        outer = QVBoxLayout(self)
        outer.setContentsMargins(6, 6, 6, 6)
        outer.setSpacing(6)
        bar = QHBoxLayout()
        bar.setSpacing(4)
        self.file_buttons: dict[str, QToolButton] = {}
        for key in ("new", "open", "save", "save_as", "rename", "close", "delete",
                    "|", "undo", "redo", "find"):
            if key == "|":
                sep = QFrame()
                sep.setFrameShape(QFrame.Shape.VLine)
                sep.setStyleSheet("color:#b8bec6")
                bar.addWidget(sep)
                continue
            b = QToolButton()
            b.setObjectName(f"file-{key}")
            b.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextOnly)
            b.setMinimumHeight(30)
            self.file_buttons[key] = b
            bar.addWidget(b)
        bar.addStretch(1)
        outer.addLayout(bar)
        fb = self.file_buttons
        fb["new"].clicked.connect(self.new_program)
        fb["open"].clicked.connect(self.open_dialog)
        fb["save"].clicked.connect(self.save_current)
        fb["save_as"].clicked.connect(self.save_as_current)
        fb["rename"].clicked.connect(self.rename_current)
        fb["close"].clicked.connect(lambda: self.close_tab(self.tabs.currentIndex()))
        fb["delete"].clicked.connect(self.delete_program)
        fb["undo"].clicked.connect(lambda: self._editor_call("undo"))
        fb["redo"].clicked.connect(lambda: self._editor_call("redo"))
        fb["find"].clicked.connect(self.show_find)

        self.files = ProgramFiles(self.ctx.store)
        self.files.open_requested.connect(self.open_program)
        self.tabs = QTabWidget()
        self.tabs.setObjectName("programTabs")
        self.tabs.setDocumentMode(True)
        self.tabs.setTabsClosable(True)
        self.tabs.setMovable(True)
        self.tabs.tabCloseRequested.connect(self.close_tab)
        self.tabs.currentChanged.connect(self._current_changed)
        self.empty = QLabel()
        self.empty.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.empty.setWordWrap(True)
        self.empty.setStyleSheet("color:#6b7280")
        self.find_bar = FindBar()
        self.find_bar.hide()
        center = QWidget()
        cl = QVBoxLayout(center)
        cl.setContentsMargins(0, 0, 0, 0)
        cl.setSpacing(0)
        cl.addWidget(self.tabs, 1)
        cl.addWidget(self.empty, 1)
        cl.addWidget(self.find_bar)

        self.problems = QTreeWidget()
        self.problems.setObjectName("problems")
        self.problems.setRootIsDecorated(False)
        self.problems.setAlternatingRowColors(True)
        self.problems.setColumnCount(3)
        self.problems.setUniformRowHeights(True)
        self.problems.setMinimumHeight(40)
        self.problems.itemClicked.connect(self._problem_clicked)
        self.problems.itemActivated.connect(self._problem_clicked)
        self.problems_title = QLabel()
        self.problems_title.setObjectName("problemsTitle")
        pbox = QWidget()
        pl = QVBoxLayout(pbox)
        pl.setContentsMargins(0, 0, 0, 0)
        pl.setSpacing(2)
        pl.addWidget(self.problems_title)
        pl.addWidget(self.problems, 1)

        self.panel = RunPanel(self.ctx.controller)
        self.panel.action_pressed.connect(self._action_pressed)
        self.panel.action_released.connect(self._action_released)

        self.split_h = QSplitter(Qt.Orientation.Horizontal)
        self.split_h.addWidget(self.files)
        self.split_h.addWidget(center)
        self.split_h.setStretchFactor(1, 1)
        self.split_h.setSizes([200, 600])
        self.split_v = QSplitter(Qt.Orientation.Vertical)
        self.split_v.addWidget(self.split_h)
        self.split_v.addWidget(pbox)
        self.split_v.addWidget(self.panel)
        self.split_v.setStretchFactor(0, 1)
        self.split_v.setSizes([500, 96, 190])
        for s in (self.split_h, self.split_v):
            s.setChildrenCollapsible(False)
            s.splitterMoved.connect(lambda *_: self._save_splitters())
        outer.addWidget(self.split_v, 1)

        QShortcut(QKeySequence.StandardKey.Find, self, self.show_find,
                  context=Qt.ShortcutContext.WidgetWithChildrenShortcut)
        QShortcut(QKeySequence.StandardKey.Save, self, self.save_current,
                  context=Qt.ShortcutContext.WidgetWithChildrenShortcut)
        QShortcut(QKeySequence(Qt.Key.Key_F7), self, lambda: self.compile_current(True),
                  context=Qt.ShortcutContext.WidgetWithChildrenShortcut)
        self._update_empty()

    def title(self) -> str:
        return self.tr("Program")

    def retranslate(self) -> None:
        names = {"new": self.tr("New"), "open": self.tr("Open…"), "save": self.tr("Save"),
                 "save_as": self.tr("Save as…"), "rename": self.tr("Rename…"),
                 "close": self.tr("Close"), "delete": self.tr("Delete…"),
                 "undo": self.tr("Undo"), "redo": self.tr("Redo"), "find": self.tr("Find")}
        tips = {"new": self.tr("A new program in the programs folder"),
                "open": self.tr("Open a program of the programs folder"),
                "save": self.tr("Save (Ctrl+S): atomic, refused when the file changed on "
                                "disk"),
                "save_as": self.tr("Save under another name in the programs folder"),
                "rename": self.tr("Rename the program file"),
                "close": self.tr("Close the tab (asks when there are unsaved changes)"),
                "delete": self.tr("Delete the program file (asks first)"),
                "undo": self.tr("Undo (Ctrl+Z)"), "redo": self.tr("Redo (Ctrl+Shift+Z)"),
                "find": self.tr("Find in the program (Ctrl+F)")}
        for k, b in self.file_buttons.items():
            b.setText(names[k])
            b.setToolTip(tips[k])
        self.problems.setHeaderLabels([self.tr("Severity"), self.tr("Line:col"),
                                       self.tr("Message")])
        self.empty.setText(self.tr("No program open.\nDouble-click a program in the list, "
                                   "or press New or Open…"))
        for tab in self.tab_list():
            tab.bar.reload.setText(self.tr("Reload"))
            tab.bar.keep.setText(self.tr("Keep mine"))
        self.files.retranslate()
        self.find_bar.retranslate()
        self.panel.retranslate()
        self._show_problems()
        self.refresh_controls()

    def _update_empty(self) -> None:
        has = self.tabs.count() > 0
        self.tabs.setVisible(has)
        self.empty.setVisible(not has)

    # ---- splitters ---------------------------------------------------------------------
    def _save_splitters(self) -> None:
        self.ctx.settings.setValue(SETTINGS_KEY, json.dumps(
            {"h": self.split_h.sizes(), "v": self.split_v.sizes()}))

    def _restore_splitters(self) -> None:
        raw = self.ctx.settings.value(SETTINGS_KEY, "")
        try:
            sizes = json.loads(str(raw)) if raw else {}
        except ValueError:
            return
        if not isinstance(sizes, dict):
            return
        for key, split in (("h", self.split_h), ("v", self.split_v)):
            v = sizes.get(key)
            if (isinstance(v, list) and len(v) == split.count()
                    and all(isinstance(x, int) and x >= 0 for x in v)):
                split.setSizes(v)

    def _restore_open(self) -> None:
        raw = self.ctx.settings.value(OPEN_KEY, None)
        if raw is None:
            names = [FIRST_PROGRAM] if self.ctx.store.exists(FIRST_PROGRAM) else []
        else:
            try:
                names = [n for n in json.loads(str(raw)) if isinstance(n, str)]
            except (ValueError, TypeError):
                names = []
        for name in names:
            if _safe_name(self.ctx.store, name) and self.ctx.store.exists(name):
                try:
                    opened = self.ctx.store.open(name)
                except ProgramFileError:
                    continue
                self._add_tab(ProgramDocument.from_opened(self.ctx.store, opened, self))
        if self.tabs.count():
            self.tabs.setCurrentIndex(0)

    def _save_open(self) -> None:
        self.ctx.settings.setValue(OPEN_KEY, json.dumps([t.doc.name for t in self.tab_list()]))

    # ---- dialogs (tests replace these) ------------------------------------------------------
    def ask_name(self, title: str, label: str, text: str = "") -> str | None:
        """A program name from the operator, or None (cancelled)."""
        name, ok = QInputDialog.getText(self, title, label, QLineEdit.EchoMode.Normal, text)
        return name if ok else None

    def ask_open(self, names: list[str]) -> str | None:
        """Which program to open, or None."""
        if not names:
            self.show_message(self.tr("The programs folder {0} holds no program.").format(
                self.ctx.store.folder))
            return None
        name, ok = QInputDialog.getItem(self, self.tr("Open program"),
                                        self.tr("Program:"), names, 0, False)
        return name if ok else None

    def confirm(self, title: str, text: str) -> bool:
        answer = QMessageBox.question(self, title, text,
                                      QMessageBox.StandardButton.Yes
                                      | QMessageBox.StandardButton.No,
                                      QMessageBox.StandardButton.No)
        return answer == QMessageBox.StandardButton.Yes

    def ask_unsaved(self, name: str) -> str:
        """"save", "discard" or "cancel" for a program with unsaved changes."""
        box = QMessageBox(QMessageBox.Icon.Warning, self.tr("Unsaved changes"),
                          self.tr("{0} has unsaved changes. Save them?").format(name),
                          QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard
                          | QMessageBox.StandardButton.Cancel, self)
        box.setDefaultButton(QMessageBox.StandardButton.Save)
        answer = box.exec()
        return {QMessageBox.StandardButton.Save: "save",
                QMessageBox.StandardButton.Discard: "discard"}.get(
            QMessageBox.StandardButton(answer), "cancel")

    def show_message(self, text: str, error: bool = True) -> None:
        """Tell the operator (a refusal from the store, ...); also the status message."""
        self._say(text)
        if error:
            QMessageBox.warning(self, self.tr("Program"), text)

    def _say(self, text: str) -> None:
        self.last_message = text
        self.panel.message.setText(reason_text(text))

    # ---- tabs ------------------------------------------------------------------------
    def current_tab(self) -> _Tab | None:
        w = self.tabs.currentWidget()
        return w if isinstance(w, _Tab) else None

    @property
    def current_document(self) -> ProgramDocument | None:
        t = self.current_tab()
        return t.doc if t is not None else None

    def tab_list(self) -> list[_Tab]:
        out = []
        for i in range(self.tabs.count()):
            w = self.tabs.widget(i)
            if isinstance(w, _Tab):
                out.append(w)
        return out

    def _tab_of(self, name: str) -> _Tab | None:
        return next((t for t in self.tab_list() if t.doc.name == name), None)

    def _add_tab(self, doc: ProgramDocument) -> _Tab:
        tab = _Tab(doc)
        doc.setParent(self)
        tab.editor.textChanged.connect(lambda t=tab: self._edited(t))
        tab.editor.cursorPositionChanged.connect(lambda t=tab: self._cursor_moved(t))
        tab.editor.breakpoints_changed.connect(lambda t=tab: self._breakpoints_changed(t))
        doc.qdoc.modificationChanged.connect(lambda _m, t=tab: self._retitle(t))
        doc.renamed.connect(lambda _n, t=tab: self._retitle(t))
        doc.lock_changed.connect(lambda reason, t=tab: self._locked(t, reason))
        doc.qdoc.undoAvailable.connect(lambda _a: self._update_undo())
        doc.qdoc.redoAvailable.connect(lambda _a: self._update_undo())
        tab.bar.reload.clicked.connect(lambda _=False, t=tab: self.reload_tab(t))
        tab.bar.keep.clicked.connect(lambda _=False, t=tab: self.keep_mine(t))
        tab.bar.reload.setText(self.tr("Reload"))
        tab.bar.keep.setText(self.tr("Keep mine"))
        i = self.tabs.addTab(tab, doc.name)
        self._retitle(tab)
        self.tabs.setCurrentIndex(i)
        self._update_empty()
        self.files.set_open(t.doc.name for t in self.tab_list())
        self._save_open()
        self.compile_tab(tab)
        tab.editor.setFocus()
        return tab

    def _retitle(self, tab: _Tab) -> None:
        i = self.tabs.indexOf(tab)
        if i < 0:
            return
        mark = "*" if tab.doc.modified else ""
        run = "▶ " if self.runner.document is tab.doc and self.runner.active else ""
        self.tabs.setTabText(i, f"{run}{tab.doc.name}{mark}")
        self.tabs.setTabToolTip(i, str(self.ctx.store.path_of(tab.doc.name))
                                if _safe_name(self.ctx.store, tab.doc.name) else tab.doc.name)
        self.files.set_open(t.doc.name for t in self.tab_list())

    def _current_changed(self, _index: int) -> None:
        tab = self.current_tab()
        self.ctx.hub.program_document_changed.emit(tab.doc if tab else None)
        if tab is not None and self.find_bar.isVisible():
            self.find_bar.editor = tab.editor
        self._show_problems()
        self._last_preview_key = None
        self._emit_preview()
        self._update_empty()
        self.refresh_controls()

    def _editor_call(self, what: str) -> None:
        tab = self.current_tab()
        if tab is not None:
            getattr(tab.editor, what)()

    def show_find(self) -> None:
        tab = self.current_tab()
        if tab is not None:
            self.find_bar.open_on(tab.editor)

    # ---- file actions ---------------------------------------------------------------------
    def new_program(self) -> ProgramDocument | None:
        name = self.ask_name(self.tr("New program"), self.tr("Name of the new program:"),
                             self._free_name())
        if not name:
            return None
        try:
            opened = self.ctx.store.new(name, NEW_PROGRAM_TEXT)
        except ProgramFileError as exc:
            self.show_message(str(exc))
            return None
        self.files.refresh()
        return self._add_tab(ProgramDocument.from_opened(self.ctx.store, opened, self)).doc

    def _free_name(self) -> str:
        for i in range(1, 1000):
            name = f"program{i}.txt"
            if not self.ctx.store.exists(name):
                return name
        return "program.txt"

    def open_dialog(self) -> None:
        try:
            names = self.ctx.store.list()
        except ProgramFileError as exc:
            self.show_message(str(exc))
            return
        name = self.ask_open(names)
        if name:
            self.open_program(name)

    def open_program(self, name: str) -> ProgramDocument | None:
        """Open ``name`` in a tab (or show its tab). A tab of the same file with unsaved
        changes is asked about before it is read again."""
        try:
            fname = self.ctx.store.normalize(name)
        except ProgramFileError as exc:
            self.show_message(str(exc))
            return None
        tab = self._tab_of(fname)
        if tab is not None:
            self.tabs.setCurrentWidget(tab)
            if tab.disk_notice is DiskState.CHANGED:
                self.reload_tab(tab)
            return tab.doc
        try:
            opened = self.ctx.store.open(fname)
        except ProgramFileError as exc:
            self.show_message(str(exc))
            return None
        return self._add_tab(ProgramDocument.from_opened(self.ctx.store, opened, self)).doc

    def _save_tab(self, tab: _Tab) -> bool:
        why = tab.doc.save()
        if why and ("changed on disk" in why or "deleted on disk" in why
                    or "not UTF-8" in why):
            if self.confirm(self.tr("Overwrite?"),
                            self.tr("{0}\n\nOverwrite the file with the editor's text?")
                            .format(why)):
                why = tab.doc.save(force=True)
            else:
                return False
        if why:
            self.show_message(why)
            return False
        tab.bar.hide()
        tab.disk_notice = DiskState.SAME
        self._say(self.tr("Saved {0}").format(tab.doc.name))
        self.files.refresh()
        return True

    def save_current(self) -> bool:
        tab = self.current_tab()
        return self._save_tab(tab) if tab is not None else False

    def save_as_current(self) -> bool:
        tab = self.current_tab()
        if tab is None:
            return False
        name = self.ask_name(self.tr("Save as"), self.tr("Save the program as:"),
                             tab.doc.name)
        if not name:
            return False
        if _normalized(self.ctx.store, name) == tab.doc.name:
            return self._save_tab(tab)
        other = self._tab_of(_normalized(self.ctx.store, name))
        if other is not None and other is not tab:
            self.show_message(self.tr("{0} is open in another tab: close it first").format(
                other.doc.name))
            return False
        why = tab.doc.save_as(name)
        if why and "already exists" in why:
            if not self.confirm(self.tr("Replace?"),
                                self.tr("{0}\n\nReplace it?").format(why)):
                return False
            why = tab.doc.save_as(name, overwrite=True)
        if why:
            self.show_message(why)
            return False
        tab.bar.hide()
        tab.disk_notice = DiskState.SAME
        self._say(self.tr("Saved as {0}").format(tab.doc.name))
        self.files.refresh()
        self._retitle(tab)
        return True

    def rename_current(self) -> bool:
        tab = self.current_tab()
        if tab is None:
            return False
        if self.runner.document is tab.doc and self.runner.active:
            self.show_message(self.tr("{0} is running: stop it before renaming").format(
                tab.doc.name))
            return False
        name = self.ask_name(self.tr("Rename program"), self.tr("New name:"), tab.doc.name)
        if not name:
            return False
        why = tab.doc.rename(name)
        if why:
            self.show_message(why)
            return False
        self._save_open()
        self._say(self.tr("Renamed to {0}").format(tab.doc.name))
        self.files.refresh()
        self._retitle(tab)
        return True

    def _may_discard(self, tab: _Tab) -> bool:
        """Unsaved changes of ``tab`` saved, discarded or kept (False: cancelled)."""
        if not tab.doc.modified:
            return True
        answer = self.ask_unsaved(tab.doc.name)
        if answer == "save":
            return self._save_tab(tab)
        return answer == "discard"

    def close_tab(self, index: int) -> bool:
        w = self.tabs.widget(index)
        if not isinstance(w, _Tab):
            return False
        if self.runner.document is w.doc and self.runner.active:
            self.show_message(self.tr("{0} is running: stop it before closing it").format(
                w.doc.name))
            return False
        self.tabs.setCurrentWidget(w)
        if not self._may_discard(w):
            return False
        self._remove_tab(w)
        return True

    def _remove_tab(self, tab: _Tab) -> None:
        self.runner.forget(tab.doc)
        if tab in self._dirty:
            self._dirty.remove(tab)
        if self.find_bar.editor is tab.editor:
            self.find_bar.close_bar()
            self.find_bar.editor = None
        if _safe_name(self.ctx.store, tab.doc.name):
            self.ctx.store.close(tab.doc.name)
        tab.doc.cursor_provider = None
        self.tabs.removeTab(self.tabs.indexOf(tab))
        tab.deleteLater()
        tab.doc.deleteLater()
        self._save_open()
        self._update_empty()
        self.files.set_open(t.doc.name for t in self.tab_list())
        if self.tabs.count() == 0:
            self.ctx.hub.program_document_changed.emit(None)
            self._show_problems()
            self._emit_preview()

    def delete_program(self) -> bool:
        """Delete the program selected in the list (else the current tab's), after asking."""
        name = self.files.selected() if self.files.list.hasFocus() else ""
        tab = self.current_tab()
        if not name:
            name = tab.doc.name if tab is not None else self.files.selected()
        if not name:
            return False
        open_tab = self._tab_of(name)
        if open_tab is not None and self.runner.document is open_tab.doc and self.runner.active:
            self.show_message(self.tr("{0} is running: stop it before deleting it").format(
                name))
            return False
        text = self.tr("Delete {0} from the programs folder? This cannot be undone.").format(
            name)
        if open_tab is not None and open_tab.doc.modified:
            text += " " + self.tr("Its unsaved changes in the editor are lost too.")
        if not self.confirm(self.tr("Delete program"), text):
            return False
        try:
            self.ctx.store.delete(name)
        except ProgramFileError as exc:
            self.show_message(str(exc))
            return False
        if open_tab is not None:
            self._remove_tab(open_tab)
        self._say(self.tr("Deleted {0}").format(name))
        self.files.refresh()
        return True

    def may_close(self) -> bool:
        """Before the window closes: every unsaved program saved or discarded (asked)."""
        for tab in self.tab_list():
            if tab.doc.modified:
                self.tabs.setCurrentWidget(tab)
                if not self._may_discard(tab):
                    return False
        return True

    def shutdown(self) -> None:
        self.recovery.clean_exit()
        self._disk_timer.stop()
        self._compile_timer.stop()
        if self.runner.executor is not None and self.runner.active:
            self.runner.act("stop")

    def release_holds(self) -> None:
        super().release_holds()
        self._pending = None

    # ---- changed on disk ------------------------------------------------------------------
    def check_disk(self) -> None:
        """Compare every open file with the version its tab knows; offer to reload."""
        for tab in self.tab_list():
            state = tab.doc.disk_state()
            if state is DiskState.UNKNOWN or state is tab.disk_notice:
                continue
            tab.disk_notice = state
            if state is DiskState.SAME:
                tab.bar.hide()
                continue
            if state is DiskState.CHANGED:
                text = self.tr("{0} was changed on disk by another program.").format(
                    tab.doc.name)
                text += " " + (self.tr("Reload it? Your unsaved changes would be lost "
                                       "(undo brings them back).") if tab.doc.modified
                               else self.tr("Reload it?"))
                tab.bar.reload.setVisible(True)
            else:
                text = self.tr("{0} was deleted on disk. Save to write it again.").format(
                    tab.doc.name)
                tab.bar.reload.setVisible(False)
            tab.bar.text.setText(text)
            tab.bar.show()

    def reload_tab(self, tab: _Tab) -> None:
        if tab.doc.lock_reason:
            self.show_message(tab.doc.lock_reason)
            return
        if tab.doc.modified and not self.confirm(
                self.tr("Reload program"),
                self.tr("Discard the unsaved changes of {0} and reload it from disk?").format(
                    tab.doc.name)):
            return
        why = tab.doc.reload()
        if why:
            self.show_message(why)
            return
        tab.disk_notice = DiskState.SAME
        tab.bar.hide()
        self._say(self.tr("Reloaded {0}").format(tab.doc.name))

    def keep_mine(self, tab: _Tab) -> None:
        tab.doc.accept_disk_version()
        tab.bar.hide()
        self._say(self.tr("{0}: the editor's text is kept; Save overwrites the file").format(
            tab.doc.name))

    # ---- editing -------------------------------------------------------------------------
    def insert_text(self, text: str) -> None:
        """Lines from the Teach page, at the current editor's cursor."""
        doc = self.current_document
        if doc is None:
            self.show_message(self.tr("Open a program first: there is no program to add the "
                                      "lines to"), error=False)
            return
        why = doc.insert_at_cursor(text)
        if why:
            self.show_message(why, error=False)

    def _locked(self, tab: _Tab, reason: str) -> None:
        tab.editor.setReadOnly(bool(reason))
        tab.editor.setToolTip(reason_text(reason) if reason else "")

    def _edited(self, tab: _Tab) -> None:
        if tab not in self._dirty:
            self._dirty.append(tab)
        self._compile_timer.start()
        self._schedule_controls()

    def _cursor_moved(self, tab: _Tab) -> None:
        if tab is self.current_tab():
            self._emit_preview()
            self._schedule_controls()

    def _breakpoints_changed(self, tab: _Tab) -> None:
        if self.runner.document is tab.doc:
            self.runner.set_breakpoints(tab.editor.breakpoints())

    # ---- compiling ----------------------------------------------------------------------
    def _tools(self) -> dict[str, Any]:
        """The cell's tool table: the live one from the controller, else the cell folder's."""
        tools: dict[str, Any] = dict(self.ctx.plan.tools)
        for kind, name, pose in self.ctx.controller.status.frame_poses:
            if kind == "tool":
                tools[name] = tuple(pose)
        return tools

    def _compile_dirty(self) -> None:
        dirty, self._dirty = self._dirty, []
        for tab in dirty:
            if tab in self.tab_list():
                self.compile_tab(tab)

    def _recompile_all(self) -> None:
        for tab in self.tab_list():
            tab.source, tab.revision = None, -1
            self.compile_tab(tab)

    def compile_current(self, explicit: bool = False) -> None:
        tab = self.current_tab()
        if tab is not None:
            self._compile_timer.stop()
            self._compile_dirty()
            self.compile_tab(tab, explicit=explicit)

    def compile_tab(self, tab: _Tab, explicit: bool = False) -> None:
        """Compile ``tab``'s text in the background; the result is shown if the text is
        still the same when it arrives."""
        if tab.compiling:
            tab.again = True
            tab.explicit = explicit or tab.explicit
            return
        if tab.current and not explicit:
            return
        source = tab.doc.text()
        revision = tab.doc.qdoc.revision()
        name = tab.doc.name
        robot, tools = self.ctx.robot, self._tools()
        start = tuple(self.ctx.controller.status.cmd_joints_deg)
        tab.compiling = True
        tab.again = False

        def work() -> tuple[CompileResult, np.ndarray | None]:
            res = compile_program(source, name, robot=robot, tools=tools)
            path = None
            if res.ok and res.program is not None:
                try:
                    path = program_path(res.program, robot, start_joints=start, tools=tools)
                except Exception:   # a preview must never hide a good compile
                    path = None
            return res, path

        def done(out: tuple[CompileResult, np.ndarray | None]) -> None:
            self._compiled(tab, source, revision, out[0], out[1], explicit)

        def failed(exc: BaseException) -> None:
            tab.compiling = False
            self._say(self.tr("The compiler failed: {0}").format(exc))

        self.ctx.controller.run_in_background(work, done, failed)

    def _compiled(self, tab: _Tab, source: str, revision: int, res: CompileResult,
                  path: np.ndarray | None, explicit: bool) -> None:
        tab.compiling = False
        if tab not in self.tab_list():
            return
        same = tab.doc.qdoc.revision() == revision
        if same:
            tab.result, tab.source, tab.path, tab.revision = res, source, path, revision
            tab.editor.set_diagnostics(res.diagnostics)
            prog = res.program
            tab.editor.set_statement_lines({s.line for s in prog.steps} if prog else None)
            if tab is self.current_tab():
                self._show_problems()
                self._last_preview_key = None
                self._emit_preview()
                if explicit:
                    self._say(self._summary(res))
        if tab.again or not same:
            again_explicit, tab.explicit = tab.explicit, False
            self.compile_tab(tab, explicit=again_explicit)
        self._try_pending()
        self._schedule_controls()

    def _summary(self, res: CompileResult) -> str:
        n = count_by_severity(res.diagnostics)
        if res.ok:
            return self.tr("Compiled: no errors, {0} warning(s), {1} note(s)").format(
                n[Severity.WARNING], n[Severity.NOTE])
        return self.tr("Compile failed: {0} error(s), {1} warning(s)").format(
            n[Severity.ERROR], n[Severity.WARNING])

    def _show_problems(self) -> None:
        self.problems.clear()
        tab = self.current_tab()
        res = tab.result if tab is not None else None
        if res is None:
            self.problems_title.setText(self.tr("Problems"))
            return
        n = count_by_severity(res.diagnostics)
        stale = "" if tab is not None and tab.current else self.tr(" (compiling…)")
        self.problems_title.setText(self.tr("Problems: {0} error(s), {1} warning(s), {2} "
                                            "note(s)").format(n[Severity.ERROR],
                                                              n[Severity.WARNING],
                                                              n[Severity.NOTE]) + stale)
        names = {Severity.ERROR: self.tr("error"), Severity.WARNING: self.tr("warning"),
                 Severity.NOTE: self.tr("note")}
        colors = {Severity.ERROR: "#c62828", Severity.WARNING: "#9a6700",
                  Severity.NOTE: "#1e5fb0"}
        items = []
        for d in res.diagnostics:
            it = QTreeWidgetItem([names[d.severity], f"{d.line}:{d.col}", d.message])
            it.setData(0, Qt.ItemDataRole.UserRole, d)
            it.setForeground(0, _brush(colors[d.severity]))
            it.setToolTip(2, d.message)
            items.append(it)
        self.problems.addTopLevelItems(items)
        self.problems.resizeColumnToContents(0)
        self.problems.resizeColumnToContents(1)

    def _problem_clicked(self, item: QTreeWidgetItem, _col: int = 0) -> None:
        d = item.data(0, Qt.ItemDataRole.UserRole)
        tab = self.current_tab()
        if isinstance(d, Diagnostic) and tab is not None:
            tab.editor.go_to(d.line, d.col)

    # ---- preview -------------------------------------------------------------------------
    def _emit_preview(self) -> None:
        tab = self.current_tab()
        if tab is None or tab.result is None or tab.result.program is None or not tab.current:
            key: tuple[Any, ...] = ("none",)
            path = None
        else:
            prog = tab.result.program
            line = tab.editor.cursor_line()
            i = motion_step_at_line(prog, line)
            key = (id(prog), i)
            if key == self._last_preview_key:
                return
            if i is not None:
                start = tuple(self.ctx.controller.status.cmd_joints_deg)
                path = step_path(prog, i, self.ctx.robot, start_joints=start,
                                 tools=self._tools())
            else:
                path = tab.path
        if key == self._last_preview_key:
            return
        self._last_preview_key = key
        self.ctx.hub.preview_path.emit(path)

    # ---- running -------------------------------------------------------------------------
    def _action_pressed(self, action: str, button: QWidget) -> None:
        if action == "compile":
            self.compile_current(explicit=True)
            return
        if action in ("pause", "stop", "reset"):
            v = self.runner.act(action) if self.runner.executor is not None else Verdict(
                False, "no program is running")
            if not v:
                self._say(v.reason)
            if action == "stop" and self.runner.executor is None:
                self.ctx.controller.stop()
            self.refresh_controls()
            return
        tab = self.current_tab()
        if tab is None:
            return
        manual = self.ctx.controller.status.mode is c.OperatingMode.MANUAL
        if manual:
            self.ctx.controller.press_hold(button)
        if not tab.current:
            self.compile_current()
        line = tab.editor.cursor_line()
        self._pending = _Pending(action, button, tab, line, time.monotonic() + LEASE_WAIT_S)
        self._try_pending()

    def _action_released(self, _action: str, button: QWidget) -> None:
        if self._pending is not None and self._pending.button is button:
            self._pending = None
        self.ctx.controller.release_hold(button)
        self._schedule_controls()

    def _try_pending(self) -> None:
        p = self._pending
        if p is None:
            return
        st = self.ctx.controller.status
        manual = st.mode is c.OperatingMode.MANUAL
        if manual:
            if not (isinstance(p.button, HoldButton) and p.button.holding):
                self._pending = None
                return
            if not st.lease_alive:
                if time.monotonic() > p.deadline:
                    self._pending = None
                    self.ctx.controller.release_hold(p.button)
                    self._say(self.tr("MANUAL: the hold-to-run lease did not come: press "
                                      "again"))
                    return
                self._controls_timer.start()  # look again soon
                return
        if p.tab not in self.tab_list():
            self._pending = None
            return
        if not p.tab.current or p.tab.result is None:
            return   # waits for the compile
        self._pending = None
        v = self.runner.prepare(p.tab.doc, p.tab.result, p.tab.source or "")
        if v:
            self.runner.set_breakpoints(p.tab.editor.breakpoints())
            action = p.action
            if action == "run" and self.runner.state is RunState.PAUSED:
                action = "resume"
            v = self.runner.act(action, p.line)
        if not v:
            self._say(v.reason)
        self.refresh_controls()

    def _exec_status(self, st: ExecutorStatus | None) -> None:
        doc = self.runner.document
        tab = self.tabs_by_doc_get(doc)
        if st is not None and tab is not None:
            if st.state in (RunState.RUNNING, RunState.STEPPING, RunState.PAUSED):
                tab.editor.set_running_line(st.line, paused=st.state is RunState.PAUSED)
            elif st.state in (RunState.STOPPED, RunState.ERROR):
                tab.editor.set_running_line(st.line, paused=True, follow=False)
            else:
                tab.editor.set_running_line(0)
            lock = ""
            if st.state in ACTIVE_STATES:
                lock = self.tr("{0} is {1}: stop it to edit").format(
                    tab.doc.name, st.state.value.lower())
            tab.doc.set_lock(lock)
            self._retitle(tab)
        self.panel.show_state(st, doc.name if doc is not None else "")
        if (st is not None and st.state is RunState.PAUSED
                and "hold-to-run released" in st.message
                and any(b.holding for b in self.panel.holds.values())):
            # Paused by the worker while the button is still pressed: the GUI thread
            # did not renew the lease in time. Motion waits for a new press, by design.
            self._say(self.tr("The hold-to-run lease lapsed while the button was held (the "
                              "HMI did not answer in time): release it and press again to "
                              "continue"))
        self._show_statement(st)
        self.ctx.hub.executor_status.emit(st)
        self.refresh_controls()

    def tabs_by_doc_get(self, doc: ProgramDocument | None) -> _Tab | None:
        return next((t for t in self.tab_list() if t.doc is doc), None) if doc else None

    def _show_statement(self, st: ExecutorStatus | None) -> None:
        prog = self.runner.program
        if st is None or prog is None or not st.line:
            self.panel.line.setText("—")
            self.panel.statement.setText("")
            return
        self.panel.line.setText(self.tr("{0} (statement {1} of {2}, {3} executed)").format(
            st.line, st.step + 1, st.steps_total, st.executed))
        tab = self.tabs_by_doc_get(self.runner.document)
        text = ""
        if tab is not None:
            block = tab.doc.qdoc.findBlockByNumber(st.line - 1)
            text = block.text().strip() if block.isValid() else ""
        if not text and 0 <= st.step < len(prog.steps):
            text = _step_text(prog.steps[st.step])
        self.panel.statement.setText(text[:90] + ("…" if len(text) > 90 else ""))
        self.panel.statement.setToolTip(text)

    def _robot_status(self, s: Status) -> None:
        self._schedule_controls()
        if self._pending is not None and s.lease_alive:
            self._try_pending()

    def _schedule_controls(self) -> None:
        if not self._controls_timer.isActive():
            self._controls_timer.start()

    def refresh_controls(self) -> None:
        """Enable the controls from the verdicts (a held button is left as it is)."""
        if self._pending is not None:
            self._try_pending()
        ctl = self.ctx.controller
        s = ctl.status
        manual = s.mode is c.OperatingMode.MANUAL
        self.panel.set_manual(manual)
        self.panel.show_robot(s)
        tab = self.current_tab()
        runner = self.runner
        hold_tip = self.tr(" (hold to run; release pauses)") if manual else ""
        tips = {"run": self.tr("Run the program") + hold_tip,
                "step": self.tr("Execute one statement, then pause") + hold_tip,
                "resume": self.tr("Continue the paused program") + hold_tip,
                "run_from": self.tr("Run from the statement at the cursor") + hold_tip}
        line = tab.editor.cursor_line() if tab is not None else 0
        for action, button in self.panel.holds.items():
            if button.holding:
                continue
            show_verdict(button, self._run_verdict(action, tab, line), tips[action])
        has_ex = runner.executor is not None
        show_verdict(self.panel.pause, runner.verdict("pause") if has_ex else Verdict(
            False, "no program is running"), self.tr("Pause on the path"))
        stop_v = runner.verdict("stop") if has_ex else Verdict(False, "no program is running")
        show_verdict(self.panel.stop, stop_v,
                     self.tr("Stop the program (controlled stop on the path)"))
        show_verdict(self.panel.reset, runner.verdict("reset") if has_ex else Verdict(
            False, "no program is loaded"), self.tr("Back to the first statement"))
        show_verdict(self.panel.compile, Verdict(tab is not None, "open a program first"),
                     self.tr("Compile the program (F7)"))
        for key in ("save", "save_as", "rename", "close", "undo", "redo", "find"):
            self.file_buttons[key].setEnabled(tab is not None)
        self._update_undo()
        st = runner.last
        if st is not None and runner.executor is not None and st.state in ACTIVE_STATES:
            prog_line = st.line
            if s.active_tag == prog_line and s.active_command:
                self.panel.progress.setValue(int(1000 * max(0.0, min(1.0, s.progress))))
                self.panel.progress.setFormat(self.tr("line {0}: %p %").format(prog_line))
            else:
                self.panel.progress.setValue(int(1000 * st.progress))
                self.panel.progress.setFormat(self.tr("line {0}: %p %").format(prog_line))
        else:
            self.panel.progress.setValue(0)
            self.panel.progress.setFormat("")

    def _update_undo(self) -> None:
        tab = self.current_tab()
        doc = tab.doc if tab is not None else None
        editable = doc is not None and not doc.lock_reason
        self.file_buttons["undo"].setEnabled(editable and doc.qdoc.isUndoAvailable())
        self.file_buttons["redo"].setEnabled(editable and doc.qdoc.isRedoAvailable())

    def _run_verdict(self, action: str, tab: _Tab | None, line: int) -> Verdict:
        if tab is None:
            return Verdict(False, "open a program first")
        busy = self.runner.busy_elsewhere(tab.doc)
        if busy:
            return Verdict(False, busy)
        if tab.current and tab.result is not None and not tab.result.ok:
            e = tab.result.errors[0]
            return Verdict(False, f"the program has errors: fix them first (line {e.line}: "
                                  f"{e.message})")
        runner = self.runner
        if (runner.document is tab.doc and runner.executor is not None
                and tab.current and runner.source is tab.source):
            return runner.verdict(action, line, for_button=True)
        # No executor for this text yet: the press compiles (if needed) and makes one.
        if action == "resume":
            return Verdict(False, "the program is not paused")
        v = self.ctx.controller.verdict(guards.can_move)
        if not v:
            return v
        if action == "run_from" and tab.current and tab.result is not None:
            prog = tab.result.program
            if prog is not None and line not in {s.line for s in prog.steps}:
                return Verdict(False, f"line {line} holds no statement: put the cursor on "
                                      "a MoveJ, MoveL, MoveC, Wait, SetDO, WaitDI or Jump")
        return guards.OK


def _safe_name(store: Any, name: str) -> bool:
    try:
        store.normalize(name)
    except ProgramFileError:
        return False
    return True


def _normalized(store: Any, name: str) -> str:
    try:
        return str(store.normalize(name))
    except ProgramFileError:
        return name


def _brush(color: str) -> Any:
    from PySide6.QtGui import QBrush, QColor

    return QBrush(QColor(color))


def _step_text(step: Any) -> str:
    if isinstance(step, MoveJ):
        return f"MoveJ {step.target}, {step.speed_pct:g}"
    if isinstance(step, MoveL):
        return f"MoveL [{step.start_name}, {step.end_name}], {step.speed_mm_s:g}"
    if isinstance(step, MoveC):
        return f"MoveC [{step.start_name}, {step.via_name}, {step.end_name}]"
    if isinstance(step, Wait):
        return f"Wait {step.seconds:g}"
    if isinstance(step, Jump):
        return f"Jump {step.label}"
    if isinstance(step, SetDO):
        return f"SetDO {step.output}, {'on' if step.on else 'off'}"
    if isinstance(step, WaitDI):
        timeout = "" if step.timeout_s is None else f", {step.timeout_s:g}"
        return f"WaitDI {step.input}, {'on' if step.on else 'off'}{timeout}"
    return type(step).__name__
