"""Nothing stops the cycle without braking.

An exception anywhere in a cycle (a command handler, a motion's step, the
planner, ruckig, the recorder, the status publish, the PLCopen tables) must
end in the category-1 braking ramp, an error event with the traceback, and a
worker that keeps answering in GroupErrorStop until Reset. Controlword 0
without a ramp only when braking itself fails. Recording I/O errors stop the
recording, never the motion. Each case is judged on the per-cycle recording
of the real worker on the simulated cell, on simulated time.
"""

from __future__ import annotations

import gc
import os
import shutil
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from er50hmi.motion import commands as c
from er50hmi.motion import scheduler
from er50hmi.motion.motions import EStopRamp
from er50hmi.motion.plcopen import MotionEvent
from er50hmi.motion.status import ErrorKind, GroupState, ReplyKind
from er50hmi.motion.worker import GC_GEN1_EVERY

from .helpers import (
    DT,
    MODEL,
    Q_GENERAL,
    Recording,
    check_estop_ramp,
    done,
    expect,
    power_on,
    send_when,
    sim_cell,
    wait_status,
)

FAR = (-60.0, 20.0, 100.0, -80.0, 100.0, -100.0)
DISABLED = "switch on disabled"


def _boom(*_args: Any, **_kw: Any) -> Any:
    raise RuntimeError("injected fault")


def _moving_fast(w: Any) -> bool:
    return w.motion is not None and w.motion.progress > 0.4


def _at_cruise_then(cell: Any, act: Callable[[Any], None]) -> None:
    """Run ``act(worker)`` inside the worker's cycle once the MoveJ cruises."""
    # A no-op command carries the injection into the worker's own thread.
    cmd = c.ResetCycleStats()

    def inject(cmd_arg: Any, _orig=cell.worker._handlers[c.ResetCycleStats]) -> None:
        act(cell.worker)
        _orig(cmd_arg)

    cell.worker._handlers[c.ResetCycleStats] = inject
    send_when(cell, _moving_fast, cmd)


def _judge_braked(events: list[Any], rows: np.ndarray, words: str, late: int = 0) -> None:
    """The ramp starts in the cycle of the error, or ``late`` cycles after it when the
    error came after that cycle's setpoints were out (recorder, publish, planner)."""
    internal = [e for e in events if e.code == "internal_error"]
    assert internal, f"no internal_error event: {events}"
    assert words in internal[0].message and "Traceback" in internal[0].message
    t_err = internal[0].t_s + late * DT
    v0 = check_estop_ramp(rows, t_err)
    assert v0.max() > 0.5 * MODEL.max_speed_deg_s[0], "it was not moving fast"


def _after_braking(cell: Any) -> None:
    """Braked to standstill, drives off, GroupErrorStop; commands still answered; Reset
    never moves the robot."""
    st = wait_status(cell, lambda s: all(d == DISABLED for d in s.drive_states), 10.0,
                     "drives disabled")
    assert st.group_state is GroupState.ERROR_STOP and st.error_kind is ErrorKind.INTERNAL
    assert "internal error" in st.error
    expect(cell.call(c.MoveJ(joints_deg=Q_GENERAL)), ReplyKind.REJECTED, "error stop")
    done(cell, c.SetSpeedMode(c.SpeedMode.MIDDLE))
    q_before = np.array(cell.status().cmd_joints_deg)
    done(cell, c.Reset())
    after = wait_status(cell, lambda s: s.group_state is GroupState.DISABLED and not s.error,
                        5.0, "reset to GroupDisabled")
    assert np.abs(np.array(after.cmd_joints_deg) - q_before).max() < 1e-3


def _run_and_break(rec_path: Path, act: Callable[[Any], None], words: str,
                   late: int = 0) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        with Recording(cell, rec_path) as rec:
            move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=100.0))
            _at_cruise_then(cell, act)
            failed = cell.wait(move, 30.0)
            wait_status(cell, lambda s: all(d == DISABLED for d in s.drive_states), 10.0,
                        "drives disabled")
        expect(failed, ReplyKind.FAILED, "internal error")
        _judge_braked(cell.events(), rec.rows, words, late)
        _after_braking(cell)


def test_an_exception_in_the_motion_step_brakes(rec_path: Path) -> None:
    def break_step(w: Any) -> None:
        w.motion.step = _boom

    _run_and_break(rec_path, break_step, "injected fault")


def test_an_exception_in_ruckig_brakes(rec_path: Path) -> None:
    class BrokenRuckig:
        def update(self, *_a: Any) -> Any:
            raise RuntimeError("ruckig exploded")

    def break_ruckig(w: Any) -> None:
        w.motion.profile._rk = BrokenRuckig()

    _run_and_break(rec_path, break_ruckig, "ruckig exploded")


def test_an_exception_in_the_recorder_brakes(rec_path: Path) -> None:
    def break_recorder(w: Any) -> None:
        original = w.recorder.add
        calls = {"n": 0}

        def add(row: Any) -> None:
            calls["n"] += 1
            original(row)  # keep the ring for the judgement, then fail once
            if calls["n"] == 1:
                raise RuntimeError("recorder exploded")

        w.recorder.add = add

    _run_and_break(rec_path, break_recorder, "recorder exploded", late=1)


def test_an_exception_in_the_status_publish_brakes(rec_path: Path) -> None:
    def break_publish(w: Any) -> None:
        original = w.port.publish
        calls = {"n": 0}

        def publish(status: Any) -> None:
            calls["n"] += 1
            if calls["n"] <= 3:
                raise RuntimeError("publish exploded")
            original(status)

        w.port.publish = publish

    _run_and_break(rec_path, break_publish, "publish exploded", late=1)


def test_an_exception_in_a_command_handler_brakes_and_the_batch_is_answered(
        rec_path: Path) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        with Recording(cell, rec_path) as rec:
            move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=100.0))
            cell.worker._handlers[c.SetSpeedMode] = _boom
            bad = send_when(cell, _moving_fast, c.SetSpeedMode(c.SpeedMode.HIGH))
            failed = cell.wait(move, 30.0)
            wait_status(cell, lambda s: all(d == DISABLED for d in s.drive_states), 10.0,
                        "drives disabled")
        expect(cell.wait(bad), ReplyKind.REJECTED, "internal error", "SetSpeedMode")
        expect(failed, ReplyKind.FAILED, "internal error")
        _judge_braked(cell.events(), rec.rows, "injected fault")


def test_an_exception_in_the_planner_brakes(rec_path: Path, monkeypatch: Any) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        with Recording(cell, rec_path) as rec:
            move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=100.0))
            wait_status(cell, lambda s: s.active_id == move, 10.0, "MoveJ running")
            # The next plan fails inside the planner while the first MoveJ cruises.
            monkeypatch.setattr(scheduler, "plan_movej", _boom)
            second = send_when(cell, _moving_fast, c.MoveJ(joints_deg=Q_GENERAL))
            expect(cell.wait(second, 30.0), ReplyKind.REJECTED, "internal planning error")
            failed = cell.wait(move, 30.0)
            wait_status(cell, lambda s: all(d == DISABLED for d in s.drive_states), 10.0,
                        "drives disabled")
        expect(failed, ReplyKind.FAILED, "internal error")
        _judge_braked(cell.events(), rec.rows, "injected fault", late=1)
        _after_braking(cell)


def test_an_illegal_plcopen_transition_is_reported_and_brakes(rec_path: Path) -> None:
    def illegal(w: Any) -> None:
        w._group_event(MotionEvent.RESET_POWERED)  # no entry for GroupMoving

    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        with Recording(cell, rec_path) as rec:
            move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=100.0))
            _at_cruise_then(cell, illegal)
            expect(cell.wait(move, 30.0), ReplyKind.FAILED, "internal error")
            wait_status(cell, lambda s: all(d == DISABLED for d in s.drive_states), 10.0,
                        "drives disabled")
        events = cell.events()
        bad = [e for e in events if e.code == "illegal_transition"]
        assert bad and "reset (powered)" in bad[0].message and "GroupMoving" in bad[0].message
        _judge_braked(events, rec.rows, "IllegalTransition")


def test_when_braking_itself_fails_the_drives_are_cut_at_once(monkeypatch: Any) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=100.0))

        def break_both(w: Any) -> None:
            monkeypatch.setattr(EStopRamp, "step", _boom)
            w.motion.step = _boom

        _at_cruise_then(cell, break_both)
        expect(cell.wait(move, 30.0), ReplyKind.FAILED)
        st = wait_status(cell, lambda s: not s.powered, 5.0, "drives off")
        # Controlword 0 (disable voltage) went to every drive, without a ramp.
        assert all(cw == 0 for cw in cell.worker.drives.out.controlword)
        assert st.group_state is GroupState.ERROR_STOP
        monkeypatch.undo()


# ---- recording errors never touch the motion --------------------------------------------
def _record_then(cell: Any, path: Path, act: Callable[[], None]) -> Any:
    done(cell, c.StartRecording(str(path)))
    assert cell.status().recording == str(path)
    move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=50.0))
    wait_status(cell, lambda s: s.active_id == move and s.progress > 0.1, 30.0, "moving")
    act()
    return move


def test_disk_full_stops_the_recording_not_the_motion(tmp_path: Path) -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        path = tmp_path / "rec.csv"

        def disk_full() -> None:
            # The file's descriptor now writes to /dev/full: ENOSPC on the next write.
            full = os.open("/dev/full", os.O_WRONLY)
            os.dup2(full, cell.worker.recorder._file.fileno())
            os.close(full)

        move = _record_then(cell, path, disk_full)
        expect(cell.wait(move, 60.0), ReplyKind.DONE)
        st = wait_status(cell, lambda s: not s.recording, 5.0, "recording cleared")
        assert st.group_state is GroupState.STANDBY and not st.error
        assert np.abs(np.array(st.cmd_joints_deg) - np.array(FAR)).max() < 1e-6
        rec = [e for e in cell.events() if e.code == "recording"]
        assert rec and "No space left on device" in rec[0].message and str(path) in rec[0].message
        expect(cell.call(c.StopRecording()), ReplyKind.REJECTED, "not recording")


def test_a_removed_folder_stops_the_recording_not_the_motion(tmp_path: Path) -> None:
    folder = tmp_path / "records"
    folder.mkdir()
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        move = _record_then(cell, folder / "rec.csv", lambda: shutil.rmtree(folder))
        expect(cell.wait(move, 60.0), ReplyKind.DONE)
        # The presence check runs once a second (worker time) while rows are written.
        done(cell, c.Dwell(3.0))
        st = wait_status(cell, lambda s: not s.recording, 10.0, "recording cleared")
        assert st.group_state is GroupState.STANDBY and not st.error
        rec = [e for e in cell.events() if e.code == "recording"]
        assert rec and "removed" in rec[0].message


def test_recording_to_dev_full_is_refused_at_start() -> None:
    with sim_cell(Q_GENERAL) as cell:
        expect(cell.call(c.StartRecording("/dev/full")), ReplyKind.REJECTED,
               "/dev/full", "No space left")
        assert not cell.status().recording


# ---- memory ---------------------------------------------------------------------------------
def test_generation_one_is_collected_by_the_worker_while_moving() -> None:
    collected: list[tuple[int, str]] = []

    def on_gc(phase: str, info: dict[str, Any]) -> None:
        if phase == "start":
            collected.append((info["generation"], threading.current_thread().name))

    gc.callbacks.append(on_gc)
    try:
        with sim_cell(Q_GENERAL) as cell:
            power_on(cell)
            cycles0 = cell.status().cycle.cycles
            done(cell, c.MoveJ(joints_deg=FAR, speed_percent=5.0))
            cycles = cell.status().cycle.cycles - cycles0
    finally:
        gc.callbacks.remove(on_gc)
    assert cycles > 4 * GC_GEN1_EVERY
    gen1 = [name for gen, name in collected if gen == 1]
    assert len(gen1) >= cycles // GC_GEN1_EVERY - 1, (len(gen1), cycles)
    assert set(gen1) == {"er50-motion-worker"}
