"""Jog setup: from a jog command and the robot's state to a jog motion, or the reason not.

Owns the jog speeds (the Slow / Middle / High table, capped in MANUAL), what
makes a Cartesian jog impossible where the robot stands (a singularity, with
the way out: the status carries it, the guards refuse with it) and the targets
of incremental jog steps. Whether a jog may run at all (power, mode, a limit
reached, the lease) is the guards' and the worker's business; the per-cycle
motion is in ``motions``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from er50hmi.kinematics.orientation import axis_angle_rows
from er50hmi.kinematics.robot import Robot, SingularityDistances
from er50hmi.motion import commands as c
from er50hmi.motion.motions import CartesianJogMotion, JointJogMotion
from er50hmi.motion.speeds import SPEED_MODES

Joints = tuple[float, ...]

# A Cartesian jog may not start closer to a singularity than this multiple of
# its stop threshold: it would stop again at once.
SINGULAR_START_FACTOR = 2.0
_ROTATIONS = (c.CartesianAxis.A, c.CartesianAxis.B, c.CartesianAxis.C)


@dataclass(frozen=True)
class JogSetup:
    """What every jog needs from the worker."""

    robot: Robot
    cmd_q: Joints
    dt_s: float
    speed_mode: c.SpeedMode
    manual_cap_mm_s: float | None
    tool: np.ndarray | None


def direction_refusal(direction: int) -> str:
    if direction not in (1, -1):
        return f"jog direction must be +1 or -1, not {direction}"
    return ""


def joint_jog(s: JogSetup, cmd: c.JogJoint) -> JointJogMotion:
    """The jog (the guards refused a jog toward a limit already reached)."""
    i = cmd.axis - 1
    model = s.robot.model
    speed = model.max_speed_deg_s[i] * SPEED_MODES[s.speed_mode].joint_percent / 100.0
    return JointJogMotion(cmd.id, s.robot, cmd.axis, cmd.direction, speed, s.cmd_q, s.dt_s,
                          s.manual_cap_mm_s, s.tool)


def singular_refusal(robot: Robot, q: Joints, sd: SingularityDistances | None = None) -> str:
    """Why a Cartesian jog cannot start at ``q`` (too near a singularity), with the way out
    (``sd``: the singularity distances at ``q`` when the caller has them)."""
    sd = sd if sd is not None else robot.singularity(q)
    thr = robot.model.singularity
    k = SINGULAR_START_FACTOR
    if sd.wrist_deg < thr.wrist_stop_deg * k:
        return (f"the wrist is singular (J5 = {q[4]:.2f} deg): Cartesian jog is not possible "
                "here; jog J5 away from 0 first (joint jog)")
    if sd.elbow_deg < thr.elbow_stop_deg * k:
        return (f"the arm is stretched (elbow singularity, J3 = {q[2]:.2f} deg): "
                "jog J3 away first")
    if sd.shoulder_mm < thr.shoulder_stop_mm * k:
        return ("the wrist centre is on the J1 axis (shoulder singularity): "
                "jog J2 or J3 away first")
    return ""


def cartesian_jog(s: JogSetup, cmd: c.JogCartesian, frame_rot: list[list[float]],
                  in_tool: bool) -> CartesianJogMotion:
    """The jog (the guards refused a start at a singularity, naming the way out)."""
    jog = SPEED_MODES[s.speed_mode]
    cap = s.manual_cap_mm_s
    if cmd.axis in _ROTATIONS:
        speed = jog.angular_deg_s
        if cap is not None and s.tool is not None:
            # The TCP turns about itself; the flange swings on the tool's lever.
            arm = float(np.linalg.norm(s.tool[:3, 3]))
            if arm > 1e-6:
                speed = min(speed, math.degrees(cap / arm))
    else:
        speed = jog.linear_mm_s if cap is None else min(jog.linear_mm_s, cap)
    return CartesianJogMotion(cmd.id, s.robot, cmd.axis, cmd.direction, frame_rot, in_tool,
                              speed, s.cmd_q, s.dt_s, s.tool, cap)


def joint_step(s: JogSetup, cmd: c.JogJointStep) -> c.MoveJ:
    """The MoveJ of one incremental joint step (planned like any MoveJ, same id)."""
    q = list(s.cmd_q)
    q[cmd.axis - 1] += cmd.direction * float(cmd.step_deg)
    return c.MoveJ(joints_deg=tuple(q), speed_percent=SPEED_MODES[s.speed_mode].joint_percent,
                   id=cmd.id)


def cartesian_step(s: JogSetup, cmd: c.JogCartesianStep, frame_rot: list[list[float]],
                   in_tool: bool) -> c.MoveL:
    """The MoveL of one incremental Cartesian step along / about an axis of the frame
    (``frame_rot``: frame -> base; ``in_tool``: the tool's own axes) through the TCP."""
    robot = s.robot
    t = robot.forward(s.cmd_q, s.tool)
    axes = np.asarray(t[:3, :3] if in_tool else frame_rot, dtype=float)
    k = "XYZABC".index(cmd.axis.value)
    d = axes[:, k % 3]
    step = cmd.direction * float(cmd.step)
    target = t.copy()
    if k < 3:
        target[:3, 3] += step * d
    else:
        target[:3, :3] = np.asarray(axis_angle_rows(d, math.radians(step))) @ t[:3, :3]
    jog = SPEED_MODES[s.speed_mode]
    cap = s.manual_cap_mm_s
    linear = jog.linear_mm_s if cap is None else min(jog.linear_mm_s, cap)
    return c.MoveL(pose=robot.matrix_to_pose(target), speed_mm_s=linear,
                   orient_speed_deg_s=jog.angular_deg_s, id=cmd.id)
