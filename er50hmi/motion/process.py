"""The motion side of a cell: the worker, its bus and the motion process's entry point.

Owns what runs where the robot is driven: building the bus from the cell's
picklable configuration (``CellConfig.bus``: the simulated ER50 cell, or EtherCAT through
pysoem from ``ifname`` and the parsed ``cell.toml`` in ``bus_config``), the
worker with its sample ring and stop word, and ``motion_process_main``, the
entry point of the spawned motion process. The client (``motion.cell``) never
imports this module by name: it loads it when it starts a cell (importlib), so
what a GUI imports (the client, commands, status, guards, samples) pulls in
neither the worker nor the fieldbus -- the import contracts check it.
"""

from __future__ import annotations

import signal
import sys
from typing import Any

from er50hmi.motion.cell import SPIN_MAX_S, STATUS_CAPACITY, CellConfig, _QueuePort
from er50hmi.motion.status import Event, EventCode, Severity, Status


def build_bus(cfg: CellConfig, robot: Any) -> Any:
    """The drive bus the configuration names, open: for EtherCAT the whole bring-up (scan,
    identities, mapping, OP) runs here, before the worker's first cycle, so that a failure
    is the start-up's reason (the client raises it from ``start()``)."""
    if cfg.bus == "sim":
        from er50hmi.fieldbus.simcell import SimulatedBus

        return SimulatedBus(robot, cfg.initial_joints_deg)
    if cfg.bus == "soem":
        from dataclasses import replace

        from er50hmi.cellconfig import default_config
        from er50hmi.fieldbus.soem import SoemBus

        m = robot.model
        bus_cfg = cfg.bus_config or default_config(m.gear_ratio, m.encoder_counts_per_rev)
        # The bus's cycle (SYNC0, receive timeout) is the worker's.
        bus = SoemBus(replace(bus_cfg, cycle_s=cfg.period_s), robot.counts_per_deg,
                      ifname=cfg.ifname or bus_cfg.ifname)
        bus.open()
        return bus
    raise ValueError(f"unknown bus {cfg.bus!r}: 'sim' (the simulated ER50 cell) or 'soem' "
                     "(EtherCAT through pysoem)")


def _safety_inputs(cfg: CellConfig) -> dict[str, Any]:
    """``safety_inputs=`` for the worker from the real cell's I/O map ({} when none)."""
    io = getattr(cfg.bus_config, "io", None) if cfg.bus == "soem" else None
    if io is None or not io.safety_inputs():
        return {}
    from er50hmi.motion.safety_inputs import SafetyInputMap

    contacts = io.enabling_device
    # A one-contact enabling device: both of the map's contacts are that input.
    enabling = None if contacts is None else (contacts[0], contacts[-1])
    return {"safety_inputs": SafetyInputMap(estop_chain=io.estop_chain, enabling=enabling,
                                            enabling_panic=io.enabling_panic,
                                            mode_key=io.mode_key)}


class _ProcessPort(_QueuePort):
    def __init__(self, commands: Any, outbox: Any, shm_name: str) -> None:
        from er50hmi.motion.shm import SnapshotWriter

        self.commands = commands
        self.outbox = outbox
        self.writer = SnapshotWriter(shm_name, STATUS_CAPACITY)

    def publish(self, status: Status) -> None:
        self.writer.publish_obj(status)


def build_worker(cfg: CellConfig, port: Any, realtime: tuple[bool, str],
                  heartbeat: bool, samples: Any = None, stops: Any = None) -> Any:
    from er50hmi.kinematics import load_robot

    robot = load_robot(cfg.robot_file)
    bus = build_bus(cfg, robot)
    try:
        return _worker_on(bus, robot, cfg, port, realtime, heartbeat, samples, stops)
    except BaseException:
        bus.close()   # a real bus leaves OP and frees its interface
        raise


def _worker_on(bus: Any, robot: Any, cfg: CellConfig, port: Any, realtime: tuple[bool, str],
               heartbeat: bool, samples: Any, stops: Any) -> Any:
    from er50hmi.motion.worker import MotionWorker, WorkerConfig

    publish_every = 2 if cfg.sim_time is False else 5
    if heartbeat:
        publish_every = max(1, round(0.01 / cfg.period_s))
    # In the motion process with real-time scheduling: spin the last 10 % of the
    # period (at most 150 µs) instead of trusting the wake-up latency.
    spin = min(SPIN_MAX_S, 0.1 * cfg.period_s) if (heartbeat and realtime[0]) else 0.0
    wcfg = WorkerConfig(period_s=cfg.period_s, sim_time=cfg.sim_time,
                        publish_every=publish_every, heartbeat=heartbeat,
                        heartbeat_timeout_s=cfg.heartbeat_timeout_s,
                        realtime=realtime, mode=cfg.mode, spin_s=spin,
                        **_safety_inputs(cfg))
    if samples is None:
        from er50hmi.motion.samples import SampleRing, capacity_for

        samples = SampleRing(capacity_for(cfg.period_s, cfg.samples_history_s))
    worker = MotionWorker(robot, bus, port, wcfg, samples, stops)
    problems = worker.frames.load(cfg.frames, cfg.tool, cfg.frame)
    if problems:
        raise ValueError("cell frames: " + "; ".join(problems))
    return worker


def motion_process_main(cfg: CellConfig, commands: Any, outbox: Any, shm_name: str,
                        ready: Any) -> None:
    """Entry point of the motion process (spawned)."""
    from er50hmi.motion import rt

    # Ctrl-C in the terminal reaches the whole process group: the client decides
    # (it sends Shutdown); a dead client is caught by the heartbeat.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    realtime = (False, "real-time scheduling not requested")
    if cfg.realtime:
        granted, message = rt.request_realtime(50)
        locked, lock_msg = rt.lock_memory()
        rt.set_timer_slack(1)
        realtime = (granted, message + ("" if locked else f"; {lock_msg}"))
    # Python switches threads every 5 ms by default; the queue feeder thread
    # must never hold the interpreter that long against the cycle.
    sys.setswitchinterval(0.0002)
    from er50hmi.motion.samples import SharedSampleRing, capacity_for
    from er50hmi.motion.stopword import StopWatch

    try:
        port = _ProcessPort(commands, outbox, shm_name)
    except Exception as exc:
        _startup_failed(outbox, exc)
        return
    samples = stops = None
    try:
        samples = SharedSampleRing(shm_name + "-samples",
                                   capacity_for(cfg.period_s, cfg.samples_history_s))
        stops = StopWatch.attach(shm_name + "-stop")
        worker = build_worker(cfg, port, realtime, heartbeat=True, samples=samples,
                               stops=stops)
    except Exception as exc:  # the reason goes to the client, which raises it from start()
        _startup_failed(outbox, exc)
        worker = None
    try:
        if worker is not None:
            worker.start()
            ready.set()
            worker.join()
    finally:
        if stops is not None:
            stops.close()
        if samples is not None:
            samples.close()
        port.writer.close()
        port.writer.unlink()
        outbox.close()
        outbox.join_thread()


def _startup_failed(outbox: Any, exc: BaseException) -> None:
    outbox.put(Event(0.0, Severity.ERROR, EventCode.STARTUP_FAILED,
                     f"{exc}" if str(exc) else type(exc).__name__))


# ---- client ------------------------------------------------------------------------------
