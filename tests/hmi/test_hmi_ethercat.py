"""The HMI over EtherCAT: the same window on ``--bus soem`` against the virtual EtherCAT
cell (6 CiA 402 drives and the I/O slave, in its own process on a veth pair), through
the real pysoem master in the motion process. An operator powers on, jogs J1 from the
Joint jog page (the position comes back over the bus), forces an output the I/O
terminal then carries, and opens the hardwired E-stop chain: the robot latches in
E-stop, the header says so, Reset is refused until the chain is closed again."""

from __future__ import annotations

from PySide6.QtCore import Qt

from tests.fieldbus.test_soem_vcell import _cell_dir
from tests.hmi.conftest import make_hmi
from tests.hmi.test_jog_joint import LEFT, press_until
from tests.vcell.conftest import vcell, veth  # noqa: F401  (fixtures)


def test_jog_io_and_the_estop_chain_over_ethercat(qtbot, tmp_path, vcell):  # noqa: F811
    # The 150 ms lost-frame window the Python slave needs on a loaded test machine.
    (tmp_path / "cell").mkdir()
    _cell_dir(tmp_path / "cell", vcell.ifname)
    gen = make_hmi(qtbot, tmp_path, bus="soem", ifname=vcell.ifname)
    h = next(gen)
    try:
        w = h.window
        assert w.header.connection.text().startswith("EtherCAT")
        assert "E-stop chain closed" in w.header.safety_inputs.text()
        h.power_on()

        # Jog J1+ from the page: the drives' actual position, read over the bus, follows.
        page = h.page("jog-joint")
        plus = page.buttons[(1, 1)]
        start = h.status.joints_deg[0]
        press_until(h, page, plus, lambda: h.status.joints_deg[0] > start + 0.5, "J1 moved")
        h.qtbot.mouseRelease(plus, LEFT)
        h.wait_status(lambda s: not s.moving, 10, "the jog to stop")
        assert h.status.joints_deg[0] > start + 0.5
        assert all(abs(q) < 1e-3 for q in h.status.joints_deg[1:])

        # Force DO2 on the I/O page: the I/O terminal's outputs carry it.
        io = h.page("io")
        h.qtbot.mouseClick(io.out_buttons[1], Qt.MouseButton.LeftButton)
        h.wait_status(lambda s: s.output_on(2), 5, "DO2 on")
        h.wait(lambda: vcell.client.get_outputs() & 0b10 != 0, 5, "DO2 on the terminal")

        # The hardwired E-stop chain opens (DI1 off): latched like the button.
        vcell.client.set_di(0, False)
        h.wait_status(lambda s: s.estop_latched, 5, "the E-stop latch")
        h.wait(lambda: "E-stop chain OPEN" in w.header.safety_inputs.text(), 3, "the header")
        assert w.header.safety_inputs.level == "error"
        h.wait(lambda: not w.safety.reset.isEnabled() or "chain" in w.safety.reset.toolTip(),
               3, "Reset refused while the chain is open")
        vcell.client.set_di(0, True)
        h.wait_status(lambda s: s.estop_chain == "closed", 5, "the chain closed")
        h.wait(w.safety.reset.isEnabled, 10, "Reset allowed")
        h.qtbot.mouseClick(w.safety.reset, Qt.MouseButton.LeftButton)
        h.wait_status(lambda s: not s.estop_latched, 10, "reset")
        assert not h.status.moving and not h.status.powered     # a reset never moves
    finally:
        gen.close()
