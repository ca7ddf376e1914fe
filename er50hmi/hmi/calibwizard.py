"""The guided calibrations of the Frames page: a tool's TCP by the 4-point method and a user
frame by the 3-point method.

Owns the steps the operator goes through: each touch is recorded from the
actual joints of the latest status (never typed), the arithmetic of
:mod:`er50hmi.kinematics.calibration` runs in a pool thread
(``controller.run_in_background``) and answers in the GUI thread, the residual
of every touch is shown in mm, and a refused set shows the reason (and the
point to record again) with Save disabled. Saving is the Frames page's:
the panels call the ``define(kind, name, pose)`` they are given.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QAbstractItemView,
    QDoubleSpinBox,
    QGridLayout,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from er50hmi.cellfolder import name_problem
from er50hmi.hmi import pointtable as pt
from er50hmi.hmi.context import AppContext
from er50hmi.hmi.i18n import reason_text
from er50hmi.hmi.widgets import show_verdict
from er50hmi.kinematics.calibration import (
    DEFAULT_TCP_TOLERANCE_MM,
    MIN_TCP_POSES,
    ToolCalibration,
    UserFrameCalibration,
    calibrate_tcp,
    calibrate_user_frame,
    tool_pose_from_tcp,
)
from er50hmi.kinematics.orientation import pose_to_matrix
from er50hmi.motion import guards
from er50hmi.motion.guards import OK, Verdict
from er50hmi.motion.status import Status

Define = Callable[[str, str, Sequence[float]], None]


def _fmt(values: Sequence[float], digits: int = 3) -> str:
    return "  ".join(f"{round(float(v), digits) + 0.0:.{digits}f}" for v in values)


def _set_warning(label: QLabel, on: bool) -> None:
    if label.property("warning") != on:
        label.setProperty("warning", on)
        label.style().unpolish(label)
        label.style().polish(label)


def record_verdict(ctx: AppContext) -> Verdict:
    """A touch is recorded at standstill from a connected controller."""
    v = ctx.controller.verdict(lambda s: OK)
    if not v:
        return v
    s = ctx.controller.status
    if s.moving:
        return Verdict(False, "the robot is moving: record a touch at standstill")
    return OK


class ToolCalibrationPanel(QWidget):
    """4-point (or more) TCP calibration: touch one fixed tip from different orientations."""

    def __init__(self, ctx: AppContext, define: Define, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctx = ctx
        self._define = define
        self.points: list[tuple[float, ...]] = []
        self.result: ToolCalibration | None = None
        self._job = 0
        lay = QVBoxLayout(self)
        top = QHBoxLayout()
        self.name_label = QLabel()
        self.name = QLineEdit("tool1")
        self.name.setMaximumWidth(200)
        self.tol_label = QLabel()
        self.tolerance = QDoubleSpinBox()
        self.tolerance.setRange(0.01, 10.0)
        self.tolerance.setDecimals(2)
        self.tolerance.setValue(DEFAULT_TCP_TOLERANCE_MM)
        self.tolerance.setSuffix(" mm")
        self.tolerance.valueChanged.connect(lambda _: self.compute())
        top.addWidget(self.name_label)
        top.addWidget(self.name)
        top.addSpacing(16)
        top.addWidget(self.tol_label)
        top.addWidget(self.tolerance)
        top.addStretch(1)
        lay.addLayout(top)
        self.step = QLabel()
        self.step.setWordWrap(True)
        self.step.setStyleSheet("font-size: 12pt;")
        lay.addWidget(self.step)
        self.table = QTableWidget(0, 3)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.verticalHeader().setVisible(False)
        hh = self.table.horizontalHeader()
        hh.setSectionResizeMode(0, QHeaderView.ResizeMode.ResizeToContents)
        hh.setSectionResizeMode(1, QHeaderView.ResizeMode.Stretch)
        hh.setSectionResizeMode(2, QHeaderView.ResizeMode.ResizeToContents)
        lay.addWidget(self.table, 1)
        row = QHBoxLayout()
        self.record = QPushButton()
        self.record.setMinimumHeight(40)
        self.record.clicked.connect(self.record_point)
        self.remove = QPushButton()
        self.remove.clicked.connect(self.remove_selected)
        self.clear = QPushButton()
        self.clear.clicked.connect(lambda: self.set_points([]))
        self.save = QPushButton()
        self.save.setMinimumHeight(40)
        self.save.clicked.connect(self.save_tool)
        for b in (self.record, self.remove, self.clear):
            row.addWidget(b)
        row.addStretch(1)
        row.addWidget(self.save)
        lay.addLayout(row)
        self.outcome = QLabel()
        self.outcome.setWordWrap(True)
        self.outcome.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        lay.addWidget(self.outcome)
        self.retranslate()

    def retranslate(self) -> None:
        self.name_label.setText(self.tr("Tool name"))
        self.tol_label.setText(self.tr("Largest residual allowed"))
        self.table.setHorizontalHeaderLabels(
            [self.tr("Touch"), self.tr("Joints J1..J6 (°)"), self.tr("Residual")])
        self.record.setText(self.tr("Record touch"))
        self.remove.setText(self.tr("Remove touch"))
        self.clear.setText(self.tr("Start again"))
        self.save.setText(self.tr("Save tool"))
        self._show()

    # ---- the touches ---------------------------------------------------------------------
    def record_point(self) -> str:
        """Record a touch from the actual joints; "" or the reason it was refused."""
        v = record_verdict(self.ctx)
        if not v:
            self._say(self.tr("Not recorded: {0}").format(reason_text(v.reason)), True)
            return v.reason
        self.set_points([*self.points, tuple(float(q) for q in
                                             self.ctx.controller.status.joints_deg)])
        return ""

    def remove_selected(self) -> None:
        rows = {i.row() for i in self.table.selectedIndexes()}
        self.set_points([q for i, q in enumerate(self.points) if i not in rows])

    def set_points(self, points: Sequence[Sequence[float]]) -> None:
        self.points = [tuple(float(v) for v in q) for q in points]
        self.result = None
        self._say("", False)
        self.compute()

    def compute(self) -> None:
        """Recompute in a pool thread once there are enough touches."""
        self._job += 1
        self.result = None
        self._show()
        if len(self.points) < MIN_TCP_POSES:
            return
        job = self._job
        robot = self.ctx.robot
        points = list(self.points)
        tol = float(self.tolerance.value())

        def work() -> ToolCalibration:
            return calibrate_tcp([robot.forward(q) for q in points], tol)

        def done(res: ToolCalibration) -> None:
            if job == self._job:       # a later touch made this one stale
                self.result = res
                self._show()

        def failed(exc: BaseException) -> None:
            if job == self._job:
                self._say(self.tr("The calibration failed: {0}").format(str(exc)), True)

        self.ctx.controller.run_in_background(work, done, failed)

    @property
    def busy(self) -> bool:
        return len(self.points) >= MIN_TCP_POSES and self.result is None

    # ---- showing ----------------------------------------------------------------------
    def _say(self, text: str, error: bool) -> None:
        self.outcome.setText(text)
        _set_warning(self.outcome, error)

    def _show(self) -> None:
        n = len(self.points)
        res = self.result
        if n == 0:
            self.step.setText(self.tr(
                "Step 1 of {0}: fix a sharp reference tip in the cell. Jog the tool's tip "
                "onto it and press Record touch.").format(MIN_TCP_POSES))
        elif n < MIN_TCP_POSES:
            self.step.setText(self.tr(
                "Step {0} of {1}: touch the same tip again from a clearly different "
                "orientation (tilt the tool by 30° or more, about another axis each time), "
                "then press Record touch.").format(n + 1, MIN_TCP_POSES))
        else:
            self.step.setText(self.tr(
                "{0} touches recorded. Check the residuals; record more touches to improve "
                "the result, remove a bad one, or save the tool.").format(n))
        residuals = res.residuals_mm if res is not None else ()
        suspect = res.suspect_index if res is not None and not res.ok else None
        self.table.setRowCount(n)
        for i, q in enumerate(self.points):
            cells = [str(i + 1), _fmt(q, 3),
                     f"{residuals[i]:.3f} mm" if i < len(residuals) else "—"]
            for col, text in enumerate(cells):
                item = self.table.item(i, col)
                if item is None:
                    item = QTableWidgetItem()
                    self.table.setItem(i, col, item)
                item.setText(text)
                if col != 1:
                    item.setTextAlignment(Qt.AlignmentFlag.AlignRight
                                          | Qt.AlignmentFlag.AlignVCenter)
                item.setBackground(Qt.GlobalColor.yellow if i == suspect
                                   else Qt.GlobalColor.transparent)
        if res is None:
            if n >= MIN_TCP_POSES:
                self._say(self.tr("Computing…"), False)
            elif not self.outcome.property("warning"):
                self._say("", False)
        elif res.ok and res.tcp_offset_mm is not None:
            self._say(self.tr(
                "TCP in the flange frame: x y z = {0} mm (tip at {1} mm in the base frame); "
                "largest residual {2:.3f} mm, rms {3:.3f} mm; orientations up to {4:.0f}° "
                "apart, {5:.0f}° in the weakest direction.").format(
                _fmt(res.tcp_offset_mm), _fmt(res.tip_base_mm or ()),
                res.max_residual_mm or 0.0, res.rms_residual_mm or 0.0,
                res.max_pair_angle_deg or 0.0, res.spread_deg or 0.0), False)
        else:
            self._say(self.tr("Refused: {0}").format(reason_text(res.reason)), True)
        self.refresh(self.ctx.controller.status)

    def refresh(self, _s: Status) -> None:
        show_verdict(self.record, record_verdict(self.ctx),
                     self.tr("Record the actual joints as a touch of the tip"))
        self.remove.setEnabled(bool(self.points))
        self.clear.setEnabled(bool(self.points))
        show_verdict(self.save, self.save_verdict(), self.tr("Save the tool in the cell folder "
                                                            "and apply it to the controller"))

    def save_verdict(self) -> Verdict:
        res = self.result
        if len(self.points) < MIN_TCP_POSES:
            return Verdict(False, self.tr("record at least {0} touches first").format(
                MIN_TCP_POSES))
        if res is None:
            return Verdict(False, self.tr("the calibration is being computed"))
        if not res.ok:
            return Verdict(False, res.reason)
        why = name_problem(self.name.text().strip())
        if why:
            return Verdict(False, why)
        return self.ctx.controller.verdict(self._can_define)

    def _can_define(self, s: Status) -> Verdict:
        return guards.can_define_frame(s, self.name.text().strip(), "tool")

    def tool_pose(self) -> tuple[float, ...]:
        """The tool pose to save: the calibrated TCP, the orientation of an existing tool of
        that name kept (else the flange's)."""
        res = self.result
        assert res is not None and res.tcp_offset_mm is not None
        robot = self.ctx.robot
        name = self.name.text().strip()
        rotation = None
        existing = next((p for k, n, p in self.ctx.controller.status.frame_poses
                         if k == "tool" and n == name), None)
        if existing is not None:
            rotation = pose_to_matrix(tuple(existing), robot.convention)[:3, :3]
        return tool_pose_from_tcp(res.tcp_offset_mm, robot.convention, rotation)

    def save_tool(self) -> str:
        v = self.save_verdict()
        if not v:
            self._say(self.tr("Not saved: {0}").format(reason_text(v.reason)), True)
            return v.reason
        self._define("tool", self.name.text().strip(), self.tool_pose())
        return ""


class UserFrameCalibrationPanel(QWidget):
    """3-point user frame: the origin, a point on +x, a point in the xy plane (TCP of the
    active tool, from the actual joints)."""

    LABELS = ("origin", "+x point", "xy-plane point")

    def __init__(self, ctx: AppContext, define: Define, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctx = ctx
        self._define = define
        self.points: list[tuple[float, float, float] | None] = [None, None, None]
        self.result: UserFrameCalibration | None = None
        lay = QVBoxLayout(self)
        top = QHBoxLayout()
        self.name_label = QLabel()
        self.name = QLineEdit("user1")
        self.name.setMaximumWidth(200)
        top.addWidget(self.name_label)
        top.addWidget(self.name)
        top.addStretch(1)
        lay.addLayout(top)
        self.step = QLabel()
        self.step.setWordWrap(True)
        self.step.setStyleSheet("font-size: 12pt;")
        lay.addWidget(self.step)
        grid = QGridLayout()
        self.buttons: list[QPushButton] = []
        self.readouts: list[QLabel] = []
        for i in range(3):
            b = QPushButton()
            b.setMinimumHeight(36)
            b.clicked.connect(lambda _=False, i=i: self.record_point(i))
            r = QLabel("—")
            r.setProperty("readout", True)
            grid.addWidget(b, i, 0)
            grid.addWidget(r, i, 1)
            self.buttons.append(b)
            self.readouts.append(r)
        grid.setColumnStretch(1, 1)
        lay.addLayout(grid)
        row = QHBoxLayout()
        self.clear = QPushButton()
        self.clear.clicked.connect(self.clear_points)
        self.save = QPushButton()
        self.save.setMinimumHeight(40)
        self.save.clicked.connect(self.save_frame)
        row.addWidget(self.clear)
        row.addStretch(1)
        row.addWidget(self.save)
        lay.addLayout(row)
        self.outcome = QLabel()
        self.outcome.setWordWrap(True)
        lay.addWidget(self.outcome)
        lay.addStretch(1)
        self.retranslate()

    def retranslate(self) -> None:
        self.name_label.setText(self.tr("Frame name"))
        texts = (self.tr("Record origin"), self.tr("Record point on +x"),
                 self.tr("Record point in the xy plane"))
        for b, t in zip(self.buttons, texts, strict=True):
            b.setText(t)
        self.clear.setText(self.tr("Start again"))
        self.save.setText(self.tr("Save user frame"))
        self._show()

    def tcp_now(self) -> tuple[float, float, float] | None:
        """The TCP of the active tool in the base frame, from the actual joints."""
        s = self.ctx.controller.status
        tool = pt.tool_matrix(self.ctx.robot, s.tool, s.frame_poses, self.ctx.plan.tools)
        if tool is None:
            return None
        t = self.ctx.robot.forward(s.joints_deg, tool)
        return (float(t[0, 3]), float(t[1, 3]), float(t[2, 3]))

    def record_point(self, i: int) -> str:
        v = record_verdict(self.ctx)
        p = self.tcp_now() if v else None
        if v and p is None:
            v = Verdict(False, self.tr("the active tool {0} has no known pose").format(
                self.ctx.controller.status.tool))
        if not v:
            self._say(self.tr("Not recorded: {0}").format(reason_text(v.reason)), True)
            return v.reason
        self.points[i] = p
        self.compute()
        return ""

    def clear_points(self) -> None:
        self.points = [None, None, None]
        self.compute()

    def compute(self) -> None:
        self.result = None
        self._say("", False)
        if all(p is not None for p in self.points):
            o, x, xy = self.points
            robot = self.ctx.robot

            def work() -> UserFrameCalibration:
                return calibrate_user_frame(o, x, xy, robot.convention)  # type: ignore[arg-type]

            def done(res: UserFrameCalibration) -> None:
                if self.points == [o, x, xy]:
                    self.result = res
                    self._show()

            self.ctx.controller.run_in_background(work, done)
        self._show()

    def _say(self, text: str, error: bool) -> None:
        self.outcome.setText(text)
        _set_warning(self.outcome, error)

    def _show(self) -> None:
        missing = [i for i, p in enumerate(self.points) if p is None]
        tool = self.ctx.controller.status.tool
        if missing:
            what = (self.tr("the origin"), self.tr("a point on the +x axis"),
                    self.tr("a point in the xy plane (on the +y side)"))[missing[0]]
            self.step.setText(self.tr(
                "Touch {0} with the TCP of the active tool ({1}) and press its button.").format(
                what, tool))
        else:
            self.step.setText(self.tr("All three points recorded: check the result and save."))
        for p, r in zip(self.points, self.readouts, strict=True):
            r.setText("—" if p is None else _fmt(p) + " mm")
        res = self.result
        if res is not None:
            if res.ok and res.pose is not None:
                self._say(self.tr(
                    "Frame pose x y z a b c = {0}; the x axis is {1:.1f} mm long, the xy point "
                    "{2:.1f} mm off it.").format(_fmt(res.pose), res.x_length_mm or 0.0,
                                                  res.xy_distance_mm or 0.0), False)
            else:
                self._say(self.tr("Refused: {0}").format(reason_text(res.reason)), True)
        self.refresh(self.ctx.controller.status)

    def refresh(self, _s: Status) -> None:
        v = record_verdict(self.ctx)
        for b in self.buttons:
            show_verdict(b, v, self.tr("Record the TCP of the actual joints"))
        self.clear.setEnabled(any(p is not None for p in self.points))
        show_verdict(self.save, self.save_verdict(),
                     self.tr("Save the frame in the cell folder and apply it to the controller"))

    def save_verdict(self) -> Verdict:
        res = self.result
        if any(p is None for p in self.points):
            return Verdict(False, self.tr("record the three points first"))
        if res is None:
            return Verdict(False, self.tr("the frame is being computed"))
        if not res.ok:
            return Verdict(False, res.reason)
        why = name_problem(self.name.text().strip())
        if why:
            return Verdict(False, why)
        return self.ctx.controller.verdict(guards.can_define_frame, self.name.text().strip(),
                                           "user")

    def save_frame(self) -> str:
        v = self.save_verdict()
        if not v:
            self._say(self.tr("Not saved: {0}").format(reason_text(v.reason)), True)
            return v.reason
        assert self.result is not None and self.result.pose is not None
        self._define("user", self.name.text().strip(), self.result.pose)
        return ""
