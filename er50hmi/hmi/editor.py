"""The program editor widget: line numbers, breakpoints, running line, diagnostics, find.

Owns :class:`CodeEditor` (a ``QPlainTextEdit`` on a program's ``QTextDocument``)
and :class:`FindBar`. The left margin shows line numbers and the breakpoints (a
click toggles one); the line the program is executing is highlighted (green
while it runs, amber while paused) with an arrow in the margin; the compiler's
diagnostics are wavy-underlined at their columns (red errors, amber warnings,
blue notes) with the message as tooltip, in the text and in the margin.

A breakpoint belongs to its line's text block (kept in the block's user state,
which the highlighter never touches), so it moves with the line when lines are
inserted or removed above it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from PySide6.QtCore import QEvent, QPoint, QRect, QSize, Qt, Signal
from PySide6.QtGui import (
    QColor,
    QFont,
    QFontDatabase,
    QHelpEvent,
    QKeySequence,
    QMouseEvent,
    QPainter,
    QPaintEvent,
    QPolygon,
    QResizeEvent,
    QShortcut,
    QTextCharFormat,
    QTextCursor,
    QTextDocument,
    QTextFormat,
)
from PySide6.QtWidgets import (
    QCheckBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPlainTextDocumentLayout,
    QPlainTextEdit,
    QTextEdit,
    QToolButton,
    QToolTip,
    QWidget,
)

from er50hmi.program.diagnostics import Diagnostic, Severity
from er50hmi.program.lexer import tokenize

BREAKPOINT_STATE = 1       # QTextBlock.userState() of a line with a breakpoint
SEVERITY_COLORS = {Severity.ERROR: "#d32f2f", Severity.WARNING: "#d98e00",
                   Severity.NOTE: "#1e6fd0"}
RUNNING_COLOR = "#c8f0c8"
PAUSED_COLOR = "#ffe2a8"
CURRENT_LINE_COLOR = "#eef3fb"
FIND_COLOR = "#fff176"
_MARKS = 32     # margin pixels right of the numbers: breakpoint dot, then the run arrow


class _Margin(QWidget):
    def __init__(self, editor: CodeEditor) -> None:
        super().__init__(editor)
        self.editor = editor
        self.setMouseTracking(True)

    def sizeHint(self) -> QSize:
        return QSize(self.editor.margin_width(), 0)

    def paintEvent(self, e: QPaintEvent) -> None:
        self.editor.paint_margin(e)

    def mousePressEvent(self, e: QMouseEvent) -> None:
        if e.button() == Qt.MouseButton.LeftButton:
            self.editor.toggle_breakpoint_at_y(int(e.position().y()))

    def event(self, e: QEvent) -> bool:
        if e.type() == QEvent.Type.ToolTip:
            assert isinstance(e, QHelpEvent)
            text = self.editor.margin_tooltip(e.pos().y())
            if text:
                QToolTip.showText(e.globalPos(), text, self)
            else:
                QToolTip.hideText()
            return True
        return super().event(e)


class CodeEditor(QPlainTextEdit):
    """A plain-text program editor with the margin, running line and diagnostics."""

    breakpoints_changed = Signal()

    def __init__(self, document: QTextDocument | None = None,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        if document is not None:
            if not isinstance(document.documentLayout(), QPlainTextDocumentLayout):
                document.setDocumentLayout(QPlainTextDocumentLayout(document))
            self.setDocument(document)
        font = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
        font.setPointSize(max(font.pointSize(), 11))
        self.setFont(font)
        self.document().setDefaultFont(font)
        self.setLineWrapMode(QPlainTextEdit.LineWrapMode.NoWrap)
        self.setTabStopDistance(4 * self.fontMetrics().horizontalAdvance(" "))
        self._margin = _Margin(self)
        self._running_line = 0
        self._paused = False
        self._diagnostics: tuple[Diagnostic, ...] = ()
        self._diag_ranges: list[tuple[int, int, Diagnostic]] = []   # doc positions
        self._find_text = ""
        self._find_flags = QTextDocument.FindFlag(0)
        self._statement_lines: frozenset[int] | None = None
        self.blockCountChanged.connect(self._update_margin_width)
        self.updateRequest.connect(self._update_margin)
        self.cursorPositionChanged.connect(self._refresh_selections)
        self.document().contentsChange.connect(self._contents_change)
        self._update_margin_width()
        self._refresh_selections()

    # ---- margin -----------------------------------------------------------------------
    def margin_width(self) -> int:
        digits = max(3, len(str(max(1, self.blockCount()))))
        return _MARKS + 6 + self.fontMetrics().horizontalAdvance("9") * digits

    def _update_margin_width(self, *_: object) -> None:
        self.setViewportMargins(self.margin_width(), 0, 0, 0)

    def _update_margin(self, rect: QRect, dy: int) -> None:
        if dy:
            self._margin.scroll(0, dy)
        else:
            self._margin.update(0, rect.y(), self._margin.width(), rect.height())

    def resizeEvent(self, e: QResizeEvent) -> None:
        super().resizeEvent(e)
        cr = self.contentsRect()
        self._margin.setGeometry(QRect(cr.left(), cr.top(), self.margin_width(), cr.height()))

    def _line_at_y(self, y: int) -> int:
        """1-based line under margin coordinate ``y`` (0 when none)."""
        block = self.firstVisibleBlock()
        top = round(self.blockBoundingGeometry(block).translated(self.contentOffset()).top())
        while block.isValid():
            h = round(self.blockBoundingRect(block).height())
            if top <= y < top + h:
                return block.blockNumber() + 1
            top += h
            block = block.next()
        return 0

    def paint_margin(self, e: QPaintEvent) -> None:
        p = QPainter(self._margin)
        p.fillRect(e.rect(), QColor("#f0f2f5"))
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        fm = self.fontMetrics()
        width = self._margin.width()
        diag_lines: dict[int, Severity] = {}
        for d in self._diagnostics:
            old = diag_lines.get(d.line)
            if old is None or list(Severity).index(d.severity) < list(Severity).index(old):
                diag_lines[d.line] = d.severity
        block = self.firstVisibleBlock()
        top = round(self.blockBoundingGeometry(block).translated(self.contentOffset()).top())
        while block.isValid() and top <= e.rect().bottom():
            h = round(self.blockBoundingRect(block).height())
            if block.isVisible() and top + h >= e.rect().top():
                line = block.blockNumber() + 1
                sev = diag_lines.get(line)
                p.setPen(QColor(SEVERITY_COLORS[sev]) if sev else QColor("#7b8494"))
                p.drawText(0, top, width - _MARKS, fm.height(),
                           int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter),
                           str(line))
                cy = top + fm.height() // 2
                if block.userState() == BREAKPOINT_STATE:
                    valid = self._statement_lines is None or line in self._statement_lines
                    p.setPen(QColor("#9b1c1c"))
                    p.setBrush(QColor("#e53935") if valid else QColor("#f3b5b5"))
                    p.drawEllipse(width - _MARKS + 2, cy - 6, 12, 12)
                if line == self._running_line:
                    p.setPen(Qt.PenStyle.NoPen)
                    p.setBrush(QColor("#e09000") if self._paused else QColor("#1b8a3a"))
                    x = width - 14
                    p.drawPolygon(QPolygon([QPoint(x, cy - 6), QPoint(x + 13, cy),
                                            QPoint(x, cy + 6)]))
            top += h
            block = block.next()
        p.end()

    def margin_tooltip(self, y: int) -> str:
        line = self._line_at_y(y)
        if not line:
            return ""
        texts = [f"{d.severity}: {d.message}" for d in self._diagnostics if d.line == line]
        block = self.document().findBlockByNumber(line - 1)
        if block.userState() == BREAKPOINT_STATE:
            if self._statement_lines is not None and line not in self._statement_lines:
                texts.append(self.tr("Breakpoint on a line without a statement: it never "
                                     "stops the program"))
            else:
                texts.append(self.tr("Breakpoint (click to remove)"))
        elif not texts:
            texts.append(self.tr("Click to set a breakpoint"))
        return "\n".join(texts)

    # ---- breakpoints -----------------------------------------------------------------------
    def toggle_breakpoint_at_y(self, y: int) -> None:
        line = self._line_at_y(y)
        if line:
            self.toggle_breakpoint(line)

    def toggle_breakpoint(self, line: int) -> None:
        block = self.document().findBlockByNumber(line - 1)
        if not block.isValid():
            return
        block.setUserState(-1 if block.userState() == BREAKPOINT_STATE else BREAKPOINT_STATE)
        self._margin.update()
        self.breakpoints_changed.emit()

    def breakpoints(self) -> tuple[int, ...]:
        """The lines with a breakpoint, ascending."""
        out = []
        block = self.document().begin()
        while block.isValid():
            if block.userState() == BREAKPOINT_STATE:
                out.append(block.blockNumber() + 1)
            block = block.next()
        return tuple(out)

    def set_breakpoints(self, lines: Iterable[int]) -> None:
        wanted = set(lines)
        block = self.document().begin()
        while block.isValid():
            block.setUserState(BREAKPOINT_STATE if block.blockNumber() + 1 in wanted else -1)
            block = block.next()
        self._margin.update()
        self.breakpoints_changed.emit()

    def set_statement_lines(self, lines: Iterable[int] | None) -> None:
        """The lines that hold a statement (a breakpoint elsewhere is drawn pale)."""
        self._statement_lines = None if lines is None else frozenset(lines)
        self._margin.update()

    # ---- running line ------------------------------------------------------------------------
    @property
    def running_line(self) -> int:
        return self._running_line

    def set_running_line(self, line: int, paused: bool = False, follow: bool = True) -> None:
        """Highlight ``line`` as the one executing (0: none)."""
        if line == self._running_line and paused == self._paused:
            return
        self._running_line = line
        self._paused = paused
        if line and follow:
            block = self.document().findBlockByNumber(line - 1)
            if block.isValid():
                r = self.blockBoundingGeometry(block).translated(self.contentOffset())
                if r.top() < 0 or r.bottom() > self.viewport().height():
                    bar = self.verticalScrollBar()
                    bar.setValue(max(0, line - 1 - self._visible_lines() // 3))
        self._refresh_selections()
        self._margin.update()

    def _visible_lines(self) -> int:
        return max(1, self.viewport().height() // max(1, self.fontMetrics().height()))

    # ---- diagnostics -------------------------------------------------------------------------
    @property
    def diagnostics(self) -> tuple[Diagnostic, ...]:
        return self._diagnostics

    def set_diagnostics(self, diagnostics: Sequence[Diagnostic]) -> None:
        """Underline each diagnostic at its column: the token that starts there (one
        character when none does), to the end of the line at most."""
        self._diagnostics = tuple(diagnostics)
        doc = self.document()
        ranges: list[tuple[int, int, Diagnostic]] = []
        for d in self._diagnostics:
            block = doc.findBlockByNumber(d.line - 1)
            if not block.isValid():
                continue
            text = block.text()
            col = max(0, min(d.col - 1, max(len(text) - 1, 0)))
            length = _token_length(text, col)
            ranges.append((block.position() + col, max(1, length), d))
        self._diag_ranges = ranges
        self._refresh_selections()
        self._margin.update()

    def diagnostics_at(self, position: int) -> list[Diagnostic]:
        return [d for start, n, d in self._diag_ranges if start <= position < start + n]

    def _contents_change(self, position: int, removed: int, added: int) -> None:
        # Until the next compile, keep the underlines with the text they were about.
        delta = added - removed
        if not delta or not self._diag_ranges:
            return
        moved = []
        for start, n, d in self._diag_ranges:
            if start >= position + removed:
                start += delta
            elif start + n > position:
                continue   # the underlined text was edited: its diagnostic is stale
            moved.append((start, n, d))
        self._diag_ranges = moved
        self._refresh_selections()

    def event(self, e: QEvent) -> bool:
        if e.type() == QEvent.Type.ToolTip:
            assert isinstance(e, QHelpEvent)
            pos = self.viewport().mapFrom(self, e.pos())
            cur = self.cursorForPosition(pos)
            found = self.diagnostics_at(cur.position())
            if not found and cur.position() > 0:
                found = self.diagnostics_at(cur.position() - 1)
            if found:
                QToolTip.showText(e.globalPos(), "\n".join(
                    f"{d.severity}: {d.message}" for d in found), self)
            else:
                QToolTip.hideText()
            return True
        return super().event(e)

    # ---- find --------------------------------------------------------------------------------
    def find_text(self, text: str, backward: bool = False, case: bool = False) -> bool:
        """Select the next (previous) occurrence of ``text``, wrapping around."""
        self._find_text = text
        flags = QTextDocument.FindFlag(0)
        self._find_flags = (QTextDocument.FindFlag.FindCaseSensitively if case
                            else QTextDocument.FindFlag(0))
        self._refresh_selections()
        if not text:
            return False
        if backward:
            flags |= QTextDocument.FindFlag.FindBackward
        if case:
            flags |= QTextDocument.FindFlag.FindCaseSensitively
        if self.find(text, flags):
            return True
        cur = self.textCursor()
        cur.movePosition(QTextCursor.MoveOperation.End if backward
                         else QTextCursor.MoveOperation.Start)
        self.setTextCursor(cur)
        return self.find(text, flags)

    # ---- cursor -----------------------------------------------------------------------------
    def cursor_line(self) -> int:
        return self.textCursor().blockNumber() + 1

    def go_to(self, line: int, col: int = 1) -> None:
        """Put the cursor at ``line``:``col`` (1-based) and show it."""
        block = self.document().findBlockByNumber(max(0, line - 1))
        if not block.isValid():
            block = self.document().lastBlock()
        cur = QTextCursor(block)
        cur.movePosition(QTextCursor.MoveOperation.Right, QTextCursor.MoveMode.MoveAnchor,
                         max(0, min(col - 1, block.length() - 1)))
        self.setTextCursor(cur)
        self.centerCursor()
        self.setFocus()

    # ---- extra selections -----------------------------------------------------------------
    def _refresh_selections(self) -> None:
        sels: list[QTextEdit.ExtraSelection] = []
        cur_line = QTextEdit.ExtraSelection()
        cur_line.format.setBackground(QColor(CURRENT_LINE_COLOR))
        cur_line.format.setProperty(QTextFormat.Property.FullWidthSelection, True)
        c = self.textCursor()
        c.clearSelection()
        cur_line.cursor = c
        sels.append(cur_line)
        if self._running_line:
            block = self.document().findBlockByNumber(self._running_line - 1)
            if block.isValid():
                run = QTextEdit.ExtraSelection()
                run.format.setBackground(QColor(PAUSED_COLOR if self._paused
                                                else RUNNING_COLOR))
                run.format.setProperty(QTextFormat.Property.FullWidthSelection, True)
                run.cursor = QTextCursor(block)
                sels.append(run)
        if self._find_text and len(self._find_text) >= 1:
            cur = QTextCursor(self.document())
            for _ in range(500):
                cur = self.document().find(self._find_text, cur, self._find_flags)
                if cur.isNull():
                    break
                hit = QTextEdit.ExtraSelection()
                hit.format.setBackground(QColor(FIND_COLOR))
                hit.cursor = QTextCursor(cur)
                sels.append(hit)
        for start, n, d in self._diag_ranges:
            sel = QTextEdit.ExtraSelection()
            fmt = QTextCharFormat()
            fmt.setUnderlineStyle(QTextCharFormat.UnderlineStyle.WaveUnderline)
            fmt.setUnderlineColor(QColor(SEVERITY_COLORS[d.severity]))
            fmt.setToolTip(f"{d.severity}: {d.message}")
            sel.format = fmt
            cur = QTextCursor(self.document())
            cur.setPosition(start)
            cur.setPosition(min(start + n, self.document().characterCount() - 1),
                            QTextCursor.MoveMode.KeepAnchor)
            sel.cursor = cur
            sels.append(sel)
        self.setExtraSelections(sels)

    def underlines(self) -> list[tuple[int, int, int, QColor]]:
        """(line, first column, last column, colour) of every wavy underline shown."""
        out = []
        for sel in self.extraSelections():
            if sel.format.underlineStyle() != QTextCharFormat.UnderlineStyle.WaveUnderline:
                continue
            a, b = sel.cursor.selectionStart(), sel.cursor.selectionEnd()
            block = self.document().findBlock(a)
            col0 = a - block.position() + 1
            out.append((block.blockNumber() + 1, col0, col0 + (b - a) - 1,
                        sel.format.underlineColor()))
        return out


def _token_length(text: str, col: int) -> int:
    """Characters of the token of ``text`` that starts at (0-based) ``col``."""
    if not text:
        return 1
    # Scan from the column only (a token starts there): a 1 MB line costs no 1 MB scan.
    text, col = text[col:col + 400], 0
    lexed = tokenize(text)
    for tok in lexed.tokens:
        if int(tok.start_pos or 0) == col:
            return max(1, int(tok.end_pos or col + 1) - col)
    for c in lexed.comments:
        if c.start_pos == col:
            return c.end_pos - c.start_pos
    n = 0
    while col + n < len(text) and not text[col + n].isspace() and text[col + n] not in ",;()[]":
        n += 1
    return max(1, n)


class FindBar(QWidget):
    """Find in the current editor: text, next, previous, case; Escape closes."""

    closed = Signal()

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.editor: CodeEditor | None = None
        lay = QHBoxLayout(self)
        lay.setContentsMargins(4, 2, 4, 2)
        self.label = QLabel()
        self.field = QLineEdit()
        self.field.setClearButtonEnabled(True)
        self.prev = QToolButton()
        self.next = QToolButton()
        self.case = QCheckBox()
        self.result = QLabel()
        self.close_button = QToolButton()
        self.close_button.setText("×")
        for w in (self.label, self.field, self.prev, self.next, self.case, self.result):
            lay.addWidget(w)
        lay.addStretch(1)
        lay.addWidget(self.close_button)
        self.field.returnPressed.connect(lambda: self.search(False))
        self.field.textChanged.connect(lambda _: self.search(False, incremental=True))
        self.next.clicked.connect(lambda: self.search(False))
        self.prev.clicked.connect(lambda: self.search(True))
        self.close_button.clicked.connect(self.close_bar)
        QShortcut(QKeySequence(Qt.Key.Key_Escape), self, self.close_bar,
                  context=Qt.ShortcutContext.WidgetWithChildrenShortcut)
        self.retranslate()

    def retranslate(self) -> None:
        self.label.setText(self.tr("Find:"))
        self.prev.setText(self.tr("Previous"))
        self.next.setText(self.tr("Next"))
        self.case.setText(self.tr("Match case"))
        self.close_button.setToolTip(self.tr("Close (Esc)"))

    def open_on(self, editor: CodeEditor) -> None:
        self.editor = editor
        sel = editor.textCursor().selectedText()
        if sel and "\u2029" not in sel:
            self.field.setText(sel)
        self.show()
        self.field.setFocus()
        self.field.selectAll()

    def search(self, backward: bool, incremental: bool = False) -> bool:
        ed = self.editor
        if ed is None:
            return False
        text = self.field.text()
        if incremental:
            cur = ed.textCursor()
            cur.setPosition(cur.selectionStart())
            ed.setTextCursor(cur)
        found = ed.find_text(text, backward, self.case.isChecked())
        self.result.setText("" if found or not text else self.tr("not found"))
        return found

    def close_bar(self) -> None:
        if self.editor is not None:
            self.editor.find_text("")
            self.editor.setFocus()
        self.hide()
        self.closed.emit()


def mono_font() -> QFont:
    return QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
