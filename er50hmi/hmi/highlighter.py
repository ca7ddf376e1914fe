"""Syntax colours of the program editor, from the language's own scanner.

Owns :class:`ProgramHighlighter`: each line is scanned with
:func:`er50hmi.program.lexer.tokenize` (no second grammar to drift from the
compiler's), statement keywords, clause keywords, numbers with their units,
strings, comments, labels and characters that are not in the language get
their own format. Every token of the language ends on its line, so a line is
highlighted on its own. The highlighter never uses the block state: the editor
keeps its breakpoints there.
"""

from __future__ import annotations

from PySide6.QtGui import QColor, QFont, QSyntaxHighlighter, QTextCharFormat, QTextDocument

from er50hmi.program.lexer import CLAUSE_KEYWORDS, STATEMENT_KEYWORDS, tokenize


def _fmt(color: str, *, bold: bool = False, italic: bool = False) -> QTextCharFormat:
    f = QTextCharFormat()
    f.setForeground(QColor(color))
    if bold:
        f.setFontWeight(QFont.Weight.Bold)
    f.setFontItalic(italic)
    return f


# Statements whose on / off argument is shown as a clause word.
_IO_STATEMENTS = ("SETDO", "WAITDI")


class ProgramHighlighter(QSyntaxHighlighter):
    """Colours one line at a time from the scanner's tokens."""

    def __init__(self, document: QTextDocument) -> None:
        super().__init__(document)
        self.formats = {
            "motion": _fmt("#1f4fa8", bold=True),     # MoveJ MoveL MoveC
            "statement": _fmt("#7a3e9d", bold=True),  # Wait Jump Speed Tool Point SetDO WaitDI
            "clause": _fmt("#7a3e9d"),                # joints, on / off of SetDO and WaitDI
            "number": _fmt("#0b7a6a"),
            "string": _fmt("#a35a00"),
            "comment": _fmt("#6b7280", italic=True),
            "label": _fmt("#b0357a", bold=True),
            "bad": _fmt("#c62828", bold=True),
        }
        self._statement = {k for k in STATEMENT_KEYWORDS}
        self._clause = set(CLAUSE_KEYWORDS)

    def kind_of(self, ttype: str) -> str | None:
        if ttype in ("MOVEJ", "MOVEL", "MOVEC"):
            return "motion"
        if ttype in self._statement:
            return "statement"
        if ttype in self._clause:
            return "clause"
        if ttype == "NUMBER":
            return "number"
        if ttype == "STRING":
            return "string"
        return None

    def highlightBlock(self, text: str) -> None:
        if not text.strip():
            return
        lexed = tokenize(text)
        toks = lexed.tokens
        statement = ""  # the keyword of the statement the token is in
        for i, tok in enumerate(toks):
            start = int(tok.start_pos or 0)
            length = int(tok.end_pos or start) - start
            kind = self.kind_of(tok.type)
            if tok.type in self._statement:
                statement = tok.type
            elif tok.type == "SEMI":
                statement = ""
            if (kind is None and tok.type == "NAME" and i + 1 < len(toks)
                    and toks[i + 1].type == "_COLON" and i == 0):
                kind = "label"
            elif (kind is None and tok.type == "NAME" and statement in _IO_STATEMENTS
                    and str(tok).lower() in ("on", "off")):
                kind = "clause"
            if kind is not None:
                self.setFormat(start, length, self.formats[kind])
        for c in lexed.comments:
            self.setFormat(c.start_pos, c.end_pos - c.start_pos, self.formats["comment"])
        for issue in lexed.issues:
            if issue.kind == "unexpected character":
                self.setFormat(issue.col - 1, 1, self.formats["bad"])
