"""Fieldbus benchmark: the cyclic exchange, the status channel and the EtherCAT master.

Prints ONE JSON object with flat, unit-carrying keys.

In this process, no privileges needed:

- ``sim_exchange_us_median``: one 6-axis ``SimulatedBus.exchange()`` with the
  drives enabled and the targets moving (median of blocks of 1000 calls);
- ``status_publish_us_median`` / ``status_publish_read_us_median``: a 4 KiB
  snapshot through the shared-memory seqlock channel (writer; writer + reader);
- ``status_pickle_us_median``: pickling one real ``Status`` snapshot (the
  worker does it at every publish in the motion process).

Over a veth pair (issue #10 §6), needs root (raw sockets, creating the pair).
The bench makes the pair itself (``er50b<hex>m`` for the master, ``er50b<hex>c``
for the cell, deleted in a ``finally`` whatever happens; no other interface is
touched) and starts the virtual EtherCAT cell (6 CiA 402 drives + the DIO
terminal) in its own process (``python -m er50hmi.vcell --ifname ... --drives 6
--control ...``):

- ``soem_roundtrip_us_median`` / ``_p99`` / ``_max``: one ``SoemBus.exchange()``
  (pack, ``send_processdata``, the wait, ``receive_processdata``, working counter,
  unpack: what the motion cycle spends on the bus) through the real pysoem master,
  paced by an ``rt.Ticker`` at 2 ms, drives enabled and moving;
  ``soem_roundtrip_cycles`` of them, ``soem_roundtrip_misses`` frames that did
  not come back complete within the bus's receive timeout (60 % of the cycle);
  ``soem_bringup_s`` the ``open()`` (scan, SDO mapping, DC, OP).
- ``soem_p2ms_*`` / ``soem_p1ms_*``: the motion process with the EtherCAT bus in
  its cycle (``plan_cell(CellChoice(bus="soem", ...)).cell(transport="process")``,
  SCHED_FIFO requested, as ``er50hmi --bus soem`` builds it) at 2 ms and 1 ms,
  a MoveJ loop running through the whole window: ``_lateness_p50_us``,
  ``_lateness_p99_us``, ``_lateness_max_us`` (wake-up lateness), ``_exec_p99_us``
  (the worker's work per cycle, wake-up to its next wait: the cycle, the bus
  exchange, publishing), ``_overruns``, ``_cycles`` (``_cycles_expected`` from the
  window's wall time), ``_frames_answered`` (frames the virtual cell answered in
  the window: about one per cycle when the bus really is in the cycle; the
  diagnostics add a few), ``_moves_done``, ``_motion_errors``.
  ``sim_p2ms_*`` / ``sim_p1ms_*``: the same on the simulated bus, in the same run,
  with the same moves. ``soem_cycle_via`` says how the soem cycle was run:
  ``"cell"`` (the motion process) or ``"ticker"`` (a bare ``rt.Ticker`` loop
  around ``SoemBus.exchange`` in this process, normal scheduling, used only when
  the motion process cannot run the soem bus: ``soem_cell_error`` says why).

The virtual cell is a Python process: on a loaded two-core machine it stalls for
tens of ms now and then, so the bus here gets ``lost_frame_window_ms = 150``
(``soem_lost_frame_window_ms``) instead of a real cell's 20, as the tests do.
Without root every ``soem_*`` / ``sim_p*`` key is null, ``soem_skip_reason``
says why (also on stderr) and the run counts as a missed target.

Targets: ``sim_exchange_us_median`` <= 60 µs; ``soem_roundtrip_us_p99`` within
the bus's receive timeout at 2 ms (1200 µs: a slower answer is a lost frame);
no motion error (ErrorStop, a refused move) in any window; the soem cycle run by
the motion process (``soem_cycle_via`` = ``"cell"``; the ticker figures are
given, but the fallback itself is a finding). A missed target is
listed in ``targets_missed``, named on stderr and makes the exit code 1
(``--no-fail``: always 0).

    python bench/fieldbus.py [--quick] [--window S] [--no-fail]

The default run takes about 1.5 minutes (15 s windows), ``--quick`` about 25 s
(3 s windows, 1000 round trips).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import pickle
import platform
import secrets
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

try:
    import er50hmi  # noqa: F401
except ImportError:  # not installed: run from the checkout
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from _targets import finish, missed_targets

from er50hmi.fieldbus.bus import BusOutputs
from er50hmi.fieldbus.cia402 import Cia402Master, DriveState, Wish, state_of
from er50hmi.fieldbus.simcell import SimulatedBus
from er50hmi.kinematics import load_robot
from er50hmi.motion.shm import SnapshotReader, SnapshotWriter
from er50hmi.motion.status import Status

EXCHANGE_TARGET_US = 60.0
ROUNDTRIP_PERIOD_S = 0.002
# SoemBus waits 60 % of the cycle for the answer; later is a lost frame.
ROUNDTRIP_TARGET_US = 0.6 * ROUNDTRIP_PERIOD_S * 1e6
N_DRIVES = 6
LOST_FRAME_WINDOW_MS = 150
IF_PREFIX = "er50b"
READY_TIMEOUT_S = 20.0
# The MoveJ loop of the cycle windows: two joint targets near home, 60 %.
MOVE_A_DEG = (15.0, -5.0, 10.0, 5.0, -20.0, 10.0)
MOVE_B_DEG = (-15.0, 5.0, -10.0, -5.0, 20.0, -10.0)
MOVE_SPEED_PERCENT = 60.0
PERIODS_S = (0.002, 0.001)
CYCLE_FIELDS = ("lateness_p50_us", "lateness_p99_us", "lateness_max_us", "exec_p99_us",
                "overruns", "cycles", "cycles_expected", "granted", "window_s", "frames_answered",
                "motion_errors", "moves_done")


def _blocks(fn, blocks: int, per_block: int) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(per_block):
            fn()
        times.append((time.perf_counter() - t0) / per_block * 1e6)
    return statistics.median(times)


def _enable(bus: Any, out: BusOutputs, inp: Any, cycle: Any) -> Any:
    """Walk the six drives to OPERATION ENABLED, target = actual (``cycle`` exchanges)."""
    masters = [Cia402Master() for _ in range(N_DRIVES)]
    for _ in range(40):
        for i in range(N_DRIVES):
            out.controlword[i] = masters[i].controlword(state_of(inp.statusword[i]),
                                                        Wish.ENABLED)
            out.target_position[i] = inp.position_actual[i]
        inp = cycle()
        if all(state_of(s) is DriveState.OPERATION_ENABLED for s in inp.statusword):
            return inp
    raise RuntimeError(f"the drives did not enable: statuswords "
                       f"{[hex(s) for s in inp.statusword]}")


def bench_exchange(blocks: int) -> dict[str, object]:
    robot = load_robot()
    bus = SimulatedBus(robot)
    out = BusOutputs()
    inp = bus.open()
    _enable(bus, out, inp, lambda: bus.exchange(out, 0.001))
    k = robot.counts_per_deg
    step = [round(k[i] * 0.02) for i in range(6)]

    def one() -> None:
        tp = out.target_position
        for i in range(6):
            tp[i] += step[i]
        bus.exchange(out, 0.001)

    us = _blocks(one, blocks, 1000)
    return {"sim_exchange_us_median": round(us, 2),
            "sim_exchange_target_us": EXCHANGE_TARGET_US,
            "sim_exchange_ok": us <= EXCHANGE_TARGET_US}


def bench_status_channel(blocks: int) -> dict[str, object]:
    payload = os.urandom(4096)
    status = Status()
    with SnapshotWriter(None, 8192) as writer, SnapshotReader(writer.name) as reader:
        pub = _blocks(lambda: writer.publish(payload), blocks, 1000)

        def both() -> None:
            writer.publish(payload)
            reader.read()

        both_us = _blocks(both, blocks, 1000)
    pick = _blocks(lambda: pickle.dumps(status, protocol=5), blocks, 1000)
    return {"status_publish_us_median": round(pub, 2),
            "status_publish_read_us_median": round(both_us, 2),
            "status_pickle_us_median": round(pick, 2),
            "status_pickle_bytes": len(pickle.dumps(status, protocol=5))}


# ---- the veth pair and the virtual cell ------------------------------------------------
def network_problem() -> str:
    """'' when this process may make a veth pair and send raw frames, else why not."""
    if not sys.platform.startswith("linux"):
        return "the virtual EtherCAT cell needs Linux (AF_PACKET raw sockets)"
    if os.geteuid() != 0:
        return ("the EtherCAT figures need root (raw sockets, creating a veth pair): run "
                "'sudo .venv/bin/python bench/fieldbus.py'")
    if shutil.which("ip") is None:
        return "the EtherCAT figures need the 'ip' command (iproute2) to make a veth pair"
    return ""


def _ip(*args: str) -> None:
    r = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=10)
    if r.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {r.stderr.strip()}")


@contextlib.contextmanager
def veth_pair() -> Iterator[tuple[str, str]]:
    """A fresh veth pair (master end, cell end), both up; always deleted afterwards."""
    tag = secrets.token_hex(3)
    master_if, cell_if = f"{IF_PREFIX}{tag}m", f"{IF_PREFIX}{tag}c"
    _ip("link", "add", master_if, "type", "veth", "peer", "name", cell_if)
    try:
        for name in (master_if, cell_if):
            # No IPv6 chatter on the link: only EtherCAT frames cross it.
            subprocess.run(["sysctl", "-q", "-w", f"net.ipv6.conf.{name}.disable_ipv6=1"],
                           capture_output=True, timeout=10)
            _ip("link", "set", name, "up")
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            with contextlib.suppress(OSError):
                if all(Path(f"/sys/class/net/{n}/carrier").read_text().strip() == "1"
                       for n in (master_if, cell_if)):
                    break
            time.sleep(0.01)
        yield master_if, cell_if
    finally:
        # Deleting one end deletes the pair.
        subprocess.run(["ip", "link", "del", master_if], capture_output=True, timeout=10)


def _die_with_parent() -> None:
    """In the child: SIGTERM when the bench dies (no virtual cell left behind)."""
    import ctypes

    ctypes.CDLL(None).prctl(1, signal.SIGTERM)   # PR_SET_PDEATHSIG


@contextlib.contextmanager
def virtual_cell(cell_if: str) -> Iterator[Any]:
    """The virtual cell (6 drives + DIO) in its own process on ``cell_if``; yields its
    control client. Stopped (SIGTERM, then SIGKILL) afterwards."""
    from er50hmi.vcell.server import VCellClient

    folder = tempfile.mkdtemp(prefix="er50b-")
    control = os.path.join(folder, "vcell.sock")
    proc = subprocess.Popen(
        [sys.executable, "-m", "er50hmi.vcell", "--ifname", cell_if, "--drives",
         str(N_DRIVES), "--control", control, "--watchdog-ms", "1000"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True,
        preexec_fn=_die_with_parent)
    client = None
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        if not line.startswith("vcell ready"):
            proc.kill()
            _out, err = proc.communicate(timeout=10)
            raise RuntimeError(f"the virtual cell did not start: {line.strip()!r} "
                               f"{err.strip()!r}")
        deadline = time.monotonic() + READY_TIMEOUT_S
        while not os.path.exists(control) and time.monotonic() < deadline:
            time.sleep(0.01)
        client = VCellClient(control)
        client.ping()
        yield client
    finally:
        if client is not None:
            client.close()
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(5)
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()
        shutil.rmtree(folder, ignore_errors=True)


def _bus_config(ifname: str, period_s: float) -> Any:
    from dataclasses import replace

    from er50hmi.cellconfig import default_config

    m = load_robot().model
    cfg = default_config(m.gear_ratio, m.encoder_counts_per_rev, ifname=ifname)
    return replace(cfg, cycle_s=period_s, lost_frame_window_s=LOST_FRAME_WINDOW_MS / 1000)


# ---- (a) the round trip ---------------------------------------------------------------
def _ticker_loop(bus: Any, period_s: float, cycles: int) -> tuple[list[float], dict[str, Any]]:
    """``cycles`` exchanges on an ``rt.Ticker`` grid, drives enabled, J1..J6 moving
    0.01 deg a cycle back and forth; the exchange times (µs) and the ticker's stats."""
    from er50hmi.motion import rt

    robot = load_robot()
    out = BusOutputs()
    inp = bus.open()
    ticker = rt.Ticker(period_s)
    ticker.start()

    def paced() -> Any:
        ticker.wait()
        return bus.exchange(out, period_s)

    _enable(bus, out, inp, paced)
    stats = rt.CycleStats(period_s, capacity=cycles + 10)
    ticker.stats = stats   # the figures cover the measured cycles only
    step = [round(k * 0.01) for k in robot.counts_per_deg]
    times: list[float] = []
    tp = out.target_position
    for n in range(cycles):
        sign = 1 if (n // 500) % 2 == 0 else -1   # 1 s out, 1 s back at 2 ms
        for i in range(N_DRIVES):
            tp[i] += sign * step[i]
        ticker.wait()
        t0 = time.perf_counter()
        bus.exchange(out, period_s)
        times.append((time.perf_counter() - t0) * 1e6)
    return times, stats.snapshot()


def _pct(values: list[float], p: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(p / 100.0 * (len(ordered) - 1)))]


def bench_roundtrip(master_if: str, cycles: int) -> dict[str, Any]:
    from er50hmi.fieldbus.soem import SoemBus

    bus = SoemBus(_bus_config(master_if, ROUNDTRIP_PERIOD_S), load_robot().counts_per_deg)
    try:
        t0 = time.monotonic()
        bus.open()
        bringup_s = time.monotonic() - t0
        misses0 = bus.misses
        times, _stats = _ticker_loop(bus, ROUNDTRIP_PERIOD_S, cycles)
        misses = bus.misses - misses0
    finally:
        bus.close()
    return {
        "soem_bringup_s": round(bringup_s, 3),
        "soem_roundtrip_us_median": round(statistics.median(times), 1),
        "soem_roundtrip_us_p99": round(_pct(times, 99.0), 1),
        "soem_roundtrip_us_max": round(max(times), 1),
        "soem_roundtrip_cycles": len(times),
        "soem_roundtrip_misses": misses,
        "soem_roundtrip_period_ms": ROUNDTRIP_PERIOD_S * 1e3,
        "soem_roundtrip_target_us": ROUNDTRIP_TARGET_US,
        "soem_roundtrip_via": "SoemBus.exchange",
    }


# ---- (b) the motion cycle with the bus in it -----------------------------------------------
def _move_loop(cell: Any, window_s: float,
               frames: Callable[[], int]) -> tuple[float, int, int, list[str]]:
    """ResetCycleStats, then MoveJ A <-> B until the window is over; (wall s, frames the
    cell answered in the window, moves, errors). An ErrorStop is reset so the window goes
    on moving (and counted as an error)."""
    from er50hmi.motion import commands as c
    from er50hmi.motion.status import GroupState, ReplyKind

    errors: list[str] = []
    r = cell.call(c.Power(on=True), timeout_s=10.0)
    if r.kind is not ReplyKind.DONE:
        raise RuntimeError(f"Power on {r.kind.value}: {r.reason}")
    cell.wait_until(lambda s: s.cycle.cycles > 0, timeout_s=5.0)
    r = cell.call(c.MoveJ(joints_deg=MOVE_A_DEG, speed_percent=MOVE_SPEED_PERCENT), 30.0)
    if r.kind is not ReplyKind.DONE:
        raise RuntimeError(f"MoveJ to the start {r.kind.value}: {r.reason}")
    r = cell.call(c.ResetCycleStats(), timeout_s=5.0)
    if r.kind is not ReplyKind.DONE:
        raise RuntimeError(f"ResetCycleStats {r.kind.value}: {r.reason}")
    frames0 = frames()
    t0 = time.monotonic()
    moves = 0
    target = MOVE_B_DEG
    while time.monotonic() - t0 < window_s:
        r = cell.call(c.MoveJ(joints_deg=target, speed_percent=MOVE_SPEED_PERCENT), 30.0)
        if r.kind is ReplyKind.DONE:
            moves += 1
            target = MOVE_A_DEG if target is MOVE_B_DEG else MOVE_B_DEG
            continue
        st = cell.status()
        errors.append(f"MoveJ {r.kind.value}: {r.reason or st.error}")
        if st.controller_lost:
            break
        if st.group_state is GroupState.ERROR_STOP or st.estop_latched:
            cell.call(c.Reset(), timeout_s=10.0)
            cell.call(c.Power(on=True), timeout_s=10.0)
    wall = time.monotonic() - t0
    return wall, frames() - frames0, moves, errors


def cycle_window(bus: str, period_s: float, window_s: float, master_if: str,
                 vc: Any) -> dict[str, Any]:
    """One window of the motion process on ``bus`` ("sim" or "soem") at ``period_s``."""
    from er50hmi.app import CellChoice, plan_cell
    from er50hmi.cellconfig import CELL_FILE, render_cell_config
    from er50hmi.motion import commands as c
    from er50hmi.motion.cell import Cell

    tag = f"{bus}_p{round(period_s * 1e3)}ms"
    folder = tempfile.mkdtemp(prefix="er50b-cell-")
    try:
        if bus == "soem":
            # The user's path: a cell folder whose cell.toml names the bus.
            Path(folder, CELL_FILE).write_text(
                render_cell_config(_bus_config(master_if, period_s)))
            plan = plan_cell(CellChoice(bus="soem", cell_dir=folder, period_s=period_s,
                                        ifname=master_if))
            cell = plan.cell(transport="process", mode=c.OperatingMode.AUTOMATIC,
                             realtime=True)
        else:
            cell = Cell(transport="process", period_s=period_s, bus="sim",
                        mode=c.OperatingMode.AUTOMATIC, realtime=True)
        with cell:
            wall, frames, moves, errors = _move_loop(
                cell, window_s, lambda: int(vc.status()["frames_out"]))
            # The cycle figures come with the status every 200 cycles: wait for the
            # first refresh after the window so it is all in them.
            seen = cell.status().cycle.cycles
            st = cell.wait_until(lambda s: s.cycle.cycles != seen, timeout_s=5.0) \
                or cell.status()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    ci = st.cycle
    out: dict[str, Any] = {
        f"{tag}_lateness_p50_us": round(ci.lateness_p50_us, 1),
        f"{tag}_lateness_p99_us": round(ci.lateness_p99_us, 1),
        f"{tag}_lateness_max_us": round(ci.lateness_max_us, 1),
        f"{tag}_exec_p99_us": round(ci.exec_p99_us, 1),
        f"{tag}_overruns": ci.overruns,
        f"{tag}_cycles": ci.cycles,
        f"{tag}_cycles_expected": round(wall / period_s),
        f"{tag}_granted": ci.realtime,
        f"{tag}_window_s": round(wall, 2),
        f"{tag}_frames_answered": frames if bus == "soem" else None,
        f"{tag}_motion_errors": len(errors),
        f"{tag}_moves_done": moves,
    }
    if errors:
        out[f"{tag}_first_error"] = errors[0]
    return out


def ticker_window(period_s: float, window_s: float, master_if: str,
                  vc: Any) -> dict[str, Any]:
    """The fallback: ``SoemBus.exchange`` on a bare ``rt.Ticker`` in this process."""
    from er50hmi.fieldbus.soem import SoemBus

    tag = f"soem_p{round(period_s * 1e3)}ms"
    n = max(1, round(window_s / period_s))
    bus = SoemBus(_bus_config(master_if, period_s), load_robot().counts_per_deg)
    try:
        frames0 = int(vc.status()["frames_out"])
        t0 = time.monotonic()
        _times, snap = _ticker_loop(bus, period_s, n)
        wall = time.monotonic() - t0
        frames = int(vc.status()["frames_out"]) - frames0
    finally:
        bus.close()
    return {
        f"{tag}_lateness_p50_us": round(float(snap["lateness_p50_us"] or 0.0), 1),
        f"{tag}_lateness_p99_us": round(float(snap["lateness_p99_us"] or 0.0), 1),
        f"{tag}_lateness_max_us": round(float(snap["lateness_max_us"] or 0.0), 1),
        f"{tag}_exec_p99_us": round(float(snap["exec_p99_us"] or 0.0), 1),
        f"{tag}_overruns": int(snap["overruns"] or 0),
        f"{tag}_cycles": int(snap["cycles"] or 0),
        f"{tag}_cycles_expected": n,
        f"{tag}_granted": False,
        f"{tag}_window_s": round(wall, 2),
        f"{tag}_frames_answered": frames,
        f"{tag}_motion_errors": 0,
        f"{tag}_moves_done": None,
    }


def null_keys(reason: str) -> dict[str, Any]:
    """Every EtherCAT key, null, and why."""
    out: dict[str, Any] = {"soem_measured": False, "soem_skip_reason": reason,
                           "soem_cycle_via": None, "soem_bringup_s": None}
    for k in ("median", "p99", "max"):
        out[f"soem_roundtrip_us_{k}"] = None
    out.update(soem_roundtrip_cycles=None, soem_roundtrip_misses=None)
    for bus in ("sim", "soem"):
        for period in PERIODS_S:
            for field in CYCLE_FIELDS:
                out[f"{bus}_p{round(period * 1e3)}ms_{field}"] = None
    return out


def bench_soem(quick: bool, window_s: float) -> dict[str, Any]:
    why = network_problem()
    if why:
        print(f"fieldbus bench: EtherCAT figures not measured: {why}", file=sys.stderr)
        return null_keys(why)
    out: dict[str, Any] = {"soem_measured": True, "soem_skip_reason": None,
                           "soem_drives": N_DRIVES, "soem_window_s": window_s,
                           "soem_lost_frame_window_ms": LOST_FRAME_WINDOW_MS}
    with veth_pair() as (master_if, cell_if), virtual_cell(cell_if) as vc:
        out["soem_slaves"] = len(vc.status()["slaves"])
        out.update(bench_roundtrip(master_if, 1000 if quick else 5000))
        via = "cell"
        for period in PERIODS_S:
            out.update(cycle_window("sim", period, window_s, master_if, vc))
            if via == "cell":
                try:
                    out.update(cycle_window("soem", period, window_s, master_if, vc))
                except Exception as exc:   # the motion process cannot run the soem bus
                    via = "ticker"
                    out["soem_cell_error"] = f"{type(exc).__name__}: {exc}"
            if via == "ticker":
                out.update(ticker_window(period, window_s, master_if, vc))
        out["soem_cycle_via"] = via
    return out


def _loadavg() -> list[float] | None:
    with contextlib.suppress(OSError):
        return [float(v) for v in Path("/proc/loadavg").read_text().split()[:3]]
    return None


def missed(out: dict[str, Any]) -> list[str]:
    """The missed targets, by key (a run without the EtherCAT figures is one)."""
    found: list[str] = []
    checks: list[tuple[str, float, str, float]] = [
        ("sim_exchange_us_median", out["sim_exchange_us_median"], "<=", EXCHANGE_TARGET_US)]
    if not out.get("soem_measured"):
        found.append(f"soem_measured = false ({out.get('soem_skip_reason')})")
    else:
        if out.get("soem_cycle_via") != "cell":
            found.append(f"soem_cycle_via = {out.get('soem_cycle_via')} (the motion process "
                         f"could not run the EtherCAT bus: {out.get('soem_cell_error')})")
        checks.append(("soem_roundtrip_us_p99", out["soem_roundtrip_us_p99"], "<=",
                       ROUNDTRIP_TARGET_US))
        for bus in ("sim", "soem"):
            for period in PERIODS_S:
                key = f"{bus}_p{round(period * 1e3)}ms_motion_errors"
                checks.append((key, out[key], "<=", 0))
    return found + missed_targets(checks)


def _raise_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="fewer repetitions, 3 s cycle windows (about 25 s)")
    ap.add_argument("--window", type=float, default=None, metavar="S",
                    help="cycle window length in seconds (overrides 15 / --quick 3)")
    ap.add_argument("--no-fail", action="store_true",
                    help="exit 0 even when a target is missed (for exploring)")
    args = ap.parse_args()
    window_s = args.window if args.window is not None else (3.0 if args.quick else 15.0)
    if not window_s > 0:
        ap.error(f"--window must be > 0 s, got {window_s:g}")
    # Ctrl-C and SIGTERM both end in the finally blocks (veth pair, virtual cell).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _raise_interrupt)
    blocks = 5 if args.quick else 30
    out: dict[str, Any] = {"quick": args.quick, "loadavg_start": _loadavg()}
    try:
        out.update(bench_exchange(blocks))
        out.update(bench_status_channel(blocks))
        out.update(bench_soem(args.quick, window_s))
    except KeyboardInterrupt:
        print("interrupted: the veth pair and the virtual cell are removed", file=sys.stderr)
        return 130
    out.update({"loadavg_end": _loadavg(), "cpus": os.cpu_count(),
                "kernel": platform.release(), "python": platform.python_version()})
    finish(out, missed(out), ["--no-fail"] if args.no_fail else [])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
