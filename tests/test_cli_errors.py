"""No traceback anywhere: every failure a user can provoke ends in one line and an exit code.

The cases of issue #7 section 5: a missing or bad ``--robot`` file for every
command, an output file that cannot be written (refused before anything
moves), a closed pipe, a symlink loop in the programs folder and Ctrl-C.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from er50hmi.cli import EXIT_BROKEN_PIPE, EXIT_INTERRUPTED, main

Capsys = pytest.CaptureFixture[str]
ER50HMI = str(Path(sys.executable).parent / "er50hmi")

# Two taught points near each other; the MoveL needs an approach from home.
SHORT = """\
Point P0 = (770.6494, 0, 1978.5546, 180, 80, 180) joints (0, 10, 10, 0, 30, 0) tool "flange";
Point P1 = (767.7168, 67.1665, 1978.5546, 180, 80, -175) joints (5, 10, 10, 0, 30, 0) tool "flange";
MoveJ P0, 50;
MoveL [P0, P1], 500;
"""


def _no_traceback(err: str) -> None:
    assert "Traceback" not in err and "internal error" not in err, err


@pytest.fixture
def short_program(tmp_path: Path) -> Path:
    path = tmp_path / "short.txt"
    path.write_text(SHORT, encoding="utf-8")
    return path


def _bad_robot_files(folder: Path) -> dict[str, Path]:
    folder.mkdir(exist_ok=True)
    garbage = folder / "garbage.toml"
    garbage.write_bytes(b"\xff\xfe not toml \x00")
    wrong = folder / "wrong.toml"
    wrong.write_text("[robot]\nname = 5\n[joints]\nmin_deg = 'low'\n", encoding="utf-8")
    return {"missing": folder / "missing.toml", "garbage": garbage, "wrong": wrong,
            "folder": folder}


@pytest.mark.parametrize("kind", ["missing", "garbage", "wrong", "folder"])
def test_a_bad_robot_file_is_one_line_for_every_command(kind: str, tmp_path: Path,
                                                        short_program: Path,
                                                        capsys: Capsys) -> None:
    robot = str(_bad_robot_files(tmp_path / "robots")[kind])
    prog = str(short_program)
    commands = [
        ["kin", "fk", "0", "0", "0", "0", "0", "0"],
        ["kin", "ik", "1039", "0", "1620", "180", "90", "180", "--all"],
        ["check", prog],
        ["run", prog, "--fast"],
        ["points", prog, "add", "--joints", "0", "0", "90", "0", "30", "0"],
        ["points", prog, "list"],
        ["programs", "list", "--dir", str(tmp_path)],
    ]
    assert main(["--robot", robot]) == 1  # no command: the demo uses the robot file too
    assert robot in capsys.readouterr().err
    for args in commands:
        for placed in (["--robot", robot, *args], [*args, "--robot", robot]):
            assert main(placed) == 1, placed
            cap = capsys.readouterr()
            _no_traceback(cap.err)
            lines = cap.err.strip().splitlines()
            assert len(lines) == 1 and robot in lines[0], (placed, cap.err)
            assert "running" not in cap.out  # nothing started
    assert short_program.read_text(encoding="utf-8") == SHORT


def test_a_bad_robot_file_through_the_real_entry(tmp_path: Path) -> None:
    res = subprocess.run([ER50HMI, "check", "x.txt", "--robot", str(tmp_path / "none.toml")],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 1
    assert res.stderr.strip() == f"er50hmi: {tmp_path / 'none.toml'}: robot file not found"


def _unwritable(tmp_path: Path) -> Path:
    """A report target the user may not write (root ignores permission bits: use /sys)."""
    if os.geteuid() == 0:
        return Path("/sys/er50hmi-report.md")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    return locked / "report.md"


@pytest.mark.parametrize(("option", "target", "message"), [
    ("--report", "nofolder/report.md", "the folder {tmp}/nofolder does not exist"),
    ("--plot", "nofolder/path.png", "the folder {tmp}/nofolder does not exist"),
    ("--record", "nofolder/trace.csv", "the folder {tmp}/nofolder does not exist"),
    ("--report", ".", "is a folder; give a file name"),
    ("--plot", ".", "is a folder; give a file name"),
    ("--report", "UNWRITABLE", "cannot be written"),
    ("--plot", "UNWRITABLE", "cannot be written"),
    ("--plot", "path.txt", "no image format for .txt; end the name in one of"),
    ("--report", "short.txt", "is the same file as the program"),
])
def test_an_output_that_cannot_be_written_is_refused_before_the_run(
        option: str, target: str, message: str, tmp_path: Path, short_program: Path,
        capsys: Capsys) -> None:
    if target == "UNWRITABLE":
        where = _unwritable(tmp_path)
        if option == "--plot":
            where = where.with_suffix(".png")
        shown = str(where)
    else:
        shown = str(tmp_path / target)
    assert main(["run", str(short_program), "--fast", option, shown]) == 2
    cap = capsys.readouterr()
    _no_traceback(cap.err)
    assert "running" not in cap.out
    assert cap.err.count("\n") == 1
    assert option in cap.err and "nothing was moved" in cap.err
    assert message.format(tmp=tmp_path) in cap.err
    assert short_program.read_text(encoding="utf-8") == SHORT
    assert not (tmp_path / "path.txt").exists()


def test_run_reads_only_a_regular_program_file_of_bounded_size(tmp_path: Path,
                                                               capsys: Capsys) -> None:
    fifo = tmp_path / "fifo.txt"
    os.mkfifo(fifo)
    big = tmp_path / "big.txt"
    big.write_text("Wait 1;\n" * 200_000, encoding="utf-8")  # 1.6 MB
    cases = ((fifo, "not a regular file"), (Path("/dev/zero"), "not a regular file"),
             (tmp_path, "Is a directory"), (big, "larger than the limit of 1,048,576"))
    for path, message in cases:
        assert main(["run", str(path), "--fast"]) == 1  # at once: no blocking read, no OOM
        cap = capsys.readouterr()
        _no_traceback(cap.err)
        assert str(path) in cap.err and message in cap.err, cap.err
        assert "running" not in cap.out


def test_a_closed_pipe_ends_quietly() -> None:
    args = [ER50HMI, "kin", "ik", "1039", "0", "1620", "180", "90", "180", "--all"]
    # The reader is gone before the command writes a byte: EPIPE for certain.
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == EXIT_BROKEN_PIPE
    assert err == ""
    # And as a user types it.
    res = subprocess.run(["bash", "-o", "pipefail", "-c", " ".join(args) + " | head -1"],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode in (0, EXIT_BROKEN_PIPE)
    assert res.stderr == "" and res.stdout.count("\n") == 1


def test_a_closed_pipe_during_a_run_stops_it_quietly() -> None:
    """The progress lines come from the program's thread: a failed one must not kill it."""
    tour = Path(__file__).resolve().parent.parent / "programs" / "movej_tour.txt"
    t0 = time.monotonic()
    # Real time: the third line is printed ~1.3 s in, long after head has gone.
    res = subprocess.run(["bash", "-o", "pipefail", "-c", f"{ER50HMI} run {tour} | head -2"],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == EXIT_BROKEN_PIPE, res.stderr
    assert res.stderr == ""
    # The first statement starts within a few cycles of the run (real time).
    assert re.match(r"  t=    0\.0\d\d s  line 10: MoveJ", res.stdout.splitlines()[1]), res.stdout
    assert time.monotonic() - t0 < 8.0  # stopped, not run to its end (9 s of motion)


def test_a_symlink_loop_in_the_programs_folder(tmp_path: Path, capsys: Capsys) -> None:
    folder = tmp_path / "progs"
    folder.mkdir()
    (folder / "loop").symlink_to("loop")
    (folder / "loop.txt").symlink_to("loop.txt")
    (folder / "good.txt").write_text("// fine\n", encoding="utf-8")
    d = ["--dir", str(folder)]
    assert main([*d, "programs", "list"]) == 0
    cap = capsys.readouterr()
    assert cap.out.split() == ["good.txt"]
    _no_traceback(cap.err)
    for args in (["points", "loop", "list"], ["points", "loop.txt", "add", "--joints",
                                              "0", "0", "90", "0", "30", "0"],
                 ["run", "loop", "--fast"]):
        assert main([*d, *args]) == 1, args
        cap = capsys.readouterr()
        _no_traceback(cap.err)
        assert "loop.txt" in cap.err and "Too many levels of symbolic links" in cap.err
    assert main([*d, "check", "loop"]) == 1
    assert "Too many levels of symbolic links" in capsys.readouterr().out
    for args in (["show", "loop"], ["delete", "loop.txt"], ["rename", "loop", "other"],
                 ["copy", "loop", "other"], ["copy", "good", "loop"], ["new", "loop"]):
        assert main([*d, "programs", *args]) == 1, args
        cap = capsys.readouterr()
        _no_traceback(cap.err)
        assert "loop.txt: Too many levels of symbolic links" in cap.err, (args, cap.err)
    assert sorted(p.name for p in folder.iterdir()) == ["good.txt", "loop", "loop.txt"]
    empty = tmp_path / "only-loops"
    empty.mkdir()
    (empty / "x.txt").symlink_to("x.txt")
    assert main(["programs", "list", "--dir", str(empty)]) == 0
    assert capsys.readouterr().out.strip() == f"no programs in {empty}"


def test_ctrl_c_during_a_run_stops_the_robot_and_exits_130(tmp_path: Path) -> None:
    prog = tmp_path / "long.txt"
    prog.write_text("MoveJ joints (0, 0, 10, 0, 30, 0), 1;\nWait 60;\n", encoding="utf-8")
    proc = subprocess.Popen([ER50HMI, "run", str(prog)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    try:
        line = proc.stdout.readline()
        while line and "line 1:" not in line:  # the motion has started (real time)
            line = proc.stdout.readline()
        assert line, "the run ended before its first statement"
        time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == EXIT_INTERRUPTED
    _no_traceback(err)
    assert err.strip().splitlines() == [
        "er50hmi run: interrupted: the robot was stopped on its path"]
    assert "(exit 130)" in out
