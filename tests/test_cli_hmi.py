"""``er50hmi`` without a command opens the HMI; ``--screenshot`` renders it and exits 0.

The screenshot runs in a fresh interpreter with no display: it must start its own
virtual X server (Xvfb) and say what to install where there is none.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from er50hmi import cli

ROOT = Path(__file__).resolve().parent.parent
ER50HMI = str(Path(sys.executable).with_name("er50hmi"))


def _env(tmp_path: Path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    env["ER50HMI_CELL_DIR"] = str(tmp_path / "cell")
    env.update(extra)
    return env


def test_the_clis_choices_are_the_hmis():
    from er50hmi.hmi.i18n import LANGUAGES
    from er50hmi.hmi.pages import PAGE_KEYS

    assert cli.PAGES == PAGE_KEYS
    assert set(cli.LANGS) == set(LANGUAGES)


@pytest.mark.skipif(shutil.which("Xvfb") is None, reason="Xvfb is not installed")
def test_screenshot_without_a_display_starts_xvfb_and_writes_a_png(tmp_path):
    from PySide6.QtGui import QImage

    out = tmp_path / "teach.png"
    res = subprocess.run([ER50HMI, "--dir", str(tmp_path / "programs"), "--screenshot",
                          str(out), "--page", "program"], env=_env(tmp_path),
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    img = QImage(str(out))
    assert img.width() >= 1000 and img.height() >= 700
    colours = {img.pixel(x, y) for x in range(0, img.width(), 17)
               for y in range(0, img.height(), 17)}
    assert len(colours) > 30, "the screenshot looks blank"
    assert not list(tmp_path.glob("*.part")), "a temporary file was left behind"


def test_screenshot_with_no_xvfb_says_what_to_install(tmp_path):
    bare = tmp_path / "bin"
    bare.mkdir()
    res = subprocess.run([sys.executable, "-m", "er50hmi", "--screenshot",
                          str(tmp_path / "x.png")], env=_env(tmp_path, PATH=str(bare)),
                         capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert res.returncode == 1
    assert "Xvfb" in res.stderr or "xvfb" in res.stderr
    assert "apt-get install xvfb" in res.stderr
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize(("args", "code", "words"), [
    (["--period-ms", "0"], 2, "--period-ms 0: must be"),
    (["--period-ms", "nan"], 2, "--period-ms nan"),
    (["--bus", "profibus"], 2, "invalid choice"),
    (["--page", "nowhere"], 2, "invalid choice"),
    (["--lang", "fr"], 2, "invalid choice"),
    (["--screenshot", "/nonexistent-folder/x.png"], 1, "is not writable"),
])
def test_bad_hmi_options_are_refused_naming_the_value(capsys, args, code, words):
    try:
        got = cli.main(args)
    except SystemExit as exc:   # argparse's own usage errors
        got = exc.code
    assert got == code
    err = capsys.readouterr().err
    assert words in err
    assert "Traceback" not in err
