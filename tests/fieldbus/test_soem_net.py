"""The pysoem backend on a real network interface: a veth pair made for the test (unique
names er50s<hex>, always removed). Without the virtual cell on it, nothing answers.

Needs root (or CAP_NET_RAW and CAP_NET_ADMIN); skipped with a message otherwise, except
with CI=true, where a skip is a failure."""

from __future__ import annotations

import os
import secrets
import shutil
import subprocess
from collections.abc import Iterator

import pytest

from er50hmi.cellconfig import default_config
from er50hmi.fieldbus.soem import BusStartError, SoemBus, privilege_problem
from er50hmi.kinematics import load_robot

ROBOT = load_robot()


def need_raw_network() -> None:
    why = privilege_problem()
    if not why and shutil.which("ip") is None:
        why = "the 'ip' command (iproute2) is not installed"
    if why:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"CI must run the EtherCAT network tests: {why}")
        pytest.skip(f"EtherCAT network tests need root or CAP_NET_RAW+CAP_NET_ADMIN: {why}")


@pytest.fixture
def veth() -> Iterator[tuple[str, str]]:
    """A veth pair (er50s<6 hex>a, er50s<6 hex>b), up, removed afterwards."""
    need_raw_network()
    tag = secrets.token_hex(3)
    a, b = f"er50s{tag}a", f"er50s{tag}b"
    subprocess.run(["ip", "link", "add", a, "type", "veth", "peer", "name", b], check=True)
    try:
        for name in (a, b):
            subprocess.run(["ip", "link", "set", name, "up"], check=True)
        yield a, b
    finally:
        subprocess.run(["ip", "link", "del", a], check=False, capture_output=True)


def _bus(ifname: str) -> SoemBus:
    cfg = default_config(ROBOT.model.gear_ratio, ROBOT.model.encoder_counts_per_rev,
                         ifname=ifname)
    return SoemBus(cfg, ROBOT.counts_per_deg)


def test_nothing_answering_on_a_bare_veth_pair_is_said_so(veth: tuple[str, str]) -> None:
    bus = _bus(veth[0])
    with pytest.raises(BusStartError, match=f"no EtherCAT slave answered on {veth[0]}"):
        bus.open()
    bus.close()


def test_a_missing_interface_is_named_before_pysoem_tries() -> None:
    need_raw_network()
    name = f"er50s{secrets.token_hex(3)}x"
    bus = _bus(name)
    with pytest.raises(BusStartError, match=f"network interface '{name}' does not exist.*"
                                            "ip link"):
        bus.open()


def test_run_over_soem_on_a_bare_segment_says_nothing_answered(veth: tuple[str, str],
                                                               tmp_path) -> None:
    import subprocess as sp
    import sys

    r = sp.run([sys.executable, "-m", "er50hmi", "run", "programs/paper_experiment.txt",
                "--bus", "soem", "--ifname", veth[0], "--cell-dir", str(tmp_path)],
               capture_output=True, text=True, timeout=60)
    assert r.returncode == 1
    assert f"no EtherCAT slave answered on {veth[0]}" in r.stderr
    assert "nothing was moved" in r.stderr


def test_without_privileges_the_network_tests_skip_except_in_ci(monkeypatch) -> None:
    # The module's own globals (pytest may import this file under another name too).
    monkeypatch.setitem(need_raw_network.__globals__, "privilege_problem",
                        lambda: "CAP_NET_RAW missing")
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="need root or CAP_NET_RAW"):
        need_raw_network()
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI must run the EtherCAT network tests"):
        need_raw_network()
