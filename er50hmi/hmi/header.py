"""The strip at the top of every page: what the operator must always see.

Owns the always-visible state: connection and bus, operating mode selector,
power, group state, speed mode, program override, active tool and frame,
cycle figures, the last alarm (click: the event list) and the TCP pose; and
the banner under it when the controller is not responding, lost or never came
up, saying what to do.
"""

from __future__ import annotations

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QButtonGroup,
    QComboBox,
    QFrame,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSizePolicy,
    QWidget,
)

from er50hmi.hmi.context import AppContext
from er50hmi.hmi.controller import Connection
from er50hmi.hmi.i18n import reason_text
from er50hmi.hmi.widgets import Lamp, show_verdict
from er50hmi.motion import commands as c
from er50hmi.motion import guards
from er50hmi.motion.status import Event, GroupState, Severity, Status

_GROUP_LEVEL = {
    GroupState.DISABLED: "off", GroupState.STANDBY: "ok", GroupState.MOVING: "busy",
    GroupState.HOMING: "busy", GroupState.STOPPING: "warn", GroupState.ERROR_STOP: "error",
}


def pose_text(pose: tuple[float, ...]) -> str:
    names = ("X", "Y", "Z", "A", "B", "C")
    return "  ".join(f"{n} {v:8.2f}" for n, v in zip(names, pose, strict=False))


class Header(QFrame):
    """The status strip; emits ``alarm_clicked`` when the last alarm is clicked."""

    alarm_clicked = Signal()

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctx = ctx
        self.setObjectName("header")
        ctl = ctx.controller
        grid = QGridLayout(self)
        grid.setContentsMargins(8, 4, 8, 4)
        grid.setVerticalSpacing(2)

        self.connection = Lamp()
        self.connection.setObjectName("connectionLamp")
        self.power = Lamp()
        self.group = Lamp()
        self.mode = QComboBox()
        self.mode.setObjectName("modeSelector")
        for m in c.OperatingMode:
            self.mode.addItem(m.value, m)
        self.mode.activated.connect(self._mode_chosen)

        speed_box = QWidget()
        speed_lay = QHBoxLayout(speed_box)
        speed_lay.setContentsMargins(0, 0, 0, 0)
        speed_lay.setSpacing(0)
        self.speed_buttons: dict[c.SpeedMode, QPushButton] = {}
        self._speed_group = QButtonGroup(self)
        self._speed_group.setExclusive(True)
        for m in c.SpeedMode:
            b = QPushButton()
            b.setObjectName(f"speed{m.value}")
            b.setCheckable(True)
            b.setProperty("segment", True)
            b.clicked.connect(lambda _=False, m=m: ctl.send(c.SetSpeedMode(mode=m)))
            self._speed_group.addButton(b)
            speed_lay.addWidget(b)
            self.speed_buttons[m] = b

        self.override = QLabel()
        self.override.setObjectName("overrideValue")
        self.tool_frame = QLabel()
        self.cycle = QLabel()
        self.cycle.setObjectName("cycleFigures")
        self.tcp = QLabel()
        self.tcp.setObjectName("tcpPose")
        self.tcp.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.alarm = QPushButton()
        self.alarm.setObjectName("lastAlarm")
        self.alarm.setFlat(True)
        # Ignored: a long alarm text must not widen the window (the full text is the
        # tooltip and the event list).
        self.alarm.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        self.alarm.setMinimumWidth(120)
        self.alarm.clicked.connect(self.alarm_clicked)
        self._mode_label = QLabel()
        self._speed_label = QLabel()
        # The safety inputs where the cell maps them (hidden where none is).
        self.safety_inputs = Lamp()
        self.safety_inputs.setObjectName("safetyInputs")
        self.safety_inputs.setVisible(False)

        # Three short rows rather than two long ones: the window fits a 1280 px screen.
        rows = ([self.connection, self._mode_label, self.mode, self.power, self.group],
                [self._speed_label, speed_box, self.override, self.tool_frame,
                 self.safety_inputs],
                [self.tcp, self.cycle])
        for r, row in enumerate(rows):
            line = QHBoxLayout()
            line.setSpacing(14)
            for w in row:
                line.addWidget(w)
            if r == 0:
                line.addWidget(self.alarm, 1)
            else:
                line.addStretch(1)
            grid.addLayout(line, r, 0)

        ctl.status_changed.connect(self._on_status)
        ctl.connection_changed.connect(lambda _: self._on_status(ctl.status))
        ctl.event_arrived.connect(self._on_event)
        self.retranslate()

    def retranslate(self) -> None:
        self._mode_label.setText(self.tr("Mode"))
        self._speed_label.setText(self.tr("Speed"))
        names = {c.SpeedMode.SLOW: self.tr("Slow"), c.SpeedMode.MIDDLE: self.tr("Middle"),
                 c.SpeedMode.HIGH: self.tr("High")}
        for m, b in self.speed_buttons.items():
            b.setText(names[m])
        self.mode.setItemText(0, self.tr("MANUAL"))
        self.mode.setItemText(1, self.tr("AUTOMATIC"))
        if not self.alarm.text():
            self.alarm.setText(self.tr("No alarms"))
        self._on_status(self.ctx.controller.status)

    def _mode_chosen(self, index: int) -> None:
        mode = self.mode.itemData(index)
        ctl = self.ctx.controller
        if mode is not ctl.status.mode:
            ctl.send(c.SetMode(mode=mode))
        # Show the controller's mode until the status confirms the change.
        self._sync_mode(ctl.status)

    def _sync_mode(self, s: Status) -> None:
        i = self.mode.findData(s.mode)
        if i >= 0 and i != self.mode.currentIndex():
            self.mode.setCurrentIndex(i)

    def _on_status(self, s: Status) -> None:
        ctl = self.ctx.controller
        bus = self.tr("simulated cell") if ctl.bus == "sim" else self.tr("EtherCAT")
        conn = ctl.connection
        conn_text = {
            Connection.CONNECTING: self.tr("connecting…"),
            Connection.CONNECTED: self.tr("connected"),
            Connection.NOT_RESPONDING: self.tr("not responding"),
            Connection.LOST: self.tr("controller lost"),
            Connection.FAILED: self.tr("no controller"),
            Connection.CLOSED: self.tr("closed"),
        }[conn]
        level = {"connected": "ok", "connecting": "busy", "not_responding": "warn"}.get(
            conn.value, "error")
        self.connection.set_level(level, f"{bus}: {conn_text}")
        self.power.set_level("ok" if s.powered else "off",
                             self.tr("Power on") if s.powered else self.tr("Power off"))
        names = {GroupState.DISABLED: self.tr("Disabled"), GroupState.STANDBY: self.tr("Standby"),
                 GroupState.MOVING: self.tr("Moving"), GroupState.HOMING: self.tr("Homing"),
                 GroupState.STOPPING: self.tr("Stopping"),
                 GroupState.ERROR_STOP: self.tr("Error stop")}
        group = names[s.group_state]
        self.group.setToolTip(self.tr("Group state (PLCopen {0})").format(s.group_state.value))
        if s.estop_latched:
            group = self.tr("E-STOP")
        elif s.paused:
            group += " · " + self.tr("paused")
        self.group.set_level("error" if s.estop_latched else _GROUP_LEVEL[s.group_state], group)
        self._sync_mode(s)
        v = ctl.verdict(guards.can_set_mode,
                        c.OperatingMode.AUTOMATIC if s.mode is c.OperatingMode.MANUAL
                        else c.OperatingMode.MANUAL)
        show_verdict(self.mode, v, self.tr("Operating mode: MANUAL (250 mm/s, hold-to-run) "
                                           "or AUTOMATIC"))
        for m, b in self.speed_buttons.items():
            b.setChecked(m is s.speed_mode)
            b.setEnabled(ctl.connected)
        self.override.setText(self.tr("Override {0:.0f} %").format(s.override_percent))
        self.tool_frame.setText(self.tr("Tool {0} · Frame {1}").format(s.tool, s.frame))
        cy = s.cycle
        self.cycle.setText(self.tr("Cycle {0:.1f} ms · p99 {1:.0f} µs · overruns {2}").format(
            cy.period_us / 1000.0, cy.lateness_p99_us, cy.overruns))
        self.tcp.setText("TCP  " + pose_text(s.tcp_pose))
        self._safety(s)

    def _safety(self, s: Status) -> None:
        parts: list[str] = []
        level = "ok"
        if s.estop_chain:
            closed = s.estop_chain == "closed"
            parts.append(self.tr("E-stop chain closed") if closed else
                         self.tr("E-stop chain OPEN"))
            level = level if closed else "error"
        if s.enabling_device:
            names = {"released": self.tr("released"), "middle": self.tr("middle"),
                     "panic": self.tr("panic"), "discrepancy": self.tr("discrepancy")}
            parts.append(self.tr("Enabling {0}").format(
                names.get(s.enabling_device, s.enabling_device)))
            if s.enabling_device in ("panic", "discrepancy"):
                level = "error"
            elif s.enabling_device != "middle" and level == "ok":
                level = "warn"
        if s.mode_key:
            parts.append(self.tr("Key {0}").format(
                self.tr("MANUAL") if s.mode_key == "MANUAL" else self.tr("AUTOMATIC")))
        self.safety_inputs.setVisible(bool(parts))
        if parts:
            self.safety_inputs.set_level(level, " · ".join(parts))
            self.safety_inputs.setToolTip(self.tr(
                "The hardwired safety inputs as the controller reads them. Software is "
                "not a safety function: the cell's safety controller and the drives' STO "
                "are."))

    def _on_event(self, ev: Event) -> None:
        if ev.severity is Severity.INFO:
            return
        text = reason_text(ev.message)
        self.alarm.setText(("⚠ " if ev.severity is Severity.WARNING else "✖ ")
                           + (text.splitlines() or [""])[0][:160])
        self.alarm.setToolTip(text[:2000])
        self.alarm.setProperty("severity", ev.severity.value)
        self.alarm.style().unpolish(self.alarm)
        self.alarm.style().polish(self.alarm)


class Banner(QFrame):
    """Shown when the controller cannot be reached: says so and what to do."""

    retry = Signal()

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctx = ctx
        self.setObjectName("banner")
        lay = QHBoxLayout(self)
        lay.setContentsMargins(10, 6, 10, 6)
        self.text = QLabel()
        self.text.setWordWrap(True)
        self.text.setObjectName("bannerText")
        self.retry_button = QPushButton()
        self.retry_button.clicked.connect(self.retry)
        lay.addWidget(self.text, 1)
        lay.addWidget(self.retry_button)
        ctx.controller.connection_changed.connect(lambda _: self.refresh())
        self.refresh()

    def refresh(self) -> None:
        ctl = self.ctx.controller
        conn = ctl.connection
        self.retry_button.setText(self.tr("Reconnect"))
        self.retry_button.setVisible(conn in (Connection.LOST, Connection.FAILED))
        if conn is Connection.CONNECTED or conn is Connection.CLOSED:
            self.hide()
            return
        self.setProperty("level", "warn" if conn in (Connection.CONNECTING,
                                                       Connection.NOT_RESPONDING) else "error")
        self.style().unpolish(self)
        self.style().polish(self)
        if conn is Connection.CONNECTING:
            msg = self.tr("Connecting to the motion controller… Motion controls are "
                          "disabled until it is up.")
        elif conn is Connection.NOT_RESPONDING:
            msg = self.tr("Controller not responding: no new status from the motion process. "
                          "Motion controls are disabled; the emergency stop is still sent. "
                          "If this lasts more than a few seconds, press the emergency stop "
                          "and check the cell PC.")
        elif conn is Connection.LOST:
            msg = self.tr("Controller lost: the motion process ended ({0}). Motion has "
                          "stopped. Press Reconnect to start it again; "
                          "the robot will not move until you power on.").format(ctl.failure)
        else:
            msg = self.tr("No motion controller: {0}. Check the robot file and cell "
                          "settings, then press Reconnect.").format(reason_text(ctl.failure))
        self.text.setText(msg)
        self.show()
