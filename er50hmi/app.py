"""The composition root: from the command line and the cell folder to a robot cell.

Owns the one place where the user's choices (robot file, cell folder, bus,
cycle period, transport) become a picklable cell configuration and a
:class:`~er50hmi.motion.cell.Cell`: the CLI's headless commands use it, and the
HMI will. The motion side builds the bus from that configuration in its own
process (``motion.process``); nothing here imports the worker or the fieldbus.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from er50hmi.cellfolder import CellFolder, LoadedFrames, cell_frames
from er50hmi.kinematics import Robot, load_robot
from er50hmi.motion.cell import Cell

BUSES = ("sim",)  # the simulated ER50 cell; EtherCAT comes with the pysoem backend


@dataclass(frozen=True)
class CellChoice:
    """What the user chose on the command line (or in the HMI's settings)."""

    robot_file: str | None = None
    cell_dir: str | None = None
    bus: str = "sim"
    period_s: float = 0.002


@dataclass
class CellPlan:
    """A cell ready to start: the robot, its frames from the cell folder and the problems
    found reading them (to show, never to fail on)."""

    choice: CellChoice
    robot: Robot
    frames: LoadedFrames
    problems: list[str] = field(default_factory=list)

    @property
    def tools(self) -> dict[str, Any]:
        """The cell's tool table, for the compiler."""
        return self.frames.tools

    def cell(self, **kw: Any) -> Cell:
        """A Cell of this plan (not started); ``kw``: transport, sim_time, mode, ..."""
        return Cell(robot_file=self.choice.robot_file, period_s=self.choice.period_s,
                    bus=self.choice.bus, **self.frames.cell_kwargs(), **kw)


def plan_cell(choice: CellChoice) -> CellPlan:
    """Load the robot file and the cell folder's frames; raises the robot file's error
    (``RobotFileError``, naming file and key) and ``ValueError`` for an unknown bus."""
    if choice.bus not in BUSES:
        raise ValueError(f"unknown bus {choice.bus!r}: choose one of {', '.join(BUSES)}")
    robot = load_robot(choice.robot_file)
    loaded = cell_frames(CellFolder(choice.cell_dir), robot)
    return CellPlan(choice, robot, loaded, list(loaded.problems))
