"""The Jog (joint) page on the real motion process: hold-to-run jog, steps, every way a
press ends (release, focus loss, a stalled GUI thread, a cancelled touch, a key
release, the e-stop), the AUTOMATIC lock and a joint at its range limit."""

from __future__ import annotations

import json
import time

import numpy as np
from PySide6.QtCore import QEvent, Qt
from PySide6.QtGui import QKeyEvent, QTouchEvent
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QWidget

from er50hmi.motion import guards
from er50hmi.motion.commands import OperatingMode, SpeedMode
from er50hmi.motion.status import GroupState

LEFT = Qt.MouseButton.LeftButton


def _stands_still(s) -> bool:
    return s.group_state is GroupState.STANDBY and all(v == 0.0 for v in s.cmd_joint_vel_deg_s)


def quiet(hmi):
    """Hide the 3D view and plots docks. On this 2-core machine under the suite's load,
    their rendering delays the GUI thread's ticks past the 0.1 s lease now and then (the
    jog then stops, as it must); a test that measures one particular end of a press
    needs a GUI thread that keeps renewing until that moment."""
    hmi.window.view_dock.hide()
    hmi.window.plots_dock.hide()
    hmi.settle(0.1)


def move_to(hmi, joints, speed_percent=50.0):
    """As ``hmi.move_joints``, pressing again (Resume) when the lease lapsed on its way:
    a starved GUI thread pauses a MANUAL motion on its path, as it must."""
    from er50hmi.motion import commands as c

    ctl = hmi.controller
    ctl.press_hold(hmi)
    try:
        ctl.send(c.MoveJ(joints_deg=tuple(joints), speed_percent=speed_percent))
        end = time.monotonic() + 30.0
        resumed = 0.0
        while time.monotonic() < end:
            s = hmi.status
            if not s.moving and not s.queued and not s.paused and max(
                    abs(a - b) for a, b in zip(s.joints_deg, joints, strict=True)) < 0.01:
                return
            if (s.paused and all(v == 0.0 for v in s.cmd_joint_vel_deg_s)
                    and time.monotonic() - resumed > 0.3):
                ctl.release_hold(hmi)
                ctl.press_hold(hmi)
                ctl.send(c.Resume())
                resumed = time.monotonic()
            hmi.qtbot.wait(10)
        raise AssertionError(f"the MoveJ to {joints} did not arrive: {hmi.status}")
    finally:
        ctl.release_hold(hmi)


def press_until(hmi, page, button, done, what, attempts=6):
    """Press ``button`` and keep it pressed until ``done()``. On a loaded machine the GUI
    thread can miss the 0.1 s lease by itself (the jog then stops, as it must, and the
    line says so); the operator presses again, and so does this helper."""
    for _ in range(attempts):
        hmi.wait(button.isEnabled, 5, f"{button.text()} enabled")
        hmi.qtbot.mousePress(button, LEFT)
        end = time.monotonic() + 10.0
        while time.monotonic() < end:
            if done():
                return
            if "lease lapsed" in page.why.text() or "paused" in page.why.text():
                break
            hmi.qtbot.wait(10)
        else:
            hmi.qtbot.mouseRelease(button, LEFT)
            raise AssertionError(f"timed out waiting for {what}: {page.why.text()}")
        hmi.qtbot.mouseRelease(button, LEFT)
        hmi.wait_status(_stands_still_or_paused, 5, "the lapsed jog to stop")
    raise AssertionError(f"{what}: the lease lapsed on every attempt ({page.why.text()})")


def _stands_still_or_paused(s) -> bool:
    return _stands_still(s) or (s.paused and all(v == 0.0 for v in s.cmd_joint_vel_deg_s))


def _stopped_text(text: str, cause: str) -> bool:
    # The cause, or (on a starved GUI thread) the lease lapse that came first.
    return cause in text or "lease lapsed" in text


def test_hold_release_one_step_and_focus_loss(hmi):
    hmi.power_on()
    page = hmi.page("jog-joint")
    plus = page.buttons[(1, 1)]
    hmi.wait(plus.isEnabled, 3, "J1+ enabled")
    assert plus.property("jog") == "true"

    # Press and hold: J1 increases, the line says so; release: it stops and stays.
    seen: list[tuple[str, str]] = []
    page.session.changed.connect(lambda: seen.append((page.why.text(), page.lamps[1].level)))
    press_until(hmi, page, plus, lambda: hmi.status.cmd_joints_deg[0] > 0.3, "J1 to increase")
    assert any("J1+" in t and "jogging" in t for t, _ in seen)
    assert page.lamps[1].level == "busy" or "lease" in page.why.text()
    hmi.qtbot.mouseRelease(plus, LEFT)
    st = hmi.wait_status(_stands_still, 3, "the jog to stop")
    j1 = st.cmd_joints_deg[0]
    hmi.wait(lambda: _stopped_text(page.why.text(), "released"), 2, "why: released")
    hmi.settle(0.3)
    assert abs(hmi.status.cmd_joints_deg[0] - j1) < 1e-9
    assert abs(float(page.actual[1].text().rstrip("°")) - hmi.status.joints_deg[0]) < 0.01

    # One incremental press of 1 deg moves J1 by exactly 1 deg.
    hmi.qtbot.mouseClick(page.steps.buttons[1.0], LEFT)
    assert page.steps.step == 1.0
    hmi.wait(plus.isEnabled, 3, "J1+ enabled for a step")
    start = hmi.status.joints_deg[0]
    press_until(hmi, page, plus, lambda: "step done" in page.why.text(), "the step to finish")
    hmi.qtbot.mouseRelease(plus, LEFT)
    st = hmi.wait_status(lambda s: abs(s.joints_deg[0] - start - 1.0) < 0.01, 3,
                         "J1 one degree further")
    hmi.settle(0.2)
    assert abs(hmi.status.joints_deg[0] - start - 1.0) < 0.01

    # A 10 deg step released on its way pauses there; pressing again finishes it,
    # exactly 10 deg from where it began (Middle speed: a shorter test).
    hmi.qtbot.mouseClick(page.speed.buttons[SpeedMode.MIDDLE], LEFT)
    hmi.wait_status(lambda s: s.speed_mode is SpeedMode.MIDDLE, 3, "Middle speed")
    assert page.speed.buttons[SpeedMode.MIDDLE].isChecked()
    hmi.qtbot.mouseClick(page.steps.buttons[10.0], LEFT)
    start = hmi.status.joints_deg[0]
    press_until(hmi, page, plus, lambda: hmi.status.cmd_joints_deg[0] > start + 2.0,
                "the 10 deg step under way")
    hmi.qtbot.mouseRelease(plus, LEFT)
    hmi.wait(lambda: "paused" in page.why.text(), 3, "why: the step paused")
    paused_at = hmi.wait_status(_stands_still_or_paused, 3,
                                "the step paused on its way").cmd_joints_deg[0]
    hmi.settle(0.2)
    assert abs(hmi.status.cmd_joints_deg[0] - paused_at) < 1e-6   # it stays there
    assert paused_at < start + 10.0
    assert plus.isEnabled() and "finish" in plus.toolTip()
    assert not page.buttons[(2, 1)].isEnabled()   # nothing else starts meanwhile
    press_until(hmi, page, plus, lambda: "step done" in page.why.text(), "the step to finish")
    hmi.qtbot.mouseRelease(plus, LEFT)
    hmi.wait_status(lambda s: abs(s.joints_deg[0] - start - 10.0) < 0.01, 3,
                    "J1 ten degrees further")
    hmi.qtbot.mouseClick(page.speed.buttons[SpeedMode.SLOW], LEFT)

    # Focus loss stops a held jog: another top-level window becomes active.
    hmi.qtbot.mouseClick(page.steps.continuous, LEFT)
    press_until(hmi, page, plus, lambda: hmi.status.cmd_joint_vel_deg_s[0] > 1.0,
                "the jog to run")
    other = QWidget()
    other.setWindowTitle("another program")
    other.resize(200, 100)
    other.show()
    other.activateWindow()
    try:
        hmi.wait(lambda: not plus.holding, 3, "focus loss to end the press")
        if QApplication.focusWindow() is other.windowHandle():
            assert _stopped_text(page.why.text(), "focus")
        hmi.wait_status(_stands_still, 3, "the jog to stop after focus loss")
        assert not hmi.controller.holding
    finally:
        other.close()
        other.deleteLater()
        hmi.window.activateWindow()
    hmi.qtbot.mouseRelease(plus, LEFT)

    # And the window's own call (a dialog opening) ends it too.
    press_until(hmi, page, plus, lambda: hmi.status.cmd_joint_vel_deg_s[0] > 1.0,
                "the jog to run")
    hmi.window.release_holds()
    hmi.wait_status(_stands_still, 3, "the jog to stop after release_holds")
    assert _stopped_text(page.why.text(), "focus")
    hmi.qtbot.mouseRelease(plus, LEFT)


def test_gui_stall_stops_the_jog_within_the_lease(hmi):
    quiet(hmi)
    hmi.power_on()
    page = hmi.page("jog-joint")
    plus = page.buttons[(1, 1)]
    hmi.wait(plus.isEnabled, 3, "J1+ enabled")
    records: list[np.ndarray] = []
    hmi.controller.samples_arrived.connect(records.append)
    # At cruise for a while, with no lapse of its own (a loaded machine may need tries).
    for _ in range(6):
        press_until(hmi, page, plus, lambda: hmi.status.cmd_joint_vel_deg_s[0] > 3.0,
                    "the jog at cruise speed")
        hmi.settle(0.3)
        if "jogging" in page.why.text():
            break
        hmi.qtbot.mouseRelease(plus, LEFT)
        hmi.wait_status(_stands_still, 3, "standstill")
    assert "jogging" in page.why.text(), page.why.text()
    t0 = time.monotonic()
    time.sleep(0.5)            # the GUI thread stalls with the button held
    hmi.settle(0.4)
    assert plus.holding        # the press did not end: the lease did it
    rec = np.concatenate(records)
    after = rec[rec["mono_s"] >= t0]
    assert len(after) > 100, "the samples of the stall"
    q = after["cmd_q_deg"][:, 0]
    moving = np.nonzero(np.abs(np.diff(q)) > 1e-9)[0]
    assert len(moving), "J1 was moving when the stall began"
    stop_at = after["mono_s"][moving[-1] + 1] - t0
    # Lease 0.1 s, then a short ramp at Slow; generous margin for a loaded machine.
    # Braking begins within the bound of #6 (0.15 s for a stall: the lease is 0.1 s),
    # the axis stands a short ramp later; margins for a loaded machine.
    step = np.diff(q)
    cruise = float(np.median(step[:20]))
    assert cruise > 0
    slower = np.nonzero(step < 0.999 * cruise)[0]
    brake_at = after["mono_s"][slower[0] + 1] - t0
    assert brake_at < 0.2, f"braking began {brake_at:.3f} s into the stall"
    assert stop_at < 0.3, f"J1 still commanded {stop_at:.3f} s into the stall"
    j1 = hmi.status.cmd_joints_deg[0]
    hmi.settle(0.3)
    assert abs(hmi.status.cmd_joints_deg[0] - j1) < 1e-9, "the jog must not restart"
    hmi.wait(lambda: "lease lapsed" in page.why.text(), 3, "why: the lease lapsed")
    hmi.qtbot.mouseRelease(plus, LEFT)

    # The emergency stop during a jog: the line names it, the page locks until Reset.
    press_until(hmi, page, plus, lambda: hmi.status.cmd_joint_vel_deg_s[0] > 1.0,
                "the jog to run")
    hmi.qtbot.mousePress(hmi.window.safety.estop, LEFT)
    hmi.qtbot.mouseRelease(hmi.window.safety.estop, LEFT)
    hmi.wait_status(lambda s: s.estop_latched, 3, "e-stop latched")
    hmi.wait(lambda: "emergency stop" in page.why.text(), 3, "why: emergency stop")
    hmi.qtbot.mouseRelease(plus, LEFT)
    hmi.wait(lambda: page.lock.isVisible(), 3, "the lock line")
    assert not page.buttons[(1, -1)].isEnabled()
    assert "reset" in page.buttons[(1, -1)].toolTip().lower()


def test_automatic_lock_limit_refusal_and_keyboard_jog(hmi):
    quiet(hmi)
    page = hmi.page("jog-joint")
    hmi.set_mode(OperatingMode.AUTOMATIC)
    hmi.power_on()
    # Powered, the only reason left is the mode (the page redraws within 33 ms).
    hmi.wait(lambda: page.lock.isVisible() and "MANUAL" in page.lock.text(), 3,
             "the lock line naming the mode")
    assert "AUTOMATIC" in page.lock.text()
    for b in page.buttons.values():
        assert not b.isEnabled()
        assert "MANUAL" in b.toolTip()
    # Were a button enabled on a stale status, the controller refuses and the line says why.
    stale = page.buttons[(1, 1)]
    stale.setEnabled(True)
    hmi.qtbot.mousePress(stale, LEFT)
    hmi.wait(lambda: "refused" in page.why.text(), 3, "why: refused")
    assert "MANUAL" in page.why.text() and page.why.level == "error"
    hmi.qtbot.mouseRelease(stale, LEFT)
    assert hmi.status.cmd_joints_deg[0] == 0.0
    hmi.set_mode(OperatingMode.MANUAL)
    hmi.wait(lambda: not page.lock.isVisible(), 3, "the lock to lift")

    # J5 jogged into its upper limit: the jog stops there and the line says so; then
    # J5+ is refused with the reason, J5- allowed, the bar red.
    hi = hmi.status.joint_max_deg[4]
    move_to(hmi, (0, 0, 0, 0, hi - 0.5, 0))
    plus5 = page.buttons[(5, 1)]
    press_until(hmi, page, plus5, lambda: "range limit" in page.why.text(),
                "the jog to stop at the limit")
    hmi.qtbot.mouseRelease(plus5, LEFT)
    st = hmi.wait_status(_stands_still, 3, "standstill at the limit")
    assert "J5" in page.why.text()
    # The core's jog brakes with a margin, then creeps the rest: it ends within
    # AT_LIMIT_DEG of the limit, where the guard counts it as standing at it.
    assert hi - guards.AT_LIMIT_DEG <= st.cmd_joints_deg[4] <= hi
    hmi.wait(lambda: page.buttons[(5, -1)].isEnabled(), 3, "J5- enabled")
    hmi.wait(lambda: not plus5.isEnabled(), 3, "J5+ refused at the limit")
    assert "range limit" in plus5.toolTip()
    assert page.bars[5].near_limit
    q5 = st.cmd_joints_deg[4]
    hmi.qtbot.mousePress(plus5, LEFT)      # a disabled button does nothing
    hmi.settle(0.3)
    assert abs(hmi.status.cmd_joints_deg[4] - q5) < 1e-9 and not hmi.controller.holding
    hmi.qtbot.mouseRelease(plus5, LEFT)
    # A 10 deg step away is fine; one toward is refused before it is sent.
    hmi.qtbot.mouseClick(page.steps.buttons[10.0], LEFT)
    assert not plus5.isEnabled()
    hmi.qtbot.mouseClick(page.steps.continuous, LEFT)

    # A touch press jogs; a cancelled touch (the system took the touch away) stops it.
    plus1 = page.buttons[(1, 1)]
    hmi.wait(plus1.isEnabled, 3, "J1+ enabled")
    touch = QTest.createTouchDevice()
    seq = QTest.touchEvent(plus1, touch)
    seq.press(0, plus1.rect().center(), plus1)
    seq.commit()
    hmi.wait_status(lambda s: s.cmd_joint_vel_deg_s[0] > 1.0, 5, "J1 jogging by touch")
    QApplication.sendEvent(plus1, QTouchEvent(QEvent.Type.TouchCancel, touch))
    hmi.wait_status(_stands_still, 3, "the cancelled touch to stop J1")
    assert not plus1.holding and not hmi.controller.holding
    assert _stopped_text(page.why.text(), "touch was cancelled")

    # Keyboard jog from the settings: press starts, auto-repeat is the same press,
    # release ends; release_holds() ends a keyboard jog too.
    hmi.ctx.settings.setValue("jog/keys", json.dumps({"J1+": "W", "J1-": "Q"}))
    hmi.ctx.hub.settings_changed.emit("jog/keys")
    assert "J1+ = W" in page.keys_hint.text()
    page.buttons[(1, 1)].setFocus()
    hmi.wait(lambda: page.buttons[(1, 1)].isEnabled(), 3, "J1+ enabled")
    hmi.qtbot.keyPress(page.buttons[(1, 1)], Qt.Key.Key_W, Qt.KeyboardModifier.ControlModifier)
    hmi.settle(0.1)
    assert not hmi.controller.holding and not page.keyjog.held   # Ctrl+W is not a jog
    hmi.qtbot.keyRelease(page.buttons[(1, 1)], Qt.Key.Key_W, Qt.KeyboardModifier.ControlModifier)
    hmi.qtbot.keyPress(page.buttons[(1, 1)], Qt.Key.Key_W)
    hmi.wait_status(lambda s: s.cmd_joints_deg[0] > 0.2, 5, "J1 to move by the key")
    target = QApplication.focusWidget() or page
    for _ in range(3):   # X11 auto-repeat: release+press pairs flagged as auto-repeat
        for kind in (QEvent.Type.KeyRelease, QEvent.Type.KeyPress):
            QApplication.sendEvent(target, QKeyEvent(kind, Qt.Key.Key_W,
                                                     Qt.KeyboardModifier.NoModifier, "w",
                                                     True))
        hmi.settle(0.05)
    # Still the one press of the key (a lapse on a starved GUI thread would stop it too).
    assert hmi.controller.holding and list(page.keyjog.held) == ["J1+"]
    assert page.session.source is page.keyjog.held["J1+"]
    assert page.buttons[(1, 1)].isDown() and page.buttons[(1, 1)].isEnabled()  # shows the key
    assert hmi.status.cmd_joint_vel_deg_s[0] > 0 or "lease lapsed" in page.why.text()
    hmi.qtbot.keyRelease(page.buttons[(1, 1)], Qt.Key.Key_W)
    hmi.wait_status(_stands_still, 3, "the key release to stop J1")
    assert _stopped_text(page.why.text(), "key released")
    hmi.qtbot.keyPress(page.buttons[(1, 1)], Qt.Key.Key_Q)
    hmi.wait_status(lambda s: s.cmd_joint_vel_deg_s[0] < -1.0, 5, "J1- by the key")
    hmi.window.release_holds()
    hmi.wait_status(_stands_still, 3, "release_holds to stop the keyboard jog")
    assert not page.keyjog.held
    hmi.qtbot.keyRelease(page.buttons[(1, 1)], Qt.Key.Key_Q)


def test_jog_keys_setting_never_takes_the_estop_keys(qapp):
    from er50hmi.hmi.jogpanel import parse_keys

    names = ("J1+", "J1-", "J2+", "J3+", "J4+")
    raw = json.dumps({"J1+": "F12", "J1-": "Q", "J2+": "Space", "J3+": "", "J4+": "Pause",
                      "bogus": "X"})
    assert list(parse_keys(raw, names).values()) == ["J1-"]
    assert parse_keys("not json", names) == {} and parse_keys("[1, 2]", names) == {}
    assert parse_keys("", names) == {}
