"""CoE: the object dictionary of a virtual slave and its SDO server.

Owns the CANopen-over-EtherCAT side of a mailbox slave: object entries with
their data types, access rights and PDO mappability, the SDO protocol
(upload and download, expedited, normal and segmented, complete access,
abort codes), mailbox error replies and emergency messages, and the PDO
configuration objects (0x1600.., 0x1A00.., 0x1C12, 0x1C13) with the rules a
master must follow to change them in PRE-OP (sub-index 0 to 0 first, mapped
objects must exist, be mappable in that direction and keep their size).
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass, field

# ---- data types (CiA 301) ---------------------------------------------------------------
BOOL, I8, I16, I32, U8, U16, U32 = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07
VISIBLE_STRING, OCTET_STRING = 0x09, 0x0A
_INT_TYPES = {BOOL: (1, False), I8: (1, True), I16: (2, True), I32: (4, True),
              U8: (1, False), U16: (2, False), U32: (4, False)}
# struct format characters of the byte-sized types (what a PDO image is packed with)
STRUCT_CHARS = {I8: "b", I16: "h", I32: "i", U8: "B", U16: "H", U32: "I"}

# ---- SDO abort codes ------------------------------------------------------------------------
ABORT_TOGGLE = 0x05030000
ABORT_TIMEOUT = 0x05040000
ABORT_COMMAND = 0x05040001
ABORT_UNSUPPORTED_ACCESS = 0x06010000
ABORT_WRITE_ONLY = 0x06010001
ABORT_READ_ONLY = 0x06010002
ABORT_SI0_NOT_ZERO = 0x06010003
ABORT_NO_OBJECT = 0x06020000
ABORT_NOT_MAPPABLE = 0x06040041
ABORT_PDO_LENGTH = 0x06040042
ABORT_TYPE_LENGTH = 0x06070010
ABORT_TOO_LONG = 0x06070012
ABORT_TOO_SHORT = 0x06070013
ABORT_NO_SUBINDEX = 0x06090011
ABORT_VALUE_RANGE = 0x06090030
ABORT_VALUE_TOO_HIGH = 0x06090031
ABORT_GENERAL = 0x08000000
ABORT_DEVICE_STATE = 0x08000022

ABORT_TEXTS = {
    ABORT_TOGGLE: "toggle bit not changed",
    ABORT_COMMAND: "client/server command specifier not valid or unknown",
    ABORT_UNSUPPORTED_ACCESS: "unsupported access to an object",
    ABORT_READ_ONLY: "attempt to write a read only object",
    ABORT_SI0_NOT_ZERO: "subindex cannot be written, SI0 must be 0 for write access",
    ABORT_NO_OBJECT: "the object does not exist in the object dictionary",
    ABORT_NOT_MAPPABLE: "the object cannot be mapped into the PDO",
    ABORT_PDO_LENGTH: "the number and length of the objects to be mapped would exceed the PDO",
    ABORT_TYPE_LENGTH: "data type does not match, length of service parameter does not match",
    ABORT_TOO_LONG: "data type does not match, length of service parameter too high",
    ABORT_TOO_SHORT: "data type does not match, length of service parameter too low",
    ABORT_NO_SUBINDEX: "subindex does not exist",
    ABORT_VALUE_RANGE: "value range of parameter exceeded",
    ABORT_VALUE_TOO_HIGH: "value of parameter written too high",
    ABORT_GENERAL: "general error",
    ABORT_DEVICE_STATE: "data cannot be transferred because of the present device state",
}

# ---- mailbox ------------------------------------------------------------------------------------
MBX_HEADER_LEN = 6
MBX_TYPE_ERROR = 0x00
MBX_TYPE_COE = 0x03
MBX_ERR_SYNTAX = 0x0001
MBX_ERR_UNSUPPORTED_PROTOCOL = 0x0002
MBX_ERR_SERVICE_NOT_SUPPORTED = 0x0004
MBX_ERR_SIZE_TOO_SHORT = 0x0006
COE_EMERGENCY, COE_SDO_REQUEST, COE_SDO_RESPONSE, COE_SDO_INFO = 1, 2, 3, 8

# Access rights.
RO, RW, RW_PREOP = "ro", "rw", "rw in PRE-OP"

# SDO information service (CoE service 8): opcodes, object codes, access bits.
INFO_ODLIST_REQ, INFO_ODLIST_RES, INFO_OD_REQ, INFO_OD_RES = 0x01, 0x02, 0x03, 0x04
INFO_OE_REQ, INFO_OE_RES, INFO_ERROR = 0x05, 0x06, 0x07
OBJECT_VAR, OBJECT_RECORD = 0x07, 0x09
_ACCESS_BITS = {RO: 0x0007, RW: 0x003F, RW_PREOP: 0x000F}
_PDO_BITS = {"rx": 0x0040, "tx": 0x0080, None: 0x0000}


class SdoAbort(Exception):
    """An SDO transfer the server aborts with ``code`` (the protocol's word for it)."""

    def __init__(self, code: int) -> None:
        super().__init__(f"SDO abort 0x{code:08X}: {ABORT_TEXTS.get(code, 'abort')}")
        self.code = code


@dataclass
class Entry:
    """One object entry. ``get``/``set`` bind it to live data; otherwise ``value`` holds it."""

    name: str
    dtype: int
    access: str = RO
    pdo: str | None = None           # "rx", "tx" or None
    value: int | bytes = 0
    size_bits: int = 0               # strings: their capacity
    get: Callable[[], int | bytes] | None = None
    set: Callable[[int | bytes], None] | None = None   # may raise SdoAbort

    def __post_init__(self) -> None:
        if self.dtype in _INT_TYPES:
            self.size_bits = 8 * _INT_TYPES[self.dtype][0] if self.dtype != BOOL else 1
        elif not self.size_bits:
            self.size_bits = 8 * len(self.value) if isinstance(self.value, bytes) else 8

    def read(self) -> int | bytes:
        return self.get() if self.get is not None else self.value

    def encode(self) -> bytes:
        v = self.read()
        if self.dtype in _INT_TYPES:
            size, signed = _INT_TYPES[self.dtype]
            return int(v).to_bytes(size, "little", signed=signed)  # type: ignore[arg-type]
        return bytes(v)  # type: ignore[arg-type]

    def decode(self, data: bytes) -> int | bytes:
        if self.dtype in _INT_TYPES:
            size, signed = _INT_TYPES[self.dtype]
            if len(data) > size:
                raise SdoAbort(ABORT_TOO_LONG)
            if len(data) < size:
                raise SdoAbort(ABORT_TOO_SHORT)
            return int.from_bytes(data, "little", signed=signed)
        if len(data) * 8 > self.size_bits:
            raise SdoAbort(ABORT_TOO_LONG)
        return bytes(data)

    def write(self, value: int | bytes) -> None:
        if self.set is not None:
            self.set(value)
        else:
            self.value = value


@dataclass
class ObjectDictionary:
    """Entries by (index, subindex); ``state`` tells RW_PREOP entries the AL state."""

    entries: dict[tuple[int, int], Entry] = field(default_factory=dict)
    state: Callable[[], int] = lambda: 2
    names: dict[int, str] = field(default_factory=dict)   # object names (records, arrays)

    def add(self, index: int, subindex: int, entry: Entry) -> Entry:
        self.entries[(index, subindex)] = entry
        return entry

    def entry(self, index: int, subindex: int) -> Entry:
        e = self.entries.get((index, subindex))
        if e is None:
            if not any(k[0] == index for k in self.entries):
                raise SdoAbort(ABORT_NO_OBJECT)
            raise SdoAbort(ABORT_NO_SUBINDEX)
        return e

    def has(self, index: int, subindex: int) -> bool:
        return (index, subindex) in self.entries

    def subindices(self, index: int) -> list[int]:
        return sorted(k[1] for k in self.entries if k[0] == index)

    def indices(self) -> list[int]:
        return sorted({k[0] for k in self.entries})

    def object_name(self, index: int) -> str:
        return self.names.get(index) or self.entry(index, 0).name

    def upload(self, index: int, subindex: int, complete: bool = False) -> bytes:
        if not complete:
            return self.entry(index, subindex).encode()
        subs = self.subindices(index)
        if not subs:
            raise SdoAbort(ABORT_NO_OBJECT)
        out = bytearray()
        start = subindex
        if start == 0 and 0 in subs:
            out += self.entry(index, 0).encode().ljust(2, b"\0")   # SI0 padded to 16 bit
            start = 1
        for s in subs:
            if s >= start:
                out += self.entry(index, s).encode()
        return bytes(out)

    def download(self, index: int, subindex: int, data: bytes, complete: bool = False) -> None:
        if not complete:
            self._write(self.entry(index, subindex), data)
            return
        subs = self.subindices(index)
        if not subs:
            raise SdoAbort(ABORT_NO_OBJECT)
        pos = 0
        count: bytes | None = None
        if subindex == 0 and 0 in subs:
            count = data[0:1]
            pos = 2
            if self.entry(index, 0).access != RO:
                self._write(self.entry(index, 0), b"\0")
        for s in subs:
            if s == 0 or s < subindex or pos >= len(data):
                continue
            e = self.entry(index, s)
            n = max(1, e.size_bits // 8)
            self._write(e, data[pos:pos + n])
            pos += n
        if count is not None and self.entry(index, 0).access != RO:
            self._write(self.entry(index, 0), count)

    def _write(self, e: Entry, data: bytes) -> None:
        if e.access == RO:
            raise SdoAbort(ABORT_READ_ONLY)
        if e.access == RW_PREOP and self.state() not in (1, 2):
            raise SdoAbort(ABORT_DEVICE_STATE)
        e.write(e.decode(data))


class PdoConfig:
    """The PDO mapping objects (0x16xx / 0x1Axx) and assignments (0x1C12 / 0x1C13)."""

    MAX_ENTRIES = 8
    MAX_PDO_BYTES = 0x80

    def __init__(self, od: ObjectDictionary, rx_maps: dict[int, tuple[int, ...]],
                 tx_maps: dict[int, tuple[int, ...]], rx_assign: tuple[int, ...],
                 tx_assign: tuple[int, ...]) -> None:
        self.od = od
        self.maps: dict[int, list[int]] = {}
        self.assign: dict[int, list[int]] = {0x1C12: list(rx_assign), 0x1C13: list(tx_assign)}
        self.counts: dict[int, int] = {}
        self.version = 0   # grows with every change, so users may cache the layout
        self._layouts: dict[str, tuple[int, list[tuple[int, int, int]]]] = {}
        for index, entries in (*rx_maps.items(), *tx_maps.items()):
            self.maps[index] = list(entries) + [0] * (self.MAX_ENTRIES - len(entries))
            self.counts[index] = len(entries)
            od.add(index, 0, Entry(f"PDO 0x{index:04X} entries", U8, RW_PREOP,
                                   get=lambda i=index: self.counts[i],
                                   set=lambda v, i=index: self._set_map_count(i, int(v))))
            for sub in range(1, self.MAX_ENTRIES + 1):
                od.add(index, sub, Entry(f"PDO 0x{index:04X} entry {sub}", U32, RW_PREOP,
                                         get=lambda i=index, s=sub: self.maps[i][s - 1],
                                         set=lambda v, i=index, s=sub: self._set_map(i, s, int(v))))
        for index in (0x1C12, 0x1C13):
            self.counts[index] = len(self.assign[index])
            self.assign[index] += [0] * (4 - len(self.assign[index]))
            od.add(index, 0, Entry(f"PDO assign 0x{index:04X} count", U8, RW_PREOP,
                                   get=lambda i=index: self.counts[i],
                                   set=lambda v, i=index: self._set_assign_count(i, int(v))))
            for sub in range(1, 5):
                od.add(index, sub, Entry(f"PDO assign 0x{index:04X} {sub}", U16, RW_PREOP,
                                         get=lambda i=index, s=sub: self.assign[i][s - 1],
                                         set=lambda v, i=index, s=sub: self._set_assign(i, s,
                                                                                        int(v))))

    @staticmethod
    def _direction(pdo_index: int) -> str:
        return "rx" if pdo_index < 0x1A00 else "tx"

    def _check_entry(self, pdo_index: int, value: int) -> None:
        index, sub, bits = value >> 16, (value >> 8) & 0xFF, value & 0xFF
        if index == 0 and sub == 0:
            if bits % 8:
                raise SdoAbort(ABORT_NOT_MAPPABLE)
            return  # padding
        try:
            e = self.od.entry(index, sub)
        except SdoAbort as exc:
            raise SdoAbort(ABORT_NOT_MAPPABLE) from exc
        if e.pdo != self._direction(pdo_index) or e.size_bits != bits:
            raise SdoAbort(ABORT_NOT_MAPPABLE)

    def _set_map(self, pdo_index: int, sub: int, value: int) -> None:
        if self.counts[pdo_index]:
            raise SdoAbort(ABORT_SI0_NOT_ZERO)
        if value:
            self._check_entry(pdo_index, value)
        self.maps[pdo_index][sub - 1] = value
        self.version += 1

    def _set_map_count(self, pdo_index: int, n: int) -> None:
        if n > self.MAX_ENTRIES:
            raise SdoAbort(ABORT_VALUE_TOO_HIGH)
        entries = self.maps[pdo_index][:n]
        for v in entries:
            if not v:
                raise SdoAbort(ABORT_VALUE_RANGE)
            self._check_entry(pdo_index, v)
        if sum(v & 0xFF for v in entries) > 8 * self.MAX_PDO_BYTES:
            raise SdoAbort(ABORT_PDO_LENGTH)
        self.counts[pdo_index] = n
        self.version += 1

    def _set_assign(self, assign_index: int, sub: int, value: int) -> None:
        if self.counts[assign_index]:
            raise SdoAbort(ABORT_SI0_NOT_ZERO)
        wanted = "rx" if assign_index == 0x1C12 else "tx"
        if value and (value not in self.maps or self._direction(value) != wanted):
            raise SdoAbort(ABORT_VALUE_RANGE)
        self.assign[assign_index][sub - 1] = value
        self.version += 1

    def _set_assign_count(self, assign_index: int, n: int) -> None:
        if n > 4:
            raise SdoAbort(ABORT_VALUE_TOO_HIGH)
        if any(not v for v in self.assign[assign_index][:n]):
            raise SdoAbort(ABORT_VALUE_RANGE)
        self.counts[assign_index] = n
        self.version += 1

    def layout(self, direction: str) -> list[tuple[int, int, int]]:
        """(index, subindex, bits) of the process data, in order, for "rx" or "tx"."""
        cached = self._layouts.get(direction)
        if cached is not None and cached[0] == self.version:
            return cached[1]
        assign = 0x1C12 if direction == "rx" else 0x1C13
        out = []
        for pdo in self.assign[assign][:self.counts[assign]]:
            for v in self.maps[pdo][:self.counts[pdo]]:
                out.append((v >> 16, (v >> 8) & 0xFF, v & 0xFF))
        self._layouts[direction] = (self.version, out)
        return out

    def size_bytes(self, direction: str) -> int:
        return (sum(bits for _i, _s, bits in self.layout(direction)) + 7) // 8


# ---- the SDO server ----------------------------------------------------------------------------
def _mbx(payload: bytes, mtype: int) -> bytes:
    return struct.pack("<HHBB", len(payload), 0, 0, mtype) + payload


def mailbox_error(detail: int) -> bytes:
    return _mbx(struct.pack("<HH", 0x0001, detail), MBX_TYPE_ERROR)


def emergency(error_code: int, error_register: int, data: bytes = b"") -> bytes:
    """A CoE emergency message (slave-initiated)."""
    payload = struct.pack("<HHB", COE_EMERGENCY << 12, error_code, error_register)
    return _mbx(payload + data[:5].ljust(5, b"\0"), MBX_TYPE_COE)


def _sdo(cmd: int, index: int, sub: int, data4: bytes = b"\0\0\0\0", extra: bytes = b"",
         service: int = COE_SDO_RESPONSE) -> bytes:
    payload = struct.pack("<HBHB", service << 12, cmd, index, sub) + data4 + extra
    return _mbx(payload, MBX_TYPE_COE)


def _abort(index: int, sub: int, code: int) -> bytes:
    # An abort travels as an SDO *request* (CoE service 2), whichever side sends it.
    return _sdo(0x80, index, sub, struct.pack("<I", code), service=COE_SDO_REQUEST)


class SdoServer:
    """Answers CoE mailbox messages from an :class:`ObjectDictionary`."""

    def __init__(self, od: ObjectDictionary, mailbox_size: int) -> None:
        self.od = od
        self.mailbox_size = mailbox_size
        self._upload: tuple[int, int, bytes, int] | None = None      # index, sub, rest, toggle
        self._download: tuple[int, int, int, bytearray, int, bool] | None = None

    def handle(self, request: bytes) -> list[bytes]:
        if len(request) < MBX_HEADER_LEN:
            return [mailbox_error(MBX_ERR_SIZE_TOO_SHORT)]
        length, _addr, _chan, mtype = struct.unpack_from("<HHBB", request, 0)
        if mtype & 0x0F != MBX_TYPE_COE:
            return [mailbox_error(MBX_ERR_UNSUPPORTED_PROTOCOL)]
        if length < 2 or MBX_HEADER_LEN + length > len(request):
            return [mailbox_error(MBX_ERR_SYNTAX)]
        body = request[MBX_HEADER_LEN:MBX_HEADER_LEN + length]
        service = struct.unpack_from("<H", body, 0)[0] >> 12
        if service == COE_SDO_INFO:
            return self._info(body)
        if service != COE_SDO_REQUEST:
            return [mailbox_error(MBX_ERR_SERVICE_NOT_SUPPORTED)]
        if len(body) < 3:
            return [mailbox_error(MBX_ERR_SIZE_TOO_SHORT)]
        return [self._sdo_request(body)]

    def _sdo_request(self, body: bytes) -> bytes:
        cmd = body[2]
        ccs = cmd & 0xE0
        if ccs == 0x60:
            return self._upload_segment(cmd)
        if ccs == 0x00:
            return self._download_segment(cmd, body)
        if len(body) < 10:
            return mailbox_error(MBX_ERR_SIZE_TOO_SHORT)
        index, sub = struct.unpack_from("<HB", body, 3)
        complete = bool(cmd & 0x10)
        try:
            if ccs == 0x40:
                return self._upload_init(index, sub, complete)
            if ccs == 0x20:
                return self._download_init(cmd, index, sub, body, complete)
            if ccs == 0x80:
                self._upload = self._download = None
                return _abort(index, sub, ABORT_GENERAL)
            return _abort(index, sub, ABORT_COMMAND)
        except SdoAbort as exc:
            self._upload = self._download = None
            return _abort(index, sub, exc.code)

    # ---- SDO information ------------------------------------------------------------------
    @staticmethod
    def _info_reply(opcode: int, data: bytes, fragments_left: int = 0) -> bytes:
        payload = struct.pack("<HBBH", COE_SDO_INFO << 12, opcode, 0, fragments_left) + data
        return _mbx(payload, MBX_TYPE_COE)

    def _info(self, body: bytes) -> list[bytes]:
        if len(body) < 6:
            return [mailbox_error(MBX_ERR_SIZE_TOO_SHORT)]
        opcode = body[2] & 0x7F
        data = body[6:]
        try:
            if opcode == INFO_ODLIST_REQ:
                return self._info_odlist(data)
            if opcode == INFO_OD_REQ and len(data) >= 2:
                return [self._info_od(struct.unpack_from("<H", data)[0])]
            if opcode == INFO_OE_REQ and len(data) >= 4:
                index, sub, _request = struct.unpack_from("<HBB", data)
                return [self._info_oe(index, sub)]
            raise SdoAbort(ABORT_COMMAND)
        except SdoAbort as exc:
            return [self._info_reply(INFO_ERROR, struct.pack("<I", exc.code))]

    def _info_odlist(self, data: bytes) -> list[bytes]:
        list_type = struct.unpack_from("<H", data)[0] if len(data) >= 2 else 1
        if list_type != 0x0001:
            return [self._info_reply(INFO_ODLIST_RES, struct.pack("<H", list_type))]
        words = [list_type, *self.od.indices()]
        per_frame = (self.mailbox_size - MBX_HEADER_LEN - 6) // 2
        chunks = [words[i:i + per_frame] for i in range(0, len(words), per_frame)]
        return [self._info_reply(INFO_ODLIST_RES, struct.pack(f"<{len(c)}H", *c),
                                 len(chunks) - 1 - k) for k, c in enumerate(chunks)]

    def _info_od(self, index: int) -> bytes:
        subs = self.od.subindices(index)
        if not subs:
            raise SdoAbort(ABORT_NO_OBJECT)
        record = subs != [0]
        first = self.od.entry(index, subs[1] if record and len(subs) > 1 else subs[0])
        name = self.od.object_name(index).encode("ascii", "replace")
        name = name[:self.mailbox_size - MBX_HEADER_LEN - 12]
        data = struct.pack("<HHBB", index, first.dtype, max(subs),
                           OBJECT_RECORD if record else OBJECT_VAR) + name
        return self._info_reply(INFO_OD_RES, data)

    def _info_oe(self, index: int, sub: int) -> bytes:
        e = self.od.entry(index, sub)
        access = _ACCESS_BITS[e.access] | _PDO_BITS[e.pdo]
        name = e.name.encode("ascii", "replace")[:self.mailbox_size - MBX_HEADER_LEN - 16]
        data = struct.pack("<HBBHHH", index, sub, 0, e.dtype, e.size_bits, access) + name
        return self._info_reply(INFO_OE_RES, data)

    # ---- upload ----------------------------------------------------------------------------
    def _upload_init(self, index: int, sub: int, complete: bool) -> bytes:
        self._upload = None
        data = self.od.upload(index, sub, complete)
        if len(data) <= 4 and not complete:
            return _sdo(0x43 | ((4 - len(data)) << 2), index, sub, data.ljust(4, b"\0"))
        capacity = self.mailbox_size - 16
        first, rest = data[:capacity], data[capacity:]
        if rest:
            self._upload = (index, sub, rest, 0x00)
        return _sdo(0x41, index, sub, struct.pack("<I", len(data)), first)

    def _upload_segment(self, cmd: int) -> bytes:
        if self._upload is None:
            return _abort(0, 0, ABORT_COMMAND)
        index, sub, rest, toggle = self._upload
        if cmd & 0x10 != toggle:
            self._upload = None
            return _abort(index, sub, ABORT_TOGGLE)
        capacity = self.mailbox_size - MBX_HEADER_LEN - 3
        chunk, rest = rest[:capacity], rest[capacity:]
        last = not rest
        self._upload = None if last else (index, sub, rest, toggle ^ 0x10)
        scmd = toggle | (0x01 if last else 0x00)
        if len(chunk) < 7:
            scmd |= (7 - len(chunk)) << 1
            chunk = chunk.ljust(7, b"\0")
        payload = struct.pack("<HB", COE_SDO_RESPONSE << 12, scmd) + chunk
        return _mbx(payload, MBX_TYPE_COE)

    # ---- download --------------------------------------------------------------------------
    def _download_init(self, cmd: int, index: int, sub: int, body: bytes,
                       complete: bool) -> bytes:
        self._download = None
        if cmd & 0x02:     # expedited
            if cmd & 0x01:
                n = 4 - ((cmd >> 2) & 0x03)
            else:
                n = max(1, self.od.entry(index, sub).size_bits // 8) if not complete else 4
            self.od.download(index, sub, bytes(body[6:6 + n]), complete)
            return _sdo(0x60, index, sub)
        size = struct.unpack_from("<I", body, 6)[0]
        data = bytearray(body[10:10 + size])
        if len(data) >= size:
            self.od.download(index, sub, bytes(data), complete)
            return _sdo(0x60, index, sub)
        # Check the target exists before accepting the segments.
        if complete:
            if not self.od.subindices(index):
                raise SdoAbort(ABORT_NO_OBJECT)
        else:
            self.od.entry(index, sub)
        self._download = (index, sub, size, data, 0x00, complete)
        return _sdo(0x60, index, sub)

    def _download_segment(self, cmd: int, body: bytes) -> bytes:
        if self._download is None:
            return _abort(0, 0, ABORT_COMMAND)
        index, sub, size, data, toggle, complete = self._download
        if cmd & 0x10 != toggle:
            self._download = None
            return _abort(index, sub, ABORT_TOGGLE)
        seg = body[3:]
        if len(body) == 10:    # minimum segment: 7 bytes, the last n of them unused
            seg = seg[:7 - ((cmd >> 1) & 0x07)]
        data += seg
        reply_cmd = 0x20 | toggle
        if cmd & 0x01:
            self._download = None
            try:
                if len(data) != size:
                    raise SdoAbort(ABORT_TYPE_LENGTH)
                self.od.download(index, sub, bytes(data), complete)
            except SdoAbort as exc:
                return _abort(index, sub, exc.code)
        else:
            self._download = (index, sub, size, data, toggle ^ 0x10, complete)
        payload = struct.pack("<HB", COE_SDO_RESPONSE << 12, reply_cmd) + b"\0" * 7
        return _mbx(payload, MBX_TYPE_COE)
