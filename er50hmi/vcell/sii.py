"""The SII EEPROM image of a virtual slave (ETG.1000.6 / ETG.2010 layout).

Owns the byte layout a master reads through ESC registers 0x0500-0x050F:
the fixed header (words 0x00-0x3F: PDI configuration with its CRC, identity,
mailbox offsets and sizes, mailbox protocols, EEPROM size) and the
categories from word 0x40 on: strings (10), general (30), FMMU (40), sync
managers (41), TxPDO (50) and RxPDO (51), ended by 0xFFFF.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

from er50hmi.vcell.identity import Identity

CAT_STRINGS = 10
CAT_GENERAL = 30
CAT_FMMU = 40
CAT_SYNCM = 41
CAT_TXPDO = 50
CAT_RXPDO = 51
CAT_END = 0xFFFF

MBX_PROTO_COE = 0x0004
COE_DETAIL_SDO = 0x01
COE_DETAIL_SDO_INFO = 0x02
COE_DETAIL_PDO_ASSIGN = 0x04
COE_DETAIL_PDO_CONFIG = 0x08
COE_DETAIL_SDO_CA = 0x20

FMMU_OUTPUTS = 0x01
FMMU_INPUTS = 0x02
FMMU_MBX_STATE = 0x03

SM_TYPE_MBX_OUT = 1
SM_TYPE_MBX_IN = 2
SM_TYPE_OUTPUTS = 3
SM_TYPE_INPUTS = 4

EEPROM_BYTES = 2048  # 16 kbit


@dataclass(frozen=True)
class SiiSyncManager:
    start: int
    length: int
    control: int
    enable: int
    sm_type: int


@dataclass(frozen=True)
class SiiPdoEntry:
    index: int
    subindex: int
    bits: int
    data_type: int = 0


@dataclass(frozen=True)
class SiiPdo:
    index: int
    sm: int
    entries: tuple[SiiPdoEntry, ...]


@dataclass
class SiiDescription:
    """Everything the image holds; :func:`build_image` lays it out."""

    identity: Identity
    name: str
    group: str = "ER50"
    order: str = ""
    mailbox_out: tuple[int, int] = (0, 0)   # SM0 (offset, size); (0, 0) = no mailbox
    mailbox_in: tuple[int, int] = (0, 0)
    mailbox_protocols: int = 0
    coe_details: int = 0
    sync_managers: tuple[SiiSyncManager, ...] = ()
    fmmus: tuple[int, ...] = ()
    rxpdos: tuple[SiiPdo, ...] = ()
    txpdos: tuple[SiiPdo, ...] = ()
    alias: int = 0
    extra: dict[str, int] = field(default_factory=dict)


def crc8(data: bytes) -> int:
    """The SII header checksum: CRC-8, polynomial x^8+x^2+x+1, initial value 0xFF."""
    crc = 0xFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ 0x07) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc


def _category(cat: int, data: bytes) -> bytes:
    if len(data) % 2:
        data += b"\0"
    return struct.pack("<HH", cat, len(data) // 2) + data


def _pdo_bytes(pdos: tuple[SiiPdo, ...], name_index: int) -> bytes:
    out = bytearray()
    for pdo in pdos:
        out += struct.pack("<HBBBBH", pdo.index, len(pdo.entries), pdo.sm, 0, name_index, 0)
        for e in pdo.entries:
            out += struct.pack("<HBBBBH", e.index, e.subindex, 0, e.data_type, e.bits, 0)
    return bytes(out)


def build_image(d: SiiDescription) -> bytearray:
    """The EEPROM bytes (padded with 0xFF to :data:`EEPROM_BYTES`)."""
    head = bytearray(128)
    # Words 0-6: PDI control/config, sync impulse, PDI config 2, alias, reserved.
    struct.pack_into("<HHHHH", head, 0, 0x0C08, 0x0000, 0x0000, 0x0000, d.alias & 0xFFFF)
    head[14] = crc8(bytes(head[0:14]))
    ident = d.identity
    struct.pack_into("<IIII", head, 0x08 * 2, ident.vendor_id, ident.product_code,
                     ident.revision, ident.serial)
    struct.pack_into("<HHHH", head, 0x18 * 2, d.mailbox_out[0], d.mailbox_out[1],
                     d.mailbox_in[0], d.mailbox_in[1])
    struct.pack_into("<H", head, 0x1C * 2, d.mailbox_protocols)
    struct.pack_into("<HH", head, 0x3E * 2, EEPROM_BYTES * 8 // 1024 - 1, 1)

    strings = [d.name, d.group, d.order or d.name, "RxPDO", "TxPDO"]
    sdata = bytearray([len(strings)])
    for s in strings:
        raw = s.encode("ascii")[:255]
        sdata += bytes([len(raw)]) + raw
    cats = bytearray()
    cats += _category(CAT_STRINGS, bytes(sdata))
    general = bytearray(32)
    general[0] = 2   # group name: string 2
    general[1] = 1   # image name
    general[2] = 3   # order number
    general[3] = 1   # device name: string 1 (SOEM reads string 1 as the name)
    general[5] = d.coe_details
    cats += _category(CAT_GENERAL, bytes(general))
    if d.fmmus:
        cats += _category(CAT_FMMU, bytes(d.fmmus))
    if d.sync_managers:
        smdata = b"".join(struct.pack("<HHBBBB", s.start, s.length, s.control, 0, s.enable,
                                      s.sm_type) for s in d.sync_managers)
        cats += _category(CAT_SYNCM, smdata)
    if d.txpdos:
        cats += _category(CAT_TXPDO, _pdo_bytes(d.txpdos, 5))
    if d.rxpdos:
        cats += _category(CAT_RXPDO, _pdo_bytes(d.rxpdos, 4))
    cats += struct.pack("<H", CAT_END)
    image = head + cats
    if len(image) > EEPROM_BYTES:
        raise ValueError(f"SII image of {len(image)} bytes exceeds the EEPROM ({EEPROM_BYTES})")
    return image + b"\xff" * (EEPROM_BYTES - len(image))


def find_category(image: bytes, cat: int) -> bytes | None:
    """The data of category ``cat`` in ``image`` (None when absent)."""
    pos = 0x80
    while pos + 4 <= len(image):
        c, words = struct.unpack_from("<HH", image, pos)
        if c == CAT_END:
            return None
        if c == cat:
            return bytes(image[pos + 4:pos + 4 + 2 * words])
        pos += 4 + 2 * words
    return None
