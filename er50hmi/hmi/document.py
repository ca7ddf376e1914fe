"""One open program: :class:`ProgramDocument`.

Owns the text as a ``QTextDocument`` (undo/redo for free, shared by the editor
and the Teach page), the program's name in the programs folder, its atomic
save through the same :class:`~er50hmi.program.files.ProgramStore` the CLI uses
(a save never silently overwrites a file changed on disk: the store refuses,
the caller may force), the fingerprint of the version on disk it was opened
from or last saved as (so a change by another program is noticed:
:meth:`ProgramDocument.disk_state`), and the edit lock while the program runs
(an edit then is refused with the reason, so the text always matches what
executes).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from enum import StrEnum

from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QTextCursor, QTextDocument

from er50hmi.program.files import (
    Fingerprint,
    OpenedProgram,
    ProgramFileError,
    ProgramStore,
    decode_program,
)


class DiskState(StrEnum):
    SAME = "same"            # the file holds what was opened or last saved
    CHANGED = "changed"      # another program wrote it
    DELETED = "deleted"      # it is gone
    UNKNOWN = "unknown"      # cannot be read now (or never saved)


class ProgramDocument(QObject):
    """One program open in the editor (the Program page owns the tabs; the Teach page
    edits the same document)."""

    changed = Signal()           # the text changed
    saved = Signal()
    renamed = Signal(str)        # the new name
    lock_changed = Signal(str)   # the edit lock's reason ("" = editable)

    def __init__(self, store: ProgramStore, name: str, text: str,
                 parent: QObject | None = None, *,
                 fingerprint: Fingerprint | None = None) -> None:
        super().__init__(parent)
        self.store = store
        self.name = name
        self.fingerprint = fingerprint
        self._lock_reason = ""
        self.qdoc = QTextDocument(self)
        self.qdoc.setPlainText(text)
        self.qdoc.setModified(False)
        self.qdoc.contentsChanged.connect(self.changed)
        # The editor sets this to give its cursor (where Teach inserts lines).
        self.cursor_provider: Callable[[], QTextCursor] | None = None

    @classmethod
    def from_opened(cls, store: ProgramStore, opened: OpenedProgram,
                    parent: QObject | None = None) -> ProgramDocument:
        return cls(store, opened.name, opened.text, parent, fingerprint=opened.fingerprint)

    def text(self) -> str:
        return self.qdoc.toPlainText()

    @property
    def modified(self) -> bool:
        return self.qdoc.isModified()

    # ---- the edit lock ---------------------------------------------------------------
    @property
    def lock_reason(self) -> str:
        """Why the text may not be edited now ("" when it may)."""
        return self._lock_reason

    def set_lock(self, reason: str) -> None:
        if reason != self._lock_reason:
            self._lock_reason = reason
            self.lock_changed.emit(reason)

    # ---- edits -----------------------------------------------------------------------
    def set_text(self, text: str) -> str:
        """Replace the whole text as one undo step (a Teach edit); "" or why not."""
        if self._lock_reason:
            return self._lock_reason
        if text == self.text():
            return ""
        cur = QTextCursor(self.qdoc)
        cur.beginEditBlock()
        cur.select(QTextCursor.SelectionType.Document)
        cur.insertText(text)
        cur.endEditBlock()
        return ""

    def insert_at_cursor(self, text: str) -> str:
        """Insert whole lines before the editor's cursor line (at the end without one);
        "" or why not."""
        if self._lock_reason:
            return self._lock_reason
        if self.cursor_provider is not None:
            cur = self.cursor_provider()
            cur.movePosition(QTextCursor.MoveOperation.StartOfBlock)
        else:
            cur = QTextCursor(self.qdoc)
            cur.movePosition(QTextCursor.MoveOperation.End)
            if self.text() and not self.text().endswith("\n"):
                text = "\n" + text
        if not text.endswith("\n"):
            text += "\n"
        cur.beginEditBlock()
        cur.insertText(text)
        cur.endEditBlock()
        return ""

    # ---- the file -------------------------------------------------------------------------
    def save(self, force: bool = False) -> str:
        """Save atomically; returns "" or the reason it was refused (nothing written)."""
        try:
            self.fingerprint = self.store.save(self.name, self.text(),
                                               fingerprint=self.fingerprint, force=force)
        except ProgramFileError as exc:
            return str(exc)
        self.qdoc.setModified(False)
        self.saved.emit()
        return ""

    def save_as(self, name: str, overwrite: bool = False) -> str:
        """Save under another name in the folder (this document then is that file)."""
        try:
            opened = self.store.save_as(name, self.text(), overwrite=overwrite)
        except ProgramFileError as exc:
            return str(exc)
        old = self.name
        self.name, self.fingerprint = opened.name, opened.fingerprint
        if old != opened.name:
            self.store.close(old)
            self.renamed.emit(opened.name)
        self.qdoc.setModified(False)
        self.saved.emit()
        return ""

    def rename(self, name: str) -> str:
        """Rename the file on disk (the text is not saved by it)."""
        try:
            new = self.store.rename(self.name, name)
        except ProgramFileError as exc:
            return str(exc)
        if new != self.name:
            self.name = new
            self.renamed.emit(new)
        return ""

    def disk_state(self) -> DiskState:
        """Whether the file on disk is still the version this document knows (a stat,
        and a read only when the stat differs)."""
        if self.fingerprint is None:
            return DiskState.UNKNOWN
        try:
            path = self.store.path_of(self.name)
            st = os.stat(path)
        except FileNotFoundError:
            return DiskState.DELETED
        except (OSError, ProgramFileError):
            return DiskState.UNKNOWN
        fp = self.fingerprint
        if st.st_mtime_ns == fp.mtime_ns and st.st_size == fp.size:
            return DiskState.SAME
        try:
            with open(path, "rb") as f:
                data = f.read()
        except FileNotFoundError:
            return DiskState.DELETED
        except OSError:
            return DiskState.UNKNOWN
        now = Fingerprint.of(data, st)
        if now.same_content(fp):
            self.fingerprint = now   # touched, not changed
            return DiskState.SAME
        return DiskState.CHANGED

    def reload(self) -> str:
        """Read the file again (the editor's text is replaced; undo brings it back)."""
        try:
            opened = self.store.open(self.name)
        except ProgramFileError as exc:
            return str(exc)
        self.fingerprint = opened.fingerprint
        cur = QTextCursor(self.qdoc)
        cur.beginEditBlock()
        cur.select(QTextCursor.SelectionType.Document)
        cur.insertText(opened.text)
        cur.endEditBlock()
        self.qdoc.setModified(False)
        return ""

    def accept_disk_version(self) -> None:
        """Keep the editor's text over a change on disk: the next save overwrites the
        file (the store still checks against this new fingerprint)."""
        try:
            data = self.store.path_of(self.name).read_bytes()
            st = os.stat(self.store.path_of(self.name))
            decode_program(data, self.name)
        except (OSError, ProgramFileError):
            self.fingerprint = None
            return
        self.fingerprint = Fingerprint.of(data, st)
        self.qdoc.setModified(True)
