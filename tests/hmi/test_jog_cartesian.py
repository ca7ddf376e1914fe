"""The Jog (Cartesian) page on the real motion process: the warning and its way out at
the wrist-singular home, +X in base (nothing else moves), one exact step, and the
frame selector (the tool frame's readout and jog axes)."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt

from er50hmi.motion.commands import CartesianAxis
from er50hmi.motion.status import GroupState
from tests.hmi.test_jog_joint import move_to, press_until, quiet

LEFT = Qt.MouseButton.LeftButton
X, Z = CartesianAxis.X, CartesianAxis.Z


def _still(s) -> bool:
    return (s.group_state is GroupState.STANDBY and s.tcp_speed_mm_s == 0.0
            and all(v == 0.0 for v in s.cmd_joint_vel_deg_s))


def _angle_diff(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def _settled(hmi):
    """The actual pose once the axes have caught up with the stopped setpoint."""
    hmi.wait_status(_still, 5, "standstill")
    hmi.wait_status(lambda s: max(abs(e) for e in s.following_error_deg) < 1e-4, 3,
                    "the axes to settle")
    return hmi.status.tcp_pose


def _hold(hmi, page, button, until, what):
    """Hold ``button`` until ``until()`` (pressing again after a lease lapse: see
    tests/hmi/test_jog_joint.py press_until), then release it."""
    press_until(hmi, page, button, until, what)
    hmi.qtbot.mouseRelease(button, LEFT)


def test_warning_way_out_x_in_base_step_and_tool_frame(hmi):
    quiet(hmi)
    page = hmi.page("jog-cartesian")
    hmi.power_on()
    plus_x = page.buttons[(X, 1)]
    assert plus_x.property("jog") == "true"

    # At the wrist-singular home: a visible warning naming the way out, jog refused.
    hmi.wait(page.warning.isVisible, 3, "the singularity warning")
    assert page.warning.property("warning") == "true"
    assert "J5" in page.warning.text() and "joint jog" in page.warning.text()
    hmi.wait(lambda: "singular" in plus_x.toolTip(), 2, "X+ refused for the singularity")
    assert not plus_x.isEnabled()
    assert page.to_joint.isVisible()
    hmi.qtbot.mouseClick(page.to_joint, LEFT)
    assert hmi.window.current_page.key == "jog-joint"
    page = hmi.page("jog-cartesian")

    move_to(hmi, (0, 0, 0, 0, 30, 0))
    hmi.wait(plus_x.isEnabled, 3, "X+ enabled off the singularity")
    assert "singular" not in page.warning.text()

    # +X in base: x grows, y, z and the orientation stay (0.01 mm / 0.01 deg).
    assert hmi.status.frame == "base"
    before = _settled(hmi)
    _hold(hmi, page, plus_x, lambda: hmi.status.tcp_pose[0] > before[0] + 4.0, "TCP along +X")
    after = _settled(hmi)
    assert after[0] > before[0] + 4.0
    assert abs(after[1] - before[1]) < 0.01 and abs(after[2] - before[2]) < 0.01
    for k in (3, 4, 5):
        assert _angle_diff(after[k], before[k]) < 0.01, (k, before, after)
    assert "released" in page.why.text()
    hmi.wait(lambda: page.in_base[X].text().split()[1] == f"{hmi.status.tcp_pose[0]:.3f}",
             1, "the readout to show the pose")

    # One incremental press of 1 mm: exactly 1 mm along +X.
    hmi.qtbot.mouseClick(page.steps.buttons[1.0], LEFT)
    _hold(hmi, page, plus_x, lambda: "step done" in page.why.text(), "the step to finish")
    stepped = _settled(hmi)
    assert abs(stepped[0] - after[0] - 1.0) < 0.01
    assert abs(stepped[1] - after[1]) < 0.01 and abs(stepped[2] - after[2]) < 0.01
    hmi.qtbot.mouseClick(page.steps.continuous, LEFT)

    # The tool frame: the readout and the jog axes change; +Z follows the tool's z.
    base_axes = page.axes_text.text()
    i = page.frame.findData("tool")
    assert i >= 0
    page.frame.setCurrentIndex(i)
    page.frame.activated.emit(i)
    hmi.wait_status(lambda s: s.frame == "tool", 3, "the tool frame selected")
    hmi.wait(lambda: page.head_frame.text().startswith("In tool"), 2, "the readout header")
    assert page.axes_text.text() != base_axes
    assert page.in_frame[X].text() == "—"
    z_tool = page.frame_axes(hmi.status)[:, 2]
    start = np.array(_settled(hmi)[:3])
    _hold(hmi, page, page.buttons[(Z, 1)],
          lambda: np.linalg.norm(np.array(hmi.status.tcp_pose[:3]) - start) > 4.0,
          "TCP along the tool's +Z")
    d = np.array(_settled(hmi)[:3]) - start
    assert float(np.dot(d, z_tool)) > 4.0
    assert np.linalg.norm(d - np.dot(d, z_tool) * z_tool) < 0.01


def test_warning_near_a_joint_limit_offers_joint_jog(hmi):
    quiet(hmi)
    page = hmi.page("jog-cartesian")
    hmi.power_on()
    move_to(hmi, (0, 0, 0, 0, hmi.status.joint_max_deg[4] - 1.0, 0))
    hmi.wait(lambda: "range limit" in page.warning.text(), 3, "the joint-limit warning")
    assert page.warning.isVisible() and "J5" in page.warning.text()
    assert page.to_joint.isVisible()

    # A user frame turned 90 deg about z: it appears in the selector; chosen, the jog
    # axes are its axes and the readout is the TCP in it (the core's numbers).
    from er50hmi.motion import commands as c

    hmi.controller.send(c.DefineFrame(name="table", kind="user",
                                      pose=(100.0, 0.0, 0.0, 0.0, 0.0, 90.0)))
    hmi.wait(lambda: page.frame.findData("table") >= 0, 3, "the user frame listed")
    i = page.frame.findData("table")
    page.frame.setCurrentIndex(i)
    page.frame.activated.emit(i)
    st = hmi.wait_status(lambda s: s.frame == "table", 3, "the user frame selected")
    r = page.frame_axes(st)
    assert np.allclose(r[:, 0], (0, 1, 0), atol=1e-9) and np.allclose(r[:, 2], (0, 0, 1))
    hmi.wait(lambda: page.in_frame[X].text().split()[1] == f"{hmi.status.tcp_pose_frame[0]:.3f}",
             1, "the readout in the user frame")
    assert page.in_frame[X].text() != page.in_base[X].text()
    assert "+X (+0.00, +1.00, +0.00)" in page.axes_text.text().replace("\u00a0", " ")
