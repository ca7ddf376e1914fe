"""The robot description file: loading and validating ``resources/robots/*.toml``.

Owns the schema of the robot file and turns it into an immutable
:class:`RobotModel`. Every problem is reported as one :class:`RobotFileError`
whose message names the file, the key and the offending value; nothing in the
kinematic table has a silent default, and no input (wrong types, nesting of
any depth, huge numbers or lists, unknown keys) ends in anything else.

:data:`SCHEMA` is the one table of every key the loader reads, with its type
and its bounds, each bound with the reason for it. Checks that relate two
keys (joint ranges, home, singularity bands, drive counts, the arm's
structure) follow in :func:`load_robot_model`.
"""

from __future__ import annotations

import math
import os
import re
import reprlib
import stat
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from er50hmi.paths import default_robot_file

DOF = 6
CONVENTIONS = ("zyz", "ZYX", "XYZ", "xyz")
# A robot file is a few kB; a bigger file is not one (and is not read into memory).
MAX_FILE_BYTES = 1_000_000
# CiA 402 target / actual position (0x607A / 0x6064) are INT32 counts.
INT32_MAX = 2**31 - 1
# A nonzero coupling ratio smaller than this is no wrist gear stage anyone
# builds (1000:1); it is a typo of a real ratio (ER50: 1/68, 1/61) or of 0.
MIN_COUPLING = 1e-3


class RobotFileError(ValueError):
    """A robot file that cannot be used; the message names file, key and value."""


@dataclass(frozen=True)
class DHRow:
    d_mm: float
    a_mm: float
    alpha_deg: float
    theta_offset_deg: float


@dataclass(frozen=True)
class SingularityThresholds:
    wrist_stop_deg: float
    wrist_warn_deg: float
    elbow_stop_deg: float
    elbow_warn_deg: float
    shoulder_stop_mm: float
    shoulder_warn_mm: float


@dataclass(frozen=True)
class CartesianLimits:
    max_tcp_speed_mm_s: float
    max_tcp_accel_mm_s2: float
    max_tcp_jerk_mm_s3: float
    max_orient_speed_deg_s: float
    max_orient_accel_deg_s2: float
    max_orient_jerk_deg_s3: float


@dataclass(frozen=True)
class RobotModel:
    """Everything the robot file says, validated; angles in degrees."""

    source: str
    name: str
    dh: tuple[DHRow, ...]
    min_deg: tuple[float, ...]
    max_deg: tuple[float, ...]
    max_speed_deg_s: tuple[float, ...]
    max_accel_deg_s2: tuple[float, ...]
    max_jerk_deg_s3: tuple[float, ...]
    home_deg: tuple[float, ...]
    ratio_4_to_5: float
    ratio_4_to_6: float
    ratio_5_to_6: float
    gear_ratio: tuple[float, ...]
    encoder_counts_per_rev: tuple[int, ...]
    following_error_limit_deg: tuple[float, ...]
    position_gain_per_s: tuple[float, ...]
    velocity_feedforward: tuple[float, ...]
    convention: str
    tool_name: str
    tool_pose: tuple[float, ...]
    singularity: SingularityThresholds
    cartesian: CartesianLimits
    manual_tcp_speed_max_mm_s: float


# ---- the schema ---------------------------------------------------------------------

@dataclass(frozen=True)
class Bound:
    """An inclusive range for a number (``lo`` excluded when ``above``)."""

    lo: float
    hi: float
    unit: str
    why: str
    above: bool = False     # the value must be > lo, not >= lo
    whole: bool = False     # an integer (TOML 1048576, not 1048576.0)

    def admits(self, value: float) -> bool:
        low_ok = value > self.lo if self.above else value >= self.lo
        return low_ok and value <= self.hi

    def describe(self) -> str:
        """What an admitted value is, to follow "must be" or "a number"."""
        unit = f" {self.unit}" if self.unit else ""
        kind = "a whole number " if self.whole else ""
        if self.lo == self.hi:
            return f"{kind}{self.lo:g}{unit} ({self.why})"
        low = f"> {self.lo:g}" if self.above else f">= {self.lo:g}"
        return f"{kind}{low} and <= {self.hi:g}{unit} ({self.why})"


@dataclass(frozen=True)
class Key:
    """One key of the file: a number, a list of ``n`` numbers, or a string."""

    kind: str                           # "number" | "vector" | "text" | "choice"
    bounds: tuple[Bound, ...] = ()      # one, or one per vector entry
    n: int = 0                          # vector length
    choices: tuple[str, ...] = ()
    max_len: int = 0                    # text

    def bound(self, i: int = 0) -> Bound:
        return self.bounds[i] if len(self.bounds) > 1 else self.bounds[0]

    def expected(self) -> str:
        if self.kind == "number":
            return "a number " + self.bound().describe()
        if self.kind == "vector":
            if len(self.bounds) > 1:
                return f"a list of {self.n} numbers"
            return f"a list of {self.n} numbers, each " + self.bound().describe()
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        return f"a non-empty string of at most {self.max_len} characters"


LENGTH = Bound(-10_000.0, 10_000.0, "mm", "no arm this controller drives is larger than "
               "10 m, and bigger values are a unit slip that costs FK its precision")
ANGLE = Bound(-360.0, 360.0, "deg", "one turn either way says every angle; more is a typo "
              "and costs sin/cos their precision")
JOINT = Bound(-720.0, 720.0, "deg", "two turns either way: no arm's cables and hoses "
              "allow more")


def _rate(hi: float, unit: str, why: str) -> Bound:
    return Bound(0.0, hi, unit, why, above=True)


SPEED = _rate(3600.0, "deg/s", "10 turns/s: no arm joint is faster; a deg/min slip is caught")
ACCEL = _rate(36_000.0, "deg/s^2", "100 turns/s^2: no arm joint accelerates harder")
JERK = _rate(3.6e6, "deg/s^3", "10^4 turns/s^3: no arm joint's jerk is higher")
COUPLING = Bound(-1.0, 1.0, "", "a coupling stage never turns the coupled joint further "
                 "than the driving axis; 0 = not coupled, else |ratio| >= 0.001")
WRIST_ELBOW = _rate(90.0, "deg", "a distance from the singular angle is at most 90 deg")

SCHEMA: dict[str, Key] = {
    "robot.name": Key("text", max_len=100),
    "robot.dof": Key("number", (Bound(6, 6, "", "this controller drives six-axis arms",
                                      whole=True),)),
    # [[dh]] rows: "dh.<row>.<key>" in messages.
    "dh.d_mm": Key("number", (LENGTH,)),
    "dh.a_mm": Key("number", (LENGTH,)),
    "dh.alpha_deg": Key("number", (ANGLE,)),
    "dh.theta_offset_deg": Key("number", (ANGLE,)),
    "joints.min_deg": Key("vector", (JOINT,), DOF),
    "joints.max_deg": Key("vector", (JOINT,), DOF),
    "joints.max_speed_deg_s": Key("vector", (SPEED,), DOF),
    "joints.max_accel_deg_s2": Key("vector", (ACCEL,), DOF),
    "joints.max_jerk_deg_s3": Key("vector", (JERK,), DOF),
    "joints.home_deg": Key("vector", (JOINT,), DOF),
    "coupling.ratio_4_to_5": Key("number", (COUPLING,)),
    "coupling.ratio_4_to_6": Key("number", (COUPLING,)),
    "coupling.ratio_5_to_6": Key("number", (COUPLING,)),
    "drives.gear_ratio": Key("vector", (Bound(
        1.0, 10_000.0, "", "motor turns per axis turn: 1 is direct drive, no arm joint "
        "gears up, and no gearbox reduces more"),), DOF),
    "drives.encoder_counts_per_rev": Key("vector", (Bound(
        1, 2**32, "", "counts per motor turn; 32 bits is the finest a drive reports",
        whole=True),), DOF),
    "drives.following_error_limit_deg": Key("vector", (_rate(
        20.0, "deg", "a wider window lets the arm run far from its command before the "
        "drive faults"),), DOF),
    "drives.position_gain_per_s": Key("vector", (_rate(
        1000.0, "1/s", "a faster position loop is not realisable at a 1 ms cycle"),), DOF),
    "drives.velocity_feedforward": Key("vector", (Bound(
        0.0, 1.0, "", "a fraction of the commanded speed"),), DOF),
    "orientation.convention": Key("choice", choices=CONVENTIONS),
    "tool.name": Key("text", max_len=64),
    "tool.pose": Key("vector", (LENGTH,) * 3 + (ANGLE,) * 3, DOF),
    "singularity.wrist_stop_deg": Key("number", (WRIST_ELBOW,)),
    "singularity.wrist_warn_deg": Key("number", (WRIST_ELBOW,)),
    "singularity.elbow_stop_deg": Key("number", (WRIST_ELBOW,)),
    "singularity.elbow_warn_deg": Key("number", (WRIST_ELBOW,)),
    "singularity.shoulder_stop_mm": Key("number", (_rate(
        2000.0, "mm", "a band beyond 2 m around the J1 axis covers the whole workspace"),)),
    "singularity.shoulder_warn_mm": Key("number", (_rate(
        2000.0, "mm", "a band beyond 2 m around the J1 axis covers the whole workspace"),)),
    "cartesian.max_tcp_speed_mm_s": Key("number", (_rate(
        10_000.0, "mm/s", "no arm of this class moves its TCP faster than 10 m/s"),)),
    "cartesian.max_tcp_accel_mm_s2": Key("number", (_rate(
        100_000.0, "mm/s^2", "about 10 g: no arm of this class accelerates its TCP harder"),)),
    "cartesian.max_tcp_jerk_mm_s3": Key("number", (_rate(
        1e7, "mm/s^3", "no arm of this class has a higher TCP jerk"),)),
    "cartesian.max_orient_speed_deg_s": Key("number", (SPEED,)),
    "cartesian.max_orient_accel_deg_s2": Key("number", (ACCEL,)),
    "cartesian.max_orient_jerk_deg_s3": Key("number", (JERK,)),
    "safety.manual_tcp_speed_max_mm_s": Key("number", (_rate(
        250.0, "mm/s", "ISO 10218-1 reduced speed in manual mode: never above 250 mm/s"),)),
}

_DH_ROW_KEYS = tuple(k.split(".", 1)[1] for k in SCHEMA if k.startswith("dh."))
_TABLES = tuple(dict.fromkeys(k.split(".", 1)[0] for k in SCHEMA))

# Values in messages: short, and safe for any nesting depth or size.
_shown = reprlib.Repr()
_shown.maxlevel = 3
_shown.maxlist = 8
_shown.maxdict = 4
_shown.maxstring = 60
_shown.maxother = 60
_shown.maxlong = 40


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, (int, float)):
        return "a number"
    return f"a {type(value).__name__}"   # TOML dates and times


class _Reader:
    """Typed access to the parsed TOML that reports file, key and value."""

    def __init__(self, path: str, data: dict[str, Any]) -> None:
        self.path = path
        self.data = data

    def fail(self, key: str, problem: str, value: Any = None) -> RobotFileError:
        shown = "" if value is None else f" (value: {_shown.repr(value)})"
        if not key.isprintable() or len(key) > 80:
            # An unknown key is the file's text: no control or bidi characters, bounded.
            key = _shown.repr(key)[1:-1]
        return RobotFileError(f"{self.path}: key '{key}': {problem}{shown}")

    def table(self, name: str, unknown: list[str]) -> dict[str, Any]:
        node = self.data.get(name)
        if node is None:
            hint = (f"; the file has unknown table(s) "
                    f"{', '.join(_shown.repr(k) for k in unknown[:4])}"
                    if unknown else "")
            raise self.fail(name, f"missing: the file needs a [{name}] table{hint}")
        if not isinstance(node, dict):
            raise self.fail(name, f"must be a [{name}] table, not {_type_name(node)}", node)
        return node

    def missing(self, key: str, spec: Key, siblings: dict[str, Any], known: set[str]) -> \
            RobotFileError:
        unknown = [k for k in siblings if k not in known]
        hint = (f"; the table has unknown key(s) {', '.join(_shown.repr(k) for k in unknown[:4])}"
                if unknown else "")
        return self.fail(key, f"missing: expected {spec.expected()}{hint}")

    def value(self, key: str, spec: Key, node: dict[str, Any], name: str,
              known: set[str]) -> Any:
        """``node[name]`` read as ``spec``; ``key`` is how messages call it."""
        if name not in node:
            raise self.missing(key, spec, node, known)
        raw = node[name]
        if spec.kind == "number":
            return self.number(key, raw, spec.bound())
        if spec.kind == "vector":
            if not isinstance(raw, list):
                raise self.fail(key, f"must be a list of {spec.n} numbers, not "
                                     f"{_type_name(raw)}", raw)
            if len(raw) != spec.n:
                raise self.fail(key, f"must have {spec.n} entries, has {len(raw)}", raw)
            return tuple(self.number(f"{key}[{i}]", item, spec.bound(i))
                         for i, item in enumerate(raw))
        if not isinstance(raw, str):
            raise self.fail(key, f"must be {spec.expected()}, not {_type_name(raw)}", raw)
        if spec.kind == "choice":
            if raw not in spec.choices:
                raise self.fail(key, f"must be {spec.expected()}", raw)
            return raw
        return self.text(key, raw, spec.max_len)

    def number(self, key: str, value: Any, bound: Bound) -> Any:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, f"must be a number, not {_type_name(value)}", value)
        if bound.whole and not isinstance(value, int):
            raise self.fail(key, "must be " + bound.describe(), value)
        if isinstance(value, float) and not math.isfinite(value):
            raise self.fail(key, "must be finite", value)
        # Compared before any float(): a TOML integer may have hundreds of digits.
        if not bound.admits(value):
            raise self.fail(key, "must be " + bound.describe(), value)
        return value if bound.whole else float(value)

    def text(self, key: str, value: str, max_len: int) -> str:
        if not value.strip():
            raise self.fail(key, "must be a non-empty string", value)
        if len(value) > max_len:
            raise self.fail(key, f"must be at most {max_len} characters, has {len(value)}",
                            value)
        if not value.isprintable() or '"' in value or value != value.strip():
            raise self.fail(key, "must be one line of printable characters without '\"' "
                                 "or surrounding spaces (programs quote it)", value)
        return value


def _read_text(file: Path) -> str:
    shown = str(file)
    try:
        # O_NONBLOCK: a FIFO must not block the loader; it is refused below.
        fd = os.open(file, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise RobotFileError(f"{shown}: robot file not found") from None
    except (OSError, ValueError) as exc:   # ValueError: a NUL in the path
        reason = exc.strerror if isinstance(exc, OSError) else None
        raise RobotFileError(f"{shown}: cannot read robot file: {reason or exc}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise RobotFileError(f"{shown}: not a regular file")
        if st.st_size > MAX_FILE_BYTES:
            raise RobotFileError(f"{shown}: {st.st_size} bytes; a robot file has at most "
                                 f"{MAX_FILE_BYTES}")
        with os.fdopen(os.dup(fd), "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise RobotFileError(f"{shown}: cannot read robot file: {exc.strerror or exc}") \
            from None
    finally:
        os.close(fd)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise RobotFileError(
            f"{shown}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None


# Deeper than any robot file needs. tomllib recurses once per nesting level
# (RecursionError near 1000) and needs memory quadratic in the parts of one
# dotted key (10,000 parts: 400 MB), so both are bounded before it runs.
MAX_NESTING = 32
_TOKEN = re.compile(r"""["'#\[\]{}=,.\n]""")


def _too_deep(text: str) -> tuple[int, str, str] | None:
    """(line, key, problem) of the first nesting or dotted key beyond :data:`MAX_NESTING`.

    A linear scan of the TOML structure: strings and comments are skipped,
    brackets and braces counted, and the dots of each key (the text before
    ``=`` at a line start or in an inline table, or a ``[table]`` header).
    """
    stack: list[str] = []        # "a" array, "t" inline table, "h" header brackets
    in_key, parts, line = True, 1, 1
    header, key_start, key = "", 0, ""
    rows: dict[str, int] = {}    # [[name]] headers seen so far
    aot = False                  # the header being read is [[name]]
    pos = 0
    while True:
        m = _TOKEN.search(text, pos)
        if m is None:
            return None
        c, pos = m.group(), m.end()
        if c == "\n":
            line += 1
            if not stack:
                in_key, parts, key_start = True, 1, pos
            continue
        if c == "#":
            nl = text.find("\n", pos)
            pos = len(text) if nl < 0 else nl
            continue
        if c in "\"'":
            end = _string_end(text, m.start())
            if end < 0:
                return None  # unterminated: tomllib says where
            line += text.count("\n", pos, end)
            pos = end
            continue
        if c == "." and in_key:
            parts += 1
            if parts > MAX_NESTING:
                name = text[key_start:pos].strip()
                if header and not stack:
                    name = f"{header}.{name}"
                return (line, _shown.repr(_plain_key(name))[1:-1],
                        f"a key of more than {MAX_NESTING} dotted parts")
            continue
        if c == "=":
            if not stack:
                key = _plain_key(text[key_start:m.start()])
            in_key = False
        elif c == "[" and not stack and in_key:
            stack.append("h")
            aot = text.startswith("[", pos)
            if aot:
                stack.append("h")
                pos += 1
            key_start = pos
        elif c in "[{":
            stack.append("a" if c == "[" else "t")
            in_key, parts = c == "{", 1
            if in_key:
                key_start = pos
            if len(stack) > MAX_NESTING:
                name = f"{header}.{key}" if header and key else (key or header)
                return line, _shown.repr(_plain_key(name))[1:-1], \
                    f"values nested deeper than {MAX_NESTING} levels"
        elif c in "]}":
            if stack:
                kind = stack.pop()
                if kind == "h" and "h" not in stack:
                    header = _plain_key(text[key_start:m.start()].strip("[] \t"))
                    if aot:   # [[name]]: messages name the row, "dh.2"
                        rows[header] = rows.get(header, -1) + 1
                        header = f"{header}.{rows[header]}"
                    key, in_key = "", False
        elif c == "," and stack and stack[-1] == "t":
            in_key, parts, key_start = True, 1, pos


def _plain_key(text: str) -> str:
    """A TOML key as messages spell it: ``"dh" . 'x'`` -> ``dh.x`` (for display only)."""
    return re.sub(r"\s*\.\s*", ".", text.strip()).replace('"', "").replace("'", "")


def _string_end(text: str, start: int) -> int:
    """Index just past the TOML string starting at ``start``.

    -1 for an unterminated multi-line string (the rest of the file is inside
    it). A single-line string without its closing quote ends at the line end,
    so the scan goes on (tomllib refuses that line anyway).
    """
    q = text[start]
    if text.startswith(q * 3, start):
        end = text.find(q * 3, start + 3)
        while end >= 0 and q == '"' and _escaped(text, end):
            end = text.find(q * 3, end + 1)
        if end < 0:
            return -1
        end += 3
        # Up to two quotes may sit just inside the closing delimiter.
        for _ in range(2):
            if text.startswith(q, end):
                end += 1
        return end
    end = start + 1
    eol = text.find("\n", start)
    eol = len(text) if eol < 0 else eol
    while True:
        end = text.find(q, end, eol)
        if end < 0:
            return eol
        if q == '"' and _escaped(text, end):
            end += 1
            continue
        return end + 1


def _escaped(text: str, at: int) -> bool:
    """Whether the character at ``at`` follows an odd number of backslashes."""
    n = 0
    while at - n - 1 >= 0 and text[at - n - 1] == "\\":
        n += 1
    return n % 2 == 1


def load_robot_model(path: str | Path | None = None) -> RobotModel:
    """Read and validate a robot file (default: the shipped ER50 file)."""
    file = Path(path) if path is not None else default_robot_file()
    shown = str(file)
    text = _read_text(file)
    deep = _too_deep(text)
    if deep is not None:
        line, key, problem = deep
        raise RobotFileError(f"{shown}: key '{key}' (line {line}): {problem}")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise RobotFileError(f"{shown}: not valid TOML: {exc}") from None
    except RecursionError:
        raise RobotFileError(f"{shown}: not valid TOML: values nested too deeply") from None
    r = _Reader(shown, data)
    v = _read_all(r)

    min_deg, max_deg, home = v["joints.min_deg"], v["joints.max_deg"], v["joints.home_deg"]
    for i, (lo, hi) in enumerate(zip(min_deg, max_deg, strict=True)):
        if lo >= hi:
            raise r.fail(f"joints.min_deg[{i}]", f"must be below joints.max_deg[{i}] = {hi}", lo)
    for i, h in enumerate(home):
        if not min_deg[i] <= h <= max_deg[i]:
            raise r.fail(f"joints.home_deg[{i}]",
                         f"outside the joint range joints.min_deg[{i}] .. "
                         f"joints.max_deg[{i}] = [{min_deg[i]}, {max_deg[i]}]", h)

    for pair in ("4_to_5", "4_to_6", "5_to_6"):
        ratio = v[f"coupling.ratio_{pair}"]
        if ratio != 0.0 and abs(ratio) < MIN_COUPLING:
            raise r.fail(f"coupling.ratio_{pair}",
                         f"must be 0 (not coupled) or at least {MIN_COUPLING:g} in size "
                         f"(no wrist gear stage reduces more than 1000:1)", ratio)

    for kind, unit in (("wrist", "deg"), ("elbow", "deg"), ("shoulder", "mm")):
        stop = v[f"singularity.{kind}_stop_{unit}"]
        warn = v[f"singularity.{kind}_warn_{unit}"]
        if warn < stop:
            raise r.fail(f"singularity.{kind}_warn_{unit}",
                         f"must be >= singularity.{kind}_stop_{unit} = {stop}", warn)

    _check_counts(r, v)

    dh = tuple(DHRow(**v[f"dh.{i}"]) for i in range(DOF))
    model = RobotModel(
        source=shown,
        name=v["robot.name"],
        dh=dh,
        min_deg=min_deg,
        max_deg=max_deg,
        max_speed_deg_s=v["joints.max_speed_deg_s"],
        max_accel_deg_s2=v["joints.max_accel_deg_s2"],
        max_jerk_deg_s3=v["joints.max_jerk_deg_s3"],
        home_deg=home,
        ratio_4_to_5=v["coupling.ratio_4_to_5"],
        ratio_4_to_6=v["coupling.ratio_4_to_6"],
        ratio_5_to_6=v["coupling.ratio_5_to_6"],
        gear_ratio=v["drives.gear_ratio"],
        encoder_counts_per_rev=v["drives.encoder_counts_per_rev"],
        following_error_limit_deg=v["drives.following_error_limit_deg"],
        position_gain_per_s=v["drives.position_gain_per_s"],
        velocity_feedforward=v["drives.velocity_feedforward"],
        convention=v["orientation.convention"],
        tool_name=v["tool.name"],
        tool_pose=v["tool.pose"],
        singularity=SingularityThresholds(**{
            k.split(".", 1)[1]: val for k, val in v.items() if k.startswith("singularity.")}),
        cartesian=CartesianLimits(**{
            k.split(".", 1)[1]: val for k, val in v.items() if k.startswith("cartesian.")}),
        manual_tcp_speed_max_mm_s=v["safety.manual_tcp_speed_max_mm_s"],
    )
    _check_structure(r, model)
    return model


def _read_all(r: _Reader) -> dict[str, Any]:
    """Every key of :data:`SCHEMA`, checked; ``dh.<i>`` holds row i as a dict."""
    unknown = [k for k in r.data if k not in _TABLES]
    out: dict[str, Any] = {}
    for table in _TABLES:
        if table == "dh":
            out.update(_read_dh(r))
            continue
        node = r.table(table, unknown)
        names = {k.split(".", 1)[1]: k for k in SCHEMA if k.startswith(table + ".")}
        for name, key in names.items():
            out[key] = r.value(key, SCHEMA[key], node, name, set(names))
        extra = [k for k in node if k not in names]
        if extra:
            raise r.fail(f"{table}.{extra[0]}", "unknown key (a typo?); [" + table + "] has "
                         + ", ".join(names), node[extra[0]])
    if unknown:
        raise r.fail(unknown[0], "unknown table or key (a typo?); the file has "
                     + ", ".join(_TABLES), r.data[unknown[0]])
    return out


def _read_dh(r: _Reader) -> dict[str, Any]:
    rows = r.data.get("dh")
    if rows is None:
        raise r.fail("dh", f"missing: the file needs {DOF} [[dh]] tables, joint 1 first")
    if isinstance(rows, dict):
        raise r.fail("dh", f"must be {DOF} [[dh]] tables (double brackets), not one [dh] "
                           "table", rows)
    if not isinstance(rows, list):
        raise r.fail("dh", f"must be {DOF} [[dh]] tables, not {_type_name(rows)}", rows)
    if len(rows) != DOF:
        raise r.fail("dh", f"must hold {DOF} [[dh]] rows", len(rows))
    out: dict[str, Any] = {}
    known = set(_DH_ROW_KEYS)
    for i, row in enumerate(rows):
        if not isinstance(row, dict):
            raise r.fail(f"dh.{i}", f"must be a [[dh]] table, not {_type_name(row)}", row)
        out[f"dh.{i}"] = {name: r.value(f"dh.{i}.{name}", SCHEMA[f"dh.{name}"], row, name,
                                        known)
                          for name in _DH_ROW_KEYS}
        extra = [k for k in row if k not in known]
        if extra:
            raise r.fail(f"dh.{i}.{extra[0]}", "unknown key (a typo?); a [[dh]] row has "
                         + ", ".join(_DH_ROW_KEYS), row[extra[0]])
    return out


def _check_counts(r: _Reader, v: dict[str, Any]) -> None:
    """Every axis position the joint ranges allow must fit the drives' INT32 counts."""
    reach = [max(abs(lo), abs(hi)) for lo, hi in zip(v["joints.min_deg"], v["joints.max_deg"],
                                                     strict=True)]
    r45, r46 = abs(v["coupling.ratio_4_to_5"]), abs(v["coupling.ratio_4_to_6"])
    r56 = abs(v["coupling.ratio_5_to_6"])
    # Axis angles the coupling compensation commands (m = C^-1 q), bounded above.
    axis = list(reach)
    axis[4] = reach[4] + r45 * axis[3]
    axis[5] = reach[5] + r46 * axis[3] + r56 * axis[4]
    for i in range(DOF):
        gear = v["drives.gear_ratio"][i]
        counts = v["drives.encoder_counts_per_rev"][i]
        peak = axis[i] * gear * counts / 360.0
        if peak > INT32_MAX:
            raise r.fail(f"drives.encoder_counts_per_rev[{i}]",
                         f"with drives.gear_ratio[{i}] = {gear:g} the joint range reaches "
                         f"{peak:.4g} counts, beyond the drives' 32-bit position "
                         f"({INT32_MAX})", counts)


def _check_structure(r: _Reader, model: RobotModel) -> None:
    """The closed-form IK needs an ER50-type arm: say which key breaks that."""
    need = {
        "dh.0.alpha_deg": (model.dh[0].alpha_deg, 90.0),
        "dh.1.alpha_deg": (model.dh[1].alpha_deg, 0.0),
        "dh.2.alpha_deg": (model.dh[2].alpha_deg, 90.0),
        "dh.3.alpha_deg": (model.dh[3].alpha_deg, 90.0),
        "dh.4.alpha_deg": (model.dh[4].alpha_deg, 90.0),
        "dh.5.alpha_deg": (model.dh[5].alpha_deg, 0.0),
        "dh.1.d_mm": (model.dh[1].d_mm, 0.0),
        "dh.2.d_mm": (model.dh[2].d_mm, 0.0),
        "dh.3.a_mm": (model.dh[3].a_mm, 0.0),
        "dh.4.a_mm": (model.dh[4].a_mm, 0.0),
        "dh.4.d_mm": (model.dh[4].d_mm, 0.0),
        "dh.5.a_mm": (model.dh[5].a_mm, 0.0),
    }
    for key, (have, want) in need.items():
        if abs(have - want) > 1e-12:
            raise r.fail(key, f"the closed-form solver needs {want} here "
                              "(ER50-type arm with a spherical wrist)", have)
    # The solver divides by both links; shorter than 1 mm is a unit slip (m for mm).
    if model.dh[1].a_mm < 1.0:
        raise r.fail("dh.1.a_mm", "upper arm length must be >= 1 mm", model.dh[1].a_mm)
    forearm = math.hypot(model.dh[2].a_mm, model.dh[3].d_mm)
    if forearm < 1.0:
        raise r.fail("dh.3.d_mm", f"forearm length hypot(dh.2.a_mm, dh.3.d_mm) = {forearm:g} "
                                  "must be >= 1 mm", model.dh[3].d_mm)
