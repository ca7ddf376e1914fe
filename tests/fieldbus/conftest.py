"""Shared fixtures for the fieldbus tests: the ER50, drives put into a given
power state, and a small master loop that runs the simulated cell."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import pytest

from er50hmi.fieldbus.bus import BusInputs, BusOutputs
from er50hmi.fieldbus.cia402 import (
    CW_DISABLE_VOLTAGE,
    CW_ENABLE_OPERATION,
    CW_QUICK_STOP,
    CW_SHUTDOWN,
    CW_SWITCH_ON,
    Cia402Master,
    DriveState,
    Wish,
    state_of,
)
from er50hmi.fieldbus.simcell import SimulatedBus, drive_params
from er50hmi.fieldbus.simdrive import SimDrive, SimDriveParams
from er50hmi.kinematics import Robot, load_robot

S = DriveState
DT = 0.001


@pytest.fixture(scope="session")
def robot() -> Robot:
    return load_robot()


@pytest.fixture
def a1_params(robot: Robot) -> SimDriveParams:
    return drive_params(robot, 0)


def hold(drive: SimDrive, controlword: int, cycles: int = 1, dt: float = DT) -> None:
    """Step a drive with a fixed controlword and target = its actual position."""
    for _ in range(cycles):
        drive.step(controlword, 8, drive.position_actual, dt)


def drive_in(params: SimDriveParams, state: DriveState, position_deg: float = 10.0) -> SimDrive:
    """A fresh drive walked into ``state`` by ordinary commands (last word has bit 7 low)."""
    if state is S.NOT_READY_TO_SWITCH_ON:
        params = SimDriveParams(**{**params.__dict__, "init_cycles": 1000})
        d = SimDrive(params, position_deg)
        hold(d, CW_DISABLE_VOLTAGE)
        assert d.state is state
        return d
    d = SimDrive(params, position_deg)
    hold(d, CW_DISABLE_VOLTAGE)
    ladder = [(S.SWITCH_ON_DISABLED, CW_SHUTDOWN), (S.READY_TO_SWITCH_ON, CW_SWITCH_ON),
              (S.SWITCHED_ON, CW_ENABLE_OPERATION)]
    for reached, word in ladder:
        if d.state is state:
            return d
        assert d.state is reached
        hold(d, word)
    if state is S.OPERATION_ENABLED:
        assert d.state is state
        return d
    if state is S.QUICK_STOP_ACTIVE:
        hold(d, CW_QUICK_STOP)
    else:
        d.inject_fault(0x5400)
        hold(d, CW_ENABLE_OPERATION)
        if state is S.FAULT:
            hold(d, CW_DISABLE_VOLTAGE)
    assert d.state is state
    return d


@pytest.fixture
def make_drive(a1_params: SimDriveParams) -> Callable[..., SimDrive]:
    def make(state: DriveState, position_deg: float = 10.0) -> SimDrive:
        return drive_in(a1_params, state, position_deg)
    return make


class Master:
    """A minimal stand-in for the motion worker: six CiA 402 masters and targets."""

    def __init__(self, bus: SimulatedBus) -> None:
        self.bus = bus
        self.out = BusOutputs()
        self.masters = [Cia402Master() for _ in range(6)]
        self.inputs: BusInputs = bus.open()
        self.out.target_position[:] = self.inputs.position_actual

    def states(self) -> list[DriveState | None]:
        return [state_of(sw) for sw in self.inputs.statusword]

    def cycle(self, wish: Wish | Sequence[Wish], targets: Sequence[int] | None = None,
              dt: float = DT) -> BusInputs:
        wishes = [wish] * 6 if isinstance(wish, Wish) else list(wish)
        for i in range(6):
            self.out.controlword[i] = self.masters[i].controlword(
                state_of(self.inputs.statusword[i]), wishes[i])
        if targets is None:
            # A well-behaved master holds the target where the axis is until it moves.
            if self.states() != [S.OPERATION_ENABLED] * 6:
                self.out.target_position[:] = self.inputs.position_actual
        else:
            self.out.target_position[:] = targets
        self.inputs = self.bus.exchange(self.out, dt)
        return self.inputs

    def enable(self, max_cycles: int = 10) -> int:
        for n in range(1, max_cycles + 1):
            self.cycle(Wish.ENABLED)
            if self.states() == [S.OPERATION_ENABLED] * 6:
                return n
        raise AssertionError(f"drives not enabled after {max_cycles} cycles: {self.states()}")

    def move_axes(self, axes_deg: Sequence[float], seconds: float = 1.0,
                  settle_s: float = 0.3, dt: float = DT) -> None:
        """Ramp every axis linearly from where it is to ``axes_deg``, then settle."""
        robot = self.bus.robot
        start = list(robot.axes_from_counts(self.out.target_position))
        n = round(seconds / dt)
        for j in range(1, n + 1):
            f = j / n
            m = [start[i] + (axes_deg[i] - start[i]) * f for i in range(6)]
            self.cycle(Wish.ENABLED, robot.counts_from_axes(m), dt)
        for _ in range(round(settle_s / dt)):
            self.cycle(Wish.ENABLED, self.out.target_position, dt)


@pytest.fixture
def cell(robot: Robot) -> Master:
    return Master(SimulatedBus(robot))
