"""The programs folder as the Program page shows it: a list of its programs.

Owns :class:`ProgramFiles`, the list of the ``.txt`` programs in the store's
folder (re-read on :meth:`ProgramFiles.refresh`, after every file action of the
page and every few seconds while visible, so a program copied in by another
tool appears), open ones marked. A double click (or Enter) asks the page to open
the program. The file operations themselves are the page's: they prompt the
operator and go through the :class:`~er50hmi.program.files.ProgramStore`, which
refuses names that would leave the folder.
"""

from __future__ import annotations

from collections.abc import Iterable

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtGui import QFont
from PySide6.QtWidgets import QLabel, QListWidget, QListWidgetItem, QVBoxLayout, QWidget

from er50hmi.program.files import ProgramFileError, ProgramStore

REFRESH_MS = 3000


class ProgramFiles(QWidget):
    """The list of programs in the folder."""

    open_requested = Signal(str)   # a program name

    def __init__(self, store: ProgramStore, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.store = store
        self._open: set[str] = set()
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(2)
        self.title = QLabel()
        self.title.setStyleSheet("font-weight:bold")
        self.folder = QLabel()
        self.folder.setWordWrap(True)
        self.folder.setStyleSheet("color:#5b6470; font-size:9pt")
        self.list = QListWidget()
        self.list.setObjectName("programFiles")
        self.list.itemActivated.connect(lambda it: self.open_requested.emit(
            it.data(Qt.ItemDataRole.UserRole)))
        self.problem = QLabel()
        self.problem.setWordWrap(True)
        self.problem.setProperty("warning", True)
        self.problem.hide()
        lay.addWidget(self.title)
        lay.addWidget(self.list, 1)
        lay.addWidget(self.problem)
        lay.addWidget(self.folder)
        self._timer = QTimer(self)
        self._timer.setInterval(REFRESH_MS)
        self._timer.timeout.connect(self._tick)
        self._timer.start()
        self.retranslate()
        self.refresh()

    def retranslate(self) -> None:
        self.title.setText(self.tr("Programs folder"))
        self.folder.setText(str(self.store.folder))
        self.folder.setToolTip(str(self.store.folder))
        self.list.setToolTip(self.tr("Double-click a program to open it"))

    def _tick(self) -> None:
        if self.isVisible():
            self.refresh()

    def set_open(self, names: Iterable[str]) -> None:
        self._open = set(names)
        self.refresh()

    def names(self) -> list[str]:
        return [self.list.item(i).data(Qt.ItemDataRole.UserRole)
                for i in range(self.list.count())]

    def selected(self) -> str:
        it = self.list.currentItem()
        return str(it.data(Qt.ItemDataRole.UserRole)) if it is not None else ""

    def refresh(self) -> None:
        try:
            names = self.store.list()
        except ProgramFileError as exc:
            names = []
            self.problem.setText(str(exc))
            self.problem.show()
        else:
            self.problem.hide()
        if names == self.names() and all(
                self.list.item(i).font().bold() == (n in self._open)
                for i, n in enumerate(names)):
            return
        current = self.selected()
        self.list.clear()
        for n in names:
            it = QListWidgetItem(n)
            it.setData(Qt.ItemDataRole.UserRole, n)
            if n in self._open:
                f = QFont(it.font())
                f.setBold(True)
                it.setFont(f)
                it.setToolTip(self.tr("{0} (open)").format(n))
            self.list.addItem(it)
            if n == current:
                self.list.setCurrentItem(it)
