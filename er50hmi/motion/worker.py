"""The motion worker: the fixed-period cycle that owns the robot, and the command dispatch.

Each cycle:

    commands -> safety inputs -> faults and watchdogs -> power / reset / shutdown progress ->
    trajectory step -> safety monitor -> write setpoints -> bus exchange ->
    record -> publish status -> plan in the slack.

The concerns live beside it: the drives (``drives``: CiA 402 sequencing,
feedback, setpoints, faults), the safety monitor (``safety``), the watchdogs
(``watchdog``: lease, heartbeat, parent), the tool and user frames
(``frameset``), jog setup (``jogs``), planning (``scheduler``), the status
snapshot (``status_builder``) and the PLCopen tables (``plcopen``). This
module holds the PLCopen group state, the motion in progress and the stops.

Nothing stops the cycle without braking: an exception anywhere in a cycle
(a handler, a motion's step, a planner, the recorder, the status publish)
becomes a braking error stop (category 1 ramp, then the drives are disabled)
with the traceback in an event, and the worker keeps answering commands in
GroupErrorStop until Reset. Controlword 0 without a ramp is sent only when
braking itself fails.

The worker knows nothing of Qt or of its transport: it takes commands from a
:class:`Port` and gives replies, events and status snapshots back to it. The
same code runs on a real-time grid (``Ticker``) or on simulated time.
"""

from __future__ import annotations

import contextlib
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from er50hmi.fieldbus.bus import DriveBus
from er50hmi.fieldbus.cia402 import Wish
from er50hmi.kinematics.robot import Robot
from er50hmi.motion import commands as c
from er50hmi.motion import guards
from er50hmi.motion.drives import (
    DriveSet,
    OpOutcome,
    PowerOp,
    ResetOp,
)
from er50hmi.motion.frameset import FrameSet
from er50hmi.motion.handlers import CommandHandlers, ShutdownOp, Waiter
from er50hmi.motion.motions import EStopRamp, Motion
from er50hmi.motion.plcopen import (
    IllegalTransition,
    MotionEvent,
    axis_next,
    group_next,
    illegal_reason,
)
from er50hmi.motion.recorder import Recorder
from er50hmi.motion.rt import CycleStats, GcGuard, Ticker
from er50hmi.motion.safety import SafetyMonitor
from er50hmi.motion.safety_inputs import (
    CHAIN_OPEN,
    ENABLING_MIDDLE,
    ENABLING_PANIC,
    SafetyInputMap,
    SafetyInputs,
)
from er50hmi.motion.samples import SampleRing, capacity_for
from er50hmi.motion.scheduler import PlannerBug, PlanScheduler
from er50hmi.motion.speeds import MANUAL_PLAN_SHARE
from er50hmi.motion.status import (
    AxisState,
    ErrorKind,
    Event,
    EventCode,
    GroupState,
    PauseReason,
    Reply,
    ReplyKind,
    Severity,
    Status,
)
from er50hmi.motion.status_builder import build_status
from er50hmi.motion.stopword import StopWatch, StopWord
from er50hmi.motion.watchdog import HEARTBEAT_TIMEOUT_S, Watchdogs

Joints = tuple[float, ...]

# After an emergency stop ramp: the longest wait for the servos to settle.
ESTOP_SETTLE_S = 0.2
# A motion planned from joints farther than this from the commanded ones cannot start.
START_MISMATCH_DEG = 1e-6
# Slack work may use this share of the period after the deadline.
SLACK_SHARE = 0.6
# On simulated time, write the recording every this many rows.
SIM_FLUSH_ROWS = 500
# In real time, format at most this many recording rows in one cycle's slack.
RT_FLUSH_ROWS = 100
# Garbage collection: gen 0 when this many objects wait; gen 1 every N cycles in
# the slack; a full pass at standstill every M cycles (gen 2 holds only what
# survived since the setup was frozen, so the pass is short).
GC_MIN_PENDING = 200
GC_GEN1_EVERY = 500
GC_FULL_EVERY = 15000
# Samples reach the ring in batches of this many cycles (64 ms at 2 ms): one
# vectorised FK for all costs about what two scalar ones do, per batch. On
# simulated time nobody watches live: larger batches, flushed whenever it idles.
SAMPLE_BATCH = 32
SAMPLE_BATCH_SIM = 512
# The same internal error is reported again at most this often (s of worker time).
INTERNAL_REPEAT_S = 1.0
# The bus's own diagnostics (EtherCAT AL codes, emergencies) are polled this often.
BUS_MESSAGES_PERIOD_S = 0.1
_BRAKING_DISABLES = (ErrorKind.EMERGENCY_STOP, ErrorKind.INTERNAL)
# The enabling device lets MANUAL motion go on: not mapped, or in its middle position.
_ENABLED = ("", ENABLING_MIDDLE)
_STOP_KINDS = (GroupState.STANDBY, GroupState.MOVING, GroupState.HOMING, GroupState.STOPPING)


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
    heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S
    realtime: tuple[bool, str] = (False, "not requested")
    # Busy-wait this long before each deadline (see rt.Ticker); 0 = sleep all the way.
    spin_s: float = 0.0
    mode: c.OperatingMode = c.OperatingMode.MANUAL
    # Which digital inputs carry the E-stop chain, the enabling device, the mode key.
    safety_inputs: SafetyInputMap = field(default_factory=SafetyInputMap)


class MotionWorker(CommandHandlers, threading.Thread):
    """The cycle thread. Start it, send commands through its port, stop with Shutdown."""

    def __init__(self, robot: Robot, bus: DriveBus, port: Port, config: WorkerConfig,
                 samples: SampleRing | None = None, stops: StopWatch | None = None) -> None:
        super().__init__(name="er50-motion-worker", daemon=True)
        if not 0.001 <= config.period_s <= 0.008:
            raise ValueError(f"cycle period {config.period_s * 1e3:g} ms is outside 1..8 ms")
        self.robot = robot
        self.dof = robot.dof
        self.port = port
        self.cfg = config
        self.dt = config.period_s
        self.stats = CycleStats(config.period_s)
        self.t = 0.0
        self.cycles = 0
        self.seq = 0
        self.running = True
        self.crashed = ""
        self.drives = DriveSet(robot, bus)
        self.safety = SafetyMonitor(robot, self.dt)
        self.watch = Watchdogs(config.heartbeat, config.heartbeat_timeout_s)
        self.frames = FrameSet(robot)
        self.plans = PlanScheduler(robot, self.dt, self._emit)
        self.plans.read_inputs = self._digital_in
        self.recorder = Recorder(lambda q: robot.poses_batch(q, self.frames.tool),
                                 clock=lambda: self.t)
        self.samples = samples if samples is not None else SampleRing(
            capacity_for(config.period_s))
        self._prev_cmd_tcp: np.ndarray | None = None
        # Sample rows wait here (t, mono, cmd q, act q, lateness, tag) for one batch FK.
        batch = SAMPLE_BATCH_SIM if config.sim_time else SAMPLE_BATCH
        self._stage = np.empty((batch, 4 + 2 * self.dof))
        self._staged = 0
        self.stops = stops if stops is not None else StopWatch(StopWord().buf)
        # commanded joints and their per-cycle velocity
        self.cmd_q: Joints = (0.0,) * self.dof
        self.cmd_v: list[float] = [0.0] * self.dof
        # PLCopen state, mode and the stops
        self.group = GroupState.DISABLED
        self.axes = [AxisState.DISABLED] * self.dof
        self.mode = config.mode
        self.speed_mode = c.SpeedMode.SLOW
        self.override = 1.0
        self.error = ""
        self.error_kind = ErrorKind.NONE
        self.brake: EStopRamp | None = None      # category 1 ramp of an e-stop or error stop
        self.disable_after_brake = False
        self.disable_at: float | None = None     # drives off at this time (servos settled)
        self.estop_latched = False
        self.stop_held = False
        self.paused = False
        self.pause_reason = PauseReason.NONE
        self.motion: Motion | None = None
        self.last_id = 0
        # operations in progress
        self.power_op: PowerOp | None = None
        self.reset_op: ResetOp | None = None
        # The bus's own diagnostics are collected about ten times a second.
        self._bus_messages_every = max(1, round(BUS_MESSAGES_PERIOD_S / self.dt))
        self.shutdown_op: ShutdownOp | None = None
        self.stop_waiters: list[Waiter] = []
        self.pause_waiters: list[Waiter] = []
        # The safety inputs as last decoded ("" / None: not mapped).
        self.safety_in = SafetyInputs(config.safety_inputs)
        self.estop_chain = ""
        self.enabling = ""
        self.mode_key: c.OperatingMode | None = None
        self._seen_di = -1
        self.latest: Status = Status()
        self._outgoing: list[Reply | Event] = []
        self._last_internal: tuple[str, float] = ("", -1e9)
        self._handlers: dict[type, Callable[[Any], None]] = {
            cls: getattr(self, "_on_" + cls.__name__)
            for cls in c.Command.__subclasses__() if hasattr(self, "_on_" + cls.__name__)}

    def use_safety_inputs(self, mapping: SafetyInputMap) -> None:
        """Map the safety inputs (before :meth:`start`; raises ValueError naming a bad
        channel). The cell normally passes them in ``WorkerConfig.safety_inputs``."""
        self.safety_in = SafetyInputs(mapping)
        self._seen_di = -1

    def _digital_in(self) -> int:
        return self.drives.inp.digital_in

    @property
    def bus(self) -> DriveBus:
        """The drive bus (the simulated cell's plant, for tests and the soak)."""
        return self.drives.bus

    # ---- outgoing ------------------------------------------------------------------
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

    def _reject(self, cmd: c.Command, verdict: guards.Verdict | str) -> None:
        reason = verdict if isinstance(verdict, str) else verdict.reason
        self._reply(cmd, ReplyKind.REJECTED, reason)

    def _event(self, severity: Severity, code: EventCode, message: str) -> None:
        self._emit(Event(self.t, severity, code, message))

    # ---- PLCopen ----------------------------------------------------------------------
    def _group_event(self, ev: MotionEvent, jog_axis: int | None = None) -> None:
        """Apply a PLCopen event to the group and its axes.

        An event with no transition is a controller bug: :class:`IllegalTransition`
        (reported and answered with a braking error stop by :meth:`_guarded`)."""
        nxt = group_next(self.group, ev)
        if nxt is None:
            raise IllegalTransition(f"PLCopen group: {illegal_reason(self.group, ev)}")
        axes = []
        for i in range(self.dof):
            aev = ev
            if ev is MotionEvent.JOG and jog_axis is not None and i != jog_axis:
                aev = MotionEvent.DONE
            a = axis_next(self.axes[i], aev)
            if a is None:
                raise IllegalTransition(f"PLCopen axis A{i + 1}: {aev.value} is not allowed "
                                        f"in {self.axes[i].value}")
            axes.append(a)
        self.group = nxt
        self.axes = axes

    def _pause(self, why: PauseReason) -> None:
        """Paused on the path until an explicit Resume; the first reason stays."""
        if not self.paused:
            self.pause_reason = why
        self.paused = True

    def _lease_alive(self) -> bool:
        """The hold-to-run lease lives and, where one is mapped, the enabling device
        is in its middle position: MANUAL motion may go on."""
        return self.watch.lease_alive(self.t) and self.enabling in _ENABLED

    def _needs_lease(self) -> str:
        if self.mode is c.OperatingMode.MANUAL and not self._lease_alive():
            if self.enabling not in _ENABLED:
                return (f"MANUAL mode: hold the {self.safety_in.describe('enabling')} in its "
                        f"middle position (it is {self.enabling})")
            return "MANUAL mode: hold the enabling (hold-to-run) button"
        return ""

    def _released_text(self) -> str:
        if self.enabling not in _ENABLED:
            return f"enabling device {self.enabling}"
        return "hold-to-run released"

    def _manual_cap(self) -> float | None:
        if self.mode is c.OperatingMode.MANUAL:
            return self.robot.model.manual_tcp_speed_max_mm_s * MANUAL_PLAN_SHARE
        return None

    # ---- the cycle ------------------------------------------------------------------
    def run(self) -> None:
        try:
            self._run()
        except Exception as exc:  # the loop itself failed: the last resort
            self.crashed = f"motion worker crashed: {exc!r}"
            self._event(Severity.ERROR, EventCode.WORKER_CRASH,
                        self.crashed + "\n" + traceback.format_exc())
            with contextlib.suppress(Exception):
                self.drives.disable_now()
                self.drives.exchange(self.dt)
            self.latest = replace(self.latest, error=self.crashed)
            try:
                self.port.publish(self.latest)
            finally:
                self._flush_outgoing()
        finally:
            with contextlib.suppress(Exception):
                self._commit_samples()
            try:
                self.recorder.stop()
            finally:
                self.drives.bus.close()

    def _run(self) -> None:
        self.drives.open()
        self.cmd_q = self.drives.act_q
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
                    direct = self.stops.poll()
                    cmds = self.port.poll()
                else:
                    direct = self.stops.poll()
                    if self._idle():
                        self._commit_samples()  # nothing moves: readers get every cycle
                        cmds = self.port.wait(0.05)
                    else:
                        cmds = self.port.poll()
                    self.stats.cycles += 1
                # Stops first, each once: from the stop word, or from the queue if
                # the word was overwritten before this cycle saw it.
                cmds = direct + [cmd for cmd in cmds if self.stops.take(cmd)]
                self.t += self.dt
                self.cycles += 1
                if not self._guarded("cycle", self._cycle, cmds):
                    self._brake_only()
                self._guarded("bus exchange", self.drives.exchange, self.dt)
                self._after_cycle(ticker)
                self._collect_garbage(gc_guard, ticker)
        finally:
            gc_guard.disarm()

    def _guarded(self, where: str, fn: Callable[..., None], *args: Any) -> bool:
        """Run one part of the cycle; an exception becomes a braking error stop."""
        try:
            fn(*args)
        except PlannerBug as exc:
            self._internal_error("the planner", exc.original)
            return False
        except IllegalTransition as exc:
            self._event(Severity.ERROR, EventCode.ILLEGAL_TRANSITION, str(exc))
            self._internal_error(where, exc)
            return False
        except Exception as exc:
            self._internal_error(where, exc)
            return False
        return True

    def _internal_error(self, where: str, exc: BaseException) -> None:
        text = f"internal error in {where}: {type(exc).__name__}: {exc}"
        self.disable_after_brake = True
        last, at = self._last_internal
        if text != last or self.t - at >= INTERNAL_REPEAT_S:
            self._last_internal = (text, self.t)
            self._event(Severity.ERROR, EventCode.INTERNAL_ERROR,
                        text + "\n" + "".join(traceback.format_exception(exc)))
        try:
            self._error_stop(ErrorKind.INTERNAL, text)
        except Exception:
            self._brake_impossible()

    def _brake_only(self) -> None:
        """The cycle failed: still brake this cycle, or cut the drives if even that fails."""
        try:
            if self.brake is None and self.disable_at is None and self.drives.powered:
                self.brake = EStopRamp(self.robot, self.cmd_q, self.cmd_v, self.dt)
            q_prev = self.cmd_q
            q = self._brake_step(q_prev)
            self._set_command(q_prev, self.drives.hold_disabled(q))
            self.drives.write(self.cmd_q)
        except Exception:
            self._brake_impossible()

    def _brake_impossible(self) -> None:
        self.brake = None
        self.disable_at = None
        self.drives.disable_now()

    def _idle(self) -> bool:
        """Simulated time only: nothing moves, nothing waits on time."""
        return (self.motion is None and not self.plans.busy and self.brake is None
                and self.disable_at is None and self.power_op is None
                and self.reset_op is None and not self.stop_waiters
                and not self.pause_waiters and self.shutdown_op is None
                and all(v == 0.0 for v in self.cmd_v)
                and self.drives.settled(self.cmd_q))

    def _cycle(self, cmds: list[c.Command]) -> None:
        for cmd in cmds:
            # A failing handler brakes the robot; the other commands still get answers.
            self._guarded(f"the {type(cmd).__name__} command", self._dispatch, cmd)
        self._check_safety_inputs()
        self._check_faults()
        self._check_watchdogs()
        self._progress_power()
        self._progress_reset()
        self._progress_shutdown()
        q_prev = self.cmd_q
        q = self.drives.hold_disabled(self._motion_target(q_prev))
        q = self._monitor(q_prev, q)
        self._set_command(q_prev, q)
        self.drives.write(self.cmd_q)

    def _set_command(self, q_prev: Joints, q: Joints) -> None:
        dt = self.dt
        self.cmd_v = [(b - a) / dt for a, b in zip(q_prev, q, strict=True)]
        self.cmd_q = q

    def _after_cycle(self, ticker: Ticker | None) -> None:
        """Record, publish, answer, then the slack work; each part on its own, so a
        failing publish does not hold back the events that say why."""
        self._guarded("the recorder and the sample ring", self._record, ticker)
        if self.cycles % self.cfg.publish_every == 0 or self._outgoing:
            self._guarded("the status publish", self._publish)
        if self.cycles % self._bus_messages_every == 0:
            self._guarded("the bus diagnostics", self._bus_messages)
        self._guarded("the event channel", self._flush_outgoing)
        # Slack work: planning and CSV formatting, only with time to spare.
        budget_end = None
        if ticker is not None:
            budget_end = ticker.deadline_ns + int(ticker.period_ns * SLACK_SHARE)
        self._guarded("the planner", self._plan, budget_end)
        self._guarded("the recorder", self._write_recording, ticker, budget_end)

    def _bus_messages(self) -> None:
        """The bus's diagnostics (AL status codes, CoE emergencies) into the event list."""
        for text in self.drives.take_bus_messages():
            self._event(Severity.WARNING, EventCode.BUS, text)

    def _record(self, ticker: Ticker | None) -> None:
        """This cycle into the recorder (CSV stream, ring) and into the sample ring's
        staging rows; every few cycles the TCP poses of the staged rows are computed in
        one batch and the records go to the ring."""
        act_q = self.drives.plant_joints()
        tag = self.motion.tag if self.motion is not None else 0
        if self.recorder.streaming or (self.cycles % self.cfg.publish_every == 0):
            self.recorder.add((self.t, *self.cmd_q, *act_q, float(tag)))
        late_us = 0.0
        if ticker is not None:
            late_us = max(0.0, (ticker.last_wake_ns - ticker.deadline_ns) / 1000.0)
        k = self._staged
        self._stage[k] = (self.t, time.monotonic(), *self.cmd_q, *act_q, late_us, float(tag))
        self._staged = k + 1
        if self._staged >= len(self._stage):
            self._commit_samples()

    def _commit_samples(self) -> None:
        n = self._staged
        if n == 0:
            return
        raw = self._stage[:n]
        self._staged = 0
        dof = self.dof
        cmd_q, act_q = raw[:, 2:2 + dof], raw[:, 2 + dof:2 + 2 * dof]
        tool = self.frames.tool
        both = self.robot.poses_batch(np.vstack((cmd_q, act_q)), tool)
        cmd_tcp, act_tcp = both[:n], both[n:]
        prev = self._prev_cmd_tcp if self._prev_cmd_tcp is not None else cmd_tcp[0, :3]
        path = np.vstack((prev, cmd_tcp[:, :3]))
        speed = np.linalg.norm(np.diff(path, axis=0), axis=1) / self.dt
        self._prev_cmd_tcp = cmd_tcp[-1, :3].copy()
        self.samples.write_many(np.hstack((
            raw[:, :2], cmd_q, act_q, cmd_tcp, act_tcp, speed[:, None], cmd_q - act_q,
            raw[:, 2 + 2 * dof:])))

    def _plan(self, budget_end_ns: int | None) -> None:
        self.plans.plan_in_slack(budget_end_ns, cmd_q=self.cmd_q,
                                 active=self.motion is not None, tool=self.frames.tool,
                                 manual=self.mode is c.OperatingMode.MANUAL,
                                 override=self.override)

    def _write_recording(self, ticker: Ticker | None, budget_end_ns: int | None) -> None:
        rec = self.recorder
        if rec.streaming:
            if ticker is None:
                if rec.pending >= SIM_FLUSH_ROWS:
                    rec.flush()
            elif time.monotonic_ns() < (budget_end_ns or 0):
                rec.flush(max_rows=RT_FLUSH_ROWS)
        failed = rec.take_error()
        if failed:
            self._event(Severity.ERROR, EventCode.RECORDING, failed)

    def _collect_garbage(self, gc_guard: GcGuard, ticker: Ticker | None) -> None:
        gc_guard.collect_young(min_pending=GC_MIN_PENDING)
        in_slack = ticker is None or time.monotonic_ns() < (
            ticker.deadline_ns + int(ticker.period_ns * SLACK_SHARE))
        if self.cycles % GC_GEN1_EVERY == 0 and in_slack:
            gc_guard.collect_young(generation=1)
        if (self.cycles % GC_FULL_EVERY == 0 and self.motion is None and self.brake is None
                and not self.plans.busy):
            gc_guard.collect_full()

    # ---- commands ---------------------------------------------------------------------
    def _dispatch(self, cmd: object) -> None:
        if not isinstance(cmd, c.Command):
            self._event(Severity.ERROR, EventCode.BAD_COMMAND, f"not a command: {cmd!r}"[:200])
            return
        bad_id = c.check_id(cmd)
        if bad_id:
            # No reply can be addressed to it: say so where an operator looks.
            self._event(Severity.ERROR, EventCode.BAD_COMMAND, bad_id)
            return
        handler = self._handlers.get(type(cmd))
        if handler is None:
            self._reply(cmd, ReplyKind.REJECTED, f"unknown command {cmd.type_name}")
            return
        if not isinstance(cmd, c.Heartbeat | c.HoldToRun):
            self.last_id = cmd.id
        malformed = c.validate(cmd)
        if malformed:
            self._reply(cmd, ReplyKind.REJECTED, malformed)
            return
        try:
            handler(cmd)
        except Exception:
            self._reply(cmd, ReplyKind.REJECTED,
                        f"internal error while handling {cmd.type_name}: the robot is braking")
            raise

    # ---- operations in progress -----------------------------------------------------------
    def _progress_shutdown(self) -> None:
        op = self.shutdown_op
        if op is None or self.brake is not None:
            return
        self.drives.wish = Wish.DISABLED
        if self.t > op.deadline_s or not self.drives.any_enabled:
            self._emit(Reply(op.id, ReplyKind.DONE, "", "Shutdown"))
            self.running = False

    def _progress_power(self) -> None:
        op = self.power_op
        if op is None:
            return
        outcome, why = self.drives.power_outcome(op, self.t)
        if outcome is OpOutcome.PENDING:
            return
        self.power_op = None
        if outcome is OpOutcome.DONE and op.on:
            self.cmd_q = self.drives.act_q
            self._group_event(MotionEvent.POWER_ON)
        self._emit(Reply(op.id, ReplyKind.DONE if outcome is OpOutcome.DONE
                         else ReplyKind.FAILED, why, "Power"))

    def _progress_reset(self) -> None:
        op = self.reset_op
        if op is None:
            return
        outcome, why = self.drives.reset_outcome(op, self.t)
        if outcome is OpOutcome.PENDING:
            return
        self.reset_op = None
        self.drives.fault_reset = False
        if outcome is OpOutcome.DONE and self.estop_chain == CHAIN_OPEN:
            # The chain opened while the drives were being reset: the latch stays.
            outcome, why = OpOutcome.FAILED, ("reset failed: the emergency stop chain "
                                              "opened during the reset")
        if outcome is OpOutcome.FAILED:
            self._emit(Reply(op.id, ReplyKind.FAILED, why, "Reset"))
            return
        self.estop_latched = False
        self.brake = None
        self.error = ""
        self.error_kind = ErrorKind.NONE
        powered = self.drives.powered
        if powered:
            self._group_event(MotionEvent.RESET_POWERED)
        else:
            self.drives.wish = Wish.DISABLED
            self._group_event(MotionEvent.RESET_UNPOWERED if self.group is GroupState.ERROR_STOP
                              else MotionEvent.POWER_OFF)
        # A reset never moves: the setpoint is where the robot is.
        self.cmd_q = self.drives.act_q
        self._emit(Reply(op.id, ReplyKind.DONE, "", "Reset"))
        self._event(Severity.INFO, EventCode.RESET,
                    "error reset: " + ("robot at standstill" if powered else "drives disabled"))

    # ---- aborting and stopping ----------------------------------------------------------------
    def _abort_all(self, reason: str, keep_active: bool) -> None:
        """Reject what is being planned, fail what is queued, halt the active motion."""
        self.plans.abort(reason)
        self.paused = False
        if self.motion is not None:
            self.motion.halt()
            self.motion.abort_reason = reason
            if not keep_active:
                self._finish_motion(failed=reason)

    def _error_stop(self, kind: ErrorKind, reason: str) -> None:
        """GroupErrorStop: abort everything and brake (category 1 ramp).

        The emergency stop latches and disables the drives once braked; so does
        an internal error (the controller's state is not to be trusted)."""
        estop = kind is ErrorKind.EMERGENCY_STOP
        if estop:
            first = not self.estop_latched
            self.estop_latched = True
            self.stop_held = False
        elif self.group is GroupState.ERROR_STOP and self.error:
            return
        self.error = reason
        self.error_kind = kind
        self.disable_after_brake = self.disable_after_brake or kind in _BRAKING_DISABLES
        if self.motion is not None:
            self._finish_motion(failed=reason, transition=False)
        self._abort_all(reason, keep_active=False)
        self.brake = EStopRamp(self.robot, self.cmd_q, self.cmd_v, self.dt)
        if self.group is not GroupState.ERROR_STOP:
            self._group_event(MotionEvent.ERROR)
        if estop:
            if first:
                self._event(Severity.ERROR, EventCode.ESTOP,
                            f"{reason}: braking, drives will be disabled")
        else:
            self._event(Severity.ERROR, EventCode.ERROR_STOP, reason)

    def _finish_motion(self, failed: str = "", transition: bool = True) -> None:
        m = self.motion
        if m is None:
            return
        self.motion = None
        if failed:
            self._emit(Reply(m.id, ReplyKind.FAILED, failed, m.kind))
        else:
            self._emit(Reply(m.id, ReplyKind.DONE, m.warning, m.kind))
            if m.warning:
                self._event(Severity.WARNING, EventCode.MOTION, m.warning)
        if transition and not self.plans.queue:
            self._group_event(MotionEvent.DONE)

    # ---- monitors ------------------------------------------------------------------------
    def _check_faults(self) -> None:
        d = self.drives
        expect_powered = self.group in _STOP_KINDS and self.power_op is None
        fault = d.fault(expect_powered)
        if fault is None:
            return
        if (fault.kind is ErrorKind.COMM_LOSS and d.wish is Wish.DISABLED
                and self.group is GroupState.DISABLED):
            return  # nothing is on: nothing to stop
        self._error_stop(fault.kind, fault.message)

    def _check_safety_inputs(self) -> None:
        """Act on a change of the mapped safety inputs (nothing to do when none is
        mapped or the inputs did not change: a compare per cycle)."""
        si = self.safety_in
        if not si.any_mapped:
            return
        di = self.drives.inp.digital_in
        if di == self._seen_di:
            return
        self._seen_di = di
        chain = si.chain(di)
        if chain != self.estop_chain:
            was = self.estop_chain
            self.estop_chain = chain
            if chain == CHAIN_OPEN:
                # The same category-1 stop as the button, latched until Reset.
                self._error_stop(ErrorKind.EMERGENCY_STOP,
                                 f"emergency stop: the {si.describe('estop_chain')} is open")
            elif was:
                self._event(Severity.INFO, EventCode.SAFETY_INPUT,
                            f"the {si.describe('estop_chain')} is closed again: reset to go on")
        enabling = si.enabling(di)
        if enabling != self.enabling:
            self.enabling = enabling
            manual = self.mode is c.OperatingMode.MANUAL
            if (enabling == ENABLING_PANIC and manual
                    and (self.motion is not None or self.plans.busy)):
                self._error_stop(ErrorKind.SAFETY_INPUT,
                                 f"the {si.describe('enabling')} was pushed through (panic "
                                 "position): stopped")
            elif manual:
                self._event(Severity.INFO, EventCode.SAFETY_INPUT,
                            f"{si.describe('enabling')}: {enabling}")
        key = si.mode_key(di)
        self.mode_key = key
        if key is not None and key is not self.mode:
            if self.motion is not None or self.plans.busy:
                self._error_stop(ErrorKind.SAFETY_INPUT,
                                 f"the {si.describe('mode_key')} was turned to {key.value} "
                                 "while the robot moved: stopped")
            self.mode = key
            self.watch.drop_lease()
            self._event(Severity.INFO, EventCode.MODE,
                        f"operating mode {key.value} (set by the {si.describe('mode_key')})")

    def _check_watchdogs(self) -> None:
        m = self.motion
        lease_alive = self._lease_alive()
        if m is not None and m.continuous and not lease_alive:
            if not m.released:
                m.release()
                self._event(Severity.WARNING, EventCode.LEASE,
                            f"{self._released_text()}: jog stopping")
        elif (m is not None and self.mode is c.OperatingMode.MANUAL and not lease_alive
              and not m.halted):
            m.halt()
            self._pause(PauseReason.LEASE)
            self._event(Severity.WARNING, EventCode.LEASE,
                        f"{self._released_text()}: motion paused on its path (resume to "
                        "continue)")
        if self.watch.client_newly_lost():
            # The client stopped watching: MANUAL as a lease lapse, AUTOMATIC a pause
            # on the path (category 2) that only an explicit Resume ends.
            self.watch.drop_lease()
            if m is not None and m.continuous:
                m.release()
            elif m is not None or self.plans.queue:
                if m is not None:
                    m.halt()
                self._pause(PauseReason.HEARTBEAT)
            self._event(Severity.ERROR, EventCode.CLIENT_LOST,
                        "client heartbeat lost: motion stopped on its path "
                        "(Resume to continue)")
        if self.watch.client_gone():
            # The client process is gone for good: stop on the path, disable, leave.
            if self.plans.busy or (self.motion is not None and not self.motion.abort_reason):
                self._abort_all("the client process is gone", keep_active=True)
            elif self.motion is None and self.brake is None:
                self.drives.wish = Wish.DISABLED
                if not self.drives.any_enabled:
                    self.running = False

    def _monitor(self, q_prev: Joints, q: Joints) -> Joints:
        """Last line of defence: ranges, joint speeds, the MANUAL speed cap."""
        if not self.drives.powered:
            self.safety.restart_speed_watch()
            return q
        bad = self.safety.check(q_prev, q, braking=self.brake is not None,
                                manual=self.mode is c.OperatingMode.MANUAL,
                                tool=self.frames.tool)
        if bad is None:
            return q
        self._error_stop(bad.kind, bad.message)
        return bad.safe_q

    # ---- motion -----------------------------------------------------------------------------
    def _brake_step(self, q_prev: Joints) -> Joints:
        """One cycle of the braking ramp, then (category 1) the drives go off."""
        if self.brake is not None:
            q = self.brake.step()
            if self.brake.standstill:
                self.brake = None
                if self.disable_after_brake:
                    # Disable once the servos have caught up with the stopped
                    # setpoint, so the axes do not jump back to a lagging position.
                    self.disable_at = self.t + ESTOP_SETTLE_S
            return q
        if self.disable_at is not None:
            settled = max(abs(a - b) for a, b in zip(self.drives.act_q, q_prev, strict=True))
            if (settled < self.drives.settle_tol_deg or self.t >= self.disable_at
                    or not self.drives.powered):
                self.disable_at = None
                self.disable_after_brake = False
                self.drives.wish = Wish.DISABLED
        return q_prev

    def _motion_target(self, q_prev: Joints) -> Joints:
        if self.brake is not None or self.disable_at is not None:
            return self._brake_step(q_prev)
        if not self.drives.powered:
            # Enabled axes hold their setpoint (a healthy axis beside a faulted one must
            # not creep back by its following lag); the others follow their actual
            # position (``drives.hold_disabled``), so the next enable starts there.
            return q_prev
        m = self.motion
        if m is None and self.plans.queue and not self.paused:
            m = self._start_next(q_prev)
            if m is None:
                return q_prev
        if m is None:
            self._answer_stops()
            return q_prev
        q = m.step(q_prev)
        if m.failed:
            self._error_stop(ErrorKind.MOTION, m.failed)
            return q_prev
        if m.timed_out and not m.abort_reason:
            # A wait that ran out: not an error stop; what is queued behind it ends too.
            self._abort_all(m.timed_out, keep_active=True)
        if m.abort_reason and m.standstill:
            self._finish_motion(failed=m.abort_reason)
        elif m.done:
            self._finish_motion()
        self._answer_stops(moved=q != q_prev)
        return q

    def _start_next(self, q_prev: Joints) -> Motion | None:
        nxt = self.plans.pop_next()
        if nxt is None:
            return None
        m = nxt.motion
        q0 = m.start_q
        if q0 is not None and max(abs(a - b) for a, b in zip(q0, q_prev, strict=True)
                                  ) > START_MISMATCH_DEG:
            # Never a jump: the robot is no longer where this motion was planned from.
            self._reply(nxt.cmd, ReplyKind.FAILED, "the robot moved since this motion was "
                                                   "planned; send it again")
            self._abort_all("an earlier motion could not start", keep_active=False)
            self._group_event(MotionEvent.DONE)
            return None
        self.motion = m
        m.set_override(self.override)
        ev = MotionEvent.HOME if isinstance(nxt.cmd, c.Home) else MotionEvent.MOVE
        if self.group is GroupState.MOVING and ev is MotionEvent.HOME:
            ev = MotionEvent.MOVE
        self._group_event(ev)
        return m

    def _answer_stops(self, moved: bool = False) -> None:
        """Stop, Abort and Pause are done once the robot stands still: the motion's
        ramp is at rest and this cycle's setpoint did not move (``moved``)."""
        m = self.motion
        still = (m is None or m.standstill) and not moved
        if still:
            for w in (*self.stop_waiters, *self.pause_waiters):
                self._emit(Reply(w.id, ReplyKind.DONE, "", w.command))
            self.stop_waiters.clear()
            self.pause_waiters.clear()
        if (self.group is GroupState.STOPPING and not self.stop_held and m is None
                and not self.plans.queue):
            self._group_event(MotionEvent.STOP_RELEASED)

    # ---- status -------------------------------------------------------------------------------
    def _status_now(self) -> Status:
        """A snapshot for the guards (not published)."""
        return build_status(self)

    def _publish(self) -> None:
        self.seq += 1
        self.latest = build_status(self)
        self.port.publish(self.latest)
