"""The command line's grammar as a user types it: negative numbers, counts, where options go,
where programs are found, empty lists and what the help says."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from er50hmi.cli import main
from er50hmi.paths import default_robot_file

Capsys = pytest.CaptureFixture[str]


def _narrow_robot(folder: Path) -> Path:
    """The shipped ER50 with J1 limited to +-90 deg."""
    text = default_robot_file().read_text(encoding="utf-8")
    narrowed = (text.replace("min_deg = [-180.0,", "min_deg = [-90.0,", 1)
                .replace("max_deg = [180.0,", "max_deg = [90.0,", 1))
    assert narrowed != text
    path = folder / "narrow.toml"
    path.write_text(narrowed, encoding="utf-8")
    return path


def _usage_error(args: list[str], capsys: Capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "usage:" in err
    return err


def test_negative_numbers_are_values_everywhere(tmp_path: Path, capsys: Capsys) -> None:
    assert main(["kin", "fk", "-1e1", "0", "0", "0", "30", "0", "--json"]) == 0
    sci = json.loads(capsys.readouterr().out)
    assert main(["kin", "fk", "-10", "0", "0", "0", "30", "0", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["pose"] == sci["pose"]
    assert sci["joints_deg"][0] == -10.0

    q = ["-1e1", "-.5", "90", "-2.5E1", "30", "-0"]
    assert main(["kin", "fk", *q, "--json"]) == 0
    pose = json.loads(capsys.readouterr().out)["pose"]
    values = [f"{pose[k]:.9e}" for k in ("x_mm", "y_mm", "z_mm", "a_deg", "b_deg", "c_deg")]
    assert any(v.startswith("-") for v in values)  # the pose itself has negative values
    assert main(["kin", "ik", *values, "--near", *q, "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["ok"] and res["joints_deg"] == pytest.approx([-10, -0.5, 90, -25, 30, 0],
                                                            abs=1e-6)

    prog = tmp_path / "cell.txt"
    prog.write_text("", encoding="utf-8")
    assert main(["points", str(prog), "add", "--joints", *q]) == 0
    assert "joints (-10, -0.5, 90, -25, 30, 0)" in prog.read_text(encoding="utf-8")
    assert main(["points", str(prog), "update", "P0", "--joints",
                 "-2e1", "0", "90", "0", "30", "0"]) == 0
    assert "joints (-20, 0, 90, 0, 30, 0)" in prog.read_text(encoding="utf-8")


@pytest.mark.parametrize(("args", "message"), [
    (["kin", "fk", "1", "2"], "6 joint values (J1..J6) needed, got 2"),
    (["kin", "fk"], "6 joint values (J1..J6) needed, got 0"),
    (["kin", "fk", "1", "2", "3", "4", "5", "6", "7"], "6 joint values (J1..J6) needed, got 7"),
    (["kin", "ik", "1039", "0", "1620"], "6 pose values (X Y Z A B C) needed, got 3"),
    (["kin", "ik", "1039", "0", "1620", "180", "90", "180", "--near", "-1"],
     "--near: 6 joint values (J1..J6) needed, got 1"),
    (["points", "x.txt", "add", "--joints", "-1", "2"],
     "--joints: 6 joint values (J1..J6) needed, got 2"),
    (["points", "x.txt", "update", "P0", "--joints"],
     "--joints: 6 joint values (J1..J6) needed, got 0"),
    (["kin", "fk", "1", "2", "3", "4", "5", "-inf"], "not a finite number: '-inf'"),
    (["kin", "fk", "1", "2", "3", "4", "5", "x"], "not a number: 'x'"),
    (["kin", "fk", "0", "0", "0", "0", "0", "-721"], "J6 = -721 deg is outside -720..720 deg"),
    (["kin", "ik", "0", "0", "0", "0", "0", "0", "--near", "1e308", "0", "0", "0", "0", "0"],
     "--near: J1 = 1e+308 deg is outside -720..720 deg"),
    (["kin", "ik", "1e6", "0", "0", "0", "0", "0"], "X = 1e+06 mm is outside -100000..100000 mm"),
    (["kin", "ik", "0", "0", "0", "0", "0", "-400"], "C = -400 deg is outside -360..360 deg"),
    (["points", "x.txt", "add", "--joints", "0", "1e300", "0", "0", "0", "0"],
     "--joints: J2 = 1e+300 deg is outside -720..720 deg"),
])
def test_wrong_counts_and_values_say_what_is_needed(args: list[str], message: str,
                                                    capsys: Capsys) -> None:
    assert message in _usage_error(args, capsys)


def test_robot_file_is_used_by_check_before_and_after_the_command(tmp_path: Path,
                                                                  capsys: Capsys) -> None:
    robot = str(_narrow_robot(tmp_path))
    prog = tmp_path / "far.txt"
    prog.write_text("MoveJ joints (120, 0, 0, 0, 0, 0), 10;\n", encoding="utf-8")
    assert main(["check", str(prog)]) == 0  # fine on the shipped robot
    capsys.readouterr()
    for args in (["--robot", robot, "check", str(prog)], ["check", str(prog), "--robot", robot],
                 ["check", "--robot", robot, str(prog)]):
        assert main(args) == 1, args
        assert "J1 = 120.000 deg is above max 90 deg" in capsys.readouterr().out
    for args in (["--robot", robot, "kin", "fk", "120", "0", "0", "0", "0", "0"],
                 ["kin", "--robot", robot, "fk", "120", "0", "0", "0", "0", "0"],
                 ["kin", "fk", "120", "0", "0", "0", "0", "0", "--robot", robot]):
        assert main(args) == 0, args
        assert "warning: J1 = 120.000 deg is above max 90 deg" in capsys.readouterr().out


def test_dir_works_before_and_after_the_command(tmp_path: Path, capsys: Capsys) -> None:
    folder = str(tmp_path / "progs")
    assert main(["--dir", folder, "programs", "new", "a"]) == 0
    assert main(["programs", "--dir", folder, "new", "b"]) == 0
    assert main(["programs", "new", "c", "--dir", folder]) == 0
    capsys.readouterr()
    for args in (["--dir", folder, "programs", "list"], ["programs", "list", "--dir", folder],
                 ["programs", "--dir", folder, "list"]):
        assert main(args) == 0
        listed = capsys.readouterr().out.split()
        assert {"a.txt", "b.txt", "c.txt"} <= set(listed), args
    for args in (["--dir", folder, "points", "a", "list"], ["points", "a", "list", "--dir", folder],
                 ["points", "--dir", folder, "a", "list"]):
        assert main(args) == 0, args
        assert "no points in" in capsys.readouterr().out


def test_points_run_and_check_find_programs_where_programs_puts_them(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Capsys) -> None:
    folder = tmp_path / "progs"
    elsewhere = tmp_path / "work"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    d = ["--dir", str(folder)]
    assert main([*d, "programs", "new", "cell1"]) == 0
    assert main([*d, "points", "cell1.txt", "add", "--joints", "0", "0", "90", "0", "30", "0"]) == 0
    assert main([*d, "points", "cell1", "add", "--name", "Home",
                 "--joints", "0", "0", "0", "0", "30", "0"]) == 0
    text = (folder / "cell1.txt").read_text(encoding="utf-8")
    assert "Point P0 = " in text and "Point Home = " in text
    capsys.readouterr()
    assert main([*d, "check", "cell1"]) == 0
    assert "checked 1 file: 0 errors" in capsys.readouterr().out

    # A path that exists as given wins over the programs folder.
    (elsewhere / "cell1.txt").write_text("// local\n", encoding="utf-8")
    assert main([*d, "points", "cell1.txt", "list"]) == 0
    assert "no points in cell1.txt" in capsys.readouterr().out
    assert main([*d, "points", "cell1", "list"]) == 0  # no file "cell1" here: the folder's
    assert "Home" in capsys.readouterr().out

    assert main([*d, "points", "nothere", "list"]) == 1
    err = capsys.readouterr().err
    assert "no program 'nothere'" in err and "nothere.txt" in err and str(folder) in err
    assert main([*d, "run", "nothere", "--fast"]) == 1
    assert "no program 'nothere'" in capsys.readouterr().err


def test_empty_lists_say_so(tmp_path: Path, capsys: Capsys) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["programs", "--dir", str(empty), "list"]) == 0
    assert capsys.readouterr().out.strip() == f"no programs in {empty}"
    prog = tmp_path / "blank.txt"
    prog.write_text("MoveJ joints (0, 0, 0, 0, 0, 0), 10;\n", encoding="utf-8")
    assert main(["points", str(prog), "list"]) == 0
    assert capsys.readouterr().out.strip() == f"no points in {prog}"


def test_help_says_the_rules(capsys: Capsys) -> None:
    def help_of(*args: str) -> str:
        with pytest.raises(SystemExit) as exc:
            main([*args, "--help"])
        assert exc.value.code == 0
        return " ".join(capsys.readouterr().out.split())

    run = help_of("run")
    assert "Real time is the default" in run and "--fast runs on simulated time" in run
    assert "approached first with a slow MoveJ, announced" in run
    rule = "a path that exists as given, else a name in the programs folder"
    assert rule in help_of("points")
    assert rule in help_of("check")
    assert "J1 J2 J3 J4 J5 J6" in help_of("kin", "fk")
    assert "--robot and --dir may also be given after the command" in help_of()
