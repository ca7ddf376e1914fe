"""Client-side latencies of the motion core (issue #8 §8), for ``bench/motion.py``.

Owns the measurements a GUI feels through the ``Cell`` API on the process
transport, with real-time scheduling requested and no busy GUI beside it:

- ``core_estop_latency_ms_*``: the caller's ``send(EmergencyStop())`` during a
  fast MoveJ in cruise, to the first per-cycle sample whose commanded joint speed
  has dropped below the cruise speed (the stop word's path);
- ``lease_stop_latency_ms_*``: the last lease renewal of a MANUAL joint jog, to
  the first braking sample (the lease timeout + cycles + transit);
- ``command_accept_latency_ms_*``: ``send`` of a 300 mm MoveL to its ACCEPTED
  reply (the queue, the planner and the reply channel);
- ``samples_since_us_median``: one ``samples_since`` call of a 30 Hz reader on a
  1 ms cell (about 33 new records per call);
- ``client_status_read_us_median``: one ``status()`` call back to back (the
  snapshot mostly unchanged); ``client_status_read_fresh_us_median`` one call
  that meets a new snapshot (paced like a GUI timer).

Latencies are judged on the samples' ``mono_s`` (the cycle's CLOCK_MONOTONIC,
the client's ``time.monotonic()``). The module level stays light: the motion
process is spawned and imports the benchmark again.
"""

from __future__ import annotations

import contextlib
import math
import statistics
import time
from collections.abc import Callable, Sequence
from typing import Any

# A long J1-only MoveJ far from singularities: at 30 % of its 180 deg the
# synchronised profile is in cruise at J1's full speed.
ESTOP_FROM_DEG = (-90.0, 10.0, 30.0, 0.0, 60.0, 0.0)
ESTOP_TO_DEG = (90.0, 10.0, 30.0, 0.0, 60.0, 0.0)
ESTOP_AT_PROGRESS = 0.3
# A sample below this share of the cruise speed is braking. Commanded speeds in
# cruise are exact, so 0.999 finds the first braking cycle (an e-stop takes 0.5 deg/s
# off J1's 170 deg/s in it); the 0.99 of tests/motion/test_watchdogs.py is reported
# beside it (``*_99pct_*``): at J1's 500 deg/s2 it needs three braking cycles.
BRAKING_RATIO = 0.999
BRAKING_RATIO_LOOSE = 0.99
CRUISE_SAMPLES = 20    # the cruise speed: median of this many samples before the event
ACCEPT_LINE_MM = 300.0
ACCEPT_SPEED_MM_S = 500.0
LEASE_SILENCE_S = 0.5
SAMPLES_POLL_S = 0.033
STATUS_PACE_S = 0.015  # longer than the worker's publish interval


def percentile(values: Sequence[float], q: float) -> float:
    """Nearest-rank percentile (``q`` in 0..100): with few values, p99 is the maximum."""
    ordered = sorted(values)
    k = max(1, math.ceil(q / 100.0 * len(ordered)))
    return ordered[min(k, len(ordered)) - 1]


def _summary(prefix: str, values_ms: Sequence[float], n_wanted: int) -> dict[str, Any]:
    out: dict[str, Any] = {f"{prefix}_n": len(values_ms), f"{prefix}_n_wanted": n_wanted}
    if values_ms:
        out.update({
            f"{prefix}_median": round(statistics.median(values_ms), 3),
            f"{prefix}_p99": round(percentile(values_ms, 99.0), 3),
            f"{prefix}_max": round(max(values_ms), 3),
        })
    else:
        out.update({f"{prefix}_median": None, f"{prefix}_p99": None, f"{prefix}_max": None})
    return out


def first_braking(rec: Any, t_event: float, period_s: float,
                  ratios: Sequence[float] = (BRAKING_RATIO, BRAKING_RATIO_LOOSE),
                  ) -> tuple[list[float], float]:
    """(per ratio, mono_s of the first sample after ``t_event`` whose commanded joint
    speed, fastest joint from consecutive ``cmd_q_deg`` over the period, is below
    ratio x the cruise speed; that cruise speed in deg/s).

    Raises ``ValueError`` with the reason when the samples do not show it."""
    import numpy as np

    if len(rec) < CRUISE_SAMPLES + 2:
        raise ValueError(f"only {len(rec)} samples around the event")
    if np.any(np.diff(rec["seq"]) != 1):
        raise ValueError("the samples around the event have a gap")
    v = np.abs(np.diff(rec["cmd_q_deg"], axis=0)).max(axis=1) / period_s
    mono = rec["mono_s"][1:]
    before = v[mono <= t_event]
    if len(before) < CRUISE_SAMPLES:
        raise ValueError(f"only {len(before)} samples before the event")
    cruise = float(np.median(before[-CRUISE_SAMPLES:]))
    if cruise <= 1.0:
        raise ValueError(f"not moving before the event ({cruise:.3f} deg/s)")
    if float(before[-CRUISE_SAMPLES:].min()) < BRAKING_RATIO * cruise:
        raise ValueError(f"not in cruise before the event (speeds down to "
                         f"{float(before[-CRUISE_SAMPLES:].min()):.2f} of {cruise:.2f} deg/s)")
    found = []
    for ratio in ratios:
        after = np.nonzero((mono > t_event) & (v < ratio * cruise))[0]
        if not len(after):
            raise ValueError(f"no sample below {ratio:g} x the cruise speed after the event")
        found.append(float(mono[int(after[0])]))
    return found, cruise


def _open(cells: list[Any], period_s: float, mode: Any, **kw: Any) -> Any:
    """A started process-transport cell, registered in ``cells`` for the cleanup."""
    from er50hmi.motion.cell import Cell

    cell = Cell(transport="process", period_s=period_s, mode=mode, realtime=True, **kw)
    cells.append(cell)
    cell.start()
    return cell


def _close(cells: list[Any], cell: Any) -> None:
    with contextlib.suppress(Exception):
        cell.hold_to_run(False)
    with contextlib.suppress(Exception):
        cell.close(timeout_s=5.0)
    with contextlib.suppress(ValueError):
        cells.remove(cell)


def _ok(cell: Any, cmd: Any, timeout_s: float = 10.0) -> str:
    """"" when ``cmd`` ends DONE, else the reason."""
    from er50hmi.motion.status import ReplyKind

    r = cell.call(cmd, timeout_s=timeout_s)
    return "" if r.kind is ReplyKind.DONE else f"{cmd.type_name} {r.kind.value}: {r.reason}"


def _powered(cell: Any) -> str:
    """Reset what is latched (once the braking is over) and power on; "" or the reason."""
    from er50hmi.motion import commands as c
    from er50hmi.motion.status import GroupState

    cell.wait_until(lambda s: not s.braking and not s.moving, timeout_s=10.0)
    st = cell.status()
    if st.estop_latched or st.group_state is GroupState.ERROR_STOP:
        why = _ok(cell, c.Reset(), 5.0)
        if why:
            return why
    if not cell.status().powered:
        return _ok(cell, c.Power(on=True), 10.0)
    return ""


def estop_latency(cell: Any, reps: int, period_s: float) -> dict[str, Any]:
    from er50hmi.motion import commands as c
    from er50hmi.motion.status import ReplyKind

    lat_ms: list[float] = []
    loose_ms: list[float] = []
    cruise: list[float] = []
    errors: list[str] = []
    for _ in range(reps):
        why = _powered(cell) or _ok(cell, c.MoveJ(joints_deg=ESTOP_FROM_DEG,
                                                  speed_percent=100.0), 30.0)
        if why:
            errors.append(why)
            continue
        seq0 = cell.samples_head()
        move = c.MoveJ(joints_deg=ESTOP_TO_DEG, speed_percent=100.0)
        r = cell.wait_accepted(cell.send(move), timeout_s=10.0)
        if r.kind is not ReplyKind.ACCEPTED:
            errors.append(f"MoveJ {r.kind.value}: {r.reason}")
            continue
        st = cell.wait_until(lambda s, i=move.id: s.active_id == i
                             and s.progress > ESTOP_AT_PROGRESS, timeout_s=10.0, poll_s=0.001)
        if st is None:
            errors.append("the MoveJ never reached 30 % of its path")
            cell.call(c.Abort(), timeout_s=5.0)
            continue
        t_send = time.monotonic()
        cell.send(c.EmergencyStop())
        cell.wait(move.id, timeout_s=5.0)
        cell.wait_until(lambda s: not s.braking and not s.moving, timeout_s=5.0)
        # Records reach the ring in batches: wait for the batch holding the braking.
        cell.keep_alive(0.2)
        rec, _, lost = cell.samples_since(seq0)
        if lost:
            errors.append(f"{lost} samples lost")
            continue
        try:
            (t_brake, t_loose), v = first_braking(rec, t_send, period_s)
        except ValueError as exc:
            errors.append(f"e-stop: {exc}")
            continue
        lat_ms.append((t_brake - t_send) * 1e3)
        loose_ms.append((t_loose - t_send) * 1e3)
        cruise.append(v)
    out = _summary("core_estop_latency_ms", lat_ms, reps)
    out.update(_summary("core_estop_latency_99pct_ms", loose_ms, reps))
    out["core_estop_cruise_deg_s"] = round(statistics.median(cruise), 2) if cruise else None
    out["core_estop_errors"] = len(errors)
    if errors:
        out["core_estop_first_error"] = errors[0]
    return out


def accept_latency(cell: Any, reps: int) -> dict[str, Any]:
    """send -> ACCEPTED of a 300 mm MoveL, alternately +Y and back, at standstill."""
    from er50hmi.motion import commands as c
    from er50hmi.motion.status import ReplyKind

    lat_ms: list[float] = []
    errors: list[str] = []
    p0 = tuple(cell.status().cmd_tcp_pose)
    p1 = (p0[0], p0[1] + ACCEPT_LINE_MM, *p0[2:])
    for i in range(reps):
        move = c.MoveL(pose=p1 if i % 2 == 0 else p0, speed_mm_s=ACCEPT_SPEED_MM_S)
        t0 = time.monotonic()
        r = cell.wait_accepted(cell.send(move), timeout_s=10.0)
        t1 = time.monotonic()
        if r.kind is not ReplyKind.ACCEPTED:
            errors.append(f"MoveL {r.kind.value}: {r.reason}")
            break
        lat_ms.append((t1 - t0) * 1e3)
        r = cell.wait(move.id, timeout_s=30.0)
        if r.kind is not ReplyKind.DONE:
            errors.append(f"MoveL {r.kind.value}: {r.reason}")
            break
    out = _summary("command_accept_latency_ms", lat_ms, reps)
    out["command_accept_errors"] = len(errors)
    if errors:
        out["command_accept_first_error"] = errors[0]
    return out


def status_read(cell: Any, calls: int) -> dict[str, Any]:
    """``status()`` back to back (mostly the same snapshot: no unpickling), and paced
    like a GUI timer so that each call meets a new snapshot (unpickled)."""
    took_us = []
    for _ in range(calls):
        t = time.perf_counter_ns()
        cell.status()
        took_us.append((time.perf_counter_ns() - t) / 1e3)
    fresh_us = []
    last = cell.status().seq
    for _ in range(max(1, calls // 10)):
        time.sleep(STATUS_PACE_S)
        t = time.perf_counter_ns()
        st = cell.status()
        dt = (time.perf_counter_ns() - t) / 1e3
        if st.seq != last:
            fresh_us.append(dt)
        last = st.seq
    return {"client_status_read_us_median": round(statistics.median(took_us), 2),
            "client_status_read_us_p99": round(percentile(took_us, 99.0), 2),
            "client_status_read_n": calls,
            "client_status_read_fresh_us_median": (round(statistics.median(fresh_us), 2)
                                                   if fresh_us else None),
            "client_status_read_fresh_n": len(fresh_us)}


def lease_latency(cell: Any, reps: int, period_s: float) -> dict[str, Any]:
    """MANUAL joint jog of J1, Middle; the caller stops calling after one last renewal."""
    from er50hmi.motion import commands as c
    from er50hmi.motion.status import ReplyKind

    lat_ms: list[float] = []
    loose_ms: list[float] = []
    errors: list[str] = []
    why = (_ok(cell, c.SetMode(c.OperatingMode.MANUAL), 5.0)
           or _ok(cell, c.SetSpeedMode(c.SpeedMode.MIDDLE), 5.0))
    if why:
        errors.append(why)
        reps = 0
    for i in range(reps):
        why = _powered(cell)
        if why:
            errors.append(why)
            continue
        cell.hold_to_run(True)
        try:
            jog = cell.send(c.JogJoint(axis=1, direction=1 if i % 2 == 0 else -1))
            r = cell.wait_accepted(jog, timeout_s=5.0)
            if r.kind is not ReplyKind.ACCEPTED:
                errors.append(f"JogJoint {r.kind.value}: {r.reason}")
                continue
            cell.keep_alive(0.6)  # up to jog speed
            seq0 = max(0, cell.samples_head() - 100)
            cell.heartbeat()
            cell.renew_lease()
            t_last = time.monotonic()
            time.sleep(LEASE_SILENCE_S)  # frozen: no call at all
            rec, _, lost = cell.samples_since(seq0)
        finally:
            cell.hold_to_run(False)
        cell.wait(jog, timeout_s=5.0)
        cell.wait_until(lambda s: not s.moving, timeout_s=5.0)
        if lost:
            errors.append(f"{lost} samples lost")
            continue
        try:
            (t_brake, t_loose), _ = first_braking(rec, t_last, period_s)
        except ValueError as exc:
            errors.append(f"lease: {exc}")
            continue
        lat_ms.append((t_brake - t_last) * 1e3)
        loose_ms.append((t_loose - t_last) * 1e3)
    out = _summary("lease_stop_latency_ms", lat_ms, reps)
    out.update(_summary("lease_stop_latency_99pct_ms", loose_ms, reps))
    out["lease_stop_errors"] = len(errors)
    if errors:
        out["lease_stop_first_error"] = errors[0]
    return out


def samples_read(cell: Any, calls: int) -> dict[str, Any]:
    """A 30 Hz reader: each call fetches what arrived since the last one."""
    took_us: list[float] = []
    counts: list[int] = []
    lost_total = 0
    seq = cell.samples_head()
    for _ in range(calls):
        time.sleep(SAMPLES_POLL_S)
        t = time.perf_counter_ns()
        rec, seq, lost = cell.samples_since(seq)
        took_us.append((time.perf_counter_ns() - t) / 1e3)
        counts.append(len(rec))
        lost_total += lost
    return {"samples_since_us_median": round(statistics.median(took_us), 2),
            "samples_since_us_p99": round(percentile(took_us, 99.0), 2),
            "samples_since_records_mean": round(statistics.fmean(counts), 1),
            "samples_since_lost": lost_total,
            "samples_since_n": calls}


def client_latencies(quick: bool, cells: list[Any],
                     start_joints_deg: Sequence[float]) -> dict[str, Any]:
    """Every measurement above; ``cells`` is the benchmark's list for its cleanup."""
    from er50hmi.motion import commands as c

    out: dict[str, Any] = {}
    period_s = 0.002
    cell = _open(cells, period_s, c.OperatingMode.AUTOMATIC,
                 initial_joints_deg=tuple(start_joints_deg))
    try:
        out["core_latency_p2ms_granted"] = cell.status().cycle.realtime
        steps: list[tuple[str, Callable[[], dict[str, Any]]]] = [
            ("accept", lambda: accept_latency(cell, 10 if quick else 30)),
            ("status", lambda: status_read(cell, 500 if quick else 2000)),
            ("estop", lambda: estop_latency(cell, 5 if quick else 20, period_s)),
            ("lease", lambda: lease_latency(cell, 3 if quick else 10, period_s)),
        ]
        for name, step in steps:
            why = _powered(cell)
            if why:
                out[f"core_latency_{name}_setup_error"] = why
            out.update(step())
    finally:
        _close(cells, cell)
    cell = _open(cells, 0.001, c.OperatingMode.AUTOMATIC,
                 initial_joints_deg=tuple(start_joints_deg))
    try:
        out["samples_since_p1ms_granted"] = cell.status().cycle.realtime
        out.update(samples_read(cell, 50 if quick else 200))
    finally:
        _close(cells, cell)
    return out
