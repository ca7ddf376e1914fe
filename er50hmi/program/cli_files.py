"""``er50hmi programs ...`` and ``er50hmi points ...``: the program folder and
teach points from the command line (the same store and teach functions the HMI
uses), and the one rule every command uses to find a program file.

Finding a program (:func:`locate_program`): a path that exists as given wins;
otherwise the name is looked up in the programs folder (``--dir``, default the
user's data folder), ``.txt`` added when missing. So ``programs new cell1``
followed by ``points cell1 ...`` (or ``cell1.txt``) works from any folder.

Every change goes through :class:`ProgramStore`'s atomic save with the opened
file's fingerprint, so a file changed on disk meanwhile is never overwritten.
Teaching from the command line takes the joints (the CLI has no robot to read);
the pose is their forward kinematics with the robot file's default tool.
"""

from __future__ import annotations

import argparse
import errno
import os
import stat
import sys
from pathlib import Path
from typing import TextIO

from er50hmi.kinematics import Robot
from er50hmi.program.files import ProgramFileError, ProgramStore, default_programs_dir
from er50hmi.program.teach import (
    TeachError,
    add_point,
    delete_point,
    list_points,
    rename_point,
    update_point,
)

PROGRAM_RULE = ("a path that exists as given, else a name in the programs folder "
                "(--dir; .txt added when missing)")


def programs_folder(folder: str | os.PathLike[str] | None) -> Path:
    """The programs folder ``--dir`` names, or the default one."""
    return Path(folder) if folder is not None else default_programs_dir()


def locate_program(name: str, folder: str | os.PathLike[str] | None = None) -> Path:
    """The program file ``name`` means: a path that exists as given, else FOLDER/name(.txt).

    Only looks; never creates the folder. Raises :class:`ProgramFileError`
    naming both places when neither exists.
    """
    given = Path(name)
    # lexists: a dangling link or a symlink loop "exists" and is then reported as
    # unreadable by whoever opens it, rather than silently looked up elsewhere.
    if name and os.path.lexists(given):
        return given
    base = programs_folder(folder)
    seps = {"/", os.sep} | ({os.altsep} if os.altsep else set())
    if not name.strip() or any(s in name for s in seps) or name in (".", ".."):
        raise ProgramFileError(f"{name or repr(name)}: no such file", name)
    fname = name if name.lower().endswith(".txt") else name + ".txt"
    candidate = base / fname
    if os.path.lexists(candidate):
        return candidate
    raise ProgramFileError(f"no program '{name}': no such file here, and no {fname} in the "
                           f"programs folder {base}", name)


def _regular_file(path: Path) -> None:
    """Refuse what a program store cannot open as a program (loops, folders, FIFOs)."""
    try:
        st = path.stat()
    except OSError as exc:
        raise ProgramFileError(f"{path}: cannot read: {exc.strerror or exc}", str(path)) from None
    if stat.S_ISDIR(st.st_mode):
        raise ProgramFileError(f"{path}: is a folder, not a program file", str(path))
    if not stat.S_ISREG(st.st_mode):
        raise ProgramFileError(f"{path}: not a regular file", str(path))


def _refuse_link_loop(folder: Path, name: str) -> None:
    """Name a symlink loop in the folder before the store meets it.

    The store resolves names to keep them inside the folder, and Python's
    resolve() raises RuntimeError (not OSError) on a loop; this says it plainly.
    """
    if not name or any(s in name for s in ("/", os.sep)):
        return  # the store refuses such names with its own message
    path = folder / (name if name.lower().endswith(".txt") else name + ".txt")
    if not os.path.islink(path):
        return
    try:
        path.stat()
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ProgramFileError(f"{path}: {exc.strerror}: a symbolic link loop, not a "
                                   "program (remove the link with rm)", name) from None


def programs_main(args: argparse.Namespace, out: TextIO | None = None) -> int:
    stream = out if out is not None else sys.stdout
    try:
        store = ProgramStore(args.dir)
        cmd = args.programs_command
        for name in (getattr(args, "name", None), getattr(args, "new_name", None)):
            if name is not None:
                _refuse_link_loop(store.folder, name)
        if cmd == "list":
            names = store.list()
            for name in names:
                print(name, file=stream)
            if not names:
                print(f"no programs in {store.folder}", file=stream)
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


def points_main(args: argparse.Namespace, robot: Robot | None = None,
                out: TextIO | None = None) -> int:
    """``points FILE list|add|update|rename|delete``; ``robot`` teaches (default: the ER50)."""
    stream = out if out is not None else sys.stdout
    try:
        path = locate_program(args.file, getattr(args, "dir", None))
        _regular_file(path)
        store = ProgramStore(path.parent, seed_examples=False)
        opened = store.open(path.name)
        text = opened.text
        cmd = args.points_command
        if cmd == "list":
            points = list_points(text)
            for pt in points:
                joints = ("" if pt.joints is None else
                          "  joints " + " ".join(f"{v:.4f}" for v in pt.joints))
                print(f"{pt.name:>8} (line {pt.line}): pose "
                      + " ".join(f"{v:.4f}" for v in pt.pose) + joints
                      + (f"  tool {pt.tool}" if pt.tool else ""), file=stream)
            if not points:
                print(f"no points in {path}", file=stream)
            return 0
        if cmd in ("add", "update"):
            if robot is None:
                from er50hmi.kinematics import load_robot

                robot = load_robot()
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
