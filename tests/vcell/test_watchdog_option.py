"""The process-data watchdog the virtual cell's slaves power up with: the ESC default
(100 ms) unless ``--watchdog-ms`` says otherwise; out of range is refused."""

from __future__ import annotations

import struct

import pytest

from er50hmi.vcell.cli import main
from er50hmi.vcell.esc import DEFAULT_WATCHDOG_MS, REG_WD_DIVIDER, REG_WD_SM
from er50hmi.vcell.server import VirtualCell


def _wd_ms(esc) -> float:
    divider = struct.unpack_from("<H", esc.mem, REG_WD_DIVIDER)[0]
    ticks = struct.unpack_from("<H", esc.mem, REG_WD_SM)[0]
    return ticks * (divider + 2) * 40 / 1e6


def test_default_and_chosen_watchdog() -> None:
    assert DEFAULT_WATCHDOG_MS == 100.0
    cell = VirtualCell(2)
    assert all(_wd_ms(s) == pytest.approx(100.0) for s in cell.segment.slaves)
    cell = VirtualCell(2, watchdog_ms=1000.0)
    assert all(_wd_ms(s) == pytest.approx(1000.0) for s in cell.segment.slaves)
    with pytest.raises(ValueError, match="watchdog 0 ms"):
        VirtualCell(1, watchdog_ms=0.0)


def test_the_command_line_refuses_a_bad_watchdog(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--ifname", "lo", "--watchdog-ms", "99999"]) == 2
    assert "watchdog 99999 ms: must be 1..6500 ms" in capsys.readouterr().err
