"""The compiler is bounded on any input: numbers checked where they are read,
what the worker would refuse refused at compile time, diagnostics capped per
kind, time linear in the input (docs/language.md, "Limits")."""

from __future__ import annotations

import time

import pytest

from er50hmi.kinematics import Robot
from er50hmi.motion import commands as mc
from er50hmi.program import CompileResult, compile_program
from er50hmi.program.compiler import (
    JUMP_REPEAT_MAX,
    MAX_PROGRAM_BYTES,
    POSE_ANGLE_LIMIT_DEG,
    POSE_POSITION_LIMIT_MM,
    WAIT_MAX_S,
)
from er50hmi.program.diagnostics import DIAGNOSTICS_PER_KIND
from er50hmi.program.lexer import split_lines

HOME = "MoveJ joints (0, 0, -20, 0, -60, 0), 10;\n"


def _at(result: CompileResult, line: int, col: int) -> list[str]:
    return [d.message for d in result.diagnostics if (d.line, d.col) == (line, col)]


@pytest.mark.parametrize(("source", "line", "col", "text"), [
    ("MoveJ (1e999, 0, 1000, 0, 90, 0, 10);", 1, 8, "number 1e999 is out of range"),
    ("MoveJ (800, 0, 1000, -1e999, 90, 0, 10);", 1, 22, "number -1e999 is out of range"),
    ("MoveJ (1e300, 0, 1000, 0, 90, 0, 10);", 1, 8,
     f"pose value 1 (x) is 1e300 mm, outside -{POSE_POSITION_LIMIT_MM:.0f}"),
    ("MoveJ (800, 0, 1000, 400, 90, 0, 10);", 1, 22,
     f"pose value 4 (a) is 400 deg, outside -{POSE_ANGLE_LIMIT_DEG:.0f}"),
    ("Point P = (800, 0, 1e999, 0, 90, 0);\nMoveJ P, 10;", 1, 20, "out of range"),
    ("MoveJ joints (1e999, 0, 0, 0, 0, 0), 10;", 1, 15, "number 1e999 is out of range"),
    ("Wait 1e999;", 1, 6, "number 1e999 is out of range"),
    ("Wait 1e6;", 1, 6,
     f"Wait time must be at most {WAIT_MAX_S:.0f} s (the controller's Dwell limit), got 1e6"),
    ("Wait 3601;", 1, 6,
     f"Wait time must be at most {WAIT_MAX_S:.0f} s (the controller's Dwell limit), got 3601"),
    ("l:\nWait 1;\nJump l, 1e999;", 3, 9, "number 1e999 is out of range"),
    ("l:\nWait 1;\nJump l, 1e300;", 3, 9,
     f"Jump repeat count must be at most {JUMP_REPEAT_MAX:,}, got 1e300"),
    ("MoveJ joints (0, 0, 0, 0, 0, 0), 1e999;", 1, 34, "number 1e999 is out of range"),
    (HOME + "MoveL (1e300, 0, 1000, 0, 90, 0);", 2, 8, "pose value 1 (x)"),
    (HOME + "MoveC (1e300, 0, 1000, 0, 90, 0), (800, 1, 1000, 0, 90, 0);", 2, 8,
     "pose value 1 (x)"),
    (HOME + "MoveL (883, 0, 1222, 180, 120, 180), 1e999;", 2, 38, "out of range"),
])
def test_a_bad_number_is_an_error_at_its_own_position(robot: Robot, source: str, line: int,
                                                      col: int, text: str) -> None:
    # Each used to reach the kinematics (an internal error at 1:1) or the robot.
    result = compile_program(source + "\nWait x;\n", file="n.txt", robot=robot)
    assert not result.ok
    assert any(text in m for m in _at(result, line, col)), result.render()
    assert not any("internal" in d.message for d in result.diagnostics), result.render()
    # The rest of the file is still checked.
    last = len(split_lines(source)) + 1
    assert any("Wait time must be a number" in d.message and d.line == last
               for d in result.diagnostics), result.render()


def test_what_the_worker_refuses_is_refused_at_compile_time(robot: Robot) -> None:
    # The worker's own checker refuses a non-finite or negative Dwell.
    assert mc.validate(mc.Dwell(seconds=float("inf")))
    assert mc.validate(mc.Dwell(seconds=-1.0))
    for wait in ("Wait 1e999;", "Wait -1;", "Wait -0.5 s;", f"Wait {WAIT_MAX_S * 1000 + 1} ms;"):
        assert not compile_program(wait, robot=robot).ok, wait
    # The planner's MoveJ speed range (0 < v <= 100 %) and the robot's TCP speed.
    assert not compile_program("MoveJ joints (0, 0, 0, 0, 0, 0), 100.5;", robot=robot).ok
    vmax = robot.model.cartesian.max_tcp_speed_mm_s
    assert not compile_program(f"Speed {vmax * 1.01};", robot=robot).ok
    ok = compile_program(f"MoveJ joints (0, 0, 0, 0, 0, 0), 100;\nWait {WAIT_MAX_S:g};",
                         robot=robot)
    assert ok.ok, ok.render()


def test_repeated_diagnostics_are_capped_per_kind(robot: Robot) -> None:
    n = 3 * DIAGNOSTICS_PER_KIND
    source = "".join(f"Jump nowhere{i};\n" for i in range(n)) + ";\n" * n
    result = compile_program(source, file="c.txt", robot=robot)
    labels = [d for d in result.diagnostics if d.message.startswith("undefined label")]
    assert len(labels) == DIAGNOSTICS_PER_KIND
    more = [d for d in result.diagnostics if d.message.startswith("... and ")]
    assert sorted(d.message.split(" more")[0] for d in more) == [f"... and {n - 100}"] * 2
    first_left_out = next(d for d in more if "undefined label" in d.message)
    assert (first_left_out.line, first_left_out.col) == (DIAGNOSTICS_PER_KIND + 1, 6)
    assert first_left_out.is_error


def _ten_thousand_errors() -> str:
    forms = ("Point Q{i} = (1, 2, 3);", "MoveJ P{i}, 10;", "L{i}: Jump M{i};", "Mvoej{i} 1;",
             "Wait 1, 2;")
    return "".join(forms[i % 5].format(i=i) + "\n" for i in range(10_000))


def test_ten_thousand_errors_compile_and_print_in_linear_time(robot: Robot) -> None:
    """4,000 undefined labels used to take 48 s (a did-you-mean over every name);
    bench/programs.py holds the 2 s target, this guards against the quadratic."""
    source = _ten_thousand_errors()
    best = float("inf")
    for _ in range(2):
        t0 = time.perf_counter()
        result = compile_program(source, file="e.txt", robot=robot)
        text = result.render()
        best = min(best, time.perf_counter() - t0)
    assert "undefined label 'M2'" in text and "did you mean" in text
    assert best < 6.0


@pytest.mark.parametrize("source", [
    ";" * 20_000,
    "Wait " + "1" * 1_000_000 + ";",
    "x" * 1_000_000,
    "@" * 1_000_000,
    "MoveJ (" + "1," * 500_000 + "1);",
    "Wait 1 " * 140_000,
    "// " + "x" * 1_000_000,
    "Tool \"" + "x" * 1_000_000,
])
def test_huge_lines_are_fast_and_their_diagnostics_short(robot: Robot, source: str) -> None:
    t0 = time.perf_counter()
    result = compile_program(source, file="l.txt", robot=robot)
    text = result.render()
    assert time.perf_counter() - t0 < 3.0
    assert len(text) < 100_000
    assert all(d.line == 1 and 1 <= d.col <= len(source) + 1 for d in result.diagnostics)


def test_a_program_over_the_limit_is_refused_before_parsing(robot: Robot) -> None:
    source = "Wait 1;\n" * (MAX_PROGRAM_BYTES // 8 + 1)
    t0 = time.perf_counter()
    result = compile_program(source, file="big.txt", robot=robot)
    assert time.perf_counter() - t0 < 0.5
    (d,) = result.diagnostics
    assert (d.line, d.col) == (1, 1) and d.is_error
    assert f"big.txt is {len(source):,} bytes, larger than the limit of " \
           f"{MAX_PROGRAM_BYTES:,} bytes" in d.message
    # Characters count as their UTF-8 bytes.
    wide = "// " + "点" * (MAX_PROGRAM_BYTES // 3) + "\nWait 1;\n"
    assert "larger than the limit" in compile_program(wide, robot=robot).diagnostics[0].message


def test_every_position_is_real_with_lone_cr_and_crlf(robot: Robot) -> None:
    for eol in ("\r", "\r\n", "\n"):
        source = eol.join(["Wait 1;", "Wat 2;", "Wait x;", "Wait 1"]) + eol
        result = compile_program(source, file="e.txt", robot=robot)
        got = [(d.line, d.col) for d in result.diagnostics]
        assert got == [(2, 1), (3, 6), (4, 7)], (repr(eol), result.render())
        assert result.diagnostics[0].render().splitlines()[1] == "Wat 2;"


def test_did_you_mean_still_finds_a_name_among_thousands(robot: Robot) -> None:
    from er50hmi.program.syntax import NameIndex

    source = "".join(f"lbl{i}: Wait 1;\n" for i in range(4000)) + "Jump lbx3999;\n"
    result = compile_program(source, robot=robot)
    assert [d.message for d in result.errors] == ["undefined label 'lbx3999'; did you mean "
                                                  "lbl3999?"]
    index = NameIndex(f"Station{i}Approach" for i in range(10_000))
    assert index.suggest("Statoin5123Approach") == "Station5123Approach"
    assert index.suggest("zzz") is None
