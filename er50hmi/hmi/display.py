"""Where the window is drawn: the real screen, or a virtual X server started here.

Owns choosing the Qt platform before the QApplication exists: with a display
(``DISPLAY`` / ``WAYLAND_DISPLAY``) nothing changes; without one, a private
``Xvfb`` is started (the 3D view needs OpenGL, which the ``offscreen`` platform
cannot give a native GL window) and ``DISPLAY`` points at it. Also sets the
application attributes that must come first (shared OpenGL contexts: pyqtgraph
caches its shaders globally, so a second GL view would otherwise draw black).
"""

from __future__ import annotations

import atexit
import contextlib
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass

XVFB_SCREEN = "1920x1200x24"
XVFB_START_TIMEOUT_S = 10.0


class NoDisplayError(RuntimeError):
    """No screen and no way to make one; the message says what to install."""


@dataclass
class VirtualDisplay:
    """A private Xvfb; ``stop()`` ends it (also at exit)."""

    display: str
    process: subprocess.Popen[bytes]

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(3)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(3)


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def start_xvfb(screen: str = XVFB_SCREEN) -> VirtualDisplay:
    """Start ``Xvfb`` on a free display number (it picks one and tells us on a pipe)."""
    exe = shutil.which("Xvfb")
    if exe is None:
        raise NoDisplayError(
            "no display: set DISPLAY, or install a virtual X server "
            "(Debian/Ubuntu: sudo apt-get install xvfb xauth; Fedora: sudo dnf install "
            "xorg-x11-server-Xvfb)")
    read_fd, write_fd = os.pipe()
    # -displayfd: Xvfb chooses a free display and writes its number when it is ready.
    proc = subprocess.Popen(
        [exe, "-displayfd", str(write_fd), "-screen", "0", screen, "-nolisten", "tcp",
         "-noreset", "+extension", "GLX"],
        pass_fds=(write_fd,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        cwd=tempfile.gettempdir())
    os.close(write_fd)
    number = b""
    try:
        import select

        while not number.endswith(b"\n"):
            ready, _, _ = select.select([read_fd], [], [], XVFB_START_TIMEOUT_S)
            if not ready:
                break
            chunk = os.read(read_fd, 16)
            if not chunk:
                break
            number += chunk
    finally:
        os.close(read_fd)
    if not number.strip().isdigit():
        with contextlib.suppress(Exception):
            proc.kill()
        raise NoDisplayError(f"Xvfb ({exe}) did not start a display within "
                             f"{XVFB_START_TIMEOUT_S:.0f} s")
    vd = VirtualDisplay(f":{number.strip().decode()}", proc)
    atexit.register(vd.stop)
    return vd


def prepare_platform(virtual: bool | None = None) -> VirtualDisplay | None:
    """Choose the Qt platform before the QApplication exists.

    ``virtual``: None = start Xvfb only when there is no display; True = always (for
    screenshots that must not appear on the operator's screen); False = never."""
    started = None
    want = virtual if virtual is not None else not has_display()
    if os.environ.get("QT_QPA_PLATFORM", "") in ("offscreen", "minimal") and virtual is None:
        want = False
    if want:
        started = start_xvfb()
        os.environ["DISPLAY"] = started.display
        os.environ.pop("WAYLAND_DISPLAY", None)
        os.environ["QT_QPA_PLATFORM"] = "xcb"
    set_application_attributes()
    return started


def set_application_attributes() -> None:
    """The attributes Qt reads only before the QApplication is created."""
    from PySide6.QtCore import QCoreApplication, Qt

    if QCoreApplication.instance() is None:
        QCoreApplication.setAttribute(Qt.ApplicationAttribute.AA_ShareOpenGLContexts, True)
