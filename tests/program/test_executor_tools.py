"""The cell's tool table is the one source: a program compiled with another pose for
a tool gets a warning at its line, and the table's tool is what the robot uses."""

from __future__ import annotations

from er50hmi.kinematics import load_robot
from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.program import compile_program
from er50hmi.program.executor import Executor, RunState

ROBOT = load_robot()
Q0 = (15.0, -20.0, 30.0, 10.0, 60.0, 20.0)
TABLE = (0.0, 0.0, 150.0, 0.0, 0.0, 0.0)
PROGRAM_TOOL = (0.0, 0.0, 120.0, 0.0, 0.0, 0.0)


def test_the_cells_tool_table_wins_over_the_programs_tool_pose() -> None:
    p = ROBOT.forward_pose(Q0, ROBOT.pose_to_matrix(TABLE))
    q = ", ".join(f"{v:g}" for v in Q0)
    src = ('Tool "grip";\n'
           f"MoveJ joints ({q}), 20;\n"
           f"MoveL ({p[0] + 20:.4f}, {p[1]:.4f}, {p[2]:.4f}, {p[3]:.4f}, {p[4]:.4f}, "
           f"{p[5]:.4f}), 50;\n")
    result = compile_program(src, file="t.txt", tools={"grip": PROGRAM_TOOL}, start_joints=Q0)
    assert result.ok, [d.render() for d in result.diagnostics]
    notices: list[tuple[int, str]] = []
    with Cell(transport="thread", sim_time=True, mode=c.OperatingMode.AUTOMATIC,
              initial_joints_deg=Q0, frames=[("tool", "grip", TABLE)]) as cell:
        cell.call(c.Power(on=True))
        ex = Executor(cell, result.program, on_notice=lambda line, text: notices.append(
            (line, text)))
        assert ex.run()
        ex.wait(60.0)
        st = cell.status()
    assert ex.status().state is RunState.IDLE, ex.status().message
    warned = [(line, t) for line, t in notices if "tool table" in t]
    assert warned and warned[0][0] in (2, 3) and "the table wins" in warned[0][1]
    assert ("tool", "grip", TABLE) in st.frame_poses and st.tool == "grip"
    # The TCP of the table's tool reached the programmed point.
    tcp = ROBOT.forward_pose(st.cmd_joints_deg, ROBOT.pose_to_matrix(TABLE))
    assert abs(tcp[0] - (p[0] + 20.0)) < 0.01
