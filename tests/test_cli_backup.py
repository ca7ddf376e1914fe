"""``er50hmi backup FILE`` and ``er50hmi restore FILE [--yes]`` as a user types them: a
round trip, the refusals with exit 1 and one line, usage errors with exit 2."""

from __future__ import annotations

import io
import tarfile
from pathlib import Path

import pytest

from er50hmi.cli import main

Capsys = pytest.CaptureFixture[str]


def _folders(tmp_path: Path) -> tuple[Path, Path, list[str]]:
    cell, programs = tmp_path / "cell", tmp_path / "programs"
    cell.mkdir()
    programs.mkdir()
    (cell / "frames.toml").write_text("format = 1\n# end of frames.toml\n")
    (programs / "pick.txt").write_text("MoveJ home;\n")
    return cell, programs, ["--cell-dir", str(cell), "--dir", str(programs)]


def _one_line_error(capsys: Capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def test_backup_then_restore_with_yes(tmp_path: Path, capsys: Capsys) -> None:
    _cell, programs, opts = _folders(tmp_path)
    archive = tmp_path / "b.tar.gz"
    assert main(["backup", str(archive), *opts]) == 0
    assert "wrote" in capsys.readouterr().out and archive.is_file()
    (programs / "pick.txt").write_text("MoveJ elsewhere;\n")
    assert main(["restore", str(archive), "--yes", *opts]) == 0
    out = capsys.readouterr().out
    assert "changed: programs/pick.txt" in out
    assert "pre-restore" in out and "restart er50hmi" in out
    assert (programs / "pick.txt").read_text() == "MoveJ home;\n"


def test_restore_without_yes_and_no_terminal_changes_nothing(
        tmp_path: Path, capsys: Capsys, monkeypatch: pytest.MonkeyPatch) -> None:
    _cell, programs, opts = _folders(tmp_path)
    archive = tmp_path / "b.tar.gz"
    assert main(["backup", str(archive), *opts]) == 0
    (programs / "pick.txt").write_text("mine\n")
    monkeypatch.setattr("sys.stdin", io.StringIO(""))
    capsys.readouterr()
    assert main(["restore", str(archive), *opts]) == 1
    assert "--yes" in _one_line_error(capsys)
    assert (programs / "pick.txt").read_text() == "mine\n"


def test_restore_refuses_a_damaged_archive_with_the_reason(
        tmp_path: Path, capsys: Capsys) -> None:
    _cell, _programs, opts = _folders(tmp_path)
    bad = tmp_path / "bad.tar.gz"
    with tarfile.open(bad, "w:gz") as tar:
        info = tarfile.TarInfo("../escape.txt")
        info.size = 1
        tar.addfile(info, io.BytesIO(b"x"))
    assert main(["restore", str(bad), "--yes", *opts]) == 1
    line = _one_line_error(capsys)
    assert str(bad) in line and "'..'" in line and "nothing was restored" in line
    assert main(["restore", str(tmp_path / "missing.tar.gz"), "--yes", *opts]) == 1
    assert "cannot read" in _one_line_error(capsys)


def test_backup_into_a_missing_folder_is_refused(tmp_path: Path, capsys: Capsys) -> None:
    _cell, _programs, opts = _folders(tmp_path)
    assert main(["backup", str(tmp_path / "no" / "b.tar.gz"), *opts]) == 1
    assert "does not exist" in _one_line_error(capsys)


@pytest.mark.parametrize("argv", [["backup"], ["restore"], ["backup", "a", "b"],
                                  ["restore", "a", "--force"]])
def test_usage_errors_exit_2(argv: list[str], capsys: Capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert "usage:" in capsys.readouterr().err
