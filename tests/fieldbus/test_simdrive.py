"""The simulated drive's servo, encoder and monitors (ER50 axis 1 parameters)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import pytest

from er50hmi.fieldbus import cia402
from er50hmi.fieldbus.cia402 import DriveState
from er50hmi.fieldbus.simcell import drive_params
from er50hmi.fieldbus.simdrive import SimDrive, SimDriveParams
from er50hmi.kinematics import Robot

S = DriveState
DTS = [0.001, 0.002, 0.004, 0.008]
SPEED = 50.0  # deg/s, well inside axis 1's rating


def ramp(d: SimDrive, start_deg: float, speed: float, seconds: float, dt: float) -> list[float]:
    """Command a constant-speed ramp; return the lag (demand - actual) each cycle."""
    k = d.params.counts_per_deg
    lags = []
    for n in range(1, round(seconds / dt) + 1):
        d.step(0x0F, 8, round((start_deg + speed * n * dt) * k), dt)
        lags.append(d.following_error_deg)
    return lags


@pytest.mark.parametrize("dt", DTS)
def test_follows_a_ramp_with_the_servo_lag(dt: float, make_drive: Callable[..., SimDrive]
                                           ) -> None:
    d = make_drive(S.OPERATION_ENABLED, 10.0)
    p = d.params
    lags = ramp(d, 10.0, SPEED, 1.0, dt)
    expected = (1.0 - p.velocity_feedforward) * SPEED / p.position_gain_per_s
    assert 0.0 < expected < 0.05  # a small lag: about 0.02 deg at 50 deg/s
    settled = lags[round(0.2 / dt):]
    assert max(abs(lag - expected) for lag in settled) < 1e-4
    assert max(abs(lag) for lag in lags) < 1.05 * expected
    assert d.velocity_deg_s == pytest.approx(SPEED, rel=1e-3)
    assert d.statusword & cia402.SW_CSP_FOLLOWING
    assert not d.statusword & cia402.SW_TARGET_REACHED  # still moving


@pytest.mark.parametrize("dt", DTS)
def test_step_settles_to_one_count_without_overshoot(dt: float,
                                                     make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.OPERATION_ENABLED, 10.0)
    k = d.params.counts_per_deg
    target = round(10.5 * k)
    positions = []
    for _ in range(round(0.3 / dt)):
        d.step(0x0F, 8, target, dt)
        positions.append(d.position_deg)
    assert all(b >= a for a, b in itertools.pairwise(positions))
    assert positions[-1] <= target / k
    assert abs(d.position_actual - target) <= 1
    assert d.statusword & cia402.SW_TARGET_REACHED


def test_exact_discretisation_is_stable_even_for_long_cycles(
        make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.OPERATION_ENABLED, 10.0)
    target = round(10.2 * d.params.counts_per_deg)
    for _ in range(40):
        d.step(0x0F, 8, target, 0.02)  # kp * dt = 2.4: forward Euler would ring
        assert d.position_deg <= target / d.params.counts_per_deg + 1e-12
    assert abs(d.position_actual - target) <= 1


def test_position_actual_is_the_rounded_encoder_count(make_drive: Callable[..., SimDrive]
                                                      ) -> None:
    d = make_drive(S.OPERATION_ENABLED, 10.0)
    k = d.params.counts_per_deg
    start = d.position_actual
    for n in range(1, 200):
        d.step(0x0F, 8, start + n, 0.001)  # one count per cycle
        assert d.position_actual == round(d.position_deg * k)
    for _ in range(200):
        d.step(0x0F, 8, start + 199, 0.001)
    assert d.position_actual == start + 199


def test_one_count_is_the_resolution(make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.SWITCH_ON_DISABLED, 0.0)
    k = d.params.counts_per_deg
    lsb = 1.0 / k
    seen = set()
    for i in range(-3, 4):
        d.position_deg = i * lsb + 0.3 * lsb
        d.step(0x00, 8, 0, 0.001)
        seen.add(d.position_actual)
        assert d.position_actual == i
    assert len(seen) == 7


def test_absolute_encoder_reads_from_power_up(a1_params: SimDriveParams) -> None:
    d = SimDrive(a1_params, 123.456)
    assert d.state is S.NOT_READY_TO_SWITCH_ON
    assert d.position_actual == round(123.456 * a1_params.counts_per_deg)


def test_speed_is_limited_to_the_motor_and_flagged(make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.OPERATION_ENABLED, 10.0)
    p = d.params
    target = round(11.5 * p.counts_per_deg)  # a 1.5 deg jump in one cycle
    d.step(0x0F, 8, target, 0.001)
    assert d.velocity_deg_s == pytest.approx(p.max_speed_deg_s)
    assert d.statusword & cia402.SW_INTERNAL_LIMIT
    assert d.state is S.OPERATION_ENABLED  # 1.25 deg behind, inside the 2 deg window
    for _ in range(300):
        d.step(0x0F, 8, target, 0.001)
    assert not d.statusword & cia402.SW_INTERNAL_LIMIT
    assert abs(d.position_actual - target) <= 1


def test_following_error_trips_with_0x8611(make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.OPERATION_ENABLED, 10.0)
    k = d.params.counts_per_deg
    d.step(0x0F, 8, round(13.0 * k), 0.001)  # 3 deg ahead: beyond the 2 deg window
    assert d.state is S.FAULT_REACTION_ACTIVE
    assert cia402.state_of(d.statusword) is S.FAULT_REACTION_ACTIVE
    assert d.error_code == cia402.ERR_FOLLOWING_ERROR
    assert d.statusword & cia402.SW_FOLLOWING_ERROR
    stopped_at = d.position_deg
    d.step(0x0F, 8, round(13.0 * k), 0.001)
    assert d.state is S.FAULT
    assert d.error_code == 0x8611
    assert d.statusword & cia402.SW_FOLLOWING_ERROR
    assert d.position_deg == stopped_at  # brake on
    d.step(0x00, 8, 0, 0.001)
    d.step(0x80, 8, 0, 0.001)
    assert d.state is S.SWITCH_ON_DISABLED
    assert d.error_code == 0
    assert not d.statusword & cia402.SW_FOLLOWING_ERROR


def test_following_error_window_is_per_axis_in_axis_degrees(robot: Robot) -> None:
    assert [drive_params(robot, i).following_error_limit_deg for i in range(6)] == list(
        robot.model.following_error_limit_deg)


@pytest.mark.parametrize("state", [S.SWITCH_ON_DISABLED, S.READY_TO_SWITCH_ON, S.SWITCHED_ON,
                                   S.FAULT])
def test_brake_holds_and_target_is_ignored_unless_enabled(
        state: DriveState, make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(state, 10.0)
    before = d.position_actual
    words = {S.SWITCH_ON_DISABLED: 0x00, S.READY_TO_SWITCH_ON: 0x06, S.SWITCHED_ON: 0x07,
             S.FAULT: 0x00}
    for _ in range(100):
        d.step(words[state], 8, before + 10_000_000, 0.001)
    assert d.state is state
    assert d.position_actual == before
    assert not d.statusword & cia402.SW_CSP_FOLLOWING


def test_enabling_starts_from_the_actual_position(make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.SWITCHED_ON, 10.0)
    d.position_deg = 10.7  # moved while disabled (for example by hand with brake released)
    d.step(0x07, 8, 0, 0.001)
    actual = d.position_actual
    d.step(0x0F, 8, actual, 0.001)  # target = actual in the enabling cycle
    assert d.state is S.OPERATION_ENABLED
    assert abs(d.position_actual - actual) <= 1
    assert abs(d.velocity_deg_s) < 1e-3


def test_quick_stop_ramps_down_and_holds(make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.OPERATION_ENABLED, 10.0)
    p = d.params
    ramp(d, 10.0, SPEED, 0.5, 0.001)
    start = d.position_deg
    v0 = d.velocity_deg_s
    d.step(0x02, 8, 0, 0.001)
    assert d.state is S.QUICK_STOP_ACTIVE
    assert not d.statusword & cia402.SW_QUICK_STOP
    cycles = 1
    while d.velocity_deg_s != 0.0:
        assert not d.statusword & cia402.SW_TARGET_REACHED
        d.step(0x02, 8, 0, 0.001)  # target ignored
        cycles += 1
    assert cycles == pytest.approx(v0 / p.quick_stop_decel_deg_s2 / 0.001, abs=1.5)
    assert d.position_deg - start == pytest.approx(v0**2 / (2 * p.quick_stop_decel_deg_s2),
                                                   rel=0.02)
    assert d.statusword & cia402.SW_TARGET_REACHED
    stopped = d.position_actual
    for _ in range(50):
        d.step(0x02, 8, 0, 0.001)
    assert d.state is S.QUICK_STOP_ACTIVE
    assert d.position_actual == stopped


def test_other_modes_are_shown_but_refused(make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.OPERATION_ENABLED, 10.0)
    start = d.position_actual
    for n in range(50):
        d.step(0x0F, 9, start + 1000 * n, 0.001)  # mode 9: cyclic synchronous velocity
    assert d.mode_display == 9
    assert d.position_actual == start
    assert d.error_code == cia402.ERR_MODE_NOT_SUPPORTED
    assert d.statusword & cia402.SW_WARNING
    assert not d.statusword & cia402.SW_CSP_FOLLOWING
    assert d.state is S.OPERATION_ENABLED
    d.step(0x0F, 8, start, 0.001)
    assert d.mode_display == 8
    assert d.error_code == 0
    assert not d.statusword & cia402.SW_WARNING


def test_watchdog_faults_after_missed_frames(make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.OPERATION_ENABLED, 10.0)
    for _ in range(d.params.watchdog_cycles - 1):
        d.miss_frame(0.001)
        assert d.state is S.OPERATION_ENABLED
    d.miss_frame(0.001)
    assert d.state is S.FAULT_REACTION_ACTIVE
    assert d.error_code == cia402.ERR_COMM_WATCHDOG
    d.miss_frame(0.001)
    assert d.state is S.FAULT
    d.step(0x00, 8, d.position_actual, 0.001)
    assert d.missed_frames == 0
    d.step(0x80, 8, d.position_actual, 0.001)
    assert d.state is S.SWITCH_ON_DISABLED


def test_drag_overpowers_the_drive_until_it_trips(make_drive: Callable[..., SimDrive]) -> None:
    d = make_drive(S.OPERATION_ENABLED, 10.0)
    d.drag(-40.0)
    hold_at = d.position_actual
    cycles = 0
    while d.state is S.OPERATION_ENABLED:
        d.step(0x0F, 8, hold_at, 0.001)
        cycles += 1
        assert cycles < 1000
    assert abs(cycles - d.params.following_error_limit_deg / 40.0 / 0.001) <= 1
    assert d.error_code == 0x8611
    # The load let go with the fault: after a reset the axis holds again.
    for word in (0x00, 0x80, 0x06, 0x07):
        d.step(word, 8, d.position_actual, 0.001)
    for _ in range(100):
        d.step(0x0F, 8, d.position_actual, 0.001)
    assert d.state is S.OPERATION_ENABLED


@pytest.mark.parametrize(("field", "value"), [
    ("counts_per_deg", 0.0), ("position_gain_per_s", -1.0), ("max_speed_deg_s", math.inf),
    ("velocity_feedforward", 1.5), ("watchdog_cycles", 0), ("init_cycles", 0)])
def test_bad_parameters_are_refused_by_name(field: str, value: float,
                                            a1_params: SimDriveParams) -> None:
    with pytest.raises(ValueError, match=field):
        SimDriveParams(**{**a1_params.__dict__, field: value})
