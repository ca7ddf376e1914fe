"""``er50hmi run``: run a program headless on the simulated cell, record, report.

Owns the headless run: compile, start a cell (AUTOMATIC; in real time, or on
simulated time with ``fast``: the same worker code path), power on, run the
program with the executor while printing progress, let the robot settle,
then write the recording, the Markdown accuracy report and the 3D plot.
"""

from __future__ import annotations

import contextlib
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from er50hmi.motion import commands as mc
from er50hmi.motion.cell import Cell
from er50hmi.motion.status import ReplyKind
from er50hmi.program.compiler import compile_program
from er50hmi.program.diagnostics import Severity
from er50hmi.program.executor import Executor, RunState
from er50hmi.program.files import ProgramFileError, decode_program
from er50hmi.report.accuracy import Report, analyse, load_recording, plot_path, render_markdown

SETTLE_S = 0.3


@dataclass(frozen=True)
class RunResult:
    exit_code: int
    wall_s: float
    robot_s: float
    report: Report | None
    message: str


def run_program(path: str, *, fast: bool = False, record: str | None = None,
                report_md: str | None = None, plot_png: str | None = None,
                robot_file: str | None = None, period_s: float = 0.002,
                out: TextIO | None = None) -> RunResult:
    stream = out if out is not None else sys.stdout
    t_wall = time.perf_counter()

    def say(text: str) -> None:
        print(text, file=stream, flush=True)

    try:
        data = Path(path).read_bytes()
        text, _ = decode_program(data, path)
    except OSError as exc:
        say(f"er50hmi run: cannot read {path}: {exc.strerror or exc}")
        return RunResult(1, 0.0, 0.0, None, "unreadable")
    except ProgramFileError as exc:
        say(f"er50hmi run: {exc}")
        return RunResult(1, 0.0, 0.0, None, "not UTF-8")
    from er50hmi.kinematics import load_robot

    robot = load_robot(robot_file)
    result = compile_program(text, file=path, robot=robot)
    for d in result.diagnostics:
        if d.severity is Severity.ERROR or d.severity is Severity.WARNING:
            say(d.render())
    if not result.ok or result.program is None:
        say(f"er50hmi run: {path} has {len(result.errors)} error(s); nothing was moved")
        return RunResult(1, time.perf_counter() - t_wall, 0.0, None, "compile errors")
    program = result.program
    for folder_of in (record, report_md, plot_png):
        if folder_of is not None and not Path(folder_of).resolve().parent.is_dir():
            say(f"er50hmi run: folder of {folder_of} does not exist; nothing was moved")
            return RunResult(2, 0.0, 0.0, None, "bad output path")
    need_rows = bool(report_md or plot_png)
    tmp: tempfile.TemporaryDirectory[str] | None = None
    csv_path = record
    if csv_path is None and need_rows:
        tmp = tempfile.TemporaryDirectory(prefix="er50hmi-run-")
        csv_path = str(Path(tmp.name) / "trace.csv")

    say(f"running {path} on the simulated cell ({'simulated time' if fast else 'real time'}, "
        f"{len(program.steps)} statements)")
    code, message, robot_s = 0, "", 0.0
    with Cell(transport="thread", sim_time=fast, mode=mc.OperatingMode.AUTOMATIC,
              robot_file=robot_file, period_s=period_s) as cell:
        r = cell.call(mc.Power(on=True), 10.0)
        if r.kind is not ReplyKind.DONE:
            say(f"er50hmi run: power on failed: {r.reason}")
            return RunResult(1, time.perf_counter() - t_wall, 0.0, None, r.reason)
        if csv_path is not None:
            r = cell.call(mc.StartRecording(path=csv_path), 10.0)
            if r.kind is not ReplyKind.DONE:
                say(f"er50hmi run: {r.reason}")
                return RunResult(2, time.perf_counter() - t_wall, 0.0, None, r.reason)
        lines = text.splitlines()
        t0 = cell.status().t_s

        def on_step(_index: int, line: int) -> None:
            src = lines[line - 1].strip() if 0 < line <= len(lines) else ""
            say(f"  t={cell.status().t_s - t0:9.3f} s  line {line}: {src}")

        ex = Executor(cell, program, on_step=on_step)
        ex.run()
        try:
            while ex.state in (RunState.RUNNING, RunState.STEPPING):
                ex.wait(0.05)
        except KeyboardInterrupt:
            say("interrupted: stopping the robot on its path")
            with contextlib.suppress(Exception):
                ex.stop()
            ex.wait(30.0)
            code = 130
        st = ex.status()
        if st.state is RunState.ERROR:
            say(f"er50hmi run: program stopped with an error at {st.message}")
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
    if need_rows and csv_path is not None:
        rows = load_recording(csv_path)
        report = analyse(program, rows)
        if report_md:
            Path(report_md).write_text(render_markdown(report), encoding="utf-8")
            say(f"report written to {report_md}")
        if plot_png:
            plot_path(program, rows, plot_png, title=f"TCP path: {Path(path).name}")
            say(f"plot written to {plot_png}")
        for p in report.points:
            say(f"  {p.name:>6} ({p.role}): error {p.error_mm:.6f} mm")
        for pr in report.paths:
            say(f"  line {pr.line} {pr.label}: commanded deviation max {pr.cmd_max_mm:.6f} mm, "
                f"actual max {pr.act_max_mm:.6f} mm")
    if tmp is not None:
        tmp.cleanup()
    if record:
        say(f"recording written to {record}")
    wall = time.perf_counter() - t_wall
    say(f"done: {robot_s:.3f} s of robot time in {wall:.1f} s wall time"
        + ("" if code == 0 else f" (exit {code})"))
    return RunResult(code, wall, robot_s, report, message)
