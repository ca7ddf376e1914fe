"""Fieldbus benchmark: the cost of one cyclic exchange and of the status channel.

Prints ONE JSON object with flat, unit-carrying keys:

- ``sim_exchange_us_median``: one 6-axis ``SimulatedBus.exchange()`` with the
  drives enabled and the targets moving (median of blocks of 1000 calls);
- ``status_publish_us_median`` / ``status_publish_read_us_median``: a 4 KiB
  snapshot through the shared-memory seqlock channel (writer; writer + reader);
- ``status_pickle_us_median``: pickling one real ``Status`` snapshot (the
  worker does it at every publish in the motion process).

The EtherCAT (pysoem) master's figures join this file when that backend lands.
A missed target is listed in ``targets_missed``, named on stderr and makes the
exit code 1 (``--no-fail``: always 0).

    python bench/fieldbus.py [--quick] [--no-fail]
"""

from __future__ import annotations

import argparse
import os
import pickle
import statistics
import time

from _targets import finish, missed_targets

from er50hmi.fieldbus.bus import BusOutputs
from er50hmi.fieldbus.cia402 import Cia402Master, DriveState, Wish, state_of
from er50hmi.fieldbus.simcell import SimulatedBus
from er50hmi.kinematics import load_robot
from er50hmi.motion.shm import SnapshotReader, SnapshotWriter
from er50hmi.motion.status import Status

EXCHANGE_TARGET_US = 60.0


def _blocks(fn, blocks: int, per_block: int) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(per_block):
            fn()
        times.append((time.perf_counter() - t0) / per_block * 1e6)
    return statistics.median(times)


def bench_exchange(blocks: int) -> dict[str, object]:
    robot = load_robot()
    bus = SimulatedBus(robot)
    out = BusOutputs()
    inp = bus.open()
    masters = [Cia402Master() for _ in range(6)]
    for _ in range(20):  # walk the drives to operation enabled
        for i in range(6):
            out.controlword[i] = masters[i].controlword(state_of(inp.statusword[i]), Wish.ENABLED)
            out.target_position[i] = inp.position_actual[i]
        inp = bus.exchange(out, 0.001)
    assert all(state_of(s) is DriveState.OPERATION_ENABLED for s in inp.statusword)
    k = robot.counts_per_deg
    step = [round(k[i] * 0.02) for i in range(6)]

    def one() -> None:
        tp = out.target_position
        for i in range(6):
            tp[i] += step[i]
        bus.exchange(out, 0.001)

    us = _blocks(one, blocks, 1000)
    return {"sim_exchange_us_median": round(us, 2),
            "sim_exchange_target_us": EXCHANGE_TARGET_US,
            "sim_exchange_ok": us <= EXCHANGE_TARGET_US}


def bench_status_channel(blocks: int) -> dict[str, object]:
    payload = os.urandom(4096)
    status = Status()
    with SnapshotWriter(None, 8192) as writer, SnapshotReader(writer.name) as reader:
        pub = _blocks(lambda: writer.publish(payload), blocks, 1000)

        def both() -> None:
            writer.publish(payload)
            reader.read()

        both_us = _blocks(both, blocks, 1000)
    pick = _blocks(lambda: pickle.dumps(status, protocol=5), blocks, 1000)
    return {"status_publish_us_median": round(pub, 2),
            "status_publish_read_us_median": round(both_us, 2),
            "status_pickle_us_median": round(pick, 2),
            "status_pickle_bytes": len(pickle.dumps(status, protocol=5))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--no-fail", action="store_true",
                    help="exit 0 even when a target is missed (for exploring)")
    args = ap.parse_args()
    blocks = 5 if args.quick else 30
    out: dict[str, object] = {}
    out.update(bench_exchange(blocks))
    out.update(bench_status_channel(blocks))
    exchange_us = out["sim_exchange_us_median"]
    assert isinstance(exchange_us, float)
    missed = missed_targets([("sim_exchange_us_median", exchange_us, "<=", EXCHANGE_TARGET_US)])
    finish(out, missed, ["--no-fail"] if args.no_fail else [])


if __name__ == "__main__":
    main()
