"""The Settings page: language, jog keys, programs folder, bus, and what the cell runs on.

Owns the settings an operator changes in the HMI (``ctx.settings`` keys
``language``, ``jog/keys``, ``programs_dir``; each change announced with
``ctx.hub.settings_changed``) and the read-only facts beside them (robot file,
model, cycle period, cell folder, the bus). The language applies at once (the
translator is swapped; the window retranslates every page on the LanguageChange
event). The jog keys are one key per jog action, no defaults, no key twice; the
jog pages read them (:func:`load_jog_keys`). The programs folder is validated
and used from the next start: the open programs belong to the folder they came
from, so the store is never swapped under them. Every dialog goes through a
small method a test replaces (:meth:`SettingsPage.choose_folder`).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from PySide6.QtCore import QAbstractItemModel, QModelIndex, QPersistentModelIndex, Qt, Signal
from PySide6.QtGui import QKeyEvent, QKeySequence
from PySide6.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QFileDialog,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QPushButton,
    QSizePolicy,
    QStyledItemDelegate,
    QStyleOptionViewItem,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from er50hmi.hmi import i18n
from er50hmi.hmi.backupbox import BackupBox
from er50hmi.hmi.cellbus import BusBox, MasteringBox
from er50hmi.hmi.context import AppContext
from er50hmi.hmi.pages.base import Page

JOG_KEYS_SETTING = "jog/keys"
LANGUAGE_SETTING = "language"
PROGRAMS_DIR_SETTING = "programs_dir"

JOINT_ACTIONS = tuple(f"J{i}{s}" for i in range(1, 7) for s in "-+")
CARTESIAN_ACTIONS = tuple(f"{a}{s}" for a in ("X", "Y", "Z", "Rx", "Ry", "Rz") for s in "-+")
JOG_ACTIONS = JOINT_ACTIONS + CARTESIAN_ACTIONS

_MODIFIER_KEYS = {Qt.Key.Key_Shift, Qt.Key.Key_Control, Qt.Key.Key_Alt, Qt.Key.Key_Meta,
                  Qt.Key.Key_AltGr, Qt.Key.Key_CapsLock, Qt.Key.Key_NumLock,
                  Qt.Key.Key_unknown}
_CLEAR_KEYS = {Qt.Key.Key_Delete, Qt.Key.Key_Backspace}


def key_text(key: int) -> str:
    """The stored name of a key ("Q", "Left", "F3", "1"): QKeySequence's portable text."""
    return QKeySequence(key).toString(QKeySequence.SequenceFormat.PortableText)


def key_from_text(text: str) -> int:
    """The Qt key of a stored name (0 when it names none)."""
    seq = QKeySequence.fromString(text, QKeySequence.SequenceFormat.PortableText)
    if seq.isEmpty():
        return 0
    return int(seq[0].key().value)


def load_jog_keys(settings: object) -> dict[str, str]:
    """The jog key bindings of ``ctx.settings`` (action -> key name); bad entries dropped."""
    raw = settings.value(JOG_KEYS_SETTING, "")  # type: ignore[attr-defined]
    try:
        data = json.loads(str(raw or "{}"))
    except ValueError:
        return {}
    if not isinstance(data, dict):
        return {}
    return {a: k for a, k in data.items()
            if a in JOG_ACTIONS and isinstance(k, str) and k and key_from_text(k)}


def folder_problem(path: str) -> str:
    """'' when ``path`` can be the programs folder (exists, is a folder, writable), else why
    not (English: the caller translates the sentence it shows)."""
    if not path.strip():
        return "empty"
    p = Path(path)
    if not p.exists():
        return "missing"
    if not p.is_dir():
        return "not_folder"
    try:
        fd, name = tempfile.mkstemp(prefix=".er50hmi-write-test-", dir=p)
    except OSError:
        return "not_writable"
    os.close(fd)
    os.unlink(name)
    return ""


class KeyCaptureEdit(QLineEdit):
    """The key editor: the next key pressed is the binding (Delete / Backspace clear it,
    Escape cancels); modifiers alone are not keys."""

    captured = Signal()

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setReadOnly(True)
        self.key_name: str | None = None      # None: nothing pressed yet
        self.setPlaceholderText(self.tr("Press a key…"))

    def keyPressEvent(self, e: QKeyEvent) -> None:
        key = e.key()
        if e.isAutoRepeat() or key in _MODIFIER_KEYS:
            return
        self.key_name = "" if key in _CLEAR_KEYS else key_text(key)
        self.setText(self.key_name)
        self.captured.emit()

    def keyReleaseEvent(self, e: QKeyEvent) -> None:
        e.accept()


class _KeyDelegate(QStyledItemDelegate):
    def __init__(self, page: SettingsPage) -> None:
        super().__init__(page)
        self.page = page

    def createEditor(self, parent: QWidget, option: QStyleOptionViewItem,
                     index: QModelIndex | QPersistentModelIndex) -> QWidget:
        ed = KeyCaptureEdit(parent)
        self.page.editing_key(JOG_ACTIONS[index.row()])

        def done() -> None:
            self.commitData.emit(ed)
            self.closeEditor.emit(ed, QStyledItemDelegate.EndEditHint.NoHint)

        ed.captured.connect(done)
        return ed

    def setEditorData(self, editor: QWidget, index: QModelIndex | QPersistentModelIndex
                      ) -> None:
        pass    # empty: the editor waits for a key

    def setModelData(self, editor: QWidget, model: QAbstractItemModel,
                     index: QModelIndex | QPersistentModelIndex) -> None:
        assert isinstance(editor, KeyCaptureEdit)
        if editor.key_name is None:
            return
        action = JOG_ACTIONS[index.row()]
        self.page.assign_key(action, editor.key_name)


class SettingsPage(Page):
    key = "settings"

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(ctx, parent)
        st = self.ctx.settings
        self.jog_keys: dict[str, str] = load_jog_keys(st)

        outer = QHBoxLayout(self)
        outer.setContentsMargins(10, 10, 10, 10)
        outer.setSpacing(10)
        left = QVBoxLayout()
        left.setSpacing(8)
        outer.addLayout(left, 1)

        # ---- language
        self.language_box = QGroupBox()
        lay = QFormLayout(self.language_box)
        self.language = QComboBox()
        self.language.setObjectName("languageSelector")
        for code, name in i18n.LANGUAGES.items():
            self.language.addItem(name, code)
        self.language.setCurrentIndex(max(0, self.language.findData(self.ctx.lang)))
        self.language.activated.connect(self._language_chosen)
        self.language_label = QLabel()
        lay.addRow(self.language_label, self.language)

        # ---- programs folder
        self.programs_box = QGroupBox()
        pl = QVBoxLayout(self.programs_box)
        row = QHBoxLayout()
        self.programs_edit = QLineEdit()
        self.programs_edit.setObjectName("programsFolder")
        self.programs_edit.setReadOnly(True)
        self.programs_choose = QPushButton()
        self.programs_choose.clicked.connect(self._choose_clicked)
        self.programs_default = QPushButton()
        self.programs_default.clicked.connect(self.use_default_programs_dir)
        row.addWidget(self.programs_edit, 1)
        row.addWidget(self.programs_choose)
        row.addWidget(self.programs_default)
        pl.addLayout(row)
        self.programs_note = QLabel()
        self.programs_note.setWordWrap(True)
        self.programs_note.setObjectName("programsNote")
        pl.addWidget(self.programs_note)

        # ---- bus (and, on an EtherCAT cell, mastering)
        self.bus_box = BusBox(ctx)
        self.bus = self.bus_box.bus
        self.bus_note = self.bus_box.note
        self.mastering_box: MasteringBox | None = (
            MasteringBox(ctx) if getattr(ctx.plan, "bus_config", None) is not None else None)

        # ---- what the cell runs on
        self.cell_box = QGroupBox()
        self.cell_form = QFormLayout(self.cell_box)
        self.cell_form.setRowWrapPolicy(QFormLayout.RowWrapPolicy.WrapLongRows)
        self._cell_labels: list[QLabel] = []
        self.cell_values: dict[str, QLabel] = {}
        for name, value in self._cell_facts():
            label = QLabel()
            val = QLabel(value)
            val.setObjectName(f"cell-{name}")
            val.setWordWrap(True)
            val.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
            val.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
            self._cell_labels.append(label)
            self.cell_values[name] = val
            self.cell_form.addRow(label, val)

        self.backup_box = BackupBox(ctx)
        for box in (self.language_box, self.programs_box, self.bus_box, self.mastering_box,
                    self.cell_box, self.backup_box):
            if box is not None:
                left.addWidget(box)
        left.addStretch(1)

        # ---- jog keys
        self.keys_box = QGroupBox()
        kl = QVBoxLayout(self.keys_box)
        self.keys_help = QLabel()
        self.keys_help.setWordWrap(True)
        kl.addWidget(self.keys_help)
        self.keys_table = QTableWidget(len(JOG_ACTIONS), 3)
        self.keys_table.setObjectName("jogKeys")
        self.keys_table.verticalHeader().setVisible(False)
        self.keys_table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.keys_table.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.keys_table.setEditTriggers(QAbstractItemView.EditTrigger.DoubleClicked
                                        | QAbstractItemView.EditTrigger.EditKeyPressed)
        self.keys_table.setItemDelegateForColumn(2, _KeyDelegate(self))
        hh = self.keys_table.horizontalHeader()
        hh.setSectionResizeMode(0, QHeaderView.ResizeMode.ResizeToContents)
        hh.setSectionResizeMode(1, QHeaderView.ResizeMode.Stretch)
        hh.setSectionResizeMode(2, QHeaderView.ResizeMode.Fixed)
        for row_i, action in enumerate(JOG_ACTIONS):
            for col in range(3):
                item = QTableWidgetItem()
                flags = Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable
                if col == 2:
                    flags |= Qt.ItemFlag.ItemIsEditable
                item.setFlags(flags)
                self.keys_table.setItem(row_i, col, item)
            a = self.keys_table.item(row_i, 0)
            assert a is not None
            a.setText(action.replace("-", " −").replace("+", " +"))
        kl.addWidget(self.keys_table, 1)
        brow = QHBoxLayout()
        self.key_set = QPushButton()
        self.key_set.setObjectName("setKey")
        self.key_set.clicked.connect(self._set_clicked)
        self.key_clear = QPushButton()
        self.key_clear.clicked.connect(self._clear_clicked)
        self.key_clear_all = QPushButton()
        self.key_clear_all.clicked.connect(self.clear_all_keys)
        for b in (self.key_set, self.key_clear, self.key_clear_all):
            brow.addWidget(b)
        brow.addStretch(1)
        kl.addLayout(brow)
        self.keys_message = QLabel()
        self.keys_message.setObjectName("keysMessage")
        self.keys_message.setWordWrap(True)
        self.keys_message.setProperty("warning", True)
        self.keys_message.hide()
        kl.addWidget(self.keys_message)
        outer.addWidget(self.keys_box, 1)

        self._programs_message = ""
        # A folder in use other than the setting's came from the command line (--dir).
        self._dir_from_command_line = not self._same_folder(self._stored_programs_dir(),
                                                            str(self.ctx.store.folder))
        self.retranslate()

    # ---- strings ------------------------------------------------------------------------
    def title(self) -> str:
        return self.tr("Settings")

    def retranslate(self) -> None:
        self.language_box.setTitle(self.tr("Language"))
        self.language_label.setText(self.tr("Language of the HMI"))
        self.language.setToolTip(self.tr("Applies at once and is kept for the next start"))
        self.programs_box.setTitle(self.tr("Programs folder"))
        self.programs_choose.setText(self.tr("Choose…"))
        self.programs_default.setText(self.tr("Default"))
        self.programs_default.setToolTip(self.tr("Use the default programs folder"))
        self.bus_box.retranslate()
        if self.mastering_box is not None:
            self.mastering_box.retranslate()
        self.cell_box.setTitle(self.tr("Cell"))
        names = {"robot_file": self.tr("Robot file"), "model": self.tr("Robot model"),
                 "period": self.tr("Cycle period"), "cell_dir": self.tr("Cell folder"),
                 "settings_file": self.tr("Settings file")}
        for label, (key, value) in zip(self._cell_labels, self._cell_facts(), strict=True):
            label.setText(names[key])
            self.cell_values[key].setText(value)
        self.keys_box.setTitle(self.tr("Jog keys"))
        self.keys_help.setText(self.tr(
            "Keyboard jog on the jog pages: hold the key to jog, release to stop. Double-click "
            "a key cell (or Set key) and press the key; Del clears. No key is bound by "
            "default; F12 and Pause are the emergency stop."))
        self.keys_table.setHorizontalHeaderLabels(
            [self.tr("Action"), self.tr("Page"), self.tr("Key")])
        joint, cart = self.tr("Joint jog"), self.tr("Cartesian jog")
        for row_i, action in enumerate(JOG_ACTIONS):
            page = self.keys_table.item(row_i, 1)
            assert page is not None
            page.setText(joint if action in JOINT_ACTIONS else cart)
        self._show_keys()
        fm = self.keys_table.fontMetrics()
        probe = KeyCaptureEdit()
        widest = max(fm.horizontalAdvance(t) for t in (
            probe.placeholderText(), self.tr("(none)"), self.tr("Key"), "PgDown", "Backspace"))
        probe.deleteLater()
        self.keys_table.horizontalHeader().resizeSection(2, widest + 28)
        self.key_set.setText(self.tr("Set key…"))
        self.key_clear.setText(self.tr("Clear key"))
        self.key_clear_all.setText(self.tr("Clear all"))
        self._show_programs()

    def _cell_facts(self) -> list[tuple[str, str]]:
        from er50hmi.paths import default_robot_file

        plan = self.ctx.plan
        robot_file = plan.choice.robot_file or str(default_robot_file())
        model = getattr(getattr(plan.robot, "model", None), "name", "") or "?"
        period = self.tr("{0:g} ms").format(plan.choice.period_s * 1000.0)
        return [("robot_file", str(robot_file)), ("model", str(model)), ("period", period),
                ("cell_dir", str(self.ctx.cell_folder.path)),
                ("settings_file", self.ctx.settings.fileName())]

    # ---- language -------------------------------------------------------------------------
    def _language_chosen(self, index: int) -> None:
        self.set_language(str(self.language.itemData(index)))

    def set_language(self, lang: str) -> None:
        """Switch the HMI's language now (every page retranslates) and keep it."""
        lang = i18n.install(lang)
        self.ctx.lang = lang
        self.ctx.settings.setValue(LANGUAGE_SETTING, lang)
        self.ctx.settings.sync()
        i = self.language.findData(lang)
        if i >= 0 and i != self.language.currentIndex():
            self.language.setCurrentIndex(i)
        self.ctx.hub.language_changed.emit(lang)
        self.ctx.hub.settings_changed.emit(LANGUAGE_SETTING)

    # ---- jog keys -------------------------------------------------------------------------
    def key_problem(self, action: str, name: str) -> str:
        """'' when ``name`` may be bound to ``action``, else why not (translated)."""
        if action not in JOG_ACTIONS:
            return self.tr("{0} is not a jog action").format(action)
        if not name:
            return ""
        key = key_from_text(name)
        if not key:
            return self.tr("{0} is not a key").format(name)
        if key in (Qt.Key.Key_F12.value, Qt.Key.Key_Pause.value):
            return self.tr("{0} is the emergency stop key").format(name)
        if key in (Qt.Key.Key_Space.value, Qt.Key.Key_Tab.value, Qt.Key.Key_Backtab.value,
                   Qt.Key.Key_Return.value, Qt.Key.Key_Enter.value, Qt.Key.Key_Escape.value):
            return self.tr("{0} is needed to move between and press the controls").format(name)
        for other, bound in self.jog_keys.items():
            if bound == name and other != action:
                return self.tr("{0} is already the key of {1}: clear it there first").format(
                    name, other)
        return ""

    def assign_key(self, action: str, name: str) -> str:
        """Bind ``name`` ("" clears) to ``action``; refused with the reason (shown, and
        returned), nothing changed."""
        why = self.key_problem(action, name)
        if why:
            self.keys_message.setText(self.tr("Key not set: {0}").format(why))
            self._set_message_warning(True)
            self.keys_message.show()
            return why
        self.keys_message.hide()
        if name:
            self.jog_keys[action] = name
        else:
            self.jog_keys.pop(action, None)
        self._store_keys()
        return ""

    def clear_all_keys(self) -> None:
        self.jog_keys.clear()
        self.keys_message.hide()
        self._store_keys()

    def _store_keys(self) -> None:
        ordered = {a: self.jog_keys[a] for a in JOG_ACTIONS if a in self.jog_keys}
        self.ctx.settings.setValue(JOG_KEYS_SETTING, json.dumps(ordered) if ordered else "")
        self.ctx.settings.sync()
        self._show_keys()
        self.ctx.hub.settings_changed.emit(JOG_KEYS_SETTING)

    def _show_keys(self) -> None:
        none = self.tr("(none)")
        for row_i, action in enumerate(JOG_ACTIONS):
            item = self.keys_table.item(row_i, 2)
            assert item is not None
            name = self.jog_keys.get(action, "")
            shown = QKeySequence.fromString(name, QKeySequence.SequenceFormat.PortableText
                                            ).toString(QKeySequence.SequenceFormat.NativeText) \
                if name else none
            item.setText(shown)
            item.setForeground(Qt.GlobalColor.black if name else Qt.GlobalColor.gray)

    def editing_key(self, action: str) -> None:
        """The key editor of ``action`` opened: say what to do."""
        self.keys_message.setText(self.tr("Press the key for {0} (Del clears it, Esc "
                                          "cancels)").format(action))
        self._set_message_warning(False)
        self.keys_message.show()

    def _set_message_warning(self, warn: bool) -> None:
        if self.keys_message.property("warning") != warn:
            self.keys_message.setProperty("warning", warn)
            self.keys_message.style().unpolish(self.keys_message)
            self.keys_message.style().polish(self.keys_message)

    def _current_action(self) -> str | None:
        row = self.keys_table.currentRow()
        return JOG_ACTIONS[row] if 0 <= row < len(JOG_ACTIONS) else None

    def _set_clicked(self) -> None:
        row = self.keys_table.currentRow()
        if row < 0:
            row = 0
        index = self.keys_table.model().index(row, 2)
        self.keys_table.setCurrentIndex(index)
        self.keys_table.edit(index)

    def _clear_clicked(self) -> None:
        action = self._current_action()
        if action is not None:
            self.assign_key(action, "")

    # ---- programs folder -------------------------------------------------------------------
    def choose_folder(self, start: str) -> str | None:
        """Ask for a folder (tests replace this); None when cancelled."""
        path = QFileDialog.getExistingDirectory(self, self.tr("Programs folder"), start)
        return path or None

    def _choose_clicked(self) -> None:
        self.release_holds()
        path = self.choose_folder(self.programs_edit.text() or str(self.ctx.store.folder))
        if path is not None:
            self.set_programs_dir(path)

    def set_programs_dir(self, path: str) -> str:
        """Keep ``path`` as the programs folder for the next start; refused with the reason
        when it does not exist, is not a folder or cannot be written."""
        problem = folder_problem(path)
        if problem:
            why = {"empty": self.tr("no folder given"),
                   "missing": self.tr("{0} does not exist"),
                   "not_folder": self.tr("{0} is not a folder"),
                   "not_writable": self.tr("{0} cannot be written")}[problem].format(path)
            self._programs_message = self.tr("Folder not changed: {0}").format(why)
            self._show_programs()
            return why
        resolved = str(Path(path).resolve())
        self.ctx.settings.setValue(PROGRAMS_DIR_SETTING, resolved)
        self.ctx.settings.sync()
        self._programs_message = ""
        self._show_programs()
        self.ctx.hub.settings_changed.emit(PROGRAMS_DIR_SETTING)
        return ""

    def use_default_programs_dir(self) -> None:
        self.ctx.settings.remove(PROGRAMS_DIR_SETTING)
        self.ctx.settings.sync()
        self._programs_message = ""
        self._show_programs()
        self.ctx.hub.settings_changed.emit(PROGRAMS_DIR_SETTING)

    def _stored_programs_dir(self) -> str:
        from er50hmi.program.files import default_programs_dir

        stored = str(self.ctx.settings.value(PROGRAMS_DIR_SETTING, "") or "")
        return stored or str(default_programs_dir())

    @staticmethod
    def _same_folder(a: str, b: str) -> bool:
        try:
            return Path(a).resolve() == Path(b).resolve()
        except (OSError, ValueError):
            return a == b

    def _show_programs(self) -> None:
        shown = self._stored_programs_dir()
        in_use = str(self.ctx.store.folder)
        self.programs_edit.setText(shown)
        self.programs_edit.setToolTip(shown)
        if self._programs_message:
            text = self._programs_message
        elif self._dir_from_command_line:
            text = self.tr("In use now: {0} (given on the command line with --dir). The folder "
                           "above is used when er50hmi starts without --dir.").format(in_use)
        elif self._same_folder(shown, in_use):
            text = self.tr("In use now.")
        else:
            text = self.tr("Used from the next start of er50hmi (open programs stay where "
                           "they are). In use now: {0}").format(in_use)
        self.programs_note.setText(text)
        warn = bool(self._programs_message)
        if self.programs_note.property("warning") != warn:
            self.programs_note.setProperty("warning", warn)
            self.programs_note.style().unpolish(self.programs_note)
            self.programs_note.style().polish(self.programs_note)
