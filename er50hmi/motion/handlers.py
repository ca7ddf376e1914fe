"""The worker's command handlers: one ``_on_<Command>`` method per command type.

Owns what each command does once it is well formed (``commands.validate``
passed) and dispatched by the worker: the guard that may refuse it, the
state it changes, and the reply. Mixed into :class:`~er50hmi.motion.worker.MotionWorker`,
whose cycle calls them through its dispatch table; the state they change is
the worker's (drives, frames, plans, watchdogs, PLCopen group, stops).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from er50hmi.fieldbus.cia402 import Wish
from er50hmi.motion import commands as c
from er50hmi.motion import guards, jogs
from er50hmi.motion.drives import (
    BUS_REINIT_TIMEOUT_S,
    POWER_TIMEOUT_S,
    RESET_TIMEOUT_S,
    PowerOp,
    ResetOp,
)
from er50hmi.motion.motions import EStopRamp, Motion
from er50hmi.motion.plcopen import MotionEvent
from er50hmi.motion.status import (
    ErrorKind,
    EventCode,
    GroupState,
    PauseReason,
    Reply,
    ReplyKind,
    Severity,
)


@dataclass(frozen=True)
class Waiter:
    """A command answered DONE once the robot stands still (Stop, Abort, Pause)."""

    id: int
    command: str


@dataclass(frozen=True)
class ShutdownOp:
    id: int
    deadline_s: float


class CommandHandlers:
    """Mixin of :class:`~er50hmi.motion.worker.MotionWorker` (its state, its helpers)."""

    def _on_Heartbeat(self, cmd: c.Heartbeat) -> None:
        if self.watch.heartbeat():
            self._event(Severity.INFO, EventCode.CLIENT_BACK, "client heartbeat is back")

    def _on_HoldToRun(self, cmd: c.HoldToRun) -> None:
        self.watch.renew_lease(self.t, float(cmd.duration_s))

    def _on_Power(self, cmd: c.Power) -> None:
        pending = self.power_op
        if pending is not None and (cmd.on or not pending.on):
            # The status cannot tell yet: the drives are still on their way.
            doing = "switching on" if pending.on else "switching off"
            return self._reject(cmd, f"the drives are {doing}: wait for "
                                     f"Power(on={pending.on}) to finish")
        if pending is not None and pending.on:
            # Off wins over an unfinished on (nothing can move before it finished).
            self._emit(Reply(pending.id, ReplyKind.FAILED, "cancelled by Power(on=False)",
                             "Power"))
            self.power_op = None
        else:
            v = guards.can_power(self._status_now(), cmd.on)
            if not v:
                return self._reject(cmd, v)
        self._reply(cmd, ReplyKind.ACCEPTED)
        if cmd.on:
            self.drives.wish = Wish.ENABLED
        else:
            self.drives.wish = Wish.DISABLED
            self._group_event(MotionEvent.POWER_OFF)
        self.power_op = PowerOp(cmd.id, cmd.on, self.t + POWER_TIMEOUT_S)

    def _on_Reset(self, cmd: c.Reset) -> None:
        v = guards.can_reset(self._status_now())
        if not v:
            return self._reject(cmd, v)
        self._reply(cmd, ReplyKind.ACCEPTED)
        reinit = self.drives.start_bus_reinit()
        if reinit:
            # The drives come back disabled, and stay so: power on is the operator's.
            self.drives.wish = Wish.DISABLED
            self._event(Severity.INFO, EventCode.BUS,
                        "reset: re-initialising the bus (the drives stay disabled)")
        self.reset_op = ResetOp(cmd.id, self.t + (BUS_REINIT_TIMEOUT_S if reinit
                                                  else RESET_TIMEOUT_S), bus_reinit=reinit)
        self.drives.fault_reset = True

    def _on_SetMode(self, cmd: c.SetMode) -> None:
        v = guards.can_set_mode(self._status_now(), cmd.mode)
        if not v:
            return self._reject(cmd, v)
        self.mode = cmd.mode
        self.watch.drop_lease()
        self._event(Severity.INFO, EventCode.MODE, f"operating mode {cmd.mode.value}")
        self._reply(cmd, ReplyKind.DONE)

    def _on_SetOverride(self, cmd: c.SetOverride) -> None:
        self.override = float(cmd.percent) / 100.0
        if self.motion is not None:
            self.motion.set_override(self.override)
        for m in self.plans.motions():
            m.set_override(self.override)
        self._reply(cmd, ReplyKind.DONE)

    def _on_SetSpeedMode(self, cmd: c.SetSpeedMode) -> None:
        self.speed_mode = cmd.mode
        self._reply(cmd, ReplyKind.DONE)

    def _on_DefineFrame(self, cmd: c.DefineFrame) -> None:
        v = guards.can_define_frame(self._status_now(), cmd.name, cmd.kind)
        if not v:
            return self._reject(cmd, v)
        replaces_tool = cmd.kind == "tool" and cmd.name == self.frames.tool_name
        why = self.frames.define(cmd.name, cmd.kind, cmd.pose)
        if why:
            return self._reject(cmd, why)
        if replaces_tool:
            self._tool_changed()
        self._reply(cmd, ReplyKind.DONE)

    def _on_DeleteFrame(self, cmd: c.DeleteFrame) -> None:
        v = guards.can_delete_frame(self._status_now(), cmd.name, cmd.kind)
        if not v:
            return self._reject(cmd, v)
        was_active = cmd.kind == "tool" and cmd.name == self.frames.tool_name
        why = self.frames.delete(cmd.name, cmd.kind)
        if why:
            return self._reject(cmd, why)
        if was_active:
            self._tool_changed()
        self._reply(cmd, ReplyKind.DONE)

    def _on_SelectFrame(self, cmd: c.SelectFrame) -> None:
        v = guards.can_select_frame(self._status_now(), cmd.name)
        if not v:
            return self._reject(cmd, v)
        why = self.frames.select_frame(cmd.name)
        if why:
            return self._reject(cmd, why)
        self._reply(cmd, ReplyKind.DONE)

    def _on_SelectTool(self, cmd: c.SelectTool) -> None:
        v = guards.can_select_tool(self._status_now(), cmd.name)
        if not v:
            return self._reject(cmd, v)
        why = self.frames.select_tool(cmd.name)
        if why:
            return self._reject(cmd, why)
        self._tool_changed()
        self._reply(cmd, ReplyKind.DONE)

    def _tool_changed(self) -> None:
        """The TCP changed meaning: rows so far keep their tool, the speed monitor
        starts afresh (the TCP 'moves' by the tool change, the robot does not)."""
        self.recorder.flush()
        self._commit_samples()
        self._prev_cmd_tcp = None
        self.safety.restart_speed_watch()

    def _jog_setup(self) -> jogs.JogSetup:
        return jogs.JogSetup(self.robot, self.cmd_q, self.dt, self.speed_mode,
                             self._manual_cap(), self.frames.tool)

    def _jog_refusal(self, verdict: guards.Verdict, direction: int) -> str:
        """Why a jog may not start ('' when it may): guard, direction, lease."""
        if not verdict:
            return verdict.reason
        return jogs.direction_refusal(direction) or self._needs_lease()

    def _on_JogJoint(self, cmd: c.JogJoint) -> None:
        v = guards.can_jog(self._status_now(), cmd.axis, cmd.direction)
        why = self._jog_refusal(v, cmd.direction)
        if why:
            return self._reject(cmd, why)
        self._start_continuous(cmd, jogs.joint_jog(self._jog_setup(), cmd),
                               jog_axis=cmd.axis - 1)

    def _on_JogCartesian(self, cmd: c.JogCartesian) -> None:
        why = self._jog_refusal(guards.can_jog_cartesian(self._status_now(), cmd.axis),
                                cmd.direction)
        if why:
            return self._reject(cmd, why)
        self._start_continuous(cmd, jogs.cartesian_jog(
            self._jog_setup(), cmd, self.frames.jog_rotation(), self.frames.jog_in_tool))

    def _on_JogJointStep(self, cmd: c.JogJointStep) -> None:
        step = float(cmd.step_deg)
        why = self._jog_refusal(guards.can_jog_step(self._status_now(), cmd.axis,
                                                    cmd.direction, step), cmd.direction)
        if why:
            return self._reject(cmd, why)
        self.plans.submit(jogs.joint_step(self._jog_setup(), cmd))

    def _on_JogCartesianStep(self, cmd: c.JogCartesianStep) -> None:
        step = float(cmd.step)
        why = self._jog_refusal(guards.can_jog_step(self._status_now(), cmd.axis,
                                                    cmd.direction, step), cmd.direction)
        if why:
            return self._reject(cmd, why)
        self.plans.submit(jogs.cartesian_step(self._jog_setup(), cmd,
                                              self.frames.jog_rotation(),
                                              self.frames.jog_in_tool))

    def _start_continuous(self, cmd: c.Command, motion: Motion, jog_axis: int | None = None
                          ) -> None:
        self._group_event(MotionEvent.JOG, jog_axis)
        self.motion = motion
        self.paused = False
        self._reply(cmd, ReplyKind.ACCEPTED)

    def _on_JogStop(self, cmd: c.JogStop) -> None:
        if self.motion is not None and self.motion.continuous:
            self.motion.release()
        self._reply(cmd, ReplyKind.DONE)

    def _queue_motion(self, cmd: c.Command) -> None:
        s = self._status_now()
        home = isinstance(cmd, c.Home)
        v = guards.can_home(s) if home else guards.can_move(s)
        if not v:
            return self._reject(cmd, v)
        lease = self._needs_lease()
        if lease:
            return self._reject(cmd, lease)
        self.plans.submit(cmd)

    _on_MoveJ = _queue_motion
    _on_MoveL = _queue_motion
    _on_MoveC = _queue_motion
    _on_Dwell = _queue_motion
    _on_WaitInput = _queue_motion
    _on_Home = _queue_motion

    def _on_Stop(self, cmd: c.Stop) -> None:
        v = guards.can_stop(self._status_now())
        if not v:
            return self._reject(cmd, v)
        self._reply(cmd, ReplyKind.ACCEPTED)
        self.stop_held = True
        self._group_event(MotionEvent.STOP)
        self._abort_all("aborted by MC_Stop", keep_active=True)
        self.stop_waiters.append(Waiter(cmd.id, cmd.type_name))

    def _on_ReleaseStop(self, cmd: c.ReleaseStop) -> None:
        v = guards.can_release_stop(self._status_now())
        if not v:
            return self._reject(cmd, v)
        self.stop_held = False
        self._reply(cmd, ReplyKind.DONE)

    def _on_Pause(self, cmd: c.Pause) -> None:
        v = guards.can_pause(self._status_now())
        if not v:
            return self._reject(cmd, v)
        self._reply(cmd, ReplyKind.ACCEPTED)
        self._pause(PauseReason.COMMAND)
        if self.motion is not None:
            self.motion.halt()
        self.pause_waiters.append(Waiter(cmd.id, cmd.type_name))

    def _on_Resume(self, cmd: c.Resume) -> None:
        v = guards.can_resume(self._status_now())
        if not v:
            return self._reject(cmd, v)
        lease = self._needs_lease()
        if lease:
            return self._reject(cmd, lease)
        self.paused = False
        if self.motion is not None:
            self.motion.resume()
        self._reply(cmd, ReplyKind.DONE)

    def _on_Abort(self, cmd: c.Abort) -> None:
        self._reply(cmd, ReplyKind.ACCEPTED)
        self._abort_all("aborted", keep_active=True)
        self.stop_waiters.append(Waiter(cmd.id, cmd.type_name))

    def _on_EmergencyStop(self, cmd: c.EmergencyStop) -> None:
        self._error_stop(ErrorKind.EMERGENCY_STOP, "emergency stop")
        self._reply(cmd, ReplyKind.DONE)

    def _on_StartRecording(self, cmd: c.StartRecording) -> None:
        v = guards.can_start_recording(self._status_now())
        if not v:
            return self._reject(cmd, v)
        err = self.recorder.start(os.fspath(cmd.path))
        if err:
            return self._reject(cmd, err)
        self._reply(cmd, ReplyKind.DONE)

    def _on_StopRecording(self, cmd: c.StopRecording) -> None:
        v = guards.can_stop_recording(self._status_now())
        if not v:
            return self._reject(cmd, v)
        path = self.recorder.stop()
        failed = self.recorder.take_error()
        if failed:
            return self._reply(cmd, ReplyKind.FAILED, failed)
        self._reply(cmd, ReplyKind.DONE, path)

    def _on_InjectFault(self, cmd: c.InjectFault) -> None:
        why = self.drives.inject(cmd.kind, cmd.axis)
        if why:
            return self._reject(cmd, why)
        self._reply(cmd, ReplyKind.DONE)

    def _on_SetOutput(self, cmd: c.SetOutput) -> None:
        v = guards.can_set_output(self._status_now(), cmd.program)
        if not v:
            return self._reject(cmd, v)
        self.drives.set_output(cmd.channel, cmd.on)
        if not cmd.program:
            self._event(Severity.INFO, EventCode.OUTPUT,
                        f"DO{cmd.channel} forced {'on' if cmd.on else 'off'} by the operator")
        self._reply(cmd, ReplyKind.DONE)

    def _on_SetInput(self, cmd: c.SetInput) -> None:
        why = self.drives.set_input(cmd.channel, cmd.on)
        if why:
            return self._reject(cmd, why)
        self._reply(cmd, ReplyKind.DONE)

    def _on_SetCompensation(self, cmd: c.SetCompensation) -> None:
        v = guards.can_set_compensation(self._status_now(), cmd.enabled)
        if not v:
            return self._reject(cmd, v)
        self.drives.compensation = cmd.enabled
        self.drives.read()
        self.cmd_q = self.drives.act_q
        self._reply(cmd, ReplyKind.DONE)

    def _on_ResetCycleStats(self, cmd: c.ResetCycleStats) -> None:
        self.stats.reset()
        self._reply(cmd, ReplyKind.DONE)

    def _on_Shutdown(self, cmd: c.Shutdown) -> None:
        """Brake whatever moves, disable the drives, then leave the cycle."""
        if self.motion is not None or self.group is GroupState.MOVING:
            self._finish_motion(failed="controller shut down", transition=False)
            self.brake = EStopRamp(self.robot, self.cmd_q, self.cmd_v, self.dt)
        self._abort_all("controller shut down", keep_active=False)
        self._reply(cmd, ReplyKind.ACCEPTED)
        self.shutdown_op = ShutdownOp(cmd.id, self.t + POWER_TIMEOUT_S)
