"""The Settings page's drive-bus box and the guided mastering step.

Owns what the operator changes of the cell itself from the HMI: which bus the
next start uses (the simulated cell or EtherCAT through pysoem) and the network
interface, written to the cell folder's ``cell.toml`` (its ``bus`` and ``ifname``;
the same locked, atomic save with the previous file kept as ``cell.toml.bak`` as
everything else that writes it), shown read-only when ``--bus`` chose it; and, on
an EtherCAT cell, mastering: with every joint at its mechanical zero mark, the
drives' raw counts become the offsets (:mod:`er50hmi.mastering`: the same two
functions ``er50hmi master`` calls), refused unless the robot is powered off or
stands still. Every dialog is a small method a test replaces.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QComboBox,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QMessageBox,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from er50hmi.cellconfig import (
    CELL_FILE,
    IFNAME_MAX,
    CellConfigError,
    default_config,
    load_cell_config,
    save_config,
)
from er50hmi.hmi.context import AppContext
from er50hmi.hmi.widgets import show_verdict
from er50hmi.mastering import MasteringError, describe, master_cell, mastering_refusal
from er50hmi.motion import guards
from er50hmi.motion.status import Status

BUS_KEYS = ("sim", "soem")


def interface_problem(name: str) -> str:
    """'' when ``name`` is a network interface of this PC, else why not."""
    if not name:
        return "give the network interface the drives are on (ip link lists them)"
    if len(name) > IFNAME_MAX or "/" in name or name in (".", ".."):
        return f"{name!r} is not an interface name"
    if not Path("/sys/class/net", name).exists():
        return f"there is no network interface {name!r} on this PC (ip link lists them)"
    return ""


class BusBox(QGroupBox):
    """Which bus and interface the next start uses (``cell.toml``)."""

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctx = ctx
        lay = QVBoxLayout(self)
        row = QHBoxLayout()
        self.bus = QComboBox()
        self.bus.setObjectName("busSelector")
        for key in BUS_KEYS:
            self.bus.addItem("", key)
        self.bus.setCurrentIndex(max(0, self.bus.findData(ctx.controller.bus)))
        self.bus.currentIndexChanged.connect(lambda _i: self._sync())
        self.ifname_label = QLabel()
        self.ifname = QLineEdit()
        self.ifname.setObjectName("busInterface")
        self.ifname.setMaxLength(IFNAME_MAX)
        self.ifname.setText(self._current_ifname())
        self.ifname.textChanged.connect(lambda _t: self._sync())
        row.addWidget(self.bus, 1)
        row.addWidget(self.ifname_label)
        row.addWidget(self.ifname)
        lay.addLayout(row)
        self.save = QPushButton()
        self.save.setObjectName("saveBus")
        self.save.clicked.connect(self.save_choice)
        lay.addWidget(self.save, 0, Qt.AlignmentFlag.AlignLeft)
        self.note = QLabel()
        self.note.setWordWrap(True)
        self.note.setObjectName("busNote")
        lay.addWidget(self.note)
        self.message = ""
        fixed = ctx.bus_from_command_line
        for w in (self.bus, self.ifname, self.save):
            w.setEnabled(not fixed)
        self.retranslate()

    def _current_ifname(self) -> str:
        cfg = getattr(self.ctx.plan, "bus_config", None)
        if cfg is not None:
            return str(cfg.ifname)
        try:
            cfg = self._stored()
        except CellConfigError:
            return ""
        return cfg.ifname if cfg is not None else ""

    def _stored(self) -> Any:
        m = self.ctx.robot.model
        return load_cell_config(self.ctx.cell_folder.path, m.gear_ratio,
                                m.encoder_counts_per_rev)

    def retranslate(self) -> None:
        self.setTitle(self.tr("Drive bus"))
        self.bus.setItemText(0, self.tr("Simulated cell (sim)"))
        self.bus.setItemText(1, self.tr("EtherCAT through pysoem (soem)"))
        self.ifname_label.setText(self.tr("Interface"))
        self.ifname.setPlaceholderText(self.tr("e.g. eth1"))
        self.save.setText(self.tr("Use from the next start"))
        self._sync()

    def _sync(self) -> None:
        ethercat = self.bus.currentData() == "soem"
        fixed = self.ctx.bus_from_command_line
        self.ifname.setEnabled(ethercat and not fixed)
        now = self.tr("Now: {0}.").format(
            self.tr("the simulated cell") if self.ctx.controller.bus == "sim" else
            self.tr("EtherCAT on {0}").format(self._current_ifname() or "?"))
        if fixed:
            text = now + " " + self.tr("Chosen on the command line (--bus); start er50hmi "
                                       "without --bus to choose it here.")
            self.bus.setToolTip(text)
        else:
            self.bus.setToolTip(self.tr("The drive bus the motion controller uses"))
            text = now + " " + self.tr(
                "Saved in the cell folder's {0}; applies at the next start. EtherCAT needs "
                "the privileges for raw sockets (root, or CAP_NET_RAW and CAP_NET_ADMIN: "
                "docs/fieldbus.md, Commissioning).").format(CELL_FILE)
        if self.message:
            text += "\n" + self.message
        self.note.setText(text)

    def save_choice(self) -> str:
        """Write the chosen bus and interface to ``cell.toml``; '' when saved, else why
        not (shown under the box either way)."""
        bus = str(self.bus.currentData())
        ifname = self.ifname.text().strip()
        why = interface_problem(ifname) if bus == "soem" else ""
        if not why:
            try:
                m = self.ctx.robot.model
                cfg = self._stored() or default_config(m.gear_ratio, m.encoder_counts_per_rev)
                cfg = dataclasses.replace(cfg, bus=bus, ifname=ifname if bus == "soem"
                                          else cfg.ifname)
                saved = save_config(self.ctx.cell_folder.path, cfg)
            except CellConfigError as exc:
                why = self.tr("{0}: fix the file first").format(exc)
            except OSError as exc:
                why = self.tr("cannot save: {0}").format(exc)
            else:
                self.message = self.tr("Saved {0}: {1} from the next start.").format(
                    saved.path, self.bus.currentText())
                self._sync()
                return ""
        self.message = why
        self._sync()
        return why


class MasteringBox(QGroupBox):
    """The guided mastering step of an EtherCAT cell."""

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctx = ctx
        lay = QVBoxLayout(self)
        self.help = QLabel()
        self.help.setWordWrap(True)
        lay.addWidget(self.help)
        self.offsets = QLabel()
        self.offsets.setObjectName("masteringOffsets")
        self.offsets.setProperty("readout", True)
        lay.addWidget(self.offsets)
        self.record = QPushButton()
        self.record.setObjectName("recordOffsets")
        self.record.clicked.connect(self._record_clicked)
        lay.addWidget(self.record, 0, Qt.AlignmentFlag.AlignLeft)
        self.result = QLabel()
        self.result.setWordWrap(True)
        self.result.setObjectName("masteringResult")
        self.result.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        lay.addWidget(self.result)
        ctx.controller.status_changed.connect(self._on_status)
        ctx.controller.connection_changed.connect(lambda _c: self._on_status(
            ctx.controller.status))
        self.retranslate()

    @property
    def config(self) -> Any:
        return getattr(self.ctx.plan, "bus_config", None)

    def retranslate(self) -> None:
        self.setTitle(self.tr("Mastering"))
        self.help.setText(self.tr(
            "Bring every joint to its mechanical zero mark (jog slowly), then record: the "
            "drives' counts there become the offsets that make the joints zero. Allowed "
            "powered off or at standstill. The bus reads the offsets when it starts: "
            "reconnect after mastering."))
        self.record.setText(self.tr("Record offsets at the zero marks…"))
        cfg = self.config
        if cfg is not None:
            self.offsets.setText(self.tr("Offsets now (counts): {0}").format(
                "  ".join(f"J{i + 1} {o}" for i, o in enumerate(cfg.offsets))))
        self._on_status(self.ctx.controller.status)

    def _on_status(self, s: Status) -> None:
        why = mastering_refusal(s)
        verdict = self.ctx.controller.verdict(
            lambda st: guards.OK if not why else guards.Verdict(False, why))
        show_verdict(self.record, verdict)

    def confirm(self, text: str) -> bool:
        """Ask before recording (a test replaces it)."""
        answer = QMessageBox.question(self, self.tr("Mastering"), text)
        return answer == QMessageBox.StandardButton.Yes

    def _record_clicked(self) -> None:
        st = self.ctx.controller.status
        joints = "  ".join(f"J{i + 1} {v:+.3f}°" for i, v in enumerate(st.joints_deg))
        if not self.confirm(self.tr(
                "Is every joint at its mechanical zero mark? The joints read now:\n{0}\n"
                "Their offsets are replaced (the old file is kept as {1}.bak).").format(
                    joints, CELL_FILE)):
            return
        self.record_now()

    def record_now(self) -> str:
        """Master with the latest status; the lines shown (or the refusal)."""
        cfg = self.config
        st = self.ctx.controller.status
        if cfg is None:
            text = self.tr("mastering is for an EtherCAT cell")
        else:
            try:
                saved = master_cell(st, self.ctx.robot, cfg, os.fspath(
                    self.ctx.cell_folder.path))
            except (MasteringError, OSError) as exc:
                text = str(exc)
            else:
                self.ctx.plan.bus_config = cfg.with_offsets(saved.new)
                text = "\n".join(describe(saved, st.joints_deg)) + "\n" + self.tr(
                    "Reconnect (or restart er50hmi) for the bus to use them.")
                self.retranslate()
        self.result.setText(text)
        return text
