"""Starting a cell: frames handed in by the composition root are defined before the
first cycle, and a motion side that cannot start says why from Cell.start()."""

from __future__ import annotations

import pytest

from er50hmi.motion.cell import Cell, ControllerLost

from .helpers import AUTOMATIC, Q_GENERAL

GRIPPER = (0.0, 0.0, 150.0, 0.0, 0.0, 0.0)
TABLE = (800.0, -200.0, 300.0, 0.0, 0.0, 90.0)


@pytest.mark.parametrize("transport", ["thread", "process"])
def test_frames_from_the_cell_folder_are_there_from_the_first_status(transport: str) -> None:
    kw = {"sim_time": True} if transport == "thread" else {}
    with Cell(transport=transport, mode=AUTOMATIC, initial_joints_deg=Q_GENERAL,
              frames=[("tool", "gripper", GRIPPER), ("user", "table", TABLE)],
              tool="gripper", frame="table", **kw) as cell:
        st = cell.status()
    assert st.tool == "gripper" and st.frame == "table"
    assert ("tool", "gripper", GRIPPER) in st.frame_poses
    assert ("user", "table", TABLE) in st.frame_poses


@pytest.mark.parametrize("transport", ["thread", "process"])
def test_a_motion_side_that_cannot_start_says_why(transport: str, tmp_path) -> None:
    bad = tmp_path / "robot.toml"
    bad.write_text("[robot]\nname = 5\n", encoding="utf-8")
    kw = {"sim_time": True} if transport == "thread" else {}
    cell = Cell(transport=transport, robot_file=str(bad), **kw)
    with pytest.raises(ControllerLost) as err:
        cell.start()
    assert "did not start" in str(err.value) and str(bad) in str(err.value)
    cell = Cell(transport=transport, frames=[("tool", "base", GRIPPER)], **kw)
    with pytest.raises(ControllerLost, match="tool frame 'base'"):
        cell.start()
