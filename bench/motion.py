"""Motion benchmark: cycle lateness of the motion process under a busy GUI.

Run from the repository root::

    python bench/motion.py            # 60 s windows (about 5 minutes)
    python bench/motion.py --quick    # 10 s windows (about 1.5 minutes)

Prints ONE JSON object with flat keys whose names carry the unit.

What runs
---------
Four measurement runs: cycle period 2 ms and 1 ms, each with SCHED_FIFO
requested (``Cell(realtime=True)``) and without (``realtime=False``). Each run
starts a fresh motion process (``Cell(transport="process")``) on the
simulated cell and a second process, ``bench/_busy_gui.py``, that imitates a
busy HMI: pyqtgraph repainting 6 curves x 2000 points at 30 Hz (offscreen,
new data and a forced full render every tick). The GUI is started first and
is already painting when the motion process starts.

During the window the robot moves almost all the time, from joints
``START_JOINTS_DEG``:

- first half, AUTOMATIC: a closed loop, MoveL 300 mm along +Y, then MoveC
  back on a 500 mm-radius arc, repeated; two commands are kept in flight so
  the next one is planned (in the worker's slack) while the current one runs;
- second half, MANUAL with hold-to-run pressed: Cartesian jog X+ / X-
  alternately (speed mode High, capped at the MANUAL 250 mm/s), legs of
  ``JOG_LEG_S`` each, JogStop and standstill between legs.

What the figures cover
----------------------
At the start of the window the bench sends ``ResetCycleStats``; from then on
the worker's ``rt.CycleStats`` histograms (1 µs bins below 1 ms) hold every
cycle of the window, and the last status of the window gives:

- ``*_lateness_p50_us`` / ``*_lateness_p99_us``: wake-up lateness percentiles
  over all cycles of the window (upper edge of the 1 µs bin);
- ``*_lateness_max_us``: the largest lateness of the window;
- ``*_overruns``: overruns in the window (``Ticker`` counts one when it wakes
  more than a whole period after a deadline, i.e. a deadline was skipped);
  ``*_skipped`` the deadlines lost; ``*_overrun_pct`` = overruns / cycles.
  The status is refreshed every 200 cycles, so the last few hundred
  milliseconds of the window may be missing from the figures.
- ``*_worker_cpu_share_pct``: CPU time (user + system, all threads) of the
  motion process over the window's wall time, from ``/proc/<pid>/stat``;
  ``*_worker_thread_cpu_share_pct`` the busiest thread (the cycle thread).
- ``baseline_p1ms_fifo_*``: the machine's own floor, a bare ``rt.Ticker`` loop at
  1 ms with SCHED_FIFO and no work, beside the same busy GUI, for half a
  window; all its cycles are in the percentiles.
- ``plan_movel_ms`` / ``plan_movec_ms``: ``planner.plan_cartesian`` run to the
  end in this (bench) process, median of repetitions; the line is 300 mm, the
  arc a quarter circle of 500 mm radius (785 mm).

Client-side latencies (issue #8 §8, ``bench/_client.py``): after the windows,
without the busy GUI, on the process transport with SCHED_FIFO requested, a 2 ms
cell in AUTOMATIC (then MANUAL) and a 1 ms cell; latencies are judged on the
per-cycle samples' ``mono_s`` (the client's ``time.monotonic()`` clock):

- ``core_estop_latency_ms_{median,p99,max,n}``: ``send(EmergencyStop())`` during a
  J1 MoveJ of 180 deg at 100 % in cruise (progress > 0.3) to the first sample whose
  commanded joint speed (fastest joint, consecutive ``cmd_q_deg`` / period) is
  below 0.999 x the cruise speed (the first braking cycle: cruise speeds are
  exact); Reset and power on between repetitions (20, --quick 5). Target p99 <=
  one period + 3 ms (5 ms at 2 ms). ``core_estop_latency_99pct_ms_*`` judges
  0.99 x cruise instead (as tests/motion/test_watchdogs.py does), which at J1's
  500 deg/s2 from 170 deg/s takes two more braking cycles: no target.
- ``lease_stop_latency_ms_{median,max}``: MANUAL J1 joint jog (Middle), the caller
  stops calling after one last ``renew_lease()``, to the first braking sample (as
  above; ``lease_stop_latency_99pct_ms_*`` at 0.99); 10 repetitions (--quick 3),
  alternating direction. Target max <= 150 ms.
- ``command_accept_latency_ms_{median,p99}``: ``send`` of a 300 mm MoveL (from
  ``START_JOINTS_DEG``, alternately +Y and back) to its ACCEPTED reply
  (``wait_accepted``); 30 repetitions (--quick 10). Targets median <= 25 ms,
  p99 <= 50 ms.
- ``samples_since_us_median``: one ``samples_since`` call of a reader polling every
  33 ms on a 1 ms cell (about 33 new records a call), 200 calls (--quick 50).
- ``client_status_read_us_median``: one ``status()`` call, 2000 back to back
  (--quick 500); ``client_status_read_fresh_us_median`` for calls meeting a new
  snapshot.

Targets (``targets_ok``): with SCHED_FIFO granted, p99 <= 200 µs and no
overrun at 2 ms; p99 <= 200 µs and overruns <= 0.1 % at 1 ms. ``targets_missed``
also holds the client latencies' targets above.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import platform
import signal
import statistics
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

try:
    import er50hmi  # noqa: F401
except ImportError:  # not installed: run from the checkout
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from _client import client_latencies
from _targets import finish, missed_targets

# Keep the module level light: the motion process is spawned and imports this
# file again as ``__mp_main__``; everything heavy is imported inside functions.

START_JOINTS_DEG = (0.0, 10.0, 30.0, 0.0, 60.0, 0.0)
LINE_MM = 300.0
ARC_RADIUS_MM = 500.0
MOVE_SPEED_MM_S = 500.0
JOG_LEG_S = 1.2
IN_FLIGHT = 2
POLL_S = 0.02
TARGET_P99_US = 200.0
TARGET_OVERRUN_PCT_1MS = 0.1
# Issue #8 §8: the client-side latencies on the process transport at 2 ms.
CORE_PERIOD_S = 0.002
TARGET_ESTOP_P99_MS = CORE_PERIOD_S * 1e3 + 3.0  # one period + 3 ms
TARGET_LEASE_MAX_MS = 150.0
TARGET_ACCEPT_MEDIAN_MS = 25.0
TARGET_ACCEPT_P99_MS = 50.0
GUI_SCRIPT = Path(__file__).resolve().parent / "_busy_gui.py"

# Everything started here, for the cleanup on any exit path.
_CELLS: list[Any] = []
_GUIS: list[subprocess.Popen[str]] = []


# ---- /proc -------------------------------------------------------------------------
_CLK_TCK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _cpu_s(stat_path: str) -> float | None:
    """utime + stime (seconds) from a /proc/.../stat file."""
    try:
        with open(stat_path) as f:
            text = f.read()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()
    return (int(fields[11]) + int(fields[12])) / _CLK_TCK


def _threads_cpu_s(pid: int) -> dict[int, float]:
    out = {}
    with contextlib.suppress(OSError):
        for tid in os.listdir(f"/proc/{pid}/task"):
            v = _cpu_s(f"/proc/{pid}/task/{tid}/stat")
            if v is not None:
                out[int(tid)] = v
    return out


# ---- the busy GUI ------------------------------------------------------------------------
class BusyGui:
    """``bench/_busy_gui.py`` in its own process; its stdout is read by a thread."""

    def __init__(self, antialias: bool = True) -> None:
        env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
        cmd = [sys.executable, str(GUI_SCRIPT), "--hz", "30", "--curves", "6",
               "--points", "2000"]
        if antialias:
            cmd.append("--antialias")
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                     stdin=subprocess.DEVNULL, text=True, env=env)
        _GUIS.append(self.proc)
        self.lines: list[dict[str, Any]] = []
        self._ready = threading.Event()
        self._reader = threading.Thread(target=self._read, name="gui-reader", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            with contextlib.suppress(ValueError):
                msg = json.loads(line)
                self.lines.append(msg)
                if msg.get("ready"):
                    self._ready.set()
        self._ready.set()

    def wait_ready(self, timeout_s: float = 30.0) -> bool:
        return self._ready.wait(timeout_s) and self.proc.poll() is None

    def stop(self) -> dict[str, Any]:
        _stop_process(self.proc)
        self._reader.join(5.0)
        with contextlib.suppress(ValueError):
            _GUIS.remove(self.proc)
        for msg in reversed(self.lines):
            if "frames" in msg:
                return msg
        return {}


def _stop_process(proc: subprocess.Popen[str]) -> None:
    if proc.poll() is None:
        with contextlib.suppress(OSError):
            proc.terminate()
        try:
            proc.wait(5.0)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(OSError):
                proc.kill()
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(5.0)


def _cleanup() -> None:
    """Close every cell (motion process) and stop every GUI still running."""
    for cell in list(_CELLS):
        with contextlib.suppress(Exception):
            cell.hold_to_run(False)
        with contextlib.suppress(Exception):
            cell.close(timeout_s=5.0)
        proc = getattr(cell, "_proc", None)
        if proc is not None and proc.is_alive():
            with contextlib.suppress(Exception):
                proc.kill()
                proc.join(5.0)
        with contextlib.suppress(ValueError):
            _CELLS.remove(cell)
    for gui in list(_GUIS):
        _stop_process(gui)
        with contextlib.suppress(ValueError):
            _GUIS.remove(gui)


# ---- geometry --------------------------------------------------------------------------------
def _loop_poses(robot: Any) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """Start pose P0, line end P1 (+Y), and the via point of the 500 mm arc P1 -> P0."""
    p0 = robot.forward_pose(START_JOINTS_DEG)
    p1 = (p0[0], p0[1] + LINE_MM, *p0[2:])
    half = LINE_MM / 2.0
    sagitta = ARC_RADIUS_MM - math.sqrt(ARC_RADIUS_MM ** 2 - half ** 2)
    via = (p0[0] + sagitta, p0[1] + half, *p0[2:])
    return p0, p1, via


# ---- planning time ---------------------------------------------------------------------------
def plan_times(reps: int) -> dict[str, Any]:
    import numpy as np

    from er50hmi.kinematics import load_robot
    from er50hmi.motion.path import ArcPath, LinePath, sample_count
    from er50hmi.motion.planner import CartesianPlan, PlanContext, plan_cartesian, run_to_end

    robot = load_robot()
    tool = robot.default_tool if any(robot.model.tool_pose) else None
    ctx = PlanContext(robot, tool, manual=False)
    q0 = START_JOINTS_DEG
    t0 = robot.forward(q0, tool)
    t_line = t0.copy()
    t_line[1, 3] += LINE_MM
    # A quarter circle of radius ARC_RADIUS_MM in the vertical YZ plane, starting at P0.
    p0 = t0[:3, 3]
    e1, e2 = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    centre = p0 - ARC_RADIUS_MM * e1
    t_via, t_end = t0.copy(), t0.copy()
    t_via[:3, 3] = centre + ARC_RADIUS_MM * (math.cos(math.pi / 4) * e1
                                             + math.sin(math.pi / 4) * e2)
    t_end[:3, 3] = centre + ARC_RADIUS_MM * e2
    out: dict[str, Any] = {}
    for name, make in (("movel", lambda: LinePath(t0, t_line)),
                       ("movec", lambda: ArcPath(t0, t_via, t_end))):
        path = make()
        plan = run_to_end(plan_cartesian(ctx, path, q0, MOVE_SPEED_MM_S, None))  # warm-up
        if not isinstance(plan, CartesianPlan):
            out[f"plan_{name}_error"] = getattr(plan, "reason", repr(plan))
            continue
        times = []
        for _ in range(reps):
            t = time.perf_counter()
            run_to_end(plan_cartesian(ctx, make(), q0, MOVE_SPEED_MM_S, None))
            times.append((time.perf_counter() - t) * 1e3)
        out[f"plan_{name}_ms"] = round(statistics.median(times), 3)
        out[f"plan_{name}_ms_max"] = round(max(times), 3)
        out[f"plan_{name}_path_mm"] = round(path.length_mm, 1)
        out[f"plan_{name}_ik_samples"] = sample_count(path)
    out["plan_reps"] = reps
    return out


# ---- platform baseline -------------------------------------------------------------------
def _baseline_main(period_s: float, window_s: float, result: Any) -> None:
    """Spawned: a bare ``rt.Ticker`` loop, SCHED_FIFO as the motion process asks for it,
    no work at all -- the lateness floor of this machine and kernel."""
    from er50hmi.motion import rt

    granted, message = rt.request_realtime(50)
    rt.set_timer_slack(1)
    n = max(1, round(window_s / period_s))
    stats = rt.CycleStats(period_s, capacity=n + 10)
    ticker = rt.Ticker(period_s, stats=stats)
    ticker.start()
    for _ in range(n):
        ticker.wait()
    snap = stats.snapshot()
    snap.update(granted=granted, message=message, count_over_200us=sum(
        1 for v in stats._lateness[:min(stats.cycles, stats.capacity)] if v > 200e-6))
    result.put(snap)


def platform_baseline(period_s: float, window_s: float) -> dict[str, Any]:
    """The bare ticker with the busy GUI running (the GUI is a second process)."""
    import multiprocessing as mp

    tag = f"baseline_p{round(period_s * 1e3)}ms_fifo"
    gui = BusyGui()
    ctx = mp.get_context("spawn")
    result = ctx.Queue()
    proc = ctx.Process(target=_baseline_main, args=(period_s, window_s, result),
                       name="bench-baseline", daemon=True)
    try:
        gui.wait_ready(30.0)
        proc.start()
        snap = result.get(timeout=window_s + 30.0)
        proc.join(5.0)
    finally:
        if proc.is_alive():
            proc.kill()
            proc.join(5.0)
        gui.stop()
    cycles = int(snap["cycles"])
    return {
        f"{tag}_granted": snap["granted"],
        f"{tag}_lateness_p50_us": round(float(snap["lateness_p50_us"]), 1),
        f"{tag}_lateness_p99_us": round(float(snap["lateness_p99_us"]), 1),
        f"{tag}_lateness_max_us": round(float(snap["lateness_max_us"]), 1),
        f"{tag}_over_200us_pct": round(100.0 * snap["count_over_200us"] / max(1, cycles), 3),
        f"{tag}_overruns": snap["overruns"],
        f"{tag}_cycles": cycles,
    }


# ---- one measurement run --------------------------------------------------------------------
class _Replies:
    """Times of the first and final reply per command id (filled by the event thread)."""

    def __init__(self) -> None:
        self.accepted: dict[int, float] = {}
        self.final: dict[int, Any] = {}
        self.lock = threading.Lock()

    def __call__(self, item: Any) -> None:
        from er50hmi.motion.status import Reply, ReplyKind

        if isinstance(item, Reply):
            now = time.monotonic()
            with self.lock:
                self.accepted.setdefault(item.id, now)  # the first reply, whatever it is
                if item.kind is not ReplyKind.ACCEPTED:
                    self.final[item.id] = item


class _Run:
    def __init__(self, cell: Any) -> None:
        self.cell = cell
        self.polls = 0
        self.moving_polls = 0
        self.errors: list[str] = []
        self.counts = {"movel": 0, "movec": 0, "jog_legs": 0, "lease_drops": 0}
        self.accept_ms: list[float] = []
        self.replies = _Replies()
        cell.add_listener(self.replies)

    def poll(self) -> Any:
        st = self.cell.status()
        self.polls += 1
        if st.moving:
            self.moving_polls += 1
        for ev in self.cell.events():
            if ev.code == "lease":
                self.counts["lease_drops"] += 1
            elif ev.severity.value == "error":
                self.errors.append(f"{ev.code}: {ev.message.splitlines()[0]}")
        if st.controller_lost:
            raise RuntimeError(f"motion process lost: {st.error}")
        return st

    def sleep_polling(self, until: float) -> None:
        while True:
            now = time.monotonic()
            if now >= until:
                return
            time.sleep(min(POLL_S, until - now))
            self.poll()

    def _recover(self, st: Any) -> None:
        """After an ErrorStop (a finding in itself): reset so the window goes on moving."""
        from er50hmi.motion import commands as c
        from er50hmi.motion.status import GroupState

        if st.group_state is GroupState.ERROR_STOP or st.estop_latched:
            self.cell.call(c.Reset(), timeout_s=5.0)

    def auto_phase(self, until: float, poses: Any) -> None:
        from er50hmi.motion import commands as c
        from er50hmi.motion.status import ReplyKind

        p0, p1, via = poses
        sent: dict[int, tuple[str, float]] = {}  # id -> (kind, send time)
        timed: set[int] = set()
        order: list[int] = []
        line_next = True
        while True:
            now = time.monotonic()
            if now < until:
                while len(order) < IN_FLIGHT:
                    cmd: Any
                    if line_next:
                        cmd, kind = c.MoveL(pose=p1, speed_mm_s=MOVE_SPEED_MM_S), "movel"
                    else:
                        cmd = c.MoveC(via=via, pose=p0, speed_mm_s=MOVE_SPEED_MM_S)
                        kind = "movec"
                    line_next = not line_next
                    sent[cmd.id] = (kind, time.monotonic())
                    order.append(cmd.id)
                    self.cell.send(cmd)
            elif not order:
                return
            elif now > until + 10.0:
                self.errors.append("auto phase: motions did not finish within 10 s")
                self.cell.call(c.Abort(), timeout_s=5.0)
                return
            time.sleep(POLL_S)
            self.poll()
            with self.replies.lock:
                done = [i for i in order if i in self.replies.final]
                acc = {i: self.replies.accepted[i] for i in order if i in self.replies.accepted}
            for i, t_acc in acc.items():
                if i not in timed:
                    timed.add(i)
                    self.accept_ms.append((t_acc - sent[i][1]) * 1e3)
            for i in done:
                order.remove(i)
                reply = self.replies.final[i]
                if reply.kind is ReplyKind.DONE:
                    self.counts[sent[i][0]] += 1
                else:
                    self.errors.append(f"{reply.command} {reply.kind.value}: {reply.reason}")
                    # The loop must restart from P0: drop what is queued, go back.
                    self._restart_loop()
                    order.clear()
                    line_next = True
                    break

    def _restart_loop(self) -> None:
        from er50hmi.motion import commands as c

        self.cell.call(c.Abort(), timeout_s=5.0)
        self._recover(self.cell.status())
        self.cell.call(c.MoveJ(joints_deg=START_JOINTS_DEG, speed_percent=20.0), timeout_s=30.0)

    def jog_phase(self, until: float) -> None:
        from er50hmi.motion import commands as c
        from er50hmi.motion.status import ReplyKind

        cell = self.cell
        for cmd in (c.SetMode(c.OperatingMode.MANUAL), c.SetSpeedMode(c.SpeedMode.HIGH)):
            r = cell.call(cmd, timeout_s=5.0)
            if r.kind is not ReplyKind.DONE:
                self.errors.append(f"{cmd.type_name} {r.kind.value}: {r.reason}")
        cell.hold_to_run(True)
        direction = 1
        try:
            while time.monotonic() < until:
                r = cell.wait_accepted(cell.send(c.JogCartesian(c.CartesianAxis.X, direction)),
                                       timeout_s=5.0)
                if r.kind is not ReplyKind.ACCEPTED:
                    self.errors.append(f"JogCartesian {r.kind.value}: {r.reason}")
                    self._recover(cell.status())
                    self.sleep_polling(min(until, time.monotonic() + 0.2))
                    continue
                self.sleep_polling(min(until, time.monotonic() + JOG_LEG_S))
                cell.call(c.JogStop(), timeout_s=5.0)
                deadline = time.monotonic() + 3.0
                while self.poll().moving and time.monotonic() < deadline:
                    time.sleep(POLL_S)
                self.counts["jog_legs"] += 1
                direction = -direction
        finally:
            cell.hold_to_run(False)


def run_window(period_s: float, realtime: bool, window_s: float) -> dict[str, Any]:
    from er50hmi.kinematics import load_robot
    from er50hmi.motion import commands as c
    from er50hmi.motion.cell import Cell
    from er50hmi.motion.status import ReplyKind

    tag = f"p{round(period_s * 1e3)}ms_{'fifo' if realtime else 'nofifo'}"
    out: dict[str, Any] = {}
    gui = BusyGui()
    cell = None
    try:
        gui_ok = gui.wait_ready(30.0)
        out[f"{tag}_gui_started"] = gui_ok
        cell = Cell(transport="process", period_s=period_s, initial_joints_deg=START_JOINTS_DEG,
                    mode=c.OperatingMode.AUTOMATIC, realtime=realtime)
        _CELLS.append(cell)
        cell.start()
        r = cell.call(c.Power(on=True), timeout_s=10.0)
        if r.kind is not ReplyKind.DONE:
            raise RuntimeError(f"Power on {r.kind.value}: {r.reason}")
        pid = cell._proc.pid
        run = _Run(cell)
        poses = _loop_poses(load_robot())

        cell.wait_until(lambda s: s.cycle.cycles > 0, timeout_s=5.0)
        r = cell.call(c.ResetCycleStats(), timeout_s=5.0)
        if r.kind is not ReplyKind.DONE:
            raise RuntimeError(f"ResetCycleStats {r.kind.value}: {r.reason}")
        t_start = time.monotonic()
        cpu0 = _cpu_s(f"/proc/{pid}/stat")
        thr0 = _threads_cpu_s(pid)
        run.poll()
        run.auto_phase(t_start + window_s / 2.0, poses)
        run.jog_phase(t_start + window_s)
        st1 = run.poll()
        wall = time.monotonic() - t_start
        cpu1 = _cpu_s(f"/proc/{pid}/stat")
        thr1 = _threads_cpu_s(pid)
    finally:
        if cell is not None:
            with contextlib.suppress(Exception):
                cell.close(timeout_s=5.0)
            with contextlib.suppress(ValueError):
                _CELLS.remove(cell)
        gui_stats = gui.stop()

    ci1 = st1.cycle
    cycles = ci1.cycles
    overruns = ci1.overruns
    out.update({
        f"{tag}_granted": ci1.realtime,
        f"{tag}_realtime_message": ci1.realtime_message,
        f"{tag}_lateness_p50_us": round(ci1.lateness_p50_us, 1),
        f"{tag}_lateness_p99_us": round(ci1.lateness_p99_us, 1),
        f"{tag}_lateness_max_us": round(ci1.lateness_max_us, 1),
        f"{tag}_exec_p99_us": round(ci1.exec_p99_us, 1),
        f"{tag}_overruns": overruns,
        f"{tag}_skipped": ci1.skipped,
        f"{tag}_overrun_pct": round(100.0 * overruns / cycles, 4) if cycles else None,
        f"{tag}_cycles": cycles,
        f"{tag}_cycles_expected": round(wall / period_s),
        f"{tag}_window_s": round(wall, 2),
        f"{tag}_motion_active_pct": round(100.0 * run.moving_polls / max(1, run.polls), 1),
        f"{tag}_movel_done": run.counts["movel"],
        f"{tag}_movec_done": run.counts["movec"],
        f"{tag}_jog_legs": run.counts["jog_legs"],
        f"{tag}_lease_drops": run.counts["lease_drops"],
        f"{tag}_plan_accept_ms_p50": (round(statistics.median(run.accept_ms), 1)
                                      if run.accept_ms else None),
        f"{tag}_plan_accept_ms_max": round(max(run.accept_ms), 1) if run.accept_ms else None,
        f"{tag}_motion_errors": len(run.errors),
    })
    if run.errors:
        out[f"{tag}_first_error"] = run.errors[0]
    if cpu0 is not None and cpu1 is not None and wall > 0:
        out[f"{tag}_worker_cpu_share_pct"] = round(100.0 * (cpu1 - cpu0) / wall, 1)
        busiest = max((thr1[t] - thr0.get(t, 0.0) for t in thr1), default=0.0)
        out[f"{tag}_worker_thread_cpu_share_pct"] = round(100.0 * busiest / wall, 1)
    out[f"{tag}_gui_fps"] = gui_stats.get("fps")
    out[f"{tag}_gui_cpu_share_pct"] = gui_stats.get("cpu_share_pct")
    out[f"{tag}_gui_frame_ms_mean"] = gui_stats.get("frame_ms_mean")
    return out


# ---- main --------------------------------------------------------------------------------------
def run(quick: bool, window_s: float | None = None) -> dict[str, Any]:
    window = window_s if window_s is not None else (10.0 if quick else 60.0)
    out: dict[str, Any] = {"window_s": window, "quick": quick}
    out.update(plan_times(5 if quick else 20))
    out.update(platform_baseline(0.001, window / 2.0))
    for period in (0.002, 0.001):
        for realtime in (True, False):
            out.update(run_window(period, realtime, window))
    out.update(client_latencies(quick, _CELLS, START_JOINTS_DEG))
    for p in (2, 1):
        for mode in ("fifo", "nofifo"):
            key = f"p{p}ms_{mode}_worker_cpu_share_pct"
            if key in out and mode == "fifo":
                out[f"worker_cpu_share_pct_p{p}ms"] = out[key]
    ok2 = bool(out.get("p2ms_fifo_granted") and out["p2ms_fifo_lateness_p99_us"] <= TARGET_P99_US
               and out["p2ms_fifo_overruns"] == 0)
    ok1 = bool(out.get("p1ms_fifo_granted") and out["p1ms_fifo_lateness_p99_us"] <= TARGET_P99_US
               and (out["p1ms_fifo_overrun_pct"] or 0.0) <= TARGET_OVERRUN_PCT_1MS)
    out.update({
        "target_lateness_p99_us": TARGET_P99_US,
        "target_overruns_p2ms": 0,
        "target_overrun_pct_p1ms": TARGET_OVERRUN_PCT_1MS,
        "target_core_estop_latency_ms_p99": TARGET_ESTOP_P99_MS,
        "target_lease_stop_latency_ms_max": TARGET_LEASE_MAX_MS,
        "target_command_accept_latency_ms_median": TARGET_ACCEPT_MEDIAN_MS,
        "target_command_accept_latency_ms_p99": TARGET_ACCEPT_P99_MS,
        "p2ms_target_ok": ok2,
        "p1ms_target_ok": ok1,
        "targets_ok": ok2 and ok1,
        "cpus": os.cpu_count(),
        "kernel": platform.release(),
        "python": platform.python_version(),
        "start_joints_deg": list(START_JOINTS_DEG),
    })
    with contextlib.suppress(OSError):
        rt_runtime = Path("/proc/sys/kernel/sched_rt_runtime_us").read_text().strip()
        out["sched_rt_runtime_us"] = int(rt_runtime)
    return out


def _raise_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="10 s windows (about 1 minute)")
    parser.add_argument("--window", type=float, default=None,
                        help="window length in seconds (overrides 60 / --quick 10)")
    parser.add_argument("--no-fail", action="store_true",
                        help="exit 0 even when a target is missed (for exploring)")
    args = parser.parse_args(argv)
    # Ctrl-C and SIGTERM both end in the cleanup below (SIGINT explicitly: a shell
    # starts background jobs with it ignored).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        result = run(args.quick, args.window)
    except KeyboardInterrupt:
        print("interrupted: stopping the motion and GUI processes", file=sys.stderr)
        return 130
    finally:
        _cleanup()
    finish(result, missed(result), ["--no-fail"] if args.no_fail else [])
    return 0


def missed(out: dict[str, Any]) -> list[str]:
    """The missed targets, by key. The cycle targets are judged only with real-time
    scheduling granted (else that is the one finding); the client latencies always,
    and a latency that could not be measured at all is a miss."""
    checks: list[tuple[str, float, str, float]] = []
    found: list[str] = []
    granted = True
    for p in (2, 1):
        if not out.get(f"p{p}ms_fifo_granted"):
            found.append(f"p{p}ms_fifo_granted = false (SCHED_FIFO not granted: run as root "
                         "or with CAP_SYS_NICE to judge the cycle targets)")
            granted = False
            break
    if granted:
        for p in (2, 1):
            checks.append((f"p{p}ms_fifo_lateness_p99_us",
                           out[f"p{p}ms_fifo_lateness_p99_us"], "<=", TARGET_P99_US))
        checks.append(("p2ms_fifo_overruns", out["p2ms_fifo_overruns"], "<=", 0))
        checks.append(("p1ms_fifo_overrun_pct", out["p1ms_fifo_overrun_pct"] or 0.0, "<=",
                       TARGET_OVERRUN_PCT_1MS))
    for key, target in (("core_estop_latency_ms_p99", TARGET_ESTOP_P99_MS),
                        ("lease_stop_latency_ms_max", TARGET_LEASE_MAX_MS),
                        ("command_accept_latency_ms_median", TARGET_ACCEPT_MEDIAN_MS),
                        ("command_accept_latency_ms_p99", TARGET_ACCEPT_P99_MS)):
        value = out.get(key)
        if value is None:
            found.append(f"{key} not measured (see the *_first_error keys)")
        else:
            checks.append((key, value, "<=", target))
    return found + missed_targets(checks)

if __name__ == "__main__":
    raise SystemExit(main())
