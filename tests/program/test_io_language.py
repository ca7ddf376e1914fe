"""SetDO and WaitDI: the compiler's checks (channels 1..16 with line:col, on/off,
the timeout), the executor on the simulated cell (outputs reach the terminal,
WaitDI waits for the input on the worker's clock, a timeout stops the program
naming the line, Pause and Stop act on a wait), programs/io_demo.txt through the
executor and ``er50hmi run --fast``."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from er50hmi.motion import commands as mc
from er50hmi.motion.cell import Cell
from er50hmi.program import compile_program
from er50hmi.program.executor import Executor, RunState
from er50hmi.program.lexer import STATEMENT_KEYWORDS, tokenize
from er50hmi.program.model import SetDO, WaitDI

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "programs" / "io_demo.txt"
START_Q = (15.0, -20.0, 30.0, 10.0, 60.0, 20.0)
MOVEJ = "MoveJ joints (15, -20, 30, 10, 60, 20), 50;\n"


def _program(text: str):
    res = compile_program(text, file="t.txt")
    assert res.ok, res.render()
    return res.program


def _errors(text: str, **options: int) -> list[tuple[int, int, str]]:
    res = compile_program(text, file="t.txt", **options)
    return [(d.line, d.col, d.message) for d in res.errors]


def _cell() -> Cell:
    return Cell(transport="thread", sim_time=True, mode=mc.OperatingMode.AUTOMATIC,
                initial_joints_deg=START_Q)


# ---- the compiler ----------------------------------------------------------------------
def test_the_statements_compile_to_steps() -> None:
    prog = _program("SetDO 1, on;\nWaitDI 16, off, 2.5;\nwaitdi 3, ON;\nWaitDI 4, on, 500 ms;\n"
                    "SetDO 16, Off;\n")
    assert prog.steps == (SetDO(1, 1, 1, True), WaitDI(2, 1, 16, False, 2.5),
                          WaitDI(3, 1, 3, True, None), WaitDI(4, 1, 4, True, 0.5),
                          SetDO(5, 1, 16, False))


def test_setdo_17_and_waitdi_0_are_refused_with_the_line() -> None:
    errs = _errors(MOVEJ + "SetDO 17, on;\nWaitDI 0, on, 1;\n")
    assert errs == [
        (2, 7, "SetDO: digital output 17 does not exist: the cell has DO1..DO16"),
        (3, 8, "WaitDI: digital input 0 does not exist: the cell has DI1..DI16"),
    ]


def test_the_configured_io_bounds_the_channels() -> None:
    assert _errors("SetDO 9, on;\n", digital_outputs=8) == [
        (1, 7, "SetDO: digital output 9 does not exist: the cell has DO1..DO8")]
    assert _errors("WaitDI 8, on;\n", digital_inputs=8) == []


@pytest.mark.parametrize(("text", "col", "words"), [
    ("SetDO 1;", 1, "SetDO expects an output and on or off, e.g. SetDO 1, on; got 1 argument"),
    ("SetDO;", 1, "got nothing"),
    ("SetDO 1, on, 3;", 1, "got 3 arguments"),
    ("SetDO 1.5, on;", 7, "SetDO output must be a whole number 1 to 16 (DO1..DO16), got 1.5"),
    ("SetDO out, on;", 7, "got name 'out'"),
    ("SetDO 1, yes;", 10, "SetDO state must be on or off, got name 'yes'"),
    ("SetDO 1, 1;", 10, "must be on or off"),
    ("WaitDI 3;", 1, "WaitDI expects an input, on or off and an optional timeout"),
    ("WaitDI 3, on, 5 %;", 15, "WaitDI timeout is in seconds (s or ms), not '%'"),
    ("WaitDI 3, on, 0;", 15, "WaitDI timeout must be above 0 s"),
    ("WaitDI 3, on, -1;", 15, "must be above 0 s"),
    ("WaitDI 3, on, 4000;", 15, "WaitDI timeout must be at most 3600 s"),
    ("WaitDI 3, on, soon;", 15, "WaitDI timeout must be a number of seconds, got name 'soon'"),
    ("WaitDI 3 on;", 10, "expected"),
])
def test_clear_diagnostics(text: str, col: int, words: str) -> None:
    errs = _errors(MOVEJ + text + "\n")
    assert errs, text
    line, c, message = errs[0]
    assert (line, c) == (2, col), errs
    assert words in message, message


def test_io_statements_do_not_lose_the_robots_place() -> None:
    # A MoveL after SetDO/WaitDI starts where the MoveJ before them ended.
    res = compile_program(MOVEJ + "SetDO 1, on;\nWaitDI 2, on, 1;\n"
                          "MoveL joints (15, -20, 30, 10, 61, 20), 10;\n", file="t.txt")
    assert res.ok, res.render()


def test_a_loop_with_a_waitdi_is_no_busy_loop() -> None:
    res = compile_program("top:\nWaitDI 1, on;\nSetDO 2, on;\nWaitDI 1, off;\nSetDO 2, off;\n"
                          "Jump top;\n", file="t.txt")
    assert res.ok and not res.warnings, res.render()
    res = compile_program("top:\nSetDO 2, on;\nJump top;\n", file="t.txt")
    assert any("loops forever" in w.message for w in res.warnings)


def test_the_keywords_are_the_scanners() -> None:
    assert STATEMENT_KEYWORDS["SETDO"] == "SetDO" and STATEMENT_KEYWORDS["WAITDI"] == "WaitDI"
    types = [t.type for t in tokenize("SetDO 1, on; WaitDI 2, off;").tokens]
    assert types[0] == "SETDO" and "WAITDI" in types  # what the highlighter colours


def test_the_demo_compiles_cleanly() -> None:
    res = compile_program(DEMO.read_text(encoding="utf-8"), file=str(DEMO))
    assert res.ok and not res.diagnostics, res.render()
    assert any(isinstance(s, SetDO) for s in res.program.steps)
    assert any(isinstance(s, WaitDI) and s.timeout_s for s in res.program.steps)


# ---- the executor ------------------------------------------------------------------------------
def test_the_demo_runs_on_the_simulated_cell() -> None:
    prog = _program(DEMO.read_text(encoding="utf-8"))
    with _cell() as cell:
        assert cell.call(mc.Power(on=True)).kind.value == "done"
        outputs: list[int] = []
        ex = Executor(cell, prog, on_step=lambda i, line: outputs.append(
            cell.status().digital_out))
        ex.run()
        assert ex.wait(60.0) is RunState.IDLE, ex.status().message
        st = cell.status()
    assert st.digital_out == 0 and not st.error
    assert 0b01 in outputs and 0b11 in outputs  # the gripper closed, then "part taken"


def test_waitdi_waits_for_the_input_the_test_sets() -> None:
    prog = _program(MOVEJ + "WaitDI 4, on, 30;\nSetDO 5, on;\n")
    with _cell() as cell:
        assert cell.call(mc.Power(on=True)).kind.value == "done"
        ex = Executor(cell, prog)
        ex.run()
        st = cell.wait_until(lambda s: s.active_command == "WaitInput", 10.0)
        assert st is not None and st.active_tag == 2
        assert not st.output_on(5)
        assert cell.call(mc.SetInput(channel=4, on=True)).kind.value == "done"
        assert ex.wait(30.0) is RunState.IDLE, ex.status().message
        end = cell.status()
    assert end.output_on(5) and end.t_s < 30.0


def test_a_waitdi_timeout_stops_the_program_naming_the_line() -> None:
    prog = _program(MOVEJ + "SetDO 1, on;\nWaitDI 3, on, 0.5;\nSetDO 2, on;\n")
    with _cell() as cell:
        assert cell.call(mc.Power(on=True)).kind.value == "done"
        ex = Executor(cell, prog)
        ex.run()
        state = ex.wait(30.0)
        msg = ex.status().message
        st = cell.status()
        # The robot is not in an error stop: fix the cause and run again.
        assert cell.call(mc.SetInput(channel=3, on=True)).kind.value == "done"
        assert ex.run().ok
        again = ex.wait(30.0)
        end = cell.status()
    assert state is RunState.ERROR
    assert msg == "line 3: WaitDI failed: DI3 did not turn on within 0.5 s"
    assert st.output_on(1) and not st.output_on(2) and not st.error
    assert again is RunState.IDLE and end.output_on(2)


def test_stop_ends_a_wait_and_run_waits_again() -> None:
    prog = _program(MOVEJ + "WaitDI 6, on;\nSetDO 7, on;\n")
    with _cell() as cell:
        assert cell.call(mc.Power(on=True)).kind.value == "done"
        ex = Executor(cell, prog)
        ex.run()
        assert cell.wait_until(lambda s: s.active_command == "WaitInput", 10.0)
        assert ex.pause().ok
        assert cell.wait_until(lambda s: s.paused, 5.0)
        assert cell.call(mc.SetInput(channel=6, on=True)).kind.value == "done"
        assert ex.state is RunState.PAUSED and not cell.status().output_on(7)
        assert cell.call(mc.SetInput(channel=6, on=False)).kind.value == "done"
        assert ex.stop().ok
        assert ex.wait(10.0) is RunState.STOPPED
        assert ex.run().ok  # the WaitDI runs again
        assert cell.wait_until(lambda s: s.active_command == "WaitInput", 10.0)
        assert cell.call(mc.SetInput(channel=6, on=True)).kind.value == "done"
        assert ex.wait(10.0) is RunState.IDLE
        assert cell.status().output_on(7)


def test_the_emergency_stop_ends_a_wait_in_error() -> None:
    prog = _program(MOVEJ + "WaitDI 6, on;\n")
    with _cell() as cell:
        assert cell.call(mc.Power(on=True)).kind.value == "done"
        ex = Executor(cell, prog)
        ex.run()
        assert cell.wait_until(lambda s: s.active_command == "WaitInput", 10.0)
        cell.call(mc.EmergencyStop())
        assert ex.wait(10.0) is RunState.ERROR
        assert ex.status().message.startswith("line 2: WaitDI failed: emergency stop")


def test_er50hmi_run_fast_runs_the_demo() -> None:
    out = subprocess.run([sys.executable, "-m", "er50hmi", "run", "--fast", str(DEMO)],
                         capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "line 10: WaitDI 2, off, 5;" in out.stdout
    assert "line 17: SetDO 2, off;" in out.stdout
