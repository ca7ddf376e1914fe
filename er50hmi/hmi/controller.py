"""The one funnel between the motion core and Qt.

Owns the :class:`~er50hmi.motion.cell.Cell` as the GUI sees it. One QTimer in
the GUI thread (60 Hz) reads the status snapshot and the new samples, drains
replies, events and finished background jobs from one thread-safe queue, sends
the heartbeat and renews the hold-to-run lease while a hold-to-run control is
physically held, and emits typed signals only for what changed. Widgets connect
to these signals; none polls the cell. Nothing here blocks the GUI thread: the
cell starts in a pool thread (the window shows "connecting" meanwhile), and
:meth:`run_in_background` runs slow work (compiles, calibrations) off it and
answers on the GUI thread.

Press/release of hold-to-run controls, the emergency stop and Stop go to the
cell at once from the widget's event (the cell sends them on the direct stop
channel), never on the next tick. The heartbeat is the GUI thread's: when the
GUI thread stalls, the lease lapses and the heartbeat stops, so the robot
stops — a frozen window never keeps a robot moving.
"""

from __future__ import annotations

import queue
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable
from enum import StrEnum
from typing import Any

import numpy as np
from PySide6.QtCore import QObject, QRunnable, Qt, QThreadPool, QTimer, Signal

from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell, ControllerLost
from er50hmi.motion.guards import Verdict
from er50hmi.motion.status import (
    Event,
    EventCode,
    GroupState,
    Reply,
    ReplyKind,
    Severity,
    Status,
)

REFRESH_HZ = 60.0
TICK_HISTORY = 600


class Connection(StrEnum):
    CONNECTING = "connecting"        # the motion process is starting
    CONNECTED = "connected"
    NOT_RESPONDING = "not_responding"  # no new status for a while (the process may be busy)
    LOST = "lost"                    # the motion process is gone
    FAILED = "failed"                # it never came up (the reason is in the banner)
    CLOSED = "closed"                # shut down by the HMI


class _Job(QRunnable):
    def __init__(self, fn: Callable[[], Any], done: Callable[[Any, BaseException | None], None]
                 ) -> None:
        super().__init__()
        self.setAutoDelete(True)
        self._fn = fn
        self._done = done

    def run(self) -> None:
        try:
            result = self._fn()
        except BaseException as exc:
            self._done(None, exc)
        else:
            self._done(result, None)


class CellController(QObject):
    """The GUI's only handle on the robot cell (lives in the GUI thread)."""

    status_changed = Signal(object)      # Status (a new snapshot)
    samples_arrived = Signal(object)     # numpy structured array of SAMPLE_DTYPE records
    event_arrived = Signal(object)       # Event
    reply_arrived = Signal(object)       # Reply
    connection_changed = Signal(str)     # Connection value
    hold_changed = Signal(bool)          # a hold-to-run control is pressed / released

    def __init__(self, cell_factory: Callable[[], Cell], *, bus: str = "sim",
                 rate_hz: float = REFRESH_HZ, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._factory = cell_factory
        self.bus = bus
        self._cell: Cell | None = None
        self._inbox: queue.SimpleQueue[tuple[Any, ...]] = queue.SimpleQueue()
        self._status = Status(controller_not_responding=True)
        self._connection = Connection.CONNECTING
        self.failure = ""                 # why the controller failed / was lost
        self._sample_seq = 0
        self.samples_lost = 0
        self._hold_source: object | None = None
        self._gui_thread = threading.get_ident()
        self.tick_times: deque[float] = deque(maxlen=TICK_HISTORY)
        self.events: list[Event] = []     # everything since the HMI started (events + refusals)
        self._timer = QTimer(self)
        self._timer.setTimerType(Qt.TimerType.PreciseTimer)
        # Rounded down: the rate is at least rate_hz (16 ms for 60 Hz, not 17).
        self._timer.setInterval(max(1, int(1000.0 / rate_hz)))
        self._timer.timeout.connect(self._tick)
        self._pool = QThreadPool(self)
        self._pool.setMaxThreadCount(4)
        self._timer.start()

    # ---- life cycle ------------------------------------------------------------------
    def connect_cell(self) -> None:
        """Start the motion process in a pool thread; the tick picks up the result."""
        if self._cell is not None:
            return
        self._set_connection(Connection.CONNECTING)
        self.status_changed.emit(self._status)
        self.failure = ""

        def start() -> Cell:
            return self._factory().start()

        def done(cell: Any, exc: BaseException | None) -> None:
            self._inbox.put(("started", cell, exc))

        self._pool.start(_Job(start, done))

    def _on_started(self, cell: Cell | None, exc: BaseException | None) -> None:
        if exc is not None or cell is None:
            self.failure = str(exc) if isinstance(exc, ControllerLost) else (
                f"the motion controller did not start: {exc}")
            self._event(Severity.ERROR, EventCode.STARTUP_FAILED, self.failure)
            self._set_connection(Connection.FAILED)
            return
        if self._connection is Connection.CLOSED:   # closed while it was starting
            cell.close()
            return
        self._cell = cell
        cell.claim_heartbeat()   # the GUI thread's calls are the heartbeat from now on
        cell.add_listener(lambda item: self._inbox.put(("cell", item)))
        for ev in cell.events():
            self._accept_event(ev)
        self._sample_seq = 0
        self._set_connection(Connection.CONNECTED)
        self._poll_cell()

    def reconnect(self) -> None:
        """After a lost or failed controller: end what is left of it and start anew."""
        if self._connection not in (Connection.LOST, Connection.FAILED):
            return
        old, self._cell = self._cell, None
        self._hold_source = None
        self._status = Status(controller_not_responding=True)
        self._set_connection(Connection.CONNECTING)
        if old is not None:
            def close_then_start() -> None:
                old.close(2.0)
            self.run_in_background(close_then_start, lambda _: self.connect_cell(),
                                   lambda _: self.connect_cell())
        else:
            self.connect_cell()

    def shutdown(self, timeout_s: float = 10.0) -> None:
        """Stop motion, switch the drives off and end the motion process (blocks: the
        window is closing)."""
        self._timer.stop()
        self._connection = Connection.CLOSED
        cell, self._cell = self._cell, None
        self._hold_source = None
        if cell is None:
            self._pool.waitForDone(int(timeout_s * 1000))
            # A cell that finished starting meanwhile is closed by _on_started's rule.
            while True:
                try:
                    item = self._inbox.get_nowait()
                except queue.Empty:
                    break
                if item[0] == "started" and item[1] is not None:
                    item[1].close()
            return
        try:
            if cell.holding:
                cell.hold_to_run(False)
            st = cell.status()
            if (st.moving or st.queued) and not st.estop_latched:
                cell.send(c.Stop())
                # Power off is refused while braking: wait for the stop on the path.
                cell.wait_until(lambda s: not s.active_command and s.group_state not in (
                    GroupState.MOVING, GroupState.HOMING), timeout_s=timeout_s / 2)
            if cell.status().powered:
                cell.send(c.Power(on=False))
                cell.wait_until(lambda s: not s.powered, timeout_s=3.0)
        except Exception:
            pass
        cell.close(timeout_s)
        self._pool.waitForDone(int(timeout_s * 1000))

    # ---- what the widgets read ------------------------------------------------------------
    @property
    def cell(self) -> Cell | None:
        """The started cell (None while connecting or after a failure)."""
        return self._cell

    @property
    def status(self) -> Status:
        return self._status

    @property
    def connection(self) -> Connection:
        return self._connection

    @property
    def connected(self) -> bool:
        return self._connection is Connection.CONNECTED

    def verdict(self, guard: Callable[..., Verdict], *args: Any) -> Verdict:
        """A guard of :mod:`er50hmi.motion.guards` on the latest status, refused while the
        controller cannot be reached."""
        match self._connection:
            case Connection.CONNECTING:
                return Verdict(False, "connecting to the motion controller")
            case Connection.FAILED | Connection.CLOSED:
                return Verdict(False, f"no motion controller: {self.failure or 'not started'}")
            case Connection.LOST:
                return Verdict(False, "controller lost: the motion process is not running")
        return guard(self._status, *args)

    # ---- sending ----------------------------------------------------------------------
    def send(self, cmd: c.Command) -> int:
        """Queue a command at once (never waits); a refusal arrives as ``reply_arrived``."""
        cell = self._cell
        if cell is None:
            why = self.failure or "the motion controller is not connected yet"
            self._inbox.put(("cell", Reply(cmd.id, ReplyKind.REJECTED, why, cmd.type_name)))
            return cmd.id
        return cell.send(cmd)

    def estop(self) -> int:
        """The emergency stop: sent first, whatever the state (lost included)."""
        cmd = c.EmergencyStop()
        cell = self._cell
        if cell is not None:
            cell.send(cmd)
        else:
            self._event(Severity.ERROR, EventCode.ESTOP,
                        "emergency stop pressed with no motion controller connected")
        self.release_hold()
        return cmd.id

    def stop(self) -> int:
        """MC_Stop (controlled stop on the path), sent on the stop channel."""
        self.release_hold()
        return self.send(c.Stop())

    # ---- hold-to-run -------------------------------------------------------------------------
    @property
    def holding(self) -> bool:
        return self._hold_source is not None

    def press_hold(self, source: object) -> None:
        """A hold-to-run control was pressed: the lease lives while it stays pressed and
        the GUI thread keeps ticking."""
        self._hold_source = source
        if self._cell is not None:
            self._cell.hold_to_run(True)
        self.hold_changed.emit(True)

    def release_hold(self, source: object | None = None) -> None:
        """Released (``source`` None: whatever is held): a jog stops, a MANUAL motion
        pauses on its path, at once through the stop channel."""
        if self._hold_source is None or (source is not None and source is not self._hold_source):
            return
        self._hold_source = None
        if self._cell is not None:
            self._cell.hold_to_run(False)
        self.hold_changed.emit(False)

    def jog_press(self, cmd: c.Command, source: object) -> int:
        """Press of a jog control: the lease first, then the jog."""
        self.press_hold(source)
        return self.send(cmd)

    def motion_press(self, cmd: c.Command, source: object) -> int:
        """Press of a control that starts a motion (Home, Move to point): in MANUAL it is
        hold-to-run (and a press after a release resumes the same motion on its path);
        in AUTOMATIC it is a click."""
        st = self._status
        if st.mode is c.OperatingMode.MANUAL:
            self.press_hold(source)
            if st.paused and st.active_command == cmd.type_name:
                return self.send(c.Resume())
        return self.send(cmd)

    def motion_release(self, source: object) -> None:
        """End of that press: in MANUAL the motion pauses on its path."""
        self.release_hold(source)

    # ---- background work ------------------------------------------------------------------
    def run_in_background(self, fn: Callable[[], Any],
                          on_done: Callable[[Any], None],
                          on_error: Callable[[BaseException], None] | None = None) -> None:
        """Run ``fn`` in a pool thread; ``on_done(result)`` / ``on_error(exc)`` run later in
        the GUI thread."""
        def done(result: Any, exc: BaseException | None) -> None:
            self._inbox.put(("job", on_done, on_error, result, exc))

        self._pool.start(_Job(fn, done))

    def post(self, fn: Callable[[], None]) -> None:
        """Call ``fn`` in the GUI thread at the next tick (thread-safe: for the executor's
        callbacks and other foreign threads)."""
        self._inbox.put(("call", fn))

    # ---- the tick ------------------------------------------------------------------------
    def _tick(self) -> None:
        self.tick_times.append(time.monotonic())
        self._drain()
        if self._cell is not None:
            self._poll_cell()

    def _drain(self) -> None:
        for _ in range(10_000):
            try:
                item = self._inbox.get_nowait()
            except queue.Empty:
                return
            try:
                self._handle(item)
            except Exception:
                self._event(Severity.ERROR, EventCode.INTERNAL_ERROR,
                            "HMI callback failed: " + traceback.format_exc(limit=4))

    def _handle(self, item: tuple[Any, ...]) -> None:
        kind = item[0]
        if kind == "cell":
            payload = item[1]
            if isinstance(payload, Reply):
                if payload.kind in (ReplyKind.REJECTED, ReplyKind.FAILED):
                    self._accept_event(Event(time.time(), Severity.WARNING, EventCode.MOTION,
                                             f"{payload.command or 'command'} "
                                             f"{payload.kind.value}: {payload.reason}"))
                self.reply_arrived.emit(payload)
            else:
                self._accept_event(payload)
        elif kind == "started":
            self._on_started(item[1], item[2])
        elif kind == "job":
            _, on_done, on_error, result, exc = item
            if exc is None:
                on_done(result)
            elif on_error is not None:
                on_error(exc)
            else:
                raise exc
        elif kind == "call":
            item[1]()

    def _accept_event(self, ev: Event) -> None:
        self.events.append(ev)
        if len(self.events) > 20_000:
            del self.events[:5_000]
        self.event_arrived.emit(ev)

    def _event(self, severity: Severity, code: EventCode, message: str) -> None:
        self._accept_event(Event(time.time(), severity, code, message))

    def _poll_cell(self) -> None:
        cell = self._cell
        assert cell is not None
        if threading.get_ident() != self._gui_thread:
            return
        cell.heartbeat()
        if self._hold_source is not None and cell.holding:
            cell.renew_lease()
        st = cell.status()
        old = self._status
        if (st.seq != old.seq or st.controller_lost != old.controller_lost
                or st.controller_not_responding != old.controller_not_responding):
            self._status = st
            self.status_changed.emit(st)
        if st.controller_lost:
            if self._connection is not Connection.LOST:
                self.failure = "the motion process ended"
                self._hold_source = None
                self._set_connection(Connection.LOST)
            return
        self._set_connection(Connection.NOT_RESPONDING if st.controller_not_responding
                             else Connection.CONNECTED)
        head = cell.samples_head()
        if head != self._sample_seq:
            records, self._sample_seq, lost = cell.samples_since(self._sample_seq)
            self.samples_lost += lost
            if len(records):
                self.samples_arrived.emit(np.asarray(records))

    def _set_connection(self, conn: Connection) -> None:
        if conn is not self._connection:
            self._connection = conn
            self.connection_changed.emit(conn.value)

