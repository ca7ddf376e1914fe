"""EtherCAT frames: parsing and building Ethernet frames of EtherType 0x88A4.

Owns the wire format (ETG.1000.4): the Ethernet header, the EtherCAT header
(11-bit length, type 1 = datagrams) and the datagrams (command, index,
address, length with the "more follows" bit, IRQ, data, working counter).
Datagrams are parsed as views into one mutable bytearray, so the slaves
process a frame in place and the same buffer goes back on the wire.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

ETHERTYPE_ECAT = 0x88A4
ETH_HEADER_LEN = 14
ECAT_HEADER_LEN = 2
DATAGRAM_HEADER_LEN = 10
WKC_LEN = 2
ECAT_TYPE_DATAGRAMS = 1
MORE_FOLLOWS = 0x8000
CIRCULATING = 0x4000
LENGTH_MASK = 0x07FF

# Datagram commands.
NOP, APRD, APWR, APRW, FPRD, FPWR, FPRW, BRD, BWR, BRW, LRD, LWR, LRW, ARMW, FRMW = range(15)
COMMAND_NAMES = ("NOP", "APRD", "APWR", "APRW", "FPRD", "FPWR", "FPRW", "BRD", "BWR", "BRW",
                 "LRD", "LWR", "LRW", "ARMW", "FRMW")

BROADCAST_MAC = b"\xff" * 6
MASTER_MAC = b"\x01\x01\x01\x01\x01\x01"  # SOEM's primary source address

_HDR = struct.Struct("<BBHHHH")  # command, index, ADP, ADO, length+flags, IRQ
_U16 = struct.Struct("<H")


class FrameError(ValueError):
    """A frame that is not a well-formed EtherCAT frame."""


@dataclass
class Datagram:
    """One datagram inside a frame buffer (offsets point into ``buf``)."""

    buf: bytearray
    offset: int       # of the datagram header
    command: int
    index: int
    adp: int
    ado: int
    length: int
    irq: int
    more: bool

    @property
    def data_offset(self) -> int:
        return self.offset + DATAGRAM_HEADER_LEN

    @property
    def wkc_offset(self) -> int:
        return self.offset + DATAGRAM_HEADER_LEN + self.length

    @property
    def logical_address(self) -> int:
        return self.adp | (self.ado << 16)

    @property
    def data(self) -> bytes:
        return bytes(self.buf[self.data_offset:self.wkc_offset])

    @property
    def wkc(self) -> int:
        return _U16.unpack_from(self.buf, self.wkc_offset)[0]

    @wkc.setter
    def wkc(self, value: int) -> None:
        _U16.pack_into(self.buf, self.wkc_offset, value & 0xFFFF)

    def set_adp(self, value: int) -> None:
        """Rewrite the ADP field in the buffer (auto-increment addressing)."""
        self.adp = value & 0xFFFF
        _U16.pack_into(self.buf, self.offset + 2, self.adp)


def parse_frame(buf: bytearray) -> list[Datagram]:
    """The datagrams of an Ethernet frame holding EtherCAT datagrams.

    Raises :class:`FrameError` naming what is wrong (short frame, wrong
    EtherType, wrong EtherCAT type, a datagram running past the frame).
    """
    if len(buf) < ETH_HEADER_LEN + ECAT_HEADER_LEN + DATAGRAM_HEADER_LEN + WKC_LEN:
        raise FrameError(f"frame of {len(buf)} bytes is too short for one datagram")
    ethertype = (buf[12] << 8) | buf[13]
    if ethertype != ETHERTYPE_ECAT:
        raise FrameError(f"EtherType 0x{ethertype:04X} is not EtherCAT (0x88A4)")
    header = _U16.unpack_from(buf, ETH_HEADER_LEN)[0]
    ecat_len = header & LENGTH_MASK
    ecat_type = header >> 12
    if ecat_type != ECAT_TYPE_DATAGRAMS:
        raise FrameError(f"EtherCAT header type {ecat_type} is not 1 (datagrams)")
    end = ETH_HEADER_LEN + ECAT_HEADER_LEN + ecat_len
    if end > len(buf):
        raise FrameError(f"EtherCAT length {ecat_len} runs past the frame of {len(buf)} bytes")
    datagrams: list[Datagram] = []
    pos = ETH_HEADER_LEN + ECAT_HEADER_LEN
    while True:
        if pos + DATAGRAM_HEADER_LEN + WKC_LEN > end:
            raise FrameError(f"datagram {len(datagrams) + 1} at byte {pos} runs past the "
                             f"EtherCAT payload (ends at {end})")
        cmd, idx, adp, ado, lenf, irq = _HDR.unpack_from(buf, pos)
        length = lenf & LENGTH_MASK
        if pos + DATAGRAM_HEADER_LEN + length + WKC_LEN > end:
            raise FrameError(f"datagram {len(datagrams) + 1} ({_name(cmd)}, {length} data "
                             f"bytes) runs past the EtherCAT payload")
        more = bool(lenf & MORE_FOLLOWS)
        datagrams.append(Datagram(buf, pos, cmd, idx, adp, ado, length, irq, more))
        pos += DATAGRAM_HEADER_LEN + length + WKC_LEN
        if not more:
            return datagrams


def _name(cmd: int) -> str:
    return COMMAND_NAMES[cmd] if 0 <= cmd < len(COMMAND_NAMES) else f"command {cmd}"


@dataclass(frozen=True)
class DatagramSpec:
    """A datagram to build (tests and tools; the master side of the wire)."""

    command: int
    adp: int = 0
    ado: int = 0
    data: bytes = b""
    index: int = 0
    length: int | None = None  # default: len(data); reads pass a length and no data
    wkc: int = 0

    @staticmethod
    def logical(command: int, address: int, length: int, data: bytes = b"",
                index: int = 0) -> DatagramSpec:
        return DatagramSpec(command, address & 0xFFFF, address >> 16, data, index, length)


def build_frame(datagrams: list[DatagramSpec], *, src: bytes = MASTER_MAC,
                dst: bytes = BROADCAST_MAC) -> bytearray:
    """An Ethernet frame carrying ``datagrams`` (data zero-padded to their lengths)."""
    if not datagrams:
        raise ValueError("a frame needs at least one datagram")
    body = bytearray()
    for i, d in enumerate(datagrams):
        length = len(d.data) if d.length is None else d.length
        if length > LENGTH_MASK or len(d.data) > length:
            raise ValueError(f"datagram {i + 1}: data of {len(d.data)} bytes does not fit "
                             f"length {length}")
        lenf = length | (MORE_FOLLOWS if i < len(datagrams) - 1 else 0)
        body += _HDR.pack(d.command, d.index, d.adp & 0xFFFF, d.ado & 0xFFFF, lenf, 0)
        body += d.data.ljust(length, b"\0")
        body += _U16.pack(d.wkc)
    if len(body) > LENGTH_MASK:
        raise ValueError(f"EtherCAT payload of {len(body)} bytes exceeds 2047")
    frame = bytearray(dst + src + struct.pack(">H", ETHERTYPE_ECAT))
    frame += _U16.pack(len(body) | (ECAT_TYPE_DATAGRAMS << 12))
    frame += body
    return frame
