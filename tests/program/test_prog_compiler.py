"""The compiler's products: steps, points, rendering, options, the shipped examples."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from er50hmi.kinematics import Frame, Robot
from er50hmi.paths import example_programs_dir
from er50hmi.program import (
    DEFAULT_LINEAR_SPEED_MM_S,
    Jump,
    MoveC,
    MoveJ,
    MoveL,
    Program,
    Wait,
    compile_program,
    execution_order,
)
from er50hmi.program.diagnostics import Diagnostic, Severity, caret_line

A = ('Point A = (825.1916, -577.8053, 992.966, -160, 120, 145) '
     'joints (-35, 0, -30, 0, -60, 20) tool "flange";')
B = ('Point B = (825.1916, -577.8053, 1242.966, -160, 120, 145) '
     'joints (-35, 3.997271, -19.48904, 0, -45.49177, 20) tool "flange";')


def _ok(source: str, robot: Robot, **kw: object) -> Program:
    result = compile_program(source, robot=robot, **kw)  # type: ignore[arg-type]
    assert result.ok, result.render()
    assert result.program is not None
    return result.program


@pytest.mark.parametrize("name", ["paper_experiment.txt", "pick_and_place.txt",
                                  "movej_tour.txt"])
def test_examples_compile_clean(name: str, robot: Robot) -> None:
    path = example_programs_dir() / name
    result = compile_program(path.read_text(encoding="utf-8"), file=name, robot=robot)
    assert result.ok, result.render()
    assert not result.warnings, result.render()


def test_paper_experiment_program(robot: Robot) -> None:
    text = (example_programs_dir() / "paper_experiment.txt").read_text(encoding="utf-8")
    prog = _ok(text, robot)
    kinds = [type(s) for s in prog]
    assert kinds == [MoveJ, MoveL, MoveC]
    movej, line, arc = prog.steps
    p = {pt.name: pt for pt in prog.points}
    assert set(p) == {"P0", "P1", "P2", "P3"}
    assert movej.q_deg == p["P0"].joints
    assert line.speed_mm_s == arc.speed_mm_s == DEFAULT_LINEAR_SPEED_MM_S == 5.0
    # The joints win: the path poses are the FK of the taught joints, which the
    # written poses match far inside the 0.01 mm / 0.01 deg check.
    for got, name in ((line.start, "P0"), (line.end, "P1"), (arc.start, "P1"),
                      (arc.via, "P2"), (arc.end, "P3")):
        assert got == pytest.approx(p[name].pose, abs=1e-4)
        assert got == pytest.approx(robot.forward_pose(p[name].joints), abs=1e-9)
    assert line.q_start_deg == p["P0"].joints and line.q_end_deg == p["P1"].joints
    assert arc.q_end_deg == p["P3"].joints
    # SPEC section 6: joint 1 to the rear, joint 3 between about 112 and 215 deg,
    # and the declared poses are the FK of the joints (far inside 0.01 mm).
    for pt in prog.points:
        assert pt.joints is not None
        assert -175.0 < pt.joints[0] < -160.0
        assert 110.0 < pt.joints[2] < 216.0
        fk = robot.forward(pt.joints)
        assert abs(fk[:3, 3] - pt.pose[:3]).max() < 1e-4
        assert pt.pose[3:] == (16.0, 23.0, 121.0)


def test_steps_are_frozen_and_carry_positions(robot: Robot) -> None:
    prog = _ok(f"{A}\n{B}\nMoveJ A, 10;\n  MoveL B, 20;\nWait 0.5;\nJump end;\nend:\n", robot)
    j, lin, w, jump = prog.steps
    assert (j.line, j.col) == (3, 1)
    assert (lin.line, lin.col) == (4, 3)
    assert isinstance(w, Wait) and w.seconds == 0.5
    assert isinstance(jump, Jump) and jump.target == len(prog.steps) and jump.repeat is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        j.speed_pct = 50  # type: ignore[misc]
    assert isinstance(prog.steps, tuple)
    assert prog.label_index("end") == 4
    assert prog.point("A") is not None and prog.point("Z") is None


def test_speeds_and_units(robot: Robot) -> None:
    prog = _ok(f"{A}\n{B}\nMoveJ A, 10 %;\nMoveL B;\nSpeed 80 mm/s;\nMoveL A;\n"
               f"MoveL B, 30;\nWait 250 ms;\nWait 2 s;\n", robot)
    moves = [s for s in prog if isinstance(s, MoveL)]
    assert [m.speed_mm_s for m in moves] == [5.0, 80.0, 30.0]
    waits = [s.seconds for s in prog if isinstance(s, Wait)]
    assert waits == [0.25, 2.0]


def test_pose_only_point_uses_least_change_ik(robot: Robot) -> None:
    # The pose of A without joints: least change from where the robot is picks
    # A's own configuration when the robot stands next to it.
    src = (f"{B}\nPoint Ap = (825.1916, -577.8053, 992.966, -160, 120, 145);\n"
           "MoveJ B, 10;\nMoveJ Ap, 10;\n")
    prog = _ok(src, robot)
    q = prog.steps[1].q_deg
    assert max(abs(a - b) for a, b in zip(q, (-35, 0, -30, 0, -60, 20), strict=True)) < 1e-3


def test_start_joints_option_seeds_the_first_pose(robot: Robot) -> None:
    src = "MoveJ (825.1916, -577.8053, 992.966, -160, 120, 145, 10);\n"
    near_flip = (-35, 0, -30, 180, 60, -160)
    a = _ok(src, robot).steps[0].q_deg
    b = _ok(src, robot, start_joints=near_flip).steps[0].q_deg
    assert a[4] < 0 < b[4]  # the wrist flip follows the start joints


def test_tool_frame_option_and_tool_names(robot: Robot) -> None:
    gripper = Frame("gripper", "tool", (0, 0, 150, 0, 0, 0))
    src = ('Point G1 = (718.7806, -503.2956, 917.966, -160, 120, 145) '
           'joints (-35, 0, -30, 0, -60, 20) tool "gripper";\n'
           "MoveJ G1, 10;\nMoveL (718.7806, -503.2956, 1017.966, -160, 120, 145);\n")
    prog = _ok(src, robot, tool=gripper)
    assert prog.tool == "gripper"
    lin = prog.steps[1]
    assert isinstance(lin, MoveL) and lin.tool == "gripper" and lin.tool_pose[2] == 150.0
    # The same text with the default tool: the point is refused, naming both tools.
    bad = compile_program(src, robot=robot, tools={"gripper": (0, 0, 150, 0, 0, 0)})
    assert not bad.ok
    assert "taught with tool 'gripper' but the active tool is 'flange'" in bad.render()
    unknown = compile_program("Wait 1;", robot=robot, tool="welder")
    assert not unknown.ok and "tool='welder'" in unknown.render()


def test_untooled_point_belongs_to_the_starting_tool(robot: Robot) -> None:
    src = ("Point G1 = (718.7806, -503.2956, 917.966, -160, 120, 145) "
           "joints (-35, 0, -30, 0, -60, 20);\nMoveJ G1, 10;\n")
    assert _ok(src, robot, tool=Frame("gripper", "tool", (0, 0, 150, 0, 0, 0)))
    assert not compile_program(src, robot=robot).ok  # with the flange the FK disagrees


def test_execution_order_jump_semantics(robot: Robot) -> None:
    src = ("a: Wait 0;\n"          # 0
           "b: Wait 0;\n"          # 1
           "Jump b, 2;\n"          # 2: inner, 2 more times
           "Jump a, 1;\n"          # 3: outer, 1 more time
           "Wait 0;\n")            # 4
    prog = _ok(src, robot)
    order = list(execution_order(prog))
    inner = [0, 1, 2, 1, 2, 1, 2]
    assert order == [*inner, 3, *inner, 3, 4]
    forever = _ok("top: Wait 0;\nJump top;\n", robot)
    assert list(execution_order(forever, max_steps=5)) == [0, 1, 0, 1, 0]


def test_program_is_none_on_error_but_points_are_kept(robot: Robot) -> None:
    result = compile_program(f"{A}\nMoveJ A, 500;\n", robot=robot)
    assert not result.ok and result.program is None
    assert [p.name for p in result.points] == ["A"]
    assert result.errors and result.errors[0].line == 2


def test_diagnostics_sorted_and_rendered_with_caret(robot: Robot) -> None:
    src = "MoveJ P9, 10;\n\tMoveX;\nWait -1;\n"
    result = compile_program(src, file="demo.txt", robot=robot)
    lines = [(d.line, d.col) for d in result.diagnostics]
    assert lines == sorted(lines)
    text = result.errors[0].render().splitlines()
    assert text == ["demo.txt:1:7: error: undefined point 'P9'", "MoveJ P9, 10;", "      ^"]
    tab = next(d for d in result.errors if d.line == 2).render().splitlines()
    assert tab[0].startswith("demo.txt:2:2: error: unknown statement 'MoveX'")
    assert tab[2] == "\t^"


def test_caret_under_wide_characters() -> None:
    # Under the ',' after 点1: "MoveJ " is 6 cells, 点 two, 1 one.
    assert caret_line("MoveJ 点1, 10;", 9) == " " * 6 + "  " + " " + "^"
    d = Diagnostic("f", 1, 3, "m", Severity.WARNING, "ab")
    assert str(d) == "f:1:3: warning: m"


def test_crlf_and_bom_positions(robot: Robot) -> None:
    src = "\ufeffMoveJ P9, 10;\r\nMoveJ Q, 10;\r\n"
    result = compile_program(src, robot=robot)
    assert [(d.line, d.col) for d in result.errors] == [(1, 7), (2, 7)]
    assert result.errors[0].source_line == "MoveJ P9, 10;"


def test_keyword_spelling_note_once_per_spelling(robot: Robot) -> None:
    src = "wait 1;\nwait 2;\nWAIT 3;\nWait 4;\n"
    result = compile_program(src, robot=robot)
    assert result.ok
    assert [(d.line, d.message) for d in result.notes] == [
        (1, "'wait' is written 'Wait' (keywords are case-insensitive)"),
        (3, "'WAIT' is written 'Wait' (keywords are case-insensitive)")]


def test_empty_sources(robot: Robot) -> None:
    for src in ("", "\ufeff", "   \n\n", "// c\n# d\n"):
        result = compile_program(src, robot=robot)
        assert not result.ok
        assert [(d.line, d.col, d.message) for d in result.errors] == [
            (1, 1, "empty program: there are no statements")]
    only_points = compile_program(A + "\n", robot=robot)
    assert only_points.ok and "nothing to run" in only_points.warnings[0].message


def test_errors_do_not_cascade(robot: Robot) -> None:
    # One bad MoveJ: the MoveL after it is not blamed for a missing start.
    src = f"{A}\n{B}\nMoveJ A, 300;\nMoveL B;\nMoveL A;\n"
    result = compile_program(src, robot=robot)
    assert [d.line for d in result.errors] == [3]


def test_internal_errors_become_diagnostics(robot: Robot, monkeypatch: pytest.MonkeyPatch
                                            ) -> None:
    import er50hmi.program.compiler as comp

    def boom(self: object, c: object) -> None:
        raise RuntimeError("bug")

    monkeypatch.setattr(comp._Compiler, "_do_wait", boom)
    result = compile_program("MoveJ joints (0, 0, 0, 0, 0, 0), 10;\n  Wait 1;\nJump nowhere;\n",
                             file="x.txt", robot=robot)
    assert not result.ok
    internal = [d for d in result.diagnostics if "internal compiler error" in d.message]
    assert len(internal) == 1
    # At the statement being compiled, naming it, and not hiding the rest of the file.
    assert (internal[0].line, internal[0].col) == (2, 3)
    assert "the Wait statement at x.txt:2:3: RuntimeError: bug" in internal[0].message
    assert any(d.message == "undefined label 'nowhere'" and d.line == 3
               for d in result.diagnostics)


def test_case_folders_exist() -> None:
    here = Path(__file__).parent / "cases"
    assert (here / "valid").is_dir() and (here / "invalid").is_dir()
