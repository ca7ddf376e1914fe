"""The 3D view: the body follows the DH model and the actual joints, the view is
drawn (not black) on every page's screenshot, repaints at most 30 times a second
and not at all when nothing changes, the TCP trace grows, the preview path shows,
the mouse orbits and "Fit" brings the scene back."""

from __future__ import annotations

import time

import numpy as np
import pytest
from PySide6.QtCore import QEvent, QPoint, QPointF, Qt
from PySide6.QtGui import QImage, QMouseEvent
from PySide6.QtWidgets import QApplication

from er50hmi.hmi import robotmesh
from er50hmi.hmi.view3d import BACKGROUND, MAX_FPS
from er50hmi.kinematics.robot import load_robot
from tests.hmi.conftest import needs_gl


def test_body_is_built_on_the_dh_frames():
    robot = load_robot()
    rng = np.random.default_rng(9)
    for _ in range(20):
        q = rng.uniform(robot.min_deg, robot.max_deg)
        frames = robotmesh.joint_frames(robot, q)
        assert frames.shape == (7, 4, 4)
        np.testing.assert_allclose(frames[6], robot.forward(q), atol=1e-9)
    parts = robotmesh.body_parts(robot)
    assert {p.link for p in parts} == set(range(7))   # every link has a body
    for p in parts:
        assert p.vertexes.dtype == np.float32 and np.isfinite(p.vertexes).all()
        assert p.faces.max() < len(p.vertexes)
    # The lower arm spans the J2 -> J3 axes: its mesh, placed by frame 2, reaches
    # from near frame 1's origin to frame 2's, whatever the joints.
    q = (25.0, -30.0, 40.0, 0.0, 30.0, 0.0)
    f = robotmesh.joint_frames(robot, q)
    lower = next(p for p in parts if p.name == "lower arm")
    world = lower.vertexes @ f[2][:3, :3].T + f[2][:3, 3]
    ends = [np.linalg.norm(world - f[k][:3, 3], axis=1).min() for k in (1, 2)]
    assert max(ends) < 200.0


def move_auto(hmi, joints, speed_percent: float = 50.0) -> None:
    """A MoveJ in AUTOMATIC (guarded by the heartbeat, not the 0.1 s hold lease: on a
    loaded 2-core machine the GUI thread of the whole window can stall longer than
    that, and a lapsed lease would pause the move for good)."""
    from er50hmi.motion import commands as c

    hmi.set_mode(c.OperatingMode.AUTOMATIC)
    hmi.controller.send(c.MoveJ(joints_deg=tuple(joints), speed_percent=speed_percent))
    hmi.wait_status(lambda s: s.moving, 3.0, "the MoveJ to start")
    hmi.wait_status(lambda s: not s.moving and max(
        abs(a - b) for a, b in zip(s.joints_deg, joints, strict=True)) < 0.01,
        30.0, f"the MoveJ to {tuple(joints)}")


def _rgb(img: QImage) -> np.ndarray:
    img = img.convertToFormat(QImage.Format.Format_RGB32)
    a = np.frombuffer(img.constBits(), dtype=np.uint8).reshape(
        img.height(), img.bytesPerLine() // 4, 4)[:, :img.width(), :3]
    return a[..., ::-1].copy()   # BGRA in memory -> RGB


def _view_region(hmi) -> np.ndarray:
    """The 3D view's pixels in the window screenshot."""
    win = hmi.window
    img = win.screenshot()
    c = win.view3d.container
    tl = c.mapTo(win, QPoint(0, 0))
    dpr = img.devicePixelRatio() or 1.0
    a = _rgb(img)
    x0, y0 = int(tl.x() * dpr), int(tl.y() * dpr)
    return a[y0:y0 + int(c.height() * dpr), x0:x0 + int(c.width() * dpr)]


@needs_gl
def test_view_draws_follows_the_joints_trace_preview_and_mouse(hmi):
    view = hmi.window.view3d
    robot = hmi.ctx.robot
    hmi.wait(lambda: view.glwin.paint_count > 0, 10, "the first 3D frame")
    assert view.live_label.isHidden()         # connected: the pose shown is live

    # Every page's screenshot is not blank, and the 3D view in it is not black.
    for key in hmi.window.pages:
        hmi.page(key)
        hmi.settle(0.05)
        whole = _rgb(hmi.window.screenshot())
        assert len(np.unique(whole.reshape(-1, 3)[::7], axis=0)) > 50, key
        region = _view_region(hmi)
        assert region.size > 0, key
        pixels = region.reshape(-1, 3)
        not_bg = np.abs(pixels.astype(int) - BACKGROUND).sum(axis=1) > 30
        assert not_bg.mean() > 0.05, f"{key}: the 3D view shows little but background"
        assert (pixels.max(axis=1) > 40).mean() > 0.9, f"{key}: the 3D view is black"
        orange = (pixels[:, 0] > 150) & (pixels[:, 1] > 60) & (pixels[:, 2] < 80)
        assert orange.sum() > 500, f"{key}: no robot body in the 3D view"

    # Standing still: no repaints (encoder noise and unchanged samples do not count).
    hmi.settle(0.5)
    before = view.glwin.paint_count
    hmi.settle(1.0)
    assert view.glwin.paint_count - before <= 2

    # J1 moves: the flange mesh follows the forward kinematics, at most 30 frames a second.
    hmi.power_on()
    home_flange = np.array(view.flange_item.transform().matrix())
    trace_before = len(view.trace_points)
    t0 = time.monotonic()
    move_auto(hmi, (30.0, 0.0, 0.0, 0.0, 20.0, 0.0))
    t1 = time.monotonic()
    times = np.array([t for t in view.glwin.frame_times if t0 <= t <= t1])
    assert len(times) >= 3, "the view did not repaint while the robot moved"
    worst = max(int(np.sum((times >= t) & (times < t + 1.0))) for t in times)
    assert worst <= MAX_FPS + 1, f"{worst} frames in one second"
    hmi.settle(0.2)
    q = hmi.status.joints_deg
    flange = np.array(view.flange_item.transform().matrix())
    np.testing.assert_allclose(flange, robot.forward(q), atol=0.05)
    assert np.linalg.norm(flange[:3, 3] - home_flange[:3, 3]) > 200.0

    # The TCP trace grew along the move and ends at the TCP.
    trace = view.trace_points
    assert len(trace) > trace_before + 50
    assert np.linalg.norm(trace[-1] - np.array(hmi.status.tcp_pose[:3])) < 5.0

    # A preview path appears in the picture (its colour), then goes away.
    square = np.array([[900, -300, 400], [900, 300, 400], [900, 300, 1000],
                       [900, -300, 1000], [900, -300, 400]], dtype=float)
    hmi.ctx.hub.preview_path.emit(square)
    assert view.preview_item.visible() and view.preview_points == 5
    view.fit()
    hmi.settle(0.15)
    px = _view_region(hmi).reshape(-1, 3).astype(int)
    cyan = np.abs(px - np.array([76, 242, 255])).sum(axis=1) < 40
    assert cyan.sum() > 30, "the preview path is not drawn"
    hmi.ctx.hub.preview_path.emit(None)
    assert not view.preview_item.visible()
    hmi.ctx.hub.preview_path.emit(np.arange(5.0))              # not (N, 3): nothing shown
    assert not view.preview_item.visible()
    hmi.ctx.hub.preview_path.emit([[0, 0, 0], [np.nan, 0, 0], [100, 0, 0]])
    assert view.preview_item.visible() and view.preview_points == 2   # the NaN left out
    hmi.ctx.hub.preview_path.emit(None)

    # Mouse: a drag orbits the camera; double-click (or Fit) brings the fitted view back.
    az = view.glwin.opts["azimuth"]
    w = view.glwin
    centre = QPointF(w.width() / 2, w.height() / 2)
    for kind, pos, buttons in ((QEvent.Type.MouseButtonPress, centre, Qt.MouseButton.LeftButton),
                               (QEvent.Type.MouseMove, centre + QPointF(60, 0),
                                Qt.MouseButton.LeftButton),
                               (QEvent.Type.MouseButtonRelease, centre + QPointF(60, 0),
                                Qt.MouseButton.NoButton)):
        ev = QMouseEvent(kind, pos, pos, Qt.MouseButton.LeftButton, buttons,
                         Qt.KeyboardModifier.NoModifier)
        QApplication.sendEvent(w, ev)
    assert view.glwin.opts["azimuth"] == pytest.approx(az - 30.0)
    assert view.camera_touched
    hmi.qtbot.mouseClick(view.fit_button, Qt.MouseButton.LeftButton)
    assert not view.camera_touched
