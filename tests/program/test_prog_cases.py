"""The language tests as data: every file under ``cases/`` is one test.

``cases/valid/*.txt`` must compile without errors; ``cases/invalid/*.txt``
must fail. A file's first comment block states what it expects, one line
per diagnostic::

    // expect: 3:12: missing ';'
    // expect: 7:1: warning: unreachable statement

(line, column, optional severity (default error), a substring of the
message). Every error and warning the compiler reports must be expected;
notes need only be listed when a test wants them. ``// tools: name = (x, y,
z, a, b, c)`` passes an extra tool frame to the compiler.
``cases/invalid_path/`` needs the motion planner and is skipped without it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import pytest

from er50hmi.kinematics import Robot
from er50hmi.program import Diagnostic, compile_program

CASES = Path(__file__).parent / "cases"

_EXPECT = re.compile(r"expect:\s*(\d+):(\d+):\s*(?:(error|warning|note):\s*)?(.*?)\s*$")
_TOOLS = re.compile(r"tools:\s*(\S+)\s*=\s*\(([^)]*)\)")


@dataclass(frozen=True)
class Expected:
    line: int
    col: int
    severity: str
    text: str

    def matches(self, d: Diagnostic) -> bool:
        return (d.line, d.col, str(d.severity)) == (self.line, self.col, self.severity) \
            and self.text in d.message


def header(text: str) -> tuple[list[Expected], dict[str, tuple[float, ...]]]:
    """The expectations and tools of the first comment block."""
    expected: list[Expected] = []
    tools: dict[str, tuple[float, ...]] = {}
    for raw in text.lstrip("\ufeff").splitlines():
        line = raw.strip()
        if not line:
            continue
        if not line.startswith(("//", "#")):
            break
        m = _EXPECT.search(line)
        if m:
            expected.append(Expected(int(m[1]), int(m[2]), m[3] or "error", m[4]))
        t = _TOOLS.search(line)
        if t:
            tools[t[1]] = tuple(float(v) for v in t[2].split(","))
    return expected, tools


def _cases(folder: str) -> list[Path]:
    return sorted((CASES / folder).glob("*.txt"))


def _compile(path: Path, robot: Robot) -> tuple[list[Expected], tuple[Diagnostic, ...]]:
    data = path.read_bytes()
    text = data.decode("utf-8-sig")
    expected, tools = header(text)
    result = compile_program(text, file=path.name, robot=robot, tools=tools)
    assert not any("internal compiler error" in d.message for d in result.diagnostics)
    assert result.ok == (result.program is not None)
    return expected, result.diagnostics


def _explain(diags: tuple[Diagnostic, ...]) -> str:
    return "\n".join(d.render() for d in diags) or "(no diagnostics)"


def _check(path: Path, robot: Robot, *, valid: bool) -> None:
    expected, diags = _compile(path, robot)
    for e in expected:
        assert any(e.matches(d) for d in diags), \
            f"{path.name}: expected {e.line}:{e.col}: {e.severity}: {e.text!r}\n{_explain(diags)}"
    for d in diags:
        if d.severity == "note":
            continue
        assert any(e.matches(d) for e in expected), \
            f"{path.name}: unexpected diagnostic\n{d.render()}\nall:\n{_explain(diags)}"
    errors = [d for d in diags if d.severity == "error"]
    if valid:
        assert not errors, _explain(diags)
    else:
        assert errors, f"{path.name}: compiled without errors"


@pytest.mark.parametrize("path", _cases("valid"), ids=lambda p: p.name)
def test_valid(path: Path, robot: Robot) -> None:
    _check(path, robot, valid=True)


@pytest.mark.parametrize("path", _cases("invalid"), ids=lambda p: p.name)
def test_invalid(path: Path, robot: Robot) -> None:
    _check(path, robot, valid=False)


@pytest.mark.parametrize("path", _cases("invalid_path"), ids=lambda p: p.name)
def test_invalid_path(path: Path, robot: Robot) -> None:
    _check(path, robot, valid=False)


def test_enough_cases() -> None:
    assert len(_cases("invalid")) + len(_cases("invalid_path")) >= 20
    assert len(_cases("valid")) >= 8
    for path in _cases("invalid") + _cases("invalid_path"):
        expected, _ = header(path.read_bytes().decode("utf-8-sig"))
        assert expected, f"{path.name} states no expected diagnostics in its first comment"
