"""One open program: :class:`ProgramDocument`.

Owns the text as a ``QTextDocument`` (undo/redo for free, shared by the editor
and the Teach page), the program's name in the programs folder and its atomic
save through the same :class:`~er50hmi.program.files.ProgramStore` the CLI uses.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QTextCursor, QTextDocument

from er50hmi.program.files import ProgramFileError, ProgramStore


class ProgramDocument(QObject):
    """One program open in the editor (the Program page owns the tabs; the Teach page
    edits the same document)."""

    changed = Signal()           # the text changed
    saved = Signal()
    renamed = Signal(str)        # the new name

    def __init__(self, store: ProgramStore, name: str, text: str,
                 parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.store = store
        self.name = name
        self.qdoc = QTextDocument(self)
        self.qdoc.setPlainText(text)
        self.qdoc.setModified(False)
        self.qdoc.contentsChanged.connect(self.changed)
        # The editor sets this to give its cursor (where Teach inserts lines).
        self.cursor_provider: Callable[[], QTextCursor] | None = None

    def text(self) -> str:
        return self.qdoc.toPlainText()

    @property
    def modified(self) -> bool:
        return self.qdoc.isModified()

    def set_text(self, text: str) -> None:
        """Replace the whole text as one undo step (a Teach edit)."""
        if text == self.text():
            return
        cur = QTextCursor(self.qdoc)
        cur.beginEditBlock()
        cur.select(QTextCursor.SelectionType.Document)
        cur.insertText(text)
        cur.endEditBlock()

    def insert_at_cursor(self, text: str) -> None:
        """Insert whole lines before the editor's cursor line (at the end without one)."""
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

    def save(self, force: bool = False) -> str:
        """Save atomically; returns "" or the reason it was refused (nothing written)."""
        try:
            self.store.save(self.name, self.text(), force=force)
        except ProgramFileError as exc:
            return str(exc)
        self.qdoc.setModified(False)
        self.saved.emit()
        return ""
