"""The cell configuration: ``cell.toml`` in the cell folder, what the real EtherCAT cell is.

Owns the file that says how the controller reaches a real ER50 cell: the bus
kind, the network interface, the cycle period, the lost-frame window, the
slaves on the segment with their identities (vendor id, product code,
revision), which slave drives which joint with its encoder counts per motor
turn, gear ratio, direction sign and position offset, and the digital I/O
map (16 inputs and 16 outputs on an I/O slave, their names, and which inputs
are the safety inputs). Reading checks every key and names the file, the
key and the value of each problem (:class:`CellConfigError`). Writing
(mastering, :func:`save_offsets`) is one locked, atomic replace that keeps
the previous file as ``cell.toml.bak``.

The parsed :class:`CellConfig` is frozen and picklable: the composition root
hands it to the motion process, where ``fieldbus.soem`` builds the bus from
it. The simulated cell never reads this file: its gears and encoders are the
robot file's. Defaults for keys a file leaves out are the cell's CoolA8
drives as far as they are known (:data:`DEFAULT_DRIVE`, marked ASSUMPTION).
This module imports only the standard library and ``atomicfile``, so the
fieldbus may import it.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from er50hmi.atomicfile import LockTimeout, atomic_write, file_lock, remove_stale_temps

CELL_FILE = "cell.toml"
BACKUP_SUFFIX = ".bak"
FORMAT = 1
BUS_KINDS = ("sim", "soem")
SLAVE_KINDS = ("drive", "io")
N_JOINTS = 6
IO_BITS = 16
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
UINT32_MAX = 2**32 - 1
MAX_FILE_BYTES = 1 << 20
# The cycle periods the motion worker runs at (the CLI allows 1..8 ms for run, 0.5..20 for
# the HMI); a file outside this is a typo.
CYCLE_MS_RANGE = (0.5, 20.0)
LOST_WINDOW_MS_RANGE = (1.0, 1000.0)
DEFAULT_CYCLE_MS = 2.0
DEFAULT_LOST_WINDOW_MS = 20.0
# Linux interface names are at most 15 bytes (IFNAMSIZ - 1).
IFNAME_MAX = 15

# ASSUMPTION (the CoolA8 ESI file is not at hand): the identities are those of the virtual
# cell (er50hmi/vcell/identity.py, made-up numbers), so that a fresh cell folder runs
# against 'er50hmi vcell'. A real cell's differ: bring-up names what it found ("slave 1
# (A1): product code 0x... found, 0x... configured"); put those into cell.toml.
COOLA8_VENDOR_ID = 0x00E50E50
COOLA8_PRODUCT_CODE = 0x0000A802
COOLA8_REVISION = 0x00010000
# ASSUMPTION: one 16-in / 16-out digital slave (EL1809/EL2809 style), the virtual cell's.
DIO_VENDOR_ID = 0x00E50E50
DIO_PRODUCT_CODE = 0x00001616
DIO_REVISION = 0x00010000
SAFETY_KEYS = ("estop_chain", "enabling_device", "enabling_panic", "mode_key")


class CellConfigError(ValueError):
    """``cell.toml`` cannot be used; the message names the file, the key and the value."""

    def __init__(self, path: str, problems: Sequence[str]) -> None:
        self.path = path
        self.problems = tuple(problems)
        super().__init__("; ".join(f"{path}: {p}" for p in self.problems))


@dataclass(frozen=True)
class SlaveSpec:
    """One slave on the segment, in segment order (position 1 is next to the master)."""

    name: str
    kind: str                   # "drive" (CiA 402, CSP) or "io" (16 DI / 16 DO)
    vendor_id: int
    product_code: int
    revision: int | None = None  # None: any revision is accepted
    dc: bool = True              # SYNC0 at the cycle period (drives with distributed clocks)
    following_error_pdo: bool = True  # drives: map 0x60F4 when the drive accepts it


@dataclass(frozen=True)
class AxisSpec:
    """Which slave drives a joint, and how its counts relate to the axis angle.

    ``raw = offset_counts + direction * axis_deg * gear_ratio * counts_per_rev / 360``:
    the offset is the drive's raw count with the axis at its mechanical zero (an
    absolute encoder: mastering records it).
    """

    joint: int                  # 1..6
    slave: int                  # position of the drive on the segment (1-based)
    counts_per_rev: int
    gear_ratio: float
    direction: int              # +1 or -1
    offset_counts: int = 0

    @property
    def counts_per_deg(self) -> float:
        return self.gear_ratio * self.counts_per_rev / 360.0


@dataclass(frozen=True)
class IoSpec:
    """The digital I/O slave: names per bit (1-based) and the safety inputs."""

    slave: int | None = None               # None: no I/O on this cell
    inputs: tuple[str, ...] = ()           # IO_BITS names ("DI1" ... where unnamed)
    outputs: tuple[str, ...] = ()
    estop_chain: int | None = None         # on (1) while the E-stop chain is closed
    # The three-position enabling device: its contact(s), all on in the middle position
    # (one input, or the two of a two-channel device).
    enabling_device: tuple[int, ...] | None = None
    enabling_panic: int | None = None      # on while pushed through (panic position)
    mode_key: int | None = None            # the mode key switch: on = AUTOMATIC, off = MANUAL

    def safety_inputs(self) -> dict[str, int | tuple[int, ...]]:
        """{safety key: input number(s)} of the configured safety inputs."""
        return {k: getattr(self, k) for k in SAFETY_KEYS if getattr(self, k) is not None}


@dataclass(frozen=True)
class CellConfig:
    """What a real cell is (picklable; handed to the motion process)."""

    bus: str = "soem"
    ifname: str = ""
    cycle_s: float = DEFAULT_CYCLE_MS / 1000.0
    lost_frame_window_s: float = DEFAULT_LOST_WINDOW_MS / 1000.0
    slaves: tuple[SlaveSpec, ...] = ()
    axes: tuple[AxisSpec, ...] = ()       # in joint order J1..J6
    io: IoSpec = IoSpec()
    source: str = ""                      # the file it was read from ("" = the defaults)

    @property
    def offsets(self) -> tuple[int, ...]:
        return tuple(a.offset_counts for a in self.axes)

    def with_offsets(self, offsets: Sequence[int]) -> CellConfig:
        if len(offsets) != len(self.axes):
            raise ValueError(f"{len(offsets)} offsets for {len(self.axes)} axes")
        return replace(self, axes=tuple(replace(a, offset_counts=int(o))
                                        for a, o in zip(self.axes, offsets, strict=True)))

    def slave_label(self, position: int) -> str:
        """'slave 3 (A3)': a slave named as an operator finds it."""
        if 1 <= position <= len(self.slaves):
            return f"slave {position} ({self.slaves[position - 1].name})"
        return f"slave {position}"


def default_io_names(prefix: str) -> tuple[str, ...]:
    return tuple(f"{prefix}{i}" for i in range(1, IO_BITS + 1))


def default_config(gear_ratio: Sequence[float], counts_per_rev: Sequence[int], *,
                   ifname: str = "") -> CellConfig:
    """Six CoolA8 drives (slaves 1..6, J1..J6) and the I/O slave 7, every identity an
    ASSUMPTION; gears and encoders from the robot file; offsets 0 (not mastered)."""
    slaves = tuple(SlaveSpec(f"A{j}", "drive", COOLA8_VENDOR_ID, COOLA8_PRODUCT_CODE,
                             COOLA8_REVISION) for j in range(1, N_JOINTS + 1))
    slaves += (SlaveSpec("DIO", "io", DIO_VENDOR_ID, DIO_PRODUCT_CODE, DIO_REVISION,
                         dc=False, following_error_pdo=False),)
    axes = tuple(AxisSpec(j, j, int(counts_per_rev[j - 1]), float(gear_ratio[j - 1]), 1, 0)
                 for j in range(1, N_JOINTS + 1))
    # The virtual cell's wiring (er50hmi/vcell/identity.py): DI1 E-stop chain, DI2/DI3 the
    # enabling device's middle and panic contacts, DI4 the mode key (on = AUTOMATIC). Only
    # the E-stop chain is mapped by default: a mapped enabling device or mode key gates
    # motion and sets the mode, which a cell without them wired must not have.
    inputs = ("E-stop chain", "enabling device", "enabling panic", "mode key AUTOMATIC",
              *default_io_names("DI")[4:])
    io = IoSpec(7, inputs, default_io_names("DO"), estop_chain=1)
    return CellConfig("soem", ifname, DEFAULT_CYCLE_MS / 1000.0,
                      DEFAULT_LOST_WINDOW_MS / 1000.0, slaves, axes, io, "")


# ---- reading -------------------------------------------------------------------------------
class _Checker:
    """Collects problems as 'key = value: expected ...' sentences."""

    def __init__(self) -> None:
        self.problems: list[str] = []

    def bad(self, key: str, value: object, expected: str) -> None:
        self.problems.append(f"{key} = {_shown(value)}: {expected}")

    def integer(self, key: str, value: object, lo: int, hi: int, what: str = "") -> int | None:
        if isinstance(value, bool) or not isinstance(value, int):
            self.bad(key, value, "expected an integer" + (f" ({what})" if what else ""))
            return None
        if not lo <= value <= hi:
            self.bad(key, value, f"expected {lo}..{hi}" + (f" ({what})" if what else ""))
            return None
        return value

    def number(self, key: str, value: object, lo: float, hi: float, unit: str) -> float | None:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.bad(key, value, "expected a number")
            return None
        if not math.isfinite(value) or not lo <= value <= hi:
            self.bad(key, value, f"expected {lo:g}..{hi:g} {unit}".rstrip())
            return None
        return float(value)

    def string(self, key: str, value: object) -> str | None:
        if not isinstance(value, str):
            self.bad(key, value, "expected a string in quotes")
            return None
        return value

    def boolean(self, key: str, value: object) -> bool | None:
        if not isinstance(value, bool):
            self.bad(key, value, "expected true or false")
            return None
        return value

    def unknown(self, where: str, table: dict[str, Any], known: Sequence[str]) -> None:
        for k in table:
            if k not in known:
                self.problems.append(f"{where}{k}: unknown key (known: {', '.join(known)})")


def _shown(value: object) -> str:
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 0xFFFF:
        return f"{value:#x}"
    text = repr(value)
    return text if len(text) <= 80 else text[:60] + "..."


_TOP = ("format", "bus", "ifname", "cycle_ms", "lost_frame_window_ms", "slaves", "axes", "io")
_SLAVE = ("name", "kind", "vendor_id", "product_code", "revision", "dc", "following_error_pdo")
_AXIS = ("joint", "slave", "counts_per_rev", "gear_ratio", "direction", "offset_counts")
_IO = ("slave", "inputs", "outputs", "safety")


def parse_cell_config(data: bytes, path: str, gear_ratio: Sequence[float],
                      counts_per_rev: Sequence[int]) -> CellConfig:
    """The configuration in ``data`` (the bytes of ``path``); raises
    :class:`CellConfigError` listing every problem. ``gear_ratio`` and
    ``counts_per_rev`` (the robot file's) fill axis keys the file leaves out."""
    if len(data) > MAX_FILE_BYTES:
        raise CellConfigError(path, [f"{len(data):,} bytes: more than a cell file can be"])
    try:
        text = data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        raise CellConfigError(path, [f"not UTF-8 text ({exc.reason} at byte "
                                     f"{exc.start})"]) from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CellConfigError(path, [f"not valid TOML: {exc}"]) from None
    ck = _Checker()
    ck.unknown("", doc, _TOP)
    fmt = doc.get("format", FORMAT)
    if fmt != FORMAT or isinstance(fmt, bool):
        ck.bad("format", fmt, f"expected {FORMAT} (a newer er50hmi wrote this file?)")
    base = default_config(gear_ratio, counts_per_rev)
    bus = ck.string("bus", doc.get("bus", "soem"))
    if bus is not None and bus not in BUS_KINDS:
        ck.bad("bus", bus, f"expected one of {', '.join(BUS_KINDS)}")
        bus = None
    ifname = ck.string("ifname", doc.get("ifname", ""))
    if ifname and (len(ifname.encode()) > IFNAME_MAX or "/" in ifname
                   or any(c.isspace() for c in ifname)):
        ck.bad("ifname", ifname, f"expected a network interface name (at most {IFNAME_MAX} "
                                 "bytes, no '/' or spaces; see 'ip link')")
    cycle = ck.number("cycle_ms", doc.get("cycle_ms", DEFAULT_CYCLE_MS), *CYCLE_MS_RANGE, "ms")
    window = ck.number("lost_frame_window_ms",
                       doc.get("lost_frame_window_ms", DEFAULT_LOST_WINDOW_MS),
                       *LOST_WINDOW_MS_RANGE, "ms")
    if cycle is not None and window is not None and window < cycle:
        ck.bad("lost_frame_window_ms", window, f"expected at least one cycle ({cycle:g} ms)")
    slaves = _parse_slaves(ck, doc.get("slaves"), base)
    axes = _parse_axes(ck, doc.get("axes"), base, slaves)
    io = _parse_io(ck, doc.get("io"), base, slaves)
    if ck.problems:
        raise CellConfigError(path, ck.problems)
    assert bus is not None and ifname is not None and cycle is not None and window is not None
    return CellConfig(bus, ifname, cycle / 1000.0, window / 1000.0, slaves, axes, io, path)


def _table_list(ck: _Checker, key: str, value: object) -> list[dict[str, Any]] | None:
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        ck.bad(key, value, f"expected a list of [[{key}]] tables")
        return None
    return value


def _parse_slaves(ck: _Checker, value: object, base: CellConfig) -> tuple[SlaveSpec, ...]:
    if value is None:
        return base.slaves
    items = _table_list(ck, "slaves", value)
    if items is None:
        return ()
    out: list[SlaveSpec] = []
    names: set[str] = set()
    for n, item in enumerate(items, 1):
        w = f"slaves[{n}]."
        ck.unknown(w, item, _SLAVE)
        name = ck.string(w + "name", item.get("name", f"slave {n}"))
        if name is not None and not (1 <= len(name) <= 64 and name.isprintable()):
            ck.bad(w + "name", name, "expected 1 to 64 printable characters")
        elif name is not None and name in names:
            ck.bad(w + "name", name, "expected a name no other slave has")
        names.add(name or "")
        kind = ck.string(w + "kind", item.get("kind"))
        if kind is not None and kind not in SLAVE_KINDS:
            ck.bad(w + "kind", kind, f"expected one of {', '.join(SLAVE_KINDS)}")
            kind = None
        ids = {}
        for key in ("vendor_id", "product_code"):
            if key not in item:
                ck.problems.append(f"{w}{key}: missing (the slave's identity, e.g. 0x00000002)")
                continue
            ids[key] = ck.integer(w + key, item[key], 0, UINT32_MAX, "32 bits, e.g. 0x1234")
        rev = item.get("revision")
        if rev is not None:
            rev = ck.integer(w + "revision", rev, 0, UINT32_MAX, "32 bits")
        is_drive = kind == "drive"
        dc = ck.boolean(w + "dc", item.get("dc", is_drive))
        fe = ck.boolean(w + "following_error_pdo", item.get("following_error_pdo", is_drive))
        if None in (name, kind, dc, fe, *ids.values()) or len(ids) < 2:
            # A stand-in entry keeps the positions of the slaves after it (the file is
            # refused anyway): one mistake gives one message.
            out.append(SlaveSpec(name or f"slave {n}", kind or "?", 0, 0))
            continue
        out.append(SlaveSpec(str(name), str(kind), int(ids["vendor_id"] or 0),
                             int(ids["product_code"] or 0), rev, bool(dc), bool(fe)))
    if not items:
        ck.bad("slaves", value, "expected at least the six drives")
    return tuple(out)


def _parse_axes(ck: _Checker, value: object, base: CellConfig,
                slaves: tuple[SlaveSpec, ...]) -> tuple[AxisSpec, ...]:
    if value is None:
        value = [{} for _ in range(N_JOINTS)]
    items = _table_list(ck, "axes", value)
    if items is None:
        return ()
    if len(items) != N_JOINTS:
        ck.bad("axes", f"{len(items)} tables", f"expected {N_JOINTS} [[axes]] tables, one "
                                                "per joint J1..J6")
        return ()
    out: list[AxisSpec] = []
    used: dict[int, int] = {}
    for n, item in enumerate(items, 1):
        w = f"axes[{n}]."
        ck.unknown(w, item, _AXIS)
        d = base.axes[n - 1]
        joint = ck.integer(w + "joint", item.get("joint", n), 1, N_JOINTS, "J1..J6")
        if joint is not None and joint != n:
            ck.bad(w + "joint", joint, f"expected {n}: list the axes in joint order J1..J6")
            joint = None
        slave = ck.integer(w + "slave", item.get("slave", d.slave), 1, max(1, len(slaves)),
                           "a position in [[slaves]]")
        if slave is not None and slaves and slave <= len(slaves):
            if slaves[slave - 1].kind not in ("drive", "?"):
                ck.bad(w + "slave", slave, f"expected a drive: slaves[{slave}] is "
                                           f"{slaves[slave - 1].kind!r}")
                slave = None
            elif slave in used:
                ck.bad(w + "slave", slave, f"expected a drive of its own: axes[{used[slave]}] "
                                           "uses it")
                slave = None
            else:
                used[slave] = n
        cpr = ck.integer(w + "counts_per_rev", item.get("counts_per_rev", d.counts_per_rev),
                         1, UINT32_MAX, "encoder counts per motor turn")
        gear = ck.number(w + "gear_ratio", item.get("gear_ratio", d.gear_ratio),
                         1.0, 10_000.0, "(motor turns per axis turn)")
        sign = item.get("direction", d.direction)
        if sign not in (1, -1) or isinstance(sign, bool):
            ck.bad(w + "direction", sign, "expected 1 or -1")
            sign = None
        offset = ck.integer(w + "offset_counts", item.get("offset_counts", d.offset_counts),
                            INT32_MIN, INT32_MAX, "the drive's 32-bit position counts")
        if None in (joint, slave, cpr, gear, sign, offset):
            continue
        out.append(AxisSpec(int(joint or 0), int(slave or 0), int(cpr or 0),
                            float(gear or 0.0), int(sign or 0), int(offset or 0)))
    return tuple(out)


def _io_names(ck: _Checker, key: str, value: object, prefix: str) -> tuple[str, ...]:
    if value is None:
        return default_io_names(prefix)
    if not isinstance(value, list) or len(value) > IO_BITS:
        ck.bad(key, value, f"expected a list of at most {IO_BITS} names")
        return ()
    names = list(default_io_names(prefix))
    seen: dict[str, int] = {}
    for i, name in enumerate(value, 1):
        if not isinstance(name, str) or not (1 <= len(name) <= 64 and name.isprintable()):
            ck.bad(f"{key}[{i}]", name, "expected a name of 1 to 64 printable characters")
            continue
        if name in seen:
            ck.bad(f"{key}[{i}]", name, f"expected a name of its own ({key}[{seen[name]}] "
                                        "has it)")
            continue
        seen[name] = i
        names[i - 1] = name
    return tuple(names)


def _parse_io(ck: _Checker, value: object, base: CellConfig,
              slaves: tuple[SlaveSpec, ...]) -> IoSpec:
    if value is None:
        if base.io.slave is not None and len(slaves) >= base.io.slave and \
                slaves[base.io.slave - 1].kind == "io":
            return base.io
        return IoSpec()
    if not isinstance(value, dict):
        ck.bad("io", value, "expected an [io] table")
        return IoSpec()
    ck.unknown("io.", value, _IO)
    slave = value.get("slave")
    if slave is not None:
        slave = ck.integer("io.slave", slave, 1, max(1, len(slaves)), "a position in [[slaves]]")
        if slave is not None and slave <= len(slaves) and \
                slaves[slave - 1].kind not in ("io", "?"):
            ck.bad("io.slave", slave, f"expected an I/O slave: slaves[{slave}] is "
                                      f"{slaves[slave - 1].kind!r}")
            slave = None
    inputs = _io_names(ck, "io.inputs", value.get("inputs"), "DI")
    outputs = _io_names(ck, "io.outputs", value.get("outputs"), "DO")
    safety = value.get("safety", {})
    bits: dict[str, Any] = dict.fromkeys(SAFETY_KEYS)
    if not isinstance(safety, dict):
        ck.bad("io.safety", safety, "expected an [io.safety] table")
    else:
        ck.unknown("io.safety.", safety, SAFETY_KEYS)
        owner: dict[int, str] = {}

        def one(key: str, value: object) -> int | None:
            bit = ck.integer(key, value, 1, IO_BITS, "an input number")
            if bit is not None and bit in owner:
                ck.bad(key, bit, f"expected an input of its own ({owner[bit]} uses it)")
                return None
            if bit is not None:
                owner[bit] = key
            return bit

        for key in SAFETY_KEYS:
            if key not in safety:
                continue
            value = safety[key]
            where = f"io.safety.{key}"
            if key == "enabling_device":
                if isinstance(value, int) and not isinstance(value, bool):
                    value = [value]
                if not isinstance(value, list) or not 1 <= len(value) <= 2:
                    ck.bad(where, value, "expected one input, or a list of the two inputs of "
                                         "a two-channel device")
                    continue
                got = [one(f"{where}[{i}]", v) for i, v in enumerate(value, 1)]
                bits[key] = None if None in got else tuple(int(b or 0) for b in got)
            else:
                bits[key] = one(where, value)
        if safety.get("enabling_panic") is not None and "enabling_device" not in safety:
            ck.problems.append("io.safety.enabling_panic: needs io.safety.enabling_device as "
                               "well (the device's middle-position contact)")
        if any(v is not None for v in bits.values()) and slave is None:
            ck.problems.append("io.safety: safety inputs need io.slave (the I/O slave)")
    return IoSpec(slave, inputs, outputs, **bits)


def load_cell_config(folder: str | os.PathLike[str], gear_ratio: Sequence[float],
                     counts_per_rev: Sequence[int]) -> CellConfig | None:
    """``cell.toml`` of the cell folder, or None when there is none; raises
    :class:`CellConfigError` when it cannot be used."""
    path = Path(folder) / CELL_FILE
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise CellConfigError(str(path), [f"cannot read: {exc.strerror or exc}"]) from None
    return parse_cell_config(data, str(path), gear_ratio, counts_per_rev)


def peek_cell_file(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """The top-level keys of the folder's ``cell.toml`` as written ({} when there is none
    or it is not TOML); never raises. For defaults only: :func:`load_cell_config` checks."""
    try:
        data = (Path(folder) / CELL_FILE).read_bytes()[:MAX_FILE_BYTES]
        doc = tomllib.loads(data.decode("utf-8").removeprefix("\ufeff"))
    except (OSError, ValueError):
        return {}
    return {k: v for k, v in doc.items() if not isinstance(v, (dict, list))}


# ---- writing -------------------------------------------------------------------------------
def _hex(v: int) -> str:
    return f"0x{v:08X}"


def _toml_str(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def render_cell_config(cfg: CellConfig) -> str:
    """The text of ``cell.toml`` for ``cfg`` (comments say what each key is)."""
    lines = [
        "# The real ER50 cell, for er50hmi --bus soem (docs/fieldbus.md, 'Commissioning').",
        "# Written by er50hmi (mastering rewrites it; the previous file is kept as .bak).",
        f"format = {FORMAT}",
        f"bus = {_toml_str(cfg.bus)}              # soem: EtherCAT through pysoem; sim: the "
        "simulated cell",
        f"ifname = {_toml_str(cfg.ifname)}        # the network interface of the segment "
        "('ip link')",
        f"cycle_ms = {cfg.cycle_s * 1000.0:g}",
        f"lost_frame_window_ms = {cfg.lost_frame_window_s * 1000.0:g}   # misses longer than "
        "this stop the robot",
        "",
        "# The slaves in segment order (position 1 is next to the master).",
    ]
    for s in cfg.slaves:
        lines += ["[[slaves]]", f"name = {_toml_str(s.name)}", f"kind = {_toml_str(s.kind)}",
                  f"vendor_id = {_hex(s.vendor_id)}", f"product_code = {_hex(s.product_code)}"]
        if s.revision is not None:
            lines.append(f"revision = {_hex(s.revision)}")
        lines.append(f"dc = {'true' if s.dc else 'false'}")
        if s.kind == "drive":
            lines.append(f"following_error_pdo = {'true' if s.following_error_pdo else 'false'}")
        lines.append("")
    lines.append("# J1..J6: the drive of each joint; raw = offset_counts + direction * "
                 "axis_deg * gear_ratio * counts_per_rev / 360")
    for a in cfg.axes:
        lines += ["[[axes]]", f"joint = {a.joint}", f"slave = {a.slave}",
                  f"counts_per_rev = {a.counts_per_rev}", f"gear_ratio = {a.gear_ratio!r}",
                  f"direction = {a.direction}", f"offset_counts = {a.offset_counts}", ""]
    io = cfg.io
    if io.slave is not None:
        lines += ["# Digital I/O: names of inputs DI1..DI16 and outputs DO1..DO16.", "[io]",
                  f"slave = {io.slave}",
                  "inputs = [" + ", ".join(map(_toml_str, io.inputs)) + "]",
                  "outputs = [" + ", ".join(map(_toml_str, io.outputs)) + "]", "",
                  "# Safety inputs (input numbers). Software is not a safety function: the "
                  "cell needs its safety controller and the drives' STO.", "[io.safety]"]
        for k, v in io.safety_inputs().items():
            lines.append(f"{k} = [{', '.join(map(str, v))}]" if isinstance(v, tuple)
                         else f"{k} = {v}")
        lines += [f"# {k} = ...   (not mapped)" for k in SAFETY_KEYS
                  if k not in io.safety_inputs()]
        lines.append("")
    return "\n".join(lines)


@dataclass(frozen=True)
class SavedOffsets:
    path: Path
    backup: Path | None        # the previous file, kept; None when there was none
    old: tuple[int, ...]
    new: tuple[int, ...]


def save_config(folder: str | os.PathLike[str], cfg: CellConfig) -> SavedOffsets:
    """Write ``cfg`` as the folder's ``cell.toml``: locked, the previous file's bytes kept
    as ``cell.toml.bak``, the new one replaced atomically. Raises ``OSError`` (the lock
    held too long: :class:`~er50hmi.atomicfile.LockTimeout`)."""
    folder = Path(folder)
    path = folder / CELL_FILE
    folder.mkdir(parents=True, exist_ok=True)
    with file_lock(folder, CELL_FILE):
        remove_stale_temps(folder, CELL_FILE)
        remove_stale_temps(folder, CELL_FILE + BACKUP_SUFFIX)
        backup: Path | None = None
        old: tuple[int, ...] = ()
        try:
            previous = path.read_bytes()
        except FileNotFoundError:
            previous = None
        if previous is not None:
            backup = folder / (CELL_FILE + BACKUP_SUFFIX)
            atomic_write(backup, previous)
            try:
                old = parse_cell_config(previous, str(path),
                                        [a.gear_ratio for a in cfg.axes],
                                        [a.counts_per_rev for a in cfg.axes]).offsets
            except CellConfigError:
                old = ()
        atomic_write(path, render_cell_config(cfg).encode("utf-8"))
    return SavedOffsets(path, backup, old, cfg.offsets)


def offsets_at_zero(cfg: CellConfig, axes_deg: Sequence[float]) -> tuple[int, ...]:
    """The offsets that make the axis angles ``axes_deg`` (read through ``cfg``'s
    present offsets) zero: the raw counts where the axes stand now. Mastering: the
    robot stands at its mechanical zero marks."""
    if len(axes_deg) != len(cfg.axes):
        raise ValueError(f"{len(axes_deg)} axis angles for {len(cfg.axes)} axes")
    out = []
    for a, deg in zip(cfg.axes, axes_deg, strict=True):
        raw = a.offset_counts + a.direction * round(float(deg) * a.counts_per_deg)
        out.append(((raw - INT32_MIN) % 2**32) + INT32_MIN)   # the drive's int32 wraps
    return tuple(out)


def save_offsets(folder: str | os.PathLike[str], cfg: CellConfig,
                 offsets: Sequence[int]) -> SavedOffsets:
    """Mastering's save: ``cfg`` with new offsets written to the folder's ``cell.toml``
    (the previous file kept as ``cell.toml.bak``)."""
    try:
        return save_config(folder, cfg.with_offsets(offsets))
    except LockTimeout:
        raise
    except OSError as exc:
        raise OSError(exc.errno, f"cannot save {Path(folder) / CELL_FILE}: "
                                 f"{exc.strerror or exc}") from None
