"""The simulated ER50 cell: six simulated drives and the robot they move.

Owns the plant: the six axis angles m (what each drive turns, axis side) live
in the drives, and the physical joint angles are q = joints_from_axes(m), the
wrist coupling applied here, in the mechanics, so that the controller's
software compensation is exercised end to end. Owns the cell's digital I/O
terminal (16 inputs the tests and the simulation set, 16 outputs the master
writes) and the fault injections (drive fault, following error by an
overpowering load, lost frames). Lost frames follow the rule of every bus
(:class:`~er50hmi.fieldbus.bus.LostFrameWatch`): isolated ones are tolerated,
a loss longer than the lost-frame window takes the link down. Implements
:class:`~er50hmi.fieldbus.bus.DriveBus` on simulated time: each
:meth:`SimulatedBus.exchange` advances the cell by the ``dt_s`` it is given, so
it runs in real time or as fast as the CPU allows.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from er50hmi.fieldbus.bus import (
    DEFAULT_LOST_FRAME_WINDOW_S,
    DIGITAL_CHANNELS,
    DIGITAL_MASK,
    BusInputs,
    BusOutputs,
    LostFrameWatch,
)
from er50hmi.fieldbus.cia402 import ERR_POWER_SECTION
from er50hmi.fieldbus.simdrive import SimDrive, SimDriveParams
from er50hmi.kinematics import Robot

N_AXES = 6
# ASSUMPTION (not published for the ER50): the motor speed limit, as a
# multiple of the rated joint speed of the robot file, and the quick-stop
# deceleration, as a multiple of the rated joint acceleration.
MOTOR_SPEED_FACTOR = 1.5
QUICK_STOP_DECEL_FACTOR = 2.0
# ASSUMPTION: the drives' communication watchdog, in cycles: 50 (100 ms at 2 ms, the
# usual EtherCAT sync-manager watchdog; 50 ms at 1 ms). It is longer than the master's
# lost-frame window, so the master names a loss first; the drives stop by
# themselves only when the master is gone altogether.
DEFAULT_WATCHDOG_CYCLES = 50
DEFAULT_DRAG_DEG_S = 30.0

# Who stops answering when frames are lost (the whole segment: every slave).
COMM_LOSS_TEXT = "A1..A6 and the I/O terminal (injected loss)"


def drive_params(robot: Robot, axis: int, *, watchdog_cycles: int = DEFAULT_WATCHDOG_CYCLES,
                 init_cycles: int = 1) -> SimDriveParams:
    """The simulated drive of ``axis`` (0-based) as the robot file describes it."""
    m = robot.model
    return SimDriveParams(
        counts_per_deg=robot.counts_per_deg[axis],
        position_gain_per_s=m.position_gain_per_s[axis],
        velocity_feedforward=m.velocity_feedforward[axis],
        following_error_limit_deg=m.following_error_limit_deg[axis],
        max_speed_deg_s=MOTOR_SPEED_FACTOR * m.max_speed_deg_s[axis],
        quick_stop_decel_deg_s2=QUICK_STOP_DECEL_FACTOR * m.max_accel_deg_s2[axis],
        watchdog_cycles=watchdog_cycles,
        init_cycles=init_cycles,
    )


class SimulatedBus:
    """Six simulated CSP drives on a perfect (or deliberately broken) bus.

    ``initial_joints_deg`` are the physical joint angles at power-up (default:
    the robot's home vector); the drives start at the axis angles that give
    them, ``robot.axes_from_joints(initial_joints_deg)``.
    """

    name = "simulated ER50 cell"
    n_axes = N_AXES

    def __init__(self, robot: Robot, initial_joints_deg: Sequence[float] | None = None, *,
                 watchdog_cycles: int = DEFAULT_WATCHDOG_CYCLES, init_cycles: int = 1,
                 lost_frame_window_s: float = DEFAULT_LOST_FRAME_WINDOW_S) -> None:
        joints = robot.model.home_deg if initial_joints_deg is None else initial_joints_deg
        if len(joints) != N_AXES:
            raise ValueError(f"initial_joints_deg must hold {N_AXES} joint angles, "
                             f"got {len(joints)}")
        for i, q in enumerate(joints):
            if not math.isfinite(float(q)):
                raise ValueError(f"initial_joints_deg: J{i + 1} = {q!r} is not a finite angle")
        self.robot = robot
        axes = [float(v) for v in robot.axes_from_joints(joints)]
        self.drives: tuple[SimDrive, ...] = tuple(
            SimDrive(drive_params(robot, i, watchdog_cycles=watchdog_cycles,
                                  init_cycles=init_cycles), axes[i])
            for i in range(N_AXES))
        self._inputs = BusInputs()
        self._frames = LostFrameWatch(lost_frame_window_s)
        # The I/O terminal: what its inputs read, and the outputs it last received.
        self._digital_in = 0
        self._digital_out = 0
        self._open = False
        self._lost_cycles_left: int | None = 0  # None: lost until cleared
        self.time_s = 0.0
        self.cycles = 0
        self._copy_feedback()

    # ---- DriveBus ---------------------------------------------------------------
    def open(self) -> BusInputs:
        self._open = True
        self._inputs.digital_in = self._digital_in  # the first feedback is a real reading
        return self._inputs

    def exchange(self, outputs: BusOutputs, dt_s: float) -> BusInputs:
        if not self._open:
            raise RuntimeError("SimulatedBus.exchange() called while the bus is not open")
        if not dt_s > 0.0:
            raise ValueError(f"dt_s must be > 0, got {dt_s!r}")
        inputs = self._inputs
        drives = self.drives
        lost = self._lost_cycles_left
        if lost == 0:
            cw = outputs.controlword
            mode = outputs.mode_of_operation
            target = outputs.target_position
            for i in range(N_AXES):
                drives[i].step(cw[i], mode[i], target[i], dt_s)
            self._digital_out = outputs.digital_out & DIGITAL_MASK
            self._copy_feedback()
            self._frames.good(inputs)
        else:
            for d in drives:
                d.miss_frame(dt_s)
            # The inputs keep the last good values, as a real master's do.
            self._frames.lost(inputs, dt_s, COMM_LOSS_TEXT)
            if lost is not None:
                self._lost_cycles_left = lost - 1
        self.time_s += dt_s
        self.cycles += 1
        return inputs

    def close(self) -> None:
        self._open = False

    def _copy_feedback(self) -> None:
        inputs = self._inputs
        sw = inputs.statusword
        pos = inputs.position_actual
        mode = inputs.mode_display
        err = inputs.error_code
        drives = self.drives
        for i in range(N_AXES):
            d = drives[i]
            sw[i] = d.statusword
            pos[i] = d.position_actual
            mode[i] = d.mode_display
            err[i] = d.error_code
        inputs.digital_in = self._digital_in

    # ---- the plant ------------------------------------------------------------------
    def plant_axes_deg(self) -> list[float]:
        """The axis angles m the drives have turned (axis side, before the coupling)."""
        return [d.position_deg for d in self.drives]

    def plant_joints_deg(self) -> list[float]:
        """The physical joint angles q = joints_from_axes(m): where the arm really is."""
        return [float(v) for v in self.robot.joints_from_axes(self.plant_axes_deg())]

    @property
    def inputs(self) -> BusInputs:
        """The feedback as the master last received it."""
        return self._inputs

    # ---- the digital I/O terminal ------------------------------------------------------
    @property
    def digital_outputs(self) -> int:
        """DO1..DO16 as the terminal last received them (bit n - 1 is DO n)."""
        return self._digital_out

    @property
    def digital_inputs(self) -> int:
        """DI1..DI16 as the terminal reads them now (the master sees them with the
        next complete frame)."""
        return self._digital_in

    def set_digital_input(self, channel: int, on: bool) -> None:
        """Drive input DI ``channel`` (1..16) on or off: a sensor, the E-stop chain,
        the enabling device, the mode key (whatever the cell maps to it)."""
        if (isinstance(channel, bool) or not isinstance(channel, int)
                or not 1 <= channel <= DIGITAL_CHANNELS):
            raise ValueError(f"digital input {channel!r} does not exist: the I/O terminal has "
                             f"DI1..DI{DIGITAL_CHANNELS}")
        if not isinstance(on, bool):
            raise ValueError(f"digital input DI{channel}: on must be True or False, got {on!r}")
        bit = 1 << (channel - 1)
        self._digital_in = (self._digital_in | bit) if on else (self._digital_in & ~bit)

    def set_digital_inputs(self, mask: int) -> None:
        """All sixteen inputs at once (bit n - 1 is DI n)."""
        if isinstance(mask, bool) or not isinstance(mask, int) or not 0 <= mask <= DIGITAL_MASK:
            raise ValueError(f"digital inputs: a {DIGITAL_CHANNELS}-bit mask is "
                             f"0..{DIGITAL_MASK:#x}, got {mask!r}")
        self._digital_in = mask

    # ---- fault injection ------------------------------------------------------------
    def _axis(self, axis: int) -> SimDrive:
        if isinstance(axis, bool) or not isinstance(axis, int) or not 0 <= axis < N_AXES:
            raise ValueError(f"axis index {axis!r} names no axis: the cell has A1..A{N_AXES} "
                             f"(indices 0..{N_AXES - 1})")
        return self.drives[axis]

    def inject_drive_fault(self, axis: int, code: int = ERR_POWER_SECTION,
                           persistent: bool = False) -> None:
        """Drive ``axis`` (0-based) detects fault ``code`` in the next cycle.

        A persistent fault refuses every reset until :meth:`clear_drive_fault`.
        """
        self._axis(axis).inject_fault(code, persistent)

    def clear_drive_fault(self, axis: int) -> None:
        """Remove the cause of a persistent injected fault (a reset is still needed)."""
        self._axis(axis).clear_fault_cause()

    def inject_following_error(self, axis: int, drag_deg_s: float = DEFAULT_DRAG_DEG_S) -> None:
        """An external load overpowers drive ``axis`` (0-based) and drags the axis at
        ``drag_deg_s`` (0: the axis is jammed and the error grows as the target
        moves on) until the drive faults: its following-error monitor trips
        with 0x8611 once the error leaves the axis's window."""
        self._axis(axis).drag(drag_deg_s)

    def inject_comm_loss(self, cycles: int | None = None) -> None:
        """Lose every frame for the next ``cycles`` exchanges (None: until cleared).

        The master keeps the last good inputs and counts ``missed_frames``; once
        the loss lasts longer than the lost-frame window it sees ``link_ok``
        False. The drives keep their last outputs and fault with 0x8130 after
        their watchdog.
        """
        if cycles is not None and (isinstance(cycles, bool) or not isinstance(cycles, int)
                                   or cycles < 1):
            raise ValueError(f"cycles must be a positive number of exchanges or None, "
                             f"got {cycles!r}")
        self._lost_cycles_left = cycles

    def clear_comm_loss(self) -> None:
        self._lost_cycles_left = 0

    @property
    def comm_lost(self) -> bool:
        return self._lost_cycles_left != 0
