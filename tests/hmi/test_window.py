"""The main window: connection, header, the safety column and the E-stop key."""

from __future__ import annotations

from PySide6.QtCore import Qt


def test_window_connects_and_powers_on_from_the_button(hmi):
    assert "connected" in hmi.window.header.connection.text()
    assert not hmi.window.banner.isVisible()
    power = hmi.window.safety.power
    assert power.isEnabled() and power.text() == "Power on"
    hmi.qtbot.mouseClick(power, Qt.MouseButton.LeftButton)
    hmi.wait_status(lambda s: s.powered, 10, "power on")
    hmi.wait(lambda: power.text() == "Power off", 2, "the button to say Power off")


def test_home_is_hold_to_run_in_manual(hmi):
    hmi.power_on()
    hmi.move_joints((10, 0, 0, 0, 20, 0))
    home = hmi.window.safety.home
    hmi.wait(lambda: home.isEnabled(), 2, "Home enabled")
    hmi.qtbot.mousePress(home, Qt.MouseButton.LeftButton)
    hmi.wait_status(lambda s: s.moving, 3, "homing starts")
    hmi.settle(0.3)
    hmi.qtbot.mouseRelease(home, Qt.MouseButton.LeftButton)
    st = hmi.wait_status(lambda s: s.paused and not any(s.cmd_joint_vel_deg_s), 3,
                         "release pauses Home at standstill")
    j1 = st.joints_deg[0]
    assert 0.0 < j1 < 10.0, f"J1 {j1} after release: Home should have moved part of the way"
    hmi.settle(0.3)
    assert abs(hmi.status.joints_deg[0] - j1) < 0.5   # stays paused


def test_estop_key_latches_from_any_focus(hmi):
    hmi.power_on()
    hmi.window.nav.setFocus()
    hmi.qtbot.keyClick(hmi.window.nav, Qt.Key.Key_F12)
    hmi.wait_status(lambda s: s.estop_latched, 3, "e-stop latched")
    hmi.wait(lambda: hmi.window.safety.estop.property("latched") is True, 2, "latched look")
    hmi.wait_status(lambda s: not s.powered, 5, "the drives off after the e-stop ramp")
    hmi.settle(0.1)
    assert not hmi.window.safety.power.isEnabled()
    assert "reset" in hmi.window.safety.power.toolTip().lower()
    hmi.qtbot.mouseClick(hmi.window.safety.reset, Qt.MouseButton.LeftButton)
    st = hmi.wait_status(lambda s: not s.estop_latched, 5, "reset")
    assert not st.moving


def test_lost_controller_banner_disables_motion_and_reconnects(hmi):
    hmi.power_on()
    hmi.controller.cell.kill_motion_process()
    hmi.wait(lambda: hmi.window.banner.isVisible(), 5, "the banner")
    assert "Controller lost" in hmi.window.banner.text.text()
    safety = hmi.window.safety
    assert not safety.power.isEnabled() and "controller lost" in safety.power.toolTip()
    assert not safety.home.isEnabled()
    assert safety.estop.isEnabled()
    hmi.qtbot.mouseClick(safety.estop, Qt.MouseButton.LeftButton)  # sent anyway, no crash
    assert hmi.window.banner.retry_button.isVisible()
    hmi.qtbot.mouseClick(hmi.window.banner.retry_button, Qt.MouseButton.LeftButton)
    hmi.wait(lambda: hmi.controller.connected, 30, "the new motion process")
    hmi.wait(lambda: not hmi.window.banner.isVisible(), 2, "the banner to go")
    st = hmi.status
    assert not st.powered and not st.moving   # a new controller never starts motion


def test_frozen_motion_process_shows_not_responding(hmi):
    import os
    import signal

    pid = hmi.controller.cell._proc.pid
    os.kill(pid, signal.SIGSTOP)
    try:
        hmi.wait(lambda: hmi.window.banner.isVisible()
                 and "not responding" in hmi.window.banner.text.text(), 5, "not responding")
        assert not hmi.window.safety.power.isEnabled()
        assert hmi.window.safety.estop.isEnabled()
    finally:
        os.kill(pid, signal.SIGCONT)
    hmi.wait(lambda: not hmi.window.banner.isVisible(), 5, "responding again")
    assert hmi.window.safety.power.isEnabled()


def test_close_while_moving_asks_then_stops_and_powers_off(hmi):
    from er50hmi.motion import commands as c

    hmi.set_mode(c.OperatingMode.AUTOMATIC)
    hmi.power_on()
    hmi.controller.send(c.MoveJ(joints_deg=(90, 0, 0, 0, 30, 0), speed_percent=5))
    hmi.wait_status(lambda s: s.moving, 3, "moving")
    asked = []
    hmi.window.confirm_close = lambda: asked.append(1) or False
    hmi.window.close()
    assert asked and hmi.window.isVisible() and hmi.status.moving   # refused: still running
    cell = hmi.controller.cell
    proc = cell._proc
    hmi.window.confirm_close = lambda: True
    hmi.window.close()
    assert not hmi.window.isVisible()
    proc.join(10)
    assert not proc.is_alive()   # the motion process ended
    # It stopped on the path and switched off before ending (the last snapshot it wrote).
    last = cell._last_status
    assert not last.powered and last.joints_deg[0] < 89


def test_window_remembers_page_and_geometry(qtbot, tmp_path):
    from tests.hmi.conftest import make_hmi

    gen = make_hmi(qtbot, tmp_path)
    h = next(gen)
    h.window.show_page("frames")
    from PySide6.QtCore import QSize

    h.window.resize(h.window.minimumSizeHint().expandedTo(QSize(1300, 850)) + QSize(40, 30))
    # The resize reaches the dock layout through the event loop, as an operator's does.
    h.settle(0.3)
    size = h.window.size()
    gen.close()
    gen = make_hmi(qtbot, tmp_path)
    h = next(gen)
    try:
        assert h.window.current_page.key == "frames"
        assert h.window.size() == size
    finally:
        gen.close()


def test_background_jobs_and_posts_answer_on_the_gui_thread(hmi):
    import threading

    gui = threading.get_ident()
    seen = []
    hmi.controller.run_in_background(
        lambda: threading.get_ident(),
        lambda worker: seen.append(("done", worker, threading.get_ident())))
    threading.Thread(target=lambda: hmi.controller.post(
        lambda: seen.append(("post", 0, threading.get_ident())))).start()
    hmi.wait(lambda: len(seen) == 2, 5, "both callbacks")
    assert all(t == gui for _, _, t in seen)
    assert next(w for k, w, _ in seen if k == "done") != gui


def test_estop_key_works_inside_a_modal_dialog_and_a_dialog_ends_a_hold(hmi):
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication, QMessageBox

    hmi.power_on()
    home = hmi.window.safety.home
    hmi.controller.press_hold(home)   # as if Home were held when the dialog opens
    seen = {}

    def in_dialog():
        box = QApplication.activeModalWidget()
        seen["held_in_dialog"] = hmi.controller.holding
        hmi.qtbot.keyClick(box, Qt.Key.Key_F12)
        seen["latched"] = True
        box.done(0)

    box = QMessageBox(QMessageBox.Icon.Information, "x", "a dialog", parent=hmi.window)
    QTimer.singleShot(300, in_dialog)
    box.exec()
    hmi.wait_status(lambda s: s.estop_latched, 3, "e-stop from inside the dialog")
    assert seen["latched"]
    assert not seen["held_in_dialog"], "opening a dialog must end a hold-to-run press"
    assert not hmi.controller.holding


def test_start_up_as_er50hmi_does_never_lets_the_heartbeat_lapse(qtbot, tmp_path):
    """The motion process starts first, the window is built and shown, the 3D view and
    plots come after the first frame: the GUI thread keeps ticking through all of it,
    so no 'heartbeat lost' alarm greets the operator."""
    from er50hmi.app import CellChoice
    from er50hmi.hmi.main import HmiOptions, build
    from er50hmi.motion.status import EventCode

    (tmp_path / "cell").mkdir()
    (tmp_path / "programs").mkdir()
    opts = HmiOptions(choice=CellChoice(cell_dir=str(tmp_path / "cell")),
                      programs_dir=str(tmp_path / "programs"), lang="en")
    _app, window, ctx = build(opts, connect=True)
    window.confirm_close = lambda: True
    window.show()
    try:
        ctl = ctx.controller
        qtbot.waitUntil(lambda: ctl.connected and window.plots is not None, timeout=30_000)
        qtbot.wait(1500)       # past the worker's first-heartbeat grace and the timeout
        lapses = [e for e in ctl.events if e.code is EventCode.HEARTBEAT]
        assert not lapses, lapses
        assert window.view3d is not None and window.view_dock.widget() is window.view3d
    finally:
        window.close()
        ctx.controller.shutdown()
        window.deleteLater()
        qtbot.wait(1)
