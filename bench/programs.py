"""Benchmarks of the program package; prints ONE JSON object with flat,
unit-carrying keys.

Each benchmark is a function returning a dict; ``main`` merges them, so more
benchmarks (e.g. the paper experiment's wall time) slot in beside this one.

    .venv/bin/python bench/programs.py
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable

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


PAPER_FAST_TARGET_S = 20.0


def bench_paper_experiment_fast() -> dict[str, object]:
    """Wall time of ``er50hmi run programs/paper_experiment.txt --fast`` (with the report)."""
    import io
    import tempfile
    from pathlib import Path

    from er50hmi.paths import example_programs_dir
    from er50hmi.report.run import run_program

    with tempfile.TemporaryDirectory() as tmp:
        res = run_program(str(example_programs_dir() / "paper_experiment.txt"), fast=True,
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
                                                     bench_paper_experiment_fast]


def main() -> None:
    out: dict[str, object] = {}
    for bench in BENCHMARKS:
        out.update(bench())
    print(json.dumps(out))


if __name__ == "__main__":
    main()
