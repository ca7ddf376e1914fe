"""The Jog (joint) page: J1..J6 hold-to-run jog, continuous or by steps.

Owns the joint jog controls (a minus and a plus HoldButton per axis, enabled from
the guards' verdicts), each axis' PLCopen state light, its actual and commanded
position, and a bar showing where it stands inside its range (red near a limit).
Every end of a press ends the jog (:mod:`er50hmi.hmi.widgets`, the window's focus
handling, the lease for a stalled GUI); :mod:`er50hmi.hmi.jogpanel` says why the
last jog stopped. In AUTOMATIC the page is locked, with the guards' reason shown.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QEvent, QRectF, QSize, Qt
from PySide6.QtGui import QColor, QFont, QPainter, QPen
from PySide6.QtWidgets import (
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QSizePolicy,
    QVBoxLayout,
    QWidget,
)

from er50hmi.hmi.context import AppContext
from er50hmi.hmi.i18n import reason_text
from er50hmi.hmi.jogpanel import (
    KEYS_SETTING,
    REFRESH_MS,
    EndCause,
    JogSession,
    KeyJog,
    SpeedModeBar,
    StepBar,
    Throttle,
    apply_verdict,
    page_lock,
    set_text,
    set_tip,
    why_lamp,
)
from er50hmi.hmi.pages.base import Page
from er50hmi.hmi.widgets import HoldButton, Lamp
from er50hmi.motion import commands as c
from er50hmi.motion import guards
from er50hmi.motion.status import AxisState, Status

AXES = (1, 2, 3, 4, 5, 6)
# The bar turns red this close to a range limit (deg).
NEAR_LIMIT_DEG = 5.0

# Short names beside the lights (the PLCopen name is the tooltip).
_SHORT = {
    AxisState.DISABLED: "Disabled", AxisState.STANDSTILL: "Standstill",
    AxisState.HOMING: "Homing", AxisState.DISCRETE_MOTION: "Discrete",
    AxisState.CONTINUOUS_MOTION: "Continuous", AxisState.STOPPING: "Stopping",
    AxisState.ERROR_STOP: "Error"}
_LAMP_LEVEL = {
    AxisState.DISABLED: "off", AxisState.STANDSTILL: "ok", AxisState.HOMING: "busy",
    AxisState.DISCRETE_MOTION: "busy", AxisState.CONTINUOUS_MOTION: "busy",
    AxisState.STOPPING: "warn", AxisState.ERROR_STOP: "error"}


def jog_name(axis: int, direction: int) -> str:
    """The jog's name, as in the ``jog/keys`` setting: "J1+", "J3-"."""
    return f"J{axis}{'+' if direction > 0 else '-'}"


class RangeBar(QWidget):
    """Where a joint stands in its range: the range as a trough, the actual position as a
    marker (red within NEAR_LIMIT_DEG of a limit), the commanded one as a thin line."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.lo, self.hi = -180.0, 180.0
        self.act = self.cmd = 0.0
        self.setMinimumSize(150, 34)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)

    def sizeHint(self) -> QSize:
        return QSize(220, 34)

    @property
    def near_limit(self) -> bool:
        return min(self.act - self.lo, self.hi - self.act) < NEAR_LIMIT_DEG

    def set_values(self, lo: float, hi: float, act: float, cmd: float) -> None:
        if (lo, hi, act, cmd) != (self.lo, self.hi, self.act, self.cmd):
            self.lo, self.hi, self.act, self.cmd = lo, hi, act, cmd
            self.update()

    def _x(self, v: float, left: float, width: float) -> float:
        span = self.hi - self.lo
        f = 0.5 if span <= 0 else (v - self.lo) / span
        return left + width * min(1.0, max(0.0, f))

    def paintEvent(self, e: QEvent) -> None:  # type: ignore[override]
        p = QPainter(self)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        w, h = float(self.width()), float(self.height())
        left, width = 4.0, w - 8.0
        top, bar_h = 3.0, 12.0
        p.setPen(QPen(QColor("#9aa4ae"), 1))
        p.setBrush(QColor("#e4e7eb"))
        p.drawRoundedRect(QRectF(left, top, width, bar_h), 3, 3)
        # The zones near each limit, tinted: the operator sees where red begins.
        p.setPen(Qt.PenStyle.NoPen)
        p.setBrush(QColor("#f4c7c3"))
        zl = self._x(self.lo + NEAR_LIMIT_DEG, left, width) - left
        p.drawRect(QRectF(left + 1, top + 1, max(0.0, zl - 1), bar_h - 2))
        zr = self._x(self.hi - NEAR_LIMIT_DEG, left, width)
        p.drawRect(QRectF(zr, top + 1, max(0.0, left + width - zr - 1), bar_h - 2))
        if self.lo < 0 < self.hi:
            x0 = self._x(0.0, left, width)
            p.setPen(QPen(QColor("#6b7580"), 1))
            p.drawLine(int(x0), int(top), int(x0), int(top + bar_h))
        xc = self._x(self.cmd, left, width)
        p.setPen(QPen(QColor("#1f2a36"), 1))
        p.drawLine(int(xc), int(top - 2), int(xc), int(top + bar_h + 2))
        xa = self._x(self.act, left, width)
        p.setPen(QPen(QColor("#ffffff"), 1))
        p.setBrush(QColor("#d03030") if self.near_limit else QColor("#2f7fd0"))
        p.drawRoundedRect(QRectF(xa - 4, top - 1, 8, bar_h + 2), 2, 2)
        f = QFont(self.font())
        f.setPointSizeF(max(7.0, f.pointSizeF() * 0.75))
        p.setFont(f)
        p.setPen(QColor("#4a525b"))
        text_rect = QRectF(left, top + bar_h + 1, width, h - top - bar_h - 1)
        p.drawText(text_rect, Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignTop,
                   f"{self.lo:g}")
        p.drawText(text_rect, Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignTop,
                   f"{self.hi:g}")
        p.end()


class JointJogPage(Page):
    key = "jog-joint"

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(ctx, parent)
        ctl = ctx.controller
        self.session = JogSession(ctl, self)
        self.end_cause = EndCause(self)
        robot = ctx.plan.robot
        self._lo = tuple(float(v) for v in robot.min_deg)
        self._hi = tuple(float(v) for v in robot.max_deg)

        outer = QVBoxLayout(self)
        outer.setContentsMargins(12, 10, 12, 10)
        outer.setSpacing(8)
        top = QHBoxLayout()
        top.setSpacing(18)
        self.speed = SpeedModeBar(ctl)
        self.steps = StepBar("deg")
        self.steps.changed.connect(lambda: self.refresh(ctl.status))
        top.addWidget(self.speed)
        top.addWidget(self.steps)
        top.addStretch(1)
        outer.addLayout(top)

        self.lock = QLabel()
        self.lock.setObjectName("jogLock")
        self.lock.setProperty("warning", "true")
        self.lock.setWordWrap(True)
        self.lock.hide()

        self.box = QGroupBox()
        grid = QGridLayout(self.box)
        grid.setContentsMargins(10, 14, 10, 8)
        grid.setHorizontalSpacing(8)
        grid.setVerticalSpacing(6)
        self._head: list[QLabel] = []
        for col, align in ((2, Qt.AlignmentFlag.AlignCenter), (4, Qt.AlignmentFlag.AlignRight),
                           (5, Qt.AlignmentFlag.AlignRight), (6, Qt.AlignmentFlag.AlignLeft)):
            lab = QLabel()
            lab.setStyleSheet("color: #4a525b; font-size: 10pt;")
            grid.addWidget(lab, 0, col, align)
            self._head.append(lab)
        self.buttons: dict[tuple[int, int], HoldButton] = {}
        self.actual: dict[int, QLabel] = {}
        self.commanded: dict[int, QLabel] = {}
        self.bars: dict[int, RangeBar] = {}
        self.lamps: dict[int, Lamp] = {}
        self._names: dict[int, QLabel] = {}
        mono_w = self.fontMetrics().horizontalAdvance("-888.888°") + 24
        for axis in AXES:
            row = axis
            name = QLabel(f"J{axis}")
            name.setStyleSheet("font-weight: bold; font-size: 13pt;")
            self._names[axis] = name
            grid.addWidget(name, row, 0)
            for col, direction in ((1, -1), (3, 1)):
                b = HoldButton(f"J{axis} {'−' if direction < 0 else '+'}")
                b.setObjectName(f"jog{jog_name(axis, direction)}")
                b.setProperty("jog", "true")
                b.hold_started.connect(
                    lambda a=axis, d=direction, b=b: self._press(a, d, b))
                b.hold_ended.connect(
                    lambda b=b: self.session.release(b, self.end_cause.take(b)))
                self.end_cause.watch(b)
                self.buttons[(axis, direction)] = b
                grid.addWidget(b, row, col)
            bar = RangeBar()
            self.bars[axis] = bar
            grid.addWidget(bar, row, 2)
            act = QLabel("0.000°")
            act.setProperty("readout", "true")
            act.setObjectName(f"actualJ{axis}")
            act.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
            act.setMinimumWidth(mono_w)
            self.actual[axis] = act
            grid.addWidget(act, row, 4)
            cmd = QLabel("0.000°")
            cmd.setProperty("readout", "true")
            cmd.setObjectName(f"commandedJ{axis}")
            cmd.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
            cmd.setStyleSheet("color: #4a525b;")
            cmd.setMinimumWidth(mono_w)
            self.commanded[axis] = cmd
            grid.addWidget(cmd, row, 5)
            lamp = Lamp()
            lamp.setObjectName(f"stateJ{axis}")
            lamp.setMinimumWidth(self.fontMetrics().horizontalAdvance("Continuous") + 30)
            self.lamps[axis] = lamp
            grid.addWidget(lamp, row, 6)
        grid.setColumnStretch(2, 1)
        outer.addWidget(self.box)
        outer.addWidget(self.lock)

        self.why = why_lamp()
        self.session.changed.connect(self._show_why)
        outer.addWidget(self.why)
        self.keys_hint = QLabel()
        self.keys_hint.setStyleSheet("color: #4a525b; font-size: 10pt;")
        self.keys_hint.setWordWrap(True)
        outer.addWidget(self.keys_hint)
        outer.addStretch(1)

        names = [jog_name(a, d) for a in AXES for d in (-1, 1)]
        self.keyjog = KeyJog(self, ctx.settings, names, self._key_start, self._key_end)
        ctx.hub.settings_changed.connect(self._settings_changed)
        self._throttle = Throttle(REFRESH_MS, lambda: self.refresh(ctl.status), self)
        ctl.status_changed.connect(lambda _s: self.isVisible() and self._throttle.poke())
        ctl.connection_changed.connect(lambda _: self.refresh(ctl.status))
        self.retranslate()

    # ---- texts ------------------------------------------------------------------------------
    def title(self) -> str:
        return self.tr("Jog (joint)")

    def retranslate(self) -> None:
        self._texts: dict[object, str] = {}   # translated per-status strings, by key
        self.speed.retranslate()
        self.steps.retranslate()
        self.box.setTitle(self.tr("Joints"))
        for lab, text in zip(self._head, (self.tr("Position in range (deg)"), self.tr("Actual"),
                                          self.tr("Commanded"), self.tr("State")), strict=True):
            lab.setText(text)
        self._keys_text()
        self._show_why()
        self.refresh(self.ctx.controller.status)

    def _keys_text(self) -> None:
        bound = [f"{n} = {self.keyjog.key_for(n)}" for n in self.keyjog.names
                 if self.keyjog.key_for(n)]
        self.keys_hint.setText(self.tr("Keyboard jog: {0} (hold the key)").format(
            ", ".join(bound)) if bound else "")
        self.keys_hint.setVisible(bool(bound))

    def _show_why(self) -> None:
        self.why.set_level(self.session.level, self.tr("Last jog: {0}").format(
            self.session.text))

    # ---- jogging ----------------------------------------------------------------------------
    def _command(self, axis: int, direction: int) -> c.Command:
        step = self.steps.step
        if step is None:
            return c.JogJoint(axis=axis, direction=direction)
        return c.JogJointStep(axis=axis, direction=direction, step_deg=step)

    def _press(self, axis: int, direction: int, source: object) -> None:
        self.session.press(jog_name(axis, direction), self._command(axis, direction), source)

    def _key_start(self, name: str, token: object) -> None:
        axis, direction = int(name[1]), (1 if name[2] == "+" else -1)
        b = self.buttons[(axis, direction)]
        self.refresh(self.ctx.controller.status)   # judged on the latest status, not 33 ms ago
        if not b.isEnabled() or self.session.holding:
            return   # the same rules as the button (its tooltip says why)
        b.setDown(True)
        self._press(axis, direction, token)

    def _key_end(self, token: object) -> None:
        name = getattr(token, "name", "")
        if token is self.session.source:
            self.session.release(token, self.tr("key released"))
        for (axis, direction), b in self.buttons.items():
            if jog_name(axis, direction) == name and not b.holding:
                b.setDown(False)

    def release_holds(self) -> None:
        # The window lost focus, a dialog opened, the page changed: say so on the line.
        self.session.cause = self.tr("focus left the page (other window, dialog, page change)")
        try:
            self.keyjog.end_all()
            super().release_holds()
            self.session.release_all(self.session.cause)
        finally:
            self.session.cause = ""

    def _settings_changed(self, key: str) -> None:
        if key == KEYS_SETTING:
            self.keyjog.reload()
            self._keys_text()

    def showEvent(self, e: QEvent) -> None:  # type: ignore[override]
        super().showEvent(e)  # type: ignore[arg-type]
        self.keyjog.set_active(True)
        self.refresh(self.ctx.controller.status)

    def hideEvent(self, e: QEvent) -> None:  # type: ignore[override]
        self.keyjog.set_active(False)
        self.session.release_all(self.tr("the page was left"))
        super().hideEvent(e)  # type: ignore[arg-type]

    # ---- the status -------------------------------------------------------------------------
    def _ranges(self, s: Status) -> tuple[tuple[float, ...], tuple[float, ...]]:
        if len(s.joint_min_deg) == 6 and len(s.joint_max_deg) == 6:
            return s.joint_min_deg, s.joint_max_deg
        return self._lo, self._hi

    def refresh(self, s: Status) -> None:
        if not self.isVisible():
            return   # showEvent catches up; a hidden page costs the GUI thread nothing
        ctl = self.ctx.controller
        lo, hi = self._ranges(s)
        for axis in AXES:
            i = axis - 1
            set_text(self.actual[axis], f"{s.joints_deg[i]:.3f}°")
            set_text(self.commanded[axis], f"{s.cmd_joints_deg[i]:.3f}°")
            self.bars[axis].set_values(lo[i], hi[i], s.joints_deg[i], s.cmd_joints_deg[i])
            set_tip(self.bars[axis], self._cached(
                ("range", axis, lo[i], hi[i]),
                lambda a=axis, lo_=lo[i], hi_=hi[i]: self.tr(
                    "J{0}: range {1:g} … {2:g} deg").format(a, lo_, hi_)))
            st = s.axis_states[i] if i < len(s.axis_states) else AxisState.DISABLED
            lamp = self.lamps[axis]
            lamp.set_level(_LAMP_LEVEL.get(st, "off"), self._state_text(st))
            set_tip(lamp, self._cached(("state", axis, st), lambda a=axis, st_=st: self.tr(
                "J{0} PLCopen state: {1}").format(a, st_.value)))
        step = self.steps.step
        for (axis, direction), b in self.buttons.items():
            name = jog_name(axis, direction)
            if b.holding or (self.session.holding and self.session.label == name):
                continue   # re-judging the held button (or key) would end its press
            if self.session.paused_step(name):
                apply_verdict(b, ctl.verdict(guards.can_resume),
                             self.tr("Press and hold to finish the paused step"))
                continue
            v = (ctl.verdict(guards.can_jog, axis, direction) if step is None
                 else ctl.verdict(guards.can_jog_step, axis, direction, step))
            apply_verdict(b, v, self._cached((axis, direction, step),
                                             lambda a=axis, d=direction, st_=step:
                                             self._tip(a, d, st_)))
        self._show_lock(s)

    def _cached(self, key: object, make: Callable[..., str]) -> str:
        """A translated string built once per language (refresh runs on every status)."""
        text = self._texts.get(key)
        if text is None:
            text = self._texts[key] = make()
        return text

    def _state_text(self, st: AxisState) -> str:
        return self._cached(st, lambda: self._state_name(st))

    def _state_name(self, st: AxisState) -> str:
        names = {"Disabled": self.tr("Disabled"), "Standstill": self.tr("Standstill"),
                 "Homing": self.tr("Homing"), "Discrete": self.tr("Discrete"),
                 "Continuous": self.tr("Continuous"), "Stopping": self.tr("Stopping"),
                 "Error": self.tr("Error")}
        return names[_SHORT[st]]

    def _tip(self, axis: int, direction: int, step: float | None) -> str:
        sign = "+" if direction > 0 else "−"
        if step is None:
            return self.tr("Hold to jog J{0} {1}; release stops").format(axis, sign)
        return self.tr("Hold to move J{0} by {1}{2} deg; release stops").format(
            axis, sign, f"{step:g}")

    def _show_lock(self, s: Status) -> None:
        """A page-wide reason when no jog can start (AUTOMATIC, power, e-stop, link)."""
        why = page_lock(self.ctx.controller, s)
        if why:
            text = reason_text(why)
            if s.mode is c.OperatingMode.AUTOMATIC:
                text = self.tr("AUTOMATIC: jog is refused ({0})").format(text)
            set_text(self.lock, self.tr("Jog locked: {0}").format(text))
        self.lock.setVisible(bool(why))
