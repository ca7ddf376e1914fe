"""What an operator's panes read from the status: commanded TCP, joint velocities,
following error, decoded drive errors, every frame and tool with its pose, and a
status that stays inside its shared-memory channel at the largest allowed size."""

from __future__ import annotations

import pickle

import numpy as np

from er50hmi.motion import commands as c
from er50hmi.motion.cell import STATUS_CAPACITY, Cell
from er50hmi.motion.frameset import MAX_TOOLS, MAX_USER_FRAMES
from er50hmi.motion.status import ReplyKind

from .helpers import AUTOMATIC, Q_GENERAL, ROBOT, done, expect, power_on, wait_status

FAR_FROM_GENERAL = (-60.0, 20.0, 100.0, -80.0, 100.0, -100.0)


def test_commanded_pose_velocities_and_following_error_while_moving() -> None:
    with Cell(transport="thread", sim_time=True, mode=AUTOMATIC,
              initial_joints_deg=Q_GENERAL) as cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=FAR_FROM_GENERAL, speed_percent=50.0))
        st = wait_status(cell, lambda s: s.active_id == move and 0.3 < s.progress < 0.7,
                         20.0, "cruising")
        expect(cell.wait(move, 60.0), ReplyKind.DONE)
    cmd_fk = ROBOT.forward_pose(st.cmd_joints_deg)
    assert np.allclose(st.cmd_tcp_pose[:3], cmd_fk[:3], atol=1e-6)
    assert max(abs(v) for v in st.cmd_joint_vel_deg_s) > 10.0
    # The servo lags: a following error in the direction of motion, and it equals
    # commanded minus actual.
    fe = np.array(st.following_error_deg)
    assert np.allclose(fe, np.array(st.cmd_joints_deg) - np.array(st.joints_deg))
    assert np.abs(fe).max() > 1e-4
    assert max(abs(v) for v in st.act_joint_vel_deg_s) > 5.0


def test_a_drive_fault_is_decoded_in_the_status() -> None:
    with Cell(transport="thread", sim_time=True, mode=AUTOMATIC,
              initial_joints_deg=Q_GENERAL) as cell:
        power_on(cell)
        done(cell, c.InjectFault(kind="drive_fault", axis=3))
        st = wait_status(cell, lambda s: s.drive_errors[2] != 0, 5.0, "drive error")
    assert st.drive_error_texts[2].startswith(f"0x{st.drive_errors[2]:04X}")
    assert st.drive_error_texts[0] == ""


def test_frames_and_tools_with_their_poses_define_delete_and_bounds() -> None:
    pose = (10.0, 20.0, 150.0, 0.0, 0.0, 0.0)
    with Cell(transport="thread", sim_time=True, mode=AUTOMATIC,
              initial_joints_deg=Q_GENERAL) as cell:
        done(cell, c.DefineFrame(name="gripper", kind="tool", pose=pose))
        done(cell, c.DefineFrame(name="table", kind="user", pose=(500.0, 0.0, 0.0, 0, 0, 0)))
        st = cell.status()
        assert ("tool", "gripper", pose) in st.frame_poses
        assert ("user", "table", (500.0, 0.0, 0.0, 0.0, 0.0, 0.0)) in st.frame_poses
        done(cell, c.SelectTool("gripper"))
        done(cell, c.SelectFrame("table"))
        # Deleting the active ones at standstill: the robot file's tool and base take over.
        done(cell, c.DeleteFrame(name="gripper", kind="tool"))
        done(cell, c.DeleteFrame(name="table", kind="user"))
        st = cell.status()
        assert st.tool == ROBOT.model.tool_name and st.frame == "base"
        assert [n for _, n, _ in st.frame_poses] == [ROBOT.model.tool_name]
        expect(cell.call(c.DeleteFrame(name=ROBOT.model.tool_name, kind="tool")),
               ReplyKind.REJECTED, "robot file")
        expect(cell.call(c.DeleteFrame(name="nope", kind="user")), ReplyKind.REJECTED, "nope")
        # Bounded: the table is full at MAX_* entries, and the reason says so.
        for i in range(MAX_TOOLS - 1):
            done(cell, c.DefineFrame(name=f"t{i:02d}".ljust(64, "x"), kind="tool", pose=pose))
        for i in range(MAX_USER_FRAMES):
            done(cell, c.DefineFrame(name=f"u{i:02d}".ljust(64, "y"), kind="user", pose=pose))
        expect(cell.call(c.DefineFrame(name="one_more", kind="tool", pose=pose)),
               ReplyKind.REJECTED, f"at most {MAX_TOOLS}")
        expect(cell.call(c.DefineFrame(name="one_more", kind="user", pose=pose)),
               ReplyKind.REJECTED, f"at most {MAX_USER_FRAMES}")
        largest = cell.status()
    assert len(largest.frame_poses) == MAX_TOOLS + MAX_USER_FRAMES
    # The largest status, with every warning it can carry, fits the channel with room.
    worst = largest.__class__(**{**largest.__dict__,
                                 "warnings": tuple("w" * 120 for _ in range(12)),
                                 "error": "e" * 500, "recording": "/" + "r" * 4000})
    size = len(pickle.dumps(worst, protocol=5))
    assert size < STATUS_CAPACITY / 2, size


def test_the_largest_status_crosses_the_process_boundary() -> None:
    pose = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    with Cell(transport="process", mode=AUTOMATIC, initial_joints_deg=Q_GENERAL) as cell:
        for i in range(MAX_TOOLS - 1):
            cell.send(c.DefineFrame(name=f"t{i:02d}".ljust(64, "x"), kind="tool", pose=pose))
        last = c.DefineFrame(name="u".ljust(64, "y"), kind="user", pose=pose)
        for i in range(MAX_USER_FRAMES - 1):
            cell.send(c.DefineFrame(name=f"u{i:02d}".ljust(64, "y"), kind="user", pose=pose))
        expect(cell.call(last), ReplyKind.DONE)
        st = wait_status(cell, lambda s: len(s.frame_poses) == MAX_TOOLS + MAX_USER_FRAMES,
                         5.0, "every frame in the status")
        assert not st.error
