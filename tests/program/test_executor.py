"""The program executor on the real worker and simulated cell.

State machine transitions (table), a full run on simulated time, Wait on the
worker's clock, Jump repeat counts, pause/resume staying on the path, stop and
resume on the path, single step, runtime faults reporting the line.
"""

from __future__ import annotations

import math
import time

import numpy as np

from er50hmi.kinematics import load_robot
from er50hmi.motion import commands as mc
from er50hmi.motion.cell import Cell
from er50hmi.motion.path import LinePath
from er50hmi.program import compile_program
from er50hmi.program.executor import (
    TRANSITIONS,
    Executor,
    RunEvent,
    RunState,
    next_state,
)

ROBOT = load_robot()
START_Q = (0.0, 0.0, 90.0, 0.0, 30.0, 0.0)


def _program(text: str):
    res = compile_program(text, file="t.txt", robot=ROBOT)
    assert res.ok, "\n".join(d.render() for d in res.diagnostics)
    return res.program


def _cell(sim_time: bool = True) -> Cell:
    return Cell(transport="thread", sim_time=sim_time, mode=mc.OperatingMode.AUTOMATIC,
                initial_joints_deg=START_Q)


def _pose_from(q, dx=0.0, dy=0.0, dz=0.0):
    p = ROBOT.forward_pose(q)
    return (p[0] + dx, p[1] + dy, p[2] + dz, *p[3:])


def _fmt(v):
    return ", ".join(f"{x:.6f}" for x in v)


def test_every_transition_in_the_table_and_illegal_ones() -> None:
    for (state, event), target in TRANSITIONS.items():
        assert next_state(state, event) is target
    assert next_state(RunState.IDLE, RunEvent.PAUSE) is None
    assert next_state(RunState.RUNNING, RunEvent.RUN) is None
    assert next_state(RunState.ERROR, RunEvent.PAUSE) is None
    assert next_state(RunState.STOPPED, RunEvent.PAUSE) is None
    # every state can be left somehow, and only the listed pairs are legal
    for state in RunState:
        assert any(s is state for s, _ in TRANSITIONS)


def test_run_to_the_end_on_simulated_time_with_wait_and_jump() -> None:
    a = _pose_from(START_Q, dx=50.0)
    src = (f"Point A = ({_fmt(a)});\n"
           f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
           "top:\n"
           "MoveL A, 100;\n"
           "Wait 0.25;\n"
           f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
           "Jump top, 2;\n")
    prog = _program(src)
    with _cell() as cell:
        assert cell.call(mc.Power(on=True)).kind.value == "done"
        ex = Executor(cell, prog)
        t0 = cell.status().t_s
        ex.run()
        assert ex.wait(60.0) is RunState.IDLE
        st = ex.status()
        assert st.message == "program finished"
        # MoveJ + 3 x (label-less body: MoveL, Wait, MoveJ, Jump) = 1 + 3 * 4 statements
        assert st.executed == 13
        elapsed = cell.status().t_s - t0
        assert elapsed >= 3 * 0.25  # three waits on the worker's clock
        assert np.allclose(cell.status().cmd_joints_deg, START_Q, atol=1e-9)


def _line_program(end_pose, speed_mm_s: float):
    """MoveJ to START_Q, then a MoveL to ``end_pose`` on line 2; and that ideal line."""
    src = (f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
           f"MoveL ({_fmt(end_pose)}), {speed_mm_s:g};\n")
    return _program(src), LinePath(ROBOT.forward(START_Q), ROBOT.pose_to_matrix(end_pose))


def _started_movel(cell: Cell, prog, progress: float) -> Executor:
    cell.call(mc.Power(on=True))
    ex = Executor(cell, prog)
    ex.run()
    assert cell.wait_until(lambda s: s.active_command == "MoveL"
                           and s.progress > progress, 20.0) is not None
    return ex


def _finished_on_the_line(cell: Cell, ex: Executor, line: LinePath, end_pose) -> None:
    assert ex.wait(30.0) is RunState.IDLE
    rows = cell.worker.recorder.ring
    moving = rows[rows[:, -1] == 2]
    assert max(line.distance_mm(r[13:16]) for r in moving) < 1e-3
    assert cell.wait_until(  # the servos settle on the end of the line
        lambda s: math.dist(s.tcp_pose[:3], end_pose[:3]) < 1e-3, 2.0) is not None


def test_pause_resume_keeps_the_tcp_on_the_line() -> None:
    end_pose = _pose_from(START_Q, dx=200.0, dz=-50.0)
    prog, line = _line_program(end_pose, 100.0)
    with _cell(sim_time=False) as cell:
        ex = _started_movel(cell, prog, 0.2)
        ex.pause()
        assert ex.state is RunState.PAUSED
        assert cell.wait_until(lambda s: s.paused and s.tcp_speed_mm_s < 1e-6, 5.0)
        held = cell.status().cmd_joints_deg
        time.sleep(0.2)
        assert np.allclose(cell.status().cmd_joints_deg, held)  # really standing
        ex.resume()
        _finished_on_the_line(cell, ex, line, end_pose)


def test_stop_then_run_resumes_on_the_path() -> None:
    end_pose = _pose_from(START_Q, dx=300.0)
    prog, line = _line_program(end_pose, 150.0)
    with _cell(sim_time=False) as cell:
        ex = _started_movel(cell, prog, 0.3)
        ex.stop()
        ex.wait(10.0)
        assert ex.state is RunState.STOPPED
        cell.wait_until(lambda s: not s.moving, 5.0)
        stopped_at = cell.status().tcp_pose
        assert line.distance_mm(stopped_at[:3]) < 1e-3
        assert math.dist(stopped_at[:3], end_pose[:3]) > 10.0  # really stopped short
        ex.run()  # resumes the interrupted MoveL on its line
        _finished_on_the_line(cell, ex, line, end_pose)


def test_single_step_pauses_before_the_next_statement() -> None:
    a = _pose_from(START_Q, dx=40.0)
    src = (f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
           f"MoveL ({_fmt(a)}), 100;\n"
           "Wait 0.1;\n")
    prog = _program(src)
    with _cell() as cell:
        cell.call(mc.Power(on=True))
        ex = Executor(cell, prog)
        ex.step()
        ex.wait(30.0)
        assert ex.state is RunState.PAUSED
        assert ex.status().line == 2 and ex.status().executed == 1
        ex.step()
        ex.wait(30.0)
        assert ex.state is RunState.PAUSED and ex.status().line == 3
        assert math.dist(cell.status().tcp_pose[:3], a[:3]) < 1e-2
        assert math.dist(ROBOT.forward_pose(cell.status().cmd_joints_deg)[:3], a[:3]) < 1e-6
        ex.run()
        assert ex.wait(30.0) is RunState.IDLE


def test_movel_not_starting_where_the_robot_stands_is_approached_with_movej() -> None:
    # Points carry joints: the line P -> Q starts at P, the robot stands elsewhere.
    q_p = (10.0, -5.0, 95.0, 5.0, 35.0, 5.0)
    p = ROBOT.forward_pose(q_p)
    q_pose = (p[0] + 100.0, *p[1:])
    src = (f"Point P = ({_fmt(p)}) joints ({_fmt(q_p)});\n"
           f"Point Q = ({_fmt(q_pose)});\n"
           "MoveL [P, Q], 100;\n")
    prog = _program(src)
    with _cell() as cell:
        cell.call(mc.Power(on=True))
        ex = Executor(cell, prog)
        ex.run()
        assert ex.wait(60.0) is RunState.IDLE
        rows = cell.worker.recorder.ring
        assert (rows[:, -1] == -3).any()  # the approach is recorded with a negative line
        cmd_end = ROBOT.forward_pose(cell.status().cmd_joints_deg)
        assert math.dist(cmd_end[:3], q_pose[:3]) < 1e-6


def test_a_runtime_fault_stops_the_program_and_names_the_line() -> None:
    a = _pose_from(START_Q, dx=250.0)
    src = (f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
           f"MoveL ({_fmt(a)}), 50;\n"
           "Wait 1;\n")
    prog = _program(src)
    with _cell(sim_time=False) as cell:
        cell.call(mc.Power(on=True))
        ex = Executor(cell, prog)
        ex.run()
        assert cell.wait_until(lambda s: s.active_command == "MoveL", 20.0) is not None
        cell.call(mc.InjectFault(kind="drive_fault", axis=2))
        assert ex.wait(10.0) is RunState.ERROR
        msg = ex.status().message
        assert "line 2" in msg and "A2" in msg
        v = ex.pause()
        assert not v and v.reason.startswith("the program stopped with an error")
