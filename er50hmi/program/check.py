"""``er50hmi check FILE...``: compile program files and print their diagnostics.

Owns the command-line check: each file is opened without blocking, must be a
regular file (a FIFO or a device such as ``/dev/zero`` is refused at once),
is read up to the program size limit plus one byte (a larger file is refused
before parsing, naming its size and the limit), decoded as UTF-8 (a BOM is
accepted) and compiled. A file that cannot be read or is not UTF-8 becomes a
diagnostic like any other, never a traceback. Ends with a one-line summary;
the exit status is 1 when any file has an error.
"""

from __future__ import annotations

import os
import stat
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TextIO

from er50hmi.kinematics import Robot
from er50hmi.program.compiler import MAX_PROGRAM_BYTES, compile_program, program_size_message
from er50hmi.program.diagnostics import Diagnostic, Severity, plural
from er50hmi.program.files import BOM, utf8_problem
from er50hmi.program.lexer import line_col


class _NotReadable(Exception):
    """Why a path cannot be checked; the message is the diagnostic's."""


def _kind_of(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def read_program_bytes(path: str | Path, shown: str) -> bytes:
    """The bytes of a regular file of at most :data:`MAX_PROGRAM_BYTES`; else _NotReadable.

    O_NONBLOCK: opening a FIFO with no writer must not hang before fstat can
    tell what it is. At most limit + 1 bytes are read, so a device that never
    ends (``/dev/zero``) or a huge file costs no memory.
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        raise _NotReadable(f"cannot read the file: {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise _NotReadable(f"cannot read the file: it is {_kind_of(st.st_mode)}, not a "
                               f"regular file")
        if st.st_size > MAX_PROGRAM_BYTES:
            raise _NotReadable(program_size_message(shown, st.st_size))
        chunks: list[bytes] = []
        got = 0
        while got <= MAX_PROGRAM_BYTES:
            part = os.read(fd, MAX_PROGRAM_BYTES + 1 - got)
            if not part:
                break
            chunks.append(part)
            got += len(part)
        if got > MAX_PROGRAM_BYTES:  # it grew while we read
            raise _NotReadable(program_size_message(shown, got, exact=False))
        return b"".join(chunks)
    except OSError as exc:
        raise _NotReadable(f"cannot read the file: {exc.strerror or exc}") from None
    finally:
        os.close(fd)


def check_source(data: bytes, file: str, robot: Robot | None = None,
                 tools: Mapping[str, Sequence[float]] | None = None) -> tuple[Diagnostic, ...]:
    """The diagnostics of one file's bytes; ``tools``: the cell's tool table by name."""
    problem = utf8_problem(data)
    if problem is not None:
        # Line and column as the compiler counts them (a lone CR ends a line too).
        head = data[:problem.offset].decode("utf-8", errors="replace")
        line, col = line_col(head, len(head))
        return (Diagnostic(file, line, col,
                           f"not UTF-8 text: {problem.reason} at byte offset {problem.offset}"),)
    text = data[len(BOM):].decode("utf-8") if data.startswith(BOM) else data.decode("utf-8")
    return compile_program(text, file=file, robot=robot, tools=tools).diagnostics


def check_files(paths: Sequence[str | Path], out: TextIO | None = None,
                robot: Robot | None = None,
                tools: Mapping[str, Sequence[float]] | None = None) -> int:
    """Check program files; print diagnostics and a summary to ``out``. ``tools``: the
    cell folder's tool table (flange -> TCP poses by name) the programs may use.

    Returns 1 if any file has an error (or cannot be read), else 0.
    """
    stream = out if out is not None else sys.stdout
    counts = {s: 0 for s in Severity}
    failed = 0
    for path in paths:
        shown = str(path)
        try:
            data = read_program_bytes(path, shown)
        except _NotReadable as exc:
            diags: tuple[Diagnostic, ...] = (Diagnostic(shown, 1, 1, str(exc)),)
        else:
            diags = check_source(data, shown, robot, tools)
        for d in diags:
            counts[d.severity] += 1
            print(d.render(), file=stream)
        if any(d.severity == Severity.ERROR for d in diags):
            failed += 1
    n = len(paths)
    summary = (f"checked {plural(n, 'file')}: {plural(counts[Severity.ERROR], 'error')}, "
               f"{plural(counts[Severity.WARNING], 'warning')}, "
               f"{plural(counts[Severity.NOTE], 'note')}")
    if failed:
        summary += f" ({plural(failed, 'file')} with errors)"
    print(summary, file=stream)
    return 1 if failed else 0
