"""The Settings page: the language switches at once, jog keys (capture, conflicts), the
programs folder, the read-only facts; everything survives a restart."""

from __future__ import annotations

import json

from PySide6.QtCore import Qt

from tests.hmi.conftest import make_hmi


def _key_editor(h, page, row):
    """Open the key cell of ``row`` for editing, as a double-click does; the editor."""
    table = page.keys_table
    index = table.model().index(row, 2)
    table.setCurrentIndex(index)
    table.edit(index)
    h.wait(lambda: table.indexWidget(index) is not None or table.focusWidget() is not table,
           2, "the key editor")
    from er50hmi.hmi.pages.settings import KeyCaptureEdit

    eds = table.findChildren(KeyCaptureEdit)
    assert eds, "no key editor opened"
    return eds[-1]


def test_language_keys_and_folder_persist_across_a_restart(qtbot, tmp_path):
    from er50hmi.hmi.pages.settings import JOG_ACTIONS

    gen = make_hmi(qtbot, tmp_path, page="settings")
    h = next(gen)
    try:
        page = h.page("settings")
        w = h.window
        # The read-only facts.
        assert page.cell_values["model"].text() == h.ctx.plan.robot.model.name
        assert page.cell_values["period"].text() == "2 ms"
        assert page.cell_values["cell_dir"].text() == str(h.cell_dir)
        assert page.cell_values["robot_file"].text().endswith("er50.toml")
        assert page.bus.currentData() == "sim" and page.bus.isEnabled()
        assert "EtherCAT" in page.bus.itemText(1)
        assert "cell.toml" in page.bus_note.text() and "Now: the simulated cell" in \
            page.bus_note.text()
        assert page.mastering_box is None        # mastering is for an EtherCAT cell

        # Chinese from the combo (keyboard, as an operator would): at once, everywhere.
        changed = []
        h.ctx.hub.settings_changed.connect(changed.append)
        page.language.setFocus()
        qtbot.keyClick(page.language, Qt.Key.Key_Down)
        h.wait(lambda: w.nav.item(0).text() == "示教", 3, "the nav in Chinese")
        assert w.safety.estop.text() == "急停"
        assert page.language_box.title() == "语言"
        assert w.header.mode.currentText() == "手动"
        assert w.windowTitle().startswith("er50hmi — 埃夫特")
        assert [w.nav.item(i).text() for i in range(w.nav.count())][-2:] == ["设置", "事件"]
        assert "language" in changed and h.ctx.lang == "zh_CN"

        # A key for J1+, from the capture editor; the same key for J1- is refused.
        j1p, j1m = JOG_ACTIONS.index("J1+"), JOG_ACTIONS.index("J1-")
        ed = _key_editor(h, page, j1p)
        qtbot.keyClick(ed, Qt.Key.Key_Q)
        h.wait(lambda: page.keys_table.item(j1p, 2).text() == "Q", 2, "Q shown for J1+")
        assert json.loads(h.ctx.settings.value("jog/keys")) == {"J1+": "Q"}
        assert "jog/keys" in changed
        ed = _key_editor(h, page, j1m)
        qtbot.keyClick(ed, Qt.Key.Key_Q)
        h.wait(lambda: not page.keys_message.isHidden(), 2, "the conflict message")
        assert "J1+" in page.keys_message.text() and "已是" in page.keys_message.text()
        assert page.keys_table.item(j1m, 2).text() == "（无）"
        assert page.assign_key("J2-", "F12") != ""          # the E-stop key is reserved
        assert page.assign_key("J2-", "Space") != ""
        assert page.assign_key("Rz+", "Left") == ""
        assert json.loads(h.ctx.settings.value("jog/keys")) == {"J1+": "Q", "Rz+": "Left"}

        # Back to English, at once.
        qtbot.keyClick(page.language, Qt.Key.Key_Up)
        h.wait(lambda: w.nav.item(0).text() == "Teach", 3, "the nav in English")
        assert w.safety.estop.text() == "EMERGENCY\nSTOP"
        assert page.language_box.title() == "Language"
        assert page.keys_table.item(j1m, 2).text() == "(none)"

        # The programs folder: refused when missing or a file; kept for the next start.
        missing = tmp_path / "nope"
        assert "does not exist" in page.set_programs_dir(str(missing))
        assert "Folder not changed" in page.programs_note.text()
        a_file = tmp_path / "file.txt"
        a_file.write_text("x")
        assert "not a folder" in page.set_programs_dir(str(a_file))
        good = tmp_path / "other-programs"
        good.mkdir()
        page.choose_folder = lambda start: str(good)
        qtbot.mouseClick(page.programs_choose, Qt.MouseButton.LeftButton)
        assert h.ctx.settings.value("programs_dir") == str(good.resolve())
        assert page.programs_edit.text() == str(good.resolve())
        assert "programs_dir" in changed
        assert h.ctx.store.folder == h.programs      # not swapped under the open programs
        # The folder in use came from the command line (--dir): the page says so.
        assert "--dir" in page.programs_note.text()
        qtbot.keyClick(page.language, Qt.Key.Key_Down)   # Chinese for the next start
        h.wait(lambda: w.nav.item(0).text() == "示教", 3, "Chinese again")
    finally:
        gen.close()

    # Restart on the same cell folder with no --lang and no --dir, with --bus (the window
    # alone: the settings are read before the motion process starts): everything is back.
    from er50hmi.app import CellChoice
    from er50hmi.hmi.main import HmiOptions, build

    _app, window, ctx = build(HmiOptions(choice=CellChoice(cell_dir=str(h.cell_dir)),
                                         page="settings", bus_from_command_line=True))
    try:
        window.show()
        qtbot.waitExposed(window)
        page = window.pages["settings"]
        assert ctx.lang == "zh_CN" and window.nav.item(0).text() == "示教"
        assert window.safety.estop.text() == "急停"
        assert page.language.currentData() == "zh_CN"
        assert page.jog_keys == {"J1+": "Q", "Rz+": "Left"}
        assert page.keys_table.item(JOG_ACTIONS.index("Rz+"), 2).text() != "（无）"
        assert ctx.store.folder.resolve() == good.resolve()
        assert page.programs_note.text() == "当前正在使用。"
        # --bus on the command line: shown, not changeable here, and saying why.
        assert not page.bus.isEnabled() and "--bus" in page.bus.toolTip()
        assert page.bus.currentText() == "仿真工作站 (sim)"
    finally:
        window.confirm_close = lambda: True
        window.close()
        ctx.controller.shutdown()
        window.deleteLater()
        from er50hmi.hmi import i18n

        i18n.install("en")


def test_bus_choice_is_saved_to_cell_toml_for_the_next_start(hmi):
    import tomllib

    from er50hmi.app import cell_defaults

    page = hmi.page("settings")
    box = page.bus_box
    box.bus.setCurrentIndex(box.bus.findData("soem"))
    assert box.ifname.isEnabled()
    box.ifname.setText("nonexistent9")
    why = box.save_choice()
    assert "no network interface 'nonexistent9'" in why and why in box.note.text()
    assert not (hmi.cell_dir / "cell.toml").exists()          # nothing written
    box.ifname.setText("lo")
    hmi.qtbot.mouseClick(box.save, Qt.MouseButton.LeftButton)
    assert "Saved" in box.note.text()
    doc = tomllib.loads((hmi.cell_dir / "cell.toml").read_text())
    assert doc["bus"] == "soem" and doc["ifname"] == "lo"
    defaults = cell_defaults(str(hmi.cell_dir))
    assert defaults.bus == "soem" and defaults.ifname == "lo"   # what the next start uses
    # Back to the simulated cell: the previous file is kept as the backup.
    box.bus.setCurrentIndex(box.bus.findData("sim"))
    assert box.save_choice() == ""
    assert cell_defaults(str(hmi.cell_dir)).bus == "sim"
    assert tomllib.loads((hmi.cell_dir / "cell.toml.bak").read_text())["bus"] == "soem"
    # A broken cell.toml is never overwritten: the error names the file.
    (hmi.cell_dir / "cell.toml").write_text("bus = [\n")
    why = box.save_choice()
    assert "cell.toml" in why and (hmi.cell_dir / "cell.toml").read_text() == "bus = [\n"


def test_mastering_records_the_offsets_at_the_zero_marks(hmi, qtbot):
    """On an EtherCAT cell's plan (here beside the simulated cell, which gives the
    joints): refused while moving, recorded at standstill, the old file kept."""
    import dataclasses

    from er50hmi.cellconfig import default_config, load_cell_config
    from er50hmi.hmi.cellbus import MasteringBox
    from er50hmi.motion import commands as c

    m = hmi.ctx.robot.model
    cfg = default_config(m.gear_ratio, m.encoder_counts_per_rev, ifname="lo")
    ctx = dataclasses.replace(hmi.ctx, plan=dataclasses.replace(hmi.ctx.plan, bus_config=cfg))
    box = MasteringBox(ctx)
    qtbot.addWidget(box)
    assert "J1 0" in box.offsets.text()
    hmi.wait(box.record.isEnabled, 5, "mastering allowed powered off")
    hmi.set_mode(c.OperatingMode.AUTOMATIC)
    hmi.power_on()
    hmi.controller.send(c.MoveJ(joints_deg=(10, 0, 0, 0, 20, 0), speed_percent=10))
    hmi.wait_status(lambda s: s.moving, 5, "moving")
    hmi.wait(lambda: not box.record.isEnabled(), 3, "mastering refused while moving")
    assert "moving" in box.record.toolTip()
    hmi.wait_status(lambda s: not s.moving, 30, "the move to end")
    hmi.wait(box.record.isEnabled, 3, "mastering allowed at standstill")
    asked: list[str] = []
    box.confirm = lambda text: asked.append(text) or True
    hmi.qtbot.mouseClick(box.record, Qt.MouseButton.LeftButton)
    assert asked and "zero mark" in asked[0]
    assert "J1: offset none ->" in box.result.text() and "Reconnect" in box.result.text()
    saved = load_cell_config(hmi.cell_dir, m.gear_ratio, m.encoder_counts_per_rev)
    expected = round(10.0 * cfg.axes[0].counts_per_deg) * cfg.axes[0].direction
    # Where J1 stands (the actual joint, to 0.001 deg), in counts.
    assert saved is not None
    assert abs(saved.offsets[0] - expected) <= 0.001 * cfg.axes[0].counts_per_deg
    assert saved.offsets[1] == 0
    # Recorded again: the first file becomes the backup.
    box.record_now()
    assert (hmi.cell_dir / "cell.toml.bak").exists()
