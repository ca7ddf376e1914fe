"""A small pysoem master for the network tests: bring-up, cycles, CiA 402 words."""

from __future__ import annotations

import struct
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import pysoem

from er50hmi.vcell import identity as ids

N_SLAVES = 7
EXPECTED_WKC = 3 * N_SLAVES   # each slave: outputs written (2) + inputs read (1)
RECEIVE_TIMEOUT_US = 20_000   # a loaded VM delays single frames by several ms
# The sync-manager watchdog the tests give the slaves: a loaded VM can pause the test
# process for more than the default 100 ms, which would drop the slaves out of OP.
TEST_WATCHDOG_MS = 3000.0


@contextmanager
def generous_timeouts() -> Iterator[None]:
    t = pysoem.settings.timeouts
    saved = (t.ret, t.safe, t.eeprom)
    t.ret, t.safe, t.eeprom = 20_000, 100_000, 100_000
    try:
        yield
    finally:
        t.ret, t.safe, t.eeprom = saved


@contextmanager
def opened(ifname: str) -> Iterator[pysoem.CdefMaster]:
    m = pysoem.Master()
    m.open(ifname)
    try:
        yield m
    finally:
        m.close()


def cycle(m: pysoem.CdefMaster, n: int = 1, period_s: float = 0.001) -> int:
    """``n`` process-data exchanges; the working counter of the last one."""
    wkc = 0
    for _ in range(n):
        m.send_processdata()
        wkc = m.receive_processdata(RECEIVE_TIMEOUT_US)
        time.sleep(period_s)
    return wkc


def set_watchdog(slave: pysoem.CdefSlave, ms: float) -> None:
    """The process-data watchdog of ``slave``; retried, because pysoem gives this register
    write a fixed 4 ms, which a loaded VM sometimes exceeds."""
    for attempt in range(5):
        try:
            slave.set_watchdog("processdata", ms)
            return
        except pysoem.WkcError:
            if attempt == 4:
                raise


def wkc_seen(m: pysoem.CdefMaster, wkc: int = EXPECTED_WKC, tries: int = 20) -> bool:
    """True once an exchange returns ``wkc`` (a loaded VM delays a single frame now and
    then past the receive timeout: that exchange reads -1)."""
    return any(cycle(m) == wkc for _ in range(tries))


def to_op(m: pysoem.CdefMaster, watchdog_ms: float = TEST_WATCHDOG_MS) -> None:
    """From PRE-OP (after config_init) to OP: watchdog, map, SAFE-OP, process data, OP."""
    for s in m.slaves:
        set_watchdog(s, watchdog_ms)
    m.config_map()
    assert m.state_check(pysoem.SAFEOP_STATE, 2_000_000) == pysoem.SAFEOP_STATE
    safeop_to_op(m)


def safeop_to_op(m: pysoem.CdefMaster) -> None:
    cycle(m, 3)
    m.state = pysoem.OP_STATE
    m.write_state()
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        cycle(m, 2)
        if m.state_check(pysoem.OP_STATE, 20_000) == pysoem.OP_STATE:
            return
    raise AssertionError(f"OP not reached: {[hex(s.state) for s in m.slaves]}")


def bring_up(m: pysoem.CdefMaster) -> None:
    assert m.config_init() == N_SLAVES
    to_op(m)


def tx(slave: pysoem.CdefSlave) -> tuple[int, int, int, int, int]:
    """(statusword, position actual, mode display, error code, following error)."""
    return struct.unpack(ids.TXPDO_STRUCT, bytes(slave.input))


def set_rx(slave: pysoem.CdefSlave, controlword: int, target: int, mode: int = 8) -> None:
    slave.output = struct.pack("<Hib", controlword, target, mode)


def run_until(m: pysoem.CdefMaster, cond: Callable[[], bool], timeout_s: float = 3.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        cycle(m)
        if cond():
            return True
    return False


def enable(m: pysoem.CdefMaster, slave: pysoem.CdefSlave) -> int:
    """Walk the drive to OPERATION_ENABLED (0x06, 0x07, 0x0F, target = actual); its position."""
    from er50hmi.fieldbus.cia402 import DriveState, state_of
    for cw, want in ((0x06, DriveState.READY_TO_SWITCH_ON), (0x07, DriveState.SWITCHED_ON),
                     (0x0F, DriveState.OPERATION_ENABLED)):
        pos = tx(slave)[1]
        set_rx(slave, cw, pos)
        assert run_until(m, lambda w=want: state_of(tx(slave)[0]) is w), \
            f"controlword 0x{cw:02X} did not reach {want}: statusword 0x{tx(slave)[0]:04X}"
    return tx(slave)[1]
