"""``er50hmi programs ...`` and ``er50hmi points ...``: the program folder and
teach points from the command line (the same store and teach functions the HMI
uses).

Every change goes through :class:`ProgramStore`'s atomic save with the opened
file's fingerprint, so a file changed on disk meanwhile is never overwritten.
Teaching from the command line takes the joints (the CLI has no robot to read);
the pose is their forward kinematics with the robot file's default tool.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TextIO

from er50hmi.program.files import ProgramFileError, ProgramStore
from er50hmi.program.teach import (
    TeachError,
    add_point,
    delete_point,
    list_points,
    rename_point,
    update_point,
)


def add_parsers(sub: argparse._SubParsersAction, number: type) -> None:  # type: ignore[type-arg]
    """Add the ``programs`` and ``points`` sub-commands to the CLI parser."""
    prog = sub.add_parser("programs", help="the programs folder: list, new, show, "
                                           "copy, rename, delete")
    prog.add_argument("--dir", metavar="FOLDER",
                      help="programs folder (default: the user's data folder)")
    psub = prog.add_subparsers(dest="programs_command", required=True,
                               metavar="list|new|show|copy|rename|delete")
    psub.add_parser("list", help="list the programs")
    p = psub.add_parser("new", help="create an empty program")
    p.add_argument("name")
    p = psub.add_parser("show", help="print a program")
    p.add_argument("name")
    p = psub.add_parser("copy", help="save a program under another name")
    p.add_argument("name")
    p.add_argument("new_name")
    p = psub.add_parser("rename", help="rename a program")
    p.add_argument("name")
    p.add_argument("new_name")
    p = psub.add_parser("delete", help="delete a program")
    p.add_argument("name")

    pts = sub.add_parser("points", help="teach points of a program file: list, add, "
                                        "update, rename, delete")
    pts.add_argument("file", metavar="FILE", help="program .txt file")
    tsub = pts.add_subparsers(dest="points_command", required=True,
                              metavar="list|add|update|rename|delete")
    tsub.add_parser("list", help="list the points")
    p = tsub.add_parser("add", help="teach a point from joints (pose by forward kinematics)")
    p.add_argument("--name", help="point name (default: the next free P<n>)")
    p.add_argument("--joints", nargs=6, type=number, required=True, metavar="J")
    p = tsub.add_parser("update", help="re-teach a point from joints")
    p.add_argument("name")
    p.add_argument("--joints", nargs=6, type=number, required=True, metavar="J")
    p = tsub.add_parser("rename", help="rename a point and its uses")
    p.add_argument("name")
    p.add_argument("new_name")
    p = tsub.add_parser("delete", help="delete a point (refused while it is used)")
    p.add_argument("name")


def programs_main(args: argparse.Namespace, out: TextIO | None = None) -> int:
    stream = out if out is not None else sys.stdout
    try:
        store = ProgramStore(args.dir)
        cmd = args.programs_command
        if cmd == "list":
            for name in store.list():
                print(name, file=stream)
        elif cmd == "new":
            opened = store.new(args.name)
            print(f"created {opened.path}", file=stream)
        elif cmd == "show":
            stream.write(store.open(args.name).text)
        elif cmd == "copy":
            opened = store.save_as(args.new_name, store.open(args.name).text)
            print(f"saved {opened.path}", file=stream)
        elif cmd == "rename":
            print(f"renamed to {store.rename(args.name, args.new_name)}", file=stream)
        elif cmd == "delete":
            store.delete(args.name)
            print(f"deleted {args.name}", file=stream)
    except ProgramFileError as exc:
        print(f"er50hmi programs: {exc}", file=sys.stderr)
        return 1
    return 0


def points_main(args: argparse.Namespace, robot_file: str | None = None,
                out: TextIO | None = None) -> int:
    stream = out if out is not None else sys.stdout
    path = Path(args.file)
    try:
        store = ProgramStore(path.parent, seed_examples=False)
        opened = store.open(path.name)
        text = opened.text
        cmd = args.points_command
        if cmd == "list":
            for pt in list_points(text):
                joints = ("" if pt.joints is None else
                          "  joints " + " ".join(f"{v:.4f}" for v in pt.joints))
                print(f"{pt.name:>8} (line {pt.line}): pose "
                      + " ".join(f"{v:.4f}" for v in pt.pose) + joints
                      + (f"  tool {pt.tool}" if pt.tool else ""), file=stream)
            return 0
        if cmd in ("add", "update"):
            from er50hmi.kinematics import load_robot

            robot = load_robot(robot_file)
            viol = robot.violations(args.joints)
            if viol:
                print(f"er50hmi points: {viol[0].describe()}", file=sys.stderr)
                return 1
            pose = robot.forward_pose(args.joints, robot.default_tool)
            if cmd == "add":
                text, name = add_point(text, args.name, pose, args.joints, robot.model.tool_name)
            else:
                name = args.name
                text = update_point(text, name, pose=pose, joints=args.joints)
            note = f"{'taught' if cmd == 'add' else 're-taught'} {name}"
        elif cmd == "rename":
            text = rename_point(text, args.name, args.new_name)
            note = f"renamed {args.name} to {args.new_name}"
        else:
            text = delete_point(text, args.name)
            note = f"deleted {args.name}"
        store.save(path.name, text, fingerprint=opened.fingerprint)
        print(f"{note} in {path}", file=stream)
    except (ProgramFileError, TeachError) as exc:
        print(f"er50hmi points: {exc}", file=sys.stderr)
        return 1
    return 0
