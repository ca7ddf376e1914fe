"""Addressing, working counters and registers of the virtual segment, frame by frame
(in process, no network): what SOEM relies on during ecx_config_init/config_map."""

from __future__ import annotations

import struct

from er50hmi.vcell import frames as f
from er50hmi.vcell import identity as ids
from er50hmi.vcell.esc import AL_INIT, AL_OP, AL_PREOP, AL_SAFEOP
from er50hmi.vcell.server import VirtualCell
from tests.vcell.conftest import xfer

N = 7
D = f.DatagramSpec


def _u16(v: int) -> bytes:
    return struct.pack("<H", v)


def _address_all(cell: VirtualCell) -> None:
    for i in range(N):
        (d,) = xfer(cell, D(f.APWR, (-i) & 0xFFFF, 0x0010, _u16(0x1001 + i)))
        assert d.wkc == 1


def test_brd_counts_the_slaves_and_ors_their_data(cell: VirtualCell) -> None:
    (d,) = xfer(cell, D(f.BRD, 0, 0x0000, length=2))
    assert d.wkc == N
    assert d.data == b"\x11\x00"                     # ESC type of every slave
    assert d.adp == N                                # each slave incremented ADP
    (d,) = xfer(cell, D(f.BRD, 0, 0x0130, length=2))
    assert struct.unpack("<H", d.data)[0] == AL_INIT


def test_auto_increment_and_configured_addresses(cell: VirtualCell) -> None:
    _address_all(cell)
    for i in range(N):
        (d,) = xfer(cell, D(f.APRD, (-i) & 0xFFFF, 0x0010, length=2))
        assert (d.wkc, struct.unpack("<H", d.data)[0]) == (1, 0x1001 + i)
    (d,) = xfer(cell, D(f.FPRD, 0x1003, 0x0010, length=2))
    assert (d.wkc, d.data) == (1, _u16(0x1003))
    (d,) = xfer(cell, D(f.FPRD, 0x2000, 0x0010, length=2))
    assert d.wkc == 0                                # nobody has that address
    (d,) = xfer(cell, D(f.APRD, (-N) & 0xFFFF, 0x0010, length=2))
    assert d.wkc == 0                                # one past the last slave


def test_read_write_commands_count_three_and_return_the_old_value(cell: VirtualCell) -> None:
    _address_all(cell)
    (d,) = xfer(cell, D(f.FPRW, 0x1002, 0x0010, _u16(0x2222)))
    assert (d.wkc, d.data) == (3, _u16(0x1002))
    (d,) = xfer(cell, D(f.FPRD, 0x2222, 0x0010, length=2))
    assert d.wkc == 1
    (d,) = xfer(cell, D(f.BWR, 0, 0x0300, bytes(8)))
    assert d.wkc == N
    (d,) = xfer(cell, D(f.FPWR, 0x1001, 0x0000, b"\x99"))
    assert d.wkc == 1                                 # read-only register: counted, ignored
    (d,) = xfer(cell, D(f.FPRD, 0x1001, 0x0000, length=1))
    assert d.data == b"\x11"


def test_frmw_reads_the_reference_clock_and_writes_the_others(cell: VirtualCell) -> None:
    _address_all(cell)
    (d,) = xfer(cell, D(f.FRMW, 0x1001, 0x0910, length=8))
    # The first drive reads (1), the five other drives and the DIO write (6).
    assert d.wkc == 1 + 6
    assert struct.unpack("<Q", d.data)[0] > 0
    (d,) = xfer(cell, D(f.ARMW, 0, 0x0910, length=8))
    assert d.wkc == N


def test_dc_port_times_latch_in_wiring_order(cell: VirtualCell) -> None:
    _address_all(cell)
    xfer(cell, D(f.BWR, 0, 0x0900, bytes(4)))
    t = []
    for i in range(6):
        (d,) = xfer(cell, D(f.FPRD, 0x1001 + i, 0x0900, length=8))
        t.append(struct.unpack("<II", d.data))
    for i in range(6):
        assert t[i][1] > t[i][0]                       # port 1: the frame came back later
    for i in range(5):                                 # ... sooner the further down
        assert t[i][1] - t[i][0] > t[i + 1][1] - t[i + 1][0]
    (d,) = xfer(cell, D(f.FPRD, 0x1001, 0x0008, length=2))
    assert struct.unpack("<H", d.data)[0] & 0x0004    # DC supported
    (d,) = xfer(cell, D(f.FPRD, 0x1007, 0x0008, length=2))
    assert not struct.unpack("<H", d.data)[0] & 0x0004   # the DIO has none


def _eeprom_read(cell: VirtualCell, station: int, word: int) -> bytes:
    (d,) = xfer(cell, D(f.FPWR, station, 0x0502, struct.pack("<HIH", 0x0100, word, 0)[:6]))
    assert d.wkc == 1
    (d,) = xfer(cell, D(f.FPRD, station, 0x0502, length=2))
    status = struct.unpack("<H", d.data)[0]
    assert status & 0x8000 == 0 and status & 0x0040   # not busy, reads 8 bytes
    (d,) = xfer(cell, D(f.FPRD, station, 0x0508, length=8))
    return d.data


def test_sii_identity_through_the_eeprom_registers(cell: VirtualCell) -> None:
    _address_all(cell)
    vendor, product = struct.unpack("<II", _eeprom_read(cell, 0x1001, 0x0008))
    assert (vendor, product) == (ids.VENDOR_ID, ids.DRIVE_PRODUCT_CODE)
    vendor, product = struct.unpack("<II", _eeprom_read(cell, 0x1007, 0x0008))
    assert (vendor, product) == (ids.VENDOR_ID, ids.DIO_PRODUCT_CODE)
    rx_off, rx_size, tx_off, tx_size = struct.unpack("<HHHH", _eeprom_read(cell, 0x1001, 0x18))
    assert (rx_off, rx_size, tx_off, tx_size) == (ids.MBX_OUT_ADDR, ids.MBX_SIZE,
                                                  ids.MBX_IN_ADDR, ids.MBX_SIZE)
    cell.command({"cmd": "set_identity", "position": 2, "revision": 0x42})
    assert struct.unpack("<I", _eeprom_read(cell, 0x1003, 0x000C)[:4])[0] == 0x42


def _al(cell: VirtualCell, station: int, request: int) -> tuple[int, int]:
    xfer(cell, D(f.FPWR, station, 0x0120, _u16(request)))
    (d,) = xfer(cell, D(f.FPRD, station, 0x0130, length=6))
    status, _reserved, code = struct.unpack("<HHH", d.data)
    return status, code


def _mailbox_sms(cell: VirtualCell, station: int) -> None:
    sm = struct.pack("<HHBBBB", ids.MBX_OUT_ADDR, ids.MBX_SIZE, 0x26, 0, 1, 0)
    sm += struct.pack("<HHBBBB", ids.MBX_IN_ADDR, ids.MBX_SIZE, 0x22, 0, 1, 0)
    xfer(cell, D(f.FPWR, station, 0x0800, sm))


def test_al_state_machine_checks_and_status_codes(cell: VirtualCell) -> None:
    _address_all(cell)
    assert _al(cell, 0x1001, AL_OP) == (AL_INIT | 0x10, ids.AL_INVALID_STATE_CHANGE)
    assert _al(cell, 0x1001, AL_PREOP) == (AL_INIT | 0x10, ids.AL_INVALID_STATE_CHANGE)
    # The error must be acknowledged; without mailbox SMs PRE-OP is refused.
    assert _al(cell, 0x1001, AL_PREOP | 0x10) == (AL_INIT | 0x10, ids.AL_INVALID_MAILBOX_CONFIG)
    _mailbox_sms(cell, 0x1001)
    assert _al(cell, 0x1001, AL_PREOP | 0x10) == (AL_PREOP, 0)
    # SAFE-OP needs SM2/SM3 programmed to the PDO sizes.
    assert _al(cell, 0x1001, AL_SAFEOP) == (AL_PREOP | 0x10, ids.AL_INVALID_OUTPUT_CONFIG)
    sm2 = struct.pack("<HHBBBB", ids.DRIVE_SM2_ADDR, ids.RXPDO_BYTES, 0x64, 0, 1, 0)
    sm3 = struct.pack("<HHBBBB", ids.DRIVE_SM3_ADDR, ids.TXPDO_BYTES + 1, 0x20, 0, 1, 0)
    xfer(cell, D(f.FPWR, 0x1001, 0x0810, sm2 + sm3))
    assert _al(cell, 0x1001, AL_SAFEOP | 0x10) == (AL_PREOP | 0x10, ids.AL_INVALID_INPUT_CONFIG)
    sm3 = struct.pack("<HHBBBB", ids.DRIVE_SM3_ADDR, ids.TXPDO_BYTES, 0x20, 0, 1, 0)
    xfer(cell, D(f.FPWR, 0x1001, 0x0818, sm3))
    assert _al(cell, 0x1001, AL_SAFEOP | 0x10) == (AL_SAFEOP, 0)
    assert _al(cell, 0x1001, AL_OP) == (AL_OP, 0)
    assert _al(cell, 0x1001, 0x03) == (AL_OP | 0x10, ids.AL_BOOTSTRAP_NOT_SUPPORTED)
    assert _al(cell, 0x1001, AL_INIT | 0x10) == (AL_INIT, 0)


def test_lrw_through_fmmus_counts_reads_and_writes(cell: VirtualCell) -> None:
    """The DIO terminal mapped by hand: outputs at logical 0x100, inputs at 0x102."""
    _address_all(cell)
    dio = 0x1007
    sms = struct.pack("<HHBBBB", ids.DIO_SM0_ADDR, 2, 0x44, 0, 1, 0)
    sms += struct.pack("<HHBBBB", ids.DIO_SM1_ADDR, 2, 0x00, 0, 1, 0)
    xfer(cell, D(f.FPWR, dio, 0x0800, sms))
    fmmu_out = struct.pack("<IHBBHBBBxxx", 0x100, 2, 0, 7, ids.DIO_SM0_ADDR, 0, 2, 1)
    fmmu_in = struct.pack("<IHBBHBBBxxx", 0x102, 2, 0, 7, ids.DIO_SM1_ADDR, 0, 1, 1)
    xfer(cell, D(f.FPWR, dio, 0x0600, fmmu_out + fmmu_in))
    (d,) = xfer(cell, D.logical(f.LRW, 0x100, 4, b"\x05\x01\x00\x00"))
    assert d.wkc == 0                                  # INIT: the process-data SMs are off
    for state in (AL_PREOP, AL_SAFEOP, AL_OP):
        assert _al(cell, dio, state) == (state, 0)
    cell.dio.set_input(7, True)                        # type: ignore[union-attr]
    xfer(cell, D.logical(f.LRW, 0x100, 4, b"\x05\x01\x00\x00"))
    (d,) = xfer(cell, D.logical(f.LRW, 0x100, 4, b"\x05\x01\x00\x00"))
    assert d.wkc == 3                                  # written (2) + read (1)
    assert struct.unpack("<H", d.data[2:])[0] == ids.DEFAULT_DI | 0x80
    assert cell.dio.outputs == 0x0105                  # type: ignore[union-attr]
    (d,) = xfer(cell, D.logical(f.LRD, 0x102, 2))
    assert d.wkc == 1
    (d,) = xfer(cell, D.logical(f.LWR, 0x100, 2, b"\x00\x00"))
    assert d.wkc == 1
    (d,) = xfer(cell, D.logical(f.LRD, 0x200, 2))
    assert d.wkc == 0                                  # nothing mapped there


def test_lost_frames_and_link_drop(cell: VirtualCell) -> None:
    cell.command({"cmd": "drop_frames", "count": 2})
    frame = f.build_frame([D(f.BRD, 0, 0, length=2)])
    assert cell.handle(bytearray(frame)) is None
    assert cell.handle(bytearray(frame)) is None
    assert cell.handle(bytearray(frame)) is not None
    cell.command({"cmd": "link", "up": False})
    assert cell.handle(bytearray(frame)) is None
    cell.command({"cmd": "link", "up": True})
    reply = cell.handle(bytearray(frame))
    assert reply is not None and reply[6] & 0x02       # marked as processed


def test_bit_oriented_fmmu_maps_single_bits(cell: VirtualCell) -> None:
    """DI 0..3 of the DIO mapped onto bits 4..7 of logical byte 0x200."""
    _address_all(cell)
    dio = 0x1007
    sms = struct.pack("<HHBBBB", ids.DIO_SM0_ADDR, 2, 0x44, 0, 1, 0)
    sms += struct.pack("<HHBBBB", ids.DIO_SM1_ADDR, 2, 0x00, 0, 1, 0)
    xfer(cell, D(f.FPWR, dio, 0x0800, sms))
    fmmu = struct.pack("<IHBBHBBBxxx", 0x200, 1, 4, 7, ids.DIO_SM1_ADDR, 0, 1, 1)
    xfer(cell, D(f.FPWR, dio, 0x0600, fmmu))
    for state in (AL_PREOP, AL_SAFEOP):
        assert _al(cell, dio, state) == (state, 0)
    cell.dio.set_inputs(0b1111_0101)                   # type: ignore[union-attr]
    (d,) = xfer(cell, D.logical(f.LRD, 0x200, 1, b"\x0a"))
    assert d.wkc == 1
    assert d.data == bytes([0x50 | 0x0A])              # bits 0..3 of the frame untouched
