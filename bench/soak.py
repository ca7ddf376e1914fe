"""Soak: a long seeded run of programs, jogs and faults on simulated time.

Owns the soak driver that ``tests/motion/test_soak.py`` runs for 5 minutes of
robot time and that this file runs as a command for longer::

    .venv/bin/python bench/soak.py --robot-minutes 60 --seed 1
    .venv/bin/python bench/soak.py --robot-minutes 10 --seed 1 --no-fail

It prints ONE JSON object with flat, unit-carrying keys and exits 1 (naming
each missed target on stderr) when a target is missed; ``--no-fail`` always
exits 0.

What runs
---------
A thread-transport :class:`~er50hmi.motion.cell.Cell` on simulated time and a
seeded random schedule of activities, back to back until the robot time is
used up:

- ``program``: one of ``programs/*.txt``, compiled for the robot and run by the
  :class:`~er50hmi.program.executor.Executor` in AUTOMATIC; it runs to its end,
  is stopped by the operator (Stop) at a random moment, or meets a fault;
- ``jog_joint`` / ``jog_cartesian``: MANUAL jogs of a random axis, direction and
  speed mode for a random time, the hold-to-run lease renewed by this driver
  (``HoldToRun`` every 50 ms of worker time), then the jog button released;
- ``manual_move``: a MANUAL MoveJ to random joints inside the ranges, the lease
  renewed the same way.

About half the activities meet a fault at a random moment, the kinds dealt in
turn from a seeded shuffled deck so that every kind comes up: ``drive_fault``
(random axis), ``following_error`` (random axis, a load dragging it),
``comm_loss`` (then ``comm_restore``), ``estop`` and ``lease_loss`` (the driver
stops renewing the lease during a MANUAL jog or move).

What is judged
--------------
- Stop within one cycle: for each fault, the worker time of the first status
  that shows the group in ErrorStop minus the worker time at which the fault
  reached the controller (the cycle that handled the E-stop or the injection;
  for drive faults and following errors the first cycle whose feedback shows
  the drive in fault, for a communication loss the first cycle without
  frames). For lease loss: the cycle of the ``lease`` event (jog released, move
  paused) minus the first cycle past the lease's expiry; and standstill after.
- No setpoint jump: every recorded cycle (the whole run is recorded to CSV,
  one file per activity, analysed and deleted), each joint's commanded change
  is at most its max speed x period x ``STEP_TOLERANCE``, except a setpoint that
  takes the actual position of an axis that did not make the step itself (a
  drive that is off holds its actual position, e.g. after a load dragged it:
  counted as ``setpoint_snaps``).
- The error-stop ramp: from each ErrorStop cycle to 0.3 s after standstill no
  joint's commanded speed grows by more than one encoder count per cycle,
  judged on the Cell's per-cycle sample ring at full precision
  (``stop_ramp_violations``; ``max_stop_creep_deg`` is the furthest a joint
  moved after its speed grew).
- Reset: after the stop, with the cause cleared, Reset brings the group to
  Disabled or Standby, and nothing moves: the commanded and actual joints
  before and after agree within ``RESET_STILL_DEG`` and no recorded cycle
  around the reset moves.
- No joint leaves its range, commanded or actual, in any recorded cycle.
- Memory: RSS (``/proc/self/statm``, net of tracemalloc's own memory), the
  largest tracemalloc growth by line, the traced total and the collector's
  object count, from the end of the first quarter of the run
  (``growth_from_s``) to its end, RSS and the traced total also over the
  second half of that window (a plateau or a slope); at the end, the cyclic
  garbage the worker's collections left in generation 1
  (``gc_gen1_garbage_objects``; the worker runs with automatic collection off).
  tracemalloc makes the run about 10x slower; ``--no-tracemalloc`` leaves it
  off. Threads: ``threading.active_count()`` at the end is not above the start.
- Unexpected error events (any error stop not caused by an injected fault,
  a planner bug, a worker crash) are counted in ``unexpected_errors``.

Why a cycle gate
----------------
On simulated time the worker runs as fast as the CPU allows, so a driver in
another thread cannot act at a chosen worker time: a 100 ms lease could not be
renewed, and "within one cycle" could not be measured. :class:`CycleGate`
wraps the thread transport's port (``poll``/``wait``, which the worker calls
once at the start of every cycle) so that the worker runs exactly the cycles
the driver grants and then waits. Nothing in the worker, the planner or the
simulated cell is replaced; between grants the driver reads the status, the
replies and the simulated bus's feedback at a known worker time, and a command
it sends is handled in the next cycle. The program executor runs in its own
thread as in the HMI; the driver waits until it is blocked on a reply before
granting more cycles, so a seed replays the same run.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import math
import os
import random
import shutil
import sys
import tempfile
import threading
import time
import tracemalloc
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from er50hmi.fieldbus.cia402 import DriveState, state_of
from er50hmi.kinematics import Robot, load_robot
from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.motion.recorder import COLUMNS
from er50hmi.motion.status import Event, GroupState, Reply, ReplyKind, Status
from er50hmi.program import compile_program
from er50hmi.program.executor import Executor, RunState
from er50hmi.program.model import Program

ROOT = Path(__file__).resolve().parents[1]
PROGRAMS_DIR = ROOT / "programs"

FAULT_KINDS = ("drive_fault", "following_error", "comm_loss", "estop", "lease_loss")
START_JOINTS_DEG = (0.0, 0.0, -20.0, 0.0, -60.0, 0.0)
# Renew the 100 ms hold-to-run lease every 50 ms of worker time (the Cell's own
# loop renews every 40 ms of wall time).
LEASE_RENEW_S = 0.05
LEASE_DURATION_S = 0.1
# Cycles are granted in slices of this much worker time, so a renewal due at
# 50 ms goes out by 75 ms at the latest, well inside the 100 ms lease.
SLICE_S = 0.025
# A commanded step may exceed max speed x period by this factor (the worker's
# own speed monitor allows 2 %; CSV rounding is far below).
STEP_TOLERANCE = 1.05
# A setpoint that lands within this of the actual position, from further off,
# while the actual did not make the step itself (a braked axis, or one that a
# load dragged away before its drive faulted), is the setpoint taking the
# actual position, not a jump.
SNAP_TOLERANCE_DEG = 0.001
RANGE_TOLERANCE_DEG = 1e-4
# "No joint speeds up during an error stop" is judged on the worker's ring, at
# full precision, to one encoder count per cycle (finer the drives cannot see).
RAMP_COUNTS_PER_CYCLE = 1.0
# After an error stop's braking: how long the servos settle (and the ramp is
# still judged) before the reset.
SETTLE_S = 0.3
RESET_STILL_DEG = 0.001
# Longest a following error may take to trip its drive (error window 2-3 deg,
# the load drags at 30 deg/s): generous.
FAULT_ONSET_MAX_S = 1.0
STOP_WAIT_MAX_S = 5.0
MANUAL_STOP_MAX_S = 3.0
# The recorder's ring (recorder.Recorder's default): rows it holds.
RING_ROWS = 5000
# The soak's first cycle (the worker idles a few cycles before the gate is on).
START_CYCLE = 500
# Wall-clock patience for the threads the driver waits on (not robot time).
WALL_PATIENCE_S = 20.0

# Targets of the command (and of the CI test).
TARGET_MAX_STOP_DELAY_CYCLES = 1
TARGET_RSS_GROWTH_KIB = 16384
TARGET_TRACEMALLOC_TOP_GROWTH_KIB = 1024


class SoakError(RuntimeError):
    """The soak cannot go on (the worker died, a reply never came)."""


def _rss_kib() -> int:
    with open("/proc/self/statm", encoding="ascii") as f:
        resident_pages = int(f.read().split()[1])
    return resident_pages * os.sysconf("SC_PAGE_SIZE") // 1024


# ---- the cycle gate ------------------------------------------------------------------------
class CycleGate:
    """Lets a thread-transport worker on simulated time run only granted cycles.

    The worker calls its port's ``poll()`` (or ``wait()`` when idle) once at the
    start of every cycle; the gate wraps both so that each call first takes one
    granted cycle, waiting for a grant when none is left. An idle worker does
    not wait for wall time: its time is the driver's. ``emit`` is wrapped to
    count what the worker sent, so the driver knows when the Cell's event
    thread has delivered every reply of the cycles it granted.
    """

    def __init__(self, cell: Cell) -> None:
        if cell.transport != "thread" or not cell.config.sim_time:
            raise ValueError("the cycle gate needs a thread-transport cell on simulated time")
        port = getattr(cell, "_port", None)
        if port is None or not all(hasattr(port, n)
                                   for n in ("poll", "wait", "emit", "commands")):
            raise SoakError("the Cell's thread transport has no port with poll/wait/emit "
                            "and a commands queue: bench/soak.py's CycleGate needs updating")
        self.cell = cell
        self.port = port
        self.dt = cell.config.period_s
        self._cv = threading.Condition()
        self._credits = 0
        self._free = False
        self._parked = False
        self.cycles = 0             # cycles run through the gate
        # Replies and events the worker sent that the Cell's event thread has not
        # delivered yet (by identity: the thread transport passes the objects).
        self._undelivered: set[int] = set()
        self.received: list[int] = []  # ids of commands the worker took
        # Lease renewals and heartbeats never get a reply: not worth tracking.
        self._untracked = (c.HoldToRun, c.Heartbeat)
        self._poll = port.poll
        self._emit = port.emit
        port.poll = self._gated_poll
        port.wait = self._gated_wait
        port.emit = self._counted_emit
        cell.add_listener(self._on_item)

    # worker side
    def _take(self) -> None:
        with self._cv:
            while not self._free and self._credits == 0:
                self._parked = True
                self._cv.notify_all()
                self._cv.wait()
            self._parked = False
            if not self._free:
                self._credits -= 1
            self.cycles += 1

    def _gated_poll(self, *limit: int) -> list[c.Command]:
        self._take()
        cmds = self._poll(*limit)  # the port takes at most so many commands a cycle
        self.received.extend(cmd.id for cmd in cmds if isinstance(cmd, c.Command)
                             and not isinstance(cmd, self._untracked))
        return cmds

    def _gated_wait(self, timeout_s: float) -> list[c.Command]:
        return self._gated_poll()

    def _counted_emit(self, item: Reply | Event) -> None:
        with self._cv:
            self._undelivered.add(id(item))
        self._emit(item)

    def _on_item(self, item: Reply | Event) -> None:
        with self._cv:
            self._undelivered.discard(id(item))
            self._cv.notify_all()

    # driver side
    def grant(self, n: int) -> None:
        """Run ``n`` more cycles and return when the worker waits again."""
        worker = self.cell.worker
        with self._cv:
            self._credits += n
            self._cv.notify_all()
            deadline = time.monotonic() + WALL_PATIENCE_S
            while not (self._parked and self._credits == 0):
                if not worker.is_alive():
                    raise SoakError(f"the motion worker ended: {worker.crashed or 'no reason'}")
                if time.monotonic() > deadline:
                    raise SoakError(f"the worker did not finish {n} cycles within "
                                    f"{WALL_PATIENCE_S:g} s of wall time")
                self._cv.wait(0.05)
            # Every reply of these cycles delivered: waiters see them now.
            while self._undelivered:
                if time.monotonic() > deadline:
                    raise SoakError("the Cell's event thread did not deliver the replies")
                self._cv.wait(0.05)

    def release(self) -> None:
        """Let the worker run freely again (to shut it down)."""
        with self._cv:
            self._free = True
            self._cv.notify_all()


# ---- records -------------------------------------------------------------------------------
@dataclass
class StopMark:
    """An error stop to judge on the recording."""

    kind: str
    t_stop_s: float
    t_still_s: float = math.inf


@dataclass
class ResetMark:
    t_from_s: float
    t_to_s: float


@dataclass
class Tally:
    activities: int = 0
    programs_started: int = 0
    programs_completed: int = 0
    programs_stopped: int = 0
    programs_faulted: int = 0
    jogs: int = 0
    jogs_joint: int = 0
    jogs_cartesian: int = 0
    jogs_refused: int = 0
    manual_moves: int = 0
    manual_moves_resumed: int = 0
    faults_injected: int = 0
    faults_stopped_within_one_cycle: int = 0
    max_stop_delay_cycles: int = 0
    max_fault_onset_cycles: int = 0
    lease_stops_within_one_cycle: int = 0
    max_manual_stop_s: float = 0.0
    resets: int = 0
    resets_ok: int = 0
    max_reset_motion_deg: float = 0.0
    rows: int = 0
    rows_lost: int = 0
    max_setpoint_step_ratio: float = 0.0
    setpoint_jumps: int = 0
    setpoint_snaps: int = 0
    max_setpoint_snap_deg: float = 0.0
    stop_ramp_violations: int = 0
    max_stop_creep_deg: float = 0.0
    joint_range_violations: int = 0
    unexpected_errors: int = 0
    activity_failures: int = 0
    by_kind: dict[str, int] = field(default_factory=lambda: dict.fromkeys(FAULT_KINDS, 0))


# ---- the driver ------------------------------------------------------------------------------
class Soak:
    """One soak run: build with a cell and a seed, then :meth:`run`."""

    MAX_VIOLATIONS = 20  # messages kept per category

    def __init__(self, cell: Cell, seed: int, robot: Robot, programs: dict[str, Program],
                 workdir: Path) -> None:
        self.cell = cell
        self.seed = seed
        self.rng = random.Random(seed)
        self.robot = robot
        self.model = robot.model
        self.programs = programs
        self.workdir = workdir
        self.dt = cell.config.period_s
        self.vmax = np.array(self.model.max_speed_deg_s, dtype=float)
        self.lo = np.array(self.model.min_deg, dtype=float)
        self.hi = np.array(self.model.max_deg, dtype=float)
        self.bus: Any = getattr(cell.worker, "bus", None)
        if self.bus is None or not hasattr(self.bus, "inputs"):
            raise SoakError("the worker exposes no simulated bus (worker.bus.inputs): "
                            "bench/soak.py needs updating")
        self.gate = CycleGate(cell)
        self.tally = Tally()
        self.violations: list[str] = []
        self._per_category: dict[str, int] = {}
        self.t = 0.0                 # worker time of the last cycle run
        self.t_begin = 0.0
        self.mine: set[int] = set()  # ids this driver sent
        self.holding = False
        self.last_renew_t = -math.inf
        self.executor: Executor | None = None
        self._foreign: set[int] = set()
        self.activity = "start"
        self.activity_no = 0
        self._deck: list[str] = []
        self._chunk_no = 0
        self._chunk: Path | None = None
        self._prev_row: np.ndarray | None = None
        self._resets: list[ResetMark] = []
        self._expected_errors = 0
        # A checksum of when each activity started: equal for equal seeds when the
        # run replays exactly.
        self._digest = 0
        # The worker may be in its idle wait from before the gate: let it park.
        self.gate.grant(0)

    # ---- reporting -------------------------------------------------------------------
    def where(self) -> str:
        return (f"seed {self.seed}, activity #{self.activity_no} ({self.activity}), "
                f"worker time {self.t:.3f} s")

    def violation(self, category: str, what: str) -> None:
        """Note a failed check: ``[category] seed, activity, worker time: what``."""
        if category == "activity":
            self.tally.activity_failures += 1
        n = self._per_category.get(category, 0)
        self._per_category[category] = n + 1
        if n < self.MAX_VIOLATIONS:
            self.violations.append(f"[{category}] {self.where()}: {what}")

    # ---- time ------------------------------------------------------------------------
    def _step(self, n: int) -> None:
        self._sync_executor()
        if self.holding and self.t - self.last_renew_t >= LEASE_RENEW_S - 1e-9:
            self.send(c.HoldToRun(duration_s=LEASE_DURATION_S))
            self.last_renew_t = self.t + self.dt  # handled in the next cycle
        self.gate.grant(n)
        for _ in range(n):
            self.t += self.dt  # the same float additions as the worker's clock
        # Ids the worker took: the driver's are settled, the rest are the executor's.
        for cid in self.gate.received:
            if cid in self.mine:
                self.mine.discard(cid)
            elif self.executor is not None:
                self._foreign.add(cid)
        self.gate.received.clear()
        # The executor reacts to these cycles' replies before anyone looks at it.
        self._sync_executor()
        self._check_events()

    def advance(self, seconds: float) -> None:
        """Run the worker for ``seconds`` of its time, renewing the lease if held."""
        n = max(1, round(seconds / self.dt))
        chunk = max(1, int(SLICE_S / self.dt + 1e-9))
        while n > 0:
            k = min(n, chunk)
            self._step(k)
            n -= k

    def until(self, pred: Callable[[Status], bool], max_s: float, what: str,
              step_s: float = SLICE_S) -> Status:
        """Run until ``pred(status)``; a SoakError naming ``what`` after ``max_s``."""
        end = self.t + max_s
        k = max(1, round(step_s / self.dt))
        while True:
            st = self.cell.status()
            if pred(st):
                return st
            if self.t >= end:
                raise SoakError(f"{self.where()}: {what} did not happen within {max_s:g} s "
                                f"of worker time (group {st.group_state.value}, "
                                f"error {st.error!r})")
            self._step(k)

    def send(self, cmd: c.Command) -> int:
        if not isinstance(cmd, c.HoldToRun):
            self.mine.add(cmd.id)
        return self.cell.send(cmd)

    def final(self, cid: int) -> Reply | None:
        return next((r for r in self.cell.replies(cid) if r.final), None)

    def do(self, cmd: c.Command, max_s: float = 5.0) -> Reply:
        """Send and run cycles until the final reply."""
        cid = self.send(cmd)
        end = self.t + max_s
        while True:
            r = self.final(cid)
            if r is not None:
                return r
            if self.t >= end:
                raise SoakError(f"{self.where()}: no final reply to {cmd.type_name} "
                                f"within {max_s:g} s of worker time")
            self._step(1 if self.t < end - max_s + 10 * self.dt else 5)

    def must(self, cmd: c.Command, max_s: float = 5.0) -> Reply:
        r = self.do(cmd, max_s)
        if r.kind is not ReplyKind.DONE:
            raise SoakError(f"{self.where()}: {cmd.type_name} was {r.kind.value}: {r.reason}")
        return r

    def _sync_executor(self) -> None:
        """Before granting cycles: let the executor thread reach its next wait."""
        ex = self.executor
        if ex is None:
            return
        thread = getattr(ex, "_thread", None)
        deadline = time.monotonic() + WALL_PATIENCE_S
        while thread is not None and thread.is_alive():
            self._foreign = {cid for cid in self._foreign if self.final(cid) is None}
            if self._foreign or self.gate.port.commands.qsize() > 0:
                return  # blocked on a reply, or its next command is waiting
            if time.monotonic() > deadline:
                raise SoakError(f"{self.where()}: the program executor did not send its "
                                "next command")
            time.sleep(0.0002)
        self._foreign.clear()

    def _check_events(self) -> None:
        for ev in self.cell.events():
            if ev.severity.value != "error":
                continue
            if ev.code in ("error_stop", "estop") and self._expected_errors > 0:
                continue
            self.tally.unexpected_errors += 1
            self.violation("error_event", f"unexpected error event {ev.code} at {ev.t_s:.3f} s: "
                           f"{ev.message.splitlines()[0] if ev.message else ''}")

    # ---- recording -------------------------------------------------------------------
    def _rotate_recording(self) -> None:
        """Close the current CSV and open the next one in the same cycle (no row lost)."""
        old = self._chunk
        self._chunk_no += 1
        new = self.workdir / f"chunk{self._chunk_no:05d}.csv"
        ids = []
        if old is not None:
            ids.append(self.send(c.StopRecording()))
        ids.append(self.send(c.StartRecording(str(new))))
        self._step(1)
        for cid in ids:
            r = self.final(cid)
            if r is None or r.kind is not ReplyKind.DONE:
                raise SoakError(f"{self.where()}: recording rotation failed: {r}")
        self._chunk = new
        if old is not None:
            self._analyse(old)

    def _analyse(self, path: Path) -> None:
        resets, self._resets = self._resets, []
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        path.unlink()
        if data.size == 0:
            return
        if data.shape[1] != len(COLUMNS):
            raise SoakError(f"{self.where()}: {path.name} has {data.shape[1]} columns")
        self.tally.rows += len(data)
        if self._prev_row is not None:
            data = np.vstack((self._prev_row, data))
        self._prev_row = data[-1:].copy()
        t = data[:, 0]
        cmd = data[:, 1:7]
        act = data[:, 7:13]
        # Ranges, commanded and actual.
        out = ((cmd < self.lo - RANGE_TOLERANCE_DEG) | (cmd > self.hi + RANGE_TOLERANCE_DEG)
               | (act < self.lo - RANGE_TOLERANCE_DEG) | (act > self.hi + RANGE_TOLERANCE_DEG))
        if out.any():
            self.tally.joint_range_violations += int(out.sum())
            r, j = np.argwhere(out)[0]
            self.violation("range", f"J{j + 1} outside its range at {t[r]:.3f} s: commanded "
                           f"{cmd[r, j]:.4f}, actual {act[r, j]:.4f} deg "
                           f"(range {self.lo[j]:g}..{self.hi[j]:g})")
        if len(data) < 2:
            return
        dts = np.diff(t)
        lost = (dts > 1.5 * self.dt) | (dts < 0.5 * self.dt)
        if lost.any():
            self.tally.rows_lost += int(lost.sum())
            i = int(np.flatnonzero(lost)[0])
            self.violation("recording", f"recording gap between {t[i]:.4f} and {t[i + 1]:.4f} s")
        dq = np.diff(cmd, axis=0)
        ratio = np.abs(dq) / (self.vmax * self.dt)
        to_actual = _to_actual(cmd, act, dq)
        snap = (ratio > 1.0) & to_actual
        if snap.any():
            self.tally.setpoint_snaps += int(snap.sum())
            self.tally.max_setpoint_snap_deg = max(self.tally.max_setpoint_snap_deg,
                                                   float(np.abs(dq[snap]).max()))
        judged = np.where(snap, 0.0, ratio)
        worst = float(judged.max())
        self.tally.max_setpoint_step_ratio = max(self.tally.max_setpoint_step_ratio, worst)
        jump = judged > STEP_TOLERANCE
        if jump.any():
            self.tally.setpoint_jumps += int(jump.sum())
            r, j = np.argwhere(jump)[0]
            self.violation("jump", f"setpoint jump of J{j + 1} at {t[r + 1]:.4f} s: "
                           f"{dq[r, j]:+.4f} deg in one cycle ({ratio[r, j]:.2f} x max speed)")
        for rm in resets:
            sel = (t[1:] >= rm.t_from_s - 1e-7) & (t[1:] <= rm.t_to_s + 1e-7)
            if sel.any():
                moved = float(np.abs(dq[sel]).max())
                self.tally.max_reset_motion_deg = max(self.tally.max_reset_motion_deg, moved)
                if moved > RESET_STILL_DEG:
                    self.violation("reset", f"the robot moved {moved:.4f} deg in one cycle around "
                                   f"the reset at {rm.t_from_s:.3f} s")

    def _samples(self, seconds: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The last ``seconds`` of cycles: worker time, commanded and actual joints."""
        n = int(seconds / self.dt) + 2
        if hasattr(self.cell, "samples_since"):
            rec, _, _ = self.cell.samples_since(max(0, self.cell.samples_head() - n))
            return (np.asarray(rec["t_s"], dtype=float),
                    np.asarray(rec["cmd_q_deg"], dtype=float),
                    np.asarray(rec["act_q_deg"], dtype=float))
        # Before the Cell had a sample ring: the recorder's ring (every cycle while
        # recording, which the soak always is).
        rows = np.asarray(self.cell.worker.recorder.ring, dtype=float)
        rows = rows.reshape(-1, len(COLUMNS))[-n:]
        return rows[:, 0], rows[:, 1:7], rows[:, 7:13]

    def _check_ramp(self, mark: StopMark) -> None:
        """From the ErrorStop cycle to the end of the settling after standstill, no
        joint's commanded speed grows, except where a setpoint takes the actual
        position of an axis that did not move (its drive is off).

        Judged on the Cell's per-cycle sample ring at full precision (the CSV's 6
        decimals are too coarse for a creep of a few thousandths of a degree).
        """
        t, cmd, act = self._samples(self.t - mark.t_stop_s + 4 * self.dt)
        keep = (t >= mark.t_stop_s - 1.5 * self.dt) & (t <= mark.t_still_s + SETTLE_S + 1e-7)
        t, cmd, act = t[keep], cmd[keep], act[keep]
        if len(t) < 3 or t[0] > mark.t_stop_s - 0.5 * self.dt:
            self.violation("ramp", f"{mark.kind}: the sample ring no longer holds the stop "
                           f"at {mark.t_stop_s:.4f} s")
            return
        dq = np.diff(cmd, axis=0)
        speed = np.abs(dq) / np.diff(t)[:, None]
        to_actual = _to_actual(cmd, act, dq)
        tol = RAMP_COUNTS_PER_CYCLE / (np.asarray(self.robot.counts_per_deg) * self.dt)
        grow = (np.diff(speed, axis=0) > tol) & ~to_actual[1:]
        if grow.any():
            self.tally.stop_ramp_violations += 1
            # The joint that moves furthest after its speed first grows.
            firsts = {int(j): int(np.flatnonzero(grow[:, j])[0])
                      for j in np.flatnonzero(grow.any(axis=0))}
            moved = {j: float(np.abs(dq[r + 1:, j]).sum()) for j, r in firsts.items()}
            j = max(moved, key=moved.__getitem__)
            r, back = firsts[j], moved[j]
            self.tally.max_stop_creep_deg = max(self.tally.max_stop_creep_deg, back)
            self.violation("ramp", f"{mark.kind}: J{j + 1}'s commanded speed grows from "
                           f"{speed[r, j]:.4f} to {speed[r + 1, j]:.4f} deg/s at "
                           f"{t[r + 2]:.4f} s, {t[r + 2] - mark.t_stop_s:.3f} s after the "
                           f"ErrorStop; it moves {back:.6f} deg more")

    # ---- modes and power ----------------------------------------------------------------
    def _ensure(self, mode: c.OperatingMode) -> None:
        st = self.cell.status()
        if st.mode is not mode:
            self.must(c.SetMode(mode))
        st = self.cell.status()
        if not st.powered:
            self.must(c.Power(on=True))

    def _draw_fault(self) -> str:
        if not self._deck:
            self._deck = list(FAULT_KINDS)
            self.rng.shuffle(self._deck)
        return self._deck.pop()

    # ---- the schedule --------------------------------------------------------------------
    def begin(self) -> None:
        """Sync the clocks, power on, start recording."""
        # Sync the driver's clock with the worker's: a reply makes the worker
        # publish the status of the cycle that handled it.
        self.do(c.ResetCycleStats())
        st = self.cell.status()
        self.t = st.t_s
        # Start on a fixed cycle number, whatever ran before the gate: the status is
        # published every few cycles, so the phase matters for a replay.
        n = START_CYCLE - st.cycle.cycles
        if n <= 0:
            raise SoakError(f"the worker ran {st.cycle.cycles} cycles before the soak "
                            f"began (expected fewer than {START_CYCLE})")
        self._step(n)
        self.must(c.Power(on=True))
        self._rotate_recording()
        self.t_begin = self.t

    def release(self) -> None:
        """Stop recording and let the worker run freely (for the Cell to shut it down)."""
        with contextlib.suppress(Exception):
            self.send(c.StopRecording())
        self.gate.release()

    def run(self, robot_s: float, between: Callable[[float], None] | None = None) -> None:
        """Activities back to back for ``robot_s`` of worker time; ``between(elapsed_s)``
        is called before each one (the memory watch takes its snapshots there)."""
        self.begin()
        t0 = self.t_begin
        while self.t - t0 < robot_s:
            if between is not None:
                between(self.t - t0)
            self.activity_no += 1
            self.tally.activities += 1
            fault = self._draw_fault() if self.rng.random() < 0.5 else ""
            left = robot_s - (self.t - t0)
            kinds = ["program", "jog_joint", "jog_cartesian", "manual_move"]
            weights = [0.35, 0.25, 0.2, 0.2]
            if fault == "lease_loss":
                kinds, weights = kinds[1:], weights[1:]
            kind = self.rng.choices(kinds, weights)[0]
            self.activity = kind + (f" + {fault}" if fault else "")
            self._digest = zlib.crc32(f"{self.activity_no}:{self.t - t0:.6f}".encode(),
                                      self._digest)
            if kind == "program":
                self._program(fault, left)
            elif kind == "manual_move":
                self._manual_move(fault)
            else:
                self._jog(kind, fault)
            self._rotate_recording()
        self.activity = "end"

    # ---- faults ---------------------------------------------------------------------------
    def _fault_visible(self, kind: str, axis: int) -> bool:
        """The simulated bus's feedback, as the worker read it after this cycle."""
        inp = self.bus.inputs
        if kind == "comm_loss":
            return not inp.link_ok
        st = state_of(inp.statusword[axis - 1])
        return st in (DriveState.FAULT, DriveState.FAULT_REACTION_ACTIVE)

    def _inject(self, kind: str) -> None:
        """Inject ``kind`` now, judge the stop, clear the cause, reset, power on again."""
        axis = self.rng.randint(1, 6)
        self.tally.faults_injected += 1
        self.tally.by_kind[kind] += 1
        self._expected_errors += 1
        cmd: c.Command = (c.EmergencyStop() if kind == "estop"
                          else c.InjectFault(kind=kind, axis=axis))
        cid = self.send(cmd)
        t_handled = self.t + self.dt
        onset = t_handled if kind == "estop" else None
        stopped = None
        seq = self.cell.status().seq
        limit = round(FAULT_ONSET_MAX_S / self.dt) + 10
        for _ in range(limit):
            self._step(1)
            if onset is None and self._fault_visible(kind, axis):
                onset = self.t
            st = self.cell.status()
            if st.seq != seq:
                seq = st.seq
                if stopped is None and st.group_state is GroupState.ERROR_STOP:
                    stopped = st.t_s
            if onset is not None and stopped is not None:
                break
        r = self.final(cid)
        if r is None or r.kind is not ReplyKind.DONE:
            raise SoakError(f"{self.where()}: {kind} injection was not done: {r}")
        what = f"{kind}" + ("" if kind == "estop" else f" on A{axis}")
        if onset is None or stopped is None:
            self.violation("stop", f"{what} injected at {t_handled:.3f} s: "
                           + ("the fault never reached the feedback" if onset is None
                              else "no status showed ErrorStop")
                           + f" within {FAULT_ONSET_MAX_S:g} s")
            self.tally.max_stop_delay_cycles = max(self.tally.max_stop_delay_cycles, limit)
            stopped = stopped if stopped is not None else self.t
        else:
            delay = round((stopped - onset) / self.dt)
            self.tally.max_stop_delay_cycles = max(self.tally.max_stop_delay_cycles, delay)
            self.tally.max_fault_onset_cycles = max(self.tally.max_fault_onset_cycles,
                                                    round((onset - t_handled) / self.dt))
            if 0 <= delay <= TARGET_MAX_STOP_DELAY_CYCLES:
                self.tally.faults_stopped_within_one_cycle += 1
            else:
                self.violation("stop", f"{what}: the fault reached the controller at "
                               f"{onset:.4f} s, the first status in ErrorStop is at "
                               f"{stopped:.4f} s ({delay} cycles)")
        mark = StopMark(what, stopped)
        # Standstill: the braking ramp done (and after an E-stop the drives off).
        st = self.until(lambda s: s.group_state is GroupState.ERROR_STOP
                        and s.tcp_speed_mm_s < 1e-9 and s.active_command == ""
                        and (not s.estop_latched or not s.powered), STOP_WAIT_MAX_S,
                        f"standstill after the {what}", step_s=self.dt * 5)
        mark.t_still_s = st.t_s
        self.holding = False
        self.advance(SETTLE_S)  # the servos settle on the stopped setpoints
        self._check_ramp(mark)
        if kind == "comm_loss":
            self.must(c.InjectFault(kind="comm_restore"))
            self.advance(0.05)
        self._reset()
        self._expected_errors -= 1

    def _reset(self) -> None:
        before = self.cell.status()
        t_from = self.t
        self.tally.resets += 1
        r = self.do(c.Reset(), 5.0)
        self.advance(0.2)
        after = self.cell.status()
        self._resets.append(ResetMark(t_from, self.t))
        moved = max(max(abs(a - b) for a, b in zip(before.cmd_joints_deg,
                                                   after.cmd_joints_deg, strict=True)),
                    max(abs(a - b) for a, b in zip(before.joints_deg, after.joints_deg,
                                                   strict=True)))
        self.tally.max_reset_motion_deg = max(self.tally.max_reset_motion_deg, moved)
        ok = (r.kind is ReplyKind.DONE
              and after.group_state in (GroupState.DISABLED, GroupState.STANDBY)
              and not after.error and not after.estop_latched and not any(after.drive_errors)
              and after.tcp_speed_mm_s < 1e-9 and moved <= RESET_STILL_DEG)
        if ok:
            self.tally.resets_ok += 1
        else:
            self.violation("reset", f"reset: {r.kind.value} {r.reason!r}, then group "
                           f"{after.group_state.value}, error {after.error!r}, drive errors "
                           f"{after.drive_errors}, joints moved {moved:.4f} deg")
            raise SoakError(f"{self.where()}: the reset did not recover the cell")

    # ---- activities ------------------------------------------------------------------------
    def _program(self, fault: str, left_s: float) -> None:
        self._ensure(c.OperatingMode.AUTOMATIC)
        name = self.rng.choices(sorted(self.programs),
                                [0.15 if n.startswith("paper") else 1.0
                                 for n in sorted(self.programs)])[0]
        self.activity += f" {name}"
        # A fault or the operator's Stop at a random moment; or run to the end.
        stop_at = self.rng.uniform(0.5, 40.0)
        if not fault and self.rng.random() < 0.5:
            stop_at = math.inf
        stop_at = min(stop_at, max(left_s, 1.0))
        ex = Executor(self.cell, self.programs[name])
        self.executor = ex
        self.tally.programs_started += 1
        t_start = self.t
        try:
            ex.run()
            while ex.state is RunState.RUNNING and self.t - t_start < stop_at:
                self._step(max(1, round(SLICE_S / self.dt)))
            if fault and ex.state is RunState.RUNNING:
                self._inject(fault)
                self._wait_executor(ex)
                if ex.state is not RunState.ERROR:
                    self.violation("activity", f"the program is {ex.state.value} after "
                                   f"the {fault}, not Error")
                self.tally.programs_faulted += 1
                return
            if ex.state is RunState.RUNNING:
                ex.stop()
                self._wait_executor(ex)
                self.until(lambda s: not s.moving and s.tcp_speed_mm_s < 1e-9,
                           STOP_WAIT_MAX_S, "standstill after Stop")
                self.tally.programs_stopped += 1
            else:
                self._wait_executor(ex)
                if ex.state is RunState.IDLE and ex.status().message == "program finished":
                    self.tally.programs_completed += 1
                else:
                    self.violation("activity", f"program {name} ended {ex.state.value}: "
                                   f"{ex.status().message}")
            if fault:  # the program ended before the fault's moment: at standstill
                self._inject(fault)
        finally:
            self.executor = None

    def _wait_executor(self, ex: Executor) -> None:
        end = self.t + STOP_WAIT_MAX_S
        thread = getattr(ex, "_thread", None)
        while thread is not None and thread.is_alive():
            if self.t > end:
                raise SoakError(f"{self.where()}: the executor did not end")
            self._step(5)

    def _jog(self, kind: str, fault: str) -> None:
        self._ensure(c.OperatingMode.MANUAL)
        self.must(c.SetSpeedMode(self.rng.choice(list(c.SpeedMode))))
        st = self.cell.status()
        if kind == "jog_joint":
            axis = self.rng.randint(1, 6)
            i = axis - 1
            q = st.cmd_joints_deg[i]
            # Away from the nearer limit mostly, into it sometimes.
            toward_hi = (self.hi[i] - q) > (q - self.lo[i])
            direction = 1 if (toward_hi ^ (self.rng.random() < 0.2)) else -1
            cmd: c.Command = c.JogJoint(axis=axis, direction=direction)
            self.activity += f" J{axis}{'+' if direction > 0 else '-'}"
        else:
            cart = self.rng.choice(list(c.CartesianAxis))
            direction = self.rng.choice((1, -1))
            cmd = c.JogCartesian(axis=cart, direction=direction)
            self.activity += f" {cart.value}{'+' if direction > 0 else '-'}"
        self.activity += f" {st.speed_mode.value}"
        duration = self.rng.uniform(0.2, 3.0)
        self.holding = True
        self.last_renew_t = -math.inf
        self.advance(0.02)
        jid = self.send(cmd)
        self._step(1)
        first = self.cell.replies(jid)
        if first and first[0].kind is ReplyKind.REJECTED:
            self.tally.jogs_refused += 1
            self.holding = False
            if fault and fault != "lease_loss":
                self._inject(fault)
            return
        self.tally.jogs += 1
        if kind == "jog_joint":
            self.tally.jogs_joint += 1
        else:
            self.tally.jogs_cartesian += 1
        fault_at = self.rng.uniform(0.05, duration) if fault else math.inf
        t0 = self.t
        while self.t - t0 < min(duration, fault_at) and self.final(jid) is None:
            self.advance(LEASE_RENEW_S)
        if fault == "lease_loss" and self.final(jid) is None:
            self._lease_loss(jid, jog=True)
        elif fault and fault != "lease_loss":
            self._inject(fault)
        else:
            self.must(c.JogStop())
            t_rel = self.t
            r = self._finish_manual(jid, "the jog's stop", t_rel)
            if r.kind is not ReplyKind.DONE:
                self.violation("activity", f"the jog ended {r.kind.value}: {r.reason}")
        self.holding = False

    def _finish_manual(self, cid: int, what: str, t_from: float) -> Reply:
        self.until(lambda s: self.final(cid) is not None, MANUAL_STOP_MAX_S, what,
                   step_s=self.dt * 5)
        st = self.until(lambda s: s.group_state is GroupState.STANDBY
                        and s.tcp_speed_mm_s < 1e-9, MANUAL_STOP_MAX_S, what,
                        step_s=self.dt * 5)
        self.tally.max_manual_stop_s = max(self.tally.max_manual_stop_s, st.t_s - t_from)
        r = self.final(cid)
        assert r is not None
        return r

    def _random_joints(self) -> tuple[float, ...]:
        span = self.hi - self.lo
        lo, hi = self.lo + 0.15 * span, self.hi - 0.15 * span
        return tuple(round(self.rng.uniform(float(a), float(b)), 3)
                     for a, b in zip(lo, hi, strict=True))

    def _manual_move(self, fault: str) -> None:
        self._ensure(c.OperatingMode.MANUAL)
        target = self._random_joints()
        cmd = c.MoveJ(joints_deg=target, speed_percent=round(self.rng.uniform(10, 60), 1))
        self.activity += f" MoveJ {target} {cmd.speed_percent} %"
        self.holding = True
        self.last_renew_t = -math.inf
        self.advance(0.02)
        mid = self.send(cmd)
        self.tally.manual_moves += 1
        fault_at = self.rng.uniform(0.1, 4.0) if fault else math.inf
        t0 = self.t
        while self.final(mid) is None and self.t - t0 < fault_at:
            self.advance(LEASE_RENEW_S)
            if self.t - t0 > 120.0:
                raise SoakError(f"{self.where()}: the MANUAL MoveJ did not finish in 120 s")
        r = self.final(mid)
        if r is not None:
            if r.kind is not ReplyKind.DONE:
                self.violation("activity", f"the MANUAL MoveJ ended {r.kind.value}: {r.reason}")
            self.holding = False
            if fault and fault != "lease_loss":
                self._inject(fault)
            return
        if fault == "lease_loss":
            self._lease_loss(mid, jog=False)
        else:
            self._inject(fault)
        self.holding = False

    def _lease_loss(self, cid: int, jog: bool) -> None:
        """Stop renewing the lease; the jog must stop / the move pause at its expiry."""
        self.tally.faults_injected += 1
        self.tally.by_kind["lease_loss"] += 1
        self.holding = False
        lease_until = self.last_renew_t + LEASE_DURATION_S
        expiry = self.t
        while expiry <= lease_until:
            expiry += self.dt
        seen = None
        seq = self.cell.status().seq
        n_max = round((expiry - self.t) / self.dt) + 10
        for _ in range(n_max):
            self._step(1)
            st = self.cell.status()
            if st.seq != seq:
                seq = st.seq
                if not st.lease_alive and (st.paused or jog or self.final(cid) is not None):
                    seen = st.t_s
                    break
        if seen is None:
            self.violation("stop", f"lease loss: no status without the lease within "
                           f"{n_max} cycles of its expiry at {expiry:.4f} s")
            delay = n_max
        else:
            delay = round((seen - expiry) / self.dt)
            if 0 <= delay <= TARGET_MAX_STOP_DELAY_CYCLES:
                self.tally.faults_stopped_within_one_cycle += 1
                self.tally.lease_stops_within_one_cycle += 1
            else:
                self.violation("stop", f"lease loss: the lease expired at {expiry:.4f} s, "
                               f"the first status showing it is at {seen:.4f} s "
                               f"({delay} cycles)")
        self.tally.max_stop_delay_cycles = max(self.tally.max_stop_delay_cycles, delay)
        if jog:
            r = self._finish_manual(cid, "the jog's stop after lease loss", expiry)
            if r.kind is not ReplyKind.DONE:
                self.violation("activity", f"the jog ended {r.kind.value} after lease loss: "
                               f"{r.reason}")
            return
        st = self.until(lambda s: s.paused and s.tcp_speed_mm_s < 1e-9, MANUAL_STOP_MAX_S,
                        "the paused MoveJ's standstill", step_s=self.dt * 5)
        self.tally.max_manual_stop_s = max(self.tally.max_manual_stop_s, st.t_s - expiry)
        # The operator holds again and resumes, or abandons the move.
        self.holding = True
        self.last_renew_t = -math.inf
        self.advance(0.02)
        if self.rng.random() < 0.5:
            self.must(c.Resume())
            self.tally.manual_moves_resumed += 1
            self.until(lambda s: self.final(cid) is not None, 120.0, "the resumed MoveJ")
        else:
            self.do(c.Abort())
            self.until(lambda s: self.final(cid) is not None, MANUAL_STOP_MAX_S,
                       "the aborted MoveJ")
        r = self.final(cid)
        assert r is not None
        self.holding = False
        self.until(lambda s: s.group_state is GroupState.STANDBY and s.tcp_speed_mm_s < 1e-9,
                   MANUAL_STOP_MAX_S, "standstill after the MoveJ")


def _to_actual(cmd: np.ndarray, act: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Per cycle and joint: the setpoint took the actual position (rows of
    commanded and actual joints; ``dq`` their commanded steps).

    It lands on the actual position the worker read (the previous row's: the
    feedback of the previous exchange) or on this row's, from further off, and
    the actual did not make the step itself (a braked axis, or one a load
    dragged away; a coupled wrist joint may still move a little)."""
    gap_before = np.abs(cmd[:-1] - act[:-1])
    gap = np.minimum(np.abs(cmd[1:] - act[:-1]), np.abs(cmd[1:] - act[1:]))
    return ((gap < SNAP_TOLERANCE_DEG) & (gap_before > gap)
            & (np.abs(np.diff(act, axis=0)) < 0.5 * np.abs(dq)))


# ---- the whole run ------------------------------------------------------------------------------
def load_programs(robot: Robot, folder: Path = PROGRAMS_DIR) -> dict[str, Program]:
    progs = {}
    for path in sorted(folder.glob("*.txt")):
        res = compile_program(path.read_text(encoding="utf-8"), file=str(path), robot=robot)
        if not res.ok or res.program is None:
            raise SoakError(f"{path}: does not compile: "
                            + "; ".join(d.render() for d in res.diagnostics)[:500])
        progs[path.name] = res.program
    if not progs:
        raise SoakError(f"no programs in {folder}")
    return progs


class MemoryWatch:
    """RSS, tracemalloc and collector figures from ``growth_from_s`` to the end,
    and at the end the cyclic garbage the worker's collections left behind.

    tracemalloc slows every allocation about tenfold, so it traces only from
    ``warmup_s`` before the first snapshot: long enough for the recorder's
    ring (5000 cycles) to have turned over once, so that ring rows that merely
    replaced older ones are not counted as growth. RSS is taken net of
    tracemalloc's own memory.
    """

    def __init__(self, growth_from_s: float, warmup_s: float, trace: bool = True) -> None:
        self.growth_from_s = growth_from_s

        self.warmup_s = warmup_s if trace else 0.0
        self.trace = trace
        self.trace_start_s: float | None = None
        self.started_tracing = False
        self.base: tracemalloc.Snapshot | None = None
        self.base_s = 0.0
        self.rss_base = 0
        self.objects_base = 0
        # (elapsed, RSS, traced bytes) once per activity: the second half of the
        # window from these tells a plateau from a slope without a second snapshot.
        self.samples: list[tuple[float, int, int]] = []
        self.traced_base = 0

    @staticmethod
    def rss_net_kib() -> int:
        return _rss_kib() - tracemalloc.get_tracemalloc_memory() // 1024

    def __call__(self, elapsed_s: float) -> None:
        if self.base is not None:
            self.samples.append((elapsed_s, self.rss_net_kib(),
                                 tracemalloc.get_traced_memory()[0]))
        if self.trace_start_s is None and elapsed_s >= self.growth_from_s - self.warmup_s:
            self.trace_start_s = elapsed_s
            if self.trace and not tracemalloc.is_tracing():
                tracemalloc.start()
                self.started_tracing = True
        if (self.base is None and self.trace_start_s is not None
                and elapsed_s >= self.growth_from_s
                and elapsed_s - self.trace_start_s >= self.warmup_s):
            self.base = (tracemalloc.take_snapshot() if tracemalloc.is_tracing()
                         else tracemalloc.Snapshot([], 1))
            self.base_s = elapsed_s
            # After the snapshot: it is still there at the end, when these are
            # taken again before the end's snapshot.
            self.rss_base = self.rss_net_kib()
            self.traced_base = tracemalloc.get_traced_memory()[0]
            self.objects_base = _tracked_objects()

    def finish(self, elapsed_s: float) -> dict[str, Any]:
        out: dict[str, Any] = {"growth_window_s": 0.0, "rss_growth_kib": 0,
                               "tracemalloc_total_growth_kib": 0.0,
                               "tracemalloc_top_growth_kib": 0.0,
                               "tracemalloc_top_growth_at": "", "gc_objects_growth": 0,
                               "rss_growth_second_half_kib": 0,
                               "tracemalloc_total_growth_second_half_kib": 0.0}
        if self.base is not None:
            rss_now = self.rss_net_kib()
            traced_now = tracemalloc.get_traced_memory()[0]
            objects_now = _tracked_objects()
            mid = (self.base_s + elapsed_s) / 2
            _, rss_mid, traced_mid = next((x for x in self.samples if x[0] >= mid),
                                          (elapsed_s, rss_now, traced_now))
            out.update({
                "growth_window_s": round(elapsed_s - self.base_s, 1),
                "rss_growth_kib": rss_now - self.rss_base,
                "rss_growth_second_half_kib": rss_now - rss_mid,
                "gc_objects_growth": objects_now - self.objects_base,
                "tracemalloc_total_growth_kib": round((traced_now - self.traced_base) / 1024, 1),
                "tracemalloc_total_growth_second_half_kib": round(
                    (traced_now - traced_mid) / 1024, 1),
            })
            if tracemalloc.is_tracing():
                stats = tracemalloc.take_snapshot().compare_to(self.base, "lineno")
                top = max(stats, key=lambda s: s.size_diff) if stats else None
                if top is not None:
                    name, lineno = _line(top)
                    out["tracemalloc_top_growth_kib"] = round(top.size_diff / 1024, 1)
                    out["tracemalloc_top_growth_at"] = f"{Path(name).name}:{lineno}"
        out["rss_end_kib"] = self.rss_net_kib()
        if self.started_tracing:
            tracemalloc.stop()
        # With automatic collection off, cyclic garbage that survived a young
        # collection waits in generation 1 for the worker's own collections.
        # Count what is left (the run is over: collecting now changes nothing
        # the soak judged).
        gc.collect(0)
        out["gc_gen1_garbage_objects"] = gc.collect(1)
        return out


def _line(stat: tracemalloc.StatisticDiff) -> tuple[str, int]:
    frame = stat.traceback[0]
    return frame.filename, frame.lineno


def _tracked_objects() -> int:
    """Objects the collector tracks, after the young collection the worker does
    every cycle anyway (the driver allocated while the worker waited)."""
    gc.collect(0)
    return len(gc.get_objects())


def soak(robot_seconds: float, seed: int, period_s: float = 0.002,
         growth_from_s: float | None = None, trace: bool = True) -> dict[str, Any]:
    """Run the soak for ``robot_seconds`` of worker time; returns the flat result.

    Memory growth is measured from ``growth_from_s`` of robot time (default: the
    end of the first quarter) to the end of the run; ``trace=False`` leaves
    tracemalloc off (RSS and the collector's figures only, about 10x faster).
    """
    robot = load_robot()
    programs = load_programs(robot)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    workdir = Path(tempfile.mkdtemp(prefix="er50-soak-"))
    result: dict[str, Any] = {"seed": seed, "period_ms": period_s * 1e3}
    warmup = RING_ROWS * period_s + 5.0
    watch = MemoryWatch(robot_seconds / 4 if growth_from_s is None else growth_from_s, warmup,
                        trace)
    fatal = ""
    try:
        cell = Cell(transport="thread", sim_time=True, period_s=period_s,
                    mode=c.OperatingMode.AUTOMATIC, initial_joints_deg=START_JOINTS_DEG)
        with cell:
            driver = Soak(cell, seed, robot, programs, workdir)
            threads_start = threading.active_count()
            threads_max = threads_start

            def between(elapsed_s: float) -> None:
                nonlocal threads_max
                threads_max = max(threads_max, threading.active_count())
                watch(elapsed_s)

            try:
                driver.run(robot_seconds, between)
            except SoakError as exc:
                fatal = str(exc)
            except Exception as exc:  # a bug in the driver or a surprise from the cell
                import traceback

                last = traceback.extract_tb(exc.__traceback__)[-1]
                fatal = (f"{driver.where()}: internal error {type(exc).__name__}: {exc} "
                         f"({Path(last.filename).name}:{last.lineno})")
            finally:
                threads_end = threading.active_count()
                threads_max = max(threads_max, threads_end)
                robot_s = driver.t - driver.t_begin
                memory = watch.finish(robot_s)
                cycles = driver.gate.cycles
                driver.release()
        tally, violations = driver.tally, driver.violations
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
        if watch.started_tracing and tracemalloc.is_tracing():
            tracemalloc.stop()
    t = tally
    result.update({
        "robot_s": round(robot_s, 3),
        "wall_s": round(time.perf_counter() - wall0, 2),
        "cpu_s": round(time.process_time() - cpu0, 2),
        "cycles": cycles,
        "activities": t.activities,
        "programs_started": t.programs_started,
        "programs_completed": t.programs_completed,
        "programs_stopped": t.programs_stopped,
        "programs_faulted": t.programs_faulted,
        "jogs": t.jogs,
        "jogs_joint": t.jogs_joint,
        "jogs_cartesian": t.jogs_cartesian,
        "jogs_refused": t.jogs_refused,
        "manual_moves": t.manual_moves,
        "manual_moves_resumed": t.manual_moves_resumed,
        "faults_injected": t.faults_injected,
        **{f"faults_{k}": v for k, v in t.by_kind.items()},
        "faults_stopped_within_one_cycle": t.faults_stopped_within_one_cycle,
        "lease_stops_within_one_cycle": t.lease_stops_within_one_cycle,
        "max_stop_delay_cycles": t.max_stop_delay_cycles,
        "max_fault_onset_cycles": t.max_fault_onset_cycles,
        "max_manual_stop_s": round(t.max_manual_stop_s, 4),
        "resets": t.resets,
        "resets_ok": t.resets_ok,
        "max_reset_motion_deg": round(t.max_reset_motion_deg, 6),
        "recorded_rows": t.rows,
        "recorded_rows_lost": t.rows_lost,
        "max_setpoint_step_ratio": round(t.max_setpoint_step_ratio, 4),
        "setpoint_jumps": t.setpoint_jumps,
        "setpoint_snaps": t.setpoint_snaps,
        "max_setpoint_snap_deg": round(t.max_setpoint_snap_deg, 4),
        "stop_ramp_violations": t.stop_ramp_violations,
        "max_stop_creep_deg": round(t.max_stop_creep_deg, 6),
        "joint_range_violations": t.joint_range_violations,
        "unexpected_errors": t.unexpected_errors,
        "activity_failures": t.activity_failures,
        **memory,
        "threads_start": threads_start,
        "threads_end": threads_end,
        "threads_max": threads_max,
        "schedule_crc32": driver._digest,
        "fatal": fatal,
        "violations": violations,
    })
    return result


def missed(result: dict[str, Any]) -> list[str]:
    """The targets ``result`` misses, as text (see bench/_targets.py)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _targets import missed_targets

    r = result
    out = missed_targets([
        ("faults_not_stopped_within_one_cycle",
         r["faults_injected"] - r["faults_stopped_within_one_cycle"], "<=", 0),
        ("max_stop_delay_cycles", r["max_stop_delay_cycles"], "<=",
         TARGET_MAX_STOP_DELAY_CYCLES),
        ("max_setpoint_step_ratio", r["max_setpoint_step_ratio"], "<=", STEP_TOLERANCE),
        ("stop_ramp_violations", r["stop_ramp_violations"], "<=", 0),
        ("joint_range_violations", r["joint_range_violations"], "<=", 0),
        ("recorded_rows_lost", r["recorded_rows_lost"], "<=", 0),
        ("resets_failed", r["resets"] - r["resets_ok"], "<=", 0),
        ("max_reset_motion_deg", r["max_reset_motion_deg"], "<=", RESET_STILL_DEG),
        ("unexpected_errors", r["unexpected_errors"], "<=", 0),
        ("activity_failures", r["activity_failures"], "<=", 0),
        ("rss_growth_kib", r["rss_growth_kib"], "<=", TARGET_RSS_GROWTH_KIB),
        ("tracemalloc_top_growth_kib", r["tracemalloc_top_growth_kib"], "<=",
         TARGET_TRACEMALLOC_TOP_GROWTH_KIB),
        ("threads_growth", r["threads_end"] - r["threads_start"], "<=", 0),
    ])
    if r["fatal"]:
        out.insert(0, f"fatal: {r['fatal']}")
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot-minutes", type=float, default=60.0,
                        help="robot (worker) time to run, minutes (default 60)")
    parser.add_argument("--seed", type=int, default=1, help="the schedule's seed (default 1)")
    parser.add_argument("--period-ms", type=float, default=2.0,
                        help="the worker's cycle period, 1..8 ms (default 2)")
    parser.add_argument("--no-tracemalloc", action="store_true",
                        help="RSS and collector figures only (about 10x faster)")
    parser.add_argument("--no-fail", action="store_true",
                        help="exit 0 even when a target is missed")
    args = parser.parse_args(argv)
    if not (args.robot_minutes > 0 and math.isfinite(args.robot_minutes)):
        parser.error(f"--robot-minutes must be a positive number, not {args.robot_minutes:g}")
    if not 1.0 <= args.period_ms <= 8.0:
        parser.error(f"--period-ms must be within 1..8, not {args.period_ms:g}")
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _targets import finish

    try:
        result = soak(args.robot_minutes * 60.0, args.seed, args.period_ms / 1e3,
                      trace=not args.no_tracemalloc)
    except SoakError as exc:
        print(f"soak: {exc}", file=sys.stderr)
        sys.exit(1)
    except KeyboardInterrupt:
        print("soak: interrupted", file=sys.stderr)
        sys.exit(130)
    finish(result, missed(result), sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    main()
