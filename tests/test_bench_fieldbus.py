"""``bench/fieldbus.py``: one JSON object with the EtherCAT figures of issue #10 §6.

As root the short run makes its veth pair, starts the virtual cell, measures the
round trip and the four cycle windows (1 s each) and removes the pair again; the
figures are numbers (their size is the benchmark's business, not this test's).
Without root the same keys are null and the reason is given. The non-root path
is also run in-process with the privilege check answering "not root", and the
fallback for a motion process that cannot run the soem bus (a bare ticker loop)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "bench" / "fieldbus.py"


def _bench_module(monkeypatch: pytest.MonkeyPatch) -> Any:
    """bench/fieldbus.py as a module of its own name (``fieldbus`` alone may already be
    another module in the suite's process: tests/fieldbus)."""
    import importlib.util

    monkeypatch.syspath_prepend(str(BENCH.parent))     # its own imports of bench helpers
    spec = importlib.util.spec_from_file_location("er50hmi_bench_fieldbus", BENCH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "er50hmi_bench_fieldbus", mod)
    spec.loader.exec_module(mod)
    return mod

CYCLE_KEYS = [f"{bus}_p{p}ms_{field}" for bus in ("sim", "soem") for p in (2, 1)
              for field in ("lateness_p99_us", "overruns", "lateness_p50_us",
                            "lateness_max_us", "exec_p99_us", "cycles", "motion_errors")]
ROUNDTRIP_KEYS = ["soem_roundtrip_us_median", "soem_roundtrip_us_p99", "soem_roundtrip_us_max",
                  "soem_roundtrip_cycles", "soem_roundtrip_misses", "soem_bringup_s"]
OLD_KEYS = ["sim_exchange_us_median", "status_publish_read_us_median",
            "status_pickle_us_median"]


def _ours() -> set[str]:
    return {n for n in os.listdir("/sys/class/net") if n.startswith("er50b")}


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


@pytest.mark.timeout(120)
def test_quick_run_prints_one_json_object_with_the_ethercat_figures() -> None:
    before = _ours()
    proc = subprocess.run([sys.executable, str(BENCH), "--quick", "--window", "1",
                           "--no-fail"], capture_output=True, text=True, timeout=110,
                          cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 1, proc.stdout
    out = json.loads(lines[0])
    assert isinstance(out, dict)
    for key in OLD_KEYS:
        assert _is_number(out[key]), key
    assert _ours() == before, "the bench left its veth pair behind"
    if os.geteuid() == 0:
        assert out["soem_measured"] is True and out["soem_skip_reason"] is None
        assert out["soem_cycle_via"] == "cell", out.get("soem_cell_error")
        for key in ROUNDTRIP_KEYS + CYCLE_KEYS:
            assert _is_number(out[key]), (key, out[key])
        assert out["soem_roundtrip_cycles"] == 1000 and out["soem_slaves"] == 7
        # The bus really was in the soem cycle: the virtual cell answered its frames.
        for p in (2, 1):
            assert out[f"soem_p{p}ms_frames_answered"] > 0
            assert out[f"soem_p{p}ms_granted"] is True
    else:
        assert out["soem_measured"] is False
        assert "root" in out["soem_skip_reason"] and "root" in proc.stderr
        for key in ROUNDTRIP_KEYS + CYCLE_KEYS:
            assert out[key] is None, key
        assert any(m.startswith("soem_measured = false") for m in out["targets_missed"])


def test_without_root_the_keys_are_null_and_the_reason_is_a_missed_target(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    # bench/ is not a package: its modules are imported from the folder.
    bench_fieldbus = _bench_module(monkeypatch)

    monkeypatch.setattr(os, "geteuid", lambda: 1000)
    before = _ours()
    out = bench_fieldbus.bench_soem(quick=True, window_s=1.0)
    assert _ours() == before   # nothing was made
    assert out["soem_measured"] is False
    assert out["soem_skip_reason"].startswith("the EtherCAT figures need root")
    for key in ROUNDTRIP_KEYS + CYCLE_KEYS:
        assert out[key] is None, key
    assert "EtherCAT figures not measured: the EtherCAT figures need root" in \
        capsys.readouterr().err
    missed = bench_fieldbus.missed({**out, "sim_exchange_us_median": 10.0})
    assert missed == [f"soem_measured = false ({out['soem_skip_reason']})"]


def test_the_ticker_fallback_measures_the_soem_bus_in_a_bare_loop(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The figures ``soem_cycle_via = "ticker"`` stands for, on the bench's own veth pair
    and virtual cell (which are gone afterwards)."""
    if os.geteuid() != 0:
        if os.environ.get("CI") == "true":
            pytest.fail("CI=true, so this may not be skipped: it needs root (veth, raw sockets)")
        pytest.skip("needs root (a veth pair, raw sockets)")
    bench_fieldbus = _bench_module(monkeypatch)

    before = _ours()
    with bench_fieldbus.veth_pair() as (master_if, cell_if):
        assert _ours() - before == {master_if, cell_if}
        with bench_fieldbus.virtual_cell(cell_if) as vc:
            out = bench_fieldbus.ticker_window(0.002, 0.5, master_if, vc)
    assert _ours() == before
    assert out["soem_p2ms_cycles"] == out["soem_p2ms_cycles_expected"] == 250
    assert out["soem_p2ms_frames_answered"] >= 250   # the enabling cycles come on top
    assert _is_number(out["soem_p2ms_lateness_p99_us"]) and out["soem_p2ms_granted"] is False
    assert bench_fieldbus.missed({
        **bench_fieldbus.null_keys(""), **out, "soem_measured": True,
        "soem_cycle_via": "ticker", "soem_cell_error": "ControllerLost: x",
        "soem_roundtrip_us_p99": 1.0, "sim_exchange_us_median": 1.0,
        **{f"{b}_p{p}ms_motion_errors": 0 for b in ("sim", "soem") for p in (2, 1)},
    })[0].startswith("soem_cycle_via = ticker (the motion process could not run")
