"""Small widgets every page uses: the hold-to-run button, state lights, verdict display.

Owns the rule that **every way a press can end ends the hold**: release, the
pointer leaving the button, focus lost (a dialog, another window), the button
hidden or disabled, a cancelled touch. Keyboard auto-repeat is one press. A
stalled GUI thread ends it too, one level down: the lease is renewed only by the
GUI thread's ticks (:mod:`er50hmi.hmi.controller`).
"""

from __future__ import annotations

from typing import ClassVar

from PySide6.QtCore import QEvent, QSize, Qt, Signal
from PySide6.QtGui import QColor, QKeyEvent, QMouseEvent, QPainter
from PySide6.QtWidgets import QLabel, QPushButton, QWidget

from er50hmi.hmi.i18n import reason_text
from er50hmi.motion.guards import Verdict


class HoldButton(QPushButton):
    """A push button that reports press and end-of-press, whatever ends it.

    ``hold_started`` on the press; ``hold_ended`` exactly once per press, however it
    ends. A control that is a click in AUTOMATIC acts on ``hold_started`` too (the
    press, as a stop would): ``clicked`` does not fire, the hold's end comes first."""

    hold_started = Signal()
    hold_ended = Signal()

    def __init__(self, text: str = "", parent: QWidget | None = None) -> None:
        super().__init__(text, parent)
        self._holding = False
        self.setAutoRepeat(False)
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self.setAttribute(Qt.WidgetAttribute.WA_AcceptTouchEvents, True)

    @property
    def holding(self) -> bool:
        return self._holding

    def _start(self) -> None:
        if not self._holding and self.isEnabled():
            self._holding = True
            self.hold_started.emit()

    def end_hold(self) -> None:
        """End the press now (also called by the window on focus loss)."""
        if self._holding:
            self._holding = False
            self.setDown(False)
            self.hold_ended.emit()

    # ---- the ways a press starts and ends -------------------------------------------------
    def mousePressEvent(self, e: QMouseEvent) -> None:
        super().mousePressEvent(e)
        if e.button() == Qt.MouseButton.LeftButton:
            self._start()

    def mouseReleaseEvent(self, e: QMouseEvent) -> None:
        # Ended before the base class emits clicked, so a click handler sees the end.
        if e.button() == Qt.MouseButton.LeftButton:
            self.end_hold()
        super().mouseReleaseEvent(e)

    def mouseMoveEvent(self, e: QMouseEvent) -> None:
        super().mouseMoveEvent(e)
        if self._holding and not self.rect().contains(e.position().toPoint()):
            self.end_hold()

    def leaveEvent(self, e: QEvent) -> None:
        self.end_hold()
        super().leaveEvent(e)

    def focusOutEvent(self, e: QEvent) -> None:  # type: ignore[override]
        self.end_hold()
        super().focusOutEvent(e)  # type: ignore[arg-type]

    def hideEvent(self, e: QEvent) -> None:  # type: ignore[override]
        self.end_hold()
        super().hideEvent(e)  # type: ignore[arg-type]

    def changeEvent(self, e: QEvent) -> None:
        if e.type() == QEvent.Type.EnabledChange and not self.isEnabled():
            self.end_hold()
        super().changeEvent(e)

    def keyPressEvent(self, e: QKeyEvent) -> None:
        if e.key() == Qt.Key.Key_Space:
            if not e.isAutoRepeat():
                self.setDown(True)
                self._start()
            return
        super().keyPressEvent(e)

    def keyReleaseEvent(self, e: QKeyEvent) -> None:
        if e.key() == Qt.Key.Key_Space:
            if not e.isAutoRepeat():
                self.setDown(False)
                self.end_hold()
            return
        super().keyReleaseEvent(e)

    def event(self, e: QEvent) -> bool:
        if e.type() in (QEvent.Type.TouchCancel, QEvent.Type.Leave):
            self.end_hold()
        elif e.type() == QEvent.Type.TouchBegin:
            self.setDown(True)
            self._start()
            e.accept()
            return True
        elif e.type() == QEvent.Type.TouchEnd:
            self.setDown(False)
            self.end_hold()
            e.accept()
            return True
        return super().event(e)


def show_verdict(widget: QWidget, verdict: Verdict, tip: str = "") -> None:
    """Enable ``widget`` when the verdict allows; when not, its tooltip says why."""
    widget.setEnabled(bool(verdict))
    widget.setToolTip(tip if verdict else reason_text(verdict.reason))


class Lamp(QLabel):
    """A round state light with a text beside it (green / amber / red / grey)."""

    COLORS: ClassVar[dict[str, str]] = {
        "ok": "#2e9d4a", "warn": "#d99a00", "error": "#d03030", "off": "#8a8f96",
        "busy": "#2f7fd0"}

    def __init__(self, text: str = "", parent: QWidget | None = None) -> None:
        super().__init__(text, parent)
        self._level = "off"
        self.setIndent(20)
        self.setMinimumHeight(20)

    def set_level(self, level: str, text: str | None = None) -> None:
        if text is not None and text != self.text():
            self.setText(text)
        if level != self._level:
            self._level = level
            self.update()

    @property
    def level(self) -> str:
        return self._level

    def sizeHint(self) -> QSize:
        s = super().sizeHint()
        return QSize(s.width() + 4, max(s.height(), 20))

    def paintEvent(self, e: QEvent) -> None:  # type: ignore[override]
        super().paintEvent(e)  # type: ignore[arg-type]
        p = QPainter(self)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        p.setPen(Qt.PenStyle.NoPen)
        p.setBrush(QColor(self.COLORS.get(self._level, "#8a8f96")))
        d = 12
        p.drawEllipse(3, (self.height() - d) // 2, d, d)
        p.end()
