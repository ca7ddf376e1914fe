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


def test_fifo_and_devices_are_refused_at_once(tmp_path: Path, robot: Robot) -> None:
    import os
    import threading

    fifo = tmp_path / "pipe.txt"
    os.mkfifo(fifo)
    out = io.StringIO()
    done: list[int] = []
    # A FIFO with no writer used to block forever, /dev/zero to fill the memory.
    t = threading.Thread(target=lambda: done.append(
        check_files([str(fifo), "/dev/zero"], out=out, robot=robot)), daemon=True)
    t.start()
    t.join(10.0)
    assert done == [1], "check blocked on a FIFO or a device"
    text = out.getvalue()
    assert f"{fifo}:1:1: error: cannot read the file: it is a FIFO (named pipe), not a " \
           "regular file" in text
    assert "/dev/zero:1:1: error: cannot read the file: it is a device, not a regular file" \
        in text


def test_a_program_over_the_size_limit_is_refused_unparsed(tmp_path: Path,
                                                           robot: Robot) -> None:
    from er50hmi.program.compiler import MAX_PROGRAM_BYTES

    big = tmp_path / "big.txt"
    big.write_bytes(b"Wait 1;\n" * (MAX_PROGRAM_BYTES // 8 + 1))
    size = big.stat().st_size
    out = io.StringIO()
    assert check_files([str(big)], out=out, robot=robot) == 1
    first = out.getvalue().splitlines()[0]
    assert first == (f"{big}:1:1: error: {big} is {size:,} bytes, larger than the limit of "
                     f"{MAX_PROGRAM_BYTES:,} bytes (1 MiB) for a program: it was not checked; "
                     f"split it into smaller programs")


def test_positions_count_lone_cr_and_crlf_line_ends(tmp_path: Path, robot: Robot) -> None:
    old_mac = tmp_path / "cr.txt"
    old_mac.write_bytes(b"Wait 1;\rWat 2;\rWait 3;\r")
    crlf_latin = tmp_path / "crlf.txt"
    crlf_latin.write_bytes(b"Wait 1;\r\nWait 2;\r\n// \xe9\r\n")
    cr_latin = tmp_path / "cr_latin.txt"
    cr_latin.write_bytes(b"Wait 1;\r// \xe9\r")
    out = io.StringIO()
    check_files([str(old_mac), str(crlf_latin), str(cr_latin)], out=out, robot=robot)
    lines = out.getvalue().splitlines()
    assert f"{old_mac}:2:1: error: unknown statement 'Wat'; did you mean Wait?" in lines
    assert lines[lines.index(f"{old_mac}:2:1: error: unknown statement 'Wat'; did you mean "
                             f"Wait?") + 1] == "Wat 2;"
    assert f"{crlf_latin}:3:4: error: not UTF-8 text: invalid continuation byte at byte " \
           "offset 21" in lines
    assert f"{cr_latin}:2:4: error: not UTF-8 text: invalid continuation byte at byte " \
           "offset 11" in lines
