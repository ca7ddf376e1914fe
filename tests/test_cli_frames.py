"""``er50hmi frames ...`` as a user types it: set then list, delete and select, calibration
from joints recovering a known TCP and user frame, refusals that save nothing, and check
and run using the cell folder's tool table."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from er50hmi.cellfolder import CellFolder
from er50hmi.cli import main
from er50hmi.kinematics import Robot, invert, load_robot

Capsys = pytest.CaptureFixture[str]

TCP_MM = np.array([12.5, -30.0, 180.0])
TIP_MM = np.array([1300.0, 100.0, 1000.0])


@pytest.fixture(scope="module")
def robot() -> Robot:
    return load_robot()


def _frames(cell: Path, *args: str) -> int:
    return main(["frames", *args, "--cell-dir", str(cell)])


def _one_line_error(capsys: Capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def _usage_error(args: list[str], capsys: Capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "usage:" in err and "Traceback" not in err
    return err.strip().splitlines()[-1]


def _touch_joints(robot: Robot, n: int = 4, tilt_deg: float = 30.0) -> list[list[float]]:
    """In-range joints putting the TCP of TCP_MM on TIP_MM from n orientations (tool z
    down, tilted towards n azimuths, turned about the tool axis), as an operator would."""
    tool = np.eye(4)
    tool[:3, 3] = TCP_MM
    rng = np.random.default_rng(n)
    down = Rotation.from_euler("y", 180.0, degrees=True)
    joints = []
    for k in range(n):
        az = 2.0 * math.pi * k / n
        tilt = Rotation.from_rotvec(math.radians(tilt_deg) * np.array([math.cos(az),
                                                                       math.sin(az), 0.0]))
        spin = Rotation.from_euler("z", rng.uniform(-90.0, 90.0), degrees=True)
        tcp2base = np.eye(4)
        tcp2base[:3, :3], tcp2base[:3, 3] = (tilt * down * spin).as_matrix(), TIP_MM
        res = robot.inverse(tcp2base @ invert(tool), near=[0.0, 0.0, 0.0, 0.0, 90.0, 0.0])
        assert res.ok, res.reason
        joints.append([float(v) for v in res.q_deg])
    return joints


def _joint_args(joints: list[list[float]]) -> list[str]:
    out: list[str] = []
    for q in joints:
        out += ["--joints", *(repr(v) for v in q)]
    return out


def test_set_then_list_shows_it(tmp_path: Path, capsys: Capsys) -> None:
    cell = tmp_path / "cell"
    assert _frames(cell, "list") == 0
    assert capsys.readouterr().out.startswith(f"no frames in {cell}")
    assert not cell.exists()   # listing never creates the folder
    # Negative numbers are values; --cell-dir goes before the command too.
    assert main(["--cell-dir", str(cell), "frames", "set", "grip", "--tool",
                 "0", "-12.5", "180", "0", "0", "-90"]) == 0
    assert "defined tool grip = 0.000 -12.500 180.000 0.000 0.000 -90.000" in \
        capsys.readouterr().out
    assert _frames(cell, "set", "table", "--user", "800", "-1e2", "500", "0", "0", "90") == 0
    assert _frames(cell, "select", "--tool", "grip") == 0
    assert "active: tool grip, frame base" in capsys.readouterr().out
    assert _frames(cell, "list") == 0
    rows = {}
    for line in capsys.readouterr().out.splitlines():
        parts = line.removeprefix("*").split()
        if len(parts) >= 8 and parts[0] in ("tool", "user"):
            rows[parts[1]] = line
    assert rows["grip"].startswith("* tool") and "-12.500" in rows["grip"]
    assert rows["flange"].startswith("  tool") and rows["flange"].endswith("(robot file)")
    assert rows["table"].startswith("  user") and "-100.000" in rows["table"]
    # Replacing says so.
    assert _frames(cell, "set", "grip", "--tool", "0", "0", "200", "0", "0", "0") == 0
    assert capsys.readouterr().out.startswith("replaced tool grip")


def test_delete_and_select_say_what_happens(tmp_path: Path, capsys: Capsys) -> None:
    cell = tmp_path / "cell"
    assert _frames(cell, "set", "grip", "--tool", "0", "0", "180", "0", "0", "0") == 0
    assert _frames(cell, "set", "table", "--user", "800", "0", "500", "0", "0", "0") == 0
    assert _frames(cell, "select", "--tool", "grip", "--frame", "table") == 0
    capsys.readouterr()
    assert _frames(cell, "delete", "grip", "--tool") == 0
    assert "it was the active tool: the robot file's tool flange is active now" in \
        capsys.readouterr().out
    assert _frames(cell, "delete", "table", "--user") == 0
    assert "the base frame is active now" in capsys.readouterr().out
    assert _frames(cell, "delete", "flange", "--tool") == 1
    assert "robot file's tool and cannot be deleted" in _one_line_error(capsys)
    assert _frames(cell, "delete", "table", "--user") == 1
    assert "no user frame 'table'" in _one_line_error(capsys)
    assert _frames(cell, "select", "--frame", "bench") == 1
    assert "no frame 'bench' (known: base, tool)" in _one_line_error(capsys)
    assert _frames(cell, "select") == 2
    assert "--tool NAME or --frame NAME" in _one_line_error(capsys)


@pytest.mark.parametrize("name", ["base", "tool", " x", "x" * 65, "flange", ""])
def test_names_outside_the_rules_are_refused(tmp_path: Path, capsys: Capsys,
                                             name: str) -> None:
    cell = tmp_path / "cell"
    assert _frames(cell, "set", name, "--tool", "0", "0", "1", "0", "0", "0") == 1
    line = _one_line_error(capsys)
    assert line.startswith("er50hmi frames set: ")
    assert repr(name) in line or "robot file's tool" in line
    assert not cell.exists()


def test_bad_numbers_are_usage_errors(tmp_path: Path, capsys: Capsys) -> None:
    cell = str(tmp_path / "cell")
    err = _usage_error(["frames", "set", "g", "--tool", "0", "0", "1e6", "0", "0", "0",
                        "--cell-dir", cell], capsys)
    assert "--tool: Z = 1e+06 mm is outside" in err
    err = _usage_error(["frames", "set", "g", "--user", "0", "0", "1", "--cell-dir", cell],
                       capsys)
    assert "--user: 6 pose values (X Y Z A B C) needed, got 3" in err
    err = _usage_error(["frames", "set", "g", "--cell-dir", cell], capsys)
    assert "one of the arguments --tool --user is required" in err
    err = _usage_error(["frames", "calibrate-tool", "t", "--joints", "0", "0", "nan", "0",
                        "0", "0", "--cell-dir", cell], capsys)
    assert "not a finite number: 'nan'" in err
    err = _usage_error(["frames", "calibrate-user", "u", "--origin", "0", "0",
                        "--cell-dir", cell], capsys)
    assert "--origin: 3 point values (X Y Z) needed, got 2" in err
    assert not Path(cell).exists()


def test_calibrate_tool_recovers_a_known_tcp_and_saves_it(tmp_path: Path, capsys: Capsys,
                                                          robot: Robot) -> None:
    cell = tmp_path / "cell"
    joints = _touch_joints(robot)
    assert _frames(cell, "calibrate-tool", "pen", *_joint_args(joints)) == 0
    out = capsys.readouterr().out
    assert out.count("): residual 0.000 mm") == 4 and "point 4 (joints" in out
    assert "TCP of pen in the flange frame: x y z = 12.500 -30.000 180.000 mm" in out
    assert "tip at 1300.000 100.000 1000.000 mm" in out
    saved = CellFolder(cell).load_frames(robot).table.get("tool", "pen")
    assert saved is not None
    np.testing.assert_allclose(saved.pose[:3], TCP_MM, atol=0.01)
    np.testing.assert_allclose(saved.pose[3:], 0.0, atol=1e-9)
    # Now a tool of the cell: the same touch from joints lands on the tip.
    tcp = robot.forward(joints[0], robot.pose_to_matrix(saved.pose))[:3, 3]
    np.testing.assert_allclose(tcp, TIP_MM, atol=0.01)


def test_a_degenerate_calibration_is_refused_and_saves_nothing(tmp_path: Path,
                                                               capsys: Capsys,
                                                               robot: Robot) -> None:
    cell = tmp_path / "cell"
    same = [[0.0, 0.0, 90.0, 0.0, 30.0, float(k)] for k in range(4)]   # turned 0..3 deg
    assert _frames(cell, "calibrate-tool", "pen", *_joint_args(same)) == 1
    line = _one_line_error(capsys)
    assert line.startswith("er50hmi frames calibrate-tool: refused: orientations too similar")
    assert line.endswith("nothing was saved")
    assert not cell.exists()
    # A tip that moved: the residuals are shown, the point named, nothing saved.
    moved = _touch_joints(robot)
    moved[2][0] += 0.5
    assert _frames(cell, "calibrate-tool", "pen", *_joint_args(moved)) == 1
    captured = capsys.readouterr()
    assert "point 3 (joints" in captured.out
    assert "do not meet at one tip" in captured.err and "nothing was saved" in captured.err
    assert not cell.exists()
    assert _frames(cell, "calibrate-tool", "pen", *_joint_args(moved[:3])) == 2
    assert "--joints given 3 time(s): at least 4 needed" in _one_line_error(capsys)


def test_calibrate_user_from_points_and_from_joints(tmp_path: Path, capsys: Capsys,
                                                    robot: Robot) -> None:
    cell = tmp_path / "cell"
    assert _frames(cell, "calibrate-user", "table", "--origin", "800", "-200", "500",
                   "--x-point", "1200", "-200", "500", "--xy-point", "900", "100", "500") == 0
    assert "saved user frame table = 800.000 -200.000 500.000" in capsys.readouterr().out
    table = CellFolder(cell).load_frames(robot).table.get("user", "table")
    assert table is not None
    frame = robot.pose_to_matrix(table.pose)
    np.testing.assert_allclose(frame[:3, :3], np.eye(3), atol=1e-9)
    # From joints: the TCP of the active tool (here a 100 mm tool along the flange z).
    assert _frames(cell, "set", "probe", "--tool", "0", "0", "100", "0", "0", "0") == 0
    assert _frames(cell, "select", "--tool", "probe") == 0
    q = ([0.0, 0.0, 90.0, 0.0, 30.0, 0.0], [20.0, 0.0, 90.0, 0.0, 30.0, 0.0],
         [0.0, 10.0, 80.0, 0.0, 30.0, 0.0])
    probe = robot.pose_to_matrix((0, 0, 100, 0, 0, 0))
    points = [robot.forward(j, probe)[:3, 3] for j in q]
    capsys.readouterr()
    assert _frames(cell, "calibrate-user", "fixture",
                   "--joints-origin", *map(str, q[0]), "--joints-x", *map(str, q[1]),
                   "--joints-xy", *map(str, q[2])) == 0
    out = capsys.readouterr().out
    assert "the TCP of the active tool probe" in out
    saved = CellFolder(cell).load_frames(robot).table.get("user", "fixture")
    assert saved is not None
    np.testing.assert_allclose(saved.pose[:3], points[0], atol=0.01)
    # Collinear points: refused, nothing saved.
    before = (cell / "frames.toml").read_bytes()
    assert _frames(cell, "calibrate-user", "line", "--origin", "0", "0", "0", "--x-point",
                   "100", "0", "0", "--xy-point", "200", "0.5", "0") == 1
    assert "refused: the three points are (nearly) on one line" in _one_line_error(capsys)
    assert (cell / "frames.toml").read_bytes() == before
    assert _frames(cell, "calibrate-user", "u", "--origin", "0", "0", "0",
                   "--joints-origin", *map(str, q[0]), "--x-point", "1", "0", "0",
                   "--xy-point", "0", "1", "0") == 2
    assert "give --origin or --joints-origin, not both" in _one_line_error(capsys)


PROGRAM = """Tool grip;
MoveJ joints (0, 0, 90, 0, 30, 0), 50;
MoveJ joints (10, 0, 90, 0, 30, 0), 50;
"""


def test_check_and_run_use_the_tool_table(tmp_path: Path, capsys: Capsys) -> None:
    cell = tmp_path / "cell"
    prog = tmp_path / "grip.txt"
    prog.write_text(PROGRAM, encoding="utf-8")
    assert main(["check", str(prog), "--cell-dir", str(cell)]) == 1
    assert "unknown tool 'grip' (known tools: flange)" in capsys.readouterr().out
    assert _frames(cell, "set", "grip", "--tool", "0", "0", "180", "0", "0", "0") == 0
    capsys.readouterr()
    assert main(["check", str(prog), "--cell-dir", str(cell)]) == 0
    assert "checked 1 file: 0 errors" in capsys.readouterr().out
    assert main(["run", str(prog), "--fast", "--cell-dir", str(cell)]) == 0
    assert "done:" in capsys.readouterr().out
    # A broken folder is a warning, never a traceback; the robot file's tool remains.
    (cell / "frames.toml").write_text("[[tool]\n", encoding="utf-8")
    (cell / "frames.toml.bak").unlink(missing_ok=True)
    assert main(["check", str(prog), "--cell-dir", str(cell)]) == 1
    captured = capsys.readouterr()
    assert "unknown tool 'grip'" in captured.out
    assert f"er50hmi check: warning: {cell / 'frames.toml'}: not valid TOML" in captured.err
    assert "Traceback" not in captured.err
