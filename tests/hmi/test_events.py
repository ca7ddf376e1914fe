"""The Event list: refusals appear with their reason, the filters hide what is not
wanted, copy/export give what is shown, and 20,000 events stay fast."""

from __future__ import annotations

import csv
import time

from PySide6.QtCore import Qt
from PySide6.QtGui import QGuiApplication

from er50hmi.motion import commands as c
from er50hmi.motion.status import Event, EventCode, Severity


def _texts(page):
    m = page.proxy
    return [m.index(r, 3).data() for r in range(m.rowCount())]


def test_refusal_shows_filters_export_and_20000_events(hmi, tmp_path):
    w = hmi.window
    page = w.pages["events"]
    # The header's last alarm opens this page.
    hmi.controller.send(c.Power(on=False))          # refused: the drives are already off
    hmi.wait(lambda: any("already off" in t for t in _texts(page)), 5, "the refusal listed")
    hmi.qtbot.mouseClick(w.header.alarm, Qt.MouseButton.LeftButton)
    assert w.current_page is page
    top = page.proxy.index(0, 0)
    assert page.proxy.index(0, 1).data() == "Warning"
    assert page.proxy.index(0, 2).data() == "motion"
    assert page.proxy.index(0, 3).data() == "Power rejected: the drives are already off"
    clock = top.data()
    assert clock == time.strftime("%H:%M:%S", time.localtime())[:len(clock) - 4] + clock[-4:] \
        or clock[:5] == time.strftime("%H:%M")                        # local wall clock

    # An info event arrives; the severity filter hides it, the text filter narrows.
    hmi.controller._event(Severity.INFO, EventCode.MODE, "an info for the filter test")
    hmi.wait(lambda: "an info for the filter test" in _texts(page), 3, "the info listed")
    shown = page.proxy.rowCount()
    hmi.qtbot.mouseClick(page.severity_boxes[Severity.INFO], Qt.MouseButton.LeftButton)
    texts = _texts(page)
    assert "an info for the filter test" not in texts and texts
    assert all(page.proxy.index(r, 1).data() != "Info" for r in range(page.proxy.rowCount()))
    assert page.proxy.rowCount() < shown
    hmi.qtbot.mouseClick(page.severity_boxes[Severity.INFO], Qt.MouseButton.LeftButton)
    hmi.qtbot.keyClicks(page.filter_edit, "ALREADY OFF")
    hmi.wait(lambda: page.proxy.rowCount() == 1, 3, "the text filter")   # after typing stops
    assert _texts(page) == ["Power rejected: the drives are already off"]
    assert page.count.text().startswith("1 of ")

    # Copy and export what is shown.
    hmi.qtbot.mouseClick(page.copy_button, Qt.MouseButton.LeftButton)
    clip = QGuiApplication.clipboard().text().splitlines()
    assert clip[0].split("\t") == ["Time", "Severity", "Code", "Text"]
    assert clip[1].endswith("\tWarning\tmotion\tPower rejected: the drives are already off")
    out = tmp_path / "events.csv"
    page.ask_export_path = lambda: str(out)
    hmi.qtbot.mouseClick(page.export_button, Qt.MouseButton.LeftButton)
    hmi.wait(lambda: "exported" in page.message.text(), 5, "the export")
    rows = list(csv.reader(out.open(encoding="utf-8")))
    assert rows[0] == ["time", "severity", "code", "message", "shown"]
    assert rows[1][1:4] == ["warning", "motion", "Power rejected: the drives are already off"]
    page.filter_edit.clear()
    hmi.wait(lambda: page.proxy.rowCount() > 1, 3, "the filter cleared")

    # 20,000 events: added, filtered and cleared quickly; the view stays responsive.
    n_before = len(hmi.controller.events)
    sev = (Severity.INFO, Severity.WARNING, Severity.ERROR)
    many = [Event(time.time(), sev[i % 3], EventCode.MOTION, f"bulk event {i}")
            for i in range(20_000)]
    t0 = time.monotonic()
    page.add_events(many)
    hmi.qtbot.wait(1)
    t_add = time.monotonic() - t0
    bulk = [x for x in _texts(page)[:50] if x.startswith("bulk")]
    assert bulk[:2] == ["bulk event 19999", "bulk event 19998"]     # newest on top
    # Reading further down: new events on top do not move the rows in view.
    bar = page.table.verticalScrollBar()
    bar.setValue(bar.maximum() // 2)
    hmi.qtbot.wait(1)

    def in_view():
        return page.proxy.index(page.table.rowAt(2), 3).data()

    reading = in_view()
    page.add_events([Event(time.time(), Severity.WARNING, EventCode.MOTION, f"late {i}")
                     for i in range(10)])
    hmi.qtbot.wait(1)
    assert in_view() == reading
    bar.setValue(0)
    t0 = time.monotonic()
    hmi.qtbot.mouseClick(page.severity_boxes[Severity.INFO], Qt.MouseButton.LeftButton)
    hmi.qtbot.keyClicks(page.filter_edit, "bulk event 1999")
    hmi.wait(lambda: page.proxy.rowCount() < 20, 5, "the text filter")
    t_filter = time.monotonic() - t0
    assert set(_texts(page)) == {f"bulk event {i}" for i in (1999, *range(19990, 20000))
                                 if i % 3 != 0}                   # infos (i % 3 == 0) hidden
    page.table.scrollToBottom()
    hmi.qtbot.wait(1)
    # Generous bounds: the machine is shared (the page does it in ~0.2 s when idle).
    assert t_add < 3.0, f"adding 20,000 events took {t_add:.2f} s"
    assert t_filter < 3.0, f"filtering 20,000 events took {t_filter:.2f} s"
    hmi.qtbot.mouseClick(page.clear_button, Qt.MouseButton.LeftButton)
    assert page.model.rowCount() == 0 and page.proxy.rowCount() == 0
    assert len(hmi.controller.events) >= n_before    # the log itself is kept
    hmi.controller.send(c.Reset())                   # refused: nothing to reset
    page.filter_edit.clear()
    hmi.wait(lambda: any("nothing to reset" in t for t in _texts(page)), 5,
             "a new event after Clear view")
