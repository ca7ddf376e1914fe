"""The program executor: runs a compiled program on a :class:`Cell`.

Owns the program's run state machine (Idle, Running, Paused, Stepping,
Stopped, Error; one transition table) and the translation of steps into
motion commands. It runs in its own thread and talks to the worker only
through the Cell API; ``Wait`` becomes a ``Dwell`` in the worker's queue, so
it runs on the worker's clock (simulated time works).

Decisions (docs/language.md, "3a. Running a program"):

- A MoveL / MoveC whose start is not where the robot stands is *approached*
  first with a MoveJ to the statement's taught start joints (at
  ``APPROACH_SPEED_PERCENT``), announced through ``on_notice`` (and as the
  status message) before it moves; the straight or circular move itself always
  starts from its taught start.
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
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

import numpy as np

from er50hmi.motion import commands as mc
from er50hmi.motion.cell import Cell
from er50hmi.motion.path import ArcPath
from er50hmi.motion.status import Reply, ReplyKind
from er50hmi.program.model import Jump, MoveC, MoveJ, MoveL, Program, Wait

APPROACH_SPEED_PERCENT = 10.0
# The robot counts as standing at a statement's start within these.
AT_START_JOINT_DEG = 0.01
# After a stop, Run resumes on the path only if the robot is still this close to it.
RESUME_TOLERANCE_MM = 0.1
STEP_TIMEOUT_S = 24 * 3600.0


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
    (S.ERROR, E.RESET): S.IDLE,
    (S.ERROR, E.RUN): S.RUNNING,
    (S.IDLE, E.RESET): S.IDLE,
}


def next_state(state: RunState, event: RunEvent) -> RunState | None:
    return TRANSITIONS.get((state, event))


@dataclass(frozen=True)
class ExecutorStatus:
    state: RunState
    step: int            # index of the current (or next) step
    line: int            # its source line (0 when none)
    steps_total: int
    executed: int        # statements executed so far in this run
    progress: float      # of the current statement's motion, 0..1
    message: str         # the last error or notice


class ExecutorError(RuntimeError):
    pass


@dataclass
class _Interrupted:
    """Where a Stop left a motion statement."""

    index: int
    pose_mm: tuple[float, float, float]


class Executor:
    """Runs one compiled program on a cell; thread-safe controls."""

    def __init__(self, cell: Cell, program: Program,
                 on_change: Callable[[ExecutorStatus], None] | None = None,
                 on_step: Callable[[int, int], None] | None = None,
                 on_notice: Callable[[int, str], None] | None = None) -> None:
        """``on_change(status)`` after every state change; ``on_step(index, line)``
        from the executor thread as each statement starts; ``on_notice(line, text)``
        before a motion the program does not spell out (the approach MoveJ). All
        three run on the executor thread: keep them short."""
        self.cell = cell
        self.program = program
        self.on_change = on_change
        self.on_step = on_step
        self.on_notice = on_notice
        self._lock = threading.RLock()
        self._state = RunState.IDLE
        self._pc = 0
        self._executed = 0
        self._message = ""
        self._counters: dict[int, int] = {}
        self._interrupted: _Interrupted | None = None
        self._thread: threading.Thread | None = None
        self._active_id = 0
        self._wake = threading.Event()
        self._robot = None

    # ---- state --------------------------------------------------------------------
    @property
    def state(self) -> RunState:
        return self._state

    def status(self) -> ExecutorStatus:
        with self._lock:
            steps = self.program.steps
            line = steps[self._pc].line if 0 <= self._pc < len(steps) else 0
            st = self.cell.status()
            progress = st.progress if st.active_id == self._active_id else 0.0
            return ExecutorStatus(self._state, self._pc, line, len(steps), self._executed,
                                  progress, self._message)

    def _go(self, event: RunEvent, message: str | None = None) -> bool:
        with self._lock:
            nxt = next_state(self._state, event)
            if nxt is None:
                return False
            self._state = nxt
            if message is not None:
                self._message = message
        if self.on_change is not None:
            self.on_change(self.status())
        self._wake.set()
        return True

    def _refuse(self, event: RunEvent) -> ExecutorError:
        return ExecutorError(f"cannot {event.value} while the program is {self._state.value}")

    # ---- controls (any thread) -----------------------------------------------------------
    def run(self, from_start: bool = False) -> None:
        """Run (or continue) the program; ``from_start`` begins at the first statement."""
        with self._lock:
            if self._state in (RunState.RUNNING, RunState.STEPPING):
                raise self._refuse(RunEvent.RUN)
            if self._state is RunState.PAUSED and not from_start:
                return self.resume()
            if from_start or self._state in (RunState.IDLE,):
                self._restart()
            if not self._go(RunEvent.RUN, ""):
                raise self._refuse(RunEvent.RUN)
        self._ensure_thread()

    def step(self) -> None:
        """Execute one statement, then pause before the next."""
        with self._lock:
            if self._state is RunState.PAUSED and self._active_id:
                raise ExecutorError("a statement is paused mid-motion: resume it first")
            if self._state is RunState.IDLE:
                self._restart()
            if not self._go(RunEvent.STEP, ""):
                raise self._refuse(RunEvent.STEP)
        self._ensure_thread()

    def pause(self) -> None:
        with self._lock:
            if not self._go(RunEvent.PAUSE):
                raise self._refuse(RunEvent.PAUSE)
            if self._active_id:
                self.cell.send(mc.Pause())

    def resume(self) -> None:
        with self._lock:
            if self._state is not RunState.PAUSED:
                raise self._refuse(RunEvent.RESUME)
            if self._active_id:
                reply = self.cell.call(mc.Resume(), 5.0)
                if reply.kind is not ReplyKind.DONE:
                    raise ExecutorError(f"resume refused: {reply.reason}")
            self._go(RunEvent.RESUME)
        self._ensure_thread()

    def stop(self) -> None:
        """End the current motion on its path; Run later resumes it on the path."""
        with self._lock:
            if not self._go(RunEvent.STOP, "stopped by the operator"):
                raise self._refuse(RunEvent.STOP)
            if self._active_id:
                self.cell.send(mc.Abort())

    def reset(self) -> None:
        with self._lock:
            if not self._go(RunEvent.RESET, ""):
                raise self._refuse(RunEvent.RESET)
            self._restart()

    def wait(self, timeout_s: float | None = None) -> RunState:
        """Block until the program is no longer running or stepping."""
        t = self._thread
        if t is not None:
            t.join(timeout_s)
        return self._state

    def _restart(self) -> None:
        self._pc = 0
        self._executed = 0
        self._counters.clear()
        self._interrupted = None

    def _ensure_thread(self) -> None:
        t = self._thread
        if t is not None and t.is_alive():
            return
        self._thread = threading.Thread(target=self._loop, name="er50-program", daemon=True)
        self._thread.start()

    # ---- the run loop -----------------------------------------------------------------------
    def _loop(self) -> None:
        while True:
            with self._lock:
                state = self._state
                pc = self._pc
            if state is RunState.PAUSED and not self._active_id:
                return
            if state not in (RunState.RUNNING, RunState.STEPPING):
                return
            steps = self.program.steps
            if not 0 <= pc < len(steps):
                self._go(RunEvent.FINISHED, "program finished")
                return
            if self.on_step is not None:
                self.on_step(pc, steps[pc].line)
            ok, note = self._execute(pc)
            with self._lock:
                if not ok:
                    if self._state in (RunState.STOPPED,):
                        return
                    self._go(RunEvent.FAULT, f"line {steps[pc].line}: {note}")
                    return
                if self._state is RunState.STOPPED:
                    return
                self._executed += 1
                self._pc = self._next_pc(pc)
                if self._state is RunState.STEPPING:
                    if not 0 <= self._pc < len(steps):
                        self._go(RunEvent.FINISHED, "program finished")
                    else:
                        self._go(RunEvent.STEP_DONE, note)
                    return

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

    def _execute(self, pc: int) -> tuple[bool, str]:
        step = self.program.steps[pc]
        if isinstance(step, Jump):
            return True, ""
        if isinstance(step, Wait):
            return self._motion(mc.Dwell(seconds=step.seconds, tag=step.line), pc)
        if isinstance(step, MoveJ):
            return self._motion(mc.MoveJ(joints_deg=tuple(step.q_deg),
                                         speed_percent=step.speed_pct, tag=step.line), pc)
        if isinstance(step, MoveL | MoveC):
            return self._cartesian(step, pc)
        return False, f"unknown statement {type(step).__name__}"

    def _cartesian(self, step: MoveL | MoveC, pc: int) -> tuple[bool, str]:
        ok, why = self._ensure_tool(step)
        if not ok:
            return False, why
        resume = self._interrupted if (self._interrupted is not None
                                       and self._interrupted.index == pc) else None
        self._interrupted = None
        if resume is not None:
            cmd, why = self._resume_command(step, resume)
            if cmd is None:
                return False, why
            return self._motion(cmd, pc)
        q_now = self.cell.status().cmd_joints_deg
        gap = max(abs(a - b) for a, b in zip(q_now, step.q_start_deg, strict=True))
        if gap > AT_START_JOINT_DEG:
            start = step.start_name or "its taught start"
            kind = type(step).__name__
            note = (f"line {step.line}: the {kind} starts at {start}, {gap:.3f} deg (largest "
                    f"joint) from where the robot stands: approaching {start} first with "
                    f"MoveJ at {APPROACH_SPEED_PERCENT:g} %")
            self._message = note
            if self.on_notice is not None:
                self.on_notice(step.line, note)
            # A negative tag marks the approach in the recording (docs/recording.md).
            ok, why = self._motion(mc.MoveJ(joints_deg=tuple(step.q_start_deg),
                                            speed_percent=APPROACH_SPEED_PERCENT,
                                            tag=-step.line), pc, approach=True)
            if not ok:
                return False, f"approach to {start} failed: {why}"
            with self._lock:
                if self._state not in (RunState.RUNNING, RunState.STEPPING):
                    return True, note
        if isinstance(step, MoveL):
            cmd: mc.Command = mc.MoveL(pose=tuple(step.end), speed_mm_s=step.speed_mm_s,
                                       tag=step.line)
        else:
            cmd = mc.MoveC(via=tuple(step.via), pose=tuple(step.end),
                           speed_mm_s=step.speed_mm_s, tag=step.line)
        return self._motion(cmd, pc)

    def _ensure_tool(self, step: MoveL | MoveC) -> tuple[bool, str]:
        st = self.cell.status()
        if st.tool == step.tool:
            return True, ""
        if step.tool not in st.tools:
            r = self.cell.call(mc.DefineFrame(name=step.tool, kind="tool",
                                              pose=tuple(step.tool_pose)), 5.0)
            if r.kind is not ReplyKind.DONE:
                return False, f"tool {step.tool}: {r.reason}"
        r = self.cell.call(mc.SelectTool(name=step.tool), 5.0)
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

    def _motion(self, cmd: mc.Command, pc: int, approach: bool = False) -> tuple[bool, str]:
        with self._lock:
            if self._state not in (RunState.RUNNING, RunState.STEPPING):
                return True, ""
            self._active_id = cmd.id
        reply: Reply = self.cell.call(cmd, STEP_TIMEOUT_S)
        with self._lock:
            self._active_id = 0
            stopped = self._state is RunState.STOPPED
        if reply.kind is ReplyKind.DONE:
            return True, reply.reason
        if stopped and isinstance(cmd, mc.MoveL | mc.MoveC):
            st = self.cell.status()
            self._interrupted = _Interrupted(pc, tuple(st.tcp_pose[:3]))
            return False, "stopped"
        if stopped:
            return False, "stopped"
        what = type(cmd).__name__ + (" (approach)" if approach else "")
        return False, f"{what} {reply.kind.value}: {reply.reason}"
