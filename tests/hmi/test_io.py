"""The I/O page and the header's safety inputs: an operator forces an output in
MANUAL (refused in AUTOMATIC, the tooltip says why), switches a simulated input and
sees the lights follow the controller's status; the configured names and safety
roles are shown; the header shows the safety inputs where the cell maps them."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

from PySide6.QtCore import Qt

from er50hmi.cellconfig import IoSpec
from er50hmi.hmi.pages.io import io_names
from er50hmi.motion import commands as c


def test_force_an_output_in_manual_only_and_switch_a_simulated_input(hmi):
    page = hmi.page("io")
    assert hmi.window.current_page is page
    force = page.out_buttons[2]
    hmi.wait(force.isEnabled, 5, "forcing enabled in MANUAL")
    assert "DO3" in page.out_lamps[2].text() and page.out_lamps[2].level == "off"

    hmi.qtbot.mouseClick(force, Qt.MouseButton.LeftButton)
    hmi.wait_status(lambda s: s.output_on(3), 5, "DO3 on")
    hmi.wait(lambda: page.out_lamps[2].level == "ok", 2, "the DO3 light")
    assert hmi.status.digital_out == 0b100                 # only DO3
    assert force.text() == "Switch off"
    hmi.qtbot.mouseClick(force, Qt.MouseButton.LeftButton)
    hmi.wait_status(lambda s: not s.output_on(3), 5, "DO3 off")

    # A sensor on the simulated cell: DI5 switched on, its light follows.
    sim = page.in_buttons[4]
    hmi.qtbot.mouseClick(sim, Qt.MouseButton.LeftButton)
    hmi.wait_status(lambda s: s.input_on(5), 5, "DI5 on")
    hmi.wait(lambda: page.in_lamps[4].level == "ok", 2, "the DI5 light")
    assert hmi.status.digital_in == 0b10000

    # AUTOMATIC: the program sets outputs; the operator's buttons say so.
    hmi.set_mode(c.OperatingMode.AUTOMATIC)
    hmi.wait(lambda: not force.isEnabled(), 5, "forcing disabled in AUTOMATIC")
    assert "MANUAL" in force.toolTip()
    hmi.controller.send(c.SetOutput(channel=1, on=True))   # refused by the core too
    hmi.settle(0.3)
    assert not hmi.status.output_on(1)


def test_names_and_safety_roles_come_from_the_cell_configuration():
    ins = tuple(f"sensor {i}" for i in range(1, 17))
    outs = tuple(f"valve {i}" for i in range(1, 17))
    io = IoSpec(slave=7, inputs=ins, outputs=outs, estop_chain=1, enabling_device=(2, 3),
                mode_key=4)
    names_in, names_out, roles = io_names(SimpleNamespace(bus_config=SimpleNamespace(io=io)))
    assert names_in == ins and names_out == outs
    assert roles == {1: "estop_chain", 2: "enabling_device", 3: "enabling_device",
                     4: "mode_key"}
    # The simulated cell (no configuration): DI<n> / DO<n>, no safety inputs.
    names_in, names_out, roles = io_names(SimpleNamespace(bus_config=None))
    assert names_in[0] == "DI1" and names_out[15] == "DO16" and roles == {}


def test_header_shows_the_safety_inputs_where_mapped(hmi):
    header = hmi.window.header
    assert not header.safety_inputs.isVisible()            # the simulated cell maps none
    st = dataclasses.replace(hmi.status, estop_chain="open", enabling_device="middle",
                             mode_key="MANUAL")
    header._on_status(st)
    text = header.safety_inputs.text()
    assert header.safety_inputs.isVisible() and header.safety_inputs.level == "error"
    assert "E-stop chain OPEN" in text and "Enabling middle" in text and "Key MANUAL" in text
    header._on_status(dataclasses.replace(st, estop_chain="closed", enabling_device="released"))
    assert header.safety_inputs.level == "warn"
    header._on_status(dataclasses.replace(st, estop_chain="closed"))
    assert header.safety_inputs.level == "ok"


def test_a_program_waits_for_an_input_switched_on_the_io_page(hmi):
    """Run from the Program page in AUTOMATIC: SetDO shows on the I/O page, the program
    waits at WaitDI until the operator switches the simulated input, then finishes."""
    from er50hmi.program.executor import RunState
    from tests.hmi.test_program_page import _click, _new, _page, _state, _until

    hmi.power_on()
    hmi.set_mode(c.OperatingMode.AUTOMATIC)
    page, dialogs = _page(hmi)
    _new(hmi, page, dialogs, "io", "SetDO 4, on;\nWaitDI 6, on, 30;\nSetDO 5, on;\n")
    _click(hmi, page.panel.run)
    _until(hmi, page, lambda: page.runner.last is not None and page.runner.last.line == 2
           and hmi.status.output_on(4), 10, "waiting at WaitDI with DO4 on")
    hmi.settle(0.3)
    assert _state(page) is RunState.RUNNING and not hmi.status.output_on(5)
    assert "WaitDI 6, on, 30" in page.panel.statement.text()
    io = hmi.page("io")
    hmi.qtbot.mouseClick(io.in_buttons[5], Qt.MouseButton.LeftButton)
    _until(hmi, page, lambda: _state(page) is RunState.IDLE, 10, "the end")
    assert hmi.status.output_on(5) and page.runner.last.message == "program finished"
    assert io.out_lamps[3].level == "ok" and io.out_lamps[4].level == "ok"
