"""``er50hmi check FILE...``: compile program files and print their diagnostics.

Owns the command-line check: each file is read as bytes, decoded as UTF-8
(a BOM is accepted) and compiled; a file that cannot be read or is not UTF-8
becomes a diagnostic like any other, never a traceback. Ends with a one-line
summary; the exit status is 1 when any file has an error.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

from er50hmi.kinematics import Robot
from er50hmi.program.compiler import compile_program
from er50hmi.program.diagnostics import Diagnostic, Severity, plural
from er50hmi.program.files import BOM, utf8_problem


def check_source(data: bytes, file: str, robot: Robot | None = None) -> tuple[Diagnostic, ...]:
    """The diagnostics of one file's bytes."""
    problem = utf8_problem(data)
    if problem is not None:
        return (Diagnostic(file, problem.line, problem.col,
                           f"not UTF-8 text: {problem.reason} at byte offset {problem.offset}"),)
    text = data[len(BOM):].decode("utf-8") if data.startswith(BOM) else data.decode("utf-8")
    return compile_program(text, file=file, robot=robot).diagnostics


def check_files(paths: Sequence[str | Path], out: TextIO | None = None,
                robot: Robot | None = None) -> int:
    """Check program files; print diagnostics and a summary to ``out``.

    Returns 1 if any file has an error (or cannot be read), else 0.
    """
    stream = out if out is not None else sys.stdout
    counts = {s: 0 for s in Severity}
    failed = 0
    for path in paths:
        shown = str(path)
        try:
            data = Path(path).read_bytes()
        except OSError as exc:
            diags: tuple[Diagnostic, ...] = (
                Diagnostic(shown, 1, 1, f"cannot read the file: {exc.strerror or exc}"),)
        else:
            diags = check_source(data, shown, robot)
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
