"""``check_files`` (the CLI's ``er50hmi check``): output, summary, exit status."""

from __future__ import annotations

import io
from pathlib import Path

from er50hmi.kinematics import Robot
from er50hmi.paths import example_programs_dir
from er50hmi.program import check_files


def test_clean_files_return_0(robot: Robot) -> None:
    out = io.StringIO()
    files = sorted(str(p) for p in example_programs_dir().glob("*.txt"))
    assert check_files(files, out=out, robot=robot) == 0
    assert out.getvalue().strip() == f"checked {len(files)} files: 0 errors, 0 warnings, 0 notes"


def test_errors_are_printed_with_caret_and_return_1(tmp_path: Path, robot: Robot) -> None:
    bad = tmp_path / "bad.txt"
    bad.write_text("MoveX P1;\nWait 1\n", encoding="utf-8")
    out = io.StringIO()
    assert check_files([str(bad)], out=out, robot=robot) == 1
    lines = out.getvalue().splitlines()
    assert lines[0] == f"{bad}:1:1: error: unknown statement 'MoveX'; did you mean MoveL?"
    assert lines[1:3] == ["MoveX P1;", "^"]
    assert lines[3] == f"{bad}:2:7: error: missing ';' at the end of the statement"
    assert lines[-1] == "checked 1 file: 2 errors, 0 warnings, 0 notes (1 file with errors)"


def test_unreadable_and_non_utf8_files_are_diagnostics(tmp_path: Path, robot: Robot) -> None:
    latin = tmp_path / "latin.txt"
    latin.write_bytes(b"Wait 1;\n// \xe9t\xe9\n")
    folder = tmp_path / "folder.txt"
    folder.mkdir()
    out = io.StringIO()
    code = check_files([str(latin), str(tmp_path / "missing.txt"), str(folder)], out=out,
                       robot=robot)
    assert code == 1
    text = out.getvalue()
    assert f"{latin}:2:4: error: not UTF-8 text: invalid continuation byte at byte offset 11" \
        in text
    assert f"{tmp_path / 'missing.txt'}:1:1: error: cannot read the file:" in text
    assert f"{folder}:1:1: error: cannot read the file:" in text
    assert "Traceback" not in text
    assert text.splitlines()[-1].startswith("checked 3 files: 3 errors")


def test_bom_file_and_warnings_only(tmp_path: Path, robot: Robot) -> None:
    f = tmp_path / "w.txt"
    f.write_bytes(b"\xef\xbb\xbfloop: Wait 1;\r\nJump loop;\r\nWait 2;\r\n")
    out = io.StringIO()
    assert check_files([f], out=out, robot=robot) == 0
    assert "3:1: warning: unreachable statement" in out.getvalue()
