"""The I/O page: every digital input and output of the cell, and the safety inputs.

Owns the operator's view of the status snapshot's ``digital_in`` / ``digital_out``
(16 channels each, DI1..DI16 and DO1..DO16, as the language's ``SetDO`` / ``WaitDI``
number them): a light and the configured name per channel (``cell.toml``'s ``[io]``
names on the EtherCAT cell, DI<n> / DO<n> on the simulated one), which inputs are
safety inputs (E-stop chain, enabling device, mode key switch), forcing an output
(MANUAL only: the core's ``can_set_output`` guard decides, the button's tooltip says
why not) and, on the simulated cell only, switching an input as a sensor would.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from er50hmi.hmi.context import AppContext
from er50hmi.hmi.pages.base import Page
from er50hmi.hmi.widgets import Lamp, show_verdict
from er50hmi.motion import commands as c
from er50hmi.motion import guards
from er50hmi.motion.status import Status

CHANNELS = 16


def io_names(plan: Any) -> tuple[tuple[str, ...], tuple[str, ...], dict[int, str]]:
    """(input names, output names, {input channel: safety key}) for the cell's plan:
    the EtherCAT cell's configuration where there is one, else DI<n> / DO<n>."""
    cfg = getattr(plan, "bus_config", None)
    io = getattr(cfg, "io", None)
    ins = tuple(getattr(io, "inputs", ()) or ())
    outs = tuple(getattr(io, "outputs", ()) or ())
    ins = ins if len(ins) == CHANNELS else tuple(f"DI{i}" for i in range(1, CHANNELS + 1))
    outs = outs if len(outs) == CHANNELS else tuple(f"DO{i}" for i in range(1, CHANNELS + 1))
    roles: dict[int, str] = {}
    if io is not None:
        for key, where in io.safety_inputs().items():
            for ch in (where if isinstance(where, tuple) else (where,)):
                roles[int(ch)] = key
    return ins, outs, roles


def _label(prefix: str, index: int, name: str, state: str) -> str:
    """'DI3  part present  ·  on' (the name only where it says more than 'DI3')."""
    channel = f"{prefix}{index + 1}"
    return f"{channel}  {name}  ·  {state}" if name and name != channel else \
        f"{channel}  ·  {state}"


class IoPage(Page):
    key = "io"

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(ctx, parent)
        ctl = ctx.controller
        self.simulated = getattr(ctl, "bus", "sim") == "sim"
        self.input_names, self.output_names, self.roles = io_names(ctx.plan)
        lay = QVBoxLayout(self)
        self.note = QLabel()
        self.note.setWordWrap(True)
        lay.addWidget(self.note)
        row = QHBoxLayout()
        lay.addLayout(row, 1)

        self.inputs_box = QGroupBox()
        grid_in = QGridLayout(self.inputs_box)
        self.in_lamps: list[Lamp] = []
        self.in_roles: list[QLabel] = []
        self.in_buttons: list[QPushButton] = []
        for i in range(CHANNELS):
            lamp = Lamp()
            lamp.setObjectName(f"di{i + 1}")
            role = QLabel()
            role.setObjectName(f"diRole{i + 1}")
            grid_in.addWidget(lamp, i, 0)
            grid_in.addWidget(role, i, 1)
            self.in_lamps.append(lamp)
            self.in_roles.append(role)
            if self.simulated:
                b = QPushButton()
                b.setObjectName(f"simDi{i + 1}")
                b.setCheckable(True)
                b.setFocusPolicy(Qt.FocusPolicy.NoFocus)
                b.clicked.connect(lambda on, ch=i + 1: ctl.send(c.SetInput(channel=ch, on=on)))
                grid_in.addWidget(b, i, 2)
                self.in_buttons.append(b)
        grid_in.setColumnStretch(1, 1)
        row.addWidget(self.inputs_box, 1)

        self.outputs_box = QGroupBox()
        grid_out = QGridLayout(self.outputs_box)
        self.out_lamps: list[Lamp] = []
        self.out_buttons: list[QPushButton] = []
        for i in range(CHANNELS):
            lamp = Lamp()
            lamp.setObjectName(f"do{i + 1}")
            b = QPushButton()
            b.setObjectName(f"forceDo{i + 1}")
            b.setFocusPolicy(Qt.FocusPolicy.NoFocus)
            b.clicked.connect(lambda _=False, ch=i + 1: self._force(ch))
            grid_out.addWidget(lamp, i, 0)
            grid_out.addWidget(b, i, 1)
            self.out_lamps.append(lamp)
            self.out_buttons.append(b)
        grid_out.setColumnStretch(0, 1)
        row.addWidget(self.outputs_box, 1)

        self._texts_for: tuple[int, int] | None = None
        self._verdicts_for: tuple[Any, Any] | None = None
        ctl.status_changed.connect(self._on_status)
        ctl.connection_changed.connect(lambda _c: self._on_status(ctl.status))
        self.retranslate()

    def title(self) -> str:
        return self.tr("I/O")

    def retranslate(self) -> None:
        self.inputs_box.setTitle(self.tr("Digital inputs"))
        self.outputs_box.setTitle(self.tr("Digital outputs"))
        note = self.tr("Outputs can be forced in MANUAL; in AUTOMATIC the program sets "
                       "them (SetDO). Programs wait for inputs with WaitDI.")
        if self.simulated:
            note += " " + self.tr("Simulated cell: switch an input as its sensor would.")
        self.note.setText(note)
        role_names = {"estop_chain": self.tr("E-stop chain"),
                      "enabling_device": self.tr("enabling device"),
                      "enabling_panic": self.tr("enabling device, panic"),
                      "mode_key": self.tr("mode key switch")}
        for i, label in enumerate(self.in_roles):
            key = self.roles.get(i + 1)
            label.setText(self.tr("safety: {0}").format(role_names.get(key, key)) if key else "")
        self._texts_for = self._verdicts_for = None
        self._on_status(self.ctx.controller.status)

    def _force(self, channel: int) -> None:
        st = self.ctx.controller.status
        self.ctx.controller.send(c.SetOutput(channel=channel, on=not st.output_on(channel)))

    def _on_status(self, s: Status) -> None:
        ctl = self.ctx.controller
        din, dout = s.digital_in, s.digital_out
        key = (din, dout)
        if key != self._texts_for:
            self._texts_for = key
            on_text, off_text = self.tr("on"), self.tr("off")
            for i, lamp in enumerate(self.in_lamps):
                on = bool(din >> i & 1)
                lamp.set_level("ok" if on else "off", _label("DI", i, self.input_names[i],
                                                              on_text if on else off_text))
            for i, b in enumerate(self.in_buttons):
                on = bool(din >> i & 1)
                b.setChecked(on)
                b.setText(self.tr("Set off") if on else self.tr("Set on"))
            for i, lamp in enumerate(self.out_lamps):
                on = bool(dout >> i & 1)
                lamp.set_level("ok" if on else "off", _label("DO", i, self.output_names[i],
                                                              on_text if on else off_text))
                self.out_buttons[i].setText(self.tr("Switch off") if on else
                                            self.tr("Switch on"))
        verdicts = (ctl.verdict(guards.can_set_output, False),
                    ctl.verdict(lambda st: guards.OK))
        # 32 buttons at the status rate: touched only when a verdict changes.
        if verdicts != self._verdicts_for:
            self._verdicts_for = verdicts
            for b in self.out_buttons:
                show_verdict(b, verdicts[0])
            for b in self.in_buttons:
                show_verdict(b, verdicts[1])
