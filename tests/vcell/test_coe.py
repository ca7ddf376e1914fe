"""The CoE SDO server of the virtual drive, message by message (no network)."""

from __future__ import annotations

import struct

import pytest

from er50hmi.vcell import coe
from er50hmi.vcell import identity as ids
from er50hmi.vcell.server import VirtualCell

MBX = ids.MBX_SIZE


@pytest.fixture
def drive():
    cell = VirtualCell(1, dio=False)
    app = cell.drives[0]
    app.esc.state = 2   # type: ignore[union-attr]  # PRE-OP: the mapping may change
    return app


def _req(cmd: int, index: int, sub: int, data4: bytes = bytes(4), extra: bytes = b"") -> bytes:
    payload = struct.pack("<HBHB", 2 << 12, cmd, index, sub) + data4 + extra
    return struct.pack("<HHBB", len(payload), 0, 0, 0x03) + payload


def _one(drive, request: bytes) -> tuple[int, int, int, int, bytes]:
    (reply,) = drive.sdo.handle(request)
    length, _a, _c, mtype = struct.unpack_from("<HHBB", reply)
    assert mtype & 0x0F == 0x03
    coe_hdr, cmd, index, sub = struct.unpack_from("<HBHB", reply, 6)
    return coe_hdr >> 12, cmd, index, sub, reply[12:6 + length]


def test_expedited_upload_of_the_identity(drive) -> None:
    service, cmd, index, sub, data = _one(drive, _req(0x40, 0x1018, 1))
    assert (service, cmd, index, sub) == (3, 0x43, 0x1018, 1)
    assert struct.unpack("<I", data[:4])[0] == ids.VENDOR_ID
    service, cmd, _i, _s, data = _one(drive, _req(0x40, 0x1018, 0))
    assert cmd == 0x4F and data[0] == 4                 # one byte: 3 unused


def test_normal_and_segmented_upload(drive) -> None:
    _s, cmd, _i, _sub, data = _one(drive, _req(0x40, 0x1008, 0))
    assert cmd == 0x41 and struct.unpack("<I", data[:4])[0] == len(ids.DRIVE_NAME)
    assert data[4:] == ids.DRIVE_NAME.encode()
    drive.note = bytes(range(200))
    _s, cmd, _i, _sub, data = _one(drive, _req(0x40, 0x2000, 0))
    total = struct.unpack("<I", data[:4])[0]
    got = data[4:]
    assert total == 200 and len(got) == MBX - 16
    toggle = 0
    while True:
        (reply,) = drive.sdo.handle(_req(0x60 | toggle, 0, 0))
        length = struct.unpack_from("<H", reply)[0]
        scmd = reply[8]
        assert scmd & 0xE0 == 0 and scmd & 0x10 == toggle
        seg = reply[9:6 + length]
        if scmd & 1:
            got += seg[:7 - ((scmd >> 1) & 7)] if length == 10 else seg
            break
        got += seg
        toggle ^= 0x10
    assert got == bytes(range(200))


def test_segmented_upload_checks_the_toggle_bit(drive) -> None:
    drive.note = bytes(300)
    _one(drive, _req(0x40, 0x2000, 0))
    _service, cmd, _i, _s, data = _one(drive, _req(0x60 | 0x10, 0, 0))
    assert cmd == 0x80 and struct.unpack("<I", data[:4])[0] == coe.ABORT_TOGGLE


def test_downloads_expedited_and_segmented(drive) -> None:
    _s, cmd, _i, _sub, _d = _one(drive, _req(0x2B, 0x6040, 0, struct.pack("<HH", 0x0F, 0)))
    assert cmd == 0x60 and drive.controlword == 0x0F
    note = bytes(range(65, 65 + 60)) * 3
    first = note[:MBX - 16]
    _s, cmd, _i, _sub, _d = _one(drive, _req(0x21, 0x2000, 0, struct.pack("<I", len(note)),
                                             first))
    assert cmd == 0x60
    rest = note[len(first):]
    seg1, seg2 = rest[:MBX - 9], rest[MBX - 9:]
    payload = struct.pack("<HB", 2 << 12, 0x00) + seg1
    (reply,) = drive.sdo.handle(struct.pack("<HHBB", len(payload), 0, 0, 3) + payload)
    assert reply[8] == 0x20
    payload = struct.pack("<HB", 2 << 12, 0x10 | 0x01) + seg2
    (reply,) = drive.sdo.handle(struct.pack("<HHBB", len(payload), 0, 0, 3) + payload)
    assert reply[8] == 0x30
    assert drive.note == note


@pytest.mark.parametrize(("request_", "code"), [
    (_req(0x40, 0x5000, 0), coe.ABORT_NO_OBJECT),
    (_req(0x40, 0x1018, 9), coe.ABORT_NO_SUBINDEX),
    (_req(0x2B, 0x6041, 0), coe.ABORT_READ_ONLY),
    (_req(0x2F, 0x6040, 0), coe.ABORT_TOO_SHORT),
    (_req(0x23, 0x1600, 1, struct.pack("<I", 0x60640020)), coe.ABORT_SI0_NOT_ZERO),
    (_req(0xE0, 0x6040, 0), coe.ABORT_COMMAND),
])
def test_abort_codes(drive, request_: bytes, code: int) -> None:
    service, cmd, _i, _s, data = _one(drive, request_)
    assert (service, cmd) == (2, 0x80)                  # an abort is an SDO request
    assert struct.unpack("<I", data[:4])[0] == code


def test_mapping_rules_and_the_layout_they_give(drive) -> None:
    od = drive.od
    od.download(0x1A00, 0, b"\x00")
    with pytest.raises(coe.SdoAbort) as exc:            # 0x6040 is not an input
        od.download(0x1A00, 1, struct.pack("<I", 0x60400010))
    assert exc.value.code == coe.ABORT_NOT_MAPPABLE
    with pytest.raises(coe.SdoAbort) as exc:            # wrong size for 0x6064
        od.download(0x1A00, 1, struct.pack("<I", 0x60640010))
    assert exc.value.code == coe.ABORT_NOT_MAPPABLE
    od.download(0x1A00, 1, struct.pack("<I", 0x60410010))
    od.download(0x1A00, 0, b"\x01")
    assert drive.pdo.layout("tx") == [(0x6041, 0, 16)]
    assert drive.pdo.size_bytes("tx") == 2
    drive.esc.state = 4                                 # SAFE-OP: no more changes
    with pytest.raises(coe.SdoAbort) as exc:
        od.download(0x1A00, 0, b"\x00")
    assert exc.value.code == coe.ABORT_DEVICE_STATE


def test_complete_access_upload_and_download(drive) -> None:
    data = drive.od.upload(0x1C12, 0, complete=True)
    assert data[:2] == b"\x01\x00" and struct.unpack("<H", data[2:4])[0] == ids.OD_RXPDO_MAP
    drive.od.download(0x1C12, 0, b"\x01\x00" + struct.pack("<HHHH", 0x1601, 0, 0, 0),
                      complete=True)
    assert drive.pdo.assign[0x1C12][:1] == [0x1601]


def test_non_coe_mailbox_gets_a_mailbox_error(drive) -> None:
    (reply,) = drive.sdo.handle(struct.pack("<HHBB", 2, 0, 0, 0x04) + b"\0\0")   # FoE
    assert reply[5] & 0x0F == 0 and struct.unpack_from("<HH", reply, 6) == (1, 2)


def _info(opcode: int, data: bytes) -> bytes:
    payload = struct.pack("<HBBH", 8 << 12, opcode, 0, 0) + data
    return struct.pack("<HHBB", len(payload), 0, 0, 0x03) + payload


def test_sdo_information_lists_and_describes_objects(drive) -> None:
    (reply,) = drive.sdo.handle(_info(coe.INFO_ODLIST_REQ, struct.pack("<H", 1)))
    length = struct.unpack_from("<H", reply)[0]
    assert reply[8] == coe.INFO_ODLIST_RES and struct.unpack_from("<H", reply, 10)[0] == 0
    words = struct.unpack_from(f"<{(length - 6) // 2}H", reply, 12)
    assert words[0] == 1 and {0x1018, 0x6041, 0x607A} <= set(words[1:])
    (reply,) = drive.sdo.handle(_info(coe.INFO_OE_REQ, struct.pack("<HBB", 0x1018, 1, 7)))
    index, sub, _vi, dtype, bits, access = struct.unpack_from("<HBBHHH", reply, 12)
    assert (index, sub, dtype, bits, access) == (0x1018, 1, coe.U32, 32, 0x0007)
    assert reply[22:6 + struct.unpack_from("<H", reply)[0]] == b"vendor id"
    (reply,) = drive.sdo.handle(_info(coe.INFO_OD_REQ, struct.pack("<H", 0x4444)))
    assert reply[8] == coe.INFO_ERROR
    assert struct.unpack_from("<I", reply, 12)[0] == coe.ABORT_NO_OBJECT
