"""HMI test fixtures: a private Xvfb for the whole session, and the real window on the
real motion process of the simulated cell.

Qt's ``offscreen`` platform cannot render the 3D view's native GL window, so these
tests run on xcb under Xvfb (started here; ``.ci/run`` installs it). Without Xvfb
they fall back to offscreen and the tests that need GL pixels skip, saying why.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from er50hmi.hmi.display import NoDisplayError, start_xvfb

try:
    _XVFB = start_xvfb()
except NoDisplayError as _exc:
    _XVFB = None
    NO_GL_REASON = str(_exc)
else:
    os.environ["DISPLAY"] = _XVFB.display
    os.environ["QT_QPA_PLATFORM"] = "xcb"
    NO_GL_REASON = ""

from er50hmi.hmi.display import set_application_attributes

set_application_attributes()

needs_gl = pytest.mark.skipif(_XVFB is None, reason=f"no Xvfb for the GL view: {NO_GL_REASON}")


@pytest.fixture(scope="session")
def qapp_args() -> list[str]:
    return ["er50hmi-tests"]


@dataclass
class Hmi:
    """The running HMI of one test: window, context, controller and helpers."""

    window: Any
    ctx: Any
    qtbot: Any
    programs: Path
    cell_dir: Path

    @property
    def controller(self) -> Any:
        return self.ctx.controller

    @property
    def status(self) -> Any:
        return self.ctx.controller.status

    def page(self, key: str) -> Any:
        self.window.show_page(key)
        return self.window.pages[key]

    def wait(self, predicate: Callable[[], bool], timeout_s: float = 10.0,
             what: str = "condition") -> None:
        """Process events until ``predicate()``; fails naming ``what``."""
        end = time.monotonic() + timeout_s
        while not predicate():
            if time.monotonic() > end:
                raise AssertionError(f"timed out after {timeout_s} s waiting for {what}; "
                                     f"status: group={self.status.group_state} "
                                     f"powered={self.status.powered} "
                                     f"error={self.status.error!r} "
                                     f"active={self.status.active_command!r} "
                                     f"paused={self.status.paused} "
                                     f"joints={self.status.cmd_joints_deg}")
            self.qtbot.wait(10)

    def wait_status(self, predicate: Callable[[Any], bool], timeout_s: float = 10.0,
                    what: str = "status") -> Any:
        self.wait(lambda: predicate(self.status), timeout_s, what)
        return self.status

    def settle(self, seconds: float) -> None:
        self.qtbot.wait(int(seconds * 1000))

    def power_on(self) -> None:
        from er50hmi.motion import commands as c

        if not self.status.powered:
            self.controller.send(c.Power(on=True))
            self.wait_status(lambda s: s.powered and s.group_state.name == "STANDBY",
                             10.0, "power on")

    def move_joints(self, joints: Any, speed_percent: float = 50.0,
                    timeout_s: float = 60.0) -> None:
        """A MoveJ held by the test (MANUAL needs the lease) to ``joints``. A loaded test
        machine can stall the GUI thread past the 0.1 s lease (the robot pauses, as it
        must): then it is pressed again and resumed."""
        from er50hmi.motion import commands as c

        ctl = self.controller
        ctl.press_hold(self)
        try:
            ctl.send(c.MoveJ(joints_deg=tuple(joints), speed_percent=speed_percent))
            end = time.monotonic() + timeout_s
            last_resume = 0.0
            while True:
                s = self.status
                if not s.moving and not s.queued and max(
                        abs(a - b) for a, b in zip(s.joints_deg, joints, strict=True)) < 0.01:
                    return
                if time.monotonic() > end:
                    raise AssertionError(f"MoveJ to {tuple(joints)} did not arrive: "
                                         f"{s.joints_deg}, paused={s.paused} {s.pause_reason}")
                if s.paused and time.monotonic() - last_resume > 0.3:
                    ctl.press_hold(self)
                    ctl.send(c.Resume())
                    last_resume = time.monotonic()
                self.qtbot.wait(20)
        finally:
            ctl.release_hold(self)

    def set_mode(self, mode: Any) -> None:
        from er50hmi.motion import commands as c

        if self.status.mode is not mode:
            self.controller.send(c.SetMode(mode=mode))
            self.wait_status(lambda s: s.mode is mode, 5.0, f"mode {mode}")


def make_hmi(qtbot: Any, tmp_path: Path, *, page: str = "", lang: str = "en",
             seed_programs: bool = True, **choice: Any) -> Iterator[Hmi]:
    from er50hmi.app import CellChoice
    from er50hmi.hmi.main import HmiOptions, build

    programs = tmp_path / "programs"
    programs.mkdir(exist_ok=True)
    if seed_programs:
        from er50hmi.paths import example_programs_dir

        for f in example_programs_dir().glob("*.txt"):
            (programs / f.name).write_text(f.read_text(encoding="utf-8"), encoding="utf-8")
    cell_dir = tmp_path / "cell"
    cell_dir.mkdir(exist_ok=True)
    opts = HmiOptions(choice=CellChoice(cell_dir=str(cell_dir), **choice),
                      programs_dir=str(programs), lang=lang, page=page)
    _app, window, ctx = build(opts)
    window.confirm_close = lambda: True
    window.show()
    qtbot.waitExposed(window)
    window.activateWindow()
    ctx.controller.connect_cell()
    h = Hmi(window, ctx, qtbot, programs, cell_dir)
    try:
        h.wait(lambda: ctx.controller.connected, 30.0, "the motion process")
        yield h
    finally:
        window.confirm_close = lambda: True
        for page_obj in window.pages.values():
            page_obj.may_close = lambda: True  # type: ignore[attr-defined]
        window.close()
        ctx.controller.shutdown()
        window.deleteLater()
        qtbot.wait(1)


@pytest.fixture
def hmi(qtbot: Any, tmp_path: Path) -> Iterator[Hmi]:
    """The HMI window on its own simulated cell (MANUAL, powered off, at home)."""
    yield from make_hmi(qtbot, tmp_path)
