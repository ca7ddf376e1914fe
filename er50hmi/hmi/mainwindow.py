"""The main window: header, pages, the safety column, the 3D view and plots docks.

Owns what is on every page: the large latching emergency Stop (its press goes
to the controller from the press event itself, and F12 / Pause work whatever
has focus, dialogs included), Reset, Power, one-key Home, Stop; the navigation
between pages; ending every hold-to-run press when the window loses focus;
remembering geometry, docks and the last page (QSettings); asking before
closing with the robot moving, then stopping it, switching the drives off and
ending the motion process; and the screenshot (the 3D view is a native GL
window, so its framebuffer is composed into the widget grab).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TYPE_CHECKING

from PySide6.QtCore import QEvent, QObject, QPoint, QRect, Qt, QTimer
from PySide6.QtGui import QCloseEvent, QImage, QKeyEvent, QPainter, QPaintEvent, QShowEvent
from PySide6.QtWidgets import (
    QApplication,
    QDockWidget,
    QFrame,
    QHBoxLayout,
    QListWidget,
    QListWidgetItem,
    QMainWindow,
    QMessageBox,
    QPushButton,
    QScrollArea,
    QStackedWidget,
    QVBoxLayout,
    QWidget,
)

from er50hmi.hmi.context import AppContext
from er50hmi.hmi.header import Banner, Header
from er50hmi.hmi.pages import PAGE_CLASSES, Page
from er50hmi.hmi.widgets import HoldButton, show_verdict
from er50hmi.motion import commands as c
from er50hmi.motion import guards
from er50hmi.motion.status import GroupState, Status

if TYPE_CHECKING:
    from er50hmi.hmi.plots import PlotsPanel
    from er50hmi.hmi.view3d import RobotView

ESTOP_KEYS = (Qt.Key.Key_F12, Qt.Key.Key_Pause)
# The 3D view and plots are made at the latest this long after the window is shown.
VIEWS_LATEST_MS = 400


def _empty_dock(min_w: int, min_h: int) -> QWidget:
    w = QWidget()
    w.setObjectName("emptyDock")
    w.setMinimumSize(min_w, min_h)
    return w


class SafetyPanel(QFrame):
    """The column beside every page: E-stop, Reset, Power, Home, Stop."""

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctx = ctx
        self.setObjectName("safetyPanel")
        ctl = ctx.controller
        lay = QVBoxLayout(self)
        lay.setContentsMargins(8, 8, 8, 8)
        lay.setSpacing(10)
        self.estop = QPushButton()
        self.estop.setObjectName("estop")
        self.estop.setMinimumSize(170, 150)
        self.estop.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        # The press, not the click: a stop must not wait for the release.
        self.estop.pressed.connect(ctl.estop)
        self.reset = QPushButton()
        self.reset.setObjectName("reset")
        self.reset.clicked.connect(lambda: ctl.send(c.Reset()))
        self.power = QPushButton()
        self.power.setObjectName("power")
        self.power.clicked.connect(self._power_clicked)
        self.home = HoldButton()
        self.home.setObjectName("home")
        self.home.hold_started.connect(
            lambda: ctl.motion_press(c.Home(speed_percent=20.0), self.home))
        self.home.hold_ended.connect(lambda: ctl.motion_release(self.home))
        self.stop = QPushButton()
        self.stop.setObjectName("stop")
        self.stop.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.stop.pressed.connect(ctl.stop)
        self.release = QPushButton()
        self.release.setObjectName("releaseStop")
        self.release.clicked.connect(lambda: ctl.send(c.ReleaseStop()))
        for w in (self.estop, self.reset, self.power, self.home, self.stop, self.release):
            lay.addWidget(w)
        lay.addStretch(1)
        ctl.status_changed.connect(self.refresh)
        ctl.connection_changed.connect(lambda _: self.refresh(ctl.status))
        self.retranslate()

    def retranslate(self) -> None:
        self.reset.setText(self.tr("Reset"))
        self.stop.setText(self.tr("Stop"))
        self.release.setText(self.tr("Release stop"))
        self.refresh(self.ctx.controller.status)

    def _power_clicked(self) -> None:
        ctl = self.ctx.controller
        ctl.send(c.Power(on=not ctl.status.powered))

    def refresh(self, s: Status) -> None:
        ctl = self.ctx.controller
        latched = s.estop_latched
        self.estop.setText(self.tr("EMERGENCY\nSTOP\n(latched)") if latched
                           else self.tr("EMERGENCY\nSTOP"))
        if self.estop.property("latched") != latched:
            self.estop.setProperty("latched", latched)
            self.estop.style().unpolish(self.estop)
            self.estop.style().polish(self.estop)
        self.estop.setToolTip(self.tr("Emergency stop (F12 or Pause key, from any page)"))
        show_verdict(self.reset, ctl.verdict(guards.can_reset),
                     self.tr("Clear the emergency stop or error (never moves the robot)"))
        on = not s.powered
        self.power.setText(self.tr("Power on") if on else self.tr("Power off"))
        show_verdict(self.power, ctl.verdict(guards.can_power, on),
                     self.tr("Switch the drives on") if on else self.tr("Switch the drives off"))
        manual = s.mode is c.OperatingMode.MANUAL
        self.home.setText(self.tr("Home (hold)") if manual else self.tr("Home"))
        v = ctl.verdict(guards.can_home)
        if s.paused and s.active_command == "Home":
            v = ctl.verdict(guards.can_resume)
        if not self.home.holding:
            show_verdict(self.home, v, self.tr("Move to the home position") + (
                self.tr(" (hold to move; release stops)") if manual else ""))
        show_verdict(self.stop, ctl.verdict(guards.can_stop),
                     self.tr("Controlled stop on the path"))
        self.release.setVisible(s.group_state is GroupState.STOPPING and s.stop_held)
        show_verdict(self.release, ctl.verdict(guards.can_release_stop))


class MainWindow(QMainWindow):
    def __init__(self, ctx: AppContext) -> None:
        super().__init__()
        self.ctx = ctx
        self.setObjectName("mainWindow")
        # Tests and scripts replace this (True = close even while moving).
        self.confirm_close: Callable[[], bool] = self._ask_close
        self._closing_done = False
        central = QWidget()
        outer = QVBoxLayout(central)
        outer.setContentsMargins(0, 0, 0, 0)
        outer.setSpacing(0)
        self.header = Header(ctx)
        self.banner = Banner(ctx)
        self.banner.retry.connect(ctx.controller.reconnect)
        outer.addWidget(self.header)
        outer.addWidget(self.banner)
        body = QHBoxLayout()
        body.setContentsMargins(0, 0, 0, 0)
        body.setSpacing(0)
        self.nav = QListWidget()
        self.nav.setObjectName("nav")
        self.nav.setFixedWidth(170)
        self.stack = QStackedWidget()
        self.pages: dict[str, Page] = {}
        for cls in PAGE_CLASSES:
            page = cls(ctx)
            self.pages[cls.key] = page
            # Scrolled, so a small screen (1366 x 768) still shows every page whole.
            scroll = QScrollArea()
            scroll.setObjectName(f"scroll-{cls.key}")
            scroll.setWidgetResizable(True)
            scroll.setFrameShape(QFrame.Shape.NoFrame)
            scroll.setWidget(page)
            self.stack.addWidget(scroll)
            item = QListWidgetItem(page.title())
            item.setData(Qt.ItemDataRole.UserRole, cls.key)
            self.nav.addItem(item)
        self.nav.currentRowChanged.connect(self._row_changed)
        self.safety = SafetyPanel(ctx)
        body.addWidget(self.nav)
        body.addWidget(self.stack, 1)
        body.addWidget(self.safety)
        outer.addLayout(body, 1)
        self.setCentralWidget(central)

        # The 3D view and the plots (pyqtgraph, OpenGL: about half a second of imports
        # and scene building) are made right after the window's first frame, so that
        # the window is there at once; until then their docks are empty, at the size they need.
        self.view3d: RobotView | None = None
        self.plots: PlotsPanel | None = None
        self.view_dock = QDockWidget()
        self.view_dock.setObjectName("view3dDock")
        self.view_dock.setWidget(_empty_dock(240, 240))
        self.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, self.view_dock)
        self.plots_dock = QDockWidget()
        self.plots_dock.setObjectName("plotsDock")
        self.plots_dock.setWidget(_empty_dock(300, 120))
        self.addDockWidget(Qt.DockWidgetArea.BottomDockWidgetArea, self.plots_dock)
        self._views_scheduled = False

        self.header.alarm_clicked.connect(lambda: self.show_page("events"))
        ctx.hub.show_page.connect(self.show_page)
        ctx.controller.hold_changed.connect(self._hold_changed)
        self._filter = _WindowFilter(self)
        app = QApplication.instance()
        assert app is not None
        app.installEventFilter(self._filter)
        app.focusWindowChanged.connect(self._focus_window_changed)
        self.retranslate()
        self._restore()

    # ---- pages -------------------------------------------------------------------------
    def show_page(self, key: str) -> None:
        keys = list(self.pages)
        if key in keys:
            self.nav.setCurrentRow(keys.index(key))

    @property
    def current_page(self) -> Page:
        return list(self.pages.values())[self.stack.currentIndex()]

    def _row_changed(self, row: int) -> None:
        self.release_holds()
        if row >= 0:
            self.stack.setCurrentIndex(row)

    def retranslate(self) -> None:
        self.setWindowTitle(self.tr("er50hmi — EFORT ER50"))
        self.view_dock.setWindowTitle(self.tr("3D view"))
        self.plots_dock.setWindowTitle(self.tr("Plots"))
        for i, page in enumerate(self.pages.values()):
            page.retranslate()
            item = self.nav.item(i)
            if item is not None:
                item.setText(page.title())
        self.header.retranslate()
        self.banner.refresh()
        self.safety.retranslate()
        if self.view3d is not None:
            self.view3d.retranslate()
        if self.plots is not None:
            self.plots.retranslate()

    # ---- the 3D view and plots, made after the first frame --------------------------------
    def ensure_views(self) -> None:
        """Make the 3D view and the plots now if they are not made yet."""
        self._make_view3d()
        self._make_plots()

    def _make_view3d(self) -> None:
        if self.view3d is None:
            from er50hmi.hmi.view3d import RobotView

            self.view3d = RobotView(self.ctx)
            self.view_dock.setWidget(self.view3d)

    def _make_plots(self) -> None:
        if self.plots is None:
            from er50hmi.hmi.plots import PlotsPanel

            self.plots = PlotsPanel(self.ctx)
            self.plots_dock.setWidget(self.plots)

    def _schedule_views(self) -> None:
        """After the first frame: import pyqtgraph and OpenGL in a background thread (the
        GUI thread keeps ticking: the heartbeat's 0.5 s must never lapse while the window
        starts), then make the 3D view and the plots in two separate GUI-thread steps of
        about 0.1-0.2 s each."""
        if self._views_scheduled:
            return
        self._views_scheduled = True
        ctl = self.ctx.controller

        def import_views() -> None:
            try:
                import er50hmi.hmi.plots
                import er50hmi.hmi.view3d  # noqa: F401
            finally:
                ctl.post(lambda: (self._make_view3d(),
                                  QTimer.singleShot(0, self._make_plots)))

        threading.Thread(target=import_views, name="hmi-view-imports", daemon=True).start()

    def paintEvent(self, e: QPaintEvent) -> None:
        super().paintEvent(e)
        self._schedule_views()

    def showEvent(self, e: QShowEvent) -> None:
        super().showEvent(e)
        # Where no frame is painted soon (a window shown off screen), they come anyway.
        QTimer.singleShot(VIEWS_LATEST_MS, self._schedule_views)
    def changeEvent(self, e: QEvent) -> None:
        if e.type() == QEvent.Type.LanguageChange:
            self.retranslate()
        elif e.type() == QEvent.Type.ActivationChange and not self.isActiveWindow():
            self.release_holds()
        super().changeEvent(e)

    # ---- holds ---------------------------------------------------------------------------
    def release_holds(self) -> None:
        """End every hold-to-run press (focus lost, a dialog, a page change)."""
        for page in self.pages.values():
            page.release_holds()
        self.safety.home.end_hold()
        self.ctx.controller.release_hold()

    def _focus_window_changed(self, window: object) -> None:
        if window is None or window is not self.windowHandle():
            self.release_holds()

    def _hold_changed(self, held: bool) -> None:
        pass

    # ---- settings -----------------------------------------------------------------------
    def _restore(self) -> None:
        st = self.ctx.settings
        geo = st.value("window/geometry")
        if geo is not None:
            self.restoreGeometry(geo)
        else:
            # First start on a cell PC: the whole screen (capped for very large ones).
            screen = QApplication.primaryScreen()
            avail = screen.availableGeometry() if screen is not None else QRect(0, 0, 1600, 1000)
            self.resize(min(avail.width(), 1920), min(avail.height(), 1080))
        state = st.value("window/state")
        if state is not None:
            self.restoreState(state)
        else:
            self.resizeDocks([self.view_dock], [460], Qt.Orientation.Horizontal)
            self.resizeDocks([self.plots_dock], [250], Qt.Orientation.Vertical)
        self.show_page(str(st.value("window/page", "jog-joint")))

    def save_settings(self) -> None:
        st = self.ctx.settings
        st.setValue("window/geometry", self.saveGeometry())
        st.setValue("window/state", self.saveState())
        st.setValue("window/page", self.current_page.key)
        st.sync()

    # ---- closing ------------------------------------------------------------------------
    def _ask_close(self) -> bool:
        answer = QMessageBox.question(
            self, self.tr("Close er50hmi"),
            self.tr("The robot is moving. Stop it, switch the drives off and close?"),
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No,
            QMessageBox.StandardButton.No)
        return answer == QMessageBox.StandardButton.Yes

    def closeEvent(self, e: QCloseEvent) -> None:
        if self._closing_done:
            e.accept()
            return
        s = self.ctx.controller.status
        if (s.moving or s.queued) and not self.confirm_close():
            e.ignore()
            return
        for page in self.pages.values():
            ask = getattr(page, "may_close", None)
            if ask is not None and not ask():
                e.ignore()
                return
        self.release_holds()
        self.save_settings()
        app = QApplication.instance()
        if app is not None:
            app.removeEventFilter(self._filter)
        for page in self.pages.values():
            done = getattr(page, "shutdown", None)
            if done is not None:
                done()
        self.ctx.controller.shutdown()
        self._closing_done = True
        e.accept()

    # ---- screenshot ----------------------------------------------------------------------
    def screenshot(self) -> QImage:
        """The window as shown, with every native GL view's framebuffer composed in."""
        self.ensure_views()
        img = self.grab().toImage()
        p = QPainter(img)
        for w in self.findChildren(QWidget):
            grab = getattr(w, "framebuffer_image", None)
            container = getattr(w, "container", None)
            if grab is None or container is None or not container.isVisible():
                continue
            fb = grab()
            if fb is None or fb.isNull():
                continue
            top_left = container.mapTo(self, QPoint(0, 0))
            dpr = img.devicePixelRatio() or 1.0
            p.drawImage(QRect(top_left * dpr, container.size() * dpr), fb)
        p.end()
        return img


class _WindowFilter(QObject):
    """The E-stop keys from anywhere in the application (dialogs and editors included)."""

    def __init__(self, window: MainWindow) -> None:
        super().__init__(window)
        self.window = window

    def eventFilter(self, obj: QObject, e: QEvent) -> bool:
        if e.type() in (QEvent.Type.KeyPress, QEvent.Type.ShortcutOverride):
            ke = e  # type: ignore[assignment]
            assert isinstance(ke, QKeyEvent)
            if ke.key() in ESTOP_KEYS:
                if e.type() == QEvent.Type.KeyPress and not ke.isAutoRepeat():
                    self.window.ctx.controller.estop()
                    self.window.release_holds()
                e.accept()
                return True
        return False
