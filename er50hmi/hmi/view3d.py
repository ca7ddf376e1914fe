"""The 3D view: the robot as it stands, its frames, the TCP trace and the path preview.

Owns :class:`RobotView` (the dock's widget: a row of camera buttons over the
GL view) and :class:`GLWindow`, the pyqtgraph scene in a native
``QOpenGLWindow`` embedded with ``QWidget.createWindowContainer``. Measured in
this project, a ``GLViewWidget`` (``QOpenGLWidget``) held the GUI timer to
25-32 Hz; the native window, GL antialiasing off, repainting only when
something changed and at most :data:`MAX_FPS` times a second (every update
request is coalesced by one timer, and frames take at most :data:`GUI_SHARE`
of the GUI thread) keeps it at 60 Hz.

The robot's body comes from :mod:`er50hmi.hmi.robotmesh` (from the DH model);
each link mesh takes the link's frame of the ACTUAL joints at the status rate.
Base, tool (TCP) and user frames are axes triads (from ``Status.frame_poses``);
the TCP trace is a bounded, preallocated ring of actual TCP positions (a point
every :data:`TRACE_STEP_MM` of travel); the program path preview comes from
``Hub.preview_path``. Mouse: drag orbits, right/middle or Ctrl+drag pans, the
wheel zooms, double-click fits. A window container is a native window that
``QWidget.grab()`` cannot see, hence :meth:`RobotView.framebuffer_image`, which
renders one frame into an offscreen framebuffer (the window itself has no
extra FBO to read back: that blit cost a quarter of each frame).
"""

from __future__ import annotations

import math
import time
from collections import deque
from typing import Any

import numpy as np
import pyqtgraph.opengl as gl
from OpenGL import GL
from pyqtgraph.opengl import shaders
from pyqtgraph.opengl.GLViewWidget import GLViewMixin
from PySide6.QtCore import (
    QCoreApplication,
    QElapsedTimer,
    QEvent,
    QPointF,
    QRect,
    QSize,
    Qt,
    QTimer,
)
from PySide6.QtGui import (
    QFont,
    QImage,
    QMouseEvent,
    QPainter,
    QSurfaceFormat,
    QVector3D,
    QWheelEvent,
)
from PySide6.QtOpenGL import QOpenGLFramebufferObject, QOpenGLPaintDevice, QOpenGLWindow
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton, QVBoxLayout, QWidget

from er50hmi.hmi import robotmesh
from er50hmi.hmi.context import AppContext
from er50hmi.motion.samples import SAMPLE_DTYPE

MAX_FPS = 30.0
# Frame interval, rounded up so the rate never exceeds MAX_FPS.
_MIN_FRAME_MS = math.ceil(1000.0 / MAX_FPS)
# At most this share of the GUI thread goes to 3D frames: when frames get dear
# (a starved CPU), the view slows down before the controller's 60 Hz timer does
# (that timer carries the heartbeat and the hold-to-run lease).
GUI_SHARE = 0.5
TRACE_POINTS = 5_000
TRACE_STEP_MM = 2.0
BACKGROUND = (40, 46, 56)
FRAME_HISTORY = 300
# Frame triads and their labels draw over the body: a frame inside the arm still shows.
_ON_TOP = {GL.GL_DEPTH_TEST: False, GL.GL_BLEND: False, GL.GL_CULL_FACE: False}
# Camera (azimuth, elevation) deg of the view buttons; the robot faces base +x.
PRESETS: dict[str, tuple[float, float]] = {
    "iso": (-50.0, 22.0), "front": (0.0, 8.0), "side": (-90.0, 8.0), "top": (-90.0, 90.0)}

# Lambert shading with the light at the camera (and both faces lit: the meshes'
# windings are not all the same), a little ambient so nothing turns black.
_HEADLIGHT = shaders.ShaderProgram("er50hmi_headlight", [
    shaders.VertexShader("""
        uniform mat4 u_mvp;
        uniform mat3 u_normal;
        attribute vec4 a_position;
        attribute vec3 a_normal;
        attribute vec4 a_color;
        varying vec4 v_color;
        varying vec3 v_normal;
        void main() {
            v_normal = normalize(u_normal * a_normal);
            v_color = a_color;
            gl_Position = u_mvp * a_position;
        }
    """),
    shaders.FragmentShader("""
        #ifdef GL_ES
        precision mediump float;
        #endif
        varying vec4 v_color;
        varying vec3 v_normal;
        void main() {
            float p = abs(dot(normalize(v_normal), normalize(vec3(0.3, 0.45, 1.0))));
            vec3 rgb = v_color.rgb * (0.28 + 0.78 * p);
            gl_FragColor = vec4(min(rgb, vec3(1.0)), v_color.a);
        }
    """),
])


class GLWindow(GLViewMixin, QOpenGLWindow):  # type: ignore[misc]
    """The pyqtgraph scene in a native GL window, repainted at most MAX_FPS a second."""

    def __init__(self) -> None:
        # No extra FBO to blit each frame (measured ~25% of the frame's CPU on
        # llvmpipe); the screenshot renders its own frame instead (grab_frame).
        super().__init__(QOpenGLWindow.UpdateBehavior.NoPartialUpdate)
        fmt = QSurfaceFormat()
        fmt.setDepthBufferSize(24)
        fmt.setSamples(0)          # no multisampling: llvmpipe pays for every sample
        self.setFormat(fmt)
        self.frame_times: deque[float] = deque(maxlen=FRAME_HISTORY)
        self.paint_count = 0
        self.frame_cost_ms = 0.0     # a frame's time in the GUI thread (paint + swap), EMA
        self._since = QElapsedTimer()
        self._pending = QTimer(self)
        self._pending.setSingleShot(True)
        self._pending.setTimerType(Qt.TimerType.PreciseTimer)
        self._pending.timeout.connect(self._flush)
        self._painting_now = False
        self._request_served = False
        self.on_double_click: Any = None
        self.on_resize: Any = None
        self.on_camera_moved: Any = None
        self._mouse: QPointF | None = None
        self._text_device: QOpenGLPaintDevice | None = None

    # ---- repaint throttle ------------------------------------------------------------
    def update(self, *args: Any) -> None:
        """Request a repaint: one per frame interval, however many changes came in."""
        pending = getattr(self, "_pending", None)
        if pending is None:       # called from GLViewMixin.__init__, before ours
            return
        if pending.isActive():
            return
        wait = 0
        if self._since.isValid():
            interval = max(_MIN_FRAME_MS, self.frame_cost_ms / GUI_SHARE)
            wait = max(0, math.ceil(interval - self._since.elapsed()))
        pending.start(wait)

    def _flush(self) -> None:
        # Mark dirty, then paint now: the platform's own update request took
        # 130-300 ms to arrive under xcb/Xvfb on a loaded machine (measured), which
        # held the view to ~7 frames a second. The late request then finds nothing
        # dirty and paints nothing.
        QOpenGLWindow.update(self)
        if self.isExposed():
            t0 = time.perf_counter()
            self._painting_now = True
            try:
                QCoreApplication.sendEvent(self, QEvent(QEvent.Type.UpdateRequest))
            finally:
                self._painting_now = False
            self._request_served = True
            cost = (time.perf_counter() - t0) * 1000.0
            self.frame_cost_ms += 0.2 * (cost - self.frame_cost_ms)

    def event(self, ev: QEvent) -> bool:
        # The platform's own update request for a frame already painted above painted
        # it again (the window was dirty once more by then: measured, every frame
        # twice, ~6 ms each, and the rate past MAX_FPS): it is dropped. Expose events
        # are not update requests and still paint at once.
        if (ev.type() == QEvent.Type.UpdateRequest and not self._painting_now
                and self._request_served):
            self._request_served = False
            return True
        return super().event(ev)

    def paintGL(self) -> None:
        self._since.start()
        self.frame_times.append(time.monotonic())
        self.paint_count += 1
        super().paintGL()

    def resizeGL(self, w: int, h: int) -> None:
        # Fitting needs the aspect: the view re-fits on a resize until the user
        # moves the camera.
        if w > 0 and h > 0 and self.on_resize is not None:
            self.on_resize()

    def _moved(self) -> None:
        if self.on_camera_moved is not None:
            self.on_camera_moved()

    def text_device(self) -> QOpenGLPaintDevice:
        """A QPainter target on whatever framebuffer is bound (the window's, or the
        screenshot's FBO), unlike the window itself, which rebinds its own."""
        w, h = self.deviceWidth(), self.deviceHeight()
        dev = self._text_device
        if dev is None or dev.size() != QSize(w, h):
            dev = QOpenGLPaintDevice(w, h)
            dev.setDevicePixelRatio(self.devicePixelRatio())
            self._text_device = dev
        return dev

    def grab_frame(self) -> QImage:
        """Render the scene now into an offscreen framebuffer and return it (the
        window's back buffer is undefined after a swap)."""
        if not self.isExposed() or self.width() <= 0 or self.height() <= 0:
            return QImage()
        self.makeCurrent()
        try:
            fbo = QOpenGLFramebufferObject(
                QSize(self.deviceWidth(), self.deviceHeight()),
                QOpenGLFramebufferObject.Attachment.CombinedDepthStencil)
            fbo.bind()
            GL.glViewport(0, 0, self.deviceWidth(), self.deviceHeight())
            region = (0, 0, self.width(), self.height())
            self.paint(region=region, viewport=region)
            img = fbo.toImage()
            fbo.release()
        finally:
            self.doneCurrent()
        img.setDevicePixelRatio(self.devicePixelRatio())
        return img

    def rect(self) -> QRect:
        """For pyqtgraph's text items, which ask their view for its rect."""
        return QRect(0, 0, self.width(), self.height())

    def fps(self, window_s: float = 1.0) -> float:
        """Frames painted over the last ``window_s`` seconds, per second."""
        now = time.monotonic()
        return sum(1 for t in self.frame_times if now - t <= window_s) / window_s

    # ---- mouse: orbit, pan, zoom -------------------------------------------------------
    def mousePressEvent(self, ev: QMouseEvent) -> None:
        self._mouse = ev.position()
        ev.accept()

    def mouseMoveEvent(self, ev: QMouseEvent) -> None:
        pos = ev.position()
        last = self._mouse if self._mouse is not None else pos
        self._mouse = pos
        dx, dy = pos.x() - last.x(), pos.y() - last.y()
        buttons = ev.buttons()
        ctrl = bool(ev.modifiers() & Qt.KeyboardModifier.ControlModifier)
        if buttons & (Qt.MouseButton.RightButton | Qt.MouseButton.MiddleButton) or (
                buttons & Qt.MouseButton.LeftButton and ctrl):
            self.pan(dx, dy, 0, relative="view")
            self._moved()
        elif buttons & Qt.MouseButton.LeftButton:
            self.orbit(-dx * 0.5, dy * 0.5)
            self._moved()
        ev.accept()

    def mouseReleaseEvent(self, ev: QMouseEvent) -> None:
        self._mouse = None
        ev.accept()

    def mouseDoubleClickEvent(self, ev: QMouseEvent) -> None:
        if self.on_double_click is not None:
            self.on_double_click()
        ev.accept()

    def wheelEvent(self, ev: QWheelEvent) -> None:
        delta = ev.angleDelta().y() or ev.angleDelta().x()
        self.opts["distance"] = float(np.clip(self.opts["distance"] * 0.999 ** delta,
                                              50.0, 100_000.0))
        self._moved()
        self.update()
        ev.accept()


class _Label(gl.GLTextItem):  # type: ignore[misc]
    """A frame's name beside its triad, painted on the bound framebuffer (so it
    shows in the screenshot's offscreen frame too)."""

    def paint(self) -> None:
        if not self.text:
            return
        self.setupGLState()
        view = self.view()
        at = self.align_text(self.compute_projection().map(QVector3D(*self.pos)).toPointF())
        painter = QPainter(view.text_device())
        painter.setPen(self.color)
        painter.setFont(self.font)
        painter.setRenderHint(QPainter.RenderHint.TextAntialiasing)
        painter.drawText(at, self.text)
        painter.end()


class RobotView(QWidget):
    """The 3D view dock's widget (see the module docstring)."""

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctx = ctx
        self.robot = ctx.robot
        self.setObjectName("robotView")
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(2)
        bar = QHBoxLayout()
        bar.setContentsMargins(4, 2, 4, 0)
        bar.setSpacing(4)
        self.fit_button = QPushButton()
        self.fit_button.clicked.connect(self.fit)
        bar.addWidget(self.fit_button)
        self.preset_buttons: dict[str, QPushButton] = {}
        for key in ("iso", "front", "side", "top"):
            b = QPushButton()
            b.clicked.connect(lambda _=False, k=key: self.set_preset(k))
            self.preset_buttons[key] = b
            bar.addWidget(b)
        bar.addStretch(1)
        # Says when the pose shown is not live (no controller): the last one known.
        self.live_label = QLabel()
        self.live_label.setStyleSheet("QLabel { color: #8a5a00; background: #fff1c2; "
                                      "border: 1px solid #d99a00; border-radius: 3px; "
                                      "padding: 1px 6px; font-size: 10pt; }")
        self.live_label.setVisible(False)
        self.trace_button = QPushButton()
        self.trace_button.setCheckable(True)
        self.trace_button.setChecked(True)
        self.trace_button.toggled.connect(self._trace_toggled)
        self.clear_button = QPushButton()
        self.clear_button.clicked.connect(self.clear_trace)
        bar.addWidget(self.trace_button)
        bar.addWidget(self.clear_button)
        for b in (self.fit_button, self.trace_button, self.clear_button,
                  *self.preset_buttons.values()):
            b.setFocusPolicy(Qt.FocusPolicy.NoFocus)
            b.setStyleSheet("QPushButton { padding: 2px 8px; font-size: 10pt; }")
        lay.addLayout(bar)
        # On a row of its own: in the toolbar it widened the dock while connecting,
        # and the window restored at start-up grew by as much.
        live_row = QHBoxLayout()
        live_row.setContentsMargins(4, 0, 4, 0)
        live_row.addWidget(self.live_label)
        live_row.addStretch(1)
        lay.addLayout(live_row)

        self.glwin = GLWindow()
        # Keyboard focus stays with the pages (keyboard jog, shortcuts).
        self.glwin.setFlag(Qt.WindowType.WindowDoesNotAcceptFocus, True)
        self.glwin.setBackgroundColor(BACKGROUND)
        self.glwin.on_double_click = self.fit
        self.camera_touched = False   # True once the operator moved the camera
        self.glwin.on_resize = self._resized
        self.glwin.on_camera_moved = self._camera_moved
        self.container: QWidget = QWidget.createWindowContainer(self.glwin, self)
        self.container.setMinimumSize(240, 240)
        self.container.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        lay.addWidget(self.container, 1)

        self._build_scene()
        self._q: tuple[float, ...] | None = None
        self._frame_key: Any = None
        self._frames = robotmesh.joint_frames(self.robot, [0.0] * 6)
        self._tool = np.eye(4)
        ctl = ctx.controller
        ctl.status_changed.connect(self._on_status)
        ctl.samples_arrived.connect(self._on_samples)
        ctx.hub.preview_path.connect(self.set_preview)
        if ctx.hub.last_preview_path is not None:
            self.set_preview(ctx.hub.last_preview_path)
        ctl.connection_changed.connect(lambda _c: self._show_live())
        self.retranslate()
        self._on_status(ctl.status)
        self.set_preset("iso")

    # ---- scene ---------------------------------------------------------------------------
    def _build_scene(self) -> None:
        w = self.glwin
        self.grid = gl.GLGridItem(size=QVector3D(4000, 4000, 1), color=(200, 210, 225, 60),
                                  antialias=False)
        self.grid.setSpacing(250, 250, 1)
        w.addItem(self.grid)
        pos, col = robotmesh.axes_lines(650.0)
        self.base_axes = gl.GLLinePlotItem(pos=pos, color=col, mode="lines", width=3,
                                           antialias=False, glOptions=_ON_TOP)
        self.base_axes.setDepthValue(10)
        w.addItem(self.base_axes)
        self.base_label = self._label("base", (660.0, 0.0, 20.0))
        # One mesh per link (its parts merged, colours per vertex): 7 draw calls.
        by_link: dict[int, list[robotmesh.Part]] = {}
        for p in robotmesh.body_parts(self.robot):
            by_link.setdefault(p.link, []).append(p)
        self.link_items: list[gl.GLMeshItem] = []
        for link in range(7):
            parts = by_link.get(link, [])
            verts = [p.vertexes for p in parts]
            faces, colors, n = [], [], 0
            for p in parts:
                faces.append(p.faces + n)
                colors.append(np.tile(np.asarray(p.color, dtype=np.float32),
                                      (len(p.vertexes), 1)))
                n += len(p.vertexes)
            if parts:
                md = gl.MeshData(vertexes=np.concatenate(verts), faces=np.concatenate(faces),
                                 vertexColors=np.concatenate(colors))
            else:
                md = gl.MeshData(vertexes=np.zeros((0, 3), np.float32),
                                 faces=np.zeros((0, 3), np.uint32))
            item = gl.GLMeshItem(meshdata=md, smooth=True, shader=_HEADLIGHT,
                                 glOptions="opaque")
            w.addItem(item)
            self.link_items.append(item)
        self.flange_item = self.link_items[6]
        # The tool (a rod to the TCP) and the TCP triad ride on the flange.
        self.tool_item = gl.GLMeshItem(meshdata=gl.MeshData(), smooth=True, shader=_HEADLIGHT,
                                       color=robotmesh.TOOL, glOptions="opaque",
                                       parentItem=self.flange_item)
        self.tool_item.setVisible(False)
        pos, col = robotmesh.axes_lines(180.0)
        self.tcp_axes = gl.GLLinePlotItem(pos=pos, color=col, mode="lines", width=3,
                                          antialias=False, parentItem=self.flange_item,
                                          glOptions=_ON_TOP)
        self.tcp_axes.setDepthValue(10)
        self.tcp_label = _Label(parentItem=self.flange_item, pos=(0.0, 0.0, 0.0), text="TCP",
                                color=(235, 240, 245, 255), font=QFont("DejaVu Sans", 9))
        self.tcp_label.setDepthValue(20)
        self.user_axes: list[gl.GLLinePlotItem] = []
        self.user_labels: list[_Label] = []
        # The trace: a preallocated double-length buffer, the shown part contiguous.
        self._trace = np.zeros((2 * TRACE_POINTS, 3), dtype=np.float32)
        self._t0 = self._t1 = 0
        self._trace_carry = 0.0
        self._trace_last: np.ndarray | None = None
        self.trace_item = gl.GLLinePlotItem(pos=np.zeros((0, 3), np.float32),
                                            color=(1.0, 0.82, 0.25, 1.0), width=2,
                                            mode="line_strip", antialias=False,
                                            glOptions="opaque")
        w.addItem(self.trace_item)
        self.preview_item = gl.GLLinePlotItem(pos=np.zeros((0, 3), np.float32),
                                              color=(0.3, 0.95, 1.0, 1.0), width=2,
                                              mode="line_strip", antialias=False,
                                              glOptions="opaque")
        self.preview_item.setVisible(False)
        w.addItem(self.preview_item)
        self.preview_points = 0

    def _label(self, text: str, pos: tuple[float, float, float],
               parent: Any = None) -> _Label:
        item = _Label(parentItem=parent, pos=pos, text=text, color=(235, 240, 245, 255),
                      font=QFont("DejaVu Sans", 9))
        item.setDepthValue(20)
        if parent is None:
            self.glwin.addItem(item)
        return item

    # ---- live data -----------------------------------------------------------------------
    def _on_status(self, s: Any) -> None:
        q = tuple(s.joints_deg)
        # Changes below what a pixel can show do not repaint (encoder noise at standstill).
        if self._q is None or max(abs(a - b) for a, b in zip(q, self._q, strict=True)) > 1e-4:
            self._q = q
            self._frames = robotmesh.joint_frames(self.robot, q)
            for k, item in enumerate(self.link_items):
                item.setTransform(self._frames[k])
        key = (s.tool, s.frame, s.frame_poses)
        if key != self._frame_key:
            self._frame_key = key
            self._set_frames(s)

    def _set_frames(self, s: Any) -> None:
        tool = np.eye(4)
        users: list[tuple[str, np.ndarray]] = []
        for kind, name, pose in s.frame_poses:
            try:
                m = self.robot.pose_to_matrix(pose)
            except (TypeError, ValueError):
                continue
            if not np.isfinite(m).all():
                continue       # a frame that cannot be drawn is left out, not drawn wrong
            if kind == "tool" and name == s.tool:
                tool = m
            elif kind == "user":
                users.append((name, m))
        self._tool = tool
        self.tcp_axes.setTransform(tool)
        self.tcp_label.setData(pos=tool[:3, 3] + tool[:3, :3] @ np.array([30.0, 30.0, 30.0]),
                               text=f"TCP ({s.tool})" if s.tool != "flange" else "TCP")
        mesh = robotmesh.tool_mesh(tool)
        if mesh is None:
            self.tool_item.setVisible(False)
        else:
            self.tool_item.setMeshData(meshdata=gl.MeshData(vertexes=mesh[0], faces=mesh[1]))
            self.tool_item.setVisible(True)
        for item in (*self.user_axes, *self.user_labels):
            self.glwin.removeItem(item)
        self.user_axes, self.user_labels = [], []
        for name, m in users:
            active = name == s.frame
            pos, col = robotmesh.axes_lines(320.0 if active else 240.0)
            axes = gl.GLLinePlotItem(pos=pos, color=col, mode="lines",
                                     width=4 if active else 2, antialias=False,
                                     glOptions=_ON_TOP)
            axes.setDepthValue(10)
            axes.setTransform(m)
            self.glwin.addItem(axes)
            self.user_axes.append(axes)
            self.user_labels.append(self._label(name, tuple(m[:3, 3] + m[:3, 2] * 30.0)))

    def _on_samples(self, records: np.ndarray) -> None:
        if records is None or len(records) == 0 or records.dtype != SAMPLE_DTYPE:
            return
        self.add_trace(records["act_tcp"][:, :3])

    def add_trace(self, pts: np.ndarray) -> None:
        """Append actual TCP positions (N, 3) mm: a point every TRACE_STEP_MM of travel."""
        pts = np.asarray(pts, dtype=np.float64).reshape(-1, 3)
        pts = pts[np.isfinite(pts).all(axis=1)]
        if len(pts) == 0:
            return
        if self._trace_last is None:
            keep = np.array([0])
            self._trace_carry = 0.0
        else:
            seg = np.linalg.norm(np.diff(np.vstack([self._trace_last, pts]), axis=0), axis=1)
            cum = self._trace_carry + np.cumsum(seg)
            marks = np.floor(cum / TRACE_STEP_MM)
            keep = np.flatnonzero(np.diff(np.concatenate([[0.0], marks])) > 0)
            self._trace_carry = float(cum[-1] - marks[-1] * TRACE_STEP_MM)
        self._trace_last = pts[-1].copy()
        if len(keep) == 0:
            return
        new = pts[keep][-TRACE_POINTS:]
        k = len(new)
        if self._t1 + k > len(self._trace):
            kept = min(self._t1 - self._t0, TRACE_POINTS - k)
            self._trace[:kept] = self._trace[self._t1 - kept:self._t1]
            self._t0, self._t1 = 0, kept
        self._trace[self._t1:self._t1 + k] = new
        self._t1 += k
        self._t0 = max(self._t0, self._t1 - TRACE_POINTS)
        self.trace_item.setData(pos=self._trace[self._t0:self._t1])

    @property
    def trace_points(self) -> np.ndarray:
        """The trace as drawn (a view; copy it to keep it)."""
        return self._trace[self._t0:self._t1]

    def clear_trace(self) -> None:
        self._t0 = self._t1 = 0
        self._trace_last = None
        self.trace_item.setData(pos=self._trace[:0])

    def _trace_toggled(self, on: bool) -> None:
        self.trace_item.setVisible(on)

    def set_preview(self, path: Any) -> None:
        """The program path preview: (N, 3) mm in the base frame, or None to hide it."""
        arr = None
        if path is not None:
            try:
                arr = np.asarray(path, dtype=np.float32)
                arr = arr.reshape(-1, 3) if arr.ndim != 2 or arr.shape[1] != 3 else arr
            except (TypeError, ValueError):
                arr = None      # not an (N, 3) path: nothing to preview
            if arr is not None:
                arr = arr[np.isfinite(arr).all(axis=1)]
        if arr is None or len(arr) < 2:
            self.preview_points = 0
            self.preview_item.setVisible(False)
            return
        self.preview_points = len(arr)
        self.preview_item.setData(pos=np.ascontiguousarray(arr))
        self.preview_item.setVisible(True)

    # ---- camera ----------------------------------------------------------------------------
    def _resized(self) -> None:
        if not self.camera_touched:
            self.fit()

    def _camera_moved(self) -> None:
        self.camera_touched = True

    def set_preset(self, key: str) -> None:
        az, el = PRESETS[key]
        self.glwin.setCameraPosition(azimuth=az, elevation=el)
        self.fit()

    def scene_points(self) -> np.ndarray:
        """What "fit" keeps in view: the arm (with the flange and TCP), the base
        floor around it, the user frames, the preview and the trace."""
        f = self._frames
        pts = [f[:, :3, 3], (f[6] @ self._tool)[None, :3, 3],
               np.array([[-400.0, -400.0, 0.0], [400.0, 400.0, 0.0]])]
        for item in self.user_axes:
            pts.append(np.array(item.transform().matrix())[None, :3, 3])
        if self.preview_item.visible() and self.preview_points:
            pts.append(np.asarray(self.preview_item.pos, dtype=float)[::16])
        if self.trace_item.visible() and self._t1 > self._t0:
            pts.append(self.trace_points[::16].astype(float))
        return np.concatenate(pts)

    def fit(self) -> None:
        """Centre the camera on the scene and back off until all of it shows (and
        keep it fitted on resizes until the operator moves the camera)."""
        self.camera_touched = False
        centre, radius = robotmesh.bounds(self.scene_points())
        w = self.glwin
        aspect = max(w.height(), 1) / max(w.width(), 1)
        hfov = math.radians(w.opts["fov"])
        vfov = 2.0 * math.atan(math.tan(hfov / 2.0) * aspect)
        half = min(hfov, vfov) / 2.0
        w.setCameraPosition(pos=QVector3D(*centre.tolist()),
                            distance=1.08 * radius / math.sin(half))

    # ---- screenshot -----------------------------------------------------------------------
    def framebuffer_image(self) -> QImage | None:
        """The GL window's last frame (the widget grab cannot see a native window)."""
        if not self.glwin.isExposed():
            return None
        img = self.glwin.grab_frame()
        return None if img.isNull() else img

    def _show_live(self) -> None:
        ctl = self.ctx.controller
        self.live_label.setVisible(not ctl.connected)
        self.live_label.setText(self.tr("Not live: last known pose"))
        self.live_label.setToolTip(self.tr("The controller is not connected ({0}); the "
                                           "robot is drawn where it was last reported")
                                   .format(str(ctl.connection)))

    def retranslate(self) -> None:
        self._show_live()
        self.fit_button.setText(self.tr("Fit"))
        self.fit_button.setToolTip(self.tr("Show the whole robot, path and trace "
                                           "(or double-click the view)"))
        names = {"iso": self.tr("Iso"), "front": self.tr("Front"), "side": self.tr("Side"),
                 "top": self.tr("Top")}
        for key, b in self.preset_buttons.items():
            b.setText(names[key])
            b.setToolTip(self.tr("View from this side, fitted"))
        self.trace_button.setText(self.tr("Trace"))
        self.trace_button.setToolTip(self.tr("Show the path the TCP took"))
        self.clear_button.setText(self.tr("Clear trace"))
        self.container.setToolTip(self.tr("Drag: orbit · right-drag or Ctrl+drag: pan · "
                                          "wheel: zoom · double-click: fit"))
