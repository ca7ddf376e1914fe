"""One virtual EtherCAT slave controller (ESC): its register space and rules.

Owns what a master sees of one slave through datagrams: the register map
0x0000-0x0FFF (type and features, station address, DL control and status,
AL control/status/status code, watchdogs, the SII EEPROM interface
0x0500-0x050F, FMMUs 0x0600, sync managers 0x0800, distributed clocks
0x0900-0x09A7) and the process RAM from 0x0F00. The sync managers act as
the real ones do: a mailbox SM accepts a write only while empty and counts
as read once its last byte is read; a process-data SM is usable only while
the application enabled it (SAFE-OP and OP). FMMUs map logical addresses
(LRD/LWR/LRW) onto physical memory, bit-exact. The AL state machine checks
each requested transition and answers errors with AL status codes.

What the slave *does* (CoE mailbox, the CiA 402 drive, the I/O terminal) is
an application object behind :class:`SlaveApp`; this module knows nothing
of objects or drives.
"""

from __future__ import annotations

import struct
import time
from typing import Protocol

from er50hmi.vcell import identity as ids
from er50hmi.vcell.sii import SiiDescription, build_image

# ---- register addresses --------------------------------------------------------------
REG_TYPE = 0x0000
REG_PORT_DESC = 0x0007
REG_FEATURES = 0x0008
REG_STATION_ADDR = 0x0010
REG_ALIAS = 0x0012
REG_DL_CONTROL = 0x0100
REG_DL_STATUS = 0x0110
REG_AL_CONTROL = 0x0120
REG_AL_STATUS = 0x0130
REG_AL_STATUS_CODE = 0x0134
REG_PDI_CONTROL = 0x0140
REG_WD_DIVIDER = 0x0400
REG_WD_PDI = 0x0410
REG_WD_SM = 0x0420
# The sync-manager (process-data) watchdog a slave powers up with, as an ESC's default.
DEFAULT_WATCHDOG_MS = 100.0
REG_WD_STATUS = 0x0440
REG_EEP_CONFIG = 0x0500
REG_EEP_CONTROL = 0x0502
REG_EEP_ADDRESS = 0x0504
REG_EEP_DATA = 0x0508
REG_FMMU0 = 0x0600
REG_SM0 = 0x0800
REG_DC_PORT_TIME0 = 0x0900
REG_DC_SYSTIME = 0x0910
REG_DC_RECV_TIME_PU = 0x0918
REG_DC_SYSTIME_OFFSET = 0x0920
REG_DC_SYSTIME_DELAY = 0x0928
REG_DC_SYSTIME_DIFF = 0x092C
REG_DC_CYCLIC_UNIT = 0x0980
REG_DC_ACTIVATION = 0x0981
REG_DC_START0 = 0x0990
REG_DC_CYCLE0 = 0x09A0
REG_DC_CYCLE1 = 0x09A4

MEM_SIZE = 0x3000          # registers + 8 KiB process RAM
PROCESS_RAM = 0x0F00       # lowest address an SM may use here
N_FMMU = 8
N_SM = 8

# AL states
AL_INIT, AL_PREOP, AL_BOOT, AL_SAFEOP, AL_OP = 0x01, 0x02, 0x03, 0x04, 0x08
AL_ERROR = 0x10
AL_STATE_NAMES = {AL_INIT: "INIT", AL_PREOP: "PRE-OP", AL_BOOT: "BOOT", AL_SAFEOP: "SAFE-OP",
                  AL_OP: "OP"}

# EEPROM control/status bits
EEP_WRITE_ENABLE = 0x0001
EEP_READ8 = 0x0040
EEP_CMD_MASK = 0x0700
EEP_CMD_READ = 0x0100
EEP_CMD_WRITE = 0x0200
EEP_CMD_RELOAD = 0x0400
EEP_ERR_ACK = 0x2000
EEP_ERR_WRITE_ENABLE = 0x4000

SM_STATUS_MBX_FULL = 0x08
SM_CTRL_WATCHDOG = 0x40
SM_ACT_REPEAT = 0x02

HOP_DELAY_NS = 150         # frame delay per slave and direction (DC port times)

# Which register bytes the master may write (everything else is read-only).
_WRITABLE = bytearray(PROCESS_RAM)
for _start, _end in ((0x0010, 0x0012), (0x0100, 0x0104), (0x0108, 0x010A), (0x0120, 0x0122),
                     (0x0200, 0x0202), (0x0300, 0x0314), (0x0400, 0x0402), (0x0410, 0x0412),
                     (0x0420, 0x0422), (0x0442, 0x0444), (0x0500, 0x0501), (0x0502, 0x0510),
                     (0x0600, 0x0700), (0x0900, 0x0904), (0x0910, 0x0918), (0x0920, 0x092C),
                     (0x0930, 0x0936), (0x0980, 0x0982), (0x0990, 0x0998), (0x09A0, 0x09A8)):
    for _a in range(_start, _end):
        _WRITABLE[_a] = 1
for _n in range(N_SM):
    for _o in (0, 1, 2, 3, 4, 6):   # status (5) and PDI control (7) are read-only
        _WRITABLE[REG_SM0 + 8 * _n + _o] = 1

_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_I64 = struct.Struct("<q")
# log start, log length, start bit, end bit, phys start, phys bit, type, activate
_FMMU = struct.Struct("<IHBBHBBB")


def _overlaps(a0: int, a1: int, b0: int, b1: int) -> bool:
    return a0 < b1 and b0 < a1


class SlaveApp(Protocol):
    """The application behind an ESC (what the slave's microcontroller does)."""

    def mailbox(self, esc: Esc, request: bytes) -> list[bytes]:
        """Answer one mailbox message (header included) with mailbox messages."""
        ...

    def check_transition(self, esc: Esc, current: int, requested: int) -> int:
        """0 to allow ``current`` -> ``requested``, otherwise an AL status code."""
        ...

    def state_changed(self, esc: Esc, previous: int, state: int) -> None:
        ...

    def cycle(self, esc: Esc, dt_s: float) -> None:
        """Process data went by: take the outputs, advance ``dt_s``, publish the inputs."""
        ...

    def watchdog_expired(self, esc: Esc) -> None:
        ...

    def power_cycle(self, esc: Esc) -> None:
        """The slave was switched off and on: back to the power-up state."""
        ...


class Esc:
    """The register space and rules of one slave; ``position`` is 0-based on the segment."""

    def __init__(self, position: int, sii: SiiDescription, app: SlaveApp, *,
                 has_dc: bool = True, watchdog_ms: float = DEFAULT_WATCHDOG_MS) -> None:
        if not 1.0 <= watchdog_ms <= 6500.0:
            raise ValueError(f"watchdog {watchdog_ms:g} ms: must be 1..6500 ms")
        self.watchdog_ms = watchdog_ms
        self.position = position
        self.sii = sii
        self.eeprom = build_image(sii)
        self.app = app
        self.has_dc = has_dc
        self.downstream = 0          # slaves after this one (set by the segment)
        self.frames_seen = 0
        # Each slave's local clock runs from its own power-up (an arbitrary offset).
        self._local_offset_ns = 1_000_000 * (position + 1) + 4321 * position
        self._power_up()

    def _power_up(self) -> None:
        self.mem = bytearray(MEM_SIZE)
        self.state = AL_INIT
        self.error = False
        self.status_code = 0
        self.frame_time_ns = time.monotonic_ns()
        self._clock0_ns = time.monotonic_ns()
        self._mbx_in_full = False
        self._mbx_queue: list[bytes] = []
        self._mbx_last = b""
        self._mbx_counter = 0
        self._last_outputs_ns: int | None = None
        self._last_cycle_ns: int | None = None
        self._pd_touched = False
        self._fmmus: list[tuple[int, ...]] = []
        self._reset_registers()
        self._cache_sms()

    def power_cycle(self) -> None:
        """Power off and on: registers, station address, AL state and application reset."""
        self._power_up()
        self.app.power_cycle(self)

    # ---- power-up register contents ----------------------------------------------------
    def _reset_registers(self) -> None:
        m = self.mem
        m[0x0000] = 0x11            # ESC type (ET1100-like)
        m[0x0001] = 0x00            # revision
        _U16.pack_into(m, 0x0002, 0x0002)   # build
        m[0x0004] = N_FMMU
        m[0x0005] = N_SM
        m[0x0006] = (MEM_SIZE - 0x1000) // 1024  # process RAM in KiB
        m[REG_PORT_DESC] = 0x0F     # ports 0 and 1: MII
        _U16.pack_into(m, REG_FEATURES, 0x000C if self.has_dc else 0x0000)
        _U16.pack_into(m, REG_ALIAS, self.sii.alias)
        _U16.pack_into(m, REG_PDI_CONTROL, 0x0005)
        _U16.pack_into(m, REG_WD_DIVIDER, 2498)      # 100 us units
        _U16.pack_into(m, REG_WD_PDI, 1000)
        # The process-data watchdog at power-up (a master may write another).
        _U16.pack_into(m, REG_WD_SM, round(self.watchdog_ms * 10))   # 100 us units
        _U16.pack_into(m, REG_WD_STATUS, 0x0001)
        _U16.pack_into(m, REG_EEP_CONTROL, EEP_READ8)
        self._set_al_status()

    # ---- identity (fault injection: a wrong identity) ---------------------------------
    def set_identity(self, ident: ids.Identity) -> None:
        self.sii.identity = ident
        self.eeprom = build_image(self.sii)

    # ---- AL state machine --------------------------------------------------------------
    def _set_al_status(self) -> None:
        _U16.pack_into(self.mem, REG_AL_STATUS, self.state | (AL_ERROR if self.error else 0))
        _U16.pack_into(self.mem, REG_AL_STATUS_CODE, self.status_code)

    def fail(self, state: int, code: int) -> None:
        """Drop to ``state`` with the error indicator and AL status ``code``."""
        previous = self.state
        self.state = state
        self.error = True
        self.status_code = code
        self._set_al_status()
        if previous != state:
            self.app.state_changed(self, previous, state)

    def _al_control(self, value: int) -> None:
        requested = value & 0x0F
        ack = bool(value & 0x10)
        if self.error:
            if not ack:
                return  # an error must be acknowledged before anything else happens
            self.error = False
            self.status_code = 0
        current = self.state
        if requested == current:
            self._set_al_status()
            return
        code = self._transition_code(current, requested)
        if code:
            self.error = True
            self.status_code = code
            self._set_al_status()
            return
        self.state = requested
        if requested == AL_INIT:
            self._mbx_in_full = False
            self._mbx_queue.clear()
        if requested == AL_OP:
            self._last_outputs_ns = self.frame_time_ns
        self._set_al_status()
        self.app.state_changed(self, current, requested)

    def _transition_code(self, current: int, requested: int) -> int:
        if requested not in AL_STATE_NAMES:
            return ids.AL_UNKNOWN_STATE
        if requested == AL_BOOT:
            return ids.AL_BOOTSTRAP_NOT_SUPPORTED
        if requested < current or requested == AL_INIT:
            return 0  # going down is always allowed
        if current == AL_INIT and requested != AL_PREOP:
            return ids.AL_INVALID_STATE_CHANGE
        if current == AL_PREOP and requested == AL_OP:
            return ids.AL_INVALID_STATE_CHANGE
        if current == AL_INIT and self.has_mailbox and not self._mailbox_config_ok():
            return ids.AL_INVALID_MAILBOX_CONFIG
        return self.app.check_transition(self, current, requested)

    # ---- sync managers -----------------------------------------------------------------
    def sm(self, n: int) -> tuple[int, int, int, int]:
        """(start, length, control, activate) of sync manager ``n``."""
        base = REG_SM0 + 8 * n
        start, length, control = struct.unpack_from("<HHB", self.mem, base)
        return start, length, control, self.mem[base + 6]

    def sm_enabled(self, n: int) -> bool:
        return n in self._enabled_sms

    def _cache_sms(self) -> None:
        # Every datagram into process RAM consults the enabled SMs: keep them parsed.
        enabled: dict[int, tuple[int, int, int]] = {}
        for n in range(N_SM):
            start, length, control, act = self.sm(n)
            if act & 1 and length > 0:
                enabled[n] = (start, start + length, control)
        self._enabled_sms = enabled
        self._sm_windows = [(start, end, control) for start, end, control in enabled.values()]
        self._sm_buffers: dict[int, tuple[int, int] | None] = {}

    @property
    def has_mailbox(self) -> bool:
        return self.sii.mailbox_out[1] > 0

    def _mailbox_config_ok(self) -> bool:
        s0, l0, c0, _ = self.sm(0)
        s1, l1, c1, _ = self.sm(1)
        return (self.sm_enabled(0) and self.sm_enabled(1)
                and (s0, l0) == self.sii.mailbox_out and (s1, l1) == self.sii.mailbox_in
                and c0 & 0x0F == 0x06 and c1 & 0x0F == 0x02)

    def _mailbox_active(self) -> bool:
        return self.has_mailbox and self.state != AL_INIT and self._mailbox_config_ok()

    def sm_buffer(self, sm_type: int) -> tuple[int, int] | None:
        """(start, length) of the enabled SM the SII gives ``sm_type`` (outputs 3, inputs 4)."""
        if sm_type in self._sm_buffers:
            return self._sm_buffers[sm_type]
        found = None
        for n, s in enumerate(self.sii.sync_managers):
            if s.sm_type == sm_type and n < N_SM and self.sm_enabled(n):
                start, end, _c = self._enabled_sms[n]
                found = (start, end - start)
                break
        self._sm_buffers[sm_type] = found
        return found

    def _pd_active(self) -> bool:
        return self.state in (AL_SAFEOP, AL_OP)

    # ---- mailbox -------------------------------------------------------------------------
    def _deliver_mailbox(self) -> None:
        if self._mbx_in_full or not self._mbx_queue:
            return
        start, length, _c, _a = self.sm(1)
        msg = self._mbx_queue.pop(0)[:length]
        self._mbx_counter = self._mbx_counter % 7 + 1
        msg = bytearray(msg.ljust(length, b"\0"))
        msg[5] = (msg[5] & 0x8F) | (self._mbx_counter << 4)
        self.mem[start:start + length] = msg
        self._mbx_last = bytes(msg)
        self._mbx_in_full = True

    def post_mailbox(self, message: bytes) -> None:
        """Queue a slave-initiated mailbox message (an emergency)."""
        if self._mailbox_active():
            self._mbx_queue.append(message)
            self._deliver_mailbox()

    def _mailbox_written(self) -> None:
        start, length, _c, _a = self.sm(0)
        request = bytes(self.mem[start:start + length])
        for reply in self.app.mailbox(self, request):
            self._mbx_queue.append(reply)
        self._deliver_mailbox()

    # ---- register access: reads ----------------------------------------------------------
    def read(self, ado: int, length: int) -> bytes | None:
        """The bytes at ``ado``; None when the access is refused (no working counter)."""
        end = ado + length
        if end > MEM_SIZE:
            # Beyond the memory the ESC has: reads as zeros.
            inside = self.read(ado, MEM_SIZE - ado) if ado < MEM_SIZE else b""
            return None if inside is None else inside + bytes(length - len(inside))
        if ado < PROCESS_RAM:
            self._refresh(ado, min(end, PROCESS_RAM))
        if end > PROCESS_RAM:
            for start, sm_end, control in self._sm_windows:
                if not (ado < sm_end and start < end):
                    continue
                sm_len = sm_end - start
                if control & 0x0C == 0x04:
                    return None   # a buffer the master writes cannot be read back
                if control & 0x03 == 0x02:   # mailbox (slave -> master)
                    if not (self._mailbox_active() and self._mbx_in_full):
                        return None
                    data = bytes(self.mem[ado:end])
                    if ado <= start + sm_len - 1 < end:
                        self._mbx_in_full = False
                        self._deliver_mailbox()
                    return data
                if not self._pd_active():
                    return None
                self._pd_touched = True
        return bytes(self.mem[ado:end])

    def _refresh(self, a0: int, a1: int) -> None:
        m = self.mem
        if _overlaps(a0, a1, REG_SM0, REG_SM0 + 8 * N_SM):
            for n in range(N_SM):
                base = REG_SM0 + 8 * n
                status = 0
                if n == 1 and self._mbx_in_full:
                    status |= SM_STATUS_MBX_FULL
                m[base + 5] = status
                # PDI control bit 0: the application deactivated the SM.
                pd_sm = n < len(self.sii.sync_managers) and \
                    self.sii.sync_managers[n].sm_type in (3, 4)
                m[base + 7] = (m[base + 7] & ~0x01) | (1 if pd_sm and not self._pd_active() else 0)
        if self.has_dc and _overlaps(a0, a1, REG_DC_SYSTIME, REG_DC_SYSTIME + 8):
            _U64.pack_into(m, REG_DC_SYSTIME, self.system_time_ns() & 0xFFFFFFFFFFFFFFFF)
        if _overlaps(a0, a1, REG_DL_STATUS, REG_DL_STATUS + 2):
            _U16.pack_into(m, REG_DL_STATUS, self._dl_status())

    def _dl_status(self) -> int:
        # PDI operational, port 0 link + open with communication; port 1 the same when a
        # slave follows, otherwise closed (loop). Ports 2 and 3 closed.
        status = 0x0001 | 0x0010 | 0x0200 | 0x5000
        status |= 0x0820 if self.downstream else 0x0400
        return status

    # ---- register access: writes ---------------------------------------------------------
    def write(self, ado: int, data: bytes) -> bool:
        """Write ``data`` at ``ado``; False when the access is refused (no working counter)."""
        end = ado + len(data)
        if end > MEM_SIZE:
            data = data[:max(0, MEM_SIZE - ado)]
            end = ado + len(data)
        if ado < PROCESS_RAM:
            reg_end = min(end, PROCESS_RAM)
            m = self.mem
            for i in range(ado, reg_end):
                if _WRITABLE[i]:
                    m[i] = data[i - ado]
            self._after_register_write(ado, reg_end)
        if end <= PROCESS_RAM:
            return True
        p0 = max(ado, PROCESS_RAM)
        mailbox_done = False
        pd_written = False
        for start, sm_end, control in self._sm_windows:
            if not (p0 < sm_end and start < end):
                continue
            sm_len = sm_end - start
            if control & 0x0C != 0x04:
                return False   # the master cannot write a buffer it reads
            if control & 0x03 == 0x02:      # mailbox master -> slave
                if not self._mailbox_active():
                    return False
                mailbox_done = p0 <= start + sm_len - 1 < end
            else:
                if not self._pd_active():
                    return False
                pd_written = True
        self.mem[p0:end] = data[p0 - ado:]
        if pd_written:
            self._pd_touched = True
            self._last_outputs_ns = self.frame_time_ns
        if mailbox_done:
            self._mailbox_written()
        return True

    def _after_register_write(self, a0: int, a1: int) -> None:
        m = self.mem
        if _overlaps(a0, a1, REG_AL_CONTROL, REG_AL_CONTROL + 2):
            self._al_control(_U16.unpack_from(m, REG_AL_CONTROL)[0])
        if _overlaps(a0, a1, REG_EEP_CONTROL, REG_EEP_CONTROL + 2):
            self._eeprom_command()
        if _overlaps(a0, a1, REG_FMMU0, REG_FMMU0 + 16 * N_FMMU):
            self._parse_fmmus()
        if _overlaps(a0, a1, REG_SM0, REG_SM0 + 8 * N_SM):
            self._sm_written(a0, a1)
        if self.has_dc:
            if _overlaps(a0, a1, REG_DC_PORT_TIME0, REG_DC_PORT_TIME0 + 4):
                self._latch_port_times()
            if _overlaps(a0, a1, REG_DC_SYSTIME, REG_DC_SYSTIME + 8):
                self._compare_system_time(a0, a1)

    def _sm_written(self, a0: int, a1: int) -> None:
        self._cache_sms()
        base = REG_SM0 + 8          # SM1, the mailbox the master reads
        if _overlaps(a0, a1, base, base + 5):
            # Re-programming the read mailbox empties it (SOEM does so in INIT).
            self._mbx_in_full = False
        if _overlaps(a0, a1, base + 6, base + 7):
            act = self.mem[base + 6]
            if (act & SM_ACT_REPEAT) != (self.mem[base + 7] & SM_ACT_REPEAT):
                # Repeat request: put the last reply back and acknowledge the toggle.
                if self._mbx_last and self._mailbox_active():
                    start, length, _c, _a = self.sm(1)
                    self.mem[start:start + length] = self._mbx_last[:length]
                    self._mbx_in_full = True
                self.mem[base + 7] = (self.mem[base + 7] & ~SM_ACT_REPEAT) | \
                    (act & SM_ACT_REPEAT)

    def _parse_fmmus(self) -> None:
        fmmus = []
        for n in range(N_FMMU):
            f = _FMMU.unpack_from(self.mem, REG_FMMU0 + 16 * n)
            log_start, log_len, sbit, ebit, phys, pbit, ftype, active = f[:8]
            if active & 1 and log_len and ftype & 0x03:
                fmmus.append((log_start, log_len, sbit & 7, ebit & 7, phys, pbit & 7, ftype & 3))
        self._fmmus = fmmus

    # ---- EEPROM ------------------------------------------------------------------------------
    def _eeprom_command(self) -> None:
        m = self.mem
        ctrl = _U16.unpack_from(m, REG_EEP_CONTROL)[0]
        cmd = ctrl & EEP_CMD_MASK
        status = EEP_READ8 | (ctrl & EEP_WRITE_ENABLE)
        word = _U32.unpack_from(m, REG_EEP_ADDRESS)[0]
        if cmd == EEP_CMD_READ:
            if 2 * word >= len(self.eeprom):
                status |= EEP_ERR_ACK
            else:
                chunk = bytes(self.eeprom[2 * word:2 * word + 8]).ljust(8, b"\xff")
                m[REG_EEP_DATA:REG_EEP_DATA + 8] = chunk
        elif cmd == EEP_CMD_WRITE:
            if not ctrl & EEP_WRITE_ENABLE:
                status |= EEP_ERR_WRITE_ENABLE
            elif 2 * word + 2 > len(self.eeprom):
                status |= EEP_ERR_ACK
            else:
                self.eeprom[2 * word:2 * word + 2] = m[REG_EEP_DATA:REG_EEP_DATA + 2]
        elif cmd == EEP_CMD_RELOAD:
            _U16.pack_into(m, REG_ALIAS, _U16.unpack_from(self.eeprom, 8)[0])
        # The command has completed: busy and command bits read back clear.
        _U16.pack_into(m, REG_EEP_CONTROL, status)

    # ---- distributed clocks ----------------------------------------------------------------
    def local_time_ns(self, at_ns: int | None = None) -> int:
        t = self.frame_time_ns if at_ns is None else at_ns
        return t - self._clock0_ns + self._local_offset_ns + HOP_DELAY_NS * self.position

    def system_time_ns(self) -> int:
        offset = _I64.unpack_from(self.mem, REG_DC_SYSTIME_OFFSET)[0]
        return self.local_time_ns(time.monotonic_ns()) + offset

    def _latch_port_times(self) -> None:
        t0 = self.local_time_ns()
        # The frame comes back through port 1 after the slaves downstream.
        t1 = t0 + 2 * HOP_DELAY_NS * self.downstream + 80 if self.downstream else 0
        _U32.pack_into(self.mem, REG_DC_PORT_TIME0, t0 & 0xFFFFFFFF)
        _U32.pack_into(self.mem, REG_DC_PORT_TIME0 + 4, t1 & 0xFFFFFFFF)
        _U32.pack_into(self.mem, REG_DC_PORT_TIME0 + 8, 0)
        _U32.pack_into(self.mem, REG_DC_PORT_TIME0 + 12, 0)
        _U64.pack_into(self.mem, REG_DC_RECV_TIME_PU, t0 & 0xFFFFFFFFFFFFFFFF)

    def _compare_system_time(self, a0: int, a1: int) -> None:
        n = min(a1, REG_DC_SYSTIME + 8) - REG_DC_SYSTIME
        written = int.from_bytes(self.mem[REG_DC_SYSTIME:REG_DC_SYSTIME + max(n, 4)], "little")
        delay = _U32.unpack_from(self.mem, REG_DC_SYSTIME_DELAY)[0]
        own = self.system_time_ns()
        if n <= 4:
            own &= 0xFFFFFFFF
        diff = own - (written + delay)
        mag = min(abs(diff), 0x7FFFFFFF)
        _U32.pack_into(self.mem, REG_DC_SYSTIME_DIFF, mag | (0x80000000 if diff < 0 else 0))

    @property
    def sync0_active(self) -> bool:
        return self.has_dc and self.mem[REG_DC_ACTIVATION] & 0x03 == 0x03

    @property
    def sync0_cycle_ns(self) -> int:
        return _U32.unpack_from(self.mem, REG_DC_CYCLE0)[0]

    # ---- logical addressing (FMMU) -----------------------------------------------------------
    def logical(self, command: int, address: int, buf: bytearray, data_offset: int,
                length: int) -> int:
        """Serve LRD (10) / LWR (11) / LRW (12) at logical ``address``; the WKC increment."""
        if not self._fmmus:
            return 0
        end = address + length
        incoming = bytes(buf[data_offset:data_offset + length])
        wrote = read = False
        do_write = command in (11, 12)
        do_read = command in (10, 12)
        for f in self._fmmus:
            log_start, log_len, ftype = f[0], f[1], f[6]
            if not _overlaps(address, end, log_start, log_start + log_len):
                continue
            if do_write and ftype & 2:
                wrote |= self._fmmu_write(f, address, incoming)
        for f in self._fmmus:
            log_start, log_len, ftype = f[0], f[1], f[6]
            if not _overlaps(address, end, log_start, log_start + log_len):
                continue
            if do_read and ftype & 1:
                read |= self._fmmu_read(f, address, buf, data_offset, length)
        if command == 12:
            return (1 if read else 0) + (2 if wrote else 0)
        return 1 if (read or wrote) else 0

    @staticmethod
    def _bit_ranges(f: tuple[int, ...]) -> tuple[int, int, int]:
        log_start, log_len, sbit, ebit, phys, pbit, _t = f
        first = log_start * 8 + sbit
        last = (log_start + log_len - 1) * 8 + ebit
        return first, last, phys * 8 + pbit

    def _fmmu_write(self, f: tuple[int, ...], address: int, incoming: bytes) -> bool:
        log_start, log_len, sbit, ebit, phys, pbit, _t = f
        if sbit == 0 and ebit == 7 and pbit == 0:
            o0 = max(address, log_start)
            o1 = min(address + len(incoming), log_start + log_len)
            return self.write(phys + o0 - log_start, incoming[o0 - address:o1 - address])
        first, last, pfirst = self._bit_ranges(f)
        lo = max(first, address * 8)
        hi = min(last, (address + len(incoming)) * 8 - 1)
        if lo > hi:
            return False
        p0 = (pfirst + lo - first) // 8
        p1 = (pfirst + hi - first) // 8
        current = self.read(p0, p1 - p0 + 1)
        target = bytearray(current if current is not None else bytes(p1 - p0 + 1))
        for bit in range(lo, hi + 1):
            v = (incoming[bit // 8 - address] >> (bit % 8)) & 1
            pb = pfirst + bit - first - p0 * 8
            if v:
                target[pb // 8] |= 1 << (pb % 8)
            else:
                target[pb // 8] &= ~(1 << (pb % 8))
        return self.write(p0, bytes(target))

    def _fmmu_read(self, f: tuple[int, ...], address: int, buf: bytearray, data_offset: int,
                   length: int) -> bool:
        log_start, log_len, sbit, ebit, phys, pbit, _t = f
        if sbit == 0 and ebit == 7 and pbit == 0:
            o0 = max(address, log_start)
            o1 = min(address + length, log_start + log_len)
            data = self.read(phys + o0 - log_start, o1 - o0)
            if data is None:
                return False
            buf[data_offset + o0 - address:data_offset + o1 - address] = data
            return True
        first, last, pfirst = self._bit_ranges(f)
        lo = max(first, address * 8)
        hi = min(last, (address + length) * 8 - 1)
        if lo > hi:
            return False
        p0 = (pfirst + lo - first) // 8
        p1 = (pfirst + hi - first) // 8
        data = self.read(p0, p1 - p0 + 1)
        if data is None:
            return False
        for bit in range(lo, hi + 1):
            pb = pfirst + bit - first - p0 * 8
            v = (data[pb // 8] >> (pb % 8)) & 1
            i = data_offset + bit // 8 - address
            if v:
                buf[i] |= 1 << (bit % 8)
            else:
                buf[i] &= ~(1 << (bit % 8))
        return True

    # ---- per frame ---------------------------------------------------------------------------
    def begin_frame(self, now_ns: int) -> None:
        self.frame_time_ns = now_ns
        self._pd_touched = False
        self.frames_seen += 1

    def end_frame(self) -> None:
        """After the frame went by: run the application if process data passed."""
        if not self._pd_touched:
            return
        now = self.frame_time_ns
        last = self._last_cycle_ns
        self._last_cycle_ns = now
        if last is None:
            dt = self.sync0_cycle_ns * 1e-9 if self.sync0_active else 0.001
        else:
            dt = (now - last) * 1e-9
        dt = min(max(dt, 1e-5), 0.1)
        self.app.cycle(self, dt)

    def watchdog_time_ns(self) -> int:
        divider = _U16.unpack_from(self.mem, REG_WD_DIVIDER)[0]
        return _U16.unpack_from(self.mem, REG_WD_SM)[0] * (divider + 2) * 40

    def check_watchdog(self, now_ns: int) -> None:
        """Outputs older than the SM watchdog in OP: SAFE-OP with error 0x001B."""
        if self.state != AL_OP or self._last_outputs_ns is None:
            return
        wd = self.watchdog_time_ns()
        if wd <= 0:
            return
        has_wd_sm = any(s.sm_type == 3 and (self.sm(n)[2] & SM_CTRL_WATCHDOG)
                        for n, s in enumerate(self.sii.sync_managers) if self.sm_enabled(n))
        if has_wd_sm and now_ns - self._last_outputs_ns > wd:
            self.fail(AL_SAFEOP, ids.AL_SM_WATCHDOG)
            self.app.watchdog_expired(self)

    # ---- inspection --------------------------------------------------------------------------
    @property
    def station_address(self) -> int:
        return _U16.unpack_from(self.mem, REG_STATION_ADDR)[0]

    @property
    def fmmus(self) -> list[tuple[int, ...]]:
        """Active FMMUs: (log start, log len, start bit, end bit, phys, phys bit, type)."""
        return list(self._fmmus)

    def al_status_text(self) -> str:
        name = AL_STATE_NAMES.get(self.state, f"0x{self.state:02X}")
        return f"{name}+ERR 0x{self.status_code:04X}" if self.error else name
