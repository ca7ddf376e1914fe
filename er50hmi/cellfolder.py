"""The cell folder: the one writable folder of a robot cell, and its tool and user frames.

Owns where everything the user edits lives and how it is read and saved.
Shipped files (robot files, icons, translations) stay read-only package
resources; what an operator defines goes here. Default folder:
:func:`er50hmi.paths.default_cell_dir` (``user_config_dir("er50hmi")/cells/default``,
``$ER50HMI_CELL_DIR`` overrides it); ``--cell-dir DIR`` chooses another, e.g. one per
robot. Reading never creates the folder: only a save does.

Now it holds ``frames.toml``: the tools (flange -> TCP) and user frames
(user -> base) by name, with poses x y z (mm) a b c (deg) in the robot file's
Euler convention, and which tool and frame are active. Later files (cell
settings, users, bus configuration) go beside it, each a ``<name>.toml`` saved
the same way (:meth:`CellFolder.file`, the atomic save below).

Saving (:meth:`CellFolder.update_frames` and the helpers on it) is one locked
read-modify-write: the previous file, when it is valid, is kept as
``frames.toml.bak``; the new one is written to a temp file in the folder,
fsynced, renamed over and the folder fsynced (:mod:`er50hmi.atomicfile`). A
file that is not valid when a save replaces it is kept as
``frames.toml.corrupt``, so a hand edit is never lost silently.

Loading (:meth:`CellFolder.load_frames`) never raises: a corrupt or
half-written file (every save ends it with the line :data:`END_MARKER`) is
reported with its path, the key and the value, the last good copy (the
``.bak``) is used when it is valid, and with neither the cell starts with the
robot file's tool only. The problems are returned as sentences for the caller
to show. The same checks as the worker's (names, pose bounds, counts; the
bounds come from :mod:`er50hmi.motion.commands` and
:mod:`er50hmi.motion.frameset`) make sure the :class:`~er50hmi.motion.cell.Cell`
built from :meth:`LoadedFrames.cell_kwargs` always starts.
"""

from __future__ import annotations

import math
import os
import stat
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from er50hmi.atomicfile import LockTimeout, atomic_write, file_lock, remove_stale_temps
from er50hmi.kinematics.orientation import matrix_to_pose, pose_to_matrix
from er50hmi.kinematics.robotfile import CONVENTIONS
from er50hmi.motion.commands import (
    ANGLE_MAX_DEG,
    FRAME_KINDS,
    NAME_MAX_LEN,
    POSITION_MAX_MM,
    RESERVED_FRAME_NAMES,
    Name,
)
from er50hmi.motion.frameset import MAX_TOOLS, MAX_USER_FRAMES
from er50hmi.paths import default_cell_dir

if TYPE_CHECKING:
    from er50hmi.kinematics import Robot

Pose = tuple[float, float, float, float, float, float]

FRAMES_FILE = "frames.toml"
BACKUP_SUFFIX = ".bak"
CORRUPT_SUFFIX = ".corrupt"
FORMAT = 1
# The last line of every saved frames.toml: a file without it was cut short (a copy
# or an editor that died), even where what is left still parses.
END_MARKER = "# end of frames.toml"
# A frames file of 32 + 32 entries is about 6 KiB; anything near this is not one.
MAX_FILE_BYTES = 1 << 20
# How many problems of one file are listed before "and N more".
_MAX_LISTED = 8
_AXES = ("x", "y", "z", "a", "b", "c")
_NAME = Name(reserved=RESERVED_FRAME_NAMES)
_TOP_KEYS = ("format", "convention", "active_tool", "active_frame", "tool", "user")


class CellFolderError(Exception):
    """A cell-folder change that cannot be done; the message names the file or value."""


# ---- values --------------------------------------------------------------------------
def name_problem(name: object) -> str:
    """'' when ``name`` can name a tool or user frame, else why not."""
    why = _NAME.message(name)
    if not why:
        return ""
    shown = repr(name) if isinstance(name, str) and len(name) <= 80 else (
        repr(name[:60]) + f"... ({len(name)} characters)" if isinstance(name, str) else
        repr(name))
    if isinstance(name, str) and name in RESERVED_FRAME_NAMES:
        return f"name {shown} is reserved ({', '.join(RESERVED_FRAME_NAMES)})"
    return (f"name {shown} is not allowed: a name has 1 to {NAME_MAX_LEN} printable "
            "characters and no space at either end")


def pose_problem(pose: object) -> str:
    """'' when ``pose`` is 6 finite numbers within the bounds, else why not (naming the
    value): x y z within ±POSITION_MAX_MM mm, a b c within ±ANGLE_MAX_DEG deg."""
    if not isinstance(pose, (list, tuple)) or len(pose) != 6:
        got = f"{len(pose)} values" if isinstance(pose, (list, tuple)) else repr(pose)
        return f"a pose is 6 numbers (x y z mm, a b c deg), got {got}"
    for axis, v in zip(_AXES, pose, strict=True):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return f"{axis} = {v!r} is not a number"
        if not math.isfinite(v):
            return f"{axis} = {v} is not a finite number"
        limit, unit = (POSITION_MAX_MM, "mm") if axis in "xyz" else (ANGLE_MAX_DEG, "deg")
        if abs(v) > limit:
            return f"{axis} = {v:g} {unit} is outside ±{limit:g} {unit}"
    return ""


def _pose(values: Sequence[float]) -> Pose:
    x, y, z, a, b, c = (float(v) + 0.0 for v in values)  # + 0.0: no -0.0 in the file
    return (x, y, z, a, b, c)


@dataclass(frozen=True)
class FrameEntry:
    kind: str   # "tool" (flange -> TCP) or "user" (user -> base)
    name: str
    pose: Pose  # x y z mm, a b c deg, in the robot file's convention


@dataclass(frozen=True)
class FrameTable:
    """The tools and user frames of a cell folder, and which are active.

    ``active_tool`` '' means the robot file's tool, ``active_frame`` '' the base
    frame. The robot file's own tool is never an entry (it is the robot file's).
    """

    tools: tuple[FrameEntry, ...] = ()
    users: tuple[FrameEntry, ...] = ()
    active_tool: str = ""
    active_frame: str = ""

    def entries(self, kind: str) -> tuple[FrameEntry, ...]:
        return self.tools if kind == "tool" else self.users

    def get(self, kind: str, name: str) -> FrameEntry | None:
        return next((e for e in self.entries(kind) if e.name == name), None)

    @property
    def empty(self) -> bool:
        return not self.tools and not self.users

    def with_frame(self, kind: str, name: str, pose: Sequence[float]) -> FrameTable:
        """The table with ``name`` defined (replaced in place when it exists)."""
        entry = FrameEntry(kind, name, _pose(pose))
        old = self.entries(kind)
        if any(e.name == name for e in old):
            new = tuple(entry if e.name == name else e for e in old)
        else:
            new = (*old, entry)
        return replace(self, **{"tools" if kind == "tool" else "users": new})

    def without_frame(self, kind: str, name: str) -> FrameTable:
        """The table without ``name``; the active one falls back to the robot file's tool
        / the base frame."""
        new = tuple(e for e in self.entries(kind) if e.name != name)
        if kind == "tool":
            return replace(self, tools=new,
                           active_tool="" if self.active_tool == name else self.active_tool)
        return replace(self, users=new,
                       active_frame="" if self.active_frame == name else self.active_frame)

    def tool_table(self) -> dict[str, Pose]:
        """{name: pose} of the tools, for ``compile_program(..., tools=...)``."""
        return {e.name: e.pose for e in self.tools}

    def cell_kwargs(self) -> dict[str, Any]:
        """``frames=``, ``tool=``, ``frame=`` for :class:`~er50hmi.motion.cell.Cell`."""
        return {"frames": tuple((e.kind, e.name, e.pose) for e in (*self.tools, *self.users)),
                "tool": self.active_tool, "frame": self.active_frame}


def table_problems(table: FrameTable, robot: Robot) -> list[str]:
    """Why ``table`` cannot be loaded into a cell of ``robot``; [] when it can."""
    problems: list[str] = []
    robot_tool = robot.model.tool_name
    for kind, limit in (("tool", MAX_TOOLS - 1), ("user", MAX_USER_FRAMES)):
        seen: set[str] = set()
        for e in table.entries(kind):
            why = name_problem(e.name)
            if why:
                problems.append(f"{kind} {why}")
            elif pose_problem(list(e.pose)):
                problems.append(f"{kind} {e.name!r}: {pose_problem(list(e.pose))}")
            if e.name in seen:
                problems.append(f"{kind} {e.name!r} is defined twice")
            seen.add(e.name)
            if kind == "tool" and e.name == robot_tool:
                problems.append(f"tool {e.name!r} is the robot file's tool: change it in the "
                                "robot file, not in the cell folder")
        if len(table.entries(kind)) > limit:
            what = (f"{MAX_TOOLS} tools including the robot file's {robot_tool!r}"
                    if kind == "tool" else f"{MAX_USER_FRAMES} user frames")
            problems.append(f"{len(table.entries(kind))} {kind} entries: at most {what}")
    if table.active_tool and table.active_tool != robot_tool and \
            table.get("tool", table.active_tool) is None:
        problems.append(f"active_tool = {table.active_tool!r} is not a defined tool")
    if table.active_frame and table.active_frame not in RESERVED_FRAME_NAMES and \
            table.get("user", table.active_frame) is None:
        problems.append(f"active_frame = {table.active_frame!r} is not base, tool or a "
                        "defined user frame")
    return problems


# ---- the file format ------------------------------------------------------------------
def _toml_str(text: str) -> str:
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ch.isprintable():
            out.append(ch)
        else:
            out.append(f"\\u{ord(ch):04x}" if ord(ch) <= 0xFFFF else f"\\U{ord(ch):08x}")
    return '"' + "".join(out) + '"'


def render_frames(table: FrameTable, convention: str) -> str:
    """The text of ``frames.toml`` for ``table`` (poses in ``convention``)."""
    lines = [
        "# Tool and user frames of this cell, saved by er50hmi ('er50hmi frames ...').",
        "# Poses: x y z in mm, a b c in deg, in the Euler convention below; a tool is",
        "# flange -> TCP, a user frame user -> base. active_tool '' is the robot file's",
        "# tool, active_frame '' the base frame. The last line marks a complete file.",
        f"format = {FORMAT}",
        f"convention = {_toml_str(convention)}",
        f"active_tool = {_toml_str(table.active_tool)}",
        f"active_frame = {_toml_str(table.active_frame)}",
    ]
    for e in (*table.tools, *table.users):
        lines += ["", f"[[{e.kind}]]", f"name = {_toml_str(e.name)}",
                  "pose = [" + ", ".join(repr(v + 0.0) for v in e.pose) + "]"]
    lines += ["", END_MARKER, ""]
    return "\n".join(lines)


@dataclass(frozen=True)
class _Parsed:
    table: FrameTable | None    # None: the file is not valid
    problems: tuple[str, ...]   # why not valid (key and value named)
    warnings: tuple[str, ...]   # valid, but worth saying (unknown keys, a converted pose)


def parse_frames(data: bytes, robot: Robot) -> _Parsed:
    """Check the bytes of a frames file against ``robot``; never raises."""
    if len(data) > MAX_FILE_BYTES:
        return _Parsed(None, (f"{len(data):,} bytes, more than a frames file can be "
                              f"({MAX_FILE_BYTES:,})",), ())
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        return _Parsed(None, (f"not UTF-8 text ({exc.reason} at byte offset {exc.start})",),
                       ())
    text = text.removeprefix("\ufeff")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        cut = "" if END_MARKER in text else " (and its last line is missing: half-written?)"
        return _Parsed(None, (f"not valid TOML: {exc}{cut}",), ())
    if not any(line.strip() == END_MARKER for line in text.splitlines()):
        return _Parsed(None, (f"cut short: the line {END_MARKER!r} that ends every saved "
                              "frames file is missing (a half-written file?)",), ())
    problems: list[str] = []
    warnings: list[str] = []
    fmt = doc.get("format", FORMAT)
    if isinstance(fmt, bool) or not isinstance(fmt, int) or fmt < 1:
        problems.append(f"format = {fmt!r}: must be {FORMAT}")
    elif fmt > FORMAT:
        problems.append(f"format = {fmt}: written by a newer er50hmi (this one reads format "
                        f"{FORMAT})")
    convention = doc.get("convention", robot.convention)
    if convention not in CONVENTIONS:
        problems.append(f"convention = {convention!r}: must be one of {', '.join(CONVENTIONS)}")
        convention = robot.convention
    active: dict[str, str] = {}
    for key in ("active_tool", "active_frame"):
        value = doc.get(key, "")
        if not isinstance(value, str):
            problems.append(f"{key} = {value!r}: must be a name in quotes")
            value = ""
        active[key] = value
    for key in doc:
        if key not in _TOP_KEYS:
            warnings.append(f"unknown key {key!r} ignored")
    entries: dict[str, list[FrameEntry]] = {"tool": [], "user": []}
    for kind in FRAME_KINDS:
        items = doc.get(kind, [])
        if not isinstance(items, list):
            problems.append(f"{kind} must be a list of [[{kind}]] tables, got {items!r}")
            continue
        for i, item in enumerate(items, 1):
            where = f"{kind}[{i}]"
            if not isinstance(item, dict):
                problems.append(f"{where}: must be a table with name and pose, got {item!r}")
                continue
            for key in item:
                if key not in ("name", "pose"):
                    warnings.append(f"{where}: unknown key {key!r} ignored")
            if "name" not in item or "pose" not in item:
                missing = " and ".join(k for k in ("name", "pose") if k not in item)
                problems.append(f"{where}: {missing} missing")
                continue
            name, pose = item["name"], item["pose"]
            why = name_problem(name)
            if why:
                problems.append(f"{where}.name: {why}")
                continue
            why = pose_problem(pose)
            if why:
                problems.append(f"{where}.pose ({name!r}): {why}")
                continue
            entries[kind].append(FrameEntry(kind, name, _pose(pose)))
    table = FrameTable(tuple(entries["tool"]), tuple(entries["user"]), active["active_tool"],
                       active["active_frame"])
    problems += table_problems(table, robot)
    if problems:
        return _Parsed(None, tuple(problems), tuple(warnings))
    if convention != robot.convention:
        table = _converted(table, convention, robot.convention)
        warnings.append(f"poses converted from the {convention} convention of the file to the "
                        f"robot file's {robot.convention} (the next save writes "
                        f"{robot.convention})")
    return _Parsed(table, (), tuple(warnings))


def _converted(table: FrameTable, src: str, dst: str) -> FrameTable:
    def conv(e: FrameEntry) -> FrameEntry:
        return replace(e, pose=_pose(matrix_to_pose(pose_to_matrix(e.pose, src), dst)))

    return replace(table, tools=tuple(map(conv, table.tools)),
                   users=tuple(map(conv, table.users)))


# ---- the folder -----------------------------------------------------------------------
@dataclass(frozen=True)
class LoadedFrames:
    """What a cell starts with: the table, where it came from, and what went wrong.

    ``source``: the file the table was read from (``frames.toml``, its ``.bak``),
    or None (no file, or neither valid: the robot file's tool only).
    ``problems``: sentences naming the file, the key and the value, for the
    caller to show as warnings; empty when all is well.
    """

    table: FrameTable
    source: Path | None
    problems: tuple[str, ...]

    def cell_kwargs(self) -> dict[str, Any]:
        return self.table.cell_kwargs()

    @property
    def tools(self) -> dict[str, Pose]:
        return self.table.tool_table()


@dataclass(frozen=True)
class SaveResult:
    table: FrameTable           # what was saved
    path: Path                  # the frames file written
    notes: tuple[str, ...]      # what the load before the save found, and what was kept


def _listed(path: Path, problems: Sequence[str]) -> list[str]:
    shown = [f"{path}: {p}" for p in problems[:_MAX_LISTED]]
    if len(problems) > _MAX_LISTED:
        shown.append(f"{path}: and {len(problems) - _MAX_LISTED} more problems")
    return shown


def _read(path: Path) -> tuple[bytes | None, str]:
    """(bytes, '') of a regular file; (None, '') when missing; (None, why) otherwise."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)
                     | getattr(os, "O_BINARY", 0))
    except FileNotFoundError:
        return None, ""
    except (OSError, ValueError) as exc:   # ValueError: a NUL in the path
        return None, f"cannot read: {exc.strerror if isinstance(exc, OSError) else exc}"
    try:
        with open(fd, "rb") as f:
            st = os.fstat(f.fileno())
            if not stat.S_ISREG(st.st_mode):
                return None, "not a regular file"
            return f.read(MAX_FILE_BYTES + 1), ""
    except OSError as exc:
        return None, f"cannot read: {exc.strerror or exc}"


class CellFolder:
    """One cell folder. ``path`` None: the default (:func:`er50hmi.paths.default_cell_dir`).

    Reading never creates anything. A save creates the folder: the default one
    with its parents, a folder the caller named only itself (its parent must
    exist, so a typo is not silently a new tree).
    """

    def __init__(self, path: str | os.PathLike[str] | None = None) -> None:
        self.is_default = path is None
        self.path = default_cell_dir() if path is None else Path(path)

    def __repr__(self) -> str:
        return f"CellFolder({str(self.path)!r})"

    def file(self, name: str) -> Path:
        """A file of the folder (``frames.toml`` now; settings, users, bus later)."""
        return self.path / name

    @property
    def frames_path(self) -> Path:
        return self.file(FRAMES_FILE)

    @property
    def backup_path(self) -> Path:
        return self.file(FRAMES_FILE + BACKUP_SUFFIX)

    @property
    def corrupt_path(self) -> Path:
        return self.file(FRAMES_FILE + CORRUPT_SUFFIX)

    def exists(self) -> bool:
        return self.path.is_dir()

    # ---- reading -------------------------------------------------------------------
    def load_frames(self, robot: Robot) -> LoadedFrames:
        """The frames a cell of ``robot`` starts with; never raises (see the module doc)."""
        return self._load(robot)[0]

    def _load(self, robot: Robot) -> tuple[LoadedFrames, bytes | None]:
        """The loaded frames, and the bytes of frames.toml when it is not valid (to keep)."""
        robot_only = f"starting with the robot file's tool {robot.model.tool_name!r} only"
        try:
            st = os.stat(self.path)
        except FileNotFoundError:
            return LoadedFrames(FrameTable(), None, ()), None
        except (OSError, ValueError) as exc:
            why = exc.strerror if isinstance(exc, OSError) else str(exc)
            return LoadedFrames(FrameTable(), None, (f"the cell folder {self.path}: {why}; "
                                                     f"{robot_only}",)), None
        if not stat.S_ISDIR(st.st_mode):
            return LoadedFrames(FrameTable(), None, (f"the cell folder {self.path} is not a "
                                                     f"folder; {robot_only}",)), None
        data, why = _read(self.frames_path)
        if data is None and not why:
            notes: tuple[str, ...] = ()
            if os.path.lexists(self.backup_path):
                notes = (f"{self.frames_path} does not exist; the older copy "
                         f"{self.backup_path} was not used (rename it to {FRAMES_FILE} to "
                         "use it)",)
            return LoadedFrames(FrameTable(), None, notes), None
        if data is not None:
            parsed = parse_frames(data, robot)
            if parsed.table is not None:
                return LoadedFrames(parsed.table, self.frames_path,
                                    tuple(_listed(self.frames_path, parsed.warnings))), None
            found = _listed(self.frames_path, parsed.problems)
        else:
            found = [f"{self.frames_path}: {why}"]
        bak, bak_why = _read(self.backup_path)
        if bak is None:
            tail = [f"no last good copy ({self.backup_path}: "
                    f"{bak_why or 'does not exist'}); {robot_only}"]
            return LoadedFrames(FrameTable(), None, (*found, *tail)), data
        parsed = parse_frames(bak, robot)
        if parsed.table is None:
            tail = [*_listed(self.backup_path, parsed.problems),
                    f"the last good copy {self.backup_path} is not valid either; {robot_only}"]
            return LoadedFrames(FrameTable(), None, (*found, *tail)), data
        return LoadedFrames(parsed.table, self.backup_path,
                            (*found, f"using the last good copy {self.backup_path}",
                             *_listed(self.backup_path, parsed.warnings))), data

    # ---- saving --------------------------------------------------------------------
    def _make_folder(self) -> None:
        try:
            st = os.stat(self.path)
        except FileNotFoundError:
            st = None
        except (OSError, ValueError) as exc:
            why = exc.strerror if isinstance(exc, OSError) else str(exc)
            raise CellFolderError(f"the cell folder {self.path}: {why}") from None
        if st is not None:
            if not stat.S_ISDIR(st.st_mode):
                raise CellFolderError(f"the cell folder {self.path} is not a folder")
            return
        try:
            self.path.mkdir(parents=self.is_default)
        except FileNotFoundError:
            raise CellFolderError(f"cannot create the cell folder {self.path}: the folder "
                                  f"{self.path.parent} does not exist") from None
        except FileExistsError:
            pass   # another process created it meanwhile
        except OSError as exc:
            raise CellFolderError(f"cannot create the cell folder {self.path}: "
                                  f"{exc.strerror or exc}") from None

    def update_frames(self, robot: Robot,
                      change: Callable[[FrameTable], FrameTable]) -> SaveResult:
        """Load, apply ``change`` (which may raise :class:`CellFolderError`), check and
        save, all under the folder's save lock of ``frames.toml``.

        The file being replaced becomes ``frames.toml.bak`` when it is valid, else
        ``frames.toml.corrupt``. Raises :class:`CellFolderError` naming the file or the
        value; nothing is written then.
        """
        self._make_folder()
        try:
            with file_lock(self.path, FRAMES_FILE):
                return self._update_locked(robot, change)
        except LockTimeout as exc:
            raise CellFolderError(str(exc)) from None
        except OSError as exc:
            raise CellFolderError(f"cannot save {self.frames_path}: "
                                  f"{exc.strerror or exc}") from None

    def _update_locked(self, robot: Robot,
                       change: Callable[[FrameTable], FrameTable]) -> SaveResult:
        for fname in (FRAMES_FILE, FRAMES_FILE + BACKUP_SUFFIX, FRAMES_FILE + CORRUPT_SUFFIX):
            remove_stale_temps(self.path, fname)   # we hold the lock: they are stale
        loaded, bad_bytes = self._load(robot)
        table = change(loaded.table)
        problems = table_problems(table, robot)
        if problems:
            raise CellFolderError("; ".join(problems) + "; nothing was saved")
        notes = list(loaded.problems)
        if loaded.source == self.frames_path:
            previous, _ = _read(self.frames_path)
            if previous is not None:
                atomic_write(self.backup_path, previous)
        elif bad_bytes is not None:
            atomic_write(self.corrupt_path, bad_bytes)
            notes.append(f"the invalid {self.frames_path} was kept as {self.corrupt_path}")
        atomic_write(self.frames_path,
                     render_frames(table, robot.convention).encode("utf-8"))
        return SaveResult(table, self.frames_path, tuple(notes))

    def define_frame(self, robot: Robot, kind: str, name: str,
                     pose: Sequence[float]) -> SaveResult:
        """Define (or replace) a tool or user frame and save."""
        _check_kind(kind)
        why = name_problem(name)
        if why:
            raise CellFolderError(f"{_noun(kind)} {why}")
        why = pose_problem(list(pose))
        if why:
            raise CellFolderError(f"{_noun(kind)} {name!r}: {why}")
        if kind == "tool" and name == robot.model.tool_name:
            raise CellFolderError(f"tool {name!r} is the robot file's tool: change it in the "
                                  "robot file, not in the cell folder")

        def define(table: FrameTable) -> FrameTable:
            if table.get(kind, name) is None:
                limit = MAX_TOOLS - 1 if kind == "tool" else MAX_USER_FRAMES
                if len(table.entries(kind)) >= limit:
                    what = (f"{MAX_TOOLS} tools including the robot file's"
                            if kind == "tool" else f"{MAX_USER_FRAMES} user frames")
                    raise CellFolderError(f"no room for {kind} {name!r}: at most {what} "
                                          "(delete one first)")
            return table.with_frame(kind, name, pose)

        return self.update_frames(robot, define)

    def delete_frame(self, robot: Robot, kind: str, name: str) -> SaveResult:
        """Delete a tool or user frame and save; the active one falls back to the robot
        file's tool / the base frame. The robot file's tool is refused."""
        _check_kind(kind)
        if kind == "tool" and name == robot.model.tool_name:
            raise CellFolderError(f"tool {name!r} is the robot file's tool and cannot be "
                                  "deleted")

        def delete(table: FrameTable) -> FrameTable:
            if table.get(kind, name) is None:
                known = ", ".join(e.name for e in table.entries(kind)) or "none"
                raise CellFolderError(f"no {_noun(kind)} {name!r} in {self.frames_path} "
                                      f"(known: {known})")
            return table.without_frame(kind, name)

        return self.update_frames(robot, delete)

    def select(self, robot: Robot, *, tool: str | None = None,
               frame: str | None = None) -> SaveResult:
        """Make ``tool`` the active tool and/or ``frame`` the active frame, and save."""
        def select(table: FrameTable) -> FrameTable:
            if tool is not None:
                if tool != robot.model.tool_name and table.get("tool", tool) is None:
                    known = ", ".join([robot.model.tool_name, *(e.name for e in table.tools)])
                    raise CellFolderError(f"no tool {tool!r} (known: {known})")
                table = replace(table, active_tool="" if tool == robot.model.tool_name
                                else tool)
            if frame is not None:
                if frame not in RESERVED_FRAME_NAMES and table.get("user", frame) is None:
                    known = ", ".join([*RESERVED_FRAME_NAMES, *(e.name for e in table.users)])
                    raise CellFolderError(f"no frame {frame!r} (known: {known})")
                table = replace(table, active_frame="" if frame == "base" else frame)
            return table

        return self.update_frames(robot, select)


def _check_kind(kind: str) -> None:
    if kind not in FRAME_KINDS:
        raise CellFolderError(f"frame kind must be 'tool' or 'user', not {kind!r}")


def _noun(kind: str) -> str:
    return "tool" if kind == "tool" else "user frame"


def cell_frames(folder: CellFolder | str | os.PathLike[str] | None,
                robot: Robot) -> LoadedFrames:
    """The frames a cell of ``robot`` starts with from ``folder`` (None: the default
    folder). ``.cell_kwargs()`` are the Cell's ``frames``/``tool``/``frame``, ``.tools``
    the compiler's tool table, ``.problems`` the warnings to show."""
    cf = folder if isinstance(folder, CellFolder) else CellFolder(folder)
    return cf.load_frames(robot)
