"""The one diagnostic type of the program language, and how it is rendered.

Owns :class:`Diagnostic` (file, line, column, message, severity) and its
text form ``file:line:col: severity: message`` followed by the source line
and a caret under the column. Lines and columns are 1-based and count
characters (a UTF-8 BOM is not a column; a Chinese character is one column).
A source line longer than :data:`SHOWN_LINE_CHARS` is shown as a window
around the column, so printing stays fast on a 1 MB line.
"""

from __future__ import annotations

import unicodedata
from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import StrEnum


class Severity(StrEnum):
    ERROR = "error"
    WARNING = "warning"
    NOTE = "note"


_RANK = {Severity.ERROR: 0, Severity.WARNING: 1, Severity.NOTE: 2}
# Diagnostics of one kind listed before a single "... and N more" stands for the rest
# (the parser and the compiler both keep to it, so 20,000 of them cost 100).
DIAGNOSTICS_PER_KIND = 100
# Longer source lines are cut to a window of this many characters around the column.
SHOWN_LINE_CHARS = 160
_ELLIPSIS = "..."


@dataclass(frozen=True)
class Diagnostic:
    """A problem (or remark) at one place in a program file."""

    file: str
    line: int
    col: int
    message: str
    severity: Severity = Severity.ERROR
    # The text of the line, for the caret display; not part of the identity.
    source_line: str = field(default="", compare=False, repr=False)

    @property
    def is_error(self) -> bool:
        return self.severity == Severity.ERROR

    def header(self) -> str:
        return f"{self.file}:{self.line}:{self.col}: {self.severity}: {self.message}"

    def render(self) -> str:
        """The header, then the source line and a caret under the column."""
        if not self.source_line:
            return self.header()
        text, col = shown_window(self.source_line.rstrip("\r\n"), self.col)
        return f"{self.header()}\n{text}\n{caret_line(text, col)}"

    def __str__(self) -> str:
        return self.header()


def shown_window(text: str, col: int) -> tuple[str, int]:
    """``text`` cut to about :data:`SHOWN_LINE_CHARS` around ``col``, and the column in it."""
    if len(text) <= SHOWN_LINE_CHARS:
        return text, col
    start = max(0, min(col - 1 - SHOWN_LINE_CHARS // 2, len(text) - SHOWN_LINE_CHARS))
    end = start + SHOWN_LINE_CHARS
    shown = text[start:end]
    if start > 0:
        shown = _ELLIPSIS + shown
        col = col - start + len(_ELLIPSIS)
    if end < len(text):
        shown += _ELLIPSIS
    return shown, col


def caret_line(text: str, col: int) -> str:
    """Spaces up to ``col`` (1-based) then ``^``, matching how a terminal shows ``text``.

    Tabs are copied so the caret lines up whatever the tab width; wide East
    Asian characters take two cells in a terminal, so they get two spaces.
    """
    pad = []
    for ch in text[: max(col - 1, 0)]:
        if ch == "\t":
            pad.append("\t")
        elif unicodedata.east_asian_width(ch) in ("W", "F"):
            pad.append("  ")
        elif ch == "\ufeff" or unicodedata.combining(ch):
            continue
        else:
            pad.append(" ")
    return "".join(pad) + "^"


def sort_key(d: Diagnostic) -> tuple[str, int, int, int]:
    return (d.file, d.line, d.col, _RANK[d.severity])


def render_all(diagnostics: Iterable[Diagnostic]) -> str:
    return "\n".join(d.render() for d in diagnostics)


def count_by_severity(diagnostics: Iterable[Diagnostic]) -> dict[Severity, int]:
    out = {s: 0 for s in Severity}
    for d in diagnostics:
        out[d.severity] += 1
    return out


def plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"
