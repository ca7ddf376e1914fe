"""The one entry point: ``er50hmi`` (GUI by default) and its headless commands.

Sub-commands: ``kin`` (forward/inverse kinematics), ``check`` (compile
programs), ``run`` (run a program on the simulated cell), ``programs`` (the
programs folder) and ``points`` (teach points of a program file). Each command's
module is imported only when that command runs, so a headless command never
loads Qt.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence

import numpy as np

EXIT_USAGE = 2


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="er50hmi",
        description="HMI and motion controller for the EFORT ER50 robot. "
                    "Without a command: start the HMI on the simulated cell.",
    )
    p.add_argument("--robot", metavar="FILE", help="robot file (default: the shipped ER50)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    kin = sub.add_parser("kin", help="forward / inverse kinematics")
    ksub = kin.add_subparsers(dest="kin_command", metavar="fk|ik", required=True)
    fk = ksub.add_parser("fk", help="joints (deg) -> flange pose")
    fk.add_argument("joints", nargs=6, type=_finite, metavar="J", help="J1 .. J6 in degrees")
    fk.add_argument("--json", action="store_true", help="machine-readable output")
    ik = ksub.add_parser("ik", help="flange pose -> joints (deg)")
    ik.add_argument("pose", nargs=6, type=_finite, metavar="P",
                    help="X Y Z (mm) A B C (deg, the robot file's Euler convention)")
    ik.add_argument("--near", nargs=6, type=_finite, metavar="J",
                    help="previous joints for the least-change pick (default: home)")
    ik.add_argument("--all", action="store_true", help="list every solution")
    ik.add_argument("--json", action="store_true", help="machine-readable output")

    chk = sub.add_parser("check", help="compile program files and print diagnostics")
    chk.add_argument("files", nargs="+", metavar="FILE", help="program .txt files")

    run = sub.add_parser("run", help="run a program on the simulated cell (AUTOMATIC)")
    run.add_argument("file", metavar="FILE", help="program .txt file")
    run.add_argument("--fast", action="store_true",
                     help="simulated time, as fast as the CPU allows (same code path)")
    run.add_argument("--record", metavar="CSV", help="record every cycle to this CSV file")
    run.add_argument("--report", metavar="MD", help="write the accuracy report (Markdown)")
    run.add_argument("--plot", metavar="PNG", help="write a 3D plot of the TCP path")
    run.add_argument("--period-ms", type=_period, default=2.0, metavar="MS",
                     help="cycle period, 1..8 ms (default 2)")

    from er50hmi.program.cli_files import add_parsers

    add_parsers(sub, _finite)
    return p


def _period(text: str) -> float:
    value = _finite(text)
    if not 1.0 <= value <= 8.0:
        raise argparse.ArgumentTypeError(f"cycle period must be 1..8 ms, not {text}")
    return value


def _fmt(values: Sequence[float], digits: int = 4) -> str:
    # round() then + 0.0 keeps "-0.000" out of the readout
    return " ".join(f"{round(float(v), digits) + 0.0:.{digits}f}" for v in values)


def _cmd_kin(args: argparse.Namespace) -> int:
    from er50hmi.kinematics import RobotFileError, load_robot

    try:
        robot = load_robot(args.robot)
    except RobotFileError as exc:
        print(f"er50hmi: {exc}", file=sys.stderr)
        return 1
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


def _demo() -> int:
    """Shown by ``er50hmi`` until the HMI is available: help and a kinematics demo."""
    from er50hmi.kinematics import load_robot

    _parser().print_help()
    robot = load_robot()
    q = [0.0, 0.0, 0.0, 0.0, 30.0, 0.0]
    pose = robot.forward_pose(q)
    res = robot.inverse(robot.forward(q), near=q)
    print("\nKinematics demo (ER50):")
    print(f"  FK {_fmt(q, 1)} deg -> x y z = {_fmt(pose[:3], 3)} mm, "
          f"a b c = {_fmt(pose[3:], 3)} deg")
    print(f"  IK back (least change) -> {_fmt(res.q_deg if res.q_deg is not None else [], 3)}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    np.set_printoptions(suppress=True)
    if args.command == "kin":
        return _cmd_kin(args)
    if args.command == "check":
        from er50hmi.program import check_files

        return check_files(args.files)
    if args.command == "programs":
        from er50hmi.program.cli_files import programs_main

        return programs_main(args)
    if args.command == "points":
        from er50hmi.program.cli_files import points_main

        return points_main(args, robot_file=args.robot)
    if args.command == "run":
        from er50hmi.report.run import run_program

        return run_program(args.file, fast=args.fast, record=args.record,
                           report_md=args.report, plot_png=args.plot,
                           robot_file=args.robot, period_s=args.period_ms / 1000.0).exit_code
    return _demo()


if __name__ == "__main__":
    sys.exit(main())
