"""The pysoem backend against the virtual EtherCAT cell (er50hmi.vcell, in its own process)
over a veth pair made for the test (tests/vcell/conftest.py's, always removed): bring-up to OP, the
process data both ways, lost frames, identities, faults as text, the link lost and the
bus re-initialised, and the whole controller (motion process) moving the virtual drives.

Needs root (or CAP_NET_RAW and CAP_NET_ADMIN); skipped with a message otherwise, except
with CI=true, where a skip is a failure."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import pytest

from er50hmi.cellconfig import default_config
from er50hmi.fieldbus.bus import BusInputs, BusOutputs
from er50hmi.fieldbus.soem import BusStartError, SoemBus
from er50hmi.kinematics import load_robot
from er50hmi.vcell.server import VCellClient
from tests.vcell.conftest import _die_with_parent, start_cell, stop_cell, veth  # noqa: F401

ROBOT = load_robot()
DT = 0.002
# The virtual cell is a Python process: on a loaded two-core machine it stalls for a few
# tens of ms now and then, so the controller tests give the bus a wider lost-frame window
# than a real cell's 20 ms (the window itself is tested at the bus level below).
VCELL_WINDOW_MS = 150


@dataclass
class VCell:
    ifname: str          # the master's end of the veth pair
    control: str         # the virtual cell's control socket
    proc: subprocess.Popen[str]

    def client(self) -> VCellClient:

        return VCellClient(self.control)

    def kill(self) -> None:
        self.proc.kill()
        self.proc.wait(10)


@pytest.fixture
def vcell(veth: tuple[str, str]) -> Iterator[VCell]:  # noqa: F811
    """The virtual cell (6 drives + DIO) in its own process on the shared veth fixture;
    its slaves power up with a 1 s process-data watchdog (a loaded test machine may pause
    the motion process longer than the default 100 ms; a real cell keeps its own)."""
    master_if, cell_if = veth
    rc = start_cell(cell_if, master_if, "--drives", "6", "--watchdog-ms", "1000")
    try:
        yield VCell(master_if, rc.control_path, rc.proc)
    finally:
        stop_cell(rc)


def _cell_dir(tmp_path: Path, ifname: str) -> str:
    """A cell folder whose cell.toml is the defaults on ``ifname`` with the wider window."""
    from er50hmi.cellconfig import CELL_FILE, render_cell_config

    cfg = default_config(ROBOT.model.gear_ratio, ROBOT.model.encoder_counts_per_rev,
                         ifname=ifname)
    text = render_cell_config(cfg).replace("lost_frame_window_ms = 20",
                                           f"lost_frame_window_ms = {VCELL_WINDOW_MS}")
    (tmp_path / CELL_FILE).write_text(text)
    return str(tmp_path)


def _bus(ifname: str) -> SoemBus:
    cfg = default_config(ROBOT.model.gear_ratio, ROBOT.model.encoder_counts_per_rev,
                         ifname=ifname)
    return SoemBus(replace(cfg, lost_frame_window_s=VCELL_WINDOW_MS / 1000),
                   ROBOT.counts_per_deg)


def _cycles(bus: SoemBus, out: BusOutputs, n: int) -> BusInputs:
    """``n`` cycles paced at about the cycle period (the slaves' watchdog is 100 ms)."""
    inputs = None
    for _ in range(n):
        inputs = bus.exchange(out, DT)
        time.sleep(DT)
    assert inputs is not None
    return inputs


def test_bring_up_reaches_op_with_six_drives_and_the_io(vcell: VCell) -> None:
    bus = _bus(vcell.ifname)
    try:
        inputs = bus.open()
        assert inputs.link_ok and inputs.statusword == [0x0250] * 6   # switch on disabled
        assert inputs.mode_display == [8] * 6 and inputs.digital_in & 1   # chain closed
        with vcell.client() as vc:
            st = vc.status()
        assert [s["al_state"] for s in st["slaves"]] == [8] * 7       # OP
        out = BusOutputs(target_position=list(inputs.position_actual))
        inputs = _cycles(bus, out, 20)
        assert inputs.link_ok and inputs.missed_frames == 0
    finally:
        bus.close()


def test_process_data_both_ways_and_a_single_lost_frame_changes_nothing(vcell: VCell) -> None:
    bus = _bus(vcell.ifname)
    try:
        inputs = bus.open()
        out = BusOutputs(target_position=list(inputs.position_actual), digital_out=0x8001)
        with vcell.client() as vc:
            vc.set_di(5, True)
            inputs = _cycles(bus, out, 10)
            assert inputs.digital_in == 0b100001 and vc.get_outputs() == 0x8001
            before = list(inputs.position_actual)
            misses = bus.misses
            vc.drop_frames(1)
            inputs = _cycles(bus, out, 10)
        assert inputs.link_ok and bus.misses <= misses + 1 + 2   # the drop (+ a late one)
        assert inputs.position_actual == before
    finally:
        bus.close()


def test_a_wrong_identity_is_named_at_bring_up(vcell: VCell) -> None:
    with vcell.client() as vc:
        vc.set_identity(2, product_code=0x1234)   # the vcell counts positions from 0
    bus = _bus(vcell.ifname)
    with pytest.raises(BusStartError, match=r"slave 3 \(A3\): product code 0x00001234 found, "
                                            r"0x0000A802 configured"):
        bus.open()
    bus.close()


def test_a_drive_fault_and_its_emergency_come_as_text(vcell: VCell) -> None:
    bus = _bus(vcell.ifname)
    try:
        inputs = bus.open()
        out = BusOutputs(target_position=list(inputs.position_actual))
        with vcell.client() as vc:
            vc.drive_fault(2, 0x5400)
        deadline = time.monotonic() + 5.0
        texts: list[str] = []
        while time.monotonic() < deadline and not any("emergency" in t for t in texts):
            inputs = _cycles(bus, out, 5)
            texts += bus.take_messages()
        assert inputs.error_code[2] == 0x5400
        assert "slave 3 (A3): error code 0x5400 (0x5400 power section fault)" in texts
        assert any(t.startswith("slave 3 (A3): CoE emergency 0x5400") for t in texts)
    finally:
        bus.close()


def test_a_lost_link_names_the_slaves_and_reinit_brings_them_back(vcell: VCell) -> None:
    bus = _bus(vcell.ifname)
    try:
        inputs = bus.open()
        out = BusOutputs(target_position=list(inputs.position_actual))
        before = list(inputs.position_actual)
        with vcell.client() as vc:
            vc.link(False)
            t0 = time.monotonic()
            n = 0
            while inputs.link_ok and n < 500:
                inputs = _cycles(bus, out, 1)
                n += 1
            assert not inputs.link_ok
            assert time.monotonic() - t0 >= VCELL_WINDOW_MS / 1000   # not before the window
            assert "stopped answering" in inputs.link_error
            assert "slave 1 (A1)" in inputs.link_error
            vc.link(True)
        bus.reinit()
        inputs = _cycles(bus, out, 10)
        assert inputs.link_ok and inputs.position_actual == before   # nothing moved
        assert all(sw & 0x4F in (0x40, 0x08) for sw in inputs.statusword)  # off or faulted
    finally:
        bus.close()


def test_movej_movel_and_a_jog_reach_their_targets_on_the_virtual_drives(
        vcell: VCell, tmp_path: Path) -> None:
    from er50hmi.app import CellChoice, plan_cell
    from er50hmi.motion import commands as c
    from er50hmi.motion.status import ReplyKind

    plan = plan_cell(CellChoice(bus="soem", cell_dir=_cell_dir(tmp_path, vcell.ifname)))
    target = (10.0, -20.0, 15.0, 5.0, -10.0, 20.0)
    with plan.cell(transport="process", mode=c.OperatingMode.AUTOMATIC) as cell:
        r = cell.call(c.Power(on=True), 10.0)
        assert r.kind is ReplyKind.DONE, r.reason
        r = cell.call(c.MoveJ(joints_deg=target, speed_percent=50), 60.0)
        assert r.kind is ReplyKind.DONE, r.reason
        st = cell.status()
        assert max(abs(a - b) for a, b in zip(st.joints_deg, target, strict=True)) < 0.01
        with vcell.client() as vc:
            drives = vc.status()["drives"]
        axes = ROBOT.axes_from_joints(target)
        assert max(abs(d["position_deg"] - m) for d, m in zip(drives, axes, strict=True)) < 0.01
        # A MoveL 50 mm along x, and back in MANUAL a 1 deg joint jog step of J1.
        pose = list(st.tcp_pose)
        pose[0] += 50.0
        r = cell.call(c.MoveL(pose=tuple(pose), speed_mm_s=100.0), 60.0)
        assert r.kind is ReplyKind.DONE, r.reason
        st = cell.status()
        assert max(abs(a - b) for a, b in zip(st.tcp_pose[:3], pose[:3], strict=True)) < 0.01
        assert cell.call(c.SetMode(c.OperatingMode.MANUAL), 10.0).kind is ReplyKind.DONE
        j1 = st.joints_deg[0]
        with cell.held():
            r = cell.call(c.JogJointStep(axis=1, direction=1, step_deg=1.0), 30.0)
        assert r.kind is ReplyKind.DONE, r.reason
        with vcell.client() as vc:
            drives = vc.status()["drives"]
        assert abs(drives[0]["position_deg"] - (j1 + 1.0)) < 0.01   # J1 has no coupling
        r = cell.call(c.Power(on=False), 10.0)
        assert r.kind is ReplyKind.DONE, r.reason
    assert not [p for p in os.listdir(tmp_path) if p.endswith(".tmp")]
    assert plan.bus_config is not None
    assert plan.bus_config.lost_frame_window_s == VCELL_WINDOW_MS / 1000


def test_mastering_makes_where_the_robot_stands_the_zero(vcell: VCell, tmp_path: Path) -> None:
    from er50hmi.app import CellChoice, plan_cell
    from er50hmi.cellconfig import CELL_FILE, load_cell_config
    from er50hmi.motion import commands as c
    from er50hmi.motion.status import ReplyKind

    choice = CellChoice(bus="soem", cell_dir=_cell_dir(tmp_path, vcell.ifname))
    before = (tmp_path / CELL_FILE).read_text()
    target = (5.0, -3.0, 4.0, 2.0, -6.0, 8.0)   # the "zero marks" of this test
    with plan_cell(choice).cell(transport="process", mode=c.OperatingMode.AUTOMATIC) as cell:
        assert cell.call(c.Power(on=True), 10.0).kind is ReplyKind.DONE
        r = cell.call(c.MoveJ(joints_deg=target, speed_percent=50), 60.0)
        assert r.kind is ReplyKind.DONE, r.reason
        assert cell.call(c.Power(on=False), 10.0).kind is ReplyKind.DONE
    r = subprocess.run([sys.executable, "-m", "er50hmi", "master", "--yes", "--cell-dir",
                        str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "J1: offset 0 -> " in r.stdout and "cell.toml.bak" in r.stdout
    mastered = load_cell_config(tmp_path, ROBOT.model.gear_ratio,
                                ROBOT.model.encoder_counts_per_rev)
    assert mastered is not None and mastered.offsets != (0,) * 6
    assert (tmp_path / "cell.toml.bak").read_text() == before
    with plan_cell(choice).cell(transport="thread") as cell:
        st = cell.status()
    assert max(abs(v) for v in st.joints_deg) < 0.001      # the marks are the zero now


def test_er50hmi_vcell_serves_the_bus_and_stops_on_ctrl_c(veth: tuple[str, str]) -> None:  # noqa: F811
    import signal

    a, b = veth
    proc = subprocess.Popen([sys.executable, "-m", "er50hmi", "vcell", "--ifname", b],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=_die_with_parent)
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().startswith("vcell ready: 7 slaves (6 drives, 1 DIO)")
        bus = _bus(a)
        try:
            assert bus.open().link_ok
        finally:
            bus.close()
        proc.send_signal(signal.SIGINT)
        assert proc.wait(10) == 0
        assert "vcell stopped" in proc.stdout.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)


def test_a_drive_fault_stops_the_group_and_reset_recovers(vcell: VCell,
                                                         tmp_path: Path) -> None:
    from er50hmi.app import CellChoice, plan_cell
    from er50hmi.motion import commands as c
    from er50hmi.motion.status import ErrorKind, GroupState, ReplyKind

    plan = plan_cell(CellChoice(bus="soem", cell_dir=_cell_dir(tmp_path, vcell.ifname)))
    with plan.cell(transport="process", mode=c.OperatingMode.AUTOMATIC) as cell:
        assert cell.call(c.Power(on=True), 10.0).kind is ReplyKind.DONE
        with vcell.client() as vc:
            vc.drive_fault(1, 0x5400)
        st = cell.wait_until(lambda s: s.group_state is GroupState.ERROR_STOP, 5.0)
        assert st is not None and st.error_kind is ErrorKind.DRIVE_FAULT
        assert "A2" in st.error and "0x5400" in st.error
        r = cell.call(c.Reset(), 10.0)
        assert r.kind is ReplyKind.DONE, r.reason
        st = cell.wait_until(lambda s: s.group_state is not GroupState.ERROR_STOP, 5.0)
        assert st is not None and st.drive_errors == (0,) * 6


def test_the_virtual_cell_killed_stops_the_group_naming_the_segment(vcell: VCell,
                                                                   tmp_path: Path) -> None:
    from er50hmi.app import CellChoice, plan_cell
    from er50hmi.motion import commands as c
    from er50hmi.motion.status import ErrorKind, GroupState, ReplyKind

    plan = plan_cell(CellChoice(bus="soem", cell_dir=_cell_dir(tmp_path, vcell.ifname)))
    with plan.cell(transport="process", mode=c.OperatingMode.AUTOMATIC) as cell:
        assert cell.call(c.Power(on=True), 10.0).kind is ReplyKind.DONE
        vcell.kill()
        st = cell.wait_until(lambda s: s.group_state is GroupState.ERROR_STOP, 5.0)
        assert st is not None and st.error_kind is ErrorKind.COMM_LOSS
        assert "stopped answering" in st.error
        assert f"the lost-frame window is {VCELL_WINDOW_MS} ms" in st.error


def test_cell_scan_lists_the_identities_and_names_a_difference(vcell: VCell,
                                                               tmp_path: Path) -> None:
    with vcell.client() as vc:
        vc.set_identity(5, revision=0x2)   # slave 6 (the vcell counts from 0)
    r = subprocess.run([sys.executable, "-m", "er50hmi", "cell", "scan", "--ifname",
                        vcell.ifname, "--cell-dir", str(tmp_path)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("slave 1: ER50 virtual CSP drive  vendor_id = 0x00E50E50  "
                               "product_code = 0x0000A802")
    assert lines[6].startswith("slave 7: ER50 virtual DIO 16/16")
    assert "differs from the defaults: slave 6 (A6): revision 0x00000002 found, " \
           "0x00010000 configured" in r.stdout
