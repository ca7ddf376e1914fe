"""PLCopen motion state machines: the single axis and the axes group.

Owns the transition tables. Behaviour that depends on the state is looked up
here; an event that has no entry for a state is illegal and the caller
rejects the command with :func:`illegal_reason`; an illegal event inside the
worker (a bug) raises :class:`IllegalTransition`, which the worker reports and
answers with a braking error stop.
"""

from __future__ import annotations

from enum import Enum

from er50hmi.motion.status import AxisState, GroupState


class MotionEvent(Enum):
    POWER_ON = "power on"
    POWER_OFF = "power off"
    MOVE = "discrete motion"
    JOG = "continuous motion"
    HOME = "homing"
    DONE = "motion done"
    STOP = "stop"
    STOP_RELEASED = "stop released"
    ERROR = "error"
    RESET_POWERED = "reset (powered)"
    RESET_UNPOWERED = "reset (not powered)"


A, G, E = AxisState, GroupState, MotionEvent

AXIS_TABLE: dict[tuple[AxisState, MotionEvent], AxisState] = {
    (A.DISABLED, E.POWER_ON): A.STANDSTILL,
    (A.DISABLED, E.POWER_OFF): A.DISABLED,
    (A.DISABLED, E.ERROR): A.ERROR_STOP,
    (A.STANDSTILL, E.POWER_ON): A.STANDSTILL,
    (A.STANDSTILL, E.POWER_OFF): A.DISABLED,
    (A.STANDSTILL, E.MOVE): A.DISCRETE_MOTION,
    (A.STANDSTILL, E.JOG): A.CONTINUOUS_MOTION,
    (A.STANDSTILL, E.HOME): A.HOMING,
    (A.STANDSTILL, E.STOP): A.STOPPING,
    (A.STANDSTILL, E.DONE): A.STANDSTILL,
    (A.STANDSTILL, E.ERROR): A.ERROR_STOP,
    (A.DISCRETE_MOTION, E.MOVE): A.DISCRETE_MOTION,
    (A.DISCRETE_MOTION, E.JOG): A.CONTINUOUS_MOTION,
    (A.DISCRETE_MOTION, E.DONE): A.STANDSTILL,
    (A.DISCRETE_MOTION, E.STOP): A.STOPPING,
    (A.DISCRETE_MOTION, E.ERROR): A.ERROR_STOP,
    (A.CONTINUOUS_MOTION, E.JOG): A.CONTINUOUS_MOTION,
    (A.CONTINUOUS_MOTION, E.MOVE): A.DISCRETE_MOTION,
    (A.CONTINUOUS_MOTION, E.DONE): A.STANDSTILL,
    (A.CONTINUOUS_MOTION, E.STOP): A.STOPPING,
    (A.CONTINUOUS_MOTION, E.ERROR): A.ERROR_STOP,
    (A.HOMING, E.DONE): A.STANDSTILL,
    (A.HOMING, E.STOP): A.STOPPING,
    (A.HOMING, E.ERROR): A.ERROR_STOP,
    (A.STOPPING, E.DONE): A.STOPPING,
    (A.STOPPING, E.STOP): A.STOPPING,
    (A.STOPPING, E.STOP_RELEASED): A.STANDSTILL,
    (A.STOPPING, E.ERROR): A.ERROR_STOP,
    (A.ERROR_STOP, E.ERROR): A.ERROR_STOP,
    (A.ERROR_STOP, E.POWER_OFF): A.ERROR_STOP,
    (A.ERROR_STOP, E.RESET_POWERED): A.STANDSTILL,
    (A.ERROR_STOP, E.RESET_UNPOWERED): A.DISABLED,
}

GROUP_TABLE: dict[tuple[GroupState, MotionEvent], GroupState] = {
    (G.DISABLED, E.POWER_ON): G.STANDBY,
    (G.DISABLED, E.POWER_OFF): G.DISABLED,
    (G.DISABLED, E.ERROR): G.ERROR_STOP,
    (G.STANDBY, E.POWER_ON): G.STANDBY,
    (G.STANDBY, E.POWER_OFF): G.DISABLED,
    (G.STANDBY, E.MOVE): G.MOVING,
    (G.STANDBY, E.JOG): G.MOVING,
    (G.STANDBY, E.HOME): G.HOMING,
    (G.STANDBY, E.STOP): G.STOPPING,
    (G.STANDBY, E.DONE): G.STANDBY,
    (G.STANDBY, E.ERROR): G.ERROR_STOP,
    (G.MOVING, E.MOVE): G.MOVING,
    (G.MOVING, E.DONE): G.STANDBY,
    (G.MOVING, E.STOP): G.STOPPING,
    (G.MOVING, E.ERROR): G.ERROR_STOP,
    (G.HOMING, E.DONE): G.STANDBY,
    (G.HOMING, E.STOP): G.STOPPING,
    (G.HOMING, E.ERROR): G.ERROR_STOP,
    (G.STOPPING, E.DONE): G.STOPPING,
    (G.STOPPING, E.STOP): G.STOPPING,
    (G.STOPPING, E.STOP_RELEASED): G.STANDBY,
    (G.STOPPING, E.ERROR): G.ERROR_STOP,
    (G.ERROR_STOP, E.ERROR): G.ERROR_STOP,
    (G.ERROR_STOP, E.POWER_OFF): G.ERROR_STOP,
    (G.ERROR_STOP, E.RESET_POWERED): G.STANDBY,
    (G.ERROR_STOP, E.RESET_UNPOWERED): G.DISABLED,
}


def axis_next(state: AxisState, event: MotionEvent) -> AxisState | None:
    return AXIS_TABLE.get((state, event))


def group_next(state: GroupState, event: MotionEvent) -> GroupState | None:
    return GROUP_TABLE.get((state, event))


class IllegalTransition(Exception):
    """An event with no entry in a table: the controller's state and its motion disagree."""


def illegal_reason(state: GroupState, event: MotionEvent) -> str:
    hint = {
        G.DISABLED: "switch the power on first",
        G.MOVING: "wait until the robot stands still, or stop it",
        G.HOMING: "wait until homing is done, or stop it",
        G.STOPPING: "release the stop first",
        G.ERROR_STOP: "reset the error first",
        G.STANDBY: "",
    }[state]
    text = f"{event.value} is not allowed in {state.value}"
    return f"{text}: {hint}" if hint else text
