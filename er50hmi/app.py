"""The composition root: from the command line and the cell folder to a robot cell.

Owns the one place where the user's choices (robot file, cell folder, bus,
cycle period, transport) become a picklable cell configuration and a
:class:`~er50hmi.motion.cell.Cell`: the CLI's headless commands use it, and the
HMI will. The motion side builds the bus from that configuration in its own
process (``motion.process``); nothing here imports the worker or the fieldbus.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from er50hmi.cellconfig import CellConfig, default_config, load_cell_config, peek_cell_file
from er50hmi.cellfolder import CellFolder, LoadedFrames, cell_frames
from er50hmi.kinematics import Robot, load_robot
from er50hmi.motion.cell import Cell

# sim: the simulated ER50 cell; soem: EtherCAT through pysoem, as the cell folder's
# cell.toml describes the real cell.
BUSES = ("sim", "soem")
DEFAULT_PERIOD_S = 0.002


@dataclass(frozen=True)
class CellChoice:
    """What the user chose on the command line (or in the HMI's settings)."""

    robot_file: str | None = None
    cell_dir: str | None = None
    bus: str = "sim"
    period_s: float = DEFAULT_PERIOD_S
    ifname: str | None = None   # soem: the network interface (None: cell.toml's)


@dataclass
class CellPlan:
    """A cell ready to start: the robot, its frames from the cell folder and the problems
    found reading them (to show, never to fail on)."""

    choice: CellChoice
    robot: Robot
    frames: LoadedFrames
    problems: list[str] = field(default_factory=list)
    bus_config: CellConfig | None = None   # soem: the real cell (cell.toml or the defaults)

    @property
    def tools(self) -> dict[str, Any]:
        """The cell's tool table, for the compiler."""
        return self.frames.tools

    def cell(self, **kw: Any) -> Cell:
        """A Cell of this plan (not started); ``kw``: transport, sim_time, mode, ..."""
        if self.bus_config is not None:
            kw = {"ifname": self.bus_config.ifname, "bus_config": self.bus_config, **kw}
        return Cell(robot_file=self.choice.robot_file, period_s=self.choice.period_s,
                    bus=self.choice.bus, **self.frames.cell_kwargs(), **kw)


@dataclass(frozen=True)
class CellDefaults:
    """What the cell folder's cell.toml says when the command line does not."""

    bus: str = "sim"
    period_s: float = DEFAULT_PERIOD_S
    ifname: str = ""


def cell_defaults(cell_dir: str | None) -> CellDefaults:
    """The bus, cycle period and interface of the cell folder's ``cell.toml`` (the
    built-in defaults where it has none or they are unusable: :func:`plan_cell` reports
    the file's problems)."""
    top = peek_cell_file(CellFolder(cell_dir).path)
    bus = top.get("bus") if top.get("bus") in BUSES else "sim"
    cycle_ms = top.get("cycle_ms")
    period_s = (float(cycle_ms) / 1000.0 if isinstance(cycle_ms, (int, float))
                and not isinstance(cycle_ms, bool) and 0.5 <= cycle_ms <= 20.0
                else DEFAULT_PERIOD_S)
    ifname = top.get("ifname") if isinstance(top.get("ifname"), str) else ""
    return CellDefaults(str(bus), period_s, str(ifname))


def bus_config_for(choice: CellChoice, robot: Robot) -> tuple[CellConfig, list[str]]:
    """The real cell's configuration for ``choice`` (bus soem): the cell folder's
    ``cell.toml`` (raises :class:`~er50hmi.cellconfig.CellConfigError`, a ValueError,
    naming file, key and value), else the documented defaults (said so). The interface
    of the command line wins over the file's; the cycle is the worker's period."""
    folder = CellFolder(choice.cell_dir)
    m = robot.model
    notes: list[str] = []
    cfg = load_cell_config(folder.path, m.gear_ratio, m.encoder_counts_per_rev)
    if cfg is None:
        cfg = default_config(m.gear_ratio, m.encoder_counts_per_rev)
        notes.append(f"no {folder.path / 'cell.toml'}: using the default cell configuration "
                     "(six CoolA8 drives and an I/O slave; their identities are assumptions, "
                     "and the offsets are 0: the robot is not mastered; docs/fieldbus.md, "
                     "Commissioning)")
    ifname = choice.ifname or cfg.ifname
    if not ifname:
        raise ValueError("no network interface for the EtherCAT bus: give --ifname IF or set "
                         f"ifname in {folder.path / 'cell.toml'} ('ip link' lists them)")
    return replace(cfg, ifname=ifname, cycle_s=choice.period_s), notes


def plan_cell(choice: CellChoice) -> CellPlan:
    """Load the robot file, the cell folder's frames and, for the soem bus, its
    ``cell.toml``; raises the robot file's error (``RobotFileError``, naming file and
    key), ``CellConfigError`` (a ``ValueError``, naming file, key and value) and
    ``ValueError`` for an unknown bus or a missing interface."""
    if choice.bus not in BUSES:
        raise ValueError(f"unknown bus {choice.bus!r}: choose one of {', '.join(BUSES)}")
    robot = load_robot(choice.robot_file)
    loaded = cell_frames(CellFolder(choice.cell_dir), robot)
    problems = list(loaded.problems)
    bus_config = None
    if choice.bus == "soem":
        bus_config, notes = bus_config_for(choice, robot)
        problems += notes
    return CellPlan(choice, robot, loaded, problems, bus_config)
