"""The Settings page's Backup box (back up, restore, refusals) and the Program page's
autosave and recovery after an abnormal exit, on the real window and motion process."""

from __future__ import annotations

import dataclasses
import json
import tarfile
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from er50hmi.hmi import recovery
from er50hmi.hmi.recovery import RecoveryKeeper
from er50hmi.motion.status import GroupState
from er50hmi.program.executor import RunState
from tests.hmi.conftest import Hmi, make_hmi

PROGRAM = "pick_and_place.txt"


def _wait_done(hmi: Hmi, box: Any) -> None:
    hmi.wait(lambda: not box.busy and box.last_result is not None, 10.0, "the backup box")


def test_back_up_and_restore_from_the_settings_page(hmi: Hmi, tmp_path: Path) -> None:
    box = hmi.page("settings").backup_box
    prog = hmi.programs / PROGRAM
    original = prog.read_text(encoding="utf-8")
    (hmi.cell_dir / "frames.toml").write_text("format = 1\n# end of frames.toml\n")
    hmi.ctx.settings.setValue("backup_test/value", "in the backup")
    archive = tmp_path / "cell-backup.tar.gz"
    suggested: list[str] = []
    box.choose_backup_file = lambda s: suggested.append(s) or str(archive)
    box.backup_button.click()
    _wait_done(hmi, box)
    assert suggested and suggested[0].endswith(".tar.gz")
    assert "Backed up" in box.result.text() and str(archive) in box.result.text()
    with tarfile.open(archive) as tar:
        names = tar.getnames()
    assert "manifest.json" in names and f"programs/{PROGRAM}" in names
    assert "cell/frames.toml" in names

    prog.write_text("MoveJ home;\n", encoding="utf-8")
    hmi.ctx.settings.setValue("backup_test/value", "after the backup")
    box.last_result = None
    box.choose_restore_file = lambda _start: str(archive)
    asked: list[str] = []
    box.confirm = lambda text: asked.append(text) or True
    box.restore_button.click()
    _wait_done(hmi, box)
    assert asked and str(archive) in asked[0]
    assert prog.read_text(encoding="utf-8") == original
    shown = box.result.text()
    assert f"programs/{PROGRAM}" in shown and "Restart er50hmi" in shown
    assert "pre-restore" in shown
    # The window's own settings (hmi.ini) are the restored ones, not overwritten by it.
    assert hmi.ctx.settings.value("backup_test/value") == "in the backup"

    # A refused archive: the reason is shown and nothing changes.
    bad = tmp_path / "bad.tar.gz"
    bad.write_bytes(archive.read_bytes()[:100])
    prog.write_text("mine\n", encoding="utf-8")
    box.last_result = None
    box.restore(str(bad))
    _wait_done(hmi, box)
    assert "damaged" in box.result.text() and str(bad) in box.result.text()
    assert prog.read_text(encoding="utf-8") == "mine\n"

    # Cancelled dialogs do nothing.
    box.last_result = None
    box.choose_restore_file = lambda _start: None
    box.restore_button.click()
    assert box.last_result is None


def test_backup_is_refused_while_moving_or_running_and_says_why(hmi: Hmi) -> None:
    box = hmi.page("settings").backup_box
    assert box.backup_button.isEnabled() and box.restore_button.isEnabled()
    moving = dataclasses.replace(hmi.status, group_state=GroupState.MOVING)
    assert "moves" in box.refusal(moving)
    hmi.ctx.hub.executor_status.emit(SimpleNamespace(state=RunState.RUNNING))
    assert not box.restore_button.isEnabled() and not box.backup_button.isEnabled()
    assert "program runs" in box.restore_button.toolTip()
    hmi.ctx.hub.executor_status.emit(None)
    assert box.restore_button.isEnabled()


@pytest.fixture
def fast_autosave(qtbot: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Hmi]:
    monkeypatch.setattr(recovery, "AUTOSAVE_INTERVAL_MS", 50)
    yield from make_hmi(qtbot, tmp_path)


def test_autosave_and_the_offer_after_an_abnormal_exit(
        fast_autosave: Hmi, monkeypatch: pytest.MonkeyPatch) -> None:
    h = fast_autosave
    page = h.page("program")
    doc = page.open_program(PROGRAM)
    assert doc is not None
    on_disk = (h.programs / PROGRAM).read_bytes()
    edited = doc.text() + "\n// edited, never saved\n"
    assert doc.set_text(edited) == "" and doc.modified
    rec = h.cell_dir / "recovery" / f"{PROGRAM}.recovery.json"
    h.wait(rec.exists, 5.0, "the autosave")
    data = json.loads(rec.read_text(encoding="utf-8"))
    assert data["program"] == PROGRAM and data["text"] == edited
    assert (h.programs / PROGRAM).read_bytes() == on_disk   # autosave never saves

    # An abnormal exit: the window is not closed; a new Program page starts on the same
    # cell folder and finds the leftover.
    offers: list[list[Any]] = []
    monkeypatch.setattr(RecoveryKeeper, "ask_restore",
                        lambda self, entries: offers.append(entries) or True)
    from er50hmi.hmi.pages.program import ProgramPage

    page2 = ProgramPage(h.ctx)
    try:
        h.wait(lambda: bool(page2.recovery.restored), 5.0, "the recovery offer")
        assert [e.program for e in offers[0]] == [PROGRAM]
        assert offers[0][0].saved_at.year >= 2024
        doc2 = next(t.doc for t in page2.tab_list() if t.doc.name == PROGRAM)
        assert doc2.text() == edited and doc2.modified      # unsaved changes, not saved
        assert (h.programs / PROGRAM).read_bytes() == on_disk
        assert PROGRAM in page2.last_message

        # A clean save removes the recovery file.
        assert doc2.save() == ""
        h.wait(lambda: not rec.exists(), 5.0, "the recovery file to go after the save")
    finally:
        page2.shutdown()
        page2.deleteLater()


def test_a_declined_offer_deletes_the_leftovers(fast_autosave: Hmi,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    h = fast_autosave
    folder = h.cell_dir / "recovery"
    path = recovery.write_entry(folder, PROGRAM, str(h.programs), "MoveJ lost;\n")
    other = recovery.write_entry(folder, "x.txt", str(h.programs / "elsewhere"), "x\n")
    monkeypatch.setattr(RecoveryKeeper, "ask_restore", lambda self, entries: False)
    from er50hmi.hmi.pages.program import ProgramPage

    page2 = ProgramPage(h.ctx)
    try:
        h.wait(lambda: not path.exists(), 5.0, "the declined leftover to go")
        assert [e.program for e in page2.recovery.offered] == [PROGRAM]
        assert other.exists()      # another programs folder's: left for that folder
        assert (h.programs / PROGRAM).read_text(encoding="utf-8") != "MoveJ lost;\n"
    finally:
        page2.shutdown()
        page2.deleteLater()
