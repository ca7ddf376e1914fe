"""Tokens of the program language: the scanner and the split into statements.

Owns the lexical rules (names, numbers with optional units, strings, comments,
punctuation, the case-insensitive keywords) and the split of the token stream
at ``;`` into statement chunks. The scanner never fails: a character that is
not in the language becomes a diagnostic and is skipped, so the parser always
gets a token stream and the compiler can report every error in one pass.

Positions are 1-based lines and columns counted in characters; a leading
UTF-8 BOM is skipped and does not count as a column. A line ends at ``\\n``,
``\\r\\n`` or a lone ``\\r`` (old Mac files), the same three an editor
breaks lines at, so every position names a line the user can see
(:func:`split_lines` is the one definition).

Numbers are checked here for what does not depend on their meaning: a number
too large for a double (``1e999``) is a diagnostic at its own position; the
compiler checks the range each use allows.
"""

from __future__ import annotations

import math
import re
import unicodedata
from dataclasses import dataclass
from typing import NamedTuple

from lark import Token

# Keyword spellings as the manual writes them; matched case-insensitively.
STATEMENT_KEYWORDS: dict[str, str] = {
    "MOVEJ": "MoveJ",
    "MOVEL": "MoveL",
    "MOVEC": "MoveC",
    "WAIT": "Wait",
    "JUMP": "Jump",
    "SPEED": "Speed",
    "TOOL": "Tool",
    "POINT": "Point",
    "SETDO": "SetDO",
    "WAITDI": "WaitDI",
}
CLAUSE_KEYWORDS: dict[str, str] = {"JOINTS": "joints"}
CANONICAL: dict[str, str] = {**STATEMENT_KEYWORDS, **CLAUSE_KEYWORDS}
_KEYWORD_TYPE: dict[str, str] = {k.lower(): k for k in CANONICAL}

# Full-width punctuation an IME slips in; read as its ASCII twin after an error.
_WIDE = {"（": "(", "）": ")", "［": "[", "］": "]", "【": "[", "】": "]", "，": ",",
         "；": ";", "：": ":", "＝": "=", "、": ","}
_PUNCT_TYPE = {"(": "LPAR", ")": "RPAR", "[": "LSQB", "]": "RSQB", ",": "_COMMA",
               ":": "_COLON", "=": "_EQUAL", ";": "SEMI"}

_NUMBER_BODY = r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
# A unit may follow a number on the same line; the look-ahead keeps "s" of "sec" a name.
_UNIT = r"(?:[ \t]*(?P<unit>%|mm/s|ms|s)(?![\w/]))?"
_MASTER = re.compile(
    r"(?P<ws>[ \t\f\v\ufeff\u00a0\u3000]+)"
    r"|(?P<nl>\r\n|\r|\n)"
    r"|(?P<comment>(?://|#)[^\r\n]*)"
    rf"|(?P<number>{_NUMBER_BODY}{_UNIT})"
    r"|(?P<name>[^\W\d]\w*)"
    r"|(?P<string>\"[^\"\r\n]*\"?)"
    r"|(?P<punct>[()\[\],;:=])"
    r"|(?P<wide>[（）［］【】，；：＝、])"
    # A run of characters none of the above can start: one diagnostic, one match
    # (a 1 MB line of '@' must not cost a million of either).
    r"|(?P<bad>(?:(?![ \t\f\v\ufeff\u00a0\u3000\r\n#\"()\[\],;:=（）［］【】，；：＝、]|//"
    r"|[+-]?\.?[0-9]|[^\W\d])(?s:.))+)"
)
NUMBER_RE = re.compile(rf"(?P<value>{_NUMBER_BODY}){_UNIT}")
_LINE_END = re.compile(r"\r\n|\r|\n")
# Names and numbers longer than this are shortened in messages (a 1 MB name stays readable).
SHOWN_CHARS = 40
# A statement has at most about 60 tokens; after this many without a ';' the scanner
# skips to the next ';' (a 1 MB line of '(' costs no million tokens).
MAX_TOKENS_WITHOUT_SEMI = 10_000


def split_lines(text: str) -> list[str]:
    """The lines of ``text`` as the scanner counts them (``\\n``, ``\\r\\n`` or ``\\r``)."""
    return _LINE_END.split(text)


def line_col(text: str, offset: int) -> tuple[int, int]:
    """1-based line and column of character ``offset`` in ``text`` (BOM not a column)."""
    head = text[:offset]
    ends = list(_LINE_END.finditer(head))
    line = len(ends) + 1
    start = ends[-1].end() if ends else 0
    col = offset - start + 1
    if not ends and head.startswith("\ufeff"):
        col -= 1
    return line, max(col, 1)


def shown(text: str) -> str:
    """A name's or number's text for a message, shortened when it is very long."""
    if len(text) <= SHOWN_CHARS:
        return text
    return f"{text[:SHOWN_CHARS - 20]}... ({len(text):,} characters)"


@dataclass(frozen=True)
class LexIssue:
    line: int
    col: int
    message: str
    kind: str = "unexpected character"  # what repeats of it are counted as


@dataclass(frozen=True)
class Comment:
    text: str  # including the // or # marker
    line: int
    col: int
    start_pos: int
    end_pos: int


class Chunk(NamedTuple):
    """The tokens of one statement (plus any labels before it) and its ``;``.

    A NamedTuple: a file of 1,000,000 ``;`` makes as many (a frozen dataclass
    costs microseconds more each)."""

    tokens: list[Token]
    semi: Token | None  # None: the file ended before a ';'


@dataclass(frozen=True)
class Lexed:
    tokens: list[Token]      # significant tokens, including SEMI
    comments: list[Comment]
    issues: list[LexIssue]


def _char_name(ch: str) -> str:
    if ch.isprintable():
        return f"'{ch}' (U+{ord(ch):04X})" if ord(ch) > 127 else f"'{ch}'"
    name = unicodedata.name(ch, "")
    return f"U+{ord(ch):04X}" + (f" {name}" if name else "")


def _unexpected(run: str) -> str:
    first = _char_name(run[0])
    if len(run) == 1:
        return f"unexpected character {first}"
    if run.count(run[0]) == len(run):
        return f"unexpected character {first}, {len(run):,} times in a row"
    return f"{len(run):,} unexpected characters, from {first} on"


def tokenize(text: str) -> Lexed:
    """Scan ``text`` into tokens; never raises."""
    tokens: list[Token] = []
    comments: list[Comment] = []
    issues: list[LexIssue] = []
    line = 1
    line_start = 0
    # Column 1 is the first character after a BOM, so line 1 starts one later.
    if text.startswith("\ufeff"):
        line_start = 1
    append = tokens.append
    keyword_type = _KEYWORD_TYPE
    match = _MASTER.match
    pos = 0
    size = len(text)
    since_semi = 0
    while pos < size:
        m = match(text, pos)
        if m is None:  # cannot happen: "bad" takes any character the others do not
            pos += 1
            continue
        kind = m.lastgroup
        start = m.start()
        pos = end = m.end()
        if kind == "ws":
            continue
        if kind == "nl":
            line += 1
            line_start = end
            continue
        col = start - line_start + 1
        if since_semi >= MAX_TOKENS_WITHOUT_SEMI and kind != "comment":
            # Far beyond any statement: skip to the next ';' without making tokens.
            semi = text.find(";", start)
            stop = size if semi < 0 else semi
            issues.append(LexIssue(line, col, f"more than {MAX_TOKENS_WITHOUT_SEMI:,} tokens "
                                              f"without a ';': the text up to the next ';' is "
                                              f"skipped", "too many tokens"))
            for nl in _LINE_END.finditer(text, start, stop):
                line += 1
                line_start = nl.end()
            pos = stop
            since_semi = 0
            continue
        value = m.group()
        if kind == "name":
            ttype = keyword_type.get(value.lower(), "NAME")
        elif kind == "number":
            ttype = "NUMBER"
            if not math.isfinite(parse_number(value)[0]):
                issues.append(LexIssue(line, col, f"number {shown(value)} is out of range "
                                                  f"(numbers must be within ±1.8e308)",
                                       "number out of range"))
        elif kind == "punct":
            ttype = _PUNCT_TYPE[value]
        elif kind == "comment":
            comments.append(Comment(value, line, col, start, end))
            continue
        elif kind == "string":
            ttype = "STRING"
            if len(value) < 2 or not value.endswith('"'):
                issues.append(LexIssue(line, col, "unterminated string: a '\"' is missing "
                                                  "before the end of the line",
                                       "unterminated string"))
                value += '"'
        elif kind == "wide":
            ascii_twin = _WIDE[value]
            issues.append(LexIssue(line, col, f"full-width {_char_name(value)} is not part of "
                                              f"the language; write '{ascii_twin}'",
                                   "full-width punctuation"))
            ttype = _PUNCT_TYPE[ascii_twin]
            value = ascii_twin
        else:
            issues.append(LexIssue(line, col, _unexpected(value)))
            continue
        since_semi = 0 if ttype == "SEMI" else since_semi + 1
        append(Token(ttype, value, start, line, col, line, col + (end - start), end))
    return Lexed(tokens, comments, issues)


def split_statements(tokens: list[Token]) -> list[Chunk]:
    """Cut the token stream after every ``;``; the last chunk may lack one."""
    chunks: list[Chunk] = []
    current: list[Token] = []
    for tok in tokens:
        if tok.type == "SEMI":
            chunks.append(Chunk(current, tok))
            current = []
        else:
            current.append(tok)
    if current:
        chunks.append(Chunk(current, None))
    return chunks


def parse_number(text: str) -> tuple[float, str]:
    """Value and unit ("" if none) of a NUMBER token's text."""
    m = NUMBER_RE.fullmatch(text)
    if m is None:  # the scanner only makes NUMBER tokens that match
        raise ValueError(f"not a number token: {text!r}")
    return float(m.group("value")), m.group("unit") or ""


def is_identifier(name: str) -> bool:
    """A valid point or label name: a letter (any script) then letters, digits or ``_``."""
    m = _MASTER.fullmatch(name)
    return bool(m and m.lastgroup == "name" and name.lower() not in _KEYWORD_TYPE)
