"""A virtual CiA 402 servo drive on EtherCAT: CoE objects around a SimDrive.

Owns the drive slave's application: its SII description (mailbox, CoE, four
sync managers, the CSP PDOs), its object dictionary (identity, SM types,
PDO mapping and assignment, the CiA 402 objects of the CSP set), the
PRE-OP -> SAFE-OP checks of the sync managers against the PDO mapping the
master configured, and the cycle: the outputs the master wrote through the
FMMU are decoded along the current RxPDO mapping, the shared
:class:`~er50hmi.fieldbus.simdrive.SimDrive` (the same state machine and servo
model as the in-process simulated cell) advances by the time since the last
process-data frame, and the inputs are encoded along the TxPDO mapping.
Faults send a CoE emergency.
"""

from __future__ import annotations

import struct

from er50hmi.fieldbus.bus import MODE_CSP
from er50hmi.fieldbus.cia402 import ERR_COMM_WATCHDOG, ERR_NONE, DriveState
from er50hmi.fieldbus.simdrive import SimDrive, SimDriveParams
from er50hmi.vcell import identity as ids
from er50hmi.vcell.coe import (
    ABORT_VALUE_RANGE,
    I8,
    I32,
    RW,
    RW_PREOP,
    STRUCT_CHARS,
    U8,
    U16,
    U32,
    VISIBLE_STRING,
    Entry,
    ObjectDictionary,
    PdoConfig,
    SdoAbort,
    SdoServer,
    emergency,
)
from er50hmi.vcell.esc import AL_OP, AL_PREOP, AL_SAFEOP, Esc
from er50hmi.vcell.sii import (
    COE_DETAIL_PDO_ASSIGN,
    COE_DETAIL_PDO_CONFIG,
    COE_DETAIL_SDO,
    COE_DETAIL_SDO_CA,
    COE_DETAIL_SDO_INFO,
    FMMU_INPUTS,
    FMMU_MBX_STATE,
    FMMU_OUTPUTS,
    MBX_PROTO_COE,
    SM_TYPE_INPUTS,
    SM_TYPE_MBX_IN,
    SM_TYPE_MBX_OUT,
    SM_TYPE_OUTPUTS,
    SiiDescription,
    SiiPdo,
    SiiPdoEntry,
    SiiSyncManager,
)

AL_INVALID_DC_SYNC = 0x0030
COMMISSIONING_NOTE_INDEX = 0x2000   # a 256-byte read/write string (segmented transfers)
_TYPES = {ids.OD_CONTROLWORD: U16, ids.OD_TARGET_POSITION: I32, ids.OD_MODE_OF_OPERATION: I8,
          ids.OD_STATUSWORD: U16, ids.OD_POSITION_ACTUAL: I32, ids.OD_MODE_DISPLAY: I8,
          ids.OD_ERROR_CODE: U16, ids.OD_FOLLOWING_ERROR: I32}


def drive_sii(identity: ids.Identity = ids.DRIVE_IDENTITY, *,
              complete_access: bool = False) -> SiiDescription:
    """The drive's SII; ``complete_access`` advertises SDO complete access (SOEM then reads
    the PDO configuration with complete-access uploads)."""
    def pdo(index: int, sm: int, entries: tuple[tuple[int, int, int], ...]) -> SiiPdo:
        return SiiPdo(index, sm, tuple(SiiPdoEntry(i, s, b, _TYPES[i]) for i, s, b in entries))

    return SiiDescription(
        identity=identity, name=ids.DRIVE_NAME, order="ER50-VDRIVE",
        mailbox_out=(ids.MBX_OUT_ADDR, ids.MBX_SIZE), mailbox_in=(ids.MBX_IN_ADDR, ids.MBX_SIZE),
        mailbox_protocols=MBX_PROTO_COE,
        coe_details=COE_DETAIL_SDO | COE_DETAIL_SDO_INFO | COE_DETAIL_PDO_ASSIGN
        | COE_DETAIL_PDO_CONFIG
        | (COE_DETAIL_SDO_CA if complete_access else 0),
        sync_managers=(
            SiiSyncManager(ids.MBX_OUT_ADDR, ids.MBX_SIZE, 0x26, 0x01, SM_TYPE_MBX_OUT),
            SiiSyncManager(ids.MBX_IN_ADDR, ids.MBX_SIZE, 0x22, 0x01, SM_TYPE_MBX_IN),
            SiiSyncManager(ids.DRIVE_SM2_ADDR, ids.RXPDO_BYTES, 0x64, 0x01, SM_TYPE_OUTPUTS),
            SiiSyncManager(ids.DRIVE_SM3_ADDR, ids.TXPDO_BYTES, 0x20, 0x01, SM_TYPE_INPUTS),
        ),
        fmmus=(FMMU_OUTPUTS, FMMU_INPUTS, FMMU_MBX_STATE, 0x00),
        rxpdos=(pdo(ids.OD_RXPDO_MAP, 2, ids.CSP_RXPDO),),
        txpdos=(pdo(ids.OD_TXPDO_MAP, 3, ids.CSP_TXPDO),),
    )


class DriveApp:
    """The application of one virtual drive slave (see the module docstring)."""

    def __init__(self, params: SimDriveParams, position_deg: float = 0.0, *,
                 emergencies: bool = True) -> None:
        self.emergencies = emergencies
        self.esc: Esc | None = None
        self._power_up(SimDrive(params, position_deg))

    def _power_up(self, drive: SimDrive) -> None:
        self.drive = drive
        self.controlword = 0
        self.target_position = self.drive.position_actual
        self.mode_of_operation = MODE_CSP
        self.sync_mode = [0, 0]        # 0x1C32:01 / 0x1C33:01
        self.cycle_time_ns = [0, 0]    # 0x1C32:02 / 0x1C33:02
        self.note = b"ER50 virtual drive"
        self._fault_reported = False
        self.cycles = 0
        self.od = ObjectDictionary()
        self._build_od()
        self.pdo = PdoConfig(self.od, {ids.OD_RXPDO_MAP: ids.CSP_RXPDO_ENTRIES, 0x1601: ()},
                             {ids.OD_TXPDO_MAP: ids.CSP_TXPDO_ENTRIES, 0x1A01: ()},
                             (ids.OD_RXPDO_MAP,), (ids.OD_TXPDO_MAP,))
        self.sdo = SdoServer(self.od, ids.MBX_SIZE)
        self._codecs: dict[str, tuple[int, struct.Struct, list[Entry]]] = {}

    def attach(self, esc: Esc) -> None:
        self.esc = esc
        self.od.state = lambda: esc.state

    def power_cycle(self, esc: Esc) -> None:
        # The absolute encoder keeps the axis position; everything else starts afresh
        # (power state, fault latch, PDO configuration, the last outputs).
        self._power_up(SimDrive(self.drive.params, self.drive.position_deg))
        self.attach(esc)

    # ---- object dictionary -------------------------------------------------------------
    def _identity(self) -> ids.Identity:
        assert self.esc is not None
        return self.esc.sii.identity

    def _build_od(self) -> None:
        od = self.od
        d = self.drive
        od.names.update({0x1018: "identity", 0x1C00: "sync manager types",
                         0x1C12: "RxPDO assign", 0x1C13: "TxPDO assign",
                         0x1C32: "SM output parameter", 0x1C33: "SM input parameter",
                         0x1600: "RxPDO mapping", 0x1601: "RxPDO mapping 2",
                         0x1A00: "TxPDO mapping", 0x1A01: "TxPDO mapping 2"})
        od.add(0x1000, 0, Entry("device type", U32, value=ids.DRIVE_DEVICE_TYPE))
        od.add(0x1001, 0, Entry("error register", U8,
                                get=lambda: 0x01 if d.error_code and d.state in (
                                    DriveState.FAULT, DriveState.FAULT_REACTION_ACTIVE) else 0))
        od.add(0x1008, 0, Entry("device name", VISIBLE_STRING, value=ids.DRIVE_NAME.encode()))
        od.add(0x1009, 0, Entry("hardware version", VISIBLE_STRING, value=b"virtual"))
        od.add(0x100A, 0, Entry("software version", VISIBLE_STRING, value=b"er50hmi vcell 1"))
        od.add(0x1018, 0, Entry("identity: entries", U8, value=4))
        od.add(0x1018, 1, Entry("vendor id", U32, get=lambda: self._identity().vendor_id))
        od.add(0x1018, 2, Entry("product code", U32, get=lambda: self._identity().product_code))
        od.add(0x1018, 3, Entry("revision", U32, get=lambda: self._identity().revision))
        od.add(0x1018, 4, Entry("serial number", U32, get=lambda: self._identity().serial))
        od.add(0x1C00, 0, Entry("SM types: entries", U8, value=4))
        for sm, sm_type in enumerate((1, 2, 3, 4), start=1):
            od.add(0x1C00, sm, Entry(f"SM{sm - 1} type", U8, value=sm_type))
        for k, index in enumerate((0x1C32, 0x1C33)):
            od.add(index, 0, Entry("SM parameters: entries", U8, value=4))
            od.add(index, 1, Entry("sync mode", U16, RW_PREOP, get=lambda k=k: self.sync_mode[k],
                                   set=lambda v, k=k: self._set_sync_mode(k, int(v))))
            od.add(index, 2, Entry("cycle time (ns)", U32, RW_PREOP,
                                   get=lambda k=k: self.cycle_time_ns[k],
                                   set=lambda v, k=k: self.cycle_time_ns.__setitem__(k, int(v))))
            od.add(index, 3, Entry("shift time (ns)", U32, value=0))
            od.add(index, 4, Entry("sync modes supported", U16, value=0x0007))
        od.add(ids.OD_ERROR_CODE, 0, Entry("error code", U16, pdo="tx", get=lambda: d.error_code))
        od.add(ids.OD_CONTROLWORD, 0, Entry(
            "controlword", U16, RW, "rx", get=lambda: self.controlword,
            set=lambda v: setattr(self, "controlword", int(v))))
        od.add(ids.OD_STATUSWORD, 0, Entry("statusword", U16, pdo="tx", get=lambda: d.statusword))
        od.add(ids.OD_MODE_OF_OPERATION, 0, Entry(
            "modes of operation", I8, RW, "rx", get=lambda: self.mode_of_operation,
            set=lambda v: setattr(self, "mode_of_operation", int(v))))
        od.add(ids.OD_MODE_DISPLAY, 0, Entry("modes of operation display", I8, pdo="tx",
                                             get=lambda: d.mode_display))
        od.add(ids.OD_POSITION_ACTUAL, 0, Entry("position actual value", I32, pdo="tx",
                                                get=lambda: _i32(d.position_actual)))
        od.add(ids.OD_TARGET_POSITION, 0, Entry(
            "target position", I32, RW, "rx", get=lambda: self.target_position,
            set=lambda v: setattr(self, "target_position", int(v))))
        od.add(ids.OD_FOLLOWING_ERROR, 0, Entry(
            "following error actual value", I32, pdo="tx",
            get=lambda: _i32(round(d.following_error_deg * d.params.counts_per_deg))))
        od.add(0x6502, 0, Entry("supported drive modes", U32, value=1 << (MODE_CSP - 1)))
        od.add(COMMISSIONING_NOTE_INDEX, 0, Entry(
            "commissioning note", VISIBLE_STRING, RW, size_bits=8 * 256,
            get=lambda: self.note, set=lambda v: setattr(self, "note", bytes(v))))

    def _set_sync_mode(self, k: int, value: int) -> None:
        if value not in (0, 1, 2):
            raise SdoAbort(ABORT_VALUE_RANGE)
        self.sync_mode[k] = value

    # ---- SlaveApp ------------------------------------------------------------------------
    def mailbox(self, esc: Esc, request: bytes) -> list[bytes]:
        return self.sdo.handle(request)

    def check_transition(self, esc: Esc, current: int, requested: int) -> int:
        if current == AL_PREOP and requested == AL_SAFEOP:
            for direction, sm_type, code, want_ctrl in (
                    ("rx", SM_TYPE_OUTPUTS, ids.AL_INVALID_OUTPUT_CONFIG, 0x04),
                    ("tx", SM_TYPE_INPUTS, ids.AL_INVALID_INPUT_CONFIG, 0x00)):
                size = self.pdo.size_bytes(direction)
                n = 2 if sm_type == SM_TYPE_OUTPUTS else 3
                start, length, control, _act = esc.sm(n)
                expected_start = esc.sii.sync_managers[n].start
                if size and not (esc.sm_enabled(n) and length == size
                                 and start == expected_start and control & 0x0C == want_ctrl):
                    return code
            if self.sync_mode[0] == 2 and not esc.sync0_active:
                return AL_INVALID_DC_SYNC
        return 0

    def state_changed(self, esc: Esc, previous: int, state: int) -> None:
        if previous == AL_OP and state != AL_OP:
            # Without valid outputs the drive switches its power stage off at once (the
            # brake holds the axis) rather than keep following the last target.
            self.drive.step(0, self.mode_of_operation, self.target_position, 0.001)
            self._report_fault(esc)
        if state in (AL_SAFEOP, AL_OP):
            self._publish(esc)

    def watchdog_expired(self, esc: Esc) -> None:
        # The drive sees its process data stop: the communication watchdog fault.
        self.drive.inject_fault(ERR_COMM_WATCHDOG)

    def cycle(self, esc: Esc, dt_s: float) -> None:
        if esc.state == AL_OP:
            self._take_outputs(esc)
            cw = self.controlword
        else:
            cw = 0  # outputs are not valid outside OP: the drive holds, powered down
        self.drive.step(cw, self.mode_of_operation, self.target_position, dt_s)
        self.cycles += 1
        self._publish(esc)
        self._report_fault(esc)

    def _codec(self, direction: str) -> tuple[struct.Struct, list[Entry]]:
        """The struct and the entries of the current mapping (rebuilt when it changes)."""
        cached = self._codecs.get(direction)
        if cached is not None and cached[0] == self.pdo.version:
            return cached[1], cached[2]
        fmt = "<"
        entries: list[Entry] = []
        for index, sub, bits in self.pdo.layout(direction):
            if index == 0:
                fmt += f"{bits // 8}x"   # padding
                continue
            e = self.od.entry(index, sub)
            fmt += STRUCT_CHARS[e.dtype]
            entries.append(e)
        codec = struct.Struct(fmt)
        self._codecs[direction] = (self.pdo.version, codec, entries)
        return codec, entries

    def _take_outputs(self, esc: Esc) -> None:
        buf = esc.sm_buffer(SM_TYPE_OUTPUTS)
        if buf is None:
            return
        codec, entries = self._codec("rx")
        if codec.size > buf[1]:
            return
        for e, v in zip(entries, codec.unpack_from(esc.mem, buf[0]), strict=True):
            e.write(v)

    def _publish(self, esc: Esc) -> None:
        buf = esc.sm_buffer(SM_TYPE_INPUTS)
        if buf is None:
            return
        codec, entries = self._codec("tx")
        if codec.size <= buf[1]:
            codec.pack_into(esc.mem, buf[0], *[e.read() for e in entries])

    def _report_fault(self, esc: Esc) -> None:
        faulted = self.drive.state in (DriveState.FAULT_REACTION_ACTIVE, DriveState.FAULT)
        if faulted and not self._fault_reported:
            self._fault_reported = True
            if self.emergencies:
                esc.post_mailbox(emergency(self.drive.error_code, 0x01))
        elif not faulted and self._fault_reported:
            self._fault_reported = False
            if self.emergencies and self.drive.error_code == ERR_NONE:
                esc.post_mailbox(emergency(ERR_NONE, 0x00))


def _i32(v: int) -> int:
    return max(-0x80000000, min(0x7FFFFFFF, int(v)))


__all__ = ["DriveApp", "drive_sii"]
