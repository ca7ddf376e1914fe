"""Kinematics benchmark: FK, single IK, all-solutions IK, batch IK, Jacobian.

Run from the repository root::

    python bench/kinematics.py            # full run (about half a minute)
    python bench/kinematics.py --quick    # smoke run (a few seconds)

Prints ONE JSON object with flat keys whose names carry the unit
(``*_us_median`` microseconds per call, ``*_poses_per_s``), the targets as
``*_target``, whether each is met as ``*_ok`` and the missed ones as
``targets_missed``; each missed target is named on stderr and the exit code is
1 (``--no-fail``: always 0). Timing: time.perf_counter around blocks of calls
on seeded random in-range joint vectors, after a warm-up; the per-call time of
each block, median over blocks.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

try:
    from er50hmi.kinematics import load_robot
except ImportError:  # not installed: run from the checkout
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from er50hmi.kinematics import load_robot

import numpy as np
from _targets import finish, missed_targets

TARGETS = {
    "fk_us": 15.0,                    # <= µs per call, median
    "ik_single_us": 50.0,             # <= µs per call, median
    "ik_batch_poses_per_s": 300_000,  # >= poses per second
}


def _per_call_us(fn: Callable[..., object], args: Sequence[tuple], blocks: int,
                 warmup_blocks: int = 3) -> list[float]:
    """Per-call time (µs) of each block; one block = one call per entry of ``args``."""
    for _ in range(warmup_blocks):
        for a in args:
            fn(*a)
    out = []
    clock = time.perf_counter
    for _ in range(blocks):
        t0 = clock()
        for a in args:
            fn(*a)
        out.append((clock() - t0) * 1e6 / len(args))
    return out


def _stats(name: str, samples: list[float]) -> dict[str, float]:
    samples = sorted(samples)
    return {
        f"{name}_us_median": round(statistics.median(samples), 3),
        f"{name}_us_p90": round(samples[min(len(samples) - 1, int(0.9 * len(samples)))], 3),
        f"{name}_us_min": round(samples[0], 3),
    }


def run(quick: bool) -> dict[str, object]:
    robot = load_robot()
    rng = np.random.default_rng(12345)
    n_vectors = 200
    blocks = 15 if quick else 100
    q = rng.uniform(robot.min_deg, robot.max_deg, size=(n_vectors, 6))
    q_list = [tuple(float(v) for v in row) for row in q]
    poses = [robot.forward(row) for row in q_list]
    # The seed of the least-change pick: the previous cycle's vector, a little off.
    near = [tuple(float(v) for v in row)
            for row in q + rng.uniform(-0.5, 0.5, size=q.shape)]

    out: dict[str, object] = {}
    out.update(_stats("fk", _per_call_us(robot.forward, [(x,) for x in q_list], blocks)))
    out.update(_stats("fk_rows", _per_call_us(robot.forward_rows, [(x,) for x in q_list],
                                              blocks)))
    out.update(_stats("ik_single", _per_call_us(
        lambda t, p: robot.inverse(t, near=p), list(zip(poses, near, strict=True)), blocks)))
    out.update(_stats("ik_all", _per_call_us(robot.inverse_all, [(t,) for t in poses],
                                             blocks)))
    out.update(_stats("jacobian", _per_call_us(robot.jacobian, [(x,) for x in q_list],
                                               blocks)))

    n_batch = 20_000 if quick else 100_000
    qb = rng.uniform(robot.min_deg, robot.max_deg, size=(n_batch, 6))
    tb = np.stack([robot.forward(row) for row in qb])
    robot.inverse_batch(tb[:1000])   # warm-up
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        _, valid = robot.inverse_batch(tb)
        best = min(best, time.perf_counter() - t0)
    out["ik_batch_poses"] = n_batch
    out["ik_batch_s_best"] = round(best, 6)
    out["ik_batch_poses_per_s"] = round(n_batch / best)
    out["ik_batch_valid_branches_per_pose"] = round(float(valid.sum()) / n_batch, 3)

    out["fk_us_target"] = TARGETS["fk_us"]
    out["ik_single_us_target"] = TARGETS["ik_single_us"]
    out["ik_batch_poses_per_s_target"] = TARGETS["ik_batch_poses_per_s"]
    out["fk_ok"] = out["fk_us_median"] <= TARGETS["fk_us"]
    out["ik_single_ok"] = out["ik_single_us_median"] <= TARGETS["ik_single_us"]
    out["ik_batch_ok"] = out["ik_batch_poses_per_s"] >= TARGETS["ik_batch_poses_per_s"]
    out["all_ok"] = bool(out["fk_ok"] and out["ik_single_ok"] and out["ik_batch_ok"])
    out["quick"] = quick
    out["blocks"] = blocks
    out["calls_per_block"] = n_vectors
    out["python"] = platform.python_version()
    out["numpy"] = np.__version__
    return out


def missed(out: dict[str, Any]) -> list[str]:
    """The targets this run missed, named by key (see _targets.missed_targets)."""
    return missed_targets([
        ("fk_us_median", out["fk_us_median"], "<=", TARGETS["fk_us"]),
        ("ik_single_us_median", out["ik_single_us_median"], "<=", TARGETS["ik_single_us"]),
        ("ik_batch_poses_per_s", out["ik_batch_poses_per_s"], ">=",
         TARGETS["ik_batch_poses_per_s"]),
    ])


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="few repetitions (smoke run)")
    parser.add_argument("--no-fail", action="store_true",
                        help="exit 0 even when a target is missed (for exploring)")
    args = parser.parse_args(argv)
    result = run(args.quick)
    finish(result, missed(result), ["--no-fail"] if args.no_fail else [])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
