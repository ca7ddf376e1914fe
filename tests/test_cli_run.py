"""``er50hmi run`` as a user reads it: the approach MoveJ announced before it moves, the
accuracy lines under their headings."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np

from er50hmi.motion.recorder import COLUMNS

ER50HMI = str(Path(sys.executable).parent / "er50hmi")

# The MoveL starts at P0 while the robot stands at home: the executor approaches P0 first.
NEEDS_APPROACH = """\
Point P0 = (770.6494, 0, 1978.5546, 180, 80, 180) joints (0, 10, 10, 0, 30, 0) tool "flange";
Point P1 = (767.7168, 67.1665, 1978.5546, 180, 80, -175) joints (5, 10, 10, 0, 30, 0) tool "flange";
MoveL [P0, P1], 500;
"""
STEP = re.compile(r"^  t=\s*([0-9.]+) s  line 3: MoveL \[P0, P1\], 500;$")
APPROACH = re.compile(r"^  t=\s*([0-9.]+) s  approach MoveJ added: line 3: the MoveL starts "
                      r"at P0, 30\.000 deg \(largest joint\) from where the robot stands: "
                      r"approaching P0 first with MoveJ at 10 %$")


def test_run_announces_the_approach_and_prints_accuracy_under_headings(tmp_path: Path) -> None:
    prog = tmp_path / "approach.txt"
    prog.write_text(NEEDS_APPROACH, encoding="utf-8")
    trace, report = tmp_path / "trace.csv", tmp_path / "report.md"
    res = subprocess.run([ER50HMI, "run", str(prog), "--fast", "--record", str(trace),
                          "--report", str(report)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    assert res.stderr == ""
    lines = res.stdout.splitlines()

    # The statement, then at once (same robot time) what is added and why, then the rest.
    i = next(k for k, line in enumerate(lines) if STEP.match(line))
    step_t = float(STEP.match(lines[i]).group(1))  # type: ignore[union-attr]
    announced = APPROACH.match(lines[i + 1])
    assert announced, lines[i + 1]
    assert float(announced.group(1)) == step_t == 0.0
    rows = np.loadtxt(trace, delimiter=",", skiprows=1)
    line_col, t_col = COLUMNS.index("line"), COLUMNS.index("t_s")
    approach_t = rows[rows[:, line_col] == -3][:, t_col]
    movel_t = rows[rows[:, line_col] == 3][:, t_col]
    assert len(approach_t) and len(movel_t)
    assert approach_t[-1] - approach_t[0] > 1.0  # a real motion followed the announcement
    assert approach_t[-1] < movel_t[0]

    head = lines.index("accuracy: taught points vs. where the simulated drives reached them")
    assert re.match(r"^\s+P0 \(end\): error 0\.\d{6} mm$", lines[head + 1])
    assert re.match(r"^\s+P1 \(end\): error 0\.\d{6} mm$", lines[head + 2])
    assert lines[head + 3] == "path deviation from the ideal line / circle (MoveL, MoveC)"
    assert re.match(r"^  line 3 MoveL \[P0, P1\]: commanded max 0\.\d{6} mm, actual max "
                    r"0\.\d{6} mm$", lines[head + 4])
    assert "| P0 | end |" in report.read_text(encoding="utf-8")


def test_run_without_report_prints_no_accuracy_and_says_the_time_base(tmp_path: Path) -> None:
    prog = tmp_path / "wait.txt"
    prog.write_text("Wait 0.1;\n", encoding="utf-8")
    res = subprocess.run([ER50HMI, "run", str(prog), "--fast"], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "(simulated time, 1 statement)" in res.stdout
    assert "accuracy" not in res.stdout and "approach" not in res.stdout
