"""The Jog (Cartesian) page: X / Y / Z and Rx / Ry / Rz of the chosen frame, hold-to-run.

Owns the Cartesian jog controls (translation along and rotation about the selected
frame's axes through the TCP, as the core defines them: continuous or by steps),
the frame selector (base, tool, user frames; SelectFrame), the TCP pose in that
frame and in base, the frame's jog axes in base, and the warning near a
singularity or a joint limit with the way out the core names (a button to the
joint jog page where joint jog is the way out). The press / release rules and the
why-it-stopped line are :mod:`er50hmi.hmi.jogpanel`'s.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QEvent, Qt
from PySide6.QtWidgets import (
    QComboBox,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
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
from er50hmi.hmi.widgets import HoldButton
from er50hmi.motion import commands as c
from er50hmi.motion import guards
from er50hmi.motion.status import Status

AXES = tuple(c.CartesianAxis)
# The names on the buttons and in the ``jog/keys`` setting.
AXIS_NAMES = {c.CartesianAxis.X: "X", c.CartesianAxis.Y: "Y", c.CartesianAxis.Z: "Z",
              c.CartesianAxis.A: "Rx", c.CartesianAxis.B: "Ry", c.CartesianAxis.C: "Rz"}
_ROTATIONS = (c.CartesianAxis.A, c.CartesianAxis.B, c.CartesianAxis.C)


def jog_name(axis: c.CartesianAxis, direction: int) -> str:
    return f"{AXIS_NAMES[axis]}{'+' if direction > 0 else '-'}"


def _way_out_is_joint_jog(text: str) -> bool:
    """The core's way out is a joint jog ("jog J5 away ...", "jog J3 away first")."""
    t = text.lower()
    return "joint jog" in t or "jog j" in t or "range limit" in t


class CartesianJogPage(Page):
    key = "jog-cartesian"

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(ctx, parent)
        ctl = ctx.controller
        self.session = JogSession(ctl, self)
        self.end_cause = EndCause(self)
        self._frames: tuple[str, ...] = ()

        outer = QVBoxLayout(self)
        outer.setContentsMargins(12, 10, 12, 10)
        outer.setSpacing(8)
        top = QHBoxLayout()
        top.setSpacing(18)
        self.speed = SpeedModeBar(ctl)
        self.steps = StepBar("mm")
        self.steps.changed.connect(lambda: self.refresh(ctl.status))
        top.addWidget(self.speed)
        top.addWidget(self.steps)
        top.addStretch(1)
        outer.addLayout(top)

        frame_row = QHBoxLayout()
        frame_row.setSpacing(8)
        self.frame_label = QLabel()
        self.frame = QComboBox()
        self.frame.setObjectName("jogFrame")
        self.frame.setMinimumWidth(160)
        self.frame.activated.connect(self._frame_chosen)
        self.axes_text = QLabel()
        self.axes_text.setObjectName("jogAxes")
        self.axes_text.setProperty("readout", "true")
        self.axes_text.setStyleSheet("font-size: 10pt; color: #3a4450;")
        self.axes_text.setWordWrap(True)
        frame_row.addWidget(self.frame_label)
        frame_row.addWidget(self.frame)
        frame_row.addSpacing(12)
        frame_row.addWidget(self.axes_text, 1)
        outer.addLayout(frame_row)

        self.lock = QLabel()
        self.lock.setObjectName("jogLock")
        self.lock.setProperty("warning", "true")
        self.lock.setWordWrap(True)
        self.lock.hide()

        warn_row = QHBoxLayout()
        warn_row.setSpacing(8)
        self.warning = QLabel()
        self.warning.setObjectName("cartWarning")
        self.warning.setProperty("warning", "true")
        self.warning.setWordWrap(True)
        self.to_joint = QPushButton()
        self.to_joint.setObjectName("toJointJog")
        self.to_joint.clicked.connect(lambda: ctx.hub.show_page.emit("jog-joint"))
        warn_row.addWidget(self.warning, 1)
        warn_row.addWidget(self.to_joint, 0, Qt.AlignmentFlag.AlignVCenter)
        self.warning.hide()
        self.to_joint.hide()

        self.box = QGroupBox()
        grid = QGridLayout(self.box)
        grid.setContentsMargins(10, 14, 10, 8)
        grid.setHorizontalSpacing(8)
        grid.setVerticalSpacing(6)
        self.head_frame = QLabel()
        self.head_base = QLabel()
        for lab, col in ((self.head_frame, 3), (self.head_base, 4)):
            lab.setStyleSheet("color: #4a525b; font-size: 10pt;")
            grid.addWidget(lab, 0, col, Qt.AlignmentFlag.AlignLeft)
        self.buttons: dict[tuple[c.CartesianAxis, int], HoldButton] = {}
        self.in_frame: dict[c.CartesianAxis, QLabel] = {}
        self.in_base: dict[c.CartesianAxis, QLabel] = {}
        mono_w = self.fontMetrics().horizontalAdvance("x -88888.888 mm") + 48
        for row, axis in enumerate(AXES, start=1):
            name = QLabel(AXIS_NAMES[axis])
            name.setStyleSheet("font-weight: bold; font-size: 13pt;")
            grid.addWidget(name, row, 0)
            for col, direction in ((1, -1), (2, 1)):
                b = HoldButton(f"{AXIS_NAMES[axis]} {'−' if direction < 0 else '+'}")
                b.setObjectName(f"jog{jog_name(axis, direction)}")
                b.setProperty("jog", "true")
                b.hold_started.connect(
                    lambda a=axis, d=direction, b=b: self._press(a, d, b))
                b.hold_ended.connect(
                    lambda b=b: self.session.release(b, self.end_cause.take(b)))
                self.end_cause.watch(b)
                self.buttons[(axis, direction)] = b
                grid.addWidget(b, row, col)
            for store, col in ((self.in_frame, 3), (self.in_base, 4)):
                lab = QLabel("0.000")
                lab.setProperty("readout", "true")
                # Fixed-width text, left-aligned: the decimal points line up.
                lab.setAlignment(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignVCenter)
                lab.setMinimumWidth(mono_w)
                store[axis] = lab
                grid.addWidget(lab, row, col)
        grid.setColumnStretch(5, 1)
        outer.addWidget(self.box)
        outer.addWidget(self.lock)
        outer.addLayout(warn_row)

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
        return self.tr("Jog (Cartesian)")

    def retranslate(self) -> None:
        self._tips: dict[object, str] = {}   # translated tooltips, built once per language
        self.speed.retranslate()
        self.steps.retranslate()
        self.box.setTitle(self.tr("TCP"))
        self.frame_label.setText(self.tr("Frame"))
        self.frame.setToolTip(self.tr("The frame whose axes the Cartesian jog follows"))
        self.to_joint.setText(self.tr("Go to Jog (joint)"))
        self.to_joint.setToolTip(self.tr("Open the joint jog page (the way out named here)"))
        self.head_base.setText(self.tr("In base"))
        conv = str(getattr(self.ctx.plan.robot, "convention", "")).upper()
        for axis in _ROTATIONS:
            for store in (self.in_base, self.in_frame):
                store[axis].setToolTip(self.tr(
                    "The TCP orientation as Euler angles a, b, c ({0}, as in the robot "
                    "file)").format(conv))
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

    # ---- frame ----------------------------------------------------------------------------
    def _frame_text(self, name: str) -> str:
        if name == "base":
            return self.tr("base")
        if name == "tool":
            return self.tr("tool")
        return name

    def _frame_chosen(self, index: int) -> None:
        name = self.frame.itemData(index)
        s = self.ctx.controller.status
        if isinstance(name, str) and name != s.frame:
            self.ctx.controller.send(c.SelectFrame(name=name))

    def _sync_frames(self, s: Status) -> None:
        if s.frames != self._frames:
            self._frames = s.frames
            self.frame.blockSignals(True)
            self.frame.clear()
            for n in s.frames:
                self.frame.addItem(self._frame_text(n), n)
            self.frame.blockSignals(False)
        i = self.frame.findData(s.frame)
        if i >= 0 and i != self.frame.currentIndex() and not self.frame.view().isVisible():
            self.frame.blockSignals(True)
            self.frame.setCurrentIndex(i)
            self.frame.blockSignals(False)
        apply_verdict(self.frame, self.ctx.controller.verdict(guards.can_select_frame, s.frame),
                     self.tr("The frame whose axes the Cartesian jog follows"))

    def frame_axes(self, s: Status) -> np.ndarray:
        """The selected frame's axes in base (columns x, y, z): the jog directions."""
        robot = self.ctx.plan.robot
        if s.frame == "tool":
            return np.asarray(robot.pose_to_matrix(s.tcp_pose))[:3, :3]
        for kind, name, pose in s.frame_poses:
            if kind == "user" and name == s.frame:
                return np.asarray(robot.pose_to_matrix(pose))[:3, :3]
        return np.eye(3)

    # ---- jogging ----------------------------------------------------------------------------
    def _command(self, axis: c.CartesianAxis, direction: int) -> c.Command:
        step = self.steps.step
        if step is None:
            return c.JogCartesian(axis=axis, direction=direction)
        return c.JogCartesianStep(axis=axis, direction=direction, step=step)

    def _press(self, axis: c.CartesianAxis, direction: int, source: object) -> None:
        self.session.press(jog_name(axis, direction), self._command(axis, direction), source)

    def _key_start(self, name: str, token: object) -> None:
        self.refresh(self.ctx.controller.status)   # judged on the latest status
        for (axis, direction), b in self.buttons.items():
            if jog_name(axis, direction) == name:
                if b.isEnabled() and not self.session.holding:
                    b.setDown(True)
                    self._press(axis, direction, token)
                return

    def _key_end(self, token: object) -> None:
        name = getattr(token, "name", "")
        if token is self.session.source:
            self.session.release(token, self.tr("key released"))
        for (axis, direction), b in self.buttons.items():
            if jog_name(axis, direction) == name and not b.holding:
                b.setDown(False)

    def release_holds(self) -> None:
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
    def refresh(self, s: Status) -> None:
        if not self.isVisible():
            return   # showEvent catches up; a hidden page costs the GUI thread nothing
        ctl = self.ctx.controller
        self._sync_frames(s)
        frame = self._frame_text(s.frame)
        in_tool = s.frame == "tool"
        set_text(self.head_frame, self.tr("In {0} (jog frame)").format(frame))
        pose_f = s.tcp_pose if s.frame == "base" else s.tcp_pose_frame
        for k, axis in enumerate(AXES):
            # The readout is the pose (x y z, Euler a b c): named, since a row's angle is
            # not the rotation about that row's axis in a zyz convention.
            unit = "°" if axis in _ROTATIONS else " mm"
            comp = "xyzabc"[k]
            set_text(self.in_base[axis], f"{comp} {s.tcp_pose[k]:10.3f}{unit}")
            # The TCP is the tool frame's origin: its pose there says nothing.
            set_text(self.in_frame[axis], "—" if in_tool else f"{comp} {pose_f[k]:10.3f}{unit}")
        set_tip(self.in_frame[AXES[0]],
            self.tr("The TCP is the origin of the tool frame; the jog follows the tool's "
                    "axes shown above") if in_tool else "")
        r = self.frame_axes(s)
        # Non-breaking spaces inside each axis: a narrow page wraps between axes only.
        set_text(self.axes_text, self.tr("Jog axes in base:") + "  " + "   ".join(
            f"+{n}\u00a0({r[0, j]:+.2f},\u00a0{r[1, j]:+.2f},\u00a0{r[2, j]:+.2f})"
            for j, n in enumerate("XYZ")))
        self._show_warning(s)
        step = self.steps.step
        for (axis, direction), b in self.buttons.items():
            name = jog_name(axis, direction)
            if b.holding or (self.session.holding and self.session.label == name):
                continue   # re-judging the held button (or key) would end its press
            if self.session.paused_step(name):
                apply_verdict(b, ctl.verdict(guards.can_resume),
                             self.tr("Press and hold to finish the paused step"))
                continue
            v = (ctl.verdict(guards.can_jog_cartesian, axis) if step is None
                 else ctl.verdict(guards.can_jog_step, axis, direction, step))
            key = (axis, direction, step, frame)
            tip = self._tips.get(key)
            if tip is None:
                tip = self._tips[key] = self._tip(axis, direction, step, frame)
            apply_verdict(b, v, tip)
        self._show_lock(s)

    def _tip(self, axis: c.CartesianAxis, direction: int, step: float | None,
             frame: str) -> str:
        sign = "+" if direction > 0 else "−"
        rot = axis in _ROTATIONS
        what = (self.tr("turn about {0} of {1} through the TCP") if rot
                else self.tr("move along {0} of {1}")).format(
            f"{sign}{'XYZ'[AXES.index(axis) % 3]}", frame)
        if step is None:
            return self.tr("Hold to {0}; release stops").format(what)
        unit = self.tr("deg") if rot else self.tr("mm")
        return self.tr("Hold to {0} by {1} {2}; release stops").format(what, f"{step:g}", unit)

    def _show_warning(self, s: Status) -> None:
        parts: list[str] = []
        if s.cartesian_jog_refusal:
            parts.append(reason_text(s.cartesian_jog_refusal))
        for w in s.warnings:
            if not s.cartesian_jog_refusal or "singularity" not in w:
                parts.append(reason_text(w))
        text = "\n".join(parts)
        if text != self.warning.text():
            self.warning.setText(text)
        self.warning.setVisible(bool(parts))
        way_out = _way_out_is_joint_jog(s.cartesian_jog_refusal) or any(
            _way_out_is_joint_jog(w) for w in s.warnings)
        self.to_joint.setVisible(bool(parts) and way_out)

    def _show_lock(self, s: Status) -> None:
        """A page-wide reason when no jog can start (AUTOMATIC, power, e-stop, link)."""
        why = page_lock(self.ctx.controller, s)
        if why:
            text = reason_text(why)
            if s.mode is c.OperatingMode.AUTOMATIC:
                text = self.tr("AUTOMATIC: jog is refused ({0})").format(text)
            set_text(self.lock, self.tr("Jog locked: {0}").format(text))
        self.lock.setVisible(bool(why))
