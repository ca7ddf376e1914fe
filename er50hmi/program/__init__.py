"""The robot program language: grammar, compiler with diagnostics, program files,
teach points and the ``check`` command.

Headless (no Qt). The public API the CLI, the executor and the HMI use:

- :func:`compile_program` -> :class:`CompileResult` (``ok``, ``diagnostics``,
  ``program``, ``points``); :class:`Diagnostic` with ``render()``; programs
  over :data:`MAX_PROGRAM_BYTES` are refused unparsed.
- The steps of a :class:`Program`: :class:`MoveJ`, :class:`MoveL`,
  :class:`MoveC`, :class:`Wait`, :class:`Jump`, :class:`SetDO`,
  :class:`WaitDI`; :func:`execution_order`
  gives the Jump semantics.
- :class:`ProgramStore` and :class:`ProgramFileError` (``files``).
- Teach points on program text (``teach``): :func:`add_point`,
  :func:`insert_point`, :func:`update_point`, :func:`delete_point`,
  :func:`rename_point`, :func:`list_points`, :func:`get_point`.
- :func:`check_files` for ``er50hmi check FILE...``.
"""

from er50hmi.program.check import check_files
from er50hmi.program.compiler import (
    DEFAULT_LINEAR_SPEED_MM_S,
    KEYWORDS,
    MAX_PROGRAM_BYTES,
    compile_program,
)
from er50hmi.program.diagnostics import Diagnostic, Severity
from er50hmi.program.files import Fingerprint, OpenedProgram, ProgramFileError, ProgramStore
from er50hmi.program.model import (
    CompileResult,
    Jump,
    MoveC,
    MoveJ,
    MoveL,
    PointDecl,
    Program,
    SetDO,
    Step,
    Wait,
    WaitDI,
    execution_order,
)
from er50hmi.program.teach import (
    TeachError,
    TeachPoint,
    add_point,
    delete_point,
    format_point,
    get_point,
    insert_point,
    list_points,
    next_free_name,
    rename_point,
    update_point,
)

__all__ = [
    "DEFAULT_LINEAR_SPEED_MM_S", "KEYWORDS", "MAX_PROGRAM_BYTES", "CompileResult", "Diagnostic",
    "Fingerprint",
    "Jump", "MoveC", "MoveJ", "MoveL", "OpenedProgram", "PointDecl", "Program",
    "ProgramFileError", "ProgramStore", "SetDO", "Severity", "Step", "TeachError", "TeachPoint",
    "Wait", "WaitDI",
    "add_point", "check_files", "compile_program", "delete_point", "execution_order",
    "format_point", "get_point", "insert_point", "list_points", "next_free_name",
    "rename_point", "update_point",
]
