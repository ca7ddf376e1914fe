"""EtherCAT frame parsing and building (no network)."""

from __future__ import annotations

import pytest

from er50hmi.vcell import frames as f


def test_build_then_parse_round_trip() -> None:
    frame = f.build_frame([f.DatagramSpec(f.BRD, 0, 0x0000, length=2, index=7),
                           f.DatagramSpec.logical(f.LRW, 0x00012345, 4, b"\x01\x02\x03\x04"),
                           f.DatagramSpec(f.FPWR, 0x1001, 0x0120, b"\x02\x00", wkc=5)])
    assert frame[:6] == f.BROADCAST_MAC and frame[6:12] == f.MASTER_MAC
    assert frame[12:14] == b"\x88\xa4"
    d1, d2, d3 = f.parse_frame(frame)
    assert (d1.command, d1.index, d1.adp, d1.ado, d1.length, d1.more) == (f.BRD, 7, 0, 0, 2, True)
    assert (d2.command, d2.logical_address, d2.data, d2.more) == \
        (f.LRW, 0x00012345, b"\x01\x02\x03\x04", True)
    assert (d3.command, d3.adp, d3.ado, d3.data, d3.wkc, d3.more) == \
        (f.FPWR, 0x1001, 0x0120, b"\x02\x00", 5, False)
    d3.wkc = 9
    assert f.parse_frame(frame)[2].wkc == 9


def test_ethercat_header_length_and_type() -> None:
    frame = f.build_frame([f.DatagramSpec(f.APRD, 0, 0x0130, length=2)])
    header = int.from_bytes(frame[14:16], "little")
    assert header >> 12 == 1
    assert header & 0x7FF == 10 + 2 + 2 == len(frame) - 16


@pytest.mark.parametrize(("mangle", "message"), [
    (lambda b: b[:20], "too short"),
    (lambda b: b[:12] + b"\x08\x00" + b[14:], "EtherType 0x0800"),
    (lambda b: b[:14] + (int.from_bytes(b[14:16], "little") & 0x7FF | 0x2000).to_bytes(
        2, "little") + b[16:], "type 2"),
    (lambda b: b[:-3], "runs past"),
])
def test_malformed_frames_are_named(mangle, message: str) -> None:
    good = f.build_frame([f.DatagramSpec(f.FPRD, 0x1001, 0x0130, length=6)])
    with pytest.raises(f.FrameError, match=message):
        f.parse_frame(bytearray(mangle(bytes(good))))


def test_datagram_data_must_fit_its_length() -> None:
    with pytest.raises(ValueError, match="does not fit"):
        f.build_frame([f.DatagramSpec(f.FPWR, 1, 0, b"\x00" * 4, length=2)])
