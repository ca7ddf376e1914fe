"""The virtual cell through the real pysoem master, over a veth pair.

Each test gets a fresh veth pair and a fresh cell process (see conftest.py).
"""

from __future__ import annotations

import os
import signal
import struct
import subprocess
import sys
import time

import pysoem
import pytest

from er50hmi.fieldbus.cia402 import DriveState, state_of
from er50hmi.vcell import identity as ids
from tests.vcell.conftest import RunningCell, require_network, start_cell, stop_cell
from tests.vcell.master import (
    EXPECTED_WKC,
    N_SLAVES,
    TEST_WATCHDOG_MS,
    bring_up,
    cycle,
    enable,
    generous_timeouts,
    opened,
    run_until,
    safeop_to_op,
    set_rx,
    set_watchdog,
    to_op,
    tx,
    wkc_seen,
)

pytestmark = pytest.mark.usefixtures("timeouts")


@pytest.fixture
def timeouts():
    with generous_timeouts():
        yield


def test_bring_up_to_op_with_identities_and_working_counter(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        assert m.config_init() == N_SLAVES
        drives, dio = m.slaves[:6], m.slaves[6]
        for s in drives:
            assert (s.man, s.id, s.rev) == (ids.VENDOR_ID, ids.DRIVE_PRODUCT_CODE,
                                            ids.DRIVE_REVISION)
            assert s.name == ids.DRIVE_NAME
        assert (dio.man, dio.id, dio.rev) == (ids.VENDOR_ID, ids.DIO_PRODUCT_CODE,
                                              ids.DIO_REVISION)
        # What the fixture's cell powers up with (--watchdog-ms 1000; the default is 100).
        assert m.slaves[0].get_watchdog("processdata") == pytest.approx(1000.0)
        for s in m.slaves:
            set_watchdog(s, TEST_WATCHDOG_MS)
        assert m.slaves[6].get_watchdog("processdata") == pytest.approx(TEST_WATCHDOG_MS)
        assert m.config_map() == 6 * (ids.RXPDO_BYTES + ids.TXPDO_BYTES) + 4
        assert [len(s.output) for s in m.slaves] == [ids.RXPDO_BYTES] * 6 + [2]
        assert [len(s.input) for s in m.slaves] == [ids.TXPDO_BYTES] * 6 + [2]
        assert m.state_check(pysoem.SAFEOP_STATE, 2_000_000) == pysoem.SAFEOP_STATE
        assert m.expected_wkc == EXPECTED_WKC
        assert wkc_seen(m)
        safeop_to_op(m)
        m.read_state()
        assert [s.state for s in m.slaves] == [pysoem.OP_STATE] * N_SLAVES
        assert wkc_seen(m)


def test_controlword_sequence_enables_and_position_follows_target(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        bring_up(m)
        d = m.slaves[0]
        sw, pos0, mode, err, _fe = tx(d)
        # The outputs start all zero: mode 0 is not CSP, which the drive says (0x6320).
        assert state_of(sw) is DriveState.SWITCH_ON_DISABLED and (mode, err) == (0, 0x6320)
        set_rx(d, 0x00, pos0, 8)
        assert run_until(m, lambda: tx(d)[2:4] == (8, 0))
        pos = enable(m, d)
        assert state_of(tx(d)[0]) is DriveState.OPERATION_ENABLED
        assert abs(pos - pos0) <= 1
        target = pos + 50_000                    # about 0.12 deg on axis 1
        for k in range(1, 51):                   # a ramp, then hold
            set_rx(d, 0x0F, pos + (target - pos) * k // 50)
            cycle(m)
        assert run_until(m, lambda: abs(tx(d)[1] - target) <= 2), tx(d)
        assert abs(tx(d)[4]) <= 2                 # following error settled
        assert state_of(tx(d)[0]) is DriveState.OPERATION_ENABLED


def test_sdo_reads_writes_and_aborts(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        assert m.config_init() == N_SLAVES
        d = m.slaves[2]
        assert struct.unpack("<I", d.sdo_read(0x1018, 1))[0] == ids.VENDOR_ID
        assert struct.unpack("<I", d.sdo_read(0x1018, 2))[0] == ids.DRIVE_PRODUCT_CODE
        assert struct.unpack("<I", d.sdo_read(0x1000, 0))[0] == ids.DRIVE_DEVICE_TYPE
        assert d.sdo_read(0x1008, 0) == ids.DRIVE_NAME.encode()       # normal transfer
        assert struct.unpack("<6B", d.sdo_read(0x1C00, 0) + d.sdo_read(0x1C00, 1)
                             + d.sdo_read(0x1C00, 2) + d.sdo_read(0x1C00, 3)
                             + d.sdo_read(0x1C00, 4) + d.sdo_read(0x1C13, 0)) \
            == (4, 1, 2, 3, 4, 1)
        note = bytes(range(32, 127)) * 2                              # 190 bytes: segmented
        d.sdo_write(0x2000, 0, note)
        assert d.sdo_read(0x2000, 0) == note
        with pytest.raises(pysoem.SdoError) as exc:
            d.sdo_read(0x5555, 0)
        assert exc.value.abort_code == 0x06020000
        with pytest.raises(pysoem.SdoError) as exc:
            d.sdo_write(0x6041, 0, b"\x00\x00")
        assert exc.value.abort_code == 0x06010002


def test_pdo_mapping_written_in_preop_is_followed(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        assert m.config_init() == N_SLAVES
        for d in m.slaves[:6]:
            d.sdo_write(0x1C12, 0, b"\x00")
            d.sdo_write(0x1600, 0, b"\x00")
            d.sdo_write(0x1600, 1, struct.pack("<I", ids.pdo_entry(0x607A, 0, 32)))
            d.sdo_write(0x1600, 2, struct.pack("<I", ids.pdo_entry(0x6040, 0, 16)))
            d.sdo_write(0x1600, 0, b"\x02")
            d.sdo_write(0x1C12, 1, struct.pack("<H", 0x1600))
            d.sdo_write(0x1C12, 0, b"\x01")
            d.sdo_write(0x1A00, 0, b"\x00")
            d.sdo_write(0x1A00, 1, struct.pack("<I", ids.pdo_entry(0x6064, 0, 32)))
            d.sdo_write(0x1A00, 2, struct.pack("<I", ids.pdo_entry(0x6041, 0, 16)))
            d.sdo_write(0x1A00, 0, b"\x02")
        with pytest.raises(pysoem.SdoError) as exc:   # entries change only with SI0 = 0
            m.slaves[0].sdo_write(0x1A00, 1, struct.pack("<I", ids.pdo_entry(0x603F, 0, 16)))
        assert exc.value.abort_code == 0x06010003
        to_op(m)
        d = m.slaves[0]
        assert (len(d.output), len(d.input)) == (6, 6)
        cycle(m, 3)
        pos, sw = struct.unpack("<iH", d.input)
        assert state_of(sw) is DriveState.SWITCH_ON_DISABLED
        for cw in (0x06, 0x07, 0x0F):
            d.output = struct.pack("<iH", pos, cw)
            cycle(m, 3)
        assert state_of(struct.unpack("<iH", d.input)[1]) is DriveState.OPERATION_ENABLED


def test_drive_fault_shows_in_statusword_error_code_and_emergency(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        bring_up(m)
        d = m.slaves[1]
        enable(m, d)
        emergencies: list[pysoem.Emergency] = []
        d.add_emergency_callback(emergencies.append)
        vcell.client.drive_fault(1, 0x5400)
        assert run_until(m, lambda: state_of(tx(d)[0]) is DriveState.FAULT)
        assert tx(d)[3] == 0x5400
        assert struct.unpack("<H", d.sdo_read(0x603F, 0))[0] == 0x5400
        assert [e.error_code for e in emergencies] == [0x5400]
        assert state_of(tx(m.slaves[0])[0]) is DriveState.SWITCH_ON_DISABLED  # others untouched
        set_rx(d, 0x80, tx(d)[1])                                            # fault reset
        assert run_until(m, lambda: state_of(tx(d)[0]) is DriveState.SWITCH_ON_DISABLED)
        assert tx(d)[3] == 0


def test_inputs_and_outputs_of_the_dio_slave(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        bring_up(m)
        dio = m.slaves[6]
        cycle(m, 2)
        assert struct.unpack("<H", dio.input)[0] == ids.DEFAULT_DI
        vcell.client.set_di(ids.DI_ENABLE_MIDDLE, True)
        vcell.client.set_di(ids.DI_ESTOP_CHAIN, False)             # the E-stop chain opens
        vcell.client.set_di(15, True)
        assert run_until(m, lambda: struct.unpack("<H", dio.input)[0]
                         == (1 << ids.DI_ENABLE_MIDDLE) | 0x8000)
        dio.output = struct.pack("<H", 0x0105)
        cycle(m, 3)
        assert vcell.client.get_outputs() == 0x0105
        vcell.client.loopback(0xFF00)                             # DO 8..15 -> DI 8..15
        dio.output = struct.pack("<H", 0x2300)
        assert run_until(m, lambda: struct.unpack("<H", dio.input)[0]
                         == (1 << ids.DI_ENABLE_MIDDLE) | 0x2300)


def test_dc_system_time_and_sync0(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        assert m.config_init() == N_SLAVES
        assert m.config_dc()
        for d in m.slaves[:6]:
            d.dc_sync(True, 1_000_000)
        to_op(m)
        assert wkc_seen(m)                   # the FRMW on 0x0910 rides along
        t0 = m.dc_time
        cycle(m, 20)
        since_2000_ns = (time.time() - 946_684_800) * 1e9
        assert abs(m.dc_time - since_2000_ns) < 2e9
        assert m.dc_time > t0


def test_slave_leaving_op_and_recovering(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        bring_up(m)
        vcell.client.leave_op(3, 0x001B)
        cycle(m, 2)
        m.read_state()
        s = m.slaves[3]
        assert s.state == pysoem.SAFEOP_STATE | pysoem.STATE_ERROR
        assert s.al_status == 0x001B
        assert m.slaves[2].state == pysoem.OP_STATE
        s.state = pysoem.SAFEOP_STATE | pysoem.STATE_ACK
        s.write_state()
        s.state = pysoem.OP_STATE
        s.write_state()
        assert run_until(m, lambda: s.state_check(pysoem.OP_STATE, 20_000) == pysoem.OP_STATE)


def test_wrong_identity_at_start(vcell: RunningCell) -> None:
    vcell.client.set_identity(4, product_code=0x0BADC0DE, revision=7)
    with opened(vcell.ifname) as m:
        assert m.config_init() == N_SLAVES
        assert (m.slaves[4].id, m.slaves[4].rev) == (0x0BADC0DE, 7)
        assert m.slaves[3].id == ids.DRIVE_PRODUCT_CODE
        assert struct.unpack("<I", m.slaves[4].sdo_read(0x1018, 2))[0] == 0x0BADC0DE
        # The SII itself, word by word through the EEPROM registers.
        assert struct.unpack("<I", m.slaves[4].eeprom_read(0x000A))[0] == 0x0BADC0DE
        assert struct.unpack("<I", m.slaves[6].eeprom_read(0x0008))[0] == ids.VENDOR_ID


def test_lost_frames_and_link_drop_with_watchdog(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        bring_up(m)
        enable(m, m.slaves[0])
        vcell.client.drop_frames(1)
        assert cycle(m) < 0                 # one frame lost ...
        # ... and the next ones back (a loaded VM may delay one past the receive timeout).
        assert wkc_seen(m)
        assert vcell.client.status()["frames_dropped"] == 1
        assert state_of(tx(m.slaves[0])[0]) is DriveState.OPERATION_ENABLED
        for s in m.slaves:
            set_watchdog(s, 100.0)
        vcell.client.link(False)
        assert cycle(m, 3) < 0
        time.sleep(0.3)                     # past the 100 ms sync-manager watchdog
        vcell.client.link(True)
        assert wkc_seen(m)
        m.read_state()
        assert all(s.state == pysoem.SAFEOP_STATE | pysoem.STATE_ERROR for s in m.slaves)
        assert all(s.al_status == 0x001B for s in m.slaves)
        # The inputs lag one exchange, and the fault reaction takes one drive cycle.
        assert run_until(m, lambda: state_of(tx(m.slaves[0])[0]) is DriveState.FAULT)
        assert tx(m.slaves[0])[3] == 0x8130  # the drive's communication watchdog


def test_nothing_answers_when_the_cell_is_gone(veth: tuple[str, str]) -> None:
    master_if, cell_if = veth
    rc = start_cell(cell_if, master_if, "--drives", "2", "--no-dio")
    try:
        with opened(master_if) as m:
            assert m.config_init() == 2
    finally:
        assert stop_cell(rc) == 0
    with opened(master_if) as m:
        assert m.config_init() == -1


def test_missing_interface_is_named() -> None:
    require_network()
    proc = subprocess.run([sys.executable, "-m", "er50hmi.vcell", "--ifname", "er50vnothere"],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2
    assert "er50vnothere" in proc.stderr and "ip link" in proc.stderr


def test_sigint_stops_cleanly(veth: tuple[str, str]) -> None:
    master_if, cell_if = veth
    rc = start_cell(cell_if, master_if)
    rc.client.close()
    rc.proc.send_signal(signal.SIGINT)
    assert rc.proc.wait(timeout=10) == 0
    assert not os.path.exists(rc.control_path)
    assert stop_cell(rc) == 0


def test_cable_break_cuts_off_the_slaves_behind_it(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        bring_up(m)
        vcell.client.cable_break(3)
        assert wkc_seen(m, 3 * 3)           # the first three slaves still answer
        m.read_state()
        assert [s.state for s in m.slaves[:3]] == [pysoem.OP_STATE] * 3
        assert [s.state for s in m.slaves[3:]] == [pysoem.NONE_STATE] * 4
        vcell.client.cable_break(None)
        assert wkc_seen(m)
        m.read_state()
        assert [s.state for s in m.slaves] == [pysoem.OP_STATE] * N_SLAVES


def test_complete_access_pdo_configuration(veth: tuple[str, str]) -> None:
    master_if, cell_if = veth
    rc = start_cell(cell_if, master_if, "--complete-access")
    try:
        with opened(master_if) as m:
            assert m.config_init() == N_SLAVES
            d = m.slaves[0]
            assert struct.unpack_from("<BxH", d.sdo_read(0x1C13, 0, ca=True)) == \
                (1, ids.OD_TXPDO_MAP)
            rx = d.sdo_read(0x1600, 0, ca=True)
            assert struct.unpack_from("<Bx3I", rx) == (3, *ids.CSP_RXPDO_ENTRIES)
            # Drop the following error from every drive's TxPDO in one complete-access write.
            tx_entries = ids.CSP_TXPDO_ENTRIES[:4]
            for s in m.slaves[:6]:
                s.sdo_write(0x1A00, 0, struct.pack("<Bx8I", 4, *tx_entries, 0, 0, 0, 0),
                            ca=True)
            to_op(m)
            assert [len(s.input) for s in m.slaves] == [ids.TXPDO_BYTES - 4] * 6 + [2]
            assert [len(s.output) for s in m.slaves] == [ids.RXPDO_BYTES] * 6 + [2]
            assert wkc_seen(m)
    finally:
        assert stop_cell(rc) == 0


def test_power_cycled_slave_is_recovered_and_reconfigured(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        bring_up(m)
        pos_before = tx(m.slaves[2])[1]
        vcell.client.power_cycle(2)
        assert wkc_seen(m, EXPECTED_WKC - 3)      # it no longer exchanges process data
        s = m.slaves[2]
        assert s.state_check(pysoem.OP_STATE, 20_000) == pysoem.NONE_STATE   # no address
        assert s.recover() > 0                  # found at its position, same identity
        assert s.reconfig() == pysoem.SAFEOP_STATE
        s.state = pysoem.OP_STATE
        s.write_state()
        assert run_until(m, lambda: s.state_check(pysoem.OP_STATE, 20_000) == pysoem.OP_STATE)
        assert wkc_seen(m)
        sw, pos, *_ = tx(s)
        assert state_of(sw) is DriveState.SWITCH_ON_DISABLED
        assert abs(pos - pos_before) <= 1       # the absolute encoder kept the position


def test_leaving_op_switches_an_enabled_drive_off(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        bring_up(m)
        d = m.slaves[0]
        enable(m, d)
        vcell.client.leave_op(0)
        assert run_until(m, lambda: state_of(tx(d)[0]) is DriveState.SWITCH_ON_DISABLED)
        assert vcell.client.status()["drives"][0]["state"] == "switch on disabled"


def test_a_dragging_load_trips_the_following_error_monitor(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        bring_up(m)
        d = m.slaves[4]
        enable(m, d)
        vcell.client.following_error(4, drag_deg_s=60.0)
        assert run_until(m, lambda: state_of(tx(d)[0]) is DriveState.FAULT)
        sw, _pos, _mode, err, _fe = tx(d)
        assert err == 0x8611 and sw & 0x2000     # following error, bit 13


def test_shutdown_command_stops_the_cell(veth: tuple[str, str]) -> None:
    master_if, cell_if = veth
    rc = start_cell(cell_if, master_if, "--drives", "1")
    rc.client.shutdown()
    assert rc.proc.wait(timeout=10) == 0
    assert stop_cell(rc) == 0
    assert not os.path.exists(rc.control_path)


def test_overlapping_process_data_image(vcell: RunningCell) -> None:
    """config_overlap_map: inputs and outputs share logical addresses, one LRW serves both."""
    with opened(vcell.ifname) as m:
        assert m.config_init() == N_SLAVES
        for s in m.slaves:
            set_watchdog(s, TEST_WATCHDOG_MS)
        # Each slave takes max(outputs, inputs) logical bytes; the image holds both copies.
        assert m.config_overlap_map() == 2 * (6 * ids.TXPDO_BYTES + 2)
        assert m.state_check(pysoem.SAFEOP_STATE, 2_000_000) == pysoem.SAFEOP_STATE

        def overlap_cycle() -> int:
            m.send_overlap_processdata()
            return m.receive_processdata(20_000)

        assert any(overlap_cycle() == EXPECTED_WKC for _ in range(20))
        m.state = pysoem.OP_STATE
        m.write_state()
        for _ in range(200):
            overlap_cycle()
            if m.state_check(pysoem.OP_STATE, 20_000) == pysoem.OP_STATE:
                break
        d = m.slaves[5]
        for cw in (0x06, 0x07, 0x0F):
            pos = tx(d)[1]
            set_rx(d, cw, pos)
            for _ in range(4):
                overlap_cycle()
        assert state_of(tx(d)[0]) is DriveState.OPERATION_ENABLED


def test_object_dictionary_browsed_with_sdo_information(vcell: RunningCell) -> None:
    with opened(vcell.ifname) as m:
        assert m.config_init() == N_SLAVES
        od = {o.index: o for o in m.slaves[0].od}
        assert {0x1000, 0x1018, 0x1C12, 0x1C13, 0x1600, 0x1A00, 0x6040, 0x6041, 0x6060,
                0x6061, 0x603F, 0x6064, 0x607A, 0x60F4} <= set(od)
        assert od[0x1018].name == b"identity"   # pysoem gives names as bytes
        assert [e.name for e in od[0x1018].entries][1:3] == [b"vendor id", b"product code"]
        sw = od[0x6041]                       # a variable: no entries, its own attributes
        assert (sw.data_type, sw.bit_length) == (pysoem.ECT_UNSIGNED16, 16)
        assert sw.obj_access & 0x80 and not sw.obj_access & 0x48   # TxPDO-mappable, read only
        target = od[0x607A]
        assert (target.data_type, target.obj_access & 0x48) == (pysoem.ECT_INTEGER32, 0x48)
