"""The wheel is what a cell PC installs (issue #11 §5, docs/packaging.md).

The slow test does what CI promises: build the wheel with ``python -m build`` (the
sdist first, then the wheel from it, as on any build machine), install it into a fresh
virtual environment in a temporary folder outside the checkout (no system site
packages, no ``PYTHONPATH``, the checkout's venv off ``PATH``), and from there, with
the working directory outside the checkout, run ``er50hmi check`` on a shipped example
found through the installed package and ``er50hmi --screenshot`` (which starts its own
Xvfb). Installing PySide6 into the new venv is most of its minute; pip's cache and the
package index configured on the machine serve the dependencies.

The fast tests keep the packaging files consistent with the code: every package is
listed for the wheel, the launcher starts the installed command with the shipped icon,
and the systemd unit grants what the motion process asks for.
"""

from __future__ import annotations

import configparser
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
PACKAGING = ROOT / "packaging"
RT_PRIORITY = 50  # the SCHED_FIFO priority er50hmi/motion/process.py asks for

# What the installed HMI and the check command read at run time, inside the wheel.
SHIPPED = [
    "er50hmi/shipped/resources/robots/er50.toml",
    "er50hmi/shipped/resources/translations/er50hmi_zh_CN.qm",
    "er50hmi/shipped/resources/icons/er50hmi.svg",
    "er50hmi/shipped/ui/style.qss",
    "er50hmi/shipped/programs/pick_and_place.txt",
]


def _desktop_entry() -> configparser.SectionProxy:
    parser = configparser.ConfigParser(interpolation=None)
    parser.optionxform = str  # type: ignore[assignment,method-assign]  # keys are case-sensitive
    parser.read(PACKAGING / "er50hmi.desktop", encoding="utf-8")
    return parser["Desktop Entry"]


def _unit() -> dict[str, list[str]]:
    """The systemd unit's [Service] keys, each with every value it is given."""
    keys: dict[str, list[str]] = {}
    section = ""
    for line in (PACKAGING / "er50hmi.service").read_text(encoding="utf-8").splitlines():
        line = line.strip()
        if line.startswith("["):
            section = line
        elif section == "[Service]" and "=" in line and not line.startswith("#"):
            key, value = line.split("=", 1)
            keys.setdefault(key, []).append(value)
    return keys


def test_every_package_of_the_checkout_is_in_the_wheel_list():
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts)
             for p in (ROOT / "er50hmi").rglob("__init__.py")}
    missing = sorted(found - listed)
    assert not missing, (f"pyproject.toml [tool.setuptools] packages lacks {missing}: "
                         f"the wheel would ship without them")
    mapped = PYPROJECT["tool"]["setuptools"]["package-dir"]
    for package in listed - found:
        assert package in mapped, f"pyproject.toml lists {package}, which does not exist"
        assert (ROOT / mapped[package]).is_dir(), f"{package} maps to a missing folder"


def test_the_launcher_starts_the_installed_command_with_the_shipped_icon():
    entry = _desktop_entry()
    assert entry["Type"] == "Application"
    assert entry["Exec"].split()[0] in PYPROJECT["project"]["scripts"]
    assert entry["Icon"] == "er50hmi"
    assert entry["Categories"].endswith(";")
    # One drawing: the launcher's icon is the HMI's window icon.
    assert (PACKAGING / "er50hmi.svg").read_bytes() == \
        (ROOT / "resources" / "icons" / "er50hmi.svg").read_bytes()


def test_the_unit_grants_what_the_motion_process_asks_for():
    keys = _unit()
    caps = set(keys["AmbientCapabilities"][0].split())
    assert caps == {"CAP_NET_RAW", "CAP_NET_ADMIN", "CAP_SYS_NICE"}
    assert caps <= set(keys["CapabilityBoundingSet"][0].split())
    assert int(keys["LimitRTPRIO"][0]) >= RT_PRIORITY
    assert keys["LimitMEMLOCK"] == ["infinity"]
    assert "er50hmi --fullscreen" in keys["ExecStart"][0]


def _clean_env(home: Path, venv: Path) -> dict[str, str]:
    """The environment of a user on a cell PC: the new venv first on PATH, nothing that
    points back at the checkout, no display (er50hmi starts its own Xvfb), a scratch
    configuration and cell folder (HOME stays: pip's cache is there)."""
    env = {k: v for k, v in os.environ.items() if k not in {
        "PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV", "ER50HMI_ROOT", "DISPLAY",
        "WAYLAND_DISPLAY", "QT_QPA_PLATFORM", "XAUTHORITY"}}
    checkout_bin = str(ROOT / ".venv" / "bin")
    path = [p for p in env.get("PATH", "").split(os.pathsep) if p and p != checkout_bin]
    env["PATH"] = os.pathsep.join([str(venv / "bin"), *path])
    env["XDG_CONFIG_HOME"] = str(home / ".config")
    env["ER50HMI_CELL_DIR"] = str(home / "cell")
    return env


def _run(args: list[str], cwd: Path, env: dict[str, str],
         timeout_s: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout_s)


@pytest.mark.timeout(600)
@pytest.mark.skipif(shutil.which("Xvfb") is None, reason="Xvfb is not installed")
def test_the_wheel_installed_in_a_fresh_venv_checks_and_renders(tmp_path: Path):
    from PySide6.QtGui import QImage

    assert not tmp_path.resolve().is_relative_to(ROOT), "the venv must be outside"
    home = tmp_path / "home"
    home.mkdir()
    dist = tmp_path / "dist"
    venv = tmp_path / "venv"
    try:
        env = _clean_env(home, venv)
        built = _run([sys.executable, "-m", "build", "--outdir", str(dist), str(ROOT)],
                     cwd=tmp_path, env={**env, "PATH": os.environ["PATH"]}, timeout_s=300)
        assert built.returncode == 0, built.stdout[-3000:] + built.stderr[-3000:]
        wheels = list(dist.glob("er50hmi-*.whl"))
        assert len(wheels) == 1, wheels
        names = set(zipfile.ZipFile(wheels[0]).namelist())
        assert not [f for f in SHIPPED if f not in names], "the wheel lacks shipped files"
        assert "er50hmi/cli.py" in names and "er50hmi/hmi/pages/__init__.py" in names

        made = _run([sys.executable, "-m", "venv", str(venv)], cwd=tmp_path, env=env,
                    timeout_s=120)
        assert made.returncode == 0, made.stderr
        installed = _run([str(venv / "bin" / "python"), "-m", "pip", "install", "-q",
                          str(wheels[0])], cwd=tmp_path, env=env, timeout_s=480)
        assert installed.returncode == 0, installed.stderr[-3000:]

        # Everything resolves inside the new venv's site-packages, none of it in the checkout.
        probe = _run([str(venv / "bin" / "python"), "-c", (
            "import er50hmi, er50hmi.paths as p\n"
            "from PySide6.QtCore import QTranslator\n"
            "from PySide6.QtGui import QGuiApplication, QIcon\n"
            "app = QGuiApplication(['probe', '-platform', 'offscreen'])\n"
            "t = QTranslator()\n"
            "assert t.load(str(p.resources_dir() / 'translations' / 'er50hmi_zh_CN.qm'))\n"
            "assert not QIcon(str(p.icon_file())).pixmap(64, 64).isNull(), 'icon'\n"
            "assert (p.ui_dir() / 'style.qss').is_file() and p.default_robot_file().is_file()\n"
            "print(er50hmi.__file__)\n"
            "print(p.example_programs_dir() / 'pick_and_place.txt')\n")],
            cwd=home, env=env, timeout_s=60)
        assert probe.returncode == 0, probe.stderr
        package_file, example = (Path(s) for s in probe.stdout.split())
        for path in (package_file, example):
            assert path.is_relative_to(venv) and not path.is_relative_to(ROOT), path
        assert example.is_file()

        checked = _run(["er50hmi", "check", str(example)], cwd=home, env=env, timeout_s=60)
        assert checked.returncode == 0, checked.stdout + checked.stderr

        out = home / "program.png"
        shot = _run(["er50hmi", "--screenshot", str(out), "--page", "program"], cwd=home,
                    env=env, timeout_s=120)
        assert shot.returncode == 0, shot.stderr
        img = QImage(str(out))
        assert img.width() >= 1000 and img.height() >= 700
        colours = {img.pixel(x, y) for x in range(0, img.width(), 17)
                   for y in range(0, img.height(), 17)}
        assert len(colours) > 30, "the screenshot from the installed wheel looks blank"
    finally:
        shutil.rmtree(venv, ignore_errors=True)


@pytest.mark.parametrize("fullscreen", [True, False])
def test_the_fullscreen_option_fills_the_screen(qtbot, tmp_path: Path, monkeypatch,
                                                fullscreen: bool):
    """``er50hmi --fullscreen`` (the kiosk's command) reaches the window; the motion
    process is not started (only the window's state is looked at)."""
    from er50hmi import cli
    from er50hmi.hmi import main

    args = cli._parser().parse_args(["--fullscreen"] if fullscreen else [])
    assert args.fullscreen is fullscreen
    seen: dict[str, object] = {}
    real_build = main.build

    class _App:
        """The real QApplication, except that exec() looks at the window and closes it."""

        def __init__(self, app: object, window) -> None:
            self.app, self.window = app, window

        def exec(self) -> int:
            qtbot.waitExposed(self.window)
            screen = self.window.screen().geometry()

            def fills() -> bool:
                return self.window.geometry().size() == screen.size()

            from PySide6.QtGui import QGuiApplication

            # Under xcb without a window manager (the suite's Xvfb after a window test) the
            # X server does not resize a full-screen window: the kiosk runs under cage
            # (docs/packaging.md). The state is the window's either way; the size is
            # checked where the platform applies it (offscreen).
            sized = QGuiApplication.platformName() == "offscreen"
            if fullscreen:  # the platform applies the state (and size) from its queue
                qtbot.waitUntil(lambda: self.window.isFullScreen()
                                and (fills() or not sized), timeout=10000)
            seen["fullscreen"] = self.window.isFullScreen()
            seen["fills"] = fills() if sized else fullscreen
            self.window.confirm_close = lambda: True
            self.window.close()
            seen["ctx"].controller.shutdown()
            return 0

    def build(opts, connect: bool = False):
        app, window, ctx = real_build(opts, connect=False)
        seen["ctx"] = ctx
        return _App(app, window), window, ctx

    monkeypatch.setattr(main, "build", build)
    from er50hmi.app import CellChoice

    opts = main.HmiOptions(choice=CellChoice(cell_dir=str(tmp_path / "cell")),
                           programs_dir=str(tmp_path), lang="en", fullscreen=args.fullscreen)
    assert main.run(opts) == 0
    assert seen["fullscreen"] is fullscreen
    if fullscreen:
        assert seen["fills"], "the full-screen window does not cover the screen"
