"""The Settings page's Backup box: the whole cell to one archive, and back.

Owns the HMI side of :mod:`er50hmi.backup` (the same two functions as
``er50hmi backup|restore``): "Back up…" writes the cell folder and the
programs folder in use to a ``.tar.gz`` the operator names; "Restore…" asks for
an archive, asks for confirmation and replaces the files (the archive is checked
whole first; the state before is kept as a pre-restore archive next to the cell
folder). Both are refused while the robot moves or a program runs (the tooltip
says why). The work runs in the controller's pool and answers on the GUI thread;
after a restore the box lists the files that changed and says that a restart
applies them (the HMI and the motion process read them when they start). Every
dialog is a small method a test replaces.
"""

from __future__ import annotations

from datetime import datetime
from pathlib import Path
from typing import Any

from PySide6.QtCore import QEvent, Qt
from PySide6.QtWidgets import (
    QFileDialog,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QMessageBox,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from er50hmi.backup import BackupError, BackupResult, RestoreResult, create_backup, restore_backup
from er50hmi.hmi.context import AppContext
from er50hmi.hmi.runpanel import ACTIVE_STATES
from er50hmi.motion.status import Status

ARCHIVE_FILTER = "*.tar.gz"


class BackupBox(QGroupBox):
    """Back up and restore the cell folder and the programs."""

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctx = ctx
        self.setObjectName("backupBox")
        lay = QVBoxLayout(self)
        row = QHBoxLayout()
        self.backup_button = QPushButton()
        self.backup_button.setObjectName("backupButton")
        self.backup_button.clicked.connect(self._backup_clicked)
        self.restore_button = QPushButton()
        self.restore_button.setObjectName("restoreButton")
        self.restore_button.clicked.connect(self._restore_clicked)
        row.addWidget(self.backup_button)
        row.addWidget(self.restore_button)
        row.addStretch(1)
        lay.addLayout(row)
        self.result = QLabel()
        self.result.setObjectName("backupResult")
        self.result.setWordWrap(True)
        self.result.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        lay.addWidget(self.result)
        self.busy = False
        self._program_active = False
        self.last_result: BackupResult | RestoreResult | BackupError | None = None
        ctx.controller.status_changed.connect(lambda _s: self._sync())
        ctx.controller.connection_changed.connect(lambda _c: self._sync())
        ctx.hub.executor_status.connect(self._executor_status)
        self.retranslate()

    # ---- state ---------------------------------------------------------------------------
    @property
    def cell_dir(self) -> Path:
        return Path(self.ctx.cell_folder.path)

    @property
    def programs_dir(self) -> Path:
        return Path(self.ctx.store.folder)

    def _executor_status(self, st: Any) -> None:
        self._program_active = st is not None and st.state in ACTIVE_STATES
        self._sync()

    def refusal(self, s: Status | None = None) -> str:
        """Why a backup or restore is refused now ('' when allowed)."""
        s = self.ctx.controller.status if s is None else s
        if self.busy:
            return self.tr("a backup or restore is running")
        if s.moving:
            return self.tr("not while the robot moves: the cell's files may change")
        if self._program_active:
            return self.tr("not while a program runs: stop it first")
        return ""

    def _sync(self) -> None:
        why = self.refusal()
        for b in (self.backup_button, self.restore_button):
            b.setEnabled(not why)
        self.backup_button.setToolTip(why or self.tr(
            "Write the cell folder {0} and the programs in {1} to one archive").format(
                self.cell_dir, self.programs_dir))
        self.restore_button.setToolTip(why or self.tr(
            "Replace the cell folder's files and the programs by an archive's (the state "
            "before is kept as a pre-restore archive next to the cell folder)"))

    def changeEvent(self, e: QEvent) -> None:
        # The Settings page's retranslate does not know this box: it follows the event.
        if e.type() == QEvent.Type.LanguageChange:
            self.retranslate()
        super().changeEvent(e)

    def retranslate(self) -> None:
        self.setTitle(self.tr("Backup"))
        self.backup_button.setText(self.tr("Back up…"))
        self.restore_button.setText(self.tr("Restore…"))
        self._sync()

    # ---- dialogs (tests replace these) ---------------------------------------------------
    def choose_backup_file(self, suggested: str) -> str | None:
        path, _f = QFileDialog.getSaveFileName(self, self.tr("Back up the cell"), suggested,
                                               ARCHIVE_FILTER)
        return path or None

    def choose_restore_file(self, start: str) -> str | None:
        path, _f = QFileDialog.getOpenFileName(self, self.tr("Restore the cell"), start,
                                               ARCHIVE_FILTER)
        return path or None

    def confirm(self, text: str) -> bool:
        answer = QMessageBox.question(self, self.tr("Restore"), text,
                                      QMessageBox.StandardButton.Yes
                                      | QMessageBox.StandardButton.No,
                                      QMessageBox.StandardButton.No)
        return answer == QMessageBox.StandardButton.Yes

    # ---- actions -------------------------------------------------------------------------
    def _backup_clicked(self) -> None:
        stamp = datetime.now().strftime("%Y%m%d-%H%M")
        suggested = str(self.cell_dir.parent / f"{self.cell_dir.name}-{stamp}.tar.gz")
        path = self.choose_backup_file(suggested)
        if path:
            self.back_up(path)

    def _restore_clicked(self) -> None:
        path = self.choose_restore_file(str(self.cell_dir.parent))
        if not path:
            return
        if not self.confirm(self.tr(
                "Replace the files of the cell folder {0} and the programs in {1} by those "
                "of {2}?\nThe state now is kept as a pre-restore archive next to the cell "
                "folder. Save your open programs first: a restore changes them on disk.")
                .format(self.cell_dir, self.programs_dir, path)):
            return
        self.restore(path)

    def _start(self) -> bool:
        why = self.refusal()
        if why:
            self.result.setText(why)
            return False
        self.busy = True
        self._sync()
        return True

    def back_up(self, path: str) -> None:
        """Write the archive in the background; the box says how it went."""
        if not self._start():
            return
        cell, programs, robot = self.cell_dir, self.programs_dir, self.ctx.robot
        self.ctx.settings.sync()   # hmi.ini as the window has it now
        self.result.setText(self.tr("Backing up to {0}…").format(path))
        self.ctx.controller.run_in_background(
            lambda: create_backup(cell, programs, path, robot), self._backed_up, self._failed)

    def restore(self, path: str) -> None:
        """Restore the archive in the background (asked before, by the caller)."""
        if not self._start():
            return
        cell, programs, robot = self.cell_dir, self.programs_dir, self.ctx.robot
        # hmi.ini is this window's QSettings file: what it has not written yet goes out
        # first, and after the restore it reads the restored file (see _restored).
        self.ctx.settings.sync()
        self.result.setText(self.tr("Restoring {0}…").format(path))
        self.ctx.controller.run_in_background(
            lambda: restore_backup(path, cell, programs, robot), self._restored, self._failed)

    def _done(self, text: str, result: BackupResult | RestoreResult | BackupError) -> None:
        self.busy = False
        self.last_result = result
        self.result.setText(text)
        self._sync()

    def _backed_up(self, res: BackupResult) -> None:
        self._done(self.tr("Backed up {0} files to {1}.").format(len(res.files), res.path), res)

    def _restored(self, res: RestoreResult) -> None:
        self.ctx.settings.sync()   # re-reads the restored hmi.ini (a changed file is reloaded)
        lines = [self.tr("Restored {0}.").format(res.archive)]
        for label, members in ((self.tr("changed"), res.changed), (self.tr("added"), res.added),
                               (self.tr("removed"), res.removed)):
            if members:
                lines.append(f"{label}: {', '.join(members)}")
        if not res.touched:
            lines.append(self.tr("No file changed: the folders already hold that backup."))
        else:
            if res.pre_restore is not None:
                lines.append(self.tr("The state before is kept in {0}.").format(
                    res.pre_restore))
            lines.append(self.tr("Restart er50hmi to apply them: the files are read when "
                                 "it starts."))
        self._done("\n".join(lines), res)

    def _failed(self, exc: BaseException) -> None:
        err = exc if isinstance(exc, BackupError) else BackupError(str(exc))
        self._done(str(err), err)
