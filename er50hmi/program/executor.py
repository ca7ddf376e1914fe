"""The program executor: runs a compiled program on a :class:`Cell`.

Owns the program's run state machine (Idle, Running, Paused, Stepping,
Stopped, Error; one transition table), the verdicts of its controls, the
breakpoints, and the translation of steps into motion commands. It runs in
its own thread and talks to the worker only through the Cell API; ``Wait``
becomes a ``Dwell`` in the worker's queue, so it runs on the worker's clock
(simulated time works). ``WaitDI`` becomes a ``WaitInput`` in the same queue
(the worker's clock, and Pause, Stop and the E-stop act on it as on a motion);
``SetDO`` a ``SetOutput`` sent once the statement before it is done.

Decisions (docs/language.md, "3a. Running a program"):

- Every control (``run``, ``step``, ``pause``, ``resume``, ``stop``,
  ``run_from``, ``reset``) answers a :class:`~er50hmi.motion.guards.Verdict`
  from the transition table (and, for those that move the robot, from the
  cell's state and the hold-to-run lease in MANUAL); ``can_*`` says the same
  without acting. A refused control changes nothing. No control waits for the
  worker: it sends its command and the executor's thread handles the reply.
- The callbacks (``on_change``, ``on_step``, ``on_notice``) are called only by
  the executor's thread and never with its lock held, so they may call back
  into the executor. One that raises stops the program in Error, naming it.
- The worker can pause a motion by itself (the hold-to-run lease lapsed in
  MANUAL, the client's heartbeat was lost, a Pause sent by anyone): the
  executor shows that as Paused, and ``resume()`` continues from there.
- A MoveL / MoveC whose start is not where the robot stands is *approached*
  first with a MoveJ to the statement's taught start joints (at
  ``APPROACH_SPEED_PERCENT``), announced through ``on_notice`` (and as the
  status message) before it moves; the straight or circular move itself always
  starts from its taught start. ``run_from(line)`` starts at that line's
  statement the same way, with fresh Jump counters.
- Pause stops on the path and Resume continues along it. Stop ends the motion
  on the path; a later Run resumes the interrupted statement *on its path*
  (the rest of the line, the rest of the arc through a point of the remaining
  arc), never with a surprise straight move. If the robot was moved away from
  the stop point meanwhile, Run refuses and says so; "run from the start"
  begins again at the first statement.
- A runtime fault (a rejected or failed motion) stops the program in Error
  and reports the line.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from er50hmi.motion import commands as mc
from er50hmi.motion import guards
from er50hmi.motion.cell import Cell
from er50hmi.motion.guards import Verdict
from er50hmi.motion.path import ArcPath
from er50hmi.motion.status import (
    Event,
    EventCode,
    GroupState,
    Reply,
    ReplyKind,
    Status,
)
from er50hmi.program.model import Jump, MoveC, MoveJ, MoveL, Program, SetDO, Wait, WaitDI

APPROACH_SPEED_PERCENT = 10.0
# The robot counts as standing at a statement's start within these.
AT_START_JOINT_DEG = 0.01
# After a stop, Run resumes on the path only if the robot is still this close to it.
RESUME_TOLERANCE_MM = 0.1
# A program's tool pose and the cell's table agree within this (mm and deg).
TOOL_POSE_TOL = 1e-6
STEP_TIMEOUT_S = 24 * 3600.0
# How often the executor's thread looks at the worker's status while a motion runs
# (a reply or an event wakes it at once; this catches what comes without one).
WATCH_PERIOD_S = 0.01
# Settings a statement needs before its motion (tool selection) are short calls.
SETTING_TIMEOUT_S = 5.0


class RunState(Enum):
    IDLE = "Idle"
    RUNNING = "Running"
    PAUSED = "Paused"
    STEPPING = "Stepping"
    STOPPED = "Stopped"
    ERROR = "Error"


class RunEvent(Enum):
    RUN = "run"
    STEP = "step"
    PAUSE = "pause"
    RESUME = "resume"
    STOP = "stop"
    STEP_DONE = "step done"
    FINISHED = "finished"
    FAULT = "fault"
    RESET = "reset"


S, E = RunState, RunEvent
TRANSITIONS: dict[tuple[RunState, RunEvent], RunState] = {
    (S.IDLE, E.RUN): S.RUNNING,
    (S.IDLE, E.STEP): S.STEPPING,
    (S.IDLE, E.FAULT): S.ERROR,      # a callback that raised
    (S.RUNNING, E.PAUSE): S.PAUSED,
    (S.RUNNING, E.STOP): S.STOPPED,
    (S.RUNNING, E.FINISHED): S.IDLE,
    (S.RUNNING, E.FAULT): S.ERROR,
    (S.STEPPING, E.PAUSE): S.PAUSED,
    (S.STEPPING, E.STOP): S.STOPPED,
    (S.STEPPING, E.STEP_DONE): S.PAUSED,
    (S.STEPPING, E.FINISHED): S.IDLE,
    (S.STEPPING, E.FAULT): S.ERROR,
    (S.PAUSED, E.RESUME): S.RUNNING,
    (S.PAUSED, E.RUN): S.RUNNING,
    (S.PAUSED, E.STEP): S.STEPPING,
    (S.PAUSED, E.STOP): S.STOPPED,
    (S.PAUSED, E.FAULT): S.ERROR,
    (S.STOPPED, E.RUN): S.RUNNING,
    (S.STOPPED, E.STEP): S.STEPPING,
    (S.STOPPED, E.RESET): S.IDLE,
    (S.STOPPED, E.FAULT): S.ERROR,
    (S.ERROR, E.RESET): S.IDLE,
    (S.ERROR, E.RUN): S.RUNNING,
    (S.IDLE, E.RESET): S.IDLE,
}

# What a refusal says about the state, and the way out of it.
_STATE_TEXT = {
    S.IDLE: "the program is not running",
    S.RUNNING: "the program is running",
    S.PAUSED: "the program is paused",
    S.STEPPING: "the program is executing a step",
    S.STOPPED: "the program is stopped",
    S.ERROR: "the program stopped with an error",
}


def next_state(state: RunState, event: RunEvent) -> RunState | None:
    return TRANSITIONS.get((state, event))


def refusal(state: RunState, event: RunEvent) -> str:
    """Why ``event`` is not allowed in ``state``, and the way out."""
    if state in (S.RUNNING, S.STEPPING):
        way = "pause or stop it first"
    elif state is S.PAUSED:
        way = "resume or stop it" if event is E.PAUSE else "stop it first"
    elif state is S.IDLE:
        way = "run or step it first"
    elif state is S.STOPPED:
        way = "run it to continue where it stopped, or reset it"
    else:
        way = "reset it, or run it again"
    return f"{_STATE_TEXT[state]}: {way}"


@dataclass(frozen=True)
class ExecutorStatus:
    state: RunState
    step: int            # index of the current (or next) step
    line: int            # its source line (0 when none)
    steps_total: int
    executed: int        # statements executed so far in this run
    progress: float      # of the current statement's motion, 0..1
    message: str         # the last error or notice
    approaching: bool = False    # the approach MoveJ (announced in message) is moving
    breakpoints: tuple[int, ...] = ()


@dataclass
class _Interrupted:
    """Where a Stop left a motion statement."""

    index: int
    pose_mm: tuple[float, float, float]


class _Outcome(Enum):
    DONE = "done"                # the statement ran to its end
    NOT_STARTED = "not started"  # the state changed before its motion was sent: run it again
    ABORTED = "aborted"          # stopped (or faulted by a callback) on the path
    FAILED = "failed"            # rejected or failed by the controller: a fault


_CALLBACK_NAMES = {"change": "on_change", "step": "on_step", "notice": "on_notice"}
# A failure names the statement the operator wrote, not the worker's command.
_STATEMENT_OF = {"Dwell": "Wait", "WaitInput": "WaitDI"}


class Executor:
    """Runs one compiled program on a cell; thread-safe, non-blocking controls."""

    def __init__(self, cell: Cell, program: Program,
                 on_change: Callable[[ExecutorStatus], None] | None = None,
                 on_step: Callable[[int, int], None] | None = None,
                 on_notice: Callable[[int, str], None] | None = None) -> None:
        """``on_change(status)`` after every state change (and when an approach is
        announced); ``on_step(index, line)`` as each statement starts;
        ``on_notice(line, text)`` before a motion the program does not spell out
        (the approach MoveJ, the start of ``run_from``). All three are called by
        the executor's thread, never with its lock held: keep them short; they may
        call the executor's controls and ``status()``."""
        self.cell = cell
        self.program = program
        self.on_change = on_change
        self.on_step = on_step
        self.on_notice = on_notice
        self._tool_warned: set[str] = set()  # tools whose pose differs from the cell's table
        self._lock = threading.RLock()
        self._cond = threading.Condition(self._lock)
        self._state = RunState.IDLE
        self._pc = 0
        self._executed = 0
        self._message = ""
        self._counters: dict[int, int] = {}
        self._interrupted: _Interrupted | None = None
        self._thread: threading.Thread | None = None
        self._thread_alive = False
        self._wake = threading.Event()
        # The motion command in flight (sent, no final reply yet) and what was sent about it.
        self._active_id = 0
        self._active_line = 0
        self._approaching = False
        self._aborting = False          # an Abort was sent for it (Stop, or a failed callback)
        self._pause_id = 0              # our Pause, reply not yet handled
        self._resume_id = 0             # our Resume, reply not yet handled
        self._worker_paused_seen = False
        self._trust_seq = 0             # snapshots up to this seq may predate our Resume
        self._resume_event = RunEvent.RESUME  # how a resume by someone else continues
        self._worker_note = ""          # the last lease / heartbeat event's text
        self._from_line = 0             # run_from: the line to announce at its first statement
        self._breakpoints: frozenset[int] = frozenset()
        self._break_skip: int | None = None  # the step a resume starts at, past its breakpoint
        self._notes: deque[tuple[Any, ...]] = deque()
        self._delivering = False
        steps = program.steps
        self._line_step: dict[int, int] = {}
        for i, step in enumerate(steps):
            self._line_step.setdefault(step.line, i)
        lines = [s.line for s in steps] + [p.line for p in program.points]
        self._last_line = max(lines, default=0)

    # ---- state --------------------------------------------------------------------
    @property
    def state(self) -> RunState:
        return self._state

    @property
    def breakpoints(self) -> tuple[int, ...]:
        """The breakpoint lines, ascending."""
        return tuple(sorted(self._breakpoints))

    def status(self) -> ExecutorStatus:
        with self._lock:
            return self._status_locked()

    def _status_locked(self) -> ExecutorStatus:
        steps = self.program.steps
        line = steps[self._pc].line if 0 <= self._pc < len(steps) else 0
        st = self.cell.status()
        progress = st.progress if self._active_id and st.active_id == self._active_id else 0.0
        return ExecutorStatus(self._state, self._pc, line, len(steps), self._executed,
                              progress, self._message, self._approaching, self.breakpoints)

    def wait(self, timeout_s: float | None = None) -> RunState:
        """Block until the program is neither running nor stepping, an interrupted
        motion has been answered and every callback has been called; the state.
        From the executor's own thread (a callback) it returns the state at once."""
        if threading.current_thread() is self._thread:
            return self._state
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        with self._cond:
            while self._busy():
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    break
                self._cond.wait(left)
            return self._state

    def _busy(self) -> bool:
        if self._state in (RunState.RUNNING, RunState.STEPPING):
            return True
        if self._state is not RunState.PAUSED and self._active_id:
            return True  # a stopped or faulted motion not yet answered
        return bool(self._notes) or self._delivering

    # ---- verdicts (any thread) ----------------------------------------------------------
    def _table(self, event: RunEvent) -> Verdict:
        if next_state(self._state, event) is None:
            return Verdict(False, refusal(self._state, event))
        return guards.OK

    def _robot_ready(self, what: str) -> Verdict:
        """Whether the cell can take the program's motion now (and, in MANUAL, the lease)."""
        st = self.cell.status()
        if st.group_state is GroupState.STOPPING and not st.stop_held:
            return Verdict(False, f"the robot is still braking: {what} when it stands")
        v = guards.can_move(st)
        if not v:
            return v
        if st.mode is mc.OperatingMode.MANUAL and not st.lease_alive:
            return Verdict(False, f"MANUAL mode: hold the enabling (hold-to-run) switch to "
                           f"{what}")
        return guards.OK

    def _paused_mid_motion(self) -> bool:
        return self._state is RunState.PAUSED and bool(self._active_id)

    def can_run(self, from_start: bool = False) -> Verdict:
        """Run (or continue; from Paused: resume) the program."""
        with self._lock:
            v = self._table(RunEvent.RUN)
            if not v:
                return v
            if from_start and self._paused_mid_motion():
                return Verdict(False, f"line {self._active_line}'s motion is paused on its "
                               "path: stop the program first, then run it from the start")
            return self._robot_ready("run the program")

    def can_step(self) -> Verdict:
        with self._lock:
            v = self._table(RunEvent.STEP)
            if not v:
                return v
            return self._robot_ready("step")

    def can_pause(self) -> Verdict:
        with self._lock:
            return self._table(RunEvent.PAUSE)

    def can_resume(self) -> Verdict:
        with self._lock:
            v = self._table(RunEvent.RESUME)
            if not v:
                return v
            return self._robot_ready("resume")

    def can_stop(self) -> Verdict:
        with self._lock:
            return self._table(RunEvent.STOP)

    def can_reset(self) -> Verdict:
        with self._lock:
            return self._table(RunEvent.RESET)

    def _line_problem(self, line: object) -> str:
        if isinstance(line, bool) or not isinstance(line, int):
            return f"line {line!r} is not a line number"
        if line < 1:
            return f"line {line} is outside the program: lines start at 1"
        if line > self._last_line:
            return (f"line {line} is outside the program (its last statement is on line "
                    f"{self._last_line})")
        if line not in self._line_step:
            return (f"line {line} holds no statement (declarations, labels and comments do "
                    "not run): choose a line with a MoveJ, MoveL, MoveC, Wait, Jump, SetDO "
                    "or WaitDI")
        return ""

    def can_run_from(self, line: int) -> Verdict:
        """Run from the statement on ``line`` (approaching its motion's start)."""
        problem = self._line_problem(line)
        if problem:
            return Verdict(False, problem)
        with self._lock:
            v = self._table(RunEvent.RUN)
            if not v:
                return v
            if self._paused_mid_motion():
                return Verdict(False, f"line {self._active_line}'s motion is paused on its "
                               f"path: stop the program first, then run from line {line}")
            return self._robot_ready(f"run from line {line}")

    # ---- controls (any thread; none waits for the worker) ------------------------------------
    def run(self, from_start: bool = False) -> Verdict:
        """Run (or continue) the program; ``from_start`` begins at the first statement.
        From Paused, ``run()`` is ``resume()``."""
        with self._lock:
            v = self.can_run(from_start)
            if not v:
                return v
            if self._state is RunState.PAUSED and not from_start:
                return self._resume_locked(RunEvent.RUN)
            fresh = from_start or self._state is RunState.IDLE
            if fresh:
                self._restart()
            # A fresh run stops at a breakpoint on its first statement; continuing does not.
            self._break_skip = None if fresh else self._pc
            self._go(RunEvent.RUN, "")
            return guards.OK

    def run_from(self, line: int) -> Verdict:
        """Start at the statement on ``line``: its motion's start is approached with a
        MoveJ (announced), then the program goes on; Jump counters start fresh."""
        with self._lock:
            v = self.can_run_from(line)
            if not v:
                return v
            self._restart()
            self._pc = self._line_step[line]
            self._from_line = line
            self._break_skip = self._pc
            self._go(RunEvent.RUN, f"run from line {line}")
            return guards.OK

    def step(self) -> Verdict:
        """Execute one statement, then pause before the next. Paused mid-motion, the
        statement's motion continues and the program pauses after it."""
        with self._lock:
            v = self.can_step()
            if not v:
                return v
            if self._paused_mid_motion():
                return self._resume_locked(RunEvent.STEP)
            if self._state is RunState.IDLE:
                self._restart()
            self._break_skip = self._pc  # a step executes its statement, breakpoint or not
            self._go(RunEvent.STEP, "")
            return guards.OK

    def pause(self) -> Verdict:
        """Stop on the path (the motion is kept); ``resume()`` continues along it."""
        with self._lock:
            v = self.can_pause()
            if not v:
                return v
            self._resume_event = (RunEvent.STEP if self._state is RunState.STEPPING
                                  else RunEvent.RESUME)
            self._go(RunEvent.PAUSE, f"paused at line {self._current_line()}")
            if self._active_id and not self._pause_id:
                self._pause_id = self.cell.send(mc.Pause())
            return guards.OK

    def resume(self) -> Verdict:
        """Continue a paused program (a paused motion along its path). Returns at once:
        the executor's thread handles the worker's answer (a refusal shows as Paused
        with the reason in the message)."""
        with self._lock:
            v = self.can_resume()
            if not v:
                return v
            return self._resume_locked(RunEvent.RESUME)

    def _resume_locked(self, event: RunEvent) -> Verdict:
        if self._active_id:
            self._resume_id = self.cell.send(mc.Resume())
        else:
            self._break_skip = self._pc  # go on past the breakpoint it paused at
        self._worker_paused_seen = False
        self._go(event, "")
        return guards.OK

    def stop(self) -> Verdict:
        """End the current motion on its path; Run later resumes it on the path."""
        with self._lock:
            v = self.can_stop()
            if not v:
                return v
            self._go(RunEvent.STOP, "stopped by the operator")
            self._abort_active()
            return guards.OK

    def reset(self) -> Verdict:
        """Back to Idle at the first statement (from Stopped or Error)."""
        with self._lock:
            v = self.can_reset()
            if not v:
                return v
            self._restart()
            self._go(RunEvent.RESET, "")
            return guards.OK

    def set_breakpoints(self, lines: Iterable[int]) -> Verdict:
        """Pause before the statement on each of ``lines`` (replaces the set). Every line
        must hold a statement; otherwise nothing changes and the reason names them."""
        wanted = list(lines)
        bad = [p for p in (self._line_problem(x) for x in wanted) if p]
        if bad:
            return Verdict(False, "no breakpoint set: " + "; ".join(bad))
        with self._lock:
            self._breakpoints = frozenset(wanted)
            self._notify_change()
        return guards.OK

    # ---- internals under the lock ---------------------------------------------------------------
    def _current_line(self) -> int:
        steps = self.program.steps
        return steps[self._pc].line if 0 <= self._pc < len(steps) else 0

    def _go(self, event: RunEvent, message: str | None = None) -> bool:
        """Take a transition (caller holds the lock); queue ``on_change``."""
        nxt = next_state(self._state, event)
        if nxt is None:
            return False
        self._state = nxt
        if message is not None:
            self._message = message
        self._notify_change()
        self._ensure_thread()
        return True

    def _notify_change(self) -> None:
        if self.on_change is not None:
            self._note("change", self._status_locked())
        self._cond.notify_all()

    def _note(self, kind: str, *args: Any) -> None:
        self._notes.append((kind, *args))
        self._ensure_thread()

    def _abort_active(self) -> None:
        if self._active_id and not self._aborting:
            self._aborting = True
            self.cell.send(mc.Abort())

    def _restart(self) -> None:
        self._pc = 0
        self._executed = 0
        self._counters.clear()
        self._tool_warned.clear()
        self._interrupted = None
        self._from_line = 0

    def _ensure_thread(self) -> None:
        if self._thread_alive:
            self._wake.set()
            return
        self._thread_alive = True
        self._thread = threading.Thread(target=self._loop, name="er50-program", daemon=True)
        self._thread.start()

    # ---- the executor's thread ------------------------------------------------------------------
    def _loop(self) -> None:
        def listener(item: Event | Reply) -> None:
            if isinstance(item, Event) and item.code in (EventCode.LEASE,
                                                        EventCode.CLIENT_LOST):
                self._worker_note = item.message
            self._wake.set()

        self.cell.add_listener(listener)
        try:
            self._run_steps()
        finally:
            self.cell.remove_listener(listener)

    def _run_steps(self) -> None:
        steps = self.program.steps
        while True:
            self._deliver()
            with self._lock:
                if self._notes:
                    continue
                if self._state not in (RunState.RUNNING, RunState.STEPPING):
                    self._thread_alive = False
                    self._cond.notify_all()
                    return
                pc = self._pc
                if not 0 <= pc < len(steps):
                    self._go(RunEvent.FINISHED, "program finished")
                    continue
                line = steps[pc].line
                if line in self._breakpoints and pc != self._break_skip:
                    self._resume_event = RunEvent.RESUME
                    self._go(RunEvent.PAUSE, f"breakpoint at line {line}: resume to continue")
                    self._break_skip = pc
                    continue
                if self.on_step is not None:
                    self._note("step", pc, line)
            self._deliver()
            with self._lock:  # on_step may have paused, stopped or failed the program
                if self._state not in (RunState.RUNNING, RunState.STEPPING):
                    continue
            outcome, note = self._execute(pc)
            with self._lock:
                if outcome in (_Outcome.NOT_STARTED, _Outcome.ABORTED):
                    continue
                if outcome is _Outcome.FAILED:
                    if not self._go(RunEvent.FAULT, f"line {line}: {note}"):
                        self._message = f"line {line}: {note}"
                    continue
                self._executed += 1
                self._break_skip = None
                self._from_line = 0
                self._pc = self._next_pc(pc)
                if self._state is RunState.STEPPING:
                    if not 0 <= self._pc < len(steps):
                        self._go(RunEvent.FINISHED, "program finished")
                    else:
                        self._go(RunEvent.STEP_DONE, note)

    def _deliver(self) -> None:
        """Call the queued callbacks, each without the lock; one that raises ends the
        program in Error, naming it."""
        while True:
            with self._lock:
                if not self._notes:
                    if self._delivering:
                        self._delivering = False
                        self._cond.notify_all()
                    return
                kind, *args = self._notes.popleft()
                self._delivering = True
            fn = {"change": self.on_change, "step": self.on_step,
                  "notice": self.on_notice}[kind]
            if fn is None:
                continue
            try:
                fn(*args)
            except Exception as exc:  # a GUI's bug must not kill the program thread
                self._callback_failed(_CALLBACK_NAMES[kind], exc)

    def _callback_failed(self, name: str, exc: Exception) -> None:
        with self._lock:
            if self._state is RunState.ERROR:
                return  # the first failure's message stays
            self._abort_active()
            line = self._active_line if self._active_id else self._current_line()
            where = f"line {line}: " if line else ""
            self._go(RunEvent.FAULT, f"{where}the {name} callback raised "
                     f"{type(exc).__name__}: {exc}; the program was stopped")

    def _next_pc(self, pc: int) -> int:
        step = self.program.steps[pc]
        if isinstance(step, Jump):
            if step.repeat is None:
                return step.target
            left = self._counters.get(pc, step.repeat)
            if left > 0:
                self._counters[pc] = left - 1
                return step.target
            self._counters.pop(pc, None)
        return pc + 1

    def _announce(self, line: int, note: str) -> None:
        """The status message, ``on_notice`` and ``on_change`` (caller holds the lock)."""
        self._message = note
        if self.on_notice is not None:
            self._note("notice", line, note)
        self._notify_change()

    def _execute(self, pc: int) -> tuple[_Outcome, str]:
        step = self.program.steps[pc]
        if self._from_line:
            if isinstance(step, MoveJ):
                with self._lock:
                    self._announce(step.line, f"run from line {step.line}: the MoveJ moves "
                                   "to its target from where the robot stands")
            elif not isinstance(step, MoveL | MoveC):
                with self._lock:
                    self._announce(step.line, f"run from line {step.line}")
        if isinstance(step, Jump):
            return _Outcome.DONE, ""
        if isinstance(step, Wait):
            return self._motion(mc.Dwell(seconds=step.seconds, tag=step.line), pc)
        if isinstance(step, WaitDI):
            return self._motion(mc.WaitInput(channel=step.input, on=step.on,
                                             timeout_s=step.timeout_s, tag=step.line), pc)
        if isinstance(step, SetDO):
            return self._set_output(step)
        if isinstance(step, MoveJ):
            return self._motion(mc.MoveJ(joints_deg=tuple(step.q_deg),
                                         speed_percent=step.speed_pct, tag=step.line), pc)
        if isinstance(step, MoveL | MoveC):
            return self._cartesian(step, pc)
        return _Outcome.FAILED, f"unknown statement {type(step).__name__}"

    def _set_output(self, step: SetDO) -> tuple[_Outcome, str]:
        with self._lock:
            if self._state not in (RunState.RUNNING, RunState.STEPPING):
                return _Outcome.NOT_STARTED, ""
        r = self.cell.call(mc.SetOutput(channel=step.output, on=step.on, program=True,
                                        tag=step.line), SETTING_TIMEOUT_S)
        if r.kind is ReplyKind.DONE:
            return _Outcome.DONE, ""
        return _Outcome.FAILED, f"SetDO {step.output}, {'on' if step.on else 'off'} " \
                                f"{r.kind.value}: {r.reason}"

    def _cartesian(self, step: MoveL | MoveC, pc: int) -> tuple[_Outcome, str]:
        ok, why = self._ensure_tool(step)
        if not ok:
            return _Outcome.FAILED, why
        resume = self._interrupted if (self._interrupted is not None
                                       and self._interrupted.index == pc) else None
        if resume is not None:
            cmd, why = self._resume_command(step, resume)
            if cmd is None:
                return _Outcome.FAILED, why
            self._interrupted = None
            return self._motion(cmd, pc)
        q_now = self.cell.status().cmd_joints_deg
        gap = max(abs(a - b) for a, b in zip(q_now, step.q_start_deg, strict=True))
        start = step.start_name or "its taught start"
        kind = type(step).__name__
        prefix = f"run from line {step.line}: " if self._from_line else ""
        if gap > AT_START_JOINT_DEG:
            head = prefix or f"line {step.line}: "
            note = (f"{head}the {kind} starts at {start}, {gap:.3f} deg "
                    f"(largest joint) from where the robot stands: approaching {start} first "
                    f"with MoveJ at {APPROACH_SPEED_PERCENT:g} %")
            with self._lock:
                self._approaching = True
                self._announce(step.line, note)
            # A negative tag marks the approach in the recording (docs/recording.md).
            outcome, why = self._motion(mc.MoveJ(joints_deg=tuple(step.q_start_deg),
                                                 speed_percent=APPROACH_SPEED_PERCENT,
                                                 tag=-step.line), pc, approach=True)
            if outcome is _Outcome.FAILED:
                return outcome, f"approach to {start} failed: {why}"
            if outcome is not _Outcome.DONE:
                return outcome, why
        elif prefix:
            with self._lock:
                self._announce(step.line, f"{prefix}the robot stands at the {kind}'s start "
                               f"({start})")
        if isinstance(step, MoveL):
            cmd: mc.Command = mc.MoveL(pose=tuple(step.end), speed_mm_s=step.speed_mm_s,
                                       tag=step.line)
        else:
            cmd = mc.MoveC(via=tuple(step.via), pose=tuple(step.end),
                           speed_mm_s=step.speed_mm_s, tag=step.line)
        return self._motion(cmd, pc)

    def _ensure_tool(self, step: MoveL | MoveC) -> tuple[bool, str]:
        """The step's tool active in the cell. The cell's tool table is the one source:
        a tool the program was compiled with under another pose gets a warning (once
        per run) and the table's pose is used."""
        st = self.cell.status()
        table = next((tuple(p) for k, n, p in st.frame_poses if k == "tool" and n == step.tool),
                     None)
        if (table is not None and step.tool not in self._tool_warned
                and max(abs(a - b) for a, b in zip(table, step.tool_pose, strict=True))
                > TOOL_POSE_TOL):
            self._tool_warned.add(step.tool)
            with self._lock:
                self._announce(step.line, f"warning: the program was compiled with tool "
                               f"{step.tool!r} = {_pose_text(step.tool_pose)}, the cell's "
                               f"tool table has {_pose_text(table)}: the table wins")
        if st.tool == step.tool:
            return True, ""
        if table is None:
            r = self.cell.call(mc.DefineFrame(name=step.tool, kind="tool",
                                              pose=tuple(step.tool_pose)), SETTING_TIMEOUT_S)
            if r.kind is not ReplyKind.DONE:
                return False, f"tool {step.tool}: {r.reason}"
        r = self.cell.call(mc.SelectTool(name=step.tool), SETTING_TIMEOUT_S)
        if r.kind is not ReplyKind.DONE:
            return False, f"tool {step.tool}: {r.reason}"
        return True, ""

    def _resume_command(self, step: MoveL | MoveC, where: _Interrupted
                        ) -> tuple[mc.Command | None, str]:
        """The rest of an interrupted line or arc, from where the robot stands."""
        from er50hmi.kinematics.orientation import pose_to_matrix

        st = self.cell.status()
        here = st.tcp_pose[:3]
        if math.dist(here, where.pose_mm) > RESUME_TOLERANCE_MM:
            return None, (f"the robot left the path of line {step.line} "
                          f"({math.dist(here, where.pose_mm):.1f} mm from where it stopped): "
                          "run from the start, or move it back")
        if isinstance(step, MoveL):
            return mc.MoveL(pose=tuple(step.end), speed_mm_s=step.speed_mm_s,
                            tag=step.line), ""
        arc = ArcPath(pose_to_matrix(step.start), pose_to_matrix(step.via),
                      pose_to_matrix(step.end))
        c, e1, e2 = np.array(arc.centre), np.array(arc.e1), np.array(arc.e2)
        w = np.array(here) - c
        ang = math.atan2(float(w @ e2), float(w @ e1)) % (2 * math.pi)
        if ang > arc.sweep:
            ang = 0.0 if (2 * math.pi - ang) < (ang - arc.sweep) else arc.sweep
        u_mid = (ang / arc.sweep + 1.0) / 2.0
        if arc.sweep * arc.radius_mm * (1.0 - ang / arc.sweep) < 0.01:
            return mc.MoveL(pose=tuple(step.end), speed_mm_s=step.speed_mm_s,
                            tag=step.line), ""
        via = (*arc.position(u_mid), *step.via[3:])
        return mc.MoveC(via=via, pose=tuple(step.end), speed_mm_s=step.speed_mm_s,
                        tag=step.line), ""

    def _motion(self, cmd: mc.Command, pc: int,
                approach: bool = False) -> tuple[_Outcome, str]:
        line = self.program.steps[pc].line
        with self._lock:
            if self._state not in (RunState.RUNNING, RunState.STEPPING):
                self._approaching = False
                return _Outcome.NOT_STARTED, ""
            st = self.cell.status()
            if st.mode is mc.OperatingMode.MANUAL and not st.lease_alive:
                self._approaching = False
                self._pause_for_lease(line)
                return _Outcome.NOT_STARTED, ""
            # Sent under the lock, so a Stop or Pause from another thread comes after it.
            self._worker_note = ""
            self._worker_paused_seen = False
            self._aborting = False
            self._active_line = line
            self._active_id = self.cell.send(cmd)
        reply = self._await(cmd.id)
        with self._lock:
            self._active_id = 0
            self._approaching = False
            aborted = self._aborting
            self._aborting = False
            self._pause_id = 0
            self._resume_id = 0
            self._cond.notify_all()
            if reply.kind is ReplyKind.DONE:
                return _Outcome.DONE, reply.reason
            if aborted:
                if isinstance(cmd, mc.MoveL | mc.MoveC):
                    st = self.cell.status()
                    self._interrupted = _Interrupted(pc, tuple(st.tcp_pose[:3]))
                return _Outcome.ABORTED, "stopped"
            st = self.cell.status()
            if (reply.kind is ReplyKind.REJECTED and st.mode is mc.OperatingMode.MANUAL
                    and not st.lease_alive):
                self._pause_for_lease(line)
                return _Outcome.NOT_STARTED, ""
        what = _STATEMENT_OF.get(type(cmd).__name__, type(cmd).__name__) + (
            " (approach)" if approach else "")
        return _Outcome.FAILED, f"{what} {reply.kind.value}: {reply.reason}"

    def _pause_for_lease(self, line: int) -> None:
        self._resume_event = RunEvent.RESUME
        self._go(RunEvent.PAUSE, f"line {line}: MANUAL mode: the hold-to-run switch is "
                 "released: hold it and resume")

    def _final(self, command_id: int) -> Reply | None:
        return next((r for r in self.cell.replies(command_id) if r.final), None)

    def _await(self, command_id: int) -> Reply:
        """The motion's final reply, watching the worker meanwhile (pauses, our
        Pause and Resume) and calling the callbacks as they come."""
        while True:
            self._wake.clear()
            self._deliver()
            reply = self._final(command_id)
            if reply is not None:
                return reply
            if self.cell.lost:
                return self.cell.wait(command_id, 0.0)
            self._watch_worker(self.cell.status())
            self._wake.wait(WATCH_PERIOD_S)

    def _watch_worker(self, st: Status) -> None:
        """Keep the program's state in step with the worker's pause flag."""
        with self._lock:
            if self._resume_id:
                r = self._final(self._resume_id)
                if r is None:
                    return
                self._resume_id = 0
                self._trust_seq = st.seq  # older snapshots may show the pause still
                if r.kind is not ReplyKind.DONE and st.paused and self._state in (
                        RunState.RUNNING, RunState.STEPPING):
                    self._resume_event = (RunEvent.STEP if self._state is RunState.STEPPING
                                          else RunEvent.RESUME)
                    self._worker_paused_seen = True
                    self._go(RunEvent.PAUSE, f"line {self._active_line}: resume refused: "
                             f"{r.reason}")
                return
            if st.seq <= self._trust_seq:
                return
            if self._pause_id:
                r = self._final(self._pause_id)
                if r is not None:
                    self._pause_id = 0
            if st.paused:
                if self._state in (RunState.RUNNING, RunState.STEPPING):
                    self._resume_event = (RunEvent.STEP if self._state is RunState.STEPPING
                                          else RunEvent.RESUME)
                    # The status can come before the event that says why.
                    if st.mode is mc.OperatingMode.MANUAL and not st.lease_alive:
                        why = "hold-to-run released"
                    else:
                        why = self._worker_note or ("a Pause sent to the controller, or the "
                                                    "client heartbeat lost")
                    self._go(RunEvent.PAUSE, f"line {self._active_line}: paused by the "
                             f"controller ({why}): resume to continue")
                self._worker_paused_seen = True
            elif self._state is RunState.PAUSED:
                if self._worker_paused_seen:
                    # Resumed by someone else (a Resume sent to the controller directly).
                    self._worker_paused_seen = False
                    self._go(self._resume_event, "")
                elif not self._pause_id and st.active_id == self._active_id:
                    # Our Pause came before the motion started moving: ask again.
                    self._pause_id = self.cell.send(mc.Pause())


def _pose_text(pose: Sequence[float]) -> str:
    return "(" + ", ".join(f"{round(float(v), 4):g}" for v in pose) + ")"
