"""The executor's controls as a GUI drives them, on the real worker and simulated cell.

Every control's verdict in every state of the transition table; controls that
return at once while the worker is busy (resume included); callbacks called by
the executor's thread without its lock (they may call back into it); a raising
callback ending in Error rather than a dead thread; a pause the worker makes by
itself (a Pause sent to the cell, a MANUAL hold-to-run lapse, a lost client
heartbeat on the process transport) shown as Paused and resumable; run from
a line with its announced approach and fresh Jump counters; breakpoints.
"""

from __future__ import annotations

import math
import threading
import time

from er50hmi.kinematics import load_robot
from er50hmi.motion import commands as mc
from er50hmi.motion.cell import Cell
from er50hmi.program import compile_program
from er50hmi.program.executor import (
    Executor,
    ExecutorStatus,
    RunEvent,
    RunState,
    next_state,
    refusal,
)

ROBOT = load_robot()
START_Q = (0.0, 0.0, 90.0, 0.0, 30.0, 0.0)


def _program(text: str):
    res = compile_program(text, file="t.txt", robot=ROBOT)
    assert res.ok, "\n".join(d.render() for d in res.diagnostics)
    return res.program


def _cell(sim_time: bool = True, mode: mc.OperatingMode = mc.OperatingMode.AUTOMATIC) -> Cell:
    return Cell(transport="thread", sim_time=sim_time, mode=mode, initial_joints_deg=START_Q)


def _pose_from(q, dx=0.0, dy=0.0, dz=0.0):
    p = ROBOT.forward_pose(q)
    return (p[0] + dx, p[1] + dy, p[2] + dz, *p[3:])


def _fmt(v):
    return ", ".join(f"{x:.6f}" for x in v)


def _until(pred, timeout_s: float = 10.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.002)
    return False


CONTROLS = {  # control -> (its verdict, the event of the transition table it asks for)
    "run": (lambda ex: ex.can_run(), RunEvent.RUN),
    "step": (lambda ex: ex.can_step(), RunEvent.STEP),
    "pause": (lambda ex: ex.can_pause(), RunEvent.PAUSE),
    "resume": (lambda ex: ex.can_resume(), RunEvent.RESUME),
    "stop": (lambda ex: ex.can_stop(), RunEvent.STOP),
    "run_from": (lambda ex: ex.can_run_from(3), RunEvent.RUN),
    "reset": (lambda ex: ex.can_reset(), RunEvent.RESET),
}
ACTIONS = {"run": lambda ex: ex.run(), "step": lambda ex: ex.step(),
           "pause": lambda ex: ex.pause(), "resume": lambda ex: ex.resume(),
           "stop": lambda ex: ex.stop(), "run_from": lambda ex: ex.run_from(3),
           "reset": lambda ex: ex.reset()}


def _check_table(ex: Executor, state: RunState, seen: set[RunState]) -> None:
    """Each control's verdict is the table's; a refused control changes nothing."""
    assert ex.state is state
    for name, (verdict, event) in CONTROLS.items():
        v = verdict(ex)
        allowed = next_state(state, event) is not None
        assert bool(v) is allowed, (state, name, v)
        if not allowed:
            assert v.reason == refusal(state, event), (state, name, v.reason)
            before = ex.status()
            assert ACTIONS[name](ex) == v  # the control answers the same, nothing changes
            after = ex.status()
            assert (after.state, after.step, after.message) == (
                before.state, before.step, before.message), (state, name)
    seen.add(state)


def test_every_control_answers_the_table_in_every_state_and_never_blocks() -> None:
    src = (f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
           "Wait 30;\n"
           "Wait 30;\n")
    prog = _program(src)
    fail_at_line_3 = threading.Event()

    def on_step(_index: int, line: int) -> None:
        if line == 3 and fail_at_line_3.is_set():
            raise RuntimeError("the GUI's line marker broke")

    seen: set[RunState] = set()
    with _cell(sim_time=False) as cell:
        cell.call(mc.Power(on=True))
        ex = Executor(cell, prog, on_step=on_step)
        _check_table(ex, RunState.IDLE, seen)
        assert ex.set_breakpoints([2])
        assert ex.run()
        assert _until(lambda: ex.state is RunState.PAUSED)
        assert ex.status().message == "breakpoint at line 2: resume to continue"
        _check_table(ex, RunState.PAUSED, seen)  # paused before a statement
        assert ex.step()
        assert cell.wait_until(lambda s: s.active_command == "Dwell", 5.0) is not None
        _check_table(ex, RunState.STEPPING, seen)
        t = time.perf_counter()
        assert ex.pause()
        pause_s = time.perf_counter() - t
        assert cell.wait_until(lambda s: s.paused, 5.0) is not None
        assert ex.state is RunState.PAUSED
        # Paused mid-motion: the table, except that starting elsewhere needs a Stop.
        v = ex.can_run_from(3)
        assert not v and v.reason == ("line 2's motion is paused on its path: stop the "
                                      "program first, then run from line 3")
        assert not ex.can_run(from_start=True)
        t = time.perf_counter()
        assert ex.resume()  # sends the Resume; the executor's thread takes the reply
        resume_s = time.perf_counter() - t
        assert ex.state is RunState.RUNNING
        assert cell.wait_until(lambda s: not s.paused, 5.0) is not None
        time.sleep(0.05)
        assert ex.state is RunState.RUNNING  # the Resume was taken
        _check_table(ex, RunState.RUNNING, seen)
        t = time.perf_counter()
        assert ex.stop()
        stop_s = time.perf_counter() - t
        assert ex.wait(5.0) is RunState.STOPPED
        assert cell.wait_until(lambda s: not s.moving and not s.active_command, 5.0)
        _check_table(ex, RunState.STOPPED, seen)
        assert ex.reset() and ex.state is RunState.IDLE
        assert ex.set_breakpoints([])
        fail_at_line_3.set()
        assert ex.run_from(3)
        assert ex.wait(5.0) is RunState.ERROR
        assert ex.status().message == ("line 3: the on_step callback raised RuntimeError: "
                                       "the GUI's line marker broke; the program was stopped")
        _check_table(ex, RunState.ERROR, seen)
    assert seen == set(RunState)
    # None of them waits for the worker (which is busy with a 30 s Wait).
    assert max(pause_s, resume_s, stop_s) < 0.05, (pause_s, resume_s, stop_s)


def test_callbacks_run_without_the_lock_and_may_call_the_executor() -> None:
    a = _pose_from(START_Q, dx=40.0)
    src = (f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
           f"MoveL ({_fmt(a)}), 100;\n"
           "Wait 0.1;\n")
    prog = _program(src)
    threads: set[str] = set()
    states: list[RunState] = []
    other_thread_got_status: list[bool] = []
    paused_once = threading.Event()

    def on_change(st: ExecutorStatus) -> None:
        threads.add(threading.current_thread().name)
        states.append(st.state)
        ex.status()  # back into the executor from its own thread
        ex.can_pause()
        # Another thread must get the lock meanwhile: the callback does not hold it.
        got: list[ExecutorStatus] = []
        t = threading.Thread(target=lambda: got.append(ex.status()))
        t.start()
        t.join(2.0)
        other_thread_got_status.append(bool(got))

    def on_step(_index: int, line: int) -> None:
        if line == 2 and not paused_once.is_set():
            paused_once.set()
            assert ex.pause()  # a control from inside a callback

    with _cell() as cell:
        cell.call(mc.Power(on=True))
        ex = Executor(cell, prog, on_change=on_change, on_step=on_step)
        assert ex.run()
        assert ex.wait(30.0) is RunState.PAUSED
        assert ex.status().line == 2 and ex.status().executed == 1
        assert ex.resume()
        assert ex.wait(30.0) is RunState.IDLE
    assert threads == {"er50-program"}
    assert other_thread_got_status and all(other_thread_got_status)
    assert states[:3] == [RunState.RUNNING, RunState.PAUSED, RunState.RUNNING]
    assert states[-1] is RunState.IDLE


def test_a_raising_on_change_mid_motion_ends_in_error_and_the_robot_stops() -> None:
    end = _pose_from(START_Q, dx=300.0)
    src = (f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
           f"MoveL ({_fmt(end)}), 100;\n")
    prog = _program(src)
    with _cell(sim_time=False) as cell:
        cell.call(mc.Power(on=True))
        armed = threading.Event()

        def on_change(st: ExecutorStatus) -> None:
            if armed.is_set():
                raise ValueError("status pane gone")

        ex = Executor(cell, prog, on_change=on_change)
        assert ex.run()
        assert cell.wait_until(lambda s: s.active_command == "MoveL" and s.progress > 0.1,
                               10.0) is not None
        armed.set()
        assert ex.pause()  # its on_change raises
        assert ex.wait(5.0) is RunState.ERROR
        assert ex.status().message == ("line 2: the on_change callback raised ValueError: "
                                       "status pane gone; the program was stopped")
        assert cell.wait_until(lambda s: not s.moving and not s.active_command, 5.0)
        assert math.dist(cell.status().tcp_pose[:3], end[:3]) > 10.0  # stopped short
        # Consistent afterwards: Run continues the interrupted line on its path.
        armed.clear()
        assert ex.run()
        assert ex.wait(20.0) is RunState.IDLE
        assert ex.status().message == "program finished"
        assert cell.wait_until(lambda s: math.dist(s.tcp_pose[:3], end[:3]) < 1e-2, 2.0)


def test_a_pause_sent_to_the_cell_shows_as_paused_and_resumes() -> None:
    end = _pose_from(START_Q, dx=150.0)
    src = (f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
           f"MoveL ({_fmt(end)}), 100;\n")
    prog = _program(src)
    with _cell(sim_time=False) as cell:
        cell.call(mc.Power(on=True))
        ex = Executor(cell, prog)
        assert ex.run()
        assert cell.wait_until(lambda s: s.active_command == "MoveL" and s.progress > 0.1,
                               10.0) is not None
        cell.send(mc.Pause())  # not through the executor
        assert _until(lambda: ex.state is RunState.PAUSED, 2.0)
        assert ex.status().message.startswith("line 2: paused by the controller")
        # Resumed at the cell too: the executor follows.
        cell.send(mc.Resume())
        assert _until(lambda: ex.state is RunState.RUNNING, 2.0)
        cell.send(mc.Pause())
        assert _until(lambda: ex.state is RunState.PAUSED, 2.0)
        assert ex.resume()
        assert ex.wait(20.0) is RunState.IDLE
        assert ex.status().message == "program finished"
        assert cell.wait_until(lambda s: math.dist(s.tcp_pose[:3], end[:3]) < 1e-2, 2.0)


def test_a_manual_lease_lapse_pauses_and_resume_needs_the_lease() -> None:
    end = _pose_from(START_Q, dx=150.0)
    src = (f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
           f"MoveL ({_fmt(end)}), 100;\n")
    prog = _program(src)
    with _cell(sim_time=False, mode=mc.OperatingMode.MANUAL) as cell:
        cell.call(mc.Power(on=True))
        ex = Executor(cell, prog)
        v = ex.run()
        assert not v and v.reason == ("MANUAL mode: hold the enabling (hold-to-run) switch "
                                      "to run the program")
        assert ex.state is RunState.IDLE
        cell.hold_to_run(True)
        assert cell.wait_until(lambda s: s.lease_alive, 1.0) is not None
        assert ex.run()
        end_t = time.monotonic() + 10.0
        while cell.status().progress < 0.2 or cell.status().active_command != "MoveL":
            cell.keep_alive(0.01)
            assert time.monotonic() < end_t
        time.sleep(0.3)  # the operator's thread stops renewing: the lease lapses
        assert _until(lambda: ex.state is RunState.PAUSED, 2.0)
        assert "hold-to-run released" in ex.status().message
        v = ex.can_resume()
        assert not v and v.reason == ("MANUAL mode: hold the enabling (hold-to-run) switch "
                                      "to resume")
        cell.hold_to_run(True)
        assert cell.wait_until(lambda s: s.lease_alive, 1.0) is not None
        assert ex.resume()
        end_t = time.monotonic() + 20.0
        while ex.state is not RunState.IDLE:
            cell.keep_alive(0.02)
            assert time.monotonic() < end_t, ex.status()
        cell.hold_to_run(False)
        assert ex.status().message == "program finished"
        assert cell.wait_until(lambda s: math.dist(s.tcp_pose[:3], end[:3]) < 1e-2, 2.0)


def test_run_from_a_line_announces_its_approach_and_finishes() -> None:
    a = _pose_from(START_Q, dx=60.0)
    b = _pose_from(START_Q, dx=60.0, dy=80.0)
    src = (f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
           f"MoveL ({_fmt(a)}), 100;\n"
           f"MoveL ({_fmt(b)}), 100;\n"
           "Wait 0.1;\n")
    prog = _program(src)
    notices: list[tuple[int, str]] = []
    approaching: list[str] = []

    def on_change(st: ExecutorStatus) -> None:
        if st.approaching:
            approaching.append(st.message)

    with _cell() as cell:
        cell.call(mc.Power(on=True))
        ex = Executor(cell, prog, on_change=on_change,
                      on_notice=lambda line, text: notices.append((line, text)))
        for line, why in ((0, "line 0 is outside the program: lines start at 1"),
                          (9, "line 9 is outside the program (its last statement is on "
                              "line 4)")):
            v = ex.can_run_from(line)
            assert not v and v.reason == why
        assert ex.run_from(3)
        assert ex.wait(30.0) is RunState.IDLE
        assert ex.status().executed == 2  # the MoveL on line 3 and the Wait
        assert math.dist(ROBOT.forward_pose(cell.status().cmd_joints_deg)[:3], b[:3]) < 1e-6
        rows = cell.worker.recorder.ring
        assert (rows[:, -1] == -3).any()  # the approach, recorded with the negative line
        assert not (rows[:, -1] == 2).any()  # line 2 never ran
    assert len(notices) == 1 and notices[0][0] == 3
    text = notices[0][1]
    assert text.startswith("run from line 3: the MoveL starts at (")
    assert "(largest joint) from where the robot stands: approaching (" in text
    assert text.endswith(") first with MoveJ at 10 %")
    assert approaching == [notices[0][1]]


def test_a_breakpoint_pauses_before_its_line_and_jump_counters_start_fresh() -> None:
    src = (f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
           "top:\n"
           "Wait 0.05;\n"
           "Jump top, 2;\n"
           "Wait 0.05;\n")
    prog = _program(src)
    lines: list[int] = []
    with _cell() as cell:
        cell.call(mc.Power(on=True))
        ex = Executor(cell, prog, on_step=lambda _i, line: lines.append(line))
        v = ex.set_breakpoints([3, 2])
        assert not v and "line 2 holds no statement" in v.reason
        assert ex.breakpoints == ()
        v = ex.can_run_from(2)
        assert not v and v.reason.startswith("line 2 holds no statement")
        assert ex.set_breakpoints([3]) and ex.breakpoints == (3,)
        assert ex.run()
        assert ex.wait(30.0) is RunState.PAUSED
        st = ex.status()
        assert (st.line, st.executed) == (3, 1)
        assert st.message == "breakpoint at line 3: resume to continue"
        assert ex.resume()  # runs line 3 and the Jump (its counter 2 -> 1), back at line 3
        assert ex.wait(30.0) is RunState.PAUSED
        assert (ex.status().line, ex.status().executed) == (3, 3)
        assert ex.stop() and ex.state is RunState.STOPPED
        assert ex.set_breakpoints([])
        lines.clear()
        assert ex.run_from(3)
        assert ex.wait(30.0) is RunState.IDLE
        # Fresh counters: the Jump jumps twice again, three passes, then line 5.
        assert lines == [3, 4, 3, 4, 3, 4, 5]
        assert ex.status().executed == 7


def test_a_lost_client_heartbeat_pauses_the_program_and_resume_continues() -> None:
    # The heartbeat is watched on the process transport only.
    end = _pose_from(START_Q, dx=150.0)
    src = (f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
           f"MoveL ({_fmt(end)}), 100;\n")
    prog = _program(src)
    with Cell(transport="process", mode=mc.OperatingMode.AUTOMATIC,
              initial_joints_deg=START_Q, heartbeat_timeout_s=0.3) as cell:
        assert cell.call(mc.Power(on=True), 10.0).kind.value == "done"
        ex = Executor(cell, prog)
        assert ex.run()
        end_t = time.monotonic() + 10.0
        while cell.status().progress < 0.2 or cell.status().active_command != "MoveL":
            cell.keep_alive(0.01)
            assert time.monotonic() < end_t
        time.sleep(0.6)  # the caller's thread (a frozen GUI) sends no heartbeat
        assert ex.state is RunState.PAUSED
        assert "heartbeat lost" in ex.status().message
        cell.keep_alive(0.05)  # the GUI is back
        assert ex.resume()
        end_t = time.monotonic() + 20.0
        while ex.state is not RunState.IDLE:
            cell.keep_alive(0.02)
            assert time.monotonic() < end_t, ex.status()
        assert ex.status().message == "program finished"
