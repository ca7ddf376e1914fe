"""The motion worker: the fixed-period cycle that owns the robot.

Owns the drives (through a :class:`~er50hmi.fieldbus.bus.DriveBus`), the
PLCopen group and axis state machines, the operating mode, the motion queue,
the hold-to-run lease, the emergency stop and the recording. Each cycle:

    read drive feedback -> commands -> state machines -> trajectory step ->
    safety monitors -> write setpoints (joint degrees -> axis counts, here
    and nowhere else) -> record -> publish status -> plan in the slack.

The worker knows nothing of Qt or of its transport: it takes commands from a
:class:`Port` and gives replies, events and status snapshots back to it.
The same code runs on a real-time grid (``Ticker``) or on simulated time.
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections import deque
from collections.abc import Callable, Generator
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from er50hmi.fieldbus.bus import BusInputs, BusOutputs, DriveBus
from er50hmi.fieldbus.cia402 import (
    CW_ENABLE_OPERATION,
    Cia402Master,
    DriveState,
    Wish,
    axis_error_text,
    state_of,
)
from er50hmi.kinematics.frames import Frame
from er50hmi.kinematics.orientation import matrix_to_pose
from er50hmi.kinematics.robot import Robot
from er50hmi.motion import commands as c
from er50hmi.motion import guards
from er50hmi.motion.motions import (
    CartesianJogMotion,
    CartesianMotion,
    DwellMotion,
    EStopRamp,
    JointJogMotion,
    JointLineMotion,
    Motion,
)
from er50hmi.motion.path import ArcPath, LinePath, PathError
from er50hmi.motion.planner import (
    CartesianPlan,
    JointPlan,
    PlanContext,
    Rejection,
    plan_cartesian,
    plan_movej,
)
from er50hmi.motion.plcopen import MotionEvent, axis_next, group_next
from er50hmi.motion.recorder import Recorder
from er50hmi.motion.rt import CycleStats, GcGuard, Ticker
from er50hmi.motion.speeds import LEASE_TIMEOUT_S, MANUAL_PLAN_SHARE, SPEED_MODES
from er50hmi.motion.status import (
    AxisState,
    CycleInfo,
    Event,
    GroupState,
    Reply,
    ReplyKind,
    Severity,
    Status,
)

Joints = tuple[float, ...]

POWER_TIMEOUT_S = 2.0
# After an emergency stop ramp: the longest wait for the servos to settle.
ESTOP_SETTLE_S = 0.2
RESET_TIMEOUT_S = 2.0
HEARTBEAT_TIMEOUT_S = 0.5
# Safety monitors allow this much above a limit before they stop the robot.
SPEED_MONITOR_TOL = 1.02


class Port(Protocol):
    """The worker's side of the transport."""

    def poll(self) -> list[c.Command]: ...
    def wait(self, timeout_s: float) -> list[c.Command]: ...
    def emit(self, item: Reply | Event) -> None: ...
    def publish(self, status: Status) -> None: ...


@dataclass(frozen=True)
class WorkerConfig:
    period_s: float = 0.002
    sim_time: bool = False
    # Publish the status every N cycles (the GUI polls at 30 Hz).
    publish_every: int = 2
    heartbeat: bool = False       # process transport: watch the client's heartbeat
    realtime: tuple[bool, str] = (False, "not requested")
    # Busy-wait this long before each deadline (see rt.Ticker); 0 = sleep all the way.
    spin_s: float = 0.0
    mode: c.OperatingMode = c.OperatingMode.MANUAL


@dataclass
class _Pending:
    """A motion command being planned (or waiting for its turn to be planned)."""

    cmd: c.Command
    gen: Generator[None, None, Any] | None = None
    q_start: Joints | None = None


class MotionWorker(threading.Thread):
    """The cycle thread. Start it, send commands through its port, stop with Shutdown."""

    def __init__(self, robot: Robot, bus: DriveBus, port: Port, config: WorkerConfig) -> None:
        super().__init__(name="er50-motion-worker", daemon=True)
        if not 0.001 <= config.period_s <= 0.008:
            raise ValueError(f"cycle period {config.period_s * 1e3:g} ms is outside 1..8 ms")
        self.robot = robot
        self.bus = bus
        self.port = port
        self.cfg = config
        self.dt = config.period_s
        self.stats = CycleStats(config.period_s)
        self.t = 0.0
        self.cycles = 0
        self.seq = 0
        self.running = True
        self.crashed = ""
        # drives
        self.out = BusOutputs()
        self.inp = BusInputs()
        self.masters = [Cia402Master() for _ in range(6)]
        self.wish = Wish.DISABLED
        self.drive_states: list[DriveState | None] = [None] * 6
        self.compensation = True
        # Three counts of the coarsest encoder: below this the actual position is
        # the setpoint as far as the drives can tell.
        self._settle_tol_deg = 3.0 / min(robot.counts_per_deg)
        self.powered = False  # all six drives in operation enabled (set from the feedback)
        # joints
        self.act_q: Joints = (0.0,) * 6
        self.cmd_q: Joints = (0.0,) * 6
        self.cmd_v: list[float] = [0.0] * 6
        # state machines
        self.group = GroupState.DISABLED
        self.axes = [AxisState.DISABLED] * 6
        self.mode = config.mode
        self.speed_mode = c.SpeedMode.SLOW
        self.override = 1.0
        self.error = ""
        self.estop: EStopRamp | None = None
        self.estop_latched = False
        self.disable_after: float | None = None
        self.stop_held = False
        self.paused = False
        # frames
        model = robot.model
        self.tools: dict[str, np.ndarray | None] = {model.tool_name: None
                                                     if not any(model.tool_pose)
                                                     else robot.default_tool}
        self.tool_name = model.tool_name
        self.user_frames: dict[str, Frame] = {}
        self.frame_name = "base"
        # motion
        self.motion: Motion | None = None
        self.queue: deque[tuple[c.Command, Motion]] = deque()
        self.planning: deque[_Pending] = deque()
        self.plan_end_q: Joints | None = None
        self.lease_until = -1.0
        self.heartbeat_until = time.monotonic() + 5.0
        self.client_lost = False
        self.parent_pid = os.getppid()
        self.last_id = 0
        self.shutdown_pending: tuple[int, float] | None = None
        self.power_pending: tuple[int, bool, float] | None = None
        self.reset_pending: tuple[int, float] | None = None
        self.stop_reply: list[tuple[int, str]] = []
        self.pause_reply: list[int] = []
        self.warnings: tuple[str, ...] = ()
        self.recorder = Recorder(lambda q: robot.poses_batch(q, self.tool))
        self.prev_cmd_tcp: tuple[float, float, float] | None = None
        self.prev_cmd_flange: tuple[float, float, float] | None = None
        self.latest: Status = Status()
        self._outgoing: list[Reply | Event] = []
        self._has_plant = callable(getattr(bus, "plant_joints_deg", None))

    # ---- helpers -------------------------------------------------------------
    @property
    def tool(self) -> np.ndarray | None:
        return self.tools.get(self.tool_name)

    def _emit(self, item: Reply | Event) -> None:
        """Replies and events leave after the cycle's status is published, so a
        client that receives a reply already sees a status that reflects it."""
        self._outgoing.append(item)

    def _flush_outgoing(self) -> None:
        if self._outgoing:
            items, self._outgoing = self._outgoing, []
            for item in items:
                self.port.emit(item)

    def _reply(self, cmd: c.Command, kind: ReplyKind, reason: str = "") -> None:
        self._emit(Reply(cmd.id, kind, reason, cmd.type_name))

    def _event(self, severity: Severity, code: str, message: str) -> None:
        self._emit(Event(self.t, severity, code, message))

    def _group_event(self, ev: MotionEvent, jog_axis: int | None = None) -> bool:
        nxt = group_next(self.group, ev)
        if nxt is None:
            return False
        self.group = nxt
        for i in range(6):
            aev = ev
            if ev is MotionEvent.JOG and jog_axis is not None and i != jog_axis:
                aev = MotionEvent.DONE
            a = axis_next(self.axes[i], aev)
            if a is not None:
                self.axes[i] = a
        return True

    def lease_alive(self) -> bool:
        return self.t <= self.lease_until

    def _needs_lease(self) -> str:
        if self.mode is c.OperatingMode.MANUAL and not self.lease_alive():
            return "MANUAL mode: hold the enabling (hold-to-run) button"
        return ""

    def _manual_cap(self) -> float | None:
        if self.mode is c.OperatingMode.MANUAL:
            return self.robot.model.manual_tcp_speed_max_mm_s * MANUAL_PLAN_SHARE
        return None

    # ---- feedback / setpoints (the one place joint degrees meet counts) -------------
    def _read_feedback(self) -> None:
        inp = self.inp
        self.act_q = self.robot.joints_from_counts(inp.position_actual, self.compensation)
        enabled = True
        for i in range(6):
            st = state_of(inp.statusword[i])
            self.drive_states[i] = st
            enabled = enabled and st is DriveState.OPERATION_ENABLED
        self.powered = enabled

    def _write_setpoints(self) -> None:
        counts = self.robot.counts_from_joints(self.cmd_q, self.compensation)
        out = self.out
        enabled = DriveState.OPERATION_ENABLED
        steady = self.wish is Wish.ENABLED and self.reset_pending is None
        for i in range(6):
            out.target_position[i] = counts[i]
            master = self.masters[i]
            if (steady and self.drive_states[i] is enabled
                    and master.last_controlword == CW_ENABLE_OPERATION):
                # The common case, without the table lookup: stay in operation enabled.
                out.controlword[i] = CW_ENABLE_OPERATION
            else:
                out.controlword[i] = master.controlword(self.drive_states[i],
                                                        self._wish_for(i))

    def _wish_for(self, i: int) -> Wish:
        st = self.drive_states[i]
        if self.reset_pending is not None and st in (DriveState.FAULT,
                                                     DriveState.FAULT_REACTION_ACTIVE):
            return Wish.FAULT_RESET
        return self.wish

    # ---- the cycle ------------------------------------------------------------------
    def run(self) -> None:
        try:
            self._run()
        except Exception as exc:  # a bug: report it and leave the drives disabled
            import traceback

            self.crashed = f"motion worker crashed: {exc!r}"
            self._event(Severity.ERROR, "worker_crash",
                        self.crashed + "\n" + traceback.format_exc())
            self.wish = Wish.DISABLED
            try:
                for i in range(6):
                    self.out.controlword[i] = 0
                self.bus.exchange(self.out, self.dt)
            except Exception:
                pass
            self.latest = replace(self.latest, error=self.crashed)
            self.port.publish(self.latest)
            self._flush_outgoing()
        finally:
            self.recorder.stop()
            self.bus.close()

    def _run(self) -> None:
        self.inp = self.bus.open()
        self._read_feedback()
        self.cmd_q = self.act_q
        self._publish()
        gc_guard = GcGuard(manual=True)
        gc_guard.arm()
        ticker: Ticker | None = None
        if not self.cfg.sim_time:
            ticker = Ticker(self.dt, stats=self.stats, spin_s=self.cfg.spin_s)
            ticker.start()
        try:
            while self.running:
                if ticker is not None:
                    ticker.wait()
                    cmds = self.port.poll()
                else:
                    if self._idle():
                        cmds = self.port.wait(0.05)
                    else:
                        cmds = self.port.poll()
                    self.stats.cycles += 1
                self.t += self.dt
                self.cycles += 1
                self._cycle(cmds)
                self.inp = self.bus.exchange(self.out, self.dt)
                self._read_feedback()
                self._after_cycle(ticker)
                gc_guard.collect_young(min_pending=200)
        finally:
            gc_guard.disarm()

    def _idle(self) -> bool:
        """Simulated time only: nothing moves, nothing waits on time."""
        return (self.motion is None and not self.queue and not self.planning
                and self.estop is None and self.disable_after is None
                and self.power_pending is None
                and self.reset_pending is None and not self.stop_reply
                and not self.pause_reply and self.shutdown_pending is None
                and all(v == 0.0 for v in self.cmd_v)
                and self._settled())

    def _settled(self) -> bool:
        """The servos stand on the setpoint (to a few encoder counts) or are off."""
        tol = self._settle_tol_deg
        return not self.powered or all(abs(a - b) < tol
                                       for a, b in zip(self.act_q, self.cmd_q, strict=True))

    def _cycle(self, cmds: list[c.Command]) -> None:
        for cmd in cmds:
            self._handle(cmd)
        self._check_faults()
        self._check_watchdogs()
        self._progress_power_and_reset()
        self._progress_shutdown()
        q_prev = self.cmd_q
        q = self._motion_step(q_prev)
        q = self._monitor(q_prev, q)
        dt = self.dt
        self.cmd_v = [(b - a) / dt for a, b in zip(q_prev, q, strict=True)]
        self.cmd_q = q
        self._write_setpoints()

    def _after_cycle(self, ticker: Ticker | None) -> None:
        rec_row = self.recorder.streaming or (self.cycles % self.cfg.publish_every == 0)
        if rec_row:
            self._record()
        if self.cycles % self.cfg.publish_every == 0 or self._outgoing:
            self._publish()
        self._flush_outgoing()
        # Slack work: planning and CSV formatting, only with time to spare.
        budget_end = None
        if ticker is not None:
            budget_end = ticker.deadline_ns + int(ticker.period_ns * 0.6)
        self._plan_in_slack(budget_end)
        if self.recorder.streaming:
            if ticker is None:
                if self.recorder.pending >= 500:
                    self.recorder.flush()
            elif time.monotonic_ns() < (budget_end or 0):
                self.recorder.flush(max_rows=100)

    # ---- commands ---------------------------------------------------------------------
    def _handle(self, cmd: c.Command) -> None:
        if not isinstance(cmd, c.Command):
            self._event(Severity.ERROR, "bad_command", f"not a command: {cmd!r}"[:200])
            return
        handler: Callable[[Any], None] | None = getattr(self, "_on_" + cmd.type_name, None)
        if handler is None:
            self._reply(cmd, ReplyKind.REJECTED, f"unknown command {cmd.type_name}")
            return
        malformed = c.validate(cmd)
        if malformed:
            self._reply(cmd, ReplyKind.REJECTED, malformed)
            return
        if not isinstance(cmd, c.Heartbeat | c.HoldToRun):
            self.last_id = cmd.id
        handler(cmd)


    def _reject(self, cmd: c.Command, verdict: guards.Verdict | str) -> None:
        reason = verdict if isinstance(verdict, str) else verdict.reason
        self._reply(cmd, ReplyKind.REJECTED, reason)

    def _on_Heartbeat(self, cmd: c.Heartbeat) -> None:
        self.heartbeat_until = time.monotonic() + HEARTBEAT_TIMEOUT_S
        if self.client_lost:
            self.client_lost = False
            self._event(Severity.INFO, "client_back", "client heartbeat is back")

    def _on_HoldToRun(self, cmd: c.HoldToRun) -> None:
        d = min(LEASE_TIMEOUT_S, max(0.0, float(cmd.duration_s)))
        self.lease_until = self.t + d

    def _on_Power(self, cmd: c.Power) -> None:
        v = guards.can_power(self._build_status(), cmd.on)
        if not v:
            return self._reject(cmd, v)
        self._reply(cmd, ReplyKind.ACCEPTED)
        if cmd.on:
            self.wish = Wish.ENABLED
        else:
            self.wish = Wish.DISABLED
            self._group_event(MotionEvent.POWER_OFF)
        self.power_pending = (cmd.id, cmd.on, self.t + POWER_TIMEOUT_S)

    def _on_Reset(self, cmd: c.Reset) -> None:
        v = guards.can_reset(self._build_status())
        if not v:
            return self._reject(cmd, v)
        if self.estop is not None or self.disable_after is not None:
            return self._reject(cmd, "the emergency stop is still braking: reset when the "
                                     "robot stands still and the drives are off")
        self._reply(cmd, ReplyKind.ACCEPTED)
        self.reset_pending = (cmd.id, self.t + RESET_TIMEOUT_S)

    def _on_SetMode(self, cmd: c.SetMode) -> None:
        v = guards.can_set_mode(self._build_status(), cmd.mode)
        if not v:
            return self._reject(cmd, v)
        self.mode = cmd.mode
        self.lease_until = -1.0
        self._event(Severity.INFO, "mode", f"operating mode {cmd.mode.value}")
        self._reply(cmd, ReplyKind.DONE)

    def _on_SetOverride(self, cmd: c.SetOverride) -> None:
        p = float(cmd.percent)
        if not (math.isfinite(p) and 1.0 <= p <= 100.0):
            return self._reject(cmd, f"override {cmd.percent} % is outside 1..100 %")
        self.override = p / 100.0
        if self.motion is not None:
            self.motion.set_override(self.override)
        for _, m in self.queue:
            m.set_override(self.override)
        self._reply(cmd, ReplyKind.DONE)

    def _on_SetSpeedMode(self, cmd: c.SetSpeedMode) -> None:
        self.speed_mode = cmd.mode
        self._reply(cmd, ReplyKind.DONE)

    def _on_DefineFrame(self, cmd: c.DefineFrame) -> None:
        name = cmd.name.strip()
        if not name or name in ("base", "tool"):
            return self._reject(cmd, f"frame name {cmd.name!r} is reserved or empty")
        if len(cmd.pose) != 6 or not all(math.isfinite(float(v)) for v in cmd.pose):
            return self._reject(cmd, f"frame {name}: pose needs 6 finite values")
        frame = Frame(name, cmd.kind, tuple(float(v) for v in cmd.pose),  # type: ignore[arg-type]
                      self.robot.convention)
        if cmd.kind == "tool":
            if name == self.tool_name:
                if self.motion is not None or self.queue or self.planning:
                    return self._reject(cmd, "the active tool cannot change while moving")
                self._tool_changing()
            self.tools[name] = frame.matrix
        elif cmd.kind == "user":
            self.user_frames[name] = frame
        else:
            return self._reject(cmd, f"frame kind must be tool or user, not {cmd.kind!r}")
        self._reply(cmd, ReplyKind.DONE)

    def _on_SelectFrame(self, cmd: c.SelectFrame) -> None:
        if cmd.name not in ("base", "tool") and cmd.name not in self.user_frames:
            known = ", ".join(["base", "tool", *self.user_frames])
            return self._reject(cmd, f"no frame {cmd.name!r} (known: {known})")
        if self.motion is not None and self.motion.continuous:
            return self._reject(cmd, "the jog frame cannot change during a jog")
        self.frame_name = cmd.name
        self._reply(cmd, ReplyKind.DONE)

    def _on_SelectTool(self, cmd: c.SelectTool) -> None:
        if cmd.name not in self.tools:
            return self._reject(cmd, f"no tool {cmd.name!r} (known: {', '.join(self.tools)})")
        if self.motion is not None or self.queue or self.planning:
            return self._reject(cmd, "the tool can only change at standstill with no motion queued")
        self._tool_changing()
        self.tool_name = cmd.name
        self._reply(cmd, ReplyKind.DONE)

    def _tool_changing(self) -> None:
        """Before the TCP changes meaning: rows so far keep their tool, the speed
        monitor starts afresh (the TCP 'moves' by the tool change, the robot does not)."""
        self.recorder.flush()
        self.prev_cmd_tcp = self.prev_cmd_flange = None

    def _jog_refusal(self, verdict: guards.Verdict, direction: int) -> str:
        """Why a jog may not start ('' when it may): guard, direction, lease."""
        if not verdict:
            return verdict.reason
        if direction not in (1, -1):
            return f"jog direction must be +1 or -1, not {direction}"
        return self._needs_lease()

    def _on_JogJoint(self, cmd: c.JogJoint) -> None:
        why = self._jog_refusal(guards.can_jog(self._build_status(), cmd.axis), cmd.direction)
        if why:
            return self._reject(cmd, why)
        i = cmd.axis - 1
        lo, hi = self.robot.model.min_deg[i], self.robot.model.max_deg[i]
        q = self.cmd_q[i]
        if (cmd.direction > 0 and q >= hi - 0.05) or (cmd.direction < 0 and q <= lo + 0.05):
            return self._reject(cmd, f"J{cmd.axis} is at its range limit "
                                     f"{hi if cmd.direction > 0 else lo:g} deg")
        speed = self.robot.model.max_speed_deg_s[i] * SPEED_MODES[self.speed_mode].joint_percent
        motion = JointJogMotion(cmd.id, self.robot, cmd.axis, cmd.direction, speed / 100.0,
                                self.cmd_q, self.dt, self._manual_cap(), self.tool)
        self._start_continuous(cmd, motion, jog_axis=i)

    def _on_JogCartesian(self, cmd: c.JogCartesian) -> None:
        why = self._jog_refusal(guards.can_jog_cartesian(self._build_status(), cmd.axis),
                                cmd.direction)
        if why:
            return self._reject(cmd, why)
        sd = self.robot.singularity(self.cmd_q)
        thr = self.robot.model.singularity
        if sd.wrist_deg < thr.wrist_stop_deg * 2:
            return self._reject(cmd, f"the wrist is singular (J5 = {self.cmd_q[4]:.2f} deg): "
                                     "Cartesian jog is not possible here; jog J5 away from "
                                     "0 first (joint jog)")
        if sd.elbow_deg < thr.elbow_stop_deg * 2:
            return self._reject(cmd, f"the arm is stretched (elbow singularity, J3 = "
                                     f"{self.cmd_q[2]:.2f} deg): jog J3 away first")
        if sd.shoulder_mm < thr.shoulder_stop_mm * 2:
            return self._reject(cmd, "the wrist centre is on the J1 axis (shoulder "
                                     "singularity): jog J2 or J3 away first")
        rotational = cmd.axis in (c.CartesianAxis.A, c.CartesianAxis.B, c.CartesianAxis.C)
        jog = SPEED_MODES[self.speed_mode]
        cap = self._manual_cap()
        if rotational:
            speed = jog.angular_deg_s
            tool = self.tool
            if cap is not None and tool is not None:
                arm = float(np.linalg.norm(tool[:3, 3]))
                if arm > 1e-6:
                    speed = min(speed, math.degrees(cap / arm))
        else:
            speed = jog.linear_mm_s if cap is None else min(jog.linear_mm_s, cap)
        tool_frame = self.frame_name == "tool"
        if self.frame_name in self.user_frames:
            frame_rot = self.user_frames[self.frame_name].matrix[:3, :3].tolist()
        else:
            frame_rot = np.eye(3).tolist()
        motion = CartesianJogMotion(cmd.id, self.robot, cmd.axis, cmd.direction, frame_rot,
                                    tool_frame, speed, self.cmd_q, self.dt, self.tool, cap)
        self._start_continuous(cmd, motion)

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

    def _motion_guard(self, cmd: c.Command) -> str:
        s = self._build_status()
        v = guards.can_home(s) if isinstance(cmd, c.Home) else guards.can_move(s)
        if not v:
            return v.reason
        if isinstance(cmd, c.Home) and (self.planning or self.queue or self.motion):
            return "homing needs the group at standstill with no motion queued"
        return self._needs_lease()

    def _queue_motion(self, cmd: c.Command) -> None:
        bad = self._motion_guard(cmd)
        if bad:
            return self._reject(cmd, bad)
        self.planning.append(_Pending(cmd))

    _on_MoveJ = _queue_motion
    _on_MoveL = _queue_motion
    _on_MoveC = _queue_motion
    _on_Dwell = _queue_motion
    _on_Home = _queue_motion

    def _on_Stop(self, cmd: c.Stop) -> None:
        v = guards.can_stop(self._build_status())
        if not v:
            return self._reject(cmd, v)
        self._reply(cmd, ReplyKind.ACCEPTED)
        self.stop_held = True
        self._group_event(MotionEvent.STOP)
        self._abort_all("aborted by MC_Stop", keep_active=True)
        self.stop_reply.append((cmd.id, cmd.type_name))

    def _on_ReleaseStop(self, cmd: c.ReleaseStop) -> None:
        if not self.stop_held:
            return self._reject(cmd, "no stop is held")
        self.stop_held = False
        self._reply(cmd, ReplyKind.DONE)

    def _on_Pause(self, cmd: c.Pause) -> None:
        v = guards.can_pause(self._build_status())
        if not v:
            return self._reject(cmd, v)
        self._reply(cmd, ReplyKind.ACCEPTED)
        self.paused = True
        if self.motion is not None:
            self.motion.halt()
        self.pause_reply.append(cmd.id)

    def _on_Resume(self, cmd: c.Resume) -> None:
        v = guards.can_resume(self._build_status())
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
        self.stop_reply.append((cmd.id, cmd.type_name))

    def _on_EmergencyStop(self, cmd: c.EmergencyStop) -> None:
        self._emergency_stop("emergency stop")
        self._reply(cmd, ReplyKind.DONE)

    def _on_StartRecording(self, cmd: c.StartRecording) -> None:
        err = self.recorder.start(cmd.path)
        if err:
            return self._reject(cmd, err)
        self._reply(cmd, ReplyKind.DONE)

    def _on_StopRecording(self, cmd: c.StopRecording) -> None:
        if not self.recorder.streaming:
            return self._reject(cmd, "not recording")
        path = self.recorder.stop()
        self._reply(cmd, ReplyKind.DONE, path)

    def _on_InjectFault(self, cmd: c.InjectFault) -> None:
        bus: Any = self.bus
        i = cmd.axis - 1
        if not 0 <= i < 6:
            return self._reject(cmd, f"no axis {cmd.axis}: axes are 1 to 6")
        fn = {"drive_fault": "inject_drive_fault", "following_error": "inject_following_error",
              "comm_loss": "inject_comm_loss", "comm_restore": "clear_comm_loss"}.get(cmd.kind)
        if fn is None or not hasattr(bus, fn):
            return self._reject(cmd, f"fault injection {cmd.kind!r} is not available on "
                                     f"the {getattr(bus, 'name', 'bus')}")
        if cmd.kind == "comm_loss":
            bus.inject_comm_loss()
        elif cmd.kind == "comm_restore":
            bus.clear_comm_loss()
        else:
            getattr(bus, fn)(i)
        self._reply(cmd, ReplyKind.DONE)

    def _on_SetCompensation(self, cmd: c.SetCompensation) -> None:
        if any(s is DriveState.OPERATION_ENABLED for s in self.drive_states):
            return self._reject(cmd, "switch the power off before changing the coupling "
                                     "compensation (the setpoints would jump)")
        self.compensation = bool(cmd.enabled)
        self._read_feedback()
        self.cmd_q = self.act_q
        self._reply(cmd, ReplyKind.DONE)

    def _on_ResetCycleStats(self, cmd: c.ResetCycleStats) -> None:
        self.stats.reset()
        self._reply(cmd, ReplyKind.DONE)

    def _on_Shutdown(self, cmd: c.Shutdown) -> None:
        """Brake whatever moves, disable the drives, then leave the cycle."""
        if self.motion is not None or self.group is GroupState.MOVING:
            self._finish_motion(failed="controller shut down", transition=False)
            self.estop = EStopRamp(self.robot, self.cmd_q, self.cmd_v, self.dt)
        self._abort_all("controller shut down", keep_active=False)
        self._reply(cmd, ReplyKind.ACCEPTED)
        self.shutdown_pending = (cmd.id, self.t + POWER_TIMEOUT_S)


    def _progress_shutdown(self) -> None:
        if self.shutdown_pending is None or self.estop is not None:
            return
        sid, deadline = self.shutdown_pending
        self.wish = Wish.DISABLED
        if self.t > deadline or not any(s is DriveState.OPERATION_ENABLED
                                        for s in self.drive_states):
            self._emit(Reply(sid, ReplyKind.DONE, "", "Shutdown"))
            self.running = False

    # ---- aborting -----------------------------------------------------------------------
    def _abort_all(self, reason: str, keep_active: bool) -> None:
        """Reject what is being planned, fail what is queued, halt the active motion."""
        for p in self.planning:
            self._reply(p.cmd, ReplyKind.REJECTED, reason)
        self.planning.clear()
        for qc, _ in self.queue:
            self._reply(qc, ReplyKind.FAILED, reason)
        self.queue.clear()
        self.plan_end_q = None
        self.paused = False
        if self.motion is not None:
            self.motion.halt()
            self.motion.abort_reason = reason
            if not keep_active:
                self._finish_motion(failed=reason)

    def _emergency_stop(self, reason: str) -> None:
        first = not self.estop_latched
        self.estop_latched = True
        self.stop_held = False
        if self.motion is not None:
            self._finish_motion(failed=reason, transition=False)
        self._abort_all(reason, keep_active=False)
        self.estop = EStopRamp(self.robot, self.cmd_q, self.cmd_v, self.dt)
        self.error = reason
        self._group_event(MotionEvent.ERROR)
        if first:
            self._event(Severity.ERROR, "estop", f"{reason}: braking, drives will be disabled")

    def _error_stop(self, reason: str) -> None:
        """Any axis error: GroupErrorStop, abort everything, brake what still can."""
        if self.group is GroupState.ERROR_STOP and self.error:
            return
        self.error = reason
        if self.motion is not None:
            self._finish_motion(failed=reason, transition=False)
        self._abort_all(reason, keep_active=False)
        self.estop = EStopRamp(self.robot, self.cmd_q, self.cmd_v, self.dt)
        self._group_event(MotionEvent.ERROR)
        self._event(Severity.ERROR, "error_stop", reason)

    def _finish_motion(self, failed: str = "", transition: bool = True) -> None:
        m = self.motion
        if m is None:
            return
        self.motion = None
        if failed:
            self._emit(Reply(m.id, ReplyKind.FAILED, failed, m.kind))
        else:
            self._emit(Reply(m.id, ReplyKind.DONE, m.warning, m.kind))
        if m.warning and not failed:
            self._event(Severity.WARNING, "motion", m.warning)
        if transition and not self.queue:
            self._group_event(MotionEvent.DONE)

    # ---- monitors ------------------------------------------------------------------------
    def _check_faults(self) -> None:
        inp = self.inp
        if not inp.link_ok:
            if self.wish is not Wish.DISABLED or self.group is not GroupState.DISABLED:
                self._error_stop(f"communication lost: {inp.link_error or 'no frames'}")
            return
        for i in range(6):
            st = self.drive_states[i]
            if st in (DriveState.FAULT, DriveState.FAULT_REACTION_ACTIVE):
                if self.reset_pending is None:
                    self._error_stop(f"drive fault {axis_error_text(i, inp.error_code[i])}")
                return
        if (self.group in (GroupState.STANDBY, GroupState.MOVING, GroupState.HOMING,
                           GroupState.STOPPING) and self.wish is Wish.ENABLED
                and self.power_pending is None and not self.powered):
            bad = [i + 1 for i in range(6)
                   if self.drive_states[i] is not DriveState.OPERATION_ENABLED]
            self._error_stop(f"drive A{bad[0]} left operation enabled "
                             f"({self.drive_states[bad[0] - 1]})")

    def _check_watchdogs(self) -> None:
        if self.motion is not None and self.motion.continuous and not self.lease_alive():
            if not self.motion.released:
                self.motion.release()
                self._event(Severity.WARNING, "lease", "hold-to-run released: jog stopping")
        elif (self.motion is not None and self.mode is c.OperatingMode.MANUAL
              and not self.lease_alive() and not self.motion.halted):
            self.motion.halt()
            self.paused = True
            self._event(Severity.WARNING, "lease",
                        "hold-to-run released: motion paused on its path (resume to continue)")
        if self.cfg.heartbeat:
            now = time.monotonic()
            if now > self.heartbeat_until and not self.client_lost:
                self.client_lost = True
                self._event(Severity.ERROR, "client_lost",
                            "client heartbeat lost: all motion stopped")
                self._abort_all("client lost", keep_active=True)
            gone = self.client_lost and os.getppid() != self.parent_pid
            if gone and self.motion is None and self.estop is None:
                # The client process is gone for good: stop, disable, leave.
                self.wish = Wish.DISABLED
                if not any(s is DriveState.OPERATION_ENABLED for s in self.drive_states):
                    self.running = False

    def _progress_power_and_reset(self) -> None:
        if self.power_pending is not None:
            pid, on, deadline = self.power_pending
            if on and self.powered:
                self.power_pending = None
                self.cmd_q = self.act_q
                self._group_event(MotionEvent.POWER_ON)
                self._emit(Reply(pid, ReplyKind.DONE, "", "Power"))
            elif not on and all(s in (DriveState.SWITCH_ON_DISABLED,
                                      DriveState.NOT_READY_TO_SWITCH_ON, DriveState.FAULT)
                                for s in self.drive_states):
                self.power_pending = None
                self._emit(Reply(pid, ReplyKind.DONE, "", "Power"))
            elif self.t > deadline:
                self.power_pending = None
                bad = [f"A{i + 1} {s.value if s else 'unknown'}"
                       for i, s in enumerate(self.drive_states)
                       if s is not (DriveState.OPERATION_ENABLED if on
                                    else DriveState.SWITCH_ON_DISABLED)]
                self.wish = Wish.DISABLED
                self._emit(Reply(pid, ReplyKind.FAILED,
                                     f"drives did not {'enable' if on else 'disable'} within "
                                     f"{POWER_TIMEOUT_S:g} s: {', '.join(bad)}", "Power"))
        if self.reset_pending is not None:
            rid, deadline = self.reset_pending
            faulted = [i for i, s in enumerate(self.drive_states)
                       if s in (DriveState.FAULT, DriveState.FAULT_REACTION_ACTIVE)]
            if not faulted and self.inp.link_ok:
                self.reset_pending = None
                self.estop_latched = False
                self.estop = None
                self.error = ""
                if self.powered:
                    self._group_event(MotionEvent.RESET_POWERED)
                else:
                    self.wish = Wish.DISABLED
                    if self.group is GroupState.ERROR_STOP:
                        self._group_event(MotionEvent.RESET_UNPOWERED)
                    else:
                        self._group_event(MotionEvent.POWER_OFF)
                self.cmd_q = self.act_q
                self._emit(Reply(rid, ReplyKind.DONE, "", "Reset"))
                self._event(Severity.INFO, "reset", "error reset: "
                            + ("robot at standstill" if self.powered else "drives disabled"))
            elif self.t > deadline:
                self.reset_pending = None
                why = ("communication still lost" if not self.inp.link_ok else
                       "; ".join(axis_error_text(i, self.inp.error_code[i]) for i in faulted))
                self._emit(Reply(rid, ReplyKind.FAILED, f"reset failed: {why}", "Reset"))

    # ---- motion -----------------------------------------------------------------------------
    def _motion_step(self, q_prev: Joints) -> Joints:
        q = self._motion_target(q_prev)
        # Axes whose drive is not enabled hold their actual position, so the
        # next enable starts where the axis really is.
        enabled = DriveState.OPERATION_ENABLED
        if all(s is enabled for s in self.drive_states):
            return q
        return tuple(q[i] if self.drive_states[i] is enabled else self.act_q[i]
                     for i in range(6))

    def _motion_target(self, q_prev: Joints) -> Joints:
        if self.estop is not None:
            q = self.estop.step()
            if self.estop.standstill:
                self.estop = None
                if self.estop_latched:
                    # Category 1: disable once the servos have caught up with the
                    # stopped setpoint, so the axes do not jump back to a lagging
                    # actual position.
                    self.disable_after = self.t + ESTOP_SETTLE_S
            return q
        if self.disable_after is not None:
            settled = max(abs(a - b) for a, b in zip(self.act_q, q_prev, strict=True))
            if settled < 1e-4 or self.t >= self.disable_after or not self.powered:
                self.disable_after = None
                self.wish = Wish.DISABLED
            return q_prev
        if not self.powered:
            return self.act_q
        m = self.motion
        if m is None and self.queue and not self.paused:
            qc, m = self.queue.popleft()
            q0 = m.start_q
            if q0 is not None and max(abs(a - b) for a, b in zip(q0, q_prev, strict=True)) > 1e-6:
                # Never a jump: the robot is no longer where this motion was planned from.
                self._reply(qc, ReplyKind.FAILED, "the robot moved since this motion was "
                                                  "planned; send it again")
                self._abort_all("an earlier motion could not start", keep_active=False)
                self._group_event(MotionEvent.DONE)
                return q_prev
            self.motion = m
            m.set_override(self.override)
            ev = MotionEvent.HOME if isinstance(qc, c.Home) else MotionEvent.MOVE
            if self.group is GroupState.MOVING and ev is MotionEvent.HOME:
                ev = MotionEvent.MOVE
            self._group_event(ev)
        if m is None:
            self._answer_stops()
            return q_prev
        q = m.step(q_prev)
        if m.failed:
            self._error_stop(m.failed)
            return q_prev
        if m.abort_reason and m.standstill:
            self._finish_motion(failed=m.abort_reason)
        elif m.done:
            self._finish_motion()
        self._answer_stops()
        return q

    def _answer_stops(self) -> None:
        m = self.motion
        still = m is None or m.standstill
        if still and self.stop_reply:
            for sid, name in self.stop_reply:
                self._emit(Reply(sid, ReplyKind.DONE, "", name))
            self.stop_reply.clear()
        if still and self.pause_reply:
            for pid in self.pause_reply:
                self._emit(Reply(pid, ReplyKind.DONE, "", "Pause"))
            self.pause_reply.clear()
        if (self.group is GroupState.STOPPING and not self.stop_held and m is None
                and not self.queue):
            self._group_event(MotionEvent.STOP_RELEASED)

    def _monitor(self, q_prev: Joints, q: Joints) -> Joints:
        """Last line of defence: ranges, joint speeds, the MANUAL speed cap."""
        model = self.robot.model
        if not self.powered:
            self.prev_cmd_tcp = self.prev_cmd_flange = None
            return q
        lo, hi = model.min_deg, model.max_deg
        for i in range(6):
            if q[i] < lo[i] - 1e-6 or q[i] > hi[i] + 1e-6:
                self._error_stop(f"safety: J{i + 1} command {q[i]:.3f} deg outside its range")
                return tuple(min(hi[k], max(lo[k], q_prev[k])) for k in range(6))
        if self.estop is None:
            for i in range(6):
                rate = abs(q[i] - q_prev[i]) / self.dt
                if rate > model.max_speed_deg_s[i] * SPEED_MONITOR_TOL:
                    self._error_stop(f"safety: J{i + 1} commanded at {rate:.1f} deg/s, "
                                     f"above its {model.max_speed_deg_s[i]:g} deg/s")
                    return q_prev
        if self.mode is not c.OperatingMode.MANUAL:
            self.prev_cmd_tcp = self.prev_cmd_flange = None
            return q
        pt, pf = self._tcp_and_flange(q)
        speed = 0.0
        if self.prev_cmd_tcp is not None and self.prev_cmd_flange is not None:
            speed = max(math.dist(pt, self.prev_cmd_tcp), math.dist(pf, self.prev_cmd_flange))
            speed /= self.dt
        self.prev_cmd_tcp, self.prev_cmd_flange = pt, pf
        if (self.estop is None
                and speed > model.manual_tcp_speed_max_mm_s * SPEED_MONITOR_TOL):
            self._error_stop(f"safety: MANUAL speed {speed:.1f} mm/s above "
                             f"{model.manual_tcp_speed_max_mm_s:g} mm/s")
            return q_prev
        return q

    def _tcp_and_flange(self, q: Joints) -> tuple[tuple[float, float, float],
                                                  tuple[float, float, float]]:
        mf = self.robot.forward_rows(q)
        pf = (mf[0][3], mf[1][3], mf[2][3])
        tool = self.tool
        if tool is None:
            return pf, pf
        mt = self.robot.forward_rows(q, tool)
        return (mt[0][3], mt[1][3], mt[2][3]), pf

    def _commanded_speed(self) -> float:
        """Commanded TCP / flange speed (mm/s) of the last cycle."""
        prev = tuple(a - v * self.dt for a, v in zip(self.cmd_q, self.cmd_v, strict=True))
        pt0, pf0 = self._tcp_and_flange(prev)
        pt1, pf1 = self._tcp_and_flange(self.cmd_q)
        return max(math.dist(pt0, pt1), math.dist(pf0, pf1)) / self.dt

    # ---- planning in the slack -----------------------------------------------------------------
    def _plan_in_slack(self, budget_end_ns: int | None) -> None:
        while self.planning:
            if budget_end_ns is not None and time.monotonic_ns() >= budget_end_ns:
                return
            p = self.planning[0]
            try:
                if p.gen is None:
                    p.q_start = self._plan_start()
                    p.gen = self._make_plan(p.cmd, p.q_start)
                next(p.gen)
            except StopIteration as stop:
                self.planning.popleft()
                self._planned(p, stop.value)
            except PathError as exc:
                self.planning.popleft()
                self._reply(p.cmd, ReplyKind.REJECTED, str(exc))
            except Exception as exc:  # a planner bug: refuse this motion, keep the cell alive
                self.planning.popleft()
                self._reply(p.cmd, ReplyKind.REJECTED,
                            f"internal planning error: {type(exc).__name__}: {exc}")
                self._event(Severity.ERROR, "planner_bug",
                            f"{p.cmd.type_name} {p.cmd.id}: {type(exc).__name__}: {exc}")

    def _plan_start(self) -> Joints:
        if self.plan_end_q is not None and (self.motion is not None or self.queue):
            return self.plan_end_q
        return self.cmd_q

    def _ctx(self) -> PlanContext:
        return PlanContext(self.robot, self.tool, self.mode is c.OperatingMode.MANUAL)

    def _make_plan(self, cmd: c.Command, q0: Joints) -> Generator[None, None, Any]:
        ctx = self._ctx()
        robot = self.robot
        if isinstance(cmd, c.Dwell):
            return _const(cmd.seconds)
        if isinstance(cmd, c.Home):
            return plan_movej(ctx, q0, robot.model.home_deg, cmd.speed_percent)
        if isinstance(cmd, c.MoveJ):
            if (cmd.joints_deg is None) == (cmd.pose is None):
                return _const(Rejection("MoveJ needs either joints or a pose"))
            if cmd.joints_deg is not None:
                return plan_movej(ctx, q0, cmd.joints_deg, cmd.speed_percent)
            target = self._ik_target(cmd.pose, q0, cmd.config)  # type: ignore[arg-type]
            if isinstance(target, Rejection):
                return _const(target)
            return plan_movej(ctx, q0, target, cmd.speed_percent)
        t0 = robot.forward(q0, self.tool)
        if isinstance(cmd, c.MoveL):
            path = LinePath(t0, robot.pose_to_matrix(cmd.pose))
        elif isinstance(cmd, c.MoveC):
            path = ArcPath(t0, robot.pose_to_matrix(cmd.via), robot.pose_to_matrix(cmd.pose))
        else:
            return _const(Rejection(f"cannot plan {cmd.type_name}"))
        return plan_cartesian(ctx, path, q0, cmd.speed_mm_s, cmd.orient_speed_deg_s)

    def _ik_target(self, pose: tuple[float, ...], q0: Joints,
                   config: tuple[str, str, str] | None) -> Joints | Rejection:
        robot = self.robot
        t = robot.pose_to_matrix(pose)
        if config is None:
            res = robot.inverse(t, near=q0, tool=self.tool)
            if not res.ok or res.q_deg is None:
                return Rejection(f"MoveJ target: {res.reason}")
            return tuple(float(v) for v in res.q_deg)
        sols = [s for s in robot.inverse_all(t, tool=self.tool, q4_hint_deg=q0[3])
                if s.in_range and s.config == tuple(config)]
        if not sols:
            return Rejection(f"MoveJ target: no in-range solution with configuration {config}")
        best = min(sols, key=lambda s: sum((a - b) ** 2 for a, b in zip(s.q, q0, strict=True)))
        return tuple(float(v) for v in best.q)

    def _planned(self, p: _Pending, plan: Any) -> None:
        cmd = p.cmd
        if isinstance(plan, Rejection):
            self._reply(cmd, ReplyKind.REJECTED, plan.reason)
            return
        tag = int(getattr(cmd, "tag", 0))
        motion: Motion
        if isinstance(plan, JointPlan):
            kind = "Home" if isinstance(cmd, c.Home) else "MoveJ"
            motion = JointLineMotion(cmd.id, plan, self.dt, tag, kind)
            end = plan.q1
        elif isinstance(plan, CartesianPlan):
            motion = CartesianMotion(cmd.id, plan, self.robot, self.tool, self.dt, tag)
            end = plan.q1
        else:
            motion = DwellMotion(cmd.id, float(plan), self.dt, tag)
            end = p.q_start if p.q_start is not None else self.cmd_q
        motion.set_override(self.override)
        self.queue.append((cmd, motion))
        self.plan_end_q = tuple(end)
        self._reply(cmd, ReplyKind.ACCEPTED)

    # ---- outputs: record and status -----------------------------------------------------
    def _record(self) -> None:
        aq = tuple(self.bus.plant_joints_deg()) if self._has_plant else self.act_q  # type: ignore[attr-defined]
        tag = self.motion.tag if self.motion is not None else 0
        self.recorder.add((self.t, *self.cmd_q, *aq, float(tag)))

    def _build_status(self) -> Status:
        robot = self.robot
        act_pose = matrix_to_pose(robot.forward_rows(self.act_q, self.tool), robot.convention)
        pose_frame = act_pose
        if self.frame_name in self.user_frames:
            fr = self.user_frames[self.frame_name]
            t_base = robot.pose_to_matrix(act_pose)
            from er50hmi.kinematics.frames import user_from_base

            pose_frame = robot.matrix_to_pose(user_from_base(t_base, fr))
        warnings = []
        sd = robot.singularity(self.cmd_q)
        thr = robot.model.singularity
        if sd.wrist_deg < thr.wrist_warn_deg:
            warnings.append(f"near the wrist singularity (J5 = {self.cmd_q[4]:.2f} deg)")
        if sd.elbow_deg < thr.elbow_warn_deg:
            warnings.append("near the elbow singularity (arm stretched)")
        if sd.shoulder_mm < thr.shoulder_warn_mm:
            warnings.append(f"near the shoulder singularity ({sd.shoulder_mm:.0f} mm "
                            "from the J1 axis)")
        for i in range(6):
            lo, hi = robot.model.min_deg[i], robot.model.max_deg[i]
            if min(self.cmd_q[i] - lo, hi - self.cmd_q[i]) < 2.0:
                warnings.append(f"J{i + 1} within 2 deg of its range limit")
        m = self.motion
        if m is not None and m.warning:
            warnings.append(m.warning)
        # Histogram percentiles (tens of µs) a few times a second; on simulated
        # time there is no lateness to report.
        snap = None
        if not self.cfg.sim_time and (self.cycles % 200 == 0 or not self.latest.cycle.cycles):
            snap = self.stats.summary()
        elif self.cfg.sim_time:
            cycle = replace(self.latest.cycle, cycles=self.cycles, sim_time=True,
                            period_us=self.dt * 1e6)
        cycle = self.latest.cycle if not self.cfg.sim_time else cycle
        if snap is not None:
            cycle = CycleInfo(
                period_us=float(snap["period_us"] or 0.0),
                lateness_p50_us=float(snap["lateness_p50_us"] or 0.0),
                lateness_p99_us=float(snap["lateness_p99_us"] or 0.0),
                lateness_max_us=float(snap["lateness_max_us"] or 0.0),
                exec_p99_us=float(snap["exec_p99_us"] or 0.0),
                overruns=int(snap["overruns"] or 0), skipped=int(snap["skipped"] or 0),
                cycles=int(snap["cycles"] or 0),
                realtime=self.cfg.realtime[0], realtime_message=self.cfg.realtime[1],
                sim_time=self.cfg.sim_time)
        active = m.kind if m is not None else ("EStop" if self.estop is not None else "")
        return Status(
            seq=self.seq, t_s=self.t, joints_deg=self.act_q, cmd_joints_deg=self.cmd_q,
            tcp_pose=tuple(act_pose), tcp_pose_frame=tuple(pose_frame),
            tcp_speed_mm_s=self._commanded_speed(), axis_states=tuple(self.axes),
            group_state=self.group,
            drive_states=tuple(s.value if s is not None else "unknown"
                               for s in self.drive_states),
            drive_errors=tuple(self.inp.error_code), powered=self.powered,
            estop_latched=self.estop_latched, stop_held=self.stop_held, paused=self.paused,
            mode=self.mode, speed_mode=self.speed_mode, override_percent=self.override * 100,
            frame=self.frame_name, tool=self.tool_name,
            frames=("base", "tool", *self.user_frames), tools=tuple(self.tools),
            lease_alive=self.lease_alive(), active_command=active,
            active_id=m.id if m is not None else 0, active_tag=m.tag if m is not None else 0,
            progress=m.progress if m is not None else 0.0,
            queued=len(self.queue) + len(self.planning), last_id=self.last_id,
            warnings=tuple(warnings), error=self.error or self.crashed,
            compensation=self.compensation,
            recording=self.recorder.path, cycle=cycle,
        )

    def _publish(self) -> None:
        self.seq += 1
        self.latest = self._build_status()
        self.port.publish(self.latest)


def _const(value: Any) -> Generator[None, None, Any]:
    return value
    yield  # pragma: no cover - makes this a generator
