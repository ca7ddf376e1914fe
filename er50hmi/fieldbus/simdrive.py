"""One simulated CiA 402 servo drive in cyclic synchronous position mode.

Owns a drive's power state machine (driven by :data:`cia402.TRANSITIONS`),
its servo model, its absolute encoder, its monitors (following error,
communication watchdog) and its fault latch. The plant quantity it moves is the
axis angle ``position_deg`` (axis side, after the gearbox, before the wrist
coupling); the bus it sits on applies the coupling.

Servo model (OPERATION_ENABLED, mode 8). Over one cycle the drive interpolates
its position demand r linearly from the previous target to the new one and
runs a position loop with velocity feed-forward,

    x' = ff * r' + kp * (r - x),

solved exactly over the cycle (so it is stable and accurate for any dt, 1-8 ms
and beyond), then limits the axis speed to the motor's. At a constant target
speed v the lag settles at (1 - ff) * v / kp; a step decays as exp(-kp t).

Everything in :meth:`SimDrive.step` is plain float/int arithmetic on
attributes: it runs once per axis per bus cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from er50hmi.fieldbus.bus import MODE_CSP
from er50hmi.fieldbus.cia402 import (
    ERR_COMM_WATCHDOG,
    ERR_FOLLOWING_ERROR,
    ERR_MODE_NOT_SUPPORTED,
    ERR_NONE,
    SW_CSP_FOLLOWING,
    SW_FOLLOWING_ERROR,
    SW_INTERNAL_LIMIT,
    SW_REMOTE,
    SW_TARGET_REACHED,
    SW_VOLTAGE_ENABLED,
    SW_WARNING,
    TRANSITIONS,
    Command,
    DriveState,
    Event,
    drive_command,
    state_bits,
)

_S = DriveState


@dataclass(frozen=True)
class SimDriveParams:
    """One drive's configuration; angles are axis side (after the gearbox)."""

    counts_per_deg: float
    position_gain_per_s: float
    velocity_feedforward: float
    following_error_limit_deg: float
    max_speed_deg_s: float
    quick_stop_decel_deg_s2: float
    # Bit 10 in OPERATION_ENABLED: target still and actual within this window.
    target_window_deg: float = 0.001
    # Consecutive cycles without a frame before the drive faults with 0x8130.
    watchdog_cycles: int = 3
    # Cycles spent in NOT_READY_TO_SWITCH_ON after power-up.
    init_cycles: int = 1

    def __post_init__(self) -> None:
        for name in ("counts_per_deg", "position_gain_per_s", "following_error_limit_deg",
                     "max_speed_deg_s", "quick_stop_decel_deg_s2", "target_window_deg"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"SimDriveParams.{name} must be a finite number > 0, "
                                 f"got {value!r}")
        if not 0.0 <= self.velocity_feedforward <= 1.0:
            raise ValueError("SimDriveParams.velocity_feedforward must be within 0..1, "
                             f"got {self.velocity_feedforward!r}")
        if self.watchdog_cycles < 1:
            raise ValueError(f"SimDriveParams.watchdog_cycles must be >= 1, "
                             f"got {self.watchdog_cycles!r}")
        if self.init_cycles < 1:
            raise ValueError(f"SimDriveParams.init_cycles must be >= 1, got {self.init_cycles!r}")


class SimDrive:
    """A CSP servo drive with an absolute encoder, on simulated time.

    Feedback of the last cycle is in ``statusword``, ``position_actual``
    (counts), ``mode_display`` and ``error_code``; it is valid from power-up
    (absolute encoder: no homing).
    """

    def __init__(self, params: SimDriveParams, position_deg: float = 0.0) -> None:
        if not math.isfinite(position_deg):
            raise ValueError(f"initial position must be finite, got {position_deg!r}")
        self.params = params
        self._k = params.counts_per_deg
        self._kp = params.position_gain_per_s
        self._lag_per_speed = (1.0 - params.velocity_feedforward) / params.position_gain_per_s
        self._vmax = params.max_speed_deg_s
        self._fe_limit = params.following_error_limit_deg
        self._window = params.target_window_deg
        self._qs_decel = params.quick_stop_decel_deg_s2
        self._dt = 0.0
        self._decay = 0.0

        self.state = _S.NOT_READY_TO_SWITCH_ON
        self.position_deg = float(position_deg)
        self.velocity_deg_s = 0.0
        # Position demand (deg) at the end of the last cycle: where the next
        # cycle's interpolation starts.
        self._demand_deg = self.position_deg
        self._init_left = params.init_cycles
        self._last_cw = 0
        self._steady_state: DriveState | None = None
        self._last_target = 0
        self._mode = MODE_CSP
        self._missed = 0
        self._pending_fault = ERR_NONE   # detected, applied at the next cycle start
        self._fault_cause = ERR_NONE     # persists until cleared: blocks the reset
        self._latched_error = ERR_NONE   # the code shown from fault until reset
        self._following_flag = False
        self._limited = False
        self._target_reached = False
        # An external load that overpowers the drive: None = no load.
        self._drag_deg_s: float | None = None

        # Behaviour that differs by state, looked up per cycle.
        self._motion = {
            _S.NOT_READY_TO_SWITCH_ON: self._hold,
            _S.SWITCH_ON_DISABLED: self._hold,
            _S.READY_TO_SWITCH_ON: self._hold,
            _S.SWITCHED_ON: self._hold,
            _S.OPERATION_ENABLED: self._servo,
            _S.QUICK_STOP_ACTIVE: self._quick_stop,
            _S.FAULT_REACTION_ACTIVE: self._hold,
            _S.FAULT: self._hold,
        }
        self.statusword = 0
        self.position_actual = round(self.position_deg * self._k)
        self.mode_display = self._mode
        self.error_code = ERR_NONE
        self._publish()

    # ---- fault injection and inspection -----------------------------------------
    def inject_fault(self, code: int, persistent: bool = False) -> None:
        """Make the drive detect fault ``code`` at its next cycle.

        A persistent fault keeps its cause until :meth:`clear_fault_cause`: the
        drive refuses fault resets (and faults again) until then.
        """
        if not 0 < code <= 0xFFFF:
            raise ValueError(f"drive error code must be within 0x0001..0xFFFF, got {code!r}")
        self._pending_fault = code
        if persistent:
            self._fault_cause = code

    def clear_fault_cause(self) -> None:
        self._fault_cause = ERR_NONE

    def drag(self, speed_deg_s: float | None) -> None:
        """Attach an external load that moves the axis at ``speed_deg_s`` whatever
        the drive does (0 = jammed); None detaches it. The load acts only while
        the brake is released (OPERATION_ENABLED) and lets go when the drive
        faults, which its following-error monitor makes it do."""
        if speed_deg_s is not None and not math.isfinite(speed_deg_s):
            raise ValueError(f"drag speed must be finite, got {speed_deg_s!r}")
        self._drag_deg_s = None if speed_deg_s is None else float(speed_deg_s)

    @property
    def following_error_deg(self) -> float:
        """Position demand minus actual position, axis degrees."""
        return self._demand_deg - self.position_deg

    @property
    def missed_frames(self) -> int:
        return self._missed

    # ---- the cycle ------------------------------------------------------------
    def step(self, controlword: int, mode: int, target_counts: int, dt_s: float) -> None:
        """One bus cycle with a frame: take the outputs, advance ``dt_s``, publish."""
        self._missed = 0
        self._cycle(controlword, mode, target_counts, dt_s)

    def miss_frame(self, dt_s: float) -> None:
        """One bus cycle without a frame: keep the last outputs, run the watchdog."""
        self._missed += 1
        if self._missed == self.params.watchdog_cycles:
            self._pending_fault = ERR_COMM_WATCHDOG
        self._cycle(self._last_cw, self._mode, self._last_target, dt_s)

    def _cycle(self, cw: int, mode: int, target: int, dt: float) -> None:
        state = self.state
        trigger: Command | Event | None
        if state is _S.NOT_READY_TO_SWITCH_ON:
            self._init_left -= 1
            trigger = Event.INIT_COMPLETE if self._init_left <= 0 else None
        elif state is _S.FAULT_REACTION_ACTIVE:
            trigger = Event.FAULT_REACTION_COMPLETE
        elif self._pending_fault or self._fault_cause:
            if state is _S.FAULT:
                trigger = None  # the first cause stays latched
            else:
                trigger = Event.FAULT_DETECTED
                self._latched_error = self._pending_fault or self._fault_cause
            self._pending_fault = ERR_NONE
        elif cw == self._last_cw and state is self._steady_state:
            # Same word, same state, and it changed nothing last cycle: the
            # lookup would give the same "no transition" again.
            trigger = None
        else:
            trigger = drive_command(cw, self._last_cw)
            self._steady_state = None
        self._last_cw = cw
        self._last_target = target
        self._mode = mode
        if trigger is not None:
            self._apply(trigger)
        self._motion[self.state](target, dt)
        self._publish()

    def _apply(self, trigger: Command | Event) -> None:
        transition = TRANSITIONS.get((self.state, trigger))
        if transition is None or transition.target is self.state:
            if isinstance(trigger, Command):
                self._steady_state = self.state
            if transition is None:
                return  # illegal in this state: the drive ignores it
        state = transition.target
        self.state = state
        if state is _S.OPERATION_ENABLED:
            # The drive starts from where it is; a well-behaved master sends
            # target = actual in the enabling cycle.
            self._demand_deg = self.position_deg
        elif state is _S.FAULT_REACTION_ACTIVE:
            # Fault reaction: torque off and brake on at once; an attached load
            # is taken to let go with it (a collision that has been stopped).
            self.velocity_deg_s = 0.0
            self._drag_deg_s = None
        elif state is _S.SWITCH_ON_DISABLED:
            self._latched_error = ERR_NONE
            self._following_flag = False

    # ---- motion by state ------------------------------------------------------
    def _hold(self, target: int, dt: float) -> None:
        # Brake engaged: the axis stays put and the target is ignored.
        self.velocity_deg_s = 0.0
        self._demand_deg = self.position_deg
        self._limited = False
        self._target_reached = False

    def _servo(self, target: int, dt: float) -> None:
        x = self.position_deg
        if self._mode != MODE_CSP:
            # Refuses to move in any other mode: holds where it is.
            self.velocity_deg_s = 0.0
            self._demand_deg = x
            self._limited = False
            self._target_reached = False
            return
        if dt != self._dt:
            self._dt = dt
            self._decay = math.exp(-self._kp * dt)
        r0 = self._demand_deg
        r1 = target / self._k
        v_target = (r1 - r0) / dt
        e_steady = self._lag_per_speed * v_target
        e1 = e_steady + (r0 - x - e_steady) * self._decay
        x1 = r1 - e1
        step_max = self._vmax * dt
        limited = False
        if x1 - x > step_max:
            x1 = x + step_max
            limited = True
        elif x - x1 > step_max:
            x1 = x - step_max
            limited = True
        drag = self._drag_deg_s
        if drag is not None:
            x1 = x + drag * dt
        self.velocity_deg_s = (x1 - x) / dt
        self.position_deg = x1
        self._demand_deg = r1
        self._limited = limited
        err = r1 - x1
        self._target_reached = v_target == 0.0 and -self._window <= err <= self._window
        if err > self._fe_limit or err < -self._fe_limit:
            self._following_flag = True
            self._latched_error = ERR_FOLLOWING_ERROR
            self._apply(Event.FAULT_DETECTED)

    def _quick_stop(self, target: int, dt: float) -> None:
        # Quick stop option code 6: ramp down at the quick-stop deceleration,
        # then hold in QUICK_STOP_ACTIVE; the target is ignored throughout.
        v0 = self.velocity_deg_s
        dv = self._qs_decel * dt
        if v0 > dv:
            v1 = v0 - dv
        elif v0 < -dv:
            v1 = v0 + dv
        else:
            v1 = 0.0
        self.position_deg += 0.5 * (v0 + v1) * dt
        self.velocity_deg_s = v1
        self._demand_deg = self.position_deg
        self._limited = False
        self._target_reached = v1 == 0.0

    # ---- feedback ---------------------------------------------------------------
    def _publish(self) -> None:
        state = self.state
        sw = state_bits(state)
        if state is not _S.NOT_READY_TO_SWITCH_ON:
            sw |= SW_VOLTAGE_ENABLED | SW_REMOTE
        if self._target_reached:
            sw |= SW_TARGET_REACHED
        if self._limited:
            sw |= SW_INTERNAL_LIMIT
        if self._following_flag:
            sw |= SW_FOLLOWING_ERROR
        error = self._latched_error
        if self._mode != MODE_CSP:
            sw |= SW_WARNING
            if error == ERR_NONE:
                error = ERR_MODE_NOT_SUPPORTED
        elif state is _S.OPERATION_ENABLED:
            sw |= SW_CSP_FOLLOWING
        self.statusword = sw
        self.position_actual = round(self.position_deg * self._k)
        self.mode_display = self._mode
        self.error_code = error
