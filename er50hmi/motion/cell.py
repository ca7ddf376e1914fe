"""The ``Cell`` API: start a motion worker on a bus and talk to it.

Owns the client side of the three channels and hides the transport:

- ``transport="process"`` (the HMI's default): the worker runs in its own
  motion process (multiprocessing, spawn) that asks for SCHED_FIFO. Commands
  go down a ``multiprocessing.Queue``, the status comes back through shared
  memory (seqlock, no torn snapshot), replies and events on a second queue.
  The client sends a heartbeat every 100 ms; the motion process stops all
  motion when it stops for 0.5 s, and the client reports "controller lost"
  when the motion process dies.
- ``transport="thread"``: the same worker in this process, as a thread, for
  headless runs on simulated time and for fast tests.

Typical use::

    with Cell(transport="thread", sim_time=True, mode=OperatingMode.AUTOMATIC) as cell:
        cell.call(Power(on=True))
        reply = cell.call(MoveL(pose=(...), speed_mm_s=50))
"""

from __future__ import annotations

import contextlib
import importlib
import multiprocessing as mp
import queue
import threading
import time
from collections import OrderedDict, deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

from er50hmi.motion import commands as c
from er50hmi.motion.status import Event, EventCode, Reply, ReplyKind, Severity, Status
from er50hmi.motion.stopword import is_stop

# The caller's thread sends a heartbeat at most this often (from its own calls).
HEARTBEAT_PERIOD_S = 0.1
# A held enabling switch is renewed at most this often by the holder's own calls.
LEASE_RENEW_S = 0.04
# While waiting, the holder's thread wakes this often to renew.
_WAIT_SLICE_S = 0.02
# The status channel: the largest allowed status (64 frames and tools, long names, a
# 4 KiB recording path, a dozen warnings) is about 15 KiB; room to spare.
STATUS_CAPACITY = 65536
SPIN_MAX_S = 150e-6
REPLY_MEMORY = 20000
# The worker takes at most this many commands from the queue in one cycle.
COMMANDS_PER_CYCLE = 64


@dataclass(frozen=True)
class CellConfig:
    """Everything the motion side needs to build the worker (picklable)."""

    period_s: float = 0.002
    sim_time: bool = False
    robot_file: str | None = None
    initial_joints_deg: tuple[float, ...] | None = None
    mode: c.OperatingMode = c.OperatingMode.MANUAL
    realtime: bool = True
    bus: str = "sim"
    samples_history_s: float = 60.0   # the sample ring holds at least this much (s)
    heartbeat_timeout_s: float = 0.5  # no client heartbeat this long: motion pauses
    not_responding_s: float = 0.3     # no new status this long: "controller not responding"
    # Tool and user frames defined before the first cycle: (kind, name, pose), e.g.
    # from the cell folder; then the active tool and jog frame ("" = the defaults).
    frames: tuple[tuple[str, str, tuple[float, ...]], ...] = ()
    tool: str = ""
    frame: str = ""
    # The EtherCAT bus (bus "soem"): the network interface, and the real cell's parsed
    # configuration (er50hmi.cellconfig.CellConfig, frozen and picklable; None: the
    # documented defaults). Typed Any: the client side never imports the fieldbus.
    ifname: str = ""
    bus_config: Any = None


BUS_KINDS = ("sim", "soem")


def _motion_side() -> Any:
    """The motion side (worker, bus, motion process), loaded only when a cell starts:
    by name, so that importing the client does not import the worker or the fieldbus."""
    return importlib.import_module("er50hmi.motion.process")


class ControllerLost(RuntimeError):
    pass


# ---- worker-side ports -------------------------------------------------------------
class _QueuePort:
    """Commands from a queue (``queue.Queue`` or ``multiprocessing.Queue``)."""

    commands: Any
    outbox: Any

    def poll(self, limit: int = COMMANDS_PER_CYCLE) -> list[c.Command]:
        """At most ``limit`` queued commands: the rest wait for the next cycle, so a
        flood of commands cannot stretch one cycle (the stop word is read each cycle)."""
        out: list[c.Command] = []
        q = self.commands
        while len(out) < limit:
            try:
                out.append(q.get_nowait())
            except queue.Empty:
                break
        return out

    def wait(self, timeout_s: float) -> list[c.Command]:
        try:
            first = self.commands.get(timeout=timeout_s)
        except queue.Empty:
            return []
        return [first, *self.poll(COMMANDS_PER_CYCLE - 1)]

    def emit(self, item: Reply | Event) -> None:
        self.outbox.put(item)


class _ThreadPort(_QueuePort):
    def __init__(self) -> None:
        self.commands: queue.Queue[c.Command] = queue.Queue()
        self.outbox: queue.Queue[Reply | Event] = queue.Queue()
        self.latest = Status()

    def publish(self, status: Status) -> None:
        self.latest = status  # one reference swap: readers see old or new, never torn


class Cell:
    """A robot cell: the motion worker on a bus, seen through the three channels."""

    def __init__(self, *, transport: str = "process", period_s: float = 0.002,
                 sim_time: bool = False, robot_file: str | None = None,
                 initial_joints_deg: Sequence[float] | None = None,
                 mode: c.OperatingMode = c.OperatingMode.MANUAL,
                 realtime: bool = True, bus: str = "sim",
                 samples_history_s: float = 60.0, heartbeat_timeout_s: float = 0.5,
                 not_responding_s: float = 0.3,
                 frames: Sequence[tuple[str, str, Sequence[float]]] = (),
                 tool: str = "", frame: str = "", ifname: str = "",
                 bus_config: Any = None) -> None:
        if transport not in ("thread", "process"):
            raise ValueError(f"transport must be 'thread' or 'process', not {transport!r}")
        if transport == "process" and sim_time:
            raise ValueError("simulated time runs in-process: use transport='thread'")
        if bus not in BUS_KINDS:
            raise ValueError(f"unknown bus {bus!r}: 'sim' (the simulated ER50 cell) or "
                             "'soem' (EtherCAT through pysoem)")
        if bus == "soem":
            if sim_time:
                raise ValueError("the EtherCAT bus runs in real time: sim_time needs "
                                 "bus='sim'")
            if initial_joints_deg:
                raise ValueError("initial_joints_deg is for the simulated cell: on the "
                                 "EtherCAT bus the robot is where its encoders say")
            if not (ifname or getattr(bus_config, "ifname", "")):
                raise ValueError("bus='soem' needs the network interface: ifname='eth1' "
                                 "(or a bus_config that names it)")
        self.transport = transport
        self.config = CellConfig(period_s, sim_time, robot_file,
                                 tuple(initial_joints_deg) if initial_joints_deg else None,
                                 mode, realtime, bus, samples_history_s,
                                 heartbeat_timeout_s, not_responding_s,
                                 tuple((k, n, tuple(float(v) for v in p)) for k, n, p in frames),
                                 tool, frame, ifname=ifname, bus_config=bus_config)
        # Replies by command id, the newest REPLY_MEMORY ids (a cell runs for weeks).
        self._replies: OrderedDict[int, list[Reply]] = OrderedDict()
        self._cond = threading.Condition()
        self._events: deque[Event] = deque()
        self._listeners: list[Callable[[Event | Reply], None]] = []
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._lost = False
        self._lost_reason = ""
        self._last_status = Status()
        self._last_seq_change = time.monotonic()
        # The watchdogs' threads: the caller's (heartbeat) and the holder's (lease).
        self._caller: int | None = None
        self._holder: int | None = None
        self._last_beat = 0.0
        self._last_renew = 0.0
        self._not_responding = False
        self.worker: Any = None
        self._proc: Any = None
        self._started = False

    # ---- life cycle ----------------------------------------------------------------
    def start(self) -> Cell:
        if self._started:
            return self
        self._started = True
        self._caller = threading.get_ident()
        if self.transport == "thread":
            from er50hmi.motion.stopword import StopWatch, StopWord

            self._port = _ThreadPort()
            self._stopword: Any = StopWord()
            try:
                self.worker = _motion_side().build_worker(
                    self.config, self._port, (False, "thread transport (no real-time "
                                                     "scheduling)"),
                    heartbeat=False, stops=StopWatch(self._stopword.buf))
            except Exception as exc:
                self._started = False
                raise ControllerLost(f"the motion worker did not start: {exc}") from exc
            self.worker.start()
            self._outbox: Any = self._port.outbox
            self._commands: Any = self._port.commands
            self._samples: Any = self.worker.samples.reader()
        else:
            ctx = mp.get_context("spawn")
            self._commands = ctx.Queue()
            self._outbox = ctx.Queue()
            import uuid

            from er50hmi.motion.stopword import SharedStopWord

            self._shm_name = f"er50-{uuid.uuid4().hex[:12]}"
            self._stopword = SharedStopWord(self._shm_name + "-stop")
            ready = ctx.Event()
            self._proc = ctx.Process(target=_motion_side().motion_process_main,
                                     name="er50-motion",
                                     args=(self.config, self._commands, self._outbox,
                                           self._shm_name, ready), daemon=True)
            self._proc.start()
            deadline = time.monotonic() + 30.0
            while not ready.wait(0.05):
                if not self._proc.is_alive() or time.monotonic() > deadline:
                    code = self._proc.exitcode
                    why = self._startup_reason()
                    self._proc.kill()
                    self._proc.join(5)
                    self._stopword.close()
                    self._started = False
                    if why:
                        raise ControllerLost(f"the motion process did not start: {why}")
                    raise ControllerLost(
                        "the motion process did not start" + (
                            f" (exit code {code})" if code is not None else " within 30 s"))
            from er50hmi.motion.shm import SnapshotReader

            self._reader = SnapshotReader(self._shm_name)
            # One reader, many client threads (GUI, executor): reads take turns.
            self._reader_lock = threading.Lock()
            from er50hmi.motion.samples import SharedSampleReader

            self._samples = SharedSampleReader(self._shm_name + "-samples")
        self._spawn(self._outbox_loop, "er50-events")
        # Wait for the first status so callers see real joints.
        deadline = time.monotonic() + 10.0
        while self.status().seq == 0 and time.monotonic() < deadline and not self._lost:
            time.sleep(0.005)
        return self

    def _startup_reason(self) -> str:
        """What a motion process that failed to start said (it puts it on the outbox)."""
        with contextlib.suppress(Exception):
            item = self._outbox.get(timeout=1.0)
            if isinstance(item, Event) and item.code == EventCode.STARTUP_FAILED:
                return item.message
        return ""

    def _spawn(self, fn: Callable[[], None], name: str) -> None:
        t = threading.Thread(target=fn, name=name, daemon=True)
        t.start()
        self._threads.append(t)

    def close(self, timeout_s: float = 10.0) -> None:
        """Stop motion, disable the drives, end the worker (and its process)."""
        if not self._started:
            return
        self._holder = None
        if not self._lost:
            with contextlib.suppress(Exception):
                self.call(c.Shutdown(), timeout_s=timeout_s)
        self._stop.set()
        if self.transport == "thread":
            self.worker.join(timeout_s)
        else:
            self._proc.join(timeout_s)
            if self._proc.is_alive():
                self._proc.kill()
                self._proc.join(5)
            with contextlib.suppress(Exception):
                self._reader.close()
            with contextlib.suppress(Exception):
                self._samples.close()
            with contextlib.suppress(Exception):
                self._stopword.close()
        for t in self._threads:
            t.join(timeout_s)
        if self.transport == "process":
            with contextlib.suppress(Exception):
                self._commands.close()
                self._commands.join_thread()
        self._started = False

    def __enter__(self) -> Cell:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---- background threads -------------------------------------------------------------
    def _outbox_loop(self) -> None:
        while not self._stop.is_set():
            try:
                item = self._outbox.get(timeout=0.1)
            except queue.Empty:
                self._check_alive()
                continue
            except (EOFError, OSError):
                self._mark_lost("the motion process closed its channel")
                return
            self._dispatch(item)

    def _dispatch(self, item: Reply | Event) -> None:
        if isinstance(item, Reply):
            with self._cond:
                self._replies.setdefault(item.id, []).append(item)
                while len(self._replies) > REPLY_MEMORY:
                    self._replies.popitem(last=False)
                self._cond.notify_all()
        else:
            with self._cond:
                self._events.append(item)
                if len(self._events) > 10000:
                    self._events.popleft()
        for fn in list(self._listeners):
            with contextlib.suppress(Exception):
                fn(item)

    def _check_alive(self) -> None:
        if self._lost:
            return
        if self.transport == "process":
            if self._proc is not None and not self._proc.is_alive():
                self._mark_lost(f"the motion process ended (exit code {self._proc.exitcode})")
        elif self.worker is not None and not self.worker.is_alive() and not self._stop.is_set():
            self._mark_lost(self.worker.crashed or "the motion worker thread ended")

    def _mark_lost(self, reason: str) -> None:
        if self._lost or self._stop.is_set():
            return
        self._lost = True
        self._lost_reason = reason
        ev = Event(self._last_status.t_s, Severity.ERROR, EventCode.CONTROLLER_LOST,
                   f"controller lost: {reason}")
        self._dispatch(ev)
        with self._cond:
            self._cond.notify_all()

    # ---- the API -----------------------------------------------------------------------------
    @property
    def lost(self) -> bool:
        return self._lost

    # ---- the watchdogs: the caller's thread and the holder's ----------------------------------
    def _tick(self) -> None:
        """Every API call from the caller's thread is a heartbeat (at most every 100 ms);
        every call from the holder's thread renews the lease (at most every 40 ms). A
        thread that stops calling stops both: a frozen GUI stops the robot."""
        if self._lost or not self._started:
            return
        me = threading.get_ident()
        now = time.monotonic()
        if me == self._caller and now - self._last_beat >= HEARTBEAT_PERIOD_S:
            self._last_beat = now
            self._commands.put(c.Heartbeat())
        if me == self._holder and now - self._last_renew >= LEASE_RENEW_S:
            self._last_renew = now
            self._commands.put(c.HoldToRun())

    @property
    def holding(self) -> bool:
        """The enabling switch is pressed by one of this client's threads."""
        return self._holder is not None

    def claim_heartbeat(self) -> None:
        """From now on the calling thread is the one whose calls are the heartbeat
        (by default the thread that started the cell)."""
        self._caller = threading.get_ident()

    def heartbeat(self) -> None:
        """The caller is alive (the HMI's timer calls this, or any other call, every tick).

        Only the caller's thread keeps the robot going: from another thread this raises."""
        if threading.get_ident() != self._caller:
            raise RuntimeError("heartbeat() from a thread that is not the cell's caller: "
                               "call claim_heartbeat() from the thread that watches the robot")
        self._last_beat = 0.0
        self._tick()

    def hold_to_run(self, active: bool) -> None:
        """Press (True) or release (False) the enabling switch from the calling thread.

        While pressed, that thread's calls renew the lease (``renew_lease()``, the
        waiting calls, ``status()``); when it stops calling, the lease runs out within
        0.1 s and a jog stops, a MANUAL motion pauses on its path. Releasing ends the
        lease at once and releases a jog through the stop channel."""
        if self._lost:
            self._holder = None
            return
        if active:
            self._holder = threading.get_ident()
            self._last_renew = time.monotonic()
            self._commands.put(c.HoldToRun())
        elif self._holder is not None:
            self._holder = None
            self.send(c.JogStop())
            self._commands.put(c.HoldToRun(duration_s=0.0))

    def renew_lease(self) -> None:
        """The enabling switch is still pressed (call at least every 0.1 s while held)."""
        if threading.get_ident() != self._holder:
            raise RuntimeError("renew_lease() from a thread that does not hold the enabling "
                               "switch: hold_to_run(True) from the observing thread first")
        self._last_renew = 0.0
        self._tick()

    @contextlib.contextmanager
    def held(self) -> Iterator[None]:
        """The enabling switch pressed for the block, renewed by this thread's calls."""
        self.hold_to_run(True)
        try:
            yield
        finally:
            self.hold_to_run(False)

    def keep_alive(self, seconds: float) -> None:
        """Wait ``seconds`` while renewing what this thread owns (heartbeat, lease):
        a script's or test's ``sleep`` that keeps its controls pressed."""
        end = time.monotonic() + seconds
        while True:
            self._tick()
            left = end - time.monotonic()
            if left <= 0:
                return
            time.sleep(min(left, _WAIT_SLICE_S))

    # ---- the API -------------------------------------------------------------------------
    def send(self, cmd: c.Command) -> int:
        """Queue a command; returns its id. Refused at once when the controller is lost."""
        self._tick()
        if self._lost:
            self._dispatch(Reply(cmd.id, ReplyKind.REJECTED,
                                 f"controller lost: {self._lost_reason}", cmd.type_name))
            return cmd.id
        if is_stop(cmd):
            # Straight into the worker's next cycle; the queued copy is for the log
            # and is answered once.
            self._stopword.signal(cmd)
        self._commands.put(cmd)
        return cmd.id

    def replies(self, command_id: int) -> list[Reply]:
        with self._cond:
            return list(self._replies.get(command_id, []))

    def wait(self, command_id: int, timeout_s: float = 10.0) -> Reply:
        """The final reply (rejected, done or failed) for ``command_id``.

        A timeout or a lost controller gives a FAILED reply, not an exception.
        """
        return self._wait_for(command_id, timeout_s,
                              lambda got: next((r for r in got if r.final), None))

    def wait_accepted(self, command_id: int, timeout_s: float = 10.0) -> Reply:
        """The first reply: accepted, or the final one if it never got accepted."""
        return self._wait_for(command_id, timeout_s, lambda got: got[0] if got else None)

    def _wait_for(self, command_id: int, timeout_s: float,
                  pick: Callable[[list[Reply]], Reply | None]) -> Reply:
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while True:
                found = pick(self._replies.get(command_id, []))
                if found is not None:
                    return found
                if self._lost:
                    return Reply(command_id, ReplyKind.FAILED,
                                 f"controller lost: {self._lost_reason}")
                left = deadline - time.monotonic()
                if left <= 0:
                    return Reply(command_id, ReplyKind.FAILED,
                                 f"no answer within {timeout_s:g} s")
                self._tick()
                self._cond.wait(min(left, _WAIT_SLICE_S))

    def call(self, cmd: c.Command, timeout_s: float = 60.0) -> Reply:
        return self.wait(self.send(cmd), timeout_s)

    def status(self) -> Status:
        """The latest snapshot (immutable). ``controller_lost`` is set when lost;
        ``controller_not_responding`` when the snapshot has not changed for
        ``not_responding_s`` (real time only)."""
        self._tick()
        if self.transport == "thread":
            st = self._port.latest if self._started or self.worker else self._last_status
        else:
            st = self._last_status
            if self._started and not self._lost:
                with contextlib.suppress(Exception):
                    with self._reader_lock:
                        got = self._reader.read_obj()
                    if got is not None:
                        st = got
        now = time.monotonic()
        if st.seq != self._last_status.seq:
            self._last_seq_change = now
        self._last_status = st
        if self._lost:
            return replace(st, controller_lost=True,
                           error=f"controller lost: {self._lost_reason}")
        if not self.config.sim_time and self._started:
            stalled = now - self._last_seq_change > self.config.not_responding_s
            if stalled != self._not_responding:
                self._not_responding = stalled
                self._dispatch(Event(st.t_s, Severity.ERROR if stalled else Severity.INFO,
                                     EventCode.NOT_RESPONDING if stalled
                                     else EventCode.RESPONDING,
                                     "controller not responding: no new status for "
                                     f"{now - self._last_seq_change:.2f} s" if stalled
                                     else "controller responding again"))
            if stalled:
                return replace(st, controller_not_responding=True)
        return st

    def samples_since(self, seq: int) -> tuple[Any, int, int]:
        """Every cycle's sample from ``seq`` on: (numpy structured array of
        ``samples.SAMPLE_DTYPE``, the ``seq`` to ask for next, how many were lost).

        Start with ``seq=0`` (everything the ring still holds, the loss counted
        from the first cycle) or with ``cell.samples_head()`` (only what comes
        next). Safe to call from any thread."""
        self._tick()
        return self._samples.samples_since(seq)

    def samples_head(self) -> int:
        """The ``seq`` the next sample will carry."""
        return self._samples.head

    def events(self) -> list[Event]:
        """Drain the events received so far (alarm pane, log, CLI output)."""
        with self._cond:
            out = list(self._events)
            self._events.clear()
            return out

    def add_listener(self, fn: Callable[[Event | Reply], None]) -> None:
        """Called from the event thread for every reply and event (keep it short)."""
        self._listeners.append(fn)

    def remove_listener(self, fn: Callable[[Event | Reply], None]) -> None:
        with contextlib.suppress(ValueError):
            self._listeners.remove(fn)

    def wait_until(self, predicate: Callable[[Status], bool], timeout_s: float = 10.0,
                   poll_s: float = 0.002) -> Status | None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            st = self.status()
            if predicate(st):
                return st
            if self._lost:
                return None
            time.sleep(poll_s)
        return None

    def kill_motion_process(self) -> None:
        """Tests: kill the motion process as a crash would."""
        if self._proc is not None:
            self._proc.kill()


def status_as_dict(status: Status) -> dict[str, Any]:
    """A JSON-friendly view of a status snapshot."""
    d = asdict(status)
    for k, v in list(d.items()):
        if hasattr(v, "value"):
            d[k] = v.value
    d["axis_states"] = [a.value for a in status.axis_states]
    return d
