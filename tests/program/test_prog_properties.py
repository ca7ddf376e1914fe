"""Property tests: whatever the text, the compiler answers with diagnostics.

Random bytes (decoded leniently), soups of the language's own tokens and
mutations of valid programs must never raise, never produce an "internal
compiler error", and every diagnostic must point into the text.
"""

from __future__ import annotations

from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from er50hmi.kinematics import Robot, load_robot
from er50hmi.paths import example_programs_dir
from er50hmi.program import compile_program
from er50hmi.program.lexer import split_lines
from er50hmi.program.syntax import parse

ROBOT: Robot = load_robot()
CASES = Path(__file__).parent / "cases"
SOURCES = [p.read_bytes().decode("utf-8-sig") for p in sorted(
    [*(CASES / "valid").glob("*.txt"), *example_programs_dir().glob("*.txt")])]
SETTINGS = settings(max_examples=120, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])

TOKENS = [
    "MoveJ", "movej", "MOVEL", "MoveL", "MoveC", "Wait", "Jump", "Speed", "Tool", "Point",
    "joints", "tool", "MoveX", "P0", "P1", "A", "点1", "loop", "flange", "(", ")", "[", "]",
    ",", ";", ":", "=", '"flange"', '"x', "0", "1", "-5", "100", "2.5", ".5", "1e3", "30 %",
    "50 mm/s", "2 s", "500 ms", "825.1916", "-577.8053", "992.966", "-160", "120", "145",
    "// c", "# c", "\n", "\r\n", "\r", " ", "\t", "1e999", "-1e400", "1e300", "；", "，", "@",
    "\ufeff", "\x00",
]


def _check(source: str) -> None:
    result = compile_program(source, file="prop.txt", robot=ROBOT)
    # Lines end at \n, \r\n or a lone \r, as in an editor; a BOM is not a column.
    lines = split_lines(source.removeprefix("\ufeff"))
    assert result.ok == (result.program is not None)
    for d in result.diagnostics:
        assert "internal compiler error" not in d.message, d.render()
        assert 1 <= d.line <= len(lines), d.render()
        assert 1 <= d.col <= len(lines[d.line - 1]) + 1, d.render()
        d.render()


@SETTINGS
@given(st.binary(max_size=400))
def test_random_bytes(data: bytes) -> None:
    _check(data.decode("utf-8", errors="replace"))


@SETTINGS
@given(st.text(max_size=200))
def test_random_text(text: str) -> None:
    _check(text)


@SETTINGS
@given(st.lists(st.sampled_from(TOKENS), max_size=60),
       st.lists(st.sampled_from([" ", "", "\n"]), min_size=60, max_size=60))
def test_token_soup(tokens: list[str], seps: list[str]) -> None:
    _check("".join(t + s for t, s in zip(tokens, seps, strict=False)))


@st.composite
def mutated(draw: st.DrawFn) -> str:
    src = draw(st.sampled_from(SOURCES))
    for _ in range(draw(st.integers(1, 4))):
        if not src:
            break
        i = draw(st.integers(0, len(src) - 1))
        j = draw(st.integers(i, min(len(src), i + 12)))
        op = draw(st.sampled_from(["delete", "insert", "replace", "duplicate", "swap"]))
        if op == "delete":
            src = src[:i] + src[j:]
        elif op == "insert":
            src = src[:i] + draw(st.sampled_from(TOKENS)) + src[i:]
        elif op == "replace":
            src = src[:i] + draw(st.sampled_from(TOKENS)) + src[j:]
        elif op == "duplicate":
            src = src[:i] + src[i:j] + src[i:]
        else:
            lines = src.split("\n")
            a = draw(st.integers(0, len(lines) - 1))
            b = draw(st.integers(0, len(lines) - 1))
            lines[a], lines[b] = lines[b], lines[a]
            src = "\n".join(lines)
    return src


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_valid_programs(source: str) -> None:
    _check(source)


@SETTINGS
@given(st.text(alphabet=st.sampled_from(list("MoveJL;[](),: P01\n#/\"")), max_size=120))
def test_parser_never_raises(text: str) -> None:
    parsed = parse(text)
    for issue in parsed.issues:
        assert issue.line >= 1 and issue.col >= 1
