"""Reset after a lost EtherCAT bus re-initialises it and never moves the robot; the
bus's own diagnostics (CoE emergencies, AL codes) reach the event list. Through the
motion process and the real pysoem master against the virtual cell."""

from __future__ import annotations

import time
from pathlib import Path

from tests.fieldbus.test_soem_vcell import VCell, _cell_dir, vcell  # noqa: F401
from tests.vcell.conftest import veth  # noqa: F401  (the fixture vcell uses)


def test_reset_after_a_lost_link_brings_the_bus_back_without_motion(
        vcell: VCell, tmp_path: Path) -> None:  # noqa: F811
    from er50hmi.app import CellChoice, plan_cell
    from er50hmi.motion import commands as c
    from er50hmi.motion.status import ErrorKind, EventCode, GroupState, ReplyKind

    plan = plan_cell(CellChoice(bus="soem", cell_dir=_cell_dir(tmp_path, vcell.ifname)))
    with plan.cell(transport="process", mode=c.OperatingMode.AUTOMATIC) as cell:
        assert cell.call(c.Power(on=True), 10.0).kind is ReplyKind.DONE
        with vcell.client() as vc:
            # A drive fault's CoE emergency comes as a bus event, with its code.
            vc.drive_fault(2, 0x5400)
            st = cell.wait_until(lambda s: s.group_state is GroupState.ERROR_STOP, 5.0)
            assert st is not None and st.error_kind is ErrorKind.DRIVE_FAULT
            deadline = time.monotonic() + 5.0
            bus_events: list[str] = []
            while time.monotonic() < deadline and not any("5400" in t for t in bus_events):
                bus_events += [e.message for e in cell.events() if e.code is EventCode.BUS]
                cell.keep_alive(0.05)
            assert any("5400" in t for t in bus_events), bus_events
            vc.clear_drive_fault(2)
            assert cell.call(c.Reset(), 10.0).kind is ReplyKind.DONE

            # The link drops: error stop; it comes back; Reset brings the bus up again.
            assert cell.call(c.Power(on=True), 10.0).kind is ReplyKind.DONE
            before = cell.status().joints_deg
            vc.link(False)
            st = cell.wait_until(lambda s: s.group_state is GroupState.ERROR_STOP, 5.0)
            assert st is not None and st.error_kind is ErrorKind.COMM_LOSS
            r = cell.call(c.Reset(), 10.0)
            assert r.kind is ReplyKind.FAILED                 # still no link: refused
            vc.link(True)
            r = cell.call(c.Reset(), 15.0)
            assert r.kind is ReplyKind.DONE, r.reason
            st = cell.wait_until(lambda s: s.group_state is not GroupState.ERROR_STOP, 5.0)
            assert st is not None and not st.powered and not st.moving
            cell.keep_alive(0.3)
            st = cell.status()
            assert max(abs(a - b) for a, b in zip(st.joints_deg, before, strict=True)) < 1e-3
            # And it runs again: power on over the re-initialised bus.
            assert cell.call(c.Power(on=True), 10.0).kind is ReplyKind.DONE
