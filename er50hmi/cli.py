"""The one entry point: ``er50hmi`` (GUI by default) and its headless commands.

Sub-commands: ``kin`` (forward/inverse kinematics), ``check`` (compile
programs), ``run`` (run a program on the simulated cell, or on the real one
with ``--bus soem``), ``programs`` (the programs folder), ``points`` (teach
points of a program file), ``frames`` (tool and user frames of the cell
folder), ``master`` (record the drives' offsets at the mechanical zero
marks into the cell folder's ``cell.toml``), ``cell`` (show, init and scan for
that file) and ``vcell`` (the virtual
EtherCAT cell on a network interface, ``er50hmi.vcell``). Each command's
module is imported only when that command runs, so a headless command never
loads Qt.

Owns what a user of the command line meets: the argument grammar (negative
numbers are values, counts are checked with a message saying what is needed,
``--robot``, ``--dir`` and ``--cell-dir`` work before and after the command), loading
the robot file once for every command, handing the cell folder's tool table to
``check`` and ``run``, and the way a command ends: an exit code
and at most one line on stderr, never a traceback (a closed pipe ends quietly
with 141, Ctrl-C with 130, an unexpected error with one line and 70).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from er50hmi.kinematics import Robot

EXIT_USAGE = 2
EXIT_INTERNAL = 70      # BSD sysexits EX_SOFTWARE
EXIT_INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for Ctrl-C
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a closed pipe
DEBUG_ENV = "ER50HMI_DEBUG"

JOINTS = "joint values (J1..J6)"
POSE = "pose values (X Y Z A B C)"
POINT = "point values (X Y Z)"
# Bounds of what a number on the command line can mean, checked where it is read (the
# kinematics overflows on 1e308): no robot file's joint range leaves +-720 deg (two
# turns), no arm reaches 100 m, and one turn either way says every Euler angle.
JOINT_LIMIT_DEG = 720.0
POSITION_LIMIT_MM = 100_000.0
ANGLE_LIMIT_DEG = 360.0
_JOINT_BOUNDS = tuple((f"J{i}", JOINT_LIMIT_DEG, "deg") for i in range(1, 7))
_POSE_BOUNDS = (*((axis, POSITION_LIMIT_MM, "mm") for axis in "XYZ"),
                *((axis, ANGLE_LIMIT_DEG, "deg") for axis in "ABC"))
_POINT_BOUNDS = _POSE_BOUNDS[:3]
# argparse takes any "-<digit>..." it cannot read as its own narrow integer/decimal
# pattern for an option: "-1e1" and "-inf" would be "unrecognized arguments".
_NEGATIVE_NUMBER = re.compile(
    r"^-(?:(?:\d+\.?\d*|\.\d+)(?:e[+-]?\d+)?|inf|infinity|nan)$", re.IGNORECASE)


# The HMI's choices, spelled here so that the parser never imports Qt (a test checks
# that they match er50hmi.hmi.pages.PAGE_KEYS and er50hmi.hmi.i18n.LANGUAGES). The bus
# choices are er50hmi.app.BUSES.
LANGS = ("en", "zh_CN")
PAGES = ("teach", "jog-joint", "jog-cartesian", "program", "frames", "io", "settings",
         "events")
PERIOD_MS_RANGE = (0.5, 20.0)


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser that reads every negative number as a value, never as an option."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def _exactly(what: str, bounds: tuple[tuple[str, float, str], ...],
             append: bool = False) -> type[argparse.Action]:
    """An action that takes any number of values and says what is needed if they are wrong:
    how many, and each value's bound (name, +-limit, unit). ``append``: the option may be
    repeated, each time with its own values (a list of lists)."""

    class Exactly(argparse.Action):
        def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                     values: Any, option_string: str | None = None) -> None:
            where = f"{option_string}: " if option_string else ""
            got = len(values)
            if got != len(bounds):
                parser.error(f"{where}{len(bounds)} {what} needed, got {got}")
            for value, (name, limit, unit) in zip(values, bounds, strict=True):
                if abs(value) > limit:
                    parser.error(f"{where}{name} = {value:g} {unit} is outside "
                                 f"-{limit:g}..{limit:g} {unit}")
            if append:
                setattr(namespace, self.dest,
                        [*(getattr(namespace, self.dest, None) or []), list(values)])
            else:
                setattr(namespace, self.dest, list(values))

    return Exactly


def _numbers(p: Any, *flags: str, what: str, metavar: str, help: str,
             append: bool = False, **kwargs: Any) -> None:
    bounds = {POSE: _POSE_BOUNDS, POINT: _POINT_BOUNDS}.get(what, _JOINT_BOUNDS)
    p.add_argument(*flags, nargs="*", type=_finite, action=_exactly(what, bounds, append),
                   metavar=metavar, help=help, **kwargs)


def _tolerance(text: str) -> float:
    value = _finite(text)
    if not 0.0 < value <= 100.0:
        raise argparse.ArgumentTypeError(f"tolerance must be above 0 and at most 100 mm, "
                                         f"not {text}")
    return value


def _period(text: str) -> float:
    value = _finite(text)
    if not 1.0 <= value <= 8.0:
        raise argparse.ArgumentTypeError(f"cycle period must be 1..8 ms, not {text}")
    return value


def _option_parents() -> list[argparse.ArgumentParser]:
    """``--robot``, ``--dir`` and ``--cell-dir`` as every command accepts them after its name.

    SUPPRESS keeps a command's unset option from overwriting the value given
    before the command (argparse copies a sub-parser's defaults over it).
    """
    robot = _Parser(add_help=False)
    robot.add_argument("--robot", metavar="FILE", default=argparse.SUPPRESS,
                       help="robot file (default: the shipped ER50)")
    folder = _Parser(add_help=False)
    folder.add_argument("--dir", metavar="FOLDER", default=argparse.SUPPRESS,
                        help="programs folder (default: the user's data folder)")
    folder.add_argument("--cell-dir", metavar="DIR", default=argparse.SUPPRESS,
                        help="cell folder: tool and user frames (default: the user's "
                             "config folder)")
    return [robot, folder]


def _bus_options(p: Any, buses: Sequence[str], what: str) -> None:
    p.add_argument("--bus", choices=buses, default=None,
                   help=f"drive bus for {what}: sim = the simulated ER50 cell, soem = "
                        "EtherCAT to the real cell (cell.toml); default: cell.toml's bus, "
                        "else sim")
    p.add_argument("--ifname", metavar="IF", default=None,
                   help="soem: the network interface of the EtherCAT segment, e.g. eth1 "
                        "(default: cell.toml's ifname)")


def _parser() -> argparse.ArgumentParser:
    from er50hmi.app import BUSES
    from er50hmi.paths import default_cell_dir
    from er50hmi.program.cli_files import PROGRAM_RULE
    from er50hmi.program.files import default_programs_dir

    p = _Parser(
        prog="er50hmi",
        description="HMI and motion controller for the EFORT ER50 robot. "
                    "Without a command: start the HMI on the simulated cell.",
        epilog="--robot and --dir may also be given after the command, as may --cell-dir. "
               "Exit codes: 0 done, "
               "1 the command failed (the reason is printed), 2 bad arguments, "
               "130 interrupted (Ctrl-C).",
    )
    p.add_argument("--robot", metavar="FILE", default=None,
                   help="robot file for every command (default: the shipped ER50)")
    p.add_argument("--dir", metavar="FOLDER", default=None,
                   help=f"programs folder (default: {default_programs_dir()})")
    p.add_argument("--cell-dir", metavar="DIR", default=None,
                   help=f"cell folder: tool and user frames that check, run and frames use "
                        f"(default: {default_cell_dir()})")
    hmi = p.add_argument_group("the HMI (no command)")
    _bus_options(hmi, BUSES, "the HMI")
    hmi.add_argument("--period-ms", type=float, default=None, metavar="MS",
                     help="motion cycle period in ms (default: cell.toml's cycle_ms, else 2)")
    hmi.add_argument("--lang", choices=LANGS, default=None,
                     help="language (default: the setting, else the system's)")
    hmi.add_argument("--page", choices=PAGES, default=None,
                     help="the page to open")
    hmi.add_argument("--fullscreen", action="store_true",
                     help="fill the screen, no window frame (a touch panel; leave with "
                          "the window manager's close or Alt+F4)")
    hmi.add_argument("--screenshot", metavar="PNG", default=None,
                     help="open the window, let it settle, save it as PNG and exit "
                          "(starts a virtual X server when there is no display)")
    common = _option_parents()
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    kin = sub.add_parser("kin", help="forward / inverse kinematics", parents=common)
    ksub = kin.add_subparsers(dest="kin_command", metavar="fk|ik", required=True)
    fk = ksub.add_parser("fk", help="joints (deg) -> flange pose", parents=common,
                         usage="%(prog)s [-h] [--json] [--robot FILE] J1 J2 J3 J4 J5 J6")
    _numbers(fk, "joints", what=JOINTS, metavar="J1..J6",
             help="the six joint angles in degrees (negative values are fine: -10)")
    fk.add_argument("--json", action="store_true", help="machine-readable output")
    ik = ksub.add_parser("ik", help="flange pose -> joints (deg)", parents=common,
                         usage="%(prog)s [-h] [--near J1..J6] [--all] [--json] "
                               "[--robot FILE] X Y Z A B C")
    _numbers(ik, "pose", what=POSE, metavar="X..C",
             help="X Y Z (mm) A B C (deg, the robot file's Euler convention)")
    _numbers(ik, "--near", what=JOINTS, metavar="J1..J6",
             help="six previous joint values for the least-change pick (default: home)")
    ik.add_argument("--all", action="store_true", help="list every solution")
    ik.add_argument("--json", action="store_true", help="machine-readable output")

    chk = sub.add_parser("check", help="compile program files and print diagnostics",
                         parents=common,
                         description="Compile program files against the robot file (its "
                                     "joint ranges and limits) and print file:line:col "
                                     "diagnostics; exit 1 when any file has an error.")
    chk.add_argument("files", nargs="+", metavar="FILE", help=f"program: {PROGRAM_RULE}")

    run = sub.add_parser(
        "run", help="run a program on the simulated cell (AUTOMATIC, real time by default)",
        parents=common,
        description="Run a program on the simulated cell in AUTOMATIC mode. Real time is "
                    "the default: the robot takes as long as the real one would. --fast "
                    "runs on simulated time, as fast as the CPU allows, through the same "
                    "worker code path. A MoveL or MoveC whose start is not where the robot "
                    "stands is approached first with a slow MoveJ, announced before it "
                    "moves. Output files are checked before anything moves.")
    run.add_argument("file", metavar="FILE", help=f"program: {PROGRAM_RULE}")
    run.add_argument("--fast", action="store_true",
                     help="simulated time, as fast as the CPU allows (default: real time)")
    run.add_argument("--reset", action="store_true",
                     help="reset an error stop (drive faults, a lost bus) before powering on; "
                          "without it a run refuses to start on a faulted cell")
    run.add_argument("--record", metavar="CSV", help="record every cycle to this CSV file")
    run.add_argument("--report", metavar="MD",
                     help="write the accuracy report (Markdown) and print its figures")
    run.add_argument("--plot", metavar="IMAGE",
                     help="write a 3D plot of the TCP path (.png, .pdf, .svg, ...) and print "
                          "the accuracy figures")
    run.add_argument("--period-ms", type=_period, default=None, metavar="MS",
                     help="cycle period, 1..8 ms (default: cell.toml's cycle_ms, else 2)")
    _bus_options(run, BUSES, "the run")

    mst = sub.add_parser(
        "master", parents=common,
        help="record the drives' position offsets with the robot at its mechanical zero "
             "marks (real cell, cell.toml)",
        description="Mastering: with every joint at its mechanical zero mark, the raw "
                    "position each absolute encoder reports becomes that axis's "
                    "offset_counts in the cell folder's cell.toml (the previous file is "
                    "kept as cell.toml.bak). Brings the EtherCAT bus up with the drives "
                    "disabled, and is refused unless the robot is powered off or at "
                    "standstill. Restart the HMI afterwards: the bus reads the offsets when "
                    "it starts.")
    mst.add_argument("--ifname", metavar="IF", default=None,
                     help="the network interface of the EtherCAT segment (default: "
                          "cell.toml's ifname)")
    mst.add_argument("--yes", action="store_true",
                     help="the robot is at its zero marks: do not ask")

    cel = sub.add_parser(
        "cell", parents=common,
        help="the real cell's configuration (cell.toml): show, init, scan",
        description="The cell folder's cell.toml, which --bus soem uses (docs/fieldbus.md, "
                    "Commissioning a real cell).")
    csub = cel.add_subparsers(dest="cell_command", required=True, metavar="show|init|scan")
    csub.add_parser("show", parents=common,
                    help="check cell.toml and print the configuration the bus would use")
    cinit = csub.add_parser("init", parents=common,
                            help="write cell.toml with the documented defaults (not over "
                                 "one)")
    cinit.add_argument("--ifname", metavar="IF", default=None, help="the segment's interface")
    cscan = csub.add_parser("scan", parents=common,
                            help="list the slaves that answer on an interface, with their "
                                 "identities (nothing is configured or moved)")
    cscan.add_argument("--ifname", metavar="IF", default=None,
                       help="the segment's interface (default: cell.toml's ifname)")
    # Listed for --help; its arguments are the virtual cell's own (see _dispatch).
    sub.add_parser("vcell", add_help=False,
                   help="the virtual EtherCAT cell (6 CiA 402 drives and a 16/16 I/O "
                        "slave) on a network interface: vcell --ifname IF [--drives N] "
                        "[--control PATH]; Ctrl-C stops it")
    _programs_parsers(sub, common)
    _points_parsers(sub, common, PROGRAM_RULE)
    _frames_parsers(sub, common)
    _backup_parsers(sub, common)
    return p


def _programs_parsers(sub: Any, common: list[argparse.ArgumentParser]) -> None:
    prog = sub.add_parser("programs", parents=common,
                          help="the programs folder: list, new, show, copy, rename, delete")
    psub = prog.add_subparsers(dest="programs_command", required=True,
                               metavar="list|new|show|copy|rename|delete")
    psub.add_parser("list", help="list the programs", parents=common)
    p = psub.add_parser("new", help="create an empty program", parents=common)
    p.add_argument("name")
    p = psub.add_parser("show", help="print a program", parents=common)
    p.add_argument("name")
    p = psub.add_parser("copy", help="save a program under another name", parents=common)
    p.add_argument("name")
    p.add_argument("new_name")
    p = psub.add_parser("rename", help="rename a program", parents=common)
    p.add_argument("name")
    p.add_argument("new_name")
    p = psub.add_parser("delete", help="delete a program", parents=common)
    p.add_argument("name")


def _points_parsers(sub: Any, common: list[argparse.ArgumentParser], rule: str) -> None:
    pts = sub.add_parser("points", parents=common,
                         help="teach points of a program: list, add, update, rename, delete",
                         description=f"Teach points of a program. FILE is {rule}, so "
                                     "'programs new cell1' then 'points cell1 list' works.")
    pts.add_argument("file", metavar="FILE", help=f"program: {rule}")
    tsub = pts.add_subparsers(dest="points_command", required=True,
                              metavar="list|add|update|rename|delete")
    tsub.add_parser("list", help="list the points", parents=common)
    p = tsub.add_parser("add", help="teach a point from joints (pose by forward kinematics)",
                        parents=common,
                        usage="%(prog)s [-h] [--name NAME] [--robot FILE] [--dir FOLDER] "
                              "--joints J1..J6")
    p.add_argument("--name", help="point name (default: the next free P<n>)")
    _numbers(p, "--joints", what=JOINTS, metavar="J1..J6", required=True,
             help="the six joint angles in degrees")
    p = tsub.add_parser("update", help="re-teach a point from joints", parents=common,
                        usage="%(prog)s [-h] [--robot FILE] [--dir FOLDER] name --joints J1..J6")
    p.add_argument("name")
    _numbers(p, "--joints", what=JOINTS, metavar="J1..J6", required=True,
             help="the six joint angles in degrees")
    p = tsub.add_parser("rename", help="rename a point and its uses", parents=common)
    p.add_argument("name")
    p.add_argument("new_name")
    p = tsub.add_parser("delete", help="delete a point (refused while it is used)",
                        parents=common)
    p.add_argument("name")


def _frames_parsers(sub: Any, common: list[argparse.ArgumentParser]) -> None:
    from er50hmi.kinematics.calibration import DEFAULT_TCP_TOLERANCE_MM

    frm = sub.add_parser("frames", parents=common,
                         help="tool and user frames of the cell folder: list, set, delete, "
                              "select, calibrate-tool, calibrate-user",
                         description="Tool frames (flange -> TCP) and user frames (user -> "
                                     "base) saved in the cell folder (--cell-dir); every "
                                     "Cell, check and run starts with them.")
    fsub = frm.add_subparsers(dest="frames_command", required=True,
                              metavar="list|set|delete|select|calibrate-tool|calibrate-user")
    fsub.add_parser("list", help="list the tools and user frames (* active)", parents=common)
    p = fsub.add_parser("set", help="define or replace a tool or user frame", parents=common,
                        usage="%(prog)s [-h] [--robot FILE] [--cell-dir DIR] NAME "
                              "(--tool | --user) X Y Z A B C")
    p.add_argument("name", metavar="NAME")
    kind = p.add_mutually_exclusive_group(required=True)
    _numbers(kind, "--tool", what=POSE, metavar="X..C", dest="tool_pose",
             help="a tool: flange -> TCP pose, X Y Z (mm) A B C (deg)")
    _numbers(kind, "--user", what=POSE, metavar="X..C", dest="user_pose",
             help="a user frame: user -> base pose, X Y Z (mm) A B C (deg)")
    p = fsub.add_parser("delete", help="delete a tool or user frame", parents=common)
    p.add_argument("name", metavar="NAME")
    kind = p.add_mutually_exclusive_group(required=True)
    kind.add_argument("--tool", action="store_true", help="NAME is a tool")
    kind.add_argument("--user", action="store_true", help="NAME is a user frame")
    p = fsub.add_parser("select", help="choose the active tool and/or frame", parents=common)
    p.add_argument("--tool", dest="select_tool", metavar="NAME",
                   help="the active tool (the robot file's tool or a defined one)")
    p.add_argument("--frame", dest="select_frame", metavar="NAME",
                   help="the active frame: base, tool or a user frame")
    p = fsub.add_parser(
        "calibrate-tool", parents=common,
        help="a tool's TCP from 4 or more joint vectors touching one fixed tip",
        usage="%(prog)s [-h] [--tolerance MM] [--robot FILE] [--cell-dir DIR] NAME "
              "--joints J1..J6 --joints J1..J6 --joints J1..J6 --joints J1..J6 [...]")
    p.add_argument("name", metavar="NAME")
    _numbers(p, "--joints", what=JOINTS, metavar="J1..J6", append=True, required=True,
             help="the joints (deg) at one touch of the tip; repeat 4 or more times from "
                  "clearly different orientations")
    p.add_argument("--tolerance", type=_tolerance, default=DEFAULT_TCP_TOLERANCE_MM,
                   metavar="MM", help="largest residual accepted (default "
                                      f"{DEFAULT_TCP_TOLERANCE_MM:g} mm)")
    p = fsub.add_parser(
        "calibrate-user", parents=common,
        help="a user frame from three points: origin, a point on +x, a point in the xy plane",
        usage="%(prog)s [-h] [--robot FILE] [--cell-dir DIR] NAME "
              "(--origin X Y Z | --joints-origin J1..J6) (--x-point X Y Z | --joints-x J1..J6) "
              "(--xy-point X Y Z | --joints-xy J1..J6)")
    p.add_argument("name", metavar="NAME")
    for flag, jflag, what in (("--origin", "--joints-origin", "the origin"),
                              ("--x-point", "--joints-x", "a point on the +x axis"),
                              ("--xy-point", "--joints-xy", "a point in the xy plane (+y side)")):
        _numbers(p, flag, what=POINT, metavar="X Y Z", help=f"{what}, in the base frame (mm)")
        _numbers(p, jflag, what=JOINTS, metavar="J1..J6",
                 help=f"{what} as joints (deg): the TCP of the active tool there")


def _fmt(values: Sequence[float], digits: int = 4) -> str:
    # round() then + 0.0 keeps "-0.000" out of the readout
    return " ".join(f"{round(float(v), digits) + 0.0:.{digits}f}" for v in values)


def _cmd_kin(args: argparse.Namespace, robot: Robot) -> int:
    if args.kin_command == "fk":
        viol = robot.violations(args.joints)
        pose = robot.forward_pose(args.joints)
        if args.json:
            print(json.dumps({"joints_deg": args.joints, "pose": dict(zip(
                ("x_mm", "y_mm", "z_mm", "a_deg", "b_deg", "c_deg"), pose, strict=True)),
                "convention": robot.convention, "in_range": not viol,
                "violations": [v.describe() for v in viol]}))
        else:
            print(f"flange pose ({robot.convention}): x y z = {_fmt(pose[:3])} mm, "
                  f"a b c = {_fmt(pose[3:])} deg")
            for v in viol:
                print(f"warning: {v.describe()}")
        return 0
    t = robot.pose_to_matrix(args.pose)
    if args.all:
        sols = robot.inverse_all(t, q4_hint_deg=args.near[3] if args.near else 0.0)
        if args.json:
            print(json.dumps({"solutions": [
                {"joints_deg": list(map(float, s.q)), "arm": s.arm, "elbow": s.elbow,
                 "wrist": s.wrist, "in_range": s.in_range,
                 "violations": [v.describe() for v in s.violations]} for s in sols]}))
        else:
            if not sols:
                print("no solution: pose unreachable")
            for s in sols:
                flag = "in range" if s.in_range else "OUT OF RANGE: " + "; ".join(
                    v.describe() for v in s.violations)
                print(f"{_fmt(s.q, 3)}  [{s.arm}/{s.elbow}/{s.wrist}] {flag}")
        return 0 if any(s.in_range for s in sols) else 1
    res = robot.inverse(t, near=args.near)
    if args.json:
        out: dict[str, object] = {"ok": res.ok, "kind": res.kind, "reason": res.reason}
        if res.ok and res.q_deg is not None and res.solution is not None:
            out.update(joints_deg=[float(v) for v in res.q_deg], arm=res.solution.arm,
                       elbow=res.solution.elbow, wrist=res.solution.wrist)
        print(json.dumps(out))
    elif res.ok and res.q_deg is not None and res.solution is not None:
        s = res.solution
        print(f"joints: {_fmt(res.q_deg, 4)} deg  [{s.arm}/{s.elbow}/{s.wrist}]")
    else:
        print(f"no solution: {res.reason}")
    return 0 if res.ok else 1


def _cell_tools(args: argparse.Namespace, robot: Robot, command: str) -> dict[str, Any]:
    """The cell folder's tool table for the compiler; its problems printed as warnings."""
    from er50hmi.cellfolder import cell_frames

    loaded = cell_frames(args.cell_dir, robot)
    for problem in loaded.problems:
        print(f"er50hmi {command}: warning: {problem}", file=sys.stderr)
    return dict(loaded.tools)


def _cmd_check(args: argparse.Namespace, robot: Robot) -> int:
    from er50hmi.program import check_files
    from er50hmi.program.cli_files import locate_program
    from er50hmi.program.files import ProgramFileError

    paths: list[str] = []
    for name in args.files:
        try:
            paths.append(str(locate_program(name, args.dir)))
        except ProgramFileError:
            paths.append(name)  # check reports it as unreadable, at the name given
    return check_files(paths, robot=robot, tools=_cell_tools(args, robot, "check"))


def _cmd_run(args: argparse.Namespace) -> int:
    from er50hmi.app import CellChoice, cell_defaults, plan_cell
    from er50hmi.kinematics import RobotFileError
    from er50hmi.program.cli_files import locate_program
    from er50hmi.program.files import ProgramFileError
    from er50hmi.report.run import run_program

    try:
        path = locate_program(args.file, args.dir)
    except ProgramFileError as exc:
        print(f"er50hmi run: {exc}", file=sys.stderr)
        return 1
    defaults = cell_defaults(args.cell_dir)
    bus = args.bus or defaults.bus
    if bus == "soem" and args.fast:
        print("er50hmi run: --fast runs on simulated time, the EtherCAT bus in real time: "
              "leave out --fast, or use --bus sim; nothing was moved", file=sys.stderr)
        return EXIT_USAGE
    period_s = args.period_ms / 1000.0 if args.period_ms is not None else defaults.period_s
    try:
        plan = plan_cell(CellChoice(robot_file=args.robot, cell_dir=args.cell_dir, bus=bus,
                                    period_s=period_s, ifname=args.ifname))
    except (RobotFileError, ValueError) as exc:
        print(f"er50hmi run: {exc}; nothing was moved", file=sys.stderr)
        return 1
    from er50hmi.motion.cell import ControllerLost

    try:
        return run_program(str(path), plan, fast=args.fast, record=args.record,
                           report_md=args.report, plot_png=args.plot,
                           reset=args.reset).exit_code
    except ControllerLost as exc:   # the bus did not come up (EtherCAT): say why
        print(f"er50hmi run: {exc}; nothing was moved", file=sys.stderr)
        return 1


def _load_robot(path: str | None) -> Robot | None:
    """The robot file every command uses; None (and the reason printed) if it is bad."""
    from er50hmi.kinematics import RobotFileError, load_robot

    try:
        return load_robot(path)
    except RobotFileError as exc:
        print(f"er50hmi: {exc}", file=sys.stderr)
        return None


def _dispatch(argv: Sequence[str] | None) -> int:
    args_list = list(sys.argv[1:] if argv is None else argv)
    if args_list[:1] == ["vcell"]:
        # The virtual cell parses its own arguments (and prints its own --help).
        from er50hmi.vcell.cli import main as vcell_main

        return vcell_main(args_list[1:], prog="er50hmi vcell")
    parser = _parser()
    args = parser.parse_args(argv)
    np.set_printoptions(suppress=True)
    command = args.command
    robot: Robot | None = None
    # A --robot given is always loaded, so a bad file is reported whatever the command;
    # without one, only the commands that compute with the robot load the shipped file
    # (check and frames: the cell folder's frames are checked against its tool).
    needs_robot = command in ("kin", "check", "frames") or (
        command == "points" and args.points_command in ("add", "update"))
    if args.robot is not None or needs_robot:
        robot = _load_robot(args.robot)
        if robot is None:
            return 1
    if command == "kin":
        assert robot is not None
        return _cmd_kin(args, robot)
    if command == "check":
        assert robot is not None
        return _cmd_check(args, robot)
    if command == "frames":
        from er50hmi.frames_cli import frames_main

        assert robot is not None
        return frames_main(args, robot)
    if command == "programs":
        from er50hmi.program.cli_files import programs_main

        return programs_main(args)
    if command == "points":
        from er50hmi.program.cli_files import points_main

        return points_main(args, robot=robot)
    if command == "run":
        return _cmd_run(args)
    if command == "master":
        return _cmd_master(args)
    if command == "cell":
        return _cmd_cell(args)
    if command in ("backup", "restore"):
        return _cmd_backup(args)
    return _cmd_hmi(args)


def _cmd_cell(args: argparse.Namespace) -> int:
    """cell show | init | scan: the real cell's configuration for commissioning."""
    from er50hmi.cellconfig import (
        CELL_FILE,
        CellConfigError,
        default_config,
        load_cell_config,
        render_cell_config,
        save_config,
    )
    from er50hmi.cellfolder import CellFolder
    from er50hmi.kinematics import RobotFileError, load_robot

    folder = CellFolder(args.cell_dir).path
    name = f"er50hmi cell {args.cell_command}"
    try:
        robot = load_robot(args.robot)
    except RobotFileError as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        return 1
    m = robot.model
    try:
        cfg = load_cell_config(folder, m.gear_ratio, m.encoder_counts_per_rev)
    except CellConfigError as exc:
        if args.cell_command != "scan":
            print(f"{name}: {exc}", file=sys.stderr)
            return 1
        cfg = None
    if args.cell_command == "show":
        if cfg is None:
            print(f"# no {folder / CELL_FILE}: the defaults (er50hmi cell init writes them)")
            cfg = default_config(m.gear_ratio, m.encoder_counts_per_rev)
        print(render_cell_config(cfg), end="")
        return 0
    if args.cell_command == "init":
        if cfg is not None:
            print(f"{name}: {folder / CELL_FILE} exists; nothing was written (edit it, or "
                  "remove it first)", file=sys.stderr)
            return 1
        try:
            saved = save_config(folder, default_config(
                m.gear_ratio, m.encoder_counts_per_rev, ifname=args.ifname or ""))
        except OSError as exc:
            print(f"{name}: cannot write {folder / CELL_FILE}: {exc}", file=sys.stderr)
            return 1
        print(f"wrote {saved.path} (the documented defaults; the identities are "
              "assumptions: check them with 'er50hmi cell scan')")
        return 0
    from er50hmi.fieldbus.soem import BusStartError, identity_problems, scan_segment

    ifname = args.ifname or (cfg.ifname if cfg is not None else "")
    try:
        found = scan_segment(ifname)
    except BusStartError as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        return 1
    for f in found:
        print(f"slave {f.position}: {f.name or 'unnamed'}  vendor_id = 0x{f.vendor_id:08X}  "
              f"product_code = 0x{f.product_code:08X}  revision = 0x{f.revision:08X}")
    want = cfg or default_config(m.gear_ratio, m.encoder_counts_per_rev)
    problems = identity_problems(found, want, ifname)
    for p in problems:
        print(f"differs from {'cell.toml' if cfg else 'the defaults'}: {p}")
    if not problems:
        print(f"matches {'cell.toml' if cfg else 'the defaults'}")
    return 0


def _cmd_master(args: argparse.Namespace) -> int:
    """Mastering on the real cell: bus up with the drives disabled, refuse unless still,
    record and save the offsets."""
    from er50hmi.app import CellChoice, cell_defaults, plan_cell
    from er50hmi.kinematics import RobotFileError
    from er50hmi.mastering import MasteringError, describe, master_cell
    from er50hmi.motion.cell import ControllerLost

    defaults = cell_defaults(args.cell_dir)
    try:
        plan = plan_cell(CellChoice(robot_file=args.robot, cell_dir=args.cell_dir,
                                    bus="soem", period_s=defaults.period_s,
                                    ifname=args.ifname))
    except (RobotFileError, ValueError) as exc:
        print(f"er50hmi master: {exc}; nothing was saved", file=sys.stderr)
        return 1
    for problem in plan.problems:
        print(f"er50hmi master: warning: {problem}", file=sys.stderr)
    if not args.yes:
        if not sys.stdin.isatty():
            print("er50hmi master: put every joint at its mechanical zero mark, then run "
                  "again with --yes (no terminal to ask); nothing was saved", file=sys.stderr)
            return 1
        answer = input("Is every joint at its mechanical zero mark? Type yes to record the "
                       "offsets: ")
        if answer.strip().lower() != "yes":
            print("er50hmi master: not confirmed; nothing was saved", file=sys.stderr)
            return 1
    assert plan.bus_config is not None
    try:
        with plan.cell(transport="thread") as cell:
            # Two snapshots 0.2 s apart: the actual velocity is the cycle's, the pause lets a
            # drive that is still settling show it.
            cell.keep_alive(0.2)
            status = cell.status()
            saved = master_cell(status, plan.robot, plan.bus_config,
                                _cell_folder(args.cell_dir))
    except ControllerLost as exc:
        print(f"er50hmi master: {exc}; nothing was saved", file=sys.stderr)
        return 1
    except (MasteringError, OSError) as exc:
        print(f"er50hmi master: {exc}; nothing was saved", file=sys.stderr)
        return 1
    for line in describe(saved, status.joints_deg):
        print(line)
    print("restart er50hmi: the bus reads the offsets when it starts")
    return 0


def _backup_parsers(sub: Any, common: list[argparse.ArgumentParser]) -> None:
    bak = sub.add_parser(
        "backup", parents=common,
        help="write the cell folder and the programs to one archive (.tar.gz)",
        description="Back up the cell folder (frames, cell.toml, settings, users and their "
                    ".bak copies) and the programs folder's programs to one .tar.gz with a "
                    "manifest (robot model, sha256 of every file). The archive is written "
                    "to a temp file and renamed: never half an archive (docs/cell-folder.md).")
    bak.add_argument("file", metavar="FILE", help="the archive to write, e.g. cell1.tar.gz")
    rst = sub.add_parser(
        "restore", parents=common,
        help="replace the cell folder's files and the programs by an archive's",
        description="Restore an archive of 'er50hmi backup'. The whole archive is checked "
                    "first (damaged, another robot model, unsafe members or too large: "
                    "refused, nothing changes); the current state is kept as "
                    "<cell folder>.pre-restore-<time>.tar.gz next to the cell folder. "
                    "Restart er50hmi afterwards: the files are read when it starts.")
    rst.add_argument("file", metavar="FILE", help="the archive to restore")
    rst.add_argument("--yes", action="store_true",
                     help="replace the current files without asking")


def _cmd_backup(args: argparse.Namespace) -> int:
    """backup FILE | restore FILE [--yes]."""
    from pathlib import Path

    from er50hmi.backup import BackupError, create_backup, restore_backup
    from er50hmi.kinematics import RobotFileError, load_robot
    from er50hmi.program.files import default_programs_dir

    name = f"er50hmi {args.command}"
    try:
        robot = load_robot(args.robot)
    except RobotFileError as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        return 1
    cell = _cell_folder(args.cell_dir)
    programs = Path(args.dir) if args.dir else default_programs_dir()
    try:
        if args.command == "backup":
            made = create_backup(cell, programs, args.file, robot)
            print(f"wrote {made.path}: {len(made.files)} files of {cell} and {programs} "
                  f"({made.robot})")
            return 0
        if not args.yes:
            if not sys.stdin.isatty():
                print(f"{name}: restoring replaces the files of {cell} and the programs in "
                      f"{programs}; run again with --yes (no terminal to ask); nothing was "
                      "restored", file=sys.stderr)
                return 1
            answer = input(f"Replace the files of {cell} and the programs in {programs} by "
                           f"those of {args.file}? Type yes: ")
            if answer.strip().lower() != "yes":
                print(f"{name}: not confirmed; nothing was restored", file=sys.stderr)
                return 1
        done = restore_backup(args.file, cell, programs, robot)
    except BackupError as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        return 1
    for what, members in (("changed", done.changed), ("added", done.added),
                          ("removed", done.removed)):
        for m in members:
            print(f"{what}: {m}")
    if not done.touched:
        print(f"nothing changed: {cell} and {programs} already hold {args.file}")
    if done.pre_restore is not None:
        print(f"the state before is kept in {done.pre_restore}")
    print("restart er50hmi: the files are read when it starts")
    return 0


def _cell_folder(cell_dir: str | None) -> Any:
    from er50hmi.cellfolder import CellFolder

    return CellFolder(cell_dir).path


def _cmd_hmi(args: argparse.Namespace) -> int:
    """No command: the HMI window (or its screenshot)."""
    from er50hmi.app import CellChoice, cell_defaults
    from er50hmi.hmi.main import HmiOptions, run

    defaults = cell_defaults(args.cell_dir)
    period_ms = defaults.period_s * 1000.0 if args.period_ms is None else args.period_ms
    lo, hi = PERIOD_MS_RANGE
    if not (math.isfinite(period_ms) and lo <= period_ms <= hi):
        print(f"er50hmi: --period-ms {period_ms:g}: must be {lo:g}..{hi:g} ms",
              file=sys.stderr)
        return EXIT_USAGE
    if args.screenshot is not None:
        target = os.path.dirname(os.path.abspath(args.screenshot))
        if not os.path.isdir(target) or not os.access(target, os.W_OK):
            print(f"er50hmi: --screenshot {args.screenshot}: the folder {target} is not "
                  f"writable", file=sys.stderr)
            return 1
    choice = CellChoice(robot_file=args.robot, cell_dir=args.cell_dir,
                        bus=args.bus or defaults.bus, period_s=period_ms / 1000.0,
                        ifname=args.ifname)
    if choice.bus == "soem":
        # cell.toml and the interface are checked before any window opens.
        from er50hmi.app import plan_cell
        from er50hmi.kinematics import RobotFileError

        try:
            plan_cell(choice)
        except (RobotFileError, ValueError) as exc:
            print(f"er50hmi: {exc}", file=sys.stderr)
            return 1
    return run(HmiOptions(choice=choice, programs_dir=args.dir, lang=args.lang or "",
                          page=args.page or "", screenshot=args.screenshot,
                          fullscreen=args.fullscreen,
                          bus_from_command_line=args.bus is not None))


def _silence_stdout() -> None:
    """Point stdout at devnull so the interpreter's final flush cannot fail again."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        return  # not a real file (captured by a test): nothing is flushed at exit
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
    finally:
        os.close(devnull)


def _flush_stdout() -> None:
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
        raise


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (argparse raises SystemExit itself)."""
    try:
        try:
            code = _dispatch(argv)
        except SystemExit:  # --help, usage errors: flush what argparse printed first
            _flush_stdout()
            raise
        _flush_stdout()
        return code
    except BrokenPipeError:
        # The reader went away (``| head``): nothing left to say to anyone.
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except KeyboardInterrupt:
        print("er50hmi: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # the last resort: every known failure is handled where it arises
        if os.environ.get(DEBUG_ENV):
            raise
        print(f"er50hmi: internal error: {type(exc).__name__}: {exc} "
              f"(set {DEBUG_ENV}=1 to see where)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
