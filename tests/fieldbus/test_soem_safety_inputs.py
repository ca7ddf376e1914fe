"""The enabling device and the mode key switch wired to the I/O terminal of the virtual
EtherCAT cell, mapped in cell.toml: through the real master and the motion process,
MANUAL motion needs the enabling device in its middle position, panic stops, and the
mode follows the key (a SetMode is refused)."""

from __future__ import annotations

from pathlib import Path

from tests.fieldbus.test_soem_vcell import VCell, _cell_dir, vcell  # noqa: F401
from tests.vcell.conftest import veth  # noqa: F401  (the fixture vcell uses)


def _wired(tmp_path: Path, ifname: str) -> str:
    folder = _cell_dir(tmp_path, ifname)
    toml = Path(folder) / "cell.toml"
    text = toml.read_text()
    text = (text.replace("# enabling_device = ...   (not mapped)", "enabling_device = 2")
            .replace("# enabling_panic = ...   (not mapped)", "enabling_panic = 3")
            .replace("# mode_key = ...   (not mapped)", "mode_key = 4"))
    assert "enabling_device = 2" in text and "mode_key = 4" in text
    toml.write_text(text)
    return folder


def test_enabling_device_and_mode_key_over_ethercat(vcell: VCell, tmp_path: Path) -> None:  # noqa: F811
    from er50hmi.app import CellChoice, plan_cell
    from er50hmi.motion import commands as c
    from er50hmi.motion.status import GroupState, ReplyKind

    plan = plan_cell(CellChoice(bus="soem", cell_dir=_wired(tmp_path, vcell.ifname)))
    with vcell.client() as vc, plan.cell(transport="process") as cell:
        st = cell.wait_until(lambda s: s.enabling_device != "", 5.0)
        assert st is not None and st.enabling_device == "released" and st.mode_key == "MANUAL"
        assert st.mode is c.OperatingMode.MANUAL
        # The key decides the mode: SetMode is refused.
        r = cell.call(c.SetMode(mode=c.OperatingMode.AUTOMATIC), 5.0)
        assert r.kind is ReplyKind.REJECTED and "key" in r.reason
        assert cell.call(c.Power(on=True), 10.0).kind is ReplyKind.DONE
        # Released: a MANUAL jog is refused, whatever the hold-to-run control says.
        cell.hold_to_run(True)
        r = cell.call(c.JogJoint(axis=1, direction=1), 5.0)
        assert r.kind is ReplyKind.REJECTED and "middle position" in r.reason
        # Middle position (DI2 on): the jog runs; panic (DI3 on, DI2 off): it stops.
        vc.set_di(1, True)
        cell.wait_until(lambda s: s.enabling_device == "middle", 5.0)
        cell.send(c.JogJoint(axis=1, direction=1))
        assert cell.wait_until(lambda s: s.moving, 5.0) is not None
        vc.set_di(1, False)
        vc.set_di(2, True)
        st = cell.wait_until(lambda s: s.enabling_device == "panic" and not s.moving
                             and s.group_state is not GroupState.MOVING, 5.0)
        assert st is not None and st.enabling_device == "panic"
        cell.hold_to_run(False)
        vc.set_di(2, False)
        # The key turned to AUTOMATIC (DI4 on) at standstill: the mode follows it.
        cell.wait_until(lambda s: not s.moving, 5.0)
        vc.set_di(3, True)
        st = cell.wait_until(lambda s: s.mode is c.OperatingMode.AUTOMATIC, 5.0)
        assert st is not None and st.mode_key == "AUTOMATIC"
