"""``er50hmi run``: run a program headless on the simulated cell (or EtherCAT), record, report.

Owns the headless run: check that every output file can be written (before
anything moves), compile, start a cell (AUTOMATIC; in real time, or on
simulated time with ``fast``: the same worker code path), power on, run the
program with the executor while printing progress (the approach MoveJ it adds
is announced before it moves), let the robot settle, then write the
recording, the Markdown accuracy report and the 3D plot, and print the
accuracy lines under their headings.
"""

from __future__ import annotations

import contextlib
import os
import queue
import stat
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from er50hmi.motion import commands as mc
from er50hmi.motion.status import GroupState, ReplyKind
from er50hmi.program.compiler import MAX_PROGRAM_BYTES, compile_program, program_size_message
from er50hmi.program.diagnostics import Severity, plural
from er50hmi.program.executor import Executor, RunState
from er50hmi.program.files import ProgramFileError, decode_program
from er50hmi.report.accuracy import Report, analyse, load_recording, plot_path, render_markdown

if TYPE_CHECKING:
    from er50hmi.app import CellPlan

SETTLE_S = 0.3


@dataclass(frozen=True)
class RunResult:
    exit_code: int
    wall_s: float
    robot_s: float
    report: Report | None
    message: str


def run_program(path: str, plan: CellPlan, *, fast: bool = False, record: str | None = None,
                report_md: str | None = None, plot_png: str | None = None,
                out: TextIO | None = None, reset: bool = False) -> RunResult:
    """Run the program at ``path`` on the cell ``plan`` (from ``er50hmi.app.plan_cell``:
    the robot, the cell folder's tools and frames, the cycle period)."""
    stream = out if out is not None else sys.stdout
    t_wall = time.perf_counter()

    def say(text: str) -> None:
        print(text, file=stream, flush=True)

    def fail(text: str) -> None:
        # Why the run failed goes to stderr, like every command's error line.
        print(text, file=stream if out is not None else sys.stderr, flush=True)

    try:
        data = _read_program(path)
        text, _ = decode_program(data, path)
    except OSError as exc:
        fail(f"er50hmi run: cannot read {path}: {exc.strerror or exc}")
        return RunResult(1, 0.0, 0.0, None, "unreadable")
    except ProgramFileError as exc:
        fail(f"er50hmi run: {exc}")
        return RunResult(1, 0.0, 0.0, None, "not a program file")
    problem = output_problem(path, {"--record": record, "--report": report_md,
                                    "--plot": plot_png})
    if problem is not None:
        fail(f"er50hmi run: {problem}; nothing was moved")
        return RunResult(2, 0.0, 0.0, None, "bad output path")
    robot = plan.robot
    for problem in plan.problems:
        fail(f"er50hmi run: warning: {problem}")
    result = compile_program(text, file=path, robot=robot, tools=dict(plan.tools))
    for d in result.diagnostics:
        if d.severity is Severity.ERROR or d.severity is Severity.WARNING:
            say(d.render())
    if not result.ok or result.program is None:
        fail(f"er50hmi run: {path} has {len(result.errors)} error(s); nothing was moved")
        return RunResult(1, time.perf_counter() - t_wall, 0.0, None, "compile errors")
    program = result.program
    need_rows = bool(report_md or plot_png)
    tmp: tempfile.TemporaryDirectory[str] | None = None
    csv_path = record
    if csv_path is None and need_rows:
        tmp = tempfile.TemporaryDirectory(prefix="er50hmi-run-")
        csv_path = str(Path(tmp.name) / "trace.csv")

    cfg = getattr(plan, "bus_config", None)
    where = (f"EtherCAT on {cfg.ifname}" if plan.choice.bus == "soem" and cfg is not None
             else "the simulated cell")
    say(f"running {path} on {where} ({'simulated time' if fast else 'real time'}, "
        f"{plural(len(program.steps), 'statement')})")
    code, message, robot_s = 0, "", 0.0
    # In real time the motion process runs the robot, as under the HMI (real-time
    # scheduling, this thread's heartbeat); on simulated time a thread in this process.
    transport = "thread" if fast else "process"
    with plan.cell(transport=transport, sim_time=fast, mode=mc.OperatingMode.AUTOMATIC) as cell:
        if reset:
            cell.keep_alive(0.1)     # the drives' states of the first cycles are in
        st = cell.status()
        if reset and (st.group_state is GroupState.ERROR_STOP or st.estop_latched):
            # Asked for: what an operator's Reset does (never moves: the drives are off).
            r = cell.call(mc.Reset(), 15.0)
            if r.kind is not ReplyKind.DONE:
                fail(f"er50hmi run: reset failed: {r.reason}; nothing was moved")
                return RunResult(1, time.perf_counter() - t_wall, 0.0, None, r.reason)
            say(f"reset: {st.error or 'the emergency stop latch'} cleared")
        r = cell.call(mc.Power(on=True), 10.0)
        if r.kind is not ReplyKind.DONE:
            hint = ("" if reset or not ("reset first" in r.reason or "fault" in r.reason)
                    else " (er50hmi run --reset resets it first)")
            fail(f"er50hmi run: power on failed: {r.reason}{hint}")
            return RunResult(1, time.perf_counter() - t_wall, 0.0, None, r.reason)
        if csv_path is not None:
            r = cell.call(mc.StartRecording(path=csv_path), 10.0)
            if r.kind is not ReplyKind.DONE:
                fail(f"er50hmi run: {r.reason}")
                return RunResult(2, time.perf_counter() - t_wall, 0.0, None, r.reason)
        lines = text.splitlines()
        t0 = cell.status().t_s
        # The executor's callbacks run on its thread: they only queue the line (stamped
        # with the robot time now), and this thread prints it. A print that fails (a
        # closed pipe) then happens here, where it can stop the robot, and never
        # kills the executor's thread mid-program.
        progress: queue.SimpleQueue[str] = queue.SimpleQueue()

        def on_step(_index: int, line: int) -> None:
            src = lines[line - 1].strip() if 0 < line <= len(lines) else ""
            progress.put(f"  t={cell.status().t_s - t0:9.3f} s  line {line}: {src}")

        def on_notice(_line: int, note: str) -> None:
            progress.put(f"  t={cell.status().t_s - t0:9.3f} s  approach MoveJ added: {note}")

        def print_progress() -> None:
            while True:
                try:
                    say(progress.get_nowait())
                except queue.Empty:
                    return

        ex = Executor(cell, program, on_step=on_step, on_notice=on_notice)
        started = ex.run()
        if not started:
            fail(f"er50hmi run: the program cannot start: {started.reason}")
            return RunResult(1, time.perf_counter() - t_wall, 0.0, None, started.reason)
        try:
            while ex.state in (RunState.RUNNING, RunState.STEPPING):
                cell.keep_alive(0.05)      # the heartbeat: this thread watches the robot
                print_progress()
            print_progress()
        except KeyboardInterrupt:
            _stop_on_path(ex)
            fail("er50hmi run: interrupted: the robot was stopped on its path")
            code = 130
        except BrokenPipeError:
            _stop_on_path(ex)  # nobody reads the progress any more: stop, then end quietly
            raise
        st = ex.status()
        if st.state is RunState.ERROR:
            fail(f"er50hmi run: program stopped with an error at {st.message}")
            code, message = 1, st.message
        cell.call(mc.Dwell(seconds=SETTLE_S), 30.0)  # let the servos settle for the report
        robot_s = cell.status().t_s - t0
        for ev in cell.events():
            if ev.severity.value != "info":
                say(f"  [{ev.severity.value}] {ev.message}")
        if csv_path is not None:
            cell.call(mc.StopRecording(), 60.0)
        cell.call(mc.Power(on=False), 10.0)
    report: Report | None = None
    try:
        if need_rows and csv_path is not None:
            try:
                rows = load_recording(csv_path)
            except (OSError, ValueError) as exc:
                fail(f"er50hmi run: cannot read the recording back for the report: {exc}")
                return RunResult(1, time.perf_counter() - t_wall, robot_s, None,
                                 "recording unreadable")
            report = analyse(program, rows)
            try:
                if report_md:
                    Path(report_md).write_text(render_markdown(report), encoding="utf-8")
                    say(f"report written to {report_md}")
                if plot_png:
                    plot_path(program, rows, plot_png, title=f"TCP path: {Path(path).name}")
                    say(f"plot written to {plot_png}")
            except OSError as exc:
                fail(f"er50hmi run: cannot write {exc.filename or 'an output file'}: "
                    f"{exc.strerror or exc}")
                code = code or 1
            for line in accuracy_lines(report, simulated=plan.choice.bus == "sim"):
                say(line)
    finally:
        if tmp is not None:
            tmp.cleanup()
    if record:
        say(f"recording written to {record}")
    wall = time.perf_counter() - t_wall
    say(f"done: {robot_s:.3f} s of robot time in {wall:.1f} s wall time"
        + ("" if code == 0 else f" (exit {code})"))
    return RunResult(code, wall, robot_s, report, message)


def _read_program(path: str) -> bytes:
    """The bytes of a regular file of at most the compiler's size limit.

    A FIFO would block the read forever and ``/dev/zero`` would fill the memory,
    so only a regular file is read, and only as far as the limit.
    """
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    with open(fd, "rb") as f:  # a folder: IsADirectoryError here
        st = os.fstat(f.fileno())
        if not stat.S_ISREG(st.st_mode):
            raise ProgramFileError(f"cannot read {path}: not a regular file")
        data = f.read(MAX_PROGRAM_BYTES + 1)
    if len(data) > MAX_PROGRAM_BYTES:
        raise ProgramFileError(program_size_message(path, max(st.st_size, len(data))))
    return data


def _stop_on_path(ex: Executor) -> None:
    with contextlib.suppress(Exception):
        ex.stop()
    ex.wait(30.0)


def accuracy_lines(report: Report, simulated: bool = True) -> list[str]:
    """The report's figures for the terminal, each group under its heading."""
    drives = "the simulated drives" if simulated else "the drives"
    out = [f"accuracy: taught points vs. where {drives} reached them"]
    out += [f"  {p.name:>6} ({p.role}): error {p.error_mm:.6f} mm" for p in report.points]
    if not report.points:
        out.append("  (no taught point was reached)")
    out.append("path deviation from the ideal line / circle (MoveL, MoveC)")
    out += [f"  line {pr.line} {pr.label}: commanded max {pr.cmd_max_mm:.6f} mm, "
            f"actual max {pr.act_max_mm:.6f} mm" for pr in report.paths]
    if not report.paths:
        out.append("  (no MoveL or MoveC ran)")
    return out


def output_problem(program: str | Path, outputs: dict[str, str | None]) -> str | None:
    """Why one of the output files (option -> path) cannot be written, or None.

    Checked before the run so that an hour of motion never ends in a file
    that cannot be written: the folder must exist, the target must not be a
    folder (or a FIFO or device), the program and the outputs must all be
    different files, and the target must open for writing (tried, not
    guessed from permission bits, which root ignores). An existing file is
    opened for appending and left as it is; a new one is removed again.
    """
    seen: dict[str, str] = {os.path.realpath(program): "the program"}
    for option, target in outputs.items():
        if target is None:
            continue
        if not target.strip():
            return f"{option} needs a file name"
        p = Path(target)
        folder = p.parent
        if p.is_dir():
            return f"{option} {target} is a folder; give a file name"
        if not folder.is_dir():
            return (f"{option} {target}: the folder {folder} does not exist"
                    if not folder.exists() else f"{option} {target}: {folder} is not a folder")
        real = os.path.realpath(p)
        if real in seen:
            return f"{option} {target} is the same file as {seen[real]}"
        seen[real] = option
        if option == "--plot":
            problem = _plot_format_problem(p)
            if problem is not None:
                return f"{option} {target}: {problem}"
        problem = _writable_problem(p)
        if problem is not None:
            return f"{option} {target}: {problem}"
    return None


def _writable_problem(p: Path) -> str | None:
    existed = os.path.lexists(p)
    if existed:
        try:
            st = p.stat()
        except OSError as exc:
            return f"cannot be written: {exc.strerror or exc}"
        if not stat.S_ISREG(st.st_mode):
            return "not a regular file"
    try:
        # O_NONBLOCK: a FIFO created meanwhile must not block the check.
        fd = os.open(p, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NONBLOCK, 0o666)
    except OSError as exc:
        return f"cannot be written: {exc.strerror or exc}"
    os.close(fd)
    if not existed:
        with contextlib.suppress(OSError):
            os.unlink(p)
    return None


def _plot_format_problem(p: Path) -> str | None:
    from matplotlib.backend_bases import FigureCanvasBase

    formats = FigureCanvasBase.get_supported_filetypes()
    suffix = p.suffix.lower().lstrip(".")
    if suffix in formats:
        return None
    shown = ", ".join(f".{f}" for f in sorted(formats))
    return (f"no image format for {'this name' if not suffix else '.' + suffix}; "
            f"end the name in one of {shown}")
