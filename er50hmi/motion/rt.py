"""Real-time helpers for the motion process's fixed-period cycle (Linux first).

This module owns the *timing* of the worker's cycle and the process-level knobs
that make that timing trustworthy:

- :class:`Ticker` -- sleeps to absolute ``CLOCK_MONOTONIC`` deadlines with
  ``clock_nanosleep(TIMER_ABSTIME)`` through ctypes (Python 3.11 has no wrapper),
  so the grid never drifts, and skips forward after an overrun instead of
  bursting to catch up.
- :class:`CycleStats` -- a preallocated ring of wake-up lateness and work
  duration; percentiles are computed on request, outside the cycle.
- :func:`request_realtime`, :func:`release_realtime`, :func:`lock_memory`,
  :func:`unlock_memory`, :func:`pin_to_cpu`, :func:`set_timer_slack` -- ask the
  kernel for ``SCHED_FIFO``, locked memory, a dedicated CPU and exact timer
  expiry; each returns ``(ok, message)`` because being refused is an expected
  outcome on a developer's machine, not a bug.
- :class:`GcGuard` -- garbage-collector discipline for the cycle.

Things that matter and are easy to miss:

- On Linux ``sched_setscheduler(0, ...)``, ``sched_setaffinity(0, ...)`` and
  the timer slack act on the *calling thread*; threads inherit the setting from their creator.
  Call them from the worker thread itself (or before it starts threads).
- The GIL: a thread waking on its deadline may still wait for another Python
  thread to drop the GIL, up to ``sys.getswitchinterval()`` (5 ms by default).
  The motion process should therefore keep other Python threads idle, or
  lower the switch interval; ``SCHED_FIFO`` does not help against the GIL.
- Garbage-collector pauses run inside whatever bytecode triggered them, so a
  gen-2 collection over a large heap lands in the middle of a cycle. See
  :class:`GcGuard`.
"""

from __future__ import annotations

import ctypes
import errno
import gc
import math
import os
import sys
import time
from array import array
from typing import Any

__all__ = [
    "CycleStats",
    "GcGuard",
    "Ticker",
    "clock_nanosleep_available",
    "lock_memory",
    "pin_to_cpu",
    "release_realtime",
    "request_realtime",
    "set_timer_slack",
    "unlock_memory",
]

_NS_PER_S = 1_000_000_000

# Linux values; other kernels have other numbers (and usually no clock_nanosleep),
# which is why the ctypes path is only taken on Linux.
_CLOCK_MONOTONIC = 1
_TIMER_ABSTIME = 1
# MCL_* are 1/2 on x86, ARM and most Linux ABIs (PowerPC/SPARC/Alpha differ).
_MCL_CURRENT = 1
_MCL_FUTURE = 2
_PR_SET_TIMERSLACK = 29


class _Timespec(ctypes.Structure):
    # time_t and long are both C long on the 64-bit Linux ABIs we target.
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


def _load_libc() -> ctypes.CDLL | None:
    if not sys.platform.startswith("linux"):
        return None
    try:
        # CDLL(None) is the already-loaded process image, which includes libc;
        # no library search, no second copy of libc.
        return ctypes.CDLL(None, use_errno=True)
    except OSError:
        return None


_libc = _load_libc()

_clock_nanosleep: Any = None
if _libc is not None and hasattr(_libc, "clock_nanosleep"):
    _clock_nanosleep = _libc.clock_nanosleep
    _clock_nanosleep.argtypes = [
        ctypes.c_int,
        ctypes.c_int,
        ctypes.POINTER(_Timespec),
        ctypes.POINTER(_Timespec),
    ]
    # clock_nanosleep returns the error number itself; it does not set errno.
    _clock_nanosleep.restype = ctypes.c_int

if sys.platform.startswith("linux"):

    def _now_ns() -> int:
        return time.clock_gettime_ns(time.CLOCK_MONOTONIC)

else:
    _now_ns = time.monotonic_ns


def clock_nanosleep_available() -> bool:
    """True when :class:`Ticker` can use ``clock_nanosleep`` (Linux with glibc/musl)."""
    return _clock_nanosleep is not None


# Histogram bins: 1 µs wide below 1 ms, 10 µs wide up to 20 ms, then one overflow bin.
_FINE_US = 1000
_COARSE_US = 20000
_NBINS = _FINE_US + (_COARSE_US - _FINE_US) // 10 + 1


def _bin(x_s: float) -> int:
    us = x_s * 1e6
    if us < _FINE_US:
        return int(us) if us > 0.0 else 0
    if us < _COARSE_US:
        return _FINE_US + int((us - _FINE_US) / 10.0)
    return _NBINS - 1


def _bin_upper_us(k: int) -> float:
    if k < _FINE_US:
        return float(k + 1)
    if k < _NBINS - 1:
        return float(_FINE_US + (k - _FINE_US + 1) * 10)
    return math.inf


class CycleStats:
    """Lateness and work-duration record of a periodic cycle.

    The hot path (:meth:`record`, :meth:`record_exec`, :meth:`note_overrun`)
    writes one float into a preallocated ``array('d')`` ring and bumps a few
    counters; :meth:`snapshot` copies and sorts the ring and is meant to be
    called a few times a second from outside the cycle. A snapshot taken from
    another thread may mix counters from adjacent cycles; that is fine for
    monitoring and avoids a lock in the cycle.
    """

    def __init__(self, period_s: float, capacity: int = 10_000) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        self.period_s = float(period_s)
        self.capacity = capacity
        self._lateness = array("d", bytes(8 * capacity))
        self._hist_lat = array("q", bytes(8 * _NBINS))
        self._hist_exec = array("q", bytes(8 * _NBINS))
        self._exec = array("d", bytes(8 * capacity))
        self._lat_i = 0
        self._exec_i = 0
        self.cycles = 0
        self.exec_samples = 0
        self.overruns = 0
        self.skipped = 0
        self.lateness_max_s = 0.0
        self.exec_max_s = 0.0

    def record(self, lateness_s: float) -> None:
        """Record one wake-up's lateness (seconds after its deadline)."""
        self._hist_lat[_bin(lateness_s)] += 1
        i = self._lat_i
        self._lateness[i] = lateness_s
        i += 1
        self._lat_i = 0 if i == self.capacity else i
        self.cycles += 1
        if lateness_s > self.lateness_max_s:
            self.lateness_max_s = lateness_s

    def record_exec(self, exec_s: float) -> None:
        """Record how long one cycle's work took (wake-up to next wait)."""
        self._hist_exec[_bin(exec_s)] += 1
        i = self._exec_i
        self._exec[i] = exec_s
        i += 1
        self._exec_i = 0 if i == self.capacity else i
        self.exec_samples += 1
        if exec_s > self.exec_max_s:
            self.exec_max_s = exec_s

    def summary(self) -> dict[str, float | int | None]:
        """Like :meth:`snapshot`, but cheap enough for the cycle (tens of µs): the
        percentiles come from fixed-bin histograms (1 µs bins below 1 ms, 10 µs
        bins to 20 ms) over every cycle since the start or the last :meth:`reset`,
        reported as the upper edge of the bin."""
        import numpy as np

        def pct(hist: array, p: float) -> float | None:
            counts = np.frombuffer(hist, dtype=np.int64)
            total = int(counts.sum())
            if total == 0:
                return None
            k = int(np.searchsorted(np.cumsum(counts), math.ceil(p * total / 100)))
            return _bin_upper_us(k)

        return {
            "period_us": self.period_s * 1e6,
            "lateness_p50_us": pct(self._hist_lat, 50),
            "lateness_p99_us": pct(self._hist_lat, 99),
            "lateness_max_us": self.lateness_max_s * 1e6 if self.cycles else None,
            "exec_p50_us": pct(self._hist_exec, 50),
            "exec_p99_us": pct(self._hist_exec, 99),
            "exec_max_us": self.exec_max_s * 1e6 if self.exec_samples else None,
            "overruns": self.overruns,
            "skipped": self.skipped,
            "cycles": self.cycles,
            "samples": self.cycles,
        }

    def reset(self) -> None:
        """Start the statistics afresh (e.g. after setup, for a measurement window)."""
        for hist in (self._hist_lat, self._hist_exec):
            for k in range(len(hist)):
                hist[k] = 0
        self._lat_i = self._exec_i = 0
        self.cycles = self.exec_samples = self.overruns = self.skipped = 0
        self.lateness_max_s = self.exec_max_s = 0.0

    def note_overrun(self, skipped_deadlines: int) -> None:
        """Count one overrun that made the ticker skip ``skipped_deadlines`` deadlines."""
        self.overruns += 1
        self.skipped += skipped_deadlines

    @staticmethod
    def _ordered(ring: array, count: int, capacity: int) -> list[float]:
        n = min(count, capacity)
        # Slicing copies the ring in C while holding the GIL, so the cycle's
        # concurrent writes cannot tear an individual sample.
        return sorted(ring[:n])

    @staticmethod
    def _percentile(ordered: list[float], p: float) -> float:
        # Nearest-rank: always an observed sample, no interpolation artefacts.
        rank = max(1, math.ceil(p * len(ordered) / 100))
        return ordered[min(rank, len(ordered)) - 1]

    def snapshot(self) -> dict[str, float | int | None]:
        """Summary in microseconds; percentiles cover the last ``capacity`` cycles,
        maxima and counters the whole run.

        Keys: ``period_us, lateness_p50_us, lateness_p99_us, lateness_max_us,
        exec_p50_us, exec_p99_us, exec_max_us, overruns, skipped, cycles,
        samples``. Percentiles are ``None`` until there is a sample.
        """
        lat = self._ordered(self._lateness, self.cycles, self.capacity)
        exe = self._ordered(self._exec, self.exec_samples, self.capacity)

        def us(ordered: list[float], p: float) -> float | None:
            return self._percentile(ordered, p) * 1e6 if ordered else None

        return {
            "period_us": self.period_s * 1e6,
            "lateness_p50_us": us(lat, 50),
            "lateness_p99_us": us(lat, 99),
            "lateness_max_us": self.lateness_max_s * 1e6 if lat else None,
            "exec_p50_us": us(exe, 50),
            "exec_p99_us": us(exe, 99),
            "exec_max_us": self.exec_max_s * 1e6 if exe else None,
            "overruns": self.overruns,
            "skipped": self.skipped,
            "cycles": self.cycles,
            "samples": len(lat),
        }


class Ticker:
    """Fixed-period wake-ups on an absolute ``CLOCK_MONOTONIC`` grid.

    Usage::

        ticker = Ticker(0.002, stats=CycleStats(0.002))
        ticker.start()
        while running:
            ticker.wait()
            do_one_cycle()

    Deadline ``k`` is exactly ``start_ns + k * period_ns`` (integer nanoseconds,
    so there is no accumulated rounding and no drift). :meth:`wait` advances to
    the next deadline and sleeps until it:

    - on time: sleeps, returns the wake-up lateness (>= 0);
    - late by less than one period: returns at once with that lateness; the
      following deadline is still in the future, so the grid is kept;
    - late by more than one period (an *overrun*): counts it, and moves to the
      first deadline still in the future instead of running a burst of
      back-to-back cycles to "catch up" missed ones.

    If ``stats`` is given, :meth:`wait` also records the lateness, the work
    duration (time from the previous wake-up to this call) and overruns into it.
    """

    def __init__(
        self,
        period_s: float,
        stats: CycleStats | None = None,
        *,
        use_clock_nanosleep: bool | None = None,
        spin_s: float = 0.0,
    ) -> None:
        period_ns = round(period_s * _NS_PER_S)
        if period_ns <= 0:
            raise ValueError(f"period must be > 0 s, got {period_s!r}")
        if use_clock_nanosleep is None:
            use_clock_nanosleep = _clock_nanosleep is not None
        elif use_clock_nanosleep and _clock_nanosleep is None:
            raise RuntimeError("clock_nanosleep is not available on this platform")
        self.period_s = period_ns / _NS_PER_S
        self.period_ns = period_ns
        if not 0.0 <= spin_s < period_s:
            raise ValueError(f"spin margin must be within 0 .. the period, got {spin_s!r}")
        self.spin_ns = round(spin_s * _NS_PER_S)
        self.stats = stats
        self.uses_clock_nanosleep = use_clock_nanosleep
        self.start_ns = 0
        self.deadline_ns = 0
        #: Grid index of the current deadline: ``deadline_ns == start_ns + index * period_ns``.
        self.index = 0
        self.cycles = 0
        self.overruns = 0
        self.skipped = 0
        #: How often a signal interrupted the sleep (diagnostic only).
        self.eintr_retries = 0
        self._last_wake_ns = 0
        self._started = False
        # Preallocated once so the cycle only assigns two fields; the pointer
        # object is reused too, so no ctypes objects are built per call.
        self._ts = _Timespec()
        self._ts_ptr = ctypes.pointer(self._ts)

    @property
    def last_wake_ns(self) -> int:
        """``CLOCK_MONOTONIC`` time of the latest wake-up (0 before the first)."""
        return self._last_wake_ns

    def start(self) -> None:
        """Anchor the grid at *now*; the first :meth:`wait` returns one period later."""
        now = _now_ns()
        self.start_ns = now
        self.deadline_ns = now
        self.index = 0
        self.cycles = 0
        self.overruns = 0
        self.skipped = 0
        self.eintr_retries = 0
        self._last_wake_ns = 0
        self._started = True

    def wait(self) -> float:
        """Sleep until the next deadline; return the lateness in seconds (now - deadline)."""
        if not self._started:
            raise RuntimeError("Ticker.wait() called before start()")
        period = self.period_ns
        now = _now_ns()
        stats = self.stats
        if stats is not None and self._last_wake_ns:
            stats.record_exec((now - self._last_wake_ns) * 1e-9)

        deadline = self.deadline_ns + period
        self.index += 1
        late = now - deadline
        if late > period:
            # Every deadline up to `now` is lost; run the next cycle on the
            # first future grid point rather than firing the missed ones.
            missed = late // period + 1
            deadline += missed * period
            self.index += missed
            self.overruns += 1
            self.skipped += missed
            if stats is not None:
                stats.note_overrun(missed)
        self.deadline_ns = deadline

        if deadline > now:
            # With a spin margin, sleep to just before the deadline and busy-wait
            # the rest: the kernel's (and a VM's) wake-up latency after a long
            # sleep then lands in the margin instead of in the cycle.
            wake_at = deadline - self.spin_ns
            if wake_at > now:
                if self.uses_clock_nanosleep:
                    self._sleep_abs(wake_at)
                else:
                    self._sleep_fallback(wake_at)
            while _now_ns() < deadline:
                pass

        woke = _now_ns()
        self._last_wake_ns = woke
        self.cycles += 1
        lateness = (woke - deadline) * 1e-9
        if stats is not None:
            stats.record(lateness)
        return lateness

    def _sleep_abs(self, deadline_ns: int) -> None:
        ts = self._ts
        sec = deadline_ns // _NS_PER_S
        ts.tv_sec = sec
        ts.tv_nsec = deadline_ns - sec * _NS_PER_S
        while True:
            rc = _clock_nanosleep(_CLOCK_MONOTONIC, _TIMER_ABSTIME, self._ts_ptr, None)
            if rc == 0:
                return
            if rc != errno.EINTR:
                raise OSError(rc, f"clock_nanosleep: {os.strerror(rc)}")
            # An absolute deadline makes the retry exact: same timespec, no
            # remaining-time arithmetic. Pending Python signal handlers run
            # here, so Ctrl-C still interrupts a long wait.
            self.eintr_retries += 1

    @staticmethod
    def _sleep_fallback(deadline_ns: int) -> None:
        # time.sleep may return early on some platforms' timers; loop until
        # the monotonic clock has really passed the deadline.
        while True:
            remaining = deadline_ns - _now_ns()
            if remaining <= 0:
                return
            time.sleep(remaining * 1e-9)


# --------------------------------------------------------------------------
# Process-level real-time knobs. Each returns (ok, message) for the log/status.


def request_realtime(priority: int = 50) -> tuple[bool, str]:
    """Ask for ``SCHED_FIFO`` at ``priority`` for the calling thread.

    Returns ``(granted, message)``; the message names the reason on refusal.
    Raises ``ValueError`` for a priority outside the kernel's FIFO range (a bug,
    not an environment problem).
    """
    if not hasattr(os, "sched_setscheduler") or not hasattr(os, "SCHED_FIFO"):
        return False, "SCHED_FIFO unavailable on this platform"
    lo = os.sched_get_priority_min(os.SCHED_FIFO)
    hi = os.sched_get_priority_max(os.SCHED_FIFO)
    if not lo <= priority <= hi:
        raise ValueError(f"SCHED_FIFO priority must be in {lo}..{hi}, got {priority}")
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as exc:
        if exc.errno == errno.EPERM:
            hint = f"needs CAP_SYS_NICE or root, or RLIMIT_RTPRIO >= {priority}"
        else:
            hint = f"errno {exc.errno}"
        return False, f"SCHED_FIFO refused: {exc.strerror} ({hint})"
    return True, f"SCHED_FIFO priority {priority} granted"


def release_realtime() -> tuple[bool, str]:
    """Return the calling thread to ``SCHED_OTHER`` (normal time sharing)."""
    if not hasattr(os, "sched_setscheduler") or not hasattr(os, "SCHED_OTHER"):
        return False, "scheduler policies unavailable on this platform"
    try:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except OSError as exc:
        return False, f"SCHED_OTHER refused: {exc.strerror}"
    return True, "SCHED_OTHER restored"


def lock_memory() -> tuple[bool, str]:
    """``mlockall(MCL_CURRENT | MCL_FUTURE)``: no page faults to disk in the cycle.

    ``MCL_FUTURE`` also locks every later allocation, so a process that keeps
    growing will hit ``RLIMIT_MEMLOCK``; call it after setup, in the motion
    process only.
    """
    if _libc is None or not hasattr(_libc, "mlockall"):
        return False, "mlockall unavailable on this platform"
    if _libc.mlockall(_MCL_CURRENT | _MCL_FUTURE) == 0:
        return True, "memory locked (MCL_CURRENT|MCL_FUTURE)"
    err = ctypes.get_errno()
    if err == errno.ENOMEM:
        hint = "exceeds RLIMIT_MEMLOCK; raise it or grant CAP_IPC_LOCK"
    elif err == errno.EPERM:
        hint = "needs CAP_IPC_LOCK or root"
    else:
        hint = f"errno {err}"
    return False, f"mlockall refused: {os.strerror(err)} ({hint})"


def unlock_memory() -> tuple[bool, str]:
    """Undo :func:`lock_memory` (``munlockall``)."""
    if _libc is None or not hasattr(_libc, "munlockall"):
        return False, "munlockall unavailable on this platform"
    if _libc.munlockall() == 0:
        return True, "memory unlocked"
    err = ctypes.get_errno()
    return False, f"munlockall failed: {os.strerror(err)}"


def set_timer_slack(ns: int = 1) -> tuple[bool, str]:
    """Shrink the calling thread's timer slack (``prctl(PR_SET_TIMERSLACK)``).

    Linux lets every ``SCHED_OTHER`` timer expire up to 50 us late by default so
    it can batch wake-ups; for a cycle that is pure lateness. ``SCHED_FIFO``
    threads already get zero slack. ``ns`` must be >= 1 because 0 means "reset
    to the default".
    """
    if ns < 1:
        raise ValueError(f"timer slack must be >= 1 ns (0 resets to default), got {ns}")
    if _libc is None or not hasattr(_libc, "prctl"):
        return False, "prctl unavailable on this platform"
    if _libc.prctl(_PR_SET_TIMERSLACK, ctypes.c_ulong(ns), 0, 0, 0) == 0:
        return True, f"timer slack set to {ns} ns"
    err = ctypes.get_errno()
    return False, f"PR_SET_TIMERSLACK refused: {os.strerror(err)}"


def pin_to_cpu(cpu: int) -> tuple[bool, str]:
    """Restrict the calling thread to one CPU (ideally one isolated with ``isolcpus``)."""
    if not hasattr(os, "sched_setaffinity"):
        return False, "CPU affinity unavailable on this platform"
    try:
        os.sched_setaffinity(0, {cpu})
    except OSError as exc:
        return False, f"pinning to CPU {cpu} refused: {exc.strerror}"
    return True, f"pinned to CPU {cpu}"


# --------------------------------------------------------------------------


class GcGuard:
    """Garbage-collector discipline for a cyclic worker.

    CPython's cyclic collector runs synchronously inside whichever allocation
    crosses a threshold, so its pause counts against the cycle that happens to
    allocate. A gen-2 pass walks every tracked object in the heap (numpy,
    ruckig, robot model, ...) and can take milliseconds; a gen-0 pass only
    walks objects created since the last one.

    The approach, for use once setup is done and before the first cycle:

    1. ``arm()`` runs one full collection (setup garbage goes now, not later),
       then ``gc.freeze()`` moves every survivor to the permanent generation,
       which no later collection scans.
    2. Automatic collection is then switched off entirely (``manual=True``,
       the default) or left on for the young generations only
       (``manual=False``: gen-2 threshold set out of reach).
    3. The cycle calls :meth:`collect_young` at a moment it chooses -- right
       after publishing the status, when the rest of the period is slack. Its
       cost is bounded by what was allocated since the previous call, so
       calling it every cycle (or every few) keeps it short; ``min_pending``
       skips it when there is nearly nothing to do.
    4. :meth:`collect_full` is for safe moments only (robot standing still).
    5. ``disarm()`` (or leaving the ``with`` block) restores the previous state.

    The GC is per interpreter, not per thread: arming it in a process that
    also runs a GUI changes the GUI's collection too.
    """

    # Large enough that gen 2 never triggers on its own, small enough for a C int.
    _NEVER = 1 << 30

    def __init__(self, *, manual: bool = True) -> None:
        self.manual = manual
        self.armed = False
        self.collections = 0
        self.collected = 0
        self.max_pause_s = 0.0
        self._saved_enabled = True
        self._saved_threshold: tuple[int, int, int] = gc.get_threshold()

    def arm(self) -> None:
        """Collect everything, freeze survivors, stop automatic (gen-2) collection."""
        if self.armed:
            return
        self._saved_enabled = gc.isenabled()
        self._saved_threshold = gc.get_threshold()
        gc.collect()
        gc.freeze()
        if self.manual:
            gc.disable()
        else:
            t0, t1, _ = self._saved_threshold
            gc.set_threshold(t0, t1, self._NEVER)
        self.armed = True

    def collect_young(self, min_pending: int = 0, generation: int = 0) -> float:
        """Collect ``generation`` (0 or 1) now unless fewer than ``min_pending`` objects wait.

        Returns the pause in seconds (0.0 if skipped). Gen-0 survivors move to
        gen 1; with automatic collection off, nothing clears gen 1 but a
        ``generation=1`` call (every few hundred cycles is plenty) or
        :meth:`collect_full`.
        """
        if generation not in (0, 1):
            raise ValueError(f"generation must be 0 or 1, got {generation}")
        if gc.get_count()[0] < min_pending:
            return 0.0
        t0 = time.perf_counter()
        self.collected += gc.collect(generation)
        pause = time.perf_counter() - t0
        self.collections += 1
        if pause > self.max_pause_s:
            self.max_pause_s = pause
        return pause

    def collect_full(self) -> int:
        """Full collection of everything not frozen; only when a long pause is harmless."""
        n = gc.collect()
        self.collected += n
        return n

    def disarm(self) -> None:
        """Unfreeze and restore the collector's previous thresholds and enabled state."""
        if not self.armed:
            return
        gc.unfreeze()
        gc.set_threshold(*self._saved_threshold)
        if self._saved_enabled:
            gc.enable()
        else:
            gc.disable()
        self.armed = False

    def __enter__(self) -> GcGuard:
        self.arm()
        return self

    def __exit__(self, *exc: object) -> None:
        self.disarm()
