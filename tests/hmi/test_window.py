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
    st = hmi.wait_status(lambda s: s.paused or not s.moving, 3, "release pauses Home")
    j1 = st.joints_deg[0]
    assert 0.0 < j1 < 10.0
    hmi.settle(0.3)
    assert abs(hmi.status.joints_deg[0] - j1) < 0.5   # stays paused


def test_estop_key_latches_from_any_focus(hmi):
    hmi.power_on()
    hmi.window.nav.setFocus()
    hmi.qtbot.keyClick(hmi.window.nav, Qt.Key.Key_F12)
    hmi.wait_status(lambda s: s.estop_latched, 3, "e-stop latched")
    hmi.wait(lambda: hmi.window.safety.estop.property("latched") is True, 2, "latched look")
    assert not hmi.window.safety.power.isEnabled()
    assert "reset" in hmi.window.safety.power.toolTip().lower()
    hmi.qtbot.mouseClick(hmi.window.safety.reset, Qt.MouseButton.LeftButton)
    st = hmi.wait_status(lambda s: not s.estop_latched, 5, "reset")
    assert not st.moving
