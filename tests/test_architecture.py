"""The layout is the architecture: lint clean, layers point one way, no Qt below the HMI."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent


def test_ruff_is_clean() -> None:
    res = subprocess.run([str(BIN / "ruff"), "check", "er50hmi", "tests", "bench"],
                         cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr


def test_import_contracts_hold() -> None:
    res = subprocess.run([str(BIN / "lint-imports")], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "broken" not in res.stdout.replace("0 broken", "")


def test_core_packages_import_without_qt() -> None:
    """Every non-HMI package imports in a fresh interpreter with PySide6 unimportable."""
    code = (
        "import sys, importlib, pkgutil\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('PySide6', 'pyqtgraph', 'shiboken6'):\n"
        "            raise ImportError('Qt is blocked in this test: ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "import er50hmi\n"
        "for pkg in ('kinematics', 'fieldbus', 'motion', 'program', 'report', 'vcell'):\n"
        "    mod = importlib.import_module('er50hmi.' + pkg)\n"
        "    for info in pkgutil.walk_packages(mod.__path__, mod.__name__ + '.'):\n"
        "        importlib.import_module(info.name)\n"
        "import er50hmi.cli\n"
        "print('ok')\n"
    )
    env = dict(os.environ)
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, env=env)
    assert res.returncode == 0 and res.stdout.strip().endswith("ok"), res.stderr


CLIENT_MODULES = ("cell", "commands", "status", "guards", "samples", "stopword", "shm")


def test_what_the_gui_imports_pulls_in_neither_the_worker_nor_the_fieldbus() -> None:
    """The client side of the core (what the HMI imports) loads the motion side only
    when a cell starts, so the "GUI never imports the fieldbus" contract can hold."""
    code = (
        "import importlib, sys\n"
        f"for m in {CLIENT_MODULES!r}:\n"
        "    importlib.import_module('er50hmi.motion.' + m)\n"
        "bad = sorted(n for n in sys.modules if n.startswith(('er50hmi.fieldbus',"
        " 'er50hmi.motion.worker', 'er50hmi.motion.process')))\n"
        "print('loaded:', bad)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "loaded: []", res.stdout
