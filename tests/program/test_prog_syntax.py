"""The scanner and the statement parser: positions, recovery, the pieces of text."""

from __future__ import annotations

from er50hmi.program.lexer import is_identifier, parse_number, split_statements, tokenize
from er50hmi.program.syntax import (
    Command,
    JointsLit,
    Label,
    Lst,
    Name,
    Num,
    PointSyntax,
    Str,
    Tup,
    parse,
    suggest,
)


def test_tokens_and_positions() -> None:
    lexed = tokenize('\ufeffMoveJ  P1, 30 %; // c\r\n  点1: Tool "flange";')
    toks = [(t.type, str(t), t.line, t.column) for t in lexed.tokens]
    assert toks == [("MOVEJ", "MoveJ", 1, 1), ("NAME", "P1", 1, 8), ("_COMMA", ",", 1, 10),
                    ("NUMBER", "30 %", 1, 12), ("SEMI", ";", 1, 16), ("NAME", "点1", 2, 3),
                    ("_COLON", ":", 2, 5), ("TOOL", "Tool", 2, 7), ("STRING", '"flange"', 2, 12),
                    ("SEMI", ";", 2, 20)]
    assert [c.text for c in lexed.comments] == ["// c"]
    assert not lexed.issues


def test_semicolons_in_comments_and_strings_do_not_split() -> None:
    lexed = tokenize('Tool "a;b"; // x; y\n# z;\nWait 1;')
    chunks = split_statements(lexed.tokens)
    assert [[str(t) for t in c.tokens] for c in chunks] == [["Tool", '"a;b"'], ["Wait", "1"]]


def test_numbers_and_units() -> None:
    assert parse_number("30 %") == (30.0, "%")
    assert parse_number("-1.5e2mm/s") == (-150.0, "mm/s")
    assert parse_number(".5") == (0.5, "")
    toks = [str(t) for t in tokenize("Wait 2 sec;").tokens]
    assert toks == ["Wait", "2", "sec", ";"]  # 's' of 'sec' is not a unit


def test_identifiers() -> None:
    assert is_identifier("P0") and is_identifier("点1") and is_identifier("_x")
    assert not is_identifier("1P") and not is_identifier("movel") and not is_identifier("a b")


def test_syntax_tree_shapes() -> None:
    parsed = parse('here: MoveL [P0, (1, 2, 3, 4, 5, 6)], 50 mm/s;\n'
                   'Point P0 = (1, 2, 3, 4, 5, 6) joints (0, 0, 0, 0, 30, 0) tool flange;\n'
                   'MoveJ joints (1, 2, 3, 4, 5, 6), 10;\nTool "t";\n')
    assert not parsed.issues
    label, movel, point, movej, tool = parsed.items
    assert isinstance(label, Label) and label.name == "here"
    assert isinstance(movel, Command) and movel.kind == "MoveL"
    lst, speed = movel.args
    assert isinstance(lst, Lst) and isinstance(lst.items[0], Name)
    assert isinstance(lst.items[1], Tup) and len(lst.items[1].items) == 6
    assert isinstance(speed, Num) and speed.value == 50 and speed.unit == "mm/s"
    assert movel.span.col == 7 and movel.semi_end > 0
    assert isinstance(point, PointSyntax) and point.joints is not None
    assert isinstance(point.tool, Name) and point.tool.text == "flange"
    assert isinstance(movej.args[0], JointsLit)  # type: ignore[union-attr]
    assert isinstance(tool.args[0], Str)  # type: ignore[union-attr]
    assert parsed.statement_count == 4


def test_recovery_reports_every_statement() -> None:
    parsed = parse("MoveL [A B];\nMoveX;\nWait 1\nWait 2;\nMoveL [A,;\n")
    assert [(i.line, i.col) for i in parsed.issues] == [(1, 10), (2, 1), (3, 7), (5, 10)]
    waits = [it for it in parsed.items if isinstance(it, Command) and it.kind == "Wait"]
    assert len(waits) == 2


def test_unknown_statement_inside_recovers_at_next_line() -> None:
    parsed = parse("Gripper open\nWait 1;\n")
    msgs = [i.message for i in parsed.issues]
    assert msgs[0].startswith("unknown statement 'Gripper'")
    assert "missing ';'" in msgs[1]
    assert any(isinstance(it, Command) and it.kind == "Wait" for it in parsed.items)


def test_suggest_is_case_insensitive() -> None:
    assert suggest("movex", ["MoveJ", "MoveL", "MoveC"]) == "MoveL"
    assert suggest("zzz", ["MoveJ"]) is None
