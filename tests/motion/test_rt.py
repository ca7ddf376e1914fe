"""Tests for er50hmi.motion.rt: the cycle ticker, its statistics and the RT knobs.

Timing tests run on a shared, unprivileged-scheduling machine, so their bounds
are about the algorithm (grid, no drift, no burst) rather than about how good
this host's wake-up latency happens to be.
"""

from __future__ import annotations

import gc
import itertools
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

from er50hmi.motion import rt
from er50hmi.motion.rt import CycleStats, GcGuard, Ticker, request_realtime

PERIOD = 0.002
PERIOD_NS = 2_000_000

BACKENDS = [
    pytest.param(
        True,
        id="clock_nanosleep",
        marks=pytest.mark.skipif(
            not rt.clock_nanosleep_available(), reason="clock_nanosleep not available"
        ),
    ),
    pytest.param(False, id="sleep_fallback"),
]


def _run(ticker: Ticker, cycles: int, work_at: dict[int, float] | None = None) -> list[tuple]:
    """Tick ``cycles`` times; return (index, wake_ns, lateness_s) per wake-up."""
    out = []
    ticker.start()
    for i in range(cycles):
        lateness = ticker.wait()
        out.append((ticker.index, ticker.last_wake_ns, lateness))
        if work_at and i in work_at:
            time.sleep(work_at[i])
    return out


def _grid_offset_ns(ticker: Ticker, index: int, wake: int) -> int:
    return wake - (ticker.start_ns + index * PERIOD_NS)


@pytest.mark.parametrize("use_cns", BACKENDS)
def test_ticker_2ms_keeps_period_without_drift(use_cns: bool) -> None:
    stats = CycleStats(PERIOD)
    ticker = Ticker(PERIOD, stats, use_clock_nanosleep=use_cns)
    n = 500  # ~1 s
    rec = _run(ticker, n)
    snap = stats.snapshot()
    print(f"\n[{'cns' if use_cns else 'fallback'}] 2 ms ticker: {snap}")

    # Invariants that hold however busy the host is.
    assert ticker.index == n + ticker.skipped
    assert ticker.skipped < n // 2, snap
    for index, wake, lateness in rec:
        # Every wake-up is measured against its absolute grid point, never early.
        assert lateness >= 0.0
        assert _grid_offset_ns(ticker, index, wake) == pytest.approx(lateness * 1e9)

    # Mean period from wake-ups 100 grid steps apart; the median keeps a host
    # stall (seen here: tens of ms with other test runs in parallel) from
    # deciding the result.
    lag = 100
    slopes = sorted(
        (rec[i + lag][1] - rec[i][1]) / (rec[i + lag][0] - rec[i][0]) for i in range(n - lag)
    )
    assert slopes[len(slopes) // 2] * 1e-9 == pytest.approx(PERIOD, rel=0.01)

    # No drift: late wake-ups sit as close to start + N * period as early ones.
    offsets = [_grid_offset_ns(ticker, index, wake) for index, wake, _ in rec]
    head, tail = sorted(offsets[:50]), sorted(offsets[-50:])
    assert tail[25] < 2_000_000
    assert abs(tail[25] - head[25]) < 500_000

    if ticker.skipped == 0 and rec[-1][2] < PERIOD:
        # An undisturbed run, checked literally: wall-clock mean over every
        # wake-up, and the N-th wake-up against start + N * period.
        first_wake, last_wake = rec[0][1], rec[-1][1]
        assert (last_wake - first_wake) / (n - 1) * 1e-9 == pytest.approx(PERIOD, rel=0.01)
        assert abs(last_wake - (ticker.start_ns + n * PERIOD_NS)) < 2_000_000

    assert snap["period_us"] == pytest.approx(2000.0)
    assert snap["cycles"] == n and snap["samples"] == n
    assert (snap["overruns"], snap["skipped"]) == (ticker.overruns, ticker.skipped)
    assert 0.0 <= snap["lateness_p50_us"] <= snap["lateness_p99_us"] <= snap["lateness_max_us"]
    assert snap["lateness_p50_us"] < 1000.0
    assert snap["exec_p50_us"] is not None and snap["exec_p50_us"] < 1000.0


@pytest.mark.parametrize("use_cns", BACKENDS)
def test_injected_overrun_is_counted_and_ticker_returns_to_grid(use_cns: bool) -> None:
    # The host may add overruns of its own; the load-dependent checks want a
    # run where only the injected one happened, so allow a few attempts.
    for _attempt in range(3):
        stats = CycleStats(PERIOD)
        ticker = Ticker(PERIOD, stats, use_clock_nanosleep=use_cns)
        rec = _run(ticker, 60, work_at={20: 0.010})

        assert ticker.overruns >= 1
        assert (stats.overruns, stats.skipped) == (ticker.overruns, ticker.skipped)
        assert ticker.skipped >= 4
        assert ticker.index == 60 + ticker.skipped
        assert stats.snapshot()["exec_max_us"] >= 10_000.0  # the injected work is visible

        (idx_before, wake_before, _), (idx_after, wake_after, lat_after) = rec[20], rec[21]
        # 10 ms of work in a 2 ms cycle: the deadlines that passed meanwhile
        # are skipped (a catch-up ticker would advance the index by 1 and
        # then fire the missed cycles back to back)...
        assert wake_after - wake_before >= 10_000_000
        assert idx_after - idx_before >= 5
        # ...and the cycle after it wakes on a grid point again.
        assert _grid_offset_ns(ticker, idx_after, wake_after) == pytest.approx(lat_after * 1e9)
        if ticker.overruns == 1:
            break
    else:
        pytest.skip("host too busy: every attempt had overruns besides the injected one")

    # It slept to a *future* grid point: not ~8 ms late as an immediate
    # catch-up would be.
    assert lat_after < PERIOD
    tail = rec[21:]
    spacing = sorted((b[1] - a[1]) / (b[0] - a[0]) for a, b in itertools.pairwise(tail))
    assert spacing[len(spacing) // 2] * 1e-9 == pytest.approx(PERIOD, rel=0.05)


def test_ticker_retries_on_eintr_without_waking_early() -> None:
    if not rt.clock_nanosleep_available():
        pytest.skip("clock_nanosleep not available")
    hits = 0

    def handler(signum: int, frame: object) -> None:
        nonlocal hits
        hits += 1

    # A thread pelting the main thread with signals: ITIMER_REAL would clash
    # with pytest-timeout's SIGALRM.
    stop = threading.Event()
    main = threading.main_thread().ident
    assert main == threading.get_ident()

    def pelt() -> None:
        while not stop.is_set():
            signal.pthread_kill(main, signal.SIGUSR1)
            time.sleep(0.0003)

    old = signal.signal(signal.SIGUSR1, handler)
    sender = threading.Thread(target=pelt, daemon=True)
    try:
        sender.start()
        ticker = Ticker(PERIOD)
        rec = _run(ticker, 200)
    finally:
        stop.set()
        sender.join(timeout=5)
        signal.signal(signal.SIGUSR1, old)
    assert not sender.is_alive()
    assert hits > 0
    assert ticker.eintr_retries > 0
    assert all(lateness >= 0.0 for _, _, lateness in rec)
    assert ticker.index == 200 + ticker.skipped


def test_ticker_rejects_bad_use() -> None:
    with pytest.raises(ValueError, match="period"):
        Ticker(0.0)
    with pytest.raises(RuntimeError, match="before start"):
        Ticker(PERIOD).wait()


def test_cycle_stats_percentiles_and_ring() -> None:
    stats = CycleStats(0.001, capacity=100)
    assert stats.snapshot()["lateness_p50_us"] is None
    for us in range(1, 101):
        stats.record(us * 1e-6)
    snap = stats.snapshot()
    assert snap["lateness_p50_us"] == pytest.approx(50.0)
    assert snap["lateness_p99_us"] == pytest.approx(99.0)
    assert snap["lateness_max_us"] == pytest.approx(100.0)
    assert snap["exec_p99_us"] is None

    # Percentiles cover the ring (last 100 samples), the max the whole run.
    for _ in range(100):
        stats.record(1e-6)
    snap = stats.snapshot()
    assert snap["cycles"] == 200 and snap["samples"] == 100
    assert snap["lateness_p99_us"] == pytest.approx(1.0)
    assert snap["lateness_max_us"] == pytest.approx(100.0)

    stats.record_exec(5e-6)
    stats.note_overrun(3)
    snap = stats.snapshot()
    assert snap["exec_p99_us"] == pytest.approx(5.0)
    assert (snap["overruns"], snap["skipped"]) == (1, 3)


_RT_PROBE = textwrap.dedent(
    """
    import json, os, resource, sys
    from er50hmi.motion import rt
    drop = sys.argv[1] == "drop"
    if drop:
        # No realtime budget and, if we are root, no root: the refusal path.
        resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0))
        if os.geteuid() == 0:
            os.setuid(65534)
    out = {}
    out["request"] = rt.request_realtime(50)
    out["policy_after_request"] = os.sched_getscheduler(0)
    out["release"] = rt.release_realtime()
    out["policy_after_release"] = os.sched_getscheduler(0)
    if not drop:
        out["lock"] = rt.lock_memory()
        out["unlock"] = rt.unlock_memory()
        out["pin"] = rt.pin_to_cpu(sorted(os.sched_getaffinity(0))[0])
        out["slack"] = rt.set_timer_slack(1)
    print(json.dumps(out))
    """
)


def _probe(mode: str) -> dict:
    # In a child process so the test process itself never runs SCHED_FIFO,
    # locked or pinned, whatever the host grants.
    proc = subprocess.run(
        [sys.executable, "-c", _RT_PROBE, mode],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_request_realtime_reports_grant_or_reason_in_a_subprocess() -> None:
    out = _probe("keep")
    granted, message = out["request"]
    assert isinstance(granted, bool) and isinstance(message, str) and message
    if granted:
        assert out["policy_after_request"] == os.SCHED_FIFO
        assert "granted" in message
    else:
        assert message.startswith("SCHED_FIFO refused:") or "unavailable" in message
        assert out["policy_after_request"] == os.SCHED_OTHER
    assert out["release"][0] is True
    assert out["policy_after_release"] == os.SCHED_OTHER
    for key in ("lock", "unlock", "pin", "slack"):
        ok, msg = out[key]
        assert isinstance(ok, bool) and isinstance(msg, str) and msg
    print(f"\nrealtime probe: {out}")
    # The test process itself was never touched.
    assert os.sched_getscheduler(0) == os.SCHED_OTHER


def test_request_realtime_names_the_reason_when_refused() -> None:
    out = _probe("drop")
    granted, message = out["request"]
    assert granted is False
    assert message.startswith("SCHED_FIFO refused: Operation not permitted")
    assert "CAP_SYS_NICE" in message
    assert out["policy_after_request"] == os.SCHED_OTHER


def test_request_realtime_rejects_priority_out_of_range() -> None:
    with pytest.raises(ValueError, match="priority"):
        request_realtime(1000)
    with pytest.raises(ValueError, match="timer slack"):
        rt.set_timer_slack(0)


def test_gc_guard_freezes_disables_and_restores() -> None:
    enabled, threshold, frozen = gc.isenabled(), gc.get_threshold(), gc.get_freeze_count()
    with GcGuard() as guard:
        assert not gc.isenabled()
        assert gc.get_freeze_count() > frozen
        for _ in range(100):
            a: list = []
            a.append(a)  # a reference cycle only the collector can free
        del a
        pause = guard.collect_young()
        assert pause >= 0.0 and guard.collections == 1
        assert guard.collected >= 100
        assert guard.collect_young(min_pending=10**9) == 0.0
        assert guard.collections == 1
    assert gc.isenabled() == enabled
    assert gc.get_threshold() == threshold
    assert gc.get_freeze_count() == frozen

    with GcGuard(manual=False):
        assert gc.isenabled()
        assert gc.get_threshold()[:2] == threshold[:2]
        assert gc.get_threshold()[2] >= 1 << 30
    assert gc.get_threshold() == threshold


def test_spin_margin_keeps_the_grid_and_is_validated() -> None:
    """With a spin margin the ticker still wakes on its grid points (never early)."""
    ticker = rt.Ticker(0.002, spin_s=0.0002)
    ticker.start()
    late = [ticker.wait() for _ in range(200)]
    assert min(late) >= 0.0  # the busy-wait never returns before the deadline
    assert ticker.index == ticker.cycles + ticker.skipped
    with pytest.raises(ValueError, match="spin margin"):
        rt.Ticker(0.002, spin_s=0.002)
