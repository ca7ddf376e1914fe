"""The composition root: the user's choices and the cell folder become one cell."""

from __future__ import annotations

from pathlib import Path

import pytest

from er50hmi.app import CellChoice, plan_cell
from er50hmi.cellfolder import CellFolder
from er50hmi.kinematics import RobotFileError, load_robot
from er50hmi.motion import commands as c


def test_a_plan_carries_the_cell_folders_frames_into_the_cell(tmp_path: Path) -> None:
    robot = load_robot()
    folder = CellFolder(tmp_path / "cell")
    folder.define_frame(robot, "tool", "gripper", (0.0, 0.0, 150.0, 0.0, 0.0, 0.0))
    folder.select(robot, tool="gripper")
    plan = plan_cell(CellChoice(cell_dir=str(tmp_path / "cell"), period_s=0.004))
    assert plan.tools["gripper"] == (0.0, 0.0, 150.0, 0.0, 0.0, 0.0) and not plan.problems
    with plan.cell(transport="thread", sim_time=True, mode=c.OperatingMode.AUTOMATIC) as cell:
        st = cell.status()
    assert st.tool == "gripper" and st.cycle.period_us == 4000.0


def test_bad_choices_are_named(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unknown bus 'profibus': choose one of sim, soem"):
        plan_cell(CellChoice(bus="profibus"))
    bad = tmp_path / "robot.toml"
    bad.write_text("nonsense = [", encoding="utf-8")
    with pytest.raises(RobotFileError, match=r"robot\.toml"):
        plan_cell(CellChoice(robot_file=str(bad)))
