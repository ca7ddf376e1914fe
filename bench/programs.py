"""Benchmarks of the program package; prints ONE JSON object with flat,
unit-carrying keys, and exits 1 when a target is missed (bench/_targets.py).

Each benchmark is a function returning a dict; ``main`` merges them, so more
benchmarks slot in beside these. Besides the 10,000-statement compile and the
paper experiment: the compiler bounded on bad input (issue #7 §2) -- 10,000
statements each carrying a syntax or name error, compiled and printed; a file
of 20,000 ``;``; 1 MB lines (a tuple, garbage characters, a name).

    .venv/bin/python bench/programs.py [--no-fail]
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _targets import finish, missed_targets

from er50hmi.kinematics import load_robot
from er50hmi.program import compile_program

COMPILE_10K_TARGET_S = 2.0

# A handful of reachable taught points (the pick-and-place cell of
# programs/pick_and_place.txt): two stations, each with an approach point.
_POINTS = """\
Point Pick = (825.1916, -577.8053, 992.966, -160, 120, 145) joints (-35, 0, -30, 0, -60, 20) tool "flange";
Point AbovePick = (825.1916, -577.8053, 1242.966, -160, 120, 145) joints (-35, 3.997271, -19.48904, 0, -45.49177, 20) tool "flange";
Point Place = (825.1916, 577.8053, 992.966, 160, 120, -145) joints (35, 0, -30, 0, -60, -20) tool "flange";
Point AbovePlace = (825.1916, 577.8053, 1242.966, 160, 120, -145) joints (35, 3.997271, -19.48904, 0, -45.49177, -20) tool "flange";
"""  # noqa: E501

_CYCLE = [
    "MoveJ AbovePick, 40;",
    "MoveL Pick, 50;",
    "Wait 0.2;",
    "MoveL AbovePick;",
    "MoveJ (825.1916, 577.8053, 1242.966, 160, 120, -145, 40);",
    "MoveL [AbovePlace, Place], 80;",
    "Wait 0.2;",
    "MoveL AbovePlace, 120;",
    "MoveJ joints (0, 0, -20, 0, -60, 0), 30;",
    "MoveL (883.0536, 0, 1221.9417, 180, 120, 180);",
]


def program_10k(statements: int = 10_000) -> str:
    """A program of ``statements`` statements mixing MoveJ, MoveL and Wait."""
    lines = [_POINTS, "Speed 100;"]
    body = statements - 1 - _POINTS.count("Point ")
    lines += [_CYCLE[i % len(_CYCLE)] for i in range(body)]
    return "\n".join(lines) + "\n"


def bench_compile_10k() -> dict[str, object]:
    robot = load_robot()
    source = program_10k()
    compile_program("MoveJ joints (0, 0, 0, 0, 0, 0), 10;", robot=robot)  # parser warm-up
    t0 = time.perf_counter()
    result = compile_program(source, file="bench_10k.txt", robot=robot)
    elapsed = time.perf_counter() - t0
    return {
        "compile_10k_statements_s": round(elapsed, 4),
        "compile_10k_target_s": COMPILE_10K_TARGET_S,
        "compile_10k_ok": bool(result.ok and elapsed <= COMPILE_10K_TARGET_S),
        "compile_10k_steps": len(result.program) if result.program else 0,
        "compile_10k_errors": len(result.errors),
    }


COMPILE_ERRORS_TARGET_S = 2.0
HUGE_INPUT_TARGET_S = 2.0
_ERROR_FORMS = ("Point Q{i} = (1, 2, 3);",   # wrong argument count (and a broken point)
                "MoveJ P{i}, 10;",            # undefined point (did-you-mean over 2,000)
                "L{i}: Jump M{i};",           # undefined label (did-you-mean over 2,000)
                "Mvoej{i} 1;",                # unknown instruction
                "Wait 1, 2;")                 # wrong argument count


def program_10k_errors(statements: int = 10_000) -> str:
    """``statements`` statements, each with one syntax or name error."""
    return "".join(_ERROR_FORMS[i % 5].format(i=i) + "\n" for i in range(statements))


def _compile_and_print_s(source: str, file: str) -> tuple[float, int]:
    robot = load_robot()
    compile_program("Wait 1;", robot=robot)  # parser warm-up
    t0 = time.perf_counter()
    result = compile_program(source, file=file, robot=robot)
    text = result.render()
    return time.perf_counter() - t0, len(text)


def bench_compile_10k_errors() -> dict[str, object]:
    elapsed, chars = _compile_and_print_s(program_10k_errors(), "bench_errors.txt")
    return {
        "compile_10k_errors_s": round(elapsed, 4),
        "compile_10k_errors_target_s": COMPILE_ERRORS_TARGET_S,
        "compile_10k_errors_printed_chars": chars,
    }


HUGE_INPUTS: dict[str, Callable[[], str]] = {
    "semicolons_20k": lambda: ";" * 20_000,
    "line_1mb_tuple": lambda: "MoveJ (" + "1, " * 333_333 + "1);",
    "line_1mb_garbage": lambda: "@#$%" * 250_000,
    "line_1mb_name": lambda: "P" * 1_000_000 + ";",
}


def bench_huge_inputs() -> dict[str, object]:
    out: dict[str, object] = {"huge_input_target_s": HUGE_INPUT_TARGET_S}
    for key, make in HUGE_INPUTS.items():
        elapsed, chars = _compile_and_print_s(make(), f"bench_{key}.txt")
        out[f"compile_{key}_s"] = round(elapsed, 4)
        out[f"compile_{key}_printed_chars"] = chars
    return out


PAPER_FAST_TARGET_S = 20.0


def bench_paper_experiment_fast() -> dict[str, object]:
    """Wall time of ``er50hmi run programs/paper_experiment.txt --fast`` (with the report)."""
    import io
    import tempfile
    from pathlib import Path

    from er50hmi.app import CellChoice, plan_cell
    from er50hmi.paths import example_programs_dir
    from er50hmi.report.run import run_program

    with tempfile.TemporaryDirectory() as tmp:
        plan = plan_cell(CellChoice(cell_dir=tmp))  # an empty cell folder: the robot file's tool
        res = run_program(str(example_programs_dir() / "paper_experiment.txt"), plan, fast=True,
                          report_md=str(Path(tmp) / "report.md"), out=io.StringIO())
    worst = max((p.error_mm for p in res.report.points), default=float("nan")) \
        if res.report else float("nan")
    return {
        "paper_experiment_fast_wall_s": round(res.wall_s, 3),
        "paper_experiment_robot_time_s": round(res.robot_s, 3),
        "paper_experiment_fast_target_s": PAPER_FAST_TARGET_S,
        "paper_experiment_fast_ok": bool(res.exit_code == 0
                                         and res.wall_s <= PAPER_FAST_TARGET_S),
        "paper_experiment_worst_point_error_mm": worst,
    }


BENCHMARKS: list[Callable[[], dict[str, object]]] = [bench_compile_10k,
                                                     bench_compile_10k_errors,
                                                     bench_huge_inputs,
                                                     bench_paper_experiment_fast]


def targets(out: dict[str, object]) -> list[str]:
    """The missed targets of a merged result, as text."""
    checks: list[tuple[str, float, str, float]] = [
        ("compile_10k_statements_s", float(out["compile_10k_statements_s"]),  # type: ignore[arg-type]
         "<=", COMPILE_10K_TARGET_S),
        ("compile_10k_errors_s", float(out["compile_10k_errors_s"]),  # type: ignore[arg-type]
         "<=", COMPILE_ERRORS_TARGET_S),
        *((f"compile_{k}_s", float(out[f"compile_{k}_s"]), "<=",  # type: ignore[arg-type]
           HUGE_INPUT_TARGET_S) for k in HUGE_INPUTS),
    ]
    if "paper_experiment_fast_wall_s" in out:     # not measured with --quick
        checks.append(("paper_experiment_fast_wall_s",
                       float(out["paper_experiment_fast_wall_s"]),  # type: ignore[arg-type]
                       "<=", PAPER_FAST_TARGET_S))
    missed = missed_targets(checks)
    if out.get("compile_10k_errors"):
        missed.append(f"compile_10k_errors = {out['compile_10k_errors']} (the 10,000-statement "
                      f"program must compile clean)")
    return missed


def main() -> None:
    ap = argparse.ArgumentParser(description="Benchmarks of the program package.")
    ap.add_argument("--no-fail", action="store_true", help="exit 0 even when targets are missed")
    ap.add_argument("--quick", action="store_true",
                    help="the compiler figures only (not the 20 s reference experiment)")
    args = ap.parse_args()
    out: dict[str, object] = {}
    for bench in BENCHMARKS:
        if args.quick and bench is bench_paper_experiment_fast:
            continue
        out.update(bench())
    finish(out, targets(out))


if __name__ == "__main__":
    main()
