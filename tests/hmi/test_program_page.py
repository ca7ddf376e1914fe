"""The Program page: diagnostics, runs from the GUI, the file manager, the hub.

Real widgets, the real motion process of the simulated cell, real files in the
test's programs folder. Dialogs are the page's small methods, replaced here by
scripted answers.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from PySide6.QtCore import QEvent, Qt
from PySide6.QtGui import QHelpEvent, QTextCursor
from PySide6.QtWidgets import QApplication, QToolTip

from er50hmi.hmi.document import ProgramDocument
from er50hmi.motion import commands as c
from er50hmi.program.executor import RunState

START_Q = (0.0, 20.0, -20.0, 0.0, 60.0, 0.0)


class Dialogs:
    """Scripted answers for the page's dialogs, and what it said."""

    def __init__(self, page: Any) -> None:
        self.names: list[str | None] = []
        self.confirms: list[bool] = []
        self.unsaved: list[str] = []
        self.messages: list[str] = []
        self.asked: list[str] = []
        page.ask_name = self._name
        page.confirm = self._confirm
        page.ask_unsaved = self._unsaved
        page.ask_open = lambda names: self._name("open", "", "")
        page.show_message = lambda text, error=True: (self.messages.append(text),
                                                      page._say(text))

    def _name(self, title: str, label: str, text: str = "") -> str | None:
        self.asked.append(f"name:{title}")
        return self.names.pop(0)

    def _confirm(self, title: str, text: str) -> bool:
        self.asked.append(f"confirm:{text}")
        return self.confirms.pop(0)

    def _unsaved(self, name: str) -> str:
        self.asked.append(f"unsaved:{name}")
        return self.unsaved.pop(0)


def _page(hmi: Any) -> tuple[Any, Dialogs]:
    page = hmi.page("program")
    return page, Dialogs(page)


def _new(hmi: Any, page: Any, dialogs: Dialogs, name: str, text: str) -> Any:
    dialogs.names.append(name)
    doc = page.new_program()
    assert doc is not None, dialogs.messages
    doc.set_text(text)
    tab = page.current_tab()
    hmi.wait(lambda: tab.current, 10, "the live compile")
    return tab


def _fmt(v: Any) -> str:
    return ", ".join(f"{x:.4f}" for x in v)


def _run_program(hmi: Any) -> str:
    """MoveJ / Wait / MoveL / MoveJ, a few seconds in all."""
    pose = hmi.ctx.robot.forward_pose(START_Q)
    side = (pose[0], pose[1] + 60.0, pose[2], *pose[3:])
    return (f"MoveJ joints ({_fmt(START_Q)}), 40;\n"       # 1
            "Wait 0.2;\n"                                   # 2
            f"MoveL ({_fmt(side)}), 80;\n"                  # 3
            "Wait 0.2;\n"                                   # 4
            f"MoveJ joints ({_fmt((25.0, *START_Q[1:]))}), 20;\n")   # 5: a second or two


def _click(hmi: Any, button: Any) -> None:
    hmi.wait(lambda: button.isEnabled(), 5, f"{button.text()} enabled ({button.toolTip()})")
    hmi.qtbot.mouseClick(button, Qt.MouseButton.LeftButton)


def _state(page: Any) -> RunState | None:
    return page.runner.last.state if page.runner.last is not None else None


def _until(hmi: Any, page: Any, predicate: Any, timeout_s: float, what: str) -> None:
    """Wait while a program runs. On a loaded machine the GUI thread can starve past
    the 0.5 s client heartbeat, and the controller pauses the motion (as designed): the
    operator resumes it, and so does this helper."""
    end = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}: "
                                 f"{page.runner.last}, {page.last_message!r}")
        st = page.runner.last
        if st is not None and st.state is RunState.PAUSED and "heartbeat" in st.message:
            page.runner.act("resume")
            hmi.qtbot.wait(100)
        hmi.qtbot.wait(10)


def test_broken_program_pane_jump_and_live_underline(hmi) -> None:
    page, dialogs = _page(hmi)
    text = ("MoveJ joints (0, 0, 0, 0, 30, 0), 20;\n"
            "MoveL [P9, P1], 50;\n"
            "Wait 1;\n")
    tab = _new(hmi, page, dialogs, "broken", text)
    ed = tab.editor
    # the live compile underlines the unknown point at its column, with the message
    hmi.wait(lambda: any(u[0] == 2 for u in ed.underlines()), 5, "the underline on line 2")
    line, col0, col1, color = next(u for u in ed.underlines() if u[0] == 2)
    assert (line, col0) == (2, 8) and col1 == 9          # "P9"
    assert color.name() == "#d32f2f"                     # an error's red
    pos = ed.document().findBlockByNumber(1).position() + 7
    found = ed.diagnostics_at(pos)
    assert found and "P9" in found[0].message
    # hovering there shows the message as tooltip
    c0 = QTextCursor(ed.document())
    c0.setPosition(pos + 1)
    at = ed.viewport().mapTo(ed, ed.cursorRect(c0).center())
    QApplication.sendEvent(ed, QHelpEvent(QEvent.Type.ToolTip, at, ed.mapToGlobal(at)))
    assert "P9" in QToolTip.text() and QToolTip.text().startswith("error: ")
    QToolTip.hideText()
    # Compile: the pane lists it with severity and line:col; clicking jumps there
    _click(hmi, page.panel.compile)
    hmi.wait(lambda: "Compile failed" in page.last_message, 5, "the compile's summary")
    item = next(page.problems.topLevelItem(i) for i in range(page.problems.topLevelItemCount())
                if page.problems.topLevelItem(i).text(1).startswith("2:"))
    assert item.text(0) == "error" and item.text(1) == "2:8" and "P9" in item.text(2)
    assert "2 error" in page.problems_title.text()    # P9 and P1
    ed.go_to(3, 1)
    rect = page.problems.visualItemRect(item)
    hmi.qtbot.mouseClick(page.problems.viewport(), Qt.MouseButton.LeftButton,
                         pos=rect.center())
    cur = ed.textCursor()
    assert (cur.blockNumber() + 1, cur.positionInBlock() + 1) == (2, 8)
    # Run is refused with the reason while the program has errors
    hmi.wait(lambda: "errors" in page.panel.run.toolTip(), 2, "Run refused for the errors")
    assert not page.panel.run.isEnabled()
    # a fix typed in the editor: the underline goes after the live compile
    cur.movePosition(cur.MoveOperation.StartOfBlock)
    cur.movePosition(cur.MoveOperation.EndOfBlock, cur.MoveMode.KeepAnchor)
    ed.setTextCursor(cur)
    hmi.qtbot.keyClicks(ed, "Wait 0.5;")
    hmi.wait(lambda: tab.current and not ed.underlines(), 5, "the underline to go")
    assert page.problems.topLevelItemCount() == 0
    assert tab.doc.modified and page.tabs.tabText(page.tabs.currentIndex()).endswith("*")
    # syntax colours from the lexer: the keyword of line 1 is bold, its numbers coloured
    formats = ed.document().findBlockByNumber(0).layout().formats()
    kw = next(f for f in formats if f.start == 0)
    assert kw.length == 5 and kw.format.fontWeight() > 400
    assert any(f.start == 14 and f.format.foreground().color().name() == "#0b7a6a"
               for f in formats)
    # find (case-insensitive by default) and undo / redo from the toolbar
    ed.go_to(1)
    page.show_find()
    page.find_bar.field.setText("wait")
    assert ed.textCursor().selectedText() == "Wait" and ed.cursor_line() == 2
    hmi.qtbot.mouseClick(page.find_bar.next, Qt.MouseButton.LeftButton)
    assert ed.cursor_line() == 3
    page.find_bar.close_bar()
    before = tab.doc.text()
    hmi.qtbot.mouseClick(page.file_buttons["undo"], Qt.MouseButton.LeftButton)
    assert tab.doc.text() != before
    hmi.qtbot.mouseClick(page.file_buttons["redo"], Qt.MouseButton.LeftButton)
    assert tab.doc.text() == before


def test_run_pause_resume_step_breakpoint_and_run_from_in_automatic(hmi) -> None:
    hmi.power_on()
    hmi.set_mode(c.OperatingMode.AUTOMATIC)
    page, dialogs = _page(hmi)
    statuses: list[Any] = []
    hmi.ctx.hub.executor_status.connect(statuses.append)
    tab = _new(hmi, page, dialogs, "auto", _run_program(hmi))
    ed, panel = tab.editor, page.panel
    assert panel.run.text() == "Run"                     # a click in AUTOMATIC
    # a full run: the running line and the status advance, then it finishes
    lines: list[int] = []     # each statement as it starts (the executor's on_step)
    page.runner.stepped.connect(lambda _i, line: lines.append(line))
    shown: list[int] = []     # what the editor highlighted, in order
    highlight = ed.set_running_line
    ed.set_running_line = lambda line, *a, **k: (shown.append(line), highlight(line, *a, **k))
    _click(hmi, panel.run)
    _until(hmi, page, lambda: _state(page) is RunState.IDLE and lines, 30, "the end")
    assert lines == [1, 2, 3, 4, 5]
    # the highlight follows the status as the GUI sees it (a 0.2 s Wait may pass unseen
    # on a loaded machine): in order, the motions included, cleared at the end
    highlighted = [n for n in dict.fromkeys(shown) if n]
    assert highlighted == sorted(highlighted) and {1, 3, 5} <= set(highlighted)
    assert shown[-1] == 0
    ed.set_running_line = highlight
    assert page.runner.last.message == "program finished"
    assert ed.running_line == 0 and not tab.doc.lock_reason
    assert any(s is not None and s.state is RunState.RUNNING for s in statuses)
    # a breakpoint on line 3: the run pauses before it; Resume goes on
    ed.toggle_breakpoint(3)
    assert ed.breakpoints() == (3,)
    _click(hmi, panel.run)
    _until(hmi, page, lambda: _state(page) is RunState.PAUSED
           and "breakpoint" in page.runner.last.message, 20, "the breakpoint")
    assert ed.running_line == 3 and page.runner.last.line == 3
    assert "Paused" in panel.state.text()
    assert tab.doc.lock_reason and tab.doc.insert_at_cursor("Wait 1;") # refused while paused
    _click(hmi, panel.resume)
    # Pause on the path during line 5's MoveJ, then Resume
    ed.toggle_breakpoint(3)
    _until(hmi, page, lambda: ed.running_line == 5 and hmi.status.moving
           and _state(page) is RunState.RUNNING, 20, "line 5 moving")
    _click(hmi, panel.pause)
    hmi.wait(lambda: _state(page) is RunState.PAUSED, 5, "paused")
    hmi.wait_status(lambda s: not s.moving or s.paused, 5, "the robot to stop")
    _click(hmi, panel.resume)
    _until(hmi, page, lambda: _state(page) is RunState.IDLE, 20, "the end after resume")
    # Step: one statement, then paused before the next
    _click(hmi, panel.step)
    _until(hmi, page, lambda: _state(page) is RunState.PAUSED
           and page.runner.last.line == 2, 20, "one step")
    assert page.runner.last.executed == 1
    _click(hmi, panel.stop)
    hmi.wait(lambda: _state(page) is RunState.STOPPED, 5, "stopped")
    _click(hmi, panel.reset)
    hmi.wait(lambda: _state(page) is RunState.IDLE, 5, "reset")
    # Run from cursor: line 4 onwards
    ed.go_to(4)
    _click(hmi, panel.run_from)
    _until(hmi, page, lambda: _state(page) is RunState.IDLE
           and page.runner.last.executed == 2, 20, "run from line 4")
    # the override slider sends SetOverride, shown by the header
    panel.override.setValue(40)
    hmi.wait_status(lambda s: abs(s.override_percent - 40) < 1e-6, 5, "override 40 %")
    # the E-stop during a run: the program ends in Error at its line, Run refused until Reset
    _click(hmi, panel.run)
    hmi.wait_status(lambda s: s.moving, 10, "the run to move")
    hmi.qtbot.mousePress(hmi.window.safety.estop, Qt.MouseButton.LeftButton)
    hmi.qtbot.mouseRelease(hmi.window.safety.estop, Qt.MouseButton.LeftButton)
    hmi.wait(lambda: _state(page) is RunState.ERROR, 10, "the program in Error")
    assert "Error" in panel.state.text() and ed.running_line == page.runner.last.line > 0
    hmi.wait(lambda: not panel.run.isEnabled() and "reset" in panel.run.toolTip(), 3,
             "Run refused until Reset")
    assert not tab.doc.lock_reason                       # editable again


def _hold_until(hmi: Any, page: Any, button: Any, predicate: Any, timeout_s: float,
                what: str) -> int:
    """Press ``button`` and keep it held until ``predicate()``. A loaded machine can
    stall the GUI thread past the 0.1 s lease, which pauses the program as a release
    would: then the operator presses again, and so does this helper. Returns the
    number of presses; the button is left held."""
    presses = 1
    hmi.qtbot.mousePress(button, Qt.MouseButton.LeftButton)
    end = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError(f"timed out waiting for {what}: {page.runner.last}, "
                                 f"{page.last_message!r}")
        msg = page.runner.last.message if page.runner.last is not None else ""
        if _state(page) is RunState.PAUSED and ("hold-to-run released" in msg
                                                 or "heartbeat" in msg):
            hmi.qtbot.mouseRelease(button, Qt.MouseButton.LeftButton)
            hmi.qtbot.wait(50)
            hmi.qtbot.mousePress(button, Qt.MouseButton.LeftButton)
            presses += 1
            hmi.qtbot.wait(150)
        hmi.qtbot.wait(10)
    return presses


def test_manual_run_is_hold_to_run_and_release_pauses(hmi) -> None:
    hmi.power_on()
    page, dialogs = _page(hmi)
    src = ("MoveJ joints (0, 0, 0, 0, 30, 0), 30;\n"
           "MoveJ joints (25, 0, 0, 0, 30, 0), 15;\n"
           "Wait 0.1;\n")
    tab = _new(hmi, page, dialogs, "manual", src)
    run = page.panel.run
    assert run.text() == "Run (hold)"
    hmi.wait(lambda: run.isEnabled(), 5, f"Run enabled ({run.toolTip()})")
    _hold_until(hmi, page, run, lambda: tab.editor.running_line == 2
                and hmi.status.joints_deg[0] > 2.0, 30, "line 2 moving")
    assert run.holding and hmi.controller.holding
    hmi.qtbot.mouseRelease(run, Qt.MouseButton.LeftButton)
    hmi.wait(lambda: _state(page) is RunState.PAUSED, 5, "the release to pause it")
    st = hmi.wait_status(lambda s: not s.moving or s.paused, 5, "the robot to stop")
    assert "hold-to-run released" in page.runner.last.message
    assert tab.editor.running_line == 2                  # paused on line 2, amber
    hmi.settle(0.3)
    j1 = hmi.status.joints_deg[0]
    assert 0.0 < st.joints_deg[0] <= j1 < 25.0
    hmi.settle(0.3)
    assert abs(hmi.status.joints_deg[0] - j1) < 0.01     # stays paused on its path
    # held again: it resumes on the path and finishes while held
    _hold_until(hmi, page, run, lambda: _state(page) is RunState.IDLE, 40, "the end")
    hmi.qtbot.mouseRelease(run, Qt.MouseButton.LeftButton)
    assert page.runner.last.message == "program finished"
    assert abs(hmi.status.joints_deg[0] - 25.0) < 0.01
    assert not hmi.controller.holding


def test_file_manager_names_unsaved_changes_disk_changes(hmi) -> None:
    page, dialogs = _page(hmi)
    folder: Path = hmi.programs
    # names outside the folder are refused with the store's message; nothing is written
    for bad in ("../x", "/tmp/x"):
        dialogs.names.append(bad)
        assert page.new_program() is None
        assert dialogs.messages[-1].startswith(f"program name '{bad}' must not contain")
    assert not (folder.parent / "x.txt").exists()
    # the first start shows the example; open another one from the list
    assert page.current_document.name == "paper_experiment.txt"
    docs: list[Any] = []
    hmi.ctx.hub.program_document_changed.connect(docs.append)
    item = page.files.list.findItems("pick_and_place.txt", Qt.MatchFlag.MatchExactly)[0]
    page.files.list.itemActivated.emit(item)
    doc = page.current_document
    assert doc.name == "pick_and_place.txt" and docs[-1] is doc
    assert isinstance(doc, ProgramDocument)
    # the Teach page's lines go in at the cursor
    page.current_tab().editor.go_to(1)
    hmi.ctx.hub.insert_program_text.emit("Wait 2;")
    assert doc.text().startswith("Wait 2;\n") and doc.modified
    # opening another program keeps this one's edit in its tab (nothing asked, nothing lost)
    dialogs.names.append("movej_tour")
    page.open_dialog()
    assert page.current_document.name == "movej_tour.txt" and docs[-1].name == "movej_tour.txt"
    assert page.close_tab(page.tabs.currentIndex())      # unmodified: closes without asking
    page.tabs.setCurrentWidget(page._tab_of("pick_and_place.txt"))
    assert page.current_document is doc and doc.modified
    assert not [a for a in dialogs.asked if not a.startswith("name:")]   # no prompt
    # closing the tab asks: cancel keeps it, save writes it (atomically: no temp file left)
    dialogs.unsaved.append("cancel")
    assert not page.close_tab(page.tabs.currentIndex())
    assert page.current_document is doc
    dialogs.unsaved.append("save")
    assert page.close_tab(page.tabs.currentIndex())
    disk = (folder / "pick_and_place.txt").read_text(encoding="utf-8")
    assert disk.startswith("Wait 2;\n")
    assert not [p for p in folder.iterdir() if p.name.endswith(".tmp")]
    # the window's close asks too: cancel keeps the window open, nothing lost
    tab = page.current_tab()
    tab.editor.go_to(1)
    hmi.qtbot.keyClicks(tab.editor, "// edited")
    hmi.qtbot.keyClick(tab.editor, Qt.Key.Key_Return)
    assert tab.doc.modified
    dialogs.unsaved.append("cancel")
    assert not page.may_close()
    dialogs.unsaved.append("cancel")
    hmi.window.close()
    assert hmi.window.isVisible() and tab.doc.modified
    # changed on disk: noticed and offered; Reload takes the file's text
    path = folder / tab.doc.name
    path.write_text("Wait 3;\n", encoding="utf-8")
    hmi.wait(lambda: tab.bar.isVisible(), 5, "the changed-on-disk bar")
    assert "changed on disk" in tab.bar.text.text()
    # a save now would overwrite another program's change: asked, and refused here
    dialogs.confirms.append(False)
    assert not page.save_current()
    assert path.read_text(encoding="utf-8") == "Wait 3;\n"
    dialogs.confirms.append(True)    # discard the unsaved edit: asked first
    hmi.qtbot.mouseClick(tab.bar.reload, Qt.MouseButton.LeftButton)
    assert "Discard the unsaved changes" in dialogs.asked[-1]
    assert tab.doc.text() == "Wait 3;\n" and not tab.doc.modified and not tab.bar.isVisible()
    # Save as, Rename (names checked by the store), Delete (asks first)
    dialogs.names.append("copy one")
    assert page.save_as_current()
    assert tab.doc.name == "copy one.txt" and (folder / "copy one.txt").is_file()
    dialogs.names.append("../escape")
    assert not page.rename_current() and "must not contain" in dialogs.messages[-1]
    dialogs.names.append("renamed")
    assert page.rename_current()
    assert (folder / "renamed.txt").is_file() and not (folder / "copy one.txt").exists()
    dialogs.confirms.append(False)
    assert not page.delete_program() and (folder / "renamed.txt").is_file()
    dialogs.confirms.append(True)
    assert page.delete_program() and not (folder / "renamed.txt").exists()
    assert page.tabs.count() == 0 and docs[-1] is None
    assert page.empty.isVisible()
    # the splitter sizes are kept in the settings
    page.split_h.setSizes([220, 500])
    page._save_splitters()
    assert '"h": [220' in str(hmi.ctx.settings.value("program/splitter"))
    page.split_h.setSizes([100, 620])
    page._restore_splitters()
    assert page.split_h.sizes()[0] == 220
