"""The virtual EtherCAT cell on a network interface, and its control socket.

Owns the running cell: the segment of virtual slaves (N drives, then the
digital I/O terminal), the raw AF_PACKET socket on one interface that
answers EtherCAT frames (EtherType 0x88A4) with the processed frame, the
fault injections (drive fault, following error, link drop, lost frames, a
slave leaving OP, a wrong identity, inputs) and the control socket: a Unix
stream socket carrying one JSON object per line each way. :class:`VCellClient`
is the client side, for tests and tools.

Commands (``{"cmd": NAME, ...}`` -> ``{"ok": true, ...}`` or
``{"ok": false, "error": TEXT}``); ``axis`` is the 0-based drive index,
``position`` the 0-based slave position on the segment (pysoem's
``master.slaves[position]``):

- ``ping``; ``status`` (slaves with AL state, station address, identity;
  drives with CiA 402 state, statusword, position, error code; DIO words;
  frame counters); ``shutdown``
- ``drive_fault`` axis, code=0x5400, persistent=false; ``clear_drive_fault`` axis
- ``following_error`` axis, drag_deg_s=30 (an external load drags the axis)
- ``link`` up=true|false (down: every frame is swallowed)
- ``drop_frames`` count (the next ``count`` frames are lost)
- ``leave_op`` position, code=0x001B (SAFE-OP with the error indicator)
- ``cable_break`` position (the slaves from ``position`` on are cut off; frames come
  back through the ones before), ``cable_break`` position=null repairs it
- ``power_cycle`` position (the slave loses its configuration: INIT, no station
  address, a drive powers up again, its encoder keeps the position)
- ``set_identity`` position, vendor_id / product_code / revision (any of them)
- ``set_di`` bit, value; ``set_inputs`` value (all 16 DI); ``get_outputs``
- ``loopback`` mask (DI n follows DO n for every bit n set in ``mask``; 0 = off)
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import selectors
import socket
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

from er50hmi.fieldbus.cia402 import ERR_POWER_SECTION
from er50hmi.vcell import frames as f
from er50hmi.vcell import identity as ids
from er50hmi.vcell.dio import DioApp, dio_sii
from er50hmi.vcell.drive import DriveApp, drive_sii
from er50hmi.vcell.esc import AL_SAFEOP, DEFAULT_WATCHDOG_MS, Esc
from er50hmi.vcell.segment import Segment

ETH_P_ECAT = f.ETHERTYPE_ECAT
PACKET_OUTGOING = 4
MAX_N_DRIVES = 64


class VirtualCell:
    """The slaves and the fault state, independent of any socket (unit tests use it)."""

    def __init__(self, n_drives: int = 6, *, dio: bool = True, robot: Any = None,
                 emergencies: bool = True, complete_access: bool = False,
                 loopback: int = 0, watchdog_ms: float = DEFAULT_WATCHDOG_MS) -> None:
        if isinstance(n_drives, bool) or not isinstance(n_drives, int) \
                or not 0 <= n_drives <= MAX_N_DRIVES:
            raise ValueError(f"number of drives {n_drives!r} must be within 0..{MAX_N_DRIVES}")
        if n_drives == 0 and not dio:
            raise ValueError("a cell without drives and without the DIO terminal has no slaves")
        from er50hmi.fieldbus.simcell import N_AXES, drive_params
        from er50hmi.kinematics import load_robot
        robot = robot if robot is not None else load_robot()
        axes = [float(v) for v in robot.axes_from_joints(robot.model.home_deg)]
        self.drives: list[DriveApp] = []
        slaves: list[Esc] = []
        for i in range(n_drives):
            app = DriveApp(drive_params(robot, i % N_AXES), axes[i % N_AXES],
                           emergencies=emergencies)
            esc = Esc(i, drive_sii(complete_access=complete_access), app, has_dc=True,
                      watchdog_ms=watchdog_ms)
            app.attach(esc)
            self.drives.append(app)
            slaves.append(esc)
        self.dio: DioApp | None = None
        if dio:
            self.dio = DioApp()
            self.dio.set_loopback(loopback)
            esc = Esc(n_drives, dio_sii(), self.dio, has_dc=False, watchdog_ms=watchdog_ms)
            self.dio.attach(esc)
            slaves.append(esc)
        self.segment = Segment(slaves)
        self.link_up = True
        self.drop_next = 0
        self.frames_in = 0
        self.frames_out = 0
        self.frames_dropped = 0
        self.bad_frames = 0

    @property
    def slaves(self) -> list[Esc]:
        return self.segment.slaves

    # ---- frames ------------------------------------------------------------------------
    def handle(self, frame: bytearray, now_ns: int | None = None) -> bytearray | None:
        """The reply to ``frame`` (processed in place), or None when it is lost."""
        self.frames_in += 1
        if not self.link_up or self.drop_next:
            if self.drop_next:
                self.drop_next -= 1
            self.frames_dropped += 1
            return None
        try:
            self.segment.process(frame, time.monotonic_ns() if now_ns is None else now_ns)
        except f.FrameError:
            self.bad_frames += 1
            return None
        frame[6] |= 0x02   # the first slave marks the source address (as real ESCs do)
        self.frames_out += 1
        return frame

    def tick(self, now_ns: int | None = None) -> None:
        """Between frames: the sync-manager watchdogs."""
        now = time.monotonic_ns() if now_ns is None else now_ns
        for s in self.slaves:
            s.check_watchdog(now)

    # ---- fault injection -------------------------------------------------------------------
    def _drive(self, axis: Any) -> DriveApp:
        if isinstance(axis, bool) or not isinstance(axis, int) \
                or not 0 <= axis < len(self.drives):
            raise ValueError(f"axis {axis!r} names no drive: the cell has drives 0.."
                             f"{len(self.drives) - 1} (A1..A{len(self.drives)})")
        return self.drives[axis]

    def _slave(self, position: Any) -> Esc:
        if isinstance(position, bool) or not isinstance(position, int) \
                or not 0 <= position < len(self.slaves):
            raise ValueError(f"position {position!r} names no slave: the segment has "
                             f"positions 0..{len(self.slaves) - 1}")
        return self.slaves[position]

    def _dio(self) -> DioApp:
        if self.dio is None:
            raise ValueError("this cell runs without the DIO terminal (--no-dio)")
        return self.dio

    def command(self, msg: dict[str, Any]) -> dict[str, Any]:
        """Run one control command; the reply (raises ValueError on a bad one)."""
        cmd = msg.get("cmd")
        handler = self._COMMANDS.get(cmd) if isinstance(cmd, str) else None
        if handler is None:
            raise ValueError(f"unknown command {cmd!r}; known: {', '.join(sorted(self._COMMANDS))}")
        args = {k: v for k, v in msg.items() if k != "cmd"}
        try:
            return handler(self, **args) or {}
        except TypeError as exc:
            raise ValueError(f"{cmd}: {exc}") from exc

    def _ping(self) -> dict[str, Any]:
        return {"slaves": len(self.slaves)}

    def _status(self) -> dict[str, Any]:
        slaves = []
        for s in self.slaves:
            ident = s.sii.identity
            slaves.append({"position": s.position, "name": s.sii.name,
                           "station_address": s.station_address, "al_state": s.state,
                           "al_error": s.error, "al_status_code": s.status_code,
                           "al_text": s.al_status_text(), "vendor_id": ident.vendor_id,
                           "product_code": ident.product_code, "revision": ident.revision,
                           "sync_managers": [list(s.sm(n)) for n in range(4)],
                           "fmmus": [list(x) for x in s.fmmus]})
        drives = []
        for app in self.drives:
            d = app.drive
            drives.append({"state": d.state.value, "statusword": d.statusword,
                           "position_actual": d.position_actual, "error_code": d.error_code,
                           "position_deg": d.position_deg, "controlword": app.controlword,
                           "target_position": app.target_position,
                           "mode_of_operation": app.mode_of_operation, "cycles": app.cycles,
                           "rx_mapping": app.pdo.layout("rx"),
                           "tx_mapping": app.pdo.layout("tx")})
        out: dict[str, Any] = {"slaves": slaves, "drives": drives, "link_up": self.link_up,
                               "connected": self.segment.connected,
                               "frames_in": self.frames_in, "frames_out": self.frames_out,
                               "frames_dropped": self.frames_dropped}
        if self.dio is not None:
            out["dio"] = {"inputs": self.dio.inputs, "outputs": self.dio.outputs}
        return out

    def _drive_fault(self, axis: int, code: int = ERR_POWER_SECTION,
                     persistent: bool = False) -> None:
        self._drive(axis).drive.inject_fault(int(code), bool(persistent))

    def _clear_drive_fault(self, axis: int) -> None:
        self._drive(axis).drive.clear_fault_cause()

    def _following_error(self, axis: int, drag_deg_s: float = 30.0) -> None:
        self._drive(axis).drive.drag(float(drag_deg_s))

    def _link(self, up: bool) -> None:
        if not isinstance(up, bool):
            raise ValueError(f"link: up must be true or false, got {up!r}")
        self.link_up = up

    def _drop_frames(self, count: int) -> None:
        if isinstance(count, bool) or not isinstance(count, int) or count < 0:
            raise ValueError(f"drop_frames: count must be a whole number >= 0, got {count!r}")
        self.drop_next = count

    def _leave_op(self, position: int, code: int = ids.AL_SM_WATCHDOG) -> None:
        self._slave(position).fail(AL_SAFEOP, int(code))

    def _cable_break(self, position: int | None) -> None:
        if position is not None:
            self._slave(position)
        self.segment.break_cable(position)

    def _power_cycle(self, position: int) -> None:
        self._slave(position).power_cycle()

    def _set_identity(self, position: int, vendor_id: int | None = None,
                      product_code: int | None = None, revision: int | None = None) -> None:
        s = self._slave(position)
        ident = s.sii.identity
        s.set_identity(ids.Identity(
            ident.vendor_id if vendor_id is None else int(vendor_id),
            ident.product_code if product_code is None else int(product_code),
            ident.revision if revision is None else int(revision), ident.serial))

    def _set_di(self, bit: int, value: bool) -> None:
        self._dio().set_input(bit, bool(value))

    def _set_inputs(self, value: int) -> None:
        self._dio().set_inputs(value)

    def _loopback(self, mask: int) -> None:
        self._dio().set_loopback(mask)

    def _get_outputs(self) -> dict[str, Any]:
        return {"outputs": self._dio().outputs, "inputs": self._dio().inputs}

    _COMMANDS: ClassVar[dict[str, Callable[..., dict[str, Any] | None]]] = {
        "ping": _ping, "status": _status, "drive_fault": _drive_fault,
        "clear_drive_fault": _clear_drive_fault, "following_error": _following_error,
        "link": _link, "drop_frames": _drop_frames, "leave_op": _leave_op,
        "cable_break": _cable_break, "power_cycle": _power_cycle,
        "set_identity": _set_identity, "set_di": _set_di, "set_inputs": _set_inputs,
        "get_outputs": _get_outputs, "loopback": _loopback,
    }


class CellServer:
    """Serves a :class:`VirtualCell` on ``ifname`` (and a control socket) until stopped."""

    def __init__(self, cell: VirtualCell, ifname: str, control_path: str | None = None) -> None:
        self.cell = cell
        self.ifname = ifname
        self.control_path = control_path
        self._stop = threading.Event()
        try:
            self._raw = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ECAT))
        except PermissionError as exc:
            raise PermissionError(
                "a raw EtherCAT socket needs root or CAP_NET_RAW (run as root, or "
                "setcap cap_net_raw,cap_net_admin+ep on the Python interpreter)") from exc
        try:
            self._raw.bind((ifname, ETH_P_ECAT))
        except OSError as exc:
            self._raw.close()
            raise OSError(f"cannot open interface {ifname!r}: {exc.strerror or exc} "
                          f"(does it exist? see `ip link`)") from exc
        self._raw.setblocking(False)
        self._ctl: socket.socket | None = None
        self._clients: dict[socket.socket, bytearray] = {}
        if control_path:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(control_path)
            self._ctl = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            self._ctl.bind(control_path)
            self._ctl.listen(8)
            self._ctl.setblocking(False)

    def stop(self) -> None:
        self._stop.set()

    def serve(self) -> None:
        sel = selectors.DefaultSelector()
        sel.register(self._raw, selectors.EVENT_READ, "raw")
        if self._ctl is not None:
            sel.register(self._ctl, selectors.EVENT_READ, "listen")
        try:
            while not self._stop.is_set():
                for key, _ev in sel.select(timeout=0.005):
                    if key.data == "raw":
                        self._frames()
                    elif key.data == "listen":
                        self._accept(sel)
                    else:
                        self._client(sel, key.fileobj)  # type: ignore[arg-type]
                self.cell.tick()
        finally:
            sel.close()
            self.close()

    def close(self) -> None:
        for c in list(self._clients):
            c.close()
        self._clients.clear()
        self._raw.close()
        if self._ctl is not None:
            self._ctl.close()
            self._ctl = None
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.control_path)  # type: ignore[arg-type]

    def _frames(self) -> None:
        raw = self._raw
        for _ in range(64):
            try:
                data, addr = raw.recvfrom(2048)
            except BlockingIOError:
                return
            except OSError as exc:
                if exc.errno == errno.ENETDOWN:
                    # The interface went down: frames resume when it comes back up.
                    time.sleep(0.005)
                    return
                raise OSError(f"interface {self.ifname!r} failed: {exc.strerror}") from exc
            if addr[2] == PACKET_OUTGOING or len(data) < 14 or data[6] & 0x02:
                continue  # our own reply, or a frame a slave already processed
            reply = self.cell.handle(bytearray(data))
            if reply is not None:
                try:
                    raw.send(reply)
                except (BlockingIOError, OSError) as exc:
                    if isinstance(exc, BlockingIOError) or exc.errno == errno.ENETDOWN:
                        continue  # the reply is lost, as on a real wire
                    raise

    def _accept(self, sel: selectors.BaseSelector) -> None:
        assert self._ctl is not None
        try:
            conn, _ = self._ctl.accept()
        except BlockingIOError:
            return
        conn.setblocking(False)
        self._clients[conn] = bytearray()
        sel.register(conn, selectors.EVENT_READ, "client")

    def _client(self, sel: selectors.BaseSelector, conn: socket.socket) -> None:
        try:
            chunk = conn.recv(65536)
        except BlockingIOError:
            return
        except OSError:
            chunk = b""
        if not chunk:
            sel.unregister(conn)
            self._clients.pop(conn, None)
            conn.close()
            return
        buf = self._clients[conn]
        buf += chunk
        while b"\n" in buf:
            line, _, rest = bytes(buf).partition(b"\n")
            buf[:] = rest
            reply = self._reply(line)
            conn.setblocking(True)
            try:
                conn.sendall(json.dumps(reply).encode() + b"\n")
            finally:
                conn.setblocking(False)

    def _reply(self, line: bytes) -> dict[str, Any]:
        try:
            msg = json.loads(line)
            if not isinstance(msg, dict):
                raise ValueError("a command is a JSON object such as {\"cmd\": \"ping\"}")
            if msg.get("cmd") == "shutdown":
                self.stop()
                return {"ok": True}
            return {"ok": True, **self.cell.command(msg)}
        except (ValueError, json.JSONDecodeError) as exc:
            return {"ok": False, "error": str(exc)}


class VCellError(RuntimeError):
    """The virtual cell refused a control command."""


class VCellClient:
    """The control socket from the test side: one method per command."""

    def __init__(self, path: str, timeout_s: float = 5.0) -> None:
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._sock.settimeout(timeout_s)
        self._sock.connect(path)
        self._buf = b""

    def close(self) -> None:
        self._sock.close()

    def __enter__(self) -> VCellClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def call(self, cmd: str, **args: Any) -> dict[str, Any]:
        self._sock.sendall(json.dumps({"cmd": cmd, **args}).encode() + b"\n")
        while b"\n" not in self._buf:
            chunk = self._sock.recv(65536)
            if not chunk:
                raise VCellError(f"{cmd}: the virtual cell closed the control socket")
            self._buf += chunk
        line, _, self._buf = self._buf.partition(b"\n")
        reply = json.loads(line)
        if not reply.get("ok"):
            raise VCellError(f"{cmd}: {reply.get('error')}")
        return reply

    def ping(self) -> dict[str, Any]:
        return self.call("ping")

    def status(self) -> dict[str, Any]:
        return self.call("status")

    def drive_fault(self, axis: int, code: int = ERR_POWER_SECTION,
                    persistent: bool = False) -> None:
        self.call("drive_fault", axis=axis, code=code, persistent=persistent)

    def clear_drive_fault(self, axis: int) -> None:
        self.call("clear_drive_fault", axis=axis)

    def following_error(self, axis: int, drag_deg_s: float = 30.0) -> None:
        self.call("following_error", axis=axis, drag_deg_s=drag_deg_s)

    def link(self, up: bool) -> None:
        self.call("link", up=up)

    def drop_frames(self, count: int) -> None:
        self.call("drop_frames", count=count)

    def leave_op(self, position: int, code: int = ids.AL_SM_WATCHDOG) -> None:
        self.call("leave_op", position=position, code=code)

    def cable_break(self, position: int | None) -> None:
        self.call("cable_break", position=position)

    def power_cycle(self, position: int) -> None:
        self.call("power_cycle", position=position)

    def set_identity(self, position: int, *, vendor_id: int | None = None,
                     product_code: int | None = None, revision: int | None = None) -> None:
        self.call("set_identity", position=position, vendor_id=vendor_id,
                  product_code=product_code, revision=revision)

    def set_di(self, bit: int, value: bool) -> None:
        self.call("set_di", bit=bit, value=value)

    def set_inputs(self, value: int) -> None:
        self.call("set_inputs", value=value)

    def loopback(self, mask: int) -> None:
        self.call("loopback", mask=mask)

    def get_outputs(self) -> int:
        return int(self.call("get_outputs")["outputs"])

    def shutdown(self) -> None:
        self.call("shutdown")


__all__: Sequence[str] = ("CellServer", "VCellClient", "VCellError", "VirtualCell")
