"""What the two jog pages share: speed mode, continuous / incremental, keyboard jog, and
the line that says why the last jog stopped.

Owns :class:`JogSession` (one jog at a time: the press goes to the controller as
lease-then-jog, every end of the press releases it at once, and the replies, events
and status that follow are turned into one sentence: released, the lease lapsed,
a limit reached, refused with the core's reason, the emergency stop ...), the
Slow / Middle / High selector (no free speed entry), the continuous / step selector
(steps from :data:`er50hmi.motion.guards.JOG_STEPS`), and :class:`KeyJog` (optional
keys from the ``jog/keys`` setting: a key press starts a jog, its release ends it,
auto-repeat is part of the same press).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from typing import Any

from PySide6.QtCore import QEvent, QObject, Qt, QTimer, Signal
from PySide6.QtGui import QFont, QFontMetrics, QKeyEvent, QKeySequence
from PySide6.QtWidgets import (
    QAbstractSpinBox,
    QApplication,
    QButtonGroup,
    QComboBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPlainTextEdit,
    QPushButton,
    QTextEdit,
    QWidget,
)

from er50hmi.hmi.controller import CellController
from er50hmi.hmi.i18n import reason_text
from er50hmi.hmi.widgets import Lamp
from er50hmi.motion import commands as c
from er50hmi.motion import guards
from er50hmi.motion.guards import JOG_STEPS, Verdict
from er50hmi.motion.status import (
    Event,
    EventCode,
    GroupState,
    PauseReason,
    Reply,
    ReplyKind,
    Status,
)

KEYS_SETTING = "jog/keys"
# The pages redraw at most this often (ms): readouts and verdicts at 30 Hz are as good
# to the eye as at the status rate, for half the GUI thread's time.
REFRESH_MS = 33
# The selected segment must stand out as clearly as the header's (style.qss has no
# rule for plain checkable buttons).
_SEGMENT_STYLE = ("QPushButton:checked { background: #3d8bfd; color: white; "
                  "font-weight: bold; border: 1px solid #2f6fd0; }")


class Throttle(QObject):
    """Calls ``fn`` at most every ``interval_ms``: at once when the last call is that old,
    else once when the interval is over (so the latest state is never left unshown)."""

    def __init__(self, interval_ms: int, fn: Callable[[], None],
                 parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._fn = fn
        self._interval_s = interval_ms / 1000.0
        self._last = -1e9
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.timeout.connect(self._fire)

    def poke(self) -> None:
        if self._timer.isActive():
            return
        wait = self._last + self._interval_s - time.monotonic()
        if wait <= 0:
            self._fire()
        else:
            self._timer.start(max(1, int(wait * 1000)))

    def _fire(self) -> None:
        self._last = time.monotonic()
        self._fn()


class SpeedModeBar(QWidget):
    """Slow / Middle / High: the only speed choice a jog page offers."""

    def __init__(self, ctl: CellController, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctl = ctl
        self.setStyleSheet(_SEGMENT_STYLE)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(4)
        self.label = QLabel()
        lay.addWidget(self.label)
        self.group = QButtonGroup(self)
        self.group.setExclusive(True)
        self.buttons: dict[c.SpeedMode, QPushButton] = {}
        for m in c.SpeedMode:
            b = QPushButton()
            b.setObjectName(f"jogSpeed{m.value}")
            b.setCheckable(True)
            b.setMinimumWidth(76)
            b.clicked.connect(lambda _=False, m=m: self._chosen(m))
            self.group.addButton(b)
            lay.addWidget(b)
            self.buttons[m] = b
        ctl.status_changed.connect(self.refresh)
        self.retranslate()

    def retranslate(self) -> None:
        self.label.setText(self.tr("Speed"))
        names = {c.SpeedMode.SLOW: self.tr("Slow"), c.SpeedMode.MIDDLE: self.tr("Middle"),
                 c.SpeedMode.HIGH: self.tr("High")}
        for m, b in self.buttons.items():
            b.setText(names[m])
            b.setToolTip(self.tr("Jog speed mode (MANUAL caps the TCP at 250 mm/s)"))
        self.refresh(self.ctl.status)

    def _chosen(self, mode: c.SpeedMode) -> None:
        self.ctl.send(c.SetSpeedMode(mode=mode))
        self.refresh(self.ctl.status)   # the button shows the mode in effect, not the wish

    def refresh(self, s: Status) -> None:
        for m, b in self.buttons.items():
            b.setChecked(m is s.speed_mode)
            b.setEnabled(self.ctl.connected)


class StepBar(QWidget):
    """Continuous, or one incremental step per press (0.01 / 0.1 / 1 / 10)."""

    changed = Signal()

    def __init__(self, unit: str, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._unit = unit
        self.setStyleSheet(_SEGMENT_STYLE)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(4)
        self.label = QLabel()
        lay.addWidget(self.label)
        self.group = QButtonGroup(self)
        self.group.setExclusive(True)
        self.continuous = QPushButton()
        self.continuous.setObjectName("jogContinuous")
        self.buttons: dict[float, QPushButton] = {}
        for b in (self.continuous,):
            b.setCheckable(True)
            self.group.addButton(b)
            lay.addWidget(b)
        for step in JOG_STEPS:
            b = QPushButton(f"{step:g}")
            b.setObjectName(f"jogStep{step:g}")
            b.setCheckable(True)
            b.setMinimumWidth(52)
            self.group.addButton(b)
            lay.addWidget(b)
            self.buttons[step] = b
        self.unit_label = QLabel()
        lay.addWidget(self.unit_label)
        self.continuous.setChecked(True)
        self.group.buttonToggled.connect(lambda _b, on: on and self.changed.emit())
        self.retranslate()

    def retranslate(self) -> None:
        self.label.setText(self.tr("Jog"))
        self.continuous.setText(self.tr("Continuous"))
        bold = QFont(self.continuous.font())
        bold.setBold(True)   # the checked look is bold: keep room for it
        self.continuous.setMinimumWidth(
            QFontMetrics(bold).horizontalAdvance(self.continuous.text()) + 30)
        self.continuous.setToolTip(self.tr("Move while the button is held"))
        for step, b in self.buttons.items():
            b.setToolTip(self.tr("One step of {0} {1} per press (hold until it is done)")
                         .format(f"{step:g}", self.unit_text()))
        self.unit_label.setText(self.unit_text())

    def unit_text(self) -> str:
        return self.tr("deg") if self._unit == "deg" else self.tr("mm / deg")

    @property
    def step(self) -> float | None:
        """The chosen step, or None for continuous jog."""
        for step, b in self.buttons.items():
            if b.isChecked():
                return step
        return None

    def set_step(self, step: float | None) -> None:
        (self.continuous if step is None else self.buttons[step]).setChecked(True)


class JogSession(QObject):
    """The one jog of a page: its press, every end of it, and why it stopped.

    ``source`` is what holds the press (a HoldButton or a key token); only that
    source's end releases it. ``text`` / ``level`` is the sentence for the operator."""

    changed = Signal()

    def __init__(self, ctl: CellController, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.ctl = ctl
        self.source: object | None = None
        self.label = ""            # "J1+", "X-": what is / was jogged
        self.sent_id = 0           # the command sent by the last press
        self.motion_id = 0         # the id whose DONE / FAILED ends the motion
        self.step_id = 0           # the last step's id (a paused step resumes)
        self.step_label = ""
        self.running = False       # a motion of ours may be on its way
        self.released_by = ""      # why the press ended ('' while held)
        self.lapsed = False        # the lease ran out while the control was held
        self.estopped = False      # the line said "emergency stop" for this press
        self.cause = ""            # the cause the next release reports (focus lost, ...)
        self.level = "off"
        self._render: Callable[[], str] = lambda: self.tr("No jog yet.")
        ctl.reply_arrived.connect(self._on_reply)
        ctl.event_arrived.connect(self._on_event)
        ctl.status_changed.connect(self._on_status)
        ctl.connection_changed.connect(self._on_connection)

    @property
    def text(self) -> str:
        return self._render()

    @property
    def holding(self) -> bool:
        return self.source is not None

    def _say(self, level: str, render: Callable[[], str]) -> None:
        self.level = level
        self._render = render
        self.changed.emit()

    # ---- press and release ---------------------------------------------------------------
    def paused_step(self, label: str) -> bool:
        """The step of ``label`` is paused on its way (a press resumes it)."""
        s = self.ctl.status
        return (bool(self.step_id) and label == self.step_label and s.paused
                and s.active_id == self.step_id)

    def press(self, label: str, cmd: c.Command, source: object) -> None:
        if self.source is not None:
            self.release(self.source, self.tr("another jog control was pressed"))
        self.source = source
        self.label = label
        self.released_by = ""
        self.lapsed = False
        self.estopped = False
        self.running = True
        if self.paused_step(label):
            self.ctl.press_hold(source)
            self.sent_id = self.ctl.send(c.Resume())
            self.motion_id = self.step_id
            self._say("busy", lambda: self.tr("{0}: finishing the step (hold)…").format(label))
            return
        self.sent_id = self.motion_id = self.ctl.jog_press(cmd, source)
        if isinstance(cmd, c.JogJointStep | c.JogCartesianStep):
            self.step_id, self.step_label = cmd.id, label
            self._say("busy", lambda: self.tr("{0}: one step (hold until it is done)…")
                      .format(label))
        else:
            self.step_id = 0
            self._say("busy", lambda: self.tr("{0}: jogging (hold)…").format(label))

    def release(self, source: object, cause: str = "") -> None:
        if source is None or source is not self.source:
            return
        self.source = None
        why = self.cause or cause or self.tr("released")
        self.released_by = why
        self.ctl.release_hold(source)
        if self.running:
            label = self.label
            self._say("warn", lambda: self.tr("{0}: stopping — {1}").format(label, why))

    def release_all(self, cause: str) -> None:
        if self.source is not None:
            self.release(self.source, cause)

    # ---- what follows --------------------------------------------------------------------
    def _finish(self, level: str, render: Callable[[], str]) -> None:
        self.running = False
        self._say(level, render)

    def _on_reply(self, r: Reply) -> None:
        if r.id not in (self.sent_id, self.motion_id) or not self.running:
            return
        label = self.label
        if r.kind is ReplyKind.REJECTED:
            why = r.reason
            self._finish("error", lambda: self.tr("{0} refused: {1}").format(
                label, reason_text(why)))
            return
        if r.id != self.motion_id or r.kind is ReplyKind.ACCEPTED:
            return
        if r.kind is ReplyKind.FAILED:
            why = r.reason
            self._finish("error", lambda: self.tr("{0} stopped: {1}").format(
                label, reason_text(why)))
            return
        # DONE: the jog stood still (a step arrived).
        st = self.ctl.status
        why, lapsed, released = r.reason, self.lapsed, self.released_by
        if st.estop_latched:
            self.estopped = True
            self._finish("error", lambda: self.tr("{0} stopped: emergency stop").format(label))
        elif why:
            self._finish("warn", lambda: self.tr("{0} stopped: {1}").format(
                label, reason_text(why)))
        elif lapsed:
            self._finish("error", lambda: self.tr(
                "{0} stopped: the hold-to-run lease lapsed (the window did not respond "
                "in time); release and press again").format(label))
        elif r.id == self.step_id:
            self._finish("ok", lambda: self.tr("{0}: step done").format(label))
        else:
            self._finish("ok", lambda: self.tr("{0} stopped: {1}").format(
                label, released or self.tr("released")))

    def _on_event(self, ev: Event) -> None:
        if not self.running:
            return
        if ev.code in (EventCode.LEASE, EventCode.CLIENT_LOST) and self.source is not None:
            # Still held here, yet the controller saw the lease end: the GUI stalled.
            self.lapsed = True
            if self.motion_id == self.step_id:
                # A step pauses on its way (a jog reports when it stands still); only a
                # new press goes on, never the old one coming back to life.
                label = self.label
                self.running = False
                self._say("error", lambda: self.tr(
                    "{0}: step paused — the hold-to-run lease lapsed (the window did not "
                    "respond in time); release and press {0} again to finish it").format(label))

    def _on_status(self, s: Status) -> None:
        label = self.label
        if s.estop_latched and not self.estopped and (self.running or self.source is not None):
            # Said also when the jog had already ended (a lapse) while the press lasted:
            # the e-stop is what the operator must know about.
            self.estopped = True
            self._finish("error", lambda: self.tr("{0} stopped: emergency stop").format(label))
            return
        if not self.running:
            return
        if s.estop_latched:
            return
        if s.group_state is GroupState.ERROR_STOP:
            err = s.error
            self._finish("error", lambda: self.tr("{0} stopped: error stop ({1})").format(
                label, reason_text(err)))
        elif (self.motion_id == self.step_id and s.paused and s.active_id == self.step_id
              and self.source is None):
            lapsed = self.lapsed or s.pause_reason is PauseReason.HEARTBEAT
            self.running = False
            self._say("warn", lambda: self.tr(
                "{0}: step paused on its way ({1}); press {0} again to finish it, or Stop")
                .format(label, self.tr("the lease lapsed") if lapsed
                        else self.released_by or self.tr("released")))

    def _on_connection(self, conn: str) -> None:
        if self.running and conn in ("lost", "failed", "closed"):
            label = self.label
            self._finish("error", lambda: self.tr(
                "{0} stopped: the motion controller is gone").format(label))


class EndCause(QObject):
    """Watches jog buttons to tell how a press ended (the HoldButton only says that it
    did): an event filter sees each event before the button acts on it."""

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.last: dict[int, str] = {}

    def watch(self, button: QWidget) -> None:
        button.installEventFilter(self)

    def take(self, button: QWidget) -> str:
        return self.last.pop(id(button), "")

    def eventFilter(self, obj: QObject, e: QEvent) -> bool:
        t = e.type()
        why = ""
        if t == QEvent.Type.MouseButtonRelease:
            why = self.tr("released")
        elif t == QEvent.Type.Leave:
            why = self.tr("the pointer left the button")
        elif t == QEvent.Type.MouseMove and isinstance(obj, QWidget):
            pos = e.position().toPoint()  # type: ignore[attr-defined]
            if not obj.rect().contains(pos):
                why = self.tr("the pointer left the button")
        elif t == QEvent.Type.FocusOut:
            window = getattr(e, "reason", lambda: None)() in (
                Qt.FocusReason.ActiveWindowFocusReason, Qt.FocusReason.PopupFocusReason)
            why = (self.tr("the window lost focus") if window
                   else self.tr("the button lost the keyboard focus"))
        elif t == QEvent.Type.Hide:
            why = self.tr("the button was hidden")
        elif t == QEvent.Type.EnabledChange:
            why = self.tr("the button was disabled")
        elif t == QEvent.Type.TouchCancel:
            why = self.tr("the touch was cancelled")
        elif t in (QEvent.Type.TouchEnd, QEvent.Type.KeyRelease):
            why = self.tr("released")
        if why and getattr(obj, "holding", False):
            self.last[id(obj)] = why
        return False


class _KeyToken:
    """The source of one keyboard jog (one per key press)."""

    def __init__(self, name: str) -> None:
        self.name = name


def _key_code(text: str) -> int:
    seq = QKeySequence(text)
    if seq.isEmpty():
        return 0
    k: Any = seq[0].key()
    return int(getattr(k, "value", k))


def parse_keys(raw: object, names: Sequence[str]) -> dict[int, str]:
    """The ``jog/keys`` setting (JSON {"J1+": "W", ...}) as key code -> jog name; names
    this page does not know, empty and unparsable entries are left out."""
    if not raw:
        return {}
    try:
        table = json.loads(str(raw))
    except ValueError:
        return {}
    if not isinstance(table, dict):
        return {}
    # The emergency-stop keys stay the emergency stop's, whatever the setting says
    # (imported here: the main window module imports the pages).
    from er50hmi.hmi.mainwindow import ESTOP_KEYS

    reserved = {int(getattr(k, "value", k)) for k in (*ESTOP_KEYS, Qt.Key.Key_Space)}
    out: dict[int, str] = {}
    for name, key in table.items():
        if name in names and isinstance(key, str) and key.strip():
            code = _key_code(key.strip())
            if code and code not in out and code not in reserved:
                out[code] = name
    return out


_TEXT_INPUT = (QLineEdit, QAbstractSpinBox, QTextEdit, QPlainTextEdit)


class KeyJog(QObject):
    """Keyboard jog for one page: while the page is shown and its window is active, a
    bound key's press starts the jog and its release ends it (auto-repeat ignored)."""

    def __init__(self, page: QWidget, settings: Any, names: Sequence[str],
                 start: Callable[[str, object], None], end: Callable[[object], None]) -> None:
        super().__init__(page)
        self.page = page
        self.settings = settings
        self.names = tuple(names)
        self._start = start
        self._end = end
        self.keys: dict[int, str] = {}
        self.held: dict[str, _KeyToken] = {}
        self._installed = False
        self.reload()

    def reload(self) -> None:
        self.end_all()
        self.keys = parse_keys(self.settings.value(KEYS_SETTING, ""), self.names)

    def key_for(self, name: str) -> str:
        for code, n in self.keys.items():
            if n == name:
                return QKeySequence(code).toString()
        return ""

    def set_active(self, on: bool) -> None:
        app = QApplication.instance()
        if app is None or on == self._installed:
            return
        if on:
            app.installEventFilter(self)
        else:
            app.removeEventFilter(self)
            self.end_all()
        self._installed = on

    def end_all(self) -> None:
        held, self.held = self.held, {}
        for token in held.values():
            self._end(token)

    def eventFilter(self, obj: QObject, e: QEvent) -> bool:
        t = e.type()
        if t not in (QEvent.Type.KeyPress, QEvent.Type.KeyRelease) or not self.keys:
            return False
        assert isinstance(e, QKeyEvent)
        name = self.keys.get(int(e.key()))
        if name is None:
            return False
        if t == QEvent.Type.KeyRelease and name in self.held:
            if not e.isAutoRepeat():
                self._end(self.held.pop(name))
            return True
        if not isinstance(obj, QWidget) or obj.window() is not self.page.window():
            return False   # a dialog or another window: not a jog key there
        if not self.page.isVisible() or not self.page.window().isActiveWindow():
            return False
        focus = QApplication.focusWidget()
        if isinstance(focus, _TEXT_INPUT) or (isinstance(focus, QComboBox)
                                              and focus.isEditable()):
            return False   # typing a value, not jogging
        if t == QEvent.Type.KeyPress:
            mods = e.modifiers() & ~Qt.KeyboardModifier.KeypadModifier
            if mods != Qt.KeyboardModifier.NoModifier:
                return False   # Ctrl+W and the like belong to others
            if not e.isAutoRepeat() and name not in self.held:
                token = _KeyToken(name)
                self.held[name] = token
                self._start(name, token)
            return True
        return False


def apply_verdict(widget: QWidget, verdict: Verdict, tip: str = "") -> None:
    """As :func:`er50hmi.hmi.widgets.show_verdict`, touching the widget only when its
    state changes (a jog page judges twelve buttons on every status)."""
    enabled = bool(verdict)
    text = tip if enabled else reason_text(verdict.reason)
    if widget.isEnabled() != enabled:
        widget.setEnabled(enabled)
    if widget.toolTip() != text:
        widget.setToolTip(text)


def set_text(label: QLabel, text: str) -> None:
    if label.text() != text:
        label.setText(text)


def set_tip(widget: QWidget, text: str) -> None:
    if widget.toolTip() != text:
        widget.setToolTip(text)


def page_lock(ctl: CellController, s: Status) -> str:
    """Why no jog at all can start here (the core's words, untranslated), or '' —
    only for page-wide causes (mode, power, e-stop, error, the link), never for a
    motion of the page's own, so the line does not come and go during a jog."""
    v = ctl.verdict(guards.can_jog, 1, 0)
    if v:
        return ""
    page_wide = (not ctl.connected or s.mode is not c.OperatingMode.MANUAL or not s.powered
                 or s.estop_latched or s.stop_held
                 or s.group_state in (GroupState.ERROR_STOP, GroupState.DISABLED))
    return v.reason if page_wide else ""


def why_lamp() -> Lamp:
    """The 'why the jog stopped' line."""
    lamp = Lamp()
    lamp.setObjectName("jogWhy")
    lamp.setWordWrap(True)
    return lamp
