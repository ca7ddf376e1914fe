"""The lost-frame window through the motion worker: isolated lost frames (up to
the 20 ms window) change nothing a user would notice, a longer loss is a
GroupErrorStop naming who stopped answering, and Reset recovers once frames
come back. The loss is injected inside the worker's cycle, on its own clock."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.motion.status import ErrorKind, GroupState, ReplyKind

from .helpers import Q_GENERAL, done, expect, power_on, sim_cell, wait_status

FAR = (-40.0, 10.0, 60.0, -30.0, 80.0, -60.0)


def inject_when(cell: Cell, predicate: Callable[[Any], bool], fn: Callable[[Any], None]) -> None:
    """Call ``fn(bus)`` in the first worker cycle in which ``predicate(worker)`` holds."""
    worker = cell.worker
    port = worker.port
    poll = port.poll

    def poll_and_maybe(*args: Any) -> list[c.Command]:
        if predicate(worker):
            port.poll = poll
            fn(worker.bus)
        return poll(*args)

    port.poll = poll_and_maybe


def moving(w: Any) -> bool:
    return w.motion is not None and w.motion.progress > 0.3


def run_move_with_loss(cycles: int) -> tuple[Any, Any, list[Any], int]:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        missed: list[int] = []
        exchange = cell.worker.bus.exchange

        def counting(outputs: Any, dt_s: float) -> Any:
            inputs = exchange(outputs, dt_s)
            missed.append(inputs.missed_frames)
            return inputs

        cell.worker.bus.exchange = counting
        inject_when(cell, moving, lambda bus: bus.inject_comm_loss(cycles=cycles))
        reply = cell.call(c.MoveJ(joints_deg=FAR, speed_percent=30.0))
        st = cell.status()
        events = cell.events()
    return reply, st, events, max(missed)


def test_a_single_lost_frame_changes_nothing() -> None:
    reply, st, events, most = run_move_with_loss(1)
    expect(reply, ReplyKind.DONE)
    assert most == 1  # it was lost, and counted
    assert st.group_state is GroupState.STANDBY and not st.error and st.missed_frames == 0
    assert np.abs(np.array(st.joints_deg) - FAR).max() < 0.01
    assert not [e for e in events if e.severity.value == "error"]


def test_losses_up_to_the_window_change_nothing() -> None:
    reply, st, _, most = run_move_with_loss(10)  # 10 cycles of 2 ms: 20 ms, the window
    expect(reply, ReplyKind.DONE)
    assert most == 10
    assert st.group_state is GroupState.STANDBY and not st.error
    assert not any(st.drive_errors)  # the drives' own watchdog did not run out either


def test_a_loss_past_the_window_error_stops_naming_who_stopped_answering() -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        inject_when(cell, moving, lambda bus: bus.inject_comm_loss(cycles=11))
        reply = cell.call(c.MoveJ(joints_deg=FAR, speed_percent=30.0))
        st = wait_status(cell, lambda s: s.group_state is GroupState.ERROR_STOP
                         and not s.braking, 5.0, "braked")
        events = cell.events()
        reset = cell.call(c.Reset())
        after = cell.status()
        back = cell.call(c.MoveJ(joints_deg=Q_GENERAL, speed_percent=30.0))
    expect(reply, ReplyKind.FAILED, "communication lost", "A1..A6", "stopped answering")
    assert st.error_kind is ErrorKind.COMM_LOSS
    assert "22 ms" in st.error and "window is 20 ms" in st.error
    assert any(e.code == "error_stop" and "stopped answering" in e.message for e in events)
    # Frames came back before the drives' watchdog ran out: a reset keeps them powered.
    expect(reset, ReplyKind.DONE)
    assert after.group_state is GroupState.STANDBY and after.powered
    expect(back, ReplyKind.DONE)


def test_a_lasting_loss_still_error_stops() -> None:
    with sim_cell(Q_GENERAL) as cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=30.0))
        wait_status(cell, lambda s: s.progress > 0.2, what="20 %")
        done(cell, c.InjectFault(kind="comm_loss"))
        failed = cell.wait(move)
        st = cell.status()
    expect(failed, ReplyKind.FAILED, "communication lost")
    assert st.error_kind is ErrorKind.COMM_LOSS and st.missed_frames > 10
