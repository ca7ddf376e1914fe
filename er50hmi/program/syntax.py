"""The grammar (lark, LALR) and the syntax tree of the program language.

Owns the statement grammar, the cached parser and the recovery that lets one
pass report every syntax error: the token stream is cut at ``;`` and each
statement is parsed on its own, so an error in one statement never hides the
next. A missing ``;`` shows up as a statement that could have ended before the
next token (the next statement's keyword or label); it is reported just after
the last token of the unterminated statement and parsing resumes there.

Labels (``loop:``) are recognised before the parser runs: a name followed by
``:`` at the start of a statement. Everything after them is one statement.

The grammar is deliberately generic about argument shapes (any tuple, list,
name or number after a keyword): counting and typing arguments is left to the
compiler, which can then say "MoveJ expects 7 values ..., got 6" instead of
"unexpected ')'".

Cost is linear in the input: a statement is parsed from an iterator over the
token list, never from a copy of the rest of it, so a 1 MB line of statements
without ``;`` is as fast as the same statements on their own lines.
"""

from __future__ import annotations

import bisect
import dataclasses
import difflib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from functools import cache
from typing import NamedTuple

from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedInput
from lark.lexer import Lexer

from er50hmi.program.diagnostics import DIAGNOSTICS_PER_KIND
from er50hmi.program.lexer import (
    CANONICAL,
    STATEMENT_KEYWORDS,
    Chunk,
    parse_number,
    shown,
    split_statements,
    tokenize,
)

GRAMMAR = r"""
start: statement

?statement: command | point

command: (MOVEJ | MOVEL | MOVEC | WAIT | JUMP | SPEED | TOOL | SETDO | WAITDI) args?

point: POINT NAME _EQUAL tup joints? toolref?
toolref: TOOL (STRING | NAME)

args: arg (_COMMA arg)*
?arg: NUMBER        -> num
    | NAME          -> name
    | STRING        -> string
    | tup
    | lst
    | joints
tup: LPAR items? RPAR
lst: LSQB items? RSQB
items: arg (_COMMA arg)*
joints: JOINTS tup

%declare NAME NUMBER STRING MOVEJ MOVEL MOVEC WAIT JUMP SPEED TOOL POINT JOINTS SETDO WAITDI
%declare LPAR RPAR LSQB RSQB _COMMA _COLON _EQUAL
"""

STATEMENT_TYPES = frozenset(STATEMENT_KEYWORDS)
# The longest statement (MoveC with three pose literals) has about 60 tokens;
# a longer one is refused unparsed, so one huge line cannot cost seconds.
MAX_STATEMENT_TOKENS = 1_000


# ---- syntax tree -------------------------------------------------------------------
class Span(NamedTuple):
    """Where a node is; a NamedTuple, as one is made per token (cheaper than a frozen
    dataclass by a few microseconds, which a 1 MB file multiplies by a million)."""

    line: int
    col: int
    end_line: int
    end_col: int       # the column just after the last character
    start_pos: int     # character offsets into the source, end exclusive
    end_pos: int


@dataclass(frozen=True, slots=True)
class Num:
    value: float
    unit: str        # "" | "%" | "mm/s" | "s" | "ms"
    text: str
    span: Span


@dataclass(frozen=True, slots=True)
class Name:
    text: str
    span: Span


@dataclass(frozen=True, slots=True)
class Str:
    text: str        # without the quotes
    span: Span


@dataclass(frozen=True, slots=True)
class Tup:
    items: tuple[Arg, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Lst:
    items: tuple[Arg, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class JointsLit:
    values: Tup
    span: Span


Arg = Num | Name | Str | Tup | Lst | JointsLit


@dataclass(frozen=True, slots=True)
class Label:
    name: str
    span: Span


@dataclass(frozen=True, slots=True)
class Command:
    """A statement that starts with a keyword followed by arguments."""

    kind: str            # canonical keyword: "MoveJ", "Wait", ...
    keyword: str         # as written
    args: tuple[Arg, ...]
    span: Span           # from the keyword to the end of the last argument
    semi_end: int = -1   # offset just after its ';', or -1 when the ';' is missing


@dataclass(frozen=True, slots=True)
class PointSyntax:
    """``Point NAME = (pose) [joints (q)] [tool NAME|"NAME"]``."""

    keyword: str
    name: Name
    pose: Tup
    joints: Tup | None
    tool: Str | Name | None
    span: Span
    semi_end: int = -1


@dataclass(frozen=True, slots=True)
class BadStatement:
    """A statement that did not parse; kept so callers can count it."""

    span: Span


Item = Label | Command | PointSyntax | BadStatement


@dataclass(frozen=True, slots=True)
class SyntaxIssue:
    line: int
    col: int
    message: str
    severity: str = "error"
    kind: str = "syntax error"  # what repeats of it are counted as (for the cap)


@dataclass(frozen=True)
class Parsed:
    items: tuple[Item, ...]
    issues: tuple[SyntaxIssue, ...]
    # Issues over the per-kind cap, counted only: (kind, severity, count, line, col of the first).
    omitted: tuple[tuple[str, str, int, int, int], ...] = ()

    @property
    def statement_count(self) -> int:
        return sum(1 for it in self.items if not isinstance(it, Label))


# ---- parser ------------------------------------------------------------------------
class _TokenListLexer(Lexer):
    """Hands lark the tokens our own scanner made."""

    def __init__(self, lexer_conf: object) -> None:
        pass

    def lex(self, data: Iterable[Token]):  # type: ignore[override]
        return iter(data)


def _tok_span(first: Token, last: Token | None = None) -> Span:
    last = last or first
    return Span(first.line, first.column, last.end_line, last.end_column,  # type: ignore[arg-type]
                first.start_pos, last.end_pos)  # type: ignore[arg-type]


def _join(a: Span, b: Span) -> Span:
    return Span(a.line, a.col, b.end_line, b.end_col, a.start_pos, b.end_pos)


class _Build(Transformer):
    """Builds the syntax tree while LALR parses (no intermediate lark tree)."""

    def __init__(self) -> None:
        super().__init__(visit_tokens=False)

    def start(self, c: list) -> Item:
        return c[0]  # type: ignore[no-any-return]

    def num(self, c: list) -> Num:
        tok = c[0]
        value, unit = parse_number(str(tok))
        return Num(value, unit, str(tok), _tok_span(tok))

    def name(self, c: list) -> Name:
        return Name(str(c[0]), _tok_span(c[0]))

    def string(self, c: list) -> Str:
        return Str(str(c[0])[1:-1], _tok_span(c[0]))

    def items(self, c: list) -> tuple:
        return tuple(c)

    def tup(self, c: list) -> Tup:
        inner = c[1] if len(c) == 3 else ()
        return Tup(inner, _tok_span(c[0], c[-1]))

    def lst(self, c: list) -> Lst:
        inner = c[1] if len(c) == 3 else ()
        return Lst(inner, _tok_span(c[0], c[-1]))

    def joints(self, c: list) -> JointsLit:
        kw, tup = c
        return JointsLit(tup, _join(_tok_span(kw), tup.span))

    def args(self, c: list) -> tuple:
        return tuple(c)

    def toolref(self, c: list) -> tuple[str, Str | Name]:
        tok = c[1]
        if tok.type == "STRING":
            return ("tool", Str(str(tok)[1:-1], _tok_span(tok)))
        return ("tool", Name(str(tok), _tok_span(tok)))

    def command(self, c: list) -> Command:
        kw: Token = c[0]
        args: tuple[Arg, ...] = c[1] if len(c) > 1 else ()
        span = _tok_span(kw)
        if args:
            span = _join(span, args[-1].span)
        return Command(STATEMENT_KEYWORDS[kw.type], str(kw), args, span)

    def point(self, c: list) -> PointSyntax:
        kw, name_tok, pose = c[0], c[1], c[2]
        joints: Tup | None = None
        tool: Str | Name | None = None
        last: Span = pose.span
        for extra in c[3:]:
            if isinstance(extra, JointsLit):
                joints = extra.values
                last = extra.span
            else:
                tool = extra[1]
                last = tool.span
        return PointSyntax(str(kw), Name(str(name_tok), _tok_span(name_tok)), pose, joints,
                           tool, _join(_tok_span(kw), last))


@cache
def _parser() -> Lark:
    return Lark(GRAMMAR, parser="lalr", lexer=_TokenListLexer, transformer=_Build())


# ---- messages ------------------------------------------------------------------------
_EXPECTED_NAMES = {
    "NAME": "a name", "NUMBER": "a number", "STRING": "a string", "LPAR": "'('",
    "RPAR": "')'", "LSQB": "'['", "RSQB": "']'", "_COMMA": "','", "_COLON": "':'",
    "_EQUAL": "'='", "$END": "';'",
    **{k: f"'{v}'" for k, v in CANONICAL.items()},
    "TOOL_CLAUSE": "'tool'",
}
_EXPECTED_ORDER = list(_EXPECTED_NAMES)


def describe_token(tok: Token) -> str:
    if tok.type == "NAME":
        return f"name '{shown(str(tok))}'"
    if tok.type == "NUMBER":
        return f"number {shown(str(tok))}"
    if tok.type == "STRING":
        return f"string {shown(str(tok))}"
    if tok.type == "$END":
        return "end of statement"
    return f"'{tok}'"


def describe_expected(expected: set[str] | frozenset[str]) -> str:
    names = [_EXPECTED_NAMES[e] for e in _EXPECTED_ORDER if e in expected]
    names = list(dict.fromkeys(names))
    if not names:
        return "something else"
    if len(names) == 1:
        return names[0]
    return ", ".join(names[:-1]) + " or " + names[-1]


SUGGEST_CUTOFF = 0.6
# At most this many names are compared per did-you-mean, nearest in length
# first: a program with 10,000 labels must not cost 10,000 comparisons per typo.
SUGGEST_MAX_CANDIDATES = 200


def suggest(word: str, choices: Iterable[str]) -> str | None:
    """The closest of ``choices`` to ``word`` (case-insensitive), if any is close."""
    lowered = {c.lower(): c for c in choices}
    found = difflib.get_close_matches(word.lower(), list(lowered), n=1, cutoff=SUGGEST_CUTOFF)
    return lowered[found[0]] if found else None


class NameIndex:
    """Did-you-mean over many names (labels, points) in bounded time.

    Up to :data:`SUGGEST_MAX_CANDIDATES` names, every one is compared (the
    same answer as :func:`suggest`). Beyond, a word is compared with its
    neighbours in two sorted orders: by the names themselves (sharing the
    longest prefix) and by the names reversed (sharing the longest suffix),
    so a typo anywhere but at both ends still finds its name among 10,000.
    Each look-up costs O(log n) plus a fixed number of comparisons; answers
    are cached.
    """

    def __init__(self, names: Iterable[str]) -> None:
        unique = list(dict.fromkeys(names))
        self._all = unique if len(unique) <= SUGGEST_MAX_CANDIDATES else None
        self._prefix = sorted((n.lower(), n) for n in unique)
        self._suffix = sorted((n.lower()[::-1], n) for n in unique)
        self._prefix_keys = [k for k, _ in self._prefix]
        self._suffix_keys = [k for k, _ in self._suffix]
        self._cache: dict[str, str | None] = {}

    def _candidates(self, word: str) -> list[str]:
        if self._all is not None:
            return self._all
        side = SUGGEST_MAX_CANDIDATES // 4
        out: list[str] = []
        for keys, table, key in ((self._prefix_keys, self._prefix, word.lower()),
                                 (self._suffix_keys, self._suffix, word.lower()[::-1])):
            i = bisect.bisect_left(keys, key)
            out.extend(name for _, name in table[max(0, i - side):i + side])
        return out

    def suggest(self, word: str) -> str | None:
        if word not in self._cache:
            picked = self._candidates(word)
            self._cache[word] = suggest(word, picked) if picked else None
        return self._cache[word]


def unknown_statement_message(word: str) -> str:
    guess = suggest(word, list(STATEMENT_KEYWORDS.values()))
    msg = f"unknown statement '{shown(word)}'"
    if guess:
        msg += f"; did you mean {guess}?"
    return msg


# ---- recovery parse ------------------------------------------------------------------
def _acceptable(exc: UnexpectedInput) -> set[str]:
    """The terminals the parser could really take at the error.

    LALR merges look-aheads of similar states, so ``exc.expected`` can list
    tokens that would fail a step later; asking the interactive parser is exact.
    """
    ip = getattr(exc, "interactive_parser", None)
    if ip is not None:
        try:
            return set(ip.accepts())
        except Exception:
            pass
    return set(getattr(exc, "expected", ()) or ())


def _from(toks: list[Token], start: int, stop: int) -> Iterator[Token]:
    """toks[start:stop] without copying, and without skipping ``start`` items first
    (which ``itertools.islice`` does: quadratic over a long chunk)."""
    return (toks[i] for i in range(start, stop))


def _after(tok: Token) -> tuple[int, int]:
    return tok.end_line, tok.end_column  # type: ignore[return-value]


def _starts_statement(toks: list[Token], k: int) -> bool:
    """Token k looks like the start of a new statement (keyword or label)."""
    t = toks[k]
    if t.type in STATEMENT_TYPES:
        return True
    return t.type == "NAME" and k + 1 < len(toks) and toks[k + 1].type == "_COLON"


def _next_statement_on_new_line(toks: list[Token], k: int) -> int | None:
    for i in range(max(k, 1), len(toks)):
        if toks[i].line > toks[i - 1].end_line and _starts_statement(toks, i):  # type: ignore[operator]
            return i
    return None


class _ChunkParser:
    def __init__(self) -> None:
        self.items: list[Item] = []
        self.issues: list[SyntaxIssue] = []
        self.counts: dict[tuple[str, str], int] = {}
        self.first_omitted: dict[tuple[str, str], tuple[int, int]] = {}
        self.parser = _parser()

    def room(self, kind: str, severity: str = "error") -> bool:
        return self.counts.get((kind, severity), 0) < DIAGNOSTICS_PER_KIND

    def issue(self, line: int, col: int, message: str, severity: str = "error",
              kind: str = "syntax error") -> None:
        key = (kind, severity)
        n = self.counts.get(key, 0)
        self.counts[key] = n + 1
        if n < DIAGNOSTICS_PER_KIND:
            self.issues.append(SyntaxIssue(line, col, message, severity, kind))
        else:
            self.first_omitted.setdefault(key, (line, col))

    def omitted(self) -> tuple[tuple[str, str, int, int, int], ...]:
        return tuple((kind, sev, self.counts[(kind, sev)] - DIAGNOSTICS_PER_KIND, line, col)
                     for (kind, sev), (line, col) in self.first_omitted.items())

    def missing_semi(self, last: Token) -> None:
        line, col = _after(last)
        self.issue(line, col, "missing ';' at the end of the statement", kind="missing ';'")

    def bad(self, toks: list[Token]) -> None:
        self.items.append(BadStatement(_tok_span(toks[0], toks[-1])))

    def chunk(self, chunk: Chunk) -> None:
        toks = chunk.tokens
        if not toks:
            if chunk.semi is not None:
                self.issue(chunk.semi.line, chunk.semi.column,  # type: ignore[arg-type]
                           "empty statement: a ';' with nothing before it", "warning",
                           "empty statement")
            return
        i = 0
        n = len(toks)
        while i < n:
            j = i
            while j + 1 < n and toks[j].type == "NAME" and toks[j + 1].type == "_COLON":
                self.items.append(Label(str(toks[j]), _tok_span(toks[j], toks[j + 1])))
                j += 2
            if j >= n:
                return  # labels only: they need no ';'
            first = toks[j]
            if first.type not in STATEMENT_TYPES:
                if first.type == "NAME" and j + 1 < n and toks[j + 1].type == "_EQUAL":
                    msg = (f"unknown statement '{shown(str(first))}'; a point declaration "
                           f"starts with Point: Point {shown(str(first))} = (x, y, z, a, b, c) "
                           f"...")
                elif first.type == "NAME":
                    msg = (unknown_statement_message(str(first))
                           if self.room("unknown statement") else "")
                else:
                    msg = (f"a statement starts with a keyword such as MoveJ, MoveL or Wait, "
                           f"not {describe_token(first)}")
                self.issue(first.line, first.column, msg,  # type: ignore[arg-type]
                           kind="unknown statement")
                i = self._resume(toks, j + 1, j)
                continue
            if n - j > MAX_STATEMENT_TOKENS:
                nxt = _next_statement_on_new_line(toks, j + 1)
                end = nxt if nxt is not None else n
                if end - j > MAX_STATEMENT_TOKENS:
                    self.issue(first.line, first.column,  # type: ignore[arg-type]
                               f"{self._kind_prefix(first)}the statement is too long: "
                               f"{end - j:,} tokens (at most {MAX_STATEMENT_TOKENS:,}); it was "
                               f"not parsed", kind="statement too long")
                    self.items.append(BadStatement(_tok_span(first, toks[end - 1])))
                    if nxt is not None:
                        self.missing_semi(toks[nxt - 1])
                    i = end
                    continue
            i = self._statement(chunk, toks, j)

    def _resume(self, toks: list[Token], k: int, start: int) -> int:
        """Skip a broken statement; resume at a statement that begins a later line."""
        nxt = _next_statement_on_new_line(toks, k)
        if nxt is None:
            self.bad(toks[start:])
            return len(toks)
        self.bad(toks[start:nxt])
        self.missing_semi(toks[nxt - 1])
        return nxt

    def _statement(self, chunk: Chunk, toks: list[Token], j: int) -> int:
        n = len(toks)
        try:
            item = self.parser.parse(_from(toks, j, len(toks)))  # type: ignore[arg-type]
        except UnexpectedInput as exc:
            return self._recover(chunk, toks, j, exc)
        self._add(item, chunk.semi)
        if chunk.semi is None:
            self.missing_semi(toks[-1])
        return n

    def _add(self, item: Item, semi: Token | None) -> None:
        if semi is not None and isinstance(item, (Command, PointSyntax)):
            item = dataclasses.replace(item, semi_end=semi.end_pos)
        self.items.append(item)

    def _kind_prefix(self, first: Token) -> str:
        return f"{STATEMENT_KEYWORDS.get(first.type, str(first))}: "

    def _recover(self, chunk: Chunk, toks: list[Token], j: int, exc: UnexpectedInput) -> int:
        n = len(toks)
        tok: Token | None = getattr(exc, "token", None)
        k = n
        if tok is not None and tok.type != "$END":
            k = next((i for i in range(j, n) if toks[i].start_pos == tok.start_pos), n)
            # A statement that parses up to a new line or the next statement lacks its
            # ';' (asked first: the exact expected set below is the costly part).
            if 0 < k - j < n - j and (tok.line > toks[k - 1].end_line  # type: ignore[operator]
                                      or (_starts_statement(toks, k) and k - j > 1)):
                try:
                    item = self.parser.parse(_from(toks, j, k))  # type: ignore[arg-type]
                except UnexpectedInput:
                    item = None
                if item is not None:
                    self._add(item, None)
                    self.missing_semi(toks[k - 1])
                    return k
        # Over the cap the message is only counted: skip the costly exact expected set.
        expected = _acceptable(exc) if self.room("syntax error") else set()
        prefix = self._kind_prefix(toks[j])
        if toks[j].type == "POINT" and "TOOL" in expected:
            expected = (expected - {"TOOL"}) | {"TOOL_CLAUSE"}
        if tok is None or tok.type == "$END":
            last = toks[-1]
            if chunk.semi is not None:
                line, col = chunk.semi.line, chunk.semi.column
                where = "before ';'"
            else:
                line, col = _after(last)
                where = "at the end of the file"
            self.issue(line, col, f"{prefix}the statement ends too early: expected "  # type: ignore[arg-type]
                                  f"{describe_expected(expected)} {where}")
            self.bad(toks[j:])
            return n
        if k >= n:
            self.issue(tok.line, tok.column, f"{prefix}unexpected {describe_token(tok)}")  # type: ignore[arg-type]
            self.bad(toks[j:])
            return n
        msg = f"{prefix}unexpected {describe_token(tok)}; expected {describe_expected(expected)}"
        if tok.type == "NAME":
            words = [_EXPECTED_NAMES[e].strip("'") for e in expected
                     if e in CANONICAL or e == "TOOL_CLAUSE"]
            guess = suggest(str(tok), words) if words else None
            if guess:
                msg += f" (did you mean '{guess}'?)"
        self.issue(tok.line, tok.column, msg)  # type: ignore[arg-type]
        return self._resume(toks, k + 1, j)


def parse(text: str) -> Parsed:
    """Parse a whole program; never raises. Every syntax problem is an issue."""
    lexed = tokenize(text)
    p = _ChunkParser()
    for li in lexed.issues:
        p.issue(li.line, li.col, li.message, kind=li.kind)
    for chunk in split_statements(lexed.tokens):
        p.chunk(chunk)
    return Parsed(tuple(p.items), tuple(p.issues), p.omitted())
