"""``er50hmi run --bus soem``: a program with motion and digital I/O runs in real time
through the motion process over the real pysoem master against the virtual EtherCAT
cell (its own process, on a veth pair), and its outputs reach the I/O terminal."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from tests.vcell.conftest import vcell, veth  # noqa: F401  (fixtures)

ROOT = Path(__file__).resolve().parents[1]


def test_run_io_demo_over_ethercat(tmp_path, vcell):  # noqa: F811
    vcell.client.loopback(0)
    proc = subprocess.run(
        [sys.executable, "-m", "er50hmi", "run", "--bus", "soem", "--ifname", vcell.ifname,
         "--cell-dir", str(tmp_path / "cell"), str(ROOT / "programs" / "io_demo.txt")],
        capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout
    assert f"on EtherCAT on {vcell.ifname} (real time" in out
    assert "WaitDI 2, off, 5;" in out and "SetDO 2, off;" in out and "done:" in out
    assert vcell.client.get_outputs() & 0b11 == 0       # DO1, DO2 off again at the end
