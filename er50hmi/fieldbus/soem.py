"""The EtherCAT master: a :class:`~er50hmi.fieldbus.bus.DriveBus` over pysoem (SOEM).

Owns the real bus to the ER50 cell as ``cell.toml`` describes it
(:class:`er50hmi.cellconfig.CellConfig`): the checks before the interface is
opened (privileges, the interface exists), the scan and the identity check
against the configured slaves, the CSP PDO assignment written by SDO in
PRE-OP, the I/O map, distributed clocks with SYNC0 at the cycle period,
SAFE-OP -> OP, and the cyclic exchange. All bring-up runs in :meth:`open`
(or :meth:`reinit`), before the cycle; :meth:`exchange` only packs the
outputs into preallocated buffers, sends, receives, checks the working
counter and unpacks.

Counts: the worker speaks the robot file's counts (``Robot.counts_per_deg``);
a drive's raw position is ``offset + direction * axis_deg * counts_per_deg``
of ``cell.toml``. When both scalings agree (the default) the conversion is
integer arithmetic; either way the drive's 32-bit position wraps as a drive's
does.

Lost frames follow the one rule of :class:`~er50hmi.fieldbus.bus.LostFrameWatch`:
isolated misses keep the last good inputs, a loss longer than the window sets
``link_ok`` False naming the slave that stopped answering. A diagnostics
thread (read only when something is wrong: a miss, a drive error code) reads
the slaves' AL states and status codes and the drives' CoE emergencies and
turns them into text (:meth:`take_messages`). pysoem keeps the interpreter
lock in its calls, so these calls and the cycle's never run at once.

Nothing here imports Qt or the motion package.
"""

from __future__ import annotations

import collections
import contextlib
import os
import select
import socket
import stat
import struct
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from er50hmi.cellconfig import INT32_MIN, CellConfig, SlaveSpec
from er50hmi.fieldbus.bus import DIGITAL_MASK, MODE_CSP, BusInputs, BusOutputs, LostFrameWatch
from er50hmi.fieldbus.cia402 import error_text

# Linux capabilities (linux/capability.h): raw sockets and promiscuous mode.
CAP_NET_ADMIN = 12
CAP_NET_RAW = 13
# CiA 402 objects of the CSP process data.
RXPDO, TXPDO = 0x1600, 0x1A00
SM2_ASSIGN, SM3_ASSIGN = 0x1C12, 0x1C13
RX_ENTRIES = ((0x6040, 16), (0x607A, 32), (0x6060, 8))
TX_ENTRIES = ((0x6041, 16), (0x6064, 32), (0x6061, 8), (0x603F, 16))
FOLLOWING_ERROR_ENTRY = (0x60F4, 32)
RX_FORMAT = struct.Struct("<Hib")      # controlword, target position, mode of operation
TX_FORMAT = struct.Struct("<HibH")     # statusword, position actual, mode display, error code
FE_FORMAT = struct.Struct("<i")        # following error actual value (after TX_FORMAT)
DIO_FORMAT = struct.Struct("<H")
# EtherCAT states (ethercattype.h).
STATE_NONE, STATE_INIT, STATE_PREOP, STATE_SAFEOP, STATE_OP = 0x00, 0x01, 0x02, 0x04, 0x08
STATE_ERROR = 0x10
STATE_NAMES = {STATE_NONE: "no answer", STATE_INIT: "INIT", STATE_PREOP: "PRE-OP",
               0x03: "BOOT", STATE_SAFEOP: "SAFE-OP", STATE_OP: "OP"}
SAFEOP_TIMEOUT_S = 2.0
OP_TIMEOUT_S = 2.0
_STATE_POLL_US = 10_000   # each state_check holds the interpreter lock this long at most
# After the wait for the frame (select, which releases the interpreter lock), SOEM's own
# receive polls this long (µs) for it.
_RECV_POLL_US = 50


class BusStartError(RuntimeError):
    """The bus cannot be brought to cyclic operation; the message says why and what to do."""


class _MappingError(BusStartError):
    """Mapping or a state change failed after the scan matched: tried once more (a
    mailbox answer that came too late on a loaded machine is not a wrong cell)."""


# ---- checks before the interface is opened -------------------------------------------------
def effective_capabilities(status_text: str | None = None) -> int:
    """CapEff of this process (from /proc/self/status, or ``status_text``); -1 when unknown."""
    if status_text is None:
        try:
            status_text = Path("/proc/self/status").read_text()
        except OSError:
            return -1
    for line in status_text.splitlines():
        if line.startswith("CapEff:"):
            with contextlib.suppress(ValueError):
                return int(line.split(":", 1)[1].strip(), 16)
    return -1


def privilege_problem(euid: int | None = None, cap_eff: int | None = None) -> str:
    """'' when raw EtherCAT frames may be sent, else what to do."""
    euid = os.geteuid() if euid is None and hasattr(os, "geteuid") else (euid or 0)
    if euid == 0:
        return ""
    caps = effective_capabilities() if cap_eff is None else cap_eff
    missing = [name for bit, name in ((CAP_NET_RAW, "CAP_NET_RAW"),
                                      (CAP_NET_ADMIN, "CAP_NET_ADMIN"))
               if caps < 0 or not caps >> bit & 1]
    if not missing:
        return ""
    return ("EtherCAT needs raw sockets and promiscuous mode: run as root, or give the "
            f"interpreter {' and '.join(missing)} (missing now), e.g. 'sudo setcap "
            "cap_net_raw,cap_net_admin+eip $(readlink -f .venv/bin/python)' (see "
            "docs/fieldbus.md, Commissioning)")


def interface_problem(ifname: str, sys_class_net: str = "/sys/class/net") -> str:
    """'' when the network interface exists, else what to do."""
    if not ifname:
        return ("no network interface for the EtherCAT bus: give --ifname IF or set ifname "
                "in cell.toml ('ip link' lists the interfaces)")
    if "/" in ifname or ifname in (".", ".."):
        return f"{ifname!r} is not a network interface name ('ip link' lists them)"
    base = Path(sys_class_net)
    if not (base / ifname).exists():
        try:
            known = sorted(p.name for p in base.iterdir() if p.name != "lo")
        except OSError:
            known = []
        listed = f" (this machine has: {', '.join(known)})" if known else ""
        return (f"network interface {ifname!r} does not exist{listed}; 'ip link' lists the "
                "interfaces, give the one the EtherCAT segment is plugged into")
    try:
        state = (base / ifname / "operstate").read_text().strip()
    except OSError:
        state = ""
    if state == "down":
        return (f"network interface {ifname!r} is down: 'sudo ip link set {ifname} up' (and "
                "check the cable to the first slave)")
    return ""


# ---- identities -----------------------------------------------------------------------------
@dataclass(frozen=True)
class FoundSlave:
    """What the scan found at one position."""

    position: int
    name: str
    vendor_id: int
    product_code: int
    revision: int


def identity_problems(found: Sequence[FoundSlave], cfg: CellConfig, ifname: str) -> list[str]:
    """Which slave differs from the configuration and how ([] when all match)."""
    problems: list[str] = []
    want = cfg.slaves
    if len(found) != len(want):
        seen = "; ".join(f"{f.position}: {_ident(f)}" for f in found)
        problems.append(f"{len(found)} slaves answered on {ifname}, {len(want)} are configured "
                        f"in {cfg.source or 'the default cell configuration'} (found: {seen})")
    for f, w in zip(found, want, strict=False):
        diffs = []
        for label, got, exp in (("vendor id", f.vendor_id, w.vendor_id),
                                ("product code", f.product_code, w.product_code)):
            if got != exp:
                diffs.append(f"{label} 0x{got:08X} found, 0x{exp:08X} configured")
        if w.revision is not None and f.revision != w.revision:
            diffs.append(f"revision 0x{f.revision:08X} found, 0x{w.revision:08X} configured")
        if diffs:
            problems.append(f"{cfg.slave_label(f.position)}: {', '.join(diffs)} "
                            f"(the device reports itself as {f.name or 'unnamed'!r}; fix "
                            f"slaves[{f.position}] in cell.toml or the cabling)")
    for w_pos in range(len(found) + 1, len(want) + 1):
        problems.append(f"{cfg.slave_label(w_pos)} ({_spec_ident(want[w_pos - 1])}) did not "
                        f"answer: check its power and the cable before it")
    return problems


def _ident(f: FoundSlave) -> str:
    return (f"{f.name or 'unnamed'} vendor 0x{f.vendor_id:08X} product "
            f"0x{f.product_code:08X} rev 0x{f.revision:08X}")


def _spec_ident(s: SlaveSpec) -> str:
    return f"vendor 0x{s.vendor_id:08X} product 0x{s.product_code:08X}"


def scan_segment(ifname: str) -> list[FoundSlave]:
    """The slaves that answer on ``ifname`` (position, name, identity), nothing configured
    and nothing brought to OP: for commissioning. Raises :class:`BusStartError`."""
    why = privilege_problem() or interface_problem(ifname)
    if why:
        raise BusStartError(why)
    import pysoem

    master = pysoem.Master()
    try:
        master.open(ifname)
    except ConnectionError as exc:
        raise BusStartError(f"cannot open {ifname!r} for EtherCAT: {exc}") from None
    try:
        n = master.config_init()
        if n <= 0:
            raise BusStartError(f"no EtherCAT slave answered on {ifname}: check the cable to "
                                "the first slave and that the slaves are powered")
        return [FoundSlave(i, str(s.name), int(s.man), int(s.id), int(s.rev))
                for i, s in enumerate(master.slaves, 1)]
    finally:
        with contextlib.suppress(Exception):
            master.close()


def al_status_text(code: int) -> str:
    """An AL status code as text (pysoem's table, else the number)."""
    try:
        import pysoem

        text = str(pysoem.al_status_code_to_string(code))
    except Exception:
        text = ""
    return f"AL status 0x{code:04X}" + (f" ({text})" if text else "")


def state_text(state: int) -> str:
    base = STATE_NAMES.get(state & 0x0F, f"state 0x{state & 0x0F:02X}")
    return base + (" + ERROR" if state & STATE_ERROR else "")


def emergency_text(label: str, error_code: int, error_reg: int) -> str:
    return (f"{label}: CoE emergency 0x{error_code:04X} ({error_text(error_code)}), error "
            f"register 0x{error_reg:02X}")


def _wrap32(v: int) -> int:
    return ((v - INT32_MIN) & 0xFFFFFFFF) + INT32_MIN


# ---- the bus ----------------------------------------------------------------------------------
class SoemBus:
    """Six CiA 402 CSP drives and the I/O slave on a real (or virtual) EtherCAT segment.

    ``robot_counts_per_deg``: the robot file's scaling the worker uses.
    ``master_factory``: builds the pysoem master (tests pass a fake).
    """

    name = "EtherCAT (pysoem)"
    n_axes = 6

    def __init__(self, cfg: CellConfig, robot_counts_per_deg: Sequence[float], *,
                 ifname: str | None = None,
                 master_factory: Callable[[], Any] | None = None) -> None:
        if len(cfg.axes) != self.n_axes:
            raise ValueError(f"the cell configuration has {len(cfg.axes)} axes, "
                             f"{self.n_axes} are needed")
        self.cfg = cfg
        self.ifname = ifname or cfg.ifname
        self._factory = master_factory
        self._inputs = BusInputs()
        self._watch = LostFrameWatch(cfg.lost_frame_window_s)
        self._open = False
        self._master: Any = None
        self._drives: list[Any] = []          # pysoem slave per axis (joint order)
        self._io_slave: Any = None
        self._fe_mapped = [False] * self.n_axes
        self.following_error = [0] * self.n_axes   # counts, drive side (0x60F4)
        self._out_buf = [bytearray(RX_FORMAT.size) for _ in range(self.n_axes)]
        self._io_buf = bytearray(DIO_FORMAT.size)
        self._expected_wkc = 0
        # The answer may take 60 % of the cycle (a real segment answers in ~0.1 ms; the
        # virtual cell, a Python process, in 0.3..1 ms on a loaded machine).
        self._recv_timeout_us = max(200, int(cfg.cycle_s * 0.6e6))
        self._recv_timeout_s = self._recv_timeout_us / 1e6
        # SOEM's raw socket, waited on with select (see _fast_receive); None: SOEM's own
        # blocking receive.
        self._sock_fd: int | None = None
        self._rlist: list[int] = []
        self._sock: socket.socket | None = None   # a duplicate of it, to drop late frames
        self._drain_buf = bytearray(2048)
        # The cycle's frame and a diagnosis never use the socket at once.
        self._io_lock = threading.Lock()
        self._last_exchange = 0.0
        # Per axis: (exact, sign, offset, ratio) of raw = offset + sign * worker * ratio.
        self._scale: list[tuple[bool, int, int, float]] = []
        for i, a in enumerate(cfg.axes):
            ratio = a.counts_per_deg / float(robot_counts_per_deg[i])
            exact = abs(ratio - 1.0) < 1e-12
            self._scale.append((exact, a.direction, a.offset_counts, ratio))
        self._messages: collections.deque[str] = collections.deque(maxlen=200)
        self._culprit = ""
        self._diag_wake = threading.Event()
        self._diag_stop = threading.Event()
        self._diag: threading.Thread | None = None
        self._reinit: threading.Thread | None = None
        self._reinit_error = ""
        self._last_errors = [0] * self.n_axes
        self._raw_actual = [0] * self.n_axes   # the drives' raw counts, last good frame
        self._slave_seen: dict[int, tuple[int, int]] = {}   # position: (AL state, code)
        self.frames = 0
        self.misses = 0

    # ---- DriveBus ----------------------------------------------------------------------
    def open(self) -> BusInputs:
        """Bring the segment to OP (idempotent). Raises :class:`BusStartError` saying why."""
        if self._open:
            return self._inputs
        self._bring_up()
        self._open = True
        self._start_diagnostics()
        return self._inputs

    def exchange(self, outputs: BusOutputs, dt_s: float) -> BusInputs:
        if not self._open:
            raise RuntimeError("SoemBus.exchange() called while the bus is not open")
        if not dt_s > 0.0:
            raise ValueError(f"dt_s must be > 0, got {dt_s!r}")
        inputs = self._inputs
        master = self._master
        if master is None:   # re-initialising (or it failed): nothing goes out
            self._watch.lost(inputs, dt_s, self._who)
            if not inputs.link_ok:
                inputs.link_error = self._reinit_error or "re-initialising the EtherCAT bus"
            return inputs
        cw = outputs.controlword
        mode = outputs.mode_of_operation
        target = outputs.target_position
        drives = self._drives
        for i in range(self.n_axes):
            exact, sign, offset, ratio = self._scale[i]
            t = target[i]
            raw = offset + (sign * t if exact else round(sign * t * ratio))
            buf = self._out_buf[i]
            RX_FORMAT.pack_into(buf, 0, cw[i] & 0xFFFF, _wrap32(raw), mode[i])
            drives[i].output = bytes(buf)
        if self._io_slave is not None:
            DIO_FORMAT.pack_into(self._io_buf, 0, outputs.digital_out & DIGITAL_MASK)
            self._io_slave.output = bytes(self._io_buf)
        with self._io_lock:
            if self._master is not master:   # a re-initialisation took it meanwhile
                self._watch.lost(inputs, dt_s, self._who)
                return inputs
            wkc = self._send_receive(master, self._rlist)
        self.frames += 1
        now = time.monotonic()
        # The window is wall time: a cycle held up (a stalled thread) counts as it lasted.
        elapsed = max(dt_s, now - self._last_exchange) if self._last_exchange else dt_s
        self._last_exchange = now
        if wkc >= self._expected_wkc:
            self._unpack(inputs)
            self._watch.good(inputs)
            self._culprit = ""
        else:
            self.misses += 1
            self._watch.lost(inputs, elapsed, self._who)
            if self._watch.missed_s * 2 >= self._watch.window_s:
                self._diag_wake.set()   # half the window gone: find out who
        return inputs

    def _send_receive(self, master: Any, rlist: list[int]) -> int:
        """One frame out and its working counter back (-1: none within the timeout)."""
        if rlist:
            # A frame that came back too late for its cycle would wake the wait below
            # before this cycle's answer: drop it first.
            while select.select(rlist, (), (), 0.0)[0]:
                try:
                    self._sock.recv_into(self._drain_buf)   # type: ignore[union-attr]
                except OSError:
                    break
        master.send_processdata()
        if rlist:
            # Wait for the answer without the interpreter lock and to the microsecond
            # (SOEM's receive sleeps in recv() with a 1 µs SO_RCVTIMEO, which the kernel
            # rounds up to several ms per lost frame); then SOEM takes it at once. A
            # late answer is a miss, never a wait longer than the timeout.
            select.select(rlist, (), (), self._recv_timeout_s)
            return int(master.receive_processdata(_RECV_POLL_US))
        return int(master.receive_processdata(self._recv_timeout_us))

    def close(self) -> None:
        """Stop the diagnostics, leave OP (INIT) and close the interface."""
        self._open = False
        if self._reinit is not None:   # first: it starts the diagnostics when it is done
            self._reinit.join(30)
            self._reinit = None
        self._stop_diagnostics()
        self._shutdown_master()

    # ---- reset after a lost bus ---------------------------------------------------------------
    def reinit(self) -> None:
        """Bring the segment up again (scan, mapping, OP) with the drives disabled; raises
        :class:`BusStartError`. The outputs sent first are controlword 0 and target =
        actual, so nothing moves."""
        self._stop_diagnostics()
        self._shutdown_master()
        try:
            self._bring_up()
        finally:
            if self._open:
                self._start_diagnostics()

    def start_reinit(self) -> bool:
        """:meth:`reinit` in a thread (Reset after a lost bus); :meth:`exchange` reports the
        link lost until it is done. False when one is already running."""
        if self._reinit is not None and self._reinit.is_alive():
            return False
        self._reinit_error = ""

        def run() -> None:
            _normal_priority()
            try:
                self.reinit()
            except Exception as exc:   # the reason stays on the link until the next Reset
                self._reinit_error = f"re-initialising the EtherCAT bus failed: {exc}"
                self._messages.append(self._reinit_error)

        self._reinit = threading.Thread(target=run, name="er50-soem-reinit", daemon=True)
        self._reinit.start()
        return True

    @property
    def reinitialising(self) -> bool:
        return self._reinit is not None and self._reinit.is_alive()

    def take_messages(self) -> list[str]:
        """AL status codes, CoE emergencies and drive error codes seen since the last call,
        as text (for the event list)."""
        out = []
        while self._messages:
            out.append(self._messages.popleft())
        return out

    # ---- bring-up --------------------------------------------------------------------------
    def _new_master(self) -> Any:
        if self._factory is not None:
            return self._factory()
        import pysoem

        return pysoem.Master()

    def _bring_up(self) -> None:
        try:
            self._bring_up_once()
        except _MappingError as first:
            try:
                self._bring_up_once()
            except _MappingError as again:
                raise BusStartError(str(again)) from first

    def _bring_up_once(self) -> None:
        ifname = self.ifname
        if self._factory is None:
            why = privilege_problem() or interface_problem(ifname)
            if why:
                raise BusStartError(why)
        master = self._new_master()
        before = _packet_sockets()
        try:
            master.open(ifname)
        except ConnectionError as exc:
            raise BusStartError(f"cannot open {ifname!r} for EtherCAT: {exc} (check 'ip link' "
                                "and the privileges, docs/fieldbus.md)") from None
        try:
            self._configure(master, ifname)
        except BaseException:
            with contextlib.suppress(Exception):
                master.close()
            raise
        self._release_socket()
        if self._factory is None:
            new = sorted(_packet_sockets() - before)
            if len(new) == 1:
                # Non-blocking from now on: SOEM's receive then polls instead of sleeping
                # in recv(); exchange() waits with select.
                os.set_blocking(new[0], False)
                self._sock_fd = new[0]
                self._sock = socket.socket(fileno=os.dup(new[0]))
                self._rlist = [new[0]]
        self._master = master

    def _release_socket(self) -> None:
        self._rlist = []
        self._sock_fd = None
        if self._sock is not None:
            self._sock.close()   # the duplicate only; SOEM closes its own
            self._sock = None

    def _configure(self, master: Any, ifname: str) -> None:
        cfg = self.cfg
        n = master.config_init()
        if n <= 0:
            raise BusStartError(f"no EtherCAT slave answered on {ifname}: check the cable to "
                                "the first slave and that the slaves are powered (config_init "
                                f"returned {n})")
        slaves = list(master.slaves)
        found = [FoundSlave(i, str(s.name), int(s.man), int(s.id), int(s.rev))
                 for i, s in enumerate(slaves, 1)]
        problems = identity_problems(found, cfg, ifname)
        if problems:
            raise BusStartError("the EtherCAT segment is not the configured cell: "
                                + "; ".join(problems))
        setup_errors: list[str] = []
        self._fe_mapped = [False] * self.n_axes
        axis_of = {a.slave: j for j, a in enumerate(cfg.axes)}
        for pos, (slave, spec) in enumerate(zip(slaves, cfg.slaves, strict=True), 1):
            slave.add_emergency_callback(self._emergency_handler(cfg.slave_label(pos)))
            if spec.kind == "drive" and pos in axis_of:
                slave.config_func = self._pdo_setup(master, pos, axis_of[pos], spec,
                                                    setup_errors)
        try:
            master.config_map()
        except Exception as exc:
            raise _MappingError(f"mapping the process data failed: {_exc_text(exc)}") from None
        if setup_errors:
            raise _MappingError("the CSP process data could not be assigned: "
                                + "; ".join(setup_errors))
        self._drives = [slaves[a.slave - 1] for a in cfg.axes]
        io_pos = cfg.io.slave
        self._io_slave = slaves[io_pos - 1] if io_pos is not None else None
        for i, d in enumerate(self._drives):
            need = TX_FORMAT.size + (FE_FORMAT.size if self._fe_mapped[i] else 0)
            got_in, got_out = len(d.input), len(d.output)
            if got_in < need or got_out < RX_FORMAT.size:
                raise _MappingError(
                    f"{cfg.slave_label(cfg.axes[i].slave)}: {got_out} output / {got_in} input "
                    f"bytes mapped, {RX_FORMAT.size} / {need} needed for CSP")
        if self._io_slave is not None and (len(self._io_slave.input) < 2
                                           or len(self._io_slave.output) < 2):
            raise BusStartError(f"{cfg.slave_label(io_pos or 0)}: the I/O slave maps "
                                f"{len(self._io_slave.output)} output / "
                                f"{len(self._io_slave.input)} input bytes, 2 / 2 needed "
                                "(16 DI, 16 DO)")
        if master.config_dc():
            period_ns = round(cfg.cycle_s * 1e9)
            for slave, spec in zip(slaves, cfg.slaves, strict=True):
                if spec.dc:
                    slave.dc_sync(True, period_ns)
        self._reach(master, STATE_SAFEOP, SAFEOP_TIMEOUT_S, slaves, "SAFE-OP")
        self._expected_wkc = int(master.expected_wkc)
        # Outputs before OP: disabled drives holding where they are.
        master.send_processdata()
        master.receive_processdata(self._recv_timeout_us * 4)
        self._unpack(self._inputs)
        self._hold_outputs()
        master.state = STATE_OP
        master.write_state()
        self._reach(master, STATE_OP, OP_TIMEOUT_S, slaves, "OP", exchange=True)
        self._slave_seen = {}
        self._unpack(self._inputs)
        self._watch.good(self._inputs)
        self._last_errors = list(self._inputs.error_code)

    def _hold_outputs(self) -> None:
        """Controlword 0 (disable voltage), mode CSP, target = actual, outputs off."""
        for i, d in enumerate(self._drives):
            raw = self._raw_actual[i]
            RX_FORMAT.pack_into(self._out_buf[i], 0, 0, _wrap32(raw), MODE_CSP)
            d.output = bytes(self._out_buf[i])
        if self._io_slave is not None:
            DIO_FORMAT.pack_into(self._io_buf, 0, 0)
            self._io_slave.output = bytes(self._io_buf)

    def _reach(self, master: Any, state: int, timeout_s: float, slaves: list[Any],
               name: str, exchange: bool = False) -> None:
        deadline = time.monotonic() + timeout_s
        while True:
            if exchange:
                master.send_processdata()
                master.receive_processdata(self._recv_timeout_us * 4)
            if master.state_check(state, _STATE_POLL_US) == state:
                return
            if time.monotonic() > deadline:
                break
            time.sleep(0.001)   # lets the other threads run between the lock-holding calls
        master.read_state()
        stuck = []
        for pos, s in enumerate(slaves, 1):
            if s.state != state:
                code = int(s.al_status)
                stuck.append(f"{self.cfg.slave_label(pos)} is in {state_text(int(s.state))}"
                             + (f", {al_status_text(code)}" if code else ""))
        raise _MappingError(f"the segment did not reach {name} within {timeout_s:g} s: "
                            + ("; ".join(stuck) or "no slave says why"))

    def _pdo_setup(self, master: Any, pos: int, axis: int, spec: SlaveSpec,
                   errors: list[str]) -> Callable[[int], None]:
        """The PRE-OP -> SAFE-OP hook of one drive: the CSP PDO assignment by SDO."""
        label = self.cfg.slave_label(pos)

        def setup(_index: int) -> None:
            slave = master.slaves[pos - 1]
            step = "0x1C12"
            try:
                w = slave.sdo_write
                for assign, pdo, entries in ((SM2_ASSIGN, RXPDO, RX_ENTRIES),
                                             (SM3_ASSIGN, TXPDO, TX_ENTRIES)):
                    step = f"0x{assign:04X}:00"
                    w(assign, 0, struct.pack("<B", 0))
                    step = f"0x{pdo:04X}"
                    _write_mapping(w, pdo, entries)
                    if pdo == TXPDO and spec.following_error_pdo:
                        try:
                            _write_mapping(w, pdo, (*entries, FOLLOWING_ERROR_ENTRY))
                            self._fe_mapped[axis] = True
                        except Exception as exc:   # the drive does not map it: without
                            self._messages.append(
                                f"{label}: 0x60F4 following error not mapped "
                                f"({_exc_text(exc)}); the drive reports it only as a fault")
                            _write_mapping(w, pdo, entries)
                    step = f"0x{assign:04X}:01"
                    w(assign, 1, struct.pack("<H", pdo))
                    w(assign, 0, struct.pack("<B", 1))
                step = "0x6060 (mode of operation)"
                w(0x6060, 0, struct.pack("<b", MODE_CSP))
            except Exception as exc:   # config_map must not see it: the reason is ours to give
                errors.append(f"{label}: SDO write {step} failed: {_exc_text(exc)}")

        return setup

    def _emergency_handler(self, label: str) -> Callable[[Any], None]:
        def on_emergency(emcy: Any) -> None:
            self._messages.append(emergency_text(label, int(getattr(emcy, "error_code", 0)),
                                                 int(getattr(emcy, "error_reg", 0))))
        return on_emergency

    # ---- the cycle's data ----------------------------------------------------------------------
    def _unpack(self, inputs: BusInputs) -> None:
        sw = inputs.statusword
        pos = inputs.position_actual
        md = inputs.mode_display
        err = inputs.error_code
        raw_actual = self._raw_actual
        for i, d in enumerate(self._drives):
            data = d.input
            s, p, m, e = TX_FORMAT.unpack_from(data, 0)
            exact, sign, offset, ratio = self._scale[i]
            raw_actual[i] = p
            rel = _wrap32(p - offset)
            sw[i] = s
            pos[i] = sign * rel if exact else round(sign * rel / ratio)
            md[i] = m
            if e != err[i]:
                err[i] = e
                if e:
                    self._diag_wake.set()
            if self._fe_mapped[i]:
                self.following_error[i] = FE_FORMAT.unpack_from(data, TX_FORMAT.size)[0]
        if self._io_slave is not None:
            inputs.digital_in = DIO_FORMAT.unpack_from(self._io_slave.input, 0)[0]

    def _who(self) -> str:
        if self._culprit:
            return self._culprit
        if self._master is None:
            return "the EtherCAT bus (being re-initialised)"
        return f"the EtherCAT segment on {self.ifname}"

    # ---- diagnostics (outside the cycle) -------------------------------------------------------
    def _start_diagnostics(self) -> None:
        self._diag_stop.clear()
        self._diag = threading.Thread(target=self._diagnose_loop, name="er50-soem-diag",
                                      daemon=True)
        self._diag.start()

    def _stop_diagnostics(self) -> None:
        self._diag_stop.set()
        self._diag_wake.set()
        if self._diag is not None:
            self._diag.join(5)
            self._diag = None
        self._diag_wake.clear()

    def _diagnose_loop(self) -> None:
        _normal_priority()
        while not self._diag_stop.is_set():
            self._diag_wake.wait(1.0)
            if self._diag_stop.is_set():
                return
            # Woken (a miss, a new error code), or once a second while a drive is faulted:
            # its emergency may come after the first look.
            if not self._diag_wake.is_set() and not any(self._inputs.error_code):
                continue
            self._diag_wake.clear()
            with contextlib.suppress(Exception):
                self.diagnose()
            self._diag_stop.wait(0.05)   # at most 20 diagnoses a second

    def diagnose(self) -> str:
        """Read the slaves' states, AL status codes and the drives' emergencies; name the
        first slave that is not in OP (or '' when all are). Not for the cycle."""
        with self._io_lock:
            fd = self._sock_fd
            if fd is not None:
                # SOEM's blocking receive sleeps while it waits: a diagnosis of a dead
                # segment must not spin the CPU the virtual cell (or anything) needs.
                os.set_blocking(fd, True)
            try:
                return self._diagnose()
            finally:
                if fd is not None:
                    os.set_blocking(fd, False)

    def _diagnose(self) -> str:
        master = self._master
        if master is None:
            return ""
        cfg = self.cfg
        master.read_state()
        silent: list[int] = []
        first = ""
        seen = self._slave_seen
        for pos, s in enumerate(master.slaves, 1):
            state = int(s.state)
            code = int(s.al_status) if state & STATE_ERROR else 0
            was = seen.get(pos, (STATE_OP, 0))
            seen[pos] = (state, code)
            if state == STATE_OP:
                if was[0] != STATE_OP:
                    self._messages.append(f"{cfg.slave_label(pos)} is back in OP")
                continue
            label = cfg.slave_label(pos)
            if state == STATE_NONE:
                silent.append(pos)
            if (state, code) != was:   # each change once, not every diagnosis
                self._messages.append(
                    f"{label} does not answer" if state == STATE_NONE else
                    f"{label} left OP: {state_text(state)}"
                    + (f", {al_status_text(code)}" if code else ""))
            first = first or label
        if silent and silent == list(range(silent[0], len(master.slaves) + 1)) \
                and len(silent) > 1:
            # Everything from one slave on is silent: the break is before that slave.
            first = (f"{cfg.slave_label(silent[0])} and the {len(silent) - 1} slaves after it "
                     f"(the cable {'from the master' if silent[0] == 1 else 'before it'}?)")
        for i, d in enumerate(self._drives):
            e = self._inputs.error_code[i]
            if e and e != self._last_errors[i]:
                self._messages.append(f"{cfg.slave_label(cfg.axes[i].slave)}: error code "
                                      f"0x{e:04X} ({error_text(e)})")
            if e:
                with contextlib.suppress(Exception):
                    d.mbx_receive()   # a CoE emergency comes through the handler
            self._last_errors[i] = e
        if first:
            self._culprit = first
        return first

    def _shutdown_master(self) -> None:
        with self._io_lock:   # never while the cycle's frame is on its way
            master = self._master
            self._master = None
            self._release_socket()
        if master is None:
            return
        with contextlib.suppress(Exception):
            master.state = STATE_INIT
            master.write_state()
        with contextlib.suppress(Exception):
            master.close()


def _normal_priority() -> None:
    """The calling thread leaves real-time scheduling (it inherited the motion process's
    SCHED_FIFO): diagnosis and bring-up wait on the network and must never starve others."""
    with contextlib.suppress(AttributeError, OSError):
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))


def _packet_sockets() -> set[int]:
    """The file descriptors of this process's AF_PACKET sockets (SOEM's raw socket is the
    one that appears when the master opens the interface)."""
    out: set[int] = set()
    try:
        names = os.listdir("/proc/self/fd")
    except OSError:
        return out
    for name in names:
        try:
            fd = int(name)
            if not stat.S_ISSOCK(os.fstat(fd).st_mode):
                continue
            probe = socket.socket(fileno=os.dup(fd))
        except (OSError, ValueError):
            continue
        try:
            if probe.family == socket.AF_PACKET:
                out.add(fd)
        finally:
            probe.close()
    return out


def _write_mapping(write: Callable[..., Any], pdo: int,
                   entries: Sequence[tuple[int, int]]) -> None:
    """Subindex 0 cleared, the entries written, then their count."""
    write(pdo, 0, struct.pack("<B", 0))
    for sub, (index, bits) in enumerate(entries, 1):
        write(pdo, sub, struct.pack("<I", index << 16 | bits))
    write(pdo, 0, struct.pack("<B", len(entries)))


def _exc_text(exc: BaseException) -> str:
    """pysoem's exceptions carry their facts in attributes, not in str()."""
    parts = []
    for attr in ("slave_pos", "index", "subindex", "abort_code", "error_code", "desc",
                 "message", "wkc"):
        v = getattr(exc, attr, None)
        if v is not None:
            parts.append(f"{attr} {v:#x}" if isinstance(v, int) and attr in
                         ("index", "abort_code", "error_code") else f"{attr} {v}")
    errors = getattr(exc, "error_list", None)
    if errors:
        return "; ".join(_exc_text(e) for e in errors)
    text = str(exc)
    return f"{type(exc).__name__}" + (f": {text}" if text else "") + (
        f" ({', '.join(parts)})" if parts else "")
