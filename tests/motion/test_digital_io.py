"""Digital I/O on the simulated cell through the Cell API: outputs the worker
writes (a program's SetOutput in any mode, an operator's forcing only in
MANUAL), inputs the tests set (SetInput), and WaitInput, the program's WaitDI:
in order with the queue, satisfied by the input, timing out without an error
stop, honouring Pause and the emergency stop."""

from __future__ import annotations

import pytest

from er50hmi.fieldbus import bus as fieldbus_bus
from er50hmi.fieldbus.simcell import SimulatedBus
from er50hmi.kinematics import Robot
from er50hmi.motion import commands as c
from er50hmi.motion.status import GroupState, ReplyKind

from .helpers import MANUAL, Q_GENERAL, done, expect, power_on, sim_cell, wait_status

Q_OTHER = (25.0, -15.0, 35.0, 5.0, 55.0, 30.0)


def test_the_channel_count_is_one_definition() -> None:
    assert c.DIGITAL_CHANNELS == fieldbus_bus.DIGITAL_CHANNELS == 16


def test_a_programs_output_reaches_the_terminal_in_automatic() -> None:
    with sim_cell() as cell:
        done(cell, c.SetOutput(channel=3, on=True, program=True))
        done(cell, c.SetOutput(channel=16, on=True, program=True))
        st = cell.status()
        assert st.output_on(3) and st.output_on(16) and not st.output_on(1)
        assert st.digital_out == (1 << 2) | (1 << 15)
        # The reply comes after the cycle's exchange: the terminal has it already.
        assert cell.worker.bus.digital_outputs == st.digital_out
        done(cell, c.SetOutput(channel=3, on=False, program=True))
        assert cell.status().digital_out == 1 << 15


def test_operators_force_outputs_in_manual_only() -> None:
    with sim_cell() as cell:
        refused = cell.call(c.SetOutput(channel=1, on=True))
        assert not cell.status().output_on(1)
    expect(refused, ReplyKind.REJECTED, "only in MANUAL")
    with sim_cell(mode=MANUAL) as cell:
        done(cell, c.SetOutput(channel=1, on=True))
        done(cell, c.SetOutput(channel=2, on=True, program=True))  # a program: any mode
        st = cell.status()
        events = cell.events()
    assert st.output_on(1) and st.output_on(2)
    assert any(e.code == "output" and "DO1 forced on" in e.message for e in events)


def test_a_programs_output_is_refused_during_an_emergency_stop() -> None:
    with sim_cell() as cell:
        done(cell, c.EmergencyStop())
        refused = cell.call(c.SetOutput(channel=2, on=True, program=True))
    expect(refused, ReplyKind.REJECTED, "emergency stop")


def test_inputs_set_on_the_simulated_cell_show_in_the_status() -> None:
    with sim_cell() as cell:
        done(cell, c.SetInput(channel=5, on=True))
        st = cell.status()
        assert st.input_on(5) and st.digital_in == 1 << 4 and st.digital_channels == 16
        done(cell, c.SetInput(channel=5, on=False))
        assert cell.status().digital_in == 0


def test_no_channel_17() -> None:
    with sim_cell() as cell:
        for cmd in (c.SetOutput(channel=17, on=True, program=True),
                    c.SetInput(channel=0, on=True), c.WaitInput(channel=17, on=True)):
            expect(cell.call(cmd), ReplyKind.REJECTED, "no digital channel")


def test_wait_input_is_satisfied_when_the_input_comes() -> None:
    with sim_cell() as cell:
        power_on(cell)
        wait = cell.send(c.WaitInput(channel=7, on=True, timeout_s=30.0, tag=4))
        st = wait_status(cell, lambda s: s.active_command == "WaitInput", 5.0, "waiting")
        assert st.active_tag == 4 and st.group_state is GroupState.MOVING
        done(cell, c.SetInput(channel=7, on=True))
        reply = cell.wait(wait, 10.0)
        t_done = cell.status().t_s
    expect(reply, ReplyKind.DONE)
    assert t_done < 30.0


def test_a_satisfied_wait_ends_at_once() -> None:
    with sim_cell() as cell:
        power_on(cell)
        t0 = cell.status().t_s
        done(cell, c.WaitInput(channel=1, on=False, timeout_s=5.0))
        assert cell.status().t_s - t0 < 0.1


def test_a_timed_out_wait_fails_without_an_error_stop_and_ends_the_queue() -> None:
    with sim_cell() as cell:
        power_on(cell)
        t0 = cell.status().t_s
        wait = cell.send(c.WaitInput(channel=2, on=True, timeout_s=0.5))
        behind = cell.send(c.MoveJ(joints_deg=Q_OTHER, speed_percent=20.0))
        failed = cell.wait(wait, 10.0)
        dropped = cell.wait(behind, 10.0)
        st = cell.status()
        again = cell.call(c.MoveJ(joints_deg=Q_OTHER, speed_percent=50.0))
    expect(failed, ReplyKind.FAILED, "DI2 did not turn on within 0.5 s")
    assert dropped.kind is ReplyKind.FAILED
    assert st.t_s - t0 == pytest.approx(0.5, abs=0.05)
    assert st.group_state is GroupState.STANDBY and not st.error
    assert max(abs(a - b) for a, b in zip(st.joints_deg, Q_GENERAL, strict=True)) < 0.01
    expect(again, ReplyKind.DONE)


def test_a_paused_wait_neither_ends_nor_times_out() -> None:
    with sim_cell() as cell:
        power_on(cell)
        wait = cell.send(c.WaitInput(channel=3, on=True, timeout_s=0.2))
        wait_status(cell, lambda s: s.active_command == "WaitInput", 5.0, "waiting")
        done(cell, c.Pause())
        done(cell, c.SetInput(channel=3, on=True))
        # Worker time passes (a Dwell cannot run while paused: let the client wait).
        for _ in range(5):
            cell.call(c.SetInput(channel=9, on=True))
        assert not any(r.final for r in cell.replies(wait))
        assert cell.status().paused
        done(cell, c.Resume())
        reply = cell.wait(wait, 10.0)
    expect(reply, ReplyKind.DONE)


def test_the_emergency_stop_fails_a_wait() -> None:
    with sim_cell() as cell:
        power_on(cell)
        wait = cell.send(c.WaitInput(channel=3, on=True))
        wait_status(cell, lambda s: s.active_command == "WaitInput", 5.0, "waiting")
        done(cell, c.EmergencyStop())
        reply = cell.wait(wait, 10.0)
    expect(reply, ReplyKind.FAILED, "emergency stop")


class TestTerminal:
    def test_inputs_reach_the_master_with_the_next_frame(self, robot: Robot) -> None:
        from er50hmi.fieldbus.bus import BusOutputs

        bus = SimulatedBus(robot)
        inputs = bus.open()
        bus.set_digital_input(16, True)
        assert inputs.digital_in == 0
        out = BusOutputs()
        out.digital_out = 0b101
        bus.exchange(out, 0.002)
        assert inputs.digital_in == 1 << 15 and bus.digital_outputs == 0b101
        bus.inject_comm_loss(cycles=1)
        bus.set_digital_input(1, True)
        out.digital_out = 0
        bus.exchange(out, 0.002)  # lost: the last good values, the terminal keeps its outputs
        assert inputs.digital_in == 1 << 15 and bus.digital_outputs == 0b101
        assert inputs.link_ok and inputs.missed_frames == 1
        bus.exchange(out, 0.002)
        assert inputs.digital_in == (1 << 15) | 1 and bus.digital_outputs == 0
        bus.set_digital_inputs(0)
        assert bus.digital_inputs == 0

    @pytest.mark.parametrize("channel", [0, 17, True, 1.0])
    def test_bad_channels_are_refused(self, robot: Robot, channel: object) -> None:
        with pytest.raises(ValueError, match=r"DI1\.\.DI16"):
            SimulatedBus(robot).set_digital_input(channel, True)  # type: ignore[arg-type]
