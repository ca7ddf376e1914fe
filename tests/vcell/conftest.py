"""Fixtures for the virtual cell: an in-process cell for frame-level tests, and
a veth pair with the cell in its own process for tests through real pysoem.

Network tests need root (raw sockets, creating interfaces). Without it they
skip saying so; with CI=true a skip is a failure, because CI runs as root.
"""

from __future__ import annotations

import ctypes
import os
import secrets
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from er50hmi.vcell import frames as f
from er50hmi.vcell.server import VCellClient, VirtualCell

READY_TIMEOUT_S = 20.0


@pytest.fixture
def cell() -> VirtualCell:
    """6 drives + DIO, in this process, frames handed over directly."""
    return VirtualCell(6)


def xfer(cell: VirtualCell, *specs: f.DatagramSpec) -> list[f.Datagram]:
    """Send one frame with ``specs`` through ``cell``; the datagrams that came back."""
    reply = cell.handle(f.build_frame(list(specs)))
    assert reply is not None, "the frame was lost"
    return f.parse_frame(reply)


def _no_network_reason() -> str | None:
    if not sys.platform.startswith("linux"):
        return "the virtual cell needs Linux (AF_PACKET raw sockets)"
    if os.geteuid() != 0:
        return ("network tests of the virtual cell need root (raw sockets, creating a veth "
                "pair): run them as root")
    if shutil.which("ip") is None:
        return "network tests of the virtual cell need the 'ip' command (iproute2)"
    return None


def require_network() -> None:
    reason = _no_network_reason()
    if reason is None:
        return
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI=true, so this may not be skipped: {reason}")
    pytest.skip(reason)


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, timeout=10)


def _wait_carrier(*names: str, timeout_s: float = 5.0) -> None:
    """Until both ends report a carrier: frames sent before that are dropped."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            if all(Path(f"/sys/class/net/{n}/carrier").read_text().strip() == "1"
                   for n in names):
                return
        except OSError:
            pass
        time.sleep(0.01)
    pytest.fail(f"the veth pair {names} shows no carrier after {timeout_s:g} s")


@pytest.fixture
def veth() -> Iterator[tuple[str, str]]:
    """A fresh veth pair (master end, cell end), both up; always deleted afterwards."""
    require_network()
    suffix = secrets.token_hex(3)
    master_end, cell_end = f"er50v{suffix}m", f"er50v{suffix}c"
    _ip("link", "add", master_end, "type", "veth", "peer", "name", cell_end)
    try:
        # No IPv6 chatter on the test link: only EtherCAT frames cross it.
        for name in (master_end, cell_end):
            subprocess.run(["sysctl", "-q", "-w", f"net.ipv6.conf.{name}.disable_ipv6=1"],
                           capture_output=True, timeout=10)
            _ip("link", "set", name, "up")
        _wait_carrier(master_end, cell_end)
        yield master_end, cell_end
    finally:
        subprocess.run(["ip", "link", "del", master_end], capture_output=True, timeout=10)


@dataclass
class RunningCell:
    ifname: str                 # the master's end of the veth pair
    control_path: str
    proc: subprocess.Popen[str]
    client: VCellClient


def _die_with_parent() -> None:
    # If the test process is killed outright, the cell must not outlive it.
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(1, signal.SIGTERM)   # PR_SET_PDEATHSIG


def start_cell(cell_if: str, master_if: str, *extra: str) -> RunningCell:
    control = os.path.join(tempfile.mkdtemp(prefix="er50v-"), "vcell.sock")
    proc = subprocess.Popen(
        [sys.executable, "-m", "er50hmi.vcell", "--ifname", cell_if, "--control", control,
         *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=_die_with_parent)
    assert proc.stdout is not None
    deadline = time.monotonic() + READY_TIMEOUT_S
    line = proc.stdout.readline()
    if not line.startswith("vcell ready"):
        proc.kill()
        _out, err = proc.communicate(timeout=10)
        pytest.fail(f"the virtual cell did not start: {line!r} {err!r}")
    while not os.path.exists(control) and time.monotonic() < deadline:
        time.sleep(0.01)
    client = VCellClient(control)
    client.ping()   # the event loop runs: frames are answered from now on
    return RunningCell(master_if, control, proc, client)


def stop_cell(rc: RunningCell) -> int:
    rc.client.close()
    if rc.proc.poll() is None:
        rc.proc.terminate()
    try:
        return rc.proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        rc.proc.kill()
        rc.proc.wait(timeout=10)
        raise
    finally:
        for stream in (rc.proc.stdout, rc.proc.stderr):
            if stream is not None:
                stream.close()


@pytest.fixture
def vcell(veth: tuple[str, str]) -> Iterator[RunningCell]:
    """The virtual cell (6 drives + DIO) in its own process on a fresh veth pair; its
    slaves power up with a 1 s process-data watchdog (a master that sets none, as
    SoemBus, may pause longer than 100 ms on a loaded test machine between OP and
    its first cycle)."""
    master_if, cell_if = veth
    rc = start_cell(cell_if, master_if, "--watchdog-ms", "1000")
    try:
        yield rc
    finally:
        code = stop_cell(rc)
        assert code == 0, f"the virtual cell exited with {code} on SIGTERM"
        assert not os.path.exists(rc.control_path), "the control socket was left behind"
