"""The Frames page: a guided 4-point TCP calibration from the actual joints, tools and user
frames defined, selected and deleted, and all of it in the cell folder across a restart."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt

from er50hmi.cellfolder import CellFolder
from er50hmi.kinematics.calibration import calibrate_user_frame
from er50hmi.kinematics.orientation import axis_angle_rows
from tests.hmi.conftest import make_hmi
from tests.hmi.moving import move_joints

KNOWN_TCP = np.array([40.0, -25.0, 180.0])
SEED = (0.0, 0.0, -20.0, 0.0, -60.0, 0.0)


def _rot(axis, deg):
    a = np.asarray(axis, dtype=float)
    return np.array(axis_angle_rows(a / np.linalg.norm(a), np.radians(deg)))[:3, :3]


def touch_joints(robot):
    """Joint sets whose flanges put the tip of KNOWN_TCP on one point, from four
    orientations (IK of the tip from tilted flange orientations)."""
    t0 = robot.forward(SEED)
    tip = t0[:3, :3] @ KNOWN_TCP + t0[:3, 3]
    out = []
    for tilt in (np.eye(3), _rot((1, 0, 0), 35), _rot((0, 1, 0), 35),
                 _rot((1, 1, 0), -30) @ _rot((0, 0, 1), 40)):
        r = t0[:3, :3] @ tilt
        t = np.eye(4)
        t[:3, :3] = r
        t[:3, 3] = tip - r @ KNOWN_TCP
        ik = robot.inverse(t, near=SEED)
        assert ik.ok, ik.reason
        out.append(tuple(round(float(v), 6) for v in ik.q_deg))
    return out


def _click(h, button):
    h.wait(button.isEnabled, 5, f"{button.text()} enabled ({button.toolTip()})")
    h.qtbot.mouseClick(button, Qt.MouseButton.LeftButton)


def _tool_pose(status, name):
    return next((p for k, n, p in status.frame_poses if k == "tool" and n == name), None)


def test_four_point_calibration_recovers_the_tcp_and_survives_a_restart(qtbot, tmp_path):
    gen = make_hmi(qtbot, tmp_path)
    h = next(gen)
    try:
        robot = h.ctx.robot
        page = h.page("frames")
        wiz = page.tool_calib
        page.tabs.setCurrentWidget(wiz)
        assert "Step 1 of 4" in wiz.step.text()
        h.power_on()
        for i, q in enumerate(touch_joints(robot)):
            move_joints(h, q)
            h.settle(0.15)
            _click(h, wiz.record)
            if i < 3:
                assert f"Step {i + 2} of 4" in wiz.step.text()
                assert not wiz.save.isEnabled() and "at least 4" in wiz.save.toolTip()
        h.wait(lambda: wiz.result is not None, 10, "the calibration result")
        res = wiz.result
        assert res.ok, res.reason
        assert np.abs(np.array(res.tcp_offset_mm) - KNOWN_TCP).max() < 0.01
        for row in range(4):                      # the residual of every touch, in mm
            text = wiz.table.item(row, 2).text()
            assert text.endswith(" mm") and float(text.split()[0]) < 0.01
        assert "40.00" in wiz.outcome.text() and "-25.00" in wiz.outcome.text()
        recorded = list(wiz.points)

        # A bad set (one orientation four times) is refused with the reason; nothing saved.
        wiz.set_points([recorded[0]] * 4)
        h.wait(lambda: wiz.result is not None, 10, "the refusal")
        assert not wiz.result.ok and "too similar" in wiz.outcome.text()
        assert not wiz.save.isEnabled() and "similar" in wiz.save.toolTip()
        wiz.set_points(recorded)
        h.wait(lambda: wiz.result is not None and wiz.result.ok, 10, "the result again")

        wiz.name.setText("probe")
        _click(h, wiz.save)
        st = h.wait_status(lambda s: "probe" in s.tools, 5, "the controller to know probe")
        assert np.allclose(_tool_pose(st, "probe"), (*KNOWN_TCP, 0, 0, 0), atol=0.01)
        saved = CellFolder(h.cell_dir).load_frames(robot).table.get("tool", "probe")
        assert saved is not None and np.allclose(saved.pose, (*KNOWN_TCP, 0, 0, 0), atol=0.01)

        # Select it: the controller's active tool changes, and the cell folder says so.
        page.tabs.setCurrentIndex(0)
        h.wait(lambda: page.tool_combo.findText("probe") >= 0, 3, "probe in the tool list")
        page.tool_combo.setCurrentText("probe")
        _click(h, page.select_tool)
        h.wait_status(lambda s: s.tool == "probe", 5, "probe active")
        h.wait(lambda: CellFolder(h.cell_dir).load_frames(robot).table.active_tool == "probe",
               5, "probe saved as active")
        tcp = h.status.tcp_pose
        flange = robot.forward(h.status.joints_deg)
        assert np.allclose(tcp[:3], flange[:3, :3] @ KNOWN_TCP + flange[:3, 3], atol=0.05)
    finally:
        gen.close()

    # A new HMI on the same cell folder starts with the tool, active.
    gen2 = make_hmi(qtbot, tmp_path)
    h2 = next(gen2)
    try:
        st = h2.status
        assert st.tool == "probe" and np.allclose(_tool_pose(st, "probe"),
                                                  (*KNOWN_TCP, 0, 0, 0), atol=0.01)
        page = h2.page("frames")
        names = [page.tool_table.item(r, 1).text() for r in range(page.tool_table.rowCount())]
        assert names == ["flange", "probe"]
        assert page.tool_table.item(1, 0).text() == "●"
    finally:
        gen2.close()


def test_entered_tool_user_frame_by_three_points_select_and_delete(hmi):
    robot = hmi.ctx.robot
    page = hmi.page("frames")
    form = page.tool_form
    form.set_values("flange", (0, 0, 100, 0, 0, 0))
    assert not form.define.isEnabled() and "robot file" in form.define.toolTip()
    form.set_values("base", (0, 0, 100, 0, 0, 0))
    assert not form.define.isEnabled()
    form.set_values("gripper", (0, 10, 120, 0, 90, 0))
    _click(hmi, form.define)
    hmi.wait_status(lambda s: "gripper" in s.tools, 5, "gripper defined")
    assert np.allclose(_tool_pose(hmi.status, "gripper"), (0, 10, 120, 0, 90, 0), atol=1e-6)
    hmi.wait(lambda: "Saved tool gripper" in page.message.text(), 3, "the message")

    # The 3-point user frame from the TCP of the active tool (flange) at three poses.
    wiz = page.user_calib
    page.tabs.setCurrentWidget(wiz)
    hmi.power_on()
    joints = [(0, 0, -20, 0, -60, 0), (8, 0, -20, 0, -60, 0), (0, 6, -20, 0, -60, 0)]
    for i, q in enumerate(joints):
        move_joints(hmi, q)
        hmi.settle(0.15)
        _click(hmi, wiz.buttons[i])
    hmi.wait(lambda: wiz.result is not None, 5, "the frame")
    points = [robot.forward(hmi_q)[:3, 3] for hmi_q in joints]
    expected = calibrate_user_frame(*points, robot.convention)
    assert wiz.result.ok and np.allclose(wiz.result.pose, expected.pose, atol=0.02)
    wiz.name.setText("table")
    _click(hmi, wiz.save)
    hmi.wait_status(lambda s: "table" in s.frames, 5, "the frame defined")
    page.tabs.setCurrentIndex(2)
    hmi.wait(lambda: page.frame_combo.findText("table") >= 0, 3, "table in the frame list")
    page.frame_combo.setCurrentText("table")
    _click(hmi, page.select_frame)
    hmi.wait_status(lambda s: s.frame == "table", 5, "table active")

    # Delete the tool (confirmed) and the active frame: the base frame takes over.
    page.confirm = lambda text: True
    page.tabs.setCurrentIndex(0)
    row = [page.tool_table.item(r, 1).text()
           for r in range(page.tool_table.rowCount())].index("gripper")
    page.tool_table.selectRow(row)
    _click(hmi, page.delete_tool)
    hmi.wait_status(lambda s: "gripper" not in s.tools, 5, "gripper deleted")
    hmi.wait(lambda: page.tool_table.rowCount() == 1, 3, "the row gone")
    assert not page.delete_tool.isEnabled()       # its selection did not pass to another row
    page.tabs.setCurrentIndex(2)
    hmi.wait(lambda: page.user_table.rowCount() == 1, 3, "the table row")
    page.user_table.selectRow(0)
    _click(hmi, page.delete_user)
    hmi.wait_status(lambda s: "table" not in s.frames and s.frame == "base", 5, "frame deleted")
    table = CellFolder(hmi.cell_dir).load_frames(robot).table
    assert table.get("tool", "gripper") is None and table.get("user", "table") is None
    assert table.active_frame == ""
