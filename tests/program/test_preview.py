"""The program path preview: lines are straight, arcs lie on their circle, MoveJ is FK."""

from __future__ import annotations

import numpy as np

from er50hmi.kinematics import Robot
from er50hmi.motion.path import ArcPath
from er50hmi.paths import example_programs_dir
from er50hmi.program import compile_program
from er50hmi.program.preview import (
    MAX_POINTS,
    motion_step_at_line,
    program_path,
    step_path,
)

START_Q = (0.0, 20.0, -20.0, 0.0, 60.0, 0.0)


def _fmt(v) -> str:
    return ", ".join(f"{x:.6f}" for x in v)


def _compiled(robot: Robot, text: str):
    res = compile_program(text, file="t.txt", robot=robot)
    assert res.ok, res.render()
    return res.program


def test_movel_is_a_straight_segment_between_its_endpoints(robot: Robot) -> None:
    p = robot.forward_pose(START_Q)
    end = (p[0] + 120.0, p[1] - 40.0, p[2] + 30.0, *p[3:])
    prog = _compiled(robot, f"MoveJ joints ({_fmt(START_Q)}), 50;\nMoveL ({_fmt(end)}), 100;\n")
    i = motion_step_at_line(prog, 2)
    assert i == 1 and motion_step_at_line(prog, 3) is None
    path = step_path(prog, i, robot)
    assert path.shape[1] == 3 and len(path) >= 2
    assert np.allclose(path[0], p[:3], atol=1e-5) and np.allclose(path[-1], end[:3], atol=1e-5)
    a, b = path[0], path[-1]
    d = (b - a) / np.linalg.norm(b - a)
    off = (path - a) - np.outer((path - a) @ d, d)
    assert np.max(np.linalg.norm(off, axis=1)) < 1e-9        # on the line
    assert np.all(np.diff((path - a) @ d) > 0)                # monotonic, start to end
    # the whole program: the MoveJ from the given start, then the same segment
    whole = program_path(prog, robot, start_joints=(0, 10, -20, 0, 60, 0))
    assert np.allclose(whole[0], robot.forward_pose((0, 10, -20, 0, 60, 0))[:3], atol=1e-5)
    assert np.allclose(whole[-1], b, atol=1e-5)
    # the MoveJ statement: FK of the joint line, from the start to its target
    mj = step_path(prog, 0, robot, start_joints=(0, 10, -20, 0, 60, 0))
    assert len(mj) > 2 and np.allclose(mj[-1], a, atol=1e-5)


def test_movec_points_lie_on_the_circle(robot: Robot) -> None:
    p = robot.forward_pose(START_Q)
    via = (p[0] + 60.0, p[1] + 60.0, p[2], *p[3:])
    end = (p[0] + 120.0, p[1], p[2], *p[3:])
    prog = _compiled(robot, f"MoveJ joints ({_fmt(START_Q)}), 50;\n"
                            f"MoveC ({_fmt(via)}), ({_fmt(end)}), 100;\n")
    path = step_path(prog, motion_step_at_line(prog, 2), robot)
    arc = ArcPath(robot.pose_to_matrix(p), robot.pose_to_matrix(via), robot.pose_to_matrix(end))
    assert len(path) >= 8
    assert max(arc.distance_mm(q) for q in path) < 1e-6
    assert np.allclose(path[0], p[:3], atol=1e-5) and np.allclose(path[-1], end[:3], atol=1e-5)
    # the via point is passed: some sample is within a sample spacing of it
    assert min(np.linalg.norm(path - np.array(via[:3]), axis=1)) < 5.0


def test_shipped_programs_preview_in_bounds(robot: Robot) -> None:
    for f in sorted(example_programs_dir().glob("*.txt")):
        prog = _compiled(robot, f.read_text(encoding="utf-8"))
        path = program_path(prog, robot, start_joints=(0.0,) * 6)
        assert 2 < len(path) <= MAX_POINTS and np.isfinite(path).all(), f.name
        # consecutive points are close: a connected polyline, no jumps across the cell
        assert np.max(np.linalg.norm(np.diff(path, axis=0), axis=1)) < 60.0, f.name
    assert len(step_path(prog, 10_000, robot)) == 0
    # a long program stays within the point budget
    big = "\n".join(f"MoveJ joints ({i % 40}, 0, 0, 0, 30, 0), 20;" for i in range(3000))
    path = program_path(_compiled(robot, big), robot, start_joints=(0.0,) * 6)
    assert len(path) <= MAX_POINTS and np.isfinite(path).all()
