"""Fuzzing in the suite: a seeded few thousand mutants of the example programs and
the language cases (byte flips, token duplication and deletion, huge and
non-finite numbers, random unicode, line-ending changes, truncation) through
``check``'s own path. The full 100,000 run through ``bench/fuzz_programs.py``
(docs/language.md, "Limits")."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

from er50hmi.kinematics import Robot

FUZZ = Path(__file__).resolve().parents[2] / "bench" / "fuzz_programs.py"
COUNT = 2_000
SEED = 7


def _load():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("fuzz_programs", FUZZ)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("fuzz_programs", mod)  # its dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def test_mutated_programs_never_break_the_compiler(robot: Robot) -> None:
    fuzz = _load()
    stats = fuzz.run(COUNT, SEED, robot)
    summary = stats.summary()
    assert stats.count == COUNT
    # Every kind of mutation was tried many times.
    assert set(summary["mutations"]) == set(fuzz.MUTATIONS)
    assert min(summary["mutations"].values()) > COUNT // 20
    assert stats.failures == [], "\n".join(stats.failures[:10])
    assert summary["internal_errors"] == 0 and summary["bad_positions"] == 0
    assert summary["max_compile_s"] < fuzz.MAX_COMPILE_S


def test_a_mutant_is_reproducible_from_seed_and_index() -> None:
    fuzz = _load()
    base = fuzz.sources()
    assert fuzz.mutant(3, 41, base) == fuzz.mutant(3, 41, base)
    assert fuzz.mutant(3, 41, base) != fuzz.mutant(3, 42, base)


def test_the_fuzz_command_prints_one_json_object_and_exits_0() -> None:
    out = subprocess.run([sys.executable, str(FUZZ), "--count", "30", "--seed", "2"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["count"] == 30 and data["internal_errors"] == 0
    assert data["targets_missed"] == []
    assert {"max_compile_s", "p99_compile_s", "bad_positions"} <= set(data)
