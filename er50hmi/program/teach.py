"""Teach points as point declarations inside the program text.

Owns reading and editing the ``Point`` declarations of a program source: list,
read back, add (auto-numbered P0, P1, ...), insert, update, delete and rename.
One file holds a program and its points, so every edit is a function from the
old text to the new text that touches only the characters of the declaration
concerned (and, for a rename, the uses of the name): comments, blank lines,
the line-end style and a BOM stay exactly as they were.

Failures the user can cause (a taken or invalid name, a point still in use)
raise :class:`TeachError` with a message fit for the status bar.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass

from er50hmi.program.lexer import is_identifier, tokenize
from er50hmi.program.model import Joints, Pose
from er50hmi.program.syntax import Num, PointSyntax, Tup, parse

POSE_DECIMALS = 4
JOINT_DECIMALS = 6
_AUTO_NAME = re.compile(r"P(\d+)\Z")


class TeachError(ValueError):
    """A teach-point edit that cannot be made; the message says why."""


@dataclass(frozen=True)
class TeachPoint:
    """A point as declared: ``tool`` is None when the declaration names none."""

    name: str
    pose: Pose
    joints: Joints | None
    tool: str | None
    line: int


@dataclass(frozen=True)
class _Decl:
    point: TeachPoint | None   # None when the declaration's values are malformed
    name: str
    start: int                 # offset of the Point keyword
    end: int                   # offset just after its ';' (or its last token)
    name_start: int
    name_end: int


def _fmt(v: float, decimals: int) -> str:
    s = f"{v:.{decimals}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "", "-") else s


def _check_values(values: Sequence[float], what: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise TeachError(f"{what} must be 6 numbers") from None
    if len(out) != 6 or not all(math.isfinite(v) for v in out):
        raise TeachError(f"{what} must be 6 finite numbers, got {list(values)!r}")
    return out


def _check_name(name: str) -> str:
    if not isinstance(name, str) or not is_identifier(name):
        raise TeachError(f"'{name}' is not a valid point name: use a letter first, then letters, "
                         f"digits or '_' (and not a keyword such as MoveL)")
    return name


def _check_tool(tool: str) -> str:
    if not isinstance(tool, str) or not tool or any(c in tool for c in '"\n\r'):
        raise TeachError(f"'{tool}' is not a valid tool name")
    return tool


def format_point(name: str, pose: Sequence[float], joints: Sequence[float] | None,
                 tool: str | None = "flange") -> str:
    """The declaration text a teach page writes, ending with ``;``."""
    _check_name(name)
    p = _check_values(pose, f"the pose of {name}")
    text = f"Point {name} = ({', '.join(_fmt(v, POSE_DECIMALS) for v in p)})"
    if joints is not None:
        q = _check_values(joints, f"the joints of {name}")
        text += f" joints ({', '.join(_fmt(v, JOINT_DECIMALS) for v in q)})"
    if tool is not None:
        text += f' tool "{_check_tool(tool)}"'
    return text + ";"


def _numbers(tup: Tup | None) -> tuple[float, ...] | None:
    if tup is None or len(tup.items) != 6:
        return None
    vals = []
    for item in tup.items:
        if not isinstance(item, Num) or item.unit:
            return None
        vals.append(item.value)
    return tuple(vals)


def _decls(source: str) -> list[_Decl]:
    out = []
    for item in parse(source).items:
        if not isinstance(item, PointSyntax):
            continue
        pose = _numbers(item.pose)
        joints = _numbers(item.joints) if item.joints is not None else None
        ok = pose is not None and (item.joints is None or joints is not None)
        tp = (TeachPoint(item.name.text, pose, joints,  # type: ignore[arg-type]
                         item.tool.text if item.tool is not None else None, item.span.line)
              if ok else None)
        end = item.semi_end if item.semi_end >= 0 else item.span.end_pos
        out.append(_Decl(tp, item.name.text, item.span.start_pos, end,
                         item.name.span.start_pos, item.name.span.end_pos))
    return out


def list_points(source: str) -> list[TeachPoint]:
    """The well-formed point declarations, in file order."""
    return [d.point for d in _decls(source) if d.point is not None]


def _find(source: str, name: str) -> _Decl:
    for d in _decls(source):
        if d.name == name:
            return d
    raise TeachError(f"there is no point '{name}' in this program")


def get_point(source: str, name: str) -> TeachPoint:
    d = _find(source, name)
    if d.point is None:
        raise TeachError(f"point '{name}' at line {_line_of(source, d.start)} is malformed; "
                         f"compile the program to see why")
    return d.point


def _line_of(source: str, offset: int) -> int:
    return source.count("\n", 0, offset) + 1


def _names(source: str) -> set[str]:
    return {d.name for d in _decls(source)}


def next_free_name(source: str, prefix: str = "P") -> str:
    """The lowest ``P<n>`` (n = 0, 1, ...) not yet declared."""
    taken = _names(source)
    n = 0
    while f"{prefix}{n}" in taken:
        n += 1
    return f"{prefix}{n}"


def _newline(source: str) -> str:
    return "\r\n" if "\r\n" in source else "\n"


def _line_bounds(source: str, start: int, end: int) -> tuple[int, int]:
    """Start of the line holding ``start``; offset after the newline of the line holding ``end``."""
    ls = source.rfind("\n", 0, start) + 1
    le = source.find("\n", end)
    return ls, (len(source) if le < 0 else le + 1)


def _indent_of(source: str, start: int) -> str:
    ls = source.rfind("\n", 0, start) + 1
    head = source[ls:start].replace("\ufeff", "")
    return head if head.strip(" \t") == "" else ""


def _insert_line(source: str, at: int, text: str) -> str:
    """Insert ``text`` as a line of its own at line-start offset ``at``."""
    nl = _newline(source)
    if at >= len(source):
        if source and not source.endswith("\n"):
            return source + nl + text + nl
        return source + text + nl
    return source[:at] + text + nl + source[at:]


def _first_code_offset(source: str) -> int | None:
    items = parse(source).items
    if not items:
        return None
    first = min(items, key=lambda it: it.span.start_pos)
    return first.span.start_pos


def add_point(source: str, name: str | None, pose: Sequence[float],
              joints: Sequence[float] | None, tool: str | None = "flange"
              ) -> tuple[str, str]:
    """Record a point (a new declaration) and return the new text and its name.

    ``name`` None takes the next free ``P<n>``. The declaration goes on its own
    line after the last point declaration; in a file without points, before the
    first statement (after the header comments); in an empty file, at the end.
    """
    decls = _decls(source)
    name = next_free_name(source) if name is None else _check_name(name)
    if name in {d.name for d in decls}:
        raise TeachError(f"a point named '{name}' already exists")
    text = format_point(name, pose, joints, tool)
    if decls:
        last = max(decls, key=lambda d: d.end)
        _, after = _line_bounds(source, last.start, last.end)
        return _insert_line(source, after, _indent_of(source, last.start) + text), name
    first = _first_code_offset(source)
    if first is None:
        return _insert_line(source, len(source), text), name
    ls, _ = _line_bounds(source, first, first)
    if ls == 0 and source.startswith("\ufeff"):
        ls = 1
    return _insert_line(source, ls, text), name


def insert_point(source: str, name: str | None, pose: Sequence[float],
                 joints: Sequence[float] | None, tool: str | None = "flange", *,
                 before: str | None = None, after: str | None = None) -> tuple[str, str]:
    """Like :func:`add_point` but placed before or after an existing point."""
    if (before is None) == (after is None):
        raise TeachError("insert_point needs exactly one of before= or after=")
    ref = _find(source, before or after)  # type: ignore[arg-type]
    name = next_free_name(source) if name is None else _check_name(name)
    if name in _names(source):
        raise TeachError(f"a point named '{name}' already exists")
    text = _indent_of(source, ref.start) + format_point(name, pose, joints, tool)
    ls, le = _line_bounds(source, ref.start, ref.end)
    if before is not None:
        if ls == 0 and source.startswith("\ufeff"):
            ls = 1
        return _insert_line(source, ls, text), name
    return _insert_line(source, le, text), name


def update_point(source: str, name: str, pose: Sequence[float] | None = None,
                 joints: Sequence[float] | None = None, tool: str | None = None) -> str:
    """Replace the values of a point (arguments left None keep their old value)."""
    d = _find(source, name)
    old = d.point
    if old is None and (pose is None or joints is None):
        raise TeachError(f"point '{name}' is malformed: give both its pose and its joints")
    new_pose = pose if pose is not None else old.pose  # type: ignore[union-attr]
    new_joints = joints if joints is not None else (old.joints if old else None)
    new_tool = tool if tool is not None else (old.tool if old else None)
    text = format_point(name, new_pose, new_joints, new_tool)
    return source[:d.start] + text + source[d.end:]


def _uses(source: str, name: str) -> list[tuple[int, int, int]]:
    """(start, end, line) of every use of point ``name`` by a statement.

    Token level, so statements with syntax errors count too. A name after
    ``Point`` declares, a name before ``:`` is a label, after ``Jump`` it names
    a label and after ``Tool``/``tool`` it names a tool: none of those is a use.
    """
    toks = tokenize(source).tokens
    out = []
    for i, t in enumerate(toks):
        if t.type != "NAME" or str(t) != name:
            continue
        prev = toks[i - 1].type if i > 0 else ""
        nxt = toks[i + 1].type if i + 1 < len(toks) else ""
        if prev in ("POINT", "JUMP", "TOOL") or nxt == "_COLON":
            continue
        out.append((t.start_pos, t.end_pos, t.line))  # type: ignore[arg-type]
    return out


def delete_point(source: str, name: str) -> str:
    """Remove a point's declaration; refused while a statement still uses it."""
    d = _find(source, name)
    uses = _uses(source, name)
    if uses:
        lines = ", ".join(str(u[2]) for u in uses)
        word = "line" if len(uses) == 1 else "lines"
        raise TeachError(f"point '{name}' is still used at {word} {lines}; change those "
                         f"statements first")
    ls, le = _line_bounds(source, d.start, d.end)
    before = source[ls:d.start]
    rest = source[d.end:le].strip()
    alone = before.strip("\ufeff \t") == "" and (rest == "" or rest.startswith(("//", "#")))
    if alone:
        keep = "\ufeff" if ls == 0 and source.startswith("\ufeff") else ""
        return source[:ls] + keep + source[le:]
    end = d.end
    while end < len(source) and source[end] in " \t":
        end += 1
    return source[:d.start] + source[end:]


def rename_point(source: str, old: str, new: str) -> str:
    """Rename a point and every statement that uses it."""
    d = _find(source, old)
    _check_name(new)
    if new == old:
        return source
    if new in _names(source):
        raise TeachError(f"a point named '{new}' already exists")
    edits = [(d.name_start, d.name_end)] + [(s, e) for s, e, _ in _uses(source, old)]
    out = source
    for s, e in sorted(set(edits), reverse=True):
        out = out[:s] + new + out[e:]
    return out
