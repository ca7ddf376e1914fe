"""The simulated ER50 cell: the DriveBus contract, the coupled plant and the
fault injections, run through a real master loop (conftest.Master)."""

from __future__ import annotations

import pytest

from er50hmi.fieldbus import cia402
from er50hmi.fieldbus.bus import BusOutputs, DriveBus
from er50hmi.fieldbus.cia402 import DriveState, Wish, state_of
from er50hmi.fieldbus.simcell import COMM_LOSS_TEXT, SimulatedBus
from er50hmi.kinematics import Robot

from .conftest import Master

S = DriveState
OE = [S.OPERATION_ENABLED] * 6


def test_is_a_drive_bus(robot: Robot) -> None:
    bus: DriveBus = SimulatedBus(robot)
    assert bus.n_axes == 6
    assert bus.name


def test_initial_counts_match_the_initial_joints(robot: Robot) -> None:
    q0 = [10.0, -20.0, 30.0, 45.0, -15.0, 100.0]
    bus = SimulatedBus(robot, q0)
    inputs = bus.open()
    axes = robot.axes_from_joints(q0)
    assert inputs.position_actual == robot.counts_from_axes(axes)
    assert bus.plant_axes_deg() == pytest.approx(list(axes), abs=1e-12)
    assert bus.plant_joints_deg() == pytest.approx(q0, abs=1e-12)
    assert [state_of(sw) for sw in inputs.statusword] == [S.NOT_READY_TO_SWITCH_ON] * 6


def test_default_start_is_home(robot: Robot) -> None:
    bus = SimulatedBus(robot)
    assert bus.plant_joints_deg() == list(robot.model.home_deg)


@pytest.mark.parametrize("joints", [[0.0] * 5, [0.0, 0.0, 0.0, float("nan"), 0.0, 0.0]])
def test_bad_initial_joints_are_refused(robot: Robot, joints: list[float]) -> None:
    with pytest.raises(ValueError, match="initial_joints_deg"):
        SimulatedBus(robot, joints)


def test_exchange_needs_an_open_bus_and_positive_dt(robot: Robot) -> None:
    bus = SimulatedBus(robot)
    with pytest.raises(RuntimeError, match="not open"):
        bus.exchange(BusOutputs(), 0.001)
    bus.open()
    with pytest.raises(ValueError, match="dt_s"):
        bus.exchange(BusOutputs(), 0.0)
    bus.close()
    with pytest.raises(RuntimeError, match="not open"):
        bus.exchange(BusOutputs(), 0.001)


def test_exchange_advances_simulated_time_and_reuses_its_inputs(cell: Master) -> None:
    first = cell.inputs
    for _ in range(3):
        assert cell.cycle(Wish.DISABLED, dt=0.002) is first
    assert cell.bus.time_s == pytest.approx(0.006)
    assert cell.bus.cycles == 3
    assert cell.states() == [S.SWITCH_ON_DISABLED] * 6


def test_master_enables_all_six_in_a_few_cycles(cell: Master) -> None:
    assert cell.enable() == 4  # init, shutdown, switch on, enable operation
    assert all(sw & cia402.SW_CSP_FOLLOWING for sw in cell.inputs.statusword)
    assert cell.inputs.mode_display == [8] * 6
    assert cell.inputs.error_code == [0] * 6


def test_a_joint_move_reaches_its_target_within_a_count(cell: Master, robot: Robot) -> None:
    cell.enable()
    target = [20.0, -10.0, 40.0, 30.0, 25.0, -60.0]
    cell.move_axes(target)
    assert all(abs(a - t) <= 1 for a, t in zip(cell.inputs.position_actual,
                                               robot.counts_from_axes(target), strict=True))
    assert all(sw & cia402.SW_TARGET_REACHED for sw in cell.inputs.statusword)


class TestCouplingInThePlant:
    def test_uncompensated_axis4_move_drags_joints_5_and_6(self, cell: Master) -> None:
        cell.enable()
        cell.move_axes([0.0, 0.0, 0.0, 90.0, 0.0, 0.0])
        q = cell.bus.plant_joints_deg()
        assert q[3] == pytest.approx(90.0, abs=1e-4)
        assert round(q[4], 4) == -1.3235
        assert round(q[5], 4) == -1.4754

    def test_compensated_axes_give_the_wished_joints(self, cell: Master, robot: Robot) -> None:
        cell.enable()
        m = robot.axes_from_joints([0.0, 0.0, 0.0, 90.0, 0.0, 0.0])
        assert m[4] == pytest.approx(90 / 68)
        assert m[5] == pytest.approx((90 + 90 / 68) / 61)
        cell.move_axes(list(m))
        q = cell.bus.plant_joints_deg()
        # Within quantisation: one count of each contributing axis.
        lsb = [1.0 / k for k in robot.counts_per_deg]
        tol = [lsb[0], lsb[1], lsb[2], lsb[3], lsb[4] + lsb[3] / 68,
               lsb[5] + (lsb[3] + lsb[4]) / 61]
        for i, want in enumerate([0.0, 0.0, 0.0, 90.0, 0.0, 0.0]):
            assert abs(q[i] - want) <= tol[i], f"J{i + 1}"
        # Reading back through the controller's path (counts -> axes -> joints).
        seen = robot.joints_from_axes(robot.axes_from_counts(cell.inputs.position_actual))
        assert max(abs(a - b) for a, b in zip(seen, q, strict=True)) < 1e-5


class TestCommLoss:
    """Lost frames: isolated ones are tolerated (last good inputs, ``missed_frames``
    counts); a loss longer than the lost-frame window (20 ms) takes the link down."""

    def test_the_link_is_lost_only_after_the_window(self, cell: Master) -> None:
        cell.enable()
        before = list(cell.inputs.statusword)
        cell.bus.inject_comm_loss()
        for n in range(1, 21):  # 20 cycles of 1 ms: within the window
            inputs = cell.cycle(Wish.ENABLED)
            assert inputs.link_ok, f"link lost after {n} ms"
            assert inputs.missed_frames == n
            assert inputs.statusword == before  # the last good values
        inputs = cell.cycle(Wish.ENABLED)
        assert not inputs.link_ok
        assert inputs.missed_frames == 21
        assert COMM_LOSS_TEXT in inputs.link_error
        assert "A1..A6" in inputs.link_error and "I/O terminal" in inputs.link_error
        assert "21 ms" in inputs.link_error and "window is 20 ms" in inputs.link_error
        assert cell.states() == OE  # the drives' own watchdog (50 cycles) has not run out
        cell.bus.clear_comm_loss()
        inputs = cell.cycle(Wish.ENABLED)
        assert inputs.link_ok and inputs.link_error == "" and inputs.missed_frames == 0

    def test_drives_fault_after_the_watchdog(self, robot: Robot) -> None:
        cell = Master(SimulatedBus(robot, watchdog_cycles=3, lost_frame_window_s=0.0))
        cell.enable()
        before = list(cell.inputs.statusword)
        cell.bus.inject_comm_loss()
        for n in range(1, 6):
            inputs = cell.cycle(Wish.ENABLED)
            assert not inputs.link_ok  # a window of 0: every lost frame counts
            assert COMM_LOSS_TEXT in inputs.link_error
            assert inputs.statusword == before  # the last good values
            drives = [d.state for d in cell.bus.drives]
            if n < 3:
                assert drives == OE
            elif n == 3:
                assert drives == [S.FAULT_REACTION_ACTIVE] * 6
            else:
                assert drives == [S.FAULT] * 6
        assert "A1..A6" in cell.inputs.link_error
        cell.bus.clear_comm_loss()
        inputs = cell.cycle(Wish.ENABLED)
        assert inputs.link_ok
        assert inputs.link_error == ""
        assert cell.states() == [S.FAULT] * 6
        assert inputs.error_code == [cia402.ERR_COMM_WATCHDOG] * 6
        for _ in range(3):
            cell.cycle(Wish.FAULT_RESET)
        assert cell.states() == [S.SWITCH_ON_DISABLED] * 6
        cell.enable()

    def test_a_short_loss_inside_the_window_is_survived(self, cell: Master) -> None:
        cell.enable()
        cell.bus.inject_comm_loss(cycles=2)
        first = cell.cycle(Wish.ENABLED)
        assert first.link_ok and first.missed_frames == 1
        second = cell.cycle(Wish.ENABLED)
        assert second.link_ok and second.missed_frames == 2
        back = cell.cycle(Wish.ENABLED)
        assert back.link_ok and back.missed_frames == 0
        assert cell.states() == OE
        assert not cell.bus.comm_lost

    def test_the_axes_stop_while_the_link_is_down(self, robot: Robot) -> None:
        cell = Master(SimulatedBus(robot, watchdog_cycles=3))
        cell.enable()
        k = robot.counts_per_deg
        for n in range(1, 200):
            cell.cycle(Wish.ENABLED, [round(k[i] * 0.05 * n) for i in range(6)])
        cell.bus.inject_comm_loss()
        for _ in range(20):
            cell.cycle(Wish.ENABLED, [round(k[i] * 20.0) for i in range(6)])
        stopped = cell.bus.plant_axes_deg()
        for _ in range(20):
            cell.cycle(Wish.ENABLED)
        assert cell.bus.plant_axes_deg() == stopped
        assert all(abs(m - 10.0) < 0.1 for m in stopped)

    @pytest.mark.parametrize("window", [-0.001, float("nan"), True, "20ms"])
    def test_bad_windows_are_refused(self, robot: Robot, window: object) -> None:
        with pytest.raises(ValueError, match="lost-frame window"):
            SimulatedBus(robot, lost_frame_window_s=window)  # type: ignore[arg-type]

    @pytest.mark.parametrize("cycles", [0, -1, 2.5, True])
    def test_bad_cycle_counts_are_refused(self, robot: Robot, cycles: object) -> None:
        with pytest.raises(ValueError, match="cycles"):
            SimulatedBus(robot).inject_comm_loss(cycles)  # type: ignore[arg-type]


class TestDriveFaults:
    def test_one_drive_faults_the_others_stay(self, cell: Master) -> None:
        cell.enable()
        cell.bus.inject_drive_fault(2)
        cell.cycle(Wish.ENABLED)
        assert cell.states()[2] is S.FAULT_REACTION_ACTIVE
        cell.cycle(Wish.ENABLED)
        states = cell.states()
        assert states[2] is S.FAULT
        assert states[:2] + states[3:] == [S.OPERATION_ENABLED] * 5
        code = cell.inputs.error_code[2]
        assert code == cia402.ERR_POWER_SECTION
        assert cia402.axis_error_text(2, code) == "A3: 0x5400 power section fault"

    def test_a_persistent_fault_refuses_reset_until_cleared(self, cell: Master) -> None:
        cell.enable()
        cell.bus.inject_drive_fault(5, 0x7500, persistent=True)
        for _ in range(6):
            cell.cycle(Wish.FAULT_RESET)
        assert cell.states()[5] is S.FAULT
        assert cell.inputs.error_code[5] == 0x7500
        assert cell.masters[5].reset_edges >= 2
        cell.bus.clear_drive_fault(5)
        for _ in range(2):
            cell.cycle(Wish.FAULT_RESET)
        assert cell.states()[5] is S.SWITCH_ON_DISABLED
        assert cell.inputs.error_code[5] == 0

    def test_an_overpowering_load_trips_the_following_error(self, cell: Master) -> None:
        cell.enable()
        start = cell.bus.plant_axes_deg()
        cell.bus.inject_following_error(1, drag_deg_s=30.0)
        for _ in range(100):
            cell.cycle(Wish.ENABLED, cell.out.target_position)
        states = cell.states()
        assert states[1] is S.FAULT
        assert [s for i, s in enumerate(states) if i != 1] == [S.OPERATION_ENABLED] * 5
        assert cell.inputs.error_code[1] == cia402.ERR_FOLLOWING_ERROR
        assert cell.inputs.statusword[1] & cia402.SW_FOLLOWING_ERROR
        moved = cell.bus.plant_axes_deg()[1] - start[1]
        assert 2.0 < moved < 2.1  # just past axis 2's 2 deg window

    def test_a_jammed_axis_trips_once_the_target_moves_on(self, cell: Master,
                                                          robot: Robot) -> None:
        cell.enable()
        cell.bus.inject_following_error(3, drag_deg_s=0.0)
        hold = list(cell.out.target_position)
        for _ in range(200):
            cell.cycle(Wish.ENABLED, hold)
        assert cell.states() == OE
        k4 = robot.counts_per_deg[3]
        for n in range(1, 200):
            target = list(hold)
            target[3] += round(k4 * 0.05 * n)  # 50 deg/s
            cell.cycle(Wish.ENABLED, target)
            if cell.states()[3] is S.FAULT:
                break
        assert cell.states()[3] is S.FAULT
        assert cell.inputs.error_code[3] == 0x8611
        assert n * 0.05 == pytest.approx(robot.model.following_error_limit_deg[3], abs=0.11)

    @pytest.mark.parametrize("axis", [-1, 6, 1.0, True])
    def test_bad_axis_names_the_axes_one_based(self, robot: Robot, axis: object) -> None:
        bus = SimulatedBus(robot)
        for inject in (bus.inject_drive_fault, bus.inject_following_error,
                       bus.clear_drive_fault):
            with pytest.raises(ValueError, match=r"A1\.\.A6"):
                inject(axis)  # type: ignore[arg-type]


def test_thousands_of_exchanges_keep_the_drives_enabled(cell: Master, robot: Robot) -> None:
    """A long run of cyclic exchanges on moving targets: no fault, no lost state.
    (Its cost per call is measured by bench/fieldbus.py, not here.)"""
    cell.enable()
    out = cell.out
    bus = cell.bus
    k = robot.counts_per_deg
    base = list(out.target_position)
    for j in range(5000):
        out.target_position[:] = [base[i] + round(k[i] * 0.02 * j) for i in range(6)]
        bus.exchange(out, 0.001)
    assert cell.states() == OE
