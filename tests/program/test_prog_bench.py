"""The compile-speed requirement: 10,000 statements with reach and path checks in <= 2 s."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "bench" / "programs.py"


def _load():
    spec = importlib.util.spec_from_file_location("bench_programs", BENCH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_generated_program_is_clean_and_mixed() -> None:
    from er50hmi.program import MoveJ, MoveL, Wait, compile_program

    bench = _load()
    src = bench.program_10k()
    assert src.count(";") == 10_000
    result = compile_program(src)
    assert result.ok and not result.warnings, result.render()[:2000]
    kinds = {type(s) for s in result.program}  # type: ignore[union-attr]
    assert {MoveJ, MoveL, Wait} <= kinds


def test_compile_10k_within_target() -> None:
    bench = _load()
    # Best of two: the figure is about the compiler, not a busy neighbour.
    runs = [bench.bench_compile_10k() for _ in range(2)]
    best = min(r["compile_10k_statements_s"] for r in runs)
    assert best <= bench.COMPILE_10K_TARGET_S, runs


def test_bench_prints_one_json_object() -> None:
    # --no-fail: the verdict on a busy CI machine is not this test's business.
    # --quick: the reference experiment's run is tested through the README's commands.
    out = subprocess.run([sys.executable, str(BENCH), "--no-fail", "--quick"],
                         capture_output=True, text=True, check=True, timeout=180).stdout
    data = json.loads(out)
    assert data["compile_10k_target_s"] == 2.0
    assert data["compile_10k_errors_target_s"] == 2.0
    assert isinstance(data["compile_10k_ok"], bool)
    assert isinstance(data["targets_missed"], list)
    for key in ("compile_10k_errors_s", "compile_semicolons_20k_s", "compile_line_1mb_tuple_s",
                "compile_line_1mb_garbage_s", "compile_line_1mb_name_s"):
        assert isinstance(data[key], float), key
    assert out.strip().count("\n") == 0
    assert "paper_experiment_fast_wall_s" not in data


def test_a_missed_target_is_named_and_exits_1() -> None:
    bench = _load()
    result = {"compile_10k_statements_s": 9.0, "compile_10k_ok": True,
              "compile_10k_errors_s": 0.5, "paper_experiment_fast_wall_s": 1.0,
              **{f"compile_{k}_s": 0.1 for k in bench.HUGE_INPUTS}}
    assert bench.targets(result) == ["compile_10k_statements_s = 9 (target <= 2)"]


def test_the_error_program_has_one_error_per_statement() -> None:
    from er50hmi.program import compile_program

    bench = _load()
    src = bench.program_10k_errors(500)
    result = compile_program(src)
    assert src.count(";") == 500
    # 100 of each of the five kinds: just at the cap, so every one is listed.
    assert len(result.errors) == 500, result.render()[:3000]
    assert not any(d.message.startswith("... and") for d in result.diagnostics)
