"""Teach points as declarations in the program text: every edit keeps the rest intact."""

from __future__ import annotations

import pytest

from er50hmi.kinematics import Robot
from er50hmi.paths import example_programs_dir
from er50hmi.program import (
    TeachError,
    add_point,
    compile_program,
    delete_point,
    format_point,
    get_point,
    insert_point,
    list_points,
    next_free_name,
    rename_point,
    update_point,
)

Q_A = (-35.0, 0.0, -30.0, 0.0, -60.0, 20.0)
Q_B = (-35.0, 3.997271, -19.48904, 0.0, -45.49177, 20.0)

PROGRAM = """\
// Header comment: keep me.
# Second header line.

Point P0 = (1, 2, 3, 4, 5, 6) joints (0, 0, 0, 0, 30, 0) tool "flange";  // first point
    Point P1 = (7, 8, 9, 10, 11, 12);

MoveJ P0, 10;   // uses P0
loop: MoveJ P1, 20;
Jump loop, 2;
"""


def test_list_and_get(robot: Robot) -> None:
    pts = list_points(PROGRAM)
    assert [(p.name, p.line) for p in pts] == [("P0", 4), ("P1", 5)]
    assert pts[0].joints == (0, 0, 0, 0, 30, 0) and pts[0].tool == "flange"
    assert pts[1].joints is None and pts[1].tool is None
    assert get_point(PROGRAM, "P1").pose == (7, 8, 9, 10, 11, 12)
    with pytest.raises(TeachError, match="no point 'P7'"):
        get_point(PROGRAM, "P7")


def test_format_point_numbers() -> None:
    text = format_point("P3", (1.23456789, -0.00001, 3, 0, 180, -90.5),
                        (1.0000004, 2, 3, 4, 5, 6), "flange")
    assert text == ('Point P3 = (1.2346, 0, 3, 0, 180, -90.5) '
                    'joints (1, 2, 3, 4, 5, 6) tool "flange";')
    assert format_point("Q", (1, 2, 3, 4, 5, 6), None, None) == "Point Q = (1, 2, 3, 4, 5, 6);"


def test_add_point_auto_numbers_and_keeps_the_rest(robot: Robot) -> None:
    new, name = add_point(PROGRAM, None, robot.forward_pose(Q_A), Q_A, "flange")
    assert name == "P2"
    lines = new.splitlines()
    assert lines[5].startswith("    Point P2 = (825.1916, -577.8053, 992.966, ")
    assert new.replace(lines[5] + "\n", "") == PROGRAM
    p2 = get_point(new, "P2")
    assert p2.joints == Q_A and p2.tool == "flange"
    _, name = add_point(new, "Pick", (1, 2, 3, 4, 5, 6), None)
    assert name == "Pick"
    with pytest.raises(TeachError, match="'P0' already exists"):
        add_point(PROGRAM, "P0", (1, 2, 3, 4, 5, 6), None)
    with pytest.raises(TeachError, match="not a valid point name"):
        add_point(PROGRAM, "MoveL", (1, 2, 3, 4, 5, 6), None)
    with pytest.raises(TeachError, match="not a valid point name"):
        add_point(PROGRAM, "1P", (1, 2, 3, 4, 5, 6), None)
    with pytest.raises(TeachError, match="6 finite numbers"):
        add_point(PROGRAM, "Q", (1, 2, 3), None)


def test_next_free_name_fills_gaps() -> None:
    src = "Point P0 = (1,2,3,4,5,6);\nPoint P2 = (1,2,3,4,5,6);\n"
    assert next_free_name(src) == "P1"
    assert next_free_name("") == "P0"


def test_add_to_files_without_points() -> None:
    new, name = add_point("", None, (1, 2, 3, 4, 5, 6), None)
    assert (new, name) == ('Point P0 = (1, 2, 3, 4, 5, 6) tool "flange";\n', "P0")
    src = "// header\n\nloop:\nWait 1;\nJump loop;"
    new, _ = add_point(src, "Q", (1, 2, 3, 4, 5, 6), None, "flange")
    assert new == ('// header\n\nPoint Q = (1, 2, 3, 4, 5, 6) tool "flange";\n'
                   "loop:\nWait 1;\nJump loop;")
    no_newline = "Wait 1;"
    assert add_point(no_newline, "Q", (1, 2, 3, 4, 5, 6), None, None)[0] == \
        "Point Q = (1, 2, 3, 4, 5, 6);\nWait 1;"


def test_crlf_and_bom_are_kept() -> None:
    src = "\ufeff// c\r\nPoint P0 = (1, 2, 3, 4, 5, 6);\r\nWait 1;\r\n"
    new, _ = add_point(src, None, (1, 2, 3, 4, 5, 7), None, None)
    assert new == ("\ufeff// c\r\nPoint P0 = (1, 2, 3, 4, 5, 6);\r\n"
                   "Point P1 = (1, 2, 3, 4, 5, 7);\r\nWait 1;\r\n")
    assert delete_point(new, "P1") == src
    first = "\ufeffPoint P0 = (1, 2, 3, 4, 5, 6);\r\nWait 1;\r\n"
    assert delete_point(first, "P0") == "\ufeffWait 1;\r\n"
    ins, _ = insert_point(first, "Q", (1, 2, 3, 4, 5, 6), None, None, before="P0")
    assert ins.startswith("\ufeffPoint Q = (1, 2, 3, 4, 5, 6);\r\nPoint P0")


def test_insert_before_and_after() -> None:
    new, name = insert_point(PROGRAM, None, (1, 1, 1, 1, 1, 1), None, None, before="P1")
    assert name == "P2"
    assert new.splitlines()[4] == "    Point P2 = (1, 1, 1, 1, 1, 1);"
    new, _ = insert_point(PROGRAM, "Z", (1, 1, 1, 1, 1, 1), None, None, after="P0")
    assert new.splitlines()[4] == "Point Z = (1, 1, 1, 1, 1, 1);"
    assert new.splitlines()[3].endswith("// first point")
    with pytest.raises(TeachError, match="exactly one"):
        insert_point(PROGRAM, "Z", (1, 1, 1, 1, 1, 1), None)


def test_update_point_touches_only_its_declaration() -> None:
    new = update_point(PROGRAM, "P0", joints=(1, 2, 3, 4, 5, 6))
    line = new.splitlines()[3]
    assert line == ('Point P0 = (1, 2, 3, 4, 5, 6) joints (1, 2, 3, 4, 5, 6) tool "flange";'
                    "  // first point")
    assert new.splitlines()[:3] == PROGRAM.splitlines()[:3]
    assert new.splitlines()[4:] == PROGRAM.splitlines()[4:]
    new = update_point(PROGRAM, "P1", pose=(0, 0, 0, 0, 0, 1), tool="gripper")
    assert new.splitlines()[4] == '    Point P1 = (0, 0, 0, 0, 0, 1) tool "gripper";'
    with pytest.raises(TeachError, match="no point"):
        update_point(PROGRAM, "P9", pose=(0, 0, 0, 0, 0, 0))


def test_delete_point_refuses_while_used() -> None:
    with pytest.raises(TeachError, match=r"point 'P0' is still used at line 7"):
        delete_point(PROGRAM, "P0")
    src = PROGRAM.replace("MoveJ P0, 10;   // uses P0\n", "")
    new = delete_point(src, "P0")
    assert "P0" not in new and "first point" not in new
    assert new.splitlines()[:3] == PROGRAM.splitlines()[:3]
    two = "Point A = (1,2,3,4,5,6); Point B = (1,2,3,4,5,6);\nWait 1;\n"
    assert delete_point(two, "A") == "Point B = (1,2,3,4,5,6);\nWait 1;\n"


def test_delete_point_sees_uses_in_broken_statements() -> None:
    src = "Point A = (1,2,3,4,5,6);\nMoveL [A B];\nMoveJ A\n"
    with pytest.raises(TeachError, match="lines 2, 3"):
        delete_point(src, "A")


def test_rename_point_renames_uses_only() -> None:
    src = PROGRAM + "P0: MoveL [P0, P1];\nJump P0;\nMoveL (1, 2, 3, 4, 5, 6);\n"
    new = rename_point(src, "P0", "Home")
    assert "Point Home = (1, 2, 3, 4, 5, 6)" in new
    assert "MoveJ Home, 10;   // uses P0" in new       # comments are not code
    assert "P0: MoveL [Home, P1];" in new and "Jump P0;" in new  # labels keep their name
    with pytest.raises(TeachError, match="'P1' already exists"):
        rename_point(src, "P0", "P1")
    with pytest.raises(TeachError, match="no point"):
        rename_point(src, "Nope", "X")
    assert rename_point(src, "P0", "P0") == src


def test_teach_roundtrip_compiles(robot: Robot) -> None:
    """A teach session on the paper experiment: the result still compiles clean."""
    src = (example_programs_dir() / "paper_experiment.txt").read_text(encoding="utf-8")
    src, name = add_point(src, None, robot.forward_pose(Q_A), Q_A, "flange")
    assert name == "P4"
    src = rename_point(src, "P4", "取料点")
    src = src.replace("MoveJ P0, 10;", "MoveJ 取料点, 10;\nMoveJ P0, 10;")
    result = compile_program(src, robot=robot)
    assert result.ok, result.render()
    src = update_point(src, "取料点", robot.forward_pose(Q_B), Q_B)
    assert compile_program(src, robot=robot).ok
    # A pose edited by hand away from its joints: the compiler names the point.
    bad = update_point(src, "取料点", pose=(0, 0, 2000, 0, 0, 0))
    result = compile_program(bad, robot=robot)
    assert not result.ok and "point 取料点: the pose differs" in result.render()
