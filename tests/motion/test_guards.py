"""Guards: pure verdicts on constructed status snapshots (the HMI enables its
buttons and writes the disabled tooltip from the same functions)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from er50hmi.motion import guards
from er50hmi.motion.commands import CartesianAxis, OperatingMode
from er50hmi.motion.status import GroupState, Status

READY = Status(powered=True, group_state=GroupState.STANDBY, mode=OperatingMode.MANUAL)
AUTO = replace(READY, mode=OperatingMode.AUTOMATIC)
MOVING = replace(AUTO, group_state=GroupState.MOVING, active_command="MoveL")
JOGGING = replace(READY, group_state=GroupState.MOVING, active_command="JogJoint")
UNPOWERED = Status(powered=False, group_state=GroupState.DISABLED)
ERROR = replace(READY, group_state=GroupState.ERROR_STOP, error="drive fault A3")
ESTOP = replace(READY, estop_latched=True, group_state=GroupState.ERROR_STOP)
LOST = replace(READY, controller_lost=True)
STOPPING = replace(READY, group_state=GroupState.STOPPING, stop_held=True)


def refused(verdict: guards.Verdict, *words: str) -> None:
    assert not verdict, verdict
    assert verdict.ok is False and verdict.reason
    for w in words:
        assert w.lower() in verdict.reason.lower(), (w, verdict.reason)


def test_verdict_is_truthy_only_when_ok() -> None:
    assert guards.OK and guards.OK.reason == ""
    assert not guards.Verdict(False, "no")


# ---- jog ----------------------------------------------------------------------------
def test_can_jog_in_manual_standstill_powered() -> None:
    for axis in range(1, 7):
        assert guards.can_jog(READY, axis)
    for ax in CartesianAxis:
        assert guards.can_jog_cartesian(READY, ax)


def test_can_jog_refused_in_automatic_mentions_manual() -> None:
    refused(guards.can_jog(AUTO, 1), "MANUAL")
    refused(guards.can_jog_cartesian(AUTO, CartesianAxis.X), "MANUAL")


def test_can_jog_refused_while_moving() -> None:
    moving_manual = replace(READY, group_state=GroupState.MOVING, active_command="MoveJ")
    refused(guards.can_jog(moving_manual, 2), "standstill", "GroupMoving")
    refused(guards.can_jog_cartesian(moving_manual, CartesianAxis.Z), "standstill")
    refused(guards.can_jog(JOGGING, 2), "standstill")


def test_can_jog_refused_unpowered_mentions_power() -> None:
    refused(guards.can_jog(replace(UNPOWERED, mode=OperatingMode.MANUAL), 1), "power")
    refused(guards.can_jog_cartesian(UNPOWERED, CartesianAxis.A), "power")


@pytest.mark.parametrize("axis", [0, 7, -1])
def test_can_jog_refuses_axes_that_do_not_exist(axis: int) -> None:
    refused(guards.can_jog(READY, axis), f"no axis {axis}", "1 to 6")


def test_can_jog_refused_in_error_stop_estop_stop_and_lost() -> None:
    refused(guards.can_jog(ERROR, 1), "error stop", "drive fault A3", "reset")
    refused(guards.can_jog(ESTOP, 1), "emergency stop", "reset")
    refused(guards.can_jog(STOPPING, 1), "stop")
    refused(guards.can_jog(LOST, 1), "controller lost")


# ---- moves ---------------------------------------------------------------------------
def test_can_move_standstill_and_queued_behind_motion() -> None:
    assert guards.can_move(AUTO)
    assert guards.can_move(MOVING)


def test_can_move_refused_during_a_jog_and_in_homing() -> None:
    refused(guards.can_move(JOGGING), "jog")
    refused(guards.can_move(replace(AUTO, group_state=GroupState.HOMING)), "GroupHoming")


def test_can_move_refused_unpowered_error_estop_stop() -> None:
    refused(guards.can_move(UNPOWERED), "power")
    refused(guards.can_move(ERROR), "error stop")
    refused(guards.can_move(ESTOP), "emergency stop")
    refused(guards.can_move(STOPPING), "release the stop")
    refused(guards.can_move(LOST), "controller lost")


def test_can_home_only_at_standstill() -> None:
    assert guards.can_home(AUTO)
    refused(guards.can_home(MOVING), "standstill")
    refused(guards.can_home(UNPOWERED), "power")


# ---- power, reset, mode ----------------------------------------------------------------
def test_can_power() -> None:
    assert guards.can_power(UNPOWERED, True)
    assert guards.can_power(READY, False)
    refused(guards.can_power(ESTOP, True), "emergency stop", "reset")
    refused(guards.can_power(ERROR, True), "error stop", "reset")
    refused(guards.can_power(MOVING, False), "moving")
    refused(guards.can_power(LOST, True), "controller lost")
    # Power off is allowed in an error stop or with the E-stop latched.
    assert guards.can_power(ESTOP, False)
    assert guards.can_power(ERROR, False)


def test_can_reset_only_with_something_to_reset() -> None:
    refused(guards.can_reset(READY), "nothing to reset")
    assert guards.can_reset(ERROR)
    assert guards.can_reset(ESTOP)
    assert guards.can_reset(replace(UNPOWERED, drive_errors=(0, 0, 0x5400, 0, 0, 0)))
    refused(guards.can_reset(replace(LOST, group_state=GroupState.ERROR_STOP)),
            "controller lost")


def test_can_set_mode() -> None:
    assert guards.can_set_mode(READY, OperatingMode.AUTOMATIC)
    assert guards.can_set_mode(AUTO, OperatingMode.MANUAL)
    refused(guards.can_set_mode(READY, OperatingMode.MANUAL), "already in MANUAL")
    refused(guards.can_set_mode(MOVING, OperatingMode.MANUAL), "standstill")
    refused(guards.can_set_mode(replace(AUTO, queued=1), OperatingMode.MANUAL), "standstill")
    refused(guards.can_set_mode(LOST, OperatingMode.AUTOMATIC), "controller lost")


# ---- stop, pause, resume, E-stop --------------------------------------------------------
def test_can_stop() -> None:
    assert guards.can_stop(MOVING)
    assert guards.can_stop(READY)
    refused(guards.can_stop(UNPOWERED), "not powered")
    refused(guards.can_stop(ERROR), "error stop")


def test_can_pause_and_resume() -> None:
    assert guards.can_pause(MOVING)
    refused(guards.can_pause(AUTO), "nothing is moving")
    paused = replace(MOVING, paused=True)
    refused(guards.can_pause(paused), "already paused")
    assert guards.can_resume(paused)
    refused(guards.can_resume(MOVING), "nothing is paused")
    refused(guards.can_resume(replace(paused, estop_latched=True)), "emergency stop")


def test_estop_is_always_allowed() -> None:
    for s in (READY, AUTO, MOVING, UNPOWERED, ERROR, ESTOP, LOST, STOPPING):
        assert guards.can_estop(s)


def test_guards_are_pure() -> None:
    before = replace(READY)
    for fn in (lambda s: guards.can_jog(s, 1), guards.can_move, guards.can_home,
               guards.can_reset, guards.can_stop, guards.can_pause, guards.can_resume):
        assert fn(READY) == fn(READY)
    assert before == READY


# ---- power: only what makes sense now (issue 7) -------------------------------------------
OFF = replace(UNPOWERED, drive_states=("switch on disabled",) * 6)


def test_power_on_while_already_on_is_refused() -> None:
    """A second Power on would re-seat the setpoint on the lagging actual position
    of a moving robot (the joint-speed monitor tripped on it)."""
    refused(guards.can_power(READY, True), "already on")
    refused(guards.can_power(MOVING, True), "already on")
    assert guards.can_power(OFF, True)
    # One drive dropped out (not all enabled): switching on again is the remedy.
    assert guards.can_power(replace(READY, powered=False), True)


def test_power_off_while_already_off_is_refused() -> None:
    refused(guards.can_power(OFF, False), "already off")
    mixed = replace(OFF, drive_states=("switch on disabled",) * 5 + ("ready to switch on",))
    assert guards.can_power(mixed, False)  # a drive on its way up: off still means something
    faulted = replace(OFF, drive_states=("fault",) + ("switch on disabled",) * 5)
    assert guards.can_power(faulted, False)
    # States not known yet: no evidence that the drives are off.
    assert guards.can_power(UNPOWERED, False)


def test_power_off_while_braking_is_refused() -> None:
    """Switching the drives off while the robot still brakes is a stop without a ramp."""
    stopping = replace(AUTO, group_state=GroupState.STOPPING, stop_held=True,
                       active_command="MoveJ")
    refused(guards.can_power(stopping, False), "braking", "stands still")
    ramp = replace(ESTOP, active_command="EStop")
    refused(guards.can_power(ramp, False), "braking")
    # Once it stands still (the stop held, the E-stop ramp over) power off is fine.
    assert guards.can_power(replace(stopping, active_command=""), False)
    assert guards.can_power(ESTOP, False)


# ---- tools, frames, stop, recording, compensation ------------------------------------------
TOOLED = replace(AUTO, tools=("flange", "gripper"), frames=("base", "tool", "table"))


def test_can_select_tool_only_known_ones_at_standstill() -> None:
    assert guards.can_select_tool(TOOLED, "gripper")
    refused(guards.can_select_tool(TOOLED, "torch"), "no tool 'torch'", "flange, gripper")
    busy = replace(TOOLED, group_state=GroupState.MOVING, active_command="MoveJ")
    refused(guards.can_select_tool(busy, "gripper"), "standstill")
    refused(guards.can_select_tool(replace(TOOLED, queued=1), "gripper"), "no motion queued")
    # Braking after an error stop: the TCP still moves.
    refused(guards.can_select_tool(replace(ERROR, active_command="EStop", tools=TOOLED.tools),
                                   "gripper"), "standstill")


def test_can_select_frame_known_ones_and_never_during_a_jog() -> None:
    assert guards.can_select_frame(TOOLED, "table")
    assert guards.can_select_frame(replace(TOOLED, group_state=GroupState.MOVING,
                                           active_command="MoveL"), "base")
    refused(guards.can_select_frame(TOOLED, "desk"), "no frame 'desk'", "base, tool, table")
    refused(guards.can_select_frame(replace(JOGGING, frames=TOOLED.frames), "table"),
            "during a jog")


def test_can_define_frame_replaces_the_active_tool_only_at_standstill() -> None:
    assert guards.can_define_frame(TOOLED, "flange", "tool")
    assert guards.can_define_frame(MOVING, "gripper", "tool")
    assert guards.can_define_frame(MOVING, "flange", "user")
    refused(guards.can_define_frame(MOVING, "flange", "tool"), "active tool", "moving")


def test_can_release_stop_only_a_held_one() -> None:
    assert guards.can_release_stop(STOPPING)
    refused(guards.can_release_stop(READY), "no stop is held")


def test_can_start_and_stop_recording() -> None:
    rec = replace(READY, recording="/tmp/a.csv")
    assert guards.can_start_recording(READY)
    refused(guards.can_start_recording(rec), "already recording to /tmp/a.csv")
    assert guards.can_stop_recording(rec)
    refused(guards.can_stop_recording(READY), "not recording")


def test_can_set_compensation_only_unpowered_and_to_the_other_value() -> None:
    enabled = replace(READY, drive_states=("operation enabled",) * 6)
    refused(guards.can_set_compensation(enabled, False), "switch the power off")
    assert guards.can_set_compensation(OFF, False)
    refused(guards.can_set_compensation(OFF, True), "already on")
    refused(guards.can_set_compensation(replace(OFF, compensation=False), False), "already off")


def test_every_guard_refuses_when_the_controller_is_lost() -> None:
    lost = replace(TOOLED, controller_lost=True, stop_held=True, recording="/tmp/a.csv",
                   drive_states=OFF.drive_states)
    for verdict in (guards.can_select_tool(lost, "gripper"), guards.can_select_frame(lost, "base"),
                    guards.can_define_frame(lost, "x", "user"), guards.can_release_stop(lost),
                    guards.can_start_recording(lost), guards.can_stop_recording(lost),
                    guards.can_set_compensation(lost, False), guards.can_power(lost, False)):
        refused(verdict, "controller lost")
