"""The live plots (being built)."""

from __future__ import annotations

from PySide6.QtWidgets import QWidget

from er50hmi.hmi.context import AppContext


class PlotsPanel(QWidget):
    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctx = ctx

    def retranslate(self) -> None:
        pass
