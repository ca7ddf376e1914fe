"""The command line: kin fk / kin ik, check, run, programs, points.

The reference experiment runs as one of the README's commands (tests/test_cli_readme.py).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from er50hmi.cli import main
from er50hmi.paths import example_programs_dir

ROOT = Path(__file__).resolve().parent.parent


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "er50hmi", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def test_kin_fk_text_and_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["kin", "fk", "0", "0", "0", "0", "0", "0"]) == 0
    out = capsys.readouterr().out
    assert "1039.0000 0.0000 1620.0000 mm" in out
    assert "180.0000 90.0000 180.0000 deg" in out
    assert main(["kin", "fk", "0", "0", "0", "0", "0", "0", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["pose"]["x_mm"] == pytest.approx(1039.0)
    assert data["pose"]["z_mm"] == pytest.approx(1620.0)
    assert data["in_range"] is True


def test_kin_fk_warns_about_an_out_of_range_joint(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["kin", "fk", "0", "80", "0", "0", "0", "0"]) == 0
    assert "J2 = 80.000 deg is above max 70 deg" in capsys.readouterr().out


def test_kin_ik_least_change_and_all(capsys: pytest.CaptureFixture[str]) -> None:
    q = [10.0, -20.0, 100.0, 30.0, 40.0, 50.0]
    main(["kin", "fk", *map(str, q), "--json"])
    pose = json.loads(capsys.readouterr().out)["pose"]
    args = [str(pose[k]) for k in ("x_mm", "y_mm", "z_mm", "a_deg", "b_deg", "c_deg")]
    assert main(["kin", "ik", *args, "--near", *map(str, q), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["ok"] and np.allclose(res["joints_deg"], q, atol=1e-6)
    assert main(["kin", "ik", *args, "--all", "--json"]) == 0
    sols = json.loads(capsys.readouterr().out)["solutions"]
    assert any(np.allclose(s["joints_deg"], q, atol=1e-6) for s in sols)
    assert {(s["arm"], s["elbow"], s["wrist"]) for s in sols} >= {("front", "up", "noflip")}


def test_kin_ik_unreachable_says_how_far(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["kin", "ik", "5000", "0", "0", "0", "0", "0"]) == 1
    out = capsys.readouterr().out
    assert "unreachable" in out and "mm outside the workspace" in out


@pytest.mark.parametrize("args", [
    ["kin", "fk", "1", "2", "3"],
    ["kin", "fk", "1", "2", "3", "4", "5", "x"],
    ["kin", "fk", "1", "2", "3", "4", "5", "nan"],
    ["kin", "ik", "1", "2", "3", "4", "5", "6", "--near", "1"],
    ["kin", "nope"],
    ["run", "programs/paper_experiment.txt", "--period-ms", "20"],
])
def test_bad_arguments_give_usage_and_exit_2(args: list[str]) -> None:
    res = _run(*args)
    assert res.returncode == 2
    assert "usage:" in res.stderr


def test_check_examples_clean_and_a_broken_file_fails(tmp_path: Path) -> None:
    examples = sorted(str(p) for p in example_programs_dir().glob("*.txt"))
    assert examples
    res = _run("check", *examples)
    assert res.returncode == 0, res.stdout + res.stderr
    bad = tmp_path / "bad.txt"
    bad.write_text("MoveJ (10, 20, 30, 10, 10, 5, 5);\nMoveX [P0, P1];\n", encoding="utf-8")
    res = _run("check", str(bad))
    assert res.returncode == 1
    assert f"{bad}:2:1: error:" in res.stdout
    assert "did you mean" in res.stdout


def test_run_refuses_a_program_with_errors_and_moves_nothing(tmp_path: Path) -> None:
    bad = tmp_path / "bad.txt"
    bad.write_text("MoveL [P0, P1];\n", encoding="utf-8")
    res = _run("run", str(bad), "--fast")
    assert res.returncode == 1
    assert "nothing was moved" in res.stderr
    assert "running" not in res.stdout


def test_programs_folder_commands(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "programs"
    folder.mkdir()
    assert main(["programs", "--dir", str(folder), "list"]) == 0
    assert capsys.readouterr().out.strip() == f"no programs in {folder}"
    assert main(["programs", "--dir", str(folder), "new", "cell"]) == 0
    assert main(["programs", "--dir", str(folder), "list"]) == 0
    assert capsys.readouterr().out.split()[-1] == "cell.txt"
    assert (folder / "cell.txt").exists()
    assert main(["programs", "--dir", str(folder), "copy", "cell", "cell2"]) == 0
    assert main(["programs", "--dir", str(folder), "rename", "cell2", "cell3"]) == 0
    assert (folder / "cell3.txt").exists() and not (folder / "cell2.txt").exists()
    assert main(["programs", "--dir", str(folder), "delete", "cell3"]) == 0
    assert not (folder / "cell3.txt").exists()
    capsys.readouterr()
    assert main(["programs", "--dir", str(folder), "rename", "cell", "../evil"]) == 1
    assert "path separator" in capsys.readouterr().err
    assert (folder / "cell.txt").exists()


def test_points_commands_teach_from_joints(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    prog = tmp_path / "cell.txt"
    prog.write_text("// a cell\n", encoding="utf-8")
    assert main(["points", str(prog), "add", "--joints", "0", "0", "90", "0", "30", "0"]) == 0
    assert main(["points", str(prog), "add", "--name", "Pick",
                 "--joints", "10", "0", "90", "0", "30", "0"]) == 0
    with prog.open("a", encoding="utf-8") as f:
        f.write("MoveJ P0, 10;\nMoveL Pick, 50;\n")
    capsys.readouterr()
    assert main(["points", str(prog), "list"]) == 0
    listed = capsys.readouterr().out
    assert "P0 (line 2)" in listed and "Pick (line 3)" in listed
    assert main(["points", str(prog), "delete", "Pick"]) == 1
    assert "still used at line 5" in capsys.readouterr().err
    assert main(["points", str(prog), "rename", "Pick", "Place"]) == 0
    assert "MoveL Place, 50;" in prog.read_text(encoding="utf-8")
    assert main(["points", str(prog), "add", "--joints", "0", "80", "0", "0", "0", "0"]) == 1
    assert "J2" in capsys.readouterr().err
    assert main(["check", str(prog)]) == 0
