"""The 3D view of the robot (being built)."""

from __future__ import annotations

from PySide6.QtGui import QImage
from PySide6.QtWidgets import QWidget

from er50hmi.hmi.context import AppContext


class RobotView(QWidget):
    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctx = ctx
        self.container: QWidget = self

    def framebuffer_image(self) -> QImage | None:
        return None

    def retranslate(self) -> None:
        pass
