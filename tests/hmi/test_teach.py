"""The Teach page: the points of the open program, edited, moved to, saved and re-read."""

from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import Qt

from er50hmi.hmi import pointtable as pt
from er50hmi.motion.commands import Abort, MoveJ, OperatingMode
from er50hmi.motion.status import PauseReason
from er50hmi.program import teach
from er50hmi.program.files import ProgramStore
from tests.hmi.moving import move_joints

PROGRAM = "pick_and_place.txt"


def _open(hmi, name=PROGRAM):
    """Open ``name`` on the Program page (its tab's document is the Teach page's)."""
    doc = hmi.window.pages["program"].open_program(name)
    assert doc is not None
    return doc


def _close_all(hmi):
    prog = hmi.window.pages["program"]
    while prog.tabs.count():
        assert prog.close_tab(0)


def _click(hmi, button):
    hmi.wait(button.isEnabled, 5, f"{button.text()} enabled")
    hmi.qtbot.mouseClick(button, Qt.MouseButton.LeftButton)


def _line_of(text, needle):
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def _row(page, name):
    return [p.name for p in page.points].index(name)


def test_teach_record_insert_edit_delete_rename_save_round_trip(hmi):
    _close_all(hmi)
    page = hmi.page("teach")
    assert page.stack.currentIndex() == 0                      # no program: it says so
    assert "No program is open" in page.empty_label.text()
    hmi.qtbot.mouseClick(page.go_program, Qt.MouseButton.LeftButton)
    assert hmi.window.current_page.key == "program"
    doc = _open(hmi)
    page = hmi.page("teach")
    assert page.stack.currentIndex() == 1
    assert [p.name for p in page.points] == ["Pick", "AbovePick", "Place", "AbovePlace"]
    assert page.table.item(0, pt.CONFIG_COL).text() == "front up flip"   # J5 = -60
    robot = hmi.ctx.robot

    # Record at a pose of the robot: the actual joints, the TCP by FK with the active tool.
    hmi.power_on()
    q_rec = (10.0, 5.0, -10.0, 0.0, 30.0, 0.0)
    move_joints(hmi, q_rec)
    hmi.settle(0.2)
    _click(hmi, page.record)
    assert page.points[-1].name == "P0"
    p0 = page.points[-1]
    assert np.allclose(p0.joints, hmi.status.joints_deg, atol=1e-6)
    assert np.allclose(p0.joints, q_rec, atol=0.01)
    assert np.allclose(p0.pose, robot.forward_pose(p0.joints), atol=1e-3)
    assert p0.tool == "flange"

    # Insert before Pick: P1 is the first point now, recorded at the same pose.
    page.select_points(["Pick"])
    _click(hmi, page.insert_before)
    assert [p.name for p in page.points][:2] == ["P1", "Pick"]

    # Delete a used point: refused, naming the line; nothing changed.
    text = doc.text()
    page.select_points(["Pick"])
    _click(hmi, page.delete)
    assert doc.text() == text
    line = _line_of(text, "MoveL Pick, 50;")
    assert f"line {line}" in page.message.text()
    assert page.message.property("warning") is True
    # An unused one goes.
    page.select_points(["P1"])
    _click(hmi, page.delete)
    assert "P1" not in [p.name for p in page.points] and "Point P1" not in doc.text()
    assert page.current_point() is None           # nothing selected: nothing to act on
    assert not page.rename.isEnabled() and not page.move.isEnabled()

    # Rename through the dialog (replaced) renames the uses too.
    page.ask_name = lambda *a: "Grip"
    page.select_points(["Pick"])
    _click(hmi, page.rename)
    assert "MoveL Grip, 50;" in doc.text() and "MoveL Pick" not in doc.text()
    assert "Point Grip =" in doc.text() and "Point Pick =" not in doc.text()
    page.table.item(_row(page, "P0"), pt.NAME_COL).setText("Corner")    # or in the cell
    assert "Point Corner =" in doc.text()
    before = doc.text()
    for bad, why in (("1x", "not a valid point name"), ("MoveL", "not a valid point name"),
                     ("Place", "already exists")):
        page.table.item(_row(page, "Corner"), pt.NAME_COL).setText(bad)
        assert doc.text() == before and why in page.message.text(), bad
        assert page.table.item(_row(page, "Corner"), pt.NAME_COL).text() == "Corner"

    # Bad cell values: refused with the reason, the text and the table unchanged.
    r = _row(page, "Grip")
    x_col = pt.POSE_COLS.start
    shown = page.table.item(r, x_col).text()
    before = doc.text()
    for value, why in (("nan", "not a finite number"), ("1e9", "outside"),
                       ("5000", "unreachable"), ("abc", "not a number")):
        page.table.item(r, x_col).setText(value)
        assert doc.text() == before, value
        assert why in page.message.text(), (value, page.message.text())
        assert page.table.item(r, x_col).text() == shown
    assert "above max" in page.edit_cell(r, pt.JOINT_COLS.start, "400")
    assert "not a finite" in page.edit_cell(r, pt.JOINT_COLS.start + 2, "inf")
    assert doc.text() == before

    # A pose edit re-solves the joints near the old ones; a joint edit recomputes the pose.
    r = _row(page, "Corner")
    old = page.points[r]
    z_new = old.pose[2] + 10.0
    page.table.item(r, pt.POSE_COLS.start + 2).setText(f"{z_new:.4f}")
    moved = page.points[r]
    tcp = robot.forward(moved.joints)
    assert abs(tcp[2, 3] - z_new) < 1e-3 and abs(tcp[0, 3] - old.pose[0]) < 1e-3
    assert max(abs(a - b) for a, b in zip(moved.joints, old.joints, strict=True)) < 5.0
    assert page.edit_cell(r, pt.JOINT_COLS.start, "12.5") == ""
    moved = page.points[r]
    assert moved.joints[0] == 12.5
    assert np.allclose(moved.pose, robot.forward_pose(moved.joints), atol=1e-3)

    # Program lines from the selected points go to the editor's cursor.
    page.select_points(["Grip", "Corner"])
    page.motion.setCurrentText("MoveL")
    page.line_speed.setValue(80)
    with hmi.qtbot.waitSignal(hmi.ctx.hub.insert_program_text, timeout=2000) as sig:
        _click(hmi, page.insert_line)
    assert sig.args == ["MoveL [Grip, Corner], 80;"]
    assert "MoveL [Grip, Corner], 80;\n" in doc.text()        # the editor put it in
    page.motion.setCurrentText("MoveC")
    assert page.lines_text() == "MoveC Grip, Corner, 100;"

    # Save, then re-read the file from disk with another store: it round-trips.
    assert doc.modified
    _click(hmi, page.save)
    assert not doc.modified and "Saved" in page.message.text()
    again = ProgramStore(hmi.programs).open(PROGRAM).text
    assert again == doc.text()
    names = [p.name for p in teach.list_points(again)]
    assert names == ["Grip", "AbovePick", "Place", "AbovePlace", "Corner"]
    corner = teach.get_point(again, "Corner")
    assert corner.joints is not None and math.isclose(corner.joints[0], 12.5)
    # Undo on the page takes back one edit at a time: the inserted line, then the J1 edit.
    _click(hmi, page.undo)
    assert "MoveL [Grip, Corner]" not in doc.text()
    assert teach.get_point(doc.text(), "Corner").joints[0] == 12.5
    _click(hmi, page.undo)
    assert teach.get_point(doc.text(), "Corner").joints[0] != 12.5
    assert page.points[_row(page, "Corner")].joints[0] != 12.5      # the table follows


def _hold_until(hmi, button, predicate, timeout_s, what):
    """Press ``button`` and keep it pressed until ``predicate(status)``; a pause from a lapsed
    lease (a GUI stall on the loaded test machine) is answered by pressing again, as an
    operator would. The caller releases."""
    hmi.qtbot.mousePress(button, Qt.MouseButton.LeftButton)

    def check():
        s = hmi.status
        if s.paused and s.pause_reason is PauseReason.LEASE:
            hmi.qtbot.mouseRelease(button, Qt.MouseButton.LeftButton)
            hmi.qtbot.mousePress(button, Qt.MouseButton.LeftButton)
            hmi.settle(0.1)
        return predicate(s)

    hmi.wait(check, timeout_s, what)


def _at(joints):
    return lambda s: not s.moving and max(
        abs(a - b) for a, b in zip(s.joints_deg, joints, strict=True)) < 0.01


def test_move_to_point_is_hold_to_run_in_manual(hmi):
    doc = _open(hmi)
    page = hmi.page("teach")
    hmi.power_on()
    points = {p.name: p.joints for p in teach.list_points(doc.text())}
    page.select_points(["AbovePick"])
    page.move_speed.setValue(100)
    move = page.move
    hmi.wait(move.isEnabled, 5, "Move to point enabled")
    assert "hold" in move.text()
    # While another motion runs, Move to point is refused (it would queue behind it).
    hmi.controller.press_hold(hmi)
    try:
        hmi.controller.send(MoveJ(joints_deg=(0, 0, -10, 0, 30, 0), speed_percent=20))
        hmi.wait(lambda: not move.isEnabled() and "busy" in move.toolTip(), 5, "Move refused")
    finally:
        hmi.controller.release_hold(hmi)
    hmi.controller.send(Abort())
    hmi.wait(move.isEnabled, 10, "Move to point enabled again")
    try:
        _hold_until(hmi, move, lambda s: s.moving and s.joints_deg[0] < -3.0, 10, "on its way")
    finally:
        hmi.qtbot.mouseRelease(move, Qt.MouseButton.LeftButton)
    st = hmi.wait_status(lambda s: s.paused and not any(s.cmd_joint_vel_deg_s), 5,
                         "release pauses it, at rest")
    j1 = st.joints_deg[0]
    assert -35.0 < j1 < 0.0                        # on its way, not there
    hmi.settle(0.3)
    assert abs(hmi.status.joints_deg[0] - j1) < 0.5
    try:                                           # press again: it goes on, and arrives
        _hold_until(hmi, move, _at(points["AbovePick"]), 60, "the robot at AbovePick")
    finally:
        hmi.qtbot.mouseRelease(move, Qt.MouseButton.LeftButton)

    # Paused on the way to one point, a press for another point goes there (the paused
    # motion is abandoned, never resumed towards the old target).
    page.select_points(["AbovePlace"])
    hmi.wait(move.isEnabled, 5, "Move to point enabled")
    try:
        _hold_until(hmi, move, lambda s: s.moving and s.joints_deg[0] > -30.0, 10,
                    "towards AbovePlace")
    finally:
        hmi.qtbot.mouseRelease(move, Qt.MouseButton.LeftButton)
    hmi.wait_status(lambda s: s.paused and not any(s.cmd_joint_vel_deg_s), 5, "paused")
    page.select_points(["Pick"])
    try:
        _hold_until(hmi, move, _at(points["Pick"]), 60, "the robot at Pick")
    finally:
        hmi.qtbot.mouseRelease(move, Qt.MouseButton.LeftButton)

    # AUTOMATIC: a click, and the robot goes all the way.
    hmi.set_mode(OperatingMode.AUTOMATIC)
    page.select_points(["AbovePick"])
    hmi.wait(lambda: move.isEnabled() and "hold" not in move.text(), 5, "Move to point")
    hmi.qtbot.mouseClick(move, Qt.MouseButton.LeftButton)
    hmi.wait_status(_at(points["AbovePick"]), 60, "the robot at AbovePick")


def test_a_long_program_is_read_off_the_gui_thread_and_edited(hmi):
    n = 60
    lines = [f"Point Q{i} = (1200, {i}, 1000, 0, 90, 0);  // a station of the long line"
             for i in range(n)]
    lines += [f"MoveJ Q{i % n}, 30;" for i in range(120)]
    (hmi.programs / "long.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
    doc = _open(hmi, "long.txt")
    assert len(doc.text()) > 6000                     # read in a pool thread
    page = hmi.page("teach")
    hmi.wait(lambda: len(page.points) == n, 20, "all points in the table")
    assert page.table.rowCount() == n
    assert page.table.item(0, pt.CONFIG_COL).text() == "(pose only)"
    # A pose-only point stays one; a reachable pose edit is taken, an unreachable one not.
    r = _row(page, "Q7")
    assert page.edit_cell(r, pt.POSE_COLS.start + 2, "1010") == ""
    assert "Point Q7 = (1200, 7, 1010, 0, 90, 0);" in doc.text()
    assert "unreachable" in page.edit_cell(r, pt.POSE_COLS.start, "9000")
    assert page.rename_point("Q59", "Last") == ""
    hmi.wait(lambda: page.points and page.points[-1].name == "Last", 20, "the table follows")
    assert "MoveJ Last, 30;" in doc.text()
