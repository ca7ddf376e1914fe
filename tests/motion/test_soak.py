"""A long run stays healthy (issue #7 section 6): 5 minutes of robot time of
programs, MANUAL jogs and moves and random faults (drive fault, following
error, communication loss, E-stop, lease loss) on the real worker and the
simulated cell, on simulated time.

The run is ``bench/soak.py``'s driver (the same one the documented long-soak
command runs for an hour); it runs once for this module and each test judges
one property of it. Every failure message names the seed, the activity and the
worker time of each offending moment; the run replays exactly with
``.venv/bin/python bench/soak.py --robot-minutes 5 --seed 1 --period-ms 8``.

The soak runs the worker at an 8 ms cycle (the worker's fast path, 4x fewer
cycles than the default 2 ms) so that 5 minutes of robot time cost about
20 s of CPU; the hour-long command runs at 2 ms.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest

from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.motion.status import GroupState

from .helpers import AUTOMATIC, Q_GENERAL, ROBOT

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
# bench/ is not a package: its modules are imported from the folder.
import soak as bench_soak

ROBOT_S = 300.0
SEED = 1
PERIOD_S = 0.008
# Memory is judged from here to the end (100 s): tracemalloc slows the run
# about tenfold where it traces (from 45 s before this), so not from the first
# quarter as the hour-long command does.
GROWTH_FROM_S = 200.0
FAULT_KINDS = bench_soak.FAULT_KINDS

pytestmark = pytest.mark.timeout(400)


@pytest.fixture(scope="module")
def run() -> dict[str, Any]:
    return bench_soak.soak(ROBOT_S, SEED, PERIOD_S, growth_from_s=GROWTH_FROM_S)


def _why(run: dict[str, Any], *categories: str) -> str:
    """The run's figures and the noted failures of ``categories``, for a message."""
    notes = [v for v in run["violations"]
             if any(v.startswith(f"[{cat}]") for cat in categories)]
    head = (f"seed {run['seed']}, period {run['period_ms']:g} ms, "
            f"{run['robot_s']:.0f} s of robot time")
    if run["fatal"]:
        head += f"; the soak stopped early: {run['fatal']}"
    return head + ("\n  " + "\n  ".join(notes) if notes else "")


def test_the_soak_ran_every_activity_and_every_fault(run: dict[str, Any]) -> None:
    assert not run["fatal"], _why(run)
    assert run["robot_s"] >= ROBOT_S
    assert run["programs_started"] >= 3 and run["programs_completed"] >= 1, _why(run)
    assert run["jogs_joint"] >= 1 and run["jogs_cartesian"] >= 1, _why(run)
    assert run["manual_moves"] >= 1, _why(run)
    missing = [k for k in FAULT_KINDS if run[f"faults_{k}"] < 1]
    assert not missing, f"no {', '.join(missing)} injected: " + _why(run)
    assert run["activity_failures"] == 0, _why(run, "activity")
    assert run["unexpected_errors"] == 0, _why(run, "error_event")


def test_every_fault_stops_the_group_within_one_cycle(run: dict[str, Any]) -> None:
    assert run["faults_stopped_within_one_cycle"] == run["faults_injected"], _why(run, "stop")
    assert run["max_stop_delay_cycles"] <= 1, _why(run, "stop")


def test_no_setpoint_jumps_and_no_cycle_lost(run: dict[str, Any]) -> None:
    assert run["recorded_rows"] >= 0.99 * ROBOT_S / PERIOD_S, _why(run, "recording")
    assert run["recorded_rows_lost"] == 0, _why(run, "recording")
    assert run["setpoint_jumps"] == 0, _why(run, "jump")
    assert run["max_setpoint_step_ratio"] <= bench_soak.STEP_TOLERANCE, _why(run, "jump")


def test_no_joint_speeds_up_while_an_error_stop_brakes(run: dict[str, Any]) -> None:
    assert run["stop_ramp_violations"] == 0, _why(run, "ramp")


def test_reset_recovers_every_stop_without_moving_the_robot(run: dict[str, Any]) -> None:
    assert run["resets"] >= len(FAULT_KINDS) - 1, _why(run, "reset")
    assert run["resets_ok"] == run["resets"], _why(run, "reset")
    assert run["max_reset_motion_deg"] <= bench_soak.RESET_STILL_DEG, _why(run, "reset")


def test_no_joint_leaves_its_range(run: dict[str, Any]) -> None:
    assert run["joint_range_violations"] == 0, _why(run, "range")


def test_memory_and_threads_stay_bounded(run: dict[str, Any]) -> None:
    figures = (f"RSS +{run['rss_growth_kib']} KiB, tracemalloc top line "
               f"+{run['tracemalloc_top_growth_kib']} KiB at {run['tracemalloc_top_growth_at']}, "
               f"over the last {run['growth_window_s']} s; ")
    assert run["growth_window_s"] >= 60.0, figures + _why(run)
    assert run["rss_growth_kib"] <= bench_soak.TARGET_RSS_GROWTH_KIB, figures + _why(run)
    assert (run["tracemalloc_top_growth_kib"]
            <= bench_soak.TARGET_TRACEMALLOC_TOP_GROWTH_KIB), figures + _why(run)
    assert run["threads_end"] <= run["threads_start"], (
        f"threads {run['threads_start']} -> {run['threads_end']}: " + _why(run))


# ---- the defect the soak found (fixed), reduced -----------------------------------------
FAR = (-60.0, 20.0, 100.0, -80.0, 100.0, -100.0)


def test_an_error_stop_from_a_drive_fault_holds_the_healthy_axes_still(
        tmp_path: Path) -> None:
    """At the default 2 ms, a drive fault (on A4, the axis seed 0 draws) at 30 % of
    a 50 % MoveJ: from the ErrorStop cycle to 0.3 s after standstill no joint's
    commanded speed grows by more than one encoder count per cycle (judged on the
    Cell's sample ring)."""
    with Cell(transport="thread", sim_time=True, mode=AUTOMATIC,
              initial_joints_deg=Q_GENERAL) as cell:
        driver = bench_soak.Soak(cell, SEED, ROBOT, {}, tmp_path)
        try:
            driver.begin()
            driver.send(c.MoveJ(joints_deg=FAR, speed_percent=50.0))
            driver.until(lambda s: s.progress > 0.3, 20.0, "30 % of the MoveJ")
            driver.rng.seed(0)
            driver._inject("drive_fault")
            st = cell.status()
        finally:
            driver.release()
    assert st.group_state in (GroupState.DISABLED, GroupState.STANDBY), st.error
    assert driver.tally.faults_stopped_within_one_cycle == 1, driver.violations
    assert driver.tally.stop_ramp_violations == 0, "\n".join(driver.violations)
