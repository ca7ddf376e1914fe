"""Running a program from the HMI: the runner around the executor, and its panel.

Owns :class:`ProgramRunner` (one :class:`~er50hmi.program.executor.Executor` at
a time, for the document it was made from; the executor's callbacks come from
its own thread and are forwarded to the GUI thread with ``controller.post``,
then emitted as Qt signals) and :class:`RunPanel` (Run, Step, Resume, Run from
cursor, Pause, Stop, Reset; the override slider; the status pane).

Hold-to-run (MANUAL): Run, Step, Resume and Run from cursor are
:class:`~er50hmi.hmi.widgets.HoldButton` s. A press takes the lease
(``controller.press_hold``); the action is sent as soon as the worker shows the
lease alive (the executor refuses a MANUAL motion without it); the release ends
the lease at once (``controller.release_hold``) and the worker pauses the
motion on its path, which the executor reports as Paused. In AUTOMATIC the same
buttons act on a click. A held button is never disabled by a verdict refresh
(that would end the hold).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QObject, Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QFormLayout,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QProgressBar,
    QPushButton,
    QSizePolicy,
    QSlider,
    QVBoxLayout,
    QWidget,
)

from er50hmi.hmi.controller import CellController
from er50hmi.hmi.document import ProgramDocument
from er50hmi.hmi.i18n import reason_text
from er50hmi.hmi.widgets import HoldButton, Lamp
from er50hmi.motion import commands as c
from er50hmi.motion import guards
from er50hmi.motion.guards import Verdict
from er50hmi.motion.status import GroupState, Status
from er50hmi.program.executor import Executor, ExecutorStatus, RunState
from er50hmi.program.model import CompileResult, Program

ACTIVE_STATES = (RunState.RUNNING, RunState.STEPPING, RunState.PAUSED)
_LEASE_REFUSAL = "hold the enabling (hold-to-run) switch"


class ProgramRunner(QObject):
    """The executor of the program being run, seen from the GUI thread."""

    status_changed = Signal(object)   # ExecutorStatus or None
    stepped = Signal(int, int)        # step index, line
    notice = Signal(int, str)         # line, text

    def __init__(self, controller: CellController, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.controller = controller
        self.executor: Executor | None = None
        self.document: ProgramDocument | None = None
        self.source = ""                 # the text the executor's program was compiled from
        self.last: ExecutorStatus | None = None

    @property
    def state(self) -> RunState:
        return self.executor.state if self.executor is not None else RunState.IDLE

    @property
    def active(self) -> bool:
        return self.state in ACTIVE_STATES

    def busy_elsewhere(self, doc: ProgramDocument | None) -> str:
        """Why ``doc`` cannot be run now because another program is active ("" if not)."""
        if self.active and self.document is not None and self.document is not doc:
            return (f"{self.document.name} is {self.state.value.lower()}: stop it before "
                    f"running another program")
        return ""

    def prepare(self, doc: ProgramDocument, result: CompileResult, source: str) -> Verdict:
        """An executor for ``doc``'s compiled program (a new one when the text changed)."""
        why = self.busy_elsewhere(doc)
        if why:
            return Verdict(False, why)
        cell = self.controller.cell
        if cell is None:
            return self.controller.verdict(guards.can_move)
        if not result.ok or result.program is None:
            first = result.errors[0] if result.errors else None
            where = f" (line {first.line}: {first.message})" if first else ""
            return Verdict(False, f"the program has errors: fix them first{where}")
        ex = self.executor
        if (ex is not None and self.document is doc and self.source is source
                and ex.cell is cell):
            return guards.OK
        if ex is not None and ex.state in ACTIVE_STATES:
            return Verdict(False, f"{self.document.name if self.document else 'the program'} "
                                  f"is {ex.state.value.lower()}: stop it first")
        ex = Executor(cell, result.program)
        ex.on_change = self._from_thread(ex, self._changed)
        ex.on_step = self._from_thread(ex, self._stepped)
        ex.on_notice = self._from_thread(ex, self._noticed)
        self._install(ex, doc, source)
        return guards.OK

    def _install(self, ex: Executor, doc: ProgramDocument, source: str) -> None:
        old = self.executor
        if old is not None:
            old.on_change = old.on_step = old.on_notice = None
        self.executor, self.document, self.source = ex, doc, source
        self.last = ex.status()
        self.status_changed.emit(self.last)

    def forget(self, doc: ProgramDocument) -> None:
        """``doc`` was closed: drop its (inactive) executor."""
        if self.document is doc and not self.active:
            if self.executor is not None:
                self.executor.on_change = self.executor.on_step = None
                self.executor.on_notice = None
            self.executor, self.document, self.source, self.last = None, None, "", None
            self.status_changed.emit(None)

    @property
    def program(self) -> Program | None:
        return self.executor.program if self.executor is not None else None

    def _from_thread(self, ex: Executor, fn: Callable[..., None]) -> Callable[..., None]:
        """A callback for ``ex``'s thread: run ``fn`` in the GUI thread, unless ``ex`` has
        been replaced meanwhile (a late status of an old run must not show)."""
        post = self.controller.post

        def in_gui(args: tuple[Any, ...]) -> None:
            if self.executor is ex:
                fn(*args)

        def forward(*args: Any) -> None:
            post(lambda: in_gui(args))
        return forward

    def _changed(self, st: ExecutorStatus) -> None:
        self.last = st
        self.status_changed.emit(st)

    def _stepped(self, index: int, line: int) -> None:
        # on_change comes with state changes only: a new statement refreshes the status.
        if self.executor is not None:
            self._changed(self.executor.status())
        self.stepped.emit(index, line)

    def _noticed(self, line: int, text: str) -> None:
        self.notice.emit(line, text)

    # ---- verdicts and actions ----------------------------------------------------------
    def verdict(self, action: str, line: int = 0, for_button: bool = False) -> Verdict:
        """The executor's verdict on ``action``; ``for_button``: in MANUAL the missing
        lease does not count (pressing the button is what brings it)."""
        ex = self.executor
        if ex is None:
            return Verdict(False, "compile the program first")
        fn = {"run": ex.can_run, "step": ex.can_step, "resume": ex.can_resume,
              "pause": ex.can_pause, "stop": ex.can_stop, "reset": ex.can_reset}.get(action)
        v = ex.can_run_from(line) if action == "run_from" else fn() if fn else Verdict(
            False, f"unknown action {action}")
        if not v and for_button and _LEASE_REFUSAL in v.reason:
            return guards.OK
        return v

    def act(self, action: str, line: int = 0) -> Verdict:
        ex = self.executor
        if ex is None:
            return Verdict(False, "compile the program first")
        if action == "run":
            return ex.run()
        if action == "run_start":
            return ex.run(from_start=True)
        if action == "run_from":
            return ex.run_from(line)
        fn = {"step": ex.step, "resume": ex.resume, "pause": ex.pause, "stop": ex.stop,
              "reset": ex.reset}.get(action)
        return fn() if fn else Verdict(False, f"unknown action {action}")

    def set_breakpoints(self, lines: tuple[int, ...]) -> None:
        ex = self.executor
        if ex is None:
            return
        valid = {s.line for s in ex.program.steps}
        ex.set_breakpoints([ln for ln in lines if ln in valid])


class RunPanel(QWidget):
    """Run controls, override slider and the status pane (the page wires the actions)."""

    # (action, button) when a control is pressed (MANUAL press / AUTOMATIC click)
    action_pressed = Signal(str, object)
    action_released = Signal(str, object)

    def __init__(self, controller: CellController, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.controller = controller
        outer = QHBoxLayout(self)
        outer.setContentsMargins(0, 0, 0, 0)
        outer.setSpacing(8)
        left = QVBoxLayout()
        left.setSpacing(6)

        self.compile = QPushButton()
        self.compile.setObjectName("compile")
        self.run = HoldButton()
        self.step = HoldButton()
        self.resume = HoldButton()
        self.run_from = HoldButton()
        self.pause = QPushButton()
        self.stop = QPushButton()
        self.reset = QPushButton()
        self.holds: dict[str, HoldButton] = {"run": self.run, "step": self.step,
                                             "resume": self.resume, "run_from": self.run_from}
        for key, b in self.holds.items():
            b.setObjectName(f"prog-{key}")
            # The press in both modes (as the window's Home): in MANUAL it starts the
            # hold, in AUTOMATIC it is the click (HoldButton ends its press before
            # QPushButton would emit clicked).
            b.hold_started.connect(lambda k=key, b=b: self.action_pressed.emit(k, b))
            b.hold_ended.connect(lambda k=key, b=b: self.action_released.emit(k, b))
        for key, b in (("pause", self.pause), ("stop", self.stop), ("reset", self.reset)):
            b.setObjectName(f"prog-{key}")
        # Pause and Stop act on the press: a stop must not wait for the release.
        self.pause.pressed.connect(lambda: self.action_pressed.emit("pause", self.pause))
        self.stop.pressed.connect(lambda: self.action_pressed.emit("stop", self.stop))
        self.reset.clicked.connect(lambda: self.action_pressed.emit("reset", self.reset))
        self.compile.clicked.connect(lambda: self.action_pressed.emit("compile", self.compile))

        grid = QGridLayout()
        grid.setSpacing(6)
        order = [self.run, self.step, self.resume, self.run_from,
                 self.pause, self.stop, self.compile, self.reset]
        for i, b in enumerate(order):
            b.setMinimumHeight(34)
            b.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)
            grid.addWidget(b, i // 3, i % 3)
        self.run.setStyleSheet("QPushButton{font-weight:bold}")
        left.addLayout(grid)

        over = QHBoxLayout()
        self.override_label = QLabel()
        self.override = QSlider(Qt.Orientation.Horizontal)
        self.override.setObjectName("override")
        self.override.setRange(1, 100)
        self.override.setValue(100)
        self.override.setPageStep(10)
        self.override_value = QLabel("100 %")
        self.override_value.setMinimumWidth(52)
        self.override_value.setProperty("readout", True)
        over.addWidget(self.override_label)
        over.addWidget(self.override, 1)
        over.addWidget(self.override_value)
        left.addLayout(over)
        left.addStretch(1)
        outer.addLayout(left, 3)
        self._override_timer = QTimer(self)
        self._override_timer.setSingleShot(True)
        self._override_timer.setInterval(80)
        self._override_timer.timeout.connect(self._send_override)
        self.override.valueChanged.connect(self._override_moved)

        self.box = QGroupBox()
        form = QFormLayout(self.box)
        form.setContentsMargins(8, 6, 8, 6)
        form.setVerticalSpacing(3)
        self.state = Lamp()
        self.state.setObjectName("programState")
        self.line = QLabel()
        self.line.setObjectName("programLine")
        self.statement = QLabel()
        self.statement.setObjectName("programStatement")
        self.statement.setProperty("readout", True)
        self.statement.setStyleSheet("font-size:10pt")
        self.statement.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.progress = QProgressBar()
        self.progress.setRange(0, 1000)
        self.progress.setTextVisible(True)
        self.progress.setMaximumHeight(18)
        self.group = QLabel()
        self.mode = QLabel()
        self.tool = QLabel()
        self.message = QLabel()
        self.message.setObjectName("programMessage")
        self.message.setWordWrap(True)
        self.message.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        robot_row = QWidget()
        rl = QHBoxLayout(robot_row)
        rl.setContentsMargins(0, 0, 0, 0)
        rl.setSpacing(10)
        for w in (self.group, self.mode, self.tool):
            rl.addWidget(w)
        rl.addStretch(1)
        self._labels: list[QLabel] = []
        for w in (self.state, self.line, self.statement, self.progress, robot_row,
                  self.message):
            lab = QLabel()
            self._labels.append(lab)
            form.addRow(lab, w)
        outer.addWidget(self.box, 2)
        self.retranslate()
        self.show_state(None, "")

    def retranslate(self) -> None:
        self.compile.setText(self.tr("Compile"))
        self.pause.setText(self.tr("Pause"))
        self.stop.setText(self.tr("Stop"))
        self.reset.setText(self.tr("Reset program"))
        self.override_label.setText(self.tr("Override"))
        self.box.setTitle(self.tr("Program status"))
        for lab, text in zip(self._labels, (
                self.tr("State"), self.tr("Line"), self.tr("Statement"), self.tr("Progress"),
                self.tr("Robot"), self.tr("Message")), strict=True):
            lab.setText(text)
        self.set_manual(self.controller.status.mode is c.OperatingMode.MANUAL)

    def set_manual(self, manual: bool) -> None:
        hold = self.tr(" (hold)") if manual else ""
        self.run.setText(self.tr("Run") + hold)
        self.step.setText(self.tr("Step") + hold)
        self.resume.setText(self.tr("Resume") + hold)
        self.run_from.setText(self.tr("Run from cursor") + hold)

    # ---- override --------------------------------------------------------------------
    def _override_moved(self, value: int) -> None:
        self.override_value.setText(f"{value} %")
        self._override_timer.start()

    def _send_override(self) -> None:
        self.controller.send(c.SetOverride(percent=float(self.override.value())))

    def show_override(self, percent: float) -> None:
        if self.override.isSliderDown() or self._override_timer.isActive():
            return
        v = round(percent)
        if v != self.override.value():
            self.override.blockSignals(True)
            self.override.setValue(v)
            self.override.blockSignals(False)
            self.override_value.setText(f"{v} %")

    # ---- status ----------------------------------------------------------------------
    def show_robot(self, s: Status) -> None:
        names = {GroupState.DISABLED: self.tr("Disabled"), GroupState.STANDBY: self.tr("Standby"),
                 GroupState.MOVING: self.tr("Moving"), GroupState.HOMING: self.tr("Homing"),
                 GroupState.STOPPING: self.tr("Stopping"),
                 GroupState.ERROR_STOP: self.tr("Error stop")}
        self.group.setText(names.get(s.group_state, s.group_state.value)
                           + (self.tr(" (paused)") if s.paused else ""))
        self.group.setToolTip(s.group_state.value)   # the PLCopen name
        self.mode.setText(self.tr("MANUAL") if s.mode is c.OperatingMode.MANUAL
                          else self.tr("AUTOMATIC"))
        self.tool.setText(self.tr("tool {0} · frame {1}").format(s.tool, s.frame))
        self.show_override(s.override_percent)

    def show_state(self, st: ExecutorStatus | None, name: str) -> None:
        if st is None:
            self.state.set_level("off", self.tr("Idle — not started"))
            self.line.setText("—")
            return
        level = {RunState.IDLE: "off", RunState.RUNNING: "ok", RunState.STEPPING: "busy",
                 RunState.PAUSED: "warn", RunState.STOPPED: "warn",
                 RunState.ERROR: "error"}[st.state]
        names = {RunState.IDLE: self.tr("Idle"), RunState.RUNNING: self.tr("Running"),
                 RunState.STEPPING: self.tr("Stepping"), RunState.PAUSED: self.tr("Paused"),
                 RunState.STOPPED: self.tr("Stopped"), RunState.ERROR: self.tr("Error")}
        self.state.set_level(level, self.tr("{0} — {1}").format(names[st.state], name))
        if st.message:
            self.message.setText(reason_text(st.message))


def verdict_tip(v: Verdict, ok_tip: str) -> str:
    return ok_tip if v else reason_text(v.reason)
