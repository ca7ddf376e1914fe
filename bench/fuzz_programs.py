"""Fuzzing the program compiler: mutated example programs through ``check``'s own path.

Every mutant is made from one of the example programs (``programs/``) or the
language test cases (``tests/program/cases/``) by one to four mutations:
byte flips, token duplication and deletion, huge and non-finite numbers,
random unicode, line-ending changes, truncation, line swaps and inserted
keywords. Mutant ``i`` of seed ``S`` depends on nothing else, so any failure
is reproduced with ``--seed S --only i``. Each mutant's bytes go through
:func:`er50hmi.program.check.check_source` (UTF-8 decoding, then the compiler)
and must give 0 internal compiler errors, compile in under 2 s, and put every
diagnostic on a real line and column of the file.

    .venv/bin/python bench/fuzz_programs.py --count 100000 --seed 1

prints one JSON object (counts, internal_errors, bad_positions, max_compile_s,
p99_compile_s, ...) and exits 1 (bench/_targets.py ``finish``) when a target
is missed; the failing mutants are named on stderr. The test suite runs a
few thousand of them (tests/program/test_prog_fuzz.py).
"""

from __future__ import annotations

import argparse
import random
import re
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _targets import finish, missed_targets  # noqa: E402

from er50hmi.kinematics import Robot, load_robot  # noqa: E402
from er50hmi.program.check import check_source  # noqa: E402
from er50hmi.program.files import BOM  # noqa: E402
from er50hmi.program.lexer import split_lines  # noqa: E402

MAX_COMPILE_S = 2.0
SLOWEST_SHOWN = 5
MUTATIONS = ("byte_flip", "duplicate_token", "delete_token", "huge_number", "unicode",
             "line_endings", "truncate", "swap_lines", "insert_keyword")
HUGE_NUMBERS = ("1e999", "-1e999", "1e308", "-1e308", "1e300", "1e16", "-1e16", "1e-320",
                "123456789012345678901234567890", "99999999", "-0", "0", "1e400 ms",
                "1e999 %", "1e999 mm/s", "4294967297", "0.0000000001")
INSERTS = ("MoveJ", "MoveL", "MoveC", "Wait", "Jump", "Speed", "Tool", "Point", "joints",
           "tool", ";", ",", "(", ")", "[", "]", ":", "=", '"', "//", "#", "loop:", "P1",
           "\ufeff", "；", "1e999", "Jump loop, 1e999;", "Wait 1e999;")
_PIECES = re.compile(r"\s+|[A-Za-z_]\w*|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|.", re.S)
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def sources() -> list[tuple[str, bytes]]:
    """(name, bytes) of every program the mutants start from, in a fixed order."""
    files = sorted((ROOT / "programs").glob("*.txt"))
    files += sorted((ROOT / "tests" / "program" / "cases").rglob("*.txt"))
    return [(str(p.relative_to(ROOT)), p.read_bytes()) for p in files]


def _random_char(rng: random.Random) -> str:
    pick = rng.random()
    if pick < 0.2:
        return chr(rng.randrange(0, 0x20))                     # controls, \r, \n, \t
    if pick < 0.3:
        return rng.choice("\u2028\u2029\x85\u200b\u202e\u00a0\u3000\ufeff\ufffd")
    if pick < 0.5:
        return chr(rng.randrange(0x4E00, 0x9FFF))              # CJK
    if pick < 0.6:
        return chr(rng.randrange(0x0300, 0x036F))              # combining marks
    if pick < 0.7:
        return chr(rng.randrange(0x1F300, 0x1FAFF))            # emoji
    if pick < 0.75:
        return chr(rng.randrange(0xD800, 0xE000))              # lone surrogates
    return chr(rng.randrange(0x20, 0x3000))


def mutate(data: bytes, rng: random.Random) -> tuple[bytes, list[str]]:
    """One mutant of ``data`` and the names of the mutations applied."""
    applied: list[str] = []
    for _ in range(rng.randint(1, 4)):
        op = rng.choice(MUTATIONS)
        applied.append(op)
        if op == "byte_flip":
            if data:
                buf = bytearray(data)
                for _ in range(rng.randint(1, 3)):
                    i = rng.randrange(len(buf))
                    buf[i] ^= 1 << rng.randrange(8)
                data = bytes(buf)
            continue
        text = data.decode("utf-8", errors="surrogateescape")
        if op in ("duplicate_token", "delete_token"):
            pieces = _PIECES.findall(text)
            if pieces:
                i = rng.randrange(len(pieces))
                if op == "delete_token":
                    del pieces[i:i + rng.randint(1, 3)]
                else:
                    times = rng.choice((1, 2, 3, 10, 100, 1000))
                    pieces[i:i + 1] = [pieces[i]] * (times + 1)
                text = "".join(pieces)
        elif op == "huge_number":
            spots = list(_NUMBER.finditer(text))
            if spots:
                m = rng.choice(spots)
                text = text[:m.start()] + rng.choice(HUGE_NUMBERS) + text[m.end():]
        elif op == "unicode":
            for _ in range(rng.randint(1, 5)):
                i = rng.randrange(len(text) + 1)
                text = text[:i] + _random_char(rng) + text[i:]
        elif op == "line_endings":
            lines = re.split(r"\r\n|\r|\n", text)
            how = rng.choice(("\r", "\r\n", "\n", "mixed"))
            if how == "mixed":
                text = "".join(line + rng.choice(("\r", "\r\n", "\n")) for line in lines)
            else:
                text = how.join(lines)
        elif op == "truncate":
            text = text[:rng.randrange(len(text) + 1)]
        elif op == "swap_lines":
            lines = text.split("\n")
            a, b = rng.randrange(len(lines)), rng.randrange(len(lines))
            lines[a], lines[b] = lines[b], lines[a]
            text = "\n".join(lines)
        else:  # insert_keyword
            i = rng.randrange(len(text) + 1)
            text = text[:i] + rng.choice(INSERTS) + rng.choice((" ", "", "\n")) + text[i:]
        data = _encode(text)
    return data, applied


def _encode(text: str) -> bytes:
    # Bytes that were not UTF-8 go back as they were; an inserted lone surrogate
    # becomes its (invalid) three-byte form, which check must report, not raise on.
    try:
        return text.encode("utf-8", errors="surrogateescape")
    except UnicodeEncodeError:
        return text.encode("utf-8", errors="surrogatepass")


def mutant(seed: int, index: int, base: list[tuple[str, bytes]]) -> tuple[str, bytes, list[str]]:
    """Mutant ``index`` of ``seed``: (source name, bytes, mutations)."""
    rng = random.Random(f"{seed}:{index}")
    name, data = base[rng.randrange(len(base))]
    data, applied = mutate(data, rng)
    return name, data, applied


def position_problems(data: bytes, diags: tuple) -> list[str]:  # type: ignore[type-arg]
    """Diagnostics whose line or column is not in the file (as an editor shows it)."""
    text = data.decode("utf-8", errors="replace")
    if data.startswith(BOM):
        text = text[1:]
    lines = split_lines(text)
    bad = []
    for d in diags:
        if not (1 <= d.line <= len(lines) and 1 <= d.col <= len(lines[d.line - 1]) + 1):
            bad.append(f"{d.line}:{d.col} outside the file ({len(lines)} lines): {d.message}")
    return bad


@dataclass
class FuzzStats:
    count: int = 0
    internal_errors: int = 0
    bad_positions: int = 0
    slow: int = 0
    times: list[float] = field(default_factory=list)
    mutations: Counter = field(default_factory=Counter)  # type: ignore[type-arg]
    failures: list[str] = field(default_factory=list)
    slowest: list[tuple[float, str]] = field(default_factory=list)  # (s, how to reproduce)

    def timed(self, dt: float, where: str) -> None:
        self.times.append(dt)
        self.slowest.append((dt, where))
        if len(self.slowest) > 50:
            self.slowest = sorted(self.slowest, reverse=True)[:SLOWEST_SHOWN]

    def summary(self) -> dict[str, object]:
        ts = sorted(self.times)
        p99 = ts[min(len(ts) - 1, int(0.99 * len(ts)))] if ts else 0.0
        return {
            "count": self.count,
            "internal_errors": self.internal_errors,
            "bad_positions": self.bad_positions,
            "programs_over_2s": self.slow,
            "max_compile_s": round(ts[-1], 4) if ts else 0.0,
            "p99_compile_s": round(p99, 4),
            "mean_compile_s": round(sum(ts) / len(ts), 5) if ts else 0.0,
            "slowest": [f"{dt:.3f} s {where}"
                        for dt, where in sorted(self.slowest, reverse=True)[:SLOWEST_SHOWN]],
            "mutations": dict(sorted(self.mutations.items())),
        }


def run(count: int, seed: int, robot: Robot, only: int | None = None,
        start: int = 0) -> FuzzStats:
    base = sources()
    stats = FuzzStats()
    indices = [only] if only is not None else range(start, start + count)
    for i in indices:
        name, data, applied = mutant(seed, i, base)
        t0 = time.perf_counter()
        diags = check_source(data, f"mutant{i}.txt", robot)
        dt = time.perf_counter() - t0
        stats.count += 1
        stats.mutations.update(applied)
        where = f"--seed {seed} --only {i} (from {name}, {'+'.join(applied)})"
        stats.timed(dt, where)
        internal = [d for d in diags if "internal compiler error" in d.message]
        if internal:
            stats.internal_errors += 1
            stats.failures.append(f"internal error {where}: {internal[0].header()}")
        bad = position_problems(data, diags)
        if bad:
            stats.bad_positions += 1
            stats.failures.append(f"bad position {where}: {bad[0]}")
        if dt > MAX_COMPILE_S:
            stats.slow += 1
            stats.failures.append(f"slow ({dt:.2f} s) {where}")
    return stats


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=100_000, help="mutants to compile")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--start", type=int, default=0, help="first mutant index")
    ap.add_argument("--only", type=int, default=None, help="compile only this mutant index")
    ap.add_argument("--no-fail", action="store_true", help="exit 0 even when targets are missed")
    args = ap.parse_args()
    robot = load_robot()
    check_source(b"Wait 1;", "warm-up.txt", robot)  # the parser is built once
    t0 = time.perf_counter()
    stats = run(args.count, args.seed, robot, args.only, args.start)
    wall = time.perf_counter() - t0
    for line in stats.failures[:20]:
        print(line, file=sys.stderr)
    result = {"seed": args.seed, "start": args.start, **stats.summary(),
              "wall_s": round(wall, 1), "max_compile_target_s": MAX_COMPILE_S}
    missed = missed_targets([("internal_errors", stats.internal_errors, "<=", 0),
                             ("bad_positions", stats.bad_positions, "<=", 0),
                             ("max_compile_s", result["max_compile_s"], "<=",  # type: ignore[list-item]
                              MAX_COMPILE_S)])
    finish(result, missed)


if __name__ == "__main__":
    main()
