"""The worker's registry of tool frames and user frames, and which are active.

Owns the named tools (flange -> TCP), the named user frames (user -> base),
the active tool (what the TCP means) and the selected frame (what Cartesian
jog and the frame-relative pose readout use: "base", "tool" or a user frame).
Whether a change is allowed while moving is the worker's decision; this
module validates names and poses and answers with a reason.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from er50hmi.kinematics.frames import Frame, user_from_base
from er50hmi.kinematics.robot import Robot

RESERVED_FRAMES = ("base", "tool")
# At most this many tools and this many user frames: the status snapshot carries
# them all and must fit its shared-memory channel (tests/motion/test_status.py).
MAX_TOOLS = 32
MAX_USER_FRAMES = 32


class FrameSet:
    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        model = robot.model
        self.tools: dict[str, np.ndarray | None] = {
            model.tool_name: robot.default_tool if any(model.tool_pose) else None}
        self.tool_poses: dict[str, tuple[float, ...]] = {
            model.tool_name: tuple(float(v) for v in model.tool_pose)}
        self.robot_tool = model.tool_name
        self.tool_name = model.tool_name
        self.user_frames: dict[str, Frame] = {}
        self.frame_name = "base"

    @property
    def tool(self) -> np.ndarray | None:
        """The active tool's flange -> TCP transform (None: the flange itself)."""
        return self.tools.get(self.tool_name)

    @property
    def frame_names(self) -> tuple[str, ...]:
        return (*RESERVED_FRAMES, *self.user_frames)

    def define(self, name: str, kind: str, pose: Sequence[float]) -> str:
        """Add or replace a tool or user frame; '' when done, else why not."""
        name = name.strip()
        if not name or name in RESERVED_FRAMES:
            return f"frame name {name!r} is reserved or empty"
        if len(pose) != 6 or not all(math.isfinite(float(v)) for v in pose):
            return f"frame {name}: pose needs 6 finite values"
        if kind not in ("tool", "user"):
            return f"frame kind must be tool or user, not {kind!r}"
        if name == self.robot_tool and kind == "tool":
            return f"the robot file's tool {name!r} cannot be redefined here (edit the robot file)"
        table: dict[str, Any] = self.tools if kind == "tool" else self.user_frames
        limit = MAX_TOOLS if kind == "tool" else MAX_USER_FRAMES
        if name not in table and len(table) >= limit:
            return (f"no room for {kind} frame {name!r}: at most {limit} {kind} frames "
                    "(delete one first)")
        frame = Frame(name, kind, tuple(float(v) for v in pose),  # type: ignore[arg-type]
                      self.robot.convention)
        if kind == "tool":
            self.tools[name] = frame.matrix
            self.tool_poses[name] = frame.pose
        else:
            self.user_frames[name] = frame
        return ""

    def load(self, frames: Sequence[tuple[str, str, Sequence[float]]], tool: str = "",
             frame: str = "") -> list[str]:
        """Define ``frames`` ((kind, name, pose), e.g. from the cell folder) and select
        ``tool`` / ``frame`` ('' keeps the defaults); returns the problems, each naming
        the frame (a bad entry is skipped, the others are defined)."""
        problems = []
        for kind, name, pose in frames:
            why = self.define(name, kind, pose)
            if why:
                problems.append(f"{kind} frame {name!r}: {why}")
        if tool:
            why = self.select_tool(tool)
            if why:
                problems.append(f"active tool: {why}")
        if frame:
            why = self.select_frame(frame)
            if why:
                problems.append(f"active frame: {why}")
        return problems

    def delete(self, name: str, kind: str) -> str:
        """Remove a tool or user frame; '' when done. The active one falls back to the
        robot file's tool / the base frame (the worker allows that only at standstill)."""
        if kind == "tool":
            if name == self.robot_tool:
                return f"the robot file's tool {name!r} cannot be deleted"
            if name not in self.tools:
                return f"no tool {name!r} (known: {', '.join(self.tools)})"
            del self.tools[name]
            del self.tool_poses[name]
            if self.tool_name == name:
                self.tool_name = self.robot_tool
            return ""
        if kind == "user":
            if name not in self.user_frames:
                known = ", ".join(self.user_frames) or "none"
                return f"no user frame {name!r} (known: {known})"
            del self.user_frames[name]
            if self.frame_name == name:
                self.frame_name = "base"
            return ""
        return f"frame kind must be tool or user, not {kind!r}"

    def poses(self) -> tuple[tuple[str, str, tuple[float, ...]], ...]:
        """(kind, name, pose) of every tool (flange -> TCP) and user frame (user -> base)."""
        return (*(("tool", n, p) for n, p in self.tool_poses.items()),
                *(("user", n, f.pose) for n, f in self.user_frames.items()))

    def select_frame(self, name: str) -> str:
        if name not in self.frame_names:
            return f"no frame {name!r} (known: {', '.join(self.frame_names)})"
        self.frame_name = name
        return ""

    def select_tool(self, name: str) -> str:
        if name not in self.tools:
            return f"no tool {name!r} (known: {', '.join(self.tools)})"
        self.tool_name = name
        return ""

    def jog_rotation(self) -> list[list[float]]:
        """The rotation (frame -> base) whose axes a Cartesian jog follows."""
        if self.frame_name in self.user_frames:
            return self.user_frames[self.frame_name].matrix[:3, :3].tolist()
        return np.eye(3).tolist()

    @property
    def jog_in_tool(self) -> bool:
        return self.frame_name == "tool"

    def pose_in_frame(self, pose_base: Sequence[float]) -> tuple[float, ...]:
        """A base-frame pose expressed in the selected user frame (else unchanged)."""
        if self.frame_name not in self.user_frames:
            return tuple(pose_base)
        t_base = self.robot.pose_to_matrix(pose_base)
        return tuple(self.robot.matrix_to_pose(
            user_from_base(t_base, self.user_frames[self.frame_name])))
