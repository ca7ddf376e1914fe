"""The direct stop channel: E-stop, Stop and jog release reach the worker's next
cycle ahead of anything queued, each is answered once, and the latency from the
caller's send to the first braking sample is measured on the worker's clock."""

from __future__ import annotations

import time

import numpy as np

from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.motion.status import ReplyKind
from er50hmi.motion.stopword import StopWatch, StopWord

from .helpers import AUTOMATIC, Q_GENERAL, done, expect, power_on, wait_status

FAR = (-60.0, 20.0, 100.0, -80.0, 100.0, -100.0)


def test_a_signalled_stop_is_seen_once_whichever_path_comes_first() -> None:
    word = StopWord()
    watch = StopWatch(word.buf)
    assert watch.poll() == []
    e = c.EmergencyStop()
    word.signal(e)
    got = watch.poll()
    assert got == [c.EmergencyStop(id=e.id)]
    assert watch.poll() == []          # seen once
    assert not watch.take(e)           # its queued copy is not applied again
    # The queued copy first (the word written after that cycle's look): applied from
    # the queue, then the word's copy is not applied again.
    s = c.Stop()
    assert watch.take(s)
    word.signal(s)
    assert watch.poll() == []
    assert watch.take(c.SetSpeedMode(c.SpeedMode.HIGH))  # other commands pass


def test_two_stops_of_a_kind_before_a_cycle_lose_nothing() -> None:
    word = StopWord()
    watch = StopWatch(word.buf)
    first, second = c.JogStop(), c.JogStop()
    word.signal(first)
    word.signal(second)
    word.signal(c.EmergencyStop(id=7))
    got = watch.poll()
    assert [type(x).__name__ for x in got] == ["EmergencyStop", "JogStop"]
    assert got[1].id == second.id
    assert watch.take(first)     # the overwritten one still comes through the queue
    assert not watch.take(second)


def test_the_estop_reaches_the_next_cycle_behind_a_flood_across_processes() -> None:
    with Cell(transport="process", mode=AUTOMATIC, initial_joints_deg=Q_GENERAL) as cell:
        power_on(cell)
        arrivals: list[int] = []
        cell.add_listener(lambda item: arrivals.append(getattr(item, "id", 0)))
        move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=100.0))
        wait_status(cell, lambda s: s.active_id == move and s.progress > 0.2, 20.0, "moving")
        flood = [cell.send(c.SetOverride(100.0)) for _ in range(5000)]
        seq = cell.samples_head()
        t_send = time.monotonic()
        estop = cell.send(c.EmergencyStop())
        expect(cell.wait(estop, 10.0), ReplyKind.DONE)
        events = [e for e in cell.events() if e.code == "estop"]
        wait_status(cell, lambda s: not s.powered, 10.0, "drives off")
        expect(cell.wait(flood[-1], 30.0), ReplyKind.DONE)
        cell.keep_alive(0.1)  # the last batch of samples reaches the ring
        got, _, lost = cell.samples_since(seq)
        assert len([r for r in cell.replies(estop) if r.final]) == 1  # answered once
    assert len(arrivals) > 5000
    assert lost == 0 and events
    applied = got[np.isclose(got["t_s"], events[0].t_s)]
    assert len(applied) == 1
    latency_ms = (float(applied["mono_s"][0]) - t_send) * 1e3
    # One period plus scheduling on a loaded 2-core machine; bench/motion.py has the p99.
    assert 0.0 < latency_ms < 50.0, latency_ms


def test_jog_release_and_stop_travel_the_stop_word_on_the_thread_transport() -> None:
    from .helpers import sim_cell

    with sim_cell(Q_GENERAL, AUTOMATIC) as cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=50.0))
        wait_status(cell, lambda s: s.active_id == move and s.progress > 0.1, 20.0, "moving")
        stop = cell.send(c.Stop())
        expect(cell.wait(stop, 10.0), ReplyKind.DONE)
        assert len([r for r in cell.replies(stop) if r.final]) == 1  # answered once
        expect(cell.wait(move), ReplyKind.FAILED, "MC_Stop")
        done(cell, c.ReleaseStop())


def test_nothing_on_the_command_queue_can_hold_back_the_estop() -> None:
    """The command queue delivers nothing (as if thousands of commands were ahead of
    the E-stop in it): the E-stop still brakes in the next cycle, through the word."""
    from .helpers import sim_cell

    with sim_cell(Q_GENERAL, AUTOMATIC) as cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=FAR, speed_percent=50.0))
        wait_status(cell, lambda s: s.active_id == move and s.progress > 0.2, 20.0, "moving")
        port = cell.worker.port
        poll, wait = port.poll, port.wait
        port.poll = lambda *a: []          # the queue is stuck
        port.wait = lambda *a: []
        try:
            cell.send(c.EmergencyStop())
            st = wait_status(cell, lambda s: s.estop_latched, 5.0, "the E-stop applied")
        finally:
            port.poll, port.wait = poll, wait
        assert st.braking or not st.powered
