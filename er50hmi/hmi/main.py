"""Starting the HMI: the window on a cell, or a screenshot of it.

Owns the order of start-up that makes the window appear at once: the Qt platform
(a private Xvfb when there is no display), the application attributes, the style
sheet and language, the window shown, and only then the motion process started
in the background (the header says "connecting" until it is up). Also the
``--screenshot`` path: the same window, settled, rendered with the 3D view, saved
as PNG, exit 0.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from er50hmi.app import CellChoice, plan_cell
from er50hmi.hmi.display import NoDisplayError, prepare_platform

SETTLE_S = 2.0
CONNECT_TIMEOUT_S = 30.0


@dataclass(frozen=True)
class HmiOptions:
    choice: CellChoice = field(default_factory=CellChoice)
    programs_dir: str | None = None
    lang: str = ""                 # "" = the setting, else the system's
    page: str = ""                 # "" = the last page
    screenshot: str | None = None  # save a PNG and exit
    fullscreen: bool = False       # a touch panel in a kiosk session
    bus_from_command_line: bool = False
    transport: str = "process"


def settings_path(cell_dir: str | None) -> Path:
    from er50hmi.paths import default_cell_dir

    return Path(cell_dir) if cell_dir else default_cell_dir()


def build(opts: HmiOptions, connect: bool = False) -> tuple[Any, Any, Any]:
    """The QApplication (must not exist yet, or is reused), the context and the window;
    ``connect``: start the motion process before building the window (it takes about a
    second to come up, in parallel with the window's construction)."""
    from PySide6.QtCore import QSettings
    from PySide6.QtGui import QIcon
    from PySide6.QtWidgets import QApplication

    from er50hmi.cellfolder import CellFolder
    from er50hmi.hmi import i18n
    from er50hmi.hmi.context import AppContext, Hub
    from er50hmi.hmi.controller import CellController
    from er50hmi.hmi.mainwindow import MainWindow
    from er50hmi.paths import icon_file, ui_dir
    from er50hmi.program.files import ProgramStore

    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setApplicationName("er50hmi")
    app.setOrganizationName("er50hmi")
    app.setWindowIcon(QIcon(str(icon_file())))
    app.setDesktopFileName("er50hmi")  # the launcher entry (packaging/er50hmi.desktop)
    qss = ui_dir() / "style.qss"
    if qss.is_file():
        app.setStyleSheet(qss.read_text(encoding="utf-8"))
    plan = plan_cell(opts.choice)
    folder = settings_path(opts.choice.cell_dir)
    settings = QSettings(str(folder / "hmi.ini"), QSettings.Format.IniFormat)
    lang = opts.lang or str(settings.value("language", ""))
    lang = i18n.install(lang)
    programs = opts.programs_dir or str(settings.value("programs_dir", "") or "") or None
    store = ProgramStore(programs)
    controller = CellController(lambda: plan.cell(transport=opts.transport),
                                bus=opts.choice.bus)
    if connect:
        controller.connect_cell()
    ctx = AppContext(controller=controller, plan=plan, cell_folder=CellFolder(
        opts.choice.cell_dir), store=store, settings=settings, hub=Hub(),
        bus_from_command_line=opts.bus_from_command_line, lang=lang)
    for problem in plan.problems:
        from er50hmi.motion.status import EventCode, Severity

        controller._event(Severity.WARNING, EventCode.STARTUP_FAILED, problem)
    window = MainWindow(ctx)
    if opts.page:
        window.show_page(opts.page)
    return app, window, ctx


def run(opts: HmiOptions) -> int:
    """Open the window and run until it is closed."""
    try:
        prepare_platform(True if opts.screenshot and not _has_gl_display() else None)
    except NoDisplayError as exc:
        print(f"er50hmi: {exc}", file=sys.stderr)
        return 1
    app, window, ctx = build(opts, connect=True)
    if opts.fullscreen:
        window.showFullScreen()
    else:
        window.show()
    if opts.screenshot:
        return _screenshot(app, window, ctx, opts.screenshot)
    return app.exec()


def _has_gl_display() -> bool:
    return bool(os.environ.get("DISPLAY")) and os.environ.get("QT_QPA_PLATFORM", "xcb") == "xcb"


def wait_for(app: Any, predicate: Callable[[], bool], timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        app.processEvents()
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


def settle(app: Any, seconds: float) -> None:
    wait_for(app, lambda: False, seconds)


def _screenshot(app: Any, window: Any, ctx: Any, out: str) -> int:
    from er50hmi.hmi.controller import Connection

    wait_for(app, lambda: ctx.controller.connection is not Connection.CONNECTING,
             CONNECT_TIMEOUT_S)
    settle(app, SETTLE_S)
    img = window.screenshot()
    path = Path(out)
    tmp = path.with_name(path.name + ".part")
    ok = img.save(str(tmp), "PNG")
    window.confirm_close = lambda: True
    window.close()
    if not ok:
        tmp.unlink(missing_ok=True)
        print(f"er50hmi: cannot write the screenshot {out}", file=sys.stderr)
        return 1
    os.replace(tmp, path)
    return 0
